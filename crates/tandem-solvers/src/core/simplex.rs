//! A small dense simplex method for the linear programs of exact value iteration's pruning
//! ([`LinearProgram`]) and of the search's upper bound ([`PackingLp`]).
//!
//! Both kinds of program are tiny (a belief simplex of at most a few dozen dimensions, one
//! row per hidden value or per vector) and the search solves hundreds of thousands of them a
//! second, so a dense tableau in buffers that are kept is the right tool: a general LP crate
//! would spend more on setting each program up than this spends solving it, and its solves
//! could not be told to stop. [`LinearProgram`] is the textbook two-phase simplex:
//!
//! - every row is first given a non-negative right-hand side (multiplying it by -1 turns `≤`
//!   into `≥` and back);
//! - `≤` rows get a slack variable, `≥` rows a surplus and an artificial variable, `=` rows an
//!   artificial variable; phase 1 maximises minus the sum of the artificial variables, and a
//!   program whose optimum there stays below `-FEASIBILITY_TOLERANCE` is infeasible;
//! - artificial variables left in the basis at level 0 are pivoted out (or their row, then
//!   redundant, is dropped) and phase 2 maximises the real objective.
//!
//! Pivoting follows **Bland's rule**: the entering variable is the lowest-numbered one with a
//! reduced cost above [`COST_TOLERANCE`], the leaving row the one with the smallest ratio,
//! ties going to the lowest-numbered basic variable. In exact arithmetic Bland's rule never
//! cycles, so the method terminates; in floating point a pivot cap
//! ([`LpOutcome::Stalled`]) guards against rounding-induced cycling.
//!
//! Tolerances (absolute; the programs here have coefficients of the size of the model's
//! values, far from 1e-9 in magnitude):
//!
//! - [`PIVOT_TOLERANCE`]: an entry must exceed it to serve as a pivot;
//! - [`COST_TOLERANCE`]: a reduced cost must exceed it for its variable to enter;
//! - [`FEASIBILITY_TOLERANCE`]: the phase-1 optimum may fall this far below 0 and the program
//!   still counts as feasible.

/// An entry must be larger than this to be a pivot.
pub const PIVOT_TOLERANCE: f64 = 1e-9;

/// A reduced cost must be larger than this for its variable to enter the basis.
pub const COST_TOLERANCE: f64 = 1e-9;

/// The largest sum of artificial variables a feasible program may be left with.
pub const FEASIBILITY_TOLERANCE: f64 = 1e-7;

/// How a constraint row relates its left-hand side to its right-hand side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// `a·x ≤ b`.
    LessEq,
    /// `a·x ≥ b`.
    GreaterEq,
    /// `a·x = b`.
    Equal,
}

/// What solving a linear program gave.
#[derive(Clone, Debug, PartialEq)]
pub enum LpOutcome {
    /// An optimal solution and the objective's value there.
    Optimal {
        /// The values of the variables.
        x: Vec<f64>,
        /// The objective at `x`.
        value: f64,
    },
    /// No point satisfies every constraint.
    Infeasible,
    /// The objective grows without bound over the feasible set.
    Unbounded,
    /// The pivot cap was reached (rounding made the method cycle); no answer.
    Stalled,
    /// The caller's `stop` said so between two pivots ([`LinearProgram::solve_until`]).
    Stopped,
}

/// `maximise c·x` subject to linear rows and `x ≥ 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearProgram {
    objective: Vec<f64>,
    rows: Vec<(Vec<f64>, Relation, f64)>,
}

impl LinearProgram {
    /// A program maximising `objective · x` over `x ≥ 0` (one variable per coefficient), with
    /// no constraint yet.
    pub fn maximize(objective: Vec<f64>) -> Self {
        LinearProgram {
            objective,
            rows: Vec::new(),
        }
    }

    /// Adds the row `coefficients · x (relation) rhs`.
    ///
    /// # Panics
    /// If `coefficients` does not have one entry per variable, or a number is not finite.
    pub fn constraint(
        &mut self,
        coefficients: Vec<f64>,
        relation: Relation,
        rhs: f64,
    ) -> &mut Self {
        assert_eq!(
            coefficients.len(),
            self.objective.len(),
            "a constraint needs one coefficient per variable"
        );
        assert!(
            rhs.is_finite() && coefficients.iter().all(|c| c.is_finite()),
            "constraint coefficients must be finite"
        );
        self.rows.push((coefficients, relation, rhs));
        self
    }

