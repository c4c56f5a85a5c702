//! A disjoint-set forest (union by size, path halving) over `u32` elements, iterative so that
//! no input can overflow the stack.
//!
//! The representative of a set depends only on the sequence of unions: when two sets of
//! different sizes merge, the larger one's representative stays; on a tie, the first
//! argument's. So `find(x) == x` picks one element per set, the same on every run.
//!
//! ```
//! use meshcore::union_find::UnionFind;
//! let mut uf = UnionFind::new(4);
//! assert!(uf.union(0, 1));
//! assert!(uf.union(2, 1));
//! assert!(!uf.union(0, 2)); // already one set
//! assert_eq!(uf.find(2), uf.find(0));
//! let roots = (0..4).filter(|&x| uf.find(x) == x).count();
//! assert_eq!(roots, 2); // {0, 1, 2} and {3}
//! ```

/// Disjoint sets over `0..n`.
#[derive(Debug, Clone)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    /// `n` singleton sets, `{0}` to `{n - 1}` (`n` at most `u32::MAX`).
    ///
    /// ```
    /// let mut uf = meshcore::union_find::UnionFind::new(3);
    /// assert_eq!((0..3).map(|x| uf.find(x)).collect::<Vec<_>>(), [0, 1, 2]);
    /// ```
    pub fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    /// The representative of `x`'s set (it halves the path from `x` on the way). Panics when
    /// `x` is not below the `n` of [`UnionFind::new`].
    ///
    /// ```
    /// let mut uf = meshcore::union_find::UnionFind::new(3);
    /// uf.union(1, 2);
    /// assert_eq!(uf.find(2), 1);
    /// ```
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grand = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grand;
            x = grand;
        }
        x
    }

    /// Merges the sets of `a` and `b`; returns whether they were different. The larger set's
    /// representative (on equal sizes, `a`'s) becomes the merged set's.
    ///
    /// ```
    /// let mut uf = meshcore::union_find::UnionFind::new(3);
    /// assert!(uf.union(0, 1));
    /// assert!(uf.union(2, 0)); // {2} joins the larger {0, 1}: its representative stays
    /// assert_eq!(uf.find(2), 0);
    /// assert!(!uf.union(1, 2));
    /// ```
    pub fn union(&mut self, a: u32, b: u32) -> bool {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return false;
        }
        if self.size[ra as usize] < self.size[rb as usize] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb as usize] = ra;
        self.size[ra as usize] += self.size[rb as usize];
        true
    }
}

#[cfg(test)]
mod tests {
    use super::UnionFind;

    #[test]
    fn unions_are_transitive_and_counted_once() {
        let mut uf = UnionFind::new(5);
        assert!(uf.union(0, 1));
        assert!(uf.union(3, 1));
        assert!(!uf.union(0, 3));
        assert_eq!(uf.find(0), uf.find(3));
        assert_ne!(uf.find(0), uf.find(2));
        assert_ne!(uf.find(4), uf.find(2));
    }
}
