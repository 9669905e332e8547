//! One row of our Table 1 ([`Row`]): a scene profiled with one RSA, its
//! parameters in the columns of the paper, the costs, checks and spreads
//! beside them, and the whole profile; with the direct measure of the
//! replay machinery on its scene ([`ReplayCost`]). `rayshoot table` fills
//! the rows; the formats of [`super::table`] and the chart print them.

use serde::Serialize;

use super::profile::Profile;
use super::{Params, Partial, Range};

/// The direct measure of the replay machinery on one scene.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ReplayCost {
    pub queries: u64,
    /// What the in-library clock's two reads take off each call's time
    /// inside (their calibrated back-to-back delta, which `t_inside`
    /// leaves out).
    pub clock_ns: f64,
    /// Per query: the ideal RSA (sequence replay) through the accel, the
    /// same answers by bare tests, the sequence replay with the clock
    /// off, and keyed replay.
    pub replay_ns: f64,
    pub bare_ns: f64,
    pub unclocked_ns: f64,
    pub keyed_ns: f64,
}

impl ReplayCost {
    /// Passes of each loop of the direct measure, taken in turn; each
    /// figure is the fastest of them.
    pub const PASSES: usize = 5;

    /// Replay less a bare successful test, per query.
    pub fn machinery_ns(&self) -> f64 {
        self.replay_ns - self.bare_ns
    }
    /// What the clock's two reads add to a replayed query's time: the
    /// replay with the clock on less the replay with it off.
    pub fn clock_reads_ns(&self) -> f64 {
        self.replay_ns - self.unclocked_ns
    }
    /// The machinery but the clock: the replay with the clock off less the
    /// bare tests.
    pub fn unclocked_machinery_ns(&self) -> f64 {
        self.unclocked_ns - self.bare_ns
    }
    /// What keyed replay adds to sequence replay, per query.
    pub fn keyed_extra_ns(&self) -> f64 {
        self.keyed_ns - self.replay_ns
    }
}

/// One row of our table: a scene profiled with one RSA.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub scene: String,
    /// The RSA as the table was asked for it (`kdtree`).
    pub accel: String,
    /// The RSA with every option in effect, as its report names it.
    pub rsa: String,
    /// N_OBJ, Sigma, Delta, Theta, T_B and T_R, as the JSON's keys.
    #[serde(flatten)]
    pub params: Params,
    pub t_rsa_min: f64,
    /// T_app by eq. 10 less the ideal RSA's machinery, or by the plain
    /// eq. 10, as the profile's `eq10` says: the one Theta_A uses.
    pub t_app: f64,
    /// T_app by the plain eq. 10 (the ideal RSA's machinery counted as the
    /// application's).
    pub t_app_raw: f64,
    /// What the ideal RSA's runs spend inside the library besides their
    /// tests (s, all queries): `t_app_raw - t_app` when corrected.
    pub t_machinery: f64,
    /// `Theta_IT + Theta_TS` with the plain eq. 10: `(T_R - T_app_raw) /
    /// T_RSA_MIN`, beside the one Table 1 shows.
    pub theta_rsa_plain: f64,
    /// T_app by the in-library clock: `T_R - t_inside`.
    pub t_app_inside: f64,
    pub c_succ: f64,
    pub c_fail: f64,
    pub c_ts: f64,
    pub predict_error: f64,
    /// The relative errors of the two predictions apart.
    pub predict_error_t_r: f64,
    pub predict_error_t_rmin: f64,
    /// The paper's check: whole runs against the solution by run times.
    pub predict_error_by_run: f64,
    pub n_rays: u64,
    pub r_si: f64,
    pub theta_a_spread: Range,
    pub theta_it_spread: Range,
    pub theta_ts_spread: Range,
    pub theta_rsa_spread: Range,
    pub t_r_spread: Range,
    pub t_app_spread: Range,
    pub t_app_inside_spread: Range,
    pub c_succ_spread: Range,
    pub c_fail_spread: Range,
    pub c_ts_spread: Range,
    pub t_rsa_min_spread: Range,
    /// 90 % interval of a rerun's Θ_IT + Θ_TS (the bootstrap's over whole
    /// rounds, widened by √2).
    pub theta_rsa_ci: Range,
    /// The same of T_RSA_MIN.
    pub t_rsa_min_ci: Range,
    /// The replay runs' own cost per query by the in-library clock (s).
    pub replay_cost_per_query: f64,
    /// The direct measure of the replay machinery on this scene.
    pub replay: Option<ReplayCost>,
    pub warnings: Vec<String>,
    /// The counts the RSA does not know, and why.
    pub partial: Vec<Partial>,
    /// Everything the profile found.
    pub profile: Profile,
}

impl Row {
    pub fn new(scene: &str, accel: &str, p: Profile, replay: Option<ReplayCost>) -> Row {
        let r = &p.record;
        let s = &p.solution;
        let sp = &p.spread;
        Row {
            scene: scene.to_string(),
            accel: accel.to_string(),
            rsa: p.accel.clone(),
            params: Params {
                n_obj: r.n_obj,
                n_g: r.n_g,
                n_e: r.n_e,
                n_ee: r.n_ee,
                n_er: r.n_er,
                r_itm: r.r_itm,
                n_ts: r.n_ts,
                n_ets: r.n_ets,
                n_eets: r.n_eets,
                theta_a: s.theta_a,
                theta_it: s.theta_it,
                theta_ts: s.theta_ts,
                t_b: p.t_b,
                t_r: p.times.t_r,
            },
            t_rsa_min: s.t_rsa_min,
            t_app: s.t_app,
            t_app_raw: s.t_app_raw,
            t_machinery: s.t_machinery,
            theta_rsa_plain: (p.times.t_r - s.t_app_raw) / s.t_rsa_min,
            t_app_inside: p.t_app_inside,
            c_succ: s.c_succ,
            c_fail: s.c_fail,
            c_ts: s.c_ts,
            predict_error: p.check.predict_error,
            predict_error_t_r: (p.check.t_r_predicted / p.check.t_r_measured - 1.0).abs(),
            predict_error_t_rmin: (p.check.t_rmin_predicted / p.check.t_rmin_measured - 1.0).abs(),
            predict_error_by_run: p.check.predict_error_by_run,
            n_rays: r.n_rays,
            r_si: p.counts.r_si,
            theta_a_spread: sp.theta_a,
            theta_it_spread: sp.theta_it,
            theta_ts_spread: sp.theta_ts,
            theta_rsa_spread: sp.theta_rsa,
            t_r_spread: sp.t_r,
            t_app_spread: sp.t_app,
            t_app_inside_spread: sp.t_app_inside,
            c_succ_spread: sp.c_succ,
            c_fail_spread: sp.c_fail,
            c_ts_spread: sp.c_ts,
            t_rsa_min_spread: sp.t_rsa_min,
            theta_rsa_ci: p.theta_rsa_ci,
            t_rsa_min_ci: p.t_rsa_min_ci,
            replay_cost_per_query: p.replay_cost_per_query,
            replay,
            warnings: p.warnings.clone(),
            partial: p.partial.clone(),
            profile: p,
        }
    }

    /// `Theta_IT + Theta_TS` as the profile solved it, `(T_R - T_app) /
    /// T_RSA_MIN`: the figure its spread and interval are of, and known
    /// even when its split is not.
    pub fn theta_rsa(&self) -> f64 {
        self.profile.solution.theta_rsa
    }

    /// The RSA's name without its options.
    pub fn accel_name(&self) -> &str {
        self.accel.split([':', ';']).next().unwrap_or(&self.accel)
    }
}
