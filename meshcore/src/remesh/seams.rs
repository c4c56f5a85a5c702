//! UV seams: the interior edges of a mesh whose two sides carry different corner values (per-
//! corner attributes such as UVs). The remeshers keep them: no face may straddle a seam, and
//! corners are only ever combined with corners of the same side.
//!
//! ```
//! use meshcore::{generate, AttributeRule, Mesh};
//! let (v, f) = generate::grid(2, 1);
//! let mut m = Mesh::from_triangles(v, &f).unwrap();
//! // u = x, plus 10 on the faces right of x = 1: the edge x = 1 is a seam.
//! let uv: Vec<[f64; 2]> = (0..m.halfedge_capacity())
//!     .map(|i| {
//!         let h = meshcore::HalfedgeId(i as u32);
//!         let p = m.position(m.to_vertex(h));
//!         // A halfedge without a face (on the border) has no corner.
//!         let right = m.face(h).is_some_and(|f| {
//!             m.face_vertices(f).iter().all(|&v| m.position(v)[0] >= 1.0)
//!         });
//!         [p[0] + if right { 10.0 } else { 0.0 }, p[1]]
//!     })
//!     .collect();
//! m.corner_attributes_mut()
//!     .insert_values("uv", uv, [0.0; 2], AttributeRule::Interpolate)
//!     .unwrap();
//! let seams = meshcore::remesh::seams::seam_edges(&m, m.corner_attributes());
//! assert_eq!(seams.iter().filter(|&&s| s).count(), 1);
//! ```

use crate::attributes::Attributes;
use crate::mesh::Mesh;

fn mark_seams<T: PartialEq>(col: &[T], pairs: &[[usize; 4]], seam: &mut [bool]) {
    for (s, p) in seam.iter_mut().zip(pairs) {
        if col[p[0]] != col[p[1]] || col[p[2]] != col[p[3]] {
            *s = true;
        }
    }
}

/// Per edge slot of `input`: whether it is a seam, an interior edge whose two faces carry
/// different values of some column of `corners` (the mesh's corner attributes) at one of its
/// ends. Columns of other types than `f64`, `f32` and their 2- and 3-arrays are not compared.
pub fn seam_edges(input: &Mesh, corners: &Attributes) -> Vec<bool> {
    // Per interior edge: (corner of f at b, corner of g at b, corner of f at a, corner of g at a).
    let mut pairs = Vec::new();
    let mut edges = Vec::new();
    for e in input.edges() {
        let h = e.halfedge(0);
        let o = h.twin();
        if input.face(h).is_some() && input.face(o).is_some() {
            pairs.push([
                h.index(),
                input.prev(o).index(),
                input.prev(h).index(),
                o.index(),
            ]);
            edges.push(e);
        }
    }
    let mut seam = vec![false; pairs.len()];
    for name in corners.names() {
        macro_rules! try_types {
            ($($t:ty),*) => {
                $(if let Ok(c) = corners.get::<$t>(name) {
                    mark_seams(c, &pairs, &mut seam);
                    continue;
                })*
            };
        }
        try_types!([f64; 2], [f32; 2], [f64; 3], [f32; 3], f64, f32);
    }
    let mut out = vec![false; input.edge_capacity()];
    for (e, s) in edges.into_iter().zip(seam) {
        out[e.index()] = s;
    }
    out
}

/// Per vertex slot: whether a seam edge ends at it.
pub fn seam_vertices(mesh: &Mesh, seams: &[bool]) -> Vec<bool> {
    let mut out = vec![false; mesh.vertex_capacity()];
    for e in mesh.edges() {
        if seams[e.index()] {
            for v in mesh.edge_vertices(e) {
                out[v.index()] = true;
            }
        }
    }
    out
}
