//! MDP value iteration: the closed form of a small chain, the tie rule, Gauss-Seidel against
//! Jacobi, Jacobi's bit-identity across thread counts, closed parts converging each on its
//! own, and the refusal of discount 1.

use crate::common;

use common::{
    belief_mdp, bellman_error, chain, mdp_table, random_sparse, rng, run_spec, spec, tight, to,
    with_sweep,
};
use std::time::Instant;

use tandem_pomdp::{Belief, JointMdp, Momdp, Names, Policy, PomdpBuilder, SparseRows, parse_pomdp};
use tandem_solvers::{
    Budget, Convergence, Problem, SolverError, SolverSpec, Sweep, TerminationReason,
    ValueIteration, run, solve,
};
use tandem_testkit::flat_mdp;

/// Solves `model` with `sweep` to 1e-10 and checks every value against `expected` to 1e-8.
fn check_values(model: &Momdp, sweep: Sweep, expected: &[f64]) {
    let solved = run_spec(&tight(with_sweep(spec("value-iteration"), sweep)), model);
    assert_eq!(solved.report.termination, TerminationReason::Converged);
    let values = mdp_table(&solved).values();
    assert_eq!(values.len(), expected.len());
    for (s, (v, e)) in values.iter().zip(expected).enumerate() {
        assert!(
            (v - e).abs() < 1e-8,
            "{sweep:?}: V({s}) = {v}, expected {e}"
        );
    }
}

#[test]
fn value_iteration_on_a_chain_equals_its_closed_form() {
    for gamma in [0.0, 0.5, 0.9, 0.99] {
        // Advancing is always best: V(s) = r(s) + γ (0.8 V(s+1) + 0.2 V(s)), and state 2
        // earns 3 forever.
        let v2 = 3.0 / (1.0 - gamma);
        let v1 = (2.0 + 0.8 * gamma * v2) / (1.0 - 0.2 * gamma);
        let v0 = (1.0 + 0.8 * gamma * v1) / (1.0 - 0.2 * gamma);
        for sweep in [Sweep::GaussSeidel, Sweep::Jacobi] {
            check_values(&chain(gamma), sweep, &[v0, v1, v2]);
        }
    }
}

#[test]
fn the_chain_report_gives_the_value_at_the_initial_state_and_the_greedy_actions() {
    let solved = run_spec(
        &tight(with_sweep(spec("value-iteration"), Sweep::GaussSeidel)),
        &chain(0.9),
    );
    let v = mdp_table(&solved).values();
    assert_eq!(solved.report.solver, "value-iteration");
    assert!((solved.report.value_b0 - v[0]).abs() < 1e-12);
    assert!(solved.report.residual.unwrap() <= 1e-10);
    // Advancing (action 0) everywhere; at state 2 it ties nothing (rest earns 0).
    assert_eq!(mdp_table(&solved).actions(), &[0, 0, 0]);
}

#[test]
fn greedy_ties_go_to_the_first_action_within_1e_9() {
    // Three actions from the single state: 1.0, 1.0 + 5e-10 (a tie within 1e-9) and 0.5.
    let mut b = PomdpBuilder::new(Names::Count(1), Names::Count(3), Names::Count(1), 0.5);
    for a in 0..3 {
        b.transition(0, a, 0, 1.0);
    }
    b.reward(0, 0, 1.0)
        .reward(0, 1, 1.0 + 5e-10)
        .reward(0, 2, 0.5);
    b.initial(0, 1.0);
    let model = b.build().unwrap();
    let solved = run_spec(
        &tight(with_sweep(spec("value-iteration"), Sweep::GaussSeidel)),
        &model,
    );
    assert_eq!(mdp_table(&solved).actions(), &[0]);
    // Lower the first action out of the tolerance: the second wins.
    let mut rewards = model.rewards().to_vec();
    rewards[0] = 1.0 - 1e-6;
    let mut other = model.clone();
    other.replace_rewards(rewards).unwrap();
    let solved = run_spec(
        &tight(with_sweep(spec("value-iteration"), Sweep::GaussSeidel)),
        &other,
    );
    assert_eq!(mdp_table(&solved).actions(), &[1]);
}

