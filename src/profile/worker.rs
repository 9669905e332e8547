//! The rounds of `rayshoot table` in processes of their own: a round's
//! timed runs go to a worker process, a fresh one for each round, which
//! loads the scenes, makes each run it is asked for and sends back the
//! run's report. The record runs, and the replay machinery's direct
//! measure, stay in the table's own process.
//!
//! Why: the time of the same run differs from one process to the next by
//! far more than between the rounds of one process (the physical pages a
//! process gets, which the guest cannot choose; docs/measurements.md,
//! "Rounds in processes of their own"). When every round runs in the
//! table's process, its interval describes that one process and a rerun
//! falls outside it. With a process a round, the rounds sample the
//! process-to-process shift, the fastest runs are the fastest of several
//! processes, and the intervals, which resample whole rounds, hold it.
//!
//! The protocol is one JSON object a line on the worker's standard input
//! and output: a [`Setup`] first, answered by `{"ready": N}`; then a
//! [`Request`] a run, answered by a [`Reply`]. The worker ends at the end
//! of its input.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, Status};
use crate::report::run_report::RunReport;
use crate::spd::{load, tracer};

use super::schedule::{RunSpec, Runner};
use super::spd::{RawRun, SpdRunner};

/// What a worker is told first: the scenes (built-in names or files, in
/// the table's order), the testing procedure's options, the folder of the
/// traces the record runs wrote.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Setup {
    pub scenes: Vec<String>,
    pub size: u32,
    pub threads: usize,
    pub max_depth: u32,
    pub epsilon: f64,
    pub dir: PathBuf,
}

impl Setup {
    pub fn new(scenes: &[String], options: &tracer::Options, dir: &std::path::Path) -> Setup {
        Setup {
            scenes: scenes.to_vec(),
            size: options.size,
            threads: options.threads,
            max_depth: options.max_depth,
            epsilon: options.epsilon,
            dir: dir.to_path_buf(),
        }
    }

    fn options(&self) -> tracer::Options {
        tracer::Options {
            size: self.size,
            threads: self.threads,
            max_depth: self.max_depth,
            epsilon: self.epsilon,
        }
    }
}

/// One run to make: scene `scene` of the setup, with `accel`, as `spec`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Request {
    pub scene: usize,
    pub accel: String,
    pub spec: RunSpec,
}

/// A run made, or why not.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Reply {
    #[serde(default)]
    pub run: Option<RawRun>,
    /// The `rsa_status` code of the failure.
    #[serde(default)]
    pub status: i32,
    #[serde(default)]
    pub error: Option<String>,
}

#[derive(Serialize, Deserialize)]
struct Ready {
    ready: usize,
}

fn io(what: &str, e: impl std::fmt::Display) -> Error {
    Error::new(Status::ErrIo, format!("{what}: {e}"))
}

fn status_of(code: i32) -> Status {
    [
        Status::ErrNull,
        Status::ErrInvalidArgument,
        Status::ErrUnknownAccel,
        Status::ErrIo,
        Status::ErrParse,
        Status::ErrTraceMismatch,
        Status::ErrState,
        Status::ErrNoMemory,
        Status::ErrUnavailable,
    ]
    .into_iter()
    .find(|s| *s as i32 == code)
    .unwrap_or(Status::ErrInternal)
}

fn failed(e: &Error) -> Reply {
    Reply {
        run: None,
        status: e.status as i32,
        error: Some(e.message.clone()),
    }
}

fn send<T: Serialize>(out: &mut impl Write, v: &T) -> Result<()> {
    let line = serde_json::to_string(v).map_err(|e| io("cannot write a line", e))?;
    writeln!(out, "{line}")
        .and_then(|_| out.flush())
        .map_err(|e| io("cannot write a line", e))
}

/// Serve one table's runs: the setup from `input`, then every request in
/// it, each reply on `output`. The scenes load once.
pub fn serve(input: impl BufRead, mut output: impl Write) -> Result<()> {
    let mut lines = input.lines();
    let first = match lines.next() {
        Some(l) => l.map_err(|e| io("cannot read the setup", e))?,
        None => return Ok(()),
    };
    let setup: Setup = serde_json::from_str(&first)
        .map_err(|e| Error::new(Status::ErrParse, format!("the setup is not one: {e}")))?;
    let mut runners = Vec::new();
    for name in &setup.scenes {
        let loaded = load::load(name).and_then(|nff| {
            SpdRunner::new(
                &super::table::scene_label(name),
                nff,
                setup.options(),
                &setup.dir,
            )
        });
        match loaded {
            Ok(r) => runners.push(r),
            Err(e) => return send(&mut output, &failed(&e.context(name))),
        }
    }
    send(
        &mut output,
        &Ready {
            ready: runners.len(),
        },
    )?;
    for line in lines {
        let line = line.map_err(|e| io("cannot read a request", e))?;
        let reply = match serde_json::from_str::<Request>(&line) {
            Err(e) => failed(&Error::new(
                Status::ErrParse,
                format!("the request is not one: {e}"),
            )),
            Ok(q) => match runners.get(q.scene) {
                None => failed(&Error::invalid(format!("no scene {}", q.scene))),
                Some(r) => match r.run_raw(&q.accel, &q.spec) {
                    Ok(run) => Reply {
                        run: Some(run),
                        status: 0,
                        error: None,
                    },
                    Err(e) => failed(&e),
                },
            },
        };
        send(&mut output, &reply)?;
    }
    Ok(())
}

