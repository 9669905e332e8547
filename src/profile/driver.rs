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
//!    small differences matter most). Every timed run must be valid (a
//!    replay that diverged is not) and ask as many queries as the record
//!    run.
//! 3. The time of a kind is the mean of the fastest fifth of all its
//!    runs. What other processes do to a run only ever adds time, and on
//!    a shared machine the slow spells last seconds, longer than a round,
//!    so that a median of rounds still carries them. The differences
//!    between kinds (`T_R(K) - T_R` and `T_R_MIN(K) - T_R_MIN` of eqs. 9
//!    and 11, and `T_R - T_R_MIN`) can instead be taken from the in-library
//!    clock ([`Differences::Library`]): under the model the application's
//!    time is the same in both runs, so the difference is time inside the
//!    library, and measured there it carries less of the application's
//!    noise. These times solve eqs. 9-12; each
//!    round's own fastest runs solve them too, for the spread (min-max
//!    over rounds) of every figure, and a bootstrap over all the runs
//!    gives a 90 % interval of `Theta_IT + Theta_TS` and `T_RSA_MIN`, the
//!    figures whose noise matters: `T_RSA_MIN` is a difference of two
//!    runs a few per cent apart on many scenes.
//!    [`with_shared_replays`] solves a profile again with the replays of
//!    another RSA that recorded the same answers (the ideal RSA is one).
//! 4. The fastest check runs are compared with what the solved
//!    costs predict: `predict_error` is the larger relative error, the
//!    check runs' differences taken like the solution's (the in-library
//!    clock's by default; the whole runs' for the solution by run times,
//!    `predict_error_by_run`, beside). The
//!    check runs are interleaved with the others rather than run after
//!    them, so that a change of the machine's load during the profile
//!    does not show as an error of the model.
//!
//! Besides: `T_app` from the in-library clock (`T_R - t_inside` of the
//! fastest `T_R` runs), and the replay machinery's own cost per query (the
//! replay runs' `t_inside` less the bare successful tests,
//! `N_rays * r_SI * C_succ`, per query).

use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{Error, Result, Status};
use crate::report::{Known, Partial, Tests};
use crate::run::spec::MAX_K;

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

/// Where the differences between run kinds are measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Differences {
    /// The in-library clock (`t_inside` of the runs): the application's
    /// own time and noise stay out of the difference. Every difference
    /// between run kinds is taken so: those of eqs. 9 and 11, and
    /// `T_R - T_R_MIN` (`T_R_MIN` is `T_R` less it), so that only `T_R`
    /// itself, and through it `T_app` and `Theta_A`, comes from a whole
    /// run's time. Under the model the application does the same work in
    /// every run, so the differences are the same; what they leave out
    /// is noise, and any effect of the RSA on the application's own time
    /// (its caches), which the solution by run times keeps. Falls back to
    /// [`Differences::Run`] for run kinds whose reports have no clock.
    #[default]
    Library,
    /// The run times themselves, as in the paper.
    Run,
}

/// Which `T_app` the profile solves with (docs/corrected-eq10.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Eq10 {
    /// Eq. 10 less the ideal RSA's machinery: the ideal runs' time inside
    /// the library beyond their tests (the lookup of the recorded answer,
    /// the checks, the counters), which the paper's ideal RSA, answering
    /// in a negligible constant time, does not have. `T_app` is then the
    /// application's time as the in-library clock says, and `Theta_A`
    /// and `Theta_IT + Theta_TS` stop carrying the replay's cost. Falls
    /// back to [`Eq10::Plain`] for runs whose reports have no clock.
    #[default]
    Corrected,
    /// Eq. 10 as the paper writes it.
    Plain,
}

/// The default K of the ideal RSA's runs ([`Config::k_min`]): seven
/// repetitions of each successful test, seven times the difference that
/// K = 2 gives, for a few milliseconds more per replay.
pub const DEFAULT_K_MIN: u32 = 8;

/// How to profile.
#[derive(Debug, Clone, Serialize)]
pub struct Config {
    /// Rounds of the four timed runs.
    pub rounds: usize,
    /// K of the `T_R(K)` runs (the paper's is 2).
    pub k: u32,
    /// K of the `T_R_MIN(K)` runs, the ideal RSA's (eq. 9). The paper
    /// takes the same K for both; the equations do not need it. Their
    /// difference from `T_R_MIN`, `N_rays r_SI C_succ (K - 1)`, is the
    /// smallest of the method: with K = 2 a few hundredths of a run on
    /// scenes where few queries hit (tetra6: 0.8 ms of a 31 ms replay),
    /// so that two invocations of `rayshoot table` gave `T_RSA_MIN`s 7 %
    /// apart there. The replays are the cheap runs; a larger K makes the
    /// difference K - 1 times that of one test, while the noise of a run
    /// stays what it was.
    pub k_min: u32,
    /// K' of the check runs.
    pub check_k: u32,
    pub corrections: Corrections,
    /// Triples of replay runs (`T_R_MIN`, `T_R_MIN(K)`, `T_R_MIN(K2)`)
    /// per round: the ideal RSA's share of `T_R_MIN` is small, so its
    /// difference needs more runs than `T_R`'s (and they are the cheap
    /// ones).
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
    pub differences: Differences,
    pub eq10: Eq10,
    /// When positive: after the rounds, more runs until half the 90 %
    /// interval of `Theta_IT + Theta_TS` is at most this share of it...
    pub precision: f64,
    /// ... or this many seconds are spent on them.
    pub precision_seconds: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            rounds: 5,
            k: 2,
            k_min: DEFAULT_K_MIN,
            check_k: 3,
            corrections: Corrections::default(),
            replays: 1,
            replay_seconds: 0.0,
            replays_min: 1,
            repeat_seconds: 0.0,
            repeats: 1,
            repeats_min: 1,
            differences: Differences::Library,
            eq10: Eq10::Corrected,
            precision: 0.0,
            precision_seconds: 0.0,
        }
    }
}

