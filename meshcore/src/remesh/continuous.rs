//! One step of continuous remeshing (Palfinger 2022): collapse -> split -> flip, driven by a
//! per-vertex reference edge length `ref`, with `min = 0.5 ref` and `max = 1.5 ref`.
//!
//! - Collapse: every face that is flipped (its normal against the sum of its vertices' normals)
//!   or tiny (area below `0.5 min^2`, `min` from the mean reference of its corners) nominates its
//!   shortest edge; so does a face whose shortest edge is below `min` (an addition to the
//!   reference, which relies on the optimiser's smoothing to lengthen short edges; here no vertex
//!   moves otherwise). Nominated edges are collapsed to their midpoint, shortest first, as an
//!   independent set (no two collapses share a vertex or a neighbour), when the link condition
//!   holds, no end is locked and no edge longer than `max` would appear.
//! - Split: every edge longer than the mean of its ends' `max` is split at its midpoint (one
//!   pass, longest first; an edge with a locked end is left alone).
//! - Flip: one pass over the interior edges in index order: an edge is flipped when that lowers
//!   the squared deviation of the four vertices' valences from their targets (6 inside, 4 on
//!   the boundary), no vertex is locked, the new edge is not longer than `max` and neither new
//!   face turns against the old faces.
//!
//! No randomness: the result depends only on the input. Vertex attributes travel by their rules
//! (an `Interpolate` column is averaged by splits and collapses), and so does the reference
//! length, returned for the next step. Corner attributes (UVs) are interpolated like positions
//! by splits and collapses; UV seams (see [`seams`](super::seams)) are kept: a vertex on a seam
//! is never collapsed and a seam edge never flipped, so no face straddles a seam. No vertex
//! moves except by a split or a collapse, which the provenance matrix records:
//! `V_out = P * V_in`.
//!
//! ```
//! use meshcore::remesh::continuous::{continuous_remesh_step, ContinuousParams, EdgeLength};
//! use meshcore::{generate, Mesh};
//! let (v, f) = generate::grid(3, 3);
//! let mesh = Mesh::from_triangles(v, &f).unwrap();
//! let step = continuous_remesh_step(&mesh, &ContinuousParams::new(EdgeLength::Uniform(0.4))).unwrap();
//! assert!(step.report.splits > 0);
//! assert_eq!(step.provenance.rows(), step.mesh.n_vertices());
//! assert_eq!(step.edge_length.len(), step.mesh.n_vertices());
//! step.mesh.validate().unwrap();
//! ```

use super::provenance::RowArena;
use super::seams::{seam_edges, seam_vertices};
use crate::handles::{EdgeId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use crate::vector::{cross, dot, norm, sub};
use sprs::CsMat;

/// The reference edge length: one value for all vertices, or one per vertex slot.
#[derive(Debug, Clone, PartialEq)]
pub enum EdgeLength {
    /// The same reference length everywhere.
    Uniform(f64),
    /// One reference length per vertex slot of the input mesh.
    PerVertex(Vec<f64>),
}

/// Parameters of [`continuous_remesh_step`].
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousParams {
    /// The reference edge length.
    pub edge_length: EdgeLength,
    /// Per-vertex lock flags (empty: nothing locked). Locked vertices are never moved, and no
    /// collapse, split or flip involves them.
    pub locked: Vec<bool>,
    /// Whether to run the flip pass.
    pub flip: bool,
}

impl ContinuousParams {
    /// Defaults: nothing locked, flips on.
    pub fn new(edge_length: EdgeLength) -> Self {
        ContinuousParams {
            edge_length,
            locked: Vec::new(),
            flip: true,
        }
    }
}

/// What [`continuous_remesh_step`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ContinuousReport {
    /// Input vertex count.
    pub vertices_in: usize,
    /// Input face count.
    pub faces_in: usize,
    /// Output vertex count.
    pub vertices_out: usize,
    /// Output face count.
    pub faces_out: usize,
    /// Edge collapses.
    pub collapses: usize,
    /// Edge splits.
    pub splits: usize,
    /// Edge flips.
    pub flips: usize,
}

/// The result of one step.
#[derive(Debug, Clone)]
pub struct ContinuousStep {
    /// The remeshed mesh (compact).
    pub mesh: Mesh,
    /// `N_out x N_in`, non-negative, rows summing to 1: `V_out = P * V_in`.
    pub provenance: CsMat<f64>,
    /// Output face -> the input face it descends from.
    pub face_provenance: Vec<u32>,
    /// The reference edge length per output vertex (averaged like the other attributes).
    pub edge_length: Vec<f64>,
    /// What was done.
    pub report: ContinuousReport,
}

