//! Fuzzing of every reader of outside input, in process and on the stable
//! toolchain: NFF scenes, OBJ and PLY meshes, `.rsat` traces, accelerator
//! strings with the environment's run options, JSON reports, and sequences
//! of C API calls on live, freed, NULL and wrong-type handles.
//!
//! Each target starts from its checked-in corpus (`tests/fuzz/corpus/<target>/`,
//! which also holds the minimised inputs of past failures) and runs mutants
//! of it ([`mutate::Mutator`]). The oracle is the same for every target: no
//! panic (each execution runs under `catch_unwind`), no execution slower than
//! [`TIME_LIMIT`], no more memory than the target's bound for the input's
//! size (a counting allocator keeps the peak), and errors that name the
//! place: the line of an NFF text, the part of a trace, the option of an
//! accelerator string. Without coverage feedback, a mutant is kept in the
//! in-memory corpus when its outcome (the error message with its numbers and
//! quoted values taken out, or what was accepted) is one not seen before.
//!
//! The suite runs a fixed number of executions per target with a fixed
//! seed, so it is deterministic; `long_run` (ignored) runs longer:
//!
//! ```text
//! RSA_FUZZ_TARGETS=nff,trace RSA_FUZZ_EXECS=10000000 RSA_FUZZ_SECONDS=3600 \
//!     cargo test --test fuzz -- --ignored --nocapture long_run
//! ```
//!
//! A failure is minimised, written to `$CARGO_TARGET_TMPDIR/fuzz-failures/`
//! and reported with the input as a byte string.

use std::alloc::{GlobalAlloc, Layout as AllocLayout, System};
use std::collections::{HashMap, HashSet};
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use rsa::geometry::{Ray, Vec3, NO_HIT};
use rsa::ideal::trace::{Entry, Header, Trace, TraceWriter};
use rsa::profile::RunReport;
use rsa::run::Accel;
use rsa::scene::Scene;
use rsa::spd::{load, nff};
use rsa::Status;

#[path = "fuzz/mutate.rs"]
mod mutate;

use mutate::{escape, minimise, Layout, Mutator, Rng};

// ---------------------------------------------------------------------------
// The harness

/// Longer than this, an execution is a hang (checked after the fact, and
/// once more on a second run, so that a busy machine does not fail it).
const TIME_LIMIT: Duration = Duration::from_secs(1);
/// Longer than this, the watchdog aborts the process with the input.
const WATCHDOG_LIMIT: Duration = Duration::from_secs(30);
/// No execution may hold more than this at once: beyond it the allocator
/// refuses, so that a runaway allocation fails here instead of taking the
/// machine's memory.
const HARD_LIMIT: usize = 2 << 30;

/// Counts live heap bytes and their peak.
struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// The bytes live when the running execution started (0: none running).
static BASE: AtomicUsize = AtomicUsize::new(0);

impl Counting {
    fn grow(size: usize) -> bool {
        let base = BASE.load(Ordering::Relaxed);
        let now = CURRENT.fetch_add(size, Ordering::Relaxed) + size;
        if base > 0 && now > base + HARD_LIMIT {
            CURRENT.fetch_sub(size, Ordering::Relaxed);
            return false;
        }
        PEAK.fetch_max(now, Ordering::Relaxed);
        true
    }
}

// SAFETY: forwards to the system allocator; the counters are only counters.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: AllocLayout) -> *mut u8 {
        if !Self::grow(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded.
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: AllocLayout) -> *mut u8 {
        if !Self::grow(layout.size()) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded.
        let p = unsafe { System.alloc_zeroed(layout) };
        if p.is_null() {
            CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: AllocLayout) {
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: AllocLayout, new_size: usize) -> *mut u8 {
        let old = layout.size();
        if new_size > old && !Self::grow(new_size - old) {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            if new_size > old {
                CURRENT.fetch_sub(new_size - old, Ordering::Relaxed);
            }
        } else if new_size < old {
            CURRENT.fetch_sub(old - new_size, Ordering::Relaxed);
        }
        p
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// One target at a time: the C API target reasons about which addresses
/// are live handles, which another test allocating handles on another
/// thread would break, and the peak of the allocator is process-wide.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// What the watchdog knows of the running execution.
struct Running {
    target: &'static str,
    since: Option<Instant>,
    input: Vec<u8>,
}

static RUNNING: Mutex<Running> = Mutex::new(Running {
    target: "",
    since: None,
    input: Vec::new(),
});

/// Aborts the process, naming the input, when one execution hangs past
/// [`WATCHDOG_LIMIT`] (a hang that never returns cannot be caught after the
/// fact).
fn start_watchdog() {
    static STARTED: OnceLock<()> = OnceLock::new();
    STARTED.get_or_init(|| {
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(500));
            let r = RUNNING.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(since) = r.since {
                if since.elapsed() > WATCHDOG_LIMIT {
                    let path = failure_dir().join(format!("{}-hang", r.target));
                    let _ = std::fs::write(&path, &r.input);
                    eprintln!(
                        "fuzz target {}: an execution hangs (> {WATCHDOG_LIMIT:?}); input {} (saved to {})",
                        r.target,
                        escape(&r.input),
                        path.display()
                    );
                    std::process::abort();
                }
            }
        });
    });
}

thread_local! {
    /// The message and place of the last panic on this thread.
    static PANIC: std::cell::RefCell<String> = const { std::cell::RefCell::new(String::new()) };
}

/// While fuzzing, panics are recorded instead of printed: thousands of
/// them may be caught while a failure is minimised.
fn quiet_panics() -> impl Drop {
    struct Restore;
    impl Drop for Restore {
        fn drop(&mut self) {
            if !std::thread::panicking() {
                let _ = std::panic::take_hook();
            }
        }
    }
    let loud = std::env::var_os("RSA_FUZZ_LOUD").is_some();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info.to_string();
        if loud {
            eprintln!("{msg}");
        }
        let _ = PANIC.try_with(|p| *p.borrow_mut() = msg);
    }));
    Restore
}

fn failure_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fuzz-failures");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn corpus_dir(target: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz/corpus")
        .join(target)
}

/// What one execution says about an input: `Ok` with the outcome's class
/// (for the corpus), or `Err` with the property it broke.
type Outcome = Result<String, String>;

struct Target {
    name: &'static str,
    mutator: Mutator,
    exec: fn(&[u8]) -> Outcome,
    /// The most heap an execution on an input of this many bytes may take.
    memory: fn(usize) -> usize,
    /// Applied to a mutant now and then (the trace's checksums, so that
    /// mutants get past them).
    repair: Option<fn(&mut Rng, &mut [u8])>,
}

/// A broken property: its kind (for minimising to the same failure) and
/// what was seen.
#[derive(Debug, Clone)]
struct Failure {
    kind: String,
    detail: String,
}

fn run_once(t: &Target, input: &[u8]) -> (std::thread::Result<Outcome>, Duration, usize) {
    {
        let mut r = RUNNING.lock().unwrap();
        r.target = t.name;
        r.input.clear();
        r.input.extend_from_slice(input);
        r.since = Some(Instant::now());
    }
    let base = CURRENT.load(Ordering::Relaxed).max(1);
    PEAK.store(base, Ordering::Relaxed);
    BASE.store(base, Ordering::Relaxed);
    let start = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(|| (t.exec)(input)));
    let took = start.elapsed();
    BASE.store(0, Ordering::Relaxed);
    let used = PEAK.load(Ordering::Relaxed).saturating_sub(base);
    RUNNING.lock().unwrap().since = None;
    (result, took, used)
}

/// Runs `input` once against the oracle.
fn check(t: &Target, input: &[u8]) -> std::result::Result<String, Failure> {
    let (result, took, used) = run_once(t, input);
    let outcome = match result {
        Err(_) => {
            let what = PANIC.with(|p| p.borrow().clone());
            return Err(Failure {
                kind: "panic".into(),
                detail: what,
            });
        }
        Ok(Err(e)) => {
            let kind = e.split(':').next().unwrap_or("").to_string();
            return Err(Failure {
                kind: format!("oracle {kind}"),
                detail: e,
            });
        }
        Ok(Ok(class)) => class,
    };
    let limit = (t.memory)(input.len());
    if used > limit {
        return Err(Failure {
            kind: "memory".into(),
            detail: format!(
                "{used} bytes at the peak, more than {limit} for {} bytes of input",
                input.len()
            ),
        });
    }
    if took > TIME_LIMIT {
        let (_, again, _) = run_once(t, input);
        if again > TIME_LIMIT {
            return Err(Failure {
                kind: "slow".into(),
                detail: format!("{took:?}, then {again:?}"),
            });
        }
    }
    Ok(outcome)
}

/// How long a fuzzing run lasts: whichever of the two ends it first.
struct Budget {
    execs: u64,
    seconds: f64,
    /// Say how far it got every million executions.
    progress: bool,
}

#[derive(Debug)]
struct Stats {
    execs: u64,
    seconds: f64,
    classes: usize,
    corpus: usize,
}

impl Stats {
    fn rate(&self) -> f64 {
        self.execs as f64 / self.seconds.max(1e-9)
    }
}

/// Numbers and quoted values taken out of a message, so that messages of
/// one kind are one class.
fn class_of(message: &str) -> String {
    let message = message.split(", found").next().unwrap_or("");
    let mut out = String::with_capacity(message.len());
    let mut quote = None;
    for c in message.chars() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '\'' || c == '"' || c == '`' => quote = Some(c),
            None if !c.is_ascii_digit() => out.push(c),
            None => {}
        }
        if out.len() >= 80 {
            break;
        }
    }
    out
}

/// Fuzz `t` from its corpus: every corpus entry first (the regression
/// cases), then mutants until the budget is spent. Panics with the
/// minimised input on the first failure.
fn fuzz(t: &Target, seed: u64, budget: Budget) -> Stats {
    fuzz_from(t, read_corpus(t.name), seed, budget)
}

