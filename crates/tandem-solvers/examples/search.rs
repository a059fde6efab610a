//! Runs the heuristic search on a `.pomdp` file and prints its bounds at b0 over time, with the
//! times at which the gap first fell below 10%, 5% and 1% of the lower bound.
//!
//! `cargo run --release -p tandem-solvers --example search -- MODEL [SECONDS] [TARGET_GAP]
//! [UPPER]`, where MODEL is a `.pomdp` file or an embedded scenario (`paper`, `grid-N`) and
//! UPPER the upper bound's interpolation (`sawtooth`, the default, or `lp`).

use std::time::Duration;

use tandem_pomdp::parse_pomdp;
use tandem_solvers::{
    Budget, Convergence, SarsopStyleSearch, SearchConfig, Solver, Step, Target, UpperBound, run,
};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.first() else {
        eprintln!("usage: search MODEL [SECONDS] [TARGET_GAP] [sawtooth|lp]");
        std::process::exit(2);
    };
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let target: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e-3);
    let upper: UpperBound = match args.get(3).map(|s| s.parse()) {
        None => UpperBound::Sawtooth,
        Some(Ok(upper)) => upper,
        Some(Err(e)) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let model = match tandem_model::Scenario::embedded(file) {
        Ok(scenario) => tandem_model::DomainModel::new(scenario)
            .expect("embedded scenarios are valid")
            .momdp(),
        Err(_) => {
            let text = std::fs::read_to_string(file).expect("a readable file");
            parse_pomdp(&text).expect("a valid .pomdp file")
        }
    };
    let convergence = Convergence {
        target: Target::Gap(target),
        max_iterations: None,
    };
    let budget = Budget::unlimited().with_time_limit(Duration::from_secs_f64(seconds));
    let mut marks: [(f64, Option<(f64, u64)>); 3] = [(0.10, None), (0.05, None), (0.01, None)];
    let mut next_print = 0.0;
    let started = std::time::Instant::now();
    let config = SearchConfig {
        upper,
        ..SearchConfig::default()
    };
    let search = SarsopStyleSearch::new(&model, config, &budget).expect("a discounted model");
    let (lo, up) = search.bounds();
    let st = search.stats().start;
    println!(
        "set-up {:.3} s: bounds at b0 [{lo:.6}, {up:.6}] after {} sweeps of the MDP, {} of FIB, {} \
         blind, {} of the observed-part policies",
        started.elapsed().as_secs_f64(),
        st.mdp,
        st.fib,
        st.blind,
        st.policy
    );
    let stats = std::cell::Cell::new(search.stats());
    let solved = run(
        Probe {
            search: Some(search),
            stats: &stats,
            steps: 0,
        },
        &convergence,
        &budget,
        started,
        |p| {
            let (lo, up) = (
                p.lower_b0.unwrap_or(f64::NAN),
                p.upper_b0.unwrap_or(f64::NAN),
            );
            let t = p.elapsed.as_secs_f64();
            for (fraction, at) in &mut marks {
                if at.is_none() && up - lo <= *fraction * lo.abs() {
                    *at = Some((t, p.iteration));
                }
            }
            if t >= next_print {
                let st = stats.get();
                println!(
                    "{t:8.3} s  trial {:7}  lower {lo:.6}  upper {up:.6}  gap {:.6}  nodes {} expanded {} vectors {} points {}",
                    p.iteration,
                    up - lo,
                    st.nodes,
                    st.expanded,
                    st.vectors,
                    st.points
                );
                next_print = t + seconds / 20.0;
            }
        },
    );
    let r = &solved.report;
    println!(
        "{}: {} after {} trials in {:.3} s: lower {:.6}, upper {:.6}",
        file,
        r.termination,
        r.iterations,
        r.elapsed_seconds,
        r.lower_b0.unwrap_or(f64::NAN),
        r.upper_b0.unwrap_or(f64::NAN)
    );
    for (fraction, at) in marks {
        match at {
            Some((t, trial)) => println!(
                "gap ≤ {:>3.0}% of the lower bound after {t:.3} s (trial {trial})",
                fraction * 100.0
            ),
            None => println!(
                "gap ≤ {:>3.0}% of the lower bound: not reached",
                fraction * 100.0
            ),
        }
    }
}

/// The search, publishing its counters every few trials (counting vectors and points scans
/// every observed part, which on a large model costs as much as a trial).
struct Probe<'a, 'm> {
    search: Option<SarsopStyleSearch<'m>>,
    stats: &'a std::cell::Cell<tandem_solvers::SearchStats>,
    steps: u64,
}

impl Solver for Probe<'_, '_> {
    type Output = tandem_pomdp::AlphaVectorPolicy;
    fn name(&self) -> &'static str {
        "sarsop"
    }
    fn step(&mut self, budget: &Budget) -> Step {
        let search = self.search.as_mut().expect("running");
        let step = search.step(budget);
        self.steps += 1;
        if self.steps.is_multiple_of(64) {
            self.stats.set(search.stats());
        }
        step
    }
    fn finish(mut self) -> tandem_solvers::Solution<Self::Output> {
        self.search.take().expect("running").finish()
    }
    fn bounds_b0(&self) -> Option<(f64, f64)> {
        self.search.as_ref().expect("running").bounds_b0()
    }
}
