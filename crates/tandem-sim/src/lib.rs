//! The simulation loop of tandem, written once: a robot policy acts in a [`World`] (the
//! arranging-objects mission with a simulated human, with the belief tracked in the
//! enumerated model or, for scenarios never enumerated, through the generative model
//! (`GenerativeWorld`); or any model sampled through its generative step), its belief is
//! updated only from what it sees, and each episode's events and returns are recorded.
//! Batches run in parallel with rayon and give the same numbers on 1 thread or 16: episode
//! i draws from its own `rand_chacha` streams, derived from (batch seed, i), and results
//! are gathered in episode order.
//!
//! With several human types in the robot's model, a world that knows its human's type
//! ([`DomainWorld::of_kind`], and `GenerativeWorld::of_kind` without enumeration) reports
//! the `type_posterior` metric: the robot's belief in the true type after the episode's
//! last step (the mass of the hidden values of that type). It is left out with one type, where it would be 1 by construction. Traces carry
//! the belief's marginals over types and intentions, and [`episode_record`] turns a trace
//! into the line `tandem fit` reads.

mod stats;
mod stepper;
pub mod text;
mod world;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;
use tandem_model::{Event, Events};
use tandem_pomdp::{BeliefError, Policy};

pub use stats::{Stat, Summary, Z95, Z99, mean_interval};
pub use stepper::Stepper;
pub use world::{
    DomainView, DomainWorld, Held, Marginals, ModelWorld, Outcome, Start, World, event_names,
};
#[cfg(target_pointer_width = "64")]
pub use world::{GenerativeWorld, ScenarioWorld};

/// Why a simulation stopped with an error.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The true state left the states the robot's model knows (possible only when the
    /// human model gives some move probability 0, e.g. with an extreme rationality).
    #[error(
        "the simulated human reached a state outside the robot's model; the model deems that \
         move impossible (lower the human model's rationality)"
    )]
    OutsideModel,
    /// The belief could not be updated.
    #[error("belief update failed: {0}")]
    Belief(#[from] BeliefError),
    /// A step was asked of an episode that is over.
    #[error("the episode is over (complete, or cut off at its horizon): start another")]
    Finished,
}

/// The metrics of one episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EpisodeMetrics {
    /// Steps until the mission was complete, or the horizon when it was cut off.
    pub steps: u32,
    /// Whether every object reached the box.
    pub completed: bool,
    /// Σ γ^t r_t.
    pub discounted_return: f64,
    /// Σ r_t.
    pub total_return: f64,
    /// Collision + HumanBlocked + TookIntended.
    pub conflicts: u32,
    /// The robot tried to move into the human.
    pub collisions: u32,
    /// The human tried to move into the robot.
    pub human_blocked: u32,
    /// The robot took the object the human intended.
    pub took_intended: u32,
    /// The robot moved into a wall or off the grid.
    pub bumps: u32,
    /// Objects the robot put in the box.
    pub robot_deliveries: u32,
    /// Objects the human put in the box.
    pub human_deliveries: u32,
    /// Times the robot's model gave a step probability 0 and the belief restarted from the
    /// model's prior (0 unless the human model is extreme).
    pub belief_resets: u32,
    /// The robot's final belief in the true human type, where the human is one of several
    /// types of the model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub type_posterior: Option<f64>,
}

/// One metric of an episode as what it is: a count, a real number or a yes/no (front ends
/// that write metrics as typed columns or dicts keep counts as integers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MetricValue {
    /// A count of steps or events.
    Count(u32),
    /// A return.
    Real(f64),
    /// Whether something happened (`completed`).
    Flag(bool),
}

impl MetricValue {
    /// The value as a number (a flag is 0 or 1).
    pub fn as_f64(self) -> f64 {
        match self {
            MetricValue::Count(n) => n.into(),
            MetricValue::Real(v) => v,
            MetricValue::Flag(b) => u8::from(b).into(),
        }
    }
}

impl EpisodeMetrics {
    /// The names of [`EpisodeMetrics::named`], in its order: `tandem simulate`'s metrics,
    /// then `belief_resets`.
    pub const NAMES: [&'static str; 12] = [
        "steps",
        "discounted_return",
        "total_return",
        "conflicts",
        "collisions",
        "human_blocked",
        "took_intended",
        "bumps",
        "robot_deliveries",
        "human_deliveries",
        "completed",
        "belief_resets",
    ];

