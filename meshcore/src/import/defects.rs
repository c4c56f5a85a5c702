//! Defect detection on a raw face list ([`inspect`]), before any half-edge structure exists.
//!
//! Definitions (each defect names the input indices involved):
//! - A face is *valid* when its three indices are in range and distinct. Edge, fan, orientation,
//!   component and boundary analysis runs over the valid faces (degenerate and duplicate faces
//!   included, since they are topologically well formed); so one bad face can appear in more
//!   than one class, e.g. two copies of a triangle with the same winding are a duplicate group
//!   and three orientation conflicts.
//! - *Degenerate*: a valid face whose vertices are finite and that
//!   [`ImportOptions::area_tolerance`] calls flat (by default, an area of at most `1e-12` times
//!   its longest edge squared: the shared test of [`degeneracy`](crate::degeneracy)).
//! - *Duplicate*: valid faces with the same vertex set, in either winding; reported as groups.
//! - *Non-manifold edge*: a vertex pair used by more than two valid faces.
//! - *Non-manifold vertex*: the valid faces around the vertex form more than one fan, two faces
//!   being in the same fan when they are linked by a chain of faces sharing edges at the vertex
//!   (like libigl's `is_vertex_manifold`, faces on a non-manifold edge count as linked).
//! - *Orientation conflict*: an edge with exactly two valid faces that both traverse it in the
//!   same direction.
//! - *Unreferenced vertex*: no in-range index of any face names it.
//!
//! Summary counts: `edges` are the unique undirected vertex pairs of the valid faces;
//! `components` are the connected components of the referenced vertices through the valid
//! faces (vertices joined by a shared vertex count as connected, unreferenced vertices are not
//! components: libigl's `vertex_components` would count each isolated vertex, pymeshlab's
//! `connected_components_number` splits a bowtie; both agree with this count on meshes without
//! those defects); `boundary_loops` are the connected components of the graph of boundary
//! edges (edges with one valid face; two holes touching at a bowtie vertex are one loop here,
//! while libigl's `boundary_loop_all` walks them as two; without bowties on the boundary all
//! agree); `euler_characteristic` is `V - E + F` with `V` every vertex of the input and `F`
//! the valid faces.
//!
//! ```
//! use meshcore::import::{inspect, ImportOptions};
//! // A bowtie: two triangles sharing only vertex 2.
//! let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 0.0], [0.0, 2.0, 0.0], [1.0, 2.0, 0.0]];
//! let r = inspect(&p, &[[0u32, 1, 2], [2, 4, 3]], &ImportOptions::default()).unwrap();
//! assert_eq!(r.non_manifold_vertices.len(), 1);
//! assert_eq!(r.non_manifold_vertices[0].vertex, 2);
//! assert_eq!(r.non_manifold_vertices[0].fans, 2);
//! assert_eq!((r.components, r.boundary_loops, r.euler_characteristic), (1, 1, 1));
//! ```

use super::edge_table::{corner_at, runs_forward, EdgeTable};
use super::input::{widen_faces, widen_positions, Coordinate, FaceIndex};
use super::{ImportError, ImportOptions};
use crate::buckets::BucketSizes;
use crate::union_find::UnionFind;
use std::fmt;

/// A face index that does not name a vertex (negative or `>=` the vertex count).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct OutOfRangeIndex {
    /// The face.
    pub face: u32,
    /// The corner (0, 1 or 2).
    pub corner: u8,
    /// The index as given.
    pub value: i64,
}

/// A face that names the same vertex twice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RepeatedVertexFace {
    /// The face.
    pub face: u32,
    /// The repeated vertex.
    pub vertex: u32,
}

/// A face whose area is at most the tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct DegenerateFace {
    /// The face.
    pub face: u32,
    /// Its area.
    pub area: f64,
    /// Its area over its longest edge squared (what the default, relative test compares).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub ratio: f64,
}

/// A vertex pair shared by more than two faces.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct NonManifoldEdge {
    /// The two vertices, smaller first.
    pub vertices: [u32; 2],
    /// The faces using the pair, ascending.
    pub faces: Vec<u32>,
}

/// A vertex whose faces form more than one fan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct NonManifoldVertex {
    /// The vertex.
    pub vertex: u32,
    /// The number of fans (at least 2).
    pub fans: u32,
}

