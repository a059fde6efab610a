//! Figure 5, beyond the paper: what planning buys as the workspace fills up. On a 10×10
//! grid with 3 to 16 objects (`grid-10-kK`), the online planner (`online`, on the domain's
//! generative model: nothing is enumerated), the greedy robot and, where its model can be
//! enumerated, QMDP, each against the model human and a closest-first human: discounted
//! return and conflicts with 95% intervals, and the decision time per step.
//!
//! The planner runs at a fixed number of simulations per decision, never a time budget, so
//! the data are the same on any machine; decision times are measured apart and go to
//! `fixtures/fig5-timings.json`, which no test compares.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use plotters::prelude::*;
use rand::Rng;
use serde::Serialize;
use tandem_humans::HumanKind;
use tandem_model::{DomainModel, DomainPlanner, Generative, GreedyRobot, Scenario, ScenarioStats};
use tandem_pomdp::{Belief, OnlineModel, Policy};
use tandem_sim::{BatchConfig, DomainWorld, GenerativeWorld, Summary, run_batch};
use tandem_solvers::{Budget, OnlineConfig, OnlinePolicy, Problem, Target, solve};

/// A human of Figure 5 and the episodes per point against it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig5Human {
    /// The human, by name.
    pub name: String,
    /// Episodes per (objects, robot).
    pub episodes: u64,
}

/// What Figure 5 covers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig5Config {
    /// The grid side N.
    pub grid: u16,
    /// The object counts K (each `grid-N-kK`).
    pub objects: Vec<usize>,
    /// The humans, with the episodes run against each.
    pub humans: Vec<Fig5Human>,
    /// The batch seed (the same for every robot: common random numbers).
    pub seed: u64,
    /// The online planner's simulations per decision.
    pub simulations: u32,
    /// QMDP runs where the enumerated model's size bound is at most this many bytes.
    pub qmdp_max_bytes: u64,
}

impl Fig5Config {
    /// The figure as `cargo xtask reproduce` makes it: 3, 4, 6, 8, 12 and 16 objects on a
    /// 10×10 grid; 200 episodes per point against the model human (its intervals are a few
    /// percent of the returns) and 20 against the closest-first human, whose episodes are
    /// all alike (it and every robot here are deterministic); 100 simulations per decision;
    /// QMDP up to 2 GB (3 and 4 objects; 6 would need 15 GB).
    pub fn full() -> Self {
        Fig5Config {
            grid: 10,
            objects: vec![3, 4, 6, 8, 12, 16],
            humans: vec![
                Fig5Human {
                    name: "model".into(),
                    episodes: 200,
                },
                Fig5Human {
                    name: "closest-first".into(),
                    episodes: 20,
                },
            ],
            seed: 2025,
            simulations: 100,
            qmdp_max_bytes: 2_000_000_000,
        }
    }
}

/// The robots of the figure, in the order of its legend.
pub const FIG5_ROBOTS: [&str; 3] = ["online", "greedy", "qmdp"];

/// One (objects, robot, human) point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig5Result {
    /// The object count K.
    pub objects: usize,
    /// The scenario, `grid-N-kK`.
    pub scenario: String,
    /// The robot: `online`, `greedy` or `qmdp`.
    pub robot: String,
    /// The human.
    pub human: String,
    /// Mean, standard deviation and 95% interval of every metric.
    pub metrics: Summary,
}

/// A scenario QMDP could not run on: its model would exceed the figure's limit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig5NotEnumerated {
    /// The object count K.
    pub objects: usize,
    /// The upper bound on its enumerated model's bytes.
    pub momdp_bytes_bound: u64,
}

/// Figure 5's data (`fixtures/fig5.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig5 {
    /// What was computed.
    pub config: Fig5Config,
    /// One result per (objects, robot, human): objects increasing, then robots in the order
    /// of [`FIG5_ROBOTS`], then humans.
    pub results: Vec<Fig5Result>,
    /// Where QMDP did not run.
    pub not_enumerated: Vec<Fig5NotEnumerated>,
}

/// One robot's decision time on one scenario against one human.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig5Timing {
    /// The object count K.
    pub objects: usize,
    /// The robot.
    pub robot: String,
    /// The human.
    pub human: String,
    /// The mean wall time of a decision, in seconds (one thread's: decisions run on every
    /// core at once, each on one).
    pub seconds_per_step: f64,
    /// The decisions timed.
    pub steps: u64,
    /// Solving before the episodes (QMDP: building and solving the model), in seconds.
    pub setup_seconds: f64,
}

/// Figure 5's timings (`fixtures/fig5-timings.json`, never compared by tests).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig5Timings {
    /// One row per (objects, robot, human).
    pub rows: Vec<Fig5Timing>,
}

/// A policy that adds up the time of its decisions.
struct Timed<'p> {
    inner: &'p dyn Policy,
    nanos: AtomicU64,
    calls: AtomicU64,
}

impl<'p> Timed<'p> {
    fn new(inner: &'p dyn Policy) -> Self {
        Timed {
            inner,
            nanos: AtomicU64::new(0),
            calls: AtomicU64::new(0),
        }
    }

