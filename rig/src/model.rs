//! The head model type: template, bases, joints, skin weights, UVs and regions.
//!
//! A [`HeadModel`] is a FLAME-style rig with arbitrary counts: `N` vertices, `S` identity
//! (shape) components, `E` expression components and `K` joints. It is built from a plain
//! [`HeadModelParts`] by [`HeadModel::new`], which runs every load-time check and returns a
//! [`ModelError`] naming the offending element.
//!
//! # Memory layout of the bases
//! Every basis is a [`Basis`]: a dense row-major matrix with `3 N` rows and `L` columns whose
//! element `(v, axis, l)` (vertex `v`, coordinate `axis` in `0..3`, component `l`) sits at flat
//! index `(3 v + axis) * L + l`. This is exactly the C-order memory of FLAME's `(N, 3, L)` arrays
//! (`shapedirs[:, :, :300]`, `shapedirs[:, :, 300:]`, `posedirs`), so a loader copies them as they
//! are (after splitting the identity and expression columns of `shapedirs`). Values are stored as
//! `f32` or `f64` ([`BasisData`]); all arithmetic accumulates in `f64`.
//!
//! The pose-corrective basis has `L = 9 (K - 1)` columns: column `9 (j - 1) + 3 r + c` multiplies
//! entry `(r, c)` of `R_j - I` for joint `j >= 1` (FLAME's `lrotmin` feature).

use sprs::CsMat;
use std::collections::BTreeMap;
use std::fmt;
use std::sync::OnceLock;

/// How far a vertex's skin weights may sum away from 1 before [`HeadModel::new`] refuses them.
pub const WEIGHT_SUM_TOLERANCE: f64 = 1e-5;

/// The stored values of a [`Basis`]: single or double precision.
#[derive(Clone, PartialEq)]
pub enum BasisData {
    /// Single precision storage (half the bytes to stream per frame).
    F32(Vec<f32>),
    /// Double precision storage (exact parity with float64 references).
    F64(Vec<f64>),
}

/// A dense per-vertex basis with `3 N` rows and `L` columns, row-major (see the module docs).
///
/// ```
/// use rig::model::Basis;
/// // 2 vertices, 1 component: vertex 1 moves along +y.
/// let b = Basis::from_f64(2, 1, vec![0.0, 0.0, 0.0, 0.0, 1.0, 0.0]).unwrap();
/// assert_eq!(b.get(1, 1, 0), 1.0);
/// assert_eq!(b.n_components(), 1);
/// ```
#[derive(Clone, PartialEq)]
pub struct Basis {
    n_vertices: usize,
    n_components: usize,
    data: BasisData,
}

impl Basis {
    /// A basis from `f64` values in the `(N, 3, L)` C-order layout.
    ///
    /// Fails with [`ModelError::BasisLength`] if `data.len() != 3 N L`.
    pub fn from_f64(
        n_vertices: usize,
        n_components: usize,
        data: Vec<f64>,
    ) -> Result<Self, ModelError> {
        Self::new(n_vertices, n_components, BasisData::F64(data))
    }

    /// A basis from `f32` values in the `(N, 3, L)` C-order layout.
    ///
    /// ```
    /// let b = rig::model::Basis::from_f32(1, 2, vec![0.0; 6]).unwrap();
    /// assert!(b.is_f32());
    /// ```
    pub fn from_f32(
        n_vertices: usize,
        n_components: usize,
        data: Vec<f32>,
    ) -> Result<Self, ModelError> {
        Self::new(n_vertices, n_components, BasisData::F32(data))
    }

    /// A basis with no components for `n_vertices` vertices.
    ///
    /// ```
    /// assert_eq!(rig::model::Basis::empty(10).n_components(), 0);
    /// ```
    pub fn empty(n_vertices: usize) -> Self {
        Basis {
            n_vertices,
            n_components: 0,
            data: BasisData::F64(Vec::new()),
        }
    }

    /// A basis from stored data; checks the length.
    pub fn new(
        n_vertices: usize,
        n_components: usize,
        data: BasisData,
    ) -> Result<Self, ModelError> {
        let len = match &data {
            BasisData::F32(d) => d.len(),
            BasisData::F64(d) => d.len(),
        };
        let expected = n_vertices
            .checked_mul(3)
            .and_then(|r| r.checked_mul(n_components));
        if expected != Some(len) {
            return Err(ModelError::BasisLength {
                n_vertices,
                n_components,
                len,
            });
        }
        Ok(Basis {
            n_vertices,
            n_components,
            data,
        })
    }

