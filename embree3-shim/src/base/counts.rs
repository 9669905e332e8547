//! Each thread's counts of its queries, and its countdown words: in both
//! modes, since swap mode's clock draws its timed calls by the
//! passthrough's countdown ([`super::countdown`]).
//!
//! The queries are counted per thread (one shared atomic would cost
//! ~11 % of Embree's throughput), each thread finding its counts in one
//! load from static TLS ([`counts`]), the allocation of a thread's counts
//! on a cold path the first time. On x86-64 Linux the counts' pointer and
//! the countdown words are in static TLS defined here in assembly, where
//! the counting passthrough's assembly (`crate::passthrough::counted1`)
//! reaches them.
//!
//! Why static TLS (the initial-exec model): a Rust `thread_local!` in a
//! shared library is reached through a `__tls_get_addr` call on every
//! access (the general-dynamic model; Rust's initial-exec model needs a
//! nightly compiler). The 32 bytes here are in the static TLS block
//! instead: one load from `%fs`, at the price that a `dlopen` of this
//! library after startup takes 32 bytes of glibc's surplus static TLS
//! (hundreds of bytes are kept for that). The shim is meant to be
//! preloaded, which needs no surplus at all.

use std::any::Any;
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
use std::arch::global_asm;
use std::cell::{Cell, UnsafeCell};
use std::ptr::null_mut;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::{Arc, Mutex};

use crossbeam_utils::CachePadded;

pub use super::countdown::Countdown;
use super::countdown::{ANY, CLOSEST, WORDS};

// The calling thread's `Counts` (null until its first counted query), and
// its words of `super::countdown`: two countdowns, closest-hit and
// any-hit (zero until then: none is counted by the assembly), and the
// flag of a query in progress: 32 bytes of static TLS, global to
// this library's objects and hidden from the program and other
// libraries.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
global_asm!(
    ".pushsection .tbss,\"awT\",@nobits",
    ".p2align 3",
    ".globl rsa_embree3_thread_counts",
    ".hidden rsa_embree3_thread_counts",
    ".type rsa_embree3_thread_counts,@object",
    ".size rsa_embree3_thread_counts,8",
    "rsa_embree3_thread_counts:",
    ".zero 8",
    ".globl rsa_embree3_thread_words",
    ".hidden rsa_embree3_thread_words",
    ".type rsa_embree3_thread_words,@object",
    ".size rsa_embree3_thread_words,24",
    "rsa_embree3_thread_words:",
    ".zero 24",
    ".popsection",
);

/// The calling thread's counts, null before [`set_thread_counts`].
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
#[inline(always)]
pub fn thread_counts() -> *const Counts {
    let p: *const Counts;
    // SAFETY: reads the 8-byte static TLS slot defined above, at its
    // offset from the thread pointer (`%fs` on x86-64 Linux) that the
    // dynamic linker wrote into the GOT; no other memory is touched.
    unsafe {
        std::arch::asm!(
            "mov {p}, qword ptr [rip + rsa_embree3_thread_counts@GOTTPOFF]",
            "mov {p}, qword ptr fs:[{p}]",
            p = out(reg) p,
            options(nostack, readonly, preserves_flags),
        );
    }
    p
}

/// Makes `c` the calling thread's counts.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
pub fn set_thread_counts(c: &'static Counts) {
    // SAFETY: writes this thread's own 8-byte TLS slot (as in
    // `thread_counts`); nothing else.
    unsafe {
        std::arch::asm!(
            "mov {t}, qword ptr [rip + rsa_embree3_thread_counts@GOTTPOFF]",
            "mov qword ptr fs:[{t}], {p}",
            t = out(reg) _,
            p = in(reg) c as *const Counts,
            options(nostack, preserves_flags),
        );
    }
}

/// Where the calling thread's two countdown words are: an address valid
/// as long as the thread lives.
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
pub fn thread_words() -> *const [Cell<u64>; WORDS] {
    let p: *const [Cell<u64>; WORDS];
    // SAFETY: computes the address of this thread's 24-byte TLS block
    // above, the thread pointer (`%fs:0`, which the x86-64 TLS ABI keeps
    // pointing to itself) plus the block's offset from the GOT; reads no
    // other memory.
    unsafe {
        std::arch::asm!(
            "mov {p}, qword ptr fs:[0]",
            "add {p}, qword ptr [rip + rsa_embree3_thread_words@GOTTPOFF]",
            p = out(reg) p,
            options(nostack, readonly),
        );
    }
    p
}

