//! A human whose actions come from outside the simulator: a person in the studio, a
//! learner in a Gymnasium or PettingZoo environment, a scripted client. Each step's action
//! is set through a [`HumanInput`] before the step; the human's intention (what
//! `TookIntended` is judged against, and what "the robot took the object you wanted" means
//! to a person) is not observable, so it is taken by closest-first's rule: the object the
//! human holds, otherwise the nearest floor object, kept until it leaves the floor. A
//! driven human that plays closest-first's actions is therefore closest-first, step for
//! step, event for event.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use rand::Rng;
use tandem_model::{Action, Domain, Intention, Observed};

use crate::{ClosestFirst, Human};

/// Where a driven human's next action is set.
#[derive(Clone, Debug, Default)]
pub struct HumanInput {
    next: Arc<AtomicU8>,
}

impl HumanInput {
    /// Sets the action of the next step (it stays set until changed: a human that is not
    /// told otherwise repeats it; set `Wait` to stand still).
    pub fn set(&self, action: Action) {
        self.next.store(action as u8, Ordering::Relaxed);
    }

    /// The action the next step takes.
    pub fn get(&self) -> Action {
        Action::ALL
            .get(self.next.load(Ordering::Relaxed) as usize)
            .copied()
            .unwrap_or(Action::Wait)
    }
}

/// A human driven from outside (see the module docs).
pub struct DrivenHuman {
    input: HumanInput,
    intention: ClosestFirst,
}

impl DrivenHuman {
    /// A driven human and the input that drives it (its first action is `Wait` until set).
    pub fn new() -> (DrivenHuman, HumanInput) {
        let input = HumanInput::default();
        input.set(Action::Wait);
        let human = DrivenHuman {
            input: input.clone(),
            intention: ClosestFirst::new(0.0),
        };
        (human, input)
    }
}

impl Human for DrivenHuman {
    fn reset(&mut self, domain: &Domain, x: Observed, rng: &mut dyn Rng) {
        self.intention.reset(domain, x, rng);
    }

    fn intention(&self) -> Intention {
        self.intention.intention()
    }

    fn act(&mut self, domain: &Domain, x: Observed, rng: &mut dyn Rng) -> Action {
        // Closest-first without switching draws nothing: its act only retargets here.
        let _ = self.intention.act(domain, x, rng);
        self.input.get()
    }

    fn observe(&mut self, domain: &Domain, next: Observed, rng: &mut dyn Rng) {
        self.intention.observe(domain, next, rng);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use tandem_model::Scenario;

    #[test]
    fn a_driven_human_playing_closest_firsts_moves_is_closest_first() {
        let domain = Domain::new(Scenario::embedded("paper").unwrap()).unwrap();
        let (mut driven, input) = DrivenHuman::new();
        let mut reference = ClosestFirst::new(0.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut x = domain.initial();
        driven.reset(&domain, x, &mut rng);
        reference.reset(&domain, x, &mut rng);
        for _ in 0..40 {
            let a = reference.act(&domain, x, &mut rng);
            input.set(a);
            assert_eq!(driven.intention(), reference.intention());
            assert_eq!(driven.act(&domain, x, &mut rng), a);
            // The robot waits; the human's move alone changes x.
            let (next, _) = domain.resolve(x, reference.intention(), Action::Wait, a);
            x = next;
            driven.observe(&domain, x, &mut rng);
            reference.observe(&domain, x, &mut rng);
        }
    }
}
