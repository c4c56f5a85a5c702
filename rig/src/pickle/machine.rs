//! The pickle virtual machine: opcodes, stack, marks, memo, and the final conversion of its
//! objects into a [`Value`] tree.

use super::array::{NdArray, SparseCsc};
use super::globals::G;
use super::{PickleError, Value};
use std::collections::HashMap;
use std::rc::Rc;

/// Nesting depth of the result beyond which a pickle is refused.
const MAX_DEPTH: usize = 200;
/// Dict keys longer than this are not de-duplicated (so SETITEM never hashes a huge key).
const MAX_INDEXED_KEY: usize = 256;
/// Highest pickle protocol understood.
const MAX_PROTOCOL: u8 = 5;

/// A value on the machine's stack. Mutable containers and objects live in the arena and are
/// shared by index (so memo references see later mutations, as in Python); immutable payloads
/// are reference counted so a memo GET never copies them.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum V {
    None,
    Bool(bool),
    Int(i64),
    Float(f64),
    /// Python 3 `str`.
    Str(Rc<str>),
    /// Python 2 `str` (STRING / BINSTRING / SHORT_BINSTRING): raw bytes, latin1 text.
    Str2(Rc<[u8]>),
    Bytes(Rc<[u8]>),
    Tuple(Rc<Tup>),
    Obj(usize),
    Global(G),
}

/// A tuple's items and its nesting depth in tuples (bounded at creation, so dropping nested
/// tuples never recurses deeply).
#[derive(Debug, PartialEq)]
pub(crate) struct Tup {
    items: Vec<V>,
    depth: usize,
}

impl std::ops::Deref for Tup {
    type Target = [V];
    fn deref(&self) -> &[V] {
        &self.items
    }
}

/// A hashable form of a dict key, so SETITEM replaces in O(1).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum HKey {
    None,
    Int(i64),
    Float(u64),
    Text(String),
    Bytes(Vec<u8>),
}

#[derive(Debug, Default)]
pub(crate) struct Dict {
    pub(crate) items: Vec<(V, V)>,
    index: HashMap<HKey, usize>,
}

/// An object in the arena.
#[derive(Debug)]
pub(crate) enum Obj {
    List(Vec<V>),
    Dict(Dict),
    Set(Vec<V>),
    /// An ndarray made by `_reconstruct`, waiting for its BUILD.
    PendingArray,
    Array(NdArray),
    Dtype {
        ty: crate::dtype::DType,
        big_endian: bool,
    },
    /// An instance of an allowed class (scipy csc, chumpy) with its state once built.
    Instance {
        class: G,
        state: Option<V>,
    },
}

pub(crate) struct Machine<'a> {
    input: &'a [u8],
    pos: usize,
    /// Offset of the opcode being executed (for errors).
    pub(crate) op_offset: usize,
    stack: Vec<V>,
    marks: Vec<usize>,
    memo: HashMap<u64, V>,
    arena: Vec<Obj>,
    /// Array bytes copied so far, and the bound.
    bytes_used: usize,
    bytes_limit: usize,
    /// Nodes of the result built so far, and the bound.
    nodes_used: usize,
    nodes_limit: usize,
    /// Values copied between containers so far (bounded by `nodes_limit`).
    copies_used: usize,
}

fn latin1(b: &[u8]) -> String {
    b.iter().map(|&c| char::from(c)).collect()
}

impl<'a> Machine<'a> {
    pub(crate) fn new(input: &'a [u8]) -> Self {
        Machine {
            input,
            pos: 0,
            op_offset: 0,
            stack: Vec::new(),
            marks: Vec::new(),
            memo: HashMap::new(),
            arena: Vec::new(),
            bytes_used: 0,
            bytes_limit: input.len().saturating_mul(4).saturating_add(1 << 20),
            nodes_used: 0,
            nodes_limit: input.len().saturating_mul(4).saturating_add(1024),
            copies_used: 0,
        }
    }

    /// A tuple of `items`; refused beyond the nesting bound.
    pub(crate) fn tuple(&self, items: Vec<V>) -> Result<V, PickleError> {
        let inner = items
            .iter()
            .map(|v| match v {
                V::Tuple(t) => t.depth,
                _ => 0,
            })
            .max()
            .unwrap_or(0);
        if inner >= MAX_DEPTH {
            return Err(PickleError::Limit {
                what: "nesting depth",
                limit: MAX_DEPTH,
            });
        }
        Ok(V::Tuple(Rc::new(Tup {
            items,
            depth: inner + 1,
        })))
    }

