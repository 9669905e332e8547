//! The SAH kd-tree: the same answers as naive on the Table 1 scenes and on
//! random scenes made to stress split clipping (objects in split planes,
//! axis-parallel rays in them), small cases checked by hand, the counters'
//! invariants, the options, and `count=off`.
//!
//! `cargo test --test kdtree -- --ignored --nocapture` runs the bigger
//! comparisons and prints the build table (times, Sigma, depth).

use std::time::Instant;

use rsa::geometry::{Hit, Ray, Vec3};
use rsa::run::Accel;
use rsa::scene::Scene;

mod common;
use common::{height_field, rays_for, Rng, TABLE1};

fn no_env(_: &str) -> Option<String> {
    None
}

fn accel(scene: &Scene, spec: &str) -> Accel {
    Accel::build_with_env(scene, Some(spec), &no_env)
        .unwrap_or_else(|e| panic!("building {spec}: {e}"))
}

fn table1_scene(name: &str) -> Scene {
    let nff = rsa::spd::load::load(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    rsa::spd::load::to_scene(&nff).unwrap()
}

/// Distances equal within 1e-4, relative.
fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-4 * a.abs().max(b.abs())
}

/// The reference answers on `rays`: the closest hit and whether the ray
/// is blocked, from `naive`.
struct Reference<'a> {
    naive: &'a Accel,
    rays: &'a [Ray],
    answers: Vec<(Option<Hit>, bool)>,
}

impl<'a> Reference<'a> {
    fn new(naive: &'a Accel, rays: &'a [Ray]) -> Self {
        let answers = rays
            .iter()
            .map(|r| (naive.closest(r).unwrap(), naive.occluded(r).unwrap()))
            .collect();
        Reference {
            naive,
            rays,
            answers,
        }
    }

    /// The differences of `kd` (closest and any-hit queries), each printed
    /// with its ray.
    fn differences(&self, what: &str, kd: &Accel) -> usize {
        let mut bad = 0;
        for (i, (r, &(b, ob))) in self.rays.iter().zip(&self.answers).enumerate() {
            let a: Option<Hit> = kd.closest(r).unwrap();
            let same = match (a, b) {
                (None, None) => true,
                // The same object, or another at the same distance (a tie).
                (Some(x), Some(y)) => close(x.t, y.t),
                _ => false,
            };
            if !same {
                bad += 1;
                if bad <= 10 {
                    let prim = |h: Option<Hit>| h.map(|h| &self.naive.primitives()[h.id as usize]);
                    eprintln!(
                        "{what}: ray {i} {r:?}: kdtree {:?} {:?}, naive {:?} {:?}",
                        a.map(|h| (h.id, h.t)),
                        prim(a),
                        b.map(|h| (h.id, h.t)),
                        prim(b)
                    );
                }
            }
            let oa = kd.occluded(r).unwrap();
            if oa != ob {
                bad += 1;
                if bad <= 10 {
                    eprintln!("{what}: ray {i} {r:?}: occluded kdtree {oa}, naive {ob}");
                }
            }
        }
        bad
    }
}

/// The differences between `kd` and `naive` on `rays`.
fn differences(what: &str, kd: &Accel, naive: &Accel, rays: &[Ray]) -> usize {
    Reference::new(naive, rays).differences(what, kd)
}

/// The invariants of METHOD.md, and N_E = N_G + 1 of a binary tree.
fn check_invariants(what: &str, a: &Accel) {
    let o = a.output();
    assert_eq!(
        o.n_e,
        o.n_g + 1,
        "{what}: N_E {} != N_G {} + 1",
        o.n_e,
        o.n_g
    );
    common::assert_method_invariants(what, &o);
    if o.n_hits > 0 {
        assert!(o.r_itm >= 1.0, "{what}: r_ITM {} < 1", o.r_itm);
    }
}

// ---------------------------------------------------------------- scenes

