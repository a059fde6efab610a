//! SARSOP's formats through the binary: a model exported as `.pomdpx` loads back and solves
//! to the same values; a policy exported as a SARSOP `.policy` file acts exactly as the
//! tandem policy it came from in `simulate`; a policy without alpha vectors, or a SARSOP file
//! for another model, is refused with what is wrong.

use std::path::Path;

use serde_json::Value;

use crate::common::{self, TIGER, tandem};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(args: &[&str]) -> Value {
    let r = tandem(args);
    assert_eq!(r.code, 0, "tandem {args:?} failed: {}", r.stderr);
    serde_json::from_str(&r.stdout).expect("stdout is one JSON object")
}

#[test]
fn a_pomdpx_export_loads_back_and_solves_to_the_same_values() {
    let dir = common::scratch_dir("formats");
    let tiger = dir.join("tiger.pomdp");
    std::fs::write(&tiger, TIGER).unwrap();
    let pomdpx = dir.join("tiger.pomdpx");
    let r = tandem(&["export", s(&tiger), "--format", "pomdpx", "-o", s(&pomdpx)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        std::fs::read_to_string(&pomdpx)
            .unwrap()
            .contains("<pomdpx")
    );
    for solver in ["qmdp", "fib", "sarsop"] {
        let solve = |model: &Path| {
            json(&[
                "solve",
                s(model),
                "--solver",
                solver,
                "-o",
                s(&dir.join(format!("{solver}.policy"))),
                "--json",
            ])
        };
        let (a, b) = (solve(&tiger), solve(&pomdpx));
        assert_eq!(a["value_b0"], b["value_b0"], "{solver}");
        assert_eq!(a["upper_b0"], b["upper_b0"], "{solver}");
    }
    // A scenario exports with its observed part as a fully observed variable.
    let grid = dir.join("grid-3.pomdpx");
    let r = tandem(&["export", "grid-3", "--format", "pomdpx", "-o", s(&grid)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&grid).unwrap();
    assert!(text.contains("fullyObs=\"true\""), "no observed variable");
    let info = json(&["info", s(&grid), "--json"]);
    let scenario = json(&["info", "grid-3", "--json"]);
    assert_eq!(info["observed_states"], scenario["observed_states"]);
}

#[test]
fn a_sarsop_policy_acts_as_the_tandem_policy_it_came_from() {
    let dir = common::scratch_dir("formats");
    let tiger = dir.join("tiger.pomdp");
    std::fs::write(&tiger, TIGER).unwrap();
    let ours = dir.join("tiger.policy");
    json(&[
        "solve",
        s(&tiger),
        "--solver",
        "sarsop",
        "-o",
        s(&ours),
        "--json",
    ]);
    let theirs = dir.join("tiger-sarsop.policy");
    let r = tandem(&[
        "export-policy",
        s(&ours),
        s(&tiger),
        "--format",
        "sarsop",
        "-o",
        s(&theirs),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let text = std::fs::read_to_string(&theirs).unwrap();
    assert!(text.contains("<AlphaVector vectorLength=\"2\""), "{text}");
    let simulate = |policy: &Path| {
        json(&[
            "simulate",
            s(&tiger),
            "--policy",
            s(policy),
            "--episodes",
            "200",
            "--seed",
            "3",
            "--horizon",
            "20",
            "--json",
        ])
    };
    let (a, b) = (simulate(&ours), simulate(&theirs));
    assert_eq!(a["metrics"], b["metrics"]);
    assert_eq!(b["solver"], "sarsop-file");
    assert_eq!(a["solver"], "sarsop");
}

#[test]
fn policies_without_vectors_and_sarsop_files_for_another_model_are_refused() {
    let dir = common::scratch_dir("formats");
    let tiger = dir.join("tiger.pomdp");
    std::fs::write(&tiger, TIGER).unwrap();
    let grid = dir.join("grid.policy");
    json(&[
        "solve",
        s(&tiger),
        "--solver",
        "belief-mdp",
        "-o",
        s(&grid),
        "--json",
    ]);
    let out = dir.join("out.policy");
    let r = tandem(&[
        "export-policy",
        s(&grid),
        s(&tiger),
        "--format",
        "sarsop",
        "-o",
        s(&out),
    ]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("has no alpha vectors"), "{}", r.stderr);
    assert!(!out.exists(), "nothing is written for a refused export");
    // A SARSOP file of Tiger's vectors, used on grid-3, is refused naming the file.
    let ours = dir.join("tiger.policy");
    json(&[
        "solve",
        s(&tiger),
        "--solver",
        "qmdp",
        "-o",
        s(&ours),
        "--json",
    ]);
    let theirs = dir.join("tiger-sarsop.policy");
    let r = tandem(&[
        "export-policy",
        s(&ours),
        s(&tiger),
        "--format",
        "sarsop",
        "-o",
        s(&theirs),
    ]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let r = tandem(&[
        "simulate",
        "grid-3",
        "--policy",
        s(&theirs),
        "--human",
        "random",
        "--episodes",
        "2",
    ]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("not a SARSOP policy for this model"),
        "{}",
        r.stderr
    );
}
