//! The value types of the Embree 3 ABI that both sides of this project
//! share: the binding that calls Debian's Embree (`sys`) and the Embree 3
//! API that `librsa_embree3.so` implements (the `embree3-shim` member).
//! They mirror `/usr/include/embree3/rtcore_ray.h` and `rtcore_common.h`
//! of Embree 3.13 as Debian builds it (`RTC_MAX_INSTANCE_LEVEL_COUNT` 1);
//! the layouts are checked at compile time below, and against the real
//! header by the shim's C layout test.

use std::ffi::c_void;

pub const RTC_INVALID_GEOMETRY_ID: u32 = u32::MAX;
pub const RTC_MAX_INSTANCE_LEVEL_COUNT: usize = 1;

// The C enums are `int` sized; every value used is non-negative, so they
// are `u32`. Only the values either side uses are here.

// enum RTCError
pub type RTCError = u32;
pub const RTC_ERROR_NONE: RTCError = 0;
pub const RTC_ERROR_UNKNOWN: RTCError = 1;
pub const RTC_ERROR_INVALID_ARGUMENT: RTCError = 2;
pub const RTC_ERROR_INVALID_OPERATION: RTCError = 3;
pub const RTC_ERROR_OUT_OF_MEMORY: RTCError = 4;
pub const RTC_ERROR_UNSUPPORTED_CPU: RTCError = 5;
pub const RTC_ERROR_CANCELLED: RTCError = 6;

/// The name of an `RTCError` code, as the header spells it.
pub fn error_name(code: RTCError) -> &'static str {
    match code {
        RTC_ERROR_NONE => "RTC_ERROR_NONE",
        RTC_ERROR_UNKNOWN => "RTC_ERROR_UNKNOWN",
        RTC_ERROR_INVALID_ARGUMENT => "RTC_ERROR_INVALID_ARGUMENT",
        RTC_ERROR_INVALID_OPERATION => "RTC_ERROR_INVALID_OPERATION",
        RTC_ERROR_OUT_OF_MEMORY => "RTC_ERROR_OUT_OF_MEMORY",
        RTC_ERROR_UNSUPPORTED_CPU => "RTC_ERROR_UNSUPPORTED_CPU",
        RTC_ERROR_CANCELLED => "RTC_ERROR_CANCELLED",
        _ => "unknown RTCError",
    }
}

// enum RTCDeviceProperty
pub type RTCDeviceProperty = u32;
pub const RTC_DEVICE_PROPERTY_VERSION: RTCDeviceProperty = 0;
pub const RTC_DEVICE_PROPERTY_RAY_MASK_SUPPORTED: RTCDeviceProperty = 64;
pub const RTC_DEVICE_PROPERTY_TASKING_SYSTEM: RTCDeviceProperty = 128;

// enum RTCBuildQuality
pub type RTCBuildQuality = u32;
pub const RTC_BUILD_QUALITY_LOW: RTCBuildQuality = 0;
pub const RTC_BUILD_QUALITY_MEDIUM: RTCBuildQuality = 1;
pub const RTC_BUILD_QUALITY_HIGH: RTCBuildQuality = 2;

// enum RTCSceneFlags
pub type RTCSceneFlags = u32;
pub const RTC_SCENE_FLAG_NONE: RTCSceneFlags = 0;
pub const RTC_SCENE_FLAG_ROBUST: RTCSceneFlags = 1 << 2;
pub const RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION: RTCSceneFlags = 1 << 3;

// enum RTCGeometryType
pub type RTCGeometryType = u32;
pub const RTC_GEOMETRY_TYPE_TRIANGLE: RTCGeometryType = 0;
pub const RTC_GEOMETRY_TYPE_QUAD: RTCGeometryType = 1;
pub const RTC_GEOMETRY_TYPE_USER: RTCGeometryType = 120;

// enum RTCBufferType
pub type RTCBufferType = u32;
pub const RTC_BUFFER_TYPE_INDEX: RTCBufferType = 0;
pub const RTC_BUFFER_TYPE_VERTEX: RTCBufferType = 1;
pub const RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE: RTCBufferType = 2;

// enum RTCFormat
pub type RTCFormat = u32;
pub const RTC_FORMAT_UINT3: RTCFormat = 0x5003;
pub const RTC_FORMAT_UINT4: RTCFormat = 0x5004;
pub const RTC_FORMAT_FLOAT: RTCFormat = 0x9001;
pub const RTC_FORMAT_FLOAT2: RTCFormat = 0x9002;
pub const RTC_FORMAT_FLOAT3: RTCFormat = 0x9003;
pub const RTC_FORMAT_FLOAT4: RTCFormat = 0x9004;

// enum RTCIntersectContextFlags
pub type RTCIntersectContextFlags = u32;
pub const RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT: RTCIntersectContextFlags = 0;

/// `struct RTCFilterFunctionNArguments` (rtcore_common.h); `ray` and
/// `hit` point to an `RTCRayN` and an `RTCHitN` of `n` lanes (for N = 1,
/// an `RTCRay` and an `RTCHit`).
#[repr(C)]
pub struct RTCFilterFunctionNArguments {
    pub valid: *mut i32,
    pub geometry_user_ptr: *mut c_void,
    pub context: *mut RTCIntersectContext,
    pub ray: *mut c_void,
    pub hit: *mut c_void,
    pub n: u32,
}

/// `RTCFilterFunctionN`. librsa's binding never sets one; the shim calls
/// the application's.
pub type RTCFilterFunctionN =
    Option<unsafe extern "C" fn(args: *const RTCFilterFunctionNArguments)>;

/// `struct RTCIntersectContext` (rtcore_common.h) with
/// `RTC_MAX_INSTANCE_LEVEL_COUNT` 1 (no `instStackSize`) and `RTC_MIN_WIDTH`
/// 0 (no `minWidthDistanceFactor`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct RTCIntersectContext {
    pub flags: RTCIntersectContextFlags,
    pub filter: RTCFilterFunctionN,
    pub inst_id: [u32; RTC_MAX_INSTANCE_LEVEL_COUNT],
}

impl RTCIntersectContext {
    /// `rtcInitIntersectContext`, an inline function of the header.
    pub fn new() -> Self {
        RTCIntersectContext {
            flags: RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT,
            filter: None,
            inst_id: [RTC_INVALID_GEOMETRY_ID; RTC_MAX_INSTANCE_LEVEL_COUNT],
        }
    }
}

impl Default for RTCIntersectContext {
    fn default() -> Self {
        Self::new()
    }
}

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

impl RTCHit {
    /// The record's 4-byte words in the header's order (`Ng`, `u`, `v`,
    /// `primID`, `geomID`, `instID`), the floats as bits: the hit fields of
    /// a lane of an SOA packet, in order.
    pub fn words(&self) -> [u32; 8] {
        [
            self.ng_x.to_bits(),
            self.ng_y.to_bits(),
            self.ng_z.to_bits(),
            self.u.to_bits(),
            self.v.to_bits(),
            self.prim_id,
            self.geom_id,
            self.inst_id[0],
        ]
    }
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
    assert!(size_of::<RTCIntersectContext>() == 24);
    assert!(offset_of!(RTCIntersectContext, filter) == 8);
    assert!(offset_of!(RTCIntersectContext, inst_id) == 16);
    assert!(size_of::<RTCFilterFunctionNArguments>() == 48);
    assert!(offset_of!(RTCFilterFunctionNArguments, n) == 40);
};