/// As [`fuzz`], from the corpus given.
fn fuzz_from(t: &Target, mut corpus: Vec<Vec<u8>>, seed: u64, budget: Budget) -> Stats {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    start_watchdog();
    let _quiet = quiet_panics();
    assert!(!corpus.is_empty(), "no corpus for {}", t.name);
    let seeds = corpus.len();
    let mut classes: HashSet<String> = HashSet::new();
    let start = Instant::now();
    let mut execs = 0u64;
    let fail = |input: &[u8], f: Failure| -> ! {
        let kind = f.kind.clone();
        let small = minimise(
            input,
            &mut |cand| matches!(check(t, cand), Err(g) if g.kind == kind),
        );
        let again = check(t, &small).err().unwrap_or(f);
        let path = failure_dir().join(format!(
            "{}-{:016x}",
            t.name,
            xxhash_rust::xxh3::xxh3_64(&small)
        ));
        std::fs::write(&path, &small).unwrap();
        // the failure itself is reported as usual
        let _ = std::panic::take_hook();
        panic!(
            "fuzz target {}: {} ({}) on the input {} (minimised from {} bytes; saved to {})",
            t.name,
            again.kind,
            again.detail,
            escape(&small),
            input.len(),
            path.display()
        );
    };
    for entry in corpus.clone() {
        execs += 1;
        match check(t, &entry) {
            Ok(class) => {
                classes.insert(class);
            }
            Err(f) => fail(&entry, f),
        }
    }
    let mut rng = Rng::new(seed);
    while execs < budget.execs {
        if execs.is_multiple_of(256) && start.elapsed().as_secs_f64() > budget.seconds {
            break;
        }
        if budget.progress && execs.is_multiple_of(1_000_000) {
            eprintln!(
                "fuzz {}: {execs} executions, {:.0} s, corpus {}",
                t.name,
                start.elapsed().as_secs_f64(),
                corpus.len()
            );
        }
        let base = rng.below(corpus.len());
        let mut input = t.mutator.mutate(&mut rng, &corpus, base);
        if let Some(repair) = t.repair {
            repair(&mut rng, &mut input);
        }
        execs += 1;
        match check(t, &input) {
            Ok(class) => {
                if classes.len() < 100_000 && classes.insert(class) && corpus.len() < seeds + 4096 {
                    corpus.push(input);
                }
            }
            Err(f) => fail(&input, f),
        }
    }
    if std::env::var_os("RSA_FUZZ_CLASSES").is_some() {
        let mut all: Vec<&String> = classes.iter().collect();
        all.sort();
        for c in all.iter().take(200) {
            eprintln!("class: {c}");
        }
    }
    Stats {
        execs,
        seconds: start.elapsed().as_secs_f64(),
        classes: classes.len(),
        corpus: corpus.len(),
    }
}

fn read_corpus(target: &str) -> Vec<Vec<u8>> {
    let dir = corpus_dir(target);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    paths.sort();
    paths.iter().map(|p| std::fs::read(p).unwrap()).collect()
}

// ---------------------------------------------------------------------------
// The shared scene of the accel, trace and C API targets

/// Two triangles, a sphere and a cone: small enough to build every accel
/// in microseconds, with a primitive of each kind the SPD has.
fn tiny_scene() -> Scene {
    let mut s = Scene::new();
    s.add_triangles(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ],
        &[[0, 1, 2], [1, 3, 2]],
    )
    .unwrap();
    s.add_spheres(&[[0.5, 0.5, 2.0, 0.5]]).unwrap();
    s.add_cones(&[[2.0, 0.0, 0.0, 0.3, 2.0, 0.0, 1.0, 0.1]])
        .unwrap();
    s
}

/// The rays shot at the tiny scene: the same every time, so that a
/// recorded trace replays.
fn tiny_rays() -> Vec<Ray> {
    (0..12)
        .map(|i| {
            let x = (i % 4) as f32 * 0.6 - 0.2;
            let y = (i / 4) as f32 * 0.5;
            Ray::new(
                Vec3::new(x, y, 5.0),
                Vec3::new(0.1, 0.0, -1.0),
                0.0,
                f32::INFINITY,
            )
        })
        .collect()
}

