//! `cargo xtask bench-search`: the heuristic search (`--solver sarsop`) on every shared file
//! and on the domain, as one table compared with a committed baseline.
//!
//! For each model (every file of the shared directory whose discount is below 1, then
//! `paper`, `grid-8`, `grid-10` and `paper` with three human types), one run of the search
//! with its default settings for at most [`LIMIT`], from the call of `SarsopStyleSearch::new`
//! (starting bounds included; the model is parsed or built beforehand and not counted),
//! until the gap at b0 is at most [`CLOSED`] of the lower bound. Each row holds the set-up
//! time, the time until the gap is at most 10%, 5% and 1% of the lower bound, the bounds at
//! b0 after each of [`CHECKPOINTS`] seconds (the last bounds reported before that time; a run
//! that closed sooner holds its final bounds) and the trials run.
//!
//! The table goes to `target/bench-search.json` and is compared with
//! `fixtures/search-baseline.json`: a model is reported worse when it reaches a fraction more
//! than [`TIME_NOISE`] times later (and [`TIME_FLOOR`] seconds) than the baseline, or not at
//! all where the baseline did, or when its gap after a checkpoint is more than
//! [`GAP_NOISE`] wider than the baseline's (relative to the value scale at b0). The noise was
//! measured by running the table twice on the same commit (see `docs/benchmarks.md`). The
//! task exits with 1 when a model got worse. `--update` writes the table as the new
//! baseline instead (on purpose only: after a change whose figures are reviewed);
//! `--only NAME,...` runs the models named (the comparison covers those only).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use tandem_model::{DomainModel, Scenario};
use tandem_pomdp::{Momdp, parse_pomdp};
use tandem_solvers::{Budget, Convergence, SarsopStyleSearch, SearchConfig, Target, run};

/// The longest run.
pub const LIMIT: Duration = Duration::from_secs(60);

/// A run stops once the gap at b0 is at most this fraction of the lower bound.
pub const CLOSED: f64 = 1e-4;

/// The fractions of the lower bound whose times are measured.
pub const FRACTIONS: [f64; 3] = [0.10, 0.05, 0.01];

/// The times, in seconds, after which the bounds are recorded.
pub const CHECKPOINTS: [f64; 4] = [1.0, 5.0, 10.0, 60.0];

/// A time to a fraction is worse when it exceeds the baseline's by this factor and by
/// [`TIME_FLOOR`]. Measured: two runs of the table on one commit (a75d4c7) on this 2-core
/// machine with nothing else running differed by up to 1.65 times on the times above a
/// second (`grid-8` to 1%: 2.85 s and 4.71 s, its set-up 2.5 s and 4.2 s; `paper` 0.47 and
/// 0.65 s; the others within 1.05 times), and far more, relatively, on times of
/// milliseconds.
pub const TIME_NOISE: f64 = 1.75;

/// See [`TIME_NOISE`]: times within this many seconds of the baseline's are never worse.
pub const TIME_FLOOR: f64 = 0.25;

/// A gap after a checkpoint is worse when it exceeds the baseline's by more than this
/// fraction of the value scale at b0 (the larger of |lower| and |upper|). The same two runs
/// differed by up to 0.5% of it (RockSample[7,8] after 1 s, `grid-8` after 5 s); a loaded
/// machine runs fewer trials in the same time, so the margin is four times that.
pub const GAP_NOISE: f64 = 0.02;

/// The bounds at b0 after a checkpoint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Seconds since the search's set-up began.
    pub seconds: f64,
    /// The lower bound at b0.
    pub lower: f64,
    /// The upper bound at b0.
    pub upper: f64,
}

/// One model's row.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The file name or the domain scenario's name.
    pub model: String,
    /// The model's states.
    pub states: usize,
    /// Seconds until the first trial could start.
    pub setup_seconds: f64,
    /// Seconds until the gap at b0 was at most each of [`FRACTIONS`] of the lower bound, or
    /// `None` if it never was within the limit.
    pub to_fraction: Vec<Option<f64>>,
    /// The bounds after each of [`CHECKPOINTS`].
    pub checkpoints: Vec<Checkpoint>,
    /// Trials run.
    pub trials: u64,
    /// The whole run, in seconds.
    pub seconds: f64,
}

/// The table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// The longest run, in seconds.
    pub limit_seconds: f64,
    /// The rows, in the order the models ran.
    pub rows: Vec<Row>,
}

/// A model of the table, parsed or built.
struct Case {
    name: String,
    model: Momdp,
}

