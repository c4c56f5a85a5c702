//! Hole filling without new vertices: the faces around an invalid face are removed and the
//! hole they leave is re-triangulated by a constrained Delaunay triangulation (spade) of its
//! boundary loop projected on the loop's best-fit plane, when that projection is a simple
//! polygon and every new triangle is valid. A region at the border keeps the border edges in
//! its loop; loop vertices on a straight stretch are fanned in after the triangulation (the
//! projection's rounding would make slivers of them). Planning only: the caller applies the
//! plan.

use crate::handles::{EdgeId, FaceId, HalfedgeId, VertexId};
use crate::mesh::Mesh;
use crate::vector::{area_vector, cross, dot, sub};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::{BTreeMap, BTreeSet};

/// A planned hole: the faces to remove and the triangles that fill the hole.
#[derive(Debug, Clone)]
pub(crate) struct HolePlan {
    /// The invalid face the plan was made for.
    pub seed: FaceId,
    /// The faces removed (a topological disk).
    pub removed: Vec<FaceId>,
    /// Fill triangles over the loop vertices, wound like the removed faces.
    pub fill: Vec<[VertexId; 3]>,
    /// Per fill triangle and corner: the removed face's corner (halfedge) at the same vertex.
    pub fill_corners: Vec<[HalfedgeId; 3]>,
}

/// What a valid fill triangle must satisfy, given its three vertices.
pub(crate) type TriangleCheck<'a> = &'a dyn Fn([VertexId; 3]) -> bool;

/// The faces within `rings` vertex rings of the faces `around` (`rings = 0`: the faces sharing
/// a vertex with one of them), sorted; `None` when they are more than [`MAX_REGION_FACES`] or
/// an inner vertex is `crowded`.
fn region(
    mesh: &Mesh,
    around: &[FaceId],
    rings: usize,
    crowded: &dyn Fn(VertexId) -> bool,
) -> Option<Vec<FaceId>> {
    let mut verts: Vec<VertexId> = around.iter().flat_map(|&f| mesh.face_vertices(f)).collect();
    sort_unique(&mut verts);
    let mut faces = Vec::new();
    for round in 0..=rings {
        if verts.iter().any(|&v| crowded(v)) {
            return None;
        }
        faces.clear();
        for &v in &verts {
            for f in mesh.vertex_faces(v) {
                faces.push(f);
                // Each face is seen at most three times: past this many, too many distinct.
                if faces.len() > 3 * MAX_REGION_FACES {
                    return None;
                }
            }
        }
        sort_unique(&mut faces);
        if faces.len() > MAX_REGION_FACES {
            return None;
        }
        if round < rings {
            verts = faces.iter().flat_map(|&f| mesh.face_vertices(f)).collect();
            sort_unique(&mut verts);
        }
    }
    Some(faces)
}

/// Sorts `v` and drops repeats.
fn sort_unique<T: Ord>(v: &mut Vec<T>) {
    v.sort_unstable();
    v.dedup();
}

/// An upper bound (with a relative margin of 1e-9 for rounding) of the area of any triangle with
/// corners among `points`, from their extents `(a, b, c)` along the orthonormal `frame`: every
/// edge vector has components of at most `(a, b, c)` there, so a cross product has components
/// of at most `(2bc, 2ac, 2ab)`.
fn largest_triangle_bound(points: &[[f64; 3]], frame: [[f64; 3]; 3]) -> f64 {
    let [a, b, c] = frame.map(|axis| {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                let x = dot(*p, axis);
                (lo.min(x), hi.max(x))
            });
        hi - lo
    });
    ((b * c).powi(2) + (a * c).powi(2) + (a * b).powi(2)).sqrt() * (1.0 + 1e-9)
}

/// The centroid of `points`, and the eigenvalues and unit eigenvectors (in the same order) of
/// their covariance about it.
fn principal_axes(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3], [[f64; 3]; 3]) {
    let n = points.len() as f64;
    let sum = points
        .iter()
        .fold([0.0; 3], |s, p| [s[0] + p[0], s[1] + p[1], s[2] + p[2]]);
    let c = sum.map(|x| x / n);
    let mut cov = nalgebra::Matrix3::<f64>::zeros();
    for p in points {
        let d = nalgebra::Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let axis = |k: usize| {
        let col = eig.eigenvectors.column(k);
        [col[0], col[1], col[2]]
    };
    let values = [eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]];
    (c, values, [axis(0), axis(1), axis(2)])
}

