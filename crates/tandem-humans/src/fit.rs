//! Fitting human types to recorded episodes by maximum likelihood of the human's moves.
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

// The small dense matrices of BFGS, the Hessian and its inverse read best indexed.
#![allow(clippy::needless_range_loop)]

use std::fmt;
use std::ops::{Add, AddAssign, Div, Mul, Sub};
use std::str::FromStr;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::Serialize;
use tandem_model::{
    Action, Domain, HumanModelParams, HumanType, Intention, MAX_HIDDEN, MAX_LABELS, Observed,
    Status, TypeKind,
};

use crate::record::Episode;

/// The two-sided 95% normal quantile.
const Z95: f64 = 1.959_963_984_540_054;

/// The kinds a type may be fitted as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitKind {
    /// Boltzmann moves: rationality, redraw_beta, idle, switch.
    Boltzmann,
    /// The closest-first rule: noise.
    ClosestFirst,
    /// Uniform moves: nothing to fit.
    Random,
    /// The fickle rule: switch, noise.
    Fickle,
}

impl FitKind {
    /// The names `--kinds` accepts, in order.
    pub const NAMES: [&'static str; 4] = ["boltzmann", "closest-first", "random", "fickle"];

    /// The kind's name.
    pub fn name(self) -> &'static str {
        match self {
            FitKind::Boltzmann => "boltzmann",
            FitKind::ClosestFirst => "closest-first",
            FitKind::Random => "random",
            FitKind::Fickle => "fickle",
        }
    }

    /// The number of constants fitted.
    pub fn parameters(self) -> usize {
        match self {
            FitKind::Boltzmann => 4,
            FitKind::ClosestFirst => 1,
            FitKind::Random => 0,
            FitKind::Fickle => 2,
        }
    }
}

impl fmt::Display for FitKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A kind name that is not one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "unknown kind `{}`; the kinds are boltzmann, closest-first, random and fickle",
    tandem_pomdp::Shown(.0)
)]
pub struct UnknownKind(pub String);

impl FromStr for FitKind {
    type Err = UnknownKind;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "boltzmann" => Ok(FitKind::Boltzmann),
            "closest-first" => Ok(FitKind::ClosestFirst),
            "random" => Ok(FitKind::Random),
            "fickle" => Ok(FitKind::Fickle),
            other => Err(UnknownKind(other.to_string())),
        }
    }
}

/// What to fit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitConfig {
    /// The number of types K.
    pub types: usize,
    /// The kinds each type may take.
    pub kinds: Vec<FitKind>,
    /// The seed of the starts of types of one kind.
    pub seed: u64,
    /// EM stops when an iteration gains less than this per episode.
    pub tolerance: f64,
    /// EM stops after this many iterations.
    pub max_iterations: usize,
}

impl FitConfig {
    /// K types of the given kinds, seed 0, tolerance 1e-6 per episode, 500 iterations.
    pub fn new(types: usize, kinds: Vec<FitKind>) -> FitConfig {
        FitConfig {
            types,
            kinds,
            seed: 0,
            tolerance: 1e-6,
            max_iterations: 500,
        }
    }
}

/// A fitted constant with its 95% interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Parameter {
    /// Its name in `[[human_types]]`.
    pub name: &'static str,
    /// The estimate.
    pub value: f64,
    /// Its standard error from the observed information (infinite if undetermined).
    pub std_error: f64,
    /// The 95% interval, clipped to the constant's range.
    pub ci95: [f64; 2],
}

/// One fitted type.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FittedType {
    /// Its kind and constants.
    pub kind: FitKind,
    /// The mixture weight (the prior of the written type).
    pub weight: f64,
    /// The weight's 95% interval.
    pub weight_ci95: [f64; 2],
    /// The fitted constants.
    pub parameters: Vec<Parameter>,
    /// The sum of its responsibilities: the episodes it explains.
    pub episodes: f64,
    /// The log-likelihood of the episodes under this type, weighted by responsibility.
    pub log_likelihood: f64,
}

