//! The part of the Embree 3 C API that rayshoot uses, bound at run time.
//!
//! Every type mirrors `/usr/include/embree3/rtcore_*.h` of Embree 3.13 as
//! Debian builds it (`RTC_MAX_INSTANCE_LEVEL_COUNT` 1, `RTC_MIN_WIDTH` 0);
//! the layout assertions at the end of this file (and of `abi`, for what
//! the shim shares) check sizes, alignments and offsets against the
//! headers. C enums are passed as `u32` (they are `int`-sized and all
//! values used are non-negative).

use std::ffi::{c_char, c_void};

/// The value types, enums and context, shared with the shim.
pub use super::abi::*;
use super::load::Embree;

// Opaque handles.
#[repr(C)]
pub struct RTCDeviceTy {
    _private: [u8; 0],
}
#[repr(C)]
pub struct RTCSceneTy {
    _private: [u8; 0],
}
#[repr(C)]
pub struct RTCGeometryTy {
    _private: [u8; 0],
}
pub type RTCDevice = *mut RTCDeviceTy;
pub type RTCScene = *mut RTCSceneTy;
pub type RTCGeometry = *mut RTCGeometryTy;

/// `struct RTCBoundsFunctionArguments` (rtcore_geometry.h).
#[repr(C)]
pub struct RTCBoundsFunctionArguments {
    pub geometry_user_ptr: *mut c_void,
    pub prim_id: u32,
    pub time_step: u32,
    pub bounds_o: *mut RTCBounds,
}

/// `struct RTCIntersectFunctionNArguments` (rtcore_geometry.h). `rayhit`
/// points to an `RTCRayHitN`: N rays then N hits, structure of arrays.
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

/// `struct RTCOccludedFunctionNArguments` (rtcore_geometry.h). `ray` points
/// to an `RTCRayN`, structure of arrays.
#[repr(C)]
pub struct RTCOccludedFunctionNArguments {
    pub valid: *mut i32,
    pub geometry_user_ptr: *mut c_void,
    pub prim_id: u32,
    pub context: *mut RTCIntersectContext,
    pub ray: *mut c_void,
    pub n: u32,
    pub geom_id: u32,
}

pub type RTCErrorFunction =
    Option<unsafe extern "C" fn(user_ptr: *mut c_void, code: RTCError, str: *const c_char)>;
/// `bytes` allocated (positive) or freed (negative) by the device; `post`
/// marks a call after the fact, whose answer is ignored.
pub type RTCMemoryMonitorFunction =
    Option<unsafe extern "C" fn(user_ptr: *mut c_void, bytes: isize, post: bool) -> bool>;
pub type RTCBoundsFunction = Option<unsafe extern "C" fn(args: *const RTCBoundsFunctionArguments)>;
pub type RTCIntersectFunctionN =
    Option<unsafe extern "C" fn(args: *const RTCIntersectFunctionNArguments)>;
pub type RTCOccludedFunctionN =
    Option<unsafe extern "C" fn(args: *const RTCOccludedFunctionNArguments)>;

/// Float offsets of the fields of `RTCRayN` / `RTCHitN` in units of N
/// (the `RTCRayN_*` and `RTCHitN_*` accessors of rtcore_ray.h).
pub mod soa {
    pub const ORG_X: usize = 0;
    pub const ORG_Y: usize = 1;
    pub const ORG_Z: usize = 2;
    pub const TNEAR: usize = 3;
    pub const DIR_X: usize = 4;
    pub const DIR_Y: usize = 5;
    pub const DIR_Z: usize = 6;
    pub const TFAR: usize = 8;
    /// Where the hits start in an `RTCRayHitN` (`RTCRayHitN_HitN`).
    pub const HIT: usize = 12;
    pub const NG_X: usize = 0;
    pub const NG_Y: usize = 1;
    pub const NG_Z: usize = 2;
    pub const U: usize = 3;
    pub const V: usize = 4;
    pub const PRIM_ID: usize = 5;
    pub const GEOM_ID: usize = 6;
    pub const INST_ID: usize = 7;
}

