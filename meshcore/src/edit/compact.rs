//! Compaction: removing tombstones and renumbering every handle and attribute.

use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;

/// Old -> new handle maps returned by [`Mesh::compact`]; deleted elements map to `INVALID`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CompactionMaps {
    /// Old vertex index -> new vertex.
    pub vertices: Vec<VertexId>,
    /// Old edge index -> new edge (halfedge `2e + i` maps to `2 * new + i`).
    pub edges: Vec<EdgeId>,
    /// Old face index -> new face.
    pub faces: Vec<FaceId>,
}

impl CompactionMaps {
    /// The new handle of an old halfedge.
    pub fn halfedge(&self, h: HalfedgeId) -> HalfedgeId {
        let e = self.edges[h.edge().index()];
        if e.is_valid() {
            e.halfedge(h.0 & 1)
        } else {
            HalfedgeId::INVALID
        }
    }
}

fn keep_list(deleted: &[bool]) -> (Vec<u32>, Vec<u32>) {
    let mut keep = Vec::with_capacity(deleted.len());
    let mut map = vec![u32::MAX; deleted.len()];
    for (i, &d) in deleted.iter().enumerate() {
        if !d {
            map[i] = keep.len() as u32;
            keep.push(i as u32);
        }
    }
    (keep, map)
}

impl Mesh {
    /// Removes deleted elements, renumbering the live ones in their current order, and compacts
    /// every attribute column with them. Returns the old -> new maps.
    ///
    /// ```
    /// use meshcore::{FaceId, Mesh};
    /// let mut m = Mesh::from_triangles(
    ///     vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
    ///     &[[0, 1, 2], [2, 1, 3]],
    /// )
    /// .unwrap();
    /// m.delete_face(FaceId(0)).unwrap();
    /// m.delete_isolated_vertices();
    /// let maps = m.compact();
    /// assert_eq!(maps.faces[1], FaceId(0));
    /// assert!(!maps.vertices[0].is_valid());
    /// assert_eq!(m.vertex_capacity(), 3);
    /// m.validate().unwrap();
    /// ```
    pub fn compact(&mut self) -> CompactionMaps {
        let (v_keep, v_map) = keep_list(&self.v_deleted);
        let (e_keep, e_map) = keep_list(&self.e_deleted);
        let (f_keep, f_map) = keep_list(&self.f_deleted);
        let h_keep: Vec<u32> = e_keep.iter().flat_map(|&e| [2 * e, 2 * e + 1]).collect();
        let map_h = |h: HalfedgeId| -> HalfedgeId {
            if !h.is_valid() {
                return h;
            }
            let e = e_map[h.edge().index()];
            if e == u32::MAX {
                HalfedgeId::INVALID
            } else {
                HalfedgeId(2 * e + (h.0 & 1))
            }
        };
        let map_v = |v: VertexId| {
            if v.is_valid() {
                VertexId(v_map[v.index()])
            } else {
                v
            }
        };
        let map_f = |f: FaceId| {
            if f.is_valid() {
                FaceId(f_map[f.index()])
            } else {
                f
            }
        };

        self.he_next = h_keep
            .iter()
            .map(|&h| map_h(self.he_next[h as usize]))
            .collect();
        self.he_prev = h_keep
            .iter()
            .map(|&h| map_h(self.he_prev[h as usize]))
            .collect();
        self.he_to = h_keep
            .iter()
            .map(|&h| map_v(self.he_to[h as usize]))
            .collect();
        self.he_face = h_keep
            .iter()
            .map(|&h| map_f(self.he_face[h as usize]))
            .collect();
        self.v_out = v_keep
            .iter()
            .map(|&v| map_h(self.v_out[v as usize]))
            .collect();
        self.positions = v_keep.iter().map(|&v| self.positions[v as usize]).collect();
        self.f_halfedge = f_keep
            .iter()
            .map(|&f| map_h(self.f_halfedge[f as usize]))
            .collect();
        self.v_deleted = vec![false; v_keep.len()];
        self.e_deleted = vec![false; e_keep.len()];
        self.f_deleted = vec![false; f_keep.len()];
        self.vertex_attrs.gather(&v_keep);
        self.face_attrs.gather(&f_keep);
        self.corner_attrs.gather(&h_keep);

        CompactionMaps {
            vertices: v_map.into_iter().map(VertexId).collect(),
            edges: e_map.into_iter().map(EdgeId).collect(),
            faces: f_map.into_iter().map(FaceId).collect(),
        }
    }
}
