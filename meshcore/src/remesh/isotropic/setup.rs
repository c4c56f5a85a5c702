//! Parameter checks, the input surface, the remeshing loop and the assembly of the result.

use super::flat::FlatFaces;
use super::passes::{angles, Kind, Remesher};
use super::surface::{Chains, FaceNeighbours, Location, Surface};
use super::transfer;
use super::{AdaptiveSizing, IsotropicError, IsotropicParams, IsotropicRemesh, IsotropicReport};
use crate::attributes::Attributes;
use crate::handles::{EdgeId, VertexId};
use crate::mesh::Mesh;
use crate::spatial::{FaceBvh, SpatialError};
use crate::union_find::UnionFind;
use crate::vector::{dot, sub};
use rayon::prelude::*;
use sprs::{CsMat, TriMat};

/// Checks the parameters and the input; returns the estimated output face count.
fn check(mesh: &Mesh, params: &IsotropicParams) -> Result<f64, IsotropicError> {
    let l = params.target_edge;
    if !(l.is_finite() && l > 0.0) {
        return Err(IsotropicError::InvalidTargetEdge(l));
    }
    if let Some(a) = params.feature_angle_deg
        && !(0.0..=180.0).contains(&a)
    {
        return Err(IsotropicError::InvalidFeatureAngle(a));
    }
    if let Some(s) = params.adaptive {
        let ok = [s.min_edge, s.max_edge, s.error]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
            && s.min_edge <= s.max_edge;
        if !ok {
            return Err(IsotropicError::InvalidSizing {
                min_edge: s.min_edge,
                max_edge: s.max_edge,
                error: s.error,
            });
        }
        if s.gradation.is_nan() || s.gradation < 0.0 {
            return Err(IsotropicError::InvalidGradation(s.gradation));
        }
    }
    if !params.locked.is_empty() && params.locked.len() != mesh.vertex_capacity() {
        return Err(IsotropicError::LockedLength {
            expected: mesh.vertex_capacity(),
            got: params.locked.len(),
        });
    }
    crate::range::check_mesh_coordinates(mesh)?;
    if mesh.n_faces() == 0 {
        return Err(IsotropicError::NoFaces);
    }
    let smallest = params.adaptive.map_or(l, |s| s.min_edge.min(l));
    let (magnitude, floor) = crate::remesh::budget::resolution_floor(mesh);
    if smallest < floor {
        return Err(IsotropicError::BelowResolution {
            target_edge: smallest,
            magnitude,
            floor,
        });
    }
    let estimated = crate::remesh::estimated_faces(mesh, smallest);
    if estimated.is_nan() || estimated > params.max_faces as f64 {
        return Err(IsotropicError::TooManyFaces {
            target_edge: smallest,
            estimated_faces: estimated,
            limit: params.max_faces,
        });
    }
    Ok(estimated)
}

/// How many times its estimate the mesh may grow to during the remeshing before it is taken
/// for a runaway (a degenerate input such as a needle triangle, where splits and collapses
/// feed each other).
const RUNAWAY_FACTOR: f64 = 8.0;

/// Feature lines shorter in total than this many (shortest) target lengths are dropped.
const MIN_FEATURE_LINE: f64 = 2.0;

/// A line vertex where the line turns by more than this many degrees (without a feature angle)
/// is a corner and stays fixed.
const DEFAULT_CORNER_DEG: f64 = 45.0;

/// Whether the line through input vertex `v` (two segments) turns there by more than the angle
/// whose cosine is `corner_cos`.
fn line_corner(chains: &Chains, positions: &[[f64; 3]], v: u32, corner_cos: f64) -> bool {
    let inc = chains.incident(v);
    let other = |s: u32| {
        let [a, b] = chains.seg[s as usize];
        positions[(if a == v { b } else { a }) as usize]
    };
    let p = positions[v as usize];
    let d1 = sub(p, other(inc[0]));
    let d2 = sub(other(inc[1]), p);
    let n = (dot(d1, d1) * dot(d2, d2)).sqrt();
    n.is_nan() || n <= 0.0 || dot(d1, d2) < corner_cos * n
}

