//! The Embree 3 ABI as `/usr/include/embree3` (3.13.5, Debian) defines it,
//! with `RTC_MAX_INSTANCE_LEVEL_COUNT` 1 and `RTC_MIN_WIDTH` 0. Handles
//! are plain pointers here: in swap mode they point to this library's own
//! objects, in passthrough mode to the real library's. C enums are `int`
//! sized; every value used is non-negative, so they are `u32`.
//! `tests/embree_programs.rs` compiles a C file (`tests/c/layout.c`) that
//! includes the real header and static-asserts every size, offset and
//! value used here and in librsa's `embree::abi`.

use std::ffi::{c_char, c_void};

use rsa::geometry::{Ray, Vec3};

/// The value types, enums and context that librsa's own Embree binding
/// shares.
pub use rsa::embree::abi::*;

/// librsa's ray of an Embree ray.
pub fn ray_of(r: &RTCRay) -> Ray {
    Ray::new(
        Vec3::new(r.org_x, r.org_y, r.org_z),
        Vec3::new(r.dir_x, r.dir_y, r.dir_z),
        r.tnear,
        r.tfar,
    )
}

pub type RTCDevice = *mut c_void;
pub type RTCScene = *mut c_void;
pub type RTCGeometry = *mut c_void;
pub type RTCBuffer = *mut c_void;
pub type RTCBVH = *mut c_void;
/// Only ever made by Embree's builder, inside `rtcBuildBVH`.
pub type RTCThreadLocalAllocator = *mut c_void;

pub type RTCSubdivisionMode = u32;

pub type RTCErrorFunction =
    Option<unsafe extern "C-unwind" fn(user_ptr: *mut c_void, code: RTCError, str: *const c_char)>;
pub type RTCMemoryMonitorFunction =
    Option<unsafe extern "C" fn(ptr: *mut c_void, bytes: isize, post: bool) -> bool>;
pub type RTCProgressMonitorFunction =
    Option<unsafe extern "C" fn(ptr: *mut c_void, n: f64) -> bool>;
/// Never called by this library (`rtcPointQuery` is unsupported in swap
/// mode); only forwarded.
pub type RTCPointQueryFunction = *mut c_void;
/// The callbacks of user geometries, displacement and collision: swap mode
/// has none of these features, so they are only forwarded (a function
/// pointer has the ABI of a data pointer here).
pub type RTCBoundsFunction = *mut c_void;
pub type RTCIntersectFunctionN = *mut c_void;
pub type RTCOccludedFunctionN = *mut c_void;
pub type RTCDisplacementFunctionN = *mut c_void;
pub type RTCCollideFunc = *mut c_void;

/// `struct RTCLinearBounds` (rtcore_common.h).
#[repr(C, align(16))]
#[derive(Debug, Clone, Copy, Default)]
pub struct RTCLinearBounds {
    pub bounds0: RTCBounds,
    pub bounds1: RTCBounds,
}

/// `struct RTCBuildArguments` (rtcore_builder.h): swap mode reads only
/// `bvh`, to find the device to report to.
#[repr(C)]
pub struct RTCBuildArguments {
    pub byte_size: usize,
    pub build_quality: u32,
    pub build_flags: u32,
    pub max_branching_factor: u32,
    pub max_depth: u32,
    pub sah_block_size: u32,
    pub min_leaf_size: u32,
    pub max_leaf_size: u32,
    pub traversal_cost: f32,
    pub intersection_cost: f32,
    pub bvh: RTCBVH,
    pub primitives: *mut c_void,
    pub primitive_count: usize,
    pub primitive_array_capacity: usize,
    pub create_node: *mut c_void,
    pub set_node_children: *mut c_void,
    pub set_node_bounds: *mut c_void,
    pub create_leaf: *mut c_void,
    pub split_primitive: *mut c_void,
    pub build_progress: RTCProgressMonitorFunction,
    pub user_ptr: *mut c_void,
}