impl FittedType {
    /// The type as the model takes it.
    pub fn type_kind(&self) -> TypeKind {
        let v = |i: usize| self.parameters[i].value;
        match self.kind {
            FitKind::Boltzmann => TypeKind::Boltzmann(HumanModelParams {
                rationality: v(0),
                redraw_beta: v(1),
                idle: v(2),
                switch: v(3),
            }),
            FitKind::ClosestFirst => TypeKind::ClosestFirst { noise: v(0) },
            FitKind::Random => TypeKind::Random,
            FitKind::Fickle => TypeKind::Fickle {
                switch: v(0),
                noise: v(1),
            },
        }
    }
}

/// One candidate combination of kinds, fitted.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// The kinds of its types.
    pub kinds: Vec<FitKind>,
    /// Its maximised log-likelihood.
    pub log_likelihood: f64,
    /// Its BIC.
    pub bic: f64,
    /// EM iterations.
    pub iterations: usize,
    /// Whether EM met its stopping rule before the iteration cap.
    pub converged: bool,
}

/// The result of [`fit`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// The fitted types, in the order of the kept candidate's kinds.
    pub types: Vec<FittedType>,
    /// The log-likelihood of every human move.
    pub log_likelihood: f64,
    /// −2 log L + p ln(moves).
    pub bic: f64,
    /// The episodes fitted.
    pub episodes: usize,
    /// The human moves fitted.
    pub moves: usize,
    /// EM iterations of the kept candidate.
    pub iterations: usize,
    /// Whether its EM met the stopping rule.
    pub converged: bool,
    /// Every candidate tried, in order.
    pub candidates: Vec<Candidate>,
    /// Each episode's responsibilities, one per type.
    pub responsibilities: Vec<Vec<f64>>,
}

impl Fit {
    /// The fitted types as `[[human_types]]` entries: named by kind (`boltzmann`,
    /// `closest-first`, ...; a second of one kind `boltzmann-2`), their weights as priors.
    pub fn human_types(&self) -> Vec<HumanType> {
        let mut out: Vec<HumanType> = Vec::new();
        for t in &self.types {
            let base = t.kind.name();
            let same = out
                .iter()
                .filter(|h| h.name == base || h.name.starts_with(&format!("{base}-")))
                .count();
            let name = if same == 0 {
                base.to_string()
            } else {
                format!("{base}-{}", same + 1)
            };
            out.push(HumanType {
                name,
                // A prior must be positive; a type no episode chose keeps a trace of one.
                prior: t.weight.max(1e-12),
                kind: t.type_kind(),
            });
        }
        out
    }
}

/// Why a fit could not be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// No episodes were given.
    #[error("no episodes to fit")]
    NoEpisodes,
    /// No kinds were allowed.
    #[error("no kinds to fit: give at least one of boltzmann, closest-first, random, fickle")]
    NoKinds,
    /// The number of types is not possible.
    #[error(
        "{types} types cannot be fitted: {reason} (at most {max} for this scenario and these \
         episodes)"
    )]
    Types {
        /// The number asked for.
        types: usize,
        /// Why not.
        reason: &'static str,
        /// The most possible.
        max: usize,
    },
    /// The tolerance or the iteration cap is not usable.
    #[error("{0}")]
    Config(String),
}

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

// ---------------------------------------------------------------------------------------
// Forward-mode dual numbers: a value and its gradient in up to four constants.

/// The most constants of a kind (Boltzmann's four).
const P: usize = 4;

trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    fn c(v: f64) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    /// Zero with a zero gradient: contributes nothing, even through a product.
    fn is_zero(self) -> bool;
    fn scale(self, k: f64) -> Self {
        self * Self::c(k)
    }
}

