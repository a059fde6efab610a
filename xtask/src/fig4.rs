//! Figure 4 (ours, beyond the paper): the robot that infers who it works with. On `paper`,
//! the robot with the paper's single model of the human against the robot with three
//! human types (rational, closest-first, random), each solved with QMDP and with the
//! SARSOP-style search, against each of the four simulated humans: discounted return and
//! conflicts with 95% intervals; and the typed robots' median posterior on the true type
//! against the step, for each human that is one of the types.
//!
//! Deterministic columns and timings are kept apart: the search gets the same number of
//! trials on both models (a wall-clock budget would make the fixture depend on the
//! machine), and the wall times go to `fixtures/fig4-timings.json`.

use std::sync::Arc;
use std::time::Instant;

use plotters::prelude::*;
use serde::Serialize;
use tandem_humans::HumanKind;
use tandem_model::{DomainModel, HumanModelParams, HumanType, Scenario, TypeKind};
use tandem_pomdp::Momdp;
use tandem_sim::{BatchConfig, DomainWorld, Summary, run_batch, run_batch_traced};
use tandem_solvers::{Budget, Problem, Report, SolvedPolicy, SolverSpec, Target, solve};

/// The three types of Figure 4 (and of the example): a rational human with the
/// paper's model (prior 0.5), the closest-first rule with noise 0.05 (0.3), and a random
/// human (0.2).
pub fn paper_types() -> Vec<HumanType> {
    let ty = |name: &str, prior: f64, kind| HumanType {
        name: name.into(),
        prior,
        kind,
    };
    vec![
        ty(
            "rational",
            0.5,
            TypeKind::Boltzmann(HumanModelParams::PAPER),
        ),
        ty("closest-first", 0.3, TypeKind::ClosestFirst { noise: 0.05 }),
        ty("random", 0.2, TypeKind::Random),
    ]
}

/// What Figure 4 covers.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig4Config {
    /// The scenario (`paper`).
    pub scenario: String,
    /// The typed robot's human types.
    pub types: Vec<HumanTypeRow>,
    /// Episodes per (robot, human).
    pub episodes: u64,
    /// The batch seed (the same for every pair: common random numbers).
    pub seed: u64,
    /// Steps before an episode is cut off.
    pub horizon: u32,
    /// QMDP's residual target.
    pub epsilon: f64,
    /// The search's trials, the same on both models.
    pub search_iterations: u64,
    /// The humans, by name.
    pub humans: Vec<String>,
    /// The steps of the posterior panel (0 to this).
    pub posterior_steps: usize,
}

/// A human type as the figure records it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HumanTypeRow {
    /// Its name.
    pub name: String,
    /// Its prior.
    pub prior: f64,
    /// Its kind and constants, as `tandem info` writes them.
    pub kind: String,
}

impl Fig4Config {
    /// The figure as `cargo xtask reproduce` makes it: 1,000 episodes per pair, the search
    /// with 5,000 trials, the posterior over the first 40 steps.
    pub fn full() -> Self {
        Fig4Config {
            scenario: "paper".into(),
            types: paper_types()
                .into_iter()
                .map(|t| HumanTypeRow {
                    name: t.name,
                    prior: t.prior,
                    kind: t.kind.to_string(),
                })
                .collect(),
            episodes: 1000,
            seed: 2009,
            horizon: 200,
            epsilon: 1e-6,
            search_iterations: 5000,
            humans: HumanKind::ALL.iter().map(|h| h.to_string()).collect(),
            posterior_steps: 40,
        }
    }
}

/// The two robots: which model they plan with.
pub const ROBOTS: [&str; 2] = ["one model", "three types"];

/// The two solvers.
pub const SOLVERS: [&str; 2] = ["qmdp", "sarsop"];

