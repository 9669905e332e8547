//! `rayshoot`: the command line of the library.
//!
//! - `rayshoot trace SCENE`: run the SPD testing procedure once and print
//!   the single-run report (the minimum testing output and Havran's ray
//!   invariants).
//! - `rayshoot spd NAME SIZE`: write a generated SPD scene as NFF.
//! - `rayshoot accels`: list the ray shooting algorithms.
//! - `rayshoot bench`: every RSA against Debian's Embree 3 on the same rays,
//!   in interleaved rounds; prints medians, spreads and ratios.
//!
//! Errors print `rayshoot: <message>` on stderr and exit with 2 for bad
//! usage, 1 for a failure.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use rsa::accel;
use rsa::error::Status;
use rsa::report::Output;
use rsa::run::Accel;
use rsa::spd::nff::{self, NffScene};
use rsa::spd::{generate, load, tracer};

#[derive(Parser)]
#[command(
    name = "rayshoot",
    version,
    about = "Ray shooting algorithms measured with Havran & Purgathofer's comparison methodology",
    propagate_version = true
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the SPD testing procedure once on a scene and print the single-run report
    Trace(TraceArgs),
    /// Write a generated SPD scene as NFF
    Spd(SpdArgs),
    /// List the known ray shooting algorithms
    Accels,
    /// Benchmark every RSA against Debian's Embree 3 on the same rays (ratios, not a timed test)
    Bench(BenchArgs),
    /// Multiple run profiling of any program that uses librsa: the thirteen parameters, the costs, the checks
    Profile(ProfileArgs),
    /// The paper's Table 1 by multiple run profiling of the SPD testing procedure, per RSA
    Table(TableArgs),
    /// Section 7 of the paper over saved outputs of `table --json` and `profile --json`: the measures per scene, their ratios to a baseline RSA, statistics over the scenes
    Compare(CompareArgs),
}

#[derive(Args)]
struct CompareArgs {
    /// Outputs of `rayshoot table --json` or `rayshoot profile --json`
    #[arg(required = true, num_args = 1.., value_name = "FILES")]
    files: Vec<PathBuf>,
    /// The RSA the ratios are to (default: the first RSA of the first input)
    #[arg(long, value_name = "RSA")]
    baseline: Option<String>,
    /// Output format
    #[arg(long, value_enum, default_value_t = CompareFormat::Md)]
    format: CompareFormat,
    /// Write the comparison to this file (default: standard output)
    #[arg(short = 'o', long = "output", value_name = "FILE")]
    output: Option<PathBuf>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum CompareFormat {
    Md,
    Csv,
    Latex,
    Json,
    /// One self-contained page: the Markdown's content with a chart per measure
    Html,
}

fn compare(a: CompareArgs) -> Result<(), Fail> {
    use rsa::compare::{self, format, load};
    if let Some(p) = &a.output {
        check_writable(p)?;
    }
    let inputs = a
        .files
        .iter()
        .map(|f| load::load(f))
        .collect::<Result<Vec<_>, _>>()?;
    let c = compare::compare(&inputs, a.baseline.as_deref()).map_err(|e| Fail::usage(e.message))?;
    for d in &c.disagreements {
        eprintln!(
            "rayshoot: DISAGREEMENT: {} on {}: {} differs between inputs {} and {} ({:?} and {:?}); Sigma and Delta must not depend on the machine",
            d.rsa, d.scene, d.key, d.inputs[0] + 1, d.inputs[1] + 1, d.values[0], d.values[1]
        );
    }
    for (scene, series) in &c.missing {
        eprintln!("rayshoot: missing: {series} on {scene}");
    }
    let text = match a.format {
        CompareFormat::Md => format::markdown(&inputs, &c),
        CompareFormat::Csv => format::csv(&c)?,
        CompareFormat::Latex => format::latex(&c),
        CompareFormat::Json => format::json(&inputs, &c),
        CompareFormat::Html => rsa::compare::html::html(&inputs, &c)?,
    };
    write_out(a.output.as_deref(), &text)
}

#[derive(Args)]
struct BenchArgs {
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

#[derive(Args)]
struct TraceArgs {
    /// An NFF file, or a built-in scene name such as balls4 or teapot12
    scene: String,
    /// The RSA with its options, e.g. grid or "grid:resolution=2" (default: $RSA_ACCEL, else the fastest)
    #[arg(long, value_name = "NAME")]
    accel: Option<String>,
    /// Image side N: (N+1) x (N+1) corner eye rays for an N x N image
    #[arg(long, value_name = "N", default_value_t = 512,
          value_parser = clap::value_parser!(u32).range(1..=tracer::MAX_SIZE as i64))]
    size: u32,
    /// Tracing threads (default: the available cores); results do not depend on it
    #[arg(long, value_name = "T", value_parser = clap::value_parser!(u32).range(1..=4096))]
    threads: Option<u32>,
    /// Maximum depth of the ray tree, the eye ray being 1 (the SPD's is 5)
    #[arg(long, value_name = "D", default_value_t = tracer::MAX_DEPTH,
          value_parser = clap::value_parser!(u32).range(1..=64))]
    depth: u32,
    /// Offset of spawned rays off their surface, relative to the scene diagonal
    #[arg(long, value_name = "REL", default_value_t = tracer::EPSILON)]
    epsilon: f64,
    /// Write the image as binary PPM (P6)
    #[arg(short = 'o', long = "output", value_name = "IMAGE.ppm")]
    output: Option<PathBuf>,
    /// Write the report and the ray statistics as JSON
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct SpdArgs {
    /// Scene type: balls, gears, jacks, lattice, mount, rings, sombrero, teapot, tetra or tree
    name: String,
    /// Size factor (Table 1: balls 4, gears 4, jacks 4, lattice 12, mount 6, rings 7, sombrero 2, teapot 12, tetra 6, tree 11)
    size: u32,
    /// Output file (default: standard output)
    #[arg(short = 'o', long = "output", value_name = "FILE.nff")]
    output: Option<PathBuf>,
}

