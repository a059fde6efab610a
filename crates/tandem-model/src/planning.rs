//! The domain for online planners, without enumeration: [`DomainPlanner`] implements
//! `tandem_pomdp::OnlineModel` on the generative model ([`Generative`]), with a heuristic
//! value from a relaxation of the mission ([`Relaxation`]) and the greedy robot's action
//! ([`crate::greedy`]) as its default action.
//!
//! # Numbering
//!
//! An observed part x is numbered by its packed 64-bit value ([`Observed::key`]) and a
//! belief lists the hidden values of [`Generative`]'s numbering: with one human type the
//! intention labels `0..=k` ([`Intention::label`]: objects by index, then `none`), so a
//! `tandem_pomdp::Belief` over this model is `(x.key(), [b(0), ..., b(k)])` with zeros on
//! the labels x does not allow; with T types (`[[human_types]]`), T (k + 1) values, value
//! `t (k + 1) + label` being type t with that intention. This needs a 64-bit `usize`: the
//! model exists on 64-bit targets only.
//!
//! # The relaxation
//!
//! The value of a belief is estimated as if the mission were a schedule of deliveries
//! without conflicts: each agent carries its load to the box, then the agents take the
//! floor objects one at a time, whoever is free first taking the next (list scheduling over
//! shortest-path distances, [`Domain::distance`]):
//!
//! - the robot takes the object with the shortest round trip, `d(robot, o) + d(o, box)`;
//! - the human first finishes its intention g (the belief's weight on g), then takes the
//!   object nearest to it, as the model's redraw favours; a human with the intention `none`
//!   starts only after the expected wait for a redraw, `1 / switch` steps;
//! - the human moves at the model's speed: a Boltzmann human of rationality β on a grid
//!   makes net progress `(1 - 3 e^(-2β)) / (1 + e^(-β) + 3 e^(-2β))` cells a step towards
//!   its goal (one move closer, the wait, three moves away), 0.79 at the default β = 2, so
//!   its distances are stretched by the inverse.
//!
//! Each delivery at step t earns `deliver · γ^(t - 1)` and the last one also
//! `complete · γ^(t - 1)`; the estimate at a belief is the expectation over its intentions.
//! With human types the relaxation values an intention alike for every type (the pace is
//! that of the scenario's `[human_model]`): it is a guess for the leaves, and the search
//! above them steps each type by its own form.
//! Conflicts are left to the search, which sees them in the exact step; the relaxation is a
//! cheap, informed guess of what follows, computed in time quadratic in the floor objects.

use rand::Rng;
use tandem_pomdp::hash::Checksum64;
use tandem_pomdp::online::{Outcomes, Particle, ParticleStep, SparseBelief};
use tandem_pomdp::{Belief, OnlineModel, sample_weighted};

use crate::domain::Domain;
use crate::generative::{Generative, State, Successors};
use crate::greedy::greedy_action;
use crate::limits::{HiddenDist, MAX_HIDDEN, MAX_LABELS, MAX_OBJECTS};
use crate::state::{Intention, Observed};

/// The conflict-free relaxation of the mission that values beliefs (see the module docs).
#[derive(Clone, Debug)]
pub struct Relaxation {
    gamma: f64,
    deliver: f64,
    complete: f64,
    /// How many steps the human takes per cell of distance (infinite if it never gets
    /// anywhere).
    human_pace: f64,
    /// The steps before a human with the intention `none` starts on an object.
    idle_wait: f64,
    /// d(object i, box).
    to_box: Vec<f64>,
    /// γ^n for n below its length, so that the hot loop never calls `powf`.
    powers: Vec<f64>,
}

/// The most steps a relaxation waits for a human with no intention: beyond this the human
/// is as good as absent for discounted values.
const MAX_IDLE_WAIT: f64 = 1e6;

/// The powers of γ kept in a table.
const POWERS: usize = 4096;

/// Intentions of a belief with less probability than this are left out of its value (the
/// others reweighted): they change it by less than their weight times the value's range,
/// and skipping them makes a leaf of a spread belief over many objects several times
/// cheaper.
const NEGLIGIBLE: f64 = 1e-3;

