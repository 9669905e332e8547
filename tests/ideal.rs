//! The modes of a run (API.md, "The ideal-RSA shim and the modes"): record,
//! replay (in sequence and keyed), verify and K, on the SPD testing
//! procedure at small image sizes and on hand-made queries; the trace
//! file's refusals (another scene, truncation, corruption); probes.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use rsa::error::Status;
use rsa::geometry::user::UserGeometry;
use rsa::geometry::{Aabb, Hit, Ray, Vec3, NO_HIT};
use rsa::run::Accel;
use rsa::run::Probe;
use rsa::scene::Scene;
use rsa::spd::generate::TABLE1;
use rsa::spd::nff::NffScene;
use rsa::spd::{load, tracer};
use rsa::stats::{NodeKind, QueryKind};

fn dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("ideal");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn trace_file(name: &str) -> String {
    let p = dir().join(name);
    let _ = std::fs::remove_file(&p);
    p.display().to_string()
}

fn no_env(_: &str) -> Option<String> {
    None
}

fn build(scene: &Scene, accel: &str) -> rsa::error::Result<Accel> {
    Accel::build_with_env(scene, Some(accel), &no_env)
}

fn spd(name: &str) -> (NffScene, Scene) {
    let nff = load::load(name).unwrap();
    let scene = load::to_scene(&nff).unwrap();
    (nff, scene)
}

fn render(nff: &NffScene, a: &Accel, size: u32) -> rsa::error::Result<tracer::Render> {
    tracer::render(nff, a, &tracer::Options::with_size(size))
}

/// Record with `rec`, then replay: the same image and invariants, and the
/// report of the ideal RSA.
#[test]
fn replay_reproduces_the_procedure_with_the_ideal_rsa() {
    let (nff, scene) = spd("balls2");
    let t = trace_file("balls2.trace");
    let rec = build(&scene, &format!("grid;mode=record;trace={t}")).unwrap();
    let r1 = render(&nff, &rec, 24).unwrap();
    let o1 = rec.output();
    assert_eq!(rec.close_trace().unwrap(), o1.n_rays);
    drop(rec);

    let rep = build(&scene, &format!("kdtree;mode=replay;trace={t}")).unwrap();
    let r2 = render(&nff, &rep, 24).unwrap();
    let o2 = rep.output();
    assert_eq!(
        r1.image.rgb, r2.image.rgb,
        "the replay draws the same image"
    );
    assert_eq!(r1.stats.to_json(), r2.stats.to_json());
    assert_eq!((o2.n_rays, o2.n_hits), (o1.n_rays, o1.n_hits));
    assert!(o2.valid);
    assert_eq!(o2.mode, 2);
    assert_eq!((o2.n_g, o2.n_e, o2.n_ee, o2.n_er), (0, 0, 0, 0));
    assert_eq!((o2.n_ts, o2.n_ets, o2.n_eets), (0.0, 0.0, 0.0));
    assert_eq!(o2.n_it_succ, o1.n_hits, "one test per hit");
    assert_eq!(o2.n_it_fail, 0);
    assert_eq!(o2.r_itm, 1.0);
    assert!(o2.accel.starts_with("ideal(grid:"), "{}", o2.accel);
    let json: serde_json::Value = serde_json::from_str(&rep.report_json()).unwrap();
    assert_eq!(json["diverged_at"], serde_json::Value::Null);
    assert_eq!(json["replay_unused"], 0);
    assert!(json["t_inside"].as_f64().unwrap() > 0.0);
}

#[test]
fn replay_of_another_resolution_stops_at_the_first_diverging_query() {
    let (nff, scene) = spd("balls2");
    let t = trace_file("balls2-res.trace");
    let rec = build(&scene, &format!("grid;mode=record;trace={t}")).unwrap();
    render(&nff, &rec, 16).unwrap();
    drop(rec);
    // The first query that differs between the two procedures.
    let naive = build(&scene, "grid").unwrap();
    let a = tracer::ray_list(&nff, &naive, 16);
    let b = tracer::ray_list(&nff, &naive, 17);
    let first = a
        .iter()
        .zip(&b)
        .position(|(x, y)| x != y)
        .expect("the procedures differ");
    assert!(first > 0, "the first eye ray is the same at both sizes");

    let rep = build(&scene, &format!("grid;mode=replay;trace={t}")).unwrap();
    let e = render(&nff, &rep, 17).unwrap_err();
    assert!(
        e.message.contains(&format!("diverged at query {first} ")),
        "{}",
        e.message
    );
    assert!(
        e.message.contains("RSA_REPLAY=keyed") && e.message.contains("with one thread"),
        "the way out is named: {}",
        e.message
    );
    assert!(!rep.output().valid);
    let json: serde_json::Value = serde_json::from_str(&rep.report_json()).unwrap();
    assert_eq!(json["diverged_at"], first as u64);
    assert_eq!(json["valid"], false);
    // And it stays stopped, even for a query that would match.
    assert!(rep.closest(&a[0].ray).is_err());
}