/// Files the targets write, one directory a process so that a long run and
/// the suite can run at once.
fn sandbox() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("fuzz-sandbox-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

// ---------------------------------------------------------------------------
// NFF

const NFF_KEYWORDS: &[&str] = &[
    "b",
    "v",
    "from",
    "at",
    "up",
    "angle",
    "hither",
    "resolution",
    "l",
    "f",
    "c",
    "s",
    "p",
    "pp",
    "#",
    "\n",
    "p 999999999999",
    "pp 4294967296",
    "p -3",
    "p 3",
];

/// How many NFF executions have passed, to run the costlier checks on a
/// share of them.
static NFF_EXECS: AtomicU64 = AtomicU64::new(0);

fn exec_nff(input: &[u8]) -> Outcome {
    let n = NFF_EXECS.fetch_add(1, Ordering::Relaxed);
    let lines = input.iter().filter(|&&b| b == b'\n').count() + 1;
    let parsed = nff::parse_bytes(input);
    // Now and then, the same input through the C API's loader, from a file.
    if n.is_multiple_of(64) {
        check_load_nff(input, &parsed)?;
    }
    let scene = match parsed {
        Err(e) => {
            let msg = e.to_string();
            let line = e
                .line()
                .ok_or_else(|| format!("line: an NFF error without a line: {msg}"))?;
            if line == 0 || line > lines {
                return Err(format!(
                    "line: the error names line {line} of a text of {lines} lines: {msg}"
                ));
            }
            if !msg.starts_with(&format!("line {line}: ")) {
                return Err(format!(
                    "line: the message does not name line {line}: {msg}"
                ));
            }
            return Ok(class_of(&msg));
        }
        Ok(s) => s,
    };
    // What was read writes out and reads back.
    let text = nff::write(&scene);
    let again = nff::parse(&text)
        .map_err(|e| format!("writer: the written text does not read back: {e}\n{text}"))?;
    if again.objects.len() != scene.objects.len() || again.lights.len() != scene.lights.len() {
        return Err("writer: the written text reads back with other counts".into());
    }
    // Its geometry goes into a scene, or the error names the object.
    let geometry = match load::to_scene(&scene) {
        Ok(g) => g,
        Err(e) => {
            if !e.message.starts_with("NFF object ") || e.status == Status::ErrInternal {
                return Err(format!("object: {:?}: {}", e.status, e.message));
            }
            return Ok(class_of(&e.message));
        }
    };
    if geometry.len() != scene.objects.len() {
        return Err(format!(
            "ids: {} objects gave {} primitives",
            scene.objects.len(),
            geometry.len()
        ));
    }
    // Now and then, an accel over it answers a few rays.
    if n.is_multiple_of(16) && !scene.objects.is_empty() {
        let name = ["bvh", "kdtree", "grid", "naive"][(n / 16 % 4) as usize];
        let accel = Accel::build_with_env(&geometry, Some(name), &|_| None)
            .map_err(|e| format!("build: {name} refuses a scene it was given: {}", e.message))?;
        for r in tiny_rays() {
            let _ = accel.closest(&r);
            let _ = accel.occluded(&r);
        }
    }
    let c = scene.counts();
    Ok(format!(
        "ok s{} c{} p{} pp{} v{} l{}",
        c.spheres.min(1),
        c.cones.min(1),
        c.polygons.min(1),
        c.patches.min(1),
        scene.view.is_some() as u8,
        scene.lights.len().min(1)
    ))
}

/// `rsa_scene_load_nff` on `input` written to a file: it succeeds when the
/// reader and the scene accept the input, and fails with the reader's
/// message (naming the line) when the reader does not.
fn check_load_nff(input: &[u8], parsed: &Result<nff::NffScene, nff::NffError>) -> Outcome {
    use rsa::ffi::*;
    let path = sandbox().join("load.nff");
    std::fs::write(&path, input).unwrap();
    let c = CString::new(path.to_str().unwrap()).unwrap();
    let scene = rsa_scene_new();
    // SAFETY: a live scene and a NUL-terminated path.
    let st = unsafe { rsa_scene_load_nff(scene, c.as_ptr()) };
    let msg = last_error();
    // SAFETY: the live scene made above.
    let size = unsafe { rsa_scene_size(scene) };
    // SAFETY: as above, freed once.
    unsafe { rsa_scene_free(scene) };
    match (parsed, st) {
        (Err(e), rsa_status::RSA_ERR_PARSE) => {
            let line = format!("line {}", e.line().unwrap_or(0));
            if !msg.contains(&line) || !msg.starts_with("rsa_scene_load_nff: ") {
                return Err(format!("load: the C API's message {msg:?} lacks {line:?}"));
            }
            if size != 0 {
                return Err(format!("load: a failed load left {size} primitives"));
            }
        }
        (Err(e), st) => return Err(format!("load: {st:?} for the parse error {e}")),
        (Ok(_), rsa_status::RSA_OK) => {}
        (Ok(_), rsa_status::RSA_ERR_INVALID_ARGUMENT) if msg.contains("NFF object ") => {}
        (Ok(_), st) => return Err(format!("load: {st:?} for a text that parses: {msg}")),
    }
    Ok(String::new())
}

fn nff_target() -> Target {
    Target {
        name: "nff",
        mutator: Mutator {
            layout: Layout::Text,
            keywords: NFF_KEYWORDS,
            separators: b"",
            max_len: 1 << 14,
        },
        exec: exec_nff,
        // the scene is a few times the text; the C API's copy is another
        memory: |n| 256 * n + (8 << 20),
        repair: None,
    }
}

// ---------------------------------------------------------------------------
// Traces

static TRACE_EXECS: AtomicU64 = AtomicU64::new(0);

/// Where a message about a trace may place the problem.
const TRACE_PLACES: &[&str] = &[
    "header",
    "block",
    "trailer",
    "byte",
    "version",
    "quer",
    "accel",
    "extra",
    "not a trace file",
    "incomplete",
    "object",
];

fn exec_trace(input: &[u8]) -> Outcome {
    let n = TRACE_EXECS.fetch_add(1, Ordering::Relaxed);
    let t = match Trace::parse(input, "fuzz.rsat") {
        Err(e) => {
            if e.status != Status::ErrParse {
                return Err(format!("status: {:?} for {}", e.status, e.message));
            }
            if !e.message.contains("fuzz.rsat") {
                return Err(format!(
                    "name: the message does not name the file: {}",
                    e.message
                ));
            }
            if !TRACE_PLACES.iter().any(|p| e.message.contains(p)) {
                return Err(format!("place: the message places nothing: {}", e.message));
            }
            return Ok(class_of(&e.message));
        }
        Ok(t) => t,
    };
    let h = &t.header;
    let n_entries = t.len();
    if n_entries as u64 != h.queries || t.ids.len() != n_entries || t.ts.len() != n_entries {
        return Err("counts: the entries do not match the header".into());
    }
    if t.extra.len() != n_entries * h.extra as usize {
        return Err("extra: extra bytes do not match the entries".into());
    }
    if h.n_obj > 0 && t.ids.iter().any(|&id| id != NO_HIT && id as u64 >= h.n_obj) {
        return Err("ids: an answer beyond the scene was accepted".into());
    }
    // Now and then, replay what was accepted on the scene it claims.
    let scene = tiny_scene();
    if n.is_multiple_of(8) && h.scene_hash == scene.hash() && h.n_obj == scene.len() as u64 {
        replay(input, n)?;
    }
    Ok(format!(
        "ok v{} x{} q{}",
        h.version,
        h.extra.min(1),
        h.queries.min(2)
    ))
}

/// An accepted trace replays (or diverges, with a message) without a panic.
fn replay(input: &[u8], n: u64) -> Outcome {
    let path = sandbox().join("replay.rsat");
    std::fs::write(&path, input).unwrap();
    let how = if n.is_multiple_of(16) {
        "keyed"
    } else {
        "sequence"
    };
    let spec = format!("naive;mode=replay;replay={how};trace={}", path.display());
    let scene = tiny_scene();
    let accel = Accel::build_with_env(&scene, Some(&spec), &|_| None)
        .map_err(|e| format!("replay: an accepted trace does not load: {}", e.message))?;
    for r in tiny_rays() {
        match accel.closest(&r) {
            Ok(Some(h)) if h.id as usize >= scene.len() => {
                return Err(format!("replay: answer {} beyond the scene", h.id))
            }
            Err(e) if !e.message.contains("diverged") => {
                return Err(format!("replay: {}", e.message))
            }
            _ => {}
        }
        let _ = accel.occluded(&r);
    }
    let json = accel.report_json();
    RunReport::from_json(&json, "the replay")
        .map_err(|e| format!("replay: its report does not read back: {}", e.message))?;
    Ok(String::new())
}

/// Puts right what a mutant broke of the checksums (and now and then the
/// counts), so that mutants reach the checks behind them.
fn repair_trace(rng: &mut Rng, b: &mut [u8]) {
    use xxhash_rust::xxh3::{xxh3_64, Xxh3};
    let r = rng.below(4);
    if r == 0 {
        return;
    }
    let fix_counts = r == 1;
    let u32_at = |b: &[u8], i: usize| u32::from_le_bytes(b[i..i + 4].try_into().unwrap());
    if b.len() < 48 {
        return;
    }
    let version = u32_at(b, 8);
    let mut at = 48;
    let extra = if version == 2 {
        if b.len() < at + 4 {
            return;
        }
        at += 4;
        u32_at(b, at - 4) as usize
    } else {
        0
    };
    if extra > 256 || b.len() < at + 4 {
        return;
    }
    let alen = u32_at(b, at) as usize;
    at += 4;
    if alen > 1 << 16 || b.len() < at + alen + 8 {
        return;
    }
    let header_end = at + alen;
    let entry = 16 + extra;
    // the blocks and their sums
    let mut pos = header_end + 8;
    let mut chain = Xxh3::new();
    let (mut blocks, mut queries) = (0u32, 0u64);
    while b.len() >= pos + 8 && &b[pos..pos + 4] == b"BLK1" {
        let start = pos + 4;
        let count = u32_at(b, start) as usize;
        let body = 4 + count * entry;
        if b.len() < start + body + 8 {
            break;
        }
        let sum = xxh3_64(&b[start..start + body]);
        b[start + body..start + body + 8].copy_from_slice(&sum.to_le_bytes());
        chain.update(&sum.to_le_bytes());
        blocks += 1;
        queries += count as u64;
        pos = start + body + 8;
    }
    if b.len() >= pos + 20 && &b[pos..pos + 4] == b"END1" {
        if fix_counts {
            b[pos + 4..pos + 12].copy_from_slice(&queries.to_le_bytes());
        }
        b[pos + 12..pos + 20].copy_from_slice(&chain.digest().to_le_bytes());
    }
    if fix_counts {
        b[32..40].copy_from_slice(&queries.to_le_bytes());
        b[40..44].copy_from_slice(&blocks.to_le_bytes());
    }
    let sum = xxh3_64(&b[..header_end]);
    b[header_end..header_end + 8].copy_from_slice(&sum.to_le_bytes());
}

fn trace_target() -> Target {
    Target {
        name: "trace",
        mutator: Mutator {
            layout: Layout::Binary,
            keywords: &["RSATRACE", "BLK1", "END1"],
            separators: b"",
            max_len: 1 << 14,
        },
        exec: exec_trace,
        // three arrays of the entries, about the size of the file
        memory: |n| 4 * n + (4 << 20),
        repair: Some(repair_trace),
    }
}

// ---------------------------------------------------------------------------
// Accelerator strings and the environment

const ACCEL_KEYWORDS: &[&str] = &[
    "naive",
    "grid",
    "bvh",
    "kdtree",
    "embree",
    "resolution",
    "dims",
    "mailbox",
    "width",
    "leaf_size",
    "bins",
    "threads",
    "simd",
    "c_ts",
    "c_it",
    "empty_bonus",
    "max_depth",
    "geometry",
    "quality",
    "robust",
    "mode",
    "trace",
    "k",
    "replay",
    "count",
    "report",
    "normal",
    "record",
    "verify",
    "sequence",
    "keyed",
    "on",
    "off",
    "auto",
    "avx512",
    "avx2",
    "sse2",
    "scalar",
    "low",
    "high",
    "native",
    "user",
    "2x2x2",
    "1024x1024x1024",
    "0x1x1",
    "RSA_ACCEL",
    "RSA_MODE",
    "RSA_K",
    "RSA_COUNT",
    "RSA_REPLAY",
    "RSA_TRACE",
    "RSA_REPORT",
    "=",
    ";",
    ":",
    ",",
];

/// The input: the accelerator string on the first line, then the
/// environment, one `NAME=value` a line.
fn split_accel(input: &[u8]) -> (String, HashMap<String, String>) {
    let text = String::from_utf8_lossy(input);
    let mut lines = text.split('\n');
    let accel = lines.next().unwrap_or("").to_string();
    let env = lines
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    (accel, env)
}

/// Whether `message` names something of the input: a token of the
/// accelerator string or an environment variable given, or an empty key
/// as `''`.
fn names_part_of<'a>(message: &str, accel: &'a str, env: &'a HashMap<String, String>) -> bool {
    let pieces = |text: &'a str| {
        text.split([';', ':', ',', '='])
            .chain(text.split([';', ':', ',']))
            .chain(text.split([';', ':']))
            .chain(text.split(';'))
            .map(str::trim)
    };
    let mut parts: Vec<&str> = pieces(accel).collect();
    for (k, v) in env {
        parts.push(k.trim());
        parts.extend(pieces(v));
    }
    parts.retain(|p| !p.is_empty());
    // or a value quoted in the message is a piece of the input
    let quoted = message.split('\'').skip(1).step_by(2);
    let input_has =
        |q: &str| accel.contains(q) || env.iter().any(|(k, v)| k.contains(q) || v.contains(q));
    parts.iter().any(|p| message.contains(p)) || quoted.into_iter().any(|q| input_has(q.trim()))
}

/// The largest grid the accel target builds over its one-object-a-kind
/// scene: the grid's own limits (2^27 cells, 4 GiB) let `dims=` on four
/// objects allocate half a gigabyte, which a user who asks for it gets.
const GRID_CELLS_BUILT: f64 = 65536.0;
/// The largest K the accel target builds with (the library's bound is
/// 1000: a run of a thousand times its tests).
const MAX_K_BUILT: u32 = 64;
/// The most build threads the accel target asks for (the library's bound
/// is 256, a pool that takes a second or more to start and stop here).
const MAX_THREADS_BUILT: u64 = 8;

/// The class of an accel error: the start of its message, before the
/// values of the input it quotes.
fn accel_class(message: &str) -> String {
    let m = class_of(message);
    m.split('=').next().unwrap_or("").chars().take(40).collect()
}

