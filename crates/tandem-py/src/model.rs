//! `tandem.Model`, `tandem.CSR` and `tandem.load`: models by name, from files, from text and
//! from numpy arrays; their sizes, names and tables as numpy arrays; writing and pickling
//! through tandem's own formats.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1, PyArrayLike2, PyArrayLike3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyString, PyTuple};
use tandem_model::DomainModel;
use tandem_pomdp::{Momdp, Names};

use crate::arrays::{self, RawRows, Tables};
use crate::belief::Belief;
use crate::error::{Failure, error};
use crate::load::{self, Loaded, Source, max_bytes};
use tandem_io::Output;

/// A POMDP, or the arranging-objects mission as a mixed-observability POMDP (MOMDP): states
/// (x, y) with x seen and y hidden. Load one with `tandem.load`, build one with
/// `Model.from_arrays`; it is immutable, picklable, and safe to share between threads.
#[pyclass(module = "tandem", frozen)]
pub struct Model {
    pub(crate) momdp: Arc<Momdp>,
    pub(crate) domain: Option<Arc<DomainModel>>,
    pub(crate) label: String,
    pub(crate) source: Source,
    /// The file the model was read from: no `save` may replace it.
    pub(crate) file: Option<PathBuf>,
    fingerprint: OnceLock<u64>,
}

impl Model {
    pub(crate) fn from_loaded(loaded: Loaded) -> Model {
        Model {
            momdp: loaded.momdp,
            domain: loaded.domain,
            label: loaded.label,
            source: loaded.source,
            file: loaded.file,
            fingerprint: OnceLock::new(),
        }
    }

    /// The model's fingerprint, computed once (it reads every number of the model).
    pub(crate) fn fingerprint_value(&self) -> u64 {
        *self.fingerprint.get_or_init(|| self.momdp.fingerprint())
    }

    /// Whether `other` is the same model (the same object, or equal dynamics).
    pub(crate) fn same_as(&self, other: &Model) -> bool {
        Arc::ptr_eq(&self.momdp, &other.momdp)
            || self.fingerprint_value() == other.fingerprint_value()
    }

    /// The model as `tandem-io` holds it, for the code every front end shares (cheap: the
    /// model is shared, not copied).
    pub(crate) fn io_model(&self) -> tandem_io::Model {
        match &self.domain {
            Some(domain) => tandem_io::Model::Scenario {
                label: self.label.clone(),
                domain: Arc::clone(domain),
                momdp: Arc::clone(&self.momdp),
            },
            None => tandem_io::Model::Pomdp {
                label: self.label.clone(),
                momdp: Arc::clone(&self.momdp),
                pomdpx: match &self.source {
                    Source::Pomdpx(text) => Some(Arc::clone(text)),
                    _ => None,
                },
            },
        }
    }

    /// The model's text in `format` (`pomdp`, `pomdpx` or `toml`).
    fn text(&self, format: &str) -> Result<String, Failure> {
        let write = |e: &dyn std::fmt::Display| {
            Failure::new(e.to_string()).context(format!("cannot write {}", self.label))
        };
        match format {
            "pomdp" => match &self.domain {
                Some(d) => {
                    let mut out = Vec::new();
                    d.export_pomdp(&mut out).map_err(|e| write(&e))?;
                    Ok(String::from_utf8(out).expect("the writer writes ASCII"))
                }
                None => tandem_pomdp::to_pomdp_string(&self.momdp).map_err(|e| write(&e)),
            },
            "pomdpx" => match &self.domain {
                Some(d) => tandem_pomdp::to_pomdpx_string(&d.named_momdp()).map_err(|e| write(&e)),
                None => tandem_pomdp::to_pomdpx_string(&self.momdp).map_err(|e| write(&e)),
            },
            "toml" => match &self.source {
                Source::Scenario(s) => Ok(s.to_toml()),
                _ => Err(Failure::new(format!(
                    "{} is not a scenario; it can be written as pomdp or pomdpx",
                    self.label
                ))),
            },
            other => Err(Failure::new(format!(
                "unknown format `{other}` (use pomdp, pomdpx or toml)"
            ))),
        }
    }