#[test]
fn replay_with_more_queries_than_recorded_diverges_and_fewer_is_valid() {
    let scene = two_spheres();
    let rays = probe_rays();
    let t = trace_file("more.trace");
    let rec = build(&scene, &format!("naive;mode=record;trace={t}")).unwrap();
    for r in &rays[..4] {
        rec.closest(r).unwrap();
    }
    drop(rec);
    let rep = build(&scene, &format!("naive;mode=replay;trace={t}")).unwrap();
    for r in &rays[..4] {
        rep.closest(r).unwrap();
    }
    let e = rep.closest(&rays[4]).unwrap_err();
    assert_eq!(e.status, Status::ErrTraceMismatch);
    assert!(e.message.contains("diverged at query 4 "), "{}", e.message);
    assert!(e.message.contains("more queries than the 4 recorded"));

    let fewer = build(&scene, &format!("naive;mode=replay;trace={t}")).unwrap();
    fewer.closest(&rays[0]).unwrap();
    let json: serde_json::Value = serde_json::from_str(&fewer.report_json()).unwrap();
    assert_eq!(json["valid"], true);
    assert_eq!(json["replay_unused"], 3);
}

#[test]
fn a_trace_of_another_scene_is_refused_at_build() {
    let (nff, scene) = spd("balls1");
    let t = trace_file("balls1.trace");
    let rec = build(&scene, &format!("grid;mode=record;trace={t}")).unwrap();
    render(&nff, &rec, 4).unwrap();
    drop(rec);
    let (_, other) = spd("tetra1");
    for mode in ["replay", "verify"] {
        let e = build(&other, &format!("grid;mode={mode};trace={t}"))
            .err()
            .unwrap();
        assert_eq!(e.status, Status::ErrTraceMismatch, "{}", e.message);
        assert!(
            e.message.contains("recorded on another scene"),
            "{}",
            e.message
        );
    }
}

#[test]
fn truncated_and_corrupted_traces_are_detected_at_build() {
    let (nff, scene) = spd("balls1");
    let t = trace_file("cut.trace");
    let rec = build(&scene, &format!("grid;mode=record;trace={t}")).unwrap();
    render(&nff, &rec, 8).unwrap();
    drop(rec);
    let bytes = std::fs::read(&t).unwrap();
    let cut = trace_file("cut-short.trace");
    for len in [bytes.len() - 1, bytes.len() / 2, 30] {
        std::fs::write(&cut, &bytes[..len]).unwrap();
        let e = build(&scene, &format!("grid;mode=replay;trace={cut}"))
            .err()
            .unwrap();
        assert_eq!(e.status, Status::ErrParse, "{}", e.message);
        assert!(e.message.contains("truncated") || e.message.contains("corrupted"));
    }
    let mut flipped = bytes.clone();
    let at = bytes.len() / 2;
    flipped[at] ^= 1;
    std::fs::write(&cut, &flipped).unwrap();
    let e = build(&scene, &format!("grid;mode=replay;trace={cut}"))
        .err()
        .unwrap();
    assert!(e.message.contains("corrupted"), "{}", e.message);
    let e = build(&scene, "grid;mode=replay;trace=/nonexistent/x.trace")
        .err()
        .unwrap();
    assert_eq!(e.status, Status::ErrIo);
    let e = build(&scene, "grid;mode=replay").err().unwrap();
    assert!(e.message.contains("needs a trace file"), "{}", e.message);
}

