//! The C types of API.md, laid out as the header declares them, and their
//! conversions to and from the Rust types. cbindgen reads this file: the
//! names here are the names in `include/rsa.h`.

#![allow(non_camel_case_types)]

use std::os::raw::{c_int, c_void};

use crate::error::Status;
use crate::geometry::{Hit, Ray, Vec3, NO_HIT};

/// The status of a fallible call. `RSA_OK` is 0; on any other value
/// `rsa_last_error()` says what was wrong.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum rsa_status {
    RSA_OK = 0,
    RSA_ERR_NULL,
    RSA_ERR_INVALID_ARGUMENT,
    RSA_ERR_UNKNOWN_ACCEL,
    RSA_ERR_IO,
    RSA_ERR_PARSE,
    RSA_ERR_TRACE_MISMATCH,
    RSA_ERR_STATE,
    RSA_ERR_NO_MEMORY,
    RSA_ERR_UNAVAILABLE,
    RSA_ERR_INTERNAL,
}

impl From<Status> for rsa_status {
    fn from(s: Status) -> Self {
        match s {
            Status::Ok => rsa_status::RSA_OK,
            Status::ErrNull => rsa_status::RSA_ERR_NULL,
            Status::ErrInvalidArgument => rsa_status::RSA_ERR_INVALID_ARGUMENT,
            Status::ErrUnknownAccel => rsa_status::RSA_ERR_UNKNOWN_ACCEL,
            Status::ErrIo => rsa_status::RSA_ERR_IO,
            Status::ErrParse => rsa_status::RSA_ERR_PARSE,
            Status::ErrTraceMismatch => rsa_status::RSA_ERR_TRACE_MISMATCH,
            Status::ErrState => rsa_status::RSA_ERR_STATE,
            Status::ErrNoMemory => rsa_status::RSA_ERR_NO_MEMORY,
            Status::ErrUnavailable => rsa_status::RSA_ERR_UNAVAILABLE,
            Status::ErrInternal => rsa_status::RSA_ERR_INTERNAL,
        }
    }
}

// The Rust `Status` and the C `rsa_status` are the same numbering.
const _: () = assert!(rsa_status::RSA_ERR_INTERNAL as i32 == Status::ErrInternal as i32);

/// A ray segment: the points `org + t * dir` for `tmin < t < tmax`. `dir`
/// need not be normalised.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct rsa_ray {
    pub org: [f32; 3],
    pub tmin: f32,
    pub dir: [f32; 3],
    pub tmax: f32,
}

/// The answer of a closest-hit query; `id` is `RSA_NO_HIT` on a miss.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct rsa_hit {
    pub t: f32,
    pub id: u32,
    pub u: f32,
    pub v: f32,
    pub normal: [f32; 3],
}

/// The id of "no object": `hit->id` of a miss.
pub const RSA_NO_HIT: u32 = 0xFFFF_FFFFu32;
const _: () = assert!(RSA_NO_HIT == NO_HIT);

/// `rsa_output.mode`: answering with the RSA.
pub const RSA_MODE_NORMAL: u32 = 0;
/// `rsa_output.mode`: answering with the RSA and recording the answers.
pub const RSA_MODE_RECORD: u32 = 1;
/// `rsa_output.mode`: the ideal RSA, answering from the trace.
pub const RSA_MODE_REPLAY: u32 = 2;
/// `rsa_output.mode`: answering with the RSA and comparing with the trace.
pub const RSA_MODE_VERIFY: u32 = 3;

/// `rsa_probe_step` node kind: a node pointing only to other nodes.
pub const RSA_NODE_GENERIC: c_int = 0;
/// `rsa_probe_step` node kind: a node holding object references.
pub const RSA_NODE_ELEMENTARY: c_int = 1;
/// `rsa_probe_step` node kind: an elementary node holding none.
pub const RSA_NODE_EMPTY: c_int = 2;

// The fields after `accel` are the list in src/report/schema.rs, in its
// order and with its types: the assertions of src/ffi/report.rs fail to
// build when the two part, and a test reads them back from include/rsa.h.
/// The minimum testing output of one run. Set `size` to
/// `sizeof(rsa_output)` before calling `rsa_report`; no more than `size`
/// bytes are written, so an older, smaller struct stays valid.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct rsa_output {
    /// Set by the caller to sizeof(rsa_output).
    pub size: u32,
    /// Name and options of the RSA, NUL-terminated (truncated to 63 bytes).
    pub accel: [std::os::raw::c_char; 64],
    pub n_obj: u64,
    /// Sigma: generic nodes.
    pub n_g: u64,
    /// Sigma: elementary nodes.
    pub n_e: u64,
    /// Sigma: empty elementary nodes.
    pub n_ee: u64,
    /// Sigma: object references in elementary nodes.
    pub n_er: u64,
    /// Delta (per query).
    pub r_itm: f64,
    pub n_ts: f64,
    pub n_ets: f64,
    pub n_eets: f64,
    /// Theta: NaN from a single run.
    pub theta_a: f64,
    pub theta_it: f64,
    pub theta_ts: f64,
    /// Seconds.
    pub t_b: f64,
    pub t_r: f64,
    pub n_rays: u64,
    pub n_hits: u64,
    pub n_it_succ: u64,
    pub n_it_fail: u64,
    /// Invalid queries.
    pub n_invalid: u64,
    pub r_si: f64,
    /// One of RSA_MODE_NORMAL .. RSA_MODE_VERIFY.
    pub mode: u32,
    pub k: u32,
    /// Zero-area triangles and polygons of the scene: accepted, keeping
    /// their ids, and never hit. Appended after `k`: a caller whose struct
    /// ends at `k` (a `size` of 240) gets everything else as before.
    pub n_degenerate: u64,
}

/// A scene under construction: primitives with their ids.
pub struct rsa_scene {
    _opaque: [u8; 0],
}

/// A built accelerator (an RSA over a scene), with its counters.
pub struct rsa_accel {
    _opaque: [u8; 0],
}

/// An application's own RSA, measured through probe calls.
pub struct rsa_probe {
    _opaque: [u8; 0],
}

/// Fill `lower`/`upper` (3 floats each) with the bounds of object `index`.
pub type rsa_bounds_fn =
    Option<unsafe extern "C" fn(user: *mut c_void, index: u32, lower: *mut f32, upper: *mut f32)>;

/// Test object `index` against `ray`; on a hit inside (tmin, tmax) fill
/// `*hit` (t, u, v, normal; the library sets the id) and return 1, else 0.
pub type rsa_intersect_fn = Option<
    unsafe extern "C" fn(
        user: *mut c_void,
        index: u32,
        ray: *const rsa_ray,
        hit: *mut rsa_hit,
    ) -> c_int,
>;

impl From<rsa_ray> for Ray {
    fn from(r: rsa_ray) -> Ray {
        Ray::new(Vec3::from(r.org), Vec3::from(r.dir), r.tmin, r.tmax)
    }
}

impl From<&Ray> for rsa_ray {
    fn from(r: &Ray) -> rsa_ray {
        rsa_ray {
            org: r.org.to_array(),
            tmin: r.tmin,
            dir: r.dir.to_array(),
            tmax: r.tmax,
        }
    }
}

impl From<Hit> for rsa_hit {
    fn from(h: Hit) -> rsa_hit {
        rsa_hit {
            t: h.t,
            id: h.id,
            u: h.u,
            v: h.v,
            normal: h.normal.to_array(),
        }
    }
}

impl rsa_hit {
    /// The record of a miss.
    pub fn miss() -> rsa_hit {
        Hit::none().into()
    }
}
