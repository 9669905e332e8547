//! A kd-tree built with the surface area heuristic (SAH), the RSA of the
//! paper's Table 1.
//!
//! Mapping onto the computation model: interior nodes are generic nodes
//! (N_G), leaves are elementary nodes (N_E), leaves without objects are
//! empty elementary nodes (N_EE), and N_ER counts the references of all
//! leaves: an object that straddles a split plane is referenced from both
//! sides. A query visits the root (one traversal step, even when the ray
//! misses the scene box), then every node it descends into or pops from the
//! stack: each interior node is a `Generic` step, each leaf an `Elementary`
//! or `Empty` one, and each object of a leaf is one counted test. A binary
//! tree has N_E = N_G + 1.
//!
//! Modules, one job each: [`node`] the 8-byte node layout, [`cost`] the SAH
//! constants, [`mod@build`] the O(N log N) builder of Wald & Havran (2006),
//! [`clip`] the split clipping of triangles and polygons ("perfect
//! splits"), `traverse` the front-to-back stack traversal.
//!
//! # Options (`kdtree:key=value,...`)
//!
//! - `c_ts` (default 1) and `c_it` (default 1.5): the cost of a traversal
//!   step and of an intersection test in the SAH. Only their ratio matters;
//!   1 : 1.5 is close to Wald & Havran's 15 : 20 and to what a profile shows
//!   here (a step costs about 9 ns, a triangle test 20 to 30, a sphere or
//!   cone test, in double precision, more; but a test that is not made also
//!   saves the steps to reach its leaf). A higher `c_it` gives deeper trees
//!   with fewer tests. The choice is not critical: on the SPD testing
//!   procedure any `c_it` from 0.75 to 3 is within 3% of the default.
//! - `empty_bonus` (default 0.08, in [0, 1)): the fraction of the cost
//!   taken off a split that cuts off empty space (one child without
//!   objects and with volume), which makes the tree wrap objects in empty
//!   leaves that rays cross in one step. Wald & Havran's `lambda = 0.8` is
//!   0.2, which wraps more than pays here (rings7 and tree11 then take
//!   more steps a ray than the paper's Table 1); 0.08 is the largest
//!   bonus tried that keeps every SPD scene at or below Table 1's steps,
//!   for the same time in the geometric mean (docs/measurements.md, "The
//!   kd-tree's empty-space bonus").
//! - `max_depth` (default `round(8 + 1.3 log2 N)`, at most [`MAX_DEPTH`]):
//!   pbrt's rule, a little deeper than Havran's `1.2 log2 N + 2`, since the
//!   cost model, not the depth, should end most branches.
//! - `leaf_size` (default 1): a node holding at most this many objects
//!   becomes a leaf without looking for a split; above it, only the cost
//!   model decides. 1 keeps the tree from cutting the empty space around
//!   single objects, which adds empty leaves and rarely pays; 0 leaves
//!   every decision to the cost model (within 2% of 1 on the SPD scenes).
//! - `mailbox` (default on): remember the objects tested during the query
//!   (a 32-slot direct-mapped cache) and skip a second test of an object
//!   referenced from several leaves; it lowers r_ITM. Split clipping leaves
//!   few such repeats for triangles and polygons (no gain on teapot12), but
//!   spheres and cones, whose boxes are clipped, straddle more leaves: 2%
//!   faster on the SPD testing procedure, 4.5% on random rays, 8% on
//!   jacks4.
//! - `any_order` (default `longer`; or `near`, `far`): where an any-hit
//!   ray crosses both children of a split, the child taken first: the one
//!   holding the longer part of the ray's interval, the one the ray
//!   enters first (as a closest-hit query must), or the other. The
//!   answers are the same; the steps and tests differ (see `traverse`).
//! - `threads` (default 1; 0 = every core; at most 256,
//!   [`MAX_THREADS`](super::spec::MAX_THREADS)): build threads. One by default,
//!   so that T_B is a one-processor time, as in the paper's Table 1 and as
//!   for the bench's Embree reference (`threads=1`); the tree is the same
//!   whatever the count.
//!
//! The build also stops when a split would exceed its node's share of the
//! reference budget, [`build::REF_FACTOR`] times N (see [`mod@build`]), which
//! bounds the memory of split clipping on pathological scenes.
//!
//! `details()` gives the SAH cost of the built tree (the cost per ray that
//! crosses the scene box expected by the model), the depth reached and the
//! leaf statistics (how many leaves the depth limit and the budget made).
//!
//! # Measured
//!
//! On the queries of the SPD testing procedure (128 x 128, the ten Table 1
//! scenes), CPU time per query against Debian's Embree 3.13 with its own
//! triangles: 1.5 times Embree's on the geometric mean, 2.0 at worst
//! (teapot12), `cargo test --release --test kdtree
//! table1_testing_procedure_times -- --ignored --nocapture`, on a 2.6 GHz
//! Xeon (2 vCPUs, shared). The builds take 1 to 60 ms for the SPD scenes
//! and about 5 s of one core for the bench's million-triangle teapot
//! (`teapot_mesh_times`); on one core, 5 to 6 times Embree's build for a
//! height field or a soup of small triangles and 14 times for a closed
//! bumpy sphere, whose tree is the largest (docs/measurements.md, "The
//! kd-tree's build"; `cargo test --release --test kd_build -- --ignored`).

