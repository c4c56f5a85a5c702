//! Mesh functions: the topology correction, Laplacians, mass matrices, the Laplacian loss,
//! closest points and ray casts.

use crate::convert::{
    bounded, csr_out, engine, faces, faces_out, indices, layout, points, points_out, raw_faces,
    vec_out, CsrParts,
};
use meshcore::ops::{LapLossKind, LaplacianLoss, MassKind};
use meshcore::spatial::FaceBvh;
use numpy::{PyArray1, PyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(correct_topology, m)?)?;
    m.add_function(wrap_pyfunction!(inspect, m)?)?;
    m.add_function(wrap_pyfunction!(repair, m)?)?;
    m.add_function(wrap_pyfunction!(isotropic_remesh, m)?)?;
    m.add_function(wrap_pyfunction!(continuous_remesh_step, m)?)?;
    m.add_function(wrap_pyfunction!(uniform_laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(cotan_laplacian, m)?)?;
    m.add_function(wrap_pyfunction!(mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(closest_points, m)?)?;
    m.add_function(wrap_pyfunction!(ray_cast, m)?)?;
    m.add_function(wrap_pyfunction!(passthrough, m)?)?;
    m.add_function(wrap_pyfunction!(bench_correct_topology, m)?)?;
    m.add_class::<LapLoss>()?;
    Ok(())
}

/// The corrected mesh, its provenance and the report (see `meshlam.correct_topology`).
type Corrected<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    CsrParts<'py>,
    Bound<'py, PyArray1<i64>>,
    CsrParts<'py>,
    String,
);

/// What `meshlam correct` does, on arrays.
#[pyfunction]
#[pyo3(signature = (vertices, faces_in, max_edge, reference=None, locked=None))]
fn correct_topology<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    max_edge: f64,
    reference: Option<&Bound<'py, PyAny>>,
    locked: Option<&Bound<'py, PyAny>>,
) -> PyResult<Corrected<'py>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let r = reference.map(|r| points(r, "reference")).transpose()?;
    let l = locked.map(|l| indices(l, "locked")).transpose()?;
    let rows = v.rows()?;
    let ref_rows = r.as_ref().map(|r| r.rows()).transpose()?;
    let (v, f, r, l) = (&*rows, &f, ref_rows.as_deref(), l.as_deref());
    let c = py
        .detach(|| netbridge::pipeline::correct_arrays(v, f, max_edge, r, l))
        .map_err(engine)?;
    let (pos, tri) = c.mesh.to_triangles();
    let faces_py = faces_out(py, &tri);
    let face_prov: Vec<i64> = c.face_provenance.iter().map(|&x| i64::from(x)).collect();
    Ok((
        points_out(py, pos),
        faces_py,
        csr_out(py, c.provenance),
        vec_out(py, face_prov),
        csr_out(py, c.corner_provenance),
        serde_json::to_string(&c.report).map_err(engine)?,
    ))
}

/// The defect report of mesh arrays as JSON (what `meshlam inspect --json` prints).
#[pyfunction]
fn inspect<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
) -> PyResult<String> {
    let v = points(vertices, "vertices")?;
    let f = raw_faces(faces_in, "faces")?;
    let rows = v.rows()?;
    let report = py
        .detach(|| netbridge::pipeline::inspect_arrays(&rows, &f))
        .map_err(engine)?;
    serde_json::to_string(&report).map_err(engine)
}

/// The repaired mesh, the maps to the input (`vertex_map`, `face_map`) and the report JSON.
type RepairedOut<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    String,
);

/// What `meshlam repair` does, on arrays.
#[pyfunction]
fn repair<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
) -> PyResult<RepairedOut<'py>> {
    let v = points(vertices, "vertices")?;
    let f = raw_faces(faces_in, "faces")?;
    let rows = v.rows()?;
    let (r, report) = py
        .detach(|| netbridge::pipeline::repair_arrays(&rows, &f))
        .map_err(engine)?;
    let (pos, tri) = r.mesh.to_triangles();
    let widen = |m: &[u32]| m.iter().map(|&x| i64::from(x)).collect::<Vec<_>>();
    Ok((
        points_out(py, pos),
        faces_out(py, &tri),
        vec_out(py, widen(&r.vertex_map)),
        vec_out(py, widen(&r.face_map)),
        serde_json::to_string(&report).map_err(engine)?,
    ))
}

/// The remeshed mesh, its provenance and the report JSON.
type Remeshed<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    CsrParts<'py>,
    String,
);

