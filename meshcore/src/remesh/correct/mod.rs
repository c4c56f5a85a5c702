//! The paper's topology correction, run after every deformation step: split every edge longer
//! than `max_edge`, resolve folded faces, remove geometrically invalid (tiny) faces, and record
//! the provenance of every output vertex, face and corner.
//!
//! Steps, in order:
//! 1. Outward orientation: a closed component with negative signed volume is re-wound (all its
//!    faces; corners and the corner provenance follow their vertex).
//! 2. Before anything is split, the folded and tiny input faces are repaired as in the rounds
//!    below (flips, then collapses; up to `max_rounds` passes over what the repairs touch). A
//!    folded face split first would leave every sub-face folded, each then repaired on its
//!    own.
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

mod fill;
mod refine;
mod repair;
mod rewind;
mod rounds;
mod state;

use super::orient::inward_faces;
use crate::edit::CompactionMaps;
use crate::handles::FaceId;
use crate::mesh::Mesh;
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
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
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
    #[cfg_attr(feature = "serde", serde(rename = "max_unpinned_edge_out"))]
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
    let (reference, locked) =
        per_vertex_inputs(mesh, compacted.as_ref().map(|(_, maps)| maps), params)?;
    let min_area = min_face_area(params);
    check_budget(work, params)?;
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
    let unsplit = s.rounds(params, min_area, &mut report, initial, None);
    let bad = remove_and_repair(&mut s, params, min_area, &mut report, unsplit);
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
    report_output_edges(&s, params.max_edge, &mut report);
    Ok(into_correction(s, n_in, f_in, report))
}

/// Reference positions, one per vertex.
type Reference = Vec<[f64; 3]>;

/// The reference positions and locked flags of `params`, checked against the input's vertex
/// slots and brought to the compact order of `maps` (when the input had tombstones).
fn per_vertex_inputs(
    mesh: &Mesh,
    maps: Option<&CompactionMaps>,
    params: &CorrectionParams,
) -> Result<(Option<Reference>, Vec<bool>), CorrectionError> {
    let slot = |i: usize| match maps {
        Some(maps) => maps.vertices.get(i).is_some_and(|v| v.is_valid()),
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
    Ok((reference, locked))
}

/// The area below which a face is tiny: the tolerance (never below the shared degeneracy
/// test's: with every edge at most max_edge, a face that test calls flat is then tiny) times
/// `max_edge` squared.
fn min_face_area(params: &CorrectionParams) -> f64 {
    let tolerance = if params.area_tolerance.is_finite() {
        params
            .area_tolerance
            .max(crate::degeneracy::DEFAULT_RELATIVE_AREA)
    } else {
        crate::degeneracy::DEFAULT_RELATIVE_AREA
    };
    tolerance * params.max_edge * params.max_edge
}

/// Refuses up front a `max_edge` below the coordinates' resolution, or one that would make
/// more faces than the limit.
fn check_budget(work: &Mesh, params: &CorrectionParams) -> Result<(), CorrectionError> {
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
    Ok(())
}

/// After the rounds (`unsplit`: what they returned), at most [`REMOVAL_PASSES`] times: a
/// last split pass (collapses may have lengthened edges), and the faces still folded or tiny
/// are removed with their neighbourhood and the holes filled, after which the faces the fill
/// touched, and those that could not be removed, are repaired again (until neither a fill
/// nor a repair changes anything). Returns the faces left folded or tiny.
fn remove_and_repair(
    s: &mut State,
    params: &CorrectionParams,
    min_area: f64,
    report: &mut CorrectionReport,
    mut unsplit: Vec<FaceId>,
) -> Vec<FaceId> {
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
        unsplit = s.rounds(params, min_area, report, touched.clone(), Some(touched));
        let after =
            report.folds_fixed_by_flip + report.folds_fixed_by_collapse + report.removed_faces;
        if filled == 0 && after == before {
            break;
        }
    }
    bad
}

/// The output counts and edge lengths of the report: the longest edge, the longest one that
/// is not pinned, and the pinned edges longer than `max_edge`.
fn report_output_edges(s: &State, max_edge: f64, report: &mut CorrectionReport) {
    let m = &s.mesh;
    report.vertices_out = m.n_vertices();
    report.faces_out = m.n_faces();
    // (max, max unpinned, pinned long count) over the edges; max is exact in any order.
    let max2 = max_edge * max_edge;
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
}

/// The correction's result from the compact final state: the mesh and its provenance
/// matrices over the `n_in` input vertices and the corners of the `f_in` input faces.
fn into_correction(s: State, n_in: usize, f_in: usize, report: CorrectionReport) -> Correction {
    let m = &s.mesh;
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
    Correction {
        mesh: s.mesh,
        provenance,
        face_provenance,
        corner_provenance,
        report,
    }
}

#[cfg(test)]
mod tests;
