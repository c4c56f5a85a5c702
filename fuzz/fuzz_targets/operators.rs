//! Fuzz target: every operator and spatial query on arbitrary small meshes (any positions,
//! any indices, degenerate and non-manifold faces included) must return `Ok` with finite
//! values or a typed error, never panic.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use meshcore::ops::{self, CgOptions, LaplacianLoss, MassKind, NormalWeighting, SmoothKind};
use meshcore::spatial::FaceBvh;

#[derive(Debug, Arbitrary)]
struct Input {
    /// Coordinates as small integers scaled, so coincident and collinear points are common.
    coords: Vec<(i8, i8, i8)>,
    /// Raw faces; indices may be out of range.
    faces: Vec<(u8, u8, u8)>,
    queries: Vec<(i8, i8, i8)>,
    rays: Vec<((i8, i8, i8), (i8, i8, i8))>,
    scale: u8,
    lambda: u8,
}

fn finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

fuzz_target!(|input: Input| {
    let s = 1.0 / (1.0 + input.scale as f64);
    let v: Vec<[f64; 3]> = input
        .coords
        .iter()
        .take(24)
        .map(|&(x, y, z)| [x as f64 * s, y as f64 * s, z as f64 * 0.37 * s])
        .collect();
    let f: Vec<[u32; 3]> = input
        .faces
        .iter()
        .take(32)
        .map(|&(a, b, c)| [a as u32 % 26, b as u32 % 26, c as u32 % 26])
        .collect();
    let Ok(()) = meshcore::arrays::check_arrays(&v, &f) else {
        // Out-of-range faces must be rejected by every entry point.
        assert!(ops::cotan_laplacian(&v, &f).is_err());
        assert!(FaceBvh::new(&v, &f).is_err());
        return;
    };
    let (l, _) = ops::cotan_laplacian(&v, &f).unwrap();
    assert!(finite(l.data()));
    let (li, _) = ops::intrinsic_delaunay_cotan_laplacian(&v, &f).unwrap();
    assert!(finite(li.data()));
    assert!(finite(ops::uniform_laplacian(v.len(), &f).unwrap().data()));
    assert!(finite(
        ops::mean_neighbour_laplacian(v.len(), &f).unwrap().data()
    ));
    for kind in [MassKind::Barycentric, MassKind::Voronoi] {
        assert!(finite(ops::mass_matrix(&v, &f, kind).unwrap().data()));
    }
    for w in [
        NormalWeighting::Uniform,
        NormalWeighting::Area,
        NormalWeighting::Angle,
    ] {
        assert!(finite(&ops::vertex_normals(&v, &f, w).unwrap().concat()));
    }
    assert!(finite(&ops::face_normals(&v, &f).unwrap().concat()));
    assert!(finite(&ops::internal_angles(&v, &f).unwrap().concat()));
    assert!(finite(&ops::gaussian_curvature(&v, &f).unwrap()));
    assert!(finite(
        &ops::mean_curvature_normal(&v, &f).unwrap().concat()
    ));
    for loss in [
        LaplacianLoss::uniform(v.len(), &f).unwrap(),
        LaplacianLoss::cotangent(&v, &f).unwrap(),
    ] {
        let mut g = vec![[0.0f64; 3]; v.len()];
        assert!(loss.value_and_grad(&v, &mut g).unwrap().is_finite());
        assert!(finite(&g.concat()));
    }
    let lambda = input.lambda as f64 / 64.0;
    assert!(finite(
        &ops::explicit_smooth(&v, &f, SmoothKind::Cotan, lambda.min(1.0), 2)
            .unwrap()
            .concat()
    ));
    let opts = CgOptions {
        tolerance: 1e-8,
        max_iterations: 200,
    };
    if let Ok((x, _)) = ops::implicit_smooth(&v, &f, lambda, opts) {
        assert!(finite(&x.concat()));
    }
    match FaceBvh::new(&v, &f) {
        Ok(bvh) => {
            let q: Vec<[f64; 3]> = input
                .queries
                .iter()
                .take(16)
                .map(|&(x, y, z)| [x as f64, y as f64, z as f64])
                .collect();
            for c in bvh.closest_points(&q).unwrap() {
                assert!(c.sqr_distance.is_finite() && finite(&c.point) && finite(&c.barycentric));
                assert!((c.face as usize) < f.len());
            }
            for &(o, d) in input.rays.iter().take(16) {
                let o = [o.0 as f64, o.1 as f64, o.2 as f64];
                let d = [d.0 as f64, d.1 as f64, d.2 as f64];
                match bvh.first_hit(o, d) {
                    Ok(Some(h)) => assert!(h.t.is_finite() && h.t >= 0.0 && finite(&h.barycentric)),
                    Ok(None) => {}
                    Err(_) => assert_eq!(d, [0.0; 3]),
                }
            }
        }
        Err(_) => assert!(f.is_empty()),
    }
});
