//! Deterministic hash maps: the standard `HashMap` seeds its hasher randomly per map, so
//! iterating one (as hyperparameter sampling does while drawing random numbers) would
//! make results differ between runs with the same seed. These maps hash with fixed keys.

use std::collections::hash_map::DefaultHasher;
use std::collections::HashMap;
use std::hash::BuildHasherDefault;

/// A `HashMap` whose iteration order depends only on its insertion history.
pub type DetHashMap<K, V> = HashMap<K, V, BuildHasherDefault<DefaultHasher>>;
