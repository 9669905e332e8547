//! The modes of a passthrough run (`RSA_ACCEL=embree`), driven by the
//! environment as librsa's accels are (`RSA_MODE`, `RSA_TRACE`, `RSA_K`,
//! `RSA_COUNT`, `RSA_REPLAY=keyed`, `RSA_REPORT`), so that multiple run
//! profiling (`rayshoot profile --preload embree3 --accel embree`) gives
//! Θ for Embree itself:
//!
//! - normal: every call forwarded. With `RSA_REPORT` the queries and hits
//!   are counted per thread and a sample of the query calls timed by the
//!   in-library clock (`t_inside`; [`crate::countdown`], the one-ray
//!   calls counted in assembly, [`crate::counted1`]); without it nothing
//!   would read the counts, and nothing is added to Embree's calls but
//!   the forwarding.
//! - record: Embree answers, and every answer goes to the trace with its
//!   query's key ([`query_key`]: the ray, the query kind, the ray's mask
//!   and the scene asked) and, in the entry's extra bytes (read from
//!   trace format version 2 on), Embree's whole answer: `tfar`, `u`, `v`, `Ng`, `geomID`,
//!   `primID`, `instID` as bits, and the scene and the mask of the query
//!   ([`Answer`]). A replayed program must see
//!   bit-identical hits, or its shadow and reflection rays differ and the
//!   replay diverges. For an occluded ray, the object recorded is the
//!   closest blocker, found by one more (untimed) `rtcIntersect1` on a copy
//!   of the ray.
//! - replay: the ideal RSA. No Embree query is made: each query takes its
//!   recorded answer, performs exactly one intersection test (K times with
//!   `RSA_K`, counted once, through librsa's [`Ctx::test`]) with the
//!   recorded triangle in the test Embree gives the scene, the one swap
//!   mode gives librsa's accels ([`table_of`]: Embree's Möller-Trumbore
//!   variant, or with `RTC_SCENE_FLAG_ROBUST` the watertight test), so
//!   that Embree and librsa's accels profiled on one program have one
//!   ideal RSA (a quad's triangle is the one its recorded `u + v` falls
//!   in; a recorded miss tests nothing), and writes the recorded answer into the caller's ray and
//!   hit. For that the shim keeps, beside forwarding, the geometry types,
//!   buffers and attachments it sees, and reads the triangles of a scene
//!   at its `rtcCommitScene` ([`Table`]). A scene with geometry other than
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
//! replay of a deterministic program ([`Table::ident`]: its place in the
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

use std::cell::{Cell, UnsafeCell};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};
use std::time::{Duration, Instant};

use rsa::geometry::triangle::Triangle;
use rsa::geometry::{Primitive, Ray, Vec3, NO_HIT};
use rsa::ideal::fingerprint_with;
use rsa::ideal::shim::{self as ideal, Recorder, Replayer, Verifier};
use rsa::report::output::{make_output, output_json, OutputParts};
use rsa::run::procedure::process_cpu;
use rsa::run::spec::{self, Mode, Replay, RunOptions};
use rsa::scene::TriangleTest;
use rsa::stats::clock;

use crate::query::ray_of;
use rsa::stats::{Counting, Ctx, KindTotals, NoCount, QueryKind, Sigma, Totals};
use serde_json::{json, Map, Value};
use xxhash_rust::xxh3::Xxh3;

use crate::abi::*;
use crate::countdown;
use crate::kind::{Closest, Kind};
use crate::real::{add, counts, masks_open, Counts, Real, LIBRARY};

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// One query call in this many is timed by the in-library clock once a
/// thread's gaps have grown to it ([`countdown::rate`]: from one in 16,
/// doubling every 512 timed calls; `RSA_CLOCK_SAMPLE`, a power of two,
/// sets another rate). Embree answers a camera ray in some 36 ns here,
/// and timing every call (two reads of the time-stamp counter and the
/// Rust path) halved its throughput under `viewer --benchmark` (0.47-0.49
/// of stock); one in 32 cost some 3 %, one in 128 0.4-1 % (interleaved
/// rounds, README). With the ramp a run of 10^4 calls still has over 600
/// timed ones, one of 10^6 over 3,500 (`viewer --benchmark 4 40` at 512 x
/// 512: 11.5 million queries, some 13,000 timed).
pub const CLOCK_SAMPLE: u32 = 1024;

/// A timed call that took longer than this a query (50 us, over a
/// thousand times what Embree takes for a camera ray here) is taken to
/// have been interrupted, by the scheduler or the host, and stands for
/// nothing: weighted by the hundreds of calls it stands for, one
/// preemption of a few milliseconds inside a timed call put `t_inside`
/// of a run of 35 ms at 0.43 s (four threads on two cores,
/// `tests/c/threads.c`). The calls it would have stood for are estimated
/// from the others'. The report gives their count
/// (`t_inside_interrupted_calls`).
pub const INTERRUPTED_NS: u64 = 50_000;

/// What a query does, decided once.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum PMode {
    /// Forward only: normal mode without `RSA_REPORT`, where no count
    /// would ever be read (the benchmark's path: 0.99 of stock Embree's
    /// throughput under `viewer --benchmark`, 0.89 with the counts and
    /// the sampled clock of a report; README).
    Normal,
    /// Forward, count per thread and time each call: normal mode with a
    /// report asked for (the profile's `T_R` runs).
    Timed,
    Record,
    Replay,
    Verify,
}

/// What the passthrough trace's extra bytes hold: Embree's answer, and
/// what of the query the entry's key ([`query_key`]) covers beside the
/// ray, so that a reader of the trace can tell the scenes apart.
#[derive(Clone, Copy, Debug)]
pub struct Answer {
    /// A hit (closest) or a blocked ray (occluded).
    pub hit: bool,
    pub tfar: f32,
    pub hit_record: RTCHit,
    /// The scene asked: its place in the order of first commits (from 1;
    /// 0 for a scene never committed).
    pub scene: u32,
    /// The ray's mask.
    pub mask: u32,
}

/// Extra bytes per trace entry: the size is the layout's version.
pub const ANSWER_BYTES: u32 = 48;

/// The extra bytes of a trace of an earlier rsa_embree3, whose keys were
/// librsa's fingerprints of the ray alone (no scene, no mask): refused,
/// since its answers cannot be looked up by this one's keys.
pub const ANSWER_BYTES_RAY_KEYED: u32 = 40;