/// What `meshlam remesh` does, on arrays (the same defaults).
#[pyfunction]
#[pyo3(signature = (vertices, faces_in, target_edge, iterations=10, feature_angle=None, surface_tolerance=0.1, keep_seams=true))]
#[allow(clippy::too_many_arguments)]
fn isotropic_remesh<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    target_edge: f64,
    iterations: usize,
    feature_angle: Option<f64>,
    surface_tolerance: f64,
    keep_seams: bool,
) -> PyResult<Remeshed<'py>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let rows = v.rows()?;
    let mut options = netbridge::pipeline::RemeshOptions::new(target_edge);
    options.params.iterations = iterations;
    options.params.feature_angle_deg = feature_angle;
    options.params.surface_tolerance = Some(surface_tolerance);
    options.params.keep_seams = keep_seams;
    let (mesh, p, report) = py
        .detach(|| netbridge::pipeline::remesh_arrays(&rows, &f, &options))
        .map_err(engine)?;
    let (pos, tri) = mesh.to_triangles();
    Ok((
        points_out(py, pos),
        faces_out(py, &tri),
        csr_out(py, p),
        serde_json::to_string(&report).map_err(engine)?,
    ))
}

/// `(vertices, faces, P parts, face provenance, edge lengths, report JSON)` of one step.
type ContinuousOut<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<i64>>,
    CsrParts<'py>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<f64>>,
    String,
);

/// One continuous remeshing step; `edge_length` holds one value or one per vertex.
#[pyfunction]
#[pyo3(signature = (vertices, faces_in, edge_length, locked=None, flip=true))]
fn continuous_remesh_step<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    edge_length: numpy::PyReadonlyArray1<'py, f64>,
    locked: Option<&Bound<'py, PyAny>>,
    flip: bool,
) -> PyResult<ContinuousOut<'py>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let l = locked.map(|l| indices(l, "locked")).transpose()?;
    let lengths = layout(edge_length.as_slice())?;
    let rows = v.rows()?;
    let s = py
        .detach(|| {
            netbridge::pipeline::continuous_step_arrays(&rows, &f, lengths, l.as_deref(), flip)
        })
        .map_err(engine)?;
    let (pos, tri) = s.mesh.to_triangles();
    let fp: Vec<i64> = s.face_provenance.iter().map(|&x| i64::from(x)).collect();
    Ok((
        points_out(py, pos),
        faces_out(py, &tri),
        csr_out(py, s.provenance),
        vec_out(py, fp),
        vec_out(py, s.edge_length),
        serde_json::to_string(&s.report).map_err(engine)?,
    ))
}

/// The uniform graph Laplacian `L = A - D`.
#[pyfunction]
fn uniform_laplacian<'py>(
    py: Python<'py>,
    n_vertices: usize,
    faces_in: &Bound<'py, PyAny>,
) -> PyResult<CsrParts<'py>> {
    let f = faces(faces_in, "faces")?;
    let n_vertices = bounded("n_vertices", Some(n_vertices))?;
    let m = py
        .detach(|| meshcore::ops::uniform_laplacian(n_vertices, &f))
        .map_err(engine)?;
    Ok(csr_out(py, m))
}

/// The cotangent Laplacian (libigl's `cotmatrix` convention) and the report as JSON.
#[pyfunction]
fn cotan_laplacian<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
) -> PyResult<(CsrParts<'py>, String)> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let rows = v.rows()?;
    let (m, report) = py
        .detach(|| meshcore::ops::cotan_laplacian(&rows, &f))
        .map_err(engine)?;
    Ok((csr_out(py, m), format!("{report:?}")))
}

/// The diagonal mass matrix, `kind` `"voronoi"` or `"barycentric"`.
#[pyfunction]
#[pyo3(signature = (vertices, faces_in, kind="voronoi"))]
fn mass_matrix<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    kind: &str,
) -> PyResult<CsrParts<'py>> {
    let kind = match kind {
        "voronoi" => MassKind::Voronoi,
        "barycentric" => MassKind::Barycentric,
        other => {
            return Err(PyValueError::new_err(format!(
                "kind: expected \"voronoi\" or \"barycentric\", got {other:?}"
            )))
        }
    };
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let rows = v.rows()?;
    let m = py
        .detach(|| meshcore::ops::mass_matrix(&rows, &f, kind))
        .map_err(engine)?;
    Ok(csr_out(py, m))
}