/// Per input vertex target lengths from curvature (see [`AdaptiveSizing`]).
fn sizing_field(
    work: &Mesh,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    s: AdaptiveSizing,
) -> Vec<f64> {
    let n = positions.len();
    let (Ok(hn), Ok(k), Ok(mass)) = (
        crate::ops::mean_curvature_normal(positions, faces),
        crate::ops::gaussian_curvature(positions, faces),
        crate::ops::mass::vertex_masses(positions, faces, crate::ops::MassKind::Voronoi),
    ) else {
        return vec![s.max_edge; n];
    };
    let e = s.error;
    let mut h: Vec<f64> = (0..n)
        .map(|i| {
            let hm = dot(hn[i], hn[i]).sqrt();
            let kg = if mass[i] > 0.0 { k[i] / mass[i] } else { 0.0 };
            let kmax = hm + (hm * hm - kg).max(0.0).sqrt();
            if !(kmax.is_finite() && kmax > 0.0) {
                return s.max_edge;
            }
            let r = 1.0 / kmax;
            let x = 6.0 * e * r - 3.0 * e * e;
            let h = if x > 0.0 { x.sqrt() } else { s.min_edge };
            h.clamp(s.min_edge, s.max_edge)
        })
        .collect();
    // Curvature is unreliable on the boundary: boundary vertices take the mean of their
    // interior neighbours (or keep their own value when they have none).
    let boundary: Vec<VertexId> = work
        .vertices()
        .filter(|&v| work.is_boundary_vertex(v))
        .collect();
    let fixed: Vec<(usize, f64)> = boundary
        .iter()
        .filter_map(|&v| {
            let (sum, cnt) = work
                .vertex_neighbors(v)
                .filter(|&w| !work.is_boundary_vertex(w))
                .fold((0.0, 0usize), |(s, c), w| (s + h[w.index()], c + 1));
            (cnt > 0).then(|| (v.index(), sum / cnt as f64))
        })
        .collect();
    for (i, x) in fixed {
        h[i] = x;
    }
    if s.gradation.is_finite() {
        grade(work, positions, &mut h, s.gradation);
    }
    h
}

/// Lowers `h` to the largest field with `h[v] <= h[w] + g |p_v - p_w|` along every edge: a
/// Dijkstra sweep from the smallest values (ties by vertex index, so the result is the same
/// for any run), each vertex settled once.
pub(super) fn grade(work: &Mesh, positions: &[[f64; 3]], h: &mut [f64], g: f64) {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    // Non-negative floats order like their bits.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = work
        .vertices()
        .map(|v| Reverse((h[v.index()].to_bits(), v.0)))
        .collect();
    let mut done = vec![false; h.len()];
    while let Some(Reverse((bits, v))) = heap.pop() {
        let (i, hv) = (v as usize, f64::from_bits(bits));
        if done[i] || hv != h[i] {
            continue;
        }
        done[i] = true;
        for w in work.vertex_neighbors(VertexId(v)) {
            let j = w.index();
            let d = sub(positions[i], positions[j]);
            let candidate = hv + g * dot(d, d).sqrt();
            if candidate < h[j] {
                h[j] = candidate;
                heap.push(Reverse((candidate.to_bits(), w.0)));
            }
        }
    }
}

/// Marks the input's feature edges (dihedral angle above `deg`).
fn feature_edges(work: &Mesh, deg: f64) -> Vec<bool> {
    let cos_limit = deg.to_radians().cos();
    (0..work.edge_capacity())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let e = EdgeId(i as u32);
            let (h, o) = (e.halfedge(0), e.halfedge(1));
            match (work.face(h), work.face(o)) {
                (Some(f), Some(g)) => {
                    let (a, b) = (work.face_normal(f), work.face_normal(g));
                    let zero = |n: [f64; 3]| n == [0.0; 3];
                    !zero(a) && !zero(b) && dot(a, b) < cos_limit
                }
                _ => false,
            }
        })
        .collect()
}

