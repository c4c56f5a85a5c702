//! Tangential relaxation and projection onto the input surface. Both compute every vertex in
//! parallel from the current positions and apply the results in index order.

use super::passes::{tri_dist2, Kind, Remesher};
use super::surface::Location;
use super::Relaxation;
use crate::degeneracy::AreaTolerance;
use crate::handles::VertexId;
use crate::spatial::ClosestScratch;
use crate::vector::{area_vector, dot};
use rayon::prelude::*;

const MIN_LEN: usize = 256;

/// Barycentric weights without rounding noise: negatives (a few ulps) set to 0, renormalised to
/// sum to 1, so provenance rows are non-negative and row-stochastic.
fn clean_weights(b: [f64; 3]) -> [f64; 3] {
    let c = b.map(|w| w.max(0.0));
    let s = c[0] + c[1] + c[2];
    if s > 0.0 && s.is_finite() {
        c.map(|w| w / s)
    } else {
        [1.0, 0.0, 0.0]
    }
}

impl Remesher<'_> {
    /// The relaxed position of a free vertex, or `None` when it has no faces.
    fn relaxed_free(&self, v: VertexId, how: Relaxation) -> Option<[f64; 3]> {
        let m = &self.mesh;
        let p = self.pos(v);
        let mut normal = [0.0f64; 3];
        let mut centre = [0.0f64; 3];
        let mut weight = 0.0;
        for g in m.outgoing_halfedges(v) {
            let w = m.to_vertex(g);
            let pw = self.pos(w);
            if how == Relaxation::Uniform {
                for k in 0..3 {
                    centre[k] += pw[k];
                }
                weight += 1.0;
            }
            if m.is_boundary_halfedge(g) {
                continue;
            }
            let py = self.pos(m.to_vertex(m.next(g)));
            let n = area_vector([p, pw, py]);
            for k in 0..3 {
                normal[k] += n[k];
            }
            if how == Relaxation::Area {
                let a = dot(n, n).sqrt();
                for k in 0..3 {
                    centre[k] += a * (p[k] + pw[k] + py[k]) / 3.0;
                }
                weight += a;
            }
        }
        let nn = dot(normal, normal).sqrt();
        if !(weight > 0.0 && nn > 0.0 && nn.is_finite()) {
            return None;
        }
        let n = normal.map(|x| x / nn);
        let u = [0, 1, 2].map(|k| centre[k] / weight - p[k]);
        let un = dot(u, n);
        let q = [0, 1, 2].map(|k| p[k] + u[k] - un * n[k]);
        if !q.iter().all(|x| x.is_finite()) {
            return None;
        }
        if self.tolerance.is_finite() {
            // The old position (on the input) must stay near the moved fan.
            let tol = self.tolerance * self.size[v.index()];
            let mut near = f64::INFINITY;
            for g in m.outgoing_halfedges(v) {
                if !m.is_boundary_halfedge(g) {
                    let pw = self.pos(m.to_vertex(g));
                    let py = self.pos(m.to_vertex(m.next(g)));
                    near = near.min(tri_dist2(p, q, pw, py));
                }
            }
            if near > tol * tol {
                return None;
            }
        }
        Some(q)
    }

    /// The relaxed position of a line vertex: the midpoint of its two line neighbours, or `None`
    /// when a face around it would be flat there.
    fn relaxed_line(&self, v: VertexId) -> Option<[f64; 3]> {
        let m = &self.mesh;
        let mut nbrs = [VertexId::INVALID; 2];
        let mut count = 0;
        for g in m.outgoing_halfedges(v) {
            if self.is_constrained(g.edge()) {
                if count < 2 {
                    nbrs[count] = m.to_vertex(g);
                }
                count += 1;
            }
        }
        if count != 2 {
            return None;
        }
        let (a, b) = (self.pos(nbrs[0]), self.pos(nbrs[1]));
        let q = [0, 1, 2].map(|k| 0.5 * (a[k] + b[k]));
        // Where the two neighbours share a face with `v`, the midpoint would flatten it.
        let flattens = m.outgoing_halfedges(v).any(|g| {
            !m.is_boundary_halfedge(g) && {
                let (pw, py) = (self.pos(m.to_vertex(g)), self.pos(m.to_vertex(m.next(g))));
                AreaTolerance::default().is_degenerate(q, pw, py)
            }
        });
        (!flattens).then_some(q)
    }

    /// Whether placing `v` at `p` would bring it within a twentieth of the target length of a
    /// neighbour.
    fn too_close(&self, v: VertexId, p: [f64; 3]) -> bool {
        let m = &self.mesh;
        m.outgoing_halfedges(v).any(|g| {
            let w = m.to_vertex(g);
            let lo = 0.05 * self.edge_target(v, w);
            let d = crate::vector::sub(p, self.pos(w));
            dot(d, d) < lo * lo
        })
    }

    /// Whether `p`, on input segment `s`, is within a twentieth of the target length of an
    /// end of `s` where the chain ends (a fixed vertex, which never moves from its input
    /// position).
    fn near_fixed_end(&self, v: VertexId, s: u32, p: [f64; 3]) -> bool {
        let chains = &self.surf.chains;
        let lo = 0.05 * self.size[v.index()];
        (0..2).any(|k| {
            chains.nb[s as usize][k] == super::surface::NONE && {
                let e = chains.seg[s as usize][k];
                let d = crate::vector::sub(p, self.surf.positions[e as usize]);
                dot(d, d) < lo * lo
            }
        })
    }

    /// One tangential relaxation pass.
    pub(crate) fn relax(&mut self, how: Relaxation) {
        let moved: Vec<Option<[f64; 3]>> = (0..self.mesh.vertex_capacity())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map(|i| {
                let v = VertexId(i as u32);
                if self.mesh.v_deleted[i] || self.mesh.is_isolated(v) {
                    return None;
                }
                match self.kind[i] {
                    Kind::Free => self.relaxed_free(v, how),
                    Kind::Slide(_) => self.relaxed_line(v),
                    Kind::Fixed => None,
                }
            })
            .collect();
        for (i, p) in moved.into_iter().enumerate() {
            if let Some(p) = p {
                // Two line vertices between the same two neighbours (where a line folds onto
                // itself) both move to their midpoint: the second one stays.
                let v = VertexId(i as u32);
                if matches!(self.kind[i], Kind::Slide(_)) && self.too_close(v, p) {
                    continue;
                }
                self.mesh.positions[i] = p;
            }
        }
    }

    /// Where a vertex lands on the input, or `None` for a fixed (or deleted) vertex.
    fn locate(&self, i: usize, scratch: &mut ClosestScratch) -> Option<(Kind, Location)> {
        if self.mesh.v_deleted[i] {
            return None;
        }
        let p = self.mesh.positions[i];
        match self.kind[i] {
            Kind::Fixed => None,
            _ if !p.iter().all(|x| x.is_finite()) => None,
            Kind::Free => {
                let hint = self.surf.hint_face(self.loc[i]);
                let (mut f, mut b, d) = self.surf.closest_local(p, hint);
                // A walk that ends far from the surface may have stopped in a local minimum:
                // confirm with the BVH (bounded by what the walk found).
                let far = 0.25 * self.size[i];
                if d > far * far {
                    (f, b) = self.surf.closest_from(p, f, scratch);
                }
                Some((Kind::Free, Location::Face(f, clean_weights(b))))
            }
            Kind::Slide(s) => {
                let (s, t, _, _) =
                    self.surf
                        .chains
                        .closest_along(&self.surf.positions, s, p, self.radius);
                Some((Kind::Slide(s), Location::Segment(s, t)))
            }
        }
    }

    /// Projects every movable vertex onto the input surface (free vertices onto the faces, line
    /// vertices onto their line), recording the location and the sizing there.
    pub(crate) fn project(&mut self) {
        let found: Vec<Option<(Kind, Location)>> = (0..self.mesh.vertex_capacity())
            .into_par_iter()
            .with_min_len(MIN_LEN)
            .map_init(ClosestScratch::new, |scratch, i| self.locate(i, scratch))
            .collect();
        for (i, r) in found.into_iter().enumerate() {
            if let Some((kind, loc)) = r {
                let p = self.surf.point(loc);
                let v = VertexId(i as u32);
                // Two line vertices must not meet (a zigzag line can pull both onto the same
                // point, and a chain that ends at a fixed vertex holds a vertex pulled past it
                // there): stay where the last projection put this one.
                let crowds_line = match (kind, loc) {
                    (Kind::Slide(_), Location::Segment(s, _)) => {
                        self.too_close(v, p) || self.near_fixed_end(v, s, p)
                    }
                    _ => false,
                };
                if crowds_line {
                    self.mesh.positions[i] = self.surf.point(self.loc[i]);
                    continue;
                }
                self.kind[i] = kind;
                self.loc[i] = loc;
                self.mesh.positions[i] = p;
                self.size[i] = self.surf.size_at(loc, self.target);
            }
        }
    }
}
