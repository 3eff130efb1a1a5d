//! Deterministic hash maps: the standard `HashMap` seeds its hasher randomly per map, so
//! iterating one (as hyperparameter sampling does while drawing random numbers) would
//! make results differ between runs with the same seed. These maps hash with a fixed,
//! fast multiplicative hash (the keys are small integers and short symbol strings that
//! come from our own models, not from an adversary, so SipHash's flood resistance buys
//! nothing here and costs most of a lookup).

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// A `HashMap` whose iteration order depends only on its insertion history.
pub type DetHashMap<K, V> = HashMap<K, V, BuildHasherDefault<MixHasher>>;

/// A `HashSet` with the same fixed hasher.
pub type DetHashSet<T> = HashSet<T, BuildHasherDefault<MixHasher>>;

/// Odd multiplier of the mixing step (2⁶⁴ / φ).
const MULTIPLIER: u64 = 0x9e37_79b9_7f4a_7c15;

/// A word-at-a-time multiply-xorshift hasher with a fixed state.
#[derive(Debug, Clone, Copy)]
pub struct MixHasher(u64);

impl Default for MixHasher {
    /// A non-zero start, so that leading zero words still change the state.
    fn default() -> Self {
        Self(0x243f_6a88_85a3_08d3)
    }
}

impl MixHasher {
    #[inline]
    fn mix(&mut self, word: u64) {
        let x = (self.0 ^ word).wrapping_mul(MULTIPLIER);
        self.0 = x ^ (x >> 32);
    }
}

impl Hasher for MixHasher {
    #[inline]
    fn finish(&self) -> u64 {
        // One more multiply: hashbrown takes its tag from the top seven bits.
        self.0.wrapping_mul(MULTIPLIER)
    }

    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let mut word = [0u8; 8];
            word.copy_from_slice(c);
            self.mix(u64::from_le_bytes(word));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut word = [0u8; 8];
            word[..rest.len()].copy_from_slice(rest);
            self.mix(u64::from_le_bytes(word) ^ ((rest.len() as u64) << 59));
        }
    }

    #[inline]
    fn write_u8(&mut self, i: u8) {
        self.mix(u64::from(i));
    }

    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.mix(u64::from(i));
    }

    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.mix(i);
    }

    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.mix(i as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::{BuildHasher, Hash};

    fn hash<T: Hash>(t: &T) -> u64 {
        BuildHasherDefault::<MixHasher>::default().hash_one(t)
    }

    #[test]
    fn hashes_are_fixed_and_tell_short_keys_apart() {
        assert_eq!(hash(&vec![1u32, 2, 3]), hash(&vec![1u32, 2, 3]));
        let mut seen = std::collections::HashSet::new();
        for a in 0..40u32 {
            for b in 0..40u32 {
                assert!(seen.insert(hash(&vec![a, b])), "collision at {a} {b}");
                assert!(seen.insert(hash(&(a, b, 7u32))), "collision at {a} {b} 7");
            }
        }
    }
}
