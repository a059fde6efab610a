//! An episode stepped from outside, one step at a time: the simulation loop's body, which
//! [`crate::run_episode_until`] drives in a loop with the policy's actions, and which a
//! studio session (a person plays the human) or a Gymnasium environment (a learner plays the
//! robot) drives with actions of their own. It draws from episode i's two streams exactly
//! as the loop does, so a stepper given the policy's actions is the loop, step for step.

use rand_chacha::ChaCha8Rng;
use tandem_pomdp::{Belief, BeliefError, Policy};

use crate::world::{Outcome, World};
use crate::{EpisodeMetrics, SimError, episode_rngs};

/// An episode in progress over a world it owns (a `&mut` world too: see the blanket
/// `World for &mut W`).
pub struct Stepper<W: World> {
    world: W,
    belief: Belief,
    /// The belief before the last step, whose buffers the next update reuses.
    spare: Belief,
    world_rng: ChaCha8Rng,
    robot_rng: ChaCha8Rng,
    gamma: f64,
    discount_t: f64,
    t: u32,
    horizon: u32,
    done: bool,
    metrics: EpisodeMetrics,
}

impl<W: World> Stepper<W> {
    /// Starts episode `index` of the batch seeded `seed` in `world`, cut off after
    /// `horizon` steps.
    pub fn start(mut world: W, seed: u64, index: u64, horizon: u32) -> Result<Self, SimError> {
        let (mut world_rng, robot_rng) = episode_rngs(seed, index);
        let start = world.reset(&mut world_rng)?;
        let gamma = world.discount();
        let spare = Belief::from_raw(start.observed, Vec::new());
        Ok(Stepper {
            world,
            belief: start.belief,
            spare,
            world_rng,
            robot_rng,
            gamma,
            discount_t: 1.0,
            t: 0,
            horizon,
            done: false,
            metrics: EpisodeMetrics::default(),
        })
    }

    /// The robot's belief now.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }

    /// The world.
    pub fn world(&self) -> &W {
        &self.world
    }

    /// The world, to drive its human (a driven human's input) between steps.
    pub fn world_mut(&mut self) -> &mut W {
        &mut self.world
    }

    /// Steps taken so far.
    pub fn t(&self) -> u32 {
        self.t
    }

    /// The cut-off.
    pub fn horizon(&self) -> u32 {
        self.horizon
    }

    /// Whether the mission is complete (every object boxed).
    pub fn completed(&self) -> bool {
        self.done
    }

    /// Whether the episode is over: complete, or cut off at the horizon.
    pub fn finished(&self) -> bool {
        self.done || self.t >= self.horizon
    }

    /// The episode's metrics so far (its `type_posterior` once it is finished).
    pub fn metrics(&self) -> &EpisodeMetrics {
        &self.metrics
    }

    /// The policy's action at the belief now, drawn from the episode's robot stream (as the
    /// loop draws it).
    pub fn policy_action(&mut self, policy: &dyn Policy) -> usize {
        policy.action(&self.belief, &mut self.robot_rng)
    }

    /// The robot's stream, for a robot other than a [`Policy`] that draws numbers.
    pub fn robot_rng(&mut self) -> &mut ChaCha8Rng {
        &mut self.robot_rng
    }

    /// Takes one step with the robot's `action`: the world steps (its human acts), the
    /// metrics record it, the belief is updated from what the robot saw (restarted from the
    /// world's fallback, counted as a belief reset, when its model deems the step
    /// impossible). A finished episode takes no more steps.
    pub fn step(&mut self, action: usize) -> Result<Outcome, SimError> {
        if self.finished() {
            return Err(SimError::Finished);
        }
        let out = self.world.step(action, &mut self.world_rng)?;
        self.metrics
            .record(self.t, self.discount_t, out.reward, out.events);
        self.discount_t *= self.gamma;
        match self
            .world
            .update(&self.belief, action, &out, &mut self.spare)
        {
            Ok(_) => std::mem::swap(&mut self.belief, &mut self.spare),
            Err(BeliefError::ImpossibleObservation { .. }) => {
                self.metrics.belief_resets += 1;
                self.belief = self.world.fallback_belief(out.observed);
            }
            Err(e) => return Err(e.into()),
        }
        self.t += 1;
        self.done = out.done;
        if self.finished() {
            self.metrics.type_posterior = self.world.type_posterior(&self.belief);
        }
        Ok(out)
    }

    /// The world, the belief and the metrics, the episode being over or abandoned.
    pub fn into_parts(self) -> (W, Belief, EpisodeMetrics) {
        (self.world, self.belief, self.metrics)
    }
}
