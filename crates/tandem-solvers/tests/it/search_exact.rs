//! The search's bounds against exact value iteration (incremental pruning, an independent
//! solver): after a fixed number of trials both bounds at b0 are within 1e-3 of the optimum
//! on tiny random models (noisy observations, whose posteriors leave tails to the corners,
//! and certain ones) and on a small pursuit like Tag (the regression of issue 28: leaving a
//! pursuit's unlikely positions to the corners stalled Tag's lower bound); and a budget that
//! has already expired, or a set interrupt flag, stops the set-up before any sweep with the
//! right reason and bounds that still bracket the optimum.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use tandem_pomdp::{Momdp, Names, PomdpBuilder};
use tandem_solvers::{
    Budget, Convergence, SarsopStyleSearch, SearchConfig, Solver, Step, Target, TerminationReason,
    run,
};

use crate::start_bounds::{exact_bracket, tiny, tiny_observing};

/// The bounds at b0 after `trials` trials of the search (fewer if its gap closes).
fn after(model: &Momdp, trials: usize) -> (f64, f64) {
    let budget = Budget::unlimited();
    let mut search = SarsopStyleSearch::new(model, SearchConfig::default(), &budget).unwrap();
    let mut bounds = search.bounds();
    for _ in 0..trials {
        match search.step(&budget) {
            Step::Gap { lower, upper } => bounds = (lower, upper),
            other => panic!("a trial stopped: {other:?}"),
        }
        if bounds.1 - bounds.0 <= 1e-9 {
            break;
        }
    }
    bounds
}

/// Checks that both bounds after `trials` trials are within `tolerance` of the optimum,
/// which exact value iteration pins to `[lo_opt, up_opt]`.
fn check_closed(what: &str, model: &Momdp, trials: usize, tolerance: f64) {
    let (lo_opt, up_opt) = exact_bracket(model);
    assert!(up_opt - lo_opt < 1e-4, "{what}: exact [{lo_opt}, {up_opt}]");
    let (lo, up) = after(model, trials);
    assert!(
        lo <= up_opt + 1e-9 && up >= lo_opt - 1e-9,
        "{what}: [{lo}, {up}] misses the optimum in [{lo_opt}, {up_opt}]"
    );
    assert!(
        lo >= lo_opt - tolerance && up <= up_opt + tolerance,
        "{what}: after {trials} trials [{lo}, {up}], optimum in [{lo_opt}, {up_opt}]"
    );
}

#[test]
fn on_tiny_random_models_both_bounds_close_on_the_exact_optimum() {
    for seed in 0..6 {
        check_closed(
            &format!("noisy, seed {seed}"),
            &tiny(seed, 3, 3, 2),
            300,
            1e-3,
        );
        // Nearly certain observations: posteriors keep entries of 1e-4, left to the corners.
        let observing = tiny_observing(seed, 3, 3, 2, Some(2e-4));
        check_closed(&format!("observing, seed {seed}"), &observing, 300, 1e-3);
        // Certain observations (no tails).
        let certain = tiny_observing(seed, 3, 3, 3, Some(0.0));
        check_closed(&format!("certain, seed {seed}"), &certain, 300, 1e-3);
    }
}

