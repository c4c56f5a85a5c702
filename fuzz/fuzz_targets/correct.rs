//! The topology correction on arbitrary meshes (generated, or the repair of an arbitrary face
//! soup) deformed by arbitrary spiky displacements, with arbitrary parameters (eps tiny, huge,
//! NaN or negative, locked vertices, a reference or not, wrong lengths): never panics; invalid
//! parameters give a typed error; on `Ok` the mesh passes `validate()`, is manifold, every edge
//! longer than eps is pinned (reported), and the provenance reproduces the output from the input
//! with non-negative rows summing to 1.
//!
//! Work is bounded by the input: eps is raised, when needed, so the estimated output size
//! (sum over faces of (longest edge / eps)^2) stays under `WORK_LIMIT`.
#![no_main]

mod common;

use arbitrary::Arbitrary;
use common::{add_spikes, base_mesh, check_provenance_rows, mean_edge, scale_and_stretch, Base};
use libfuzzer_sys::fuzz_target;
use meshcore::range::check_mesh_coordinates;
use meshcore::remesh::budget::resolution_floor;
use meshcore::remesh::{correct_topology, CorrectionError, CorrectionParams};
use meshcore::Mesh;

const WORK_LIMIT: f64 = 3000.0;

#[derive(Debug, Arbitrary)]
enum Eps {
    /// `k / 64` times the mean input edge length (`k = 0` gives eps = 0).
    Relative(u8),
    /// Any float: NaN, infinities, negative, subnormal, huge.
    Raw(f64),
}

#[derive(Debug, Arbitrary)]
enum Reference {
    None,
    /// The positions before the displacements.
    Rest,
    /// A wrong-length reference (must be refused).
    Truncated(u8),
    /// The rest positions with one NaN coordinate (must be refused).
    WithNan(u16),
}

#[derive(Debug, Arbitrary)]
struct Input {
    base: Base,
    /// Per-axis stretch `1 + s / 32` of the whole mesh.
    stretch: [u8; 3],
    /// Spikes: vertex, direction, length in mean edge lengths (`/ 8`, so up to 32).
    spikes: Vec<(u16, [i8; 3], u8)>,
    /// Overall scale `2^(s / 4)`: tiny and huge coordinates.
    scale_exponent: i8,
    eps: Eps,
    reference: Reference,
    /// Vertices to lock; `lock_wrong_length` makes the flag vector one too long.
    locked: Vec<u16>,
    lock_wrong_length: bool,
    area_tolerance: u8,
    max_rounds: u8,
}

/// Sum over faces of (longest edge / eps)^2: about the number of faces the splits make.
fn work(m: &Mesh, eps: f64) -> f64 {
    m.faces()
        .map(|f| {
            let longest = m
                .face_corners(f)
                .iter()
                .map(|h| m.edge_length(h.edge()))
                .fold(0.0, f64::max);
            (longest / eps).powi(2)
        })
        .sum()
}

