//! Geometries: triangle and quad meshes with their index and vertex
//! buffers (shared with the application or owned here), and user
//! geometries with their primitive count and callbacks; mask, user data
//! and filter functions. Nothing is read from the buffers, nor any bounds
//! asked, until the scene is committed, as in Embree.

use std::ffi::c_void;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use crate::base::abi::*;
use crate::base::boundary::{Fail, Res, Tagged, DEAD, GEOMETRY_TAG};
use crate::base::buffer::BufferObject;
use crate::base::device::Device;
use crate::base::fallback::{Forwarded, Handle, Mirror};

/// One buffer: where its items are and how they are laid out.
pub struct Buffer {
    /// First item (after the byte offset).
    ptr: *const u8,
    pub stride: usize,
    pub count: usize,
    pub format: RTCFormat,
    /// The buffer object the items are in (from `rtcSetGeometryBuffer` or
    /// `rtcSetNewGeometryBuffer`): one reference, held as long as the view.
    _keep: Option<Arc<BufferObject>>,
}

// SAFETY: the view only holds an address (and a buffer object, which is
// Send); the application promises (the Embree contract) that shared memory
// stays valid and is not written while a commit reads it; owned memory is
// only written by the application through the pointer it was given.
unsafe impl Send for Buffer {}

impl Buffer {
    /// Read item `i` as `N` values of 4 bytes.
    ///
    /// # Safety
    /// `i < count`, and the memory is valid as the Embree contract requires
    /// (shared buffers alive and at least `offset + count * stride` long).
    pub unsafe fn read<T: Copy, const N: usize>(&self, i: usize) -> [T; N] {
        // SAFETY: the caller's contract; unaligned reads allow any offset.
        unsafe { (self.ptr.add(i * self.stride) as *const [T; N]).read_unaligned() }
    }

    pub fn data(&self) -> *mut c_void {
        self.ptr as *mut c_void
    }
}

pub struct GeomState {
    pub index: Option<Buffer>,
    pub vertex: Option<Buffer>,
    /// Vertex attribute buffers, for `rtcInterpolate`.
    pub attributes: Vec<Option<Buffer>>,
    pub mask: u32,
    pub user: usize,
    pub intersect_filter: RTCFilterFunctionN,
    pub occluded_filter: RTCFilterFunctionN,
    pub enabled: bool,
    /// A user geometry's primitives and callbacks (Embree's: the bounds
    /// read at the scene's commit, the others called by its queries).
    pub user_count: u32,
    pub bounds_fn: Option<BoundsFn>,
    pub intersect_fn: Option<UserFn>,
    pub occluded_fn: Option<UserFn>,
    /// Bumped by every `rtcCommitGeometry` (and enable/disable): the scene
    /// rebuilds when one of its geometries has a new version.
    pub version: u64,
}

#[repr(C)]
pub struct Geometry {
    magic: AtomicU64,
    pub device: Arc<Device>,
    pub kind: RTCGeometryType,
    state: Mutex<GeomState>,
    /// Set when the geometry's calls go to the real library: a type swap
    /// mode lacks, or motion blur ([`crate::base::fallback`]).
    forwarded: OnceLock<Forwarded>,
    /// The real copy of this geometry for forwarded scenes, as of a
    /// version of its state.
    mirror: Mutex<Option<Mirror>>,
}

impl Tagged for Geometry {
    const TAG: u64 = GEOMETRY_TAG;
    const WHAT: &'static str = "geometry";
    fn tag(&self) -> &AtomicU64 {
        &self.magic
    }
}

impl Drop for Geometry {
    fn drop(&mut self) {
        self.magic.store(DEAD, Ordering::Relaxed);
    }
}

