//! numpy arrays and scipy CSC matrices rebuilt from their pickled state.

use super::PickleError;
use crate::dtype::{fortran_to_c, DType};

/// Parses numpy's dtype name as pickled (`'f8'`, `'<i4'`, `'>f8'`, `'b1'`, `'?'`, ...) into the
/// dtype and whether the data is big-endian. `None` for object, string, structured and other
/// dtypes: a FLAME pickle only holds numbers.
///
/// ```
/// use rig::dtype::DType;
/// use rig::pickle::numeric_dtype;
/// assert_eq!(numeric_dtype("f8"), Some((DType::F64, false)));
/// assert_eq!(numeric_dtype(">i4"), Some((DType::I32, true)));
/// assert_eq!(numeric_dtype("O8"), None);
/// assert_eq!(numeric_dtype("S3"), None);
/// ```
pub fn numeric_dtype(name: &str) -> Option<(DType, bool)> {
    if name == "?" {
        return Some((DType::Bool, false));
    }
    DType::parse_descr(name).filter(|(d, _)| crate::dtype::is_numeric(*d))
}

/// A numpy array: element type, shape and little-endian bytes in C (row-major) order. Fortran
/// order and big-endian payloads are converted when the array is rebuilt.
///
/// ```
/// use rig::dtype::DType;
/// use rig::pickle::NdArray;
/// let a = NdArray::new(DType::I32, vec![2], [7i32, -1].iter().flat_map(|v| v.to_le_bytes()).collect()).unwrap();
/// assert_eq!(a.to_i64_vec().unwrap(), vec![7, -1]);
/// assert_eq!(a.to_f64_vec(), vec![7.0, -1.0]);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct NdArray {
    /// Element type.
    pub dtype: DType,
    /// Shape (empty for a 0-d array).
    pub shape: Vec<usize>,
    /// Little-endian C-order bytes, `product(shape) * dtype.size()` of them.
    pub data: Vec<u8>,
}

pub(crate) fn checked_count(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d))
}

impl NdArray {
    /// An array from C-order little-endian bytes; checks the byte count.
    pub fn new(dtype: DType, shape: Vec<usize>, data: Vec<u8>) -> Result<Self, PickleError> {
        let expected = checked_count(&shape).and_then(|n| n.checked_mul(dtype.size()));
        if expected != Some(data.len()) {
            return Err(PickleError::BadObject {
                context: "ndarray".into(),
                reason: format!(
                    "shape {shape:?} of {dtype:?} needs {} bytes, payload has {}",
                    expected.map_or("too many".to_string(), |e| e.to_string()),
                    data.len()
                ),
            });
        }
        Ok(NdArray { dtype, shape, data })
    }

    /// Builds an array from a pickled payload, byte-swapping big-endian data and transposing
    /// Fortran-order data into C order.
    pub(crate) fn from_payload(
        dtype: DType,
        shape: Vec<usize>,
        big_endian: bool,
        fortran: bool,
        mut data: Vec<u8>,
    ) -> Result<Self, PickleError> {
        let item = dtype.size();
        let expected = checked_count(&shape).and_then(|n| n.checked_mul(item));
        if expected != Some(data.len()) {
            // `new` reports the sizes.
            return NdArray::new(dtype, shape, data);
        }
        if big_endian && item > 1 {
            for c in data.chunks_exact_mut(item) {
                c.reverse();
            }
        }
        if fortran && shape.len() > 1 {
            data = fortran_to_c(&data, &shape, item);
        }
        NdArray::new(dtype, shape, data)
    }

    /// The number of elements.
    pub fn len(&self) -> usize {
        checked_count(&self.shape).unwrap_or(0)
    }

