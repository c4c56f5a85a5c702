//! The `.npz` format: a zip archive of `.npy` files, stored or deflated.

use super::npy::{read_npy_from, write_npy_bytes};
use super::{TensorError, Tensors};
use std::io::{Cursor, Read, Seek, Write};
use std::path::Path;

/// How the entries of a written `.npz` are compressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Compression {
    /// `np.savez`: entries stored as they are.
    #[default]
    Stored,
    /// `np.savez_compressed`: entries deflated.
    Deflated,
}

fn zip_err(name: &str, e: zip::result::ZipError) -> TensorError {
    match e {
        zip::result::ZipError::Io(io) => TensorError::io(name, io),
        other => TensorError::format(name, format!("bad zip archive: {other}")),
    }
}

/// Reads an `.npz` archive from any seekable stream; `name` is used in errors.
pub fn read_npz_from<R: Read + Seek>(r: R, name: &str) -> Result<Tensors, TensorError> {
    let mut zip = zip::ZipArchive::new(r).map_err(|e| zip_err(name, e))?;
    let mut out = Tensors::new(name);
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| zip_err(name, e))?;
        if f.is_dir() {
            continue;
        }
        let fname = f.name().to_string();
        let key = fname.strip_suffix(".npy").unwrap_or(&fname).to_string();
        let ename = format!("{name}:{key}");
        let a = read_npy_from(&mut f, &ename)?;
        // Reading the entry to its end checks its CRC-32 (a damaged byte is an error, not a
        // silently different tensor).
        std::io::copy(&mut f, &mut std::io::sink())
            .map_err(|e| TensorError::format(&ename, format!("the entry is damaged: {e}")))?;
        out.insert(&key, a);
    }
    Ok(out)
}

/// Reads an `.npz` file (entries stored or deflated).
///
/// ```no_run
/// let z = netbridge::tensor::read_npz("params.npz").unwrap();
/// let shape = z.require("shape").unwrap().to_f64_vec().unwrap();
/// ```
pub fn read_npz(path: impl AsRef<Path>) -> Result<Tensors, TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| TensorError::io(&name, e))?;
    read_npz_from(std::io::BufReader::new(f), &name)
}

/// Reads an `.npz` archive from memory.
pub fn read_npz_bytes(bytes: &[u8], name: &str) -> Result<Tensors, TensorError> {
    read_npz_from(Cursor::new(bytes), name)
}

/// Writes an archive to a seekable stream.
pub fn write_npz_to<W: Write + Seek>(
    w: W,
    z: &Tensors,
    compression: Compression,
) -> Result<(), TensorError> {
    let name = z.name();
    let mut zw = zip::ZipWriter::new(w);
    for (key, a) in z.iter() {
        let bytes = write_npy_bytes(a, &z.entry_name(key))?;
        let method = match compression {
            Compression::Stored => zip::CompressionMethod::Stored,
            Compression::Deflated => zip::CompressionMethod::Deflated,
        };
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(method)
            .large_file(bytes.len() as u64 >= u64::from(u32::MAX));
        zw.start_file(format!("{key}.npy"), opts)
            .map_err(|e| zip_err(name, e))?;
        zw.write_all(&bytes).map_err(|e| TensorError::io(name, e))?;
    }
    let mut inner = zw.finish().map_err(|e| zip_err(name, e))?;
    inner.flush().map_err(|e| TensorError::io(name, e))
}

/// The bytes of an `.npz` archive.
pub fn write_npz_bytes(z: &Tensors, compression: Compression) -> Result<Vec<u8>, TensorError> {
    let mut c = Cursor::new(Vec::new());
    write_npz_to(&mut c, z, compression)?;
    Ok(c.into_inner())
}

/// Writes an `.npz` file.
///
/// ```no_run
/// use netbridge::tensor::{write_npz, Array, Compression, Tensors};
/// let mut z = Tensors::new("out.npz");
/// z.insert("v", Array::from_vec(&[1, 3], vec![0.0f64; 3]).unwrap());
/// write_npz("out.npz", &z, Compression::Stored).unwrap();
/// ```
pub fn write_npz(
    path: impl AsRef<Path>,
    z: &Tensors,
    compression: Compression,
) -> Result<(), TensorError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let f = std::fs::File::create(path).map_err(|e| TensorError::io(&name, e))?;
    write_npz_to(std::io::BufWriter::new(f), z, compression)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::Array;

    #[test]
    fn a_damaged_byte_in_an_entry_is_an_error_naming_it() {
        for compression in [Compression::Stored, Compression::Deflated] {
            let mut z = Tensors::new("p.npz");
            z.insert(
                "expression",
                Array::from_vec(&[64], (0..64).map(f64::from).collect()).unwrap(),
            );
            let mut bytes = write_npz_bytes(&z, compression).unwrap();
            assert!(read_npz_bytes(&bytes, "p.npz").is_ok());
            // A byte of the data, past the local header and the npy header.
            let i = bytes.len() / 2;
            bytes[i] ^= 0x5A;
            let e = read_npz_bytes(&bytes, "p.npz").unwrap_err().to_string();
            assert!(e.contains("p.npz"), "{compression:?}: {e}");
        }
    }
}