impl Real for f64 {
    #[inline]
    fn c(v: f64) -> f64 {
        v
    }
    #[inline]
    fn exp(self) -> f64 {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> f64 {
        f64::ln(self)
    }
    #[inline]
    fn is_zero(self) -> bool {
        self == 0.0
    }
    #[inline]
    fn scale(self, k: f64) -> f64 {
        self * k
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Dual {
    v: f64,
    d: [f64; P],
}

impl Dual {
    fn var(v: f64, i: usize) -> Dual {
        let mut d = [0.0; P];
        d[i] = 1.0;
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual {
            v: self.v + o.v,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
        }
    }
}

impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual {
            v: self.v - o.v,
            d: std::array::from_fn(|i| self.d[i] - o.d[i]),
        }
    }
}

// The product and quotient rules add and subtract inside `mul` and `div`.
#[allow(clippy::suspicious_arithmetic_impl)]
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual {
            v: self.v * o.v,
            d: std::array::from_fn(|i| self.d[i] * o.v + self.v * o.d[i]),
        }
    }
}

#[allow(clippy::suspicious_arithmetic_impl)]
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let inv = 1.0 / o.v;
        let v = self.v * inv;
        Dual {
            v,
            d: std::array::from_fn(|i| (self.d[i] - v * o.d[i]) * inv),
        }
    }
}

impl AddAssign for Dual {
    #[inline]
    fn add_assign(&mut self, o: Dual) {
        *self = *self + o;
    }
}

