//! POMCP (Silver & Veness 2010): an online Monte-Carlo tree search planner with a particle
//! belief, on any [`OnlineModel`], usable as a policy wherever a [`Policy`] is.
//!
//! At every [`Policy::action`] call it plans from scratch, from the exact belief it is given:
//! it draws `particles` states from that belief (the root's particle belief), and runs
//! `simulations` simulations, simulation i starting from particle `i mod particles`. A
//! simulation descends the tree of histories (nodes keyed by the outcome (x', z) seen after
//! each action), choosing actions by UCB1, `argmax_a Q(h, a) + c √(ln N(h) / N(h, a))` with
//! untried actions first (in action order), and sampling each step with the model's
//! particle step; at the first node not yet in the tree it adds the node and estimates its
//! value by a rollout of at most `rollout_depth` steps. Simulations end after `max_depth`
//! steps from the root, or in an absorbing state (every action leads back with probability
//! 1 and reward 0). Returns are discounted and averaged into Q(h, a).
//!
//! **The model's knowledge** ([`Rollout::Model`], the default) replaces what POMCP would
//! otherwise sample blindly: rollouts take the model's action at each sampled state
//! ([`OnlineModel::particle_action`]) and count the model's value where they stop
//! ([`OnlineModel::particle_value`]; with `rollout_depth` 0, the default, a new node is
//! valued by it at once); and each node keeps its exact belief (the posterior of its
//! outcome, [`OnlineModel::outcomes`]), so the reward of an action there is its exact
//! expectation rather than a sample. On a `.pomdp` model the values and actions come from
//! the best blind policy (tandem-solvers' explicit model): the value of repeating the best
//! action forever, a real policy's value, never misleading about information. In Tiger a
//! door's sampled reward is +10 or -100; its expectation at the belief removes the noise
//! that made the search listen on at beliefs where opening is right.
//!
//! The paper's uniform random rollouts remain ([`Rollout::Uniform`], to full depth unless
//! told otherwise), but where random actions are much worse than the tree's (in Tiger they
//! open a door two times in three, about -30 per step) long random rollouts drown the value
//! of the histories the tree has explored less, and the search keeps choosing the action
//! whose subtree it explored most: `tandem solve tiger.95.POMDP --solver pomcp
//! --simulations 10000` then `simulate --horizon 20` averaged -46.7 with them. With the
//! model's knowledge, 1,000 simulations a step average 11.23 [10.72, 11.75] over 20 steps
//! and 10,000 episodes (`cargo xtask compare-online`), 94.6% of the optimum's 11.88.
//!
//! The exploration constant c defaults (in [`PomcpConfig::for_online`]) to a tenth of the
//! range of the model's immediate rewards, `(max R - min R) / 10` ([`EXPLORATION_SHARE`],
//! the same share as `belief-tree`'s relative constant):
//! the scale of the value differences UCB1 must weigh once rewards are exact expectations
//! (Silver & Veness set c to the range of returns seen). The action is the visited one with
//! the best Q (the first within 1e-9 of the best); the value estimate is that Q.
//!
//! Every random number comes from the RNG passed in (a local ChaCha generator is seeded from
//! its first draw), so a fixed seed gives a fixed plan.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::online::{Particle, SparseBelief, sparse_entries};
use tandem_pomdp::{Belief, Momdp, OnlineModel, Policy, first_best, uniform_index};

use crate::core::budget::{Budget, Stop};
use crate::core::memory::vec_bytes;
use crate::error::SolverError;
use crate::online::explicit::ExplicitModel;

/// What POMCP knows of the model beyond its particle step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Rollout {
    /// The model's knowledge: a node's reward is the exact expected reward at the node's
    /// belief (each node keeps its exact posterior, [`OnlineModel::outcomes`]), and a
    /// rollout takes the model's action at each sampled state and counts the model's value
    /// where it stops ([`OnlineModel::particle_action`], [`OnlineModel::particle_value`]).
    Model,
    /// Sampled rewards, uniform random actions, and 0 where a rollout stops: the paper's
    /// POMCP.
    Uniform,
}

impl std::fmt::Display for Rollout {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Rollout::Model => "model",
            Rollout::Uniform => "uniform",
        })
    }
}

/// POMCP's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PomcpConfig {
    /// Simulations per decision.
    pub simulations: u32,
    /// States drawn from the belief at the root.
    pub particles: u32,
    /// Steps a simulation (tree descent and rollout together) takes at most.
    pub max_depth: u32,
    /// Steps a rollout takes at most beyond the node it starts from (within `max_depth`).
    pub rollout_depth: u32,
    /// How a rollout acts and what it counts after its last step.
    pub rollout: Rollout,
    /// The UCB1 exploration constant c.
    pub exploration: f64,
}

