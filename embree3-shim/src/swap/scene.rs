//! Scenes: the attached geometries by id, and what `rtcCommitScene` makes
//! of them: one librsa [`Accel`] (built through the Rust API with the
//! environment, so `RSA_ACCEL`, `RSA_MODE`, `RSA_REPORT` ... apply) over
//! the triangles of every enabled geometry, quads cut into two triangles,
//! and the primitives of its user geometries ([`crate::swap::user`]), with the
//! table from librsa's ids back to Embree's geomID and primID.

use std::sync::atomic::{AtomicPtr, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use rsa::geometry::triangle::Triangle;
use rsa::geometry::{Aabb, Vec3};
use rsa::run::Accel;
use rsa::scene::{Scene as RsaScene, TriangleTest};

use crate::base::abi::*;
use crate::base::boundary::{Fail, Res, Tagged, DEAD, SCENE_TAG};
use crate::base::device::Device;
use crate::base::fallback::Handle;
use crate::base::fallback::Instanced;
use crate::base::geometry::{GeomState, Geometry};
use crate::base::mode::triangle_test;
use crate::swap::report;
use crate::swap::user::EmbreeUser;

/// Which part of an Embree primitive a librsa triangle is.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Part {
    Triangle,
    /// Triangle (v0, v1, v3) of a quad.
    QuadFirst,
    /// Triangle (v2, v3, v1) of a quad.
    QuadSecond,
    /// Triangle (v2, v1, v3) of a quad: the second half as Embree's AVX
    /// kernels test it (in the order of the first, reversed), for
    /// Embree's test of triangles ([`triangle_test`]).
    QuadSecondReversed,
    /// A primitive of a user geometry ([`crate::swap::user`]).
    User,
}

#[derive(Clone, Copy, Debug)]
pub struct PrimRef {
    pub geom: u32,
    pub prim: u32,
    pub part: Part,
}

/// What a query needs of a geometry, as it was at the scene's commit.
#[derive(Clone, Copy)]
pub struct GeomSnap {
    pub mask: u32,
    pub user: usize,
    pub intersect_filter: RTCFilterFunctionN,
    pub occluded_filter: RTCFilterFunctionN,
}

/// A committed scene.
pub struct Built {
    /// None for a scene without a triangle.
    pub accel: Option<Arc<Accel>>,
    report_key: u64,
    pub refs: Vec<PrimRef>,
    pub geoms: Vec<Option<GeomSnap>>,
    /// AND and OR of the masks of the geometries with triangles.
    pub mask_and: u32,
    pub mask_or: u32,
    pub any_intersect_filter: bool,
    pub any_occluded_filter: bool,
    pub context_filter: bool,
    /// Whether a user geometry is in the build: its queries run as the
    /// thread's current query ([`crate::swap::user::with_query`]).
    pub user: bool,
    pub bounds: Aabb,
    versions: Vec<(u32, u64)>,
    flags: RTCSceneFlags,
    memory: isize,
    /// Set when the scene went to Embree ([`crate::base::fallback`]): its queries
    /// go to the real scene.
    pub forwarded: Option<Fwd>,
}

/// A committed scene that Embree answers.
pub struct Fwd {
    pub scene: Handle,
    /// Its queries so far, for the report.
    pub queries: Arc<AtomicU64>,
}

impl Fwd {
    /// Count `n` queries.
    pub fn count(&self, n: u64) {
        self.queries.fetch_add(n, Ordering::Relaxed);
    }
}

impl Drop for Built {
    fn drop(&mut self) {
        // The trace is closed and the report written when the build goes
        // (a rebuild or the release of the scene); at exit for the rest.
        report::finish(self.report_key);
    }
}

pub struct SceneState {
    pub geoms: Vec<Option<Arc<Geometry>>>,
    pub flags: RTCSceneFlags,
    /// Attach or detach since the last commit.
    pub changed: bool,
    pub progress: (RTCProgressMonitorFunction, usize),
    /// `rtcSetSceneBuildQuality`, for a scene that goes to Embree.
    pub quality: RTCBuildQuality,
}

/// The real scene of a scene that goes to Embree, or that an instance of
/// one instances: what is attached to it, and the versions of the
/// geometries when it was last committed.
#[derive(Default)]
struct RealScene {
    handle: Option<Handle>,
    attached: Vec<Option<Handle>>,
    synced: Option<(Vec<(u32, u64)>, RTCSceneFlags)>,
}

