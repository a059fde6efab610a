//! The belief graph's growth: nodes found or made (equal beliefs share one), their starting
//! bounds (in parallel when worth it), a node's expansion into its outcomes, and the tails
//! that outcomes leave to the corners on flat models.

use std::hash::Hasher;

use rayon::prelude::*;
use tandem_pomdp::hash::FastHasher;

use super::SarsopStyleSearch;
use super::node::{Child, Edge, NONE, Node, Tail};
use crate::core::simplex::PackingLp;

/// New nodes' bounds are computed in parallel when their work (support sizes times the
/// vectors and points to scan) reaches this.
const PARALLEL_WORK: usize = 1 << 18;

/// New nodes per parallel task.
const PARALLEL_CHUNK: usize = 8;

/// On the models with corner trials, the most probability of an outcome's posterior that
/// goes into the corners (its smallest entries), so that the tree's beliefs are sparse
/// ([`SarsopStyleSearch::truncate`]), times the gap at b0 relative to its value: a tail
/// loosens the bound by up to its mass times the value's spread, so it shrinks as the gap
/// closes. Measured at 60 s on Hallway: a fixed 1e-3 gives 0.095, 1e-4 about as much, 1e-2
/// 0.101, scaled 1e-3 0.093 (and RockSample[5,5], which a fixed 1e-3 slowed from 10.2 s to
/// 19.0 s to close, 9.9 s).
const TAIL_MASS: f64 = 1e-3;

