//! Repair mode: turns any raw face list into a consistently oriented two-manifold.
//!
//! A finite coordinate outside the [supported range](crate::range) is refused
//! ([`ImportError::Array`]): it means the wrong unit, not a defect a repair can fix.
//!
//! The steps, each recorded in the [`RepairReport`] with the input indices involved:
//! 1. Drop faces with an out-of-range index, a repeated vertex, a non-finite vertex or texture
//!    coordinate ([`obj_to_mesh`](super::obj_to_mesh)), zero area
//!    (up to the tolerance), and every duplicate but the first of each duplicate group.
//! 2. Split non-manifold edges and vertices by duplicating vertices: every vertex gets one copy
//!    per fan, where faces are linked only across edges with exactly two faces. The faces of a
//!    non-manifold edge are thereby separated along it, except that two of them may stay
//!    together when other faces link them around both ends (a face of such an edge ends its
//!    fan chain at each end, and a chain has two ends, so never more than two).
//! 3. Orient each component consistently by a breadth-first search over shared edges from its
//!    smallest face, which keeps its winding. An edge where the search meets a conflict (the
//!    component is not orientable, e.g. a Moebius band) is cut by duplicating its vertices.
//! 4. Flip every closed component whose signed volume is negative, so closed surfaces face
//!    outward.
//!
//! A final check re-derives the edges; should any still be shared by more than two faces or
//! traversed twice in one direction (which the steps above rule out), their faces are detached
//! (given their own vertices) and reported, so the result is always a valid mesh.
//! 5. Vertices no kept face uses are dropped.
//!
//! The output keeps the input order of faces and of vertices (copies of a split vertex are
//! adjacent), so a clean input comes back unchanged with identity maps.
//!
//! ```
//! use meshcore::import::{import_repair, ImportOptions};
//! // A bowtie plus a duplicate of its first face.
//! let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 0.0], [0.0, 2.0, 0.0], [1.0, 2.0, 0.0]];
//! let r = import_repair(&p, &[[0u32, 1, 2], [2, 4, 3], [1, 2, 0]], &ImportOptions::default()).unwrap();
//! assert_eq!(r.mesh.n_faces(), 2);
//! assert_eq!(r.mesh.n_vertices(), 6);
//! assert_eq!(r.vertex_map, vec![0, 1, 2, 2, 3, 4]);
//! assert_eq!(r.face_map, vec![0, 1]);
//! assert!(r.mesh.validate().is_ok());
//! ```

use super::defects::{analyze, Analysis, DefectReport};
use super::edge_table::{runs_forward, EdgeTable};
use super::fans::split_fans;
use super::input::{widen_faces, widen_positions, Coordinate, FaceIndex};
use super::{ImportError, ImportOptions};
use crate::buckets::Buckets;
use crate::mesh::Mesh;
use crate::union_find::UnionFind;

/// Why a face was dropped.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(tag = "reason", rename_all = "snake_case"))]
pub enum DropReason {
    /// Corner `corner` holds the out-of-range index `value`.
    #[cfg_attr(feature = "serde", serde(rename = "out_of_range_index"))]
    OutOfRange {
        /// The corner.
        corner: u8,
        /// The index as given.
        value: i64,
    },
    /// The face names `vertex` twice.
    RepeatedVertex {
        /// The repeated vertex.
        vertex: u32,
    },
    /// The face uses `vertex`, which has a non-finite coordinate.
    #[cfg_attr(feature = "serde", serde(rename = "nonfinite_vertex"))]
    NonFiniteVertex {
        /// The vertex.
        vertex: u32,
    },
    /// Corner `corner` uses the texture coordinate `texcoord`, which is not finite.
    #[cfg_attr(feature = "serde", serde(rename = "nonfinite_texcoord"))]
    NonFiniteTexcoord {
        /// The corner.
        corner: u8,
        /// The texture coordinate (0-based).
        texcoord: u32,
    },
    /// The face's area is at most the tolerance.
    Degenerate {
        /// Its area.
        area: f64,
    },
    /// The face repeats the vertex set of the kept face `of`.
    Duplicate {
        /// The kept face of its duplicate group.
        of: u32,
    },
}