/// Per vertex slot, whether no triangle on the vertices of its connected component reaches
/// `min_area` (so no hole inside it can be filled): the bound of [`largest_triangle_bound`]
/// in the principal frame of the component's vertices. A mesh far smaller than the target
/// (or a fan dragged out into needles) is refused once instead of once per face.
pub(crate) fn hopeless_components(mesh: &Mesh, min_area: f64) -> Vec<bool> {
    let comps = mesh.connected_components();
    let mut points: Vec<Vec<[f64; 3]>> = vec![Vec::new(); comps.count];
    for v in mesh.vertices() {
        points[comps.vertex_labels[v.index()] as usize].push(mesh.position(v));
    }
    let hopeless: Vec<bool> = points
        .iter()
        .map(|pts| {
            // Orthonormal to rounding: the eigenvectors of a symmetric matrix.
            let (_, _, frame) = principal_axes(pts);
            frame.iter().flatten().all(|x| x.is_finite())
                && largest_triangle_bound(pts, frame) < min_area
        })
        .collect();
    let mut out = vec![false; mesh.vertex_capacity()];
    for v in mesh.vertices() {
        out[v.index()] = hopeless[comps.vertex_labels[v.index()] as usize];
    }
    out
}

/// Twice the signed area of the 2D triangle (p, q, r): positive when counter-clockwise.
fn orient(p: [f64; 2], q: [f64; 2], r: [f64; 2]) -> f64 {
    (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
}

fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    // Whether r, collinear with p and q, lies within the box of p and q.
    let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    if !(o1 * o2 <= 0.0 && o3 * o4 <= 0.0) {
        return false;
    }
    if o1 != 0.0 || o2 != 0.0 || o3 != 0.0 || o4 != 0.0 {
        // Proper crossing, or an end touching the other segment: not usable either.
        return (o1 != 0.0 || on(a, b, c))
            && (o2 != 0.0 || on(a, b, d))
            && (o3 != 0.0 || on(c, d, a))
            && (o4 != 0.0 || on(c, d, b));
    }
    // All four on one line (a straight stretch of the loop): they meet when they overlap.
    on(a, b, c) || on(a, b, d) || on(c, d, a) || on(c, d, b)
}

fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut c = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                c = !c;
            }
        }
    }
    c
}

/// The most faces a planned region may have, and the longest loop: past them a plan is not
/// tried (the simple-polygon test and the fill cost the square of the loop, and a region that
/// large, such as the fan of a vertex dragged far away, is no local repair).
pub(crate) const MAX_REGION_FACES: usize = 1024;
const MAX_LOOP: usize = 512;

/// Plans the removal of the faces within `rings` rings of the faces `around` (not empty; the
/// first is the plan's seed) and the fill of the hole. `None` when the region has more than
/// [`MAX_REGION_FACES`] faces or its loop more than [`MAX_LOOP`] edges, is not a disk
/// (after taking in the faces around a vertex where its loop touches itself, up to 3 times),
/// touches a vertex for which `blocked` holds, its loop does not project to a simple polygon,
/// or a fill triangle fails `valid`. `valid` must refuse triangles of area below `min_area`:
/// a loop too small or too thin for any such triangle is refused before the fill is computed.
/// `crowded(v)` may say that more than [`MAX_REGION_FACES`] faces surround `v`, so that a
/// region around it is refused without collecting it (it must never hold for other vertices).
pub(crate) fn plan_hole(
    mesh: &Mesh,
    around: &[FaceId],
    rings: usize,
    blocked: &dyn Fn(VertexId) -> bool,
    crowded: &dyn Fn(VertexId) -> bool,
    valid: TriangleCheck<'_>,
    min_area: f64,
) -> Option<HolePlan> {
    let seed = *around.first()?;
    let faces = region(mesh, around, rings, crowded)?;
    let disk = close_disk(mesh, faces, blocked)?;
    let lp = trace_loop(mesh, &disk.out_of)?;
    let loop_v: Vec<VertexId> = lp.iter().map(|&h| mesh.from_vertex(h)).collect();
    let pts: Vec<[f64; 3]> = loop_v.iter().map(|&v| mesh.position(v)).collect();
    if box_too_small(&pts, min_area) {
        return None;
    }
    let (normal, poly) = project_loop(mesh, &disk.faces, &pts, min_area)?;
    if !is_simple_counter_clockwise(&poly) {
        return None;
    }
    let tris = triangulate_polygon(&poly)?;
    let (fill, fill_corners) = fill_triangles(mesh, tris, &loop_v, &lp, normal, valid)?;
    if !diagonals_are_new(mesh, &fill, &disk.edges) || doubles_an_outside_face(mesh, &lp) {
        return None;
    }
    Some(HolePlan {
        seed,
        removed: disk.faces,
        fill,
        fill_corners,
    })
}

