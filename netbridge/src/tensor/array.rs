//! The [`Array`] type: dtype, shape, little-endian C-order bytes.

use super::bytes::Bytes;
use super::TensorError;
use std::borrow::Cow;

pub use half::{bf16, f16};
pub use rig::dtype::DType;

/// A Rust type that is stored as one numpy dtype, converted to and from little-endian bytes.
pub trait Element: Copy {
    /// The dtype this type is stored as.
    const DTYPE: DType;
    /// Writes the little-endian bytes of `self` into exactly `DTYPE.size()` bytes.
    fn put(self, out: &mut [u8]);
    /// Reads one element from exactly `DTYPE.size()` bytes.
    fn get(bytes: &[u8]) -> Self;
}

macro_rules! element {
    ($t:ty, $d:expr) => {
        impl Element for $t {
            const DTYPE: DType = $d;
            fn put(self, out: &mut [u8]) {
                out.copy_from_slice(&self.to_le_bytes());
            }
            fn get(bytes: &[u8]) -> Self {
                let mut b = [0u8; std::mem::size_of::<$t>()];
                b.copy_from_slice(bytes);
                <$t>::from_le_bytes(b)
            }
        }
    };
}
element!(u8, DType::U8);
element!(i8, DType::I8);
element!(u16, DType::U16);
element!(i16, DType::I16);
element!(u32, DType::U32);
element!(i32, DType::I32);
element!(u64, DType::U64);
element!(i64, DType::I64);
element!(f16, DType::F16);
element!(bf16, DType::BF16);
element!(f32, DType::F32);
element!(f64, DType::F64);

impl Element for bool {
    const DTYPE: DType = DType::Bool;
    fn put(self, out: &mut [u8]) {
        out[0] = u8::from(self);
    }
    fn get(bytes: &[u8]) -> Self {
        bytes[0] != 0
    }
}

/// An n-dimensional array: dtype, shape and the little-endian bytes of its elements in C order.
///
/// ```
/// use netbridge::tensor::{Array, DType};
/// let a = Array::from_vec(&[2, 3], vec![0i32, 1, 2, 3, 4, 5]).unwrap();
/// assert_eq!(a.dtype(), DType::I32);
/// assert_eq!(a.shape(), &[2, 3]);
/// assert_eq!(a.to_f64_vec().unwrap()[5], 5.0);
/// assert!(Array::from_vec(&[2, 2], vec![1.0f64]).is_err());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    dtype: DType,
    shape: Vec<usize>,
    data: Bytes,
}

/// The number of elements of `shape`, or `None` on overflow.
pub(crate) fn checked_len(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d))
}

impl Array {
    /// An array from raw little-endian C-order bytes; fails unless `data` has exactly
    /// `product(shape) * dtype.size()` bytes.
    pub fn from_bytes(dtype: DType, shape: &[usize], data: Vec<u8>) -> Result<Self, TensorError> {
        Self::from_storage(dtype, shape, Bytes::copy_from(&data))
    }

    /// An array over already aligned (possibly shared) bytes; checks the length as
    /// [`Array::from_bytes`] does.
    pub(crate) fn from_storage(
        dtype: DType,
        shape: &[usize],
        data: Bytes,
    ) -> Result<Self, TensorError> {
        let data_len = data.as_slice().len();
        let expected = checked_len(shape)
            .and_then(|n| n.checked_mul(dtype.size()))
            .ok_or_else(|| TensorError::format("array", format!("shape {shape:?} overflows")))?;
        if expected != data_len {
            return Err(TensorError::SizeMismatch {
                name: "array".into(),
                expected: expected as u64,
                actual: data_len as u64,
            });
        }
        Ok(Array {
            dtype,
            shape: shape.to_vec(),
            data,
        })
    }

