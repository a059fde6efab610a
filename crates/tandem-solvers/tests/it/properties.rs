//! Properties on random small valid POMDPs: QMDP and the belief-MDP are upper bounds (at
//! least the exact value of a fixed policy), value iteration satisfies the Bellman equation
//! to its residual bound, resolution 1 is the MDP bound, and interpolation is barycentric;
//! the best blind policy is the best fixed action's exact value, and every lower bound (blind,
//! PBVI, Perseus, the search's, exact value iteration's) lies below every upper bound (the
//! search's, exact value iteration's, FIB, QMDP).

use crate::common;

use std::sync::Arc;

use common::{belief_mdp, bellman_error, mdp_table, run_spec, spec, to, with_sweep};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use tandem_pomdp::{Belief, Momdp, Names, PomdpBuilder};

use tandem_solvers::{FreudenthalGrid, SolverSpec, Sweep, Target};

/// A random distribution over `n` values with some zeros.
fn distribution(n: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(prop_oneof![Just(0.0), 0.01f64..1.0], n).prop_map(|mut w| {
        if w.iter().all(|&x| x == 0.0) {
            w[0] = 1.0;
        }
        let total: f64 = w.iter().sum();
        w.iter().map(|x| x / total).collect()
    })
}

prop_compose! {
    fn model()(n_s in 1usize..6, n_a in 1usize..4, n_z in 1usize..4)
        (trans in prop::collection::vec(distribution(n_s), n_s * n_a),
         obs in prop::collection::vec(distribution(n_z), n_s * n_a),
         rewards in prop::collection::vec(-100.0f64..100.0, n_s * n_a),
         init in distribution(n_s),
         discount in 0.0f64..0.95,
         n_s in Just(n_s), n_a in Just(n_a), n_z in Just(n_z))
        -> Momdp
    {
        let mut b = PomdpBuilder::new(
            Names::Count(n_s), Names::Count(n_a), Names::Count(n_z), discount);
        for s in 0..n_s {
            for a in 0..n_a {
                for (n, &p) in trans[s * n_a + a].iter().enumerate() {
                    b.transition(s, a, n, p);
                }
                for (z, &p) in obs[s * n_a + a].iter().enumerate() {
                    b.observation(a, s, z, p);
                }
                b.reward(s, a, rewards[s * n_a + a]);
            }
            b.initial(s, init[s]);
        }
        b.build().unwrap()
    }
}

/// The exact value at b0 of always taking action `a`: b0 · (I - γ P_a)^-1 r_a.
fn fixed_action_value(model: &Momdp, a: usize) -> f64 {
    let n = model.num_states();
    let mut m = DMatrix::<f64>::identity(n, n);
    for s in 0..n {
        let (next, probs) = model.successors(s, a);
        for (&t, &p) in next.iter().zip(probs) {
            m[(s, t as usize)] -= model.discount() * p;
        }
    }
    let r = DVector::from_iterator(n, (0..n).map(|s| model.reward(s, a)));
    let v = m.lu().solve(&r).expect("I - γP is invertible for γ < 1");
    model
        .initial()
        .iter()
        .map(|&(s, p)| p * v[s as usize])
        .sum()
}

/// `spec` converging to a residual of 1e-9.
fn tight(spec: SolverSpec) -> SolverSpec {
    spec.with_target(Target::Residual(1e-9))
}

/// Values here reach |R| / (1 - γ) ≤ 2000; 1e-6 covers rounding and the 1e-9 residual.
const TOLERANCE: f64 = 1e-6;

