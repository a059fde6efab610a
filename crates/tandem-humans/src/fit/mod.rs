//! Fitting human types to recorded episodes by maximum likelihood of the human's moves.
//!
//! One file per idea: the public types (`api.rs`), forward-mode dual numbers (`dual.rs`),
//! the step tables computed once from the episodes (`tables.rs`), the likelihood and its
//! gradient (`likelihood.rs`), the optimiser of each type's constants (`optimiser.rs`),
//! their intervals (`intervals.rs`), EM over episodes (`em.rs`), and [`fit`] here.
//!
//! The likelihood of an episode under a type is that of its human moves given the
//! observed parts, the intention marginalised by the model's own forward recursion:
//! α₀ is the type's intention at x0, and at each step
//! `α'(g') ∝ Σ_g α(g) P(a_h, g' | x, g)` with the normaliser P(a_h | history), whose logs
//! sum to the episode's log-likelihood. [`episode_log_likelihood`] computes it with the
//! model's forms ([`Domain::type_joint_into`]); the fitter computes the same numbers from
//! precomputed step tables, generic over a forward-mode dual number so that one pass gives
//! the value and the gradient (the tests hold the two to 1e-9).
//!
//! # What is fitted
//!
//! - `boltzmann`: rationality, redraw_beta, idle and switch;
//! - `closest-first`: its noise, in closed form (its target is a deterministic function of
//!   the observed path, so the likelihood is (1 − 4ε/5)^matches (ε/5)^misses: ε = 5/4 ·
//!   misses / moves, at most 1);
//! - `fickle`: switch and noise;
//! - `random`: nothing.
//!
//! # Several types: EM over episodes
//!
//! K types are fitted by expectation-maximisation with one responsibility per episode (an
//! episode's human is one type throughout). Every multiset of K kinds from the allowed
//! ones is a candidate; each starts from its kinds' start constants (`boltzmann`: the
//! scenario's `[human_model]`, `closest-first`: noise 0.05, `fickle`: switch 0.1 and noise
//! 0.05) with equal weights, and a second, third, ... type of the same kind starts from
//! constants drawn from the seeded stream (each constant multiplied by e^u, a probability's
//! log-odds shifted by u, u uniform in [−1, 1]), so that types of one kind can separate.
//! Each EM iteration computes the responsibilities (E) and then the weights and each type's
//! constants given them (M, by BFGS on unconstrained constants: logs of the non-negative
//! ones, log-odds of the probabilities, warm-started; with one type to convergence, with
//! several at most 8 quasi-Newton steps per iteration, a generalised EM that raises the
//! likelihood at every iteration all the same). **Stopping rule:**
//! an iteration that raises the log-likelihood by less than `tolerance` (1e-6) per episode,
//! or `max_iterations` (500). Of the candidates, the one with the lowest BIC,
//! −2 log L + p ln(moves) with p the free constants and the K − 1 free weights, is kept
//! (so that a random human is not called a Boltzmann one with β near 0, which fits a hair
//! better with four more constants).
//!
//! # Confidence intervals
//!
//! 95% Wald intervals from the observed information: the Hessian of the (responsibility-
//! weighted) log-likelihood in the natural constants at the estimate, by central
//! differences of the exact gradient (one-sided at a bound), inverted; the interval is
//! clipped to the constant's range. Closest-first's noise, whose estimate is often 0 (a
//! bound, where the likelihood still falls steeply), gets the likelihood-ratio interval
//! instead: the noises whose log-likelihood is within χ²₁(0.95) / 2 = 1.92 of the maximum. With several types the responsibilities are taken as
//! known, which is exact when the types are well separated (responsibilities near 0 or 1)
//! and too narrow otherwise; a weight's interval is the binomial w ± 1.96 √(w (1 − w) / n).

mod api;
mod dual;
mod em;
mod intervals;
mod likelihood;
mod optimiser;
mod tables;

pub use api::{Candidate, Fit, FitConfig, FitError, FitKind, FittedType, Parameter, UnknownKind};
pub use likelihood::{episode_log_likelihood, log_likelihoods};

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_model::{Domain, MAX_HIDDEN};

use crate::record::Episode;
use em::{Component, Run, combinations, em};
use likelihood::Data;
use optimiser::{Range, from_free, names, ranges, to_free};

