//! Eight threads of a million rays each on one accel, in every mode:
//! counting, record, keyed replay and verify. Every counter of the
//! eight-thread run must equal, exactly, what one thread counts over the
//! same rays, and the trace recorded by eight threads must hold every
//! query, complete.

use rsa::geometry::{Ray, Vec3};
use rsa::ideal::trace::Trace;
use rsa::report::Output;
use rsa::run::Accel;
use rsa::scene::Scene;

const THREADS: usize = 8;
const RAYS_PER_THREAD: usize = 1_000_000;

fn scene() -> Scene {
    let nff = rsa::spd::load::load("balls2").expect("a built-in SPD scene");
    rsa::spd::load::to_scene(&nff).unwrap()
}

/// Thread `part`'s rays: from around the scene's box towards points in
/// it, the same for a seed wherever they are made; every third an
/// any-hit query.
fn rays(scene: &Scene, part: usize) -> impl Iterator<Item = (Ray, bool)> + '_ {
    let b = scene.bounds();
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15 ^ (part as u64 + 1).wrapping_mul(0xD1B5_4A32_D192_ED03);
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..RAYS_PER_THREAD).map(move |i| {
        let e = b.extent() * 1.5;
        let o = b.center() + (Vec3::new(rnd(), rnd(), rnd()) - 0.5) * e;
        let t = b.lo + Vec3::new(rnd(), rnd(), rnd()) * b.extent();
        (Ray::new(o, t - o, 1e-4, f32::INFINITY), i % 3 == 0)
    })
}

fn shoot(accel: &Accel, scene: &Scene, part: usize) {
    for (r, any) in rays(scene, part) {
        if any {
            accel.occluded(&r).unwrap();
        } else {
            accel.closest(&r).unwrap();
        }
    }
}

/// Every thread's rays from one thread, then from eight at once.
fn one_and_eight(scene: &Scene, spec: &dyn Fn(&str) -> String) -> (Accel, Accel) {
    let one = Accel::build(scene, Some(&spec("one"))).unwrap();
    for part in 0..THREADS {
        shoot(&one, scene, part);
    }
    let eight = Accel::build(scene, Some(&spec("eight"))).unwrap();
    std::thread::scope(|s| {
        for part in 0..THREADS {
            let eight = &eight;
            s.spawn(move || shoot(eight, scene, part));
        }
    });
    (one, eight)
}

/// The counters of a run: Sigma, Delta and the query totals, floats as
/// bits (each is a ratio of the same integer totals).
fn counters(o: &Output) -> Vec<(String, u64)> {
    let f = |k: &str, x: f64| (k.to_string(), x.to_bits());
    let u = |k: &str, x: u64| (k.to_string(), x);
    vec![
        u("n_rays", o.n_rays),
        u("n_hits", o.n_hits),
        u("n_it_succ", o.n_it_succ),
        u("n_it_fail", o.n_it_fail),
        u("n_invalid", o.n_invalid),
        u("closest.queries", o.queries.closest.queries),
        u("closest.hits", o.queries.closest.hits),
        u("any.queries", o.queries.any.queries),
        u("any.hits", o.queries.any.hits),
        f("r_itm", o.r_itm),
        f("n_ts", o.n_ts),
        f("n_ets", o.n_ets),
        f("n_eets", o.n_eets),
    ]
}

#[test]
fn eight_threads_count_exactly_what_one_does_in_every_mode() {
    let scene = scene();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("stress");
    std::fs::create_dir_all(&dir).unwrap();
    let trace = |who: &str| dir.join(format!("{who}.rsat")).display().to_string();
    let total = (THREADS * RAYS_PER_THREAD) as u64;

    let (one, eight) = one_and_eight(&scene, &|_| "bvh".to_string());
    assert_eq!(
        counters(&one.output()),
        counters(&eight.output()),
        "counting"
    );
    assert_eq!(eight.output().n_rays, total);
    assert!(eight.output().n_hits > total / 10, "the rays hit something");

    let (one, eight) = one_and_eight(&scene, &|who| {
        format!("bvh;mode=record;trace={}", trace(who))
    });
    assert_eq!(counters(&one.output()), counters(&eight.output()), "record");
    for (who, a) in [("one", &one), ("eight", &eight)] {
        assert_eq!(a.close_trace().unwrap(), total, "{who}: queries recorded");
        // Read back whole: an incomplete trace is refused.
        let t = Trace::read(std::path::Path::new(&trace(who))).unwrap();
        assert_eq!(t.header.queries, total, "{who}");
        assert_eq!(t.fps.len() as u64, total, "{who}");
    }
    drop((one, eight));

    let (one, eight) = one_and_eight(&scene, &|_| {
        format!("bvh;mode=replay;replay=keyed;trace={}", trace("eight"))
    });
    for (who, a) in [("one", &one), ("eight", &eight)] {
        assert!(a.valid(), "{who}: {}", a.report_json());
        assert_eq!(a.output().n_rays, total, "{who}");
    }
    assert_eq!(
        counters(&one.output()),
        counters(&eight.output()),
        "keyed replay"
    );

    let (one, eight) = one_and_eight(&scene, &|_| {
        format!("bvh;mode=verify;trace={}", trace("eight"))
    });
    for (who, a) in [("one", &one), ("eight", &eight)] {
        assert!(a.valid(), "{who}: {}", a.report_json());
        assert_eq!(a.verify_counts(), Some((0, 0)), "{who}: differences, ties");
        assert_eq!(a.mode_facts()["compared"], total, "{who}");
    }
    assert_eq!(counters(&one.output()), counters(&eight.output()), "verify");
    for who in ["one", "eight"] {
        let _ = std::fs::remove_file(trace(who));
    }
}
