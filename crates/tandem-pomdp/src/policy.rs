//! Policies: the [`Policy`] trait and alpha-vector policies kept per observed part.

use rand::Rng;

use crate::belief::Belief;
use crate::model::Momdp;

/// Two values within this distance are a tie; ties go to the first action in the model's
/// action order.
pub const TIE_TOLERANCE: f64 = 1e-9;

/// A robot policy: maps a belief (x, b(y)) to an action.
///
/// `rng` serves policies that randomise or plan online (every random choice must come from
/// it, so that a seeded run is reproducible); deterministic policies ignore it.
pub trait Policy: Send + Sync {
    /// The action to take at `belief`.
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize;

    /// The policy's own estimate of the value at `belief`, where it has one.
    fn value(&self, _belief: &Belief) -> Option<f64> {
        None
    }
}

impl<P: Policy + ?Sized> Policy for &P {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        (**self).action(belief, rng)
    }
    fn value(&self, belief: &Belief) -> Option<f64> {
        (**self).value(belief)
    }
}

impl<P: Policy + ?Sized> Policy for Box<P> {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        (**self).action(belief, rng)
    }
    fn value(&self, belief: &Belief) -> Option<f64> {
        (**self).value(belief)
    }
}

impl<P: Policy + ?Sized> Policy for std::sync::Arc<P> {
    fn action(&self, belief: &Belief, rng: &mut dyn Rng) -> usize {
        (**self).action(belief, rng)
    }
    fn value(&self, belief: &Belief) -> Option<f64> {
        (**self).value(belief)
    }
}

/// The first index whose value is within [`TIE_TOLERANCE`] of the largest, or `None` for an
/// empty slice.
pub fn first_best(values: &[f64]) -> Option<usize> {
    let best = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    values.iter().position(|&v| v >= best - TIE_TOLERANCE)
}

/// The value of a policy at the initial distribution: Σ over initial observed parts x0 of
/// P(x0) · V(b0 | x0). `None` if the policy has no value somewhere.
pub fn value_at_initial(model: &Momdp, value: impl Fn(&Belief) -> Option<f64>) -> Option<f64> {
    let mut total = 0.0;
    for (w, b) in model.initial_beliefs() {
        total += w * value(&b)?;
    }
    Some(total)
}

/// Sets of alpha vectors, one set per observed part x, each vector over the hidden values of
/// x and labelled with an action. The value at (x, b) is `max_α α·b`.
///
/// A policy is evaluated over the belief's non-zero entries only, on a copy of the values
/// made the first time one is evaluated, hidden value by hidden value (below): on a flat
/// model, where every belief after the first step has a handful of non-zero entries among
/// thousands of states, this costs those entries times the vectors instead of the states
/// times the vectors, and gives the same sums to the last bit.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "RawAlphaVectors")]
pub struct AlphaVectors {
    num_actions: usize,
    hidden_len: Vec<u32>,
    /// Vectors of x are `first_vector[x]..first_vector[x + 1]`.
    first_vector: Vec<u32>,
    /// Values of x's first vector start here; vector k of x at `+ k * hidden_len[x]`.
    value_offset: Vec<usize>,
    actions: Vec<u32>,
    values: Vec<f64>,
    #[serde(skip)]
    by_hidden: ByHidden,
}

/// The values of [`AlphaVectors`] transposed within each x, made on first use: x's block
/// starts at the same offset and holds, for each hidden value i in turn, every vector's
/// value at i (vector k at `value_offset[x] + i * count(x) + k`). The values of all of x's
/// vectors at a belief are then the sum, over its non-zero entries in increasing order, of
/// the entry times its row: contiguous reads, every vector's sum in the order of the plain
/// dot product (a zero entry's term adds nothing to a sum).
#[derive(Clone, Default)]
struct ByHidden(std::sync::OnceLock<Vec<f64>>);

/// A copy of the values, equal whenever the values are.
impl PartialEq for ByHidden {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for ByHidden {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.0.get().is_some() {
            "ByHidden(made)"
        } else {
            "ByHidden(not yet)"
        })
    }
}

/// [`AlphaVectors`] as stored, checked before use so that a crafted or damaged file can
/// never make a lookup go out of bounds.
#[derive(serde::Deserialize)]
struct RawAlphaVectors {
    num_actions: usize,
    hidden_len: Vec<u32>,
    first_vector: Vec<u32>,
    value_offset: Vec<usize>,
    actions: Vec<u32>,
    values: Vec<f64>,
}

impl TryFrom<RawAlphaVectors> for AlphaVectors {
    type Error = String;