impl Answer {
    fn encode(&self) -> [u8; ANSWER_BYTES as usize] {
        // The record's words in the header's order: Ng, u, v, primID,
        // geomID, instID; the trace's order is u, v, Ng, geomID, primID,
        // instID.
        let [ng_x, ng_y, ng_z, u, v, prim_id, geom_id, inst_id] = self.hit_record.words();
        let words = [
            self.hit as u32,
            self.tfar.to_bits(),
            u,
            v,
            ng_x,
            ng_y,
            ng_z,
            geom_id,
            prim_id,
            inst_id,
            self.scene,
            self.mask,
        ];
        let mut b = [0u8; ANSWER_BYTES as usize];
        for (c, w) in b.chunks_exact_mut(4).zip(words) {
            c.copy_from_slice(&w.to_le_bytes());
        }
        b
    }

    fn decode(b: &[u8]) -> Answer {
        let w = |i: usize| u32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]]);
        let f = |i: usize| f32::from_bits(w(i));
        Answer {
            hit: w(0) != 0,
            tfar: f(1),
            hit_record: RTCHit {
                u: f(2),
                v: f(3),
                ng_x: f(4),
                ng_y: f(5),
                ng_z: f(6),
                geom_id: w(7),
                prim_id: w(8),
                inst_id: [w(9)],
            },
            scene: w(10),
            mask: w(11),
        }
    }
}

// ---------------------------------------------------------------------------
// what the shim keeps of the application's geometry

#[derive(Clone, Copy, Debug)]
struct Buf {
    ptr: usize,
    stride: usize,
    count: usize,
    format: RTCFormat,
}

#[derive(Debug)]
pub struct GeomInfo {
    /// The geometry's handle, its key in [`Track::geoms`].
    handle: usize,
    kind: RTCGeometryType,
    vertex: Option<Buf>,
    index: Option<Buf>,
    /// A buffer of slot 0 was set through `rtcSetGeometryBuffer`, which
    /// the shim does not see.
    opaque_buffer: bool,
    /// What else changes the geometry's answers, for the scene's identity
    /// ([`Table::ident`]): its mask, whether it is enabled, and whether it
    /// has filter functions (whose addresses change from run to run).
    pub mask: u32,
    pub enabled: bool,
    pub intersect_filter: bool,
    pub occluded_filter: bool,
}

type GeomRef = Arc<Mutex<GeomInfo>>;

#[derive(Default)]
struct Track {
    /// The live geometries: those the application or a scene holds. A
    /// geometry leaves when its last reference goes, so that the map does
    /// not grow with geometries made and deleted (and a handle's address,
    /// reused by a new geometry, is that one's).
    geoms: HashMap<usize, GeomRef>,
    /// The application's references to each geometry (`rtcNewGeometry` 1,
    /// `rtcRetainGeometry` +1, `rtcReleaseGeometry` -1), while it has any.
    geom_refs: HashMap<usize, u64>,
    scenes: HashMap<usize, BTreeMap<u32, GeomRef>>,
    /// The application's references to each scene made since the run
    /// began (`rtcNewScene` 1, `rtcRetainScene` +1, `rtcReleaseScene`
    /// -1): at 0 the handle is dead, and its address may come back as
    /// another scene's.
    scene_refs: HashMap<usize, u64>,
    /// Each live scene's place in the order of first commits (from 1),
    /// the half of its identity that tells apart two scenes in the same
    /// state.
    ordinals: HashMap<usize, u32>,
    committed_scenes: u32,
}

impl Track {
    /// Forget those of `handles` that neither the application nor a scene
    /// holds any more: Embree has deleted them.
    fn sweep(&mut self, handles: impl IntoIterator<Item = usize>) {
        for key in handles {
            if self.geom_refs.contains_key(&key) {
                continue;
            }
            if self
                .geoms
                .get(&key)
                .is_some_and(|g| Arc::strong_count(g) == 1)
            {
                self.geoms.remove(&key);
            }
        }
    }
}

/// One geometry's place in a scene's [`Table`].
#[derive(Clone, Copy, Debug)]
struct Place {
    first: u32,
    prims: u32,
    quads: bool,
}

/// A committed scene's triangles in librsa's primitives, indexed by a flat
/// id: `first` of the geometry plus the primID (times two plus the half,
/// for quads). The trace's object ids are these.
pub struct Table {
    prims: Vec<Primitive>,
    places: Vec<Option<Place>>,
    /// The triangles' hash (the trace header's, for the first commit).
    hash: u64,
    /// Which scene, in which state, a query asks, for the trace's keys
    /// ([`query_key`]): the same in the record run and the replay of a
    /// deterministic program, where a scene's address is not. The scene's
    /// ordinal and the hash of its state at this commit: its triangles
    /// and, for every geometry attached, its id, type, mask, whether
    /// enabled and whether filtered. So the same ray asked of two scenes,
    /// or of one scene before and after a recommit that changed it (an
    /// animation's frames, a detached geometry, a filter set), has two
    /// keys; a commit that changes nothing keeps the key.
    ident: u64,
    ordinal: u32,
    /// Why the ideal RSA cannot answer this scene (empty when it can).
    unsupported: Vec<String>,
}

impl Table {
    /// The flat id of a hit, or `NO_HIT` when it is not a triangle the
    /// table holds.
    fn id_of(&self, h: &RTCHit) -> u32 {
        let Some(Some(p)) = self.places.get(h.geom_id as usize) else {
            return NO_HIT;
        };
        if h.prim_id >= p.prims {
            return NO_HIT;
        }
        if p.quads {
            // Embree's quad (v0, v1, v2, v3) is the triangles (v0, v1, v3)
            // and (v2, v3, v1); its u, v run from v2 back in the second.
            p.first + 2 * h.prim_id + (h.u + h.v > 1.0) as u32
        } else {
            p.first + h.prim_id
        }
    }
}

fn kind_name(kind: RTCGeometryType) -> String {
    crate::geometry::kind_name(kind).to_string()
}

