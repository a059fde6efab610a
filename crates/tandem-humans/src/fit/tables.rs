//! The step tables, computed once from the episodes: for every recorded step, what the
//! likelihood of each kind needs (the class of the human's move towards each goal, the
//! intention rules' facts at x', the closest-first and fickle targets), so that an
//! evaluation at new constants is a pass over small arrays.

// The forward recursion over labels reads best indexed.
#![allow(clippy::needless_range_loop)]

use tandem_model::{Action, Domain, MAX_LABELS, Observed, Status};

use super::dual::{P, Real};
use crate::record::Episode;

/// A Boltzmann step: the class of the observed move for each label's goal, and what the
/// intention rules need at x'.
#[derive(Clone, Debug)]
pub(super) struct BoltzmannStep {
    /// Per label: (Δ of the observed move, counts of the moves with Δ = 0, 1, 2), where Δ
    /// is the move's distance to the goal past the best move's; `none` is uniform.
    pub(super) class: [(u8, [u8; 3]); MAX_LABELS],
    /// The object the human holds at x', if any.
    pub(super) held_next: Option<u8>,
    /// The objects not on the floor at x' (their intentions are redrawn).
    pub(super) gone: u32,
    /// The redraw at x': `(object, distance from the human's cell)` for each floor object,
    /// as a range of `BoltzmannData::redraw`.
    pub(super) redraw: (u32, u32),
}

/// Every episode's Boltzmann steps.
#[derive(Clone, Debug)]
pub(super) struct BoltzmannData {
    pub(super) labels: usize,
    pub(super) steps: Vec<BoltzmannStep>,
    /// Each episode's steps, as a range of `steps`.
    pub(super) episodes: Vec<(usize, usize)>,
    pub(super) redraw: Vec<(u8, u32)>,
    /// The redraw at x0.
    pub(super) initial: Vec<(u8, u32)>,
    pub(super) max_distance: u32,
}

/// A rule step (closest-first, fickle).
#[derive(Clone, Debug)]
pub(super) struct RuleStep {
    /// The object the human holds at x, if any.
    pub(super) holding: Option<u8>,
    /// The floor objects at x.
    pub(super) floor: u32,
    /// The nearest floor object at x (`none`'s label if there is none).
    pub(super) nearest: u8,
    /// Per label c aimed at: whether the rule's move is the observed one.
    pub(super) matches: u32,
    /// Per label c aimed at: the intention after the step.
    pub(super) next: [u8; MAX_LABELS],
}

#[derive(Clone, Debug)]
pub(super) struct RuleData {
    pub(super) labels: usize,
    pub(super) steps: Vec<RuleStep>,
    pub(super) episodes: Vec<(usize, usize)>,
    pub(super) initial: u8,
    /// Closest-first: each episode's (moves the rule predicts, moves it does not).
    pub(super) counts: Vec<(f64, f64)>,
}

pub(super) fn redraw_list(domain: &Domain, x: Observed) -> Vec<(u8, u32)> {
    let k = domain.objects();
    (0..k)
        .filter(|&i| x.status(i) == Status::Floor)
        .map(|i| (i as u8, domain.distance(i, x.human())))
        .collect()
}

impl BoltzmannData {
    pub(super) fn new(domain: &Domain, episodes: &[Episode]) -> BoltzmannData {
        let k = domain.objects();
        let mut steps = Vec::new();
        let mut ranges = Vec::with_capacity(episodes.len());
        let mut redraw = Vec::new();
        let mut max_distance = 0;
        let initial = redraw_list(domain, domain.initial());
        for &(_, d) in &initial {
            max_distance = max_distance.max(d);
        }
        for e in episodes {
            let start = steps.len();
            for (t, s) in e.steps.iter().enumerate() {
                let x = s.x;
                let next = e.next(t);
                let h = x.human();
                let mut class = [(0u8, [0u8; 3]); MAX_LABELS];
                for (label, slot) in class.iter_mut().enumerate().take(k) {
                    let goal = if x.status(label) == Status::Human {
                        k
                    } else {
                        label
                    };
                    let d: [u32; 5] = std::array::from_fn(|a| {
                        domain.distance(goal, domain.next_cell(h, Action::from_index(a)))
                    });
                    let best = *d.iter().min().expect("five moves");
                    let mut counts = [0u8; 3];
                    for &da in &d {
                        // Moves change a distance by at most one, so Δ is 0, 1 or 2.
                        counts[((da - best) as usize).min(2)] += 1;
                    }
                    *slot = (((d[s.human.index()] - best) as u8).min(2), counts);
                }
                let list = redraw_list(domain, next);
                for &(_, d) in &list {
                    max_distance = max_distance.max(d);
                }
                let from = redraw.len() as u32;
                redraw.extend(list);
                steps.push(BoltzmannStep {
                    class,
                    held_next: next.human_load(k).map(|i| i as u8),
                    gone: (0..k)
                        .filter(|&i| next.status(i) != Status::Floor)
                        .fold(0, |m, i| m | 1 << i),
                    redraw: (from, redraw.len() as u32),
                });
            }
            ranges.push((start, steps.len()));
        }
        BoltzmannData {
            labels: k + 1,
            steps,
            episodes: ranges,
            redraw,
            initial,
            max_distance,
        }
    }