    /// Solves the program by the two-phase simplex method with Bland's rule.
    #[cfg(test)]
    pub fn solve(&self) -> LpOutcome {
        self.solve_until(&|| false)
    }

    /// [`LinearProgram::solve`], asking `stop` before every pivot and giving
    /// [`LpOutcome::Stopped`] once it says yes: a program with thousands of rows takes
    /// seconds.
    pub fn solve_until(&self, stop: &dyn Fn() -> bool) -> LpOutcome {
        Tableau::new(self).solve(&self.objective, stop)
    }
}

/// The dense tableau: `m` constraint rows and one objective row, each with `cols` entries and
/// the right-hand side last.
struct Tableau {
    m: usize,
    n: usize,
    cols: usize,
    /// Row-major, `(m + 1) × (cols + 1)`; row `m` is the objective row of reduced costs, whose
    /// last entry is minus the objective value.
    t: Vec<f64>,
    basis: Vec<usize>,
    /// First artificial column; artificial columns are `artificial..cols`.
    artificial: usize,
    /// Columns allowed to enter (phase 2 bars the artificial ones).
    enterable: usize,
}

impl Tableau {
    fn new(lp: &LinearProgram) -> Tableau {
        let n = lp.objective.len();
        let m = lp.rows.len();
        // Normalise signs so that every right-hand side is non-negative.
        let rows: Vec<(Vec<f64>, Relation, f64)> = lp
            .rows
            .iter()
            .map(|(a, rel, b)| {
                if *b < 0.0 {
                    let flipped = match rel {
                        Relation::LessEq => Relation::GreaterEq,
                        Relation::GreaterEq => Relation::LessEq,
                        Relation::Equal => Relation::Equal,
                    };
                    (a.iter().map(|v| -v).collect(), flipped, -b)
                } else {
                    (a.clone(), *rel, *b)
                }
            })
            .collect();
        let slacks = rows
            .iter()
            .filter(|(_, r, _)| *r != Relation::Equal)
            .count();
        let artificials = rows
            .iter()
            .filter(|(_, r, _)| *r != Relation::LessEq)
            .count();
        let cols = n + slacks + artificials;
        let width = cols + 1;
        let mut t = vec![0.0; (m + 1) * width];
        let mut basis = vec![0; m];
        let (mut slack, mut art) = (n, n + slacks);
        for (i, (a, rel, b)) in rows.iter().enumerate() {
            let row = &mut t[i * width..(i + 1) * width];
            row[..n].copy_from_slice(a);
            row[cols] = *b;
            match rel {
                Relation::LessEq => {
                    row[slack] = 1.0;
                    basis[i] = slack;
                    slack += 1;
                }
                Relation::GreaterEq => {
                    row[slack] = -1.0;
                    slack += 1;
                    row[art] = 1.0;
                    basis[i] = art;
                    art += 1;
                }
                Relation::Equal => {
                    row[art] = 1.0;
                    basis[i] = art;
                    art += 1;
                }
            }
        }
        Tableau {
            m,
            n,
            cols,
            t,
            basis,
            artificial: n + slacks,
            enterable: cols,
        }
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.t[i * (self.cols + 1) + j]
    }

    /// Sets the objective row to the reduced costs of `c` (over all columns) for the current
    /// basis.
    fn price(&mut self, c: &[f64]) {
        let width = self.cols + 1;
        let (rows, obj) = self.t.split_at_mut(self.m * width);
        obj[..self.cols].copy_from_slice(c);
        obj[self.cols] = 0.0;
        for (i, row) in rows.chunks_exact(width).enumerate() {
            let cb = c[self.basis[i]];
            if cb != 0.0 {
                for (o, &v) in obj.iter_mut().zip(row) {
                    *o -= cb * v;
                }
            }
        }
    }

