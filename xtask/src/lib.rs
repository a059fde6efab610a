//! tandem's automation as a library, so that the tests can recompute the figures:
//! [`figures`] computes the data of the paper's Figure 2 and Figure 3, [`fig4`] that of our
//! Figure 4 (one model of the human against three types) and its plot, [`fixtures`] renders
//! it as fixture text and diffs it, [`plot`] draws Figures 2 and 3 as SVG.

pub mod fig4;
pub mod figures;
pub mod fixtures;
pub mod plot;