/// A dropped input face.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct DroppedFace {
    /// The input face.
    pub face: u32,
    /// Why (serialized as `reason` and the reason's fields beside `face`).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub reason: DropReason,
}

/// An input vertex that became several output vertices.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SplitVertex {
    /// The input vertex.
    pub vertex: u32,
    /// Its output copies, ascending.
    pub copies: Vec<u32>,
}

/// An edge cut to make a non-orientable component orientable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct CutEdge {
    /// The edge's input vertices, smaller first.
    pub vertices: [u32; 2],
    /// The two input faces it separated, ascending.
    pub faces: [u32; 2],
}

/// Every repair that [`import_repair`] made, in input indices, and the defect reports before
/// and after.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RepairReport {
    /// The input's defects.
    pub before: DefectReport,
    /// The output's defects and counts (clean: no defect of any class).
    pub after: DefectReport,
    /// Dropped faces, ascending.
    pub dropped_faces: Vec<DroppedFace>,
    /// Input vertices split into several output vertices, ascending.
    pub split_vertices: Vec<SplitVertex>,
    /// Input faces detached from their neighbours (given their own vertices) by the final
    /// safety check, ascending; empty unless the earlier steps missed something.
    pub detached_faces: Vec<u32>,
    /// Edges cut because their component was not orientable.
    pub cut_edges: Vec<CutEdge>,
    /// Input faces whose winding is reversed in the output, ascending.
    pub flipped_faces: Vec<u32>,
    /// For each closed component flipped to face outward, its smallest input face.
    pub outward_flipped_components: Vec<u32>,
    /// Input vertices absent from the output (unreferenced, non-finite, or left without a
    /// face), ascending.
    pub dropped_vertices: Vec<u32>,
}

impl RepairReport {
    /// Whether the repair changed nothing.
    ///
    /// ```
    /// use meshcore::import::{import_repair, ImportOptions};
    /// let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    /// let r = import_repair(&p, &[[0u32, 1, 2]], &ImportOptions::default()).unwrap();
    /// assert!(r.report.is_noop());
    /// ```
    pub fn is_noop(&self) -> bool {
        self.dropped_faces.is_empty()
            && self.split_vertices.is_empty()
            && self.detached_faces.is_empty()
            && self.cut_edges.is_empty()
            && self.flipped_faces.is_empty()
            && self.dropped_vertices.is_empty()
    }
}

/// A repaired mesh with the maps back to the input.
#[derive(Debug, Clone)]
pub struct Repaired {
    /// The mesh; it always passes [`Mesh::validate`].
    pub mesh: Mesh,
    /// What was repaired.
    pub report: RepairReport,
    /// `vertex_map[v]` is the input vertex that output vertex `v` comes from.
    pub vertex_map: Vec<u32>,
    /// `face_map[f]` is the input face that output face `f` comes from.
    pub face_map: Vec<u32>,
    /// Corner `k` of output face `f` is corner `corner_map[f][k]` of input face `face_map[f]`
    /// (a flipped face has `[0, 2, 1]`).
    pub corner_map: Vec<[u8; 3]>,
}

/// Repairs raw arrays into a mesh; see the [module doc](self) for what is repaired.
///
/// Fails only on [`ImportError::Array`] (too many elements, or a coordinate outside the
/// supported range) or [`ImportError::InvalidOptions`]; any face soup gives a mesh that
/// passes `validate()` (possibly empty).
///
/// ```
/// use meshcore::import::{import_repair, ImportOptions};
/// // An inward-facing tetrahedron: every face is flipped.
/// let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
/// let f = [[0i32, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]];
/// let r = import_repair(&p, &f, &ImportOptions::default()).unwrap();
/// assert_eq!(r.report.flipped_faces, vec![0, 1, 2, 3]);
/// assert_eq!(r.report.outward_flipped_components, vec![0]);
/// ```
pub fn import_repair<C: Coordinate, I: FaceIndex>(
    positions: &[[C; 3]],
    faces: &[[I; 3]],
    opts: &ImportOptions,
) -> Result<Repaired, ImportError> {
    let p = widen_positions(positions);
    let f = widen_faces(faces);
    let core = repair_arrays(&p, &f, opts, &[])?;
    core.into_mesh()
}

