//! Human types: the robot's several models of the human (`[[human_types]]`), each a form
//! with exactly the semantics of one simulated agent of `tandem-humans`, and the functions
//! every builder, the generative model and the agents share.
//!
//! A type is fixed for an episode; the hidden part of a state is (type, intention). Each
//! form gives, at x with intention g:
//! - the human's action distribution P(a_h | x, g) ([`Domain::type_action_probs`]);
//! - the joint P(a_h, g' | x, g) of that action and the next intention at the x' it reached
//!   ([`Domain::type_joint_into`]); for a Boltzmann type it is P(a_h | x, g) · P(g' | g, x'),
//!   for the rules the move and the next target are chosen together;
//! - the intention at x0 ([`Domain::type_initial`]) and where a belief restarts at an x
//!   that the model deemed impossible ([`Domain::type_restart`]).
//!
//! # The forms
//!
//! - `boltzmann`: the design's model with the type's four constants (a type whose
//!   rationality and redraw β are `[human_model]`'s shares its tables).
//! - `closest-first` and `fickle` (the rule): the intention of a free human is its target.
//!   Its target is kept while it is on the floor and otherwise becomes the nearest floor
//!   object ([`Domain::nearest_object`], ties: the lowest index), as the agent retargets.
//!   Each step while free, a `fickle` type first switches with probability `switch` to one
//!   of the other floor objects, uniformly (if there are others), and the step's move is
//!   the first in action order that shortens the path to the (new) target
//!   ([`Domain::path_move`]; the box while holding; Wait with no target). With probability
//!   `noise` the move is uniform over the five instead, the target unchanged. The
//!   intention after the step is the held object if the human holds one, else the step's
//!   target if still on the floor, else the nearest floor object (`none` if there is none).
//!   The intention at x0 is the nearest object from the human's start.
//! - `random`: uniform moves; the intention is `none` while free and, as the state space
//!   has it, the held object while holding (it decides nothing: the robot cannot take a
//!   held object).

use crate::domain::{Boltzmann, BoltzmannTables, Domain, Form, TypeModel};
use crate::limits::{IntentionDist, MAX_LABELS};
use crate::scenario::{HumanType, TypeKind};
use crate::state::{Action, Intention, Observed, Status};

/// One choice of a rule type for a step: the label it aims at (the target, the held
/// object, or `none`) with its probability.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Choice {
    pub(crate) label: usize,
    pub(crate) weight: f64,
}

impl Domain {
    /// Builds the type models from the scenario (its `[[human_types]]`, or the one type of
    /// `[human_model]`), normalising the priors.
    pub(crate) fn build_types(&mut self) {
        let specs = self.scenario().types();
        let priors = crate::scenario::normalised_priors(&specs);
        let primary = self.scenario().human_model.clone();
        let mut types = Vec::with_capacity(specs.len());
        let mut extra = Vec::new();
        for (spec, prior) in specs.into_iter().zip(priors) {
            let form = match &spec.kind {
                TypeKind::Boltzmann(m) => {
                    let shared = m.rationality.to_bits() == primary.rationality.to_bits()
                        && m.redraw_beta.to_bits() == primary.redraw_beta.to_bits();
                    let tables = if shared {
                        None
                    } else {
                        extra.push(BoltzmannTables {
                            move_probs: self.move_table(m.rationality),
                            redraw_weight: self.redraw_table(m.redraw_beta),
                        });
                        Some(extra.len() - 1)
                    };
                    Form::Boltzmann {
                        tables,
                        idle: m.idle,
                        switch: m.switch,
                    }
                }
                TypeKind::ClosestFirst { noise } => Form::Rule {
                    switch: 0.0,
                    noise: *noise,
                },
                TypeKind::Fickle { switch, noise } => Form::Rule {
                    switch: *switch,
                    noise: *noise,
                },
                TypeKind::Random => Form::Random,
            };
            types.push(TypeModel {
                spec: HumanType { prior, ..spec },
                form,
            });
        }
        self.types = types;
        self.extra_tables = extra;
    }

    /// The number of types T (1 without `[[human_types]]`).
    #[inline]
    pub fn num_types(&self) -> usize {
        self.types.len()
    }

    /// Type t as the scenario lists it, with its prior normalised.
    pub fn human_type(&self, t: usize) -> &HumanType {
        &self.types[t].spec
    }

    /// The form of type t.
    #[inline]
    pub(crate) fn form(&self, t: usize) -> Form {
        self.types[t].form
    }