#[test]
fn verify_against_another_rsa_finds_no_difference() {
    let (nff, scene) = spd("gears1");
    let t = trace_file("gears1.trace");
    let rec = build(&scene, &format!("grid;mode=record;trace={t}")).unwrap();
    render(&nff, &rec, 32).unwrap();
    drop(rec);
    for accel in ["naive", "kdtree", "bvh"] {
        let v = build(&scene, &format!("{accel};mode=verify;trace={t}")).unwrap();
        render(&nff, &v, 32).unwrap();
        let json: serde_json::Value = serde_json::from_str(&v.report_json()).unwrap();
        assert_eq!(json["differences"], 0, "{accel}: {json:#}");
        assert!(json["ties"].as_u64().is_some());
        assert!(json["compared"].as_u64().unwrap() > 1000);
        assert_eq!(json["mode"], 3);
    }
}

#[test]
fn verify_counts_differences_and_ties_apart() {
    use rsa::ideal::{fingerprint, Header, Trace, Verifier};
    let rays = probe_rays();
    let kinds = [
        QueryKind::Closest,
        QueryKind::Closest,
        QueryKind::Closest,
        QueryKind::Any,
    ];
    // Recorded: object 1 at 2.0, object 3 at 5.0, a miss, a blocked ray.
    let trace = Trace {
        header: Header {
            version: rsa::ideal::FORMAT_VERSION,
            scene_hash: 1,
            n_obj: 10,
            queries: 4,
            accel: "hand".into(),
            extra: 0,
            threads: 1,
        },
        fps: (0..4).map(|i| fingerprint(&rays[i], kinds[i])).collect(),
        ids: vec![1, 3, NO_HIT, 7],
        ts: vec![2.0, 5.0, f32::NAN, 1.0],
        extra: Vec::new(),
    };
    let v = Verifier::new("hand", trace);
    v.check(&rays[0], kinds[0], 2, 2.0000001); // another object, same distance
    v.check(&rays[1], kinds[1], 4, 4.0); // another object, nearer
    v.check(&rays[2], kinds[2], 5, 1.0); // a hit where none was
    v.check(&rays[3], kinds[3], 0, f32::NAN); // blocked: any object will do
    v.check(&rays[4], QueryKind::Closest, 1, 1.0); // never recorded
    assert_eq!((v.differences(), v.ties()), (2, 1));
    let f = v.facts();
    assert_eq!(f["unmatched"], 1);
    assert_eq!(f["compared"], 4);
    assert_eq!(f["first_differences"].as_array().unwrap().len(), 2);
    assert_eq!(f["first_ties"][0]["recorded"]["id"], 1);
    assert_eq!(f["first_ties"][0]["answered"]["id"], 2);
    assert!(rsa::ideal::shim::same_distance(1.0, 1.00001));
    assert!(!rsa::ideal::shim::same_distance(1.0, 1.001));
}

/// The user geometry's callback is called K times per test; the counters
/// count one test.
struct Balls {
    calls: AtomicU64,
}

impl UserGeometry for Balls {
    fn count(&self) -> u32 {
        2
    }
    fn bounds(&self, i: u32) -> Aabb {
        let c = Vec3::splat(0.5 + i as f32);
        Aabb {
            lo: c - 0.25,
            hi: c + 0.25,
        }
    }
    fn intersect(&self, i: u32, ray: &Ray) -> Option<Hit> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let s = rsa::geometry::sphere::Sphere {
            center: Vec3::splat(0.5 + i as f32),
            radius: 0.25,
        };
        s.intersect(ray)
    }
}

#[test]
fn k_repeats_every_test_in_every_mode_and_counts_it_once() {
    let balls = Arc::new(Balls {
        calls: AtomicU64::new(0),
    });
    let mut s = Scene::new();
    s.add_user(balls.clone()).unwrap();
    let rays = probe_rays();
    let t = trace_file("k.trace");
    let mut outs = Vec::new();
    for (k, mode) in [(1, "record"), (3, "normal"), (3, "replay"), (2, "verify")] {
        let a = build(&s, &format!("naive;mode={mode};trace={t};k={k}")).unwrap();
        let before = balls.calls.load(Ordering::Relaxed);
        for r in &rays {
            a.closest(r).unwrap();
        }
        let o = a.output();
        let calls = balls.calls.load(Ordering::Relaxed) - before;
        assert_eq!(
            calls,
            k * (o.n_it_succ + o.n_it_fail),
            "{mode}, k={k}: the callback runs K times per counted test"
        );
        assert_eq!(o.k, k as u32);
        outs.push(o);
    }
    assert_eq!(outs[0].n_it_succ + outs[0].n_it_fail, 2 * rays.len() as u64);
    assert_eq!(
        (outs[0].n_it_succ, outs[0].n_it_fail),
        (outs[1].n_it_succ, outs[1].n_it_fail),
        "Delta does not change with K"
    );
    assert_eq!(outs[2].n_it_fail, 0, "the ideal RSA fails no test");
}

