//! The fixed-resolution Freudenthal grid of Lovejoy (1991) over each belief simplex, with
//! barycentric interpolation and a dense numbering of its vertices.
//!
//! For a simplex over n hidden values and resolution m, a belief b is mapped to
//! `x_i = m · Σ_{j ≥ i} b_j` (so `x_0 = m ≥ x_1 ≥ ... ≥ x_{n-1} ≥ 0`); the grid vertices
//! are the integer points of that set, i.e. the beliefs with every b(y) in
//! {0, 1/m, ..., 1}. A belief lies in the sub-simplex whose vertices are `v = ⌊x⌋` and then
//! `v` plus one unit in each coordinate in decreasing order of the fractional parts `d`
//! (ties: lower coordinate first); its barycentric weights are `1 - d_(1)` and the
//! successive differences `d_(k) - d_(k+1)`. Vertices are numbered, per observed part, by
//! the combinatorial number system on `(x_1, ..., x_{n-1})`, which is also their
//! lexicographic order.

use std::ops::Range;

use tandem_pomdp::{Belief, Momdp};

use crate::error::SolverError;

/// The number of vertices of the grid of resolution `m` over a simplex of `n` values,
/// C(m + n - 1, n - 1), saturating at `u128::MAX`.
pub fn simplex_vertices(n: usize, m: u32) -> u128 {
    if n == 0 {
        return 0;
    }
    binomial_saturating(m as u128 + n as u128 - 1, n as u128 - 1)
}

/// The number of vertices of the grids of resolution `m` over every observed part of
/// `model` (one grid per x over its hidden values), saturating at `u128::MAX`.
pub fn grid_vertices(model: &Momdp, m: u32) -> u128 {
    (0..model.num_observed()).fold(0u128, |total, x| {
        total.saturating_add(simplex_vertices(model.hidden_len(x), m))
    })
}

fn binomial_saturating(n: u128, r: u128) -> u128 {
    let r = r.min(n - r);
    let mut c: u128 = 1;
    for i in 1..=r {
        // c · (n - r + i) / i is C(n - r + i, i), an integer at every step.
        match c.checked_mul(n - r + i) {
            Some(v) => c = v / i,
            None => return u128::MAX,
        }
    }
    c
}

/// `C(t + k - 1, k)` for `k < rows` and `t ≤ m`: the terms of the vertex numbering.
#[derive(Clone, Debug)]
struct Binomials {
    width: usize,
    table: Vec<u64>,
}

impl Binomials {
    fn new(rows: usize, m: usize) -> Option<Self> {
        // A grid over single values never looks anything up; do not size by m then.
        let width = if rows >= 2 { m + 1 } else { 1 };
        let mut table = Vec::new();
        // Refused, not aborted, when the allocator cannot give it (a resolution beyond any
        // memory, under a memory limit set higher than the machine has).
        table.try_reserve_exact(rows.checked_mul(width)?).ok()?;
        table.resize(rows * width, 0u64);
        for k in 0..rows {
            for t in 0..width {
                table[k * width + t] = match (k, t) {
                    (0, _) => 1,
                    (_, 0) => 0,
                    // Pascal: C(t+k-1, k) = C(t+k-2, k) + C(t+k-2, k-1).
                    _ => table[k * width + t - 1].saturating_add(table[(k - 1) * width + t]),
                };
            }
        }
        Some(Binomials { width, table })
    }

    #[inline]
    fn get(&self, k: usize, t: usize) -> u64 {
        self.table[k * self.width + t]
    }
}

/// Reusable buffers for [`FreudenthalGrid::interpolate_into`].
#[derive(Clone, Debug, Default)]
pub(crate) struct Interpolator {
    x: Vec<f64>,
    floor: Vec<u32>,
    frac: Vec<f64>,
    order: Vec<u32>,
}

/// The Freudenthal grids of one resolution over the belief simplex of every observed part
/// of a model, with vertices numbered densely: those of x are [`FreudenthalGrid::vertices_of`].
#[derive(Clone, Debug)]
pub struct FreudenthalGrid {
    resolution: u32,
    hidden_len: Vec<u32>,
    vertex_start: Vec<usize>,
    binomials: Binomials,
}

