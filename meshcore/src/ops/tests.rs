//! Closed-form checks of the operators.

use super::*;
use std::f64::consts::PI;

fn tetra() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    (
        vec![
            [1.0, 1.0, 1.0],
            [1.0, -1.0, -1.0],
            [-1.0, 1.0, -1.0],
            [-1.0, -1.0, 1.0],
        ],
        vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
    )
}

/// Unit icosahedron subdivided `level` times (midpoints pushed to the sphere).
fn icosphere(level: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    crate::generate::icosphere(level as u32)
}

fn dense(m: &CsMat<f64>) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; m.cols()]; m.rows()];
    for (i, row) in m.outer_iterator().enumerate() {
        for (j, &x) in row.iter() {
            d[i][j] += x;
        }
    }
    d
}

#[test]
fn tetrahedron_cotan_matches_closed_form() {
    let (v, f) = tetra();
    let (l, r) = cotan_laplacian(&v, &f).unwrap();
    assert_eq!(r, CotanReport::default());
    let d = dense(&l);
    // Every angle is pi/3: L_ij = 1/2 (2 cot(pi/3)) = 1/sqrt(3), L_ii = -3/sqrt(3).
    for (i, row) in d.iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            let want = if i == j {
                -3f64.sqrt()
            } else {
                1.0 / 3f64.sqrt()
            };
            assert!((x - want).abs() < 1e-14, "{i} {j} {x}");
        }
    }
}

#[test]
fn uniform_laplacian_rows_sum_to_zero_and_match_degree() {
    let (v, f) = icosphere(1);
    let l = uniform_laplacian(v.len(), &f).unwrap();
    for (i, row) in l.outer_iterator().enumerate() {
        let s: f64 = row.iter().map(|(_, x)| x).sum();
        assert_eq!(s, 0.0);
        let deg = row.nnz() - 1;
        assert_eq!(row.get(i), Some(&-(deg as f64)));
        // Icosphere level 1: the 12 original vertices have degree 5, the rest 6.
        assert_eq!(deg, if i < 12 { 5 } else { 6 });
    }
}

#[test]
fn mean_neighbour_rows_are_stochastic() {
    let (v, f) = icosphere(1);
    let l = mean_neighbour_laplacian(v.len(), &f).unwrap();
    for (i, row) in l.outer_iterator().enumerate() {
        let s: f64 = row.iter().map(|(_, x)| x).sum();
        assert!(s.abs() < 1e-15);
        assert_eq!(row.get(i), Some(&-1.0));
    }
}

#[test]
fn obtuse_triangle_voronoi_mass() {
    // Area 1, obtuse at vertex 2.
    let v = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]];
    let m = mass::vertex_masses(&v, &[[0, 1, 2]], MassKind::Voronoi).unwrap();
    assert!(
        (m[0] - 0.25).abs() < 1e-15 && (m[1] - 0.25).abs() < 1e-15 && (m[2] - 0.5).abs() < 1e-15
    );
    let b = mass::vertex_masses(&v, &[[0, 1, 2]], MassKind::Barycentric).unwrap();
    for x in b {
        assert!((x - 1.0 / 3.0).abs() < 1e-15);
    }
}

#[test]
fn equilateral_voronoi_mass_is_a_third() {
    // Non-obtuse: circumcentric areas; equilateral gives A/3 each.
    let h = 3f64.sqrt() / 2.0;
    let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, h, 0.0]];
    let m = mass::vertex_masses(&v, &[[0, 1, 2]], MassKind::Voronoi).unwrap();
    for x in m {
        assert!((x - h / 6.0).abs() < 1e-15);
    }
}

#[test]
fn masses_sum_to_total_area() {
    let (v, f) = icosphere(2);
    let area: f64 = face_areas(&v, &f).unwrap().iter().sum();
    for kind in [MassKind::Barycentric, MassKind::Voronoi] {
        let m: f64 = mass::vertex_masses(&v, &f, kind).unwrap().iter().sum();
        assert!((m - area).abs() < 1e-12 * area);
    }
}

