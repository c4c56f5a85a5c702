//! The open npz layout of a head model, readable by existing FLAME code.
//!
//! FLAME's own keys and shapes (so a FLAME `.npz` reader, e.g. the `body-models` package, loads
//! the file unchanged):
//!
//! | key | shape | dtype |
//! |---|---|---|
//! | `v_template` | (N, 3) | float64 |
//! | `f` | (F, 3) | uint32 |
//! | `shapedirs` | (N, 3, S + E), identity components first | float64 (float32 if both bases are) |
//! | `posedirs` | (N, 3, 9 (K - 1)) | float64 (float32 if stored so) |
//! | `J_regressor` | (K, N), dense | float64 |
//! | `weights` | (N, K) | float64 |
//! | `kintree_table` | (2, K); row 0 parents with 4294967295 for a root, row 1 `0..K` | int64 |
//! | `J` | (K, 3) rest joints `J_regressor @ v_template` | float64 |
//!
//! Extra keys (ignored by FLAME readers):
//!
//! | key | meaning |
//! |---|---|
//! | `meshlam_layout_version` | int64 scalar, [`LAYOUT_VERSION`] |
//! | `meshlam_n_shape`, `meshlam_n_expression` | int64 scalars: how `shapedirs` splits |
//! | `meshlam_expression_offset` | int64 scalar: the column where the expression components start |
//! | `vt` (T, 2) float64, `ft` (F, 3) int64 | per-corner UVs, `FLAME_texture.npz`'s names |
//! | `l_eyelid`, `r_eyelid` (N, 3) float64 | eyelid blendshapes |
//! | `region_<name>` (M,) int64 | vertex indices of region `<name>` |
//!
//! A model with fewer than 300 identity components (the built-in head has 24) is written with
//! zero columns after them up to column 300, where the expression components start, because
//! FLAME code splits `shapedirs` at 300; `meshlam_expression_offset` records it and the reader
//! drops the padding. A file without `meshlam_n_shape` (e.g. written by other FLAME code) is split
//! at 300 identity components, clamped to the number present.

use super::ModelIoError;
use crate::tensor::{
    read_npz, write_npz, Array, Compression, DType, Element, TensorError, Tensors,
};
use rig::flame::{
    dense_to_sparse, eyelids_from_arrays, parents_from_kintree, select_columns, uvs_from_arrays,
    FLAME_ROOT_PARENT,
};
use rig::model::{Basis, BasisData, HeadModel, HeadModelParts};
use std::collections::BTreeMap;
use std::path::Path;

/// The version written to `meshlam_layout_version`.
pub const LAYOUT_VERSION: i64 = 1;

/// An array whose shape is computed from the same vector (so the length always matches; a
/// mismatch would be a bug here and yields an empty placeholder rather than a panic).
fn arr<T: Element>(shape: &[usize], v: Vec<T>) -> Array {
    Array::from_vec(shape, v).unwrap_or_else(|_| Array::scalar(0u8))
}

/// FLAME's number of identity components: FLAME code reads `shapedirs[:, :, :300]` as the
/// identity basis and `shapedirs[:, :, 300:]` as the expression basis.
pub const FLAME_N_SHAPE: usize = 300;

/// Concatenates two bases column-wise into FLAME's `(N, 3, offset + E)` layout: the `S` identity
/// components, zero columns up to `offset`, then the `E` expression components.
fn concat_bases(a: &Basis, b: &Basis, offset: usize) -> Array {
    fn rows<T: Copy + Default>(
        x: &[T],
        y: &[T],
        n_rows: usize,
        s: usize,
        e: usize,
        offset: usize,
    ) -> Vec<T> {
        let mut out = Vec::with_capacity(n_rows * (offset + e));
        for r in 0..n_rows {
            out.extend_from_slice(&x[r * s..(r + 1) * s]);
            out.resize(out.len() + (offset - s), T::default());
            out.extend_from_slice(&y[r * e..(r + 1) * e]);
        }
        out
    }
    let n = a.n_vertices();
    let (s, e) = (a.n_components(), b.n_components());
    let shape = [n, 3, offset + e];
    match (a.data(), b.data()) {
        (BasisData::F32(x), BasisData::F32(y)) => arr(&shape, rows(x, y, 3 * n, s, e, offset)),
        _ => {
            let (x, y) = (a.to_f64_vec(), b.to_f64_vec());
            arr(&shape, rows(&x, &y, 3 * n, s, e, offset))
        }
    }
}