/// A thread's table of the scene it queried last (passthrough's record,
/// replay and verify: the passthrough's scene table, which this holds
/// without naming it), so that a query finds its scene's table without a
/// lock: `scene` and the `generation` of the tables it was found in, and
/// the table. Only its thread reads or writes it; `busy` says that a
/// reference into `table` is out, which the cache's user then keeps.
pub struct TableCache {
    pub scene: Cell<usize>,
    pub generation: Cell<u64>,
    pub table: UnsafeCell<Option<Arc<dyn Any + Send + Sync>>>,
    pub busy: Cell<bool>,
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

/// One thread's counts. Only the owning thread writes them (and its
/// exit, [`Counts::word`]).
pub struct Counts {
    /// Where the thread's words of [`super::countdown`] are ([`Counts::word`]):
    /// null for `home_words`.
    words: AtomicPtr<[Cell<u64>; WORDS]>,
    home_words: [Cell<u64>; WORDS],
    /// By query kind, the rest of the countdown to the next timed call,
    /// with the calls and hits of the assembly of `crate::passthrough::counted1` (added to those
    /// below in [`totals`]).
    pub closest_clock: Countdown,
    pub any_clock: Countdown,
    /// The thread's xorshift state, drawing the calls to time.
    pub draw: Cell<u32>,
    pub closest: Cell<u64>,
    pub closest_hits: Cell<u64>,
    pub any: Cell<u64>,
    pub any_hits: Cell<u64>,
    /// Query calls forwarded to Embree (none in replay).
    pub forwarded: Cell<u64>,
    /// Intersection tests of the ideal RSA (replay), counted when the run
    /// counts, by query kind.
    pub closest_succ: Cell<u64>,
    pub closest_fail: Cell<u64>,
    pub any_succ: Cell<u64>,
    pub any_fail: Cell<u64>,
    /// The query calls that were timed, and the queries they answered.
    pub timed_calls: Cell<u64>,
    pub sampled: Cell<u64>,
    /// The timed calls' counter ticks (the clock's reads included: they
    /// come off the sum, `clock::net_ns`), each times the calls it stands
    /// for, and the sum of the latter ([`Countdown::restart`]).
    pub inside_weighted: Cell<u64>,
    pub stood: Cell<u64>,
    /// The Rust path's query calls nested in another query of the
    /// thread's, never timed ([`super::countdown`]).
    pub nested: Cell<u64>,
    /// The timed calls taken to have been interrupted, and the calls they
    /// would have stood for ([`super::countdown::INTERRUPTED_NS`]).
    pub interrupted: Cell<u64>,
    pub stood_interrupted: Cell<u64>,
    /// The table of the scene this thread queried last (passthrough's
    /// record, replay and verify).
    pub last_table: TableCache,
}

impl Default for Counts {
    fn default() -> Self {
        Counts {
            words: AtomicPtr::new(null_mut()),
            home_words: [Cell::new(0), Cell::new(0), Cell::new(0)],
            closest_clock: Countdown::default(),
            any_clock: Countdown::default(),
            draw: Cell::new(0),
            closest: Cell::new(0),
            closest_hits: Cell::new(0),
            any: Cell::new(0),
            any_hits: Cell::new(0),
            forwarded: Cell::new(0),
            closest_succ: Cell::new(0),
            closest_fail: Cell::new(0),
            any_succ: Cell::new(0),
            any_fail: Cell::new(0),
            timed_calls: Cell::new(0),
            sampled: Cell::new(0),
            inside_weighted: Cell::new(0),
            stood: Cell::new(0),
            nested: Cell::new(0),
            interrupted: Cell::new(0),
            stood_interrupted: Cell::new(0),
            last_table: Default::default(),
        }
    }
}

impl Counts {
    /// The word `k` of [`super::countdown`] (`CLOSEST`, `ANY` or `BUSY`):
    /// in the thread's static TLS while the thread lives, where
    /// the assembly of `crate::passthrough::counted1` counts in it (x86-64 Linux); here before and
    /// after, and on other systems.
    #[inline(always)]
    pub fn word(&self, k: usize) -> &Cell<u64> {
        let p = self.words.load(Ordering::Acquire);
        if p.is_null() {
            &self.home_words[k]
        } else {
            // SAFETY: non-null only while the thread that set it lives
            // (`WordsHome` moves the words here at its exit, under the
            // lock of `ALL`, which the report at exit holds as well).
            unsafe { &(*p)[k] }
        }
    }
}

// SAFETY: each thread's `Counts` is written only by that thread (through
// `counts`) and, at its exit, by `WordsHome` under the lock of `ALL`;
// other threads read them only at exit, under that lock, when the
// counting threads have finished their queries.
unsafe impl Sync for Counts {}

/// Every thread's counts, for the report at exit. Each is leaked (a few
/// cache lines per thread the program ever made), so that it outlives its
/// thread, and padded to cache lines of its own.
static ALL: Mutex<Vec<&'static CachePadded<Counts>>> = Mutex::new(Vec::new());

#[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
thread_local! {
    /// This thread's counts where they cannot be in static TLS
    /// (the assembly of `crate::passthrough::counted1`): null until its first query, `const` and
    /// without a destructor (readable while the thread's other
    /// thread-locals are destroyed).
    static MINE: Cell<*const Counts> = const { Cell::new(std::ptr::null()) };
}

/// The calling thread's counts.
#[inline(always)]
pub fn counts() -> &'static Counts {
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    let p = thread_counts();
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
    let p = MINE.with(|m| m.get());
    if p.is_null() {
        return first_counts();
    }
    // SAFETY: a non-null pointer of the thread's is its leaked `Counts`.
    unsafe { &*p }
}

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
thread_local! {
    /// At the thread's exit, moves its countdown words from its static
    /// TLS, which is about to go, into its `Counts`.
    static WORDS_HOME: WordsHome = const { WordsHome };
}

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
struct WordsHome;

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
impl Drop for WordsHome {
    fn drop(&mut self) {
        let p = thread_counts();
        if p.is_null() {
            return;
        }
        // SAFETY: the thread's leaked `Counts`.
        let c = unsafe { &*p };
        let _all = ALL.lock().unwrap_or_else(|e| e.into_inner());
        let tls = c.words.load(Ordering::Acquire);
        if tls.is_null() {
            return;
        }
        // SAFETY: this thread's own words, alive until its end.
        let tls = unsafe { &*tls };
        for (home, t) in c.home_words.iter().zip(tls) {
            home.set(t.get());
            // Nothing left: any later query of the thread takes the Rust
            // path, which counts in the words at home.
            t.set(0);
        }
        c.words.store(null_mut(), Ordering::Release);
    }
}