/// One (robot, solver) solved.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig4Solve {
    /// `one model` or `three types`.
    pub robot: String,
    /// `qmdp` or `sarsop`.
    pub solver: String,
    /// The model's states.
    pub states: usize,
    /// Iterations (sweeps or trials).
    pub iterations: u64,
    /// V(b0) of the policy (the search's lower bound).
    pub value_b0: f64,
    /// The search's upper bound at b0.
    pub upper_b0: Option<f64>,
}

/// One (robot, solver, human) of Figure 4.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig4Result {
    /// The robot.
    pub robot: String,
    /// The solver.
    pub solver: String,
    /// The human.
    pub human: String,
    /// Every metric with its 95% interval (and `type_posterior` for the typed robot
    /// against a human of one of its types).
    pub metrics: Summary,
}

/// The typed robot's posterior on the true type along the episodes against one human.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig4Posterior {
    /// The solver of the typed robot.
    pub solver: String,
    /// The human.
    pub human: String,
    /// The type that models it.
    pub true_type: String,
    /// The median over episodes of the posterior on the true type after t steps, for t from
    /// 0 (the prior) to the configured steps; an episode that ended keeps its last value.
    pub median: Vec<f64>,
    /// The median over episodes of the steps until the posterior first reaches 0.9 (an
    /// episode that never does counts its length).
    pub median_steps_to_0_9: f64,
}

/// Figure 4's data (`fixtures/fig4.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig4 {
    /// What was computed.
    pub config: Fig4Config,
    /// Each robot and solver.
    pub solves: Vec<Fig4Solve>,
    /// Robots, then solvers, then humans.
    pub results: Vec<Fig4Result>,
    /// The typed robots' posteriors, solvers, then humans.
    pub posteriors: Vec<Fig4Posterior>,
}

/// One solve's wall times.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig4Timing {
    /// The robot.
    pub robot: String,
    /// The solver.
    pub solver: String,
    /// Building the model (enumeration included), in seconds.
    pub build_seconds: f64,
    /// Solving it, in seconds.
    pub solve_seconds: f64,
}

/// Figure 4's timings (`fixtures/fig4-timings.json`, never compared by tests).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fig4Timings {
    /// One row per robot and solver.
    pub solves: Vec<Fig4Timing>,
}

fn spec(solver: &str, config: &Fig4Config) -> SolverSpec {
    let spec: SolverSpec = solver.parse().expect("a solver of the catalog");
    match solver {
        "qmdp" => spec.with_target(Target::Residual(config.epsilon)),
        _ => spec.max_iterations(config.search_iterations),
    }
}