#[test]
fn jacobi_and_gauss_seidel_reach_the_same_values_to_their_residuals() {
    let model = random_sparse(11, 3000, 4, 6, 0.95);
    let term = 1e-9;
    let gs = run_spec(
        &to(
            with_sweep(spec("value-iteration"), Sweep::GaussSeidel),
            term,
        ),
        &model,
    );
    let jacobi = run_spec(
        &to(with_sweep(spec("value-iteration"), Sweep::Jacobi), term),
        &model,
    );
    // Each is within γ/(1-γ) · residual of the fixed point.
    let gamma = model.discount();
    let bound = gamma / (1.0 - gamma)
        * (gs.report.residual.unwrap() + jacobi.report.residual.unwrap())
        + 1e-12;
    let worst = mdp_table(&gs)
        .values()
        .iter()
        .zip(mdp_table(&jacobi).values())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst <= bound, "{worst} > {bound}");
    // Gauss-Seidel uses fresher values, so it needs no more sweeps than Jacobi.
    assert!(gs.report.iterations <= jacobi.report.iterations);
}

#[test]
fn jacobi_is_bit_identical_on_one_and_four_threads() -> Result<(), rayon::ThreadPoolBuildError> {
    // Enough states for many parallel chunks.
    let model = random_sparse(5, 20_000, 3, 5, 0.9);
    let term = 1e-6;
    let solve = |threads: usize| -> Result<(Vec<f64>, Vec<u32>, u64), rayon::ThreadPoolBuildError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        Ok(pool.install(|| {
            let s = run_spec(
                &to(with_sweep(spec("value-iteration"), Sweep::Jacobi), term),
                &model,
            );
            (
                mdp_table(&s).values().to_vec(),
                mdp_table(&s).actions().to_vec(),
                s.report.iterations,
            )
        }))
    };
    let (one, four) = (solve(1)?, solve(4)?);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&one.0), bits(&four.0));
    assert_eq!(one.1, four.1);
    assert_eq!(one.2, four.2);
    Ok(())
}

#[test]
fn a_converged_jacobi_solution_satisfies_the_bellman_equation_to_gamma_times_the_residual() {
    let model = random_sparse(3, 500, 3, 4, 0.8);
    let solved = run_spec(
        &to(with_sweep(spec("value-iteration"), Sweep::Jacobi), 1e-7),
        &model,
    );
    let err = bellman_error(&model, mdp_table(&solved).values());
    assert!(
        err <= 0.8 * solved.report.residual.unwrap() + 1e-12,
        "{err}"
    );
}

#[test]
fn on_a_belief_the_mdp_table_acts_for_the_most_likely_state() {
    // Tiger's MDP: in tiger-left open the right door (2), in tiger-right the left one (1).
    let tiger = common::tiger();
    let solved = run_spec(
        &tight(with_sweep(spec("value-iteration"), Sweep::GaussSeidel)),
        &tiger,
    );
    assert_eq!(mdp_table(&solved).actions(), &[2, 1]);
    let mostly_right = Belief::new(&tiger, 0, vec![0.3, 0.7]).unwrap();
    assert_eq!(solved.policy.action(&mostly_right, &mut rng()), 1);
    // A tie picks the first hidden value.
    let even = tiger.initial_belief().unwrap();
    assert_eq!(solved.policy.action(&even, &mut rng()), 2);
    // Its value is the MDP bound Σ b(s) V(s) = 200.
    assert!((solved.policy.value(&even).unwrap() - 200.0).abs() < 1e-6);
}

/// An undiscounted model, as concert.POMDP is: two states, each kept forever.
const UNDISCOUNTED: &str = "discount: 1.0 values: reward states: 2 actions: 2 observations: 1
T: * identity
O: * uniform
R: 0 : * : * : * 1";

#[test]
fn every_discounted_solver_refuses_discount_one_and_says_why() {
    let model = parse_pomdp(UNDISCOUNTED).unwrap();
    // The same two states kept forever, as an undiscounted joint-action MDP of 2 × 1
    // actions over two observed parts.
    let mut joint = PomdpBuilder::new(Names::Count(2), Names::Count(2), Names::Count(1), 1.0)
        .observed_parts(Names::Count(2), vec![0, 1, 2]);
    for s in 0..2 {
        joint.transition(s, 0, s, 1.0).transition(s, 1, s, 1.0);
    }
    joint.reward(0, 0, 1.0).initial(0, 1.0);
    let joint = JointMdp::new(joint.build().unwrap(), 2, 1).unwrap();
    let problem = Problem::new(model.clone()).with_joint(joint);
    let attempt =
        |spec: SolverSpec| solve(&tight(spec), &problem, &Budget::unlimited(), |_| {}).map(|_| ());
    let errors = [
        attempt(spec("value-iteration")),
        attempt(with_sweep(spec("qmdp"), Sweep::Jacobi)),
        attempt(spec("mmdp")),
        attempt(belief_mdp(3, Sweep::GaussSeidel)),
    ];
    let solvers = ["value-iteration", "qmdp", "mmdp", "belief-mdp"];
    for (result, solver) in errors.into_iter().zip(solvers) {
        let err = result.unwrap_err();
        assert_eq!(
            err,
            SolverError::Undiscounted {
                solver,
                discount: 1.0
            }
        );
        let message = err.to_string();
        assert!(message.starts_with(&format!("{solver} refuses this model: its discount is 1")));
        assert!(message.contains("no convergence guarantee"), "{message}");
    }
}

