//! The `.pomdpx` format: hand-written files that load equal to their `.pomdp` (or
//! hand-built MOMDP) twins, the writer's round trips, the shared benchmark files through
//! the writer and back, and every class of bad input with its message.

use std::path::PathBuf;

use proptest::prelude::*;
use tandem_pomdp::format::ParseOptions;
use tandem_pomdp::format::pomdpx::{parse_pomdpx_bytes, parse_pomdpx_with};
use tandem_pomdp::{
    Belief, Momdp, Names, PomdpBuilder, parse_pomdp, parse_pomdpx, to_pomdpx_string,
};

/// Tiger in the `.pomdp` format.
const TIGER_POMDP: &str = tandem_testkit::TIGER;

/// Tiger in the `.pomdpx` format, written by hand in the style of SARSOP's examples, using
/// `-`, `*`, `identity` and `uniform`.
const TIGER_POMDPX: &str = r#"<?xml version="1.0" encoding="ISO-8859-1"?>
<pomdpx version="0.1" id="tigerproblem"
        xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
        xsi:noNamespaceSchemaLocation="pomdpx.xsd">
  <Description>The tiger problem (Kaelbling, Littman and Cassandra, 1998).</Description>
  <Discount>0.95</Discount>
  <Variable>
    <StateVar vnamePrev="tiger_0" vnameCurr="tiger_1" fullyObs="false">
      <ValueEnum>tiger-left tiger-right</ValueEnum>
    </StateVar>
    <ObsVar vname="obs_sensor">
      <ValueEnum>tiger-left tiger-right</ValueEnum>
    </ObsVar>
    <ActionVar vname="action_agent">
      <ValueEnum>listen open-left open-right</ValueEnum>
    </ActionVar>
    <RewardVar vname="reward_agent"/>
  </Variable>
  <InitialStateBelief>
    <CondProb>
      <Var>tiger_0</Var>
      <Parent>null</Parent>
      <Parameter type="TBL">
        <Entry><Instance>-</Instance><ProbTable>uniform</ProbTable></Entry>
      </Parameter>
    </CondProb>
  </InitialStateBelief>
  <StateTransitionFunction>
    <CondProb>
      <Var>tiger_1</Var>
      <Parent>action_agent tiger_0</Parent>
      <Parameter type="TBL">
        <Entry><Instance>listen - -</Instance><ProbTable>identity</ProbTable></Entry>
        <Entry><Instance>open-left * -</Instance><ProbTable>0.5 0.5</ProbTable></Entry>
        <Entry><Instance>open-right * -</Instance><ProbTable>uniform</ProbTable></Entry>
      </Parameter>
    </CondProb>
  </StateTransitionFunction>
  <ObsFunction>
    <CondProb>
      <Var>obs_sensor</Var>
      <Parent>action_agent tiger_1</Parent>
      <Parameter type="TBL">
        <Entry><Instance>listen - -</Instance><ProbTable>0.85 0.15 0.15 0.85</ProbTable></Entry>
        <Entry><Instance>open-left * *</Instance><ProbTable>0.5</ProbTable></Entry>
        <Entry><Instance>open-right * -</Instance><ProbTable>0.5 0.5</ProbTable></Entry>
      </Parameter>
    </CondProb>
  </ObsFunction>
  <RewardFunction>
    <Func>
      <Var>reward_agent</Var>
      <Parent>action_agent tiger_0</Parent>
      <Parameter type="TBL">
        <Entry><Instance>listen *</Instance><ValueTable>-1</ValueTable></Entry>
        <Entry><Instance>open-left -</Instance><ValueTable>-100 10</ValueTable></Entry>
        <Entry><Instance>open-right -</Instance><ValueTable>10 -100</ValueTable></Entry>
      </Parameter>
    </Func>
  </RewardFunction>
</pomdpx>
"#;

