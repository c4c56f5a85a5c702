//! Tests of the import module, one file per submodule: defect detection, strict import,
//! repair and OBJ; the inputs they share are here.

use super::*;

mod defects;
mod obj;
mod repair;
mod strict;

fn opts() -> ImportOptions {
    ImportOptions::default()
}

/// The dropped faces of a repair, with why.
fn drop_reasons(r: &RepairReport) -> Vec<(u32, DropReason)> {
    r.dropped_faces.iter().map(|d| (d.face, d.reason)).collect()
}

/// A regular-ish tetrahedron wound outward.
fn tetrahedron() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    (p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
}

fn signed_volume(p: &[[f64; 3]], f: &[[u32; 3]]) -> f64 {
    f.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0])
        })
        .sum::<f64>()
        / 6.0
}

/// A triangulated Moebius band with `cols` quads around and `rows` vertex rows across.
fn moebius(cols: usize, rows: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for i in 0..cols {
        let th = std::f64::consts::TAU * i as f64 / cols as f64;
        for j in 0..rows {
            let s = -1.0 + 2.0 * j as f64 / (rows - 1) as f64;
            let r = 1.0 + 0.5 * s * (th / 2.0).cos();
            p.push([r * th.cos(), r * th.sin(), 0.5 * s * (th / 2.0).sin()]);
        }
    }
    let id = |i: usize, j: usize| -> u32 {
        if i == cols {
            (rows - 1 - j) as u32 // the half twist: row j meets row rows-1-j
        } else {
            (i * rows + j) as u32
        }
    };
    let mut f = Vec::new();
    for i in 0..cols {
        for j in 0..rows - 1 {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (p, f)
}

/// Checks everything a repair promises about its output.
fn check_repaired(p: &[[f64; 3]], f: &[[i64; 3]], r: &Repaired) {
    r.mesh.validate().unwrap();
    assert!(r.report.after.is_clean(), "after: {}", r.report.after);
    let (op, of) = r.mesh.to_triangles();
    assert_eq!(op.len(), r.vertex_map.len());
    assert_eq!(of.len(), r.face_map.len());
    for (v, &src) in r.vertex_map.iter().enumerate() {
        assert_eq!(op[v].map(f64::to_bits), p[src as usize].map(f64::to_bits));
    }
    for (i, t) in of.iter().enumerate() {
        let input = f[r.face_map[i] as usize];
        for k in 0..3 {
            assert_eq!(
                i64::from(r.vertex_map[t[k] as usize]),
                input[r.corner_map[i][k] as usize]
            );
        }
    }
    assert!(r.face_map.windows(2).all(|w| w[0] < w[1]));
}

fn widen(f: &[[u32; 3]]) -> Vec<[i64; 3]> {
    f.iter().map(|t| t.map(i64::from)).collect()
}