    /// The number of vertices `N` (the matrix has `3 N` rows).
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// The number of components `L` (columns).
    pub fn n_components(&self) -> usize {
        self.n_components
    }

    /// The stored values.
    pub fn data(&self) -> &BasisData {
        &self.data
    }

    /// Whether the values are stored in single precision.
    pub fn is_f32(&self) -> bool {
        matches!(self.data, BasisData::F32(_))
    }

    /// Element `(vertex, axis, component)` as `f64`. Panics if out of range (like slice indexing).
    pub fn get(&self, vertex: usize, axis: usize, component: usize) -> f64 {
        let i = (3 * vertex + axis) * self.n_components + component;
        match &self.data {
            BasisData::F32(d) => f64::from(d[i]),
            BasisData::F64(d) => d[i],
        }
    }

    /// All values as `f64`, in the documented layout.
    pub fn to_f64_vec(&self) -> Vec<f64> {
        match &self.data {
            BasisData::F32(d) => d.iter().map(|&x| f64::from(x)).collect(),
            BasisData::F64(d) => d.clone(),
        }
    }

    /// The same basis stored in single precision (values rounded to nearest).
    ///
    /// ```
    /// let b = rig::model::Basis::from_f64(1, 1, vec![0.5, 0.25, 1.0]).unwrap();
    /// assert_eq!(b.to_f32().get(0, 1, 0), 0.25);
    /// ```
    pub fn to_f32(&self) -> Basis {
        let data = match &self.data {
            BasisData::F32(d) => d.clone(),
            BasisData::F64(d) => d.iter().map(|&x| x as f32).collect(),
        };
        Basis {
            n_vertices: self.n_vertices,
            n_components: self.n_components,
            data: BasisData::F32(data),
        }
    }

    /// The bytes the stored values occupy.
    pub fn byte_len(&self) -> usize {
        match &self.data {
            BasisData::F32(d) => d.len() * 4,
            BasisData::F64(d) => d.len() * 8,
        }
    }

    /// Index of the first non-finite value, if any.
    fn first_non_finite(&self) -> Option<usize> {
        match &self.data {
            BasisData::F32(d) => first_non_finite(d, |x| x.is_finite()),
            BasisData::F64(d) => first_non_finite(d, |x| x.is_finite()),
        }
    }
}

/// The index of the first value `finite` rejects. Blocks are tested with a branch-free fold (which
/// vectorises) and only a failing block is searched.
fn first_non_finite<T: Copy>(d: &[T], finite: impl Fn(T) -> bool) -> Option<usize> {
    const BLOCK: usize = 1024;
    d.chunks(BLOCK).enumerate().find_map(|(b, chunk)| {
        if chunk.iter().fold(true, |ok, &x| ok & finite(x)) {
            None
        } else {
            chunk
                .iter()
                .position(|&x| !finite(x))
                .map(|i| b * BLOCK + i)
        }
    })
}

impl fmt::Debug for Basis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Basis")
            .field("n_vertices", &self.n_vertices)
            .field("n_components", &self.n_components)
            .field("precision", &if self.is_f32() { "f32" } else { "f64" })
            .finish()
    }
}

/// Per-corner texture coordinates: a UV table and, for every face, the UV index of each corner
/// (in the order of the face's vertices). Seams are kept: one vertex may have several UVs.
#[derive(Debug, Clone, PartialEq)]
pub struct UvLayout {
    /// Texture coordinates `(u, v)`, FLAME's `vt`.
    pub coords: Vec<[f64; 2]>,
    /// Per face, the UV index of each corner, FLAME's `ft`; same length as the faces.
    pub faces: Vec<[u32; 3]>,
}

/// Optional eyelid blendshapes, added after skinning in posed space:
/// `v += right * e[1] + left * e[0]` for eyelid coefficients `e = [left, right]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Eyelids {
    /// Left eyelid offsets, one per vertex (metrical-tracker's `l_eyelid.npy`).
    pub left: Vec<[f64; 3]>,
    /// Right eyelid offsets, one per vertex (`r_eyelid.npy`).
    pub right: Vec<[f64; 3]>,
}

