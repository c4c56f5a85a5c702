//! numpy element types (dtypes) and the byte-order helpers shared by the FLAME pickle reader
//! here and the `.npy` / `.npz` reader in netbridge, so both read numpy data the same way.

/// A numpy element type, as numpy names it (`'<f8'` is [`DType::F64`]).
///
/// ```
/// use rig::dtype::DType;
/// assert_eq!(DType::F64.descr(), "<f8");
/// assert_eq!(DType::Unicode(3).size(), 12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DType {
    /// numpy `bool` (`'|b1'`), one byte, 0 or 1.
    Bool,
    /// `'|u1'`.
    U8,
    /// `'|i1'`.
    I8,
    /// `'<u2'`.
    U16,
    /// `'<i2'`.
    I16,
    /// `'<u4'`.
    U32,
    /// `'<i4'`.
    I32,
    /// `'<u8'`.
    U64,
    /// `'<i8'`.
    I64,
    /// `'<f2'`: IEEE half precision.
    F16,
    /// bfloat16 (8 exponent bits, 7 mantissa bits), as safetensors and PyTorch store it. numpy
    /// has no descriptor for it: `.npy` files cannot hold it.
    BF16,
    /// `'<f4'`.
    F32,
    /// `'<f8'`.
    F64,
    /// Fixed-length byte strings of `n` bytes (`'|Sn'`), zero padded.
    Bytes(usize),
    /// Fixed-length unicode strings of `n` code points (`'<Un'`), UTF-32, zero padded.
    Unicode(usize),
}

impl DType {
    /// Bytes per element.
    pub fn size(self) -> usize {
        match self {
            DType::Bool | DType::U8 | DType::I8 => 1,
            DType::U16 | DType::I16 | DType::F16 | DType::BF16 => 2,
            DType::U32 | DType::I32 | DType::F32 => 4,
            DType::U64 | DType::I64 | DType::F64 => 8,
            DType::Bytes(n) => n,
            DType::Unicode(n) => n.saturating_mul(4),
        }
    }

    /// The numpy descriptor string written in `.npy` headers (always little-endian); for
    /// [`DType::BF16`], which numpy lacks, the name `bfloat16`.
    pub fn descr(self) -> String {
        match self {
            DType::Bool => "|b1".into(),
            DType::U8 => "|u1".into(),
            DType::I8 => "|i1".into(),
            DType::U16 => "<u2".into(),
            DType::I16 => "<i2".into(),
            DType::U32 => "<u4".into(),
            DType::I32 => "<i4".into(),
            DType::U64 => "<u8".into(),
            DType::I64 => "<i8".into(),
            DType::F16 => "<f2".into(),
            DType::BF16 => "bfloat16".into(),
            DType::F32 => "<f4".into(),
            DType::F64 => "<f8".into(),
            DType::Bytes(n) => format!("|S{n}"),
            DType::Unicode(n) => format!("<U{n}"),
        }
    }

    /// Parses a numpy descriptor (`'<f8'`, `'>i4'`, `'|b1'`, `'<U3'`, ...). Returns the dtype and
    /// whether the data is big-endian, or `None` for anything unsupported.
    ///
    /// ```
    /// use rig::dtype::DType;
    /// assert_eq!(DType::parse_descr(">f8"), Some((DType::F64, true)));
    /// assert_eq!(DType::parse_descr("<U3"), Some((DType::Unicode(3), false)));
    /// assert_eq!(DType::parse_descr("O"), None);
    /// ```
    pub fn parse_descr(descr: &str) -> Option<(DType, bool)> {
        let (order, rest) = match descr.chars().next()? {
            c @ ('<' | '>' | '|' | '=') => (c, &descr[1..]),
            _ => ('|', descr),
        };
        let big = order == '>';
        let kind = rest.chars().next()?;
        let num = &rest[kind.len_utf8()..];
        if num.is_empty() || !num.bytes().all(|b| b.is_ascii_digit()) || num.len() > 12 {
            return None;
        }
        let n: usize = num.parse().ok()?;
        let dt = match (kind, n) {
            ('b', 1) => DType::Bool,
            ('u', 1) => DType::U8,
            ('i', 1) => DType::I8,
            ('u', 2) => DType::U16,
            ('i', 2) => DType::I16,
            ('u', 4) => DType::U32,
            ('i', 4) => DType::I32,
            ('u', 8) => DType::U64,
            ('i', 8) => DType::I64,
            ('f', 2) => DType::F16,
            ('f', 4) => DType::F32,
            ('f', 8) => DType::F64,
            ('S', n) => DType::Bytes(n),
            ('U', n) => DType::Unicode(n),
            _ => return None,
        };
        Some((dt, big))
    }

    /// The size of the unit that a big-endian file swaps (4 for unicode code points).
    pub fn swap_unit(self) -> usize {
        match self {
            DType::Bytes(_) => 1,
            DType::Unicode(_) => 4,
            other => other.size(),
        }
    }

    /// Whether this is a floating-point type.
    pub fn is_float(self) -> bool {
        matches!(self, DType::F16 | DType::BF16 | DType::F32 | DType::F64)
    }

    /// Whether this is an integer or bool type.
    pub fn is_integer(self) -> bool {
        matches!(
            self,
            DType::Bool
                | DType::U8
                | DType::I8
                | DType::U16
                | DType::I16
                | DType::U32
                | DType::I32
                | DType::U64
                | DType::I64
        )
    }
}

impl std::fmt::Display for DType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.descr())
    }
}

/// Whether this dtype is a number or bool (not a string type).
pub fn is_numeric(dtype: DType) -> bool {
    !matches!(dtype, DType::Bytes(_) | DType::Unicode(_))
}

/// Reorders Fortran-order (column-major) bytes into C order (last axis fastest). `item` is the
/// element size in bytes; `data.len()` must be `product(shape) * item`.
///
/// ```
/// // A 2 x 3 array of bytes 0..6 stored column-major: columns (0,1) (2,3) (4,5).
/// let c = rig::dtype::fortran_to_c(&[0, 1, 2, 3, 4, 5], &[2, 3], 1);
/// assert_eq!(c, vec![0, 2, 4, 1, 3, 5]);
/// ```
pub fn fortran_to_c(data: &[u8], shape: &[usize], item: usize) -> Vec<u8> {
    let mut out = vec![0u8; data.len()];
    if item == 0 {
        return out;
    }
    let n = data.len() / item;
    // Strides of the Fortran layout, in elements.
    let mut fstride = vec![1usize; shape.len()];
    for k in 1..shape.len() {
        fstride[k] = fstride[k - 1] * shape[k - 1];
    }
    let mut idx = vec![0usize; shape.len()];
    for c in 0..n {
        let src: usize = idx.iter().zip(&fstride).map(|(i, s)| i * s).sum();
        out[c * item..(c + 1) * item].copy_from_slice(&data[src * item..(src + 1) * item]);
        // Increment the C-order multi-index (last axis fastest).
        for k in (0..shape.len()).rev() {
            idx[k] += 1;
            if idx[k] < shape[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}