impl Drop for RealScene {
    fn drop(&mut self) {
        if let Some(h) = self.handle.take() {
            crate::base::fallback::release(h, |r| r.rtcReleaseScene);
        }
    }
}

#[repr(C)]
pub struct Scene {
    magic: AtomicU64,
    pub device: Arc<Device>,
    state: Mutex<SceneState>,
    /// The committed scene; replaced only by a commit, which Embree's
    /// contract forbids while queries run on the scene.
    built: AtomicPtr<Built>,
    /// The scene's number in the process (from 1), for the report.
    pub serial: u64,
    real: Mutex<RealScene>,
}

impl Tagged for Scene {
    const TAG: u64 = SCENE_TAG;
    const WHAT: &'static str = "scene";
    fn tag(&self) -> &AtomicU64 {
        &self.magic
    }
}

impl Drop for Scene {
    fn drop(&mut self) {
        self.magic.store(DEAD, Ordering::Relaxed);
        let old = self.built.swap(std::ptr::null_mut(), Ordering::AcqRel);
        if !old.is_null() {
            // SAFETY: `built` only ever holds pointers from Box::into_raw,
            // and the last reference to the scene is going: no query runs.
            let b = unsafe { Box::from_raw(old) };
            let _ = self.device.memory_changed(-b.memory);
        }
    }
}

impl Scene {
    pub fn new(device: Arc<Device>) -> Scene {
        Scene {
            magic: AtomicU64::new(SCENE_TAG),
            device,
            state: Mutex::new(SceneState {
                geoms: Vec::new(),
                flags: 0,
                changed: true,
                progress: (None, 0),
                quality: RTC_BUILD_QUALITY_MEDIUM,
            }),
            built: AtomicPtr::new(std::ptr::null_mut()),
            serial: {
                static NEXT: AtomicU64 = AtomicU64::new(1);
                NEXT.fetch_add(1, Ordering::Relaxed)
            },
            real: Mutex::new(RealScene::default()),
        }
    }

    pub fn state(&self) -> MutexGuard<'_, SceneState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The committed scene, for a query.
    pub fn built(&self) -> Res<&Built> {
        let p = self.built.load(Ordering::Acquire);
        if p.is_null() {
            return Err(Fail::operation("scene not committed").on(&self.device));
        }
        // SAFETY: a non-null `built` is a live Box, replaced only by a
        // commit, which may not run concurrently with queries (Embree's
        // contract for rtcCommitScene), so it outlives this query.
        Ok(unsafe { &*p })
    }

    pub fn attach(&self, g: Arc<Geometry>, id: Option<u32>) -> Res<u32> {
        if !Arc::ptr_eq(&g.device, &self.device) {
            return Err(
                Fail::invalid("geometry and scene belong to different devices").on(&self.device),
            );
        }
        let mut s = self.state();
        let id = match id {
            Some(id) if id == RTC_INVALID_GEOMETRY_ID => {
                return Err(Fail::invalid("invalid geometry ID").on(&self.device))
            }
            Some(id) => {
                if s.geoms.get(id as usize).is_some_and(|x| x.is_some()) {
                    return Err(
                        Fail::invalid(format!("geometry ID {id} already in use")).on(&self.device)
                    );
                }
                id as usize
            }
            None => s
                .geoms
                .iter()
                .position(|x| x.is_none())
                .unwrap_or(s.geoms.len()),
        };
        if s.geoms.len() <= id {
            s.geoms.resize_with(id + 1, || None);
        }
        s.geoms[id] = Some(g);
        s.changed = true;
        Ok(id as u32)
    }

    /// `rtcDetachGeometry`: the scene's reference goes (the last one
    /// deletes the geometry), and the table ends at its last attached
    /// geometry, so that it does not grow with geometries made and
    /// deleted. A free id is Embree's invalid operation.
    pub fn detach(&self, id: u32) -> Res<()> {
        let mut s = self.state();
        match s.geoms.get_mut(id as usize) {
            Some(slot @ Some(_)) => {
                let gone = slot.take();
                let live = s
                    .geoms
                    .iter()
                    .rposition(|g| g.is_some())
                    .map_or(0, |i| i + 1);
                s.geoms.truncate(live);
                s.geoms.shrink_to(live.max(16));
                s.changed = true;
                drop(s);
                // The geometry is dropped outside the scene's lock.
                drop(gone);
                Ok(())
            }
            _ => Err(Fail::operation(format!("invalid geometry ID {id}")).on(&self.device)),
        }
    }

