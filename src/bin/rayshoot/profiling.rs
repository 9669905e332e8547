//! What `rayshoot profile` and `rayshoot table` share: the options of
//! the estimator, the lists of RSA names, the folder of the runs' files.

use std::path::{Path, PathBuf};

use clap::Args;

use rsa::profile::Config;

use crate::Fail;

// The options of multiple run profiling that say how the costs are
// estimated: the same for a profiled program as for the SPD testing
// procedure, so `profile` and `table` flatten this one list. Its help texts
// and defaults are `profile`'s; `table` sets its own with `mut_arg`. Each
// help lists them in this order, from where the subcommand flattens them.
#[derive(Args)]
pub(crate) struct EstimatorArgs {
    /// Rounds of the four timed runs, interleaved (the fastest run of each kind counts; the rounds give the spread)
    #[arg(long, value_name = "N", default_value_t = 5,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    runs: u32,
    /// K of the T_R(K) runs: every intersection test performed K times
    #[arg(long, value_name = "K", default_value_t = 2,
          value_parser = clap::value_parser!(u32).range(2..=1000))]
    k: u32,
    /// K of the T_R_MIN(K) runs, the ideal RSA's (eq. 9): their difference from T_R_MIN is K - 1 successful tests per hit, the smallest of the method
    #[arg(long = "k-min", value_name = "K", default_value_t = rsa::profile::DEFAULT_K_MIN,
          value_parser = clap::value_parser!(u32).range(2..=1000))]
    k_min: u32,
    /// K2 of the two check runs whose times the solved costs predict
    #[arg(long = "check-k", value_name = "K2", default_value_t = 3,
          value_parser = clap::value_parser!(u32).range(2..=1000))]
    check_k: u32,
    /// Corrected measuring (paper section 6.2.2): r_corr_rep, r_corr_hit, r_corr_fail in (0, 1]
    #[arg(long = "r-corr", value_name = "REP,HIT,FAIL")]
    r_corr: Option<String>,
    /// Where the differences between run kinds (T_R(K) - T_R, T_R_MIN(K) - T_R_MIN, T_R - T_R_MIN) are measured: `library` (the in-library clock, which leaves the program's own noise out) or `run` (the run times, as in the paper)
    #[arg(long, value_enum, value_name = "WHERE", default_value_t = DiffArg::Library)]
    differences: DiffArg,
    /// T_app by `corrected` eq. 10 (less the ideal RSA's machinery: its runs' time inside the library beyond its tests) or by the `plain` eq. 10 of the paper; both are reported
    #[arg(long, value_enum, value_name = "WHICH", default_value_t = Eq10Arg::Corrected)]
    eq10: Eq10Arg,
    /// After the rounds, more runs (replays or T_R runs, whichever part is less certain) until half the 90 % bootstrap interval of Theta_IT+Theta_TS is at most this share of it (0: none)
    #[arg(long, value_name = "SHARE", default_value_t = 0.0)]
    precision: f64,
    /// At most this many seconds of such runs per RSA
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
    precision_seconds: f64,
}

impl EstimatorArgs {
    /// The profiling configuration of these options; the repetitions in
    /// a round are [`Config::default`]'s, for the subcommand to set.
    pub(crate) fn config(&self) -> Result<Config, Fail> {
        Ok(Config {
            rounds: self.runs as usize,
            k: self.k,
            k_min: self.k_min,
            check_k: self.check_k,
            corrections: parse_corrections(self.r_corr.as_deref())?,
            differences: self.differences.into(),
            eq10: self.eq10.into(),
            precision: self.precision,
            precision_seconds: self.precision_seconds,
            ..Config::default()
        })
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Eq10Arg {
    Corrected,
    Plain,
}

impl From<Eq10Arg> for rsa::profile::Eq10 {
    fn from(e: Eq10Arg) -> Self {
        match e {
            Eq10Arg::Corrected => Self::Corrected,
            Eq10Arg::Plain => Self::Plain,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum DiffArg {
    Library,
    Run,
}

impl From<DiffArg> for rsa::profile::Differences {
    fn from(d: DiffArg) -> Self {
        match d {
            DiffArg::Library => Self::Library,
            DiffArg::Run => Self::Run,
        }
    }
}

fn parse_corrections(text: Option<&str>) -> Result<rsa::profile::Corrections, Fail> {
    let Some(text) = text else {
        return Ok(rsa::profile::Corrections::default());
    };
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            Fail::usage(format!(
                "--r-corr {text}: expected three numbers REP,HIT,FAIL"
            ))
        })?;
    if v.len() != 3 || !v.iter().all(|&x| x > 0.0 && x <= 1.0) {
        return Err(Fail::usage(format!(
            "--r-corr {text}: expected three numbers in (0, 1], REP,HIT,FAIL"
        )));
    }
    Ok(rsa::profile::Corrections {
        rep: v[0],
        hit: v[1],
        fail: v[2],
    })
}

/// The RSAs of an `--accel` list, trimmed, the empty ones left out.
pub(crate) fn split_names(text: &str) -> Vec<String> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

/// A folder for the runs' files: `keep`, or a fresh one under the
/// system's temporary folder (removed when dropped).
pub(crate) struct WorkDir {
    pub(crate) path: PathBuf,
    remove: bool,
}

impl WorkDir {
    pub(crate) fn new(keep: Option<&Path>, what: &str) -> Result<WorkDir, Fail> {
        let (path, remove) = match keep {
            Some(p) => (p.to_path_buf(), false),
            None => (
                std::env::temp_dir().join(format!("rayshoot-{what}-{}", std::process::id())),
                true,
            ),
        };
        std::fs::create_dir_all(&path)
            .map_err(|e| Fail::failure(format!("cannot create '{}': {e}", path.display())))?;
        Ok(WorkDir { path, remove })
    }
}

impl Drop for WorkDir {
    fn drop(&mut self) {
        if self.remove {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}