    /// What reproduces the model exactly: its kind and the text of its source format.
    fn source_text(&self) -> Result<(&'static str, String), Failure> {
        Ok(match &self.source {
            Source::Scenario(s) => ("scenario", s.to_toml()),
            Source::Pomdpx(text) => ("pomdpx", text.to_string()),
            Source::Pomdp | Source::Arrays => (
                self.source.kind(),
                tandem_pomdp::to_pomdp_string(&self.momdp)
                    .map_err(|e| Failure::new(e.to_string()))?,
            ),
        })
    }

    fn names(&self, names: &Names) -> Vec<String> {
        (0..names.len()).map(|i| names.name(i)).collect()
    }
}

/// The rows of a table in compressed sparse rows, scipy's layout: row `r` holds
/// `data[indptr[r]:indptr[r + 1]]` at columns `indices[indptr[r]:indptr[r + 1]]`.
/// `to_scipy()` gives a `scipy.sparse.csr_array` (scipy is not needed otherwise).
#[pyclass(module = "tandem", name = "CSR", frozen, get_all)]
pub struct Csr {
    /// Row offsets, `shape[0] + 1` of them (int64).
    indptr: Py<PyArray1<i64>>,
    /// The column of each entry (int64), increasing within a row.
    indices: Py<PyArray1<i64>>,
    /// The value of each entry (float64).
    data: Py<PyArray1<f64>>,
    /// (rows, columns).
    shape: (usize, usize),
}

#[pymethods]
impl Csr {
    /// The table as a `scipy.sparse.csr_array` (needs scipy).
    fn to_scipy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let sparse = py.import("scipy.sparse")?;
        let args = PyTuple::new(
            py,
            [
                self.data.bind(py).as_any(),
                self.indices.bind(py).as_any(),
                self.indptr.bind(py).as_any(),
            ],
        )?;
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("shape", self.shape)?;
        sparse.getattr("csr_array")?.call((args,), Some(&kwargs))
    }

    /// The dense matrix (numpy), for small tables.
    fn toarray<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (rows, cols) = self.shape;
        let mut dense = vec![0.0; rows * cols];
        let indptr = self.indptr.bind(py).readonly();
        let indices = self.indices.bind(py).readonly();
        let data = self.data.bind(py).readonly();
        let (indptr, indices, data) = (indptr.as_slice()?, indices.as_slice()?, data.as_slice()?);
        for r in 0..rows {
            for i in indptr[r] as usize..indptr[r + 1] as usize {
                dense[r * cols + indices[i] as usize] = data[i];
            }
        }
        Ok(PyArray1::from_vec(py, dense)
            .reshape([rows, cols])?
            .into_any())
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "CSR(shape={:?}, entries={})",
            self.shape,
            numpy::PyUntypedArrayMethods::len(self.data.bind(py))
        )
    }
}

fn csr<'py>(py: Python<'py>, rows: &tandem_pomdp::SparseRows, cols: usize) -> Csr {
    let (indptr, indices, data) = arrays::export(rows);
    Csr {
        indptr: PyArray1::from_vec(py, indptr).unbind(),
        indices: PyArray1::from_vec(py, indices).unbind(),
        data: PyArray1::from_vec(py, data).unbind(),
        shape: (rows.rows(), cols),
    }
}

/// Loads a model: an embedded scenario (`"paper"`, `"grid-3"` ... `"grid-12"`), a scenario
/// TOML file, a `.pomdp` file or a `.pomdpx` file; what the `tandem` command accepts as a
/// MODEL. Files whose model would take more than `max_memory` bytes (an int, or a size
/// such as "8G"; 8G, the command line's default) are refused before it is built.
///
/// Raises `tandem.Error` with the command line's message (and `file`, `line`, `column`).
#[pyfunction]
#[pyo3(name = "load", signature = (name_or_path, *, max_memory = None))]
pub fn load_model(
    py: Python<'_>,
    name_or_path: PathBuf,
    max_memory: Option<&Bound<'_, PyAny>>,
) -> PyResult<Model> {
    let limit = max_bytes(max_memory)?;
    let spec = name_or_path.to_string_lossy().into_owned();
    // Reading, parsing and building can take seconds: off the GIL, stopped by Ctrl-C.
    let loaded = load::interruptibly(py, limit, &spec, |limits| load::load(&spec, limits))?;
    Ok(Model::from_loaded(loaded))
}