/// Triangles (small, large, axis-aligned, coplanar), spheres, cones and
/// polygons (convex and concave, some in shared axis planes) in [0, 1]^3.
fn random_scene(seed: u64, n: usize) -> Scene {
    let mut rng = Rng(seed | 1);
    let mut s = Scene::new();
    let mut xyz: Vec<[f32; 3]> = Vec::new();
    let mut idx: Vec<[u32; 3]> = Vec::new();
    let tri = |a: Vec3, b: Vec3, c: Vec3, xyz: &mut Vec<[f32; 3]>, idx: &mut Vec<[u32; 3]>| {
        if (b - a).cross(c - a).length_squared() > 1e-12 {
            let i = xyz.len() as u32;
            xyz.extend([a.to_array(), b.to_array(), c.to_array()]);
            idx.push([i, i + 1, i + 2]);
        }
    };
    for i in 0..n {
        match i % 8 {
            // Small random triangles.
            0 | 1 => {
                let c = rng.v();
                let (a, b) = (rng.v() - 0.5, rng.v() - 0.5);
                tri(c, c + a * 0.2, c + b * 0.2, &mut xyz, &mut idx);
            }
            // Axis-aligned triangles on the grid: planar events.
            2 => {
                let (x, y, z) = (rng.g(), rng.g(), rng.g());
                let w = 0.125 + rng.g() * 0.25;
                let (a, b, c) = match i % 3 {
                    0 => (
                        Vec3::new(x, y, z),
                        Vec3::new(x + w, y, z),
                        Vec3::new(x, y + w, z),
                    ),
                    1 => (
                        Vec3::new(x, y, z),
                        Vec3::new(x, y + w, z),
                        Vec3::new(x, y, z + w),
                    ),
                    _ => (
                        Vec3::new(x, y, z),
                        Vec3::new(x + w, y, z),
                        Vec3::new(x, y, z + w),
                    ),
                };
                tri(a, b, c, &mut xyz, &mut idx);
            }
            // Large thin triangles across the scene: straddle many splits.
            3 => {
                let (a, b) = (rng.v(), rng.v());
                tri(a, b, a + (rng.v() - 0.5) * 0.05, &mut xyz, &mut idx);
            }
            4 => {
                let c = rng.v();
                s.add_spheres(&[[c.x, c.y, c.z, 0.01 + rng.f() * 0.05]])
                    .unwrap();
            }
            5 => {
                let b = rng.v();
                let a = b + (rng.v() - 0.5) * 0.3;
                s.add_cones(&[[
                    b.x,
                    b.y,
                    b.z,
                    0.01 + rng.f() * 0.03,
                    a.x,
                    a.y,
                    a.z,
                    rng.f() * 0.03,
                ]])
                .unwrap();
            }
            // Axis-aligned squares on the grid, many in the same plane.
            6 => {
                let (x, y) = (rng.g(), rng.g());
                let z = if rng.f() < 0.5 { 0.5 } else { rng.g() };
                let w = 0.125;
                s.add_polygon(&[[x, y, z], [x + w, y, z], [x + w, y + w, z], [x, y + w, z]])
                    .unwrap();
            }
            // A concave "L" polygon, tilted.
            _ => {
                let o = rng.v() * 0.8;
                let (u, w) = (Vec3::new(0.1, 0.0, 0.03), Vec3::new(0.0, 0.1, 0.05));
                let pts = [
                    o,
                    o + u * 2.0,
                    o + u * 2.0 + w,
                    o + u + w,
                    o + u + w * 2.0,
                    o + w * 2.0,
                ];
                let v: Vec<[f32; 3]> = pts.iter().map(|p| p.to_array()).collect();
                s.add_polygon(&v).unwrap();
            }
        }
    }
    s.add_triangles(&xyz, &idx).unwrap();
    s
}

/// Rays that stress the traversal: axis-parallel rays along grid planes,
/// rays with -0 and +0 components, rays starting on split planes and inside
/// the scene, short segments.
fn nasty_rays(n: usize) -> Vec<Ray> {
    let mut rng = Rng(0x5eed);
    let mut rays = Vec::with_capacity(n);
    for i in 0..n {
        let r = match i % 4 {
            0 => {
                // Along an axis, in grid planes.
                let axis = i / 4 % 3;
                let mut o = Vec3::new(rng.g(), rng.g(), rng.g());
                o[axis] = -0.5;
                let mut d = Vec3::ZERO;
                d[axis] = 1.0;
                if rng.f() < 0.5 {
                    o[axis] = 1.5;
                    d[axis] = -1.0;
                }
                // A zero of either sign on the other axes.
                let z = if rng.f() < 0.5 { -0.0 } else { 0.0 };
                d[(axis + 1) % 3] = z;
                Ray::new(o, d, 0.0, f32::INFINITY)
            }
            1 => {
                // From a grid point inside the scene, in a random direction.
                let o = Vec3::new(rng.g(), rng.g(), rng.g());
                Ray::new(o, rng.v() - 0.5, 1e-4, f32::INFINITY)
            }
            2 => {
                // In a grid plane, not parallel to an axis.
                let mut o = rng.v() * 2.0 - 0.5;
                let mut d = rng.v() - 0.5;
                let axis = i / 4 % 3;
                o[axis] = rng.g();
                d[axis] = 0.0;
                Ray::new(o, d, 0.0, f32::INFINITY)
            }
            _ => {
                // A short segment.
                let o = rng.v();
                Ray::new(o, rng.v() - 0.5, 0.0, rng.f() * 0.5)
            }
        };
        rays.push(r);
    }
    rays
}

// ---------------------------------------------------------------- answers

#[test]
fn same_answers_as_naive_on_table1_scenes() {
    let mut total = 0;
    for name in TABLE1 {
        let scene = table1_scene(name);
        let rays = rays_for(&scene, 300);
        let kd = accel(&scene, "kdtree");
        let naive = accel(&scene, "naive");
        total += differences(name, &kd, &naive, &rays);
        check_invariants(name, &kd);
    }
    assert_eq!(total, 0, "differences from naive (printed above)");
}

/// The queries of the SPD testing procedure (eye, shadow, reflection and
/// refraction rays, which start on surfaces) on a small image.
fn tp_rays(name: &str, scene: &Scene, size: u32) -> Vec<rsa::spd::tracer::TracedRay> {
    let nff = rsa::spd::load::load(name).unwrap();
    let grid = accel(scene, "grid");
    rsa::spd::tracer::ray_list(&nff, &grid, size)
}

