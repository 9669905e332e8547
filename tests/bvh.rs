//! The wide BVH against the naive reference: the same answers on random
//! scenes of mixed primitives and on the Table 1 scenes, for both widths,
//! one and several build threads and every SIMD kernel of this CPU (each
//! also checked bit for bit against the scalar kernel); the counters'
//! invariants; the empty scene, a single primitive, shared edges, and
//! options. Large runs and the speed measurement are `#[ignore]`d.

use std::sync::Arc;
use std::time::Instant;

use rsa::accel::bvh::Simd;
use rsa::accel::DynRsa;
use rsa::geometry::user::UserGeometry;
use rsa::geometry::{Aabb, Hit, Ray, Vec3};
use rsa::run::{spec, Accel};
use rsa::scene::Scene;
use rsa::stats::{Counting, Ctx, NoCount};

mod common;
use common::{bumpy_sphere, grid_triangles, rays_for, Rng};

/// The application's own objects: spheres of radius 0.3, tested by the
/// user callback (through `Ctx::test`).
struct UserSpheres(Vec<Vec3>);

impl UserGeometry for UserSpheres {
    fn count(&self) -> u32 {
        self.0.len() as u32
    }
    fn bounds(&self, i: u32) -> Aabb {
        let c = self.0[i as usize];
        Aabb::new(c - Vec3::splat(0.3), c + Vec3::splat(0.3))
    }
    fn intersect(&self, i: u32, ray: &Ray) -> Option<Hit> {
        let s = rsa::geometry::sphere::Sphere {
            center: self.0[i as usize],
            radius: 0.3,
        };
        s.intersect(ray)
    }
}

/// Random triangles, spheres, polygons and cones in [0, 10]^3, plus a
/// small mesh with shared edges and a few user objects.
fn mixed_scene(seed: u64, n: usize) -> Scene {
    let mut r = Rng(seed | 1);
    let mut s = Scene::new();
    for i in 0..n {
        let c = r.v_in(0.0, 10.0);
        match i % 5 {
            0 | 1 => {
                let p = [c, c + r.v_in(-1.0, 1.0), c + r.v_in(-1.0, 1.0)].map(|v| v.to_array());
                s.add_triangles(&p, &[[0, 1, 2]]).unwrap();
            }
            2 => {
                s.add_spheres(&[[c.x, c.y, c.z, 0.05 + 0.4 * r.f()]])
                    .unwrap();
            }
            3 => {
                // A planar quad.
                let (a, b) = (r.v_in(-0.8, 0.8), r.v_in(-0.8, 0.8));
                let q = [c, c + a, c + a + b, c + b].map(|v| v.to_array());
                s.add_polygon(&q).unwrap();
            }
            _ => {
                let a = c + r.v_in(-1.0, 1.0);
                s.add_cones(&[[
                    c.x,
                    c.y,
                    c.z,
                    0.3 * r.f() + 0.01,
                    a.x,
                    a.y,
                    a.z,
                    0.3 * r.f(),
                ]])
                .unwrap();
            }
        }
    }
    add_grid_mesh(&mut s, Vec3::new(2.0, 2.0, 5.0), 8, 0.75);
    let user = (0..(n / 20).max(2)).map(|_| r.v_in(0.0, 10.0)).collect();
    s.add_user(Arc::new(UserSpheres(user))).unwrap();
    s
}

/// A flat `n` x `n` grid of quads split into triangles at height `o.z`.
fn add_grid_mesh(s: &mut Scene, o: Vec3, n: u32, cell: f32) {
    let mut xyz = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            xyz.push([o.x + i as f32 * cell, o.y + j as f32 * cell, o.z]);
        }
    }
    let idx = grid_triangles(n);
    s.add_triangles(&xyz, &idx).unwrap();
}

fn accel(scene: &Scene, text: &str) -> Accel {
    Accel::build_with_env(scene, Some(text), &|_| None)
        .unwrap_or_else(|e| panic!("building {text}: {e}"))
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1e-6)
}

