//! An application's own RSA, measured through probe calls (API.md, "An
//! application's own RSA: probes").
//!
//! The application brackets each query with [`Probe::begin`] and
//! [`Probe::answer`] and reports the operations of its own traversal in
//! between ([`Probe::step`], [`Probe::test`]); in replay mode it tests only
//! the object [`Probe::replay_next`] names instead. The counters, the
//! in-library clock (here: the time from `begin` to `answer`, the time
//! inside the application's RSA), the modes, the trace files and the
//! report are those of [`crate::run::Accel`], so the profiling driver
//! measures a probe as it measures an accel.
//!
//! A query's state is per thread, so any number of threads may each run
//! their own query through one probe at once.

use std::cell::RefCell;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::sync::Mutex;
use std::time::Instant;

use crossbeam_utils::CachePadded;
use serde_json::{Map, Value};
use thread_local::ThreadLocal;

use super::procedure::{next_number, process_cpu, trace_path, Tp};
use super::spec::{self, Mode, Replay, RunOptions};
use crate::error::{Error, Result, Status};
use crate::geometry::{Ray, NO_HIT};
use crate::report::output::{make_output, output_json, OutputParts};
use crate::report::Output;
use crate::stats::{Counting, Instrument, NodeKind, QueryKind, Sigma, ThreadCounters};

use crate::ideal::shim::{self, Recorder, Replayer, Verifier};
use crate::stats::clock::{self, InsideClock, Start};

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// One thread's query under way.
#[derive(Clone, Copy)]
struct Current {
    active: bool,
    /// This query was refused (an invalid ray, or a replay that
    /// diverged): its answer is ignored, the error stays the one `begin`
    /// set.
    refused: bool,
    kind: QueryKind,
    ray: Ray,
    counts: Counting,
    start: Start,
    replay_id: u32,
    /// The number of this query in the replay.
    replay_query: usize,
}

impl Default for Current {
    fn default() -> Self {
        Current {
            active: false,
            refused: false,
            kind: QueryKind::Closest,
            ray: Ray::new(glam::Vec3::ZERO, glam::Vec3::Z, 0.0, 0.0),
            counts: Counting::default(),
            start: Start::none(),
            replay_id: NO_HIT,
            replay_query: 0,
        }
    }
}

enum ProbeShim {
    None,
    Record(Box<Recorder>),
    Replay(Box<Replayer>),
    Verify(Box<Verifier>),
}

/// The measuring side of an application's own RSA.
pub struct Probe {
    name: String,
    run: RunOptions,
    shim: ProbeShim,
    report_path: Option<String>,
    counters: ThreadCounters,
    inside: InsideClock,
    /// One per thread, each on cache lines of its own.
    current: ThreadLocal<CachePadded<RefCell<Current>>>,
    sigma: Mutex<Sigma>,
    t_b: Mutex<f64>,
    n_obj: AtomicU64,
    /// Where T_R starts without a bracket: the creation of the probe, or
    /// the report of its build time.
    ready: Mutex<(Instant, std::time::Duration)>,
    tp: Mutex<Tp>,
    /// Probe calls out of order (an answer without a begin, ...).
    misuse: AtomicU64,
}

impl Probe {
    /// A probe named `name` (NULL or "": "probe"), with run options after a
    /// `;` as in an accel string and from the environment (`RSA_MODE`,
    /// `RSA_TRACE`, `RSA_K`, ...).
    pub fn new(name: Option<&str>, env: &dyn Fn(&str) -> Option<String>) -> Result<Probe> {
        let text = match name.map(str::trim) {
            Some(n) if !n.is_empty() => n.to_string(),
            _ => "probe".to_string(),
        };
        // RSA_ACCEL names a built-in RSA, never a probe.
        let env = |k: &str| if k == "RSA_ACCEL" { None } else { env(k) };
        let spec = spec::parse(Some(&text), "probe", &env)?;
        let name = text
            .split(';')
            .next()
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .unwrap_or("probe")
            .to_string();
        let run = spec.run;
        clock::clock();
        let nth = next_number();
        let shim = match run.mode {
            Mode::Normal => ProbeShim::None,
            Mode::Record => ProbeShim::Record(Box::new(Recorder::create(
                Path::new(&trace_path(&run, nth)?),
                0,
                0,
                &name,
            )?)),
            Mode::Replay => {
                let path = trace_path(&run, nth)?;
                let trace = shim::load(&path, 0, 0)?;
                ProbeShim::Replay(Box::new(Replayer::new(
                    &path,
                    trace,
                    run.replay == Replay::Keyed,
                )))
            }
            Mode::Verify => {
                let path = trace_path(&run, nth)?;
                ProbeShim::Verify(Box::new(Verifier::new(&path, shim::load(&path, 0, 0)?)))
            }
        };
        let report_path = run.report.clone().map(|p| {
            if run.report_from_option || nth == 0 {
                p
            } else {
                format!("{p}.{nth}")
            }
        });
        Ok(Probe {
            name,
            run,
            shim,
            report_path,
            counters: ThreadCounters::new(),
            inside: InsideClock::new(),
            current: ThreadLocal::new(),
            sigma: Mutex::new(Sigma::default()),
            t_b: Mutex::new(0.0),
            n_obj: AtomicU64::new(0),
            ready: Mutex::new((Instant::now(), process_cpu())),
            tp: Mutex::new(Tp::default()),
            misuse: AtomicU64::new(0),
        })
    }