impl Real for Dual {
    #[inline]
    fn c(v: f64) -> Dual {
        Dual { v, d: [0.0; P] }
    }
    #[inline]
    fn exp(self) -> Dual {
        let e = self.v.exp();
        Dual {
            v: e,
            d: self.d.map(|x| x * e),
        }
    }
    #[inline]
    fn ln(self) -> Dual {
        let inv = 1.0 / self.v;
        Dual {
            v: self.v.ln(),
            d: self.d.map(|x| x * inv),
        }
    }
    #[inline]
    fn is_zero(self) -> bool {
        self.v == 0.0 && self.d.iter().all(|&x| x == 0.0)
    }
    #[inline]
    fn scale(self, k: f64) -> Dual {
        Dual {
            v: self.v * k,
            d: self.d.map(|x| x * k),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Step tables, computed once from the episodes.

/// A Boltzmann step: the class of the observed move for each label's goal, and what the
/// intention rules need at x'.
#[derive(Clone, Debug)]
struct BoltzmannStep {
    /// Per label: (Δ of the observed move, counts of the moves with Δ = 0, 1, 2), where Δ
    /// is the move's distance to the goal past the best move's; `none` is uniform.
    class: [(u8, [u8; 3]); MAX_LABELS],
    /// The object the human holds at x', if any.
    held_next: Option<u8>,
    /// The objects not on the floor at x' (their intentions are redrawn).
    gone: u32,
    /// The redraw at x': `(object, distance from the human's cell)` for each floor object,
    /// as a range of `BoltzmannData::redraw`.
    redraw: (u32, u32),
}

/// Every episode's Boltzmann steps.
#[derive(Clone, Debug)]
struct BoltzmannData {
    labels: usize,
    steps: Vec<BoltzmannStep>,
    /// Each episode's steps, as a range of `steps`.
    episodes: Vec<(usize, usize)>,
    redraw: Vec<(u8, u32)>,
    /// The redraw at x0.
    initial: Vec<(u8, u32)>,
    max_distance: u32,
}

/// A rule step (closest-first, fickle).
#[derive(Clone, Debug)]
struct RuleStep {
    /// The object the human holds at x, if any.
    holding: Option<u8>,
    /// The floor objects at x.
    floor: u32,
    /// The nearest floor object at x (`none`'s label if there is none).
    nearest: u8,
    /// Per label c aimed at: whether the rule's move is the observed one.
    matches: u32,
    /// Per label c aimed at: the intention after the step.
    next: [u8; MAX_LABELS],
}

#[derive(Clone, Debug)]
struct RuleData {
    labels: usize,
    steps: Vec<RuleStep>,
    episodes: Vec<(usize, usize)>,
    initial: u8,
    /// Closest-first: each episode's (moves the rule predicts, moves it does not).
    counts: Vec<(f64, f64)>,
}

fn redraw_list(domain: &Domain, x: Observed) -> Vec<(u8, u32)> {
    let k = domain.objects();
    (0..k)
        .filter(|&i| x.status(i) == Status::Floor)
        .map(|i| (i as u8, domain.distance(i, x.human())))
        .collect()
}

impl BoltzmannData {
    fn new(domain: &Domain, episodes: &[Episode]) -> BoltzmannData {
        let k = domain.objects();
        let mut steps = Vec::new();
        let mut ranges = Vec::with_capacity(episodes.len());
        let mut redraw = Vec::new();
        let mut max_distance = 0;
        let initial = redraw_list(domain, domain.initial());
        for &(_, d) in &initial {
            max_distance = max_distance.max(d);
        }
        for e in episodes {
            let start = steps.len();
            for (t, s) in e.steps.iter().enumerate() {
                let x = s.x;
                let next = e.next(t);
                let h = x.human();
                let mut class = [(0u8, [0u8; 3]); MAX_LABELS];
                for (label, slot) in class.iter_mut().enumerate().take(k) {
                    let goal = if x.status(label) == Status::Human {
                        k
                    } else {
                        label
                    };
                    let d: [u32; 5] = std::array::from_fn(|a| {
                        domain.distance(goal, domain.next_cell(h, Action::from_index(a)))
                    });
                    let best = *d.iter().min().expect("five moves");
                    let mut counts = [0u8; 3];
                    for &da in &d {
                        // Moves change a distance by at most one, so Δ is 0, 1 or 2.
                        counts[((da - best) as usize).min(2)] += 1;
                    }
                    *slot = (((d[s.human.index()] - best) as u8).min(2), counts);
                }
                let list = redraw_list(domain, next);
                for &(_, d) in &list {
                    max_distance = max_distance.max(d);
                }
                let from = redraw.len() as u32;
                redraw.extend(list);
                steps.push(BoltzmannStep {
                    class,
                    held_next: next.human_load(k).map(|i| i as u8),
                    gone: (0..k)
                        .filter(|&i| next.status(i) != Status::Floor)
                        .fold(0, |m, i| m | 1 << i),
                    redraw: (from, redraw.len() as u32),
                });
            }
            ranges.push((start, steps.len()));
        }
        BoltzmannData {
            labels: k + 1,
            steps,
            episodes: ranges,
            redraw,
            initial,
            max_distance,
        }
    }

    /// The redraw distribution over `list` (floor objects with distances) into `out`.
    #[inline]
    fn redraw_into<S: Real>(&self, list: &[(u8, u32)], powers: &[S], idle: S, out: &mut [S]) {
        let none = self.labels - 1;
        for o in out.iter_mut() {
            *o = S::c(0.0);
        }
        if list.is_empty() {
            out[none] = S::c(1.0);
            return;
        }
        let mut total = idle;
        for &(g, d) in list {
            out[g as usize] = powers[d as usize];
            total = total + powers[d as usize];
        }
        out[none] = idle;
        for o in out.iter_mut() {
            *o = *o / total;
        }
    }

    /// The log-likelihood of episode `e` with constants (β, redraw β, idle, switch).
    fn episode<S: Real>(&self, e: usize, theta: [S; P], powers: &[S], q: [S; 3]) -> S {
        let l = self.labels;
        let none = l - 1;
        let (idle, switch) = (theta[2], theta[3]);
        let mut alpha = [S::c(0.0); MAX_LABELS];
        self.redraw_into(&self.initial, powers, idle, &mut alpha[..l]);
        let mut ll = S::c(0.0);
        let (from, to) = self.episodes[e];
        let mut redrawn_dist = [S::c(0.0); MAX_LABELS];
        for step in &self.steps[from..to] {
            // The move's probability under each intention.
            let mut c = S::c(0.0);
            for (label, a) in alpha[..l].iter_mut().enumerate() {
                if a.is_zero() {
                    continue;
                }
                let e = if label == none {
                    S::c(0.2)
                } else {
                    let (delta, n) = step.class[label];
                    q[delta as usize]
                        / (S::c(n[0] as f64) + q[1].scale(n[1] as f64) + q[2].scale(n[2] as f64))
                };
                *a = *a * e;
                c = c + *a;
            }
            ll = ll + c.ln();
            if let Some(j) = step.held_next {
                alpha[..l].fill(S::c(0.0));
                alpha[j as usize] = S::c(1.0);
                continue;
            }
            // Kept with 1 - switch, redrawn with switch, or redrawn because gone.
            let mut redrawn = S::c(0.0);
            for (label, a) in alpha[..l].iter_mut().enumerate() {
                if a.is_zero() {
                    continue;
                }
                let v = *a / c;
                if label < none && step.gone & (1 << label) != 0 {
                    redrawn = redrawn + v;
                    *a = S::c(0.0);
                } else {
                    redrawn = redrawn + switch * v;
                    *a = (S::c(1.0) - switch) * v;
                }
            }
            let list = &self.redraw[step.redraw.0 as usize..step.redraw.1 as usize];
            self.redraw_into(list, powers, idle, &mut redrawn_dist[..l]);
            for (a, &r) in alpha[..l].iter_mut().zip(&redrawn_dist[..l]) {
                if !r.is_zero() {
                    *a = *a + redrawn * r;
                }
            }
        }
        ll
    }

    /// exp(-redraw β · d) for every distance, and (1, e^-β, e^-2β).
    fn tables<S: Real>(&self, theta: [S; P]) -> (Vec<S>, [S; 3]) {
        let r1 = (S::c(0.0) - theta[1]).exp();
        let mut powers = Vec::with_capacity(self.max_distance as usize + 1);
        let mut p = S::c(1.0);
        for _ in 0..=self.max_distance {
            powers.push(p);
            p = p * r1;
        }
        let q1 = (S::c(0.0) - theta[0]).exp();
        (powers, [S::c(1.0), q1, q1 * q1])
    }
}

impl RuleData {
    fn new(domain: &Domain, episodes: &[Episode]) -> RuleData {
        let k = domain.objects();
        let none = k as u8;
        let mut steps = Vec::new();
        let mut ranges = Vec::with_capacity(episodes.len());
        for e in episodes {
            let start = steps.len();
            for (t, s) in e.steps.iter().enumerate() {
                let x = s.x;
                let next = e.next(t);
                let mut matches = 0u32;
                let mut next_label = [none; MAX_LABELS];
                for (c, slot) in next_label.iter_mut().enumerate().take(k + 1) {
                    if domain.rule_move(x, c) == s.human {
                        matches |= 1 << c;
                    }
                    *slot = domain.rule_next(c, next) as u8;
                }
                steps.push(RuleStep {
                    holding: x.human_load(k).map(|i| i as u8),
                    floor: x.floor_mask(k),
                    nearest: domain.nearest_object(x).map_or(none, |i| i as u8),
                    matches,
                    next: next_label,
                });
            }
            ranges.push((start, steps.len()));
        }
        let initial = domain
            .nearest_object(domain.initial())
            .map_or(none, |i| i as u8);
        let mut data = RuleData {
            labels: k + 1,
            steps,
            episodes: ranges,
            initial,
            counts: Vec::new(),
        };
        data.counts = (0..episodes.len())
            .map(|e| data.closest_first_counts(e))
            .collect();
        data
    }

    /// The closest-first target is a point at every step: count the moves it predicts.
    fn closest_first_counts(&self, e: usize) -> (f64, f64) {
        let (from, to) = self.episodes[e];
        let mut g = self.initial as usize;
        let (mut hit, mut miss) = (0.0, 0.0);
        for step in &self.steps[from..to] {
            let c = self.target(step, g);
            if step.matches & (1 << c) != 0 {
                hit += 1.0;
            } else {
                miss += 1.0;
            }
            g = step.next[c] as usize;
        }
        (hit, miss)
    }

    /// The label a rule type with intention g aims at before any switch: the held object,
    /// g if on the floor, else the nearest floor object (or `none`).
    #[inline]
    fn target(&self, step: &RuleStep, g: usize) -> usize {
        match step.holding {
            Some(i) => i as usize,
            None if g < self.labels - 1 && step.floor & (1 << g) != 0 => g,
            None => step.nearest as usize,
        }
    }

    /// The log-likelihood of episode `e` as a fickle type with (switch, noise).
    fn fickle_episode<S: Real>(&self, e: usize, switch: S, noise: S) -> S {
        let l = self.labels;
        let mut alpha = [S::c(0.0); MAX_LABELS];
        alpha[self.initial as usize] = S::c(1.0);
        let mut ll = S::c(0.0);
        let (from, to) = self.episodes[e];
        let hit = S::c(1.0) - noise + noise.scale(0.2);
        let miss = noise.scale(0.2);
        for step in &self.steps[from..to] {
            let mut next = [S::c(0.0); MAX_LABELS];
            let mut c = S::c(0.0);
            let mut add = |label: usize, m: S, next: &mut [S; MAX_LABELS]| {
                let p = if step.matches & (1 << label) != 0 {
                    hit
                } else {
                    miss
                };
                let v = m * p;
                next[step.next[label] as usize] = next[step.next[label] as usize] + v;
                c = c + v;
            };
            for g in 0..l {
                let a = alpha[g];
                if a.is_zero() {
                    continue;
                }
                let t = self.target(step, g);
                let others = if step.holding.is_none() && t < l - 1 {
                    step.floor & !(1 << t)
                } else {
                    0
                };
                if others == 0 {
                    add(t, a, &mut next);
                    continue;
                }
                add(t, a * (S::c(1.0) - switch), &mut next);
                let each = a * switch.scale(1.0 / others.count_ones() as f64);
                let mut bits = others;
                while bits != 0 {
                    let o = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    add(o, each, &mut next);
                }
            }
            ll = ll + c.ln();
            for (a, &n) in alpha[..l].iter_mut().zip(&next[..l]) {
                *a = n / c;
            }
        }
        ll
    }
}

// ---------------------------------------------------------------------------------------
// Kinds: start constants, their ranges and transforms, per-episode log-likelihoods.

/// The tables of every kind that may be fitted.
struct Data {
    boltzmann: Option<BoltzmannData>,
    rule: Option<RuleData>,
    moves: Vec<f64>,
    start: HumanModelParams,
}

/// A constant's range: non-negative, or a probability.
#[derive(Clone, Copy, PartialEq)]
enum Range {
    NonNegative,
    Probability,
}

fn ranges(kind: FitKind) -> &'static [Range] {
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

fn names(kind: FitKind) -> &'static [&'static str] {
    match kind {
        FitKind::Boltzmann => &["rationality", "redraw_beta", "idle", "switch"],
        FitKind::ClosestFirst => &["noise"],
        FitKind::Random => &[],
        FitKind::Fickle => &["switch", "noise"],
    }
}

/// Constants this close to a bound are kept off it, so that transforms stay finite.
const EDGE: f64 = 1e-9;

fn to_free(r: Range, v: f64) -> f64 {
    match r {
        Range::NonNegative => v.max(EDGE).ln(),
        Range::Probability => {
            let p = v.clamp(EDGE, 1.0 - EDGE);
            (p / (1.0 - p)).ln()
        }
    }
}

fn from_free(r: Range, u: f64) -> f64 {
    match r {
        Range::NonNegative => u.exp(),
        Range::Probability => 1.0 / (1.0 + (-u).exp()),
    }
}

/// dθ/du at u.
fn free_slope(r: Range, u: f64) -> f64 {
    let v = from_free(r, u);
    match r {
        Range::NonNegative => v,
        Range::Probability => v * (1.0 - v),
    }
}

impl Data {
    fn new(domain: &Domain, episodes: &[Episode], kinds: &[FitKind]) -> Data {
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

    fn start(&self, kind: FitKind) -> [f64; P] {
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
    fn log_likelihoods(&self, kind: FitKind, theta: [f64; P], out: &mut [f64]) {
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
    fn weighted(&self, kind: FitKind, theta: [f64; P], w: &[f64]) -> (f64, [f64; P]) {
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

    /// The constants maximising Σ_e w_e ll_e, from `theta`, in at most `steps` BFGS
    /// iterations.
    fn maximise(&self, kind: FitKind, theta: [f64; P], w: &[f64], steps: usize) -> [f64; P] {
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

    /// Standard errors of the constants from the observed information at `theta`.
    fn std_errors(&self, kind: FitKind, theta: [f64; P], w: &[f64]) -> [f64; P] {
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
}

impl Data {
    /// The likelihood-ratio 95% interval of closest-first's noise (where the log-likelihood
    /// is within χ²₁(0.95) / 2 of its maximum): its estimate is often 0, at the bound, where
    /// a Wald interval would be too wide.
    fn noise_interval(&self, eps: f64, w: &[f64]) -> [f64; 2] {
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

fn weighted_counts(counts: &[(f64, f64)], w: &[f64]) -> (f64, f64) {
    counts
        .iter()
        .zip(w)
        .fold((0.0, 0.0), |(h, m), (&(a, b), &we)| {
            (h + we * a, m + we * b)
        })
}

/// The inverse of the leading n×n block of a symmetric positive definite matrix
/// (Cholesky), or `None` if it is not positive definite.
fn invert(a: &[[f64; P]; P], n: usize) -> Option<[[f64; P]; P]> {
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

/// Minimises f over the first `n` coordinates by BFGS with a backtracking (Armijo) line
/// search, from `u`; stops when a step gains less than 1e-12 relatively or the gradient
/// vanishes, after at most `steps` iterations.
fn bfgs(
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

// ---------------------------------------------------------------------------------------
// EM over episodes.

#[derive(Clone, Debug)]
struct Component {
    kind: FitKind,
    theta: [f64; P],
    weight: f64,
}

struct Run {
    components: Vec<Component>,
    log_likelihood: f64,
    responsibilities: Vec<Vec<f64>>,
    per_episode: Vec<Vec<f64>>,
    iterations: usize,
    converged: bool,
}

/// The E step: each episode's log-likelihood under each component, the responsibilities
/// and the total log-likelihood (log-sum-exp per episode).
fn expectation(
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

fn em(data: &Data, start: Vec<Component>, config: &FitConfig) -> Run {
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
fn combinations(kinds: &[FitKind], k: usize) -> Vec<Vec<FitKind>> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duals_differentiate_the_operations_used() {
        let x = Dual::var(0.7, 0);
        let y = Dual::var(1.3, 1);
        let f = (x * y + x / y).ln() - (Dual::c(0.0) - x).exp();
        // d/dx = (y + 1/y) / (xy + x/y) + e^-x, d/dy = (x - x/y²) / (xy + x/y).
        let s = 0.7 * 1.3 + 0.7 / 1.3;
        assert!((f.d[0] - ((1.3 + 1.0 / 1.3) / s + (-0.7f64).exp())).abs() < 1e-12);
        assert!((f.d[1] - ((0.7 - 0.7 / (1.3 * 1.3)) / s)).abs() < 1e-12);
    }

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
