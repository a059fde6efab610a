//! Models from arrays, the form other Python libraries hold them in: dense tables or
//! compressed sparse rows (scipy's layout) checked and turned into a [`Momdp`], and a
//! model's tables turned back into the same layout. No Python here, so that the checks are
//! tested in Rust.
//!
//! Layouts (the model's own, so that a model's arrays build the same model back):
//! transitions are `S·A` rows over s', row `s·A + a`; observations are `S·A` rows over z,
//! row `s'·A + a`; dense tables are indexed `[a, s, s']` and `[a, s', z]` (Cassandra's
//! order); rewards are `(S, A)`; the start is a distribution over the S states.

use numpy::ndarray::ArrayView3;
use tandem_pomdp::format::is_valid_name;
use tandem_pomdp::{Momdp, MomdpParts, Names, SparseRows};

use crate::error::Failure;

/// A table in compressed sparse rows as a caller gave it, before any check.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawRows {
    /// Row offsets (`rows + 1` of them).
    pub indptr: Vec<i64>,
    /// The column of each entry.
    pub indices: Vec<i64>,
    /// The value of each entry.
    pub data: Vec<f64>,
}

/// Checks compressed sparse rows against the table's shape and sorts each row by column
/// (scipy does not promise sorted rows); a column given twice in a row is refused.
/// `table` names the table in messages (`T`, `O`); `row_name` names a row.
pub fn sparse_rows(
    table: &str,
    raw: RawRows,
    rows: usize,
    cols: usize,
    row_name: impl Fn(usize) -> String,
) -> Result<SparseRows, Failure> {
    let RawRows {
        indptr,
        indices,
        data,
    } = raw;
    if indptr.len() != rows + 1 {
        return Err(Failure::new(format!(
            "{table}: indptr has {} entries; its {rows} rows need {}",
            indptr.len(),
            rows + 1
        )));
    }
    if indices.len() != data.len() {
        return Err(Failure::new(format!(
            "{table}: {} indices but {} values",
            indices.len(),
            data.len()
        )));
    }
    if indptr[0] != 0 || indptr[rows] as u64 != indices.len() as u64 {
        return Err(Failure::new(format!(
            "{table}: indptr must start at 0 and end at the number of entries ({}); it runs \
             from {} to {}",
            indices.len(),
            indptr[0],
            indptr[rows]
        )));
    }
    if let Some(r) = indptr.windows(2).position(|w| w[0] > w[1]) {
        return Err(Failure::new(format!(
            "{table}: indptr decreases at row {}",
            row_name(r)
        )));
    }
    let mut out = SparseRows::with_capacity(rows, indices.len());
    let mut row: Vec<(u32, f64)> = Vec::new();
    for r in 0..rows {
        let (a, b) = (indptr[r] as usize, indptr[r + 1] as usize);
        row.clear();
        for i in a..b {
            let c = indices[i];
            if c < 0 || c as u64 >= cols as u64 {
                return Err(Failure::new(format!(
                    "{table}: row {} has column {c}, outside 0..{cols}",
                    row_name(r)
                )));
            }
            row.push((c as u32, data[i]));
        }
        row.sort_by_key(|&(c, _)| c);
        if let Some(w) = row.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(Failure::new(format!(
                "{table}: row {} gives column {} twice",
                row_name(r),
                w[0].0
            )));
        }
        for &(c, p) in &row {
            out.push(c, p);
        }
        out.end_row();
    }
    Ok(out)
}

/// A dense table `[a, s, c]` as the rows `s·A + a` over c, zeros left out.
pub fn dense_rows(table: ArrayView3<'_, f64>) -> SparseRows {
    let (n_a, n_s, n_c) = table.dim();
    let mut out = SparseRows::with_capacity(n_s * n_a, n_s * n_a);
    for s in 0..n_s {
        for a in 0..n_a {
            for c in 0..n_c {
                let p = table[[a, s, c]];
                // NaN is kept, for the model's check to name it.
                if p != 0.0 {
                    out.push(c as u32, p);
                }
            }
            out.end_row();
        }
    }
    out
}

/// A set's names: the caller's, checked so that the model can be written as `.pomdp` (how
/// it is pickled), or numbered members.
pub fn names(set: &str, given: Option<Vec<String>>, len: usize) -> Result<Names, Failure> {
    let Some(list) = given else {
        return Ok(Names::Count(len));
    };
    if list.len() != len {
        return Err(Failure::new(format!(
            "{} {set} names given, but the model has {len}",
            list.len()
        )));
    }
    let mut seen = std::collections::HashSet::with_capacity(len);
    for name in &list {
        if !is_valid_name(name) {
            return Err(Failure::new(format!(
                "{set} name {name:?} is not a name of the .pomdp format (a letter, then \
                 letters, digits, `-` and `_`, and not a keyword)"
            )));
        }
        if !seen.insert(name.as_str()) {
            return Err(Failure::new(format!("{set} name {name:?} is given twice")));
        }
    }
    Ok(Names::List(list))
}

