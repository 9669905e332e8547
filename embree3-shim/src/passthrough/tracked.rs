//! The passthrough side of the calls whose effect the passthrough modes
//! must know (scenes' and geometries' references, geometry types, buffers, attachments,
//! masks, filters and enabling, commits): each
//! forwards to the real function, then tells [`super::Pass`]. The
//! noting never unwinds into C: it runs inside the panic boundary
//! ([`rsa::ffi::boundary::catch`]).
//!
//! Each function has the contract of the Embree function of its name.
#![allow(clippy::missing_safety_doc)]
#![allow(clippy::too_many_arguments)]
#![allow(non_snake_case)]

use std::ffi::c_void;

use crate::base::abi::*;

use super::Pass;

fn note(f: impl FnOnce()) {
    if rsa::ffi::boundary::catch(f).is_err() {
        eprintln!("rsa_embree3: internal error while noting a call in passthrough mode");
    }
}

pub unsafe fn rtcNewGeometry(p: &Pass, device: RTCDevice, ty: RTCGeometryType) -> RTCGeometry {
    // SAFETY: the caller's arguments (the same for all below).
    let g = unsafe { (p.real.rtcNewGeometry)(device, ty) };
    note(|| p.new_geometry(g, ty));
    g
}

pub unsafe fn rtcSetNewGeometryBuffer(
    p: &Pass,
    geometry: RTCGeometry,
    ty: RTCBufferType,
    slot: u32,
    format: RTCFormat,
    byte_stride: usize,
    item_count: usize,
) -> *mut c_void {
    // SAFETY: as above.
    let b = unsafe {
        (p.real.rtcSetNewGeometryBuffer)(geometry, ty, slot, format, byte_stride, item_count)
    };
    note(|| {
        p.set_buffer(
            geometry,
            ty,
            slot,
            format,
            b as *const u8,
            byte_stride,
            item_count,
            false,
        )
    });
    b
}

pub unsafe fn rtcSetSharedGeometryBuffer(
    p: &Pass,
    geometry: RTCGeometry,
    ty: RTCBufferType,
    slot: u32,
    format: RTCFormat,
    ptr: *const c_void,
    byte_offset: usize,
    byte_stride: usize,
    item_count: usize,
) {
    // SAFETY: as above.
    unsafe {
        (p.real.rtcSetSharedGeometryBuffer)(
            geometry,
            ty,
            slot,
            format,
            ptr,
            byte_offset,
            byte_stride,
            item_count,
        )
    };
    let first = (ptr as *const u8).wrapping_add(byte_offset);
    note(|| {
        p.set_buffer(
            geometry,
            ty,
            slot,
            format,
            first,
            byte_stride,
            item_count,
            false,
        )
    });
}

pub unsafe fn rtcSetGeometryBuffer(
    p: &Pass,
    geometry: RTCGeometry,
    ty: RTCBufferType,
    slot: u32,
    format: RTCFormat,
    buffer: *mut c_void,
    byte_offset: usize,
    byte_stride: usize,
    item_count: usize,
) {
    // SAFETY: as above.
    unsafe {
        (p.real.rtcSetGeometryBuffer)(
            geometry,
            ty,
            slot,
            format,
            buffer,
            byte_offset,
            byte_stride,
            item_count,
        )
    };
    note(|| {
        p.set_buffer(
            geometry,
            ty,
            slot,
            format,
            std::ptr::null(),
            byte_stride,
            item_count,
            true,
        )
    });
}

pub unsafe fn rtcAttachGeometry(p: &Pass, scene: RTCScene, geometry: RTCGeometry) -> u32 {
    // SAFETY: as above.
    let id = unsafe { (p.real.rtcAttachGeometry)(scene, geometry) };
    note(|| p.attach(scene, geometry, id));
    id
}

pub unsafe fn rtcAttachGeometryByID(
    p: &Pass,
    scene: RTCScene,
    geometry: RTCGeometry,
    geom_id: u32,
) {
    // SAFETY: as above.
    unsafe { (p.real.rtcAttachGeometryByID)(scene, geometry, geom_id) };
    note(|| p.attach(scene, geometry, geom_id));
}

