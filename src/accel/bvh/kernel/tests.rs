use super::*;
use crate::geometry::moeller::{lane_test, Kernel as EmbreeKernel};
use glam::Vec3;

/// A small xorshift, so that the blocks are the same on every run.
fn next(s: &mut u64) -> f32 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    (*s >> 40) as f32 / (1u64 << 24) as f32
}

#[target_feature(enable = "avx2,fma")]
fn packed_rcp(b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
    // SAFETY: compiled for FMA, called only after AVX2 and FMA were
    // detected.
    unsafe { avx2::moeller4::<false>(b, r, tmax, out) }
}

#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
fn packed_rcp14(b: &Block, r: &RayPre, tmax: f32, out: &mut MoellerHits) -> u32 {
    // SAFETY: compiled for AVX-512F/VL and FMA, called only after they
    // were detected.
    unsafe { avx2::moeller4::<true>(b, r, tmax, out) }
}

/// The packed form of Embree's test gives each lane the bits of the
/// lane test with the same arithmetic (the one this CPU's Embree uses
/// is also checked against Embree itself, in `tests/moeller.rs`).
#[test]
fn embrees_test_of_four_lanes_is_the_lane_test_bit_for_bit() {
    let fma = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
    let avx512 = fma && is_x86_feature_detected!("avx512f") && is_x86_feature_detected!("avx512vl");
    if !fma {
        println!("SKIPPED: no AVX2 and FMA on this CPU");
        return;
    }
    let mut s = 0x2545_f491_4f6c_dd1d_u64;
    let mut checked = 0;
    for _ in 0..2000 {
        let base = Vec3::new(next(&mut s), next(&mut s), next(&mut s));
        let tris: Vec<(u32, [Vec3; 3])> = (0..LANES as u32)
            .map(|i| {
                let mut p = || base + Vec3::new(next(&mut s), next(&mut s), next(&mut s)) * 0.5;
                (i, [p(), p(), p()])
            })
            .collect();
        let b = Block::triangles(&tris);
        let o = Vec3::new(next(&mut s), next(&mut s), 3.0);
        let ray = Ray::new(o, base + Vec3::splat(0.25) - o, 0.0, f32::INFINITY);
        let pre = RayPre::new(&ray);
        let mut kinds = vec![(EmbreeKernel::Avx2, false)];
        if avx512 {
            kinds.push((EmbreeKernel::Avx512, true));
        }
        for (k, rcp14) in kinds {
            let mut out = MoellerHits::default();
            // SAFETY: the sets of both wrappers were detected above.
            let m = if rcp14 {
                unsafe { packed_rcp14(&b, &pre, ray.tmax, &mut out) }
            } else {
                unsafe { packed_rcp(&b, &pre, ray.tmax, &mut out) }
            };
            for (lane, (_, v)) in tris.iter().enumerate() {
                let want = lane_test(k, &Triangle { v: *v }, &ray);
                assert_eq!(
                    m & (1 << lane) != 0,
                    want.is_some(),
                    "lane {lane} of {tris:?}"
                );
                if let Some(w) = want {
                    let got = out.hit(lane, w.id);
                    let bits = |h: &Hit| {
                        [h.t, h.u, h.v, h.normal.x, h.normal.y, h.normal.z].map(f32::to_bits)
                    };
                    assert_eq!(bits(&got), bits(&w), "lane {lane}");
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 500, "{checked} lanes hit");
}
