//! `belief-tree`: a belief-tree search with exact branching and Bellman backups, planning at
//! every decision on any [`OnlineModel`], behind the [`Policy`] trait.
//!
//! The tree's nodes are beliefs (x, b(y)); an action node lists every outcome (x', z) of the
//! action with its exact probability and posterior ([`OnlineModel::outcomes`]), so the tree
//! never samples what it can enumerate: in the arranging-objects domain an action has at
//! most five outcomes (one per human move), and the hidden part is small. This is
//! trial-based heuristic tree search with dynamic-programming backups (DP-UCT, Keller &
//! Helmert 2013) on the belief MDP:
//!
//! - **Expansion.** A new node is expanded at once: for every action, its outcomes become
//!   child nodes valued by the model's heuristic ([`OnlineModel::leaf_value`]; 0 for a
//!   terminal belief), so Q(b, a) = R(b, a) + γ Σ_o P(o) V(b_o) is known for every action
//!   from the first visit, and V(b) = max_a Q(b, a).
//! - **Trials.** From the root, an action is chosen by UCB1 on the backed-up Q,
//!   `Q(b, a) + c √(ln(N(b) + 1) / (N(b, a) + 1))`, and an outcome by its probability: the
//!   non-terminal outcome furthest below its share of the action's visits,
//!   `argmax_o P(o) (N(b, a) + 1) - N(b_o)` (so visits follow probabilities without drawing
//!   a random number). A trial ends at a node it expands, at the depth limit, or where every
//!   outcome is terminal.
//! - **Backups.** Along the trial's path, bottom-up, Q(b, a) and then V(b) are recomputed
//!   exactly from the children: no Monte-Carlo averaging, so one trial already corrects
//!   every value above it.
//! - **The decision** is the action of largest Q at the root (the first within 1e-9 of the
//!   best); the value estimate is that Q.
//!
//! A decision is deterministic for a budget of simulations (trials): nothing is drawn at
//! random, unless rollouts are asked for ([`OnlineConfig::rollout_depth`], off by default),
//! which then draw from the RNG the decision is handed. A time budget
//! ([`DecisionBudget::Time`]) stops at the deadline, so its decisions depend on the
//! machine's speed and are not reproducible.
//!
//! Memory: the tree lives in flat arrays, grown by doubling; before any growth the bytes
//! the tree would then hold are checked against [`OnlineConfig::max_tree_bytes`] and the
//! budget's memory limit, and a decision that would exceed either stops and acts on the
//! tree it has.

use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::Rng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::online::{Outcomes, SparseBelief, sparse_entries};
use tandem_pomdp::{Belief, OnlineModel, Policy, first_best, unit_f64};

use crate::core::budget::{Budget, Stop};
use crate::error::SolverError;

/// What one decision may spend.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DecisionBudget {
    /// This many trials from the root: the same plan for the same belief, on any machine.
    Simulations(u32),
    /// Trials until this many milliseconds have passed: anytime, and not reproducible
    /// (how far a decision gets depends on the machine and its load).
    Time {
        /// Milliseconds per decision.
        millis: u64,
    },
}

impl std::fmt::Display for DecisionBudget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DecisionBudget::Simulations(n) => write!(f, "{n} simulations per step"),
            DecisionBudget::Time { millis } => write!(f, "{millis} ms per step"),
        }
    }
}

/// The settings of `belief-tree`, as policy files store them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OnlineConfig {
    /// What a decision may spend.
    pub budget: DecisionBudget,
    /// The deepest a trial goes below the root [default: until γ^d < 0.01, at most 1000].
    pub max_depth: Option<u32>,
    /// The UCB1 exploration constant, as a fraction of the range of the model's immediate
    /// rewards (the scale of the value differences the search weighs).
    pub exploration: f64,
    /// Steps of a rollout from each new leaf (the model's default action, outcomes drawn by
    /// their probabilities) before its heuristic value is taken; 0 takes the heuristic value
    /// at the leaf itself.
    pub rollout_depth: u32,
    /// The most bytes one decision's tree may hold.
    pub max_tree_bytes: u64,
}

