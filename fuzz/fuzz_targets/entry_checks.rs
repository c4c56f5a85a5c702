//! The checks every geometric entry point makes before any work: the coordinate range (finite,
//! at most 2^100 in magnitude) and the output estimate against a face limit.
//!
//! A small generated mesh is scaled by `2^e` for `e` in [-1100, 1100] (far past the range both
//! ways) and one vertex may take any `f64` bit pattern; the edge length is drawn from 1e-40 to
//! 1e40 times the mean edge and the face limit from 0 to 4095. Asserts, on the same positions:
//! - outside the range (a finite coordinate past 2^100, or a non-finite one): nothing is
//!   accepted. `Mesh::from_triangles`, `FaceBvh` and the cotangent Laplacian refuse it with
//!   their `Coordinate` error naming such a vertex, the repair import too for a finite one,
//!   strict import with its defect report, and `inspect` lists it; `correct_topology`,
//!   `isotropic_remesh` and `continuous_remesh_step` return an error (a `Coordinate` one
//!   naming such a vertex, or a parameter error found first);
//! - inside the range: `TooManyFaces` comes with an estimate above its limit that is
//!   `estimated_faces` of the mesh, `BelowResolution` with an edge below `resolution_floor`, and
//!   a correction that succeeds keeps within its limit (at most `max(faces, max_faces) + 2`
//!   faces) and passes `validate()`.
//!
//! Work is bounded by the face limit (the correction stops its splits there, isotropic
//! remeshing refuses estimates above it and runaways past 8 times the estimate).
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use meshcore::import::{import_repair, import_strict, inspect, ImportError, ImportOptions};
use meshcore::ops::cotan_laplacian;
use meshcore::range::{check_coordinates, CoordinateError, MAX_COORDINATE};
use meshcore::remesh::budget::{estimated_faces, resolution_floor};
use meshcore::remesh::continuous::{
    continuous_remesh_step, ContinuousError, ContinuousParams, EdgeLength,
};
use meshcore::remesh::isotropic::{isotropic_remesh, IsotropicError, IsotropicParams};
use meshcore::remesh::{correct_topology, CorrectionError, CorrectionParams};
use meshcore::spatial::{FaceBvh, SpatialError};
use meshcore::{generate, BuildError, Mesh};

#[derive(Debug, Arbitrary)]
struct Input {
    /// Grid, icosphere or torus, small.
    shape: u8,
    /// The scale `2^(e % 1101)` with the sign of `e`.
    scale_exponent: i16,
    /// One vertex (index mod n) set to these raw bits in one axis.
    raw: Option<(u16, u8, u64)>,
    /// The edge length: `10^(k / 32 - 40)` mean edges, k in 0..=2560.
    edge: u16,
    /// The face limit (mod 4096).
    max_faces: u16,
}

fn shape(k: u8) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    match k % 3 {
        0 => generate::grid(1 + usize::from(k / 3 % 4), 2),
        1 => generate::icosphere(u32::from(k / 3 % 2)),
        _ => generate::torus(3 + usize::from(k / 3 % 3), 3),
    }
}

/// `x * 2^e` in steps that stay finite where the product is.
fn times_pow2(mut x: f64, mut e: i32) -> f64 {
    while e > 1000 {
        x *= 2f64.powi(1000);
        e -= 1000;
    }
    while e < -1000 {
        x *= 2f64.powi(-1000);
        e += 1000;
    }
    x * 2f64.powi(e)
}

/// The vertex a coordinate error names must really be outside the range.
fn names_a_bad_vertex(e: &CoordinateError, p: &[[f64; 3]]) -> bool {
    let bad = |c: &f64| !(c.is_finite() && c.abs() <= MAX_COORDINATE);
    match *e {
        CoordinateError::NonFinite { vertex } => p
            .get(vertex)
            .is_some_and(|q| q.iter().any(|c| !c.is_finite())),
        CoordinateError::OutOfRange { vertex, value } => p.get(vertex).is_some_and(|q| {
            q.iter().any(|c| c.to_bits() == value.to_bits()) && bad(&value) && value.is_finite()
        }),
    }
}

