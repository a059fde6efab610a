//! The solvers beyond the paper's through the binary: every one solves Tiger and `solve
//! --json` reports the bounds of the bounded ones, a POMCP policy file makes `simulate` plan
//! online (the same seed giving the same numbers), a flag given to a solver it does not
//! apply to is a usage error, and exact value iteration refuses a large model.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common;

use common::{TIGER, tandem};

fn json(args: &[&str]) -> Value {
    let r = tandem(args);
    assert_eq!(r.code, 0, "tandem {args:?} failed: {}", r.stderr);
    serde_json::from_str(&r.stdout).expect("stdout is one JSON object")
}

/// A fresh directory holding `tiger.pomdp`.
fn scratch() -> PathBuf {
    let dir = common::scratch_dir("solvers");
    std::fs::write(dir.join("tiger.pomdp"), TIGER).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn every_new_solver_solves_tiger_and_reports_its_bounds() {
    let dir = scratch();
    let tiger = dir.join("tiger.pomdp");
    // Tiger's optimum lies in [19.3711, 19.3721] (SARSOP's own bounds); blind is -20 and FIB
    // 87.1795. Each solver's bounds must lie where it can reach, not merely between the
    // starting values: (solver, extra flags, termination, lower bound's window, upper
    // bound's window).
    type Window = Option<(f64, f64)>;
    let cases: [(&str, &[&str], &str, Window, Window); 8] = [
        ("fib", &[], "converged", None, Some((87.1794, 87.1796))),
        (
            "blind",
            &[],
            "converged",
            Some((-20.0 - 1e-6, -20.0 + 1e-6)),
            None,
        ),
        (
            "pbvi",
            &["--points", "64", "--seed", "3"],
            "converged",
            Some((19.3701, 19.3721)),
            None,
        ),
        (
            "perseus",
            &["--points", "200", "--seed", "3"],
            "converged",
            Some((19.3701, 19.3721)),
            None,
        ),
        (
            "sarsop",
            &["--target-gap", "1e-3"],
            "converged",
            Some((19.3701, 19.3721)),
            Some((19.3711, 19.3731)),
        ),
        (
            "sarsop",
            &["--target-gap", "1e-3", "--upper", "lp"],
            "converged",
            Some((19.3701, 19.3721)),
            Some((19.3711, 19.3731)),
        ),
        (
            "exact",
            &["--epsilon", "1e-4"],
            "converged",
            Some((19.3661, 19.3721)),
            Some((19.3711, 19.3771)),
        ),
        (
            "pomcp",
            &["--simulations", "200", "--seed", "1"],
            "online",
            None,
            None,
        ),
    ];
    for (solver, extra, termination, lower, upper) in cases {
        let out = dir.join(format!("{solver}.policy"));
        let mut args = vec![
            "solve",
            s(&tiger),
            "--solver",
            solver,
            "-o",
            s(&out),
            "--json",
        ];
        args.extend_from_slice(extra);
        let v = json(&args);
        assert_eq!(v["solver"], solver);
        assert_eq!(v["termination"], termination, "{solver}: {v}");
        assert_eq!(v["lower_b0"].is_f64(), lower.is_some(), "{solver}: {v}");
        assert_eq!(v["upper_b0"].is_f64(), upper.is_some(), "{solver}: {v}");
        if let Some((a, b)) = lower {
            let lo = v["lower_b0"].as_f64().unwrap();
            assert!(
                (a..=b).contains(&lo),
                "{solver}: lower {lo} outside [{a}, {b}]"
            );
        }
        if let Some((a, b)) = upper {
            let up = v["upper_b0"].as_f64().unwrap();
            assert!(
                (a..=b).contains(&up),
                "{solver}: upper {up} outside [{a}, {b}]"
            );
        }
        // Where both bounds are known, the gap is theirs.
        if lower.is_some() && upper.is_some() {
            let gap = v["upper_b0"].as_f64().unwrap() - v["lower_b0"].as_f64().unwrap();
            assert!(
                (v["gap_b0"].as_f64().unwrap() - gap).abs() < 1e-12,
                "{solver}: {v}"
            );
        } else {
            assert!(v["gap_b0"].is_null(), "{solver}: {v}");
        }
        assert!(out.is_file());
    }
    let v = json(&[
        "solve",
        s(&tiger),
        "--solver",
        "sarsop",
        "--target-gap",
        "1%",
        "-o",
        s(&dir.join("relative.policy")),
        "--json",
    ]);
    assert_eq!(v["residual_target"], 0.01);
    let (lo, up) = (
        v["lower_b0"].as_f64().unwrap(),
        v["upper_b0"].as_f64().unwrap(),
    );
    assert!((up - lo) / lo <= 0.01, "[{lo}, {up}]");
}

#[test]
fn a_pomcp_policy_plans_online_when_simulated_and_a_seed_fixes_the_numbers() {
    let dir = scratch();
    let tiger = dir.join("tiger.pomdp");
    let policy = dir.join("pomcp.policy");
    json(&[
        "solve",
        s(&tiger),
        "--solver",
        "pomcp",
        "--simulations",
        "2000",
        "--rollout-depth",
        "3",
        "-o",
        s(&policy),
        "--json",
    ]);
    let simulate = || {
        json(&[
            "simulate",
            s(&tiger),
            "--policy",
            s(&policy),
            "--episodes",
            "6",
            "--seed",
            "4",
            "--horizon",
            "10",
            "--json",
        ])
    };
    let (a, b) = (simulate(), simulate());
    assert_eq!(a["solver"], "pomcp");
    assert_eq!(a["metrics"], b["metrics"]);
    assert_eq!(a["episodes"], 6);
}

#[test]
fn solver_flags_are_refused_where_they_do_not_apply() {
    let dir = scratch();
    let tiger = dir.join("tiger.pomdp");
    let out = dir.join("x.policy");
    for (args, message) in [
        (
            vec!["--solver", "qmdp", "--seed", "1"],
            "--seed applies to pbvi, perseus, pomcp and belief-tree only, not to qmdp",
        ),
        (
            vec!["--solver", "pbvi", "--target-gap", "1e-3"],
            "--target-gap applies to sarsop only, not to pbvi",
        ),
        (
            vec!["--solver", "qmdp", "--upper", "lp"],
            "--upper applies to sarsop only, not to qmdp",
        ),
        (
            vec!["--solver", "sarsop", "--simulations", "10"],
            "--simulations applies to pomcp and belief-tree only, not to sarsop",
        ),
        (
            vec!["--solver", "pomcp", "--simulations", "0"],
            "--simulations must be at least 1",
        ),
        // A budget of 0 is a usage error for the online planner too, in both kinds.
        (
            vec!["--solver", "online", "--simulations", "0"],
            "--simulations must be at least 1",
        ),
        (
            vec!["--solver", "online", "--time-per-step", "0"],
            "--time-per-step must be at least 1",
        ),
        (
            vec!["--solver", "online", "--particles", "10"],
            "--particles applies to pomcp only, not to belief-tree",
        ),
        (
            vec!["--solver", "pomcp", "--time-per-step", "10"],
            "--time-per-step applies to belief-tree only, not to pomcp",
        ),
        (
            vec!["--solver", "online", "--decision-memory", "64K"],
            "--decision-memory 64.0 kB: a decision's tree needs at least 64 KiB (65536 bytes) to \
             hold its root's children (in sizes K is 1000 bytes and KiB 1024: 64K is 64000 \
             bytes, 64KiB is 65536)",
        ),
    ] {
        let mut all = vec!["solve", s(&tiger), "-o", s(&out)];
        all.extend(args);
        let r = tandem(&all);
        assert_eq!(r.code, 2, "{all:?}: {}", r.stderr);
        assert_eq!(r.stderr.trim_end(), format!("error: {message}"));
    }
    let r = tandem(&[
        "solve",
        s(&tiger),
        "--solver",
        "sarsop",
        "--target-gap",
        "-1",
        "-o",
        s(&out),
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("is not a gap"), "{}", r.stderr);
}

#[test]
fn exact_refuses_a_large_model_clearly() {
    let dir = scratch();
    let r = tandem(&[
        "solve",
        "grid-3",
        "--solver",
        "exact",
        "-o",
        s(&dir.join("x.policy")),
    ]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr
            .starts_with("error: exact refuses this model: it has 3532 states, more than the 64"),
        "{}",
        r.stderr
    );
}

#[test]
fn max_memory_stops_a_growing_search_with_its_policy_written() {
    let dir = scratch();
    let policy = dir.join("paper.policy");
    let report = json(&[
        "solve",
        "paper",
        "--solver",
        "sarsop",
        "--target-gap",
        "0",
        "--max-memory",
        "150M",
        "--time-limit",
        "60",
        "--json",
        "-o",
        s(&policy),
    ]);
    assert_eq!(report["termination"], "memory-limit");
    let (lo, up) = (
        report["lower_b0"].as_f64().unwrap(),
        report["upper_b0"].as_f64().unwrap(),
    );
    assert!(lo < up, "{lo} {up}");
    let sim = json(&[
        "simulate",
        "paper",
        "--policy",
        s(&policy),
        "--human",
        "model",
        "--episodes",
        "4",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(sim["solver"], "sarsop", "{sim}");
    assert_eq!(sim["episodes"], 4, "{sim}");
}

#[test]
fn plain_progress_prints_log_lines_and_none_prints_nothing() {
    let dir = scratch();
    let policy = dir.join("p.policy");
    let plain = tandem(&[
        "--progress",
        "plain",
        "solve",
        "paper",
        "--solver",
        "qmdp",
        "-o",
        s(&policy),
    ]);
    assert_eq!(plain.code, 0, "{}", plain.stderr);
    let phases: Vec<&str> = plain.stderr.lines().collect();
    assert_eq!(
        phases[..2],
        ["loading paper", "solving paper with qmdp"],
        "{}",
        plain.stderr
    );
    assert!(!plain.stderr.contains('\r') && !plain.stderr.contains('\x1b'));
    let none = tandem(&[
        "simulate",
        "paper",
        "--policy",
        s(&policy),
        "--human",
        "random",
        "--episodes",
        "50",
        "--seed",
        "1",
        "--progress",
        "none",
    ]);
    assert_eq!(none.code, 0, "{}", none.stderr);
    assert_eq!(none.stderr, "");
}
