//! Buffer objects (`rtcNewBuffer`, `rtcNewSharedBuffer`) and BVH objects
//! (`rtcNewBVH`).
//!
//! A buffer is a reference-counted block of bytes, owned here or the
//! application's; a geometry's buffer views (`rtcSetGeometryBuffer`, and
//! `rtcSetNewGeometryBuffer`, which makes a buffer of its own) each hold a
//! reference, so a buffer the application has released stays alive, as in
//! Embree, while a geometry still reads from it.
//!
//! A BVH object exists only so that `rtcBuildBVH`, which swap mode does not
//! provide, has a device to report to through the application's error
//! callback; it is counted like the other handles.

use std::ffi::c_void;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use crate::base::abi::*;
use crate::base::boundary::{Fail, Res, Tagged, BUFFER_TAG, BVH_TAG, DEAD};
use crate::base::device::Device;

#[repr(C)]
pub struct BufferObject {
    magic: AtomicU64,
    pub device: Arc<Device>,
    ptr: *mut u8,
    pub bytes: usize,
    /// The memory of a buffer made here: 16-byte words, so 16-byte
    /// aligned, with 16 bytes to spare so that a last FLOAT3 item can be
    /// read as 16 bytes, as Embree allows.
    _owned: Option<Box<[u128]>>,
}

// SAFETY: the object only holds an address; owned memory is written only
// by the application through the pointer it was given, shared memory is
// the application's, which Embree's contract keeps valid and unwritten
// while a commit reads it.
unsafe impl Send for BufferObject {}
// SAFETY: as above; nothing here is written after construction but the
// atomic tag.
unsafe impl Sync for BufferObject {}

impl Tagged for BufferObject {
    const TAG: u64 = BUFFER_TAG;
    const WHAT: &'static str = "buffer";
    fn tag(&self) -> &AtomicU64 {
        &self.magic
    }
}

impl Drop for BufferObject {
    fn drop(&mut self) {
        self.magic.store(DEAD, Ordering::Relaxed);
    }
}

impl BufferObject {
    /// `rtcNewBuffer`: `bytes` zeroed bytes owned here.
    pub fn new(device: Arc<Device>, bytes: usize) -> Res<BufferObject> {
        let words = bytes
            .checked_add(16)
            .map(|b| b.div_ceil(16))
            .ok_or_else(|| Fail::invalid(format!("buffer of {bytes} bytes")).on(&device))?;
        let mut mem = Vec::new();
        mem.try_reserve_exact(words).map_err(|_| {
            Fail::new(RTC_ERROR_OUT_OF_MEMORY, format!("buffer of {bytes} bytes")).on(&device)
        })?;
        mem.resize(words, 0u128);
        let mut mem = mem.into_boxed_slice();
        Ok(BufferObject {
            magic: AtomicU64::new(BUFFER_TAG),
            device,
            ptr: mem.as_mut_ptr() as *mut u8,
            bytes,
            _owned: Some(mem),
        })
    }

    /// `rtcNewSharedBuffer`: the application's `bytes` at `ptr`; a NULL
    /// `ptr` makes an owned buffer, as Embree's `Buffer` does.
    pub fn shared(device: Arc<Device>, ptr: *mut c_void, bytes: usize) -> Res<BufferObject> {
        if ptr.is_null() {
            return BufferObject::new(device, bytes);
        }
        Ok(BufferObject {
            magic: AtomicU64::new(BUFFER_TAG),
            device,
            ptr: ptr as *mut u8,
            bytes,
            _owned: None,
        })
    }

    pub fn data(&self) -> *mut c_void {
        self.ptr as *mut c_void
    }
}

#[repr(C)]
pub struct Bvh {
    magic: AtomicU64,
    pub device: Arc<Device>,
}

impl Tagged for Bvh {
    const TAG: u64 = BVH_TAG;
    const WHAT: &'static str = "BVH";
    fn tag(&self) -> &AtomicU64 {
        &self.magic
    }
}

impl Drop for Bvh {
    fn drop(&mut self) {
        self.magic.store(DEAD, Ordering::Relaxed);
    }
}

impl Bvh {
    pub fn new(device: Arc<Device>) -> Bvh {
        Bvh {
            magic: AtomicU64::new(BVH_TAG),
            device,
        }
    }
}
