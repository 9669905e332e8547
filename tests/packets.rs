//! Packets of coherent rays in the bvh (`Rsa::closest_packet` and
//! `Rsa::occluded_packet`, taken by a batch through `Accel::closest_n` and
//! `Accel::occluded_n` when counting is off): the same answers as one ray
//! at a time, bit for bit, on the SPD scenes, meshes,
//! rays through shared edges and vertices, and polygons; and the packet
//! path is taken where it should be and declined where it should not.

mod common;

use rsa::accel::bvh::Simd;
use rsa::accel::{DynRsa, PACKET};
use rsa::geometry::{Hit, Ray, Vec3};
use rsa::run::{spec, Accel};
use rsa::scene::Scene;
use rsa::stats::{Ctx, NoCount};

use common::{bumpy_sphere, grid_triangles, height_field, Rng};

/// The kernels that have a packet path, of those this CPU has; when it has
/// none, the test that asks is skipped and says so.
fn packet_kernels() -> Vec<Simd> {
    let kernels: Vec<Simd> = [Simd::Avx512, Simd::Avx2]
        .into_iter()
        .filter(|k| k.available())
        .collect();
    if kernels.is_empty() {
        eprintln!("skipped: this CPU has neither AVX2 nor AVX-512, which the packets need");
    }
    kernels
}

fn build_rsa(text: &str, scene: &Scene) -> Box<dyn DynRsa> {
    let spec = spec::parse(Some(text), "bvh", &|_| None).unwrap();
    let entry = rsa::accel::find(&spec.name).unwrap();
    (entry.build)(scene, &spec.options).unwrap_or_else(|e| panic!("{text}: {e}"))
}

fn bits(h: Option<Hit>) -> Option<(u32, u32, u32, u32, [u32; 3])> {
    h.map(|h| {
        (
            h.id,
            h.t.to_bits(),
            h.u.to_bits(),
            h.v.to_bits(),
            h.normal.to_array().map(f32::to_bits),
        )
    })
}

/// Rays from one eye through a grid of `side` x `side` points across the
/// scene's box, row by row: a camera's rays.
fn camera(scene: &Scene, side: usize) -> Vec<Ray> {
    let b = scene.bounds();
    let d = b.extent().max_element();
    let eye = b.center() + Vec3::new(0.7, 0.5, 0.85) * d * 1.4;
    let mut rays = Vec::new();
    for j in 0..side {
        for i in 0..side {
            let (x, y) = (
                (i as f32 + 0.5) / side as f32,
                (j as f32 + 0.5) / side as f32,
            );
            let target = b.lo + Vec3::new(x, y, 1.0 - x) * b.extent();
            rays.push(Ray::new(eye, target - eye, 0.0, f32::INFINITY));
        }
    }
    rays
}

/// Random rays inside the box, grouped by the signs of their directions
/// so that most packets go one way.
fn random_by_octant(scene: &Scene, n: usize, seed: u64) -> Vec<Ray> {
    let b = scene.bounds();
    let mut r = Rng(seed);
    let mut rays: Vec<Ray> = (0..n)
        .map(|_| {
            let o = b.lo + Vec3::new(r.f(), r.f(), r.f()) * b.extent();
            let d = r.v_in(-1.0, 1.0);
            let tmax = if r.f() < 0.3 {
                0.2 * b.extent().length()
            } else {
                f32::INFINITY
            };
            Ray::new(o, d, 1e-5, tmax)
        })
        .filter(|ray| ray.dir.length_squared() > 1e-6)
        .collect();
    rays.sort_by_key(|ray| {
        (ray.dir.x < 0.0) as u8 | ((ray.dir.y < 0.0) as u8) << 1 | ((ray.dir.z < 0.0) as u8) << 2
    });
    rays
}