impl PomcpConfig {
    /// The settings of [`PomcpConfig::for_online`] on an explicit model.
    pub fn for_model(model: &Momdp, simulations: u32) -> Self {
        let g = model.discount();
        let (lo, hi) = model.reward_range();
        PomcpConfig::defaults(g, lo, hi, simulations)
    }

    /// `simulations` simulations, as many particles, depth until γ^t falls below 0.01 (at
    /// most 1000; 100 for an undiscounted model), the model's rollouts valued at once
    /// (`rollout_depth` 0; on an undiscounted model, which has no bounds, uniform rollouts to
    /// full depth), and c a tenth of the range of immediate rewards
    /// ([`EXPLORATION_SHARE`]).
    pub fn for_online(model: &dyn OnlineModel, simulations: u32) -> Self {
        let (lo, hi) = model.reward_range();
        PomcpConfig::defaults(model.discount(), lo, hi, simulations)
    }

    fn defaults(g: f64, lo: f64, hi: f64, simulations: u32) -> Self {
        let max_depth = if g < 1.0 && g > 0.0 {
            ((0.01f64).ln() / g.ln()).ceil().clamp(1.0, 1000.0) as u32
        } else if g == 0.0 {
            1
        } else {
            100
        };
        let (rollout, rollout_depth) = if g < 1.0 {
            (Rollout::Model, 0)
        } else {
            (Rollout::Uniform, max_depth)
        };
        PomcpConfig {
            simulations,
            particles: simulations.max(1),
            max_depth,
            rollout_depth,
            rollout,
            exploration: (EXPLORATION_SHARE * (hi - lo)).max(1e-9),
        }
    }

    /// Why these settings are unusable, if they are.
    pub fn check(&self) -> Result<(), SolverError> {
        let bad = |name, reason: &str| {
            Err(SolverError::InvalidParameter {
                name,
                reason: reason.to_string(),
            })
        };
        if self.simulations == 0 {
            return bad(
                "simulations",
                "POMCP needs at least one simulation per decision",
            );
        }
        if self.particles == 0 {
            return bad("particles", "POMCP needs at least one particle");
        }
        if self.particles > POMCP_MAX_PARTICLES {
            return bad(
                "particles",
                "at most 2^24 particles (they are allocated per decision)",
            );
        }
        if self.max_depth == 0 {
            return bad("depth", "a simulation must take at least one step");
        }
        if self.max_depth > POMCP_MAX_DEPTH {
            return bad("depth", "a simulation takes at most 2^20 steps");
        }
        if !(self.exploration.is_finite() && self.exploration >= 0.0) {
            return bad(
                "exploration",
                "the exploration constant must be a finite number at least 0",
            );
        }
        Ok(())
    }
}

const NONE: u32 = u32::MAX;

/// The default exploration constant as a share of the range of immediate rewards. With the
/// model's knowledge ([`Rollout::Model`]) a node's reward is its exact expectation, so
/// returns vary far less than the rewards do, and the whole range explores too much: on
/// Tiger at 1,000 simulations a step, over 20 steps and the same 10,000 episodes (`tandem
/// simulate --seed 20`, as `cargo xtask compare-online` runs it), c = 27.5 (a quarter)
/// averages 10.49 [10.01, 10.97] and c = 11 (this share) 11.23 [10.72, 11.75]; over 3,000
/// episodes c = 110 (the range) averages -0.5, c = 55 10.0, c = 3 7.2 (it stops exploring
/// listening); the optimum is 11.88.
pub const EXPLORATION_SHARE: f64 = 0.1;

/// The most particles a decision draws (a policy file asking for more is refused, so that no
/// file can make a decision allocate without bound).
pub const POMCP_MAX_PARTICLES: u32 = 1 << 24;

/// The deepest a simulation goes.
pub const POMCP_MAX_DEPTH: u32 = 1 << 20;

/// A history node: its visit count and its action nodes (`actions` consecutive, or `NONE`).
#[derive(Clone, Copy, Debug)]
struct HistoryNode {
    visits: u32,
    first_action: u32,
    /// Its exact belief (for the model's leaf values) is `observed` and the entries
    /// `idx/p[entries..entries + len]`, or `len == NONE` if it has none.
    observed: usize,
    entries: u32,
    len: u32,
}

