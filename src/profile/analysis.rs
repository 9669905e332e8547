//! What the runs of a profile give: each run kind's time as the mean of
//! its fastest fifth, the differences between kinds by the in-library
//! clock or by the run times, the solution of eqs. 9-12, its spread over
//! rounds, a bootstrap interval over all the runs, and the prediction
//! check. Apart from running them, so that a profile can be solved again
//! with more runs of the ideal RSA ([`with_shared_replays`]).

use crate::report::estimator::{Config, Differences, Eq10};
use crate::report::model::{Counts, Solution, Times};
use crate::report::profile::{Check, Profile, RunRecord, Spread};
use crate::report::run_report::RunReport;
use crate::report::Range;

use super::equations::{self, median, spread};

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
    let theta_rsa_ci = for_a_rerun(hull(theta_rsa_ci, s0.theta_rsa), s0.theta_rsa);
    let t_rsa_min_ci = for_a_rerun(hull(t_rsa_min_ci, s0.t_rsa_min), s0.t_rsa_min);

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
    // The ideal RSA answers each hit with its object's own test. An RSA
    // that tests polygons as the triangles of their triangulation (the
    // bvh) pays a triangle test for a success on one, so the ideal's
    // C_succ is not its cost; the sum Θ_IT + Θ_TS comes from the run
    // times alone and holds.
    let pieces = rec.details["polygon_triangles"].as_u64().unwrap_or(0);
    if pieces > 0 {
        warnings.push(format!(
            "this RSA tests polygons as {pieces} triangles, each one test, and the ideal RSA tests \
             the polygon: C_succ is the polygon test's cost, not this RSA's cost of a success, so \
             C_fail, C_TS and the split of Θ_IT + Θ_TS between them are off by the difference \
             (Θ_IT + Θ_TS itself is not)"
        ));
    }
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

/// The interval in which a rerun's figure falls, from the bootstrap's
/// interval `ci` of figure `x` (which holds it): each side widened by
/// √2 about `x`. The bootstrap's interval is where the figure of all the
/// runs there could be lies; a rerun's figure is another draw with noise
/// of its own, and the difference of two draws has twice the variance of
/// one, so a 90 % interval of one draw holds a rerun's figure far less
/// often than 90 % of the time (docs/measurements.md, "Rounds in
/// processes of their own", has the counts).
fn for_a_rerun(ci: Range, x: f64) -> Range {
    if x.is_nan() {
        return ci;
    }
    let w = std::f64::consts::SQRT_2;
    (x - w * (x - ci.0).max(0.0), x + w * (ci.1 - x).max(0.0))
}

/// Resamples of [`bootstrap`].
const RESAMPLES: usize = 400;

/// 90 % bootstrap intervals.
pub(super) struct Intervals {
    /// `Theta_IT + Theta_TS`.
    pub(super) theta_rsa: Range,
    /// Its denominator, `T_RSA_MIN`.
    pub(super) t_rsa_min: Range,
    /// Its numerator, `T_R - T_app`.
    pub(super) shooting: Range,
}

/// 90 % bootstrap intervals of `Theta_IT + Theta_TS` and of its two
/// parts, drawn in two stages: the rounds again with replacement, as many
/// as there were, then within each drawn round its runs of each kind,
/// with replacement, as many as it had; solved the same way. The spread
/// over rounds says how far one round's runs stray; this says how well
/// all of them pin the figures down: it is what a reader needs to know of
/// a small `T_RSA_MIN` (a difference of two run times a few per cent
/// apart). The rounds are drawn whole because the runs of one round are
/// not independent of each other: they share a spell of the machine and,
/// when each round has a process of its own, that process's pages, which
/// move the same run's time by more than the rounds of one process
/// differ (docs/measurements.md, "Rounds in processes of their own").
/// Runs drawn one by one would describe the one invocation's processes,
/// not the spread a rerun in other processes has.
pub(super) fn bootstrap(runs: &[RunRecord], counts: &Counts, cfg: &Config) -> Intervals {
    let n_rounds = runs.iter().map(|r| r.round + 1).max().unwrap_or(0);
    // The runs of each kind in each round, the empty rounds left out.
    let cells: Vec<[Vec<&RunRecord>; 6]> = (0..n_rounds)
        .map(|round| {
            std::array::from_fn(|i| {
                runs.iter()
                    .filter(|r| r.kind == i && r.round == round)
                    .collect()
            })
        })
        .filter(|c: &[Vec<&RunRecord>; 6]| c.iter().any(|v| !v.is_empty()))
        .collect();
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
    let mut drawn: [Vec<&RunRecord>; 6] = Default::default();
    for _ in 0..RESAMPLES {
        for v in drawn.iter_mut() {
            v.clear();
        }
        for _ in 0..cells.len() {
            let cell = &cells[draw(cells.len())];
            for (i, v) in cell.iter().enumerate() {
                for _ in 0..v.len() {
                    drawn[i].push(v[draw(v.len())]);
                }
            }
        }
        let f: [Fastest; 6] = std::array::from_fn(|i| Fastest::of(drawn[i].iter().copied()));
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
    fn the_fastest_fifth_leaves_the_slow_runs_out() {
        let v = [5.0, 1.0, 3.0, 2.0, 4.0, 9.0, 8.0, 7.0, 10.0, 6.0];
        assert_eq!(fastest_fifth(v.into_iter()), 1.5);
        assert_eq!(fastest_fifth([3.0, f64::NAN].into_iter()), 3.0);
        assert!(fastest_fifth(std::iter::empty()).is_nan());
    }
}
