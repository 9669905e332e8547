//! What the passthrough keeps of the application's geometry (the types,
//! buffers and attachments it sees, beside forwarding them), and the
//! table of each committed scene's triangles that record, replay and
//! verify look the trace's object ids up in.

use std::any::Any;
use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rsa::geometry::triangle::Triangle;
use rsa::geometry::{Primitive, Vec3, NO_HIT};
use rsa::ideal::shim as ideal;
use rsa::run::procedure::process_cpu;
use rsa::scene::TriangleTest;
use xxhash_rust::xxh3::Xxh3;

use crate::base::abi::*;
use crate::base::counts::{Counts, TableCache};

use rsa::ideal::shim::{Recorder, Replayer, Verifier};
use rsa::run::spec::Replay;

use crate::base::real::LIBRARY;

use super::answer::{ANSWER_BYTES, ANSWER_BYTES_RAY_KEYED};
use super::run::{lock, PMode, Pass, Shim, Started};

#[derive(Clone, Copy, Debug)]
pub(super) struct Buf {
    pub(super) ptr: usize,
    pub(super) stride: usize,
    pub(super) count: usize,
    pub(super) format: RTCFormat,
}

#[derive(Debug)]
pub struct GeomInfo {
    /// The geometry's handle, its key in [`Track::geoms`].
    pub(super) handle: usize,
    pub(super) kind: RTCGeometryType,
    pub(super) vertex: Option<Buf>,
    pub(super) index: Option<Buf>,
    /// A buffer of slot 0 was set through `rtcSetGeometryBuffer`, which
    /// the shim does not see.
    pub(super) opaque_buffer: bool,
    /// What else changes the geometry's answers, for the scene's identity
    /// ([`Table::ident`]): its mask, whether it is enabled, and whether it
    /// has filter functions (whose addresses change from run to run).
    pub mask: u32,
    pub enabled: bool,
    pub intersect_filter: bool,
    pub occluded_filter: bool,
}

pub(super) type GeomRef = Arc<Mutex<GeomInfo>>;

#[derive(Default)]
pub(super) struct Track {
    /// The live geometries: those the application or a scene holds. A
    /// geometry leaves when its last reference goes, so that the map does
    /// not grow with geometries made and deleted (and a handle's address,
    /// reused by a new geometry, is that one's).
    pub(super) geoms: HashMap<usize, GeomRef>,
    /// The application's references to each geometry (`rtcNewGeometry` 1,
    /// `rtcRetainGeometry` +1, `rtcReleaseGeometry` -1), while it has any.
    pub(super) geom_refs: HashMap<usize, u64>,
    pub(super) scenes: HashMap<usize, BTreeMap<u32, GeomRef>>,
    /// The application's references to each scene made since the run
    /// began (`rtcNewScene` 1, `rtcRetainScene` +1, `rtcReleaseScene`
    /// -1): at 0 the handle is dead, and its address may come back as
    /// another scene's.
    pub(super) scene_refs: HashMap<usize, u64>,
    /// Each live scene's place in the order of first commits (from 1),
    /// the half of its identity that tells apart two scenes in the same
    /// state.
    pub(super) ordinals: HashMap<usize, u32>,
    pub(super) committed_scenes: u32,
}

impl Track {
    /// Forget those of `handles` that neither the application nor a scene
    /// holds any more: Embree has deleted them.
    pub(super) fn sweep(&mut self, handles: impl IntoIterator<Item = usize>) {
        for key in handles {
            if self.geom_refs.contains_key(&key) {
                continue;
            }
            if self
                .geoms
                .get(&key)
                .is_some_and(|g| Arc::strong_count(g) == 1)
            {
                self.geoms.remove(&key);
            }
        }
    }
}

/// One geometry's place in a scene's [`Table`].
#[derive(Clone, Copy, Debug)]
pub(super) struct Place {
    pub(super) first: u32,
    pub(super) prims: u32,
    pub(super) quads: bool,
}

/// A committed scene's triangles in librsa's primitives, indexed by a flat
/// id: `first` of the geometry plus the primID (times two plus the half,
/// for quads). The trace's object ids are these.
pub struct Table {
    pub(super) prims: Vec<Primitive>,
    pub(super) places: Vec<Option<Place>>,
    /// The triangles' hash (the trace header's, for the first commit).
    pub(super) hash: u64,
    /// Which scene, in which state, a query asks, for the trace's keys
    /// ([`query_key`]): the same in the record run and the replay of a
    /// deterministic program, where a scene's address is not. The scene's
    /// ordinal and the hash of its state at this commit: its triangles
    /// and, for every geometry attached, its id, type, mask, whether
    /// enabled and whether filtered. So the same ray asked of two scenes,
    /// or of one scene before and after a recommit that changed it (an
    /// animation's frames, a detached geometry, a filter set), has two
    /// keys; a commit that changes nothing keeps the key.
    pub(super) ident: u64,
    pub(super) ordinal: u32,
    /// Why the ideal RSA cannot answer this scene (empty when it can).
    pub(super) unsupported: Vec<String>,
}