/// Restores a pickled model (see `Model.__reduce__`), refusing one that does not rebuild
/// to the model that was pickled.
#[pyfunction]
pub fn _restore_model(
    py: Python<'_>,
    kind: &str,
    text: &str,
    label: &str,
    fingerprint: u64,
) -> PyResult<Model> {
    // The command line's default limit: a pickle that declares billions of states is
    // refused as `from_pomdp` refuses its text, never allocated.
    let loaded = load::interruptibly(py, tandem_io::DEFAULT_MAX_BYTES, label, |limits| {
        let kind = if kind == "arrays" { "pomdp" } else { kind };
        load::from_text(kind, text, label, limits)
    })
    .map(|mut l| {
        if kind == "arrays" {
            l.source = Source::Arrays;
        }
        l
    })?;
    let model = Model::from_loaded(loaded);
    if model.fingerprint_value() != fingerprint {
        return Err(error(format!(
            "the pickled model {label} does not rebuild to the same model (fingerprint \
             {:016x}, expected {fingerprint:016x}); was it pickled by another version of \
             tandem?",
            model.fingerprint_value()
        )));
    }
    Ok(model)
}

/// An index of a set given as an int or a name.
pub fn index_of(names: &Names, arg: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    if let Ok(i) = arg.extract::<i64>() {
        if i < 0 || i as u64 >= names.len() as u64 {
            return Err(error(format!(
                "{what} {i} is out of range (the model has {})",
                names.len()
            )));
        }
        return Ok(i as usize);
    }
    if let Ok(name) = arg.cast::<PyString>() {
        let name = name.to_cow()?;
        return names
            .find(&name)
            .ok_or_else(|| error(format!("the model has no {what} named {name:?}")));
    }
    Err(error(format!(
        "a {what} is an int or a name, not {}",
        arg.get_type().name()?
    )))
}

/// A table argument of `from_arrays`: dense, or compressed sparse rows.
enum TableArg<'py> {
    /// A dense array, read in place (never copied: a broadcast array of 10^10 entries
    /// takes no memory in numpy and must take none here).
    Dense(PyArrayLike3<'py, f64, AllowTypeChange>, [usize; 3]),
    Sparse(RawRows, Option<usize>),
}

/// Reads an integer array, refusing floats (numpy would cast them silently).
fn int_array(
    py: Python<'_>,
    table: &str,
    what: &str,
    arg: &Bound<'_, PyAny>,
) -> PyResult<Vec<i64>> {
    let np = py.import("numpy")?;
    let array = np.getattr("asarray")?.call1((arg,))?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" && !(kind == "b" && array.len()? == 0) {
        return Err(error(format!(
            "{table}: {what} must be integers (numpy dtype kind `{kind}`)"
        )));
    }
    let a: PyArrayLike1<'_, i64, AllowTypeChange> = array.extract()?;
    Ok(a.as_array().to_vec())
}

fn float_array(arg: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let a: PyArrayLike1<'_, f64, AllowTypeChange> = arg.extract()?;
    Ok(a.as_array().to_vec())
}

/// Reads T or O: a scipy sparse matrix (or anything with `indptr`, `indices`, `data`, such
/// as `tandem.CSR`), a tuple `(data, indices, indptr)` as scipy's constructor takes, or a
/// dense array-like of three dimensions.
fn table_arg<'py>(
    py: Python<'py>,
    table: &str,
    arg: &Bound<'py, PyAny>,
    max_bytes: u64,
) -> PyResult<TableArg<'py>> {
    let mut arg = arg.clone();
    if arg.hasattr("tocsr")? && !arg.hasattr("indptr")? {
        arg = arg.call_method0("tocsr")?;
    }
    if arg.hasattr("indptr")? {
        let cols = match arg.getattr("shape") {
            Ok(shape) => Some(shape.extract::<(usize, usize)>()?.1),
            Err(_) => None,
        };
        let raw = RawRows {
            indptr: int_array(py, table, "indptr", &arg.getattr("indptr")?)?,
            indices: int_array(py, table, "indices", &arg.getattr("indices")?)?,
            data: float_array(&arg.getattr("data")?)?,
        };
        return Ok(TableArg::Sparse(raw, cols));
    }
    if let Ok(tuple) = arg.cast::<PyTuple>()
        && tuple.len() == 3
    {
        let np = py.import("numpy")?;
        let ndim = |i: usize| -> PyResult<usize> {
            np.getattr("ndim")?.call1((tuple.get_item(i)?,))?.extract()
        };
        if ndim(0)? == 1 && ndim(1)? == 1 && ndim(2)? == 1 {
            let raw = RawRows {
                data: float_array(&tuple.get_item(0)?)?,
                indices: int_array(py, table, "indices", &tuple.get_item(1)?)?,
                indptr: int_array(py, table, "indptr", &tuple.get_item(2)?)?,
            };
            return Ok(TableArg::Sparse(raw, None));
        }
    }
    if let Some(shape) = shape_of(&arg) {
        check_dense(table, &shape, max_bytes)?;
    }
    let dense: PyArrayLike3<'_, f64, AllowTypeChange> = arg.extract().map_err(|_| {
        error(format!(
            "{table} must be a dense array of three dimensions, a scipy sparse matrix, or a \
             tuple (data, indices, indptr)"
        ))
    })?;
    let (a, b, c) = dense.as_array().dim();
    check_dense(table, &[a, b, c], max_bytes)?;
    Ok(TableArg::Dense(dense, [a, b, c]))
}