/// The flat models `parts` side by side as one: no transition goes from one to another, so
/// each is a closed part of the result. Initial state: the first part's.
fn side_by_side(parts: &[Momdp]) -> Momdp {
    let actions = parts[0].num_actions();
    let mut transitions = SparseRows::new();
    let mut rewards = Vec::new();
    let mut offset = 0u32;
    for part in parts {
        for s in 0..part.num_states() {
            for a in 0..actions {
                let (next, probs) = part.successors(s, a);
                for (&n, &p) in next.iter().zip(probs) {
                    transitions.push(n + offset, p);
                }
                transitions.end_row();
                rewards.push(part.reward(s, a));
            }
        }
        offset += part.num_states() as u32;
    }
    flat_mdp(parts[0].discount(), actions, transitions, rewards)
}

/// `model` with every row made to stay where it is with probability `stay` (its other
/// successors scaled by 1 - stay: a waiting human) and its rewards times `scale`.
fn waiting(model: &Momdp, stay: f64, scale: f64) -> Momdp {
    let mut transitions = SparseRows::new();
    let mut rewards = Vec::new();
    for s in 0..model.num_states() {
        for a in 0..model.num_actions() {
            let (next, probs) = model.successors(s, a);
            let mut row: Vec<(u32, f64)> = next
                .iter()
                .zip(probs)
                .map(|(&n, &p)| (n, p * (1.0 - stay)))
                .collect();
            match row.iter_mut().find(|(n, _)| *n as usize == s) {
                Some((_, p)) => *p += stay,
                None if stay > 0.0 => row.push((s as u32, stay)),
                None => {}
            }
            row.sort_by_key(|&(n, _)| n);
            for (n, p) in row {
                transitions.push(n, p);
            }
            transitions.end_row();
            rewards.push(scale * model.reward(s, a));
        }
    }
    flat_mdp(model.discount(), model.num_actions(), transitions, rewards)
}

#[test]
fn closed_parts_converge_each_on_its_own_and_a_waiting_state_in_one_backup() {
    // Two closed parts, γ = 0.95. Part {0, 1}: state 0 earns 1 and stays with probability
    // 0.96 (else to 1, absorbing, earning 0): V(0) = 1 / (1 - 0.95 · 0.96) = 11.3636...
    // Part {2, 3}: state 2 earns 2 and moves to 3, which earns 1 forever: V(3) = 20,
    // V(2) = 2 + 0.95 · 20 = 21. Plain value iteration needs about 500 sweeps to get V(3)
    // to 1e-10; with the self-loops eliminated, the first sweep gives V(0), V(1) and V(3)
    // exactly (and V(2) = 2, as state 3 comes after it), the second V(2) and a residual of
    // 0 in part {0, 1}, which stops there; the third a residual of 0 in part {2, 3}.
    let mut b = PomdpBuilder::new(Names::Count(4), Names::Count(1), Names::Count(1), 0.95);
    b.transition(0, 0, 0, 0.96).transition(0, 0, 1, 0.04);
    b.transition(1, 0, 1, 1.0);
    b.transition(2, 0, 3, 1.0);
    b.transition(3, 0, 3, 1.0);
    b.reward(0, 0, 1.0).reward(2, 0, 2.0).reward(3, 0, 1.0);
    b.initial(0, 1.0);
    let model = b.build().unwrap();
    let expected = [1.0 / (1.0 - 0.95 * 0.96), 0.0, 21.0, 20.0];
    for sweep in [Sweep::GaussSeidel, Sweep::Jacobi] {
        let solved = run_spec(&tight(with_sweep(spec("value-iteration"), sweep)), &model);
        assert_eq!(solved.report.termination, TerminationReason::Converged);
        assert_eq!(solved.report.iterations, 3, "{sweep:?}");
        assert_eq!(solved.report.residual, Some(0.0), "{sweep:?}");
        for (s, (v, e)) in mdp_table(&solved).values().iter().zip(expected).enumerate() {
            assert!(
                (v - e).abs() < 1e-12,
                "{sweep:?}: V({s}) = {v}, expected {e}"
            );
        }
    }
}