impl Table {
    /// The flat id of a hit, or `NO_HIT` when it is not a triangle the
    /// table holds.
    pub(super) fn id_of(&self, h: &RTCHit) -> u32 {
        let Some(Some(p)) = self.places.get(h.geom_id as usize) else {
            return NO_HIT;
        };
        if h.prim_id >= p.prims {
            return NO_HIT;
        }
        if p.quads {
            // Embree's quad (v0, v1, v2, v3) is the triangles (v0, v1, v3)
            // and (v2, v3, v1); its u, v run from v2 back in the second.
            p.first + 2 * h.prim_id + (h.u + h.v > 1.0) as u32
        } else {
            p.first + h.prim_id
        }
    }
}

pub(super) fn kind_name(kind: RTCGeometryType) -> String {
    crate::base::geometry::kind_name(kind).to_string()
}

/// Read the triangles of the geometries attached to a scene, each to be
/// tested in a replay with `test`.
///
/// The ideal RSA of a program is one, whichever RSA answers it: the
/// program's recorded answers, each tested once with the test the
/// program's RSA makes. That is the test Embree gives the scene for its
/// flags ([`crate::base::mode::triangle_test`]: Embree's Möller-Trumbore
/// variant, bit for bit, or without it the watertight one), which is
/// also the test swap mode gives librsa's accels and so the ideal RSA's
/// in a swap-mode replay. The passthrough replay tests with it too, so
/// that the profiles of Embree and of librsa's accels on the same
/// program are normalised by the same `T_RSA_MIN`.
///
/// # Safety
/// The buffers are valid as Embree's contract for `rtcCommitScene` says.
pub(super) unsafe fn table_of(
    geoms: &BTreeMap<u32, GeomRef>,
    ordinal: u32,
    test: TriangleTest,
) -> Table {
    let mut prims = Vec::new();
    let mut places = Vec::new();
    let mut unsupported = Vec::new();
    let mut h = Xxh3::new();
    let mut state = Xxh3::new();
    state.update(&ordinal.to_le_bytes());
    for (&gid, g) in geoms {
        let g = lock(g);
        for w in [
            gid,
            g.kind,
            g.mask,
            g.enabled as u32,
            g.intersect_filter as u32,
            g.occluded_filter as u32,
        ] {
            state.update(&w.to_le_bytes());
        }
        let quads = g.kind == RTC_GEOMETRY_TYPE_QUAD;
        if g.kind != RTC_GEOMETRY_TYPE_TRIANGLE && !quads {
            unsupported.push(format!(
                "geometry {gid} is {} (the ideal RSA tests only triangles and quads)",
                kind_name(g.kind)
            ));
            continue;
        }
        let (Some(vb), Some(ib)) = (g.vertex, g.index) else {
            // Without a buffer (and none the shim cannot see) the geometry
            // is empty, as Embree takes it: nothing to test.
            if g.opaque_buffer {
                unsupported.push(format!(
                    "geometry {gid} has an RTCBuffer (buffers set through rtcSetGeometryBuffer are not seen by rsa_embree3)"
                ));
            }
            continue;
        };
        if vb.format != RTC_FORMAT_FLOAT3
            || ib.format
                != if quads {
                    RTC_FORMAT_UINT4
                } else {
                    RTC_FORMAT_UINT3
                }
        {
            unsupported.push(format!(
                "geometry {gid}: buffer formats {:#x} and {:#x}",
                vb.format, ib.format
            ));
            continue;
        }
        let vertex = |i: u32| -> Vec3 {
            if i as usize >= vb.count {
                return Vec3::splat(f32::NAN);
            }
            // SAFETY: i < count, the buffer valid by the caller's contract.
            let p =
                unsafe { ((vb.ptr + i as usize * vb.stride) as *const [f32; 3]).read_unaligned() };
            Vec3::from(p)
        };
        let first = prims.len() as u32;
        h.update(&gid.to_le_bytes());
        h.update(&g.kind.to_le_bytes());
        let mut push = |v: [Vec3; 3], h: &mut Xxh3| {
            for p in v {
                for x in p.to_array() {
                    h.update(&x.to_bits().to_le_bytes());
                }
            }
            // A triangle Embree skips (an index out of range, a vertex not
            // finite) is never recorded as hit: its test just fails.
            prims.push(match test {
                TriangleTest::Embree => Primitive::Moeller(Triangle { v }),
                TriangleTest::Watertight => Primitive::Triangle(Triangle { v }),
            });
        };
        for p in 0..ib.count {
            let at = ib.ptr + p * ib.stride;
            if quads {
                // SAFETY: p < count, as above.
                let q = unsafe { (at as *const [u32; 4]).read_unaligned() }.map(vertex);
                push([q[0], q[1], q[3]], &mut h);
                // The second half in the order swap mode gives it for the
                // same test (`crate::swap::scene`).
                if test == TriangleTest::Embree {
                    push([q[2], q[1], q[3]], &mut h);
                } else {
                    push([q[2], q[3], q[1]], &mut h);
                }
            } else {
                // SAFETY: as above.
                let t = unsafe { (at as *const [u32; 3]).read_unaligned() }.map(vertex);
                push(t, &mut h);
            }
        }
        if places.len() <= gid as usize {
            places.resize(gid as usize + 1, None);
        }
        places[gid as usize] = Some(Place {
            first,
            prims: ib.count as u32,
            quads,
        });
    }
    let hash = h.digest();
    state.update(&hash.to_le_bytes());
    Table {
        prims,
        places,
        hash,
        ident: state.digest(),
        ordinal,
        unsupported,
    }
}

