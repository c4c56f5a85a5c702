//! Vertex provenance: where every vertex of an edited mesh came from, as a sparse combination of
//! the input vertices.
//!
//! A [`ProvenanceRow`] is stored as an ordinary vertex attribute with
//! [`AttributeRule::Interpolate`](crate::AttributeRule::Interpolate): splits and collapses combine
//! it with exactly the weights they use for the positions, so `V_out = P * V_in` holds by
//! construction. [`provenance_matrix`] gathers the rows into a CSR matrix.
//!
//! ```
//! use meshcore::remesh::provenance::{attach_identity, provenance_matrix, PROVENANCE};
//! use meshcore::{Mesh, VertexId};
//! let mut m = Mesh::from_triangles(vec![[0.0; 3], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]], &[[0, 1, 2]]).unwrap();
//! attach_identity(&mut m, PROVENANCE).unwrap();
//! let e = m.find_halfedge(VertexId(0), VertexId(1)).unwrap().edge();
//! m.split_edge(e, 0.25).unwrap();
//! let p = provenance_matrix(&m, PROVENANCE, 3).unwrap();
//! assert_eq!(p.rows(), 4);
//! assert_eq!(p.outer_view(3).unwrap().to_dense().to_vec(), vec![0.75, 0.25, 0.0]);
//! ```

use crate::attributes::{AttributeError, AttributeRule, AttributeValue};
use crate::mesh::Mesh;
use sprs::{CsMat, TriMat};

/// The default name of the provenance vertex attribute.
pub const PROVENANCE: &str = "provenance";

/// A sparse row: `(input vertex, weight)` pairs sorted by vertex, weights summing to 1.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProvenanceRow(pub Vec<(u32, f64)>);

impl ProvenanceRow {
    /// The row of an input vertex: itself with weight 1.
    pub fn identity(v: u32) -> Self {
        ProvenanceRow(vec![(v, 1.0)])
    }

    /// The sum of the weights.
    pub fn weight_sum(&self) -> f64 {
        self.0.iter().map(|&(_, w)| w).sum()
    }
}

impl AttributeValue for ProvenanceRow {
    fn combine(items: &[(&Self, f64)]) -> Self {
        let mut entries: Vec<(u32, f64)> = items
            .iter()
            .filter(|(_, w)| *w != 0.0)
            .flat_map(|(row, w)| row.0.iter().map(move |&(i, x)| (i, x * w)))
            .collect();
        entries.sort_by_key(|&(i, _)| i);
        let mut out: Vec<(u32, f64)> = Vec::with_capacity(entries.len());
        for (i, x) in entries {
            match out.last_mut() {
                Some(last) if last.0 == i => last.1 += x,
                _ => out.push((i, x)),
            }
        }
        ProvenanceRow(out)
    }
}

/// Adds a provenance column in which every vertex is its own source.
pub fn attach_identity(mesh: &mut Mesh, name: &str) -> Result<(), AttributeError> {
    let rows = (0..mesh.vertex_capacity() as u32)
        .map(ProvenanceRow::identity)
        .collect();
    mesh.vertex_attributes_mut().insert_values(
        name,
        rows,
        ProvenanceRow::default(),
        AttributeRule::Interpolate,
    )
}

/// The `N_out x n_inputs` CSR matrix of the live vertices' provenance rows, in vertex order.
pub fn provenance_matrix(
    mesh: &Mesh,
    name: &str,
    n_inputs: usize,
) -> Result<CsMat<f64>, AttributeError> {
    let rows = mesh.vertex_attributes().get::<ProvenanceRow>(name)?;
    let mut tri = TriMat::new((mesh.n_vertices(), n_inputs));
    for (r, v) in mesh.vertices().enumerate() {
        for &(c, w) in &rows[v.index()].0 {
            tri.add_triplet(r, c as usize, w);
        }
    }
    Ok(tri.to_csr())
}