/// An action node: N(h, a), Q(h, a) and the list of its children.
#[derive(Clone, Copy, Debug)]
struct ActionNode {
    visits: u32,
    value: f64,
    first_child: u32,
    /// R(b_h, a) from the node's exact belief, once computed (NaN before, or without one).
    reward: f64,
}

/// A child of an action node: the outcome (x', z) and the history node it leads to.
#[derive(Clone, Copy, Debug)]
struct Link {
    observed: usize,
    observation: u32,
    node: u32,
    next: u32,
}

/// The search tree of one decision.
#[derive(Debug, Default)]
struct Tree {
    histories: Vec<HistoryNode>,
    actions: Vec<ActionNode>,
    links: Vec<Link>,
    idx: Vec<u32>,
    p: Vec<f64>,
}

impl Tree {
    fn heap_bytes(&self) -> usize {
        vec_bytes(&self.histories)
            + vec_bytes(&self.actions)
            + vec_bytes(&self.links)
            + vec_bytes(&self.idx)
            + vec_bytes(&self.p)
    }

    fn add_history(&mut self) -> u32 {
        self.histories.push(HistoryNode {
            visits: 0,
            first_action: NONE,
            observed: 0,
            entries: 0,
            len: NONE,
        });
        (self.histories.len() - 1) as u32
    }

    /// Gives node `h` the belief `b`.
    fn set_belief(&mut self, h: u32, b: SparseBelief<'_>) {
        let node = &mut self.histories[h as usize];
        node.observed = b.observed;
        node.entries = self.idx.len() as u32;
        node.len = b.idx.len() as u32;
        self.idx.extend_from_slice(b.idx);
        self.p.extend_from_slice(b.p);
    }

    /// The belief of node `h`, if it has one.
    fn belief(&self, h: u32) -> Option<SparseBelief<'_>> {
        let node = &self.histories[h as usize];
        (node.len != NONE).then(|| {
            let r = node.entries as usize..(node.entries + node.len) as usize;
            SparseBelief {
                observed: node.observed,
                idx: &self.idx[r.clone()],
                p: &self.p[r],
            }
        })
    }

    fn expand(&mut self, h: u32, n_a: usize) {
        self.histories[h as usize].first_action = self.actions.len() as u32;
        for _ in 0..n_a {
            self.actions.push(ActionNode {
                visits: 0,
                value: 0.0,
                first_child: NONE,
                reward: f64::NAN,
            });
        }
    }

    /// The child of action node `an` for outcome (x', z), made if new; whether it is new.
    fn child(&mut self, an: u32, observed: usize, observation: u32) -> (u32, bool) {
        let mut l = self.actions[an as usize].first_child;
        while l != NONE {
            let link = self.links[l as usize];
            if link.observed == observed && link.observation == observation {
                return (link.node, false);
            }
            l = link.next;
        }
        let node = self.add_history();
        self.links.push(Link {
            observed,
            observation,
            node,
            next: self.actions[an as usize].first_child,
        });
        self.actions[an as usize].first_child = (self.links.len() - 1) as u32;
        (node, true)
    }
}

/// What one planning call found at the root.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The chosen action.
    pub action: usize,
    /// Its Q estimate: the value estimate at the belief.
    pub value: f64,
    /// Q(root, a) of every action (0 for an action never tried).
    pub q: Vec<f64>,
    /// N(root, a) of every action.
    pub visits: Vec<u32>,
}

/// Simulations between two looks at the budget while planning.
const BUDGET_EVERY: u32 = 256;

/// The POMCP planner as a policy; see the module documentation.
///
/// A decision plans within the policy's budget ([`PomcpPolicy::with_budget`]; unlimited by
/// default): once its interrupt flag is set, its deadline passes or the tree reaches its
/// memory limit, the decision stops simulating and acts on the tree it has (so Ctrl-C during
/// a long decision is seen within a fraction of a second). A decision that stopped early
/// depends on timing, so it is not reproducible; one within its budget is.
#[derive(Clone, Debug)]
pub struct PomcpPolicy {
    model: Arc<dyn OnlineModel>,
    config: PomcpConfig,
    budget: Budget,
}

impl PomcpPolicy {
    /// A planner on an explicit model with these settings (checked); the model's bounds,
    /// which its rollouts use, are computed here.
    pub fn new(model: Arc<Momdp>, config: PomcpConfig) -> Result<Self, SolverError> {
        config.check()?;
        let explicit = ExplicitModel::new(model, &Budget::unlimited())?;
        PomcpPolicy::on(Arc::new(explicit), config)
    }

