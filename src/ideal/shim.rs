//! Record, replay and verify: what an accel (or a probe) does besides
//! answering, in each mode.
//!
//! - [`Recorder`]: every answer, with the fingerprint of its query, goes to
//!   a per-thread buffer, written to the trace a block at a time; the trace
//!   is renamed to its final name when closed.
//! - [`Replayer`]: the trace read whole at build; each query takes the next
//!   recorded answer (or, keyed, the answer recorded for its fingerprint)
//!   after checking the fingerprint. A trace recorded by more than one
//!   thread is replayed keyed: no other run repeats its order. The first query that does not match
//!   stops the replay: every later query is refused too, and the run is
//!   marked invalid.
//! - [`Verifier`]: the RSA's answer compared with the one recorded for the
//!   same query (looked up by fingerprint, so that a query sequence that
//!   forks after a tie still compares every query it shares with the
//!   trace).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::Mutex;

use crossbeam_utils::CachePadded;
use serde_json::{json, Map, Value};
use thread_local::ThreadLocal;

use crate::error::{Error, Result, Status};
use crate::geometry::{Primitive, Ray, NO_HIT};
use crate::stats::QueryKind;

use super::fingerprint::fingerprint;
use super::trace::{Entry, Header, Trace, TraceWriter, BLOCK_ENTRIES, FORMAT_VERSION};

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Fingerprints are hashes already: the table uses them as they are.
#[derive(Default)]
pub struct PassThrough(u64);

impl Hasher for PassThrough {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) | b as u64;
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = x;
    }
}

type Table<V> = HashMap<u64, V, BuildHasherDefault<PassThrough>>;

fn kind_name(kind: QueryKind) -> &'static str {
    match kind {
        QueryKind::Closest => "closest",
        QueryKind::Any => "any",
    }
}

fn ray_json(ray: &Ray) -> Value {
    json!({
        "org": ray.org.to_array(),
        "dir": ray.dir.to_array(),
        "tmin": ray.tmin,
        "tmax": ray.tmax,
    })
}

fn id_json(id: u32) -> Value {
    if id == NO_HIT {
        Value::Null
    } else {
        id.into()
    }
}

// ---------------------------------------------------------------------------
// record

/// A thread's entries not yet written, their extra bytes, and the
/// [`thread_number`] of the thread that last wrote them (a slot is handed
/// to the next thread started when its thread ends).
type Buffered = (Vec<Entry>, Vec<u8>, u64);

/// A number of the calling thread, never 0 and never given to another
/// thread of the process (a `ThreadId` would cost a reference count per
/// query).
fn thread_number() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(1);
    thread_local!(static NUMBER: u64 = NEXT.fetch_add(1, Relaxed));
    NUMBER.with(|n| *n)
}

/// The writing side of record mode.
pub struct Recorder {
    path: PathBuf,
    writer: Mutex<Option<TraceWriter>>,
    /// One per thread, each on cache lines of its own: the entries and
    /// their extra bytes.
    buffers: ThreadLocal<CachePadded<Mutex<Buffered>>>,
    /// Extra bytes per entry.
    extra: usize,
    recorded: AtomicU64,
    /// Threads that asked (each counted once, however its queries
    /// interleave with the others').
    threads: AtomicU32,
    closed: AtomicBool,
    /// Queries asked after the trace was closed (not recorded).
    late: AtomicU64,
    /// The first failure (the run is then invalid).
    error: Mutex<Option<Error>>,
    /// What closing said: the queries written.
    result: Mutex<Option<u64>>,
}

impl Recorder {
    /// Start recording to `path` answers of the RSA `accel` over the scene
    /// named by `scene_hash`.
    pub fn create(path: &Path, scene_hash: u64, n_obj: u64, accel: &str) -> Result<Recorder> {
        Self::create_extra(path, scene_hash, n_obj, accel, 0)
    }