/// Two faces traversing their shared edge in the same direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct OrientationConflict {
    /// The directed edge `from -> to` that both faces traverse.
    #[cfg_attr(feature = "serde", serde(rename = "edge"))]
    pub vertices: [u32; 2],
    /// The two faces, ascending.
    pub faces: [u32; 2],
}

/// Every defect of a raw face list, with the offending indices, and its summary counts.
///
/// All lists are sorted by their first index.
///
/// ```
/// use meshcore::import::{inspect, ImportOptions};
/// let p = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let r = inspect(&p, &[[0i64, 1, 2], [0, 1, 7]], &ImportOptions::default()).unwrap();
/// assert_eq!(r.out_of_range_indices[0].face, 1);
/// assert_eq!(r.out_of_range_indices[0].value, 7);
/// assert!(!r.is_clean());
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DefectReport {
    /// Number of input vertices.
    pub vertices: usize,
    /// Number of input faces.
    pub faces: usize,
    /// Faces with three distinct in-range indices.
    pub valid_faces: usize,
    /// Unique undirected vertex pairs over the valid faces.
    pub edges: usize,
    /// Edges with exactly one valid face.
    pub boundary_edges: usize,
    /// Connected components of the referenced vertices (see the module doc).
    pub components: usize,
    /// Connected components of the boundary-edge graph.
    pub boundary_loops: usize,
    /// `vertices - edges + valid_faces`.
    pub euler_characteristic: i64,
    /// Negative or too large indices.
    pub out_of_range_indices: Vec<OutOfRangeIndex>,
    /// Vertices with a NaN or infinite coordinate.
    pub nonfinite_vertices: Vec<u32>,
    /// Vertices with a finite coordinate outside the [supported range](crate::range)
    /// (magnitude above 2^100); both import modes refuse them.
    pub out_of_range_vertices: Vec<u32>,
    /// In-range faces naming a vertex twice.
    pub repeated_vertex_faces: Vec<RepeatedVertexFace>,
    /// Valid faces with area at most the tolerance.
    pub degenerate_faces: Vec<DegenerateFace>,
    /// Groups (two or more, ascending) of valid faces with the same vertex set.
    pub duplicate_faces: Vec<Vec<u32>>,
    /// Vertex pairs with more than two valid faces.
    pub non_manifold_edges: Vec<NonManifoldEdge>,
    /// Vertices whose valid faces form more than one fan.
    pub non_manifold_vertices: Vec<NonManifoldVertex>,
    /// Edges whose two valid faces traverse them in the same direction.
    pub orientation_conflicts: Vec<OrientationConflict>,
    /// Vertices named by no in-range index.
    pub unreferenced_vertices: Vec<u32>,
}

impl DefectReport {
    /// Whether no defect of any class was found.
    ///
    /// ```
    /// use meshcore::import::{inspect, ImportOptions};
    /// let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// assert!(inspect(&p, &[[0u32, 1, 2]], &ImportOptions::default()).unwrap().is_clean());
    /// ```
    pub fn is_clean(&self) -> bool {
        self.n_defects() == 0
    }

    /// The total number of reported defects over all classes (a duplicate group counts once).
    pub fn n_defects(&self) -> usize {
        self.out_of_range_indices.len()
            + self.nonfinite_vertices.len()
            + self.out_of_range_vertices.len()
            + self.repeated_vertex_faces.len()
            + self.degenerate_faces.len()
            + self.duplicate_faces.len()
            + self.non_manifold_edges.len()
            + self.non_manifold_vertices.len()
            + self.orientation_conflicts.len()
            + self.unreferenced_vertices.len()
    }
}

