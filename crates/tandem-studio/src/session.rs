//! A participant's session: their plan of episodes, the episode being played (a
//! `tandem_sim::Stepper` over the condition's world, the human driven by the person's
//! moves), the last response (so that a retry of a step gets it again and never makes a
//! second step), and the rate limit of their steps.

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tandem_humans::HumanInput;
use tandem_humans::record::RecordedX;
use tandem_io::{Error, Result};
use tandem_model::{Action, Event, Events};
use tandem_pomdp::Belief;
use tandem_sim::{Stepper, World};

use tandem_sim::ScenarioWorld;

use crate::condition::Condition;
use crate::store::{Op, SavedParticipant, StepRow};
use crate::study::{StepMode, Study};

/// What a session needs of the study.
pub struct Context<'a> {
    /// The study.
    pub study: &'a Study,
    /// Its conditions, ready.
    pub conditions: &'a [Condition],
}

/// The episode being played.
struct Live {
    condition: usize,
    stepper: Stepper<ScenarioWorld<'static>>,
    input: HumanInput,
    started_ms: u64,
}

/// The last step's response, kept for retries.
struct Last {
    episode: usize,
    t: u32,
    response: String,
}

/// A token bucket: `rate` a second, bursts of up to `burst` (a session's steps, the
/// server's new participants).
pub(crate) struct Bucket {
    rate: f64,
    burst: f64,
    tokens: f64,
    at: Instant,
}

impl Bucket {
    /// A session's: its burst from its rate.
    fn new(rate: f64, now: Instant) -> Bucket {
        Bucket::with_burst(rate, rate.clamp(2.0, 10.0).max(rate / 2.0), now)
    }

    /// Full, with bursts of up to `burst`.
    pub(crate) fn with_burst(rate: f64, burst: f64, now: Instant) -> Bucket {
        Bucket {
            rate,
            burst,
            tokens: burst,
            at: now,
        }
    }

    /// Takes a token if there is one.
    pub(crate) fn take(&mut self, now: Instant) -> bool {
        let dt = now.saturating_duration_since(self.at).as_secs_f64();
        self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        self.at = now;
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

/// A participant's session.
pub struct Session {
    /// Order of arrival, from 0.
    pub number: u64,
    /// Their id.
    pub participant: String,
    /// The session id (128 random bits, hex).
    pub id: String,
    /// The condition of each of their episodes.
    pub plan: Vec<usize>,
    /// The episode being played (the last one once they are done).
    episode: usize,
    live: Live,
    last: Option<Last>,
    bucket: Bucket,
    last_step: Option<Instant>,
}

/// A step asked for.
#[derive(Clone, Copy, Debug)]
pub struct StepRequest {
    /// The person's move.
    pub action: Action,
    /// The step the client thinks it is at.
    pub t: u32,
    /// The episode the client thinks it is in, if it says.
    pub episode: Option<usize>,
}

/// What a step request gave.
pub enum Stepped {
    /// A retry: the response already sent.
    Stored(String),
    /// A new step: the response, and the writes that must be committed before it is sent.
    New {
        /// The response.
        response: String,
        /// The writes.
        ops: Vec<Op>,
    },
}

/// Why a step was refused.
#[derive(Debug)]
pub enum Refused {
    /// Another step than the current one (a stale `t`), or the study is over: 409.
    Conflict(String),
    /// Too many steps too fast: 429.
    TooFast(String),
    /// The simulation failed: 500.
    Failed(String),
}

/// The observed part of the world now, as traces record it.
fn recorded_x(c: &Condition, arena: &ScenarioWorld<'_>) -> RecordedX {
    RecordedX::of(c.domain(), arena.state())
}

/// The events' names in the API (`took_intended`, `delivered_by_human`, ...).
pub(crate) fn event_keys(events: Events) -> Vec<&'static str> {
    events
        .iter()
        .map(|e| match e {
            Event::HumanBlocked => "human_blocked",
            Event::Bump => "bump",
            Event::Collision => "collision",
            Event::TookIntended => "took_intended",
            Event::DeliveredByHuman => "delivered_by_human",
            Event::DeliveredByRobot => "delivered_by_robot",
            Event::Completed => "completed",
        })
        .collect()
}

/// What the robot believes: over the objects the person may be heading for (`o0`, ...,
/// `none`) and, with several human types, over the types.
fn belief_json(arena: &ScenarioWorld<'_>, belief: &Belief) -> Value {
    let pairs = |v: Vec<(String, f64)>| -> Vec<Value> {
        v.into_iter()
            .map(|(name, p)| json!({ "name": name, "p": p }))
            .collect()
    };
    match arena.marginals(belief) {
        Some(m) => json!({ "intentions": pairs(m.intentions), "types": pairs(m.types) }),
        None => {
            let names = arena.hidden_names(belief.observed());
            json!({ "intentions": pairs(names.into_iter().zip(belief.probs().iter().copied()).collect()) })
        }
    }
}

/// A fresh session id or token: 128 bits from the operating system's generator, in hex.
pub fn random_id() -> Result<String> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| {
        Error::failure(format!(
            "the operating system's random generator failed: {e}"
        ))
    })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

