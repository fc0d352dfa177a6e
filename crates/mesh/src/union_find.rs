//! Disjoint sets over `0..n` with path compression and union by rank.
//!
//! Shared by topology (connected components) and the later tree and watershed stages, so that
//! no stage crate has to depend on another for it.

/// Union-find over the integers `0..len`.
#[derive(Clone, Debug)]
pub struct UnionFind {
    parent: Vec<u32>,
    rank: Vec<u8>,
}

impl UnionFind {
    /// `len` singleton sets.
    ///
    /// # Panics
    /// If `len` exceeds `u32::MAX` (element ids are `u32` everywhere in morphoseg).
    #[must_use]
    pub fn new(len: usize) -> Self {
        assert!(
            u32::try_from(len).is_ok(),
            "union-find over more than u32::MAX elements"
        );
        Self {
            parent: (0..len as u32).collect(),
            rank: vec![0; len],
        }
    }

    /// Number of elements.
    #[must_use]
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// True when there are no elements.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// Representative of `x`'s set; halves the path on the way (a form of path compression
    /// that needs no recursion and no second pass).
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let grandparent = self.parent[self.parent[x as usize] as usize];
            self.parent[x as usize] = grandparent;
            x = grandparent;
        }
        x
    }

    /// Merges the sets of `a` and `b` by rank; returns the new representative, or `None` when
    /// they were already in one set.
    pub fn union(&mut self, a: u32, b: u32) -> Option<u32> {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return None;
        }
        Some(self.link(ra, rb))
    }

    /// Links two distinct roots by rank and returns the surviving root. On equal ranks the
    /// first argument survives, which keeps results independent of anything but call order.
    pub fn link(&mut self, root_a: u32, root_b: u32) -> u32 {
        debug_assert!(
            self.parent[root_a as usize] == root_a && self.parent[root_b as usize] == root_b
        );
        let (ka, kb) = (self.rank[root_a as usize], self.rank[root_b as usize]);
        if ka < kb {
            self.parent[root_a as usize] = root_b;
            root_b
        } else {
            self.parent[root_b as usize] = root_a;
            if ka == kb {
                self.rank[root_a as usize] = ka.saturating_add(1);
            }
            root_a
        }
    }

    /// Labels `0..k` of the sets, numbered by their smallest element, and `k`.
    pub fn labels(&mut self) -> (Vec<u32>, usize) {
        let n = self.parent.len();
        let mut label_of_root = vec![u32::MAX; n];
        let mut labels = Vec::with_capacity(n);
        let mut next = 0u32;
        for x in 0..n as u32 {
            let root = self.find(x) as usize;
            if label_of_root[root] == u32::MAX {
                label_of_root[root] = next;
                next += 1;
            }
            labels.push(label_of_root[root]);
        }
        (labels, next as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::UnionFind;
    use proptest::prelude::*;

    /// Plain reference: relabel a whole label array on every union.
    fn reference_labels(n: usize, unions: &[(u32, u32)]) -> Vec<u32> {
        let mut set: Vec<u32> = (0..n as u32).collect();
        for &(a, b) in unions {
            let (sa, sb) = (set[a as usize], set[b as usize]);
            for s in &mut set {
                if *s == sb {
                    *s = sa;
                }
            }
        }
        // Renumber by first occurrence, like `UnionFind::labels`.
        let mut map = vec![u32::MAX; n];
        let mut next = 0;
        set.iter()
            .map(|&s| {
                if map[s as usize] == u32::MAX {
                    map[s as usize] = next;
                    next += 1;
                }
                map[s as usize]
            })
            .collect()
    }

    #[test]
    fn union_reports_whether_sets_merged() {
        let mut uf = UnionFind::new(4);
        assert!(uf.union(0, 1).is_some());
        assert!(uf.union(1, 0).is_none());
        assert!(uf.union(2, 3).is_some());
        assert_eq!(uf.labels(), (vec![0, 0, 1, 1], 2));
    }

    proptest! {
        #[test]
        fn matches_reference(n in 1usize..40, raw in prop::collection::vec((0u32..40, 0u32..40), 0..60)) {
            let unions: Vec<(u32, u32)> =
                raw.into_iter().map(|(a, b)| (a % n as u32, b % n as u32)).collect();
            let mut uf = UnionFind::new(n);
            for &(a, b) in &unions {
                uf.union(a, b);
            }
            prop_assert_eq!(uf.labels().0, reference_labels(n, &unions));
        }
    }
}
