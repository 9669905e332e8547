//! Debian's Embree 3 (`libembree3.so.3`), loaded at run time, and a safe
//! wrapper over one committed Embree scene.
//!
//! There is no link-time dependency: the library builds and runs without
//! Embree, and [`EmbreeScene::new`] fails with [`Status::ErrUnavailable`]
//! (naming the library and the package to install) when it cannot be loaded.
//! All `unsafe` code of the Embree binding lives in this folder: the
//! opening of the library in `load.rs` (shared with the Embree shim), the
//! ABI in `sys.rs`, the wrapper and the callbacks here.
//!
//! What goes to Embree is decided by the caller (see `accel::embree`): a list
//! of triangles, each answering for a scene id (triangles, and polygons cut
//! into triangles), which become one `RTC_GEOMETRY_TYPE_TRIANGLE` geometry
//! (geomID 0), and a list of scene ids that become one
//! `RTC_GEOMETRY_TYPE_USER` geometry (geomID 1) whose bounds, intersect and
//! occluded callbacks call the library's own primitives. Those callbacks run
//! once per candidate primitive under `rtcIntersect1` / `rtcOccluded1`, so a
//! query may hand them a tester (the counted [`crate::stats::Ctx::test`]):
//! Embree's tests of user primitives are then counted exactly, and repeated
//! K times like every other RSA's. Its triangle tests happen inside Embree
//! and cannot be counted.
//!
//! The query context is extended the way Embree documents it: our
//! `RTCIntersectContext` is the first field of a larger `repr(C)`
//! struct, and the callbacks cast the context pointer they receive back to
//! it. That struct carries the tester, the primitive table, the best user
//! hit (with the library's own `u`, `v` and normal) and any panic raised by
//! a callback, which is resumed once Embree has returned: no unwinding ever
//! crosses Embree's C++ frames.

pub mod abi;
pub mod load;
mod sys;

use std::any::Any;
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicIsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use glam::Vec3;

use crate::error::{Error, Result, Status};
use crate::geometry::{Aabb, Hit, Primitive, Ray};

use sys::*;

pub use load::LIBRARY;

/// geomID of the triangle geometry.
const GEOM_TRIANGLES: u32 = 0;
/// geomID of the user geometry.
const GEOM_USER: u32 = 1;

static API: OnceLock<Api> = OnceLock::new();

/// The loaded API. A failure is not remembered: a later call (after
/// `apt-get install libembree-dev`, say) tries again.
fn api() -> Result<&'static Api> {
    if let Some(a) = API.get() {
        return Ok(a);
    }
    let a = load::embree()
        .and_then(Api::resolve)
        .map_err(|e| unavailable(LIBRARY, &e))?;
    Ok(API.get_or_init(|| a))
}

fn unavailable(library: &str, why: &str) -> Error {
    Error::new(
        Status::ErrUnavailable,
        format!(
            "Debian's Embree 3 ({library}) could not be loaded: {why}; install it with \
             `apt-get install libembree-dev` (or just the library, libembree3-3)"
        ),
    )
}

/// Whether Embree can be loaded here, or the error that says why not.
pub fn available() -> Result<()> {
    api().map(|_| ())
}

/// Embree's build quality (`RTCBuildQuality`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quality {
    Low,
    Medium,
    High,
}

impl Quality {
    pub fn name(self) -> &'static str {
        match self {
            Quality::Low => "low",
            Quality::Medium => "medium",
            Quality::High => "high",
        }
    }

    pub fn parse(v: &str) -> Option<Quality> {
        match v {
            "low" => Some(Quality::Low),
            "medium" => Some(Quality::Medium),
            "high" => Some(Quality::High),
            _ => None,
        }
    }

    fn rtc(self) -> RTCBuildQuality {
        match self {
            Quality::Low => RTC_BUILD_QUALITY_LOW,
            Quality::Medium => RTC_BUILD_QUALITY_MEDIUM,
            Quality::High => RTC_BUILD_QUALITY_HIGH,
        }
    }
}

/// How the device and the scene are made.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Build threads (`rtcNewDevice("threads=N")`); queries run on the
    /// caller's threads whatever this is.
    pub threads: u32,
    pub quality: Quality,
    /// `RTC_SCENE_FLAG_ROBUST`: no traversal optimisations that lose
    /// accuracy (and a watertight triangle test).
    pub robust: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            threads: 1,
            quality: Quality::Medium,
            robust: true,
        }
    }
}

/// What goes to Embree: triangles with the scene id each answers for, and
/// the scene ids of the primitives handled by the user geometry.
#[derive(Debug, Clone, Default)]
pub struct Layout {
    pub triangles: Vec<[Vec3; 3]>,
    pub triangle_ids: Vec<u32>,
    pub user_ids: Vec<u32>,
}