#[test]
fn icosahedron_mean_curvature_is_radial() {
    // On the (unit) icosahedron every vertex is equivalent: M^-1 L x = c x with one c.
    let (v, f) = icosphere(0);
    let hn = mean_curvature_normal(&v, &f).unwrap();
    let c0 = hn[0][0] / v[0][0];
    for (p, h) in v.iter().zip(&hn) {
        for d in 0..3 {
            assert!((h[d] - c0 * p[d]).abs() < 1e-12);
        }
    }
    // On every unit icosphere M^-1 L x = -2 x holds exactly along the radius (libigl gives
    // -2 to 1e-13 too): H n . x = 1.
    for level in 0..4 {
        let (v, f) = icosphere(level);
        let hn = mean_curvature_normal(&v, &f).unwrap();
        for (p, h) in v.iter().zip(&hn) {
            let dotp = h[0] * p[0] + h[1] * p[1] + h[2] * p[2];
            assert!((dotp - 1.0).abs() < 1e-12, "level {level}: {dotp}");
        }
    }
}

#[test]
fn gaussian_curvature_sums_to_4pi_on_sphere() {
    let (v, f) = icosphere(2);
    let k: f64 = gaussian_curvature(&v, &f).unwrap().iter().sum();
    assert!((k - 4.0 * PI).abs() < 1e-10);
}

#[test]
fn normals_of_sphere_point_outward() {
    let (v, f) = icosphere(2);
    for w in [
        NormalWeighting::Uniform,
        NormalWeighting::Area,
        NormalWeighting::Angle,
    ] {
        let n = vertex_normals(&v, &f, w).unwrap();
        for (p, q) in v.iter().zip(&n) {
            let c = p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
            assert!(c > 0.99, "{c}");
        }
    }
    let fnrm = face_normals(&v, &f).unwrap();
    for q in fnrm {
        assert!((q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - 1.0).abs() < 1e-14);
    }
}

#[test]
fn degenerate_faces_give_no_nan() {
    let v = [[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let f = [[0, 1, 2], [0, 0, 3], [0, 1, 3]];
    let (l, r) = cotan_laplacian(&v, &f).unwrap();
    assert_eq!(r.degenerate_faces, vec![0, 1]);
    assert!(l.data().iter().all(|x| x.is_finite()));
    let m = mass_matrix(&v, &f, MassKind::Voronoi).unwrap();
    assert!(m.data().iter().all(|x| x.is_finite()));
    for w in [
        NormalWeighting::Uniform,
        NormalWeighting::Area,
        NormalWeighting::Angle,
    ] {
        assert!(vertex_normals(&v, &f, w)
            .unwrap()
            .iter()
            .flatten()
            .all(|x| x.is_finite()));
    }
    assert!(gaussian_curvature(&v, &f)
        .unwrap()
        .iter()
        .all(|x| x.is_finite()));
    assert!(mean_curvature_normal(&v, &f)
        .unwrap()
        .iter()
        .flatten()
        .all(|x| x.is_finite()));
}

#[test]
fn errors_name_the_offender() {
    let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, f64::INFINITY, 0.0]];
    assert_eq!(
        cotan_laplacian(&v, &[[0, 1, 2]]).unwrap_err(),
        OpsError::Array(crate::arrays::ArrayError::Coordinate(
            crate::range::CoordinateError::NonFinite { vertex: 2 }
        ))
    );
    let v = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    assert_eq!(
        mass_matrix(&v, &[[0, 1, 2], [0, 1, 3]], MassKind::Voronoi).unwrap_err(),
        OpsError::Array(crate::arrays::ArrayError::IndexOutOfRange {
            face: 1,
            corner: 2,
            vertex: 3,
            n_vertices: 3
        })
    );
}

#[test]
fn loss_gradient_matches_central_differences() {
    let (v, f) = icosphere(1);
    // Perturb deterministically so the loss is not symmetric.
    let v: Vec<[f64; 3]> = v
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let s = 1.0 + 0.1 * ((i * 7919 % 13) as f64 / 13.0);
            [p[0] * s, p[1] * s, p[2] * s]
        })
        .collect();
    for loss in [
        LaplacianLoss::uniform(v.len(), &f).unwrap(),
        LaplacianLoss::cotangent(&v, &f).unwrap(),
    ] {
        let mut g = vec![[0.0; 3]; v.len()];
        let val = loss.value_and_grad(&v, &mut g).unwrap();
        assert!(val > 0.0);
        let h = 1e-6;
        for i in [0usize, 5, 17, 30] {
            for d in 0..3 {
                let mut vp = v.clone();
                vp[i][d] += h;
                let mut vm = v.clone();
                vm[i][d] -= h;
                let fd = (loss.value(&vp).unwrap() - loss.value(&vm).unwrap()) / (2.0 * h);
                assert!(
                    (fd - g[i][d]).abs() < 1e-7 * (1.0 + g[i][d].abs()),
                    "{fd} {}",
                    g[i][d]
                );
            }
        }
        // Batched evaluation is bit-identical to single evaluation.
        let batch: Vec<[f64; 3]> = [v.clone(), v.clone()].concat();
        let mut bg = vec![[0.0; 3]; batch.len()];
        let vals = loss.batch_value_and_grad(&batch, &mut bg).unwrap();
        assert_eq!(vals, vec![val, val]);
        assert_eq!(&bg[..v.len()], &g[..]);
    }
}

