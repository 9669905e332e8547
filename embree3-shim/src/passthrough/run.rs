//! The modes of a passthrough run (`RSA_ACCEL=embree`), driven by the
//! environment as librsa's accels are (`RSA_MODE`, `RSA_TRACE`, `RSA_K`,
//! `RSA_COUNT`, `RSA_REPLAY=keyed`, `RSA_REPORT`), so that multiple run
//! profiling (`rayshoot profile --preload embree3 --accel embree`) gives
//! Θ for Embree itself:
//!
//! - normal: every call forwarded. With `RSA_REPORT` the queries and hits
//!   are counted per thread and a sample of the query calls timed by the
//!   in-library clock (`t_inside`; [`crate::base::countdown`], the one-ray
//!   calls counted in assembly, [`crate::passthrough::counted1`]); without it nothing
//!   would read the counts, and nothing is added to Embree's calls but
//!   the forwarding.
//! - record: Embree answers, and every answer goes to the trace with its
//!   query's key ([`super::answer::query_key`]: the ray, the query kind, the ray's mask
//!   and the scene asked) and, in the entry's extra bytes (read from
//!   trace format version 2 on), Embree's whole answer: `tfar`, `u`, `v`, `Ng`, `geomID`,
//!   `primID`, `instID` as bits, and the scene and the mask of the query
//!   ([`super::answer::Answer`]). A replayed program must see
//!   bit-identical hits, or its shadow and reflection rays differ and the
//!   replay diverges. For an occluded ray, the object recorded is the
//!   closest blocker, found by one more (untimed) `rtcIntersect1` on a copy
//!   of the ray.
//! - replay: the ideal RSA. No Embree query is made: each query takes its
//!   recorded answer, performs exactly one intersection test (K times with
//!   `RSA_K`, counted once, through librsa's [`rsa::stats::Ctx::test`]) with the
//!   recorded triangle in the test Embree gives the scene, the one swap
//!   mode gives librsa's accels ([`super::tables::table_of`]: Embree's Möller-Trumbore
//!   variant, or with `RTC_SCENE_FLAG_ROBUST` the watertight test), so
//!   that Embree and librsa's accels profiled on one program have one
//!   ideal RSA (a quad's triangle is the one its recorded `u + v` falls
//!   in; a recorded miss tests nothing), and writes the recorded answer into the caller's ray and
//!   hit. For that the shim keeps, beside forwarding, the geometry types,
//!   buffers and attachments it sees, and reads the triangles of a scene
//!   at its `rtcCommitScene` ([`super::tables::Table`]). A scene with geometry other than
//!   triangles and quads (user geometry, instances, curves, ...) or with a
//!   buffer set through `rtcSetGeometryBuffer` is refused at its commit
//!   in replay and verify mode: the ideal RSA cannot test its primitives
//!   (an application's user-geometry callback expects Embree's internal
//!   context, which a replay does not have), and the run is invalid with a
//!   message that says why.
//! - verify: Embree answers and each answer is compared with the trace's
//!   (librsa's [`Verifier`]: differences, ties).
//!
//! A replay does not call the application's filter functions: the
//! recorded answer is the one they let through, but a filter with side
//! effects (the conformance program's counter of rejections) sees none.
//! librsa's fingerprint of a query covers its ray and kind; an Embree
//! query is also the ray's mask and the scene, so the trace's key covers
//! both, the scene by an identity that is the same in the record and the
//! replay of a deterministic program ([`super::tables::Table::ident`]: its place in the
//! order of first commits and its state at its last commit). Keyed replay
//! and verify, which look answers up by key, then tell apart the same ray
//! shot at two scenes, with two masks, or at a scene before and after a
//! change (they confused 8 of the conformance program's 34 queries when
//! the key was librsa's fingerprint; a trace of that kind, 40 bytes of
//! answer an entry, is refused). A program whose threads first commit its
//! scenes in an order that changes from run to run gets other ordinals in
//! the replay, whose queries are then not found: the replay stops, with
//! the query that was not recorded.
//!
//! The trace and the run are the process's: the trace is opened (record)
//! or read (replay, verify) at the first `rtcCommitScene`, with the hash
//! of that scene's triangles in its header; `T_B` is the time of that
//! commit and `T_R` runs from its end to exit, in wall-clock and process
//! CPU time, as librsa measures an accel from its build. Embree does not
//! expose its data structure nor its traversal: Sigma and `N_TS` are
//! reported unknown, and so are Embree's intersection tests (`N_IT`),
//! which the `T_R(K)` runs cannot repeat either; the report says so
//! (`tests_repeatable: false`), and the profile driver solves only what
//! the equations then give.

use std::collections::{BTreeSet, HashMap};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

use rsa::ideal::shim::{Recorder, Replayer, Verifier};
use rsa::run::procedure::process_cpu;
use rsa::run::spec::{self, Mode, RunOptions};
use rsa::stats::clock;

use crate::base::countdown::{self, CLOCK_SAMPLE, INTERRUPTED_NS};
use crate::base::real::Real;

use super::tables::{Table, Track};

pub(super) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// What a query does, decided once.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum PMode {
    /// Forward only: normal mode without `RSA_REPORT`, where no count
    /// would ever be read (the benchmark's path, as fast as stock Embree
    /// within the noise; docs/measurements.md).
    Normal,
    /// Forward, count per thread and time each call: normal mode with a
    /// report asked for (the profile's `T_R` runs).
    Timed,
    Record,
    Replay,
    Verify,
}

