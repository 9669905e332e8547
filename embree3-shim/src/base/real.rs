//! The real `libembree3.so.3`'s functions, all of them: the passthrough
//! forwards every call to them, and swap mode's fallback makes the scenes
//! it cannot answer there ([`super::fallback`]). One table for the
//! process, resolved through librsa's loader ([`rsa::embree::load`]), the
//! workspace's one handle on the library, open to the end of the process.
//!
//! The prototypes are the header's (`/usr/include/embree3`); the exports
//! that forward to them pass their own arguments, so that a prototype
//! here and the export's can only disagree in a way the compiler rejects.
#![allow(non_snake_case)]

use std::ffi::{c_char, c_void};
use std::sync::OnceLock;

use super::abi::*;

pub use rsa::embree::LIBRARY;

macro_rules! real_functions {
    ($( fn $name:ident ( $($a:ident : $t:ty),* ) $(-> $r:ty)?; )*) => {
        /// The real library's functions.
        pub struct Real {
            $( pub $name: unsafe extern "C-unwind" fn($($t),*) $(-> $r)?, )*
        }

        impl Real {
            /// Every function of Debian's Embree, or what is missing.
            fn load() -> Result<Real, String> {
                let lib = rsa::embree::load::embree()?;
                Ok(Real {
                    $(
                        // SAFETY: the field has the exact prototype of the
                        // function in the Embree 3.13 header; the library
                        // stays open to the end of the process.
                        $name: unsafe { lib.function(stringify!($name)) }?,
                    )*
                })
            }
        }
    };
}

