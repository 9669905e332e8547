//! `rayshoot table`: multiple run profiling of the SPD testing procedure on
//! a set of scenes (by default the ten of the paper's Table 1, built in)
//! for each RSA, the rounds of every profile taken in turn, into the rows
//! of [`crate::report::row`], which [`crate::report::table`] prints as the
//! paper's Table 1 beside the paper's own values and
//! [`crate::report::chart`] draws as the Theta split. This is the running
//! of it; what it makes, and every format of that, is the report's.
//!
//! Besides the four timed runs per round, each scene gets one direct
//! measure of the replay machinery: its queries (the procedure's ray list)
//! answered by the ideal RSA in a tight loop, in sequence and keyed, less
//! the same loop of bare intersection tests of the recorded objects.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result, Status};
use crate::geometry::NO_HIT;
use crate::ideal::Trace;
use crate::report::conditions::{hash, SceneId};
use crate::report::estimator::Config;
use crate::report::paper::PAPER;
use crate::report::profile::Profile;
use crate::report::row::{ReplayCost, Row};
use crate::spd::{load, tracer};

use super::schedule::{Progress, RunSpec};
use super::session::Session;
pub use super::shared::{same_program, share_replays, SHARED_REPLAY_TOLERANCE};
use super::spd::SpdRunner;
pub use super::worker::WorkerCommand;
use super::worker::{Pool, Setup};

/// The scenes of Table 1, in its order.
pub fn table1_scenes() -> Vec<String> {
    PAPER.iter().map(|r| r.scene.to_string()).collect()
}

/// How to make the table.
#[derive(Debug, Clone)]
pub struct TableConfig {
    /// Built-in names or NFF files.
    pub scenes: Vec<String>,
    pub accels: Vec<String>,
    pub profile: Config,
    pub tracer: tracer::Options,
    /// Where traces go.
    pub dir: PathBuf,
    /// Measure the replay machinery directly on each scene.
    pub replay_cost: bool,
    /// T_R as CPU time of the tracing thread (else wall-clock time).
    pub cpu_time: bool,
    /// The timed runs of each round in a worker process of its own,
    /// started so ([`super::worker`]); `None`: all in this process.
    pub worker: Option<WorkerCommand>,
}

/// The accels of the table by default: the fastest and the kd-tree.
pub const DEFAULT_ACCELS: [&str; 2] = ["bvh", "kdtree"];

/// The scenes named by `args`: built-in names, NFF files, or folders
/// (every `.nff` file in them, by name).
pub fn expand_scenes(args: &[String]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for a in args {
        for part in a.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let p = Path::new(part);
            if p.is_dir() {
                let mut files: Vec<String> = std::fs::read_dir(p)
                    .map_err(|e| Error::new(Status::ErrIo, format!("cannot list '{part}': {e}")))?
                    .filter_map(|e| e.ok())
                    .map(|e| e.path())
                    .filter(|f| f.extension().is_some_and(|x| x.eq_ignore_ascii_case("nff")))
                    .map(|f| f.display().to_string())
                    .collect();
                files.sort();
                if files.is_empty() {
                    return Err(Error::invalid(format!(
                        "folder '{part}' holds no .nff file"
                    )));
                }
                out.extend(files);
            } else {
                out.push(part.to_string());
            }
        }
    }
    Ok(out)
}

/// A scene's label: a file by its stem, a built-in scene by its name.
pub fn scene_label(name: &str) -> String {
    let p = Path::new(name);
    match p.file_stem() {
        Some(stem) if p.exists() => stem.to_string_lossy().into_owned(),
        _ => name.to_string(),
    }
}

