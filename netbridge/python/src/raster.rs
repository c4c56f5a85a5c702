//! Rasterization and texture space: `rasterize` (the R operator), `unwrap` (U), `render` and
//! `sample_uv`. Cameras arrive as the JSON text of a camera file (the Python side serialises
//! the dict); images as C-contiguous float32 `(H, W, C)` arrays; outputs are flat buffers the
//! Python side reshapes without copying.

use crate::convert::{engine, faces, points, vec_out};
use meshcore::raster::{self, Camera, Image, RasterOptions, Shading, TexelMap, UnwrapOptions, Uvs};
use numpy::{PyArray1, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(rasterize, m)?)?;
    m.add_function(wrap_pyfunction!(unwrap, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(sample_uv, m)?)?;
    Ok(())
}

fn camera(json: &str) -> PyResult<Camera> {
    netbridge::camera::camera_from_json(json)
        .map_err(|e| PyValueError::new_err(format!("camera: {e}")))
}

fn image(a: &PyReadonlyArray3<'_, f32>, name: &str) -> PyResult<Image> {
    let s = a.shape();
    let data = a
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name}: the array must be C-contiguous")))?;
    Image::from_data(s[1], s[0], s[2], data.to_vec())
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

fn uv_table(a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 2]>> {
    if a.shape()[1] != 2 {
        return Err(PyValueError::new_err(format!(
            "uvs: expected shape (T, 2), got {:?}",
            a.shape()
        )));
    }
    let flat = a
        .as_slice()
        .map_err(|_| PyValueError::new_err("uvs: the array must be C-contiguous"))?;
    Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

/// Flat raster buffers: `(face_id, barycentric, depth)`.
type RasterOut<'py> = (
    Bound<'py, PyArray1<i32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// The raster of a mesh through a camera.
#[pyfunction]
fn rasterize<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    camera_json: &str,
    cull_back_faces: bool,
) -> PyResult<RasterOut<'py>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let cam = camera(camera_json)?;
    let rows = v.rows()?;
    let options = RasterOptions { cull_back_faces };
    let r = py
        .detach(|| raster::rasterize(&rows, &f, &cam, &options))
        .map_err(engine)?;
    let bary: Vec<f64> = r.barycentric.iter().flatten().copied().collect();
    Ok((
        vec_out(py, r.face_id),
        vec_out(py, bary),
        vec_out(py, r.depth),
    ))
}

/// Flat unwrap results: `(texture, seen, weight, texels_on_faces)`.
type UnwrapOut<'py> = (
    Bound<'py, PyArray1<f32>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<f32>>,
    usize,
);

/// A photo unwrapped into a `size x size` atlas.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
fn unwrap<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    uvs: PyReadonlyArray2<'py, f64>,
    uv_faces: &Bound<'py, PyAny>,
    camera_json: &str,
    photo: PyReadonlyArray3<'py, f32>,
    size: usize,
    dilation: usize,
    depth_tolerance: f64,
) -> PyResult<UnwrapOut<'py>> {
    if size == 0 || size > 8192 {
        return Err(PyValueError::new_err(format!(
            "size: {size} not in 1..=8192"
        )));
    }
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let uf = faces(uv_faces, "uv_faces")?;
    let coords = uv_table(&uvs)?;
    let cam = camera(camera_json)?;
    let img = image(&photo, "image")?;
    let rows = v.rows()?;
    let options = UnwrapOptions {
        depth_tolerance,
        dilation: dilation.min(size),
        ..UnwrapOptions::default()
    };
    let u = py
        .detach(|| {
            let uv = Uvs {
                coords: &coords,
                faces: &uf,
            };
            uv.check(f.len())?;
            let r = raster::rasterize(&rows, &f, &cam, &RasterOptions::default())?;
            let map = TexelMap::new(uv, size, size)?;
            raster::unwrap(&rows, &f, &map, &cam, &r, &img, &options)
        })
        .map_err(engine)?;
    Ok((
        vec_out(py, u.texture.data),
        vec_out(py, u.seen),
        vec_out(py, u.weight),
        u.texels_on_faces,
    ))
}

/// Flat render results: `(image, channels, covered)`.
type RenderOut<'py> = (Bound<'py, PyArray1<f32>>, usize, Bound<'py, PyArray1<bool>>);

/// The mesh rendered through a camera: textured when `texture` is given, else flat-shaded.
#[pyfunction]
#[pyo3(signature = (vertices, faces_in, camera_json, uvs=None, uv_faces=None, texture=None))]
fn render<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces_in: &Bound<'py, PyAny>,
    camera_json: &str,
    uvs: Option<PyReadonlyArray2<'py, f64>>,
    uv_faces: Option<&Bound<'py, PyAny>>,
    texture: Option<PyReadonlyArray3<'py, f32>>,
) -> PyResult<RenderOut<'py>> {
    let v = points(vertices, "vertices")?;
    let f = faces(faces_in, "faces")?;
    let cam = camera(camera_json)?;
    let rows = v.rows()?;
    let textured = match (&uvs, uv_faces, &texture) {
        (Some(u), Some(uf), Some(t)) => {
            Some((uv_table(u)?, faces(uf, "uv_faces")?, image(t, "texture")?))
        }
        (None, None, None) => None,
        _ => {
            return Err(PyValueError::new_err(
                "uvs, uv_faces and texture go together: give all three or none",
            ))
        }
    };
    let (img, covered) = py
        .detach(|| {
            let r = raster::rasterize(&rows, &f, &cam, &RasterOptions::default())?;
            let shading = match &textured {
                Some((coords, uf, tex)) => Shading::Texture {
                    uvs: Uvs { coords, faces: uf },
                    texture: tex,
                },
                None => Shading::Flat,
            };
            let img = raster::render(&rows, &f, &cam, &r, shading, &[])?;
            let covered: Vec<bool> = r.face_id.iter().map(|&i| i >= 0).collect();
            Ok::<_, raster::RasterError>((img, covered))
        })
        .map_err(engine)?;
    let channels = img.channels;
    Ok((vec_out(py, img.data), channels, vec_out(py, covered)))
}

/// A UV feature map sampled at the vertices, averaged over each vertex's corners.
#[pyfunction]
fn sample_uv<'py>(
    py: Python<'py>,
    feature_map: PyReadonlyArray3<'py, f32>,
    faces_in: &Bound<'py, PyAny>,
    uvs: PyReadonlyArray2<'py, f64>,
    uv_faces: &Bound<'py, PyAny>,
    n_vertices: usize,
) -> PyResult<Bound<'py, PyArray1<f32>>> {
    let map = image(&feature_map, "feature_map")?;
    let f = faces(faces_in, "faces")?;
    let uf = faces(uv_faces, "uv_faces")?;
    let coords = uv_table(&uvs)?;
    let out = py
        .detach(|| {
            raster::sample_uv(
                &map,
                &f,
                Uvs {
                    coords: &coords,
                    faces: &uf,
                },
                n_vertices,
            )
        })
        .map_err(engine)?;
    Ok(vec_out(py, out))
}
