//! `cargo xtask`: the project's automation, written in Rust.
//!
//! - `cargo xtask reproduce [--check]`: regenerates the paper's Figure 2 and Figure 3 data
//!   and our Figures 4 and 5 in `fixtures/` (`fig2.json`, `fig2-timings.json`, `fig3.json`,
//!   `fig4.json`, `fig4-timings.json`, `fig5.json`, `fig5-timings.json`) and their plots
//!   (`fig2.svg`, `fig3.svg`, `fig4.svg`, `fig5.svg`); with `--check`, recomputes the data
//!   and fails with a diff when a committed fixture is stale, writing nothing.
//! - `cargo xtask compare-online [--episodes N] [--millis MS] [--big-episodes M]`: the long
//!   comparisons of the online planner (tens of minutes; see `xtask::compare`): `online` at
//!   MS ms a step (default 100) against QMDP on `paper` and `grid-5-k5` over N episodes
//!   (default 1,000), against the greedy robot and POMCP on `grid-10-k8` and `grid-20-k12`
//!   over M episodes (default 100), and POMCP's defaults on Tiger over 20 steps.
//! - `cargo xtask fuzz [--seconds N] [TARGET ...]`: runs every fuzz target of `fuzz/` (or
//!   those named) for N seconds each (default 60) with cargo-fuzz on stable (`-s none`),
//!   starting from the seed corpora in `fuzz/seeds/`, and reports the executions per target
//!   and in total.
//! - `cargo xtask bench-search [--update] [--only NAME,...]`: the heuristic search on every
//!   shared file and the domain's models, compared with `fixtures/search-baseline.json`
//!   (see `bench_search.rs`); `--update` writes the baseline.
//! - `cargo xtask lint`: `cargo fmt --check` and `cargo clippy -D warnings` over the
//!   workspace, the checks every commit must pass.
//! - `cargo xtask loadtest [--participants N] [--seconds S] [--pace P]`: the studio under
//!   load on loopback (see `loadtest.rs`): N participants (default 50) stepping as fast as
//!   the server answers (or P steps a second each) for S seconds (default 10) per robot,
//!   QMDP and `online`; server-side step latency p50/p99, steps per second, and no step
//!   lost or duplicated in the database.

mod loadtest;

mod bench_search;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use xtask::fig4::{Fig4Config, SOLVERS, fig4, fig4_svg};
use xtask::fig5::{FIG5_ROBOTS, Fig5Config, fig5, fig5_svg};
use xtask::figures::{Fig2Config, Fig3Config, PeakMemory, fig2, fig3};
use xtask::fixtures::{diff, fixture_text};
use xtask::plot::{fig2_svg, fig3_svg};

const USAGE: &str = "usage: cargo xtask <task>

tasks:
  reproduce [--check]   regenerate Figures 2, 3 (the paper's), 4 (types) and 5 (online
                        planning) in fixtures/; --check recomputes the data and fails if a
                        committed fixture is stale
  compare-online [--episodes N] [--millis MS] [--big-episodes M]
                        the online planner's long comparisons (tens of minutes): against
                        QMDP over N episodes (default 1000) at MS ms a step (default 100),
                        against the greedy robot and POMCP on large grids (M, default 100)
  fuzz [--seconds N] [TARGET...]
                        run every fuzz target (or those named) for N seconds each (default
                        60) and count executions
  bench-search [--update] [--only NAME,...]
                        the search's table (time to 10/5/1% and bounds after 1, 5, 10 and
                        60 s per model) against fixtures/search-baseline.json; --update
                        writes the baseline
  lint                  cargo fmt --check and cargo clippy -D warnings
  loadtest [--participants N] [--seconds S] [--pace P]
                        the studio under load on loopback: N participants (default 50)
                        for S seconds (default 10) with a QMDP and an online robot, as
                        fast as answered or P steps a second each";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    match args.as_slice() {
        ["reproduce"] => reproduce(false),
        ["reproduce", "--check"] => reproduce(true),
        ["lint"] => lint(),
        ["compare-online", rest @ ..] => match compare_flags(rest) {
            Ok((episodes, millis, big)) => compare_online(episodes, millis, big),
            Err(e) => {
                eprintln!("error: {e}\n\n{USAGE}");
                ExitCode::from(2)
            }
        },
        ["fuzz", rest @ ..] => fuzz_command(rest),
        ["bench-search", rest @ ..] => bench_search::bench_search(&root(), rest),
        ["loadtest", rest @ ..] => match loadtest_flags(rest) {
            Ok((n, s, p)) => match loadtest::loadtest(n, s, p, &root().join("target/loadtest")) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            },
            Err(e) => {
                eprintln!("error: {e}\n\n{USAGE}");
                ExitCode::from(2)
            }
        },
        [] => {
            eprintln!("{USAGE}");
            ExitCode::from(2)
        }
        other => {
            eprintln!(
                "error: unknown task or flags `{}`\n\n{USAGE}",
                other.join(" ")
            );
            ExitCode::from(2)
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives in the workspace")
        .to_path_buf()
}