impl Relaxation {
    /// The relaxation of a domain.
    pub fn new(domain: &Domain) -> Relaxation {
        let s = domain.scenario();
        let beta = s.human_model.rationality;
        let (toward, wait, away) = (1.0, (-beta).exp(), 3.0 * (-2.0 * beta).exp());
        let progress = (toward - away) / (toward + wait + away);
        let human_pace = if progress > 1e-6 {
            1.0 / progress
        } else {
            f64::INFINITY
        };
        let switch = s.human_model.switch;
        let idle_wait = if switch > 0.0 {
            (1.0 / switch).min(MAX_IDLE_WAIT)
        } else {
            MAX_IDLE_WAIT
        };
        let k = domain.objects();
        let powers = (0..POWERS)
            .scan(1.0, |g, _| {
                let v = *g;
                *g *= s.discount;
                Some(v)
            })
            .collect();
        Relaxation {
            powers,
            gamma: s.discount,
            deliver: s.rewards.deliver,
            complete: s.rewards.complete,
            human_pace,
            idle_wait,
            to_box: (0..k)
                .map(|i| distance(domain, k, domain.object_cell(i)))
                .collect(),
        }
    }

    /// The value of x when the human's intention is g (see the module docs).
    pub fn value(&self, domain: &Domain, x: Observed, g: Intention) -> f64 {
        let k = domain.objects();
        let box_cell = domain.box_cell();
        let mut deliveries = [0.0f64; MAX_OBJECTS];
        let mut n = 0;
        let mut remaining = x.floor_mask(k);
        // The robot: free at `tr` on `pr`.
        let (mut tr, mut pr) = (0.0, x.robot());
        if x.robot_load(k).is_some() {
            tr = distance(domain, k, x.robot());
            pr = box_cell;
            deliveries[n] = tr;
            n += 1;
        }
        // The human: free at `th` on `ph`, its intention first.
        let (mut th, mut ph) = (0.0, x.human());
        if x.human_load(k).is_some() {
            th = distance(domain, k, x.human()) * self.human_pace;
            ph = box_cell;
            deliveries[n] = th;
            n += 1;
        } else {
            match g {
                Intention::Object(i) if remaining & (1 << i) != 0 => {
                    let i = i as usize;
                    remaining &= !(1 << i);
                    th = (domain.distance(i, ph) as f64 + self.to_box[i]) * self.human_pace;
                    ph = box_cell;
                    deliveries[n] = th;
                    n += 1;
                }
                Intention::None => th = self.idle_wait,
                Intention::Object(_) => {}
            }
        }
        while remaining != 0 {
            let robot_first = tr <= th || !self.human_pace.is_finite();
            let mut best = u32::MAX;
            let mut pick = 0;
            let mut bits = remaining;
            while bits != 0 {
                let o = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let cost = if robot_first {
                    domain.distance(o, pr).saturating_add(self.to_box[o] as u32)
                } else {
                    domain.distance(o, ph)
                };
                if cost < best {
                    best = cost;
                    pick = o;
                }
            }
            remaining &= !(1 << pick);
            if robot_first {
                tr += domain.distance(pick, pr) as f64 + self.to_box[pick];
                pr = box_cell;
                deliveries[n] = tr;
            } else {
                th += (domain.distance(pick, ph) as f64 + self.to_box[pick]) * self.human_pace;
                ph = box_cell;
                deliveries[n] = th;
            }
            n += 1;
        }
        let mut value = 0.0;
        let mut last: f64 = 0.0;
        for &t in &deliveries[..n] {
            value += self.deliver * self.discount_at(t);
            last = last.max(t);
        }
        if n > 0 {
            value += self.complete * self.discount_at(last);
        }
        value
    }

    /// γ^(t - 1) for a delivery at step t (rounded to a whole step; 0 if never).
    #[inline]
    fn discount_at(&self, t: f64) -> f64 {
        if !t.is_finite() {
            return 0.0;
        }
        let n = (t - 1.0).round().max(0.0);
        match self.powers.get(n as usize) {
            Some(&g) => g,
            None => self.gamma.powf(n),
        }
    }

