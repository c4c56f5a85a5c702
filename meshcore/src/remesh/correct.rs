//! The paper's topology correction, run after every deformation step: split every edge longer
//! than `max_edge`, resolve folded faces, remove geometrically invalid (tiny) faces, and record
//! the provenance of every output vertex, face and corner.
//!
//! Resolution never deletes faces: a fold is resolved by an edge flip when that removes it,
//! otherwise by collapsing the face's shortest edge to its midpoint; a tiny face by collapsing its
//! shortest edge (a needle) or flipping its longest edge (a cap). Locked vertices are never moved
//! and never part of a flip or a collapse; an edge between two locked vertices is never split.
//! Vertices move only through what the provenance matrix records: `V_out = P * V_in`.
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

use super::provenance::{attach_identity, provenance_matrix, ProvenanceRow};
use crate::attributes::AttributeRule;
use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use crate::ops::geometry::{cross, dot, sub};
use sprs::{CsMat, TriMat};

const VERTEX_ROWS: &str = "__correct.provenance";
const CORNER_ROWS: &str = "__correct.corner_provenance";
const SOURCE_FACE: &str = "__correct.source_face";
const REFERENCE: &str = "__correct.reference";
const LOCKED: &str = "__correct.locked";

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
    /// A face is tiny when its area is below `area_tolerance * max_edge^2`.
    pub area_tolerance: f64,
    /// Rounds of split / fold / tiny-face passes before giving up (what is left is reported).
    pub max_rounds: usize,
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
    /// Tiny faces removed (by collapse or flip).
    pub removed_faces: usize,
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
    /// The corrected mesh (compact; input attributes carried by their rules).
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
}

