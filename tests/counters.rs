//! The counters of the computation model: exact counts on small
//! hand-computed cases, and exactness when several threads shoot at once.

use rsa::geometry::{Ray, Vec3};
use rsa::run::Accel;
use rsa::scene::Scene;

mod common;
use common::rays_for;

/// Two spheres of radius 0.25 at (0.5, 0.5, 0.5) and (1.5, 1.5, 1.5): the
/// scene box is [0.25, 1.75]^3, so a 2 x 2 x 2 grid has cells of 0.75 and
/// each sphere lies in one corner cell: (0,0,0) and (1,1,1).
fn two_spheres() -> Scene {
    let mut s = Scene::new();
    s.add_spheres(&[[0.5, 0.5, 0.5, 0.25], [1.5, 1.5, 1.5, 0.25]])
        .unwrap();
    s
}

fn ray(o: [f32; 3], d: [f32; 3]) -> Ray {
    Ray::new(Vec3::from(o), Vec3::from(d), 0.0, f32::INFINITY)
}

struct Case {
    ray: Ray,
    closest: bool,
    hit: Option<u32>,
    /// Grid counts: steps, elementary, empty, successful tests, failed tests.
    grid: [u64; 5],
}

fn cases() -> Vec<Case> {
    vec![
        // Up through cell (0,0,0): hits sphere 0 inside the first cell.
        Case {
            ray: ray([0.5, 0.5, -1.0], [0.0, 0.0, 1.0]),
            closest: true,
            hit: Some(0),
            grid: [2, 1, 0, 1, 0],
        },
        // Along x at y = z = 1.5: empty cell (0,1,1), then sphere 1.
        Case {
            ray: ray([-1.0, 1.5, 1.5], [1.0, 0.0, 0.0]),
            closest: true,
            hit: Some(1),
            grid: [3, 2, 1, 1, 0],
        },
        // Along x at y = 0.5, z = 1.5: two empty cells, no test.
        Case {
            ray: ray([-1.0, 0.5, 1.5], [1.0, 0.0, 0.0]),
            closest: true,
            hit: None,
            grid: [3, 2, 2, 0, 0],
        },
        // Through cell (0,0,0) past sphere 0 (0.283 from its centre), then
        // the empty cell (1,0,0).
        Case {
            ray: ray([-1.0, 0.3, 0.3], [1.0, 0.0, 0.0]),
            closest: true,
            hit: None,
            grid: [3, 2, 1, 0, 1],
        },
        // The diagonal: hits sphere 0 in the first cell.
        Case {
            ray: ray([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
            closest: true,
            hit: Some(0),
            grid: [2, 1, 0, 1, 0],
        },
        // Any-hit query stopped before the grid: only the grid node.
        Case {
            ray: Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z, 0.0, 1.0),
            closest: false,
            hit: None,
            grid: [1, 0, 0, 0, 0],
        },
        // Any-hit query along x at y = z = 1.5: stops at sphere 1.
        Case {
            ray: ray([-1.0, 1.5, 1.5], [1.0, 0.0, 0.0]),
            closest: false,
            hit: Some(1),
            grid: [3, 2, 1, 1, 0],
        },
    ]
}

fn shoot(accel: &Accel, c: &Case) -> Option<u32> {
    if c.closest {
        accel.closest(&c.ray).unwrap().map(|h| h.id)
    } else {
        accel
            .occluded(&c.ray)
            .unwrap()
            .then_some(c.hit.unwrap_or(u32::MAX))
    }
}

#[test]
fn grid_2x2x2_counts_by_hand() {
    let scene = two_spheres();
    for mailbox in ["on", "off"] {
        let spec = format!("grid:dims=2x2x2,mailbox={mailbox}");
        let mut sum = [0u64; 5];
        let mut hits = 0;
        let all = cases();
        for (i, c) in all.iter().enumerate() {
            // One accel per case, so each case's counts stand alone.
            let accel = Accel::build(&scene, Some(&spec)).unwrap();
            assert_eq!(shoot(&accel, c), c.hit, "case {i}");
            let o = accel.output();
            let got = [
                o.queries.closest.steps + o.queries.any.steps,
                o.queries.closest.elementary + o.queries.any.elementary,
                o.queries.closest.empty + o.queries.any.empty,
                o.n_it_succ,
                o.n_it_fail,
            ];
            assert_eq!(
                got, c.grid,
                "case {i} ({spec}): steps, elementary, empty, succ, fail"
            );
            for (total, n) in sum.iter_mut().zip(c.grid) {
                *total += n;
            }
            hits += c.hit.is_some() as u64;
        }
        // All cases through one accel: the totals and the per-query
        // averages of the report.
        let accel = Accel::build(&scene, Some(&spec)).unwrap();
        for c in &all {
            shoot(&accel, c);
        }
        let o = accel.output();
        let n = all.len() as f64;
        assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), (1, 8, 6, 2));
        assert_eq!(o.n_rays, all.len() as u64);
        assert_eq!(o.n_hits, hits);
        assert_eq!(o.n_ts, sum[0] as f64 / n);
        assert_eq!(o.n_ets, sum[1] as f64 / n);
        assert_eq!(o.n_eets, sum[2] as f64 / n);
        assert_eq!(o.r_itm, (sum[3] + sum[4]) as f64 / hits as f64);
        assert_eq!(o.r_si, hits as f64 / n);
        assert_eq!(o.queries.any.queries, 2);
        assert_eq!(o.queries.any.hits, 1);
    }
}

