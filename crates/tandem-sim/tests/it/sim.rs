//! The simulation loop: a scripted episode with every event kind, reproducible batches,
//! belief invariants, and simulated returns against the solvers' values.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rand::Rng;
use tandem_humans::{Human, HumanKind};
use tandem_model::{Action, Cell, Domain, DomainModel, Intention, Observed, Scenario};
use tandem_pomdp::{Belief, Momdp, Policy};
use tandem_sim::{
    BatchConfig, DomainWorld, ModelWorld, Z99, run_batch, run_episode, run_episode_until,
};
use tandem_solvers::{Budget, Problem, Solved, SolverSpec, Target, solve};

use Action::{East, Wait, West};

/// A human that plays a fixed list of actions with a fixed intention.
struct Scripted {
    actions: Vec<Action>,
    t: usize,
    intention: Intention,
}

impl Human for Scripted {
    fn reset(&mut self, _: &Domain, _: Observed, _: &mut dyn Rng) {
        self.t = 0;
    }
    fn intention(&self) -> Intention {
        self.intention
    }
    fn act(&mut self, _: &Domain, _: Observed, _: &mut dyn Rng) -> Action {
        self.t += 1;
        self.actions.get(self.t - 1).copied().unwrap_or(Wait)
    }
    fn observe(&mut self, _: &Domain, _: Observed, _: &mut dyn Rng) {}
}

/// A robot that plays a fixed list of actions.
struct Replay(Mutex<Vec<Action>>);

impl Policy for Replay {
    fn action(&self, _: &Belief, _: &mut dyn Rng) -> usize {
        let mut v = self.0.lock().unwrap();
        if v.is_empty() {
            Wait.index()
        } else {
            v.remove(0).index()
        }
    }
}

/// A 5×1 corridor: objects at 0 and 4, the box at 2, the robot on 3, the human on 1.
fn corridor() -> DomainModel {
    let mut s = Scenario::embedded("paper").unwrap();
    s.width = 5;
    s.height = 1;
    s.objects = vec![Cell::new(0, 0), Cell::new(4, 0)];
    s.box_cell = Cell::new(2, 0);
    s.robot_start = Cell::new(3, 0);
    s.human_start = Cell::new(1, 0);
    DomainModel::new(s).unwrap()
}

#[test]
fn a_scripted_episode_raises_every_event_where_expected() {
    let dm = corridor();
    let momdp = dm.momdp();
    let human = Scripted {
        actions: vec![Wait, East, East, East, West, West, West, East, East],
        t: 0,
        intention: Intention::Object(1),
    };
    let robot = Replay(Mutex::new(vec![
        East, East, West, Wait, West, West, East, Wait, Wait,
    ]));
    let mut world = DomainWorld::new(&dm, &momdp, Box::new(human));
    let (m, trace) = run_episode(&mut world, &robot, 1, 0, 50, true).unwrap();
    let trace = trace.unwrap();
    let events: Vec<String> = trace
        .steps
        .iter()
        .map(|s| {
            format!(
                "{} {} {:?}",
                s.robot_action,
                s.human_action.clone().unwrap(),
                s.events
            )
        })
        .collect();
    assert_eq!(
        events,
        [
            r#"east wait ["TookIntended"]"#,
            r#"east east ["Bump"]"#,
            r#"west east ["Collision"]"#,
            r#"wait east ["HumanBlocked"]"#,
            r#"west west []"#,
            r#"west west ["Delivered(Robot)"]"#,
            r#"east west []"#,
            r#"wait east []"#,
            r#"wait east ["Delivered(Human)", "Completed"]"#,
        ]
    );
    assert_eq!((m.steps, m.completed), (9, true));
    assert_eq!(
        (m.took_intended, m.bumps, m.collisions, m.human_blocked),
        (1, 1, 1, 1)
    );
    assert_eq!(
        (m.conflicts, m.robot_deliveries, m.human_deliveries),
        (3, 1, 1)
    );
    assert_eq!(
        m.total_return,
        -50.0 - 1.0 - 50.0 - 20.0 + 10.0 + 10.0 + 50.0
    );
    assert_eq!(m.belief_resets, 0);
    // The trace serialises for rendering.
    let json = serde_json::to_value(&trace).unwrap();
    assert_eq!(
        json["steps"][0]["state"]["robot"],
        serde_json::json!([3, 0])
    );
    assert_eq!(
        json["final_state"]["objects"],
        serde_json::json!(["boxed", "boxed"])
    );
}

fn paper() -> DomainModel {
    DomainModel::new(Scenario::embedded("paper").unwrap()).unwrap()
}

