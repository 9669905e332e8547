//! What two threads can get from this machine at all, from one thread and
//! then from two at once: a dependent pointer chase through one array
//! that stays in the cache and through one that does not, and arithmetic
//! that touches no memory.
//!
//! Why: "two threads give 1.8 x the throughput of one" is a property of
//! the code and of the machine. A ray shooting query is a chain of
//! dependent loads through a structure of a few megabytes (the SPD scenes)
//! or of hundreds (a million triangles), and the box and triangle tests
//! between them; the chase is that chain, the arithmetic those tests, with
//! nothing of this library in either. They are printed beside the RSAs'
//! two-thread figures so that a reader can tell the code's share from the
//! machine's: on a machine whose cores are shared with other tenants, even
//! the arithmetic, which two threads cannot slow down for each other,
//! gets less than 2.

use serde::Serialize;

use super::rays::Rng;
use super::timing::{seconds, Spread};

/// Two threads / one for one probe.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Ceiling {
    /// `"pointer chase"` or `"arithmetic"`.
    pub probe: &'static str,
    /// The chase's array; 0 for the arithmetic.
    pub bytes: usize,
    /// Over the rounds: (one thread's time for 2 L steps) / (the time two
    /// threads take for L steps each).
    pub two_over_one: Spread,
}

/// The array sizes probed: within one core's L2 of the project's machine
/// (the SPD scenes' structures are 0.1-2.5 MB), and well beyond every
/// cache a core has to itself (the million-triangle mesh's are hundreds).
pub const SIZES: [usize; 2] = [2 << 20, 64 << 20];

/// Steps of one chase: some tens of milliseconds.
const STEPS: usize = 4_000_000;
const ROUNDS: usize = 5;

/// A single cycle through all of `n` slots in a random order (Sattolo's
/// shuffle), so that a chase visits every slot and never loops in a short
/// cycle that would stay in the cache.
fn cycle(n: usize, seed: u64) -> Vec<u32> {
    let mut next: Vec<u32> = (0..n as u32).collect();
    let mut rng = Rng::new(seed);
    for i in (1..n).rev() {
        let j = (rng.u64() % i as u64) as usize;
        next.swap(i, j);
    }
    next
}

/// `steps` dependent loads from `start`; the slot reached.
fn chase(next: &[u32], start: u32, steps: usize) -> u32 {
    let mut p = start;
    for _ in 0..steps {
        p = next[p as usize];
    }
    std::hint::black_box(p)
}

/// Eight independent multiply-add chains, `steps` steps of each: the
/// arithmetic of box and triangle tests with no memory traffic at all, so
/// that two threads share nothing but the machine.
fn arithmetic(seed: u32, steps: usize) -> u32 {
    let mut x = [0f32; 8];
    for (i, v) in x.iter_mut().enumerate() {
        *v = (seed as usize + i) as f32;
    }
    for _ in 0..steps {
        for v in &mut x {
            *v = *v * 0.999_999 + 1e-6;
        }
    }
    std::hint::black_box(x.iter().sum::<f32>().to_bits())
}

/// The ratio of `work`, where `work(0, 2s)` is one thread's share of the
/// round and `work(1, s)` with `work(0, s)` the two threads' shares; rounds
/// alternate which side goes first.
fn ratio(work: impl Fn(u32, usize) -> u32 + Sync) -> Spread {
    let mut ratios = Vec::with_capacity(ROUNDS);
    for round in 0..ROUNDS {
        let one = || seconds(|| work(0, 2 * STEPS)).0;
        let two = || {
            seconds(|| {
                std::thread::scope(|s| {
                    let other = s.spawn(|| work(1, STEPS));
                    let mine = work(0, STEPS);
                    mine ^ other.join().expect("a probing thread panicked")
                })
            })
            .0
        };
        let (t1, t2) = if round % 2 == 0 {
            (one(), two())
        } else {
            let t2 = two();
            (one(), t2)
        };
        ratios.push(t1 / t2);
    }
    Spread::of(&ratios).expect("finite times")
}

/// The chase's ratio for one array.
pub fn measure(bytes: usize) -> Ceiling {
    let n = (bytes / 4).max(2);
    let next = cycle(n, bytes as u64);
    // Warm the array (and the page tables) once.
    chase(&next, 0, n.min(STEPS));
    let half = n as u32 / 2;
    Ceiling {
        probe: "pointer chase",
        bytes,
        two_over_one: ratio(|thread, steps| chase(&next, thread * half, steps)),
    }
}

/// The arithmetic's ratio.
pub fn measure_arithmetic() -> Ceiling {
    Ceiling {
        probe: "arithmetic",
        bytes: 0,
        two_over_one: ratio(arithmetic),
    }
}

/// [`measure`] for each of [`SIZES`], then [`measure_arithmetic`].
pub fn probe() -> Vec<Ceiling> {
    let mut c: Vec<Ceiling> = SIZES.iter().map(|&b| measure(b)).collect();
    c.push(measure_arithmetic());
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cycle_visits_every_slot_once() {
        let next = cycle(1000, 7);
        let mut seen = vec![false; 1000];
        let mut p = 0u32;
        for _ in 0..1000 {
            assert!(!seen[p as usize], "slot {p} twice");
            seen[p as usize] = true;
            p = next[p as usize];
        }
        assert_eq!(p, 0, "one cycle of all the slots");
    }

    #[test]
    fn a_small_probe_gives_a_finite_ratio() {
        for c in [measure(64 << 10), measure_arithmetic()] {
            let r = c.two_over_one;
            assert!(r.median.is_finite() && r.median > 0.0, "{c:?}");
            assert!(r.min <= r.median && r.median <= r.max && r.n == ROUNDS);
        }
    }

    #[test]
    fn the_arithmetic_depends_on_its_seed_and_length() {
        assert_ne!(arithmetic(0, 800), arithmetic(1, 800));
        assert_ne!(arithmetic(0, 800), arithmetic(0, 1600));
        assert_eq!(arithmetic(3, 800), arithmetic(3, 800));
    }
}
