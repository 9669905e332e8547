//! The uniform grid against the naive reference where float arithmetic
//! over the grid's box is at its weakest: a box stretched by one object
//! far away, so that the cells are large and the coordinates of the cell
//! boundaries lose their low digits.

use rsa::geometry::{Hit, Ray, Vec3};
use rsa::run::Accel;
use rsa::spd::tracer::camera::Camera;

fn accel(scene: &rsa::scene::Scene, spec: &str) -> Accel {
    Accel::build_with_env(scene, Some(spec), &|_| None)
        .unwrap_or_else(|e| panic!("building {spec}: {e}"))
}

/// The same object, or one at the same distance (1e-4 relative).
fn same_answer(got: Option<Hit>, want: Option<Hit>) -> bool {
    match (got, want) {
        (None, None) => true,
        (Some(g), Some(w)) => g.id == w.id || (g.t - w.t).abs() <= 1e-4 * g.t.abs().max(w.t.abs()),
        _ => false,
    }
}

/// rings1 with one small sphere `far` away along x (in NFF text, as a
/// user would write it), and the scene's eye rays of a `size` x `size`
/// image.
fn rings_with_outlier(far: &str, size: u32) -> (rsa::scene::Scene, Vec<Ray>) {
    let base = rsa::spd::load::load("rings1").unwrap();
    let text = format!("{}s {far} 0 0 0.1\n", rsa::spd::nff::write(&base));
    let nff = rsa::spd::nff::parse(&text).unwrap();
    assert_eq!(nff.objects.len(), base.objects.len() + 1);
    let scene = rsa::spd::load::to_scene(&nff).unwrap();
    let cam = Camera::new(nff.view.as_ref().unwrap(), size).unwrap();
    let rays = (0..cam.corners())
        .flat_map(|j| (0..cam.corners()).map(move |i| (i, j)))
        .map(|(i, j)| cam.ray(i, j))
        .collect();
    (scene, rays)
}

/// With the sphere at 1e9 the grid's box spans nine orders of magnitude
/// more than the rings; every eye ray still gets naive's answer, however
/// far the outlier, and through the outlier itself.
#[test]
fn a_far_outlier_loses_no_object() {
    for far in ["1e6", "1e8", "1e9", "-1e9", "1e12", "3e18", "1e30"] {
        let (scene, mut rays) = rings_with_outlier(far, 16);
        let eye = rays[0].org;
        let outlier = Vec3::new(far.parse().unwrap(), 0.0, 0.0);
        rays.push(Ray::new(eye, outlier - eye, 0.0, f32::INFINITY));
        let naive = accel(&scene, "naive");
        let want: Vec<Option<Hit>> = rays.iter().map(|r| naive.closest(r).unwrap()).collect();
        let hits = want.iter().filter(|h| h.is_some()).count();
        assert!(hits > rays.len() / 2, "outlier at {far}: naive hit {hits}");
        for spec in ["grid", "grid:mailbox=off", "grid:resolution=4"] {
            let grid = accel(&scene, spec);
            let wrong: Vec<String> = rays
                .iter()
                .zip(&want)
                .filter_map(|(r, w)| {
                    let got = grid.closest(r).unwrap();
                    let occluded = grid.occluded(r).unwrap();
                    (!same_answer(got, *w) || occluded != w.is_some())
                        .then(|| format!("{r:?}: {got:?} (occluded {occluded}), naive {w:?}"))
                })
                .collect();
            assert!(
                wrong.is_empty(),
                "outlier at {far}, {spec}: {} of {} rays wrong (naive hits {hits}), e.g.\n{}",
                wrong.len(),
                rays.len(),
                wrong[..wrong.len().min(5)].join("\n")
            );
        }
    }
}
