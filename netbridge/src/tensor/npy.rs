//! The `.npy` format, versions 1.0, 2.0 and 3.0.

use super::array::{checked_len, Array, DType};
use super::bytes::{read_aligned, Bytes};
use super::TensorError;
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// Headers longer than this are refused (numpy itself refuses more than 10000 bytes by default).
const MAX_HEADER: usize = 1 << 16;
/// Arrays with more dimensions than this are refused (numpy's own limit is 64).
const MAX_DIMS: usize = 64;

/// Reads a `.npy` file. The file is read once into an aligned buffer that the array keeps, so
/// [`Array::as_slice`] borrows the data without another copy (little-endian C-order files; others
/// are converted).
///
/// ```no_run
/// let a = netbridge::tensor::read_npy("posed.npy").unwrap();
/// println!("{:?}", a.shape());
/// ```
pub fn read_npy(path: impl AsRef<Path>) -> Result<Array, TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let (words, len) = read_aligned(path, &name)?;
    let bytes = &bytemuck::cast_slice::<u64, u8>(&words)[..len];
    let mut r = bytes;
    let h = read_header(&mut r, &name)?;
    let offset = len - r.len();
    if h.big || (h.fortran && h.shape.len() > 1) {
        return read_data(r, h, &name);
    }
    // Bytes after the data are ignored, as numpy and `read_npy_from` ignore them.
    if r.len() < h.expected {
        return Err(TensorError::SizeMismatch {
            name,
            expected: h.expected as u64,
            actual: r.len() as u64,
        });
    }
    Array::from_storage(h.dtype, &h.shape, Bytes::shared(&words, offset, h.expected))
        .map_err(|e| e.renamed(&name))
}

/// Reads a `.npy` file from memory; `name` is used in errors.
pub fn read_npy_bytes(bytes: &[u8], name: &str) -> Result<Array, TensorError> {
    read_npy_from(bytes, name)
}

/// Reads a `.npy` stream; `name` is used in errors. Data is read incrementally, so a header
/// declaring a huge array on a short stream fails with [`TensorError::SizeMismatch`] without
/// allocating the declared size.
pub fn read_npy_from<R: Read>(mut r: R, name: &str) -> Result<Array, TensorError> {
    let h = read_header(&mut r, name)?;
    read_data(r, h, name)
}

/// A parsed header: what the data must be.
struct DataLayout {
    dtype: DType,
    big: bool,
    fortran: bool,
    shape: Vec<usize>,
    /// Data bytes the header declares.
    expected: usize,
}

fn read_header<R: Read>(r: &mut R, name: &str) -> Result<DataLayout, TensorError> {
    let mut pre = [0u8; 8];
    read_exact(r, &mut pre, name, "the magic string")?;
    if &pre[..6] != MAGIC {
        return Err(TensorError::format(
            name,
            "not a .npy file (bad magic string)",
        ));
    }
    let (major, minor) = (pre[6], pre[7]);
    let header_len = match major {
        1 => {
            let mut b = [0u8; 2];
            read_exact(r, &mut b, name, "the header length")?;
            usize::from(u16::from_le_bytes(b))
        }
        2 | 3 => {
            let mut b = [0u8; 4];
            read_exact(r, &mut b, name, "the header length")?;
            u32::from_le_bytes(b) as usize
        }
        _ => {
            return Err(TensorError::format(
                name,
                format!("unsupported .npy format version {major}.{minor}"),
            ));
        }
    };
    if header_len > MAX_HEADER {
        return Err(TensorError::format(
            name,
            format!("header of {header_len} bytes exceeds the limit of {MAX_HEADER}"),
        ));
    }
    let mut hb = vec![0u8; header_len];
    read_exact(r, &mut hb, name, "the header")?;
    let header = if major == 3 {
        String::from_utf8(hb).map_err(|_| TensorError::format(name, "header is not UTF-8"))?
    } else {
        if !hb.is_ascii() {
            return Err(TensorError::format(name, "header is not ASCII"));
        }
        hb.into_iter().map(char::from).collect()
    };
    let h = parse_header(&header).map_err(|reason| TensorError::format(name, reason))?;
    let (dtype, big) =
        DType::parse_descr(&h.descr).ok_or_else(|| TensorError::UnsupportedDtype {
            name: name.to_string(),
            descr: h.descr.clone(),
        })?;
    let expected = checked_len(&h.shape)
        .and_then(|n| n.checked_mul(dtype.size()))
        .ok_or_else(|| TensorError::format(name, format!("shape {:?} overflows", h.shape)))?;
    Ok(DataLayout {
        dtype,
        big,
        fortran: h.fortran,
        shape: h.shape,
        expected,
    })
}

