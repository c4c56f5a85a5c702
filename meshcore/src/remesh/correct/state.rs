//! The correction's working state: the mesh being edited plus its internal columns (vertex and
//! corner provenance rows, source faces, reference positions, lock flags) kept in plain vectors
//! indexed by element slot. Every edit goes through [`State::split`], [`State::flip`] or
//! [`State::collapse`], which apply the mesh edit and update the columns exactly as the mesh's
//! attribute rules would (midpoint rows for splits, combined rows for collapses, copied corners
//! for flips), without any attribute lookup or allocation per edit.

use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use crate::remesh::provenance::RowArena;
use crate::vector::{dist2, lerp};

/// The most splits any correction makes (about 2e8 new faces, the isotropic remesher's
/// limit too): past it the memory would run out first.
pub(super) const SPLIT_LIMIT: usize = 100_000_000;

/// How many elements the correction will probably add, reserved once up front.
#[derive(Debug, Clone, Copy)]
pub(super) struct Room {
    pub vertices: usize,
    pub edges: usize,
    pub faces: usize,
    /// The most splits the correction may make (see [`CorrectionError::TooManySplits`]).
    ///
    /// [`CorrectionError::TooManySplits`]: super::CorrectionError::TooManySplits
    pub split_cap: usize,
}

impl Default for Room {
    /// No room reserved, no bound on the splits.
    fn default() -> Self {
        Room {
            vertices: 0,
            edges: 0,
            faces: 0,
            split_cap: usize::MAX,
        }
    }
}

impl Room {
    /// A guess from the edges longer than `max_edge`: an edge of length `l` takes
    /// `2^ceil(log2(l / max_edge)) - 1` midpoint splits, and as many again go inside its faces.
    /// A wrong guess costs only a reallocation (reserved memory that is never touched is free).
    pub fn for_splits(mesh: &Mesh, max_edge: f64, max_faces: usize) -> Self {
        let mut splits = 0usize;
        // Sum over edges of 4^k >= (length / max_edge)^2: bounds the faces a split-only
        // refinement of the edge's faces can make.
        let mut area = 0usize;
        let max2 = max_edge * max_edge;
        for e in mesh.edges() {
            let h = e.halfedge(0);
            let l2 = dist2(
                mesh.positions[mesh.to_vertex(h).index()],
                mesh.positions[mesh.to_vertex(h.twin()).index()],
            );
            if l2 > max2 && l2.is_finite() {
                // 2^k >= l / max_edge, from the binary exponent of (l / max_edge)^2 (a guess).
                let e2 = ((l2 / max2).to_bits() >> 52) as i64 - 1023;
                let k = (e2 / 2 + 1).clamp(1, 12) as u32;
                splits += (1usize << k) - 1;
                area = area.saturating_add(1usize << (2 * k));
            }
        }
        // Capped at two per input edge (like a guess of two per long edge), so an extreme
        // stretch reserves no more than the input's order of memory; the rest grows on demand.
        let v = (2 * splits).min(2 * mesh.n_edges()) + 64;
        Room {
            vertices: v,
            edges: 3 * v,
            faces: 2 * v,
            split_cap: area
                .saturating_add(mesh.n_faces())
                .saturating_mul(64)
                .saturating_add(4096)
                .min(SPLIT_LIMIT)
                .min(max_faces.saturating_sub(mesh.n_faces()) / 2 + 1),
        }
    }
}

fn with_room<T>(mut x: Vec<T>, extra: usize) -> Vec<T> {
    x.reserve_exact(extra);
    x
}

fn copy_slice<T: Copy>(x: &[T], extra: usize) -> Vec<T> {
    let mut out = Vec::with_capacity(x.len() + extra);
    out.extend_from_slice(x);
    out
}