/// The replay machinery measured directly on the scene of `runner`, from
/// the trace `accel`'s record run left.
pub fn measure_replay(runner: &SpdRunner, accel: &str) -> Result<ReplayCost> {
    let normal = runner.build(accel, &RunSpec::t_r(1))?;
    let list = tracer::try_ray_list(&runner.nff, &normal, runner.options.size)?;
    drop(normal);
    let trace = Trace::read(&runner.trace(accel))?;
    if trace.len() != list.len() {
        return Err(Error::new(
            Status::ErrState,
            format!(
                "the ray list has {} queries, the trace {}",
                list.len(),
                trace.len()
            ),
        ));
    }
    let prims = runner.scene.primitives();
    let bare_once = || {
        let t = cpu_time::ThreadTime::now();
        for (q, &id) in list.iter().zip(&trace.ids) {
            if id != NO_HIT {
                black_box(prims[id as usize].intersect(black_box(&q.ray)));
            }
        }
        t.elapsed().as_secs_f64()
    };
    let replay_once = |options: &str| -> Result<f64> {
        let s = runner.accel_string(accel, &RunSpec::t_rmin(1)) + options;
        let a = crate::run::Accel::build_with_env(&runner.scene, Some(&s), &|_| None)?;
        let t = cpu_time::ThreadTime::now();
        for q in &list {
            if q.kind.is_any_hit() {
                black_box(a.occluded(&q.ray)?);
            } else {
                black_box(a.closest(&q.ray)?);
            }
        }
        Ok(t.elapsed().as_secs_f64())
    };
    // The four loops in turn, the fastest of each: a slow spell of the
    // machine falls on all four alike.
    let mut best = [f64::INFINITY; 4];
    for _ in 0..ReplayCost::PASSES {
        let times = [
            bare_once(),
            replay_once("")?,
            replay_once(";clock=off")?,
            replay_once(";replay=keyed")?,
        ];
        for (b, t) in best.iter_mut().zip(times) {
            *b = b.min(t);
        }
    }
    let per_query = |t: f64| t / list.len() as f64 * 1e9;
    Ok(ReplayCost {
        queries: list.len() as u64,
        clock_ns: crate::stats::clock::overhead_ns() as f64,
        bare_ns: per_query(best[0]),
        replay_ns: per_query(best[1]),
        unclocked_ns: per_query(best[2]),
        keyed_ns: per_query(best[3]),
    })
}