fn read_data<R: Read>(r: R, h: DataLayout, name: &str) -> Result<Array, TensorError> {
    let mut data = Vec::new();
    r.take(h.expected as u64)
        .read_to_end(&mut data)
        .map_err(|e| TensorError::io(name, e))?;
    if data.len() != h.expected {
        return Err(TensorError::SizeMismatch {
            name: name.to_string(),
            expected: h.expected as u64,
            actual: data.len() as u64,
        });
    }
    if h.big {
        let u = h.dtype.swap_unit();
        if u > 1 {
            for c in data.chunks_exact_mut(u) {
                c.reverse();
            }
        }
    }
    if h.fortran && h.shape.len() > 1 {
        data = rig::dtype::fortran_to_c(&data, &h.shape, h.dtype.size());
    }
    Array::from_bytes(h.dtype, &h.shape, data).map_err(|e| e.renamed(name))
}

fn read_exact<R: Read>(
    r: &mut R,
    buf: &mut [u8],
    name: &str,
    what: &str,
) -> Result<(), TensorError> {
    r.read_exact(buf).map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            TensorError::format(name, format!("file ends inside {what}"))
        } else {
            TensorError::io(name, e)
        }
    })
}

struct Header {
    descr: String,
    fortran: bool,
    shape: Vec<usize>,
}

/// Parses the Python dict literal of a `.npy` header.
fn parse_header(s: &str) -> Result<Header, String> {
    let mut p = Lexer {
        s: s.as_bytes(),
        i: 0,
    };
    p.expect(b'{')?;
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    loop {
        p.ws();
        if p.eat(b'}') {
            break;
        }
        let key = p.string()?;
        p.ws();
        p.expect(b':')?;
        p.ws();
        match key.as_str() {
            "descr" if p.s.get(p.i) == Some(&b'[') => {
                return Err(
                    "structured dtypes (records with named fields) are not supported: \
                     save each field as its own array"
                        .into(),
                );
            }
            "descr" => descr = Some(p.string()?),
            "fortran_order" => fortran = Some(p.boolean()?),
            "shape" => shape = Some(p.tuple()?),
            other => return Err(format!("unexpected header key {other:?}")),
        }
        p.ws();
        if !p.eat(b',') {
            p.ws();
            p.expect(b'}')?;
            break;
        }
    }
    Ok(Header {
        descr: descr.ok_or("header has no 'descr'")?,
        fortran: fortran.ok_or("header has no 'fortran_order'")?,
        shape: shape.ok_or("header has no 'shape'")?,
    })
}

struct Lexer<'a> {
    s: &'a [u8],
    i: usize,
}

impl Lexer<'_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn expect(&mut self, c: u8) -> Result<(), String> {
        self.ws();
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!(
                "malformed header: expected {:?} at byte {}",
                char::from(c),
                self.i
            ))
        }
    }
    fn string(&mut self) -> Result<String, String> {
        let q = match self.s.get(self.i) {
            Some(&q @ (b'\'' | b'"')) => q,
            _ => {
                return Err(format!(
                    "malformed header: expected a string at byte {}",
                    self.i
                ));
            }
        };
        self.i += 1;
        let start = self.i;
        while self.i < self.s.len() && self.s[self.i] != q {
            if self.s[self.i] == b'\\' {
                return Err("malformed header: escapes in strings are not supported".into());
            }
            self.i += 1;
        }
        if self.i >= self.s.len() {
            return Err("malformed header: unterminated string".into());
        }
        let out = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
        self.i += 1;
        Ok(out)
    }
    fn boolean(&mut self) -> Result<bool, String> {
        let rest = &self.s[self.i..];
        if rest.starts_with(b"True") {
            self.i += 4;
            Ok(true)
        } else if rest.starts_with(b"False") {
            self.i += 5;
            Ok(false)
        } else {
            Err("malformed header: fortran_order is not True or False".into())
        }
    }
    fn tuple(&mut self) -> Result<Vec<usize>, String> {
        self.expect(b'(')?;
        let mut out = Vec::new();
        loop {
            self.ws();
            if self.eat(b')') {
                break;
            }
            let start = self.i;
            while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                self.i += 1;
            }
            if start == self.i {
                return Err(format!(
                    "malformed header: expected a dimension at byte {}",
                    self.i
                ));
            }
            let txt = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            let v: usize = txt
                .parse()
                .map_err(|_| format!("dimension {txt} is too large"))?;
            out.push(v);
            if out.len() > MAX_DIMS {
                return Err(format!("more than {MAX_DIMS} dimensions"));
            }
            // Python 2 wrote long dimensions as `3L`.
            self.eat(b'L');
            self.ws();
            if !self.eat(b',') {
                self.expect(b')')?;
                break;
            }
        }
        Ok(out)
    }
}