pub mod build;
pub mod clip;
pub mod cost;
pub mod node;
mod traverse;

use crate::error::{Error, Result};
use crate::geometry::{Aabb, Hit, Ray};
use crate::scene::Scene;
use crate::stats::{Ctx, Instrument, Sigma};

use super::options::{Options, MAX_THREADS};
use super::{DynRsa, Rsa};

use cost::Cost;
use node::Node;

/// The deepest tree allowed (the traversal's stack holds one entry a level).
pub const MAX_DEPTH: u32 = 60;

const KNOWN: [&str; 8] = [
    "c_ts",
    "c_it",
    "empty_bonus",
    "max_depth",
    "leaf_size",
    "mailbox",
    "threads",
    "any_order",
];

/// The order of an any-hit query where the ray crosses both children of a
/// split (the `any_order` option).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnyOrder {
    /// The child the ray enters first.
    Near,
    /// The child the ray enters last.
    Far,
    /// The child that holds the longer part of the ray's interval.
    Longer,
}

impl AnyOrder {
    /// The orders as the traversal's constant parameter.
    pub(crate) const NEAR: u8 = 0;
    pub(crate) const FAR: u8 = 1;
    pub(crate) const LONGER: u8 = 2;

    fn parse(v: &str) -> Result<AnyOrder> {
        match v {
            "near" => Ok(AnyOrder::Near),
            "far" => Ok(AnyOrder::Far),
            "longer" => Ok(AnyOrder::Longer),
            _ => Err(Error::invalid(format!(
                "option any_order={v}: expected longer, near or far"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            AnyOrder::Near => "near",
            AnyOrder::Far => "far",
            AnyOrder::Longer => "longer",
        }
    }
}

/// The settings a tree was built with, defaults filled in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub cost: Cost,
    pub max_depth: u32,
    pub leaf_size: u32,
    pub mailbox: bool,
    pub any_order: AnyOrder,
    /// Build threads (0: every core); the tree does not depend on it.
    pub threads: u32,
}

impl Settings {
    /// The defaults for a scene of `n` objects.
    pub fn defaults(n: usize) -> Settings {
        Settings {
            cost: Cost::DEFAULT,
            max_depth: default_depth(n),
            leaf_size: 1,
            mailbox: true,
            any_order: AnyOrder::Longer,
            threads: 1,
        }
    }

    /// The defaults with `opts` applied; unknown options are an error that
    /// lists the known ones.
    pub fn from_options(n: usize, opts: &Options) -> Result<Settings> {
        opts.expect_only("kdtree", &KNOWN)?;
        let d = Settings::defaults(n);
        Ok(Settings {
            cost: Cost {
                c_ts: opts.positive("c_ts", d.cost.c_ts)?,
                c_it: opts.positive("c_it", d.cost.c_it)?,
                empty_bonus: fraction(opts, "empty_bonus", d.cost.empty_bonus)?,
            },
            max_depth: integer(opts, "max_depth", d.max_depth, MAX_DEPTH)?,
            leaf_size: integer(opts, "leaf_size", d.leaf_size, u32::MAX >> 2)?,
            mailbox: opts.flag("mailbox", d.mailbox)?,
            any_order: opts
                .get("any_order")
                .map_or(Ok(d.any_order), AnyOrder::parse)?,
            threads: integer(opts, "threads", d.threads, MAX_THREADS)?,
        })
    }
}

/// `round(8 + 1.3 log2 n)`, at most [`MAX_DEPTH`].
pub fn default_depth(n: usize) -> u32 {
    let d = 8.0 + 1.3 * (n.max(1) as f64).log2();
    (d.round() as u32).min(MAX_DEPTH)
}

fn fraction(opts: &Options, key: &str, default: f64) -> Result<f64> {
    match opts.get(key) {
        None => Ok(default),
        Some(v) => match v.parse::<f64>() {
            Ok(x) if (0.0..1.0).contains(&x) => Ok(x),
            _ => Err(Error::invalid(format!(
                "option {key}={v}: expected a number in [0, 1)"
            ))),
        },
    }
}

fn integer(opts: &Options, key: &str, default: u32, max: u32) -> Result<u32> {
    match opts.get(key) {
        None => Ok(default),
        Some(v) => match v.parse::<u32>() {
            Ok(x) if x <= max => Ok(x),
            _ => Err(Error::invalid(format!(
                "option {key}={v}: expected an integer from 0 to {max}"
            ))),
        },
    }
}

/// A built kd-tree.
pub struct KdTree {
    nodes: Vec<Node>,
    refs: Vec<u32>,
    bounds: Aabb,
    settings: Settings,
    stats: build::Stats,
    expected: build::Expected,
}

pub fn build(scene: &Scene, opts: &Options) -> Result<Box<dyn DynRsa>> {
    let settings = Settings::from_options(scene.len(), opts)?;
    Ok(Box::new(KdTree::new(scene, settings)?))
}

impl KdTree {
    pub fn new(scene: &Scene, settings: Settings) -> Result<KdTree> {
        let tree = build::build(
            scene.primitives(),
            build::Params {
                cost: settings.cost,
                max_depth: settings.max_depth,
                leaf_size: settings.leaf_size,
                threads: settings.threads as usize,
            },
        )?;
        let expected = build::expected(&tree, &settings.cost);
        Ok(KdTree {
            nodes: tree.nodes,
            refs: tree.refs,
            bounds: tree.bounds,
            settings,
            stats: tree.stats,
            expected,
        })
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    pub fn stats(&self) -> &build::Stats {
        &self.stats
    }

    /// The model's expectations for a ray crossing the scene box.
    pub fn expected(&self) -> &build::Expected {
        &self.expected
    }
}

impl KdTree {
    /// The any-hit query of the tree's order, each order its own
    /// instantiation (a constant of the traversal, not a test per node).
    #[inline(always)]
    fn occluded_in_order<I: Instrument, const MAILBOX: bool>(
        &self,
        ray: &Ray,
        ctx: &mut Ctx<'_, I>,
    ) -> bool {
        match self.settings.any_order {
            AnyOrder::Longer => self.occluded_impl::<I, MAILBOX, { AnyOrder::LONGER }>(ray, ctx),
            AnyOrder::Near => self.occluded_impl::<I, MAILBOX, { AnyOrder::NEAR }>(ray, ctx),
            AnyOrder::Far => self.occluded_impl::<I, MAILBOX, { AnyOrder::FAR }>(ray, ctx),
        }
    }
}

impl Rsa for KdTree {
    fn closest<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> Option<Hit> {
        if self.settings.mailbox {
            self.closest_impl::<I, true>(ray, ctx)
        } else {
            self.closest_impl::<I, false>(ray, ctx)
        }
    }

    fn occluded<I: Instrument>(&self, ray: &Ray, ctx: &mut Ctx<'_, I>) -> bool {
        if self.settings.mailbox {
            self.occluded_in_order::<I, true>(ray, ctx)
        } else {
            self.occluded_in_order::<I, false>(ray, ctx)
        }
    }

    fn sigma(&self) -> Sigma {
        Sigma {
            n_g: self.stats.interior,
            n_e: self.stats.leaves,
            n_ee: self.stats.empty_leaves,
            n_er: self.stats.references,
        }
    }

    fn describe(&self) -> String {
        let s = &self.settings;
        format!(
            "kdtree:c_ts={},c_it={},empty_bonus={},max_depth={},leaf_size={},mailbox={},threads={},any_order={}",
            s.cost.c_ts,
            s.cost.c_it,
            s.cost.empty_bonus,
            s.max_depth,
            s.leaf_size,
            if s.mailbox { "on" } else { "off" },
            s.threads,
            s.any_order.name()
        )
    }

    fn memory_bytes(&self) -> Option<usize> {
        Some(std::mem::size_of_val(&self.nodes[..]) + std::mem::size_of_val(&self.refs[..]))
    }

    fn details(&self) -> serde_json::Value {
        let st = &self.stats;
        let full = st.leaves - st.empty_leaves;
        serde_json::json!({
            "sah_cost": self.expected.sah_cost,
            "expected_per_ray": {
                "interior_steps": self.expected.interior_steps,
                "leaf_steps": self.expected.leaf_steps,
                "tests": self.expected.tests,
            },
            "depth": st.depth,
            "max_depth": self.settings.max_depth,
            "interior_nodes": st.interior,
            "leaves": {
                "count": st.leaves,
                "empty": st.empty_leaves,
                "max_objects": st.max_leaf_objects,
                "mean_objects_nonempty": if full > 0 {
                    st.references as f64 / full as f64
                } else {
                    0.0
                },
                "depth_limited": st.depth_limited_leaves,
                "budget_limited": st.budget_limited_leaves,
            },
            "references": st.references,
            "bytes": Rsa::memory_bytes(self),
            "mailbox": self.settings.mailbox,
            "any_order": self.settings.any_order.name(),
        })
    }
}
