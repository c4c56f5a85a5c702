//! Removal of the faces still folded or tiny after the repairs: each is removed with its
//! neighbourhood (the patch of invalid faces connected to it with 0 to 2 rings around it, else
//! the face alone with its rings) and the hole is filled without new vertices (see
//! `remesh::hole_fill`). A fill face takes the source face of the invalid face it replaces, and
//! each of its corners the corner row of the removed corner at the same vertex.

use super::state::State;
use crate::handles::{FaceId, VertexId};
use crate::remesh::hole_fill::{apply_plan, hopeless_components, plan_hole, MAX_REGION_FACES};
use crate::vector::{area_vector, dot};

impl State {
    /// The invalid faces connected to `seed` through shared vertices (`seed` first, at most
    /// `cap` of them), in breadth-first order.
    fn invalid_patch(&self, seed: FaceId, is_bad: &[bool], cap: usize) -> Vec<FaceId> {
        let mut patch = vec![seed];
        let mut seen = std::collections::BTreeSet::from([seed]);
        let mut at = 0;
        while at < patch.len() && patch.len() < cap {
            let f = patch[at];
            at += 1;
            for v in self.mesh.face_vertices(f) {
                for g in self.mesh.vertex_faces(v) {
                    if is_bad[g.index()] && patch.len() < cap && seen.insert(g) {
                        patch.push(g);
                    }
                }
            }
        }
        patch
    }

    /// Removes the faces around every face still folded or tiny and fills the holes; returns
    /// `(holes filled, faces deleted, unfilled)`. The region removed is the patch of invalid
    /// faces connected to the face (a fold is often many faces wide after the splits) with 0,
    /// 1 or 2 rings around it, else the face alone with its rings.
    pub(super) fn remove_invalid(
        &mut self,
        bad: &[FaceId],
        min_area: f64,
    ) -> (usize, usize, usize) {
        /// The largest patch of invalid faces removed at once.
        const PATCH_CAP: usize = 256;
        let mut is_bad = vec![false; self.mesh.face_capacity()];
        for &f in bad {
            is_bad[f.index()] = true;
        }
        let mut in_failed_patch = vec![false; self.mesh.face_capacity()];
        let mut used = vec![false; self.mesh.vertex_capacity()];
        // Vertices with too many faces for any hole region (the fan of a vertex dragged far
        // away, split many times): every region around them is refused without collecting it.
        let mut fan = vec![0usize; self.mesh.vertex_capacity()];
        for f in self.mesh.faces() {
            for v in self.mesh.face_vertices(f) {
                fan[v.index()] += 1;
            }
        }
        let crowded = |v: VertexId| fan[v.index()] > MAX_REGION_FACES;
        let hopeless = hopeless_components(&self.mesh, min_area);
        let mut plans = Vec::new();
        let mut unfilled = 0;
        for &f in bad {
            if !self.mesh.is_valid_face(f) {
                continue;
            }
            if self.mesh.face_vertices(f).iter().any(|v| used[v.index()]) {
                continue; // inside or next to a region planned already
            }
            if hopeless[self.mesh.face_vertices(f)[0].index()] {
                unfilled += 1; // every plan would fail
                continue;
            }
            let blocked = |v: VertexId| self.is_locked(v) || used[v.index()];
            let valid = |t: [VertexId; 3]| {
                let a = area_vector(t.map(|v| self.position(v)));
                if 0.5 * dot(a, a).sqrt() < min_area {
                    return false;
                }
                match &self.reference {
                    Some(r) => dot(a, area_vector(t.map(|v| r[v.index()]))) > 0.0,
                    None => true,
                }
            };
            // A patch that could not be removed is not tried again from its other faces in
            // this pass (what blocks it only grows): they try their own neighbourhood only.
            let patch = if in_failed_patch[f.index()] {
                vec![f]
            } else {
                self.invalid_patch(f, &is_bad, PATCH_CAP)
            };
            let mut plan = (0..3).find_map(|rings| {
                plan_hole(
                    &self.mesh, &patch, rings, &blocked, &crowded, &valid, min_area,
                )
            });
            if plan.is_none() && patch.len() > 1 {
                for &g in &patch {
                    in_failed_patch[g.index()] = true;
                }
                plan = (0..3).find_map(|rings| {
                    plan_hole(
                        &self.mesh,
                        &[f],
                        rings,
                        &blocked,
                        &crowded,
                        &valid,
                        min_area,
                    )
                });
            }
            match plan {
                Some(p) => {
                    for &g in &p.removed {
                        for v in self.mesh.face_vertices(g) {
                            used[v.index()] = true;
                        }
                    }
                    plans.push(p);
                }
                None => unfilled += 1,
            }
        }
        let deleted = plans.iter().map(|p| p.removed.len()).sum();
        for p in &plans {
            let new_faces = apply_plan(&mut self.mesh, p);
            self.crow.resize(self.mesh.halfedge_capacity());
            self.pinned.resize(self.mesh.edge_capacity(), false);
            let src = self.src_face[p.seed.index()];
            for (&f, corners) in new_faces.iter().zip(&p.fill_corners) {
                for (h, c) in self.mesh.face_corners(f).into_iter().zip(corners) {
                    self.crow.copy(h.index(), c.index());
                }
                self.src_face.push(src);
                self.touch(f);
            }
        }
        (plans.len(), deleted, unfilled)
    }
}
