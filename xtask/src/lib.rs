//! tandem's automation as a library, so that the tests can recompute the figures:
//! [`figures`] computes the data of the paper's Figure 2 and Figure 3, [`fixtures`] renders
//! it as fixture text and diffs it, [`plot`] draws it as SVG.

pub mod figures;
pub mod fixtures;
pub mod plot;