/// A region of faces that is a topological disk, with what the plan needs of it.
struct Disk {
    /// The faces, sorted.
    faces: Vec<FaceId>,
    /// The edges of the faces, sorted.
    edges: Vec<EdgeId>,
    /// The loop halfedges sorted by their first vertex: halfedges of region faces whose twin is
    /// outside the region (or a boundary halfedge: a region at the border keeps the border
    /// edges in its loop). The third field is the order of discovery.
    out_of: Vec<(VertexId, HalfedgeId, usize)>,
}

/// The region `faces` (sorted) grown until its loop does not touch itself, if it is then a
/// disk with a loop of 3 to [`MAX_LOOP`] edges and at most [`MAX_REGION_FACES`] faces, none
/// with a `blocked` vertex. A loop that touches itself at a vertex (the region pinched there)
/// takes in the faces around that vertex, a few times at most: the vertex whose second loop
/// halfedge comes first in face order.
fn close_disk(
    mesh: &Mesh,
    mut faces: Vec<FaceId>,
    blocked: &dyn Fn(VertexId) -> bool,
) -> Option<Disk> {
    let mut verts = Vec::new();
    let mut edges = Vec::new();
    let mut out_of: Vec<(VertexId, HalfedgeId, usize)> = Vec::new();
    let mut closings = 0;
    loop {
        if faces.len() > MAX_REGION_FACES {
            return None;
        }
        verts.clear();
        edges.clear();
        out_of.clear();
        for &f in &faces {
            for h in mesh.face_corners(f) {
                let v = mesh.to_vertex(h);
                if blocked(v) {
                    return None;
                }
                verts.push(v);
                edges.push(h.edge());
                let across = mesh.face(h.twin());
                if across.is_none_or(|g| faces.binary_search(&g).is_err()) {
                    out_of.push((mesh.from_vertex(h), h, out_of.len()));
                }
            }
        }
        out_of.sort_unstable_by_key(|&(v, _, at)| (v, at));
        let pinch = out_of
            .windows(2)
            .filter(|w| w[0].0 == w[1].0)
            .min_by_key(|w| w[1].2)
            .map(|w| w[1].0);
        let Some(at) = pinch else { break };
        if closings == 3 {
            return None; // the loop touches itself
        }
        closings += 1;
        faces.extend(mesh.vertex_faces(at));
        sort_unique(&mut faces);
    }
    sort_unique(&mut verts);
    sort_unique(&mut edges);
    // A disk: V - E + F = 1.
    if verts.len() as i64 - edges.len() as i64 + faces.len() as i64 != 1
        || !(3..=MAX_LOOP).contains(&out_of.len())
    {
        return None;
    }
    Some(Disk {
        faces,
        edges,
        out_of,
    })
}

/// The loop halfedges in order around the loop, from the first of `out_of` (sorted by first
/// vertex, each vertex starting one); `None` when they form more than one loop.
fn trace_loop(mesh: &Mesh, out_of: &[(VertexId, HalfedgeId, usize)]) -> Option<Vec<HalfedgeId>> {
    let n_loop = out_of.len();
    let (start, h0, _) = *out_of.first()?;
    let mut lp = vec![h0];
    let mut v = mesh.to_vertex(h0);
    while v != start {
        let at = out_of.binary_search_by_key(&v, |&(u, _, _)| u).ok()?;
        let h = out_of[at].1;
        lp.push(h);
        v = mesh.to_vertex(h);
        if lp.len() > n_loop {
            return None;
        }
    }
    if lp.len() != n_loop {
        return None; // more than one loop
    }
    Some(lp)
}

/// Whether no triangle on `pts` can reach `min_area`: no triangle whose sides are at most the
/// box diagonal d of the points is larger than sqrt(3)/4 d^2 (the equilateral one).
fn box_too_small(pts: &[[f64; 3]], min_area: f64) -> bool {
    let (lo, hi) = pts.iter().fold(
        ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [0, 1, 2].map(|k| lo[k].min(p[k])),
                [0, 1, 2].map(|k| hi[k].max(p[k])),
            )
        },
    );
    let d = sub(hi, lo);
    3f64.sqrt() / 4.0 * dot(d, d) * (1.0 + 1e-9) < min_area
}

