//! Head models: loading, posing, re-rigging (offsets from arrays or from a Python callable) and
//! glTF export.

use crate::convert::{
    batch_out, bounded, csr_out, engine, faces_out, points, points_out, vec_out, CsrParts,
};
use netbridge::avatar::{build_avatar, Animation, AvatarOptions, Texture};
use netbridge::pipeline::{loop_summary, run_loop_cached, RerigOptions};
use numpy::{PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rig::lbs::{Frame, Params};
use rig::model::HeadModel;
use rig::regressor::RegressorCache;
use rig::rerig::{rerig_loop_cached, IterationOffsets, RerigParams};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load_model, m)?)?;
    m.add_class::<Model>()?;
    Ok(())
}

/// A head rig (`meshlam.Model`). Immutable; re-rigging returns a new one.
#[pyclass(name = "Model", module = "meshlam._native", frozen)]
pub(crate) struct Model {
    model: Arc<HeadModel>,
    /// The regressor factorisations of this model, kept across `rerig` calls.
    cache: Mutex<RegressorCache>,
}

impl Model {
    fn new(model: HeadModel) -> Self {
        Model {
            model: Arc::new(model),
            cache: Mutex::new(RegressorCache::new()),
        }
    }

    /// The regressor cache, taken out for one call (a call made meanwhile, e.g. from a
    /// callback, starts from an empty cache instead of waiting on this one).
    fn take_cache(&self) -> RegressorCache {
        std::mem::take(&mut *self.cache.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// Puts a cache back after a call.
    fn put_cache(&self, cache: RegressorCache) {
        *self.cache.lock().unwrap_or_else(|p| p.into_inner()) = cache;
    }
}

/// Loads `builtin`, a FLAME `.pkl` or the open layout (`.npz` / `.safetensors`), with FLAME's
/// side files when given: regions from a `FLAME_masks.pkl`, UVs from a `FLAME_texture.npz`,
/// eyelid blendshapes from two `.npy` files.
#[pyfunction]
#[pyo3(signature = (spec, masks=None, uvs=None, eyelids=None))]
fn load_model(
    py: Python<'_>,
    spec: &str,
    masks: Option<PathBuf>,
    uvs: Option<PathBuf>,
    eyelids: Option<(PathBuf, PathBuf)>,
) -> PyResult<Model> {
    let side = netbridge::model_io::SideFiles {
        masks,
        uvs,
        eyelids,
    };
    let m = py
        .detach(|| netbridge::model_io::load_model_with(spec, &side))
        .map_err(engine)?;
    Ok(Model::new(m))
}

/// Rows of a `(B, k)` float64 parameter table (the Python layer makes every table 2-D).
fn table<'py>(
    obj: Option<&Bound<'py, PyAny>>,
    name: &str,
    max: usize,
) -> PyResult<Option<(usize, Vec<f64>, usize)>> {
    let Some(obj) = obj else { return Ok(None) };
    let a = obj
        .extract::<PyReadonlyArray2<'py, f64>>()
        .map_err(|_| PyValueError::new_err(format!("{name}: expected a (B, k) float64 array")))?;
    let (b, k) = (a.shape()[0], a.shape()[1]);
    if k > max {
        return Err(PyValueError::new_err(format!(
            "{name}: {k} values per row, the model takes at most {max}"
        )));
    }
    let flat = a
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name}: the array must be C-contiguous")))?;
    if let Some(i) = flat.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}: element {i} is not finite"
        )));
    }
    Ok(Some((b, flat.to_vec(), k)))
}

/// A UV table and its faces.
type UvLayoutOut<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<i64>>);

