//! What an accel and a probe share: the numbering of the files named by
//! the environment and the bracket of the testing procedure.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use super::spec::RunOptions;
use crate::error::{Error, Result};

/// How many accels this process has built: the second and later ones that
/// take a file name from the environment get `.1`, `.2`, ... appended.
static BUILT: AtomicUsize = AtomicUsize::new(0);

/// The number of the accel or probe being made (0 for the first of the
/// process), for the numbering of file names from the environment.
pub(crate) fn next_number() -> usize {
    BUILT.fetch_add(1, Ordering::Relaxed)
}

pub(crate) fn numbered(path: &str, nth: usize) -> String {
    if nth == 0 {
        path.to_string()
    } else {
        format!("{path}.{nth}")
    }
}

/// The process's CPU time so far (all threads).
pub fn process_cpu() -> Duration {
    cpu_time::ProcessTime::try_now()
        .map(|t| t.as_duration())
        .unwrap_or_default()
}

/// Bracket of the testing procedure, in wall-clock and process CPU time.
#[derive(Default, Clone, Copy)]
pub(crate) struct Tp {
    begin: Option<(Instant, Duration)>,
    end: Option<(Instant, Duration)>,
}

impl Tp {
    /// The bracket begins now.
    pub(crate) fn begin(&mut self) {
        *self = Tp {
            begin: Some((Instant::now(), process_cpu())),
            end: None,
        };
    }

    /// The bracket ends now (when it has begun).
    pub(crate) fn end(&mut self) {
        if self.begin.is_some() {
            self.end = Some((Instant::now(), process_cpu()));
        }
    }

    /// Wall-clock seconds of the bracket when there is one, else from
    /// `since` to now.
    pub(crate) fn seconds(&self, since: Instant) -> f64 {
        match (self.begin, self.end) {
            (Some(b), Some(e)) => (e.0 - b.0).as_secs_f64(),
            (Some(b), None) => b.0.elapsed().as_secs_f64(),
            _ => since.elapsed().as_secs_f64(),
        }
    }

    /// The same in the process's CPU time (all threads), from `since_cpu`
    /// when there is no bracket.
    pub(crate) fn cpu_seconds(&self, since_cpu: Duration) -> f64 {
        let now = process_cpu;
        let d = match (self.begin, self.end) {
            (Some(b), Some(e)) => e.1.saturating_sub(b.1),
            (Some(b), None) => now().saturating_sub(b.1),
            _ => now().saturating_sub(since_cpu),
        };
        d.as_secs_f64()
    }
}

/// The trace file of a run: `trace=` as given, `RSA_TRACE` numbered for the
/// second and later accels of the process.
pub(crate) fn trace_path(run: &RunOptions, nth: usize) -> Result<String> {
    match &run.trace {
        Some(p) if run.trace_from_option => Ok(p.clone()),
        Some(p) => Ok(numbered(p, nth)),
        None => Err(Error::invalid(format!(
            "mode '{}' needs a trace file (trace=FILE or RSA_TRACE)",
            run.mode.name()
        ))),
    }
}
