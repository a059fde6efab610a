//! Hashing: a fast, non-cryptographic hash for the small integer and short string keys that
//! parsing and state enumeration put in hash tables by the million (SipHash, the standard
//! default, would dominate their run time), and [`Checksum64`], the one stable 64-bit
//! checksum of tandem's files and model fingerprints.

use std::collections::HashMap;

/// A `HashMap` with [`FastHasher`].
pub type FastMap<K, V> = HashMap<K, V, rustc_hash::FxBuildHasher>;

/// The fast hasher of [`FastMap`]: rustc-hash's FxHasher (the compiler's own, a multiply and
/// rotate per word, with a final mix in its version 2 so that keys differing only in their high
/// bytes still spread over the buckets), chosen over a hand-written equivalent: it is as fast on
/// the parser's and the state enumeration's keys (instruction counts in the commit that made
/// the switch) and maintained.
pub type FastHasher = rustc_hash::FxHasher;

/// A stable 64-bit checksum over 64-bit words: FNV-style xor-multiply with a rotation per
/// word, then splitmix64's finaliser. The same on every platform and Rust version (unlike
/// `DefaultHasher`), and fast enough to fingerprint millions of transitions.
///
/// Every step is a bijection of the state for a fixed word and injective in the word for a
/// fixed state, and the finaliser is a bijection, so two inputs of the same length that differ
/// in a single word (in particular by a single byte) always have different checksums. Model
/// fingerprints and the checksums of policy files both use it.
#[derive(Clone, Copy, Debug)]
pub struct Checksum64(u64);

impl Default for Checksum64 {
    fn default() -> Self {
        Checksum64::new()
    }
}

impl Checksum64 {
    /// The empty checksum.
    pub fn new() -> Self {
        Checksum64(0xcbf2_9ce4_8422_2325)
    }

    /// Mixes in one word.
    #[inline]
    pub fn write_u64(&mut self, v: u64) {
        self.0 = (self.0 ^ v).wrapping_mul(0x0100_0000_01b3).rotate_left(29);
    }

    /// Mixes in one 32-bit word (as a 64-bit one).
    #[inline]
    pub fn write_u32(&mut self, v: u32) {
        self.write_u64(v as u64);
    }

    /// Mixes in bytes as little-endian words, the last one zero-padded.
    pub fn write_bytes(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for chunk in &mut chunks {
            let mut w = [0u8; 8];
            w.copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(w));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut last = [0u8; 8];
            last[..rest.len()].copy_from_slice(rest);
            self.write_u64(u64::from_le_bytes(last));
        }
    }

    /// The checksum of what was written.
    pub fn finish(&self) -> u64 {
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// The checksum of `bytes`, their length mixed in first (so that inputs of different
    /// lengths differing only in trailing zeros differ too).
    pub fn of_bytes(bytes: &[u8]) -> u64 {
        let mut h = Checksum64::new();
        h.write_u64(bytes.len() as u64);
        h.write_bytes(bytes);
        h.finish()
    }
}
