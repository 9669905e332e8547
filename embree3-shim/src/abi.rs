//! The Embree 3 ABI as `/usr/include/embree3` (3.13.5, Debian) defines it,
//! with `RTC_MAX_INSTANCE_LEVEL_COUNT` 1 and `RTC_MIN_WIDTH` 0. Handles
//! are plain pointers here: in swap mode they point to this library's own
//! objects, in passthrough mode to the real library's. C enums are `int`
//! sized; every value used is non-negative, so they are `u32`.
//! `tests/layout.rs` compiles a C file that includes the real header and
//! static-asserts every size and offset given here.

use std::ffi::{c_char, c_void};

pub type RTCDevice = *mut c_void;
pub type RTCScene = *mut c_void;
pub type RTCGeometry = *mut c_void;

pub type RTCError = u32;
pub const RTC_ERROR_NONE: RTCError = 0;
pub const RTC_ERROR_UNKNOWN: RTCError = 1;
pub const RTC_ERROR_INVALID_ARGUMENT: RTCError = 2;
pub const RTC_ERROR_INVALID_OPERATION: RTCError = 3;
pub const RTC_ERROR_OUT_OF_MEMORY: RTCError = 4;

pub type RTCGeometryType = u32;
pub const RTC_GEOMETRY_TYPE_TRIANGLE: RTCGeometryType = 0;
pub const RTC_GEOMETRY_TYPE_QUAD: RTCGeometryType = 1;

pub type RTCBufferType = u32;
pub const RTC_BUFFER_TYPE_INDEX: RTCBufferType = 0;
pub const RTC_BUFFER_TYPE_VERTEX: RTCBufferType = 1;
pub const RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE: RTCBufferType = 2;

pub type RTCFormat = u32;
pub const RTC_FORMAT_UINT3: RTCFormat = 0x5003;
pub const RTC_FORMAT_UINT4: RTCFormat = 0x5004;
pub const RTC_FORMAT_FLOAT: RTCFormat = 0x9001;
pub const RTC_FORMAT_FLOAT2: RTCFormat = 0x9002;
pub const RTC_FORMAT_FLOAT3: RTCFormat = 0x9003;
pub const RTC_FORMAT_FLOAT4: RTCFormat = 0x9004;

pub type RTCSceneFlags = u32;
pub const RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION: RTCSceneFlags = 1 << 3;

pub type RTCBuildQuality = u32;
pub type RTCDeviceProperty = u32;
pub type RTCSubdivisionMode = u32;

pub const RTC_INVALID_GEOMETRY_ID: u32 = u32::MAX;
pub const RTC_MAX_INSTANCE_LEVEL_COUNT: usize = 1;

/// `struct RTCRay`.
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

/// `struct RTCHit`.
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

/// `struct RTCRayHit`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct RTCRayHit {
    pub ray: RTCRay,
    pub hit: RTCHit,
}

/// `struct RTCBounds`.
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

/// `struct RTCFilterFunctionNArguments`; `ray` and `hit` point to an
/// `RTCRayN` and an `RTCHitN` of `n` lanes (for N = 1, an `RTCRay` and an
/// `RTCHit`).
#[repr(C)]
pub struct RTCFilterFunctionNArguments {
    pub valid: *mut i32,
    pub geometry_user_ptr: *mut c_void,
    pub context: *mut RTCIntersectContext,
    pub ray: *mut c_void,
    pub hit: *mut c_void,
    pub n: u32,
}

pub type RTCFilterFunctionN =
    Option<unsafe extern "C" fn(args: *const RTCFilterFunctionNArguments)>;

/// `struct RTCIntersectContext`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct RTCIntersectContext {
    pub flags: u32,
    pub filter: RTCFilterFunctionN,
    pub inst_id: [u32; RTC_MAX_INSTANCE_LEVEL_COUNT],
}

pub type RTCErrorFunction =
    Option<unsafe extern "C" fn(user_ptr: *mut c_void, code: RTCError, str: *const c_char)>;
pub type RTCMemoryMonitorFunction =
    Option<unsafe extern "C" fn(ptr: *mut c_void, bytes: isize, post: bool) -> bool>;
pub type RTCProgressMonitorFunction =
    Option<unsafe extern "C" fn(ptr: *mut c_void, n: f64) -> bool>;
/// Never called by this library (`rtcPointQuery` is unsupported in swap
/// mode); only forwarded.
pub type RTCPointQueryFunction = *mut c_void;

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
    assert!(size_of::<RTCBounds>() == 32);
    assert!(size_of::<RTCIntersectContext>() == 24);
    assert!(offset_of!(RTCIntersectContext, filter) == 8);
    assert!(offset_of!(RTCIntersectContext, inst_id) == 16);
    assert!(size_of::<RTCFilterFunctionNArguments>() == 48);
    assert!(offset_of!(RTCFilterFunctionNArguments, n) == 40);
};