/// The header dict numpy writes, padded with spaces so the data starts on a 64-byte boundary.
/// `bfloat16` has no numpy descriptor and is refused.
fn header_bytes(a: &Array, name: &str) -> Result<Vec<u8>, TensorError> {
    npy_header(a.dtype(), a.shape(), name)
}

/// The `.npy` header of an array of `dtype` and `shape`, for writers that stream the data after
/// it (`shape`'s product of values, little-endian, row-major). `name` is used in errors.
pub fn npy_header(dtype: DType, shape: &[usize], name: &str) -> Result<Vec<u8>, TensorError> {
    if dtype == DType::BF16 {
        return Err(TensorError::UnsupportedDtype {
            name: name.to_string(),
            descr: "bfloat16 (numpy has no bfloat16 dtype: write safetensors, or widen to f32)"
                .into(),
        });
    }
    let shape = match shape {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let dict = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
        dtype.descr(),
        shape
    );
    let mut out = Vec::new();
    for (major, len_bytes) in [(1u8, 2usize), (2u8, 4usize)] {
        let pre = MAGIC.len() + 2 + len_bytes;
        let total = (pre + dict.len() + 1).div_ceil(64) * 64;
        let hlen = total - pre;
        if major == 1 && hlen > usize::from(u16::MAX) {
            continue;
        }
        out.extend_from_slice(MAGIC);
        out.push(major);
        out.push(0);
        if major == 1 {
            out.extend_from_slice(&(hlen as u16).to_le_bytes());
        } else {
            out.extend_from_slice(&(hlen as u32).to_le_bytes());
        }
        out.extend_from_slice(dict.as_bytes());
        out.resize(total - 1, b' ');
        out.push(b'\n');
        break;
    }
    Ok(out)
}

/// Writes an array in `.npy` format (version 1.0, or 2.0 if the header needs it) to a stream.
pub fn write_npy_to<W: Write>(mut w: W, a: &Array, name: &str) -> Result<(), TensorError> {
    let header = header_bytes(a, name)?;
    w.write_all(&header)
        .and_then(|_| w.write_all(a.bytes()))
        .and_then(|_| w.flush())
        .map_err(|e| TensorError::io(name, e))
}

/// The `.npy` bytes of an array (`name` is used in errors).
pub fn write_npy_bytes(a: &Array, name: &str) -> Result<Vec<u8>, TensorError> {
    let mut out = header_bytes(a, name)?;
    out.extend_from_slice(a.bytes());
    Ok(out)
}