/// A copy of `mesh` whose element arrays have room for `room` more elements.
fn copy_with_room(mesh: &Mesh, room: Room) -> Mesh {
    let (v, e, f) = (room.vertices, room.edges, room.faces);
    Mesh {
        he_next: copy_slice(&mesh.he_next, 2 * e),
        he_prev: copy_slice(&mesh.he_prev, 2 * e),
        he_to: copy_slice(&mesh.he_to, 2 * e),
        he_face: copy_slice(&mesh.he_face, 2 * e),
        v_out: copy_slice(&mesh.v_out, v),
        positions: copy_slice(&mesh.positions, v),
        v_deleted: copy_slice(&mesh.v_deleted, v),
        e_deleted: copy_slice(&mesh.e_deleted, e),
        f_halfedge: copy_slice(&mesh.f_halfedge, f),
        f_deleted: copy_slice(&mesh.f_deleted, f),
        live_vertices: mesh.live_vertices,
        live_edges: mesh.live_edges,
        live_faces: mesh.live_faces,
        vertex_attrs: mesh.vertex_attrs.clone(),
        face_attrs: mesh.face_attrs.clone(),
        corner_attrs: mesh.corner_attrs.clone(),
    }
}

pub(super) struct State {
    pub mesh: Mesh,
    /// Vertex provenance rows over the input vertices.
    pub vrow: RowArena,
    /// Corner provenance rows over the input corners (`3 f + k`), per halfedge slot.
    pub crow: RowArena,
    /// Per face slot: the input face it was cut from.
    pub src_face: Vec<u32>,
    /// Per vertex slot: the reference position (when a reference is given).
    pub reference: Option<Vec<[f64; 3]>>,
    /// Per vertex slot: locked.
    pub locked: Vec<bool>,
    pub any_locked: bool,
    /// Per edge slot: pinned (see `mark_pinned`).
    pub pinned: Vec<bool>,
    /// Splits made so far, and the most allowed (`Room::split_cap`).
    pub splits_done: usize,
    pub split_cap: usize,
    /// Long edges that the last `mark_pinned` released (pinned before, not any more, after
    /// edits took away the face that pinned them): the next seeded `refine` must look at them.
    pub released: Vec<crate::handles::EdgeId>,
    /// Faces the repair passes found folded or tiny and could not fix (with a reference, these
    /// and the faces touched since their check are the only faces that can be invalid, see
    /// `State::invalid_faces_since_rounds`).
    pub unresolved: Vec<FaceId>,
    /// Faces touched since the last `take_touched`, and their marks.
    touched: Vec<FaceId>,
    touched_mark: Vec<bool>,
}

impl State {
    /// The state for `mesh` (compact), with room for `room` more elements reserved once in
    /// the mesh and in every column (a plain clone followed by a reserve would copy each array
    /// twice, and growing by doubling copies it again).
    pub fn new(
        mesh: &Mesh,
        reference: Option<Vec<[f64; 3]>>,
        locked: Vec<bool>,
        n_corners_in: usize,
        room: Room,
    ) -> Self {
        debug_assert!(!mesh.has_garbage());
        debug_assert!(n_corners_in == 3 * mesh.n_faces());
        let (v, e, f) = (room.vertices, room.edges, room.faces);
        let corner_rows = || {
            let mut crow = RowArena::empty(0);
            crow.reserve(mesh.halfedge_capacity() + 2 * e, n_corners_in + 4 * e);
            crow.resize(mesh.halfedge_capacity());
            for f in mesh.faces() {
                for (k, h) in mesh.face_corners(f).into_iter().enumerate() {
                    crow.set_single(h.index(), 3 * f.0 + k as u32);
                }
            }
            crow
        };
        // The copy and the corner rows are independent: built at the same time on large
        // meshes (on small ones waking another thread costs more).
        let (mesh, crow) = if mesh.halfedge_capacity() < super::PARALLEL_ELEMENTS {
            (copy_with_room(mesh, room), corner_rows())
        } else {
            rayon::join(|| copy_with_room(mesh, room), corner_rows)
        };
        let nv = mesh.vertex_capacity();
        let mut vrow = RowArena::identity(0);
        vrow.reserve(nv + v, nv + 3 * v);
        vrow.push_identity(nv);
        let any_locked = locked.iter().any(|&l| l);
        let locked = with_room(
            if locked.is_empty() {
                vec![false; nv]
            } else {
                locked
            },
            v,
        );
        let reference = reference.map(|r| with_room(r, v));
        let mut src_face = Vec::with_capacity(mesh.face_capacity() + f);
        src_face.extend(0..mesh.face_capacity() as u32);
        let mut pinned = Vec::with_capacity(mesh.edge_capacity() + e);
        pinned.resize(mesh.edge_capacity(), false);
        let mut touched_mark = Vec::with_capacity(mesh.face_capacity() + f);
        touched_mark.resize(mesh.face_capacity(), false);
        State {
            vrow,
            crow,
            src_face,
            reference,
            locked,
            any_locked,
            pinned,
            released: Vec::new(),
            unresolved: Vec::new(),
            splits_done: 0,
            split_cap: room.split_cap,
            touched: Vec::with_capacity(mesh.face_capacity() + f),
            touched_mark,
            mesh,
        }
    }

