//! PBVI (Pineau, Gordon & Thrun 2003): full backups at every point of a belief set that grows
//! from b0 by exploration: by default by walks guided by the fast informed bound, as Perseus's
//! points are collected, so that the set reaches as deep as a plan goes; PBVI's own
//! one-successor-per-point expansions (greedy or stochastic) as options.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::{Deserialize, Serialize};
use tandem_pomdp::{AlphaVectorPolicy, Momdp, uniform_index};

use crate::bounds::upper_start;
use crate::core::budget::{Budget, Every};
use crate::core::run::{Solution, Solver, Step};
use crate::error::SolverError;
use crate::point_based::{BUDGET_EVERY, PointBased, SAME_POINT, backup_point, value_at};

/// How PBVI grows its belief set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Expansion {
    /// Walks from b0 that take the action best for the fast informed bound at `guided` of
    /// their steps (a uniform one otherwise), adding every new belief they reach, until the
    /// set has doubled: the set's depth grows with its size, where the two expansions below
    /// add one successor per point and so reach only logarithmically deep. An expansion whose
    /// walks find nothing new grows the set as [`Expansion::Greedy`] does.
    Guided,
    /// From each point, one random action and one sampled outcome (PBVI's SSRA).
    Stochastic,
    /// From each point, one sampled outcome of every action, keeping the one farthest (in L1)
    /// from the set (PBVI's SSEA), a uniform choice among the farthest on a tie.
    Greedy,
}

/// PBVI's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PbviConfig {
    /// The belief set grows to at most this many points.
    pub max_points: usize,
    /// How the set grows.
    pub expansion: Expansion,
    /// The set grows after every `expand_every` backup sweeps (at least 1).
    pub expand_every: u32,
    /// Guided walks restart from b0 after this many steps.
    pub walk_length: u32,
    /// The share of guided walks' steps (in [0, 1]) that take the fast informed bound's best
    /// action.
    pub guided: f64,
    /// The seed of the exploration.
    pub seed: u64,
}

impl PbviConfig {
    /// At most `max_points` points, grown by guided walks (50 steps, 90% of them guided) after
    /// every 5 sweeps, and this seed.
    pub fn new(max_points: usize, seed: u64) -> Self {
        PbviConfig {
            max_points,
            expansion: Expansion::Guided,
            expand_every: 5,
            walk_length: 50,
            guided: 0.9,
            seed,
        }
    }
}

/// PBVI: full backups at every point of a belief set that grows from {b0} by exploration.
///
/// Each step backs up every point once against the previous step's vectors; the new vectors
/// of an observed part replace its old ones (a point whose backup would lower its value keeps
/// its old best vector instead, so values at points never fall). Before every
/// `expand_every`-th step the set grows: each point proposes one successor (see
/// [`Expansion`]), added when it is not already in the set, until `max_points`.
///
/// While the set can still grow (it is not full, and its last expansion found new points or
/// some outcome of a point is not yet in it), a step reports [`Step::Incomplete`], so that a
/// run cannot stop as converged on a set that is still incomplete.
#[derive(Debug)]
pub struct Pbvi<'m> {
    core: PointBased<'m>,
    config: PbviConfig,
    rng: ChaCha8Rng,
    steps: u64,
    /// Whether the last expansion found new points and the set is not full.
    growing: bool,
    /// The fast informed bound's (s, a) table that guided expansions follow (empty for the
    /// other expansions).
    fib: Vec<f64>,
}

impl<'m> Pbvi<'m> {
    /// PBVI on `model`, its starting blind bound computed within `budget` (which stops it
    /// early, keeping a valid, looser bound); refuses a model whose discount is not below 1,
    /// or a configuration without points or with `expand_every` 0.
    pub fn new(model: &'m Momdp, config: PbviConfig, budget: &Budget) -> Result<Self, SolverError> {
        if config.max_points == 0 {
            return Err(SolverError::InvalidParameter {
                name: "points",
                reason: "PBVI needs at least one belief point".into(),
            });
        }
        if config.expand_every == 0 {
            return Err(SolverError::InvalidParameter {
                name: "expand every",
                reason: "the belief set must grow after at least 1 sweep".into(),
            });
        }
        if config.expansion == Expansion::Guided {
            if config.walk_length == 0 {
                return Err(SolverError::InvalidParameter {
                    name: "walk length",
                    reason: "guided walks need at least one step".into(),
                });
            }
            if !(0.0..=1.0).contains(&config.guided) {
                return Err(SolverError::InvalidParameter {
                    name: "guided share",
                    reason: format!("{} is not in [0, 1]", config.guided),
                });
            }
        }
        let core = PointBased::new("pbvi", model, budget)?;
        let fib = if config.expansion == Expansion::Guided && config.guided > 0.0 {
            upper_start(model, budget)?
        } else {
            Vec::new()
        };
        Ok(Pbvi {
            core,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            growing: config.max_points > 1,
            config,
            steps: 0,
            fib,
        })
    }

