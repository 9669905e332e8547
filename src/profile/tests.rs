//! The profile end to end over runners that make up the model's times:
//! the order of the runs, the solution, its spreads and intervals, the
//! check, the runs for precision, and the shared replays.

use crate::error::Result;
use crate::report::estimator::{Config, Differences, Eq10};
use crate::report::profile::Profile;
use crate::report::run_report::RunReport;
use crate::report::Range;

use super::analysis::with_shared_replays;
use super::schedule::{RunKind, RunSpec, Runner};
use super::session::profile;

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
        let noise = self.round_noise[(self.calls.saturating_sub(1) / 4) % self.round_noise.len()];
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
        let row = crate::report::row::Row::new("model", "model", p.clone(), None);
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

/// The model in one process a round, each process's RSA slower than the
/// ideal one by its own share (the pages it got), and every run a little
/// off by a fixed sequence.
struct Processes {
    model: Model,
    shift: Vec<f64>,
    x: u32,
}

impl Runner for Processes {
    fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
        self.run_in_round(accel, spec, 0)
    }

    fn run_in_round(&mut self, accel: &str, spec: &RunSpec, round: usize) -> Result<RunReport> {
        let mut r = self.model.run(accel, spec)?;
        self.x ^= self.x << 13;
        self.x ^= self.x >> 17;
        self.x ^= self.x << 5;
        let mut slow = 1.0 + 0.005 * (self.x % 1000) as f64 / 1000.0;
        if spec.kind == RunKind::Normal {
            slow *= 1.0 + self.shift[round % self.shift.len()];
        }
        r.t_r *= slow;
        r.t_inside *= slow;
        Ok(r)
    }
}

#[test]
fn the_interval_holds_a_rerun_whose_processes_differ() {
    // The rounds of `rayshoot table`: several runs of each kind a round.
    let cfg = Config {
        rounds: 5,
        repeats: 4,
        repeats_min: 4,
        repeat_seconds: 0.4,
        replays: 25,
        replays_min: 25,
        replay_seconds: 0.5,
        ..Config::default()
    };
    let run = |shift: Vec<f64>| {
        let mut m = Processes {
            model: Model {
                round_noise: vec![0.0],
                calls: 0,
            },
            shift,
            x: 0x2545_F491,
        };
        profile(&mut m, "", &cfg, &mut |_: &str| {}).unwrap()
    };
    // One lucky process in the first invocation, none in the rerun.
    let first = run(vec![0.0, 0.10, 0.16, 0.06, 0.12]);
    let rerun = run(vec![0.10, 0.12, 0.08, 0.16, 0.14]);
    let (lo, hi) = first.theta_rsa_ci;
    assert!(
        rerun.theta_rsa() > 1.03 * first.theta_rsa(),
        "{} {}",
        rerun.theta_rsa(),
        first.theta_rsa()
    );
    assert!(
        lo <= first.theta_rsa() && rerun.theta_rsa() <= hi,
        "the interval {lo}-{hi} of {} does not hold the rerun's {}",
        first.theta_rsa(),
        rerun.theta_rsa()
    );
}

#[test]
fn the_blocks_of_a_round_take_their_runs_in_turn() {
    // Two runs of each kind a round, as `rayshoot table` makes them.
    let cfg = Config {
        rounds: 2,
        repeats: 2,
        repeats_min: 2,
        repeat_seconds: 0.4,
        replays: 2,
        replays_min: 2,
        replay_seconds: 0.5,
        ..Config::default()
    };
    let mut m = Model {
        round_noise: vec![0.0],
        calls: 0,
    };
    let mut labels = Vec::new();
    profile(&mut m, "", &cfg, &mut |s: &str| labels.push(s.to_string())).unwrap();
    let round1: Vec<&str> = labels[1..13]
        .iter()
        .map(|l| l.trim_end_matches(" (round 1/2)"))
        .collect();
    let cycle = [
        "T_R",
        "T_R(2)",
        "T_R(3)",
        "T_R_MIN",
        "T_R_MIN(8)",
        "T_R_MIN(3)",
    ];
    assert_eq!(round1, [cycle, cycle].concat(), "{labels:?}");
    // The second round starts with the second block, and turns the same way.
    assert_eq!(labels[13], "T_R(2) (round 2/2)");
    assert_eq!(labels[17], "T_R_MIN(3) (round 2/2)");
    assert_eq!(labels[18], "T_R (round 2/2)");
    assert_eq!(labels[19], "T_R(2) (round 2/2)");
}

/// The model's runs, the record's RSA testing polygons as triangles.
struct InPieces(Model);

impl Runner for InPieces {
    fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
        let mut r = self.0.run(accel, spec)?;
        if matches!(spec.kind, RunKind::Record) {
            r.details = serde_json::json!({ "polygon_triangles": 12 });
        }
        Ok(r)
    }
}

#[test]
fn an_rsa_that_tests_polygons_as_triangles_is_told_its_c_succ_is_not_its_own() {
    let mut m = InPieces(Model {
        round_noise: vec![0.0],
        calls: 0,
    });
    let cfg = Config {
        rounds: 2,
        ..Config::default()
    };
    let p = profile(&mut m, "", &cfg, &mut |_: &str| ()).unwrap();
    assert_eq!(p.warnings.len(), 1, "{:?}", p.warnings);
    assert!(
        p.warnings[0].contains("polygons as 12 triangles") && p.warnings[0].contains("C_succ"),
        "{:?}",
        p.warnings
    );
    // The costs are still those of the model's runs.
    assert!((p.solution.c_succ - 100e-9).abs() < 1e-15);
}
