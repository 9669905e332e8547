//! The runs of multiple run profiling, one at a time: the mode and K of
//! each ([`RunSpec`]), the way to make one ([`Runner`]), what is told of
//! them as they go ([`Progress`]), and how many one profile makes
//! ([`Config::runs`]), which the progress bar is sized by and which the
//! rounds of [`super::session`] keep to.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::report::estimator::Config;
use crate::report::run_report::RunReport;

/// The mode of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RunKind {
    Record,
    Normal,
    Replay,
}

/// One run to make.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunSpec {
    pub kind: RunKind,
    pub k: u32,
    /// The counting traversal (record runs) or not (timed runs).
    pub count: bool,
}

impl RunSpec {
    pub fn record() -> RunSpec {
        RunSpec {
            kind: RunKind::Record,
            k: 1,
            count: true,
        }
    }
    pub fn t_r(k: u32) -> RunSpec {
        RunSpec {
            kind: RunKind::Normal,
            k,
            count: false,
        }
    }
    pub fn t_rmin(k: u32) -> RunSpec {
        RunSpec {
            kind: RunKind::Replay,
            k,
            count: false,
        }
    }

    /// "record", "T_R", "T_R(2)", "T_R_MIN", "T_R_MIN(3)".
    pub fn label(&self) -> String {
        let base = match self.kind {
            RunKind::Record => return "record".into(),
            RunKind::Normal => "T_R",
            RunKind::Replay => "T_R_MIN",
        };
        if self.k == 1 {
            base.into()
        } else {
            format!("{base}({})", self.k)
        }
    }

    /// The mode's name in `RSA_MODE` / `mode=`.
    pub fn mode_name(&self) -> &'static str {
        match self.kind {
            RunKind::Record => "record",
            RunKind::Normal => "normal",
            RunKind::Replay => "replay",
        }
    }
}

/// A way to run the testing procedure once and read its report.
pub trait Runner {
    /// Run it for `accel` (a name the runner understands; "" for the
    /// program's own choice) as `spec` says, with the trace of this accel
    /// (written by the record run, read by the replays).
    fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport>;

    /// The same, as a run of round `round` (counted from 0; the record
    /// run is of round 0). A runner whose rounds run in processes of
    /// their own ([`super::worker`]) sends it to that round's process.
    fn run_in_round(&mut self, accel: &str, spec: &RunSpec, round: usize) -> Result<RunReport> {
        let _ = round;
        self.run(accel, spec)
    }
}

/// Told before and after every run.
pub trait Progress {
    fn begin(&mut self, what: &str);
    fn end(&mut self) {}
    /// `n` more runs than announced (replays repeated for a time budget).
    fn more(&mut self, _n: u64) {}
    /// `n` fewer runs than announced (the `T_R(K)` runs of an RSA whose
    /// tests are its own).
    fn fewer(&mut self, _n: u64) {}
}

impl<F: FnMut(&str)> Progress for F {
    fn begin(&mut self, what: &str) {
        self(what)
    }
}

impl Config {
    /// Runs one profile makes.
    pub fn runs(&self) -> usize {
        let triples = if self.replay_seconds > 0.0 {
            self.replays_min.clamp(1, self.replays.max(1))
        } else {
            self.replays.max(1)
        };
        let repeats = if self.repeat_seconds > 0.0 {
            self.repeats_min.clamp(1, self.repeats.max(1))
        } else {
            1
        };
        1 + (3 * repeats + 3 * triples) * self.rounds
    }
}
