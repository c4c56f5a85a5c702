//! Property tests of `meshcore::ops` and `meshcore::spatial` on random meshes: Laplacian rows
//! sum to zero, symmetry, negative semi-definiteness, mass sums to the area, invariance under
//! rigid motions, the loss gradient against central finite differences, batched = single
//! evaluation, and BVH closest points against brute force.

use meshcore::ops::{self, CsMat, LaplacianLoss, MassKind};
use meshcore::spatial::{closest_point_on_triangle, FaceBvh};
use proptest::prelude::*;

/// An open grid `nx x ny` over the unit square with heights and in-plane jitter.
fn grid(nx: usize, ny: usize, heights: &[f64], jitter: &[f64]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut v = Vec::new();
    for i in 0..=nx {
        for j in 0..=ny {
            let k = i * (ny + 1) + j;
            let jx = 0.3 * jitter[(2 * k) % jitter.len()] / nx as f64;
            let jy = 0.3 * jitter[(2 * k + 1) % jitter.len()] / ny as f64;
            v.push([
                i as f64 / nx as f64 + jx,
                j as f64 / ny as f64 + jy,
                0.3 * heights[k % heights.len()],
            ]);
        }
    }
    let mut f = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let a = (i * (ny + 1) + j) as u32;
            let (b, c, d) = (a + ny as u32 + 1, a + 1, a + ny as u32 + 2);
            f.push([a, b, c]);
            f.push([c, b, d]);
        }
    }
    (v, f)
}

/// A closed octahedron with per-vertex radii.
fn octahedron(r: &[f64]) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let dirs = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let v = dirs
        .iter()
        .enumerate()
        .map(|(i, d)| d.map(|x| x * (0.5 + r[i % r.len()])))
        .collect();
    let f = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (v, f)
}

fn mesh_strategy() -> impl Strategy<Value = (Vec<[f64; 3]>, Vec<[u32; 3]>)> {
    prop_oneof![
        (
            1usize..6,
            1usize..6,
            prop::collection::vec(-1.0f64..1.0, 8..40),
            prop::collection::vec(-1.0f64..1.0, 8..40)
        )
            .prop_map(|(nx, ny, h, j)| grid(nx, ny, &h, &j)),
        prop::collection::vec(0.0f64..1.0, 6).prop_map(|r| octahedron(&r)),
    ]
}

/// Rotation from three angles, applied with a translation.
fn rigid(v: &[[f64; 3]], a: [f64; 3], t: [f64; 3]) -> Vec<[f64; 3]> {
    let (sx, cx) = a[0].sin_cos();
    let (sy, cy) = a[1].sin_cos();
    let (sz, cz) = a[2].sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    let mul = |m: [[f64; 3]; 3], p: [f64; 3]| {
        [0, 1, 2].map(|i| m[i][0] * p[0] + m[i][1] * p[1] + m[i][2] * p[2])
    };
    v.iter()
        .map(|&p| {
            let q = mul(rz, mul(ry, mul(rx, p)));
            [q[0] + t[0], q[1] + t[1], q[2] + t[2]]
        })
        .collect()
}

