//! The SPD testing procedure against Havran's invariants (shared/spd
//! README section 6).
//!
//! Default run (a few seconds of tracing on two cores): eye-ray hits of all
//! ten Table 1 scenes at the full 513 x 513 eye rays, from the built-in
//! generators and from the reference files; the other invariants at image
//! size 64, printed beside Havran's values scaled to that size; the same
//! invariants from every RSA at size 32; thread-count independence; the
//! ray list. Ignored (run with `--ignored --nocapture`): the invariants at
//! 513 x 513 beside Havran's, and every RSA but naive at 513 x 513.

mod common;

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use rsa::accel;
use rsa::error::Status;
use rsa::geometry::Ray;
use rsa::run::Accel;
use rsa::spd::nff::{self, NffScene};
use rsa::spd::tracer::{self, Camera, RayKind, RayStats, TracedRay};
use rsa::spd::{generate, load};

/// Eye rays per side at the SPD's resolution.
const FULL: u32 = 512;

/// A built-in scene as the NFF text its generator writes: the SPD testing
/// procedure is defined on the files, whose numbers have six significant
/// digits. (The generators' full-precision output differs in the last
/// bits, and with it a few eye rays: lattice12 +1, tetra6 -1, tree11 +2
/// against the files.)
fn builtin(name: &str) -> NffScene {
    let scene = generate::builtin(name)
        .unwrap_or_else(|| panic!("{name} is not a built-in scene"))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    nff::parse(&nff::write(&scene)).unwrap_or_else(|e| panic!("{name} as NFF: {e}"))
}

/// The reference file of `name`, or None (after saying SKIPPED).
fn reference(name: &str) -> Option<NffScene> {
    let path = common::reference_scene(name)?;
    Some(nff::read_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
}

fn build(nff: &NffScene, spec: &str) -> rsa::error::Result<Accel> {
    Accel::build(&load::to_scene(nff).expect("scene converts"), Some(spec))
}

/// Eye rays (of `size` + 1 per side) that hit something, shot through
/// `accel` on two threads.
fn eye_hits(nff: &NffScene, accel: &Accel, size: u32) -> u64 {
    let cam = Camera::new(nff.view.as_ref().expect("scene has a view"), size).unwrap();
    let n = cam.corners();
    let next = AtomicUsize::new(0);
    let hits = AtomicU64::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let j = next.fetch_add(1, Ordering::Relaxed) as u32;
                if j >= n {
                    break;
                }
                let mut h = 0;
                for i in 0..n {
                    h += accel.closest(&cam.ray(i, j)).unwrap().is_some() as u64;
                }
                hits.fetch_add(h, Ordering::Relaxed);
            });
        }
    });
    hits.into_inner()
}

/// The expected UsedIntPrimRay at 513 x 513, the allowed difference and
/// where the value comes from: Havran's published values (exact but for
/// mount6 and tree11, within 2 rays as README section 2 says), and for
/// jacks4 and sombrero2, which Havran did not measure, the independent
/// reproduction of section 6.
fn eye_expectation(name: &str) -> (u64, u64, &'static str) {
    match (name, tracer::published_for(name)) {
        ("mount6" | "tree11", Some(p)) => (p.used_int_prim_ray, 2, "Havran"),
        (_, Some(p)) => (p.used_int_prim_ray, 0, "Havran"),
        ("jacks4", None) => (98406, 2, "reproduction"),
        ("sombrero2", None) => (112239, 2, "reproduction"),
        _ => panic!("no expectation for {name}"),
    }
}

/// The eye-ray counts are the same from every RSA (checked below), so the
/// eye-ray tests take the fastest one there is.
fn fast_rsa() -> &'static str {
    let names = accel::names();
    ["bvh", "kdtree"]
        .into_iter()
        .find(|n| names.contains(n))
        .unwrap_or(accel::DEFAULT)
}