/// Profile every scene with every accel.
pub fn run(cfg: &TableConfig, progress: &mut dyn TableProgress) -> Result<Vec<Row>> {
    let mut runners = Vec::new();
    for name in &cfg.scenes {
        let nff = load::load(name)?;
        let mut runner = SpdRunner::new(&scene_label(name), nff, cfg.tracer, &cfg.dir)?;
        runner.cpu_time = cfg.cpu_time;
        runners.push(runner);
    }
    // The record runs, then the rounds of every scene and RSA in turn, one
    // round of each at a time: a slow spell of the machine (it lasts tens
    // of seconds here, longer than all the rounds of one scene) falls on
    // one round of many profiles, which the fastest runs of the others
    // see through, rather than on every round of one, which nothing can.
    // Two invocations gave one scene's Theta_IT + Theta_TS 9 % apart, with
    // 90 % intervals of 1 % each, when a profile took its rounds alone.
    let mut sessions: Vec<(usize, &str, Session)> = Vec::new();
    for (i, runner) in runners.iter_mut().enumerate() {
        for accel in &cfg.accels {
            let what = format!("{} {accel}", runner.name);
            let mut p = Named {
                inner: &mut *progress,
                prefix: what.clone(),
            };
            let s = Session::start(runner, accel, &cfg.profile, &mut p)
                .map_err(|e| e.context(&format!("{}, {accel}", runner.name)))?;
            sessions.push((i, accel, s));
        }
    }
    let mut pool = cfg
        .worker
        .clone()
        .map(|w| Pool::new(w, Setup::new(&cfg.scenes, &cfg.tracer, &cfg.dir)));
    for round in 0..=cfg.profile.rounds {
        for (i, accel, s) in sessions.iter_mut() {
            let what = format!("{} {accel}", runners[*i].name);
            let mut p = Named {
                inner: &mut *progress,
                prefix: what.clone(),
            };
            let mut remote;
            let runner: &mut dyn super::schedule::Runner = match &mut pool {
                Some(pool) => {
                    remote = pool.runner(*i, &runners[*i]);
                    &mut remote
                }
                None => &mut runners[*i],
            };
            // The last pass: the runs for precision, each profile's own.
            let done = if round < cfg.profile.rounds {
                s.round(runner, &cfg.profile, round, &mut p)
            } else {
                s.refine(runner, &cfg.profile, &mut p)
            };
            done.map_err(|e| e.context(&what.replacen(' ', ", ", 1)))?;
        }
    }
    drop(pool);
    let mut sessions = sessions.into_iter().peekable();
    let mut rows = Vec::new();
    for (i, runner) in runners.iter().enumerate() {
        let label = &runner.name;
        let mut replay = None;
        let mut profs: Vec<Profile> = Vec::new();
        let mut answers: Vec<Option<Vec<u32>>> = Vec::new();
        while let Some((_, accel, s)) = sessions.next_if(|(j, _, _)| *j == i) {
            if cfg.replay_cost && replay.is_none() {
                progress.note(&format!("{label}: measuring the replay machinery"));
                replay = Some(
                    measure_replay(runner, accel)
                        .map_err(|e| e.context(&format!("{label}, replay cost")))?,
                );
            }
            // The answers the record gave, to know whose replays are the
            // same program (an unreadable trace shares nothing).
            answers.push(Trace::read(&runner.trace(accel)).ok().map(|t| t.ids));
            let _ = std::fs::remove_file(runner.trace(accel));
            profs.push(s.finish(&cfg.profile));
        }
        let profs = share_replays(&profs, &cfg.accels, &answers);
        for (accel, prof) in cfg.accels.iter().zip(profs) {
            let row = Row::new(label, accel, prof, replay);
            progress.row_done(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Told of each run and each finished row.
pub trait TableProgress {
    fn run_begins(&mut self, what: &str);
    fn run_ends(&mut self) {}
    fn more_runs(&mut self, _n: u64) {}
    fn note(&mut self, _what: &str) {}
    fn row_done(&mut self, _row: &Row) {}
}

struct Named<'a> {
    inner: &'a mut dyn TableProgress,
    prefix: String,
}

impl Progress for Named<'_> {
    fn begin(&mut self, what: &str) {
        self.inner.run_begins(&format!("{}: {what}", self.prefix));
    }
    fn end(&mut self) {
        self.inner.run_ends();
    }
    fn more(&mut self, n: u64) {
        self.inner.more_runs(n);
    }
}
/// The scenes of `names` with the hash of their NFF text: a file's bytes,
/// a built-in scene's text as generated.
pub fn scene_ids(names: &[String]) -> Result<Vec<SceneId>> {
    names
        .iter()
        .map(|n| {
            let p = Path::new(n);
            let bytes = if p.exists() {
                std::fs::read(p)
                    .map_err(|e| Error::new(Status::ErrIo, format!("cannot read '{n}': {e}")))?
            } else {
                crate::spd::nff::write(&load::load(n)?).into_bytes()
            };
            Ok(SceneId {
                name: scene_label(n),
                nff_xxh3: hash(&bytes),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::Runner;

    #[test]
    fn the_replay_machinery_is_measured_on_the_procedures_queries() {
        let dir = tempfile::tempdir().unwrap();
        let options = tracer::Options {
            size: 16,
            threads: 1,
            ..tracer::Options::default()
        };
        let nff = load::load("balls1").unwrap();
        let mut runner = SpdRunner::new("balls1", nff, options, dir.path()).unwrap();
        let record = runner.run("bvh", &RunSpec::record()).unwrap();
        let c = measure_replay(&runner, "bvh").unwrap();
        assert_eq!(c.queries, record.n_rays, "{c:?}");
        for (what, ns) in [
            ("bare", c.bare_ns),
            ("replay", c.replay_ns),
            ("unclocked", c.unclocked_ns),
            ("keyed", c.keyed_ns),
        ] {
            assert!(ns.is_finite() && ns > 0.0, "{what}: {c:?}");
        }
    }
}
