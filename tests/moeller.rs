//! Triangles with Embree's test (`TriangleTest::Embree`, the Embree 3
//! shim's) answer as Debian's Embree does, bit for bit, on the rays where
//! rounding decides: rays aimed exactly at the vertices and at points of
//! the edges of a mesh, beside random ones. Every RSA is built over the
//! same triangles and compared with Embree itself (librsa's `embree` RSA
//! with `robust=off`, so that Embree uses its Möller-Trumbore kernel):
//! the same triangle, or one at the same distance within a few ulps (a
//! tie at a shared vertex or edge, which each structure breaks by the
//! order it tests in), and when the triangle is the same, the same bits
//! of t, u, v and the normal.
//!
//! One difference is Embree's, not the test's: its traversal (without
//! `RTC_SCENE_FLAG_ROBUST`) may cull the box of a triangle that a ray
//! touches only at a vertex or edge on the box's boundary, so the ray
//! leaks through to what lies behind. Each such ray is confirmed by
//! Embree itself (the triangle alone in a scene of its own, where Embree
//! hits it with the same bits as here), counted, and bounded. The
//! library's watertight test on the same rays is counted beside, to show
//! what the choice changes.

mod common;
#[path = "common/embree_install.rs"]
mod embree_install;

use rsa::geometry::{Hit, Ray, Vec3};
use rsa::run::Accel;
use rsa::scene::{Scene, TriangleTest};

use common::Rng;

/// A bumpy sphere of `n` x `2n` quads, split into triangles.
fn mesh(n: u32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut xyz = Vec::new();
    for i in 0..=n {
        for j in 0..2 * n {
            let th = std::f32::consts::PI * i as f32 / n as f32;
            let ph = std::f32::consts::PI * j as f32 / n as f32;
            let r = 1.0 + 0.05 * (7.0 * th).sin() * (5.0 * ph).cos();
            xyz.push([
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ]);
        }
    }
    let at = |i: u32, j: u32| i * 2 * n + j % (2 * n);
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..2 * n {
            let (a, b, c, d) = (at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
            // The poles' rows collapse: skip the zero-area halves there.
            if i > 0 {
                tris.push([a, b, d]);
            }
            if i + 1 < n {
                tris.push([a, d, c]);
            }
        }
    }
    (xyz, tris)
}

/// Rays from outside the mesh at its vertices, at points of its edges
/// (the float midpoint and points a few ulps off it) and in random
/// directions; each with tmax infinite.
fn rays(xyz: &[[f32; 3]], tris: &[[u32; 3]], rng: &mut Rng) -> Vec<Ray> {
    let mut out = Vec::new();
    let from = |rng: &mut Rng| {
        let d = (rng.v() - Vec3::splat(0.5)).normalize_or_zero();
        d * 3.0 + Vec3::splat(1e-3)
    };
    for p in xyz.iter().step_by(3) {
        let o = from(rng);
        out.push(Ray::new(o, Vec3::from(*p) - o, 0.0, f32::INFINITY));
    }
    for t in tris.iter().step_by(2) {
        let (a, b) = (
            Vec3::from(xyz[t[0] as usize]),
            Vec3::from(xyz[t[1] as usize]),
        );
        let o = from(rng);
        let m = (a + b) * 0.5;
        for k in [0, 1, -1, 3] {
            let target = Vec3::new(f32::from_bits((m.x.to_bits() as i32 + k) as u32), m.y, m.z);
            out.push(Ray::new(o, target - o, 0.0, f32::INFINITY));
        }
    }
    for _ in 0..4000 {
        let o = from(rng);
        let d = rng.v() - Vec3::splat(0.5) - o * 0.3;
        out.push(Ray::new(o, d, 0.0, f32::INFINITY));
    }
    out
}

fn scene(xyz: &[[f32; 3]], tris: &[[u32; 3]], test: TriangleTest) -> Scene {
    let mut s = Scene::new();
    s.add_triangles_tested(xyz, tris, test).unwrap();
    s
}

/// Embree's answer (as bits) for `ray` against triangle `tri` alone.
fn alone(xyz: &[[f32; 3]], tri: [u32; 3], ray: &Ray) -> Option<[u32; 6]> {
    let v = tri.map(|k| xyz[k as usize]);
    let s = scene(&v, &[[0, 1, 2]], TriangleTest::Embree);
    let e = Accel::build(&s, Some("embree:robust=off")).unwrap();
    e.closest(ray).unwrap().map(|h| bits(&h))
}

/// A tie: two triangles hit at the same distance but for a few ulps.
fn tie(a: &Hit, b: &Hit) -> bool {
    (a.t - b.t).abs() <= 4.0 * f32::EPSILON * a.t.abs().max(b.t.abs())
}

fn bits(h: &Hit) -> [u32; 6] {
    [h.t, h.u, h.v, h.normal.x, h.normal.y, h.normal.z].map(|x| (x + 0.0).to_bits())
}