proptest! {
    // A fixed seed: the same cases on every run and machine, so that CI never flakes; a
    // failure is reproducible from the test alone.
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2009),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn qmdp_lies_between_every_fixed_action_and_the_mdp_bound(model in model()) {
        let qmdp = run_spec(&tight(with_sweep(spec("qmdp"), Sweep::GaussSeidel)), &model);
        for a in 0..model.num_actions() {
            let fixed = fixed_action_value(&model, a);
            prop_assert!(qmdp.report.value_b0 >= fixed - TOLERANCE,
                "QMDP {} < always-{a} {}", qmdp.report.value_b0, fixed);
        }
        // QMDP acts as if the hidden part were revealed after this step: at most the MDP's
        // value, which sees it now.
        let mdp = run_spec(&tight(spec("value-iteration")), &model);
        prop_assert!(qmdp.report.value_b0 <= mdp.report.value_b0 + TOLERANCE,
            "QMDP {} > MDP {}", qmdp.report.value_b0, mdp.report.value_b0);
    }

    #[test]
    fn value_iteration_satisfies_the_bellman_equation_to_its_residual_bound(
        model in model(),
        target in prop_oneof![Just(1e-3), Just(1e-6), Just(1e-9)],
    ) {
        let gamma = model.discount();
        let term = target;
        // Jacobi: V = B V_prev, so |BV - V| = |BV - B V_prev| ≤ γ · residual.
        let jacobi = run_spec(&to(with_sweep(spec("value-iteration"), Sweep::Jacobi), term), &model);
        let err = bellman_error(&model, mdp_table(&jacobi).values());
        prop_assert!(err <= gamma * jacobi.report.residual.unwrap() + 1e-9, "Jacobi: {err}");
        // Gauss-Seidel is a γ-contraction too: |V - V*| ≤ γ/(1-γ) · residual, and
        // |BV - V| ≤ (1 + γ) |V - V*|.
        let gs = run_spec(&to(with_sweep(spec("value-iteration"), Sweep::GaussSeidel), term), &model);
        let err = bellman_error(&model, mdp_table(&gs).values());
        let bound = (1.0 + gamma) * gamma / (1.0 - gamma) * gs.report.residual.unwrap();
        prop_assert!(err <= bound + 1e-9, "Gauss-Seidel: {err} > {bound}");
    }

    #[test]
    fn the_belief_mdp_is_an_upper_bound_and_at_resolution_1_the_mdp_bound(
        model in model(),
        m in 1u32..4,
    ) {
        let mdp = run_spec(&tight(with_sweep(spec("value-iteration"), Sweep::GaussSeidel)), &model);
        let model = Arc::new(model);
        let grid = run_spec(&tight(belief_mdp(m, Sweep::GaussSeidel)), &model);
        let v = grid.report.value_b0;
        for a in 0..model.num_actions() {
            prop_assert!(v >= fixed_action_value(&model, a) - TOLERANCE);
        }
        prop_assert!(v <= mdp.report.value_b0 + TOLERANCE, "above the MDP bound: {v}");
        if m == 1 {
            prop_assert!((v - mdp.report.value_b0).abs() <= TOLERANCE);
        }
    }

    #[test]
    fn interpolation_weights_are_barycentric(
        (n, probs) in (1usize..7).prop_flat_map(|n| (Just(n), distribution(n))),
        m in 1u32..9,
    ) {
        let mut b = PomdpBuilder::new(Names::Count(n), Names::Count(1), Names::Count(1), 0.5);
        for s in 0..n {
            b.transition(s, 0, s, 1.0);
        }
        b.initial(0, 1.0);
        let model = b.build().unwrap();
        let grid = FreudenthalGrid::new(&model, m, u64::MAX).unwrap();
        let belief = Belief::new(&model, 0, probs.clone()).unwrap();
        let weights = grid.interpolate(&belief);
        prop_assert!(!weights.is_empty() && weights.len() <= n);
        prop_assert!(weights.iter().all(|&(v, w)| w > 0.0 && v < grid.len()));
        let total: f64 = weights.iter().map(|&(_, w)| w).sum();
        prop_assert!((total - 1.0).abs() < 1e-12);
        for (i, &p) in probs.iter().enumerate() {
            let back: f64 = weights.iter().map(|&(v, w)| w * grid.vertex(v).probs()[i]).sum();
            prop_assert!((back - p).abs() < 1e-12, "b({}) = {} back {}", i, p, back);
        }
    }
}

proptest! {
    // Fewer cases: each one runs six solvers, exact value iteration among them.
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2010),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_lower_bound_lies_below_every_upper_bound(model in model()) {
        let blind = run_spec(&tight(with_sweep(spec("blind"), Sweep::GaussSeidel)), &model);
        let best_fixed = (0..model.num_actions())
            .map(|a| fixed_action_value(&model, a))
            .fold(f64::NEG_INFINITY, f64::max);
        prop_assert!((blind.report.value_b0 - best_fixed).abs() <= TOLERANCE,
            "blind {} vs best fixed action {best_fixed}", blind.report.value_b0);
        let fib = run_spec(&tight(with_sweep(spec("fib"), Sweep::GaussSeidel)), &model);
        let qmdp = run_spec(&tight(with_sweep(spec("qmdp"), Sweep::GaussSeidel)), &model);
        // Iteration caps, not time limits, so that a slow machine runs the same iterations.
        let search = run_spec(
            &spec("sarsop").with_target(Target::Gap(1e-6)).max_iterations(200), &model);
        let exact = run_spec(&to(spec("exact"), 1e-7).max_iterations(6), &model);
        let mut pbvi = to(spec("pbvi"), 1e-7).max_iterations(30);
        let mut perseus = to(spec("perseus"), 1e-7).max_iterations(30);
        if let tandem_solvers::SolverKind::Pbvi(c) = &mut pbvi.solver {
            (c.max_points, c.seed) = (30, 1);
        }
        if let tandem_solvers::SolverKind::Perseus(c) = &mut perseus.solver {
            (c.points, c.seed) = (30, 1);
        }
        let (pbvi, perseus) = (run_spec(&pbvi, &model), run_spec(&perseus, &model));
        let lowers = [
            ("blind", blind.report.lower_b0.unwrap()),
            ("pbvi", pbvi.report.lower_b0.unwrap()),
            ("perseus", perseus.report.lower_b0.unwrap()),
            ("search", search.report.lower_b0.unwrap()),
            ("exact", exact.report.lower_b0.unwrap()),
        ];
        let mut uppers = vec![
            ("search", search.report.upper_b0.unwrap()),
            ("fib", fib.report.upper_b0.unwrap()),
            ("qmdp", qmdp.report.value_b0),
        ];
        if let Some(u) = exact.report.upper_b0 {
            uppers.push(("exact", u));
        }
        for (ln, lo) in lowers {
            prop_assert!(lo >= lowers[0].1 - TOLERANCE, "{ln} {lo} below blind");
            for &(un, up) in &uppers {
                prop_assert!(lo <= up + TOLERANCE, "{ln} {lo} above {un} {up}");
            }
        }
        prop_assert!(fib.report.value_b0 <= qmdp.report.value_b0 + TOLERANCE);
    }
}
