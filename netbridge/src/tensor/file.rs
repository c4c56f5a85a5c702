//! One entry point for every tensor file: `.npy`, `.npz` and `.safetensors` are told apart by
//! their extension (or, for any other name, by their first bytes) and read as [`Tensors`].

use super::{
    read_npy, read_npz, read_safetensors, write_npy, write_npz, write_safetensors, Compression,
    TensorError, Tensors,
};
use std::io::Read;
use std::path::Path;

/// A tensor file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TensorFormat {
    /// One array (`.npy`).
    Npy,
    /// A zip archive of `.npy` files (`.npz`).
    Npz,
    /// Hugging Face safetensors (`.safetensors`).
    Safetensors,
}

impl TensorFormat {
    /// The format a file name's extension names, if any (case-insensitive).
    ///
    /// ```
    /// use netbridge::tensor::TensorFormat;
    /// assert_eq!(TensorFormat::of_path("d.SafeTensors".as_ref()), Some(TensorFormat::Safetensors));
    /// assert_eq!(TensorFormat::of_path("d.txt".as_ref()), None);
    /// ```
    pub fn of_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "npy" => Some(TensorFormat::Npy),
            "npz" => Some(TensorFormat::Npz),
            "safetensors" => Some(TensorFormat::Safetensors),
            _ => None,
        }
    }

    /// The format of a file from its extension, else from its first bytes.
    pub fn detect(path: &Path) -> Result<Self, TensorError> {
        if let Some(f) = Self::of_path(path) {
            return Ok(f);
        }
        let name = path.display().to_string();
        let mut head = Vec::with_capacity(8);
        TensorError::open(path, &name)?
            .take(8)
            .read_to_end(&mut head)
            .map_err(|e| TensorError::io(&name, e))?;
        if head.starts_with(b"\x93NUMPY") {
            Ok(TensorFormat::Npy)
        } else if head.starts_with(b"PK\x03\x04") || head.starts_with(b"PK\x05\x06") {
            Ok(TensorFormat::Npz)
        } else if head.len() == 8 {
            Ok(TensorFormat::Safetensors)
        } else {
            Err(TensorError::format(
                &name,
                "not a tensor file (expected .npy, .npz or .safetensors)",
            ))
        }
    }
}

/// Reads any tensor file as named arrays; a `.npy` file gives one entry named after the file
/// stem.
///
/// ```no_run
/// let t = netbridge::tensor::read_tensors("offsets.safetensors").unwrap();
/// let (_, offsets) = t.pick(&["offsets"]).unwrap();
/// let flat = offsets.to_f64_vec().unwrap();
/// ```
pub fn read_tensors(path: impl AsRef<Path>) -> Result<Tensors, TensorError> {
    let path = path.as_ref();
    match TensorFormat::detect(path)? {
        TensorFormat::Npy => {
            let mut t = Tensors::new(&path.display().to_string());
            let key = path.file_stem().and_then(|s| s.to_str()).unwrap_or("array");
            t.insert(key, read_npy(path)?);
            Ok(t)
        }
        TensorFormat::Npz => read_npz(path),
        TensorFormat::Safetensors => read_safetensors(path),
    }
}

/// Writes named arrays in the format the extension of `path` names (`compression` applies to
/// `.npz`; a `.npy` file takes exactly one entry).
pub fn write_tensors(
    path: impl AsRef<Path>,
    t: &Tensors,
    compression: Compression,
) -> Result<(), TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    match TensorFormat::of_path(path) {
        Some(TensorFormat::Npy) => match t.iter().collect::<Vec<_>>().as_slice() {
            [(_, a)] => write_npy(path, a),
            entries => Err(TensorError::format(
                &name,
                format!("a .npy file holds one array, not {}", entries.len()),
            )),
        },
        Some(TensorFormat::Npz) => write_npz(path, t, compression),
        Some(TensorFormat::Safetensors) => write_safetensors(path, t),
        None => Err(TensorError::format(
            &name,
            "the file name must end in .npy, .npz or .safetensors",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::Array;

    #[test]
    fn every_format_reads_back_what_was_written() {
        let dir = std::env::temp_dir().join(format!("netbridge-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut t = Tensors::new("t");
        t.insert(
            "offsets",
            Array::from_vec(&[2, 3], vec![0.5f32; 6]).unwrap(),
        );
        for ext in ["npy", "npz", "safetensors"] {
            let p = dir.join(format!("offsets.{ext}"));
            write_tensors(&p, &t, Compression::Deflated).unwrap();
            let back = read_tensors(&p).unwrap();
            assert_eq!(
                back.pick(&["offsets"]).unwrap().1,
                t.require("offsets").unwrap()
            );
            // Without the extension the first bytes tell the format.
            let q = dir.join(format!("renamed_{ext}.bin"));
            std::fs::copy(&p, &q).unwrap();
            let sniffed = read_tensors(&q).unwrap();
            assert_eq!(
                sniffed.pick(&["offsets"]).unwrap().1,
                t.require("offsets").unwrap()
            );
        }
        t.insert("more", Array::scalar(1u8));
        assert!(write_tensors(dir.join("two.npy"), &t, Compression::Stored).is_err());
        assert!(write_tensors(dir.join("x.txt"), &t, Compression::Stored).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
