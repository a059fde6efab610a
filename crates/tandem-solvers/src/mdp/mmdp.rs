//! MMDP (the paper's §4): value iteration over the joint actions of robot and human, and a
//! policy that executes the robot's part of the chosen joint action.
//!
//! The joint model is built by the domain (this crate knows nothing of it) as a [`JointMdp`]:
//! an MDP whose observed parts are the domain's x, in the same order as the MOMDP the policy
//! will act on, each with a single hidden value, and whose action `a_r * human_actions + a_h`
//! is the joint action (robot action a_r, human action a_h); it carries both counts.
//!
//! **Tie order.** The greedy joint action at x is the first joint action, in index order
//! `a_r * human_actions + a_h` (so robot action first, then human action, each in its own
//! action order), whose Q value is within 1e-9 of the best.

use rand::Rng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{Belief, JointMdp, Momdp, Policy};

use crate::core::budget::Budget;
use crate::core::run::{Solution, Solver, Step};
use crate::core::sweep::{MdpArrays, Sweep};
use crate::error::SolverError;
use crate::mdp::value_iteration::ValueIteration;

/// Value iteration over a joint-action MDP; see the module documentation for its shape.
#[derive(Debug)]
pub struct Mmdp<'m> {
    vi: ValueIteration<'m>,
    robot_actions: usize,
    human_actions: usize,
}

impl<'m> Mmdp<'m> {
    /// MMDP on `joint`, whose action counts it carries; refuses a discount that is not below
    /// 1.
    pub fn new(joint: &'m JointMdp, sweep: Sweep) -> Result<Self, SolverError> {
        Ok(Mmdp {
            vi: ValueIteration::named("mmdp", joint.model(), sweep)?,
            robot_actions: joint.robot_actions(),
            human_actions: joint.human_actions(),
        })
    }

    /// Stops sweeping each closed part of the model once its residual is at most
    /// `residual` ([`ValueIteration::freezing_components`]).
    pub fn freezing_components(mut self, residual: f64) -> Self {
        self.vi = self.vi.freezing_components(residual);
        self
    }

    /// The current values V_mmdp(x).
    pub fn values(&self) -> &[f64] {
        self.vi.values()
    }
}

impl Solver for Mmdp<'_> {
    type Output = JointActionPolicy;

    fn name(&self) -> &'static str {
        "mmdp"
    }

    fn step(&mut self, _budget: &Budget) -> Step {
        Step::Residual(self.vi.sweep_once())
    }

    fn finish(self) -> Solution<JointActionPolicy> {
        let model = self.vi.model();
        let values = self.vi.into_values();
        // Every observed part has one state, so state index = observed part index.
        let (joint, _) = MdpArrays::of_model(model).greedy(&values);
        let value_b0 = model
            .initial()
            .iter()
            .map(|&(s, p)| p * values[s as usize])
            .sum();
        let policy = JointActionPolicy {
            robot_actions: self.robot_actions,
            human_actions: self.human_actions,
            joint,
            values,
        };
        Solution::new(policy, value_b0)
    }
}

/// For each observed part x, the greedy joint action of the MMDP and the value V_mmdp(x).
///
/// As a [`Policy`] on beliefs of the MOMDP (whose observed parts are the joint model's, in
/// the same order), it ignores the belief over the hidden part and returns the robot's part
/// `joint / human_actions` of x's joint action; its value is V_mmdp(x).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointActionPolicy {
    robot_actions: usize,
    human_actions: usize,
    joint: Vec<u32>,
    values: Vec<f64>,
}

impl JointActionPolicy {
    /// The joint action chosen at x, split as (robot action, human action). Panics if x is
    /// out of range.
    pub fn joint_action(&self, x: usize) -> (usize, usize) {
        let j = self.joint[x] as usize;
        (j / self.human_actions, j % self.human_actions)
    }

    /// The robot's action at x. Panics if x is out of range.
    pub fn robot_action(&self, x: usize) -> usize {
        self.joint[x] as usize / self.human_actions
    }

    /// V_mmdp of every observed part.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The number of robot actions.
    pub fn robot_actions(&self) -> usize {
        self.robot_actions
    }

    /// The number of human actions.
    pub fn human_actions(&self) -> usize {
        self.human_actions
    }

    /// Whether this policy can act on `model` (the MOMDP): one entry per observed part,
    /// and the model's actions are the robot's actions.
    pub fn fits(&self, model: &Momdp) -> bool {
        let joint_actions = self.robot_actions.checked_mul(self.human_actions);
        self.human_actions > 0
            && self.joint.len() == model.num_observed()
            && self.values.len() == model.num_observed()
            && self.robot_actions == model.num_actions()
            && joint_actions.is_some_and(|n| self.joint.iter().all(|&j| (j as usize) < n))
    }
}

impl Policy for JointActionPolicy {
    fn action(&self, belief: &Belief, _rng: &mut dyn Rng) -> usize {
        self.robot_action(belief.observed())
    }

    fn value(&self, belief: &Belief) -> Option<f64> {
        self.values.get(belief.observed()).copied()
    }
}