/// The two-sided 95% normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// Fits `config.types` types to the episodes (see the module docs).
pub fn fit(domain: &Domain, episodes: &[Episode], config: &FitConfig) -> Result<Fit, FitError> {
    if episodes.is_empty() {
        return Err(FitError::NoEpisodes);
    }
    let mut kinds: Vec<FitKind> = Vec::new();
    for &k in &config.kinds {
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    }
    if kinds.is_empty() {
        return Err(FitError::NoKinds);
    }
    let max_types = (MAX_HIDDEN / (domain.objects() + 1)).min(episodes.len());
    if config.types == 0 || config.types > max_types {
        return Err(FitError::Types {
            types: config.types,
            reason: if config.types == 0 {
                "give at least one"
            } else if config.types > episodes.len() {
                "more types than episodes"
            } else {
                "a belief holds T (k + 1) ≤ 17 hidden values"
            },
            max: max_types,
        });
    }
    if !(config.tolerance.is_finite() && config.tolerance >= 0.0) || config.max_iterations == 0 {
        return Err(FitError::Config(format!(
            "the tolerance must be a number at least 0 and the iterations at least 1, not {} \
             and {}",
            config.tolerance, config.max_iterations
        )));
    }
    let data = Data::new(domain, episodes, &kinds);
    let moves: f64 = data.moves.iter().sum();
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let mut candidates = Vec::new();
    let mut best: Option<(f64, Run)> = None;
    for combo in combinations(&kinds, config.types) {
        let start: Vec<Component> = combo
            .iter()
            .enumerate()
            .map(|(j, &kind)| {
                let mut theta = data.start(kind);
                // A second type of one kind starts elsewhere, from the seeded stream.
                if combo[..j].contains(&kind) {
                    for (i, r) in ranges(kind).iter().enumerate() {
                        let u = 2.0 * tandem_pomdp::unit_f64(&mut rng) - 1.0;
                        theta[i] = from_free(*r, to_free(*r, theta[i]) + u);
                    }
                }
                Component {
                    kind,
                    theta,
                    weight: 1.0 / combo.len() as f64,
                }
            })
            .collect();
        let run = em(&data, start, config);
        let p = combo.iter().map(|k| k.parameters()).sum::<usize>() + combo.len() - 1;
        let bic = -2.0 * run.log_likelihood + p as f64 * moves.max(1.0).ln();
        candidates.push(Candidate {
            kinds: combo.clone(),
            log_likelihood: run.log_likelihood,
            bic,
            iterations: run.iterations,
            converged: run.converged,
        });
        if best.as_ref().is_none_or(|(b, _)| bic < *b) {
            best = Some((bic, run));
        }
    }
    let (bic, run) = best.expect("at least one candidate");
    let n = episodes.len() as f64;
    let types = run
        .components
        .iter()
        .enumerate()
        .map(|(j, c)| {
            let w: Vec<f64> = run.responsibilities.iter().map(|r| r[j]).collect();
            let se = data.std_errors(c.kind, c.theta, &w);
            let parameters = names(c.kind)
                .iter()
                .zip(ranges(c.kind))
                .enumerate()
                .map(|(i, (&name, r))| {
                    let v = c.theta[i];
                    let hi = if *r == Range::Probability {
                        1.0
                    } else {
                        f64::INFINITY
                    };
                    let ci95 = if c.kind == FitKind::ClosestFirst {
                        data.noise_interval(v, &w)
                    } else {
                        [(v - Z95 * se[i]).max(0.0), (v + Z95 * se[i]).min(hi)]
                    };
                    Parameter {
                        name,
                        value: v,
                        std_error: se[i],
                        ci95,
                    }
                })
                .collect();
            let half = Z95 * (c.weight * (1.0 - c.weight) / n).sqrt();
            FittedType {
                kind: c.kind,
                weight: c.weight,
                weight_ci95: [(c.weight - half).max(0.0), (c.weight + half).min(1.0)],
                parameters,
                episodes: w.iter().sum(),
                // An episode with responsibility 0 adds nothing, even if the type gives it
                // probability 0 (closest-first without noise, say).
                log_likelihood: w
                    .iter()
                    .zip(&run.per_episode[j])
                    .filter(|(a, _)| **a > 0.0)
                    .map(|(a, b)| a * b)
                    .sum(),
            }
        })
        .collect();
    Ok(Fit {
        types,
        log_likelihood: run.log_likelihood,
        bic,
        episodes: episodes.len(),
        moves: moves as usize,
        iterations: run.iterations,
        converged: run.converged,
        candidates,
        responsibilities: run.responsibilities,
    })
}