/// The default exploration constant, relative to the reward range: small, because backups
/// are exact and leaves carry a heuristic value, so the search needs little forcing to
/// look at an action again.
pub const ONLINE_DEFAULT_EXPLORATION: f64 = 0.1;

/// The default ceiling on one decision's tree: 256 MiB.
pub const ONLINE_DEFAULT_TREE_BYTES: u64 = 256 << 20;

/// The deepest a trial may be configured to go.
pub const ONLINE_MAX_DEPTH: u32 = 1 << 16;

impl OnlineConfig {
    /// The defaults, with this budget.
    pub fn new(budget: DecisionBudget) -> OnlineConfig {
        OnlineConfig {
            budget,
            max_depth: None,
            exploration: ONLINE_DEFAULT_EXPLORATION,
            rollout_depth: 0,
            max_tree_bytes: ONLINE_DEFAULT_TREE_BYTES,
        }
    }

    /// `n` simulations per decision, every other setting by default.
    pub fn simulations(n: u32) -> OnlineConfig {
        OnlineConfig::new(DecisionBudget::Simulations(n))
    }

    /// Why these settings are unusable, if they are.
    pub fn check(&self) -> Result<(), SolverError> {
        let bad = |name, reason: &str| {
            Err(SolverError::InvalidParameter {
                name,
                reason: reason.to_string(),
            })
        };
        match self.budget {
            DecisionBudget::Simulations(0) => {
                return bad(
                    "simulations",
                    "the online planner needs at least one simulation per decision",
                );
            }
            DecisionBudget::Time { millis: 0 } => {
                return bad(
                    "time per step",
                    "the online planner needs at least 1 ms per decision",
                );
            }
            _ => {}
        }
        if let Some(d) = self.max_depth
            && !(1..=ONLINE_MAX_DEPTH).contains(&d)
        {
            return bad("depth", "a trial goes 1 to 65,536 steps deep");
        }
        if self.rollout_depth > ONLINE_MAX_DEPTH {
            return bad("rollout depth", "a rollout takes at most 65,536 steps");
        }
        if !(self.exploration.is_finite() && self.exploration >= 0.0) {
            return bad(
                "exploration",
                "the exploration constant must be a finite number at least 0",
            );
        }
        if self.max_tree_bytes < MIN_TREE_BYTES {
            return bad(
                "tree memory",
                "a decision's tree needs at least 64 kB to hold its root's children",
            );
        }
        Ok(())
    }

    /// The depth limit on a model with discount γ: the setting, or the depth at which γ^d
    /// falls below 0.01 (at most 1000; 100 for an undiscounted model).
    pub fn depth_for(&self, discount: f64) -> u32 {
        self.max_depth.unwrap_or_else(|| {
            if discount <= 0.0 {
                1
            } else if discount < 1.0 {
                ((0.01f64).ln() / discount.ln()).ceil().clamp(1.0, 1000.0) as u32
            } else {
                100
            }
        })
    }
}

/// The smallest tree ceiling accepted.
pub(crate) const MIN_TREE_BYTES: u64 = 64 << 10;

const NONE: u32 = u32::MAX;

/// A belief node.
#[derive(Clone, Copy, Debug)]
struct Node {
    observed: usize,
    /// Its entries are `idx/p[entries..entries + len]`.
    entries: u32,
    len: u32,
    /// V(b): the heuristic value until expanded, then max_a Q(b, a).
    value: f64,
    visits: u32,
    /// Its actions are `actions[first_action..first_action + n_a]`, or `NONE`.
    first_action: u32,
    terminal: bool,
}

/// An action node: R(b, a), Q(b, a), its visits and its outcomes.
#[derive(Clone, Copy, Debug)]
struct ActionNode {
    reward: f64,
    q: f64,
    visits: u32,
    /// Its outcomes are `children[first_child..first_child + children]`.
    first_child: u32,
    children: u32,
}