    /// Every metric but `type_posterior` (which only typed scenarios have), by name, in the
    /// order of [`EpisodeMetrics::NAMES`].
    pub fn named(&self) -> [(&'static str, MetricValue); 12] {
        use MetricValue::{Count, Flag, Real};
        let values = [
            Count(self.steps),
            Real(self.discounted_return),
            Real(self.total_return),
            Count(self.conflicts),
            Count(self.collisions),
            Count(self.human_blocked),
            Count(self.took_intended),
            Count(self.bumps),
            Count(self.robot_deliveries),
            Count(self.human_deliveries),
            Flag(self.completed),
            Count(self.belief_resets),
        ];
        std::array::from_fn(|i| (Self::NAMES[i], values[i]))
    }

    pub(crate) fn record(&mut self, t: u32, discount_t: f64, reward: f64, ev: Events) {
        self.steps = t + 1;
        self.discounted_return += discount_t * reward;
        self.total_return += reward;
        let count = |e: Event| ev.contains(e) as u32;
        self.collisions += count(Event::Collision);
        self.human_blocked += count(Event::HumanBlocked);
        self.took_intended += count(Event::TookIntended);
        self.bumps += count(Event::Bump);
        self.robot_deliveries += count(Event::DeliveredByRobot);
        self.human_deliveries += count(Event::DeliveredByHuman);
        self.conflicts = self.collisions + self.human_blocked + self.took_intended;
        self.completed |= ev.contains(Event::Completed);
    }
}

/// One step of a trace: the state before the step, the robot's belief, both actions, and
/// what happened.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceStep {
    /// The step number, from 0.
    pub t: u32,
    /// The true state before the step (domain worlds).
    pub state: Option<DomainView>,
    /// The observed part before the step, as the world numbers it (the MOMDP's index; in a
    /// generative world, the packed x).
    pub observed: usize,
    /// The robot's belief before the step: (hidden value, probability).
    pub belief: Vec<(String, f64)>,
    /// The robot's action.
    pub robot_action: String,
    /// The human's action (domain worlds).
    pub human_action: Option<String>,
    /// The observation z the robot received after the step (always 0 in the domain, where
    /// x' is the evidence).
    pub observation: usize,
    /// With several human types: the belief's marginals before the step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub marginals: Option<Marginals>,
    /// The events of the step.
    pub events: Vec<&'static str>,
    /// Its reward.
    pub reward: f64,
}

/// A whole episode, step by step, for rendering and debugging.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trace {
    /// The batch seed.
    pub seed: u64,
    /// The episode index.
    pub episode: u64,
    /// Every step.
    pub steps: Vec<TraceStep>,
    /// The state after the last step.
    pub final_state: Option<DomainView>,
    /// The robot's belief after the last step.
    pub final_belief: Vec<(String, f64)>,
    /// With several human types: its marginals.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_marginals: Option<Marginals>,
    /// The episode's metrics.
    pub metrics: EpisodeMetrics,
}

/// The two RNG streams of episode `index` of a batch with `seed`: one for the world (the
/// human, the sampled dynamics), one for the robot's policy, so that a policy that draws
/// more or fewer numbers does not change what the human does.
pub fn episode_rngs(seed: u64, index: u64) -> (ChaCha8Rng, ChaCha8Rng) {
    let mut world = ChaCha8Rng::seed_from_u64(seed);
    world.set_stream(2 * index);
    let mut robot = ChaCha8Rng::seed_from_u64(seed);
    robot.set_stream(2 * index + 1);
    (world, robot)
}

/// Runs episode `index` of a batch: at most `horizon` steps, stopping when the mission is
/// complete. With `trace`, every step is recorded.
pub fn run_episode<W: World + ?Sized>(
    world: &mut W,
    policy: &dyn Policy,
    seed: u64,
    index: u64,
    horizon: u32,
    trace: bool,
) -> Result<(EpisodeMetrics, Option<Trace>), SimError> {
    let finished = run_episode_until(world, policy, seed, index, horizon, trace, None)?;
    Ok(finished.expect("an episode without an interrupt flag always finishes"))
}

