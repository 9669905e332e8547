//! `rayshoot table`: multiple run profiling of the SPD testing procedure on
//! a set of scenes (by default the ten of the paper's Table 1, built in)
//! for each RSA, into rows that [`crate::report::table`] prints as the
//! paper's Table 1, with the paper's own values (here) beside them; and an
//! SVG chart of the Theta split.
//!
//! Besides the four timed runs per round, each scene gets one direct
//! measure of the replay machinery: its queries (the procedure's ray list)
//! answered by the ideal RSA in a tight loop, in sequence and keyed, less
//! the same loop of bare intersection tests of the recorded objects.

use std::hint::black_box;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result, Status};
use crate::geometry::NO_HIT;
use crate::ideal::Trace;
use crate::report::conditions::{hash, SceneId};
use crate::report::table::accels_of;
use crate::report::{Params, Partial};
use crate::spd::{load, tracer};

use super::driver::{
    with_shared_replays, Config, Profile, Progress, Range, RunReport, RunSpec, Session,
};
use super::spd::SpdRunner;

/// A row of the paper's Table 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRow {
    pub scene: &'static str,
    pub params: Params,
}

macro_rules! paper {
    ($($s:literal $o:literal $g:literal $e:literal $ee:literal $er:literal $itm:literal $ts:literal $ets:literal $eets:literal $a:literal $it:literal $tts:literal $tb:literal $tr:literal;)*) => {
        &[$(PaperRow { scene: $s, params: Params { n_obj: $o, n_g: Some($g), n_e: Some($e), n_ee: Some($ee), n_er: Some($er),
            r_itm: $itm, n_ts: $ts, n_ets: $ets, n_eets: $eets, theta_a: $a, theta_it: $it,
            theta_ts: $tts, t_b: $tb, t_r: $tr } }),*]
    };
}

/// Havran & Purgathofer (2000), Table 1: a kd-tree, Pentium II 466 MHz.
/// (The paper spells the sombrero "sombbrero2".)
pub const PAPER: &[PaperRow] = paper! {
    "balls4"    7382 7892 7893 1479 17323 12.79 27.13 5.34 1.61 5.67 2.83 8.00 1.22 14.69;
    "gears4"    9345 27471 27472 964 53681 7.55 21.85 3.29 0.68 5.70 2.48 5.97 1.67 20.10;
    "jacks4"    5265 17878 17879 4883 25902 21.04 39.51 7.20 3.08 2.33 4.46 7.40 1.13 13.05;
    "lattice12" 8281 42904 42905 5197 49876 4.94 42.78 6.85 3.12 4.80 3.17 5.82 1.58 27.03;
    "mount6"    8196 13191 13192 5649 12237 6.57 20.73 3.71 1.69 8.19 4.17 6.51 0.93 11.89;
    "rings7"    8401 14951 14952 2527 35894 19.32 37.40 6.67 2.90 3.06 7.44 6.50 1.45 40.29;
    "sombrero2" 7938 13927 13928 7677 10234 6.05 18.88 3.51 2.39 4.17 1.18 5.21 0.87 2.43;
    "teapot12"  9264 23502 23503 6337 38220 12.01 28.97 5.50 3.33 9.33 3.18 10.97 1.50 9.16;
    "tetra6"    4096 2971 2972 1948 4096 10.47 14.83 2.79 2.31 29.00 6.37 22.30 0.31 1.73;
    "tree11"    8191 4369 4370 1743 11327 22.24 14.94 3.70 0.91 31.38 41.02 9.98 1.38 10.71;
};

/// The paper's row of a scene.
pub fn paper_row(scene: &str) -> Option<&'static PaperRow> {
    PAPER.iter().find(|r| r.scene == scene)
}

/// The scenes of Table 1, in its order.
pub fn table1_scenes() -> Vec<String> {
    PAPER.iter().map(|r| r.scene.to_string()).collect()
}

/// The direct measure of the replay machinery on one scene.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ReplayCost {
    pub queries: u64,
    /// What the in-library clock's two reads cost a call (they are in the
    /// replay loop's time, not in `t_inside`).
    pub clock_ns: f64,
    /// Per query: the ideal RSA (sequence replay) through the accel, the
    /// same answers by bare tests, and keyed replay.
    pub replay_ns: f64,
    pub bare_ns: f64,
    pub keyed_ns: f64,
}