/// The functions rayshoot calls, resolved from the library
/// ([`super::load`]), which stays open to the end of the process.
pub struct Api {
    pub new_device: unsafe extern "C" fn(config: *const c_char) -> RTCDevice,
    pub release_device: unsafe extern "C" fn(device: RTCDevice),
    pub get_device_error: unsafe extern "C" fn(device: RTCDevice) -> RTCError,
    pub set_device_error_function:
        unsafe extern "C" fn(device: RTCDevice, error: RTCErrorFunction, user_ptr: *mut c_void),
    pub set_device_memory_monitor_function: unsafe extern "C" fn(
        device: RTCDevice,
        monitor: RTCMemoryMonitorFunction,
        user_ptr: *mut c_void,
    ),
    pub get_device_property:
        unsafe extern "C" fn(device: RTCDevice, prop: RTCDeviceProperty) -> isize,
    pub new_scene: unsafe extern "C" fn(device: RTCDevice) -> RTCScene,
    pub release_scene: unsafe extern "C" fn(scene: RTCScene),
    pub set_scene_build_quality: unsafe extern "C" fn(scene: RTCScene, quality: RTCBuildQuality),
    pub set_scene_flags: unsafe extern "C" fn(scene: RTCScene, flags: RTCSceneFlags),
    pub new_geometry: unsafe extern "C" fn(device: RTCDevice, ty: RTCGeometryType) -> RTCGeometry,
    pub set_new_geometry_buffer: unsafe extern "C" fn(
        geometry: RTCGeometry,
        ty: RTCBufferType,
        slot: u32,
        format: RTCFormat,
        byte_stride: usize,
        item_count: usize,
    ) -> *mut c_void,
    pub set_geometry_user_primitive_count: unsafe extern "C" fn(geometry: RTCGeometry, count: u32),
    pub set_geometry_user_data: unsafe extern "C" fn(geometry: RTCGeometry, ptr: *mut c_void),
    pub set_geometry_bounds_function: unsafe extern "C" fn(
        geometry: RTCGeometry,
        bounds: RTCBoundsFunction,
        user_ptr: *mut c_void,
    ),
    pub set_geometry_intersect_function:
        unsafe extern "C" fn(geometry: RTCGeometry, intersect: RTCIntersectFunctionN),
    pub set_geometry_occluded_function:
        unsafe extern "C" fn(geometry: RTCGeometry, occluded: RTCOccludedFunctionN),
    pub commit_geometry: unsafe extern "C" fn(geometry: RTCGeometry),
    pub attach_geometry_by_id:
        unsafe extern "C" fn(scene: RTCScene, geometry: RTCGeometry, geom_id: u32),
    pub release_geometry: unsafe extern "C" fn(geometry: RTCGeometry),
    pub commit_scene: unsafe extern "C" fn(scene: RTCScene),
    pub intersect1: unsafe extern "C" fn(
        scene: RTCScene,
        context: *mut RTCIntersectContext,
        rayhit: *mut RTCRayHit,
    ),
    pub occluded1:
        unsafe extern "C" fn(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay),
}

impl Api {
    /// Every function of `lib`, or what is missing.
    pub fn resolve(lib: &'static Embree) -> Result<Api, String> {
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the symbol is a function of the Embree 3 API and
                // the field it is stored in has the exact signature of its
                // prototype in /usr/include/embree3 (Embree 3.13); `lib`
                // stays open to the end of the process.
                unsafe { lib.function($name) }?
            };
        }
        Ok(Api {
            new_device: sym!("rtcNewDevice"),
            release_device: sym!("rtcReleaseDevice"),
            get_device_error: sym!("rtcGetDeviceError"),
            set_device_error_function: sym!("rtcSetDeviceErrorFunction"),
            set_device_memory_monitor_function: sym!("rtcSetDeviceMemoryMonitorFunction"),
            get_device_property: sym!("rtcGetDeviceProperty"),
            new_scene: sym!("rtcNewScene"),
            release_scene: sym!("rtcReleaseScene"),
            set_scene_build_quality: sym!("rtcSetSceneBuildQuality"),
            set_scene_flags: sym!("rtcSetSceneFlags"),
            new_geometry: sym!("rtcNewGeometry"),
            set_new_geometry_buffer: sym!("rtcSetNewGeometryBuffer"),
            set_geometry_user_primitive_count: sym!("rtcSetGeometryUserPrimitiveCount"),
            set_geometry_user_data: sym!("rtcSetGeometryUserData"),
            set_geometry_bounds_function: sym!("rtcSetGeometryBoundsFunction"),
            set_geometry_intersect_function: sym!("rtcSetGeometryIntersectFunction"),
            set_geometry_occluded_function: sym!("rtcSetGeometryOccludedFunction"),
            commit_geometry: sym!("rtcCommitGeometry"),
            attach_geometry_by_id: sym!("rtcAttachGeometryByID"),
            release_geometry: sym!("rtcReleaseGeometry"),
            commit_scene: sym!("rtcCommitScene"),
            intersect1: sym!("rtcIntersect1"),
            occluded1: sym!("rtcOccluded1"),
        })
    }
}

// The layouts of the headers, checked at compile time.
const _: () = {
    use std::mem::{offset_of, size_of};
    // (RTCIntersectContext is checked where it is defined, in `abi`.)
    assert!(size_of::<RTCBoundsFunctionArguments>() == 24);
    assert!(offset_of!(RTCBoundsFunctionArguments, bounds_o) == 16);
    assert!(size_of::<RTCIntersectFunctionNArguments>() == 48);
    assert!(offset_of!(RTCIntersectFunctionNArguments, context) == 24);
    assert!(offset_of!(RTCIntersectFunctionNArguments, n) == 40);
    assert!(offset_of!(RTCIntersectFunctionNArguments, geom_id) == 44);
    assert!(size_of::<RTCOccludedFunctionNArguments>() == 48);
    assert!(offset_of!(RTCOccludedFunctionNArguments, ray) == 32);
    // The soa offsets match the single-ray structs when N = 1.
    assert!(soa::TFAR * 4 == offset_of!(RTCRay, tfar));
    assert!(soa::HIT * 4 == offset_of!(RTCRayHit, hit));
    assert!(soa::PRIM_ID * 4 == offset_of!(RTCHit, prim_id));
    assert!(soa::INST_ID * 4 == offset_of!(RTCHit, inst_id));
};