pub fn kind_name(kind: RTCGeometryType) -> &'static str {
    match kind {
        RTC_GEOMETRY_TYPE_TRIANGLE => "RTC_GEOMETRY_TYPE_TRIANGLE",
        RTC_GEOMETRY_TYPE_QUAD => "RTC_GEOMETRY_TYPE_QUAD",
        2 => "RTC_GEOMETRY_TYPE_GRID",
        8 => "RTC_GEOMETRY_TYPE_SUBDIVISION",
        15 => "RTC_GEOMETRY_TYPE_CONE_LINEAR_CURVE",
        16 => "RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE",
        17 => "RTC_GEOMETRY_TYPE_FLAT_LINEAR_CURVE",
        24 => "RTC_GEOMETRY_TYPE_ROUND_BEZIER_CURVE",
        25 => "RTC_GEOMETRY_TYPE_FLAT_BEZIER_CURVE",
        26 => "RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_BEZIER_CURVE",
        32 => "RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE",
        33 => "RTC_GEOMETRY_TYPE_FLAT_BSPLINE_CURVE",
        34 => "RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_BSPLINE_CURVE",
        40 => "RTC_GEOMETRY_TYPE_ROUND_HERMITE_CURVE",
        41 => "RTC_GEOMETRY_TYPE_FLAT_HERMITE_CURVE",
        42 => "RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_HERMITE_CURVE",
        50 => "RTC_GEOMETRY_TYPE_SPHERE_POINT",
        51 => "RTC_GEOMETRY_TYPE_DISC_POINT",
        52 => "RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT",
        58 => "RTC_GEOMETRY_TYPE_ROUND_CATMULL_ROM_CURVE",
        59 => "RTC_GEOMETRY_TYPE_FLAT_CATMULL_ROM_CURVE",
        60 => "RTC_GEOMETRY_TYPE_NORMAL_ORIENTED_CATMULL_ROM_CURVE",
        120 => "RTC_GEOMETRY_TYPE_USER",
        121 => "RTC_GEOMETRY_TYPE_INSTANCE",
        _ => "an unknown type",
    }
}

/// `RTC_FORMAT_FLOAT16`, the widest vertex attribute.
const RTC_FORMAT_FLOAT16: RTCFormat = RTC_FORMAT_FLOAT + 15;

/// The floats of one item of a float format (`FLOAT` .. `FLOAT16`), or 0.
fn format_floats(format: RTCFormat) -> usize {
    if (RTC_FORMAT_FLOAT..=RTC_FORMAT_FLOAT16).contains(&format) {
        (format - RTC_FORMAT_FLOAT + 1) as usize
    } else {
        0
    }
}

/// The bytes of one item of a format this library accepts.
fn format_bytes(format: RTCFormat) -> usize {
    match format {
        RTC_FORMAT_UINT3 => 12,
        RTC_FORMAT_UINT4 => 16,
        f => 4 * format_floats(f),
    }
}

/// The formats of vertex attributes: 1 to 16 floats.
const FLOATS: [RTCFormat; 16] = {
    let mut f = [0; 16];
    let mut i = 0;
    while i < 16 {
        f[i] = RTC_FORMAT_FLOAT + i as RTCFormat;
        i += 1;
    }
    f
};

impl Geometry {
    pub fn new(device: Arc<Device>, kind: RTCGeometryType) -> Res<Geometry> {
        let native = [
            RTC_GEOMETRY_TYPE_TRIANGLE,
            RTC_GEOMETRY_TYPE_QUAD,
            RTC_GEOMETRY_TYPE_USER,
        ]
        .contains(&kind);
        let g = Geometry {
            magic: AtomicU64::new(GEOMETRY_TAG),
            device,
            kind,
            state: Mutex::new(GeomState {
                index: None,
                vertex: None,
                attributes: Vec::new(),
                mask: u32::MAX,
                user: 0,
                intersect_filter: None,
                occluded_filter: None,
                enabled: true,
                user_count: 0,
                bounds_fn: None,
                intersect_fn: None,
                occluded_fn: None,
                version: 0,
            }),
            forwarded: OnceLock::new(),
            mirror: Mutex::new(None),
        };
        if !native {
            let why = kind_name(kind).to_string();
            g.forward(why).map_err(|e| {
                Fail::operation(format!(
                    "geometry type {kind} ({}) is not implemented by rsa_embree3 in swap mode, \
                     and {}",
                    kind_name(kind),
                    e.msg
                ))
                .on(&g.device)
            })?;
        }
        Ok(g)
    }

    /// The real geometry this one's calls go to, if they go there.
    pub fn forwarded(&self) -> Option<&Forwarded> {
        self.forwarded.get()
    }

