//! The value types of the Embree 3 ABI that both sides of this project
//! share: the binding that calls Debian's Embree (`sys`) and the Embree 3
//! API that `librsa_embree3.so` implements (the `embree3-shim` member).
//! They mirror `/usr/include/embree3/rtcore_ray.h` and `rtcore_common.h`
//! of Embree 3.13 as Debian builds it (`RTC_MAX_INSTANCE_LEVEL_COUNT` 1);
//! the layouts are checked at compile time below, and against the real
//! header by the shim's C layout test.

pub const RTC_INVALID_GEOMETRY_ID: u32 = u32::MAX;
pub const RTC_MAX_INSTANCE_LEVEL_COUNT: usize = 1;

/// `struct RTCRay` (rtcore_ray.h), aligned 16.
#[repr(C, align(16))]
#[derive(Debug, Clone, Copy, Default)]
pub struct RTCRay {
    pub org_x: f32,
    pub org_y: f32,
    pub org_z: f32,
    pub tnear: f32,
    pub dir_x: f32,
    pub dir_y: f32,
    pub dir_z: f32,
    pub time: f32,
    pub tfar: f32,
    pub mask: u32,
    pub id: u32,
    pub flags: u32,
}

/// `struct RTCHit` (rtcore_ray.h), aligned 16.
#[repr(C, align(16))]
#[derive(Debug, Clone, Copy, Default)]
pub struct RTCHit {
    pub ng_x: f32,
    pub ng_y: f32,
    pub ng_z: f32,
    pub u: f32,
    pub v: f32,
    pub prim_id: u32,
    pub geom_id: u32,
    pub inst_id: [u32; RTC_MAX_INSTANCE_LEVEL_COUNT],
}

/// `struct RTCRayHit` (rtcore_ray.h).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct RTCRayHit {
    pub ray: RTCRay,
    pub hit: RTCHit,
}

/// `struct RTCBounds` (rtcore_common.h), aligned 16.
#[repr(C, align(16))]
#[derive(Debug, Clone, Copy, Default)]
pub struct RTCBounds {
    pub lower_x: f32,
    pub lower_y: f32,
    pub lower_z: f32,
    pub align0: f32,
    pub upper_x: f32,
    pub upper_y: f32,
    pub upper_z: f32,
    pub align1: f32,
}

// The layouts of the headers, checked at compile time.
const _: () = {
    use std::mem::{align_of, offset_of, size_of};
    assert!(size_of::<RTCRay>() == 48 && align_of::<RTCRay>() == 16);
    assert!(offset_of!(RTCRay, tnear) == 12 && offset_of!(RTCRay, time) == 28);
    assert!(offset_of!(RTCRay, tfar) == 32 && offset_of!(RTCRay, mask) == 36);
    assert!(offset_of!(RTCRay, flags) == 44);
    assert!(size_of::<RTCHit>() == 32 && align_of::<RTCHit>() == 16);
    assert!(offset_of!(RTCHit, u) == 12 && offset_of!(RTCHit, prim_id) == 20);
    assert!(offset_of!(RTCHit, geom_id) == 24 && offset_of!(RTCHit, inst_id) == 28);
    assert!(size_of::<RTCRayHit>() == 80 && offset_of!(RTCRayHit, hit) == 48);
    assert!(size_of::<RTCBounds>() == 32 && align_of::<RTCBounds>() == 16);
};