/// Embree's bound on every coordinate of a ray's origin and direction
/// (`FLT_LARGE` of its `common/math/constants.h`, which `RayK::valid()`
/// checks).
const EMBREE_LARGE: f32 = 1.844e18;

/// Directions whose largest component is below this are scaled up before
/// they go to Embree (see `EmbreeScene::segment`).
const DIR_SMALL: f32 = 1.0 / (1u64 << 20) as f32;

/// What Embree is given for one query.
enum Segment {
    /// This ray, whose `t` is `(t_embree + shift) / scale` in the caller's
    /// units.
    Embree {
        org: Vec3,
        dir: Vec3,
        tnear: f32,
        tfar: f32,
        shift: f32,
        scale: f64,
    },
    /// Nothing can be hit.
    Empty,
    /// Embree cannot take the ray.
    Outside,
}

/// A tester: one intersection test of scene object `id` (its hit carries
/// `id`). `None` in a query means the raw, uncounted `Primitive::intersect`.
pub type Tester<'a> = &'a mut dyn FnMut(u32, &Ray) -> Option<Hit>;

/// What the callbacks need from the scene; boxed so that its address, given
/// to Embree as user data, never moves.
struct Shared {
    prims: Arc<[Primitive]>,
    user_ids: Vec<u32>,
    /// A panic of a bounds callback during the build.
    build_panic: Mutex<Option<String>>,
}

/// Where the device's error callback writes.
struct ErrorSink {
    messages: Mutex<Vec<String>>,
}

/// The bytes the device holds, kept by its memory monitor callback: the
/// only way Embree tells what its structure takes.
struct MemorySink {
    bytes: AtomicIsize,
}

/// What Embree allocated for one scene, by its memory monitor.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EmbreeMemory {
    /// The geometry buffers Embree was asked for (the triangles' vertices
    /// and indices, copied in) and the geometry objects.
    pub buffers: usize,
    /// What the commit allocated and still holds: the BVH, its leaves
    /// (with their own copies of the triangles) and the allocator's slack.
    pub structure: usize,
}

/// One committed Embree scene over the library's primitives.
pub struct EmbreeScene {
    api: &'static Api,
    device: RTCDevice,
    scene: RTCScene,
    // Dropped after the scene and device (see `Drop`); their addresses
    // were given to Embree.
    shared: Box<Shared>,
    errors: Box<ErrorSink>,
    memory_sink: Box<MemorySink>,
    memory: EmbreeMemory,
    triangle_ids: Vec<u32>,
    bounds: Aabb,
    version: u32,
    tasking: isize,
    ray_masks: bool,
}

// SAFETY: an EmbreeScene is immutable once `new` has returned (the scene is
// committed, and no method changes it or the device). Embree documents
// rtcIntersect1 / rtcOccluded1 on a committed scene as thread-safe, and
// the callbacks only read `Shared` (immutable after the build; its
// `build_panic` is a Mutex) and write into the per-query context of the
// calling thread. The primitives are Send + Sync. Releasing (Drop) needs
// exclusive ownership, which Rust guarantees.
unsafe impl Send for EmbreeScene {}
// SAFETY: as for Send: every `&self` method is a query on a committed scene.
unsafe impl Sync for EmbreeScene {}

/// The per-query context: Embree's own first, so that the pointer Embree
/// hands to the callbacks is also a pointer to this.
#[repr(C)]
struct QueryCtx<'s, 't> {
    base: RTCIntersectContext,
    shared: &'s Shared,
    test: Option<Tester<'t>>,
    /// The last user hit accepted (so the closest one when a user primitive
    /// is the final answer), with the library's `u`, `v`, normal and id.
    user_hit: Option<Hit>,
    panic: Option<Box<dyn Any + Send>>,
}

impl QueryCtx<'_, '_> {
    fn test(&mut self, id: u32, ray: &Ray) -> Option<Hit> {
        match self.test.as_mut() {
            Some(t) => t(id, ray),
            None => self.shared.prims[id as usize].intersect(ray).map(|mut h| {
                h.id = id;
                h
            }),
        }
    }
}

unsafe extern "C" fn on_error(user: *mut c_void, code: RTCError, msg: *const c_char) {
    let _ = catch_unwind(|| {
        // SAFETY: `user` is the ErrorSink registered with this device in
        // `EmbreeScene::new`; it lives until after the device is released.
        let sink = unsafe { &*(user as *const ErrorSink) };
        let text = if msg.is_null() {
            String::new()
        } else {
            // SAFETY: Embree passes a NUL-terminated message, valid during
            // the call.
            unsafe { CStr::from_ptr(msg) }
                .to_string_lossy()
                .into_owned()
        };
        let mut m = sink.messages.lock().unwrap_or_else(|e| e.into_inner());
        m.push(format!("{}: {text}", error_name(code)));
    });
}