/// QMDP solved to `residual` by Gauss-Seidel sweeps.
fn qmdp(model: &Momdp, residual: f64) -> Solved {
    let spec = "qmdp"
        .parse::<SolverSpec>()
        .unwrap()
        .with_target(Target::Residual(residual));
    solve(
        &spec,
        &Problem::new(model.clone()),
        &Budget::unlimited(),
        |_| {},
    )
    .unwrap()
}

#[test]
fn a_batch_is_bit_identical_on_one_thread_and_on_four() {
    let dm = paper();
    let momdp = dm.momdp();
    let qmdp = qmdp(&momdp, 1e-6).policy;
    let config = BatchConfig {
        episodes: 300,
        seed: 42,
        horizon: 200,
    };
    let run = |threads: usize, human: HumanKind| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            run_batch(
                || DomainWorld::new(&dm, &momdp, human.build()),
                &qmdp,
                config,
                &|_| {},
                None,
            )
            .unwrap()
        })
    };
    for human in HumanKind::ALL {
        let one = run(1, human);
        assert_eq!(one, run(4, human), "{human}");
        assert!(!one.partial);
        assert_eq!(one.episodes.len(), 300);
    }
}

#[test]
fn an_interrupted_batch_keeps_the_finished_episodes_and_says_partial() {
    let dm = paper();
    let momdp = dm.momdp();
    let qmdp = qmdp(&momdp, 1e-6).policy;
    let stop = std::sync::atomic::AtomicBool::new(false);
    let config = BatchConfig {
        episodes: 1000,
        seed: 1,
        horizon: 200,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let result = pool.install(|| {
        run_batch(
            || DomainWorld::new(&dm, &momdp, HumanKind::Random.build()),
            &qmdp,
            config,
            &|done| {
                if done == 10 {
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                }
            },
            Some(&stop),
        )
        .unwrap()
    });
    assert!(result.partial);
    assert_eq!(result.episodes.len(), 10);
    assert_eq!(result.summary.episodes, 10);
}

#[test]
fn the_belief_stays_normalised_and_is_certain_while_the_human_carries_an_object() {
    let dm = paper();
    let momdp = dm.momdp();
    let qmdp = qmdp(&momdp, 1e-6).policy;
    let mut carried = 0;
    for human in HumanKind::ALL {
        for episode in 0..20 {
            let mut world = DomainWorld::new(&dm, &momdp, human.build());
            let (m, trace) = run_episode(&mut world, &qmdp, 5, episode, 200, true).unwrap();
            assert_eq!(m.belief_resets, 0);
            for step in trace.unwrap().steps {
                let total: f64 = step.belief.iter().map(|(_, p)| p).sum();
                assert!((total - 1.0).abs() < 1e-9);
                assert!(step.belief.iter().all(|(_, p)| *p >= 0.0));
                if let Some(i) = step.state.as_ref().unwrap().human_load {
                    assert_eq!(step.belief, vec![(format!("o{i}"), 1.0)]);
                    carried += 1;
                }
            }
        }
    }
    assert!(carried > 0, "some human carried an object");
}

/// The mean discounted return of `episodes` with the model human, and its 99% half-width.
fn simulated(
    dm: &DomainModel,
    momdp: &tandem_pomdp::Momdp,
    policy: &dyn Policy,
    episodes: u64,
    horizon: u32,
) -> (f64, f64) {
    let config = BatchConfig {
        episodes,
        seed: 2009,
        horizon,
    };
    let r = run_batch(
        || DomainWorld::new(dm, momdp, HumanKind::Model.build()),
        policy,
        config,
        &|_| {},
        None,
    )
    .unwrap();
    let s = r.summary.discounted_return;
    (s.mean, s.half_width(Z99, r.summary.episodes))
}

#[test]
fn with_the_intention_always_known_qmdps_value_is_what_the_model_human_gets() {
    // One object and idle weight 0: the intention is always the one object (or the box
    // while carrying it), so QMDP is optimal and V(b0) is the expected return.
    let mut s = Scenario::embedded("paper").unwrap();
    s.objects = vec![Cell::new(0, 0)];
    s.human_model.idle = 0.0;
    let dm = DomainModel::new(s).unwrap();
    let momdp = dm.momdp();
    let solved = qmdp(&momdp, 1e-9);
    let v0 = solved.report.value_b0;
    let (mean, half) = simulated(&dm, &momdp, &solved.policy, 20_000, 400);
    assert!(
        (mean - v0).abs() <= half,
        "V(b0) = {v0}, simulated {mean} ± {half}"
    );
}

/// QMDP's greedy choice at a uniform belief over the intentions of each step's x: a robot
/// that ignores what the human's moves showed.
struct Forgetful<'a> {
    qmdp: &'a tandem_solvers::SolvedPolicy,
    model: &'a Momdp,
}