/// A pursuit like Tag on a corridor of `cells` cells: the robot (starting in cell 0, its
/// moves certain, so its cell is known) moves west or east for -1, or tags for +10 if the target shares its
/// cell (then the chase is over: an absorbing state worth 0) and -10 if not. The target,
/// anywhere at the start, steps away from the robot with probability 0.8 (where it
/// can) and stays otherwise. The observation is whether the target is in the robot's cell,
/// read wrongly with probability `noise`. Discount 0.75, so that exact value iteration
/// converges in a second.
pub fn pursuit(cells: usize, noise: f64) -> Momdp {
    let n = cells;
    let tagged = n * n;
    let state = |r: usize, t: usize| r * n + t;
    let obs = |_: usize, same: bool| usize::from(same);
    let mut b = PomdpBuilder::new(
        Names::Count(n * n + 1),
        Names::Count(3),
        Names::Count(2),
        0.75,
    );
    for r in 0..n {
        for t in 0..n {
            let s = state(r, t);
            for a in 0..3 {
                let r2 = match a {
                    0 => r.saturating_sub(1),
                    1 => (r + 1).min(n - 1),
                    _ => r,
                };
                if a == 2 {
                    if r == t {
                        b.transition(s, a, tagged, 1.0).reward(s, a, 10.0);
                        continue;
                    }
                    b.reward(s, a, -10.0);
                } else {
                    b.reward(s, a, -1.0);
                }
                // The target steps away from the robot's new cell where it can.
                let away = if t > r2 || (t == r2 && t + 1 < n) {
                    (t + 1).min(n - 1)
                } else {
                    t.saturating_sub(1)
                };
                if away == t {
                    b.transition(s, a, state(r2, t), 1.0);
                } else {
                    b.transition(s, a, state(r2, away), 0.8)
                        .transition(s, a, state(r2, t), 0.2);
                }
            }
        }
    }
    for a in 0..3 {
        b.transition(tagged, a, tagged, 1.0).reward(tagged, a, 0.0);
        b.observation(a, tagged, obs(0, true), 1.0);
        for r in 0..n {
            for t in 0..n {
                let same = r == t;
                if noise > 0.0 {
                    b.observation(a, state(r, t), obs(r, same), 1.0 - noise);
                    b.observation(a, state(r, t), obs(r, !same), noise);
                } else {
                    b.observation(a, state(r, t), obs(r, same), 1.0);
                }
            }
        }
    }
    for t in 0..n {
        b.initial(state(0, t), 1.0 / n as f64);
    }
    b.build().unwrap()
}

#[test]
fn on_a_small_pursuit_like_tag_the_lower_bound_reaches_the_optimum() {
    // Certain observations, as Tag's: posteriors keep their small entries whole.
    check_closed("pursuit", &pursuit(2, 0.0), 2000, 1e-3);
    // A noisy reading of the target: posteriors leave tails to the corners, and the lower
    // bound still closes on the optimum.
    check_closed("noisy pursuit", &pursuit(2, 0.1), 2000, 1e-3);
}

#[test]
fn an_expired_budget_or_a_set_interrupt_stops_the_set_up_with_its_reason_and_valid_bounds() {
    let model = pursuit(2, 0.1);
    let (lo_opt, up_opt) = exact_bracket(&model);
    let expired = || Budget::unlimited().with_deadline(Instant::now());
    let interrupted = || Budget::unlimited().with_interrupt(Arc::new(AtomicBool::new(true)));
    for (budget, reason) in [
        (expired(), TerminationReason::TimeLimit),
        (interrupted(), TerminationReason::Interrupted),
    ] {
        let search = SarsopStyleSearch::new(&model, SearchConfig::default(), &budget).unwrap();
        // No starting table finished a sweep: the set-up looked at the budget first.
        let start = search.stats().start;
        assert_eq!(
            (start.mdp, start.fib, start.blind, start.policy),
            (0, 0, 0, 0),
            "{start:?}"
        );
        let (lo, up) = search.bounds();
        assert!(
            lo <= up_opt + 1e-9 && up >= lo_opt - 1e-9 && lo.is_finite() && up.is_finite(),
            "{reason:?}: [{lo}, {up}], optimum in [{lo_opt}, {up_opt}]"
        );
        let convergence = Convergence {
            target: Target::Gap(1e-6),
            max_iterations: None,
        };
        let solved = run(search, &convergence, &budget, Instant::now(), |_| {});
        assert_eq!(solved.report.termination, reason);
        assert_eq!(solved.report.iterations, 0);
        assert_eq!(solved.report.lower_b0, Some(lo));
        assert_eq!(solved.report.upper_b0, Some(up));
    }
}