    fn try_from(raw: RawAlphaVectors) -> Result<Self, String> {
        let n_x = raw.hidden_len.len();
        if raw.first_vector.len() != n_x + 1 || raw.value_offset.len() != n_x {
            return Err("alpha vectors: offsets do not match the observed parts".into());
        }
        if raw.first_vector[0] != 0 || raw.first_vector.windows(2).any(|w| w[0] > w[1]) {
            return Err("alpha vectors: vector offsets must rise from 0".into());
        }
        if raw.first_vector[n_x] as usize != raw.actions.len() {
            return Err("alpha vectors: the vector count does not match the actions".into());
        }
        let mut at = 0usize;
        for x in 0..n_x {
            if raw.value_offset[x] != at {
                return Err(format!(
                    "alpha vectors: bad value offset at observed part {x}"
                ));
            }
            let count = (raw.first_vector[x + 1] - raw.first_vector[x]) as usize;
            at = count
                .checked_mul(raw.hidden_len[x] as usize)
                .and_then(|n| n.checked_add(at))
                .ok_or("alpha vectors: sizes overflow")?;
        }
        if at != raw.values.len() {
            return Err("alpha vectors: the values do not match the vectors".into());
        }
        if raw.actions.iter().any(|&a| a as usize >= raw.num_actions) {
            return Err("alpha vectors: an action is out of range".into());
        }
        if raw.values.iter().any(|v| !v.is_finite()) {
            return Err("alpha vectors: a value is not finite".into());
        }
        Ok(AlphaVectors {
            num_actions: raw.num_actions,
            hidden_len: raw.hidden_len,
            first_vector: raw.first_vector,
            value_offset: raw.value_offset,
            actions: raw.actions,
            values: raw.values,
            by_hidden: ByHidden::default(),
        })
    }
}

impl AlphaVectors {
    /// An empty set for a model: no vector at any x yet.
    pub fn new(model: &Momdp) -> AlphaVectors {
        let n_x = model.num_observed();
        AlphaVectors {
            num_actions: model.num_actions(),
            hidden_len: (0..n_x).map(|x| model.hidden_len(x) as u32).collect(),
            first_vector: vec![0; n_x + 1],
            value_offset: vec![0; n_x],
            actions: Vec::new(),
            values: Vec::new(),
            by_hidden: ByHidden::default(),
        }
    }

    /// Builds the sets from a function giving, for each x, its vectors as (action, values).
    pub fn from_fn(
        model: &Momdp,
        mut vectors_of: impl FnMut(usize, &mut dyn FnMut(usize, &[f64])),
    ) -> AlphaVectors {
        let mut out = AlphaVectors::new(model);
        out.actions.clear();
        out.values.clear();
        let n_x = model.num_observed();
        for x in 0..n_x {
            out.first_vector[x] = out.actions.len() as u32;
            out.value_offset[x] = out.values.len();
            let len = out.hidden_len[x] as usize;
            let (actions, values) = (&mut out.actions, &mut out.values);
            vectors_of(x, &mut |a, v| {
                assert_eq!(
                    v.len(),
                    len,
                    "an alpha vector of x={x} has the wrong length"
                );
                actions.push(a as u32);
                values.extend_from_slice(v);
            });
        }
        out.first_vector[n_x] = out.actions.len() as u32;
        out
    }

    /// The number of observed parts covered.
    pub fn num_observed(&self) -> usize {
        self.hidden_len.len()
    }

    /// The number of actions of the model.
    pub fn num_actions(&self) -> usize {
        self.num_actions
    }

    /// The total number of vectors.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether there are no vectors at all.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// The number of vectors of x.
    pub fn count(&self, x: usize) -> usize {
        (self.first_vector[x + 1] - self.first_vector[x]) as usize
    }

    /// Vector `k` of x: its action and values.
    #[inline]
    pub fn vector(&self, x: usize, k: usize) -> (usize, &[f64]) {
        let len = self.hidden_len[x] as usize;
        let at = self.value_offset[x] + k * len;
        (
            self.actions[self.first_vector[x] as usize + k] as usize,
            &self.values[at..at + len],
        )
    }