/// How to start a worker: a program and its arguments (`rayshoot
/// table-worker`), which runs [`serve`] on its standard input and output.
#[derive(Debug, Clone)]
pub struct WorkerCommand {
    pub program: PathBuf,
    pub args: Vec<String>,
}

/// A worker process.
struct Worker {
    child: Child,
    /// `None` once closed, so that the worker sees the end of its input.
    to: Option<ChildStdin>,
    from: BufReader<ChildStdout>,
    round: usize,
}

impl Worker {
    fn start(cmd: &WorkerCommand, setup: &Setup, round: usize) -> Result<Worker> {
        let mut child = Command::new(&cmd.program)
            .args(&cmd.args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| {
                io(
                    &format!("cannot start the worker '{}'", cmd.program.display()),
                    e,
                )
            })?;
        let (Some(to), Some(from)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(Error::new(Status::ErrInternal, "the worker has no pipes"));
        };
        let mut w = Worker {
            child,
            to: Some(to),
            from: BufReader::new(from),
            round,
        };
        // A worker that fails at once may have written why before its
        // input closed: its line, when there is one, says more than the
        // broken pipe.
        let sent = match &mut w.to {
            Some(to) => send(to, setup),
            None => Ok(()),
        };
        let line = match (w.line_or_end(), sent) {
            (Ok(Some(line)), _) => line,
            (Ok(None), Err(e)) => return Err(w.ended(e)),
            (Ok(None), Ok(())) => return Err(w.ended(Error::new(Status::ErrIo, "no reply"))),
            (Err(e), _) => return Err(w.ended(e)),
        };
        if serde_json::from_str::<Ready>(&line).is_err() {
            return Err(w.error_of(&line));
        }
        Ok(w)
    }

    /// The error of a worker that stopped answering: its exit status.
    fn ended(&mut self, e: Error) -> Error {
        drop(self.to.take());
        let status = self
            .child
            .wait()
            .map(|s| s.to_string())
            .unwrap_or_else(|e| e.to_string());
        Error::new(
            Status::ErrState,
            format!(
                "the worker process of round {} stopped ({status}): {}",
                self.round + 1,
                e.message
            ),
        )
    }

    /// The next line, or `None` at the end of the worker's output.
    fn line_or_end(&mut self) -> Result<Option<String>> {
        let mut line = String::new();
        match self.from.read_line(&mut line) {
            Ok(0) => Ok(None),
            Ok(_) => Ok(Some(line)),
            Err(e) => Err(io("cannot read its reply", e)),
        }
    }

    fn line(&mut self) -> Result<String> {
        match self.line_or_end() {
            Ok(Some(line)) => Ok(line),
            Ok(None) => Err(self.ended(Error::new(Status::ErrIo, "no reply"))),
            Err(e) => Err(self.ended(e)),
        }
    }

    fn error_of(&self, line: &str) -> Error {
        match serde_json::from_str::<Reply>(line) {
            Ok(Reply {
                error: Some(m),
                status,
                ..
            }) => Error::new(status_of(status), m),
            _ => Error::new(
                Status::ErrParse,
                format!(
                    "the worker process of round {} replied '{}'",
                    self.round + 1,
                    line.trim()
                ),
            ),
        }
    }

    fn send<T: Serialize>(&mut self, v: &T) -> Result<()> {
        let sent = match &mut self.to {
            Some(to) => send(to, v),
            None => Err(Error::new(Status::ErrState, "its input is closed")),
        };
        sent.map_err(|e| self.ended(e))
    }

    fn run(&mut self, q: &Request) -> Result<RawRun> {
        self.send(q)?;
        let line = self.line()?;
        match serde_json::from_str::<Reply>(&line) {
            Ok(Reply { run: Some(r), .. }) => Ok(r),
            _ => Err(self.error_of(&line)),
        }
    }
}

impl Drop for Worker {
    /// The end of its input ends a worker; the wait keeps no zombie.
    fn drop(&mut self) {
        drop(self.to.take());
        let _ = self.child.wait();
    }
}

/// The workers of one table, one a round, each started when its round
/// first asks for a run and kept until the table ends (the runs for
/// precision after the rounds go to the process of the round they count
/// in).
pub struct Pool {
    cmd: WorkerCommand,
    setup: Setup,
    workers: Vec<Option<Worker>>,
}

