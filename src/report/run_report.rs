//! What a profile reads of one run's JSON report (librsa's, or the
//! Embree shim's): the minimum testing output read back, with how a report
//! that does not know a field reads it. It lives beside the schema that
//! writes those keys, so that a test ties the two together.

use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{Error, Result, Status};

use super::{Known, Tests};

fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A count the RSA does not know (`null`: Embree's tests) reads as 0;
/// `tests_repeatable` says whether it is a count at all.
fn zero_if_null<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<u64, D::Error> {
    Ok(Option::<u64>::deserialize(d)?.unwrap_or(0))
}

/// What a profile reads of a run's JSON report (the keys of
/// [`crate::report::schema`] but the Thetas, and a few more); NaN is
/// written as `null`. Its fields are written out, since each says how a
/// report that does not know it reads; a test ties them to the list.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct RunReport {
    #[serde(default)]
    pub accel: String,
    #[serde(default)]
    pub n_obj: u64,
    #[serde(default)]
    pub n_g: Option<u64>,
    #[serde(default)]
    pub n_e: Option<u64>,
    #[serde(default)]
    pub n_ee: Option<u64>,
    #[serde(default)]
    pub n_er: Option<u64>,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub r_itm: f64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub n_ts: f64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub n_ets: f64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub n_eets: f64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub t_b: f64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub t_r: f64,
    /// The wall-clock T_R, when `t_r` is a CPU time.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub t_r_wall: f64,
    /// T_R in the process's CPU time, as the library reports it.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub t_r_cpu: f64,
    /// Threads whose calls the in-library clock timed (`t_inside` is the
    /// sum of their times).
    #[serde(default = "one_thread")]
    pub t_inside_threads: u32,
    #[serde(default)]
    pub n_rays: u64,
    #[serde(default)]
    pub n_hits: u64,
    #[serde(default, deserialize_with = "zero_if_null")]
    pub n_it_succ: u64,
    #[serde(default, deserialize_with = "zero_if_null")]
    pub n_it_fail: u64,
    #[serde(default)]
    pub n_invalid: u64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub r_si: f64,
    #[serde(default)]
    pub mode: u32,
    #[serde(default)]
    pub k: u32,
    #[serde(default)]
    pub n_degenerate: u64,
    #[serde(default, deserialize_with = "nan_if_null")]
    pub t_inside: f64,
    #[serde(default = "yes")]
    pub valid: bool,
    #[serde(default)]
    pub counting: bool,
    #[serde(default)]
    pub error: Option<String>,
    /// Whether the RSA's intersection tests are the library's, counted and
    /// repeated K times: not for Embree in the shim's passthrough mode
    /// (`tests_repeatable: false` in its report), whose `T_R(K)` runs are
    /// then not made. Absent (librsa's reports): they are.
    #[serde(default)]
    pub tests_repeatable: Option<bool>,
    /// The threads that asked queries in a record run (absent in the
    /// other modes): more than one, and the replays go by the queries'
    /// fingerprints, since the order of the queries changes from run to
    /// run.
    #[serde(default)]
    pub trace_threads: Option<u32>,
    /// Which counts the report knows ([`Known::of_report`]): an unknown
    /// Sigma is `None`, unknown steps and a partial `r_itm` are NaN.
    #[serde(skip_deserializing, default)]
    pub known: Known,
    /// What the report says of the structure, kept for the record
    /// (Embree's version, among others).
    #[serde(default)]
    pub details: serde_json::Value,
}

fn yes() -> bool {
    true
}

fn nan() -> f64 {
    f64::NAN
}

fn one_thread() -> u32 {
    1
}

impl RunReport {
    /// Take `t_r` as CPU time `cpu` (keeping the wall time in
    /// `t_r_wall`), and the in-library clock's `t_inside`, a wall time, as
    /// the same share of it: the time the core was taken away falls inside
    /// and outside the library alike.
    ///
    /// With several threads asking, `t_inside` is the sum of their times
    /// (thread-seconds, like the process's CPU time) and the share is that
    /// of the CPU time in the threads' wall-clock time, `cpu / (threads *
    /// t_r)`, at most 1: scaled by `cpu / t_r` alone, two busy threads'
    /// time inside came out twice as large as the whole run.
    pub fn use_cpu_time(&mut self, cpu: f64) {
        if self.t_r > 0.0 && cpu > 0.0 {
            let threads = f64::from(self.t_inside_threads.max(1));
            let share = if threads > 1.0 {
                (cpu / (threads * self.t_r)).min(1.0)
            } else {
                cpu / self.t_r
            };
            self.t_inside *= share;
            self.t_r_wall = self.t_r;
            self.t_r = cpu;
        }
    }

    /// From the JSON text of a report.
    pub fn from_json(text: &str, what: &str) -> Result<RunReport> {
        let bad = |e: serde_json::Error| {
            Error::new(
                Status::ErrParse,
                format!("the report of {what} is not a librsa report: {e}"),
            )
        };
        // Read as the report first, so that an error names its line and
        // column; then as a value, for what the report says it knows.
        let mut r: RunReport = serde_json::from_str(text).map_err(bad)?;
        let v: serde_json::Value = serde_json::from_str(text).map_err(bad)?;
        let known = Known::of_report(&v);
        r.forget_unknown(known);
        Ok(r)
    }

    /// Set what `known` says is not known to `None` or NaN, never 0.
    pub fn forget_unknown(&mut self, known: Known) {
        self.known = known;
        if !known.sigma {
            self.n_g = None;
            self.n_e = None;
            self.n_ee = None;
            self.n_er = None;
        }
        if !known.steps {
            self.n_ts = f64::NAN;
            self.n_ets = f64::NAN;
            self.n_eets = f64::NAN;
        }
        if known.tests != Tests::All {
            self.r_itm = f64::NAN;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_report_reads_every_field_of_a_single_run() {
        use crate::report::schema::{fields, Group, Kind};
        // A single run leaves the Thetas NaN: the profile solves them.
        let v = serde_json::to_value(RunReport::default()).unwrap();
        for f in fields().filter(|f| !(f.group == Group::Theta && f.kind == Kind::Ratio)) {
            assert!(v.get(f.key).is_some(), "RunReport has no {}", f.key);
        }
    }
}