impl Policy for Forgetful<'_> {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        let x = belief.observed();
        let n = self.model.hidden_len(x);
        let uniform = Belief::new(self.model, x, vec![1.0 / n as f64; n]).unwrap();
        self.qmdp.action(&uniform, rng)
    }
}

#[test]
fn on_paper_qmdps_value_bounds_the_model_humans_return_from_above_and_closely() {
    let dm = paper();
    let momdp = dm.momdp();
    let solved = qmdp(&momdp, 1e-9);
    let v0 = solved.report.value_b0;
    let (mean, half) = simulated(&dm, &momdp, &solved.policy, 5_000, 400);
    // Above: QMDP assumes the intention is revealed after one step, so it is optimistic.
    assert!(mean <= v0 + half, "V(b0) = {v0}, simulated {mean} ± {half}");
    // Below: on paper the human's moves reveal the intention within a few steps, so QMDP
    // loses little to its optimism: within 5% of V(b0) (32.11; it gets 31.44 ± 0.30).
    let margin = 0.05 * v0.abs();
    assert!(
        mean >= v0 - margin - half,
        "V(b0) = {v0}, simulated {mean} ± {half}"
    );
    // That side can fail: a robot that ignores what it saw falls well below it (17.3).
    let forgetful = Forgetful {
        qmdp: &solved.policy,
        model: &momdp,
    };
    let (blind_mean, blind_half) = simulated(&dm, &momdp, &forgetful, 5_000, 400);
    assert!(
        blind_mean + blind_half < v0 - margin,
        "V(b0) = {v0}, a belief-blind robot gets {blind_mean} ± {blind_half}"
    );
}

#[test]
fn a_pomdp_file_world_samples_the_model_and_tracks_the_belief() {
    let tiger = tandem_pomdp::parse_pomdp(
        "discount: 0.95 values: reward states: left right actions: listen open-left open-right
         observations: hear-left hear-right
         T: listen identity  T: open-left uniform  T: open-right uniform
         O: listen 0.85 0.15 0.15 0.85  O: open-left uniform  O: open-right uniform
         R: listen : * : * : * -1
         R: open-left : left : * : * -100  R: open-left : right : * : * 10
         R: open-right : left : * : * 10  R: open-right : right : * : * -100",
    )
    .unwrap();
    let config = BatchConfig {
        episodes: 2000,
        seed: 3,
        horizon: 100,
    };
    // Listening forever earns exactly -1 per step.
    struct Listen;
    impl Policy for Listen {
        fn action(&self, _: &Belief, _: &mut dyn Rng) -> usize {
            0
        }
    }
    let r = run_batch(|| ModelWorld::new(&tiger), &Listen, config, &|_| {}, None).unwrap();
    assert_eq!(r.summary.total_return.mean, -100.0);
    assert_eq!(r.summary.total_return.std, 0.0);
    let discounted = -(1.0 - 0.95f64.powi(100)) / (1.0 - 0.95);
    assert!((r.summary.discounted_return.mean - discounted).abs() < 1e-9);
    // Listen once, open the door away from the tiger heard, and start again: the sampler
    // draws the observation (right with probability 0.85) and the uniform reset after an
    // opening. A cycle earns -1 + 0.85 * 10 + 0.15 * (-100) = -7.5 with standard deviation
    // sqrt(0.85 * 0.15) * 110 = 39.28; 50 cycles in 100 steps: -375 ± 277.8.
    struct ListenThenOpen;
    impl Policy for ListenThenOpen {
        fn action(&self, b: &Belief, _: &mut dyn Rng) -> usize {
            let left = b.probs()[0];
            if (left - 0.5).abs() < 1e-9 {
                0
            } else if left > 0.5 {
                2
            } else {
                1
            }
        }
    }
    let r = run_batch(
        || ModelWorld::new(&tiger),
        &ListenThenOpen,
        config,
        &|_| {},
        None,
    )
    .unwrap();
    let total = &r.summary.total_return;
    let (mean, sd) = (-375.0, 50f64.sqrt() * 0.1275f64.sqrt() * 110.0);
    let half = Z99 * sd / (config.episodes as f64).sqrt();
    assert!(
        (total.mean - mean).abs() < half,
        "{total:?}, expected {mean} ± {half}"
    );
    assert!(
        (total.std - sd).abs() < 0.05 * sd,
        "{total:?}, expected std {sd}"
    );
    // QMDP listens until it is fairly sure (twice the same way), then opens: it earns far
    // more, which it can only do if its belief follows what it hears.
    let solved = qmdp(&tiger, 1e-9);
    let r = run_batch(
        || ModelWorld::new(&tiger),
        &solved.policy,
        config,
        &|_| {},
        None,
    )
    .unwrap();
    assert_eq!(r.summary.steps.mean, 100.0);
    assert!(
        r.summary.total_return.mean > 50.0,
        "{:?}",
        r.summary.total_return
    );
    assert_eq!(r.summary.conflicts.mean, 0.0);
}