/// A one-line summary: the count of each non-empty class and its first instance.
impl fmt::Display for DefectReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts: Vec<String> = Vec::new();
        if let Some(d) = self.out_of_range_indices.first() {
            parts.push(format!(
                "{} out-of-range indices (first: face {} corner {} = {})",
                self.out_of_range_indices.len(),
                d.face,
                d.corner,
                d.value
            ));
        }
        if let Some(v) = self.nonfinite_vertices.first() {
            parts.push(format!(
                "{} non-finite vertices (first: {v})",
                self.nonfinite_vertices.len()
            ));
        }
        if let Some(v) = self.out_of_range_vertices.first() {
            parts.push(format!(
                "{} vertices outside the supported coordinate range (first: {v})",
                self.out_of_range_vertices.len()
            ));
        }
        if let Some(d) = self.repeated_vertex_faces.first() {
            parts.push(format!(
                "{} faces repeating a vertex (first: face {} repeats {})",
                self.repeated_vertex_faces.len(),
                d.face,
                d.vertex
            ));
        }
        if let Some(d) = self.degenerate_faces.first() {
            parts.push(format!(
                "{} degenerate faces (first: face {}, area {:e}, {:e} of its longest edge squared)",
                self.degenerate_faces.len(),
                d.face,
                d.area,
                d.ratio
            ));
        }
        if let Some(g) = self.duplicate_faces.first() {
            parts.push(format!(
                "{} duplicate face groups (first: faces {g:?})",
                self.duplicate_faces.len()
            ));
        }
        if let Some(d) = self.non_manifold_edges.first() {
            parts.push(format!(
                "{} non-manifold edges (first: {}-{} with faces {:?})",
                self.non_manifold_edges.len(),
                d.vertices[0],
                d.vertices[1],
                d.faces
            ));
        }
        if let Some(d) = self.non_manifold_vertices.first() {
            parts.push(format!(
                "{} non-manifold vertices (first: {} with {} fans)",
                self.non_manifold_vertices.len(),
                d.vertex,
                d.fans
            ));
        }
        if let Some(d) = self.orientation_conflicts.first() {
            parts.push(format!(
                "{} orientation conflicts (first: faces {} and {} both run {}->{})",
                self.orientation_conflicts.len(),
                d.faces[0],
                d.faces[1],
                d.vertices[0],
                d.vertices[1]
            ));
        }
        if let Some(v) = self.unreferenced_vertices.first() {
            parts.push(format!(
                "{} unreferenced vertices (first: {v})",
                self.unreferenced_vertices.len()
            ));
        }
        if parts.is_empty() {
            write!(f, "no defects")
        } else {
            write!(f, "{}", parts.join("; "))
        }
    }
}

/// Detects every defect class of a raw face list; see the [module doc](self) for definitions.
///
/// Fails only with [`ImportError::Array`] (too many elements) or
/// [`ImportError::InvalidOptions`].
///
/// ```
/// use meshcore::import::{inspect, ImportOptions};
/// // A closed tetrahedron with face 3 wound the wrong way.
/// let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
/// let f = [[0u32, 2, 1], [0, 1, 3], [1, 2, 3], [0, 2, 3]];
/// let r = inspect(&p, &f, &ImportOptions::default()).unwrap();
/// assert_eq!(r.orientation_conflicts.len(), 3);
/// assert_eq!((r.edges, r.euler_characteristic, r.boundary_loops), (6, 2, 0));
/// ```
pub fn inspect<C: Coordinate, I: FaceIndex>(
    positions: &[[C; 3]],
    faces: &[[I; 3]],
    opts: &ImportOptions,
) -> Result<DefectReport, ImportError> {
    let p = widen_positions(positions);
    let f = widen_faces(faces);
    analyze(&p, &f, opts).map(|a| a.report)
}

/// The analysis with the per-face classification that repair reuses.
pub(crate) struct Analysis {
    pub(crate) report: DefectReport,
    /// The faces as `u32` (meaningful only where `valid[f]`).
    pub(crate) tris: Vec<[u32; 3]>,
    /// Whether face `f` has three distinct in-range indices.
    pub(crate) valid: Vec<bool>,
}

/// Checks the sizes and options every entry point accepts.
pub(crate) fn check_limits(
    n_vertices: usize,
    n_faces: usize,
    opts: &ImportOptions,
) -> Result<(), ImportError> {
    if let Err(e) = opts.area_tolerance.check() {
        return Err(ImportError::InvalidOptions(e.to_string()));
    }
    crate::arrays::check_counts(n_vertices, n_faces)?;
    Ok(())
}