/// Compare on a list of TP queries, each as its kind asks.
fn tp_differences(
    what: &str,
    kd: &Accel,
    naive: &Accel,
    rays: &[rsa::spd::tracer::TracedRay],
) -> usize {
    let mut bad = 0;
    for (i, q) in rays.iter().enumerate() {
        let r = &q.ray;
        let same = if q.kind.is_any_hit() {
            kd.occluded(r).unwrap() == naive.occluded(r).unwrap()
        } else {
            match (kd.closest(r).unwrap(), naive.closest(r).unwrap()) {
                (None, None) => true,
                (Some(x), Some(y)) => close(x.t, y.t),
                _ => false,
            }
        };
        if !same {
            bad += 1;
            if bad <= 10 {
                eprintln!(
                    "{what}: TP query {i} ({:?}) {r:?} differs from naive",
                    q.kind
                );
            }
        }
    }
    bad
}

#[test]
fn same_answers_as_naive_on_table1_testing_procedure() {
    let mut total = 0;
    for name in TABLE1 {
        let scene = table1_scene(name);
        let rays = tp_rays(name, &scene, 12);
        let kd = accel(&scene, "kdtree");
        let naive = accel(&scene, "naive");
        total += tp_differences(name, &kd, &naive, &rays);
    }
    assert_eq!(total, 0, "differences from naive (printed above)");
}

#[test]
fn same_answers_as_naive_on_random_scenes() {
    let mut total = 0;
    for (seed, n) in [(1u64, 50usize), (2, 400), (3, 2000)] {
        let scene = random_scene(seed, n);
        let mut rays = rays_for(&scene, 1500);
        rays.extend(nasty_rays(1500));
        let naive = accel(&scene, "naive");
        let reference = Reference::new(&naive, &rays);
        for spec in [
            "kdtree",
            "kdtree:mailbox=off",
            "kdtree:leaf_size=0,empty_bonus=0.5",
            "kdtree:c_it=20",
            "kdtree:max_depth=3",
            "kdtree:any_order=near",
            "kdtree:any_order=far",
            "kdtree:any_order=longer,mailbox=off",
        ] {
            let kd = accel(&scene, spec);
            total += reference.differences(&format!("random {seed}/{n} {spec}"), &kd);
            check_invariants(spec, &kd);
        }
    }
    assert_eq!(total, 0, "differences from naive (printed above)");
}

#[test]
fn count_off_gives_the_same_answers() {
    let scene = random_scene(7, 1000);
    let mut rays = rays_for(&scene, 2000);
    rays.extend(nasty_rays(1000));
    let on = accel(&scene, "kdtree");
    let off = accel(&scene, "kdtree;count=off");
    for r in &rays {
        assert_eq!(on.closest(r).unwrap(), off.closest(r).unwrap(), "{r:?}");
        assert_eq!(on.occluded(r).unwrap(), off.occluded(r).unwrap(), "{r:?}");
    }
    let o = off.output();
    assert!(!o.counting && o.n_ts.is_nan());
    assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), {
        let p = on.output();
        (p.n_g, p.n_e, p.n_ee, p.n_er)
    });
}

#[test]
fn mailbox_never_tests_more() {
    let scene = random_scene(11, 1500);
    let rays = rays_for(&scene, 3000);
    let off = accel(&scene, "kdtree:mailbox=off");
    let on = accel(&scene, "kdtree");
    for r in &rays {
        assert_eq!(off.closest(r).unwrap(), on.closest(r).unwrap(), "{r:?}");
    }
    let (a, b) = (off.output(), on.output());
    assert_eq!(a.n_ts, b.n_ts);
    assert!(b.n_it_succ + b.n_it_fail <= a.n_it_succ + a.n_it_fail);
    assert!(b.accel.contains("mailbox=on") && a.accel.contains("mailbox=off"));
}

// ---------------------------------------------------------------- by hand

fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
    Ray::new(Vec3::from(o), Vec3::from(d), 0.0, f32::INFINITY)
}

/// (steps, elementary, empty, successful tests, failed tests) of one query.
fn counts(a: &Accel, r: &Ray, closest: bool) -> [u64; 5] {
    let before = a.output();
    if closest {
        a.closest(r).unwrap();
    } else {
        a.occluded(r).unwrap();
    }
    let o = a.output();
    let sum = |o: &rsa::report::Output| {
        let q = &o.queries;
        [
            q.closest.steps + q.any.steps,
            q.closest.elementary + q.any.elementary,
            q.closest.empty + q.any.empty,
            o.n_it_succ,
            o.n_it_fail,
        ]
    };
    let (x, y) = (sum(&before), sum(&o));
    [0, 1, 2, 3, 4].map(|i| y[i] - x[i])
}

