//! Ctrl-C: SIGINT during `tandem solve` stops the solver and still writes a loadable policy
//! and its report; during the belief grid's build it stops without a policy; before any
//! work has started (while the model is built) it exits at once; during `tandem simulate` it
//! stops mid-episode and prints the episodes finished so far, marked partial; during `tandem
//! run` the table says which row is partial.
//!
//! Each run uses `--progress plain` and is signalled only once the phase under test has
//! shown on stderr, so that a loaded machine (a slower model build) cannot make the test
//! interrupt the wrong phase. No test asserts how fast the process stops (a shared 2-core
//! machine makes any such figure flaky); each prints the time it took, and a generous
//! deadline only tells a process that never stops from one that does.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use serde_json::Value;

fn scratch(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("interrupt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// What an interrupted run gave.
struct Interrupted {
    code: i32,
    stdout: String,
    stderr: String,
}

/// How long a signalled process may take before the test calls it stuck: a liveness bound,
/// not a latency figure.
const STUCK: Duration = Duration::from_secs(120);

/// Starts `tandem --progress plain args`, waits for a line of stderr for which `phase`
/// holds, sends SIGINT, and collects what the process printed.
fn interrupt(args: &[&str], phase: impl Fn(&str) -> bool) -> Interrupted {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(["--progress", "plain"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let stderr = child.stderr.take().unwrap();
    let (lines, seen) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(stderr).lines() {
            let line = line.unwrap();
            all.push_str(&line);
            all.push('\n');
            let _ = lines.send(line);
        }
        all
    });
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match seen.recv_timeout(left) {
            Ok(line) if phase(&line) => break,
            Ok(_) => {}
            Err(e) => {
                let _ = child.kill();
                panic!("{args:?}: the phase never showed on stderr ({e})");
            }
        }
    }
    let signalled = Instant::now();
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let stdout = child.stdout.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut BufReader::new(stdout), &mut s).unwrap();
        s
    });
    let code = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status.code().unwrap_or(-1);
        }
        if signalled.elapsed() > STUCK {
            let _ = child.kill();
            panic!("{args:?} still runs {STUCK:?} after SIGINT");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    eprintln!(
        "{}: stopped {:.3} s after SIGINT",
        args.join(" "),
        signalled.elapsed().as_secs_f64()
    );
    Interrupted {
        code,
        stdout: out.join().unwrap(),
        stderr: reader.join().unwrap(),
    }
}

/// A phase: a line of stderr that contains `text`.
fn seen(text: &str) -> impl Fn(&str) -> bool + '_ {
    move |line| line.contains(text)
}

/// A progress line `prefix N/M episodes` with N > 0: some episode has finished.
fn some_finished(prefix: &str) -> impl Fn(&str) -> bool + '_ {
    move |line| {
        line.strip_prefix(prefix)
            .and_then(|rest| rest.trim_start().split('/').next())
            .and_then(|n| n.parse::<u64>().ok())
            .is_some_and(|n| n > 0)
    }
}

/// Interrupts `tandem solve model --solver solver extra` once it has reported an iteration,
/// and checks the report and the policy.
fn interrupted_solve(dir: &Path, model: &str, solver: &str, extra: &[&str]) {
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
    let run = interrupt(&args, seen("iteration"));
    assert_eq!(run.code, 130, "{solver}: {}{}", run.stdout, run.stderr);
    let report: Value = serde_json::from_str(&run.stdout).expect("the report is printed");
    assert_eq!(report["termination"], "interrupted");
    assert!(report["iterations"].as_u64().unwrap() > 0);
    assert!(
        run.stderr.contains("wrote the best policy so far"),
        "{}",
        run.stderr
    );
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
    // Jacobi sweeps of grid-10 to a residual of 0 take some 7 s after the 2 s build; the
    // first progress line comes a second into the sweeps.
    interrupted_solve(
        &dir,
        "grid-10",
        "qmdp",
        &["--epsilon", "0", "--sweep", "jacobi"],
    );
    // The heuristic search never closes its gap on `paper` exactly.
    interrupted_solve(&dir, "paper", "sarsop", &["--target-gap", "0"]);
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
    // The model is built when the solve starts; the grid then takes some 5 s to build.
    let run = interrupt(&args, seen("solving grid-10 with belief-mdp"));
    assert_eq!(run.code, 130, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("interrupted while building the belief grid"),
        "{}",
        run.stderr
    );
    assert!(!policy.exists(), "no policy existed to write");
}

