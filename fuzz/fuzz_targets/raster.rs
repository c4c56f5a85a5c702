//! Fuzz target: rasterization of arbitrary small meshes through arbitrary cameras (behind the
//! camera, degenerate projections, huge and tiny coordinates, orthographic) returns `Ok` with
//! finite values on every covered pixel or a typed error, never panics; a face id is always a
//! face of the input. The texture operators run on the same mesh with arbitrary UVs (huge,
//! tiny, NaN, out-of-range indices): unwrap, render and sample_uv return finite values or a
//! typed error.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use meshcore::raster::{
    rasterize, rasterize_into, render, sample_uv, unwrap, Camera, Image, Projection, Raster,
    RasterOptions, Shading, TexelMap, UnwrapOptions, Uvs,
};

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
    uvs: Vec<(i8, i8)>,
    uv_faces: Vec<(u8, u8, u8)>,
    uv_exponent: i8,
    atlas: (u8, u8),
    dilation: u8,
    tolerance: i8,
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
    let (w, h) = (
        usize::from(input.size.0 % 48),
        usize::from(input.size.1 % 48),
    );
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
    cam.translation = [
        input.translation.0,
        input.translation.1,
        input.translation.2,
    ]
    .map(|x| f64::from(x) * scale);
    if input.orthographic {
        cam.projection = Projection::Orthographic;
    }
    let options = RasterOptions {
        cull_back_faces: input.cull,
    };
    let Ok(out) = rasterize(&v, &f, &cam, &options) else {
        return;
    };
    assert_eq!(out.face_id.len(), w * h);
    for (i, &id) in out.face_id.iter().enumerate() {
        if id >= 0 {
            assert!((id as usize) < f.len());
            assert!(out.depth[i].is_finite() || out.depth[i] == f64::INFINITY);
            assert!(out.barycentric[i].iter().all(|b| b.is_finite()));
        }
    }
    // Into buffers of another size, then into the same (stale) ones: every pixel is rewritten.
    let mut reused = Raster {
        width: 3,
        height: 2,
        face_id: vec![7; 6],
        barycentric: vec![[9.0; 3]; 6],
        depth: vec![1.0; 6],
    };
    for _ in 0..2 {
        rasterize_into(&v, &f, &cam, &options, &mut reused).unwrap();
        assert!(reused == out);
        reused.face_id.iter_mut().for_each(|x| *x = 7);
        reused.depth.iter_mut().for_each(|x| *x = -1.0);
    }
    // Texture space on the same mesh.
    let uv_scale = 10f64.powi(i32::from(input.uv_exponent) % 320);
    let coords: Vec<[f64; 2]> = input
        .uvs
        .iter()
        .take(16)
        .map(|&(a, b)| {
            let c = [f64::from(a), f64::from(b)].map(|x| x / 64.0 * uv_scale);
            if a == i8::MIN {
                [f64::NAN, c[1]]
            } else {
                c
            }
        })
        .collect();
    let mut uv_faces: Vec<[u32; 3]> = input
        .uv_faces
        .iter()
        .map(|&(a, b, c)| [a, b, c].map(|i| u32::from(i) % 18))
        .collect();
    uv_faces.resize(f.len(), [0, 0, 0]);
    let uvs = Uvs {
        coords: &coords,
        faces: &uv_faces,
    };
    let (aw, ah) = (
        usize::from(input.atlas.0 % 40),
        usize::from(input.atlas.1 % 40),
    );
    let photo = Image {
        width: w,
        height: h,
        channels: 3,
        data: (0..w * h * 3).map(|i| (i % 7) as f32 / 7.0).collect(),
    };
    let finite = |img: &Image| img.data.iter().all(|x| x.is_finite());
    if let Ok(s) = sample_uv(&photo, &f, uvs, v.len()) {
        assert_eq!(s.len(), v.len() * 3);
        assert!(s.iter().all(|x| x.is_finite()));
    }
    if let Ok(img) = render(
        &v,
        &f,
        &cam,
        &out,
        Shading::Texture {
            uvs,
            texture: &photo,
        },
        &[],
    ) {
        assert!(finite(&img));
    }
    if let Ok(img) = render(&v, &f, &cam, &out, Shading::Flat, &[0.5]) {
        assert!(finite(&img));
    }
    let Ok(map) = TexelMap::new(uvs, aw, ah) else {
        return;
    };
    let opts = UnwrapOptions {
        depth_tolerance: 10f64.powi(i32::from(input.tolerance) % 8),
        min_cos: 0.0,
        dilation: usize::from(input.dilation % 4),
    };
    if let Ok(u) = unwrap(&v, &f, &map, &cam, &out, &photo, &opts) {
        assert_eq!(u.seen.len(), aw * ah);
        assert!(finite(&u.texture) && u.weight.iter().all(|x| x.is_finite()));
        assert!(u.texels_seen <= u.texels_on_faces);
    }
});