/// Whether `got` answers `ray` as `want` does: the same object, or one at
/// the same distance, t within 1e-4 relative.
fn same_answer(got: Option<Hit>, want: Option<Hit>) -> bool {
    match (got, want) {
        (None, None) => true,
        (Some(g), Some(w)) => close(g.t, w.t),
        _ => false,
    }
}

/// Compares `accel_text` with naive on `rays` (closest and occluded);
/// panics naming the first ray that differs.
fn check_against_naive(scene: &Scene, rays: &[Ray], accel_text: &str, what: &str) -> Accel {
    let naive = accel(scene, "naive;count=off");
    let bvh = accel(scene, accel_text);
    let mut hits = 0;
    for (i, ray) in rays.iter().enumerate() {
        let want = naive.closest(ray).unwrap();
        let got = bvh.closest(ray).unwrap();
        hits += want.is_some() as usize;
        assert!(
            same_answer(got, want),
            "{what} [{accel_text}]: ray {i} {ray:?}: bvh {got:?}, naive {want:?}"
        );
        let (wo, go) = (naive.occluded(ray).unwrap(), bvh.occluded(ray).unwrap());
        assert_eq!(
            go, wo,
            "{what} [{accel_text}]: ray {i} {ray:?}: occluded bvh {go}, naive {wo}"
        );
    }
    assert!(hits > 0, "{what}: no ray hit anything");
    bvh
}

fn check_invariants(a: &Accel, n_obj: usize, what: &str) {
    let o = a.output();
    assert_eq!(o.n_obj, n_obj as u64, "{what}");
    assert_eq!(o.n_ee, 0, "{what}: a BVH has no empty leaves");
    common::assert_method_invariants(what, &o);
    assert_eq!(o.n_eets, 0.0, "{what}");
    assert!(o.r_itm >= 1.0, "{what}: r_ITM {} < 1", o.r_itm);
    assert!(
        o.n_g >= 1 && o.n_e >= 1,
        "{what}: N_G {} N_E {}",
        o.n_g,
        o.n_e
    );
}

fn kernels() -> Vec<Simd> {
    Simd::ALL.into_iter().filter(|k| k.available()).collect()
}

#[test]
fn mixed_scenes_match_naive() {
    for (seed, n) in [(1u64, 60usize), (2, 400), (3, 3000)] {
        let scene = mixed_scene(seed, n);
        let rays = rays_for(&scene, 1500);
        for width in [8, 4] {
            for threads in [1, 2] {
                let text = format!("bvh:width={width},threads={threads}");
                let what = format!("mixed scene {seed} ({} objects)", scene.len());
                let a = check_against_naive(&scene, &rays, &text, &what);
                check_invariants(&a, scene.len(), &format!("{what} [{text}]"));
            }
        }
        for leaf_size in [1, 3, 32] {
            let text = format!("bvh:leaf_size={leaf_size},bins=4");
            check_against_naive(&scene, &rays, &text, "mixed scene, leaf sizes");
        }
        for order in ["near", "far"] {
            let text = format!("bvh:any_order={order}");
            check_against_naive(&scene, &rays, &text, "mixed scene, any-hit orders");
        }
    }
}

