//! Typed `u32` handles for mesh elements.
//!
//! Halfedges are implicit in edges: edge `e` owns halfedges `2e` and `2e + 1`, so
//! `twin(h) = h ^ 1` and `edge(h) = h >> 1`. Every handle type has an `INVALID` sentinel
//! (`u32::MAX`) used for "no element" in the connectivity arrays.
//!
//! ```
//! use meshcore::{EdgeId, HalfedgeId};
//! let h = HalfedgeId(7);
//! assert_eq!(h.twin(), HalfedgeId(6));
//! assert_eq!(h.edge(), EdgeId(3));
//! assert_eq!(EdgeId(3).halfedge(0), HalfedgeId(6));
//! ```

use std::fmt;

macro_rules! handle {
    ($(#[$doc:meta])* $name:ident, $prefix:literal) => {
        $(#[$doc])*
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
        pub struct $name(pub u32);

        impl $name {
            /// The "no element" sentinel.
            pub const INVALID: Self = Self(u32::MAX);

            /// The handle as an index into per-element arrays.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// Builds a handle from an array index.
            ///
            /// # Panics
            /// Panics if `i` does not fit in a `u32` below the sentinel (meshes are limited to
            /// `u32::MAX - 1` elements of each kind; builders check this before calling).
            #[inline]
            pub fn from_index(i: usize) -> Self {
                assert!(i < u32::MAX as usize, "element index {i} exceeds the u32 handle range");
                Self(i as u32)
            }

            /// Whether this is not the sentinel.
            #[inline]
            pub fn is_valid(self) -> bool {
                self.0 != u32::MAX
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                if self.is_valid() {
                    write!(f, concat!($prefix, "{}"), self.0)
                } else {
                    write!(f, concat!($prefix, "INVALID"))
                }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                fmt::Debug::fmt(self, f)
            }
        }
    };
}

handle!(
    /// A vertex handle.
    VertexId,
    "v"
);
handle!(
    /// A halfedge handle; also names the face corner at the vertex the halfedge points to.
    HalfedgeId,
    "h"
);
handle!(
    /// An edge handle; edge `e` owns halfedges `2e` and `2e + 1`.
    EdgeId,
    "e"
);
handle!(
    /// A face (triangle) handle.
    FaceId,
    "f"
);

impl HalfedgeId {
    /// The opposite halfedge of the same edge.
    #[inline]
    pub fn twin(self) -> Self {
        HalfedgeId(self.0 ^ 1)
    }

    /// The edge this halfedge belongs to.
    #[inline]
    pub fn edge(self) -> EdgeId {
        EdgeId(self.0 >> 1)
    }
}

impl EdgeId {
    /// Halfedge `i` (0 or 1) of this edge.
    #[inline]
    pub fn halfedge(self, i: u32) -> HalfedgeId {
        debug_assert!(i < 2);
        HalfedgeId(self.0 * 2 + (i & 1))
    }
}
