//! The last pass: faces that are flat by the [degeneracy test](crate::degeneracy) (with its
//! default tolerance) are removed by a flip or a collapse that moves no vertex.
//!
//! Projection can make such faces: it may put two neighbours on the same point of an input
//! line, or three vertices on one input edge. Each edit made here removes at least one flat
//! face and makes none (every new face passes the test), so the pass ends. Flips and
//! collapses move no vertex (a collapse keeps the kept vertex where it is); the last resort
//! moves a free vertex from an input edge into an input face it touches, to a point of that
//! face, so every vertex stays on the input surface.

use super::passes::{Kind, Remesher};
use super::surface::{Location, NONE};
use crate::degeneracy::AreaTolerance;
use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::vector::{area_vector, dist2, dot};
use rayon::prelude::*;

/// What the flat-face pass did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct FlatFaces {
    /// Flips and collapses made.
    pub(crate) removals: usize,
    /// Flat faces left (no allowed edit removes them).
    pub(crate) left: usize,
}

fn is_flat(p: [[f64; 3]; 3]) -> bool {
    AreaTolerance::default().is_degenerate(p[0], p[1], p[2])
}

impl Remesher<'_> {
    fn face_is_flat(&self, f: FaceId) -> bool {
        self.mesh.is_valid_face(f) && is_flat(self.mesh.face_vertices(f).map(|v| self.pos(v)))
    }

    /// Flips `e` when it is an unconstrained interior edge, not frozen, and both new faces are
    /// oriented like the old pair and not flat.
    fn flip_unflattens(&mut self, e: EdgeId) -> bool {
        if self.is_constrained(e) {
            return false;
        }
        let m = &self.mesh;
        let h = e.halfedge(0);
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        // A vertex left with two edges inside the mesh would double a triangle.
        let spare = |v: VertexId| m.valence(v) > 3 || m.is_boundary_vertex(v);
        if (self.locked[a.index()] && self.locked[b.index()]) || !spare(a) || !spare(b) {
            return false;
        }
        let c = m.to_vertex(m.next(h));
        let d = m.to_vertex(m.next(h.twin()));
        let [pa, pb, pc, pd] = [a, b, c, d].map(|v| self.pos(v));
        let old = {
            let x = area_vector([pa, pb, pc]);
            let y = area_vector([pb, pa, pd]);
            [x[0] + y[0], x[1] + y[1], x[2] + y[2]]
        };
        let (f1, f2) = ([pa, pd, pc], [pb, pc, pd]);
        let (n1, n2) = (area_vector(f1), area_vector(f2));
        if !(dot(n1, old) > 0.0 && dot(n2, old) > 0.0 && dot(n1, n2) > 0.0) {
            return false;
        }
        if is_flat(f1) || is_flat(f2) {
            return false;
        }
        self.mesh.flip_edge(e).is_ok()
    }

    /// Collapses the start of `h` into its end (which stays where it is) when the start may go
    /// and no face around it would turn over or be flat.
    fn collapse_unflattens(&mut self, h: HalfedgeId) -> bool {
        let m = &self.mesh;
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        let removable = !self.locked[a.index()]
            && self.kind[a.index()] != Kind::Fixed
            // A boundary vertex only along the boundary: it must stay on the input boundary.
            && (!m.is_boundary_vertex(a) || m.is_boundary_edge(h.edge()));
        if !removable {
            return false;
        }
        let (pa, p) = (self.pos(a), self.pos(b));
        // Where the two ends meet, the faces around `a` keep their shape.
        if pa != p {
            for g in m.outgoing_halfedges(a) {
                if m.is_boundary_halfedge(g) {
                    continue;
                }
                let (w, y) = (m.to_vertex(g), m.to_vertex(m.next(g)));
                if w == b || y == b {
                    continue;
                }
                let (pw, py) = (self.pos(w), self.pos(y));
                let after = [p, pw, py];
                if dot(area_vector([pa, pw, py]), area_vector(after)) <= 0.0 || is_flat(after) {
                    return false;
                }
            }
        }
        self.collapse_at(h, 1.0)
    }

    /// Moves free vertex `v` from an edge or a corner of the input faces into one of the input
    /// faces it lies on, towards the face's centroid, when no face around `v` is flat or turned
    /// over there; returns whether it did. The new location is exact: the vertex stays on the
    /// input surface.
    fn nudge_into_face(&mut self, v: VertexId) -> bool {
        if self.locked[v.index()] || self.kind[v.index()] != Kind::Free {
            return false;
        }
        let surf = self.surf;
        let mut candidates: Vec<u32> = match self.loc[v.index()] {
            Location::Face(f, w) if w.contains(&0.0) => {
                let mut c = vec![f];
                c.extend(
                    surf.neighbours.across[f as usize]
                        .iter()
                        .filter(|&&g| g != NONE),
                );
                for (k, &x) in surf.faces[f as usize].iter().enumerate() {
                    if w[k] == 1.0 {
                        c.extend_from_slice(surf.neighbours.faces_around.get(x as usize));
                    }
                }
                c
            }
            Location::Vertex(x) => surf.neighbours.faces_around.get(x as usize).to_vec(),
            _ => return false,
        };
        candidates.sort_unstable();
        candidates.dedup();
        let m = &self.mesh;
        let p = self.pos(v);
        // Per face around `v`: its other two vertices and the orientation it must keep (its
        // own, or for a flat face that of the face across its edge opposite `v`, else the
        // fan's).
        let fan: Vec<(VertexId, VertexId, Option<[f64; 3]>)> = m
            .outgoing_halfedges(v)
            .filter(|&g| !m.is_boundary_halfedge(g))
            .map(|g| {
                let opposite = m.next(g);
                let (w, y) = (m.to_vertex(g), m.to_vertex(opposite));
                let own = [p, self.pos(w), self.pos(y)];
                let across = m
                    .face(opposite.twin())
                    .map(|f| m.face_vertices(f).map(|x| self.pos(x)));
                let side = if !is_flat(own) {
                    Some(area_vector(own))
                } else {
                    across.filter(|t| !is_flat(*t)).map(area_vector)
                };
                (w, y, side)
            })
            .collect();
        let normal = fan.iter().fold([0.0; 3], |n, &(w, y, _)| {
            let a = area_vector([p, self.pos(w), self.pos(y)]);
            [n[0] + a[0], n[1] + a[1], n[2] + a[2]]
        });
        // On the input surface to rounding.
        let on = (1e-9 * self.size[v.index()]).powi(2);
        for g in candidates {
            let (b, d) = surf.face_closest(p, g);
            if d > on {
                continue;
            }
            for s in [0.5, 0.25, 0.125] {
                let w = b.map(|x| (1.0 - s) * x + s / 3.0);
                let loc = Location::Face(g, w);
                let q = surf.point(loc);
                let fits = fan.iter().all(|&(w, y, side)| {
                    let after = [q, self.pos(w), self.pos(y)];
                    dot(area_vector(after), side.unwrap_or(normal)) > 0.0 && !is_flat(after)
                });
                if fits {
                    self.mesh.positions[v.index()] = q;
                    self.loc[v.index()] = loc;
                    self.size[v.index()] = surf.size_at(loc, self.target);
                    return true;
                }
            }
        }
        false
    }

    /// Removes one flat face `f` by a flip of one of its edges (the longest first), else by a
    /// collapse of one of them (the shortest first, either way), else by moving one of its free
    /// vertices into an input face; returns whether it did.
    fn unflatten(&mut self, f: FaceId) -> bool {
        let corners = self.mesh.face_corners(f);
        // The halfedges of f, by length.
        let mut sides = corners.map(|h| {
            let g = self.mesh.next(h);
            let l = dist2(
                self.pos(self.mesh.from_vertex(g)),
                self.pos(self.mesh.to_vertex(g)),
            );
            (l, g)
        });
        sides.sort_by(|x, y| y.0.total_cmp(&x.0));
        if sides.iter().any(|&(_, g)| self.flip_unflattens(g.edge())) {
            return true;
        }
        if sides
            .iter()
            .rev()
            .any(|&(_, g)| self.collapse_unflattens(g) || self.collapse_unflattens(g.twin()))
        {
            return true;
        }
        let vertices = self.mesh.face_vertices(f);
        vertices.into_iter().any(|v| self.nudge_into_face(v))
    }

    /// Removes the flat faces (see the [module docs](self)).
    pub(crate) fn remove_flat_faces(&mut self) -> FlatFaces {
        let mut flat: Vec<FaceId> = (0..self.mesh.face_capacity() as u32)
            .into_par_iter()
            .map(FaceId)
            .filter(|&f| self.face_is_flat(f))
            .collect();
        let mut removals = 0;
        // A face left now may be removable once a neighbour is gone.
        loop {
            let before = removals;
            flat.retain(|&f| {
                if !self.face_is_flat(f) {
                    return false;
                }
                if self.unflatten(f) {
                    removals += 1;
                }
                self.face_is_flat(f)
            });
            if removals == before || flat.is_empty() {
                break;
            }
        }
        FlatFaces {
            removals,
            left: flat.len(),
        }
    }
}