    /// The Boltzmann model of type t, if it is one.
    #[inline]
    pub(crate) fn boltzmann_of(&self, t: usize) -> Option<Boltzmann<'_>> {
        match self.types[t].form {
            Form::Boltzmann {
                tables,
                idle,
                switch,
            } => Some(match tables {
                None => Boltzmann {
                    idle,
                    switch,
                    ..self.primary()
                },
                Some(i) => Boltzmann {
                    move_probs: &self.extra_tables[i].move_probs,
                    redraw_weight: &self.extra_tables[i].redraw_weight,
                    idle,
                    switch,
                },
            }),
            _ => None,
        }
    }

    /// The nearest floor object from the human's cell of x (ties: the lowest index), the
    /// closest-first agent's target.
    #[inline]
    pub fn nearest_object(&self, x: Observed) -> Option<usize> {
        let h = x.human();
        let mut floor = x.floor_mask(self.objects());
        let mut best: Option<(u32, usize)> = None;
        while floor != 0 {
            let i = floor.trailing_zeros() as usize;
            floor &= floor - 1;
            let d = self.distance(i, h);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        }
        best.map(|(_, i)| i)
    }

    /// The closest-first agent's move from cell c towards `goal` (an object, or the box at
    /// index k): the first action in order whose cell is nearer the goal, or Wait.
    #[inline]
    pub fn path_move(&self, goal: usize, c: u16) -> Action {
        let here = self.distance(goal, c);
        Action::ALL
            .into_iter()
            .find(|&a| self.distance(goal, self.next_cell(c, a)) < here)
            .unwrap_or(Action::Wait)
    }

    /// The move of a rule type (closest-first, fickle) aiming at `label` from x: towards
    /// the box while holding, towards the object otherwise, Wait for `none`.
    #[inline]
    pub fn rule_move(&self, x: Observed, label: usize) -> Action {
        let k = self.objects();
        if x.human_load(k).is_some() {
            self.path_move(k, x.human())
        } else if label < k {
            self.path_move(label, x.human())
        } else {
            Action::Wait
        }
    }

    /// A rule type's choices at x with intention g, written into `out`; returns how many.
    /// A free human's target is g if g is on the floor, else the nearest floor object (as
    /// the agent retargets before it moves); a fickle one then switches with `switch`.
    #[inline]
    pub(crate) fn rule_choices(
        &self,
        x: Observed,
        g: Intention,
        switch: f64,
        out: &mut [Choice; MAX_LABELS],
    ) -> usize {
        let k = self.objects();
        if let Some(i) = x.human_load(k) {
            out[0] = Choice {
                label: i,
                weight: 1.0,
            };
            return 1;
        }
        let floor = x.floor_mask(k);
        let target = match g {
            Intention::Object(i) if floor & (1 << i) != 0 => Some(i as usize),
            _ => self.nearest_object(x),
        };
        let Some(t) = target else {
            out[0] = Choice {
                label: k,
                weight: 1.0,
            };
            return 1;
        };
        let mut others = floor & !(1 << t);
        if switch > 0.0 && others != 0 {
            let each = switch / others.count_ones() as f64;
            out[0] = Choice {
                label: t,
                weight: 1.0 - switch,
            };
            let mut n = 1;
            while others != 0 {
                let o = others.trailing_zeros() as usize;
                others &= others - 1;
                out[n] = Choice {
                    label: o,
                    weight: each,
                };
                n += 1;
            }
            n
        } else {
            out[0] = Choice {
                label: t,
                weight: 1.0,
            };
            1
        }
    }

    /// A rule type's intention label after a step aimed at `label` that reached x': the
    /// held object, else `label` if it is an object still on the floor, else the nearest
    /// floor object (`none`'s label k if there is none).
    #[inline]
    pub fn rule_next(&self, label: usize, next: Observed) -> usize {
        let k = self.objects();
        if let Some(j) = next.human_load(k) {
            j
        } else if label < k && next.status(label) == Status::Floor {
            label
        } else {
            self.nearest_object(next).unwrap_or(k)
        }
    }

    /// P(a_h | x, g) under type t, in action order.
    #[inline]
    pub fn type_action_probs(&self, t: usize, x: Observed, g: Intention) -> [f64; 5] {
        match self.types[t].form {
            Form::Boltzmann { .. } => self
                .boltzmann_of(t)
                .expect("a Boltzmann form")
                .action_probs(self, x, g),
            Form::Rule { switch, noise } => {
                let mut choices = [Choice::default(); MAX_LABELS];
                let n = self.rule_choices(x, g, switch, &mut choices);
                let mut p = [noise / 5.0; 5];
                for c in &choices[..n] {
                    p[self.rule_move(x, c.label).index()] += (1.0 - noise) * c.weight;
                }
                p
            }
            Form::Random => [0.2; 5],
        }
    }

    /// The joint P(a_h, g' | x, g) under type t of the human's action `a_h` and each next
    /// intention g' at the x' = `next` that action reached, into `out` (labels `0..=k`);
    /// returns P(a_h | x, g), the sum of what was written.
    #[inline]
    pub fn type_joint_into(
        &self,
        t: usize,
        x: Observed,
        g: Intention,
        a_h: Action,
        next: Observed,
        out: &mut IntentionDist,
    ) -> f64 {
        let k = self.objects();
        match self.types[t].form {
            Form::Boltzmann { .. } => {
                let b = self.boltzmann_of(t).expect("a Boltzmann form");
                let p = b.action_probs(self, x, g)[a_h.index()];
                b.next_intention_into(self, g, next, out);
                for q in &mut out[..=k] {
                    *q *= p;
                }
                p
            }
            Form::Rule { switch, noise } => {
                out[..=k].fill(0.0);
                let mut choices = [Choice::default(); MAX_LABELS];
                let n = self.rule_choices(x, g, switch, &mut choices);
                let mut total = 0.0;
                for c in &choices[..n] {
                    let mut p = noise / 5.0;
                    if self.rule_move(x, c.label) == a_h {
                        p += 1.0 - noise;
                    }
                    let m = c.weight * p;
                    if m > 0.0 {
                        out[self.rule_next(c.label, next)] += m;
                        total += m;
                    }
                }
                total
            }
            Form::Random => {
                out[..=k].fill(0.0);
                out[next.human_load(k).unwrap_or(k)] = 0.2;
                0.2
            }
        }
    }

    /// P(g' | x, g, a_h, x') under type t: the next intention given the action seen
    /// (normalised [`Domain::type_joint_into`]). For an action of probability 0 the choices
    /// are weighed by their prior alone, as if the move had been random.
    pub fn type_next_into(
        &self,
        t: usize,
        x: Observed,
        g: Intention,
        a_h: Action,
        next: Observed,
        out: &mut IntentionDist,
    ) {
        let k = self.objects();
        match self.types[t].form {
            Form::Boltzmann { .. } => {
                // The next intention of a Boltzmann type does not depend on the move.
                let b = self.boltzmann_of(t).expect("a Boltzmann form");
                b.next_intention_into(self, g, next, out);
            }
            Form::Rule { switch, .. } => {
                let p = self.type_joint_into(t, x, g, a_h, next, out);
                if p > 0.0 {
                    for q in &mut out[..=k] {
                        *q /= p;
                    }
                    return;
                }
                out[..=k].fill(0.0);
                let mut choices = [Choice::default(); MAX_LABELS];
                let n = self.rule_choices(x, g, switch, &mut choices);
                for c in &choices[..n] {
                    out[self.rule_next(c.label, next)] += c.weight;
                }
            }
            Form::Random => {
                out[..=k].fill(0.0);
                out[next.human_load(k).unwrap_or(k)] = 1.0;
            }
        }
    }

    /// The intention at x0 under type t: the redraw at the human's start for a Boltzmann
    /// type, the nearest object for a rule, `none` for `random`.
    pub fn type_initial(&self, t: usize) -> IntentionDist {
        self.type_restart(t, self.initial())
    }

    /// Where type t's intention restarts at x when a belief must restart there: a
    /// Boltzmann type's redraw at the human's cell; a rule's held object or nearest floor
    /// object; `random`'s held object or `none`.
    pub fn type_restart(&self, t: usize, x: Observed) -> IntentionDist {
        let k = self.objects();
        let mut p = [0.0; MAX_LABELS];
        match self.types[t].form {
            Form::Boltzmann { .. } => self
                .boltzmann_of(t)
                .expect("a Boltzmann form")
                .redraw_into(self, x, &mut p),
            Form::Rule { .. } => {
                let label = match x.human_load(k) {
                    Some(i) => i,
                    None => self.nearest_object(x).unwrap_or(k),
                };
                p[label] = 1.0;
            }
            Form::Random => p[x.human_load(k).unwrap_or(k)] = 1.0,
        }
        p
    }

    /// The intentions type t may have with x, a bit per label: those of
    /// [`Domain::consistent_intentions`], and for `random` only the held object or `none`.
    #[inline]
    pub fn type_consistent(&self, t: usize, x: Observed) -> u32 {
        let k = self.objects();
        match (self.types[t].form, x.human_load(k)) {
            (Form::Random, None) => 1 << k,
            _ => self.consistent_intentions(x),
        }
    }
}