fn exec_accel(input: &[u8]) -> Outcome {
    let (accel, env) = split_accel(input);
    let sand = sandbox().join("accel");
    let lookup = |k: &str| -> Option<String> {
        let v = env.get(k)?;
        // Files named by the environment go to the sandbox.
        match k {
            "RSA_TRACE" => Some(sand.join("trace.rsat").display().to_string()),
            "RSA_REPORT" => Some(sand.join("report.json").display().to_string()),
            _ => Some(v.clone()),
        }
    };
    let spec = match rsa::run::spec::parse(Some(&accel), rsa::accel::DEFAULT, &lookup) {
        Err(e) => {
            if e.status == Status::ErrInternal || !names_part_of(&e.message, &accel, &env) {
                return Err(format!(
                    "option: {:?} names no part of the input: {}",
                    e.status, e.message
                ));
            }
            return Ok(accel_class(&e.message));
        }
        Ok(s) => s,
    };
    // Files named in the string itself could be anywhere: not built.
    if spec.run.trace_from_option || spec.run.report_from_option {
        return Ok("ok paths".into());
    }
    if spec.name == "grid" {
        let cells = match spec.options.get("dims") {
            Some(d) => d
                .split('x')
                .map(|x| x.trim().parse::<f64>().unwrap_or(1.0))
                .product::<f64>(),
            None => {
                spec.options
                    .get("resolution")
                    .and_then(|r| r.parse::<f64>().ok())
                    .unwrap_or(1.0)
                    * 4.0
            }
        };
        if cells.is_nan() || cells > GRID_CELLS_BUILT {
            return Ok("ok big grid".into());
        }
    }
    // K repeats every test: a K of billions is a run of that length.
    if spec.run.k > MAX_K_BUILT {
        return Ok("ok big k".into());
    }
    // A build pool of a thousand threads on a shared machine takes seconds
    // to start and stop, whatever the scene.
    let threads = spec.options.get("threads").map(|t| t.trim().parse::<u64>());
    if threads.is_some_and(|t| matches!(t, Ok(n) if n > MAX_THREADS_BUILT)) {
        return Ok("ok many threads".into());
    }
    let uses_files = spec.run.trace.is_some() || spec.run.report.is_some();
    if uses_files {
        std::fs::create_dir_all(&sand).unwrap();
    }
    let scene = tiny_scene();
    let result = Accel::build_with_env(&scene, Some(&accel), &lookup);
    let outcome = match result {
        Err(e) => {
            if e.status == Status::ErrInternal || !names_part_of(&e.message, &accel, &env) {
                // A trace the sandbox lacks is named by its path, not by the input.
                let io = matches!(
                    e.status,
                    Status::ErrIo | Status::ErrParse | Status::ErrTraceMismatch
                ) && e.message.contains("trace");
                if !io {
                    return Err(format!(
                        "build: {:?} names no part of the input: {}",
                        e.status, e.message
                    ));
                }
            }
            accel_class(&e.message)
        }
        Ok(a) => {
            for r in tiny_rays() {
                let _ = a.closest(&r);
                let _ = a.occluded(&r);
            }
            let json = a.report_json();
            let back = RunReport::from_json(&json, "the accel")
                .map_err(|e| format!("report: does not read back: {}\n{json}", e.message))?;
            if back.n_rays + back.n_invalid != 24 {
                return Err(format!(
                    "report: 24 queries counted as {} + {} invalid",
                    back.n_rays, back.n_invalid
                ));
            }
            drop(a);
            format!("ok {} {}", spec.name, spec.run.mode.name())
        }
    };
    if uses_files {
        let _ = std::fs::remove_dir_all(&sand);
    }
    Ok(outcome)
}

fn accel_target() -> Target {
    Target {
        name: "accel",
        mutator: Mutator {
            layout: Layout::Text,
            keywords: ACCEL_KEYWORDS,
            separators: b";:,=x",
            max_len: 512,
        },
        exec: exec_accel,
        // a tiny scene's accels, and the threads a build may start
        memory: |n| 64 * n + (64 << 20),
        repair: None,
    }
}

// ---------------------------------------------------------------------------
// JSON reports

const JSON_KEYWORDS: &[&str] = &[
    "null",
    "true",
    "false",
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"accel\"",
    "\"n_rays\"",
    "\"t_r\"",
    "\"valid\"",
    "\"mode\"",
    "\"k\"",
    "\"error\"",
    "\"tests_repeatable\"",
    "\"queries\"",
    "\"\\u0000\"",
    "\"\\ud800\"",
    "1e400",
    "-1",
    "18446744073709551616",
    "[[[[[[[[[[[[[[[[",
];

fn exec_json(input: &[u8]) -> Outcome {
    let text = String::from_utf8_lossy(input);
    match RunReport::from_json(&text, "fuzz.json") {
        Err(e) => {
            if e.status != Status::ErrParse
                || !e.message.contains("fuzz.json")
                || !e.message.contains("line ")
                || !e.message.contains("column ")
            {
                return Err(format!("place: {:?}: {}", e.status, e.message));
            }
            Ok(class_of(&e.message))
        }
        Ok(r) => {
            // What was read writes out and reads back the same.
            let out = serde_json::to_value(&r).map_err(|e| format!("write: {e}"))?;
            let text = out.to_string();
            let back = RunReport::from_json(&text, "again").map_err(|e| {
                format!(
                    "write: the written report does not read back: {}",
                    e.message
                )
            })?;
            if serde_json::to_value(&back).map_err(|e| format!("write: {e}"))? != out {
                return Err(format!("write: the report reads back otherwise: {text}"));
            }
            Ok("ok".into())
        }
    }
}

fn json_target() -> Target {
    Target {
        name: "json",
        mutator: Mutator {
            layout: Layout::Text,
            keywords: JSON_KEYWORDS,
            separators: b"{}[],:\"",
            max_len: 1 << 13,
        },
        exec: exec_json,
        memory: |n| 64 * n + (1 << 20),
        repair: None,
    }
}

// ---------------------------------------------------------------------------
// Sequences of C API calls

mod capi {
    use super::*;
    use rsa::ffi::*;
    use std::ptr::{null, null_mut};

    #[derive(Clone, Copy, PartialEq, Eq, Debug)]
    pub enum Kind {
        Scene,
        Accel,
        Probe,
    }

