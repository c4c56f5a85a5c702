//! Loading FLAME pickles (2020, 2023), masks and side files into a head model.
//!
//! [`load_flame_pickle`] reads `generic_model.pkl` / `flame2023*.pkl` with the restricted
//! unpickler of [`crate::pickle`] (nothing executed) and maps FLAME's keys onto
//! [`HeadModelParts`]: `v_template` -> template, `shapedirs[..., :S]` -> identity basis and
//! `shapedirs[..., S:]` -> expression basis (`S` = 300 by default), `posedirs` -> pose
//! correctives, `J_regressor` (scipy csc or dense) -> joint regressor, `weights` -> skin weights,
//! `kintree_table[0]` -> parents (4294967295 or -1 -> root), `f` -> faces. Any dense key may be a
//! chumpy `Ch` (its `x`), a chumpy `Select` (`a.ravel()[idxs]`) or a plain ndarray. Side files:
//! [`regions_from_masks`] for `FLAME_masks.pkl`; [`uvs_from_arrays`] and [`eyelids_from_arrays`]
//! turn the arrays of `FLAME_texture.npz` (`vt`, `ft`) and of the eyelid `.npy` files (read by
//! `netbridge`) into their model parts.
//!
//! ```no_run
//! let model = rig::flame::load_flame_pickle("generic_model.pkl", &Default::default()).unwrap();
//! assert_eq!(model.n_vertices(), 5023);
//! ```

