//! The allowed globals and what calling (REDUCE / NEWOBJ) or building (BUILD) them means here.
//!
//! Nothing is looked up or executed: each allowed `module.name` maps to a fixed [`G`] whose
//! behaviour is written out in [`Machine::reduce`] and [`Machine::build`].

use super::array::{numeric_dtype, NdArray};
use super::machine::{Machine, Obj, Tup, V};
use super::PickleError;
use crate::dtype::DType;
use std::rc::Rc;

/// Every `module.name` the unpickler accepts. Anything else is refused.
pub const ALLOWED_GLOBALS: &[&str] = &[
    "numpy.core.multiarray._reconstruct",
    "numpy._core.multiarray._reconstruct",
    "numpy.ndarray",
    "numpy.dtype",
    "numpy.core.numeric._frombuffer",
    "numpy._core.numeric._frombuffer",
    "scipy.sparse.csc.csc_matrix",
    "scipy.sparse._csc.csc_matrix",
    "chumpy.ch.Ch",
    "chumpy.reordering.Select",
    "__builtin__.set",
    "builtins.set",
    "__builtin__.frozenset",
    "builtins.frozenset",
    "__builtin__.object",
    "builtins.object",
    "copy_reg._reconstructor",
    "copyreg._reconstructor",
    "_codecs.encode",
];

/// An allowed global.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum G {
    Reconstruct,
    Ndarray,
    Dtype,
    FromBuffer,
    Csc,
    Ch,
    Select,
    Set,
    FrozenSet,
    Object,
    Reconstructor,
    CodecsEncode,
}

impl G {
    /// The allowed global `module.name`, if it is one.
    pub(crate) fn lookup(module: &str, name: &str) -> Option<G> {
        Some(match (module, name) {
            ("numpy.core.multiarray" | "numpy._core.multiarray", "_reconstruct") => G::Reconstruct,
            ("numpy", "ndarray") => G::Ndarray,
            ("numpy", "dtype") => G::Dtype,
            ("numpy.core.numeric" | "numpy._core.numeric", "_frombuffer") => G::FromBuffer,
            ("scipy.sparse.csc" | "scipy.sparse._csc", "csc_matrix") => G::Csc,
            ("chumpy.ch", "Ch") => G::Ch,
            ("chumpy.reordering", "Select") => G::Select,
            ("__builtin__" | "builtins", "set") => G::Set,
            ("__builtin__" | "builtins", "frozenset") => G::FrozenSet,
            ("__builtin__" | "builtins", "object") => G::Object,
            ("copy_reg" | "copyreg", "_reconstructor") => G::Reconstructor,
            ("_codecs", "encode") => G::CodecsEncode,
            _ => return None,
        })
    }

    /// The normalised `module.name`.
    pub(crate) fn name(self) -> &'static str {
        match self {
            G::Reconstruct => "numpy.core.multiarray._reconstruct",
            G::Ndarray => "numpy.ndarray",
            G::Dtype => "numpy.dtype",
            G::FromBuffer => "numpy.core.numeric._frombuffer",
            G::Csc => "scipy.sparse.csc_matrix",
            G::Ch => "chumpy.ch.Ch",
            G::Select => "chumpy.reordering.Select",
            G::Set => "builtins.set",
            G::FrozenSet => "builtins.frozenset",
            G::Object => "builtins.object",
            G::Reconstructor => "copyreg._reconstructor",
            G::CodecsEncode => "_codecs.encode",
        }
    }

    /// Whether this is a class whose instances are built from a state (NEWOBJ + BUILD).
    fn is_state_class(self) -> bool {
        matches!(self, G::Csc | G::Ch | G::Select)
    }
}

/// Parses numpy's byte-order character: `Some(true)` for big-endian.
fn byte_order(c: &str) -> Option<bool> {
    match c {
        "<" | "|" | "=" => Some(false),
        ">" => Some(true),
        _ => None,
    }
}