/// The repaired arrays before the half-edge build.
pub(crate) struct RepairedArrays {
    pub(crate) positions: Vec<[f64; 3]>,
    pub(crate) tris: Vec<[u32; 3]>,
    pub(crate) report: RepairReport,
    pub(crate) vertex_map: Vec<u32>,
    pub(crate) face_map: Vec<u32>,
    pub(crate) corner_map: Vec<[u8; 3]>,
}

impl RepairedArrays {
    /// Builds and validates the mesh.
    pub(crate) fn into_mesh(self) -> Result<Repaired, ImportError> {
        let mesh = Mesh::from_triangles(self.positions, &self.tris).map_err(ImportError::Build)?;
        mesh.validate().map_err(ImportError::Validation)?;
        Ok(Repaired {
            mesh,
            report: self.report,
            vertex_map: self.vertex_map,
            face_map: self.face_map,
            corner_map: self.corner_map,
        })
    }
}

/// Steps 1 to 5 on widened arrays.
/// `also_dropped` lists faces to drop for reasons outside the arrays (their texture
/// coordinates), each kept unless an earlier step already drops the face.
pub(crate) fn repair_arrays(
    positions: &[[f64; 3]],
    faces: &[[i64; 3]],
    opts: &ImportOptions,
    also_dropped: &[DroppedFace],
) -> Result<RepairedArrays, ImportError> {
    let a = analyze(positions, faces, opts)?;
    let far = a.report.out_of_range_vertices.first();
    if let Some(e) =
        far.and_then(|&v| crate::range::check_point(v as usize, positions[v as usize]).err())
    {
        return Err(ImportError::Array(crate::arrays::ArrayError::Coordinate(e)));
    }
    let m = faces.len();

    // 1. Drops.
    let reason = drop_reasons(&a, positions, also_dropped);
    let before = a.report;
    let dropped_faces: Vec<DroppedFace> = (0..m)
        .filter_map(|f| {
            reason[f].map(|reason| DroppedFace {
                face: f as u32,
                reason,
            })
        })
        .collect();
    let face_map: Vec<u32> = (0..m)
        .filter(|&f| reason[f].is_none())
        .map(|f| f as u32)
        .collect();
    let kept: Vec<[u32; 3]> = face_map.iter().map(|&f| a.tris[f as usize]).collect();

    // 2. Vertex splitting; `to_input` maps the current vertices to input vertices.
    let mut detached = vec![false; kept.len()];
    let split = split_fans(&kept, |_| true);

    // 3. Orientation by BFS over faces; conflicting edges are cut.
    let oriented = orient_and_cut(split.tris, split.old_of_new, &face_map);
    let mut flip = oriented.flip;
    let (mut tris, mut to_input) = (oriented.tris, oriented.to_input);
    let table = detach_inconsistent(&mut tris, &mut to_input, &mut detached)?;

    // 4. Outward orientation of closed components.
    let outward = orient_outward(positions, &tris, &to_input, &table);
    let mut outward_flipped_components = Vec::new();
    for (comp_faces, smallest) in outward {
        outward_flipped_components.push(face_map[smallest as usize]);
        for f in comp_faces {
            flip[f as usize] = !flip[f as usize];
            let t = tris[f as usize];
            tris[f as usize] = [t[0], t[2], t[1]];
        }
    }
    outward_flipped_components.sort_unstable();

    // 5. Output arrays and the report.
    let out_positions: Vec<[f64; 3]> = to_input.iter().map(|&v| positions[v as usize]).collect();
    let corner_map: Vec<[u8; 3]> = flip
        .iter()
        .map(|&fl| if fl { [0, 2, 1] } else { [0, 1, 2] })
        .collect();
    let flipped_faces: Vec<u32> = (0..face_map.len())
        .filter(|&f| flip[f])
        .map(|f| face_map[f])
        .collect();
    let detached_faces: Vec<u32> = (0..face_map.len())
        .filter(|&f| detached[f])
        .map(|f| face_map[f])
        .collect();
    let (split_vertices, dropped_vertices) = vertex_copies(&to_input, positions.len());
    let out_faces_i64: Vec<[i64; 3]> = tris.iter().map(|t| t.map(i64::from)).collect();
    let after = analyze(&out_positions, &out_faces_i64, opts)?.report;
    let report = RepairReport {
        before,
        after,
        dropped_faces,
        split_vertices,
        detached_faces,
        cut_edges: oriented.cut_edges,
        flipped_faces,
        outward_flipped_components,
        dropped_vertices,
    };
    Ok(RepairedArrays {
        positions: out_positions,
        tris,
        report,
        vertex_map: to_input,
        face_map,
        corner_map,
    })
}

