//! `rayshoot bench`: every RSA against Debian's Embree 3 on the same rays
//! in the same process. A benchmark, not a timed test: it measures and
//! prints ratios, it asserts nothing about speed.
//!
//! - [`rays`]: the ray lists (the SPD testing procedure's queries, or
//!   camera and random rays for the sweep), generated once, kept in memory.
//! - [`shoot`]: the timed loop, through an [`Accel`] or straight Embree,
//!   and the ratios timed chunk by chunk (counting on / off, two threads
//!   / one).
//! - [`ceiling`]: what two threads get from the machine at all (a pointer
//!   chase and arithmetic, no ray shooting).
//! - [`check`]: every answer against Embree's before anything is timed.
//! - [`timing`]: the clock, medians with min-max, the interleaved order.
//! - [`measure`]: builds, checks and interleaved rounds on one list.
//! - [`sweep`]: the teapot triangle meshes from ~1k to ~1M triangles;
//!   [`fit`]: alpha of T ~ N^alpha.
//! - [`targets`]: the summary per RSA and the issue's targets.
//! - [`report`], [`text`], [`table`], [`machine`]: what is printed and
//!   written, and how.
//!
//! ```no_run
//! let mut cfg = rsa::bench::Config::quick();
//! cfg.scenes = vec!["balls1".into()];
//! let report = rsa::bench::run(&cfg, &mut |m| eprintln!("{m}")).unwrap();
//! print!("{}", rsa::bench::text::render(&report));
//! ```
//!
//! [`Accel`]: crate::run::Accel

pub mod ceiling;
pub mod check;
pub mod fit;
pub mod machine;
pub mod measure;
pub mod rays;
pub mod report;
pub mod shoot;
pub mod sweep;
pub mod table;
pub mod targets;
pub mod text;
pub mod timing;

use std::path::Path;
use std::time::Instant;

use crate::accel;
use crate::error::{Error, Result, Status};
use crate::run::Accel;
use crate::spd::{generate, load, tracer};

use self::measure::{measure, Plan, Subject};
use self::rays::RayList;
use self::report::{
    EmbreeInfo, EmbreeLayout, Kinds, Report, SceneResult, Settings, Sweep, SweepPoint,
};

/// Embree as the reference of every ratio: its own triangles, one build
/// thread.
pub const REFERENCE: &str = "embree:geometry=native,threads=1";
/// Rounds below this need `quick`.
pub const MIN_ROUNDS: usize = 5;

/// What to run.
#[derive(Debug, Clone)]
pub struct Config {
    /// Built-in scene names or NFF files (see [`expand_scenes`]).
    pub scenes: Vec<String>,
    /// Accelerator strings of the RSAs besides Embree.
    pub accels: Vec<String>,
    pub rounds: usize,
    /// Image size of the ray lists.
    pub size: u32,
    pub sweep: bool,
    pub sweep_min: u64,
    pub sweep_max: u64,
    pub sweep_points: usize,
    pub sweep_rays: usize,
    /// Also shoot from two threads at once.
    pub threads_check: bool,
    /// Also time with counting on.
    pub counting: bool,
    pub quick: bool,
    /// The command line, for the header.
    pub command: String,
}

impl Config {
    /// The full run: the ten Table 1 scenes at 512, 5 rounds, the sweep to
    /// a million triangles.
    pub fn full() -> Config {
        Config {
            scenes: generate::TABLE1.iter().map(|s| s.to_string()).collect(),
            accels: default_accels(512),
            rounds: MIN_ROUNDS,
            size: 512,
            sweep: true,
            sweep_min: 1_000,
            sweep_max: 1_000_000,
            sweep_points: 8,
            sweep_rays: 200_000,
            threads_check: false,
            counting: true,
            quick: false,
            command: "rayshoot bench".into(),
        }
    }

    /// A quick look: size 32, 3 rounds, a sweep to 20,000 triangles.
    pub fn quick() -> Config {
        Config {
            accels: default_accels(32),
            rounds: 3,
            size: 32,
            sweep_max: 20_000,
            sweep_points: 4,
            sweep_rays: 20_000,
            quick: true,
            command: "rayshoot bench --quick".into(),
            ..Config::full()
        }
    }

    fn validate(&self) -> Result<()> {
        if self.rounds == 0 || (self.rounds < MIN_ROUNDS && !self.quick) {
            return Err(Error::invalid(format!(
                "--rounds {}: at least {MIN_ROUNDS} (or --quick for fewer, at least 1)",
                self.rounds
            )));
        }
        if self.size == 0 || self.size > tracer::MAX_SIZE {
            return Err(Error::invalid(format!(
                "--size {}: expected 1 to {}",
                self.size,
                tracer::MAX_SIZE
            )));
        }
        if self.scenes.is_empty() && !self.sweep {
            return Err(Error::invalid("no scenes and no sweep: nothing to measure"));
        }
        Ok(())
    }
}

/// Every RSA of the registry but Embree (the reference, always there);
/// naive only at size 64 or below, where its N tests per ray still end.
pub fn default_accels(size: u32) -> Vec<String> {
    accel::names()
        .into_iter()
        .filter(|n| *n != "embree" && (*n != "naive" || size <= 64))
        .map(str::to_string)
        .collect()
}