/// The plain parts of a head model, before checks. Every field is public; build one and pass it
/// to [`HeadModel::new`].
///
/// ```
/// use rig::model::{Basis, HeadModel, HeadModelParts};
/// use sprs::{CsMat, TriMat};
/// // One triangle, one joint that every vertex follows.
/// let mut reg = TriMat::new((1, 3));
/// let mut w = TriMat::new((3, 1));
/// for v in 0..3 {
///     reg.add_triplet(0, v, 1.0 / 3.0);
///     w.add_triplet(v, 0, 1.0);
/// }
/// let parts = HeadModelParts {
///     template: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
///     shape_basis: Basis::empty(3),
///     expression_basis: Basis::empty(3),
///     pose_basis: Basis::empty(3),
///     joint_regressor: reg.to_csr(),
///     parents: vec![None],
///     skin_weights: w.to_csr(),
///     faces: vec![[0, 1, 2]],
///     uvs: None,
///     regions: Default::default(),
///     eyelids: None,
/// };
/// let model = HeadModel::new(parts).unwrap();
/// assert_eq!(model.n_joints(), 1);
/// assert!((model.rest_joints()[0][0] - 1.0 / 3.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct HeadModelParts {
    /// Rest template, one position per vertex (FLAME's `v_template`), metres.
    pub template: Vec<[f64; 3]>,
    /// Identity basis, `S` components (FLAME's `shapedirs[:, :, :300]`).
    pub shape_basis: Basis,
    /// Expression basis, `E` components (FLAME's `shapedirs[:, :, 300:]`).
    pub expression_basis: Basis,
    /// Pose correctives, `9 (K - 1)` components (FLAME's `posedirs`), or none at all (0 columns).
    pub pose_basis: Basis,
    /// Joint regressor, `K x N` (FLAME's `J_regressor`). Any storage order.
    pub joint_regressor: CsMat<f64>,
    /// Parent of each joint; `None` for a root. Parents come before children.
    pub parents: Vec<Option<usize>>,
    /// Skin weights, `N x K` (FLAME's `weights`); every row sums to 1. Any storage order.
    pub skin_weights: CsMat<f64>,
    /// Triangles, indices into the template.
    pub faces: Vec<[u32; 3]>,
    /// Per-corner UVs, if the model has a texture layout.
    pub uvs: Option<UvLayout>,
    /// Named vertex regions (FLAME's mask names where they exist: `face`, `scalp`, `neck`, ...).
    pub regions: BTreeMap<String, Vec<u32>>,
    /// Optional eyelid blendshapes.
    pub eyelids: Option<Eyelids>,
}

/// Why a set of [`HeadModelParts`] is not a valid head model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The template has no vertices.
    #[error("the template has no vertices")]
    EmptyTemplate,
    /// A basis's data length does not match its declared shape.
    #[error("basis data has {len} values, expected 3 x {n_vertices} x {n_components}")]
    BasisLength {
        /// Declared vertices.
        n_vertices: usize,
        /// Declared components.
        n_components: usize,
        /// Values present.
        len: usize,
    },
    /// A part has the wrong number of rows, columns or entries.
    #[error("{part}: {found} {what}, expected {expected}")]
    ShapeMismatch {
        /// Which part (`shape_basis`, `joint_regressor`, ...).
        part: &'static str,
        /// What was counted (`vertices`, `rows`, `columns`, ...).
        what: &'static str,
        /// The count the other parts imply.
        expected: usize,
        /// The count found.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("{part}: non-finite value at element {element}")]
    NonFinite {
        /// Which part.
        part: &'static str,
        /// Flat element index (vertex index for per-vertex parts, stored entry for sparse ones).
        element: usize,
    },
    /// An index points past the end of what it indexes.
    #[error("{part}: element {element} holds index {index}, but only {bound} exist")]
    IndexOutOfRange {
        /// Which part (`faces`, `uvs.faces`, `regions[lips]`, ...).
        part: String,
        /// The element (face, list position) holding the index.
        element: usize,
        /// The index.
        index: usize,
        /// How many valid targets exist.
        bound: usize,
    },
    /// A joint's parent is not an earlier joint.
    #[error("joint {joint} has parent {parent}; parents must come before children")]
    ParentOrder {
        /// The joint.
        joint: usize,
        /// Its parent.
        parent: usize,
    },
    /// A vertex's skin weights do not sum to 1.
    #[error(
        "vertex {vertex}: skin weights sum to {sum}, expected 1 within {WEIGHT_SUM_TOLERANCE:e}"
    )]
    WeightSum {
        /// The vertex.
        vertex: usize,
        /// Its weight sum.
        sum: f64,
    },
    /// The model has no joints.
    #[error("the model has no joints")]
    NoJoints,
}