fn check_eye_rays(source: &str, scenes: &[(&str, NffScene)]) {
    let mut failures = Vec::new();
    let mut table = format!(
        "UsedIntPrimRay at 513 x 513 eye rays ({source}, {})\n{:<10} {:>8} {:>8} {:>5}  source\n",
        fast_rsa(),
        "scene",
        "ours",
        "expected",
        "diff"
    );
    for (name, nff) in scenes {
        let t0 = Instant::now();
        let accel = build(nff, fast_rsa()).unwrap();
        let got = eye_hits(nff, &accel, FULL);
        let (want, tol, from) = eye_expectation(name);
        let diff = got as i64 - want as i64;
        table.push_str(&format!(
            "{name:<10} {got:>8} {want:>8} {diff:>+5}  {from}, tolerance {tol} ({:.2} s)\n",
            t0.elapsed().as_secs_f64()
        ));
        if diff.unsigned_abs() > tol {
            failures.push(format!(
                "{name}: {got} eye hits, expected {want} +- {tol} ({from})"
            ));
        }
    }
    println!("{table}");
    assert!(failures.is_empty(), "{source}: {}", failures.join("; "));
}

#[test]
fn eye_rays_of_the_generators_match_havran() {
    let scenes: Vec<_> = common::TABLE1.iter().map(|&n| (n, builtin(n))).collect();
    check_eye_rays("built-in generators", &scenes);
}

#[test]
fn eye_rays_of_the_reference_files_match_havran() {
    let mut scenes = Vec::new();
    for &n in &common::TABLE1 {
        match reference(n) {
            Some(s) => scenes.push((n, s)),
            None => return,
        }
    }
    check_eye_rays("reference files", &scenes);
}

// ---------------------------------------------------------------------------
// the other invariants

/// The counts that the accel's own counters must agree with.
fn check_against_accel(name: &str, stats: &RayStats, accel: &Accel) {
    let out = accel.output();
    let q = &out.queries;
    assert_eq!(
        (q.closest.queries, q.closest.hits),
        stats.closest_queries(),
        "{name}: closest-hit queries of the accel vs PrimaryRay + SecondaryRay"
    );
    assert_eq!(
        (q.any.queries, q.any.hits),
        stats.any_queries(),
        "{name}: any-hit queries of the accel vs ShadowRay"
    );
    assert_eq!(out.n_rays, stats.all_rays(), "{name}: N_rays vs AllRays");
    assert_eq!(
        out.n_hits,
        stats.inters_required(),
        "{name}: hits vs IntersRequired"
    );
    assert_eq!(out.n_invalid, 0, "{name}: invalid queries");
}

