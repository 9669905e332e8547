//! The AVX-512 kernel: the AVX2 one ([`super::avx2`]) with the box mask
//! straight from AVX-512's compare into a mask register, and Embree's
//! AVX-512 test (`rcp14`) packed.

use std::arch::x86_64::*;

use super::avx2::Avx;
use crate::accel::bvh::packet::packets;
use crate::accel::bvh::traverse::queries;

#[derive(Debug, Clone, Copy)]
pub struct Avx512(());

queries!(
    #[target_feature(enable = "avx512f,avx512vl,avx2,avx,fma,bmi1,bmi2,lzcnt,popcnt")]
    query_avx512,
    Avx512(())
);

packets!(
    /// The packet traversal ([`crate::accel::bvh::packet`]) compiled for
    /// AVX-512, whose 16 lanes hold a whole packet.
    ///
    /// # Safety
    /// Only after AVX-512F/VL and the AVX2 set were detected.
    #[target_feature(enable = "avx512f,avx512vl,avx2,avx,fma,bmi1,bmi2,lzcnt,popcnt")]
    packet_avx512,
    query_avx512
);

// SAFETY: an `Avx512` token is made only by `query_avx512`, compiled for
// AVX-512F/VL, AVX2, AVX and FMA and run only after they were detected
// (`Detected`).
unsafe impl Avx for Avx512 {
    const RCP14: bool = true;

    #[inline(always)]
    unsafe fn le_mask(tn: __m256, tf: __m256) -> u32 {
        _mm256_cmp_ps_mask::<_CMP_LE_OQ>(tn, tf) as u32
    }
}