use crate::dtype::DType;
use crate::model::{Basis, BasisData, Eyelids, HeadModel, HeadModelParts, ModelError, UvLayout};
use crate::pickle::{NdArray, PickleError, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// The parent value FLAME stores for the root joint (`uint32(-1)`).
pub const FLAME_ROOT_PARENT: i64 = 4_294_967_295;

/// The largest sparse matrix (in cells) turned into a dense array when a key that should be
/// dense holds a sparse matrix (FLAME's largest, `J_regressor`, has 25 115).
const MAX_DENSE_CELLS: usize = 1 << 26;

/// How a FLAME pickle is mapped onto a head model.
#[derive(Clone, Debug, PartialEq)]
pub struct FlameOptions {
    /// The number of leading `shapedirs` components that are identity (the rest are
    /// expression). FLAME 2020 and 2023: 300 of 400. Clamped to the number present.
    pub n_shape: usize,
    /// Largest allowed `|J - J_regressor @ v_template|` (metres) when the file has a `J` key.
    pub joint_tolerance: f64,
}

impl Default for FlameOptions {
    fn default() -> Self {
        FlameOptions {
            n_shape: 300,
            joint_tolerance: 1e-6,
        }
    }
}

/// Why a FLAME file could not be turned into a head model. `key` names the offending entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlameError {
    /// The pickle was refused.
    #[error("{path}: {source}")]
    Pickle {
        /// The file.
        path: String,
        /// The unpickler's error.
        source: PickleError,
    },
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        message: String,
    },
    /// The top-level object is not a dict.
    #[error("the file holds a {found}, not a dict")]
    NotADict {
        /// What it holds.
        found: &'static str,
    },
    /// A required key is missing.
    #[error("missing key {key:?}")]
    MissingKey {
        /// The key.
        key: String,
    },
    /// A key holds something unusable; `reason` says what.
    #[error("key {key:?}: {reason}")]
    BadEntry {
        /// The key.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// The parts do not form a valid head model.
    #[error("invalid model: {0}")]
    Model(#[from] ModelError),
}

fn bad(key: &str, reason: impl Into<String>) -> FlameError {
    FlameError::BadEntry {
        key: key.to_string(),
        reason: reason.into(),
    }
}

/// The dense array a value holds: an ndarray, a chumpy `Ch` (its `x`) or a chumpy `Select`.
///
/// ```
/// use rig::dtype::DType;
/// use rig::pickle::{NdArray, Value};
/// let a = NdArray::new(DType::U8, vec![2], vec![1, 2]).unwrap();
/// let ch = Value::Object {
///     class: "chumpy.ch.Ch".into(),
///     state: Box::new(Value::Dict(vec![(Value::Str("x".into()), Value::Array(a.clone()))])),
/// };
/// assert_eq!(rig::flame::dense_array(&ch, "k").unwrap(), a);
/// ```
pub fn dense_array(v: &Value, key: &str) -> Result<NdArray, FlameError> {
    dense_depth(v, key, 0)
}

fn dense_depth(v: &Value, key: &str, depth: usize) -> Result<NdArray, FlameError> {
    if depth > 16 {
        return Err(bad(key, "chumpy objects nested too deeply"));
    }
    match v {
        Value::Array(a) => Ok(a.clone()),
        Value::Object { class, state } if class == "chumpy.ch.Ch" => match state.get("x") {
            Some(x) => dense_depth(x, key, depth + 1),
            None => Err(bad(key, "chumpy Ch state has no 'x'")),
        },
        Value::Object { class, state } if class == "chumpy.reordering.Select" => {
            let a = dense_depth(
                state
                    .get("a")
                    .ok_or_else(|| bad(key, "Select state has no 'a'"))?,
                key,
                depth + 1,
            )?;
            let idxs = dense_depth(
                state
                    .get("idxs")
                    .ok_or_else(|| bad(key, "Select state has no 'idxs'"))?,
                key,
                depth + 1,
            )?;
            let idxs = idxs
                .to_i64_vec()
                .ok_or_else(|| bad(key, "Select idxs are not integers"))?;
            let item = a.dtype.size();
            let n = a.len();
            let mut data = Vec::with_capacity(idxs.len().saturating_mul(item));
            for (i, &ix) in idxs.iter().enumerate() {
                let ix = usize::try_from(ix)
                    .ok()
                    .filter(|&ix| ix < n)
                    .ok_or_else(|| {
                        bad(key, format!("Select idxs[{i}] = {ix} out of range 0..{n}"))
                    })?;
                data.extend_from_slice(&a.data[ix * item..(ix + 1) * item]);
            }
            let shape = match state.get("preferred_shape") {
                Some(Value::Tuple(t)) | Some(Value::List(t)) => t
                    .iter()
                    .map(|d| match d {
                        Value::Int(x) if *x >= 0 => Ok(*x as usize),
                        _ => Err(bad(key, "Select preferred_shape is not ints")),
                    })
                    .collect::<Result<Vec<_>, _>>()?,
                _ => vec![idxs.len()],
            };
            NdArray::new(a.dtype, shape, data).map_err(|e| bad(key, e.to_string()))
        }
        Value::Sparse(m) => {
            let cells = m
                .rows
                .checked_mul(m.cols)
                .filter(|&c| c <= MAX_DENSE_CELLS)
                .ok_or_else(|| {
                    bad(
                        key,
                        format!("sparse {} x {} is too large to densify", m.rows, m.cols),
                    )
                })?;
            let mut data = Vec::new();
            let s = m.to_sprs();
            let mut dense = vec![0.0f64; cells];
            for (v, (r, c)) in s.iter() {
                dense[r * m.cols + c] = *v;
            }
            for x in dense {
                data.extend_from_slice(&x.to_le_bytes());
            }
            NdArray::new(DType::F64, vec![m.rows, m.cols], data)
                .map_err(|e| bad(key, e.to_string()))
        }
        other => Err(bad(
            key,
            format!("holds a {}, expected an array", other.kind()),
        )),
    }
}

fn require<'a>(d: &'a Value, key: &str) -> Result<&'a Value, FlameError> {
    d.get(key).ok_or_else(|| FlameError::MissingKey {
        key: key.to_string(),
    })
}

fn expect_shape(a: &NdArray, key: &str, want: &[Option<usize>]) -> Result<(), FlameError> {
    let ok = a.shape.len() == want.len()
        && a.shape
            .iter()
            .zip(want)
            .all(|(&s, w)| w.is_none_or(|w| w == s));
    if ok {
        Ok(())
    } else {
        let w: Vec<String> = want
            .iter()
            .map(|x| x.map_or("_".into(), |v| v.to_string()))
            .collect();
        Err(bad(
            key,
            format!("shape {:?}, expected ({})", a.shape, w.join(", ")),
        ))
    }
}

fn rows3(a: &NdArray, key: &str) -> Result<Vec<[f64; 3]>, FlameError> {
    expect_shape(a, key, &[None, Some(3)])?;
    Ok(a.to_f64_vec()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect())
}

fn triangles(a: &NdArray, key: &str) -> Result<Vec<[u32; 3]>, FlameError> {
    expect_shape(a, key, &[None, Some(3)])?;
    let v = a
        .to_i64_vec()
        .ok_or_else(|| bad(key, "not an integer array"))?;
    let mut out = Vec::with_capacity(v.len() / 3);
    for (i, c) in v.chunks_exact(3).enumerate() {
        let mut t = [0u32; 3];
        for k in 0..3 {
            t[k] = u32::try_from(c[k])
                .map_err(|_| bad(key, format!("row {i} holds index {}", c[k])))?;
        }
        out.push(t);
    }
    Ok(out)
}