fuzz_target!(|input: Input| {
    let Some(mut mesh) = base_mesh(&input.base) else {
        return;
    };
    let n = mesh.vertex_capacity();
    scale_and_stretch(&mut mesh, input.scale_exponent, input.stretch);
    let rest = mesh.positions().to_vec();
    let h = mean_edge(&mesh);
    add_spikes(&mut mesh, &input.spikes, h);
    let mut eps = match input.eps {
        Eps::Relative(k) => f64::from(k) / 64.0 * h,
        Eps::Raw(x) => x,
    };
    if eps.is_finite() && eps > 0.0 {
        let w = work(&mesh, eps);
        if !(w <= WORK_LIMIT) {
            eps *= (w / WORK_LIMIT).sqrt() * 1.01;
        }
    }
    let mut params = CorrectionParams::new(eps);
    params.area_tolerance = f64::from(input.area_tolerance) / 255.0 * 1e-3;
    params.max_rounds = usize::from(input.max_rounds % 16);
    let mut bad_reference = false;
    params.reference = match input.reference {
        Reference::None => None,
        Reference::Rest => Some(rest.clone()),
        Reference::Truncated(k) => {
            bad_reference = true;
            Some(rest[..rest.len().saturating_sub(1 + k as usize)].to_vec())
        }
        Reference::WithNan(k) => {
            bad_reference = true;
            let mut r = rest.clone();
            r[k as usize % n][1] = f64::NAN;
            Some(r)
        }
    };
    let mut any_locked = false;
    if !input.locked.is_empty() {
        let mut flags = vec![false; n + usize::from(input.lock_wrong_length)];
        for &v in input.locked.iter().take(64) {
            flags[v as usize % n] = true;
            any_locked = true;
        }
        params.locked = flags;
    }
    let bad_lock = !params.locked.is_empty() && input.lock_wrong_length;
    let result = correct_topology(&mesh, &params);
    let out = match result {
        Err(CorrectionError::InvalidMaxEdge(_)) => {
            assert!(!(eps.is_finite() && eps > 0.0), "eps {eps} refused");
            return;
        }
        Err(CorrectionError::Coordinate(e)) => {
            assert!(check_mesh_coordinates(&mesh).is_err(), "{e}");
            return;
        }
        Err(CorrectionError::BelowResolution { floor, .. }) => {
            assert!(
                eps < floor && floor == resolution_floor(&mesh).1,
                "eps {eps} refused"
            );
            return;
        }
        Err(CorrectionError::TooManyFaces {
            estimated_faces,
            limit,
            ..
        }) => {
            assert!(estimated_faces > limit as f64, "{estimated_faces} refused");
            return;
        }
        Err(e) => {
            assert!(bad_reference || bad_lock, "unexpected error: {e}");
            return;
        }
        Ok(out) => out,
    };
    assert!(eps.is_finite() && eps > 0.0, "eps {eps} accepted");
    assert!(
        !bad_reference && !bad_lock,
        "invalid reference or lock flags accepted"
    );
    let m = &out.mesh;
    if let Err(e) = m.validate() {
        panic!("the corrected mesh fails validate(): {e}");
    }
    assert!(
        m.vertices().all(|v| m.is_manifold_vertex(v)),
        "non-manifold vertex"
    );
    // Every edge longer than eps must be pinned (and then counted as such).
    let long = m.edges().filter(|&e| m.edge_length(e) > eps).count();
    let r = &out.report;
    assert!(
        r.max_unlocked_edge_out <= eps,
        "unpinned edge {} > eps {eps}",
        r.max_unlocked_edge_out
    );
    assert_eq!(
        long, r.pinned_long_edges,
        "edges > eps that are not reported pinned"
    );
    if !any_locked {
        assert_eq!(long, 0, "an edge > eps with nothing locked");
    }
    assert_eq!(r.vertices_out, m.n_vertices());
    assert_eq!(r.faces_out, m.n_faces());
    // Provenance: N_out x N_in, non-negative rows summing to 1, V_out = P V_in.
    let p = &out.provenance;
    assert_eq!((p.rows(), p.cols()), (m.n_vertices(), n));
    let size = rest
        .iter()
        .chain(mesh.positions())
        .flat_map(|q| q.iter())
        .fold(0.0f64, |a, c| a.max(c.abs()));
    let tolerance = 1e-9 * size.max(f64::MIN_POSITIVE);
    check_provenance_rows(p, mesh.positions(), m, Some(tolerance), "correct");
    assert_eq!(out.face_provenance.len(), m.n_faces());
    let faces_in = mesh.n_faces();
    assert!(out.face_provenance.iter().all(|&f| (f as usize) < faces_in));
    let cp = &out.corner_provenance;
    assert_eq!((cp.rows(), cp.cols()), (3 * m.n_faces(), 3 * faces_in));
    for (i, row) in cp.outer_iterator().enumerate() {
        let sum: f64 = row.iter().map(|(_, w)| *w).sum();
        assert!((sum - 1.0).abs() <= 1e-9, "corner row {i} sums to {sum}");
    }
});
