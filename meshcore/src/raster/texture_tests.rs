use super::tests::looking_at_origin;
use super::*;
use crate::generate;
use crate::spatial::FaceBvh;

/// A bumpy 24 x 24 height field over [-1, 1]^2 with UVs its (x, y) mapped to [0, 1]^2, plus a
/// small square floating in front of its centre (an occluder with UVs in a corner chart).
/// Positions, faces, texture coordinates and UV faces.
type Scene = (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<[f64; 2]>, Vec<[u32; 3]>);

fn scene() -> Scene {
    let n = 24;
    let (grid, faces) = generate::grid(n, n);
    let mut v: Vec<[f64; 3]> = grid
        .iter()
        .map(|p| {
            let (x, y) = (p[0] / n as f64 * 2.0 - 1.0, p[1] / n as f64 * 2.0 - 1.0);
            [x, y, 0.15 * (2.0 * x).sin() * (1.5 * y).cos()]
        })
        .collect();
    // UVs cover [0.02, 0.78]^2; the occluder's chart sits at [0.82, 0.98]^2.
    let mut uv: Vec<[f64; 2]> = grid
        .iter()
        .map(|p| [0.02 + 0.76 * p[0] / n as f64, 0.02 + 0.76 * p[1] / n as f64])
        .collect();
    let mut f = faces.clone();
    let mut ft = faces;
    let base = v.len() as u32;
    let s = 0.2;
    v.extend([[-s, -s, 0.6], [s, -s, 0.6], [s, s, 0.6], [-s, s, 0.6]]);
    uv.extend([[0.82, 0.82], [0.98, 0.82], [0.98, 0.98], [0.82, 0.98]]);
    for t in [[0, 1, 2], [0, 2, 3]] {
        f.push(t.map(|k| base + k));
        ft.push(t.map(|k| base + k));
    }
    (v, f, uv, ft)
}

/// A smooth photo: channel 0 varies along x, channel 1 along y, channel 2 is constant.
fn photo(w: usize, h: usize) -> Image {
    let mut img = Image::new(w, h, 3);
    for r in 0..h {
        for c in 0..w {
            let (x, y) = (c as f64 + 0.5, r as f64 + 0.5);
            let p = img.pixel_mut(r, c);
            p[0] = (0.5 + 0.4 * (x / 23.0).sin()) as f32;
            p[1] = (0.5 + 0.4 * (y / 29.0).cos()) as f32;
            p[2] = 0.7;
        }
    }
    img
}

/// The [`scene`] rasterized by a camera at `eye` looking at the origin (`size` pixels square,
/// focal length `focal` in pixels).
struct View {
    v: Vec<[f64; 3]>,
    f: Vec<[u32; 3]>,
    uv: Vec<[f64; 2]>,
    ft: Vec<[u32; 3]>,
    cam: Camera,
    raster: Raster,
}

impl View {
    fn new(eye: [f64; 3], size: usize, focal: f64) -> Self {
        let (v, f, uv, ft) = scene();
        let cam = looking_at_origin(eye, size, focal);
        let raster = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
        View {
            v,
            f,
            uv,
            ft,
            cam,
            raster,
        }
    }

    fn uvs(&self) -> Uvs<'_> {
        Uvs {
            coords: &self.uv,
            faces: &self.ft,
        }
    }

    /// [`unwrap`] of `image` into `map` through the view's camera and raster.
    fn unwrap(&self, map: &TexelMap, image: &Image, options: &UnwrapOptions) -> Unwrapped {
        unwrap(
            &self.v,
            &self.f,
            map,
            &self.cam,
            &self.raster,
            image,
            options,
        )
        .unwrap()
    }
}