/// Shoot `rays` from two threads at once, half each.
fn shoot_from_two_threads(a: &Accel, rays: &[tracer::TracedRay]) {
    std::thread::scope(|s| {
        for half in rays.chunks(rays.len().div_ceil(2)) {
            s.spawn(move || {
                for q in half {
                    if q.kind.is_any_hit() {
                        a.occluded(&q.ray).unwrap();
                    } else {
                        a.closest(&q.ray).unwrap();
                    }
                }
            });
        }
    });
}

/// A trace says how many threads asked its queries; one recorded by two
/// is replayed keyed without being asked, from two threads, answering
/// every query, and the report says why it is keyed.
#[test]
fn a_trace_of_two_threads_replays_keyed_on_its_own() {
    let (nff, scene) = spd("tetra1");
    let rays: Vec<_> = {
        let a = build(&scene, "grid").unwrap();
        tracer::ray_list(&nff, &a, 16)
    };
    let t = trace_file("two-threads.trace");
    let rec = build(&scene, &format!("grid;mode=record;trace={t}")).unwrap();
    shoot_from_two_threads(&rec, &rays);
    drop(rec);
    let trace = rsa::ideal::Trace::read(Path::new(&t)).unwrap();
    assert_eq!(trace.header.threads, 2);
    assert_eq!(trace.header.version, rsa::ideal::FORMAT_VERSION);

    let rep = build(&scene, &format!("grid;mode=replay;trace={t}")).unwrap();
    shoot_from_two_threads(&rep, &rays);
    assert!(rep.valid());
    let f = rep.mode_facts();
    assert_eq!(f["replay"], "keyed");
    assert_eq!(f["trace_threads"], 2);
    assert!(f["replay_keyed_because"]
        .as_str()
        .unwrap()
        .contains("recorded by 2 threads"));
    assert_eq!(
        f["replay_answered"],
        rays.len() as u64,
        "no query uncounted"
    );
    assert_eq!(f["diverged_at"], serde_json::Value::Null);

    // One thread: a sequence replay, as asked.
    let t1 = trace_file("one-thread.trace");
    let rec = build(&scene, &format!("grid;mode=record;trace={t1}")).unwrap();
    for q in &rays {
        if q.kind.is_any_hit() {
            rec.occluded(&q.ray).unwrap();
        } else {
            rec.closest(&q.ray).unwrap();
        }
    }
    assert_eq!(rec.mode_facts()["trace_threads"], 1);
    drop(rec);
    let rep = build(&scene, &format!("grid;mode=replay;trace={t1}")).unwrap();
    let f = rep.mode_facts();
    assert_eq!(
        (&f["replay"], &f["trace_threads"]),
        (&"sequence".into(), &1.into())
    );
    assert!(f.get("replay_keyed_because").is_none());
}

#[test]
fn keyed_replay_answers_in_any_order_and_refuses_the_unrecorded() {
    let (nff, scene) = spd("tetra1");
    let rays: Vec<_> = {
        let a = build(&scene, "grid").unwrap();
        tracer::ray_list(&nff, &a, 16)
    };
    let t = trace_file("keyed.trace");
    // Recorded from two threads at once, in whatever order.
    let rec = build(&scene, &format!("grid;mode=record;trace={t}")).unwrap();
    std::thread::scope(|s| {
        for half in rays.chunks(rays.len().div_ceil(2)) {
            let rec = &rec;
            s.spawn(move || {
                for q in half {
                    if q.kind.is_any_hit() {
                        rec.occluded(&q.ray).unwrap();
                    } else {
                        rec.closest(&q.ray).unwrap();
                    }
                }
            });
        }
    });
    let want: Vec<Option<u32>> = rays
        .iter()
        .map(|q| {
            if q.kind.is_any_hit() {
                rec.occluded(&q.ray).unwrap().then_some(0)
            } else {
                rec.closest(&q.ray).unwrap().map(|h| h.id)
            }
        })
        .collect();
    drop(rec);
    let rep = build(&scene, &format!("grid;mode=replay;replay=keyed;trace={t}")).unwrap();
    for (i, q) in rays.iter().enumerate().rev() {
        let got = if q.kind.is_any_hit() {
            rep.occluded(&q.ray).unwrap().then_some(0)
        } else {
            rep.closest(&q.ray).unwrap().map(|h| h.id)
        };
        assert_eq!(got, want[i], "query {i}");
    }
    let new = Ray::new(Vec3::new(9.0, 9.0, 9.0), Vec3::X, 0.0, 1.0);
    let e = rep.closest(&new).unwrap_err();
    assert!(e.message.contains("was never recorded"), "{}", e.message);
    assert!(!rep.valid());
}