    fn current(&self) -> &RefCell<Current> {
        self.current
            .get_or(|| CachePadded::new(RefCell::new(Current::default())))
    }

    /// Sigma of the application's data structure.
    pub fn set_sigma(&self, s: Sigma) {
        *lock(&self.sigma) = s;
    }

    /// T_B, as the application measured it; T_R (without a bracket)
    /// starts now.
    pub fn set_build_time(&self, seconds: f64) {
        *lock(&self.t_b) = seconds;
        *lock(&self.ready) = (Instant::now(), process_cpu());
    }

    /// N_OBJ: how many objects the application's RSA holds.
    pub fn set_objects(&self, n: u64) {
        self.n_obj.store(n, Relaxed);
    }

    /// Start a query. An invalid ray is counted as an invalid query and
    /// leaves no query under way; in replay mode a query that does not
    /// match the trace stops the replay (the error says where).
    pub fn begin(&self, ray: &Ray, kind: QueryKind) -> Result<()> {
        let start = self.inside.start();
        let mut c = self.current().borrow_mut();
        if c.active {
            self.misuse.fetch_add(1, Relaxed);
        }
        c.active = false;
        c.refused = false;
        if let Some(why) = ray.invalid_reason() {
            self.counters.add_invalid(1);
            c.refused = true;
            return Err(Error::invalid(why));
        }
        let (mut replay_query, mut replay_id) = (0, NO_HIT);
        if let ProbeShim::Replay(r) = &self.shim {
            match r.next_numbered(ray, kind) {
                Ok(q) => (replay_query, replay_id) = q,
                Err(e) => {
                    c.refused = true;
                    return Err(e);
                }
            }
        }
        *c = Current {
            active: true,
            refused: false,
            kind,
            ray: *ray,
            counts: Counting::default(),
            start,
            replay_id,
            replay_query,
        };
        Ok(())
    }

    /// One traversal step into a node of `kind`.
    #[inline]
    pub fn step(&self, kind: NodeKind) {
        if self.run.count {
            self.current().borrow_mut().counts.step(kind);
        }
    }

    /// One intersection test done (counted once, whatever K).
    #[inline]
    pub fn test(&self, success: bool) {
        if self.run.count {
            self.current().borrow_mut().counts.test(success);
        }
    }

    /// Whether the counting is on: when it is off (the timed runs), the
    /// application may skip its `step` and `test` calls, which then count
    /// nothing anyway.
    pub fn counting(&self) -> bool {
        self.run.count
    }

    /// How many times the application is to perform each test.
    pub fn k(&self) -> u32 {
        self.run.k
    }

    pub fn replaying(&self) -> bool {
        matches!(self.shim, ProbeShim::Replay(_))
    }

    /// The recorded answer of the query under way, or `NO_HIT`.
    pub fn replay_next(&self) -> u32 {
        let c = self.current().borrow();
        if c.active {
            c.replay_id
        } else {
            NO_HIT
        }
    }

