//! Carrying the input's attributes to the output.
//!
//! - Vertex attributes: output vertex `i` gets the combination of the input vertices in row `i`
//!   of the provenance matrix, by each column's rule (`Interpolate`: the barycentric
//!   interpolation; `Copy`: the value of the heaviest input vertex; `Default`: the default).
//! - Face attributes: copied from the input face under the output face's centroid.
//! - Corner attributes (UVs): every corner of an output face is read from the input faces on the
//!   output face's *side* of every seam: those reached from the face's source face across edges
//!   whose corner values agree on both sides, near the face (see `Side`; unlike charts, this
//!   also separates the two sides of a slit, a seam that ends inside the surface). A corner
//!   whose vertex lies on such a face takes that face's corners with the vertex's barycentric
//!   weights, or on such a face's seam edge the edge's two corners (exact; with seams kept as
//!   lines, every corner is such); otherwise (its vertex is across a seam the face straddles)
//!   it takes the source face's corners at the closest point of the source face, so a face
//!   never mixes the two sides' values. Columns of types other than `f64`, `f32` and their 2-
//!   and 3-arrays never make seams.

use super::surface::{Location, Surface};
use crate::attributes::Attributes;
use crate::handles::{FaceId, VertexId};
use crate::mesh::Mesh;
use crate::spatial::closest_point_on_triangle;
use crate::vector::{dot, sub};

/// Output vertex attributes from the input's, through the provenance rows.
pub(crate) fn vertex_attributes(mut input: Attributes, rows: &[Vec<(u32, f64)>]) -> Attributes {
    if !input.has_columns() {
        return Attributes::with_len(rows.len());
    }
    let base = input.len();
    let mut sources = Vec::with_capacity(3);
    for r in rows {
        sources.clear();
        sources.extend(r.iter().map(|&(v, w)| (v as usize, w)));
        input.push_from(&sources);
    }
    let keep: Vec<u32> = (base..base + rows.len()).map(|i| i as u32).collect();
    input.gather(&keep);
    input
}

/// Output face attributes copied from the source faces.
pub(crate) fn face_attributes(mut input: Attributes, source: &[u32]) -> Attributes {
    if !input.has_columns() {
        return Attributes::with_len(source.len());
    }
    let base = input.len();
    for &f in source {
        input.push_from(&[(f as usize, 1.0)]);
    }
    let keep: Vec<u32> = (base..base + source.len()).map(|i| i as u32).collect();
    input.gather(&keep);
    input
}

/// The input faces on the same side of every seam as an output face, near it: reached from the
/// face's source face across edges that are not seams, through faces within a radius of the
/// face's centroid. Unlike charts (faces connected across non-seam edges anywhere), this also
/// tells apart the two sides of a slit, a seam that ends inside the surface (the back of a
/// head's UV map), whose sides are one chart joined around the slit's end.
struct Side {
    /// Per input face: the stamp of the output face whose side it was last found on.
    mark: Vec<u32>,
    stamp: u32,
    queue: Vec<u32>,
}

impl Side {
    /// The most input faces visited per output face.
    const CAP: usize = 4096;

    fn new(n_faces: usize) -> Self {
        Side {
            mark: vec![0; n_faces],
            stamp: 0,
            queue: Vec::new(),
        }
    }

    /// Marks the faces on `g`'s side within `radius` of `centre`.
    fn find(
        &mut self,
        input: &Mesh,
        surf: &Surface,
        seam: &[bool],
        g: u32,
        centre: [f64; 3],
        radius: f64,
    ) {
        self.stamp += 1;
        self.queue.clear();
        self.queue.push(g);
        self.mark[g as usize] = self.stamp;
        let mut at = 0;
        while at < self.queue.len() && self.queue.len() < Self::CAP {
            let f = self.queue[at];
            at += 1;
            for h in input.face_corners(FaceId(f)) {
                if seam[h.edge().index()] {
                    continue;
                }
                let Some(k) = input.face(h.twin()) else {
                    continue;
                };
                if self.mark[k.index()] == self.stamp {
                    continue;
                }
                let tri = surf.faces[k.index()].map(|v| surf.positions[v as usize]);
                let (_, q) = closest_point_on_triangle(centre, &tri);
                let d = sub(q, centre);
                if dot(d, d) <= radius * radius {
                    self.mark[k.index()] = self.stamp;
                    self.queue.push(k.0);
                }
            }
        }
    }

    fn contains(&self, k: u32) -> bool {
        self.mark[k as usize] == self.stamp
    }
}

/// The input mesh whose corners are transferred, and its UV seams (per edge slot, from
/// [`seam_edges`](crate::remesh::seams::seam_edges) on the same mesh and corners).
pub(crate) struct CornerInput {
    pub mesh: Mesh,
    pub seams: Vec<bool>,
}

