//! What two threads can get from this machine at all: a dependent pointer
//! chase through one array, from one thread and then from two at once,
//! in an array that stays in the cache and in one that does not.
//!
//! Why: "two threads give 1.8 x the throughput of one" is a property of
//! the code and of the machine. A ray shooting query is a chain of
//! dependent loads through a structure of a few megabytes (the SPD scenes)
//! or of hundreds (a million triangles); a pointer chase is the same
//! chain with nothing of this library in it, printed beside the RSAs'
//! two-thread figures so that a reader can tell the code's share from the
//! machine's.

use serde::Serialize;

use super::rays::Rng;
use super::timing::{seconds, Spread};

/// Two threads / one for a pointer chase in an array of `bytes` bytes.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Ceiling {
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

/// The ratio for one array, rounds alternating which side goes first.
pub fn measure(bytes: usize) -> Ceiling {
    let n = (bytes / 4).max(2);
    let next = cycle(n, bytes as u64);
    // Warm the array (and the page tables) once.
    chase(&next, 0, n.min(STEPS));
    let half = n as u32 / 2;
    let mut ratios = Vec::with_capacity(ROUNDS);
    for round in 0..ROUNDS {
        let one = || seconds(|| chase(&next, 0, 2 * STEPS)).0;
        let two = || {
            seconds(|| {
                std::thread::scope(|s| {
                    let other = s.spawn(|| chase(&next, half, STEPS));
                    let mine = chase(&next, 0, STEPS);
                    mine ^ other.join().expect("a chasing thread panicked")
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
    Ceiling {
        bytes,
        two_over_one: Spread::of(&ratios).expect("finite times"),
    }
}

/// [`measure`] for each of [`SIZES`].
pub fn probe() -> Vec<Ceiling> {
    SIZES.iter().map(|&b| measure(b)).collect()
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
        let c = measure(64 << 10).two_over_one;
        assert!(c.median.is_finite() && c.median > 0.0, "{c:?}");
        assert!(c.min <= c.median && c.median <= c.max && c.n == ROUNDS);
    }
}
