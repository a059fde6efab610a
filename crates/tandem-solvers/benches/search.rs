//! The heuristic search at the scale of the shared benchmark files and of the domain: the
//! time to a gap of 10%, 5%, 2% and 1% of the lower bound, the time to start trials, and
//! Hallway's gap.
//!
//! Run with `cargo bench -p tandem-solvers --bench search` (the shared files must be beside
//! the clone, or `TANDEM_SHARED_POMDP` must point at them; cases whose file is absent are
//! skipped with a note); a filter such as `-- gap/grid-10` runs one case. Groups:
//!
//! - `gap`: the wall time until the gap at b0 is at most 10%, 5%, 2% and 1% of the lower
//!   bound, set-up included, on every shared file with a discount below 1 but Hallway, on
//!   `paper` (also with its model build counted, as `tandem solve paper` spends it), and
//!   with `TANDEM_SEARCH_BENCH=long` on `grid-8` and `grid-10`. A fraction not reached
//!   within the 60 s limit counts as 60 s;
//! - `grid-10/start` (long): the time until the first trial may begin (the starting
//!   bounds) on `grid-10`;
//! - `Hallway.pomdp-{sawtooth,lp}/gap-0.1` (long): the time until Hallway's gap at b0 is at
//!   most 0.10 with each upper bound, and (printed) the gap after 60 s.
//!
//! The default run takes a few minutes; the long one (every case above, each model run
//! eleven times for up to 60 s) about an hour on this 2-core machine.
//!
//! Each sample is one run of the search (to a gap of 1%, or for Hallway the whole 60 s),
//! whose observer notes when each fraction was first reached: the search is deterministic,
//! so a run stopped at 10% would have followed the same trials up to there. The runs are
//! shared by the fractions of one model, so that a model costs eleven runs (one to warm up,
//! ten samples), not eleven per fraction.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use tandem_model::{DomainModel, Scenario};
use tandem_pomdp::{Momdp, parse_pomdp};
use tandem_solvers::{
    Budget, Convergence, SarsopStyleSearch, SearchConfig, Target, UpperBound, run,
};

/// Every run stops after this long.
const LIMIT: Duration = Duration::from_secs(60);

/// The fractions of the lower bound whose times are measured.
const FRACTIONS: [f64; 4] = [0.10, 0.05, 0.02, 0.01];

/// Hallway's absolute gap target.
const HALLWAY_GAP: f64 = 0.10;

/// What one run measured.
#[derive(Clone, Copy, Debug)]
struct Measured {
    /// Until the search could start its first trial.
    setup: Duration,
    /// When each of [`FRACTIONS`] was first reached.
    fractions: [Option<Duration>; 4],
    /// When the absolute gap was first at most [`HALLWAY_GAP`].
    absolute: Option<Duration>,
    /// The bounds at b0 at the end.
    bounds: (f64, f64),
    trials: u64,
    /// The whole run.
    elapsed: Duration,
}

/// How a case gets its model: parsed once, or built in every run (its time counted).
#[derive(Clone)]
enum Source {
    Ready(Arc<Momdp>),
    Build(&'static str),
}

fn shared(file: &str) -> Option<Arc<Momdp>> {
    let path: PathBuf = tandem_testkit::shared_pomdp(file)?;
    let text = std::fs::read_to_string(path).expect("a readable shared file");
    Some(Arc::new(parse_pomdp(&text).expect("a valid shared file")))
}

fn domain(name: &str) -> Momdp {
    DomainModel::new(Scenario::embedded(name).expect("embedded"))
        .expect("a valid scenario")
        .momdp()
}

/// One run of the search: to a relative gap of 1%, or (`whole`) for the whole limit.
fn measure(source: &Source, config: &SearchConfig, whole: bool) -> Measured {
    let started = Instant::now();
    let built;
    let model: &Momdp = match source {
        Source::Ready(m) => m,
        Source::Build(name) => {
            built = domain(name);
            &built
        }
    };
    let budget = Budget::unlimited().with_deadline(started + LIMIT);
    let search = SarsopStyleSearch::new(model, config.clone(), &budget).expect("discounted");
    let setup = started.elapsed();
    let convergence = Convergence {
        target: if whole {
            Target::Gap(0.0)
        } else {
            Target::RelativeGap(FRACTIONS[3])
        },
        max_iterations: None,
    };
    let mut fractions = [None; 4];
    let mut absolute = None;
    let solved = run(search, &convergence, &budget, started, |p| {
        let (Some(lo), Some(up)) = (p.lower_b0, p.upper_b0) else {
            return;
        };
        for (at, f) in fractions.iter_mut().zip(FRACTIONS) {
            if at.is_none() && up - lo <= f * lo.abs() {
                *at = Some(started.elapsed());
            }
        }
        if absolute.is_none() && up - lo <= HALLWAY_GAP {
            absolute = Some(started.elapsed());
        }
    });
    let r = &solved.report;
    Measured {
        setup,
        fractions,
        absolute,
        bounds: (
            r.lower_b0.unwrap_or(f64::NAN),
            r.upper_b0.unwrap_or(f64::NAN),
        ),
        trials: r.iterations,
        elapsed: started.elapsed(),
    }
}

/// The runs of each case, made as the samples ask for them and shared by every measure of
/// the case.
#[derive(Default)]
struct Runs {
    made: RefCell<HashMap<String, Vec<Measured>>>,
}

impl Runs {
    /// A new run of `case`, kept for the measures that follow.
    fn fresh(&self, case: &str, make: impl Fn() -> Measured) -> Measured {
        let m = make();
        let mut made = self.made.borrow_mut();
        let runs = made.entry(case.to_string()).or_default();
        // Said for the first run and for long ones, whose end bounds are worth reading.
        if runs.is_empty() || m.elapsed > Duration::from_secs(1) {
            eprintln!(
                "{case} run {}: set-up {:.3} s, {:.3} s in all, {} trials, bounds [{:.6}, {:.6}], \
                 gap {:.6}",
                runs.len(),
                m.setup.as_secs_f64(),
                m.elapsed.as_secs_f64(),
                m.trials,
                m.bounds.0,
                m.bounds.1,
                m.bounds.1 - m.bounds.0
            );
        }
        runs.push(m);
        m
    }

