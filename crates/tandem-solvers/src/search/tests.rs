//! The search's invariant that both bounds a child contributes are bounds at the child's
//! posterior itself, whatever its node's belief left to the corners: checked against exact
//! value iteration at every child of every expanded node after a run of trials. And every
//! phase of a trial after its descent (the backups, the pruning, the sweeps) stops when the
//! budget says stop, doing nothing more.

use std::time::Instant;

use tandem_pomdp::{Belief, Momdp};

use super::SarsopStyleSearch;
use crate::bounds::margin;
use crate::core::budget::Budget;
use crate::core::run::{Convergence, Solver, Step, Target, run};
use crate::exact::{ExactConfig, IncrementalPruning};

/// Exact value iteration's bracket of V*(b): its vectors' value, and that plus the margin of
/// its last residual.
struct Optimum {
    vectors: tandem_pomdp::AlphaVectors,
    margin: f64,
}

impl Optimum {
    fn of(model: &Momdp) -> Optimum {
        let solver = IncrementalPruning::new(model, ExactConfig::new()).unwrap();
        let convergence = Convergence {
            target: Target::Residual(1e-7),
            max_iterations: None,
        };
        let solved = run(
            solver,
            &convergence,
            &Budget::unlimited(),
            Instant::now(),
            |_| {},
        );
        let residual = solved.report.residual.unwrap();
        Optimum {
            vectors: solved.policy.vectors,
            margin: margin(model.discount(), residual),
        }
    }

    fn bracket(&self, model: &Momdp, x: usize, idx: &[u32], p: &[f64]) -> (f64, f64) {
        let mut dense = vec![0.0; model.hidden_len(x)];
        for (&i, &q) in idx.iter().zip(p) {
            dense[i as usize] = q;
        }
        let total: f64 = dense.iter().sum();
        dense.iter_mut().for_each(|q| *q /= total);
        let v = self
            .vectors
            .value(&Belief::new(model, x, dense).unwrap())
            .unwrap();
        (v, v + self.margin)
    }
}

/// Runs `trials` trials on `model`, then checks at every child of every expanded node that
/// its lower share is at most V* at its posterior and its upper share at least V*; returns
/// how many children had a tail.
fn check(model: &Momdp, trials: usize) -> usize {
    let optimum = Optimum::of(model);
    let budget = Budget::unlimited();
    let mut search = SarsopStyleSearch::new(model, Default::default(), &budget).unwrap();
    for _ in 0..trials {
        if !matches!(search.step(&budget), Step::Gap { .. }) {
            panic!("a trial stopped");
        }
    }
    let mut with_tails = 0;
    let n_a = model.num_actions();
    for n in 0..search.nodes.len() {
        let node = search.nodes[n];
        if node.edges == super::node::NONE {
            continue;
        }
        for a in 0..n_a {
            let e = search.edges[node.edges as usize + a];
            for c in e.first..e.first + e.len {
                let c = c as usize;
                let child = search.children[c];
                search.refresh_child_lower(c);
                let (x, idx, p) = search.beliefs.get(child.node as usize);
                // The posterior: the node's belief, and what it left to the corners.
                let (mut pi, mut pp) = (idx.to_vec(), p.to_vec());
                if let Some(t) = search.tails.get(c).filter(|t| t.len > 0) {
                    with_tails += 1;
                    pp.iter_mut().for_each(|q| *q *= t.keep);
                    let r = t.first as usize..(t.first + t.len) as usize;
                    pi.extend_from_slice(&search.tail_idx[r.clone()]);
                    pp.extend_from_slice(&search.tail_p[r]);
                }
                let (lo_opt, up_opt) = optimum.bracket(model, x, &pi, &pp);
                let (lo, up) = (
                    search.child_lo(c) / child.prob,
                    search.child_up(c) / child.prob,
                );
                let tol = 1e-9 * (1.0 + lo_opt.abs());
                assert!(
                    lo <= up_opt + tol && up >= lo_opt - tol,
                    "child {c} of node {n}: [{lo}, {up}], V* in [{lo_opt}, {up_opt}]"
                );
            }
        }
    }
    with_tails
}

#[test]
fn every_childs_bounds_are_bounds_at_its_posterior_whatever_its_node_left_to_the_corners() {
    // Tiger's listening leaves posteriors such as (0.9999, 0.0001) that lose their smaller
    // entry to the corner.
    let tiger = tandem_testkit::tiger();
    assert!(check(&tiger, 200) > 0, "no child of Tiger left a tail");
    let tiger_75 = tandem_testkit::tiger_with_discount(0.75);
    assert!(
        check(&tiger_75, 200) > 0,
        "no child of Tiger at 0.75 left a tail"
    );
}

#[test]
fn every_phase_after_the_descent_stops_when_told_and_does_nothing_more() {
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;

    use crate::core::budget::Stop;
    // A flat model of 40 states with one observation (corner trials, sweeps): after 150
    // trials it holds a path, vectors and points to prune, and a graph to sweep.
    let model = tandem_testkit::random_sparse(3, 40, 3, 4, 0.9);
    let unlimited = Budget::unlimited();
    let mut search = SarsopStyleSearch::new(&model, Default::default(), &unlimited).unwrap();
    assert!(search.corner_model());
    for _ in 0..150 {
        assert!(matches!(search.step(&unlimited), Step::Gap { .. }));
    }
    assert!(!search.path.is_empty());
    // Every pruning due: the vectors and points of x = 0 have grown "enough".
    search.config.prune_growth = -1.0;
    let expired = Budget::unlimited().with_deadline(Instant::now());
    let interrupted = Budget::unlimited().with_interrupt(Arc::new(AtomicBool::new(true)));
    for (budget, reason) in [
        (&expired, Stop::TimeLimit),
        (&interrupted, Stop::Interrupted),
    ] {
        let stats = search.stats();
        let ups: Vec<f64> = search.nodes.iter().map(|n| n.up).collect();
        let los: Vec<f64> = search.nodes.iter().map(|n| n.lo).collect();
        assert_eq!(search.back_up_path(budget), Some(reason));
        search.touched = vec![0];
        assert_eq!(search.prune_touched(budget), Some(reason));
        assert_eq!(search.sweep_upper(3, budget), Some(reason));
        // Nothing was backed up, pruned or swept, and no bound moved.
        let after = search.stats();
        assert_eq!(
            (after.backups, after.vectors, after.points, after.sweeps),
            (stats.backups, stats.vectors, stats.points, stats.sweeps),
            "{reason:?}"
        );
        assert!(search.nodes.iter().map(|n| n.up).eq(ups.iter().copied()));
        assert!(search.nodes.iter().map(|n| n.lo).eq(los.iter().copied()));
    }
    // Not told to stop, the same phases do their work.
    let stats = search.stats();
    let path = search.path.len() as u64;
    assert_eq!(search.back_up_path(&unlimited), None);
    assert_eq!(search.stats().backups, stats.backups + path);
    let stats = search.stats();
    search.touched = vec![0];
    assert_eq!(search.prune_touched(&unlimited), None);
    let after = search.stats();
    assert!(
        after.vectors + after.points < stats.vectors + stats.points,
        "nothing pruned: {stats:?} then {after:?}"
    );
    assert_eq!(search.sweep_upper(3, &unlimited), None);
    assert_eq!(search.stats().sweeps, stats.sweeps + 1);
}