    /// From now on, this geometry's calls go to a real geometry of its
    /// type, made with its state so far (`why`: what swap mode lacks).
    pub fn forward(&self, why: String) -> Res<&Forwarded> {
        if let Some(f) = self.forwarded.get() {
            return Ok(f);
        }
        let st = self.state();
        let h = self.build_real(&st)?;
        drop(st);
        let _ = self.forwarded.set(Forwarded::new(h, why));
        self.state().version += 1;
        Ok(self.forwarded.get().expect("set above"))
    }

    /// The real geometry a forwarded scene attaches: the forwarded one,
    /// or a copy of this one's state, committed (made again when the
    /// state has a new version).
    pub fn real_for_scene(&self) -> Res<Handle> {
        if let Some(f) = self.forwarded.get() {
            return Ok(f.handle);
        }
        let st = self.state();
        let mut m = self.mirror.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(m) = m.as_ref().filter(|m| m.version == st.version) {
            return Ok(m.handle);
        }
        let h = self.build_real(&st)?;
        let mirror = Mirror {
            version: st.version,
            handle: h,
        };
        crate::base::fallback::call(&self.device, |r| {
            // SAFETY: the real geometry just made.
            unsafe { (r.rtcCommitGeometry)(h.0) }
        })?;
        *m = Some(mirror);
        Ok(h)
    }

    /// A real geometry of this one's type with its state `st`: buffers
    /// shared (the shim's memory or the application's), mask, user data,
    /// filters, a user geometry's primitives and callbacks, enabled or
    /// not. Not committed.
    fn build_real(&self, st: &GeomState) -> Res<Handle> {
        let d = Device::real(&self.device)?;
        let kind = self.kind;
        let g = crate::base::fallback::call(&self.device, |r| {
            // SAFETY: the real device of this geometry's device.
            unsafe { (r.rtcNewGeometry)(d.0, kind) }
        })?;
        if g.is_null() {
            return Err(self.fail(Fail::operation(format!(
                "Embree could not make a geometry of type {kind} ({})",
                kind_name(kind)
            ))));
        }
        let h = Handle(g);
        let set = || -> Res<()> {
            let shared = |ty: RTCBufferType, slot: u32, b: &Buffer| {
                crate::base::fallback::call(&self.device, |r| {
                    // SAFETY: the buffer's memory, which this geometry's
                    // state keeps (owned) or the application keeps valid
                    // (shared), as it would for Embree.
                    unsafe {
                        (r.rtcSetSharedGeometryBuffer)(
                            g,
                            ty,
                            slot,
                            b.format,
                            b.data(),
                            0,
                            b.stride,
                            b.count,
                        )
                    }
                })
            };
            if !st.attributes.is_empty() {
                let n = st.attributes.len() as u32;
                crate::base::fallback::call(&self.device, |r| {
                    // SAFETY: the real geometry just made.
                    unsafe { (r.rtcSetGeometryVertexAttributeCount)(g, n) }
                })?;
            }
            if let Some(b) = &st.index {
                shared(RTC_BUFFER_TYPE_INDEX, 0, b)?;
            }
            if let Some(b) = &st.vertex {
                shared(RTC_BUFFER_TYPE_VERTEX, 0, b)?;
            }
            for (slot, b) in st.attributes.iter().enumerate() {
                if let Some(b) = b {
                    shared(RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE, slot as u32, b)?;
                }
            }
            let bounds = st
                .bounds_fn
                .map_or(std::ptr::null_mut(), |f| f as *mut c_void);
            let intersect = st
                .intersect_fn
                .map_or(std::ptr::null_mut(), |f| f as *mut c_void);
            let occluded = st
                .occluded_fn
                .map_or(std::ptr::null_mut(), |f| f as *mut c_void);
            let user_kind = kind == RTC_GEOMETRY_TYPE_USER;
            crate::base::fallback::call(&self.device, |r| {
                // SAFETY: the real geometry just made, with what the
                // application gave this one.
                // Only what was set: Embree refuses filters, for one, on
                // instances.
                unsafe {
                    if st.mask != u32::MAX {
                        (r.rtcSetGeometryMask)(g, st.mask);
                    }
                    if st.user != 0 {
                        (r.rtcSetGeometryUserData)(g, st.user as *mut c_void);
                    }
                    if st.intersect_filter.is_some() {
                        (r.rtcSetGeometryIntersectFilterFunction)(g, st.intersect_filter);
                    }
                    if st.occluded_filter.is_some() {
                        (r.rtcSetGeometryOccludedFilterFunction)(g, st.occluded_filter);
                    }
                    if user_kind {
                        (r.rtcSetGeometryUserPrimitiveCount)(g, st.user_count);
                        (r.rtcSetGeometryBoundsFunction)(g, bounds, std::ptr::null_mut());
                        (r.rtcSetGeometryIntersectFunction)(g, intersect);
                        (r.rtcSetGeometryOccludedFunction)(g, occluded);
                    }
                    if !st.enabled {
                        (r.rtcDisableGeometry)(g);
                    }
                }
            })
        };
        if let Err(e) = set() {
            crate::base::fallback::release(h, |r| r.rtcReleaseGeometry);
            return Err(e);
        }
        Ok(h)
    }