/// Split `--accel` values into accelerator strings: commas separate
/// accels, except that a piece holding `=` and no `:` continues the
/// options of the one before (`grid,bvh:width=4,leaf_size=2,kdtree` is
/// three accels).
pub fn split_accels(values: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for v in values {
        let mut fresh = true;
        for piece in v.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let continues = !fresh
                && piece.contains('=')
                && !piece.contains(':')
                && out.last().is_some_and(|l| l.contains(':'));
            if continues {
                let last = out.last_mut().expect("checked above");
                last.push(',');
                last.push_str(piece);
            } else {
                out.push(piece.to_string());
            }
            fresh = false;
        }
    }
    out
}

/// Scenes from `--scenes` values: a folder gives its `.nff` files in name
/// order, anything else (a file, a built-in name) is kept as given.
pub fn expand_scenes(values: &[String]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for v in values {
        let p = Path::new(v);
        if p.is_dir() {
            let mut files: Vec<String> = std::fs::read_dir(p)
                .map_err(|e| Error::new(Status::ErrIo, format!("{v}: {e}")))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x.eq_ignore_ascii_case("nff")))
                .map(|f| f.to_string_lossy().into_owned())
                .collect();
            files.sort();
            if files.is_empty() {
                return Err(Error::new(
                    Status::ErrIo,
                    format!("{v}: a folder with no .nff file"),
                ));
            }
            out.extend(files);
        } else {
            out.push(v.clone());
        }
    }
    Ok(out)
}

/// How a scene is named in the tables: a file by its stem.
fn label(name: &str) -> String {
    let p = Path::new(name);
    match p.file_stem() {
        Some(stem) if p.exists() => stem.to_string_lossy().into_owned(),
        _ => name.to_string(),
    }
}

fn no_env(_: &str) -> Option<String> {
    None
}

/// Embree's version and how it gets each primitive, from a build on a
/// tiny scene; fails (with the install command) when Embree is missing.
fn embree_info() -> Result<EmbreeInfo> {
    let mut scene = crate::scene::Scene::new();
    scene.add_triangles(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[[0, 1, 2]],
    )?;
    let a = Accel::build_with_env(&scene, Some(REFERENCE), &no_env)
        .map_err(|e| e.context("the benchmark needs Debian's Embree 3"))?;
    let out = a.output();
    let d = &out.details;
    let text = |k: &str| {
        d.get(k)
            .and_then(|v| v.as_str())
            .unwrap_or("unknown")
            .to_string()
    };
    Ok(EmbreeInfo {
        version: text("embree_version"),
        library: text("library"),
        tasking_system: text("tasking_system"),
        accel: out.accel.clone(),
        primitives: vec![
            "triangles -> Embree triangles (RTC_GEOMETRY_TYPE_TRIANGLE, Embree's own test)".into(),
            "polygons  -> Embree triangles: each cut by ear clipping in its plane (concave ones, e.g. gears' 144-gons, correctly)".into(),
            "spheres, cones -> Embree user geometry (RTC_GEOMETRY_TYPE_USER) whose callbacks run this library's intersection tests".into(),
        ],
    })
}