    /// Iterates over the vectors of x.
    pub fn vectors(&self, x: usize) -> impl Iterator<Item = (usize, &[f64])> + '_ {
        (0..self.count(x)).map(move |k| self.vector(x, k))
    }

    /// Whether these vectors fit the model's shape.
    pub fn fits(&self, model: &Momdp) -> bool {
        self.num_actions == model.num_actions()
            && self.num_observed() == model.num_observed()
            && (0..self.num_observed()).all(|x| self.hidden_len[x] as usize == model.hidden_len(x))
    }

    /// `max_α α·b`, or `None` if x has no vector.
    pub fn value(&self, belief: &Belief) -> Option<f64> {
        self.best(belief).map(|(_, v)| v)
    }

    /// The index of the vector of x that is best at `belief`, and its value (the first of
    /// the best).
    pub fn best(&self, belief: &Belief) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        self.each_value(belief, |k, v| {
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((k, v));
            }
        });
        best
    }

    /// The greedy action at `belief`: the first action in action order whose best vector is
    /// within [`TIE_TOLERANCE`] of the best value; `None` if x has no vector.
    pub fn action(&self, belief: &Belief) -> Option<usize> {
        let x = belief.observed();
        if self.count(x) == 0 {
            return None;
        }
        // A stack buffer for the usual handful of actions: this runs once per simulated
        // step.
        let mut small = [f64::NEG_INFINITY; 32];
        let mut large = Vec::new();
        let per_action: &mut [f64] = if self.num_actions <= small.len() {
            &mut small[..self.num_actions]
        } else {
            large.resize(self.num_actions, f64::NEG_INFINITY);
            &mut large
        };
        let actions = &self.actions[self.first_vector[x] as usize..];
        self.each_value(belief, |k, value| {
            let a = actions[k] as usize;
            if value > per_action[a] {
                per_action[a] = value;
            }
        });
        first_best(per_action)
    }

    /// Calls `f(k, α_k·b)` for every vector k of x in order, each product summed over the
    /// belief's non-zero entries (over its support where it is known; see [`ByHidden`]): to
    /// the last bit the sum over every entry, but for the sign of a zero.
    fn each_value(&self, belief: &Belief, mut f: impl FnMut(usize, f64)) {
        let x = belief.observed();
        let count = self.count(x);
        if count == 0 {
            return;
        }
        let len = self.hidden_len[x] as usize;
        let block = &self.by_hidden()[self.value_offset[x]..][..count * len];
        // The sums on the stack for the usual few vectors of an x; a policy over a flat
        // model's states holds hundreds or thousands.
        let mut small = [0.0; 64];
        let mut large = Vec::new();
        let sums: &mut [f64] = if count <= small.len() {
            &mut small[..count]
        } else {
            large.resize(count, 0.0);
            &mut large
        };
        belief.for_each_nonzero(|i, p| {
            // A belief longer than x's values (not x's) is cut to them, as a dot product's
            // zip cuts it.
            if let Some(row) = block.get(i * count..(i + 1) * count) {
                for (sum, &v) in sums.iter_mut().zip(row) {
                    *sum += p * v;
                }
            }
        });
        for (k, &v) in sums.iter().enumerate() {
            f(k, v);
        }
    }

    /// The values hidden value by hidden value, made on the first call.
    fn by_hidden(&self) -> &[f64] {
        self.by_hidden.0.get_or_init(|| {
            let mut out = vec![0.0; self.values.len()];
            for x in 0..self.num_observed() {
                let (count, len, at) = (
                    self.count(x),
                    self.hidden_len[x] as usize,
                    self.value_offset[x],
                );
                for k in 0..count {
                    for i in 0..len {
                        out[at + i * count + k] = self.values[at + k * len + i];
                    }
                }
            }
            out
        })
    }

    /// Bytes held by the vectors (their values twice once they have been evaluated at a
    /// belief: the copy they are evaluated on).
    pub fn bytes(&self) -> usize {
        let copy = self.by_hidden.0.get().map_or(0, Vec::len);
        (self.values.len() + copy) * 8 + self.actions.len() * 4 + self.hidden_len.len() * 16
    }
}

/// A policy that acts greedily on a set of alpha vectors.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AlphaVectorPolicy {
    /// The vectors.
    pub vectors: AlphaVectors,
    /// The action taken at an observed part with no vector (never happens for a policy
    /// solved over every reachable x).
    pub fallback_action: usize,
}

impl AlphaVectorPolicy {
    /// A policy over these vectors.
    pub fn new(vectors: AlphaVectors) -> Self {
        AlphaVectorPolicy {
            vectors,
            fallback_action: 0,
        }
    }
}

impl Policy for AlphaVectorPolicy {
    fn action(&self, belief: &Belief, _rng: &mut dyn Rng) -> usize {
        self.vectors.action(belief).unwrap_or(self.fallback_action)
    }

    fn value(&self, belief: &Belief) -> Option<f64> {
        self.vectors.value(belief)
    }
}