    /// Counts `n` values copied between containers against the bound (a memo entry may be
    /// copied many times; this keeps the work linear in the input).
    pub(crate) fn charge_copies(&mut self, n: usize) -> Result<(), PickleError> {
        self.copies_used = self.copies_used.saturating_add(n);
        if self.copies_used > self.nodes_limit {
            return Err(PickleError::Limit {
                what: "values copied between containers",
                limit: self.nodes_limit,
            });
        }
        Ok(())
    }

    pub(crate) fn obj(&self, id: usize) -> &Obj {
        &self.arena[id]
    }

    pub(crate) fn obj_mut(&mut self, id: usize) -> &mut Obj {
        &mut self.arena[id]
    }

    pub(crate) fn alloc(&mut self, o: Obj) -> V {
        self.arena.push(o);
        V::Obj(self.arena.len() - 1)
    }

    pub(crate) fn new_dict(&mut self, items: Vec<(V, V)>) -> V {
        let mut d = Dict::default();
        for (k, v) in items {
            self.dict_insert(&mut d, k, v);
        }
        self.alloc(Obj::Dict(d))
    }

    fn hkey(&self, k: &V) -> Option<HKey> {
        Some(match k {
            V::None => HKey::None,
            V::Bool(b) => HKey::Int(i64::from(*b)),
            V::Int(i) => HKey::Int(*i),
            V::Float(f) => HKey::Float(f.to_bits()),
            V::Str(s) if s.len() <= MAX_INDEXED_KEY => HKey::Text(s.to_string()),
            V::Str2(b) if b.len() <= MAX_INDEXED_KEY => HKey::Text(latin1(b)),
            V::Bytes(b) if b.len() <= MAX_INDEXED_KEY => HKey::Bytes(b.to_vec()),
            _ => return None,
        })
    }

    fn dict_insert(&self, d: &mut Dict, k: V, v: V) {
        match self.hkey(&k) {
            Some(h) => {
                if let Some(&i) = d.index.get(&h) {
                    d.items[i].1 = v;
                } else {
                    d.index.insert(h, d.items.len());
                    d.items.push((k, v));
                }
            }
            None => d.items.push((k, v)),
        }
    }

    /// The text of a string value (Python 2 strings as latin1).
    pub(crate) fn text(&self, v: &V) -> Option<String> {
        match v {
            V::Str(s) => Some(s.to_string()),
            V::Str2(b) | V::Bytes(b) => Some(latin1(b)),
            _ => None,
        }
    }

    /// Counts `n` bytes of array payload against the bound.
    pub(crate) fn charge_bytes(&mut self, n: usize) -> Result<(), PickleError> {
        self.bytes_used = self.bytes_used.saturating_add(n);
        if self.bytes_used > self.bytes_limit {
            return Err(PickleError::Limit {
                what: "array bytes of the result",
                limit: self.bytes_limit,
            });
        }
        Ok(())
    }