    /// Whether the splits reached `split_cap` (the refinement then stops).
    pub fn split_limit_reached(&self) -> bool {
        self.splits_done >= self.split_cap
    }

    #[inline]
    pub fn is_locked(&self, v: VertexId) -> bool {
        self.locked[v.index()]
    }

    #[inline]
    pub fn position(&self, v: VertexId) -> [f64; 3] {
        self.mesh.positions[v.index()]
    }

    #[inline]
    pub fn edge_length(&self, e: EdgeId) -> f64 {
        self.edge_length2(e).sqrt()
    }

    #[inline]
    pub fn edge_length2(&self, e: EdgeId) -> f64 {
        let h = e.halfedge(0);
        dist2(
            self.position(self.mesh.to_vertex(h)),
            self.position(self.mesh.to_vertex(h.twin())),
        )
    }

    pub fn touch(&mut self, f: FaceId) {
        let i = f.index();
        if i >= self.touched_mark.len() {
            self.touched_mark
                .resize(self.mesh.face_capacity().max(i + 1), false);
        }
        if !self.touched_mark[i] {
            self.touched_mark[i] = true;
            self.touched.push(f);
        }
    }

    /// Whether `f` was touched since the last `take_touched`.
    pub fn is_touched(&self, f: FaceId) -> bool {
        self.touched_mark.get(f.index()).copied().unwrap_or(false)
    }

    /// The faces touched since the last call, in the order they were first touched.
    pub fn take_touched(&mut self) -> Vec<FaceId> {
        let t = std::mem::take(&mut self.touched);
        for f in &t {
            self.touched_mark[f.index()] = false;
        }
        t
    }

    /// The faces touched since the last `take_touched`, in the order they were first touched.
    pub fn touched_faces(&self) -> &[FaceId] {
        &self.touched
    }

    /// Touches every face around `v` and the faces across their edges.
    fn touch_around(&mut self, v: VertexId) {
        let hs: Vec<HalfedgeId> = self.mesh.outgoing_halfedges(v).collect();
        for h in hs {
            for k in [h, self.mesh.next(h), self.mesh.next(self.mesh.next(h))] {
                for side in [k, k.twin()] {
                    if let Some(f) = self.mesh.face(side) {
                        self.touch(f);
                    }
                }
            }
        }
    }