    impl Kind {
        fn c_name(self) -> &'static str {
            match self {
                Kind::Scene => "rsa_scene",
                Kind::Accel => "rsa_accel",
                Kind::Probe => "rsa_probe",
            }
        }
    }

    /// What a live handle is known to hold.
    #[derive(Clone, Copy, Debug)]
    struct Live {
        kind: Kind,
        /// Primitives (a scene) or objects built over (an accel).
        size: usize,
        /// Queries asked of an accel (valid or not).
        queries: u64,
    }

    /// What the call should do with a pointer argument.
    #[derive(Clone, Copy, PartialEq, Debug)]
    enum Expect {
        Null,
        Live,
        /// Freed, another type's, or no handle at all.
        Bad,
    }

    /// The model of the handles: by address, since the allocator reuses
    /// the memory of a freed handle for the next one.
    struct Model {
        live: HashMap<usize, Live>,
        /// Addresses of freed handles not live again.
        freed: Vec<usize>,
        /// Not a handle: random words, aligned.
        junk: Box<[u64; 8]>,
        /// Live handles in the order made, for picking.
        order: Vec<usize>,
    }

    struct Program<'a> {
        data: &'a [u8],
        at: usize,
    }

    impl Program<'_> {
        fn byte(&mut self) -> u8 {
            let b = self.data.get(self.at).copied().unwrap_or(0);
            self.at += 1;
            b
        }
        fn done(&self) -> bool {
            self.at >= self.data.len()
        }
        fn float(&mut self) -> f32 {
            const NICE: &[f32] = &[
                0.0,
                1.0,
                -1.0,
                0.5,
                2.0,
                -0.0,
                1e-30,
                1e30,
                3e38,
                f32::MAX,
                f32::MIN_POSITIVE,
                1e-45,
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                100.0,
            ];
            let b = self.byte();
            if b < 0xf0 {
                (b % 16) as f32 * 0.25 - 1.0
            } else if b < 0xff {
                NICE[(b - 0xf0) as usize % NICE.len()]
            } else {
                let w = [self.byte(), self.byte(), self.byte(), self.byte()];
                f32::from_le_bytes(w)
            }
        }
        fn floats(&mut self, n: usize) -> Vec<f32> {
            (0..n).map(|_| self.float()).collect()
        }
        fn ray(&mut self) -> rsa_ray {
            let org = [self.float(), self.float(), self.float() + 3.0];
            let dir = [self.float(), self.float(), -1.0 + self.float()];
            let b = self.byte();
            let (tmin, tmax) = match b % 8 {
                0 => (f32::NAN, f32::INFINITY),
                1 => (2.0, 1.0),
                2 => (0.0, f32::NAN),
                3 => (-1.0, 0.5),
                _ => (0.0, f32::INFINITY),
            };
            rsa_ray {
                org,
                tmin,
                dir,
                tmax,
            }
        }
    }

    fn last_error_here() -> String {
        last_error()
    }

    /// Sets a known last error, so that a void call's failure (or its
    /// success) shows.
    fn sentinel() {
        // SAFETY: NULL is a valid argument.
        unsafe { rsa_scene_size(null()) };
    }
    const SENTINEL: &str = "rsa_scene_size: scene is NULL";

    thread_local! {
        /// The (function, status, argument) triples seen in this program:
        /// its outcome's class.
        static SEEN: std::cell::RefCell<std::collections::BTreeSet<String>> =
            const { std::cell::RefCell::new(std::collections::BTreeSet::new()) };
    }

    fn seen(what: String) {
        SEEN.with(|s| s.borrow_mut().insert(what));
    }

    fn no_internal(function: &str) -> Result<(), String> {
        let e = last_error_here();
        if e.contains("internal error") || e.contains("panic") {
            return Err(format!("internal: {function} panicked: {e}"));
        }
        Ok(())
    }

    impl Model {
        fn new(rng_words: [u64; 8]) -> Model {
            Model {
                live: HashMap::new(),
                freed: Vec::new(),
                junk: Box::new(rng_words),
                order: Vec::new(),
            }
        }

        fn made(&mut self, ptr: usize, kind: Kind, size: usize) -> Result<(), String> {
            if ptr == 0 {
                return Err(format!("new: a NULL {} without a reason", kind.c_name()));
            }
            if self.live.contains_key(&ptr) {
                return Err(format!("new: a new {} at a live address", kind.c_name()));
            }
            self.freed.retain(|&a| a != ptr);
            self.live.insert(
                ptr,
                Live {
                    kind,
                    size,
                    queries: 0,
                },
            );
            self.order.push(ptr);
            Ok(())
        }

        fn gone(&mut self, ptr: usize) {
            self.live.remove(&ptr);
            self.order.retain(|&a| a != ptr);
            self.freed.push(ptr);
        }

        /// A pointer for an argument of `kind`: NULL, a live handle of the
        /// kind, a freed one, another kind's, random words or a
        /// misaligned pointer.
        fn pick(&self, p: &mut Program, kind: Kind) -> usize {
            let b = p.byte();
            let of = |k: Kind| -> Vec<usize> {
                self.order
                    .iter()
                    .copied()
                    .filter(|a| self.live[a].kind == k)
                    .collect()
            };
            let choose = |v: Vec<usize>, p: &mut Program| -> usize {
                if v.is_empty() {
                    0
                } else {
                    v[p.byte() as usize % v.len()]
                }
            };
            match b % 10 {
                0 => 0,
                1..=4 => choose(of(kind), p),
                5 | 6 => choose(self.freed.clone(), p),
                7 => {
                    let others: Vec<usize> = self
                        .order
                        .iter()
                        .copied()
                        .filter(|a| self.live[a].kind != kind)
                        .collect();
                    choose(others, p)
                }
                8 => self.junk.as_ptr() as usize + 8 * (p.byte() as usize % 8),
                _ => self.junk.as_ptr() as usize + 1 + p.byte() as usize % 7,
            }
        }

        fn expect(&self, ptr: usize, kind: Kind) -> Expect {
            if ptr == 0 {
                Expect::Null
            } else if self.live.get(&ptr).is_some_and(|l| l.kind == kind) {
                Expect::Live
            } else {
                Expect::Bad
            }
        }
    }

    /// The status of a call on a pointer argument: NULL and bad handles
    /// fail with their own statuses and a message naming the argument;
    /// a live handle gives one of `allowed`.
    fn check_status(
        function: &str,
        st: rsa_status,
        expect: Expect,
        kind: Kind,
        allowed: &[rsa_status],
    ) -> Result<(), String> {
        no_internal(function)?;
        seen(format!("{function} {st:?} {expect:?}"));
        if st == rsa_status::RSA_ERR_INTERNAL {
            return Err(format!("internal: {function} returned RSA_ERR_INTERNAL"));
        }
        let e = last_error_here();
        match expect {
            Expect::Null => {
                if st != rsa_status::RSA_ERR_NULL || !e.starts_with(function) || !e.contains("NULL")
                {
                    return Err(format!("null: {function} on NULL gave {st:?}, {e:?}"));
                }
            }
            Expect::Bad => {
                let want = format!("is not a live {}", kind.c_name());
                if st != rsa_status::RSA_ERR_INVALID_ARGUMENT
                    || !e.starts_with(function)
                    || !e.contains(&want)
                {
                    return Err(format!(
                        "bad: {function} on a bad handle gave {st:?}, {e:?}"
                    ));
                }
            }
            Expect::Live => {
                if !allowed.contains(&st) {
                    return Err(format!("status: {function} gave {st:?}: {e:?}"));
                }
                if st != rsa_status::RSA_OK && !e.starts_with(function) {
                    return Err(format!(
                        "message: {function} failed with {st:?} but the last error is {e:?}"
                    ));
                }
            }
        }
        Ok(())
    }

    /// For a call with no status: what the last error says of it.
    fn check_void(
        function: &str,
        expect: Expect,
        kind: Kind,
        null_is_noop: bool,
    ) -> Result<(), String> {
        no_internal(function)?;
        let e = last_error_here();
        let quiet = e == SENTINEL;
        seen(format!("{function} {quiet} {expect:?}"));
        let ok = match expect {
            Expect::Live => quiet,
            Expect::Null if null_is_noop => quiet,
            Expect::Null => e.starts_with(function) && e.contains("NULL"),
            Expect::Bad => {
                e.starts_with(function) && e.contains(&format!("is not a live {}", kind.c_name()))
            }
        };
        if !ok {
            return Err(format!(
                "void: {function} ({expect:?} {}) left {e:?}",
                kind.c_name()
            ));
        }
        Ok(())
    }

    fn size_of(m: &Model, scene: usize) -> usize {
        m.live[&scene].size
    }

    /// The scene's size from the library, checked against the model.
    fn check_size(m: &Model, scene: usize, function: &str) -> Result<(), String> {
        // SAFETY: a live scene handle.
        let n = unsafe { rsa_scene_size(scene as *const rsa_scene) };
        if n != size_of(m, scene) {
            return Err(format!(
                "size: after {function} the scene holds {n}, expected {}",
                size_of(m, scene)
            ));
        }
        Ok(())
    }

    const ACCELS: &[&str] = &[
        "naive",
        "grid",
        "grid:resolution=2,mailbox=off;k=2;count=off",
        "bvh",
        "bvh:width=4,leaf_size=1",
        "kdtree",
        "kdtree:c_ts=1,c_it=1.5,max_depth=30",
        "kdtre",
        "grid:bogus=1",
        "bvh;k=0",
        "",
    ];

    /// Runs the program in `data` against the model.
    pub fn exec(data: &[u8]) -> Outcome {
        let mut p = Program { data, at: 0 };
        let mut words = [0u64; 8];
        for (i, w) in words.iter_mut().enumerate() {
            *w = 0x0123_4567_89ab_cdef_u64.rotate_left(i as u32 * 7) ^ 0x5555;
        }
        let mut m = Model::new(words);
        let mut ops = String::new();
        SEEN.with(|s| s.borrow_mut().clear());
        let r = run(&mut p, &mut m, &mut ops);
        // Whatever happened, everything live is freed.
        let mut order = m.order.clone();
        order.sort_by_key(|a| m.live[a].kind != Kind::Accel);
        for a in order {
            sentinel();
            // SAFETY: live handles of the model, each freed once.
            unsafe {
                match m.live[&a].kind {
                    Kind::Scene => rsa_scene_free(a as *mut rsa_scene),
                    Kind::Accel => rsa_free(a as *mut rsa_accel),
                    Kind::Probe => rsa_probe_free(a as *mut rsa_probe),
                }
            }
            check_void("rsa_*free", Expect::Live, m.live[&a].kind, true)?;
        }
        r.map_err(|e| format!("{e} (after {ops})"))?;
        Ok(SEEN.with(|s| s.borrow().iter().cloned().collect::<Vec<_>>().join(",")))
    }

    fn run(p: &mut Program, m: &mut Model, ops: &mut String) -> Result<(), String> {
        use rsa_status::*;
        let mut steps = 0;
        while !p.done() && steps < 64 {
            steps += 1;
            let op = p.byte() % 20;
            ops.push((b'a' + op) as char);
            sentinel();
            match op {
                0 => {
                    let s = rsa_scene_new();
                    no_internal("rsa_scene_new")?;
                    m.made(s as usize, Kind::Scene, 0)?;
                }
                1 => {
                    let s = m.pick(p, Kind::Scene);
                    let e = m.expect(s, Kind::Scene);
                    // SAFETY: NULL, a handle (live or freed), or junk words.
                    unsafe { rsa_scene_free(s as *mut rsa_scene) };
                    check_void("rsa_scene_free", e, Kind::Scene, true)?;
                    if e == Expect::Live {
                        m.gone(s);
                    }
                }
                2 => {
                    let s = m.pick(p, Kind::Scene);
                    let e = m.expect(s, Kind::Scene);
                    // SAFETY: as above.
                    let n = unsafe { rsa_scene_size(s as *const rsa_scene) };
                    no_internal("rsa_scene_size")?;
                    if e == Expect::Live && n != size_of(m, s) {
                        return Err(format!("size: {n} for a scene of {}", size_of(m, s)));
                    }
                    if e != Expect::Live && n != 0 {
                        return Err(format!("size: {n} for a bad scene handle"));
                    }
                }
                3..=6 | 16 => {
                    let s = m.pick(p, Kind::Scene);
                    let e = m.expect(s, Kind::Scene);
                    let (function, st, added) = add(p, s, op)?;
                    check_status(
                        function,
                        st,
                        e,
                        Kind::Scene,
                        &[
                            RSA_OK,
                            RSA_ERR_NULL,
                            RSA_ERR_INVALID_ARGUMENT,
                            RSA_ERR_NO_MEMORY,
                            RSA_ERR_PARSE,
                            RSA_ERR_IO,
                        ],
                    )?;
                    if e == Expect::Live {
                        if st == RSA_OK {
                            let before = m.live[&s].size;
                            let added = match added {
                                Some(n) => n,
                                None => {
                                    // SAFETY: a live scene handle.
                                    let now = unsafe { rsa_scene_size(s as *const rsa_scene) };
                                    now - before
                                }
                            };
                            m.live.get_mut(&s).unwrap().size = before + added;
                        }
                        // a failed add changes nothing
                        check_size(m, s, function)?;
                    }
                }
                7 => {
                    let s = m.pick(p, Kind::Scene);
                    let e = m.expect(s, Kind::Scene);
                    let which = p.byte() as usize % (ACCELS.len() + 1);
                    let name = ACCELS.get(which).map(|a| CString::new(*a).unwrap());
                    let name_ptr = name.as_ref().map_or(null(), |c| c.as_ptr());
                    let mut out: *mut rsa_accel = 8usize as *mut rsa_accel;
                    let out_null = p.byte().is_multiple_of(16);
                    let out_ptr = if out_null {
                        null_mut()
                    } else {
                        &mut out as *mut _
                    };
                    // SAFETY: a scene pointer as above, a string or NULL, and
                    // a writable out or NULL.
                    let st = unsafe { rsa_build(s as *const rsa_scene, name_ptr, out_ptr) };
                    let e = if out_null { Expect::Null } else { e };
                    check_status(
                        "rsa_build",
                        st,
                        e,
                        Kind::Scene,
                        &[
                            RSA_OK,
                            RSA_ERR_UNKNOWN_ACCEL,
                            RSA_ERR_INVALID_ARGUMENT,
                            RSA_ERR_UNAVAILABLE,
                            RSA_ERR_NO_MEMORY,
                        ],
                    )?;
                    if !out_null {
                        if st == RSA_OK {
                            let size = size_of(m, s);
                            m.made(out as usize, Kind::Accel, size)?;
                        } else if !out.is_null() {
                            return Err("build: a failed build left *out set".into());
                        }
                    }
                }
                8 | 9 => {
                    let a = m.pick(p, Kind::Accel);
                    let e = m.expect(a, Kind::Accel);
                    let ray = p.ray();
                    let ray_null = p.byte().is_multiple_of(16);
                    let ray_ptr: *const rsa_ray = if ray_null { null() } else { &ray };
                    let (function, found, hit) = if op == 8 {
                        let mut hit = rsa_hit {
                            t: -7.0,
                            id: 77,
                            u: 0.0,
                            v: 0.0,
                            normal: [0.0; 3],
                        };
                        let hit_null = p.byte().is_multiple_of(16);
                        let hit_ptr: *mut rsa_hit = if hit_null { null_mut() } else { &mut hit };
                        // SAFETY: an accel pointer as above, a ray or NULL,
                        // a writable hit or NULL.
                        let f = unsafe { rsa_shoot(a as *mut rsa_accel, ray_ptr, hit_ptr) };
                        ("rsa_shoot", f, (!hit_null).then_some(hit))
                    } else {
                        // SAFETY: as above.
                        let f = unsafe { rsa_occluded(a as *mut rsa_accel, ray_ptr) };
                        ("rsa_occluded", f, None)
                    };
                    no_internal(function)?;
                    if let Some(h) = hit {
                        if !found && h.id != NO_HIT {
                            return Err(format!("miss: {function} missed with hit.id {}", h.id));
                        }
                        if found && e == Expect::Live && h.id as usize >= m.live[&a].size {
                            return Err(format!("hit: id {} of {} objects", h.id, m.live[&a].size));
                        }
                    }
                    if e == Expect::Live {
                        m.live.get_mut(&a).unwrap().queries += 1;
                    } else if found {
                        return Err(format!("hit: {function} hit through a bad handle"));
                    } else {
                        check_void(function, e, Kind::Accel, false)?;
                    }
                }
                10 => {
                    let a = m.pick(p, Kind::Accel);
                    let e = m.expect(a, Kind::Accel);
                    let n = p.byte() as usize % 4;
                    let rays: Vec<rsa_ray> = (0..n).map(|_| p.ray()).collect();
                    let mut hits = vec![
                        rsa_hit {
                            t: 0.0,
                            id: 5,
                            u: 0.0,
                            v: 0.0,
                            normal: [0.0; 3]
                        };
                        n
                    ];
                    let b = p.byte();
                    let rays_ptr = if b.is_multiple_of(8) {
                        null()
                    } else {
                        rays.as_ptr()
                    };
                    let hits_ptr = if b % 8 == 1 {
                        null_mut()
                    } else {
                        hits.as_mut_ptr()
                    };
                    // Half the batches ask for occlusion instead (the same
                    // checks, the answers into bools).
                    let mut blocked = vec![true; n];
                    let any = b >= 128;
                    let blocked_ptr = if b % 8 == 1 {
                        null_mut()
                    } else {
                        blocked.as_mut_ptr()
                    };
                    // SAFETY: n rays and n hits (or bools), or NULL.
                    let st = unsafe {
                        if any {
                            rsa_occluded_n(a as *mut rsa_accel, rays_ptr, blocked_ptr, n)
                        } else {
                            rsa_shoot_n(a as *mut rsa_accel, rays_ptr, hits_ptr, n)
                        }
                    };
                    check_status(
                        if any { "rsa_occluded_n" } else { "rsa_shoot_n" },
                        st,
                        e,
                        Kind::Accel,
                        &[RSA_OK, RSA_ERR_NULL, RSA_ERR_INVALID_ARGUMENT],
                    )?;
                    if e == Expect::Live {
                        m.live.get_mut(&a).unwrap().queries += n as u64;
                    }
                }
                11 => {
                    let a = m.pick(p, Kind::Accel);
                    let e = m.expect(a, Kind::Accel);
                    report(p, m, a, e)?;
                }
                12 => {
                    let a = m.pick(p, Kind::Accel);
                    let e = m.expect(a, Kind::Accel);
                    report_json(p, a, e)?;
                }
                13 => {
                    let a = m.pick(p, Kind::Accel);
                    let e = m.expect(a, Kind::Accel);
                    // SAFETY: NULL, a handle (live or freed), or junk words.
                    unsafe { rsa_free(a as *mut rsa_accel) };
                    check_void("rsa_free", e, Kind::Accel, true)?;
                    if e == Expect::Live {
                        m.gone(a);
                    }
                }
                14 => {
                    let a = m.pick(p, Kind::Accel);
                    let e = m.expect(a, Kind::Accel);
                    let begin = p.byte().is_multiple_of(2);
                    // SAFETY: as above.
                    unsafe {
                        if begin {
                            rsa_tp_begin(a as *mut rsa_accel)
                        } else {
                            rsa_tp_end(a as *mut rsa_accel)
                        }
                    };
                    let f = if begin { "rsa_tp_begin" } else { "rsa_tp_end" };
                    check_void(f, e, Kind::Accel, false)?;
                }
                15 => {
                    let name = c"mine";
                    let named = p.byte().is_multiple_of(2);
                    // SAFETY: a string or NULL.
                    let probe =
                        unsafe { rsa_probe_new(if named { name.as_ptr() } else { null() }) };
                    no_internal("rsa_probe_new")?;
                    m.made(probe as usize, Kind::Probe, 0)?;
                }
                18 => {
                    // one query through a probe: begin, a step, a test, the answer
                    let q = m.pick(p, Kind::Probe);
                    let e = m.expect(q, Kind::Probe);
                    let ray = p.ray();
                    let id = p.byte() as u32;
                    let probe = q as *mut rsa_probe;
                    // SAFETY: NULL, a handle (live or freed), or junk words;
                    // a readable ray.
                    unsafe { rsa_probe_begin(probe, &ray) };
                    no_internal("rsa_probe_begin")?;
                    // SAFETY: as above.
                    unsafe { rsa_probe_step(probe, (id % 4) as std::os::raw::c_int) };
                    no_internal("rsa_probe_step")?;
                    // SAFETY: as above.
                    unsafe { rsa_probe_test(probe, id.is_multiple_of(2)) };
                    no_internal("rsa_probe_test")?;
                    sentinel();
                    // SAFETY: as above.
                    unsafe { rsa_probe_answer(probe, if id > 200 { NO_HIT } else { id }) };
                    if e != Expect::Live {
                        check_void("rsa_probe_answer", e, Kind::Probe, false)?;
                    }
                    no_internal("rsa_probe_answer")?;
                }
                19 => {
                    let q = m.pick(p, Kind::Probe);
                    let e = m.expect(q, Kind::Probe);
                    let full = std::mem::size_of::<rsa_output>();
                    let mut buf = vec![0u64; full / 8 + 1];
                    let out = buf.as_mut_ptr().cast::<rsa_output>();
                    // SAFETY: the buffer holds an rsa_output.
                    unsafe { out.cast::<u32>().write(full as u32) };
                    // SAFETY: NULL, a handle (live or freed), or junk words;
                    // a writable rsa_output.
                    let st = unsafe { rsa_probe_report(q as *mut rsa_probe, out) };
                    check_status(
                        "rsa_probe_report",
                        st,
                        e,
                        Kind::Probe,
                        &[RSA_OK, RSA_ERR_INVALID_ARGUMENT],
                    )?;
                }
                _ => {
                    let q = m.pick(p, Kind::Probe);
                    let e = m.expect(q, Kind::Probe);
                    // SAFETY: NULL, a handle (live or freed), or junk words.
                    unsafe { rsa_probe_free(q as *mut rsa_probe) };
                    check_void("rsa_probe_free", e, Kind::Probe, true)?;
                    if e == Expect::Live {
                        m.gone(q);
                    }
                }
            }
        }
        Ok(())
    }

    /// One of the `rsa_scene_add_*` calls (or `rsa_scene_load_nff`), with
    /// arrays that may be NULL, short counts and out-of-range indices.
    /// Returns the function, its status, and how many ids it adds on
    /// success when that is known beforehand.
    fn add(
        p: &mut Program,
        s: usize,
        op: u8,
    ) -> Result<(&'static str, rsa_status, Option<usize>), String> {
        let scene = s as *mut rsa_scene;
        let mut first: u32 = 0xdead;
        let first_ptr: *mut u32 = if p.byte().is_multiple_of(8) {
            null_mut()
        } else {
            &mut first
        };
        let null_data = p.byte().is_multiple_of(16);
        let r = match op {
            3 => {
                let nv = p.byte() as usize % 6;
                let nt = p.byte() as usize % 4;
                let xyz = p.floats(3 * nv);
                let idx: Vec<u32> = (0..3 * nt)
                    .map(|_| (p.byte() as usize % (nv + 1)) as u32)
                    .collect();
                let xyz_ptr = if null_data { null() } else { xyz.as_ptr() };
                // SAFETY: arrays of the lengths given, or NULL.
                let st = unsafe {
                    rsa_scene_add_triangles(scene, xyz_ptr, nv, idx.as_ptr(), nt, first_ptr)
                };
                ("rsa_scene_add_triangles", st, Some(nt))
            }
            4 => {
                let n = p.byte() as usize % 4;
                let v = p.floats(4 * n);
                let ptr = if null_data { null() } else { v.as_ptr() };
                // SAFETY: as above.
                let st = unsafe { rsa_scene_add_spheres(scene, ptr, n, first_ptr) };
                ("rsa_scene_add_spheres", st, Some(n))
            }
            5 => {
                let nv = p.byte() as usize % 7;
                let v = p.floats(3 * nv);
                let ptr = if null_data { null() } else { v.as_ptr() };
                // SAFETY: as above.
                let st = unsafe { rsa_scene_add_polygon(scene, ptr, nv, first_ptr) };
                ("rsa_scene_add_polygon", st, Some(1))
            }
            6 => {
                let n = p.byte() as usize % 3;
                let v = p.floats(8 * n);
                let ptr = if null_data { null() } else { v.as_ptr() };
                // SAFETY: as above.
                let st = unsafe { rsa_scene_add_cones(scene, ptr, n, first_ptr) };
                ("rsa_scene_add_cones", st, Some(n))
            }
            _ => {
                let corpus = corpus_dir("nff");
                let choices = [
                    Some(corpus.join("all-entities.nff")),
                    Some(corpus.join("tiny.nff")),
                    Some(corpus.join("missing.nff")),
                    Some(PathBuf::from("tetra1")),
                    None,
                ];
                let path = &choices[p.byte() as usize % choices.len()];
                let c = path
                    .as_ref()
                    .map(|p| CString::new(p.to_str().unwrap()).unwrap());
                // SAFETY: a NUL-terminated path or NULL.
                let st =
                    unsafe { rsa_scene_load_nff(scene, c.as_ref().map_or(null(), |c| c.as_ptr())) };
                ("rsa_scene_load_nff", st, None)
            }
        };
        Ok(r)
    }

    /// `rsa_report` with a NULL out, or one of a size the caller sets:
    /// nothing past `size` is written, and the counts add up to the queries.
    fn report(p: &mut Program, m: &Model, a: usize, e: Expect) -> Result<(), String> {
        use rsa_status::*;
        let full = std::mem::size_of::<rsa_output>();
        let b = p.byte();
        let size = match b % 6 {
            0 => 0,
            1 => 4,
            2 => 72,
            3 => full - 8,
            _ => full,
        } as u32;
        // room past the struct, to see nothing is written there
        let mut buf = vec![0xABAB_ABAB_ABAB_ABABu64; full / 8 + 8];
        let out = buf.as_mut_ptr().cast::<rsa_output>();
        // SAFETY: the buffer holds more than an rsa_output.
        unsafe { out.cast::<u32>().write(size) };
        let out_null = b % 6 == 5;
        let out_ptr = if out_null { null_mut() } else { out };
        // SAFETY: an accel pointer as above; out NULL or big enough.
        let st = unsafe { rsa_report(a as *mut rsa_accel, out_ptr) };
        check_status(
            "rsa_report",
            st,
            e,
            Kind::Accel,
            &[RSA_OK, RSA_ERR_INVALID_ARGUMENT],
        )?;
        if e != Expect::Live {
            return Ok(());
        }
        if (st == RSA_OK) != (size > 0 || out_null) {
            return Err(format!("report: {st:?} for size {size}"));
        }
        // SAFETY: the buffer's bytes, all initialised.
        let bytes = unsafe { std::slice::from_raw_parts(buf.as_ptr().cast::<u8>(), buf.len() * 8) };
        let written = if out_null || st != RSA_OK {
            4
        } else {
            (size as usize).max(4)
        };
        if bytes[written..].iter().any(|&x| x != 0xAB) {
            return Err(format!("report: bytes past size {size} were written"));
        }
        if st == RSA_OK && !out_null && size as usize == full {
            // SAFETY: filled by the call, all of it.
            let o = unsafe { out.read() };
            let q = m.live[&a].queries;
            if o.n_rays + o.n_invalid != q {
                return Err(format!(
                    "counts: {q} queries reported as {} + {} invalid",
                    o.n_rays, o.n_invalid
                ));
            }
            if o.n_obj != m.live[&a].size as u64 {
                return Err(format!("counts: n_obj {} of {}", o.n_obj, m.live[&a].size));
            }
        }
        Ok(())
    }

    /// `rsa_report_json` into buffers too small and large enough.
    fn report_json(p: &mut Program, a: usize, e: Expect) -> Result<(), String> {
        use rsa_status::*;
        let b = p.byte();
        let cap = [0usize, 1, 16, 1 << 16][b as usize % 4];
        let mut buf = vec![0x5Au8; cap + 16];
        let buf_ptr = if b.is_multiple_of(11) {
            null_mut()
        } else {
            buf.as_mut_ptr().cast()
        };
        let mut written: usize = 12345;
        let w_ptr: *mut usize = if b.is_multiple_of(7) {
            null_mut()
        } else {
            &mut written
        };
        // SAFETY: `cap` writable bytes or NULL, a writable size or NULL.
        let st = unsafe { rsa_report_json(a as *mut rsa_accel, buf_ptr, cap, w_ptr) };
        check_status(
            "rsa_report_json",
            st,
            e,
            Kind::Accel,
            &[RSA_OK, RSA_ERR_INVALID_ARGUMENT, RSA_ERR_NULL],
        )?;
        if e != Expect::Live {
            return Ok(());
        }
        if st == RSA_OK {
            let text = CStr::from_bytes_until_nul(&buf[..cap])
                .map_err(|_| "json: no NUL within the capacity".to_string())?
                .to_str()
                .map_err(|_| "json: not UTF-8".to_string())?;
            if !w_ptr.is_null() && written != text.len() {
                return Err(format!("json: written {written} for {} bytes", text.len()));
            }
            RunReport::from_json(text, "rsa_report_json")
                .map_err(|e| format!("json: does not read back: {}", e.message))?;
        } else if st == RSA_ERR_INVALID_ARGUMENT && !buf_ptr.is_null() {
            if buf.iter().any(|&x| x != 0x5A) {
                return Err("json: a failed call wrote into the buffer".into());
            }
            if !w_ptr.is_null() && written <= cap {
                return Err(format!("json: too small, yet {written} needed of {cap}"));
            }
        }
        Ok(())
    }
}

