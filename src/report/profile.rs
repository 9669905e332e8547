//! The published result of one profile ([`Profile`]: the record run, the
//! times, the solution, its spreads and intervals, the check, every run)
//! and its formats: an aligned text block, several side by side, and the
//! saved JSON that `rayshoot compare` reads. The profile fills it in; the
//! formats and the tables of `rayshoot table` read it.

use std::fmt::Write as _;

use serde::Serialize;

use crate::report::conditions::{Conditions, SCHEMA_VERSION};
use crate::report::digits::decimals;
use crate::report::estimator::{Config, Differences, Eq10};
use crate::report::model::{Counts, Solution, Times};
use crate::report::run_report::RunReport;
use crate::report::{Partial, Range};

/// One timed run as it went.
#[derive(Debug, Clone, Serialize)]
pub struct RunRecord {
    pub label: String,
    /// 0-5: `T_R`, `T_R(K)`, `T_R(K2)`, `T_R_MIN`, `T_R_MIN(K)`,
    /// `T_R_MIN(K2)`.
    pub kind: usize,
    pub round: usize,
    pub t_r: f64,
    pub t_b: f64,
    pub t_inside: f64,
}

/// The spread of every solved figure over the rounds.
#[derive(Debug, Clone, Serialize)]
pub struct Spread {
    pub c_succ: Range,
    pub c_fail: Range,
    pub c_ts: Range,
    pub t_app: Range,
    pub t_app_inside: Range,
    pub t_rsa_min: Range,
    pub theta_a: Range,
    pub theta_it: Range,
    pub theta_ts: Range,
    /// `Theta_IT + Theta_TS`.
    pub theta_rsa: Range,
    pub t_r: Range,
    pub t_r_k: Range,
    pub t_rmin: Range,
    pub t_rmin_k: Range,
}

/// The prediction check.
#[derive(Debug, Clone, Serialize)]
pub struct Check {
    pub k: u32,
    /// The fastest check runs, their differences taken as the solution's
    /// were (see `Config::differences`): with the in-library clock, the
    /// fastest `T_R` (`T_R_MIN`) plus the in-library difference of the
    /// check runs.
    pub t_r_measured: f64,
    pub t_rmin_measured: f64,
    pub t_r_predicted: f64,
    pub t_rmin_predicted: f64,
    pub predict_error: f64,
    /// The error of each round's own prediction, min-max.
    pub predict_error_spread: Range,
    /// The paper's check: the whole check runs' times against what the
    /// solution by run times (`Profile::solution_by_run`) predicts. The
    /// same as `predict_error` with `Differences::Run`.
    pub predict_error_by_run: f64,
}

/// Everything one profile found.
#[derive(Debug, Clone, Serialize)]
pub struct Profile {
    /// The RSA as the record run named it.
    pub accel: String,
    pub config: Config,
    /// The record run's report: Sigma, Delta, the counts.
    pub record: RunReport,
    pub counts: Counts,
    /// The four times of the fit: the fastest runs, with the differences
    /// between kinds as `config.differences` says.
    pub times: Times,
    /// Median T_B of the `T_R` runs.
    pub t_b: f64,
    pub solution: Solution,
    /// The same from the run times alone (the paper's way), beside.
    pub times_by_run: Times,
    pub solution_by_run: Solution,
    /// `T_R - t_inside` of the `T_R` runs (each the fastest): T_app by
    /// the clock.
    pub t_app_inside: f64,
    /// The least `t_inside` of the `T_R` runs.
    pub t_inside: f64,
    /// The replay runs' time inside the library per query, less the bare
    /// successful tests (`r_SI * C_succ`): the replay machinery's own cost.
    pub replay_cost_per_query: f64,
    pub spread: Spread,
    pub check: Check,
    pub warnings: Vec<String>,
    /// What cannot be known of this RSA, and why (printed as "unknown").
    pub unknown: Vec<String>,
    /// The counts the record run's report does not know, by key: `null`
    /// in the JSON and "—" in the tables.
    pub partial: Vec<Partial>,
    /// 90 % interval of a rerun's `Theta_IT + Theta_TS`: the bootstrap's
    /// over whole rounds, widened by √2 about the figure.
    pub theta_rsa_ci: Range,
    /// The same of `T_RSA_MIN`.
    pub t_rsa_min_ci: Range,
    /// The RSAs whose replay runs this profile's ideal RSA shares
    /// (`analysis::with_shared_replays`).
    pub replays_shared_with: Vec<String>,
    pub runs: Vec<RunRecord>,
}

