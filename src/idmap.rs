//! Maps keyed by SUMO's string ids (`taxi12`, `p3051`), looked up for every taxi
//! every step: hashed by a multiply-rotate hash (FxHash's, as rustc's own maps)
//! instead of the standard library's SipHash, which is built to resist keys
//! chosen by an attacker and costs several times more on short keys. The ids
//! come from the run's own route files; no map here is ever iterated where its
//! order could reach an output.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// FxHash: per 8-byte word, rotate, xor and multiply.
#[derive(Debug, Default, Clone, Copy)]
pub struct IdHasher(u64);

const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl IdHasher {
    #[inline]
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(SEED);
    }
}

impl Hasher for IdHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.add(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut w = [0u8; 8];
            w[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(w));
        }
    }

    #[inline]
    fn write_u8(&mut self, i: u8) {
        self.add(u64::from(i));
    }

    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }

    /// The state, mixed so that its low bits depend on every input bit:
    /// hashbrown picks the bucket from the low bits, and a multiply carries
    /// only upwards, so ids that differ in their last bytes (`taxi1234`,
    /// `taxi1235`: the high end of a little-endian word) would otherwise share
    /// their low bits and crowd into a few buckets (10 000 taxi ids into 32
    /// patterns of 16 384). MurmurHash3's 64-bit finaliser.
    #[inline]
    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h
    }
}

/// A map from SUMO's ids.
pub type IdMap<V> = HashMap<String, V, BuildHasherDefault<IdHasher>>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_what_it_holds_and_nothing_else() {
        let mut m: IdMap<usize> = IdMap::default();
        for i in 0..10_000 {
            m.insert(format!("taxi{i}"), i);
        }
        assert!((0..10_000).all(|i| m.get(format!("taxi{i}").as_str()) == Some(&i)));
        assert_eq!(m.get("taxi10000"), None);
        assert_eq!(m.get(""), None);
    }

    /// Ids that differ only in their last digits spread over the buckets as
    /// random hashes would: about 7 900 of 16 384 low-bit patterns for 10 000
    /// ids (without the final mix, a few hundred).
    #[test]
    fn similar_ids_spread_over_the_low_bits() {
        use std::hash::BuildHasher;
        let build = BuildHasherDefault::<IdHasher>::default();
        for prefix in ["taxi", "p", "veh_", "bg"] {
            let low: std::collections::HashSet<u64> = (0..10_000)
                .map(|i| build.hash_one(format!("{prefix}{i}").as_str()) & 0x3fff)
                .collect();
            assert!(low.len() > 7_000, "{prefix}: {} patterns", low.len());
        }
    }
}
