//! Attribute registries: named, typed columns per element kind (vertex, face, corner).
//!
//! A registry holds one value per element slot (deleted slots included until `compact()`).
//! Columns grow when the mesh creates elements and compact together with connectivity. Each
//! column has a default value and an [`AttributeRule`] saying what an edit writes into the
//! elements it creates.
//!
//! ```
//! use meshcore::{AttributeRule, Mesh};
//! let mut mesh = Mesh::from_triangles(
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
//!     &[[0, 1, 2]],
//! )
//! .unwrap();
//! mesh.vertex_attributes_mut()
//!     .insert::<f64>("weight", 0.0, AttributeRule::Interpolate)
//!     .unwrap();
//! mesh.vertex_attributes_mut().get_mut::<f64>("weight").unwrap()[1] = 1.0;
//! let e = mesh.find_halfedge(meshcore::VertexId(0), meshcore::VertexId(1)).unwrap().edge();
//! let v = mesh.split_edge(e, 0.25).unwrap();
//! assert_eq!(mesh.vertex_attributes().get::<f64>("weight").unwrap()[v.index()], 0.25);
//! ```

use std::any::Any;
use std::collections::BTreeMap;
use std::fmt::Debug;

/// What an edit writes into an attribute of the elements it creates or rewires.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttributeRule {
    /// Weighted combination of the source elements (for example the midpoint of a split edge).
    Interpolate,
    /// The value of the source with the largest weight (ties: the first source).
    Copy,
    /// The column's default value.
    Default,
}

/// A value that can be stored in an attribute column.
///
/// `combine` receives `(value, weight)` pairs whose weights sum to 1 and returns their
/// combination; types without a meaningful average (integers, booleans) return the value with
/// the largest weight.
pub trait AttributeValue: Clone + Debug + Send + Sync + 'static {
    /// The weighted combination of `items` (weights sum to 1, `items` is never empty).
    fn combine(items: &[(&Self, f64)]) -> Self;
}

fn heaviest<T: Clone>(items: &[(&T, f64)]) -> T {
    let mut best = 0;
    for (i, item) in items.iter().enumerate() {
        if item.1 > items[best].1 {
            best = i;
        }
    }
    items[best].0.clone()
}

macro_rules! float_value {
    ($t:ty) => {
        impl AttributeValue for $t {
            fn combine(items: &[(&Self, f64)]) -> Self {
                items.iter().map(|(v, w)| f64::from(**v) * w).sum::<f64>() as $t
            }
        }
        impl<const N: usize> AttributeValue for [$t; N] {
            fn combine(items: &[(&Self, f64)]) -> Self {
                let mut out = [0.0 as $t; N];
                for (k, o) in out.iter_mut().enumerate() {
                    *o = items.iter().map(|(v, w)| f64::from(v[k]) * w).sum::<f64>() as $t;
                }
                out
            }
        }
    };
}
float_value!(f64);
float_value!(f32);

macro_rules! discrete_value {
    ($($t:ty),*) => {$(
        impl AttributeValue for $t {
            fn combine(items: &[(&Self, f64)]) -> Self {
                heaviest(items)
            }
        }
    )*};
}
discrete_value!(u8, u16, u32, u64, i32, i64, bool, String);

/// An error of an attribute registry call.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AttributeError {
    /// No column has this name.
    #[error("no attribute named {0:?}")]
    Missing(String),
    /// A column with this name exists already; remove it first.
    #[error("an attribute named {0:?} exists already")]
    AlreadyExists(String),
    /// The column exists but stores another type.
    #[error("attribute {name:?} stores {stored}, not the requested type")]
    WrongType {
        /// The column's name.
        name: String,
        /// The stored type's name.
        stored: &'static str,
    },
    /// A value slice has the wrong length for this registry.
    #[error("attribute {name:?} needs {expected} values, got {got}")]
    WrongLength {
        /// The column's name.
        name: String,
        /// The registry's element count.
        expected: usize,
        /// The given count.
        got: usize,
    },
}