/// The process's peak resident set, reset between stages through `/proc/self/clear_refs`
/// (Linux); `None` elsewhere.
struct ProcPeak;

impl PeakMemory for ProcPeak {
    fn reset(&mut self) {
        let _ = std::fs::write("/proc/self/clear_refs", "5");
    }
    fn read(&mut self) -> Option<u64> {
        let status = std::fs::read_to_string("/proc/self/status").ok()?;
        let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    }
}

/// Writes `text` to `path` by the output rule every front end follows (`tandem-io`):
/// atomically, keeping the file's mode, through a link, never replacing a device.
fn write(path: &Path, text: &str) -> Result<(), tandem_io::Error> {
    tandem_io::Output::new(path).write_bytes(text.as_bytes())
}

fn reproduce(check: bool) -> ExitCode {
    let dir = root().join("fixtures");
    let started = Instant::now();
    let log = |figure: &str, msg: &str| {
        eprintln!(
            "[{:>6.1} s] {figure}: {msg}",
            started.elapsed().as_secs_f64()
        )
    };
    let t2 = Instant::now();
    let (f2, timings) = fig2(&Fig2Config::full(), &mut ProcPeak, &mut |m| {
        log("figure 2", m)
    });
    eprintln!("figure 2 computed in {:.1} s", t2.elapsed().as_secs_f64());
    let t3 = Instant::now();
    let f3 = fig3(&Fig3Config::full(), &mut |m| log("figure 3", m));
    eprintln!("figure 3 computed in {:.1} s", t3.elapsed().as_secs_f64());
    let t4 = Instant::now();
    let (f4, timings4) = fig4(&Fig4Config::full(), &SOLVERS, &mut |m| log("figure 4", m));
    eprintln!("figure 4 computed in {:.1} s", t4.elapsed().as_secs_f64());
    let t5 = Instant::now();
    let (f5, timings5) = fig5(&Fig5Config::full(), &FIG5_ROBOTS, &mut |m| {
        log("figure 5", m)
    });
    eprintln!("figure 5 computed in {:.1} s", t5.elapsed().as_secs_f64());
    let fixtures = [
        ("fig2.json", fixture_text(&f2)),
        ("fig3.json", fixture_text(&f3)),
        ("fig4.json", fixture_text(&f4)),
        ("fig5.json", fixture_text(&f5)),
    ];
    if check {
        let mut stale = false;
        for (name, text) in &fixtures {
            let path = dir.join(name);
            let committed = std::fs::read_to_string(&path).unwrap_or_default();
            if let Some(d) = diff(&committed, text, 40) {
                eprintln!("STALE: fixtures/{name} differs from what the code computes now:\n{d}");
                stale = true;
            } else {
                eprintln!("ok: fixtures/{name} is up to date");
            }
        }
        return if stale {
            eprintln!("run `cargo xtask reproduce` and review the change");
            ExitCode::FAILURE
        } else {
            ExitCode::SUCCESS
        };
    }
    let plots = match (
        fig2_svg(&f2, &timings),
        fig3_svg(&f3),
        fig4_svg(&f4),
        fig5_svg(&f5, &timings5),
    ) {
        (Ok(a), Ok(b), Ok(c), Ok(d)) => [
            ("fig2.svg", a),
            ("fig3.svg", b),
            ("fig4.svg", c),
            ("fig5.svg", d),
        ],
        (Err(e), _, _, _) | (_, Err(e), _, _) | (_, _, Err(e), _) | (_, _, _, Err(e)) => {
            eprintln!("error: cannot draw the figures: {e}");
            return ExitCode::FAILURE;
        }
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: cannot create {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    let timings_text = fixture_text(&timings);
    let timings4_text = fixture_text(&timings4);
    let timings5_text = fixture_text(&timings5);
    let all = fixtures
        .iter()
        .chain(plots.iter())
        .map(|(n, t)| (*n, t.as_str()))
        .chain([
            ("fig2-timings.json", timings_text.as_str()),
            ("fig4-timings.json", timings4_text.as_str()),
            ("fig5-timings.json", timings5_text.as_str()),
        ]);
    for (name, text) in all {
        let path = dir.join(name);
        if let Err(e) = write(&path, text) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        eprintln!("wrote fixtures/{name}");
    }
    eprintln!("reproduced in {:.1} s", started.elapsed().as_secs_f64());
    ExitCode::SUCCESS
}

/// `--participants N` (1 to 500, default 50), `--seconds S` (1 to 600, default 10) and
/// `--pace P` (steps a second per participant, 0 to 100; default 0, as fast as answered).
fn loadtest_flags(args: &[&str]) -> Result<(usize, u64, f64), String> {
    let (mut n, mut s, mut pace) = (50usize, 10u64, 0.0f64);
    let mut it = args.iter();
    while let Some(&flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let number: f64 = value
            .parse()
            .map_err(|_| format!("{flag} {value}: not a number"))?;
        let whole = number.fract() == 0.0;
        match flag {
            "--participants" if whole && (1.0..=500.0).contains(&number) => n = number as usize,
            "--seconds" if whole && (1.0..=600.0).contains(&number) => s = number as u64,
            "--pace" if (0.0..=100.0).contains(&number) => pace = number,
            "--participants" => {
                return Err(format!("{flag} {value}: a whole number from 1 to 500"));
            }
            "--seconds" => return Err(format!("{flag} {value}: a whole number from 1 to 600")),
            "--pace" => return Err(format!("{flag} {value}: from 0 to 100 steps a second")),
            other => return Err(format!("unknown flag {other}")),
        }
    }
    Ok((n, s, pace))
}

/// `--episodes N`, `--millis MS` and `--big-episodes M`, each optional.
fn compare_flags(args: &[&str]) -> Result<(u64, u64, u64), String> {
    let (mut episodes, mut millis, mut big) = (1000, 100, 100);
    let mut it = args.iter();
    while let Some(&flag) = it.next() {
        let value = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let n: u64 = value
            .parse()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("{flag} needs a positive whole number, not `{value}`"))?;
        match flag {
            "--episodes" => episodes = n,
            "--millis" => millis = n,
            "--big-episodes" => big = n,
            other => return Err(format!("unknown flag `{other}`")),
        }
    }
    Ok((episodes, millis, big))
}

/// One line of the comparison's report.
fn report_line(e: &xtask::compare::Entry) {
    let s = &e.discounted_return;
    eprintln!(
        "  {:<12} {:<28} {:>6} episodes  return {:>8.3} [{:>8.3}, {:>8.3}]  conflicts {:>6.3}  ({:.0} s)",
        e.model, e.robot, e.episodes, s.mean, s.ci95[0], s.ci95[1], e.conflicts.mean, e.seconds
    );
}

fn compare_online(episodes: u64, millis: u64, big: u64) -> ExitCode {
    use tandem_model::{Generative, Scenario};
    use tandem_sim::BatchConfig;
    use tandem_solvers::DecisionBudget;
    use xtask::compare::*;
    let started = Instant::now();
    let budget = DecisionBudget::Time { millis };
    eprintln!(
        "1. online at {millis} ms a step against QMDP, the model human, {episodes} episodes \
         (within 2% of QMDP, or above?)"
    );
    let mut ok = true;
    for name in ["paper", "grid-5-k5"] {
        let scenario = Scenario::embedded(name).expect("embedded");
        let config = BatchConfig {
            episodes,
            seed: 15,
            horizon: scenario.horizon,
        };
        let q = qmdp_entry(&scenario, config);
        report_line(&q);
        let g = Generative::from_scenario(scenario).expect("embedded");
        let o = in_generative_world(
            &g,
            &format!("online ({millis} ms a step)"),
            &online_on(&g, budget),
            config,
        );
        report_line(&o);
        let (a, b) = (o.discounted_return.mean, q.discounted_return.mean);
        let within = a >= b - 0.02 * b.abs();
        ok &= within;
        eprintln!(
            "  -> online / QMDP = {:.4}: {}",
            a / b,
            if within {
                "within 2% or above"
            } else {
                "MORE THAN 2% BELOW"
            }
        );
    }
    eprintln!(
        "2. on grids too large to enumerate, the model human, {big} episodes (intervals apart?)"
    );
    for name in ["grid-10-k8", "grid-20-k12"] {
        let scenario = Scenario::embedded(name).expect("embedded");
        let config = BatchConfig {
            episodes: big,
            seed: 16,
            horizon: scenario.horizon,
        };
        let g = Generative::from_scenario(scenario).expect("embedded");
        let o = in_generative_world(
            &g,
            &format!("online ({millis} ms a step)"),
            &online_on(&g, budget),
            config,
        );
        report_line(&o);
        let others = [
            in_generative_world(&g, "greedy", &greedy_of(&g), config),
            in_generative_world(
                &g,
                "pomcp, uniform rollouts (1000)",
                &pomcp_on(&g, 1000, true),
                config,
            ),
            in_generative_world(
                &g,
                "pomcp, defaults (1000)",
                &pomcp_on(&g, 1000, false),
                config,
            ),
        ];
        for e in &others {
            report_line(e);
            let apart = o.discounted_return.ci95[0] > e.discounted_return.ci95[1];
            ok &= apart || e.robot.contains("defaults");
            eprintln!(
                "  -> online above {}: {}",
                e.robot,
                if apart {
                    "intervals apart"
                } else {
                    "INTERVALS OVERLAP"
                }
            );
        }
    }
    eprintln!("3. POMCP with its defaults on Tiger, 1000 simulations a step, over 20 steps");
    let tiger = std::sync::Arc::new(tandem_testkit::tiger());
    let e = pomcp_on_tiger(&tiger, 1000, episodes.max(10_000), 20);
    report_line(&e);
    let optimum = tandem_testkit::tiger_optimum(20);
    eprintln!(
        "  -> optimum over 20 steps {optimum:.3}; POMCP / optimum = {:.4}",
        e.discounted_return.mean / optimum
    );
    eprintln!("compared in {:.0} s", started.elapsed().as_secs_f64());
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn lint() -> ExitCode {
    let steps: [&[&str]; 2] = [
        &["fmt", "--all", "--", "--check"],
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
    ];
    for step in steps {
        eprintln!("xtask: cargo {}", step.join(" "));
        let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .args(step)
            .status();
        match status {
            Ok(s) if s.success() => {}
            Ok(_) => return ExitCode::FAILURE,
            Err(e) => {
                eprintln!("error: cannot run cargo: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}

/// The fuzz targets of `fuzz/`.
const FUZZ_TARGETS: [&str; 6] = [
    "pomdp_parser",
    "scenario_loader",
    "policy_decoder",
    "pomdpx_parser",
    "policy_reader",
    "traces_reader",
];

/// `fuzz [--seconds N] [TARGET ...]`: every target when none is named.
fn fuzz_command(args: &[&str]) -> ExitCode {
    let (seconds, targets) = match args {
        ["--seconds", n, targets @ ..] => match n.parse() {
            Ok(n) if n > 0 => (n, targets),
            _ => {
                eprintln!("error: --seconds needs a positive whole number, not `{n}`");
                return ExitCode::from(2);
            }
        },
        targets => (60, targets),
    };
    if let Some(unknown) = targets.iter().find(|t| !FUZZ_TARGETS.contains(t)) {
        eprintln!(
            "error: no fuzz target `{unknown}`; the targets are {}",
            FUZZ_TARGETS.join(", ")
        );
        return ExitCode::from(2);
    }
    let targets: Vec<&str> = if targets.is_empty() {
        FUZZ_TARGETS.to_vec()
    } else {
        targets.to_vec()
    };
    fuzz(seconds, &targets)
}

fn fuzz(seconds: u64, targets: &[&str]) -> ExitCode {
    let fuzz_dir = root().join("fuzz");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let installed = Command::new(&cargo)
        .args(["fuzz", "--version"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !installed {
        eprintln!("error: cargo-fuzz is not installed; install it with `cargo install cargo-fuzz`");
        return ExitCode::FAILURE;
    }
    let mut total = 0u64;
    let mut failed = Vec::new();
    for &target in targets {
        let corpus = fuzz_dir.join("corpus").join(target);
        let seeds = fuzz_dir.join("seeds").join(target);
        if let Err(e) = std::fs::create_dir_all(&corpus) {
            eprintln!("error: cannot create {}: {e}", corpus.display());
            return ExitCode::FAILURE;
        }
        if let Ok(entries) = std::fs::read_dir(&seeds) {
            for entry in entries.flatten() {
                let _ = std::fs::copy(entry.path(), corpus.join(entry.file_name()));
            }
        }
        eprintln!("xtask: fuzzing {target} for {seconds} s");
        let out = Command::new(&cargo)
            .current_dir(&fuzz_dir)
            .args(["fuzz", "run", "-s", "none", "-O", target])
            .arg(&corpus)
            .args([
                "--",
                &format!("-max_total_time={seconds}"),
                "-print_final_stats=1",
                "-rss_limit_mb=2048",
            ])
            .output();
        let out = match out {
            Ok(o) => o,
            Err(e) => {
                eprintln!("error: cannot run cargo fuzz: {e}");
                return ExitCode::FAILURE;
            }
        };
        let log = String::from_utf8_lossy(&out.stderr);
        let execs: u64 = log
            .lines()
            .find_map(|l| l.strip_prefix("stat::number_of_executed_units:"))
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or(0);
        total += execs;
        if out.status.success() {
            eprintln!("xtask: {target}: {execs} executions, no crash");
        } else if log.contains("failed to build fuzz script") {
            eprintln!("xtask: {target}: the fuzz target does not build:");
            for line in log.lines().filter(|l| l.contains("error")).take(10) {
                eprintln!("  {line}");
            }
            failed.push(target);
        } else {
            let tail: Vec<&str> = log.lines().rev().take(30).collect();
            eprintln!(
                "xtask: {target} FAILED after {execs} executions (artifacts in fuzz/artifacts/{target}):"
            );
            for line in tail.iter().rev() {
                eprintln!("  {line}");
            }
            failed.push(target);
        }
    }
    eprintln!("xtask: {total} executions in all");
    if failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        eprintln!("xtask: crashes in {}", failed.join(", "));
        ExitCode::FAILURE
    }
}
