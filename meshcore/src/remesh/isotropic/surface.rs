//! The input surface the remesher projects onto: the face BVH for interior vertices and the
//! constraint polylines (boundary loops and feature lines) for vertices that slide along them.

use crate::buckets::Buckets;
use crate::spatial::{ClosestScratch, FaceBvh};
use crate::vector::{dot, sub};

/// "No segment" / "no neighbour" sentinel.
pub(crate) const NONE: u32 = u32::MAX;

/// Where a working vertex lies on the input surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Location {
    /// Exactly input vertex `v`.
    Vertex(u32),
    /// On input constraint segment `s` at parameter `t` (`(1 - t) a + t b`).
    Segment(u32, f64),
    /// In input face `f` with barycentric weights over its corners.
    Face(u32, [f64; 3]),
}

/// The input constraint edges (boundary and feature edges) as segments chained through the
/// input vertices that have exactly two of them.
#[derive(Debug, Clone, Default)]
pub(crate) struct Chains {
    /// Segment endpoints (input vertices).
    pub(crate) seg: Vec<[u32; 2]>,
    /// The neighbouring segment at each endpoint (`NONE` at a corner or an open end).
    pub(crate) nb: Vec<[u32; 2]>,
    /// The segments incident to each input vertex, ascending.
    pub(crate) incident: Buckets<u32>,
}

impl Chains {
    /// Builds the chains from the constraint segments over `n` input vertices.
    pub(crate) fn new(n: usize, seg: Vec<[u32; 2]>) -> Self {
        let incident =
            Buckets::from_pairs(n, (0u32..).zip(&seg).flat_map(|(i, s)| s.map(|v| (v, i))));
        let nb = seg
            .iter()
            .enumerate()
            .map(|(i, s)| {
                s.map(|v| {
                    let inc = incident.get(v as usize);
                    if inc.len() == 2 {
                        if inc[0] as usize == i {
                            inc[1]
                        } else {
                            inc[0]
                        }
                    } else {
                        NONE
                    }
                })
            })
            .collect();
        Chains { seg, nb, incident }
    }

    /// Ends the chains at every input vertex where `end` holds: no walk along a chain
    /// passes such a vertex.
    pub(crate) fn end_at(&mut self, end: impl Fn(u32) -> bool) {
        for (s, nb) in self.seg.iter().zip(&mut self.nb) {
            for k in 0..2 {
                if end(s[k]) {
                    nb[k] = NONE;
                }
            }
        }
    }

    /// The constraint segments incident to input vertex `v`.
    pub(crate) fn incident(&self, v: u32) -> &[u32] {
        if self.incident.n_keys() == 0 {
            return &[];
        }
        self.incident.get(v as usize)
    }

    /// Number of constraint segments at input vertex `v`.
    pub(crate) fn degree(&self, v: u32) -> usize {
        self.incident(v).len()
    }

