//! What an accel and a probe share: the numbering of the files named by
//! the environment, the bracket of the testing procedure, and the report
//! made from the counters.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serde_json::{Map, Value};

use crate::accel::spec::{Mode, RunOptions};
use crate::error::{Error, Result};
use crate::report::{Output, Queries};
use crate::stats::{Sigma, Totals};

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

/// Everything a report is made of, for an accel and for a probe alike.
pub struct OutputParts {
    pub accel: String,
    pub n_obj: u64,
    /// Zero-area primitives among the `n_obj`.
    pub n_degenerate: u64,
    pub sigma: Sigma,
    pub totals: Totals,
    /// Seconds inside the library answering queries.
    pub t_inside: f64,
    pub counting: bool,
    pub t_b: f64,
    pub t_r: f64,
    pub mode: Mode,
    pub k: u32,
    pub valid: bool,
    pub details: Value,
}

/// The minimum testing output of one run from its parts.
pub fn make_output(p: OutputParts) -> Output {
    let t = p.totals;
    let all = t.all();
    let n = all.queries as f64;
    let counting = p.counting;
    let per = |x: u64| {
        if counting && all.queries > 0 {
            x as f64 / n
        } else {
            f64::NAN
        }
    };
    let tests = all.succ + all.fail;
    let r_itm = if counting && all.hits > 0 {
        tests as f64 / all.hits as f64
    } else {
        f64::NAN
    };
    let mut accel = p.accel;
    if p.k != 1 {
        accel.push_str(&format!(";k={}", p.k));
    }
    if !counting {
        accel.push_str(";count=off");
    }
    Output {
        accel,
        n_obj: p.n_obj,
        n_g: p.sigma.n_g,
        n_e: p.sigma.n_e,
        n_ee: p.sigma.n_ee,
        n_er: p.sigma.n_er,
        r_itm,
        n_ts: per(all.steps),
        n_ets: per(all.elementary),
        n_eets: per(all.empty),
        theta_a: f64::NAN,
        theta_it: f64::NAN,
        theta_ts: f64::NAN,
        t_b: p.t_b,
        t_r: p.t_r,
        n_rays: all.queries,
        n_hits: all.hits,
        n_it_succ: if counting { all.succ } else { 0 },
        n_it_fail: if counting { all.fail } else { 0 },
        n_invalid: t.invalid,
        r_si: if all.queries > 0 {
            all.hits as f64 / n
        } else {
            f64::NAN
        },
        mode: p.mode as u32,
        k: p.k,
        n_degenerate: p.n_degenerate,
        mode_name: p.mode.name().to_string(),
        counting,
        t_inside: p.t_inside,
        it_succ_per_query: per(all.succ),
        it_fail_per_query: per(all.fail),
        queries: Queries {
            closest: *t.closest(),
            any: *t.any(),
        },
        valid: p.valid,
        details: p.details,
    }
}

/// The JSON report: the output's fields, then the facts of the mode
/// (`differences` and `ties` in verify mode, `diverged_at` in replay mode,
/// ...) at the top level.
pub fn output_json(out: &Output, facts: Map<String, Value>) -> String {
    let mut v = serde_json::to_value(out).unwrap_or(Value::Null);
    if let Value::Object(m) = &mut v {
        for (k, x) in facts {
            m.insert(k, x);
        }
    }
    serde_json::to_string_pretty(&v).expect("a report always serialises")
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