/// The loop `pts` projected on its best-fit plane: the plane's unit normal (the covariance
/// eigenvector of the smallest eigenvalue, oriented like the summed area vectors of `faces`)
/// and the 2D points in an orthonormal frame of the plane. `None` when the loop is too thin
/// for any triangle of `min_area` (a needle region has no valid fill).
fn project_loop(
    mesh: &Mesh,
    faces: &[FaceId],
    pts: &[[f64; 3]],
    min_area: f64,
) -> Option<([f64; 3], Vec<[f64; 2]>)> {
    let (c, eigenvalues, axes) = principal_axes(pts);
    let (imin, _) = eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let mut normal = axes[imin];
    let mut sum = [0.0; 3];
    for &f in faces {
        let a = mesh.face_area_vector(f);
        sum = [sum[0] + a[0], sum[1] + a[1], sum[2] + a[2]];
    }
    if dot(normal, sum) < 0.0 {
        normal = normal.map(|x| -x);
    }
    let helper = if normal[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = cross(helper, normal);
    let l1 = dot(e1, e1).sqrt();
    let e1 = e1.map(|x| x / l1);
    let e2 = cross(normal, e1);
    let poly: Vec<[f64; 2]> = pts
        .iter()
        .map(|p| {
            let d = sub(*p, c);
            [dot(d, e1), dot(d, e2)]
        })
        .collect();
    if largest_triangle_bound(pts, [e1, e2, normal]) < min_area {
        return None;
    }
    Some((normal, poly))
}

/// Whether the closed polygon `poly` winds counter-clockwise (a positive signed area) and no
/// two of its sides that are not neighbours meet.
fn is_simple_counter_clockwise(poly: &[[f64; 2]]) -> bool {
    let m = poly.len();
    let signed: f64 = (0..m)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % m]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum();
    if signed.is_nan() || signed <= 0.0 {
        return false;
    }
    for i in 0..m {
        for j in i + 2..m {
            if i == 0 && j == m - 1 {
                continue;
            }
            if segments_cross(poly[i], poly[(i + 1) % m], poly[j], poly[(j + 1) % m]) {
                return false;
            }
        }
    }
    true
}

/// Triangles over the indices of the simple counter-clockwise polygon `poly`, each
/// counter-clockwise: the constrained Delaunay triangulation of its corners that are not on
/// the straight line through their neighbours, with the straight ones fanned in afterwards.
/// `None` when fewer than three corners turn, two project to the same point, or a side
/// cannot be a constraint.
fn triangulate_polygon(poly: &[[f64; 2]]) -> Option<Vec<[usize; 3]>> {
    let m = poly.len();
    // Loop vertices on the straight line through their neighbours (a side of the region along
    // a flat stretch) are left out of the triangulation, which the rounding of the projection
    // would give slivers there, and put back by fanning the fill triangle on their chord.
    let straight: Vec<bool> = (0..m)
        .map(|i| {
            let (a, b, c) = (poly[(i + m - 1) % m], poly[i], poly[(i + 1) % m]);
            let (u, w) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
            let turn = u[0] * w[1] - u[1] * w[0];
            u[0] * w[0] + u[1] * w[1] > 0.0
                && turn.abs() <= 1e-9 * u[0].hypot(u[1]) * w[0].hypot(w[1])
        })
        .collect();
    let kept: Vec<usize> = (0..m).filter(|&i| !straight[i]).collect();
    if kept.len() < 3 {
        return None;
    }
    let mut tris = constrained_delaunay(poly, &kept)?;
    fan_straight_vertices(&mut tris, &kept, m)?;
    Some(tris)
}