/// A checked FLAME-style head model. Build it with [`HeadModel::new`]; read it with the accessors
/// or [`HeadModel::parts`]. Also holds derived data the forward pass needs (joint regressions of
/// the template and of every basis column).
#[derive(Clone)]
pub struct HeadModel {
    parts: HeadModelParts,
    /// Skin weights as CSR (rows = vertices).
    weights_csr: CsMat<f64>,
    /// `J_regressor @ template`, K joints.
    rest_joints: Vec<[f64; 3]>,
    /// `J_regressor (x) shape_basis`: `3 K x S` row-major, element `(3 k + axis) * S + l`.
    joint_shape_dirs: Vec<f64>,
    /// `J_regressor (x) expression_basis`: `3 K x E` row-major.
    joint_expression_dirs: Vec<f64>,
    /// The expression and pose bases re-laid out for the per-frame pass, built on first use.
    frame_blocks: OnceLock<crate::lbs::blocks::FrameBlocks>,
}

impl fmt::Debug for HeadModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("HeadModel")
            .field("n_vertices", &self.n_vertices())
            .field("n_faces", &self.parts.faces.len())
            .field("n_shape", &self.n_shape())
            .field("n_expression", &self.n_expression())
            .field("n_joints", &self.n_joints())
            .field("has_pose_correctives", &self.has_pose_correctives())
            .field("has_uvs", &self.parts.uvs.is_some())
            .field("has_eyelids", &self.parts.eyelids.is_some())
            .field("regions", &self.parts.regions.keys().collect::<Vec<_>>())
            .finish()
    }
}

fn check_finite3(part: &'static str, v: &[[f64; 3]]) -> Result<(), ModelError> {
    match v.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        Some(element) => Err(ModelError::NonFinite { part, element }),
        None => Ok(()),
    }
}

fn check_basis(
    part: &'static str,
    b: &Basis,
    n: usize,
    expected_components: Option<usize>,
) -> Result<(), ModelError> {
    if b.n_vertices != n {
        return Err(ModelError::ShapeMismatch {
            part,
            what: "vertices",
            expected: n,
            found: b.n_vertices,
        });
    }
    if let Some(e) = expected_components
        && b.n_components != e
        && b.n_components != 0
    {
        return Err(ModelError::ShapeMismatch {
            part,
            what: "components",
            expected: e,
            found: b.n_components,
        });
    }
    if let Some(i) = b.first_non_finite() {
        return Err(ModelError::NonFinite { part, element: i });
    }
    Ok(())
}

fn check_sparse(
    part: &'static str,
    m: &CsMat<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), ModelError> {
    if m.rows() != rows {
        return Err(ModelError::ShapeMismatch {
            part,
            what: "rows",
            expected: rows,
            found: m.rows(),
        });
    }
    if m.cols() != cols {
        return Err(ModelError::ShapeMismatch {
            part,
            what: "columns",
            expected: cols,
            found: m.cols(),
        });
    }
    if let Some(i) = m.data().iter().position(|x| !x.is_finite()) {
        return Err(ModelError::NonFinite { part, element: i });
    }
    Ok(())
}

fn check_triangles(part: &str, tris: &[[u32; 3]], bound: usize) -> Result<(), ModelError> {
    for (element, t) in tris.iter().enumerate() {
        for &i in t {
            if i as usize >= bound {
                return Err(ModelError::IndexOutOfRange {
                    part: part.to_string(),
                    element,
                    index: i as usize,
                    bound,
                });
            }
        }
    }
    Ok(())
}

/// `J (x) basis`: for each joint row `k` and basis column `l`, `sum_v J[k, v] * B[v, axis, l]`.
fn regress_basis(reg_csr: &CsMat<f64>, b: &Basis) -> Vec<f64> {
    let l = b.n_components;
    let k = reg_csr.rows();
    let mut out = vec![0.0; 3 * k * l];
    for (row, vec) in reg_csr.outer_iterator().enumerate() {
        for (v, &w) in vec.iter() {
            for axis in 0..3 {
                let dst = &mut out[(3 * row + axis) * l..(3 * row + axis + 1) * l];
                let start = (3 * v + axis) * l;
                match &b.data {
                    BasisData::F32(d) => {
                        for (o, &x) in dst.iter_mut().zip(&d[start..start + l]) {
                            *o += w * f64::from(x);
                        }
                    }
                    BasisData::F64(d) => {
                        for (o, &x) in dst.iter_mut().zip(&d[start..start + l]) {
                            *o += w * x;
                        }
                    }
                }
            }
        }
    }
    out
}