/// A failure, with the exit code it gives.
struct Fail {
    code: u8,
    message: String,
}

impl Fail {
    fn usage(message: impl Into<String>) -> Fail {
        Fail {
            code: 2,
            message: message.into(),
        }
    }
    fn failure(message: impl Into<String>) -> Fail {
        Fail {
            code: 1,
            message: message.into(),
        }
    }
}

impl From<rsa::Error> for Fail {
    fn from(e: rsa::Error) -> Fail {
        Fail::failure(e.message)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let code = if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                    2
                } else {
                    0
                };
                let _ = e.print();
                return ExitCode::from(code);
            }
            let text = e.render().to_string();
            let text = text.strip_prefix("error: ").unwrap_or(&text);
            eprint!("rayshoot: {text}");
            if !text.ends_with('\n') {
                eprintln!();
            }
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Trace(a) => trace(a),
        Command::Spd(a) => spd(a),
        Command::Accels => accels(),
        Command::Bench(a) => bench(a),
        Command::Profile(a) => profile(a),
        Command::Table(a) => table(a),
        Command::Compare(a) => compare(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("rayshoot: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

// ---------------------------------------------------------------------------
// trace

/// The scene and the name it is reported under: a file is named by its
/// stem, a built-in scene by its name, so that `balls4` and `balls4.nff`
/// give the same report (`load` reads a built-in scene back from the NFF
/// text it writes, so it is the same scene as its file, bit for bit).
fn open_scene(name: &str) -> Result<(String, NffScene), Fail> {
    let scene = load::load(name).map_err(|e| match e.status {
        rsa::Status::ErrInvalidArgument => Fail::usage(e.message),
        _ => Fail::failure(e.message),
    })?;
    let path = Path::new(name);
    let label = match path.file_stem() {
        Some(stem) if path.exists() => stem.to_string_lossy().into_owned(),
        _ => name.to_string(),
    };
    Ok((label, scene))
}

fn trace(a: TraceArgs) -> Result<(), Fail> {
    if !(a.epsilon >= 0.0 && a.epsilon < 1.0) {
        return Err(Fail::usage(format!(
            "--epsilon {}: expected a number in [0, 1)",
            a.epsilon
        )));
    }
    let threads = match a.threads {
        Some(t) => t as usize,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    for p in a.output.iter().chain(&a.json) {
        check_writable(p)?;
    }
    let (name, nff) = open_scene(&a.scene)?;
    if nff.view.is_none() {
        return Err(Fail::failure(format!(
            "{}: the scene has no view ('v' entity), nothing to trace",
            a.scene
        )));
    }
    let scene = load::to_scene(&nff)?;
    let accel = Accel::build(&scene, a.accel.as_deref()).map_err(|e| match e.status {
        Status::ErrUnknownAccel | Status::ErrInvalidArgument => Fail::usage(e.message),
        _ => Fail::failure(e.message),
    })?;
    let opts = tracer::Options {
        size: a.size,
        threads,
        max_depth: a.depth,
        epsilon: a.epsilon,
    };
    let run = tracer::render(&nff, &accel, &opts)?;
    // A record run's trace is whole before anything is reported.
    accel.close_trace()?;
    let out = accel.output();
    let facts = accel.mode_facts();
    // RSA_REPORT (or `report=`) as a C program gets it.
    accel.write_report()?;

    if let Some(p) = &a.output {
        run.image.write_ppm(p)?;
    }
    if let Some(p) = &a.json {
        let json = report_json(&name, &nff, &opts, &run, &out, facts.clone());
        rsa::report::write_whole(p, json.as_bytes())?;
    }
    let mut text = report_text(&name, &nff, &opts, &run, &out);
    text.push_str(&mode_text(&facts));
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|_| stdout.flush())
        .map_err(|e| Fail::failure(format!("cannot write the report: {e}")))?;
    Ok(())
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

/// Fails early, before a long run, when `path` cannot be created because
/// its folder does not exist, or would not be replaced because it is not
/// a regular file (a device, a FIFO, a directory).
fn check_writable(path: &Path) -> Result<(), Fail> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => Err(Fail::failure(format!(
            "cannot write '{}': there is no folder '{}'",
            path.display(),
            dir.display()
        ))),
        _ => match rsa::files::write_target(path) {
            Ok(_) => Ok(()),
            Err(e) => Err(Fail::failure(format!(
                "cannot write '{}': {e}",
                path.display()
            ))),
        },
    }
}

fn f(x: f64) -> String {
    if x.is_nan() {
        "n/a".into()
    } else {
        format!("{x:.4}")
    }
}

/// The single-run report as an aligned text block. Lines that carry times
/// start with `T_`.
fn report_text(
    name: &str,
    nff: &NffScene,
    opts: &tracer::Options,
    run: &tracer::Render,
    out: &Output,
) -> String {
    let c = nff.counts();
    let n = opts.size;
    let q = &out.queries;
    let rows: Vec<(&str, String)> = vec![
        ("scene", name.to_string()),
        (
            "N_OBJ",
            format!(
                "{}  ({} s, {} c, {} p, {} pp; {} lights); n_degenerate {} (zero area, never hit)",
                out.n_obj,
                c.spheres,
                c.cones,
                c.polygons,
                c.patches,
                nff.lights.len(),
                out.n_degenerate
            ),
        ),
        ("accel", out.accel.clone()),
        (
            "procedure",
            format!(
                "{n} x {n} pixels, {} x {} eye rays, depth {}, offset {:.3e}",
                n + 1,
                n + 1,
                opts.max_depth,
                run.epsilon
            ),
        ),
        (
            "Sigma",
            format!(
                "N_G {}  N_E {}  N_EE {}  N_ER {}",
                out.n_g, out.n_e, out.n_ee, out.n_er
            ),
        ),
        (
            "Delta",
            format!(
                "r_ITM {}  N_TS {}  N_ETS {}  N_EETS {}",
                f(out.r_itm),
                f(out.n_ts),
                f(out.n_ets),
                f(out.n_eets)
            ),
        ),
        ("T_B", format!("{:.6} s", out.t_b)),
        ("T_R", format!("{:.6} s", out.t_r)),
        (
            "T_inside",
            format!(
                "{:.6} s (in the library answering queries, summed over threads)",
                out.t_inside
            ),
        ),
        (
            "N_rays",
            format!("{}  (invalid {})", out.n_rays, out.n_invalid),
        ),
        ("r_SI", f(out.r_si)),
        (
            "tests/query",
            format!(
                "succ {}  fail {}  (total succ {}, fail {})",
                f(out.it_succ_per_query),
                f(out.it_fail_per_query),
                out.n_it_succ,
                out.n_it_fail
            ),
        ),
        (
            "closest",
            format!("{} queries, {} hits", q.closest.queries, q.closest.hits),
        ),
        (
            "any",
            format!("{} queries, {} hits", q.any.queries, q.any.hits),
        ),
    ];
    let mut s = String::new();
    for (k, v) in rows {
        s.push_str(&format!("{k:<12} {v}\n"));
    }
    s.push_str("ray statistics (Havran's invariants)\n");
    s.push_str(&run.stats.to_text("  "));
    s
}

/// The facts of a record, replay or verify run, a line each (nothing in
/// the normal mode).
fn mode_text(facts: &serde_json::Map<String, serde_json::Value>) -> String {
    let mut o = String::new();
    for key in [
        "trace",
        "trace_accel",
        "trace_queries",
        "trace_threads",
        "replay",
        "replay_keyed_because",
        "replay_answered",
        "compared",
        "differences",
        "ties",
        "unmatched",
        "diverged_at",
        "error",
    ] {
        if let Some(v) = facts.get(key) {
            let _ = writeln!(o, "{key:<21}{v}");
        }
    }
    o
}

fn report_json(
    name: &str,
    nff: &NffScene,
    opts: &tracer::Options,
    run: &tracer::Render,
    out: &Output,
    facts: serde_json::Map<String, serde_json::Value>,
) -> String {
    let mut v = serde_json::to_value(out).unwrap_or(serde_json::Value::Null);
    if let serde_json::Value::Object(m) = &mut v {
        m.extend(facts);
        m.insert("scene".into(), name.into());
        m.insert(
            "procedure".into(),
            serde_json::json!({
                "size": opts.size,
                "eye_rays_per_side": opts.size + 1,
                "max_depth": opts.max_depth,
                "epsilon_relative": opts.epsilon,
                "epsilon": run.epsilon,
                "threads": opts.threads,
                "lights": nff.lights.len(),
            }),
        );
        m.insert("ray_stats".into(), run.stats.to_json());
    }
    serde_json::to_string_pretty(&v).unwrap_or_default()
}

// ---------------------------------------------------------------------------
// spd

fn spd(a: SpdArgs) -> Result<(), Fail> {
    let scene = generate::generate(&a.name, a.size).map_err(Fail::usage)?;
    match &a.output {
        Some(p) => nff::write_to(&scene, p).map_err(|e| Fail::failure(e.to_string())),
        None => {
            let text = nff::write(&scene);
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .and_then(|_| stdout.flush())
                .map_err(|e| Fail::failure(format!("cannot write the scene: {e}")))
        }
    }
}

// ---------------------------------------------------------------------------
// accels

fn accels() -> Result<(), Fail> {
    let entries = accel::registry();
    let width = entries.iter().map(|e| e.name.len()).max().unwrap_or(0);
    let mut s = String::new();
    for e in entries {
        let default = if e.name == accel::DEFAULT {
            " (default)"
        } else {
            ""
        };
        s.push_str(&format!("{:<width$}  {}{default}\n", e.name, e.about));
    }
    print!("{s}");
    Ok(())
}

// ---------------------------------------------------------------------------
// bench

fn bench(a: BenchArgs) -> Result<(), Fail> {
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
    let text = bench::text::render(&report);
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|_| stdout.flush())
        .map_err(|e| Fail::failure(format!("cannot write the tables: {e}")))
}