/// The constrained Delaunay triangles inside the polygon of the points `poly[kept[..]]`, over
/// indices of `poly`, each counter-clockwise.
fn constrained_delaunay(poly: &[[f64; 2]], kept: &[usize]) -> Option<Vec<[usize; 3]>> {
    let r = kept.len();
    let reduced: Vec<[f64; 2]> = kept.iter().map(|&i| poly[i]).collect();
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut handles = Vec::with_capacity(r);
    for (j, p) in reduced.iter().enumerate() {
        let h = cdt.insert(Point2::new(p[0], p[1])).ok()?;
        if h.index() != j {
            return None; // duplicate projected point
        }
        handles.push(h);
    }
    for j in 0..r {
        let (a, b) = (handles[j], handles[(j + 1) % r]);
        if !cdt.can_add_constraint(a, b) {
            return None;
        }
        cdt.add_constraint(a, b);
    }
    let mut tris: Vec<[usize; 3]> = Vec::with_capacity(poly.len() - 2);
    for face in cdt.inner_faces() {
        let idx = face.vertices().map(|v| kept[v.fix().index()]);
        let q = idx.map(|i| poly[i]);
        let centroid = [
            (q[0][0] + q[1][0] + q[2][0]) / 3.0,
            (q[0][1] + q[1][1] + q[2][1]) / 3.0,
        ];
        if !inside(&reduced, centroid) {
            continue;
        }
        tris.push(if orient(q[0], q[1], q[2]) > 0.0 {
            idx
        } else {
            [idx[0], idx[2], idx[1]]
        });
    }
    Some(tris)
}

/// Puts the polygon corners left out of `kept` (of `m`) back into `tris`: each chord
/// (kept[j], kept[j + 1]) that skips corners is an edge of exactly one triangle, fanned from
/// that triangle's third vertex. `None` when a chord has no triangle.
fn fan_straight_vertices(tris: &mut Vec<[usize; 3]>, kept: &[usize], m: usize) -> Option<()> {
    let r = kept.len();
    for j in 0..r {
        let (a, c) = (kept[j], kept[(j + 1) % r]);
        let skipped: Vec<usize> = (1..m)
            .map(|k| (a + k) % m)
            .take_while(|&i| i != c)
            .collect();
        if skipped.is_empty() {
            continue;
        }
        let at = tris
            .iter()
            .position(|t| (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == c))?;
        let t = tris.swap_remove(at);
        let k = (0..3).find(|&k| t[k] == a)?;
        let x = t[(k + 2) % 3];
        let mut prev = a;
        for &b in skipped.iter().chain(std::iter::once(&c)) {
            tris.push([prev, b, x]);
            prev = b;
        }
    }
    Some(())
}

/// Per fill triangle and corner: the removed face's corner at the same vertex.
type Corners = [HalfedgeId; 3];

/// The fill triangles over the loop vertices `loop_v` (loop halfedges `lp`) from the triangles
/// `tris` over loop indices, with the removed faces' corner at each of their corners. `None`
/// unless there are `m - 2` of them, each facing along `normal` and passing `valid`.
fn fill_triangles(
    mesh: &Mesh,
    tris: Vec<[usize; 3]>,
    loop_v: &[VertexId],
    lp: &[HalfedgeId],
    normal: [f64; 3],
    valid: TriangleCheck<'_>,
) -> Option<(Vec<[VertexId; 3]>, Vec<Corners>)> {
    let m = loop_v.len();
    let mut fill = Vec::with_capacity(tris.len());
    let mut fill_corners = Vec::with_capacity(tris.len());
    // The corner at loop vertex i: the removed face's halfedge pointing to it (lp[i - 1]).
    let corner_at = |i: usize| lp[(i + m - 1) % m];
    for idx in tris {
        let tri = idx.map(|i| loop_v[i]);
        let [a, b, c3] = tri.map(|v| mesh.position(v));
        if dot(area_vector([a, b, c3]), normal) <= 0.0 || !valid(tri) {
            return None;
        }
        fill.push(tri);
        fill_corners.push(idx.map(corner_at));
    }
    if fill.len() != m - 2 {
        return None;
    }
    Some((fill, fill_corners))
}

/// Whether no diagonal of `fill` exists already outside the region of the sorted `edges`
/// (that would make it non-manifold).
fn diagonals_are_new(mesh: &Mesh, fill: &[[VertexId; 3]], edges: &[EdgeId]) -> bool {
    for t in fill {
        for k in 0..3 {
            if let Some(h) = mesh.find_halfedge(t[k], t[(k + 1) % 3])
                && edges.binary_search(&h.edge()).is_err()
            {
                return false;
            }
        }
    }
    true
}

/// Whether the loop `lp` has three edges that all border one outside face: its fill would
/// double that triangle (the last two faces of a closed component shrunk below a tetrahedron).
fn doubles_an_outside_face(mesh: &Mesh, lp: &[HalfedgeId]) -> bool {
    if lp.len() != 3 {
        return false;
    }
    let across: Vec<Option<FaceId>> = lp.iter().map(|&h| mesh.face(h.twin())).collect();
    across[0].is_some() && across.iter().all(|&g| g == across[0])
}

