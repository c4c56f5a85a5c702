//! Whole-mesh queries: Euler characteristic, components, boundary loops, valence, face
//! normals and areas, edge lengths, bounding box.
//!
//! ```
//! use meshcore::Mesh;
//! let tet = Mesh::from_triangles(
//!     vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     &[[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
//! )
//! .unwrap();
//! assert_eq!(tet.euler_characteristic(), 2);
//! assert_eq!(tet.connected_components().count, 1);
//! assert!(tet.boundary_loops().is_empty());
//! assert!((tet.total_area() - (1.5 + 3f64.sqrt() / 2.0)).abs() < 1e-12);
//! ```

use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use crate::ops::geometry::{cross, norm, sub};

/// Connected components: a label per vertex slot (`u32::MAX` for deleted vertices).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// Number of components (an isolated vertex is a component of its own).
    pub count: usize,
    /// Component label per vertex slot, numbered by first vertex in index order.
    pub vertex_labels: Vec<u32>,
}

impl Mesh {
    /// `V - E + F` over live elements (isolated vertices count).
    pub fn euler_characteristic(&self) -> i64 {
        self.n_vertices() as i64 - self.n_edges() as i64 + self.n_faces() as i64
    }

    /// Connected components through edges.
    pub fn connected_components(&self) -> Components {
        let mut labels = vec![u32::MAX; self.vertex_capacity()];
        let mut count = 0u32;
        let mut stack = Vec::new();
        for seed in self.vertices() {
            if labels[seed.index()] != u32::MAX {
                continue;
            }
            labels[seed.index()] = count;
            stack.push(seed);
            while let Some(v) = stack.pop() {
                for w in self.vertex_neighbors(v) {
                    if labels[w.index()] == u32::MAX {
                        labels[w.index()] = count;
                        stack.push(w);
                    }
                }
            }
            count += 1;
        }
        Components {
            count: count as usize,
            vertex_labels: labels,
        }
    }

    /// Every boundary loop as its halfedges in order, each loop starting at its lowest halfedge.
    pub fn boundary_loops(&self) -> Vec<Vec<HalfedgeId>> {
        let mut seen = vec![false; self.halfedge_capacity()];
        let mut loops = Vec::new();
        for h in self.halfedges() {
            if seen[h.index()] || !self.is_boundary_halfedge(h) {
                continue;
            }
            let lp: Vec<HalfedgeId> = self.loop_halfedges(h).collect();
            for &k in &lp {
                seen[k.index()] = true;
            }
            loops.push(lp);
        }
        loops
    }

    /// The unnormalised normal of `f`: the cross product of two edges (length = twice the area).
    pub fn face_area_vector(&self, f: FaceId) -> [f64; 3] {
        let [a, b, c] = self.face_vertices(f).map(|v| self.position(v));
        cross(sub(b, a), sub(c, a))
    }

    /// The unit normal of `f` (zero for a degenerate face).
    pub fn face_normal(&self, f: FaceId) -> [f64; 3] {
        let n = self.face_area_vector(f);
        let l = norm(n);
        if l > 0.0 {
            [n[0] / l, n[1] / l, n[2] / l]
        } else {
            [0.0; 3]
        }
    }

    /// The area of `f`.
    pub fn face_area(&self, f: FaceId) -> f64 {
        0.5 * norm(self.face_area_vector(f))
    }

    /// The sum of face areas (compensated summation, so it is accurate to a few ulps even
    /// for millions of faces).
    pub fn total_area(&self) -> f64 {
        let (mut sum, mut carry) = (0.0f64, 0.0f64);
        for f in self.faces() {
            let x = self.face_area(f);
            let t = sum + x;
            carry += if sum.abs() >= x.abs() {
                (sum - t) + x
            } else {
                (x - t) + sum
            };
            sum = t;
        }
        sum + carry
    }

    /// The length of edge `e`.
    pub fn edge_length(&self, e: EdgeId) -> f64 {
        let [a, b] = self.edge_vertices(e);
        norm(sub(self.position(a), self.position(b)))
    }

    /// The signed volume enclosed by the faces (positive for outward-oriented closed meshes).
    pub fn signed_volume(&self) -> f64 {
        self.faces()
            .map(|f| {
                let [a, b, c] = self.face_vertices(f).map(|v| self.position(v));
                let n = cross(b, c);
                (a[0] * n[0] + a[1] * n[1] + a[2] * n[2]) / 6.0
            })
            .sum()
    }

    /// The axis-aligned bounding box `(min, max)` of the live vertices, `None` when there are none.
    pub fn bounding_box(&self) -> Option<([f64; 3], [f64; 3])> {
        let mut it = self.vertices().map(|v| self.position(v));
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
                [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
            )
        }))
    }

    /// Whether `v` is manifold: always true for a mesh passing `validate()`; kept as a query
    /// so callers can state the intent.
    pub fn is_manifold_vertex(&self, v: VertexId) -> bool {
        self.outgoing_halfedges(v)
            .filter(|&h| self.is_boundary_halfedge(h))
            .count()
            <= 1
    }
}