    /// The expected value over a belief's hidden values (`idx` with weights `p`; with
    /// types, value h has the intention of label h mod (k + 1)).
    pub fn belief_value(&self, domain: &Domain, x: Observed, idx: &[u32], p: &[f64]) -> f64 {
        let k = domain.objects();
        let label = |h: u32| Intention::from_label(h as usize % (k + 1), k);
        let (mut v, mut mass) = (0.0, 0.0);
        for (&h, &q) in idx.iter().zip(p) {
            if q >= NEGLIGIBLE {
                v += q * self.value(domain, x, label(h));
                mass += q;
            }
        }
        if mass > 0.0 {
            return v / mass;
        }
        // Every intention is negligible (a belief spread over more than a thousand labels
        // cannot happen here, but a caller's belief might be): weigh them all.
        idx.iter()
            .zip(p)
            .map(|(&h, &q)| q * self.value(domain, x, label(h)))
            .sum()
    }
}

/// d(c, box) as a float.
fn distance(domain: &Domain, k: usize, c: u16) -> f64 {
    domain.distance(k, c) as f64
}

/// The arranging-objects domain as an online model (see the module docs): the exact
/// belief-space step of [`Generative::successors`], the relaxation's values and the greedy
/// robot's actions. Building it enumerates nothing: `grid-20-k12` takes microseconds.
#[derive(Clone, Debug)]
pub struct DomainPlanner {
    generative: Generative,
    relaxation: Relaxation,
    fingerprint: u64,
    reward_range: (f64, f64),
}

impl DomainPlanner {
    /// The planner's model of a domain.
    pub fn new(generative: Generative) -> DomainPlanner {
        let relaxation = Relaxation::new(generative.domain());
        let scenario = generative.domain().scenario();
        // Everything but the name: `paper` and `grid-5` are one model.
        let mut unnamed = scenario.clone();
        unnamed.name.clear();
        let mut h = Checksum64::new();
        h.write_bytes(b"tandem-model generative domain, version 1\n");
        h.write_bytes(unnamed.to_toml().as_bytes());
        let r = &scenario.rewards;
        let constants = [
            r.deliver,
            r.deliver,
            r.complete,
            r.bump,
            r.collision,
            r.human_blocked,
            r.took_intended,
        ];
        let lo: f64 = constants.iter().filter(|&&c| c < 0.0).sum();
        let hi: f64 = constants.iter().filter(|&&c| c > 0.0).sum();
        DomainPlanner {
            generative,
            relaxation,
            fingerprint: h.finish(),
            reward_range: (lo, hi),
        }
    }

    /// The generative model.
    pub fn generative(&self) -> &Generative {
        &self.generative
    }

    /// The relaxation that values beliefs.
    pub fn relaxation(&self) -> &Relaxation {
        &self.relaxation
    }

    /// The belief of the initial state, in this model's numbering.
    pub fn initial_belief(&self) -> Belief {
        let (x, b) = self.generative.initial();
        belief_of(x, &b, self.generative.hidden_len())
    }

    fn domain(&self) -> &Domain {
        self.generative.domain()
    }
}

/// x as this model numbers it.
#[inline]
fn observed_of(code: usize) -> Observed {
    Observed::from_key(code as u64)
}

/// A belief over the first `len` hidden values at x ([`Generative::hidden_len`]: k + 1
/// labels with one type), in the planner's numbering.
pub fn belief_of(x: Observed, b: &HiddenDist, len: usize) -> Belief {
    Belief::from_raw(x.key() as usize, b[..len].to_vec())
}

/// The distribution of a sparse belief over hidden values.
#[inline]
fn dense(b: SparseBelief<'_>) -> HiddenDist {
    let mut d = [0.0; MAX_HIDDEN];
    for (i, q) in b.iter() {
        d[i as usize] = q;
    }
    d
}

