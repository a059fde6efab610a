//! The online tier: planners that do their work at every decision, behind the `Policy`
//! trait, so the simulator runs them like any other policy. Both see a model only through
//! [`tandem_pomdp::OnlineModel`], so they run on models too large to enumerate (the domain's
//! generative model, in tandem-model) as on an explicit `Momdp` ([`explicit`], with its
//! bounds as heuristics):
//!
//! - [`belief_tree`]: `belief-tree`, a belief-tree search with exact branching on the outcomes of
//!   each action and Bellman backups (DP-UCT), its leaves valued by the model's heuristic;
//! - [`pomcp`]: POMCP (Silver & Veness 2010), particles and Monte-Carlo returns.

pub(crate) mod belief_tree;
pub(crate) mod explicit;
pub(crate) mod pomcp;
