//! `tandem.Belief`: the observed part x and a distribution over its hidden values, with the
//! exact update after an action and what was seen.

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use tandem_pomdp::BeliefError;

use crate::error::error;
use crate::model::{Model, index_of};

/// A belief of a model: the observed part `x` and a distribution over the hidden values of
/// x (for a plain POMDP, x is 0 and the distribution is over every state). Immutable:
/// `update` returns a new belief.
#[pyclass(module = "tandem", frozen)]
pub struct Belief {
    pub(crate) model: Py<Model>,
    pub(crate) inner: tandem_pomdp::Belief,
}

impl Belief {
    pub(crate) fn wrap(model: Py<Model>, inner: tandem_pomdp::Belief) -> Belief {
        Belief { model, inner }
    }
}

fn belief_error(e: BeliefError) -> PyErr {
    error(e.to_string())
}

#[pymethods]
impl Belief {
    /// A belief of `model` over the hidden values of observed part `x` (0 for a plain
    /// POMDP): `probs` must be finite, non-negative and sum to 1 within 1e-6.
    #[new]
    #[pyo3(signature = (model, probs, x = 0))]
    fn new(
        model: Bound<'_, Model>,
        probs: PyArrayLike1<'_, f64, AllowTypeChange>,
        x: usize,
    ) -> PyResult<Belief> {
        let inner = tandem_pomdp::Belief::new(&model.get().momdp, x, probs.as_array().to_vec())
            .map_err(belief_error)?;
        Ok(Belief {
            model: model.unbind(),
            inner,
        })
    }

    /// The model this belief belongs to.
    #[getter]
    fn model(&self, py: Python<'_>) -> Py<Model> {
        self.model.clone_ref(py)
    }

    /// The observed part x.
    #[getter]
    fn x(&self) -> usize {
        self.inner.observed()
    }

    /// The probabilities of x's hidden values (a copy).
    #[getter]
    fn probs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.probs())
    }

    /// The model's index of the i-th hidden value of x.
    fn state(&self, i: usize) -> PyResult<usize> {
        if i >= self.inner.probs().len() {
            return Err(error(format!(
                "hidden value {i} is out of range (x has {})",
                self.inner.probs().len()
            )));
        }
        Ok(self.inner.state(&self.model.get().momdp, i))
    }

    /// The belief after `action` (an index or a name), seeing observed part `x` and
    /// observation `z` (indices or names): `b'(y') ∝ O(a, x', y', z) Σ_y T(x, y, a, x',
    /// y') b(y)`. `x` may be left out for a plain POMDP and `z` for a model with a single
    /// observation. Raises `tandem.Error` when the outcome has probability 0.
    #[pyo3(signature = (action, x = None, z = None))]
    fn update(
        &self,
        py: Python<'_>,
        action: &Bound<'_, PyAny>,
        x: Option<&Bound<'_, PyAny>>,
        z: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Belief> {
        let model = self.model.get();
        let m = &model.momdp;
        let a = index_of(m.actions(), action, "action")?;
        let x = match x {
            Some(x) => index_of(m.observed(), x, "observed part")?,
            None if m.is_flat() => 0,
            None => {
                return Err(error(
                    "x is needed: the model has several observed parts".to_string(),
                ));
            }
        };
        let z = match z {
            Some(z) => index_of(m.observations(), z, "observation")?,
            None if m.num_observations() == 1 => 0,
            None => {
                return Err(error(
                    "z is needed: the model has several observations".to_string(),
                ));
            }
        };
        let (inner, _) = m.update(&self.inner, a, x, z).map_err(belief_error)?;
        Ok(Belief {
            model: self.model.clone_ref(py),
            inner,
        })
    }

    /// Every outcome of `action` with positive probability, as (x', z, probability, belief
    /// after it), in increasing (x', z); the probabilities sum to 1.
    fn branches(
        &self,
        py: Python<'_>,
        action: &Bound<'_, PyAny>,
    ) -> PyResult<Vec<(usize, usize, f64, Belief)>> {
        let m = &self.model.get().momdp;
        let a = index_of(m.actions(), action, "action")?;
        let branches = m.branches(&self.inner, a).map_err(belief_error)?;
        Ok(branches
            .into_iter()
            .map(|b| {
                (
                    b.observed,
                    b.observation,
                    b.prob,
                    Belief {
                        model: self.model.clone_ref(py),
                        inner: b.belief,
                    },
                )
            })
            .collect())
    }

    /// The expected immediate reward of `action` at this belief.
    fn expected_reward(&self, action: &Bound<'_, PyAny>) -> PyResult<f64> {
        let m = &self.model.get().momdp;
        let a = index_of(m.actions(), action, "action")?;
        Ok(self.inner.expected_reward(m, a))
    }

    fn __len__(&self) -> usize {
        self.inner.probs().len()
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<Belief>() {
            Ok(o) => {
                let o = o.get();
                self.inner == o.inner && self.model.get().same_as(o.model.get())
            }
            Err(_) => false,
        }
    }

    /// Pickles as `Belief(model, probs, x)`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let this = slf.get();
        let args = (
            this.model.clone_ref(py),
            this.inner.probs().to_vec(),
            this.inner.observed(),
        )
            .into_pyobject(py)?;
        Ok((slf.get_type().into_any(), args))
    }

    fn __repr__(&self) -> String {
        let probs = self.inner.probs();
        let shown: Vec<String> = probs.iter().take(8).map(|p| format!("{p:.6}")).collect();
        format!(
            "Belief(x={}, probs=[{}{}])",
            self.inner.observed(),
            shown.join(", "),
            if probs.len() > 8 { ", ..." } else { "" }
        )
    }
}