#[pymethods]
impl Model {
    /// Vertices `N`.
    #[getter]
    fn n_vertices(&self) -> usize {
        self.model.n_vertices()
    }
    /// Faces.
    #[getter]
    fn n_faces(&self) -> usize {
        self.model.faces().len()
    }
    /// Joints `K`.
    #[getter]
    fn n_joints(&self) -> usize {
        self.model.n_joints()
    }
    /// Identity components.
    #[getter]
    fn n_shape(&self) -> usize {
        self.model.n_shape()
    }
    /// Expression components.
    #[getter]
    fn n_expression(&self) -> usize {
        self.model.n_expression()
    }
    /// The rest template `(N, 3)` (a new array).
    #[getter]
    fn template<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        points_out(py, self.model.template().to_vec())
    }
    /// The faces `(F, 3)`.
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        faces_out(py, self.model.faces())
    }
    /// The UV layout `(uvs (T, 2), uv_faces (F, 3))`, if the model has one.
    #[getter]
    fn uv_layout<'py>(&self, py: Python<'py>) -> Option<UvLayoutOut<'py>> {
        self.model.uvs().map(|u| {
            let flat: Vec<f64> = u.coords.iter().flatten().copied().collect();
            let coords = numpy::ndarray::Array2::from_shape_vec((u.coords.len(), 2), flat)
                .unwrap_or_else(|_| numpy::ndarray::Array2::zeros((0, 2)));
            (
                PyArray2::from_owned_array(py, coords),
                faces_out(py, &u.faces),
            )
        })
    }
    /// The joint parents (`-1` for a root).
    #[getter]
    fn parents(&self) -> Vec<i64> {
        self.model
            .parents()
            .iter()
            .map(|p| p.map_or(-1, |p| p as i64))
            .collect()
    }
    /// The skin weights `N x K`, CSR parts.
    #[getter]
    fn skin_weights<'py>(&self, py: Python<'py>) -> CsrParts<'py> {
        csr_out(py, self.model.skin_weights().clone())
    }
    /// The joint regressor `K x N`, CSR parts.
    #[getter]
    fn joint_regressor<'py>(&self, py: Python<'py>) -> CsrParts<'py> {
        csr_out(py, self.model.joint_regressor().clone())
    }
    /// Named vertex regions.
    #[getter]
    fn regions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, idx) in self.model.regions() {
            d.set_item(
                name,
                vec_out(py, idx.iter().map(|&i| i64::from(i)).collect()),
            )?;
        }
        Ok(d)
    }

    /// Poses a batch: every table is `(B, k)` or `(1, k)` (broadcast), `None` for zeros.
    /// Returns `(B, N, 3)` float64 vertices.
    #[pyo3(signature = (shape=None, expression=None, pose=None, translation=None, eyelids=None))]
    fn pose<'py>(
        &self,
        py: Python<'py>,
        shape: Option<&Bound<'py, PyAny>>,
        expression: Option<&Bound<'py, PyAny>>,
        pose: Option<&Bound<'py, PyAny>>,
        translation: Option<&Bound<'py, PyAny>>,
        eyelids: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
        let m = &*self.model;
        let tables = [
            table(shape, "shape", m.n_shape())?,
            table(expression, "expression", m.n_expression())?,
            table(pose, "pose", m.n_pose())?,
            table(translation, "translation", 3)?,
            table(eyelids, "eyelids", 2)?,
        ];
        let mut b = 1;
        for (t, name) in
            tables
                .iter()
                .zip(["shape", "expression", "pose", "translation", "eyelids"])
        {
            if let Some((rows, _, _)) = t
                && *rows != 1
            {
                if b != 1 && b != *rows {
                    return Err(PyValueError::new_err(format!(
                        "{name}: {rows} rows, another table has {b}"
                    )));
                }
                b = *rows;
            }
        }
        let n = m.n_vertices();
        bounded("the batch", b.checked_mul(n).and_then(|x| x.checked_mul(3)))?;
        let row = |t: &Option<(usize, Vec<f64>, usize)>, i: usize| -> Vec<f64> {
            match t {
                None => Vec::new(),
                Some((rows, v, k)) => {
                    let i = if *rows == 1 { 0 } else { i };
                    v[i * k..(i + 1) * k].to_vec()
                }
            }
        };
        let fixed = |v: Vec<f64>, n: usize| -> Vec<f64> {
            let mut out = vec![0.0; n];
            out[..v.len()].copy_from_slice(&v);
            out
        };
        let params: Vec<Params> = (0..b)
            .map(|i| {
                let t = fixed(row(&tables[3], i), 3);
                let e = fixed(row(&tables[4], i), 2);
                Params {
                    shape: row(&tables[0], i),
                    frame: Frame {
                        expression: row(&tables[1], i),
                        pose: row(&tables[2], i),
                        translation: [t[0], t[1], t[2]],
                        eyelids: [e[0], e[1]],
                    },
                }
            })
            .collect();
        let flat = py
            .detach(|| -> Result<Vec<f64>, rig::lbs::LbsError> {
                let posed = rig::lbs::forward_batch::<f64>(m, &params)?;
                let mut flat = Vec::with_capacity(b * n * 3);
                for p in posed {
                    flat.extend(p.vertices.iter().flatten());
                }
                Ok(flat)
            })
            .map_err(engine)?;
        Ok(batch_out(py, b, n, flat))
    }

    /// A hair-like offset field: `amplitude` along the normals over the scalp region, fading
    /// in at its border (the field the benchmarks and the demo use).
    fn synthetic_hair_offsets<'py>(
        &self,
        py: Python<'py>,
        amplitude: f64,
    ) -> Bound<'py, PyArray2<f64>> {
        points_out(py, rig::synthetic::hair_offsets(&self.model, amplitude))
    }

    /// Writes the open layout (`.npz`, or `.safetensors` by the extension).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let m = &*self.model;
        py.detach(|| netbridge::model_io::write_model_file(&path, m))
            .map_err(engine)
    }

    /// The refinement loop with offset fields given as arrays (what `meshlam rerig` runs):
    /// `fields` holds one `(N, 3)` float64 array per iteration (on the original vertices, or
    /// on that iteration's input mesh), or one field split into `iterations` equal steps.
    /// Returns `(model, P parts, clipped offsets per iteration, report JSON)`.
    #[pyo3(signature = (fields, iterations=None, max_edge=0.01))]
    fn rerig_fields<'py>(
        &self,
        py: Python<'py>,
        fields: Vec<Bound<'py, PyAny>>,
        iterations: Option<usize>,
        max_edge: f64,
    ) -> PyResult<RerigOut<'py>> {
        let fields: Vec<Vec<[f64; 3]>> = fields
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let p = points(f, &format!("offsets[{i}]"))?;
                let rows = p.rows()?.into_owned();
                if let Some(j) = rows.iter().position(|r| !r.iter().all(|x| x.is_finite())) {
                    return Err(PyValueError::new_err(format!(
                        "offsets[{i}]: the offset of vertex {j} is not finite"
                    )));
                }
                Ok(rows)
            })
            .collect::<PyResult<_>>()?;
        let opts = RerigOptions {
            iterations,
            params: RerigParams {
                max_edge,
                ..RerigParams::default()
            },
        };
        let model = &*self.model;
        let mut cache = self.take_cache();
        let result = py.detach(|| run_loop_cached(model, &fields, &opts, &mut cache));
        self.put_cache(cache);
        rerig_out(py, result.map_err(engine)?)
    }

    /// The refinement loop asking `offsets_for(iteration, template)` for each iteration's
    /// offsets (a network in the loop): `template` is the current `(N_t, 3)` rest mesh; the
    /// callable returns `(N_t, 3)` offsets on it, or `(N_0, 3)` on the original vertices.
    #[pyo3(signature = (offsets_for, iterations, max_edge=0.01))]
    fn rerig_callback<'py>(
        &self,
        py: Python<'py>,
        offsets_for: Bound<'py, PyAny>,
        iterations: usize,
        max_edge: f64,
    ) -> PyResult<RerigOut<'py>> {
        if iterations == 0 {
            return Err(PyValueError::new_err("iterations: must be at least 1"));
        }
        let params = RerigParams {
            max_edge,
            ..RerigParams::default()
        };
        let model = &*self.model;
        let callback = offsets_for.unbind();
        // The Python exception of a failing callback, re-raised as it is (KeyboardInterrupt
        // stays KeyboardInterrupt).
        let raised: Mutex<Option<PyErr>> = Mutex::new(None);
        let mut cache = self.take_cache();
        let result = py.detach(|| {
            rerig_loop_cached(model, iterations, &params, &mut cache, |input| {
                Python::attach(|py| -> Result<IterationOffsets, String> {
                    let keep = |e: PyErr| {
                        let text = e.to_string();
                        *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                        text
                    };
                    let template = points_out(py, input.model.template().to_vec());
                    let got = callback
                        .call1(py, (input.iteration, template))
                        .map_err(keep)?;
                    let got = py
                        .import("numpy")
                        .and_then(|np| {
                            np.call_method1("ascontiguousarray", (got.bind(py), "float64"))
                        })
                        .map_err(keep)?;
                    let p = points(&got, "offsets").map_err(keep)?;
                    let rows = p.rows().map_err(keep)?.into_owned();
                    if let Some(j) = rows.iter().position(|r| !r.iter().all(|x| x.is_finite())) {
                        return Err(format!("the offset of vertex {j} is not finite"));
                    }
                    // On the current mesh when the rows fit it (always in iteration 1), else
                    // on the original vertices (the loop refuses any other count).
                    Ok(if rows.len() == input.model.n_vertices() {
                        IterationOffsets::Current(rows)
                    } else {
                        IterationOffsets::Original(rows)
                    })
                })
            })
        });
        self.put_cache(cache);
        if let Some(e) = raised.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e);
        }
        let result = result.map_err(engine)?;
        rerig_out(py, result)
    }

    /// Writes an animatable glTF avatar (`.glb`, or `.gltf` + `.bin`) and returns the report as
    /// JSON. `texture` is a PNG or JPEG file; `animation` is `"demo"` or a clip file.
    #[pyo3(signature = (path, identity=None, texture=None, animation=None, max_influences=4))]
    fn export_gltf(
        &self,
        py: Python<'_>,
        path: PathBuf,
        identity: Option<Vec<f64>>,
        texture: Option<PathBuf>,
        animation: Option<String>,
        max_influences: usize,
    ) -> PyResult<String> {
        let m = &*self.model;
        let texture = texture
            .map(|t| {
                let bytes = std::fs::read(&t)
                    .map_err(|e| PyValueError::new_err(format!("texture: {}: {e}", t.display())))?;
                Texture::from_bytes(bytes).map_err(engine)
            })
            .transpose()?;
        let clip = match animation.as_deref() {
            None => None,
            Some("demo") => Some(Animation::demo(m)),
            Some(p) => Some(Animation::read_npz(std::path::Path::new(p), m).map_err(engine)?),
        };
        let options = AvatarOptions {
            identity: identity.unwrap_or_default(),
            max_influences,
            texture,
            clip,
            ..AvatarOptions::default()
        };
        let report = py
            .detach(|| {
                let a = build_avatar(m, &options)?;
                a.write(&path)?;
                Ok::<_, netbridge::avatar::AvatarError>(a.report)
            })
            .map_err(engine)?;
        serde_json::to_string(&report).map_err(engine)
    }
}

type RerigOut<'py> = (Model, CsrParts<'py>, Vec<Bound<'py, PyArray2<f64>>>, String);

fn rerig_out(py: Python<'_>, r: rig::rerig::Rerig) -> PyResult<RerigOut<'_>> {
    let report = serde_json::to_string(&loop_summary(&r)).map_err(engine)?;
    let clipped = r
        .clipped_offsets
        .into_iter()
        .map(|c| points_out(py, c))
        .collect();
    Ok((
        Model::new(r.model),
        csr_out(py, r.provenance),
        clipped,
        report,
    ))
}
