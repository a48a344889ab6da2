//! [`BindCache`]: the two most recent bind groups (or any per-target GPU object) of a node, so
//! that a host that ping-pongs two color targets (Bevy's main textures) rebinds nothing on
//! warm frames.

/// Keeps the values of the two most recently used keys. A lookup of either of them is a hit;
/// a third key replaces the least recently used one. Every node keeps its bind groups in one.
#[derive(Debug)]
pub struct BindCache<K, V> {
    /// Most recently used first.
    entries: [Option<(K, V)>; 2],
    builds: u64,
}

impl<K, V> Default for BindCache<K, V> {
    fn default() -> Self {
        Self {
            entries: [None, None],
            builds: 0,
        }
    }
}

impl<K: PartialEq, V> BindCache<K, V> {
    /// The value for `key`, built with `build` if neither cached entry has that key.
    ///
    /// # Errors
    /// Whatever `build` returns (the cache is then unchanged).
    pub fn get_or_try_insert<E>(
        &mut self,
        key: K,
        build: impl FnOnce(&K) -> Result<V, E>,
    ) -> Result<&V, E> {
        if !self.touch(&key) {
            let v = build(&key)?;
            self.insert(key, v);
        }
        match &self.entries[0] {
            Some((_, v)) => Ok(v),
            None => unreachable!("entry 0 was just filled"),
        }
    }

    /// Makes `key`'s entry the most recent; false when neither entry has that key.
    pub fn touch(&mut self, key: &K) -> bool {
        match self
            .entries
            .iter()
            .position(|e| e.as_ref().is_some_and(|(k, _)| k == key))
        {
            Some(0) => true,
            Some(_) => {
                self.entries.swap(0, 1);
                true
            }
            None => false,
        }
    }

    /// Stores `value` under `key` as the most recent entry, evicting the least recent one
    /// (counted as a build). For values built outside a closure; see
    /// [`BindCache::get_or_try_insert`].
    pub fn insert(&mut self, key: K, value: V) {
        self.builds += 1;
        self.entries.swap(0, 1);
        self.entries[0] = Some((key, value));
    }

    /// The most recently used key and value.
    pub fn last_entry(&self) -> Option<(&K, &V)> {
        self.entries[0].as_ref().map(|(k, v)| (k, v))
    }

    /// The value for `key` if cached.
    pub fn get(&self, key: &K) -> Option<&V> {
        self.entries
            .iter()
            .flatten()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v)
    }

    /// The most recently used value.
    pub fn last(&self) -> Option<&V> {
        self.entries[0].as_ref().map(|(_, v)| v)
    }

    /// Drops both entries (e.g. when the node's resources are rebuilt).
    pub fn clear(&mut self) {
        self.entries = [None, None];
    }

    /// How many values were built (cache misses) since creation.
    pub fn builds(&self) -> u64 {
        self.builds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(c: &mut BindCache<u32, u32>, k: u32) -> u32 {
        *c.get_or_try_insert(k, |k| Ok::<_, ()>(k * 10)).unwrap()
    }

    #[test]
    fn two_alternating_keys_build_twice() {
        let mut c = BindCache::default();
        for i in 0..10 {
            assert_eq!(get(&mut c, i % 2), (i % 2) * 10);
        }
        assert_eq!(c.builds(), 2);
        assert_eq!(c.last(), Some(&10));
        // a third key evicts the least recently used (0), keeps 1
        get(&mut c, 2);
        assert_eq!(c.builds(), 3);
        assert_eq!(c.get(&1), Some(&10));
        assert_eq!(c.get(&0), None);
        get(&mut c, 1);
        assert_eq!(c.builds(), 3);
        let failed = c.get_or_try_insert(7, |_| Err::<u32, &str>("no"));
        assert_eq!(failed, Err("no"));
        assert_eq!(c.get(&2), Some(&20));
        // touch and insert: the same two-entry order
        assert!(c.touch(&1) && !c.touch(&0));
        c.insert(5, 50);
        assert_eq!(c.last_entry(), Some((&5, &50)));
        assert_eq!(c.get(&1), Some(&10));
        assert_eq!(c.get(&2), None);
        c.clear();
        assert_eq!(c.last(), None);
    }
}
