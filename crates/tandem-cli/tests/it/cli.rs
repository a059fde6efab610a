//! End-to-end tests of the `tandem` binary: every subcommand on `paper` and on Tiger, the
//! JSON outputs parsed back, `watch --frames` and `--help` as snapshots, and every error
//! with its exit code and message.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common;

use common::tandem;

/// A fresh directory for one test.
fn scratch() -> PathBuf {
    common::scratch_dir("cli")
}

fn ok(args: &[&str]) -> String {
    let r = tandem(args);
    assert_eq!(r.code, 0, "tandem {args:?} failed: {}", r.stderr);
    r.stdout
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).expect("stdout is one JSON object")
}

/// Tiger from `../shared/pomdp/`, or `None` (with a note) when it is absent.
fn tiger() -> Option<String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/pomdp/tiger.95.POMDP");
    if path.is_file() {
        Some(path.to_string_lossy().into_owned())
    } else {
        eprintln!("SKIPPED: ../shared/pomdp/tiger.95.POMDP is not beside this clone");
        None
    }
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn scenarios_and_scenario_print_the_embedded_scenarios() {
    insta::assert_snapshot!(ok(&["scenarios"]));
    let toml = ok(&["scenario", "paper"]);
    assert!(toml.starts_with("name = \"paper\"\nwidth = 5\n"));
    assert!(toml.contains("[human_model]"));
}

#[test]
fn info_describes_paper_with_its_grid_and_in_json() {
    insta::assert_snapshot!(ok(&["info", "paper"]));
    let v = json(&["info", "--json"]);
    assert_eq!(v["observed_states"], 23580);
    assert_eq!(v["states"], 36156);
    assert_eq!(v["actions"], 5);
    assert_eq!(v["observations"], 1);
    assert_eq!(v["mmdp_states"], 23580);
    assert_eq!(v["discount"], 0.95);
    assert!(v["transitions"].as_u64().unwrap() > 1_000_000);
}

#[test]
fn info_reads_a_pomdp_file() {
    let Some(tiger) = tiger() else { return };
    let v = json(&["info", &tiger, "--json"]);
    assert_eq!(
        (
            v["states"].as_u64(),
            v["actions"].as_u64(),
            v["observations"].as_u64()
        ),
        (Some(2), Some(3), Some(2))
    );
    assert!(v.get("mmdp_states").is_none());
}

#[test]
fn solve_writes_a_policy_for_each_paper_solver() {
    let dir = scratch();
    for (solver, extra) in [
        ("qmdp", vec![]),
        ("mmdp", vec![]),
        ("belief-mdp", vec!["--resolution", "2"]),
    ] {
        let out = dir.join(format!("{solver}.policy"));
        let mut args = vec![
            "solve",
            "paper",
            "--solver",
            solver,
            "-o",
            path(&out),
            "--json",
        ];
        args.extend(extra);
        let v = json(&args);
        assert_eq!(v["solver"], solver);
        assert_eq!(v["termination"], "converged");
        assert!(v["iterations"].as_u64().unwrap() > 0);
        assert!(v["seconds"].as_f64().unwrap() >= 0.0);
        assert!(v["value_b0"].as_f64().unwrap() > 0.0);
        assert!(out.is_file());
        // No temporary file is left behind.
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert!(
            names.iter().all(|n| !n.to_string_lossy().contains(".tmp-")),
            "{names:?}"
        );
    }
    // The text summary.
    let text = ok(&[
        "solve",
        "--solver",
        "qmdp",
        "-o",
        path(&dir.join("q.policy")),
    ]);
    assert!(text.contains("termination  converged"), "{text}");
}

