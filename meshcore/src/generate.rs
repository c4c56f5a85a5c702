//! Meshes generated in code for tests, benchmarks and fuzzing: grids, icospheres, tori.
//!
//! Each generator returns plain arrays `(positions, faces)`, consistently oriented (outward for
//! closed surfaces), ready for [`Mesh::from_triangles`](crate::Mesh::from_triangles).
//!
//! ```
//! use meshcore::{generate, Mesh};
//! let (v, f) = generate::icosphere(2);
//! let m = Mesh::from_triangles(v, &f).unwrap();
//! assert_eq!((m.n_vertices(), m.n_faces()), (162, 320));
//! assert_eq!(m.euler_characteristic(), 2);
//! assert!(m.signed_volume() > 0.0);
//! ```

use std::collections::HashMap;

/// Positions and triangles.
pub type Triangles = (Vec<[f64; 3]>, Vec<[u32; 3]>);

/// A regular grid of `nx` x `ny` quads in the z = 0 plane over `[0, nx] x [0, ny]`, each quad cut
/// into two triangles, normals pointing to +z: `(nx + 1)(ny + 1)` vertices, `2 nx ny` faces.
pub fn grid(nx: usize, ny: usize) -> Triangles {
    let mut positions = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push([i as f64, j as f64, 0.0]);
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut faces = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (positions, faces)
}

/// A unit icosphere: an icosahedron subdivided `level` times, `20 * 4^level` faces.
pub fn icosphere(level: u32) -> Triangles {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<[f64; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let normalize = |p: [f64; 3]| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / l, p[1] / l, p[2] / l]
    };
    for p in positions.iter_mut() {
        *p = normalize(*p);
    }
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3 / 2);
        let mut mid = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>| {
            let key = (a.min(b), a.max(b));
            *midpoints.entry(key).or_insert_with(|| {
                let (pa, pb) = (positions[a as usize], positions[b as usize]);
                positions.push(normalize([pa[0] + pb[0], pa[1] + pb[1], pa[2] + pb[2]]));
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    (positions, faces)
}

/// A torus with `n` x `m` quads (major radius 2, minor radius 0.5), outward oriented:
/// `n m` vertices, `2 n m` faces, Euler characteristic 0. Needs `n, m >= 3`.
pub fn torus(n: usize, m: usize) -> Triangles {
    let (n, m) = (n.max(3), m.max(3));
    let mut positions = Vec::with_capacity(n * m);
    for i in 0..n {
        let u = i as f64 / n as f64 * std::f64::consts::TAU;
        for j in 0..m {
            let w = j as f64 / m as f64 * std::f64::consts::TAU;
            let r = 2.0 + 0.5 * w.cos();
            positions.push([r * u.cos(), r * u.sin(), 0.5 * w.sin()]);
        }
    }
    let id = |i: usize, j: usize| ((i % n) * m + (j % m)) as u32;
    let mut faces = Vec::with_capacity(2 * n * m);
    for i in 0..n {
        for j in 0..m {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (positions, faces)
}

/// Concatenates meshes into one multi-component mesh, offsetting each by `spacing` along x.
pub fn concat(parts: &[Triangles], spacing: f64) -> Triangles {
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for (k, (v, f)) in parts.iter().enumerate() {
        let base = positions.len() as u32;
        positions.extend(v.iter().map(|p| [p[0] + spacing * k as f64, p[1], p[2]]));
        faces.extend(f.iter().map(|t| t.map(|i| i + base)));
    }
    (positions, faces)
}
