//! `tandem.Policy`: a policy of a model (solved by tandem, or read from a tandem or SARSOP
//! policy file) that maps a belief to an action, with its value, its alpha vectors as numpy
//! arrays, and files and pickling in tandem's and SARSOP's formats.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use tandem_pomdp::format::sarsop_policy::to_sarsop_policy_string;
use tandem_pomdp::{AlphaVectorPolicy, AlphaVectors};
use tandem_solvers::policy_file::{self, PolicyFile, PolicyPayload};
use tandem_solvers::{SolvedPolicy, SolverSpec};

use crate::belief::Belief;
use crate::error::{Failure, error};
use crate::model::Model;
use crate::report::Report;

/// What acts: a tandem policy (any solver's) or SARSOP's alpha vectors.
pub(crate) enum Acting {
    /// A policy of tandem's, with what it was solved with (its policy file is built from
    /// the two when it is written or pickled).
    Tandem {
        /// The solver, its settings and its target.
        spec: SolverSpec,
        /// The policy.
        policy: SolvedPolicy,
    },
    /// Alpha vectors from a SARSOP `.policy` file.
    Sarsop(AlphaVectorPolicy),
}

impl Acting {
    pub(crate) fn policy(&self) -> &dyn tandem_pomdp::Policy {
        match self {
            Acting::Tandem { policy, .. } => policy,
            Acting::Sarsop(p) => p,
        }
    }

    fn vectors(&self) -> Option<&AlphaVectors> {
        match self {
            Acting::Tandem { policy, .. } => policy.alpha_vectors().map(|p| &p.vectors),
            Acting::Sarsop(p) => Some(&p.vectors),
        }
    }

    fn kind(&self) -> &'static str {
        match self {
            Acting::Tandem { policy, .. } => PolicyPayload::from(policy).kind(),
            Acting::Sarsop(_) => "alpha vectors",
        }
    }
}

/// A policy of a model: `action(belief)` is the action to take, `value(belief)` the
/// policy's estimate of the value there. Solve one with `tandem.solve`, or read one with
/// `Policy.load` (tandem's policy files and SARSOP's `.policy` files). Picklable.
#[pyclass(module = "tandem", frozen)]
pub struct Policy {
    pub(crate) model: Py<Model>,
    pub(crate) acting: Acting,
    /// The solver's name (`sarsop-file` for vectors read from a SARSOP file).
    pub(crate) solver: String,
    /// The report of the solve, when the policy was solved in this process.
    pub(crate) report: Option<Py<Report>>,
    /// The random stream of `action` for policies that randomise or plan online (POMCP);
    /// deterministic policies never draw from it.
    rng: Mutex<ChaCha8Rng>,
}

impl Policy {
    pub(crate) fn new(
        model: Py<Model>,
        acting: Acting,
        solver: String,
        report: Option<Py<Report>>,
    ) -> Policy {
        Policy {
            model,
            acting,
            solver,
            report,
            rng: Mutex::new(ChaCha8Rng::seed_from_u64(0)),
        }
    }

    /// Checks that `belief` belongs to this policy's model.
    fn check(&self, belief: &Belief) -> PyResult<()> {
        if self.model.is(&belief.model) || self.model.get().same_as(belief.model.get()) {
            Ok(())
        } else {
            Err(error(format!(
                "the belief is of {}, but the policy acts on {}",
                belief.model.get().label,
                self.model.get().label
            )))
        }
    }

    /// The bytes of the policy in `format` ("tandem" or "sarsop").
    fn encode(&self, format: &str) -> Result<Vec<u8>, Failure> {
        let model = self.model.get();
        match (format, &self.acting) {
            ("tandem", Acting::Tandem { spec, policy }) => {
                let file = PolicyFile {
                    solver: spec.name().to_string(),
                    spec: spec.clone(),
                    fingerprint: model.fingerprint_value(),
                    payload: PolicyPayload::from(policy),
                };
                Ok(policy_file::encode(&file))
            }
            ("tandem", Acting::Sarsop(_)) => Err(Failure::new(
                "vectors read from a SARSOP file can only be written as sarsop",
            )),
            ("sarsop", acting) => match acting.vectors() {
                Some(v) => to_sarsop_policy_string(v, &model.momdp, &model.label)
                    .map(String::into_bytes)
                    .map_err(|e| Failure::new(e.to_string())),
                None => Err(Failure::new(format!(
                    "a {} policy ({}) has no alpha vectors to write as a SARSOP policy",
                    acting.kind(),
                    self.solver
                ))),
            },
            (other, _) => Err(Failure::new(format!(
                "unknown policy format `{other}` (use tandem or sarsop)"
            ))),
        }
    }
}

