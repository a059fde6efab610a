//! POMCP planning online in the simulator on Tiger: with enough simulations it beats
//! listening forever, it opens a door only after hearing the tiger more on one side (and
//! then the other door), a fixed seed gives the same episodes, and with its defaults, at
//! 1,000 simulations a step, it comes within 10% of the optimal return over 20 steps
//! (`cargo xtask compare-online` measures 94.6% on 10,000 episodes).

use std::collections::HashMap;
use std::sync::Arc;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_pomdp::{Belief, Momdp, Policy};
use tandem_sim::{BatchConfig, ModelWorld, Trace, run_batch, run_episode};
use tandem_solvers::{
    Budget, PomcpConfig, PomcpPolicy, PomcpSettings, Problem, Rollout, SolverKind, SolverSpec,
    solve,
};
use tandem_testkit::{tiger_left, tiger_optimum, tiger_value_of};

const EPISODES: u64 = 8;
const HORIZON: u32 = 15;
const SEED: u64 = 2010;

/// Tiger, as tandem-testkit writes it (the uniform start of pomdp-solve's `tiger.95.POMDP`).
fn tiger() -> Arc<Momdp> {
    Arc::new(tandem_testkit::tiger())
}

/// POMCP as the paper has it, with 20 000 simulations per decision and rollouts of 3
/// random steps: uniform random actions open a door two times in three (about -30 per
/// step), so full-length rollouts would bury the value of the belief after opening, which
/// the tree explores less, and the search would listen forever; short rollouts keep the
/// value estimates local.
fn planner(model: &Arc<Momdp>) -> PomcpPolicy {
    let mut config = PomcpConfig::for_model(model, 20_000);
    config.rollout = Rollout::Uniform;
    config.rollout_depth = 3;
    config.exploration = 110.0;
    PomcpPolicy::new(Arc::clone(model), config).unwrap()
}

fn episodes(model: &Arc<Momdp>, policy: &PomcpPolicy) -> Vec<Trace> {
    (0..EPISODES)
        .map(|i| {
            let mut world = ModelWorld::new(model);
            let (_, trace) = run_episode(&mut world, policy, SEED, i, HORIZON, true).unwrap();
            trace.unwrap()
        })
        .collect()
}

/// How many more times the tiger was heard on the left than on the right since the belief
/// was last uniform, read off the belief: b(left) = 0.85^d / (0.85^d + 0.15^d).
fn net_hears_left(p_left: f64) -> i32 {
    ((p_left / (1.0 - p_left)).ln() / (0.85f64 / 0.15).ln()).round() as i32
}

#[test]
fn pomcp_beats_listening_forever_and_opens_only_the_door_away_from_the_tiger_it_heard() {
    let model = tiger();
    let traces = episodes(&model, &planner(&model));
    let mut opened = 0;
    for trace in &traces {
        for step in &trace.steps {
            let d = net_hears_left(step.belief[0].1);
            match step.robot_action.as_str() {
                "listen" => {}
                // Heard on the right more: the tiger is likely right, so open the left door.
                "open-left" => {
                    assert!(
                        d < 0,
                        "episode {} step {}: opened left after {d}",
                        trace.episode,
                        step.t
                    );
                    opened += 1;
                }
                "open-right" => {
                    assert!(
                        d > 0,
                        "episode {} step {}: opened right after {d}",
                        trace.episode,
                        step.t
                    );
                    opened += 1;
                }
                other => panic!("unknown action {other}"),
            }
        }
    }
    assert!(
        opened >= EPISODES as usize,
        "only {opened} doors opened in {EPISODES} episodes"
    );
    // Listening forever earns -1 per step: -(1 - γ^H) / (1 - γ) over the horizon.
    let listening = -(1.0 - 0.95f64.powi(HORIZON as i32)) / 0.05;
    let mean: f64 = traces
        .iter()
        .map(|t| t.metrics.discounted_return)
        .sum::<f64>()
        / EPISODES as f64;
    assert!(
        mean > listening,
        "POMCP's mean return {mean} is not above listening's {listening}"
    );
}

#[test]
fn the_same_seed_gives_the_same_episodes() {
    let model = tiger();
    let mut config = PomcpConfig::for_model(&model, 2_000);
    config.rollout = Rollout::Uniform;
    config.rollout_depth = 3;
    config.exploration = 110.0;
    let policy = PomcpPolicy::new(Arc::clone(&model), config).unwrap();
    let actions = |traces: Vec<Trace>| -> Vec<Vec<String>> {
        traces
            .into_iter()
            .map(|t| t.steps.into_iter().map(|s| s.robot_action).collect())
            .collect()
    };
    let first = actions(episodes(&model, &policy));
    let again = actions(episodes(&model, &policy));
    assert_eq!(first, again);
    assert!(first.iter().all(|e| e.len() == HORIZON as usize));
}