    /// The redraw distribution over `list` (floor objects with distances) into `out`.
    #[inline]
    pub(super) fn redraw_into<S: Real>(
        &self,
        list: &[(u8, u32)],
        powers: &[S],
        idle: S,
        out: &mut [S],
    ) {
        let none = self.labels - 1;
        for o in out.iter_mut() {
            *o = S::c(0.0);
        }
        if list.is_empty() {
            out[none] = S::c(1.0);
            return;
        }
        let mut total = idle;
        for &(g, d) in list {
            out[g as usize] = powers[d as usize];
            total = total + powers[d as usize];
        }
        out[none] = idle;
        for o in out.iter_mut() {
            *o = *o / total;
        }
    }

    /// The log-likelihood of episode `e` with constants (β, redraw β, idle, switch).
    pub(super) fn episode<S: Real>(&self, e: usize, theta: [S; P], powers: &[S], q: [S; 3]) -> S {
        let l = self.labels;
        let none = l - 1;
        let (idle, switch) = (theta[2], theta[3]);
        let mut alpha = [S::c(0.0); MAX_LABELS];
        self.redraw_into(&self.initial, powers, idle, &mut alpha[..l]);
        let mut ll = S::c(0.0);
        let (from, to) = self.episodes[e];
        let mut redrawn_dist = [S::c(0.0); MAX_LABELS];
        for step in &self.steps[from..to] {
            // The move's probability under each intention.
            let mut c = S::c(0.0);
            for (label, a) in alpha[..l].iter_mut().enumerate() {
                if a.is_zero() {
                    continue;
                }
                let e = if label == none {
                    S::c(0.2)
                } else {
                    let (delta, n) = step.class[label];
                    q[delta as usize]
                        / (S::c(n[0] as f64) + q[1].scale(n[1] as f64) + q[2].scale(n[2] as f64))
                };
                *a = *a * e;
                c = c + *a;
            }
            ll = ll + c.ln();
            if let Some(j) = step.held_next {
                alpha[..l].fill(S::c(0.0));
                alpha[j as usize] = S::c(1.0);
                continue;
            }
            // Kept with 1 - switch, redrawn with switch, or redrawn because gone.
            let mut redrawn = S::c(0.0);
            for (label, a) in alpha[..l].iter_mut().enumerate() {
                if a.is_zero() {
                    continue;
                }
                let v = *a / c;
                if label < none && step.gone & (1 << label) != 0 {
                    redrawn = redrawn + v;
                    *a = S::c(0.0);
                } else {
                    redrawn = redrawn + switch * v;
                    *a = (S::c(1.0) - switch) * v;
                }
            }
            let list = &self.redraw[step.redraw.0 as usize..step.redraw.1 as usize];
            self.redraw_into(list, powers, idle, &mut redrawn_dist[..l]);
            for (a, &r) in alpha[..l].iter_mut().zip(&redrawn_dist[..l]) {
                if !r.is_zero() {
                    *a = *a + redrawn * r;
                }
            }
        }
        ll
    }

    /// exp(-redraw β · d) for every distance, and (1, e^-β, e^-2β).
    pub(super) fn tables<S: Real>(&self, theta: [S; P]) -> (Vec<S>, [S; 3]) {
        let r1 = (S::c(0.0) - theta[1]).exp();
        let mut powers = Vec::with_capacity(self.max_distance as usize + 1);
        let mut p = S::c(1.0);
        for _ in 0..=self.max_distance {
            powers.push(p);
            p = p * r1;
        }
        let q1 = (S::c(0.0) - theta[0]).exp();
        (powers, [S::c(1.0), q1, q1 * q1])
    }
}

