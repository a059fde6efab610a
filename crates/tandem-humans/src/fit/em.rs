//! EM over episodes: responsibilities per episode (E), then weights and each type's
//! constants given them (M), and every multiset of kinds to try.

use super::api::{FitConfig, FitKind};
use super::dual::P;
use super::likelihood::Data;

#[derive(Clone, Debug)]
pub(super) struct Component {
    pub(super) kind: FitKind,
    pub(super) theta: [f64; P],
    pub(super) weight: f64,
}

pub(super) struct Run {
    pub(super) components: Vec<Component>,
    pub(super) log_likelihood: f64,
    pub(super) responsibilities: Vec<Vec<f64>>,
    pub(super) per_episode: Vec<Vec<f64>>,
    pub(super) iterations: usize,
    pub(super) converged: bool,
}

/// The E step: each episode's log-likelihood under each component, the responsibilities
/// and the total log-likelihood (log-sum-exp per episode).
pub(super) fn expectation(
    data: &Data,
    comps: &[Component],
    per: &mut [Vec<f64>],
    resp: &mut [Vec<f64>],
) -> f64 {
    for (c, lls) in comps.iter().zip(per.iter_mut()) {
        data.log_likelihoods(c.kind, c.theta, lls);
    }
    let n = resp.len();
    let mut total = 0.0;
    for (e, r) in resp.iter_mut().enumerate().take(n) {
        let logs: Vec<f64> = comps
            .iter()
            .enumerate()
            .map(|(j, c)| c.weight.ln() + per[j][e])
            .collect();
        let m = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !m.is_finite() {
            r.fill(1.0 / comps.len() as f64);
            total += m;
            continue;
        }
        let s: f64 = logs.iter().map(|&v| (v - m).exp()).sum();
        for (rj, &v) in r.iter_mut().zip(&logs) {
            *rj = (v - m).exp() / s;
        }
        total += m + s.ln();
    }
    total
}

pub(super) fn em(data: &Data, start: Vec<Component>, config: &FitConfig) -> Run {
    let n = data.moves.len();
    let k = start.len();
    let mut comps = start;
    let mut per = vec![vec![0.0; n]; k];
    let mut resp = vec![vec![0.0; k]; n];
    let mut ll = expectation(data, &comps, &mut per, &mut resp);
    // One type is a single M step, maximised in full; with several, each M step only
    // improves the constants a few quasi-Newton steps from where they were (a generalised
    // EM, which raises the likelihood just the same, without polishing constants that the
    // next responsibilities will move again).
    let steps = if k == 1 { 200 } else { 8 };
    let mut iterations = 0;
    let mut converged = false;
    while iterations < config.max_iterations {
        iterations += 1;
        // M: weights, then each component's constants given its responsibilities.
        for (j, c) in comps.iter_mut().enumerate() {
            let w: Vec<f64> = resp.iter().map(|r| r[j]).collect();
            c.weight = w.iter().sum::<f64>() / n as f64;
            c.theta = data.maximise(c.kind, c.theta, &w, steps);
        }
        let next = expectation(data, &comps, &mut per, &mut resp);
        let gain = next - ll;
        ll = next;
        if k == 1 || gain < config.tolerance * n as f64 {
            converged = true;
            break;
        }
    }
    Run {
        components: comps,
        log_likelihood: ll,
        responsibilities: resp,
        per_episode: per,
        iterations,
        converged,
    }
}

/// Every multiset of `k` kinds from `kinds`, in order.
pub(super) fn combinations(kinds: &[FitKind], k: usize) -> Vec<Vec<FitKind>> {
    fn go(
        kinds: &[FitKind],
        k: usize,
        from: usize,
        cur: &mut Vec<FitKind>,
        out: &mut Vec<Vec<FitKind>>,
    ) {
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for i in from..kinds.len() {
            cur.push(kinds[i]);
            go(kinds, k, i, cur, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    go(kinds, k, 0, &mut Vec::new(), &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_multiset_of_kinds_once() {
        use FitKind::*;
        let c = combinations(&[Boltzmann, ClosestFirst, Random], 2);
        assert_eq!(
            c,
            [
                vec![Boltzmann, Boltzmann],
                vec![Boltzmann, ClosestFirst],
                vec![Boltzmann, Random],
                vec![ClosestFirst, ClosestFirst],
                vec![ClosestFirst, Random],
                vec![Random, Random],
            ]
        );
    }
}
