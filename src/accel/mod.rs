//! The ray shooting algorithms, one module each behind the [`Rsa`] trait
//! (the ideal RSA of [`ideal`] among them), the options of an accelerator
//! string ([`options`]) and a registry by name. A built RSA with its run
//! is `crate::run::Accel`.

pub mod bvh;
pub mod embree;
pub mod grid;
pub mod ideal;
pub mod kdtree;
pub mod naive;
pub mod options;

use crate::error::{Error, Result, Status};
use crate::geometry::{Hit, Ray};
use crate::scene::Scene;
use crate::stats::{Counting, Ctx, Instrument, NoCount, Sigma};

/// A data structure and its traversal. Both queries are generic over the
/// instrument, so the counting and the non-counting traversals are the same
/// code, monomorphised twice.
pub trait Rsa: Send + Sync + 'static {
    /// The closest hit in `(ray.tmin, ray.tmax)`.
    fn closest<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> Option<Hit>;
    /// Whether anything is hit in `(ray.tmin, ray.tmax)`; may stop at the
    /// first hit found.
    fn occluded<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> bool;
    /// Sigma of the built structure.
    fn sigma(&self) -> Sigma;
    /// The name with the options in effect (defaults filled in), for the
    /// report's `accel` field.
    fn describe(&self) -> String;
    /// Further facts of the structure for the JSON report.
    fn details(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    /// Bytes the structure holds beyond the primitives themselves (nodes,
    /// references, packed leaves), when known.
    fn memory_bytes(&self) -> Option<usize> {
        None
    }
    /// The closest hits of up to [`PACKET`] valid rays at once, uncounted,
    /// into `out`, when the RSA has a path for such a packet and takes
    /// these rays; false (nothing written) otherwise, and the caller asks
    /// ray by ray. The answers are those of [`Rsa::closest`].
    /// Whether [`Rsa::closest_packet`] and [`Rsa::occluded_packet`] may
    /// take a packet at all: a batch of an RSA that never does goes ray by
    /// ray without offering its rays.
    fn takes_packets(&self) -> bool {
        false
    }
    fn closest_packet(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> bool {
        let _ = (rays, out);
        false
    }
    /// As [`Rsa::closest_packet`], whether each ray is occluded: the
    /// answers of [`Rsa::occluded`].
    fn occluded_packet(&self, rays: &[Ray], out: &mut [bool]) -> bool {
        let _ = (rays, out);
        false
    }
}

/// The most rays [`Rsa::closest_packet`] takes at once.
pub const PACKET: usize = bvh::PACKET;

/// The object-safe face of [`Rsa`], with both instantiations.
pub trait DynRsa: Send + Sync {
    fn closest_counted(&self, ray: &Ray, ctx: &mut Ctx<'_, Counting>) -> Option<Hit>;
    fn closest_fast(&self, ray: &Ray, ctx: &mut Ctx<'_, NoCount>) -> Option<Hit>;
    fn occluded_counted(&self, ray: &Ray, ctx: &mut Ctx<'_, Counting>) -> bool;
    fn occluded_fast(&self, ray: &Ray, ctx: &mut Ctx<'_, NoCount>) -> bool;
    fn sigma(&self) -> Sigma;
    fn describe(&self) -> String;
    fn details(&self) -> serde_json::Value;
    fn memory_bytes(&self) -> Option<usize>;
    fn takes_packets(&self) -> bool;
    fn closest_packet(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> bool;
    fn occluded_packet(&self, rays: &[Ray], out: &mut [bool]) -> bool;
}

impl<T: Rsa> DynRsa for T {
    fn closest_counted(&self, ray: &Ray, ctx: &mut Ctx<'_, Counting>) -> Option<Hit> {
        self.closest(ray, ctx)
    }
    fn closest_fast(&self, ray: &Ray, ctx: &mut Ctx<'_, NoCount>) -> Option<Hit> {
        self.closest(ray, ctx)
    }
    fn occluded_counted(&self, ray: &Ray, ctx: &mut Ctx<'_, Counting>) -> bool {
        self.occluded(ray, ctx)
    }
    fn occluded_fast(&self, ray: &Ray, ctx: &mut Ctx<'_, NoCount>) -> bool {
        self.occluded(ray, ctx)
    }
    fn sigma(&self) -> Sigma {
        Rsa::sigma(self)
    }
    fn describe(&self) -> String {
        Rsa::describe(self)
    }
    fn details(&self) -> serde_json::Value {
        Rsa::details(self)
    }
    fn memory_bytes(&self) -> Option<usize> {
        Rsa::memory_bytes(self)
    }
    fn takes_packets(&self) -> bool {
        Rsa::takes_packets(self)
    }
    fn closest_packet(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> bool {
        Rsa::closest_packet(self, rays, out)
    }
    fn occluded_packet(&self, rays: &[Ray], out: &mut [bool]) -> bool {
        Rsa::occluded_packet(self, rays, out)
    }
}

/// How to build one RSA from a scene and its options.
pub struct Entry {
    pub name: &'static str,
    /// One line for `--help` listings.
    pub about: &'static str,
    pub build: fn(&Scene, &options::Options) -> Result<Box<dyn DynRsa>>,
}

/// Every RSA `rsa_build` knows, in the order listed to users.
pub fn registry() -> &'static [Entry] {
    static ENTRIES: &[Entry] = &[
        Entry {
            name: "naive",
            about: "reference: one elementary node holding every object",
            build: naive::build,
        },
        Entry {
            name: "grid",
            about: "uniform grid with 3D-DDA traversal (resolution=CELLS_PER_OBJECT, dims=XxYxZ, mailbox=on|off)",
            build: grid::build,
        },
        Entry {
            name: "bvh",
            about: "wide SIMD BVH, binned SAH, packed watertight triangles (width=8|4, leaf_size=, bins=, threads=N, simd=auto|avx512|avx2|sse2|scalar, any_order=far|near, packets=on|off)",
            build: bvh::build,
        },
        Entry {
            name: "kdtree",
            about: "SAH kd-tree with split clipping, O(N log N) build (c_ts=, c_it=, empty_bonus=, max_depth=, leaf_size=, mailbox=on|off, threads=N, any_order=longer|near|far)",
            build: kdtree::build,
        },
        Entry {
            name: "embree",
            about: "reference: Debian's Embree 3 (libembree3.so.3, loaded at run time); Sigma and traversal steps unknown (geometry=native|user, quality=low|medium|high, robust=on|off, threads=N)",
            build: embree::build,
        },
    ];
    ENTRIES
}

/// The RSA used when none is named: the fastest one there is.
pub const DEFAULT: &str = "bvh";

pub fn names() -> Vec<&'static str> {
    registry().iter().map(|e| e.name).collect()
}

/// Look an RSA up by name, with the error of API.md when there is none.
pub fn find(name: &str) -> Result<&'static Entry> {
    registry().iter().find(|e| e.name == name).ok_or_else(|| {
        Error::new(
            Status::ErrUnknownAccel,
            format!(
                "unknown accelerator '{name}' (known: {})",
                names().join(", ")
            ),
        )
    })
}

/// A pool of `threads` threads for `rsa`'s build. Rayon fails to make one
/// only when the system refuses to start a thread (too many threads or
/// processes, no memory for a stack): a resource that ran out, so
/// `ErrNoMemory`, as for any other allocation the build cannot get.
pub(crate) fn build_pool(rsa: &str, threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            Error::new(
                Status::ErrNoMemory,
                format!("{rsa}: cannot start a thread pool of {threads} build threads: {e}"),
            )
        })
}
