//! How a profile estimates its figures: its settings ([`Config`]) and the
//! two choices of its estimator ([`Differences`], [`Eq10`]). They are
//! published with every profile, and said in words in the conditions of
//! every saved output ([`Config::estimator`]), since a Theta by in-library
//! clock differences is not the paper's estimator and a reader comparing
//! two outputs needs to know which each is. The profile reads them to
//! plan and solve its runs.

use serde::Serialize;

use super::model::Corrections;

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
            "{diff}; {eq10}; T_R(K) with K = {}, the ideal RSA's T_R_MIN(K) with K_min = {}, the check runs with K2 = {}; each run kind's time the mean of the fastest fifth of its runs over {} rounds; Theta_IT + Theta_TS with the 90 % interval of a rerun (the bootstrap's over whole rounds, widened by sqrt 2){corr}",
            self.k, self.k_min, self.check_k, self.rounds
        )
    }
}