    fn pivot(&mut self, r: usize, e: usize) {
        let width = self.cols + 1;
        let p = self.at(r, e);
        let mut pivot_row = self.t[r * width..(r + 1) * width].to_vec();
        for v in &mut pivot_row {
            *v /= p;
        }
        for (i, row) in self.t.chunks_exact_mut(width).enumerate() {
            if i == r {
                row.copy_from_slice(&pivot_row);
                continue;
            }
            let f = row[e];
            if f != 0.0 {
                for (v, &q) in row.iter_mut().zip(&pivot_row) {
                    *v -= f * q;
                }
                // Keep the pivot column exact.
                row[e] = 0.0;
            }
        }
        self.basis[r] = e;
    }

    /// Runs simplex pivots until optimal; `Err` with the outcome when unbounded or stalled.
    fn optimise(&mut self, stop: &dyn Fn() -> bool) -> Result<(), LpOutcome> {
        let cap = 50 * (self.m + self.cols + 1) + 1000;
        for _ in 0..cap {
            if stop() {
                return Err(LpOutcome::Stopped);
            }
            let obj = self.m;
            // Bland: the lowest-numbered column with a positive reduced cost enters.
            let Some(e) = (0..self.enterable).find(|&j| self.at(obj, j) > COST_TOLERANCE) else {
                return Ok(());
            };
            // The smallest ratio leaves; ties to the lowest-numbered basic variable.
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..self.m {
                let a = self.at(i, e);
                if a > PIVOT_TOLERANCE {
                    let ratio = self.at(i, self.cols) / a;
                    let better = match leave {
                        None => true,
                        Some((r, best)) => {
                            ratio < best - 1e-12
                                || (ratio <= best + 1e-12 && self.basis[i] < self.basis[r])
                        }
                    };
                    if better {
                        leave = Some((i, ratio));
                    }
                }
            }
            let Some((r, _)) = leave else {
                return Err(LpOutcome::Unbounded);
            };
            self.pivot(r, e);
        }
        Err(LpOutcome::Stalled)
    }

    fn solve(mut self, objective: &[f64], stop: &dyn Fn() -> bool) -> LpOutcome {
        // Phase 1: maximise minus the sum of the artificial variables.
        if self.artificial < self.cols {
            let mut c = vec![0.0; self.cols];
            c[self.artificial..].fill(-1.0);
            self.price(&c);
            if let Err(outcome) = self.optimise(stop) {
                // Phase 1 is bounded above by 0, so only a stall ends up here.
                return match outcome {
                    LpOutcome::Unbounded => LpOutcome::Stalled,
                    other => other,
                };
            }
            let phase1 = -self.at(self.m, self.cols);
            if phase1 < -FEASIBILITY_TOLERANCE {
                return LpOutcome::Infeasible;
            }
            // Drive artificial variables out of the basis; drop rows where that is impossible
            // (they are redundant).
            let mut i = 0;
            while i < self.m {
                if self.basis[i] >= self.artificial {
                    match (0..self.artificial).find(|&j| self.at(i, j).abs() > PIVOT_TOLERANCE) {
                        Some(j) => self.pivot(i, j),
                        None => {
                            self.drop_row(i);
                            continue;
                        }
                    }
                }
                i += 1;
            }
            self.enterable = self.artificial;
        }
        // Phase 2.
        let mut c = vec![0.0; self.cols];
        c[..self.n].copy_from_slice(objective);
        self.price(&c);
        if let Err(outcome) = self.optimise(stop) {
            return outcome;
        }
        let mut x = vec![0.0; self.n];
        for i in 0..self.m {
            if self.basis[i] < self.n {
                x[self.basis[i]] = self.at(i, self.cols).max(0.0);
            }
        }
        let value = objective.iter().zip(&x).map(|(c, v)| c * v).sum();
        LpOutcome::Optimal { x, value }
    }

    fn drop_row(&mut self, i: usize) {
        let width = self.cols + 1;
        self.t.drain(i * width..(i + 1) * width);
        self.basis.remove(i);
        self.m -= 1;
    }
}

/// The most pivots of a packing program before it settles for its current vertex.
fn packing_cap(m: usize, n: usize) -> usize {
    4 * (m + n) + 64
}

