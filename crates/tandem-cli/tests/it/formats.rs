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

/// SARSOP's own policies (`../shared/sarsop/`, written by `pomdpsol`), simulated by tandem:
/// the 95% interval of the discounted return holds the value SARSOP reported for the
/// policy (its lower bound at b0 is the value of the plan its vectors are; on Tiger the
/// bounds meet at the optimum).
#[test]
fn sarsops_own_policies_return_what_sarsop_reported() {
    let (Some(sarsop), Some(pomdp)) = (
        tandem_testkit::shared_sarsop_dir(),
        tandem_testkit::shared_pomdp_dir(),
    ) else {
        return;
    };
    let interval = |model: &Path, policy: &Path| -> (f64, f64) {
        let v = json(&[
            "simulate",
            s(model),
            "--policy",
            s(policy),
            "--episodes",
            "2000",
            "--seed",
            "1",
            "--json",
        ]);
        let ci = &v["metrics"]["discounted_return"]["ci95"];
        (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap())
    };
    // The XML policy pomdpsol wrote for tiger.95: SARSOP's bounds [19.3713, 19.3714].
    let (lo, hi) = interval(
        &pomdp.join("tiger.95.POMDP"),
        &sarsop.join("tiger.95-sarsop.policy"),
    );
    assert!(lo <= 19.3713 && 19.3714 <= hi, "[{lo}, {hi}]");
    // The older plane format, for SARSOP's factored Tiger: its lower bound 19.3711 at b0.
    let (lo, hi) = interval(&sarsop.join("Tiger.pomdpx"), &sarsop.join("Tiger.policy"));
    assert!(lo <= 19.3711 && 19.3711 <= hi, "[{lo}, {hi}]");
    // Hallway after 10 s of SARSOP: bounds [0.970911, 1.21949]; the policy is worth at least
    // its lower bound, at most the upper.
    let (lo, hi) = interval(
        &pomdp.join("Hallway.pomdp"),
        &sarsop.join("Hallway-sarsop-10s.policy"),
    );
    assert!(hi >= 0.970911 && lo <= 1.21949, "[{lo}, {hi}]");
}
