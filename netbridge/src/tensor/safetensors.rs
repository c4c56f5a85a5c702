//! The `.safetensors` format (Hugging Face), read and written with the `safetensors` crate.
//!
//! A file is read once into an aligned buffer that every array of it shares (no per-tensor
//! copy). Entries come back in file order (the writer orders them by dtype alignment, then by
//! name); the `__metadata__` strings are kept in [`Tensors::metadata`]. Element types: bool, the
//! integers, f16, bf16, f32, f64; safetensors' fp8 / fp4 / complex types are refused by name.

use super::array::DType;
use super::bytes::{aligned_buffer, read_aligned, Bytes};
use super::{Array, TensorError, Tensors};
use safetensors::{Dtype, SafeTensorError, SafeTensors, View};
use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

fn dtype_of(d: Dtype, name: &str, key: &str) -> Result<DType, TensorError> {
    Ok(match d {
        Dtype::BOOL => DType::Bool,
        Dtype::U8 => DType::U8,
        Dtype::I8 => DType::I8,
        Dtype::U16 => DType::U16,
        Dtype::I16 => DType::I16,
        Dtype::U32 => DType::U32,
        Dtype::I32 => DType::I32,
        Dtype::U64 => DType::U64,
        Dtype::I64 => DType::I64,
        Dtype::F16 => DType::F16,
        Dtype::BF16 => DType::BF16,
        Dtype::F32 => DType::F32,
        Dtype::F64 => DType::F64,
        other => {
            return Err(TensorError::UnsupportedDtype {
                name: format!("{name}:{key}"),
                descr: format!("{other:?}"),
            })
        }
    })
}

fn safetensors_dtype(d: DType, name: &str) -> Result<Dtype, TensorError> {
    Ok(match d {
        DType::Bool => Dtype::BOOL,
        DType::U8 => Dtype::U8,
        DType::I8 => Dtype::I8,
        DType::U16 => Dtype::U16,
        DType::I16 => Dtype::I16,
        DType::U32 => Dtype::U32,
        DType::I32 => Dtype::I32,
        DType::U64 => Dtype::U64,
        DType::I64 => Dtype::I64,
        DType::F16 => Dtype::F16,
        DType::BF16 => Dtype::BF16,
        DType::F32 => Dtype::F32,
        DType::F64 => Dtype::F64,
        DType::Bytes(_) | DType::Unicode(_) => {
            return Err(TensorError::UnsupportedDtype {
                name: name.to_string(),
                descr: format!("{} (safetensors holds no strings)", d.descr()),
            })
        }
    })
}

fn format_error(name: &str, e: SafeTensorError) -> TensorError {
    match e {
        SafeTensorError::IoError(io) => TensorError::io(name, io),
        other => TensorError::format(name, format!("not a valid safetensors file: {other}")),
    }
}

/// Parses a whole file held in `words` (its first `len` bytes).
fn parse(words: &Arc<Vec<u64>>, len: usize, name: &str) -> Result<Tensors, TensorError> {
    let bytes = &bytemuck::cast_slice::<u64, u8>(words)[..len];
    let st = SafeTensors::deserialize(bytes).map_err(|e| format_error(name, e))?;
    let (_, meta) = SafeTensors::read_metadata(bytes).map_err(|e| format_error(name, e))?;
    let mut entries: Vec<(usize, String, Array)> = Vec::with_capacity(st.len());
    for (key, view) in st.iter() {
        let dtype = dtype_of(view.dtype(), name, key)?;
        let data = view.data();
        let start = data.as_ptr() as usize - bytes.as_ptr() as usize;
        let a = Array::from_storage(dtype, view.shape(), Bytes::shared(words, start, data.len()))
            .map_err(|e| e.renamed(&format!("{name}:{key}")))?;
        entries.push((start, key.to_string(), a));
    }
    // File order; equal offsets (empty tensors) by name, so the order is deterministic.
    entries.sort_by(|a, b| (a.0, &a.1).cmp(&(b.0, &b.1)));
    let mut out = Tensors::new(name);
    for (_, key, a) in entries {
        out.insert(&key, a);
    }
    if let Some(m) = meta.metadata() {
        out.metadata_mut()
            .extend(m.iter().map(|(k, v)| (k.clone(), v.clone())));
    }
    Ok(out)
}

/// Reads a `.safetensors` file.
///
/// ```no_run
/// let t = netbridge::tensor::read_safetensors("offsets.safetensors").unwrap();
/// let (key, offsets) = t.pick(&["offsets"]).unwrap();
/// println!("{key}: {:?} {}", offsets.shape(), offsets.dtype());
/// ```
pub fn read_safetensors(path: impl AsRef<Path>) -> Result<Tensors, TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let (words, len) = read_aligned(path, &name)?;
    parse(&words, len, &name)
}