#[test]
fn a_model_of_one_closed_part_is_swept_exactly_as_plain_value_iteration() {
    // `solve` stops sweeping a closed part once it converges; a model that is one part
    // (a random sparse model, the chain with its resting self-loops) gets the plain
    // sweeps, bit for bit: the values every recorded fixture holds.
    for model in [random_sparse(21, 2000, 3, 4, 0.95), chain(0.9)] {
        for sweep in [Sweep::GaussSeidel, Sweep::Jacobi] {
            let solved = run_spec(
                &to(with_sweep(spec("value-iteration"), sweep), 1e-9),
                &model,
            );
            let plain = run(
                ValueIteration::new(&model, sweep).unwrap(),
                &Convergence::residual(1e-9),
                &Budget::unlimited(),
                Instant::now(),
                |_| {},
            );
            assert_eq!(solved.report.iterations, plain.report.iterations);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(mdp_table(&solved).values()),
                bits(plain.policy.values()),
                "{sweep:?}"
            );
        }
    }
}

#[test]
fn closed_parts_stopped_at_their_residual_are_within_its_bound_of_the_fixed_point() {
    // A fast part beside a slow one: in the fast one every row stays put with probability
    // 0.9 (a waiting human, which the eliminated self-loops make quick), the slow one has
    // rewards a thousand times larger and no such help. The fast part stops early, the
    // slow one goes on. Every value is within γ / (1 - γ) · residual of a solve to 1e-9
    // (the values reach 2e5, whose ulp is 3e-11), and the Bellman equation holds to
    // (1 + γ) times that.
    let fast = waiting(&random_sparse(31, 1500, 3, 5, 0.95), 0.9, 1.0);
    let slow = waiting(&random_sparse(32, 1500, 3, 5, 0.95), 0.0, 1000.0);
    let model = side_by_side(&[fast.clone(), slow]);
    let gamma = model.discount();
    for sweep in [Sweep::GaussSeidel, Sweep::Jacobi] {
        let exact = run_spec(
            &to(with_sweep(spec("value-iteration"), sweep), 1e-9),
            &model,
        );
        let solved = run_spec(
            &to(with_sweep(spec("value-iteration"), sweep), 1e-6),
            &model,
        );
        let residual = solved.report.residual.unwrap();
        assert!(residual <= 1e-6);
        let bound = gamma / (1.0 - gamma) * (residual + exact.report.residual.unwrap());
        let worst = mdp_table(&solved)
            .values()
            .iter()
            .zip(mdp_table(&exact).values())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst <= bound, "{sweep:?}: {worst} > {bound}");
        let err = bellman_error(&model, mdp_table(&solved).values());
        assert!(
            err <= (1.0 + gamma) * bound,
            "{sweep:?}: Bellman error {err}"
        );
        // The fast part stopped when it converged, whatever the part beside it still did:
        // its values are bit for bit those it gets beside a copy of itself (where both
        // stop at the same sweep), after fewer sweeps than the whole model took.
        let twins = side_by_side(&[fast.clone(), fast.clone()]);
        let beside_itself = run_spec(
            &to(with_sweep(spec("value-iteration"), sweep), 1e-6),
            &twins,
        );
        let n = fast.num_states();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&mdp_table(&solved).values()[..n]),
            bits(&mdp_table(&beside_itself).values()[..n]),
            "{sweep:?}"
        );
        assert!(beside_itself.report.iterations < solved.report.iterations);
    }
}

#[test]
fn jacobi_over_closed_parts_is_bit_identical_on_one_and_four_threads()
-> Result<(), rayon::ThreadPoolBuildError> {
    let model = side_by_side(&[
        random_sparse(41, 9000, 3, 5, 0.9),
        waiting(&random_sparse(42, 9000, 3, 5, 0.9), 0.8, 1000.0),
    ]);
    let solve = |threads: usize| -> Result<(Vec<u64>, u64), rayon::ThreadPoolBuildError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        Ok(pool.install(|| {
            let s = run_spec(
                &to(with_sweep(spec("value-iteration"), Sweep::Jacobi), 1e-8),
                &model,
            );
            let bits = mdp_table(&s).values().iter().map(|x| x.to_bits()).collect();
            (bits, s.report.iterations)
        }))
    };
    assert_eq!(solve(1)?, solve(4)?);
    Ok(())
}