    /// As [`Recorder::create`], each entry followed by `extra` bytes of
    /// the answer ([`Recorder::push_extra`]).
    pub fn create_extra(
        path: &Path,
        scene_hash: u64,
        n_obj: u64,
        accel: &str,
        extra: u32,
    ) -> Result<Recorder> {
        let header = Header {
            version: FORMAT_VERSION,
            scene_hash,
            n_obj,
            queries: 0,
            accel: accel.to_string(),
            extra,
            threads: 0,
        };
        let writer = TraceWriter::create(path, header)?;
        Ok(Recorder {
            path: path.to_path_buf(),
            writer: Mutex::new(Some(writer)),
            buffers: ThreadLocal::new(),
            extra: extra as usize,
            recorded: AtomicU64::new(0),
            threads: AtomicU32::new(0),
            closed: AtomicBool::new(false),
            late: AtomicU64::new(0),
            error: Mutex::new(None),
            result: Mutex::new(None),
        })
    }

    fn fail(&self, e: Error) {
        lock(&self.error).get_or_insert(e);
    }

    fn flush(&self, buf: &mut Buffered) {
        let (entries, extra, _) = buf;
        if entries.is_empty() {
            return;
        }
        let mut w = lock(&self.writer);
        if let Some(writer) = w.as_mut() {
            if let Err(e) = writer.write_block_extra(entries, extra) {
                self.fail(e);
                // Nothing more can be written: drop the temporary file.
                *w = None;
            }
        }
        entries.clear();
        extra.clear();
    }

    /// Record one answer: `id` (or `NO_HIT`) at distance `t` for the query
    /// `ray` of kind `kind`.
    pub fn push(&self, ray: &Ray, kind: QueryKind, id: u32, t: f32) {
        self.push_extra(ray, kind, id, t, &[])
    }

    /// Record one answer with its extra bytes (as many as the trace was
    /// created with; other lengths fail the recording).
    pub fn push_extra(&self, ray: &Ray, kind: QueryKind, id: u32, t: f32, extra: &[u8]) {
        self.push_keyed(fingerprint(ray, kind), id, t, extra)
    }

    /// As [`Recorder::push_extra`], the entry's fingerprint given: `key`,
    /// for a caller whose query is more than a ray and a kind (the Embree
    /// shim's: the scene asked and the ray's mask too), replayed and
    /// verified by the same key ([`Replayer::next_entry_keyed`],
    /// [`Verifier::check_keyed`]).
    pub fn push_keyed(&self, key: u64, id: u32, t: f32, extra: &[u8]) {
        if self.closed.load(Relaxed) {
            self.late.fetch_add(1, Relaxed);
            return;
        }
        if extra.len() != self.extra {
            self.fail(Error::new(
                Status::ErrState,
                format!(
                    "an answer of {} extra bytes for a trace of {}",
                    extra.len(),
                    self.extra
                ),
            ));
            return;
        }
        let entry = Entry { fp: key, id, t };
        let n = BLOCK_ENTRIES as usize;
        let x = self.extra;
        let buf = self.buffers.get_or(|| {
            CachePadded::new(Mutex::new((
                Vec::with_capacity(n),
                Vec::with_capacity(n * x),
                0,
            )))
        });
        let mut b = lock(buf);
        let me = thread_number();
        if b.2 != me {
            b.2 = me;
            self.threads.fetch_add(1, Relaxed);
        }
        b.0.push(entry);
        b.1.extend_from_slice(extra);
        self.recorded.fetch_add(1, Relaxed);
        if b.0.len() >= n {
            self.flush(&mut b);
        }
    }

