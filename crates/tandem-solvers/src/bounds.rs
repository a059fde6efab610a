//! The two classic bounds that point-based and search solvers start from: the fast informed
//! bound (Hauskrecht 2000), an upper bound with one alpha vector per action per observed part,
//! and the best blind policy, a lower bound with one vector per action: the value of repeating
//! that action forever.
//!
//! Both are value iterations on (s, a) tables, starting at 0, whose residual is the largest
//! absolute change of an entry in a sweep:
//!
//! - FIB: `Q(s, a) = R(s, a) + γ Σ_(x', z) max_a' Σ_s' T(s, a, s') O(a, s', z) Q(s', a')`, the
//!   observation (x', z) seen before the next action is chosen but the hidden part not;
//! - blind: `V_a(s) = R(s, a) + γ Σ_s' T(s, a, s') V_a(s')`.
//!
//! Both operators are γ-contractions in the largest-entry norm, so after a sweep with residual
//! r the fixed point is within `γ r / (1 - γ)` of the table; the reports' `upper_b0` (FIB) and
//! `lower_b0` (blind) add or subtract that margin, so they are guaranteed bounds at any
//! residual, and the solvers that start from these bounds shift the tables by it.

use rayon::prelude::*;
use tandem_pomdp::{AlphaVectorPolicy, AlphaVectors, Momdp, value_at_initial};

use crate::dynamics::Dynamics;
use crate::error::{SolverError, check_discounted};
use crate::executor::{Progress, Solution, Solved, Solver, SolverParameters, Termination, run};
use crate::sweep::Sweep;

/// States per parallel task of a Jacobi sweep (fixed, so the split never depends on the
/// machine and results are bit-identical on any number of threads).
const CHUNK_STATES: usize = 1024;

/// Sweeps an (s, a) table with a per-entry backup; returns the residual.
fn sweep_table<F>(
    n_a: usize,
    table: &mut Vec<f64>,
    next: &mut Vec<f64>,
    sweep: Sweep,
    backup: F,
) -> f64
where
    F: Fn(&[f64], usize, usize, &mut [f64]) -> f64 + Sync,
{
    match sweep {
        Sweep::GaussSeidel => {
            let mut scratch = vec![0.0; n_a];
            let mut residual = 0.0f64;
            for r in 0..table.len() {
                let (s, a) = (r / n_a, r % n_a);
                let new = backup(table, s, a, &mut scratch);
                residual = residual.max((new - table[r]).abs());
                table[r] = new;
            }
            residual
        }
        Sweep::Jacobi => {
            if next.len() != table.len() {
                *next = vec![0.0; table.len()];
            }
            let old: &[f64] = table;
            let residual = next
                .par_chunks_mut(CHUNK_STATES * n_a)
                .enumerate()
                .map(|(chunk, out)| {
                    let mut scratch = vec![0.0; n_a];
                    let first = chunk * CHUNK_STATES * n_a;
                    let mut residual = 0.0f64;
                    for (i, o) in out.iter_mut().enumerate() {
                        let r = first + i;
                        let new = backup(old, r / n_a, r % n_a, &mut scratch);
                        residual = residual.max((new - old[r]).abs());
                        *o = new;
                    }
                    residual
                })
                .reduce(|| 0.0, f64::max);
            std::mem::swap(table, next);
            residual
        }
    }
}

/// The FIB backup of entry (s, a) from table `q` (indexed `s * actions + a`).
#[inline]
fn fib_backup(d: &Dynamics<'_>, q: &[f64], s: usize, a: usize, acc: &mut [f64]) -> f64 {
    let n_a = d.num_actions();
    let row = d.row(s, a);
    let mut total = 0.0;
    let mut i = row.start;
    while i < row.end {
        // The entries of one outcome (x', z) are consecutive: sum each action's values over
        // them, then take the best action.
        let first = d.entry(i);
        let key = (first.observed, first.observation);
        let qn = &q[first.next as usize * n_a..(first.next as usize + 1) * n_a];
        for (acc, &v) in acc.iter_mut().zip(qn) {
            *acc = first.prob * v;
        }
        i += 1;
        while i < row.end {
            let e = d.entry(i);
            if (e.observed, e.observation) != key {
                break;
            }
            let qn = &q[e.next as usize * n_a..(e.next as usize + 1) * n_a];
            for (acc, &v) in acc.iter_mut().zip(qn) {
                *acc += e.prob * v;
            }
            i += 1;
        }
        let mut best = acc[0];
        for &v in &acc[1..] {
            if v > best {
                best = v;
            }
        }
        total += best;
    }
    d.model.reward(s, a) + d.model.discount() * total
}