/// An outcome of an action node: its probability and the node it leads to.
#[derive(Clone, Copy, Debug)]
struct Child {
    prob: f64,
    node: u32,
}

/// The tree of one decision, in flat arrays.
#[derive(Debug, Default)]
struct Tree {
    nodes: Vec<Node>,
    actions: Vec<ActionNode>,
    children: Vec<Child>,
    idx: Vec<u32>,
    p: Vec<f64>,
}

/// The bytes a vector holds after room for `extra` more is made the way [`grow`] makes it.
fn grown_bytes<T>(v: &Vec<T>, extra: usize) -> usize {
    let cap = if v.len() + extra <= v.capacity() {
        v.capacity()
    } else {
        (2 * v.capacity()).max(v.len() + extra).max(16)
    };
    cap * std::mem::size_of::<T>()
}

/// Makes room for `extra` more, doubling (as [`grown_bytes`] assumed).
fn grow<T>(v: &mut Vec<T>, extra: usize) {
    if v.len() + extra > v.capacity() {
        let cap = (2 * v.capacity()).max(v.len() + extra).max(16);
        v.reserve_exact(cap - v.len());
    }
}

/// The most bytes of a finished decision's tree kept for the thread's next decision.
const KEEP_BYTES: usize = 64 << 20;

std::thread_local! {
    /// The last decision's arrays on this thread, emptied: reusing their capacity spares
    /// every decision the page faults and copies of growing new ones.
    static SPARE: std::cell::RefCell<Option<Tree>> = const { std::cell::RefCell::new(None) };
}

impl Tree {
    /// An empty tree, reusing the thread's spare arrays when they fit in `limit` bytes.
    fn reused(limit: usize) -> Tree {
        let spare = SPARE.with(|s| s.borrow_mut().take());
        match spare {
            Some(mut t) if t.bytes() <= limit => {
                t.nodes.clear();
                t.actions.clear();
                t.children.clear();
                t.idx.clear();
                t.p.clear();
                t
            }
            _ => Tree::default(),
        }
    }

    /// Keeps the arrays for the thread's next decision, if they are not too large.
    fn recycle(self) {
        if self.bytes() <= KEEP_BYTES {
            SPARE.with(|s| *s.borrow_mut() = Some(self));
        }
    }

    fn bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.actions.capacity() * std::mem::size_of::<ActionNode>()
            + self.children.capacity() * std::mem::size_of::<Child>()
            + self.idx.capacity() * 4
            + self.p.capacity() * 8
    }

    /// The bytes after adding `nodes` nodes (with `entries` belief entries), `actions` action
    /// nodes and `children` children.
    fn bytes_after(&self, nodes: usize, entries: usize, actions: usize, children: usize) -> usize {
        grown_bytes(&self.nodes, nodes)
            + grown_bytes(&self.actions, actions)
            + grown_bytes(&self.children, children)
            + grown_bytes(&self.idx, entries)
            + grown_bytes(&self.p, entries)
    }

    fn belief(&self, n: u32) -> SparseBelief<'_> {
        let node = &self.nodes[n as usize];
        let r = node.entries as usize..(node.entries + node.len) as usize;
        SparseBelief {
            observed: node.observed,
            idx: &self.idx[r.clone()],
            p: &self.p[r],
        }
    }

    fn push_node(&mut self, b: SparseBelief<'_>, value: f64, terminal: bool) -> u32 {
        grow(&mut self.nodes, 1);
        grow(&mut self.idx, b.idx.len());
        grow(&mut self.p, b.p.len());
        let entries = self.idx.len() as u32;
        self.idx.extend_from_slice(b.idx);
        self.p.extend_from_slice(b.p);
        self.nodes.push(Node {
            observed: b.observed,
            entries,
            len: b.idx.len() as u32,
            value,
            visits: 0,
            first_action: NONE,
            terminal,
        });
        (self.nodes.len() - 1) as u32
    }
}