unsafe extern "C" fn on_memory(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: `user` is the MemorySink registered with this device in
    // `EmbreeScene::new`; it lives until after the device is released. An
    // atomic add cannot unwind.
    let sink = unsafe { &*(user as *const MemorySink) };
    sink.bytes.fetch_add(bytes, Ordering::Relaxed);
    true
}

unsafe extern "C" fn bounds_cb(args: *const RTCBoundsFunctionArguments) {
    // SAFETY: Embree passes valid arguments for the duration of the call;
    // the geometry's user data is the boxed `Shared` of the scene being
    // built, alive until the scene is released.
    let args = unsafe { &*args };
    let shared = unsafe { &*(args.geometry_user_ptr as *const Shared) };
    let b = catch_unwind(AssertUnwindSafe(|| {
        shared.prims[shared.user_ids[args.prim_id as usize] as usize].bounds()
    }));
    let b = match b {
        Ok(b) => b,
        Err(p) => {
            let mut slot = shared.build_panic.lock().unwrap_or_else(|e| e.into_inner());
            slot.get_or_insert_with(|| panic_message(&*p));
            Aabb::new(Vec3::ZERO, Vec3::ZERO)
        }
    };
    let out = RTCBounds {
        lower_x: b.lo.x,
        lower_y: b.lo.y,
        lower_z: b.lo.z,
        align0: 0.0,
        upper_x: b.hi.x,
        upper_y: b.hi.y,
        upper_z: b.hi.z,
        align1: 0.0,
    };
    // SAFETY: `bounds_o` points to one writable RTCBounds.
    unsafe { args.bounds_o.write(out) };
}

/// Read lane `i` of an `RTCRayN` (structure of arrays, N lanes).
///
/// # Safety
/// `ray` must point to a valid `RTCRayN` of `n` lanes and `i < n`.
unsafe fn read_ray(ray: *const f32, n: usize, i: usize) -> Ray {
    // SAFETY: the caller's contract; every field index is below 12 * n.
    let f = |k: usize| unsafe { *ray.add(k * n + i) };
    Ray {
        org: Vec3::new(f(soa::ORG_X), f(soa::ORG_Y), f(soa::ORG_Z)),
        dir: Vec3::new(f(soa::DIR_X), f(soa::DIR_Y), f(soa::DIR_Z)),
        tmin: f(soa::TNEAR),
        tmax: f(soa::TFAR),
    }
}

unsafe extern "C" fn intersect_cb(args: *const RTCIntersectFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for the duration of the call.
    // The context is the `base` of a `QueryCtx` (every query of the scene
    // goes through `EmbreeScene::query`, which passes exactly that), at
    // offset 0 of a repr(C) struct, and nothing else accesses that
    // QueryCtx while Embree runs.
    let args = unsafe { &*args };
    let q = unsafe { &mut *(args.context as *mut QueryCtx) };
    if q.panic.is_some() {
        return;
    }
    let n = args.n as usize;
    let rh = args.rayhit as *mut f32;
    for i in 0..n {
        // SAFETY: `valid` has N entries; `rayhit` is an RTCRayHitN of N
        // lanes, which starts with its RTCRayN.
        let h = match unsafe { test_lane(q, args.valid, rh, n, i, args.prim_id) } {
            Lane::Hit(h) => h,
            Lane::Inactive | Lane::Missed => continue,
            Lane::Panicked => return,
        };
        // SAFETY: writes stay inside lane i of the RTCRayHitN: the ray's
        // tfar, then the hit fields, which start 12 * N floats in.
        unsafe {
            *rh.add(soa::TFAR * n + i) = h.t;
            let hit = rh.add(soa::HIT * n);
            *hit.add(soa::NG_X * n + i) = h.normal.x;
            *hit.add(soa::NG_Y * n + i) = h.normal.y;
            *hit.add(soa::NG_Z * n + i) = h.normal.z;
            *hit.add(soa::U * n + i) = h.u;
            *hit.add(soa::V * n + i) = h.v;
            let hu = hit as *mut u32;
            *hu.add(soa::PRIM_ID * n + i) = args.prim_id;
            *hu.add(soa::GEOM_ID * n + i) = args.geom_id;
            *hu.add(soa::INST_ID * n + i) = q.base.inst_id[0];
        }
        // Queries are issued one ray at a time (N = 1), so lane 0 is the
        // query's ray.
        if i == 0 {
            q.user_hit = Some(h);
        }
    }
}

