//! The state space: the reachable observed parts x, densely indexed, and per x the
//! intentions reachable with it; states (x, y) numbered x by x, intentions in label order.

use std::collections::VecDeque;

use tandem_pomdp::hash::FastMap;

use crate::domain::Domain;
use crate::limits::{IntentionDist, MAX_LABELS};
use crate::state::{Action, Intention, Observed};

/// The reachable states of a domain, with O(1) maps between states and indices.
///
/// x are numbered in the order a breadth-first search from the initial x discovers them;
/// the states of x are its reachable hidden values (type, intention) ordered by type, then
/// by label (objects by index, then `none`). With one type, state `first_state(x) + i` has
/// the i-th reachable label of x.
#[derive(Clone, Debug)]
pub struct StateSpace {
    objects: usize,
    types: usize,
    observed: Vec<Observed>,
    index: FastMap<u64, u32>,
    /// The reachable intention labels of each (x, type), at `x * types + t`, a bit per
    /// label (17 labels at most).
    masks: Vec<u32>,
    first_state: Vec<usize>,
    state_observed: Vec<u32>,
    state_label: Vec<u8>,
    /// Each state's type; empty with one type.
    state_type: Vec<u8>,
}

/// The bits of the labels with positive probability.
#[inline]
pub(crate) fn support(dist: &[f64]) -> u32 {
    let mut m = 0;
    for (l, &p) in dist.iter().enumerate() {
        if p > 0.0 {
            m |= 1 << l;
        }
    }
    m
}

impl StateSpace {
    /// Enumerates the (x, y) pairs reachable from the initial states, over every robot
    /// action and every human action of non-zero probability under the human model (each
    /// type's, for every type: the type never changes).
    pub fn enumerate(domain: &Domain) -> StateSpace {
        Self::enumerate_until(domain, &|| false)
            .unwrap_or_else(|| unreachable!("an enumeration that is never stopped finishes"))
    }

    /// [`StateSpace::enumerate`], asking `stop` every 1,024 observed parts whether to give
    /// up (a Ctrl-C while a large scenario is enumerated): `None` then.
    pub fn enumerate_until(domain: &Domain, stop: &dyn Fn() -> bool) -> Option<StateSpace> {
        let k = domain.objects();
        let types = domain.num_types();
        let x0 = domain.initial();
        let mut observed = vec![x0];
        let mut index = FastMap::default();
        index.insert(x0.key(), 0u32);
        let mut masks: Vec<u32> = (0..types)
            .map(|t| support(&domain.type_initial(t)[..=k]))
            .collect();
        let mut dist: IntentionDist = [0.0; MAX_LABELS];
        let mut done = vec![0u32; types];
        let mut queue = VecDeque::from([0usize]);
        let mut succ = [Observed::new(0, 0, &[]); 25];
        let mut new = vec![0u32; types];
        let mut visits = 0u64;
        while let Some(xi) = queue.pop_front() {
            visits += 1;
            if visits.is_multiple_of(1024) && stop() {
                return None;
            }
            let mut any = false;
            for t in 0..types {
                new[t] = masks[xi * types + t] & !done[xi * types + t];
                done[xi * types + t] |= new[t];
                any |= new[t] != 0;
            }
            if !any {
                continue;
            }
            let x = observed[xi];
            if domain.is_terminal(x) {
                continue;
            }
            // x' depends on (x, a_r, a_h) only; the intention decides which a_h are possible
            // and which intentions follow.
            for (j, s) in succ.iter_mut().enumerate() {
                *s = domain
                    .resolve(
                        x,
                        Intention::None,
                        Action::from_index(j / 5),
                        Action::from_index(j % 5),
                    )
                    .0;
            }
            for (t, &new_t) in new.iter().enumerate() {
                let boltzmann = domain.boltzmann_of(t);
                for label in 0..=k {
                    if new_t & (1 << label) == 0 {
                        continue;
                    }
                    let g = Intention::from_label(label, k);
                    let ph = domain.type_action_probs(t, x, g);
                    for (a_h, &p) in ph.iter().enumerate() {
                        if p == 0.0 {
                            continue;
                        }
                        for a_r in 0..5 {
                            let next = succ[a_r * 5 + a_h];
                            match &boltzmann {
                                Some(b) => b.next_intention_into(domain, g, next, &mut dist),
                                None => {
                                    domain.type_joint_into(
                                        t,
                                        x,
                                        g,
                                        Action::from_index(a_h),
                                        next,
                                        &mut dist,
                                    );
                                }
                            }
                            let m = support(&dist[..=k]);
                            let j = *index.entry(next.key()).or_insert_with(|| {
                                observed.push(next);
                                masks.extend(std::iter::repeat_n(0, types));
                                done.extend(std::iter::repeat_n(0, types));
                                (observed.len() - 1) as u32
                            }) as usize;
                            let slot = &mut masks[j * types + t];
                            if *slot | m != *slot {
                                *slot |= m;
                                queue.push_back(j);
                            }
                        }
                    }
                }
            }
        }
        let mut first_state = Vec::with_capacity(observed.len() + 1);
        let mut state_observed = Vec::new();
        let mut state_label = Vec::new();
        let mut state_type = Vec::new();
        for x in 0..observed.len() {
            first_state.push(state_observed.len());
            for t in 0..types {
                let m = masks[x * types + t];
                for label in 0..MAX_LABELS {
                    if m & (1 << label) != 0 {
                        state_observed.push(x as u32);
                        state_label.push(label as u8);
                        if types > 1 {
                            state_type.push(t as u8);
                        }
                    }
                }
            }
        }
        first_state.push(state_observed.len());
        Some(StateSpace {
            objects: k,
            types,
            observed,
            index,
            masks,
            first_state,
            state_observed,
            state_label,
            state_type,
        })
    }

