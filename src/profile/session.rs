//! A profile under way: the record run, checked; the rounds of the six
//! timed runs, each checked against the record; the runs added for
//! precision; and the runs handed to [`super::analysis`] to solve. A
//! [`Session`] goes round by round, so that the profiles of several
//! programs can take their rounds in turn.

use crate::error::{Error, Result, Status};
use crate::report::estimator::Config;
use crate::report::model::Counts;
use crate::report::profile::{Profile, RunRecord};
use crate::report::run_report::RunReport;
use crate::report::{Range, Tests};
use crate::run::spec::MAX_K;

use super::analysis::{analyse, bootstrap};
use super::schedule::{Progress, RunKind, RunSpec, Runner};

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
    let r = runner.run_in_round(accel, spec, round);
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

/// Profile each of `accels` through `runner`, their rounds in turn (the
/// record runs, then round 1 of each, round 2 of each, ..., then the runs
/// for precision of each): a slow spell of the machine falls on one round
/// of every RSA rather than on all the rounds of one, and the RSAs'
/// figures, which a reader compares, are made under the same conditions.
/// An error names its accel (when it has a name).
pub fn profile_interleaved(
    runner: &mut dyn Runner,
    accels: &[String],
    cfg: &Config,
    progress: &mut dyn Progress,
) -> Result<Vec<Profile>> {
    let named = |accel: &str, e: Error| {
        if accel.is_empty() {
            e
        } else {
            e.context(accel)
        }
    };
    let mut sessions = Vec::new();
    for accel in accels {
        let s = Session::start(runner, accel, cfg, progress).map_err(|e| named(accel, e))?;
        sessions.push(s);
    }
    for round in 0..=cfg.rounds {
        for (accel, s) in accels.iter().zip(sessions.iter_mut()) {
            let done = if round < cfg.rounds {
                s.round(runner, cfg, round, progress)
            } else {
                s.refine(runner, cfg, progress)
            };
            done.map_err(|e| named(accel, e))?;
        }
    }
    Ok(sessions.into_iter().map(|s| s.finish(cfg)).collect())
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
    ///
    /// The blocks take their runs in turn, one run (a triple of replays)
    /// of each block still short of its count or its time, then the next:
    /// a slow spell of the machine, which lasts seconds, then falls on
    /// every kind of run alike rather than on all the runs of one kind,
    /// and the fastest runs of each kind come from the same spells. With
    /// one run a block (the defaults of `profile`) the order is the
    /// blocks' own.
    pub fn round(
        &mut self,
        runner: &mut dyn Runner,
        cfg: &Config,
        round: usize,
        progress: &mut dyn Progress,
    ) -> Result<()> {
        let m_max = cfg.replays.max(1);
        // Per block: the units made, the time they took, whether it is done.
        let mut made = [0usize; 4];
        let mut took = [0f64; 4];
        let mut done = [false; 4];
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
                done[block] = true;
            }
        }
        while done.iter().any(|d| !d) {
            for b in 0..4 {
                let block = (round + b) % 4;
                if done[block] {
                    continue;
                }
                let todo: &[usize] = match block {
                    0 => &[0],
                    1 => &[1],
                    2 => &[2],
                    _ => &[3, 4, 5],
                };
                let started = std::time::Instant::now();
                for &i in todo {
                    let r = self.timed(runner, cfg, i, round, progress)?;
                    self.runs.push(r);
                }
                took[block] += started.elapsed().as_secs_f64();
                made[block] += 1;
                let (units, elapsed) = (made[block], took[block]);
                let more = if block == 3 {
                    units < m_max
                        && (units < cfg.replays_min
                            || cfg.replay_seconds <= 0.0
                            || elapsed < cfg.replay_seconds)
                } else {
                    units < cfg.repeats.max(1)
                        && cfg.repeat_seconds > 0.0
                        && (units < cfg.repeats_min || elapsed < cfg.repeat_seconds)
                };
                if !more {
                    done[block] = true;
                    continue;
                }
                let announced = if block == 3 {
                    cfg.replay_seconds <= 0.0 || units < cfg.replays_min.max(1)
                } else {
                    cfg.repeat_seconds > 0.0 && units < cfg.repeats_min.min(cfg.repeats)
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
