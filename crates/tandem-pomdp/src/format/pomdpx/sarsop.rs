//! What SARSOP's `pomdpsol` allocates to load the file [`super::write_pomdpx`] writes for a
//! model, from the sizes of the model alone, so that a front end can say before writing
//! that SARSOP will not load it (and that the `.pomdp` export is the one to give it).
//!
//! Two costs of SARSOP's loader (AdaCompNUS/sarsop, `src/Parser/POMDPX/`) grow with the
//! file's variables rather than with its entries: `SparseTable` allocates one row for every
//! combination of a table's parents and counts them in an `int`, and a mixed model whose
//! hidden variable depends on the next value of the observed one (as every mixed model
//! tandem writes does) is loaded by `convertFactoredStateReparamTrans`, which enumerates
//! every (action, x, x', y) and keeps two |A| |X|² arrays of matrices.

use crate::model::Momdp;

use super::layout::Layout;
use super::mixed::hidden_table_rows;

/// The sizes SARSOP's loader allocates for a file tandem writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SarsopLoad {
    /// The most rows of one table (the product of its parents' sizes).
    pub table_rows: u128,
    /// The (action, x, x', y) the reparameterised loader enumerates: |A| |X|² |Y| for a
    /// mixed model, 0 for a plain POMDP (which SARSOP loads without it).
    pub combinations: u128,
    /// The matrices that loader keeps: 2 |A| |X|² (0 for a plain POMDP).
    pub matrices: u128,
}

impl SarsopLoad {
    /// The most rows SARSOP can count in a table: its `int`'s largest value.
    pub const MAX_TABLE_ROWS: u128 = i32::MAX as u128;

    /// The sizes for `model`'s export.
    pub fn of(model: &Momdp) -> SarsopLoad {
        let (a, s) = (model.num_actions() as u128, model.num_states() as u128);
        if model.is_flat() {
            return SarsopLoad {
                table_rows: a * s,
                combinations: 0,
                matrices: 0,
            };
        }
        let layout = Layout::of(model);
        let (x, y) = (model.num_observed() as u128, layout.width as u128);
        SarsopLoad {
            table_rows: (a * x * y).max(hidden_table_rows(model, &layout)),
            combinations: a * x * x * y,
            matrices: 2 * a * x * x,
        }
    }

    /// Whether every table's rows fit SARSOP's `int` (beyond it the loader cannot allocate
    /// them at all).
    pub fn rows_fit(&self) -> bool {
        self.table_rows <= Self::MAX_TABLE_ROWS
    }
}
