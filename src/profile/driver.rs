//! The order of the runs of multiple run profiling and what is made of
//! them, over any way of running the testing procedure once ([`Runner`]).
//!
//! 1. A record run (counting on, not timed): Sigma, Delta and the counts
//!    of the model (`N_rays`, `r_SI`, `N_IT_succ`, `N_IT_fail`, `N_TS`),
//!    and the trace of answers.
//! 2. `N` rounds of the four timed runs, `T_R`, `T_R(K)`, `T_R_MIN`,
//!    `T_R_MIN(K)`, and of the two check runs, `T_R(K2)` and
//!    `T_R_MIN(K2)`, all with the non-counting traversal (the one whose
//!    speed is the point; the counts are those of the record run, since
//!    the queries and the traversal are the same). A round is four blocks,
//!    `T_R`, `T_R(K)`, `T_R(K2)` and the replays, the first block turning
//!    with the round, so that no run is always first or last. A block may
//!    repeat its runs (for a time budget: the replays are cheap, and their
//!    small differences matter most), and the fastest of each kind is the
//!    round's (what other processes do to a run only ever adds time);
//!    across rounds, medians. Every timed run must
//!    be valid (a replay that diverged is not) and ask as many queries as
//!    the record run.
//! 3. The medians of the four times solve eqs. 9-12; each round's times
//!    solve them too, for the spread (min-max over rounds) of every figure.
//! 4. The medians of the check runs are compared with what the solved
//!    costs predict: `predict_error` is the larger relative error. The
//!    check runs are interleaved with the others rather than run after
//!    them, so that a change of the machine's load during the profile
//!    does not show as an error of the model.
//!
//! Besides: `T_app` from the in-library clock (`T_R - t_inside` of the
//! `T_R` runs, median), and the replay machinery's own cost per query (the
//! replay runs' `t_inside` less the bare successful tests,
//! `N_rays * r_SI * C_succ`, per query).

use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{Error, Result, Status};

use super::equations::{self, median, spread, Corrections, Counts, Solution, Times};

/// The mode of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RunKind {
    Record,
    Normal,
    Replay,
}

/// One run to make.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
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

fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A count the RSA does not know (`null`: Embree's tests) reads as 0;
/// `tests_repeatable` says whether it is a count at all.
fn zero_if_null<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<u64, D::Error> {
    Ok(Option::<u64>::deserialize(d)?.unwrap_or(0))
}

/// What the driver reads of a run's JSON report (the keys of
/// `rsa_output` and a few more); NaN is written as `null`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct RunReport {
    #[serde(default)]
    pub accel: String,
    #[serde(default)]
    pub n_obj: u64,
    #[serde(default)]
    pub n_g: u64,
    #[serde(default)]
    pub n_e: u64,
    #[serde(default)]
    pub n_ee: u64,
    #[serde(default)]
    pub n_er: u64,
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
}

fn yes() -> bool {
    true
}

fn nan() -> f64 {
    f64::NAN
}

impl RunReport {
    /// Take `t_r` as CPU time `cpu` (keeping the wall time in
    /// `t_r_wall`), and the in-library clock's `t_inside`, a wall time, as
    /// the same share of it: the time the core was taken away falls inside
    /// and outside the library alike.
    pub fn use_cpu_time(&mut self, cpu: f64) {
        if self.t_r > 0.0 && cpu > 0.0 {
            self.t_inside *= cpu / self.t_r;
            self.t_r_wall = self.t_r;
            self.t_r = cpu;
        }
    }

    /// From the JSON text of a report.
    pub fn from_json(text: &str, what: &str) -> Result<RunReport> {
        serde_json::from_str(text).map_err(|e| {
            Error::new(
                Status::ErrParse,
                format!("the report of {what} is not a librsa report: {e}"),
            )
        })
    }
}

