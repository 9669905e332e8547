//! The wide SIMD bounding volume hierarchy: a binned SAH binary BVH
//! collapsed into nodes of 8 (or 4) children whose boxes are tested all at
//! once, with triangles packed four to a block and tested at once by the
//! vectorised watertight test, ordered traversal and kernels chosen at run
//! time from the CPU (AVX-512, AVX2, SSE2, scalar). It is the library's
//! answer to Embree's BVH8 with triangle4 leaves.
//!
//! Mapping onto the computation model: every wide node is one generic node
//! (N_G = wide nodes, however many children it has), every leaf one
//! elementary node (N_E = leaves). A BVH has no empty leaves (N_EE = 0;
//! only the empty scene has its one empty elementary node, as `naive`).
//! N_ER = the objects referenced by each leaf, summed over the leaves: N_OBJ
//! when every object is in one leaf, more when a polygon's triangles
//! (`polygons`: simple polygons of more than three vertices go in as the
//! triangles of their triangulation, as in Embree) lie in several. A query
//! makes one traversal step per wide node it visits and one per leaf;
//! each lane of a triangle block tested is one intersection test (through
//! `Ctx::test_packed`, succeeded or failed, repeated K times with its
//! block), a polygon's triangle included, each other object (sphere,
//! cone, self-intersecting polygon, user object) one `Ctx::test`.
//!
//! Options (`bvh:key=value,...`), with their defaults and why:
//!
//! - `width=8` (or 4): children per node. 8 fills one AVX register per
//!   plane and halves the depth; 4 is the SSE width, for comparison.
//! - `leaf_size=8` (1..=32): the most objects a leaf may hold; the SAH
//!   decides below it (a block of four triangles costs as much as a node,
//!   another object twice that, see `sah`). 8 allows two blocks; 4 (one
//!   block, like most of Embree's leaves) was 5% faster on a 5k-triangle
//!   mesh and 5-10% slower on 200k and 1M triangles.
//! - `bins=16` (2..=32): SAH bins per axis (fewer for nodes of few
//!   objects). 32 gave the same speed on the 200k mesh and a slower build.
//! - `threads=N` (default: all cores; at most 256,
//!   [`MAX_THREADS`](super::spec::MAX_THREADS)): threads of the build;
//!   `threads=1` builds on the calling thread alone. Queries are never
//!   threaded here: the application shoots from its own threads.
//! - `simd=auto` (or avx512, avx2, sse2, scalar): the kernel; `auto` is the
//!   best this CPU has. All give the same answers, bit for bit, and the
//!   same counts (the tests check it).
//! - `any_order=far` (or near): the order of an any-hit query, farthest
//!   child first or near to far (see `traverse`); the answers are the
//!   same, the steps and tests differ.
//! - `packets=on` (or off): uncounted batches (`rsa_shoot_n`,
//!   `rsa_occluded_n` with `count=off`) answer coherent rays 16 at a time
//!   (`packet`), with the same answers. On by default: camera and shadow
//!   rays are faster in packets on most meshes measured; `off` is for
//!   those where a packet's shared order costs more than it saves, such
//!   as shadow rays on hair (docs/measurements.md, "Packets of coherent rays
//!   through `rsa_shoot_n`").
//!
//! Answers: triangles are tested with the library's own watertight test,
//! vectorised operation for operation, so `t`, `u`, `v` are those of
//! `Triangle::intersect` exactly and a ray through a shared edge hits one
//! of the two triangles, never neither. The box test is conservative (the
//! far distance is widened by 2^-20 relative), so no hit is lost to
//! rounding at a box boundary. A scene whose triangles all have Embree's
//! test (`TriangleTest::Embree`, the Embree 3 shim's) gets them in the
//! same blocks, tested four at a time with that test's arithmetic (its
//! AVX-512 and AVX2 forms, when Embree's kernel for this CPU is one of
//! them and so is this BVH's; lane by lane otherwise); in a scene that
//! mixes both tests, Embree's go one at a time as other objects.
//!
//! Speed, measured with `cargo test --release --test bvh -- --ignored
//! --exact --nocapture speed` (best of 5 rounds by thread CPU time; the
//! 2-core AVX-512 Xeon VM, shared with other builds at the time) beside
//! Embree 3.13.5's own `rtcIntersect1`/`rtcOccluded1` called from a C loop
//! on the same mesh and ray distribution (origins in the box, uniform
//! directions; one thread, default scene flags), in Mrays/s:
//!
//! | bumpy sphere | bvh closest | Embree closest | bvh occluded | Embree occluded |
//! | --- | --- | --- | --- | --- |
//! | 4,900 triangles | 5.65 | 7.97 | 6.58 | 9.41 |
//! | 200k triangles  | 3.13 | 3.32 | 3.64 | 3.83 |
//! | 1M triangles    | 1.58 | 2.21 | 1.66 | 2.39 |
//!
//! (An idle machine gives Embree about 7.7 Mrays/s at 200k, CLIENTS.md; a
//! loaded one slows both.) Counting on costs 0-2% on the SPD scenes
//! (`rayshoot bench`, both sides timed chunk by chunk; 8 % more
//! instructions by `callgrind`, but they are independent adds). The
//! build takes 1.1 to 1.55 times Embree's on one thread, 1.3 to 2.1 on
//! two: Embree gains more from its second thread (docs/measurements.md,
//! "The bvh's build, without gaps").
//!
//! A triangle goes into one leaf, whole: pre-splitting the triangles with
//! the largest boxes (Karras and Aila, 10 % or 30 % more references) gains
//! nothing beyond the noise on teapot12, a stadium, a soup and hair, for
//! a slower build (docs/measurements.md, "Polygons as triangles in the
//! bvh, and pre-splits").
//!
//! The layout (`node`), the builder (`build`, with its costs in `sah`), the
//! collapse to wide nodes (`collapse`), the kernels (`kernel`), the
//! traversal (`traverse`) and that of packets of coherent rays (`packet`,
//! for the uncounted batches of `rsa_shoot_n`) are apart, in the manner
//! of madmann91/bvh.