/// The thread's cache of its last scene's table ([`TableCache`]) is
/// what lets a query, so that a query in
/// record, replay or verify mode finds its scene's table without the lock
/// of [`Pass::tables`]: one load of [`GENERATION`] and two compares. The
/// cache owns its table (an `Arc` clone), so that a recommitted or
/// released scene's old table is freed once the map and every thread's
/// cache have let it go (at most one stale table per thread: a
/// recommitting animation no longer grows by a table a frame). It lives in
/// the thread's [`crate::base::counts::Counts`], written only by its
/// thread.
/// Bumped by every commit and every scene's last release: a thread's
/// cached table is then looked up again.
pub(super) static GENERATION: AtomicU64 = AtomicU64::new(0);

/// Clears [`TableCache::busy`] when the borrow ends, by unwinding too.
pub(super) struct Lent<'a>(&'a TableCache);

impl Drop for Lent<'_> {
    fn drop(&mut self) {
        self.0.busy.set(false);
    }
}

impl Pass {
    pub fn new_geometry(&self, g: RTCGeometry, kind: RTCGeometryType) {
        if !self.tracks() || g.is_null() {
            return;
        }
        let info = GeomInfo {
            handle: g as usize,
            kind,
            vertex: None,
            index: None,
            opaque_buffer: false,
            // Embree's defaults.
            mask: u32::MAX,
            enabled: true,
            intersect_filter: false,
            occluded_filter: false,
        };
        let mut t = lock(&self.track);
        t.geoms.insert(g as usize, Arc::new(Mutex::new(info)));
        t.geom_refs.insert(g as usize, 1);
    }

    pub fn retain_geometry(&self, g: RTCGeometry) {
        if !self.tracks() {
            return;
        }
        if let Some(n) = lock(&self.track).geom_refs.get_mut(&(g as usize)) {
            *n += 1;
        }
    }

    /// Before the real `rtcReleaseGeometry` (so that the address cannot be
    /// a new geometry's yet).
    pub fn release_geometry(&self, g: RTCGeometry) {
        if !self.tracks() {
            return;
        }
        let key = g as usize;
        let mut t = lock(&self.track);
        match t.geom_refs.get_mut(&key) {
            Some(n) if *n > 1 => *n -= 1,
            Some(_) => {
                t.geom_refs.remove(&key);
                t.sweep([key]);
            }
            None => {}
        }
    }

    /// Geometries tracked (the report's `geometries_tracked_at_exit`).
    pub(super) fn geometries_tracked(&self) -> usize {
        lock(&self.track).geoms.len()
    }

    #[allow(clippy::too_many_arguments)]
    pub fn set_buffer(
        &self,
        g: RTCGeometry,
        ty: RTCBufferType,
        slot: u32,
        format: RTCFormat,
        ptr: *const u8,
        stride: usize,
        count: usize,
        opaque: bool,
    ) {
        if !self.tracks() || slot != 0 {
            return;
        }
        let Some(info) = lock(&self.track).geoms.get(&(g as usize)).cloned() else {
            return;
        };
        let mut info = lock(&info);
        let buf = (!ptr.is_null() && !opaque).then_some(Buf {
            ptr: ptr as usize,
            stride,
            count,
            format,
        });
        match ty {
            RTC_BUFFER_TYPE_INDEX => info.index = buf,
            RTC_BUFFER_TYPE_VERTEX => info.vertex = buf,
            _ => return,
        }
        info.opaque_buffer |= opaque;
    }