/// After this many pivots a packing program switches from the largest reduced cost (fast) to
/// Bland's rule (which cannot cycle).
const PACKING_DANTZIG_PIVOTS: usize = 32;

/// A packing program, `maximise w·λ subject to A λ ≤ b, λ ≥ 0` with `A`, `b` and `w`
/// non-negative, in buffers kept from one program to the next.
///
/// Starting from the slack basis (λ = 0, feasible since `b ≥ 0`), the primal simplex keeps a
/// feasible point at every pivot, so whatever ends the solve (the optimum, or the pivot cap
/// [`packing_cap`]) [`PackingLp::solve`] returns the value of a feasible λ: an under-estimate
/// of the optimum, never an over-estimate. Rounding is repaired the same way: λ is read off
/// the basis, clipped at 0 and scaled down until it satisfies every row as computed from the
/// original coefficients. Entering columns are chosen by the largest reduced cost, then after
/// [`PACKING_DANTZIG_PIVOTS`] by Bland's rule; the leaving row by the smallest ratio, ties to
/// the lowest row.
#[derive(Clone, Debug, Default)]
pub(crate) struct PackingLp {
    m: usize,
    n: usize,
    /// The original coefficients, column by column: column j at `j * m..(j + 1) * m`.
    a: Vec<f64>,
    w: Vec<f64>,
    b: Vec<f64>,
    /// The tableau, column by column: the n variables, then the m slacks, then the
    /// right-hand side, each of m entries.
    t: Vec<f64>,
    /// The reduced cost of each of the n + m columns.
    cost: Vec<f64>,
    basis: Vec<usize>,
    pivot_column: Vec<f64>,
    lambda: Vec<f64>,
}

impl PackingLp {
    /// Starts a program of `b.len()` rows with right-hand side `b` and no variable yet.
    pub fn reset(&mut self, b: &[f64]) {
        self.m = b.len();
        self.n = 0;
        self.a.clear();
        self.w.clear();
        self.b.clear();
        self.b.extend_from_slice(b);
    }

    /// The number of variables so far.
    pub fn variables(&self) -> usize {
        self.n
    }

    /// Adds a variable of weight `w` whose column is zero but at the given (row, value)
    /// entries.
    pub fn variable(&mut self, w: f64, entries: impl IntoIterator<Item = (usize, f64)>) {
        let start = self.a.len();
        self.a.resize(start + self.m, 0.0);
        for (r, v) in entries {
            self.a[start + r] = v;
        }
        self.w.push(w);
        self.n += 1;
    }

    /// The value `w·λ` of the best feasible λ found (see the type's documentation).
    pub fn solve(&mut self) -> f64 {
        let (m, n) = (self.m, self.n);
        if n == 0 || m == 0 {
            return 0.0;
        }
        let cols = n + m;
        self.t.clear();
        self.t.extend_from_slice(&self.a);
        self.t.resize((cols + 1) * m, 0.0);
        for i in 0..m {
            self.t[(n + i) * m + i] = 1.0;
        }
        self.t[cols * m..].copy_from_slice(&self.b);
        self.cost.clear();
        self.cost.extend_from_slice(&self.w);
        self.cost.resize(cols, 0.0);
        self.basis.clear();
        self.basis.extend(n..cols);
        for pivots in 0..packing_cap(m, n) {
            let entering = if pivots < PACKING_DANTZIG_PIVOTS {
                let mut best: Option<(usize, f64)> = None;
                for (j, &c) in self.cost.iter().enumerate() {
                    if c > COST_TOLERANCE && best.is_none_or(|(_, b)| c > b) {
                        best = Some((j, c));
                    }
                }
                best.map(|(j, _)| j)
            } else {
                self.cost.iter().position(|&c| c > COST_TOLERANCE)
            };
            let Some(e) = entering else {
                break;
            };
            let column = &self.t[e * m..(e + 1) * m];
            let rhs = &self.t[cols * m..];
            let mut leave: Option<(usize, f64)> = None;
            for i in 0..m {
                if column[i] > PIVOT_TOLERANCE {
                    let ratio = rhs[i] / column[i];
                    if leave.is_none_or(|(_, best)| ratio < best) {
                        leave = Some((i, ratio));
                    }
                }
            }
            // Every column is non-negative at the start and b bounds λ, so the program is
            // bounded; a column with no pivot left can only come from rounding.
            let Some((r, _)) = leave else {
                break;
            };
            self.pivot(r, e);
        }
        self.feasible_value()
    }

