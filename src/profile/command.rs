//! The runner of `rayshoot profile -- COMMAND ARGS...`: the program run as
//! a subprocess, once per run, with the environment of the run's mode, and
//! its JSON report read back. It works for any program that uses librsa
//! (an accel, or a probe around its own RSA): nothing in the program
//! changes between runs but the environment.
//!
//! The environment of a run: `RSA_MODE` (record, normal, replay),
//! `RSA_TRACE` (one file per accel, in a temporary folder), `RSA_K`,
//! `RSA_COUNT` (on for the record run, off for the timed runs),
//! `RSA_REPORT` (a fresh file per run), `RSA_CLOCK_SAMPLE=1` and, when an accel is named,
//! `RSA_ACCEL`; every other `RSA_*` variable of the caller is removed. The
//! program's output goes to a log file beside the reports; a program that
//! fails has its last lines quoted in the error.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::error::{Error, Result, Status};
use crate::report::run_report::RunReport;

use super::schedule::{RunKind, RunSpec, Runner};

/// Runs a command with each mode's environment.
pub struct CommandRunner {
    program: String,
    args: Vec<String>,
    dir: PathBuf,
    /// `RSA_REPLAY=keyed` for the replays.
    pub keyed: bool,
    /// T_R as the program's CPU time (`t_r_cpu` of its report: the
    /// process's, all threads) instead of wall-clock time.
    pub cpu_time: bool,
    /// A library put first in `LD_PRELOAD` for every run (the Embree 3
    /// shim, so that an unmodified Embree program is answered by librsa).
    pub preload: Option<PathBuf>,
    runs: usize,
}

fn sanitize(accel: &str) -> String {
    let s: String = accel
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() {
        "default".into()
    } else {
        s
    }
}

impl CommandRunner {
    /// Runs `command[0]` with `command[1..]`; traces, reports and logs go
    /// to `dir` (created when missing).
    pub fn new(command: &[String], dir: &Path) -> Result<CommandRunner> {
        let (program, args) = command.split_first().ok_or_else(|| {
            Error::invalid("no command to profile (rayshoot profile -- COMMAND ARGS...)")
        })?;
        std::fs::create_dir_all(dir).map_err(|e| {
            Error::new(
                Status::ErrIo,
                format!("cannot create '{}': {e}", dir.display()),
            )
        })?;
        Ok(CommandRunner {
            program: program.clone(),
            args: args.to_vec(),
            dir: dir.to_path_buf(),
            keyed: false,
            cpu_time: true,
            preload: None,
            runs: 0,
        })
    }

    /// The trace of `accel`'s record run.
    pub fn trace(&self, accel: &str) -> PathBuf {
        self.dir.join(format!("trace-{}.rsat", sanitize(accel)))
    }
}

fn tail(path: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

/// What a replay in sequence says when the program asked its queries in
/// another order than the record.
const DIVERGED: &str = "diverged at query";

impl Runner for CommandRunner {
    /// A replay in sequence that diverges is run again keyed, and so are
    /// the replays after it: the record cannot tell a program whose
    /// threads ask in another order each run when, in the record run, one
    /// of its threads happened to ask every query (a small image, a late
    /// thread).
    fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
        let first = self.run_once(accel, spec);
        let diverged = match &first {
            Err(e) => e.message.contains(DIVERGED),
            Ok(r) => !r.valid && r.error.as_deref().is_some_and(|m| m.contains(DIVERGED)),
        };
        if !diverged || self.keyed || spec.kind != RunKind::Replay {
            return first;
        }
        self.keyed = true;
        eprintln!(
            "rayshoot: a replay in sequence diverged (the program asks its queries in another order from run to run): replaying keyed, by the queries' fingerprints, from here on"
        );
        self.run_once(accel, spec)
    }
}

impl CommandRunner {
    fn run_once(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
        self.runs += 1;
        let n = self.runs;
        let report = self.dir.join(format!("run-{n}.json"));
        let log = self.dir.join(format!("run-{n}.log"));
        let _ = std::fs::remove_file(&report);
        let io = |what: &str, e: std::io::Error| {
            Error::new(Status::ErrIo, format!("cannot {what}: {e}"))
        };
        let out = std::fs::File::create(&log).map_err(|e| io("create the log", e))?;
        let err = out.try_clone().map_err(|e| io("open the log", e))?;
        let mut cmd = Command::new(&self.program);
        cmd.args(&self.args)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err);
        for (k, _) in std::env::vars_os() {
            if k.to_string_lossy().starts_with("RSA_") {
                cmd.env_remove(k);
            }
        }
        cmd.env("RSA_MODE", spec.mode_name())
            .env("RSA_TRACE", self.trace(accel))
            .env("RSA_K", spec.k.to_string())
            .env("RSA_COUNT", if spec.count { "on" } else { "off" })
            .env("RSA_REPORT", &report)
            // Every call timed, in both modes of the Embree shim as in
            // librsa: a call timed alone, one in many, takes longer than
            // its share of a run of calls (the work around it no longer
            // overlaps it), by the more the slower the RSA, and the RSAs'
            // T_app would differ by that (docs/measurements.md, "One
            // program, one ideal RSA").
            .env("RSA_CLOCK_SAMPLE", "1");
        if self.keyed {
            cmd.env("RSA_REPLAY", "keyed");
        }
        if !accel.is_empty() {
            cmd.env("RSA_ACCEL", accel);
        }
        if let Some(lib) = &self.preload {
            let mut v = lib.as_os_str().to_os_string();
            if let Some(old) = std::env::var_os("LD_PRELOAD").filter(|o| !o.is_empty()) {
                v.push(" ");
                v.push(old);
            }
            cmd.env("LD_PRELOAD", v);
        }
        let status = cmd.status().map_err(|e| {
            Error::new(Status::ErrIo, format!("cannot run '{}': {e}", self.program))
        })?;
        if !status.success() {
            return Err(Error::new(
                Status::ErrState,
                format!(
                    "'{}' failed ({status}) in mode {}; its last lines ({}):\n{}",
                    self.program,
                    spec.label(),
                    log.display(),
                    tail(&log, 10)
                ),
            ));
        }
        let text = std::fs::read_to_string(&report).map_err(|_| {
            Error::new(
                Status::ErrState,
                format!(
                    "'{}' wrote no report to RSA_REPORT ({}): does it use librsa, and free its accel (rsa_free) or call rsa_report?",
                    self.program,
                    report.display()
                ),
            )
        })?;
        let mut r = RunReport::from_json(&text, &format!("run {n} ({})", spec.label()))?;
        if self.cpu_time && r.t_r_cpu.is_finite() {
            r.use_cpu_time(r.t_r_cpu);
        }
        if !r.valid && r.error.is_none() {
            r.error = Some(format!("see {}", report.display()));
        }
        if spec.kind == RunKind::Record && !self.trace(accel).exists() {
            r.valid = false;
            r.error = Some(format!(
                "the record run left no trace at {} (the program must free its accel or probe before it exits)",
                self.trace(accel).display()
            ));
        }
        Ok(r)
    }
}
