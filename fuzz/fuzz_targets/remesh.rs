//! Both remeshers on arbitrary meshes (generated, or the repair of an arbitrary face soup) with
//! arbitrary spiky displacements and arbitrary parameters: isotropic remeshing
//! (`isotropic_remesh`: target length tiny, huge, NaN; iterations; feature angle; adaptive
//! sizing; locks; projection on or off; UV charts, their seams kept or not) and one continuous
//! remeshing step (`continuous_remesh_step`: uniform or per-vertex reference lengths, some
//! invalid; locks; flips on or off; UV charts). Never panics; invalid parameters give a typed
//! error; on `Ok` the mesh passes `validate()`, keeps the input's Euler characteristic,
//! components and boundary loops, locked vertices stay where they were, and the provenance rows
//! are non-negative and sum to 1 (continuous, and isotropic with projection: `V_out = P V_in`);
//! with UV charts, no output face mixes two charts' corner values. The isotropic runs go through
//! `isotropic_remesh_with_progress`: iterations 1 to N reported in order on `Ok`, none on `Err`.
//!
//! Work is bounded: the isotropic target length (and the adaptive minimum) is raised, when
//! needed, so about `FACE_LIMIT` faces at most are made, and iterations are capped; a continuous
//! step splits every edge at most once.
#![no_main]

mod common;

use arbitrary::Arbitrary;
use common::{add_spikes, base_mesh, check_provenance_rows, mean_edge, scale_and_stretch, Base};
use libfuzzer_sys::fuzz_target;
use meshcore::range::check_mesh_coordinates;
use meshcore::remesh::budget::resolution_floor;
use meshcore::remesh::continuous::{
    continuous_remesh_step, ContinuousError, ContinuousParams, EdgeLength,
};
use meshcore::remesh::isotropic::{
    isotropic_remesh_with_progress, AdaptiveSizing, IsotropicError, IsotropicParams, Relaxation,
};
use meshcore::{AttributeRule, Mesh};
use sprs::CsMat;

const FACE_LIMIT: f64 = 2000.0;

#[derive(Debug, Arbitrary)]
enum Length {
    /// `k / 32` times the mean input edge length (`k = 0`: zero).
    Relative(u8),
    /// Any float.
    Raw(f64),
}

#[derive(Debug, Arbitrary)]
enum Remesher {
    Isotropic {
        target: Length,
        iterations: u8,
        feature_angle: Option<u8>,
        /// (min, max, error) as multiples of the target, or raw; the gradation byte is
        /// `b / 64`, except 255 (no grading) and 254 (an invalid, negative gradation).
        adaptive: Option<(Length, Length, Length, u8)>,
        project: bool,
        uniform_relaxation: bool,
        remove_caps: bool,
        /// UV charts `(stripe width in mean edges, or per face when 0; keep_seams)`.
        charts: Option<(u8, bool)>,
    },
    Continuous {
        uniform: Option<Length>,
        /// Per-vertex lengths (cycled over the vertices; one too few when `short`).
        per_vertex: Vec<u8>,
        short: bool,
        flip: bool,
        /// UV charts as for `Isotropic` (their seams are always kept).
        charts: Option<u8>,
    },
}

#[derive(Debug, Arbitrary)]
struct Input {
    base: Base,
    stretch: [u8; 3],
    spikes: Vec<(u16, [i8; 3], u8)>,
    scale_exponent: i8,
    locked: Vec<u16>,
    lock_wrong_length: bool,
    remesher: Remesher,
}

fn length(l: &Length, unit: f64, div: f64) -> f64 {
    match *l {
        Length::Relative(k) => f64::from(k) / div * unit,
        Length::Raw(x) => x,
    }
}

