//! scipy's `save_npz` layout of a sparse CSR (or CSC) matrix: keys `data`, `indices`, `indptr`,
//! `shape` and `format`.

use super::npz::{read_npz, write_npz_to};
use super::{Array, Compression, TensorError, Tensors};
use sprs::CsMat;
use std::io::{Seek, Write};
use std::path::Path;

/// The archive `scipy.sparse.save_npz` writes for a CSR matrix (a CSC input is converted to CSR).
/// `format` is the byte string `b"csr"` (`'|S3'`), as scipy stores it; `shape` is int64, indices
/// and indptr int32 when they fit (as scipy does), int64 otherwise.
///
/// ```
/// use netbridge::tensor::{csr_to_npz, npz_to_csr};
/// let m = sprs::CsMat::new((2, 3), vec![0, 1, 3], vec![2, 0, 1], vec![1.0, 2.0, 3.0]);
/// let z = csr_to_npz(&m, "m.npz");
/// assert_eq!(z.require("format").unwrap().to_strings().unwrap(), vec!["csr"]);
/// assert_eq!(npz_to_csr(&z).unwrap(), m);
/// ```
pub fn csr_to_npz(m: &CsMat<f64>, name: &str) -> Tensors {
    let csr = if m.is_csr() {
        m.clone()
    } else {
        m.to_other_storage()
    };
    let indptr: Vec<usize> = csr.indptr().raw_storage().to_vec();
    let indices: Vec<usize> = csr.indices().to_vec();
    let small =
        indptr.last().copied().unwrap_or(0) <= i32::MAX as usize && csr.cols() <= i32::MAX as usize;
    let as_array = |v: &[usize]| -> Array {
        if small {
            Array::from_vec(&[v.len()], v.iter().map(|&x| x as i32).collect())
        } else {
            Array::from_vec(&[v.len()], v.iter().map(|&x| x as i64).collect())
        }
        .unwrap_or_else(|_| Array::scalar(0i64))
    };
    let mut z = Tensors::new(name);
    z.insert("indices", as_array(&indices));
    z.insert("indptr", as_array(&indptr));
    z.insert("format", Array::bytes_scalar(b"csr"));
    z.insert(
        "shape",
        Array::from_vec(&[2], vec![csr.rows() as i64, csr.cols() as i64])
            .unwrap_or_else(|_| Array::scalar(0i64)),
    );
    let data = csr.data().to_vec();
    z.insert(
        "data",
        Array::from_vec(&[data.len()], data).unwrap_or_else(|_| Array::scalar(0f64)),
    );
    z
}

/// Writes a sparse matrix as scipy's `save_npz` does (deflated, like its default
/// `compressed=True`) to a seekable stream.
pub fn write_csr_npz_to<W: Write + Seek>(
    w: W,
    m: &CsMat<f64>,
    name: &str,
) -> Result<(), TensorError> {
    write_npz_to(w, &csr_to_npz(m, name), Compression::Deflated)
}

/// Writes a sparse matrix to a file that `scipy.sparse.load_npz` reads.
///
/// ```no_run
/// let m = sprs::CsMat::new((1, 2), vec![0, 1], vec![1], vec![0.5]);
/// netbridge::tensor::write_csr_npz("m.npz", &m).unwrap();
/// ```
pub fn write_csr_npz(path: impl AsRef<Path>, m: &CsMat<f64>) -> Result<(), TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|e| TensorError::io(&name, e))?;
    write_csr_npz_to(std::io::BufWriter::new(f), m, &name)
}

/// Reads a file written by `scipy.sparse.save_npz` (format `csr` or `csc`; the result keeps
/// that storage).
pub fn read_csr_npz(path: impl AsRef<Path>) -> Result<CsMat<f64>, TensorError> {
    npz_to_csr(&read_npz(path)?)
}

/// The sparse matrix held by a `save_npz` archive, with every index checked (indptr
/// non-decreasing from 0 to nnz, indices in range; unsorted rows are sorted, duplicate entries
/// refused).
pub fn npz_to_csr(z: &Tensors) -> Result<CsMat<f64>, TensorError> {
    let get = |k: &str| z.require(k);
    let fmt_arr = get("format")?;
    let fmt = fmt_arr
        .to_strings()
        .map_err(|e| e.renamed(&z.entry_name("format")))?;
    let fmt = fmt.first().map(String::as_str).unwrap_or("");
    let csr = match fmt {
        "csr" => true,
        "csc" => false,
        other => {
            return Err(TensorError::WrongType {
                name: z.entry_name("format"),
                expected: "\"csr\" or \"csc\"".into(),
                found: format!("{other:?}"),
            });
        }
    };
    let shape = get("shape")?
        .to_index_vec()
        .map_err(|e| e.renamed(&z.entry_name("shape")))?;
    if shape.len() != 2 {
        return Err(TensorError::WrongType {
            name: z.entry_name("shape"),
            expected: "2 values".into(),
            found: format!("{} values", shape.len()),
        });
    }
    let (rows, cols) = (shape[0], shape[1]);
    let indptr = get("indptr")?
        .to_index_vec()
        .map_err(|e| e.renamed(&z.entry_name("indptr")))?;
    let indices = get("indices")?
        .to_index_vec()
        .map_err(|e| e.renamed(&z.entry_name("indices")))?;
    let data = get("data")?
        .to_f64_vec()
        .map_err(|e| e.renamed(&z.entry_name("data")))?;
    let (outer, inner) = if csr { (rows, cols) } else { (cols, rows) };
    if indptr.len() != outer.saturating_add(1) {
        return Err(TensorError::WrongType {
            name: z.entry_name("indptr"),
            expected: format!("{} entries", outer.saturating_add(1)),
            found: format!("{} entries", indptr.len()),
        });
    }
    if indices.len() != data.len() {
        return Err(TensorError::WrongType {
            name: z.entry_name("indices"),
            expected: format!("{} entries (as many as data)", data.len()),
            found: format!("{} entries", indices.len()),
        });
    }
    if indptr[0] != 0 || indptr[outer] != data.len() {
        return Err(TensorError::BadValue {
            name: z.entry_name("indptr"),
            index: if indptr[0] != 0 { 0 } else { outer },
            reason: format!("must run from 0 to nnz = {}", data.len()),
        });
    }
    for (i, w) in indptr.windows(2).enumerate() {
        if w[1] < w[0] {
            return Err(TensorError::BadValue {
                name: z.entry_name("indptr"),
                index: i + 1,
                reason: "decreases".into(),
            });
        }
    }
    if let Some((i, &v)) = indices.iter().enumerate().find(|&(_, &v)| v >= inner) {
        return Err(TensorError::BadValue {
            name: z.entry_name("indices"),
            index: i,
            reason: format!("{v} is out of range 0..{inner}"),
        });
    }
    let build = if csr {
        CsMat::new_from_unsorted
    } else {
        CsMat::new_from_unsorted_csc
    };
    build((rows, cols), indptr, indices, data).map_err(|(_, _, _, e)| TensorError::Format {
        name: z.name().to_string(),
        reason: format!("invalid sparse structure: {e}"),
    })
}