fn area_vector(p: [[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(p[1], p[0]), sub(p[2], p[0]))
}

struct Corrector {
    mesh: Mesh,
    max_edge: f64,
    min_area: f64,
    has_reference: bool,
    report: CorrectionReport,
}

impl Corrector {
    fn locked(&self, v: VertexId) -> bool {
        self.mesh
            .vertex_attributes()
            .get::<bool>(LOCKED)
            .map(|l| l[v.index()])
            .unwrap_or(false)
    }

    fn reference(&self, v: VertexId) -> [f64; 3] {
        self.mesh
            .vertex_attributes()
            .get::<[f64; 3]>(REFERENCE)
            .map(|r| r[v.index()])
            .unwrap_or([0.0; 3])
    }

    /// The direction a face's normal should have: the reference face normal, or the sum of the
    /// neighbouring faces' area vectors.
    fn expected_normal(&self, f: FaceId) -> [f64; 3] {
        if self.has_reference {
            area_vector(self.mesh.face_vertices(f).map(|v| self.reference(v)))
        } else {
            let mut n = [0.0; 3];
            for h in self.mesh.face_corners(f) {
                if let Some(g) = self.mesh.face(h.twin()) {
                    let a = self.mesh.face_area_vector(g);
                    n = [n[0] + a[0], n[1] + a[1], n[2] + a[2]];
                }
            }
            n
        }
    }

    fn is_folded(&self, f: FaceId) -> bool {
        dot(self.mesh.face_area_vector(f), self.expected_normal(f)) < 0.0
    }

    fn is_tiny(&self, f: FaceId) -> bool {
        self.mesh.face_area(f) < self.min_area
    }

    /// The edges that must be left as they are ("pinned"): those whose ends are both locked,
    /// and, transitively, the other edges of every face that has a pinned edge longer than
    /// `max_edge` (such a face can never have all its edges short, so splitting its other edges
    /// would never end). Also returns the number of locked edges longer than `max_edge`.
    fn pinned_edges(&self) -> (Vec<bool>, usize) {
        let locked = self.mesh.vertex_attributes().get::<bool>(LOCKED).ok();
        let mut pinned = vec![false; self.mesh.edge_capacity()];
        let Some(locked) = locked else {
            return (pinned, 0);
        };
        let mut queue = Vec::new();
        for e in self.mesh.edges() {
            let [a, b] = self.mesh.edge_vertices(e);
            if locked[a.index()] && locked[b.index()] {
                pinned[e.index()] = true;
                if self.mesh.edge_length(e) > self.max_edge {
                    queue.push(e);
                }
            }
        }
        let locked_long = queue.len();
        while let Some(e) = queue.pop() {
            for h in [e.halfedge(0), e.halfedge(1)] {
                if let Some(f) = self.mesh.face(h) {
                    for k in self.mesh.face_corners(f) {
                        let k = k.edge();
                        if !pinned[k.index()] {
                            pinned[k.index()] = true;
                            if self.mesh.edge_length(k) > self.max_edge {
                                queue.push(k);
                            }
                        }
                    }
                }
            }
        }
        (pinned, locked_long)
    }

    /// Splits every edge longer than `max_edge` that is not pinned, longest first, until none
    /// is left.
    fn split_long_edges(&mut self) -> usize {
        let mut total = 0;
        loop {
            let (pinned, locked_long) = self.pinned_edges();
            self.report.locked_long_edges = locked_long;
            let mut long: Vec<(f64, EdgeId)> = self
                .mesh
                .edges()
                .filter(|e| !pinned[e.index()])
                .map(|e| (self.mesh.edge_length(e), e))
                .filter(|&(l, _)| l > self.max_edge)
                .collect();
            if long.is_empty() {
                return total;
            }
            long.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
            for (_, e) in long {
                if self.mesh.is_valid_edge(e) && self.mesh.edge_length(e) > self.max_edge {
                    // Splitting a live edge at the midpoint cannot fail.
                    if self.mesh.split_edge(e, 0.5).is_ok() {
                        total += 1;
                    }
                }
            }
        }
    }

    fn can_touch(&self, vs: &[VertexId]) -> bool {
        vs.iter().all(|&v| !self.locked(v))
    }

    /// Flips `e` if allowed, no locked vertex is involved, and neither new face would be folded
    /// or tiny. The new faces are judged before the flip, so a refused flip changes nothing.
    fn try_flip(&mut self, e: EdgeId) -> bool {
        if self.mesh.check_flip(e).is_err() {
            return false;
        }
        let m = &self.mesh;
        let h = e.halfedge(0);
        let o = h.twin();
        let (hn, hp, on, op) = (m.next(h), m.prev(h), m.next(o), m.prev(o));
        let (a, b) = (m.from_vertex(h), m.to_vertex(h));
        let (c, d) = (m.to_vertex(hn), m.to_vertex(on));
        if !self.can_touch(&[a, b, c, d]) {
            return false;
        }
        // After the flip: faces (a, d, c) and (b, c, d).
        let new = [[a, d, c], [b, c, d]];
        let areas = new.map(|t| area_vector(t.map(|v| m.position(v))));
        let across = |k: HalfedgeId| {
            m.face(k.twin())
                .map(|g| m.face_area_vector(g))
                .unwrap_or([0.0; 3])
        };
        let expected = if self.has_reference {
            new.map(|t| area_vector(t.map(|v| self.reference(v))))
        } else {
            let add = |x: [f64; 3], y: [f64; 3], z: [f64; 3]| {
                [x[0] + y[0] + z[0], x[1] + y[1] + z[1], x[2] + y[2] + z[2]]
            };
            [
                add(across(on), areas[1], across(hp)),
                add(across(hn), areas[0], across(op)),
            ]
        };
        for k in 0..2 {
            let a2 = dot(areas[k], areas[k]).sqrt();
            if 0.5 * a2 < self.min_area || dot(areas[k], expected[k]) < 0.0 {
                return false;
            }
        }
        self.mesh.flip_edge(e).is_ok()
    }

    /// Collapses the shortest collapsible edge of `f` to its midpoint.
    fn try_collapse_shortest(&mut self, f: FaceId) -> bool {
        let mut edges: Vec<(f64, HalfedgeId)> = self
            .mesh
            .face_corners(f)
            .into_iter()
            .map(|h| (self.mesh.edge_length(h.edge()), h))
            .collect();
        edges.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, h) in edges {
            let ends = [self.mesh.from_vertex(h), self.mesh.to_vertex(h)];
            if self.can_touch(&ends)
                && self.mesh.check_collapse(h).is_ok()
                && self.mesh.collapse_edge_at(h, 0.5).is_ok()
            {
                return true;
            }
        }
        false
    }

    fn fix_folds(&mut self) -> usize {
        let folded: Vec<FaceId> = self.mesh.faces().filter(|&f| self.is_folded(f)).collect();
        let mut fixed = 0;
        for f in folded {
            if !self.mesh.is_valid_face(f) || !self.is_folded(f) {
                continue;
            }
            let edges = self.mesh.face_corners(f).map(|h| h.edge());
            if edges.into_iter().any(|e| self.try_flip(e)) {
                self.report.folds_fixed_by_flip += 1;
                fixed += 1;
            } else if self.try_collapse_shortest(f) {
                self.report.folds_fixed_by_collapse += 1;
                fixed += 1;
            }
        }
        fixed
    }

    fn remove_tiny_faces(&mut self) -> usize {
        let tiny: Vec<FaceId> = self.mesh.faces().filter(|&f| self.is_tiny(f)).collect();
        let mut removed = 0;
        for f in tiny {
            if !self.mesh.is_valid_face(f) || !self.is_tiny(f) {
                continue;
            }
            let [a, b, c] = self.mesh.face_corners(f);
            let mut by_length = [a, b, c].map(|h| (self.mesh.edge_length(h.edge()), h.edge()));
            by_length.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
            // A needle has one short edge: collapse it. A cap has one long edge opposite an
            // angle near 180 degrees: flip it.
            let longest = by_length[0].1;
            if self.try_collapse_shortest(f) || self.try_flip(longest) {
                removed += 1;
            }
        }
        self.report.removed_faces += removed;
        removed
    }
}