trait Column: Send + Sync {
    fn len(&self) -> usize;
    fn rule(&self) -> AttributeRule;
    fn type_name(&self) -> &'static str;
    fn push_default(&mut self);
    fn assign(&mut self, dst: usize, sources: &[(usize, f64)]);
    fn gather(&mut self, keep: &[u32]);
    fn relocate(&mut self, moves: &[(u32, u32)], len: usize);
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn clone_box(&self) -> Box<dyn Column>;
}

#[derive(Clone)]
struct TypedColumn<T: AttributeValue> {
    data: Vec<T>,
    default: T,
    rule: AttributeRule,
}

impl<T: AttributeValue> Column for TypedColumn<T> {
    fn len(&self) -> usize {
        self.data.len()
    }
    fn rule(&self) -> AttributeRule {
        self.rule
    }
    fn type_name(&self) -> &'static str {
        std::any::type_name::<T>()
    }
    fn push_default(&mut self) {
        self.data.push(self.default.clone());
    }
    fn assign(&mut self, dst: usize, sources: &[(usize, f64)]) {
        let value = if sources.is_empty() {
            self.default.clone()
        } else {
            match self.rule {
                AttributeRule::Default => self.default.clone(),
                AttributeRule::Copy => {
                    let items: Vec<(&T, f64)> =
                        sources.iter().map(|&(s, w)| (&self.data[s], w)).collect();
                    heaviest(&items)
                }
                AttributeRule::Interpolate => {
                    if sources.len() == 1 {
                        self.data[sources[0].0].clone()
                    } else {
                        let items: Vec<(&T, f64)> =
                            sources.iter().map(|&(s, w)| (&self.data[s], w)).collect();
                        T::combine(&items)
                    }
                }
            }
        };
        self.data[dst] = value;
    }
    fn gather(&mut self, keep: &[u32]) {
        let old = std::mem::take(&mut self.data);
        self.data = keep.iter().map(|&i| old[i as usize].clone()).collect();
    }
    fn relocate(&mut self, moves: &[(u32, u32)], len: usize) {
        for &(from, to) in moves {
            self.data.swap(from as usize, to as usize);
        }
        self.data.truncate(len);
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn clone_box(&self) -> Box<dyn Column> {
        Box::new(self.clone())
    }
}

/// A registry of named attribute columns for one element kind.
pub struct Attributes {
    len: usize,
    columns: BTreeMap<String, Box<dyn Column>>,
}

impl Clone for Attributes {
    fn clone(&self) -> Self {
        Attributes {
            len: self.len,
            columns: self
                .columns
                .iter()
                .map(|(k, c)| (k.clone(), c.clone_box()))
                .collect(),
        }
    }
}

impl Debug for Attributes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut m = f.debug_map();
        for (k, c) in &self.columns {
            m.entry(k, &c.type_name());
        }
        m.finish()
    }
}

impl Attributes {
    pub(crate) fn with_len(len: usize) -> Self {
        Attributes {
            len,
            columns: BTreeMap::new(),
        }
    }

    /// Number of element slots (deleted slots included until `compact()`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the registry has at least one column.
    ///
    /// ```
    /// use meshcore::{AttributeRule, Mesh};
    /// let mut mesh = Mesh::from_triangles(vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]]).unwrap();
    /// assert!(!mesh.vertex_attributes().has_columns());
    /// mesh.vertex_attributes_mut().insert::<f64>("w", 0.0, AttributeRule::Interpolate).unwrap();
    /// assert!(mesh.vertex_attributes().has_columns());
    /// ```
    pub fn has_columns(&self) -> bool {
        !self.columns.is_empty()
    }

    /// Whether the registry has no element slots.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Adds a column filled with `default`.
    pub fn insert<T: AttributeValue>(
        &mut self,
        name: &str,
        default: T,
        rule: AttributeRule,
    ) -> Result<(), AttributeError> {
        if self.columns.contains_key(name) {
            return Err(AttributeError::AlreadyExists(name.to_string()));
        }
        let column = TypedColumn {
            data: vec![default.clone(); self.len],
            default,
            rule,
        };
        self.columns.insert(name.to_string(), Box::new(column));
        Ok(())
    }