/// The full analysis on widened arrays.
pub(crate) fn analyze(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
    opts: &ImportOptions,
) -> Result<Analysis, ImportError> {
    let n = positions.len();
    let m = faces.len();
    check_limits(n, m, opts)?;
    let mut r = DefectReport {
        vertices: n,
        faces: m,
        ..DefectReport::default()
    };

    let finite: Vec<bool> = positions
        .iter()
        .map(|p| p.iter().all(|c| c.is_finite()))
        .collect();
    r.nonfinite_vertices = (0..n).filter(|&v| !finite[v]).map(|v| v as u32).collect();
    r.out_of_range_vertices = (0..n)
        .filter(|&v| finite[v] && crate::range::check_point(v, positions[v]).is_err())
        .map(|v| v as u32)
        .collect();
    let (tris, valid) = classify_faces(positions, faces, &finite, opts, &mut r);
    r.duplicate_faces = duplicate_groups(&tris, &valid);
    let boundary_loops = edge_defects(n, &tris, &valid, &mut r);
    r.components = count_components(n, &tris, &valid);
    r.boundary_loops = boundary_loops;
    r.euler_characteristic = n as i64 - r.edges as i64 + r.valid_faces as i64;
    Ok(Analysis {
        report: r,
        tris,
        valid,
    })
}

