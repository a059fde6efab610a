//! Ctrl-C: SIGINT during `tandem solve` stops the solver promptly and still writes a
//! loadable policy and its report; during `tandem simulate` it prints the episodes finished
//! so far, marked partial.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn scratch(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("interrupt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Starts `tandem args`, sends SIGINT after `after`, and returns the exit code, stdout and
/// the time from the signal to the exit.
fn interrupt(args: &[&str], after: Duration) -> (i32, String, Duration) {
    let child = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    std::thread::sleep(after);
    let signalled = Instant::now();
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let took = signalled.elapsed();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        took,
    )
}

#[test]
fn sigint_stops_each_solver_and_keeps_a_loadable_policy() {
    let dir = scratch("solve");
    // Jacobi sweeps to a residual target of 0 keep every solver busy for many seconds.
    for (solver, model, extra) in [
        ("qmdp", "grid-8", vec![]),
        ("mmdp", "grid-10", vec![]),
        ("belief-mdp", "grid-8", vec!["--resolution", "2"]),
    ] {
        let policy = dir.join(format!("{solver}.policy"));
        let mut args = vec![
            "solve",
            model,
            "--solver",
            solver,
            "--epsilon",
            "0",
            "--sweep",
            "jacobi",
            "--json",
            "-o",
            policy.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, stdout, took) = interrupt(&args, Duration::from_secs(3));
        eprintln!(
            "{solver} on {model}: stopped {:.3} s after SIGINT",
            took.as_secs_f64()
        );
        assert_eq!(code, 130, "{solver}: {stdout}");
        assert!(
            took < Duration::from_secs(2),
            "{solver} took {took:?} to stop"
        );
        let report: Value = serde_json::from_str(&stdout).expect("the report is printed");
        assert_eq!(report["termination"], "interrupted");
        assert!(report["value_b0"].as_f64().is_some());
        // The policy is complete and usable.
        let out = Command::new(env!("CARGO_BIN_EXE_tandem"))
            .args([
                "simulate",
                model,
                "--policy",
                policy.to_str().unwrap(),
                "--human",
                "model",
                "--episodes",
                "20",
                "--seed",
                "1",
                "--json",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{solver}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left behind: {name}");
    }
}

#[test]
fn sigint_during_simulate_prints_the_finished_episodes_as_partial() {
    let dir = scratch("simulate");
    let policy = dir.join("qmdp.policy");
    let ok = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(["solve", "--solver", "qmdp", "-o", policy.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(ok.status.success());
    let args = [
        "simulate",
        "--policy",
        policy.to_str().unwrap(),
        "--human",
        "random",
        "--episodes",
        "100000000",
        "--seed",
        "1",
        "--json",
    ];
    let (code, stdout, took) = interrupt(&args, Duration::from_secs(2));
    eprintln!("simulate: stopped {:.3} s after SIGINT", took.as_secs_f64());
    assert_eq!(code, 130);
    assert!(took < Duration::from_secs(2));
    let v: Value = serde_json::from_str(&stdout).expect("the partial result is printed");
    assert_eq!(v["partial"], true);
    let done = v["episodes"].as_u64().unwrap();
    assert!(done > 0 && done < 100_000_000, "{done}");
    assert!(v["metrics"]["steps"]["mean"].as_f64().unwrap() > 0.0);
}