    /// The number of belief points.
    pub fn points(&self) -> usize {
        self.core.points.len()
    }

    fn expand(&mut self, budget: &Budget) {
        let n = self.core.points.len();
        let n_a = self.core.dynamics.num_actions();
        if self.config.expansion == Expansion::Guided {
            // Double the set (within its maximum), with a step budget for belief spaces that
            // have fewer beliefs than that.
            let target = (2 * n).min(self.config.max_points);
            let steps = 50 * (target - n) as u64 + 1000;
            let (walk_length, guided) = (self.config.walk_length, self.config.guided);
            let fib = std::mem::take(&mut self.fib);
            self.core.walks(
                &fib,
                &mut self.rng,
                walk_length,
                guided,
                target,
                steps,
                budget,
            );
            self.fib = fib;
            // Walks that follow the bound may all stay among beliefs the set has (on Tiger
            // they listen a few times, then open a door): then the set grows as PBVI's own
            // greedy expansion grows it, one farthest successor per point.
            if self.core.points.len() > n {
                return;
            }
        }
        for k in 0..n {
            if self.core.points.len() >= self.config.max_points {
                return;
            }
            let o = if self.config.expansion == Expansion::Stochastic {
                // PBVI's SSRA.
                let a = uniform_index(&mut self.rng, n_a);
                self.core.sample_outcome(k, a, &mut self.rng)
            } else {
                // The farthest candidate; ties (common on a mixed-observability model, where
                // every candidate at an observed part without points is 2 away) go to a
                // uniform choice among them, not to the first action.
                let mut best = (f64::NEG_INFINITY, 0);
                let mut ties = 0u32;
                for a in 0..n_a {
                    let o = self.core.sample_outcome(k, a, &mut self.rng);
                    let (x, idx, p) = self.core.points.posteriors.get(o);
                    let dist = self.core.points.distance(x, idx, p);
                    if dist > best.0 + SAME_POINT {
                        best = (dist, o);
                        ties = 1;
                    } else if dist >= best.0 - SAME_POINT {
                        ties += 1;
                        if uniform_index(&mut self.rng, ties as usize) == 0 {
                            best.1 = o;
                        }
                    }
                }
                best.1
            };
            self.core.add_posterior(o);
        }
    }
}

impl Solver for Pbvi<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "pbvi"
    }

    fn step(&mut self, budget: &Budget) -> Step {
        if self.steps > 0 && self.steps.is_multiple_of(self.config.expand_every as u64) {
            let before = self.core.points.len();
            self.expand(budget);
            // An expansion may find nothing new by chance; the set is complete only when it
            // is full or holds every successor of every point.
            self.growing = self.core.points.len() < self.config.max_points
                && (self.core.points.len() > before || !self.core.closed());
        }
        self.steps += 1;
        let core = &mut self.core;
        let old: Vec<f64> = (0..core.points.len())
            .map(|k| value_at(&core.lower, &core.points, k).1)
            .collect();
        let mut new = core.lower.blind_only();
        for &x in core.points.by_x.keys() {
            new.clear(x as usize);
        }
        let mut every = Every::new(BUDGET_EVERY);
        for (k, &before) in old.iter().enumerate() {
            // Abandoning the step keeps the previous vectors, the last complete iterate.
            if let Some(stop) = every.stop(budget) {
                return Step::Stopped(stop);
            }
            let (a, value) = backup_point(
                &core.dynamics,
                &core.lower,
                &core.points,
                k,
                &mut core.scratch,
            );
            let x = core.points.beliefs.observed(k);
            if value >= before {
                new.insert(x, a, &core.scratch.vector);
            } else {
                let (id, _) = value_at(&core.lower, &core.points, k);
                let (a, v) = core.lower.vector(x, id);
                let v = v.to_vec();
                new.insert(x, a, &v);
            }
        }
        core.lower = new;
        if self.growing {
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