/// The shared files (discount below 1) and the domain's models, or those of `only`.
fn cases(only: Option<&[String]>, log: &mut dyn FnMut(&str)) -> Result<Vec<Case>, String> {
    let wanted = |name: &str| only.is_none_or(|o| o.iter().any(|n| n == name));
    let mut out = Vec::new();
    let dir = tandem_testkit::shared_pomdp_dir()
        .ok_or("the shared benchmark files are absent (set TANDEM_SHARED_POMDP)")?;
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("pomdp"))
        })
        .collect();
    files.sort();
    for path in files {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !wanted(&name) {
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let model = parse_pomdp(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        if model.discount() >= 1.0 {
            log(&format!("{name}: skipped (discount {})", model.discount()));
            continue;
        }
        out.push(Case { name, model });
    }
    let mut typed = Scenario::embedded("paper").map_err(|e| e.to_string())?;
    typed.human_types = xtask::fig4::paper_types();
    let domain = [
        ("paper", Scenario::embedded("paper")),
        ("grid-8", Scenario::embedded("grid-8")),
        ("grid-10", Scenario::embedded("grid-10")),
        ("paper-typed", Ok(typed)),
    ];
    for (name, scenario) in domain {
        if !wanted(name) {
            continue;
        }
        let scenario = scenario.map_err(|e| e.to_string())?;
        let model = DomainModel::new(scenario)
            .map_err(|e| format!("{name}: {e}"))?
            .momdp();
        out.push(Case {
            name: name.to_string(),
            model,
        });
    }
    Ok(out)
}

/// One run of the search on `model`.
fn measure(name: &str, model: &Momdp) -> Row {
    let started = Instant::now();
    let budget = Budget::unlimited().with_deadline(started + LIMIT);
    let search = SarsopStyleSearch::new(model, SearchConfig::default(), &budget)
        .expect("the table's models are discounted");
    let setup_seconds = started.elapsed().as_secs_f64();
    let convergence = Convergence {
        target: Target::RelativeGap(CLOSED),
        max_iterations: None,
    };
    let mut to_fraction = vec![None; FRACTIONS.len()];
    let mut checkpoints: Vec<Checkpoint> = Vec::new();
    let mut last: Option<(f64, f64)> = None;
    let solved = run(search, &convergence, &budget, started, |p| {
        let (Some(lo), Some(up)) = (p.lower_b0, p.upper_b0) else {
            return;
        };
        let t = p.elapsed.as_secs_f64();
        while let Some(&seconds) = CHECKPOINTS.get(checkpoints.len()) {
            if t < seconds {
                break;
            }
            // The bounds reported last before the checkpoint (the first ones if none were).
            let (lower, upper) = last.unwrap_or((lo, up));
            checkpoints.push(Checkpoint {
                seconds,
                lower,
                upper,
            });
        }
        for (at, f) in to_fraction.iter_mut().zip(FRACTIONS) {
            if at.is_none() && up - lo <= f * lo.abs() {
                *at = Some(t);
            }
        }
        last = Some((lo, up));
    });
    let r = &solved.report;
    let end = (
        r.lower_b0.unwrap_or(f64::NAN),
        r.upper_b0.unwrap_or(f64::NAN),
    );
    for &seconds in &CHECKPOINTS[checkpoints.len()..] {
        checkpoints.push(Checkpoint {
            seconds,
            lower: end.0,
            upper: end.1,
        });
    }
    Row {
        model: name.to_string(),
        states: model.num_states(),
        setup_seconds,
        to_fraction,
        checkpoints,
        trials: r.iterations,
        seconds: started.elapsed().as_secs_f64(),
    }
}

/// Why `now` is worse than `base`, one reason a line (none if it is not).
pub fn worse(now: &Row, base: &Row) -> Vec<String> {
    let mut out = Vec::new();
    for (k, f) in FRACTIONS.iter().enumerate() {
        let (n, b) = (
            now.to_fraction.get(k).copied().flatten(),
            base.to_fraction.get(k).copied().flatten(),
        );
        match (n, b) {
            (None, Some(b)) => out.push(format!(
                "{:.0}%: not reached (baseline {b:.3} s)",
                f * 100.0
            )),
            (Some(n), Some(b)) if n > b * TIME_NOISE && n > b + TIME_FLOOR => {
                out.push(format!("{:.0}%: {n:.3} s (baseline {b:.3} s)", f * 100.0))
            }
            _ => {}
        }
    }
    for (n, b) in now.checkpoints.iter().zip(&base.checkpoints) {
        let scale = b.lower.abs().max(b.upper.abs()).max(1e-9);
        let (gn, gb) = (n.upper - n.lower, b.upper - b.lower);
        if gn - gb > GAP_NOISE * scale {
            out.push(format!(
                "after {} s: [{:.4}, {:.4}], gap {gn:.4} (baseline [{:.4}, {:.4}], gap {gb:.4})",
                n.seconds, n.lower, n.upper, b.lower, b.upper
            ));
        }
    }
    out
}

fn seconds(t: Option<f64>) -> String {
    t.map_or("—".into(), |t| format!("{t:.3}"))
}

/// The table as text, one line a model.
pub fn render(table: &Table) -> String {
    let mut s = format!(
        "{:<22} {:>6} {:>8} {:>8} {:>8} {:>8}",
        "model", "states", "set-up", "10%", "5%", "1%"
    );
    for c in CHECKPOINTS {
        s += &format!(" {:>22}", format!("after {c} s"));
    }
    s += &format!(" {:>8}\n", "trials");
    for r in &table.rows {
        s += &format!(
            "{:<22} {:>6} {:>8.3} {:>8} {:>8} {:>8}",
            r.model,
            r.states,
            r.setup_seconds,
            seconds(r.to_fraction[0]),
            seconds(r.to_fraction[1]),
            seconds(r.to_fraction[2])
        );
        for c in &r.checkpoints {
            s += &format!(" {:>22}", format!("[{:.4}, {:.4}]", c.lower, c.upper));
        }
        s += &format!(" {:>8}\n", r.trials);
    }
    s
}

/// The task's flags.
struct Flags {
    update: bool,
    only: Option<Vec<String>>,
}

fn flags(args: &[&str]) -> Result<Flags, String> {
    let mut f = Flags {
        update: false,
        only: None,
    };
    let mut it = args.iter();
    while let Some(&flag) = it.next() {
        match flag {
            "--update" => f.update = true,
            "--only" => {
                let v = it.next().ok_or("--only needs a list of model names")?;
                f.only = Some(v.split(',').map(str::to_string).collect());
            }
            other => return Err(format!("unknown flag `{other}`")),
        }
    }
    Ok(f)
}

/// Writes `text` to `path` through a temporary file and a rename.
fn write(path: &Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// `cargo xtask bench-search [--update] [--only NAME,...]`, from the workspace at `root`.
pub fn bench_search(root: &Path, args: &[&str]) -> ExitCode {
    let flags = match flags(args) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}\n\nusage: cargo xtask bench-search [--update] [--only NAME,...]");
            return ExitCode::from(2);
        }
    };
    let baseline_path = root.join("fixtures/search-baseline.json");
    let baseline: Option<Table> = std::fs::read_to_string(&baseline_path)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let cases = match cases(flags.only.as_deref(), &mut |m| eprintln!("{m}")) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut table = Table {
        limit_seconds: LIMIT.as_secs_f64(),
        rows: Vec::new(),
    };
    for case in &cases {
        let row = measure(&case.name, &case.model);
        eprintln!(
            "{}: {} trials in {:.1} s, bounds [{:.5}, {:.5}]",
            row.model,
            row.trials,
            row.seconds,
            row.checkpoints.last().map_or(f64::NAN, |c| c.lower),
            row.checkpoints.last().map_or(f64::NAN, |c| c.upper)
        );
        table.rows.push(row);
    }
    print!("{}", render(&table));
    let text = serde_json::to_string_pretty(&table).expect("a table serialises") + "\n";
    let out = root.join("target/bench-search.json");
    if let Err(e) = std::fs::create_dir_all(root.join("target"))
        .map_err(|e| e.to_string())
        .and_then(|()| write(&out, &text))
    {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    if flags.update {
        // A partial run replaces only its own rows.
        let mut merged = baseline.unwrap_or(Table {
            limit_seconds: LIMIT.as_secs_f64(),
            rows: Vec::new(),
        });
        for row in &table.rows {
            match merged.rows.iter_mut().find(|r| r.model == row.model) {
                Some(r) => *r = row.clone(),
                None => merged.rows.push(row.clone()),
            }
        }
        let text = serde_json::to_string_pretty(&merged).expect("a table serialises") + "\n";
        if let Err(e) = write(&baseline_path, &text) {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
        eprintln!("wrote fixtures/search-baseline.json");
        return ExitCode::SUCCESS;
    }
    let Some(baseline) = baseline else {
        eprintln!(
            "no baseline at {} (run with --update to write one)",
            baseline_path.display()
        );
        return ExitCode::FAILURE;
    };
    let mut any = false;
    for row in &table.rows {
        let Some(base) = baseline.rows.iter().find(|r| r.model == row.model) else {
            println!("{}: not in the baseline", row.model);
            continue;
        };
        let reasons = worse(row, base);
        if !reasons.is_empty() {
            any = true;
            println!("WORSE {}: {}", row.model, reasons.join("; "));
        }
    }
    if any {
        ExitCode::FAILURE
    } else {
        println!("no model worse than the baseline by more than the noise");
        ExitCode::SUCCESS
    }
}