    /// End the query under way with its answer (`NO_HIT` for none; for an
    /// any-hit query the object that blocks), at distance `t` (NaN when
    /// not known; verify then cannot tell ties from differences).
    pub fn answer(&self, id: u32, t: f32) -> Result<()> {
        let c = {
            let mut cur = self.current().borrow_mut();
            if cur.refused {
                // The replay stopped at this query: begin said so.
                cur.refused = false;
                return Ok(());
            }
            if !cur.active {
                self.misuse.fetch_add(1, Relaxed);
                return Err(Error::new(
                    Status::ErrState,
                    "an answer without a query under way (call rsa_probe_begin first)",
                ));
            }
            cur.active = false;
            *cur
        };
        let hit = id != NO_HIT;
        if let ProbeShim::Replay(r) = &self.shim {
            // The application tested the recorded object and missed it:
            // its geometry is no longer the recorded one.
            if c.replay_id != NO_HIT && !hit {
                let e = r.test_failed(c.replay_query, c.replay_id, &c.ray, c.kind);
                self.inside.stop(c.start, 1);
                return Err(e);
            }
        }
        if self.run.count {
            self.counters.add_query(c.kind, hit, &c.counts);
        } else {
            self.counters.add_uncounted(c.kind, 1, hit as u64);
        }
        match &self.shim {
            ProbeShim::Record(r) => r.push(&c.ray, c.kind, id, t),
            ProbeShim::Verify(v) => v.check(&c.ray, c.kind, id, t),
            _ => {}
        }
        self.inside.stop(c.start, 1);
        Ok(())
    }

    pub fn tp_begin(&self) {
        lock(&self.tp).begin();
    }

    pub fn tp_end(&self) {
        lock(&self.tp).end();
    }

    pub fn valid(&self) -> bool {
        match &self.shim {
            ProbeShim::Replay(r) => r.valid(),
            ProbeShim::Record(r) => r.valid(),
            _ => true,
        }
    }

    /// The report so far. In replay mode Sigma is the ideal RSA's: zero.
    pub fn output(&self) -> Output {
        let (accel, sigma) = match &self.shim {
            ProbeShim::Replay(r) => (format!("ideal({})", r.recorded_accel()), Sigma::default()),
            _ => (self.name.clone(), *lock(&self.sigma)),
        };
        let t_r = lock(&self.tp).seconds(lock(&self.ready).0);
        let totals = self.counters.merged();
        let t_inside = self.inside.seconds(totals.all().queries);
        make_output(OutputParts {
            accel,
            n_obj: self.n_obj.load(Relaxed),
            // The application's objects are its own: none known as such.
            n_degenerate: 0,
            sigma,
            totals,
            t_inside,
            counting: self.run.count,
            t_b: *lock(&self.t_b),
            t_r,
            mode: self.run.mode as u32,
            mode_name: self.run.mode.name(),
            k: self.run.k,
            valid: self.valid(),
            details: serde_json::json!({ "probe": true }),
        })
    }

    pub fn mode_facts(&self) -> Map<String, Value> {
        let mut m = match &self.shim {
            ProbeShim::None => Map::new(),
            ProbeShim::Record(r) => r.facts(),
            ProbeShim::Replay(r) => r.facts(),
            ProbeShim::Verify(v) => v.facts(),
        };
        let cpu = lock(&self.tp).cpu_seconds(lock(&self.ready).1);
        m.insert("t_r_cpu".into(), cpu.into());
        m.insert("t_inside_threads".into(), self.inside.threads().into());
        m.insert("clock_sample".into(), clock::sample_rate().into());
        m.insert("clock_overhead_ns".into(), clock::overhead_ns().into());
        let misuse = self.misuse.load(Relaxed);
        if misuse > 0 {
            m.insert("probe_misuse".into(), misuse.into());
        }
        m
    }

    pub fn report_json(&self) -> String {
        output_json(&self.output(), self.mode_facts())
    }

    /// The mode this probe runs in.
    pub fn mode(&self) -> Mode {
        self.run.mode
    }

    pub fn report_path(&self) -> Option<&str> {
        self.report_path.as_deref()
    }

    /// Write the JSON report to `RSA_REPORT` (or `report=`), when set.
    pub fn write_report(&self) -> Result<()> {
        match &self.report_path {
            None => Ok(()),
            Some(p) => crate::report::write_whole(Path::new(p), self.report_json().as_bytes()),
        }
    }

    /// Record mode: close the trace under its final name (also done when
    /// the probe is dropped).
    pub fn close_trace(&self) -> Result<u64> {
        match &self.shim {
            ProbeShim::Record(r) => r.close(),
            _ => Ok(0),
        }
    }
}