pub(super) enum Shim {
    None,
    Record(Box<Recorder>),
    Replay(Replayer),
    Verify(Verifier),
}

/// When the run started: the end of the first commit.
pub(super) struct Started {
    pub(super) at: Instant,
    pub(super) cpu: Duration,
    pub(super) t_b: f64,
    pub(super) n_obj: u64,
}

/// The passthrough run of the process.
pub struct Pass {
    pub real: &'static Real,
    pub mode: PMode,
    /// Normal mode with the caller's ray masks as they are: a query is one
    /// tail call into Embree. (With `RSA_EMBREE_MASKS=ignore` the rays go
    /// through [`crate::passthrough::masks_open`] in every mode.)
    pub(super) fast: bool,
    /// Normal mode with a report, masks as they are: forward, count and
    /// sometimes time, inline in the export. (With masks opened the same
    /// counting runs out of line, in `*_modes`: folding the two into one
    /// path with a branch on the masks cost 13-23 more instructions a
    /// query under callgrind, 68-78 instead of 55.)
    pub(super) timed_plain: bool,
    pub(super) run: RunOptions,
    /// One query call in `clock_mask + 1` is timed.
    pub(super) clock_mask: u32,
    /// A timed call longer than this a query was interrupted
    /// ([`INTERRUPTED_NS`]).
    pub(super) interrupted_ticks: u64,
    pub(super) loaded: (Instant, Duration),
    pub(super) track: Mutex<Track>,
    /// Tables of committed scenes, until the scene is recommitted or its
    /// last reference released.
    pub(super) tables: Mutex<HashMap<usize, Arc<Table>>>,
    pub(super) shim: OnceLock<Shim>,
    /// The intersection tests the scenes' tables make
    /// ([`rsa::ideal::shim::test_kinds`]), for the report of a replay.
    pub(super) test_kinds: Mutex<BTreeSet<&'static str>>,
    pub(super) started: OnceLock<Started>,
    /// What makes the run invalid besides the shim's own state.
    pub(super) error: Mutex<Option<String>>,
    pub(super) refused: AtomicBool,
    pub(super) finished: AtomicBool,
}

pub(super) fn env(k: &str) -> Option<String> {
    std::env::var(k).ok()
}

impl Pass {
    pub fn new(real: &'static Real) -> Result<Pass, String> {
        // RSA_ACCEL is "embree", with run options after `;` as librsa
        // takes them ("embree;mode=replay;trace=t.rsat").
        let spec = spec::parse(None, "embree", &env).map_err(|e| e.message)?;
        let run = spec.run;
        let mode = match run.mode {
            Mode::Normal if run.report.is_some() => PMode::Timed,
            Mode::Normal => PMode::Normal,
            Mode::Record => PMode::Record,
            Mode::Replay => PMode::Replay,
            Mode::Verify => PMode::Verify,
        };
        if mode != PMode::Normal {
            // Calibrated before anything is timed.
            clock::clock();
        }
        if matches!(mode, PMode::Record | PMode::Replay | PMode::Verify) && run.trace.is_none() {
            return Err(format!(
                "mode '{}' needs a trace file (RSA_TRACE)",
                run.mode.name()
            ));
        }
        let rate = countdown::rate_from_env(CLOCK_SAMPLE);
        // The direct paths leave the caller's rays alone: no masks
        // opened, no answer logged.
        let plain = crate::base::mode::masks_apply() && !crate::base::answers::enabled();
        Ok(Pass {
            real,
            mode,
            fast: mode == PMode::Normal && plain,
            timed_plain: mode == PMode::Timed && plain,
            run,
            clock_mask: rate - 1,
            interrupted_ticks: if mode == PMode::Normal {
                u64::MAX
            } else {
                clock::ticks_in_ns(INTERRUPTED_NS)
            },
            loaded: (Instant::now(), process_cpu()),
            track: Mutex::new(Track::default()),
            tables: Mutex::new(HashMap::new()),
            shim: OnceLock::new(),
            test_kinds: Mutex::new(BTreeSet::new()),
            started: OnceLock::new(),
            error: Mutex::new(None),
            refused: AtomicBool::new(false),
            finished: AtomicBool::new(false),
        })
    }

    /// Whether a one-ray query is nothing but the call to Embree (normal
    /// mode, no report, the caller's masks as they are).
    pub fn forwards_plain(&self) -> bool {
        self.fast
    }

    /// Whether a one-ray query is the call to Embree, counted and
    /// sometimes timed, and nothing else (normal mode with a report, the
    /// caller's masks as they are).
    pub fn counts_plain(&self) -> bool {
        self.timed_plain
    }

    /// Whether a packet or stream call goes to Embree whole (normal mode:
    /// the program's own call, whose speed `T_R` measures), or lane by lane
    /// through the one-ray path (record, replay and verify keep one answer
    /// per ray; masks opened).
    pub fn forwards_whole(&self) -> bool {
        matches!(self.mode, PMode::Normal | PMode::Timed) && crate::base::mode::masks_apply()
    }

    /// Whether the queries are counted (a report was asked for).
    pub fn counting(&self) -> bool {
        self.mode != PMode::Normal
    }

    pub(super) fn tracks(&self) -> bool {
        matches!(self.mode, PMode::Record | PMode::Replay | PMode::Verify)
    }

    pub(super) fn fail(&self, msg: String) {
        let mut e = lock(&self.error);
        if e.is_none() {
            eprintln!("rsa_embree3: {msg}");
            *e = Some(msg);
        }
    }
}