#[test]
fn the_environment_numbers_traces_and_the_option_does_not() {
    let scene = two_spheres();
    let base = trace_file("env.trace");
    let _ = std::fs::remove_file(format!("{base}.1"));
    let env = |k: &str| match k {
        "RSA_MODE" => Some("record".to_string()),
        "RSA_TRACE" => Some(base.clone()),
        _ => None,
    };
    let a = Accel::build_with_env(&scene, Some("naive"), &env).unwrap();
    let b = Accel::build_with_env(&scene, Some("naive"), &env).unwrap();
    a.closest(&probe_rays()[0]).unwrap();
    drop((a, b));
    // Other tests build accels in this process too: the numbers are the
    // process's, so look for FILE and one FILE.n.
    let names: Vec<String> = std::fs::read_dir(dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("env.trace"))
        .collect();
    assert!(
        names.len() >= 2 || names.iter().any(|n| n.starts_with("env.trace.")),
        "{names:?}"
    );
}

fn two_spheres() -> Scene {
    let mut s = Scene::new();
    s.add_spheres(&[[0.5, 0.5, 0.5, 0.25], [1.5, 1.5, 1.5, 0.25]])
        .unwrap();
    s
}

fn probe_rays() -> Vec<Ray> {
    let r = |o: [f32; 3], d: [f32; 3]| Ray::new(Vec3::from(o), Vec3::from(d), 0.0, f32::INFINITY);
    vec![
        r([0.5, 0.5, -1.0], [0.0, 0.0, 1.0]),
        r([-1.0, 1.5, 1.5], [1.0, 0.0, 0.0]),
        r([-1.0, 0.5, 1.5], [1.0, 0.0, 0.0]),
        r([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]),
        r([5.0, 5.0, 5.0], [1.0, 0.0, 0.0]),
    ]
}

/// The application's own "RSA" over two spheres: a list, tested in order.
fn probe_query(p: &Probe, ray: &Ray) -> u32 {
    let spheres = [(Vec3::splat(0.5), 0.25f32), (Vec3::splat(1.5), 0.25f32)];
    let test = |i: usize, r: &Ray| {
        let s = rsa::geometry::sphere::Sphere {
            center: spheres[i].0,
            radius: spheres[i].1,
        };
        let mut h = None;
        for _ in 0..p.k() {
            h = s.intersect(r);
        }
        h
    };
    p.begin(ray, QueryKind::Closest).unwrap();
    let mut best = (NO_HIT, f32::INFINITY);
    if p.replaying() {
        let id = p.replay_next();
        if id != NO_HIT {
            let h = test(id as usize, ray);
            p.test(h.is_some());
            if let Some(h) = h {
                best = (id, h.t);
            }
        }
    } else {
        p.step(NodeKind::Elementary);
        for i in 0..2 {
            let h = test(i, ray);
            p.test(h.is_some());
            if let Some(h) = h {
                if h.t < best.1 {
                    best = (i as u32, h.t);
                }
            }
        }
    }
    p.answer(best.0, best.1).unwrap();
    best.0
}