    pub fn state(&self) -> MutexGuard<'_, GeomState> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn fail(&self, f: Fail) -> Fail {
        f.on(&self.device)
    }

    /// The format each buffer of this geometry must have.
    fn check_format(
        &self,
        ty: RTCBufferType,
        slot: u32,
        format: RTCFormat,
        stride: usize,
    ) -> Res<()> {
        let (want, name) = match ty {
            RTC_BUFFER_TYPE_INDEX if self.kind == RTC_GEOMETRY_TYPE_TRIANGLE => {
                (&[RTC_FORMAT_UINT3][..], "RTC_FORMAT_UINT3")
            }
            RTC_BUFFER_TYPE_INDEX => (&[RTC_FORMAT_UINT4][..], "RTC_FORMAT_UINT4"),
            RTC_BUFFER_TYPE_VERTEX => (&[RTC_FORMAT_FLOAT3][..], "RTC_FORMAT_FLOAT3"),
            RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE => (&FLOATS[..], "RTC_FORMAT_FLOAT..FLOAT16"),
            _ => {
                return Err(self.fail(Fail::operation(format!(
                    "buffer type {ty} is not supported by rsa_embree3 for {} in swap mode",
                    kind_name(self.kind)
                ))))
            }
        };
        if ty == RTC_BUFFER_TYPE_VERTEX && slot != 0 {
            return Err(self.fail(Fail::operation(format!(
                "vertex buffer slot {slot}: motion blur (more than one time step) is not \
                 supported by rsa_embree3 in swap mode"
            ))));
        }
        // Embree's codes: a wrong format or a misaligned stride is an
        // invalid operation. A stride below the item's size is accepted,
        // as Embree does (items overlap; a new buffer has the 16 spare
        // bytes that make the last one readable).
        if !want.contains(&format) {
            return Err(self.fail(Fail::operation(format!(
                "buffer format {format:#x} for buffer type {ty} of {}: expected {name}",
                kind_name(self.kind)
            ))));
        }
        if !stride.is_multiple_of(4) {
            return Err(self.fail(Fail::operation(format!(
                "byte stride {stride} is not a multiple of 4"
            ))));
        }
        Ok(())
    }

    fn put(&self, ty: RTCBufferType, slot: u32, buf: Buffer) {
        let mut s = self.state();
        match ty {
            RTC_BUFFER_TYPE_INDEX => s.index = Some(buf),
            RTC_BUFFER_TYPE_VERTEX => s.vertex = Some(buf),
            _ => {
                let slot = slot as usize;
                if s.attributes.len() <= slot {
                    s.attributes.resize_with(slot + 1, || None);
                }
                s.attributes[slot] = Some(buf);
            }
        }
    }

    /// `rtcSetNewGeometryBuffer`.
    pub fn new_buffer(
        &self,
        ty: RTCBufferType,
        slot: u32,
        format: RTCFormat,
        stride: usize,
        count: usize,
    ) -> Res<*mut c_void> {
        self.check_format(ty, slot, format, stride)?;
        let bytes = stride
            .checked_mul(count)
            .ok_or_else(|| self.fail(Fail::invalid(format!("{count} items of {stride} bytes"))))?;
        let obj = Arc::new(BufferObject::new(self.device.clone(), bytes)?);
        let ptr = obj.data();
        self.put(
            ty,
            slot,
            Buffer {
                ptr: ptr as *const u8,
                stride,
                count,
                format,
                _keep: Some(obj),
            },
        );
        Ok(ptr)
    }

    /// `rtcSetGeometryBuffer`: a view of `count` items at `stride` from
    /// byte `offset` of a buffer object, which must hold them all.
    #[allow(clippy::too_many_arguments)]
    pub fn set_buffer(
        &self,
        ty: RTCBufferType,
        slot: u32,
        format: RTCFormat,
        obj: Arc<BufferObject>,
        offset: usize,
        stride: usize,
        count: usize,
    ) -> Res<()> {
        self.check_format(ty, slot, format, stride)?;
        if !Arc::ptr_eq(&obj.device, &self.device) {
            return Err(self.fail(Fail::invalid(
                "geometry and buffer belong to different devices",
            )));
        }
        if !(obj.data() as usize).wrapping_add(offset).is_multiple_of(4) {
            return Err(self.fail(Fail::operation(format!(
                "data at byte offset {offset} are not 4-byte aligned"
            ))));
        }
        let item = format_bytes(format);
        let end = match count {
            0 => Some(offset),
            n => stride
                .checked_mul(n - 1)
                .and_then(|b| b.checked_add(offset))
                .and_then(|b| b.checked_add(item)),
        };
        if end.is_none_or(|e| e > obj.bytes) {
            return Err(self.fail(Fail::invalid(format!(
                "{count} items of {item} bytes at stride {stride} from byte {offset} do not fit \
                 in the buffer of {} bytes",
                obj.bytes
            ))));
        }
        let first = (obj.data() as *const u8).wrapping_add(offset);
        self.put(
            ty,
            slot,
            Buffer {
                ptr: first,
                stride,
                count,
                format,
                _keep: Some(obj),
            },
        );
        Ok(())
    }

    /// `rtcSetSharedGeometryBuffer`.
    #[allow(clippy::too_many_arguments)]
    pub fn shared_buffer(
        &self,
        ty: RTCBufferType,
        slot: u32,
        format: RTCFormat,
        ptr: *const c_void,
        offset: usize,
        stride: usize,
        count: usize,
    ) -> Res<()> {
        self.check_format(ty, slot, format, stride)?;
        if ptr.is_null() && offset == 0 {
            // Embree's buffer of a NULL pointer is one of its own.
            return self.new_buffer(ty, slot, format, stride, count).map(|_| ());
        }
        if ptr.is_null() {
            return Err(self.fail(Fail::invalid("shared buffer pointer is NULL")));
        }
        if !(ptr as usize).wrapping_add(offset).is_multiple_of(4) {
            return Err(self.fail(Fail::operation(format!(
                "data at byte offset {offset} are not 4-byte aligned"
            ))));
        }
        let first = (ptr as *const u8).wrapping_add(offset);
        self.put(
            ty,
            slot,
            Buffer {
                ptr: first,
                stride,
                count,
                format,
                _keep: None,
            },
        );
        Ok(())
    }

    /// `rtcGetGeometryBufferData`.
    pub fn buffer_data(&self, ty: RTCBufferType, slot: u32) -> Res<*mut c_void> {
        let s = self.state();
        let b = match ty {
            RTC_BUFFER_TYPE_INDEX => s.index.as_ref(),
            RTC_BUFFER_TYPE_VERTEX if slot == 0 => s.vertex.as_ref(),
            RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE => {
                s.attributes.get(slot as usize).and_then(|b| b.as_ref())
            }
            _ => None,
        };
        match b {
            Some(b) => Ok(b.data()),
            None => Err(self.fail(Fail::invalid(format!(
                "no buffer of type {ty} in slot {slot}"
            )))),
        }
    }

    /// `rtcUpdateGeometryBuffer`: the buffer exists; its change is picked up
    /// at the next commit of the geometry and the scene.
    pub fn update_buffer(&self, ty: RTCBufferType, slot: u32) -> Res<()> {
        self.buffer_data(ty, slot).map(|_| ())
    }

    /// `rtcCommitGeometry`. A mesh without its index or vertex buffer (or
    /// with zero items in one) is an empty geometry, as in Embree: it is
    /// committed, attached and built like any other and is never hit.
    pub fn commit(&self) -> Res<()> {
        self.state().version += 1;
        Ok(())
    }

    /// `rtcInterpolate`: the values of the vertex buffer or vertex
    /// attribute `slot` at (u, v) of primitive `prim`, and their first
    /// derivatives (the second are 0), as Embree interpolates triangles
    /// (linearly) and quads (as the triangles (v0, v1, v3) and (v2, v3,
    /// v1) that Embree cuts them into, the second where u + v > 1). Read
    /// from the buffers as they are now, committed or not, as in Embree.
    ///
    /// # Safety
    /// Each of the outputs is NULL or holds `a.value_count` floats; the
    /// buffers are valid as for a commit.
    pub unsafe fn interpolate(&self, a: &RTCInterpolateArguments) -> Res<()> {
        let s = self.state();
        let buf = match a.buffer_type {
            RTC_BUFFER_TYPE_VERTEX if a.buffer_slot == 0 => s.vertex.as_ref(),
            RTC_BUFFER_TYPE_VERTEX_ATTRIBUTE => s
                .attributes
                .get(a.buffer_slot as usize)
                .and_then(|b| b.as_ref()),
            _ => None,
        };
        let Some(buf) = buf else {
            return Err(self.fail(Fail::invalid(format!(
                "no buffer of type {} in slot {} to interpolate",
                a.buffer_type, a.buffer_slot
            ))));
        };
        let Some(index) = s.index.as_ref().filter(|i| (a.prim_id as usize) < i.count) else {
            return Err(self.fail(Fail::invalid(format!(
                "primitive {} out of range",
                a.prim_id
            ))));
        };
        let n = a.value_count as usize;
        if n > format_floats(buf.format) {
            return Err(self.fail(Fail::invalid(format!(
                "{n} values from a buffer of {} floats an item",
                format_floats(buf.format)
            ))));
        }
        let quad = self.kind == RTC_GEOMETRY_TYPE_QUAD;
        // SAFETY: prim_id < count, checked; the buffer valid by the contract.
        let q: [u32; 4] = unsafe {
            if quad {
                index.read::<u32, 4>(a.prim_id as usize)
            } else {
                let t = index.read::<u32, 3>(a.prim_id as usize);
                [t[0], t[1], t[2], 0]
            }
        };
        let (u, v) = (a.u, a.v);
        // The triangle (p0, p1, p2) the point is in, its coordinates in
        // it, and whether they run against (u, v) (the derivatives are
        // then p0 - p1 and p0 - p2, as Embree writes them: no -0).
        let (t, tu, tv, flip) = if !quad {
            ([q[0], q[1], q[2]], u, v, false)
        } else if u + v <= 1.0 {
            ([q[0], q[1], q[3]], u, v, false)
        } else {
            ([q[2], q[3], q[1]], 1.0 - u, 1.0 - v, true)
        };
        if t.iter().any(|&i| i as usize >= buf.count) {
            return Err(self.fail(Fail::invalid(format!(
                "primitive {} has a vertex index out of range",
                a.prim_id
            ))));
        }
        let w = 1.0 - tu - tv;
        let put = |out: *mut f32, j: usize, x: f32| {
            if !out.is_null() {
                // SAFETY: the caller's contract: `n` floats.
                unsafe { out.add(j).write_unaligned(x) };
            }
        };
        for j in 0..n {
            // SAFETY: each index < count (checked), j < the item's floats.
            let p = t.map(|i| unsafe {
                (buf.ptr.add(i as usize * buf.stride + 4 * j) as *const f32).read_unaligned()
            });
            put(a.p, j, w * p[0] + tu * p[1] + tv * p[2]);
            let (du, dv) = if flip {
                (p[0] - p[1], p[0] - p[2])
            } else {
                (p[1] - p[0], p[2] - p[0])
            };
            put(a.dpdu, j, du);
            put(a.dpdv, j, dv);
            for out in [a.ddpdudu, a.ddpdvdv, a.ddpdudv] {
                put(out, j, 0.0);
            }
        }
        Ok(())
    }

    /// The state of a user geometry, for the calls that only a user
    /// geometry takes (an invalid operation on any other, as in Embree).
    pub fn user_state(&self, what: &str) -> Res<MutexGuard<'_, GeomState>> {
        if self.kind != RTC_GEOMETRY_TYPE_USER {
            return Err(self.fail(Fail::operation(format!(
                "{what} is not supported for {} (only user geometries have user primitives)",
                kind_name(self.kind)
            ))));
        }
        Ok(self.state())
    }

    pub fn set_enabled(&self, on: bool) {
        let mut s = self.state();
        s.enabled = on;
        s.version += 1;
    }
}
