//! BVH queries against brute force.

use super::*;
use crate::generate::icosphere;
use crate::random::SplitMix64;

fn sqr(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|d| (a[d] - b[d]) * (a[d] - b[d])).sum()
}

#[test]
fn closest_matches_brute_force() {
    let (v, f) = icosphere(3);
    let bvh = FaceBvh::new(&v, &f).unwrap();
    let mut rng = SplitMix64::new(7);
    let queries: Vec<[f64; 3]> = (0..500).map(|_| rng.point(1.5)).collect();
    let got = bvh.closest_points(&queries).unwrap();
    for (q, c) in queries.iter().zip(&got) {
        let mut best = (f64::INFINITY, u32::MAX);
        for (fi, tri) in f.iter().enumerate() {
            let t = tri.map(|i| v[i as usize]);
            let (_, p) = closest_point_on_triangle(*q, &t);
            let d = sqr(*q, p);
            if d < best.0 {
                best = (d, fi as u32);
            }
        }
        assert_eq!(c.sqr_distance, best.0);
        assert_eq!(c.face, best.1);
        // The point is the barycentric combination of the face's corners.
        let t = f[c.face as usize].map(|i| v[i as usize]);
        for (d, &x) in c.point.iter().enumerate() {
            let p = c.barycentric[0] * t[0][d]
                + c.barycentric[1] * t[1][d]
                + c.barycentric[2] * t[2][d];
            assert!((p - x).abs() < 1e-14);
        }
        assert!((c.barycentric.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }
}

/// The hinted query with reusable scratch gives exactly the unhinted result (same face on
/// ties, same point, bit for bit) whatever the hint: on a noisy torus, and on a grid where
/// queries above its vertices and edges tie between several faces.
#[test]
fn hinted_closest_matches_unhinted() {
    let mut rng = SplitMix64::new(11);
    let (mut tv, tf) = crate::generate::torus(24, 12);
    for p in &mut tv {
        let d = rng.point(0.05);
        for k in 0..3 {
            p[k] += d[k];
        }
    }
    let (gv, gf) = crate::generate::grid(8, 8);
    let mut cases = vec![(tv, tf, 3.0, 0.0)];
    cases.push((gv, gf, 5.0, 4.0));
    let mut scratch = ClosestScratch::new();
    for (v, f, size, centre) in cases {
        let bvh = FaceBvh::new(&v, &f).unwrap();
        let n = f.len() as u32;
        let mut queries: Vec<[f64; 3]> = (0..2000)
            .map(|_| {
                let q = rng.point(size);
                [q[0] + centre, q[1] + centre, q[2]]
            })
            .collect();
        // Exact ties: above the grid's vertices and edge midpoints (and the torus' vertices).
        queries.extend(v.iter().map(|p| [p[0], p[1], p[2] + 0.5]));
        queries.extend(f.iter().map(|t| {
            let [a, b] = [v[t[0] as usize], v[t[1] as usize]];
            [
                0.5 * (a[0] + b[0]),
                0.5 * (a[1] + b[1]),
                0.5 * (a[2] + b[2]) - 0.25,
            ]
        }));
        let plain = bvh.closest_points(&queries).unwrap();
        for (i, (q, want)) in queries.iter().zip(&plain).enumerate() {
            assert_eq!(bvh.closest_point(*q).unwrap(), *want);
            let near = want.face;
            let hints = [
                None,
                Some(near),
                Some((near + 1) % n),
                Some((rng.uniform() * n as f64) as u32 % n),
                Some(n + 3),
            ];
            for hint in hints {
                let got = bvh.closest_point_from(*q, hint, &mut scratch).unwrap();
                assert_eq!(got.face, want.face, "query {i} {q:?}, hint {hint:?}");
                assert_eq!(got.point.map(f64::to_bits), want.point.map(f64::to_bits));
                assert_eq!(
                    got.barycentric.map(f64::to_bits),
                    want.barycentric.map(f64::to_bits)
                );
                assert_eq!(got.sqr_distance.to_bits(), want.sqr_distance.to_bits());
            }
        }
    }
    assert_eq!(
        FaceBvh::new(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]])
            .unwrap()
            .closest_point_from([f64::INFINITY, 0.0, 0.0], Some(0), &mut scratch)
            .unwrap_err(),
        SpatialError::NonFiniteQuery { query: 0 }
    );
}