/// Splits an `(N, 3, L)` array into two bases of `s` and `L - s` components, keeping its
/// precision (float32 stays float32).
fn split_basis(a: &NdArray, key: &str, s: usize) -> Result<(Basis, Basis), FlameError> {
    expect_shape(a, key, &[None, Some(3), None])?;
    let (n, l) = (a.shape[0], a.shape[2]);
    let s = s.min(l);
    let e = l - s;
    let mk = |start: usize, count: usize| -> Result<Basis, FlameError> {
        let r = if a.dtype == DType::F32 {
            let all: Vec<f32> = a
                .data
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            Basis::new(
                n,
                count,
                BasisData::F32(select_columns(&all, l, 3 * n, start, count)),
            )
        } else {
            let all = a.to_f64_vec();
            Basis::new(
                n,
                count,
                BasisData::F64(select_columns(&all, l, 3 * n, start, count)),
            )
        };
        r.map_err(|e| bad(key, e.to_string()))
    };
    if l == 0 {
        return Ok((Basis::empty(n), Basis::empty(n)));
    }
    Ok((mk(0, s)?, mk(s, e)?))
}

/// Columns `start..start + count` of the first `n_rows` rows of a row-major matrix with rows of
/// `row_len` values: how an `(N, 3, L)` basis is cut into its identity and expression parts.
/// Rows missing from `values` are left out; `start + count` must not exceed `row_len`.
///
/// ```
/// let m = [1, 2, 3, 4, 5, 6];
/// assert_eq!(rig::flame::select_columns(&m, 3, 2, 1, 2), vec![2, 3, 5, 6]);
/// ```
pub fn select_columns<T: Copy>(
    values: &[T],
    row_len: usize,
    n_rows: usize,
    start: usize,
    count: usize,
) -> Vec<T> {
    let mut out = Vec::with_capacity(n_rows * count);
    if row_len == 0 || start + count > row_len {
        return out;
    }
    for row in values.chunks_exact(row_len).take(n_rows) {
        out.extend_from_slice(&row[start..start + count]);
    }
    out
}

/// Dense `(rows, cols)` row-major f64 values to a CSR matrix without the exact zeros.
///
/// ```
/// let m = rig::flame::dense_to_sparse(&[0.0, 2.0, 3.0, 0.0], 2, 2);
/// assert_eq!(m.nnz(), 2);
/// assert_eq!(m.get(1, 0), Some(&3.0));
/// ```
pub fn dense_to_sparse(v: &[f64], rows: usize, cols: usize) -> sprs::CsMat<f64> {
    let mut tri = sprs::TriMat::new((rows, cols));
    for r in 0..rows {
        for c in 0..cols {
            let x = v[r * cols + c];
            if x != 0.0 {
                tri.add_triplet(r, c, x);
            }
        }
    }
    tri.to_csr()
}

/// Parents from a `kintree_table` (2 x K): row 0 parents, row 1 the joint ids `0..K`.
///
/// ```
/// let p = rig::flame::parents_from_kintree(&[4294967295, 0, 1, 1, 1, 0, 1, 2, 3, 4], 5).unwrap();
/// assert_eq!(p, vec![None, Some(0), Some(1), Some(1), Some(1)]);
/// ```
pub fn parents_from_kintree(table: &[i64], k: usize) -> Result<Vec<Option<usize>>, FlameError> {
    const KEY: &str = "kintree_table";
    if table.len() != 2 * k {
        return Err(bad(
            KEY,
            format!("{} values, expected 2 x {k}", table.len()),
        ));
    }
    let mut parents = Vec::with_capacity(k);
    for j in 0..k {
        if table[k + j] != j as i64 {
            return Err(bad(
                KEY,
                format!(
                    "row 1 column {j} is {}, expected the joint id {j}",
                    table[k + j]
                ),
            ));
        }
        let p = table[j];
        parents.push(match p {
            -1 | FLAME_ROOT_PARENT => None,
            p if p >= 0 && (p as usize) < k => Some(p as usize),
            p => return Err(bad(KEY, format!("joint {j} has parent {p}"))),
        });
    }
    Ok(parents)
}