/// A small factored model: a robot at `left` or `right` (fully observed) and a treasure at
/// `a` or `b` (hidden), declared hidden first so that SARSOP's order (observed first) is
/// exercised. The treasure's next value depends on the robot's next position (digging on the
/// left scatters it), a sensor beeps more often where the treasure is, and three reward
/// functions are summed, one of them on the robot's next position (taken in expectation).
const TREASURE_POMDPX: &str = r#"<?xml version="1.0"?>
<pomdpx version="1.0" id="treasure">
  <Discount>0.9</Discount>
  <Variable>
    <StateVar vnamePrev="treasure_0" vnameCurr="treasure_1">
      <ValueEnum>a b</ValueEnum>
    </StateVar>
    <StateVar vnamePrev="robot_0" vnameCurr="robot_1" fullyObs="true">
      <ValueEnum>left right</ValueEnum>
    </StateVar>
    <ObsVar vname="sensor"><ValueEnum>beep quiet</ValueEnum></ObsVar>
    <ActionVar vname="act"><ValueEnum>move stay dig</ValueEnum></ActionVar>
    <RewardVar vname="reward_dig"/>
    <RewardVar vname="reward_move"/>
    <RewardVar vname="reward_arrive"/>
  </Variable>
  <InitialStateBelief>
    <CondProb><Var>robot_0</Var><Parent>null</Parent>
      <Parameter><Entry><Instance>-</Instance><ProbTable>1 0</ProbTable></Entry></Parameter>
    </CondProb>
    <CondProb><Var>treasure_0</Var><Parent>null</Parent>
      <Parameter><Entry><Instance>-</Instance><ProbTable>uniform</ProbTable></Entry></Parameter>
    </CondProb>
  </InitialStateBelief>
  <StateTransitionFunction>
    <CondProb><Var>treasure_1</Var><Parent>act treasure_0 robot_1</Parent>
      <Parameter type="TBL">
        <Entry><Instance>* - * -</Instance><ProbTable>identity</ProbTable></Entry>
        <Entry><Instance>dig * left -</Instance><ProbTable>uniform</ProbTable></Entry>
      </Parameter>
    </CondProb>
    <CondProb><Var>robot_1</Var><Parent>act robot_0</Parent>
      <Parameter type="TBL">
        <Entry><Instance>move - -</Instance><ProbTable>0.1 0.9 0.9 0.1</ProbTable></Entry>
        <Entry><Instance>stay - -</Instance><ProbTable>identity</ProbTable></Entry>
        <Entry><Instance>dig - -</Instance><ProbTable>identity</ProbTable></Entry>
      </Parameter>
    </CondProb>
  </StateTransitionFunction>
  <ObsFunction>
    <CondProb><Var>sensor</Var><Parent>act robot_1 treasure_1</Parent>
      <Parameter type="TBL">
        <Entry><Instance>* * * quiet</Instance><ProbTable>0.7</ProbTable></Entry>
        <Entry><Instance>* * * beep</Instance><ProbTable>0.3</ProbTable></Entry>
        <Entry><Instance>* left a -</Instance><ProbTable>0.8 0.2</ProbTable></Entry>
        <Entry><Instance>* right b -</Instance><ProbTable>0.8 0.2</ProbTable></Entry>
      </Parameter>
    </CondProb>
  </ObsFunction>
  <RewardFunction>
    <Func><Var>reward_dig</Var><Parent>act robot_0 treasure_0</Parent>
      <Parameter type="TBL">
        <Entry><Instance>dig * *</Instance><ValueTable>-5</ValueTable></Entry>
        <Entry><Instance>dig left a</Instance><ValueTable>10</ValueTable></Entry>
        <Entry><Instance>dig right b</Instance><ValueTable>10</ValueTable></Entry>
      </Parameter>
    </Func>
    <Func><Var>reward_move</Var><Parent>act</Parent>
      <Parameter type="TBL">
        <Entry><Instance>move</Instance><ValueTable>-1</ValueTable></Entry>
      </Parameter>
    </Func>
    <Func><Var>reward_arrive</Var><Parent>robot_1</Parent>
      <Parameter type="TBL">
        <Entry><Instance>right</Instance><ValueTable>2</ValueTable></Entry>
      </Parameter>
    </Func>
  </RewardFunction>
</pomdpx>
"#;

fn names(v: &[&str]) -> Names {
    Names::List(v.iter().map(|s| s.to_string()).collect())
}

/// The treasure model built entry by entry: states (x, y) numbered x * 2 + y.
pub(crate) fn treasure_by_hand() -> Momdp {
    let mut b = PomdpBuilder::new(
        names(&["left-a", "left-b", "right-a", "right-b"]),
        names(&["move", "stay", "dig"]),
        names(&["beep", "quiet"]),
        0.9,
    )
    .observed_parts(names(&["left", "right"]), vec![0, 2, 4]);
    let (mv, stay, dig) = (0, 1, 2);
    let s = |x: usize, y: usize| x * 2 + y;
    for x in 0..2 {
        for y in 0..2 {
            b.transition(s(x, y), mv, s(x, y), 0.1);
            b.transition(s(x, y), mv, s(1 - x, y), 0.9);
            b.transition(s(x, y), stay, s(x, y), 1.0);
            if x == 0 {
                b.transition(s(x, y), dig, s(0, 0), 0.5);
                b.transition(s(x, y), dig, s(0, 1), 0.5);
            } else {
                b.transition(s(x, y), dig, s(x, y), 1.0);
            }
            let beep = if x == y { 0.8 } else { 0.3 };
            for a in 0..3 {
                b.observation(a, s(x, y), 0, beep);
                b.observation(a, s(x, y), 1, 1.0 - beep);
            }
            // reward_arrive pays 2 for ending on the right, in expectation.
            let right_after_move = if x == 0 { 0.9 } else { 0.1 };
            b.reward(s(x, y), mv, -1.0 + 2.0 * right_after_move);
            b.reward(s(x, y), stay, 2.0 * x as f64);
            let dug = if x == y { 10.0 } else { -5.0 };
            b.reward(s(x, y), dig, dug + 2.0 * x as f64);
        }
    }
    b.initial(s(0, 0), 0.5).initial(s(0, 1), 0.5);
    b.build().unwrap()
}