    /// An array from typed values in C order; fails unless `values.len() == product(shape)`.
    pub fn from_vec<T: Element>(shape: &[usize], values: Vec<T>) -> Result<Self, TensorError> {
        let n = checked_len(shape)
            .ok_or_else(|| TensorError::format("array", format!("shape {shape:?} overflows")))?;
        if n != values.len() {
            return Err(TensorError::SizeMismatch {
                name: "array".into(),
                expected: (n as u64).saturating_mul(T::DTYPE.size() as u64),
                actual: (values.len() as u64).saturating_mul(T::DTYPE.size() as u64),
            });
        }
        let size = T::DTYPE.size();
        let mut data = Bytes::zeroed(n * size);
        for (v, dst) in values
            .into_iter()
            .zip(data.as_mut_slice().chunks_exact_mut(size))
        {
            v.put(dst);
        }
        Ok(Array {
            dtype: T::DTYPE,
            shape: shape.to_vec(),
            data,
        })
    }

    /// A 0-d array holding one value.
    ///
    /// ```
    /// use netbridge::tensor::Array;
    /// assert_eq!(Array::scalar(2.5f64).shape(), &[] as &[usize]);
    /// ```
    pub fn scalar<T: Element>(value: T) -> Self {
        let mut data = Bytes::zeroed(T::DTYPE.size());
        value.put(data.as_mut_slice());
        Array {
            dtype: T::DTYPE,
            shape: Vec::new(),
            data,
        }
    }

    /// A 0-d unicode string array (numpy `'<Un'`), as `np.array("csr")` makes.
    ///
    /// ```
    /// use netbridge::tensor::{Array, DType};
    /// let s = Array::unicode_scalar("csr");
    /// assert_eq!(s.dtype(), DType::Unicode(3));
    /// assert_eq!(s.to_strings().unwrap(), vec!["csr".to_string()]);
    /// ```
    pub fn unicode_scalar(s: &str) -> Self {
        let n = s.chars().count();
        let mut data = Vec::with_capacity(4 * n);
        for c in s.chars() {
            data.extend_from_slice(&(c as u32).to_le_bytes());
        }
        Array {
            dtype: DType::Unicode(n),
            shape: Vec::new(),
            data: Bytes::copy_from(&data),
        }
    }

    /// A 0-d byte string array (numpy `'|Sn'`), as `np.array(b"csr")` makes.
    pub fn bytes_scalar(s: &[u8]) -> Self {
        Array {
            dtype: DType::Bytes(s.len()),
            shape: Vec::new(),
            data: Bytes::copy_from(s),
        }
    }

    /// The element type.
    pub fn dtype(&self) -> DType {
        self.dtype
    }

    /// The shape (empty for a 0-d array).
    pub fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// The number of elements.
    pub fn len(&self) -> usize {
        checked_len(&self.shape).unwrap_or(0)
    }

    /// Whether the array has no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The raw little-endian C-order bytes.
    pub fn bytes(&self) -> &[u8] {
        self.data.as_slice()
    }