    /// Whether the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The elements as `f64` (integers above 2^53 round).
    pub fn to_f64_vec(&self) -> Vec<f64> {
        let d = &self.data;
        let f = |n: usize| d.chunks_exact(n);
        match self.dtype {
            DType::F64 => f(8)
                .map(|b| f64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
                .collect(),
            DType::F32 => f(4)
                .map(|b| f64::from(f32::from_le_bytes(b.try_into().unwrap_or([0; 4]))))
                .collect(),
            DType::F16 => f(2)
                .map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f64())
                .collect(),
            DType::BF16 => f(2)
                .map(|b| half::bf16::from_le_bytes([b[0], b[1]]).to_f64())
                .collect(),
            DType::U64 => f(8)
                .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0; 8])) as f64)
                .collect(),
            _ => self
                .to_i64_vec()
                .unwrap_or_default()
                .into_iter()
                .map(|v| v as f64)
                .collect(),
        }
    }

    /// The elements as `i64`, for integer and bool arrays; `None` for float arrays or a `u64`
    /// above `i64::MAX`.
    pub fn to_i64_vec(&self) -> Option<Vec<i64>> {
        let d = &self.data;
        let f = |n: usize| d.chunks_exact(n);
        Some(match self.dtype {
            DType::Bool => d.iter().map(|&b| i64::from(b != 0)).collect(),
            DType::U8 => d.iter().map(|&b| i64::from(b)).collect(),
            DType::I8 => d.iter().map(|&b| i64::from(b as i8)).collect(),
            DType::U16 => f(2)
                .map(|b| i64::from(u16::from_le_bytes([b[0], b[1]])))
                .collect(),
            DType::I16 => f(2)
                .map(|b| i64::from(i16::from_le_bytes([b[0], b[1]])))
                .collect(),
            DType::U32 => f(4)
                .map(|b| i64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])))
                .collect(),
            DType::I32 => f(4)
                .map(|b| i64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])))
                .collect(),
            DType::I64 => f(8)
                .map(|b| i64::from_le_bytes(b.try_into().unwrap_or([0; 8])))
                .collect(),
            DType::U64 => {
                let mut out = Vec::with_capacity(d.len() / 8);
                for b in f(8) {
                    out.push(i64::try_from(u64::from_le_bytes(b.try_into().ok()?)).ok()?);
                }
                out
            }
            DType::F16
            | DType::BF16
            | DType::F32
            | DType::F64
            | DType::Bytes(_)
            | DType::Unicode(_) => return None,
        })
    }
}

/// A scipy `csc_matrix`: column pointers, row indices and values, checked.
///
/// ```
/// use rig::pickle::SparseCsc;
/// let m = SparseCsc::new(2, 2, vec![0, 1, 2], vec![1, 0], vec![3.0, 4.0]).unwrap();
/// assert_eq!(m.to_sprs().get(1, 0), Some(&3.0));
/// assert!(SparseCsc::new(2, 2, vec![0, 1, 2], vec![5, 0], vec![3.0, 4.0]).is_err());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SparseCsc {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Column pointers, `cols + 1` of them, from 0 to `nnz`, non-decreasing.
    pub indptr: Vec<usize>,
    /// Row index of each stored value, `< rows`.
    pub indices: Vec<usize>,
    /// Stored values.
    pub data: Vec<f64>,
}

impl SparseCsc {
    /// Checks the structure and builds the matrix.
    pub fn new(
        rows: usize,
        cols: usize,
        indptr: Vec<usize>,
        indices: Vec<usize>,
        data: Vec<f64>,
    ) -> Result<Self, PickleError> {
        let bad = |reason: String| PickleError::BadObject {
            context: "csc_matrix".into(),
            reason,
        };
        if indptr.len() != cols.saturating_add(1) {
            return Err(bad(format!(
                "indptr has {} entries, expected cols + 1 = {}",
                indptr.len(),
                cols.saturating_add(1)
            )));
        }
        if indices.len() != data.len() {
            return Err(bad(format!(
                "{} indices but {} values",
                indices.len(),
                data.len()
            )));
        }
        if indptr[0] != 0 || indptr[cols] != data.len() {
            return Err(bad(format!(
                "indptr must run from 0 to nnz = {}",
                data.len()
            )));
        }
        if let Some(i) = indptr.windows(2).position(|w| w[1] < w[0]) {
            return Err(bad(format!("indptr decreases at entry {}", i + 1)));
        }
        if let Some(i) = indices.iter().position(|&r| r >= rows) {
            return Err(bad(format!(
                "index {} at entry {i} is out of range 0..{rows}",
                indices[i]
            )));
        }
        Ok(SparseCsc {
            rows,
            cols,
            indptr,
            indices,
            data,
        })
    }

    /// The matrix as an `sprs` matrix (CSC storage, duplicates summed, rows sorted).
    pub fn to_sprs(&self) -> sprs::CsMat<f64> {
        let mut tri = sprs::TriMat::new((self.rows, self.cols));
        for c in 0..self.cols {
            for k in self.indptr[c]..self.indptr[c + 1] {
                tri.add_triplet(self.indices[k], c, self.data[k]);
            }
        }
        tri.to_csc()
    }
}