fn solved_row(robot: &str, solver: &str, m: &Momdp, r: &Report) -> Fig4Solve {
    Fig4Solve {
        robot: robot.into(),
        solver: solver.into(),
        states: m.num_states(),
        iterations: r.iterations,
        value_b0: r.value_b0,
        upper_b0: r.upper_b0,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Computes Figure 4; `solvers` restricts it to some of [`SOLVERS`] (the tests skip the
/// search, which `cargo xtask reproduce --check` covers).
pub fn fig4(
    config: &Fig4Config,
    solvers: &[&str],
    progress: &mut dyn FnMut(&str),
) -> (Fig4, Fig4Timings) {
    let single = Scenario::embedded(&config.scenario).expect("an embedded scenario");
    let mut typed = single.clone();
    typed.human_types = paper_types();
    let mut solves = Vec::new();
    let mut timings = Vec::new();
    let mut results = Vec::new();
    let mut posteriors = Vec::new();
    for (robot, scenario) in ROBOTS.iter().zip([single, typed]) {
        progress(&format!("{robot}: building the model"));
        let started = Instant::now();
        let domain = DomainModel::new(scenario).expect("paper with types is valid");
        let momdp = Arc::new(domain.momdp());
        let build_seconds = started.elapsed().as_secs_f64();
        for &solver in solvers {
            progress(&format!("{robot}: solving with {solver}"));
            let started = Instant::now();
            let solved = solve(
                &spec(solver, config),
                &Problem::new(Arc::clone(&momdp)),
                &Budget::unlimited(),
                |_| {},
            )
            .expect("paper's models solve");
            timings.push(Fig4Timing {
                robot: robot.to_string(),
                solver: solver.to_string(),
                build_seconds,
                solve_seconds: started.elapsed().as_secs_f64(),
            });
            solves.push(solved_row(robot, solver, &momdp, &solved.report));
            let policy: SolvedPolicy = solved.policy;
            for human in &config.humans {
                progress(&format!("{robot}, {solver}: against the {human} human"));
                let kind: HumanKind = human.parse().expect("a known human");
                let batch = BatchConfig {
                    episodes: config.episodes,
                    seed: config.seed,
                    horizon: config.horizon,
                };
                let world = || DomainWorld::of_kind(&domain, &momdp, kind);
                let true_type = world().true_type();
                let summary = match true_type {
                    Some(t) => {
                        let steps = config.posterior_steps;
                        let (r, paths) =
                            run_batch_traced(world, &policy, batch, &|_| {}, None, &|_, trace| {
                                let of = |m: &Option<tandem_sim::Marginals>| {
                                    m.as_ref().expect("typed traces carry marginals").types[t].1
                                };
                                let mut path: Vec<f64> =
                                    trace.steps.iter().map(|s| of(&s.marginals)).collect();
                                path.push(of(&trace.final_marginals));
                                path
                            })
                            .expect("the model's humans stay inside the model");
                        let at = |p: &[f64], s: usize| p[s.min(p.len() - 1)];
                        posteriors.push(Fig4Posterior {
                            solver: solver.to_string(),
                            human: human.clone(),
                            true_type: domain.domain().human_type(t).name.clone(),
                            median: (0..=steps)
                                .map(|s| median(paths.iter().map(|(_, p)| at(p, s)).collect()))
                                .collect(),
                            median_steps_to_0_9: median(
                                paths
                                    .iter()
                                    .map(|(_, p)| {
                                        p.iter().position(|&q| q >= 0.9).unwrap_or(p.len() - 1)
                                            as f64
                                    })
                                    .collect(),
                            ),
                        });
                        r.summary
                    }
                    None => {
                        run_batch(world, &policy, batch, &|_| {}, None)
                            .expect("the model's humans stay inside the model")
                            .summary
                    }
                };
                results.push(Fig4Result {
                    robot: robot.to_string(),
                    solver: solver.to_string(),
                    human: human.clone(),
                    metrics: summary,
                });
            }
        }
    }
    (
        Fig4 {
            config: config.clone(),
            solves,
            results,
            posteriors,
        },
        Fig4Timings { solves: timings },
    )
}

/// One colour per (robot, solver): the one-model robot in blues, the typed one in reds.
const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(140, 190, 230),
    RGBColor(214, 39, 40),
    RGBColor(240, 150, 140),
];

/// One colour per human of the posterior panel.
const HUMAN_COLOURS: [RGBColor; 4] = [
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(127, 127, 127),
];

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Figure 4 as SVG: discounted return and conflicts per human (bars: means, whiskers: 95%
/// intervals, one bar per robot and solver), and the typed robots' median posterior on the
/// true type against the step.
pub fn fig4_svg(fig: &Fig4) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 900)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let title = format!(
            "Figure 4: one model of the human against three types on `{}` ({} episodes each)",
            fig.config.scenario, fig.config.episodes
        );
        let root = root.titled(&title, ("sans-serif", 20)).map_err(err)?;
        let (top, bottom) = root.split_vertically(470);
        let (left, right) = top.split_horizontally(600);
        let humans = &fig.config.humans;
        let series: Vec<(String, String)> = fig
            .solves
            .iter()
            .map(|s| (s.robot.clone(), s.solver.clone()))
            .collect();
        for (panel, metric, label) in [
            (&left, "discounted_return", "discounted return"),
            (&right, "conflicts", "conflicts per episode"),
        ] {
            let stat = |r: &Fig4Result| {
                *r.metrics
                    .metrics()
                    .into_iter()
                    .find(|(n, _)| *n == metric)
                    .expect("a known metric")
                    .1
            };
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for r in &fig.results {
                let s = stat(r);
                lo = lo.min(s.ci95[0]);
                hi = hi.max(s.ci95[1]);
            }
            let pad = 0.08 * (hi - lo);
            let n = humans.len();
            let mut chart = ChartBuilder::on(panel)
                .caption(label, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), (lo - pad)..(hi + pad))
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n)
                .x_label_formatter(&|v| {
                    let i = v.round() as usize;
                    if (v - i as f64).abs() < 1e-6 && i < n {
                        format!("human: {}", humans[i])
                    } else {
                        String::new()
                    }
                })
                .y_desc("mean per episode")
                .draw()
                .map_err(err)?;
            let width = 0.8 / series.len().max(1) as f64;
            for (k, (robot, solver)) in series.iter().enumerate() {
                let colour = COLOURS[k % COLOURS.len()];
                let rows: Vec<&Fig4Result> = humans
                    .iter()
                    .filter_map(|h| {
                        fig.results
                            .iter()
                            .find(|r| &r.robot == robot && &r.solver == solver && &r.human == h)
                    })
                    .collect();
                let bars = rows.iter().enumerate().map(|(i, r)| {
                    let x0 = i as f64 - 0.4 + k as f64 * width;
                    Rectangle::new(
                        [(x0, 0.0), (x0 + width * 0.9, stat(r).mean)],
                        colour.filled(),
                    )
                });
                chart
                    .draw_series(bars)
                    .map_err(err)?
                    .label(format!("{robot}, {solver}"))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 15, y + 5)], colour.filled())
                    });
                let whiskers = rows.iter().enumerate().flat_map(|(i, r)| {
                    let s = stat(r);
                    let xc = i as f64 - 0.4 + k as f64 * width + width * 0.45;
                    let cap = width * 0.2;
                    [
                        PathElement::new(vec![(xc, s.ci95[0]), (xc, s.ci95[1])], BLACK),
                        PathElement::new(vec![(xc - cap, s.ci95[0]), (xc + cap, s.ci95[0])], BLACK),
                        PathElement::new(vec![(xc - cap, s.ci95[1]), (xc + cap, s.ci95[1])], BLACK),
                    ]
                });
                chart.draw_series(whiskers).map_err(err)?;
            }
            // One legend, where the returns leave room: above the random human's bars.
            if metric == "discounted_return" {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperLeft)
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK)
                    .draw()
                    .map_err(err)?;
            }
        }
        // The posterior panel.
        let steps = fig.config.posterior_steps as f64;
        let mut chart = ChartBuilder::on(&bottom)
            .caption(
                "the typed robot's median posterior on the true type (solid: QMDP, dashed: search)",
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0f64..steps, 0f64..1.02)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("steps")
            .y_desc("P(true type)")
            .draw()
            .map_err(err)?;
        for p in &fig.posteriors {
            let i = humans.iter().position(|h| h == &p.human).unwrap_or(0);
            let colour = HUMAN_COLOURS[i % HUMAN_COLOURS.len()];
            let points: Vec<(f64, f64)> = p
                .median
                .iter()
                .enumerate()
                .map(|(t, &v)| (t as f64, v))
                .collect();
            let style = colour.stroke_width(2);
            if p.solver == "qmdp" {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(err)?
                    .label(format!("{} human (type {})", p.human, p.true_type))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            } else {
                chart
                    .draw_series(DashedLineSeries::new(points, 6, 4, style))
                    .map_err(err)?;
            }
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.9), (steps, 0.9)],
                BLACK.mix(0.4),
            )))
            .map_err(err)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
