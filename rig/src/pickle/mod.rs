//! A restricted unpickler: reads the pickle subset FLAME files use, executes nothing.
//!
//! [`unpickle`] interprets pickle protocols 0 to 5 as data. The only globals it accepts are the
//! ones FLAME-family files reference ([`ALLOWED_GLOBALS`]); each is mapped to a fixed Rust
//! behaviour (building an [`NdArray`] from numpy's state tuple, a [`SparseCsc`] from scipy's
//! state dict, a chumpy object from its state dict, ...). Any other global, such as `os.system`,
//! is refused with [`PickleError::ForbiddenGlobal`] naming it. Every declared length is checked
//! against the bytes that remain before anything is allocated, and the stack, the memo, the
//! nesting depth and the size of the result are bounded by the input's size.
//!
//! ```
//! use rig::pickle::{unpickle, Value};
//! // pickle.dumps({'a': [1, 2.5]}, protocol=2)
//! let bytes = b"\x80\x02}q\x00X\x01\x00\x00\x00aq\x01]q\x02(K\x01G@\x04\x00\x00\x00\x00\x00\x00es.";
//! let v = unpickle(bytes).unwrap();
//! let a = v.get("a").unwrap();
//! assert_eq!(a, &Value::List(vec![Value::Int(1), Value::Float(2.5)]));
//! // A forbidden global is named in the error.
//! let evil = b"cos\nsystem\n(S'echo hi'\ntR.";
//! let err = unpickle(evil).unwrap_err().to_string();
//! assert!(err.contains("os.system"), "{err}");
//! ```

mod array;
mod globals;
mod machine;

pub use array::{numeric_dtype, NdArray, SparseCsc};
pub use globals::ALLOWED_GLOBALS;

/// A value of the unpickled tree.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Python `None`.
    None,
    /// `True` / `False`.
    Bool(bool),
    /// An integer that fits in `i64`.
    Int(i64),
    /// A float.
    Float(f64),
    /// A text string: Python 3 `str`, or a Python 2 `str` (BINSTRING) decoded as latin1.
    Str(String),
    /// A Python 3 `bytes` / `bytearray`.
    Bytes(Vec<u8>),
    /// A list.
    List(Vec<Value>),
    /// A tuple.
    Tuple(Vec<Value>),
    /// A dict, in insertion order (a repeated key keeps its first position, last value).
    Dict(Vec<(Value, Value)>),
    /// A set or frozenset.
    Set(Vec<Value>),
    /// A numpy array.
    Array(NdArray),
    /// A numpy dtype object on its own (not inside an array).
    Dtype(crate::dtype::DType),
    /// A scipy CSC sparse matrix.
    Sparse(SparseCsc),
    /// An object of an allowed class (chumpy `Ch`, `Select`) with its state (usually a dict).
    Object {
        /// The class, as `module.name` (module path normalised, e.g. `chumpy.ch.Ch`).
        class: String,
        /// The state given to `__setstate__` (a [`Value::Dict`], or [`Value::None`]).
        state: Box<Value>,
    },
    /// An allowed class or function referenced as a value, as `module.name`.
    Global(String),
}

impl Value {
    /// The entry of a dict (or of an object's state dict) whose key is the string `key`.
    pub fn get(&self, key: &str) -> Option<&Value> {
        match self {
            Value::Dict(items) => items
                .iter()
                .find(|(k, _)| k.as_str() == Some(key))
                .map(|(_, v)| v),
            Value::Object { state, .. } => state.get(key),
            _ => None,
        }
    }

    /// The text of a [`Value::Str`] (Python 2 byte strings are already latin1-decoded).
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }

    /// A short name of the variant, for error messages (`dict`, `ndarray`, ...).
    pub fn kind(&self) -> &'static str {
        match self {
            Value::None => "None",
            Value::Bool(_) => "bool",
            Value::Int(_) => "int",
            Value::Float(_) => "float",
            Value::Str(_) => "str",
            Value::Bytes(_) => "bytes",
            Value::List(_) => "list",
            Value::Tuple(_) => "tuple",
            Value::Dict(_) => "dict",
            Value::Set(_) => "set",
            Value::Array(_) => "ndarray",
            Value::Dtype(_) => "dtype",
            Value::Sparse(_) => "csc_matrix",
            Value::Object { .. } => "object",
            Value::Global(_) => "global",
        }
    }
}

/// Why a pickle was refused. `offset` is the byte offset of the opcode concerned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PickleError {
    /// The input ends before the operand of an opcode, or before STOP.
    #[error("byte {offset}: the pickle ends inside {what}")]
    Truncated {
        /// Offset of the opcode.
        offset: usize,
        /// What was being read.
        what: &'static str,
    },
    /// A declared length is larger than the bytes that remain.
    #[error("byte {offset}: {opcode} declares {declared} bytes but only {remaining} remain")]
    DeclaredLength {
        /// Offset of the opcode.
        offset: usize,
        /// The opcode's name.
        opcode: &'static str,
        /// The declared length.
        declared: u64,
        /// The bytes that remain.
        remaining: u64,
    },
    /// A global outside the allowed list.
    #[error("byte {offset}: global {module}.{name} is not allowed (nothing is executed)")]
    ForbiddenGlobal {
        /// Offset of the opcode.
        offset: usize,
        /// The module.
        module: String,
        /// The name.
        name: String,
    },
    /// An opcode this reader does not interpret (persistent ids, extension codes, ...).
    #[error("byte {offset}: opcode {opcode} is not supported: {reason}")]
    Unsupported {
        /// Offset of the opcode.
        offset: usize,
        /// The opcode's name or byte.
        opcode: String,
        /// Why.
        reason: &'static str,
    },
    /// An opcode found operands of the wrong kind, too few operands, a missing mark or memo
    /// entry, or a value it cannot use.
    #[error("byte {offset}: {opcode}: {reason}")]
    Invalid {
        /// Offset of the opcode.
        offset: usize,
        /// The opcode's name.
        opcode: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A reconstructed object is inconsistent (an ndarray whose payload does not match its
    /// shape and dtype, a sparse matrix with bad indices, ...). `context` names it.
    #[error("{context}: {reason}")]
    BadObject {
        /// Which object (`ndarray`, `csc_matrix`, `dict key 'f'`, ...).
        context: String,
        /// What is wrong.
        reason: String,
    },
    /// A resource bound was hit (stack, memo, nesting depth, result size).
    #[error("{what} exceeds the limit of {limit}")]
    Limit {
        /// What grew too large.
        what: &'static str,
        /// The bound.
        limit: usize,
    },
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
}

/// Unpickles `bytes` into a value tree, executing nothing.
///
/// ```
/// // pickle.dumps((None, True, -3, 'x'), protocol=4)
/// let b = b"\x80\x04\x95\x0c\x00\x00\x00\x00\x00\x00\x00(N\x88J\xfd\xff\xff\xff\x8c\x01xt\x94.";
/// let v = rig::pickle::unpickle(b).unwrap();
/// use rig::pickle::Value::*;
/// assert_eq!(v, Tuple(vec![None, Bool(true), Int(-3), Str("x".into())]));
/// ```
pub fn unpickle(bytes: &[u8]) -> Result<Value, PickleError> {
    machine::Machine::new(bytes).run()
}

/// Reads and unpickles a file.
///
/// ```no_run
/// let v = rig::pickle::load_pickle("generic_model.pkl").unwrap();
/// assert!(v.get("v_template").is_some());
/// ```
pub fn load_pickle(path: impl AsRef<std::path::Path>) -> Result<Value, PickleError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| PickleError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    unpickle(&bytes)
}

#[cfg(test)]
mod tests;
