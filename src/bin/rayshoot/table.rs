//! `rayshoot table`: the paper's Table 1 by multiple run profiling of the
//! SPD testing procedure, per RSA.

use std::path::PathBuf;

use clap::Args;

use rsa::accel;
use rsa::profile::Config;
use rsa::profile::{Differences, Eq10};
use rsa::spd::tracer;

use crate::profiling::{split_names, EstimatorArgs, WorkDir};
use crate::{check_writable, write_out, Fail};

// The estimator's options come from `profile` with its words; `table`
// words four of them shorter, its own options saying the rest, and by
// default it runs on until the Theta split is within 2.5 % (for at most
// 4 s an RSA), where `profile` runs its rounds only.
#[derive(Args)]
#[command(
    mut_arg("runs", |a| a.help("Rounds of the four timed runs per scene and RSA (the fastest run of each kind counts; the rounds give the spread)")),
    mut_arg("k", |a| a.help("K of the T_R(K) runs")),
    mut_arg("check_k", |a| a.help("K2 of the two check runs")),
    mut_arg("r_corr", |a| a.help("Corrected measuring: r_corr_rep, r_corr_hit, r_corr_fail in (0, 1]")),
    mut_arg("precision", |a| a.default_value("0.025")),
    mut_arg("precision_seconds", |a| a.default_value("4")),
)]
pub(crate) struct TableArgs {
    /// Scenes: built-in names, NFF files, or folders of .nff files (default: the ten of Table 1, built in)
    #[arg(long, value_name = "DIR|FILES", num_args = 1..)]
    scenes: Option<Vec<String>>,
    /// RSAs, comma separated, with options (default: bvh,kdtree)
    #[arg(long, value_name = "NAMES")]
    accel: Option<String>,
    #[command(flatten)]
    estimator: EstimatorArgs,
    /// Image side N of the testing procedure: (N+1) x (N+1) eye rays (the SPD's is 512)
    #[arg(long, value_name = "N", default_value_t = 512,
          value_parser = clap::value_parser!(u32).range(1..=tracer::MAX_SIZE as i64))]
    size: u32,
    /// Output format
    #[arg(long, value_enum, default_value_t = TableFormat::Md)]
    format: TableFormat,
    /// Write the table to this file (default: standard output)
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    output: Option<PathBuf>,
    /// Also write the rows as JSON to this file, whatever --format says
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// The SVG chart of the Theta split (default: beside -o with .svg, else theta-split.svg)
    #[arg(long, value_name = "FILE.svg")]
    svg: Option<PathBuf>,
    /// At most this many triples of replay runs (T_R_MIN, T_R_MIN(K), T_R_MIN(K2)) per round
    #[arg(long, value_name = "M", default_value_t = 25,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    replays: u32,
    /// Repeat the replay triples of a round until they took this long (0: exactly --replays)
    #[arg(long, value_name = "SECONDS", default_value_t = 0.5)]
    replay_seconds: f64,
    /// At least this many replay triples per round
    #[arg(long, value_name = "M", default_value_t = 1,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    replays_min: u32,
    /// Repeat each of T_R, T_R(K), T_R(K2) in a round until it took this long (0: once)
    #[arg(long, value_name = "SECONDS", default_value_t = 0.4)]
    repeat_seconds: f64,
    /// At most this many runs of each of T_R, T_R(K), T_R(K2) per round
    #[arg(long, value_name = "R", default_value_t = 4,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeats: u32,
    /// At least this many runs of each of T_R, T_R(K), T_R(K2) per round
    #[arg(long, value_name = "R", default_value_t = 2,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    repeats_min: u32,
    /// T_R as wall-clock time (default: the CPU time of the tracing thread)
    #[arg(long)]
    wall: bool,
    /// Skip the direct measure of the replay machinery on each scene
    #[arg(long)]
    no_replay_cost: bool,
    /// Make every round's runs in this process (default: each round's timed runs in a fresh process of their own, so that the rounds, and the intervals, sample how much the same run's time moves from one process to the next)
    #[arg(long)]
    in_process: bool,
    /// The paper's own estimator: the differences between run kinds from the run times, with K = 2 for T_R(K) and for the ideal RSA's T_R_MIN(K), and the plain eq. 10
    #[arg(long, conflicts_with_all = ["differences", "eq10", "k", "k_min"])]
    paper: bool,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TableFormat {
    Md,
    Csv,
    Latex,
    Json,
}

/// The machine's 1-minute load average, for the record of a measurement.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(String::from))
        .unwrap_or_else(|| "unknown".into())
}

/// The section-7 comparison of a table's RSAs (the first is the
/// baseline), to end its Markdown; nothing for one RSA.
fn section7(path: &std::path::Path, json: &str) -> Result<String, Fail> {
    use rsa::compare::{self, format, load};
    let input = load::parse(&path.display().to_string(), json)?;
    let mut rsas: Vec<&str> = input.entries.iter().map(|e| e.rsa.as_str()).collect();
    rsas.dedup();
    if rsas.len() < 2 {
        return Ok(String::new());
    }
    let inputs = [input];
    let c = compare::compare(&inputs, None).map_err(|e| Fail::failure(e.message))?;
    Ok(format!("\n{}", format::markdown(&inputs, &c)))
}