/// Where the expression components start in `shapedirs`: at [`FLAME_N_SHAPE`] when the model has
/// fewer identity components and some expression components (so FLAME code splits it right),
/// right after the identity components otherwise.
fn expression_offset(m: &HeadModel) -> usize {
    if m.n_shape() < FLAME_N_SHAPE && m.n_expression() > 0 {
        FLAME_N_SHAPE
    } else {
        m.n_shape()
    }
}

fn basis_array(b: &Basis) -> Array {
    let shape = [b.n_vertices(), 3, b.n_components()];
    match b.data() {
        BasisData::F32(x) => arr(&shape, x.clone()),
        BasisData::F64(x) => arr(&shape, x.clone()),
    }
}

fn dense(m: &sprs::CsMat<f64>) -> Vec<f64> {
    let mut out = vec![0.0; m.rows() * m.cols()];
    for (v, (r, c)) in m.iter() {
        out[r * m.cols() + c] += *v;
    }
    out
}

/// The open-layout archive of a model (see the module docs for the keys).
///
/// ```
/// let z = netbridge::model_io::model_to_npz(rig::procedural::builtin_head(), "head.npz");
/// assert_eq!(z.require("kintree_table").unwrap().shape(), &[2, 5]);
/// ```
pub fn model_to_npz(m: &HeadModel, name: &str) -> Tensors {
    let n = m.n_vertices();
    let k = m.n_joints();
    let mut z = Tensors::new(name);
    z.insert(
        "v_template",
        arr(&[n, 3], m.template().iter().flatten().copied().collect()),
    );
    z.insert(
        "f",
        arr(
            &[m.faces().len(), 3],
            m.faces().iter().flatten().copied().collect(),
        ),
    );
    let offset = expression_offset(m);
    z.insert(
        "shapedirs",
        concat_bases(m.shape_basis(), m.expression_basis(), offset),
    );
    z.insert("posedirs", basis_array(m.pose_basis()));
    z.insert("J_regressor", arr(&[k, n], dense(m.joint_regressor())));
    z.insert("weights", arr(&[n, k], dense(m.skin_weights())));
    let mut kt: Vec<i64> = m
        .parents()
        .iter()
        .map(|p| p.map_or(FLAME_ROOT_PARENT, |p| p as i64))
        .collect();
    kt.extend((0..k).map(|j| j as i64));
    z.insert("kintree_table", arr(&[2, k], kt));
    z.insert(
        "J",
        arr(&[k, 3], m.rest_joints().iter().flatten().copied().collect()),
    );
    z.insert("meshlam_layout_version", Array::scalar(LAYOUT_VERSION));
    z.insert("meshlam_n_shape", Array::scalar(m.n_shape() as i64));
    z.insert("meshlam_expression_offset", Array::scalar(offset as i64));
    z.insert(
        "meshlam_n_expression",
        Array::scalar(m.n_expression() as i64),
    );
    if let Some(uv) = m.uvs() {
        z.insert(
            "vt",
            arr(
                &[uv.coords.len(), 2],
                uv.coords.iter().flatten().copied().collect(),
            ),
        );
        z.insert(
            "ft",
            arr(
                &[uv.faces.len(), 3],
                uv.faces.iter().flatten().map(|&i| i64::from(i)).collect(),
            ),
        );
    }
    if let Some(e) = m.eyelids() {
        z.insert(
            "l_eyelid",
            arr(&[n, 3], e.left.iter().flatten().copied().collect()),
        );
        z.insert(
            "r_eyelid",
            arr(&[n, 3], e.right.iter().flatten().copied().collect()),
        );
    }
    for (name, idx) in m.regions() {
        z.insert(
            &format!("region_{name}"),
            arr(&[idx.len()], idx.iter().map(|&i| i64::from(i)).collect()),
        );
    }
    z
}

/// Writes a model in the open npz layout (entries stored uncompressed, like `np.savez`).
///
/// ```no_run
/// let m = netbridge::model_io::load_model("builtin").unwrap();
/// netbridge::model_io::write_model_npz("head.npz", &m).unwrap();
/// ```
pub fn write_model_npz(path: impl AsRef<Path>, m: &HeadModel) -> Result<(), ModelIoError> {
    let path = path.as_ref();
    let z = model_to_npz(m, &path.display().to_string());
    Ok(write_npz(path, &z, npz_compression_for(m))?)
}

