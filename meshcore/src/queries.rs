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
use crate::union_find::UnionFind;
use crate::vector::{area_vector, cross, norm, sub};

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
        // Union-find over the edges (a sequential pass, no walks around vertices); labels are
        // then handed out in vertex order, so a component is numbered by its lowest vertex.
        let n = self.vertex_capacity();
        let mut sets = UnionFind::new(n);
        for e in self.edges() {
            let [a, b] = self.edge_vertices(e);
            sets.union(a.0, b.0);
        }
        let mut labels = vec![u32::MAX; n];
        let mut root_label = vec![u32::MAX; n];
        let mut count = 0u32;
        for v in self.vertices() {
            let r = sets.find(v.0) as usize;
            if root_label[r] == u32::MAX {
                root_label[r] = count;
                count += 1;
            }
            labels[v.index()] = root_label[r];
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
        area_vector(self.face_vertices(f).map(|v| self.position(v)))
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

#[cfg(test)]
mod tests {
    use crate::{generate, FaceId, Mesh};

    /// Components by walking vertex neighbourhoods, seeds in vertex order.
    fn walked_labels(m: &Mesh) -> (usize, Vec<u32>) {
        let mut labels = vec![u32::MAX; m.vertex_capacity()];
        let mut count = 0;
        for seed in m.vertices() {
            if labels[seed.index()] != u32::MAX {
                continue;
            }
            let mut stack = vec![seed];
            labels[seed.index()] = count;
            while let Some(v) = stack.pop() {
                for w in m.vertex_neighbors(v) {
                    if labels[w.index()] == u32::MAX {
                        labels[w.index()] = count;
                        stack.push(w);
                    }
                }
            }
            count += 1;
        }
        (count as usize, labels)
    }

    #[test]
    fn components_match_a_neighbourhood_walk() {
        // A grid, a sphere and an isolated vertex, numbered so the sphere comes first in places.
        let (gv, gf) = generate::grid(7, 5);
        let (sv, sf) = generate::icosphere(1);
        let mut v = sv.clone();
        v.extend(gv.iter().map(|p| [p[0] + 3.0, p[1], p[2]]));
        v.push([9.0; 3]);
        let off = sv.len() as u32;
        let mut f = sf.clone();
        f.extend(gf.iter().map(|t| t.map(|i| i + off)));
        let mut m = Mesh::from_triangles(v, &f).unwrap();
        let check = |m: &Mesh| {
            let c = m.connected_components();
            assert_eq!((c.count, c.vertex_labels), walked_labels(m));
        };
        check(&m);
        // Cutting the grid into pieces (and deleting vertices) changes the components.
        let grid_faces: Vec<FaceId> = m.faces().filter(|f| f.index() >= sf.len()).collect();
        for (k, &g) in grid_faces.iter().enumerate() {
            if k % 7 < 3 && m.delete_face(g).is_ok() {
                check(&m);
            }
        }
        assert!(m.connected_components().count > 3);
    }
}