/// How to profile.
#[derive(Debug, Clone, Serialize)]
pub struct Config {
    /// Rounds of the four timed runs.
    pub rounds: usize,
    /// K of the `T_R(K)` and `T_R_MIN(K)` runs (the paper's is 2).
    pub k: u32,
    /// K' of the check runs.
    pub check_k: u32,
    pub corrections: Corrections,
    /// Pairs of replay runs (`T_R_MIN`, `T_R_MIN(K)`) per round, whose
    /// medians are the round's: the ideal RSA's share of `T_R_MIN` is
    /// small, so its difference needs more runs than `T_R`'s (and they
    /// are the cheap ones).
    pub replays: usize,
    /// When positive: replay triples are repeated, up to `replays`, until
    /// this many seconds of a round are spent on them.
    pub replay_seconds: f64,
    /// At least this many replay triples a round (with `replay_seconds`).
    pub replays_min: usize,
    /// When positive: each of `T_R`, `T_R(K)`, `T_R(K2)` is repeated, up
    /// to `repeats` times, until this many seconds of its block are spent.
    pub repeat_seconds: f64,
    pub repeats: usize,
    /// At least this many runs of each of `T_R`, `T_R(K)`, `T_R(K2)` a
    /// round (with `repeat_seconds`): on a shared machine a run is now and
    /// then 20-50 % slower for the whole of it (a neighbour on the same
    /// core), and only the fastest of two sees through that.
    pub repeats_min: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            rounds: 5,
            k: 2,
            check_k: 3,
            corrections: Corrections::default(),
            replays: 1,
            replay_seconds: 0.0,
            replays_min: 1,
            repeat_seconds: 0.0,
            repeats: 1,
            repeats_min: 1,
        }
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

/// One timed run as it went.
#[derive(Debug, Clone, Serialize)]
pub struct RunRecord {
    pub label: String,
    pub round: usize,
    pub t_r: f64,
    pub t_b: f64,
    pub t_inside: f64,
}

/// The smallest and largest of a figure over the rounds.
pub type Range = (f64, f64);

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
    /// Medians over the rounds.
    pub t_r_measured: f64,
    pub t_rmin_measured: f64,
    pub t_r_predicted: f64,
    pub t_rmin_predicted: f64,
    pub predict_error: f64,
    /// The error of each round's own prediction, min-max.
    pub predict_error_spread: Range,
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
    /// Medians of the four timed runs.
    pub times: Times,
    /// Median T_B of the `T_R` runs.
    pub t_b: f64,
    pub solution: Solution,
    /// `T_R - t_inside` of the `T_R` runs (median): T_app by the clock.
    pub t_app_inside: f64,
    /// Median `t_inside` of the `T_R` runs.
    pub t_inside: f64,
    /// The replay runs' time inside the library per query, less the bare
    /// successful tests (`r_SI * C_succ`): the replay machinery's own cost.
    pub replay_cost_per_query: f64,
    pub spread: Spread,
    pub check: Check,
    pub warnings: Vec<String>,
    /// What cannot be known of this RSA, and why (printed as "unknown").
    pub unknown: Vec<String>,
    pub runs: Vec<RunRecord>,
}

impl Profile {
    /// `Theta_IT + Theta_TS`: how many times slower than the ideal RSA.
    pub fn theta_rsa(&self) -> f64 {
        self.solution.theta_rsa
    }
}

/// The run of least `t_r` of several of the same kind; a report of NaN
/// times for a kind not run.
fn fastest_report(v: Vec<RunReport>) -> RunReport {
    v.into_iter()
        .min_by(|a, b| a.t_r.total_cmp(&b.t_r))
        .unwrap_or(RunReport {
            t_r: f64::NAN,
            t_b: f64::NAN,
            t_inside: f64::NAN,
            ..Default::default()
        })
}

/// Why the parts of an RSA whose tests are its own are unknown.
pub const UNKNOWN_TESTS: &str = "the RSA's intersection tests are its own (Embree through the shim's passthrough): they are neither counted (N_IT) nor repeated by K, so T_R(K) is not run and C_fail, C_TS, Theta_IT and Theta_TS apart cannot be solved; only their sum Theta_IT + Theta_TS = (T_R - T_app) / T_RSA_MIN can";
/// Why `N_TS` is unknown.
pub const UNKNOWN_STEPS: &str = "the RSA does not expose its traversal steps: N_TS is unknown (eq. 12 gives only the product N_TS * C_TS)";