/// Everything [`build`] needs, checked only in shape by the caller.
pub struct Tables {
    /// The transition rows (`S·A`, over s').
    pub transitions: SparseRows,
    /// The observation rows (`S·A`, over z), or none for a single observation.
    pub observations: SparseRows,
    /// The number of observations Z.
    pub num_observations: usize,
    /// R(s, a), indexed `s·A + a`.
    pub rewards: Vec<f64>,
    /// The start distribution over the states.
    pub start: Vec<f64>,
    /// The discount.
    pub discount: f64,
    /// The states' names.
    pub states: Names,
    /// The actions' names.
    pub actions: Names,
    /// The observations' names.
    pub observation_names: Names,
}

/// The plain POMDP of the tables, validated by the model itself (every row a distribution
/// within 1e-5, every number finite; the message names the state, action and observation).
pub fn build(tables: Tables) -> Result<Momdp, Failure> {
    let n_s = tables.states.len();
    if tables.start.len() != n_s {
        return Err(Failure::new(format!(
            "start has {} probabilities for {n_s} states",
            tables.start.len()
        )));
    }
    let initial = tables
        .start
        .iter()
        .enumerate()
        .filter(|&(_, &p)| p != 0.0)
        .map(|(s, &p)| (s as u32, p))
        .collect();
    let parts = MomdpParts {
        discount: tables.discount,
        states: tables.states,
        actions: tables.actions,
        observations: tables.observation_names,
        observed: Names::Count(1),
        observed_start: vec![0, n_s],
        transitions: tables.transitions,
        observation_rows: if tables.num_observations == 1 {
            SparseRows::new()
        } else {
            tables.observations
        },
        rewards: tables.rewards,
        initial,
    };
    Momdp::from_parts(parts).map_err(|e| Failure::new(e.to_string()))
}

/// A sparse table as `(indptr, indices, data)` in the caller's integer and float types.
pub fn export(rows: &SparseRows) -> (Vec<i64>, Vec<i64>, Vec<f64>) {
    (
        rows.start.iter().map(|&o| o as i64).collect(),
        rows.cols.iter().map(|&c| c as i64).collect(),
        rows.probs.clone(),
    )
}