/// Run the benchmark; `progress` hears what is going on (for stderr).
pub fn run(cfg: &Config, progress: &mut dyn FnMut(&str)) -> Result<Report> {
    let start = Instant::now();
    cfg.validate()?;
    let subjects: Vec<Subject> = cfg
        .accels
        .iter()
        .map(|a| Subject::new(a))
        .collect::<Result<_>>()?;
    let subjects: Vec<Subject> = subjects
        .into_iter()
        .filter(|s| s.name() != "embree" || s.spec != REFERENCE)
        .collect();
    let reference = Subject {
        label: "embree".into(),
        spec: REFERENCE.into(),
    };
    let embree = embree_info()?;
    let machine = machine::Machine::detect();
    progress(&format!("machine: {}", machine.summary()));
    progress(&format!("embree {} ({})", embree.version, embree.library));
    let two_thread_ceiling = if cfg.threads_check {
        let c = ceiling::probe();
        progress(&format!("machine: {}", text::ceiling(&c)));
        c
    } else {
        Vec::new()
    };

    let plan = Plan {
        rounds: cfg.rounds,
        build_rounds: cfg.rounds,
        counting: cfg.counting,
        two_threads: cfg.threads_check,
        direct: true,
    };
    let mut scenes = Vec::new();
    let total = cfg.scenes.len();
    for (k, name) in cfg.scenes.iter().enumerate() {
        let label = label(name);
        progress(&format!(
            "[{}/{total}] {label}: tracing the ray list at size {} with {}",
            k + 1,
            cfg.size,
            accel::DEFAULT
        ));
        let nff = load::load(name).map_err(|e| e.context(name))?;
        if nff.view.is_none() {
            return Err(Error::invalid(format!(
                "{name}: the scene has no view ('v' entity): no ray list"
            )));
        }
        let scene = load::to_scene(&nff)?;
        let (list_seconds, traced) = {
            let tracer_accel = Accel::build_with_env(&scene, Some(accel::DEFAULT), &no_env)?;
            timing::seconds(|| tracer::try_ray_list(&nff, &tracer_accel, cfg.size))
        };
        let list = RayList::from_traced(&traced?);
        progress(&format!(
            "[{}/{total}] {label}: {} objects, {} queries ({list_seconds:.1} s); checking and timing",
            k + 1,
            scene.len(),
            list.len()
        ));
        let rows = measure(&scene, &list, &subjects, &reference, &plan, &mut |m| {
            progress(&format!("  {label}: {m}"))
        })
        .map_err(|e| e.context(&label))?;
        let line: Vec<String> = rows
            .iter()
            .filter(|r| !r.reference)
            .map(|r| {
                format!(
                    "{} {}",
                    r.rsa,
                    r.vs_reference()
                        .map_or("n/a".into(), |v| format!("{:.2}x", v.median))
                )
            })
            .collect();
        progress(&format!("  {label}: T_RSA / Embree: {}", line.join(", ")));
        let layout = rows
            .iter()
            .find(|r| r.reference)
            .map(|r| EmbreeLayout::from_details(&r.details))
            .unwrap_or_default();
        scenes.push(SceneResult {
            name: label,
            n_obj: scene.len(),
            kinds: Kinds::of(scene.primitives()),
            embree: layout,
            queries: list.len(),
            query_kinds: list.kinds.clone(),
            list_seconds,
            rows,
        });
    }

    let sweep = if cfg.sweep {
        Some(run_sweep(cfg, &subjects, &reference, progress)?)
    } else {
        None
    };
    let summary = targets::summarize(&scenes);
    let targets = targets::judge(&scenes, sweep.as_ref());
    Ok(Report {
        command: cfg.command.clone(),
        machine,
        two_thread_ceiling,
        embree,
        settings: Settings {
            rounds: cfg.rounds,
            size: cfg.size,
            accels: subjects.iter().map(|s| s.label.clone()).collect(),
            counting: cfg.counting,
            threads_check: cfg.threads_check,
            sweep: cfg.sweep,
            sweep_min: cfg.sweep_min,
            sweep_max: cfg.sweep_max,
            sweep_points: cfg.sweep_points,
            sweep_rays: cfg.sweep_rays,
            quick: cfg.quick,
            list_accel: accel::DEFAULT.into(),
        },
        scenes,
        summary,
        sweep,
        targets,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The mesh sweep: naive is left out (N tests per ray), counting is off,
/// and 2-thread runs (with `--threads-check`) on the largest mesh only,
/// whose structures do not fit in a core's cache as the SPD scenes' do.
fn run_sweep(
    cfg: &Config,
    subjects: &[Subject],
    reference: &Subject,
    progress: &mut dyn FnMut(&str),
) -> Result<Sweep> {
    let subjects: Vec<Subject> = subjects
        .iter()
        .filter(|s| s.name() != "naive")
        .cloned()
        .collect();
    let sizes = sweep::sizes(cfg.sweep_min, cfg.sweep_max, cfg.sweep_points);
    let mut points = Vec::new();
    for (k, &n) in sizes.iter().enumerate() {
        let plan = Plan {
            rounds: cfg.rounds,
            build_rounds: cfg.rounds,
            counting: false,
            two_threads: cfg.threads_check && k + 1 == sizes.len(),
            direct: true,
        };
        let (scene, view) = sweep::mesh(n)?;
        let list =
            RayList::camera_and_random(view.as_ref(), scene.bounds(), cfg.sweep_rays, n as u64)?;
        let tris = scene.len();
        progress(&format!(
            "[sweep {}/{}] teapot {n}: {tris} triangles, {} rays",
            k + 1,
            sizes.len(),
            list.len()
        ));
        let rows = measure(&scene, &list, &subjects, reference, &plan, &mut |m| {
            progress(&format!("  teapot {n}: {m}"))
        })
        .map_err(|e| e.context(&format!("teapot mesh {n}")))?;
        points.push(SweepPoint {
            teapot_size: n,
            triangles: tris,
            queries: list.len(),
            query_kinds: list.kinds.clone(),
            rows,
        });
    }
    let alpha = targets::alphas(&points);
    Ok(Sweep { points, alpha })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accel_lists_keep_their_options() {
        let v = split_accels(&["grid,bvh:width=4,leaf_size=2,kdtree".into(), "naive".into()]);
        assert_eq!(
            v,
            vec!["grid", "bvh:width=4,leaf_size=2", "kdtree", "naive"]
        );
        assert!(!default_accels(512).contains(&"naive".to_string()));
        assert!(default_accels(64).contains(&"naive".to_string()));
        assert!(!default_accels(64).contains(&"embree".to_string()));
    }

    #[test]
    fn too_few_rounds_need_quick() {
        let mut c = Config::full();
        c.rounds = 3;
        assert!(c.validate().is_err());
        c.quick = true;
        assert!(c.validate().is_ok());
    }
}