/// Whether every edge has exactly two faces.
fn is_closed(f: &[[u32; 3]]) -> bool {
    let mut count = std::collections::HashMap::new();
    for t in f {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    count.values().all(|&c| c == 2)
}

fn row_scale(l: &CsMat<f64>, i: usize) -> f64 {
    l.outer_view(i)
        .map(|r| r.iter().map(|(_, x)| x.abs()).fold(0.0, f64::max))
        .unwrap_or(0.0)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn laplacians_sum_to_zero_symmetric_nsd((v, f) in mesh_strategy(), x in prop::collection::vec(-1.0f64..1.0, 64)) {
        let (l, report) = ops::cotan_laplacian(&v, &f).unwrap();
        prop_assert!(report.degenerate_faces.is_empty());
        let u = ops::uniform_laplacian(v.len(), &f).unwrap();
        let intr = ops::intrinsic_delaunay_cotan_laplacian(&v, &f).unwrap().0;
        for m in [&l, &u, &intr] {
            for (i, row) in m.outer_iterator().enumerate() {
                let s: f64 = row.iter().map(|(_, x)| x).sum();
                prop_assert!(s.abs() <= 1e-12 * row_scale(m, i).max(1.0), "row {} sums to {}", i, s);
                for (j, &w) in row.iter() {
                    prop_assert_eq!(m.get(j, i).copied(), Some(w), "asymmetric at ({}, {})", i, j);
                }
            }
            // x^T L x <= 0 for random x.
            let xs: Vec<f64> = (0..v.len()).map(|i| x[i % x.len()]).collect();
            let mut q = 0.0;
            let mut scale = 0.0;
            for (i, row) in m.outer_iterator().enumerate() {
                for (j, &w) in row.iter() {
                    q += xs[i] * w * xs[j];
                    scale += (xs[i] * w * xs[j]).abs();
                }
            }
            prop_assert!(q <= 1e-12 * scale, "x^T L x = {}", q);
        }
        // Intrinsic Delaunay weights of interior edges are non-negative (a boundary edge has a
        // single opposite angle, which may be obtuse): checked on the closed meshes.
        let closed = is_closed(&f);
        for (&w, (i, j)) in intr.iter().filter(|_| closed) {
            prop_assert!(i == j || w >= -1e-12 * row_scale(&intr, i), "negative weight {} at ({}, {})", w, i, j);
        }
    }

    #[test]
    fn mass_sums_to_area((v, f) in mesh_strategy()) {
        let area: f64 = ops::face_areas(&v, &f).unwrap().iter().sum();
        for kind in [MassKind::Barycentric, MassKind::Voronoi] {
            let m: f64 = ops::mass::vertex_masses(&v, &f, kind).unwrap().iter().sum();
            prop_assert!((m - area).abs() <= 1e-12 * area, "{:?}: {} vs {}", kind, m, area);
        }
    }

    #[test]
    fn rigid_motion_invariance((v, f) in mesh_strategy(), a in prop::array::uniform3(-3.0f64..3.0), t in prop::array::uniform3(-10.0f64..10.0)) {
        let w = rigid(&v, a, t);
        let (l0, _) = ops::cotan_laplacian(&v, &f).unwrap();
        let (l1, _) = ops::cotan_laplacian(&w, &f).unwrap();
        for ((&x, (i, j)), (&y, _)) in l0.iter().zip(l1.iter()) {
            prop_assert!((x - y).abs() <= 1e-9 * row_scale(&l0, i).max(1.0), "({}, {}): {} vs {}", i, j, x, y);
        }
        for kind in [MassKind::Barycentric, MassKind::Voronoi] {
            let m0 = ops::mass::vertex_masses(&v, &f, kind).unwrap();
            let m1 = ops::mass::vertex_masses(&w, &f, kind).unwrap();
            for (x, y) in m0.iter().zip(&m1) {
                prop_assert!((x - y).abs() <= 1e-9 * x.abs().max(1e-3));
            }
        }
        let k0 = ops::gaussian_curvature(&v, &f).unwrap();
        let k1 = ops::gaussian_curvature(&w, &f).unwrap();
        for (x, y) in k0.iter().zip(&k1) {
            prop_assert!((x - y).abs() <= 1e-7);
        }
        let loss = LaplacianLoss::uniform(v.len(), &f).unwrap();
        let (a0, a1) = (loss.value(&v).unwrap(), loss.value(&w).unwrap());
        prop_assert!((a0 - a1).abs() <= 1e-9 * a0.max(1e-6));
    }

    #[test]
    fn loss_gradient_matches_finite_differences((v, f) in mesh_strategy(), cot in any::<bool>(), pick in 0usize..1000) {
        let loss = if cot { LaplacianLoss::cotangent(&v, &f).unwrap() } else { LaplacianLoss::uniform(v.len(), &f).unwrap() };
        let mut g = vec![[0.0; 3]; v.len()];
        let val = loss.value_and_grad(&v, &mut g).unwrap();
        prop_assert!(val.is_finite());
        let i = pick % v.len();
        let h = 1e-6;
        for d in 0..3 {
            let mut vp = v.clone();
            vp[i][d] += h;
            let mut vm = v.clone();
            vm[i][d] -= h;
            let fd = (loss.value(&vp).unwrap() - loss.value(&vm).unwrap()) / (2.0 * h);
            // The loss is quadratic: central differences are exact up to rounding.
            prop_assert!((fd - g[i][d]).abs() <= 1e-6 * (1.0 + g[i][d].abs()), "vertex {} dim {}: fd {} vs {}", i, d, fd, g[i][d]);
        }
        // Batched f64 evaluation equals single evaluation bit for bit; f32 is close.
        let batch = [v.clone(), v.clone(), v.clone()].concat();
        let mut bg = vec![[0.0; 3]; batch.len()];
        let vals = loss.batch_value_and_grad(&batch, &mut bg).unwrap();
        prop_assert_eq!(&vals, &vec![val; 3]);
        prop_assert_eq!(&bg[2 * v.len()..], &g[..]);
        let v32: Vec<[f32; 3]> = v.iter().map(|p| p.map(|x| x as f32)).collect();
        let mut g32 = vec![[0.0f32; 3]; v.len()];
        let val32 = loss.value_and_grad(&v32, &mut g32).unwrap();
        prop_assert!((val32 - val).abs() <= 1e-5 * val.max(1e-3));
    }

    #[test]
    fn closest_point_matches_brute_force((v, f) in mesh_strategy(), q in prop::collection::vec(prop::array::uniform3(-2.0f64..2.0), 1..20)) {
        let bvh = FaceBvh::new(&v, &f).unwrap();
        let got = bvh.closest_points(&q).unwrap();
        for (p, c) in q.iter().zip(&got) {
            let mut best = (f64::INFINITY, 0u32);
            for (fi, tri) in f.iter().enumerate() {
                let (_, x) = closest_point_on_triangle(*p, &tri.map(|k| v[k as usize]));
                let d: f64 = (0..3).map(|k| (x[k] - p[k]).powi(2)).sum();
                if d < best.0 {
                    best = (d, fi as u32);
                }
            }
            prop_assert_eq!(c.sqr_distance, best.0);
            prop_assert_eq!(c.face, best.1);
        }
    }
}