    /// The `k`-th run of `case` (made now if there are not that many yet).
    fn get(&self, case: &str, k: usize, make: impl Fn() -> Measured) -> Measured {
        loop {
            if let Some(m) = self.made.borrow().get(case).and_then(|runs| runs.get(k)) {
                return *m;
            }
            self.fresh(case, &make);
        }
    }
}

/// Whether the long cases run (`TANDEM_SEARCH_BENCH=long`).
fn long() -> bool {
    std::env::var("TANDEM_SEARCH_BENCH").is_ok_and(|v| v == "long")
}

/// The cases of the `gap` group: every shared file with a discount below 1, then the domain,
/// each with its upper bound; Hallway (with both) and the large grids only when [`long`].
fn cases() -> Vec<(String, Source, UpperBound)> {
    let long = long();
    let mut out: Vec<(String, Source, UpperBound)> = Vec::new();
    for r in tandem_testkit::REFERENCES
        .iter()
        .filter(|r| r.discount < 1.0)
    {
        let hallway = r.file == "Hallway.pomdp";
        if hallway && !long {
            continue;
        }
        let Some(m) = shared(r.file) else { continue };
        if hallway {
            for upper in [UpperBound::Sawtooth, UpperBound::Lp] {
                let name = format!("{}-{upper}", r.file);
                out.push((name, Source::Ready(Arc::clone(&m)), upper));
            }
        } else {
            out.push((r.file.to_string(), Source::Ready(m), UpperBound::default()));
        }
    }
    let paper = Source::Ready(Arc::new(domain("paper")));
    out.push(("paper".into(), paper, UpperBound::default()));
    out.push((
        "paper+build".into(),
        Source::Build("paper"),
        UpperBound::default(),
    ));
    if long {
        for name in ["grid-8", "grid-10"] {
            let m = Source::Ready(Arc::new(domain(name)));
            out.push((name.into(), m, UpperBound::default()));
        }
    }
    out
}

/// A benchmark whose samples are `pick` of the runs of `case`, one run a sample.
///
/// Criterion sizes its samples from the wall time of its warm-up calls, so the first call
/// makes a new run, and so does every call for a case whose runs take less than a second
/// (they cost nothing to repeat, and a warm-up of replays would look instantaneous). The
/// samples of a longer case read the runs in order, making those that do not exist yet.
fn replay(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: String,
    runs: &Runs,
    case: &str,
    make: &dyn Fn() -> Measured,
    pick: impl Fn(&Measured) -> Duration,
) {
    let mut long: Option<bool> = None;
    let mut next = 0;
    group.bench_function(id, |b| {
        b.iter_custom(|iters| {
            if long != Some(true) {
                return (0..iters)
                    .map(|_| {
                        let m = runs.fresh(case, make);
                        long.get_or_insert(m.elapsed >= Duration::from_secs(1));
                        pick(&m)
                    })
                    .sum();
            }
            (0..iters)
                .map(|_| {
                    next += 1;
                    pick(&runs.get(case, next - 1, make))
                })
                .sum()
        })
    });
}

fn configure(group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>) {
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1));
}

fn gap(c: &mut Criterion) {
    let runs = Runs::default();
    let mut group = c.benchmark_group("gap");
    configure(&mut group);
    for (name, source, upper) in cases() {
        let whole = name.starts_with("Hallway.pomdp");
        let config = SearchConfig {
            upper,
            ..SearchConfig::default()
        };
        let make = || measure(&source, &config, whole);
        for (i, f) in FRACTIONS.iter().enumerate() {
            replay(
                &mut group,
                format!("{name}/{:.0}%", f * 100.0),
                &runs,
                &name,
                &make,
                |m| m.fractions[i].unwrap_or(LIMIT),
            );
        }
        if name == "grid-10" {
            replay(
                &mut group,
                "grid-10/start".into(),
                &runs,
                &name,
                &make,
                |m| m.setup,
            );
        }
        if whole {
            replay(
                &mut group,
                format!("{name}/gap-{HALLWAY_GAP}"),
                &runs,
                &name,
                &make,
                |m| m.absolute.unwrap_or(LIMIT),
            );
        }
    }
    group.finish();
}

criterion_group!(benches, gap);
criterion_main!(benches);
