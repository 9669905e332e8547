//! Multiple run profiling (METHOD.md, "Multiple run profiling"): a record
//! run, then rounds of the four timed runs interleaved, medians, the
//! solved costs and the thirteen parameters, checked by a prediction.
//!
//! - [`equations`]: eqs. 2-12 and the corrected system as pure functions.
//! - [`driver`]: the order of the runs and what is made of them, over any
//!   [`driver::Runner`]: a way to run the testing procedure once in a
//!   given mode and read its report.
//! - [`command`]: the runner of `rayshoot profile -- COMMAND`: the program
//!   run as a subprocess with the environment of each mode (`RSA_MODE`,
//!   `RSA_TRACE`, `RSA_K`, `RSA_COUNT`, `RSA_REPORT`), its JSON report read.
//! - [`spd`]: the runner of `rayshoot table`: the SPD testing procedure in
//!   this process, the mode in the accel string.
//! - [`table`]: the rows of the paper's Table 1, its published values,
//!   and the SVG chart of the Theta split; [`crate::report::table`]
//!   prints them.
//! - [`text`]: the progress bar.

pub mod command;
pub mod driver;
pub mod equations;
pub mod spd;
pub mod table;
pub mod text;

pub use driver::{
    profile, Config, Differences, Profile, RunKind, RunReport, RunSpec, Runner, DEFAULT_K_MIN,
};
pub use equations::{Corrections, Counts, Solution, Times};