    /// Adds a column with the given values (one per element slot).
    pub fn insert_values<T: AttributeValue>(
        &mut self,
        name: &str,
        values: Vec<T>,
        default: T,
        rule: AttributeRule,
    ) -> Result<(), AttributeError> {
        if values.len() != self.len {
            return Err(AttributeError::WrongLength {
                name: name.to_string(),
                expected: self.len,
                got: values.len(),
            });
        }
        if self.columns.contains_key(name) {
            return Err(AttributeError::AlreadyExists(name.to_string()));
        }
        self.columns.insert(
            name.to_string(),
            Box::new(TypedColumn {
                data: values,
                default,
                rule,
            }),
        );
        Ok(())
    }

    /// Removes a column; returns whether it existed.
    pub fn remove(&mut self, name: &str) -> bool {
        self.columns.remove(name).is_some()
    }

    /// Whether a column has this name.
    pub fn contains(&self, name: &str) -> bool {
        self.columns.contains_key(name)
    }

    /// The column names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.columns.keys().map(String::as_str)
    }

    /// The rule of a column.
    pub fn rule(&self, name: &str) -> Result<AttributeRule, AttributeError> {
        self.columns
            .get(name)
            .map(|c| c.rule())
            .ok_or_else(|| AttributeError::Missing(name.to_string()))
    }

    /// The values of a column, indexed by element index.
    pub fn get<T: AttributeValue>(&self, name: &str) -> Result<&[T], AttributeError> {
        let column = self
            .columns
            .get(name)
            .ok_or_else(|| AttributeError::Missing(name.to_string()))?;
        match column.as_any().downcast_ref::<TypedColumn<T>>() {
            Some(c) => Ok(&c.data),
            None => Err(AttributeError::WrongType {
                name: name.to_string(),
                stored: column.type_name(),
            }),
        }
    }

    /// The values of a column, mutable.
    pub fn get_mut<T: AttributeValue>(&mut self, name: &str) -> Result<&mut [T], AttributeError> {
        let column = self
            .columns
            .get_mut(name)
            .ok_or_else(|| AttributeError::Missing(name.to_string()))?;
        let stored = column.type_name();
        match column.as_any_mut().downcast_mut::<TypedColumn<T>>() {
            Some(c) => Ok(&mut c.data),
            None => Err(AttributeError::WrongType {
                name: name.to_string(),
                stored,
            }),
        }
    }

    /// Appends one slot holding each column's default; returns its index.
    #[inline]
    pub(crate) fn push_default(&mut self) -> usize {
        // Most meshes the editors work on carry no attributes: no column walk per element.
        if !self.columns.is_empty() {
            for c in self.columns.values_mut() {
                c.push_default();
            }
        }
        self.len += 1;
        self.len - 1
    }

    /// Appends one slot combined from `sources` by each column's rule; returns its index.
    #[inline]
    pub(crate) fn push_from(&mut self, sources: &[(usize, f64)]) -> usize {
        let i = self.push_default();
        self.assign(i, sources);
        i
    }

    /// Overwrites slot `dst` with the combination of `sources` by each column's rule. The
    /// sources are read before `dst` is written, so `dst` may be among them.
    #[inline]
    pub(crate) fn assign(&mut self, dst: usize, sources: &[(usize, f64)]) {
        if self.columns.is_empty() {
            return;
        }
        for c in self.columns.values_mut() {
            c.assign(dst, sources);
        }
    }

    /// Keeps the slots listed in `keep`, in that order.
    pub(crate) fn gather(&mut self, keep: &[u32]) {
        for c in self.columns.values_mut() {
            c.gather(keep);
        }
        self.len = keep.len();
    }

    /// Moves slot `from` to slot `to` for every `(from, to)` in order, then keeps the first
    /// `len` slots.
    pub(crate) fn relocate(&mut self, moves: &[(u32, u32)], len: usize) {
        for c in self.columns.values_mut() {
            c.relocate(moves, len);
        }
        self.len = len;
    }

    /// Checks that every column has one value per slot; returns the first offending column.
    pub(crate) fn check_lengths(&self) -> Result<(), (String, usize)> {
        for (name, c) in &self.columns {
            if c.len() != self.len {
                return Err((name.clone(), c.len()));
            }
        }
        Ok(())
    }
}
