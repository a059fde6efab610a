//! The 95% intervals of fitted constants: Wald intervals from the observed information
//! (the Hessian of the log-likelihood by differences of its exact gradient, inverted), and
//! closest-first's likelihood-ratio interval.

// The small dense matrices of the Hessian and its inverse read best indexed.
#![allow(clippy::needless_range_loop)]

use super::api::FitKind;
use super::dual::P;
use super::likelihood::{Data, weighted_counts};
use super::optimiser::{Range, ranges};

impl Data {
    /// Standard errors of the constants from the observed information at `theta`.
    pub(super) fn std_errors(&self, kind: FitKind, theta: [f64; P], w: &[f64]) -> [f64; P] {
        let n = kind.parameters();
        let mut se = [f64::INFINITY; P];
        if n == 0 {
            return se;
        }
        let r = ranges(kind);
        if kind == FitKind::ClosestFirst {
            let rd = self.rule.as_ref().expect("tables for the rules");
            let (hits, misses) = weighted_counts(&rd.counts, w);
            let e = theta[0];
            let mut info = hits * 0.64 / (1.0 - 0.8 * e).powi(2);
            if misses > 0.0 {
                info += misses / (e * e);
            }
            se[0] = if info > 0.0 {
                1.0 / info.sqrt()
            } else {
                f64::INFINITY
            };
            return se;
        }
        // The Hessian of the log-likelihood by differences of its exact gradient.
        let mut hess = [[0.0; P]; P];
        for j in 0..n {
            let h = 1e-5 * theta[j].abs().max(1e-3);
            let (lo_ok, hi_ok) = match r[j] {
                Range::NonNegative => (theta[j] - h >= 0.0, true),
                Range::Probability => (theta[j] - h >= 0.0, theta[j] + h <= 1.0),
            };
            let at = |d: f64| {
                let mut t = theta;
                t[j] += d;
                self.weighted(kind, t, w).1
            };
            let (a, b, span) = match (lo_ok, hi_ok) {
                (true, true) => (at(-h), at(h), 2.0 * h),
                (false, _) => (self.weighted(kind, theta, w).1, at(h), h),
                (true, false) => (at(-h), self.weighted(kind, theta, w).1, h),
            };
            for i in 0..n {
                hess[i][j] = (b[i] - a[i]) / span;
            }
        }
        // The information is -H, symmetrised.
        let mut info = [[0.0; P]; P];
        for i in 0..n {
            for j in 0..n {
                info[i][j] = -(hess[i][j] + hess[j][i]) / 2.0;
            }
        }
        match invert(&info, n) {
            Some(cov) => {
                for i in 0..n {
                    se[i] = if cov[i][i] > 0.0 {
                        cov[i][i].sqrt()
                    } else {
                        f64::INFINITY
                    };
                }
            }
            None => {
                for i in 0..n {
                    se[i] = if info[i][i] > 0.0 {
                        1.0 / info[i][i].sqrt()
                    } else {
                        f64::INFINITY
                    };
                }
            }
        }
        se
    }
    /// The likelihood-ratio 95% interval of closest-first's noise (where the log-likelihood
    /// is within χ²₁(0.95) / 2 of its maximum): its estimate is often 0, at the bound, where
    /// a Wald interval would be too wide.
    pub(super) fn noise_interval(&self, eps: f64, w: &[f64]) -> [f64; 2] {
        let r = self.rule.as_ref().expect("tables for the rules");
        let (hits, misses) = weighted_counts(&r.counts, w);
        let ll = |e: f64| {
            let mut v = hits * (1.0 - 0.8 * e).ln();
            if misses > 0.0 {
                v += misses * (0.2 * e).ln();
            }
            v
        };
        let target = ll(eps) - 3.841_458_820_694_124 / 2.0;
        // The log-likelihood is concave in ε: bisect each side for where it falls to the
        // target, or stop at the bound.
        let root = |mut inside: f64, mut outside: f64| {
            if ll(outside) >= target {
                return outside;
            }
            for _ in 0..100 {
                let mid = 0.5 * (inside + outside);
                if ll(mid) >= target {
                    inside = mid;
                } else {
                    outside = mid;
                }
            }
            0.5 * (inside + outside)
        };
        [root(eps, 0.0), root(eps, 1.0)]
    }
}

/// The inverse of the leading n×n block of a symmetric positive definite matrix
/// (Cholesky), or `None` if it is not positive definite.
pub(super) fn invert(a: &[[f64; P]; P], n: usize) -> Option<[[f64; P]; P]> {
    let mut l = [[0.0; P]; P];
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i][j];
            for m in 0..j {
                s -= l[i][m] * l[j][m];
            }
            if i == j {
                if s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // Columns of the inverse: solve L Lᵀ x = e_c.
    let mut inv = [[0.0; P]; P];
    for c in 0..n {
        let mut y = [0.0; P];
        for i in 0..n {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for m in 0..i {
                s -= l[i][m] * y[m];
            }
            y[i] = s / l[i][i];
        }
        let mut x = [0.0; P];
        for i in (0..n).rev() {
            let mut s = y[i];
            for m in i + 1..n {
                s -= l[m][i] * x[m];
            }
            x[i] = s / l[i][i];
        }
        for i in 0..n {
            inv[i][c] = x[i];
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inverse_of_a_positive_definite_matrix() {
        let a = [
            [4.0, 1.0, 0.0, 0.0],
            [1.0, 3.0, 0.5, 0.0],
            [0.0, 0.5, 2.0, 0.0],
            [0.0; 4],
        ];
        let inv = invert(&a, 3).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let v: f64 = (0..3).map(|m| a[i][m] * inv[m][j]).sum();
                assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        assert!(invert(&[[-1.0, 0.0, 0.0, 0.0], [0.0; 4], [0.0; 4], [0.0; 4]], 1).is_none());
    }
}