/// Read the triangles of the geometries attached to a scene, each to be
/// tested in a replay with `test`.
///
/// The ideal RSA of a program is one, whichever RSA answers it: the
/// program's recorded answers, each tested once with the test the
/// program's RSA makes. That is the test Embree gives the scene for its
/// flags ([`crate::scene::triangle_test`]: Embree's Möller-Trumbore
/// variant, bit for bit, or without it the watertight one), which is
/// also the test swap mode gives librsa's accels and so the ideal RSA's
/// in a swap-mode replay. The passthrough replay tests with it too, so
/// that the profiles of Embree and of librsa's accels on the same
/// program are normalised by the same `T_RSA_MIN`.
///
/// # Safety
/// The buffers are valid as Embree's contract for `rtcCommitScene` says.
unsafe fn table_of(geoms: &BTreeMap<u32, GeomRef>, ordinal: u32, test: TriangleTest) -> Table {
    let mut prims = Vec::new();
    let mut places = Vec::new();
    let mut unsupported = Vec::new();
    let mut h = Xxh3::new();
    let mut state = Xxh3::new();
    state.update(&ordinal.to_le_bytes());
    for (&gid, g) in geoms {
        let g = lock(g);
        for w in [
            gid,
            g.kind,
            g.mask,
            g.enabled as u32,
            g.intersect_filter as u32,
            g.occluded_filter as u32,
        ] {
            state.update(&w.to_le_bytes());
        }
        let quads = g.kind == RTC_GEOMETRY_TYPE_QUAD;
        if g.kind != RTC_GEOMETRY_TYPE_TRIANGLE && !quads {
            unsupported.push(format!(
                "geometry {gid} is {} (the ideal RSA tests only triangles and quads)",
                kind_name(g.kind)
            ));
            continue;
        }
        let (Some(vb), Some(ib)) = (g.vertex, g.index) else {
            // Without a buffer (and none the shim cannot see) the geometry
            // is empty, as Embree takes it: nothing to test.
            if g.opaque_buffer {
                unsupported.push(format!(
                    "geometry {gid} has an RTCBuffer (buffers set through rtcSetGeometryBuffer are not seen by rsa_embree3)"
                ));
            }
            continue;
        };
        if vb.format != RTC_FORMAT_FLOAT3
            || ib.format
                != if quads {
                    RTC_FORMAT_UINT4
                } else {
                    RTC_FORMAT_UINT3
                }
        {
            unsupported.push(format!(
                "geometry {gid}: buffer formats {:#x} and {:#x}",
                vb.format, ib.format
            ));
            continue;
        }
        let vertex = |i: u32| -> Vec3 {
            if i as usize >= vb.count {
                return Vec3::splat(f32::NAN);
            }
            // SAFETY: i < count, the buffer valid by the caller's contract.
            let p =
                unsafe { ((vb.ptr + i as usize * vb.stride) as *const [f32; 3]).read_unaligned() };
            Vec3::from(p)
        };
        let first = prims.len() as u32;
        h.update(&gid.to_le_bytes());
        h.update(&g.kind.to_le_bytes());
        let mut push = |v: [Vec3; 3], h: &mut Xxh3| {
            for p in v {
                for x in p.to_array() {
                    h.update(&x.to_bits().to_le_bytes());
                }
            }
            // A triangle Embree skips (an index out of range, a vertex not
            // finite) is never recorded as hit: its test just fails.
            prims.push(match test {
                TriangleTest::Embree => Primitive::Moeller(Triangle { v }),
                TriangleTest::Watertight => Primitive::Triangle(Triangle { v }),
            });
        };
        for p in 0..ib.count {
            let at = ib.ptr + p * ib.stride;
            if quads {
                // SAFETY: p < count, as above.
                let q = unsafe { (at as *const [u32; 4]).read_unaligned() }.map(vertex);
                push([q[0], q[1], q[3]], &mut h);
                // The second half in the order swap mode gives it for the
                // same test ([`crate::scene`]).
                if test == TriangleTest::Embree {
                    push([q[2], q[1], q[3]], &mut h);
                } else {
                    push([q[2], q[3], q[1]], &mut h);
                }
            } else {
                // SAFETY: as above.
                let t = unsafe { (at as *const [u32; 3]).read_unaligned() }.map(vertex);
                push(t, &mut h);
            }
        }
        if places.len() <= gid as usize {
            places.resize(gid as usize + 1, None);
        }
        places[gid as usize] = Some(Place {
            first,
            prims: ib.count as u32,
            quads,
        });
    }
    let hash = h.digest();
    state.update(&hash.to_le_bytes());
    Table {
        prims,
        places,
        hash,
        ident: state.digest(),
        ordinal,
        unsupported,
    }
}

/// The key of a query in the passthrough's trace: librsa's fingerprint
/// covers the ray and the query kind; an Embree query is also the ray's
/// mask and the scene asked ([`Table::ident`]; 0 for a scene never
/// committed, which no recorded key has). One hash of all of it, as
/// cheap as the fingerprint alone.
#[inline]
fn query_key(ray: &Ray, kind: QueryKind, mask: u32, table: Option<&Table>) -> u64 {
    let scene = table.map_or(0, |t| t.ident);
    fingerprint_with(ray, kind, &[mask, scene as u32, (scene >> 32) as u32])
}

/// Bumped by every commit and every scene's last release: a thread's
/// cached table is then looked up again.
static GENERATION: AtomicU64 = AtomicU64::new(0);

/// A thread's table of the scene it queried last, so that a query in
/// record, replay or verify mode finds its scene's table without the lock
/// of [`Pass::tables`]: one load of [`GENERATION`] and two compares. The
/// cache owns its table (an `Arc` clone), so that a recommitted or
/// released scene's old table is freed once the map and every thread's
/// cache have let it go (at most one stale table per thread: a
/// recommitting animation no longer grows by a table a frame). It lives in
/// the thread's [`crate::real::Counts`], written only by its thread.
pub struct TableCache {
    scene: Cell<usize>,
    generation: Cell<u64>,
    table: UnsafeCell<Option<Arc<Table>>>,
    /// A reference into `table` is out (see [`Pass::with_table`]): the
    /// cache is then not replaced, whatever a nested query (a filter
    /// function shooting a ray) asks.
    busy: Cell<bool>,
}

impl Default for TableCache {
    fn default() -> Self {
        TableCache {
            scene: Cell::new(0),
            generation: Cell::new(u64::MAX),
            table: UnsafeCell::new(None),
            busy: Cell::new(false),
        }
    }
}

/// Clears [`TableCache::busy`] when the borrow ends, by unwinding too.
struct Lent<'a>(&'a TableCache);

impl Drop for Lent<'_> {
    fn drop(&mut self) {
        self.0.busy.set(false);
    }
}

/// Count one forwarded query `r` of kind `K` and its hit.
///
/// # Safety
/// `r` is NULL or a valid query struct.
#[inline(always)]
pub(crate) unsafe fn counted1<K: Kind>(c: &Counts, r: *mut K::Ray) {
    let (queries, hit) = K::counters(c);
    add(queries, 1);
    add(&c.forwarded, 1);
    // SAFETY: the caller's contract.
    let h = !r.is_null() && unsafe { K::answered(r) };
    add(hit, h as u64);
}

// ---------------------------------------------------------------------------
// the run

enum Shim {
    None,
    Record(Box<Recorder>),
    Replay(Replayer),
    Verify(Verifier),
}

/// When the run started: the end of the first commit.
struct Started {
    at: Instant,
    cpu: Duration,
    t_b: f64,
    n_obj: u64,
}

