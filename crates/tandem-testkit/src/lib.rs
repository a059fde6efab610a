//! What tandem's tests share, in every crate: Tiger (with its values by dynamic
//! programming) and the other hand-written models, and the standard benchmark files with
//! their published values.
//!
//! The benchmark `.pomdp` problems live outside the repository, in `../shared/pomdp/` beside
//! the clone (or wherever `TANDEM_SHARED_POMDP` points). Tests that need them call
//! [`shared_pomdp`] or [`shared_pomdp_dir`]: when the directory is absent they skip, and a
//! `SKIPPED` line (once per test binary, written past the harness's output capture) shows
//! in `cargo test`'s output; under CI (`CI` set) a missing directory is a failure, so that
//! the checks against published values can never pass silently there.

pub mod sarsop;
#[cfg(feature = "solvers")]
pub mod solving;

use std::collections::HashMap;
use std::path::PathBuf;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use tandem_pomdp::{Momdp, MomdpParts, Names, PomdpBuilder, SparseRows, parse_pomdp};

/// Tiger (Kaelbling, Littman & Cassandra 1998) in the `.pomdp` format: our own writing of the
/// textbook problem (uniform start, which the format gives when `start:` is absent).
pub const TIGER: &str = "discount: 0.95
values: reward
states: tiger-left tiger-right
actions: listen open-left open-right
observations: tiger-left tiger-right
T: listen identity
T: open-left uniform
T: open-right uniform
O: listen 0.85 0.15 0.15 0.85
O: open-left uniform
O: open-right uniform
R: listen : * : * : * -1
R: open-left : tiger-left : * : * -100
R: open-left : tiger-right : * : * 10
R: open-right : tiger-left : * : * 10
R: open-right : tiger-right : * : * -100
";

/// Tiger, parsed.
pub fn tiger() -> Momdp {
    parse_pomdp(TIGER).expect("Tiger parses")
}

/// Tiger's belief in the tiger on the left after `d` more hears on the left than on the
/// right, from the uniform belief: 0.85^d / (0.85^d + 0.15^d), written for both signs of d.
pub fn tiger_left(d: i32) -> f64 {
    let (a, b) = (0.85f64.powi(d.abs()), 0.15f64.powi(d.abs()));
    if d >= 0 { a / (a + b) } else { b / (a + b) }
}

/// Tiger's optimal value over `steps` steps from its uniform belief ([`tiger_value_of`]
/// taking the best action at every belief).
pub fn tiger_optimum(steps: u32) -> f64 {
    tiger_dp(steps, &|_, q| q[0].max(q[1]).max(q[2]))
}

/// Tiger's value over `steps` steps from its uniform belief of the stationary randomised
/// policy that takes action a (0 listen, 1 open-left, 2 open-right) with probability
/// `policy(d)[a]` after `d` net hears on the left (a deterministic policy is a one-hot row).
pub fn tiger_value_of(steps: u32, policy: &dyn Fn(i32) -> [f64; 3]) -> f64 {
    tiger_dp(steps, &|d, q| {
        let p = policy(d);
        p[0] * q[0] + p[1] * q[1] + p[2] * q[2]
    })
}

/// Dynamic programming over (steps left, net hears on the left d), the beliefs Tiger can
/// reach from the uniform one: `value(d, q)` turns the three actions' values q at d (each
/// its reward plus the discounted value after it) into the belief's value.
fn tiger_dp(steps: u32, value: &dyn Fn(i32, [f64; 3]) -> f64) -> f64 {
    fn go(
        t: u32,
        d: i32,
        value: &dyn Fn(i32, [f64; 3]) -> f64,
        memo: &mut HashMap<(u32, i32), f64>,
    ) -> f64 {
        if t == 0 {
            return 0.0;
        }
        if let Some(&v) = memo.get(&(t, d)) {
            return v;
        }
        let left = tiger_left(d);
        let hear_left = 0.85 * left + 0.15 * (1.0 - left);
        let listen = -1.0
            + 0.95
                * (hear_left * go(t - 1, d + 1, value, memo)
                    + (1.0 - hear_left) * go(t - 1, d - 1, value, memo));
        let reset = 0.95 * go(t - 1, 0, value, memo);
        let open_left = -100.0 * left + 10.0 * (1.0 - left) + reset;
        let open_right = 10.0 * left - 100.0 * (1.0 - left) + reset;
        let v = value(d, [listen, open_left, open_right]);
        memo.insert((t, d), v);
        v
    }
    go(steps, 0, value, &mut HashMap::new())
}

/// Tiger with another discount (a different model, for fingerprint checks).
pub fn tiger_with_discount(discount: f64) -> Momdp {
    parse_pomdp(&TIGER.replace("discount: 0.95", &format!("discount: {discount}")))
        .expect("Tiger parses")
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
    flat_mdp(discount, actions, transitions, rewards)
}