/// The SOA ray and hit packets of `K` lanes (rtcore_ray.h): every field
/// an array of `K` 4-byte values, the hit right after the ray; lane `i` of
/// field `f` is 4-byte word `f * K + i` (the `RTCRayN_*` / `RTCHitN_*`
/// helpers), which is how [`crate::base::lanes`] reads all of them.
macro_rules! packets {
    ($( $align:literal: $ray:ident, $hit:ident, $rayhit:ident, $k:literal; )*) => {$(
        #[repr(C, align($align))]
        #[derive(Debug, Clone, Copy)]
        pub struct $ray {
            pub org_x: [f32; $k],
            pub org_y: [f32; $k],
            pub org_z: [f32; $k],
            pub tnear: [f32; $k],
            pub dir_x: [f32; $k],
            pub dir_y: [f32; $k],
            pub dir_z: [f32; $k],
            pub time: [f32; $k],
            pub tfar: [f32; $k],
            pub mask: [u32; $k],
            pub id: [u32; $k],
            pub flags: [u32; $k],
        }

        #[repr(C, align($align))]
        #[derive(Debug, Clone, Copy)]
        pub struct $hit {
            pub ng_x: [f32; $k],
            pub ng_y: [f32; $k],
            pub ng_z: [f32; $k],
            pub u: [f32; $k],
            pub v: [f32; $k],
            pub prim_id: [u32; $k],
            pub geom_id: [u32; $k],
            pub inst_id: [[u32; $k]; RTC_MAX_INSTANCE_LEVEL_COUNT],
        }

        #[repr(C)]
        #[derive(Debug, Clone, Copy)]
        pub struct $rayhit {
            pub ray: $ray,
            pub hit: $hit,
        }
    )*};
}

packets! {
    16: RTCRay4, RTCHit4, RTCRayHit4, 4;
    32: RTCRay8, RTCHit8, RTCRayHit8, 8;
    64: RTCRay16, RTCHit16, RTCRayHit16, 16;
}

/// `struct RTCRayNp`: one pointer to an array of N values per field
/// (`tnear`, `time`, `mask`, `id` and `flags` may be NULL, as Embree
/// allows).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct RTCRayNp {
    pub org_x: *mut f32,
    pub org_y: *mut f32,
    pub org_z: *mut f32,
    pub tnear: *mut f32,
    pub dir_x: *mut f32,
    pub dir_y: *mut f32,
    pub dir_z: *mut f32,
    pub time: *mut f32,
    pub tfar: *mut f32,
    pub mask: *mut u32,
    pub id: *mut u32,
    pub flags: *mut u32,
}

/// `struct RTCHitNp` (`Ng_*` and `instID` may be NULL).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct RTCHitNp {
    pub ng_x: *mut f32,
    pub ng_y: *mut f32,
    pub ng_z: *mut f32,
    pub u: *mut f32,
    pub v: *mut f32,
    pub prim_id: *mut u32,
    pub geom_id: *mut u32,
    pub inst_id: [*mut u32; RTC_MAX_INSTANCE_LEVEL_COUNT],
}

/// `struct RTCRayHitNp`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct RTCRayHitNp {
    pub ray: RTCRayNp,
    pub hit: RTCHitNp,
}

/// `struct RTCBoundsFunctionArguments` (rtcore_geometry.h).
#[repr(C)]
pub struct RTCBoundsFunctionArguments {
    pub geometry_user_ptr: *mut c_void,
    pub prim_id: u32,
    pub time_step: u32,
    pub bounds_o: *mut RTCBounds,
}

/// `struct RTCIntersectFunctionNArguments`, and
/// `RTCOccludedFunctionNArguments`, the same but for the name of its
/// `RTCRayN*` (here `rayhit`).
#[repr(C)]
pub struct RTCIntersectFunctionNArguments {
    pub valid: *mut i32,
    pub geometry_user_ptr: *mut c_void,
    pub prim_id: u32,
    pub context: *mut RTCIntersectContext,
    pub rayhit: *mut c_void,
    pub n: u32,
    pub geom_id: u32,
}