/// Packets of `rays` (in order, `PACKET` at a time) against single rays:
/// the answers are the same, bit for bit, or (two objects at exactly the
/// same distance) at the same distance. Returns how many packets the
/// path took.
fn check(rsa: &dyn DynRsa, scene: &Scene, rays: &[Ray], what: &str) -> usize {
    let prims = scene.primitives();
    let mut taken = 0;
    for (p, part) in rays.chunks(PACKET).enumerate() {
        let mut out = vec![None; part.len()];
        if !rsa.closest_packet(part, &mut out) {
            assert!(
                out.iter().all(Option::is_none),
                "[{what}] declined, yet wrote"
            );
            continue;
        }
        taken += 1;
        let mut blocked = vec![false; part.len()];
        assert!(
            rsa.occluded_packet(part, &mut blocked),
            "[{what}] any hit declined"
        );
        for (i, (ray, got)) in part.iter().zip(&out).enumerate() {
            let mut ctx = Ctx::<NoCount>::new(prims, 1);
            assert_eq!(
                blocked[i],
                rsa.occluded_fast(ray, &mut ctx),
                "[{what}] packet {p} ray {i} {ray:?}: occluded"
            );
            let want = rsa.closest_fast(ray, &mut ctx);
            let tie = matches!((got, want), (Some(g), Some(w)) if g.t == w.t);
            assert!(
                bits(*got) == bits(want) || tie,
                "[{what}] packet {p} ray {i} {ray:?}: {got:?} vs one ray {want:?}"
            );
        }
    }
    taken
}

/// A tilted grid of `n` x `n` cells, two triangles each.
fn tilted_grid(n: u32) -> (Scene, Vec<[f32; 3]>) {
    let mut xyz = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 * 0.1, j as f32 * 0.1);
            xyz.push([x, y, 0.3 * x + 0.2 * y]);
        }
    }
    let mut s = Scene::new();
    s.add_triangles(&xyz, &grid_triangles(n)).unwrap();
    (s, xyz)
}

#[test]
fn packets_answer_as_single_rays_on_meshes_and_edges() {
    let kernels = packet_kernels();
    if kernels.is_empty() {
        return;
    }
    let (grid, xyz) = tilted_grid(16);
    // Rays from one point towards every vertex and every edge's middle:
    // the double-precision decision of an edge, inside packets.
    let o = Vec3::new(-0.3, -0.2, 3.0);
    let mut edge_rays = Vec::new();
    for (k, v) in xyz.iter().enumerate() {
        let v = Vec3::from(*v);
        edge_rays.push(Ray::new(o, v - o, 0.0, f32::INFINITY));
        if let Some(w) = xyz.get(k + 1) {
            let m = (v + Vec3::from(*w)) * 0.5;
            edge_rays.push(Ray::new(o, m - o, 0.0, f32::INFINITY));
        }
    }
    let scenes: Vec<(&str, Scene, Vec<Ray>)> = vec![
        ("sphere", bumpy_sphere(60), Vec::new()),
        ("height field", height_field(80), Vec::new()),
        ("tilted grid", grid, edge_rays),
    ];
    for k in &kernels {
        for (name, scene, extra) in &scenes {
            let text = format!("bvh:simd={}", k.name());
            let rsa = build_rsa(&text, scene);
            assert_eq!(rsa.details()["packets"], true, "[{name}] {text}");
            let mut rays = camera(scene, 96);
            rays.extend(random_by_octant(scene, 4000, 0x5EED));
            rays.extend(extra.iter().copied());
            let taken = check(&*rsa, scene, &rays, &format!("{name}, {text}"));
            assert!(
                taken * PACKET * 2 >= rays.len(),
                "[{name}] only {taken} packets taken of {} rays",
                rays.len()
            );
        }
    }
}

#[test]
fn packets_answer_as_single_rays_on_the_spd_scenes() {
    let kernels = packet_kernels();
    if kernels.is_empty() {
        return;
    }
    for name in common::TABLE1 {
        let nff = rsa::spd::load::load(name).unwrap();
        let scene = rsa::spd::load::to_scene(&nff).unwrap();
        for k in &kernels {
            let text = format!("bvh:simd={}", k.name());
            let rsa = build_rsa(&text, &scene);
            let mut rays = camera(&scene, 64);
            rays.extend(random_by_octant(&scene, 2000, 0xFEED));
            let taken = check(&*rsa, &scene, &rays, &format!("{name}, {text}"));
            // Triangles and polygons only (mount6, sombrero2, teapot12,
            // tetra6, gears4) take packets; spheres and cones do not.
            let plain = scene.primitives().iter().all(|p| {
                matches!(
                    p,
                    rsa::geometry::Primitive::Triangle(_) | rsa::geometry::Primitive::Polygon(_)
                )
            });
            assert_eq!(rsa.details()["packets"] == true, plain, "[{name}]");
            assert_eq!(taken > 0, plain, "[{name}] {taken} packets");
        }
    }
}