    /// Pivots on row `r` and column `e`.
    fn pivot(&mut self, r: usize, e: usize) {
        let m = self.m;
        self.pivot_column.clear();
        self.pivot_column
            .extend_from_slice(&self.t[e * m..(e + 1) * m]);
        let p = self.pivot_column[r];
        for column in self.t.chunks_exact_mut(m) {
            let f = column[r] / p;
            if f != 0.0 {
                for (v, &q) in column.iter_mut().zip(&self.pivot_column) {
                    *v -= f * q;
                }
                column[r] = f;
            }
        }
        // Keep the entering column exact: the unit vector of row r.
        let column = &mut self.t[e * m..(e + 1) * m];
        column.fill(0.0);
        column[r] = 1.0;
        let f = self.cost[e];
        for (j, c) in self.cost.iter_mut().enumerate() {
            *c -= f * self.t[j * m + r];
        }
        self.cost[e] = 0.0;
        self.basis[r] = e;
    }

    /// `w·λ` for λ read off the basis, clipped at 0 and scaled down to satisfy every row.
    fn feasible_value(&mut self) -> f64 {
        let (m, n) = (self.m, self.n);
        self.lambda.clear();
        self.lambda.resize(n, 0.0);
        let rhs = &self.t[(n + m) * m..];
        for (i, &j) in self.basis.iter().enumerate() {
            if j < n {
                self.lambda[j] = rhs[i].max(0.0);
            }
        }
        let mut scale = 1.0f64;
        for i in 0..m {
            let used: f64 = (0..n).map(|j| self.lambda[j] * self.a[j * m + i]).sum();
            if used > self.b[i] {
                scale = scale.max(used / self.b[i]);
            }
        }
        self.lambda
            .iter()
            .zip(&self.w)
            .map(|(l, w)| l / scale * w)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_textbook_program_has_its_optimum_at_its_vertex() {
        // max 3x + 2y  s.t.  x + y ≤ 4,  x + 3y ≤ 6,  x ≤ 3: optimum 11 at (3, 1).
        let mut lp = LinearProgram::maximize(vec![3.0, 2.0]);
        lp.constraint(vec![1.0, 1.0], Relation::LessEq, 4.0)
            .constraint(vec![1.0, 3.0], Relation::LessEq, 6.0)
            .constraint(vec![1.0, 0.0], Relation::LessEq, 3.0);
        let LpOutcome::Optimal { x, value } = lp.solve() else {
            panic!("the program has an optimum")
        };
        assert!((value - 11.0).abs() < 1e-9);
        assert!((x[0] - 3.0).abs() < 1e-9 && (x[1] - 1.0).abs() < 1e-9);
    }

    fn optimal(lp: &LinearProgram) -> (Vec<f64>, f64) {
        match lp.solve() {
            LpOutcome::Optimal { x, value } => (x, value),
            other => panic!("expected an optimum, got {other:?}"),
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn a_textbook_maximum_is_found_at_its_vertex() {
        // max 3x + 5y  s.t.  x ≤ 4,  2y ≤ 12,  3x + 2y ≤ 18  (Hillier & Lieberman): 36 at (2, 6).
        let mut lp = LinearProgram::maximize(vec![3.0, 5.0]);
        lp.constraint(vec![1.0, 0.0], Relation::LessEq, 4.0)
            .constraint(vec![0.0, 2.0], Relation::LessEq, 12.0)
            .constraint(vec![3.0, 2.0], Relation::LessEq, 18.0);
        let (x, v) = optimal(&lp);
        assert!(
            close(v, 36.0) && close(x[0], 2.0) && close(x[1], 6.0),
            "{x:?} {v}"
        );
    }

    #[test]
    fn equality_and_greater_rows_need_phase_one() {
        // min x + y (max -x - y)  s.t.  x + 2y ≥ 4,  x - y = 1: at x = 2, y = 1, value -3.
        let mut lp = LinearProgram::maximize(vec![-1.0, -1.0]);
        lp.constraint(vec![1.0, 2.0], Relation::GreaterEq, 4.0)
            .constraint(vec![1.0, -1.0], Relation::Equal, 1.0);
        let (x, v) = optimal(&lp);
        assert!(
            close(v, -3.0) && close(x[0], 2.0) && close(x[1], 1.0),
            "{x:?} {v}"
        );
    }

    #[test]
    fn a_negative_right_hand_side_is_normalised() {
        // max x  s.t.  -x ≥ -5 (x ≤ 5): 5.
        let mut lp = LinearProgram::maximize(vec![1.0]);
        lp.constraint(vec![-1.0], Relation::GreaterEq, -5.0);
        let (x, v) = optimal(&lp);
        assert!(close(v, 5.0) && close(x[0], 5.0));
    }

    #[test]
    fn contradictory_rows_are_infeasible() {
        // x + y ≤ 1 and x + y ≥ 2.
        let mut lp = LinearProgram::maximize(vec![1.0, 1.0]);
        lp.constraint(vec![1.0, 1.0], Relation::LessEq, 1.0)
            .constraint(vec![1.0, 1.0], Relation::GreaterEq, 2.0);
        assert_eq!(lp.solve(), LpOutcome::Infeasible);
    }

    #[test]
    fn an_open_direction_is_unbounded() {
        // max x + y  s.t.  x - y ≤ 1: y can grow forever.
        let mut lp = LinearProgram::maximize(vec![1.0, 1.0]);
        lp.constraint(vec![1.0, -1.0], Relation::LessEq, 1.0);
        assert_eq!(lp.solve(), LpOutcome::Unbounded);
    }

    #[test]
    fn a_degenerate_program_terminates_under_blands_rule() {
        // Beale's classic cycling example (it cycles under the largest-coefficient rule):
        // max 3/4 x1 - 20 x2 + 1/2 x3 - 6 x4 with three rows; optimum 5/4 at (1, 0, 1, 0).
        let mut lp = LinearProgram::maximize(vec![0.75, -20.0, 0.5, -6.0]);
        lp.constraint(vec![0.25, -8.0, -1.0, 9.0], Relation::LessEq, 0.0)
            .constraint(vec![0.5, -12.0, -0.5, 3.0], Relation::LessEq, 0.0)
            .constraint(vec![0.0, 0.0, 1.0, 0.0], Relation::LessEq, 1.0);
        let (x, v) = optimal(&lp);
        assert!(close(v, 1.25), "{v}");
        assert!(
            close(x[0], 1.0) && close(x[1], 0.0) && close(x[2], 1.0),
            "{x:?}"
        );
    }

    #[test]
    fn a_redundant_equality_row_is_dropped_after_phase_one() {
        // x + y = 1 stated twice; max 2x + y: 2 at (1, 0).
        let mut lp = LinearProgram::maximize(vec![2.0, 1.0]);
        lp.constraint(vec![1.0, 1.0], Relation::Equal, 1.0)
            .constraint(vec![2.0, 2.0], Relation::Equal, 2.0);
        let (x, v) = optimal(&lp);
        assert!(close(v, 2.0) && close(x[0], 1.0) && close(x[1], 0.0));
    }

    #[test]
    fn the_witness_program_of_pruning_finds_where_a_vector_wins() {
        // Vectors over a 2-state simplex: u = (1, 0), w = (0, 1), and α = (0.6, 0.6) wins in
        // the middle by 0.1: max δ s.t. (u - α)·b + δ ≤ 0, (w - α)·b + δ ≤ 0, b1 + b2 = 1,
        // with δ = d+ - d-.
        let mut lp = LinearProgram::maximize(vec![0.0, 0.0, 1.0, -1.0]);
        lp.constraint(vec![0.4, -0.6, 1.0, -1.0], Relation::LessEq, 0.0)
            .constraint(vec![-0.6, 0.4, 1.0, -1.0], Relation::LessEq, 0.0)
            .constraint(vec![1.0, 1.0, 0.0, 0.0], Relation::Equal, 1.0);
        let (x, v) = optimal(&lp);
        assert!(close(v, 0.1), "{v}");
        assert!(close(x[0], 0.5) && close(x[1], 0.5), "{x:?}");
    }

    #[test]
    fn a_stop_request_ends_the_solve_between_pivots() {
        let mut lp = LinearProgram::maximize(vec![3.0, 2.0]);
        lp.constraint(vec![1.0, 1.0], Relation::LessEq, 4.0);
        assert_eq!(lp.solve_until(&|| true), LpOutcome::Stopped);
        // Here one pivot (x enters, the row's slack leaves) and one more check (no column
        // enters) reach the optimum 12 at (4, 0): a stop at the third check comes too late.
        let pivots = std::cell::Cell::new(0);
        let outcome = lp.solve_until(&|| {
            pivots.set(pivots.get() + 1);
            pivots.get() > 2
        });
        assert!(
            matches!(outcome, LpOutcome::Optimal { value, .. } if close(value, 12.0)),
            "{outcome:?}"
        );
    }

    /// A packing program from dense columns.
    fn packing(b: &[f64], columns: &[(f64, &[f64])]) -> PackingLp {
        let mut lp = PackingLp::default();
        lp.reset(b);
        for (w, a) in columns {
            lp.variable(*w, a.iter().copied().enumerate());
        }
        lp
    }

    #[test]
    fn a_packing_program_combines_columns_where_one_alone_falls_short() {
        // b = (1/4, 1/2, 1/4) is half of (1/2, 1/2, 0) plus half of (0, 1/2, 1/2): both
        // columns at 1/2 give 1, where either alone reaches 1/2 (its first row binds).
        let mut lp = packing(
            &[0.25, 0.5, 0.25],
            &[(1.0, &[0.5, 0.5, 0.0]), (1.0, &[0.0, 0.5, 0.5])],
        );
        assert!(close(lp.solve(), 1.0));
        // The textbook program: max 3x + 2y, x + y ≤ 4, x + 3y ≤ 6, x ≤ 3; 11 at (3, 1).
        let mut lp = packing(
            &[4.0, 6.0, 3.0],
            &[(3.0, &[1.0, 1.0, 1.0]), (2.0, &[1.0, 3.0, 0.0])],
        );
        assert!(close(lp.solve(), 11.0));
        // No variable: 0; the buffers are reused from one program to the next.
        lp.reset(&[1.0]);
        assert_eq!(lp.solve(), 0.0);
    }

    #[test]
    fn packing_programs_reach_the_general_simplex_optimum_and_never_exceed_it() {
        use rand_chacha::ChaCha8Rng;
        use rand_chacha::rand_core::{Rng, SeedableRng};
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut lp = PackingLp::default();
        for case in 0..300 {
            let m = 1 + case % 6;
            let n = 1 + (case * 7) % 13;
            let b: Vec<f64> = (0..m).map(|_| 0.05 + unit()).collect();
            let columns: Vec<(f64, Vec<f64>)> = (0..n)
                .map(|_| {
                    let a = (0..m)
                        .map(|_| if unit() < 0.4 { 0.0 } else { unit() })
                        .collect();
                    (unit(), a)
                })
                .collect();
            lp.reset(&b);
            let mut general = LinearProgram::maximize(columns.iter().map(|c| c.0).collect());
            for (i, &bi) in b.iter().enumerate() {
                general.constraint(
                    columns.iter().map(|c| c.1[i]).collect(),
                    Relation::LessEq,
                    bi,
                );
            }
            for (w, a) in &columns {
                lp.variable(*w, a.iter().copied().enumerate());
            }
            let value = lp.solve();
            // A column of zeros with a positive weight makes the program unbounded; the
            // packing program then stops at its last vertex, still feasible.
            match general.solve() {
                LpOutcome::Optimal { value: best, .. } => {
                    assert!(value <= best + 1e-9, "case {case}: {value} above {best}");
                    assert!(value >= best - 1e-7, "case {case}: {value} below {best}");
                }
                LpOutcome::Unbounded => assert!(value.is_finite()),
                other => panic!("case {case}: {other:?}"),
            }
        }
    }
}
