//! Helpers shared by the rig integration tests: a triangle-triangle intersection search.
#![allow(dead_code)]

use std::collections::{HashMap, HashSet};

type P = [f64; 3];

fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: P, b: P) -> P {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: P, b: P) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Whether two triangles overlap with positive depth on every separating-axis candidate (the
/// two normals and the nine edge-edge cross products): a strict intersection test.
pub fn triangles_intersect(t: [P; 3], u: [P; 3]) -> bool {
    let et = [sub(t[1], t[0]), sub(t[2], t[1]), sub(t[0], t[2])];
    let eu = [sub(u[1], u[0]), sub(u[2], u[1]), sub(u[0], u[2])];
    let mut axes = vec![cross(et[0], et[1]), cross(eu[0], eu[1])];
    for a in et {
        for b in eu {
            axes.push(cross(a, b));
        }
    }
    for ax in axes {
        let len = dot(ax, ax).sqrt();
        if len < 1e-20 {
            continue;
        }
        let ax = [ax[0] / len, ax[1] / len, ax[2] / len];
        let pt: Vec<f64> = t.iter().map(|p| dot(*p, ax)).collect();
        let pu: Vec<f64> = u.iter().map(|p| dot(*p, ax)).collect();
        let (t0, t1) = (
            pt.iter().cloned().fold(f64::MAX, f64::min),
            pt.iter().cloned().fold(f64::MIN, f64::max),
        );
        let (u0, u1) = (
            pu.iter().cloned().fold(f64::MAX, f64::min),
            pu.iter().cloned().fold(f64::MIN, f64::max),
        );
        if t1 <= u0 + 1e-12 || u1 <= t0 + 1e-12 {
            return false;
        }
    }
    true
}

/// Pairs of faces that intersect, among faces sharing no vertex, found through a uniform grid.
pub fn self_intersections(pos: &[P], faces: &[[u32; 3]]) -> Vec<(usize, usize)> {
    let cell = 0.004;
    let key = |x: f64| (x / cell).floor() as i64;
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (f, t) in faces.iter().enumerate() {
        let ps = t.map(|v| pos[v as usize]);
        let lo: Vec<i64> = (0..3)
            .map(|a| key(ps.iter().map(|p| p[a]).fold(f64::MAX, f64::min)))
            .collect();
        let hi: Vec<i64> = (0..3)
            .map(|a| key(ps.iter().map(|p| p[a]).fold(f64::MIN, f64::max)))
            .collect();
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    grid.entry((x, y, z)).or_default().push(f);
                }
            }
        }
    }
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    let mut keys: Vec<_> = grid.keys().copied().collect();
    keys.sort_unstable();
    for k in keys {
        let list = &grid[&k];
        for (i, &a) in list.iter().enumerate() {
            for &b in &list[i + 1..] {
                let (a, b) = (a.min(b), a.max(b));
                let (ta, tb) = (faces[a], faces[b]);
                if ta.iter().any(|v| tb.contains(v)) || !seen.insert((a, b)) {
                    continue;
                }
                if triangles_intersect(ta.map(|v| pos[v as usize]), tb.map(|v| pos[v as usize])) {
                    out.push((a, b));
                }
            }
        }
    }
    out
}