/// The per-face classification into `r` (out-of-range indices, repeated vertices, degenerate
/// faces among those with finite vertices, the valid and the unreferenced counts): the faces
/// as `u32` and whether each has three distinct in-range indices.
fn classify_faces(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
    finite: &[bool],
    opts: &ImportOptions,
    r: &mut DefectReport,
) -> (Vec<[u32; 3]>, Vec<bool>) {
    let n = positions.len();
    let m = faces.len();
    let mut referenced = vec![false; n];
    let mut tris = vec![[0u32; 3]; m];
    let mut valid = vec![false; m];
    for (fi, t) in faces.iter().enumerate() {
        let mut ok = true;
        for (k, &x) in t.iter().enumerate() {
            if x < 0 || x >= n as i64 {
                r.out_of_range_indices.push(OutOfRangeIndex {
                    face: fi as u32,
                    corner: k as u8,
                    value: x,
                });
                ok = false;
            } else {
                referenced[x as usize] = true;
                tris[fi][k] = x as u32;
            }
        }
        if !ok {
            continue;
        }
        let [a, b, c] = tris[fi];
        if a == b || a == c || b == c {
            let vertex = if a == b || a == c { a } else { b };
            r.repeated_vertex_faces.push(RepeatedVertexFace {
                face: fi as u32,
                vertex,
            });
            continue;
        }
        valid[fi] = true;
        if finite[a as usize] && finite[b as usize] && finite[c as usize] {
            let m = crate::degeneracy::measure(
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            if opts.area_tolerance.is_degenerate_measure(m) {
                r.degenerate_faces.push(DegenerateFace {
                    face: fi as u32,
                    area: m.area,
                    ratio: m.ratio,
                });
            }
        }
    }
    r.valid_faces = valid.iter().filter(|&&x| x).count();
    r.unreferenced_vertices = (0..n)
        .filter(|&v| !referenced[v])
        .map(|v| v as u32)
        .collect();
    (tris, valid)
}

/// The edge defects of the valid faces into `r`: edge and boundary edge counts, orientation
/// conflicts, non-manifold edges and (fans unioned across every shared edge) non-manifold
/// vertices. Returns the number of boundary loops over the `n` vertices.
fn edge_defects(n: usize, tris: &[[u32; 3]], valid: &[bool], r: &mut DefectReport) -> usize {
    let table = EdgeTable::new(tris, |f| valid[f]);
    r.edges = table.n_edges();
    let mut fans = UnionFind::new(3 * tris.len());
    let mut boundary = UnionFind::new(n);
    let mut on_boundary = vec![false; n];
    for e in table.iter() {
        let (lo, hi) = (e[0].lo(), e[0].hi());
        match e.len() {
            1 => {
                r.boundary_edges += 1;
                boundary.union(lo, hi);
                on_boundary[lo as usize] = true;
                on_boundary[hi as usize] = true;
            }
            2 => {
                let (s0, s1) = (e[0], e[1]);
                let (t0, t1) = (&tris[s0.face() as usize], &tris[s1.face() as usize]);
                let fwd = runs_forward(t0, s0);
                if fwd == runs_forward(t1, s1) {
                    let vertices = if fwd { [lo, hi] } else { [hi, lo] };
                    r.orientation_conflicts.push(OrientationConflict {
                        vertices,
                        faces: [s0.face(), s1.face()],
                    });
                }
            }
            _ => {
                let mut fs: Vec<u32> = e.iter().map(|s| s.face()).collect();
                fs.dedup();
                r.non_manifold_edges.push(NonManifoldEdge {
                    vertices: [lo, hi],
                    faces: fs,
                });
            }
        }
        let s0 = e[0];
        let t0 = &tris[s0.face() as usize];
        for &s in &e[1..] {
            let t = &tris[s.face() as usize];
            fans.union(corner_at(t0, s0, lo), corner_at(t, s, lo));
            fans.union(corner_at(t0, s0, hi), corner_at(t, s, hi));
        }
    }
    r.non_manifold_edges.sort_by_key(|e| e.vertices);
    r.orientation_conflicts.sort_by_key(|c| c.faces);
    r.non_manifold_vertices = count_fans(n, tris, valid, &mut fans)
        .into_iter()
        .enumerate()
        .filter(|&(_, k)| k > 1)
        .map(|(v, k)| NonManifoldVertex {
            vertex: v as u32,
            fans: k,
        })
        .collect();
    (0..n)
        .filter(|&v| on_boundary[v] && boundary.find(v as u32) == v as u32)
        .count()
}

/// Components through shared vertices, over the vertices the valid faces use.
fn count_components(n: usize, tris: &[[u32; 3]], valid: &[bool]) -> usize {
    let mut comp = UnionFind::new(n);
    let mut used = vec![false; n];
    for (fi, t) in tris.iter().enumerate() {
        if valid[fi] {
            comp.union(t[0], t[1]);
            comp.union(t[0], t[2]);
            for &v in t {
                used[v as usize] = true;
            }
        }
    }
    (0..n)
        .filter(|&v| used[v] && comp.find(v as u32) == v as u32)
        .count()
}

/// Groups of valid faces with the same sorted vertex triple (bucketed by smallest vertex).
fn duplicate_groups(tris: &[[u32; 3]], valid: &[bool]) -> Vec<Vec<u32>> {
    let n_v = tris
        .iter()
        .zip(valid)
        .filter(|x| *x.1)
        .map(|(t, _)| t[0].max(t[1]).max(t[2]) as usize + 1)
        .max()
        .unwrap_or(0);
    // Counted by the smallest vertex directly: cheaper than sorting every triple twice.
    let mut sizes = BucketSizes::new(n_v);
    for (t, _) in tris.iter().zip(valid).filter(|x| *x.1) {
        sizes.count(t[0].min(t[1]).min(t[2]));
    }
    let mut keyed = sizes.into_buckets(
        tris.iter()
            .zip(valid)
            .enumerate()
            .filter(|&(_, (_, &ok))| ok)
            .map(|(f, (t, _))| {
                let mut s = *t;
                s.sort_unstable();
                (s[0], (s, f as u32))
            }),
    );
    let mut groups = Vec::new();
    for v in 0..n_v {
        let bucket = keyed.get_mut(v);
        if bucket.len() < 2 {
            continue;
        }
        bucket.sort_unstable();
        let mut i = 0;
        while i < bucket.len() {
            let mut j = i + 1;
            while j < bucket.len() && bucket[j].0 == bucket[i].0 {
                j += 1;
            }
            if j - i > 1 {
                groups.push(bucket[i..j].iter().map(|x| x.1).collect::<Vec<u32>>());
            }
            i = j;
        }
    }
    groups.sort_unstable_by_key(|g| g[0]);
    groups
}

/// The number of distinct fan roots among each vertex's corners (0 for unused vertices),
/// with the corners bucketed by vertex.
pub(crate) fn count_fans(
    n: usize,
    tris: &[[u32; 3]],
    valid: &[bool],
    fans: &mut UnionFind,
) -> Vec<u32> {
    // Counted first, then placed: `find` needs `fans` mutably, so the roots are made once.
    let mut sizes = BucketSizes::new(n);
    for (t, _) in tris.iter().zip(valid).filter(|x| *x.1) {
        for &v in t {
            sizes.count(v);
        }
    }
    let mut roots = sizes.into_buckets(
        tris.iter()
            .zip(valid)
            .enumerate()
            .filter(|&(_, (_, &ok))| ok)
            .flat_map(|(fi, (t, _))| [0, 1, 2].map(|k| (t[k], fans.find((3 * fi + k) as u32)))),
    );
    (0..n)
        .map(|v| {
            let bucket = roots.get_mut(v);
            bucket.sort_unstable();
            bucket
                .iter()
                .enumerate()
                .filter(|&(i, r)| i == 0 || bucket[i - 1] != *r)
                .count() as u32
        })
        .collect()
}