    /// A planner on any online model with these settings (checked).
    pub fn on(model: Arc<dyn OnlineModel>, config: PomcpConfig) -> Result<Self, SolverError> {
        config.check()?;
        Ok(PomcpPolicy {
            model,
            config,
            budget: Budget::unlimited(),
        })
    }

    /// The same planner, every decision of which stops early when `budget` says stop.
    pub fn with_budget(mut self, budget: Budget) -> Self {
        self.budget = budget;
        self
    }

    /// The settings.
    pub fn config(&self) -> &PomcpConfig {
        &self.config
    }

    /// The model it plans on.
    pub fn model(&self) -> &Arc<dyn OnlineModel> {
        &self.model
    }

    /// Plans from `belief`, drawing every random number from `rng`, within the policy's
    /// budget.
    pub fn plan(&self, belief: &Belief, rng: &mut dyn Rng) -> Plan {
        self.plan_within(belief, rng, &self.budget).0
    }

    /// Plans from `belief` within `budget`: the plan, and why it stopped before its
    /// simulations were done, if it did.
    pub fn plan_within(
        &self,
        belief: &Belief,
        rng: &mut dyn Rng,
        budget: &Budget,
    ) -> (Plan, Option<Stop>) {
        let model = &*self.model;
        let n_a = model.num_actions();
        let mut rng = ChaCha8Rng::seed_from_u64(rng.next_u64());
        // The particles are the one allocation of a decision that its settings size: it is
        // checked against the memory limit before it is made.
        let particle_bytes = self.config.particles as usize * std::mem::size_of::<Particle>();
        if budget.over_memory(particle_bytes) {
            let unplanned = Plan {
                action: 0,
                value: 0.0,
                q: vec![0.0; n_a],
                visits: vec![0; n_a],
            };
            return (unplanned, Some(Stop::MemoryLimit));
        }
        // The root's particles, drawn from the exact belief.
        let (mut idx, mut p) = (Vec::new(), Vec::new());
        sparse_entries(belief.probs(), &mut idx, &mut p);
        let root_belief = SparseBelief {
            observed: belief.observed(),
            idx: &idx,
            p: &p,
        };
        let particles: Vec<Particle> = (0..self.config.particles)
            .map(|_| model.sample_particle(root_belief, &mut rng))
            .collect();
        let mut tree = Tree::default();
        let root = tree.add_history();
        tree.expand(root, n_a);
        let beliefs = self.config.rollout == Rollout::Model;
        if beliefs {
            tree.set_belief(root, root_belief);
        }
        let mut outcomes = tandem_pomdp::Outcomes::new();
        let mut path: Vec<(u32, u32, f64)> = Vec::with_capacity(self.config.max_depth as usize);
        let mut stopped = None;
        for i in 0..self.config.simulations {
            if i % BUDGET_EVERY == BUDGET_EVERY - 1 {
                stopped = budget.stop_holding(tree.heap_bytes() + vec_bytes(&particles));
                if stopped.is_some() {
                    break;
                }
            }
            let s = particles[i as usize % particles.len()];
            self.simulate(&mut tree, root, s, &mut path, &mut rng, &mut outcomes);
        }
        let first_action = tree.histories[root as usize].first_action as usize;
        let stats = &tree.actions[first_action..first_action + n_a];
        let visits: Vec<u32> = stats.iter().map(|a| a.visits).collect();
        let q: Vec<f64> = stats.iter().map(|a| a.value).collect();
        let masked: Vec<f64> = stats
            .iter()
            .map(|a| {
                if a.visits > 0 {
                    a.value
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect();
        let action = first_best(&masked).unwrap_or(0);
        (
            Plan {
                action,
                value: q[action],
                q,
                visits,
            },
            stopped,
        )
    }

    /// One simulation from state `s` at history `root`.
    fn simulate(
        &self,
        tree: &mut Tree,
        root: u32,
        mut s: Particle,
        path: &mut Vec<(u32, u32, f64)>,
        rng: &mut ChaCha8Rng,
        outcomes: &mut tandem_pomdp::Outcomes,
    ) {
        let model = &*self.model;
        let n_a = model.num_actions();
        let gamma = model.discount();
        let c = self.config.exploration;
        let beliefs = self.config.rollout == Rollout::Model;
        path.clear();
        let mut h = root;
        let mut depth = 0;
        let tail = loop {
            if depth >= self.config.max_depth || model.particle_is_terminal(s) {
                break 0.0;
            }
            if tree.histories[h as usize].first_action == NONE {
                tree.expand(h, n_a);
                break self.rollout(s, depth, rng);
            }
            let first = tree.histories[h as usize].first_action as usize;
            let n_h = tree.histories[h as usize].visits;
            let a = ucb(&tree.actions[first..first + n_a], n_h, c);
            let step = model.step_particle(s, a, rng);
            let an = (first + a) as u32;
            let mut reward = step.reward;
            if beliefs {
                if tree.actions[an as usize].reward.is_nan()
                    && let Some(b) = tree.belief(h)
                {
                    model.outcomes(b, a, outcomes);
                    tree.actions[an as usize].reward = outcomes.expected_reward();
                }
                if !tree.actions[an as usize].reward.is_nan() {
                    reward = tree.actions[an as usize].reward;
                }
            }
            path.push((h, an, reward));
            let (child, new) = tree.child(an, step.next.observed, step.observation);
            if beliefs
                && new
                && let Some(b) = tree.belief(h)
            {
                // The new node's exact belief: the posterior of the outcome it stands for.
                model.outcomes(b, a, outcomes);
                if let Some(k) = (0..outcomes.len()).find(|&k| {
                    outcomes.belief(k).observed == step.next.observed
                        && outcomes.observation(k) == step.observation
                }) {
                    tree.set_belief(child, outcomes.belief(k));
                }
            }
            h = child;
            s = step.next;
            depth += 1;
        };
        let mut g = tail;
        for &(h, an, r) in path.iter().rev() {
            g = r + gamma * g;
            tree.histories[h as usize].visits += 1;
            let node = &mut tree.actions[an as usize];
            node.visits += 1;
            node.value += (g - node.value) / node.visits as f64;
        }
    }

    /// The discounted return of a rollout from `s`, `depth` steps in: the model's actions
    /// and its value at the end, or uniform random actions and 0 at the end.
    fn rollout(&self, mut s: Particle, mut depth: u32, rng: &mut ChaCha8Rng) -> f64 {
        let model = &*self.model;
        let n_a = model.num_actions();
        let gamma = model.discount();
        let (mut g, mut discount) = (0.0, 1.0);
        let end = self
            .config
            .max_depth
            .min(depth.saturating_add(self.config.rollout_depth));
        while depth < end {
            if model.particle_is_terminal(s) {
                return g;
            }
            let a = match self.config.rollout {
                Rollout::Model => model.particle_action(s),
                Rollout::Uniform => uniform_index(rng, n_a),
            };
            let step = model.step_particle(s, a, rng);
            g += discount * step.reward;
            discount *= gamma;
            s = step.next;
            depth += 1;
        }
        match self.config.rollout {
            Rollout::Model if !model.particle_is_terminal(s) && depth < self.config.max_depth => {
                g + discount * model.particle_value(s)
            }
            _ => g,
        }
    }
}

/// UCB1's choice among `actions` of a node visited `n` times: the first untried action, or
/// the first maximising `Q + c √(ln n / n_a)`.
fn ucb(actions: &[ActionNode], n: u32, c: f64) -> usize {
    if let Some(a) = actions.iter().position(|a| a.visits == 0) {
        return a;
    }
    let ln_n = (n.max(1) as f64).ln();
    let mut best = 0;
    let mut best_v = f64::NEG_INFINITY;
    for (a, node) in actions.iter().enumerate() {
        let v = node.value + c * (ln_n / node.visits as f64).sqrt();
        if v > best_v {
            best_v = v;
            best = a;
        }
    }
    best
}

impl Policy for PomcpPolicy {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        self.plan(belief, rng).action
    }
}

/// POMCP's "solve": it has no offline work. It checks the settings and estimates the value at
/// b0 by planning at each initial belief (weighted by its probability) with a generator
/// seeded by `seed`, within `budget`; the planner itself is the policy. The stop, if the
/// budget cut the estimate short.
pub(crate) fn estimate_b0(
    model: Arc<dyn OnlineModel>,
    config: PomcpConfig,
    seed: u64,
    budget: &Budget,
) -> Result<(PomcpPolicy, f64, Option<Stop>), SolverError> {
    let policy = PomcpPolicy::on(Arc::clone(&model), config)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut value = 0.0;
    let mut stopped = None;
    for (w, b) in model.initial_beliefs() {
        let (plan, stop) = policy.plan_within(&b, &mut rng, budget);
        value += w * plan.value;
        if stop.is_some() {
            stopped = stop;
            break;
        }
    }
    Ok((policy, value, stopped))
}