fn last_error() -> String {
    // SAFETY: a NUL-terminated string valid until the next failing call.
    unsafe { CStr::from_ptr(rsa::ffi::rsa_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn capi_target() -> Target {
    Target {
        name: "capi",
        mutator: Mutator {
            layout: Layout::Binary,
            keywords: &[],
            separators: b"",
            max_len: 256,
        },
        exec: capi::exec,
        memory: |_| 64 << 20,
        repair: None,
    }
}

// ---------------------------------------------------------------------------
// Meshes (OBJ, PLY)

const MESH_KEYWORDS: &[&str] = &[
    "ply\n",
    "format ascii 1.0\n",
    "format binary_little_endian 1.0\n",
    "format binary_big_endian 1.0\n",
    "element vertex ",
    "element face ",
    "property float x\n",
    "property double y\n",
    "property list uchar int vertex_indices\n",
    "property list uint uint vertex_index\n",
    "end_header\n",
    "v ",
    "f ",
    "vt ",
    "vn ",
    "//",
    "/",
    "-1",
    "#",
];

/// A mesh file's bytes through the reader (the format by its content, else
/// the name): an error is a parse error naming the file (and the line,
/// within the text, where it names one); a mesh has every index in range,
/// reads back through both writers bit for bit, and goes into a scene or
/// is refused for its coordinates.
fn exec_mesh(input: &[u8]) -> Outcome {
    use rsa::mesh::{file, obj, ply};
    let lines = input.iter().filter(|&&b| b == b'\n').count() + 1;
    let m = match file::parse(input, std::path::Path::new("fuzz.obj")) {
        Err(e) => {
            if e.status != Status::ErrParse {
                return Err(format!("status: {:?} for {}", e.status, e.message));
            }
            let Some(rest) = e.message.strip_prefix("fuzz.obj") else {
                return Err(format!(
                    "name: the message does not name the file: {}",
                    e.message
                ));
            };
            // "fuzz.obj:12: ..." names a line; "fuzz.obj: ..." does not.
            let number = rest.strip_prefix(':').and_then(|r| r.split(':').next());
            if let Some(line) = number.and_then(|n| n.parse::<usize>().ok()) {
                if line == 0 || line > lines {
                    return Err(format!(
                        "line: the error names line {line} of a text of {lines} lines: {}",
                        e.message
                    ));
                }
            }
            return Ok(class_of(&e.message));
        }
        Ok(m) => m,
    };
    if let Some(t) = m
        .triangles
        .iter()
        .find(|t| t.iter().any(|&i| i as usize >= m.vertices.len()))
    {
        return Err(format!(
            "range: triangle {t:?} of {} vertices",
            m.vertices.len()
        ));
    }
    // Bit for bit, but for NaN, whose sign and payload text does not keep.
    let bits = |m: &rsa::mesh::Mesh| {
        let key = |x: f32| if x.is_nan() { u32::MAX } else { x.to_bits() };
        let v: Vec<[u32; 3]> = m.vertices.iter().map(|v| v.map(key)).collect();
        (v, m.triangles.clone())
    };
    let mut out = Vec::new();
    ply::write(&m, &mut out).unwrap();
    let back = ply::parse(&out, "back.ply").map_err(|e| format!("ply: {}", e.message))?;
    if bits(&back) != bits(&m) {
        return Err("ply: the mesh does not read back the same".into());
    }
    out.clear();
    obj::write(&m, &mut out).unwrap();
    let back = obj::parse(&out, "back.obj").map_err(|e| format!("obj: {}", e.message))?;
    if bits(&back) != bits(&m) {
        return Err("obj: the mesh does not read back the same".into());
    }
    let mut scene = Scene::new();
    match m.add_to(&mut scene, "fuzz.obj") {
        Ok(_) => Ok(format!("ok t{}", m.triangles.len().min(2))),
        Err(e) if e.status == Status::ErrInvalidArgument && e.message.starts_with("fuzz.obj: ") => {
            Ok(class_of(&e.message))
        }
        Err(e) => Err(format!("scene: {:?} {}", e.status, e.message)),
    }
}

fn mesh_target() -> Target {
    Target {
        name: "mesh",
        mutator: Mutator {
            layout: Layout::Text,
            keywords: MESH_KEYWORDS,
            separators: b"",
            max_len: 1 << 14,
        },
        exec: exec_mesh,
        // the mesh, its two written copies and their readings: a few tens
        // of bytes per byte of input at most
        memory: |n| 96 * n + (8 << 20),
        repair: None,
    }
}

// ---------------------------------------------------------------------------
// The suite: a fixed number of executions per target, a fixed seed

fn targets() -> Vec<Target> {
    vec![
        nff_target(),
        trace_target(),
        accel_target(),
        json_target(),
        capi_target(),
        mesh_target(),
    ]
}

fn target(name: &str) -> Target {
    targets()
        .into_iter()
        .find(|t| t.name == name)
        .unwrap_or_else(|| panic!("no fuzz target {name}"))
}

fn suite(name: &str, execs: u64) {
    let t = target(name);
    let s = fuzz(
        &t,
        0x5eed_0000 + name.len() as u64,
        Budget {
            execs,
            seconds: f64::INFINITY,
            progress: false,
        },
    );
    eprintln!(
        "fuzz {name}: {} executions in {:.1} s ({:.0}/s), {} outcome classes, corpus {}",
        s.execs,
        s.seconds,
        s.rate(),
        s.classes,
        s.corpus
    );
}

#[test]
fn fuzz_nff() {
    suite("nff", 150_000);
}

#[test]
fn fuzz_trace() {
    suite("trace", 300_000);
}

#[test]
fn fuzz_accel() {
    suite("accel", 80_000);
}

#[test]
fn fuzz_json() {
    suite("json", 250_000);
}

#[test]
fn fuzz_capi() {
    suite("capi", 120_000);
}

#[test]
fn fuzz_mesh() {
    suite("mesh", 400_000);
}

/// The harness finds what it is meant to: a panic planted behind a
/// three-byte key is caught, minimised to the key, and reported.
#[test]
fn the_harness_catches_and_minimises_a_panic() {
    fn planted(input: &[u8]) -> Outcome {
        if input.windows(3).any(|w| w == b"XYZ") {
            panic!("planted");
        }
        Ok(String::new())
    }
    let t = Target {
        name: "selftest",
        mutator: Mutator {
            layout: Layout::Text,
            keywords: &["XYZ"],
            separators: b"",
            max_len: 256,
        },
        exec: planted,
        memory: |_| 1 << 20,
        repair: None,
    };
    let corpus = vec![b"abc def".to_vec(), b"one two three".to_vec()];
    let caught = catch_unwind(AssertUnwindSafe(|| {
        fuzz_from(
            &t,
            corpus,
            7,
            Budget {
                execs: 100_000,
                seconds: 60.0,
                progress: false,
            },
        )
    }));
    let e = caught.expect_err("the planted panic is found");
    let msg = e.downcast_ref::<String>().cloned().unwrap_or_default();
    assert!(msg.contains("panic (") && msg.contains("planted"), "{msg}");
    assert!(msg.contains("on the input b\"XYZ\""), "{msg}");
}

/// Long runs: `RSA_FUZZ_TARGETS` (comma-separated, default all),
/// `RSA_FUZZ_EXECS` per target (default 10^7), `RSA_FUZZ_SECONDS` per
/// target (default unbounded), `RSA_FUZZ_SEED`.
#[test]
#[ignore]
fn long_run() {
    let env = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    let names = env("RSA_FUZZ_TARGETS").unwrap_or_else(|| "nff,trace,accel,json,capi,mesh".into());
    let execs = env("RSA_FUZZ_EXECS").map_or(10_000_000, |v| v.parse().expect("RSA_FUZZ_EXECS"));
    let seconds =
        env("RSA_FUZZ_SECONDS").map_or(f64::INFINITY, |v| v.parse().expect("RSA_FUZZ_SECONDS"));
    let seed = env("RSA_FUZZ_SEED").map_or(1, |v| v.parse().expect("RSA_FUZZ_SEED"));
    for name in names.split(',').map(str::trim) {
        let t = target(name);
        let cpu = cpu_time::ProcessTime::now();
        let s = fuzz(
            &t,
            seed,
            Budget {
                execs,
                seconds,
                progress: true,
            },
        );
        let cpu = cpu.elapsed().as_secs_f64();
        println!(
            "fuzz {name}: {} executions in {:.1} s ({:.0}/s; {cpu:.1} s of CPU, {:.0}/s of CPU), {} outcome classes, corpus {}, seed {seed}, no failure",
            s.execs,
            s.seconds,
            s.rate(),
            s.execs as f64 / cpu.max(1e-9),
            s.classes,
            s.corpus
        );
    }
}

// ---------------------------------------------------------------------------
// The seed corpora

/// Writes the seed corpora (run once; the files are checked in):
/// `cargo test --test fuzz -- --ignored write_seed_corpus`.
#[test]
#[ignore]
fn write_seed_corpus() {
    let put = |target: &str, name: &str, bytes: &[u8]| {
        let d = corpus_dir(target);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(name), bytes).unwrap();
    };
    // NFF: every entity, both layouts of `c`, and a generated scene.
    put(
        "nff",
        "all-entities.nff",
        b"# every entity\nb 0.1 0.2 0.3\nv\nfrom 1 2 3\nat 0 0 0\nup 0 0 1\nangle 45\n\
          hither 0.01\nresolution 512 256\nl 1 2 3\nl 4 5 6 0.5 0.5 0.5\n\
          s 0 0 0 1\nf 1 0 0 0.5 0.5 3 0 1\nc 0 0 0 1 0 0 1 0.5\nc\n1 1 1 1\n2 2 2 0.5\n\
          p 3\n0 0 0\n1 0 0\n0 1 0\npp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n\
          f 1 0 0 0.5 0.5 3 0 1\ns 1 1 1 0.1\n",
    );
    put("nff", "tiny.nff", b"s 0 0 0 1\np 3\n0 0 0\n1 0 0\n0 1 0\n");
    put(
        "nff",
        "view-only.nff",
        b"v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 30\nhither 1\nresolution 8 8\n",
    );
    let tetra = rsa::spd::generate::generate("tetra", 1).unwrap();
    put("nff", "tetra1.nff", nff::write(&tetra).as_bytes());
    let gears = rsa::spd::generate::generate("gears", 1).unwrap();
    let text = nff::write(&gears);
    // the start of a gears scene: many-vertex polygons and patches
    let cut = text.char_indices().nth(6000).map_or(text.len(), |(i, _)| i);
    let cut = text[..cut].rfind('\n').unwrap_or(cut);
    put("nff", "gears-part.nff", &text.as_bytes()[..cut]);

    // Traces: recorded on the tiny scene, and written directly with
    // several blocks, extra bytes, or none at all.
    let dir = sandbox().join("seed");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = tiny_scene();
    for (name, accel) in [("record-naive.rsat", "naive"), ("record-bvh.rsat", "bvh")] {
        let path = dir.join(name);
        let spec = format!("{accel};mode=record;trace={}", path.display());
        let a = Accel::build_with_env(&scene, Some(&spec), &|_| None).unwrap();
        for r in tiny_rays() {
            a.closest(&r).unwrap();
            a.occluded(&r).unwrap();
        }
        drop(a);
        put("trace", name, &std::fs::read(&path).unwrap());
    }
    let header = |extra: u32| Header {
        version: rsa::ideal::trace::FORMAT_VERSION,
        scene_hash: scene.hash(),
        n_obj: scene.len() as u64,
        queries: 0,
        accel: "grid:resolution=1".into(),
        extra,
        threads: 1,
    };
    let entries: Vec<Entry> = (0..7)
        .map(|i| Entry {
            fp: (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            id: if i % 3 == 0 { NO_HIT } else { i % 4 },
            t: if i == 5 { f32::NAN } else { i as f32 * 0.5 },
        })
        .collect();
    let write = |name: &str, extra: u32, blocks: &[&[Entry]]| {
        let path = dir.join(name);
        let mut w = TraceWriter::create(&path, header(extra)).unwrap();
        for b in blocks {
            let x: Vec<u8> = (0..b.len() * extra as usize).map(|i| i as u8).collect();
            w.write_block_extra(b, &x).unwrap();
        }
        w.finish().unwrap();
        put("trace", name, &std::fs::read(&path).unwrap());
    };
    write("empty.rsat", 0, &[]);
    write(
        "three-blocks.rsat",
        0,
        &[&entries[..2], &entries[2..5], &entries[5..]],
    );
    write("extra.rsat", 3, &[&entries[..4], &entries[4..]]);

    // Accel strings, with environments after the first line.
    let accels: &[&str] = &[
        "grid:resolution=2,mailbox=off;k=2;count=off",
        "grid:dims=2x3x4",
        "kdtree:c_ts=1,c_it=1.5,max_depth=30,empty_bonus=0.5,leaf_size=2,mailbox=off,threads=2",
        "bvh:width=4,leaf_size=4,bins=8,threads=1,simd=scalar",
        "naive;mode=record;k=3",
        "naive\nRSA_MODE=record\nRSA_TRACE=t.rsat\nRSA_REPORT=r.json",
        "\nRSA_ACCEL=grid\nRSA_K=2\nRSA_COUNT=off",
        "bvh\nRSA_MODE=verify\nRSA_TRACE=t.rsat\nRSA_REPLAY=keyed",
        "embree:geometry=user,quality=high,robust=off,threads=1",
        "kdtre",
    ];
    for (i, a) in accels.iter().enumerate() {
        put("accel", &format!("{i:02}.txt"), a.as_bytes());
    }

    // JSON reports as the library writes them, in two modes.
    for (name, accel) in [
        ("normal.json", "kdtree"),
        ("counting-off.json", "grid;count=off;k=2"),
    ] {
        let a = Accel::build_with_env(&scene, Some(accel), &|_| None).unwrap();
        for r in tiny_rays() {
            a.closest(&r).unwrap();
        }
        put("json", name, a.report_json().as_bytes());
    }
    put(
        "json",
        "minimal.json",
        b"{\"accel\":\"x\",\"t_r\":null,\"valid\":false,\"error\":\"diverged\"}",
    );

    // C API programs: each byte an operation or an argument.
    let programs: &[&[u8]] = &[
        // scene, spheres, build, shoot, report, free twice
        &[
            0, 4, 1, 1, 1, 2, 1, 1, 1, 1, 1, 7, 1, 0, 0, 1, 8, 1, 0, 0, 0, 0, 0, 0, 0, 1, 1, 11, 1,
            0, 4, 13, 1, 0, 13, 5, 0,
        ],
        // triangles with out-of-range indices, polygon, load_nff, build kdtree, json
        &[
            0, 3, 1, 0, 1, 1, 5, 3, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 5,
            5, 6, 1, 0, 1, 1, 4, 16, 1, 0, 1, 1, 7, 1, 0, 5, 1, 12, 1, 0, 3, 12, 1, 0, 2,
        ],
        // free a scene, then use it; wrong-type handles
        &[
            0, 1, 1, 0, 2, 5, 0, 3, 5, 0, 0, 15, 0, 2, 7, 0, 7, 7, 0, 0, 17, 1, 0, 17, 5, 0,
        ],
        // NULLs everywhere
        &[
            1, 0, 2, 0, 3, 0, 7, 0, 8, 0, 10, 0, 11, 0, 12, 0, 13, 0, 14, 0, 17, 0,
        ],
    ];
    for (i, p) in programs.iter().enumerate() {
        put("capi", &format!("{i:02}.bin"), p);
    }
}
