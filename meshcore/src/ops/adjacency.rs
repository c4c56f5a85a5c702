//! The vertex adjacency shared by every sparse operator: vertex -> incident faces, and the
//! sorted CSR sparsity pattern (neighbours plus the diagonal) of a vertex-by-vertex operator.

use super::error::OpsError;
use crate::arrays::check_faces;
use crate::buckets::Buckets;
use rayon::prelude::*;

/// Vertex adjacency of a triangle list.
///
/// Faces with a repeated vertex index (`[a, a, b]`) have no area and no well-defined
/// angles; they are listed in [`Adjacency::degenerate_faces`] and ignored by the pattern.
///
/// ```
/// use meshcore::ops::Adjacency;
/// let adj = Adjacency::new(4, &[[0, 1, 2], [2, 1, 3]]).unwrap();
/// assert_eq!(adj.row(1), &[0, 1, 2, 3]);
/// assert_eq!(adj.neighbours(0).collect::<Vec<_>>(), vec![1, 2]);
/// assert_eq!(adj.vertex_faces(2), &[0, 1]);
/// ```
#[derive(Debug, Clone)]
pub struct Adjacency {
    n_vertices: usize,
    /// Row `i` of the pattern is `cols[row_ptr[i]..row_ptr[i + 1]]`, ascending, with `i` in it.
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    /// Position of the diagonal inside `cols`, per row.
    diag: Vec<usize>,
    /// The non-degenerate faces incident to each vertex, ascending.
    vertex_faces: Buckets<u32>,
    degenerate: Vec<u32>,
}

#[inline]
pub(crate) fn has_repeat(f: [u32; 3]) -> bool {
    f[0] == f[1] || f[1] == f[2] || f[0] == f[2]
}

/// The faces around each of `n_vertices` vertices, ascending, leaving out faces with a repeated
/// vertex. Every index must be below `n_vertices`.
pub(crate) fn vertex_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Buckets<u32> {
    Buckets::from_pairs(
        n_vertices,
        (0u32..)
            .zip(faces)
            .filter(|(_, f)| !has_repeat(**f))
            .flat_map(|(fi, f)| f.map(|v| (v, fi))),
    )
}

impl Adjacency {
    /// Builds the adjacency of `faces` over `n_vertices` vertices.
    ///
    /// ```
    /// let adj = meshcore::ops::Adjacency::new(3, &[[0, 1, 2]]).unwrap();
    /// assert_eq!(adj.nnz(), 9);
    /// ```
    pub fn new(n_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, OpsError> {
        check_faces(n_vertices, faces)?;
        let degenerate: Vec<u32> = (0..faces.len() as u32)
            .filter(|&fi| has_repeat(faces[fi as usize]))
            .collect();
        let vertex_faces = vertex_faces(n_vertices, faces);
        // Rows in parallel, in fixed chunks; concatenation keeps the order.
        let rows: Vec<Vec<u32>> = (0..n_vertices)
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| {
                let around = vertex_faces.get(i);
                let mut row = Vec::with_capacity(2 * around.len() + 1);
                row.push(i as u32);
                for &fi in around {
                    for v in faces[fi as usize] {
                        if v as usize != i {
                            row.push(v);
                        }
                    }
                }
                row.sort_unstable();
                row.dedup();
                row
            })
            .collect();
        let mut row_ptr = Vec::with_capacity(n_vertices + 1);
        row_ptr.push(0);
        let total: usize = rows.iter().map(Vec::len).sum();
        let mut cols = Vec::with_capacity(total);
        let mut diag = Vec::with_capacity(n_vertices);
        for (i, r) in rows.into_iter().enumerate() {
            let start = cols.len();
            let d = r.binary_search(&(i as u32)).unwrap_or(0);
            diag.push(start + d);
            cols.extend_from_slice(&r);
            row_ptr.push(cols.len());
        }
        Ok(Adjacency {
            n_vertices,
            row_ptr,
            cols,
            diag,
            vertex_faces,
            degenerate,
        })
    }

