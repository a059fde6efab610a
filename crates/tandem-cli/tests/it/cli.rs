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

/// The in-repo Tiger (the textbook problem, as `tiger.95.POMDP`), written to a fresh
/// directory: the tests that need only Tiger never depend on the shared files.
fn tiger() -> String {
    let path = scratch().join("tiger.pomdp");
    std::fs::write(&path, common::TIGER).unwrap();
    path.to_string_lossy().into_owned()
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
fn the_shared_tiger_file_gives_its_published_values() {
    // Under CI a missing shared directory fails here (tandem_testkit::shared_pomdp).
    let Some(file) = tandem_testkit::shared_pomdp("tiger.95.POMDP") else {
        return;
    };
    let file = file.to_string_lossy().into_owned();
    let dir = scratch();
    let v = json(&[
        "solve",
        &file,
        "--solver",
        "qmdp",
        "-o",
        path(&dir.join("q")),
        "--json",
    ]);
    assert!(
        (v["value_b0"].as_f64().unwrap() - 189.0).abs() < 1e-4,
        "{v}"
    );
    let v = json(&[
        "solve",
        &file,
        "--solver",
        "sarsop",
        "-o",
        path(&dir.join("s")),
        "--json",
    ]);
    // The optimum 19.37 (../shared/pomdp/README.md) within the target gap of 1e-3.
    let (lo, up) = (
        v["lower_b0"].as_f64().unwrap(),
        v["upper_b0"].as_f64().unwrap(),
    );
    assert!(
        (19.3701..=19.3721).contains(&lo) && (19.3711..=19.3731).contains(&up),
        "{v}"
    );
}

#[test]
fn info_reads_a_pomdp_file() {
    let tiger = tiger();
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
        let started = std::time::Instant::now();
        let v = json(&args);
        let wall = started.elapsed().as_secs_f64();
        assert_eq!(v["solver"], solver);
        assert_eq!(v["termination"], "converged");
        assert!(v["iterations"].as_u64().unwrap() > 0);
        // The solve's own time is part of the command's: seconds, not milliseconds.
        let seconds = v["seconds"].as_f64().unwrap();
        assert!(
            seconds > 0.0 && seconds < wall,
            "{seconds} s of a {wall} s command"
        );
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
        // The interval is mean ± 1.96 σ/√n over the 200 episodes.
        let std = m["std"].as_f64().unwrap();
        let half = tandem_sim::Z95 * std / 200f64.sqrt();
        assert!((hi - lo - 2.0 * half).abs() < 1e-9, "{metric}: {m}");
    }
    // A rate's standard deviation is that of its 0/1 outcomes: √(p (1 - p) n / (n - 1)).
    let done = &v["metrics"]["completed"];
    let p = done["mean"].as_f64().unwrap();
    let expected = (p * (1.0 - p) * 200.0 / 199.0).sqrt();
    assert!(
        (done["std"].as_f64().unwrap() - expected).abs() < 1e-9,
        "{done}"
    );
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
    let tiger = tiger();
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
fn a_discount_near_1_caps_the_derived_horizon_and_says_so() {
    let dir = scratch();
    let model = dir.join("slow.pomdp");
    std::fs::write(
        &model,
        common::TIGER.replace("discount: 0.95", "discount: 0.9999999999"),
    )
    .unwrap();
    let policy = dir.join("slow.policy");
    // QMDP would take billions of sweeps to converge; ten give a policy to simulate.
    ok(&[
        "solve",
        path(&model),
        "--solver",
        "qmdp",
        "--max-iterations",
        "10",
        "-o",
        path(&policy),
    ]);
    let r = tandem(&[
        "simulate",
        path(&model),
        "--policy",
        path(&policy),
        "--episodes",
        "2",
        "--json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["horizon"], 100_000);
    // Tiger never ends, so both episodes ran to the cap.
    assert_eq!(v["metrics"]["steps"]["mean"], 100_000.0);
    assert!(
        r.stderr.contains(
            "falls below 1e-3 only after 6.908e10 steps; episodes are cut off at 100000 steps"
        ),
        "{}",
        r.stderr
    );
    // A horizon the user gives is kept, with a warning when it is that long.
    let r = tandem(&[
        "simulate",
        path(&model),
        "--policy",
        path(&policy),
        "--episodes",
        "1",
        "--horizon",
        "200000",
        "--json",
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["horizon"], 200_000);
    assert!(
        r.stderr.contains("warning: --horizon 200000 is long"),
        "{}",
        r.stderr
    );
}

#[test]
fn run_compares_the_three_solvers_against_the_four_humans() {
    let out = ok(&["run", "grid-3", "--episodes", "30"]);
    let rows: Vec<Vec<&str>> = out
        .lines()
        .filter(|l| l.starts_with("qmdp") || l.starts_with("mmdp") || l.starts_with("belief-mdp"))
        .map(|l| l.split_whitespace().collect())
        .collect();
    // Every solver against every human, once, in order.
    let pairs: Vec<(&str, &str)> = rows.iter().map(|r| (r[0], r[1])).collect();
    let mut expected = Vec::new();
    for solver in ["qmdp", "mmdp", "belief-mdp"] {
        for human in ["random", "closest-first", "model", "fickle"] {
            expected.push((solver, human));
        }
    }
    assert_eq!(pairs, expected, "{out}");
    assert!(!out.contains("PARTIAL"), "{out}");
    // Each row is the batch `simulate` gives for the same policy, seed and episodes.
    let dir = scratch();
    let run = json(&["run", "grid-3", "--episodes", "30", "--json"]);
    assert_eq!(run["partial"], false);
    let runs = run["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 12);
    let policy = dir.join("qmdp.policy");
    let solved = json(&[
        "solve",
        "grid-3",
        "--solver",
        "qmdp",
        "-o",
        path(&policy),
        "--json",
    ]);
    for (i, human) in ["random", "closest-first", "model", "fickle"]
        .iter()
        .enumerate()
    {
        let sim = json(&[
            "simulate",
            "grid-3",
            "--policy",
            path(&policy),
            "--human",
            human,
            "--episodes",
            "30",
            "--seed",
            "2009",
            "--json",
        ]);
        assert_eq!(runs[i]["solver"], "qmdp");
        assert_eq!(runs[i]["human"], *human);
        assert_eq!(runs[i]["value_b0"], solved["value_b0"]);
        assert_eq!(runs[i]["metrics"], sim["metrics"], "{human}");
        assert_eq!(runs[i]["episodes"], 30);
        assert_eq!(runs[i]["partial"], false);
    }
    // The table's columns are those numbers: conflicts = collisions + blocked + took.
    for r in &rows {
        let n = |i: usize| r[i].parse::<f64>().unwrap();
        // solver human V(b0) mean ± half steps done conflicts collisions blocked took ...
        assert!((n(8) - (n(9) + n(10) + n(11))).abs() <= 0.015, "{r:?}");
        let done: f64 = r[7].trim_end_matches('%').parse().unwrap();
        assert!((0.0..=100.0).contains(&done), "{r:?}");
    }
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
fn watch_draws_in_place_only_on_a_terminal_that_understands_it() {
    let dir = scratch();
    let policy = dir.join("qmdp.policy");
    ok(&["solve", "grid-3", "--solver", "qmdp", "-o", path(&policy)]);
    let watch = [
        "watch",
        "grid-3",
        "--policy",
        path(&policy),
        "--human",
        "random",
        "--seed",
        "3",
    ];
    let frames = ok(&[&watch[..], &["--frames"]].concat());
    // Into a pipe (as here): the same plain frames as --frames, without waiting between them.
    assert_eq!(ok(&watch), frames);
    // On a terminal (util-linux `script` gives the command one): codes, unless TERM=dumb.
    // `script` writes its typescript to a file of the scratch directory (never a device).
    let typescript = scratch().join("typescript");
    let on_terminal = |term: &str| {
        let command = format!(
            "{} {} --delay 0",
            env!("CARGO_BIN_EXE_tandem"),
            watch.join(" ")
        );
        let out = std::process::Command::new("script")
            .args(["-qec", &command])
            .arg(&typescript)
            .env("TERM", term)
            .output()
            .expect("script runs");
        assert!(out.status.success(), "{out:?}");
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    assert!(on_terminal("xterm").contains("\x1b[2J\x1b[H"));
    assert!(!on_terminal("dumb").contains('\x1b'));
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

#[test]
fn a_scenario_without_rewards_or_human_model_takes_the_papers_values() {
    let dir = scratch();
    let full = ok(&["scenario", "paper"]);
    let (head, _) = full
        .split_once("[rewards]")
        .expect("the sections come last");
    let file = dir.join("short.toml");
    std::fs::write(&file, head.replace("name = \"paper\"", "name = \"short\"")).unwrap();
    // The same model as paper: the same sizes and the same solved value.
    let short = json(&["info", path(&file), "--json"]);
    let paper = json(&["info", "paper", "--json"]);
    for key in ["observed_states", "states", "transitions", "discount"] {
        assert_eq!(short[key], paper[key], "{key}");
    }
    let solve = |model: &str| {
        let out = dir.join(format!("{}.policy", model.len()));
        json(&[
            "solve",
            model,
            "--solver",
            "qmdp",
            "-o",
            path(&out),
            "--json",
        ])["value_b0"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(solve(path(&file)), solve("paper"));
    let help = ok(&["scenario", "--help"]);
    assert!(
        help.contains("may be left out for the paper's values: deliver = 10"),
        "{help}"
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
    let tiger = tiger();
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
        "fit",
        "sweep",
        "serve",
        "study export",
    ] {
        all.push_str(&format!("\n===== tandem {sub} --help\n"));
        let words: Vec<&str> = sub.split(' ').chain(["--help"]).collect();
        all.push_str(&ok(&words));
    }
    insta::assert_snapshot!(all);
}

#[test]
fn solvers_lists_the_catalog_with_each_solvers_settings() {
    let r = tandem(&["solvers", "--json"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).unwrap();
    let solvers = v["solvers"].as_array().unwrap();
    let names: Vec<&str> = solvers
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, tandem_solvers::SolverKind::NAMES);
    let settings = |name: &str| -> Vec<String> {
        solvers.iter().find(|s| s["name"] == name).unwrap()["settings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(settings("pbvi"), ["epsilon", "seed", "points"]);
    assert_eq!(settings("sarsop"), ["target-gap", "upper"]);
    // Every setting listed is accepted by `solve` for that solver.
    let r = tandem(&["solvers"]);
    assert!(
        r.stdout.contains("settings: --target-gap --upper"),
        "{}",
        r.stdout
    );
}

/// `tandem watch ... | head`: when the reader leaves, the command ends quietly (as a program
/// killed by SIGPIPE), never with an internal error.
#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::io::Read;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args([
            "watch",
            "paper",
            "--baseline",
            "greedy",
            "--human",
            "random",
            "--frames",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    // The read end is dropped here: the next writes fail with EPIPE.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("internal error"), "{stderr}");
    assert!(
        matches!(out.status.code(), Some(0 | 141)),
        "{:?}",
        out.status
    );
}

/// `tandem solvers --json` into a pipe whose reader is already gone: exit 141, as a program
/// killed by SIGPIPE, and nothing on stderr (the JSON writer's error is seen as the pipe's).
#[test]
fn json_into_a_closed_pipe_ends_quietly_with_141() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(["solvers", "--json"])
        .stdout(writer)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(141), "{:?}", out);
    assert_eq!(String::from_utf8_lossy(&out.stderr), "");
}