/// Two triangles in z = 0, x in [0, 1] and [3, 4]: the root box is
/// [0,4]x[0,1]x[0,0]. Splitting at x = 1 costs 1 + 1.5 (1/4 + 3/4) = 2.5 <
/// 3 = 1.5 * 2, and each child holds one object (leaf_size 1): one split,
/// two leaves, no empty leaf.
#[test]
fn two_separated_triangles_give_one_split_and_two_leaves() {
    let mut s = Scene::new();
    s.add_triangles(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [3.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [3.0, 1.0, 0.0],
        ],
        &[[0, 1, 2], [3, 4, 5]],
    )
    .unwrap();
    let a = accel(&s, "kdtree");
    let o = a.output();
    assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), (1, 2, 0, 2));
    let d = &o.details;
    assert_eq!(d["depth"], 1);
    // SAH cost: 1 * c_ts + (1/4 + 3/4) * 1.5.
    assert!((d["sah_cost"].as_f64().unwrap() - 2.5).abs() < 1e-9, "{d}");

    // Down onto the first triangle: the root, its leaf, one successful test.
    let down = ray([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]);
    assert_eq!(a.closest(&down).unwrap().map(|h| h.id), Some(0));
    assert_eq!(counts(&a, &down, true), [2, 1, 0, 1, 0]);
    // Down onto the second.
    let down1 = ray([3.25, 0.25, 1.0], [0.0, 0.0, -1.0]);
    assert_eq!(a.closest(&down1).unwrap().map(|h| h.id), Some(1));
    assert_eq!(counts(&a, &down1, true), [2, 1, 0, 1, 0]);
    // Down into the gap (x = 2): the right leaf only, whose test fails.
    let gap = ray([2.0, 0.5, 1.0], [0.0, 0.0, -1.0]);
    assert_eq!(a.closest(&gap).unwrap(), None);
    assert_eq!(counts(&a, &gap, true), [2, 1, 0, 0, 1]);
    // Across both boxes, above the plane, in x: the root box is flat in z,
    // so a ray at z = 0.5 misses it: one step (the root), no test.
    let over = ray([-1.0, 0.5, 0.5], [1.0, 0.0, 0.0]);
    assert_eq!(counts(&a, &over, true), [1, 0, 0, 0, 0]);
    // A slanted ray through both leaves, hitting the second triangle at
    // (3.25, 0.25, 0): visits the left leaf (its test fails), then the right.
    let slant = ray([0.25, 0.25, 1.0], [3.0, 0.0, -1.0]);
    assert_eq!(a.closest(&slant).unwrap().map(|h| h.id), Some(1));
    assert_eq!(counts(&a, &slant, true), [2, 1, 0, 1, 0]);
    // Any-hit: the same.
    assert!(a.occluded(&down).unwrap());
    assert_eq!(counts(&a, &down, false), [2, 1, 0, 1, 0]);
    check_invariants("two triangles", &a);
}

/// Two triangles facing along x: a small one (0) at x = 1 and a large
/// one (1) at x = 3. Every split between them costs the same, 1 + 1.5 *
/// (p_l + p_r) = 2.8 (a child of length L of the 2 x 1 x 1 root box has
/// area 4L + 2 of the box's 10), and the sweep keeps the first, in
/// triangle 0's plane: its flat leaf below, triangle 1's leaf above. A ray
/// along x at y = z = 0.4 misses triangle 0 and hits triangle 1, so an
/// any-hit query that takes triangle 0's leaf first makes one more step
/// and one failed test.
#[test]
fn the_any_hit_orders_take_the_children_as_they_say() {
    let mut s = Scene::new();
    s.add_triangles(
        &[
            [1.0, 0.0, 0.0],
            [1.0, 0.5, 0.0],
            [1.0, 0.0, 0.5],
            [3.0, 0.0, 0.0],
            [3.0, 1.0, 0.0],
            [3.0, 0.0, 1.0],
        ],
        &[[0, 1, 2], [3, 4, 5]],
    )
    .unwrap();
    let up = ray([0.0, 0.4, 0.4], [1.0, 0.0, 0.0]);
    let down = ray([4.0, 0.4, 0.4], [-1.0, 0.0, 0.0]);
    let (first, second) = ([2, 1, 0, 1, 0], [3, 2, 0, 1, 1]);
    // Near to far: triangle 0's leaf first going up, triangle 1's going
    // down. Farthest first: the other way. Longer first: the ray's
    // interval, x from 1 to 3, is cut at 1, so going up triangle 0's part
    // is empty and going down triangle 1's part is the whole: triangle 1's
    // leaf first both ways.
    for (order, want_up, want_down) in [
        ("near", second, first),
        ("far", first, second),
        ("longer", first, first),
    ] {
        let a = accel(&s, &format!("kdtree:any_order={order}"));
        let o = a.output();
        assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), (1, 2, 0, 2), "{order}");
        assert!((o.details["sah_cost"].as_f64().unwrap() - 2.8).abs() < 1e-9);
        assert!(a.occluded(&up).unwrap() && a.occluded(&down).unwrap());
        assert_eq!(counts(&a, &up, false), want_up, "{order}, up");
        assert_eq!(counts(&a, &down, false), want_down, "{order}, down");
        // A closest-hit query goes near to far whatever the option.
        assert_eq!(counts(&a, &up, true), second, "{order}, closest up");
        assert_eq!(counts(&a, &down, true), first, "{order}, closest down");
    }
}

#[test]
fn empty_scene() {
    let s = Scene::new();
    let a = accel(&s, "kdtree");
    let o = a.output();
    assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), (0, 1, 1, 0));
    let r = ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    assert_eq!(a.closest(&r).unwrap(), None);
    assert!(!a.occluded(&r).unwrap());
    // One step, into the empty root leaf; no test.
    assert_eq!(counts(&a, &r, true), [1, 1, 1, 0, 0]);
    // Every option in effect, defaults filled in (N = 0 gives depth 8).
    assert_eq!(
        a.output().accel,
        "kdtree:c_ts=1,c_it=1.5,empty_bonus=0.08,max_depth=8,leaf_size=1,mailbox=on,threads=1,any_order=longer"
    );
}