#[test]
fn a_batch_takes_packets_only_without_counting_and_answers_alike() {
    let scene = bumpy_sphere(50);
    let mut rays = camera(&scene, 64);
    // Invalid rays in the middle of a packet and at the end.
    rays[100].dir = Vec3::ZERO;
    rays[4000].org.x = f32::NAN;
    for text in ["bvh;count=off", "bvh", "bvh;count=off;k=3"] {
        let a = Accel::build_with_env(&scene, Some(text), &|_| None).unwrap();
        let mut hits = vec![Hit::none(); rays.len()];
        let err = a.closest_n(&rays, &mut hits).unwrap_err();
        assert!(err.to_string().contains("ray 100 of"), "[{text}] {err}");
        for (i, (ray, got)) in rays.iter().zip(&hits).enumerate() {
            let want = if ray.is_valid() {
                a.closest(ray).unwrap().unwrap_or_else(Hit::none)
            } else {
                Hit::none()
            };
            assert_eq!(bits(Some(*got)), bits(Some(want)), "[{text}] ray {i}");
        }
        let mut blocked = vec![true; rays.len()];
        let err = a.occluded_n(&rays, &mut blocked).unwrap_err();
        assert!(err.to_string().contains("ray 100 of"), "[{text}] {err}");
        for (i, (ray, &got)) in rays.iter().zip(&blocked).enumerate() {
            let want = ray.is_valid() && a.occluded(ray).unwrap();
            assert_eq!(got, want, "[{text}] ray {i} occluded");
        }
        let o = a.output();
        assert_eq!(
            o.n_invalid, 4,
            "[{text}] the batches' two invalid rays, twice"
        );
    }
}

#[test]
fn packets_decline_what_they_cannot_take() {
    if packet_kernels().is_empty() {
        return;
    }
    let scene = bumpy_sphere(30);
    // Rays that go opposite ways on one axis form no packet.
    let mut rays = camera(&scene, 6);
    rays[3].dir.x = -rays[3].dir.x;
    let rsa = build_rsa("bvh", &scene);
    let mut out = vec![None; PACKET];
    assert!(!rsa.closest_packet(&rays[..PACKET], &mut out));
    assert!(rsa.closest_packet(&rays[4..4 + PACKET], &mut out));
    // Too many rays, none, the 4-wide tree, the scalar kernel, a scene
    // with spheres: no packets.
    let mut many = vec![None; PACKET + 1];
    assert!(!rsa.closest_packet(&camera(&scene, 5)[..PACKET + 1], &mut many));
    assert!(!rsa.closest_packet(&[], &mut []));
    for text in [
        "bvh:width=4",
        "bvh:simd=scalar",
        "bvh:simd=sse2",
        "bvh:packets=off",
    ] {
        let r = build_rsa(text, &scene);
        assert!(!r.closest_packet(&rays[4..4 + PACKET], &mut out), "{text}");
    }
    let mut balls = Scene::new();
    balls.add_spheres(&[[0.0, 0.0, 0.0, 1.0]]).unwrap();
    balls
        .add_triangles(
            &[[2.0, 0.0, 0.0], [3.0, 0.0, 0.0], [2.0, 1.0, 0.0]],
            &[[0, 1, 2]],
        )
        .unwrap();
    let r = build_rsa("bvh", &balls);
    assert_eq!(r.details()["packets"], false);
    assert!(!r.closest_packet(&camera(&balls, 4), &mut out));
}

#[test]
fn rays_in_no_order_take_packets_where_they_can() {
    // Shuffled camera rays: packets form only by chance, and answer alike.
    if packet_kernels().is_empty() {
        return;
    }
    let scene = height_field(40);
    let mut rays = camera(&scene, 48);
    let mut r = Rng(7);
    for i in (1..rays.len()).rev() {
        let j = (r.f() * (i + 1) as f32) as usize % (i + 1);
        rays.swap(i, j);
    }
    let rsa = build_rsa("bvh", &scene);
    check(&*rsa, &scene, &rays, "shuffled");
}