impl Pool {
    pub fn new(cmd: WorkerCommand, setup: Setup) -> Pool {
        Pool {
            cmd,
            setup,
            workers: Vec::new(),
        }
    }

    fn run(&mut self, round: usize, q: &Request) -> Result<RawRun> {
        if self.workers.len() <= round {
            self.workers.resize_with(round + 1, || None);
        }
        let w = match &mut self.workers[round] {
            Some(w) => w,
            slot => slot.insert(Worker::start(&self.cmd, &self.setup, round)?),
        };
        w.run(q)
    }

    /// The runner of scene `scene`, whose record runs `local` makes.
    pub fn runner<'a>(&'a mut self, scene: usize, local: &'a SpdRunner) -> Remote<'a> {
        Remote {
            pool: self,
            scene,
            local,
        }
    }
}

/// The runs of one scene: each in the worker of its round, read as the
/// table's own runner reads its runs.
pub struct Remote<'a> {
    pool: &'a mut Pool,
    scene: usize,
    local: &'a SpdRunner,
}

impl Runner for Remote<'_> {
    fn run(&mut self, accel: &str, spec: &RunSpec) -> Result<RunReport> {
        self.run_in_round(accel, spec, 0)
    }

    fn run_in_round(&mut self, accel: &str, spec: &RunSpec, round: usize) -> Result<RunReport> {
        let q = Request {
            scene: self.scene,
            accel: accel.to_string(),
            spec: spec.clone(),
        };
        let raw = self.pool.run(round, &q)?;
        self.local.read(&raw, spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(dir: &std::path::Path) -> Setup {
        Setup::new(&["balls1".into()], &tracer::Options::with_size(8), dir)
    }

    #[test]
    fn a_worker_makes_the_runs_it_is_asked_for_and_says_why_not() {
        let dir = std::env::temp_dir().join(format!("rsa-worker-{}", std::process::id()));
        let q = |scene: usize, spec: RunSpec| {
            serde_json::to_string(&Request {
                scene,
                accel: "bvh".into(),
                spec,
            })
            .unwrap()
        };
        let input = [
            serde_json::to_string(&setup(&dir)).unwrap(),
            q(0, RunSpec::t_r(2)),
            "{not json".into(),
            q(1, RunSpec::t_r(1)),
            q(0, RunSpec::t_rmin(1)),
        ]
        .join("\n");
        let mut out = Vec::new();
        serve(input.as_bytes(), &mut out).unwrap();
        let out = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines.len(), 5, "{out}");
        assert_eq!(lines[0], r#"{"ready":1}"#);
        let reply = |i: usize| serde_json::from_str::<Reply>(lines[i]).unwrap();
        let run = reply(1).run.unwrap();
        let r = RunReport::from_json(&run.report, "T_R(2)").unwrap();
        assert!(r.n_rays > 0 && r.k == 2 && run.cpu > 0.0, "{r:?}");
        assert!(reply(2).error.unwrap().contains("not one"));
        assert_eq!(reply(3).error.as_deref(), Some("no scene 1"));
        // A replay without the record run's trace.
        let e = reply(4);
        assert!(e.run.is_none() && e.status != 0, "{:?}", e);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_worker_that_stops_or_babbles_is_named() {
        let dir = std::env::temp_dir();
        let local = SpdRunner::new(
            "balls1",
            load::load("balls1").unwrap(),
            tracer::Options::with_size(8),
            &dir,
        )
        .unwrap();
        let sh = |script: &str| WorkerCommand {
            program: "/bin/sh".into(),
            args: vec!["-c".into(), script.into()],
        };
        let cases = [
            (
                sh("exit 3"),
                "the worker process of round 2 stopped (exit status: 3)",
            ),
            (
                sh("echo garbage"),
                "the worker process of round 2 replied 'garbage'",
            ),
            (
                sh(r#"read l; echo '{"ready":1}'; read l; echo '{"status":4,"error":"no trace"}'"#),
                "no trace",
            ),
        ];
        for (cmd, want) in cases {
            let mut pool = Pool::new(cmd, setup(&dir));
            let mut remote = pool.runner(0, &local);
            let e = remote.run_in_round("bvh", &RunSpec::t_r(1), 1).unwrap_err();
            assert!(e.message.contains(want), "{}", e.message);
        }
        let mut pool = Pool::new(
            WorkerCommand {
                program: "/no/such/worker".into(),
                args: vec![],
            },
            setup(&dir),
        );
        let e = pool
            .runner(0, &local)
            .run("bvh", &RunSpec::t_r(1))
            .unwrap_err();
        assert!(
            e.message
                .contains("cannot start the worker '/no/such/worker'"),
            "{}",
            e.message
        );
    }
}