unsafe extern "C" fn occluded_cb(args: *const RTCOccludedFunctionNArguments) {
    // SAFETY: as in `intersect_cb`; `ray` is an RTCRayN of N lanes.
    let args = unsafe { &*args };
    let q = unsafe { &mut *(args.context as *mut QueryCtx) };
    if q.panic.is_some() {
        return;
    }
    let n = args.n as usize;
    let r = args.ray as *mut f32;
    for i in 0..n {
        // SAFETY: `valid` has N entries; `ray` is an RTCRayN of N lanes.
        match unsafe { test_lane(q, args.valid, r, n, i, args.prim_id) } {
            Lane::Hit(_) => {
                // SAFETY: lane i's tfar; -inf is Embree's "occluded".
                unsafe { *r.add(soa::TFAR * n + i) = f32::NEG_INFINITY };
            }
            Lane::Inactive | Lane::Missed => {}
            Lane::Panicked => return,
        }
    }
}

/// What the test of one lane of a user-geometry callback found.
enum Lane {
    /// Not active in `valid` (-1 marks an active lane).
    Inactive,
    /// No hit within the lane's ray interval.
    Missed,
    /// A hit within it.
    Hit(Hit),
    /// The test panicked: the panic is kept in the query's context, to be
    /// resumed once Embree has returned, and the callback returns.
    Panicked,
}

/// Test lane `i` of a user-geometry callback's rays against its primitive
/// `prim` (the tester of the query, or the library's own test).
///
/// # Safety
/// `valid` has `n` entries and `rays` is an `RTCRayN` of `n` lanes (or the
/// start of an `RTCRayHitN`).
unsafe fn test_lane(
    q: &mut QueryCtx,
    valid: *const i32,
    rays: *const f32,
    n: usize,
    i: usize,
    prim: u32,
) -> Lane {
    // SAFETY: the caller's contract.
    if unsafe { *valid.add(i) } != -1 {
        return Lane::Inactive;
    }
    // SAFETY: as above.
    let ray = unsafe { read_ray(rays, n, i) };
    match catch_unwind(AssertUnwindSafe(|| {
        let id = q.shared.user_ids[prim as usize];
        q.test(id, &ray)
    })) {
        Ok(Some(h)) if h.t > ray.tmin && h.t < ray.tmax => Lane::Hit(h),
        Ok(_) => Lane::Missed,
        Err(p) => {
            q.panic = Some(p);
            Lane::Panicked
        }
    }
}

fn panic_message(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic".to_string()
    }
}

