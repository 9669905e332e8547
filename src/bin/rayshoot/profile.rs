//! `rayshoot profile`: multiple run profiling of any program that uses
//! librsa.

use std::path::PathBuf;

use clap::Args;

use rsa::profile::Config;

use crate::profiling::{split_names, EstimatorArgs, WorkDir};
use crate::{check_writable, write_out, Fail};

#[derive(Args)]
pub(crate) struct ProfileArgs {
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// RSAs to profile, comma separated, each set as RSA_ACCEL (default: the program's own choice)
    // Its help line stands between --check-k and --r-corr: the estimator's
    // options take the display orders 0 to 8 as declared (--r-corr 4), and
    // options of one order are listed by long name, `accel` first.
    #[arg(long, value_name = "NAMES", display_order = 4)]
    accel: Option<String>,
    /// Triples of replay runs (T_R_MIN, T_R_MIN(K), T_R_MIN(K2)) per round
    #[arg(long, value_name = "M", default_value_t = 1,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    replays: u32,
    /// Preload a library into the program: `embree3` (librsa_embree3.so beside this rayshoot, which answers an unmodified Embree 3 program with librsa) or a path
    #[arg(long, value_name = "embree3|LIB.so")]
    preload: Option<String>,
    /// Replay by the queries' fingerprints (RSA_REPLAY=keyed), for multithreaded programs
    #[arg(long)]
    keyed: bool,
    /// T_R as wall-clock time (default: the program's CPU time, all its threads)
    #[arg(long)]
    wall: bool,
    /// Write the profiles as JSON
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Keep the traces, reports and logs of the runs in this folder (default: a temporary folder, removed)
    #[arg(long, value_name = "DIR")]
    keep: Option<PathBuf>,
    /// The program and its arguments
    #[arg(last = true, required = true, num_args = 1.., value_name = "COMMAND")]
    command: Vec<String>,
}

/// The library `--preload` names: `embree3` is the Embree 3 shim built
/// beside this executable (`cargo build --release -p rsa_embree3`).
fn preload_library(name: &str) -> Result<PathBuf, Fail> {
    let path = if name == "embree3" {
        std::env::current_exe()
            .ok()
            .and_then(|e| e.parent().map(|d| d.join("librsa_embree3.so")))
            .unwrap_or_else(|| PathBuf::from("librsa_embree3.so"))
    } else {
        PathBuf::from(name)
    };
    if !path.is_file() {
        return Err(Fail::usage(format!(
            "--preload {name}: there is no '{}'{}",
            path.display(),
            if name == "embree3" {
                " (build it with `cargo build --release -p rsa_embree3`)"
            } else {
                ""
            }
        )));
    }
    // The dynamic loader wants an absolute path once the program changes
    // its directory.
    Ok(std::fs::canonicalize(&path).unwrap_or(path))
}

pub(crate) fn run(a: ProfileArgs) -> Result<(), Fail> {
    use rsa::profile::command::CommandRunner;

    use crate::progress;
    use rsa::report::profile::{comparison_text, profile_text};
    let cfg = Config {
        replays: a.replays as usize,
        replay_seconds: 0.0,
        replays_min: 1,
        repeat_seconds: 0.0,
        repeats: 1,
        repeats_min: 1,
        ..a.estimator.config()?
    };
    if let Some(p) = &a.json {
        check_writable(p)?;
    }
    let accels = match &a.accel {
        Some(s) => split_names(s),
        None => vec![String::new()],
    };
    let dir = WorkDir::new(a.keep.as_deref(), "profile")?;
    let mut runner = CommandRunner::new(&a.command, &dir.path)?;
    runner.keyed = a.keyed;
    runner.preload = a.preload.as_deref().map(preload_library).transpose()?;
    runner.cpu_time = !a.wall;
    let what = a.command.join(" ");
    let mut conditions = rsa::report::conditions::here(rsa::accel::bvh::Simd::best().name());
    let mut bar = progress::Bar::new((cfg.runs() * accels.len()) as u64);
    let profiles = rsa::profile::profile_interleaved(&mut runner, &accels, &cfg, &mut bar);
    bar.finish();
    let profiles = profiles.map_err(|e| Fail::failure(e.message))?;
    // The RSAs whose records gave the same answers share their replays:
    // one ideal RSA, one T_RSA_MIN and T_app for all of them.
    let answers: Vec<Option<Vec<u32>>> = accels
        .iter()
        .map(|a| {
            rsa::ideal::Trace::read(&runner.trace(a))
                .ok()
                .map(|t| t.ids)
        })
        .collect();
    let profiles = rsa::profile::shared::share_replays(&profiles, &accels, &answers);
    let mut out = String::new();
    for p in &profiles {
        out.push_str(&profile_text(p, &what));
        out.push('\n');
    }
    if profiles.len() > 1 {
        out.push_str(&comparison_text(&profiles, &what));
    }
    if let Some(p) = &a.json {
        conditions.load_average.end = rsa::report::conditions::load_average();
        conditions.procedure = rsa::report::conditions::Procedure {
            kind: "the profiled program (its command line)".into(),
            t_r: if a.wall {
                "wall-clock time".into()
            } else {
                "CPU time of the program, all its threads".into()
            },
            ..Default::default()
        };
        conditions.rsa_options = profiles.iter().map(|p| p.accel.clone()).collect();
        conditions.embree_versions = rsa::report::profile::embree_versions(&profiles);
        conditions.estimator = cfg.estimator();
        let json = rsa::report::profile::json(&profiles, &conditions);
        rsa::report::write_whole(p, json.as_bytes())?;
    }
    write_out(None, &out)
}
