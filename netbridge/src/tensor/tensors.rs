//! [`Tensors`]: named arrays, as `.npz` and `.safetensors` files hold them.

use super::{Array, TensorError};
use std::collections::BTreeMap;

/// Named arrays in file order: the entries of an `.npz` archive (keyed without the `.npy`
/// suffix) or of a `.safetensors` file, with the file's string metadata (safetensors'
/// `__metadata__`; empty for npz).
///
/// ```
/// use netbridge::tensor::{read_npz_bytes, write_npz_bytes, Array, Compression, Tensors};
/// let mut z = Tensors::new("m.npz");
/// z.insert("x", Array::from_vec(&[2], vec![1.0f64, 2.0]).unwrap());
/// let bytes = write_npz_bytes(&z, Compression::Deflated).unwrap();
/// let back = read_npz_bytes(&bytes, "m.npz").unwrap();
/// assert_eq!(back.get("x").unwrap(), z.get("x").unwrap());
/// assert!(back.require("y").is_err());
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tensors {
    name: String,
    entries: Vec<(String, Array)>,
    metadata: BTreeMap<String, String>,
}

impl Tensors {
    /// An empty archive; `name` (usually the file name) is used in errors.
    pub fn new(name: &str) -> Self {
        Tensors {
            name: name.to_string(),
            entries: Vec::new(),
            metadata: BTreeMap::new(),
        }
    }

    /// The archive's name as used in errors.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Adds or replaces an entry.
    pub fn insert(&mut self, key: &str, a: Array) {
        if let Some(e) = self.entries.iter_mut().find(|(k, _)| k == key) {
            e.1 = a;
        } else {
            self.entries.push((key.to_string(), a));
        }
    }

    /// The entry `key`, if present.
    pub fn get(&self, key: &str) -> Option<&Array> {
        self.entries.iter().find(|(k, _)| k == key).map(|(_, a)| a)
    }

    /// The entry `key`, or [`TensorError::MissingKey`].
    pub fn require(&self, key: &str) -> Result<&Array, TensorError> {
        self.get(key).ok_or_else(|| TensorError::MissingKey {
            name: self.name.clone(),
            key: key.to_string(),
        })
    }

    /// The name `file:key` used in errors about entry `key`.
    pub fn entry_name(&self, key: &str) -> String {
        format!("{}:{}", self.name, key)
    }

    /// The keys in archive order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|(k, _)| k.as_str())
    }

    /// The entries in archive order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Array)> {
        self.entries.iter().map(|(k, a)| (k.as_str(), a))
    }

    /// The number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether the archive has no entries.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The file's string metadata.
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        &self.metadata
    }

    /// The metadata, to edit before writing (only safetensors files store it).
    pub fn metadata_mut(&mut self) -> &mut BTreeMap<String, String> {
        &mut self.metadata
    }

    /// The entry a command reads: the first of `preferred` present, else the only entry; an
    /// error lists the keys otherwise. Returns the key and the array.
    ///
    /// ```
    /// use netbridge::tensor::{Array, Tensors};
    /// let mut t = Tensors::new("d.safetensors");
    /// t.insert("delta", Array::from_vec(&[1, 3], vec![0.0f32; 3]).unwrap());
    /// assert_eq!(t.pick(&["offsets"]).unwrap().0, "delta");
    /// t.insert("other", Array::scalar(1.0f64));
    /// assert!(t.pick(&["offsets"]).unwrap_err().to_string().contains("delta, other"));
    /// ```
    pub fn pick(&self, preferred: &[&str]) -> Result<(&str, &Array), TensorError> {
        if let Some((k, a)) = preferred
            .iter()
            .find_map(|p| self.entries.iter().find(|(k, _)| k == p))
        {
            return Ok((k.as_str(), a));
        }
        match self.entries.as_slice() {
            [(k, a)] => Ok((k.as_str(), a)),
            _ => Err(TensorError::NoEntry {
                name: self.name.clone(),
                wanted: preferred.join(" or "),
                keys: self.keys().collect::<Vec<_>>().join(", "),
            }),
        }
    }
}