/// Writes the open layout to a `.npz` ([`write_model_npz`]) or, when `path` ends in
/// `.safetensors`, to a safetensors file with the same keys.
///
/// ```no_run
/// let m = netbridge::model_io::load_model("builtin").unwrap();
/// netbridge::model_io::write_model_file("head.safetensors", &m).unwrap();
/// let back = netbridge::model_io::load_model("head.safetensors").unwrap();
/// assert_eq!(back.n_vertices(), m.n_vertices());
/// ```
pub fn write_model_file(path: impl AsRef<Path>, m: &HeadModel) -> Result<(), ModelIoError> {
    let path = path.as_ref();
    if crate::tensor::TensorFormat::of_path(path) == Some(crate::tensor::TensorFormat::Safetensors)
    {
        let z = model_to_npz(m, &path.display().to_string());
        return Ok(crate::tensor::write_safetensors(path, &z)?);
    }
    write_model_npz(path, m)
}

/// How [`write_model_npz`] stores a model's entries: deflated when `shapedirs` carries zero
/// padding up to FLAME's 300 identity columns (it compresses to almost nothing), stored as they
/// are otherwise (a full-size model's bases do not compress; stored is faster to write and read).
///
/// ```
/// use netbridge::tensor::Compression;
/// let c = netbridge::model_io::npz_compression_for(rig::procedural::builtin_head());
/// assert_eq!(c, Compression::Deflated);
/// ```
pub fn npz_compression_for(m: &HeadModel) -> Compression {
    if expression_offset(m) > m.n_shape() {
        Compression::Deflated
    } else {
        Compression::Stored
    }
}

/// Reads an open-layout (or FLAME-style) `.npz` model.
pub fn read_model_npz(path: impl AsRef<Path>) -> Result<HeadModel, ModelIoError> {
    model_from_npz(&read_npz(path)?)
}

struct Ctx<'a> {
    z: &'a Tensors,
}

impl Ctx<'_> {
    fn bad(&self, key: &str, reason: impl Into<String>) -> ModelIoError {
        ModelIoError::BadEntry {
            file: self.z.name().to_string(),
            key: key.to_string(),
            reason: reason.into(),
        }
    }

    fn get(&self, key: &str) -> Result<&Array, ModelIoError> {
        Ok(self.z.require(key)?)
    }

    fn shaped(&self, key: &str, want: &[Option<usize>]) -> Result<&Array, ModelIoError> {
        let a = self.get(key)?;
        a.expect_shape(want)
            .map_err(|e| e.renamed(&self.z.entry_name(key)))?;
        Ok(a)
    }

    fn f64s(&self, key: &str, a: &Array) -> Result<Vec<f64>, ModelIoError> {
        a.to_f64_vec()
            .map_err(|e: TensorError| e.renamed(&self.z.entry_name(key)).into())
    }

    fn i64s(&self, key: &str, a: &Array) -> Result<Vec<i64>, ModelIoError> {
        a.to_i64_vec()
            .map_err(|e: TensorError| e.renamed(&self.z.entry_name(key)).into())
    }

    fn scalar(&self, key: &str) -> Result<Option<usize>, ModelIoError> {
        match self.z.get(key) {
            None => Ok(None),
            Some(a) => {
                let v = self.i64s(key, a)?;
                match v.as_slice() {
                    [x] if *x >= 0 => Ok(Some(*x as usize)),
                    _ => Err(self.bad(key, "expected one non-negative integer")),
                }
            }
        }
    }

    fn rows3(&self, key: &str, n: Option<usize>) -> Result<Vec<[f64; 3]>, ModelIoError> {
        let a = self.shaped(key, &[n, Some(3)])?;
        Ok(self
            .f64s(key, a)?
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect())
    }

    fn basis(
        &self,
        key: &str,
        a: &Array,
        n: usize,
        start: usize,
        count: usize,
    ) -> Result<Basis, ModelIoError> {
        let l = a.shape()[2];
        let r = if a.dtype() == DType::F32 {
            let all = a
                .to_vec::<f32>()
                .map_err(|e| e.renamed(&self.z.entry_name(key)))?;
            Basis::from_f32(n, count, select_columns(&all, l, 3 * n, start, count))
        } else {
            let all = self.f64s(key, a)?;
            Basis::from_f64(n, count, select_columns(&all, l, 3 * n, start, count))
        };
        r.map_err(|e| self.bad(key, e.to_string()))
    }
}