/// The model parts held by an unpickled FLAME dict (no UVs, regions or eyelids: those come from
/// side files).
pub fn flame_parts(d: &Value, opts: &FlameOptions) -> Result<HeadModelParts, FlameError> {
    if !matches!(d, Value::Dict(_)) {
        return Err(FlameError::NotADict { found: d.kind() });
    }
    let tpl = dense_array(require(d, "v_template")?, "v_template")?;
    let template = rows3(&tpl, "v_template")?;
    let n = template.len();
    let sd = dense_array(require(d, "shapedirs")?, "shapedirs")?;
    expect_shape(&sd, "shapedirs", &[Some(n), Some(3), None])?;
    let (shape_basis, expression_basis) = split_basis(&sd, "shapedirs", opts.n_shape)?;
    let pose_basis = match d.get("posedirs") {
        Some(p) => {
            let pd = dense_array(p, "posedirs")?;
            expect_shape(&pd, "posedirs", &[Some(n), Some(3), None])?;
            split_basis(&pd, "posedirs", usize::MAX)?.0
        }
        None => Basis::empty(n),
    };
    let w = dense_array(require(d, "weights")?, "weights")?;
    expect_shape(&w, "weights", &[Some(n), None])?;
    let k = w.shape[1];
    let skin_weights = dense_to_sparse(&w.to_f64_vec(), n, k);
    let joint_regressor = match require(d, "J_regressor")? {
        Value::Sparse(m) => {
            if (m.rows, m.cols) != (k, n) {
                return Err(bad(
                    "J_regressor",
                    format!("shape ({}, {}), expected ({k}, {n})", m.rows, m.cols),
                ));
            }
            m.to_sprs()
        }
        other => {
            let a = dense_array(other, "J_regressor")?;
            expect_shape(&a, "J_regressor", &[Some(k), Some(n)])?;
            dense_to_sparse(&a.to_f64_vec(), k, n)
        }
    };
    let kt = dense_array(require(d, "kintree_table")?, "kintree_table")?;
    expect_shape(&kt, "kintree_table", &[Some(2), Some(k)])?;
    let table = kt
        .to_i64_vec()
        .ok_or_else(|| bad("kintree_table", "not an integer array"))?;
    let parents = parents_from_kintree(&table, k)?;
    let faces = triangles(&dense_array(require(d, "f")?, "f")?, "f")?;
    if let Some(j) = d.get("J") {
        let j = rows3(&dense_array(j, "J")?, "J")?;
        if j.len() != k {
            return Err(bad("J", format!("{} joints, expected {k}", j.len())));
        }
        let reg = joint_regressor.to_csr();
        for (row, vec) in reg.outer_iterator().enumerate() {
            let mut p = [0.0; 3];
            for (v, &wt) in vec.iter() {
                for a in 0..3 {
                    p[a] += wt * template[v][a];
                }
            }
            let err = (0..3).map(|a| (p[a] - j[row][a]).abs()).fold(0.0, f64::max);
            if err.is_nan() || err > opts.joint_tolerance {
                return Err(bad(
                    "J",
                    format!("joint {row} differs from J_regressor @ v_template by {err:e} m"),
                ));
            }
        }
    }
    Ok(HeadModelParts {
        template,
        shape_basis,
        expression_basis,
        pose_basis,
        joint_regressor,
        parents,
        skin_weights,
        faces,
        uvs: None,
        regions: BTreeMap::new(),
        eyelids: None,
    })
}

fn pickle_at(path: &Path) -> Result<Value, FlameError> {
    let io = |message: String| FlameError::Io {
        path: path.display().to_string(),
        message,
    };
    if path.is_dir() {
        return Err(io("is a directory, not a pickle file".into()));
    }
    let bytes = std::fs::read(path).map_err(|e| io(e.to_string()))?;
    crate::pickle::unpickle(&bytes).map_err(|source| FlameError::Pickle {
        path: path.display().to_string(),
        source,
    })
}

/// Loads a FLAME 2020 / 2023 pickle into a checked head model.
pub fn load_flame_pickle(
    path: impl AsRef<Path>,
    opts: &FlameOptions,
) -> Result<HeadModel, FlameError> {
    let parts = flame_parts(&pickle_at(path.as_ref())?, opts)?;
    Ok(HeadModel::new(parts)?)
}