/// A flat, fully observed model (one observed part, one observation) from its rows: row
/// `s * actions + a` of `transitions` and `rewards` is (s, a); initial state 0.
///
/// # Panics
/// If the rows do not make a valid model.
pub fn flat_mdp(
    discount: f64,
    actions: usize,
    transitions: SparseRows,
    rewards: Vec<f64>,
) -> Momdp {
    let states = rewards.len() / actions;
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

/// The directory holding the shared `.pomdp` benchmarks, if it exists.
///
/// # Panics
///
/// Under CI (the `CI` variable set) when the directory is absent: there the benchmark checks
/// must run.
pub fn shared_pomdp_dir() -> Option<PathBuf> {
    shared_dir(
        "TANDEM_SHARED_POMDP",
        "pomdp",
        "the shared benchmark problems",
    )
}

/// The path of one shared benchmark file, or `None` (with a note on stderr that the calling
/// test skips) when the shared directory is absent; see [`shared_pomdp_dir`].
pub fn shared_pomdp(file: &str) -> Option<PathBuf> {
    shared_pomdp_dir().map(|dir| dir.join(file))
}

/// The directory of the files SARSOP itself wrote (`../shared/sarsop/`, or
/// `TANDEM_SHARED_SARSOP`; its README says what SARSOP reported for each), with the same
/// rule as [`shared_pomdp_dir`]: `None` and a `SKIPPED` line when absent, a panic under CI.
pub fn shared_sarsop_dir() -> Option<PathBuf> {
    shared_dir(
        "TANDEM_SHARED_SARSOP",
        "sarsop",
        "the files written by SARSOP",
    )
}

/// The path of one file written by SARSOP, or `None` when the directory is absent; see
/// [`shared_sarsop_dir`].
pub fn shared_sarsop(file: &str) -> Option<PathBuf> {
    shared_sarsop_dir().map(|dir| dir.join(file))
}

/// `../shared/{name}` beside the clone (or `$var`), if it is a directory.
///
/// # Panics
///
/// Under CI (the `CI` variable set) when the directory is absent.
fn shared_dir(var: &str, name: &str, what: &str) -> Option<PathBuf> {
    let dir = match std::env::var_os(var) {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared")
            .join(name),
    };
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI is set but {what} are not at {} (set {var} to their directory)",
        dir.display()
    );
    // Once per test binary and directory, and past the harness's capture of `eprintln!`
    // (which it shows only for failing tests): a direct write to stderr appears in `cargo
    // test`'s output beside the summary, so a skip is never silent.
    static ANNOUNCED: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let mut announced = ANNOUNCED.lock().unwrap_or_else(|e| e.into_inner());
    if !announced.iter().any(|v| v == var) {
        announced.push(var.to_string());
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED: the tests that need {what} skip them: they are not at {} (set {var} to \
             their directory; under CI this fails)",
            dir.display()
        );
    }
    None
}

/// The shared benchmark files with their reference values (from `../shared/pomdp/README.md`).
pub struct Reference {
    /// The file name.
    pub file: &'static str,
    /// States, actions, observations.
    pub sizes: (usize, usize, usize),
    /// The discount.
    pub discount: f64,
    /// QMDP V(b0), where listed.
    pub qmdp: Option<f64>,
    /// Fast informed bound V(b0), where listed.
    pub fib: Option<f64>,
    /// The best blind policy's value, where listed.
    pub blind: Option<f64>,
    /// The optimal value, where listed.
    pub optimal: Option<f64>,
}

/// Every shared benchmark file.
pub const REFERENCES: &[Reference] = &[
    Reference {
        file: "tiger.95.POMDP",
        sizes: (2, 3, 2),
        discount: 0.95,
        qmdp: Some(189.0),
        fib: Some(87.1795),
        blind: Some(-20.0),
        optimal: Some(19.37),
    },
    Reference {
        file: "Tiger.pomdp",
        sizes: (2, 3, 2),
        discount: 0.95,
        qmdp: None,
        fib: None,
        blind: None,
        optimal: Some(19.37),
    },
    Reference {
        file: "tiger.aaai.POMDP",
        sizes: (2, 3, 2),
        discount: 0.75,
        qmdp: Some(29.0),
        fib: Some(14.8571),
        blind: Some(-4.0),
        optimal: None,
    },
    Reference {
        file: "1d.POMDP",
        sizes: (4, 2, 2),
        discount: 0.75,
        qmdp: Some(1.6452),
        fib: Some(1.4706),
        blind: Some(0.8140),
        optimal: None,
    },
    Reference {
        file: "4x3.95.POMDP",
        sizes: (11, 4, 6),
        discount: 0.95,
        qmdp: Some(2.3330),
        fib: Some(2.1119),
        blind: Some(-0.5891),
        optimal: None,
    },
    Reference {
        file: "shuttle.95.POMDP",
        sizes: (8, 3, 5),
        discount: 0.95,
        qmdp: Some(32.8897),
        fib: Some(32.8897),
        blind: Some(0.0),
        optimal: None,
    },
    Reference {
        file: "concert.POMDP",
        sizes: (2, 3, 2),
        discount: 1.0,
        qmdp: None,
        fib: None,
        blind: None,
        optimal: None,
    },
    Reference {
        file: "Hallway.pomdp",
        sizes: (60, 5, 21),
        discount: 0.95,
        qmdp: Some(1.4590),
        fib: Some(1.2894),
        blind: Some(0.0472),
        optimal: None,
    },
    Reference {
        file: "RockSample_4_4.pomdp",
        sizes: (257, 9, 2),
        discount: 0.95,
        qmdp: Some(22.4101),
        fib: Some(22.4101),
        blind: Some(8.5738),
        optimal: Some(17.92),
    },
    Reference {
        file: "RockSample_5_5.pomdp",
        sizes: (801, 10, 2),
        discount: 0.95,
        qmdp: Some(24.1538),
        fib: Some(24.1538),
        blind: Some(8.1451),
        optimal: None,
    },
];
