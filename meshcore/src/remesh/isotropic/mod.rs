//! Isotropic remeshing (Botsch & Kobbelt 2004) with provenance: every output vertex is located
//! on the input surface, and the location is returned as a sparse barycentric matrix `P`.
//!
//! Each iteration runs, in this order:
//! 1. **split** every edge longer than `4/3 L` at its midpoint, longest first (edges between two
//!    locked vertices are left alone, and so is an edge whose split would make an edge longer
//!    than `4/3 L` and than itself: next to a locked edge longer than `4/3 L`, splits would
//!    otherwise fan slivers against it without end);
//! 2. **collapse** every edge shorter than `4/5 L` into the endpoint that must stay (locked,
//!    corner, boundary or feature vertex), otherwise into the higher-valence one; refused when
//!    the link condition fails, when a new edge would be longer than `4/3 L`, or when a face
//!    around the removed vertex would turn over;
//! 3. **flip** interior edges when that lowers the squared deviation of the four valences from
//!    their targets (6 inside, 4 on the boundary) and neither new face folds;
//! 4. **tangential relaxation**: every free interior vertex moves to the area-weighted centroid
//!    of its incident faces' centroids, projected onto its tangent plane; a vertex on a boundary
//!    or feature line moves to the midpoint of its two line neighbours (it stays where a face
//!    around it would be flat there, or where it would come within a twentieth of the target
//!    length of a neighbour, as two vertices between the same two neighbours would);
//! 5. **projection** back onto the input surface: interior vertices to the closest point of the
//!    input faces, found by a walk over the input faces from the face the vertex was on (a
//!    local minimum of the distance; when it ends farther than a quarter of the target length
//!    the BVH confirms the global closest point), line vertices to the closest point of the
//!    input line they slide on (searched along the line).
//!
//! Collapses, flips and relaxation moves are also refused when they would move the surface
//! farther than `surface_tolerance` (a fraction of the target length) from where it was
//! (see [`IsotropicParams::surface_tolerance`]).
//!
//! After the last iteration, caps (an angle above 170 degrees) are removed by flips, then
//! slivers (a face with an angle below 30 degrees) by a flip that raises the smallest angle of the
//! two faces, else by a collapse of one of their edges under the collapse rules above; the
//! surface is projected once more when a collapse moved a vertex.
//!
//! Last, faces flat by the default [degeneracy test](crate::degeneracy) (projection can put
//! three vertices on one input edge) are removed: an edge of the face is flipped (the longest
//! first) when both new faces are oriented and not flat, else an edge is collapsed (the
//! shortest first) into an end that stays where it is (locked vertices and corners are never
//! removed, a boundary vertex only along the boundary), else a free vertex of the face on an
//! input edge is moved into an input face it touches, towards that face's centroid. No edit
//! makes a flat face or turns one over. This runs also without cap removal;
//! [`IsotropicReport::flat_faces`] counts what is left.
//!
//! Feature lines (connected sets of feature edges) shorter in total than two target lengths
//! (the shortest one with adaptive sizing) are dropped: the target length cannot represent
//! them, and their fixed ends would force slivers (on a noisy scan, most edges above the
//! feature angle are such isolated edges). A line that ends less than half a target length
//! from a vertex of another line is joined to it by the mesh edge between them: left apart, the
//! end is a fixed corner next to the other line, and the faces between them become caps that no
//! flip may remove.
//!
//! Constraints: boundary vertices stay on the input boundary polylines, feature edges (dihedral
//! angle above `feature_angle_deg`) are never flipped or collapsed across and their vertices
//! slide only along the input feature lines; corners (vertices where lines meet or end, or
//! where a line turns by more than the feature angle, 45 degrees without one), locked vertices
//! and isolated vertices never move and are never removed, with one exception in the sliver
//! pass: a corner where a line only turns, joined by a feature edge shorter than a tenth of the
//! target to another corner, is merged into it (the needles between two such corners cannot go
//! otherwise).
//! Splits, collapses and flips
//! keep the topology, so the output has the input's Euler characteristic, components and
//! boundary loops.
//!
//! Provenance: row `i` of `P` is the location of output vertex `i` on the input surface: one
//! entry 1.0 for a vertex that is an input vertex, two entries for a vertex on an input
//! boundary or feature edge, otherwise the three barycentric weights of an input face. With
//! `project` on (the default), `V_out = P * V_in` to rounding. Vertex attributes of the input are
//! carried through `P` (each column by its rule), face attributes from the input face under the
//! output face's centroid, corner attributes from the input faces on the output face's side of
//! every UV seam (a face never mixes the two sides of a seam). UV seams (interior edges whose
//! sides carry different corner values) are kept like feature lines by default
//! ([`IsotropicParams::keep_seams`]), so every output corner is interpolated exactly.
//!
//! Parallel passes (relaxation, projection) compute every vertex independently and apply the
//! results in index order, so the output does not depend on the thread count.
//!
//! ```
//! use meshcore::remesh::isotropic::{isotropic_remesh, IsotropicParams};
//! use meshcore::{generate, Mesh};
//! let (v, f) = generate::icosphere(3);
//! let mesh = Mesh::from_triangles(v, &f).unwrap();
//! let out = isotropic_remesh(&mesh, &IsotropicParams::new(0.2)).unwrap();
//! out.mesh.validate().unwrap();
//! assert_eq!(out.mesh.euler_characteristic(), 2);
//! assert_eq!(out.provenance.rows(), out.mesh.n_vertices());
//! assert!(out.report.band_fraction > 0.9);
//! ```

