use super::*;
use crate::generate;
use crate::spatial::FaceBvh;

/// A camera at `eye` looking at the origin (OpenCV axes: y down in the image).
pub(super) fn looking_at_origin(eye: [f64; 3], size: usize, f: f64) -> Camera {
    let norm = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|x| x / l)
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let z = norm(eye.map(|x| -x));
    let x = norm(cross(z, [0.0, -1.0, 0.0]));
    let y = cross(z, x);
    let r = [x, y, z];
    let t = [0, 1, 2].map(|i| -(r[i][0] * eye[0] + r[i][1] * eye[1] + r[i][2] * eye[2]));
    let mut c = Camera::pinhole(f, f, size as f64 / 2.0, size as f64 / 2.0, size, size);
    c.rotation = r;
    c.translation = t;
    c
}

/// The ray through the centre of pixel `(row, col)`, in world coordinates.
fn pixel_ray(c: &Camera, row: usize, col: usize) -> ([f64; 3], [f64; 3]) {
    let d = [
        (col as f64 + 0.5 - c.cx) / c.fx,
        (row as f64 + 0.5 - c.cy) / c.fy,
        1.0,
    ];
    let r = &c.rotation;
    let world = |v: [f64; 3]| [0, 1, 2].map(|j| r[0][j] * v[0] + r[1][j] * v[1] + r[2][j] * v[2]);
    let o = world(c.translation).map(|x| -x);
    (o, world(d))
}

#[test]
fn faces_and_barycentrics_equal_ray_casting_through_pixel_centres() {
    let (v, f) = generate::icosphere(2);
    let cam = looking_at_origin([0.3, -0.4, 3.0], 96, 120.0);
    let r = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    let bvh = FaceBvh::new(&v, &f).unwrap();
    let (mut same, mut ties) = (0, 0);
    for row in 0..cam.height {
        for col in 0..cam.width {
            let (o, d) = pixel_ray(&cam, row, col);
            let hit = bvh.first_hit(o, d).unwrap();
            let px = r.pixel(row, col);
            match (hit, px.face) {
                (None, None) => same += 1,
                (Some(h), Some(face)) if h.face == face => {
                    for k in 0..3 {
                        assert!(
                            (h.barycentric[k] - px.barycentric[k]).abs() < 1e-9,
                            "{row} {col}"
                        );
                    }
                    same += 1;
                }
                // A pixel centre on an edge (or within the 1/256-pixel snapping of one).
                _ => ties += 1,
            }
        }
    }
    assert!(ties * 100 < cam.width * cam.height, "{ties} ties");
    assert!(same > 0 && r.covered() > 1000);
}

#[test]
fn a_plane_covering_the_image_covers_every_pixel_exactly_once() {
    // A 6 x 6 grid in the plane z = 2, larger than the view.
    let (mut v, f) = generate::grid(6, 6);
    for p in &mut v {
        *p = [(p[0] - 3.0) * 0.7, (p[1] - 3.0) * 0.7, 2.0];
    }
    let cam = Camera::pinhole(40.0, 40.0, 32.0, 32.0, 64, 64);
    let mut count = vec![0u32; 64 * 64];
    for (i, t) in f.iter().enumerate() {
        let r = rasterize(&v, &[*t], &cam, &RasterOptions::default()).unwrap();
        for (c, &id) in count.iter_mut().zip(&r.face_id) {
            if id >= 0 {
                *c += 1;
                assert_eq!(id, 0, "face {i}");
            }
        }
    }
    assert!(
        count.iter().all(|&c| c == 1),
        "{:?}",
        count.iter().filter(|&&c| c != 1).count()
    );
    let all = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    assert_eq!(all.covered(), 64 * 64);
    assert!(all.depth.iter().all(|&z| (z - 2.0).abs() < 1e-12));
}