real_functions! {
    fn rtcNewDevice(config: *const c_char) -> RTCDevice;
    fn rtcRetainDevice(device: RTCDevice);
    fn rtcReleaseDevice(device: RTCDevice);
    fn rtcGetDeviceError(device: RTCDevice) -> RTCError;
    fn rtcSetDeviceErrorFunction(device: RTCDevice, error: RTCErrorFunction, user_ptr: *mut c_void);
    fn rtcSetDeviceMemoryMonitorFunction(device: RTCDevice, monitor: RTCMemoryMonitorFunction, user_ptr: *mut c_void);
    fn rtcSetDeviceProperty(device: RTCDevice, prop: RTCDeviceProperty, value: isize);
    fn rtcGetDeviceProperty(device: RTCDevice, prop: RTCDeviceProperty) -> isize;
    fn rtcGetGeometry(scene: RTCScene, geom_id: u32) -> RTCGeometry;
    fn rtcSetSceneProgressMonitorFunction(scene: RTCScene, progress: RTCProgressMonitorFunction, ptr: *mut c_void);
    fn rtcSetSceneBuildQuality(scene: RTCScene, quality: RTCBuildQuality);
    fn rtcSetSceneFlags(scene: RTCScene, flags: RTCSceneFlags);
    fn rtcGetSceneFlags(scene: RTCScene) -> RTCSceneFlags;
    fn rtcGetSceneBounds(scene: RTCScene, bounds_o: *mut RTCBounds);
    fn rtcPointQuery(scene: RTCScene, query: *mut c_void, context: *mut c_void, query_func: RTCPointQueryFunction, user_ptr: *mut c_void) -> bool;
    fn rtcCommitGeometry(geometry: RTCGeometry);
    fn rtcGetGeometryBufferData(geometry: RTCGeometry, ty: RTCBufferType, slot: u32) -> *mut c_void;
    fn rtcUpdateGeometryBuffer(geometry: RTCGeometry, ty: RTCBufferType, slot: u32);
    fn rtcSetGeometryBuildQuality(geometry: RTCGeometry, quality: RTCBuildQuality);
    fn rtcSetGeometryUserData(geometry: RTCGeometry, ptr: *mut c_void);
    fn rtcGetGeometryUserData(geometry: RTCGeometry) -> *mut c_void;
    fn rtcSetGeometryTimeStepCount(geometry: RTCGeometry, time_step_count: u32);
    fn rtcSetGeometryTimeRange(geometry: RTCGeometry, start_time: f32, end_time: f32);
    fn rtcSetGeometryVertexAttributeCount(geometry: RTCGeometry, count: u32);
    fn rtcInterpolate(args: *const c_void);
    fn rtcSetGeometryInstancedScene(geometry: RTCGeometry, scene: RTCScene);
    fn rtcSetGeometrySubdivisionMode(geometry: RTCGeometry, topology_id: u32, mode: RTCSubdivisionMode);
    fn rtcSetGeometryTessellationRate(geometry: RTCGeometry, rate: f32);
    fn rtcSetGeometryTopologyCount(geometry: RTCGeometry, count: u32);
    fn rtcSetGeometryTransform(geometry: RTCGeometry, time_step: u32, format: RTCFormat, xfm: *const c_void);
    fn rtcSetGeometryTransformQuaternion(geometry: RTCGeometry, time_step: u32, qd: *const c_void);
    fn rtcSetGeometryVertexAttributeTopology(geometry: RTCGeometry, attribute_id: u32, topology_id: u32);
    fn rtcGetGeometryFace(geometry: RTCGeometry, edge_id: u32) -> u32;
    fn rtcGetGeometryFirstHalfEdge(geometry: RTCGeometry, face_id: u32) -> u32;
    fn rtcGetGeometryNextHalfEdge(geometry: RTCGeometry, edge_id: u32) -> u32;
    fn rtcGetGeometryPreviousHalfEdge(geometry: RTCGeometry, edge_id: u32) -> u32;
    fn rtcGetGeometryOppositeHalfEdge(geometry: RTCGeometry, topology_id: u32, edge_id: u32) -> u32;
    fn rtcGetSceneDevice(scene: RTCScene) -> RTCDevice;
    fn rtcGetGeometryThreadSafe(scene: RTCScene, geom_id: u32) -> RTCGeometry;
    fn rtcGetSceneLinearBounds(scene: RTCScene, bounds_o: *mut RTCLinearBounds);
    fn rtcPointQuery4(valid: *const i32, scene: RTCScene, query: *mut c_void, context: *mut c_void, query_func: RTCPointQueryFunction, user_ptr: *mut *mut c_void) -> bool;
    fn rtcPointQuery8(valid: *const i32, scene: RTCScene, query: *mut c_void, context: *mut c_void, query_func: RTCPointQueryFunction, user_ptr: *mut *mut c_void) -> bool;
    fn rtcPointQuery16(valid: *const i32, scene: RTCScene, query: *mut c_void, context: *mut c_void, query_func: RTCPointQueryFunction, user_ptr: *mut *mut c_void) -> bool;
    fn rtcCollide(scene0: RTCScene, scene1: RTCScene, callback: RTCCollideFunc, user_ptr: *mut c_void);
    fn rtcNewBuffer(device: RTCDevice, byte_size: usize) -> RTCBuffer;
    fn rtcNewSharedBuffer(device: RTCDevice, ptr: *mut c_void, byte_size: usize) -> RTCBuffer;
    fn rtcGetBufferData(buffer: RTCBuffer) -> *mut c_void;
    fn rtcRetainBuffer(buffer: RTCBuffer);
    fn rtcReleaseBuffer(buffer: RTCBuffer);
    fn rtcSetGeometryMaxRadiusScale(geometry: RTCGeometry, max_radius_scale: f32);
    fn rtcSetGeometryPointQueryFunction(geometry: RTCGeometry, point_query: RTCPointQueryFunction);
    fn rtcSetGeometryUserPrimitiveCount(geometry: RTCGeometry, count: u32);
    fn rtcSetGeometryBoundsFunction(geometry: RTCGeometry, bounds: RTCBoundsFunction, user_ptr: *mut c_void);
    fn rtcSetGeometryIntersectFunction(geometry: RTCGeometry, intersect: RTCIntersectFunctionN);
    fn rtcSetGeometryOccludedFunction(geometry: RTCGeometry, occluded: RTCOccludedFunctionN);
    fn rtcSetGeometryDisplacementFunction(geometry: RTCGeometry, displacement: RTCDisplacementFunctionN);
    fn rtcGetGeometryTransform(geometry: RTCGeometry, time: f32, format: RTCFormat, xfm: *mut c_void);
    fn rtcInterpolateN(args: *const c_void);
    fn rtcFilterIntersection(args: *const c_void, filter_args: *const RTCFilterFunctionNArguments);
    fn rtcFilterOcclusion(args: *const c_void, filter_args: *const RTCFilterFunctionNArguments);
    fn rtcNewBVH(device: RTCDevice) -> RTCBVH;
    fn rtcBuildBVH(args: *const RTCBuildArguments) -> *mut c_void;
    fn rtcThreadLocalAlloc(allocator: RTCThreadLocalAllocator, bytes: usize, align: usize) -> *mut c_void;
    fn rtcRetainBVH(bvh: RTCBVH);
    fn rtcReleaseBVH(bvh: RTCBVH);
    fn rtcMakeStaticBVH(bvh: RTCBVH);
    fn rtcEnableGeometry(geometry: RTCGeometry);
    fn rtcDisableGeometry(geometry: RTCGeometry);
    fn rtcSetGeometryMask(geometry: RTCGeometry, mask: u32);
    fn rtcSetGeometryIntersectFilterFunction(geometry: RTCGeometry, filter: RTCFilterFunctionN);
    fn rtcSetGeometryOccludedFilterFunction(geometry: RTCGeometry, filter: RTCFilterFunctionN);
    fn rtcRetainGeometry(geometry: RTCGeometry);
    fn rtcReleaseGeometry(geometry: RTCGeometry);
    fn rtcNewScene(device: RTCDevice) -> RTCScene;
    fn rtcRetainScene(scene: RTCScene);
    fn rtcReleaseScene(scene: RTCScene);
    fn rtcAttachGeometry(scene: RTCScene, geometry: RTCGeometry) -> u32;
    fn rtcAttachGeometryByID(scene: RTCScene, geometry: RTCGeometry, geom_id: u32);
    fn rtcDetachGeometry(scene: RTCScene, geom_id: u32);
    fn rtcCommitScene(scene: RTCScene);
    fn rtcJoinCommitScene(scene: RTCScene);
    fn rtcNewGeometry(device: RTCDevice, ty: RTCGeometryType) -> RTCGeometry;
    fn rtcSetNewGeometryBuffer(geometry: RTCGeometry, ty: RTCBufferType, slot: u32, format: RTCFormat, byte_stride: usize, item_count: usize) -> *mut c_void;
    fn rtcSetSharedGeometryBuffer(geometry: RTCGeometry, ty: RTCBufferType, slot: u32, format: RTCFormat, ptr: *const c_void, byte_offset: usize, byte_stride: usize, item_count: usize);
    fn rtcSetGeometryBuffer(geometry: RTCGeometry, ty: RTCBufferType, slot: u32, format: RTCFormat, buffer: RTCBuffer, byte_offset: usize, byte_stride: usize, item_count: usize);
    fn rtcIntersect1(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit);
    fn rtcOccluded1(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay);
    fn rtcIntersect1M(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit, m: u32, byte_stride: usize);
    fn rtcOccluded1M(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay, m: u32, byte_stride: usize);
    fn rtcIntersect1Mp(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut *mut RTCRayHit, m: u32);
    fn rtcOccluded1Mp(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut *mut RTCRay, m: u32);
    fn rtcIntersect4(valid: *const i32, scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit4);
    fn rtcIntersect8(valid: *const i32, scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit8);
    fn rtcIntersect16(valid: *const i32, scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut RTCRayHit16);
    fn rtcOccluded4(valid: *const i32, scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay4);
    fn rtcOccluded8(valid: *const i32, scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay8);
    fn rtcOccluded16(valid: *const i32, scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut RTCRay16);
    fn rtcIntersectNM(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *mut c_void, n: u32, m: u32, byte_stride: usize);
    fn rtcOccludedNM(scene: RTCScene, context: *mut RTCIntersectContext, ray: *mut c_void, n: u32, m: u32, byte_stride: usize);
    fn rtcIntersectNp(scene: RTCScene, context: *mut RTCIntersectContext, rayhit: *const RTCRayHitNp, n: u32);
    fn rtcOccludedNp(scene: RTCScene, context: *mut RTCIntersectContext, ray: *const RTCRayNp, n: u32);
}

static REAL: OnceLock<Result<Real, String>> = OnceLock::new();

/// The real library's functions, loaded at the first need (the error is
/// the process's: a library that could not be loaded is not tried again).
pub fn real() -> Result<&'static Real, &'static str> {
    REAL.get_or_init(Real::load)
        .as_ref()
        .map_err(|e| e.as_str())
}