impl Config {
    /// How these runs estimate Theta, in words, for the record of every
    /// saved output: a Theta by in-library clock differences with a large
    /// K is not the paper's estimator, and a reader comparing two outputs
    /// needs to know which each is.
    pub fn estimator(&self) -> String {
        let diff = match self.differences {
            Differences::Library => "differences between run kinds (T_R(K) - T_R, T_R_MIN(K) - T_R_MIN, T_R - T_R_MIN) by the in-library clock (t_inside), not the run times",
            Differences::Run => "differences between run kinds by the run times, as in the paper",
        };
        let corr = if self.corrections.is_plain() {
            String::new()
        } else {
            format!(
                "; corrected measuring (section 6.2.2): r_corr_rep {}, r_corr_hit {}, r_corr_fail {}",
                self.corrections.rep, self.corrections.hit, self.corrections.fail
            )
        };
        let eq10 = match self.eq10 {
            Eq10::Corrected => "T_app by eq. 10 less the ideal RSA's machinery (its runs' time inside the library beyond its tests), which Theta_A and Theta_IT + Theta_TS use; the plain eq. 10 beside",
            Eq10::Plain => "T_app by the plain eq. 10 (the ideal RSA's machinery counted as the application's)",
        };
        format!(
            "{diff}; {eq10}; T_R(K) with K = {}, the ideal RSA's T_R_MIN(K) with K_min = {}, the check runs with K2 = {}; each run kind's time the mean of the fastest fifth of its runs over {} rounds; Theta_IT + Theta_TS with a 90 % bootstrap interval over all the runs{corr}",
            self.k, self.k_min, self.check_k, self.rounds
        )
    }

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
    /// 0-5: `T_R`, `T_R(K)`, `T_R(K2)`, `T_R_MIN`, `T_R_MIN(K)`,
    /// `T_R_MIN(K2)`.
    pub kind: usize,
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
    /// 90 % bootstrap interval of `Theta_IT + Theta_TS` (see [`bootstrap`]).
    pub theta_rsa_ci: Range,
    /// 90 % bootstrap interval of `T_RSA_MIN`.
    pub t_rsa_min_ci: Range,
    /// The RSAs whose replay runs this profile's ideal RSA shares
    /// ([`with_shared_replays`]).
    pub replays_shared_with: Vec<String>,
    pub runs: Vec<RunRecord>,
}

impl Profile {
    /// `Theta_IT + Theta_TS`: how many times slower than the ideal RSA.
    pub fn theta_rsa(&self) -> f64 {
        self.solution.theta_rsa
    }
}

/// `t_r` and `t_inside` of the runs of one kind, each the mean of its
/// fastest fifth (at least one run; NaN for a kind not run): the time
/// the machine did not add to, with less of the luck of a single fastest
/// run.
#[derive(Debug, Clone, Copy)]
struct Fastest {
    t_r: f64,
    t_inside: f64,
}

impl Fastest {
    fn of<'a>(runs: impl IntoIterator<Item = &'a RunRecord>) -> Fastest {
        let runs: Vec<&RunRecord> = runs.into_iter().collect();
        Fastest {
            t_r: fastest_fifth(runs.iter().map(|r| r.t_r)),
            t_inside: fastest_fifth(runs.iter().map(|r| r.t_inside)),
        }
    }
}

/// The mean of the smallest fifth of `xs` (at least one; NaNs left
/// out; NaN when nothing is left).
fn fastest_fifth(xs: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = xs.filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = (v.len() as f64 / 5.0).round().max(1.0) as usize;
    v[..n].iter().sum::<f64>() / n as f64
}

/// The four times of the fit from the fastest runs of the six kinds
/// (`T_R`, `T_R(K)`, `T_R(K2)`, `T_R_MIN`, `T_R_MIN(K)`, `T_R_MIN(K2)`):
/// `T_R(K)` and `T_R_MIN(K)` as their own run times, or (with the
/// in-library clock) as `T_R` and `T_R_MIN` plus the extra time inside
/// the library that K cost.
fn pooled_times(f: &[Fastest; 6], diff: Differences, eq10: Eq10) -> Times {
    Times {
        t_r: f[0].t_r,
        t_r_k: with_k(f, 0, 1, diff),
        t_rmin: base_time(f, 3, diff),
        t_rmin_k: with_k(f, 3, 4, diff),
        t_inside_rmin: if eq10 == Eq10::Corrected && f[3].t_inside > 0.0 {
            f[3].t_inside
        } else {
            f64::NAN
        },
    }
}

/// Whether the in-library clock of run kinds `a` and `b` can give their
/// difference.
fn clocked(f: &[Fastest; 6], a: usize, b: usize, diff: Differences) -> bool {
    diff == Differences::Library && f[a].t_inside > 0.0 && f[b].t_inside > 0.0
}

