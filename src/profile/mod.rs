//! Multiple run profiling (METHOD.md, "Multiple run profiling"): a record
//! run, then rounds of the four timed runs interleaved, the fastest runs
//! of each kind, the solved costs and the thirteen parameters, checked by
//! a prediction. What a profile finds is published as the types of
//! [`crate::report`] ([`crate::report::profile::Profile`], the rows of
//! [`crate::report::row`]), which this module fills and the formats there
//! print.
//!
//! - [`equations`]: eqs. 2-12 and the corrected system as pure functions.
//! - [`schedule`]: one run to make ([`RunSpec`]) and the way to make it
//!   ([`Runner`]): run the testing procedure once in a given mode and read
//!   its report; what is told as runs go ([`Progress`]).
//! - [`session`]: the order of the runs: the record run, the rounds, the
//!   runs for precision, each checked ([`profile`], [`Session`]).
//! - [`analysis`]: what the runs give: the fastest of each kind, the
//!   solution, its spreads, the bootstrap intervals and the check.
//! - [`shared`]: the replays that the profiles of several RSAs of one
//!   program share, where their records gave the same answers.
//! - [`command`]: the runner of `rayshoot profile -- COMMAND`: the program
//!   run as a subprocess with the environment of each mode (`RSA_MODE`,
//!   `RSA_TRACE`, `RSA_K`, `RSA_COUNT`, `RSA_REPORT`), its JSON report read.
//! - [`spd`]: the runner of `rayshoot table`: the SPD testing procedure in
//!   this process, the mode in the accel string.
//! - [`table`]: `rayshoot table`: every scene profiled with every RSA,
//!   their rounds in turn, into the rows of Table 1.
//! - [`worker`]: the rounds of `rayshoot table` in processes of their own.

pub mod analysis;
pub mod command;
pub mod equations;
pub mod schedule;
pub mod session;
pub mod shared;
pub mod spd;
pub mod table;
pub mod worker;

#[cfg(test)]
mod tests;

pub use crate::report::estimator::{Config, Differences, Eq10, DEFAULT_K_MIN};
pub use crate::report::profile::Profile;
pub use crate::report::run_report::RunReport;
pub use equations::{Corrections, Counts, Solution, Times};
pub use schedule::{Progress, RunKind, RunSpec, Runner};
pub use session::{profile, profile_interleaved, Session};