    /// The closest point to `p` on segment `s`: `(t, point, squared distance)`.
    pub(crate) fn closest_on(&self, pos: &[[f64; 3]], s: u32, p: [f64; 3]) -> (f64, [f64; 3], f64) {
        let [a, b] = self.seg[s as usize].map(|v| pos[v as usize]);
        let ab = sub(b, a);
        let l2 = dot(ab, ab);
        let t = if l2 > 0.0 {
            (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [0, 1, 2].map(|k| (1.0 - t) * a[k] + t * b[k]);
        let d = sub(p, q);
        (t, q, dot(d, d))
    }

    /// The closest point to `p` on the chain through segment `start`, searching along the chain
    /// in both directions up to an arc length of `radius` from `start`. Returns the segment, its
    /// parameter, the point and the squared distance. Ties go to the segment found first.
    pub(crate) fn closest_along(
        &self,
        pos: &[[f64; 3]],
        start: u32,
        p: [f64; 3],
        radius: f64,
    ) -> (u32, f64, [f64; 3], f64) {
        let (t, q, d) = self.closest_on(pos, start, p);
        let mut best = (start, t, q, d);
        let guard = self.seg.len();
        for k in 0..2 {
            let mut cur = start;
            let mut leave = self.seg[start as usize][k];
            let mut arc = 0.0;
            for _ in 0..guard {
                let side = if self.seg[cur as usize][0] == leave {
                    0
                } else {
                    1
                };
                let next = self.nb[cur as usize][side];
                if next == NONE || next == start {
                    break;
                }
                let (t, q, d) = self.closest_on(pos, next, p);
                if d < best.3 {
                    best = (next, t, q, d);
                }
                let [a, b] = self.seg[next as usize];
                let ab = sub(pos[b as usize], pos[a as usize]);
                arc += dot(ab, ab).sqrt();
                if arc > radius {
                    break;
                }
                leave = if a == leave { b } else { a };
                cur = next;
            }
        }
        best
    }
}

/// The input surface: positions, faces, BVH, constraint chains and optional sizing field.
pub(crate) struct Surface {
    pub(crate) positions: Vec<[f64; 3]>,
    pub(crate) faces: Vec<[u32; 3]>,
    pub(crate) bvh: FaceBvh,
    pub(crate) chains: Chains,
    /// Target edge length per input vertex (adaptive sizing), empty when uniform.
    pub(crate) sizing: Vec<f64>,
    /// One face incident to each input vertex (0 for an isolated vertex).
    pub(crate) vertex_face: Vec<u32>,
    /// Face neighbourhoods for projection walks.
    pub(crate) neighbours: FaceNeighbours,
}

impl Surface {
    /// The point of a location.
    pub(crate) fn point(&self, loc: Location) -> [f64; 3] {
        let p = &self.positions;
        match loc {
            Location::Vertex(v) => p[v as usize],
            Location::Segment(s, t) => {
                let [a, b] = self.chains.seg[s as usize].map(|v| p[v as usize]);
                [0, 1, 2].map(|k| (1.0 - t) * a[k] + t * b[k])
            }
            Location::Face(f, w) => {
                let [a, b, c] = self.faces[f as usize].map(|v| p[v as usize]);
                [0, 1, 2].map(|k| w[0] * a[k] + w[1] * b[k] + w[2] * c[k])
            }
        }
    }

    /// The sparse row `(input vertex, weight)` of a location, without zero weights, sorted.
    pub(crate) fn row(&self, loc: Location) -> Vec<(u32, f64)> {
        let mut r: Vec<(u32, f64)> = match loc {
            Location::Vertex(v) => vec![(v, 1.0)],
            Location::Segment(s, t) => {
                let [a, b] = self.chains.seg[s as usize];
                vec![(a, 1.0 - t), (b, t)]
            }
            Location::Face(f, w) => {
                let [a, b, c] = self.faces[f as usize];
                vec![(a, w[0]), (b, w[1]), (c, w[2])]
            }
        };
        r.retain(|&(_, w)| w != 0.0);
        r.sort_by_key(|&(v, _)| v);
        r.dedup_by(|x, y| {
            if x.0 == y.0 {
                y.1 += x.1;
                true
            } else {
                false
            }
        });
        r
    }

    /// The sizing field at a location (empty field: `uniform`).
    pub(crate) fn size_at(&self, loc: Location, uniform: f64) -> f64 {
        if self.sizing.is_empty() {
            return uniform;
        }
        self.row(loc)
            .iter()
            .map(|&(v, w)| w * self.sizing[v as usize])
            .sum()
    }
}

impl Surface {
    /// The closest point of the input faces to `p` (face, barycentric), found by the BVH
    /// starting from the bound given by face `hint` (the face the vertex was on before it moved,
    /// usually still the closest or next to it): [`FaceBvh::closest_point_from`], so the global
    /// closest point, with ties going to the lowest face index as in
    /// [`FaceBvh::closest_point`].
    pub(crate) fn closest_from(
        &self,
        p: [f64; 3],
        hint: u32,
        scratch: &mut ClosestScratch,
    ) -> (u32, [f64; 3]) {
        let c = self.bvh.closest_unchecked(p, Some(hint), scratch);
        (c.face, c.barycentric)
    }

    /// A face of the input at a location (the hint for [`Surface::closest_from`]).
    pub(crate) fn hint_face(&self, loc: Location) -> u32 {
        match loc {
            Location::Face(f, _) => f,
            Location::Vertex(v) => self.vertex_face[v as usize],
            Location::Segment(s, _) => self.vertex_face[self.chains.seg[s as usize][0] as usize],
        }
    }
}

/// The face neighbourhoods of the input for local projection walks.
#[derive(Debug, Clone, Default)]
pub(crate) struct FaceNeighbours {
    /// Per face, the face across the edge opposite each corner (`NONE` on the boundary).
    pub(crate) across: Vec<[u32; 3]>,
    /// The faces around each vertex, ascending.
    pub(crate) faces_around: Buckets<u32>,
}

impl FaceNeighbours {
    /// Builds the neighbourhoods of a compact mesh whose faces are `faces`.
    pub(crate) fn new(mesh: &crate::mesh::Mesh, faces: &[[u32; 3]]) -> Self {
        let across = (0..faces.len())
            .map(|f| {
                let c = mesh.face_corners(crate::handles::FaceId(f as u32));
                [0, 1, 2].map(|k| mesh.face(c[(k + 2) % 3].twin()).map_or(NONE, |g| g.0))
            })
            .collect();
        // A mesh face never repeats a vertex, so every face is listed.
        let faces_around = crate::ops::adjacency::vertex_faces(mesh.vertex_capacity(), faces);
        FaceNeighbours {
            across,
            faces_around,
        }
    }
}

impl Surface {
    /// The closest point of input face `f` to `p`: `(barycentric, squared distance)`.
    pub(crate) fn face_closest(&self, p: [f64; 3], f: u32) -> ([f64; 3], f64) {
        let tri = self.faces[f as usize].map(|v| self.positions[v as usize]);
        let (b, q) = crate::spatial::closest_point_on_triangle(p, &tri);
        let d = sub(p, q);
        (b, dot(d, d))
    }

    /// The closest point to `p` found by walking over the input faces from face `hint`: while
    /// the closest point of the current face is on an edge or a corner, the faces across it are
    /// tried, and the walk moves to a strictly closer one. Returns `(face, barycentric, squared
    /// distance)`: a local minimum of the distance (the global one unless another part of the
    /// surface comes closer than the walk's neighbourhood).
    pub(crate) fn closest_local(&self, p: [f64; 3], hint: u32) -> (u32, [f64; 3], f64) {
        let adj = &self.neighbours;
        let mut cur = hint;
        let (mut b, mut d) = self.face_closest(p, cur);
        for _ in 0..256 {
            let zeros = b.iter().filter(|&&w| w == 0.0).count();
            let mut best = (d, cur, b);
            let consider = |g: u32, best: &mut (f64, u32, [f64; 3])| {
                if g != NONE && g != cur {
                    let (bg, dg) = self.face_closest(p, g);
                    if dg < best.0 || (dg == best.0 && g < best.1) {
                        *best = (dg, g, bg);
                    }
                }
            };
            match zeros {
                0 => break,
                1 => {
                    let k = (0..3).find(|&k| b[k] == 0.0).unwrap_or(0);
                    consider(adj.across[cur as usize][k], &mut best);
                }
                _ => {
                    let k = (0..3).find(|&k| b[k] != 0.0).unwrap_or(0);
                    let v = self.faces[cur as usize][k] as usize;
                    for &g in adj.faces_around.get(v) {
                        consider(g, &mut best);
                    }
                }
            }
            if best.1 == cur || best.0 >= d || best.0.is_nan() {
                break;
            }
            (d, cur, b) = best;
        }
        (cur, b, d)
    }
}