    /// A change of a geometry's mask, enabling or filters.
    pub fn geometry_state(&self, g: RTCGeometry, change: impl FnOnce(&mut GeomInfo)) {
        if !self.tracks() {
            return;
        }
        let Some(info) = lock(&self.track).geoms.get(&(g as usize)).cloned() else {
            return;
        };
        change(&mut lock(&info));
    }

    pub fn attach(&self, scene: RTCScene, g: RTCGeometry, id: u32) {
        if !self.tracks() || id == RTC_INVALID_GEOMETRY_ID {
            return;
        }
        let mut t = lock(&self.track);
        if let Some(info) = t.geoms.get(&(g as usize)).cloned() {
            t.scenes.entry(scene as usize).or_default().insert(id, info);
        }
    }

    pub fn detach(&self, scene: RTCScene, id: u32) {
        if !self.tracks() {
            return;
        }
        let mut t = lock(&self.track);
        let gone = t
            .scenes
            .get_mut(&(scene as usize))
            .and_then(|s| s.remove(&id));
        if let Some(g) = gone {
            let key = lock(&g).handle;
            drop(g);
            t.sweep([key]);
        }
    }

    /// After the real `rtcCommitScene` of a scene with `flags`: the
    /// scene's table, and at the first commit the trace and the start of
    /// `T_R`.
    pub fn committed(&self, scene: RTCScene, flags: RTCSceneFlags, began: Instant) {
        if self.tracks() {
            let (geoms, ordinal) = {
                let mut t = lock(&self.track);
                let geoms = t.scenes.get(&(scene as usize)).cloned().unwrap_or_default();
                let ordinal = match t.ordinals.get(&(scene as usize)) {
                    Some(&o) => o,
                    None => {
                        t.committed_scenes = t.committed_scenes.wrapping_add(1);
                        let o = t.committed_scenes;
                        t.ordinals.insert(scene as usize, o);
                        o
                    }
                };
                (geoms, ordinal)
            };
            let test = crate::base::mode::triangle_test(flags);
            // SAFETY: right after the application's rtcCommitScene, whose
            // contract keeps the buffers valid.
            let table = Arc::new(unsafe { table_of(&geoms, ordinal, test) });
            lock(&self.test_kinds).extend(ideal::test_kinds(&table.prims));
            if self.mode != PMode::Record && !table.unsupported.is_empty() {
                self.refused.store(true, Ordering::Relaxed);
                self.fail(format!(
                    "RSA_MODE={} cannot answer this scene without Embree: {}",
                    self.run.mode.name(),
                    table.unsupported.join("; ")
                ));
            }
            // The old table, if any, goes when no thread's cache holds it.
            lock(&self.tables).insert(scene as usize, table.clone());
            GENERATION.fetch_add(1, Ordering::Release);
            self.shim.get_or_init(|| self.open(&table));
        }
        self.started.get_or_init(|| Started {
            at: Instant::now(),
            cpu: process_cpu(),
            t_b: began.elapsed().as_secs_f64(),
            n_obj: lock(&self.tables)
                .get(&(scene as usize))
                .map_or(0, |t| t.prims.len() as u64),
        });
    }

    /// The trace of the run, opened or read at the first commit.
    pub(super) fn open(&self, first: &Table) -> Shim {
        let path = self.run.trace.clone().unwrap_or_default();
        let accel = format!("embree (passthrough to {LIBRARY})");
        let load = || -> Result<rsa::ideal::Trace, String> {
            let t = ideal::load(&path, first.hash, 0).map_err(|e| e.message)?;
            if t.header.extra == ANSWER_BYTES_RAY_KEYED {
                return Err(format!(
                    "trace '{path}' was recorded by an earlier rsa_embree3, whose answers are keyed by the ray alone ({ANSWER_BYTES_RAY_KEYED} bytes of answer per query); this one keys them by the ray, its mask and the scene asked ({ANSWER_BYTES} bytes): record the trace again"
                ));
            }
            if t.header.extra != ANSWER_BYTES {
                return Err(format!(
                    "trace '{path}' was not recorded by rsa_embree3's passthrough mode (it holds {} bytes of answer per query, not {ANSWER_BYTES}; recorded by {})",
                    t.header.extra, t.header.accel
                ));
            }
            Ok(t)
        };
        let made = match self.mode {
            PMode::Record => Recorder::create_extra(
                std::path::Path::new(&path),
                first.hash,
                0,
                &accel,
                ANSWER_BYTES,
            )
            .map(|r| Shim::Record(Box::new(r)))
            .map_err(|e| e.message),
            PMode::Replay => load()
                .map(|t| Shim::Replay(Replayer::new(&path, t, self.run.replay == Replay::Keyed))),
            PMode::Verify => load().map(|t| Shim::Verify(Verifier::new(&path, t))),
            _ => Ok(Shim::None),
        };
        made.unwrap_or_else(|e| {
            self.refused.store(true, Ordering::Relaxed);
            self.fail(e);
            Shim::None
        })
    }