/// A thread's counts at its first query: leaked, so that they outlive the
/// thread, and listed for [`totals`].
#[cold]
#[inline(never)]
fn first_counts() -> &'static Counts {
    let c: &'static CachePadded<Counts> = Box::leak(Box::default());
    ALL.lock().unwrap_or_else(|e| e.into_inner()).push(c);
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    {
        set_thread_counts(c);
        // The words in static TLS only if they can come home at the
        // thread's exit.
        if WORDS_HOME.try_with(|_| ()).is_ok() {
            let words = thread_words();
            c.words.store(words as *mut _, Ordering::Release);
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_os = "linux")))]
    let _ = MINE.try_with(|m| m.set(&**c as *const Counts));
    c
}

#[inline(always)]
pub fn add(c: &Cell<u64>, n: u64) {
    c.set(c.get() + n);
}

/// The sums over all threads' [`Counts`] (the countdowns' calls and hits
/// in the kinds').
#[derive(Default, Debug, Clone, Copy)]
pub struct Sums {
    pub closest: u64,
    pub closest_hits: u64,
    pub any: u64,
    pub any_hits: u64,
    pub forwarded: u64,
    pub closest_succ: u64,
    pub closest_fail: u64,
    pub any_succ: u64,
    pub any_fail: u64,
    pub sampled: u64,
    pub inside_weighted: u64,
    pub stood: u64,
    pub nested: u64,
    pub interrupted: u64,
    pub stood_interrupted: u64,
    /// Calls since each thread's last timed call of a kind, which no timed
    /// call stands for.
    pub tail: u64,
}

pub fn totals() -> Sums {
    let mut s = Sums::default();
    for t in ALL.lock().unwrap_or_else(|e| e.into_inner()).iter() {
        let (closest, closest_hits) = t.closest_clock.assembly(t.word(CLOSEST));
        let (any, any_hits) = t.any_clock.assembly(t.word(ANY));
        s.closest += t.closest.get() + closest;
        s.closest_hits += t.closest_hits.get() + closest_hits;
        s.any += t.any.get() + any;
        s.any_hits += t.any_hits.get() + any_hits;
        s.forwarded += t.forwarded.get() + closest + any;
        s.closest_succ += t.closest_succ.get();
        s.closest_fail += t.closest_fail.get();
        s.any_succ += t.any_succ.get();
        s.any_fail += t.any_fail.get();
        s.sampled += t.sampled.get();
        s.inside_weighted = s.inside_weighted.saturating_add(t.inside_weighted.get());
        s.stood += t.stood.get();
        s.nested += t.nested.get();
        s.interrupted += t.interrupted.get();
        s.stood_interrupted += t.stood_interrupted.get();
        s.tail += t.closest_clock.tail(t.word(CLOSEST)) + t.any_clock.tail(t.word(ANY));
    }
    s
}