pub unsafe fn rtcDetachGeometry(p: &Pass, scene: RTCScene, geom_id: u32) {
    // SAFETY: as above.
    unsafe { (p.real.rtcDetachGeometry)(scene, geom_id) };
    note(|| p.detach(scene, geom_id));
}

pub unsafe fn rtcRetainGeometry(p: &Pass, geometry: RTCGeometry) {
    // SAFETY: as above.
    unsafe { (p.real.rtcRetainGeometry)(geometry) };
    note(|| p.retain_geometry(geometry));
}

pub unsafe fn rtcReleaseGeometry(p: &Pass, geometry: RTCGeometry) {
    // Noted first: once released, the address may be a new geometry's.
    note(|| p.release_geometry(geometry));
    // SAFETY: as above.
    unsafe { (p.real.rtcReleaseGeometry)(geometry) };
}

pub unsafe fn rtcNewScene(p: &Pass, device: RTCDevice) -> RTCScene {
    // SAFETY: as above.
    let s = unsafe { (p.real.rtcNewScene)(device) };
    note(|| p.new_scene(s));
    s
}

pub unsafe fn rtcRetainScene(p: &Pass, scene: RTCScene) {
    // SAFETY: as above.
    unsafe { (p.real.rtcRetainScene)(scene) };
    note(|| p.retain_scene(scene));
}

pub unsafe fn rtcReleaseScene(p: &Pass, scene: RTCScene) {
    // Noted first: once released, the address may be a new scene's.
    note(|| p.release_scene(scene));
    // SAFETY: as above.
    unsafe { (p.real.rtcReleaseScene)(scene) };
}

pub unsafe fn rtcEnableGeometry(p: &Pass, geometry: RTCGeometry) {
    // SAFETY: as above.
    unsafe { (p.real.rtcEnableGeometry)(geometry) };
    note(|| p.geometry_state(geometry, |g| g.enabled = true));
}

pub unsafe fn rtcDisableGeometry(p: &Pass, geometry: RTCGeometry) {
    // SAFETY: as above.
    unsafe { (p.real.rtcDisableGeometry)(geometry) };
    note(|| p.geometry_state(geometry, |g| g.enabled = false));
}

pub unsafe fn rtcSetGeometryMask(p: &Pass, geometry: RTCGeometry, mask: u32) {
    // SAFETY: as above.
    unsafe { (p.real.rtcSetGeometryMask)(geometry, mask) };
    note(|| p.geometry_state(geometry, |g| g.mask = mask));
}

pub unsafe fn rtcSetGeometryIntersectFilterFunction(
    p: &Pass,
    geometry: RTCGeometry,
    filter: RTCFilterFunctionN,
) {
    // SAFETY: as above.
    unsafe { (p.real.rtcSetGeometryIntersectFilterFunction)(geometry, filter) };
    note(|| p.geometry_state(geometry, |g| g.intersect_filter = filter.is_some()));
}

pub unsafe fn rtcSetGeometryOccludedFilterFunction(
    p: &Pass,
    geometry: RTCGeometry,
    filter: RTCFilterFunctionN,
) {
    // SAFETY: as above.
    unsafe { (p.real.rtcSetGeometryOccludedFilterFunction)(geometry, filter) };
    note(|| p.geometry_state(geometry, |g| g.occluded_filter = filter.is_some()));
}

pub unsafe fn rtcCommitScene(p: &Pass, scene: RTCScene) {
    let began = std::time::Instant::now();
    // SAFETY: as above.
    unsafe { (p.real.rtcCommitScene)(scene) };
    // SAFETY: as above; the flags decide the replay's triangle test.
    let flags = unsafe { (p.real.rtcGetSceneFlags)(scene) };
    note(|| p.committed(scene, flags, began));
}

pub unsafe fn rtcJoinCommitScene(p: &Pass, scene: RTCScene) {
    let began = std::time::Instant::now();
    // SAFETY: as above.
    unsafe { (p.real.rtcJoinCommitScene)(scene) };
    // SAFETY: as above; the flags decide the replay's triangle test.
    let flags = unsafe { (p.real.rtcGetSceneFlags)(scene) };
    note(|| p.committed(scene, flags, began));
}