/// Why the step could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinuousError {
    /// A reference length is not positive and finite.
    #[error("reference edge length of vertex {vertex} is {value}, not positive and finite")]
    InvalidEdgeLength {
        /// The vertex slot (0 for a uniform length).
        vertex: usize,
        /// The value.
        value: f64,
    },
    /// The per-vertex lengths have another count than the mesh's vertex slots.
    #[error("{got} reference edge lengths for {expected} vertex slots")]
    EdgeLengthCount {
        /// Vertex slots.
        expected: usize,
        /// Given values.
        got: usize,
    },
    /// The lock flags have another count than the mesh's vertex slots.
    #[error("{got} lock flags for {expected} vertex slots")]
    LockedLength {
        /// Vertex slots.
        expected: usize,
        /// Given flags.
        got: usize,
    },
    /// A vertex position is NaN, infinite or outside the [supported range](crate::range).
    #[error(transparent)]
    Coordinate(#[from] crate::range::CoordinateError),
}

struct Work {
    mesh: Mesh,
    rows: RowArena,
    len: Vec<f64>,
    locked: Vec<bool>,
    src_face: Vec<u32>,
    report: ContinuousReport,
    /// Scratch for `mix_corners_for_collapse` (reused, not allocated per collapse).
    corner_scratch: Vec<usize>,
}

impl Work {
    fn edge_length(&self, e: EdgeId) -> f64 {
        self.mesh.edge_length(e)
    }

    /// `min` of an edge: half the mean reference length of its ends.
    fn min_len(&self, e: EdgeId) -> f64 {
        let [a, b] = self.mesh.edge_vertices(e);
        0.25 * (self.len[a.index()] + self.len[b.index()])
    }

    fn vertex_normal(&self, v: VertexId) -> [f64; 3] {
        let mut n = [0.0; 3];
        for f in self.mesh.vertex_faces(v) {
            let a = self.mesh.face_area_vector(f);
            n = [n[0] + a[0], n[1] + a[1], n[2] + a[2]];
        }
        n
    }