impl FreudenthalGrid {
    /// The grids of resolution `resolution` (at least 1) over `model`, refused if they
    /// would have more than `max_vertices` vertices (or more than 2^32 - 1, the most a
    /// vertex index holds). Checked before anything is allocated.
    pub fn new(
        model: &Momdp,
        resolution: u32,
        max_vertices: u64,
    ) -> Result<FreudenthalGrid, SolverError> {
        if resolution == 0 {
            return Err(SolverError::InvalidParameter {
                name: "grid resolution",
                reason: "it must be at least 1".to_string(),
            });
        }
        let limit = max_vertices.min(u32::MAX as u64);
        let vertices = grid_vertices(model, resolution);
        if vertices > limit as u128 {
            return Err(SolverError::GridTooLarge {
                resolution,
                vertices,
                limit,
            });
        }
        let n_x = model.num_observed();
        let mut vertex_start = Vec::with_capacity(n_x + 1);
        vertex_start.push(0);
        let mut max_n = 1;
        for x in 0..n_x {
            let n = model.hidden_len(x);
            max_n = max_n.max(n);
            // Each term is at most the total, which fits.
            let here = simplex_vertices(n, resolution) as usize;
            vertex_start.push(vertex_start[x] + here);
        }
        Ok(FreudenthalGrid {
            resolution,
            hidden_len: (0..n_x).map(|x| model.hidden_len(x) as u32).collect(),
            vertex_start,
            binomials: Binomials::new(max_n, resolution as usize).ok_or(
                SolverError::GridTooManyBytes {
                    resolution,
                    vertices: vertices as u64,
                    bytes: u64::try_from(FreudenthalGrid::table_bytes(model, resolution))
                        .unwrap_or(u64::MAX),
                    limit: u64::MAX,
                },
            )?,
        })
    }

    /// The bytes [`FreudenthalGrid::new`] allocates for the grids of `resolution` over
    /// `model` (the vertex offsets, the sizes and the binomial table), computed without
    /// allocating, saturating at `u128::MAX`.
    pub fn table_bytes(model: &Momdp, resolution: u32) -> u128 {
        let n_x = model.num_observed() as u128;
        let max_n = (0..model.num_observed())
            .map(|x| model.hidden_len(x))
            .max()
            .unwrap_or(1)
            .max(1) as u128;
        let width = if max_n >= 2 {
            resolution as u128 + 1
        } else {
            1
        };
        (n_x + 1) * 8 + n_x * 4 + max_n.saturating_mul(width).saturating_mul(8)
    }

    /// The resolution m.
    pub fn resolution(&self) -> u32 {
        self.resolution
    }

    /// The number of vertices over all observed parts.
    pub fn len(&self) -> usize {
        *self.vertex_start.last().unwrap_or(&0)
    }

    /// Whether the grid has no vertex (never, for a valid model).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The vertices of observed part x.
    pub fn vertices_of(&self, x: usize) -> Range<usize> {
        self.vertex_start[x]..self.vertex_start[x + 1]
    }

    /// Whether this grid was laid over a model of `model`'s shape.
    pub fn fits(&self, model: &Momdp) -> bool {
        self.hidden_len.len() == model.num_observed()
            && (0..model.num_observed()).all(|x| self.hidden_len[x] as usize == model.hidden_len(x))
    }

    /// The observed part whose grid holds vertex `v`.
    fn observed_of_vertex(&self, v: usize) -> usize {
        self.vertex_start.partition_point(|&s| s <= v) - 1
    }

    /// The coordinates `(m, x_1, ..., x_{n-1})` of the vertex numbered `rank` within the
    /// grid of x (the combinatorial number system, read greedily).
    fn unrank_into(&self, x: usize, rank: usize, coords: &mut Vec<u32>) {
        let n = self.hidden_len[x] as usize;
        let mut rest = rank as u64;
        coords.clear();
        coords.resize(n, 0);
        coords[0] = self.resolution;
        for j in 1..n {
            let k = n - j;
            let mut t = 0;
            while t < coords[j - 1] && self.binomials.get(k, t as usize + 1) <= rest {
                t += 1;
            }
            coords[j] = t;
            rest -= self.binomials.get(k, t as usize);
        }
    }

    /// The belief at vertex `v`.
    pub fn vertex(&self, v: usize) -> Belief {
        let x = self.observed_of_vertex(v);
        let mut coords = Vec::new();
        self.unrank_into(x, v - self.vertex_start[x], &mut coords);
        let mut probs = Vec::new();
        self.belief_into(&coords, &mut probs);
        Belief::from_raw(x, probs)
    }

    /// The belief of the vertex with coordinates `coords` (`coords[0]` = m).
    fn belief_into(&self, coords: &[u32], probs: &mut Vec<f64>) {
        let m = self.resolution as f64;
        let n = coords.len();
        probs.clear();
        probs.extend((0..n).map(|i| {
            let next = if i + 1 < n { coords[i + 1] } else { 0 };
            (coords[i] - next) as f64 / m
        }));
    }