/// `(face, barycentric, point, sqr_distance)` per query.
type Closest<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// `(hit, face, t, barycentric)` per ray.
type Hits<'py> = (
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
);

/// Closest points on the mesh: `(face, barycentric, point, sqr_distance)`.
#[pyfunction]
fn closest_points<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    queries: &Bound<'py, PyAny>,
) -> PyResult<Closest<'py>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let q = points(queries, "points")?;
    let (rows, qrows) = (v.rows()?, q.rows()?);
    let res = py
        .detach(|| FaceBvh::new(&rows, &f).and_then(|b| b.closest_points(&qrows)))
        .map_err(engine)?;
    Ok((
        vec_out(py, res.iter().map(|c| i64::from(c.face)).collect()),
        points_out(py, res.iter().map(|c| c.barycentric).collect()),
        points_out(py, res.iter().map(|c| c.point).collect()),
        vec_out(py, res.iter().map(|c| c.sqr_distance).collect()),
    ))
}

/// First hits of rays: `(hit, face, t, barycentric)`; a miss has `hit` false, face -1, t inf.
#[pyfunction]
fn ray_cast<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    origins: &Bound<'py, PyAny>,
    directions: &Bound<'py, PyAny>,
) -> PyResult<Hits<'py>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let o = points(origins, "origins")?;
    let d = points(directions, "directions")?;
    let (rows, orows, drows) = (v.rows()?, o.rows()?, d.rows()?);
    let hits = py
        .detach(|| FaceBvh::new(&rows, &f).and_then(|b| b.first_hits(&orows, &drows)))
        .map_err(engine)?;
    Ok((
        vec_out(py, hits.iter().map(Option::is_some).collect()),
        vec_out(
            py,
            hits.iter()
                .map(|h| h.map_or(-1, |h| i64::from(h.face)))
                .collect(),
        ),
        vec_out(
            py,
            hits.iter()
                .map(|h| h.map_or(f64::INFINITY, |h| h.t))
                .collect(),
        ),
        points_out(
            py,
            hits.iter()
                .map(|h| h.map_or([f64::NAN; 3], |h| h.barycentric))
                .collect(),
        ),
    ))
}

/// A new array with the same points: the cost of handing an array to the engine and back.
#[pyfunction]
fn passthrough<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let v = points(vertices, "vertices")?;
    let out = v.rows()?.into_owned();
    Ok(points_out(py, out))
}

/// Seconds per call of the same correction as `correct_topology` (import, correction, the
/// mapping back to the input), timed inside Rust `repeat` times: the reference for the cost of
/// the Python bridge (`benches/compare/python_overhead.py`).
#[pyfunction]
#[pyo3(signature = (vertices, faces_in, max_edge, reference=None, repeat=10))]
fn bench_correct_topology<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    max_edge: f64,
    reference: Option<&Bound<'py, PyAny>>,
    repeat: usize,
) -> PyResult<Vec<f64>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let r = reference.map(|r| points(r, "reference")).transpose()?;
    let rows = v.rows()?;
    let ref_rows = r.as_ref().map(|r| r.rows()).transpose()?;
    let (v, f, r) = (&*rows, &f, ref_rows.as_deref());
    py.detach(|| {
        (0..repeat)
            .map(|_| {
                let t = std::time::Instant::now();
                let c = netbridge::pipeline::correct_arrays(v, f, max_edge, r, None)?;
                let out = c.mesh.to_triangles();
                std::hint::black_box((out, c.provenance, c.corner_provenance));
                Ok(t.elapsed().as_secs_f64())
            })
            .collect::<Result<Vec<f64>, netbridge::pipeline::Error>>()
    })
    .map_err(engine)
}

/// The Laplacian regularisation loss bound to one topology (`meshlam.LaplacianLoss`).
#[pyclass(name = "LaplacianLoss", module = "meshlam._native", frozen)]
struct LapLoss {
    loss: LaplacianLoss,
}

