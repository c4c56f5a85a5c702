//! The paper's topology correction, run after every deformation step: split every edge longer
//! than `max_edge`, resolve folded faces, remove geometrically invalid (tiny) faces, and record
//! the provenance of every output vertex, face and corner.
//!
//! Steps, in order:
//! 1. Outward orientation: a closed component with negative signed volume is re-wound (all its
//!    faces; corners and the corner provenance follow their vertex).
//! 2. Before anything is split, the folded and tiny input faces are repaired as in the rounds
//!    below (flips, then collapses; up to `max_rounds` passes over what the repairs touch). A
//!    folded face split first leaves every sub-face folded, each then repaired on its own:
//!    under noise of one to four mean edges on every vertex of the procedural head that made 6
//!    to 140 times the repairs and left folds; repaired first, none were left.
//! 3. Rounds of: splitting every edge longer than `max_edge` at its midpoint, longest first
//!    (with flips inside one input face that shorten an edge instead of splitting it, see
//!    `refine`); resolving folded faces by a flip when that removes the fold, otherwise by
//!    collapsing the face's shortest edge to its midpoint; removing tiny faces by collapsing
//!    their shortest edge (a needle) or flipping their longest edge (a cap). Only faces touched
//!    by the previous edits are examined again.
//! 4. Faces still folded or tiny are removed with their neighbourhood (a disk: the patch of
//!    invalid faces connected to the face with 0 to 2 rings around it, else the face alone with
//!    its rings; at the border the border edges stay) and the hole is
//!    filled by a constrained Delaunay triangulation of its boundary projected on the best-fit
//!    plane (see `remesh::hole_fill`); no vertex is added. A fill face takes the
//!    face provenance of the invalid face it replaces, and its corner at vertex `v` the corner
//!    provenance of the removed face whose boundary edge ends at `v`. When no fill is possible the
//!    face is left and counted in `holes_unfilled`.
//! 5. A last split pass.
//!
//! Locked vertices are never moved and never part of a flip, a collapse or a removal; an edge
//! between two locked vertices is never split. Vertices move only through what the provenance
//! matrix records: `V_out = P * V_in`.
//!
//! ```
//! use meshcore::remesh::{correct_topology, CorrectionParams};
//! use meshcore::{generate, Mesh};
//! let (v, f) = generate::grid(4, 4);
//! let mesh = Mesh::from_triangles(v, &f).unwrap();
//! let out = correct_topology(&mesh, &CorrectionParams::new(0.6)).unwrap();
//! assert!(out.report.max_edge_out <= 0.6);
//! assert_eq!(out.provenance.rows(), out.mesh.n_vertices());
//! out.mesh.validate().unwrap();
//! ```

mod refine;
mod repair;
mod state;

use super::hole_fill::{apply_plan, hopeless_components, plan_hole, MAX_REGION_FACES};
use super::orient::inward_faces;
use super::provenance::RowArena;
use super::rebuild::{rebuild, NewFace};
use crate::handles::{FaceId, VertexId};
use crate::mesh::Mesh;
use crate::vector::area_vector;
use crate::vector::dot;
use rayon::prelude::*;
use sprs::CsMat;
use state::{Room, State};

/// Parameters of [`correct_topology`].
#[derive(Debug, Clone)]
pub struct CorrectionParams {
    /// The longest edge allowed in the output (the paper's eps).
    pub max_edge: f64,
    /// Vertex positions before the deformation (same vertices as the mesh); folds are judged
    /// against the reference face normals. Without it, against the neighbouring faces.
    pub reference: Option<Vec<[f64; 3]>>,
    /// Per-vertex lock flags (empty: nothing locked). Locked vertices are never moved, flipped
    /// around or collapsed.
    pub locked: Vec<bool>,
    /// A face is tiny when its area is below `area_tolerance * max_edge^2`. Values below
    /// [`DEFAULT_RELATIVE_AREA`](crate::degeneracy::DEFAULT_RELATIVE_AREA) count as that, so
    /// every face the import's default [degeneracy](crate::degeneracy) test calls flat is tiny
    /// once its edges are at most `max_edge`.
    pub area_tolerance: f64,
    /// Rounds of split / fold / tiny-face passes before giving up (what is left is reported).
    pub max_rounds: usize,
    /// The most output faces accepted: the estimate is checked before any work
    /// ([`CorrectionError::TooManyFaces`]), and the splits stop at this many new faces.
    pub max_faces: usize,
}

impl CorrectionParams {
    /// Defaults for a given `max_edge`: no reference, nothing locked, area tolerance 1e-6,
    /// 8 rounds.
    pub fn new(max_edge: f64) -> Self {
        CorrectionParams {
            max_edge,
            reference: None,
            locked: Vec::new(),
            area_tolerance: 1e-6,
            max_rounds: 8,
            max_faces: super::DEFAULT_MAX_FACES,
        }
    }
}