fn check_run(rec: &RunReport, r: &RunReport, label: &str) -> Result<()> {
    if !r.valid {
        return Err(Error::new(
            Status::ErrTraceMismatch,
            format!(
                "run {label} is invalid: {}",
                r.error.as_deref().unwrap_or("the report says so")
            ),
        ));
    }
    if r.n_rays != rec.n_rays {
        return Err(Error::new(
            Status::ErrState,
            format!(
                "run {label} asked {} queries, the record run {}: the testing procedure is not the same every run",
                r.n_rays, rec.n_rays
            ),
        ));
    }
    if !(r.t_r > 0.0) {
        return Err(Error::new(
            Status::ErrState,
            format!("run {label} reports no time (t_r {})", r.t_r),
        ));
    }
    Ok(())
}

/// One run, told to `progress`.
fn one(
    runner: &mut dyn Runner,
    accel: &str,
    rounds: usize,
    progress: &mut dyn Progress,
    spec: &RunSpec,
    round: usize,
) -> Result<RunReport> {
    let label = spec.label();
    progress.begin(&if spec.kind == RunKind::Record {
        label.clone()
    } else {
        format!("{label} (round {}/{rounds})", round + 1)
    });
    let r = runner.run(accel, spec);
    progress.end();
    r.map_err(|e| e.context(&format!("run {label}")))
}

