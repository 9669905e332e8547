//! The equations of METHOD.md ("Performance model", "Multiple run
//! profiling", "Corrected measuring") as pure functions, misprints fixed:
//! eq. 11 divides by `N_IT_fail`, eq. 12 uses `T_R - T_app`.
//!
//! All counts are per-query averages over `N_rays` queries; all times are
//! seconds. Nothing is clamped: a negative or non-finite solution is
//! returned as it is, and [`warnings`] says what looks wrong. The
//! quantities themselves are published data, so they live in
//! [`crate::report::model`], where every format can read them.

pub use crate::report::model::{Corrections, Counts, Solution, Times};

/// A product that is 0 when the count is 0, whatever the cost (a cost
/// that cannot be solved because nothing of its kind happened).
fn term(count: f64, cost: f64) -> f64 {
    if count == 0.0 {
        0.0
    } else {
        count * cost
    }
}

/// Solve eqs. 9-12 (corrected as `corr` says) for the repetition factor
/// `k` (> 1) of the `T_R(K)` and `T_R_MIN(K)` runs. Without known tests
/// (`c.tests_known` false; `t.t_r_k` is then not used), eqs. 9 and 10
/// only: `C_fail`, `C_TS`, the test and traversal times and their Thetas
/// are NaN (unknown), never a made-up split, and `theta_rsa` is
/// `(T_R - T_app) / T_RSA_MIN`.
pub fn solve(c: &Counts, t: &Times, k: u32, k_min: u32, corr: &Corrections) -> Solution {
    let n = c.n_rays;
    let km1 = k as f64 - 1.0;
    // eq. 9, with the K of the ideal RSA's runs
    let c_succ =
        (t.t_rmin_k - t.t_rmin) / (n * c.r_si * corr.rep * (k_min as f64 - 1.0) * corr.hit);
    // eq. 4: the ideal RSA's tests
    let t_rsa_min = n * c.r_si * corr.rep * c_succ;
    // eq. 10
    let t_app_raw = t.t_rmin - t_rsa_min;
    // The ideal RSA of the paper answers in constant time, negligible
    // beside a test; this one's replay (the lookup of the answer, the
    // checks of the ray and the fingerprint, the counters) is not, and the
    // plain eq. 10 counts it as the application's. Measured inside the
    // library it is what the ideal runs spend there beyond their tests
    // (docs/corrected-eq10.md).
    let t_machinery = if t.t_inside_rmin.is_finite() {
        (t.t_inside_rmin - t_rsa_min).max(0.0)
    } else {
        0.0
    };
    let t_app = t_app_raw - t_machinery;
    let theta_rsa = (t.t_r - t_app) / t_rsa_min;
    if !c.tests_known {
        let nan = f64::NAN;
        return Solution {
            c_succ,
            c_fail: nan,
            c_ts: nan,
            t_ts: nan,
            t_it: nan,
            t_app,
            t_app_raw,
            t_machinery,
            t_rsa_min,
            theta_a: t_app / t_rsa_min,
            theta_it: nan,
            theta_ts: nan,
            theta_rsa,
        };
    }
    // eq. 11, divided by N_IT_fail
    let c_fail = if c.it_fail == 0.0 {
        f64::NAN
    } else {
        ((t.t_r_k - t.t_r) / (n * km1) - c.it_succ * c_succ * corr.hit) / (c.it_fail * corr.fail)
    };
    let per_query_it = term(c.it_succ, c_succ) + term(c.it_fail, c_fail);
    // eq. 12, with T_R - T_app
    let ts_per_query = (t.t_r - t_app) / n - per_query_it;
    let c_ts = match c.n_ts {
        Some(ts) if ts > 0.0 => ts_per_query / ts,
        _ => f64::NAN,
    };
    let t_ts = n * ts_per_query;
    let t_it = n * per_query_it;
    Solution {
        c_succ,
        c_fail,
        c_ts,
        t_ts,
        t_it,
        t_app,
        t_app_raw,
        t_machinery,
        t_rsa_min,
        theta_a: t_app / t_rsa_min,
        theta_it: t_it / t_rsa_min,
        theta_ts: t_ts / t_rsa_min,
        theta_rsa,
    }
}

/// `T_R(K)` and `T_R_MIN(K)` as the model predicts them from a solution
/// (eqs. 7 and 8, with the corrections: the first performance of a test
/// costs `C`, each of the `K - 1` repetitions `C * r_corr`).
pub fn predict(c: &Counts, s: &Solution, k: u32, corr: &Corrections) -> (f64, f64) {
    let n = c.n_rays;
    let km1 = k as f64 - 1.0;
    let succ = term(c.it_succ, s.c_succ) * (1.0 + km1 * corr.hit);
    let fail = term(c.it_fail, s.c_fail) * (1.0 + km1 * corr.fail);
    // Unknown tests: T_R(K) cannot be predicted (NaN).
    let t_r = n * (succ + fail) + s.t_ts + s.t_app;
    // The ideal runs pay their machinery, which `T_app` does not hold.
    let t_rmin =
        n * c.r_si * corr.rep * s.c_succ * (1.0 + km1 * corr.hit) + s.t_app + s.t_machinery;
    (t_r, t_rmin)
}