/// Every kernel gives exactly the scalar kernel's answers and counts.
#[test]
fn every_kernel_matches_scalar() {
    let scene = mixed_scene(7, 2000);
    let mut rays = rays_for(&scene, 3000);
    // Axis-parallel rays, and rays along the mesh's plane and through its
    // vertices: the corner cases of the box and triangle tests.
    for i in 0..200 {
        let y = 2.0 + 0.75 * (i % 9) as f32;
        rays.push(Ray::new(
            Vec3::new(-1.0, y, 5.0),
            Vec3::X,
            0.0,
            f32::INFINITY,
        ));
        let x = 2.0 + 0.75 * (i % 9) as f32;
        rays.push(Ray::new(Vec3::new(x, y, 9.0), -Vec3::Z, 0.0, f32::INFINITY));
        rays.push(Ray::new(
            Vec3::new(x, y, 1.0),
            Vec3::new(0.0, 0.0, 1.0),
            0.0,
            100.0,
        ));
    }
    for width in [8, 4] {
        for k in kernels() {
            let reference = accel(&scene, &format!("bvh:width={width},simd=scalar"));
            let text = format!("bvh:width={width},simd={}", k.name());
            let a = accel(&scene, &text);
            for (i, ray) in rays.iter().enumerate() {
                let (g, w) = (a.closest(ray).unwrap(), reference.closest(ray).unwrap());
                assert_eq!(
                    g.map(|h| (h.id, h.t.to_bits(), h.u.to_bits(), h.v.to_bits())),
                    w.map(|h| (h.id, h.t.to_bits(), h.u.to_bits(), h.v.to_bits())),
                    "[{text}] ray {i} {ray:?}: {g:?} vs scalar {w:?}"
                );
                assert_eq!(
                    a.occluded(ray).unwrap(),
                    reference.occluded(ray).unwrap(),
                    "[{text}] ray {i}"
                );
            }
            let (o, r) = (a.output(), reference.output());
            assert_eq!(
                (o.n_it_succ, o.n_it_fail, o.n_ts, o.n_ets),
                (r.n_it_succ, r.n_it_fail, r.n_ts, r.n_ets),
                "[{text}] counters differ from the scalar kernel's"
            );
        }
    }
}

/// The answers do not depend on the build's thread count, and the hits on
/// counting or K.
#[test]
fn threads_counting_and_k_do_not_change_answers() {
    let scene = mixed_scene(11, 5000);
    let rays = rays_for(&scene, 2000);
    let one = accel(&scene, "bvh:threads=1");
    let two = accel(&scene, "bvh:threads=2;count=off");
    let k3 = accel(&scene, "bvh:threads=1;k=3");
    for ray in &rays {
        let a = one.closest(ray).unwrap();
        assert_eq!(a, two.closest(ray).unwrap(), "{ray:?}");
        assert_eq!(a, k3.closest(ray).unwrap(), "{ray:?}");
    }
    let (o1, o3) = (one.output(), k3.output());
    let no_clock = |mut d: serde_json::Value| {
        d.as_object_mut().unwrap().remove("build_ms");
        d
    };
    assert_eq!(no_clock(o1.details.clone()), no_clock(two.output().details));
    assert_eq!(
        (o1.n_it_succ, o1.n_it_fail, o1.n_ts),
        (o3.n_it_succ, o3.n_it_fail, o3.n_ts),
        "K repeats tests, it does not count them again"
    );
}

#[test]
fn table1_scenes_match_naive() {
    for name in common::TABLE1 {
        let nff = rsa::spd::load::load(name).unwrap();
        let scene = rsa::spd::load::to_scene(&nff).unwrap();
        let rays = rays_for(&scene, 300);
        let a = check_against_naive(&scene, &rays, "bvh", name);
        check_invariants(&a, scene.len(), name);
        let o = a.output();
        eprintln!(
            "{name}: N_OBJ {} N_G {} N_E {} N_ER {} sah {:.2} | N_TS {:.1} N_ETS {:.1} r_ITM {:.2}",
            o.n_obj,
            o.n_g,
            o.n_e,
            o.n_er,
            o.details["sah_cost"].as_f64().unwrap_or(0.0),
            o.n_ts,
            o.n_ets,
            o.r_itm
        );
    }
}

#[test]
#[ignore]
fn table1_scenes_match_naive_large() {
    for name in common::TABLE1 {
        let nff = rsa::spd::load::load(name).unwrap();
        let scene = rsa::spd::load::to_scene(&nff).unwrap();
        let rays = rays_for(&scene, 20_000);
        for text in ["bvh", "bvh:width=4,threads=1", "bvh:simd=scalar"] {
            check_against_naive(&scene, &rays, text, name);
        }
    }
}

#[test]
fn empty_scene() {
    let scene = Scene::new();
    let a = accel(&scene, "bvh");
    let r = Ray::new(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY);
    assert_eq!(a.closest(&r).unwrap(), None);
    assert!(!a.occluded(&r).unwrap());
    let o = a.output();
    assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), (0, 1, 1, 0));
    assert_eq!(o.n_ts, 1.0);
}

