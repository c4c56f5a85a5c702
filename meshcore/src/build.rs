//! Strict construction of a half-edge mesh from triangle arrays.
//!
//! [`Mesh::from_triangles`] accepts only input that a half-edge mesh represents exactly: every
//! index in range, no face repeating a vertex, coordinates in the
//! [supported range](crate::range), every edge shared by at most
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
use crate::buckets::{BucketSizes, Buckets};
use crate::handles::{FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use rayon::prelude::*;

/// Why a triangle list cannot be built into a half-edge mesh as it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// The arrays fail the [raw-array checks](crate::arrays): too many elements, a
    /// coordinate outside the supported range, or a face index that names no vertex.
    #[error(transparent)]
    Array(#[from] crate::arrays::ArrayError),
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
        crate::arrays::check_arrays(&positions, faces)?;
        check_repeated_vertices(faces)?;

        // Directed halfedge d = 3f + k points to corner k, from corner k + 2 (mod 3).
        let nd = 3 * nf;
        let fv = faces.as_flattened();

        // Outgoing directed halfedges per vertex (ascending d within a vertex). Every vertex
        // starts as many directed halfedges as end at it, so the sizes come straight from `fv`.
        let mut sizes = BucketSizes::new(n);
        for &v in fv {
            sizes.count(v);
        }
        let out = sizes.into_buckets((0..nd).map(|d| (from_of(fv, d), d as u32)));

        let edges = number_edges(faces, &out)?;
        let n_edges = edges.n_edges;
        let nh = 2 * n_edges;
        let boundary_out = boundary_outgoing(n, fv, &edges.boundary)?;
        let links = link_halfedges(fv, &edges, &boundary_out);
        let hid = &edges.hid;
        let f_halfedge: Vec<HalfedgeId> = (0..nf).map(|f| HalfedgeId(hid[3 * f])).collect();
        let v_out: Vec<HalfedgeId> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|v| {
                if boundary_out[v].is_valid() {
                    boundary_out[v]
                } else if let Some(&d) = out.get(v).first() {
                    HalfedgeId(hid[d as usize])
                } else {
                    HalfedgeId::INVALID
                }
            })
            .collect();

        let mesh = Mesh {
            he_next: links.next,
            he_prev: links.prev,
            he_to: links.to,
            he_face: links.face,
            v_out,
            positions,
            v_deleted: vec![false; n],
            e_deleted: vec![false; n_edges],
            f_halfedge,
            f_deleted: vec![false; nf],
            live_vertices: n,
            live_edges: n_edges,
            live_faces: nf,
            vertex_attrs: Attributes::with_len(n),
            face_attrs: Attributes::with_len(nf),
            corner_attrs: Attributes::with_len(nh),
        };
        if let Some(v) = first_split_fan(&mesh, &out) {
            return Err(BuildError::NonManifoldVertex { vertex: v as u32 });
        }
        Ok(mesh)
    }
}