/// What one decision found at the root.
#[derive(Clone, Debug, PartialEq)]
pub struct OnlinePlan {
    /// The chosen action.
    pub action: usize,
    /// Its Q: the value estimate at the belief.
    pub value: f64,
    /// Q(root, a) of every action.
    pub q: Vec<f64>,
    /// N(root, a) of every action: the trials that went through it.
    pub visits: Vec<u32>,
    /// The trials run.
    pub simulations: u32,
    /// The belief-space steps computed: (belief, action) pairs whose outcomes were listed,
    /// rollout steps included.
    pub steps: u64,
    /// The belief nodes of the tree.
    pub nodes: usize,
    /// The deepest node expanded, in steps below the root.
    pub depth: u32,
    /// The bytes the tree held.
    pub tree_bytes: usize,
    /// Why the decision stopped before its budget was spent, if it did.
    pub stopped: Option<Stop>,
}

/// Trials between two looks at the budget (interrupt, deadline): a trial takes microseconds,
/// so a stop is seen within a millisecond.
const BUDGET_EVERY: u32 = 16;

/// The online planner as a policy; see the module documentation.
///
/// A decision plans within its own budget ([`OnlineConfig::budget`]) and within the
/// policy's [`Budget`] ([`OnlinePolicy::with_budget`]; unlimited by default): once the
/// interrupt flag is set or the deadline passes it stops and acts on the tree it has, so
/// Ctrl-C during a decision is seen within a millisecond.
#[derive(Clone, Debug)]
pub struct OnlinePolicy {
    model: Arc<dyn OnlineModel>,
    config: OnlineConfig,
    depth: u32,
    exploration: f64,
    budget: Budget,
}

impl OnlinePolicy {
    /// A planner on `model` with these settings (checked). Refuses an undiscounted model:
    /// the heuristic values of leaves are discounted sums.
    pub fn new(model: Arc<dyn OnlineModel>, config: OnlineConfig) -> Result<Self, SolverError> {
        config.check()?;
        crate::error::check_discounted("belief-tree", model.discount())?;
        let (lo, hi) = model.reward_range();
        let range = if hi > lo { hi - lo } else { 1.0 };
        Ok(OnlinePolicy {
            depth: config.depth_for(model.discount()),
            exploration: config.exploration * range,
            model,
            config,
            budget: Budget::unlimited(),
        })
    }

    /// The same planner, every decision of which also stops when `budget` says stop.
    pub fn with_budget(mut self, budget: Budget) -> Self {
        self.budget = budget;
        self
    }

    /// The settings.
    pub fn config(&self) -> &OnlineConfig {
        &self.config
    }

    /// The model it plans on.
    pub fn model(&self) -> &Arc<dyn OnlineModel> {
        &self.model
    }

    /// The depth limit of its trials.
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// Plans from `belief` (in the model's numbering), drawing any random number from `rng`,
    /// within the policy's budget.
    pub fn plan(&self, belief: &Belief, rng: &mut dyn Rng) -> OnlinePlan {
        let (mut idx, mut p) = (Vec::new(), Vec::new());
        sparse_entries(belief.probs(), &mut idx, &mut p);
        let b = SparseBelief {
            observed: belief.observed(),
            idx: &idx,
            p: &p,
        };
        self.plan_sparse(b, rng)
    }

    /// Plans from a sparse belief; see [`OnlinePolicy::plan`].
    pub fn plan_sparse(&self, belief: SparseBelief<'_>, rng: &mut dyn Rng) -> OnlinePlan {
        Search::new(self, rng).run(belief)
    }
}

impl Policy for OnlinePolicy {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        self.plan(belief, rng).action
    }
}

/// One decision's search.
struct Search<'p, 'r> {
    policy: &'p OnlinePolicy,
    rng: &'r mut dyn Rng,
    tree: Tree,
    outcomes: Outcomes,
    rollout: Rollout,
    path: Vec<(u32, u32)>,
    steps: u64,
    depth: u32,
    limit: usize,
    deadline: Option<Instant>,
}