#[test]
fn single_primitive() {
    for prim in 0..2 {
        let mut scene = Scene::new();
        if prim == 0 {
            scene
                .add_triangles(
                    &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                    &[[0, 1, 2]],
                )
                .unwrap();
        } else {
            scene.add_spheres(&[[0.0, 0.0, 0.0, 1.0]]).unwrap();
        }
        for text in ["bvh", "bvh:width=4,simd=scalar"] {
            let a = accel(&scene, text);
            let r = Ray::new(Vec3::new(0.25, 0.25, 5.0), -Vec3::Z, 0.0, f32::INFINITY);
            let h = a.closest(&r).unwrap().expect("hit");
            assert_eq!(h.id, 0);
            assert!(
                close(
                    h.t,
                    if prim == 0 {
                        5.0
                    } else {
                        5.0 - (1.0f32 - 0.125).sqrt()
                    }
                ),
                "{h:?}"
            );
            assert!(a.occluded(&r).unwrap());
            let miss = Ray::new(Vec3::new(3.0, 3.0, 5.0), -Vec3::Z, 0.0, f32::INFINITY);
            assert_eq!(a.closest(&miss).unwrap(), None);
            let o = a.output();
            assert_eq!((o.n_e, o.n_er), (1, 1));
        }
    }
    // A tilted triangle (the rays of `rays_for` lie in the plane of a
    // flat scene).
    let mut scene = Scene::new();
    scene
        .add_triangles(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.5], [0.0, 1.0, 0.25]],
            &[[0, 1, 2]],
        )
        .unwrap();
    for text in ["bvh", "bvh:width=4,simd=scalar"] {
        check_against_naive(&scene, &rays_for(&scene, 200), text, "one primitive");
    }
}