/// Writes an array to a `.npy` file.
///
/// ```no_run
/// use netbridge::tensor::{write_npy, Array};
/// write_npy("x.npy", &Array::from_vec(&[3], vec![1.0f64, 2.0, 3.0]).unwrap()).unwrap();
/// ```
pub fn write_npy(path: impl AsRef<Path>, a: &Array) -> Result<(), TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|e| TensorError::io(&name, e))?;
    write_npy_to(std::io::BufWriter::new(f), a, &name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_aligned_and_parses() {
        let a = Array::from_vec(&[2, 3], vec![0.5f32; 6]).unwrap();
        let b = write_npy_bytes(&a, "t").unwrap();
        let hl = usize::from(u16::from_le_bytes([b[8], b[9]]));
        assert_eq!((10 + hl) % 64, 0);
        assert_eq!(b[10 + hl - 1], b'\n');
        assert_eq!(read_npy_bytes(&b, "t").unwrap(), a);
    }

    #[test]
    fn fortran_order_is_transposed() {
        // A 2x3 array [[0,1,2],[3,4,5]] in Fortran order is stored 0,3,1,4,2,5.
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&[1, 0]);
        let dict = "{'descr': '<i8', 'fortran_order': True, 'shape': (2, 3), }";
        let total = (10 + dict.len() + 1).div_ceil(64) * 64;
        b.extend_from_slice(&((total - 10) as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        b.resize(total - 1, b' ');
        b.push(b'\n');
        for v in [0i64, 3, 1, 4, 2, 5] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let a = read_npy_bytes(&b, "f").unwrap();
        assert_eq!(a.shape(), &[2, 3]);
        assert_eq!(a.to_vec::<i64>().unwrap(), vec![0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn big_endian_is_swapped() {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&[1, 0]);
        let dict = "{'descr': '>f8', 'fortran_order': False, 'shape': (2,), }";
        b.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        for v in [1.5f64, -2.0] {
            b.extend_from_slice(&v.to_be_bytes());
        }
        let a = read_npy_bytes(&b, "be").unwrap();
        assert_eq!(a.to_vec::<f64>().unwrap(), vec![1.5, -2.0]);
    }

    #[test]
    fn huge_declared_shape_is_refused_without_allocating() {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&[1, 0]);
        let dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000, 1000), }";
        b.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        b.extend_from_slice(&[0u8; 16]);
        match read_npy_bytes(&b, "huge") {
            Err(TensorError::SizeMismatch {
                expected, actual, ..
            }) => {
                assert_eq!(expected, 8_000_000_000_000);
                assert_eq!(actual, 16);
            }
            other => panic!("unexpected {other:?}"),
        }
        let dict = "{'descr': '<f8', 'fortran_order': False, 'shape': (18446744073709551615, 2), }";
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&[1, 0]);
        b.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        assert!(matches!(
            read_npy_bytes(&b, "ovf"),
            Err(TensorError::Format { .. })
        ));
    }

    #[test]
    fn zero_length_strings_are_counted_not_trusted_and_trailing_bytes_ignored() {
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&[1, 0]);
        let dict = "{'descr': '|S0', 'fortran_order': False, 'shape': (4611686018427387904,), }";
        b.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        let a = read_npy_bytes(&b, "s0").unwrap();
        assert_eq!(a.bytes().len(), 0);
        assert!(matches!(a.to_strings(), Err(TensorError::BadValue { .. })));
        // A file with bytes after the data reads like numpy reads it.
        let good =
            write_npy_bytes(&Array::from_vec(&[2], vec![1.5f64, 2.5]).unwrap(), "t").unwrap();
        let mut longer = good.clone();
        longer.extend_from_slice(b"trailing");
        let path =
            std::env::temp_dir().join(format!("netbridge-trailing-{}.npy", std::process::id()));
        std::fs::write(&path, &longer).unwrap();
        assert_eq!(
            read_npy(&path).unwrap().to_vec::<f64>().unwrap(),
            vec![1.5, 2.5]
        );
        assert_eq!(
            read_npy_bytes(&longer, "t").unwrap(),
            read_npy_bytes(&good, "t").unwrap()
        );
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_structured_dtype_is_named_as_such() {
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&[1, 0]);
        let dict =
            "{'descr': [('a', '<f4'), ('b', '<i4')], 'fortran_order': False, 'shape': (3,), }";
        b.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        let e = read_npy_bytes(&b, "s.npy").unwrap_err().to_string();
        assert!(
            e.contains("s.npy") && e.contains("structured dtypes"),
            "{e}"
        );
    }

    #[test]
    fn object_dtype_and_bad_version_are_refused() {
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&[1, 0]);
        let dict = "{'descr': '|O', 'fortran_order': False, 'shape': (1,), }";
        b.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        b.extend_from_slice(dict.as_bytes());
        assert!(matches!(
            read_npy_bytes(&b, "o"),
            Err(TensorError::UnsupportedDtype { .. })
        ));
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&[9, 0, 0, 0]);
        assert!(matches!(
            read_npy_bytes(&b, "v"),
            Err(TensorError::Format { .. })
        ));
    }
}