    /// Splits `e` at its midpoint; returns the new vertex.
    pub fn split(&mut self, e: EdgeId) -> Option<VertexId> {
        let m = &self.mesh;
        let h = e.halfedge(0);
        let o = h.twin();
        let f = m.face(h);
        let g = m.face(o);
        let (hn, hp) = (m.next(h), m.prev(h));
        let (on, op) = (m.next(o), m.prev(o));
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        let v = self.mesh.split_edge(e, 0.5).ok()?;
        self.vrow.push_mix(a.index(), b.index(), 0.5);
        if let Some(r) = &mut self.reference {
            let p = lerp(r[a.index()], r[b.index()], 0.5);
            r.push(p);
        }
        self.locked.push(false);
        self.pinned.resize(self.mesh.edge_capacity(), false);
        self.crow.resize(self.mesh.halfedge_capacity());
        let m = &self.mesh;
        if let Some(f) = f {
            let h2 = m.prev(hn);
            let y = m.next(hn);
            let x = y.twin();
            // h2 (m -> b) takes h's old corner at b; h (a -> m) the midpoint of the corners at a
            // and b; x (m -> c) the corner at c; y (c -> m) h's new value.
            self.crow.copy(h2.index(), h.index());
            self.crow.copy(x.index(), hn.index());
            self.crow.mix(h.index(), hp.index(), h2.index(), 0.5);
            self.crow.copy(y.index(), h.index());
            self.src_face.push(self.src_face[f.index()]);
            let f2 = self.mesh.face(h2).unwrap_or(f);
            self.touch(f);
            self.touch(f2);
        }
        let m = &self.mesh;
        if let Some(g) = g {
            let q = m.next(on);
            let pq = q.twin();
            let o2 = m.next(op);
            self.crow.mix(q.index(), o.index(), op.index(), 0.5);
            self.crow.copy(o2.index(), q.index());
            self.crow.copy(pq.index(), on.index());
            self.src_face.push(self.src_face[g.index()]);
            let g2 = self.mesh.face(o2).unwrap_or(g);
            self.touch(g);
            self.touch(g2);
        }
        Some(v)
    }

    /// Flips `e` (the caller has checked it is allowed).
    pub fn flip(&mut self, e: EdgeId) -> bool {
        let h = e.halfedge(0);
        let o = h.twin();
        let (hn, on) = (self.mesh.next(h), self.mesh.next(o));
        if self.mesh.flip_edge(e).is_err() {
            return false;
        }
        self.crow.copy(h.index(), hn.index());
        self.crow.copy(o.index(), on.index());
        for k in [h, o] {
            if let Some(f) = self.mesh.face(k) {
                self.touch(f);
            }
        }
        true
    }

    /// Collapses `h` with the kept vertex at `(1 - t) p0 + t p1`; returns whether it happened.
    pub fn collapse(&mut self, h: HalfedgeId, t: f64) -> bool {
        let m = &self.mesh;
        let o = h.twin();
        let (v0, v1) = (m.from_vertex(h), m.to_vertex(h));
        let f_side = (!m.is_boundary_halfedge(h)).then(|| (m.next(h), m.prev(h)));
        let g_side = (!m.is_boundary_halfedge(o)).then(|| (m.next(o), m.prev(o)));
        if self.mesh.collapse_edge_at(h, t).is_err() {
            return false;
        }
        self.vrow.mix(v1.index(), v0.index(), v1.index(), t);
        if let Some(r) = &mut self.reference {
            r[v1.index()] = lerp(r[v0.index()], r[v1.index()], t);
        }
        if let Some((hn, hp)) = f_side {
            self.crow.copy(hn.index(), hp.twin().index());
        }
        if let Some((on, op)) = g_side {
            self.crow.copy(op.index(), on.twin().index());
        }
        self.touch_around(v1);
        true
    }

    /// Compacts the mesh and every column with it by moving the last live elements into the
    /// deleted slots (see [`Mesh::compact_by_moving`]): work in proportion to what was deleted.
    pub fn compact(&mut self) {
        let moves = self.mesh.compact_by_moving();
        let (n_v, n_f, n_h) = (
            self.mesh.vertex_capacity(),
            self.mesh.face_capacity(),
            self.mesh.halfedge_capacity(),
        );
        fn relocate<T: Copy>(x: &mut Vec<T>, moves: &[(u32, u32)], len: usize) {
            for &(from, to) in moves {
                x[to as usize] = x[from as usize];
            }
            x.truncate(len);
        }
        relocate(&mut self.src_face, &moves.faces, n_f);
        if let Some(r) = &mut self.reference {
            relocate(r, &moves.vertices, n_v);
        }
        relocate(&mut self.locked, &moves.vertices, n_v);
        relocate(&mut self.pinned, &moves.edges, self.mesh.edge_capacity());
        self.vrow.relocate(&moves.vertices, n_v);
        let corner_moves: Vec<(u32, u32)> = moves.halfedges().collect();
        self.crow.relocate(&corner_moves, n_h);
        self.released.clear();
        self.unresolved.clear();
        self.touched.clear();
        self.touched_mark.clear();
        self.touched_mark.resize(n_f, false);
    }
}