#[test]
fn naive_counts_by_hand() {
    let scene = two_spheres();
    let accel = Accel::build(&scene, Some("naive")).unwrap();
    let all = cases();
    for c in &all {
        assert_eq!(shoot(&accel, c), c.hit);
    }
    let o = accel.output();
    assert_eq!((o.n_g, o.n_e, o.n_ee, o.n_er), (0, 1, 0, 2));
    // Every query: one step into the one node; closest queries test both
    // spheres; the any-hit query that hits stops at sphere 1 (its second
    // test); the one that stops before the spheres tests both and misses.
    assert_eq!(o.n_ts, 1.0);
    assert_eq!(o.n_ets, 1.0);
    assert_eq!(o.n_eets, 0.0);
    assert_eq!(o.n_it_succ, 4);
    assert_eq!(o.n_it_succ + o.n_it_fail, 14);
}

#[test]
fn k_repeats_do_not_change_the_counts() {
    let scene = two_spheres();
    let one = Accel::build(&scene, Some("grid:dims=2x2x2")).unwrap();
    let three = Accel::build(&scene, Some("grid:dims=2x2x2;k=3")).unwrap();
    for c in cases() {
        assert_eq!(shoot(&one, &c), shoot(&three, &c));
    }
    let (a, b) = (one.output(), three.output());
    assert_eq!(b.k, 3);
    assert_eq!(
        (a.n_it_succ, a.n_it_fail, a.n_ts.to_bits()),
        (b.n_it_succ, b.n_it_fail, b.n_ts.to_bits())
    );
}

#[test]
fn counting_off_leaves_delta_out() {
    let scene = two_spheres();
    let accel = Accel::build(&scene, Some("grid;count=off")).unwrap();
    for c in cases() {
        assert_eq!(shoot(&accel, &c), c.hit);
    }
    let o = accel.output();
    assert!(o.r_itm.is_nan() && o.n_ts.is_nan() && o.n_ets.is_nan() && o.n_eets.is_nan());
    assert_eq!(o.n_rays, cases().len() as u64);
    assert_eq!((o.n_g, o.n_e), (1, o.n_e));
}

#[test]
fn invalid_queries_are_counted_apart() {
    let scene = two_spheres();
    let accel = Accel::build(&scene, Some("grid")).unwrap();
    let bad = [
        Ray::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::X, 0.0, 1.0),
        Ray::new(Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0), 0.0, 1.0),
        Ray::new(Vec3::ZERO, Vec3::X, 2.0, 1.0),
        Ray::new(Vec3::ZERO, Vec3::ZERO, 0.0, 1.0),
        Ray::new(Vec3::ZERO, Vec3::X, f32::NAN, 1.0),
    ];
    for r in &bad {
        assert!(accel.closest(r).is_err());
        assert!(accel.occluded(r).is_err());
    }
    let o = accel.output();
    assert_eq!(o.n_invalid, 2 * bad.len() as u64);
    assert_eq!(o.n_rays, 0);
}

#[test]
fn two_threads_count_exactly_what_one_does() {
    let mut scene = two_spheres();
    let tris: Vec<[f32; 3]> = (0..60)
        .map(|i| {
            let a = i as f32 * 0.37;
            [a.sin() + 1.0, a.cos() + 1.0, (i % 7) as f32 * 0.2]
        })
        .collect();
    let idx: Vec<[u32; 3]> = (0..58).map(|i| [i, i + 1, i + 2]).collect();
    scene.add_triangles(&tris, &idx).unwrap();
    let rays = rays_for(&scene, 20_000);
    for spec in ["naive", "grid", "grid:mailbox=off"] {
        let one = Accel::build(&scene, Some(spec)).unwrap();
        for (i, r) in rays.iter().enumerate() {
            if i % 3 == 0 {
                one.occluded(r).unwrap();
            } else {
                one.closest(r).unwrap();
            }
        }
        let two = Accel::build(&scene, Some(spec)).unwrap();
        std::thread::scope(|s| {
            for part in 0..2 {
                let (two, rays) = (&two, &rays);
                s.spawn(move || {
                    for (i, r) in rays.iter().enumerate().filter(|(i, _)| i % 2 == part) {
                        if i % 3 == 0 {
                            two.occluded(r).unwrap();
                        } else {
                            two.closest(r).unwrap();
                        }
                    }
                });
            }
        });
        let (a, b) = (one.output(), two.output());
        assert_eq!(a.queries.closest, b.queries.closest, "{spec}");
        assert_eq!(a.queries.any, b.queries.any, "{spec}");
        assert_eq!((a.n_it_succ, a.n_it_fail), (b.n_it_succ, b.n_it_fail));
        assert!(a.n_hits > 1000, "{spec}: the rays must hit something");
    }
}