mod flat;
mod passes;
mod relax;
mod setup;
mod surface;
mod transfer;

#[cfg(test)]
mod tests;

use crate::mesh::Mesh;
use sprs::CsMat;

/// Curvature-adaptive sizing: the target edge length at a vertex is
/// `h = sqrt(6 e r - 3 e^2)` for the radius of curvature `r = 1 / kappa_max` and the
/// approximation tolerance `e`, clamped to `[min_edge, max_edge]` (PMP's formula), then graded:
/// lowered to the largest field with `h(v) <= h(w) + gradation * |v - w|` along every input
/// edge, so the size grows by at most a factor `1 + gradation` over one edge instead of jumping
/// where the curvature does. `gradation = f64::INFINITY` turns grading off.
///
/// ```
/// let s = meshcore::remesh::isotropic::AdaptiveSizing::new(0.01, 0.1, 0.001);
/// assert_eq!((s.min_edge, s.gradation), (0.01, 0.3));
/// let ungraded = s.with_gradation(f64::INFINITY);
/// assert!(ungraded.gradation.is_infinite());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSizing {
    /// The shortest target edge length.
    pub min_edge: f64,
    /// The longest target edge length.
    pub max_edge: f64,
    /// The approximation tolerance `e` (distance between the surface and an edge's chord).
    pub error: f64,
    /// How fast the target may grow with distance (see above; `>= 0`, infinite: no grading).
    pub gradation: f64,
}

impl AdaptiveSizing {
    /// The default [`AdaptiveSizing::gradation`].
    pub const DEFAULT_GRADATION: f64 = 0.3;

    /// Sizing clamped to `[min_edge, max_edge]` with tolerance `error` and the default
    /// gradation.
    pub fn new(min_edge: f64, max_edge: f64, error: f64) -> Self {
        AdaptiveSizing {
            min_edge,
            max_edge,
            error,
            gradation: Self::DEFAULT_GRADATION,
        }
    }

    /// The same sizing with another gradation.
    pub fn with_gradation(self, gradation: f64) -> Self {
        AdaptiveSizing { gradation, ..self }
    }
}

/// How tangential relaxation places a vertex.
///
/// ```
/// use meshcore::remesh::isotropic::Relaxation;
/// assert_eq!(Relaxation::default(), Relaxation::Area);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Relaxation {
    /// The mean of the neighbouring vertices.
    Uniform,
    /// The area-weighted mean of the incident faces' centroids.
    #[default]
    Area,
}

/// Parameters of [`isotropic_remesh`].
///
/// ```
/// let p = meshcore::remesh::isotropic::IsotropicParams::new(0.05);
/// assert_eq!((p.iterations, p.project), (10, true));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct IsotropicParams {
    /// The target edge length `L` (with adaptive sizing: only used where no sizing applies).
    pub target_edge: f64,
    /// Iterations of split / collapse / flip / relax / project. Default 10, as PMP and pymeshlab.
    pub iterations: usize,
    /// Edges whose dihedral angle (between the face normals) is above this many degrees are
    /// feature edges: kept, never flipped or collapsed across; their vertices slide along them.
    pub feature_angle_deg: Option<f64>,
    /// Curvature-adaptive target lengths instead of the uniform `target_edge`.
    pub adaptive: Option<AdaptiveSizing>,
    /// Per input vertex (length `vertex_capacity()` of the input, or empty): locked vertices are
    /// never moved or removed, and edges between two locked vertices are never split, collapsed
    /// or flipped.
    pub locked: Vec<bool>,
    /// Project onto the input surface after every relaxation (default true).
    pub project: bool,
    /// How relaxation places vertices (default area-weighted).
    pub relaxation: Relaxation,
    /// Remove caps (angles above 170 degrees) and slivers (angles below 30 degrees) by flips and
    /// collapses at the end (default true).
    pub remove_caps: bool,
    /// Surface tolerance as a fraction of the local target length (default 0.1; `None`, zero,
    /// negative or NaN: no
    /// check): a collapse, flip or relaxation move is refused when a point of the current surface
    /// it replaces (the removed vertex, the flipped edge's midpoint, the moved vertex's old
    /// position) would end farther than this from the new faces, or the new edge's midpoint
    /// farther from the old faces. This keeps thin and highly curved parts (ears, lips) that
    /// the target length cannot resolve.
    pub surface_tolerance: Option<f64>,
    /// Keep UV seams (default true): when the input has corner attributes, every interior edge
    /// whose two sides carry different corner values (a seam of a UV map) is kept like a
    /// feature edge, so no output face straddles a seam and every output corner is
    /// interpolated on its own side of every seam. Off: faces may cross seams, and a corner
    /// across a seam takes the values of the face's own side at the nearest point.
    pub keep_seams: bool,
    /// The most output faces accepted, checked on the estimate before any work
    /// ([`IsotropicError::TooManyFaces`]; default [`DEFAULT_MAX_FACES`](crate::remesh::DEFAULT_MAX_FACES)).
    pub max_faces: usize,
}

