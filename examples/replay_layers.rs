//! Where the ideal RSA's time per query goes, layer by layer, on one SPD
//! scene: the bare tests of the recorded objects, the fingerprints alone,
//! the replayer's answer and its test, the ideal RSA's query, the
//! counters beside it, and the whole accel with its in-library clock off
//! and on. Each layer adds to the one before it; the accel with the clock
//! on is what a timed replay of `rayshoot table` pays.
//!
//!     cargo run --release --example replay_layers -- tetra6
//!
//! A benchmark, not a test: the fastest of seven passes, in turn, on the
//! SPD procedure's own queries (the bvh's record run gives the answers).

use std::hint::black_box;
use std::time::Instant;

use rsa::geometry::NO_HIT;
use rsa::ideal::{Replayer, Trace};
use rsa::profile::spd::SpdRunner;
use rsa::profile::{RunSpec, Runner};
use rsa::run::Accel;
use rsa::spd::{load, tracer};
use rsa::stats::{Ctx, NoCount, QueryKind, ThreadCounters};

const PASSES: usize = 7;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "tetra6".into());
    let dir = tempfile::tempdir()?;
    let options = tracer::Options {
        threads: 1,
        ..tracer::Options::default()
    };
    let mut runner = SpdRunner::new(&name, load::load(&name)?, options, dir.path())?;
    runner.run("bvh", &RunSpec::record())?;
    let normal = runner.build("bvh", &RunSpec::t_r(1))?;
    let list = tracer::try_ray_list(&runner.nff, &normal, runner.options.size)?;
    drop(normal);
    let path = runner.trace("bvh");
    let name_of_trace = path.to_string_lossy();
    let prims = runner.scene.primitives();
    let kinds: Vec<QueryKind> = list
        .iter()
        .map(|q| {
            if q.kind.is_any_hit() {
                QueryKind::Any
            } else {
                QueryKind::Closest
            }
        })
        .collect();
    let replayer = || -> Result<Replayer, rsa::Error> {
        Ok(Replayer::new(&name_of_trace, Trace::read(&path)?, false))
    };
    let accel = |options: &str| {
        let s = runner.accel_string("bvh", &RunSpec::t_rmin(1)) + options;
        Accel::build_with_env(&runner.scene, Some(&s), &|_| None)
    };
    let labels = [
        "bare tests",
        "fingerprints alone",
        "replayer + test",
        "ideal RSA's query",
        "+ counters",
        "accel, clock off",
        "accel, clock on",
    ];
    let mut best = [f64::INFINITY; 7];
    for _ in 0..PASSES {
        let ids = Trace::read(&path)?.ids;
        let t = Instant::now();
        for (q, &id) in list.iter().zip(&ids) {
            if id != NO_HIT {
                black_box(prims[id as usize].intersect(black_box(&q.ray)));
            }
        }
        best[0] = best[0].min(t.elapsed().as_secs_f64());

        let t = Instant::now();
        let mut acc = 0;
        for (q, &k) in list.iter().zip(&kinds) {
            acc ^= rsa::ideal::fingerprint(black_box(&q.ray), k);
        }
        black_box(acc);
        best[1] = best[1].min(t.elapsed().as_secs_f64());

        let r = replayer()?;
        let t = Instant::now();
        for (q, &k) in list.iter().zip(&kinds) {
            let id = r.next(&q.ray, k)?;
            if id != NO_HIT {
                black_box(prims[id as usize].intersect(black_box(&q.ray)));
            }
        }
        best[2] = best[2].min(t.elapsed().as_secs_f64());

        for (slot, count) in [(3, false), (4, true)] {
            let r = replayer()?;
            let counters = ThreadCounters::new();
            let t = Instant::now();
            for (q, &k) in list.iter().zip(&kinds) {
                let mut ctx = Ctx::<NoCount>::new(prims, 1);
                let hit = if k == QueryKind::Any {
                    rsa::accel::ideal::ideal_occluded(&r, &q.ray, &mut ctx)?
                } else {
                    rsa::accel::ideal::ideal_closest(&r, &q.ray, &mut ctx)?.is_some()
                };
                if count {
                    counters.add_uncounted(k, 1, hit as u64);
                }
                black_box(hit);
            }
            best[slot] = best[slot].min(t.elapsed().as_secs_f64());
        }

        for (slot, options) in [(5, ";clock=off"), (6, "")] {
            let a = accel(options)?;
            let t = Instant::now();
            for q in &list {
                if q.kind.is_any_hit() {
                    black_box(a.occluded(&q.ray)?);
                } else {
                    black_box(a.closest(&q.ray)?);
                }
            }
            best[slot] = best[slot].min(t.elapsed().as_secs_f64());
        }
    }
    println!(
        "{name}: {} queries, ns per query (the fastest of {PASSES} passes)",
        list.len()
    );
    for (label, b) in labels.iter().zip(best) {
        println!("  {label:20} {:6.1}", b / list.len() as f64 * 1e9);
    }
    Ok(())
}