fn valid(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn topology(m: &Mesh) -> [i64; 3] {
    [
        m.euler_characteristic(),
        m.connected_components().count as i64,
        m.boundary_loops().len() as i64,
    ]
}

/// Rows non-negative and summing to 1; with `exact`, `V_out = P V_in` to rounding.
fn check_provenance(p: &CsMat<f64>, input: &Mesh, out: &Mesh, exact: bool, what: &str) {
    assert_eq!(
        (p.rows(), p.cols()),
        (out.n_vertices(), input.n_vertices()),
        "{what}: P shape"
    );
    let size = input
        .positions()
        .iter()
        .flat_map(|q| q.iter())
        .fold(0.0f64, |a, c| a.max(c.abs()))
        .max(f64::MIN_POSITIVE);
    let tolerance = exact.then_some(1e-8 * size);
    check_provenance_rows(p, input.positions(), out, tolerance, what);
}

/// Every locked input vertex is an output vertex with an identity row at the same position.
fn check_locked(p: &CsMat<f64>, input: &Mesh, out: &Mesh, locked: &[bool], what: &str) {
    let mut kept = vec![false; input.n_vertices()];
    for (row, v) in p.outer_iterator().zip(out.vertices()) {
        let entries: Vec<(usize, f64)> = row.iter().map(|(c, w)| (c, *w)).collect();
        if let [(c, w)] = entries[..] {
            if w == 1.0 && out.position(v) == input.positions()[c] {
                kept[c] = true;
            }
        }
    }
    for (i, &l) in locked.iter().enumerate() {
        assert!(!l || kept[i], "{what}: locked vertex {i} moved or vanished");
    }
}

/// What both remeshers promise on `Ok`: a valid mesh with the input's topology, provenance
/// rows that are a partition of unity (`V_out = P V_in` with `exact`), locked vertices kept, and
/// one source face per output face.
struct Output<'a> {
    mesh: &'a Mesh,
    provenance: &'a CsMat<f64>,
    face_provenance: &'a [u32],
}

fn check_output(input: &Mesh, out: Output<'_>, exact: bool, locked: &[bool], what: &str) {
    if let Err(e) = out.mesh.validate() {
        panic!("{what} output fails validate(): {e}");
    }
    assert_eq!(
        topology(out.mesh),
        topology(input),
        "{what} changed the topology"
    );
    check_provenance(out.provenance, input, out.mesh, exact, what);
    check_locked(out.provenance, input, out.mesh, locked, what);
    assert_eq!(out.face_provenance.len(), out.mesh.n_faces());
}

/// Gives every corner the attribute `uvc = [x, y, chart]`, the chart of its face: stripes
/// `width` mean edges wide along x, or a chart per face index mod 3 when `width` is 0. Edges
/// between charts are UV seams.
fn add_charts(mesh: &mut Mesh, width: u8, mean_edge: f64) {
    let mut uvc = vec![[0.0; 3]; mesh.halfedge_capacity()];
    for f in mesh.faces().collect::<Vec<_>>() {
        let ps = mesh.face_vertices(f).map(|v| mesh.position(v));
        let chart = if width == 0 {
            f64::from(f.0 % 3)
        } else {
            let x = (ps[0][0] + ps[1][0] + ps[2][0]) / 3.0 / (mean_edge * f64::from(width % 8 + 1));
            if x.is_finite() {
                (x.floor() as i64).rem_euclid(3) as f64
            } else {
                0.0
            }
        };
        for corner in mesh.face_corners(f) {
            let p = mesh.position(mesh.to_vertex(corner));
            uvc[corner.index()] = [p[0], p[1], chart];
        }
    }
    mesh.corner_attributes_mut()
        .insert_values("uvc", uvc, [0.0; 3], AttributeRule::Interpolate)
        .expect("a new corner column");
}

/// No output face mixes charts: its three corners carry one chart value, exactly one of the
/// input's (each corner is interpolated from faces of its face's own side of every seam).
fn check_charts(out: &Mesh) {
    let uvc = out
        .corner_attributes()
        .get::<[f64; 3]>("uvc")
        .expect("the chart column is carried");
    for f in out.faces() {
        let c = out.face_corners(f).map(|h| uvc[h.index()][2]);
        let chart = c[0].round();
        assert!(
            (0.0..=2.0).contains(&chart) && c.iter().all(|&x| (x - chart).abs() < 1e-9),
            "face {f:?} mixes charts: {c:?}"
        );
    }
}