    /// How many geometry slots the scene's table holds (up to the last
    /// attached geometry).
    pub fn slots(&self) -> usize {
        self.state().geoms.len()
    }

    pub fn geometry(&self, id: u32) -> Option<Arc<Geometry>> {
        self.state().geoms.get(id as usize).cloned().flatten()
    }

    /// `rtcCommitScene`: rebuild when a geometry was attached, detached or
    /// committed (or the flags changed) since the last commit.
    pub fn commit(&self) -> Res<()> {
        let mut s = self.state();
        let versions: Vec<(u32, u64)> = s
            .geoms
            .iter()
            .enumerate()
            .filter_map(|(i, g)| g.as_ref().map(|g| (i as u32, g.state().version)))
            .collect();
        if let Some((what, geom)) = forward_reason(&s) {
            return self.commit_forwarded(&mut s, what, geom, versions);
        }
        let old = self.built.load(Ordering::Acquire);
        if !old.is_null() && !s.changed {
            // SAFETY: as in `built`; the state lock serialises commits.
            let b = unsafe { &*old };
            if b.versions == versions && b.flags == s.flags {
                return Ok(());
            }
        }
        if let (Some(f), user) = s.progress {
            // SAFETY: the application registered `f` with `user`.
            crate::base::guarded::call(|| {
                let _ = unsafe { f(user as *mut std::ffi::c_void, 0.0) };
            });
            self.callback_exception()?;
        }
        let built = match self.build(&s, versions.clone())? {
            Ok(b) => b,
            Err((what, geom)) => return self.commit_forwarded(&mut s, what, geom, versions),
        };
        self.install(built, &mut s)?;
        if let (Some(f), user) = s.progress {
            // SAFETY: as above.
            crate::base::guarded::call(|| {
                let _ = unsafe { f(user as *mut std::ffi::c_void, 1.0) };
            });
            self.callback_exception()?;
        }
        Ok(())
    }

    /// Make `built` the committed scene.
    fn install(&self, built: Built, s: &mut SceneState) -> Res<()> {
        if let Some((code, what)) = self.device.memory_changed(built.memory) {
            // The monitor threw: the build is not taken, as Embree's
            // commit fails.
            let _ = self.device.memory_changed(-built.memory);
            return Err(Fail::new(code, what).on(&self.device));
        }
        let new = Box::into_raw(Box::new(built));
        let old = self.built.swap(new, Ordering::AcqRel);
        if !old.is_null() {
            // SAFETY: from Box::into_raw; no query runs during a commit.
            let b = unsafe { Box::from_raw(old) };
            let _ = self.device.memory_changed(-b.memory);
        }
        s.changed = false;
        Ok(())
    }

    /// `rtcCommitScene` of a scene that goes to Embree (`why`): the real
    /// scene made to match and committed (the progress monitor is the
    /// real library's to call), its queries forwarded from now on.
    fn commit_forwarded(
        &self,
        s: &mut SceneState,
        what: String,
        geom: usize,
        versions: Vec<(u32, u64)>,
    ) -> Res<()> {
        super::forwarded::tell(
            &what,
            || {
                format!(
                    "swap mode (RSA_ACCEL={}) does not implement {what}: scene {}, which has it \
                 (geometry {geom}), goes whole to Debian's Embree ({}), as will every such \
                 scene, answered by Embree and not measured (the report lists them; \
                 RSA_EMBREE_FORWARD=off makes this an error)",
                    crate::base::mode::accel_name(),
                    self.serial,
                    crate::base::real::LIBRARY
                )
            },
            || {
                format!(
                    "scene {} goes to Embree: {what} (geometry {geom})",
                    self.serial
                )
            },
        );
        let why = format!("{what} (geometry {geom})");
        let rs = self.sync_real(s, true)?;
        let mut b = RTCBounds {
            lower_x: 0.0,
            lower_y: 0.0,
            lower_z: 0.0,
            align0: 0.0,
            upper_x: 0.0,
            upper_y: 0.0,
            upper_z: 0.0,
            align1: 0.0,
        };
        crate::base::fallback::call(&self.device, |r| {
            // SAFETY: the real scene, committed; a writable RTCBounds.
            unsafe { (r.rtcGetSceneBounds)(rs.0, &mut b) }
        })?;
        let queries = super::forwarded::list(self.serial, &why);
        let built = Built {
            accel: None,
            report_key: 0,
            refs: Vec::new(),
            geoms: Vec::new(),
            mask_and: u32::MAX,
            mask_or: 0,
            any_intersect_filter: false,
            any_occluded_filter: false,
            context_filter: false,
            user: false,
            bounds: Aabb {
                lo: Vec3::new(b.lower_x, b.lower_y, b.lower_z),
                hi: Vec3::new(b.upper_x, b.upper_y, b.upper_z),
            },
            versions,
            flags: s.flags,
            memory: 0,
            forwarded: Some(Fwd { scene: rs, queries }),
        };
        self.install(built, s)
    }