impl Session {
    /// A new session for participant `number`, at its first episode; the writes that
    /// record it.
    pub fn start(
        number: u64,
        participant: String,
        id: String,
        ctx: &Context<'_>,
        now_ms: u64,
    ) -> Result<(Session, Vec<Op>)> {
        let plan = ctx.study.plan(number);
        let live = live(ctx, &plan, number, 0, now_ms)?;
        let session = Session {
            number,
            participant,
            id,
            plan,
            episode: 0,
            live,
            last: None,
            bucket: Bucket::new(ctx.study.rate_limit, Instant::now()),
            last_step: None,
        };
        let ops = vec![
            Op::Participant {
                number,
                participant: session.participant.clone(),
                session: session.id.clone(),
                created_ms: now_ms,
                plan: session
                    .plan
                    .iter()
                    .map(|&c| ctx.conditions[c].spec.name.clone())
                    .collect(),
            },
            session.episode_op(ctx),
        ];
        Ok((session, ops))
    }

    /// The write that records the current episode's start.
    fn episode_op(&self, ctx: &Context<'_>) -> Op {
        let c = &ctx.conditions[self.live.condition];
        Op::Episode {
            number: self.number,
            episode: self.episode as u64,
            condition: c.spec.name.clone(),
            robot: c.robot.clone(),
            scenario: c.scenario.name.clone(),
            seed: ctx.study.seed,
            seed_index: seed_index(self.number, self.plan.len(), self.episode),
            started_ms: self.live.started_ms,
        }
    }

    /// Whether the current episode's robot plans at every step (an online planner), so
    /// that a step may take tens of milliseconds.
    pub fn plans_online(&self, ctx: &Context<'_>) -> bool {
        ctx.conditions[self.live.condition].plans_online
    }

    /// Whether every episode has been played.
    pub fn finished(&self) -> bool {
        self.episode + 1 >= self.plan.len() && self.live.stepper.finished()
    }

    /// The current episode, from 0.
    pub fn episode(&self) -> usize {
        self.episode
    }