/// What [`correct_topology`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CorrectionReport {
    /// Input vertex count.
    pub vertices_in: usize,
    /// Input face count.
    pub faces_in: usize,
    /// Output vertex count.
    pub vertices_out: usize,
    /// Output face count.
    pub faces_out: usize,
    /// Edge splits.
    pub splits: usize,
    /// Edges longer than `max_edge` left alone because both ends are locked.
    pub locked_long_edges: usize,
    /// Edges longer than `max_edge` left alone because they are pinned (see the module docs),
    /// the locked long edges included.
    pub pinned_long_edges: usize,
    /// Folded faces resolved by a flip.
    pub folds_fixed_by_flip: usize,
    /// Folded faces resolved by a collapse.
    pub folds_fixed_by_collapse: usize,
    /// Folded faces that could not be resolved.
    pub folds_remaining: usize,
    /// Geometrically invalid faces removed: tiny faces resolved by a collapse or a flip, plus the
    /// faces deleted around invalid faces for hole filling (`deleted_faces`).
    pub removed_faces: usize,
    /// Faces deleted around faces that stayed folded or tiny, before their hole was filled.
    pub deleted_faces: usize,
    /// Holes opened by removing invalid faces and filled by a constrained Delaunay triangulation.
    pub holes_filled: usize,
    /// Invalid faces whose neighbourhood could not be removed and filled (left in place).
    pub holes_unfilled: usize,
    /// Faces re-wound because their closed component had a negative signed volume.
    pub rewound_faces: usize,
    /// Flips inside one input face made by the split phase instead of a split.
    pub refine_flips: usize,
    /// Tiny faces that could not be removed.
    pub tiny_faces_remaining: usize,
    /// The longest edge in the output, locked edges included.
    pub max_edge_out: f64,
    /// The longest edge in the output that is not pinned (pinned: both ends locked, or in a
    /// face with a long edge whose ends are both locked). At most `max_edge`.
    pub max_unlocked_edge_out: f64,
    /// Rounds used.
    pub rounds: usize,
}

/// The corrected mesh and where everything in it came from.
#[derive(Debug, Clone)]
pub struct Correction {
    /// The corrected mesh, input attributes carried by their rules. Compact: when elements
    /// were removed, the last ones were moved into their slots
    /// ([`Mesh::compact_by_moving`]); otherwise input vertex `i` is still vertex `i`.
    pub mesh: Mesh,
    /// `N_out x N_in`, non-negative, rows summing to 1: `V_out = P * V_in`.
    pub provenance: CsMat<f64>,
    /// Output face -> the input face it was cut from.
    pub face_provenance: Vec<u32>,
    /// `3 F_out x 3 F_in`: output corner `3 f + k` (corner `k` of output face `f`) as a
    /// combination of input corners; per-corner attributes map through it exactly.
    pub corner_provenance: CsMat<f64>,
    /// What was done.
    pub report: CorrectionReport,
}

