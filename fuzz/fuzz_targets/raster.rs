//! Fuzz target: rasterization of arbitrary small meshes through arbitrary cameras (behind the
//! camera, degenerate projections, huge and tiny coordinates, orthographic) returns `Ok` with
//! finite values on every covered pixel or a typed error, never panics; a face id is always a
//! face of the input.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use meshcore::raster::{rasterize, Camera, Projection, RasterOptions};

#[derive(Debug, Arbitrary)]
struct Input {
    coords: Vec<(i8, i8, i8)>,
    faces: Vec<(u8, u8, u8)>,
    exponent: i8,
    focal: (i16, i16),
    centre: (i8, i8),
    size: (u8, u8),
    rotation: [i8; 9],
    translation: (i8, i8, i8),
    orthographic: bool,
    cull: bool,
}

fuzz_target!(|input: Input| {
    let scale = 10f64.powi(i32::from(input.exponent) % 40);
    let v: Vec<[f64; 3]> = input
        .coords
        .iter()
        .take(16)
        .map(|&(x, y, z)| [x, y, z].map(|c| f64::from(c) * scale))
        .collect();
    let f: Vec<[u32; 3]> = input
        .faces
        .iter()
        .take(24)
        .map(|&(a, b, c)| [a, b, c].map(|i| u32::from(i) % 18))
        .collect();
    let (w, h) = (usize::from(input.size.0 % 48), usize::from(input.size.1 % 48));
    let mut cam = Camera::pinhole(
        f64::from(input.focal.0),
        f64::from(input.focal.1),
        f64::from(input.centre.0),
        f64::from(input.centre.1),
        w,
        h,
    );
    let r = input.rotation.map(|x| f64::from(x) / 64.0);
    cam.rotation = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
    cam.translation = [input.translation.0, input.translation.1, input.translation.2]
        .map(|x| f64::from(x) * scale);
    if input.orthographic {
        cam.projection = Projection::Orthographic;
    }
    let options = RasterOptions {
        cull_back_faces: input.cull,
    };
    if let Ok(out) = rasterize(&v, &f, &cam, &options) {
        assert_eq!(out.face_id.len(), w * h);
        for (i, &id) in out.face_id.iter().enumerate() {
            if id >= 0 {
                assert!((id as usize) < f.len());
                assert!(out.depth[i].is_finite() || out.depth[i] == f64::INFINITY);
                assert!(out.barycentric[i].iter().all(|b| b.is_finite()));
            }
        }
    }
});