#[test]
fn one_polygon() {
    let mut s = Scene::new();
    s.add_polygon(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ])
    .unwrap();
    let a = accel(&s, "kdtree");
    let o = a.output();
    assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), (0, 1, 0, 1));
    let hit = a
        .closest(&ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]))
        .unwrap()
        .unwrap();
    assert_eq!((hit.id, hit.t), (0, 1.0));
    assert_eq!(
        a.closest(&ray([1.5, 0.5, 1.0], [0.0, 0.0, -1.0])).unwrap(),
        None
    );
    // Hit from below, and a ray whose segment ends before the polygon.
    assert!(a.occluded(&ray([0.5, 0.5, -1.0], [0.0, 0.0, 1.0])).unwrap());
    let short = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z, 0.0, 0.5);
    assert!(!a.occluded(&short).unwrap());
    assert_eq!(counts(&a, &short, false), [1, 1, 0, 0, 0]);
}

/// A leaf test stops the query only when the hit lies in the leaf: a big
/// triangle slanting across the split and a small one just past the split.
#[test]
fn hits_beyond_the_leaf_do_not_stop_the_query() {
    let mut s = Scene::new();
    // Triangle 0: a long sliver from x = 0 to x = 10, lying along the ray's
    // path but hit only near x = 8; triangles 1-2: small, at x = 1 and x = 5,
    // facing the ray (in x planes).
    let xyz = [
        [0.0, -1.0, -1.0],
        [10.0, -1.0, 1.0],
        [10.0, 1.0, 1.0],
        [1.0, -0.1, -0.1],
        [1.0, 0.1, -0.1],
        [1.0, 0.0, 0.1],
        [5.0, 0.3, 0.3],
        [5.0, 0.5, 0.3],
        [5.0, 0.4, 0.5],
    ];
    s.add_triangles(&xyz, &[[0, 1, 2], [3, 4, 5], [6, 7, 8]])
        .unwrap();
    let naive = accel(&s, "naive");
    let kd = accel(&s, "kdtree:leaf_size=0");
    let mut rays = rays_for(&s, 2000);
    rays.push(ray([-1.0, 0.4, 0.4], [1.0, 0.0, 0.0]));
    rays.push(ray([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]));
    assert_eq!(differences("sliver", &kd, &naive, &rays), 0);
}

// ---------------------------------------------------------------- options

#[test]
fn options_are_parsed_and_described() {
    let s = random_scene(5, 200);
    let e = Accel::build_with_env(&s, Some("kdtree:depth=3"), &no_env)
        .err()
        .expect("unknown option accepted");
    for k in [
        "c_ts",
        "c_it",
        "empty_bonus",
        "max_depth",
        "leaf_size",
        "mailbox",
        "threads",
        "any_order",
    ] {
        assert!(e.message.contains(k), "{}", e.message);
    }
    assert!(e.message.contains("'depth'"), "{}", e.message);
    for bad in [
        "kdtree:c_ts=0",
        "kdtree:c_it=-1",
        "kdtree:c_it=nan",
        "kdtree:empty_bonus=1",
        "kdtree:empty_bonus=-0.1",
        "kdtree:max_depth=61",
        "kdtree:max_depth=2.5",
        "kdtree:leaf_size=-1",
        "kdtree:mailbox=maybe",
        "kdtree:threads=-2",
        "kdtree:any_order=first",
    ] {
        assert!(
            Accel::build_with_env(&s, Some(bad), &no_env).is_err(),
            "{bad} accepted"
        );
    }
    let a = accel(
        &s,
        "kdtree:c_ts=2,c_it=3,empty_bonus=0,max_depth=5,leaf_size=4,mailbox=off,threads=3,any_order=far",
    );
    assert_eq!(
        a.output().accel,
        "kdtree:c_ts=2,c_it=3,empty_bonus=0,max_depth=5,leaf_size=4,mailbox=off,threads=3,any_order=far"
    );
    assert!(a.output().details["depth"].as_u64().unwrap() <= 5);
    // The default depth follows the scene: round(8 + 1.3 log2 N).
    let n = s.len() as f64;
    let d = (8.0 + 1.3 * n.log2()).round() as u64;
    assert!(accel(&s, "kdtree")
        .output()
        .accel
        .contains(&format!("max_depth={d},")));
    // max_depth=0: the root is the one leaf, holding everything.
    let o = accel(&s, "kdtree:max_depth=0").output();
    assert_eq!((o.n_g, o.n_e, o.n_er), (0, 1, s.len() as u64));
    // A leaf size above N: the same.
    let o = accel(&s, "kdtree:leaf_size=100000").output();
    assert_eq!((o.n_g, o.n_e, o.n_er), (0, 1, s.len() as u64));
}

/// A parallel build makes the very same tree: same Sigma, same SAH cost,
/// same counts on the same rays.
#[test]
fn threads_do_not_change_the_tree() {
    let s = random_scene(21, 8000);
    let rays = rays_for(&s, 3000);
    let one = accel(&s, "kdtree");
    let two = accel(&s, "kdtree:threads=2");
    for r in &rays {
        assert_eq!(one.closest(r).unwrap(), two.closest(r).unwrap());
    }
    let (a, b) = (one.output(), two.output());
    assert_eq!(
        (a.n_g, a.n_e, a.n_ee, a.n_er),
        (b.n_g, b.n_e, b.n_ee, b.n_er)
    );
    assert_eq!(a.details["sah_cost"], b.details["sah_cost"]);
    assert_eq!(
        (a.n_ts, a.n_it_succ, a.n_it_fail),
        (b.n_ts, b.n_it_succ, b.n_it_fail)
    );
    assert!(
        a.n_er as usize > 16384,
        "the scene must be big enough to build in parallel"
    );
}