/// The shape of an array-like that has one (a numpy array, of any dtype), read before numpy
/// converts it to float64: a broadcast float32 array of 10^10 entries takes no memory until
/// then.
fn shape_of(arg: &Bound<'_, PyAny>) -> Option<Vec<usize>> {
    arg.getattr("shape").ok()?.extract().ok()
}

/// Refuses, before reading it, a dense table whose entries as float64 would take more than
/// the limit (a model built from it holds at least its non-zero entries, and reading it
/// visits them all).
fn check_dense(table: &str, shape: &[usize], max_bytes: u64) -> PyResult<()> {
    let entries = shape
        .iter()
        .try_fold(1u64, |n, &d| n.checked_mul(d as u64))
        .unwrap_or(u64::MAX);
    let bytes = entries.saturating_mul(8);
    if bytes > max_bytes {
        return Err(error(format!(
            "{table} has shape {shape:?}: {entries} entries, {} as float64, more than the limit \
             of {} (raise it with max_memory=, or give the table as sparse rows)",
            tandem_pomdp::Bytes(bytes),
            tandem_pomdp::Bytes(max_bytes)
        )));
    }
    Ok(())
}

#[pymethods]
impl Model {
    /// Builds a plain POMDP from arrays, the form other Python libraries hold:
    ///
    /// - `transitions` T: dense `[a, s, s']` of shape (A, S, S), or sparse rows `s·A + a`
    ///   over s' (shape (S·A, S)): a scipy sparse matrix, a `tandem.CSR` (what
    ///   `Model.transitions()` returns), or a tuple `(data, indices, indptr)`;
    /// - `observations` O: dense `[a, s', z]` of shape (A, S, Z), or sparse rows `s'·A + a`
    ///   over z (shape (S·A, Z)) in the same forms;
    /// - `rewards` R: shape (S, A); `discount` γ in [0, 1]; `start`: the initial
    ///   distribution over the S states.
    ///
    /// Names (optional) must be `.pomdp` names (a letter, then letters, digits, `-`, `_`),
    /// so that the model can be written and pickled. Rows must sum to 1 within 1e-5 (they
    /// are renormalised); a bad number raises `tandem.Error` naming its state, action and
    /// observation.
    #[staticmethod]
    #[pyo3(signature = (transitions, observations, rewards, discount, start, *, states = None, actions = None, observation_names = None, name = None, max_memory = None))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        transitions: &Bound<'_, PyAny>,
        observations: &Bound<'_, PyAny>,
        rewards: &Bound<'_, PyAny>,
        discount: f64,
        start: PyArrayLike1<'_, f64, AllowTypeChange>,
        states: Option<Vec<String>>,
        actions: Option<Vec<String>>,
        observation_names: Option<Vec<String>>,
        name: Option<String>,
        max_memory: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Model> {
        let limit = max_bytes(max_memory)?;
        if let Some(shape) = shape_of(rewards) {
            check_dense("R", &shape, limit)?;
        }
        let rewards: PyArrayLike2<'_, f64, AllowTypeChange> = rewards
            .extract()
            .map_err(|_| error("R must be a dense array of two dimensions (S, A)"))?;
        let (n_s, n_a) = rewards.as_array().dim();
        check_dense("R", &[n_s, n_a], limit)?;
        if n_s == 0 || n_a == 0 {
            return Err(error(format!(
                "R has shape ({n_s}, {n_a}); a model needs at least one state and one action"
            )));
        }
        let rewards: Vec<f64> = rewards.as_array().iter().copied().collect();
        let start = start.as_array().to_vec();
        let t = table_arg(py, "T", transitions, limit)?;
        let o = table_arg(py, "O", observations, limit)?;
        let row_name = |r: usize| format!("s={}, a={}", r / n_a, r % n_a);
        let transitions = match t {
            TableArg::Dense(dense, shape) => {
                if shape != [n_a, n_s, n_s] {
                    return Err(error(format!(
                        "T has shape {shape:?}; with R of shape (S, A) = ({n_s}, {n_a}) it must \
                         be (A, S, S) = [{n_a}, {n_s}, {n_s}], indexed [a, s, s']"
                    )));
                }
                arrays::dense_rows(dense.as_array())
            }
            TableArg::Sparse(raw, cols) => {
                if let Some(c) = cols
                    && c != n_s
                {
                    return Err(error(format!(
                        "T has {c} columns; it must have one per state ({n_s})"
                    )));
                }
                arrays::sparse_rows("T", raw, n_s * n_a, n_s, row_name)?
            }
        };
        let (observation_rows, n_z) = match o {
            TableArg::Dense(dense, shape) => {
                if shape[0] != n_a || shape[1] != n_s || shape[2] == 0 {
                    return Err(error(format!(
                        "O has shape {shape:?}; with R of shape (S, A) = ({n_s}, {n_a}) it must \
                         be (A, S, Z) = [{n_a}, {n_s}, Z], indexed [a, s', z]"
                    )));
                }
                let z = shape[2];
                (arrays::dense_rows(dense.as_array()), z)
            }
            TableArg::Sparse(raw, cols) => {
                let z = cols
                    .or(observation_names.as_ref().map(Vec::len))
                    .unwrap_or_else(|| {
                        raw.indices
                            .iter()
                            .max()
                            .map_or(1, |&m| m.max(0) as usize + 1)
                    });
                let rows = arrays::sparse_rows("O", raw, n_s * n_a, z, |r| {
                    format!("s'={}, a={}", r / n_a, r % n_a)
                })?;
                (rows, z)
            }
        };
        let tables = Tables {
            transitions,
            observations: observation_rows,
            num_observations: n_z,
            rewards,
            start,
            discount,
            states: arrays::names("state", states, n_s)?,
            actions: arrays::names("action", actions, n_a)?,
            observation_names: arrays::names("observation", observation_names, n_z)?,
        };
        let momdp = py.detach(|| arrays::build(tables))?;
        Ok(Model {
            momdp: Arc::new(momdp),
            domain: None,
            label: name.unwrap_or_else(|| "<arrays>".to_string()),
            source: Source::Arrays,
            file: None,
            fingerprint: OnceLock::new(),
        })
    }

