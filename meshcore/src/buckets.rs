//! Items grouped by a dense integer key, in CSR form: one flat item list and the offsets where
//! each key's items start (a counting sort: count the items per key, prefix-sum the counts,
//! place every item in its key's range).
//!
//! Contract: keys lie in `0..n_keys` (a key out of range panics); the items of one key keep the
//! order they were placed in (the grouping is stable); every key is placed exactly as often as
//! it was counted (checked with a debug assertion); there are at most `u32::MAX` items in all
//! (checked).
//!
//! Two ways to build: [`Buckets::from_pairs`] from an iterator of `(key, item)` that it runs
//! twice, or, when the items cannot be produced twice (they come from a `&mut` source) or the
//! keys are cheaper to count another way, [`BucketSizes`]: count the keys, then hand over the
//! pairs once with [`BucketSizes::into_buckets`].

/// Items grouped by key: the items of key `k` are `items[offsets[k]..offsets[k + 1]]`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Buckets<T> {
    /// `n_keys + 1` ascending offsets into `items`, from 0 to `items.len()`.
    offsets: Vec<u32>,
    /// All items, grouped by key in key order, each group in placement order.
    items: Vec<T>,
}

impl<T> Default for Buckets<T> {
    /// No keys and no items.
    fn default() -> Self {
        Buckets {
            offsets: vec![0],
            items: Vec::new(),
        }
    }
}

impl<T: Clone + Default> Buckets<T> {
    /// Groups the `(key, item)` pairs by key over `0..n_keys`, keeping their order within a key.
    /// The iterator is run twice: once to count the keys, once to place the items.
    pub(crate) fn from_pairs<I>(n_keys: usize, pairs: I) -> Self
    where
        I: IntoIterator<Item = (u32, T)>,
        I::IntoIter: Clone,
    {
        let pairs = pairs.into_iter();
        let mut sizes = BucketSizes::new(n_keys);
        // `for_each`, not `for`: internal iteration keeps chains like `flat_map` as fast as
        // nested loops.
        pairs.clone().for_each(|(key, _)| sizes.count(key));
        sizes.into_buckets(pairs)
    }
}

impl<T> Buckets<T> {
    /// The number of keys.
    pub(crate) fn n_keys(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The items of `key`, in placement order.
    #[inline]
    pub(crate) fn get(&self, key: usize) -> &[T] {
        &self.items[self.offsets[key] as usize..self.offsets[key + 1] as usize]
    }

    /// The items of `key`, mutable (to sort one group in place, say).
    #[inline]
    pub(crate) fn get_mut(&mut self, key: usize) -> &mut [T] {
        &mut self.items[self.offsets[key] as usize..self.offsets[key + 1] as usize]
    }

    /// The groups of all keys in key order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &[T]> + '_ {
        self.offsets
            .windows(2)
            .map(|w| &self.items[w[0] as usize..w[1] as usize])
    }

    /// The offsets (`n_keys + 1` of them) and the flat item list.
    pub(crate) fn into_parts(self) -> (Vec<u32>, Vec<T>) {
        (self.offsets, self.items)
    }
}

/// The number of items of every key, counted before the items are placed.
#[derive(Debug, Clone)]
pub(crate) struct BucketSizes {
    /// The count of key `k` at `k + 1`; index 0 stays 0 (it becomes the first offset).
    counts: Vec<u32>,
}

impl BucketSizes {
    /// No items yet over the keys `0..n_keys`.
    pub(crate) fn new(n_keys: usize) -> Self {
        BucketSizes {
            counts: vec![0; n_keys + 1],
        }
    }

    /// One more item for `key`.
    #[inline]
    pub(crate) fn count(&mut self, key: u32) {
        self.counts[key as usize + 1] += 1;
    }

    /// Places the `(key, item)` pairs, each after the items of its key placed before it. Every
    /// key must come exactly as often as it was counted (a debug assertion checks it).
    pub(crate) fn into_buckets<T: Clone + Default>(
        self,
        pairs: impl IntoIterator<Item = (u32, T)>,
    ) -> Buckets<T> {
        let mut offsets = self.counts;
        let mut total = 0u64;
        for offset in &mut offsets {
            total += u64::from(*offset);
            *offset = total as u32;
        }
        assert!(
            total <= u64::from(u32::MAX),
            "at most u32::MAX items in buckets"
        );
        let n_keys = offsets.len() - 1;
        // Per key, the slot its next item goes to. Locals, not fields, so that the placement
        // loop keeps them in registers.
        let mut next = offsets[..n_keys].to_vec();
        let mut items = vec![T::default(); offsets[n_keys] as usize];
        pairs.into_iter().for_each(|(key, item)| {
            let slot = &mut next[key as usize];
            items[*slot as usize] = item;
            *slot += 1;
        });
        // A full check costs as much as the prefix sum; a miscount is a bug at the call site.
        debug_assert!(
            next[..] == offsets[1..],
            "every key must be placed as often as it was counted"
        );
        Buckets { offsets, items }
    }
}