/// The blind backup of entry (s, a): action a now and forever.
#[inline]
fn blind_backup(model: &Momdp, v: &[f64], s: usize, a: usize) -> f64 {
    let n_a = model.num_actions();
    let (next, probs) = model.successors(s, a);
    let mut acc = 0.0;
    for (&n, &p) in next.iter().zip(probs) {
        acc += p * v[n as usize * n_a + a];
    }
    model.reward(s, a) + model.discount() * acc
}

/// The margin `γ r / (1 - γ)` between a table with residual `r` and the fixed point.
pub(crate) fn margin(discount: f64, residual: f64) -> f64 {
    discount * residual / (1.0 - discount)
}

/// Alpha vectors from an (s, a) table: for each x, one vector per action over x's hidden
/// values.
fn table_vectors(model: &Momdp, table: &[f64]) -> AlphaVectors {
    let n_a = model.num_actions();
    let mut vector = Vec::new();
    AlphaVectors::from_fn(model, |x, push| {
        for a in 0..n_a {
            vector.clear();
            vector.extend(model.states_of(x).map(|s| table[s * n_a + a]));
            push(a, &vector);
        }
    })
}

/// The fast informed bound (Hauskrecht 2000): an upper bound on the optimal value, tighter
/// than QMDP's, with one alpha vector per action per observed part.
///
/// Each step is one sweep over the table Q(s, a) and returns its residual. The policy acts
/// greedily on the vectors (the first action within 1e-9 of the best); its value at a belief
/// is `max_a Σ_y b(y) Q((x, y), a)`. The solution's `upper_b0` is that value at b0 plus the
/// margin `γ r / (1 - γ)` of the last residual r, a guaranteed upper bound.
#[derive(Debug)]
pub struct FastInformedBound<'m> {
    dynamics: Dynamics<'m>,
    q: Vec<f64>,
    next: Vec<f64>,
    sweep: Sweep,
    residual: f64,
}

impl<'m> FastInformedBound<'m> {
    /// The bound of `model`; refuses a model whose discount is not below 1.
    pub fn new(model: &'m Momdp, sweep: Sweep) -> Result<Self, SolverError> {
        check_discounted("fib", model.discount())?;
        Ok(FastInformedBound {
            dynamics: Dynamics::new(model),
            q: vec![0.0; model.num_states() * model.num_actions()],
            next: Vec::new(),
            sweep,
            residual: f64::INFINITY,
        })
    }

    /// The table Q(s, a), indexed `s * actions + a`.
    pub fn q_values(&self) -> &[f64] {
        &self.q
    }

    /// One sweep; its residual.
    pub(crate) fn sweep_once(&mut self) -> f64 {
        let d = &self.dynamics;
        let n_a = d.num_actions();
        self.residual = sweep_table(
            n_a,
            &mut self.q,
            &mut self.next,
            self.sweep,
            |q, s, a, acc| fib_backup(d, q, s, a, acc),
        );
        self.residual
    }

    /// Sweeps until the residual is at most `target` (or `max_sweeps` sweeps), then raises
    /// every entry by the margin of the last residual, so that the table is a guaranteed
    /// upper bound. Returns the table and that margin.
    ///
    /// After the first sweep, `stop` is asked before each further one: the margin keeps the
    /// result an upper bound at whatever residual it stops.
    pub(crate) fn converged_upper(
        mut self,
        target: f64,
        max_sweeps: u64,
        stop: &dyn Fn() -> bool,
    ) -> (Vec<f64>, f64) {
        let mut sweeps = 0;
        while self.residual > target && sweeps < max_sweeps && !(sweeps > 0 && stop()) {
            self.sweep_once();
            sweeps += 1;
        }
        let m = margin(self.dynamics.model.discount(), self.residual);
        for v in &mut self.q {
            *v += m;
        }
        (self.q, m)
    }
}

impl Solver for FastInformedBound<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "fib"
    }

    fn parameters(&self) -> SolverParameters {
        SolverParameters::Fib { sweep: self.sweep }
    }

    fn step(&mut self) -> f64 {
        self.sweep_once()
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let model = self.dynamics.model;
        let policy = AlphaVectorPolicy::new(table_vectors(model, &self.q));
        let value_b0 = value_at_initial(model, |b| policy.vectors.value(b)).unwrap_or(f64::NAN);
        let mut solution = Solution::new(policy, value_b0);
        solution.upper_b0 = self
            .residual
            .is_finite()
            .then(|| value_b0 + margin(model.discount(), self.residual));
        solution
    }
}