#[test]
fn probes_record_replay_and_verify() {
    let t = trace_file("probe.trace");
    let env = |_: &str| None;
    let rays = probe_rays();
    let rec = Probe::new(Some(&format!("mylist;mode=record;trace={t}")), &env).unwrap();
    rec.set_sigma(rsa::stats::Sigma {
        n_g: 0,
        n_e: 1,
        n_ee: 0,
        n_er: 2,
    });
    rec.set_objects(2);
    let answers: Vec<u32> = rays.iter().map(|r| probe_query(&rec, r)).collect();
    let o = rec.output();
    assert_eq!(o.n_rays, 5);
    assert_eq!(o.n_it_succ + o.n_it_fail, 10);
    assert_eq!(o.n_ts, 1.0);
    assert_eq!((o.n_e, o.n_er, o.n_obj), (1, 2, 2));
    assert_eq!(rec.close_trace().unwrap(), 5);
    drop(rec);

    let rep = Probe::new(Some(&format!("mylist;mode=replay;trace={t};k=2")), &env).unwrap();
    assert!(rep.replaying());
    assert_eq!(rep.k(), 2);
    let again: Vec<u32> = rays.iter().map(|r| probe_query(&rep, r)).collect();
    assert_eq!(answers, again);
    let o = rep.output();
    assert_eq!(o.n_it_fail, 0);
    assert_eq!(o.n_it_succ, o.n_hits);
    assert_eq!(o.n_e, 0, "the ideal RSA has no nodes");
    assert!(o.valid);

    let ver = Probe::new(Some(&format!("mylist;mode=verify;trace={t}")), &env).unwrap();
    for r in &rays {
        probe_query(&ver, r);
    }
    let json: serde_json::Value = serde_json::from_str(&ver.report_json()).unwrap();
    assert_eq!(json["differences"], 0);
    assert_eq!(json["compared"], 5);

    let bad = Probe::new(None, &env).unwrap();
    assert_eq!(bad.answer(0, 1.0).unwrap_err().status, Status::ErrState);
}

/// Record with grid, verify with kdtree and bvh, on every Table 1 scene
/// with the full testing procedure (513 x 513 eye rays): no difference;
/// ties (another object at the same distance) are printed apart.
#[test]
#[ignore]
fn verify_every_table1_scene_at_full_size() {
    let opts = tracer::Options {
        threads: 2,
        ..tracer::Options::with_size(512)
    };
    for name in TABLE1 {
        let (nff, scene) = spd(name);
        let t = trace_file(&format!("{name}-full.trace"));
        let rec = build(&scene, &format!("grid;mode=record;trace={t};count=off")).unwrap();
        tracer::render(&nff, &rec, &opts).unwrap();
        let recorded = rec.close_trace().unwrap();
        drop(rec);
        for accel in ["kdtree", "bvh"] {
            let v = build(&scene, &format!("{accel};mode=verify;trace={t};count=off")).unwrap();
            tracer::render(&nff, &v, &opts).unwrap();
            let json: serde_json::Value = serde_json::from_str(&v.report_json()).unwrap();
            println!(
                "{name:<10} grid -> {accel:<6}: {recorded} recorded, {} compared, {} differences, {} ties, {} unmatched",
                json["compared"], json["differences"], json["ties"], json["unmatched"]
            );
            assert_eq!(
                json["differences"], 0,
                "{name} {accel}: {:#}",
                json["first_differences"]
            );
        }
        let _ = std::fs::remove_file(&t);
    }
}