/// Applies `plan` in place: deletes the removed faces, their inner edges and the interior
/// vertices, and links the fill triangles into the loop (the loop halfedges are reused; each
/// diagonal gets a new edge). Face attributes of the fill come from `plan.seed`, corner attributes
/// from `plan.fill_corners`. Returns the new faces.
pub(crate) fn apply_plan(mesh: &mut Mesh, plan: &HolePlan) -> Vec<FaceId> {
    let removed: BTreeSet<FaceId> = plan.removed.iter().copied().collect();
    let mut loop_he: BTreeMap<(VertexId, VertexId), HalfedgeId> = BTreeMap::new();
    let mut inner_edges = BTreeSet::new();
    let mut verts = BTreeSet::new();
    for &f in &plan.removed {
        for h in mesh.face_corners(f) {
            verts.insert(mesh.to_vertex(h));
            let outside = mesh.face(h.twin()).is_none_or(|g| !removed.contains(&g));
            if outside {
                loop_he.insert((mesh.from_vertex(h), mesh.to_vertex(h)), h);
            } else {
                inner_edges.insert(h.edge());
            }
        }
    }
    let loop_verts: BTreeSet<VertexId> = loop_he.keys().map(|k| k.0).collect();
    for &f in &plan.removed {
        mesh.delete_face_raw(f);
    }
    for &e in &inner_edges {
        mesh.delete_edge_raw(e);
    }
    for &v in verts.difference(&loop_verts) {
        mesh.delete_vertex_raw(v);
    }
    let mut diagonal: BTreeMap<(VertexId, VertexId), HalfedgeId> = BTreeMap::new();
    let mut new_faces = Vec::with_capacity(plan.fill.len());
    for (t, corners) in plan.fill.iter().zip(&plan.fill_corners) {
        let mut hs = [HalfedgeId::INVALID; 3];
        for k in 0..3 {
            // Halfedge k of the face runs from t[k + 2] to t[k], so it is the corner at t[k].
            let (x, y) = (t[(k + 2) % 3], t[k]);
            hs[k] = if let Some(&h) = loop_he.get(&(x, y)) {
                h
            } else if let Some(&h) = diagonal.get(&(x, y)) {
                h
            } else {
                let h = mesh.new_edge_raw(x, y);
                diagonal.insert((y, x), h.twin());
                h
            };
        }
        let f = mesh.new_face_raw(hs[0]);
        mesh.face_attrs.push_from(&[(plan.seed.index(), 1.0)]);
        for k in 0..3 {
            mesh.link(hs[k], hs[(k + 1) % 3]);
            mesh.he_face[hs[k].index()] = f;
            mesh.corner_attrs
                .assign(hs[k].index(), &[(corners[k].index(), 1.0)]);
        }
        new_faces.push(f);
    }
    for (&(x, _), &h) in &loop_he {
        mesh.v_out[x.index()] = h;
        mesh.adjust_outgoing(x);
    }
    new_faces
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate;

    #[test]
    fn a_disk_around_a_face_is_refilled_without_new_vertices() {
        // A 6 x 6 grid with its middle vertex lifted: the star of a middle face is a disk whose
        // loop projects to a simple polygon.
        let (mut v, f) = generate::grid(6, 6);
        v[24][2] = 0.3;
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        let seed = mesh.vertex_faces(VertexId(24)).next().unwrap();
        let plan =
            plan_hole(&mesh, &[seed], 0, &|_| false, &|_| false, &|_| true, 0.0).expect("fillable");
        let loop_len = plan.fill.len() + 2;
        // V - E + F = 1 for the removed disk; the fill has loop - 2 triangles.
        assert!(plan.removed.len() >= 6);
        for (t, c) in plan.fill.iter().zip(&plan.fill_corners) {
            // Every fill corner names a removed face's corner at the same vertex.
            for k in 0..3 {
                assert_eq!(mesh.to_vertex(c[k]), t[k]);
                assert!(plan.removed.contains(&mesh.face(c[k]).unwrap()));
            }
        }
        let mut out = mesh.clone();
        let new_faces = apply_plan(&mut out, &plan);
        out.validate().unwrap();
        assert_eq!(new_faces.len(), loop_len - 2);
        for (f, t) in new_faces.iter().zip(&plan.fill) {
            assert_eq!(out.face_vertices(*f), *t);
        }
        assert!(!out.is_valid_vertex(VertexId(24)));
        assert_eq!(out.boundary_loops().len(), 1);
        assert_eq!(out.euler_characteristic(), mesh.euler_characteristic());
        assert_eq!(
            out.n_faces(),
            mesh.n_faces() - plan.removed.len() + loop_len - 2
        );
        out.compact();
        out.validate().unwrap();
        // The fill lies in the plane z = 0 and faces up like the grid.
        for g in out.faces() {
            assert!(out.face_area_vector(g)[2] > 0.0);
        }
    }

    #[test]
    fn regions_at_the_border_keep_it_and_blocked_ones_are_refused() {
        // The corner face of a 3 x 3 grid with its neighbours: the loop runs along the border,
        // whose edges stay (same perimeter, one boundary loop, same Euler characteristic).
        let (v, f) = generate::grid(3, 3);
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        let plan = plan_hole(
            &mesh,
            &[FaceId(0)],
            0,
            &|_| false,
            &|_| false,
            &|_| true,
            0.0,
        )
        .expect("fillable");
        let mut out = mesh.clone();
        apply_plan(&mut out, &plan);
        out.validate().unwrap();
        let perimeter = |m: &Mesh| -> f64 {
            m.boundary_loops()
                .iter()
                .flatten()
                .map(|&h| {
                    let d = sub(m.position(m.to_vertex(h)), m.position(m.from_vertex(h)));
                    dot(d, d).sqrt()
                })
                .sum()
        };
        assert_eq!(out.boundary_loops().len(), 1);
        assert!((perimeter(&out) - perimeter(&mesh)).abs() < 1e-12);
        assert_eq!(out.euler_characteristic(), mesh.euler_characteristic());
        assert!((out.total_area() - mesh.total_area()).abs() < 1e-12);
        let (v, f) = generate::grid(6, 6);
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        let seed = mesh.vertex_faces(VertexId(24)).next().unwrap();
        assert!(plan_hole(&mesh, &[seed], 0, &|_| false, &|_| false, &|_| true, 0.0).is_some());
        assert!(plan_hole(
            &mesh,
            &[seed],
            0,
            &|x| x == VertexId(24),
            &|_| false,
            &|_| true,
            0.0
        )
        .is_none());
        assert!(plan_hole(&mesh, &[seed], 0, &|_| false, &|_| false, &|_| false, 0.0).is_none());
    }

    #[test]
    fn no_triangle_on_the_points_exceeds_the_bound_in_any_orthonormal_frame() {
        let mut rng = crate::random::SplitMix64::new(7);
        for case in 0..200 {
            // Points stretched along a random direction (needles when the stretch is large).
            let stretch = 10f64.powi(case % 7);
            let dir = rng.point(1.0);
            let pts: Vec<[f64; 3]> = (0..12)
                .map(|_| {
                    let (p, t) = (rng.point(1.0), stretch * rng.point(1.0)[0]);
                    [0, 1, 2].map(|k| p[k] + t * dir[k])
                })
                .collect();
            // A random orthonormal frame.
            let a = rng.point(1.0);
            let e1 = a.map(|x| x / dot(a, a).sqrt());
            let b = cross(e1, rng.point(1.0));
            let e2 = b.map(|x| x / dot(b, b).sqrt());
            let bound = largest_triangle_bound(&pts, [e1, e2, cross(e1, e2)]);
            for i in 0..12 {
                for j in i + 1..12 {
                    for k in j + 1..12 {
                        let n = area_vector([pts[i], pts[j], pts[k]]);
                        assert!(0.5 * dot(n, n).sqrt() <= bound, "case {case}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_component_too_small_or_too_thin_for_any_valid_triangle_is_hopeless() {
        // A unit icosphere spans 2 along every axis: the bound is 4 sqrt(3) = 6.93.
        let (v, f) = generate::icosphere(1);
        let sphere = Mesh::from_triangles(v.clone(), &f).unwrap();
        assert!(hopeless_components(&sphere, 7.0).iter().all(|&h| h));
        assert!(hopeless_components(&sphere, 0.1).iter().all(|&h| !h));
        // One vertex dragged to 1e30 off the axes: triangles 1e30 long and about 1 wide. The
        // principal frame is exact only to rounding (1e-16 of 1e30 across), so the bound is
        // near 1e44, far below the 1e50 of the correction at max_edge 1e28.
        let mut far = v.clone();
        far[0] = far[0].map(|x| x * 1e30);
        let needles = Mesh::from_triangles(far, &f).unwrap();
        assert!(hopeless_components(&needles, 1e50).iter().all(|&h| h));
        assert!(hopeless_components(&needles, 1e20).iter().all(|&h| !h));
        // Two components: only the small one is hopeless.
        let mut both = v.clone();
        both.extend(v.iter().map(|p| p.map(|x| 100.0 * x)));
        let mut faces = f.clone();
        faces.extend(f.iter().map(|t| t.map(|i| i + v.len() as u32)));
        let two = Mesh::from_triangles(both, &faces).unwrap();
        let h = hopeless_components(&two, 7.0);
        assert!(h[..v.len()].iter().all(|&x| x) && h[v.len()..].iter().all(|&x| !x));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, ..Default::default() })]

        #[test]
        fn every_planned_fill_keeps_the_mesh_valid_and_the_surface_closed(
            n in 5usize..9,
            bumps in proptest::collection::vec(-1.0f64..1.0, 81),
            height in proptest::prop_oneof![proptest::strategy::Just(0.0), 0.0f64..0.6],
            seed in 0usize..1000,
            rings in 0usize..3,
        ) {
            // A grid with bumped heights (flat when height = 0), a random face and ring count:
            // every plan the planner makes applies to a valid mesh with the same Euler
            // characteristic and boundary, no new vertex, loop - 2 fill faces wound like the
            // removed ones, and corners that name a removed corner at the same vertex. On a flat
            // grid every region has a plan and the area and the border are kept exactly.
            let (mut v, f) = generate::grid(n, n);
            for (p, b) in v.iter_mut().zip(&bumps) {
                p[2] = height * b;
            }
            let mesh = Mesh::from_triangles(v, &f).unwrap();
            let seed = FaceId((seed % mesh.n_faces()) as u32);
            let plan = plan_hole(&mesh, &[seed], rings, &|_| false, &|_| false, &|_| true, 0.0);
            let Some(plan) = plan else {
                // Refused only on a bumped grid (a flat one is always fillable).
                proptest::prop_assert!(height > 0.0);
                return Ok(());
            };
            let mut removed_area = [0.0; 3];
            for &g in &plan.removed {
                let a = mesh.face_area_vector(g);
                removed_area = [0, 1, 2].map(|k| removed_area[k] + a[k]);
            }
            let loop_len = plan.fill.len() + 2;
            for (t, c) in plan.fill.iter().zip(&plan.fill_corners) {
                for k in 0..3 {
                    proptest::prop_assert_eq!(mesh.to_vertex(c[k]), t[k]);
                    proptest::prop_assert!(plan.removed.contains(&mesh.face(c[k]).unwrap()));
                }
            }
            let mut out = mesh.clone();
            let new_faces = apply_plan(&mut out, &plan);
            proptest::prop_assert!(out.validate().is_ok(), "{:?}", out.validate());
            proptest::prop_assert!(out.vertices().all(|x| out.is_manifold_vertex(x)));
            proptest::prop_assert_eq!(out.euler_characteristic(), mesh.euler_characteristic());
            proptest::prop_assert_eq!(out.boundary_loops().len(), 1);
            proptest::prop_assert_eq!(new_faces.len(), loop_len - 2);
            proptest::prop_assert_eq!(
                out.n_faces(),
                mesh.n_faces() - plan.removed.len() + loop_len - 2
            );
            proptest::prop_assert!(out.n_vertices() < mesh.n_vertices() || plan.removed.len() == loop_len - 2);
            for &g in &new_faces {
                proptest::prop_assert!(dot(out.face_area_vector(g), removed_area) > 0.0);
            }
            if height == 0.0 {
                let (a, b) = (mesh.total_area(), out.total_area());
                proptest::prop_assert!((a - b).abs() <= 1e-12 * a, "area {} -> {}", a, b);
            }
        }
    }

    #[test]
    fn every_region_of_a_flat_grid_is_fillable() {
        let (v, f) = generate::grid(8, 8);
        let mesh = Mesh::from_triangles(v, &f).unwrap();
        for seed in mesh.faces() {
            for rings in 0..3 {
                let plan = plan_hole(
                    &mesh,
                    &[seed],
                    rings,
                    &|_| false,
                    &|_| false,
                    &|_| true,
                    0.0,
                );
                assert!(plan.is_some(), "face {seed:?} rings {rings}");
            }
        }
    }
}