#[test]
fn unwrap_then_render_reproduces_the_photo_on_the_pixels_seen() {
    let view = View::new([0.6, -0.9, 2.2], 128, 110.0);
    let (v, f, uv, ft) = (&view.v, &view.f, &view.uv, &view.ft);
    let (cam, raster, uvs) = (&view.cam, &view.raster, view.uvs());
    let image = photo(128, 128);
    let map = TexelMap::new(uvs, 512, 512).unwrap();
    let u = view.unwrap(&map, &image, &UnwrapOptions::default());
    assert!(u.texels_seen > u.texels_on_faces / 3, "{}", u.texels_seen);
    let shown = render(
        v,
        f,
        cam,
        raster,
        Shading::Texture {
            uvs,
            texture: &u.texture,
        },
        &[],
    )
    .unwrap();
    // Pixels whose UV lands among seen texels only (the 3 x 3 around it).
    let corners: Vec<f64> = (0..f.len())
        .flat_map(|fi| (0..3).flat_map(move |k| [fi, k]))
        .collect::<Vec<usize>>()
        .chunks(2)
        .flat_map(|c| uv[ft[c[0]][c[1]] as usize])
        .collect();
    let pixel_uv = interpolate_corners(raster, f.len(), &corners, 2).unwrap();
    let (mut checked, mut worst, mut total) = (0, 0.0f32, 0.0f32);
    for i in 0..128 * 128 {
        if raster.face_id[i] < 0 {
            continue;
        }
        let (tc, tr) = (
            (pixel_uv[2 * i] * 512.0) as usize,
            ((1.0 - pixel_uv[2 * i + 1]) * 512.0) as usize,
        );
        let all_seen = (tr.saturating_sub(1)..=(tr + 1).min(511))
            .all(|r| (tc.saturating_sub(1)..=(tc + 1).min(511)).all(|c| u.seen[r * 512 + c]));
        if !all_seen {
            continue;
        }
        checked += 1;
        let (row, col) = (i / 128, i % 128);
        for k in 0..3 {
            let e = (shown.pixel(row, col)[k] - image.pixel(row, col)[k]).abs();
            worst = worst.max(e);
            total += e;
        }
    }
    assert!(checked > 128 * 128 / 4, "{checked}");
    // The photo changes by at most 0.4 / 23 per pixel and the atlas is finer than the image:
    // what remains is the bilinear interpolation of a smooth function.
    assert!(worst < 5e-3, "worst {worst}");
    assert!(total / ((3 * checked) as f32) < 5e-4);
}

#[test]
fn the_texels_seen_are_those_a_ray_from_the_camera_reaches_first() {
    let view = View::new([0.3, 0.5, 2.0], 96, 80.0);
    let (v, f, cam) = (&view.v, &view.f, &view.cam);
    let image = photo(96, 96);
    let map = TexelMap::new(view.uvs(), 128, 128).unwrap();
    let u = view.unwrap(&map, &image, &UnwrapOptions::default());
    let bvh = FaceBvh::new(v, f).unwrap();
    let r = &cam.rotation;
    let eye = [0, 1, 2].map(|j| {
        -(r[0][j] * cam.translation[0]
            + r[1][j] * cam.translation[1]
            + r[2][j] * cam.translation[2])
    });
    let (mut agree, mut differ, mut hidden) = (0, 0, 0);
    for i in 0..128 * 128 {
        let Ok(face) = usize::try_from(map.raster().face_id[i]) else {
            continue;
        };
        let b = map.raster().barycentric[i];
        let p = [0, 1, 2].map(|a| {
            (0..3)
                .map(|k| b[k] * v[f[face][k] as usize][a])
                .sum::<f64>()
        });
        let d = [0, 1, 2].map(|a| p[a] - eye[a]);
        // The ray reaches the point (t = 1) unless something is in front (a ray grazing the
        // rim may miss in floating point: it counts as reaching).
        let first = bvh
            .first_hit(eye, d)
            .unwrap()
            .is_none_or(|hit| hit.t > 1.0 - 1e-6);
        let [x, y] = cam.project(cam.to_camera(p));
        let in_view = (0.0..96.0).contains(&x) && (0.0..96.0).contains(&y);
        let first = first && in_view;
        hidden += usize::from(!first);

        if first == u.seen[i] {
            agree += 1;
        } else {
            differ += 1;
        }
    }
    // The occluder hides part of the field; disagreements (under 1 %) only where a texel's
    // pixel straddles the occluder's outline or the field's rim.
    assert!(hidden > 200, "{hidden}");
    assert!(differ * 100 < agree, "{differ} of {}", agree + differ);
    // The same with one thread.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| view.unwrap(&map, &image, &UnwrapOptions::default()));
    assert_eq!(one, u);
}

