//! The half-edge mesh: structure-of-arrays connectivity, accessors and circulators.
//!
//! See `ARCHITECTURE.md` for the conventions: edge `e` owns halfedges `2e` and `2e + 1`; a
//! halfedge stores the vertex it points *to*; a boundary halfedge has no face; a face corner is
//! the halfedge of the face pointing to the corner's vertex.
//!
//! ```
//! use meshcore::{Mesh, VertexId};
//! let mesh = Mesh::from_triangles(
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
//!     &[[0, 1, 2], [2, 1, 3]],
//! )
//! .unwrap();
//! let mut ring: Vec<VertexId> = mesh.vertex_neighbors(VertexId(1)).collect();
//! ring.sort();
//! assert_eq!(ring, vec![VertexId(0), VertexId(2), VertexId(3)]);
//! assert!(mesh.is_boundary_vertex(VertexId(1)));
//! ```

use crate::attributes::Attributes;
use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};

/// A triangle mesh in half-edge form with per-vertex, per-face and per-corner attributes.
#[derive(Clone, Debug)]
pub struct Mesh {
    // Per halfedge.
    pub(crate) he_next: Vec<HalfedgeId>,
    pub(crate) he_prev: Vec<HalfedgeId>,
    pub(crate) he_to: Vec<VertexId>,
    pub(crate) he_face: Vec<FaceId>,
    // Per vertex.
    pub(crate) v_out: Vec<HalfedgeId>,
    pub(crate) positions: Vec<[f64; 3]>,
    pub(crate) v_deleted: Vec<bool>,
    // Per edge.
    pub(crate) e_deleted: Vec<bool>,
    // Per face.
    pub(crate) f_halfedge: Vec<HalfedgeId>,
    pub(crate) f_deleted: Vec<bool>,
    // Live counts.
    pub(crate) live_vertices: usize,
    pub(crate) live_edges: usize,
    pub(crate) live_faces: usize,
    // Attributes.
    pub(crate) vertex_attrs: Attributes,
    pub(crate) face_attrs: Attributes,
    pub(crate) corner_attrs: Attributes,
}

impl Default for Mesh {
    fn default() -> Self {
        Self::new()
    }
}