/// Reads policy bytes for `model` (`name` names them in messages) as every front end does
/// (`tandem-io`): SARSOP's XML or tandem's file, checked against the model.
fn decode(model: &Model, bytes: &[u8], name: &str) -> Result<(Acting, String), Failure> {
    let limits = tandem_io::Limits::default().spelled(tandem_io::Spelling::Keyword);
    let loaded = tandem_io::policy_from_bytes(
        std::path::Path::new(name),
        bytes,
        &model.io_model(),
        &limits,
    )?;
    acting(loaded)
}

/// What a loaded policy acts as: tandem's policy with its specification, or SARSOP's
/// vectors (which come without one).
fn acting(loaded: tandem_io::LoadedPolicy) -> Result<(Acting, String), Failure> {
    let acting = match (loaded.spec, loaded.policy) {
        (Some(spec), policy) => Acting::Tandem { spec, policy },
        (None, SolvedPolicy::AlphaVectors(p)) => Acting::Sarsop(p),
        (None, other) => {
            return Err(Failure::new(format!(
                "a {} policy without its solver's settings",
                PolicyPayload::from(&other).kind()
            )));
        }
    };
    Ok((acting, loaded.solver))
}

/// Restores a pickled policy (see `Policy.__reduce__`).
#[pyfunction]
pub fn _restore_policy(
    py: Python<'_>,
    model: Bound<'_, Model>,
    bytes: &[u8],
    name: &str,
) -> PyResult<Policy> {
    let m = model.get();
    let (acting, solver) = py.detach(|| decode(m, bytes, name))?;
    Ok(Policy::new(model.unbind(), acting, solver, None))
}

#[pymethods]
impl Policy {
    /// Reads a policy file for `model`: a tandem policy file (as `tandem solve -o` and
    /// `Policy.save` write them), refused for another model, or a SARSOP `.policy` file
    /// (as `pomdpsol` writes them), checked against the model (vector lengths, actions,
    /// observed values, finite numbers). Errors name the file, line and column.
    ///
    /// The file is read to at most `max_memory` bytes (an int, or a size such as "100M"; 8G
    /// by default), off the GIL; Ctrl-C stops the read.
    #[staticmethod]
    #[pyo3(signature = (path, model, *, max_memory = None))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        model: Bound<'_, Model>,
        max_memory: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Policy> {
        let limit = crate::load::max_bytes(max_memory)?;
        let m = model.get();
        let io = m.io_model();
        let (acting, solver) =
            crate::load::interruptibly(py, limit, &path.display().to_string(), |limits| {
                acting(tandem_io::policy_for(&path, &io, limits)?)
            })?;
        Ok(Policy::new(model.unbind(), acting, solver, None))
    }

    /// The action (an index into `model.action_names`) to take at `belief`.
    fn action(&self, belief: &Bound<'_, Belief>) -> PyResult<usize> {
        let belief = belief.get();
        self.check(belief)?;
        let mut rng = self.rng.lock().unwrap_or_else(|p| p.into_inner());
        Ok(self.acting.policy().action(&belief.inner, &mut *rng))
    }

    /// The policy's estimate of the value at `belief`; None for a policy without one (the
    /// MMDP's joint actions, POMCP).
    fn value(&self, belief: &Bound<'_, Belief>) -> PyResult<Option<f64>> {
        let belief = belief.get();
        self.check(belief)?;
        Ok(self.acting.policy().value(&belief.inner))
    }

