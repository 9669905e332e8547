//! `rayshoot compare`: the paper's section 7 over saved outputs of `table`
//! and `profile`.
//!
//! - [`load`]: the outputs read, with their test conditions.
//! - [`measures`]: the measures per scene and RSA, their ratios to a
//!   baseline, what is missing, where Sigma and Delta disagree, and where
//!   the conditions withhold the ratio of times.
//! - [`statistics`]: minimum, maximum, average, variance; geometric means
//!   with a bootstrap interval.
//! - [`format`]: Markdown, CSV, LaTeX, JSON; [`charts`]: an SVG chart per
//!   measure; [`html`]: one self-contained page of both. They live here,
//!   beside what they show, rather than in `report/`: a comparison is made
//!   of reports, and data flows one way (report, then profile, then
//!   compare), so `report/` imports nothing of this module.

pub mod charts;
pub mod format;
pub mod html;
pub mod load;
pub mod measures;
pub mod statistics;

pub use measures::{compare, Comparison, MEASURES};