/// The C skin of probes: NULL and misuse give safe answers and messages.
#[test]
fn probe_abi_misuse_is_safe() {
    use rsa::ffi::probe::*;
    use rsa::ffi::{rsa_last_error, rsa_output, rsa_ray, rsa_status, RSA_NO_HIT};
    let last = || {
        // SAFETY: rsa_last_error is never NULL and NUL-terminated.
        unsafe { std::ffi::CStr::from_ptr(rsa_last_error()) }
            .to_string_lossy()
            .into_owned()
    };
    // SAFETY: every pointer below is NULL, a live probe, or a local.
    unsafe {
        assert_eq!(
            rsa_probe_k(std::ptr::null()),
            1,
            "never 0: the test would be skipped"
        );
        assert_eq!(rsa_probe_replay_next(std::ptr::null_mut()), RSA_NO_HIT);
        assert!(!rsa_probe_replaying(std::ptr::null()));
        rsa_probe_free(std::ptr::null_mut());
        let bad = rsa_probe_new(c"p;mode=fast".as_ptr());
        assert!(bad.is_null());
        assert!(last().contains("unknown mode 'fast'"), "{}", last());
        let p = rsa_probe_new(std::ptr::null());
        assert!(!p.is_null());
        rsa_probe_step(p, 7);
        assert!(last().contains("node_kind 7"), "{}", last());
        rsa_probe_sigma(p, 1, 2, 3, 4);
        assert!(last().contains("n_ee 3 exceeds n_e 2"), "{}", last());
        rsa_probe_answer(p, 0);
        assert!(last().contains("without a query under way"), "{}", last());
        let nan = rsa_ray {
            org: [f32::NAN, 0.0, 0.0],
            tmin: 0.0,
            dir: [1.0, 0.0, 0.0],
            tmax: 1.0,
        };
        rsa_probe_begin(p, &nan);
        assert!(last().contains("NaN"), "{}", last());
        rsa_probe_answer(p, RSA_NO_HIT); // ignored: the error stays begin's
        assert!(last().contains("NaN"), "{}", last());
        let ok = rsa_ray {
            org: [0.0, 0.0, 0.0],
            tmin: 0.0,
            dir: [1.0, 0.0, 0.0],
            tmax: 1.0,
        };
        rsa_probe_begin_any(p, &ok);
        rsa_probe_step(p, 1);
        rsa_probe_test(p, true);
        rsa_probe_answer_at(p, 3, 0.5);
        let mut out: rsa_output = std::mem::zeroed();
        out.size = std::mem::size_of::<rsa_output>() as u32;
        assert_eq!(rsa_probe_report(p, &mut out), rsa_status::RSA_OK);
        assert_eq!(
            (out.n_rays, out.n_hits, out.n_invalid, out.n_it_succ),
            (1, 1, 1, 1)
        );
        let mut need = 0usize;
        assert_eq!(
            rsa_probe_report_json(p, std::ptr::null_mut(), 0, &mut need),
            rsa_status::RSA_ERR_INVALID_ARGUMENT
        );
        // The report holds times that go on growing (T_R runs to now), so
        // its length may change between the two calls: a caller grows the
        // buffer and asks again, as with snprintf.
        let mut buf = vec![0 as std::os::raw::c_char; need];
        let mut tries = 0;
        while rsa_probe_report_json(p, buf.as_mut_ptr(), buf.len(), &mut need)
            == rsa_status::RSA_ERR_INVALID_ARGUMENT
        {
            tries += 1;
            assert!(tries < 10, "the needed size keeps growing: {need}");
            buf = vec![0; need + 16];
        }
        let json = std::ffi::CStr::from_ptr(buf.as_ptr()).to_string_lossy();
        assert!(json.contains("\"t_inside\""), "{json}");
        rsa_probe_free(p);
    }
}

/// A caller's keys (the Embree shim's: the ray, its mask and the scene
/// asked) in place of the fingerprint: the same ray recorded under two
/// keys is replayed (keyed and in sequence) and verified under each, and
/// not found by its fingerprint alone.
#[test]
fn answers_recorded_under_a_callers_keys_are_found_by_them() {
    use rsa::ideal::{fingerprint, Recorder, Replayer, Trace, Verifier};
    let ray = probe_rays()[0];
    let kind = QueryKind::Closest;
    let keys = [0x1111_2222_3333_4444u64, 0x5555_6666_7777_8888];
    let path = trace_file("callers-keys.trace");
    let r = Recorder::create_extra(Path::new(&path), 7, 2, "hand", 4).unwrap();
    r.push_keyed(keys[0], 0, 1.0, &[1, 0, 0, 0]);
    r.push_keyed(keys[1], NO_HIT, f32::NAN, &[2, 0, 0, 0]);
    assert_eq!(r.close().unwrap(), 2);
    let read = || Trace::read(Path::new(&path)).unwrap();
    assert_eq!(read().fps, keys);
    for keyed in [true, false] {
        let rep = Replayer::new(&path, read(), keyed);
        let mut order = keys;
        if keyed {
            order.reverse();
        }
        for k in order {
            let e = rep.next_entry_keyed(k, &ray, kind).unwrap();
            let want = if k == keys[0] { (0, 1) } else { (NO_HIT, 2) };
            assert_eq!((rep.id(e), rep.extra(e)[0]), want, "keyed: {keyed}");
        }
        assert!(rep.valid());
    }
    let rep = Replayer::new(&path, read(), true);
    assert!(
        rep.next_entry(&ray, kind).is_err(),
        "not by the fingerprint"
    );
    assert!(!keys.contains(&fingerprint(&ray, kind)));
    let v = Verifier::new(&path, read());
    v.check_keyed(keys[0], &ray, kind, 0, 1.0);
    v.check_keyed(keys[1], &ray, kind, NO_HIT, f32::NAN);
    v.check_keyed(keys[1], &ray, kind, 0, 1.0);
    assert_eq!(v.differences(), 1);
    assert_eq!(v.facts()["compared"], 3);
}

/// Two user spheres whose second one can be made to vanish (its bounds,
/// and so the scene's hash, unchanged): an application's geometry that
/// changed between record and replay.
struct Vanishing(std::sync::atomic::AtomicBool);