    /// The current condition's name.
    pub fn condition<'a>(&self, ctx: &Context<'a>) -> &'a str {
        &ctx.conditions[self.live.condition].spec.name
    }

    /// Episodes done (finished) in each condition, by condition index.
    pub fn progress(&self, conditions: usize) -> Vec<usize> {
        let mut done = vec![0; conditions];
        let played = if self.finished() {
            self.plan.len()
        } else {
            self.episode
        };
        for &c in &self.plan[..played] {
            done[c] += 1;
        }
        done
    }

    /// The state the page draws.
    pub fn state(&self, ctx: &Context<'_>) -> Value {
        let mut state = self.changing_state(ctx);
        state["layout"] = ctx.conditions[self.live.condition].layout.clone();
        state
    }

    /// The state without the layout, which never changes within an episode: the page has
    /// it from the session's state, and a step's answer leaves it out.
    fn changing_state(&self, ctx: &Context<'_>) -> Value {
        let c = &ctx.conditions[self.live.condition];
        let stepper = &self.live.stepper;
        let mut state = json!({
            "x": recorded_x(c, stepper.world()),
            "t": stepper.t(),
            "episode": self.episode,
            "episodes": self.plan.len(),
            "condition": c.spec.name,
            "finished": self.finished(),
            "episode_over": stepper.finished(),
            "score": self.live.stepper.metrics().total_return,
            "horizon": stepper.horizon(),
            "show_belief": c.spec.show_belief,
            "step": match ctx.study.step {
                StepMode::Turn => "turn",
                StepMode::Tick { .. } => "tick",
            },
            "tick_ms": match ctx.study.step {
                StepMode::Turn => Value::Null,
                StepMode::Tick { tick_ms } => json!(tick_ms),
            },
        });
        if c.spec.show_belief {
            state["belief"] = belief_json(stepper.world(), stepper.belief());
        }
        if self.finished() {
            state["completion_code"] = json!(ctx.study.completion_code);
        }
        state
    }

    /// Takes a step (or gives the stored response of a retry). The session has moved on
    /// when this returns `New`; the caller commits its writes before sending the response,
    /// and marks the session broken (refusing its later steps) if the commit fails.
    pub fn step(
        &mut self,
        req: StepRequest,
        ctx: &Context<'_>,
        now: Instant,
        now_ms: u64,
    ) -> std::result::Result<Stepped, Refused> {
        if !self.bucket.take(now) {
            return Err(Refused::TooFast(format!(
                "too many steps: at most {} a second",
                ctx.study.rate_limit
            )));
        }
        let current = req.episode.is_none_or(|e| e == self.episode);
        let at_current = current && !self.live.stepper.finished() && req.t == self.live.stepper.t();
        if !at_current {
            if let Some(last) = &self.last
                && last.t == req.t
                && req.episode.is_none_or(|e| e == last.episode)
            {
                return Ok(Stepped::Stored(last.response.clone()));
            }
            if self.finished() {
                return Err(Refused::Conflict(
                    "the study is over: every episode has been played".to_string(),
                ));
            }
            return Err(Refused::Conflict(format!(
                "step {} of episode {} is not the next one: episode {} is at step {}",
                req.t,
                req.episode.unwrap_or(self.episode),
                self.episode,
                self.live.stepper.t()
            )));
        }
        if let StepMode::Tick { tick_ms } = ctx.study.step
            && let Some(prev) = self.last_step
            && now.saturating_duration_since(prev) < Duration::from_millis(u64::from(tick_ms) / 2)
        {
            return Err(Refused::TooFast(format!(
                "the world steps every {tick_ms} ms: this step came too soon after the last"
            )));
        }
        let c = &ctx.conditions[self.live.condition];
        let live = &mut self.live;
        let x = recorded_x(c, live.stepper.world());
        live.input.set(req.action);
        let robot = live.stepper.policy_action(&*c.policy);
        let out = live
            .stepper
            .step(robot)
            .map_err(|e| Refused::Failed(e.to_string()))?;
        let t = live.stepper.t() - 1;
        let done = live.stepper.finished();
        let events = event_keys(out.events);
        let row = StepRow {
            number: self.number,
            episode: self.episode as u64,
            t,
            x,
            human: req.action,
            robot: Action::from_index(robot),
            events: events.clone(),
            reward: out.reward,
            received_ms: now_ms,
            response: String::new(),
        };
        let mut ops = Vec::with_capacity(3);
        if done {
            ops.push(Op::Finish {
                number: self.number,
                episode: self.episode as u64,
                finished_ms: now_ms,
                completed: live.stepper.completed(),
                steps: live.stepper.t(),
                total_return: live.stepper.metrics().total_return,
                end_x: recorded_x(c, live.stepper.world()),
            });
        }
        let state = self.changing_state(ctx);
        let mut response = json!({
            "state": state,
            "robot_action": Action::from_index(robot).name(),
            "human_action": req.action.name(),
            "events": events,
            "reward": out.reward,
            "done": done,
        });
        if c.spec.show_belief {
            response["belief"] = response["state"]["belief"].clone();
        }
        let response = response.to_string();
        ops.insert(
            0,
            Op::Step(StepRow {
                response: response.clone(),
                ..row
            }),
        );
        self.last = Some(Last {
            episode: self.episode,
            t,
            response: response.clone(),
        });
        self.last_step = Some(now);
        if done && self.episode + 1 < self.plan.len() {
            self.episode += 1;
            self.live = live_or_fail(ctx, &self.plan, self.number, self.episode, now_ms)?;
            ops.push(self.episode_op(ctx));
        }
        Ok(Stepped::New { response, ops })
    }

    /// The session of a participant as the database holds it: every stored step replayed
    /// (the robot's stored actions, not planned again), each x checked against the stored
    /// one, so that a database and a study that disagree are refused.
    pub fn resume(saved: &SavedParticipant, ctx: &Context<'_>) -> Result<Session> {
        let who = || {
            format!(
                "participant {} (number {})",
                saved.participant, saved.number
            )
        };
        let plan = saved
            .plan
            .iter()
            .map(|name| {
                ctx.conditions
                    .iter()
                    .position(|c| &c.spec.name == name)
                    .ok_or_else(|| {
                        Error::failure(format!(
                            "{}: the database's condition {name} is not in the study",
                            who()
                        ))
                    })
            })
            .collect::<Result<Vec<usize>>>()?;
        let Some(first) = saved.episodes.first() else {
            return Err(Error::failure(format!("{}: no episode was begun", who())));
        };
        let mut session = Session {
            number: saved.number,
            participant: saved.participant.clone(),
            id: saved.session.clone(),
            live: live(ctx, &plan, saved.number, 0, first.started_ms)?,
            plan,
            episode: 0,
            last: None,
            bucket: Bucket::new(ctx.study.rate_limit, Instant::now()),
            last_step: None,
        };
        for (i, ep) in saved.episodes.iter().enumerate() {
            if ep.episode as usize != i || i >= session.plan.len() {
                return Err(Error::failure(format!(
                    "{}: the database's episodes are not 0, 1, 2, ... within the plan",
                    who()
                )));
            }
            if i > 0 {
                session.episode = i;
                session.live = live(ctx, &session.plan, saved.number, i, ep.started_ms)?;
            }
            for (t, step) in ep.steps.iter().enumerate() {
                let live = &mut session.live;
                let x = recorded_x(&ctx.conditions[live.condition], live.stepper.world());
                if step.t as usize != t || x != step.x || live.stepper.finished() {
                    return Err(Error::failure(format!(
                        "{}: step {t} of episode {i} in the database does not follow from the \
                         study's scenario (was a scenario file changed?)",
                        who()
                    )));
                }
                live.input.set(step.human);
                live.stepper
                    .step(step.robot.index())
                    .map_err(|e| Error::failure(format!("{}: {e}", who())))?;
                session.last = Some(Last {
                    episode: i,
                    t: step.t,
                    response: step.response.clone(),
                });
            }
            if ep.finished != session.live.stepper.finished() {
                return Err(Error::failure(format!(
                    "{}: episode {i} is {} in the database but not when replayed",
                    who(),
                    if ep.finished { "over" } else { "in play" }
                )));
            }
        }
        Ok(session)
    }
}