    fn per_call(&self) -> (f64, u64) {
        let calls = self.calls.load(Ordering::Relaxed);
        let nanos = self.nanos.load(Ordering::Relaxed);
        (nanos as f64 * 1e-9 / calls.max(1) as f64, calls)
    }
}

impl Policy for Timed<'_> {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        let started = Instant::now();
        let a = self.inner.action(belief, rng);
        self.nanos
            .fetch_add(started.elapsed().as_nanos() as u64, Ordering::Relaxed);
        self.calls.fetch_add(1, Ordering::Relaxed);
        a
    }
}

/// The online planner of the figure on a generative model.
pub fn online_policy(generative: &Generative, simulations: u32) -> OnlinePolicy {
    let model: Arc<dyn OnlineModel> = Arc::new(DomainPlanner::new(generative.clone()));
    OnlinePolicy::new(model, OnlineConfig::simulations(simulations))
        .expect("the figure's settings are valid")
}

/// Computes Figure 5 for the robots named in `robots` (of [`FIG5_ROBOTS`]; `cargo xtask
/// reproduce` runs them all, the tests the cheap ones). `progress` hears about every stage.
pub fn fig5(
    config: &Fig5Config,
    robots: &[&str],
    progress: &mut dyn FnMut(&str),
) -> (Fig5, Fig5Timings) {
    let mut results = Vec::new();
    let mut timings = Vec::new();
    let mut not_enumerated = Vec::new();
    let humans: Vec<(&str, HumanKind, u64)> = config
        .humans
        .iter()
        .map(|h| {
            let kind = h.name.parse().expect("a known human");
            (h.name.as_str(), kind, h.episodes)
        })
        .collect();
    for &k in &config.objects {
        let scenario =
            Scenario::grid_with_objects(config.grid, k).expect("the figure's grids are valid");
        let name = scenario.name.clone();
        let horizon = scenario.horizon;
        let batch = |episodes| BatchConfig {
            episodes,
            seed: config.seed,
            horizon,
        };
        let generative =
            Generative::from_scenario(scenario.clone()).expect("embedded scenarios are valid");
        let stats = ScenarioStats::of(&scenario).expect("embedded scenarios are valid");
        let mut record = |robot: &str, human: &str, metrics: Summary, timed: &Timed<'_>, setup| {
            let (seconds_per_step, steps) = timed.per_call();
            results.push(Fig5Result {
                objects: k,
                scenario: name.clone(),
                robot: robot.to_string(),
                human: human.to_string(),
                metrics,
            });
            timings.push(Fig5Timing {
                objects: k,
                robot: robot.to_string(),
                human: human.to_string(),
                seconds_per_step,
                steps,
                setup_seconds: setup,
            });
        };
        let online = online_policy(&generative, config.simulations);
        let greedy = GreedyRobot::new(Arc::new(generative.clone()));
        for (robot, policy) in [("online", &online as &dyn Policy), ("greedy", &greedy)] {
            if !robots.contains(&robot) {
                continue;
            }
            for &(human, kind, episodes) in &humans {
                progress(&format!("{name}: {robot} against the {human} human"));
                let timed = Timed::new(policy);
                let r = run_batch(
                    || GenerativeWorld::new(&generative, kind.build()),
                    &timed,
                    batch(episodes),
                    &|_| {},
                    None,
                )
                .expect("the generative world tracks every belief");
                record(robot, human, r.summary, &timed, 0.0);
            }
        }
        if stats.momdp_bytes_bound > config.qmdp_max_bytes {
            not_enumerated.push(Fig5NotEnumerated {
                objects: k,
                momdp_bytes_bound: stats.momdp_bytes_bound,
            });
            continue;
        }
        if !robots.contains(&"qmdp") {
            continue;
        }
        progress(&format!("{name}: building and solving the model for QMDP"));
        let started = Instant::now();
        let domain = DomainModel::new_within(scenario, config.qmdp_max_bytes)
            .expect("the bound was checked");
        let momdp = Arc::new(domain.momdp());
        let spec = crate::figures::paper_spec("qmdp", 2, 1e-6);
        let solved = solve(
            &spec.with_target(Target::Residual(1e-6)),
            &Problem::new(Arc::clone(&momdp)),
            &Budget::unlimited(),
            |_| {},
        )
        .expect("QMDP solves the enumerated grids");
        let setup = started.elapsed().as_secs_f64();
        for &(human, kind, episodes) in &humans {
            progress(&format!("{name}: qmdp against the {human} human"));
            let timed = Timed::new(&solved.policy);
            let r = run_batch(
                || DomainWorld::new(&domain, &momdp, kind.build()),
                &timed,
                batch(episodes),
                &|_| {},
                None,
            )
            .expect("the model's own humans stay inside the model");
            record("qmdp", human, r.summary, &timed, setup);
        }
    }
    (
        Fig5 {
            config: config.clone(),
            results,
            not_enumerated,
        },
        Fig5Timings { rows: timings },
    )
}