/// Asserts two models are the same: sizes, names, and every entry within `tol`.
fn assert_same(a: &Momdp, b: &Momdp, tol: f64) {
    assert_eq!(
        (a.num_states(), a.num_actions(), a.num_observations()),
        (b.num_states(), b.num_actions(), b.num_observations())
    );
    assert_eq!(a.observed_starts(), b.observed_starts());
    assert_eq!(a.discount(), b.discount());
    for s in 0..a.num_states() {
        for act in 0..a.num_actions() {
            let (na, pa) = a.successors(s, act);
            let (nb, pb) = b.successors(s, act);
            assert_eq!(na, nb, "successors of s={s}, a={act}");
            for (x, y) in pa.iter().zip(pb) {
                assert!((x - y).abs() <= tol, "T(s={s}, a={act}): {x} vs {y}");
            }
            let (za, qa) = a.observations_after(s, act);
            let (zb, qb) = b.observations_after(s, act);
            assert_eq!(za, zb, "observations after s'={s}, a={act}");
            for (x, y) in qa.iter().zip(qb) {
                assert!((x - y).abs() <= tol, "O(a={act}, s'={s}): {x} vs {y}");
            }
            let (ra, rb) = (a.reward(s, act), b.reward(s, act));
            assert!((ra - rb).abs() <= tol, "R(s={s}, a={act}): {ra} vs {rb}");
        }
    }
    assert_eq!(a.initial().len(), b.initial().len());
    for (x, y) in a.initial().iter().zip(b.initial()) {
        assert_eq!(x.0, y.0);
        assert!((x.1 - y.1).abs() <= tol);
    }
}