#[test]
fn simulate_json_has_every_metric_with_its_interval() {
    let dir = scratch();
    let policy = dir.join("qmdp.policy");
    ok(&["solve", "--solver", "qmdp", "-o", path(&policy)]);
    let v = json(&[
        "simulate",
        "paper",
        "--policy",
        path(&policy),
        "--human",
        "random",
        "--episodes",
        "200",
        "--seed",
        "7",
        "--json",
    ]);
    assert_eq!(v["episodes"], 200);
    assert_eq!(v["seed"], 7);
    assert_eq!(v["human"], "random");
    assert_eq!(v["partial"], false);
    for metric in [
        "steps",
        "discounted_return",
        "total_return",
        "conflicts",
        "collisions",
        "human_blocked",
        "took_intended",
        "bumps",
        "robot_deliveries",
        "human_deliveries",
        "completed",
    ] {
        let m = &v["metrics"][metric];
        let (mean, lo, hi) = (
            m["mean"].as_f64().unwrap(),
            m["ci95"][0].as_f64().unwrap(),
            m["ci95"][1].as_f64().unwrap(),
        );
        assert!(lo <= mean && mean <= hi, "{metric}: {m}");
        assert!(m["std"].as_f64().unwrap() >= 0.0);
    }
    let conflicts = v["metrics"]["conflicts"]["mean"].as_f64().unwrap();
    let parts: f64 = ["collisions", "human_blocked", "took_intended"]
        .iter()
        .map(|k| v["metrics"][k]["mean"].as_f64().unwrap())
        .sum();
    assert!((conflicts - parts).abs() < 1e-9);
    // The same seed on one thread gives the same numbers.
    let again = json(&[
        "simulate",
        "paper",
        "--policy",
        path(&policy),
        "--human",
        "random",
        "--episodes",
        "200",
        "--seed",
        "7",
        "--json",
        "--threads",
        "1",
    ]);
    assert_eq!(again["metrics"], v["metrics"]);
    // CSV and the table.
    let csv = ok(&[
        "simulate",
        "--policy",
        path(&policy),
        "--human",
        "model",
        "--episodes",
        "20",
        "--seed",
        "1",
        "--csv",
    ]);
    assert!(
        csv.starts_with("metric,mean,std,ci95_low,ci95_high\nsteps,"),
        "{csv}"
    );
    let table = ok(&[
        "simulate",
        "--policy",
        path(&policy),
        "--human",
        "fickle:0.3",
        "--episodes",
        "20",
        "--seed",
        "1",
    ]);
    assert!(table.contains("human fickle:0.3"), "{table}");
    assert!(table.contains("95% interval"));
}