    /// A model from the text of a `.pomdp` file (errors name `name`, the line and column).
    #[staticmethod]
    #[pyo3(signature = (text, *, name = "<string>", max_memory = None))]
    fn from_pomdp(
        py: Python<'_>,
        text: &str,
        name: &str,
        max_memory: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Model> {
        let limit = max_bytes(max_memory)?;
        let loaded =
            load::interruptibly(py, limit, name, |l| load::from_text("pomdp", text, name, l))?;
        Ok(Model::from_loaded(loaded))
    }

    /// A model from the text of a `.pomdpx` file (SARSOP's XML format).
    #[staticmethod]
    #[pyo3(signature = (text, *, name = "<string>", max_memory = None))]
    fn from_pomdpx(
        py: Python<'_>,
        text: &str,
        name: &str,
        max_memory: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Model> {
        let limit = max_bytes(max_memory)?;
        let loaded = load::interruptibly(py, limit, name, |l| {
            load::from_text("pomdpx", text, name, l)
        })?;
        Ok(Model::from_loaded(loaded))
    }

    /// A model from the text of a scenario TOML file (`tandem.scenario("paper")` is one).
    #[staticmethod]
    #[pyo3(signature = (text, *, name = "<string>", max_memory = None))]
    fn from_toml(
        py: Python<'_>,
        text: &str,
        name: &str,
        max_memory: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Model> {
        let limit = max_bytes(max_memory)?;
        let loaded = load::interruptibly(py, limit, name, |l| {
            load::from_text("scenario", text, name, l)
        })?;
        Ok(Model::from_loaded(loaded))
    }

    /// How the model was named: the scenario's name, the path, or `name=`.
    #[getter]
    fn name(&self) -> &str {
        &self.label
    }

    /// What the model was read from: "scenario", "pomdp", "pomdpx" or "arrays".
    #[getter]
    fn kind(&self) -> &'static str {
        self.source.kind()
    }

    /// The number of states S (pairs (x, y)).
    #[getter]
    fn num_states(&self) -> usize {
        self.momdp.num_states()
    }

    /// The number of actions A.
    #[getter]
    fn num_actions(&self) -> usize {
        self.momdp.num_actions()
    }

    /// The number of observations Z (of the hidden part).
    #[getter]
    fn num_observations(&self) -> usize {
        self.momdp.num_observations()
    }

    /// The number of observed parts |X| (1 for a plain POMDP).
    #[getter]
    fn num_observed(&self) -> usize {
        self.momdp.num_observed()
    }

    /// The number of stored (non-zero) transitions.
    #[getter]
    fn num_transitions(&self) -> usize {
        self.momdp.num_transitions()
    }

    /// The discount γ.
    #[getter]
    fn discount(&self) -> f64 {
        self.momdp.discount()
    }

    /// Bytes taken by the model's tables.
    #[getter]
    fn bytes(&self) -> usize {
        self.momdp.bytes()
    }

    /// Whether this is a plain POMDP (a single observed part).
    #[getter]
    fn is_flat(&self) -> bool {
        self.momdp.is_flat()
    }

    /// A 64-bit fingerprint of the dynamics (not the names): what policy files are checked
    /// against.
    #[getter]
    fn fingerprint(&self) -> u64 {
        self.fingerprint_value()
    }

    /// For a scenario, the simulation cut-off in steps; None for other models.
    #[getter]
    fn horizon(&self) -> Option<u32> {
        self.domain.as_ref().map(|d| d.domain().scenario().horizon)
    }

    /// The states' names (numbers for anonymous states; for a scenario, the observed part's
    /// name followed by the intention).
    #[getter]
    fn state_names(&self) -> Vec<String> {
        match &self.domain {
            Some(d) => {
                let sp = d.space();
                (0..sp.num_states())
                    .map(|s| {
                        let (x, g) = sp.decode(s);
                        format!("{}-{}", d.observed_name(x), g.name())
                    })
                    .collect()
            }
            None => self.names(self.momdp.states()),
        }
    }

    /// The actions' names.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        self.names(self.momdp.actions())
    }

    /// The observations' names.
    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.names(self.momdp.observations())
    }

