//! The runner of `rayshoot table`: the SPD testing procedure in this
//! process, the mode of each run in the accel string
//! (`"kdtree;mode=replay;trace=FILE;k=2;count=off"`), the environment
//! ignored. A run builds its accel (T_B), renders (T_R bracketed by the
//! procedure's `tp_begin` / `tp_end`), reports, and drops it.

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::report::run_report::RunReport;
use crate::run::Accel;
use crate::scene::Scene;
use crate::spd::nff::NffScene;
use crate::spd::{load, tracer};

use super::schedule::{RunKind, RunSpec, Runner};

/// One scene, ready to be traced again and again.
pub struct SpdRunner {
    pub name: String,
    pub nff: NffScene,
    pub scene: Scene,
    pub options: tracer::Options,
    /// T_R as the CPU time of the tracing thread (the default), not the
    /// wall-clock time between `tp_begin` and `tp_end`: on a shared
    /// machine the time other processes hold the core is not the
    /// procedure's. (Needs `options.threads == 1`; otherwise wall time.)
    pub cpu_time: bool,
    dir: PathBuf,
}

fn no_env(_: &str) -> Option<String> {
    None
}

impl SpdRunner {
    /// `name` is a built-in scene (`balls4`) or an NFF file; traces go to
    /// `dir`.
    pub fn new(name: &str, nff: NffScene, options: tracer::Options, dir: &Path) -> Result<Self> {
        let scene = load::to_scene(&nff)?;
        std::fs::create_dir_all(dir).map_err(|e| {
            crate::Error::new(
                crate::Status::ErrIo,
                format!("cannot create '{}': {e}", dir.display()),
            )
        })?;
        Ok(SpdRunner {
            name: name.to_string(),
            nff,
            scene,
            options,
            cpu_time: true,
            dir: dir.to_path_buf(),
        })
    }

    /// The trace of `accel` on this scene.
    pub fn trace(&self, accel: &str) -> PathBuf {
        let a: String = accel
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        self.dir.join(format!("{}-{a}.rsat", self.name))
    }

    /// The accel string of a run.
    pub fn accel_string(&self, accel: &str, spec: &RunSpec) -> String {
        let mut s = accel.to_string();
        if spec.kind != RunKind::Normal {
            s.push_str(&format!(
                ";mode={};trace={}",
                spec.mode_name(),
                self.trace(accel).display()
            ));
        }
        s.push_str(&format!(
            ";k={};count={};clock=on",
            spec.k,
            if spec.count { "on" } else { "off" }
        ));
        s
    }

    /// Build the accel of a run (for callers that shoot it themselves).
    pub fn build(&self, accel: &str, spec: &RunSpec) -> Result<Accel> {
        Accel::build_with_env(&self.scene, Some(&self.accel_string(accel, spec)), &no_env)
    }
}

/// One run as it left the library: its JSON report and the CPU time of
/// the tracing thread, which is what a worker process sends back.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct RawRun {
    pub report: String,
    pub cpu: f64,
}

impl SpdRunner {
    /// Make the run, as the library reports it.
    pub fn run_raw(&self, accel: &str, spec: &RunSpec) -> Result<RawRun> {
        let a = self.build(accel, spec)?;
        let cpu = cpu_time::ThreadTime::now();
        tracer::render(&self.nff, &a, &self.options)?;
        let cpu = cpu.elapsed().as_secs_f64();
        if spec.kind == RunKind::Record {
            a.close_trace()?;
        }
        Ok(RawRun {
            report: a.report_json(),
            cpu,
        })
    }

    /// A run's report read, with T_R as the tracing thread's CPU time
    /// when [`SpdRunner::cpu_time`] says so.
    pub fn read(&self, raw: &RawRun, spec: &RunSpec) -> Result<RunReport> {
        let mut r = RunReport::from_json(&raw.report, &spec.label())?;
        if self.cpu_time && self.options.threads == 1 {
            r.use_cpu_time(raw.cpu);
        }
        Ok(r)
    }
}

impl Runner for SpdRunner {
    fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
        let raw = self.run_raw(accel, spec)?;
        self.read(&raw, spec)
    }
}