    /// Write what is buffered and close the trace under its final name
    /// (once; later calls give the same answer). Returns the queries
    /// written.
    pub fn close(&self) -> Result<u64> {
        let mut result = lock(&self.result);
        if let Some(n) = *result {
            return Ok(n);
        }
        if let Some(e) = lock(&self.error).clone() {
            return Err(e);
        }
        self.closed.store(true, Relaxed);
        for buf in self.buffers.iter() {
            let mut b = lock(buf);
            self.flush(&mut b);
        }
        if let Some(e) = lock(&self.error).clone() {
            return Err(e);
        }
        let writer = lock(&self.writer).take();
        let done = match writer {
            Some(mut w) => {
                w.set_threads(self.threads.load(Relaxed));
                w.finish()
            }
            None => Err(Error::new(
                Status::ErrState,
                format!("trace '{}' was not written", self.path.display()),
            )),
        };
        match done {
            Ok(n) => {
                *result = Some(n);
                Ok(n)
            }
            Err(e) => {
                self.fail(e.clone());
                Err(e)
            }
        }
    }

    pub fn valid(&self) -> bool {
        lock(&self.error).is_none()
    }

    pub fn facts(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("trace".into(), self.path.display().to_string().into());
        m.insert("trace_queries".into(), self.recorded.load(Relaxed).into());
        m.insert("trace_complete".into(), lock(&self.result).is_some().into());
        m.insert("trace_threads".into(), self.threads.load(Relaxed).into());
        let late = self.late.load(Relaxed);
        if late > 0 {
            m.insert("queries_after_close".into(), late.into());
        }
        if let Some(e) = lock(&self.error).as_ref() {
            m.insert("error".into(), e.message.clone().into());
        }
        m
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

// ---------------------------------------------------------------------------
// replay

/// Replay by query order, or by the query's fingerprint (the table gives
/// the index of the entry first recorded for it).
enum Lookup {
    Sequence,
    Keyed(Table<usize>),
}

/// Where one thread of a keyed replay is: its queries asked, and the
/// entry after the one its last query took, which its next query most
/// likely takes (a thread's queries are recorded in its order, a block
/// at a time), so that it is looked up in the table only when it is not
/// there. Each thread stores to its own (a plain load and store, no
/// locked add that the threads would contend for).
#[derive(Default)]
struct Cursor {
    asked: AtomicU64,
    guess: AtomicUsize,
}

/// The reading side of replay mode: the recorded answers, in memory.
pub struct Replayer {
    path: String,
    recorded_accel: String,
    fps: Box<[u64]>,
    ids: Box<[u32]>,
    /// The extra bytes of each entry (`extra_bytes` each).
    extra: Box<[u8]>,
    extra_bytes: usize,
    lookup: Lookup,
    /// The next query's index in the sequence. Only the shooting thread
    /// of a sequence replay writes it: a plain load and store, not a
    /// locked increment.
    next: AtomicUsize,
    /// Keyed: each thread's queries and guess (boxed: the table of
    /// threads is a few hundred bytes that a sequence replay never uses).
    cursors: Box<ThreadLocal<CachePadded<Cursor>>>,
    stopped: AtomicBool,
    /// The message of the first divergence.
    diverged: Mutex<Option<(u64, String)>>,
    /// Queries refused after the replay stopped, the diverging one included.
    refused: AtomicU64,
    /// Keyed: fingerprints recorded twice with different answers.
    conflicts: u64,
    /// Threads that asked the recorded queries (0: not known).
    recorded_threads: u32,
    /// Keyed because the trace was recorded by several threads, not
    /// because the caller asked.
    keyed_by_trace: bool,
}

impl Replayer {
    /// Load `trace` (read before the timed phase), keyed or in sequence.
    /// A trace recorded by more than one thread is replayed keyed whatever
    /// `keyed` says: its order is one interleaving of the threads' queries,
    /// which the next run does not repeat.
    pub fn new(path: &str, trace: Trace, keyed: bool) -> Replayer {
        let recorded_threads = trace.header.threads;
        let keyed_by_trace = !keyed && recorded_threads > 1;
        let keyed = keyed || keyed_by_trace;
        let mut conflicts = 0;
        let lookup = if keyed {
            let mut t: Table<usize> = Table::default();
            t.reserve(trace.len());
            for (i, &fp) in trace.fps.iter().enumerate() {
                if let Some(old) = t.insert(fp, i) {
                    if trace.ids[old] != trace.ids[i] {
                        conflicts += 1;
                    }
                    t.insert(fp, old);
                }
            }
            Lookup::Keyed(t)
        } else {
            Lookup::Sequence
        };
        Replayer {
            path: path.to_string(),
            recorded_accel: trace.header.accel,
            fps: trace.fps.into_boxed_slice(),
            ids: trace.ids.into_boxed_slice(),
            extra: trace.extra.into_boxed_slice(),
            extra_bytes: trace.header.extra as usize,
            lookup,
            next: AtomicUsize::new(0),
            cursors: Box::default(),
            stopped: AtomicBool::new(false),
            diverged: Mutex::new(None),
            refused: AtomicU64::new(0),
            conflicts,
            recorded_threads,
            keyed_by_trace,
        }
    }

    /// The RSA that recorded the trace.
    /// The number of recorded answers.
    pub fn entries(&self) -> usize {
        self.fps.len()
    }

    pub fn recorded_accel(&self) -> &str {
        &self.recorded_accel
    }

    pub fn is_keyed(&self) -> bool {
        matches!(self.lookup, Lookup::Keyed(_))
    }

    /// The recorded answer of this query (an object id or `NO_HIT`), or the
    /// error that stops the replay.
    #[inline]
    pub fn next(&self, ray: &Ray, kind: QueryKind) -> Result<u32> {
        self.next_entry(ray, kind).map(|e| self.ids[e])
    }

    /// As [`Replayer::next`], with the number of the query (counting from
    /// 0), for [`Replayer::test_failed`].
    #[inline]
    pub fn next_numbered(&self, ray: &Ray, kind: QueryKind) -> Result<(usize, u32)> {
        self.next_query(fingerprint(ray, kind), ray, kind)
            .map(|(i, e)| (i, self.ids[e]))
    }

    /// The index of this query's recorded entry (for [`Replayer::id`] and
    /// [`Replayer::extra`]), or the error that stops the replay.
    #[inline]
    pub fn next_entry(&self, ray: &Ray, kind: QueryKind) -> Result<usize> {
        self.next_entry_keyed(fingerprint(ray, kind), ray, kind)
    }

    /// As [`Replayer::next_entry`] for a trace recorded with
    /// [`Recorder::push_keyed`]: the query's key `fp` given (`ray` and
    /// `kind` only name the query when the replay stops).
    #[inline]
    pub fn next_entry_keyed(&self, fp: u64, ray: &Ray, kind: QueryKind) -> Result<usize> {
        self.next_query(fp, ray, kind).map(|(_, e)| e)
    }

    /// The number of this query and the index of its recorded entry, or
    /// the error that stops the replay. Keyed replay counts with one
    /// atomic add, so that threads replaying at once lose no count.
    #[inline]
    fn next_query(&self, fp: u64, ray: &Ray, kind: QueryKind) -> Result<(usize, usize)> {
        let (i, found) = match &self.lookup {
            Lookup::Sequence => {
                let i = self.next.load(Relaxed);
                self.next.store(i + 1, Relaxed);
                match self.fps.get(i) {
                    Some(&rec) if rec == fp => (i, Some(i)),
                    _ => (i, None),
                }
            }
            Lookup::Keyed(t) => {
                let c = self.cursors.get_or_default();
                let asked = c.asked.load(Relaxed);
                c.asked.store(asked + 1, Relaxed);
                let guess = c.guess.load(Relaxed);
                let found = match self.fps.get(guess) {
                    Some(&rec) if rec == fp => Some(guess),
                    _ => t.get(&fp).copied(),
                };
                if let Some(e) = found {
                    c.guess.store(e + 1, Relaxed);
                }
                (asked as usize, found)
            }
        };
        match found {
            Some(e) if !self.stopped.load(Relaxed) => Ok((i, e)),
            _ => Err(self.diverge(i, fp, ray, kind)),
        }
    }

    /// Stop the replay at query `i`, whose recorded object `id` the one
    /// intersection test no longer hits: the geometry answers otherwise
    /// than when the trace was recorded (a user object that changed), so
    /// a miss here would be an answer the trace does not vouch for.
    #[cold]
    #[inline(never)]
    pub fn test_failed(&self, i: usize, id: u32, ray: &Ray, kind: QueryKind) -> Error {
        self.refused.fetch_add(1, Relaxed);
        self.record_divergence(
            i,
            format!(
                "the recorded object {id} is not hit by the {} query {} (the geometry changed since the recording)",
                kind_name(kind),
                ray_json(ray)
            ),
        )
    }

    /// The first divergence stops the replay; later ones only repeat its
    /// message.
    fn record_divergence(&self, i: usize, why: String) -> Error {
        // Keyed, `i` counts the queries of the asking thread: the number
        // that means something to a reader is the count of all.
        let i = match self.lookup {
            Lookup::Sequence => i,
            Lookup::Keyed(_) => self.asked().saturating_sub(1) as usize,
        };
        let mut d = lock(&self.diverged);
        if d.is_none() {
            *d = Some((
                i as u64,
                format!(
                    "replay of '{}' diverged at query {i} (counting from 0): {why}; the trace answers no further query and the run is invalid",
                    self.path
                ),
            ));
            self.stopped.store(true, Relaxed);
        }
        Error::new(Status::ErrTraceMismatch, d.as_ref().unwrap().1.clone())
    }

    /// The object id recorded in entry `e`.
    #[inline]
    pub fn id(&self, e: usize) -> u32 {
        self.ids[e]
    }

    /// The extra bytes recorded in entry `e` (empty for a version 1 trace).
    #[inline]
    pub fn extra(&self, e: usize) -> &[u8] {
        &self.extra[e * self.extra_bytes..(e + 1) * self.extra_bytes]
    }

    /// Extra bytes per entry of the trace.
    pub fn extra_bytes(&self) -> usize {
        self.extra_bytes
    }

    /// Stop the replay at the query just asked, with `why` (an answer the
    /// caller cannot give back from the trace): the run is invalid.
    pub fn stop(&self, why: &str) -> Error {
        self.refused.fetch_add(1, Relaxed);
        let i = self.asked().saturating_sub(1) as usize;
        let mut d = lock(&self.diverged);
        if d.is_none() {
            *d = Some((
                i as u64,
                format!(
                    "replay of '{}' stopped at query {i} (counting from 0): {why}; the trace answers no further query and the run is invalid",
                    self.path
                ),
            ));
            self.stopped.store(true, Relaxed);
        }
        Error::new(Status::ErrTraceMismatch, d.as_ref().unwrap().1.clone())
    }

    #[cold]
    #[inline(never)]
    fn diverge(&self, i: usize, fp: u64, ray: &Ray, kind: QueryKind) -> Error {
        self.refused.fetch_add(1, Relaxed);
        if lock(&self.diverged).is_none() {
            let why = match &self.lookup {
                Lookup::Keyed(_) => format!(
                    "the {} query {:?} (fingerprint {fp:016x}) was never recorded",
                    kind_name(kind),
                    ray_json(ray).to_string()
                ),
                Lookup::Sequence if i >= self.fps.len() => format!(
                    "the program asks more queries than the {} recorded",
                    self.fps.len()
                ),
                Lookup::Sequence => format!(
                    "the program asked another query than was recorded: {} {} (fingerprint {fp:016x}, recorded {:016x}); when its queries come from several threads, their order changes from run to run: replay keyed (RSA_REPLAY=keyed, or replay=keyed in the run options), or record and replay with one thread",
                    kind_name(kind),
                    ray_json(ray),
                    self.fps[i]
                ),
            };
            return self.record_divergence(i, why);
        }
        self.record_divergence(i, String::new())
    }

    pub fn valid(&self) -> bool {
        !self.stopped.load(Relaxed)
    }

    /// Queries asked so far, by all threads.
    fn asked(&self) -> u64 {
        match self.lookup {
            Lookup::Sequence => self.next.load(Relaxed) as u64,
            Lookup::Keyed(_) => self.cursors.iter().map(|c| c.asked.load(Relaxed)).sum(),
        }
    }

    /// Queries answered from the trace.
    pub fn answered(&self) -> u64 {
        let asked = self.asked();
        asked - self.refused.load(Relaxed).min(asked)
    }

    pub fn facts(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("trace".into(), self.path.clone().into());
        m.insert("trace_accel".into(), self.recorded_accel.clone().into());
        m.insert(
            "replay".into(),
            if self.is_keyed() { "keyed" } else { "sequence" }.into(),
        );
        if self.recorded_threads > 0 {
            m.insert("trace_threads".into(), self.recorded_threads.into());
        }
        if self.keyed_by_trace {
            m.insert(
                "replay_keyed_because".into(),
                format!(
                    "the trace was recorded by {} threads, whose queries come in another order each run",
                    self.recorded_threads
                )
                .into(),
            );
        }
        m.insert("trace_queries".into(), (self.fps.len() as u64).into());
        let answered = self.answered();
        m.insert("replay_answered".into(), answered.into());
        if !self.is_keyed() {
            m.insert(
                "replay_unused".into(),
                (self.fps.len() as u64).saturating_sub(answered).into(),
            );
        }
        if self.conflicts > 0 {
            m.insert("replay_conflicts".into(), self.conflicts.into());
        }
        match lock(&self.diverged).as_ref() {
            Some((i, msg)) => {
                m.insert("diverged_at".into(), (*i).into());
                m.insert("replay_refused".into(), self.refused.load(Relaxed).into());
                m.insert("error".into(), msg.clone().into());
            }
            None => {
                m.insert("diverged_at".into(), Value::Null);
            }
        }
        m
    }
}

/// The intersection tests a replay over `prims` makes, by name
/// ([`Primitive::kind_name`], sorted, each once; zero-area primitives,
/// never recorded as hit, left out): what tells whether two replays of
/// one program are the same ideal RSA.
pub fn test_kinds(prims: &[Primitive]) -> Vec<&'static str> {
    let mut kinds: Vec<&'static str> = prims
        .iter()
        .filter(|p| !matches!(p, Primitive::ZeroArea(_)))
        .map(Primitive::kind_name)
        .collect();
    kinds.sort_unstable();
    kinds.dedup();
    kinds
}

// ---------------------------------------------------------------------------
// verify

/// How many differing queries the report lists.
pub const FIRST_DIFFERENCES: usize = 10;

/// Whether two distances are the same, for ties.
pub fn same_distance(a: f32, b: f32) -> bool {
    if !(a.is_finite() && b.is_finite()) {
        return false;
    }
    (a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1e-6)
}

/// The comparing side of verify mode.
pub struct Verifier {
    path: String,
    recorded_accel: String,
    table: Table<(u32, f32)>,
    queries: AtomicU64,
    compared: AtomicU64,
    differences: AtomicU64,
    ties: AtomicU64,
    unmatched: AtomicU64,
    first: Mutex<Vec<Value>>,
    first_ties: Mutex<Vec<Value>>,
}

impl Verifier {
    pub fn new(path: &str, trace: Trace) -> Verifier {
        let mut table: Table<(u32, f32)> = Table::default();
        table.reserve(trace.len());
        for i in 0..trace.len() {
            table
                .entry(trace.fps[i])
                .or_insert((trace.ids[i], trace.ts[i]));
        }
        Verifier {
            path: path.to_string(),
            recorded_accel: trace.header.accel,
            table,
            queries: AtomicU64::new(0),
            compared: AtomicU64::new(0),
            differences: AtomicU64::new(0),
            ties: AtomicU64::new(0),
            unmatched: AtomicU64::new(0),
            first: Mutex::new(Vec::new()),
            first_ties: Mutex::new(Vec::new()),
        }
    }

