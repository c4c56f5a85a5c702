//! Undirected edges of a triangle list, found by sorting the face sides by their vertex pair.
//!
//! Side `k` of face `f` runs from `tri[k]` to `tri[(k + 1) % 3]`; its id is `3 f + k`. Sorting
//! the sides by (smaller vertex, larger vertex, side id) groups every undirected edge into one
//! contiguous run, in near-linear time and deterministically.

use crate::buckets::Buckets;

/// One face side: its undirected vertex pair packed as `min << 32 | max`, and its id `3 f + k`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) struct Side {
    /// `min << 32 | max` of the two vertices.
    pub(crate) key: u64,
    /// `3 * face + k`.
    pub(crate) id: u32,
}

impl Side {
    /// The face of this side.
    pub(crate) fn face(self) -> u32 {
        self.id / 3
    }
    /// The side's position `k` in its face.
    pub(crate) fn k(self) -> usize {
        (self.id % 3) as usize
    }
    /// The smaller vertex of the pair.
    pub(crate) fn lo(self) -> u32 {
        (self.key >> 32) as u32
    }
    /// The larger vertex of the pair.
    pub(crate) fn hi(self) -> u32 {
        self.key as u32
    }
}

/// All sides of the selected faces, grouped by undirected edge.
#[derive(Debug, Clone)]
pub(crate) struct EdgeTable {
    /// Sides sorted by (key, id).
    pub(crate) sides: Vec<Side>,
    /// `starts[e]..starts[e + 1]` are the sides of edge `e`; `starts.len() == n_edges + 1`.
    pub(crate) starts: Vec<u32>,
}

impl EdgeTable {
    /// Builds the table over the faces `f` of `tris` for which `active(f)` holds.
    ///
    /// The sides are bucketed by their smaller vertex (a counting sort, linear) and each small
    /// bucket is then sorted, which is much faster than one global sort.
    pub(crate) fn new(tris: &[[u32; 3]], active: impl Fn(usize) -> bool) -> Self {
        let n_v = tris
            .iter()
            .enumerate()
            .filter(|&(f, _)| active(f))
            .flat_map(|(_, t)| t.iter().copied())
            .max()
            .map_or(0, |v| v as usize + 1);
        let sides_by_lo = tris
            .iter()
            .enumerate()
            .filter(|&(f, _)| active(f))
            .flat_map(|(f, t)| {
                [0, 1, 2].map(|k| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                    let side = Side {
                        key: (u64::from(lo) << 32) | u64::from(hi),
                        id: (3 * f + k) as u32,
                    };
                    (lo, side)
                })
            });
        let mut by_lo = Buckets::from_pairs(n_v, sides_by_lo);
        // Ids were placed in increasing order, so a stable sort by key gives (key, id) order.
        for v in 0..n_v {
            let bucket = by_lo.get_mut(v);
            if bucket.len() > 1 {
                bucket.sort_by_key(|s| s.key);
            }
        }
        let (_, sides) = by_lo.into_parts();
        let mut starts = Vec::with_capacity(sides.len() / 2 + 2);
        for (i, s) in sides.iter().enumerate() {
            if i == 0 || sides[i - 1].key != s.key {
                starts.push(i as u32);
            }
        }
        starts.push(sides.len() as u32);
        EdgeTable { sides, starts }
    }

    /// The number of undirected edges.
    pub(crate) fn n_edges(&self) -> usize {
        self.starts.len() - 1
    }

    /// The sides of edge `e`.
    pub(crate) fn edge(&self, e: usize) -> &[Side] {
        &self.sides[self.starts[e] as usize..self.starts[e + 1] as usize]
    }

    /// Iterates over the edges' side runs.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &[Side]> + Clone + '_ {
        (0..self.n_edges()).map(move |e| self.edge(e))
    }
}

/// Whether side `s` of triangle `t` runs from the smaller to the larger vertex.
pub(crate) fn runs_forward(t: &[u32; 3], s: Side) -> bool {
    t[s.k()] < t[(s.k() + 1) % 3]
}

/// The corner id (`3 f + k`) of face `s.face()` at vertex `v`, one of the side's two ends.
pub(crate) fn corner_at(t: &[u32; 3], s: Side, v: u32) -> u32 {
    let k = s.k();
    let kk = if t[k] == v { k } else { (k + 1) % 3 };
    3 * s.face() + kk as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_triangles_share_one_edge() {
        let tris = [[0, 1, 2], [2, 1, 3]];
        let t = EdgeTable::new(&tris, |_| true);
        assert_eq!(t.n_edges(), 5);
        let shared: Vec<_> = t.iter().filter(|e| e.len() == 2).collect();
        assert_eq!(shared.len(), 1);
        let e = shared[0];
        assert_eq!((e[0].lo(), e[0].hi()), (1, 2));
        // Face 0 runs 1 -> 2 (forward), face 1 runs 2 -> 1 (backward).
        assert!(runs_forward(&tris[0], e[0]));
        assert!(!runs_forward(&tris[1], e[1]));
        assert_eq!(corner_at(&tris[1], e[1], 1), 4);
        assert_eq!(corner_at(&tris[0], e[0], 2), 2);
    }

    #[test]
    fn inactive_faces_are_skipped() {
        let tris = [[0, 1, 2], [2, 1, 3]];
        let t = EdgeTable::new(&tris, |f| f == 1);
        assert_eq!(t.n_edges(), 3);
        assert!(t.sides.iter().all(|s| s.face() == 1));
    }
}
