//! The online planner and the greedy robot through the binary, on scenarios too large to
//! enumerate: `info` reports their size bounds, `solve --solver belief-tree` writes its settings
//! at once, `simulate` and `watch` plan with it without enumerating anything (the same seed
//! giving the same numbers), the enumerating solvers refuse naming `online`, and scenarios
//! beyond the limits are refused naming them.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common;

use common::tandem;

fn json(args: &[&str]) -> Value {
    let r = tandem(args);
    assert_eq!(r.code, 0, "tandem {args:?} failed: {}", r.stderr);
    serde_json::from_str(&r.stdout).expect("stdout is one JSON object")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn scratch() -> PathBuf {
    common::scratch_dir("online")
}

#[test]
fn info_reports_a_scenario_too_large_to_enumerate_from_its_bounds() {
    let v = json(&["info", "grid-20-k12", "--json"]);
    assert_eq!(v["enumerated"], false);
    assert_eq!(v["objects"], 12);
    assert_eq!(v["cells"], 400);
    assert_eq!(v["hidden_values"], 13);
    assert!(v["states_bound"].as_u64().unwrap() > 10_000_000_000);
    assert!(v["bytes_bound"].as_u64().unwrap() > 8_000_000_000);
    let r = tandem(&["info", "grid-10-k8"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stdout.contains("states |S|            at most 99451392"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("--solver belief-tree"), "{}", r.stdout);
}

#[test]
fn the_online_planner_plans_grid_20_k12_without_enumerating_it() {
    let dir = scratch();
    let policy = dir.join("online.policy");
    // Solving writes the settings and estimates the value at b0 with one decision; the
    // planner's old name `online` is an alias of `belief-tree`, which reports give.
    let v = json(&[
        "solve",
        "grid-20-k12",
        "--solver",
        "online",
        "--simulations",
        "30",
        "-o",
        s(&policy),
        "--json",
    ]);
    assert_eq!(v["termination"], "online");
    assert_eq!(v["solver"], "belief-tree");
    assert!(v["value_b0"].as_f64().unwrap() > 0.0);
    assert!(v["policy_bytes"].as_u64().unwrap() < 1000);
    let simulate = || {
        json(&[
            "simulate",
            "grid-20-k12",
            "--policy",
            s(&policy),
            "--human",
            "model",
            "--episodes",
            "3",
            "--seed",
            "4",
            "--horizon",
            "25",
            "--json",
            "--progress",
            "none",
        ])
    };
    let (a, b) = (simulate(), simulate());
    assert_eq!(a["solver"], "belief-tree");
    assert_eq!(a["episodes"], 3);
    assert_eq!(a["metrics"], b["metrics"]);
    // watch draws the same planner's episode.
    let r = tandem(&[
        "watch",
        "grid-20-k12",
        "--policy",
        s(&policy),
        "--human",
        "closest-first",
        "--frames",
        "--horizon",
        "2",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(r.stdout.contains("step 2 of at most 2"), "{}", r.stdout);
    // The enumerating solvers refuse it, naming the online planner.
    let r = tandem(&[
        "solve",
        "grid-10-k8",
        "--solver",
        "qmdp",
        "-o",
        s(&dir.join("q.policy")),
    ]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("`--solver belief-tree`"), "{}", r.stderr);
}

#[test]
fn an_online_policy_follows_the_dynamics_not_the_name_and_a_time_budget_is_kept() {
    let dir = scratch();
    let policy = dir.join("paper.policy");
    let r = tandem(&[
        "solve",
        "paper",
        "--solver",
        "belief-tree",
        "--time-per-step",
        "5",
        "-o",
        s(&policy),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    // `grid-5` is `paper` under another name: the same model.
    let v = json(&[
        "simulate",
        "grid-5",
        "--policy",
        s(&policy),
        "--human",
        "closest-first",
        "--episodes",
        "2",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(v["metrics"]["completed"]["mean"], 1.0);
    // Another grid is another model.
    let r = tandem(&[
        "simulate",
        "grid-6",
        "--policy",
        s(&policy),
        "--human",
        "model",
        "--episodes",
        "1",
        "--seed",
        "1",
    ]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("solved for another model"),
        "{}",
        r.stderr
    );
}

#[test]
fn the_greedy_baseline_runs_on_any_scenario_and_not_on_a_plain_pomdp() {
    let v = json(&[
        "simulate",
        "grid-10-k8",
        "--baseline",
        "greedy",
        "--human",
        "closest-first",
        "--episodes",
        "2",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(v["solver"], "greedy");
    assert_eq!(v["policy"], "greedy");
    let r = tandem(&[
        "watch",
        "paper",
        "--baseline",
        "greedy",
        "--human",
        "random",
        "--frames",
        "--horizon",
        "1",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let dir = scratch();
    std::fs::write(dir.join("tiger.pomdp"), common::TIGER).unwrap();
    let r = tandem(&[
        "simulate",
        s(&dir.join("tiger.pomdp")),
        "--baseline",
        "greedy",
        "--episodes",
        "1",
        "--seed",
        "1",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("--baseline greedy needs a scenario"),
        "{}",
        r.stderr
    );
    // Neither a policy nor a baseline is a usage error; both at once too.
    let r = tandem(&["simulate", "paper", "--episodes", "1", "--seed", "1"]);
    assert_eq!(r.code, 2);
    let r = tandem(&[
        "simulate",
        "paper",
        "--baseline",
        "greedy",
        "--policy",
        "p",
        "--episodes",
        "1",
        "--seed",
        "1",
    ]);
    assert_eq!(r.code, 2);
}

#[test]
fn scenarios_beyond_the_limits_are_refused_naming_the_limit_even_for_online() {
    let dir = scratch();
    let out = dir.join("x.policy");
    // 17 objects: one more than the packed observed part holds.
    let mut toml = String::from(
        "name = \"crowded\"\nwidth = 10\nheight = 10\nbox = [5, 5]\nrobot_start = [9, 9]\n\
         human_start = [5, 0]\ndiscount = 0.95\nhorizon = 200\nobjects = [",
    );
    let cells: Vec<String> = (0..17)
        .map(|i| format!("[{}, {}]", i % 9, 1 + i / 9))
        .collect();
    toml.push_str(&cells.join(", "));
    toml.push_str("]\n");
    let file = dir.join("crowded.toml");
    std::fs::write(&file, toml).unwrap();
    let r = tandem(&["solve", s(&file), "--solver", "online", "-o", s(&out)]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("there must be 1 to 16 objects, not 17"),
        "{}",
        r.stderr
    );
    // A side beyond 255 cells.
    let r = tandem(&["solve", "grid-256-k3", "--solver", "online", "-o", s(&out)]);
    assert_ne!(r.code, 0);
    assert!(
        r.stderr.contains("3 to 255 cells on a side"),
        "{}",
        r.stderr
    );
    assert!(!out.exists());
}
