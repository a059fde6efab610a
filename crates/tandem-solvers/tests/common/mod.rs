//! Models shared by the solver tests: Tiger as `.pomdp` text, a stochastic chain with a
//! closed form, and generated sparse models.

#![allow(dead_code)]

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use tandem_pomdp::{Momdp, MomdpParts, Names, PomdpBuilder, SparseRows, parse_pomdp};
use tandem_solvers::Termination;

/// Tiger (Kaelbling, Littman & Cassandra 1998), as pomdp-solve ships it.
pub const TIGER: &str = "
discount: 0.95
values: reward
states: tiger-left tiger-right
actions: listen open-left open-right
observations: tiger-left tiger-right
start: 0.5 0.5
T:listen
identity
T:open-left
uniform
T:open-right
uniform
O:listen
0.85 0.15
0.15 0.85
O:open-left
uniform
O:open-right
uniform
R:listen : * : * : * -1
R:open-left : tiger-left : * : * -100
R:open-left : tiger-right : * : * 10
R:open-right : tiger-left : * : * 10
R:open-right : tiger-right : * : * -100
";

/// Tiger, parsed.
pub fn tiger() -> Momdp {
    parse_pomdp(TIGER).unwrap()
}

/// Tiger with another discount (a different model, for fingerprint checks).
pub fn tiger_with_discount(discount: f64) -> Momdp {
    parse_pomdp(&TIGER.replace("discount: 0.95", &format!("discount: {discount}"))).unwrap()
}

/// Converge to 1e-10: tight enough for every tolerance the tests use.
pub fn tight() -> Termination {
    Termination::new(1e-10).unwrap()
}

/// The chain 0 → 1 → 2 with 2 absorbing. Action `advance` (0) moves one step on with
/// probability 0.8 and stays with 0.2, earning 1, 2 and 3 in states 0, 1 and 2; action
/// `rest` (1) stays and earns nothing. Initial state 0.
pub fn chain(discount: f64) -> Momdp {
    let mut b = PomdpBuilder::new(
        Names::List(vec!["s0".into(), "s1".into(), "s2".into()]),
        Names::List(vec!["advance".into(), "rest".into()]),
        Names::Count(1),
        discount,
    );
    let (advance, rest) = (0, 1);
    b.transition(0, advance, 1, 0.8)
        .transition(0, advance, 0, 0.2);
    b.transition(1, advance, 2, 0.8)
        .transition(1, advance, 1, 0.2);
    b.transition(2, advance, 2, 1.0);
    for s in 0..3 {
        b.transition(s, rest, s, 1.0);
        b.reward(s, advance, (s + 1) as f64);
    }
    b.initial(0, 1.0);
    b.build().unwrap()
}

/// A random sparse flat model: `successors` distinct successors per row, with random
/// weights and rewards in [-10, 10), from a seeded RNG.
pub fn random_sparse(
    seed: u64,
    states: usize,
    actions: usize,
    successors: usize,
    discount: f64,
) -> Momdp {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut transitions =
        SparseRows::with_capacity(states * actions, states * actions * successors);
    let mut rewards = Vec::with_capacity(states * actions);
    let mut cols: Vec<u32> = Vec::with_capacity(successors);
    for _ in 0..states {
        for _ in 0..actions {
            cols.clear();
            while cols.len() < successors.min(states) {
                let c = (rng.next_u64() % states as u64) as u32;
                if !cols.contains(&c) {
                    cols.push(c);
                }
            }
            cols.sort_unstable();
            let weights: Vec<f64> = cols
                .iter()
                .map(|_| 1.0 + (rng.next_u64() % 7) as f64)
                .collect();
            let total: f64 = weights.iter().sum();
            for (&c, w) in cols.iter().zip(&weights) {
                transitions.push(c, w / total);
            }
            transitions.end_row();
            rewards.push((rng.next_u64() % 2000) as f64 / 100.0 - 10.0);
        }
    }
    Momdp::from_parts(MomdpParts {
        discount,
        states: Names::Count(states),
        actions: Names::Count(actions),
        observations: Names::Count(1),
        observed: Names::Count(1),
        observed_start: vec![0, states],
        transitions,
        observation_rows: SparseRows::new(),
        rewards,
        initial: vec![(0, 1.0)],
    })
    .unwrap()
}

/// The largest |(BV)(s) - V(s)| over the states of `model`, computed directly from the
/// model's rows (not through the solver's code).
pub fn bellman_error(model: &Momdp, v: &[f64]) -> f64 {
    let mut worst = 0.0f64;
    for s in 0..model.num_states() {
        let best = (0..model.num_actions())
            .map(|a| {
                let (next, probs) = model.successors(s, a);
                let future: f64 = next
                    .iter()
                    .zip(probs)
                    .map(|(&n, &p)| p * v[n as usize])
                    .sum();
                model.reward(s, a) + model.discount() * future
            })
            .fold(f64::NEG_INFINITY, f64::max);
        worst = worst.max((best - v[s]).abs());
    }
    worst
}

/// A seeded RNG for calling policies (which ignore it here).
pub fn rng() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(7)
}