/// The passthrough run of the process.
pub struct Pass {
    pub real: Real,
    pub mode: PMode,
    /// Normal mode with the caller's ray masks as they are: a query is one
    /// tail call into Embree. (With `RSA_EMBREE_MASKS=ignore` the rays go
    /// through [`crate::real::masks_open`] in every mode.)
    fast: bool,
    /// Normal mode with a report, masks as they are: forward, count and
    /// sometimes time, inline in the export. (With masks opened the same
    /// counting runs out of line, in `*_modes`: folding the two into one
    /// path with a branch on the masks cost 13-23 more instructions a
    /// query under callgrind, 68-78 instead of 55.)
    timed_plain: bool,
    run: RunOptions,
    /// One query call in `clock_mask + 1` is timed.
    clock_mask: u32,
    /// A timed call longer than this a query was interrupted
    /// ([`INTERRUPTED_NS`]).
    interrupted_ticks: u64,
    loaded: (Instant, Duration),
    track: Mutex<Track>,
    /// Tables of committed scenes, until the scene is recommitted or its
    /// last reference released.
    tables: Mutex<HashMap<usize, Arc<Table>>>,
    shim: OnceLock<Shim>,
    /// The intersection tests the scenes' tables make
    /// ([`rsa::ideal::shim::test_kinds`]), for the report of a replay.
    test_kinds: Mutex<BTreeSet<&'static str>>,
    started: OnceLock<Started>,
    /// What makes the run invalid besides the shim's own state.
    error: Mutex<Option<String>>,
    refused: AtomicBool,
    finished: AtomicBool,
}

fn env(k: &str) -> Option<String> {
    std::env::var(k).ok()
}

impl Pass {
    pub fn new(real: Real) -> Result<Pass, String> {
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
        let plain = crate::query::masks_apply() && !crate::answers::enabled();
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
        matches!(self.mode, PMode::Normal | PMode::Timed) && crate::query::masks_apply()
    }

    /// Whether the queries are counted (a report was asked for).
    pub fn counting(&self) -> bool {
        self.mode != PMode::Normal
    }

    fn tracks(&self) -> bool {
        matches!(self.mode, PMode::Record | PMode::Replay | PMode::Verify)
    }

    fn fail(&self, msg: String) {
        let mut e = lock(&self.error);
        if e.is_none() {
            eprintln!("rsa_embree3: {msg}");
            *e = Some(msg);
        }
    }

    // -- the tracked calls -------------------------------------------------

    pub fn new_geometry(&self, g: RTCGeometry, kind: RTCGeometryType) {
        if !self.tracks() || g.is_null() {
            return;
        }
        let info = GeomInfo {
            handle: g as usize,
            kind,
            vertex: None,
            index: None,
            opaque_buffer: false,
            // Embree's defaults.
            mask: u32::MAX,
            enabled: true,
            intersect_filter: false,
            occluded_filter: false,
        };
        let mut t = lock(&self.track);
        t.geoms.insert(g as usize, Arc::new(Mutex::new(info)));
        t.geom_refs.insert(g as usize, 1);
    }

    pub fn retain_geometry(&self, g: RTCGeometry) {
        if !self.tracks() {
            return;
        }
        if let Some(n) = lock(&self.track).geom_refs.get_mut(&(g as usize)) {
            *n += 1;
        }
    }

    /// Before the real `rtcReleaseGeometry` (so that the address cannot be
    /// a new geometry's yet).
    pub fn release_geometry(&self, g: RTCGeometry) {
        if !self.tracks() {
            return;
        }
        let key = g as usize;
        let mut t = lock(&self.track);
        match t.geom_refs.get_mut(&key) {
            Some(n) if *n > 1 => *n -= 1,
            Some(_) => {
                t.geom_refs.remove(&key);
                t.sweep([key]);
            }
            None => {}
        }
    }

    /// Geometries tracked (the report's `geometries_tracked_at_exit`).
    fn geometries_tracked(&self) -> usize {
        lock(&self.track).geoms.len()
    }

    #[allow(clippy::too_many_arguments)]
    pub fn set_buffer(
        &self,
        g: RTCGeometry,
        ty: RTCBufferType,
        slot: u32,
        format: RTCFormat,
        ptr: *const u8,
        stride: usize,
        count: usize,
        opaque: bool,
    ) {
        if !self.tracks() || slot != 0 {
            return;
        }
        let Some(info) = lock(&self.track).geoms.get(&(g as usize)).cloned() else {
            return;
        };
        let mut info = lock(&info);
        let buf = (!ptr.is_null() && !opaque).then_some(Buf {
            ptr: ptr as usize,
            stride,
            count,
            format,
        });
        match ty {
            RTC_BUFFER_TYPE_INDEX => info.index = buf,
            RTC_BUFFER_TYPE_VERTEX => info.vertex = buf,
            _ => return,
        }
        info.opaque_buffer |= opaque;
    }

    /// A change of a geometry's mask, enabling or filters.
    pub fn geometry_state(&self, g: RTCGeometry, change: impl FnOnce(&mut GeomInfo)) {
        if !self.tracks() {
            return;
        }
        let Some(info) = lock(&self.track).geoms.get(&(g as usize)).cloned() else {
            return;
        };
        change(&mut lock(&info));
    }

    pub fn attach(&self, scene: RTCScene, g: RTCGeometry, id: u32) {
        if !self.tracks() || id == RTC_INVALID_GEOMETRY_ID {
            return;
        }
        let mut t = lock(&self.track);
        if let Some(info) = t.geoms.get(&(g as usize)).cloned() {
            t.scenes.entry(scene as usize).or_default().insert(id, info);
        }
    }

    pub fn detach(&self, scene: RTCScene, id: u32) {
        if !self.tracks() {
            return;
        }
        let mut t = lock(&self.track);
        let gone = t
            .scenes
            .get_mut(&(scene as usize))
            .and_then(|s| s.remove(&id));
        if let Some(g) = gone {
            let key = lock(&g).handle;
            drop(g);
            t.sweep([key]);
        }
    }

    /// After the real `rtcCommitScene` of a scene with `flags`: the
    /// scene's table, and at the first commit the trace and the start of
    /// `T_R`.
    pub fn committed(&self, scene: RTCScene, flags: RTCSceneFlags, began: Instant) {
        if self.tracks() {
            let (geoms, ordinal) = {
                let mut t = lock(&self.track);
                let geoms = t.scenes.get(&(scene as usize)).cloned().unwrap_or_default();
                let ordinal = match t.ordinals.get(&(scene as usize)) {
                    Some(&o) => o,
                    None => {
                        t.committed_scenes = t.committed_scenes.wrapping_add(1);
                        let o = t.committed_scenes;
                        t.ordinals.insert(scene as usize, o);
                        o
                    }
                };
                (geoms, ordinal)
            };
            let test = crate::scene::triangle_test(flags);
            // SAFETY: right after the application's rtcCommitScene, whose
            // contract keeps the buffers valid.
            let table = Arc::new(unsafe { table_of(&geoms, ordinal, test) });
            lock(&self.test_kinds).extend(ideal::test_kinds(&table.prims));
            if self.mode != PMode::Record && !table.unsupported.is_empty() {
                self.refused.store(true, Ordering::Relaxed);
                self.fail(format!(
                    "RSA_MODE={} cannot answer this scene without Embree: {}",
                    self.run.mode.name(),
                    table.unsupported.join("; ")
                ));
            }
            // The old table, if any, goes when no thread's cache holds it.
            lock(&self.tables).insert(scene as usize, table.clone());
            GENERATION.fetch_add(1, Ordering::Release);
            self.shim.get_or_init(|| self.open(&table));
        }
        self.started.get_or_init(|| Started {
            at: Instant::now(),
            cpu: process_cpu(),
            t_b: began.elapsed().as_secs_f64(),
            n_obj: lock(&self.tables)
                .get(&(scene as usize))
                .map_or(0, |t| t.prims.len() as u64),
        });
    }

