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

/// Interrupts `tandem solve args` after `after` and checks the report and the policy.
fn interrupted_solve(dir: &Path, model: &str, solver: &str, extra: &[&str], after: Duration) {
    let policy = dir.join(format!("{solver}.policy"));
    let mut args = vec![
        "solve",
        model,
        "--solver",
        solver,
        "--json",
        "-o",
        policy.to_str().unwrap(),
    ];
    args.extend(extra);
    let (code, stdout, took) = interrupt(&args, after);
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
    assert!(report["iterations"].as_u64().unwrap() > 0);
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

#[test]
fn sigint_stops_a_slow_solve_and_keeps_a_loadable_policy() {
    let dir = scratch("solve");
    // Jacobi sweeps of grid-12 to a residual of 0 take some 12 s after the 4 s build.
    interrupted_solve(
        &dir,
        "grid-12",
        "qmdp",
        &["--epsilon", "0", "--sweep", "jacobi"],
        Duration::from_secs(7),
    );
    // The heuristic search never closes its gap on `paper` exactly.
    interrupted_solve(
        &dir,
        "paper",
        "sarsop",
        &["--target-gap", "0"],
        Duration::from_secs(4),
    );
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp-"), "left behind: {name}");
    }
}

#[test]
fn sigint_while_the_belief_grid_is_built_stops_without_a_policy() {
    let dir = scratch("grid");
    let policy = dir.join("grid.policy");
    let args = [
        "solve",
        "grid-10",
        "--solver",
        "belief-mdp",
        "--resolution",
        "3",
        "-o",
        policy.to_str().unwrap(),
    ];
    let child = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    let signalled = Instant::now();
    assert!(
        Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    let took = signalled.elapsed();
    eprintln!(
        "belief-mdp grid build: stopped {:.3} s after SIGINT",
        took.as_secs_f64()
    );
    assert_eq!(out.status.code(), Some(130));
    assert!(took < Duration::from_secs(2), "{took:?}");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.contains("interrupted while building the belief grid"),
        "{stderr}"
    );
    assert!(!policy.exists(), "no policy existed to write");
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
