//! Maximising the likelihood over one type's constants: BFGS on unconstrained constants
//! (logs of the non-negative ones, log-odds of the probabilities), and closest-first's
//! closed form.

// The small dense matrices of BFGS read best indexed.
#![allow(clippy::needless_range_loop)]

use super::api::FitKind;
use super::dual::P;
use super::likelihood::{Data, weighted_counts};

/// A constant's range: non-negative, or a probability.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Range {
    NonNegative,
    Probability,
}

pub(super) fn ranges(kind: FitKind) -> &'static [Range] {
    match kind {
        FitKind::Boltzmann => &[
            Range::NonNegative,
            Range::NonNegative,
            Range::NonNegative,
            Range::Probability,
        ],
        FitKind::ClosestFirst => &[Range::Probability],
        FitKind::Random => &[],
        FitKind::Fickle => &[Range::Probability, Range::Probability],
    }
}

pub(super) fn names(kind: FitKind) -> &'static [&'static str] {
    match kind {
        FitKind::Boltzmann => &["rationality", "redraw_beta", "idle", "switch"],
        FitKind::ClosestFirst => &["noise"],
        FitKind::Random => &[],
        FitKind::Fickle => &["switch", "noise"],
    }
}

/// Constants this close to a bound are kept off it, so that transforms stay finite.
pub(super) const EDGE: f64 = 1e-9;

pub(super) fn to_free(r: Range, v: f64) -> f64 {
    match r {
        Range::NonNegative => v.max(EDGE).ln(),
        Range::Probability => {
            let p = v.clamp(EDGE, 1.0 - EDGE);
            (p / (1.0 - p)).ln()
        }
    }
}

pub(super) fn from_free(r: Range, u: f64) -> f64 {
    match r {
        Range::NonNegative => u.exp(),
        Range::Probability => 1.0 / (1.0 + (-u).exp()),
    }
}

/// dθ/du at u.
pub(super) fn free_slope(r: Range, u: f64) -> f64 {
    let v = from_free(r, u);
    match r {
        Range::NonNegative => v,
        Range::Probability => v * (1.0 - v),
    }
}

impl Data {
    /// The constants maximising Σ_e w_e ll_e, from `theta`, in at most `steps` BFGS
    /// iterations.
    pub(super) fn maximise(
        &self,
        kind: FitKind,
        theta: [f64; P],
        w: &[f64],
        steps: usize,
    ) -> [f64; P] {
        let n = kind.parameters();
        match kind {
            FitKind::Random => return theta,
            FitKind::ClosestFirst => {
                let r = self.rule.as_ref().expect("tables for the rules");
                let (hits, misses) = weighted_counts(&r.counts, w);
                let total = hits + misses;
                let eps = if total > 0.0 {
                    (1.25 * misses / total).min(1.0)
                } else {
                    theta[0]
                };
                return [eps, 0.0, 0.0, 0.0];
            }
            _ => {}
        }
        if w.iter().all(|&x| x <= 0.0) {
            return theta;
        }
        let r = ranges(kind);
        let mut u = [0.0; P];
        for i in 0..n {
            u[i] = to_free(r[i], theta[i]);
        }
        let to_theta = |u: &[f64; P]| -> [f64; P] {
            let mut t = theta;
            for i in 0..n {
                t[i] = from_free(r[i], u[i]);
            }
            t
        };
        // Minimise f(u) = -Σ w ll(θ(u)).
        let eval = |u: &[f64; P]| -> (f64, [f64; P]) {
            let (v, g) = self.weighted(kind, to_theta(u), w);
            let mut gu = [0.0; P];
            for i in 0..n {
                gu[i] = -g[i] * free_slope(r[i], u[i]);
            }
            (-v, gu)
        };
        let u = bfgs(n, u, steps, eval);
        to_theta(&u)
    }
}

