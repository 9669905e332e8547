//! `rayshoot compare`: the paper's section 7 over saved outputs of `table`
//! and `profile`.
//!
//! - [`load`]: the outputs read, with their test conditions.
//! - [`measures`]: the measures per scene and RSA, their ratios to a
//!   baseline, what is missing, where Sigma and Delta disagree, and where
//!   the conditions withhold the ratio of times.
//! - [`statistics`]: minimum, maximum, average, variance; geometric means
//!   with a bootstrap interval.
//! - [`format`]: Markdown, CSV, JSON.

pub mod format;
pub mod load;
pub mod measures;
pub mod statistics;

pub use measures::{compare, Comparison, MEASURES};