/// Step 1: why each input face is dropped (`None`: kept), the first reason in the order of
/// the steps: an out-of-range index, a repeated vertex, a non-finite vertex, `also_dropped`,
/// zero area, and every duplicate but the first kept one of its group.
fn drop_reasons(
    a: &Analysis,
    positions: &[[f64; 3]],
    also_dropped: &[DroppedFace],
) -> Vec<Option<DropReason>> {
    let before = &a.report;
    let mut reason: Vec<Option<DropReason>> = vec![None; a.tris.len()];
    for d in &before.out_of_range_indices {
        reason[d.face as usize].get_or_insert(DropReason::OutOfRange {
            corner: d.corner,
            value: d.value,
        });
    }
    for d in &before.repeated_vertex_faces {
        reason[d.face as usize].get_or_insert(DropReason::RepeatedVertex { vertex: d.vertex });
    }
    let finite: Vec<bool> = positions
        .iter()
        .map(|p| p.iter().all(|c| c.is_finite()))
        .collect();
    for (f, t) in a.tris.iter().enumerate() {
        if a.valid[f]
            && let Some(&v) = t.iter().find(|&&v| !finite[v as usize])
        {
            reason[f].get_or_insert(DropReason::NonFiniteVertex { vertex: v });
        }
    }
    for d in also_dropped {
        reason[d.face as usize].get_or_insert(d.reason);
    }
    for d in &before.degenerate_faces {
        reason[d.face as usize].get_or_insert(DropReason::Degenerate { area: d.area });
    }
    for g in &before.duplicate_faces {
        let mut kept: Option<u32> = None;
        for &f in g {
            if reason[f as usize].is_some() {
                continue;
            }
            match kept {
                None => kept = Some(f),
                Some(of) => reason[f as usize] = Some(DropReason::Duplicate { of }),
            }
        }
    }
    reason
}

/// The triangles after step 3, not yet flipped.
struct Oriented {
    /// The triangles, with the vertices of the cut edges split.
    tris: Vec<[u32; 3]>,
    /// The input vertex of every current vertex.
    to_input: Vec<u32>,
    /// Per face: whether its winding is to be reversed.
    flip: Vec<bool>,
    /// The cut edges in input indices, sorted by faces then vertices.
    cut_edges: Vec<CutEdge>,
}