// ---------------------------------------------------------------------------
// profile and table: multiple run profiling (src/profile)

#[derive(Args)]
struct ProfileArgs {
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
    /// RSAs to profile, comma separated, each set as RSA_ACCEL (default: the program's own choice)
    #[arg(long, value_name = "NAMES")]
    accel: Option<String>,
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

#[derive(Args)]
struct TableArgs {
    /// Scenes: built-in names, NFF files, or folders of .nff files (default: the ten of Table 1, built in)
    #[arg(long, value_name = "DIR|FILES", num_args = 1..)]
    scenes: Option<Vec<String>>,
    /// RSAs, comma separated, with options (default: bvh,kdtree)
    #[arg(long, value_name = "NAMES")]
    accel: Option<String>,
    /// Rounds of the four timed runs per scene and RSA (the fastest run of each kind counts; the rounds give the spread)
    #[arg(long, value_name = "N", default_value_t = 5,
          value_parser = clap::value_parser!(u32).range(1..=1000))]
    runs: u32,
    /// K of the T_R(K) runs
    #[arg(long, value_name = "K", default_value_t = 2,
          value_parser = clap::value_parser!(u32).range(2..=1000))]
    k: u32,
    /// K of the T_R_MIN(K) runs, the ideal RSA's (eq. 9): their difference from T_R_MIN is K - 1 successful tests per hit, the smallest of the method
    #[arg(long = "k-min", value_name = "K", default_value_t = rsa::profile::DEFAULT_K_MIN,
          value_parser = clap::value_parser!(u32).range(2..=1000))]
    k_min: u32,
    /// K2 of the two check runs
    #[arg(long = "check-k", value_name = "K2", default_value_t = 3,
          value_parser = clap::value_parser!(u32).range(2..=1000))]
    check_k: u32,
    /// Corrected measuring: r_corr_rep, r_corr_hit, r_corr_fail in (0, 1]
    #[arg(long = "r-corr", value_name = "REP,HIT,FAIL")]
    r_corr: Option<String>,
    /// Where the differences between run kinds (T_R(K) - T_R, T_R_MIN(K) - T_R_MIN, T_R - T_R_MIN) are measured: `library` (the in-library clock, which leaves the program's own noise out) or `run` (the run times, as in the paper)
    #[arg(long, value_enum, value_name = "WHERE", default_value_t = DiffArg::Library)]
    differences: DiffArg,
    /// T_app by `corrected` eq. 10 (less the ideal RSA's machinery: its runs' time inside the library beyond its tests) or by the `plain` eq. 10 of the paper; both are reported
    #[arg(long, value_enum, value_name = "WHICH", default_value_t = Eq10Arg::Corrected)]
    eq10: Eq10Arg,
    /// After the rounds, more runs (replays or T_R runs, whichever part is less certain) until half the 90 % bootstrap interval of Theta_IT+Theta_TS is at most this share of it (0: none)
    #[arg(long, value_name = "SHARE", default_value_t = 0.025)]
    precision: f64,
    /// At most this many seconds of such runs per RSA
    #[arg(long, value_name = "SECONDS", default_value_t = 4.0)]
    precision_seconds: f64,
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
    /// The paper's own estimator: the differences between run kinds from the run times, with K = 2 for T_R(K) and for the ideal RSA's T_R_MIN(K), and the plain eq. 10
    #[arg(long, conflicts_with_all = ["differences", "eq10", "k", "k_min"])]
    paper: bool,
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

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TableFormat {
    Md,
    Csv,
    Latex,
    Json,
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

fn split_names(text: &str) -> Vec<String> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

/// A folder for the runs' files: `keep`, or a fresh one under the
/// system's temporary folder (removed when dropped).
struct WorkDir {
    path: PathBuf,
    remove: bool,
}

impl WorkDir {
    fn new(keep: Option<&Path>, what: &str) -> Result<WorkDir, Fail> {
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

fn write_out(path: Option<&Path>, text: &str) -> Result<(), Fail> {
    match path {
        Some(p) => Ok(rsa::report::write_whole(p, text.as_bytes())?),
        None => {
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .and_then(|_| stdout.flush())
                .map_err(|e| Fail::failure(format!("cannot write the output: {e}")))
        }
    }
}

/// The machine's 1-minute load average, for the record of a measurement.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(String::from))
        .unwrap_or_else(|| "unknown".into())
}

fn profile(a: ProfileArgs) -> Result<(), Fail> {
    use rsa::profile::{command::CommandRunner, text, Config};
    use rsa::report::profile::{comparison_text, profile_text};
    let cfg = Config {
        rounds: a.runs as usize,
        k: a.k,
        k_min: a.k_min,
        check_k: a.check_k,
        corrections: parse_corrections(a.r_corr.as_deref())?,
        replays: a.replays as usize,
        replay_seconds: 0.0,
        replays_min: 1,
        repeat_seconds: 0.0,
        repeats: 1,
        repeats_min: 1,
        differences: a.differences.into(),
        eq10: a.eq10.into(),
        precision: a.precision,
        precision_seconds: a.precision_seconds,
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
    let mut bar = text::Bar::new((cfg.runs() * accels.len()) as u64);
    let mut profiles = Vec::new();
    for accel in &accels {
        let p = rsa::profile::profile(&mut runner, accel, &cfg, &mut bar).map_err(|e| {
            bar.finish();
            Fail::failure(if accel.is_empty() {
                e.message
            } else {
                format!("{accel}: {}", e.message)
            })
        })?;
        profiles.push(p);
    }
    bar.finish();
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

fn table(a: TableArgs) -> Result<(), Fail> {
    use rsa::profile::table::{self, TableConfig};
    use rsa::profile::{text, Config};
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
    let (differences, eq10, k, k_min) = if a.paper {
        use rsa::profile::{Differences, Eq10};
        (Differences::Run, Eq10::Plain, 2, 2)
    } else {
        (a.differences.into(), a.eq10.into(), a.k, a.k_min)
    };
    let dir = WorkDir::new(None, "table")?;
    let cfg = TableConfig {
        scenes,
        accels,
        profile: Config {
            rounds: a.runs as usize,
            k,
            k_min,
            check_k: a.check_k,
            corrections: parse_corrections(a.r_corr.as_deref())?,
            replays: a.replays as usize,
            replay_seconds: a.replay_seconds,
            replays_min: a.replays_min as usize,
            repeat_seconds: a.repeat_seconds,
            repeats: a.repeats as usize,
            repeats_min: a.repeats_min as usize,
            differences,
            eq10,
            precision: a.precision,
            precision_seconds: a.precision_seconds,
        },
        tracer: tracer::Options::with_size(a.size),
        cpu_time: !a.wall,
        dir: dir.path.clone(),
        replay_cost: !a.no_replay_cost,
    };
    let total = cfg.scenes.len() * cfg.accels.len() * cfg.profile.runs();
    let mut bar = text::Bar::new(total as u64);
    let started = std::time::Instant::now();
    let load_before = load_average();
    let mut conditions = rsa::report::conditions::here(rsa::accel::bvh::Simd::best().name());
    let rows = table::run(&cfg, &mut bar);
    bar.finish();
    let rows = rows.map_err(|e| Fail::failure(e.message))?;
    conditions.load_average.end = rsa::report::conditions::load_average();
    conditions.procedure = rsa::report::conditions::Procedure {
        kind: "the SPD testing procedure, in this process".into(),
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
        "`{cmd}`: {} scenes x {} RSAs, SPD procedure at {s} x {s} pixels on 1 thread, T_R as {}; record + {} rounds of T_R, T_R(K), T_R(K2) (each run {} to {} times, for {} s) and {} to {} triples of T_R_MIN, T_R_MIN(K), T_R_MIN(K2) (for {} s), the fastest of each kind in a round, medians over rounds (K = {}, the replays' K = {}, K2 = {}); {:.0} s; load average {} before, {} after",
        cfg.scenes.len(),
        cfg.accels.len(),
        if a.wall { "wall-clock time" } else { "CPU time of the tracing thread" },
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
