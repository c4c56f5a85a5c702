//! Outward orientation: the faces of every closed component with a negative signed volume are
//! re-wound by rebuilding the mesh over the same vertex slots; corners and their provenance
//! follow their vertex, and every face keeps its source face.

use super::state::State;
use crate::remesh::provenance::RowArena;
use crate::remesh::rebuild::{rebuild, NewFace};

impl State {
    /// Replaces the (compact) mesh by `faces` over the same vertex slots; face `i` takes the
    /// source face of old face `faces[i].src`, and every corner the corner row of its source.
    fn apply_rebuild(&mut self, faces: &[NewFace]) -> bool {
        let Ok(r) = rebuild(&self.mesh, faces) else {
            return false;
        };
        let mut crow = RowArena::empty(0);
        std::mem::swap(&mut crow, &mut self.crow);
        let old_len = crow.len();
        crow.resize(old_len + 1); // slot old_len: an empty row
        let gather: Vec<u32> = r
            .corner_src
            .iter()
            .map(|&c| if c == u32::MAX { old_len as u32 } else { c })
            .collect();
        crow.gather(&gather);
        self.crow = crow;
        self.src_face = faces
            .iter()
            .map(|f| self.src_face[f.src as usize])
            .collect();
        self.mesh = r.mesh;
        self.pinned = vec![false; self.mesh.edge_capacity()];
        self.take_touched();
        for f in self.mesh.faces().collect::<Vec<_>>() {
            self.touch(f);
        }
        true
    }

    /// The current faces as rebuild entries (the mesh must be compact).
    fn current_faces(&self) -> Vec<NewFace> {
        self.mesh
            .faces()
            .map(|f| NewFace {
                verts: self.mesh.face_vertices(f).map(|v| v.0),
                src: f.0,
                corners: self.mesh.face_corners(f).map(|h| h.0),
            })
            .collect()
    }

    /// Re-winds the faces of closed components with a negative signed volume (`inward`, from
    /// [`inward_faces`](crate::remesh::orient::inward_faces) on the mesh or on the input it was
    /// copied from: same slots); returns the faces re-wound.
    pub(super) fn orient_outward(&mut self, inward: Option<Vec<bool>>) -> usize {
        let Some(inward) = inward else {
            return 0;
        };
        let count = inward.iter().filter(|&&x| x).count();
        let faces: Vec<NewFace> = self
            .current_faces()
            .into_iter()
            .map(|mut f| {
                if inward[f.src as usize] {
                    f.verts.swap(1, 2);
                    f.corners.swap(1, 2);
                }
                f
            })
            .collect();
        if self.apply_rebuild(&faces) {
            count
        } else {
            0
        }
    }
}
