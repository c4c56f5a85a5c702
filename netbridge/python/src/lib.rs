//! The `meshlam._native` extension module: the engine's entry points on NumPy arrays. The
//! Python package `meshlam` (python/meshlam/__init__.py) wraps these functions: it turns any
//! DLPack producer into a NumPy view, checks shapes and dtypes with errors naming the argument,
//! makes inputs C-contiguous and builds SciPy sparse matrices from the CSR parts returned here.
//!
//! Conventions of every function: vertex-like inputs are `(N, 3)` C-contiguous float64 (borrowed
//! without a copy) or float32 (widened exactly, one copy); face inputs are `(F, 3)` integer
//! arrays; outputs are NumPy arrays that own the Rust buffers; the work runs with the GIL
//! released; engine errors raise a subclass of `meshlam.MeshlamError` (a `ValueError`):
//! `InputError` (a file, tensor or argument), `MeshError` (a refused mesh), `RigError` (a
//! refused rig).

mod convert;
mod mesh;
mod model;
mod raster;

use pyo3::prelude::*;

pyo3::create_exception!(
    _native,
    MeshlamError,
    pyo3::exceptions::PyValueError,
    "An input the engine refused, or an operation that could not complete; the message names \
     the offending element."
);

pyo3::create_exception!(
    _native,
    InputError,
    MeshlamError,
    "A file, tensor or argument the engine cannot use (unreadable, wrong format, shape or value)."
);

pyo3::create_exception!(
    _native,
    MeshError,
    MeshlamError,
    "A mesh the engine refused, or a mesh operation that could not complete."
);

pyo3::create_exception!(
    _native,
    RigError,
    MeshlamError,
    "A rig the engine refused, or a rig operation (posing, the refinement loop, the transfer, the \
     glTF export) that could not complete."
);

/// The extension module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MeshlamError", m.py().get_type::<MeshlamError>())?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("MeshError", m.py().get_type::<MeshError>())?;
    m.add("RigError", m.py().get_type::<RigError>())?;
    mesh::register(m)?;
    model::register(m)?;
    raster::register(m)?;
    Ok(())
}