#[test]
fn closest_point_regions() {
    let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    // interior
    let (b, q) = closest_point_on_triangle([0.25, 0.25, 3.0], &t);
    assert_eq!(q, [0.25, 0.25, 0.0]);
    assert_eq!(b, [0.5, 0.25, 0.25]);
    // edge bc: closest to (0.5, 0.5, 0)
    let (b, q) = closest_point_on_triangle([1.0, 1.0, 0.0], &t);
    assert_eq!(q, [0.5, 0.5, 0.0]);
    assert_eq!(b, [0.0, 0.5, 0.5]);
    // vertex a
    let (b, _) = closest_point_on_triangle([-1.0, -1.0, 0.0], &t);
    assert_eq!(b, [1.0, 0.0, 0.0]);
    // degenerate (collinear) triangle: closest point on its span, no NaN
    let d = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
    let (b, q) = closest_point_on_triangle([1.5, 1.0, 0.0], &d);
    assert!(b.iter().all(|x| x.is_finite()));
    assert!((q[0] - 1.5).abs() < 1e-15 && q[1] == 0.0);
    let z = [[1.0, 1.0, 1.0]; 3];
    let (b, q) = closest_point_on_triangle([0.0; 3], &z);
    assert_eq!(q, [1.0, 1.0, 1.0]);
    assert!(b.iter().all(|x| x.is_finite()));
}

#[test]
fn rays_match_brute_force() {
    let (v, f) = icosphere(3);
    let bvh = FaceBvh::new(&v, &f).unwrap();
    let mut rng = SplitMix64::new(11);
    let n = 300;
    let origins: Vec<[f64; 3]> = (0..n).map(|_| rng.point(3.0)).collect();
    // Aim at a point inside the sphere, so most rays hit; some aim away.
    let dirs: Vec<[f64; 3]> = origins
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let target = rng.point(0.5);
            let s = if i % 5 == 0 { -1.0 } else { 1.0 };
            [
                s * (target[0] - o[0]),
                s * (target[1] - o[1]),
                s * (target[2] - o[2]),
            ]
        })
        .collect();
    let hits = bvh.first_hits(&origins, &dirs).unwrap();
    let mut n_hit = 0;
    for ((o, d), h) in origins.iter().zip(&dirs).zip(&hits) {
        // Brute force with the same kernel through a one-face tree each.
        let mut best: Option<(f64, u32)> = None;
        for (fi, tri) in f.iter().enumerate() {
            let one = FaceBvh::new(&tri.map(|i| v[i as usize]), &[[0, 1, 2]]).unwrap();
            if let Some(hh) = one.first_hit(*o, *d).unwrap()
                && best.is_none_or(|b| hh.t < b.0)
            {
                best = Some((hh.t, fi as u32));
            }
        }
        match (h, best) {
            (Some(h), Some(b)) => {
                n_hit += 1;
                assert_eq!(h.t, b.0);
                assert_eq!(h.face, b.1);
            }
            (None, None) => {}
            other => panic!("mismatch {other:?}"),
        }
    }
    assert!(n_hit > 100);
}

#[test]
fn errors() {
    let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let bvh = FaceBvh::new(&v, &[[0, 1, 2]]).unwrap();
    assert_eq!(
        bvh.first_hit([0.0; 3], [0.0; 3]).unwrap_err(),
        SpatialError::ZeroDirection { query: 0 }
    );
    assert_eq!(
        bvh.first_hits(&[[0.0; 3]], &[]).unwrap_err(),
        SpatialError::Shape {
            origins: 1,
            directions: 0
        }
    );
    assert_eq!(
        FaceBvh::new(&[[f64::NAN; 3]], &[[0, 0, 0]]).unwrap_err(),
        SpatialError::Array(crate::arrays::ArrayError::Coordinate(
            crate::range::CoordinateError::NonFinite { vertex: 0 }
        ))
    );
}

/// A 2 x 2 grid of 8 faces with spacing `s`.
fn grid_at(s: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let (v, f) = crate::generate::grid(2, 2);
    (v.into_iter().map(|p| p.map(|c| c * s)).collect(), f)
}