/// Like [`run_episode`], but `interrupt` is checked before every step: once it is set the
/// episode is abandoned and `Ok(None)` returned, so that a Ctrl-C never waits for an
/// episode of a long horizon (or a slow policy) to end. An episode that ends before the flag
/// is seen is returned whole.
pub fn run_episode_until<W: World + ?Sized>(
    world: &mut W,
    policy: &dyn Policy,
    seed: u64,
    index: u64,
    horizon: u32,
    trace: bool,
    interrupt: Option<&AtomicBool>,
) -> Result<Option<(EpisodeMetrics, Option<Trace>)>, SimError> {
    let mut stepper = Stepper::start(world, seed, index, horizon)?;
    let mut steps = Vec::new();
    let named = |world: &W, b: &tandem_pomdp::Belief| -> Vec<(String, f64)> {
        world
            .hidden_names(b.observed())
            .into_iter()
            .zip(b.probs().iter().copied())
            .collect()
    };
    while !stepper.finished() {
        if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            return Ok(None);
        }
        let action = stepper.policy_action(policy);
        let before = trace.then(|| {
            let (world, belief) = (&**stepper.world(), stepper.belief());
            (
                world.view(),
                belief.observed(),
                named(world, belief),
                world.marginals(belief),
            )
        });
        let t = stepper.t();
        let out = stepper.step(action)?;
        if let Some((state, observed, belief, marginals)) = before {
            steps.push(TraceStep {
                t,
                state,
                observed,
                belief,
                robot_action: stepper.world().action_name(action),
                human_action: out.human_action.map(|a| a.name().to_string()),
                observation: out.observation,
                marginals,
                events: event_names(out.events),
                reward: out.reward,
            });
        }
    }
    let (world, belief, metrics) = stepper.into_parts();
    let trace = trace.then(|| Trace {
        seed,
        episode: index,
        steps,
        final_state: world.view(),
        final_belief: named(world, &belief),
        final_marginals: world.marginals(&belief),
        metrics: metrics.clone(),
    });
    Ok(Some((metrics, trace)))
}

/// Episodes per parallel chunk of a batch.
const BATCH_CHUNK: u64 = 4096;

/// What a batch runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BatchConfig {
    /// How many episodes.
    pub episodes: u64,
    /// The batch seed.
    pub seed: u64,
    /// The cut-off of each episode, in steps.
    pub horizon: u32,
}

/// The result of a batch.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BatchResult {
    /// The configuration.
    pub config: BatchConfig,
    /// The metrics of each finished episode, with its index, in index order.
    pub episodes: Vec<(u64, EpisodeMetrics)>,
    /// Whether the batch was interrupted before every episode finished.
    pub partial: bool,
    /// Means, standard deviations and 95% intervals over the finished episodes.
    pub summary: Summary,
}

/// Runs a batch of episodes in parallel on the current rayon pool. `make_world` builds a
/// fresh world (and human) for each episode; `progress` is called with the number of
/// episodes finished so far; setting `interrupt` stops the running episodes between two
/// steps and starts no new ones, and the result then holds the finished episodes, marked
/// partial.
pub fn run_batch<W, F>(
    make_world: F,
    policy: &dyn Policy,
    config: BatchConfig,
    progress: &(dyn Fn(u64) + Sync),
    interrupt: Option<&AtomicBool>,
) -> Result<BatchResult, SimError>
where
    W: World,
    F: Fn() -> W + Sync,
{
    batch::<W, F, ()>(make_world, policy, config, progress, interrupt, None).map(|(r, _)| r)
}

/// [`run_batch`] with every episode traced: `keep` turns episode i's trace into what the
/// caller keeps (a record line, the posterior at every step), gathered in episode order
/// beside the result.
pub fn run_batch_traced<W, F, T>(
    make_world: F,
    policy: &dyn Policy,
    config: BatchConfig,
    progress: &(dyn Fn(u64) + Sync),
    interrupt: Option<&AtomicBool>,
    keep: &(dyn Fn(u64, &Trace) -> T + Sync),
) -> Result<(BatchResult, Vec<(u64, T)>), SimError>
where
    W: World,
    F: Fn() -> W + Sync,
    T: Send,
{
    batch(make_world, policy, config, progress, interrupt, Some(keep))
}