    /// The number of types T: each x has at most T · (k + 1) states.
    pub fn num_types(&self) -> usize {
        self.types
    }

    /// |X|, the number of reachable observed parts.
    pub fn num_observed(&self) -> usize {
        self.observed.len()
    }

    /// |S|, the number of reachable states (x, y).
    pub fn num_states(&self) -> usize {
        self.state_observed.len()
    }

    /// The observed part with index `x`.
    #[inline]
    pub fn observed(&self, x: usize) -> Observed {
        self.observed[x]
    }

    /// The index of an observed part, if it is reachable.
    #[inline]
    pub fn index_of(&self, x: Observed) -> Option<usize> {
        self.index.get(&x.key()).map(|&i| i as usize)
    }

    /// The intention labels reachable with x under any type, a bit per label.
    #[inline]
    pub fn mask(&self, x: usize) -> u32 {
        self.masks[x * self.types..(x + 1) * self.types]
            .iter()
            .fold(0, |a, &m| a | m)
    }

    /// The intention labels reachable with x under type t, a bit per label.
    #[inline]
    pub fn type_mask(&self, x: usize, t: usize) -> u32 {
        self.masks[x * self.types + t]
    }

    /// The first state of x; its states are `first_state(x)..first_state(x + 1)`.
    #[inline]
    pub fn first_state(&self, x: usize) -> usize {
        self.first_state[x]
    }

    /// The offsets of each x's states (`num_observed() + 1` entries).
    pub fn first_states(&self) -> &[usize] {
        &self.first_state
    }

    /// The state (x, g) of the first type, if g is reachable with x (with one type, the
    /// state (x, g)).
    #[inline]
    pub fn state(&self, x: usize, g: Intention) -> Option<usize> {
        self.state_of_label(x, g.label(self.objects))
    }

    /// The state (x, type t, g), if it is reachable.
    #[inline]
    pub fn typed_state(&self, x: usize, t: usize, g: Intention) -> Option<usize> {
        self.state_of(x, t, g.label(self.objects))
    }

    /// The state of x whose intention has this label under the first type, if it is
    /// reachable (with one type, the state of that label).
    #[inline]
    pub fn state_of_label(&self, x: usize, label: usize) -> Option<usize> {
        self.state_of(x, 0, label)
    }

    /// The state of x with type t and this intention label, if it is reachable.
    #[inline]
    pub fn state_of(&self, x: usize, t: usize, label: usize) -> Option<usize> {
        let masks = &self.masks[x * self.types..(x + 1) * self.types];
        let m = masks[t];
        if m & (1 << label) == 0 {
            return None;
        }
        let before: usize = masks[..t].iter().map(|m| m.count_ones() as usize).sum();
        Some(self.first_state[x] + before + (m & ((1u32 << label) - 1)).count_ones() as usize)
    }

    /// The observed part and intention of state s.
    #[inline]
    pub fn decode(&self, s: usize) -> (usize, Intention) {
        (
            self.state_observed[s] as usize,
            Intention::from_label(self.state_label[s] as usize, self.objects),
        )
    }

    /// The observed part, type and intention of state s.
    #[inline]
    pub fn decode_typed(&self, s: usize) -> (usize, usize, Intention) {
        let (x, g) = self.decode(s);
        (x, self.state_type(s), g)
    }

    /// The type of state s (0 with one type).
    #[inline]
    pub fn state_type(&self, s: usize) -> usize {
        self.state_type.get(s).map_or(0, |&t| t as usize)
    }

    /// The intentions of x, in the order of its states (with several types, each type's in
    /// turn).
    pub fn intentions(&self, x: usize) -> impl Iterator<Item = Intention> + '_ {
        self.hidden(x).map(|(_, g)| g)
    }

    /// The hidden values (type, intention) of x, in the order of its states.
    pub fn hidden(&self, x: usize) -> impl Iterator<Item = (usize, Intention)> + '_ {
        let masks = &self.masks[x * self.types..(x + 1) * self.types];
        masks.iter().enumerate().flat_map(move |(t, &m)| {
            (0..MAX_LABELS)
                .filter(move |l| m & (1 << l) != 0)
                .map(move |l| (t, Intention::from_label(l, self.objects)))
        })
    }

    /// Every state's intention label, in state order (a flat table for hot loops).
    pub fn labels(&self) -> &[u8] {
        &self.state_label
    }
}