    /// Reseeds the random stream of `action` (used by policies that plan online).
    fn seed(&self, seed: u64) {
        *self.rng.lock().unwrap_or_else(|p| p.into_inner()) = ChaCha8Rng::seed_from_u64(seed);
    }

    /// The alpha vectors of observed part `x` (0 for a plain POMDP), as `(actions,
    /// values)`: an int64 array of K actions and a (K, hidden_len(x)) array; the value at
    /// a belief b of x is `max(values @ b.probs)`. Raises `tandem.Error` for a policy
    /// without vectors (the belief-MDP's grid, the MMDP's table, POMCP).
    #[pyo3(signature = (x = 0))]
    fn alpha_vectors<'py>(
        &self,
        py: Python<'py>,
        x: usize,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyAny>)> {
        let Some(vectors) = self.acting.vectors() else {
            return Err(error(format!(
                "a {} policy ({}) has no alpha vectors",
                self.acting.kind(),
                self.solver
            )));
        };
        let m = &self.model.get().momdp;
        if x >= m.num_observed() {
            return Err(error(format!(
                "observed part {x} is out of range (the model has {})",
                m.num_observed()
            )));
        }
        let len = m.hidden_len(x);
        let mut actions = Vec::with_capacity(vectors.count(x));
        let mut values = Vec::with_capacity(vectors.count(x) * len);
        for (a, v) in vectors.vectors(x) {
            actions.push(a as i64);
            values.extend_from_slice(v);
        }
        let k = actions.len();
        Ok((
            PyArray1::from_vec(py, actions),
            PyArray1::from_vec(py, values).reshape([k, len])?.into_any(),
        ))
    }

    /// The model the policy acts on.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// The solver that computed the policy (`sarsop-file` for a SARSOP file).
    #[getter]
    fn solver(&self) -> &str {
        &self.solver
    }

    /// What kind of policy this is: "alpha vectors", "belief grid", "joint-action table",
    /// "MDP greedy table" or "POMCP settings (online planner)".
    #[getter]
    fn kind(&self) -> &'static str {
        self.acting.kind()
    }

    /// The solve's report (a `tandem.Report`), for a policy solved in this process; None
    /// for one read from a file.
    #[getter]
    fn report(&self, py: Python<'_>) -> Option<Py<Report>> {
        self.report.as_ref().map(|r| r.clone_ref(py))
    }

    /// Writes the policy: `format` "tandem" (the policy file `tandem simulate --policy`
    /// reads; the default) or "sarsop" (SARSOP's `.policy` XML, for policies with alpha
    /// vectors; the default, and the only choice, for vectors read from a SARSOP file).
    /// Written through a temporary file and a rename.
    #[pyo3(signature = (path, format = None))]
    fn save(&self, py: Python<'_>, path: PathBuf, format: Option<&str>) -> PyResult<()> {
        let format = format.unwrap_or(match self.acting {
            Acting::Sarsop(_) => "sarsop",
            Acting::Tandem { .. } => "tandem",
        });
        let output = tandem_io::Output::new(&path);
        output
            .check(&self.model.get().file)
            .map_err(Failure::from)?;
        py.detach(|| {
            output
                .write_bytes(&self.encode(format)?)
                .map_err(Failure::from)
        })?;
        Ok(())
    }

    /// Pickles as the policy's file (tandem's, or SARSOP's for vectors read from one) with
    /// its model.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let format = match self.acting {
            Acting::Sarsop(_) => "sarsop",
            Acting::Tandem { .. } => "tandem",
        };
        let bytes = py.detach(|| self.encode(format))?;
        let restore = py.import("tandem")?.getattr("_restore_policy")?;
        let args = (
            self.model.clone_ref(py),
            PyBytes::new(py, &bytes),
            self.solver.as_str(),
        )
            .into_pyobject(py)?;
        Ok((restore, args))
    }

    fn __repr__(&self) -> String {
        format!(
            "<tandem.Policy {} ({}) of {}>",
            self.solver,
            self.acting.kind(),
            self.model.get().label
        )
    }
}