/// Regions from an unpickled `FLAME_masks.pkl` (dict region name -> vertex index array).
/// Indices are kept in file order (FLAME's `lips` repeats some); each is checked against
/// `n_vertices`.
///
/// ```
/// use rig::dtype::DType;
/// use rig::pickle::{NdArray, Value};
/// let idx = NdArray::new(DType::I64, vec![2], [3i64, 1].iter().flat_map(|v| v.to_le_bytes()).collect()).unwrap();
/// let d = Value::Dict(vec![(Value::Str("lips".into()), Value::Array(idx))]);
/// let r = rig::flame::regions_from_masks(&d, 5).unwrap();
/// assert_eq!(r["lips"], vec![3, 1]);
/// assert!(rig::flame::regions_from_masks(&d, 2).is_err());
/// ```
pub fn regions_from_masks(
    d: &Value,
    n_vertices: usize,
) -> Result<BTreeMap<String, Vec<u32>>, FlameError> {
    let items = match d {
        Value::Dict(items) => items,
        other => {
            return Err(FlameError::NotADict {
                found: other.kind(),
            });
        }
    };
    let mut out = BTreeMap::new();
    for (k, v) in items {
        let name = k
            .as_str()
            .ok_or_else(|| bad("masks", format!("a key is a {}, not a string", k.kind())))?
            .to_string();
        let a = dense_array(v, &name)?;
        let idx = a
            .to_i64_vec()
            .ok_or_else(|| bad(&name, "not an integer array"))?;
        let mut list = Vec::with_capacity(idx.len());
        for (i, x) in idx.into_iter().enumerate() {
            match u32::try_from(x) {
                Ok(u) if (u as usize) < n_vertices => list.push(u),
                _ => {
                    return Err(bad(
                        &name,
                        format!("element {i} = {x} is not a vertex index below {n_vertices}"),
                    ));
                }
            }
        }
        out.insert(name, list);
    }
    Ok(out)
}

/// Loads `FLAME_masks.pkl` (see [`regions_from_masks`]).
pub fn load_flame_masks(
    path: impl AsRef<Path>,
    n_vertices: usize,
) -> Result<BTreeMap<String, Vec<u32>>, FlameError> {
    regions_from_masks(&pickle_at(path.as_ref())?, n_vertices)
}

/// Per-corner UVs from `FLAME_texture.npz`'s `vt` (T x 2, row-major values) and `ft` (F x 3
/// indices into `vt`).
///
/// ```
/// let uv = rig::flame::uvs_from_arrays(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0], &[0, 1, 2]).unwrap();
/// assert_eq!(uv.faces, vec![[0, 1, 2]]);
/// assert!(rig::flame::uvs_from_arrays(&[0.0, 0.0], &[0, 1, 2]).is_err());
/// ```
pub fn uvs_from_arrays(vt: &[f64], ft: &[i64]) -> Result<UvLayout, FlameError> {
    if !vt.len().is_multiple_of(2) {
        return Err(bad("vt", format!("{} values, not pairs", vt.len())));
    }
    if !ft.len().is_multiple_of(3) {
        return Err(bad("ft", format!("{} values, not triples", ft.len())));
    }
    let coords: Vec<[f64; 2]> = vt.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let mut faces = Vec::with_capacity(ft.len() / 3);
    for (i, c) in ft.chunks_exact(3).enumerate() {
        let mut t = [0u32; 3];
        for k in 0..3 {
            t[k] = u32::try_from(c[k])
                .ok()
                .filter(|&u| (u as usize) < coords.len())
                .ok_or_else(|| {
                    bad(
                        "ft",
                        format!("face {i} holds UV index {} of {}", c[k], coords.len()),
                    )
                })?;
        }
        faces.push(t);
    }
    Ok(UvLayout { coords, faces })
}

/// Eyelid blendshapes from the values of `l_eyelid.npy` and `r_eyelid.npy` (each N x 3).
///
/// ```
/// let e = rig::flame::eyelids_from_arrays(&[0.0; 6], &[1.0; 6], 2).unwrap();
/// assert_eq!(e.right[1], [1.0; 3]);
/// assert!(rig::flame::eyelids_from_arrays(&[0.0; 3], &[1.0; 6], 2).is_err());
/// ```
pub fn eyelids_from_arrays(
    left: &[f64],
    right: &[f64],
    n_vertices: usize,
) -> Result<Eyelids, FlameError> {
    let rows = |v: &[f64], key: &str| -> Result<Vec<[f64; 3]>, FlameError> {
        if v.len() != 3 * n_vertices {
            return Err(bad(
                key,
                format!("{} values, expected {n_vertices} x 3", v.len()),
            ));
        }
        Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    };
    Ok(Eyelids {
        left: rows(left, "l_eyelid")?,
        right: rows(right, "r_eyelid")?,
    })
}
