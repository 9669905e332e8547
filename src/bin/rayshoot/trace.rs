//! `rayshoot trace`: the SPD testing procedure run once, and its
//! single-run report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;

use rsa::error::Status;
use rsa::report::Output;
use rsa::run::Accel;
use rsa::spd::nff::NffScene;
use rsa::spd::{load, tracer};

use crate::{check_writable, print_whole, Fail};

#[derive(Args)]
pub(crate) struct TraceArgs {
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

pub(crate) fn run(a: TraceArgs) -> Result<(), Fail> {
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
    print_whole(&text, "the report")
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
