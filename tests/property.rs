//! Property test: random scenes of mixed primitives (triangles with the
//! library's test and with Embree's, spheres, convex and concave polygons,
//! cones) and random rays; every RSA of the
//! registry (Embree aside, which has its own comparison) gives the answers
//! of the naive RSA: the same object or a tie at the same distance, the
//! distance within 1e-4 relative, and the same occlusion answers.

use proptest::prelude::*;
use rsa::geometry::{Hit, Ray, Vec3};
use rsa::run::Accel;
use rsa::scene::{Scene, TriangleTest};

/// One primitive, from coordinates in [0, 8]^3.
#[derive(Debug, Clone)]
enum Prim {
    Triangle([[f32; 3]; 3]),
    /// A triangle tested as Embree tests it (the Embree 3 shim's).
    EmbreeTriangle([[f32; 3]; 3]),
    Sphere([f32; 3], f32),
    /// A star polygon in a plane z = const: concave when `inner < 1`.
    Star([f32; 3], f32, f32, u32),
    Cone([f32; 3], f32, [f32; 3], f32),
}

fn p3() -> impl Strategy<Value = [f32; 3]> {
    [0.0f32..8.0, 0.0f32..8.0, 0.0f32..8.0]
}

fn prim() -> impl Strategy<Value = Prim> {
    prop_oneof![
        4 => [p3(), p3(), p3()].prop_map(Prim::Triangle),
        2 => [p3(), p3(), p3()].prop_map(Prim::EmbreeTriangle),
        2 => (p3(), 0.05f32..1.5).prop_map(|(c, r)| Prim::Sphere(c, r)),
        1 => (p3(), 0.2f32..2.0, 0.3f32..1.0, 3u32..9)
            .prop_map(|(c, r, inner, n)| Prim::Star(c, r, inner, n)),
        1 => (p3(), 0.05f32..0.8, p3(), 0.0f32..0.8)
            .prop_map(|(b, rb, a, ra)| Prim::Cone(b, rb, a, ra)),
    ]
}

fn scene_of(prims: &[Prim]) -> Scene {
    let mut s = Scene::new();
    for p in prims {
        // Invalid random primitives (zero area, coincident cone ends) are
        // refused by the scene, which is the behaviour under test elsewhere.
        let _ = match p {
            Prim::Triangle(v) => s.add_triangles(v, &[[0, 1, 2]]),
            Prim::EmbreeTriangle(v) => {
                s.add_triangles_tested(v, &[[0, 1, 2]], TriangleTest::Embree)
            }
            Prim::Sphere(c, r) => s.add_spheres(&[[c[0], c[1], c[2], *r]]),
            Prim::Star(c, r, inner, n) => {
                let k = 2 * n;
                let v: Vec<[f32; 3]> = (0..k)
                    .map(|i| {
                        let a = i as f32 * std::f32::consts::TAU / k as f32;
                        let rr = if i % 2 == 0 { *r } else { r * inner };
                        [c[0] + rr * a.cos(), c[1] + rr * a.sin(), c[2]]
                    })
                    .collect();
                s.add_polygon(&v)
            }
            Prim::Cone(b, rb, a, ra) => {
                s.add_cones(&[[b[0], b[1], b[2], *rb, a[0], a[1], a[2], *ra]])
            }
        };
    }
    s
}

fn ray() -> impl Strategy<Value = (Ray, bool)> {
    (
        [-2.0f32..10.0, -2.0f32..10.0, -2.0f32..10.0],
        [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0],
        prop_oneof![Just(f32::INFINITY), 0.5f32..20.0],
        any::<bool>(),
    )
        .prop_filter("a direction", |(_, d, _, _)| Vec3::from(*d).length() > 1e-3)
        .prop_map(|(o, d, tmax, closest)| {
            (Ray::new(Vec3::from(o), Vec3::from(d), 0.0, tmax), closest)
        })
}

fn same(a: Option<Hit>, b: Option<Hit>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => (a.t - b.t).abs() <= 1e-4 * a.t.abs().max(b.t.abs()).max(1e-3),
        _ => false,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_rsa_agrees_with_naive(
        prims in prop::collection::vec(prim(), 1..60),
        rays in prop::collection::vec(ray(), 1..200),
    ) {
        let scene = scene_of(&prims);
        prop_assume!(!scene.is_empty());
        let naive = Accel::build(&scene, Some("naive")).unwrap();
        for name in rsa::accel::names() {
            if name == "naive" || name == "embree" {
                continue;
            }
            let accel = Accel::build(&scene, Some(name)).unwrap();
            for (r, closest) in &rays {
                if *closest {
                    let want = naive.closest(r).unwrap();
                    let got = accel.closest(r).unwrap();
                    prop_assert!(
                        same(got, want),
                        "{name}: ray {:?} got {:?} naive {:?}", r, got, want
                    );
                } else {
                    let want = naive.occluded(r).unwrap();
                    let got = accel.occluded(r).unwrap();
                    prop_assert_eq!(got, want, "{}: occlusion of ray {:?}", name, r);
                }
            }
        }
    }
}