#[test]
fn sigint_while_the_belief_grid_of_grid_9_at_resolution_4_is_built_stops_without_a_policy() {
    let dir = scratch("grid-9");
    let policy = dir.join("grid.policy");
    let args = [
        "solve",
        "grid-9",
        "--solver",
        "belief-mdp",
        "--resolution",
        "4",
        "-o",
        policy.to_str().unwrap(),
    ];
    // Some ten million vertices: the build checks the interrupt between chunks of 4,096.
    let run = interrupt(&args, seen("solving grid-9 with belief-mdp"));
    assert_eq!(run.code, 130, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("interrupted while building the belief grid"),
        "{}",
        run.stderr
    );
    assert!(!policy.exists(), "no policy existed to write");
}

#[test]
fn sigint_during_the_searchs_set_up_on_grid_8_keeps_its_starting_bounds_as_a_policy() {
    let dir = scratch("search-setup");
    let policy = dir.join("sarsop.policy");
    let args = [
        "solve",
        "grid-8",
        "--solver",
        "sarsop",
        "--json",
        "-o",
        policy.to_str().unwrap(),
    ];
    // The starting bounds (FIB and blind over 259,392 states) take seconds before the
    // first trial: the signal comes while they sweep. They stop after their current sweep,
    // shifted by their margins (so still bounds), and no trial runs.
    let run = interrupt(&args, seen("solving grid-8 with sarsop"));
    assert_eq!(run.code, 130, "{}{}", run.stdout, run.stderr);
    let report: Value = serde_json::from_str(&run.stdout).expect("the report is printed");
    assert_eq!(report["termination"], "interrupted");
    assert_eq!(report["iterations"], 0, "{report}");
    let (lo, up) = (
        report["lower_b0"].as_f64().unwrap(),
        report["upper_b0"].as_f64().unwrap(),
    );
    assert!(lo.is_finite() && up.is_finite() && lo <= up, "{report}");
    // grid-8's optimum lies in the converged search's bracket [17.097, 17.751] (60 s of
    // the search): cut short, the bounds are looser, never crossed.
    assert!(lo <= 17.751 && up >= 17.097, "{report}");
    assert!(policy.is_file(), "the starting policy is written");
}