    /// The real scene of this one, made at the first need (empty).
    pub fn real_handle(&self) -> Res<Handle> {
        let mut real = self.real.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(h) = real.handle {
            return Ok(h);
        }
        let d = Device::real(&self.device)?;
        let h = crate::base::fallback::call(&self.device, |r| {
            // SAFETY: the real device of this scene's device.
            unsafe { (r.rtcNewScene)(d.0) }
        })?;
        if h.is_null() {
            return Err(Fail::operation("Embree could not make a scene").on(&self.device));
        }
        real.handle = Some(Handle(h));
        Ok(Handle(h))
    }

    /// Bring the real scene to this one's state `s` and commit it: every
    /// attached geometry's real one by the same id, the flags, build
    /// quality and progress monitor; first the scenes that its instances
    /// instance. Unless `always`, nothing is done when no geometry
    /// changed since the last time.
    fn sync_real(&self, s: &SceneState, always: bool) -> Res<Handle> {
        let rs = self.real_handle()?;
        let versions: Vec<(u32, u64)> = s
            .geoms
            .iter()
            .enumerate()
            .filter_map(|(i, g)| g.as_ref().map(|g| (i as u32, g.state().version)))
            .collect();
        let mut real = self.real.lock().unwrap_or_else(|e| e.into_inner());
        let now = Some((versions, s.flags));
        if !always && real.synced == now && !s.changed {
            return Ok(rs);
        }
        for g in s.geoms.iter().flatten() {
            if let Some(child) = g.forwarded().and_then(|f| f.instanced()) {
                if !std::ptr::eq(&*child, self) {
                    child.sync_instanced()?;
                }
            }
        }
        let want = s
            .geoms
            .iter()
            .map(|g| g.as_ref().map(|g| g.real_for_scene()).transpose())
            .collect::<Res<Vec<Option<Handle>>>>()?;
        let had = std::mem::take(&mut real.attached);
        let (flags, quality, progress) = (s.flags, s.quality, s.progress);
        crate::base::fallback::call(&self.device, |r| {
            // SAFETY: the real scene and the real geometries of this
            // scene's; the application's progress monitor with its
            // pointer.
            unsafe {
                (r.rtcSetSceneFlags)(rs.0, flags);
                (r.rtcSetSceneBuildQuality)(rs.0, quality);
                (r.rtcSetSceneProgressMonitorFunction)(
                    rs.0,
                    progress.0,
                    progress.1 as *mut std::ffi::c_void,
                );
                for i in 0..had.len().max(want.len()) {
                    let (old, new) = (
                        had.get(i).copied().flatten(),
                        want.get(i).copied().flatten(),
                    );
                    if old == new {
                        continue;
                    }
                    if old.is_some() {
                        (r.rtcDetachGeometry)(rs.0, i as u32);
                    }
                    if let Some(g) = new {
                        (r.rtcAttachGeometryByID)(rs.0, g.0, i as u32);
                    }
                }
            }
        })?;
        real.attached = want;
        real.synced = None;
        crate::base::fallback::call(&self.device, |r| {
            // SAFETY: the real scene.
            unsafe { (r.rtcCommitScene)(rs.0) }
        })?;
        real.synced = now;
        Ok(rs)
    }

    /// The C++ exception a monitor callback of this commit threw, as
    /// Embree's `rtcCommitScene` reports it ([`crate::base::guarded`]).
    fn callback_exception(&self) -> Res<()> {
        match crate::base::guarded::take() {
            None => Ok(()),
            Some((code, what)) => Err(Fail::new(code, what).on(&self.device)),
        }
    }