impl Mesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Mesh {
            he_next: Vec::new(),
            he_prev: Vec::new(),
            he_to: Vec::new(),
            he_face: Vec::new(),
            v_out: Vec::new(),
            positions: Vec::new(),
            v_deleted: Vec::new(),
            e_deleted: Vec::new(),
            f_halfedge: Vec::new(),
            f_deleted: Vec::new(),
            live_vertices: 0,
            live_edges: 0,
            live_faces: 0,
            vertex_attrs: Attributes::with_len(0),
            face_attrs: Attributes::with_len(0),
            corner_attrs: Attributes::with_len(0),
        }
    }

    // ----- counts -----

    /// Number of live vertices.
    pub fn n_vertices(&self) -> usize {
        self.live_vertices
    }
    /// Number of live edges.
    pub fn n_edges(&self) -> usize {
        self.live_edges
    }
    /// Number of live halfedges (twice the edges).
    pub fn n_halfedges(&self) -> usize {
        2 * self.live_edges
    }
    /// Number of live faces.
    pub fn n_faces(&self) -> usize {
        self.live_faces
    }
    /// Number of vertex slots, deleted ones included (the length of per-vertex arrays).
    pub fn vertex_capacity(&self) -> usize {
        self.positions.len()
    }
    /// Number of edge slots, deleted ones included.
    pub fn edge_capacity(&self) -> usize {
        self.e_deleted.len()
    }
    /// Number of halfedge slots, deleted ones included (the length of per-corner arrays).
    pub fn halfedge_capacity(&self) -> usize {
        self.he_to.len()
    }
    /// Number of face slots, deleted ones included.
    pub fn face_capacity(&self) -> usize {
        self.f_halfedge.len()
    }
    /// Whether the mesh holds deleted slots that `compact()` would remove.
    pub fn has_garbage(&self) -> bool {
        self.live_vertices != self.vertex_capacity()
            || self.live_edges != self.edge_capacity()
            || self.live_faces != self.face_capacity()
    }

    // ----- element iteration -----

    /// Live vertices in index order.
    pub fn vertices(&self) -> impl Iterator<Item = VertexId> + '_ {
        (0..self.vertex_capacity())
            .filter(|&i| !self.v_deleted[i])
            .map(VertexId::from_index)
    }
    /// Live edges in index order.
    pub fn edges(&self) -> impl Iterator<Item = EdgeId> + '_ {
        (0..self.edge_capacity())
            .filter(|&i| !self.e_deleted[i])
            .map(EdgeId::from_index)
    }
    /// Live halfedges in index order.
    pub fn halfedges(&self) -> impl Iterator<Item = HalfedgeId> + '_ {
        (0..self.halfedge_capacity())
            .filter(|&i| !self.e_deleted[i >> 1])
            .map(HalfedgeId::from_index)
    }
    /// Live faces in index order.
    pub fn faces(&self) -> impl Iterator<Item = FaceId> + '_ {
        (0..self.face_capacity())
            .filter(|&i| !self.f_deleted[i])
            .map(FaceId::from_index)
    }

    // ----- liveness -----

    /// Whether `v` names a live vertex.
    pub fn is_valid_vertex(&self, v: VertexId) -> bool {
        v.index() < self.vertex_capacity() && !self.v_deleted[v.index()]
    }
    /// Whether `e` names a live edge.
    pub fn is_valid_edge(&self, e: EdgeId) -> bool {
        e.index() < self.edge_capacity() && !self.e_deleted[e.index()]
    }
    /// Whether `h` names a live halfedge.
    pub fn is_valid_halfedge(&self, h: HalfedgeId) -> bool {
        h.is_valid() && self.is_valid_edge(h.edge())
    }
    /// Whether `f` names a live face.
    pub fn is_valid_face(&self, f: FaceId) -> bool {
        f.index() < self.face_capacity() && !self.f_deleted[f.index()]
    }

    // ----- halfedge navigation (handles must be live) -----

    /// The next halfedge around the same face or boundary loop.
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        self.he_next[h.index()]
    }
    /// The previous halfedge around the same face or boundary loop.
    #[inline]
    pub fn prev(&self, h: HalfedgeId) -> HalfedgeId {
        self.he_prev[h.index()]
    }
    /// The vertex `h` points to.
    #[inline]
    pub fn to_vertex(&self, h: HalfedgeId) -> VertexId {
        self.he_to[h.index()]
    }
    /// The vertex `h` starts from.
    #[inline]
    pub fn from_vertex(&self, h: HalfedgeId) -> VertexId {
        self.he_to[h.twin().index()]
    }
    /// The face of `h`, or `None` on a boundary halfedge.
    #[inline]
    pub fn face(&self, h: HalfedgeId) -> Option<FaceId> {
        let f = self.he_face[h.index()];
        f.is_valid().then_some(f)
    }
    /// Whether `h` is a boundary halfedge (has no face).
    #[inline]
    pub fn is_boundary_halfedge(&self, h: HalfedgeId) -> bool {
        !self.he_face[h.index()].is_valid()
    }
    /// One outgoing halfedge of `v` (a boundary one if `v` is on the boundary), or `None` for an
    /// isolated vertex.
    #[inline]
    pub fn vertex_halfedge(&self, v: VertexId) -> Option<HalfedgeId> {
        let h = self.v_out[v.index()];
        h.is_valid().then_some(h)
    }
    /// The halfedge of face `f` whose target is the face's first corner.
    #[inline]
    pub fn face_halfedge(&self, f: FaceId) -> HalfedgeId {
        self.f_halfedge[f.index()]
    }
    /// The three corner halfedges of `f`, in the order of [`Mesh::face_vertices`].
    #[inline(always)]
    pub fn face_corners(&self, f: FaceId) -> [HalfedgeId; 3] {
        let h0 = self.f_halfedge[f.index()];
        let h1 = self.next(h0);
        [h0, h1, self.next(h1)]
    }
    /// The three vertices of `f` in winding order.
    #[inline(always)]
    pub fn face_vertices(&self, f: FaceId) -> [VertexId; 3] {
        let [a, b, c] = self.face_corners(f);
        [self.to_vertex(a), self.to_vertex(b), self.to_vertex(c)]
    }
    /// The two vertices of `e` (from and to of its halfedge `2e`).
    #[inline]
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = e.halfedge(0);
        [self.from_vertex(h), self.to_vertex(h)]
    }
    /// Whether `e` lies on the boundary (one of its halfedges has no face).
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        self.is_boundary_halfedge(e.halfedge(0)) || self.is_boundary_halfedge(e.halfedge(1))
    }
    /// Whether `v` is on the boundary (isolated vertices count as boundary).
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        match self.vertex_halfedge(v) {
            None => true,
            Some(h) => self.is_boundary_halfedge(h),
        }
    }
    /// Whether `v` has no incident edge.
    pub fn is_isolated(&self, v: VertexId) -> bool {
        !self.v_out[v.index()].is_valid()
    }
    /// Number of edges incident to `v`.
    pub fn valence(&self, v: VertexId) -> usize {
        self.outgoing_halfedges(v).count()
    }

    /// The halfedge from `a` to `b`, if the edge exists.
    pub fn find_halfedge(&self, a: VertexId, b: VertexId) -> Option<HalfedgeId> {
        if !self.is_valid_vertex(a) {
            return None;
        }
        self.outgoing_halfedges(a).find(|&h| self.to_vertex(h) == b)
    }

    /// The corner of face `f` at vertex `v` (the halfedge of `f` pointing to `v`).
    pub fn corner(&self, f: FaceId, v: VertexId) -> Option<HalfedgeId> {
        self.face_corners(f)
            .into_iter()
            .find(|&h| self.to_vertex(h) == v)
    }

    // ----- circulators -----

    /// The outgoing halfedges of `v`, rotating around it; empty for an isolated vertex.
    pub fn outgoing_halfedges(&self, v: VertexId) -> OutgoingHalfedges<'_> {
        let start = self.v_out[v.index()];
        // twin(prev(h)) is the next outgoing halfedge, turning clockwise.
        HalfedgeCycle {
            mesh: self,
            start,
            current: start,
            guard: self.halfedge_capacity() + 1,
            step: |m, h| m.prev(h).twin(),
        }
    }
    /// The neighbouring vertices of `v` (one per incident edge).
    pub fn vertex_neighbors(&self, v: VertexId) -> impl Iterator<Item = VertexId> + '_ {
        self.outgoing_halfedges(v).map(move |h| self.to_vertex(h))
    }
    /// The faces around `v`.
    pub fn vertex_faces(&self, v: VertexId) -> impl Iterator<Item = FaceId> + '_ {
        self.outgoing_halfedges(v).filter_map(move |h| self.face(h))
    }
    /// The halfedges of the face or boundary loop containing `h`, starting at `h`.
    pub fn loop_halfedges(&self, h: HalfedgeId) -> LoopHalfedges<'_> {
        HalfedgeCycle {
            mesh: self,
            start: h,
            current: h,
            guard: self.halfedge_capacity() + 1,
            step: |m, h| m.next(h),
        }
    }

    // ----- geometry -----

    /// All vertex positions, indexed by vertex index (deleted slots included).
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }
    /// All vertex positions, mutable.
    pub fn positions_mut(&mut self) -> &mut [[f64; 3]] {
        &mut self.positions
    }
    /// The position of `v`.
    #[inline]
    pub fn position(&self, v: VertexId) -> [f64; 3] {
        self.positions[v.index()]
    }
    /// Moves `v`.
    pub fn set_position(&mut self, v: VertexId, p: [f64; 3]) {
        self.positions[v.index()] = p;
    }

    // ----- attributes -----

    /// Per-vertex attributes.
    pub fn vertex_attributes(&self) -> &Attributes {
        &self.vertex_attrs
    }
    /// Per-vertex attributes, mutable.
    pub fn vertex_attributes_mut(&mut self) -> &mut Attributes {
        &mut self.vertex_attrs
    }
    /// Per-face attributes.
    pub fn face_attributes(&self) -> &Attributes {
        &self.face_attrs
    }
    /// Per-face attributes, mutable.
    pub fn face_attributes_mut(&mut self) -> &mut Attributes {
        &mut self.face_attrs
    }
    /// Per-corner attributes, indexed by halfedge index (boundary halfedges hold defaults).
    pub fn corner_attributes(&self) -> &Attributes {
        &self.corner_attrs
    }
    /// Per-corner attributes, mutable.
    pub fn corner_attributes_mut(&mut self) -> &mut Attributes {
        &mut self.corner_attrs
    }

    /// A compacted copy of the geometry as arrays: live vertices in index order and the faces
    /// re-indexed into them.
    pub fn to_triangles(&self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let mut remap = vec![u32::MAX; self.vertex_capacity()];
        let mut positions = Vec::with_capacity(self.n_vertices());
        for v in self.vertices() {
            remap[v.index()] = positions.len() as u32;
            positions.push(self.position(v));
        }
        let faces = self
            .faces()
            .map(|f| self.face_vertices(f).map(|v| remap[v.index()]))
            .collect();
        (positions, faces)
    }

    // ----- crate-internal element creation -----

    pub(crate) fn new_vertex_raw(&mut self, p: [f64; 3]) -> VertexId {
        let v = VertexId::from_index(self.positions.len());
        self.positions.push(p);
        self.v_out.push(HalfedgeId::INVALID);
        self.v_deleted.push(false);
        self.live_vertices += 1;
        v
    }

    /// Creates an edge from `a` to `b` (halfedge `2e` points to `b`) with unlinked halfedges.
    pub(crate) fn new_edge_raw(&mut self, a: VertexId, b: VertexId) -> HalfedgeId {
        let h = HalfedgeId::from_index(self.he_to.len());
        self.he_to.push(b);
        self.he_to.push(a);
        self.he_next.extend([HalfedgeId::INVALID; 2]);
        self.he_prev.extend([HalfedgeId::INVALID; 2]);
        self.he_face.extend([FaceId::INVALID; 2]);
        self.e_deleted.push(false);
        self.live_edges += 1;
        self.corner_attrs.push_default();
        self.corner_attrs.push_default();
        h
    }

    pub(crate) fn new_face_raw(&mut self, h: HalfedgeId) -> FaceId {
        let f = FaceId::from_index(self.f_halfedge.len());
        self.f_halfedge.push(h);
        self.f_deleted.push(false);
        self.live_faces += 1;
        f
    }

    #[inline]
    pub(crate) fn link(&mut self, a: HalfedgeId, b: HalfedgeId) {
        self.he_next[a.index()] = b;
        self.he_prev[b.index()] = a;
    }

    /// Points `v`'s outgoing halfedge at a boundary halfedge if it has one (keeps it otherwise);
    /// marks it isolated when it has no live outgoing halfedge.
    pub(crate) fn adjust_outgoing(&mut self, v: VertexId) {
        if let Some(h) = self
            .outgoing_halfedges(v)
            .find(|&h| self.is_boundary_halfedge(h))
        {
            self.v_out[v.index()] = h;
        }
    }
}