/// Listens forever, setting `stop` at its `at`-th decision and counting its decisions.
struct StopAt<'a> {
    stop: &'a AtomicBool,
    at: usize,
    calls: AtomicUsize,
}

impl Policy for StopAt<'_> {
    fn action(&self, _: &Belief, _: &mut dyn Rng) -> usize {
        if self.calls.fetch_add(1, Ordering::Relaxed) + 1 == self.at {
            self.stop.store(true, Ordering::Relaxed);
        }
        0
    }
}

#[test]
fn an_interrupt_abandons_an_endless_episode_before_its_next_step() {
    // Tiger never ends: with the largest horizon an episode is billions of steps long.
    let tiger = tandem_testkit::tiger();
    let stop = AtomicBool::new(false);
    let policy = StopAt {
        stop: &stop,
        at: 1000,
        calls: AtomicUsize::new(0),
    };
    let mut world = ModelWorld::new(&tiger);
    let r = run_episode_until(&mut world, &policy, 1, 0, u32::MAX, false, Some(&stop)).unwrap();
    assert!(r.is_none(), "an interrupted episode is not a finished one");
    assert_eq!(policy.calls.load(Ordering::Relaxed), 1000);
    // Without the flag set, the same call runs an episode to its end.
    let unset = AtomicBool::new(false);
    let (m, _) = run_episode_until(&mut world, &policy, 1, 0, 50, false, Some(&unset))
        .unwrap()
        .expect("finished");
    assert_eq!(m.steps, 50);
}

#[test]
fn an_interrupted_batch_keeps_only_finished_episodes_and_does_not_wait_for_the_others() {
    let tiger = tandem_testkit::tiger();
    let stop = AtomicBool::new(false);
    // Episode 0 and 1 finish (100 decisions each); episode 2 is stopped at its 51st step.
    let policy = StopAt {
        stop: &stop,
        at: 250,
        calls: AtomicUsize::new(0),
    };
    let config = BatchConfig {
        episodes: 1_000_000,
        seed: 9,
        horizon: 100,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let r = pool
        .install(|| {
            run_batch(
                || ModelWorld::new(&tiger),
                &policy,
                config,
                &|_| {},
                Some(&stop),
            )
        })
        .unwrap();
    assert!(r.partial);
    assert_eq!(
        r.episodes.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
        [0, 1]
    );
    assert_eq!(r.summary.episodes, 2);
    assert_eq!(r.summary.steps.mean, 100.0);
    assert_eq!(policy.calls.load(Ordering::Relaxed), 250);
}

#[test]
fn every_named_metric_is_its_field_and_the_summary_means_them() {
    let a = tandem_sim::EpisodeMetrics {
        steps: 7,
        completed: true,
        discounted_return: 1.5,
        total_return: 2.0,
        conflicts: 3,
        collisions: 1,
        human_blocked: 1,
        took_intended: 1,
        bumps: 4,
        robot_deliveries: 2,
        human_deliveries: 1,
        belief_resets: 5,
        type_posterior: None,
    };
    let b = tandem_sim::EpisodeMetrics {
        steps: 9,
        ..Default::default()
    };
    use tandem_sim::MetricValue::{Count, Flag, Real};
    let named = a.named();
    assert_eq!(named[0], ("steps", Count(7)));
    assert_eq!(named[1], ("discounted_return", Real(1.5)));
    assert_eq!(named[7], ("bumps", Count(4)));
    assert_eq!(named[10], ("completed", Flag(true)));
    assert_eq!(named[11], ("belief_resets", Count(5)));
    let names: Vec<&str> = named.iter().map(|(n, _)| *n).collect();
    assert_eq!(names, tandem_sim::EpisodeMetrics::NAMES);
    // The summary's metrics are the first eleven, in the same order, with the same values.
    let summary = tandem_sim::Summary::of([a.clone(), b.clone()].iter());
    for (i, (name, stat)) in summary.metrics().into_iter().enumerate() {
        let (n, va) = a.named()[i];
        let (_, vb) = b.named()[i];
        assert_eq!(name, n);
        assert_eq!(stat.mean, (va.as_f64() + vb.as_f64()) / 2.0, "{name}");
    }
}