/// The observation rows of a model (`S·A` over z), spelled out even when the model, having
/// a single observation, stores none.
pub fn observation_rows(m: &Momdp) -> SparseRows {
    let n = m.num_states() * m.num_actions();
    let mut out = SparseRows::with_capacity(n, n);
    for s in 0..m.num_states() {
        for a in 0..m.num_actions() {
            let (zs, ps) = m.observations_after(s, a);
            for (&z, &p) in zs.iter().zip(ps) {
                out.push(z, p);
            }
            out.end_row();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use numpy::ndarray::Array3;
    use tandem_testkit::tiger;

    use super::*;

    fn raw(indptr: &[i64], indices: &[i64], data: &[f64]) -> RawRows {
        RawRows {
            indptr: indptr.to_vec(),
            indices: indices.to_vec(),
            data: data.to_vec(),
        }
    }

    fn check(raw: RawRows, rows: usize, cols: usize) -> Result<SparseRows, String> {
        sparse_rows("T", raw, rows, cols, |r| r.to_string()).map_err(|f| f.message)
    }

    #[test]
    fn rows_are_sorted_by_column() {
        let rows = check(raw(&[0, 2, 3], &[1, 0, 1], &[0.25, 0.75, 1.0]), 2, 2).unwrap();
        assert_eq!(rows.row(0), (&[0u32, 1][..], &[0.75, 0.25][..]));
        assert_eq!(rows.row(1), (&[1u32][..], &[1.0][..]));
    }

    #[test]
    fn every_shape_error_says_what_is_wrong() {
        let cases = [
            (
                raw(&[0, 1], &[0], &[1.0]),
                "T: indptr has 2 entries; its 2 rows need 3",
            ),
            (
                raw(&[0, 1, 2], &[0, 1], &[1.0]),
                "T: 2 indices but 1 values",
            ),
            (
                raw(&[0, 1, 3], &[0, 1], &[1.0, 1.0]),
                "T: indptr must start at 0 and end at the number of entries (2); it runs from 0 \
                 to 3",
            ),
            (
                raw(&[0, 2, 1, 2], &[0, 1], &[0.5, 0.5]),
                "T: indptr decreases at row 1",
            ),
            (
                raw(&[0, 1, 2], &[0, 2], &[1.0, 1.0]),
                "T: row 1 has column 2, outside 0..2",
            ),
            (
                raw(&[0, 1, 2], &[0, -1], &[1.0, 1.0]),
                "T: row 1 has column -1, outside 0..2",
            ),
            (
                raw(&[0, 2, 3], &[1, 1, 0], &[0.5, 0.5, 1.0]),
                "T: row 0 gives column 1 twice",
            ),
        ];
        for (i, (input, expected)) in cases.into_iter().enumerate() {
            let rows = if i == 3 { 3 } else { 2 };
            assert_eq!(check(input, rows, 2).unwrap_err(), expected);
        }
    }

    /// Tiger's tables, dense, as a Python caller would write them.
    fn tiger_tables() -> Tables {
        let mut t = Array3::<f64>::zeros((3, 2, 2));
        let mut o = Array3::<f64>::zeros((3, 2, 2));
        for s in 0..2 {
            t[[0, s, s]] = 1.0;
            o[[0, s, s]] = 0.85;
            o[[0, s, 1 - s]] = 0.15;
            for a in 1..3 {
                for n in 0..2 {
                    t[[a, s, n]] = 0.5;
                    o[[a, s, n]] = 0.5;
                }
            }
        }
        Tables {
            transitions: dense_rows(t.view()),
            observations: dense_rows(o.view()),
            num_observations: 2,
            rewards: vec![-1.0, -100.0, 10.0, -1.0, 10.0, -100.0],
            start: vec![0.5, 0.5],
            discount: 0.95,
            states: names(
                "state",
                Some(vec!["tiger-left".into(), "tiger-right".into()]),
                2,
            )
            .unwrap(),
            actions: names(
                "action",
                Some(vec![
                    "listen".into(),
                    "open-left".into(),
                    "open-right".into(),
                ]),
                3,
            )
            .unwrap(),
            observation_names: names(
                "observation",
                Some(vec!["tiger-left".into(), "tiger-right".into()]),
                2,
            )
            .unwrap(),
        }
    }

    #[test]
    fn dense_tiger_is_the_parsed_tiger() {
        assert_eq!(build(tiger_tables()).unwrap(), tiger());
    }

    #[test]
    fn a_model_exported_builds_back_the_same_model() {
        let m = tiger();
        let raw_rows = |rows: &SparseRows| {
            let (indptr, indices, data) = export(rows);
            RawRows {
                indptr,
                indices,
                data,
            }
        };
        let n = m.num_states() * m.num_actions();
        let tables = Tables {
            transitions: sparse_rows("T", raw_rows(m.transition_rows()), n, 2, |r| r.to_string())
                .unwrap(),
            observations: sparse_rows("O", raw_rows(&observation_rows(&m)), n, 2, |r| {
                r.to_string()
            })
            .unwrap(),
            num_observations: 2,
            rewards: m.rewards().to_vec(),
            start: vec![0.5, 0.5],
            discount: m.discount(),
            states: m.states().clone(),
            actions: m.actions().clone(),
            observation_names: m.observations().clone(),
        };
        assert_eq!(build(tables).unwrap(), m);
    }

    #[test]
    fn a_row_that_is_not_a_distribution_is_named() {
        let mut tables = tiger_tables();
        tables.rewards[0] = f64::NAN;
        assert_eq!(
            build(tables).unwrap_err().message,
            "R(s=tiger-left, a=listen) = NaN is not a finite number"
        );
        let mut tables = tiger_tables();
        tables.start = vec![0.5, 0.6];
        assert_eq!(
            build(tables).unwrap_err().message,
            "the initial distribution sums to 1.1, not 1 (tolerance 1e-5)"
        );
    }

    #[test]
    fn names_must_be_writable() {
        assert!(
            names("state", Some(vec!["a b".into()]), 1)
                .unwrap_err()
                .message
                .contains("\"a b\" is not a name of the .pomdp format")
        );
        assert_eq!(
            names("state", Some(vec!["a".into(), "a".into()]), 2)
                .unwrap_err()
                .message,
            "state name \"a\" is given twice"
        );
        assert_eq!(
            names("action", Some(vec!["a".into()]), 2)
                .unwrap_err()
                .message,
            "1 action names given, but the model has 2"
        );
    }
}
