//! Everything a benchmark run found, as data: what the tables print and
//! `--json` writes.

use std::collections::BTreeMap;

use serde::Serialize;

use super::fit::PowerLaw;
use super::machine::Machine;
use super::measure::Row;
use super::timing::Spread;

/// The whole run.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The command line that produced it.
    pub command: String,
    pub machine: Machine,
    /// Two threads / one of a pointer chase, per array size (measured with
    /// `--threads-check`): what the machine gives two threads at all.
    pub two_thread_ceiling: Vec<super::ceiling::Ceiling>,
    pub embree: EmbreeInfo,
    pub settings: Settings,
    pub scenes: Vec<SceneResult>,
    /// Per RSA over all scenes.
    pub summary: Vec<Summary>,
    pub sweep: Option<Sweep>,
    pub targets: Vec<TargetCheck>,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
}

/// Debian's Embree as this run used it.
#[derive(Debug, Clone, Serialize)]
pub struct EmbreeInfo {
    pub version: String,
    pub library: String,
    pub tasking_system: String,
    pub accel: String,
    /// How each kind of primitive reaches Embree.
    pub primitives: Vec<String>,
}

/// How the run was made.
#[derive(Debug, Clone, Serialize)]
pub struct Settings {
    pub rounds: usize,
    pub size: u32,
    pub accels: Vec<String>,
    pub counting: bool,
    pub threads_check: bool,
    pub sweep: bool,
    pub sweep_min: u64,
    pub sweep_max: u64,
    pub sweep_points: usize,
    pub sweep_rays: usize,
    pub quick: bool,
    /// The RSA the ray lists were traced with.
    pub list_accel: String,
}

/// How many primitives of each kind a scene has.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Kinds {
    pub triangles: usize,
    pub polygons: usize,
    pub spheres: usize,
    pub cones: usize,
    pub user: usize,
    /// Zero-area triangles and polygons (never hit).
    pub zero_area: usize,
}

impl Kinds {
    pub fn of(prims: &[crate::geometry::Primitive]) -> Kinds {
        use crate::geometry::Primitive as P;
        let mut k = Kinds::default();
        for p in prims {
            match p {
                P::Triangle(_) | P::Moeller(_) => k.triangles += 1,
                P::Polygon(_) => k.polygons += 1,
                P::Sphere(_) => k.spheres += 1,
                P::Cone(_) => k.cones += 1,
                P::User(..) => k.user += 1,
                P::ZeroArea(_) => k.zero_area += 1,
            }
        }
        k
    }
}

/// What Embree was given for one scene.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct EmbreeLayout {
    pub triangles: u64,
    pub polygons_triangulated: u64,
    pub user_primitives: u64,
}

impl EmbreeLayout {
    /// From the `details` of the Embree row.
    pub fn from_details(d: &serde_json::Value) -> EmbreeLayout {
        let g = |k: &str| d.get(k).and_then(|v| v.as_u64()).unwrap_or(0);
        EmbreeLayout {
            triangles: g("embree_triangles"),
            polygons_triangulated: g("polygons_triangulated"),
            user_primitives: g("user_primitives"),
        }
    }
}

/// One SPD scene.
#[derive(Debug, Clone, Serialize)]
pub struct SceneResult {
    pub name: String,
    pub n_obj: usize,
    pub kinds: Kinds,
    pub embree: EmbreeLayout,
    pub queries: usize,
    /// Queries per kind (eye, shadow, reflection, refraction).
    pub query_kinds: BTreeMap<String, usize>,
    /// Seconds to trace the list once.
    pub list_seconds: f64,
    pub rows: Vec<Row>,
}

/// One RSA over all scenes.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub rsa: String,
    pub scenes: usize,
    /// Geometric mean over scenes of the median T_RSA / Embree's (Embree
    /// called straight where it was measured: `Row::vs_reference`).
    pub geomean_vs_embree: f64,
    pub worst_vs_embree: Option<(f64, String)>,
    pub geomean_build_vs_embree: f64,
    pub worst_counting_ratio: Option<(f64, String)>,
    pub worst_two_threads: Option<(f64, String)>,
    /// Scenes whose answers were not right.
    pub wrong: Vec<String>,
}

/// The mesh sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Sweep {
    pub points: Vec<SweepPoint>,
    pub alpha: Vec<Alpha>,
}

/// One mesh of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    pub teapot_size: u32,
    pub triangles: usize,
    pub queries: usize,
    pub query_kinds: BTreeMap<String, usize>,
    pub rows: Vec<Row>,
}

/// The fitted exponent of T_RSA per ray against N for one RSA.
#[derive(Debug, Clone, Serialize)]
pub struct Alpha {
    pub rsa: String,
    /// The fit of the medians.
    pub fit: Option<PowerLaw>,
    /// Alpha fitted round by round (the r-th sample of every point).
    pub per_round: Option<Spread>,
}

/// One target of the issue and what this run measured for it.
#[derive(Debug, Clone, Serialize)]
pub struct TargetCheck {
    pub target: String,
    /// "<=" or ">=".
    pub relation: String,
    pub limit: f64,
    /// The worst median found, and where.
    pub measured: Option<f64>,
    pub at: String,
    /// Whether it is met; `None` when not measured in this run.
    pub met: Option<bool>,
}

impl Report {
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}