/// Why the correction could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CorrectionError {
    /// `max_edge` is not a positive finite number.
    #[error("max_edge must be positive and finite, got {0}")]
    InvalidMaxEdge(f64),
    /// The reference has another vertex count than the mesh.
    #[error("the reference has {got} vertices, the mesh {expected}")]
    ReferenceLength {
        /// Mesh vertex count.
        expected: usize,
        /// Reference vertex count.
        got: usize,
    },
    /// The lock flags have another length than the mesh's vertices.
    #[error("the lock flags have {got} entries, the mesh has {expected} vertices")]
    LockedLength {
        /// Mesh vertex count.
        expected: usize,
        /// Flag count.
        got: usize,
    },
    /// A reference coordinate is not finite.
    #[error("reference vertex {0} has a non-finite coordinate")]
    NonFiniteReference(usize),
    /// A vertex position is NaN, infinite or outside the [supported range](crate::range).
    #[error(transparent)]
    Coordinate(#[from] crate::range::CoordinateError),
    /// The estimated output (see [`super::estimated_faces`]) is over `max_faces`.
    #[error(
        "max_edge {max_edge:e} would give about {estimated_faces:.3e} faces (about {} of memory), \
         more than the limit of {limit} faces (raise `max_faces`, on the command line `--max-faces`)",
        super::memory_text(*estimated_faces)
    )]
    TooManyFaces {
        /// The requested longest edge.
        max_edge: f64,
        /// The estimated output face count.
        estimated_faces: f64,
        /// The limit (`max_faces`).
        limit: usize,
    },
    /// `max_edge` is below what the coordinates can resolve: midpoints of edges that short
    /// round onto the coordinate grid, so splits could not shorten them.
    #[error(
        "max_edge {max_edge:e} is below the resolution of coordinates as large as {magnitude:e} \
         (at least {floor:e} = 2^10 times their spacing): move the mesh nearer the origin or \
         use a longer max_edge"
    )]
    BelowResolution {
        /// The requested longest edge.
        max_edge: f64,
        /// The largest coordinate magnitude of the mesh.
        magnitude: f64,
        /// The shortest `max_edge` accepted there.
        floor: f64,
    },
    /// The splits would go past a bound: never more than 1e8 (refused before any work when
    /// the area alone needs twice that many faces of side `max_edge`: more memory than a
    /// machine has), and at most 64 times the sum over edges of `(length / max_edge)^2`, plus
    /// 64 per face (far above what the long edges can need: a safeguard that stops a runaway
    /// instead of exhausting memory; please report it).
    #[error(
        "topology correction stopped after {limit} splits (far more than the long edges need)"
    )]
    TooManySplits {
        /// The bound that was reached.
        limit: usize,
    },
}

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
    /// [`inward_faces`] on the mesh or on the input it was copied from: same slots); returns
    /// the faces re-wound.
    fn orient_outward(&mut self, inward: Option<Vec<bool>>) -> usize {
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
    fn remove_invalid(&mut self, bad: &[FaceId], min_area: f64) -> (usize, usize, usize) {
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

    /// Rounds of split / fold / tiny passes until nothing changes. The faces examined are
    /// `initial` plus every face an edit touched. In the first round with a reference, a face
    /// that a fold repair of the same pass has already touched is left to the next round (which
    /// examines everything the pass touched) unless its source face had an invalid face in
    /// `initial`: repairs then do not chase the effects of the repairs before them within one
    /// pass (on the noisy test's sphere at four mean edges, chasing them left 6 folds instead
    /// of 0). Every other face is checked: a face cut by midpoint splits from a face that is
    /// not folded keeps its orientation only in exact arithmetic, and where the reference
    /// triangle is degenerate (the fuzzer found a repair that made a face over three collinear
    /// reference points) the sub-faces' signs are rounding noise.
    /// The first split pass looks at the edges of `refine_seed` only (all edges when `None`),
    /// later ones at the edges of the faces touched since the pass before. Returns the faces
    /// touched after the last split pass.
    fn rounds(
        &mut self,
        params: &CorrectionParams,
        min_area: f64,
        report: &mut CorrectionReport,
        initial: Vec<FaceId>,
        refine_seed: Option<Vec<FaceId>>,
    ) -> Vec<FaceId> {
        let suspect: Option<Vec<bool>> = self.reference.as_ref().map(|_| {
            let mut s = vec![false; self.src_face.iter().max().map_or(0, |&m| m as usize + 1)];
            for f in &initial {
                if let Some(x) = s.get_mut(self.src_face[f.index()] as usize) {
                    *x = true;
                }
            }
            s
        });
        let mut carry = initial;
        let mut seed = refine_seed;
        for round in 0..params.max_rounds.max(1) {
            report.rounds += 1;
            report.locked_long_edges = self.mark_pinned(params.max_edge);
            let (s, f) = self.refine(params.max_edge, min_area, seed.as_deref());
            report.splits += s;
            report.refine_flips += f;
            let mut candidates = self.take_touched();
            candidates.append(&mut carry);
            let defer = suspect.as_ref().filter(|_| round == 0);
            let repairs;
            (repairs, carry) = self.repair_pass(candidates, min_area, params, defer, report);
            seed = Some(carry.clone());
            if repairs == 0 {
                break;
            }
        }
        carry
    }

    /// One pass of fold repairs then tiny-face repairs over `candidates` (the tiny-face pass
    /// also looks at what the fold repairs touched); `defer` as in [`State::fix_folds`].
    /// Returns the number of repairs and every face either pass touched.
    fn repair_pass(
        &mut self,
        mut candidates: Vec<FaceId>,
        min_area: f64,
        params: &CorrectionParams,
        defer: Option<&Vec<bool>>,
        report: &mut CorrectionReport,
    ) -> (usize, Vec<FaceId>) {
        let (by_flip, by_collapse) = self.fix_folds(&candidates, min_area, params.max_edge, defer);
        report.folds_fixed_by_flip += by_flip;
        report.folds_fixed_by_collapse += by_collapse;
        let fixed = self.take_touched();
        candidates.extend(fixed.iter().copied());
        let tiny = self.remove_tiny(&candidates, min_area, params.max_edge);
        report.removed_faces += tiny;
        for f in fixed {
            self.touch(f);
        }
        (by_flip + by_collapse + tiny, self.take_touched())
    }

    /// Repairs the folded and tiny faces among `invalid` (and what the repairs touch) before
    /// anything is split, a few passes at most; returns the faces still invalid. A folded face
    /// split first would leave every sub-face folded, each repaired on its own, and each repair
    /// (a collapse) lengthens edges the next split pass cuts again: on the procedural head
    /// with Gaussian noise of one mean edge on every vertex, 27K fold repairs for 4K folded
    /// input faces (4.4K when repaired first); at four mean edges, 1.3M for 5.3K (8.9K).
    fn repair_before_splits(
        &mut self,
        params: &CorrectionParams,
        min_area: f64,
        report: &mut CorrectionReport,
        invalid: Vec<FaceId>,
    ) -> Vec<FaceId> {
        let mut examined = invalid.clone();
        let mut candidates = invalid;
        for _ in 0..params.max_rounds.max(1) {
            // What the pass touched is examined in the next one.
            let repairs;
            (repairs, candidates) = self.repair_pass(candidates, min_area, params, None, report);
            examined.extend_from_slice(&candidates);
            if repairs == 0 {
                break;
            }
        }
        // The rounds examine every face still invalid again (and report what they cannot fix).
        self.unresolved.clear();
        if self.reference.is_none() {
            return self.invalid_faces(min_area);
        }
        // With a reference only the faces examined or touched here can be invalid (see
        // `invalid_faces_since_rounds`).
        examined.sort_unstable();
        examined.dedup();
        examined.retain(|&f| self.mesh.is_valid_face(f) && self.is_invalid(f, min_area));
        debug_assert_eq!(examined, self.invalid_faces(min_area));
        examined
    }

    /// The faces that are folded or tiny after [`State::rounds`] and a split pass, in slot
    /// order; `carry` is what `rounds` returned. With a reference, whether a face is folded or
    /// tiny depends on its own vertices only, so a face that passed a check and was not touched
    /// since still passes: only the faces the repairs could not fix, `carry` and the faces
    /// touched since are checked. Without one, a fold is judged against the neighbours, which
    /// edits nearby change: every face is checked.
    fn invalid_faces_since_rounds(&mut self, min_area: f64, carry: &[FaceId]) -> Vec<FaceId> {
        if self.reference.is_none() {
            self.unresolved.clear();
            return self.invalid_faces(min_area);
        }
        let mut faces = std::mem::take(&mut self.unresolved);
        faces.extend_from_slice(carry);
        faces.extend_from_slice(self.touched_faces());
        faces.sort_unstable();
        faces.dedup();
        faces.retain(|&f| self.mesh.is_valid_face(f) && self.is_invalid(f, min_area));
        debug_assert_eq!(faces, self.invalid_faces(min_area));
        faces
    }

    /// The faces that are folded or tiny, in slot order (checked in parallel on large meshes:
    /// on small ones waking the other threads costs more than the check).
    fn invalid_faces(&self, min_area: f64) -> Vec<FaceId> {
        let n = self.mesh.face_capacity() as u32;
        let bad = |&f: &FaceId| self.mesh.is_valid_face(f) && self.is_invalid(f, min_area);
        if (n as usize) < PARALLEL_ELEMENTS {
            (0..n).map(FaceId).filter(bad).collect()
        } else {
            (0..n).into_par_iter().map(FaceId).filter(bad).collect()
        }
    }
}

/// Below this many faces (or halfedges) a pass runs on the calling thread.
const PARALLEL_ELEMENTS: usize = 1 << 16;

/// From this many input faces the set-up runs on two threads.
const PARALLEL_SETUP_FACES: usize = 1 << 12;

/// How many times faces left invalid are removed and filled (a region next to one planned in
/// the same pass waits for the next).
const REMOVAL_PASSES: usize = 8;

/// Runs the topology correction; see the [module docs](self).
pub fn correct_topology(
    mesh: &Mesh,
    params: &CorrectionParams,
) -> Result<Correction, CorrectionError> {
    if !(params.max_edge.is_finite() && params.max_edge > 0.0) {
        return Err(CorrectionError::InvalidMaxEdge(params.max_edge));
    }
    crate::range::check_mesh_coordinates(mesh)?;
    // A mesh with tombstones is compacted first (a copy); a compact one is copied only once,
    // into arrays with room for the splits (`State::new`).
    let compacted = mesh.has_garbage().then(|| {
        let mut work = mesh.clone();
        let maps = work.compact();
        (work, maps)
    });
    let work = compacted.as_ref().map_or(mesh, |(w, _)| w);
    let n_in = work.n_vertices();
    let f_in = work.n_faces();
    // Per-vertex inputs are given for the input's vertex slots; bring them to the compact order.
    let slot = |i: usize| match &compacted {
        Some((_, maps)) => maps.vertices.get(i).is_some_and(|v| v.is_valid()),
        None => true,
    };
    let live: Vec<usize> = (0..mesh.vertex_capacity()).filter(|&i| slot(i)).collect();
    let reference = match &params.reference {
        Some(r) => {
            if r.len() != mesh.vertex_capacity() {
                return Err(CorrectionError::ReferenceLength {
                    expected: mesh.vertex_capacity(),
                    got: r.len(),
                });
            }
            if let Some(i) = r.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
                return Err(CorrectionError::NonFiniteReference(i));
            }
            Some(live.iter().map(|&i| r[i]).collect::<Vec<_>>())
        }
        None => None,
    };
    let locked = if params.locked.is_empty() {
        Vec::new()
    } else {
        if params.locked.len() != mesh.vertex_capacity() {
            return Err(CorrectionError::LockedLength {
                expected: mesh.vertex_capacity(),
                got: params.locked.len(),
            });
        }
        live.iter().map(|&i| params.locked[i]).collect()
    };
    // Never below the shared degeneracy test: with every edge at most max_edge, a face that
    // test calls flat is then tiny.
    let tolerance = if params.area_tolerance.is_finite() {
        params
            .area_tolerance
            .max(crate::degeneracy::DEFAULT_RELATIVE_AREA)
    } else {
        crate::degeneracy::DEFAULT_RELATIVE_AREA
    };
    let min_area = tolerance * params.max_edge * params.max_edge;
    // Refused up front: a max_edge below the coordinates' resolution, or one that would make
    // more faces than the limit.
    let (magnitude, floor) = super::budget::resolution_floor(work);
    if params.max_edge < floor {
        return Err(CorrectionError::BelowResolution {
            max_edge: params.max_edge,
            magnitude,
            floor,
        });
    }
    let estimated = super::estimated_faces(work, params.max_edge);
    if estimated > params.max_faces as f64 {
        return Err(CorrectionError::TooManyFaces {
            max_edge: params.max_edge,
            estimated_faces: estimated,
            limit: params.max_faces,
        });
    }
    let room = Room::for_splits(work, params.max_edge, params.max_faces);
    // The copy and the search for inward components read the input only: side by side on
    // meshes big enough to pay for waking another thread.
    let new_state = || State::new(work, reference, locked, 3 * f_in, room);
    let (inward, mut s) = if f_in < PARALLEL_SETUP_FACES {
        (inward_faces(work), new_state())
    } else {
        rayon::join(|| inward_faces(work), new_state)
    };
    drop(compacted);
    let mut report = CorrectionReport {
        vertices_in: n_in,
        faces_in: f_in,
        ..Default::default()
    };
    report.rewound_faces = s.orient_outward(inward);
    let mut initial = s.invalid_faces(min_area);
    if !initial.is_empty() {
        initial = s.repair_before_splits(params, min_area, &mut report, initial);
    }
    let mut unsplit = s.rounds(params, min_area, &mut report, initial, None);
    // Then, at most REMOVAL_PASSES times: a last split pass (collapses may have lengthened
    // edges), and the faces still folded or tiny are removed with their neighbourhood and the
    // holes filled, after which the faces the fill touched, and those that could not be
    // removed, are repaired again (until neither a fill nor a repair changes anything).
    let mut bad;
    let mut passes = 0;
    loop {
        report.locked_long_edges = s.mark_pinned(params.max_edge);
        let (splits, flips) = s.refine(params.max_edge, min_area, Some(&unsplit));
        report.splits += splits;
        report.refine_flips += flips;
        bad = s.invalid_faces_since_rounds(min_area, &unsplit);
        if bad.is_empty() {
            report.holes_unfilled = 0;
            break;
        }
        if passes == REMOVAL_PASSES {
            break;
        }
        passes += 1;
        let (filled, deleted, unfilled) = s.remove_invalid(&bad, min_area);
        report.holes_filled += filled;
        report.deleted_faces += deleted;
        report.removed_faces += deleted;
        report.holes_unfilled = unfilled;
        let before =
            report.folds_fixed_by_flip + report.folds_fixed_by_collapse + report.removed_faces;
        let mut touched = s.take_touched();
        touched.extend(bad.iter().copied().filter(|&f| s.mesh.is_valid_face(f)));
        unsplit = s.rounds(
            params,
            min_area,
            &mut report,
            touched.clone(),
            Some(touched),
        );
        let after =
            report.folds_fixed_by_flip + report.folds_fixed_by_collapse + report.removed_faces;
        if filled == 0 && after == before {
            break;
        }
    }
    if s.split_limit_reached() {
        return Err(CorrectionError::TooManySplits {
            limit: room.split_cap,
        });
    }
    for &f in &bad {
        if s.is_tiny(f, min_area) {
            report.tiny_faces_remaining += 1;
        }
        if s.is_folded(f) {
            report.folds_remaining += 1;
        }
    }
    if s.mesh.has_garbage() {
        s.compact();
    }
    report.locked_long_edges = s.mark_pinned(params.max_edge);
    let m = &s.mesh;
    report.vertices_out = m.n_vertices();
    report.faces_out = m.n_faces();
    // (max, max unpinned, pinned long count) over the edges; max is exact in any order.
    let max2 = params.max_edge * params.max_edge;
    let (mut max_all, mut max_unpinned, mut pinned_long) = (0.0f64, 0.0f64, 0usize);
    for e in m.edges() {
        let l2 = s.edge_length2(e);
        max_all = max_all.max(l2);
        if !s.pinned[e.index()] {
            max_unpinned = max_unpinned.max(l2);
        } else {
            pinned_long += usize::from(l2 > max2);
        }
    }
    let (max_all, max_unpinned) = (max_all.sqrt(), max_unpinned.sqrt());
    report.max_edge_out = max_all;
    report.max_unlocked_edge_out = max_unpinned;
    report.pinned_long_edges += pinned_long;
    // The mesh is compact: its vertices are the slots 0..n_vertices, its faces 0..n_faces.
    let vertices: Vec<u32> = (0..m.n_vertices() as u32).collect();
    let mut corners: Vec<u32> = Vec::with_capacity(3 * m.n_faces());
    for f in 0..m.n_faces() as u32 {
        corners.extend(m.face_corners(FaceId(f)).map(|h| h.0));
    }
    // The corner matrix has about six times the rows of the vertex one: built side by side.
    let (provenance, corner_provenance) = rayon::join(
        || s.vrow.to_csr(&vertices, n_in),
        || s.crow.to_csr(&corners, 3 * f_in),
    );
    let face_provenance = s.src_face;
    Ok(Correction {
        mesh: s.mesh,
        provenance,
        face_provenance,
        corner_provenance,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate;

    /// Two faces on the same three vertices.
    fn doubled_triangles(m: &Mesh) -> usize {
        let mut sets: Vec<[u32; 3]> = m
            .faces()
            .map(|f| {
                let mut t = m.face_vertices(f).map(|v| v.0);
                t.sort_unstable();
                t
            })
            .collect();
        let n = sets.len();
        sets.sort_unstable();
        sets.dedup();
        n - sets.len()
    }

    #[test]
    fn a_closed_surface_never_shrinks_below_a_tetrahedron() {
        // An inward-wound tetrahedron with one vertex moved to the middle of an edge's span:
        // at `max_edge` 1 a repair could leave two coincident faces on three vertices.
        let v = vec![
            [0.5, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let f = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
        let mesh = Mesh::from_triangles(v.clone(), &f).unwrap();
        for max_edge in [1.0, 0.8, 0.5, 0.3] {
            let out = correct_topology(&mesh, &CorrectionParams::new(max_edge)).unwrap();
            let m = &out.mesh;
            m.validate().unwrap();
            assert!(
                m.n_vertices() >= 4 && m.n_faces() >= 4,
                "{max_edge}: {:?}",
                out.report
            );
            assert_eq!(doubled_triangles(m), 0, "{max_edge}: {:?}", out.report);
            assert_eq!(m.euler_characteristic(), 2, "{max_edge}");
            // Every output position is what the provenance says.
            for (r, row) in out.provenance.outer_iterator().enumerate() {
                let mut p = [0.0; 3];
                for (c, &w) in row.iter() {
                    (0..3).for_each(|d| p[d] += w * v[c][d]);
                }
                let q = m.position(VertexId(r as u32));
                assert!(
                    (0..3).all(|d| (p[d] - q[d]).abs() < 1e-12),
                    "{max_edge}: {r}"
                );
            }
        }
    }

    #[test]
    fn a_fold_no_edit_can_fix_is_removed_and_filled() {
        // A flat 6 x 6 grid whose middle vertex is dragged across its ring: against the flat
        // reference its faces are folded. The removal takes the disk around one folded face and
        // fills it without new vertices.
        let (v, f) = generate::grid(6, 6);
        let mut moved = v.clone();
        moved[24][0] += 1.6;
        let mesh = Mesh::from_triangles(moved, &f).unwrap();
        let n_corners = 3 * mesh.n_faces();
        let mut s = State::new(&mesh, Some(v), Vec::new(), n_corners, Room::default());
        let bad = s.invalid_faces(1e-9);
        assert!(!bad.is_empty());
        let (filled, deleted, unfilled) = s.remove_invalid(&bad, 1e-9);
        assert_eq!((filled, unfilled), (1, 0));
        assert!(deleted >= 6);
        s.mesh.validate().unwrap();
        assert!(s.invalid_faces(1e-9).is_empty());
        // Every corner of every face has a corner provenance row, every face a source face.
        for g in s.mesh.faces() {
            assert!(s.src_face[g.index()] < f.len() as u32);
            for h in s.mesh.face_corners(g) {
                let (cols, w) = s.crow.row(h.index());
                assert_eq!(cols.len(), 1);
                assert_eq!(w, &[1.0]);
                // The named input corner is at the same vertex.
                let c = cols[0] as usize;
                assert_eq!(f[c / 3][c % 3], s.mesh.to_vertex(h).0);
            }
        }
        assert_eq!(s.mesh.boundary_loops().len(), 1);
        s.compact();
        s.mesh.validate().unwrap();
        assert_eq!(s.mesh.euler_characteristic(), 1);
    }

    #[test]
    fn a_long_edge_released_from_its_pin_is_split_not_surrounded() {
        // Found by the fuzzer (it ran out of memory): after a fold fix took away the face that
        // pinned a long edge to a locked pair, the next refinement treated that edge as short
        // and kept splitting its neighbours, each split adding another long edge next to it.
        let positions: Vec<[f64; 3]> = vec![
            [0.0, 0.0, 0.0],
            [922746880.0, 0.0, 0.0],
            [0.0, 922746880.0, 0.0],
            [922746880.0, 922746880.0, 0.0],
            [0.0, 1845493760.0, 0.0],
            [922746880.0, 1845493760.0, 0.0],
            [4128617656.573139, 784935379.3763229, 0.0],
            [18238686058.810646, 13924770294.76011, 13139834915.383787],
            [4128617656.573139, -784935379.3763229, 0.0],
            [11443762039.445107, 3758334151.10588, 6109914196.16572],
            [4613734400.0, -485116743.4268607, 784935379.3763229],
            [4613734400.0, 485116743.4268607, 784935379.3763229],
            [10147921048.044613, 5595656240.2270975, 4749251268.668291],
            [4613734400.0, 485116743.4268607, -784935379.3763229],
            [5398669779.376323, 0.0, -485116743.4268607],
            [5773479767.0919075, -29984799017.246796, 9105746460.885315],
            [3828799020.623677, 0.0, -485116743.4268607],
            [3828799020.623677, 0.0, 485116743.4268607],
        ];
        let faces: Vec<[u32; 3]> = vec![
            [0, 1, 3],
            [0, 3, 2],
            [2, 3, 5],
            [2, 5, 4],
            [6, 17, 11],
            [6, 11, 7],
            [6, 7, 13],
            [6, 13, 16],
            [6, 16, 17],
            [7, 11, 15],
            [11, 17, 10],
            [17, 16, 8],
            [16, 13, 12],
            [13, 7, 14],
            [9, 15, 10],
            [9, 10, 8],
            [9, 8, 12],
            [9, 12, 14],
            [9, 14, 15],
            [10, 15, 11],
            [8, 10, 17],
            [12, 8, 16],
            [14, 12, 13],
            [15, 14, 7],
        ];
        let rest: Vec<[f64; 3]> = vec![
            [0.0, 0.0, 0.0],
            [922746880.0, 0.0, 0.0],
            [0.0, 922746880.0, 0.0],
            [922746880.0, 922746880.0, 0.0],
            [0.0, 1845493760.0, 0.0],
            [922746880.0, 1845493760.0, 0.0],
            [4128617656.573139, 784935379.3763229, 0.0],
            [5098851143.426861, 784935379.3763229, 0.0],
            [4128617656.573139, -784935379.3763229, 0.0],
            [5098851143.426861, -784935379.3763229, 0.0],
            [4613734400.0, -485116743.4268607, 784935379.3763229],
            [4613734400.0, 485116743.4268607, 784935379.3763229],
            [4613734400.0, -485116743.4268607, -784935379.3763229],
            [4613734400.0, 485116743.4268607, -784935379.3763229],
            [5398669779.376323, 0.0, -485116743.4268607],
            [5398669779.376323, 0.0, 485116743.4268607],
            [3828799020.623677, 0.0, -485116743.4268607],
            [3828799020.623677, 0.0, 485116743.4268607],
        ];
        let mesh = Mesh::from_triangles(positions, &faces).unwrap();
        let mut params = CorrectionParams::new(1828973331.8147147);
        params.area_tolerance = 7.84313725490196e-06;
        params.max_rounds = 15;
        params.reference = Some(rest);
        params.locked = vec![false; mesh.vertex_capacity()];
        for v in [3, 8, 9] {
            params.locked[v] = true;
        }
        let out = correct_topology(&mesh, &params).unwrap();
        out.mesh.validate().unwrap();
        assert!(out.report.splits < 1000, "{} splits", out.report.splits);
        assert!(out.report.max_unlocked_edge_out <= params.max_edge);
    }

    #[test]
    fn the_split_bound_stops_the_refinement() {
        // A grid stretched 40 times needs hundreds of splits; with a bound of 7 the
        // refinement stops at 7 and says so.
        let (v, f) = generate::grid(4, 4);
        let v: Vec<[f64; 3]> = v.iter().map(|p| [40.0 * p[0], 40.0 * p[1], 0.0]).collect();
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        let room = Room {
            split_cap: 7,
            ..Room::for_splits(&mesh, 1.0, usize::MAX)
        };
        assert!(Room::for_splits(&mesh, 1.0, usize::MAX).split_cap > 100_000);
        let mut s = State::new(&mesh, None, Vec::new(), 3 * mesh.n_faces(), room);
        s.mark_pinned(1.0);
        let (splits, _) = s.refine(1.0, 0.0, None);
        assert_eq!(splits, 7);
        assert!(s.split_limit_reached());
        s.mesh.validate().unwrap();
    }

    #[test]
    fn a_max_edge_too_small_for_memory_is_refused_up_front() {
        let (v, f) = generate::grid(2, 2);
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        let e = correct_topology(&mesh, &CorrectionParams::new(1e-5)).unwrap_err();
        let CorrectionError::TooManyFaces {
            estimated_faces,
            limit,
            ..
        } = e
        else {
            panic!("{e}");
        };
        // 4 units of area in faces of side 1e-5, twice over: 1.85e11.
        assert!(
            (estimated_faces / 1.85e11 - 1.0).abs() < 0.01,
            "{estimated_faces}"
        );
        assert_eq!(limit, crate::remesh::DEFAULT_MAX_FACES);
        assert!(e.to_string().contains("GB of memory"), "{e}");
        // A max_edge that needs a few thousand splits runs, and a lower limit refuses it.
        let out = correct_topology(&mesh, &CorrectionParams::new(0.05)).unwrap();
        let estimate = crate::remesh::estimated_faces(&mesh, 0.05);
        let faces = out.report.faces_out as f64;
        assert!(
            estimate >= 0.5 * faces && estimate < 3.0 * faces,
            "{estimate} {faces}"
        );
        let mut low = CorrectionParams::new(0.05);
        low.max_faces = 1000;
        assert!(matches!(
            correct_topology(&mesh, &low).unwrap_err(),
            CorrectionError::TooManyFaces { limit: 1000, .. }
        ));
    }

    #[test]
    fn a_max_edge_below_the_coordinate_resolution_is_refused_up_front() {
        // A unit triangle shifted to 1e15, where f64 values are 0.125 apart: midpoint splits
        // cannot shorten an edge below 0.01, so a refinement would never end.
        let v = vec![[1e15, 0.0, 0.0], [1e15 + 1.0, 0.0, 0.0], [1e15, 1.0, 0.0]];
        let mesh = Mesh::from_triangles(v, &[[0, 1, 2]]).unwrap();
        let e = correct_topology(&mesh, &CorrectionParams::new(0.01)).unwrap_err();
        assert_eq!(
            e,
            CorrectionError::BelowResolution {
                max_edge: 0.01,
                magnitude: 1e15 + 1.0,
                floor: 128.0
            }
        );
        // Edges of 128 are fine there (and need no split).
        assert!(correct_topology(&mesh, &CorrectionParams::new(128.0)).is_ok());
    }

    #[test]
    fn a_vertex_dragged_to_1e30_leaves_needles_reported_without_hole_plans() {
        // An icosphere with one vertex at 1e30: the splits (at 3.75e27, a few per needle fan
        // edge) make about 1e5 needles about 1 wide, all below the tiny-face area 1.4e49. No
        // hole in that component can be filled (its triangles are bounded far below), so every
        // invalid face is reported unfilled at once, without a hole plan per face.
        let (mut v, f) = generate::icosphere(2);
        v[0] = v[0].map(|x| x * 1e30);
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        let out = correct_topology(&mesh, &CorrectionParams::new(3.75e27)).unwrap();
        out.mesh.validate().unwrap();
        let r = &out.report;
        assert!(r.splits > 10_000, "{r:?}");
        assert_eq!(r.tiny_faces_remaining, out.mesh.n_faces(), "{r:?}");
        assert_eq!(r.holes_unfilled, out.mesh.n_faces(), "{r:?}");
        assert_eq!((r.holes_filled, r.removed_faces), (0, 0));
        assert!(r.max_unlocked_edge_out <= 3.75e27);
    }

    #[test]
    fn sub_faces_over_collinear_reference_points_are_checked_for_folds() {
        // Found by the fuzzer: a 4 x 3 grid, scaled by 2^18.5 and stretched, one vertex
        // pushed 6.5 mean edges away. A repair before the splits made a face over three
        // collinear reference points (the grid's diagonal), whose reference normal is rounding
        // noise, and so is that of every face cut from it: the first round must check those
        // sub-faces too (taking a sub-face of a face that is not folded for not folded left 16
        // of them folded where no later check looked).
        let (v, f) = generate::grid(4, 3);
        let scale = 2f64.powf(74.0 / 4.0);
        let stretch = [3.0, 2.0, 1.0 + 241.0 / 32.0];
        let rest: Vec<[f64; 3]> = v
            .iter()
            .map(|p| [0, 1, 2].map(|k| p[k] * scale * stretch[k]))
            .collect();
        let mut mesh = Mesh::from_triangles(rest.clone(), &f).unwrap();
        let h = mesh.edges().map(|e| mesh.edge_length(e)).sum::<f64>() / mesh.n_edges() as f64;
        let dir = [0.0, 2.0 / 5f64.sqrt(), 1.0 / 5f64.sqrt()];
        let p = &mut mesh.positions_mut()[8];
        *p = [0, 1, 2].map(|k| p[k] + dir[k] * h * 6.5);
        let mut params = CorrectionParams::new(74.0 / 64.0 * h);
        params.area_tolerance = 74.0 / 255.0 * 1e-3;
        params.max_rounds = 10;
        params.reference = Some(rest.clone());
        let out = correct_topology(&mesh, &params).unwrap();
        let m = &out.mesh;
        m.validate().unwrap();
        // The reference positions of the output vertices, through P.
        let reference: Vec<[f64; 3]> = out
            .provenance
            .outer_iterator()
            .map(|row| {
                let mut p = [0.0; 3];
                for (c, &w) in row.iter() {
                    for k in 0..3 {
                        p[k] += w * rest[c][k];
                    }
                }
                p
            })
            .collect();
        // In debug builds `correct_topology` itself compares its last restricted check with a
        // scan of every face (that comparison failed here). Over the faces whose reference
        // triangle is not degenerate, whose orientation rounding cannot flip, the report counts
        // every fold left.
        let folded = m
            .faces()
            .filter(|&g| {
                let vs = m.face_vertices(g);
                let n = area_vector(vs.map(|v| m.position(v)));
                let nr = area_vector(vs.map(|v| reference[v.index()]));
                let [a, b, c] = vs.map(|v| reference[v.index()]);
                let scale = crate::vector::dist2(a, b)
                    + crate::vector::dist2(b, c)
                    + crate::vector::dist2(c, a);
                dot(nr, nr).sqrt() > 1e-9 * scale && dot(n, nr) < 0.0
            })
            .count();
        assert!(out.report.folds_fixed_by_flip + out.report.folds_fixed_by_collapse > 0);
        assert!(folded <= out.report.folds_remaining);
    }
}