#[test]
fn loss_shape_errors() {
    let loss = LaplacianLoss::uniform(3, &[[0, 1, 2]]).unwrap();
    assert!(matches!(
        loss.value(&[[0.0f64; 3]; 2]),
        Err(OpsError::Shape { .. })
    ));
    assert!(matches!(
        loss.batch_value(&[[0.0f32; 3]; 4]),
        Err(OpsError::Shape { .. })
    ));
}

#[test]
fn implicit_smoothing_shrinks_sphere_and_keeps_centroid() {
    let (v, f) = icosphere(2);
    let (x, reps) = implicit_smooth(&v, &f, 0.01, CgOptions::default()).unwrap();
    assert!(reps.iter().all(|r| r.converged));
    // Residual check: (M - lambda L) x = M x0 holds to the CG tolerance.
    let (l, _) = cotan_laplacian(&v, &f).unwrap();
    let m = mass::vertex_masses(&v, &f, MassKind::Voronoi).unwrap();
    for d in 0..3 {
        let xd: Vec<f64> = x.iter().map(|p| p[d]).collect();
        let mut lx = vec![0.0; v.len()];
        cg::spmv(&l, &xd, &mut lx);
        let res: f64 = (0..v.len())
            .map(|i| (m[i] * xd[i] - 0.01 * lx[i] - m[i] * v[i][d]).powi(2))
            .sum::<f64>()
            .sqrt();
        let bn: f64 = (0..v.len())
            .map(|i| (m[i] * v[i][d]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(res <= 1e-9 * bn, "{res} {bn}");
    }
    let r: f64 = x
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
        .sum::<f64>()
        / x.len() as f64;
    assert!(r < 1.0 && r > 0.9);
    let e = explicit_smooth(&v, &f, SmoothKind::Cotan, 0.5, 3).unwrap();
    let r2: f64 = e
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
        .sum::<f64>()
        / e.len() as f64;
    assert!(r2 < 1.0 && r2 > 0.9);
}

#[test]
fn cg_rejects_non_spd_diagonal() {
    let a = CsMat::new((2, 2), vec![0, 1, 2], vec![0, 1], vec![1.0, -1.0]);
    let mut x = vec![0.0; 2];
    assert_eq!(
        conjugate_gradient(&a, &[1.0, 1.0], &mut x, CgOptions::default()).unwrap_err(),
        OpsError::NotPositiveDefinite {
            row: 1,
            value: -1.0
        }
    );
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let (v, f) = icosphere(4);
    let run = || {
        let (l, _) = cotan_laplacian(&v, &f).unwrap();
        let (li, _) = intrinsic_delaunay_cotan_laplacian(&v, &f).unwrap();
        let m = mass::vertex_masses(&v, &f, MassKind::Voronoi).unwrap();
        let n = vertex_normals(&v, &f, NormalWeighting::Angle).unwrap();
        let loss = LaplacianLoss::cotangent(&v, &f).unwrap();
        let mut g = vec![[0.0; 3]; v.len()];
        let val = loss.value_and_grad(&v, &mut g).unwrap();
        let (x, _) = implicit_smooth(&v, &f, 0.01, CgOptions::default()).unwrap();
        let bvh = crate::spatial::FaceBvh::new(&v, &f).unwrap();
        let q: Vec<[f64; 3]> = v
            .iter()
            .map(|p| [p[0] * 1.1, p[1] * 0.9, p[2] + 0.05])
            .collect();
        let c: Vec<(u32, f64)> = bvh
            .closest_points(&q)
            .unwrap()
            .iter()
            .map(|c| (c.face, c.sqr_distance))
            .collect();
        (l.data().to_vec(), li.data().to_vec(), m, n, val, g, x, c)
    };
    let pool = |k| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .build()
            .unwrap()
    };
    let one = pool(1).install(run);
    let three = pool(3).install(run);
    assert!(one == three);
}
