//! The counters' invariants of METHOD.md on every Table 1 scene, for every
//! RSA that counts: N_EE <= N_E, N_ER >= N_OBJ, N_ETS <= N_TS,
//! N_EETS <= N_ETS, r_ITM >= 1.

use rsa::accel::Accel;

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