/// The intention label of largest probability (the first of equals), summed over the
/// types, if there is any mass; hidden value h has label h mod `labels`.
fn most_likely(idx: &[u32], p: &[f64], labels: usize) -> Option<usize> {
    if idx.iter().all(|&h| (h as usize) < labels) {
        // One type: the labels themselves, without a pass to sum.
        let mut best: Option<(usize, f64)> = None;
        for (&i, &q) in idx.iter().zip(p) {
            if best.is_none_or(|(_, b)| q > b) {
                best = Some((i as usize, q));
            }
        }
        return best.map(|(i, _)| i);
    }
    let mut marginal = [0.0; MAX_LABELS];
    for (&h, &q) in idx.iter().zip(p) {
        marginal[h as usize % labels] += q;
    }
    let mut best: Option<(usize, f64)> = None;
    for (i, &q) in marginal[..labels].iter().enumerate() {
        if q > 0.0 && best.is_none_or(|(_, b)| q > b) {
            best = Some((i, q));
        }
    }
    best.map(|(i, _)| i)
}

impl OnlineModel for DomainPlanner {
    fn num_actions(&self) -> usize {
        crate::build::ACTIONS
    }

    fn discount(&self) -> f64 {
        self.domain().scenario().discount
    }

    fn reward_range(&self) -> (f64, f64) {
        self.reward_range
    }

    fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    fn initial_beliefs(&self) -> Vec<(f64, Belief)> {
        vec![(1.0, self.initial_belief())]
    }

    fn hidden_len(&self, _observed: usize) -> usize {
        self.generative.hidden_len()
    }

    fn is_terminal(&self, b: SparseBelief<'_>) -> bool {
        self.generative.is_terminal(observed_of(b.observed))
    }

    fn outcomes(&self, b: SparseBelief<'_>, a: usize, out: &mut Outcomes) {
        let mut next = Successors::new();
        self.generative.successors(
            observed_of(b.observed),
            &dense(b),
            crate::state::Action::from_index(a),
            &mut next,
        );
        out.reset(next.expected_reward());
        let n = self.generative.hidden_len();
        for s in &next {
            let posterior = s.belief[..n]
                .iter()
                .enumerate()
                .filter(|&(_, &q)| q > 0.0)
                .map(|(i, &q)| (i as u32, q));
            out.push(s.next.key() as usize, 0, s.prob, posterior);
        }
    }

    fn leaf_value(&self, b: SparseBelief<'_>) -> f64 {
        self.relaxation
            .belief_value(self.domain(), observed_of(b.observed), b.idx, b.p)
    }

    fn default_action(&self, b: SparseBelief<'_>) -> usize {
        let k = self.generative.objects();
        let avoid = most_likely(b.idx, b.p, k + 1).filter(|&g| g < k);
        greedy_action(self.domain(), observed_of(b.observed), avoid).index()
    }

    fn sample_particle(&self, b: SparseBelief<'_>, rng: &mut dyn Rng) -> Particle {
        let total: f64 = b.p.iter().sum();
        Particle {
            observed: b.observed,
            hidden: b.idx[sample_weighted(rng, b.p, total)],
        }
    }

    fn step_particle(&self, s: Particle, a: usize, rng: &mut dyn Rng) -> ParticleStep {
        // The type never changes: it rides along in the hidden value.
        let (t, y) = self.generative.hidden_value(s.hidden as usize);
        let state = State {
            x: observed_of(s.observed),
            y,
        };
        let step = self
            .generative
            .sample_as(t, state, crate::state::Action::from_index(a), rng);
        ParticleStep {
            next: Particle {
                observed: step.next.x.key() as usize,
                hidden: self.generative.hidden_index(t, step.next.y) as u32,
            },
            observation: 0,
            reward: step.reward,
        }
    }

    fn particle_is_terminal(&self, s: Particle) -> bool {
        self.generative.is_terminal(observed_of(s.observed))
    }

    fn particle_value(&self, s: Particle) -> f64 {
        let (_, g) = self.generative.hidden_value(s.hidden as usize);
        self.relaxation
            .value(self.domain(), observed_of(s.observed), g)
    }

    fn particle_action(&self, s: Particle) -> usize {
        let k = self.generative.objects();
        let label = s.hidden as usize % (k + 1);
        greedy_action(
            self.domain(),
            observed_of(s.observed),
            (label < k).then_some(label),
        )
        .index()
    }
}