    /// The elements as a `T` slice, borrowed from the array's bytes without copying when the
    /// host is little-endian (the bytes are stored aligned); the dtype must be exactly `T`'s.
    ///
    /// ```
    /// use netbridge::tensor::Array;
    /// use std::borrow::Cow;
    /// let a = Array::from_vec(&[3], vec![1.0f32, 2.0, 3.0]).unwrap();
    /// let v = a.as_slice::<f32>().unwrap();
    /// assert!(matches!(v, Cow::Borrowed(_)));
    /// assert_eq!(&v[..], &[1.0, 2.0, 3.0]);
    /// assert!(a.as_slice::<f64>().is_err());
    /// ```
    pub fn as_slice<T: Element + bytemuck::Pod>(&self) -> Result<Cow<'_, [T]>, TensorError> {
        if self.dtype != T::DTYPE {
            return Err(self.wrong(T::DTYPE.descr()));
        }
        if cfg!(target_endian = "little")
            && let Ok(v) = bytemuck::try_cast_slice::<u8, T>(self.bytes())
        {
            return Ok(Cow::Borrowed(v));
        }
        self.to_vec::<T>().map(Cow::Owned)
    }

    /// The same data under a new shape with the same number of elements.
    ///
    /// ```
    /// use netbridge::tensor::Array;
    /// let a = Array::from_vec(&[6], vec![0u8; 6]).unwrap().reshape(&[2, 3]).unwrap();
    /// assert_eq!(a.shape(), &[2, 3]);
    /// ```
    pub fn reshape(mut self, shape: &[usize]) -> Result<Self, TensorError> {
        if checked_len(shape) != Some(self.len()) {
            return Err(TensorError::WrongType {
                name: "array".into(),
                expected: format!("{} elements", self.len()),
                found: format!("shape {shape:?}"),
            });
        }
        self.shape = shape.to_vec();
        Ok(self)
    }

    /// The elements as `T`; the dtype must be exactly `T`'s.
    pub fn to_vec<T: Element>(&self) -> Result<Vec<T>, TensorError> {
        if self.dtype != T::DTYPE {
            return Err(self.wrong(T::DTYPE.descr()));
        }
        let s = self.dtype.size();
        Ok(self.bytes().chunks_exact(s).map(T::get).collect())
    }

    fn wrong(&self, expected: impl Into<String>) -> TensorError {
        TensorError::WrongType {
            name: "array".into(),
            expected: expected.into(),
            found: self.dtype.descr(),
        }
    }

    /// The elements converted to `f64` from any numeric dtype (exact for every float dtype;
    /// integers above 2^53 round).
    pub fn to_f64_vec(&self) -> Result<Vec<f64>, TensorError> {
        let d = self.bytes();
        Ok(match self.dtype {
            DType::F64 => d.chunks_exact(8).map(f64::get).collect(),
            DType::F32 => d.chunks_exact(4).map(|b| f64::from(f32::get(b))).collect(),
            DType::F16 => d.chunks_exact(2).map(|b| f16::get(b).to_f64()).collect(),
            DType::BF16 => d.chunks_exact(2).map(|b| bf16::get(b).to_f64()).collect(),
            dt if dt.is_integer() => {
                if matches!(dt, DType::U64) {
                    d.chunks_exact(8).map(|b| u64::get(b) as f64).collect()
                } else {
                    self.to_i64_vec()?.into_iter().map(|v| v as f64).collect()
                }
            }
            _ => return Err(self.wrong("a numeric dtype")),
        })
    }

    /// The elements converted to `f32` from any numeric dtype (exact from `f16` and `bf16`,
    /// rounded to nearest otherwise).
    pub fn to_f32_vec(&self) -> Result<Vec<f32>, TensorError> {
        let d = self.bytes();
        match self.dtype {
            DType::F32 => return self.to_vec::<f32>(),
            DType::F16 => return Ok(d.chunks_exact(2).map(|b| f16::get(b).to_f32()).collect()),
            DType::BF16 => return Ok(d.chunks_exact(2).map(|b| bf16::get(b).to_f32()).collect()),
            _ => {}
        }
        Ok(self.to_f64_vec()?.into_iter().map(|v| v as f32).collect())
    }

    /// The elements converted to `i64` from any integer or bool dtype (a `u64` above `i64::MAX`
    /// is an error naming the element).
    pub fn to_i64_vec(&self) -> Result<Vec<i64>, TensorError> {
        let d = self.bytes();
        Ok(match self.dtype {
            DType::Bool => d.iter().map(|&b| i64::from(b != 0)).collect(),
            DType::U8 => d.iter().map(|&b| i64::from(b)).collect(),
            DType::I8 => d.iter().map(|&b| i64::from(b as i8)).collect(),
            DType::U16 => d.chunks_exact(2).map(|b| i64::from(u16::get(b))).collect(),
            DType::I16 => d.chunks_exact(2).map(|b| i64::from(i16::get(b))).collect(),
            DType::U32 => d.chunks_exact(4).map(|b| i64::from(u32::get(b))).collect(),
            DType::I32 => d.chunks_exact(4).map(|b| i64::from(i32::get(b))).collect(),
            DType::I64 => d.chunks_exact(8).map(i64::get).collect(),
            DType::U64 => {
                let mut out = Vec::with_capacity(d.len() / 8);
                for (i, b) in d.chunks_exact(8).enumerate() {
                    let v = u64::get(b);
                    out.push(i64::try_from(v).map_err(|_| TensorError::BadValue {
                        name: "array".into(),
                        index: i,
                        reason: format!("{v} does not fit in i64"),
                    })?);
                }
                out
            }
            _ => return Err(self.wrong("an integer dtype")),
        })
    }

    /// The elements as indices (`usize`) from any integer dtype; a negative value is an error
    /// naming the element.
    pub fn to_index_vec(&self) -> Result<Vec<usize>, TensorError> {
        let v = self.to_i64_vec()?;
        let mut out = Vec::with_capacity(v.len());
        for (i, x) in v.into_iter().enumerate() {
            out.push(usize::try_from(x).map_err(|_| TensorError::BadValue {
                name: "array".into(),
                index: i,
                reason: format!("{x} is not a valid index"),
            })?);
        }
        Ok(out)
    }

    /// The elements of a byte-string (`'|Sn'`, read as latin1) or unicode (`'<Un'`) array,
    /// trailing NULs removed. Zero-length strings (`'|S0'`) hold no bytes, so their count is
    /// bounded (`MAX_EMPTY_STRINGS`) instead of trusted.
    pub fn to_strings(&self) -> Result<Vec<String>, TensorError> {
        const MAX_EMPTY_STRINGS: usize = 1 << 20;
        if self.dtype.size() == 0 && self.len() > MAX_EMPTY_STRINGS {
            return Err(TensorError::BadValue {
                name: "array".into(),
                index: MAX_EMPTY_STRINGS,
                reason: format!(
                    "{} zero-length strings declared (at most {MAX_EMPTY_STRINGS} are read)",
                    self.len()
                ),
            });
        }
        match self.dtype {
            DType::Bytes(n) => {
                if n == 0 {
                    return Ok(vec![String::new(); self.len()]);
                }
                Ok(self
                    .bytes()
                    .chunks_exact(n)
                    .map(|c| {
                        let end = c.iter().rposition(|&b| b != 0).map_or(0, |p| p + 1);
                        c[..end].iter().map(|&b| char::from(b)).collect()
                    })
                    .collect())
            }
            DType::Unicode(n) => {
                if n == 0 {
                    return Ok(vec![String::new(); self.len()]);
                }
                let mut out = Vec::with_capacity(self.len());
                for (i, c) in self.bytes().chunks_exact(4 * n).enumerate() {
                    let mut s = String::new();
                    for cp in c.chunks_exact(4).map(u32::get) {
                        if cp == 0 {
                            break;
                        }
                        s.push(char::from_u32(cp).ok_or_else(|| TensorError::BadValue {
                            name: "array".into(),
                            index: i,
                            reason: format!("invalid code point {cp:#x}"),
                        })?);
                    }
                    out.push(s);
                }
                Ok(out)
            }
            _ => Err(self.wrong("a string dtype")),
        }
    }

    /// Checks that the shape is `expected`, where `None` entries match any length.
    ///
    /// ```
    /// use netbridge::tensor::Array;
    /// let a = Array::from_vec(&[4, 3], vec![0.0f64; 12]).unwrap();
    /// assert!(a.expect_shape(&[None, Some(3)]).is_ok());
    /// assert!(a.expect_shape(&[Some(3)]).is_err());
    /// ```
    pub fn expect_shape(&self, expected: &[Option<usize>]) -> Result<(), TensorError> {
        let ok = expected.len() == self.shape.len()
            && expected
                .iter()
                .zip(&self.shape)
                .all(|(e, &s)| e.is_none_or(|e| e == s));
        if ok {
            Ok(())
        } else {
            let exp: Vec<String> = expected
                .iter()
                .map(|e| e.map_or("_".to_string(), |v| v.to_string()))
                .collect();
            Err(TensorError::WrongType {
                name: "array".into(),
                expected: format!("shape ({})", exp.join(", ")),
                found: format!("shape {:?}", self.shape),
            })
        }
    }
}