/// The first face that names a vertex twice.
fn check_repeated_vertices(faces: &[[u32; 3]]) -> Result<(), BuildError> {
    for (f, t) in faces.iter().enumerate() {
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
    Ok(())
}

/// The vertex directed halfedge `d` points to (the flat face list `fv`).
#[inline]
fn to_of(fv: &[u32], d: usize) -> u32 {
    fv[d]
}

/// The vertex directed halfedge `d` starts at: its face's previous corner.
#[inline]
fn from_of(fv: &[u32], d: usize) -> u32 {
    fv[prev_d(d)]
}

/// The next directed halfedge in `d`'s face.
#[inline]
fn next_d(d: usize) -> usize {
    d - d % 3 + (d % 3 + 1) % 3
}

/// The previous directed halfedge in `d`'s face.
#[inline]
fn prev_d(d: usize) -> usize {
    d - d % 3 + (d % 3 + 2) % 3
}

/// No halfedge number yet, or no twin (on the boundary).
const UNSET: u32 = u32::MAX;

/// The halfedge number of every directed halfedge.
struct EdgeNumbering {
    /// Per directed halfedge: its halfedge (`2e` or `2e + 1`).
    hid: Vec<u32>,
    /// The number of edges.
    n_edges: usize,
    /// Per boundary edge: the edge and its only directed halfedge.
    boundary: Vec<(u32, u32)>,
}

/// Numbers the edges in the order they are first met, vertex by vertex: halfedge 2e is the
/// first directed halfedge met, 2e + 1 its twin or a new boundary halfedge. The twin of
/// `a -> b` enters `a`, so it is the halfedge entering `a` in one of the faces around `a`
/// (`out`: the outgoing directed halfedges per vertex), and everything needed sits in those
/// faces' three entries. An edge used twice in one direction or by more than two faces is an
/// error.
fn number_edges(faces: &[[u32; 3]], out: &Buckets<u32>) -> Result<EdgeNumbering, BuildError> {
    let fv = faces.as_flattened();
    let mut hid = vec![UNSET; fv.len()];
    let mut n_edges = 0u32;
    let mut boundary: Vec<(u32, u32)> = Vec::new(); // (edge, its only directed halfedge)
    let mut targets: Vec<(u32, u32)> = Vec::with_capacity(16);
    let mut sources: Vec<(u32, u32)> = Vec::with_capacity(16);
    for a in 0..out.n_keys() {
        targets.clear();
        sources.clear();
        for &d in out.get(a) {
            let d = d as usize;
            targets.push((to_of(fv, d), d as u32));
            // The halfedge entering `a` in the same face comes from the face's third vertex.
            sources.push((to_of(fv, next_d(d)), prev_d(d) as u32));
        }
        for (i, &(b, d)) in targets.iter().enumerate() {
            if targets[i + 1..].iter().any(|&(c, _)| c == b) {
                return Err(conflict_error(d as usize, faces, out));
            }
            let mut matches = sources.iter().filter(|&&(c, _)| c == b);
            let twin = match matches.next() {
                Some(&(_, p)) => {
                    if matches.next().is_some() {
                        return Err(conflict_error(p as usize, faces, out));
                    }
                    p
                }
                None => UNSET,
            };
            // The twin relation is symmetric, so an edge met from its other end already has
            // both halfedges numbered.
            if hid[d as usize] == UNSET {
                hid[d as usize] = 2 * n_edges;
                if twin == UNSET {
                    boundary.push((n_edges, d));
                } else {
                    hid[twin as usize] = 2 * n_edges + 1;
                }
                n_edges += 1;
            }
        }
    }
    Ok(EdgeNumbering {
        hid,
        n_edges: n_edges as usize,
        boundary,
    })
}

/// Per vertex (of `n`), the boundary halfedge leaving it, if any: each starts at the vertex
/// its interior twin ends at. A vertex with two boundary halfedges leaving it is a bowtie.
fn boundary_outgoing(
    n: usize,
    fv: &[u32],
    boundary: &[(u32, u32)],
) -> Result<Vec<HalfedgeId>, BuildError> {
    let mut boundary_out = vec![HalfedgeId::INVALID; n];
    for &(e, d) in boundary {
        let b = to_of(fv, d as usize) as usize;
        if boundary_out[b].is_valid() {
            return Err(BuildError::NonManifoldVertex { vertex: b as u32 });
        }
        boundary_out[b] = HalfedgeId(2 * e + 1);
    }
    Ok(boundary_out)
}

/// The per-halfedge connectivity arrays.
struct HalfedgeLinks {
    to: Vec<VertexId>,
    face: Vec<FaceId>,
    next: Vec<HalfedgeId>,
    prev: Vec<HalfedgeId>,
}

/// The connectivity of every halfedge: the face halfedges from their face, the boundary
/// halfedges chained through `boundary_out` (the boundary halfedge leaving each vertex).
fn link_halfedges(fv: &[u32], edges: &EdgeNumbering, boundary_out: &[HalfedgeId]) -> HalfedgeLinks {
    let nh = 2 * edges.n_edges;
    let hid = &edges.hid;
    let mut he_to = vec![VertexId::INVALID; nh];
    let mut he_face = vec![FaceId::INVALID; nh];
    let mut he_next = vec![HalfedgeId::INVALID; nh];
    let mut he_prev = vec![HalfedgeId::INVALID; nh];
    for f in 0..fv.len() / 3 {
        let h = [hid[3 * f], hid[3 * f + 1], hid[3 * f + 2]];
        for k in 0..3 {
            let hk = h[k] as usize;
            he_to[hk] = VertexId(fv[3 * f + k]);
            he_face[hk] = FaceId(f as u32);
            he_next[hk] = HalfedgeId(h[(k + 1) % 3]);
            he_prev[hk] = HalfedgeId(h[(k + 2) % 3]);
        }
    }
    for &(e, d) in &edges.boundary {
        he_to[2 * e as usize + 1] = VertexId(from_of(fv, d as usize));
    }
    for &(e, _) in &edges.boundary {
        let bh = HalfedgeId(2 * e + 1);
        let next = boundary_out[he_to[bh.index()].index()];
        he_next[bh.index()] = next;
        he_prev[next.index()] = bh;
    }
    HalfedgeLinks {
        to: he_to,
        face: he_face,
        next: he_next,
        prev: he_prev,
    }
}

/// The first vertex whose faces are not a single fan: circulating from its outgoing halfedge
/// does not meet every incident face (`out`: the outgoing directed halfedges per vertex).
fn first_split_fan(mesh: &Mesh, out: &Buckets<u32>) -> Option<usize> {
    (0..mesh.vertex_capacity())
        .into_par_iter()
        .with_min_len(4096)
        .find_first(|&v| {
            let degree = out.get(v).len();
            degree != 0
                && mesh
                    .outgoing_halfedges(VertexId(v as u32))
                    .filter(|&h| !mesh.is_boundary_halfedge(h))
                    .count()
                    != degree
        })
}

/// The error for the first directed halfedge `d` whose edge is used twice in one direction or
/// by more than two faces (the slow path, taken only on invalid input).
fn conflict_error(d: usize, faces: &[[u32; 3]], out: &Buckets<u32>) -> BuildError {
    let fv = faces.as_flattened();
    let to_of = |d: usize| to_of(fv, d);
    let outgoing = |v: usize| out.get(v);
    let (a, b) = (from_of(fv, d), to_of(d));
    let same: Vec<u32> = outgoing(a as usize)
        .iter()
        .copied()
        .filter(|&e| to_of(e as usize) == b)
        .collect();
    let opposite = outgoing(b as usize)
        .iter()
        .filter(|&&e| to_of(e as usize) == a)
        .count();
    if same.len() + opposite > 2 {
        BuildError::NonManifoldEdge {
            a: a.min(b),
            b: a.max(b),
        }
    } else {
        let other = same
            .iter()
            .copied()
            .find(|&e| e as usize != d)
            .unwrap_or(d as u32);
        let (f0, f1) = ((d / 3) as u32, other / 3);
        BuildError::OrientationConflict {
            a,
            b,
            faces: [f0.min(f1), f0.max(f1)],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arrays::ArrayError;
    use crate::range::CoordinateError;

    fn pts(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| [i as f64, (i * i % 7) as f64, (i % 3) as f64])
            .collect()
    }

    #[test]
    fn every_refusal_names_its_element() {
        let err = |faces: &[[u32; 3]], n: usize| Mesh::from_triangles(pts(n), faces).unwrap_err();
        assert_eq!(
            err(&[[0, 1, 5]], 3),
            BuildError::Array(ArrayError::IndexOutOfRange {
                face: 0,
                corner: 2,
                vertex: 5,
                n_vertices: 3
            })
        );
        assert_eq!(
            err(&[[0, 1, 2], [3, 1, 3]], 4),
            BuildError::RepeatedVertex { face: 1, vertex: 3 }
        );
        // Three faces on edge 0-1.
        assert_eq!(
            err(&[[0, 1, 2], [1, 0, 3], [0, 1, 4]], 5),
            BuildError::NonManifoldEdge { a: 0, b: 1 }
        );
        // Faces 0 and 2 both run 0 -> 1; face 1 is fine.
        assert_eq!(
            err(&[[0, 1, 2], [2, 1, 3], [0, 1, 4]], 5),
            BuildError::OrientationConflict {
                a: 0,
                b: 1,
                faces: [0, 2]
            }
        );
        // Two triangles sharing only vertex 0 (open bowtie).
        assert_eq!(
            err(&[[0, 1, 2], [0, 3, 4]], 5),
            BuildError::NonManifoldVertex { vertex: 0 }
        );
        let mut p = pts(3);
        p[1][2] = f64::NAN;
        assert_eq!(
            Mesh::from_triangles(p.clone(), &[[0, 1, 2]]).unwrap_err(),
            BuildError::Array(ArrayError::Coordinate(CoordinateError::NonFinite {
                vertex: 1
            }))
        );
        p[1][2] = 0.0;
        p[2][0] = -1e31;
        assert_eq!(
            Mesh::from_triangles(p, &[[0, 1, 2]]).unwrap_err(),
            BuildError::Array(ArrayError::Coordinate(CoordinateError::OutOfRange {
                vertex: 2,
                value: -1e31
            }))
        );
    }

    #[test]
    fn closed_bowtie_without_boundary_is_refused() {
        // Two tetrahedra glued at vertex 0 only: every edge has two faces, but vertex 0 has two
        // closed fans.
        let t = |o: u32| {
            [
                [0, o + 2, o + 1],
                [0, o + 1, o + 3],
                [o + 1, o + 2, o + 3],
                [o + 2, 0, o + 3],
            ]
        };
        let faces: Vec<[u32; 3]> = t(0).into_iter().chain(t(3)).collect();
        assert_eq!(
            Mesh::from_triangles(pts(7), &faces).unwrap_err(),
            BuildError::NonManifoldVertex { vertex: 0 }
        );
    }

    #[test]
    fn build_is_identical_for_any_thread_count() {
        let (v, f) = crate::generate::torus(40, 30);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let a = one.install(|| Mesh::from_triangles(v.clone(), &f).unwrap());
        let b = three.install(|| Mesh::from_triangles(v.clone(), &f).unwrap());
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
        a.validate().unwrap();
    }
}