#[cfg(test)]
mod tests {
    use super::{BucketSizes, Buckets};

    #[test]
    fn groups_by_key_in_input_order() {
        let b = Buckets::from_pairs(4, [(2, 'a'), (0, 'b'), (2, 'c'), (3, 'd'), (0, 'e')]);
        assert_eq!(b.n_keys(), 4);
        assert_eq!(b.get(0), ['b', 'e']);
        assert_eq!(b.get(1), [] as [char; 0]);
        assert_eq!(b.get(2), ['a', 'c']);
        assert_eq!(b.get(3), ['d']);
        let groups: Vec<&[char]> = b.iter().collect();
        assert_eq!(groups, [&['b', 'e'][..], &[], &['a', 'c'], &['d']]);
        assert_eq!(
            b.into_parts(),
            (vec![0, 2, 2, 4, 5], vec!['b', 'e', 'a', 'c', 'd'])
        );
    }

    #[test]
    fn no_keys_and_no_items() {
        let b = Buckets::<u32>::from_pairs(0, []);
        assert_eq!(b.n_keys(), 0);
        assert_eq!(b.iter().count(), 0);
        assert_eq!(b, Buckets::default());
        let b = Buckets::<u32>::from_pairs(3, []);
        assert!(b.iter().all(<[u32]>::is_empty));
        assert_eq!(b.into_parts(), (vec![0; 4], vec![]));
    }

    #[test]
    fn a_group_sorts_in_place_without_touching_the_others() {
        let mut b = Buckets::from_pairs(2, [(1, 9), (0, 5), (1, 3), (1, 7), (0, 4)]);
        b.get_mut(1).sort_unstable();
        assert_eq!(b.into_parts(), (vec![0, 2, 5], vec![5, 4, 3, 7, 9]));
    }

    #[test]
    fn counting_by_hand_gives_the_same_buckets() {
        let pairs = [(1u32, 10u32), (0, 11), (1, 12), (2, 13)];
        let mut sizes = BucketSizes::new(3);
        // The counting order does not matter, only how often each key is counted.
        for &(key, _) in pairs.iter().rev() {
            sizes.count(key);
        }
        assert_eq!(sizes.into_buckets(pairs), Buckets::from_pairs(3, pairs));
    }

    #[test]
    #[should_panic(expected = "index out of bounds")]
    fn a_key_out_of_range_panics() {
        Buckets::from_pairs(2, [(0, 1u32), (2, 2)]);
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "placed as often as it was counted")]
    fn placing_fewer_items_than_counted_panics() {
        let mut sizes = BucketSizes::new(2);
        sizes.count(0);
        sizes.count(1);
        sizes.into_buckets([(0, 1u32)]);
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "placed as often as it was counted")]
    fn placing_into_another_key_than_counted_panics() {
        let mut sizes = BucketSizes::new(2);
        sizes.count(0);
        sizes.count(1);
        sizes.into_buckets([(0, 1u32), (0, 2)]);
    }

    proptest::proptest! {
        #[test]
        fn equals_a_stable_sort_by_key(
            n_keys in 1usize..40,
            raw_keys in proptest::collection::vec(0usize..1000, 0..300),
        ) {
            // Item i carries its input position, so a stable sort by key fixes the whole order.
            let pairs: Vec<(u32, u32)> = raw_keys
                .iter()
                .enumerate()
                .map(|(i, &k)| ((k % n_keys) as u32, i as u32))
                .collect();
            let b = Buckets::from_pairs(n_keys, pairs.iter().copied());
            let mut sorted = pairs.clone();
            sorted.sort_by_key(|&(key, _)| key);
            for key in 0..n_keys {
                let expected: Vec<u32> = sorted
                    .iter()
                    .filter(|&&(k, _)| k as usize == key)
                    .map(|&(_, item)| item)
                    .collect();
                proptest::prop_assert_eq!(b.get(key), &expected[..]);
            }
            let (offsets, items) = b.into_parts();
            proptest::prop_assert_eq!(offsets.len(), n_keys + 1);
            proptest::prop_assert_eq!(offsets[0], 0);
            for key in 0..n_keys {
                let size = pairs.iter().filter(|&&(k, _)| k as usize == key).count();
                proptest::prop_assert_eq!((offsets[key + 1] - offsets[key]) as usize, size);
            }
            let expected: Vec<u32> = sorted.iter().map(|&(_, item)| item).collect();
            proptest::prop_assert_eq!(items, expected);
        }
    }
}
