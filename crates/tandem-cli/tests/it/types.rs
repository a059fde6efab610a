//! Human types end to end: `info` on a typed scenario, `simulate --traces` and `tandem
//! fit` to a scenario file that `solve` takes, the `type_posterior` metric, `watch` with the
//! belief over types, and the errors of fitting.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{scratch_dir, tandem};

fn ok(args: &[&str]) -> String {
    let r = tandem(args);
    assert_eq!(r.code, 0, "tandem {args:?} failed: {}", r.stderr);
    r.stdout
}

fn json(args: &[&str]) -> Value {
    serde_json::from_str(&ok(args)).expect("stdout is one JSON object")
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

const THREE_TYPES: &str = r#"
[[human_types]]
name = "rational"
prior = 0.5
kind = "boltzmann"
rationality = 2.0
[[human_types]]
name = "closest-first"
prior = 0.3
kind = "closest-first"
noise = 0.05
[[human_types]]
name = "random"
prior = 0.2
kind = "random"
"#;

/// `paper` with the three types, written in `dir`.
fn typed_paper(dir: &Path) -> PathBuf {
    let file = dir.join("typed.toml");
    let text = format!("{}{THREE_TYPES}", ok(&["scenario", "paper"]));
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn info_shows_the_types_and_the_sizes() {
    let dir = scratch_dir("types-info");
    let file = typed_paper(&dir);
    let text = ok(&["info", path(&file)]);
    let from = text.find("observed parts").unwrap();
    insta::assert_snapshot!(&text[from..]);
    let v = json(&["info", path(&file), "--json"]);
    assert_eq!(v["states"], 84352);
    assert_eq!(v["human_types"][1]["name"], "closest-first");
    assert_eq!(v["human_types"][1]["noise"], 0.05);
    assert_eq!(v["human_types"][0]["prior"], 0.5);
    // Without types, nothing is added.
    assert!(
        json(&["info", "paper", "--json"])
            .get("human_types")
            .is_none()
    );
}

#[test]
fn traces_fit_to_a_scenario_that_solve_takes() {
    let dir = scratch_dir("types-fit");
    let policy = dir.join("paper.policy");
    ok(&["solve", "paper", "--solver", "qmdp", "-o", path(&policy)]);
    let traces = dir.join("model.jsonl");
    let sim = json(&[
        "simulate",
        "paper",
        "--policy",
        path(&policy),
        "--human",
        "model",
        "--episodes",
        "200",
        "--seed",
        "3",
        "--traces",
        path(&traces),
        "--json",
    ]);
    // One type: no type posterior.
    assert!(sim["metrics"].get("type_posterior").is_none());
    let lines: Vec<Value> = std::fs::read_to_string(&traces)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 200);
    assert_eq!(lines[0]["scenario"], "paper");
    assert_eq!(lines[0]["human"]["kind"], "model");
    assert_eq!(lines[0]["human_model"]["rationality"], 2.0);
    assert_eq!(lines[0]["steps"][0]["x"]["objects"], "fff");
    let steps: f64 = lines
        .iter()
        .map(|l| l["steps"].as_array().unwrap().len() as f64)
        .sum();
    assert!((steps / 200.0 - sim["metrics"]["steps"]["mean"].as_f64().unwrap()).abs() < 1e-9);
    // The same batch with traces and without gives the same numbers.
    let plain = json(&[
        "simulate",
        "paper",
        "--policy",
        path(&policy),
        "--human",
        "model",
        "--episodes",
        "200",
        "--seed",
        "3",
        "--json",
    ]);
    assert_eq!(plain["metrics"], sim["metrics"]);
    let out = dir.join("humans.toml");
    let fit = json(&["fit", "paper", path(&traces), "-o", path(&out), "--json"]);
    assert_eq!(fit["episodes"], 200);
    assert_eq!(fit["types"][0]["kind"], "boltzmann");
    let beta = &fit["types"][0]["parameters"]["rationality"];
    let ci = beta["ci95"].as_array().unwrap();
    assert!(
        ci[0].as_f64().unwrap() < 2.0 && 2.0 < ci[1].as_f64().unwrap(),
        "{beta}"
    );
    assert_eq!(fit["candidates"].as_array().unwrap().len(), 3);
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(written.starts_with("# tandem fit: 1 types fitted to 200 episodes"));
    assert!(written.contains("[[human_types]]\nname = \"boltzmann\""));
    // The written file is a scenario: solve takes it.
    let solved = json(&[
        "solve",
        path(&out),
        "--solver",
        "qmdp",
        "-o",
        path(&dir.join("fitted.policy")),
        "--json",
    ]);
    assert_eq!(solved["termination"], "converged");
    // The text report.
    let text = ok(&["fit", "paper", path(&traces), "-o", path(&out)]);
    assert!(
        text.contains("kinds tried (the lowest BIC is kept)"),
        "{text}"
    );
    assert!(text.contains("rationality"), "{text}");
}

#[test]
fn a_typed_robot_reports_the_posterior_on_the_true_type_and_watch_shows_the_types() {
    let dir = scratch_dir("types-sim");
    let file = typed_paper(&dir);
    let policy = dir.join("typed.policy");
    ok(&[
        "solve",
        path(&file),
        "--solver",
        "qmdp",
        "-o",
        path(&policy),
    ]);
    for human in ["closest-first", "random"] {
        let v = json(&[
            "simulate",
            path(&file),
            "--policy",
            path(&policy),
            "--human",
            human,
            "--episodes",
            "100",
            "--seed",
            "1",
            "--json",
        ]);
        let tp = &v["metrics"]["type_posterior"];
        assert!(tp["mean"].as_f64().unwrap() > 0.8, "{human}: {tp}");
    }
    // The fickle human is none of the types.
    let v = json(&[
        "simulate",
        path(&file),
        "--policy",
        path(&policy),
        "--human",
        "fickle",
        "--episodes",
        "20",
        "--seed",
        "1",
        "--json",
    ]);
    assert!(v["metrics"].get("type_posterior").is_none());
    let text = ok(&[
        "simulate",
        path(&file),
        "--policy",
        path(&policy),
        "--human",
        "random",
        "--episodes",
        "20",
        "--seed",
        "1",
    ]);
    assert!(text.contains("type_posterior"), "{text}");
    let frames = ok(&[
        "watch",
        path(&file),
        "--policy",
        path(&policy),
        "--human",
        "closest-first",
        "--seed",
        "2",
        "--frames",
        "--horizon",
        "3",
    ]);
    insta::assert_snapshot!(frames);
}

#[test]
fn fitting_errors_name_the_file_line_and_step() {
    let dir = scratch_dir("types-errors");
    let policy = dir.join("grid3.policy");
    ok(&["solve", "grid-3", "--solver", "qmdp", "-o", path(&policy)]);
    let traces = dir.join("grid3.jsonl");
    ok(&[
        "simulate",
        "grid-3",
        "--policy",
        path(&policy),
        "--human",
        "random",
        "--episodes",
        "3",
        "--seed",
        "1",
        "--traces",
        path(&traces),
    ]);
    let out = dir.join("out.toml");
    let fail = |args: &[&str]| {
        let r = tandem(args);
        assert_ne!(r.code, 0, "{args:?} succeeded");
        (r.code, r.stderr.replace(path(&dir), "DIR"))
    };
    let mut report = String::new();
    let mut case = |name: &str, (code, msg): (i32, String)| {
        report.push_str(&format!("{name} (exit {code}):\n    {}\n", msg.trim_end()));
    };
    case(
        "another scenario's traces",
        fail(&["fit", "paper", path(&traces), "-o", path(&out)]),
    );
    let broken = dir.join("broken.jsonl");
    let text = std::fs::read_to_string(&traces).unwrap();
    let second = text
        .lines()
        .nth(1)
        .unwrap()
        .replacen("\"human\":\"", "\"human\":\"x", 1);
    std::fs::write(
        &broken,
        format!("{}\n{second}\n", text.lines().next().unwrap()),
    )
    .unwrap();
    case(
        "an unknown action",
        fail(&["fit", "grid-3", path(&broken), "-o", path(&out)]),
    );
    case(
        "an unknown kind",
        fail(&[
            "fit",
            "grid-3",
            path(&traces),
            "--kinds",
            "boltzmann,lazy",
            "-o",
            path(&out),
        ]),
    );
    case(
        "more types than episodes",
        fail(&[
            "fit",
            "grid-3",
            path(&traces),
            "--types",
            "4",
            "-o",
            path(&out),
        ]),
    );
    case(
        "no such traces file",
        fail(&[
            "fit",
            "grid-3",
            path(&dir.join("none.jsonl")),
            "-o",
            path(&out),
        ]),
    );
    let tiger = write_tiger(&dir);
    let tiger_policy = dir.join("tiger.policy");
    ok(&[
        "solve",
        path(&tiger),
        "--solver",
        "qmdp",
        "-o",
        path(&tiger_policy),
    ]);
    case(
        "traces of a .pomdp model",
        fail(&[
            "simulate",
            path(&tiger),
            "--policy",
            path(&tiger_policy),
            "--episodes",
            "1",
            "--seed",
            "1",
            "--traces",
            path(&out),
        ]),
    );
    insta::assert_snapshot!(report);
    assert!(!out.exists(), "nothing written on failure");
}

fn write_tiger(dir: &Path) -> PathBuf {
    let file = dir.join("tiger.pomdp");
    std::fs::write(&file, crate::common::TIGER).unwrap();
    file
}