impl<'p, 'r> Search<'p, 'r> {
    fn new(policy: &'p OnlinePolicy, rng: &'r mut dyn Rng) -> Self {
        let cap = usize::try_from(policy.config.max_tree_bytes).unwrap_or(usize::MAX);
        let limit = policy.budget.memory_limit().map_or(cap, |m| m.min(cap));
        let deadline = match policy.config.budget {
            DecisionBudget::Time { millis } => {
                Instant::now().checked_add(Duration::from_millis(millis))
            }
            DecisionBudget::Simulations(_) => None,
        };
        Search {
            policy,
            rng,
            tree: Tree::reused(limit),
            outcomes: Outcomes::new(),
            rollout: Rollout::default(),
            path: Vec::with_capacity(64),
            steps: 0,
            depth: 0,
            limit,
            deadline,
        }
    }

    fn model(&self) -> &dyn OnlineModel {
        &*self.policy.model
    }

    /// Why to stop now, if at all.
    fn stop(&self) -> Option<Stop> {
        self.policy.budget.stop().or_else(|| {
            self.deadline
                .is_some_and(|d| Instant::now() >= d)
                .then_some(Stop::TimeLimit)
        })
    }

    fn run(mut self, root_belief: SparseBelief<'_>) -> OnlinePlan {
        let model = self.policy.model.clone();
        let n_a = model.num_actions();
        let terminal = model.is_terminal(root_belief);
        let root = self.tree.push_node(root_belief, 0.0, terminal);
        let unplanned = |action: usize, stopped| OnlinePlan {
            action,
            value: 0.0,
            q: vec![0.0; n_a],
            visits: vec![0; n_a],
            simulations: 0,
            steps: 0,
            nodes: 1,
            depth: 0,
            tree_bytes: 0,
            stopped,
        };
        if terminal {
            return unplanned(model.default_action(root_belief), None);
        }
        if let Err(stop) = self.expand(root, 0) {
            return unplanned(model.default_action(root_belief), Some(stop));
        }
        let target = match self.policy.config.budget {
            DecisionBudget::Simulations(n) => n,
            DecisionBudget::Time { .. } => u32::MAX,
        };
        let mut simulations = 0;
        let mut stopped = None;
        while simulations < target {
            if simulations % BUDGET_EVERY == 0
                && let Some(stop) = self.stop()
            {
                stopped = Some(stop);
                break;
            }
            match self.trial(root) {
                Ok(()) => simulations += 1,
                Err(stop) => {
                    stopped = Some(stop);
                    break;
                }
            }
        }
        let node = self.tree.nodes[root as usize];
        let stats = &self.tree.actions[node.first_action as usize..][..n_a];
        let q: Vec<f64> = stats.iter().map(|a| a.q).collect();
        let visits: Vec<u32> = stats.iter().map(|a| a.visits).collect();
        let action = first_best(&q).unwrap_or(0);
        // A time budget's stop is its budget being spent, not an early stop.
        let stopped = match (self.policy.config.budget, stopped) {
            (DecisionBudget::Time { .. }, Some(Stop::TimeLimit)) if self.deadline_passed() => None,
            (_, s) => s,
        };
        let plan = OnlinePlan {
            action,
            value: q[action],
            q,
            visits,
            simulations,
            steps: self.steps,
            nodes: self.tree.nodes.len(),
            depth: self.depth,
            tree_bytes: self.tree.bytes(),
            stopped,
        };
        self.tree.recycle();
        plan
    }