/// Runs the topology correction; see the [module docs](self).
pub fn correct_topology(
    mesh: &Mesh,
    params: &CorrectionParams,
) -> Result<Correction, CorrectionError> {
    if !(params.max_edge.is_finite() && params.max_edge > 0.0) {
        return Err(CorrectionError::InvalidMaxEdge(params.max_edge));
    }
    let mut work = mesh.clone();
    let maps = work.compact();
    let n_in = work.n_vertices();
    let f_in = work.n_faces();
    // Per-vertex inputs are given for the input's vertex slots; bring them to the compact order.
    let to_compact = |len: usize| -> Vec<usize> {
        (0..len)
            .filter(|&i| maps.vertices.get(i).is_some_and(|v| v.is_valid()))
            .collect()
    };
    if let Some(r) = &params.reference {
        if r.len() != mesh.vertex_capacity() {
            return Err(CorrectionError::ReferenceLength {
                expected: mesh.vertex_capacity(),
                got: r.len(),
            });
        }
        if let Some(i) = r.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(CorrectionError::NonFiniteReference(i));
        }
        let values: Vec<[f64; 3]> = to_compact(r.len()).into_iter().map(|i| r[i]).collect();
        work.vertex_attributes_mut().remove(REFERENCE);
        work.vertex_attributes_mut()
            .insert_values(REFERENCE, values, [0.0; 3], AttributeRule::Interpolate)
            .ok();
    }
    if !params.locked.is_empty() {
        if params.locked.len() != mesh.vertex_capacity() {
            return Err(CorrectionError::LockedLength {
                expected: mesh.vertex_capacity(),
                got: params.locked.len(),
            });
        }
        let values: Vec<bool> = to_compact(params.locked.len())
            .into_iter()
            .map(|i| params.locked[i])
            .collect();
        work.vertex_attributes_mut().remove(LOCKED);
        work.vertex_attributes_mut()
            .insert_values(LOCKED, values, false, AttributeRule::Default)
            .ok();
    }
    for name in [VERTEX_ROWS, CORNER_ROWS, SOURCE_FACE] {
        work.vertex_attributes_mut().remove(name);
        work.corner_attributes_mut().remove(name);
        work.face_attributes_mut().remove(name);
    }
    attach_identity(&mut work, VERTEX_ROWS).ok();
    let faces_src: Vec<u32> = (0..f_in as u32).collect();
    work.face_attributes_mut()
        .insert_values(SOURCE_FACE, faces_src, u32::MAX, AttributeRule::Copy)
        .ok();
    let mut corner_rows = vec![ProvenanceRow::default(); work.halfedge_capacity()];
    for f in work.faces() {
        for (k, h) in work.face_corners(f).into_iter().enumerate() {
            corner_rows[h.index()] = ProvenanceRow::identity(3 * f.0 + k as u32);
        }
    }
    work.corner_attributes_mut()
        .insert_values(
            CORNER_ROWS,
            corner_rows,
            ProvenanceRow::default(),
            AttributeRule::Interpolate,
        )
        .ok();

    let mut c = Corrector {
        mesh: work,
        max_edge: params.max_edge,
        min_area: params.area_tolerance * params.max_edge * params.max_edge,
        has_reference: params.reference.is_some(),
        report: CorrectionReport {
            vertices_in: n_in,
            faces_in: f_in,
            ..Default::default()
        },
    };
    for round in 0..params.max_rounds.max(1) {
        c.report.rounds = round + 1;
        c.report.splits += c.split_long_edges();
        let folds = c.fix_folds();
        let tiny = c.remove_tiny_faces();
        if folds == 0 && tiny == 0 {
            break;
        }
    }
    // Collapses may have lengthened edges: the last pass is always a split pass.
    c.report.splits += c.split_long_edges();
    c.mesh.compact();

    let mesh = &c.mesh;
    let mut report = c.report.clone();
    report.folds_remaining = mesh.faces().filter(|&f| c.is_folded(f)).count();
    report.tiny_faces_remaining = mesh.faces().filter(|&f| c.is_tiny(f)).count();
    report.vertices_out = mesh.n_vertices();
    report.faces_out = mesh.n_faces();
    let (pinned, _) = c.pinned_edges();
    for e in mesh.edges() {
        let l = mesh.edge_length(e);
        report.max_edge_out = report.max_edge_out.max(l);
        if !pinned[e.index()] {
            report.max_unlocked_edge_out = report.max_unlocked_edge_out.max(l);
        } else if l > params.max_edge {
            report.pinned_long_edges += 1;
        }
    }
    let provenance = provenance_matrix(mesh, VERTEX_ROWS, n_in).expect("attached above");
    let face_provenance = {
        let src = mesh
            .face_attributes()
            .get::<u32>(SOURCE_FACE)
            .expect("attached above");
        mesh.faces().map(|f| src[f.index()]).collect()
    };
    let corner_provenance = {
        let rows = mesh
            .corner_attributes()
            .get::<ProvenanceRow>(CORNER_ROWS)
            .expect("attached above");
        let mut tri = TriMat::new((3 * mesh.n_faces(), 3 * f_in));
        for (i, f) in mesh.faces().enumerate() {
            for (k, h) in mesh.face_corners(f).into_iter().enumerate() {
                for &(col, w) in &rows[h.index()].0 {
                    tri.add_triplet(3 * i + k, col as usize, w);
                }
            }
        }
        tri.to_csr()
    };
    let mut mesh = c.mesh;
    for name in [VERTEX_ROWS, REFERENCE, LOCKED] {
        mesh.vertex_attributes_mut().remove(name);
    }
    mesh.corner_attributes_mut().remove(CORNER_ROWS);
    mesh.face_attributes_mut().remove(SOURCE_FACE);
    Ok(Correction {
        mesh,
        provenance,
        face_provenance,
        corner_provenance,
        report,
    })
}