/// The index of episode `episode` of participant `number` among the study seed's streams:
/// participant 0's episodes are 0, 1, ..., as `tandem simulate --seed S` numbers its own.
fn seed_index(number: u64, per_participant: usize, episode: usize) -> u64 {
    number
        .saturating_mul(per_participant as u64)
        .saturating_add(episode as u64)
}

/// Episode `episode` of the plan, begun.
fn live(
    ctx: &Context<'_>,
    plan: &[usize],
    number: u64,
    episode: usize,
    started_ms: u64,
) -> Result<Live> {
    let condition = plan[episode];
    let c = &ctx.conditions[condition];
    let (world, input) = c.world();
    let stepper = Stepper::start(
        world,
        ctx.study.seed,
        seed_index(number, plan.len(), episode),
        c.horizon,
    )
    .map_err(|e| Error::failure(format!("cannot start an episode of {}: {e}", c.spec.name)))?;
    Ok(Live {
        condition,
        stepper,
        input,
        started_ms,
    })
}

fn live_or_fail(
    ctx: &Context<'_>,
    plan: &[usize],
    number: u64,
    episode: usize,
    started_ms: u64,
) -> std::result::Result<Live, Refused> {
    live(ctx, plan, number, episode, started_ms).map_err(|e| Refused::Failed(e.message))
}
