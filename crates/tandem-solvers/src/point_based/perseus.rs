//! Perseus (Spaan & Vlassis 2005): randomised point-based backups over a belief set collected
//! up front by walks from b0.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{AlphaVectorPolicy, Momdp, uniform_index};

use crate::bounds::upper_start;
use crate::core::budget::{Budget, Every};
use crate::core::run::{Solution, Solver, Step};
use crate::core::sparse::sparse_dot;
use crate::error::SolverError;
use crate::point_based::{BUDGET_EVERY, PointBased, backup_point, value_at};

/// A vector raises a point's value in Perseus when it adds more than this, relative to the
/// value's magnitude (at least 1).
const RAISES: f64 = 1e-12;

/// Perseus's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PerseusConfig {
    /// How many belief points to collect.
    pub points: usize,
    /// Random walks from b0 restart after this many steps.
    pub walk_length: u32,
    /// The share of walk steps (in [0, 1]) that take the action best for the fast informed
    /// bound at the current point; the others are uniform. Purely random walks rarely carry
    /// out a plan long enough for its value to flow back to b0 (vectors are per observed
    /// part, so a point-based value moves only along chains of points).
    pub guided: f64,
    /// The seed of the walks and of the backup order.
    pub seed: u64,
}

impl PerseusConfig {
    /// `points` points from walks of 50 steps, 90% of their steps guided, and this seed.
    pub fn new(points: usize, seed: u64) -> Self {
        PerseusConfig {
            points,
            walk_length: 50,
            guided: 0.9,
            seed,
        }
    }
}

/// Perseus: randomised point-based backups over a fixed belief set.
///
/// A stage in which some point was raised by another's vector (and so not backed up itself)
/// reports [`Step::Incomplete`]: converged means that a stage backed up every point and none
/// changed by more than the target, never that one pass found little to do.
///
/// The set is collected up front by random walks from b0 (uniform random actions, sampled
/// outcomes, restarting after `walk_length` steps) until it holds `points` distinct beliefs
/// (or the walks stop finding new ones). Each step is one Perseus stage: until every point's
/// value has not fallen below its value at the start of the stage, back up a random point
/// not yet improved, keep the new vector if it does not lower that point's value (or else the
/// point's old best vector), and mark the points of the same x the vector improves.
#[derive(Debug)]
pub struct Perseus<'m> {
    core: PointBased<'m>,
    config: PerseusConfig,
    rng: ChaCha8Rng,
}

impl<'m> Perseus<'m> {
    /// Perseus on `model`, collecting its belief set now within `budget`: the starting bounds
    /// stop iterating early (keeping valid, looser bounds) and collecting stops early,
    /// keeping the points collected so far, once the budget's interrupt flag is set, its
    /// deadline has passed or its memory limit is reached (the run loop then stops at once
    /// for the same reason). Refuses a model whose discount is not below 1, or a
    /// configuration without points or walk length.
    pub fn new(
        model: &'m Momdp,
        config: PerseusConfig,
        budget: &Budget,
    ) -> Result<Self, SolverError> {
        if config.points == 0 || config.walk_length == 0 {
            return Err(SolverError::InvalidParameter {
                name: if config.points == 0 {
                    "points"
                } else {
                    "walk length"
                },
                reason: "Perseus needs at least one belief point and one step per walk".into(),
            });
        }
        if !(0.0..=1.0).contains(&config.guided) {
            return Err(SolverError::InvalidParameter {
                name: "guided share",
                reason: format!("{} is not in [0, 1]", config.guided),
            });
        }
        let mut perseus = Perseus {
            core: PointBased::new("perseus", model, budget)?,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            config,
        };
        let fib = if perseus.config.guided > 0.0 {
            upper_start(model, budget)?
        } else {
            Vec::new()
        };
        perseus.collect(&fib, budget);
        Ok(perseus)
    }

    /// The number of belief points.
    pub fn points(&self) -> usize {
        self.core.points.len()
    }

    fn collect(&mut self, fib: &[f64], budget: &Budget) {
        // Walks stop when a budget of steps runs out, for belief spaces with few beliefs.
        let steps = 50 * self.config.points as u64 + 1000;
        let (walk_length, guided, target) = (
            self.config.walk_length,
            self.config.guided,
            self.config.points,
        );
        self.core.walks(
            fib,
            &mut self.rng,
            walk_length,
            guided,
            target,
            steps,
            budget,
        );
    }
}

impl Solver for Perseus<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "perseus"
    }

    fn step(&mut self, budget: &Budget) -> Step {
        let core = &mut self.core;
        let n = core.points.len();
        let old: Vec<f64> = (0..n)
            .map(|k| value_at(&core.lower, &core.points, k).1)
            .collect();
        let mut new = core.lower.blind_only();
        for &x in core.points.by_x.keys() {
            new.clear(x as usize);
        }
        let mut improved = vec![false; n];
        let mut todo: Vec<u32> = (0..n as u32).collect();
        let mut every = Every::new(BUDGET_EVERY);
        let mut backups = 0usize;
        while !todo.is_empty() {
            // Abandoning the stage keeps the previous vectors, the last complete iterate.
            if let Some(stop) = every.stop(budget) {
                return Step::Stopped(stop);
            }
            let pick = uniform_index(&mut self.rng, todo.len());
            let k = todo[pick] as usize;
            let x = core.points.beliefs.observed(k);
            let (a, value) = backup_point(
                &core.dynamics,
                &core.lower,
                &core.points,
                k,
                &mut core.scratch,
            );
            let vector = if value >= old[k] {
                (a, std::mem::take(&mut core.scratch.vector))
            } else {
                let (id, _) = value_at(&core.lower, &core.points, k);
                let (a, v) = core.lower.vector(x, id);
                (a, v.to_vec())
            };
            new.insert(x, vector.0, &vector.1);
            improved[k] = true;
            backups += 1;
            // Another point is done only if the new vector raises its value: a vector that
            // merely ties (the blind vectors are fixed points of their own backups) would
            // otherwise end the step before any point gained anything.
            for &j in &core.points.by_x[&(x as u32)] {
                let j = j as usize;
                if !improved[j] {
                    let (_, ji, jp) = core.points.beliefs.get(j);
                    let gain = sparse_dot(ji, jp, &vector.1) - old[j];
                    if gain > RAISES * old[j].abs().max(1.0) {
                        improved[j] = true;
                    }
                }
            }
            todo.retain(|&j| !improved[j as usize]);
            core.scratch.vector = vector.1;
        }
        core.lower = new;
        // A point raised by another point's vector was not backed up itself: it may still
        // improve by much more. Only a stage that backed up every point shows that no point
        // can improve (its largest change is then the largest improvement a backup found),
        // so only such a stage may end the run as converged.
        if backups < n {
            return Step::Incomplete;
        }
        Step::Residual(core.largest_change(&old))
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        self.core.finish()
    }

    fn bounds_b0(&self) -> Option<(f64, f64)> {
        Some((self.core.value_b0(), f64::INFINITY))
    }

    fn memory_bytes(&self) -> usize {
        self.core.heap_bytes()
    }
}