/// The time of a base kind (`T_R`, 0, or `T_R_MIN`, 3) as the differences
/// are taken. `T_R` is its runs' own time. `T_R_MIN` is too with
/// [`Differences::Run`]; with [`Differences::Library`] it is `T_R` less
/// the difference of their in-library clocks: `T_R - T_R_MIN`, which
/// gives `Theta_IT + Theta_TS` with `T_RSA_MIN`, is then measured inside
/// the library like the differences of eqs. 9 and 11.
fn base_time(f: &[Fastest; 6], base: usize, diff: Differences) -> f64 {
    if base == 3 && clocked(f, 0, 3, diff) {
        f[0].t_r - (f[0].t_inside - f[3].t_inside)
    } else {
        f[base].t_r
    }
}

/// The time of run kind `k` (a K-times run) as the differences are taken:
/// its own time ([`Differences::Run`]), or that of its base kind plus the
/// difference of their in-library clocks ([`Differences::Library`]).
fn with_k(f: &[Fastest; 6], base: usize, k: usize, diff: Differences) -> f64 {
    if clocked(f, base, k, diff) {
        base_time(f, base, diff) + (f[k].t_inside - f[base].t_inside)
    } else {
        f[k].t_r
    }
}

/// The check runs' `T_R(K2)` and `T_R_MIN(K2)`, measured the way the
/// differences of the solution were: a solution from the in-library clock
/// is checked against the check runs' in-library differences, like with
/// like. Against the whole runs' times it would be checked against the
/// application's noise, which the solution left out; the paper's check,
/// the whole runs against the solution by run times, is reported beside.
fn check_times(f: &[Fastest; 6], diff: Differences) -> (f64, f64) {
    (with_k(f, 0, 2, diff), with_k(f, 3, 5, diff))
}

/// Why the parts of an RSA whose tests are its own are unknown.
pub const UNKNOWN_TESTS: &str = "the RSA's intersection tests are its own (Embree through the shim's passthrough): they are neither counted (N_IT) nor repeated by K, so T_R(K) is not run and C_fail, C_TS, Theta_IT and Theta_TS apart cannot be solved; only their sum Theta_IT + Theta_TS = (T_R - T_app) / T_RSA_MIN can";
/// Why the tests of an RSA that counts only some of them are unknown.
pub const PARTIAL_TESTS: &str = "only some of the RSA's intersection tests are the library's (Embree's user geometries; its own triangle tests are neither counted nor repeated by K): r_ITM would count part of them, so T_R(K) is not run and C_fail, C_TS, Theta_IT and Theta_TS apart cannot be solved; only their sum Theta_IT + Theta_TS = (T_R - T_app) / T_RSA_MIN can";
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

/// Profile `accel` through `runner`: the record run, the rounds, the
/// runs for precision, solved.
pub fn profile(
    runner: &mut dyn Runner,
    accel: &str,
    cfg: &Config,
    progress: &mut dyn Progress,
) -> Result<Profile> {
    let mut s = Session::start(runner, accel, cfg, progress)?;
    for round in 0..cfg.rounds {
        s.round(runner, cfg, round, progress)?;
    }
    s.refine(runner, cfg, progress)?;
    Ok(s.finish(cfg))
}

/// A profile under way, run by run, so that the profiles of several
/// programs (the scenes of `rayshoot table`) can take their rounds in
/// turn: a slow spell of the machine, which lasts tens of seconds, then
/// falls on one round of each rather than on every round of one.
pub struct Session {
    accel: String,
    record: RunReport,
    counts: Counts,
    unknown: Vec<String>,
    six: [RunSpec; 6],
    runs: Vec<RunRecord>,
}