/// Step 3 on the split triangles `tris` (`to_input`: the input vertex of each of their
/// vertices; `face_map`: the input face of each): the orientation search, and the edges where
/// it met a conflict cut by splitting their vertices again.
fn orient_and_cut(mut tris: Vec<[u32; 3]>, mut to_input: Vec<u32>, face_map: &[u32]) -> Oriented {
    let (flip, cuts) = orient_bfs(&tris);
    let mut cut_edges = Vec::new();
    if !cuts.is_empty() {
        for &(lo, hi, f, g) in &cuts {
            let (a0, b0) = (to_input[lo as usize], to_input[hi as usize]);
            cut_edges.push(CutEdge {
                vertices: [a0.min(b0), a0.max(b0)],
                faces: [face_map[f as usize], face_map[g as usize]],
            });
        }
        let mut keys: Vec<u64> = cuts
            .iter()
            .map(|&(lo, hi, _, _)| (u64::from(lo) << 32) | u64::from(hi))
            .collect();
        keys.sort_unstable();
        let s = split_fans(&tris, |e| keys.binary_search(&e[0].key).is_err());
        to_input = s.old_of_new.iter().map(|&v| to_input[v as usize]).collect();
        tris = s.tris;
    }
    cut_edges.sort_by_key(|c| (c.faces, c.vertices));
    let tris = tris
        .iter()
        .zip(&flip)
        .map(|(t, &fl)| flipped(*t, fl))
        .collect();
    Oriented {
        tris,
        to_input,
        flip,
        cut_edges,
    }
}

/// The safety net after step 3: faces of `tris` that are still not a consistently oriented
/// manifold are detached (given their own vertices, marked in `detached`) and the fans split
/// again. Returns the edge table of the result.
fn detach_inconsistent(
    tris: &mut Vec<[u32; 3]>,
    to_input: &mut Vec<u32>,
    detached: &mut [bool],
) -> Result<EdgeTable, ImportError> {
    let table = EdgeTable::new(tris, |_| true);
    let bad = inconsistent_faces(tris, &table);
    if bad.is_empty() {
        return Ok(table);
    }
    for &f in &bad {
        detached[f as usize] = true;
        for v in tris[f as usize].iter_mut() {
            let old = *v;
            *v = to_input.len() as u32;
            to_input.push(to_input[old as usize]);
        }
    }
    let s = split_fans(tris, |_| true);
    *to_input = s.old_of_new.iter().map(|&v| to_input[v as usize]).collect();
    *tris = s.tris;
    let table = EdgeTable::new(tris, |_| true);
    if !inconsistent_faces(tris, &table).is_empty() {
        return Err(ImportError::Internal(
            "repair left an inconsistent face".into(),
        ));
    }
    Ok(table)
}

/// From the input vertex of every output vertex (`to_input`, over `n_input` input vertices):
/// the input vertices with several copies, and those with none (dropped), both ascending.
fn vertex_copies(to_input: &[u32], n_input: usize) -> (Vec<SplitVertex>, Vec<u32>) {
    let mut copies: Vec<(u32, u32)> = to_input
        .iter()
        .enumerate()
        .map(|(o, &i)| (i, o as u32))
        .collect();
    copies.sort_unstable();
    let mut present = vec![false; n_input];
    let mut split_vertices = Vec::new();
    let mut i = 0;
    while i < copies.len() {
        let mut j = i + 1;
        while j < copies.len() && copies[j].0 == copies[i].0 {
            j += 1;
        }
        present[copies[i].0 as usize] = true;
        if j - i > 1 {
            split_vertices.push(SplitVertex {
                vertex: copies[i].0,
                copies: copies[i..j].iter().map(|c| c.1).collect(),
            });
        }
        i = j;
    }
    let dropped_vertices: Vec<u32> = (0..n_input)
        .filter(|&v| !present[v])
        .map(|v| v as u32)
        .collect();
    (split_vertices, dropped_vertices)
}

/// `t` with its winding reversed when `flip` (the first corner stays first).
fn flipped(t: [u32; 3], flip: bool) -> [u32; 3] {
    if flip {
        [t[0], t[2], t[1]]
    } else {
        t
    }
}

/// An edge `(lo, hi)` where the orientation search met a conflict between faces `f < g`.
type Conflict = (u32, u32, u32, u32);