    /// Compare the answer `id` (`NO_HIT` for none; for an any-hit query
    /// any object id means "blocked") at distance `t` with the recorded one.
    pub fn check(&self, ray: &Ray, kind: QueryKind, id: u32, t: f32) {
        self.check_keyed(fingerprint(ray, kind), ray, kind, id, t)
    }

    /// As [`Verifier::check`] for a trace recorded with
    /// [`Recorder::push_keyed`]: the answer compared with the one recorded
    /// under `key`.
    pub fn check_keyed(&self, key: u64, ray: &Ray, kind: QueryKind, id: u32, t: f32) {
        let q = self.queries.fetch_add(1, Relaxed);
        let Some(&(rec_id, rec_t)) = self.table.get(&key) else {
            self.unmatched.fetch_add(1, Relaxed);
            return;
        };
        self.compared.fetch_add(1, Relaxed);
        let (now_hit, rec_hit) = (id != NO_HIT, rec_id != NO_HIT);
        let entry = || {
            json!({
                "query": q,
                "kind": kind_name(kind),
                "ray": ray_json(ray),
                "recorded": {"id": id_json(rec_id), "t": rec_t},
                "answered": {"id": id_json(id), "t": t},
            })
        };
        if now_hit != rec_hit {
            self.difference(entry());
            return;
        }
        if !now_hit || kind == QueryKind::Any || id == rec_id {
            return;
        }
        if same_distance(t, rec_t) {
            self.ties.fetch_add(1, Relaxed);
            let mut f = lock(&self.first_ties);
            if f.len() < FIRST_DIFFERENCES {
                f.push(entry());
            }
        } else {
            self.difference(entry());
        }
    }