/// QMDP's value at the initial distribution, by plain value iteration on the sparse rows
/// (the solvers live in another crate; this is the textbook recurrence, to show two models
/// that load equal also value equal).
fn qmdp_value(m: &Momdp) -> f64 {
    let (n_s, n_a) = (m.num_states(), m.num_actions());
    let mut v = vec![0.0; n_s];
    for _ in 0..2000 {
        let next: Vec<f64> = (0..n_s)
            .map(|s| {
                (0..n_a)
                    .map(|a| {
                        let (ns, ps) = m.successors(s, a);
                        m.reward(s, a)
                            + m.discount()
                                * ns.iter()
                                    .zip(ps)
                                    .map(|(&n, &p)| p * v[n as usize])
                                    .sum::<f64>()
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        v = next;
    }
    let q = |s: usize, a: usize| {
        let (ns, ps) = m.successors(s, a);
        m.reward(s, a)
            + m.discount()
                * ns.iter()
                    .zip(ps)
                    .map(|(&n, &p)| p * v[n as usize])
                    .sum::<f64>()
    };
    m.initial_beliefs()
        .iter()
        .map(|(w, b)| {
            let start = m.states_of(b.observed()).start;
            let best = (0..n_a)
                .map(|a| {
                    b.probs()
                        .iter()
                        .enumerate()
                        .map(|(i, p)| p * q(start + i, a))
                        .sum::<f64>()
                })
                .fold(f64::NEG_INFINITY, f64::max);
            w * best
        })
        .sum()
}

/// The fast informed bound's value at the initial distribution (Hauskrecht 2000), on the
/// flat view (whose observations are the pairs (x', z)), by its textbook recurrence
/// `Q(s, a) = R(s, a) + γ Σ_o max_a' Σ_s' T(s, a, s') O(a, s', o) Q(s', a')`.
fn fib_value(m: &Momdp) -> f64 {
    let f = m.to_flat();
    let (n_s, n_a, n_o) = (f.num_states(), f.num_actions(), f.num_observations());
    let mut q = vec![0.0; n_s * n_a];
    for _ in 0..2000 {
        let mut next = vec![0.0; n_s * n_a];
        for s in 0..n_s {
            for a in 0..n_a {
                let (ns, ps) = f.successors(s, a);
                let mut total = 0.0;
                for o in 0..n_o {
                    let best = (0..n_a)
                        .map(|b| {
                            ns.iter()
                                .zip(ps)
                                .map(|(&n, &p)| {
                                    p * f.observation_prob(a, n as usize, o)
                                        * q[n as usize * n_a + b]
                                })
                                .sum::<f64>()
                        })
                        .fold(f64::NEG_INFINITY, f64::max);
                    total += best;
                }
                next[s * n_a + a] = f.reward(s, a) + f.discount() * total;
            }
        }
        q = next;
    }
    (0..n_a)
        .map(|a| {
            f.initial()
                .iter()
                .map(|&(s, p)| p * q[s as usize * n_a + a])
                .sum::<f64>()
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn tiger_pomdpx_loads_equal_to_tiger_pomdp() {
    let x = parse_pomdpx(TIGER_POMDPX).unwrap();
    let p = parse_pomdp(TIGER_POMDP).unwrap();
    // Bit for bit, names included.
    assert_eq!(x, p);
    assert!(x.is_flat());
    assert_eq!(x.observation_prob(0, 0, 0), 0.85);
    assert_eq!(x.transition_prob(1, 2, 0), 0.5);
    assert_eq!(x.reward(0, 1), -100.0);
    assert_eq!(qmdp_value(&x), qmdp_value(&p));
    assert_eq!(fib_value(&x), fib_value(&p));
    // Tiger's fast informed bound at b0 (README of ../shared/pomdp, tiger.95: 87.1795).
    assert!((fib_value(&x) - 87.1795).abs() < 1e-3, "{}", fib_value(&x));
    // Tiger's QMDP value at b0 (listed in ../shared/pomdp/README.md for tiger.95).
    assert!((qmdp_value(&x) - 189.0).abs() < 1e-6, "{}", qmdp_value(&x));
    // Listening left twice.
    let b0 = x.initial_belief().unwrap();
    let (b1, p1) = x.update(&b0, 0, 0, 0).unwrap();
    let (b2, _) = x.update(&b1, 0, 0, 0).unwrap();
    assert!((p1 - 0.5).abs() < 1e-15);
    let expected = 0.85f64.powi(2) / (0.85f64.powi(2) + 0.15f64.powi(2));
    assert!((b2.probs()[0] - expected).abs() < 1e-12);
}

#[test]
fn the_factored_model_loads_equal_to_its_momdp_twin_and_keeps_its_structure() {
    let x = parse_pomdpx(TREASURE_POMDPX).unwrap();
    let hand = treasure_by_hand();
    assert_same(&x, &hand, 1e-12);
    // |X| comes from the observed variable, |Y| from the hidden one.
    assert_eq!(x.num_observed(), 2);
    assert_eq!(x.hidden_len(0), 2);
    assert_eq!(x.observed(), hand.observed());
    assert_eq!(x.states(), hand.states());
    assert_eq!(x.actions(), hand.actions());
    assert_eq!(x.observations(), hand.observations());
    assert!((qmdp_value(&x) - qmdp_value(&hand)).abs() < 1e-9);
    assert!((fib_value(&x) - fib_value(&hand)).abs() < 1e-9);
    // The belief update sees x' and z: digging on the left scatters the treasure, and a
    // beep on the left then says a with 0.8 / (0.8 + 0.3).
    let b0 = x.initial_belief().unwrap();
    assert_eq!(b0.observed(), 0);
    let (b1, p) = x.update(&b0, 2, 0, 0).unwrap();
    assert!((p - (0.5 * 0.8 + 0.5 * 0.3)).abs() < 1e-12);
    assert!((b1.probs()[0] - 0.8 / 1.1).abs() < 1e-12);
    // Moving from the left reaches the right with 0.9, beeping there with 0.3 (a) or 0.8 (b).
    let (b2, p) = x.update(&b0, 0, 1, 0).unwrap();
    assert!((p - 0.9 * (0.5 * 0.3 + 0.5 * 0.8)).abs() < 1e-12);
    assert!((b2.probs()[1] - 0.8 / 1.1).abs() < 1e-12);
    assert_eq!(Belief::point(&x, 3).observed(), 1);
}

#[test]
fn written_models_read_back_bit_for_bit() {
    for m in [
        parse_pomdp(TIGER_POMDP).unwrap(),
        parse_pomdpx(TREASURE_POMDPX).unwrap(),
        treasure_by_hand(),
    ] {
        let text = to_pomdpx_string(&m).unwrap();
        assert_eq!(parse_pomdpx(&text).unwrap(), m, "{text}");
    }
}

#[test]
fn the_writer_writes_tiger_as_sarsop_reads_it() {
    let text = to_pomdpx_string(&parse_pomdp(TIGER_POMDP).unwrap()).unwrap();
    insta::assert_snapshot!(text);
}

#[test]
fn the_writer_writes_a_mixed_model_as_an_observed_and_a_hidden_variable() {
    let text = to_pomdpx_string(&treasure_by_hand()).unwrap();
    insta::assert_snapshot!(text);
}

/// A mixed model whose observed parts have 1, 3 and 2 hidden values, with stochastic x'
/// (so that the writer splits T into T_X · T_Y) and numbers whose quotients are not exact.
pub(crate) fn ragged() -> Momdp {
    let lens = [1usize, 3, 2];
    let starts = vec![0, 1, 4, 6];
    let mut b = PomdpBuilder::new(Names::Count(6), Names::Count(2), Names::Count(3), 0.7)
        .observed_parts(Names::Count(3), starts.clone());
    let mut seed = 7u64;
    let mut next = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 33) as f64 / (1u64 << 31) as f64
    };
    for s in 0..6 {
        for a in 0..2 {
            let w: Vec<f64> = (0..6).map(|_| next() + 0.01).collect();
            let total: f64 = w.iter().sum();
            for (n, wn) in w.iter().enumerate() {
                b.transition(s, a, n, wn / total);
            }
            let z: Vec<f64> = (0..3).map(|_| next() + 0.01).collect();
            let zt: f64 = z.iter().sum();
            for (k, zk) in z.iter().enumerate() {
                b.observation(a, s, k, zk / zt);
            }
            b.reward(s, a, next() * 10.0 - 5.0);
        }
    }
    b.initial(1, 0.3).initial(2, 0.2).initial(4, 0.5);
    let _ = lens;
    b.build().unwrap()
}

#[test]
fn a_ragged_momdp_reads_back_padded_with_absorbing_states() {
    let m = ragged();
    let back = parse_pomdpx(&to_pomdpx_string(&m).unwrap()).unwrap();
    // Padded to 3 hidden values per x: (x, i) is state x * 3 + i.
    assert_eq!(back.num_observed(), 3);
    assert_eq!(back.num_states(), 9);
    let map = |s: usize| {
        let x = m.observed_of(s);
        x * 3 + (s - m.states_of(x).start)
    };
    for s in 0..m.num_states() {
        for a in 0..m.num_actions() {
            let (ns, ps) = m.successors(s, a);
            let (bn, bp) = back.successors(map(s), a);
            let mapped: Vec<u32> = ns.iter().map(|&n| map(n as usize) as u32).collect();
            assert_eq!(bn, &mapped[..]);
            for (p, q) in ps.iter().zip(bp) {
                // T_X · T_Y gives T back exactly where a float allows, else within an ulp.
                assert!((p - q).abs() <= 2.0 * f64::EPSILON * p, "{p} vs {q}");
            }
            assert_eq!(
                m.observations_after(s, a),
                back.observations_after(map(s), a)
            );
            assert_eq!(m.reward(s, a), back.reward(map(s), a));
        }
    }
    // Padding states absorb, earn nothing, see the first observation, never start.
    for pad in [1, 2, 8] {
        for a in 0..2 {
            assert_eq!(back.successors(pad, a), (&[pad as u32][..], &[1.0][..]));
            assert_eq!(back.reward(pad, a), 0.0);
            assert_eq!(back.observations_after(pad, a), (&[0u32][..], &[1.0][..]));
        }
    }
    let init: Vec<(u32, f64)> = m
        .initial()
        .iter()
        .map(|&(s, p)| (map(s as usize) as u32, p))
        .collect();
    assert_eq!(back.initial().len(), init.len());
    for (x, y) in back.initial().iter().zip(&init) {
        assert_eq!(x.0, y.0);
        assert!((x.1 - y.1).abs() <= 2.0 * f64::EPSILON);
    }
}

#[test]
fn every_shared_benchmark_file_reads_back_equal_through_pomdpx() {
    let Some(dir) = tandem_testkit::shared_pomdp_dir() else {
        return;
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("pomdp"))
        })
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no .pomdp files in {}", dir.display());
    for path in files {
        let m = parse_pomdp(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let text = to_pomdpx_string(&m).unwrap();
        let back = parse_pomdpx(&text).unwrap();
        assert_eq!(back, m, "{}", path.display());
    }
}

/// Random flat models: three successors per row and up to three observations.
fn flat_model() -> impl Strategy<Value = Momdp> {
    (1usize..6, 1usize..4, 1usize..4, any::<u64>()).prop_map(|(n_s, n_a, n_z, seed)| {
        let mut state = seed | 1;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % 1000) as f64 / 1000.0 + 0.001
        };
        let mut b = PomdpBuilder::new(Names::Count(n_s), Names::Count(n_a), Names::Count(n_z), 0.9);
        for s in 0..n_s {
            for a in 0..n_a {
                let w: Vec<f64> = (0..n_s).map(|_| next()).collect();
                let t: f64 = w.iter().sum();
                for (n, wn) in w.iter().enumerate() {
                    b.transition(s, a, n, wn / t);
                }
                let z: Vec<f64> = (0..n_z).map(|_| next()).collect();
                let zt: f64 = z.iter().sum();
                for (k, zk) in z.iter().enumerate() {
                    b.observation(a, s, k, zk / zt);
                }
                b.reward(s, a, next() * 20.0 - 10.0);
            }
            b.initial(s, 1.0 / n_s as f64);
        }
        b.build().unwrap()
    })
}

proptest! {
    // A fixed seed and no persisted failures: the same cases on every run and machine.
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn any_flat_model_reads_back_bit_for_bit(m in flat_model()) {
        let text = to_pomdpx_string(&m).unwrap();
        prop_assert_eq!(parse_pomdpx(&text).unwrap(), m);
    }
}

/// The message for a bad file.
fn error(src: &str) -> String {
    match parse_pomdpx(src) {
        Ok(_) => panic!("accepted a bad file:\n{src}"),
        Err(e) => e.to_string(),
    }
}

/// Tiger's initial belief, as written in [`TIGER_POMDPX`].
const INITIAL_BLOCK: &str = "<CondProb>
      <Var>tiger_0</Var>
      <Parent>null</Parent>
      <Parameter type=\"TBL\">
        <Entry><Instance>-</Instance><ProbTable>uniform</ProbTable></Entry>
      </Parameter>
    </CondProb>";

/// Tiger with one piece of text replaced.
fn tiger_with(from: &str, to: &str) -> String {
    assert!(TIGER_POMDPX.contains(from), "{from}");
    TIGER_POMDPX.replacen(from, to, 1)
}

#[test]
fn every_class_of_bad_input_names_its_line_column_and_variable() {
    let listen_obs =
        "<Entry><Instance>listen - -</Instance><ProbTable>0.85 0.15 0.15 0.85</ProbTable></Entry>";
    let cases: Vec<(&str, String)> = vec![
        ("malformed XML", tiger_with("</Discount>", "</Discont>")),
        ("unclosed root", TIGER_POMDPX.replace("</pomdpx>", "")),
        ("wrong root", "<pomdp version=\"1\"></pomdp>".to_string()),
        ("no discount", tiger_with("<Discount>0.95</Discount>", "")),
        (
            "discount out of range",
            tiger_with("<Discount>0.95", "<Discount>1.5"),
        ),
        (
            "discount twice",
            tiger_with(
                "<Discount>0.95</Discount>",
                "<Discount>0.95</Discount><Discount>0.9</Discount>",
            ),
        ),
        (
            "unknown element",
            tiger_with("<Description>", "<Comment>x</Comment><Description>"),
        ),
        (
            "text in a container",
            tiger_with("<Variable>", "<Variable>tiger"),
        ),
        (
            "element inside text",
            tiger_with("<ValueEnum>listen", "<ValueEnum><b/>listen"),
        ),
        (
            "functions before variables",
            tiger_with(
                "<Discount>0.95</Discount>",
                "<Discount>0.95</Discount><RewardFunction/>",
            ),
        ),
        (
            "missing vnameCurr",
            tiger_with(" vnameCurr=\"tiger_1\"", ""),
        ),
        (
            "bad fullyObs",
            tiger_with("fullyObs=\"false\"", "fullyObs=\"maybe\""),
        ),
        (
            "duplicate variable name",
            tiger_with(
                "<ObsVar vname=\"obs_sensor\">",
                "<ObsVar vname=\"tiger_0\">",
            ),
        ),
        (
            "duplicate value",
            tiger_with("<ValueEnum>listen open-left", "<ValueEnum>listen listen"),
        ),
        (
            "no values",
            tiger_with(
                "<ValueEnum>tiger-left tiger-right</ValueEnum>\n    </StateVar>",
                "<ValueEnum> </ValueEnum>\n    </StateVar>",
            ),
        ),
        (
            "bad NumValues",
            tiger_with(
                "<ValueEnum>listen open-left open-right</ValueEnum>",
                "<NumValues>2.5</NumValues>",
            ),
        ),
        (
            "no action variable",
            tiger_with(
                "<ActionVar vname=\"action_agent\">\n      <ValueEnum>listen open-left open-right</ValueEnum>\n    </ActionVar>",
                "",
            ),
        ),
        (
            "terminal reward",
            tiger_with(
                "<RewardVar vname=\"reward_agent\"/>",
                "<RewardVar vname=\"reward_agent\"/><TerminalStateRewardVar vname=\"t\"/>",
            ),
        ),
        (
            "unknown variable in Var",
            tiger_with("<Var>tiger_1</Var>", "<Var>rock_1</Var>"),
        ),
        (
            "previous-step name in a transition",
            tiger_with("<Var>tiger_1</Var>", "<Var>tiger_0</Var>"),
        ),
        (
            "state variable in ObsFunction",
            tiger_with("<Var>obs_sensor</Var>", "<Var>tiger_1</Var>"),
        ),
        (
            "unknown parent",
            tiger_with(
                "<Parent>action_agent tiger_0</Parent>\n      <Parameter type=\"TBL\">\n        <Entry><Instance>listen - -",
                "<Parent>action_agent rock_0</Parent>\n      <Parameter type=\"TBL\">\n        <Entry><Instance>listen - -",
            ),
        ),
        (
            "observation depending on the previous step",
            tiger_with(
                "<Parent>action_agent tiger_1</Parent>",
                "<Parent>action_agent tiger_0</Parent>",
            ),
        ),
        (
            "transition depending on an observation",
            tiger_with(
                "<Parent>action_agent tiger_0</Parent>\n      <Parameter type=\"TBL\">\n        <Entry><Instance>listen - -",
                "<Parent>obs_sensor tiger_0</Parent>\n      <Parameter type=\"TBL\">\n        <Entry><Instance>listen - -",
            ),
        ),
        (
            "parent listed twice",
            tiger_with(
                "<Parent>action_agent tiger_1</Parent>",
                "<Parent>action_agent action_agent</Parent>",
            ),
        ),
        (
            "Parameter before Parent",
            tiger_with(
                "<Parent>null</Parent>\n      <Parameter type=\"TBL\">\n        <Entry><Instance>-</Instance><ProbTable>uniform</ProbTable></Entry>\n      </Parameter>",
                "<Parameter type=\"TBL\"></Parameter><Parent>null</Parent>",
            ),
        ),
        (
            "decision diagram",
            tiger_with(
                "<Parameter type=\"TBL\">\n        <Entry><Instance>listen *",
                "<Parameter type=\"DD\">\n        <Entry><Instance>listen *",
            ),
        ),
        (
            "instance too short",
            tiger_with(
                "<Instance>listen - -</Instance><ProbTable>identity",
                "<Instance>listen -</Instance><ProbTable>identity",
            ),
        ),
        (
            "unknown value in an instance",
            tiger_with(
                "<Instance>open-left * -</Instance>",
                "<Instance>open-up * -</Instance>",
            ),
        ),
        (
            "table too short",
            tiger_with(
                "<ProbTable>0.85 0.15 0.15 0.85</ProbTable>",
                "<ProbTable>0.85 0.15 0.15</ProbTable>",
            ),
        ),
        (
            "not a number",
            tiger_with(
                "<ProbTable>0.85 0.15 0.15 0.85</ProbTable>",
                "<ProbTable>0.85 0.15 high 0.85</ProbTable>",
            ),
        ),
        (
            "NaN",
            tiger_with(
                "<ProbTable>0.85 0.15 0.15 0.85</ProbTable>",
                "<ProbTable>0.85 0.15 NaN 0.85</ProbTable>",
            ),
        ),
        (
            "infinite reward",
            tiger_with(
                "<ValueTable>-100 10</ValueTable>",
                "<ValueTable>-inf 10</ValueTable>",
            ),
        ),
        (
            "probability above 1",
            tiger_with(
                "<ProbTable>0.85 0.15 0.15 0.85</ProbTable>",
                "<ProbTable>1.85 0.15 0.15 0.85</ProbTable>",
            ),
        ),
        (
            "identity without a dash parent",
            tiger_with(
                "<Instance>listen - -</Instance><ProbTable>identity",
                "<Instance>listen * -</Instance><ProbTable>identity",
            ),
        ),
        (
            "uniform in a reward",
            tiger_with(
                "<ValueTable>-1</ValueTable>",
                "<ValueTable>uniform</ValueTable>",
            ),
        ),
        (
            "ProbTable in a Func",
            tiger_with("<ValueTable>-1</ValueTable>", "<ProbTable>-1</ProbTable>"),
        ),
        (
            "entry without a table",
            tiger_with(
                "<Entry><Instance>listen *</Instance><ValueTable>-1</ValueTable></Entry>",
                "<Entry><Instance>listen *</Instance></Entry>",
            ),
        ),
        (
            "row that does not sum to 1",
            tiger_with(
                listen_obs,
                "<Entry><Instance>listen - -</Instance><ProbTable>0.85 0.15 0.15 0.75</ProbTable></Entry>",
            ),
        ),
        (
            "row never given",
            tiger_with(
                "<Entry><Instance>open-left * -</Instance><ProbTable>0.5 0.5</ProbTable></Entry>",
                "",
            ),
        ),
        ("initial belief missing", tiger_with(INITIAL_BLOCK, "")),
        (
            "transition given twice",
            tiger_with(
                "</StateTransitionFunction>",
                "<CondProb><Var>tiger_1</Var><Parent>null</Parent><Parameter><Entry><Instance>-</Instance><ProbTable>uniform</ProbTable></Entry></Parameter></CondProb></StateTransitionFunction>",
            ),
        ),
        (
            "cycle within a step",
            // The robot's next position now depends on the treasure's, which depends on it.
            TREASURE_POMDPX.replace(
                "<Parent>act robot_0</Parent>",
                "<Parent>act treasure_1</Parent>",
            ),
        ),
        (
            "reward function missing",
            tiger_with(
                "<RewardVar vname=\"reward_agent\"/>",
                "<RewardVar vname=\"reward_agent\"/><RewardVar vname=\"bonus\"/>",
            ),
        ),
    ];
    let report: String = cases
        .iter()
        .map(|(name, src)| format!("{name}:\n    {}\n", error(src)))
        .collect();
    insta::assert_snapshot!(report);
}

#[test]
fn bytes_that_are_not_utf8_are_reported_where_they_are() {
    let mut bytes = b"<pomdpx>\n<Discount>0.9".to_vec();
    bytes.extend_from_slice(b"\xff</Discount>");
    let e = parse_pomdpx_bytes(&bytes, &ParseOptions::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 2, column 14: the file is not UTF-8 text"
    );
}

#[test]
fn a_model_over_the_memory_limit_is_refused_before_allocating() {
    // 10^4 × 10^4 states × 100 actions: about 4.8e11 bytes of rows.
    let src = r#"<pomdpx><Discount>0.9</Discount><Variable>
        <StateVar vnamePrev="a0" vnameCurr="a1"><NumValues>10000</NumValues></StateVar>
        <StateVar vnamePrev="b0" vnameCurr="b1"><NumValues>10000</NumValues></StateVar>
        <ActionVar vname="act"><NumValues>100</NumValues></ActionVar>
        </Variable></pomdpx>"#;
    let e = parse_pomdpx_with(src, &ParseOptions { max_bytes: 1 << 30 }).unwrap_err();
    // A kind of its own, so that a front end says "too large", not "not a valid file".
    assert!(e.is_too_large(), "{e:?}");
    let e = e.to_string();
    assert!(
        e.starts_with("line 1, column 33: the model would need about"),
        "{e}"
    );
    // An invalid file is not too large, and a huge count is.
    assert!(!parse_pomdpx("<pomdpx>").unwrap_err().is_too_large());
    let huge = src.replace(
        "<NumValues>100</NumValues>",
        "<NumValues>4000000000</NumValues>",
    );
    let e = parse_pomdpx_with(&huge, &ParseOptions { max_bytes: 1 << 30 }).unwrap_err();
    assert!(e.is_too_large(), "{e:?}");
    // The .pomdp parser and SARSOP's policies say the same.
    let pomdp = "discount: 0.9 states: 100000 actions: 100000 observations: 1";
    let e = tandem_pomdp::parse_pomdp(pomdp).unwrap_err();
    assert!(e.is_too_large(), "{e:?}");
    assert!(
        !tandem_pomdp::parse_pomdp("discount: 2")
            .unwrap_err()
            .is_too_large()
    );
    // An `identity` over a huge parent is counted against the limit as it is read.
    let src = r#"<pomdpx><Discount>0.9</Discount><Variable>
        <StateVar vnamePrev="a0" vnameCurr="a1"><NumValues>3000000</NumValues></StateVar>
        <ActionVar vname="act"><NumValues>1</NumValues></ActionVar>
        </Variable><StateTransitionFunction><CondProb><Var>a1</Var><Parent>a0</Parent>
        <Parameter><Entry><Instance>- -</Instance><ProbTable>identity</ProbTable></Entry>
        </Parameter></CondProb></StateTransitionFunction></pomdpx>"#;
    let e = parse_pomdpx_with(
        src,
        &ParseOptions {
            max_bytes: 200 << 20,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("line 5, column 20: the model would need about"),
        "{e}"
    );
}

#[test]
fn numbered_values_are_named_as_sarsop_names_them() {
    // `<NumValues>` values are `s0 …`, `o0 …` and `a0 …`, or their indices.
    let src = r#"<pomdpx><Discount>0.5</Discount><Variable>
        <StateVar vnamePrev="p" vnameCurr="c"><NumValues>3</NumValues></StateVar>
        <ObsVar vname="o"><NumValues>2</NumValues></ObsVar>
        <ActionVar vname="a"><NumValues>2</NumValues></ActionVar>
        <RewardVar vname="r"/></Variable>
      <InitialStateBelief><CondProb><Var>p</Var><Parent>null</Parent><Parameter>
        <Entry><Instance>s2</Instance><ProbTable>1</ProbTable></Entry></Parameter></CondProb>
      </InitialStateBelief>
      <StateTransitionFunction><CondProb><Var>c</Var><Parent>a p</Parent><Parameter>
        <Entry><Instance>* - -</Instance><ProbTable>identity</ProbTable></Entry>
        <Entry><Instance>a1 s0 -</Instance><ProbTable>0 0.25 0.75</ProbTable></Entry>
        <Entry><Instance>1 2 0</Instance><ProbTable>1</ProbTable></Entry>
        <Entry><Instance>1 2 2</Instance><ProbTable>0</ProbTable></Entry>
      </Parameter></CondProb></StateTransitionFunction>
      <ObsFunction><CondProb><Var>o</Var><Parent>c</Parent><Parameter>
        <Entry><Instance>- -</Instance><ProbTable>1 0 0 1 0.5 0.5</ProbTable></Entry>
      </Parameter></CondProb></ObsFunction>
      <RewardFunction><Func><Var>r</Var><Parent>a c</Parent><Parameter>
        <Entry><Instance>* s2</Instance><ValueTable>4</ValueTable></Entry>
      </Parameter></Func></RewardFunction></pomdpx>"#;
    let m = parse_pomdpx(src).unwrap();
    assert_eq!(m.states(), &Names::Count(3));
    assert_eq!(m.actions(), &Names::Count(2));
    assert_eq!(m.initial(), &[(2, 1.0)]);
    assert_eq!(m.successors(0, 1), (&[1u32, 2][..], &[0.25, 0.75][..]));
    assert_eq!(m.successors(2, 1), (&[0u32][..], &[1.0][..]));
    assert_eq!(m.successors(1, 1), (&[1u32][..], &[1.0][..]));
    // The reward on the next state is taken in expectation: from s0 by a1, 0.75 · 4.
    assert_eq!(m.reward(0, 1), 3.0);
    assert_eq!(m.reward(2, 0), 4.0);
    assert_eq!(
        m.observations_after(2, 0),
        (&[0u32, 1][..], &[0.5, 0.5][..])
    );
}