#[test]
fn every_subcommand_works_on_tiger() {
    let Some(tiger) = tiger() else { return };
    let dir = scratch();
    let policy = dir.join("tiger.policy");
    let v = json(&[
        "solve",
        &tiger,
        "--solver",
        "qmdp",
        "-o",
        path(&policy),
        "--json",
    ]);
    assert!((v["value_b0"].as_f64().unwrap() - 189.0).abs() < 1e-4);
    let bm = dir.join("tiger-bm.policy");
    let v = json(&[
        "solve",
        &tiger,
        "--solver",
        "belief-mdp",
        "--resolution",
        "10",
        "-o",
        path(&bm),
        "--json",
    ]);
    assert!(v["value_b0"].as_f64().unwrap() >= 19.37);
    let v = json(&[
        "simulate",
        &tiger,
        "--policy",
        path(&bm),
        "--episodes",
        "100",
        "--seed",
        "1",
        "--json",
    ]);
    assert_eq!(v["human"], "none");
    assert_eq!(v["horizon"], 135);
    let frames = ok(&[
        "watch",
        &tiger,
        "--policy",
        path(&bm),
        "--frames",
        "--horizon",
        "3",
    ]);
    assert!(frames.contains("the robot's belief:"), "{frames}");
    let run = ok(&["run", &tiger, "--episodes", "50", "--resolution", "4"]);
    assert!(
        run.contains("qmdp") && run.contains("belief-mdp") && !run.contains("\nmmdp"),
        "{run}"
    );
    let out = dir.join("tiger-again.pomdp");
    let r = tandem(&["export", &tiger, "--format", "pomdp", "-o", path(&out)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v = json(&["info", path(&out), "--json"]);
    assert_eq!(v["states"], 2);
}

#[test]
fn run_compares_the_three_solvers_against_the_four_humans() {
    let out = ok(&["run", "grid-3", "--episodes", "30"]);
    let rows = out
        .lines()
        .filter(|l| l.starts_with("qmdp") || l.starts_with("mmdp") || l.starts_with("belief-mdp"))
        .count();
    assert_eq!(rows, 12, "{out}");
}

#[test]
fn watch_frames_draw_a_seeded_episode() {
    let dir = scratch();
    let policy = dir.join("qmdp.policy");
    ok(&["solve", "--solver", "qmdp", "-o", path(&policy)]);
    let frames = ok(&[
        "watch",
        "--policy",
        path(&policy),
        "--human",
        "closest-first",
        "--seed",
        "3",
        "--frames",
    ]);
    assert!(!frames.contains('\x1b'), "no terminal control codes");
    insta::assert_snapshot!(frames);
}

#[test]
fn a_scenario_file_can_be_solved_simulated_and_exported() {
    let dir = scratch();
    let file = dir.join("corridor.toml");
    let mut toml = ok(&["scenario", "paper"]);
    toml = toml
        .replace("width = 5", "width = 3")
        .replace("height = 5", "height = 1")
        .replace("box = [2, 2]", "box = [1, 0]")
        .replace("objects = [[0, 0], [4, 0], [0, 4]]", "objects = [[0, 0]]")
        .replace("robot_start = [4, 4]", "robot_start = [2, 0]")
        .replace("human_start = [2, 0]", "human_start = [1, 0]");
    std::fs::write(&file, toml).unwrap();
    let v = json(&["info", path(&file), "--json"]);
    assert_eq!(
        (v["observed_states"].as_u64(), v["states"].as_u64()),
        (Some(4), Some(5))
    );
    let out = dir.join("corridor.pomdp");
    let r = tandem(&["export", path(&file), "--format", "pomdp", "-o", path(&out)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v = json(&["info", path(&out), "--json"]);
    assert_eq!(
        (v["states"].as_u64(), v["observations"].as_u64()),
        (Some(5), Some(4))
    );
}

/// Runs a failing command: its exit code and its one-line message, with the scratch
/// directory replaced by `<dir>` so that snapshots are stable.
fn failure(dir: &Path, args: &[&str]) -> String {
    let r = tandem(args);
    assert_ne!(r.code, 0, "tandem {args:?} succeeded");
    assert!(
        !r.stderr.contains("panicked") && !r.stderr.contains("RUST_BACKTRACE"),
        "{}",
        r.stderr
    );
    let d = dir.to_string_lossy();
    format!(
        "exit {}: {}",
        r.code,
        r.stderr.trim_end().replace(d.as_ref(), "<dir>")
    )
}

#[test]
fn every_error_is_one_clear_message_with_its_exit_code() {
    let dir = scratch();
    let p = |name: &str| dir.join(name).to_string_lossy().into_owned();
    std::fs::write(p("bad.toml"), "name = \"x\"\nwidth = = 5\n").unwrap();
    std::fs::write(
        p("typo.toml"),
        ok(&["scenario", "grid-3"]).replace("idle =", "idel ="),
    )
    .unwrap();
    std::fs::write(p("bad.pomdp"), "discount: 0.95\nvalues: reward\nstates: 2\nactions: 2\nobservations: 2\nT: 0 : 0 : 5 1.0\n").unwrap();
    std::fs::create_dir_all(p("a-directory.pomdp")).unwrap();
    let grid3 = p("grid3.policy");
    ok(&["solve", "grid-3", "--solver", "qmdp", "-o", &grid3]);
    let bytes = std::fs::read(&grid3).unwrap();
    std::fs::write(p("truncated.policy"), &bytes[..bytes.len() / 2]).unwrap();
    let cases: Vec<(&str, Vec<String>)> = vec![
        ("missing file", vec!["info".into(), p("nowhere.pomdp")]),
        ("unknown scenario name", vec!["info".into(), "grid5".into()]),
        ("bad TOML", vec!["info".into(), p("bad.toml")]),
        ("unknown TOML key", vec!["info".into(), p("typo.toml")]),
        ("bad .pomdp", vec!["info".into(), p("bad.pomdp")]),
        ("a directory", vec!["info".into(), p("a-directory.pomdp")]),
        (
            "policy for another model",
            vec![
                "simulate".into(),
                "paper".into(),
                "--policy".into(),
                grid3.clone(),
                "--human".into(),
                "random".into(),
                "--episodes".into(),
                "5".into(),
                "--seed".into(),
                "1".into(),
            ],
        ),
        (
            "truncated policy",
            vec![
                "simulate".into(),
                "grid-3".into(),
                "--policy".into(),
                p("truncated.policy"),
                "--human".into(),
                "random".into(),
                "--episodes".into(),
                "5".into(),
                "--seed".into(),
                "1".into(),
            ],
        ),
        (
            "missing policy",
            vec![
                "watch".into(),
                "--policy".into(),
                p("none.policy"),
                "--human".into(),
                "random".into(),
            ],
        ),
        (
            "unknown solver",
            vec![
                "solve".into(),
                "--solver".into(),
                "qmpd".into(),
                "-o".into(),
                p("x.policy"),
            ],
        ),
        (
            "unknown human",
            vec![
                "simulate".into(),
                "--policy".into(),
                grid3.clone(),
                "--human".into(),
                "closest_first".into(),
                "--episodes".into(),
                "5".into(),
                "--seed".into(),
                "1".into(),
            ],
        ),
        (
            "human missing for a scenario",
            vec![
                "simulate".into(),
                "grid-3".into(),
                "--policy".into(),
                grid3.clone(),
                "--episodes".into(),
                "5".into(),
                "--seed".into(),
                "1".into(),
            ],
        ),
        (
            "bad number",
            vec![
                "simulate".into(),
                "--policy".into(),
                grid3.clone(),
                "--human".into(),
                "random".into(),
                "--episodes".into(),
                "many".into(),
                "--seed".into(),
                "1".into(),
            ],
        ),
        (
            "bad memory size",
            vec!["info".into(), "--max-memory".into(), "lots".into()],
        ),
        (
            "zero episodes",
            vec![
                "simulate".into(),
                "grid-3".into(),
                "--policy".into(),
                grid3.clone(),
                "--human".into(),
                "random".into(),
                "--episodes".into(),
                "0".into(),
                "--seed".into(),
                "1".into(),
            ],
        ),
        (
            "bad epsilon",
            vec![
                "solve".into(),
                "--solver".into(),
                "qmdp".into(),
                "--epsilon".into(),
                "-1".into(),
                "-o".into(),
                p("x.policy"),
            ],
        ),
        (
            "resolution for qmdp",
            vec![
                "solve".into(),
                "--solver".into(),
                "qmdp".into(),
                "--resolution".into(),
                "3".into(),
                "-o".into(),
                p("x.policy"),
            ],
        ),
        (
            "unknown format",
            vec![
                "export".into(),
                "--format".into(),
                "json".into(),
                "-o".into(),
                p("x.json"),
            ],
        ),
        (
            "model too large for the memory limit",
            vec![
                "solve".into(),
                "grid-12".into(),
                "--solver".into(),
                "qmdp".into(),
                "-o".into(),
                p("g.policy"),
                "--max-memory".into(),
                "10M".into(),
            ],
        ),
        ("unknown subcommand", vec!["solv".into()]),
    ];
    let report: String = cases
        .iter()
        .map(|(name, args)| {
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            format!("{name}:\n{}\n\n", failure(&dir, &args))
        })
        .collect();
    insta::assert_snapshot!(report);
}

#[test]
fn mmdp_and_human_need_a_scenario() {
    let Some(tiger) = tiger() else { return };
    let dir = scratch();
    let r = tandem(&[
        "solve",
        &tiger,
        "--solver",
        "mmdp",
        "-o",
        path(&dir.join("x.policy")),
    ]);
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("mmdp needs a scenario"), "{}", r.stderr);
    let policy = dir.join("q.policy");
    ok(&["solve", &tiger, "--solver", "qmdp", "-o", path(&policy)]);
    let r = tandem(&[
        "simulate",
        &tiger,
        "--policy",
        path(&policy),
        "--human",
        "random",
        "--episodes",
        "5",
        "--seed",
        "1",
    ]);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("--human applies to scenarios only"),
        "{}",
        r.stderr
    );
}

#[test]
fn help_of_every_subcommand() {
    let mut all = ok(&["--help"]);
    for sub in [
        "scenarios",
        "scenario",
        "info",
        "solve",
        "simulate",
        "run",
        "watch",
        "export",
    ] {
        all.push_str(&format!("\n===== tandem {sub} --help\n"));
        all.push_str(&ok(&[sub, "--help"]));
    }
    insta::assert_snapshot!(all);
}