mod build;
mod collapse;
mod kernel;
mod node;
mod packet;
mod polygons;
mod sah;
mod traverse;

use std::time::Instant;

use crate::error::{try_vec, Error, Result};
use crate::geometry::{Aabb, Hit, Primitive, Ray};
use crate::scene::Scene;
use crate::stats::{Ctx, Instrument, NodeKind, Sigma};

use self::build::{Params, PrimRef};
use self::kernel::Detected;
pub use self::kernel::Simd;
use self::node::{Block, WideNode, OTHER, PIECE};
use self::polygons::Pieces;
use self::sah::SahCost;
use self::traverse::Tree;

use super::options::{Options, MAX_THREADS};
use super::{DynRsa, Rsa};

/// The most rays a packet holds (the `packet` module).
pub const PACKET: usize = packet::P;

/// Stack entries of the usual traversal, and of the one for deep trees.
const STACK: usize = 128;
const DEEP_STACK: usize = 1024;

/// The build options, defaults filled in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    pub width: usize,
    pub leaf_size: usize,
    pub bins: usize,
    pub threads: usize,
    pub simd: Simd,
    /// Any-hit queries descend into the child entered farthest along the
    /// ray first (`any_order=far`), or near to far as closest-hit ones do
    /// (`near`).
    pub any_far: bool,
    /// Uncounted batches take packets of coherent rays (`packets=on`).
    pub packets: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            width: 8,
            leaf_size: 8,
            bins: 16,
            threads: std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .min(MAX_THREADS as usize),
            simd: Simd::best(),
            any_far: true,
            packets: true,
        }
    }
}

pub fn build(scene: &Scene, opts: &Options) -> Result<Box<dyn DynRsa>> {
    opts.expect_only(
        "bvh",
        &[
            "width",
            "leaf_size",
            "bins",
            "threads",
            "simd",
            "any_order",
            "packets",
        ],
    )?;
    let d = Config::default();
    let width = int(opts, "width", d.width, 4, 8)?;
    if width != 4 && width != 8 {
        return Err(Error::invalid(format!(
            "option width={width}: expected 4 or 8"
        )));
    }
    let simd = match opts.get("simd") {
        None | Some("auto") => d.simd,
        Some(v) => {
            let k = Simd::parse(v).ok_or_else(|| {
                Error::invalid(format!(
                    "option simd={v}: expected auto, avx512, avx2, sse2 or scalar"
                ))
            })?;
            if !k.available() {
                return Err(Error::new(
                    crate::error::Status::ErrUnavailable,
                    format!("option simd={v}: this CPU has no {v}"),
                ));
            }
            k
        }
    };
    let cfg = Config {
        width,
        leaf_size: int(opts, "leaf_size", d.leaf_size, 1, 32)?,
        bins: int(opts, "bins", d.bins, 2, build::MAX_BINS)?,
        threads: int(opts, "threads", d.threads, 1, MAX_THREADS as usize)?,
        simd,
        any_far: match opts.get("any_order") {
            None | Some("far") => true,
            Some("near") => false,
            Some(v) => {
                return Err(Error::invalid(format!(
                    "option any_order={v}: expected far or near"
                )))
            }
        },
        packets: match opts.get("packets") {
            None | Some("on") => true,
            Some("off") => false,
            Some(v) => {
                return Err(Error::invalid(format!(
                    "option packets={v}: expected on or off"
                )))
            }
        },
    };
    Ok(Box::new(Bvh::new(scene, cfg)?))
}