#[test]
fn the_near_plane_clips_and_culling_drops_back_faces() {
    // A triangle from behind the camera to in front of it: the part in front is drawn, with
    // barycentrics still those of the original face (checked by ray casting).
    let v = [[-1.0, -1.0, -1.0], [1.0, -1.0, 3.0], [0.0, 1.5, 3.0]];
    let f = [[0u32, 1, 2]];
    let cam = Camera::pinhole(30.0, 30.0, 16.0, 16.0, 32, 32);
    let r = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    assert!(r.covered() > 0);
    let bvh = FaceBvh::new(&v, &f).unwrap();
    for row in 0..32 {
        for col in 0..32 {
            let px = r.pixel(row, col);
            if let (Some(_), Some(h)) = (
                px.face,
                bvh.first_hit(pixel_ray(&cam, row, col).0, pixel_ray(&cam, row, col).1)
                    .unwrap(),
            ) {
                for k in 0..3 {
                    assert!((h.barycentric[k] - px.barycentric[k]).abs() < 1e-9);
                }
                assert!((px.depth - (h.t)).abs() < 1e-9 * px.depth.max(1.0));
            }
        }
    }
    // The same face seen from behind disappears with culling; its reverse stays.
    let culled = RasterOptions {
        cull_back_faces: true,
    };
    let back = rasterize(&v, &f, &cam, &culled).unwrap().covered();
    let front = rasterize(&v, &[[0, 2, 1]], &cam, &culled)
        .unwrap()
        .covered();
    assert_eq!(back.min(front), 0);
    assert_eq!(back.max(front), r.covered());
}

#[test]
fn the_result_does_not_depend_on_the_thread_count_and_bad_input_is_an_error() {
    let (v, f) = generate::icosphere(3);
    let cam = looking_at_origin([2.0, 1.0, 2.0], 128, 150.0);
    let many = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap());
    assert_eq!(many, one);
    let mut bad = v.clone();
    bad[3][1] = f64::NAN;
    assert_eq!(
        rasterize(&bad, &f, &cam, &RasterOptions::default()),
        Err(RasterError::Array(crate::arrays::ArrayError::Coordinate(
            crate::range::CoordinateError::NonFinite { vertex: 3 }
        )))
    );
    assert!(matches!(
        rasterize(&v, &[[0, 1, 99999]], &cam, &RasterOptions::default()),
        Err(RasterError::Array(
            crate::arrays::ArrayError::IndexOutOfRange { face: 0, .. }
        ))
    ));
    let mut c = cam.clone();
    c.width = 0;
    assert!(rasterize(&v, &f, &c, &RasterOptions::default()).is_err());
    // 32768 x 32768 would allocate 40 GiB of buffers: refused before allocating.
    (c.width, c.height) = (32768, 32768);
    let e = rasterize(&v, &f, &c, &RasterOptions::default()).unwrap_err();
    assert!(e.to_string().contains("exceeds"), "{e}");
    // Huge coordinates are clipped at the guard band: finite results, never a panic; past
    // the supported range they are refused.
    for scale in [1e30, 1e300] {
        let far = [[scale, 0.0, 1.0], [0.0, scale, 1.0], [0.0, 0.0, 1.0]];
        let r = match rasterize(&far, &[[0, 1, 2]], &cam, &RasterOptions::default()) {
            Err(RasterError::Array(crate::arrays::ArrayError::Coordinate(_)))
                if scale > crate::range::MAX_COORDINATE =>
            {
                continue
            }
            r => r.unwrap(),
        };
        for (i, &id) in r.face_id.iter().enumerate() {
            if id >= 0 {
                assert!(r.depth[i].is_finite() && r.barycentric[i].iter().all(|x| x.is_finite()));
            }
        }
    }
}

#[test]
fn interpolated_positions_are_the_points_the_pixel_rays_hit() {
    let (v, f) = generate::icosphere(2);
    let cam = looking_at_origin([0.0, 0.5, 3.0], 64, 80.0);
    let r = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    let p = interpolate_vertices(&r, &f, &flat, 3).unwrap();
    // Per-corner values equal to the vertices' give the same result.
    let corners: Vec<f64> = f
        .iter()
        .flat_map(|t| t.iter().flat_map(|&i| v[i as usize]))
        .collect();
    let q = interpolate_corners(&r, f.len(), &corners, 3).unwrap();
    for row in 0..64 {
        for col in 0..64 {
            let i = row * 64 + col;
            if r.face_id[i] < 0 {
                continue;
            }
            let (o, d) = pixel_ray(&cam, row, col);
            let c = cam.to_camera([p[3 * i], p[3 * i + 1], p[3 * i + 2]]);
            // On the ray: the camera-space point is depth times the pixel direction.
            let dir = cam.to_camera([o[0] + d[0], o[1] + d[1], o[2] + d[2]]);
            for a in 0..3 {
                assert!((c[a] - dir[a] * r.depth[i]).abs() < 1e-9, "{row} {col}");
                assert!((p[3 * i + a] - q[3 * i + a]).abs() < 1e-12);
            }
        }
    }
    assert!(interpolate_vertices(&r, &f, &flat[..30], 3).is_err());
}

