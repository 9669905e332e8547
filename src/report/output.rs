//! The minimum testing output of one run, made from its counters and
//! times, and its JSON report.

use serde_json::{Map, Value};

use crate::stats::{Sigma, Totals};

use super::{Output, Queries};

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
    /// `rsa_output.mode` and its name.
    pub mode: u32,
    pub mode_name: &'static str,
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
        mode: p.mode,
        k: p.k,
        n_degenerate: p.n_degenerate,
        mode_name: p.mode_name.to_string(),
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