/// A non-NULL `RTCBoundsFunction`.
pub type BoundsFn = unsafe extern "C-unwind" fn(args: *const RTCBoundsFunctionArguments);
/// A non-NULL `RTCIntersectFunctionN` or `RTCOccludedFunctionN`.
pub type UserFn = unsafe extern "C-unwind" fn(args: *const RTCIntersectFunctionNArguments);

/// `struct RTCInterpolateArguments` (rtcore_geometry.h).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct RTCInterpolateArguments {
    pub geometry: RTCGeometry,
    pub prim_id: u32,
    pub u: f32,
    pub v: f32,
    pub buffer_type: RTCBufferType,
    pub buffer_slot: u32,
    pub p: *mut f32,
    pub dpdu: *mut f32,
    pub dpdv: *mut f32,
    pub ddpdudu: *mut f32,
    pub ddpdvdv: *mut f32,
    pub ddpdudv: *mut f32,
    pub value_count: u32,
}

/// `struct RTCInterpolateNArguments` (rtcore_geometry.h).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct RTCInterpolateNArguments {
    pub geometry: RTCGeometry,
    pub valid: *const c_void,
    pub prim_ids: *const u32,
    pub u: *const f32,
    pub v: *const f32,
    pub n: u32,
    pub buffer_type: RTCBufferType,
    pub buffer_slot: u32,
    pub p: *mut f32,
    pub dpdu: *mut f32,
    pub dpdv: *mut f32,
    pub ddpdudu: *mut f32,
    pub ddpdvdv: *mut f32,
    pub ddpdudv: *mut f32,
    pub value_count: u32,
}

const _: () = {
    // (RTCRay, RTCHit, RTCRayHit, RTCBounds, RTCIntersectContext and
    // RTCFilterFunctionNArguments are checked where they are defined, in
    // librsa's `embree::abi`.)
    use std::mem::{offset_of, size_of};
    assert!(size_of::<RTCLinearBounds>() == 64);
    assert!(offset_of!(RTCInterpolateArguments, p) == 32);
    assert!(offset_of!(RTCInterpolateArguments, value_count) == 80);
    assert!(size_of::<RTCInterpolateArguments>() == 88);
    assert!(offset_of!(RTCInterpolateNArguments, p) == 56);
    assert!(size_of::<RTCInterpolateNArguments>() == 112);
    assert!(size_of::<RTCBoundsFunctionArguments>() == 24);
    assert!(offset_of!(RTCIntersectFunctionNArguments, rayhit) == 32);
    assert!(offset_of!(RTCIntersectFunctionNArguments, geom_id) == 44);
    assert!(size_of::<RTCIntersectFunctionNArguments>() == 48);
    assert!(offset_of!(RTCBuildArguments, bvh) == 48);
    assert!(size_of::<RTCBuildArguments>() == 136);
    assert!(size_of::<RTCRay4>() == 192 && size_of::<RTCHit4>() == 128);
    assert!(size_of::<RTCRayHit4>() == 320 && offset_of!(RTCRayHit4, hit) == 192);
    assert!(size_of::<RTCRay8>() == 384 && size_of::<RTCHit8>() == 256);
    assert!(size_of::<RTCRayHit8>() == 640 && offset_of!(RTCRayHit8, hit) == 384);
    assert!(size_of::<RTCRay16>() == 768 && size_of::<RTCHit16>() == 512);
    assert!(size_of::<RTCRayHit16>() == 1280 && offset_of!(RTCRayHit16, hit) == 768);
    assert!(offset_of!(RTCRay8, tfar) == 8 * 32 && offset_of!(RTCHit16, geom_id) == 6 * 64);
    assert!(size_of::<RTCRayNp>() == 96 && size_of::<RTCHitNp>() == 64);
    assert!(size_of::<RTCRayHitNp>() == 160 && offset_of!(RTCRayHitNp, hit) == 96);
};