fuzz_target!(|input: Input| {
    let (v, faces) = shape(input.shape);
    let e = i32::from(input.scale_exponent) % 1101;
    let mut p: Vec<[f64; 3]> = v.iter().map(|q| q.map(|x| times_pow2(x, e))).collect();
    if let Some((i, axis, bits)) = input.raw {
        let n = p.len();
        p[usize::from(i) % n][usize::from(axis % 3)] = f64::from_bits(bits);
    }
    let finite = p.iter().flatten().all(|c| c.is_finite());
    let in_range = check_coordinates(&p).is_ok();
    // A vertex with finite coordinates, one past the range (a vertex with a non-finite one is
    // a non-finite vertex, which the repair drops).
    let finite_out = p
        .iter()
        .any(|q| q.iter().all(|c| c.is_finite()) && q.iter().any(|c| c.abs() > MAX_COORDINATE));

    // The array entry points.
    match Mesh::from_triangles(p.clone(), &faces) {
        Err(BuildError::Array(meshcore::arrays::ArrayError::Coordinate(err))) => {
            assert!(!in_range && names_a_bad_vertex(&err, &p), "{err}")
        }
        Err(err) => panic!("build refused a generated mesh: {err}"),
        Ok(_) => assert!(in_range, "build accepted coordinates outside the range"),
    }
    match FaceBvh::new(&p, &faces) {
        Err(SpatialError::Array(meshcore::arrays::ArrayError::Coordinate(err))) => {
            assert!(!in_range && names_a_bad_vertex(&err, &p))
        }
        Err(err) => panic!("bvh: {err}"),
        Ok(_) => assert!(in_range, "the BVH accepted coordinates outside the range"),
    }
    let opts = ImportOptions::default();
    let report = inspect(&p, &faces, &opts).expect("inspect takes any coordinates");
    assert_eq!(!report.out_of_range_vertices.is_empty(), finite_out);
    match import_strict(&p, &faces, &opts) {
        Ok(_) => assert!(in_range),
        Err(ImportError::Defects(r)) => assert!(!r.is_clean()),
        Err(err) => panic!("strict import: {err}"),
    }
    match import_repair(&p, &faces, &opts) {
        Ok(_) => assert!(!finite_out, "repair accepted a coordinate past the range"),
        Err(ImportError::Array(meshcore::arrays::ArrayError::Coordinate(err))) => {
            assert!(finite_out && names_a_bad_vertex(&err, &p))
        }
        Err(err) => panic!("repair import: {err}"),
    }

    // The mesh entry points, on a mesh built in range and then moved.
    let mut mesh = Mesh::from_triangles(v.clone(), &faces).expect("generated meshes are valid");
    mesh.positions_mut().copy_from_slice(&p);
    let mean = mesh.edges().map(|e| mesh.edge_length(e)).sum::<f64>() / mesh.n_edges() as f64;
    let edge = 10f64.powf(f64::from(input.edge % 2561) / 32.0 - 40.0) * mean;
    let max_faces = usize::from(input.max_faces % 4096);
    match cotan_laplacian(&p, &faces) {
        Err(meshcore::ops::OpsError::Array(meshcore::arrays::ArrayError::Coordinate(err))) => {
            assert!(!in_range && names_a_bad_vertex(&err, &p))
        }
        Err(err) => assert!(in_range, "cotan: {err}"),
        Ok(_) => assert!(in_range, "cotan accepted coordinates outside the range"),
    }
    let mut params = CorrectionParams::new(edge);
    params.max_faces = max_faces;
    match correct_topology(&mesh, &params) {
        Err(CorrectionError::Coordinate(err)) => assert!(!in_range && names_a_bad_vertex(&err, &p)),
        // Outside the range any error will do (an edge length derived from such a mesh may be
        // refused first); a success would not.
        Err(_) if !in_range => {}
        Err(CorrectionError::TooManyFaces {
            estimated_faces: est,
            limit,
            ..
        }) => {
            assert!(est > limit as f64 && limit == max_faces);
            assert_eq!(est.to_bits(), estimated_faces(&mesh, edge).to_bits());
        }
        Err(CorrectionError::BelowResolution { floor, .. }) => {
            assert!(edge < floor && floor == resolution_floor(&mesh).1)
        }
        Err(CorrectionError::InvalidMaxEdge(x)) => assert!(!(x.is_finite() && x > 0.0)),
        Err(CorrectionError::TooManySplits { .. }) => {}
        Err(err) => panic!("correct: {err}"),
        Ok(out) => {
            assert!(in_range && finite);
            out.mesh.validate().expect("corrected mesh validates");
            // The splits stop at (max_faces - faces) / 2 + 1, two faces each.
            assert!(out.mesh.n_faces() <= faces.len().max(max_faces) + 2);
        }
    }
    let mut iso = IsotropicParams::new(edge);
    iso.max_faces = max_faces;
    iso.iterations = 2;
    match isotropic_remesh(&mesh, &iso) {
        Err(IsotropicError::Coordinate(err)) => assert!(!in_range && names_a_bad_vertex(&err, &p)),
        Err(_) if !in_range => {}
        Err(IsotropicError::TooManyFaces {
            estimated_faces: est,
            limit,
            ..
        }) => {
            assert!(est > limit as f64 && limit == max_faces)
        }
        Err(IsotropicError::BelowResolution { floor, .. }) => {
            assert!(floor == resolution_floor(&mesh).1)
        }
        Err(_) => {}
        Ok(out) => {
            assert!(in_range);
            out.mesh.validate().expect("remeshed mesh validates");
        }
    }
    match continuous_remesh_step(&mesh, &ContinuousParams::new(EdgeLength::Uniform(edge))) {
        Err(ContinuousError::Coordinate(err)) => assert!(!in_range && names_a_bad_vertex(&err, &p)),
        Err(_) if !in_range => {}
        Err(_) => {}
        Ok(out) => {
            assert!(in_range);
            out.mesh.validate().expect("continuous step validates");
        }
    }
});