/// Rays through the shared edges and vertices of a mesh hit exactly one
/// of the triangles there, never none (watertightness kept by the packed
/// test), and the hit is naive's.
#[test]
fn shared_edges_are_watertight() {
    let mut scene = Scene::new();
    // A tilted grid, so that edges are not axis-aligned in every view.
    let n = 16;
    let mut xyz = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 * 0.1, j as f32 * 0.1);
            xyz.push([x, y, 0.3 * x + 0.2 * y]);
        }
    }
    let idx = grid_triangles(n);
    scene.add_triangles(&xyz, &idx).unwrap();
    let naive = accel(&scene, "naive");
    for k in kernels() {
        for width in [4, 8] {
            let a = accel(&scene, &format!("bvh:width={width},simd={}", k.name()));
            let o = Vec3::new(0.77, 0.31, 3.0);
            for j in 1..n {
                for i in 1..n {
                    // Towards a vertex, and towards the middle of an edge.
                    let v = Vec3::from(xyz[(j * (n + 1) + i) as usize]);
                    let w = Vec3::from(xyz[(j * (n + 1) + i + 1) as usize]);
                    for target in [v, (v + w) * 0.5] {
                        let r = Ray::new(o, target - o, 0.0, f32::INFINITY);
                        let h = a.closest(&r).unwrap();
                        assert!(
                            h.is_some(),
                            "[{}] ray through {target:?} slipped through",
                            k.name()
                        );
                        let want = naive.closest(&r).unwrap();
                        assert!(
                            same_answer(h, want),
                            "[{}] {r:?}: {h:?} vs naive {want:?}",
                            k.name()
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn options_are_checked() {
    let scene = mixed_scene(3, 50);
    for bad in [
        "bvh:foo=1",
        "bvh:width=3",
        "bvh:width=16",
        "bvh:leaf_size=0",
        "bvh:leaf_size=33",
        "bvh:bins=1",
        "bvh:threads=0",
        "bvh:simd=neon",
        "bvh:width=wide",
        "bvh:any_order=random",
        "bvh:packets=maybe",
    ] {
        assert!(
            Accel::build_with_env(&scene, Some(bad), &|_| None).is_err(),
            "{bad} accepted"
        );
    }
    let a = accel(
        &scene,
        "bvh:width=4,leaf_size=2,bins=8,threads=1,simd=scalar,any_order=near,packets=off",
    );
    assert_eq!(
        a.output().accel,
        "bvh:width=4,leaf_size=2,bins=8,threads=1,simd=scalar,any_order=near,packets=off"
    );
    let d = accel(&scene, "bvh").output();
    assert!(d.accel.starts_with("bvh:width=8,leaf_size="), "{}", d.accel);
    for key in ["sah_cost", "wide_nodes", "bytes_per_primitive", "simd"] {
        assert!(
            !d.details[key].is_null(),
            "details lack {key}: {}",
            d.details
        );
    }
}

// ---------------------------------------------------------------------
// Speed: cargo test --release --test bvh -- --ignored --exact --nocapture speed
// BVH_BENCH picks scenes (5k, miss, 200k, 1m, teapot, spd; BVH_SPD names
// Table 1 scenes), BVH_ACCELS the accelerator strings (';'-separated,
// default "bvh;embree"), BVH_ROUNDS the rounds (best of, default 5).

/// Random rays: origins in the scene box, directions uniform.
fn random_rays(scene: &Scene, n: usize) -> Vec<Ray> {
    let b = scene.bounds();
    let mut r = Rng(0x2545_F491_4F6C_DD1D);
    (0..n)
        .map(|_| {
            let o = b.lo + Vec3::new(r.f(), r.f(), r.f()) * b.extent();
            let d = loop {
                let d = r.v_in(-1.0, 1.0);
                if d.length_squared() > 1e-3 && d.length_squared() <= 1.0 {
                    break d.normalize();
                }
            };
            Ray::new(o, d, 0.0, f32::INFINITY)
        })
        .collect()
}

/// Time this thread has run, in seconds (from /proc/thread-self/schedstat):
/// on a loaded machine it leaves out the time other processes had the core.
fn cpu_time() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .map_or(0.0, |ns| ns as f64 * 1e-9)
}

/// Seconds of wall time and of this thread's CPU time that `f` takes.
fn timed(f: impl FnOnce()) -> (f64, f64) {
    let (t, c) = (Instant::now(), cpu_time());
    f();
    (t.elapsed().as_secs_f64(), cpu_time() - c)
}

fn build_rsa(text: &str, scene: &Scene) -> Box<dyn DynRsa> {
    let spec = spec::parse(Some(text), "bvh", &|_| None).unwrap();
    let entry = rsa::accel::find(&spec.name).unwrap();
    (entry.build)(scene, &spec.options).unwrap_or_else(|e| panic!("{text}: {e}"))
}

/// Times closest-hit (count off and on) and occlusion queries of `rays`
/// with each accel of `texts`, interleaved, after timing their builds.
fn bench(name: &str, scene: &Scene, rays: &[Ray], texts: &[String]) {
    let mut built = Vec::new();
    for text in texts {
        for threads in ["threads=1", ""] {
            let full = if threads.is_empty() {
                text.clone()
            } else if text.contains(':') {
                format!("{text},{threads}")
            } else {
                format!("{text}:{threads}")
            };
            let mut rsa = None;
            let (wall, cpu) = timed(|| rsa = Some(build_rsa(&full, scene)));
            let rsa = rsa.unwrap();
            eprintln!(
                "{name}: build [{}] {:.1} ms wall, {:.1} ms CPU of this thread",
                rsa.describe(),
                wall * 1e3,
                cpu * 1e3
            );
            if threads.is_empty() {
                eprintln!("{name}: {}", rsa.details());
                built.push(rsa);
            }
        }
    }
    let prims = scene.primitives();
    // Never time an answer that was not checked.
    let naive = build_rsa("naive", scene);
    for rsa in &built {
        for (i, r) in rays.iter().take(100).enumerate() {
            let mut c1 = Ctx::<NoCount>::new(prims, 1);
            let mut c2 = Ctx::<NoCount>::new(prims, 1);
            let (got, want) = (rsa.closest_fast(r, &mut c1), naive.closest_fast(r, &mut c2));
            assert!(
                same_answer(got, want),
                "{name} [{}] ray {i} {r:?}: {got:?} vs naive {want:?}",
                rsa.describe()
            );
        }
    }
    let n = rays.len() as f64;
    let rounds: usize = std::env::var("BVH_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    // Best of the rounds, by this thread's CPU time: other processes on
    // the machine only ever add time.
    let mut best = vec![[0.0f64; 3]; built.len()];
    for _ in 0..rounds {
        for (rsa, best) in built.iter().zip(best.iter_mut()) {
            let off = timed(|| {
                for r in rays {
                    let mut ctx = Ctx::<NoCount>::new(prims, 1);
                    std::hint::black_box(rsa.closest_fast(r, &mut ctx));
                }
            });
            let on = timed(|| {
                for r in rays {
                    let mut ctx = Ctx::<Counting>::new(prims, 1);
                    std::hint::black_box(rsa.closest_counted(r, &mut ctx));
                }
            });
            let any = timed(|| {
                for r in rays {
                    let mut ctx = Ctx::<NoCount>::new(prims, 1);
                    std::hint::black_box(rsa.occluded_fast(r, &mut ctx));
                }
            });
            for (b, t) in best.iter_mut().zip([off.1, on.1, any.1]) {
                *b = b.max(n / t / 1e6);
            }
        }
    }
    for (rsa, best) in built.iter().zip(&best) {
        let (mut tot, mut occ) = (Counting::default(), Counting::default());
        let mut hits = 0u64;
        for r in rays {
            let mut ctx = Ctx::<Counting>::new(prims, 1);
            hits += rsa.closest_counted(r, &mut ctx).is_some() as u64;
            tot.add(&ctx.inst);
            let mut ctx = Ctx::<Counting>::new(prims, 1);
            rsa.occluded_counted(r, &mut ctx);
            occ.add(&ctx.inst);
        }
        eprintln!(
            "{name} [{}]: best of {rounds}, Mrays/s by CPU time: closest {:.2} count off, {:.2} count on (off/on {:.3}); occluded {:.2}; r_SI {:.3}; closest N_TS {:.2} N_ETS {:.2} tests {:.2}; occluded N_TS {:.2} tests {:.2}",
            rsa.describe(),
            best[0],
            best[1],
            best[0] / best[1],
            best[2],
            hits as f64 / n,
            tot.steps() as f64 / n,
            tot.elementary() as f64 / n,
            tot.tests as f64 / n,
            occ.steps() as f64 / n,
            occ.tests as f64 / n,
        );
    }
}

#[test]
#[ignore]
fn speed() {
    let which = std::env::var("BVH_BENCH").unwrap_or_else(|_| "200k,1m,teapot".into());
    let texts: Vec<String> = std::env::var("BVH_ACCELS")
        .unwrap_or_else(|_| "bvh;embree".into())
        .split(';')
        .map(String::from)
        .collect();
    if which.contains("5k") {
        let s = bumpy_sphere(50);
        let rays = random_rays(&s, 500_000);
        eprintln!("bumpy sphere: {} triangles", s.len());
        bench("sphere5k", &s, &rays, &texts);
    }
    if which.contains("miss") {
        // Rays that miss every child of the root: the fixed cost of a query.
        let s = bumpy_sphere(50);
        let rays: Vec<Ray> = random_rays(&s, 500_000)
            .into_iter()
            .map(|r| {
                Ray::new(
                    r.org.normalize() * 3.0,
                    r.org.normalize(),
                    0.0,
                    f32::INFINITY,
                )
            })
            .collect();
        bench("miss", &s, &rays, &texts);
    }
    if which.contains("200k") {
        let s = bumpy_sphere(317);
        let rays = random_rays(&s, 500_000);
        eprintln!("bumpy sphere: {} triangles", s.len());
        bench("sphere200k", &s, &rays, &texts);
    }
    if which.contains("1m") {
        let s = bumpy_sphere(708);
        let rays = random_rays(&s, 500_000);
        eprintln!("bumpy sphere: {} triangles", s.len());
        bench("sphere1m", &s, &rays, &texts);
    }
    if which.contains("spd") {
        let only = std::env::var("BVH_SPD").unwrap_or_default();
        for name in common::TABLE1 {
            if !only.is_empty() && !only.split(',').any(|o| o == name) {
                continue;
            }
            let nff = rsa::spd::load::load(name).unwrap();
            let s = rsa::spd::load::to_scene(&nff).unwrap();
            let rays = rays_for(&s, 200_000);
            eprintln!("{name}: {} objects", s.len());
            bench(name, &s, &rays, &texts);
        }
    }
    if which.contains("teapot") {
        let nff = rsa::spd::generate::generate("teapot", 40).unwrap();
        let s = rsa::spd::load::to_scene(&nff).unwrap();
        let rays = rays_for(&s, 500_000);
        eprintln!("teapot40: {} objects", s.len());
        bench("teapot40", &s, &rays, &texts);
    }
}

/// Build times of the 1M-triangle sphere, one thread and all, with the
/// phases (cargo test --release --test bvh -- --ignored --nocapture build_speed).
#[test]
#[ignore]
fn build_speed() {
    let s = bumpy_sphere(708);
    let texts: Vec<String> = std::env::var("BVH_ACCELS")
        .unwrap_or_else(|_| "bvh:threads=1;bvh;embree:threads=1;embree".into())
        .split(';')
        .map(String::from)
        .collect();
    for round in 0..3 {
        for text in &texts {
            let mut rsa = None;
            let (wall, cpu) = timed(|| rsa = Some(build_rsa(text, &s)));
            let rsa = rsa.unwrap();
            eprintln!(
                "round {round} [{}]: {:.0} ms wall, {:.0} ms CPU of this thread; {}",
                rsa.describe(),
                wall * 1e3,
                cpu * 1e3,
                rsa.details()
                    .get("build_ms")
                    .map(|v| v.to_string())
                    .unwrap_or_default()
            );
        }
    }
}

/// Rays whose numbers lie far from 1 but well inside float range (an
/// origin at 1e19, a direction of length 1e-19, both) are answered as
/// naive answers them, by every kernel and width and by the kdtree and
/// the grid: the box tests' inverse directions and products must neither
/// overflow nor clamp a distance the ray reaches.
#[test]
fn extreme_rays_match_naive() {
    // A unit sphere at the origin and a triangle through it, each among
    // small spheres far enough off the axes for the rays to miss them,
    // so that the root is a node whose box test the ray must pass.
    let others: Vec<[f32; 4]> = (0..64)
        .map(|i| {
            let a = i as f32 * 0.7;
            [3.0 * a.cos(), 3.0 * a.sin(), (i % 7) as f32 - 3.0, 0.2]
        })
        .collect();
    let mut spheres = Scene::new();
    spheres.add_spheres(&[[0.0, 0.0, 0.0, 1.0]]).unwrap();
    spheres.add_spheres(&others).unwrap();
    let mut triangles = Scene::new();
    triangles
        .add_triangles(
            // Tilted, around the origin seen along every axis.
            &[[-0.8, -1.3, 0.3], [-0.6, 0.9, -1.4], [1.2, 0.6, 1.3]],
            &[[0, 1, 2]],
        )
        .unwrap();
    triangles.add_spheres(&others).unwrap();
    let mut rays = Vec::new();
    for far in [1e19f32, 1e30] {
        for len in [1.0f32, 1e-19, 1e-30] {
            if far / len > f32::MAX / 2.0 {
                // The distance, in units of the direction, is beyond
                // float range.
                continue;
            }
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                for sign in [1.0f32, -1.0] {
                    // From far away along one axis towards the origin, and
                    // slightly off the axis.
                    let o = axis * (-sign * far);
                    rays.push(Ray::new(o, axis * (sign * len), 0.0, f32::INFINITY));
                    let d = axis * sign + Vec3::new(0.1, -0.05, 0.02) / far;
                    rays.push(Ray::new(o, d * len, 0.0, f32::INFINITY));
                }
            }
            // Near the object, with a short direction.
            let o = Vec3::new(0.1, 0.2, -5.0);
            rays.push(Ray::new(o, Vec3::Z * len, 0.0, f32::INFINITY));
        }
    }
    let mut texts = vec!["kdtree".to_string(), "grid".to_string()];
    for k in kernels() {
        for width in [4, 8] {
            texts.push(format!("bvh:width={width},simd={}", k.name()));
        }
    }
    let mut wrong = Vec::new();
    for (scene, what) in [(&spheres, "unit sphere"), (&triangles, "triangle")] {
        let naive = accel(scene, "naive;count=off");
        let want: Vec<Option<Hit>> = rays.iter().map(|r| naive.closest(r).unwrap()).collect();
        for (ray, w) in rays.iter().zip(&want) {
            // The triangle test's products overflow at distances beyond
            // about 1e30, the sphere's do not.
            let reach = (ray.org.length() + 5.0) / ray.dir.length();
            if what == "unit sphere" || reach < 1e31 {
                assert_eq!(w.map(|h| h.id), Some(0), "{what}: naive on {ray:?}");
            }
        }
        for text in &texts {
            let a = accel(scene, text);
            for (i, (ray, want)) in rays.iter().zip(&want).enumerate() {
                let got = a.closest(ray).unwrap();
                let occluded = a.occluded(ray).unwrap();
                if !same_answer(got, *want) || occluded != want.is_some() {
                    wrong.push(format!(
                        "{what} [{text}]: ray {i} {ray:?}: {got:?} (occluded {occluded}), naive {want:?}"
                    ));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} wrong answers, among them:\n{}",
        wrong.len(),
        wrong[..wrong.len().min(12)].join("\n")
    );
}

/// A concave star (simple: it goes in as its triangles) and a bow tie
/// (not simple: tested whole), answered as naive answers them: the same
/// polygon, t, u, v and normal.
#[test]
fn polygons_in_pieces_answer_as_the_polygon() {
    let mut s = Scene::new();
    let star: Vec<[f32; 3]> = (0..24)
        .map(|i| {
            let a = i as f32 * std::f32::consts::TAU / 24.0;
            let r = if i % 2 == 0 { 4.0 } else { 1.5 };
            [r * a.cos(), r * a.sin(), 0.3 * r * a.cos()]
        })
        .collect();
    let star_id = s.add_polygon(&star).unwrap();
    let bow = [
        [6.0, 0.0, 1.0],
        [9.0, 3.0, 1.0],
        [9.0, 0.0, 1.0],
        [6.0, 3.0, 1.0],
    ];
    let bow_id = s.add_polygon(&bow).unwrap();
    let naive = accel(&s, "naive;count=off");
    let bvh = accel(&s, "bvh:threads=1");
    let details = bvh.output().details;
    assert_eq!(details["polygon_triangles"], 22, "{details}");
    let mut rng = Rng(7);
    let mut hits = [0usize; 2];
    for i in 0..20000 {
        let org = rng.v_in(-5.0, 10.0) + Vec3::new(0.0, 0.0, 8.0);
        let aim = if i % 2 == 0 {
            rng.v_in(-4.0, 4.0)
        } else {
            rng.v_in(5.5, 9.5) - Vec3::new(0.0, 6.0, 0.0)
        };
        let ray = Ray::new(
            org,
            aim.with_z(1.0 + 0.2 * rng.f()) - org,
            0.0,
            f32::INFINITY,
        );
        let (want, got) = (naive.closest(&ray).unwrap(), bvh.closest(&ray).unwrap());
        match (want, got) {
            (None, None) => {}
            (Some(w), Some(g)) => {
                assert_eq!(g.id, w.id, "ray {i}");
                assert!(close(g.t, w.t), "ray {i}: t {} against {}", g.t, w.t);
                assert!(
                    (g.u - w.u).abs() < 1e-4 && (g.v - w.v).abs() < 1e-4,
                    "ray {i}: {g:?} {w:?}"
                );
                assert_eq!(g.normal, w.normal, "ray {i}");
                hits[(w.id == bow_id) as usize] += 1;
                assert!(w.id == star_id || w.id == bow_id);
            }
            _ => panic!("ray {i} {ray:?}: bvh {got:?}, naive {want:?}"),
        }
        assert_eq!(
            bvh.occluded(&ray).unwrap(),
            naive.occluded(&ray).unwrap(),
            "ray {i}"
        );
    }
    assert!(hits[0] > 1000 && hits[1] > 1000, "{hits:?}");
}