impl IsotropicParams {
    /// Defaults for target edge length `target_edge`: 10 iterations, no features, uniform
    /// sizing, nothing locked, projection on, area-weighted relaxation, cap removal on, surface
    /// tolerance 0.1 of the target length, UV seams kept.
    pub fn new(target_edge: f64) -> Self {
        IsotropicParams {
            target_edge,
            iterations: 10,
            feature_angle_deg: None,
            adaptive: None,
            locked: Vec::new(),
            project: true,
            relaxation: Relaxation::Area,
            remove_caps: true,
            surface_tolerance: Some(0.1),
            keep_seams: true,
            max_faces: crate::remesh::DEFAULT_MAX_FACES,
        }
    }
}

/// What [`isotropic_remesh`] did and the quality of its output.
///
/// ```
/// let r = meshcore::remesh::isotropic::IsotropicReport::default();
/// assert_eq!(r.splits, 0);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct IsotropicReport {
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
    /// Edge collapses.
    pub collapses: usize,
    /// Valence flips.
    pub flips: usize,
    /// Cap- and sliver-removal flips.
    pub cap_flips: usize,
    /// Flips and collapses of the last pass that removed faces flat by the default
    /// [degeneracy test](crate::degeneracy).
    pub flat_removals: usize,
    /// Output faces flat by that test that no allowed edit could remove: 0 unless every edit
    /// around such a face is forbidden (locked vertices, corners, feature and boundary edges,
    /// the link condition) or would make another flat face or turn one over.
    pub flat_faces: usize,
    /// Iterations run.
    pub iterations: usize,
    /// Input edges marked as feature edges (after dropping lines shorter than two target
    /// lengths).
    pub feature_edges: usize,
    /// Input edges kept as UV seams (see [`IsotropicParams::keep_seams`]; an edge that is both
    /// counts in `feature_edges` only).
    pub seam_edges: usize,
    /// Shortest output edge.
    pub edge_min: f64,
    /// Mean output edge length.
    pub edge_mean: f64,
    /// Longest output edge.
    pub edge_max: f64,
    /// Fraction of output edges with length in `[4/5 t, 4/3 t]` for their target `t`.
    pub band_fraction: f64,
    /// Smallest angle of the output, in degrees.
    pub min_angle_deg: f64,
    /// Largest angle of the output, in degrees.
    pub max_angle_deg: f64,
}

/// The remeshed surface and where everything in it lies on the input.
#[derive(Debug, Clone)]
pub struct IsotropicRemesh {
    /// The output mesh (compact, input attributes carried over).
    pub mesh: Mesh,
    /// `N_out x N_in` (over the input's live vertices in index order): each row the barycentric
    /// location of an output vertex on the input surface, non-negative, summing to 1.
    pub provenance: CsMat<f64>,
    /// Output face -> the input face holding the projection of its centroid.
    pub face_provenance: Vec<u32>,
    /// Counts and quality measures.
    pub report: IsotropicReport,
}

