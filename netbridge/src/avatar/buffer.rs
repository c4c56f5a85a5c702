//! The binary buffer of a glTF file and the accessors into it.

use gltf::json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::validation::{Checked, USize64};

/// Where a buffer view is bound (glTF `bufferView.target`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ViewTarget {
    /// Vertex attributes.
    Vertices,
    /// Triangle indices.
    Indices,
    /// Anything else (inverse bind matrices, sparse data, animation samplers, images).
    None,
}

/// A growing binary buffer with the glTF objects that describe it.
pub(crate) struct Builder {
    pub(crate) root: json::Root,
    pub(crate) bin: Vec<u8>,
}

/// Element types written to the buffer.
pub(crate) trait Component: Copy {
    const TYPE: ComponentType;
    fn put(self, out: &mut Vec<u8>);
}

impl Component for f32 {
    const TYPE: ComponentType = ComponentType::F32;
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl Component for u32 {
    const TYPE: ComponentType = ComponentType::U32;
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl Component for u16 {
    const TYPE: ComponentType = ComponentType::U16;
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl Component for u8 {
    const TYPE: ComponentType = ComponentType::U8;
    fn put(self, out: &mut Vec<u8>) {
        out.push(self);
    }
}

fn components(t: Type) -> usize {
    match t {
        Type::Scalar => 1,
        Type::Vec2 => 2,
        Type::Vec3 => 3,
        Type::Vec4 => 4,
        Type::Mat2 => 4,
        Type::Mat3 => 9,
        Type::Mat4 => 16,
    }
}

/// Per-component minimum and maximum of `values` laid out `n` per element.
fn bounds(values: &[f32], n: usize) -> (Vec<f32>, Vec<f32>) {
    let mut lo = vec![f32::INFINITY; n];
    let mut hi = vec![f32::NEG_INFINITY; n];
    for e in values.chunks_exact(n) {
        for k in 0..n {
            lo[k] = lo[k].min(e[k]);
            hi[k] = hi[k].max(e[k]);
        }
    }
    (lo, hi)
}

impl Builder {
    pub(crate) fn new(generator: &str) -> Self {
        let root = json::Root {
            asset: json::Asset {
                copyright: None,
                extensions: None,
                extras: Default::default(),
                generator: Some(generator.to_string()),
                min_version: None,
                version: "2.0".to_string(),
            },
            ..Default::default()
        };
        Builder {
            root,
            bin: Vec::new(),
        }
    }

    /// Appends raw bytes as a buffer view (4-byte aligned), returning its index.
    pub(crate) fn view(
        &mut self,
        bytes: &[u8],
        target: ViewTarget,
    ) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let target = match target {
            ViewTarget::Vertices => Some(Checked::Valid(json::buffer::Target::ArrayBuffer)),
            ViewTarget::Indices => Some(Checked::Valid(json::buffer::Target::ElementArrayBuffer)),
            ViewTarget::None => None,
        };
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target,
            extensions: None,
            extras: Default::default(),
        })
    }

    fn encode<T: Component>(values: &[T]) -> Vec<u8> {
        let mut out = Vec::with_capacity(values.len() * 4);
        for &v in values {
            v.put(&mut out);
        }
        out
    }

    /// A dense accessor over `values` (`type_` elements); float accessors get min / max when
    /// `with_bounds`.
    pub(crate) fn accessor<T: Component>(
        &mut self,
        values: &[T],
        type_: Type,
        target: ViewTarget,
        bounds_of: Option<&[f32]>,
    ) -> json::Index<json::Accessor> {
        let n = components(type_);
        let count = values.len() / n;
        let view = self.view(&Self::encode(values), target);
        let (min, max) = match bounds_of {
            Some(f) => {
                let (lo, hi) = bounds(f, n);
                (Some(json::Value::from(lo)), Some(json::Value::from(hi)))
            }
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: Some(USize64(0)),
            count: USize64::from(count),
            component_type: Checked::Valid(GenericComponentType(T::TYPE)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A float VEC3 accessor of `count` elements that are zero except at `indices` (ascending),
    /// stored sparse (no base buffer view), with min / max over all elements.
    pub(crate) fn sparse_vec3(
        &mut self,
        count: usize,
        indices: &[u32],
        values: &[f32],
    ) -> json::Index<json::Accessor> {
        let mut lo = [0.0f32; 3];
        let mut hi = [0.0f32; 3];
        for e in values.chunks_exact(3) {
            for k in 0..3 {
                lo[k] = lo[k].min(e[k]);
                hi[k] = hi[k].max(e[k]);
            }
        }
        if indices.len() == count {
            // Every element present: min / max over them only.
            (lo, hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for e in values.chunks_exact(3) {
                for k in 0..3 {
                    lo[k] = lo[k].min(e[k]);
                    hi[k] = hi[k].max(e[k]);
                }
            }
        }
        let (index_view, index_type) = if count <= u16::MAX as usize + 1 {
            let small: Vec<u16> = indices.iter().map(|&i| i as u16).collect();
            (
                self.view(&Self::encode(&small), ViewTarget::None),
                ComponentType::U16,
            )
        } else {
            (
                self.view(&Self::encode(indices), ViewTarget::None),
                ComponentType::U32,
            )
        };
        let value_view = self.view(&Self::encode(values), ViewTarget::None);
        self.root.push(json::Accessor {
            buffer_view: None,
            byte_offset: None,
            count: USize64::from(count),
            component_type: Checked::Valid(GenericComponentType(ComponentType::F32)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(Type::Vec3),
            min: Some(json::Value::from(lo.to_vec())),
            max: Some(json::Value::from(hi.to_vec())),
            name: None,
            normalized: false,
            sparse: Some(json::accessor::sparse::Sparse {
                count: USize64::from(indices.len()),
                indices: json::accessor::sparse::Indices {
                    buffer_view: index_view,
                    byte_offset: USize64(0),
                    component_type: Checked::Valid(json::accessor::IndexComponentType(index_type)),
                    extensions: None,
                    extras: Default::default(),
                },
                values: json::accessor::sparse::Values {
                    buffer_view: value_view,
                    byte_offset: USize64(0),
                    extensions: None,
                    extras: Default::default(),
                },
                extensions: None,
                extras: Default::default(),
            }),
        })
    }

    /// The finished root (its one buffer sized to the binary chunk).
    pub(crate) fn finish(mut self) -> (json::Root, Vec<u8>) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root.buffers = vec![json::Buffer {
            byte_length: USize64::from(self.bin.len()),
            name: None,
            uri: None,
            extensions: None,
            extras: Default::default(),
        }];
        (self.root, self.bin)
    }
}