/// Iterator over a cycle of halfedges: the outgoing halfedges around a vertex
/// ([`Mesh::outgoing_halfedges`]) or a face / boundary loop ([`Mesh::loop_halfedges`]).
/// It stops when the cycle returns to its start, and after at most as many steps as the mesh has
/// halfedge slots, so even a corrupted mesh never loops forever.
pub struct HalfedgeCycle<'a> {
    mesh: &'a Mesh,
    start: HalfedgeId,
    current: HalfedgeId,
    guard: usize,
    step: fn(&Mesh, HalfedgeId) -> HalfedgeId,
}

/// The outgoing halfedges of a vertex (see [`Mesh::outgoing_halfedges`]).
pub type OutgoingHalfedges<'a> = HalfedgeCycle<'a>;
/// A face cycle or boundary loop (see [`Mesh::loop_halfedges`]).
pub type LoopHalfedges<'a> = HalfedgeCycle<'a>;

impl Iterator for HalfedgeCycle<'_> {
    type Item = HalfedgeId;
    fn next(&mut self) -> Option<HalfedgeId> {
        if !self.current.is_valid() || self.guard == 0 {
            return None;
        }
        self.guard -= 1;
        let h = self.current;
        let n = (self.step)(self.mesh, h);
        self.current = if n == self.start {
            HalfedgeId::INVALID
        } else {
            n
        };
        Some(h)
    }
}