    pub fn new_scene(&self, scene: RTCScene) {
        if !self.tracks() || scene.is_null() {
            return;
        }
        lock(&self.track).scene_refs.insert(scene as usize, 1);
    }

    pub fn retain_scene(&self, scene: RTCScene) {
        if !self.tracks() {
            return;
        }
        if let Some(n) = lock(&self.track).scene_refs.get_mut(&(scene as usize)) {
            *n += 1;
        }
    }

    /// Before the real `rtcReleaseScene` (so that the address cannot be a
    /// new scene's yet): at the last reference the scene's table and
    /// attachments go.
    pub fn release_scene(&self, scene: RTCScene) {
        if !self.tracks() {
            return;
        }
        let key = scene as usize;
        {
            let mut t = lock(&self.track);
            match t.scene_refs.get_mut(&key) {
                Some(n) if *n > 1 => {
                    *n -= 1;
                    return;
                }
                Some(_) => {}
                None => return,
            }
            t.scene_refs.remove(&key);
            let attached = t.scenes.remove(&key).unwrap_or_default();
            let handles: Vec<usize> = attached.values().map(|g| lock(g).handle).collect();
            drop(attached);
            t.sweep(handles);
            t.ordinals.remove(&key);
        }
        let old = lock(&self.tables).remove(&key);
        GENERATION.fetch_add(1, Ordering::Release);
        drop(old);
    }

    /// Tables held for live scenes (the report's `scene_tables_at_exit`).
    pub(super) fn tables_held(&self) -> usize {
        lock(&self.tables).len()
    }

    /// `f` with the table of `scene` (None: never committed, or released),
    /// from the thread's cache when it is still current. A nested query
    /// inside `f` (none of the shim's own; a filter function's, through
    /// Embree) finds the cache lent and looks its table up under the lock,
    /// leaving the cache as it is.
    #[inline]
    pub(super) fn with_table<R>(
        &self,
        c: &Counts,
        scene: RTCScene,
        f: impl FnOnce(Option<&Table>) -> R,
    ) -> R {
        let gen = GENERATION.load(Ordering::Acquire);
        // The thread's cache is in its counts (no thread-local: that is a
        // call to `__tls_get_addr` in a shared library).
        let cache = &c.last_table;
        if !cache.busy.get() && cache.scene.get() == scene as usize && cache.generation.get() == gen
        {
            // SAFETY: only this thread reads or writes its cache, and it
            // replaces `table` only when not busy: the `Arc` it holds
            // stays while `f` runs with `busy` set.
            let held = unsafe { &*cache.table.get() };
            if let Some(t) = held.as_deref().and_then(|t| t.downcast_ref::<Table>()) {
                cache.busy.set(true);
                let _lent = Lent(cache);
                return f(Some(t));
            }
        }
        self.with_table_slow(cache, scene, gen, f)
    }

    #[cold]
    #[inline(never)]
    pub(super) fn with_table_slow<R>(
        &self,
        cache: &TableCache,
        scene: RTCScene,
        gen: u64,
        f: impl FnOnce(Option<&Table>) -> R,
    ) -> R {
        let t = lock(&self.tables).get(&(scene as usize)).cloned();
        if !cache.busy.get() {
            // SAFETY: this thread's cache, not lent: no reference into it
            // is live. The table it held before is dropped here unless
            // the map or another cache still holds it. (A table that
            // arrived after `gen` was read is cached under the older
            // generation: looked up again next time.)
            unsafe {
                *cache.table.get() = t.clone().map(|t| t as Arc<dyn Any + Send + Sync>);
            }
            cache.scene.set(scene as usize);
            cache.generation.set(gen);
        }
        f(t.as_deref())
    }
}
