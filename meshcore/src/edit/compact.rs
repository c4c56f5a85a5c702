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

/// The moves made by [`Mesh::compact_by_moving`]: `(old slot, new slot)` for every element
/// that was moved, in the order they were made. Elements not listed kept their slot.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SlotMoves {
    /// Vertex moves.
    pub vertices: Vec<(u32, u32)>,
    /// Edge moves (halfedge `2 old + i` moved to `2 new + i`).
    pub edges: Vec<(u32, u32)>,
    /// Face moves.
    pub faces: Vec<(u32, u32)>,
}

impl SlotMoves {
    /// The halfedge moves implied by the edge moves.
    pub fn halfedges(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.edges
            .iter()
            .flat_map(|&(a, b)| [(2 * a, 2 * b), (2 * a + 1, 2 * b + 1)])
    }
}

/// The moves that fill every deleted slot below the live count with the last live element,
/// front to back; and the live count.
fn fill_moves(deleted: &[bool]) -> (Vec<(u32, u32)>, usize) {
    let mut moves = Vec::new();
    let (mut lo, mut hi) = (0, deleted.len());
    loop {
        while lo < hi && !deleted[lo] {
            lo += 1;
        }
        while hi > lo && deleted[hi - 1] {
            hi -= 1;
        }
        if lo + 1 > hi {
            break;
        }
        // lo is a hole and hi - 1 a live element above it.
        moves.push(((hi - 1) as u32, lo as u32));
        lo += 1;
        hi -= 1;
    }
    (moves, lo)
}

impl Mesh {
    /// Removes deleted elements by moving the last live elements into the deleted slots, and
    /// moves every attribute row with them. Work and memory are proportional to the number of
    /// deleted elements (plus one scan of the deletion flags), not to the mesh size as with
    /// [`Mesh::compact`]; the price is that moved elements change their relative order.
    /// Returns the moves made.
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
    /// let moves = m.compact_by_moving();
    /// assert_eq!(moves.faces, vec![(1, 0)]);
    /// assert_eq!(moves.vertices, vec![(3, 0)]);
    /// assert_eq!(m.position(meshcore::VertexId(0)), [1.0, 1.0, 0.0]);
    /// assert!(!m.has_garbage());
    /// m.validate().unwrap();
    /// ```
    pub fn compact_by_moving(&mut self) -> SlotMoves {
        let (vertex_moves, n_v) = fill_moves(&self.v_deleted);
        let (face_moves, n_f) = fill_moves(&self.f_deleted);
        let (edge_moves, n_e) = fill_moves(&self.e_deleted);
        // Vertices first: their rings are walked through the halfedges, which have not moved.
        for &(from, to) in &vertex_moves {
            let (from, to) = (VertexId(from), VertexId(to));
            let ring: Vec<HalfedgeId> = self.outgoing_halfedges(from).collect();
            for h in ring {
                self.he_to[h.twin().index()] = to;
            }
            self.positions[to.index()] = self.positions[from.index()];
            self.v_out[to.index()] = self.v_out[from.index()];
            self.v_deleted[to.index()] = false;
        }
        // Faces next: their halfedges are found through `next`, which has not moved either.
        for &(from, to) in &face_moves {
            let (from, to) = (from as usize, to as usize);
            let h0 = self.f_halfedge[from];
            let mut h = h0;
            for _ in 0..3 {
                self.he_face[h.index()] = FaceId(to as u32);
                h = self.he_next[h.index()];
            }
            self.f_halfedge[to] = h0;
            self.f_deleted[to] = false;
        }
        for &(from, to) in &edge_moves {
            let moved = |h: HalfedgeId| {
                if h.is_valid() && h.0 >> 1 == from {
                    HalfedgeId(2 * to + (h.0 & 1))
                } else {
                    h
                }
            };
            for k in 0..2 {
                let (old, new) = ((2 * from + k) as usize, (2 * to + k) as usize);
                self.he_next[new] = moved(self.he_next[old]);
                self.he_prev[new] = moved(self.he_prev[old]);
                self.he_to[new] = self.he_to[old];
                self.he_face[new] = self.he_face[old];
            }
            for k in 0..2 {
                let (old, new) = (HalfedgeId(2 * from + k), HalfedgeId(2 * to + k));
                let (next, prev) = (self.he_next[new.index()], self.he_prev[new.index()]);
                self.he_prev[next.index()] = new;
                self.he_next[prev.index()] = new;
                let tail = self.he_to[old.twin().index()];
                if self.v_out[tail.index()] == old {
                    self.v_out[tail.index()] = new;
                }
                let f = self.he_face[new.index()];
                if f.is_valid() && self.f_halfedge[f.index()] == old {
                    self.f_halfedge[f.index()] = new;
                }
            }
            self.e_deleted[to as usize] = false;
        }
        self.positions.truncate(n_v);
        self.v_out.truncate(n_v);
        self.v_deleted.truncate(n_v);
        self.f_halfedge.truncate(n_f);
        self.f_deleted.truncate(n_f);
        self.he_next.truncate(2 * n_e);
        self.he_prev.truncate(2 * n_e);
        self.he_to.truncate(2 * n_e);
        self.he_face.truncate(2 * n_e);
        self.e_deleted.truncate(n_e);
        let moves = SlotMoves {
            vertices: vertex_moves,
            edges: edge_moves,
            faces: face_moves,
        };
        self.vertex_attrs.relocate(&moves.vertices, n_v);
        self.face_attrs.relocate(&moves.faces, n_f);
        let corner_moves: Vec<(u32, u32)> = moves.halfedges().collect();
        self.corner_attrs.relocate(&corner_moves, 2 * n_e);
        moves
    }
}