#[test]
fn huge_orthographic_coordinates_are_clipped_exactly_to_the_guard_band() {
    // Coordinates near the top of the supported range (2^100) put the face's corners about
    // 1e33 pixels off screen: each intersection with the guard band must land on the band
    // (else the integer edge functions overflow) and stay a combination of the face's corners.
    let s = 1e28;
    let v: Vec<[f64; 3]> = [(55, -1, 95), (95, -21, -21), (-21, -21, -21), (18, -21, -1)]
        .iter()
        .map(|&(x, y, z)| [x as f64 * s, y as f64 * s, z as f64 * s])
        .collect();
    let f = [[3u32, 1, 0]];
    let mut cam = Camera::pinhole(-30153.0, -1.0, -1.0, 11.0, 170, 170);
    let r = [-86, -86, -86, -86, -86, -1, -21, -1, -1].map(|x| x as f64 / 64.0);
    cam.rotation = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
    cam.translation = [-s, -s, 55.0 * s];
    cam.projection = Projection::Orthographic;
    let r = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    // The face on screen (orthographic: affine in camera space), its corners near 1e38
    // pixels. The image lies deep inside it, so the face clipped to the guard band is the band
    // square itself and covers every pixel; its clipped corners combine the face's corners
    // with the weights of points within 2^21 pixels of the image, which agree with the
    // barycentric coordinates of any pixel centre to far below f64 precision at this scale.
    let c = f[0].map(|i| cam.to_camera(v[i as usize]));
    let screen = c.map(|p| [cam.fx * p[0] + cam.cx, cam.fy * p[1] + cam.cy]);
    let cross = |a: [f64; 2], b: [f64; 2], p: [f64; 2]| {
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    };
    let area = cross(screen[0], screen[1], screen[2]);
    let centre = [85.0, 85.0];
    let expected =
        [0, 1, 2].map(|k| cross(screen[(k + 1) % 3], screen[(k + 2) % 3], centre) / area);
    let depth = (0..3).map(|k| expected[k] * c[k][2]).sum::<f64>();
    for corner in [[0.0, 0.0], [170.0, 0.0], [0.0, 170.0], [170.0, 170.0]] {
        let inside = (0..3).map(|k| cross(screen[(k + 1) % 3], screen[(k + 2) % 3], corner) / area);
        assert!(
            inside.into_iter().all(|w| w > 0.0),
            "the image corner {corner:?} is inside"
        );
    }
    for (i, &id) in r.face_id.iter().enumerate() {
        assert_eq!(id, 0, "pixel {i}");
        let b = r.barycentric[i];
        assert!(
            b.iter().zip(expected).all(|(x, e)| (x - e).abs() < 1e-9),
            "pixel {i}: {b:?}, expected {expected:?}"
        );
        assert!(
            (r.depth[i] - depth).abs() <= 1e-9 * depth.abs(),
            "pixel {i}: {}",
            r.depth[i]
        );
    }
}