impl HeadModel {
    /// Checks `parts` and builds the model.
    ///
    /// Checks, in order: a non-empty finite template; every basis has `N` vertices and finite
    /// values, the pose basis `9 (K - 1)` components (or none); the regressor is `K x N`, the
    /// weights `N x K`, both finite; at least one joint; parents come before children; every
    /// vertex's weights sum to 1 within [`WEIGHT_SUM_TOLERANCE`]; face, UV and region indices are
    /// in range and the UV faces match the faces; eyelids have `N` finite rows. The first failure
    /// is returned, naming the element.
    pub fn new(parts: HeadModelParts) -> Result<Self, ModelError> {
        let n = parts.template.len();
        if n == 0 {
            return Err(ModelError::EmptyTemplate);
        }
        check_finite3("template", &parts.template)?;
        let k = parts.parents.len();
        if k == 0 {
            return Err(ModelError::NoJoints);
        }
        check_basis("shape_basis", &parts.shape_basis, n, None)?;
        check_basis("expression_basis", &parts.expression_basis, n, None)?;
        check_basis("pose_basis", &parts.pose_basis, n, Some(9 * (k - 1)))?;
        check_sparse("joint_regressor", &parts.joint_regressor, k, n)?;
        check_sparse("skin_weights", &parts.skin_weights, n, k)?;
        for (joint, p) in parts.parents.iter().enumerate() {
            if let Some(parent) = *p
                && parent >= joint
            {
                return Err(ModelError::ParentOrder { joint, parent });
            }
        }
        let weights_csr = parts.skin_weights.to_csr();
        for (vertex, row) in weights_csr.outer_iterator().enumerate() {
            // A float sum starts at -0.0: adding 0.0 reports an empty row as 0, not -0.
            let sum: f64 = row.data().iter().sum::<f64>() + 0.0;
            if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
                return Err(ModelError::WeightSum { vertex, sum });
            }
        }
        check_triangles("faces", &parts.faces, n)?;
        if let Some(uv) = &parts.uvs {
            if uv.faces.len() != parts.faces.len() {
                return Err(ModelError::ShapeMismatch {
                    part: "uvs.faces",
                    what: "faces",
                    expected: parts.faces.len(),
                    found: uv.faces.len(),
                });
            }
            if let Some(element) = uv
                .coords
                .iter()
                .position(|c| !c.iter().all(|x| x.is_finite()))
            {
                return Err(ModelError::NonFinite {
                    part: "uvs.coords",
                    element,
                });
            }
            check_triangles("uvs.faces", &uv.faces, uv.coords.len())?;
        }
        for (name, idx) in &parts.regions {
            if let Some((element, &index)) = idx.iter().enumerate().find(|&(_, &i)| i as usize >= n)
            {
                return Err(ModelError::IndexOutOfRange {
                    part: format!("regions[{name}]"),
                    element,
                    index: index as usize,
                    bound: n,
                });
            }
        }
        if let Some(e) = &parts.eyelids {
            for (part, rows) in [("eyelids.left", &e.left), ("eyelids.right", &e.right)] {
                if rows.len() != n {
                    return Err(ModelError::ShapeMismatch {
                        part,
                        what: "vertices",
                        expected: n,
                        found: rows.len(),
                    });
                }
                check_finite3(part, rows)?;
            }
        }