    /// The trace of the run, opened or read at the first commit.
    fn open(&self, first: &Table) -> Shim {
        let path = self.run.trace.clone().unwrap_or_default();
        let accel = format!("embree (passthrough to {LIBRARY})");
        let load = || -> Result<rsa::ideal::Trace, String> {
            let t = ideal::load(&path, first.hash, 0).map_err(|e| e.message)?;
            if t.header.extra == ANSWER_BYTES_RAY_KEYED {
                return Err(format!(
                    "trace '{path}' was recorded by an earlier rsa_embree3, whose answers are keyed by the ray alone ({ANSWER_BYTES_RAY_KEYED} bytes of answer per query); this one keys them by the ray, its mask and the scene asked ({ANSWER_BYTES} bytes): record the trace again"
                ));
            }
            if t.header.extra != ANSWER_BYTES {
                return Err(format!(
                    "trace '{path}' was not recorded by rsa_embree3's passthrough mode (it holds {} bytes of answer per query, not {ANSWER_BYTES}; recorded by {})",
                    t.header.extra, t.header.accel
                ));
            }
            Ok(t)
        };
        let made = match self.mode {
            PMode::Record => {
                Recorder::create_extra(Path::new(&path), first.hash, 0, &accel, ANSWER_BYTES)
                    .map(|r| Shim::Record(Box::new(r)))
                    .map_err(|e| e.message)
            }
            PMode::Replay => load()
                .map(|t| Shim::Replay(Replayer::new(&path, t, self.run.replay == Replay::Keyed))),
            PMode::Verify => load().map(|t| Shim::Verify(Verifier::new(&path, t))),
            _ => Ok(Shim::None),
        };
        made.unwrap_or_else(|e| {
            self.refused.store(true, Ordering::Relaxed);
            self.fail(e);
            Shim::None
        })
    }

    pub fn new_scene(&self, scene: RTCScene) {
        if !self.tracks() || scene.is_null() {
            return;
        }
        lock(&self.track).scene_refs.insert(scene as usize, 1);
    }

    pub fn retain_scene(&self, scene: RTCScene) {
        if !self.tracks() {
            return;
        }
        if let Some(n) = lock(&self.track).scene_refs.get_mut(&(scene as usize)) {
            *n += 1;
        }
    }

    /// Before the real `rtcReleaseScene` (so that the address cannot be a
    /// new scene's yet): at the last reference the scene's table and
    /// attachments go.
    pub fn release_scene(&self, scene: RTCScene) {
        if !self.tracks() {
            return;
        }
        let key = scene as usize;
        {
            let mut t = lock(&self.track);
            match t.scene_refs.get_mut(&key) {
                Some(n) if *n > 1 => {
                    *n -= 1;
                    return;
                }
                Some(_) => {}
                None => return,
            }
            t.scene_refs.remove(&key);
            let attached = t.scenes.remove(&key).unwrap_or_default();
            let handles: Vec<usize> = attached.values().map(|g| lock(g).handle).collect();
            drop(attached);
            t.sweep(handles);
            t.ordinals.remove(&key);
        }
        let old = lock(&self.tables).remove(&key);
        GENERATION.fetch_add(1, Ordering::Release);
        drop(old);
    }

    /// Tables held for live scenes (the report's `scene_tables_at_exit`).
    fn tables_held(&self) -> usize {
        lock(&self.tables).len()
    }

    /// `f` with the table of `scene` (None: never committed, or released),
    /// from the thread's cache when it is still current. A nested query
    /// inside `f` (none of the shim's own; a filter function's, through
    /// Embree) finds the cache lent and looks its table up under the lock,
    /// leaving the cache as it is.
    #[inline]
    fn with_table<R>(
        &self,
        c: &crate::real::Counts,
        scene: RTCScene,
        f: impl FnOnce(Option<&Table>) -> R,
    ) -> R {
        let gen = GENERATION.load(Ordering::Acquire);
        // The thread's cache is in its counts (no thread-local: that is a
        // call to `__tls_get_addr` in a shared library).
        let cache = &c.last_table;
        if !cache.busy.get() && cache.scene.get() == scene as usize && cache.generation.get() == gen
        {
            // SAFETY: only this thread reads or writes its cache, and it
            // replaces `table` only when not busy: the `Arc` it holds
            // stays while `f` runs with `busy` set.
            if let Some(t) = unsafe { &*cache.table.get() } {
                cache.busy.set(true);
                let _lent = Lent(cache);
                return f(Some(t));
            }
        }
        self.with_table_slow(cache, scene, gen, f)
    }

    #[cold]
    #[inline(never)]
    fn with_table_slow<R>(
        &self,
        cache: &TableCache,
        scene: RTCScene,
        gen: u64,
        f: impl FnOnce(Option<&Table>) -> R,
    ) -> R {
        let t = lock(&self.tables).get(&(scene as usize)).cloned();
        if !cache.busy.get() {
            // SAFETY: this thread's cache, not lent: no reference into it
            // is live. The table it held before is dropped here unless
            // the map or another cache still holds it. (A table that
            // arrived after `gen` was read is cached under the older
            // generation: looked up again next time.)
            unsafe { *cache.table.get() = t.clone() };
            cache.scene.set(scene as usize);
            cache.generation.set(gen);
        }
        f(t.as_deref())
    }

    // -- the queries -------------------------------------------------------