    fn deadline_passed(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// One trial from the root: descend, expand, back up.
    fn trial(&mut self, root: u32) -> Result<(), Stop> {
        let n_a = self.model().num_actions();
        let c = self.policy.exploration;
        self.path.clear();
        let mut h = root;
        let mut depth = 0;
        let mut result = Ok(());
        loop {
            let node = self.tree.nodes[h as usize];
            if node.terminal || depth >= self.policy.depth {
                break;
            }
            if node.first_action == NONE {
                result = self.expand(h, depth);
                break;
            }
            let first = node.first_action as usize;
            let a = ucb(&self.tree.actions[first..first + n_a], node.visits, c);
            let an = (first + a) as u32;
            self.path.push((h, an));
            match self.pick_outcome(an) {
                Some(next) => h = next,
                None => break,
            }
            depth += 1;
        }
        self.backup();
        result
    }

    /// The outcome of action node `an` to descend into: the non-terminal one furthest below
    /// its share of the visits; `None` if every outcome is terminal.
    fn pick_outcome(&self, an: u32) -> Option<u32> {
        let node = self.tree.actions[an as usize];
        let total = node.visits as f64 + 1.0;
        let mut best = None;
        let mut best_score = f64::NEG_INFINITY;
        let first = node.first_child as usize;
        for child in &self.tree.children[first..first + node.children as usize] {
            let n = &self.tree.nodes[child.node as usize];
            if n.terminal {
                continue;
            }
            let score = child.prob * total - n.visits as f64;
            if score > best_score {
                best_score = score;
                best = Some(child.node);
            }
        }
        best
    }

    /// Bellman backups along the path, bottom-up.
    fn backup(&mut self) {
        let gamma = self.model().discount();
        let n_a = self.model().num_actions();
        for i in (0..self.path.len()).rev() {
            let (h, an) = self.path[i];
            let a = self.tree.actions[an as usize];
            let mut future = 0.0;
            for child in &self.tree.children[a.first_child as usize..][..a.children as usize] {
                future += child.prob * self.tree.nodes[child.node as usize].value;
            }
            let node = &mut self.tree.actions[an as usize];
            node.q = a.reward + gamma * future;
            node.visits += 1;
            let first = self.tree.nodes[h as usize].first_action as usize;
            let best = self.tree.actions[first..first + n_a]
                .iter()
                .map(|a| a.q)
                .fold(f64::NEG_INFINITY, f64::max);
            let node = &mut self.tree.nodes[h as usize];
            node.value = best;
            node.visits += 1;
        }
    }

    /// Expands node `h` at `depth`: every action's outcomes become children valued by the
    /// heuristic. Refused, leaving the tree as it was, if the tree would outgrow its limit.
    fn expand(&mut self, h: u32, depth: u32) -> Result<(), Stop> {
        let model = self.policy.model.clone();
        let n_a = model.num_actions();
        let gamma = model.discount();
        let first_action = self.tree.actions.len() as u32;
        if self.tree.bytes_after(0, 0, n_a, 0) > self.limit {
            return Err(Stop::MemoryLimit);
        }
        grow(&mut self.tree.actions, n_a);
        let mut best = f64::NEG_INFINITY;
        for a in 0..n_a {
            let belief = self.tree.belief(h);
            // The outcomes are listed into the reused buffer, then checked against the limit
            // before the tree grows by them.
            model.outcomes(belief, a, &mut self.outcomes);
            self.steps += 1;
            let k = self.outcomes.len();
            let entries = self.outcomes.entries();
            if self.tree.bytes_after(k, entries, n_a, k) > self.limit {
                self.tree.actions.truncate(first_action as usize);
                return Err(Stop::MemoryLimit);
            }
            grow(&mut self.tree.children, k);
            let first_child = self.tree.children.len() as u32;
            let mut future = 0.0;
            let rollout_depth = self.policy.config.rollout_depth;
            for o in 0..k {
                let b = self.outcomes.belief(o);
                let prob = self.outcomes.prob(o);
                let terminal = model.is_terminal(b);
                let value = if terminal {
                    0.0
                } else if rollout_depth == 0 {
                    model.leaf_value(b)
                } else {
                    rollout(
                        &*model,
                        &mut *self.rng,
                        rollout_depth,
                        b,
                        &mut self.rollout,
                        &mut self.steps,
                    )
                };
                future += prob * value;
                let node = self.tree.push_node(b, value, terminal);
                self.tree.children.push(Child { prob, node });
            }
            let q = self.outcomes.expected_reward() + gamma * future;
            best = best.max(q);
            self.tree.actions.push(ActionNode {
                reward: self.outcomes.expected_reward(),
                q,
                visits: 0,
                first_child,
                children: k as u32,
            });
        }
        let node = &mut self.tree.nodes[h as usize];
        node.first_action = first_action;
        node.value = best;
        self.depth = self.depth.max(depth);
        Ok(())
    }
}

/// A rollout's buffers, reused from leaf to leaf.
#[derive(Debug, Default)]
struct Rollout {
    outcomes: Outcomes,
    idx: Vec<u32>,
    p: Vec<f64>,
}

/// The value of a new leaf after a rollout of at most `steps` steps: the model's default
/// action at each belief, outcomes drawn by their probabilities, then the heuristic value
/// of the belief reached (0 if it is terminal). Counts its steps into `counted`.
fn rollout(
    model: &dyn OnlineModel,
    rng: &mut dyn Rng,
    steps: u32,
    b: SparseBelief<'_>,
    buffers: &mut Rollout,
    counted: &mut u64,
) -> f64 {
    let gamma = model.discount();
    let Rollout { outcomes, idx, p } = buffers;
    idx.clear();
    p.clear();
    idx.extend_from_slice(b.idx);
    p.extend_from_slice(b.p);
    let mut observed = b.observed;
    let (mut g, mut discount) = (0.0, 1.0);
    for _ in 0..steps {
        let b = SparseBelief { observed, idx, p };
        if model.is_terminal(b) {
            return g;
        }
        let a = model.default_action(b);
        model.outcomes(b, a, outcomes);
        *counted += 1;
        g += discount * outcomes.expected_reward();
        discount *= gamma;
        let weights: f64 = (0..outcomes.len()).map(|o| outcomes.prob(o)).sum();
        let mut u = unit_f64(rng) * weights;
        let mut pick = outcomes.len() - 1;
        for o in 0..outcomes.len() {
            if u < outcomes.prob(o) {
                pick = o;
                break;
            }
            u -= outcomes.prob(o);
        }
        let next = outcomes.belief(pick);
        observed = next.observed;
        idx.clear();
        p.clear();
        idx.extend_from_slice(next.idx);
        p.extend_from_slice(next.p);
    }
    let end = SparseBelief { observed, idx, p };
    if model.is_terminal(end) {
        g
    } else {
        g + discount * model.leaf_value(end)
    }
}

/// UCB1's choice among the actions of a node visited `n` times: the first maximising
/// `Q + c √(ln(n + 1) / (n_a + 1))`.
fn ucb(actions: &[ActionNode], n: u32, c: f64) -> usize {
    let ln_n = (n as f64 + 1.0).ln();
    let mut best = 0;
    let mut best_v = f64::NEG_INFINITY;
    for (a, node) in actions.iter().enumerate() {
        let v = node.q + c * (ln_n / (node.visits as f64 + 1.0)).sqrt();
        if v > best_v {
            best_v = v;
            best = a;
        }
    }
    best
}

/// `belief-tree`'s "solve": it has no offline work. It checks the settings and estimates the
/// value at b0 by planning at each initial belief (weighted by its probability) with a
/// generator seeded by `seed`, within `budget`. The stop, if the budget cut it short.
pub(crate) fn estimate_b0(
    model: Arc<dyn OnlineModel>,
    config: OnlineConfig,
    seed: u64,
    budget: &Budget,
) -> Result<(OnlinePolicy, f64, Option<Stop>), SolverError> {
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    let policy = OnlinePolicy::new(Arc::clone(&model), config)?.with_budget(budget.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut value = 0.0;
    let mut stopped = None;
    for (w, b) in model.initial_beliefs() {
        let plan = policy.plan(&b, &mut rng);
        value += w * plan.value;
        if plan.stopped.is_some() {
            stopped = plan.stopped;
            break;
        }
    }
    Ok((policy.with_budget(Budget::unlimited()), value, stopped))
}