/// Reads a `.safetensors` file from memory (copied once into an aligned buffer); `name` is used
/// in errors.
///
/// ```
/// use netbridge::tensor::{read_safetensors_bytes, write_safetensors_bytes, Array, Tensors};
/// let mut t = Tensors::new("x.safetensors");
/// t.insert("v", Array::from_vec(&[2], vec![netbridge::tensor::f16::from_f32(0.5); 2]).unwrap());
/// t.metadata_mut().insert("format".into(), "pt".into());
/// let back = read_safetensors_bytes(&write_safetensors_bytes(&t).unwrap(), "x").unwrap();
/// assert_eq!(back.require("v").unwrap().to_f64_vec().unwrap(), vec![0.5, 0.5]);
/// assert_eq!(back.metadata()["format"], "pt");
/// ```
pub fn read_safetensors_bytes(bytes: &[u8], name: &str) -> Result<Tensors, TensorError> {
    let words = aligned_buffer::<TensorError>(bytes.len(), |b| {
        b.copy_from_slice(bytes);
        Ok(())
    })?
    .ok_or_else(|| TensorError::format(name, format!("no memory for {} bytes", bytes.len())))?;
    parse(&words, bytes.len(), name)
}

/// An [`Array`] as the safetensors writer sees it.
struct ArrayView<'a> {
    dtype: Dtype,
    array: &'a Array,
}

impl View for ArrayView<'_> {
    fn dtype(&self) -> Dtype {
        self.dtype
    }
    fn shape(&self) -> &[usize] {
        self.array.shape()
    }
    fn data(&self) -> Cow<'_, [u8]> {
        Cow::Borrowed(self.array.bytes())
    }
    fn data_len(&self) -> usize {
        self.array.bytes().len()
    }
}

fn views(t: &Tensors) -> Result<Vec<(String, ArrayView<'_>)>, TensorError> {
    t.iter()
        .map(|(k, a)| {
            Ok((
                k.to_string(),
                ArrayView {
                    dtype: safetensors_dtype(a.dtype(), &t.entry_name(k))?,
                    array: a,
                },
            ))
        })
        .collect()
}

fn metadata(t: &Tensors) -> Option<HashMap<String, String>> {
    (!t.metadata().is_empty()).then(|| {
        t.metadata()
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect()
    })
}

/// The bytes of a `.safetensors` file holding the arrays and metadata of `t`.
pub fn write_safetensors_bytes(t: &Tensors) -> Result<Vec<u8>, TensorError> {
    safetensors::serialize(views(t)?, metadata(t)).map_err(|e| format_error(t.name(), e))
}

/// Writes a `.safetensors` file.
///
/// ```no_run
/// use netbridge::tensor::{write_safetensors, Array, Tensors};
/// let mut t = Tensors::new("out.safetensors");
/// t.insert("offsets", Array::from_vec(&[1, 3], vec![0.0f32; 3]).unwrap());
/// write_safetensors("out.safetensors", &t).unwrap();
/// ```
pub fn write_safetensors(path: impl AsRef<Path>, t: &Tensors) -> Result<(), TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    safetensors::serialize_to_file(views(t)?, metadata(t), path).map_err(|e| format_error(&name, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use half::{bf16, f16};

    #[test]
    fn every_dtype_round_trips_and_shares_one_buffer() {
        let mut t = Tensors::new("t");
        t.insert(
            "f64",
            Array::from_vec(&[2, 2], vec![1.0f64, -2.0, 3.5, 1e-300]).unwrap(),
        );
        t.insert(
            "f32",
            Array::from_vec(&[3], vec![1.0f32, f32::MAX, -0.0]).unwrap(),
        );
        t.insert(
            "f16",
            Array::from_vec(&[2], vec![f16::from_f32(0.1), f16::MAX]).unwrap(),
        );
        t.insert(
            "bf16",
            Array::from_vec(&[1, 2], vec![bf16::from_f32(3.0); 2]).unwrap(),
        );
        t.insert("i64", Array::from_vec(&[2], vec![i64::MIN, 7]).unwrap());
        t.insert("i32", Array::from_vec(&[0, 3], Vec::<i32>::new()).unwrap());
        t.insert("u8", Array::from_vec(&[3], vec![0u8, 1, 255]).unwrap());
        t.insert("bool", Array::scalar(true));
        let back = read_safetensors_bytes(&write_safetensors_bytes(&t).unwrap(), "t").unwrap();
        assert_eq!(back.len(), t.len());
        for (k, a) in t.iter() {
            assert_eq!(back.require(k).unwrap(), a, "{k}");
        }
        let f64s = back.require("f64").unwrap();
        assert!(matches!(f64s.as_slice::<f64>().unwrap(), Cow::Borrowed(_)));
        assert_eq!(
            back.require("f16").unwrap().to_f64_vec().unwrap(),
            vec![f16::from_f32(0.1).to_f64(), 65504.0]
        );
    }

    #[test]
    fn strings_and_broken_files_are_refused_with_the_name() {
        let mut t = Tensors::new("s.safetensors");
        t.insert("name", Array::unicode_scalar("x"));
        let e = write_safetensors_bytes(&t).unwrap_err().to_string();
        assert!(e.contains("s.safetensors:name"), "{e}");
        let mut good = Tensors::new("g");
        good.insert("v", Array::from_vec(&[4], vec![1.0f32; 4]).unwrap());
        let bytes = write_safetensors_bytes(&good).unwrap();
        for cut in [0, 7, 8, bytes.len() - 1] {
            let e = read_safetensors_bytes(&bytes[..cut], "cut.safetensors").unwrap_err();
            assert!(e.to_string().starts_with("cut.safetensors"), "{e}");
        }
        let mut huge = bytes.clone();
        huge[..8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(read_safetensors_bytes(&huge, "h").is_err());
    }
}