#[test]
fn details_report_the_tree() {
    let s = random_scene(9, 500);
    let o = accel(&s, "kdtree").output();
    let d = &o.details;
    assert!(d["sah_cost"].as_f64().unwrap() > 0.0, "{d}");
    assert!(
        d["sah_cost"].as_f64().unwrap() < 1.5 * s.len() as f64,
        "{d}"
    );
    assert_eq!(d["leaves"]["count"].as_u64(), Some(o.n_e));
    assert_eq!(d["leaves"]["empty"].as_u64(), Some(o.n_ee));
    assert_eq!(d["references"].as_u64(), Some(o.n_er));
    assert_eq!(d["interior_nodes"].as_u64(), Some(o.n_g));
    assert!(d["depth"].as_u64().unwrap() >= 1);
}

// ---------------------------------------------------------------- bigger runs

#[test]
#[ignore]
fn same_answers_as_naive_on_table1_scenes_many_rays() {
    let mut total = 0;
    for name in TABLE1 {
        let scene = table1_scene(name);
        let rays = rays_for(&scene, 20_000);
        let naive = accel(&scene, "naive");
        let reference = Reference::new(&naive, &rays);
        for spec in ["kdtree", "kdtree:mailbox=off,leaf_size=0"] {
            let kd = accel(&scene, spec);
            total += reference.differences(&format!("{name} {spec}"), &kd);
        }
    }
    assert_eq!(total, 0);
}

#[test]
#[ignore]
fn same_answers_as_naive_on_many_random_scenes() {
    let mut total = 0;
    for seed in 100..130u64 {
        let n = 50 + (seed as usize * 397) % 3000;
        let scene = random_scene(seed, n);
        let mut rays = rays_for(&scene, 3000);
        rays.extend(nasty_rays(3000));
        let naive = accel(&scene, "naive");
        let kd = accel(&scene, "kdtree");
        total += differences(&format!("random {seed}/{n}"), &kd, &naive, &rays);
    }
    assert_eq!(total, 0);
}

/// This thread's time on a CPU, in ns (`/proc/thread-self/schedstat`; the
/// wall clock where there is none): the machine is shared, and time spent
/// descheduled is not ours.
fn cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse().ok())
        .unwrap_or_else(|| {
            use std::sync::OnceLock;
            static START: OnceLock<Instant> = OnceLock::new();
            START.get_or_init(Instant::now).elapsed().as_nanos() as u64
        })
}

/// The names in `var`, space separated, or `default`.
fn env_names(var: &str, default: &[&str]) -> Vec<String> {
    std::env::var(var)
        .map(|v| v.split(' ').map(String::from).collect())
        .unwrap_or_else(|_| default.iter().map(|s| s.to_string()).collect())
}

