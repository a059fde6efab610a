//! The generative step: sample (s', z, r) from (s, a) with a caller's RNG.

use rand::Rng;

use crate::model::Momdp;

/// A uniform number in [0, 1) with 53 random bits.
#[inline]
pub fn unit_f64<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform index in `0..n` (`n > 0`), by Lemire's multiply-shift (bias below 2^-32 for
/// the small `n` used here).
#[inline]
pub fn uniform_index<R: Rng + ?Sized>(rng: &mut R, n: usize) -> usize {
    debug_assert!(n > 0);
    ((rng.next_u64() as u128 * n as u128) >> 64) as usize
}

/// Samples an index from weights that sum to `total` (> 0). Weights need not be
/// normalised; the last positive weight absorbs rounding.
#[inline]
pub fn sample_weighted<R: Rng + ?Sized>(rng: &mut R, weights: &[f64], total: f64) -> usize {
    let mut u = unit_f64(rng) * total;
    let mut last = 0;
    for (i, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            if u < w {
                return i;
            }
            u -= w;
            last = i;
        }
    }
    last
}

/// One sampled step of a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledTransition {
    /// The state reached.
    pub next: usize,
    /// The observation received.
    pub observation: usize,
    /// The immediate reward R(s, a).
    pub reward: f64,
}

impl Momdp {
    /// Samples s' ~ T(s, a, ·), then z ~ O(a, s', ·); the reward is R(s, a).
    pub fn sample_step<R: Rng + ?Sized>(
        &self,
        s: usize,
        a: usize,
        rng: &mut R,
    ) -> SampledTransition {
        let (next, probs) = self.successors(s, a);
        let next = next[sample_weighted(rng, probs, 1.0)] as usize;
        let (zs, pz) = self.observations_after(next, a);
        let observation = if zs.len() == 1 {
            zs[0] as usize
        } else {
            zs[sample_weighted(rng, pz, 1.0)] as usize
        };
        SampledTransition {
            next,
            observation,
            reward: self.reward(s, a),
        }
    }

    /// Samples a state from the initial distribution.
    pub fn sample_initial<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let init = self.initial();
        let mut u = unit_f64(rng);
        for &(s, p) in init {
            if u < p {
                return s as usize;
            }
            u -= p;
        }
        init.last().map(|&(s, _)| s as usize).unwrap_or(0)
    }
}