impl RuleData {
    pub(super) fn new(domain: &Domain, episodes: &[Episode]) -> RuleData {
        let k = domain.objects();
        let none = k as u8;
        let mut steps = Vec::new();
        let mut ranges = Vec::with_capacity(episodes.len());
        for e in episodes {
            let start = steps.len();
            for (t, s) in e.steps.iter().enumerate() {
                let x = s.x;
                let next = e.next(t);
                let mut matches = 0u32;
                let mut next_label = [none; MAX_LABELS];
                for (c, slot) in next_label.iter_mut().enumerate().take(k + 1) {
                    if domain.rule_move(x, c) == s.human {
                        matches |= 1 << c;
                    }
                    *slot = domain.rule_next(c, next) as u8;
                }
                steps.push(RuleStep {
                    holding: x.human_load(k).map(|i| i as u8),
                    floor: x.floor_mask(k),
                    nearest: domain.nearest_object(x).map_or(none, |i| i as u8),
                    matches,
                    next: next_label,
                });
            }
            ranges.push((start, steps.len()));
        }
        let initial = domain
            .nearest_object(domain.initial())
            .map_or(none, |i| i as u8);
        let mut data = RuleData {
            labels: k + 1,
            steps,
            episodes: ranges,
            initial,
            counts: Vec::new(),
        };
        data.counts = (0..episodes.len())
            .map(|e| data.closest_first_counts(e))
            .collect();
        data
    }

    /// The closest-first target is a point at every step: count the moves it predicts.
    pub(super) fn closest_first_counts(&self, e: usize) -> (f64, f64) {
        let (from, to) = self.episodes[e];
        let mut g = self.initial as usize;
        let (mut hit, mut miss) = (0.0, 0.0);
        for step in &self.steps[from..to] {
            let c = self.target(step, g);
            if step.matches & (1 << c) != 0 {
                hit += 1.0;
            } else {
                miss += 1.0;
            }
            g = step.next[c] as usize;
        }
        (hit, miss)
    }

    /// The label a rule type with intention g aims at before any switch: the held object,
    /// g if on the floor, else the nearest floor object (or `none`).
    #[inline]
    pub(super) fn target(&self, step: &RuleStep, g: usize) -> usize {
        match step.holding {
            Some(i) => i as usize,
            None if g < self.labels - 1 && step.floor & (1 << g) != 0 => g,
            None => step.nearest as usize,
        }
    }

    /// The log-likelihood of episode `e` as a fickle type with (switch, noise).
    pub(super) fn fickle_episode<S: Real>(&self, e: usize, switch: S, noise: S) -> S {
        let l = self.labels;
        let mut alpha = [S::c(0.0); MAX_LABELS];
        alpha[self.initial as usize] = S::c(1.0);
        let mut ll = S::c(0.0);
        let (from, to) = self.episodes[e];
        let hit = S::c(1.0) - noise + noise.scale(0.2);
        let miss = noise.scale(0.2);
        for step in &self.steps[from..to] {
            let mut next = [S::c(0.0); MAX_LABELS];
            let mut c = S::c(0.0);
            let mut add = |label: usize, m: S, next: &mut [S; MAX_LABELS]| {
                let p = if step.matches & (1 << label) != 0 {
                    hit
                } else {
                    miss
                };
                let v = m * p;
                next[step.next[label] as usize] = next[step.next[label] as usize] + v;
                c = c + v;
            };
            for g in 0..l {
                let a = alpha[g];
                if a.is_zero() {
                    continue;
                }
                let t = self.target(step, g);
                let others = if step.holding.is_none() && t < l - 1 {
                    step.floor & !(1 << t)
                } else {
                    0
                };
                if others == 0 {
                    add(t, a, &mut next);
                    continue;
                }
                add(t, a * (S::c(1.0) - switch), &mut next);
                let each = a * switch.scale(1.0 / others.count_ones() as f64);
                let mut bits = others;
                while bits != 0 {
                    let o = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    add(o, each, &mut next);
                }
            }
            ll = ll + c.ln();
            for (a, &n) in alpha[..l].iter_mut().zip(&next[..l]) {
                *a = n / c;
            }
        }
        ll
    }
}