fn int(opts: &Options, key: &str, default: usize, lo: usize, hi: usize) -> Result<usize> {
    match opts.get(key) {
        None => Ok(default),
        Some(v) => match v.parse::<usize>() {
            Ok(x) if (lo..=hi).contains(&x) => Ok(x),
            _ => Err(Error::invalid(format!(
                "option {key}={v}: expected an integer from {lo} to {hi}"
            ))),
        },
    }
}

enum Trees {
    W4(Tree<4>),
    W8(Tree<8>),
}

/// What the report says of the built hierarchy.
#[derive(Debug, Clone, Copy, Default)]
struct Facts {
    nodes: u64,
    leaves: u64,
    refs: u64,
    blocks: u64,
    tri_blocks: u64,
    tri_lanes: u64,
    depth: u32,
    stack: u32,
    sah: f64,
    bytes: u64,
    /// Triangles of the polygons that went in as those.
    pieces: u64,
    ms_refs: f64,
    ms_binary: f64,
    ms_collapse: f64,
}

pub struct Bvh {
    /// `None` for the empty scene.
    tree: Option<Trees>,
    kernel: Detected,
    deep: bool,
    cfg: Config,
    n_obj: usize,
    facts: Facts,
    /// Whether packets of rays can answer (`packet::takes_packets`, and a
    /// stack of the usual size).
    packets: bool,
}

impl Bvh {
    pub fn new(scene: &Scene, cfg: Config) -> Result<Bvh> {
        let kernel = Detected::new(cfg.simd).ok_or_else(|| {
            Error::new(
                crate::error::Status::ErrUnavailable,
                format!("bvh: this CPU has no {}", cfg.simd.name()),
            )
        })?;
        let prims = scene.primitives();
        if prims.len() >= PIECE as usize {
            return Err(Error::invalid(format!(
                "bvh: {} objects; at most {} are supported",
                prims.len(),
                PIECE - 1
            )));
        }
        let mut bvh = Bvh {
            tree: None,
            kernel,
            deep: false,
            cfg,
            n_obj: prims.len(),
            facts: Facts::default(),
            packets: false,
        };
        // Zero-area primitives are placed nowhere (never hit); a scene of
        // only those is the empty tree.
        if prims.iter().all(Primitive::never_hit) {
            return Ok(bvh);
        }
        let work = || -> Result<(Trees, Facts)> {
            match cfg.width {
                4 => Self::build_tree::<4>(prims, &cfg).map(|(t, f)| (Trees::W4(t), f)),
                _ => Self::build_tree::<8>(prims, &cfg).map(|(t, f)| (Trees::W8(t), f)),
            }
        };
        let (tree, facts) = if cfg.threads > 1 {
            super::build_pool("bvh", cfg.threads)?.install(work)?
        } else {
            work()?
        };
        bvh.deep = facts.stack as usize > STACK;
        bvh.packets = !bvh.deep && matches!(&tree, Trees::W8(t) if packet::takes_packets(t));
        bvh.tree = Some(tree);
        bvh.facts = facts;
        Ok(bvh)
    }

