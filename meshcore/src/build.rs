//! Strict construction of a half-edge mesh from triangle arrays.
//!
//! [`Mesh::from_triangles`] accepts only input that a half-edge mesh represents exactly: every
//! index in range, no face repeating a vertex, finite coordinates, every edge shared by at most
//! two faces traversing it in opposite directions, every vertex a single fan. Anything else is a
//! [`BuildError`] naming the offending element; `meshcore::import` detects and repairs such
//! input. Isolated vertices and zero-area faces are accepted.
//!
//! ```
//! use meshcore::{BuildError, Mesh};
//! let quad = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
//! // The second face runs 1 -> 2 like the first: an orientation conflict.
//! let err = Mesh::from_triangles(quad, &[[0, 1, 2], [1, 2, 3]]).unwrap_err();
//! assert!(matches!(err, BuildError::OrientationConflict { .. }));
//! ```

use crate::attributes::Attributes;
use crate::handles::{FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;

/// Why a triangle list cannot be built into a half-edge mesh as it is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    /// More elements than `u32` handles can name.
    #[error("too many {what}: {count} (at most {} are supported)", u32::MAX - 1)]
    TooManyElements {
        /// Which element kind.
        what: &'static str,
        /// How many were given.
        count: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate")]
    NonFiniteCoordinate {
        /// The vertex index.
        vertex: u32,
    },
    /// A face index does not name a vertex.
    #[error(
        "face {face} corner {corner} refers to vertex {index}, but there are {n_vertices} vertices"
    )]
    IndexOutOfRange {
        /// The face index.
        face: u32,
        /// The corner (0, 1, 2).
        corner: u8,
        /// The offending index.
        index: u32,
        /// The number of vertices.
        n_vertices: u32,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} repeats vertex {vertex}")]
    RepeatedVertex {
        /// The face index.
        face: u32,
        /// The repeated vertex.
        vertex: u32,
    },
    /// More than two faces share the edge `a`-`b`.
    #[error("edge {a}-{b} is shared by more than two faces (non-manifold edge)")]
    NonManifoldEdge {
        /// One end.
        a: u32,
        /// The other end.
        b: u32,
    },
    /// Two faces traverse the edge `a` -> `b` in the same direction (inconsistent orientation
    /// or a duplicated face).
    #[error("faces {} and {} both traverse edge {a}->{b} (inconsistent orientation or duplicate face)", faces[0], faces[1])]
    OrientationConflict {
        /// Start of the edge.
        a: u32,
        /// End of the edge.
        b: u32,
        /// The two faces.
        faces: [u32; 2],
    },
    /// The faces around a vertex form more than one fan (a "bowtie").
    #[error("vertex {vertex} is non-manifold: its faces form more than one fan")]
    NonManifoldVertex {
        /// The vertex index.
        vertex: u32,
    },
}

impl Mesh {
    /// Builds a mesh from positions and triangles, refusing any input that is not a consistently
    /// oriented two-manifold (with or without boundary).
    ///
    /// Vertex `i` becomes `VertexId(i)` and face `i` becomes `FaceId(i)` with
    /// `face_vertices(FaceId(i)) == faces[i]`.
    ///
    /// ```
    /// use meshcore::{FaceId, Mesh, VertexId};
    /// let m = Mesh::from_triangles(
    ///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    ///     &[[0, 1, 2]],
    /// )
    /// .unwrap();
    /// assert_eq!(m.face_vertices(FaceId(0)), [VertexId(0), VertexId(1), VertexId(2)]);
    /// assert_eq!(m.n_edges(), 3);
    /// ```
    pub fn from_triangles(
        positions: Vec<[f64; 3]>,
        faces: &[[u32; 3]],
    ) -> Result<Mesh, BuildError> {
        let n = positions.len();
        let nf = faces.len();
        if n >= u32::MAX as usize {
            return Err(BuildError::TooManyElements {
                what: "vertices",
                count: n,
            });
        }
        // 3 halfedges per face plus up to as many boundary ones: all must fit in u32.
        if nf.saturating_mul(6) >= u32::MAX as usize {
            return Err(BuildError::TooManyElements {
                what: "faces",
                count: nf,
            });
        }
        if let Some(v) = positions
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(BuildError::NonFiniteCoordinate { vertex: v as u32 });
        }
        for (f, t) in faces.iter().enumerate() {
            for (k, &i) in t.iter().enumerate() {
                if i as usize >= n {
                    return Err(BuildError::IndexOutOfRange {
                        face: f as u32,
                        corner: k as u8,
                        index: i,
                        n_vertices: n as u32,
                    });
                }
            }
            if t[0] == t[1] || t[0] == t[2] {
                return Err(BuildError::RepeatedVertex {
                    face: f as u32,
                    vertex: t[0],
                });
            }
            if t[1] == t[2] {
                return Err(BuildError::RepeatedVertex {
                    face: f as u32,
                    vertex: t[1],
                });
            }
        }

        // Directed halfedge d = 3f + k points to corner k, from corner k + 2 (mod 3).
        let nd = 3 * nf;
        let to_of = |d: usize| faces[d / 3][d % 3];
        let from_of = |d: usize| faces[d / 3][(d % 3 + 2) % 3];