impl Profile {
    /// `Theta_IT + Theta_TS`: how many times slower than the ideal RSA.
    pub fn theta_rsa(&self) -> f64 {
        self.solution.theta_rsa
    }
}

fn f(x: f64) -> String {
    if x.is_nan() {
        "n/a".into()
    } else {
        format!("{x:.4}")
    }
}

fn ns(x: f64) -> String {
    if x.is_nan() {
        "n/a".into()
    } else {
        format!("{:.2} ns", x * 1e9)
    }
}

fn nsr(r: Range) -> String {
    format!("[{} – {}]", ns(r.0), ns(r.1))
}

fn fr(r: Range) -> String {
    format!("[{} – {}]", f(r.0), f(r.1))
}

/// A time and its spread, both with the digits the spread supports.
fn sr(x: f64, r: Range) -> String {
    let d = decimals(x, r);
    format!("{x:.d$} s  [{:.d$} – {:.d$} s]", r.0, r.1)
}

/// The result of one profile as an aligned text block: the thirteen
/// parameters, the solved costs, both estimates of T_app, T_RSA_MIN, the
/// spreads (min–max over rounds), the prediction check and the warnings.
pub fn profile_text(p: &Profile, what: &str) -> String {
    let r = &p.record;
    let s = &p.solution;
    let sp = &p.spread;
    let c = &p.config;
    let mut o = String::new();
    let _ = writeln!(o, "profile of {what}");
    let _ = writeln!(o, "  accel        {}", p.accel);
    if let Some(n) = r.trace_threads.filter(|&n| n > 1) {
        let _ = writeln!(
            o,
            "  replay       keyed: the record had {n} threads asking, whose queries come in another order each run, so the replays find each answer by the query's fingerprint"
        );
    }
    let tests = p.counts.tests_known;
    let _ = writeln!(
        o,
        "  runs         record, {} rounds of {}T_R_MIN, T_R_MIN({km}), T_R_MIN({k2}), {} timed runs in all (each kind: the mean of its fastest fifth; differences between kinds by {}){}",
        c.rounds,
        if tests {
            format!("T_R, T_R({k}), T_R({k2}), ", k = c.k, k2 = c.check_k)
        } else {
            "T_R, ".to_string()
        },
        p.runs.len(),
        match c.differences {
            Differences::Library => "the in-library clock",
            Differences::Run => "the run times",
        },
        if c.corrections.is_plain() {
            String::new()
        } else {
            format!(
                "; corrected: r_corr_rep {}, r_corr_hit {}, r_corr_fail {}",
                c.corrections.rep, c.corrections.hit, c.corrections.fail
            )
        },
        km = c.k_min,
        k2 = c.check_k
    );
    // What cannot be known is printed as such, never as a number.
    let unk = |known: bool, x: String| if known { x } else { "unknown".to_string() };
    let steps = p.counts.n_ts.is_some();
    let count = |x: Option<u64>| x.map_or("unknown".to_string(), |x| x.to_string());
    let _ = writeln!(
        o,
        "  N_OBJ        {}   N_rays {}   r_SI {}   tests/query succ {} fail {}",
        r.n_obj,
        r.n_rays,
        f(p.counts.r_si),
        unk(tests, f(p.counts.it_succ)),
        unk(tests, f(p.counts.it_fail))
    );
    let _ = writeln!(
        o,
        "  Sigma        N_G {}  N_E {}  N_EE {}  N_ER {}",
        count(r.n_g),
        count(r.n_e),
        count(r.n_ee),
        count(r.n_er)
    );
    let _ = writeln!(
        o,
        "  Delta        r_ITM {}  N_TS {}  N_ETS {}  N_EETS {}",
        unk(tests, f(r.r_itm)),
        unk(steps, f(r.n_ts)),
        unk(steps, f(r.n_ets)),
        unk(steps, f(r.n_eets))
    );
    let _ = writeln!(o, "  Theta_A      {}  {}", f(s.theta_a), fr(sp.theta_a));
    let split = |x: f64, r: Range| {
        if tests {
            format!("{}  {}", f(x), fr(r))
        } else {
            "unknown (see below)".to_string()
        }
    };
    let _ = writeln!(o, "  Theta_IT     {}", split(s.theta_it, sp.theta_it));
    let _ = writeln!(o, "  Theta_TS     {}", split(s.theta_ts, sp.theta_ts));
    let _ = writeln!(
        o,
        "  Theta_IT+TS  {}  {}   (times slower than the ideal RSA; 90 % interval of a rerun {})",
        f(s.theta_rsa),
        fr(sp.theta_rsa),
        fr(p.theta_rsa_ci)
    );
    if p.config.differences == Differences::Library {
        let _ = writeln!(
            o,
            "               {}   (from the run times alone, as in the paper; T_RSA_MIN {:.6} s)",
            f(p.solution_by_run.theta_rsa),
            p.solution_by_run.t_rsa_min
        );
    }
    let _ = writeln!(o, "  T_B          {:.6} s", p.t_b);
    let _ = writeln!(o, "  T_R          {}", sr(p.times.t_r, sp.t_r));
    if tests {
        let _ = writeln!(o, "  T_R({})       {}", c.k, sr(p.times.t_r_k, sp.t_r_k));
    } else {
        let _ = writeln!(
            o,
            "  T_R({})       not run (the tests are not repeatable)",
            c.k
        );
    }
    let _ = writeln!(o, "  T_R_MIN      {}", sr(p.times.t_rmin, sp.t_rmin));
    let _ = writeln!(
        o,
        "  T_R_MIN({})   {}",
        c.k_min,
        sr(p.times.t_rmin_k, sp.t_rmin_k)
    );
    if p.config.differences == Differences::Library {
        let _ = writeln!(
            o,
            "               (the fastest runs of each kind; T_R_MIN as T_R less the difference of their time inside the library, T_R({k}) and T_R_MIN({km}) as T_R and T_R_MIN plus the time K = {k} and K = {km} added inside it)",
            k = c.k,
            km = c.k_min
        );
    }
    let _ = writeln!(o, "  C_succ       {}  {}", ns(s.c_succ), nsr(sp.c_succ));
    let cost = |x: f64, r: Range, known: bool| {
        if known {
            format!("{}  {}", ns(x), nsr(r))
        } else {
            "unknown (see below)".to_string()
        }
    };
    let _ = writeln!(o, "  C_fail       {}", cost(s.c_fail, sp.c_fail, tests));
    let _ = writeln!(
        o,
        "  C_TS         {}",
        cost(s.c_ts, sp.c_ts, tests && steps)
    );
    let _ = writeln!(o, "  T_RSA_MIN    {}", sr(s.t_rsa_min, sp.t_rsa_min));
    match c.eq10 {
        Eq10::Corrected => {
            let _ = writeln!(
                o,
                "  T_app        {}   (eq. 10 less the ideal RSA's machinery, {} per query: the one Theta uses)",
                sr(s.t_app, sp.t_app),
                ns(s.t_machinery / p.counts.n_rays)
            );
            let d = decimals(s.t_app, sp.t_app);
            let _ = writeln!(
                o,
                "  T_app        {:.d$} s   (the plain eq. 10, the machinery counted as the application's: Theta_A {}, Theta_IT+TS {})",
                s.t_app_raw,
                f(s.t_app_raw / s.t_rsa_min),
                f((p.times.t_r - s.t_app_raw) / s.t_rsa_min)
            );
        }
        Eq10::Plain => {
            let _ = writeln!(
                o,
                "  T_app        {}   (the plain eq. 10)",
                sr(s.t_app, sp.t_app)
            );
        }
    }
    let _ = writeln!(
        o,
        "  T_app        {}   (in-library clock: T_R - t_inside, t_inside {:.6} s; clock/eq. 10 {})",
        sr(p.t_app_inside, sp.t_app_inside),
        p.t_inside,
        f(p.t_app_inside / s.t_app)
    );
    let _ = writeln!(
        o,
        "  replay cost  {} per query (the replay runs' time in the library less r_SI * C_succ)",
        ns(p.replay_cost_per_query)
    );
    let ck = &p.check;
    let t_r_check = if tests {
        format!(
            "T_R({k}) measured {:.6} s, predicted {:.6} s; ",
            ck.t_r_measured,
            ck.t_r_predicted,
            k = ck.k
        )
    } else {
        String::new()
    };
    let like = match p.config.differences {
        Differences::Library => {
            "; measured: the fastest T_R plus the in-library difference, as the solution's"
        }
        Differences::Run => "",
    };
    let _ = writeln!(
        o,
        "  predict_error {:.2} %   ({t_r_check}T_R_MIN({k}) measured {:.6} s, predicted {:.6} s{like})",
        ck.predict_error * 100.0,
        ck.t_rmin_measured,
        ck.t_rmin_predicted,
        k = ck.k
    );
    let _ = writeln!(
        o,
        "  predict_error by run times {:.2} %   (the whole check runs against the solution by run times)",
        ck.predict_error_by_run * 100.0
    );
    for u in &p.unknown {
        let _ = writeln!(o, "  UNKNOWN      {u}");
    }
    for w in &p.warnings {
        let _ = writeln!(o, "  WARNING      {w}");
    }
    o
}

