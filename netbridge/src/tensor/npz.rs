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
pub fn read_npz_from<R: Read + Seek>(mut r: R, name: &str) -> Result<Tensors, TensorError> {
    let listed = listed_entries(&mut r).map_err(|e| TensorError::io(name, e))?;
    let mut zip = zip::ZipArchive::new(r).map_err(|e| zip_err(name, e))?;
    // The zip reader keeps one entry per name: a name written twice shows as fewer entries
    // than the archive's directory lists (and which copy numpy reads is undefined).
    if listed.is_some_and(|n| n != zip.len()) {
        return Err(TensorError::format(
            name,
            "the archive holds an entry name twice (which copy numpy reads is undefined)",
        ));
    }
    let mut out = Tensors::new(name);
    for i in 0..zip.len() {
        let mut f = zip.by_index(i).map_err(|e| zip_err(name, e))?;
        if f.is_dir() {
            continue;
        }
        let fname = f.name().to_string();
        let key = fname.strip_suffix(".npy").unwrap_or(&fname).to_string();
        let ename = format!("{name}:{key}");
        if out.get(&key).is_some() {
            return Err(TensorError::format(
                &ename,
                "the archive holds this key twice (as `KEY` and `KEY.npy`)",
            ));
        }
        let a = read_npy_from(&mut f, &ename)?;
        // Reading the entry to its end checks its CRC-32 (a damaged byte is an error, not a
        // silently different tensor).
        std::io::copy(&mut f, &mut std::io::sink())
            .map_err(|e| TensorError::format(&ename, format!("the entry is damaged: {e}")))?;
        out.insert(&key, a);
    }
    Ok(out)
}

/// The entry count of the end-of-central-directory record, when the stream has one that is
/// not a zip64 placeholder; the stream is left at its start.
fn listed_entries<R: Read + Seek>(r: &mut R) -> std::io::Result<Option<usize>> {
    const EOCD: usize = 22;
    let len = r.seek(std::io::SeekFrom::End(0))?;
    let tail = len.min((EOCD + usize::from(u16::MAX)) as u64);
    r.seek(std::io::SeekFrom::Start(len - tail))?;
    let mut b = Vec::with_capacity(tail as usize);
    r.by_ref().take(tail).read_to_end(&mut b)?;
    r.seek(std::io::SeekFrom::Start(0))?;
    let found = (0..b.len().saturating_sub(EOCD - 1))
        .rev()
        .find(|&i| b[i..].starts_with(b"PK\x05\x06"));
    Ok(found.and_then(|i| {
        let total = u16::from_le_bytes([b[i + 10], b[i + 11]]);
        (total != u16::MAX).then_some(usize::from(total))
    }))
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
    let f = TensorError::open(path, &name)?;
    read_npz_from(std::io::BufReader::new(f), &name)
}

/// Reads an `.npz` archive from memory.
pub fn read_npz_bytes(bytes: &[u8], name: &str) -> Result<Tensors, TensorError> {
    read_npz_from(Cursor::new(bytes), name)
}

/// Writes an archive to a seekable stream; errors name the archive by `z.name()`.
pub fn write_npz_to<W: Write + Seek>(
    w: W,
    z: &Tensors,
    compression: Compression,
) -> Result<(), TensorError> {
    write_archive(w, z, compression, z.name(), false)
}

/// A writer that keeps its first error and then accepts every write unchanged, so the zip
/// writer dropped after a failure (a full disk) has nothing left to report on standard error;
/// the kept error is the one returned.
struct FirstError<W> {
    inner: W,
    error: Option<std::io::Error>,
}

impl<W> FirstError<W> {
    fn fail(&mut self, e: std::io::Error) -> std::io::Error {
        let copy = std::io::Error::new(e.kind(), e.to_string());
        self.error.get_or_insert(e);
        copy
    }
}

impl<W: Write> Write for FirstError<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.error.is_some() {
            return Ok(buf.len());
        }
        self.inner.write(buf).map_err(|e| self.fail(e))
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if self.error.is_some() {
            return Ok(());
        }
        self.inner.flush().map_err(|e| self.fail(e))
    }
}

impl<W: Seek> Seek for FirstError<W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos).map_err(|e| self.fail(e))
    }
}

/// Writes through the error guard, `buffered` through a `BufWriter` above it (so the guard
/// sees the flushes that fail, and seeks still reach the stream).
fn write_archive<W: Write + Seek>(
    w: W,
    z: &Tensors,
    compression: Compression,
    name: &str,
    buffered: bool,
) -> Result<(), TensorError> {
    let mut guarded = FirstError {
        inner: w,
        error: None,
    };
    let result = if buffered {
        write_entries(std::io::BufWriter::new(&mut guarded), z, compression, name)
    } else {
        write_entries(&mut guarded, z, compression, name)
    };
    match guarded.error {
        Some(e) => Err(TensorError::io(name, e)),
        None => result,
    }
}

fn write_entries<W: Write + Seek>(
    w: W,
    z: &Tensors,
    compression: Compression,
    name: &str,
) -> Result<(), TensorError> {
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
    write_archive(f, z, compression, &name, true)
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

    #[test]
    fn an_entry_written_twice_is_refused() {
        let mut c = Cursor::new(Vec::new());
        let mut zw = zip::ZipWriter::new(&mut c);
        let a = Array::from_vec(&[2], vec![1.0f64, 2.0]).unwrap();
        let bytes = crate::tensor::npy::write_npy_bytes(&a, "v").unwrap();
        // The zip writer refuses a repeated name: write two, then rename the second in place.
        for name in ["v_template.npy", "v_templatX.npy"] {
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Stored);
            zw.start_file(name, opts).unwrap();
            zw.write_all(&bytes).unwrap();
        }
        zw.finish().unwrap();
        let mut b = c.into_inner();
        for i in 0..b.len() - 10 {
            if &b[i..i + 10] == b"v_templatX" {
                b[i + 9] = b'e';
            }
        }
        let e = read_npz_bytes(&b, "m.npz").unwrap_err().to_string();
        assert!(e.contains("m.npz") && e.contains("twice"), "{e}");
    }

    /// Accepts `room` bytes, then fails every write with "disk full".
    struct Full {
        inner: Cursor<Vec<u8>>,
        room: usize,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.inner.get_ref().len() + buf.len() > self.room {
                return Err(std::io::Error::from(std::io::ErrorKind::StorageFull));
            }
            self.inner.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for Full {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    #[test]
    fn a_failing_stream_is_an_error_naming_the_archive() {
        let mut z = Tensors::new("out.npz");
        z.insert("v", Array::from_vec(&[300], vec![0.5f64; 300]).unwrap());
        let full_size = write_npz_bytes(&z, Compression::Stored).unwrap().len();
        for room in [0, 10, 100, 1000, full_size - 1] {
            let w = Full {
                inner: Cursor::new(Vec::new()),
                room,
            };
            match write_npz_to(w, &z, Compression::Stored).unwrap_err() {
                TensorError::Io { name, source } => {
                    assert_eq!(name, "out.npz");
                    assert_eq!(source.kind(), std::io::ErrorKind::StorageFull, "{room}");
                }
                other => panic!("{room}: {other}"),
            }
        }
    }
}