    fn collapse_pass(&mut self) {
        let m = &self.mesh;
        let normals: Vec<[f64; 3]> = (0..m.vertex_capacity())
            .map(|i| {
                if m.is_valid_vertex(VertexId(i as u32)) {
                    self.vertex_normal(VertexId(i as u32))
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let mut nominated: Vec<(f64, HalfedgeId)> = Vec::new();
        for f in m.faces() {
            let vs = m.face_vertices(f);
            let a = m.face_area_vector(f);
            let n = normals[vs[0].index()];
            let n = vs[1..].iter().fold(n, |s, v| {
                let x = normals[v.index()];
                [s[0] + x[0], s[1] + x[1], s[2] + x[2]]
            });
            let min_len = 0.5 * vs.iter().map(|v| self.len[v.index()]).sum::<f64>() / 3.0;
            let flipped = dot(a, n) < 0.0;
            let tiny = 0.5 * norm(a) < 0.5 * min_len * min_len;
            let best = m
                .face_corners(f)
                .into_iter()
                .map(|h| (self.edge_length(h.edge()), h))
                .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            if let Some(b) = best {
                let short = b.0 < self.min_len(b.1.edge());
                if flipped || tiny || short {
                    nominated.push(b);
                }
            }
        }
        nominated.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        nominated.dedup_by_key(|x| x.1.edge());
        let mut blocked = vec![false; self.mesh.vertex_capacity()];
        // Vertices on UV seams never move: a collapse would drag the seam (collapses keep the
        // seam flags of every other edge: they never touch an edge at a seam vertex).
        let corners = self.mesh.corner_attributes();
        let on_seam = if corners.has_columns() {
            seam_vertices(&self.mesh, &seam_edges(&self.mesh, corners))
        } else {
            Vec::new()
        };
        for (_, h) in nominated {
            if !self.mesh.is_valid_halfedge(h) {
                continue;
            }
            let (v0, v1) = (self.mesh.from_vertex(h), self.mesh.to_vertex(h));
            if blocked[v0.index()] || blocked[v1.index()] {
                continue;
            }
            if self.locked[v0.index()] || self.locked[v1.index()] {
                continue;
            }
            if !on_seam.is_empty() && (on_seam[v0.index()] || on_seam[v1.index()]) {
                continue;
            }
            if self.mesh.check_collapse(h).is_err() {
                continue;
            }
            let ring: Vec<VertexId> = self
                .mesh
                .vertex_neighbors(v0)
                .chain(self.mesh.vertex_neighbors(v1))
                .collect();
            // No edge longer than max may appear.
            let (p0, p1) = (self.mesh.position(v0), self.mesh.position(v1));
            let mid = [0, 1, 2].map(|k| 0.5 * p0[k] + 0.5 * p1[k]);
            let l_mid = 0.5 * (self.len[v0.index()] + self.len[v1.index()]);
            let too_long = ring.iter().any(|&w| {
                w != v0
                    && w != v1
                    && norm(sub(self.mesh.position(w), mid)) > 0.75 * (l_mid + self.len[w.index()])
            });
            if too_long {
                continue;
            }
            if !on_seam.is_empty() {
                self.mix_corners_for_collapse(h);
            }
            if self.mesh.collapse_edge_at(h, 0.5).is_err() {
                continue;
            }
            self.rows.mix(v1.index(), v0.index(), v1.index(), 0.5);
            self.len[v1.index()] = 0.5 * (self.len[v0.index()] + self.len[v1.index()]);
            for v in ring.into_iter().chain([v0, v1]) {
                blocked[v.index()] = true;
            }
            self.report.collapses += 1;
        }
    }

    /// Before the midpoint collapse of `h` (checked allowed, neither end on a seam): every
    /// corner at either end takes the mean of the values at the two ends (one value per end,
    /// as no seam passes there), so the corners of the merged vertex are interpolated like its
    /// position (the collapse itself keeps corner values).
    fn mix_corners_for_collapse(&mut self, h: HalfedgeId) {
        let m = &self.mesh;
        let (v0, v1) = (m.from_vertex(h), m.to_vertex(h));
        let Some(f) = m.face(h).or_else(|| m.face(h.twin())) else {
            return;
        };
        let (Some(c0), Some(c1)) = (m.corner(f, v0), m.corner(f, v1)) else {
            return;
        };
        let mut corners = std::mem::take(&mut self.corner_scratch);
        corners.clear();
        corners.extend(
            [v0, v1]
                .into_iter()
                .flat_map(|v| m.vertex_faces(v).filter_map(move |g| m.corner(g, v)))
                .map(|k| k.index())
                .filter(|&k| k != c0.index() && k != c1.index()),
        );
        let mean = [(c0.index(), 0.5), (c1.index(), 0.5)];
        for &k in &corners {
            self.mesh.corner_attrs.assign(k, &mean);
        }
        self.corner_scratch = corners;
    }

    fn split_pass(&mut self) {
        let mut long: Vec<(f64, EdgeId)> = self
            .mesh
            .edges()
            .filter_map(|e| {
                let [a, b] = self.mesh.edge_vertices(e);
                if self.locked[a.index()] || self.locked[b.index()] {
                    return None;
                }
                let max = 0.5 * 1.5 * (self.len[a.index()] + self.len[b.index()]);
                let l = self.edge_length(e);
                (l > max).then_some((l, e))
            })
            .collect();
        long.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
        for (_, e) in long {
            let h = e.halfedge(0);
            let (a, b) = (self.mesh.from_vertex(h), self.mesh.to_vertex(h));
            let faces = [self.mesh.face(h), self.mesh.face(h.twin())];
            if self.mesh.split_edge(e, 0.5).is_err() {
                continue;
            }
            self.rows.push_mix(a.index(), b.index(), 0.5);
            self.len
                .push(0.5 * (self.len[a.index()] + self.len[b.index()]));
            self.locked.push(false);
            for f in faces.into_iter().flatten() {
                self.src_face.push(self.src_face[f.index()]);
            }
            self.report.splits += 1;
        }
    }

    fn target(&self, v: VertexId) -> i64 {
        if self.mesh.is_boundary_vertex(v) {
            4
        } else {
            6
        }
    }

    fn flip_pass(&mut self) {
        let edges: Vec<EdgeId> = self.mesh.edges().collect();
        // UV seams are never flipped (a flip keeps every other edge's seam flag: the new
        // diagonal's faces take their corners from one side).
        let corners = self.mesh.corner_attributes();
        let seams = if corners.has_columns() {
            seam_edges(&self.mesh, corners)
        } else {
            Vec::new()
        };
        for e in edges {
            let m = &self.mesh;
            if seams.get(e.index()).copied().unwrap_or(false) {
                continue;
            }
            if m.check_flip(e).is_err() {
                continue;
            }
            let h = e.halfedge(0);
            let o = h.twin();
            let (a, b) = (m.from_vertex(h), m.to_vertex(h));
            let (c, d) = (m.to_vertex(m.next(h)), m.to_vertex(m.next(o)));
            if [a, b, c, d].iter().any(|v| self.locked[v.index()]) {
                continue;
            }
            let dev = |v: VertexId, delta: i64| {
                let x = m.valence(v) as i64 + delta - self.target(v);
                x * x
            };
            let before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0);
            let after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1);
            if after >= before {
                continue;
            }
            // No edge longer than max may appear.
            let max_cd = 0.75 * (self.len[c.index()] + self.len[d.index()]);
            if norm(sub(m.position(c), m.position(d))) > max_cd {
                continue;
            }
            let p = |v: VertexId| m.position(v);
            let (Some(f), Some(g)) = (m.face(h), m.face(o)) else {
                continue;
            };
            let (nf, ng) = (m.face_area_vector(f), m.face_area_vector(g));
            let n1 = cross(sub(p(d), p(a)), sub(p(c), p(a)));
            let n2 = cross(sub(p(c), p(b)), sub(p(d), p(b)));
            let ok = [n1, n2]
                .iter()
                .all(|n| dot(*n, nf) > 0.0 && dot(*n, ng) > 0.0);
            if ok && self.mesh.flip_edge(e).is_ok() {
                self.report.flips += 1;
            }
        }
    }
}

/// Runs one continuous remeshing step; see the [module docs](self).
pub fn continuous_remesh_step(
    mesh: &Mesh,
    params: &ContinuousParams,
) -> Result<ContinuousStep, ContinuousError> {
    let cap = mesh.vertex_capacity();
    let len_slots: Vec<f64> = match &params.edge_length {
        EdgeLength::Uniform(l) => {
            if !(l.is_finite() && *l > 0.0) {
                return Err(ContinuousError::InvalidEdgeLength {
                    vertex: 0,
                    value: *l,
                });
            }
            vec![*l; cap]
        }
        EdgeLength::PerVertex(ls) => {
            if ls.len() != cap {
                return Err(ContinuousError::EdgeLengthCount {
                    expected: cap,
                    got: ls.len(),
                });
            }
            for v in mesh.vertices() {
                let l = ls[v.index()];
                if !(l.is_finite() && l > 0.0) {
                    return Err(ContinuousError::InvalidEdgeLength {
                        vertex: v.index(),
                        value: l,
                    });
                }
            }
            ls.clone()
        }
    };
    if !params.locked.is_empty() && params.locked.len() != cap {
        return Err(ContinuousError::LockedLength {
            expected: cap,
            got: params.locked.len(),
        });
    }
    crate::range::check_mesh_coordinates(mesh)?;
    let mut m = mesh.clone();
    let maps = m.compact();
    let live: Vec<usize> = (0..cap).filter(|&i| maps.vertices[i].is_valid()).collect();
    let n_in = m.n_vertices();
    let mut w = Work {
        rows: RowArena::identity(n_in),
        len: live.iter().map(|&i| len_slots[i]).collect(),
        locked: if params.locked.is_empty() {
            vec![false; n_in]
        } else {
            live.iter().map(|&i| params.locked[i]).collect()
        },
        src_face: (0..m.face_capacity() as u32).collect(),
        corner_scratch: Vec::new(),
        report: ContinuousReport {
            vertices_in: n_in,
            faces_in: m.n_faces(),
            ..Default::default()
        },
        mesh: m,
    };
    w.collapse_pass();
    w.split_pass();
    if params.flip {
        w.flip_pass();
    }
    let maps = w.mesh.compact();
    let keep = |map: Vec<u32>| -> Vec<u32> {
        map.iter()
            .enumerate()
            .filter(|&(_, &n)| n != u32::MAX)
            .map(|(o, _)| o as u32)
            .collect()
    };
    let v_keep = keep(maps.vertices.iter().map(|v| v.0).collect());
    let f_keep = keep(maps.faces.iter().map(|f| f.0).collect());
    let edge_length: Vec<f64> = v_keep.iter().map(|&v| w.len[v as usize]).collect();
    let face_provenance: Vec<u32> = f_keep.iter().map(|&f| w.src_face[f as usize]).collect();
    let provenance = w.rows.to_csr(&v_keep, n_in);
    let mut report = w.report;
    report.vertices_out = w.mesh.n_vertices();
    report.faces_out = w.mesh.n_faces();
    Ok(ContinuousStep {
        mesh: w.mesh,
        provenance,
        face_provenance,
        edge_length,
        report,
    })
}
