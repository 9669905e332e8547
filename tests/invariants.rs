//! The counters' invariants of METHOD.md on every Table 1 scene, for every
//! RSA that counts: N_EE <= N_E, N_ER >= N_OBJ, N_ETS <= N_TS,
//! N_EETS <= N_ETS, r_ITM >= 1.

use rsa::run::Accel;

mod common;

#[test]
fn invariants_hold_on_every_scene() {
    for name in common::TABLE1 {
        let nff = rsa::spd::load::load(name).unwrap();
        let scene = rsa::spd::load::to_scene(&nff).unwrap();
        let rays = common::rays_for(&scene, 4000);
        for accel_name in rsa::accel::names() {
            if accel_name == "embree" {
                continue;
            }
            let accel = Accel::build(&scene, Some(accel_name)).unwrap();
            for (i, r) in rays.iter().enumerate() {
                if i % 2 == 0 {
                    accel.closest(r).unwrap();
                } else {
                    accel.occluded(r).unwrap();
                }
            }
            let o = accel.output();
            let what = format!("{name} / {}", o.accel);
            assert_eq!(o.n_obj, scene.len() as u64, "{what}");
            common::assert_method_invariants(&what, &o);
            assert!(o.n_hits > 0, "{what}: no ray hit");
            assert!(o.r_itm >= 1.0, "{what}: r_ITM {} < 1", o.r_itm);
            assert_eq!(o.n_rays, rays.len() as u64, "{what}");
            assert!(o.r_si > 0.0 && o.r_si <= 1.0, "{what}");
            assert_eq!(o.n_it_succ + o.n_it_fail, {
                let q = o.queries;
                q.closest.succ + q.closest.fail + q.any.succ + q.any.fail
            });
        }
    }
}

/// Zero-area triangles (a point, collinear slivers, two equal vertices,
/// some axis-aligned so that their boxes are flat or a point) with both
/// triangle tests: every RSA builds, places them nowhere, never hits them,
/// and otherwise answers as naive does, on a scene of only such triangles
/// and on a plane mesh whose real triangles share their vertices and edges.
#[test]
fn zero_area_triangles_are_placed_nowhere_and_never_hit() {
    use rsa::geometry::{Ray, Vec3};
    use rsa::scene::{Scene, TriangleTest};
    let zero_tris: Vec<[[f32; 3]; 3]> = vec![
        [[0.5, 0.5, 0.0]; 3],
        [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 2.0, 0.0]],
        [[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 2.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
        [[0.1, 0.2, 0.3], [0.1, 0.2, 0.3], [0.7, 0.9, -0.2]],
        [[0.0, 2.0, 0.0], [0.25, 2.0, 0.0], [2.0, 2.0, 0.0]],
    ];
    // A 2 x 2 plane at z = 0 cut into 8 triangles on the same vertices.
    let mut plane = Vec::new();
    for j in 0..2 {
        for i in 0..2 {
            let (x, y) = (i as f32, j as f32);
            let c = |dx: f32, dy: f32| [x + dx, y + dy, 0.0];
            plane.push([c(0.0, 0.0), c(1.0, 0.0), c(1.0, 1.0)]);
            plane.push([c(0.0, 0.0), c(1.0, 1.0), c(0.0, 1.0)]);
        }
    }
    // Rays onto every vertex and edge midpoint of the zero-area ones, from
    // both sides and slanted, and along their lines.
    let mut rays = Vec::new();
    for t in &zero_tris {
        let mut points: Vec<Vec3> = t.iter().map(|&p| Vec3::from(p)).collect();
        points.push((points[0] + points[1]) * 0.5);
        points.push((points[1] + points[2]) * 0.5);
        for p in points {
            for d in [
                Vec3::Z,
                -Vec3::Z,
                Vec3::X,
                Vec3::Y,
                Vec3::new(0.3, -0.2, 1.0),
                Vec3::new(-0.1, 0.4, -1.0),
            ] {
                rays.push(Ray::new(p - d * 2.0, d, 0.0, 10.0));
            }
        }
        let (a, b) = (Vec3::from(t[0]), Vec3::from(t[2]));
        if a != b {
            rays.push(Ray::new(a - (b - a), b - a, 0.0, 10.0));
        }
    }
    for test in [TriangleTest::Watertight, TriangleTest::Embree] {
        for with_plane in [false, true] {
            let mut tris = zero_tris.clone();
            if with_plane {
                tris.extend(&plane);
            }
            let xyz: Vec<[f32; 3]> = tris.iter().flatten().copied().collect();
            let idx: Vec<[u32; 3]> = (0..tris.len() as u32)
                .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
                .collect();
            let mut scene = Scene::new();
            assert_eq!(scene.add_triangles_tested(&xyz, &idx, test).unwrap(), 0);
            assert_eq!(scene.len(), tris.len());
            assert_eq!(scene.degenerate_count(), zero_tris.len() as u64);
            let naive = Accel::build(&scene, Some("naive")).unwrap();
            let want: Vec<_> = rays.iter().map(|r| naive.closest(r).unwrap()).collect();
            for accel_name in rsa::accel::names() {
                let what = format!("{accel_name} {test:?} plane {with_plane}");
                let accel = Accel::build(&scene, Some(accel_name)).unwrap();
                for (i, (r, w)) in rays.iter().zip(&want).enumerate() {
                    let h = accel.closest(r).unwrap();
                    if let Some(h) = &h {
                        assert!(
                            h.id as usize >= zero_tris.len(),
                            "{what}: ray {i} hit zero-area triangle {}",
                            h.id
                        );
                    }
                    // Embree's triangles may take a ray through a vertex on
                    // the plane's outline that the library's tests leave
                    // (tests/against_embree.rs compares them at edges).
                    if accel_name == "embree" {
                        continue;
                    }
                    assert_eq!(h.is_some(), w.is_some(), "{what}: ray {i}");
                    if let (Some(h), Some(w)) = (h, w) {
                        assert!((h.t - w.t).abs() <= 1e-6, "{what}: ray {i}");
                    }
                    assert_eq!(accel.occluded(r).unwrap(), w.is_some(), "{what}: ray {i}");
                }
                let o = accel.output();
                assert_eq!(o.n_degenerate, zero_tris.len() as u64, "{what}");
                if accel_name != "embree" {
                    common::assert_method_invariants(&what, &o);
                }
                if !with_plane {
                    assert_eq!(o.n_hits, 0, "{what}");
                }
            }
        }
    }
}