#[test]
fn coordinates_past_the_range_are_refused_and_the_edge_of_the_range_works() {
    // Without the range check, 1e154 reaches the f32 boxes of obvhs and panics inside its build.
    for s in [1e154, 1e39, 1e31, f64::MAX / 4.0] {
        let (v, f) = grid_at(s);
        assert!(matches!(
            FaceBvh::new(&v, &f).unwrap_err(),
            SpatialError::Array(crate::arrays::ArrayError::Coordinate(
                crate::range::CoordinateError::OutOfRange { .. }
            ))
        ));
    }
    // Half the largest coordinate: the tree builds and answers exactly.
    let s = crate::range::MAX_COORDINATE / 2.0;
    let (v, f) = grid_at(s);
    let bvh = FaceBvh::new(&v, &f).unwrap();
    let hit = bvh.closest_point([0.25 * s, 0.75 * s, 0.5 * s]).unwrap();
    let want = [0.25 * s, 0.75 * s, 0.0];
    assert!((0..3).all(|d| (hit.point[d] - want[d]).abs() <= 1e-12 * s));
    assert!((hit.sqr_distance / (0.25 * s * s) - 1.0).abs() <= 1e-12);
}

#[test]
fn degenerate_meshes_do_not_panic() {
    // Coincident points, collinear faces, duplicate faces, repeated indices.
    let v = [
        [0.0; 3],
        [0.0; 3],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let f = [
        [0, 1, 2],
        [1, 2, 3],
        [0, 0, 0],
        [2, 3, 4],
        [2, 3, 4],
        [4, 4, 1],
    ];
    let bvh = FaceBvh::new(&v, &f).unwrap();
    for q in [[0.0; 3], [5.0, 5.0, 5.0], [1.0, 0.5, -1.0], [0.5, 0.0, 0.0]] {
        let c = bvh.closest_point(q).unwrap();
        assert!(c.sqr_distance.is_finite() && c.barycentric.iter().all(|x| x.is_finite()));
        let h = bvh.first_hit(q, [0.0, 0.0, 1.0]).unwrap();
        assert!(h.is_none_or(|h| h.t.is_finite()));
    }
    let same = [[1.0, 2.0, 3.0]; 3];
    let bvh = FaceBvh::new(&same, &[[0, 1, 2]; 4]).unwrap();
    assert_eq!(
        bvh.closest_point([1.0, 2.0, 4.0]).unwrap().sqr_distance,
        1.0
    );
}

#[test]
fn closest_points_on_triangles_near_the_f64_range_keep_their_precision() {
    // Four-length products overflow at 1e154 and underflow at 1e-154: the test is scaled.
    for scale in [1e154, 1e-154, 1e300, 1.0] {
        let t = [[0.0, 0.0, 0.0], [scale, 0.0, 0.0], [0.0, scale, 0.0]];
        let p = [0.1 * scale, 0.2 * scale, 0.5 * scale];
        let (b, q) = closest_point_on_triangle(p, &t);
        let want = [0.7, 0.1, 0.2];
        for k in 0..3 {
            assert!((b[k] - want[k]).abs() < 1e-12, "{scale}: {b:?}");
        }
        assert!((q[0] / scale - 0.1).abs() < 1e-12 && (q[1] / scale - 0.2).abs() < 1e-12);
        assert_eq!(q[2], 0.0);
    }
    // A query very near a vertex of a huge triangle.
    let t = [[0.0, 0.0, 0.0], [1e154, 0.0, 0.0], [0.0, 1e154, 0.0]];
    let (_, q) = closest_point_on_triangle([0.1, 0.1, 0.1], &t);
    assert!(
        (q[0] - 0.1).abs() < 1e-12 && (q[1] - 0.1).abs() < 1e-12,
        "{q:?}"
    );
}

#[test]
fn a_squared_distance_past_the_f64_range_is_an_error_not_infinity() {
    let (v, f) = icosphere(1);
    let bvh = FaceBvh::new(&v, &f).unwrap();
    // 1e200 away: the squared distance, 1e400, has no f64.
    let res = bvh.closest_points(&[[0.0, 0.0, 0.5], [1e200, 0.0, 0.0]]);
    assert_eq!(res, Err(SpatialError::DistanceOverflow { query: 1 }));
    let near = bvh.closest_points(&[[1e150, 0.0, 0.0]]).unwrap();
    assert!(near[0].sqr_distance.is_finite() && (near[0].face as usize) < f.len());
}