    /// `rtcIntersect1` / `rtcOccluded1`.
    ///
    /// # Safety
    /// The arguments of the query under Embree's contract.
    #[inline(always)]
    pub unsafe fn query1<K: Kind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
    ) {
        if self.fast {
            // SAFETY: the real function with the caller's arguments.
            return unsafe { (K::real1(&self.real))(scene, ctx, r) };
        }
        if self.timed_plain {
            // Nothing here can panic: no boundary needed.
            let c = counts();
            // SAFETY: the real function with the caller's arguments.
            self.timed::<K>(c, 1, || unsafe { (K::real1(&self.real))(scene, ctx, r) });
            // SAFETY: as above.
            unsafe { counted1::<K>(c, r) };
            return;
        }
        // SAFETY: as above.
        unsafe { self.query1_modes::<K>(scene, ctx, r) }
    }

    /// Out of line: the normal path is then a tail call into Embree.
    ///
    /// # Safety
    /// As [`Pass::query1`].
    #[inline(never)]
    unsafe fn query1_modes<K: Kind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
    ) {
        if self.mode == PMode::Normal {
            // SAFETY: the real function with the caller's arguments, one
            // query struct (or NULL) by the contract.
            return unsafe {
                masks_open(K::ray(r), 1, 0, || (K::real1(&self.real))(scene, ctx, r))
            };
        }
        if self.mode == PMode::Timed {
            // Nothing here can panic: no boundary needed.
            let c = counts();
            // SAFETY: the real function with the caller's arguments, one
            // query struct (or NULL) by the contract.
            self.timed::<K>(c, 1, || unsafe {
                masks_open(K::ray(r), 1, 0, || (K::real1(&self.real))(scene, ctx, r))
            });
            // SAFETY: as above.
            unsafe { counted1::<K>(c, r) };
            return;
        }
        // SAFETY: as above.
        self.guarded(|| unsafe { self.stream::<K>(scene, ctx, r, 1, None) });
    }

    /// `rtcIntersect1M` / `rtcOccluded1M`.
    ///
    /// # Safety
    /// The arguments of the stream under Embree's contract.
    pub unsafe fn query1m<K: Kind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
        m: u32,
        stride: usize,
    ) {
        if self.mode == PMode::Normal {
            // SAFETY: the real function with the caller's arguments, `m`
            // query structs at `stride` by the contract.
            unsafe {
                masks_open(K::ray(r), m as usize, stride, || {
                    (K::real1m(&self.real))(scene, ctx, r, m, stride)
                })
            };
            return;
        }
        // SAFETY: the caller's contract.
        self.guarded(|| unsafe { self.stream::<K>(scene, ctx, r, m, Some(stride)) });
    }

    /// Run `f` inside a panic boundary: a panic never crosses the C ABI,
    /// it makes the run invalid.
    #[cold]
    #[inline(never)]
    fn guarded(&self, f: impl FnOnce()) {
        if let Err(p) = catch_unwind(AssertUnwindSafe(f)) {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            let _ = catch_unwind(AssertUnwindSafe(|| {
                self.fail(format!(
                    "internal error in a query (panic: {what}); please report it"
                ))
            }));
        }
    }

    /// Run `f`, a call of kind `K` answering `queries` queries, timed by
    /// the in-library clock when drawn ([`crate::countdown`]: gaps drawn
    /// at random, their mean growing from 16 to `clock_mask + 1` calls),
    /// the same in every mode and in swap mode ([`crate::inside`]), so
    /// that the clock costs the `T_R` and the `T_R_MIN` runs alike, under
    /// Embree and under librsa's accels, and cancels in `T_R - T_app`.
    /// An untimed call costs a countdown; a nested one is never timed
    /// ([`countdown::time`]).
    #[inline(always)]
    fn timed<K: Kind>(&self, c: &Counts, queries: u64, f: impl FnOnce()) {
        if let Some((stands, ticks)) = countdown::time::<K>(c, self.clock_mask + 1, f) {
            self.took(c, stands, queries, ticks);
        }
    }

    /// A timed call of `queries` queries, which stands for `stands` calls,
    /// took `ticks`.
    fn took(&self, c: &Counts, stands: u64, queries: u64, ticks: u64) {
        add(&c.timed_calls, 1);
        add(&c.sampled, queries);
        if ticks > self.interrupted_ticks.saturating_mul(queries.max(1)) {
            add(&c.stood_interrupted, stands);
            add(&c.interrupted, 1);
            return;
        }
        // The reads come off the sum at the report, not off each call:
        // cut at zero call by call, a short call's time would not add up.
        c.inside_weighted.set(
            c.inside_weighted
                .get()
                .saturating_add(ticks.saturating_mul(stands)),
        );
        add(&c.stood, stands);
    }

    /// The rest of a one-ray call of kind `K` that [`crate::counted1`]
    /// timed (`ticks`) once its countdown came to 1: the countdown drawn
    /// anew, the call counted with its answer in `r`, the thread's query
    /// over. The call is timed there, with nothing of this path before
    /// it: timed after this path, which has gone cold in the caches a
    /// thousand calls on, a call took longer than the others (`t_inside`
    /// of `viewer` 0.95-1.02 of `T_R` at one call in 1,024 timed, 0.70-0.80
    /// at one in 128; fenced reads of the clock made it worse).
    ///
    /// # Safety
    /// `r` is the query struct Embree just answered.
    pub(crate) unsafe fn assembly_timed<K: Kind>(&self, r: *mut K::Ray, ticks: u64) {
        let c = counts();
        let (word, countdown) = K::countdown(c);
        let stands = countdown.restart(word, countdown::draw_gap(c, self.clock_mask + 1));
        self.took(c, stands, 1, ticks);
        // SAFETY: the caller's contract.
        unsafe { counted1::<K>(c, r) };
        countdown::set_busy(c.word(countdown::BUSY), false);
    }

    /// `f`, a packet or stream call of kind `K` forwarded whole, answering
    /// `queries()` queries, timed when drawn as a one-ray call is (and
    /// only a call when nothing is counted).
    pub(crate) fn forwarded_whole<K: Kind>(&self, queries: impl FnOnce() -> u64, f: impl FnOnce()) {
        if self.counting() {
            self.timed::<K>(counts(), queries(), f)
        } else {
            f()
        }
    }

    /// `m` queries at `stride` (`m` = 1: `rtcIntersect1` / `rtcOccluded1`).
    ///
    /// # Safety
    /// As for `rtcIntersect1M` / `rtcOccluded1M`.
    unsafe fn stream<K: Kind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
        m: u32,
        stride: Option<usize>,
    ) {
        let step = stride.unwrap_or(0);
        let at = |i: u32| (r as *mut u8).wrapping_add(i as usize * step) as *mut K::Ray;
        let c = counts();
        self.timed::<K>(c, m as u64, || match self.mode {
            PMode::Replay => {
                for i in 0..m {
                    // SAFETY: `m` query structs at `stride` by the contract.
                    self.replay::<K>(scene, unsafe { &mut *at(i) });
                }
            }
            PMode::Record | PMode::Verify => {
                // The rays as asked, before Embree writes the answers.
                // SAFETY: as above.
                let rays: Vec<RTCRay> = (0..m).map(|i| unsafe { *K::ray(at(i)) }).collect();
                // SAFETY: the real function with the caller's arguments.
                unsafe { self.forward::<K>(scene, ctx, r, m, stride) };
                self.with_table(c, scene, |table| {
                    for (i, before) in rays.iter().enumerate() {
                        // SAFETY: as above; the caller's scene and context.
                        unsafe { K::record(self, table, scene, ctx, before, at(i as u32)) };
                    }
                });
            }
            _ => {
                // SAFETY: as above.
                unsafe { self.forward::<K>(scene, ctx, r, m, stride) };
            }
        });
        let (queries, hit) = K::counters(c);
        add(queries, m as u64);
        if self.mode != PMode::Replay {
            let mut hits = 0;
            for i in 0..m {
                // SAFETY: as above.
                hits += unsafe { K::answered(at(i)) } as u64;
            }
            add(hit, hits);
        }
    }

    /// # Safety
    /// As for `rtcIntersect1M` / `rtcOccluded1M`.
    unsafe fn forward<K: Kind>(
        &self,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        r: *mut K::Ray,
        m: u32,
        stride: Option<usize>,
    ) {
        add(&counts().forwarded, 1);
        // SAFETY: the real functions with the caller's arguments: `m`
        // query structs at `stride` (one without).
        unsafe {
            masks_open(
                K::ray(r),
                m as usize,
                stride.unwrap_or(0),
                || match stride {
                    None => (K::real1(&self.real))(scene, ctx, r),
                    Some(stride) => (K::real1m(&self.real))(scene, ctx, r, m, stride),
                },
            )
        }
    }

    /// Record or verify Embree's answer `r` to the query `ray`.
    pub(crate) fn answered_closest(
        &self,
        table: Option<&Table>,
        ray: &Ray,
        mask: u32,
        r: &RTCRayHit,
    ) {
        let hit = r.hit.geom_id != RTC_INVALID_GEOMETRY_ID;
        let key = query_key(ray, QueryKind::Closest, mask, table);
        let id = match table {
            Some(t) if hit => t.id_of(&r.hit),
            _ => NO_HIT,
        };
        let t = if hit { r.ray.tfar } else { f32::NAN };
        match self.shim.get() {
            Some(Shim::Record(rec)) => {
                let a = Answer {
                    hit,
                    tfar: r.ray.tfar,
                    hit_record: r.hit,
                    scene: table.map_or(0, |t| t.ordinal),
                    mask,
                };
                rec.push_keyed(key, id, t, &a.encode());
            }
            Some(Shim::Verify(v)) => v.check_keyed(
                key,
                ray,
                QueryKind::Closest,
                if hit { id } else { NO_HIT },
                t,
            ),
            _ => {}
        }
    }

    /// The ideal RSA's answer to one query.
    pub(crate) fn replay<K: Kind>(&self, scene: RTCScene, r: &mut K::Ray) {
        let c = counts();
        let Some(Shim::Replay(rep)) = self.shim.get() else {
            self.not_replayable();
            return;
        };
        if self.refused.load(Ordering::Relaxed) {
            return;
        }
        self.with_table(c, scene, |table| {
            let asked = K::ray_ref(r);
            let ray = ray_of(asked);
            let key = query_key(&ray, K::QUERY, asked.mask, table);
            let Ok(e) = rep.next_entry_keyed(key, &ray, K::QUERY) else {
                return;
            };
            let a = Answer::decode(rep.extra(e));
            let id = rep.id(e);
            let (succ, fail) = K::tests(c);
            if id != NO_HIT && !self.test(rep, table, id, &ray, succ, fail) {
                return;
            }
            if a.hit {
                K::take(r, &a);
                add(K::counters(c).1, 1);
            }
        })
    }

    /// One intersection test of object `id` of the scene's table, K times,
    /// counted once when the run counts. False when the replay stops.
    fn test(
        &self,
        rep: &Replayer,
        table: Option<&Table>,
        id: u32,
        ray: &Ray,
        succ: &Cell<u64>,
        fail: &Cell<u64>,
    ) -> bool {
        let Some(table) = table else {
            rep.stop("a query on a scene that was never committed");
            return false;
        };
        if id as usize >= table.prims.len() {
            rep.stop(&format!(
                "the trace answers object {id} of a scene of {} triangles",
                table.prims.len()
            ));
            return false;
        }
        if self.run.count {
            let mut ctx = Ctx::<Counting>::new(&table.prims, self.run.k);
            let hit = ctx.test(id, ray).is_some();
            add(if hit { succ } else { fail }, 1);
        } else {
            let mut ctx = Ctx::<NoCount>::new(&table.prims, self.run.k);
            std::hint::black_box(ctx.test(id, ray));
        }
        true
    }

    #[cold]
    fn not_replayable(&self) {
        // The run is already invalid (the trace could not be read, or the
        // scene was refused): the query is answered "miss" without Embree.
        if lock(&self.error).is_none() {
            self.fail("a query before any rtcCommitScene in replay mode".into());
        }
    }

    /// Record or verify Embree's answer to the any-hit query `before`. A
    /// blocked ray's recorded object is its closest blocker (one more
    /// Embree query, on a copy), so that the ideal RSA has a triangle to
    /// test.
    ///
    /// # Safety
    /// `scene` and `ctx` are the query's.
    pub(crate) unsafe fn answered_any(
        &self,
        table: Option<&Table>,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        before: &RTCRay,
        blocked: bool,
    ) {
        let ray = ray_of(before);
        let key = query_key(&ray, QueryKind::Any, before.mask, table);
        match self.shim.get() {
            Some(Shim::Record(rec)) => {
                let mut rh = RTCRayHit {
                    ray: *before,
                    hit: RTCHit {
                        geom_id: RTC_INVALID_GEOMETRY_ID,
                        inst_id: [RTC_INVALID_GEOMETRY_ID],
                        ..Default::default()
                    },
                };
                if blocked {
                    // SAFETY: the query's scene and context, a local ray.
                    unsafe { self.forward::<Closest>(scene, ctx, &mut rh, 1, None) };
                }
                let found = blocked && rh.hit.geom_id != RTC_INVALID_GEOMETRY_ID;
                let id = match table {
                    Some(t) if found => t.id_of(&rh.hit),
                    _ => NO_HIT,
                };
                let a = Answer {
                    hit: blocked,
                    tfar: if blocked {
                        f32::NEG_INFINITY
                    } else {
                        before.tfar
                    },
                    hit_record: rh.hit,
                    scene: table.map_or(0, |t| t.ordinal),
                    mask: before.mask,
                };
                let t = if found { rh.ray.tfar } else { f32::NAN };
                rec.push_keyed(key, id, t, &a.encode());
            }
            Some(Shim::Verify(v)) => v.check_keyed(
                key,
                &ray,
                QueryKind::Any,
                if blocked { 0 } else { NO_HIT },
                f32::NAN,
            ),
            _ => {}
        }
    }

    // -- the report --------------------------------------------------------

    fn valid(&self) -> bool {
        lock(&self.error).is_none()
            && match self.shim.get() {
                Some(Shim::Record(r)) => r.valid(),
                Some(Shim::Replay(r)) => r.valid(),
                _ => true,
            }
    }

    /// The JSON report, in librsa's form (`RunReport::from_json` reads it).
    pub fn report_json(&self) -> String {
        let s = crate::real::totals();
        let (c, ch, a, ah) = (s.closest, s.closest_hits, s.any, s.any_hits);
        let (cs, cf, as_, af) = (s.closest_succ, s.closest_fail, s.any_succ, s.any_fail);
        let sampled = s.sampled;
        // The timed calls' time, each standing for the calls of its gap
        // (the clock's reads off), scaled to the calls after the last
        // timed ones and those that interrupted calls would have stood
        // for (the nested calls are inside these).
        let stood = s.stood;
        let calls = stood + s.stood_interrupted + s.tail;
        let inside_ns =
            clock::net_ns(s.inside_weighted, s.stood) as f64 * calls as f64 / stood.max(1) as f64;
        let counting = self.mode == PMode::Replay && self.run.count;
        let kind = |queries, hits, succ, fail| KindTotals {
            queries,
            hits,
            succ,
            fail,
            ..Default::default()
        };
        let totals = Totals {
            by_kind: [kind(c, ch, cs, cf), kind(a, ah, as_, af)],
            ..Default::default()
        };
        let (t_r, t_r_cpu, t_b, n_obj) = match self.started.get() {
            Some(st) => (
                st.at.elapsed().as_secs_f64(),
                process_cpu().saturating_sub(st.cpu).as_secs_f64(),
                st.t_b,
                st.n_obj,
            ),
            None => (
                self.loaded.0.elapsed().as_secs_f64(),
                process_cpu().saturating_sub(self.loaded.1).as_secs_f64(),
                0.0,
                0,
            ),
        };
        let accel = format!("embree (passthrough to {LIBRARY})");
        let accel = if self.mode == PMode::Replay {
            format!("ideal({accel})")
        } else {
            accel
        };
        let unknown = "unknown: Embree does not expose its data structure, its traversal steps \
                       nor its intersection tests";
        let mut out = make_output(OutputParts {
            accel: accel.clone(),
            n_obj,
            // Embree's own scene: what it makes of zero-area triangles is
            // not seen from here.
            n_degenerate: 0,
            sigma: Sigma::default(),
            totals,
            t_inside: if self.mode == PMode::Normal || stood == 0 {
                f64::NAN
            } else {
                inside_ns * 1e-9
            },
            counting,
            t_b,
            t_r,
            mode: self.run.mode as u32,
            mode_name: self.run.mode.name(),
            k: self.run.k,
            valid: self.valid(),
            details: json!({
                "passthrough": LIBRARY,
                "sigma": if self.mode == PMode::Replay {
                    "the ideal RSA: no data structure".to_string()
                } else {
                    unknown.to_string()
                },
            }),
        });
        // The name without librsa's ";count=off": Embree's counting is
        // never on.
        out.accel = if self.run.k == 1 {
            accel
        } else {
            format!("{accel};k={}", self.run.k)
        };
        if self.mode == PMode::Replay {
            // The ideal RSA has no traversal.
            out.n_ts = 0.0;
        }
        let mut facts = match self.shim.get() {
            Some(Shim::Record(r)) => r.facts(),
            Some(Shim::Replay(r)) => {
                let mut m = r.facts();
                let tests: Vec<&str> = lock(&self.test_kinds).iter().copied().collect();
                m.insert("replay_tests".into(), tests.into());
                m
            }
            Some(Shim::Verify(v)) => v.facts(),
            _ => Map::new(),
        };
        facts.insert("t_r_cpu".into(), t_r_cpu.into());
        facts.insert("embree_query_calls".into(), s.forwarded.into());
        if self.tracks() {
            facts.insert("scene_tables_at_exit".into(), self.tables_held().into());
            facts.insert(
                "geometries_tracked_at_exit".into(),
                self.geometries_tracked().into(),
            );
        }
        facts.insert(
            "tests_repeatable".into(),
            (self.mode == PMode::Replay).into(),
        );
        if self.mode != PMode::Replay {
            facts.insert("n_ts_note".into(), unknown.into());
            facts.insert("n_it_succ".into(), Value::Null);
            facts.insert("n_it_fail".into(), Value::Null);
        }
        if self.mode != PMode::Normal {
            facts.insert("clock_overhead_ns".into(), clock::overhead_ns().into());
            facts.insert("clock_sample".into(), (self.clock_mask + 1).into());
            facts.insert("t_inside_timed_queries".into(), sampled.into());
            facts.insert("t_inside_interrupted_calls".into(), s.interrupted.into());
            facts.insert("t_inside_nested_calls".into(), s.nested.into());
        }
        if let Some(e) = lock(&self.error).as_ref() {
            facts.insert("error".into(), e.clone().into());
        }
        output_json(&out, facts)
    }

    /// At exit: close the trace, write the report.
    pub fn finish(&self) {
        if self.finished.swap(true, Ordering::AcqRel) {
            return;
        }
        if let Some(Shim::Record(r)) = self.shim.get() {
            if let Err(e) = r.close() {
                eprintln!("rsa_embree3: closing the trace: {}", e.message);
            }
        }
        let Some(path) = self.run.report.as_deref() else {
            return;
        };
        if let Err(e) = rsa::report::write_whole(Path::new(path), self.report_json().as_bytes()) {
            eprintln!("rsa_embree3: writing the report: {}", e.message);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_answer_survives_its_bytes_bit_for_bit() {
        let a = Answer {
            hit: true,
            tfar: 1.5,
            hit_record: RTCHit {
                ng_x: -0.0,
                ng_y: f32::from_bits(0x7fc0_1234),
                ng_z: 3.25,
                u: 0.125,
                v: 1e-30,
                prim_id: 77,
                geom_id: 3,
                inst_id: [RTC_INVALID_GEOMETRY_ID],
            },
            scene: 2,
            mask: 0x8000_0001,
        };
        let bytes = a.encode();
        assert_eq!(bytes.len(), ANSWER_BYTES as usize);
        let b = Answer::decode(&bytes);
        assert_eq!((b.scene, b.mask), (a.scene, a.mask));
        assert_eq!(b.hit, a.hit);
        assert_eq!(b.tfar.to_bits(), a.tfar.to_bits());
        assert_eq!(b.hit_record.words(), a.hit_record.words());
        assert!(!Answer::decode(&[0; ANSWER_BYTES as usize]).hit);
    }
}
