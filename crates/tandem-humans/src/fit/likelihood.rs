//! The likelihood of the episodes under a kind with given constants: the reference
//! recursion through the model's forms ([`episode_log_likelihood`]), and the fitter's from
//! the step tables ([`Data`]), per episode and, weighted, with its gradient.

use tandem_model::{Domain, HumanModelParams, Intention, MAX_LABELS, TypeKind};

use super::api::FitKind;
use super::dual::{Dual, P, Real};
use super::tables::{BoltzmannData, RuleData};
use crate::record::Episode;

/// The log-likelihood of an episode's human moves under type t of `domain`, computed with
/// the model's forms: the reference the fitter is tested against.
pub fn episode_log_likelihood(domain: &Domain, t: usize, episode: &Episode) -> f64 {
    let k = domain.objects();
    let mut alpha = domain.type_initial(t);
    let mut next = [0.0; MAX_LABELS];
    let mut joint = [0.0; MAX_LABELS];
    let mut ll = 0.0;
    for (i, step) in episode.steps.iter().enumerate() {
        let x_next = episode.next(i);
        next[..=k].fill(0.0);
        for (label, &a) in alpha[..=k].iter().enumerate() {
            if a == 0.0 {
                continue;
            }
            let g = Intention::from_label(label, k);
            domain.type_joint_into(t, step.x, g, step.human, x_next, &mut joint);
            for (n, &j) in next[..=k].iter_mut().zip(&joint[..=k]) {
                *n += a * j;
            }
        }
        let c: f64 = next[..=k].iter().sum();
        if c <= 0.0 {
            return f64::NEG_INFINITY;
        }
        ll += c.ln();
        for (a, &n) in alpha[..=k].iter_mut().zip(&next[..=k]) {
            *a = n / c;
        }
    }
    ll
}

/// Each episode's log-likelihood under a type of this kind and constants, from the
/// fitter's step tables: what [`fit`] maximises (equal to [`episode_log_likelihood`] with
/// that type, to rounding).
pub fn log_likelihoods(domain: &Domain, episodes: &[Episode], kind: &TypeKind) -> Vec<f64> {
    let (fk, theta) = match kind {
        TypeKind::Boltzmann(m) => (
            FitKind::Boltzmann,
            [m.rationality, m.redraw_beta, m.idle, m.switch],
        ),
        TypeKind::ClosestFirst { noise } => (FitKind::ClosestFirst, [*noise, 0.0, 0.0, 0.0]),
        TypeKind::Random => (FitKind::Random, [0.0; P]),
        TypeKind::Fickle { switch, noise } => (FitKind::Fickle, [*switch, *noise, 0.0, 0.0]),
    };
    let data = Data::new(domain, episodes, &[fk]);
    let mut out = vec![0.0; episodes.len()];
    data.log_likelihoods(fk, theta, &mut out);
    out
}

/// The tables of every kind that may be fitted.
pub(super) struct Data {
    pub(super) boltzmann: Option<BoltzmannData>,
    pub(super) rule: Option<RuleData>,
    pub(super) moves: Vec<f64>,
    pub(super) start: HumanModelParams,
}

impl Data {
    pub(super) fn new(domain: &Domain, episodes: &[Episode], kinds: &[FitKind]) -> Data {
        let boltzmann = kinds
            .contains(&FitKind::Boltzmann)
            .then(|| BoltzmannData::new(domain, episodes));
        let rule = kinds
            .iter()
            .any(|k| matches!(k, FitKind::ClosestFirst | FitKind::Fickle))
            .then(|| RuleData::new(domain, episodes));
        Data {
            boltzmann,
            rule,
            moves: episodes.iter().map(|e| e.steps.len() as f64).collect(),
            start: domain.scenario().human_model.clone(),
        }
    }

    pub(super) fn start(&self, kind: FitKind) -> [f64; P] {
        match kind {
            FitKind::Boltzmann => [
                self.start.rationality,
                self.start.redraw_beta,
                self.start.idle,
                self.start.switch,
            ],
            FitKind::ClosestFirst => [tandem_model::DEFAULT_NOISE, 0.0, 0.0, 0.0],
            FitKind::Random => [0.0; P],
            FitKind::Fickle => [
                tandem_model::DEFAULT_FICKLE_SWITCH,
                tandem_model::DEFAULT_NOISE,
                0.0,
                0.0,
            ],
        }
    }

    /// Each episode's log-likelihood under `kind` with constants `theta`, into `out`.
    pub(super) fn log_likelihoods(&self, kind: FitKind, theta: [f64; P], out: &mut [f64]) {
        match kind {
            FitKind::Boltzmann => {
                let b = self.boltzmann.as_ref().expect("tables for boltzmann");
                let (powers, q) = b.tables(theta);
                for (e, o) in out.iter_mut().enumerate() {
                    *o = b.episode(e, theta, &powers, q);
                }
            }
            FitKind::ClosestFirst => {
                let r = self.rule.as_ref().expect("tables for the rules");
                let (hit, miss) = (1.0 - 0.8 * theta[0], 0.2 * theta[0]);
                for (o, &(h, m)) in out.iter_mut().zip(&r.counts) {
                    *o = h * hit.ln() + if m > 0.0 { m * miss.ln() } else { 0.0 };
                }
            }
            FitKind::Random => {
                for (o, &n) in out.iter_mut().zip(&self.moves) {
                    *o = -n * 5f64.ln();
                }
            }
            FitKind::Fickle => {
                let r = self.rule.as_ref().expect("tables for the rules");
                for (e, o) in out.iter_mut().enumerate() {
                    *o = r.fickle_episode(e, theta[0], theta[1]);
                }
            }
        }
    }

    /// Σ_e w_e ll_e and its gradient in the natural constants.
    pub(super) fn weighted(&self, kind: FitKind, theta: [f64; P], w: &[f64]) -> (f64, [f64; P]) {
        let n = kind.parameters();
        let vars: [Dual; P] = std::array::from_fn(|i| {
            if i < n {
                Dual::var(theta[i], i)
            } else {
                Dual::c(theta[i])
            }
        });
        let mut total = Dual::c(0.0);
        match kind {
            FitKind::Boltzmann => {
                let b = self.boltzmann.as_ref().expect("tables for boltzmann");
                let (powers, q) = b.tables(vars);
                for (e, &we) in w.iter().enumerate() {
                    if we > 0.0 {
                        total += b.episode(e, vars, &powers, q).scale(we);
                    }
                }
            }
            FitKind::Fickle => {
                let r = self.rule.as_ref().expect("tables for the rules");
                for (e, &we) in w.iter().enumerate() {
                    if we > 0.0 {
                        total += r.fickle_episode(e, vars[0], vars[1]).scale(we);
                    }
                }
            }
            FitKind::ClosestFirst => {
                let r = self.rule.as_ref().expect("tables for the rules");
                let (hits, misses) = weighted_counts(&r.counts, w);
                let eps = vars[0];
                total = (Dual::c(1.0) - eps.scale(0.8)).ln().scale(hits);
                if misses > 0.0 {
                    total += eps.scale(0.2).ln().scale(misses);
                }
            }
            FitKind::Random => {
                let moves: f64 = w.iter().zip(&self.moves).map(|(a, b)| a * b).sum();
                total = Dual::c(-moves * 5f64.ln());
            }
        }
        (total.v, total.d)
    }
}

pub(super) fn weighted_counts(counts: &[(f64, f64)], w: &[f64]) -> (f64, f64) {
    counts
        .iter()
        .zip(w)
        .fold((0.0, 0.0), |(h, m), (&(a, b), &we)| {
            (h + we * a, m + we * b)
        })
}