    /// The librsa build of the scene; or, when a triangle is beyond what
    /// librsa's watertight test answers in single precision (which Embree's
    /// robust test answers), why the scene goes to Embree instead.
    fn build(
        &self,
        s: &SceneState,
        versions: Vec<(u32, u64)>,
    ) -> Res<Result<Built, (String, usize)>> {
        let mut scene = RsaScene::new();
        let mut refs = Vec::new();
        let mut geoms = vec![None; s.geoms.len()];
        let (mut mask_and, mut mask_or) = (u32::MAX, 0u32);
        let (mut any_if, mut any_of) = (false, false);
        let test = triangle_test(s.flags);
        let mut user = false;
        for (gid, g) in s.geoms.iter().enumerate() {
            let Some(g) = g else { continue };
            let st = g.state();
            if !st.enabled {
                continue;
            }
            if g.kind == RTC_GEOMETRY_TYPE_USER {
                let u = user_prims(gid as u32, &st);
                if !u.prims.is_empty() {
                    refs.extend(u.prims.iter().map(|&prim| PrimRef {
                        geom: gid as u32,
                        prim,
                        part: Part::User,
                    }));
                    scene
                        .add_user(Arc::new(u))
                        .map_err(|e| Fail::invalid(e.message).on(&self.device))?;
                    mask_and &= st.mask;
                    mask_or |= st.mask;
                    user = true;
                }
                // Its filters run only when its callbacks call
                // rtcFilterIntersection / rtcFilterOcclusion.
                geoms[gid] = Some(GeomSnap {
                    mask: st.mask,
                    user: st.user,
                    intersect_filter: None,
                    occluded_filter: None,
                });
                continue;
            }
            let (Some(index), Some(vertex)) = (&st.index, &st.vertex) else {
                continue;
            };
            let mut xyz: Vec<[f32; 3]> = Vec::with_capacity(vertex.count);
            for i in 0..vertex.count {
                // SAFETY: i < count; the application keeps shared buffers
                // valid while a commit reads them (Embree's contract).
                xyz.push(unsafe { vertex.read::<f32, 3>(i) });
            }
            let mut tris: Vec<[u32; 3]> = Vec::new();
            let mut beyond: Option<String> = None;
            let mut push = |t: [u32; 3], prim: usize, part: Part, refs: &mut Vec<PrimRef>| {
                // Embree skips primitives with an index out of range or a
                // vertex that is not finite; zero-area triangles can never
                // be hit, so they need no place in librsa's scene.
                if t.iter().any(|&i| i as usize >= xyz.len()) {
                    return;
                }
                let v = t.map(|i| Vec3::from(xyz[i as usize]));
                if !v.iter().all(|p| p.is_finite()) || (Triangle { v }).is_degenerate() {
                    return;
                }
                if test == TriangleTest::Watertight && beyond.is_none() {
                    if let Some(why) = (Triangle { v }).float_range_problem() {
                        beyond = Some(why);
                        return;
                    }
                }
                tris.push(t);
                refs.push(PrimRef {
                    geom: gid as u32,
                    prim: prim as u32,
                    part,
                });
            };
            let start = refs.len();
            for p in 0..index.count {
                if g.kind == RTC_GEOMETRY_TYPE_QUAD {
                    // SAFETY: p < count, as above.
                    let q: [u32; 4] = unsafe { index.read::<u32, 4>(p) };
                    push([q[0], q[1], q[3]], p, Part::QuadFirst, &mut refs);
                    if test == TriangleTest::Embree {
                        push([q[2], q[1], q[3]], p, Part::QuadSecondReversed, &mut refs);
                    } else {
                        push([q[2], q[3], q[1]], p, Part::QuadSecond, &mut refs);
                    }
                } else {
                    // SAFETY: p < count, as above.
                    let t: [u32; 3] = unsafe { index.read::<u32, 3>(p) };
                    push(t, p, Part::Triangle, &mut refs);
                }
            }
            if let Some(why) = beyond {
                let what = format!(
                    "a triangle beyond single precision's range for librsa's watertight test \
                     (RTC_SCENE_FLAG_ROBUST: {why})"
                );
                return Ok(Err((what, gid)));
            }
            if refs.len() > start {
                scene
                    .add_triangles_tested(&xyz, &tris, test)
                    .map_err(|e| Fail::invalid(e.message).on(&self.device))?;
                mask_and &= st.mask;
                mask_or |= st.mask;
            }
            any_if |= st.intersect_filter.is_some();
            any_of |= st.occluded_filter.is_some();
            geoms[gid] = Some(GeomSnap {
                mask: st.mask,
                user: st.user,
                intersect_filter: st.intersect_filter,
                occluded_filter: st.occluded_filter,
            });
        }
        let bounds = scene.bounds();
        let (accel, key, memory) = if scene.is_empty() {
            (None, 0, 0)
        } else {
            let a = Accel::build(&scene, None).map_err(|e| {
                Fail::new(
                    RTC_ERROR_INVALID_OPERATION,
                    format!("librsa could not build the scene: {}", e.message),
                )
                .on(&self.device)
            })?;
            let memory = a.memory_bytes().unwrap_or(0) + refs.len() * 48;
            let a = Arc::new(a);
            (Some(a.clone()), report::register(a), memory as isize)
        };
        Ok(Ok(Built {
            accel,
            report_key: key,
            refs,
            geoms,
            mask_and,
            mask_or,
            any_intersect_filter: any_if,
            any_occluded_filter: any_of,
            context_filter: s.flags & RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION != 0,
            user,
            bounds,
            versions,
            flags: s.flags,
            memory,
            forwarded: None,
        }))
    }
}