#[pymethods]
impl LapLoss {
    #[new]
    #[pyo3(signature = (faces_in, n_vertices=None, reference=None, kind="uniform"))]
    fn new(
        py: Python<'_>,
        faces_in: &Bound<'_, PyAny>,
        n_vertices: Option<usize>,
        reference: Option<&Bound<'_, PyAny>>,
        kind: &str,
    ) -> PyResult<Self> {
        let f = faces(faces_in, "faces")?;
        let loss = match (kind, reference) {
            ("uniform", _) => {
                let n = match (n_vertices, reference) {
                    (Some(n), _) => n,
                    (None, Some(r)) => points(r, "reference")?.rows()?.len(),
                    (None, None) => f
                        .iter()
                        .flatten()
                        .map(|&i| i as usize + 1)
                        .max()
                        .unwrap_or(0),
                };
                let n = bounded("n_vertices", Some(n))?;
                py.detach(|| LaplacianLoss::uniform(n, &f))
            }
            ("cotangent", Some(r)) => {
                let r = points(r, "reference")?;
                let rows = r.rows()?;
                py.detach(|| LaplacianLoss::new(LapLossKind::Cotan, &rows, &f))
            }
            ("cotangent", None) => {
                return Err(PyValueError::new_err(
                    "reference: the cotangent loss needs reference positions",
                ))
            }
            (other, _) => {
                return Err(PyValueError::new_err(format!(
                    "kind: expected \"uniform\" or \"cotangent\", got {other:?}"
                )))
            }
        }
        .map_err(engine)?;
        Ok(LapLoss { loss })
    }

    /// Vertices of the topology.
    #[getter]
    fn n_vertices(&self) -> usize {
        self.loss.n_vertices()
    }

    /// The loss and its gradient for `(N, 3)` vertices, or per mesh of a `(B, N, 3)` batch
    /// (values `(B,)`); the gradient has the input's shape and dtype.
    fn value_and_grad<'py>(
        &self,
        py: Python<'py>,
        vertices: &Bound<'py, PyAny>,
    ) -> PyResult<(Py<PyAny>, Py<PyAny>)> {
        let loss = &self.loss;
        if let Ok(b) = vertices.extract::<PyReadonlyArray3<'py, f32>>() {
            return batch(py, loss, &b);
        }
        if let Ok(b) = vertices.extract::<PyReadonlyArray3<'py, f64>>() {
            return batch(py, loss, &b);
        }
        match points(vertices, "vertices")? {
            crate::convert::Points::F64(a) => {
                let v: &[[f64; 3]] = bytemuck::cast_slice(layout(a.as_slice())?);
                let mut g = vec![[0.0f64; 3]; v.len()];
                let value = py
                    .detach(|| loss.value_and_grad(v, &mut g))
                    .map_err(engine)?;
                Ok((
                    value.into_pyobject(py)?.into_any().unbind(),
                    points_out(py, g).into_any().unbind(),
                ))
            }
            crate::convert::Points::F32(a) => {
                let v: &[[f32; 3]] = bytemuck::cast_slice(layout(a.as_slice())?);
                let mut g = vec![[0.0f32; 3]; v.len()];
                let value = py
                    .detach(|| loss.value_and_grad(v, &mut g))
                    .map_err(engine)?;
                let n = g.len();
                let flat: Vec<f32> = bytemuck::allocation::try_cast_vec(g)
                    .unwrap_or_else(|(_, g)| g.into_iter().flatten().collect());
                let arr = numpy::ndarray::Array2::from_shape_vec((n, 3), flat)
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
                Ok((
                    value.into_pyobject(py)?.into_any().unbind(),
                    PyArray2::from_owned_array(py, arr).into_any().unbind(),
                ))
            }
        }
    }
}

fn batch<'py, T>(
    py: Python<'py>,
    loss: &LaplacianLoss,
    b: &PyReadonlyArray3<'py, T>,
) -> PyResult<(Py<PyAny>, Py<PyAny>)>
where
    T: numpy::Element + bytemuck::Pod + meshcore::ops::LossScalar,
{
    let shape = b.shape().to_vec();
    if shape[2] != 3 || shape[1] != loss.n_vertices() {
        return Err(PyValueError::new_err(format!(
            "vertices: expected shape (B, {}, 3), got {shape:?}",
            loss.n_vertices()
        )));
    }
    let flat = layout(b.as_slice())?;
    let v: &[[T; 3]] = bytemuck::cast_slice(flat);
    let mut g = vec![[T::from_f64(0.0); 3]; v.len()];
    let values = py
        .detach(|| loss.batch_value_and_grad(v, &mut g))
        .map_err(engine)?;
    let flat_g: Vec<T> = bytemuck::allocation::try_cast_vec(g)
        .unwrap_or_else(|(_, g)| g.into_iter().flatten().collect());
    let arr = numpy::ndarray::Array3::from_shape_vec((shape[0], shape[1], 3), flat_g)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((
        vec_out(py, values).into_any().unbind(),
        numpy::PyArray3::from_owned_array(py, arr)
            .into_any()
            .unbind(),
    ))
}
