//! Model builders: the domain as an explicit sparse MOMDP, the MMDP of joint actions, the
//! `.pomdp` export and model statistics.

use tandem_pomdp::hash::FastMap;
use tandem_pomdp::{JointMdp, Momdp, MomdpParts, Names, SparseRows};

use crate::domain::Domain;
use crate::limits::{IntentionDist, MAX_LABELS};
use crate::scenario::ScenarioError;
use crate::space::StateSpace;
use crate::state::{Action, Event, Events, Intention, Observed};

/// The number of robot (and human) actions.
pub const ACTIONS: usize = 5;

/// Sizes of a built domain.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ModelStats {
    /// |X|, reachable observed parts.
    pub observed_states: usize,
    /// |S|, reachable states (x, y).
    pub states: usize,
    /// Stored transitions (non-zero T entries) of the MOMDP.
    pub transitions: usize,
    /// Bytes of the MOMDP's arrays.
    pub bytes: usize,
    /// Bytes per stored transition, row offsets and rewards included.
    pub bytes_per_transition: f64,
}

/// A domain with its enumerated state space: everything needed to build models and to map
/// between the domain's values and model indices.
#[derive(Clone, Debug)]
pub struct DomainModel {
    domain: Domain,
    space: StateSpace,
}

/// Why an enumerated model was not built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The build was asked to stop (Ctrl-C) before it finished.
    #[error("the model's build was stopped before it finished")]
    Stopped,
    /// The MOMDP could need more memory than allowed
    /// ([`ScenarioStats::momdp_bytes_bound`](crate::ScenarioStats)).
    #[error(
        "scenario {} ({width}×{height}, {objects} objects) could need up to {} for its \
         enumerated model, more than the limit of {} (raise it with --max-memory, or plan \
         online with `--solver belief-tree`, which never enumerates the states)",
        tandem_pomdp::Shown(name),
        human_bytes(*.bound),
        human_bytes(*.limit)
    )]
    TooLarge {
        /// The scenario's name.
        name: String,
        /// Its width.
        width: u16,
        /// Its height.
        height: u16,
        /// Its objects.
        objects: usize,
        /// The upper bound on the MOMDP's bytes.
        bound: u64,
        /// The limit it exceeds.
        limit: u64,
    },
}

/// A byte count for people (powers of 1000, as the command line's `--max-memory` reads
/// them).
fn human_bytes(b: u64) -> String {
    tandem_pomdp::Bytes(b).to_string()
}

impl DomainModel {
    /// Validates the scenario, precomputes the domain and enumerates the reachable states,
    /// however many there are; [`DomainModel::new_within`] first checks that the MOMDP
    /// fits a memory limit.
    pub fn new(scenario: crate::Scenario) -> Result<DomainModel, ScenarioError> {
        let domain = Domain::new(scenario)?;
        let space = StateSpace::enumerate(&domain);
        Ok(DomainModel { domain, space })
    }

    /// [`DomainModel::new`] for a scenario whose MOMDP is bounded, before anything is
    /// enumerated, by at most `max_bytes` ([`ScenarioStats::momdp_bytes_bound`](crate::ScenarioStats));
    /// otherwise [`BuildError::TooLarge`], whose message names the online planner. Since
    /// the bound holds, [`DomainModel::momdp`] then takes at most `max_bytes`.
    pub fn new_within(
        scenario: crate::Scenario,
        max_bytes: u64,
    ) -> Result<DomainModel, BuildError> {
        Self::new_within_until(scenario, max_bytes, &|| false)
    }

    /// [`DomainModel::new_within`], asking `stop` while it enumerates whether to give up
    /// ([`BuildError::Stopped`] then).
    pub fn new_within_until(
        scenario: crate::Scenario,
        max_bytes: u64,
        stop: &dyn Fn() -> bool,
    ) -> Result<DomainModel, BuildError> {
        let bound = crate::size::momdp_bytes_bound(&scenario)?;
        if bound > max_bytes {
            return Err(BuildError::TooLarge {
                name: scenario.name.clone(),
                width: scenario.width,
                height: scenario.height,
                objects: scenario.objects.len(),
                bound,
                limit: max_bytes,
            });
        }
        let domain = Domain::new(scenario)?;
        let space = StateSpace::enumerate_until(&domain, stop).ok_or(BuildError::Stopped)?;
        Ok(DomainModel { domain, space })
    }

    /// The domain's semantics.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// The reachable states.
    pub fn space(&self) -> &StateSpace {
        &self.space
    }

    /// The explicit sparse MOMDP: states (x, y) of the state space, the five robot actions,
    /// a single (trivial) observation; T sums over the human's action under the robot's
    /// model, R(x, y, a_r) = Σ_{a_h} P(a_h | x, y) · r(events). Terminal states absorb with
    /// reward 0.
    pub fn momdp(&self) -> Momdp {
        self.momdp_until(&|| false)
            .unwrap_or_else(|| unreachable!("a build that is never stopped finishes"))
    }