/// The larger of the two relative errors of a prediction.
pub fn predict_error(predicted: (f64, f64), measured: (f64, f64)) -> f64 {
    // NaN for a prediction that cannot be made (T_R(K) of an RSA whose
    // tests are unknown): the other one decides.
    let e = |p: f64, m: f64| ((p - m) / m).abs();
    let (a, b) = (e(predicted.0, measured.0), e(predicted.1, measured.1));
    if a.is_nan() {
        b
    } else {
        a.max(b)
    }
}

/// What looks wrong in a solution: negative or non-finite costs and
/// times, and an application time beyond the whole run.
pub fn warnings(s: &Solution, c: &Counts, t: &Times) -> Vec<String> {
    let mut w = Vec::new();
    let mut check = |name: &str, x: f64, needed: bool| {
        if x.is_nan() && !needed {
            return;
        }
        if !x.is_finite() {
            w.push(format!("{name} is {x} (not a finite number)"));
        } else if x < 0.0 {
            w.push(format!(
                "{name} is negative ({x:.4e}): the runs are too noisy or the model does not hold"
            ));
        }
    };
    check("C_succ", s.c_succ, true);
    check("C_fail", s.c_fail, c.tests_known && c.it_fail > 0.0);
    check(
        "C_TS",
        s.c_ts,
        c.tests_known && c.n_ts.is_some_and(|x| x > 0.0),
    );
    check("T_app", s.t_app, true);
    check("T_RSA_MIN", s.t_rsa_min, true);
    if s.t_app > t.t_r {
        w.push(format!(
            "T_app ({:.4} s) exceeds T_R ({:.4} s): absurd",
            s.t_app, t.t_r
        ));
    }
    if s.c_succ > 0.0 && s.c_fail > 10.0 * s.c_succ {
        w.push(format!(
            "C_fail is {:.1} times C_succ: implausible (a failed test does less work)",
            s.c_fail / s.c_succ
        ));
    }
    w
}