/// One colour per robot, in the order of [`FIG5_ROBOTS`].
const COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The (objects, mean, 95% interval) points of one robot against one human for a metric.
fn points(fig: &Fig5, robot: &str, human: &str, metric: &str) -> Vec<(f64, f64, [f64; 2])> {
    fig.results
        .iter()
        .filter(|r| r.robot == robot && r.human == human)
        .map(|r| {
            let s = r
                .metrics
                .metrics()
                .into_iter()
                .find(|(n, _)| *n == metric)
                .map(|(_, s)| *s)
                .expect("a known metric");
            (r.objects as f64, s.mean, s.ci95)
        })
        .collect()
}

/// Figure 5: one row of panels per human: discounted return and conflicts per episode with
/// 95% interval whiskers, and the decision time per step (log scale), against the objects.
pub fn fig5_svg(fig: &Fig5, timings: &Fig5Timings) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1350, 820)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let title = format!(
            "Figure 5: planning as the {n}×{n} workspace fills up (online: {} simulations a \
             step; QMDP where its model fits in {:.0} GB; whiskers: 95% intervals)",
            fig.config.simulations,
            fig.config.qmdp_max_bytes as f64 / 1e9,
            n = fig.config.grid
        );
        let root = root.titled(&title, ("sans-serif", 19)).map_err(err)?;
        let rows = root.split_evenly((fig.config.humans.len(), 3));
        let k_lo = fig.config.objects.iter().copied().min().unwrap_or(1) as f64 - 0.7;
        let k_hi = fig.config.objects.iter().copied().max().unwrap_or(1) as f64 + 0.7;
        for (h, human) in fig.config.humans.iter().enumerate() {
            let human = &human.name;
            for (c, (metric, label)) in [
                ("discounted_return", "discounted return"),
                ("conflicts", "conflicts per episode"),
            ]
            .into_iter()
            .enumerate()
            {
                let panel = &rows[h * 3 + c];
                let all: Vec<_> = FIG5_ROBOTS
                    .iter()
                    .flat_map(|r| points(fig, r, human, metric))
                    .collect();
                let lo = all.iter().map(|p| p.2[0]).fold(0.0f64, f64::min);
                let hi = all.iter().map(|p| p.2[1]).fold(1.0f64, f64::max);
                let pad = 0.08 * (hi - lo);
                let mut chart = ChartBuilder::on(panel)
                    .caption(
                        format!(
                            "{label}, human: {human} ({} episodes)",
                            fig.config.humans[h].episodes
                        ),
                        ("sans-serif", 16),
                    )
                    .margin(10)
                    .x_label_area_size(38)
                    .y_label_area_size(50)
                    .build_cartesian_2d(k_lo..k_hi, (lo - pad)..(hi + pad))
                    .map_err(err)?;
                chart
                    .configure_mesh()
                    .x_desc("objects")
                    .x_label_formatter(&|v| format!("{v:.0}"))
                    .draw()
                    .map_err(err)?;
                for (i, robot) in FIG5_ROBOTS.iter().enumerate() {
                    let pts = points(fig, robot, human, metric);
                    if pts.is_empty() {
                        continue;
                    }
                    let colour = COLOURS[i];
                    let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
                    chart
                        .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                        .map_err(err)?
                        .label(*robot)
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                        });
                    chart
                        .draw_series(line.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                        .map_err(err)?;
                    chart
                        .draw_series(pts.iter().map(|p| {
                            PathElement::new(
                                vec![(p.0, p.2[0]), (p.0, p.2[1])],
                                colour.stroke_width(1),
                            )
                        }))
                        .map_err(err)?;
                }
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerLeft)
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK)
                    .draw()
                    .map_err(err)?;
            }
            // Decision time per step.
            let panel = &rows[h * 3 + 2];
            let times: Vec<&Fig5Timing> =
                timings.rows.iter().filter(|t| &t.human == human).collect();
            let t_lo = times
                .iter()
                .map(|t| t.seconds_per_step)
                .fold(f64::INFINITY, f64::min)
                .max(1e-8)
                / 3.0;
            let t_hi = times
                .iter()
                .map(|t| t.seconds_per_step)
                .fold(1e-6, f64::max)
                * 3.0;
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("decision time per step, human: {human}"),
                    ("sans-serif", 16),
                )
                .margin(10)
                .x_label_area_size(38)
                .y_label_area_size(60)
                .build_cartesian_2d(k_lo..k_hi, (t_lo..t_hi).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("objects")
                .y_desc("seconds (log scale)")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()
                .map_err(err)?;
            for (i, robot) in FIG5_ROBOTS.iter().enumerate() {
                let line: Vec<(f64, f64)> = times
                    .iter()
                    .filter(|t| t.robot == *robot)
                    .map(|t| (t.objects as f64, t.seconds_per_step.max(t_lo)))
                    .collect();
                if line.is_empty() {
                    continue;
                }
                let colour = COLOURS[i];
                chart
                    .draw_series(LineSeries::new(line.clone(), colour.stroke_width(2)))
                    .map_err(err)?
                    .label(*robot)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                chart
                    .draw_series(line.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .map_err(err)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}