impl UserGeometry for Vanishing {
    fn count(&self) -> u32 {
        2
    }
    fn bounds(&self, i: u32) -> Aabb {
        let c = Vec3::splat(0.5 + i as f32);
        Aabb::new(c - Vec3::splat(0.25), c + Vec3::splat(0.25))
    }
    fn intersect(&self, i: u32, ray: &Ray) -> Option<Hit> {
        if i == 1 && self.0.load(Ordering::Relaxed) {
            return None;
        }
        rsa::geometry::sphere::Sphere {
            center: Vec3::splat(0.5 + i as f32),
            radius: 0.25,
        }
        .intersect(ray)
    }
}

/// A recorded object that the one test of the replay no longer hits is a
/// divergence at that query (not a miss in a valid run), closest and any
/// hit alike; `verify` finds the same query.
#[test]
fn replay_whose_recorded_object_is_no_longer_hit_diverges() {
    let geometry = Arc::new(Vanishing(std::sync::atomic::AtomicBool::new(false)));
    let mut scene = Scene::new();
    scene.add_user(geometry.clone()).unwrap();
    // Ray 0 hits object 0, ray 1 object 1.
    let rays = probe_rays();
    for any in [false, true] {
        let ask = |a: &Accel, r: &Ray| -> rsa::error::Result<bool> {
            if any {
                a.occluded(r)
            } else {
                a.closest(r).map(|h| h.is_some())
            }
        };
        geometry.0.store(false, Ordering::Relaxed);
        let t = trace_file(if any {
            "vanish-any.trace"
        } else {
            "vanish.trace"
        });
        let rec = build(&scene, &format!("naive;mode=record;trace={t}")).unwrap();
        for r in &rays {
            ask(&rec, r).unwrap();
        }
        drop(rec);
        geometry.0.store(true, Ordering::Relaxed);

        let rep = build(&scene, &format!("naive;mode=replay;trace={t}")).unwrap();
        assert!(ask(&rep, &rays[0]).unwrap());
        let e = ask(&rep, &rays[1]).unwrap_err();
        assert_eq!(e.status, Status::ErrTraceMismatch);
        assert!(e.message.contains("diverged at query 1 "), "{}", e.message);
        assert!(e.message.contains("recorded object 1 "), "{}", e.message);
        assert!(!rep.output().valid);
        let json: serde_json::Value = serde_json::from_str(&rep.report_json()).unwrap();
        assert_eq!(json["diverged_at"], 1);
        assert_eq!(json["valid"], false);
        // It stays stopped, even for a query that would match.
        assert!(ask(&rep, &rays[2]).is_err());

        let ver = build(&scene, &format!("naive;mode=verify;trace={t}")).unwrap();
        for r in &rays {
            ask(&ver, r).unwrap();
        }
        let json: serde_json::Value = serde_json::from_str(&ver.report_json()).unwrap();
        assert_eq!(json["differences"], 1, "{json}");
    }
}

/// Through a probe the same: a replay whose application answers a miss
/// where a hit of the recorded object was recorded diverges there.
#[test]
fn probe_replay_whose_recorded_object_is_no_longer_hit_diverges() {
    let t = trace_file("probe-vanish.trace");
    let env = |_: &str| None;
    let rays = probe_rays();
    let rec = Probe::new(Some(&format!("mylist;mode=record;trace={t}")), &env).unwrap();
    let answers: Vec<u32> = rays.iter().map(|r| probe_query(&rec, r)).collect();
    assert_eq!(answers[..2], [0, 1]);
    rec.close_trace().unwrap();
    drop(rec);

    let rep = Probe::new(Some(&format!("mylist;mode=replay;trace={t}")), &env).unwrap();
    assert_eq!(probe_query(&rep, &rays[0]), 0);
    rep.begin(&rays[1], QueryKind::Closest).unwrap();
    assert_eq!(rep.replay_next(), 1);
    // The application's object 1 has gone: its one test misses.
    rep.test(false);
    let e = rep.answer(NO_HIT, f32::NAN).unwrap_err();
    assert_eq!(e.status, Status::ErrTraceMismatch);
    assert!(e.message.contains("diverged at query 1 "), "{}", e.message);
    assert!(!rep.output().valid);
    let json: serde_json::Value = serde_json::from_str(&rep.report_json()).unwrap();
    assert_eq!(json["diverged_at"], 1);
}
