//! The Embree 3 ABI as `/usr/include/embree3` (3.13.5, Debian) defines it,
//! with `RTC_MAX_INSTANCE_LEVEL_COUNT` 1 and `RTC_MIN_WIDTH` 0. Handles
//! are plain pointers here: in swap mode they point to this library's own
//! objects, in passthrough mode to the real library's. C enums are `int`
//! sized; every value used is non-negative, so they are `u32`.
//! `tests/layout.rs` compiles a C file that includes the real header and
//! static-asserts every size and offset given here.

use std::ffi::{c_char, c_void};

/// The value types librsa's own Embree binding shares.
pub use rsa::ffi::embree::abi::{
    RTCBounds, RTCHit, RTCRay, RTCRayHit, RTC_INVALID_GEOMETRY_ID, RTC_MAX_INSTANCE_LEVEL_COUNT,
};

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
    // (RTCRay, RTCHit, RTCRayHit and RTCBounds are checked where they are
    // defined, in librsa's `ffi::embree::abi`.)
    use std::mem::{offset_of, size_of};
    assert!(size_of::<RTCIntersectContext>() == 24);
    assert!(offset_of!(RTCIntersectContext, filter) == 8);
    assert!(offset_of!(RTCIntersectContext, inst_id) == 16);
    assert!(size_of::<RTCFilterFunctionNArguments>() == 48);
    assert!(offset_of!(RTCFilterFunctionNArguments, n) == 40);
};