/// Why [`isotropic_remesh`] could not run; each variant names the offending value or element.
///
/// ```
/// use meshcore::remesh::isotropic::{isotropic_remesh, IsotropicError, IsotropicParams};
/// let (v, f) = meshcore::generate::icosphere(1);
/// let m = meshcore::Mesh::from_triangles(v, &f).unwrap();
/// let err = isotropic_remesh(&m, &IsotropicParams::new(-1.0)).unwrap_err();
/// assert_eq!(err, IsotropicError::InvalidTargetEdge(-1.0));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IsotropicError {
    /// The target edge length is not positive and finite.
    #[error("the target edge length must be positive and finite, got {0}")]
    InvalidTargetEdge(f64),
    /// The feature angle is not in `[0, 180]` degrees.
    #[error("the feature angle must be in [0, 180] degrees, got {0}")]
    InvalidFeatureAngle(f64),
    /// The adaptive sizing bounds are unusable.
    #[error(
        "adaptive sizing needs 0 < min_edge <= max_edge and error > 0 (all finite), got min {min_edge}, max {max_edge}, error {error}"
    )]
    InvalidSizing {
        /// The given minimum.
        min_edge: f64,
        /// The given maximum.
        max_edge: f64,
        /// The given tolerance.
        error: f64,
    },
    /// The adaptive sizing's gradation is negative or NaN.
    #[error("adaptive sizing needs a gradation >= 0 (infinite: no grading), got {0}")]
    InvalidGradation(f64),
    /// The lock flags have another length than the input's vertex slots.
    #[error("the lock flags have {got} entries, the mesh has {expected} vertex slots")]
    LockedLength {
        /// The input's vertex capacity.
        expected: usize,
        /// The number of flags.
        got: usize,
    },
    /// A vertex position is NaN, infinite or outside the [supported range](crate::range).
    #[error(transparent)]
    Coordinate(#[from] crate::range::CoordinateError),
    /// The input has no faces.
    #[error("the mesh has no faces")]
    NoFaces,
    /// The target length is so small that the estimated output (see
    /// [`estimated_faces`](crate::remesh::budget::estimated_faces)) is over `max_faces`.
    #[error(
        "the target edge length {target_edge:e} would give about {estimated_faces:.3e} faces \
         (about {} of memory), more than the limit of {limit} faces (raise `max_faces`, on the command line `--max-faces`)",
        crate::remesh::memory_text(*estimated_faces)
    )]
    TooManyFaces {
        /// The smallest target length in use.
        target_edge: f64,
        /// The estimated output face count.
        estimated_faces: f64,
        /// The largest face count accepted (`max_faces`).
        limit: usize,
    },
    /// The remeshing grew to many times its estimate and was stopped: the input is degenerate
    /// where splits and collapses feed each other (a needle triangle thinner than the target
    /// length by orders of magnitude).
    #[error(
        "the remeshing was stopped at {faces} faces, 8 times the estimated {estimated_faces:.0}: \
         the input is degenerate for this target length (needle faces far thinner than it); \
         repair or correct it first"
    )]
    Runaway {
        /// Faces when it was stopped.
        faces: usize,
        /// The estimated output face count.
        estimated_faces: f64,
    },
    /// The smallest target length is below what the coordinates can resolve (see
    /// [`resolution_floor`](crate::remesh::budget::resolution_floor)).
    #[error(
        "the target edge length {target_edge:e} is below the resolution of coordinates as large \
         as {magnitude:e} (at least {floor:e} = 2^10 times their spacing)"
    )]
    BelowResolution {
        /// The smallest target length in use.
        target_edge: f64,
        /// The largest coordinate magnitude of the mesh.
        magnitude: f64,
        /// The shortest target length accepted there.
        floor: f64,
    },
}

/// Where a running [`isotropic_remesh_with_progress`] is, reported after every iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IsotropicProgress {
    /// Iterations done: 1 after the first, `iterations` after the last.
    pub iteration: usize,
    /// Iterations asked for ([`IsotropicParams::iterations`]).
    pub iterations: usize,
    /// Faces of the mesh after this iteration.
    pub faces: usize,
}

/// Remeshes `mesh` isotropically; see the [module docs](self).
pub fn isotropic_remesh(
    mesh: &Mesh,
    params: &IsotropicParams,
) -> Result<IsotropicRemesh, IsotropicError> {
    setup::run(mesh, params, &mut |_| {})
}

/// [`isotropic_remesh`], calling `progress` after every iteration (for a progress bar on
/// large meshes; the result is the same).
///
/// ```
/// use meshcore::remesh::isotropic::{isotropic_remesh_with_progress, IsotropicParams};
/// let (v, f) = meshcore::generate::icosphere(2);
/// let m = meshcore::Mesh::from_triangles(v, &f).unwrap();
/// let mut p = IsotropicParams::new(0.3);
/// p.iterations = 3;
/// let mut seen = Vec::new();
/// isotropic_remesh_with_progress(&m, &p, &mut |at| seen.push(at.iteration)).unwrap();
/// assert_eq!(seen, vec![1, 2, 3]);
/// ```
pub fn isotropic_remesh_with_progress(
    mesh: &Mesh,
    params: &IsotropicParams,
    progress: &mut dyn FnMut(IsotropicProgress),
) -> Result<IsotropicRemesh, IsotropicError> {
    setup::run(mesh, params, progress)
}
