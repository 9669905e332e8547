//! `rayshoot bench`: every RSA against Debian's Embree 3 on the same
//! rays, in interleaved rounds.

use std::path::PathBuf;

use clap::Args;

use rsa::error::Status;
use rsa::spd::tracer;

use crate::{check_writable, print_whole, Fail};

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// Scenes: built-in names (balls4, ...), NFF files, or folders of .nff files (default: the ten of Table 1)
    #[arg(long, value_name = "DIR|FILES|NAMES", num_args = 1..)]
    scenes: Option<Vec<String>>,
    /// Measure no SPD scene (the sweep alone)
    #[arg(long, conflicts_with = "scenes")]
    no_scenes: bool,
    /// RSAs besides Embree, comma separated, with options (default: every RSA but naive; naive too at --size 64 or less)
    #[arg(long, value_name = "NAMES", num_args = 1..)]
    accel: Option<Vec<String>>,
    /// Interleaved rounds; medians of this many (default 5; at least 5 unless --quick)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1000))]
    rounds: Option<u32>,
    /// Image size N of the ray lists: (N+1) x (N+1) eye rays (default 512; 32 with --quick)
    #[arg(long, value_name = "S",
          value_parser = clap::value_parser!(u32).range(1..=tracer::MAX_SIZE as i64))]
    size: Option<u32>,
    /// Run the triangle-mesh sweep (the default)
    #[arg(long, overrides_with = "no_sweep")]
    sweep: bool,
    /// Skip the triangle-mesh sweep
    #[arg(long, overrides_with = "sweep")]
    no_sweep: bool,
    /// Largest mesh of the sweep, in triangles (default 1000000; 20000 with --quick)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1000..=20_000_000))]
    sweep_max: Option<u64>,
    /// Meshes in the sweep, log spaced from about 1000 triangles (default 8; 4 with --quick)
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(2..=32))]
    sweep_points: Option<u32>,
    /// Rays per mesh of the sweep (default 200000; 20000 with --quick)
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u64).range(100..=100_000_000))]
    sweep_rays: Option<u64>,
    /// Also shoot each list from 2 threads at once (taking the queries from one queue) and compare the throughput with 1
    #[arg(long)]
    threads_check: bool,
    /// Write everything measured as JSON
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// A quick look: size 32, 3 rounds, sweep to 20000 triangles (each can still be set)
    #[arg(long)]
    quick: bool,
}

pub(crate) fn run(a: BenchArgs) -> Result<(), Fail> {
    use rsa::bench;
    let usage_or_failure = |e: rsa::Error| match e.status {
        Status::ErrUnknownAccel | Status::ErrInvalidArgument => Fail::usage(e.message),
        _ => Fail::failure(e.message),
    };
    let mut cfg = if a.quick {
        bench::Config::quick()
    } else {
        bench::Config::full()
    };
    cfg.command = std::env::args()
        .map(|s| {
            if s.contains(' ') || s.is_empty() {
                format!("'{s}'")
            } else {
                s
            }
        })
        .collect::<Vec<_>>()
        .join(" ");
    if let Some(v) = &a.scenes {
        cfg.scenes = bench::expand_scenes(v).map_err(usage_or_failure)?;
    }
    if a.no_scenes {
        cfg.scenes.clear();
    }
    if let Some(s) = a.size {
        cfg.size = s;
    }
    cfg.accels = match &a.accel {
        Some(v) => bench::split_accels(v),
        None => bench::default_accels(cfg.size),
    };
    if let Some(r) = a.rounds {
        cfg.rounds = r as usize;
    }
    if a.no_sweep {
        cfg.sweep = false;
    } else if a.sweep {
        cfg.sweep = true;
    }
    if let Some(m) = a.sweep_max {
        cfg.sweep_max = m;
    }
    if let Some(k) = a.sweep_points {
        cfg.sweep_points = k as usize;
    }
    if let Some(r) = a.sweep_rays {
        cfg.sweep_rays = r as usize;
    }
    cfg.threads_check = a.threads_check;
    if let Some(p) = &a.json {
        check_writable(p)?;
    }
    let report = bench::run(&cfg, &mut |m| eprintln!("{m}")).map_err(usage_or_failure)?;
    if let Some(p) = &a.json {
        rsa::report::write_whole(p, report.to_json().as_bytes())?;
    }
    print_whole(&bench::text::render(&report), "the tables")
}
