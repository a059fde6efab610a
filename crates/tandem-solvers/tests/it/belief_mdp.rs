//! The belief-MDP: the Freudenthal grid's vertices and interpolation, Tiger's upper bounds
//! at every resolution, the MDP bound at resolution 1, the lookahead policy, and the size
//! limits.

use crate::common;

use std::sync::Arc;

use common::{belief_mdp, grid_policy, rng, run_spec, spec, tiger, tight, with_sweep};
use tandem_pomdp::{Belief, Momdp, Names, Policy, PomdpBuilder};
use tandem_solvers::{
    Budget, FreudenthalGrid, Problem, SolverError, Sweep, TerminationReason, grid_vertices,
    simplex_vertices, solve,
};

/// The belief-MDP at resolution `m` on `model` within `budget`.
fn attempt(
    model: &Arc<Momdp>,
    m: u32,
    budget: &Budget,
) -> Result<tandem_solvers::Solved, SolverError> {
    solve(
        &tight(belief_mdp(m, Sweep::GaussSeidel)),
        &Problem::new(Arc::clone(model)),
        budget,
        |_| {},
    )
}

/// Solves `model` at resolution `m` to 1e-10 and returns the report's V(b0).
fn belief_mdp_value(model: &Arc<Momdp>, m: u32, sweep: Sweep) -> f64 {
    let solved = run_spec(&tight(belief_mdp(m, sweep)), model);
    assert_eq!(solved.report.termination, TerminationReason::Converged);
    assert_eq!(
        solved.report.grid_vertices,
        Some(grid_vertices(model, m) as usize)
    );
    solved.report.value_b0
}

#[test]
fn the_grid_of_resolution_m_over_n_values_has_c_m_plus_n_minus_1_vertices() {
    assert_eq!(simplex_vertices(1, 7), 1);
    assert_eq!(simplex_vertices(2, 10), 11);
    assert_eq!(simplex_vertices(3, 2), 6);
    assert_eq!(simplex_vertices(4, 4), 35);
    assert_eq!(simplex_vertices(60, 3), 37_820);
    // Far beyond any memory: saturates instead of overflowing.
    assert_eq!(simplex_vertices(801, 100), u128::MAX);
}

/// A flat model over `n` states (the dynamics do not matter to the grid).
fn flat(n: usize) -> Momdp {
    let mut b = PomdpBuilder::new(Names::Count(n), Names::Count(1), Names::Count(1), 0.9);
    for s in 0..n {
        b.transition(s, 0, s, 1.0);
        b.initial(s, 1.0 / n as f64);
    }
    b.build().unwrap()
}

#[test]
fn grid_vertices_are_the_beliefs_on_the_lattice_of_step_1_over_m_each_once() {
    let model = flat(3);
    let grid = FreudenthalGrid::new(&model, 2, u64::MAX).unwrap();
    let vertices: Vec<Vec<f64>> = (0..grid.len())
        .map(|v| grid.vertex(v).probs().to_vec())
        .collect();
    // In vertex order: lexicographic in the tail sums (x_1, x_2) = (m·(b1+b2), m·b2).
    let expected = [
        [1.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 1.0, 0.0],
        [0.0, 0.5, 0.5],
        [0.0, 0.0, 1.0],
    ];
    assert_eq!(vertices, expected);
    // Each vertex interpolates to itself alone.
    for v in 0..grid.len() {
        assert_eq!(grid.interpolate(&grid.vertex(v)), vec![(v, 1.0)]);
    }
}

/// Interpolates `probs` over a flat model at resolution `m` and checks that the weights
/// are positive, sum to 1 and recombine the vertices into the belief.
fn check_interpolation(probs: &[f64], m: u32) {
    let model = flat(probs.len());
    let grid = FreudenthalGrid::new(&model, m, u64::MAX).unwrap();
    let b = Belief::new(&model, 0, probs.to_vec()).unwrap();
    let weights = grid.interpolate(&b);
    assert!(weights.len() <= probs.len());
    assert!(weights.iter().all(|&(_, w)| w > 0.0));
    let total: f64 = weights.iter().map(|&(_, w)| w).sum();
    assert!((total - 1.0).abs() < 1e-12, "weights sum to {total}");
    for (i, &p) in probs.iter().enumerate() {
        let back: f64 = weights
            .iter()
            .map(|&(v, w)| w * grid.vertex(v).probs()[i])
            .sum();
        assert!((back - p).abs() < 1e-12, "b({i}): {back} vs {p}");
    }
}

#[test]
fn interpolation_weights_are_barycentric_and_recombine_the_belief() {
    check_interpolation(&[0.5, 0.5], 1);
    check_interpolation(&[0.3, 0.7], 10);
    check_interpolation(&[0.2, 0.3, 0.5], 4);
    check_interpolation(&[0.1, 0.15, 0.25, 0.5], 3);
    check_interpolation(&[0.0, 0.0, 1.0, 0.0], 5);
    check_interpolation(&[1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0], 7);
    // Ties in the fractional parts.
    check_interpolation(&[0.25, 0.25, 0.25, 0.25], 2);
}

#[test]
fn tiger_belief_mdp_upper_bounds_the_optimum_at_every_resolution() {
    let model = Arc::new(tiger());
    for m in (1..=10).chain([20, 50, 100]) {
        let v = belief_mdp_value(&model, m, Sweep::GaussSeidel);
        assert!(v >= 19.37, "m = {m}: V(b0) = {v}");
    }
}

#[test]
fn tiger_belief_mdp_is_loose_at_m_10_and_within_a_tenth_of_a_percent_at_m_100() {
    let model = Arc::new(tiger());
    let at_10 = belief_mdp_value(&model, 10, Sweep::Jacobi);
    assert!((at_10 - 28.19).abs() < 0.01, "m = 10: {at_10}");
    let at_100 = belief_mdp_value(&model, 100, Sweep::GaussSeidel);
    assert!((at_100 - 19.37).abs() <= 0.001 * 19.37, "m = 100: {at_100}");
}