#[test]
fn embrees_test_gives_embrees_answers_bit_for_bit_on_edge_and_vertex_rays() {
    let test = "embrees_test_gives_embrees_answers_bit_for_bit_on_edge_and_vertex_rays";
    if !embree_install::require(test) {
        return;
    }
    let (xyz, tris) = mesh(24);
    let rays = rays(&xyz, &tris, &mut Rng(0x9e37_79b9_7f4a_7c15));
    let moeller = scene(&xyz, &tris, TriangleTest::Embree);
    let embree = Accel::build(&moeller, Some("embree:robust=off")).unwrap();
    let want: Vec<Option<Hit>> = rays.iter().map(|r| embree.closest(r).unwrap()).collect();
    let blocked: Vec<bool> = rays.iter().map(|r| embree.occluded(r).unwrap()).collect();
    let hits = want.iter().filter(|h| h.is_some()).count();
    assert!(hits > rays.len() / 2, "{hits} hits of {}", rays.len());

    // The registry's RSAs, and every kernel and width of bvh (its packed
    // test of four lanes and its lane-by-lane one must agree bit for bit).
    let names = rsa::accel::names()
        .into_iter()
        .filter(|n| *n != "embree")
        .map(String::from)
        .chain(["avx2", "sse2", "scalar"].map(|k| format!("bvh:simd={k}")))
        .chain(["bvh:width=4".to_string()]);
    for name in names {
        let name = name.as_str();
        if name.contains("simd=avx2") && !std::is_x86_feature_detected!("avx2") {
            continue;
        }
        let accel = Accel::build(&moeller, Some(name)).unwrap();
        let (mut ties, mut leaks, mut wrong) = (0, 0, Vec::new());
        let mut leaked = vec![false; rays.len()];
        for (i, r) in rays.iter().enumerate() {
            let got = accel.closest(r).unwrap();
            match (&got, &want[i]) {
                (None, None) => {}
                (Some(g), Some(w)) if g.id == w.id => {
                    if bits(g) != bits(w) {
                        wrong.push(format!("ray {i} {r:?}: bits {g:?} vs Embree {w:?}"));
                    }
                }
                (Some(g), Some(w)) if tie(g, w) => ties += 1,
                (Some(g), w)
                    if w.is_none_or(|w| w.t > g.t)
                        && alone(&xyz, tris[g.id as usize], r) == Some(bits(g)) =>
                {
                    leaks += 1;
                    // An any-hit query may leak the same way.
                    leaked[i] = true;
                }
                _ => wrong.push(format!("ray {i} {r:?}: {got:?} vs Embree {:?}", want[i])),
            }
            if accel.occluded(r).unwrap() != blocked[i] && !leaked[i] {
                wrong.push(format!("ray {i} {r:?}: occluded differs"));
            }
        }
        println!(
            "{test}: {name}: {} rays, {hits} hits, {ties} ties, {leaks} leaks through Embree's traversal, {} differences",
            rays.len(),
            wrong.len()
        );
        assert!(wrong.is_empty(), "{name}:\n{}", wrong.join("\n"));
        assert!(leaks * 500 <= rays.len(), "{name}: {leaks} leaks");
    }

    // The library's own (watertight) test on the same rays, for the record.
    let watertight =
        Accel::build(&scene(&xyz, &tris, TriangleTest::Watertight), Some("bvh")).unwrap();
    let apart = rays
        .iter()
        .zip(&want)
        .filter(|(r, w)| {
            let g = watertight.closest(r).unwrap();
            match (&g, w) {
                (None, None) => false,
                (Some(g), Some(w)) => g.id != w.id && !tie(g, w),
                _ => true,
            }
        })
        .count();
    println!("{test}: the watertight test answers {apart} of these rays otherwise than Embree");
}

/// What Embree's test costs bvh against its own: 200,000 random rays at a
/// 159,200-triangle mesh, both trees built once, shot in 9 interleaved
/// rounds; prints the median ratio of throughputs and its spread (a
/// measurement, not a timed assertion). Run with
/// `cargo test --release --test moeller -- --ignored --nocapture speed`.
#[test]
#[ignore]
fn speed_of_embrees_test_in_bvh() {
    let (xyz, tris) = mesh(200);
    let mut rng = Rng(12345);
    let rays: Vec<Ray> = (0..200_000)
        .map(|_| {
            let o = (rng.v() - Vec3::splat(0.5)).normalize_or_zero() * 3.0;
            Ray::new(o, rng.v() - Vec3::splat(0.5) - o * 0.3, 0.0, f32::INFINITY)
        })
        .collect();
    let build = |test| Accel::build(&scene(&xyz, &tris, test), Some("bvh")).unwrap();
    let (embree, watertight) = (build(TriangleTest::Embree), build(TriangleTest::Watertight));
    let rate = |a: &Accel| {
        let t0 = std::time::Instant::now();
        let hits = rays
            .iter()
            .filter(|r| a.closest(r).unwrap().is_some())
            .count();
        (rays.len() as f64 / t0.elapsed().as_secs_f64() / 1e6, hits)
    };
    let mut ratios = Vec::new();
    for _ in 0..9 {
        let ((e, he), (w, hw)) = (rate(&embree), rate(&watertight));
        assert_eq!(he, hw, "both tests hit the same number of rays here");
        ratios.push(e / w);
    }
    ratios.sort_by(f64::total_cmp);
    println!(
        "bvh, {} triangles: Embree's test / watertight throughput, median {:.2} ({:.2}-{:.2}) over 9 rounds",
        tris.len(),
        ratios[4],
        ratios[0],
        ratios[8]
    );
}