    /// The vertices whose convex combination is `belief`, with their barycentric weights
    /// (positive, summing to 1), in the order of the Freudenthal walk.
    pub fn interpolate(&self, belief: &Belief) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        self.interpolate_into(
            belief.observed(),
            belief.probs(),
            &mut Interpolator::default(),
            |v, w| out.push((v, w)),
        );
        out
    }

    /// `Σ_k λ_k · values[v_k]` over the interpolating vertices `v_k` of `belief`, with their
    /// weights `λ_k`.
    pub fn interpolate_value(&self, belief: &Belief, values: &[f64]) -> f64 {
        let mut total = 0.0;
        self.interpolate_into(
            belief.observed(),
            belief.probs(),
            &mut Interpolator::default(),
            |v, w| total += w * values[v],
        );
        total
    }

    /// [`FreudenthalGrid::interpolate`] over observed part `x` with probabilities `probs`,
    /// reporting each (vertex, weight) to `out`; allocates nothing once `scratch` has grown.
    pub(crate) fn interpolate_into(
        &self,
        x: usize,
        probs: &[f64],
        scratch: &mut Interpolator,
        mut out: impl FnMut(usize, f64),
    ) {
        let base = self.vertex_start[x];
        let n = probs.len();
        if n == 1 {
            out(base, 1.0);
            return;
        }
        let m = self.resolution as f64;
        let Interpolator {
            x: coords,
            floor,
            frac,
            order,
        } = scratch;
        coords.resize(n, 0.0);
        floor.resize(n, 0);
        frac.resize(n, 0.0);
        coords[0] = m;
        let mut tail = 0.0;
        for i in (1..n).rev() {
            tail += probs[i];
            coords[i] = m * tail;
        }
        // Rounding may break x_0 ≥ x_1 ≥ ... ≥ 0 by an ulp; restore it so that every vertex
        // with a positive weight is a grid point.
        for i in 1..n {
            coords[i] = coords[i].clamp(0.0, coords[i - 1]);
            let f = coords[i].floor();
            floor[i] = f as u32;
            frac[i] = coords[i] - f;
        }
        order.clear();
        order.extend(1..n as u32);
        order.sort_unstable_by(|&a, &b| {
            frac[b as usize]
                .total_cmp(&frac[a as usize])
                .then(a.cmp(&b))
        });
        let b = &self.binomials;
        let mut rank: u64 = (1..n).map(|j| b.get(n - j, floor[j] as usize)).sum();
        let first = 1.0 - frac[order[0] as usize];
        if first > 0.0 {
            out(base + rank as usize, first);
        }
        for k in 0..n - 1 {
            let j = order[k] as usize;
            let d = frac[j];
            // From here on every fractional part is 0: the remaining weights are 0, and the
            // remaining walk could leave the simplex.
            if d <= 0.0 {
                break;
            }
            // Raising x_j by one adds C(x_j + n - j - 1, n - j - 1) to the number.
            rank += b.get(n - j - 1, floor[j] as usize + 1);
            let next = if k + 1 < n - 1 {
                frac[order[k + 1] as usize]
            } else {
                0.0
            };
            let w = d - next;
            if w > 0.0 {
                out(base + rank as usize, w);
            }
        }
    }

    /// Calls `f(x, belief probabilities)` for every vertex in `vertices`, in vertex order
    /// (which may span several observed parts).
    pub(crate) fn for_each_vertex(&self, vertices: Range<usize>, mut f: impl FnMut(usize, &[f64])) {
        let (mut coords, mut probs) = (Vec::new(), Vec::new());
        let mut v = vertices.start;
        while v < vertices.end {
            let x = self.observed_of_vertex(v);
            self.unrank_into(x, v - self.vertex_start[x], &mut coords);
            let stop = vertices.end.min(self.vertex_start[x + 1]);
            loop {
                self.belief_into(&coords, &mut probs);
                f(x, &probs);
                v += 1;
                if v == stop {
                    break;
                }
                // The next vertex in lexicographic order: raise the last coordinate that may
                // rise and reset those after it. One exists, since x has vertices left.
                let n = coords.len();
                if let Some(j) = (1..n).rev().find(|&j| coords[j] < coords[j - 1]) {
                    coords[j] += 1;
                    coords[j + 1..].fill(0);
                }
            }
        }
    }
}