    /// The observed parts' names.
    #[getter]
    fn observed_names(&self) -> Vec<String> {
        match &self.domain {
            Some(d) => (0..self.momdp.num_observed())
                .map(|x| d.observed_name(x))
                .collect(),
            None => self.names(self.momdp.observed()),
        }
    }

    /// The first state of each observed part, and the number of states at the end (|X| + 1
    /// entries): the states of x are `observed_starts[x]:observed_starts[x + 1]`.
    fn observed_starts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(
            py,
            self.momdp
                .observed_starts()
                .iter()
                .map(|&s| s as i64)
                .collect(),
        )
    }

    /// The transitions T as compressed sparse rows: S·A rows over s', row `s·A + a`
    /// (a copy).
    fn transitions(&self, py: Python<'_>) -> Csr {
        csr(py, self.momdp.transition_rows(), self.momdp.num_states())
    }

    /// The observation probabilities O as compressed sparse rows: S·A rows over z, row
    /// `s'·A + a` (a copy).
    fn observations(&self, py: Python<'_>) -> Csr {
        csr(
            py,
            &arrays::observation_rows(&self.momdp),
            self.momdp.num_observations(),
        )
    }

    /// The rewards R(s, a), shape (S, A) (a copy).
    fn rewards<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (n_s, n_a) = (self.momdp.num_states(), self.momdp.num_actions());
        Ok(PyArray1::from_vec(py, self.momdp.rewards().to_vec())
            .reshape([n_s, n_a])?
            .into_any())
    }

    /// The initial distribution over the S states (a copy).
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let mut p = vec![0.0; self.momdp.num_states()];
        for &(s, q) in self.momdp.initial() {
            p[s as usize] = q;
        }
        PyArray1::from_vec(py, p)
    }

    /// The number of hidden values of observed part `x`.
    fn hidden_len(&self, x: usize) -> PyResult<usize> {
        if x >= self.momdp.num_observed() {
            return Err(error(format!(
                "observed part {x} is out of range (the model has {})",
                self.momdp.num_observed()
            )));
        }
        Ok(self.momdp.hidden_len(x))
    }

    /// The belief at the start (the initial distribution, on its observed part). Raises
    /// `tandem.Error` when the start spreads over several observed parts: see
    /// `initial_beliefs`.
    fn initial_belief(slf: &Bound<'_, Self>) -> PyResult<Belief> {
        match slf.get().momdp.initial_belief() {
            Some(b) => Ok(Belief::wrap(slf.clone().unbind(), b)),
            None => Err(error(format!(
                "the start of {} spreads over several observed parts; use initial_beliefs()",
                slf.get().label
            ))),
        }
    }

    /// The start split by observed part: (P(x0), belief given x0) for each x0.
    fn initial_beliefs(slf: &Bound<'_, Self>) -> Vec<(f64, Belief)> {
        slf.get()
            .momdp
            .initial_beliefs()
            .into_iter()
            .map(|(w, b)| (w, Belief::wrap(slf.clone().unbind(), b)))
            .collect()
    }

    /// The model as the text of a file: `format` is "pomdp" (Cassandra's format; a
    /// scenario is written with every (x, y) a state and x' the observation, as
    /// `tandem export` does), "pomdpx" (SARSOP's) or "toml" (a scenario's own file).
    #[pyo3(signature = (format = "pomdp"))]
    fn to_string(&self, py: Python<'_>, format: &str) -> PyResult<String> {
        Ok(py.detach(|| self.text(format))?)
    }

    /// Writes the model to `path` (through a temporary file and a rename, so that a failed
    /// write never leaves a broken file): the format is `format`, or the file's extension
    /// (.pomdp, .pomdpx, .toml).
    #[pyo3(signature = (path, format = None))]
    fn save(&self, py: Python<'_>, path: PathBuf, format: Option<&str>) -> PyResult<()> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let format = match (format, ext.as_deref()) {
            (Some(f), _) => f.to_string(),
            (None, Some(e @ ("pomdp" | "pomdpx" | "toml"))) => e.to_string(),
            (None, _) => {
                return Err(error(format!(
                    "{}: say format= (pomdp, pomdpx or toml), or name the file .pomdp, .pomdpx \
                     or .toml",
                    path.display()
                )));
            }
        };
        let output = Output::new(&path);
        output.check(&self.file).map_err(Failure::from)?;
        py.detach(|| {
            let text = self.text(&format)?;
            output.write_bytes(text.as_bytes()).map_err(Failure::from)
        })?;
        Ok(())
    }

    /// Pickles the model as the text of its own format (a scenario's TOML, a `.pomdpx`
    /// file as read, otherwise the `.pomdp` text, which reads back bit for bit), with the
    /// fingerprint that the unpickled model is checked against.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let (kind, text) = py.detach(|| self.source_text())?;
        let restore = py.import("tandem")?.getattr("_restore_model")?;
        let args = (kind, text, self.label.as_str(), self.fingerprint_value()).into_pyobject(py)?;
        Ok((restore, args))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<Model>() {
            Ok(o) => Arc::ptr_eq(&self.momdp, &o.get().momdp) || *self.momdp == *o.get().momdp,
            Err(_) => false,
        }
    }

    fn __hash__(&self) -> u64 {
        self.fingerprint_value()
    }

    fn __repr__(&self) -> String {
        format!(
            "<tandem.Model {} ({}): {} observed x {} states, {} actions, {} observations, \
             discount {}>",
            self.label,
            self.source.kind(),
            self.momdp.num_observed(),
            self.momdp.num_states(),
            self.momdp.num_actions(),
            self.momdp.num_observations(),
            self.momdp.discount()
        )
    }
}