    fn build_tree<const W: usize>(prims: &[Primitive], cfg: &Config) -> Result<(Tree<W>, Facts)> {
        let parallel = cfg.threads > 1;
        let t0 = Instant::now();
        // Triangle blocks hold the triangles of one test: Embree's when the
        // scene has only those (the Embree 3 shim's scenes), else the
        // library's, with Embree's going one at a time as other objects.
        let moeller = prims.iter().any(|p| matches!(p, Primitive::Moeller(_)))
            && !prims.iter().any(|p| matches!(p, Primitive::Triangle(_)));
        let prim_ref = |(i, p): (usize, &Primitive)| {
            let b = p.bounds();
            let packed = match p {
                Primitive::Triangle(_) => !moeller,
                Primitive::Moeller(_) => moeller,
                _ => false,
            };
            let other = if packed { 0 } else { OTHER };
            PrimRef {
                lo: b.lo.into(),
                hi: b.hi.into(),
                id: i as u32 | other,
            }
        };
        let pieces = Pieces::of(prims, !moeller)?;
        // Zero-area primitives are never hit: in no leaf; polygons cut into
        // pieces go in as those.
        let placed = |(i, p): &(usize, &Primitive)| {
            let in_pieces = matches!(p, Primitive::Polygon(_)) && pieces.has(*i as u32);
            !p.never_hit() && !in_pieces
        };
        let n = prims.iter().filter(|p| !p.never_hit()).count() + pieces.len();
        let mut refs: Vec<PrimRef> = try_vec(n, "the bvh's primitive references")?;
        // On one thread: a filtered parallel extend gathers its parts in
        // a list and copies them, and takes twice one thread's time on two
        // (docs/measurements.md, "The bvh's build, without gaps").
        refs.extend(prims.iter().enumerate().filter(placed).map(prim_ref));
        refs.extend(pieces.refs().map(|(id, t)| {
            let mut b = Aabb::EMPTY;
            t.iter().for_each(|&v| b.grow(v));
            PrimRef {
                lo: b.lo.into(),
                hi: b.hi.into(),
                id,
            }
        }));
        let t1 = Instant::now();
        let cost = SahCost::default();
        let params = Params {
            leaf_size: cfg.leaf_size,
            bins: cfg.bins,
            parallel,
            cost,
        };
        let bnodes = build::build(&mut refs, &params)?;
        let t2 = Instant::now();
        let wide = collapse::collapse::<W>(&bnodes, &refs, prims, &pieces, cost, parallel)?;
        let t3 = Instant::now();
        let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
        let facts = Facts {
            nodes: wide.nodes.len() as u64,
            leaves: wide.leaves,
            refs: wide.refs,
            blocks: wide.blocks.len() as u64,
            tri_blocks: wide.tri_blocks,
            tri_lanes: wide.tri_lanes,
            depth: wide.depth,
            stack: wide.stack,
            sah: wide.sah,
            bytes: (wide.nodes.len() * std::mem::size_of::<WideNode<W>>()
                + wide.blocks.len() * std::mem::size_of::<Block>()) as u64,
            pieces: pieces.len() as u64,
            ms_refs: ms(t0, t1),
            ms_binary: ms(t1, t2),
            ms_collapse: ms(t2, t3),
        };
        let tree = Tree {
            nodes: wide.nodes,
            blocks: wide.blocks,
            root: wide.root,
            moeller,
            any_far: cfg.any_far,
            pieces: pieces.for_queries(),
        };
        Ok((tree, facts))
    }

    /// The kernel in use.
    pub fn simd(&self) -> Simd {
        self.kernel.simd()
    }
}

impl Rsa for Bvh {
    /// A wide tree of triangles only, with the library's test, a kernel of
    /// AVX2 or AVX-512, and `packets=on`.
    fn takes_packets(&self) -> bool {
        self.cfg.packets && self.packets && matches!(self.kernel.simd(), Simd::Avx512 | Simd::Avx2)
    }