impl SarsopStyleSearch<'_> {
    /// Sets the tail mass of the next trial's new children from the bounds at b0, on the
    /// models with corner trials: the tail costs up to its mass times the value's spread, so
    /// it shrinks with the gap, [`TAIL_MASS`] times the gap relative to the value at b0.
    pub(super) fn set_tail_mass(&mut self, lo0: f64, up0: f64) {
        if self.tails_on {
            let scale = lo0.abs().max(up0.abs());
            let relative = if scale > 0.0 {
                ((up0 - lo0).max(0.0) / scale).min(1.0)
            } else {
                0.0
            };
            self.tail_mass = TAIL_MASS * relative;
        }
    }

    /// The node of belief (x, idx, p), made (with its bounds) if it is new.
    pub(super) fn node_for(&mut self, x: usize, idx: &[u32], p: &[f64]) -> u32 {
        let (n, new) = self.find_or_reserve(x, idx, p);
        if new {
            let (mut dense, mut lp) = (
                std::mem::take(&mut self.dense),
                std::mem::take(&mut self.lp),
            );
            self.nodes[n as usize] = self.initial_node(n, &mut dense, &mut lp, true);
            (self.dense, self.lp) = (dense, lp);
        }
        n
    }

    /// The node of belief (x, idx, p), and whether it is new; a new node's bounds are left
    /// for [`SarsopStyleSearch::initial_node`].
    pub(super) fn find_or_reserve(&mut self, x: usize, idx: &[u32], p: &[f64]) -> (u32, bool) {
        let mut h = FastHasher::default();
        h.write_u32(x as u32);
        for (&i, &q) in idx.iter().zip(p) {
            h.write_u32(i);
            h.write_u64((q * (1u64 << 32) as f64).round() as u64);
        }
        let key = h.finish();
        if let Some(&n) = self.dedup.get(&key) {
            let (nx, ni, np) = self.beliefs.get(n as usize);
            if nx == x && ni == idx && np.iter().zip(p).all(|(a, b)| (a - b).abs() <= 1e-12) {
                return (n, false);
            }
        }
        let n = self.nodes.len() as u32;
        self.beliefs.push(x, idx, p);
        self.nodes.push(Node {
            x: x as u32,
            edges: NONE,
            lo: f64::NEG_INFINITY,
            lo_id: 0,
            lo_checked: 0,
            lo_removals: 0,
            up: f64::INFINITY,
            up_checked: 0,
            up_epoch: 0,
            via: NONE,
            ratio: 0.0,
            own: NONE,
        });
        self.dedup.entry(key).or_insert(n);
        (n, true)
    }

    /// Node n with its bounds computed from scratch (it reads the bounds only, so new nodes
    /// can be computed in parallel). `dense` is zeroed scratch of the largest hidden length,
    /// `lp` the linear programs' scratch. Without `scan`, the upper bound is FIB's and the
    /// corners' only, and the node's first refresh scans the points.
    pub(super) fn initial_node(
        &self,
        n: u32,
        dense: &mut [f64],
        lp: &mut PackingLp,
        scan: bool,
    ) -> Node {
        let (x, idx, p) = self.beliefs.get(n as usize);
        let lo = self
            .lower
            .best_from(x, idx, p, 0)
            .expect("every observed part has a vector");
        let fib = self.fib_value(x, idx, p);
        let (saw, (via, ratio)) = if !scan {
            (self.upper.corner_value(x, idx, p), (NONE, 0.0))
        } else if self.by_lp(idx.len()) {
            (self.upper.lp_value(x, idx, p, dense, lp), (NONE, 0.0))
        } else {
            let (offset, arg) = self.upper.min_offset_arg_from(x, idx, p, 0, dense);
            (
                self.upper.corner_value(x, idx, p) + offset,
                arg.unwrap_or((NONE, 0.0)),
            )
        };
        Node {
            x: x as u32,
            edges: NONE,
            lo: lo.1,
            lo_id: lo.0,
            lo_checked: self.lower.next_id(x),
            lo_removals: self.lower.removals(x),
            up: fib.min(saw).max(lo.1),
            up_checked: if scan { self.upper.next_id(x) } else { 0 },
            up_epoch: self.upper.epoch(x),
            via,
            ratio,
            own: NONE,
        }
    }

    /// Computes the bounds of the new nodes `fresh`, in parallel (over fixed chunks, so the
    /// result never depends on the number of threads) when that is worth it.
    pub(super) fn fill_new(&mut self, fresh: &[u32]) {
        if self.corner_model() {
            // Their upper bounds wait for the first refresh that needs them.
            for &n in fresh {
                self.nodes[n as usize] =
                    self.initial_node(n, &mut [], &mut PackingLp::default(), false);
            }
            return;
        }
        let work: usize = fresh
            .iter()
            .map(|&n| {
                let (x, idx, _) = self.beliefs.get(n as usize);
                idx.len() * (self.upper.points(x) + self.lower.count(x) + 1)
            })
            .sum();
        if work < PARALLEL_WORK {
            let (mut dense, mut lp) = (
                std::mem::take(&mut self.dense),
                std::mem::take(&mut self.lp),
            );
            for &n in fresh {
                self.nodes[n as usize] = self.initial_node(n, &mut dense, &mut lp, true);
            }
            (self.dense, self.lp) = (dense, lp);
            return;
        }
        let len = self.dense.len();
        let this = &*self;
        let computed: Vec<Node> = fresh
            .par_chunks(PARALLEL_CHUNK)
            .flat_map_iter(|chunk| {
                let mut dense = vec![0.0; len];
                let mut lp = PackingLp::default();
                chunk
                    .iter()
                    .map(|&n| this.initial_node(n, &mut dense, &mut lp, true))
                    .collect::<Vec<_>>()
            })
            .collect();
        for (&n, node) in fresh.iter().zip(computed) {
            self.nodes[n as usize] = node;
        }
    }

    /// Computes node n's outcomes for every action, if not done yet.
    pub(super) fn expand(&mut self, n: u32) {
        if self.nodes[n as usize].edges != NONE {
            return;
        }
        let x = self.nodes[n as usize].x as usize;
        let (_, idx, p) = self.beliefs.get(n as usize);
        let (idx, p) = (idx.to_vec(), p.to_vec());
        let first_edge = self.edges.len() as u32;
        let mut branches = std::mem::take(&mut self.branches);
        let mut fresh = std::mem::take(&mut self.fresh);
        fresh.clear();
        for a in 0..self.d.num_actions() {
            branches.compute(&self.d, x, &idx, &p, a);
            let first = self.children.len() as u32;
            for o in 0..branches.len() {
                let ((xn, z), prob, bi, bp) = branches.get(o);
                let tail = if self.tails_on {
                    self.truncate(xn as usize, bi, bp)
                } else {
                    None
                };
                let (child, new) = match tail {
                    Some(tail) => {
                        self.tails.push(tail);
                        let (ki, kp) = (
                            std::mem::take(&mut self.kept_idx),
                            std::mem::take(&mut self.kept_p),
                        );
                        let found = self.find_or_reserve(xn as usize, &ki, &kp);
                        (self.kept_idx, self.kept_p) = (ki, kp);
                        found
                    }
                    None => {
                        if self.tails_on {
                            self.tails.push(Tail::WHOLE);
                        }
                        self.find_or_reserve(xn as usize, bi, bp)
                    }
                };
                if new {
                    fresh.push(child);
                }
                self.children.push(Child {
                    prob,
                    node: child,
                    observation: z,
                });
            }
            self.edges.push(Edge {
                reward: self.d.reward(x, &idx, &p, a),
                first,
                len: branches.len() as u32,
            });
        }
        self.fill_new(&fresh);
        self.fresh = fresh;
        self.branches = branches;
        self.nodes[n as usize].edges = first_edge;
        self.expanded_of.entry(x as u32).or_default().push(n);
        self.stats.expanded += 1;
    }

    /// Splits the posterior b = (x, idx, p) into its smallest entries, of total mass δ at most
    /// `tail_mass` (at least one entry kept), and the rest, renormalised, which it leaves in
    /// `kept_idx` and `kept_p`: b = (1 − δ) b_kept + Σ_tail b(y) e_y, so by convexity
    /// `V*(b) ≤ (1 − δ) V̄(b_kept) + Σ_tail b(y) c(y)` for any upper bound V̄ and corners c.
    /// Returns the child's [`Tail`] (1 − δ, Σ_tail b(y) c(y) with the corners as they are, and
    /// the tail's entries, pushed to the arena, for the lower bound at b itself), or `None`
    /// where no entry is that small (b is kept whole). Observations as noisy as Hallway's
    /// leave every state a little mass: without the tail, a point's ratio at another belief
    /// is set by entries of 1e-5, and nodes barely share their beliefs.
    pub(super) fn truncate(&mut self, x: usize, idx: &[u32], p: &[f64]) -> Option<Tail> {
        if idx.len() < 2 || p.iter().all(|&q| q > self.tail_mass) {
            return None;
        }
        let mut by_mass = std::mem::take(&mut self.by_mass);
        by_mass.clear();
        by_mass.extend(0..idx.len());
        by_mass.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
        let mut tail = 0.0;
        let mut cut = 0;
        for &k in &by_mass[..idx.len() - 1] {
            if tail + p[k] > self.tail_mass {
                break;
            }
            tail += p[k];
            cut += 1;
        }
        // The entries cut, in increasing order of position, are by_mass[..cut].
        by_mass.truncate(cut);
        by_mass.sort_unstable();
        let keep = 1.0 - tail;
        let first = self.d.model.states_of(x).start;
        let mut tail_up = 0.0;
        self.kept_idx.clear();
        self.kept_p.clear();
        let tail_first = self.tail_idx.len() as u32;
        let mut cuts = by_mass.iter().peekable();
        for (k, (&i, &q)) in idx.iter().zip(p).enumerate() {
            if cuts.peek() == Some(&&k) {
                cuts.next();
                tail_up += q * self.upper.corner(first + i as usize);
                self.tail_idx.push(i);
                self.tail_p.push(q);
            } else {
                self.kept_idx.push(i);
                self.kept_p.push(q / keep);
            }
        }
        self.by_mass = by_mass;
        Some(Tail {
            keep,
            up: tail_up,
            first: tail_first,
            len: cut as u32,
            ..Tail::WHOLE
        })
    }
}

/// Whether the search leaves the smallest entries of posteriors to the corners on `model`
/// (one of the models with corner trials): only where some observation is noisy (an
/// observation probability strictly between 0 and 1). There a posterior's smallest entries
/// are mostly the residue of unlikely observations, which the next observations spread
/// again whatever was cut, and cutting them lets nodes share beliefs (Hallway after 60 s:
/// gap 0.093 with tails, 0.128 without). Where every observation is certain given the state
/// and action (Tag: the robot's cell, and whether the target is in it), a posterior is the
/// predicted belief restricted to the states the observation allows, its smallest entries
/// are where the target may really be, their mass grows back under the dynamics, and a
/// subtree that rules them out plans for a world that is not there: on Tag the lower bound
/// stalled at -6.95 after 60 s with tails, and is at -6.07 after 16 s without.
pub(super) fn tails_pay(model: &tandem_pomdp::Momdp) -> bool {
    (0..model.num_states()).any(|s| {
        (0..model.num_actions()).any(|a| {
            let (_, probs) = model.observations_after(s, a);
            probs.iter().any(|&q| q > 0.0 && q < 1.0)
        })
    })
}