#[test]
fn sigint_while_the_model_is_built_exits_at_once_with_nothing_written() {
    let dir = scratch("model");
    let policy = dir.join("model.policy");
    let args = [
        "solve",
        "grid-12",
        "--solver",
        "qmdp",
        "-o",
        policy.to_str().unwrap(),
    ];
    // grid-12's model takes some 4 s to build, longer on a loaded machine.
    let run = interrupt(&args, seen("loading grid-12"));
    assert_eq!(run.code, 130, "{}", run.stderr);
    assert!(
        run.stderr
            .contains("interrupted before any result: exiting, nothing written"),
        "{}",
        run.stderr
    );
    assert!(!run.stderr.contains("solving"), "{}", run.stderr);
    assert!(!policy.exists());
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
    let run = interrupt(&args, some_finished("simulating"));
    assert_eq!(run.code, 130, "{}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).expect("the partial result is printed");
    assert_eq!(v["partial"], true);
    let done = v["episodes"].as_u64().unwrap();
    assert!(done > 0 && done < 100_000_000, "{done}");
    assert!(v["metrics"]["steps"]["mean"].as_f64().unwrap() > 0.0);
}

#[test]
fn sigint_stops_endless_episodes_between_two_steps_and_prints_the_partial_batch() {
    let dir = scratch("endless");
    let model = dir.join("tiger.pomdp");
    std::fs::write(&model, tandem_testkit::TIGER).unwrap();
    let policy = dir.join("tiger.policy");
    let ok = Command::new(env!("CARGO_BIN_EXE_tandem"))
        .args(["solve", model.to_str().unwrap(), "--solver", "qmdp", "-o"])
        .arg(&policy)
        .output()
        .unwrap();
    assert!(ok.status.success());
    // Tiger never ends, so at the largest horizon no episode can finish: before, the first
    // Ctrl-C waited for the running episodes to end (billions of steps).
    let args = [
        "simulate",
        model.to_str().unwrap(),
        "--policy",
        policy.to_str().unwrap(),
        "--episodes",
        "4",
        "--horizon",
        "4294967295",
    ];
    let run = interrupt(&args, seen("simulating"));
    assert_eq!(run.code, 130, "{}", run.stderr);
    assert!(
        run.stdout
            .contains("0 episodes (PARTIAL: interrupted, 4 requested)"),
        "{}",
        run.stdout
    );
    assert!(
        run.stdout
            .contains("no episode finished before the interrupt"),
        "{}",
        run.stdout
    );
    assert!(!run.stderr.contains("interrupted twice"), "{}", run.stderr);
}

#[test]
fn sigint_during_run_marks_the_interrupted_row_partial_in_the_table() {
    let args = ["run", "grid-3", "--episodes", "100000000"];
    // Interrupt the first batch once some of its episodes have finished.
    let run = interrupt(&args, some_finished("qmdp vs random"));
    assert_eq!(run.code, 130, "{}", run.stderr);
    let rows: Vec<&str> = run
        .stdout
        .lines()
        .filter(|l| l.starts_with("qmdp") || l.starts_with("mmdp") || l.starts_with("belief"))
        .collect();
    assert_eq!(rows.len(), 1, "{}", run.stdout);
    assert!(rows[0].starts_with("qmdp "), "{}", run.stdout);
    assert!(rows[0].contains(" random (partial) "), "{}", run.stdout);
    assert!(
        run.stdout
            .contains("PARTIAL: interrupted: qmdp vs random has "),
        "{}",
        run.stdout
    );
    assert!(
        run.stdout
            .contains(" of 100000000 episodes; the rows after it were not run"),
        "{}",
        run.stdout
    );
    // The JSON says the same.
    let run = interrupt(
        &["run", "grid-3", "--episodes", "100000000", "--json"],
        some_finished("qmdp vs random"),
    );
    assert_eq!(run.code, 130, "{}", run.stderr);
    let v: Value = serde_json::from_str(&run.stdout).expect("the partial table is printed");
    assert_eq!(v["partial"], true);
    assert_eq!(v["runs"].as_array().unwrap().len(), 1);
    assert_eq!(v["runs"][0]["partial"], true);
    assert!(v["runs"][0]["episodes"].as_u64().unwrap() > 0);
}

#[test]
fn sigint_while_run_solves_prints_the_table_so_far_and_says_where_it_stopped() {
    // QMDP's sweeps of grid-10 to a residual of 0 take seconds after the model's build.
    let args = ["run", "grid-10", "--epsilon", "0", "--episodes", "10"];
    let run = interrupt(&args, seen("solving with qmdp"));
    assert_eq!(run.code, 130, "{}", run.stderr);
    assert!(
        run.stdout.starts_with("grid-10: 10 episodes per row"),
        "{}",
        run.stdout
    );
    assert!(
        run.stdout.contains(
            "PARTIAL: interrupted while solving with qmdp; its rows and those after were not run"
        ),
        "{}",
        run.stdout
    );
}