/// Unmarks the feature edges that make no line: every connected set of feature edges (through
/// shared vertices; boundary edges do not count) shorter in total than `min_length`. A line
/// shorter than about two target edges cannot be kept by edges of the target length: its ends
/// would be fixed corners a target length apart or closer, which forces slivers around them (on
/// noisy scans, where single edges pass the dihedral threshold, this is most feature edges).
/// Returns how many edges were unmarked.
fn prune_short_features(work: &Mesh, feature: &mut [bool], min_length: f64) -> usize {
    let n = work.vertex_capacity();
    let mut sets = UnionFind::new(n);
    let marked: Vec<EdgeId> = work.edges().filter(|e| feature[e.index()]).collect();
    for &e in &marked {
        let [a, b] = work.edge_vertices(e);
        sets.union(a.0, b.0);
    }
    let mut length = vec![0.0f64; n];
    for &e in &marked {
        let [a, b] = work.edge_vertices(e);
        let d = sub(work.position(a), work.position(b));
        let r = sets.find(a.0);
        length[r as usize] += dot(d, d).sqrt();
    }
    let mut pruned = 0;
    for &e in &marked {
        let a = work.edge_vertices(e)[0];
        let r = sets.find(a.0);
        // A NaN length is pruned too.
        let len = length[r as usize];
        if len.is_nan() || len < min_length {
            feature[e.index()] = false;
            pruned += 1;
        }
    }
    pruned
}

/// Line ends closer than this many target lengths to a vertex of another feature line are joined
/// to it (see [`join_line_ends`]).
const JOIN_GAP: f64 = 0.5;