/// Solves the fast informed bound of `model`.
pub fn solve_fib(
    model: &Momdp,
    sweep: Sweep,
    termination: &Termination,
    observer: impl FnMut(&Progress),
) -> Result<Solved<AlphaVectorPolicy>, SolverError> {
    Ok(run(
        FastInformedBound::new(model, sweep)?,
        termination,
        observer,
    ))
}

/// The best blind policy: for every action a, the value V_a of taking a forever, a lower
/// bound on the optimal value (it is the value of a real policy).
///
/// Each step is one sweep over the table V_a(s) and returns its residual. The policy acts
/// greedily on the vectors (one per action per observed part, the first action within 1e-9
/// of the best); its value at b0 is the best blind value there. The solution's `lower_b0`
/// subtracts the margin `γ r / (1 - γ)` of the last residual r, a guaranteed lower bound.
#[derive(Debug)]
pub struct BlindPolicy<'m> {
    model: &'m Momdp,
    /// V_a(s) at `s * actions + a`.
    v: Vec<f64>,
    next: Vec<f64>,
    sweep: Sweep,
    residual: f64,
}

impl<'m> BlindPolicy<'m> {
    /// The blind policies of `model`; refuses a model whose discount is not below 1.
    pub fn new(model: &'m Momdp, sweep: Sweep) -> Result<Self, SolverError> {
        check_discounted("blind", model.discount())?;
        Ok(BlindPolicy {
            model,
            v: vec![0.0; model.num_states() * model.num_actions()],
            next: Vec::new(),
            sweep,
            residual: f64::INFINITY,
        })
    }

    /// The table V_a(s), indexed `s * actions + a`.
    pub fn values(&self) -> &[f64] {
        &self.v
    }

    pub(crate) fn sweep_once(&mut self) -> f64 {
        let model = self.model;
        self.residual = sweep_table(
            model.num_actions(),
            &mut self.v,
            &mut self.next,
            self.sweep,
            |v, s, a, _| blind_backup(model, v, s, a),
        );
        self.residual
    }

    /// Sweeps until the residual is at most `target` (or `max_sweeps` sweeps), then lowers
    /// every entry by the margin of the last residual, so that the table is a guaranteed
    /// lower bound. Returns the table (`s * actions + a`).
    ///
    /// After the first sweep, `stop` is asked before each further one: the margin keeps the
    /// result a lower bound at whatever residual it stops.
    pub(crate) fn converged_lower(
        mut self,
        target: f64,
        max_sweeps: u64,
        stop: &dyn Fn() -> bool,
    ) -> Vec<f64> {
        let mut sweeps = 0;
        while self.residual > target && sweeps < max_sweeps && !(sweeps > 0 && stop()) {
            self.sweep_once();
            sweeps += 1;
        }
        let m = margin(self.model.discount(), self.residual);
        for v in &mut self.v {
            *v -= m;
        }
        self.v
    }
}

impl Solver for BlindPolicy<'_> {
    type Output = AlphaVectorPolicy;

    fn name(&self) -> &'static str {
        "blind"
    }

    fn parameters(&self) -> SolverParameters {
        SolverParameters::Blind { sweep: self.sweep }
    }

    fn step(&mut self) -> f64 {
        self.sweep_once()
    }

    fn finish(self) -> Solution<AlphaVectorPolicy> {
        let model = self.model;
        let policy = AlphaVectorPolicy::new(table_vectors(model, &self.v));
        let value_b0 = value_at_initial(model, |b| policy.vectors.value(b)).unwrap_or(f64::NAN);
        let mut solution = Solution::new(policy, value_b0);
        solution.lower_b0 = self
            .residual
            .is_finite()
            .then(|| value_b0 - margin(model.discount(), self.residual));
        solution
    }
}

/// Solves the best blind policy of `model`.
pub fn solve_blind(
    model: &Momdp,
    sweep: Sweep,
    termination: &Termination,
    observer: impl FnMut(&Progress),
) -> Result<Solved<AlphaVectorPolicy>, SolverError> {
    Ok(run(BlindPolicy::new(model, sweep)?, termination, observer))
}

/// The sweep kind of the starting bounds of the point-based and search solvers: Jacobi (in
/// parallel, bit-identical on any number of threads) on large models, where it is faster on
/// two cores despite needing more sweeps, Gauss-Seidel on small ones.
pub(crate) fn start_sweep(model: &Momdp) -> Sweep {
    if model.num_states() >= 20_000 {
        Sweep::Jacobi
    } else {
        Sweep::GaussSeidel
    }
}

/// The sweeps the starting bounds of the point-based and search solvers may take at most
/// (a model with a discount near 1 converges slowly; the margin keeps the bound valid).
pub(crate) const START_MAX_SWEEPS: u64 = 100_000;