    fn closest_packet(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> bool {
        match &self.tree {
            Some(Trees::W8(tree))
                if Rsa::takes_packets(self) && !rays.is_empty() && rays.len() <= PACKET =>
            {
                self.kernel.packet::<false>(tree, rays, out)
            }
            _ => false,
        }
    }

    fn occluded_packet(&self, rays: &[Ray], out: &mut [bool]) -> bool {
        match &self.tree {
            Some(Trees::W8(tree))
                if Rsa::takes_packets(self) && !rays.is_empty() && rays.len() <= PACKET =>
            {
                let mut found = [None; PACKET];
                let found = &mut found[..rays.len()];
                if !self.kernel.packet::<true>(tree, rays, found) {
                    return false;
                }
                for (o, f) in out.iter_mut().zip(found.iter()) {
                    *o = f.is_some();
                }
                true
            }
            _ => false,
        }
    }

    fn closest<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> Option<Hit> {
        let k = self.kernel;
        match (&self.tree, self.deep) {
            (None, _) => {
                ctx.step(NodeKind::Empty);
                None
            }
            (Some(Trees::W8(tree)), false) => k.query::<I, 8, STACK, false>(tree, ray, ctx),
            (Some(Trees::W8(tree)), true) => k.query::<I, 8, DEEP_STACK, false>(tree, ray, ctx),
            (Some(Trees::W4(tree)), false) => k.query::<I, 4, STACK, false>(tree, ray, ctx),
            (Some(Trees::W4(tree)), true) => k.query::<I, 4, DEEP_STACK, false>(tree, ray, ctx),
        }
    }

    fn occluded<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> bool {
        let k = self.kernel;
        match (&self.tree, self.deep) {
            (None, _) => {
                ctx.step(NodeKind::Empty);
                false
            }
            (Some(Trees::W8(tree)), false) => {
                k.query::<I, 8, STACK, true>(tree, ray, ctx).is_some()
            }
            (Some(Trees::W8(tree)), true) => {
                k.query::<I, 8, DEEP_STACK, true>(tree, ray, ctx).is_some()
            }
            (Some(Trees::W4(tree)), false) => {
                k.query::<I, 4, STACK, true>(tree, ray, ctx).is_some()
            }
            (Some(Trees::W4(tree)), true) => {
                k.query::<I, 4, DEEP_STACK, true>(tree, ray, ctx).is_some()
            }
        }
    }

    fn sigma(&self) -> Sigma {
        if self.tree.is_none() {
            return Sigma {
                n_g: 0,
                n_e: 1,
                n_ee: 1,
                n_er: 0,
            };
        }
        Sigma {
            n_g: self.facts.nodes,
            n_e: self.facts.leaves,
            n_ee: 0,
            n_er: self.facts.refs,
        }
    }

    fn describe(&self) -> String {
        let c = &self.cfg;
        format!(
            "bvh:width={},leaf_size={},bins={},threads={},simd={},any_order={},packets={}",
            c.width,
            c.leaf_size,
            c.bins,
            c.threads,
            c.simd.name(),
            if c.any_far { "far" } else { "near" },
            if c.packets { "on" } else { "off" }
        )
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(self.facts.bytes as usize)
    }

    fn details(&self) -> serde_json::Value {
        let f = &self.facts;
        let n = self.n_obj.max(1) as f64;
        serde_json::json!({
            "width": self.cfg.width,
            "simd": self.kernel.simd().name(),
            "packets": Rsa::takes_packets(self),
            "sah_cost": f.sah,
            "sah_constants": {
                "node": SahCost::default().node,
                "triangle_block": SahCost::default().pack,
                "other_object": SahCost::default().prim,
            },
            "wide_nodes": f.nodes,
            "leaves": f.leaves,
            "depth": f.depth,
            "max_stack": f.stack,
            "blocks": f.blocks,
            "triangle_blocks": f.tri_blocks,
            "triangle_lane_fill": if f.tri_blocks > 0 {
                f.tri_lanes as f64 / (4 * f.tri_blocks) as f64
            } else {
                0.0
            },
            "polygon_triangles": f.pieces,
            "bytes": f.bytes,
            "bytes_per_primitive": f.bytes as f64 / n,
            "build_ms": {
                "refs": f.ms_refs,
                "binary_sah": f.ms_binary,
                "collapse": f.ms_collapse,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Triangles scattered in the unit box, with a few large ones, so that
    /// the root has several inner children and the binary build runs in
    /// parallel tasks.
    fn scattered(n: usize) -> Scene {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut xyz = Vec::with_capacity(3 * n);
        for i in 0..n {
            let size = if i % 97 == 0 { 0.3 } else { 0.01 };
            let a = [next(), next(), next()];
            for _ in 0..2 {
                xyz.push(a);
            }
            xyz[3 * i + 1][0] += size * next();
            xyz[3 * i + 1][1] += size * next();
            xyz.push([a[0], a[1] + size * next(), a[2] + size * next()]);
        }
        let idx: Vec<[u32; 3]> = (0..n as u32)
            .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
            .collect();
        let mut s = Scene::new();
        s.add_triangles(&xyz, &idx).unwrap();
        s
    }

    fn layout<const W: usize>(t: &Tree<W>) -> (Vec<u32>, Vec<u32>) {
        let mut nodes = vec![t.root.0];
        for n in &t.nodes {
            nodes.extend(n.planes.iter().flatten().map(|f| f.to_bits()));
            nodes.extend(n.child.iter().map(|r| r.0));
        }
        let mut blocks = Vec::new();
        for b in &t.blocks {
            blocks.extend(b.id);
            blocks.extend(b.v.iter().flatten().flatten().map(|f| f.to_bits()));
        }
        (nodes, blocks)
    }

    #[test]
    fn two_threads_build_the_tree_of_one_node_for_node() {
        let scene = scattered(40_000);
        let built = |threads| {
            let cfg = Config {
                threads,
                ..Config::default()
            };
            match Bvh::new(&scene, cfg).unwrap().tree {
                Some(Trees::W8(t)) => layout(&t),
                _ => panic!("an 8-wide tree"),
            }
        };
        let (one, two) = (built(1), built(2));
        assert!(one.0.len() > 1000 && one.1.len() > 1000);
        assert!(one == two, "the trees of one and two threads differ");
    }
}