/// A table of our invariants beside Havran's, his scaled by the ratio of
/// eye rays when `size` is not 512. Returns, per scene and invariant, the
/// relative difference (None where Havran published nothing).
fn print_table(size: u32, rows: &[(&str, RayStats)]) -> Vec<(String, &'static str, f64)> {
    let scale = ((size + 1) as f64 / (FULL + 1) as f64).powi(2);
    let mut diffs = Vec::new();
    if size == FULL {
        println!("Invariants at 513 x 513 eye rays, depth 5, beside Havran & Sixta's values");
    } else {
        println!(
            "Invariants at {0} x {0} eye rays, depth 5, beside Havran & Sixta's values scaled by {scale:.5} (the ratio of eye rays)",
            size + 1
        );
    }
    println!(
        "{:<10} {:<15} {:>9} {:>11} {:>8}",
        "scene", "invariant", "ours", "Havran", "diff"
    );
    for (name, s) in rows {
        let p = tracer::published_for(name);
        let ours: [(&'static str, u64, Option<u64>); 7] = [
            (
                "UsedIntPrimRay",
                s.used_int_prim_ray,
                p.map(|p| p.used_int_prim_ray),
            ),
            ("ShadowRay", s.shadow_ray, p.map(|p| p.shadow_ray)),
            (
                "UsedIntShadRay",
                s.used_int_shad_ray,
                p.map(|p| p.used_int_shad_ray),
            ),
            (
                "SecondaryRay",
                s.secondary_ray(),
                p.map(|p| p.secondary_ray),
            ),
            (
                "UsedIntSecRay",
                s.used_int_sec_ray(),
                p.map(|p| p.used_int_sec_ray),
            ),
            ("AllRays", s.all_rays(), p.map(|p| p.all_rays)),
            (
                "IntersRequired",
                s.inters_required(),
                p.map(|p| p.inters_required),
            ),
        ];
        for (what, v, h) in ours {
            match h {
                Some(h) => {
                    let h = h as f64 * scale;
                    let d = if h == 0.0 {
                        if v == 0 {
                            0.0
                        } else {
                            f64::INFINITY
                        }
                    } else {
                        v as f64 / h - 1.0
                    };
                    println!(
                        "{name:<10} {what:<15} {v:>9} {h:>11.1} {:>+7.2}%",
                        100.0 * d
                    );
                    diffs.push((name.to_string(), what, d));
                }
                None => println!("{name:<10} {what:<15} {v:>9} {:>11} {:>8}", "-", "-"),
            }
        }
        println!(
            "{name:<10} {:<15} {:>9}",
            "TotalIntRefl", s.total_internal_reflections
        );
    }
    diffs
}

fn trace_all(
    scenes: &[(&'static str, NffScene)],
    spec: &str,
    size: u32,
    threads: usize,
) -> Vec<(&'static str, RayStats)> {
    let mut rows = Vec::new();
    for (name, nff) in scenes {
        let accel = build(nff, spec).unwrap();
        let opts = tracer::Options {
            size,
            threads,
            ..tracer::Options::default()
        };
        let t0 = Instant::now();
        let run = tracer::render(nff, &accel, &opts).unwrap();
        eprintln!(
            "{name}: traced at size {size} with {spec} in {:.2} s",
            t0.elapsed().as_secs_f64()
        );
        check_against_accel(name, &run.stats, &accel);
        assert_eq!(run.stats.primary_ray, ((size + 1) * (size + 1)) as u64);
        rows.push((*name, run.stats));
    }
    rows
}

#[test]
fn invariants_at_size_64() {
    let scenes: Vec<_> = common::TABLE1.iter().map(|&n| (n, builtin(n))).collect();
    let rows = trace_all(&scenes, "grid", 64, 2);
    print_table(64, &rows);
    for (name, s) in &rows {
        // Nothing reflects or refracts in these; everything else does.
        let matte = matches!(*name, "sombrero2" | "tetra6" | "tree11");
        assert_eq!(s.secondary_ray() == 0, matte, "{name}: {s:?}");
        assert_eq!(
            s.refraction_ray > 0,
            matches!(*name, "gears4" | "mount6"),
            "{name}"
        );
        assert!(
            s.shadow_ray > 0 && s.used_int_shad_ray <= s.shadow_ray,
            "{name}"
        );
    }
}

/// Tolerance of the full-size comparison with Havran, relative: 3%, with
/// the exceptions README section 6 names (and their measured size).
fn tolerance(scene: &str, what: &str) -> f64 {
    match (scene, what) {
        ("gears4", "UsedIntShadRay") => 0.25,
        ("gears4", "IntersRequired") => 0.15,
        ("gears4", "UsedIntSecRay") | ("balls4", "UsedIntSecRay") => 0.07,
        ("tree11", "UsedIntShadRay") => 0.10,
        ("mount6", "UsedIntShadRay") => 0.05,
        _ => 0.03,
    }
}

/// The ten scenes from their reference files when present, else from the
/// generators.
fn table1_scenes() -> Vec<(&'static str, NffScene)> {
    let files = common::shared_dir().is_some();
    common::TABLE1
        .iter()
        .map(|&n| {
            let s = if files {
                reference(n).unwrap()
            } else {
                builtin(n)
            };
            (n, s)
        })
        .collect()
}

#[test]
#[ignore = "full size: about a minute on two cores"]
fn invariants_at_full_size_beside_havran() {
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let rows = trace_all(&table1_scenes(), "grid", FULL, threads);
    let diffs = print_table(FULL, &rows);
    let bad: Vec<_> = diffs
        .iter()
        .filter(|(s, w, d)| d.abs() > tolerance(s, w))
        .map(|(s, w, d)| format!("{s} {w} {:+.2}%", 100.0 * d))
        .collect();
    assert!(bad.is_empty(), "beyond tolerance: {}", bad.join(", "));
}

// ---------------------------------------------------------------------------
// the same for every RSA

/// Objects at exactly the same distance along a ray (rings7's flush
/// sphere-cylinder joints, gears4's coincident faces) may be returned in
/// any order, and which one an RSA returns changes the spawned rays: such
/// differences are printed but accepted from every RSA. RSAs outside the
/// library compute distances their own way; from them, near ties (within
/// 1e-5) are accepted too. Anything else is a failure.
const EXTERNAL: &[&str] = &["embree"];

/// How `other`'s answers differ from `reference`'s on the queries of the
/// reference run.
#[derive(Default)]
struct Differences {
    /// The first few differing queries, described.
    shown: Vec<String>,
    /// Another object at exactly the same distance.
    ties: usize,
    /// Another object within 1e-5 of the distance (the primitives' own
    /// rounding, where an RSA computes distances its own way).
    near_ties: usize,
    /// Everything else: a hit against a miss, another occlusion answer,
    /// another object at another distance.
    others: usize,
}

fn explain_difference(nff: &NffScene, reference: &Accel, other: &Accel, size: u32) -> Differences {
    let list = tracer::ray_list(nff, reference, size);
    let mut d = Differences::default();
    for (k, TracedRay { ray, kind }) in list.iter().enumerate() {
        let what = if kind.is_any_hit() {
            let (a, b) = (
                reference.occluded(ray).unwrap(),
                other.occluded(ray).unwrap(),
            );
            if a == b {
                continue;
            }
            d.others += 1;
            format!("occluded {a} vs {b}")
        } else {
            let (a, b) = (reference.closest(ray).unwrap(), other.closest(ray).unwrap());
            match (a, b) {
                (Some(a), Some(b)) if a.id != b.id => {
                    let rel = ((a.t - b.t) / a.t).abs();
                    let note = if a.t == b.t {
                        d.ties += 1;
                        "a tie at equal distance".to_string()
                    } else if rel <= 1e-5 {
                        d.near_ties += 1;
                        format!("a near tie, distances {rel:.1e} apart")
                    } else {
                        d.others += 1;
                        "not a tie".to_string()
                    };
                    format!(
                        "object {} at t {} vs object {} at t {} ({note})",
                        a.id, a.t, b.id, b.t
                    )
                }
                (Some(_), Some(_)) | (None, None) => continue,
                (a, b) => {
                    d.others += 1;
                    format!(
                        "{:?} vs {:?} (not a tie)",
                        a.map(|h| (h.id, h.t)),
                        b.map(|h| (h.id, h.t))
                    )
                }
            }
        };
        if d.shown.len() < 10 {
            d.shown
                .push(format!("query {k} ({}) {}: {what}", kind.name(), show(ray)));
        }
    }
    d
}

fn show(r: &Ray) -> String {
    format!(
        "org {:?} dir {:?} tmax {}",
        r.org.to_array(),
        r.dir.to_array(),
        r.tmax
    )
}

/// Every RSA's invariants compared with grid's; returns the differences.
fn compare_rsas(scenes: &[(&'static str, NffScene)], size: u32, skip: &[&str]) -> Vec<String> {
    let mut problems = Vec::new();
    for (name, nff) in scenes {
        let reference = build(nff, "grid").unwrap();
        let want = tracer::render(
            nff,
            &reference,
            &tracer::Options {
                size,
                threads: 2,
                ..Default::default()
            },
        )
        .unwrap()
        .stats;
        for rsa in accel::names() {
            if rsa == "grid" || skip.contains(&rsa) {
                continue;
            }
            let other = match build(nff, rsa) {
                Ok(a) => a,
                Err(e) if e.status == Status::ErrUnavailable => {
                    eprintln!("SKIPPED {rsa}: {}", e.message);
                    continue;
                }
                Err(e) => panic!("{rsa} on {name}: {e}"),
            };
            let t0 = Instant::now();
            let got = tracer::render(
                nff,
                &other,
                &tracer::Options {
                    size,
                    threads: 2,
                    ..Default::default()
                },
            )
            .unwrap()
            .stats;
            eprintln!(
                "{name}: {rsa} at size {size} in {:.2} s",
                t0.elapsed().as_secs_f64()
            );
            check_against_accel(name, &got, &other);
            if got != want {
                let d = explain_difference(nff, &reference, &other, size);
                let accepted = d.others == 0 && (d.near_ties == 0 || EXTERNAL.contains(&rsa));
                let mut msg = format!(
                    "{name}: {rsa} gives {got:?}, grid {want:?}; differing answers on the same rays: \
                     {} ties, {} near ties, {} others{}",
                    d.ties,
                    d.near_ties,
                    d.others,
                    if accepted { " (accepted: ties only)" } else { "" }
                );
                for l in &d.shown {
                    msg.push_str("\n    ");
                    msg.push_str(l);
                }
                println!("{msg}");
                if !accepted {
                    problems.push(msg);
                }
            }
        }
    }
    problems
}

#[test]
fn every_rsa_gives_the_same_invariants() {
    let scenes: Vec<_> = common::TABLE1.iter().map(|&n| (n, builtin(n))).collect();
    let problems = compare_rsas(&scenes, 32, &[]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
#[ignore = "full size: several minutes on two cores"]
fn every_rsa_but_naive_gives_the_same_invariants_at_full_size() {
    let problems = compare_rsas(&table1_scenes(), FULL, &["naive"]);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

// ---------------------------------------------------------------------------
// determinism and the ray list

#[test]
fn threads_change_nothing() {
    for name in ["gears4", "balls4"] {
        let nff = builtin(name);
        let mut runs = Vec::new();
        for threads in [1, 2, 3] {
            let accel = build(&nff, "grid").unwrap();
            let opts = tracer::Options {
                size: 40,
                threads,
                ..Default::default()
            };
            let run = tracer::render(&nff, &accel, &opts).unwrap();
            let out = accel.output();
            runs.push((
                run.image,
                run.stats,
                out.queries.closest,
                out.queries.any,
                out.n_it_succ,
                out.n_it_fail,
            ));
        }
        assert!(
            runs.windows(2).all(|w| w[0] == w[1]),
            "{name}: results depend on the thread count"
        );
    }
}

#[test]
fn ray_list_is_the_procedure() {
    for name in ["gears4", "teapot12"] {
        let nff = builtin(name);
        let accel = build(&nff, "grid").unwrap();
        let size = 16;
        let list = tracer::ray_list(&nff, &accel, size);
        let fresh = build(&nff, "grid").unwrap();
        let run = tracer::render(&nff, &fresh, &tracer::Options::with_size(size)).unwrap();
        let count = |k: RayKind| list.iter().filter(|r| r.kind == k).count() as u64;
        let s = run.stats;
        assert_eq!(count(RayKind::Eye), s.primary_ray, "{name}");
        assert_eq!(count(RayKind::Shadow), s.shadow_ray, "{name}");
        assert_eq!(count(RayKind::Reflection), s.reflection_ray, "{name}");
        assert_eq!(count(RayKind::Refraction), s.refraction_ray, "{name}");
        assert_eq!(list[0].kind, RayKind::Eye);
        assert!(list.iter().all(|r| r.ray.invalid_reason().is_none()));
        // Shooting the list again through a fresh accel gives the same hits.
        let again = build(&nff, "grid").unwrap();
        let mut hits = RayStats::default();
        for r in &list {
            match r.kind {
                RayKind::Eye => {
                    hits.used_int_prim_ray += again.closest(&r.ray).unwrap().is_some() as u64
                }
                RayKind::Shadow => hits.used_int_shad_ray += again.occluded(&r.ray).unwrap() as u64,
                RayKind::Reflection => {
                    hits.used_int_refl_ray += again.closest(&r.ray).unwrap().is_some() as u64
                }
                RayKind::Refraction => {
                    hits.used_int_refr_ray += again.closest(&r.ray).unwrap().is_some() as u64
                }
            }
        }
        assert_eq!(hits.used_int_prim_ray, s.used_int_prim_ray, "{name}");
        assert_eq!(hits.used_int_shad_ray, s.used_int_shad_ray, "{name}");
        assert_eq!(hits.used_int_sec_ray(), s.used_int_sec_ray(), "{name}");
        // The list's own accel counted exactly these queries.
        let q = accel.output().queries;
        assert_eq!(q.closest.queries + q.any.queries, list.len() as u64);
    }
}

#[test]
fn scenes_without_a_view_are_refused() {
    let mut nff = builtin("tetra1");
    nff.view = None;
    let accel = build(&nff, "naive").unwrap();
    let e = tracer::render(&nff, &accel, &tracer::Options::with_size(4)).unwrap_err();
    assert!(e.message.contains("no view"), "{e}");
    assert!(tracer::try_ray_list(&nff, &accel, 4).is_err());
    // An accel over another scene is refused too.
    let other = build(&builtin("tetra2"), "naive").unwrap();
    let e = tracer::render(&builtin("tetra1"), &other, &tracer::Options::with_size(4)).unwrap_err();
    assert!(e.message.contains("primitives"), "{e}");
}