fuzz_target!(|input: Input| {
    let Some(mut mesh) = base_mesh(&input.base) else {
        return;
    };
    let n = mesh.vertex_capacity();
    scale_and_stretch(&mut mesh, input.scale_exponent, input.stretch);
    let h = mean_edge(&mesh);
    add_spikes(&mut mesh, &input.spikes, h);
    let mut locked = Vec::new();
    if !input.locked.is_empty() {
        locked = vec![false; n + usize::from(input.lock_wrong_length)];
        for &v in input.locked.iter().take(32) {
            locked[v as usize % n] = true;
        }
    }
    let bad_lock = !locked.is_empty() && input.lock_wrong_length;
    match input.remesher {
        Remesher::Isotropic {
            target,
            iterations,
            feature_angle,
            adaptive,
            project,
            uniform_relaxation,
            remove_caps,
            charts,
        } => {
            if let Some((width, _)) = charts {
                add_charts(&mut mesh, width, h);
            }
            // The shortest target that makes about FACE_LIMIT equilateral faces.
            let floor = (mesh.total_area() / (FACE_LIMIT * 3f64.sqrt() / 4.0)).sqrt();
            let mut l = length(&target, h, 32.0);
            if valid(l) && valid(floor) {
                l = l.max(floor);
            }
            let mut params = IsotropicParams::new(l);
            params.iterations = usize::from(iterations % 6);
            params.feature_angle_deg = feature_angle.map(|a| f64::from(a) * 0.75);
            params.project = project;
            params.relaxation = if uniform_relaxation {
                Relaxation::Uniform
            } else {
                Relaxation::Area
            };
            params.remove_caps = remove_caps;
            params.locked = locked.clone();
            params.keep_seams = charts.is_some_and(|(_, keep)| keep);
            let mut bad_sizing = false;
            let mut bad_gradation = false;
            if let Some((lo, hi, err, grading)) = adaptive {
                let unit = if valid(l) { l } else { h };
                let (mut lo, mut hi, err) = (
                    length(&lo, unit, 32.0),
                    length(&hi, unit, 8.0),
                    length(&err, unit, 64.0),
                );
                if valid(lo) && valid(hi) && valid(err) && lo <= hi {
                    if valid(floor) {
                        lo = lo.max(floor);
                        hi = hi.max(lo);
                    }
                } else {
                    bad_sizing = true;
                }
                let gradation = match grading {
                    255 => f64::INFINITY,
                    254 => -1.0,
                    b => f64::from(b) / 64.0,
                };
                bad_gradation = gradation < 0.0;
                params.adaptive = Some(AdaptiveSizing::new(lo, hi, err).with_gradation(gradation));
            }
            let mut reported = Vec::new();
            let result =
                isotropic_remesh_with_progress(&mesh, &params, &mut |at| reported.push(at));
            match &result {
                Ok(_) => assert!(
                    reported
                        .iter()
                        .map(|at| (at.iteration, at.iterations))
                        .eq((1..=params.iterations).map(|i| (i, params.iterations))),
                    "progress {reported:?}"
                ),
                Err(_) => assert!(reported.is_empty(), "progress before an error"),
            }
            match result {
                Err(IsotropicError::InvalidTargetEdge(_)) => {
                    assert!(!valid(l), "target {l} refused")
                }
                Err(IsotropicError::InvalidSizing { .. }) => assert!(bad_sizing, "sizing refused"),
                Err(IsotropicError::InvalidGradation(g)) => {
                    assert!(bad_gradation && !bad_sizing, "gradation {g} refused")
                }
                Err(IsotropicError::LockedLength { .. }) => assert!(bad_lock, "lock flags refused"),
                Err(IsotropicError::InvalidFeatureAngle(a)) => {
                    assert!(!(0.0..=180.0).contains(&a), "feature angle {a} refused")
                }
                Err(IsotropicError::NoFaces) => assert_eq!(mesh.n_faces(), 0),
                Err(IsotropicError::Coordinate(e)) => {
                    assert!(check_mesh_coordinates(&mesh).is_err(), "{e}")
                }
                Err(IsotropicError::BelowResolution { floor, .. }) => {
                    assert_eq!(floor, resolution_floor(&mesh).1)
                }
                Err(IsotropicError::TooManyFaces {
                    estimated_faces,
                    limit,
                    ..
                }) => assert!(estimated_faces > limit as f64, "{estimated_faces} refused"),
                // A degenerate input (needles far thinner than the target) is stopped, never
                // below 4096 faces.
                Err(IsotropicError::Runaway { faces, .. }) => assert!(faces >= 4096, "{faces}"),
                Ok(out) => {
                    // With adaptive sizing the target is only a fallback.
                    assert!(valid(l) || params.adaptive.is_some(), "target {l} accepted");
                    assert!(
                        !bad_sizing && !bad_gradation && !bad_lock,
                        "invalid sizing, gradation or locks accepted"
                    );
                    let angle_ok = params
                        .feature_angle_deg
                        .is_none_or(|a| (0.0..=180.0).contains(&a));
                    assert!(angle_ok, "feature angle outside [0, 180] accepted");
                    let output = Output {
                        mesh: &out.mesh,
                        provenance: &out.provenance,
                        face_provenance: &out.face_provenance,
                    };
                    check_output(&mesh, output, project, &locked, "isotropic");
                    if charts.is_some() {
                        check_charts(&out.mesh);
                    }
                    assert!(out
                        .face_provenance
                        .iter()
                        .all(|&f| (f as usize) < mesh.n_faces()));
                }
            }
        }
        Remesher::Continuous {
            uniform,
            per_vertex,
            short,
            flip,
            charts,
        } => {
            if let Some(width) = charts {
                add_charts(&mut mesh, width, h);
            }
            let (edge_length, bad_length) = match uniform {
                Some(u) => {
                    let x = length(&u, h, 32.0);
                    (EdgeLength::Uniform(x), !valid(x))
                }
                None if per_vertex.is_empty() => (EdgeLength::Uniform(h), !valid(h)),
                None => {
                    let count = if short { n - 1 } else { n };
                    let v: Vec<f64> = (0..count)
                        .map(|i| f64::from(per_vertex[i % per_vertex.len()]) / 32.0 * h)
                        .collect();
                    let bad = short || v.iter().any(|&x| !valid(x));
                    (EdgeLength::PerVertex(v), bad)
                }
            };
            let mut params = ContinuousParams::new(edge_length);
            params.locked = locked.clone();
            params.flip = flip;
            match continuous_remesh_step(&mesh, &params) {
                Err(ContinuousError::InvalidEdgeLength { .. })
                | Err(ContinuousError::EdgeLengthCount { .. }) => {
                    assert!(bad_length, "valid reference lengths refused")
                }
                Err(ContinuousError::LockedLength { .. }) => {
                    assert!(bad_lock, "lock flags refused")
                }
                Err(ContinuousError::Coordinate(e)) => {
                    assert!(check_mesh_coordinates(&mesh).is_err(), "{e}")
                }
                Ok(out) => {
                    assert!(
                        !bad_length && !bad_lock,
                        "invalid lengths or locks accepted"
                    );
                    let output = Output {
                        mesh: &out.mesh,
                        provenance: &out.provenance,
                        face_provenance: &out.face_provenance,
                    };
                    check_output(&mesh, output, true, &locked, "continuous step");
                    if charts.is_some() {
                        check_charts(&out.mesh);
                    }
                    assert_eq!(out.edge_length.len(), out.mesh.n_vertices());
                    assert!(out.edge_length.iter().all(|&x| valid(x)));
                }
            }
        }
    }
});