/// Joins feature lines that nearly meet: a line end (a vertex with one feature edge, off the
/// boundary) with a mesh neighbour on another feature line closer than `max_gap` gets the edge
/// to the nearest such neighbour marked as a feature. Without the join, the end stays a fixed
/// corner right next to the other line, and the remeshed faces between them become caps that
/// no flip may remove (the other line's edge is a feature). Returns how many edges were marked.
pub(super) fn join_line_ends(work: &Mesh, feature: &mut [bool], max_gap: f64) -> usize {
    let degree = |feature: &[bool], v: VertexId| {
        work.outgoing_halfedges(v)
            .filter(|h| feature[h.edge().index()])
            .count()
    };
    let ends: Vec<VertexId> = work
        .vertices()
        .filter(|&v| !work.is_boundary_vertex(v) && degree(feature, v) == 1)
        .collect();
    let mut joined = 0;
    for p in ends {
        if degree(feature, p) != 1 {
            continue; // joined from the other side already
        }
        let pp = work.position(p);
        let best = work
            .outgoing_halfedges(p)
            .filter(|h| !feature[h.edge().index()])
            .filter_map(|h| {
                let w = work.to_vertex(h);
                let d = sub(work.position(w), pp);
                let d = dot(d, d).sqrt();
                (degree(feature, w) >= 1 && d < max_gap).then_some((d, h.edge()))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if let Some((_, e)) = best {
            feature[e.index()] = true;
            joined += 1;
        }
    }
    joined
}

fn surface_error(e: SpatialError) -> IsotropicError {
    match e {
        SpatialError::Array(crate::arrays::ArrayError::Coordinate(c)) => {
            IsotropicError::Coordinate(c)
        }
        _ => IsotropicError::NoFaces,
    }
}

/// Runs the whole remeshing (see the module docs).
pub(crate) fn run(
    mesh: &Mesh,
    params: &IsotropicParams,
    progress: &mut dyn FnMut(super::IsotropicProgress),
) -> Result<IsotropicRemesh, IsotropicError> {
    let estimated = check(mesh, params)?;
    let face_cap = (RUNAWAY_FACTOR * estimated)
        .max(4096.0)
        .min(params.max_faces as f64) as usize;
    let mut work = mesh.clone();
    let maps = work.compact();
    let n_in = work.n_vertices();
    let f_in = work.n_faces();
    let vertex_attrs = std::mem::replace(&mut work.vertex_attrs, Attributes::with_len(n_in));
    let face_attrs = std::mem::replace(&mut work.face_attrs, Attributes::with_len(f_in));
    let n_he = work.halfedge_capacity();
    let corner_attrs = std::mem::replace(&mut work.corner_attrs, Attributes::with_len(n_he));
    let (positions, faces) = work.to_triangles();
    let bvh = FaceBvh::new(&positions, &faces).map_err(surface_error)?;

    let lines = constraint_lines(&work, params, &corner_attrs);
    let locked = locked_vertices(params, &maps.vertices, n_in);
    let (chains, kind) = vertex_kinds(&work, params, &positions, &lines.feature, &locked);
    let surf = input_surface(&work, params, positions, faces, bvh, chains);
    let mut r = new_remesher(work, &surf, kind, locked, lines.feature, params, face_cap);
    for iteration in 1..=params.iterations {
        r.split_long();
        if r.mesh.n_faces() >= face_cap {
            return Err(IsotropicError::Runaway {
                faces: r.mesh.n_faces(),
                estimated_faces: estimated,
            });
        }
        r.collapse_short();
        r.flip_valence();
        r.relax(params.relaxation);
        if params.project {
            r.project();
        }
        r.compact();
        progress(super::IsotropicProgress {
            iteration,
            iterations: params.iterations,
            faces: r.mesh.n_faces(),
        });
    }
    let flat = final_passes(&mut r, params);

    let mut out = r.mesh;
    let out_maps = out.compact();
    let n_out = out.n_vertices();
    let mut loc = vec![Location::Vertex(0); n_out];
    let mut size = vec![params.target_edge; n_out];
    for (old, nv) in out_maps.vertices.iter().enumerate() {
        if nv.is_valid() {
            loc[nv.index()] = r.loc[old];
            size[nv.index()] = r.size[old];
        }
    }
    let rows: Vec<Vec<(u32, f64)>> = loc.iter().map(|&l| surf.row(l)).collect();
    let provenance = provenance_matrix(&rows, n_out, n_in);
    let face_provenance = face_provenance(&out, &surf, &loc, &size);
    out.vertex_attrs = transfer::vertex_attributes(vertex_attrs, &rows);
    out.face_attrs = transfer::face_attributes(face_attrs, &face_provenance);
    out.corner_attrs = match &lines.corner_input {
        Some(ci) => {
            transfer::corner_attributes(corner_attrs, ci, &surf, &out, &loc, &face_provenance)
        }
        None => Attributes::with_len(out.halfedge_capacity()),
    };

    let mut report = IsotropicReport {
        vertices_in: n_in,
        faces_in: f_in,
        vertices_out: n_out,
        faces_out: out.n_faces(),
        splits: r.splits,
        collapses: r.collapses,
        flips: r.flips,
        cap_flips: r.cap_flips,
        flat_removals: flat.removals,
        flat_faces: flat.left,
        iterations: params.iterations,
        feature_edges: lines.feature_count,
        seam_edges: lines.seam_count,
        ..Default::default()
    };
    quality(&out, &size, &mut report);
    Ok(IsotropicRemesh {
        mesh: out,
        provenance,
        face_provenance,
        report,
    })
}

/// The lines the remeshing keeps: feature edges and UV seams.
struct ConstraintLines {
    /// Per edge slot: a feature edge or a kept seam.
    feature: Vec<bool>,
    /// Feature edges after pruning and joining (seams not counted).
    feature_count: usize,
    /// Seam edges that were not feature edges already.
    seam_count: usize,
    /// With corner columns: the input as it is now and its seams, for the corner transfer.
    corner_input: Option<transfer::CornerInput>,
}

/// The feature edges of the compact input `work` (dihedral angle above the parameter's, short
/// lines pruned and line ends joined) and, when `params.keep_seams`, its UV seams.
fn constraint_lines(
    work: &Mesh,
    params: &IsotropicParams,
    corner_attrs: &Attributes,
) -> ConstraintLines {
    let mut feature = match params.feature_angle_deg {
        Some(deg) => feature_edges(work, deg),
        None => vec![false; work.edge_capacity()],
    };
    let shortest = params.adaptive.map_or(params.target_edge, |s| s.min_edge);
    prune_short_features(work, &mut feature, MIN_FEATURE_LINE * shortest);
    join_line_ends(work, &mut feature, JOIN_GAP * shortest);
    let feature_count = feature.iter().filter(|&&f| f).count();
    // UV seams are kept like features (after the pruning: a seam is exact, however short).
    // With corner columns, the input as it is now and its seams (found once, here) are kept
    // for the corner transfer at the end.
    let corner_input = corner_attrs.has_columns().then(|| transfer::CornerInput {
        seams: crate::remesh::seams::seam_edges(work, corner_attrs),
        mesh: work.clone(),
    });
    let mut seam_count = 0;
    if let (true, Some(ci)) = (params.keep_seams, &corner_input) {
        for (f, &s) in feature.iter_mut().zip(&ci.seams) {
            if s && !*f {
                *f = true;
                seam_count += 1;
            }
        }
    }
    ConstraintLines {
        feature,
        feature_count,
        seam_count,
        corner_input,
    }
}

/// Per vertex of the compact input (`n_in` of them): locked by `params.locked`, given per
/// vertex slot of the original input (`to_compact` maps those slots).
fn locked_vertices(params: &IsotropicParams, to_compact: &[VertexId], n_in: usize) -> Vec<bool> {
    let mut locked = vec![false; n_in];
    for (old, &l) in params.locked.iter().enumerate() {
        let v = to_compact[old];
        if l && v.is_valid() {
            locked[v.index()] = true;
        }
    }
    locked
}

/// The constraint chains (feature and boundary edges) and what each vertex may do: fixed
/// (locked, isolated, a line corner or end, or where lines meet), sliding along its line, or
/// free.
fn vertex_kinds(
    work: &Mesh,
    params: &IsotropicParams,
    positions: &[[f64; 3]],
    feature: &[bool],
    locked: &[bool],
) -> (Chains, Vec<Kind>) {
    let n_in = locked.len();
    let segments: Vec<[u32; 2]> = work
        .edges()
        .filter(|&e| feature[e.index()] || work.is_boundary_edge(e))
        .map(|e| work.edge_vertices(e).map(|v| v.0))
        .collect();
    let mut chains = Chains::new(n_in, segments);
    let corner_cos = params
        .feature_angle_deg
        .unwrap_or(DEFAULT_CORNER_DEG)
        .to_radians()
        .cos();
    let kind: Vec<Kind> = (0..n_in)
        .map(|i| {
            let v = VertexId(i as u32);
            if locked[i] || work.is_isolated(v) {
                return Kind::Fixed;
            }
            match chains.degree(v.0) {
                0 => Kind::Free,
                2 if !line_corner(&chains, positions, v.0, corner_cos) => {
                    Kind::Slide(chains.incident(v.0)[0])
                }
                _ => Kind::Fixed,
            }
        })
        .collect();
    // A vertex sliding along a line stops at the fixed vertices: past a corner it would cut
    // the corner off (and flatten a lone triangle whose one vertex slides).
    chains.end_at(|v| kind[v as usize] == Kind::Fixed);
    (chains, kind)
}

/// The input surface the remeshing projects onto: its triangles, face neighbourhoods, BVH,
/// constraint chains and (adaptive) sizing field.
fn input_surface(
    work: &Mesh,
    params: &IsotropicParams,
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    bvh: FaceBvh,
    chains: Chains,
) -> Surface {
    let sizing = match params.adaptive {
        Some(s) => sizing_field(work, &positions, &faces, s),
        None => Vec::new(),
    };
    let neighbours = FaceNeighbours::new(work, &faces);
    // The lowest face at each vertex (0 for an isolated one).
    let vertex_face = (0..work.n_vertices())
        .map(|v| neighbours.faces_around.get(v).first().copied().unwrap_or(0))
        .collect();
    Surface {
        neighbours,
        vertex_face,
        positions,
        faces,
        bvh,
        chains,
        sizing,
    }
}

/// The remesher at its start: every vertex at its own input vertex, targets from the sizing
/// field (or uniform), no edit counted yet.
fn new_remesher<'s>(
    work: Mesh,
    surf: &'s Surface,
    kind: Vec<Kind>,
    locked: Vec<bool>,
    feature: Vec<bool>,
    params: &IsotropicParams,
    face_cap: usize,
) -> Remesher<'s> {
    let n_in = work.n_vertices();
    let size: Vec<f64> = if surf.sizing.is_empty() {
        vec![params.target_edge; n_in]
    } else {
        surf.sizing.clone()
    };
    let max_size = size.iter().copied().fold(params.target_edge, f64::max);
    Remesher {
        mesh: work,
        surf,
        kind,
        loc: (0..n_in as u32).map(Location::Vertex).collect(),
        size,
        locked,
        feature,
        target: params.target_edge,
        radius: 4.0 * max_size,
        tolerance: params
            .surface_tolerance
            .filter(|t| *t > 0.0)
            .unwrap_or(f64::INFINITY),
        splits: 0,
        collapses: 0,
        flips: 0,
        cap_flips: 0,
        face_cap,
    }
}

