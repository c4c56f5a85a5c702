//! Orientation of the assembled head surface: every connected piece of faces made consistent,
//! then turned to face outward.

use super::build::Mesh;
use super::surface::V3;
use std::collections::HashMap;

/// Flood-fills a consistent orientation over each connected piece of alive faces, then flips
/// pieces whose normals point towards `origin` on average.
pub(super) fn orient(m: &mut Mesh, origin: &V3) {
    let nf = m.faces.len();
    let mut edge_faces: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for f in 0..nf {
        if !m.alive[f] {
            continue;
        }
        let t = m.faces[f];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edge_faces.entry((a.min(b), a.max(b))).or_default().push(f);
        }
    }
    let mut done = vec![false; nf];
    for seed in 0..nf {
        if done[seed] || !m.alive[seed] {
            continue;
        }
        let mut piece = vec![seed];
        done[seed] = true;
        let mut stack = vec![seed];
        while let Some(f) = stack.pop() {
            let t = m.faces[f];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                for &g in &edge_faces[&(a.min(b), a.max(b))] {
                    if g == f || done[g] {
                        continue;
                    }
                    let u = m.faces[g];
                    let same_dir = (0..3).any(|i| u[i] == a && u[(i + 1) % 3] == b);
                    if same_dir {
                        m.faces[g] = [u[0], u[2], u[1]];
                    }
                    done[g] = true;
                    piece.push(g);
                    stack.push(g);
                }
            }
        }
        let mut score = 0.0;
        for &f in &piece {
            let t = m.faces[f];
            let (p0, p1, p2) = (
                m.pos[t[0] as usize],
                m.pos[t[1] as usize],
                m.pos[t[2] as usize],
            );
            let n = (p1 - p0).cross(&(p2 - p0));
            score += n.dot(&((p0 + p1 + p2) / 3.0 - origin));
        }
        if score < 0.0 {
            for &f in &piece {
                let u = m.faces[f];
                m.faces[f] = [u[0], u[2], u[1]];
            }
        }
    }
}