impl ReplayCost {
    /// Replay less a bare successful test, per query.
    pub fn machinery_ns(&self) -> f64 {
        self.replay_ns - self.bare_ns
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
    /// 90 % bootstrap interval of Θ_IT + Θ_TS over all the runs.
    pub theta_rsa_ci: Range,
    /// 90 % bootstrap interval of T_RSA_MIN.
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

/// Time `f` `reps` times, keep the fastest (seconds).
fn best_of(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = cpu_time::ThreadTime::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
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
    let bare = best_of(3, || {
        for (q, &id) in list.iter().zip(&trace.ids) {
            if id != NO_HIT {
                black_box(prims[id as usize].intersect(black_box(&q.ray)));
            }
        }
    });
    let replay_with = |keyed: bool| -> Result<f64> {
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let mut s = runner.accel_string(accel, &RunSpec::t_rmin(1));
            if keyed {
                s.push_str(";replay=keyed");
            }
            let a = crate::run::Accel::build_with_env(&runner.scene, Some(&s), &|_| None)?;
            let t = cpu_time::ThreadTime::now();
            for q in &list {
                if q.kind.is_any_hit() {
                    black_box(a.occluded(&q.ray)?);
                } else {
                    black_box(a.closest(&q.ray)?);
                }
            }
            best = best.min(t.elapsed().as_secs_f64());
        }
        Ok(best)
    };
    let replay = replay_with(false)?;
    let keyed = replay_with(true)?;
    let n = list.len() as f64;
    Ok(ReplayCost {
        queries: list.len() as u64,
        clock_ns: crate::stats::clock::overhead_ns() as f64,
        replay_ns: replay / n * 1e9,
        bare_ns: bare / n * 1e9,
        keyed_ns: keyed / n * 1e9,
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
    for round in 0..=cfg.profile.rounds {
        for (i, accel, s) in sessions.iter_mut() {
            let runner = &mut runners[*i];
            let what = format!("{} {accel}", runner.name);
            let mut p = Named {
                inner: &mut *progress,
                prefix: what.clone(),
            };
            // The last pass: the runs for precision, each profile's own.
            let done = if round < cfg.profile.rounds {
                s.round(runner, &cfg.profile, round, &mut p)
            } else {
                s.refine(runner, &cfg.profile, &mut p)
            };
            done.map_err(|e| e.context(&format!("{}, {accel}", runner.name)))?;
        }
    }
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
        for (i, accel) in cfg.accels.iter().enumerate() {
            let same: Vec<(&str, &Profile)> = (0..profs.len())
                .filter(|&j| {
                    j != i
                        && same_program(
                            (&profs[i].record, answers[i].as_deref()),
                            (&profs[j].record, answers[j].as_deref()),
                        )
                })
                .map(|j| (cfg.accels[j].as_str(), &profs[j]))
                .collect();
            let prof = if same.is_empty() {
                profs[i].clone()
            } else {
                with_shared_replays(&profs[i], &same)
            };
            let row = Row::new(label, accel, prof, replay);
            progress.row_done(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// At most this share of the queries may differ between two records
/// whose replays are shared: ties at equal distance answered otherwise
/// (gears4: 8 queries of 2.9 million), which change the replayed program
/// by far less than the noise of any run.
pub const SHARED_REPLAY_TOLERANCE: f64 = 1e-4;

/// Whether the replays of two records run the same program, within
/// [`SHARED_REPLAY_TOLERANCE`]: as many queries and hits, and (when both
/// traces are read and as long) the same answers, within it. An
/// unreadable trace shares nothing.
pub fn same_program(a: (&RunReport, Option<&[u32]>), b: (&RunReport, Option<&[u32]>)) -> bool {
    let (Some(ia), Some(ib)) = (a.1, b.1) else {
        return false;
    };
    let near = |x: u64, y: u64| x.abs_diff(y) as f64 <= SHARED_REPLAY_TOLERANCE * x.max(y) as f64;
    if !near(a.0.n_rays, b.0.n_rays) || !near(a.0.n_hits, b.0.n_hits) {
        return false;
    }
    if ia.len() != ib.len() {
        // Queries differ in number: the counts above bound the change.
        return true;
    }
    let differ = ia.iter().zip(ib).filter(|(x, y)| x != y).count();
    differ as f64 <= SHARED_REPLAY_TOLERANCE * ia.len() as f64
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

/// The Embree versions the reports of `profiles` name: the library's own
/// version string where Embree ran in this process, the library the shim
/// passed through to otherwise.
pub fn embree_versions<'a>(profiles: impl IntoIterator<Item = &'a Profile>) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for p in profiles {
        let d = &p.record.details;
        let name = match (d["embree_version"].as_str(), d["passthrough"].as_str()) {
            (Some(version), _) => version.to_string(),
            (None, Some(lib)) => format!("{lib} (through the shim; its version is not reported)"),
            _ => continue,
        };
        if !v.contains(&name) {
            v.push(name);
        }
    }
    v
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

/// An SVG chart of the Theta split: per scene one bar per accel, Theta_A,
/// Theta_IT and Theta_TS stacked.
pub fn chart_svg(rows: &[Row]) -> Result<String> {
    use plotters::prelude::*;
    let accels = accels_of(rows);
    let mut scenes: Vec<String> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene) {
            scenes.push(r.scene.clone());
        }
    }
    let top = rows
        .iter()
        .map(|r| r.params.theta_a + r.params.theta_it + r.params.theta_ts)
        .filter(|x| x.is_finite())
        .fold(1.0f64, f64::max)
        * 1.1;
    let mut svg = String::new();
    let err = |e: String| Error::new(Status::ErrInternal, format!("the chart: {e}"));
    {
        let width = (120 + 90 * scenes.len() as u32).max(640);
        let root = SVGBackend::with_string(&mut svg, (width, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let names: Vec<String> = accels
            .iter()
            .map(|a| a.split([':', ';']).next().unwrap_or(a).to_string())
            .collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Θ split per scene ({})", names.join(", ")),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..scenes.len() as f64, 0f64..top)
            .map_err(|e| err(e.to_string()))?;
        let labels = scenes.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(scenes.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - i as f64 - 0.5).abs() < 0.26 && i < labels.len() {
                    labels[i].clone()
                } else {
                    String::new()
                }
            })
            .y_desc("Θ (× T_RSA_MIN)")
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let colours = [
            RGBColor(180, 180, 180),
            RGBColor(220, 90, 60),
            RGBColor(60, 110, 200),
        ];
        let parts = ["Θ_A", "Θ_IT", "Θ_TS"];
        let nb = accels.len().max(1) as f64;
        let bar = 0.8 / nb;
        for (pi, part) in parts.iter().enumerate() {
            let mut rects = Vec::new();
            for (si, scene) in scenes.iter().enumerate() {
                for (ai, accel) in accels.iter().enumerate() {
                    let Some(r) = rows.iter().find(|r| &r.scene == scene && &r.accel == accel)
                    else {
                        continue;
                    };
                    let v = [r.params.theta_a, r.params.theta_it, r.params.theta_ts].map(|x| {
                        if x.is_finite() {
                            x.max(0.0)
                        } else {
                            0.0
                        }
                    });
                    let lo: f64 = v[..pi].iter().sum();
                    let x0 = si as f64 + 0.1 + ai as f64 * bar;
                    rects.push(Rectangle::new(
                        [(x0, lo), (x0 + bar * 0.92, lo + v[pi])],
                        colours[pi].filled(),
                    ));
                }
            }
            let c = colours[pi];
            chart
                .draw_series(rects)
                .map_err(|e| err(e.to_string()))?
                .label(*part)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        if accels.len() > 1 {
            root.draw(&Text::new(
                format!("bars left to right: {}", names.join(", ")),
                (60, 462),
                ("sans-serif", 13),
            ))
            .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(n_rays: u64, n_hits: u64) -> RunReport {
        RunReport {
            n_rays,
            n_hits,
            ..Default::default()
        }
    }

    #[test]
    fn replays_are_shared_by_records_that_differ_at_a_few_ties_only() {
        let ids: Vec<u32> = (0..100_000).collect();
        let r = rec(100_000, 50_000);
        assert!(same_program((&r, Some(&ids)), (&r, Some(&ids))));
        let mut tie = ids.clone();
        tie[7] = 8;
        assert!(same_program((&r, Some(&ids)), (&r, Some(&tie))));
        let mut many = ids.clone();
        for x in many.iter_mut().take(20) {
            *x += 1;
        }
        assert!(!same_program((&r, Some(&ids)), (&r, Some(&many))));
        // Another number of queries: within the tolerance, or not.
        let short: Vec<u32> = (0..99_995).collect();
        let (a, b) = (rec(99_995, 49_998), rec(99_000, 49_998));
        assert!(same_program((&r, Some(&ids)), (&a, Some(&short))));
        assert!(!same_program((&r, Some(&ids)), (&b, Some(&short))));
        assert!(!same_program((&r, Some(&ids)), (&r, None)));
    }
}