#[test]
fn at_resolution_1_the_belief_mdp_is_the_mdp_bound() {
    // The corners are the states, and interpolating a posterior on the corners gives back
    // T: the grid MDP is the MDP, and V(b0) = Σ b0(s) V_MDP(s).
    let model = tiger();
    let mdp = run_spec(
        &tight(with_sweep(spec("value-iteration"), Sweep::GaussSeidel)),
        &model,
    );
    let v = belief_mdp_value(&Arc::new(model), 1, Sweep::GaussSeidel);
    assert!((v - mdp.report.value_b0).abs() < 1e-6, "{v}");
}

#[test]
fn the_lookahead_policy_listens_at_b0_and_opens_the_far_door_when_sure() {
    let model = Arc::new(tiger());
    let solved = run_spec(&tight(belief_mdp(20, Sweep::GaussSeidel)), &model);
    let policy = grid_policy(&solved);
    let b0 = model.initial_belief().unwrap();
    assert_eq!(policy.action(&b0, &mut rng()), 0);
    let sure_left = Belief::new(&model, 0, vec![0.98, 0.02]).unwrap();
    assert_eq!(policy.action(&sure_left, &mut rng()), 2);
    // Its value is the interpolation, which at b0 is the report's value.
    assert!((policy.value(&b0).unwrap() - solved.report.value_b0).abs() < 1e-12);
    // Between vertices too: the lookahead at a vertex agrees with the interpolation up to
    // the residual.
    let q = policy.q_values(&b0);
    let best = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!((best - solved.report.value_b0).abs() < 1e-8);
}

#[test]
fn a_mixed_observability_model_gets_one_grid_per_observed_part() {
    // x0 with three hidden values, x1 with one: at m = 2, 6 + 1 vertices.
    let mut b = PomdpBuilder::new(Names::Count(4), Names::Count(2), Names::Count(1), 0.9)
        .observed_parts(Names::Count(2), vec![0, 3, 4]);
    for s in 0..3 {
        // Action 0 keeps the hidden value; action 1 reaches x1 and earns by state.
        b.transition(s, 0, s, 1.0).transition(s, 1, 3, 1.0);
        b.reward(s, 1, s as f64);
        b.initial(s, 1.0 / 3.0);
    }
    b.transition(3, 0, 3, 1.0).transition(3, 1, 3, 1.0);
    let model = Arc::new(b.build().unwrap());
    assert_eq!(grid_vertices(&model, 2), 7);
    let solved = run_spec(&tight(belief_mdp(2, Sweep::Jacobi)), &model);
    assert_eq!(solved.report.grid_vertices, Some(7));
    // Nothing is learnt at x0 (action 0 reveals nothing, action 1 leaves x0), so the
    // optimum is to take action 1 at once: Σ b0(s) · s = 1. The grid is exact here.
    assert!((solved.report.value_b0 - 1.0).abs() < 1e-8);
    assert_eq!(grid_policy(&solved).grid().vertices_of(1), 6..7);
}

#[test]
fn a_grid_beyond_what_a_grid_can_index_is_refused_with_its_size() {
    let model = Arc::new(flat(60));
    // C(68, 9) = 4.9e10 vertices, beyond 32-bit vertex numbers.
    let err = attempt(&model, 9, &Budget::unlimited()).unwrap_err();
    assert!(matches!(err, SolverError::GridTooLarge { .. }));
    insta::assert_snapshot!(err.to_string(), @"the belief grid at resolution 9 would have 49280065120 vertices, more than the 4294967295 a grid can index (lower the resolution)");
    // Far beyond counting: the count saturates.
    let err = attempt(&model, 100, &Budget::unlimited()).unwrap_err();
    insta::assert_snapshot!(err.to_string(), @"the belief grid at resolution 100 would have more than 3.4e38 vertices, more than the 4294967295 a grid can index (lower the resolution)");
}

#[test]
fn a_grid_mdp_over_the_memory_limit_is_refused_with_its_size() {
    // The memory limit governs the grid's size: 595,665 vertices need more than 1 MB.
    let err = attempt(
        &Arc::new(flat(60)),
        4,
        &Budget::unlimited().with_memory_limit(1_000_000),
    )
    .unwrap_err();
    assert!(matches!(err, SolverError::GridTooManyBytes { .. }));
    let model = Arc::new(tiger());
    // The estimate (at least one transition per row, and the grid's own tables) already
    // exceeds 10 kB.
    let err = attempt(&model, 1000, &Budget::unlimited().with_memory_limit(10_000)).unwrap_err();
    assert!(matches!(err, SolverError::GridTooManyBytes { .. }));
    insta::assert_snapshot!(err.to_string(), @"the belief-grid MDP at resolution 1000 (1001 vertices) needs at least 116136 bytes, more than the memory limit of 10000 bytes (lower the resolution or raise the limit)");
    // Above the estimate but below what building needs: refused while building.
    let err = attempt(
        &model,
        1000,
        &Budget::unlimited().with_memory_limit(117_000),
    )
    .unwrap_err();
    insta::assert_snapshot!(err.to_string(), @"the belief-grid MDP at resolution 1000 (1001 vertices) needs at least 120960 bytes, more than the memory limit of 117000 bytes (lower the resolution or raise the limit)");
}

#[test]
fn resolution_zero_is_refused() {
    let err = attempt(&Arc::new(tiger()), 0, &Budget::unlimited()).unwrap_err();
    insta::assert_snapshot!(err.to_string(), @"invalid grid resolution: it must be at least 1");
}