#[test]
fn dilation_fills_a_margin_around_the_charts_and_nothing_else() {
    let view = View::new([0.0, 0.0, 2.5], 64, 60.0);
    let image = Image::from_data(64, 64, 1, vec![1.0; 64 * 64]).unwrap();
    let map = TexelMap::new(view.uvs(), 100, 100).unwrap();
    let run = |passes: usize| {
        let o = UnwrapOptions {
            dilation: passes,
            ..UnwrapOptions::default()
        };
        view.unwrap(&map, &image, &o)
    };
    let seen = run(0).seen;
    // Chebyshev distance of every texel to the nearest texel seen, by brute force.
    let seen_at: Vec<(i64, i64)> = (0..100 * 100)
        .filter(|&i| seen[i])
        .map(|i| ((i / 100) as i64, (i % 100) as i64))
        .collect();
    assert!(seen_at.len() > 2000);
    let distance: Vec<i64> = (0..100 * 100)
        .map(|i| {
            let (r, c) = ((i / 100) as i64, (i % 100) as i64);
            seen_at
                .iter()
                .map(|&(a, b)| (a - r).abs().max((b - c).abs()))
                .min()
                .unwrap()
        })
        .collect();
    for passes in [0, 1, 3] {
        let u = run(passes);
        assert_eq!(u.seen, seen);
        for (i, (&x, &d)) in u.texture.data.iter().zip(&distance).enumerate() {
            // Filled exactly within `passes` texels of a seen one, with the photo's value.
            if d <= passes as i64 {
                assert!((x - 1.0).abs() < 1e-6, "{passes} {i} {x}");
            } else {
                assert_eq!(x, 0.0, "{passes} {i}");
            }
        }
    }
}

#[test]
fn dilation_gives_each_new_texel_the_mean_of_its_filled_neighbours() {
    // Widths on both sides of a 64-bit word, random values and masks; the reference recomputes
    // every texel from the previous pass's state.
    let mut rng = crate::random::SplitMix64::new(12345);
    let mut next = move || (rng.next_u64() >> 33) as u32;
    for (w, h, ch) in [(1, 1, 1), (7, 5, 2), (64, 3, 1), (65, 9, 3), (130, 4, 1)] {
        let data: Vec<f32> = (0..w * h * ch).map(|_| (next() % 1000) as f32).collect();
        let filled: Vec<bool> = (0..w * h).map(|_| next() % 9 == 0).collect();
        let image = Image::from_data(w, h, ch, data).unwrap();
        for passes in 0..4 {
            let (mut expect, mut had) = (image.clone(), filled.clone());
            for _ in 0..passes {
                let (before, was) = (expect.clone(), had.clone());
                for i in 0..w * h {
                    let (r, c) = ((i / w) as i64, (i % w) as i64);
                    if was[i] {
                        continue;
                    }
                    let mut sum = vec![0.0f32; ch];
                    let mut n = 0;
                    for (dr, dc) in (-1..=1).flat_map(|a| (-1..=1).map(move |b| (a, b))) {
                        let (rr, cc) = (r + dr, c + dc);
                        let inside = rr >= 0 && cc >= 0 && rr < h as i64 && cc < w as i64;
                        let j = (rr * w as i64 + cc) as usize;
                        if inside && was[j] {
                            n += 1;
                            let from = &before.data[j * ch..(j + 1) * ch];
                            sum.iter_mut().zip(from).for_each(|(s, &x)| *s += x);
                        }
                    }
                    if n > 0 {
                        let to = &mut expect.data[i * ch..(i + 1) * ch];
                        to.iter_mut()
                            .zip(&sum)
                            .for_each(|(t, &s)| *t = s / n as f32);
                        had[i] = true;
                    }
                }
            }
            let mut got = image.clone();
            super::texture::dilate(&mut got, &filled, passes);
            assert_eq!(got, expect, "{w} x {h} x {ch}, {passes} passes");
        }
    }
}