impl Machine<'_> {
    fn invalid(&self, opcode: &'static str, reason: impl Into<String>) -> PickleError {
        PickleError::Invalid {
            offset: self.op_offset,
            opcode,
            reason: reason.into(),
        }
    }

    fn shape_of(&self, opcode: &'static str, v: &V) -> Result<Vec<usize>, PickleError> {
        let items: Vec<V> = match v {
            V::Tuple(t) if t.len() <= 64 => t.to_vec(),
            V::Obj(id) => match self.obj(*id) {
                Obj::List(l) if l.len() <= 64 => l.clone(),
                _ => return Err(self.invalid(opcode, "array shape is not a tuple")),
            },
            V::Int(n) => vec![V::Int(*n)],
            _ => return Err(self.invalid(opcode, "array shape is not a tuple")),
        };
        items
            .iter()
            .map(|d| match d {
                V::Int(n) if *n >= 0 => Ok(*n as usize),
                _ => Err(self.invalid(opcode, "array dimension is not a non-negative int")),
            })
            .collect()
    }

    fn dtype_of(&self, opcode: &'static str, v: &V) -> Result<(DType, bool), PickleError> {
        match v {
            V::Obj(id) => match self.obj(*id) {
                Obj::Dtype { ty, big_endian } => Ok((*ty, *big_endian)),
                _ => Err(self.invalid(opcode, "expected a numpy dtype")),
            },
            _ => Err(self.invalid(opcode, "expected a numpy dtype")),
        }
    }

    /// `callable(*args)` for an allowed callable; returns the new value.
    pub(crate) fn reduce(&mut self, callable: V, args: V) -> Result<V, PickleError> {
        const OP: &str = "REDUCE";
        let g = match callable {
            V::Global(g) => g,
            _ => return Err(self.invalid(OP, "the callable is not an allowed global")),
        };
        let args: Rc<Tup> = match args {
            V::Tuple(t) => t,
            _ => return Err(self.invalid(OP, "the arguments are not a tuple")),
        };
        match g {
            G::Reconstruct => {
                // _reconstruct(numpy.ndarray, (0,), b'b'): an empty array, filled by BUILD.
                if args.first() != Some(&V::Global(G::Ndarray)) {
                    return Err(
                        self.invalid(OP, "_reconstruct of a class other than numpy.ndarray")
                    );
                }
                Ok(self.alloc(Obj::PendingArray))
            }
            G::Dtype => {
                let name = args
                    .first()
                    .and_then(|a| self.text(a))
                    .ok_or_else(|| self.invalid(OP, "numpy.dtype expects a type name string"))?;
                let parsed = numeric_dtype(&name);
                let (ty, big) = parsed.ok_or_else(|| PickleError::BadObject {
                    context: "numpy.dtype".into(),
                    reason: format!(
                        "dtype {name:?} is not supported (only bool, integers, floats)"
                    ),
                })?;
                Ok(self.alloc(Obj::Dtype {
                    ty,
                    big_endian: big,
                }))
            }
            G::FromBuffer => {
                // _frombuffer(buffer, dtype, shape, order)
                if args.len() != 4 {
                    return Err(self.invalid(OP, "_frombuffer expects 4 arguments"));
                }
                let buf = match &args[0] {
                    V::Bytes(b) | V::Str2(b) => b.clone(),
                    _ => return Err(self.invalid(OP, "_frombuffer buffer is not bytes")),
                };
                let (ty, big) = self.dtype_of(OP, &args[1])?;
                let shape = self.shape_of(OP, &args[2])?;
                let fortran = match self.text(&args[3]).as_deref() {
                    Some("C") => false,
                    Some("F") => true,
                    _ => return Err(self.invalid(OP, "_frombuffer order is not 'C' or 'F'")),
                };
                self.charge_bytes(buf.len())?;
                let a = NdArray::from_payload(ty, shape, big, fortran, buf.to_vec())?;
                Ok(self.alloc(Obj::Array(a)))
            }
            G::CodecsEncode => {
                let enc = args.get(1).and_then(|a| self.text(a));
                if !matches!(enc.as_deref(), Some("latin1" | "latin-1" | "iso-8859-1")) {
                    return Err(self.invalid(
                        OP,
                        format!("_codecs.encode with codec {enc:?}; only latin1 is accepted"),
                    ));
                }
                let s = match args.first() {
                    Some(V::Str(s)) => s.clone(),
                    _ => return Err(self.invalid(OP, "_codecs.encode of a non-string")),
                };
                let mut out = Vec::with_capacity(s.len());
                for c in s.chars() {
                    let cp = c as u32;
                    if cp > 0xFF {
                        return Err(self.invalid(OP, format!("character U+{cp:04X} is not latin1")));
                    }
                    out.push(cp as u8);
                }
                self.charge_bytes(out.len())?;
                Ok(V::Bytes(out.into()))
            }
            G::Set | G::FrozenSet => {
                let items = match args.first() {
                    None => Vec::new(),
                    Some(V::Obj(id)) => match self.obj(*id) {
                        Obj::List(l) => l.clone(),
                        Obj::Set(s) => s.clone(),
                        _ => return Err(self.invalid(OP, "set() of a non-list")),
                    },
                    Some(V::Tuple(t)) => t.to_vec(),
                    Some(_) => return Err(self.invalid(OP, "set() of a non-list")),
                };
                self.charge_copies(items.len())?;
                Ok(self.alloc(Obj::Set(items)))
            }
            G::Reconstructor => {
                // copyreg._reconstructor(cls, object, None): object.__new__(cls).
                match (args.first(), args.get(1), args.get(2)) {
                    (Some(V::Global(c)), Some(V::Global(G::Object)), Some(V::None) | None)
                        if c.is_state_class() =>
                    {
                        Ok(self.alloc(Obj::Instance {
                            class: *c,
                            state: None,
                        }))
                    }
                    _ => Err(self.invalid(
                        OP,
                        "copyreg._reconstructor is accepted only as (allowed class, object, None)",
                    )),
                }
            }
            c if c.is_state_class() => {
                if !args.is_empty() {
                    return Err(self.invalid(
                        OP,
                        format!(
                            "{} called with arguments; only state-built objects are supported",
                            c.name()
                        ),
                    ));
                }
                Ok(self.alloc(Obj::Instance {
                    class: c,
                    state: None,
                }))
            }
            other => Err(self.invalid(OP, format!("{} is not callable here", other.name()))),
        }
    }

    /// `cls.__new__(cls, *args)` for NEWOBJ / NEWOBJ_EX.
    pub(crate) fn newobj(&mut self, cls: V, opcode: &'static str) -> Result<V, PickleError> {
        match cls {
            V::Global(c) if c.is_state_class() => Ok(self.alloc(Obj::Instance {
                class: c,
                state: None,
            })),
            V::Global(G::Set) => Ok(self.alloc(Obj::Set(Vec::new()))),
            V::Global(c) => {
                Err(self.invalid(opcode, format!("{} cannot be instantiated", c.name())))
            }
            _ => Err(self.invalid(opcode, "the class is not an allowed global")),
        }
    }

    /// `obj.__setstate__(state)` for BUILD.
    pub(crate) fn build(&mut self, target: &V, state: V) -> Result<(), PickleError> {
        const OP: &str = "BUILD";
        let id = match target {
            V::Obj(id) => *id,
            _ => return Err(self.invalid(OP, "BUILD on a value that has no state")),
        };
        match self.obj(id).clone_kind() {
            Kind::PendingArray => {
                // (version, shape, dtype, is_fortran, rawdata), version optional.
                let st: Rc<Tup> = match &state {
                    V::Tuple(t) => t.clone(),
                    _ => return Err(self.invalid(OP, "ndarray state is not a tuple")),
                };
                let st = match st.len() {
                    5 => &st[1..],
                    4 => &st[..],
                    n => return Err(self.invalid(OP, format!("ndarray state has {n} items"))),
                };
                let shape = self.shape_of(OP, &st[0])?;
                let (ty, big) = self.dtype_of(OP, &st[1])?;
                let fortran = match &st[2] {
                    V::Bool(b) => *b,
                    V::Int(i) => *i != 0,
                    _ => return Err(self.invalid(OP, "ndarray fortran flag is not a bool")),
                };
                let raw = match &st[3] {
                    V::Bytes(b) | V::Str2(b) => b.clone(),
                    V::Str(_) => {
                        return Err(self.invalid(
                            OP,
                            "ndarray payload is a unicode string (load bytes as latin1)",
                        ));
                    }
                    V::Obj(_) => {
                        return Err(PickleError::BadObject {
                            context: "ndarray".into(),
                            reason: "object arrays (payload as a list) are not supported".into(),
                        });
                    }
                    _ => return Err(self.invalid(OP, "ndarray payload is not bytes")),
                };
                self.charge_bytes(raw.len())?;
                let a = NdArray::from_payload(ty, shape, big, fortran, raw.to_vec())?;
                *self.obj_mut(id) = Obj::Array(a);
                Ok(())
            }
            Kind::Dtype => {
                // (version, byteorder, subarray, names, fields, elsize, alignment, flags[, meta])
                let st: Rc<Tup> = match &state {
                    V::Tuple(t) if t.len() >= 2 => t.clone(),
                    _ => return Err(self.invalid(OP, "dtype state is not a tuple")),
                };
                let order = self.text(&st[1]).unwrap_or_default();
                let big = byte_order(&order)
                    .ok_or_else(|| self.invalid(OP, format!("dtype byte order {order:?}")))?;
                if st.iter().skip(2).take(3).any(|v| *v != V::None) {
                    return Err(PickleError::BadObject {
                        context: "numpy.dtype".into(),
                        reason: "structured or sub-array dtypes are not supported".into(),
                    });
                }
                if let Obj::Dtype { big_endian, .. } = self.obj_mut(id) {
                    *big_endian = big;
                }
                Ok(())
            }
            Kind::Instance => {
                // state, or (state, slotstate): dict items merged.
                let merged = match &state {
                    V::Tuple(t) if t.len() == 2 => {
                        let mut items = Vec::new();
                        for part in t.iter() {
                            match part {
                                V::None => {}
                                V::Obj(d) => match self.obj(*d) {
                                    Obj::Dict(dict) => {
                                        items.extend(dict.items.iter().cloned());
                                    }
                                    _ => return Err(self.invalid(OP, "object state is not a dict")),
                                },
                                _ => return Err(self.invalid(OP, "object state is not a dict")),
                            }
                        }
                        self.charge_copies(items.len())?;
                        self.new_dict(items)
                    }
                    other => other.clone(),
                };
                if let Obj::Instance { state, .. } = self.obj_mut(id) {
                    *state = Some(merged);
                }
                Ok(())
            }
            Kind::Other => Err(self.invalid(OP, "BUILD on a value that has no state")),
        }
    }
}

/// The kind of an arena object, copied out so the arena can be borrowed mutably afterwards.
pub(crate) enum Kind {
    PendingArray,
    Dtype,
    Instance,
    Other,
}

impl Obj {
    pub(crate) fn clone_kind(&self) -> Kind {
        match self {
            Obj::PendingArray => Kind::PendingArray,
            Obj::Dtype { .. } => Kind::Dtype,
            Obj::Instance { .. } => Kind::Instance,
            _ => Kind::Other,
        }
    }
}