pub(crate) fn run(a: TableArgs) -> Result<(), Fail> {
    use crate::progress;
    use rsa::profile::table::{self, TableConfig};
    let scenes = match &a.scenes {
        Some(v) => table::expand_scenes(v)?,
        None => table::table1_scenes(),
    };
    let accels = match &a.accel {
        Some(s) => split_names(s),
        None => table::DEFAULT_ACCELS
            .iter()
            .map(|s| s.to_string())
            .collect(),
    };
    for accel in &accels {
        let name = accel.split([':', ';']).next().unwrap_or(accel);
        accel::find(name).map_err(|e| Fail::usage(e.message))?;
    }
    let json_path = a.json.clone().unwrap_or_else(|| match &a.output {
        Some(o) => o.with_extension("json"),
        None => PathBuf::from("table.json"),
    });
    for p in a.output.iter().chain(&a.svg).chain([&json_path]) {
        check_writable(p)?;
    }
    let dir = WorkDir::new(None, "table")?;
    let mut profile = Config {
        replays: a.replays as usize,
        replay_seconds: a.replay_seconds,
        replays_min: a.replays_min as usize,
        repeat_seconds: a.repeat_seconds,
        repeats: a.repeats as usize,
        repeats_min: a.repeats_min as usize,
        ..a.estimator.config()?
    };
    if a.paper {
        profile.differences = Differences::Run;
        profile.eq10 = Eq10::Plain;
        profile.k = 2;
        profile.k_min = 2;
    }
    let cfg = TableConfig {
        scenes,
        accels,
        profile,
        tracer: tracer::Options::with_size(a.size),
        cpu_time: !a.wall,
        dir: dir.path.clone(),
        replay_cost: !a.no_replay_cost,
        worker: if a.in_process {
            None
        } else {
            let program = std::env::current_exe().map_err(|e| {
                Fail::failure(format!(
                    "cannot find this program to start its workers: {e}"
                ))
            })?;
            Some(table::WorkerCommand {
                program,
                args: vec!["table-worker".into()],
            })
        },
    };
    let total = cfg.scenes.len() * cfg.accels.len() * cfg.profile.runs();
    let mut bar = progress::Bar::new(total as u64);
    let started = std::time::Instant::now();
    let load_before = load_average();
    let mut conditions = rsa::report::conditions::here(rsa::accel::bvh::Simd::best().name());
    let rows = table::run(&cfg, &mut bar);
    bar.finish();
    let rows = rows.map_err(|e| Fail::failure(e.message))?;
    conditions.load_average.end = rsa::report::conditions::load_average();
    conditions.procedure = rsa::report::conditions::Procedure {
        kind: if a.in_process {
            "the SPD testing procedure, in this process".into()
        } else {
            "the SPD testing procedure, the record runs in this process, each round's timed runs in a worker process of its own".into()
        },
        scenes: table::scene_ids(&cfg.scenes)?,
        image_size: Some(cfg.tracer.size),
        max_depth: Some(cfg.tracer.max_depth),
        threads: Some(cfg.tracer.threads),
        t_r: if a.wall {
            "wall-clock time".into()
        } else {
            "CPU time of the tracing thread".into()
        },
    };
    for r in &rows {
        if !conditions.rsa_options.contains(&r.rsa) {
            conditions.rsa_options.push(r.rsa.clone());
        }
    }
    conditions.embree_versions =
        rsa::report::profile::embree_versions(rows.iter().map(|r| &r.profile));
    conditions.estimator = cfg.profile.estimator();
    let cmd = std::env::args().collect::<Vec<_>>().join(" ");
    let line = format!(
        "`{cmd}`: {} scenes x {} RSAs, SPD procedure at {s} x {s} pixels on 1 thread, T_R as {}; {}record + {} rounds of T_R, T_R(K), T_R(K2) (each run {} to {} times, for {} s) and {} to {} triples of T_R_MIN, T_R_MIN(K), T_R_MIN(K2) (for {} s), the fastest of each kind in a round, medians over rounds (K = {}, the replays' K = {}, K2 = {}); {:.0} s; load average {} before, {} after",
        cfg.scenes.len(),
        cfg.accels.len(),
        if a.wall { "wall-clock time" } else { "CPU time of the tracing thread" },
        if a.in_process { "" } else { "each round's timed runs in a process of its own; " },
        cfg.profile.rounds,
        cfg.profile.repeats_min.min(cfg.profile.repeats),
        cfg.profile.repeats,
        cfg.profile.repeat_seconds,
        cfg.profile.replays_min.min(cfg.profile.replays),
        cfg.profile.replays,
        cfg.profile.replay_seconds,
        cfg.profile.k,
        cfg.profile.k_min,
        cfg.profile.check_k,
        started.elapsed().as_secs_f64(),
        load_before,
        load_average(),
        s = a.size
    );
    let json = rsa::report::table::json(&rows, &conditions);
    let mut text = match a.format {
        TableFormat::Md => rsa::report::table::markdown(&rows, &line),
        TableFormat::Csv => rsa::report::table::csv(&rows)?,
        TableFormat::Latex => rsa::report::table::latex(&rows),
        TableFormat::Json => json.clone(),
    };
    if a.format == TableFormat::Md {
        text.push_str(&section7(&json_path, &json)?);
    }
    let svg_path = a.svg.clone().unwrap_or_else(|| match &a.output {
        Some(o) => o.with_extension("svg"),
        None => PathBuf::from("theta-split.svg"),
    });
    rsa::report::write_whole(&json_path, json.as_bytes())?;
    eprintln!(
        "rayshoot: the rows and their conditions are in {} (`rayshoot compare {}` reads them)",
        json_path.display(),
        json_path.display()
    );
    let svg = rsa::report::chart::chart_svg(&rows)?;
    rsa::report::write_whole(&svg_path, svg.as_bytes())?;
    write_out(a.output.as_deref(), &text)?;
    eprintln!(
        "rayshoot: the chart of the Theta split is in {}",
        svg_path.display()
    );
    Ok(())
}

/// `rayshoot table-worker`: serve one table's runs on standard input and
/// output.
pub(crate) fn worker() -> Result<(), Fail> {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    rsa::profile::worker::serve(stdin.lock(), stdout.lock())?;
    Ok(())
}