#[test]
fn pomcp_with_its_defaults_acts_as_the_optimum_does_and_returns_near_its_value() {
    let optimum = tiger_optimum(20);
    // Listening until |d| reaches 2, then opening the other door.
    let listen_twice = tiger_value_of(20, &|d| match d {
        2.. => [0.0, 0.0, 1.0],
        ..=-2 => [0.0, 1.0, 0.0],
        _ => [1.0, 0.0, 0.0],
    });
    // The optimum over 20 steps by hand-checkable dynamic programming, and the value there
    // of the stationary optimal policy.
    assert!((optimum - 11.8796).abs() < 1e-3, "{optimum}");
    assert!((listen_twice - 11.6357).abs() < 1e-3, "{listen_twice}");
    let model = tiger();
    // `tandem solve tiger --solver pomcp --simulations 1000`: every other setting default.
    let spec = SolverSpec::new(SolverKind::Pomcp(PomcpSettings::new(1000)));
    let solved = solve(
        &spec,
        &Problem::new(Arc::clone(&model)),
        &Budget::unlimited(),
        |_| {},
    )
    .unwrap();
    let policy = &solved.policy;
    // Decision by decision, over 40 seeds: it listens until it heard the tiger twice more on
    // one side, never opens the tiger's door, opens the other one after twice in most
    // decisions and after three times in nearly all (after twice, opening and listening
    // once more are worth almost the same over an endless horizon, 25.1 and 24.4, so a
    // sampled search may do either).
    let mut opened = [0u32; 2];
    for seed in 0..40 {
        let act = |d: i32| {
            let b = Belief::from_raw(0, vec![tiger_left(d), 1.0 - tiger_left(d)]);
            policy.action(&b, &mut ChaCha8Rng::seed_from_u64(seed))
        };
        for d in -1..=1 {
            assert_eq!(act(d), 0, "seed {seed}: did not listen after {d}");
        }
        for (d, far) in [(2, 2), (-2, 1), (3, 2), (-3, 1)] {
            let a = act(d);
            assert!(
                a == 0 || a == far,
                "seed {seed}: opened the tiger's door after {d}"
            );
            opened[d.unsigned_abs() as usize - 2] += (a == far) as u32;
        }
    }
    assert!(opened[0] >= 40, "opened after twice in {} of 80", opened[0]);
    assert!(
        opened[1] >= 72,
        "opened after three times in {} of 80",
        opened[1]
    );
    // Over 20 steps it comes within 10% of the optimum. Its decisions depend only on the
    // belief (and the decision's own random numbers), so it is a stationary randomised
    // policy of d: its action frequencies over 40 seeds at every d it can reach, carried
    // through the same dynamic programming, give its expected return without the spread of
    // sampled episodes (cargo xtask compare-online measures 11.23 ± 0.51 on 10,000
    // episodes, 94.6% of the optimum), far above the paper's POMCP (-46.7 at 10,000
    // simulations).
    let mut frequencies: HashMap<i32, [f64; 3]> = HashMap::new();
    for d in -6..=6 {
        let mut counts = [0.0; 3];
        for seed in 0..40 {
            let b = Belief::from_raw(0, vec![tiger_left(d), 1.0 - tiger_left(d)]);
            counts[policy.action(&b, &mut ChaCha8Rng::seed_from_u64(1000 + seed))] += 1.0 / 40.0;
        }
        frequencies.insert(d, counts);
    }
    let expected = tiger_value_of(20, &|d| frequencies[&d.clamp(-6, 6)]);
    assert!(
        expected >= 0.9 * optimum,
        "its expected return {expected} against the optimum {optimum}"
    );
    // Episodes in the simulator agree with that expectation.
    let config = BatchConfig {
        episodes: 400,
        seed: 20,
        horizon: 20,
    };
    let run = run_batch(|| ModelWorld::new(&model), policy, config, &|_| {}, None).unwrap();
    let s = &run.summary.discounted_return;
    assert!(
        s.ci95[0] <= expected && expected <= s.ci95[1],
        "the simulated mean {} [{}, {}] against the expected {expected}",
        s.mean,
        s.ci95[0],
        s.ci95[1]
    );
}