    fn difference(&self, e: Value) {
        self.differences.fetch_add(1, Relaxed);
        let mut f = lock(&self.first);
        if f.len() < FIRST_DIFFERENCES {
            f.push(e);
        }
    }

    pub fn differences(&self) -> u64 {
        self.differences.load(Relaxed)
    }

    pub fn ties(&self) -> u64 {
        self.ties.load(Relaxed)
    }

    pub fn facts(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("trace".into(), self.path.clone().into());
        m.insert("trace_accel".into(), self.recorded_accel.clone().into());
        m.insert("compared".into(), self.compared.load(Relaxed).into());
        m.insert("differences".into(), self.differences().into());
        m.insert("ties".into(), self.ties().into());
        m.insert("unmatched".into(), self.unmatched.load(Relaxed).into());
        m.insert(
            "first_differences".into(),
            Value::Array(lock(&self.first).clone()),
        );
        m.insert(
            "first_ties".into(),
            Value::Array(lock(&self.first_ties).clone()),
        );
        m
    }
}

/// Read the trace at `path` for replay or verify over the scene named by
/// `scene_hash` (0: no scene to check, as for a probe), refusing a trace of
/// another scene with `ErrTraceMismatch`.
pub fn load(path: &str, scene_hash: u64, n_obj: u64) -> Result<Trace> {
    let trace = Trace::read(Path::new(path))?;
    let h = &trace.header;
    if scene_hash != 0 && (h.scene_hash != scene_hash || h.n_obj != n_obj) {
        return Err(Error::new(
            Status::ErrTraceMismatch,
            format!(
                "trace '{path}' was recorded on another scene (scene hash {:016x}, {} objects; this scene {scene_hash:016x}, {n_obj} objects)",
                h.scene_hash, h.n_obj
            ),
        ));
    }
    Ok(trace)
}