        // Outgoing directed halfedges per vertex, in CSR form (ascending d within a vertex).
        let mut start = vec![0u32; n + 1];
        for t in faces {
            for &v in t {
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut out = vec![0u32; nd];
        for d in 0..nd {
            let a = from_of(d) as usize;
            out[fill[a] as usize] = d as u32;
            fill[a] += 1;
        }
        drop(fill);
        let outgoing = |v: usize| &out[start[v] as usize..start[v + 1] as usize];

        // Pair directed halfedges into edges; detect conflicts.
        const UNSET: u32 = u32::MAX;
        let mut hid = vec![UNSET; nd]; // directed -> halfedge id
        let mut n_edges = 0u32;
        let mut twin_of = vec![UNSET; nd]; // directed -> directed twin (UNSET: boundary)
        for d in 0..nd {
            let a = from_of(d);
            let b = to_of(d);
            let mut same = 0u32;
            let mut other_same = UNSET;
            for &e in outgoing(a as usize) {
                if to_of(e as usize) == b {
                    same += 1;
                    if e as usize != d {
                        other_same = e;
                    }
                }
            }
            let mut opposite = 0u32;
            let mut twin = UNSET;
            for &e in outgoing(b as usize) {
                if to_of(e as usize) == a {
                    opposite += 1;
                    twin = e;
                }
            }
            if same + opposite > 2 {
                return Err(BuildError::NonManifoldEdge {
                    a: a.min(b),
                    b: a.max(b),
                });
            }
            if same > 1 {
                let (f0, f1) = ((d / 3) as u32, other_same / 3);
                return Err(BuildError::OrientationConflict {
                    a,
                    b,
                    faces: [f0.min(f1), f0.max(f1)],
                });
            }
            twin_of[d] = twin;
            if hid[d] == UNSET {
                hid[d] = 2 * n_edges;
                if twin != UNSET {
                    hid[twin as usize] = 2 * n_edges + 1;
                }
                n_edges += 1;
            }
        }

        let nh = 2 * n_edges as usize;
        let mut he_to = vec![VertexId::INVALID; nh];
        let mut he_face = vec![FaceId::INVALID; nh];
        let mut he_next = vec![HalfedgeId::INVALID; nh];
        let mut he_prev = vec![HalfedgeId::INVALID; nh];
        let mut f_halfedge = vec![HalfedgeId::INVALID; nf];
        for f in 0..nf {
            let h = [hid[3 * f], hid[3 * f + 1], hid[3 * f + 2]];
            for k in 0..3 {
                let hk = h[k] as usize;
                he_to[hk] = VertexId(faces[f][k]);
                he_face[hk] = FaceId(f as u32);
                he_next[hk] = HalfedgeId(h[(k + 1) % 3]);
                he_prev[hk] = HalfedgeId(h[(k + 2) % 3]);
            }
            f_halfedge[f] = HalfedgeId(h[0]);
        }
        // Boundary halfedges: the twin slot of every unpaired directed halfedge.
        let mut boundary_out = vec![HalfedgeId::INVALID; n];
        for d in 0..nd {
            if twin_of[d] == UNSET {
                let bh = HalfedgeId(hid[d] ^ 1);
                let a = from_of(d);
                let b = to_of(d);
                he_to[bh.index()] = VertexId(a);
                // bh starts at b.
                if boundary_out[b as usize].is_valid() {
                    return Err(BuildError::NonManifoldVertex { vertex: b });
                }
                boundary_out[b as usize] = bh;
            }
        }
        for d in 0..nd {
            if twin_of[d] == UNSET {
                let bh = HalfedgeId(hid[d] ^ 1);
                let target = he_to[bh.index()];
                let next = boundary_out[target.index()];
                he_next[bh.index()] = next;
                he_prev[next.index()] = bh;
            }
        }
        let mut v_out = vec![HalfedgeId::INVALID; n];
        for v in 0..n {
            v_out[v] = if boundary_out[v].is_valid() {
                boundary_out[v]
            } else if let Some(&d) = outgoing(v).first() {
                HalfedgeId(hid[d as usize])
            } else {
                HalfedgeId::INVALID
            };
        }

        let mesh = Mesh {
            he_next,
            he_prev,
            he_to,
            he_face,
            v_out,
            positions,
            v_deleted: vec![false; n],
            e_deleted: vec![false; n_edges as usize],
            f_halfedge,
            f_deleted: vec![false; nf],
            live_vertices: n,
            live_edges: n_edges as usize,
            live_faces: nf,
            vertex_attrs: Attributes::with_len(n),
            face_attrs: Attributes::with_len(nf),
            corner_attrs: Attributes::with_len(nh),
        };

        // Single-fan check: circulating from the outgoing halfedge must meet every incident face.
        for v in 0..n {
            let degree = (start[v + 1] - start[v]) as usize;
            if degree == 0 {
                continue;
            }
            let faces_in_fan = mesh
                .outgoing_halfedges(VertexId(v as u32))
                .filter(|&h| !mesh.is_boundary_halfedge(h))
                .count();
            if faces_in_fan != degree {
                return Err(BuildError::NonManifoldVertex { vertex: v as u32 });
            }
        }
        Ok(mesh)
    }
}
