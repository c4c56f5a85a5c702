//! NumPy arrays in and out: borrowed float64 points, widened float32, integer faces, CSR parts.

use crate::{InputError, MeshError, RigError};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{PyArray1, PyArray2, PyArray3, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use sprs::CsMat;
use std::borrow::Cow;

/// An `(N, 3)` float array, borrowed (float64) or widened (float32).
pub(crate) enum Points<'py> {
    F64(PyReadonlyArray2<'py, f64>),
    F32(PyReadonlyArray2<'py, f32>),
}

impl Points<'_> {
    /// The rows as `[f64; 3]`: a view of a float64 array, a widened copy of a float32 one.
    pub(crate) fn rows(&self) -> PyResult<Cow<'_, [[f64; 3]]>> {
        Ok(match self {
            Points::F64(a) => Cow::Borrowed(bytemuck::cast_slice(layout(a.as_slice())?)),
            Points::F32(a) => Cow::Owned(
                layout(a.as_slice())?
                    .chunks_exact(3)
                    .map(|c| [f64::from(c[0]), f64::from(c[1]), f64::from(c[2])])
                    .collect(),
            ),
        })
    }
}

/// The elements of an array that is C-contiguous and aligned (the Python layer makes inputs
/// so; anything else is refused here rather than misread).
pub(crate) fn layout<T, E>(s: Result<&[T], E>) -> PyResult<&[T]> {
    s.map_err(|_| PyValueError::new_err("the array must be C-contiguous and aligned"))
}

fn value_error(name: &str, what: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name}: {what}"))
}

/// Describes an array for an error message: `float64 array of shape (5, 2)`.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    match obj.cast::<numpy::PyUntypedArray>() {
        Ok(a) => format!("{} array of shape {:?}", a.dtype(), a.shape()),
        Err(_) => obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "object".into()),
    }
}

/// `obj` as `(N, 3)` points (`name` is used in errors).
pub(crate) fn points<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Points<'py>> {
    let p = if let Ok(a) = obj.extract::<PyReadonlyArray2<'py, f64>>() {
        Points::F64(a)
    } else if let Ok(a) = obj.extract::<PyReadonlyArray2<'py, f32>>() {
        Points::F32(a)
    } else {
        return Err(value_error(
            name,
            format!(
                "expected a float64 or float32 array of shape (N, 3), got {}",
                describe(obj)
            ),
        ));
    };
    let (shape, usable) = match &p {
        Points::F64(a) => (a.shape().to_vec(), a.as_slice().is_ok()),
        Points::F32(a) => (a.shape().to_vec(), a.as_slice().is_ok()),
    };
    if shape[1] != 3 {
        return Err(value_error(
            name,
            format!("expected shape (N, 3), got {shape:?}"),
        ));
    }
    if !usable {
        return Err(value_error(
            name,
            "the array must be C-contiguous and aligned",
        ));
    }
    Ok(p)
}

/// `obj` as `(F, 3)` int64 indices as they are (negative or out-of-range ones included).
pub(crate) fn raw_faces(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[i64; 3]>> {
    let a = obj.extract::<PyReadonlyArray2<'_, i64>>().map_err(|_| {
        value_error(
            name,
            format!(
                "expected an int64 array of shape (F, 3), got {}",
                describe(obj)
            ),
        )
    })?;
    if a.shape()[1] != 3 {
        return Err(value_error(
            name,
            format!("expected shape (F, 3), got {:?}", a.shape()),
        ));
    }
    let flat = a
        .as_slice()
        .map_err(|_| value_error(name, "the array must be C-contiguous and aligned"))?;
    Ok(bytemuck::cast_slice::<i64, [i64; 3]>(flat).to_vec())
}

/// `obj` as `(F, 3)` vertex indices of any integer dtype.
pub(crate) fn faces(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[u32; 3]>> {
    let a = obj.extract::<PyReadonlyArray2<'_, i64>>().map_err(|_| {
        value_error(
            name,
            format!(
                "expected an int64 array of shape (F, 3), got {}",
                describe(obj)
            ),
        )
    })?;
    let shape = a.shape().to_vec();
    if shape[1] != 3 {
        return Err(value_error(
            name,
            format!("expected shape (F, 3), got {shape:?}"),
        ));
    }
    let flat = a
        .as_slice()
        .map_err(|_| value_error(name, "the array must be C-contiguous and aligned"))?;
    let mut out = Vec::with_capacity(shape[0]);
    for (f, c) in flat.chunks_exact(3).enumerate() {
        let mut t = [0u32; 3];
        for k in 0..3 {
            t[k] = u32::try_from(c[k]).map_err(|_| {
                value_error(
                    name,
                    format!("face {f} has the invalid vertex index {}", c[k]),
                )
            })?;
        }
        out.push(t);
    }
    Ok(out)
}