#[test]
fn every_pixel_inside_a_closed_meshs_silhouette_is_covered_once_by_front_faces() {
    let (v, f) = generate::icosphere(3);
    let cam = looking_at_origin([1.2, -0.7, 2.4], 64, 70.0);
    let all = rasterize(&v, &f, &cam, &RasterOptions::default()).unwrap();
    let cull = RasterOptions {
        cull_back_faces: true,
    };
    let mut front = vec![0u32; 64 * 64];
    let mut both = vec![0u32; 64 * 64];
    for t in &f {
        let one = rasterize(&v, &[*t], &cam, &RasterOptions::default()).unwrap();
        let culled = rasterize(&v, &[*t], &cam, &cull).unwrap();
        for i in 0..64 * 64 {
            both[i] += u32::from(one.face_id[i] >= 0);
            front[i] += u32::from(culled.face_id[i] >= 0);
        }
    }
    assert!(all.covered() > 1000);
    for i in 0..64 * 64 {
        let inside = all.face_id[i] >= 0;
        assert_eq!(front[i], u32::from(inside), "pixel {i}");
        assert_eq!(both[i], 2 * u32::from(inside), "pixel {i}");
    }
}

#[test]
fn sample_uv_reads_a_linear_map_exactly_and_averages_seam_corners() {
    let (w, h) = (40, 30);
    let mut map = Image::new(w, h, 2);
    let f_uv = |u: f64, v: f64| [u + 2.0 * v, 1.0 - u];
    for r in 0..h {
        for c in 0..w {
            let (u, v) = (
                (c as f64 + 0.5) / w as f64,
                1.0 - (r as f64 + 0.5) / h as f64,
            );
            let x = f_uv(u, v);
            map.pixel_mut(r, c)
                .copy_from_slice(&[x[0] as f32, x[1] as f32]);
        }
    }
    // Vertex 0 is on a seam: its corners have UVs 0 and 3.
    let faces = [[0, 1, 2], [0, 2, 3]];
    let coords = [[0.2, 0.3], [0.5, 0.3], [0.5, 0.6], [0.8, 0.7], [0.3, 0.9]];
    let uv_faces = [[0, 1, 2], [3, 2, 4]];
    let s = sample_uv(
        &map,
        &faces,
        Uvs {
            coords: &coords,
            faces: &uv_faces,
        },
        5,
    )
    .unwrap();
    let expect = |c: [f64; 2]| f_uv(c[0], c[1]);
    let seam = [0, 1].map(|k| (expect(coords[0])[k] + expect(coords[3])[k]) / 2.0);
    let want = [
        seam,
        expect(coords[1]),
        expect(coords[2]),
        expect(coords[4]),
        [0.0, 0.0],
    ];
    for (i, wv) in want.iter().enumerate() {
        for k in 0..2 {
            assert!((f64::from(s[2 * i + k]) - wv[k]).abs() < 1e-5, "{i} {k}");
        }
    }
    let bad = [[0, 1, 2], [0, 2, 9]];
    let e = sample_uv(
        &map,
        &faces,
        Uvs {
            coords: &coords,
            faces: &bad,
        },
        5,
    )
    .unwrap_err();
    assert_eq!(
        e,
        RasterError::UvIndex {
            face: 1,
            index: 9,
            n_coords: 5
        }
    );
    let nan = [[f64::NAN, 0.0]; 5];
    assert!(matches!(
        TexelMap::new(
            Uvs {
                coords: &nan,
                faces: &uv_faces
            },
            4,
            4
        ),
        Err(RasterError::UvNonFinite(_))
    ));
}

#[test]
fn render_paints_the_texture_through_the_uvs_and_the_background_elsewhere() {
    let view = View::new([0.0, 0.0, 3.0], 48, 50.0);
    let (v, f, cam, raster, uvs) = (&view.v, &view.f, &view.cam, &view.raster, view.uvs());
    // Left half of the atlas 0.25, right half 0.75: the field's left is dark, its right light.
    let mut tex = Image::new(64, 64, 1);
    for r in 0..64 {
        for c in 0..64 {
            tex.pixel_mut(r, c)[0] = if c < 32 { 0.25 } else { 0.75 };
        }
    }
    let img = render(
        v,
        f,
        cam,
        raster,
        Shading::Texture { uvs, texture: &tex },
        &[0.5],
    )
    .unwrap();
    for i in 0..48 * 48 {
        let x = img.data[i];
        if raster.face_id[i] < 0 {
            assert_eq!(x, 0.5);
        } else {
            assert!((0.25 - 1e-6..=0.75 + 1e-6).contains(&x), "{x}");
        }
    }
    assert!(img.data.contains(&0.25) && img.data.contains(&0.75));
    let wrong = render(v, f, cam, raster, Shading::Flat, &[0.0, 0.0]).unwrap_err();
    assert!(matches!(wrong, RasterError::Mismatch(_)));
}