/// Profile `accel` through `runner`.
pub fn profile(
    runner: &mut dyn Runner,
    accel: &str,
    cfg: &Config,
    progress: &mut dyn Progress,
) -> Result<Profile> {
    if cfg.k < 2 || cfg.check_k < 2 {
        return Err(Error::invalid(format!(
            "K and K2 must be at least 2 (K {}, K2 {})",
            cfg.k, cfg.check_k
        )));
    }
    if cfg.rounds == 0 {
        return Err(Error::invalid("at least one round is needed"));
    }
    let rounds_n = cfg.rounds;
    let mut go = |spec: &RunSpec, round: usize, progress: &mut dyn Progress| {
        one(runner, accel, rounds_n, progress, spec, round)
    };
    let rec = go(&RunSpec::record(), 0, progress)?;
    if rec.n_rays == 0 {
        return Err(Error::new(
            Status::ErrState,
            "the record run asked no query: is the program using librsa?",
        ));
    }
    if !rec.valid {
        return Err(Error::new(
            Status::ErrIo,
            format!(
                "the record run is invalid: {}",
                rec.error.as_deref().unwrap_or("")
            ),
        ));
    }
    if rec.n_hits == 0 {
        return Err(Error::new(
            Status::ErrState,
            "no query hit anything: C_succ cannot be measured (r_SI = 0)",
        ));
    }
    let n = rec.n_rays as f64;
    let tests_known = rec.tests_repeatable != Some(false);
    let counts = Counts {
        n_rays: n,
        r_si: rec.n_hits as f64 / n,
        it_succ: if tests_known {
            rec.n_it_succ as f64 / n
        } else {
            f64::NAN
        },
        it_fail: if tests_known {
            rec.n_it_fail as f64 / n
        } else {
            f64::NAN
        },
        n_ts: rec.n_ts.is_finite().then_some(rec.n_ts),
        tests_known,
    };
    let mut unknown = Vec::new();
    if !tests_known {
        unknown.push(UNKNOWN_TESTS.to_string());
    }
    if counts.n_ts.is_none() {
        unknown.push(UNKNOWN_STEPS.to_string());
    }

    // The six timed runs: the four of the fit and the two of the check.
    let six = [
        RunSpec::t_r(1),
        RunSpec::t_r(cfg.k),
        RunSpec::t_r(cfg.check_k),
        RunSpec::t_rmin(1),
        RunSpec::t_rmin(cfg.k),
        RunSpec::t_rmin(cfg.check_k),
    ];
    // A round: T_R, T_R(K), T_R(K2), and triples of T_R_MIN, T_R_MIN(K),
    // T_R_MIN(K2) (`replays` of them, or as many as fit in
    // `replay_seconds`, at most `replays`), as four blocks, the first block
    // turning with the round. The check runs are in every round, so that
    // they see the same conditions as the runs they are predicted from.
    let m_max = cfg.replays.max(1);
    let mut rounds: Vec<[RunReport; 6]> = Vec::with_capacity(cfg.rounds);
    let mut runs = Vec::new();
    for round in 0..cfg.rounds {
        let mut got: [Vec<RunReport>; 6] = Default::default();
        for b in 0..4 {
            let block = (round + b) % 4;
            if !tests_known && (block == 1 || block == 2) {
                // T_R(K) and T_R(K2) would repeat nothing.
                let announced = if cfg.repeat_seconds > 0.0 {
                    cfg.repeats_min.clamp(1, cfg.repeats.max(1))
                } else {
                    1
                };
                progress.fewer(announced as u64);
                continue;
            }
            let started = std::time::Instant::now();
            let mut triples = 0;
            loop {
                let todo: &[usize] = match block {
                    0 => &[0],
                    1 => &[1],
                    2 => &[2],
                    _ => &[3, 4, 5],
                };
                for &i in todo {
                    let r = go(&six[i], round, progress)?;
                    check_run(&rec, &r, &six[i].label())?;
                    runs.push(RunRecord {
                        label: six[i].label(),
                        round,
                        t_r: r.t_r,
                        t_b: r.t_b,
                        t_inside: r.t_inside,
                    });
                    got[i].push(r);
                }
                triples += 1;
                let elapsed = started.elapsed().as_secs_f64();
                let more = if block == 3 {
                    triples < m_max
                        && (triples < cfg.replays_min
                            || cfg.replay_seconds <= 0.0
                            || elapsed < cfg.replay_seconds)
                } else {
                    triples < cfg.repeats.max(1)
                        && cfg.repeat_seconds > 0.0
                        && (triples < cfg.repeats_min || elapsed < cfg.repeat_seconds)
                };
                if !more {
                    break;
                }
                let announced = if block == 3 {
                    cfg.replay_seconds <= 0.0 || triples < cfg.replays_min.max(1)
                } else {
                    cfg.repeat_seconds > 0.0 && triples < cfg.repeats_min.min(cfg.repeats)
                };
                if !announced {
                    progress.more(todo.len() as u64);
                }
            }
        }
        // Within a round, the fastest of the repeated runs of a kind: what
        // other processes do to a run only ever adds time. Across rounds,
        // medians.
        rounds.push(got.map(fastest_report));
    }
    let times_of = |r: &[RunReport; 6]| Times {
        t_r: r[0].t_r,
        t_r_k: r[1].t_r,
        t_rmin: r[3].t_r,
        t_rmin_k: r[4].t_r,
    };
    let per_round: Vec<Times> = rounds.iter().map(times_of).collect();
    let med = |f: fn(&Times) -> f64| median(&per_round.iter().map(f).collect::<Vec<_>>());
    let times = Times {
        t_r: med(|t| t.t_r),
        t_r_k: med(|t| t.t_r_k),
        t_rmin: med(|t| t.t_rmin),
        t_rmin_k: med(|t| t.t_rmin_k),
    };
    let corr = &cfg.corrections;
    let solution = equations::solve(&counts, &times, cfg.k, corr);
    let sols: Vec<Solution> = per_round
        .iter()
        .map(|t| equations::solve(&counts, t, cfg.k, corr))
        .collect();
    let inside_app: Vec<f64> = rounds.iter().map(|r| r[0].t_r - r[0].t_inside).collect();
    let t_app_inside = median(&inside_app);
    let t_inside = median(&rounds.iter().map(|r| r[0].t_inside).collect::<Vec<_>>());
    let replay_cost_per_query = median(
        &rounds
            .iter()
            .map(|r| (r[3].t_inside - n * counts.r_si * corr.rep * solution.c_succ) / n)
            .collect::<Vec<_>>(),
    );
    let sp = |f: fn(&Solution) -> f64| spread(&sols.iter().map(f).collect::<Vec<_>>());
    let tp = |f: fn(&Times) -> f64| spread(&per_round.iter().map(f).collect::<Vec<_>>());
    let spread = Spread {
        c_succ: sp(|s| s.c_succ),
        c_fail: sp(|s| s.c_fail),
        c_ts: sp(|s| s.c_ts),
        t_app: sp(|s| s.t_app),
        t_app_inside: equations::spread(&inside_app),
        t_rsa_min: sp(|s| s.t_rsa_min),
        theta_a: sp(|s| s.theta_a),
        theta_it: sp(|s| s.theta_it),
        theta_ts: sp(|s| s.theta_ts),
        theta_rsa: sp(|s| s.theta_rsa),
        t_r: tp(|t| t.t_r),
        t_r_k: tp(|t| t.t_r_k),
        t_rmin: tp(|t| t.t_rmin),
        t_rmin_k: tp(|t| t.t_rmin_k),
    };

    let check_r = median(&rounds.iter().map(|r| r[2].t_r).collect::<Vec<_>>());
    let check_m = median(&rounds.iter().map(|r| r[5].t_r).collect::<Vec<_>>());
    let round_errors: Vec<f64> = rounds
        .iter()
        .zip(&sols)
        .map(|(r, s)| {
            let p = equations::predict(&counts, s, cfg.check_k, corr);
            equations::predict_error(p, (r[2].t_r, r[5].t_r))
        })
        .collect();
    let predicted = equations::predict(&counts, &solution, cfg.check_k, corr);
    let check = Check {
        k: cfg.check_k,
        t_r_measured: check_r,
        t_rmin_measured: check_m,
        t_r_predicted: predicted.0,
        t_rmin_predicted: predicted.1,
        predict_error: equations::predict_error(predicted, (check_r, check_m)),
        predict_error_spread: equations::spread(&round_errors),
    };
    let mut warnings = equations::warnings(&solution, &counts, &times);
    for (i, s) in sols.iter().enumerate() {
        if s.c_succ < 0.0 || s.t_app < 0.0 || s.t_rsa_min < 0.0 {
            warnings.push(format!(
                "round {}: a negative solution (C_succ {:.3e}, T_app {:.3e})",
                i + 1,
                s.c_succ,
                s.t_app
            ));
        }
    }
    let t_b = median(&rounds.iter().map(|r| r[0].t_b).collect::<Vec<_>>());
    Ok(Profile {
        accel: rec.accel.clone(),
        config: cfg.clone(),
        record: rec,
        counts,
        times,
        t_b,
        solution,
        t_app_inside,
        t_inside,
        replay_cost_per_query,
        spread,
        check,
        warnings,
        unknown,
        runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A runner that makes up the times of the model exactly (the example
    /// of `equations`), plus a fixed noise per round.
    struct Model {
        round_noise: Vec<f64>,
        calls: usize,
    }

    impl Runner for Model {
        fn run(&mut self, _: &str, spec: &RunSpec) -> Result<RunReport> {
            let (n, k) = (1000.0, spec.k as f64);
            let t_app = 1e-3;
            let t = match spec.kind {
                RunKind::Record => 5e-3,
                RunKind::Normal => n * (k * (2.0 * 100e-9 + 8.0 * 50e-9) + 20.0 * 10e-9) + t_app,
                RunKind::Replay => k * n * 0.5 * 100e-9 + t_app,
            };
            let noise =
                self.round_noise[(self.calls.saturating_sub(1) / 4) % self.round_noise.len()];
            self.calls += 1;
            Ok(RunReport {
                accel: "model".into(),
                n_rays: 1000,
                n_hits: 500,
                n_it_succ: 2000,
                n_it_fail: 8000,
                n_ts: 20.0,
                t_r: t * (1.0 + noise),
                t_inside: (t - t_app) * (1.0 + noise),
                valid: true,
                ..Default::default()
            })
        }
    }

    #[test]
    fn the_driver_solves_the_model_and_predicts_exactly() {
        let mut m = Model {
            round_noise: vec![0.0],
            calls: 0,
        };
        let mut labels = Vec::new();
        let cfg = Config {
            rounds: 3,
            ..Config::default()
        };
        let p = profile(&mut m, "", &cfg, &mut |s: &str| labels.push(s.to_string())).unwrap();
        assert_eq!(labels.len(), cfg.runs());
        assert_eq!(labels[0], "record");
        assert_eq!(labels[1], "T_R (round 1/3)");
        assert_eq!(labels[4], "T_R_MIN (round 1/3)");
        assert_eq!(labels[6], "T_R_MIN(3) (round 1/3)");
        assert_eq!(
            labels[7], "T_R(2) (round 2/3)",
            "round 2 starts with the second block"
        );
        assert!((p.solution.c_succ - 100e-9).abs() < 1e-15);
        assert!((p.solution.c_ts - 10e-9).abs() < 1e-15);
        assert!(p.check.predict_error < 1e-9, "{:?}", p.check);
        assert!((p.t_app_inside - 1e-3).abs() < 1e-12);
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        assert!(p.replay_cost_per_query.abs() < 1e-15);
    }

    #[test]
    fn an_rsa_whose_tests_are_its_own_skips_the_k_runs_of_t_r() {
        // The model's times, the RSA's tests not repeatable (Embree in
        // passthrough): T_R(K) and T_R(K2) are not run, eqs. 9 and 10
        // solve, the split is unknown and Theta_IT + Theta_TS is
        // (T_R - T_app) / T_RSA_MIN = (1.8 - 1.0) / 0.05 = 16.
        struct Own(Model);
        impl Runner for Own {
            fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
                assert!(
                    spec.kind != RunKind::Normal || spec.k == 1,
                    "{} was run",
                    spec.label()
                );
                let mut r = self.0.run(accel, spec)?;
                r.tests_repeatable = Some(false);
                r.n_it_succ = 0;
                r.n_it_fail = 0;
                r.n_ts = f64::NAN;
                Ok(r)
            }
        }
        let mut m = Own(Model {
            round_noise: vec![0.0],
            calls: 0,
        });
        let cfg = Config {
            rounds: 2,
            ..Config::default()
        };
        let mut labels = Vec::new();
        let p = profile(&mut m, "", &cfg, &mut |s: &str| labels.push(s.to_string())).unwrap();
        assert_eq!(labels.len(), 1 + 2 * 4, "{labels:?}");
        assert!(
            (p.solution.c_succ - 100e-9).abs() < 1e-15,
            "{:?}",
            p.solution
        );
        assert!((p.solution.t_app - 1e-3).abs() < 1e-12);
        assert!((p.theta_rsa() - 16.0).abs() < 1e-9, "{}", p.theta_rsa());
        assert!(p.solution.theta_it.is_nan() && p.solution.theta_ts.is_nan());
        assert!(p.solution.c_fail.is_nan() && p.solution.c_ts.is_nan());
        assert!(p.times.t_r_k.is_nan());
        assert_eq!(p.unknown.len(), 2, "{:?}", p.unknown);
        assert!(p.check.predict_error < 1e-9, "{:?}", p.check);
        assert!(p.warnings.is_empty(), "{:?}", p.warnings);
        let text = super::super::text::profile_text(&p, "model");
        assert!(text.contains("Theta_IT     unknown"), "{text}");
        assert!(text.contains("Theta_IT+TS  16.0000"), "{text}");
        assert!(text.contains("T_R(2)       not run"), "{text}");
    }

    #[test]
    fn a_diverged_replay_stops_the_profile() {
        struct Bad;
        impl Runner for Bad {
            fn run(&mut self, _: &str, spec: &RunSpec) -> Result<RunReport> {
                Ok(RunReport {
                    n_rays: 10,
                    n_hits: 5,
                    t_r: 1.0,
                    valid: spec.kind != RunKind::Replay,
                    error: Some("replay of 'x' diverged at query 3".into()),
                    ..Default::default()
                })
            }
        }
        let e = profile(&mut Bad, "", &Config::default(), &mut |_: &str| {}).unwrap_err();
        assert!(e.message.contains("diverged at query 3"), "{}", e.message);
    }
}