/// The model held by an open-layout archive (see the module docs); every shape is checked and
/// the result passes [`HeadModel::new`].
pub fn model_from_npz(z: &Tensors) -> Result<HeadModel, ModelIoError> {
    let c = Ctx { z };
    let template = c.rows3("v_template", None)?;
    let n = template.len();
    let sd = c.shaped("shapedirs", &[Some(n), Some(3), None])?;
    let l = sd.shape()[2];
    let s = c.scalar("meshlam_n_shape")?.unwrap_or(FLAME_N_SHAPE).min(l);
    let offset = c.scalar("meshlam_expression_offset")?.unwrap_or(s);
    if offset < s || offset > l {
        return Err(c.bad(
            "meshlam_expression_offset",
            format!(
                "offset {offset} is outside {s}..={l} (identity components .. shapedirs width)"
            ),
        ));
    }
    if let Some(e) = c.scalar("meshlam_n_expression")?
        && offset + e != l
    {
        return Err(c.bad(
            "meshlam_n_expression",
            format!("{e} components from column {offset} declared, shapedirs has {l}"),
        ));
    }
    let shape_basis = c.basis("shapedirs", sd, n, 0, s)?;
    let expression_basis = c.basis("shapedirs", sd, n, offset, l - offset)?;
    let pose_basis = match z.get("posedirs") {
        Some(_) => {
            let pd = c.shaped("posedirs", &[Some(n), Some(3), None])?;
            c.basis("posedirs", pd, n, 0, pd.shape()[2])?
        }
        None => Basis::empty(n),
    };
    // The joint count comes from the regressor; the weights are checked against it.
    let jr = c.shaped("J_regressor", &[None, Some(n)])?;
    let k = jr.shape()[0];
    let joint_regressor = dense_to_sparse(&c.f64s("J_regressor", jr)?, k, n);
    let w = c.shaped("weights", &[Some(n), Some(k)])?;
    let skin_weights = dense_to_sparse(&c.f64s("weights", w)?, n, k);
    let kt = c.shaped("kintree_table", &[Some(2), Some(k)])?;
    let parents = parents_from_kintree(&c.i64s("kintree_table", kt)?, k)?;
    let f = c.shaped("f", &[None, Some(3)])?;
    let mut faces = Vec::with_capacity(f.len() / 3);
    for (i, t) in c.i64s("f", f)?.chunks_exact(3).enumerate() {
        let mut tri = [0u32; 3];
        for (k, &x) in t.iter().enumerate() {
            tri[k] = u32::try_from(x).map_err(|_| c.bad("f", format!("face {i} holds {x}")))?;
        }
        faces.push(tri);
    }
    let uvs = match (z.get("vt"), z.get("ft")) {
        (Some(_), Some(_)) => {
            let vt = c.shaped("vt", &[None, Some(2)])?;
            let ft = c.shaped("ft", &[Some(faces.len()), Some(3)])?;
            Some(uvs_from_arrays(&c.f64s("vt", vt)?, &c.i64s("ft", ft)?)?)
        }
        (None, None) => None,
        _ => return Err(c.bad("vt", "vt and ft must be given together")),
    };
    let eyelids = match (z.get("l_eyelid"), z.get("r_eyelid")) {
        (Some(l), Some(r)) => Some(eyelids_from_arrays(
            &c.f64s("l_eyelid", l)?,
            &c.f64s("r_eyelid", r)?,
            n,
        )?),
        (None, None) => None,
        _ => return Err(c.bad("l_eyelid", "l_eyelid and r_eyelid must be given together")),
    };
    let mut regions = BTreeMap::new();
    for (key, a) in z.iter() {
        if let Some(name) = key.strip_prefix("region_") {
            let mut idx = Vec::with_capacity(a.len());
            for (i, x) in c.i64s(key, a)?.into_iter().enumerate() {
                idx.push(u32::try_from(x).map_err(|_| c.bad(key, format!("element {i} is {x}")))?);
            }
            regions.insert(name.to_string(), idx);
        }
    }
    let parts = HeadModelParts {
        template,
        shape_basis,
        expression_basis,
        pose_basis,
        joint_regressor,
        parents,
        skin_weights,
        faces,
        uvs,
        regions,
        eyelids,
    };
    HeadModel::new(parts).map_err(|source| ModelIoError::Model {
        file: z.name().to_string(),
        source,
    })
}
