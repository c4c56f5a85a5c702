//! Vertex splitting by fans: every vertex gets one copy per fan of its corners, where two
//! corners at a vertex are in the same fan when a chain of joined edges links their faces.
//!
//! Which shared edges join their two faces is the caller's choice (repair joins edges with
//! exactly two faces, minus the edges it cuts). An edge with more than two faces never joins.
//! The new vertices are numbered by (old vertex, smallest corner id of the fan), so the result
//! is deterministic and a mesh without anything to split keeps its numbering.

use super::edge_table::{corner_at, EdgeTable, Side};
use crate::buckets::Buckets;
use crate::union_find::UnionFind;

/// The result of a split: triangles over the new vertices and the new -> old vertex map.
pub(crate) struct Split {
    /// The triangles, same order and corner order as the input.
    pub(crate) tris: Vec<[u32; 3]>,
    /// `old_of_new[v]` is the vertex that new vertex `v` copies.
    pub(crate) old_of_new: Vec<u32>,
}

/// Splits every vertex of `tris` into its fans; `join(sides)` says whether an edge with exactly
/// two sides links its faces.
pub(crate) fn split_fans(tris: &[[u32; 3]], join: impl Fn(&[Side]) -> bool) -> Split {
    let table = EdgeTable::new(tris, |_| true);
    let mut uf = UnionFind::new(3 * tris.len());
    for e in table.iter() {
        if e.len() == 2 && join(e) {
            let (lo, hi) = (e[0].lo(), e[0].hi());
            let (t0, t1) = (&tris[e[0].face() as usize], &tris[e[1].face() as usize]);
            uf.union(corner_at(t0, e[0], lo), corner_at(t1, e[1], lo));
            uf.union(corner_at(t0, e[0], hi), corner_at(t1, e[1], hi));
        }
    }
    // One entry per fan, met at its smallest corner; numbered by (old vertex, smallest corner)
    // by grouping the fans by old vertex (stable, so corner order is kept within a vertex).
    let n_corners = 3 * tris.len();
    let mut id_of_root = vec![u32::MAX; n_corners];
    let mut fans: Vec<(u32, u32)> = Vec::new();
    let mut roots = vec![0u32; n_corners];
    for c in 0..n_corners {
        let r = uf.find(c as u32);
        roots[c] = r;
        if id_of_root[r as usize] == u32::MAX {
            id_of_root[r as usize] = 0;
            fans.push((tris[c / 3][c % 3], r));
        }
    }
    let n_old = fans.iter().map(|&(v, _)| v as usize + 1).max().unwrap_or(0);
    let by_old = Buckets::from_pairs(n_old, fans.iter().copied());
    let mut old_of_new = Vec::with_capacity(fans.len());
    for (v, roots_of_v) in by_old.iter().enumerate() {
        for &r in roots_of_v {
            id_of_root[r as usize] = old_of_new.len() as u32;
            old_of_new.push(v as u32);
        }
    }
    let new_tris = (0..tris.len())
        .map(|f| [0, 1, 2].map(|k| id_of_root[roots[3 * f + k] as usize]))
        .collect();
    Split {
        tris: new_tris,
        old_of_new,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bowtie_vertex_gets_two_copies() {
        let tris = [[0, 1, 2], [2, 4, 3]];
        let s = split_fans(&tris, |_| true);
        assert_eq!(s.old_of_new, vec![0, 1, 2, 2, 3, 4]);
        assert_eq!(s.tris, vec![[0, 1, 2], [3, 5, 4]]);
    }

    #[test]
    fn joined_quad_is_untouched_and_unjoined_quad_splits() {
        let tris = [[0, 1, 2], [2, 1, 3]];
        let s = split_fans(&tris, |_| true);
        assert_eq!(s.old_of_new, vec![0, 1, 2, 3]);
        assert_eq!(s.tris, tris.to_vec());
        let s = split_fans(&tris, |_| false);
        assert_eq!(s.old_of_new, vec![0, 1, 1, 2, 2, 3]);
        assert_eq!(s.tris, vec![[0, 1, 3], [4, 2, 5]]);
    }
}