/// `obj` as a 1-D index array of any integer dtype (converted by the Python layer to int64).
pub(crate) fn indices(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<usize>> {
    let a = obj
        .extract::<numpy::PyReadonlyArray1<'_, i64>>()
        .map_err(|_| {
            value_error(
                name,
                format!("expected a 1-D int64 array, got {}", describe(obj)),
            )
        })?;
    let flat = a
        .as_slice()
        .map_err(|_| value_error(name, "the array must be C-contiguous and aligned"))?;
    flat.iter()
        .enumerate()
        .map(|(i, &x)| {
            usize::try_from(x)
                .map_err(|_| value_error(name, format!("element {i} is the invalid index {x}")))
        })
        .collect()
}

/// `(N, 3)` float64 output owning `v`'s buffer.
pub(crate) fn points_out(py: Python<'_>, v: Vec<[f64; 3]>) -> Bound<'_, PyArray2<f64>> {
    let n = v.len();
    let flat: Vec<f64> = match bytemuck::allocation::try_cast_vec(v) {
        Ok(f) => f,
        Err((_, v)) => v.into_iter().flatten().collect(),
    };
    let arr = Array2::from_shape_vec((n, 3), flat).unwrap_or_else(|_| Array2::zeros((0, 3)));
    PyArray2::from_owned_array(py, arr)
}

/// `(B, N, 3)` float64 output from one buffer.
pub(crate) fn batch_out(
    py: Python<'_>,
    b: usize,
    n: usize,
    flat: Vec<f64>,
) -> Bound<'_, PyArray3<f64>> {
    let arr = Array3::from_shape_vec((b, n, 3), flat).unwrap_or_else(|_| Array3::zeros((0, n, 3)));
    PyArray3::from_owned_array(py, arr)
}

/// `(F, 3)` int64 faces.
pub(crate) fn faces_out<'py>(py: Python<'py>, f: &[[u32; 3]]) -> Bound<'py, PyArray2<i64>> {
    let flat: Vec<i64> = f.iter().flatten().map(|&i| i64::from(i)).collect();
    let arr = Array2::from_shape_vec((f.len(), 3), flat).unwrap_or_else(|_| Array2::zeros((0, 3)));
    PyArray2::from_owned_array(py, arr)
}

/// A 1-D output owning `v`.
pub(crate) fn vec_out<T: numpy::Element>(py: Python<'_>, v: Vec<T>) -> Bound<'_, PyArray1<T>> {
    PyArray1::from_owned_array(py, Array1::from_vec(v))
}

/// The CSR parts of `m` as SciPy takes them: `(data, indices, indptr, (rows, cols))`, the
/// index arrays int32 when every index fits (SciPy's own choice, so it keeps them as they
/// are) and int64 otherwise.
pub(crate) type CsrParts<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    (usize, usize),
);

pub(crate) fn csr_out(py: Python<'_>, m: CsMat<f64>) -> CsrParts<'_> {
    let m = if m.is_csr() { m } else { m.to_csr() };
    let shape = (m.rows(), m.cols());
    let (indptr, indices, data) = m.into_raw_storage();
    let small = [shape.0, shape.1, data.len()]
        .iter()
        .all(|&n| i32::try_from(n).is_ok());
    let index = |v: Vec<usize>| -> Bound<'_, PyAny> {
        if small {
            vec_out(py, v.into_iter().map(|x| x as i32).collect()).into_any()
        } else {
            let v = match bytemuck::allocation::try_cast_vec::<usize, i64>(v) {
                Ok(v) => v,
                Err((_, v)) => v.into_iter().map(|x| x as i64).collect(),
            };
            vec_out(py, v).into_any()
        }
    };
    (vec_out(py, data), index(indices), index(indptr), shape)
}

/// The most elements (or bytes, for outputs) one call may declare: a shape or count that asks
/// for more is refused before anything of that size is allocated.
pub(crate) const MAX_ELEMENTS: usize = 1 << 28;

/// Refuses a declared count above [`MAX_ELEMENTS`].
pub(crate) fn bounded(name: &str, count: Option<usize>) -> PyResult<usize> {
    match count {
        Some(n) if n <= MAX_ELEMENTS => Ok(n),
        Some(n) => Err(value_error(
            name,
            format!("{n} elements exceed the limit of {MAX_ELEMENTS}"),
        )),
        None => Err(value_error(name, "the declared size overflows")),
    }
}

/// An engine error as the `MeshlamError` subclass of its kind: `MeshError` for a refused mesh,
/// `RigError` for a refused rig, `InputError` for a file, tensor or argument (see
/// [`netbridge::pipeline::Error`]).
pub(crate) fn engine(e: impl Into<netbridge::pipeline::Error>) -> PyErr {
    use netbridge::pipeline::Error;
    let e = e.into();
    let message = e.to_string();
    match e {
        Error::Mesh { .. } => MeshError::new_err(message),
        Error::Rig { .. } => RigError::new_err(message),
        Error::Io { .. } | Error::Tensor { .. } | Error::File { .. } | Error::Input(_) => {
            InputError::new_err(message)
        }
    }
}