/// Embree's ray of the segment, every mask bit set, at time 0.
#[inline(always)]
fn rtc_ray(org: Vec3, dir: Vec3, tnear: f32, tfar: f32) -> RTCRay {
    RTCRay {
        org_x: org.x,
        org_y: org.y,
        org_z: org.z,
        tnear,
        dir_x: dir.x,
        dir_y: dir.y,
        dir_z: dir.z,
        time: 0.0,
        tfar,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

impl EmbreeScene {
    /// Build and commit a scene. `prims` are the scene's primitives by id;
    /// every id in `layout` must index them.
    pub fn new(prims: Arc<[Primitive]>, layout: Layout, config: &Config) -> Result<EmbreeScene> {
        let api = api()?;
        if layout.triangles.len() != layout.triangle_ids.len() {
            return Err(Error::invalid(format!(
                "embree layout has {} triangles but {} triangle ids",
                layout.triangles.len(),
                layout.triangle_ids.len()
            )));
        }
        let n = prims.len();
        if let Some(&bad) = layout
            .triangle_ids
            .iter()
            .chain(&layout.user_ids)
            .find(|&&id| id as usize >= n)
        {
            return Err(Error::invalid(format!(
                "embree layout names id {bad}, but the scene has {n} primitives"
            )));
        }
        for (limit, what) in [
            (layout.triangles.len(), "triangles"),
            (layout.user_ids.len(), "user primitives"),
        ] {
            if limit > u32::MAX as usize {
                return Err(Error::invalid(format!(
                    "{limit} {what} exceed Embree's 32-bit primitive ids"
                )));
            }
        }
        let bounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.union(&p.bounds()));
        let config_text = CString::new(format!("threads={}", config.threads.max(1)))
            .map_err(|e| Error::invalid(e.to_string()))?;

        // SAFETY: rtcNewDevice takes a NUL-terminated config string; it
        // returns NULL on failure, with the error readable through
        // rtcGetDeviceError(NULL).
        let device = unsafe { (api.new_device)(config_text.as_ptr()) };
        if device.is_null() {
            // SAFETY: NULL asks for the thread's last device creation error.
            let code = unsafe { (api.get_device_error)(std::ptr::null_mut()) };
            return Err(Error::new(
                Status::ErrUnavailable,
                format!(
                    "embree: rtcNewDevice(\"{}\") failed: {}",
                    config_text.to_string_lossy(),
                    error_name(code)
                ),
            ));
        }
        let errors = Box::new(ErrorSink {
            messages: Mutex::new(Vec::new()),
        });
        // SAFETY: the device is valid; the sink outlives it (released in
        // Drop before the box is freed, or below on failure).
        unsafe {
            (api.set_device_error_function)(
                device,
                Some(on_error),
                &*errors as *const ErrorSink as *mut c_void,
            )
        };
        let memory_sink = Box::new(MemorySink {
            bytes: AtomicIsize::new(0),
        });
        // SAFETY: as for the error sink: valid device, and the sink
        // outlives it. The callback never unwinds and allows every
        // allocation.
        unsafe {
            (api.set_device_memory_monitor_function)(
                device,
                Some(on_memory),
                &*memory_sink as *const MemorySink as *mut c_void,
            )
        };
        // SAFETY: valid device; the properties are plain queries.
        let (version, tasking, ray_masks) = unsafe {
            (
                (api.get_device_property)(device, RTC_DEVICE_PROPERTY_VERSION),
                (api.get_device_property)(device, RTC_DEVICE_PROPERTY_TASKING_SYSTEM),
                (api.get_device_property)(device, RTC_DEVICE_PROPERTY_RAY_MASK_SUPPORTED),
            )
        };
        // SAFETY: valid device.
        let scene = unsafe { (api.new_scene)(device) };
        let shared = Box::new(Shared {
            prims,
            user_ids: layout.user_ids,
            build_panic: Mutex::new(None),
        });
        let mut me = EmbreeScene {
            api,
            device,
            scene,
            shared,
            errors,
            memory_sink,
            memory: EmbreeMemory::default(),
            triangle_ids: layout.triangle_ids,
            bounds,
            version: version.max(0) as u32,
            tasking,
            ray_masks: ray_masks != 0,
        };
        me.check("rtcNewScene")?;
        if me.scene.is_null() {
            return Err(Error::new(
                Status::ErrInternal,
                "embree: rtcNewScene returned NULL",
            ));
        }
        let flags = if config.robust {
            RTC_SCENE_FLAG_ROBUST
        } else {
            RTC_SCENE_FLAG_NONE
        };
        // SAFETY: valid scene, valid enum values.
        unsafe {
            (api.set_scene_build_quality)(me.scene, config.quality.rtc());
            (api.set_scene_flags)(me.scene, flags);
        }
        if !layout.triangles.is_empty() {
            me.add_triangles(&layout.triangles)?;
        }
        if !me.shared.user_ids.is_empty() {
            me.add_user()?;
        }
        let before_commit = me.held_bytes();
        // SAFETY: valid scene with committed geometries. The bounds
        // callback may run during the commit, on Embree's threads; it reads
        // `Shared` only.
        unsafe { (api.commit_scene)(me.scene) };
        me.check("rtcCommitScene")?;
        me.memory = EmbreeMemory {
            buffers: before_commit,
            structure: me.held_bytes().saturating_sub(before_commit),
        };
        if let Some(p) = me
            .shared
            .build_panic
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            return Err(Error::new(
                Status::ErrInternal,
                format!("embree: a bounds callback panicked during the build: {p}"),
            ));
        }
        Ok(me)
    }

    /// The bytes the device holds now, by its memory monitor.
    fn held_bytes(&self) -> usize {
        self.memory_sink.bytes.load(Ordering::Relaxed).max(0) as usize
    }

    /// What Embree allocated for this scene, split at the commit.
    pub fn memory(&self) -> EmbreeMemory {
        self.memory
    }

    /// The errors Embree reported since the last check, as one error.
    fn check(&self, call: &str) -> Result<()> {
        // SAFETY: valid device.
        let code = unsafe { (self.api.get_device_error)(self.device) };
        let msgs: Vec<String> = std::mem::take(
            &mut *self
                .errors
                .messages
                .lock()
                .unwrap_or_else(|e| e.into_inner()),
        );
        if code == RTC_ERROR_NONE && msgs.is_empty() {
            return Ok(());
        }
        let status = if code == RTC_ERROR_OUT_OF_MEMORY {
            Status::ErrNoMemory
        } else {
            Status::ErrInternal
        };
        let detail = if msgs.is_empty() {
            error_name(code).to_string()
        } else {
            msgs.join("; ")
        };
        Err(Error::new(
            status,
            format!("embree: {call} failed: {detail}"),
        ))
    }

    fn add_triangles(&mut self, tris: &[[Vec3; 3]]) -> Result<()> {
        let api = self.api;
        // SAFETY: valid device and type.
        let geom = unsafe { (api.new_geometry)(self.device, RTC_GEOMETRY_TYPE_TRIANGLE) };
        self.check("rtcNewGeometry(TRIANGLE)")?;
        let n = tris.len();
        // SAFETY: valid geometry; Embree allocates (with its own padding)
        // and returns buffers of `count` items of `stride` bytes, or NULL.
        let (vb, ib) = unsafe {
            (
                (api.set_new_geometry_buffer)(
                    geom,
                    RTC_BUFFER_TYPE_VERTEX,
                    0,
                    RTC_FORMAT_FLOAT3,
                    12,
                    3 * n,
                ) as *mut f32,
                (api.set_new_geometry_buffer)(
                    geom,
                    RTC_BUFFER_TYPE_INDEX,
                    0,
                    RTC_FORMAT_UINT3,
                    12,
                    n,
                ) as *mut u32,
            )
        };
        if let Err(e) = self.check("rtcSetNewGeometryBuffer") {
            // SAFETY: we own this reference to the geometry.
            unsafe { (api.release_geometry)(geom) };
            return Err(e);
        }
        if vb.is_null() || ib.is_null() {
            // SAFETY: as above.
            unsafe { (api.release_geometry)(geom) };
            return Err(Error::new(
                Status::ErrNoMemory,
                "embree: no memory for the triangle buffers",
            ));
        }
        // SAFETY: the vertex buffer holds 9 n floats and the index buffer
        // 3 n u32 (checked non-NULL above); Embree does not touch them
        // until the commit.
        let (verts, idx) = unsafe {
            (
                std::slice::from_raw_parts_mut(vb, 9 * n),
                std::slice::from_raw_parts_mut(ib, 3 * n),
            )
        };
        for (t, tri) in tris.iter().enumerate() {
            for (k, v) in tri.iter().enumerate() {
                verts[9 * t + 3 * k..9 * t + 3 * k + 3].copy_from_slice(&v.to_array());
                idx[3 * t + k] = (3 * t + k) as u32;
            }
        }
        // SAFETY: valid geometry and scene; the scene takes its own
        // reference at attach, so ours is released right after.
        unsafe {
            (api.commit_geometry)(geom);
            (api.attach_geometry_by_id)(self.scene, geom, GEOM_TRIANGLES);
            (api.release_geometry)(geom);
        }
        self.check("attaching the triangle geometry")
    }

    fn add_user(&mut self) -> Result<()> {
        let api = self.api;
        // SAFETY: valid device and type.
        let geom = unsafe { (api.new_geometry)(self.device, RTC_GEOMETRY_TYPE_USER) };
        self.check("rtcNewGeometry(USER)")?;
        let user = &*self.shared as *const Shared as *mut c_void;
        // SAFETY: valid geometry. The user pointer is the boxed Shared,
        // which outlives the scene; the callbacks have the exact
        // signatures of RTCBoundsFunction / RTCIntersectFunctionN /
        // RTCOccludedFunctionN and never unwind.
        unsafe {
            (api.set_geometry_user_primitive_count)(geom, self.shared.user_ids.len() as u32);
            (api.set_geometry_user_data)(geom, user);
            (api.set_geometry_bounds_function)(geom, Some(bounds_cb), user);
            (api.set_geometry_intersect_function)(geom, Some(intersect_cb));
            (api.set_geometry_occluded_function)(geom, Some(occluded_cb));
            (api.commit_geometry)(geom);
            (api.attach_geometry_by_id)(self.scene, geom, GEOM_USER);
            (api.release_geometry)(geom);
        }
        self.check("attaching the user geometry")
    }

    /// The ray Embree is given for `ray`, `Outside` when Embree cannot
    /// take it, `Empty` when nothing can be hit.
    ///
    /// Embree wants `tnear >= 0`, so a ray starting behind its origin is
    /// moved back along itself (to the scene box for an infinite `tmin`).
    /// Embree's traversal asserts (`RayK::valid()`, an abort in a build
    /// with assertions) that every coordinate of the origin and the
    /// direction is at most `EMBREE_LARGE` in magnitude, and its box test
    /// clamps direction components below 1e-18, so that a direction much
    /// shorter than 1 loses boxes far along the ray: a direction outside
    /// `[DIR_SMALL, EMBREE_LARGE]` is scaled by a power of two (exactly)
    /// to a largest component in [1, 2). An origin beyond `EMBREE_LARGE`
    /// cannot be given to Embree at all.
    #[inline]
    fn segment(&self, ray: &Ray) -> Segment {
        // Also false for a NaN bound.
        if ray.tmin.partial_cmp(&ray.tmax) != Some(std::cmp::Ordering::Less) {
            return Segment::Empty;
        }
        let big = ray.dir.abs().max_element();
        let mut r = *ray;
        let mut scale = 1.0f64;
        if !(DIR_SMALL..=EMBREE_LARGE).contains(&big) {
            // 2^floor(log2(big)): a power of two, so that `dir / scale`,
            // `t * scale` and back are exact (up to over- and underflow
            // of distances no float hit can have).
            scale = (big as f64).log2().floor().exp2();
            r.dir = (ray.dir.as_dvec3() / scale).as_vec3();
            r.tmin = (ray.tmin as f64 * scale) as f32;
            r.tmax = (ray.tmax as f64 * scale) as f32;
            if r.tmin.partial_cmp(&r.tmax) != Some(std::cmp::Ordering::Less) {
                return Segment::Empty;
            }
        }
        let mut shift = 0.0;
        if r.tmin < 0.0 {
            shift = if r.tmin.is_finite() {
                r.tmin
            } else {
                let Some((tn, _)) = self.bounds.clip(&r) else {
                    return Segment::Empty;
                };
                let tn = tn.min(0.0);
                tn - tn.abs() * 1e-3 - 1e-3
            };
            r.org += r.dir * shift;
            r.tmax -= shift;
            r.tmin = 0.0;
        }
        if !(r.org.abs().max_element() <= EMBREE_LARGE) {
            return Segment::Outside;
        }
        Segment::Embree {
            org: r.org,
            dir: r.dir,
            tnear: r.tmin,
            tfar: r.tmax,
            shift,
            scale,
        }
    }

    /// Where Embree cannot take the ray: every primitive tested, in id
    /// order, with `test` (the library's own tests, as naive answers).
    fn closest_by_testing_all(&self, ray: &Ray, mut test: Option<Tester<'_>>) -> Option<Hit> {
        let mut r = *ray;
        let mut best = None;
        for id in 0..self.shared.prims.len() as u32 {
            if let Some(h) = self.test_one(&mut test, id, &r) {
                r.tmax = h.t;
                best = Some(h);
            }
        }
        best
    }

    fn occluded_by_testing_all(&self, ray: &Ray, mut test: Option<Tester<'_>>) -> bool {
        (0..self.shared.prims.len() as u32).any(|id| self.test_one(&mut test, id, ray).is_some())
    }

    fn test_one(&self, test: &mut Option<Tester<'_>>, id: u32, ray: &Ray) -> Option<Hit> {
        match test.as_mut() {
            Some(t) => t(id, ray),
            None => self.shared.prims[id as usize].intersect(ray).map(|mut h| {
                h.id = id;
                h
            }),
        }
    }

    fn query<R>(
        &self,
        test: Option<Tester<'_>>,
        f: impl FnOnce(*mut RTCIntersectContext) -> R,
    ) -> (R, Option<Hit>) {
        let mut q = QueryCtx {
            base: RTCIntersectContext::new(),
            shared: &self.shared,
            test,
            user_hit: None,
            panic: None,
        };
        let r = f(&mut q as *mut QueryCtx as *mut RTCIntersectContext);
        if let Some(p) = q.panic.take() {
            resume_unwind(p);
        }
        (r, q.user_hit)
    }

    /// The closest hit in `(ray.tmin, ray.tmax)`. Triangle hits carry
    /// Embree's barycentrics and geometric normal and the scene id the
    /// triangle answers for; user hits are the library's own. User
    /// primitives are tested with `test` (or uncounted when `None`).
    pub fn closest_with(&self, ray: &Ray, test: Option<Tester<'_>>) -> Option<Hit> {
        let (org, dir, tnear, tfar, shift, scale) = match self.segment(ray) {
            Segment::Embree {
                org,
                dir,
                tnear,
                tfar,
                shift,
                scale,
            } => (org, dir, tnear, tfar, shift, scale),
            Segment::Empty => return None,
            Segment::Outside => return self.closest_by_testing_all(ray, test),
        };
        let mut h = self.intersect1(rtc_ray(org, dir, tnear, tfar), test)?;
        // Back in the caller's units.
        h.t = if scale == 1.0 {
            h.t + shift
        } else {
            ((h.t + shift) as f64 / scale) as f32
        };
        Some(h)
    }

    /// Whether Embree takes `ray` as it is, as a C program gives it to
    /// `rtcIntersect1`: no shift of its origin, no scale of its direction,
    /// nothing out of Embree's range ([`Self::closest_as_is`] may answer
    /// it).
    pub fn takes_as_is(&self, ray: &Ray) -> bool {
        matches!(self.segment(ray), Segment::Embree { shift, scale, .. } if shift == 0.0 && scale == 1.0)
    }

    /// [`Self::closest`] of a ray that [`Self::takes_as_is`], without the
    /// segment's checks: `rtcIntersect1` on an `RTCRayHit` built in place
    /// from the ray, as a C program calls it. A ray Embree does not take
    /// as it is gets Embree's answer for it, not the library's.
    #[inline]
    pub fn closest_as_is(&self, ray: &Ray) -> Option<Hit> {
        self.intersect1(rtc_ray(ray.org, ray.dir, ray.tmin, ray.tmax), None)
    }

    /// [`Self::occluded`] of a ray that [`Self::takes_as_is`], as
    /// [`Self::closest_as_is`].
    #[inline]
    pub fn occluded_as_is(&self, ray: &Ray) -> bool {
        self.occluded1(rtc_ray(ray.org, ray.dir, ray.tmin, ray.tmax), None)
    }

    /// `rtcIntersect1` of Embree's ray, distances in its units.
    #[inline]
    fn intersect1(&self, ray: RTCRay, test: Option<Tester<'_>>) -> Option<Hit> {
        let mut rh = RTCRayHit {
            ray,
            hit: RTCHit {
                geom_id: RTC_INVALID_GEOMETRY_ID,
                prim_id: RTC_INVALID_GEOMETRY_ID,
                inst_id: [RTC_INVALID_GEOMETRY_ID],
                ..Default::default()
            },
        };
        let ((), user_hit) = self.query(test, |ctx| {
            // SAFETY: committed scene; `ctx` is the base of a live QueryCtx
            // (what the callbacks expect); `rh` is an aligned RTCRayHit.
            unsafe { (self.api.intersect1)(self.scene, ctx, &mut rh) }
        });
        let h = &rh.hit;
        match h.geom_id {
            GEOM_TRIANGLES => Some(Hit {
                t: rh.ray.tfar,
                id: self.triangle_ids[h.prim_id as usize],
                u: h.u,
                v: h.v,
                normal: Vec3::new(h.ng_x, h.ng_y, h.ng_z),
            }),
            GEOM_USER => user_hit,
            _ => None,
        }
    }

    /// Whether anything is hit in `(ray.tmin, ray.tmax)`.
    pub fn occluded_with(&self, ray: &Ray, test: Option<Tester<'_>>) -> bool {
        let (org, dir, tnear, tfar) = match self.segment(ray) {
            Segment::Embree {
                org,
                dir,
                tnear,
                tfar,
                ..
            } => (org, dir, tnear, tfar),
            Segment::Empty => return false,
            Segment::Outside => return self.occluded_by_testing_all(ray, test),
        };
        self.occluded1(rtc_ray(org, dir, tnear, tfar), test)
    }

    /// `rtcOccluded1` of Embree's ray.
    #[inline]
    fn occluded1(&self, mut r: RTCRay, test: Option<Tester<'_>>) -> bool {
        self.query(test, |ctx| {
            // SAFETY: as in `intersect1`; `r` is an aligned RTCRay.
            unsafe { (self.api.occluded1)(self.scene, ctx, &mut r) }
        });
        r.tfar == f32::NEG_INFINITY
    }

    /// [`Self::closest_with`] with the raw, uncounted tests.
    pub fn closest(&self, ray: &Ray) -> Option<Hit> {
        self.closest_with(ray, None)
    }

    /// [`Self::occluded_with`] with the raw, uncounted tests.
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.occluded_with(ray, None)
    }

    pub fn primitives(&self) -> &[Primitive] {
        &self.shared.prims
    }

    /// `RTC_DEVICE_PROPERTY_VERSION`, e.g. 31305 for 3.13.5.
    pub fn version(&self) -> u32 {
        self.version
    }

    /// "3.13.5".
    pub fn version_string(&self) -> String {
        let v = self.version;
        format!("{}.{}.{}", v / 10000, v / 100 % 100, v % 100)
    }

    /// `RTC_DEVICE_PROPERTY_TASKING_SYSTEM`: 0 internal, 1 TBB, 2 PPL.
    pub fn tasking_system(&self) -> &'static str {
        match self.tasking {
            0 => "internal",
            1 => "TBB",
            2 => "PPL",
            _ => "unknown",
        }
    }

    /// Whether this build of Embree compares ray masks (Debian's does:
    /// every ray is sent with mask 0xFFFFFFFF).
    pub fn ray_masks(&self) -> bool {
        self.ray_masks
    }

    pub fn triangle_count(&self) -> usize {
        self.triangle_ids.len()
    }

    pub fn user_count(&self) -> usize {
        self.shared.user_ids.len()
    }
}

impl Drop for EmbreeScene {
    fn drop(&mut self) {
        // SAFETY: we hold the only references; the scene goes before its
        // device, and `shared`, `errors` and `memory_sink` (whose addresses Embree holds)
        // are freed only after this function, when the fields drop.
        unsafe {
            if !self.scene.is_null() {
                (self.api.release_scene)(self.scene);
            }
            (self.api.release_device)(self.device);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_library_is_unavailable_with_the_install_command() {
        let name = "libembree3-not-here.so.3";
        let e = match load::open(name) {
            Ok(_) => panic!("{name} loaded"),
            Err(why) => unavailable(name, &why),
        };
        assert_eq!(e.status, Status::ErrUnavailable);
        assert!(e.message.contains(name), "{}", e.message);
        assert!(
            e.message.contains("apt-get install libembree-dev"),
            "{}",
            e.message
        );
    }
}