    /// [`DomainModel::momdp`], asking `stop` every 1,024 observed parts whether to give up
    /// (a Ctrl-C while a large model is built): `None` then.
    pub fn momdp_until(&self, stop: &dyn Fn() -> bool) -> Option<Momdp> {
        let (d, sp) = (&self.domain, &self.space);
        let k = d.objects();
        let n_s = sp.num_states();
        let mut rows = SparseRows::with_capacity(n_s * ACTIONS, n_s * ACTIONS * 8);
        let mut rewards = vec![0.0; n_s * ACTIONS];
        let mut buf: Vec<(u32, f64)> = Vec::with_capacity(5 * MAX_LABELS);
        let mut succ = [(0u32, Events::NONE, Observed::new(0, 0, &[])); 25];
        let mut dist: IntentionDist = [0.0; MAX_LABELS];
        for x in 0..sp.num_observed() {
            if x.is_multiple_of(1024) && stop() {
                return None;
            }
            let xv = sp.observed(x);
            let states = sp.first_state(x)..sp.first_state(x + 1);
            if d.is_terminal(xv) {
                for s in states {
                    for _ in 0..ACTIONS {
                        rows.push(s as u32, 1.0);
                        rows.end_row();
                    }
                }
                continue;
            }
            for (j, e) in succ.iter_mut().enumerate() {
                let (next, ev) = d.resolve(
                    xv,
                    Intention::None,
                    Action::from_index(j / 5),
                    Action::from_index(j % 5),
                );
                e.2 = next;
                e.1 = ev;
                // A human action of probability 0 under every intention may lead outside
                // the reachable x; it never gets an entry below.
                e.0 = sp.index_of(next).map_or(u32::MAX, |i| i as u32);
            }
            for (s, (t, g)) in states.zip(sp.hidden(x)) {
                let boltzmann = d.boltzmann_of(t);
                let ph = d.type_action_probs(t, xv, g);
                for a_r in 0..ACTIONS {
                    buf.clear();
                    let mut r = 0.0;
                    for (a_h, &p) in ph.iter().enumerate() {
                        if p == 0.0 {
                            continue;
                        }
                        let (next, mut ev, next_x) = succ[a_r * 5 + a_h];
                        // The cached step used no intention; TookIntended is the one event that
                        // depends on it.
                        if let Intention::Object(i) = g
                            && d.robot_picked(xv, next_x) == Some(i as usize)
                        {
                            ev.insert(Event::TookIntended);
                        }
                        r += p * d.reward(ev);
                        // A Boltzmann type's next intention depends on the x' reached only;
                        // a rule's on the move too (it chose its target with it).
                        let joint = match &boltzmann {
                            Some(b) => {
                                b.next_intention_into(d, g, next_x, &mut dist);
                                p
                            }
                            None => {
                                d.type_joint_into(
                                    t,
                                    xv,
                                    g,
                                    Action::from_index(a_h),
                                    next_x,
                                    &mut dist,
                                );
                                1.0
                            }
                        };
                        for (label, &q) in dist.iter().enumerate().take(k + 1) {
                            if q > 0.0 {
                                let s2 = sp
                                    .state_of(next as usize, t, label)
                                    .expect("enumeration reached every successor state");
                                buf.push((s2 as u32, joint * q));
                            }
                        }
                    }
                    buf.sort_unstable_by_key(|e| e.0);
                    let mut i = 0;
                    while i < buf.len() {
                        let (col, mut p) = buf[i];
                        i += 1;
                        while i < buf.len() && buf[i].0 == col {
                            p += buf[i].1;
                            i += 1;
                        }
                        // Summing the five human moves may round just above 1.
                        rows.push(col, p.min(1.0));
                    }
                    rows.end_row();
                    rewards[s * ACTIONS + a_r] = r;
                }
            }
        }
        Some(
            Momdp::from_parts(MomdpParts {
                discount: d.scenario().discount,
                states: Names::Count(n_s),
                actions: action_names(),
                observations: Names::Count(1),
                observed: Names::Count(sp.num_observed()),
                observed_start: sp.first_states().to_vec(),
                transitions: rows,
                observation_rows: SparseRows::new(),
                rewards,
                initial: self.initial(),
            })
            .expect("the domain's model is valid by construction"),
        )
    }

    /// The initial distribution: x0 with each type's prior times its intention there (the
    /// redraw at the human's start for a Boltzmann type).
    fn initial(&self) -> Vec<(u32, f64)> {
        let d = &self.domain;
        let mut out = Vec::new();
        for t in 0..d.num_types() {
            let prior = d.human_type(t).prior;
            let dist = d.type_initial(t);
            for (label, &p) in dist.iter().enumerate() {
                if p > 0.0 {
                    let s = self
                        .space
                        .state_of(0, t, label)
                        .expect("x0's intentions are reachable");
                    // With one type the prior is 1 and the product exact.
                    out.push((s as u32, prior * p));
                }
            }
        }
        out
    }

    /// The MMDP as a joint-action MDP that carries its action counts (robot actions ×
    /// human actions, both [`ACTIONS`]), as the MMDP solver takes it.
    pub fn joint_mdp(&self) -> JointMdp {
        JointMdp::new(self.mmdp(), ACTIONS, ACTIONS)
            .expect("the domain's MMDP has one state per observed part and 25 joint actions")
    }