/// The median of `xs` (NaN for none); the mean of the middle two for an
/// even count.
pub fn median(xs: &[f64]) -> f64 {
    let mut v: Vec<f64> = xs.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The smallest and the largest of `xs` (NaNs ignored).
pub fn spread(xs: &[f64]) -> (f64, f64) {
    xs.iter()
        .filter(|x| !x.is_nan())
        .fold((f64::NAN, f64::NAN), |(lo, hi), &x| {
            (
                if lo.is_nan() { x } else { lo.min(x) },
                if hi.is_nan() { x } else { hi.max(x) },
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * b.abs().max(1e-12)
    }

    /// 1000 queries, half of which hit; 2 successful and 8 failed tests
    /// and 20 steps per query; C_succ 100 ns, C_fail 50 ns, C_TS 10 ns,
    /// T_app 1 ms. By hand:
    ///   T_R        = 1000 * (2*100 + 8*50 + 20*10) ns + 1 ms = 1.8 ms
    ///   T_R(2)     = 1000 * (2*(2*100 + 8*50) + 20*10) ns + 1 ms = 2.4 ms
    ///   T_R_MIN    = 1000 * 0.5 * 100 ns + 1 ms = 1.05 ms
    ///   T_R_MIN(2) = 1000 * 0.5 * 2 * 100 ns + 1 ms = 1.1 ms
    ///   T_RSA_MIN = 0.05 ms; Theta_A = 20, Theta_IT = 0.6/0.05 = 12,
    ///   Theta_TS = 0.2/0.05 = 4; T_R(3) = 3.0 ms, T_R_MIN(3) = 1.15 ms.
    fn example() -> (Counts, Times) {
        (
            Counts {
                n_rays: 1000.0,
                r_si: 0.5,
                it_succ: 2.0,
                it_fail: 8.0,
                n_ts: Some(20.0),
                tests_known: true,
            },
            Times {
                t_r: 1.8e-3,
                t_r_k: 2.4e-3,
                t_rmin: 1.05e-3,
                t_rmin_k: 1.1e-3,
                t_inside_rmin: f64::NAN,
            },
        )
    }

    #[test]
    fn the_plain_equations_give_back_the_costs() {
        let (c, t) = example();
        let s = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(close(s.c_succ, 100e-9), "{s:?}");
        assert!(close(s.c_fail, 50e-9), "{s:?}");
        assert!(close(s.c_ts, 10e-9), "{s:?}");
        assert!(close(s.t_app, 1e-3), "{s:?}");
        assert!(close(s.t_rsa_min, 0.05e-3));
        assert!(close(s.theta_a, 20.0));
        assert!(close(s.theta_it, 12.0));
        assert!(close(s.theta_ts, 4.0));
        // eq. 6 holds by construction
        assert!(close(
            s.t_rsa_min * (s.theta_a + s.theta_it + s.theta_ts),
            t.t_r
        ));
        assert!(warnings(&s, &c, &t).is_empty());
        let (r3, m3) = predict(&c, &s, 3, &Corrections::default());
        assert!(close(r3, 3.0e-3), "{r3}");
        assert!(close(m3, 1.15e-3), "{m3}");
        assert!(predict_error((r3, m3), (3.0e-3, 1.15e-3)) < 1e-9);
        assert!(close(
            predict_error((3.3e-3, 1.15e-3), (3.0e-3, 1.15e-3)),
            0.1
        ));
    }

    #[test]
    fn k_three_solves_the_same() {
        // The same costs measured with K = 3: T_R(3) = 3.0 ms, T_R_MIN(3) = 1.15 ms.
        let (c, mut t) = example();
        t.t_r_k = 3.0e-3;
        t.t_rmin_k = 1.15e-3;
        let s = solve(&c, &t, 3, 3, &Corrections::default());
        assert!(close(s.c_succ, 100e-9) && close(s.c_fail, 50e-9) && close(s.c_ts, 10e-9));
    }

    #[test]
    fn the_ideal_rsas_runs_take_a_k_of_their_own() {
        // T_R(2) as in the example, T_R_MIN(8) = 1.05 ms + 7 * 1000 * 0.5 *
        // 100 ns = 1.4 ms: the same costs.
        let (c, mut t) = example();
        t.t_rmin_k = 1.4e-3;
        let s = solve(&c, &t, 2, 8, &Corrections::default());
        assert!(close(s.c_succ, 100e-9), "{s:?}");
        assert!(close(s.c_fail, 50e-9) && close(s.c_ts, 10e-9), "{s:?}");
        assert!(close(s.t_rsa_min, 0.05e-3) && close(s.theta_it, 12.0));
        // Read with the K of T_R(K), T_R_MIN(8) would be seven times C_succ.
        let wrong = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(close(wrong.c_succ, 700e-9), "{wrong:?}");
    }

    /// Corrected measuring, by hand, with rep = 0.8, hit = 0.5, fail = 0.25
    /// and the same true costs: a test in the ideal run costs 80 ns, a
    /// repetition of a success 50 ns, of a failure 12.5 ns:
    ///   T_R_MIN    = 1000 * 0.5 * 80 ns + 1 ms          = 1.04 ms
    ///   T_R_MIN(2) = 1000 * 0.5 * 80 ns * (1 + 0.5) + 1 ms = 1.06 ms
    ///   T_R(2)     = 1.8 ms + 1000 * (2*50 + 8*12.5) ns = 2.0 ms
    #[test]
    fn the_corrected_system_gives_back_the_costs() {
        let (c, mut t) = example();
        t.t_rmin = 1.04e-3;
        t.t_rmin_k = 1.06e-3;
        t.t_r_k = 2.0e-3;
        let corr = Corrections {
            rep: 0.8,
            hit: 0.5,
            fail: 0.25,
        };
        let s = solve(&c, &t, 2, 2, &corr);
        assert!(close(s.c_succ, 100e-9), "{s:?}");
        assert!(close(s.t_app, 1e-3), "{s:?}");
        assert!(close(s.c_fail, 50e-9), "{s:?}");
        assert!(close(s.c_ts, 10e-9), "{s:?}");
        assert!(close(s.t_rsa_min, 0.04e-3));
        let (r2, m2) = predict(&c, &s, 2, &corr);
        assert!(close(r2, 2.0e-3) && close(m2, 1.06e-3), "{r2} {m2}");
        assert!(!corr.is_plain() && Corrections::default().is_plain());
    }

    #[test]
    fn unknown_steps_still_give_the_traversal_time() {
        let (mut c, t) = example();
        c.n_ts = None;
        let s = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(s.c_ts.is_nan());
        assert!(close(s.t_ts, 0.2e-3));
        assert!(close(s.theta_ts, 4.0));
        assert!(warnings(&s, &c, &t).is_empty());
    }

    #[test]
    fn unknown_tests_solve_eqs_9_and_10_and_leave_the_split_unknown() {
        // The example's runs, the RSA's tests unknown (no counts, no
        // T_R(K)): C_succ 100 ns, T_app 1 ms, T_RSA_MIN 0.05 ms as before,
        // Theta_IT + Theta_TS = (1.8 - 1.0) / 0.05 = 16 (= 12 + 4).
        let (mut c, mut t) = example();
        c.tests_known = false;
        c.it_succ = 0.0;
        c.it_fail = 0.0;
        c.n_ts = None;
        t.t_r_k = f64::NAN;
        let s = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(close(s.c_succ, 100e-9) && close(s.t_app, 1e-3), "{s:?}");
        assert!(close(s.theta_a, 20.0));
        assert!(close(s.theta_rsa, 16.0), "{s:?}");
        for x in [s.c_fail, s.c_ts, s.t_it, s.t_ts, s.theta_it, s.theta_ts] {
            assert!(x.is_nan(), "{s:?}");
        }
        assert!(
            warnings(&s, &c, &t).is_empty(),
            "{:?}",
            warnings(&s, &c, &t)
        );
        // Only T_R_MIN(K2) can be predicted: 1.15 ms at K2 = 3.
        let p = predict(&c, &s, 3, &Corrections::default());
        assert!(p.0.is_nan() && close(p.1, 1.15e-3), "{p:?}");
        assert!(close(predict_error(p, (3.0e-3, 1.15e-3 * 1.1)), 0.1 / 1.1));
        // With known tests theta_rsa is the sum of the two.
        let (c, t) = example();
        let s = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(close(s.theta_rsa, s.theta_it + s.theta_ts));
    }

    #[test]
    fn the_ideal_rsas_machinery_comes_off_t_app_and_nothing_else() {
        // The example with 20 ns a query of replay machinery in the ideal
        // runs (not in its tests): T_R_MIN = 1.07 ms, T_R_MIN(2) =
        // 1.12 ms, the ideal runs' time inside the library 0.05 ms of
        // tests and 0.02 ms of machinery.
        let (c, mut t) = example();
        t.t_rmin = 1.07e-3;
        t.t_rmin_k = 1.12e-3;
        t.t_inside_rmin = 0.07e-3;
        let s = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(close(s.c_succ, 100e-9), "{s:?}");
        assert!(close(s.t_rsa_min, 0.05e-3), "{s:?}");
        assert!(close(s.t_machinery, 0.02e-3), "{s:?}");
        assert!(close(s.t_app, 1e-3) && close(s.t_app_raw, 1.02e-3), "{s:?}");
        assert!(close(s.theta_a, 20.0) && close(s.theta_rsa, 16.0), "{s:?}");
        assert!(close(s.theta_it, 12.0) && close(s.theta_ts, 4.0), "{s:?}");
        // The plain eq. 10 counts the machinery as the application's.
        t.t_inside_rmin = f64::NAN;
        let plain = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(close(plain.t_app, 1.02e-3) && plain.t_machinery == 0.0);
        assert!(close(plain.theta_rsa, (1.8 - 1.02) / 0.05), "{plain:?}");
        // The prediction of the ideal runs holds the machinery again.
        let (_, t_rmin_3) = predict(&c, &s, 3, &Corrections::default());
        assert!(close(t_rmin_3, 1.17e-3), "{t_rmin_3}");
    }

    #[test]
    fn no_failed_test_leaves_c_fail_unknown_and_harmless() {
        // 1 successful test, 0 failed, 5 steps; C_succ 100 ns, C_TS 10 ns,
        // T_app 1 ms: T_R = 1000 * (100 + 50) ns + 1 ms = 1.15 ms,
        // T_R(2) = 1.25 ms.
        let c = Counts {
            n_rays: 1000.0,
            r_si: 0.5,
            it_succ: 1.0,
            it_fail: 0.0,
            n_ts: Some(5.0),
            tests_known: true,
        };
        let t = Times {
            t_r: 1.15e-3,
            t_r_k: 1.25e-3,
            t_rmin: 1.05e-3,
            t_rmin_k: 1.1e-3,
            t_inside_rmin: f64::NAN,
        };
        let s = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(s.c_fail.is_nan());
        assert!(close(s.c_ts, 10e-9), "{s:?}");
        assert!(warnings(&s, &c, &t).is_empty());
    }

    #[test]
    fn negative_solutions_are_kept_and_warned_about() {
        let (c, mut t) = example();
        t.t_rmin_k = 1.0e-3; // faster with K = 2: noise
        let s = solve(&c, &t, 2, 2, &Corrections::default());
        assert!(s.c_succ < 0.0, "not clamped: {s:?}");
        let w = warnings(&s, &c, &t);
        assert!(
            w.iter().any(|m| m.starts_with("C_succ is negative")),
            "{w:?}"
        );
    }

    #[test]
    fn medians_and_spreads() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert_eq!(spread(&[3.0, f64::NAN, 1.0, 2.0]), (1.0, 3.0));
    }
}