/// The passes after the iterations: caps and slivers (when asked), the flat faces, and the
/// location of every vertex on the input when the iterations did not project.
fn final_passes(r: &mut Remesher<'_>, params: &IsotropicParams) -> FlatFaces {
    if params.remove_caps {
        r.remove_caps();
        // Sliver collapses may move a vertex to an edge midpoint: put it back on the input.
        if r.remove_slivers() > 0 && params.project {
            r.project();
        }
    }
    let flat = r.remove_flat_faces();
    if !params.project {
        // Locate the vertices without moving them: P is then the closest point on the input.
        let moved = r.mesh.positions.clone();
        r.project();
        r.mesh.positions = moved;
    }
    flat
}

/// The `n_out x n_in` provenance matrix with the given rows.
fn provenance_matrix(rows: &[Vec<(u32, f64)>], n_out: usize, n_in: usize) -> CsMat<f64> {
    let mut tri = TriMat::with_capacity((n_out, n_in), rows.iter().map(Vec::len).sum());
    for (i, row) in rows.iter().enumerate() {
        for &(c, w) in row {
            tri.add_triplet(i, c as usize, w);
        }
    }
    tri.to_csr()
}

/// The input face under each output face's centroid: a walk from the first corner's face,
/// confirmed by the BVH when it ends far from the surface (as in the projection).
fn face_provenance(out: &Mesh, surf: &Surface, loc: &[Location], size: &[f64]) -> Vec<u32> {
    (0..out.n_faces())
        .into_par_iter()
        .with_min_len(256)
        .map_init(crate::spatial::ClosestScratch::new, |scratch, i| {
            let vs = out.face_vertices(crate::handles::FaceId(i as u32));
            let p = vs.map(|v| out.position(v));
            let c = [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
            let hint = surf.hint_face(loc[vs[0].index()]);
            let (f, _, d) = surf.closest_local(c, hint);
            let far = 0.25 * size[vs[0].index()];
            if d > far * far {
                surf.closest_from(c, f, scratch).0
            } else {
                f
            }
        })
        .collect()
}

/// Edge-length and angle statistics of a compact mesh; `size` is the target per vertex.
fn quality(m: &Mesh, size: &[f64], report: &mut IsotropicReport) {
    let (mut lo, mut hi, mut sum, mut band) = (f64::INFINITY, 0.0f64, 0.0, 0usize);
    for e in m.edges() {
        let [a, b] = m.edge_vertices(e);
        let d = sub(m.position(a), m.position(b));
        let l = dot(d, d).sqrt();
        let t = 0.5 * (size[a.index()] + size[b.index()]);
        lo = lo.min(l);
        hi = hi.max(l);
        sum += l;
        if l >= 0.8 * t && l <= 4.0 / 3.0 * t {
            band += 1;
        }
    }
    let ne = m.n_edges().max(1) as f64;
    report.edge_min = if m.n_edges() > 0 { lo } else { 0.0 };
    report.edge_max = hi;
    report.edge_mean = sum / ne;
    report.band_fraction = band as f64 / ne;
    let (mut amin, mut amax) = (f64::INFINITY, 0.0f64);
    for f in m.faces() {
        for a in angles(m.face_vertices(f).map(|v| m.position(v))) {
            amin = amin.min(a);
            amax = amax.max(a);
        }
    }
    report.min_angle_deg = if m.n_faces() > 0 {
        amin.to_degrees()
    } else {
        0.0
    };
    report.max_angle_deg = amax.to_degrees();
}
