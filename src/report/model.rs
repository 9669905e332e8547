//! The quantities of the performance model as a profile publishes them:
//! the counts of the record run, the four times of the fit, the solved
//! costs and Thetas, and the corrections of section 6.2.2. They are data
//! here, so that every format can print them; the equations that relate
//! them are the profile's (`profile::equations`).
//!
//! All counts are per-query averages over `N_rays` queries; all times are
//! seconds.

use serde::Serialize;

/// The correction factors of section 6.2.2, each in (0, 1]; all 1 gives
/// the plain equations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Corrections {
    /// A test in the ideal run costs `C * rep`.
    pub rep: f64,
    /// A repetition of a successful test costs `C_succ * hit`.
    pub hit: f64,
    /// A repetition of a failed test costs `C_fail * fail`.
    pub fail: f64,
}

impl Default for Corrections {
    fn default() -> Self {
        Corrections {
            rep: 1.0,
            hit: 1.0,
            fail: 1.0,
        }
    }
}

impl Corrections {
    /// Whether these are the plain equations.
    pub fn is_plain(&self) -> bool {
        *self == Corrections::default()
    }
}

/// The counts of the RSA in the testing procedure (from the record run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Counts {
    /// `N_rays`: queries.
    pub n_rays: f64,
    /// `r_SI`: fraction of queries that hit.
    pub r_si: f64,
    /// `N_IT_succ`: successful tests per query.
    pub it_succ: f64,
    /// `N_IT_fail`: failed tests per query.
    pub it_fail: f64,
    /// `N_TS`: traversal steps per query, when the RSA counts them.
    pub n_ts: Option<f64>,
    /// Whether `N_IT_succ` and `N_IT_fail` are the RSA's tests and the
    /// `T_R(K)` runs repeat them. Not for an RSA whose tests are its own
    /// (Embree in the shim's passthrough mode): then only eqs. 9 and 10
    /// solve, and the split of `T_R - T_app` into tests and traversal is
    /// unknown.
    pub tests_known: bool,
}

/// The four timed runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Times {
    /// `T_R`
    pub t_r: f64,
    /// `T_R(K)`
    pub t_r_k: f64,
    /// `T_R_MIN`
    pub t_rmin: f64,
    /// `T_R_MIN(K)`
    pub t_rmin_k: f64,
    /// The `T_R_MIN` runs' time inside the library (`t_inside`), for the
    /// correction of eq. 10 by the ideal RSA's own machinery; NaN for the
    /// plain eq. 10 (see `equations::solve`).
    pub t_inside_rmin: f64,
}

/// What the four runs solve for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Solution {
    /// Cost of a successful test, eq. 9.
    pub c_succ: f64,
    /// Cost of a failed test, eq. 11 (NaN when no test fails).
    pub c_fail: f64,
    /// Cost of a traversal step, eq. 12 (NaN when `N_TS` is unknown).
    pub c_ts: f64,
    /// `N_rays * N_TS * C_TS`: all traversal, known even when `N_TS` is not.
    pub t_ts: f64,
    /// All intersection tests: `N_rays * (N_IT_succ*C_succ + N_IT_fail*C_fail)`.
    pub t_it: f64,
    /// The rest of the application's time: eq. 10, less the ideal RSA's
    /// machinery where it is measured (`t_machinery`).
    pub t_app: f64,
    /// Eq. 10 as the paper writes it: `T_R_MIN` less the ideal RSA's
    /// tests, its machinery counted as the application's.
    pub t_app_raw: f64,
    /// What the ideal RSA's runs spend inside the library besides their
    /// tests (the replay's lookup, checks, counters): taken off `T_app`.
    /// 0 with the plain eq. 10.
    pub t_machinery: f64,
    /// The ideal RSA's ray shooting time, eq. 4.
    pub t_rsa_min: f64,
    pub theta_a: f64,
    pub theta_it: f64,
    pub theta_ts: f64,
    /// `Theta_IT + Theta_TS = (T_R - T_app) / T_RSA_MIN`: how many times
    /// slower the RSA's ray shooting is than the ideal RSA's; known even
    /// when its split is not.
    pub theta_rsa: f64,
}