impl Instanced for Scene {
    /// The real scene of a scene that an instance instances, brought to
    /// its state.
    fn sync_instanced(&self) -> Res<Handle> {
        let s = self.state();
        self.sync_real(&s, false)
    }
}

/// Why a scene with these geometries goes to Embree: what the first
/// geometry whose calls go there has, and its id.
fn forward_reason(s: &SceneState) -> Option<(String, usize)> {
    s.geoms.iter().enumerate().find_map(|(i, g)| {
        let f = g.as_ref()?.forwarded()?;
        Some((f.why.clone(), i))
    })
}

/// A user geometry's primitives with valid bounds (finite, not empty:
/// Embree leaves out the others), from its bounds callback.
fn user_prims(geom_id: u32, st: &GeomState) -> EmbreeUser {
    let mut u = EmbreeUser {
        geom_id,
        prims: Vec::new(),
        boxes: Vec::new(),
        user: st.user,
        intersect: st.intersect_fn,
        occluded: st.occluded_fn,
        intersect_filter: st.intersect_filter,
        occluded_filter: st.occluded_filter,
    };
    let Some(f) = st.bounds_fn else { return u };
    for prim in 0..st.user_count {
        let mut b = RTCBounds {
            lower_x: f32::INFINITY,
            lower_y: f32::INFINITY,
            lower_z: f32::INFINITY,
            align0: 0.0,
            upper_x: f32::NEG_INFINITY,
            upper_y: f32::NEG_INFINITY,
            upper_z: f32::NEG_INFINITY,
            align1: 0.0,
        };
        let args = RTCBoundsFunctionArguments {
            geometry_user_ptr: st.user as *mut std::ffi::c_void,
            prim_id: prim,
            time_step: 0,
            bounds_o: &mut b,
        };
        // SAFETY: the application's bounds callback for this geometry,
        // with valid arguments.
        unsafe { f(&args) };
        let bb = Aabb {
            lo: Vec3::new(b.lower_x, b.lower_y, b.lower_z),
            hi: Vec3::new(b.upper_x, b.upper_y, b.upper_z),
        };
        if bb.lo.is_finite() && bb.hi.is_finite() && !bb.is_empty() {
            u.prims.push(prim);
            u.boxes.push(bb);
        }
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangles(d: &Arc<Device>) -> Arc<Geometry> {
        Arc::new(Geometry::new(d.clone(), RTC_GEOMETRY_TYPE_TRIANGLE).unwrap_or_else(|_| panic!()))
    }

    #[test]
    fn the_table_of_geometries_shrinks_as_they_are_detached() {
        let d = Arc::new(Device::new(String::new()));
        let s = Scene::new(d.clone());
        let g = triangles(&d);
        let a = s.attach(g.clone(), None).unwrap_or_else(|_| panic!());
        let far = s
            .attach(triangles(&d), Some(100_000))
            .unwrap_or_else(|_| panic!());
        assert_eq!(s.slots(), 100_001);
        assert!(s.detach(far).is_ok());
        assert_eq!(s.slots(), 1, "the table ends at its last geometry");
        assert!(s.detach(far).is_err(), "a free id");
        assert!(s.detach(a).is_ok());
        assert_eq!(s.slots(), 0);
        assert_eq!(Arc::strong_count(&g), 1, "the scene's reference went");
        for _ in 0..1000 {
            let id = s.attach(triangles(&d), None).unwrap_or_else(|_| panic!());
            assert_eq!(id, 0, "the smallest free id, as Embree gives");
            assert!(s.detach(id).is_ok());
        }
        assert_eq!(s.slots(), 0);
    }
}