/// Breadth-first orientation over edges with two faces: returns per-face flips and the edges
/// where the search met a conflict.
fn orient_bfs(tris: &[[u32; 3]]) -> (Vec<bool>, Vec<Conflict>) {
    let n = tris.len();
    let table = EdgeTable::new(tris, |_| true);
    // Per face, (neighbour, same raw direction, edge index) across its two-face edges.
    let adj = Buckets::from_pairs(
        n,
        table
            .iter()
            .enumerate()
            .filter(|(_, e)| e.len() == 2)
            .flat_map(|(ei, e)| {
                let (f, g) = (e[0].face(), e[1].face());
                let same =
                    runs_forward(&tris[f as usize], e[0]) == runs_forward(&tris[g as usize], e[1]);
                [(f, (g, same, ei as u32)), (g, (f, same, ei as u32))]
            }),
    );
    let mut flip = vec![false; n];
    let mut seen = vec![false; n];
    let mut cut = vec![false; table.n_edges()];
    let mut cuts = Vec::new();
    let mut queue = std::collections::VecDeque::new();
    for seed in 0..n {
        if seen[seed] {
            continue;
        }
        seen[seed] = true;
        queue.push_back(seed as u32);
        while let Some(f) = queue.pop_front() {
            for &(g, same, ei) in adj.get(f as usize) {
                let want = flip[f as usize] ^ same;
                if !seen[g as usize] {
                    seen[g as usize] = true;
                    flip[g as usize] = want;
                    queue.push_back(g);
                } else if flip[g as usize] != want && !cut[ei as usize] {
                    cut[ei as usize] = true;
                    let e = table.edge(ei as usize);
                    cuts.push((e[0].lo(), e[0].hi(), f.min(g), f.max(g)));
                }
            }
        }
    }
    (flip, cuts)
}

/// Faces on an edge with more than two faces, or with two faces traversing it the same way.
fn inconsistent_faces(tris: &[[u32; 3]], table: &EdgeTable) -> Vec<u32> {
    let mut bad = Vec::new();
    for e in table.iter() {
        let wrong = e.len() > 2
            || (e.len() == 2
                && runs_forward(&tris[e[0].face() as usize], e[0])
                    == runs_forward(&tris[e[1].face() as usize], e[1]));
        if wrong {
            bad.extend(e.iter().map(|s| s.face()));
        }
    }
    bad.sort_unstable();
    bad.dedup();
    // A vertex with several fans is repaired by the re-split, so only edges are checked here.
    bad
}

/// The closed components (no boundary edge) with negative signed volume: their faces and their
/// smallest face.
fn orient_outward(
    positions: &[[f64; 3]],
    tris: &[[u32; 3]],
    to_input: &[u32],
    table: &EdgeTable,
) -> Vec<(Vec<u32>, u32)> {
    let n = tris.len();
    let mut uf = UnionFind::new(n);
    let mut open_face = vec![false; n];
    for e in table.iter() {
        if e.len() == 2 {
            uf.union(e[0].face(), e[1].face());
        } else {
            for s in e {
                open_face[s.face() as usize] = true;
            }
        }
    }
    let mut comp_of = vec![0u32; n];
    let mut open = vec![false; n];
    let mut origin: Vec<Option<[f64; 3]>> = vec![None; n];
    let mut volume = vec![0.0f64; n];
    for f in 0..n {
        let r = uf.find(f as u32) as usize;
        comp_of[f] = r as u32;
        open[r] |= open_face[f];
    }
    for f in 0..n {
        let r = comp_of[f] as usize;
        if open[r] {
            continue;
        }
        let p = tris[f].map(|v| positions[to_input[v as usize] as usize]);
        let o = *origin[r].get_or_insert(p[0]);
        let d = p.map(|q| [q[0] - o[0], q[1] - o[1], q[2] - o[2]]);
        volume[r] += d[0][0] * (d[1][1] * d[2][2] - d[1][2] * d[2][1])
            - d[0][1] * (d[1][0] * d[2][2] - d[1][2] * d[2][0])
            + d[0][2] * (d[1][0] * d[2][1] - d[1][1] * d[2][0]);
    }
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f, &r) in comp_of.iter().enumerate() {
        let r = r as usize;
        if !open[r] && volume[r] < 0.0 {
            members[r].push(f as u32);
        }
    }
    members
        .into_iter()
        .filter(|v| !v.is_empty())
        .map(|v| {
            let smallest = v[0];
            (v, smallest)
        })
        .collect()
}
