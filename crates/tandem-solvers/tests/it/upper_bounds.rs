//! The search's two upper bounds, the sawtooth and the interpolation by linear programming
//! (`--upper lp`): their names, the linear program's bound never below the optimum that exact
//! value iteration finds on tiny random models, and both bracketing the optimum on every
//! shared benchmark file with a discount below 1 (skipping, and saying so, where the files
//! are absent), the upper bound never rising.

use crate::common;
use crate::start_bounds::{exact_bracket, tiny};

use common::spec;
use tandem_pomdp::{Momdp, parse_pomdp};
use tandem_solvers::{
    Budget, Problem, SearchConfig, SolverKind, SolverSpec, Target, UpperBound, solve,
};
use tandem_testkit::{REFERENCES, shared_pomdp};

/// The search with upper bound `upper`, for `trials` trials at most (to a gap of 1e-9).
fn search(upper: UpperBound, trials: u64) -> SolverSpec {
    SolverSpec::new(SolverKind::Sarsop(SearchConfig {
        upper,
        ..SearchConfig::default()
    }))
    .with_target(Target::Gap(1e-9))
    .max_iterations(trials)
}

/// The bounds at b0 after the run, and every upper bound the observer saw.
fn bounds(spec: &SolverSpec, model: &Momdp) -> ((f64, f64), Vec<f64>) {
    let mut uppers = Vec::new();
    let solved = solve(
        spec,
        &Problem::new(model.clone()),
        &Budget::unlimited(),
        |p| uppers.push(p.upper_b0.unwrap()),
    )
    .unwrap();
    let r = &solved.report;
    ((r.lower_b0.unwrap(), r.upper_b0.unwrap()), uppers)
}

#[test]
fn the_upper_bounds_are_named_sawtooth_and_lp() {
    assert_eq!(SearchConfig::default().upper, UpperBound::Sawtooth);
    for name in UpperBound::NAMES {
        let upper: UpperBound = name.parse().unwrap();
        assert_eq!(upper.to_string(), name);
    }
    let err = "simplex".parse::<UpperBound>().unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown upper bound `simplex`; the upper bounds are sawtooth and lp"
    );
    // The setting round-trips through a specification's serde form, as policy files keep it.
    let spec = search(UpperBound::Lp, 5);
    let json = serde_json::to_string(&spec).unwrap();
    assert!(json.contains("\"upper\":\"lp\""), "{json}");
    assert_eq!(serde_json::from_str::<SolverSpec>(&json).unwrap(), spec);
}

#[test]
fn the_linear_programs_upper_bound_is_never_below_the_exact_optimum() {
    for seed in 0..8 {
        let model = tiny(100 + seed, 3, 3, 2);
        let (lo_opt, up_opt) = exact_bracket(&model);
        for upper in [UpperBound::Lp, UpperBound::Sawtooth] {
            let ((lo, up), uppers) = bounds(&search(upper, 300), &model);
            assert!(
                up >= lo_opt - 1e-9 && lo <= up_opt + 1e-9,
                "seed {seed}, {upper}: [{lo}, {up}], optimum in [{lo_opt}, {up_opt}]"
            );
            assert!(
                uppers.windows(2).all(|w| w[1] <= w[0] + 1e-12),
                "{upper} rose"
            );
        }
    }
}

/// Where SARSOP's own bounds pin the optimum (`../shared/pomdp/README.md`).
fn optimum_bracket(file: &str) -> Option<(f64, f64)> {
    match file {
        "tiger.95.POMDP" | "Tiger.pomdp" => Some((19.3711, 19.3721)),
        "RockSample_4_4.pomdp" => Some((17.92445, 17.92455)),
        _ => None,
    }
}

#[test]
fn both_upper_bounds_bracket_the_optimum_on_every_shared_file() {
    for r in REFERENCES.iter().filter(|r| r.discount < 1.0) {
        let Some(path) = shared_pomdp(r.file) else {
            return;
        };
        let model = parse_pomdp(&std::fs::read_to_string(path).unwrap()).unwrap();
        let trials = if model.num_states() > 50 { 150 } else { 600 };
        let fib = common::run_spec(&common::tight(spec("fib")), &model)
            .report
            .upper_b0
            .unwrap();
        let runs = [UpperBound::Sawtooth, UpperBound::Lp]
            .map(|upper| (upper, bounds(&search(upper, trials), &model)));
        for (upper, ((lo, up), uppers)) in &runs {
            assert!(lo <= up, "{}, {upper}: [{lo}, {up}]", r.file);
            assert!(
                *up <= fib + 1e-6,
                "{}, {upper}: {up} above FIB {fib}",
                r.file
            );
            assert!(
                uppers.windows(2).all(|w| w[1] <= w[0] + 1e-12),
                "{}, {upper}: the upper bound rose",
                r.file
            );
            // Each upper bound lies above every lower bound, its own and the other's.
            for (other, ((other_lo, _), _)) in &runs {
                assert!(
                    other_lo <= &(up + 1e-9),
                    "{}: {other}'s lower {other_lo} above {upper}'s upper {up}",
                    r.file
                );
            }
            if let Some((lo_opt, up_opt)) = optimum_bracket(r.file) {
                assert!(
                    *up >= lo_opt - 1e-6 && *lo <= up_opt + 1e-6,
                    "{}, {upper}: [{lo}, {up}], optimum in [{lo_opt}, {up_opt}]",
                    r.file
                );
            }
        }
    }
}
