//! The element bytes of an [`super::Array`]: an 8-byte aligned buffer, possibly shared by the
//! arrays read from one file, so typed views ([`super::Array::as_slice`]) borrow instead of
//! copying.

use std::sync::Arc;

/// A byte range of an 8-byte aligned, reference-counted buffer.
#[derive(Clone)]
pub(crate) struct Bytes {
    words: Arc<Vec<u64>>,
    start: usize,
    len: usize,
}

impl Bytes {
    /// `len` zero bytes.
    pub(crate) fn zeroed(len: usize) -> Self {
        Bytes {
            words: Arc::new(vec![0u64; len.div_ceil(8)]),
            start: 0,
            len,
        }
    }

    /// A copy of `b`.
    pub(crate) fn copy_from(b: &[u8]) -> Self {
        let mut out = Bytes::zeroed(b.len());
        out.as_mut_slice().copy_from_slice(b);
        out
    }

    /// `len` bytes from `start` of a shared buffer (the caller checked the range).
    pub(crate) fn shared(words: &Arc<Vec<u64>>, start: usize, len: usize) -> Self {
        debug_assert!(start + len <= 8 * words.len());
        Bytes {
            words: Arc::clone(words),
            start,
            len,
        }
    }

    /// The bytes.
    pub(crate) fn as_slice(&self) -> &[u8] {
        &bytemuck::cast_slice::<u64, u8>(&self.words)[self.start..self.start + self.len]
    }

    /// The bytes, mutable (the buffer is copied first if it is shared).
    pub(crate) fn as_mut_slice(&mut self) -> &mut [u8] {
        let (start, len) = (self.start, self.len);
        let words = Arc::make_mut(&mut self.words);
        &mut bytemuck::cast_slice_mut::<u64, u8>(words)[start..start + len]
    }
}

impl PartialEq for Bytes {
    fn eq(&self, other: &Self) -> bool {
        self.as_slice() == other.as_slice()
    }
}

impl std::fmt::Debug for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} bytes", self.len)
    }
}

/// A buffer of `len` bytes, 8-byte aligned, filled by `fill` (e.g. a file read); `Ok(None)`
/// when the memory cannot be had.
pub(crate) fn aligned_buffer<E>(
    len: usize,
    fill: impl FnOnce(&mut [u8]) -> Result<(), E>,
) -> Result<Option<Arc<Vec<u64>>>, E> {
    let n = len.div_ceil(8);
    let mut words: Vec<u64> = Vec::new();
    if words.try_reserve_exact(n).is_err() {
        return Ok(None);
    }
    words.resize(n, 0);
    fill(&mut bytemuck::cast_slice_mut::<u64, u8>(&mut words)[..len])?;
    Ok(Some(Arc::new(words)))
}

/// A whole file in an aligned buffer, and its length (`name` is used in errors).
pub(crate) fn read_aligned(
    path: &std::path::Path,
    name: &str,
) -> Result<(Arc<Vec<u64>>, usize), super::TensorError> {
    use super::TensorError;
    use std::io::Read;
    let mut f = TensorError::open(path, name)?;
    let len = f.metadata().map_err(|e| TensorError::io(name, e))?.len();
    let len = usize::try_from(len)
        .map_err(|_| TensorError::format(name, format!("{len} bytes do not fit in memory")))?;
    let words = aligned_buffer(len, |b| {
        f.read_exact(b).map_err(|e| TensorError::io(name, e))
    })?
    .ok_or_else(|| TensorError::format(name, format!("no memory for its {len} bytes")))?;
    Ok((words, len))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_ranges_borrow_and_copy_on_write() {
        let words = aligned_buffer::<()>(16, |b| {
            b.copy_from_slice(&(0u8..16).collect::<Vec<_>>());
            Ok(())
        })
        .unwrap()
        .unwrap();
        let a = Bytes::shared(&words, 8, 4);
        let mut b = a.clone();
        assert_eq!(a.as_slice(), &[8, 9, 10, 11]);
        assert_eq!(a.as_slice().as_ptr() as usize % 8, 0);
        b.as_mut_slice()[0] = 99;
        assert_eq!(a.as_slice()[0], 8);
        assert_eq!(b.as_slice()[0], 99);
        assert_eq!(Bytes::copy_from(&[1, 2, 3]), Bytes::copy_from(&[1, 2, 3]));
    }
}