/// Several profiles of one program side by side: the Thetas of each RSA
/// (Theta_IT and Theta_TS "unknown" where only their sum is known).
pub fn comparison_text(profiles: &[Profile], what: &str) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "Theta of each RSA on {what}");
    let _ = writeln!(
        o,
        "  {:<44} {:>10} {:>10} {:>10} {:>12} {:>11}",
        "accel", "Theta_A", "Theta_IT", "Theta_TS", "Theta_IT+TS", "T_R"
    );
    for p in profiles {
        let s = &p.solution;
        let split = |x: f64| {
            if p.counts.tests_known {
                f(x)
            } else {
                "unknown".into()
            }
        };
        let _ = writeln!(
            o,
            "  {:<44} {:>10} {:>10} {:>10} {:>12} {:>9.4} s",
            p.accel,
            f(s.theta_a),
            split(s.theta_it),
            split(s.theta_ts),
            f(s.theta_rsa),
            p.times.t_r
        );
    }
    o
}

/// The saved output: the schema's version, the test conditions and the
/// profiles.
pub fn json(profiles: &[Profile], conditions: &Conditions) -> String {
    let doc = serde_json::json!({
        "schema_version": SCHEMA_VERSION,
        "conditions": conditions,
        "profiles": profiles,
    });
    serde_json::to_string_pretty(&doc).expect("profiles serialise")
}

/// The Embree versions the reports of `profiles` name, for the conditions
/// of a saved output: the library's own version string where Embree ran
/// in this process, the library the shim passed through to otherwise.
pub fn embree_versions<'a>(profiles: impl IntoIterator<Item = &'a Profile>) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for p in profiles {
        let d = &p.record.details;
        let name = match (d["embree_version"].as_str(), d["passthrough"].as_str()) {
            (Some(version), _) => version.to_string(),
            (None, Some(lib)) => format!("{lib} (through the shim; its version is not reported)"),
            _ => continue,
        };
        if !v.contains(&name) {
            v.push(name);
        }
    }
    v
}