/// `var` as a number, or `default`.
fn env_num<T: std::str::FromStr>(var: &str, default: T) -> T {
    std::env::var(var)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// `KD_SPEC`: the kd-tree with its options.
fn kd_spec() -> String {
    std::env::var("KD_SPEC").unwrap_or_else(|_| "kdtree".into())
}

/// `spec` and each of `others` on `scene`, uncounted, to be timed.
fn uncounted(scene: &Scene, spec: &str, others: &[String]) -> Vec<Accel> {
    std::iter::once(spec)
        .chain(others.iter().map(String::as_str))
        .map(|s| accel(scene, &format!("{s};count=off")))
        .collect()
}

/// The CPU time per query of each of `timed`, the best of five
/// interleaved rounds (the machine is shared: the least disturbed round
/// counts), each `reps` runs of `pass` over `n` queries.
fn best_ns(timed: &[Accel], reps: usize, n: usize, pass: impl Fn(&Accel)) -> Vec<f64> {
    let mut best = vec![f64::INFINITY; timed.len()];
    for _ in 0..5 {
        for (a, b) in timed.iter().zip(best.iter_mut()) {
            let t = cpu_ns();
            for _ in 0..reps {
                pass(a);
            }
            *b = b.min((cpu_ns() - t) as f64 / (reps * n) as f64);
        }
    }
    best
}

/// One query of the testing procedure, answered as its kind asks.
fn answer(a: &Accel, q: &rsa::spd::tracer::TracedRay) {
    if q.kind.is_any_hit() {
        std::hint::black_box(a.occluded(&q.ray).unwrap());
    } else {
        std::hint::black_box(a.closest(&q.ray).unwrap());
    }
}

/// The geometric mean of each column of times over the scenes.
struct GeoMeans {
    log_sum: Vec<f64>,
    rows: usize,
}

impl GeoMeans {
    fn new(columns: usize) -> GeoMeans {
        GeoMeans {
            log_sum: vec![0.0; columns],
            rows: 0,
        }
    }

    fn add(&mut self, row: &[f64]) {
        for (l, t) in self.log_sum.iter_mut().zip(row) {
            *l += t.ln();
        }
        self.rows += 1;
    }

    /// The means, as whole numbers.
    fn text(&self) -> String {
        let n = self.rows as f64;
        self.log_sum
            .iter()
            .map(|l| format!("{:.0}", (l / n).exp()))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The build table of the report: build time, Sigma, depth, SAH cost and
/// the counters of 50k random rays per scene, and the time per ray beside
/// other RSAs' (`KD_VS="grid embree:geometry=user"`; `KD_SPEC` for the
/// kd-tree's options): the best of five interleaved rounds of CPU time,
/// since the machine is shared.
#[test]
#[ignore]
fn table1_build_report() {
    let spec = kd_spec();
    let others = env_names("KD_VS", &["grid"]);
    println!(
        "{spec}; ns per closest-hit query (count=off) of: kdtree {}",
        others.join(", ")
    );
    println!(
        "{:<10} {:>6} {:>8} {:>7} {:>7} {:>7} {:>7} {:>5} {:>7} {:>8} {:>6} {:>6} {:>6} {:>6}  ns/ray",
        "scene",
        "N_OBJ",
        "T_B[ms]",
        "N_G",
        "N_E",
        "N_EE",
        "N_ER",
        "depth",
        "lim d/b",
        "SAH",
        "r_ITM",
        "N_TS",
        "N_ETS",
        "N_EETS"
    );
    let mut means = GeoMeans::new(others.len() + 1);
    for name in TABLE1 {
        let scene = table1_scene(name);
        let rays = rays_for(&scene, 50_000);
        // The best of three builds (the shortest is the least disturbed).
        let mut t_b = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            drop(accel(&scene, &spec));
            t_b = t_b.min(t.elapsed().as_secs_f64() * 1e3);
        }
        let kd = accel(&scene, &spec);
        for r in &rays {
            kd.closest(r).unwrap();
        }
        let o = kd.output();
        let timed = uncounted(&scene, &spec, &others);
        // Each measure shoots the rays 20 times (a million queries), so the
        // clock's tick (4 ms) is well under 1% of it.
        let best = best_ns(&timed, 20, rays.len(), |a| {
            for r in &rays {
                std::hint::black_box(a.closest(r).unwrap());
            }
        });
        println!(
            "{:<10} {:>6} {:>8.1} {:>7} {:>7} {:>7} {:>7} {:>5} {:>7} {:>8.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {}",
            name,
            o.n_obj,
            t_b,
            o.n_g,
            o.n_e,
            o.n_ee,
            o.n_er,
            o.details["depth"],
            format!(
                "{}/{}",
                o.details["leaves"]["depth_limited"], o.details["leaves"]["budget_limited"]
            ),
            o.details["sah_cost"].as_f64().unwrap(),
            o.r_itm,
            o.n_ts,
            o.n_ets,
            o.n_eets,
            best.iter().map(|t| format!("{t:>6.0}")).collect::<Vec<_>>().join(" ")
        );
        means.add(&best);
    }
    println!("geometric mean of ns/ray: {}", means.text());
}

/// A mesh of about a million triangles (a bumpy, folded sheet): the build
/// time, and a check against naive on a few rays.
#[test]
#[ignore]
fn million_triangle_mesh() {
    let s = height_field(708); // 2 (n - 1)^2 triangles
    let t = Instant::now();
    let all = accel(&s, "kdtree:threads=0");
    let t_all = t.elapsed().as_secs_f64();
    drop(all);
    let t = Instant::now();
    let kd = accel(&s, "kdtree");
    let t_b = t.elapsed().as_secs_f64();
    let o = kd.output();
    println!(
        "{} triangles: build {t_b:.2} s (one thread), {t_all:.2} s (every core), N_G {} N_E {} N_EE {} N_ER {}, details {}",
        s.len(),
        o.n_g,
        o.n_e,
        o.n_ee,
        o.n_er,
        o.details
    );
    let rays = rays_for(&s, 200_000);
    let t = Instant::now();
    for r in &rays {
        std::hint::black_box(kd.closest(r).unwrap());
    }
    println!(
        "{:.0} ns per closest-hit query (counted)",
        t.elapsed().as_secs_f64() * 1e9 / rays.len() as f64
    );
    let naive = accel(&s, "naive");
    assert_eq!(differences("mesh", &kd, &naive, &rays[..20]), 0);
}

/// A profiling workload: `KD_SCENE` (default teapot12), `KD_SPEC`,
/// closest-hit queries of random rays, uncounted.
#[test]
#[ignore]
fn profile_workload() {
    let name = std::env::var("KD_SCENE").unwrap_or_else(|_| "teapot12".into());
    let spec = kd_spec();
    let scene = table1_scene(&name);
    let rays = rays_for(&scene, 100_000);
    let a = accel(&scene, &format!("{spec};count=off"));
    if std::env::var("KD_TP").is_ok() {
        // The testing procedure's queries instead.
        let tp = tp_rays(&name, &scene, 128);
        let reps = 2_000_000 / tp.len() + 1;
        let t = cpu_ns();
        for _ in 0..reps {
            for q in &tp {
                answer(&a, q);
            }
        }
        let per = (cpu_ns() - t) as f64 / (reps * tp.len()) as f64;
        println!("{name} {spec}: {per:.0} ns/TP query");
        return;
    }
    let t = cpu_ns();
    for _ in 0..20 {
        for r in &rays {
            std::hint::black_box(a.closest(r).unwrap());
        }
    }
    println!(
        "{name} {spec}: {:.0} ns/ray",
        (cpu_ns() - t) as f64 / (20.0 * rays.len() as f64)
    );
}

/// The SPD testing procedure's queries (image side `KD_SIZE`, default 128)
/// on the ten scenes, timed as `table1_build_report` does, against the RSAs
/// of `KD_VS` (default `embree`).
#[test]
#[ignore]
fn table1_testing_procedure_times() {
    let size: u32 = env_num("KD_SIZE", 128);
    let spec = kd_spec();
    let others = env_names("KD_VS", &["embree"]);
    println!(
        "TP queries at {size}x{size}; ns per query of: {spec} {}",
        others.join(", ")
    );
    let mut means = GeoMeans::new(others.len() + 1);
    let scenes = env_names("KD_SCENES", &TABLE1);
    for name in &scenes {
        let scene = table1_scene(name);
        let rays = tp_rays(name, &scene, size);
        let timed = uncounted(&scene, &spec, &others);
        let reps = (1_000_000 / rays.len()).max(1);
        let best = best_ns(&timed, reps, rays.len(), |a| {
            for q in &rays {
                answer(a, q);
            }
        });
        println!(
            "{:<10} {:>8} queries {}",
            name,
            rays.len(),
            best.iter()
                .map(|t| format!("{t:>6.0}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
        means.add(&best);
    }
    println!("geometric mean of ns/query: {}", means.text());
}

/// The counters of the testing procedure's queries (`KD_SCENES`, `KD_SPEC`,
/// `KD_SIZE`), for the report.
#[test]
#[ignore]
fn table1_testing_procedure_counters() {
    let size: u32 = env_num("KD_SIZE", 128);
    let spec = kd_spec();
    let scenes = env_names("KD_SCENES", &TABLE1);
    println!("{spec}, TP queries at {size}x{size}");
    println!(
        "{:<10} {:>8} {:>6} {:>6} {:>6} {:>7} {:>6} {:>6}",
        "scene", "queries", "r_SI", "r_ITM", "N_TS", "N_ETS", "N_EETS", "tests"
    );
    for name in &scenes {
        let scene = table1_scene(name);
        let rays = tp_rays(name, &scene, size);
        let a = accel(&scene, &spec);
        for q in &rays {
            answer(&a, q);
        }
        let o = a.output();
        println!(
            "{:<10} {:>8} {:>6.3} {:>6.2} {:>6.2} {:>7.2} {:>6.2} {:>6.2}",
            name,
            o.n_rays,
            o.r_si,
            o.r_itm,
            o.n_ts,
            o.n_ets,
            o.n_eets,
            (o.n_it_succ + o.n_it_fail) as f64 / o.n_rays as f64
        );
    }
}

/// The bench's largest case: the SPD teapot as a triangle mesh of about
/// `KD_TRIS` (default a million) triangles, with its camera's rays and
/// random rays from inside (half of them any-hit), timed against
/// `KD_VS` (default `embree`) as `table1_build_report` does.
#[test]
#[ignore]
fn teapot_mesh_times() {
    let tris: u64 = env_num("KD_TRIS", 1_000_000);
    let others = env_names("KD_VS", &["embree"]);
    let n = *rsa::bench::sweep::sizes(tris, tris, 1).last().unwrap();
    let (scene, view) = rsa::bench::sweep::mesh(n).unwrap();
    let list =
        rsa::bench::rays::RayList::camera_and_random(view.as_ref(), scene.bounds(), 200_000, 1)
            .unwrap();
    let mut specs = vec![kd_spec()];
    specs.extend(others);
    let mut timed = Vec::new();
    for s in &specs {
        let (t, c) = (Instant::now(), cpu_ns());
        let a = accel(&scene, &format!("{s};count=off"));
        println!(
            "{s}: build {:.2} s ({:.2} s on this thread's CPU)",
            t.elapsed().as_secs_f64(),
            (cpu_ns() - c) as f64 * 1e-9
        );
        timed.push(a);
    }
    let counted = accel(&scene, &specs[0]);
    for q in &list.queries {
        if q.any {
            counted.occluded(&q.ray).unwrap();
        } else {
            counted.closest(&q.ray).unwrap();
        }
    }
    let o = counted.output();
    println!(
        "{} triangles: N_G {} N_E {} N_EE {} N_ER {}, depth {}, limited {}/{}, \
         SAH {:.1}; per query: N_TS {:.2} N_ETS {:.2} N_EETS {:.2} tests {:.2}",
        scene.len(),
        o.n_g,
        o.n_e,
        o.n_ee,
        o.n_er,
        o.details["depth"],
        o.details["leaves"]["depth_limited"],
        o.details["leaves"]["budget_limited"],
        o.details["sah_cost"].as_f64().unwrap(),
        o.n_ts,
        o.n_ets,
        o.n_eets,
        (o.n_it_succ + o.n_it_fail) as f64 / o.n_rays as f64
    );
    let best = best_ns(&timed, 3, list.queries.len(), |a| {
        for q in &list.queries {
            if q.any {
                std::hint::black_box(a.occluded(&q.ray).unwrap());
            } else {
                std::hint::black_box(a.closest(&q.ray).unwrap());
            }
        }
    });
    for (s, b) in specs.iter().zip(&best) {
        println!("{s}: {b:.0} ns per query");
    }
}