    /// Number of vertices.
    ///
    /// ```
    /// assert_eq!(meshcore::ops::Adjacency::new(5, &[[0, 1, 2]]).unwrap().n_vertices(), 5);
    /// ```
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// Number of stored entries of the pattern (neighbour pairs plus one diagonal per vertex).
    ///
    /// ```
    /// assert_eq!(meshcore::ops::Adjacency::new(4, &[[0, 1, 2]]).unwrap().nnz(), 10);
    /// ```
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }

    /// Row `i` of the pattern: its neighbours and `i` itself, ascending.
    ///
    /// ```
    /// assert_eq!(meshcore::ops::Adjacency::new(3, &[[0, 1, 2]]).unwrap().row(2), &[0, 1, 2]);
    /// ```
    pub fn row(&self, i: usize) -> &[u32] {
        &self.cols[self.row_ptr[i]..self.row_ptr[i + 1]]
    }

    /// The neighbours of vertex `i` (without `i`), ascending.
    ///
    /// ```
    /// let adj = meshcore::ops::Adjacency::new(3, &[[0, 1, 2]]).unwrap();
    /// assert_eq!(adj.neighbours(1).collect::<Vec<_>>(), vec![0, 2]);
    /// ```
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = u32> + '_ {
        self.row(i)
            .iter()
            .copied()
            .filter(move |&j| j as usize != i)
    }

    /// The number of distinct neighbours of vertex `i`.
    ///
    /// ```
    /// assert_eq!(meshcore::ops::Adjacency::new(4, &[[0, 1, 2]]).unwrap().degree(3), 0);
    /// ```
    pub fn degree(&self, i: usize) -> usize {
        self.row_ptr[i + 1] - self.row_ptr[i] - 1
    }

    /// The non-degenerate faces incident to vertex `i`, ascending.
    ///
    /// ```
    /// assert_eq!(meshcore::ops::Adjacency::new(3, &[[0, 1, 2]]).unwrap().vertex_faces(0), &[0]);
    /// ```
    pub fn vertex_faces(&self, i: usize) -> &[u32] {
        self.vertex_faces.get(i)
    }

    /// Faces with a repeated vertex index, ignored by every operator.
    ///
    /// ```
    /// let adj = meshcore::ops::Adjacency::new(3, &[[0, 1, 2], [0, 0, 1]]).unwrap();
    /// assert_eq!(adj.degenerate_faces(), &[1]);
    /// ```
    pub fn degenerate_faces(&self) -> &[u32] {
        &self.degenerate
    }

    /// The CSR row pointer of the pattern.
    pub(crate) fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }

    /// Position of entry `(i, i)` in the column array.
    pub(crate) fn diag_pos(&self, i: usize) -> usize {
        self.diag[i]
    }

    /// Position of entry `(i, j)` in the column array, if the pattern holds it.
    #[inline]
    pub(crate) fn pos(&self, i: usize, j: u32) -> Option<usize> {
        let start = self.row_ptr[i];
        self.row(i).binary_search(&j).ok().map(|k| start + k)
    }

    /// Builds a CSR matrix on this pattern by filling each row's values with `fill(i, row_vals)`,
    /// rows in parallel (each row is computed by one thread, so the result is deterministic).
    pub(crate) fn build_matrix<F>(&self, fill: F) -> sprs::CsMat<f64>
    where
        F: Fn(usize, &mut [f64]) + Sync,
    {
        let mut data = vec![0.0f64; self.cols.len()];
        let mut slices: Vec<&mut [f64]> = Vec::with_capacity(self.n_vertices);
        let mut rest: &mut [f64] = &mut data;
        for i in 0..self.n_vertices {
            let (a, b) = rest.split_at_mut(self.row_ptr[i + 1] - self.row_ptr[i]);
            slices.push(a);
            rest = b;
        }
        slices
            .into_par_iter()
            .with_min_len(512)
            .enumerate()
            .for_each(|(i, s)| fill(i, s));
        let indices: Vec<usize> = self.cols.iter().map(|&c| c as usize).collect();
        to_csr(self.n_vertices, self.row_ptr.clone(), indices, data)
    }
}

/// Wraps valid CSR parts into a matrix (the parts are built sorted and in range by this module).
pub(crate) fn to_csr(
    n: usize,
    indptr: Vec<usize>,
    indices: Vec<usize>,
    data: Vec<f64>,
) -> sprs::CsMat<f64> {
    match sprs::CsMat::try_new((n, n), indptr, indices, data) {
        Ok(m) => m,
        // The pattern is sorted, deduplicated and in range by construction; an empty matrix is
        // returned rather than panicking should that ever not hold.
        Err(_) => sprs::CsMat::zero((n, n)),
    }
}
