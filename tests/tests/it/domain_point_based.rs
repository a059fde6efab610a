//! The point-based and search solvers on the domain's `grid-3`: each lower bound at b0 lies
//! between the blind bound and the belief-MDP and QMDP upper bounds, and the simulated
//! return of its policy against the `model` human (the robot's own model of the human, so
//! that returns can be checked against values) is not below that lower bound by more than
//! the 99% interval.

use std::sync::Arc;

use tandem_humans::HumanKind;
use tandem_model::{DomainModel, Scenario};
use tandem_sim::{BatchConfig, DomainWorld, Z99, run_batch};
use tandem_solvers::{Solved, SolverKind, SolverSpec, Sweep, Target};
use tandem_testkit::solving::{belief_mdp, pbvi, perseus, run_spec, spec};

/// `spec` converging to a residual of `target`.
fn to(spec: SolverSpec, target: f64) -> SolverSpec {
    spec.with_target(Target::Residual(target))
}

const EPISODES: u64 = 2000;

#[test]
fn on_grid_3_point_based_lower_bounds_are_bracketed_and_their_policies_earn_them() {
    let dm = DomainModel::new(Scenario::grid(3)).unwrap();
    let momdp = Arc::new(dm.momdp());
    let blind = run_spec(&to(spec("blind"), 1e-9), &momdp)
        .report
        .lower_b0
        .unwrap();
    let qmdp = run_spec(&to(spec("qmdp"), 1e-9), &momdp).report.value_b0;
    let grid = |m| {
        run_spec(&to(belief_mdp(m, Sweep::GaussSeidel), 1e-9), &momdp)
            .report
            .value_b0
    };
    let uppers = [
        ("qmdp", qmdp),
        ("belief-mdp m=1", grid(1)),
        ("belief-mdp m=2", grid(2)),
    ];
    // Iteration caps, not time limits, so that a slow machine checks the same bounds.
    let solved: Vec<(&str, Solved)> = vec![
        (
            "pbvi",
            run_spec(&to(pbvi(2000, 3), 1e-6).max_iterations(2000), &momdp),
        ),
        (
            "perseus",
            run_spec(&to(perseus(2000, 3), 1e-6).max_iterations(2000), &momdp),
        ),
        (
            "sarsop",
            run_spec(
                &spec("sarsop")
                    .with_target(Target::RelativeGap(1e-3))
                    .max_iterations(20_000),
                &momdp,
            ),
        ),
    ];
    let horizon = dm.domain().scenario().horizon;
    for (name, s) in &solved {
        let lower = s.report.lower_b0.unwrap();
        assert!(lower >= blind - 1e-6, "{name}: {lower} below blind {blind}");
        for (un, up) in uppers {
            assert!(lower <= up + 1e-6, "{name}: {lower} above {un} {up}");
        }
        let config = BatchConfig {
            episodes: EPISODES,
            seed: 11,
            horizon,
        };
        let batch = run_batch(
            || DomainWorld::new(&dm, &momdp, HumanKind::Model.build()),
            &s.policy,
            config,
            &|_| {},
            None,
        )
        .unwrap();
        let ret = &batch.summary.discounted_return;
        let half = ret.half_width(Z99, batch.episodes.len());
        assert!(
            ret.mean >= lower - half,
            "{name}: simulated return {} ± {half} is below its lower bound {lower}",
            ret.mean
        );
    }
}

#[test]
fn guided_walks_give_perseus_the_chains_of_points_its_values_need() {
    // Alpha vectors are per observed part, so a value reaches b0 only through a chain of
    // points, one per step of the plan: random walks rarely carry a plan out.
    let dm = DomainModel::new(Scenario::grid(3)).unwrap();
    let momdp = dm.momdp();
    let blind = run_spec(&to(spec("blind"), 1e-6), &momdp)
        .report
        .lower_b0
        .unwrap();
    let perseus = |guided: f64| {
        let mut spec = to(perseus(1000, 1), 1e-6);
        if let SolverKind::Perseus(config) = &mut spec.solver {
            config.guided = guided;
        }
        run_spec(&spec, &momdp).report.lower_b0.unwrap()
    };
    let (random, guided) = (perseus(0.0), perseus(0.9));
    eprintln!("grid-3: blind {blind:.4}, random walks {random:.4}, guided walks {guided:.4}");
    assert!(random >= blind - 1e-9 && guided >= blind - 1e-9);
    assert!(guided > random + 5.0, "guided {guided} vs random {random}");
}