    fn err(&self, opcode: &'static str, reason: impl Into<String>) -> PickleError {
        PickleError::Invalid {
            offset: self.op_offset,
            opcode,
            reason: reason.into(),
        }
    }

    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], PickleError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.input.len());
        match end {
            Some(e) => {
                let s = &self.input[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err(PickleError::Truncated {
                offset: self.op_offset,
                what,
            }),
        }
    }

    fn u8(&mut self, what: &'static str) -> Result<u8, PickleError> {
        Ok(self.take(1, what)?[0])
    }

    fn u16(&mut self, what: &'static str) -> Result<u16, PickleError> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, PickleError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self, what: &'static str) -> Result<u64, PickleError> {
        let b = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    /// Reads `declared` bytes after checking that many remain.
    fn counted(&mut self, declared: u64, opcode: &'static str) -> Result<&'a [u8], PickleError> {
        let remaining = (self.input.len() - self.pos) as u64;
        if declared > remaining {
            return Err(PickleError::DeclaredLength {
                offset: self.op_offset,
                opcode,
                declared,
                remaining,
            });
        }
        self.take(declared as usize, opcode)
    }

    fn line(&mut self, what: &'static str) -> Result<&'a [u8], PickleError> {
        let rest = &self.input[self.pos..];
        match rest.iter().position(|&b| b == b'\n') {
            Some(i) => {
                self.pos += i + 1;
                Ok(&rest[..i])
            }
            None => Err(PickleError::Truncated {
                offset: self.op_offset,
                what,
            }),
        }
    }

    fn line_str(&mut self, what: &'static str) -> Result<&'a str, PickleError> {
        let l = self.line(what)?;
        let l = l.strip_suffix(b"\r").unwrap_or(l);
        std::str::from_utf8(l).map_err(|_| self.err(what, "line is not ASCII"))
    }

    fn pop(&mut self, opcode: &'static str) -> Result<V, PickleError> {
        let floor = self.marks.last().copied().unwrap_or(0);
        if self.stack.len() <= floor {
            return Err(self.err(opcode, "stack underflow"));
        }
        self.stack
            .pop()
            .ok_or_else(|| self.err(opcode, "stack underflow"))
    }

    fn top(&self, opcode: &'static str) -> Result<&V, PickleError> {
        let floor = self.marks.last().copied().unwrap_or(0);
        if self.stack.len() <= floor {
            return Err(self.err(opcode, "stack underflow"));
        }
        self.stack
            .last()
            .ok_or_else(|| self.err(opcode, "stack underflow"))
    }

    fn pop_mark(&mut self, opcode: &'static str) -> Result<Vec<V>, PickleError> {
        let m = self
            .marks
            .pop()
            .ok_or_else(|| self.err(opcode, "no MARK on the stack"))?;
        Ok(self.stack.split_off(m))
    }

    fn top_obj(&self, opcode: &'static str) -> Result<usize, PickleError> {
        match self.top(opcode)? {
            V::Obj(id) => Ok(*id),
            _ => Err(self.err(opcode, "target is not a container")),
        }
    }

    fn global(&self, module: &str, name: &str) -> Result<V, PickleError> {
        G::lookup(module, name)
            .map(V::Global)
            .ok_or_else(|| PickleError::ForbiddenGlobal {
                offset: self.op_offset,
                module: module.to_string(),
                name: name.to_string(),
            })
    }

    fn memo_put(&mut self, key: u64) -> Result<(), PickleError> {
        let v = self.top("PUT")?.clone();
        self.memo.insert(key, v);
        Ok(())
    }

    fn memo_get(&mut self, key: u64, opcode: &'static str) -> Result<(), PickleError> {
        let v = self
            .memo
            .get(&key)
            .cloned()
            .ok_or_else(|| self.err(opcode, format!("memo entry {key} does not exist")))?;
        self.stack.push(v);
        Ok(())
    }

    fn push_long(&mut self, b: &[u8], opcode: &'static str) -> Result<(), PickleError> {
        let neg = b.last().is_some_and(|&x| x & 0x80 != 0);
        let fill = if neg { 0xFF } else { 0 };
        if b.len() > 8 && b[8..].iter().any(|&x| x != fill) {
            return Err(self.err(opcode, "integer does not fit in 64 bits"));
        }
        let mut a = [fill; 8];
        let n = b.len().min(8);
        a[..n].copy_from_slice(&b[..n]);
        let v = i64::from_le_bytes(a);
        if b.len() > 8 && ((v < 0) != neg) {
            return Err(self.err(opcode, "integer does not fit in 64 bits"));
        }
        self.stack.push(V::Int(v));
        Ok(())
    }

    fn text_int(&self, s: &str, opcode: &'static str) -> Result<i64, PickleError> {
        let t = s.trim().trim_end_matches('L');
        t.parse::<i64>()
            .map_err(|_| self.err(opcode, format!("{s:?} is not a 64-bit integer")))
    }

    /// Runs until STOP and returns the resolved result.
    pub(crate) fn run(mut self) -> Result<Value, PickleError> {
        loop {
            self.op_offset = self.pos;
            let op = match self.input.get(self.pos) {
                Some(&b) => b,
                None => {
                    return Err(PickleError::Truncated {
                        offset: self.pos,
                        what: "the opcode stream (no STOP)",
                    });
                }
            };
            self.pos += 1;
            if op == b'.' {
                let v = self.pop("STOP")?;
                return self.resolve(&v, 0);
            }
            let known = self.stack_op(op)?
                || self.scalar_op(op)?
                || self.bytes_op(op)?
                || self.container_op(op)?
                || self.object_op(op)?
                || self.memo_op(op)?;
            if !known {
                return Err(self.unsupported(op));
            }
        }
    }

    /// The stack and framing opcodes: PROTO, FRAME, MARK, POP, POP_MARK, DUP. Returns whether `op` is one of them.
    fn stack_op(&mut self, op: u8) -> Result<bool, PickleError> {
        match op {
            0x80 => {
                let p = self.u8("PROTO")?;
                if p > MAX_PROTOCOL {
                    return Err(PickleError::Unsupported {
                        offset: self.op_offset,
                        opcode: "PROTO".into(),
                        reason: "protocol above 5",
                    });
                }
            }
            0x95 => {
                // FRAME: a length hint; the framed opcodes follow inline.
                let n = self.u64("FRAME")?;
                let remaining = (self.input.len() - self.pos) as u64;
                if n > remaining {
                    return Err(PickleError::DeclaredLength {
                        offset: self.op_offset,
                        opcode: "FRAME",
                        declared: n,
                        remaining,
                    });
                }
            }
            b'(' => self.marks.push(self.stack.len()),
            b'0' => {
                if self.marks.last() == Some(&self.stack.len()) {
                    self.marks.pop();
                } else {
                    self.pop("POP")?;
                }
            }
            b'1' => {
                self.pop_mark("POP_MARK")?;
            }
            b'2' => {
                let v = self.top("DUP")?.clone();
                self.stack.push(v);
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The opcodes that push a scalar: None, booleans, integers and floats. Returns whether `op` is one of them.
    fn scalar_op(&mut self, op: u8) -> Result<bool, PickleError> {
        match op {
            b'N' => self.stack.push(V::None),
            0x88 => self.stack.push(V::Bool(true)),
            0x89 => self.stack.push(V::Bool(false)),
            b'J' => {
                let v = self.u32("BININT")? as i32;
                self.stack.push(V::Int(i64::from(v)));
            }
            b'K' => {
                let v = self.u8("BININT1")?;
                self.stack.push(V::Int(i64::from(v)));
            }
            b'M' => {
                let v = self.u16("BININT2")?;
                self.stack.push(V::Int(i64::from(v)));
            }
            0x8a => {
                let n = self.u8("LONG1")?;
                let b = self.counted(u64::from(n), "LONG1")?;
                self.push_long(b, "LONG1")?;
            }
            0x8b => {
                let n = self.u32("LONG4")? as i32;
                if n < 0 {
                    return Err(self.err("LONG4", "negative length"));
                }
                let b = self.counted(n as u64, "LONG4")?;
                self.push_long(b, "LONG4")?;
            }
            b'I' => {
                let s = self.line_str("INT")?;
                let v = match s {
                    "01" => V::Bool(true),
                    "00" => V::Bool(false),
                    _ => V::Int(self.text_int(s, "INT")?),
                };
                self.stack.push(v);
            }
            b'L' => {
                let s = self.line_str("LONG")?;
                let v = self.text_int(s, "LONG")?;
                self.stack.push(V::Int(v));
            }
            b'G' => {
                let b = self.take(8, "BINFLOAT")?;
                let mut a = [0u8; 8];
                a.copy_from_slice(b);
                self.stack.push(V::Float(f64::from_be_bytes(a)));
            }
            b'F' => {
                let s = self.line_str("FLOAT")?;
                let v: f64 = s
                    .trim()
                    .parse()
                    .map_err(|_| self.err("FLOAT", format!("{s:?} is not a float")))?;
                self.stack.push(V::Float(v));
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The opcodes that push a string or bytes, and READONLY_BUFFER (a no-op on its operand). Returns whether `op` is one of them.
    fn bytes_op(&mut self, op: u8) -> Result<bool, PickleError> {
        match op {
            b'S' => {
                let l = self.line("STRING")?;
                let l = l.strip_suffix(b"\r").unwrap_or(l);
                let b = decode_py_string_literal(l)
                    .ok_or_else(|| self.err("STRING", "malformed string literal"))?;
                self.stack.push(V::Str2(b.into()));
            }
            b'T' => {
                let n = self.u32("BINSTRING")? as i32;
                if n < 0 {
                    return Err(self.err("BINSTRING", "negative length"));
                }
                let b = self.counted(n as u64, "BINSTRING")?;
                self.stack.push(V::Str2(b.into()));
            }
            b'U' => {
                let n = self.u8("SHORT_BINSTRING")?;
                let b = self.counted(u64::from(n), "SHORT_BINSTRING")?;
                self.stack.push(V::Str2(b.into()));
            }
            b'V' => {
                let l = self.line("UNICODE")?;
                let s = decode_raw_unicode_escape(l)
                    .ok_or_else(|| self.err("UNICODE", "malformed raw-unicode-escape"))?;
                self.stack.push(V::Str(s.into()));
            }
            b'X' | 0x8c | 0x8d => {
                let (name, n) = match op {
                    b'X' => ("BINUNICODE", u64::from(self.u32("BINUNICODE")?)),
                    0x8c => ("SHORT_BINUNICODE", u64::from(self.u8("SHORT_BINUNICODE")?)),
                    _ => ("BINUNICODE8", self.u64("BINUNICODE8")?),
                };
                let b = self.counted(n, name)?;
                let s = std::str::from_utf8(b).map_err(|_| self.err(name, "invalid UTF-8"))?;
                self.stack.push(V::Str(s.into()));
            }
            b'B' | b'C' | 0x8e | 0x96 => {
                let (name, n) = match op {
                    b'B' => ("BINBYTES", u64::from(self.u32("BINBYTES")?)),
                    b'C' => ("SHORT_BINBYTES", u64::from(self.u8("SHORT_BINBYTES")?)),
                    0x8e => ("BINBYTES8", self.u64("BINBYTES8")?),
                    _ => ("BYTEARRAY8", self.u64("BYTEARRAY8")?),
                };
                let b = self.counted(n, name)?;
                self.stack.push(V::Bytes(b.into()));
            }
            0x98 => {
                self.top("READONLY_BUFFER")?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The opcodes that build or fill tuples, lists, dicts and sets. Returns whether `op` is one of them.
    fn container_op(&mut self, op: u8) -> Result<bool, PickleError> {
        match op {
            b')' => {
                let t = self.tuple(Vec::new())?;
                self.stack.push(t);
            }
            b't' => {
                let items = self.pop_mark("TUPLE")?;
                let t = self.tuple(items)?;
                self.stack.push(t);
            }
            0x85..=0x87 => {
                let n = usize::from(op - 0x84);
                let name = ["TUPLE1", "TUPLE2", "TUPLE3"][n - 1];
                let mut items = Vec::with_capacity(n);
                for _ in 0..n {
                    items.push(self.pop(name)?);
                }
                items.reverse();
                let t = self.tuple(items)?;
                self.stack.push(t);
            }
            b']' => {
                let v = self.alloc(Obj::List(Vec::new()));
                self.stack.push(v);
            }
            b'l' => {
                let items = self.pop_mark("LIST")?;
                let v = self.alloc(Obj::List(items));
                self.stack.push(v);
            }
            b'}' => {
                let v = self.alloc(Obj::Dict(Dict::default()));
                self.stack.push(v);
            }
            b'd' => {
                let items = self.pop_mark("DICT")?;
                if items.len() % 2 != 0 {
                    return Err(self.err("DICT", "odd number of items"));
                }
                let mut pairs = Vec::with_capacity(items.len() / 2);
                let mut it = items.into_iter();
                while let (Some(k), Some(v)) = (it.next(), it.next()) {
                    pairs.push((k, v));
                }
                let v = self.new_dict(pairs);
                self.stack.push(v);
            }
            0x8f => {
                let v = self.alloc(Obj::Set(Vec::new()));
                self.stack.push(v);
            }
            0x91 => {
                let items = self.pop_mark("FROZENSET")?;
                let v = self.alloc(Obj::Set(items));
                self.stack.push(v);
            }
            b'a' => {
                let v = self.pop("APPEND")?;
                let id = self.top_obj("APPEND")?;
                match self.obj_mut(id) {
                    Obj::List(l) => l.push(v),
                    _ => return Err(self.err("APPEND", "target is not a list")),
                }
            }
            b'e' => {
                let items = self.pop_mark("APPENDS")?;
                let id = self.top_obj("APPENDS")?;
                match self.obj_mut(id) {
                    Obj::List(l) => l.extend(items),
                    _ => return Err(self.err("APPENDS", "target is not a list")),
                }
            }
            0x90 => {
                let items = self.pop_mark("ADDITEMS")?;
                let id = self.top_obj("ADDITEMS")?;
                match self.obj_mut(id) {
                    Obj::Set(s) => s.extend(items),
                    _ => return Err(self.err("ADDITEMS", "target is not a set")),
                }
            }
            b's' => {
                let v = self.pop("SETITEM")?;
                let k = self.pop("SETITEM")?;
                self.setitems("SETITEM", vec![(k, v)])?;
            }
            b'u' => {
                let items = self.pop_mark("SETITEMS")?;
                if items.len() % 2 != 0 {
                    return Err(self.err("SETITEMS", "odd number of items"));
                }
                let mut pairs = Vec::with_capacity(items.len() / 2);
                let mut it = items.into_iter();
                while let (Some(k), Some(v)) = (it.next(), it.next()) {
                    pairs.push((k, v));
                }
                self.setitems("SETITEMS", pairs)?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The opcodes that name a global, call one or build an object. Returns whether `op` is one of them.
    fn object_op(&mut self, op: u8) -> Result<bool, PickleError> {
        match op {
            b'c' => {
                let module = self.line_str("GLOBAL")?.to_string();
                let name = self.line_str("GLOBAL")?.to_string();
                let g = self.global(&module, &name)?;
                self.stack.push(g);
            }
            0x93 => {
                let name = self.pop("STACK_GLOBAL")?;
                let module = self.pop("STACK_GLOBAL")?;
                let (m, n) = match (&module, &name) {
                    (V::Str(m), V::Str(n)) => (m.to_string(), n.to_string()),
                    _ => return Err(self.err("STACK_GLOBAL", "module and name must be str")),
                };
                let g = self.global(&m, &n)?;
                self.stack.push(g);
            }
            b'R' => {
                let args = self.pop("REDUCE")?;
                let callable = self.pop("REDUCE")?;
                let v = self.reduce(callable, args)?;
                self.stack.push(v);
            }
            0x81 => {
                let _args = self.pop("NEWOBJ")?;
                let cls = self.pop("NEWOBJ")?;
                let v = self.newobj(cls, "NEWOBJ")?;
                self.stack.push(v);
            }
            0x92 => {
                let _kwargs = self.pop("NEWOBJ_EX")?;
                let _args = self.pop("NEWOBJ_EX")?;
                let cls = self.pop("NEWOBJ_EX")?;
                let v = self.newobj(cls, "NEWOBJ_EX")?;
                self.stack.push(v);
            }
            b'i' => {
                let module = self.line_str("INST")?.to_string();
                let name = self.line_str("INST")?.to_string();
                let g = self.global(&module, &name)?;
                let args = self.pop_mark("INST")?;
                let args = self.tuple(args)?;
                let v = self.reduce(g, args)?;
                self.stack.push(v);
            }
            b'o' => {
                let mut items = self.pop_mark("OBJ")?;
                if items.is_empty() {
                    return Err(self.err("OBJ", "no class"));
                }
                let cls = items.remove(0);
                let args = self.tuple(items)?;
                let v = self.reduce(cls, args)?;
                self.stack.push(v);
            }
            b'b' => {
                let state = self.pop("BUILD")?;
                let target = self.top("BUILD")?.clone();
                self.build(&target, state)?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The memo opcodes: PUT, BINPUT, LONG_BINPUT, MEMOIZE, GET, BINGET, LONG_BINGET. Returns whether `op` is one of them.
    fn memo_op(&mut self, op: u8) -> Result<bool, PickleError> {
        match op {
            b'p' => {
                let s = self.line_str("PUT")?;
                let k = self.text_int(s, "PUT")?;
                self.memo_put(k as u64)?;
            }
            b'q' => {
                let k = self.u8("BINPUT")?;
                self.memo_put(u64::from(k))?;
            }
            b'r' => {
                let k = self.u32("LONG_BINPUT")?;
                self.memo_put(u64::from(k))?;
            }
            0x94 => {
                let k = self.memo.len() as u64;
                self.memo_put(k)?;
            }
            b'g' => {
                let s = self.line_str("GET")?;
                let k = self.text_int(s, "GET")?;
                self.memo_get(k as u64, "GET")?;
            }
            b'h' => {
                let k = self.u8("BINGET")?;
                self.memo_get(u64::from(k), "BINGET")?;
            }
            b'j' => {
                let k = self.u32("LONG_BINGET")?;
                self.memo_get(u64::from(k), "LONG_BINGET")?;
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The error for an opcode this reader does not run: out-of-band buffers, persistent ids,
    /// the extension registry and unknown opcodes.
    fn unsupported(&self, op: u8) -> PickleError {
        let (opcode, reason) = match op {
            0x97 => (
                "NEXT_BUFFER".into(),
                "out-of-band buffers are not available",
            ),
            b'P' | b'Q' => (
                if op == b'P' { "PERSID" } else { "BINPERSID" }.into(),
                "persistent ids are not supported",
            ),
            0x82..=0x84 => (
                format!("EXT{}", [1, 2, 4][usize::from(op - 0x82)]),
                "the extension registry is not supported",
            ),
            other => (format!("0x{other:02x}"), "unknown opcode"),
        };
        PickleError::Unsupported {
            offset: self.op_offset,
            opcode,
            reason,
        }
    }

    fn setitems(&mut self, opcode: &'static str, pairs: Vec<(V, V)>) -> Result<(), PickleError> {
        let id = self.top_obj(opcode)?;
        let mut d = match std::mem::replace(self.obj_mut(id), Obj::List(Vec::new())) {
            Obj::Dict(d) => d,
            other => {
                *self.obj_mut(id) = other;
                return Err(self.err(opcode, "target is not a dict"));
            }
        };
        for (k, v) in pairs {
            self.dict_insert(&mut d, k, v);
        }
        *self.obj_mut(id) = Obj::Dict(d);
        Ok(())
    }

    fn node(&mut self) -> Result<(), PickleError> {
        self.nodes_used += 1;
        if self.nodes_used > self.nodes_limit {
            return Err(PickleError::Limit {
                what: "values in the result",
                limit: self.nodes_limit,
            });
        }
        Ok(())
    }

    fn resolve_all(&mut self, items: &[V], depth: usize) -> Result<Vec<Value>, PickleError> {
        items.iter().map(|v| self.resolve(v, depth + 1)).collect()
    }

    /// Converts a machine value into the public tree (bounded depth and size).
    fn resolve(&mut self, v: &V, depth: usize) -> Result<Value, PickleError> {
        if depth > MAX_DEPTH {
            return Err(PickleError::Limit {
                what: "nesting depth",
                limit: MAX_DEPTH,
            });
        }
        self.node()?;
        Ok(match v {
            V::None => Value::None,
            V::Bool(b) => Value::Bool(*b),
            V::Int(i) => Value::Int(*i),
            V::Float(f) => Value::Float(*f),
            V::Str(s) => {
                self.charge_bytes(s.len())?;
                Value::Str(s.to_string())
            }
            V::Str2(b) => {
                self.charge_bytes(b.len())?;
                Value::Str(latin1(b))
            }
            V::Bytes(b) => {
                self.charge_bytes(b.len())?;
                Value::Bytes(b.to_vec())
            }
            V::Tuple(t) => {
                let t = t.clone();
                Value::Tuple(self.resolve_all(&t, depth)?)
            }
            V::Global(g) => Value::Global(g.name().to_string()),
            V::Obj(id) => self.resolve_obj(*id, depth)?,
        })
    }

    fn resolve_obj(&mut self, id: usize, depth: usize) -> Result<Value, PickleError> {
        // Take the object out while resolving it, so a cycle finds a placeholder, not itself.
        let o = std::mem::replace(&mut self.arena[id], Obj::PendingArray);
        let r = self.resolve_taken(&o, depth);
        self.arena[id] = o;
        r
    }

    fn resolve_taken(&mut self, o: &Obj, depth: usize) -> Result<Value, PickleError> {
        Ok(match o {
            Obj::List(l) => Value::List(self.resolve_all(l, depth)?),
            Obj::Set(s) => Value::Set(self.resolve_all(s, depth)?),
            Obj::Dict(d) => {
                let mut out = Vec::with_capacity(d.items.len());
                for (k, v) in &d.items {
                    out.push((self.resolve(k, depth + 1)?, self.resolve(v, depth + 1)?));
                }
                Value::Dict(out)
            }
            Obj::PendingArray => {
                return Err(PickleError::BadObject {
                    context: "ndarray".into(),
                    reason: "array without state (no BUILD), or a reference cycle".into(),
                });
            }
            Obj::Array(a) => {
                self.charge_bytes(a.data.len())?;
                Value::Array(a.clone())
            }
            Obj::Dtype { ty, .. } => Value::Dtype(*ty),
            Obj::Instance { class, state } => {
                let st = match state {
                    Some(s) => self.resolve(s, depth + 1)?,
                    None => Value::None,
                };
                if *class == G::Csc {
                    Value::Sparse(csc_from_state(&st)?)
                } else {
                    Value::Object {
                        class: class.name().to_string(),
                        state: Box::new(st),
                    }
                }
            }
        })
    }
}

/// A scipy csc_matrix from its `__dict__`: `_shape` (or `shape`), `indptr`, `indices`, `data`.
fn csc_from_state(st: &Value) -> Result<SparseCsc, PickleError> {
    let bad = |reason: String| PickleError::BadObject {
        context: "csc_matrix".into(),
        reason,
    };
    let shape = st
        .get("_shape")
        .or_else(|| st.get("shape"))
        .ok_or_else(|| bad("state has no _shape".into()))?;
    let (rows, cols) = match shape {
        Value::Tuple(t) if t.len() == 2 => match (&t[0], &t[1]) {
            (Value::Int(r), Value::Int(c)) if *r >= 0 && *c >= 0 => (*r as usize, *c as usize),
            _ => return Err(bad("_shape is not two non-negative ints".into())),
        },
        _ => return Err(bad("_shape is not a 2-tuple".into())),
    };
    let arr = |k: &str| -> Result<&NdArray, PickleError> {
        match st.get(k) {
            Some(Value::Array(a)) => Ok(a),
            Some(other) => Err(bad(format!("{k} is a {}, not an ndarray", other.kind()))),
            None => Err(bad(format!("state has no {k}"))),
        }
    };
    let idx = |k: &str| -> Result<Vec<usize>, PickleError> {
        let a = arr(k)?;
        let v = a
            .to_i64_vec()
            .ok_or_else(|| bad(format!("{k} is not an integer array")))?;
        v.into_iter()
            .map(|x| usize::try_from(x).map_err(|_| bad(format!("{k} holds negative {x}"))))
            .collect()
    };
    let indptr = idx("indptr")?;
    let indices = idx("indices")?;
    let data = arr("data")?.to_f64_vec();
    SparseCsc::new(rows, cols, indptr, indices, data)
}

/// Decodes the quoted Python 2 string literal of a protocol-0 STRING opcode.
fn decode_py_string_literal(l: &[u8]) -> Option<Vec<u8>> {
    let q = *l.first()?;
    if !(q == b'\'' || q == b'"') || l.len() < 2 || *l.last()? != q {
        return None;
    }
    let body = &l[1..l.len() - 1];
    let mut out = Vec::with_capacity(body.len());
    let mut i = 0;
    while i < body.len() {
        let c = body[i];
        i += 1;
        if c != b'\\' {
            out.push(c);
            continue;
        }
        let e = *body.get(i)?;
        i += 1;
        match e {
            b'\\' => out.push(b'\\'),
            b'\'' => out.push(b'\''),
            b'"' => out.push(b'"'),
            b'a' => out.push(7),
            b'b' => out.push(8),
            b'f' => out.push(12),
            b'n' => out.push(b'\n'),
            b'r' => out.push(b'\r'),
            b't' => out.push(b'\t'),
            b'v' => out.push(11),
            b'x' => {
                let h = body.get(i..i + 2)?;
                let s = std::str::from_utf8(h).ok()?;
                out.push(u8::from_str_radix(s, 16).ok()?);
                i += 2;
            }
            b'0'..=b'7' => {
                let mut v = u32::from(e - b'0');
                for _ in 0..2 {
                    match body.get(i) {
                        Some(&d @ b'0'..=b'7') => {
                            v = v * 8 + u32::from(d - b'0');
                            i += 1;
                        }
                        _ => break,
                    }
                }
                out.push((v & 0xFF) as u8);
            }
            other => {
                out.push(b'\\');
                out.push(other);
            }
        }
    }
    Some(out)
}

/// Decodes Python's raw-unicode-escape (protocol-0 UNICODE): `\uXXXX`, `\UXXXXXXXX`, other bytes
/// as latin1.
fn decode_raw_unicode_escape(l: &[u8]) -> Option<String> {
    let mut out = String::with_capacity(l.len());
    let mut i = 0;
    while i < l.len() {
        if l[i] == b'\\' && matches!(l.get(i + 1), Some(b'u' | b'U')) {
            let n = if l[i + 1] == b'u' { 4 } else { 8 };
            let h = std::str::from_utf8(l.get(i + 2..i + 2 + n)?).ok()?;
            out.push(char::from_u32(u32::from_str_radix(h, 16).ok()?)?);
            i += 2 + n;
        } else {
            out.push(char::from(l[i]));
            i += 1;
        }
    }
    Some(out)
}