#[allow(clippy::type_complexity)]
fn batch<W, F, T>(
    make_world: F,
    policy: &dyn Policy,
    config: BatchConfig,
    progress: &(dyn Fn(u64) + Sync),
    interrupt: Option<&AtomicBool>,
    keep: Option<&(dyn Fn(u64, &Trace) -> T + Sync)>,
) -> Result<(BatchResult, Vec<(u64, T)>), SimError>
where
    W: World,
    F: Fn() -> W + Sync,
    T: Send,
{
    let done = AtomicUsize::new(0);
    let mut episodes = Vec::with_capacity(config.episodes.min(1 << 20) as usize);
    let mut kept = Vec::new();
    let mut partial = false;
    // Episodes run in fixed chunks so that an interrupt is seen between chunks even in a
    // batch of billions; the chunking does not depend on the thread count.
    let mut start = 0;
    while start < config.episodes {
        if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            partial = true;
            break;
        }
        let end = (start + BATCH_CHUNK).min(config.episodes);
        type Done<T> = Option<Result<(EpisodeMetrics, Option<T>), SimError>>;
        let results: Vec<Done<T>> = (start..end)
            .into_par_iter()
            .map(|i| {
                if interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
                    return None;
                }
                let mut world = make_world();
                let r = run_episode_until(
                    &mut world,
                    policy,
                    config.seed,
                    i,
                    config.horizon,
                    keep.is_some(),
                    interrupt,
                );
                match r {
                    // Abandoned between two steps: not counted, and the batch is partial.
                    Ok(None) => None,
                    Ok(Some((m, trace))) => {
                        let k = keep.zip(trace).map(|(f, t)| f(i, &t));
                        let n = done.fetch_add(1, Ordering::Relaxed) as u64 + 1;
                        progress(n);
                        Some(Ok((m, k)))
                    }
                    Err(e) => Some(Err(e)),
                }
            })
            .collect();
        for (i, r) in (start..end).zip(results) {
            match r {
                Some(Ok((m, k))) => {
                    episodes.push((i, m));
                    if let Some(k) = k {
                        kept.push((i, k));
                    }
                }
                Some(Err(e)) => return Err(e),
                None => partial = true,
            }
        }
        start = end;
    }
    let summary = Summary::of(episodes.iter().map(|(_, m)| m));
    Ok((
        BatchResult {
            config,
            episodes,
            partial,
            summary,
        },
        kept,
    ))
}

/// The record of a traced episode in a domain world, as `tandem simulate --traces` writes
/// it (see `tandem_humans::record`); `None` for a model world, whose traces have no
/// domain states.
pub fn episode_record(
    domain: &tandem_model::Domain,
    trace: &Trace,
    human: Option<tandem_humans::HumanKind>,
) -> Option<tandem_humans::record::EpisodeRecord> {
    use tandem_humans::record::{EpisodeRecord, RecordedStep, RecordedX};
    use tandem_model::{Action, Cell};
    let x = |v: &DomainView| RecordedX {
        robot: Cell::from(v.robot),
        human: Cell::from(v.human),
        objects: v
            .objects
            .iter()
            .map(|&s| ['f', 'r', 'h', 'b'][s as usize])
            .collect(),
    };
    let action = Action::from_name;
    let mut steps = Vec::with_capacity(trace.steps.len());
    for s in &trace.steps {
        steps.push(RecordedStep {
            x: x(s.state.as_ref()?),
            human: action(s.human_action.as_deref()?)?,
            robot: action(&s.robot_action)?,
        });
    }
    let scenario = domain.scenario();
    Some(EpisodeRecord {
        scenario: scenario.name.clone(),
        seed: Some(trace.seed),
        episode: Some(trace.episode),
        human,
        human_model: matches!(human, Some(tandem_humans::HumanKind::Model))
            .then(|| scenario.human_model.clone()),
        study: Default::default(),
        steps,
        end: x(trace.final_state.as_ref()?),
    })
}