/// Minimises f over the first `n` coordinates by BFGS with a backtracking (Armijo) line
/// search, from `u`; stops when a step gains less than 1e-12 relatively or the gradient
/// vanishes, after at most `steps` iterations.
pub(super) fn bfgs(
    n: usize,
    mut u: [f64; P],
    steps: usize,
    f: impl Fn(&[f64; P]) -> (f64, [f64; P]),
) -> [f64; P] {
    let (mut fu, mut g) = f(&u);
    if !fu.is_finite() {
        return u;
    }
    // The first step is steepest descent of length at most 1 (in logs and log-odds); then
    // the inverse Hessian is scaled by sᵀy / yᵀy before the first update.
    let mut h = [[0.0; P]; P];
    let g0 = g[..n].iter().fold(1.0f64, |a, &b| a.max(b.abs()));
    for (i, row) in h.iter_mut().enumerate().take(n) {
        row[i] = 1.0 / g0;
    }
    for iteration in 0..steps {
        let gmax = g[..n].iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        if gmax <= 1e-9 * (1.0 + fu.abs()) {
            break;
        }
        let mut d = [0.0; P];
        for i in 0..n {
            d[i] = -(0..n).map(|j| h[i][j] * g[j]).sum::<f64>();
        }
        let mut slope: f64 = (0..n).map(|i| d[i] * g[i]).sum();
        if slope >= 0.0 {
            // Not a descent direction: restart from steepest descent.
            h = [[0.0; P]; P];
            for (i, row) in h.iter_mut().enumerate().take(n) {
                row[i] = 1.0 / gmax.max(1e-12);
            }
            for i in 0..n {
                d[i] = -g[i] / gmax.max(1e-12);
            }
            slope = (0..n).map(|i| d[i] * g[i]).sum();
        }
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..60 {
            let mut trial = u;
            for i in 0..n {
                trial[i] += step * d[i];
            }
            let (ft, gt) = f(&trial);
            if ft.is_finite() && ft <= fu + 1e-4 * step * slope {
                accepted = Some((trial, ft, gt));
                break;
            }
            step *= 0.5;
        }
        let Some((next, fnext, gnext)) = accepted else {
            break;
        };
        let s: [f64; P] = std::array::from_fn(|i| next[i] - u[i]);
        let y: [f64; P] = std::array::from_fn(|i| gnext[i] - g[i]);
        let gain = fu - fnext;
        u = next;
        fu = fnext;
        g = gnext;
        let sy: f64 = (0..n).map(|i| s[i] * y[i]).sum();
        if iteration == 0 && sy > 1e-12 {
            let yy: f64 = (0..n).map(|i| y[i] * y[i]).sum();
            h = [[0.0; P]; P];
            for (i, row) in h.iter_mut().enumerate().take(n) {
                row[i] = sy / yy;
            }
        }
        if sy > 1e-12 {
            // H ← (I − ρ s yᵀ) H (I − ρ y sᵀ) + ρ s sᵀ.
            let rho = 1.0 / sy;
            let mut hy = [0.0; P];
            for i in 0..n {
                hy[i] = (0..n).map(|j| h[i][j] * y[j]).sum();
            }
            let yhy: f64 = (0..n).map(|i| y[i] * hy[i]).sum();
            for i in 0..n {
                for j in 0..n {
                    h[i][j] += -rho * (hy[i] * s[j] + s[i] * hy[j])
                        + (rho * rho * yhy + rho) * s[i] * s[j];
                }
            }
        }
        if gain <= 1e-12 * (1.0 + fu.abs()) {
            break;
        }
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bfgs_finds_the_minimum_of_a_quadratic_and_of_rosenbrock() {
        let quad = |u: &[f64; P]| {
            let f = (u[0] - 1.0).powi(2) + 10.0 * (u[1] + 2.0).powi(2);
            (f, [2.0 * (u[0] - 1.0), 20.0 * (u[1] + 2.0), 0.0, 0.0])
        };
        let u = bfgs(2, [0.0; P], 200, quad);
        assert!(
            (u[0] - 1.0).abs() < 1e-6 && (u[1] + 2.0).abs() < 1e-6,
            "{u:?}"
        );
        let rosen = |u: &[f64; P]| {
            let (a, b) = (u[0], u[1]);
            let f = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
            let ga = -2.0 * (1.0 - a) - 400.0 * a * (b - a * a);
            let gb = 200.0 * (b - a * a);
            (f, [ga, gb, 0.0, 0.0])
        };
        let u = bfgs(2, [-1.2, 1.0, 0.0, 0.0], 200, rosen);
        assert!(
            (u[0] - 1.0).abs() < 1e-4 && (u[1] - 1.0).abs() < 1e-4,
            "{u:?}"
        );
    }
}