/// Output corner attributes (see the module docs). `loc` is per output vertex, `source` per
/// output face.
pub(crate) fn corner_attributes(
    mut input_corners: Attributes,
    corner_input: &CornerInput,
    surf: &Surface,
    out: &Mesh,
    loc: &[Location],
    source: &[u32],
) -> Attributes {
    if !input_corners.has_columns() {
        return Attributes::with_len(out.halfedge_capacity());
    }
    let (input, seam) = (&corner_input.mesh, corner_input.seams.as_slice());
    debug_assert_eq!(seam.len(), input.edge_capacity());
    let base = input_corners.len();
    // The input corner of face `g` at vertex `u`.
    let corner_at = |g: u32, u: u32| input.corner(FaceId(g), VertexId(u));
    let clamped = |g: u32, p: [f64; 3], sources: &mut Vec<(usize, f64)>| {
        let tri = surf.faces[g as usize].map(|v| surf.positions[v as usize]);
        let (w, _) = closest_point_on_triangle(p, &tri);
        for (h, w) in input.face_corners(FaceId(g)).into_iter().zip(w) {
            sources.push((h.index(), w));
        }
    };
    let mut side = Side::new(input.face_capacity());
    // Per output halfedge: its sources, as a span of `entries`.
    let mut span = vec![(0u32, 0u32); out.halfedge_capacity()];
    let mut entries: Vec<(usize, f64)> = Vec::with_capacity(3 * out.halfedge_capacity());
    let mut sources: Vec<(usize, f64)> = Vec::with_capacity(3);
    for f in out.faces() {
        let g = source[f.index()];
        let corners = out.face_corners(f);
        let points = corners.map(|h| out.position(out.to_vertex(h)));
        // The side of the seams the face is on, found only when a corner needs it.
        let mut side_found = false;
        let mut on_side = |k: u32, side: &mut Side| {
            if k == g {
                return true;
            }
            if !side_found {
                side_found = true;
                let c = [0, 1, 2].map(|i| (points[0][i] + points[1][i] + points[2][i]) / 3.0);
                let r = points
                    .iter()
                    .map(|&p| {
                        let d = sub(p, c);
                        dot(d, d)
                    })
                    .fold(0.0, f64::max)
                    .sqrt();
                side.find(input, surf, seam, g, c, 1.5 * r + 1e-12 * (1.0 + r));
            }
            side.contains(k)
        };
        for (h, p) in corners.into_iter().zip(points) {
            sources.clear();
            match loc[out.to_vertex(h).index()] {
                Location::Face(k, w) if on_side(k, &mut side) => {
                    for (hk, w) in input.face_corners(FaceId(k)).into_iter().zip(w) {
                        sources.push((hk.index(), w));
                    }
                }
                Location::Vertex(u) => {
                    let found = corner_at(g, u).or_else(|| {
                        input
                            .vertex_faces(VertexId(u))
                            .find(|k| on_side(k.0, &mut side))
                            .and_then(|k| corner_at(k.0, u))
                    });
                    match found {
                        Some(hk) => sources.push((hk.index(), 1.0)),
                        None => clamped(g, p, &mut sources),
                    }
                }
                Location::Segment(s, t) => {
                    let [a, b] = surf.chains.seg[s as usize];
                    let face = input.find_halfedge(VertexId(a), VertexId(b)).and_then(|e| {
                        let faces = [e, e.twin()].map(|k| input.face(k));
                        // The source face itself first, else the one on its side.
                        faces.into_iter().flatten().find(|k| k.0 == g).or_else(|| {
                            faces
                                .into_iter()
                                .flatten()
                                .find(|k| on_side(k.0, &mut side))
                        })
                    });
                    match face.and_then(|k| Some((corner_at(k.0, a)?, corner_at(k.0, b)?))) {
                        Some((ca, cb)) => {
                            sources.push((ca.index(), 1.0 - t));
                            sources.push((cb.index(), t));
                        }
                        None => clamped(g, p, &mut sources),
                    }
                }
                Location::Face(..) => clamped(g, p, &mut sources),
            }
            sources.retain(|&(_, w)| w != 0.0);
            span[h.index()] = (entries.len() as u32, sources.len() as u32);
            entries.extend_from_slice(&sources);
        }
    }
    for &(start, len) in &span {
        if len == 0 {
            input_corners.push_default();
        } else {
            input_corners.push_from(&entries[start as usize..(start + len) as usize]);
        }
    }
    let keep: Vec<u32> = (base..base + out.halfedge_capacity())
        .map(|i| i as u32)
        .collect();
    input_corners.gather(&keep);
    input_corners
}