#[test]
fn buffers_built_by_hand_that_do_not_fit_are_errors_not_panics() {
    let (v, f) = generate::icosphere(1);
    let cam = looking_at_origin([0.0, 0.0, 3.0], 16, 20.0);
    let good = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    let uv = vec![[0.5, 0.5]; 3];
    let ft = vec![[0u32, 1, 2]; f.len()];
    let uvs = Uvs {
        coords: &uv,
        faces: &ft,
    };
    let map = TexelMap::new(uvs, 8, 8).unwrap();
    let image = Image::from_data(16, 16, 1, vec![0.5; 256]).unwrap();
    let o = UnwrapOptions::default();
    let mut short = good.clone();
    short.barycentric.pop();
    let mut foreign = good.clone();
    let covered = foreign.face_id.iter().position(|&x| x >= 0).unwrap();
    foreign.face_id[covered] = f.len() as i32;
    let empty = Image {
        channels: 0,
        data: Vec::new(),
        ..image.clone()
    };
    for bad in [&short, &foreign] {
        assert!(interpolate_vertices(bad, &f, &vec![0.0; v.len()], 1).is_err());
        assert!(render(&v, &f, &cam, bad, Shading::Flat, &[]).is_err());
        assert!(unwrap(&v, &f, &map, &cam, bad, &image, &o).is_err());
    }
    let tex = Shading::Texture {
        uvs,
        texture: &empty,
    };
    assert!(render(&v, &f, &cam, &good, tex, &[]).is_err());
    assert!(unwrap(&v, &f, &map, &cam, &good, &empty, &o).is_err());
    assert!(sample_uv(&empty, &f, uvs, v.len()).is_err());
    let huge = interpolate_corners(&good, f.len(), &[], usize::MAX / 2);
    assert!(matches!(huge, Err(RasterError::Mismatch(_))));
    // The same calls on consistent buffers succeed.
    assert!(unwrap(&v, &f, &map, &cam, &good, &image, &o).is_ok());
}

#[test]
fn rasterizing_into_stale_buffers_of_any_size_rewrites_every_pixel() {
    let (v, f) = generate::icosphere(2);
    let mut reused = Raster::default();
    for (size, eye) in [
        (40, [0.0, 0.0, 3.0]),
        (40, [2.0, 0.5, 2.0]),
        (33, [0.0, 1.0, 2.5]),
    ] {
        let cam = looking_at_origin(eye, size, 30.0);
        let fresh = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
        assert!(fresh.covered() > 100);
        reused.face_id.iter_mut().for_each(|x| *x = 3);
        reused.barycentric.iter_mut().for_each(|b| *b = [0.5; 3]);
        reused.depth.iter_mut().for_each(|d| *d = 1.0);
        rasterize_into(&v, &f, &cam, &RasterOptions::default(), &mut reused).unwrap();
        assert_eq!(reused, fresh);
    }
    // An error leaves the buffers as they were.
    let before = reused.clone();
    let bad = Camera::pinhole(0.0, 1.0, 0.0, 0.0, 8, 8);
    assert!(rasterize_into(&v, &f, &bad, &RasterOptions::default(), &mut reused).is_err());
    assert_eq!(reused, before);
}

#[test]
fn row_spans_equal_testing_every_column() {
    let mut rng = crate::random::SplitMix64::new(0x9e3779b97f4a7c15);
    let mut next = move || rng.next_u64();
    for case in 0..200_000 {
        let len = (next() % [4, 40, 3000][case % 3]) as i64;
        // Steps from tiny to the largest the guard band allows; values near the crossing.
        let step = |r: u64| {
            let mag = 1i64 << (r % 38);
            let s = (r >> 8) as i64 % mag;
            if r & 1 << 7 == 0 {
                s
            } else {
                -s
            }
        };
        let steps = [step(next()), step(next()), step(next())];
        let e = steps.map(|s| {
            let d = (next() % (len as u64 + 3)) as i64 - 1;
            -s * d + (next() % 513) as i64 - 256 + if next() % 50 == 0 { 1 << 40 } else { 0 }
        });
        let inv = steps.map(|s| 1.0 / s as f64);
        let (lo, hi) = band::span(&e, &steps, &inv, len);
        let inside: Vec<i64> = (0..=len)
            .filter(|&d| (0..3).all(|k| e[k] + steps[k] * d < 0))
            .collect();
        match (inside.first(), inside.last()) {
            (Some(&a), Some(&b)) => {
                assert_eq!((lo, hi), (a, b), "{e:?} {steps:?} {len}");
                assert_eq!(inside.len() as i64, b - a + 1);
            }
            _ => assert!(lo > hi, "{e:?} {steps:?} {len}: {lo} {hi}"),
        }
    }
}