impl Session {
    /// Check `cfg` and make the record run.
    pub fn start(
        runner: &mut dyn Runner,
        accel: &str,
        cfg: &Config,
        progress: &mut dyn Progress,
    ) -> Result<Session> {
        let ks = [cfg.k, cfg.k_min, cfg.check_k];
        if ks.iter().any(|k| !(2..=MAX_K).contains(k)) {
            return Err(Error::invalid(format!(
                "K, the replays' K and K2 must be from 2 to {MAX_K} (K {}, replays' K {}, K2 {})",
                cfg.k, cfg.k_min, cfg.check_k
            )));
        }
        if cfg.rounds == 0 {
            return Err(Error::invalid("at least one round is needed"));
        }
        let rec = one(runner, accel, cfg.rounds, progress, &RunSpec::record(), 0)?;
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
        let tests_known = rec.tests_repeatable != Some(false) && rec.known.tests == Tests::All;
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
            unknown.push(if rec.known.tests == Tests::Partial {
                PARTIAL_TESTS.to_string()
            } else {
                UNKNOWN_TESTS.to_string()
            });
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
            RunSpec::t_rmin(cfg.k_min),
            RunSpec::t_rmin(cfg.check_k),
        ];
        Ok(Session {
            accel: accel.to_string(),
            record: rec,
            counts,
            unknown,
            six,
            runs: Vec::new(),
        })
    }

    /// One round: T_R, T_R(K), T_R(K2), and triples of T_R_MIN, T_R_MIN(K),
    /// T_R_MIN(K2) (`replays` of them, or as many as fit in
    /// `replay_seconds`, at most `replays`), as four blocks, the first block
    /// turning with the round. The check runs are in every round, so that
    /// they see the same conditions as the runs they are predicted from.
    pub fn round(
        &mut self,
        runner: &mut dyn Runner,
        cfg: &Config,
        round: usize,
        progress: &mut dyn Progress,
    ) -> Result<()> {
        let m_max = cfg.replays.max(1);
        for b in 0..4 {
            let block = (round + b) % 4;
            if !self.counts.tests_known && (block == 1 || block == 2) {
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
                    let r = self.timed(runner, cfg, i, round, progress)?;
                    self.runs.push(r);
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
        Ok(())
    }

    /// More runs while Theta_IT + Theta_TS is known less well than
    /// `precision` (half its 90 % interval, relative), for at most
    /// `precision_seconds`: replay triples when T_RSA_MIN, its
    /// denominator, is the less certain part, else triples of T_R runs.
    /// The scenes whose T_RSA_MIN is smallest have the cheapest replays.
    pub fn refine(
        &mut self,
        runner: &mut dyn Runner,
        cfg: &Config,
        progress: &mut dyn Progress,
    ) -> Result<()> {
        if cfg.precision > 0.0 {
            let started = std::time::Instant::now();
            let mut extra = 0;
            while started.elapsed().as_secs_f64() < cfg.precision_seconds {
                let b = bootstrap(&self.runs, &self.counts, cfg);
                let rel = |(lo, hi): Range| {
                    let mid = 0.5 * (lo + hi);
                    if mid > 0.0 {
                        (hi - lo) / 2.0 / mid
                    } else {
                        f64::INFINITY
                    }
                };
                if rel(b.theta_rsa) <= cfg.precision {
                    break;
                }
                let kinds: &[usize] = if rel(b.t_rsa_min) >= rel(b.shooting) {
                    &[3, 4, 5]
                } else if self.counts.tests_known {
                    &[0, 1, 2]
                } else {
                    &[0]
                };
                progress.more(kinds.len() as u64);
                let round = extra % cfg.rounds;
                for &i in kinds {
                    let r = self.timed(runner, cfg, i, round, progress)?;
                    self.runs.push(r);
                }
                extra += 1;
            }
        }
        Ok(())
    }

    /// Timed run `kind` (0-5, of [`RunRecord::kind`]), checked against
    /// the record run, as a record.
    fn timed(
        &self,
        runner: &mut dyn Runner,
        cfg: &Config,
        kind: usize,
        round: usize,
        progress: &mut dyn Progress,
    ) -> Result<RunRecord> {
        let spec = &self.six[kind];
        let r = one(runner, &self.accel, cfg.rounds, progress, spec, round)?;
        check_run(&self.record, &r, &spec.label())?;
        Ok(RunRecord {
            label: spec.label(),
            kind,
            round,
            t_r: r.t_r,
            t_b: r.t_b,
            t_inside: r.t_inside,
        })
    }

    /// The runs solved.
    pub fn finish(self, cfg: &Config) -> Profile {
        analyse(self.record, self.counts, self.unknown, self.runs, cfg)
    }
}

/// What the runs of a profile give: the times, the solution, its spread
/// and the check. Separate from running them so that a profile can be
/// solved again with more runs of the ideal RSA (the replays of another
/// RSA whose record gave the same answers: the ideal RSA is the same).
pub fn analyse(
    rec: RunReport,
    counts: Counts,
    unknown: Vec<String>,
    runs: Vec<RunRecord>,
    cfg: &Config,
) -> Profile {
    let n = counts.n_rays;
    let n_rounds = runs.iter().map(|r| r.round + 1).max().unwrap_or(0);
    // The fastest of each kind, over all rounds and over each round.
    let pooled: [Fastest; 6] =
        std::array::from_fn(|i| Fastest::of(runs.iter().filter(|r| r.kind == i)));
    let per_kind: Vec<[Fastest; 6]> = (0..n_rounds)
        .map(|round| {
            std::array::from_fn(|i| {
                Fastest::of(runs.iter().filter(|r| r.kind == i && r.round == round))
            })
        })
        .collect();
    let times = pooled_times(&pooled, cfg.differences, cfg.eq10);
    let intervals = bootstrap(&runs, &counts, cfg);
    let (theta_rsa_ci, t_rsa_min_ci) = (intervals.theta_rsa, intervals.t_rsa_min);
    let per_round: Vec<Times> = per_kind
        .iter()
        .map(|f| pooled_times(f, cfg.differences, cfg.eq10))
        .collect();
    let corr = &cfg.corrections;
    let solution = equations::solve(&counts, &times, cfg.k, cfg.k_min, corr);
    let times_by_run = pooled_times(&pooled, Differences::Run, cfg.eq10);
    let solution_by_run = equations::solve(&counts, &times_by_run, cfg.k, cfg.k_min, corr);
    let sols: Vec<Solution> = per_round
        .iter()
        .map(|t| equations::solve(&counts, t, cfg.k, cfg.k_min, corr))
        .collect();
    let inside_app: Vec<f64> = per_kind.iter().map(|f| f[0].t_r - f[0].t_inside).collect();
    let t_app_inside = pooled[0].t_r - pooled[0].t_inside;
    let t_inside = pooled[0].t_inside;
    let replay_cost_per_query =
        (pooled[3].t_inside - n * counts.r_si * corr.rep * solution.c_succ) / n;
    let sp = |f: fn(&Solution) -> f64| spread(&sols.iter().map(f).collect::<Vec<_>>());
    let tp = |f: fn(&Times) -> f64| spread(&per_round.iter().map(f).collect::<Vec<_>>());
    // Each spread holds the rounds' own figures and the headline, which
    // the fastest runs of all rounds give: a ratio of two pooled times
    // (Theta_A) can fall outside every round's ratio, and a spread that
    // did not hold it would contradict the figure it is printed beside.
    let s0 = &solution;
    let spread = Spread {
        c_succ: hull(sp(|s| s.c_succ), s0.c_succ),
        c_fail: hull(sp(|s| s.c_fail), s0.c_fail),
        c_ts: hull(sp(|s| s.c_ts), s0.c_ts),
        t_app: hull(sp(|s| s.t_app), s0.t_app),
        t_app_inside: hull(equations::spread(&inside_app), t_app_inside),
        t_rsa_min: hull(sp(|s| s.t_rsa_min), s0.t_rsa_min),
        theta_a: hull(sp(|s| s.theta_a), s0.theta_a),
        theta_it: hull(sp(|s| s.theta_it), s0.theta_it),
        theta_ts: hull(sp(|s| s.theta_ts), s0.theta_ts),
        theta_rsa: hull(sp(|s| s.theta_rsa), s0.theta_rsa),
        t_r: hull(tp(|t| t.t_r), times.t_r),
        t_r_k: hull(tp(|t| t.t_r_k), times.t_r_k),
        t_rmin: hull(tp(|t| t.t_rmin), times.t_rmin),
        t_rmin_k: hull(tp(|t| t.t_rmin_k), times.t_rmin_k),
    };
    let theta_rsa_ci = hull(theta_rsa_ci, s0.theta_rsa);
    let t_rsa_min_ci = hull(t_rsa_min_ci, s0.t_rsa_min);

    let (check_r, check_m) = check_times(&pooled, cfg.differences);
    let round_errors: Vec<f64> = per_kind
        .iter()
        .zip(&sols)
        .map(|(f, s)| {
            let p = equations::predict(&counts, s, cfg.check_k, corr);
            equations::predict_error(p, check_times(f, cfg.differences))
        })
        .collect();
    let predicted = equations::predict(&counts, &solution, cfg.check_k, corr);
    let predicted_by_run = equations::predict(&counts, &solution_by_run, cfg.check_k, corr);
    let check = Check {
        k: cfg.check_k,
        t_r_measured: check_r,
        t_rmin_measured: check_m,
        t_r_predicted: predicted.0,
        t_rmin_predicted: predicted.1,
        predict_error: equations::predict_error(predicted, (check_r, check_m)),
        predict_error_spread: hull(
            equations::spread(&round_errors),
            equations::predict_error(predicted, (check_r, check_m)),
        ),
        predict_error_by_run: equations::predict_error(
            predicted_by_run,
            check_times(&pooled, Differences::Run),
        ),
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
    let t_b = median(
        &runs
            .iter()
            .filter(|r| r.kind == 0)
            .map(|r| r.t_b)
            .collect::<Vec<_>>(),
    );
    Profile {
        accel: rec.accel.clone(),
        config: cfg.clone(),
        partial: rec.known.partial(),
        record: rec,
        counts,
        times,
        t_b,
        solution,
        times_by_run,
        solution_by_run,
        t_app_inside,
        t_inside,
        replay_cost_per_query,
        spread,
        check,
        warnings,
        unknown,
        theta_rsa_ci,
        t_rsa_min_ci,
        replays_shared_with: Vec::new(),
        runs,
    }
}

/// `p` solved again with the replay runs of `others` too, those whose
/// record gave the same answers (`same(other)`): the ideal RSA of a
/// scene and a testing procedure does not depend on the RSA that
/// recorded the answers, so their replays are runs of one program, and
/// `T_RSA_MIN`, the smallest difference of the method, gets their runs
/// for free.
pub fn with_shared_replays(p: &Profile, others: &[(&str, &Profile)]) -> Profile {
    let mut runs = p.runs.clone();
    let mut with = Vec::new();
    for (name, o) in others {
        if o.config.k_min != p.config.k_min || o.config.check_k != p.config.check_k {
            continue;
        }
        with.push(name.to_string());
        runs.extend(o.runs.iter().filter(|r| r.kind >= 3).map(|r| RunRecord {
            label: format!("{} (replay of {name})", r.label),
            ..r.clone()
        }));
    }
    let mut q = analyse(
        p.record.clone(),
        p.counts,
        p.unknown.clone(),
        runs,
        &p.config,
    );
    q.replays_shared_with = with;
    q
}

/// The smallest range that holds `r` and `x` (a NaN `x`, a figure not
/// known, leaves `r` as it is; a NaN end of `r` takes `x`).
pub fn hull(r: Range, x: f64) -> Range {
    if x.is_nan() {
        return r;
    }
    let lo = if r.0.is_nan() { x } else { r.0.min(x) };
    let hi = if r.1.is_nan() { x } else { r.1.max(x) };
    (lo, hi)
}

/// Resamples of [`bootstrap`].
const RESAMPLES: usize = 400;

/// 90 % bootstrap intervals.
struct Intervals {
    /// `Theta_IT + Theta_TS`.
    theta_rsa: Range,
    /// Its denominator, `T_RSA_MIN`.
    t_rsa_min: Range,
    /// Its numerator, `T_R - T_app`.
    shooting: Range,
}

/// 90 % bootstrap intervals of `Theta_IT + Theta_TS` and of its two
/// parts: the runs of each kind drawn again with replacement, as many as
/// there were, and solved the same way. The spread over rounds says how
/// far one round's runs stray; this says how well all of them pin the
/// figures down: it is what a reader needs to know of a small
/// `T_RSA_MIN` (a difference of two run times a few per cent apart).
fn bootstrap(runs: &[RunRecord], counts: &Counts, cfg: &Config) -> Intervals {
    let by_kind: [Vec<&RunRecord>; 6] =
        std::array::from_fn(|i| runs.iter().filter(|r| r.kind == i).collect());
    // xorshift64*: a fixed seed, so that a profile's intervals are those
    // of its runs and nothing else.
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut draw = |n: usize| {
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 33) as usize % n
    };
    let mut theta = Vec::with_capacity(RESAMPLES);
    let mut t_rsa_min = Vec::with_capacity(RESAMPLES);
    let mut shooting = Vec::with_capacity(RESAMPLES);
    for _ in 0..RESAMPLES {
        let f: [Fastest; 6] = std::array::from_fn(|i| {
            let v = &by_kind[i];
            Fastest::of((0..v.len()).map(|_| v[draw(v.len())]))
        });
        let s = equations::solve(
            counts,
            &pooled_times(&f, cfg.differences, cfg.eq10),
            cfg.k,
            cfg.k_min,
            &cfg.corrections,
        );
        theta.push(s.theta_rsa);
        t_rsa_min.push(s.t_rsa_min);
        shooting.push(s.theta_rsa * s.t_rsa_min);
    }
    Intervals {
        theta_rsa: interval(&mut theta),
        t_rsa_min: interval(&mut t_rsa_min),
        shooting: interval(&mut shooting),
    }
}

/// The 5th and 95th percentiles (NaNs left out).
fn interval(v: &mut Vec<f64>) -> Range {
    v.retain(|x| !x.is_nan());
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.05), at(0.95))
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

    /// The model with 20 ns a query of replay machinery inside the
    /// library in every replay run, and each run's time off by up to
    /// `noise` of itself (a xorshift draw per run).
    struct Noisy {
        model: Model,
        noise: f64,
        x: u64,
    }

    impl Runner for Noisy {
        fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
            let mut r = self.model.run(accel, spec)?;
            if spec.kind == RunKind::Replay {
                r.t_r += 1000.0 * 20e-9;
                r.t_inside += 1000.0 * 20e-9;
            }
            self.x ^= self.x << 13;
            self.x ^= self.x >> 7;
            self.x ^= self.x << 17;
            let u = (self.x >> 11) as f64 / (1u64 << 53) as f64;
            let f = 1.0 + self.noise * u;
            r.t_r *= f;
            r.t_inside *= f;
            Ok(r)
        }
    }

    #[test]
    fn the_ideal_rsas_machinery_is_not_the_applications_time() {
        let mut m = Noisy {
            model: Model {
                round_noise: vec![0.0],
                calls: 0,
            },
            noise: 0.0,
            x: 1,
        };
        let cfg = Config {
            rounds: 3,
            ..Config::default()
        };
        let p = profile(&mut m, "", &cfg, &mut |_: &str| {}).unwrap();
        let s = &p.solution;
        assert!((s.t_app - 1e-3).abs() < 1e-12, "{s:?}");
        assert!((s.t_app_raw - 1.02e-3).abs() < 1e-12, "{s:?}");
        assert!((p.t_app_inside / s.t_app - 1.0).abs() < 1e-9);
        assert!((s.theta_a - 20.0).abs() < 1e-6, "{s:?}");
        assert!((s.theta_rsa - 16.0).abs() < 1e-6, "{s:?}");
        assert!(p.check.predict_error < 1e-9, "{:?}", p.check);
        let plain = profile(
            &mut m,
            "",
            &Config {
                eq10: Eq10::Plain,
                ..cfg
            },
            &mut |_: &str| {},
        )
        .unwrap();
        assert!((plain.solution.t_app - 1.02e-3).abs() < 1e-12);
        assert!(plain.solution.theta_rsa < 16.0);
    }

    #[test]
    fn every_headline_lies_in_its_spread_and_interval() {
        let inside = |what: &str, x: f64, r: Range| {
            assert!(
                x.is_nan() || (r.0 <= x && x <= r.1),
                "{what} {x} outside [{}, {}]",
                r.0,
                r.1
            );
        };
        for seed in 1..40u64 {
            let mut m = Noisy {
                model: Model {
                    round_noise: vec![0.0],
                    calls: 0,
                },
                noise: 0.3,
                x: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15),
            };
            let cfg = Config {
                rounds: 4,
                replays: 2,
                ..Config::default()
            };
            let p = profile(&mut m, "", &cfg, &mut |_: &str| {}).unwrap();
            let (s, sp) = (&p.solution, &p.spread);
            for (what, x, r) in [
                ("C_succ", s.c_succ, sp.c_succ),
                ("C_fail", s.c_fail, sp.c_fail),
                ("C_TS", s.c_ts, sp.c_ts),
                ("T_app", s.t_app, sp.t_app),
                ("T_app (clock)", p.t_app_inside, sp.t_app_inside),
                ("T_RSA_MIN", s.t_rsa_min, sp.t_rsa_min),
                ("T_RSA_MIN (interval)", s.t_rsa_min, p.t_rsa_min_ci),
                ("Theta_A", s.theta_a, sp.theta_a),
                ("Theta_IT", s.theta_it, sp.theta_it),
                ("Theta_TS", s.theta_ts, sp.theta_ts),
                ("Theta_IT+TS", s.theta_rsa, sp.theta_rsa),
                ("Theta_IT+TS (interval)", s.theta_rsa, p.theta_rsa_ci),
                ("T_R", p.times.t_r, sp.t_r),
                ("T_R(K)", p.times.t_r_k, sp.t_r_k),
                ("T_R_MIN", p.times.t_rmin, sp.t_rmin),
                ("T_R_MIN(K)", p.times.t_rmin_k, sp.t_rmin_k),
                (
                    "predict_error",
                    p.check.predict_error,
                    p.check.predict_error_spread,
                ),
            ] {
                inside(&format!("seed {seed}: {what}"), x, r);
            }
            // The table's row prints the same figures with the same spreads.
            let row = crate::profile::table::Row::new("model", "model", p.clone(), None);
            inside("row Theta_A", row.params.theta_a, row.theta_a_spread);
            inside("row Theta_IT+TS", row.theta_rsa(), row.theta_rsa_spread);
            inside(
                "row Theta_IT+TS interval",
                row.theta_rsa(),
                row.theta_rsa_ci,
            );
            inside("row T_R", row.params.t_r, row.t_r_spread);
            inside("row T_app", row.t_app, row.t_app_spread);
            inside("row T_RSA_MIN", row.t_rsa_min, row.t_rsa_min_spread);
        }
    }

    /// The exact model with the application `extra(spec)` seconds slower
    /// in some runs: the noise of a shared machine, outside the library.
    struct SlowApp {
        model: Model,
        extra: fn(&RunSpec) -> f64,
    }

    impl SlowApp {
        fn new(extra: fn(&RunSpec) -> f64) -> SlowApp {
            SlowApp {
                model: Model {
                    round_noise: vec![0.0],
                    calls: 0,
                },
                extra,
            }
        }

        /// Profiled in three rounds, the differences taken as given.
        fn profile(&mut self, differences: Differences) -> Profile {
            let cfg = Config {
                rounds: 3,
                differences,
                ..Config::default()
            };
            profile(self, "", &cfg, &mut |_: &str| {}).unwrap()
        }
    }

    impl Runner for SlowApp {
        fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
            let mut r = self.model.run(accel, spec)?;
            r.t_r += (self.extra)(spec);
            Ok(r)
        }
    }

    #[test]
    fn the_check_takes_its_differences_like_the_solution() {
        // The application is 1 ms slower in every T_R(3) run. The
        // in-library solution and its check do not see it; the paper's
        // check, whole runs, does: T_R(3) is 4 ms against the 3 ms predicted.
        let slow_check = |s: &RunSpec| {
            if s.kind == RunKind::Normal && s.k == 3 {
                1e-3
            } else {
                0.0
            }
        };
        let p = SlowApp::new(slow_check).profile(Differences::Library);
        assert!(p.check.predict_error < 1e-9, "{:?}", p.check);
        assert!((p.check.t_r_measured - 3e-3).abs() < 1e-12, "{:?}", p.check);
        let by_run = 1.0 - 3.0 / 4.0;
        assert!(
            (p.check.predict_error_by_run - by_run).abs() < 1e-9,
            "{:?}",
            p.check
        );
        let p = SlowApp::new(slow_check).profile(Differences::Run);
        assert!(
            (p.check.predict_error - by_run).abs() < 1e-9,
            "{:?}",
            p.check
        );
    }

    #[test]
    fn with_the_library_clock_the_replays_application_noise_stays_out() {
        // The application is 0.5 ms slower in every T_R_MIN run. By run
        // times T_RSA_MIN is unchanged (a difference of replays) but T_app
        // grows by 0.5 ms and Theta_IT + Theta_TS = (T_R - T_app) /
        // T_RSA_MIN falls; by the in-library clock nothing changes.
        let slow_replays = |s: &RunSpec| {
            if s.kind == RunKind::Replay {
                0.5e-3
            } else {
                0.0
            }
        };
        let want = SlowApp::new(|_| 0.0).profile(Differences::Run).solution;
        let lib = SlowApp::new(slow_replays).profile(Differences::Library);
        for (a, b) in [
            (lib.solution.theta_rsa, want.theta_rsa),
            (lib.solution.t_app, want.t_app),
            (lib.solution.t_rsa_min, want.t_rsa_min),
            (lib.solution.c_ts, want.c_ts),
        ] {
            assert!((a / b - 1.0).abs() < 1e-9, "{a} {b}");
        }
        assert!(lib.check.predict_error < 1e-9, "{:?}", lib.check);
        let by_run = SlowApp::new(slow_replays)
            .profile(Differences::Run)
            .solution;
        assert!((by_run.t_app - want.t_app - 0.5e-3).abs() < 1e-12);
        assert!(by_run.theta_rsa < 0.9 * want.theta_rsa);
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
        let text = crate::report::profile::profile_text(&p, "model");
        assert!(text.contains("Theta_IT     unknown"), "{text}");
        assert!(text.contains("Theta_IT+TS  16.0000"), "{text}");
        assert!(text.contains("T_R(2)       not run"), "{text}");
    }

    #[test]
    fn the_fastest_fifth_leaves_the_slow_runs_out() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0, 9.0, 8.0, 7.0, 10.0, 6.0];
        assert_eq!(fastest_fifth(v.into_iter()), 1.5);
        assert_eq!(fastest_fifth([3.0, f64::NAN].into_iter()), 3.0);
        assert!(fastest_fifth(std::iter::empty()).is_nan());
    }

    /// The model, with every run of some rounds 30 % slower (a neighbour
    /// on the core for seconds).
    struct Spells {
        model: Model,
        runs: usize,
        slow: Vec<usize>,
    }

    impl Runner for Spells {
        fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
            let mut r = self.model.run(accel, spec)?;
            if spec.kind != RunKind::Record {
                // Six runs a round with the default Config.
                if self.slow.contains(&(self.runs / 6)) {
                    r.t_r *= 1.3;
                    r.t_inside *= 1.3;
                }
                self.runs += 1;
            }
            Ok(r)
        }
    }

    #[test]
    fn slow_spells_longer_than_a_round_do_not_move_the_solution() {
        let cfg = Config {
            rounds: 8,
            ..Config::default()
        };
        for differences in [Differences::Library, Differences::Run] {
            let cfg = Config {
                differences,
                ..cfg.clone()
            };
            let mut m = Spells {
                model: Model {
                    round_noise: vec![0.0],
                    calls: 0,
                },
                runs: 0,
                slow: vec![1, 2, 4, 5, 6],
            };
            let p = profile(&mut m, "", &cfg, &mut |_: &str| {}).unwrap();
            assert_eq!(m.runs, 8 * 6);
            // Five rounds of eight are slow: their median would be too.
            assert!(
                (p.solution.c_succ - 100e-9).abs() < 1e-15,
                "{:?}",
                p.solution
            );
            assert!((p.solution.c_ts - 10e-9).abs() < 1e-15, "{:?}", p.solution);
            assert!(p.check.predict_error < 1e-9, "{:?}", p.check);
            let (lo, hi) = p.theta_rsa_ci;
            assert!(
                lo <= p.theta_rsa() && p.theta_rsa() <= hi,
                "{lo} {} {hi}",
                p.theta_rsa()
            );
            assert!(p.spread.c_succ.1 > 1.2 * 100e-9, "{:?}", p.spread.c_succ);
        }
    }

    /// The model, every run a few per cent slower by a fixed sequence.
    struct Jitter {
        model: Model,
        x: u32,
    }

    impl Runner for Jitter {
        fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
            let mut r = self.model.run(accel, spec)?;
            self.x ^= self.x << 13;
            self.x ^= self.x >> 17;
            self.x ^= self.x << 5;
            let slow = 1.0 + 0.05 * (self.x % 1000) as f64 / 1000.0;
            r.t_r *= slow;
            r.t_inside *= slow;
            Ok(r)
        }
    }

    #[test]
    fn runs_are_added_until_theta_is_known_well_enough() {
        let cfg = Config {
            rounds: 3,
            precision: 0.02,
            precision_seconds: 5.0,
            ..Config::default()
        };
        // Exact times: the interval is a point, nothing is added.
        let mut labels = 0;
        let mut m = Model {
            round_noise: vec![0.0],
            calls: 0,
        };
        let p = profile(&mut m, "", &cfg, &mut |_: &str| labels += 1).unwrap();
        assert_eq!(labels, cfg.runs());
        assert_eq!(p.theta_rsa_ci.0, p.theta_rsa_ci.1);
        // Noisy times and a precision out of reach: runs are added, whole
        // triples, until the time is up.
        let cfg = Config {
            precision: 1e-9,
            precision_seconds: 0.2,
            ..cfg
        };
        let mut m = Jitter {
            model: Model {
                round_noise: vec![0.0],
                calls: 0,
            },
            x: 0x1234_5678,
        };
        let p = profile(&mut m, "", &cfg, &mut |_: &str| {}).unwrap();
        let planned = cfg.runs() - 1;
        assert!(p.runs.len() > planned, "{}", p.runs.len());
        assert_eq!((p.runs.len() - planned) % 3, 0);
        let (lo, hi) = p.theta_rsa_ci;
        assert!(lo < hi && lo <= p.theta_rsa() && p.theta_rsa() <= hi * 1.01);
    }

    #[test]
    fn replays_shared_with_another_rsa_join_the_ideal_runs() {
        let cfg = Config {
            rounds: 2,
            ..Config::default()
        };
        let run = || {
            let mut m = Model {
                round_noise: vec![0.0],
                calls: 0,
            };
            profile(&mut m, "", &cfg, &mut |_: &str| {}).unwrap()
        };
        let (a, b) = (run(), run());
        let shared = with_shared_replays(&a, &[("other", &b)]);
        assert_eq!(shared.replays_shared_with, vec!["other".to_string()]);
        let replays = |p: &Profile| p.runs.iter().filter(|r| r.kind >= 3).count();
        assert_eq!(replays(&shared), replays(&a) + replays(&b));
        assert_eq!(shared.runs.len(), a.runs.len() + replays(&b));
        assert!(shared
            .runs
            .iter()
            .any(|r| r.label == "T_R_MIN (replay of other)"));
        assert!((shared.solution.c_succ - a.solution.c_succ).abs() < 1e-18);
        assert!((shared.theta_rsa() - a.theta_rsa()).abs() < 1e-9);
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