        let reg_csr = parts.joint_regressor.to_csr();
        let mut rest_joints = vec![[0.0; 3]; k];
        for (row, vec) in reg_csr.outer_iterator().enumerate() {
            for (v, &w) in vec.iter() {
                for axis in 0..3 {
                    rest_joints[row][axis] += w * parts.template[v][axis];
                }
            }
        }
        let joint_shape_dirs = regress_basis(&reg_csr, &parts.shape_basis);
        let joint_expression_dirs = regress_basis(&reg_csr, &parts.expression_basis);
        Ok(HeadModel {
            parts,
            weights_csr,
            rest_joints,
            joint_shape_dirs,
            joint_expression_dirs,
            frame_blocks: OnceLock::new(),
        })
    }

    /// All parts, as given to [`HeadModel::new`].
    pub fn parts(&self) -> &HeadModelParts {
        &self.parts
    }

    /// Gives the parts back (e.g. to modify and re-check them).
    pub fn into_parts(self) -> HeadModelParts {
        self.parts
    }

    /// The number of vertices `N`.
    pub fn n_vertices(&self) -> usize {
        self.parts.template.len()
    }

    /// The number of identity components `S`.
    pub fn n_shape(&self) -> usize {
        self.parts.shape_basis.n_components
    }

    /// The number of expression components `E`.
    pub fn n_expression(&self) -> usize {
        self.parts.expression_basis.n_components
    }

    /// The number of joints `K`.
    pub fn n_joints(&self) -> usize {
        self.parts.parents.len()
    }

    /// The number of axis-angle pose values, `3 K`.
    pub fn n_pose(&self) -> usize {
        3 * self.n_joints()
    }

    /// Whether the model has pose correctives (the pose basis is not empty).
    pub fn has_pose_correctives(&self) -> bool {
        self.parts.pose_basis.n_components > 0
    }

    /// The rest template.
    pub fn template(&self) -> &[[f64; 3]] {
        &self.parts.template
    }

    /// The identity basis.
    pub fn shape_basis(&self) -> &Basis {
        &self.parts.shape_basis
    }

    /// The expression basis.
    pub fn expression_basis(&self) -> &Basis {
        &self.parts.expression_basis
    }

    /// The pose-corrective basis.
    pub fn pose_basis(&self) -> &Basis {
        &self.parts.pose_basis
    }

    /// The joint regressor, `K x N`, as given.
    pub fn joint_regressor(&self) -> &CsMat<f64> {
        &self.parts.joint_regressor
    }

    /// Parents of the joints.
    pub fn parents(&self) -> &[Option<usize>] {
        &self.parts.parents
    }

    /// Skin weights, `N x K`, in CSR order (row `v` lists vertex `v`'s joints).
    pub fn skin_weights(&self) -> &CsMat<f64> {
        &self.weights_csr
    }

    /// Triangles.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.parts.faces
    }

    /// Per-corner UVs, if any.
    pub fn uvs(&self) -> Option<&UvLayout> {
        self.parts.uvs.as_ref()
    }

    /// All named regions.
    pub fn regions(&self) -> &BTreeMap<String, Vec<u32>> {
        &self.parts.regions
    }

    /// One named region's vertices.
    pub fn region(&self, name: &str) -> Option<&[u32]> {
        self.parts.regions.get(name).map(Vec::as_slice)
    }

    /// Eyelid blendshapes, if any.
    pub fn eyelids(&self) -> Option<&Eyelids> {
        self.parts.eyelids.as_ref()
    }

    /// Rest joints `J_regressor @ template`.
    pub fn rest_joints(&self) -> &[[f64; 3]] {
        &self.rest_joints
    }

    /// `J_regressor (x) shape_basis`, `3 K x S` row-major: element `(3 k + axis) * S + l`.
    pub fn joint_shape_dirs(&self) -> &[f64] {
        &self.joint_shape_dirs
    }

    /// `J_regressor (x) expression_basis`, `3 K x E` row-major.
    pub fn joint_expression_dirs(&self) -> &[f64] {
        &self.joint_expression_dirs
    }

    /// The same model with every basis stored in single precision (half the bytes per frame).
    ///
    /// ```
    /// let m = rig::procedural::builtin_head().with_f32_bases();
    /// assert!(m.expression_basis().is_f32());
    /// ```
    pub fn with_f32_bases(&self) -> HeadModel {
        let mut m = self.clone();
        m.parts.shape_basis = m.parts.shape_basis.to_f32();
        m.parts.expression_basis = m.parts.expression_basis.to_f32();
        m.parts.pose_basis = m.parts.pose_basis.to_f32();
        let reg_csr = m.parts.joint_regressor.to_csr();
        m.joint_shape_dirs = regress_basis(&reg_csr, &m.parts.shape_basis);
        m.joint_expression_dirs = regress_basis(&reg_csr, &m.parts.expression_basis);
        m.frame_blocks = OnceLock::new();
        m
    }

    /// The bases in the per-frame layout of [`crate::lbs`], built on first use (a copy of the
    /// expression and pose bases, kept with the model).
    pub(crate) fn frame_blocks(&self) -> &crate::lbs::blocks::FrameBlocks {
        self.frame_blocks
            .get_or_init(|| crate::lbs::blocks::FrameBlocks::new(self))
    }
}