    /// The MMDP of the paper's §4: x only, 25 joint actions `a_r * 5 + a_h` (robot action
    /// first), deterministic, reward of the events without `TookIntended`, terminal x
    /// absorbing with reward 0. Its observed parts are the MOMDP's x in the same order
    /// (each with a single hidden value), followed by any x that only joint actions the
    /// human model deems impossible reach.
    pub fn mmdp(&self) -> Momdp {
        let (d, sp) = (&self.domain, &self.space);
        let mut observed: Vec<Observed> = (0..sp.num_observed()).map(|x| sp.observed(x)).collect();
        let mut extra: FastMap<u64, u32> = FastMap::default();
        let mut rows = SparseRows::with_capacity(observed.len() * 25, observed.len() * 25);
        let mut rewards = Vec::with_capacity(observed.len() * 25);
        let mut x = 0;
        while x < observed.len() {
            let xv = observed[x];
            for j in 0..25 {
                if d.is_terminal(xv) {
                    rows.push(x as u32, 1.0);
                    rewards.push(0.0);
                } else {
                    let (next, ev) = d.resolve(
                        xv,
                        Intention::None,
                        Action::from_index(j / 5),
                        Action::from_index(j % 5),
                    );
                    let idx = match sp.index_of(next) {
                        Some(i) => i as u32,
                        None => *extra.entry(next.key()).or_insert_with(|| {
                            observed.push(next);
                            (observed.len() - 1) as u32
                        }),
                    };
                    rows.push(idx, 1.0);
                    rewards.push(d.reward(ev.without(Event::TookIntended)));
                }
                rows.end_row();
            }
            x += 1;
        }
        let n = observed.len();
        let names = action_names();
        let joint: Vec<String> = (0..25)
            .map(|j| format!("{}-{}", names.name(j / 5), names.name(j % 5)))
            .collect();
        Momdp::from_parts(MomdpParts {
            discount: d.scenario().discount,
            states: Names::Count(n),
            actions: Names::List(joint),
            observations: Names::Count(1),
            observed: Names::Count(n),
            observed_start: (0..=n).collect(),
            transitions: rows,
            observation_rows: SparseRows::new(),
            rewards,
            initial: vec![(0, 1.0)],
        })
        .expect("the MMDP is valid by construction")
    }

    /// A name for observed part x: `r{x}_{y}-h{x}_{y}-` and a letter per object
    /// (`f`loor, `r`obot, `h`uman, `b`oxed).
    pub fn observed_name(&self, x: usize) -> String {
        let xv = self.space.observed(x);
        let (rx, ry) = self.domain.cell_xy(xv.robot());
        let (hx, hy) = self.domain.cell_xy(xv.human());
        let statuses: String = (0..self.domain.objects())
            .map(|i| ['f', 'r', 'h', 'b'][xv.status(i) as usize])
            .collect();
        format!("r{rx}_{ry}-h{hx}_{hy}-{statuses}")
    }

    /// The name of hidden value (type t, intention g): the intention's (`o0`, ..., `none`),
    /// with several types preceded by the type's (`rational-o0`).
    pub fn hidden_name(&self, t: usize, g: Intention) -> String {
        if self.domain.num_types() == 1 {
            g.name()
        } else {
            format!("{}-{}", self.domain.human_type(t).name, g.name())
        }
    }

    /// The MOMDP with names: observed parts as [`DomainModel::observed_name`], states as
    /// that name followed by the hidden value's ([`DomainModel::hidden_name`]: `-o0`, ...,
    /// `-none`, or `-rational-o0` with types), actions by direction.
    pub fn named_momdp(&self) -> Momdp {
        let mut m = self.momdp();
        let sp = &self.space;
        let xs: Vec<String> = (0..sp.num_observed())
            .map(|x| self.observed_name(x))
            .collect();
        let states: Vec<String> = (0..sp.num_states())
            .map(|s| {
                let (x, t, g) = sp.decode_typed(s);
                format!("{}-{}", xs[x], self.hidden_name(t, g))
            })
            .collect();
        m.set_observed_names(xs).expect("one name per x");
        m.set_state_names(states).expect("one name per state");
        m
    }

    /// The MOMDP in Cassandra's `.pomdp` format, for other POMDP solvers: states are the
    /// (x, y) pairs, and the observation after a step is x'.
    pub fn export_pomdp<W: std::io::Write>(
        &self,
        out: W,
    ) -> Result<(), tandem_pomdp::format::WriteError> {
        tandem_pomdp::write_pomdp(&self.named_momdp(), out)
    }

    /// Sizes of the MOMDP.
    pub fn stats(&self, momdp: &Momdp) -> ModelStats {
        ModelStats {
            observed_states: self.space.num_observed(),
            states: self.space.num_states(),
            transitions: momdp.num_transitions(),
            bytes: momdp.bytes(),
            bytes_per_transition: momdp.bytes() as f64 / momdp.num_transitions().max(1) as f64,
        }
    }
}

/// The five actions' names, in order.
pub fn action_names() -> Names {
    Names::List(Action::ALL.iter().map(|a| a.name().to_string()).collect())
}
