//! Every RSA against the naive RSA and against Debian's Embree 3, on the ten
//! scenes of Table 1, with two sets of rays: seeded random rays ([`rays`])
//! and the queries of the SPD testing procedure.
//!
//! Two answers agree ([`compare`]) when they name the same object, or
//! objects at the same distance (a tie), with the distances within 1e-4
//! relative; occlusion answers must be equal. Every difference is printed
//! with its ray in full precision (`{:?}` of an `f32` round-trips), both
//! answers, and what the library's own test says of each object named.
//!
//! Naive costs N tests per ray, so the default run compares it on every
//! 10th of the 100,000 random rays of each scene, and runs the SPD
//! procedure at image size 64 (all of its queries through naive). The
//! `#[ignore]`d tests put all 100,000 random rays through naive, and run
//! the procedure at size 512 (naive on every 16th query), on both the
//! reference NFF files and the generated scenes. Scenes run on two threads.
//!
//! Comparisons with naive are exact: the RSAs under test use the library's
//! own intersection tests on the same rays, so every difference is a
//! traversal bug. Embree has its own triangle test, so a difference on a
//! ray whose line passes within 1e-6 (times the scene's scale, about 8
//! ulps) of an edge of the object in dispute is f32 rounding: printed,
//! counted as "grazing" and tolerated up to one per 10,000 queries.

mod common;
#[path = "common/embree_install.rs"]
mod embree_install;

use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rsa::geometry::{Primitive, Ray, Vec3};
use rsa::run::Accel;
use rsa::scene::Scene;
use rsa::spd::nff::NffScene;

/// Relative tolerance on distances (and on what counts as a tie).
const REL_TOL: f32 = 1e-4;
const RANDOM_RAYS: usize = 100_000;
/// Naive answers every 10th random ray by default (10,000 per scene).
const NAIVE_EVERY_DEFAULT: usize = 10;
const SPD_SIZE_DEFAULT: u32 = 64;
const SPD_SIZE_FULL: u32 = 512;
/// At size 512 (a few million queries per scene) naive answers every 16th.
const SPD_NAIVE_EVERY_FULL: usize = 16;
const THREADS: usize = 2;
/// Differences printed in full per comparison (all are counted).
const PRINT_LIMIT: usize = 20;

/// One query: a ray, closest-hit or any-hit, and a label for messages.
#[derive(Debug, Clone, Copy)]
pub struct Query {
    pub ray: Ray,
    pub any: bool,
    pub kind: &'static str,
    /// Its position in the whole list (printed with differences).
    pub index: usize,
}

/// Seeded random rays for a scene.
mod rays {
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;
    use rsa::geometry::{Aabb, Ray, Vec3};

    use super::Query;

    fn unit(rng: &mut Pcg64Mcg) -> Vec3 {
        // Uniform on the sphere: z uniform in [-1, 1], longitude uniform.
        let z: f32 = rng.random_range(-1.0..=1.0);
        let phi: f32 = rng.random_range(0.0..std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    fn inside(rng: &mut Pcg64Mcg, lo: Vec3, hi: Vec3) -> Vec3 {
        let f = Vec3::new(rng.random(), rng.random(), rng.random());
        lo + (hi - lo) * f
    }

    /// `n` queries for a scene with `bounds`, the same for the same seed:
    /// half start inside the box (expanded by 5% of its extent, and of its
    /// diagonal for flat boxes) in a uniformly random direction whose
    /// length varies from 1/4 to 4; half start outside it, on a sphere
    /// around it, aiming at a uniform point inside (so t = 1 is that
    /// point). About a third are any-hit queries. 60% have the full
    /// segment (0, inf); the rest a finite tmax, a positive tmin, or both.
    pub fn random(bounds: Aabb, n: usize, seed: u64) -> Vec<Query> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let ext = bounds.extent();
        let diag = ext.length().max(1e-3);
        let pad = ext * 0.05 + Vec3::splat(0.01 * diag);
        let (lo, hi) = (bounds.lo - pad, bounds.hi + pad);
        let center = (lo + hi) * 0.5;
        let radius = 0.5 * (hi - lo).length();
        (0..n)
            .map(|index| {
                let outside = rng.random_bool(0.5);
                let (org, dir, span) = if outside {
                    let org = center + unit(&mut rng) * radius * rng.random_range(1.05..3.0);
                    let target = inside(&mut rng, lo, hi);
                    (org, target - org, 1.0)
                } else {
                    let org = inside(&mut rng, lo, hi);
                    let len = 2f32.powf(rng.random_range(-2.0..2.0));
                    (org, unit(&mut rng) * len, 2.0 * radius / len)
                };
                let any = rng.random_bool(0.35);
                let (tmin, tmax) = match rng.random_range(0..10) {
                    0..=5 => (0.0, f32::INFINITY),
                    6 | 7 => (0.0, span * rng.random_range(0.05..1.2)),
                    8 => (span * rng.random_range(0.0..0.6), f32::INFINITY),
                    _ => {
                        let a = span * rng.random_range(0.0..0.6);
                        (a, a + span * rng.random_range(0.05..0.8))
                    }
                };
                Query {
                    ray: Ray::new(org, dir, tmin, tmax),
                    any,
                    kind: if any { "any-hit" } else { "closest" },
                    index,
                }
            })
            .collect()
    }
}

/// What an RSA answered: the object and distance of a closest hit, or
/// whether an any-hit query was occluded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Answer {
    Closest(Option<(u32, f32)>),
    Any(bool),
}

/// The comparison logic, shared by the random-ray and SPD tests.
mod compare {
    use super::*;
    use rsa::geometry::DVec3;

    /// Absolute tolerance on a distance, in world units, as a fraction of
    /// the scene's scale (its largest coordinate): about 8 ulps of the
    /// coordinates, which is all the precision a hit very near the ray's
    /// origin has.
    pub const ABS_TOL: f32 = 1e-6;
    /// A ray that passes closer than this (times the scene's scale) to an
    /// edge of an object is "grazing": whether it hits is decided by f32
    /// rounding, which differs between Embree's tests and the library's.
    pub const GRAZE: f64 = 1e-6;
    /// Grazing differences tolerated against Embree, per query.
    pub const GRAZE_BUDGET: f64 = 1e-4;

    /// How two RSAs' answers are judged.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub enum Rule {
        /// Both answer with the library's own tests on the same rays: any
        /// difference is a traversal bug.
        Exact,
        /// One side is Embree, with its own triangle test: a difference on
        /// a grazing ray is rounding, tolerated up to [`GRAZE_BUDGET`].
        Reference,
    }

    fn close(a: f32, b: f32, ray: &Ray, scale: f32) -> bool {
        let abs = ABS_TOL * scale / ray.dir.length();
        (a - b).abs() <= REL_TOL * a.abs().max(b.abs()) + abs
    }

    /// The scale of distances for `ray` in a scene of scale `scale`.
    pub fn ray_scale(ray: &Ray, scale: f32) -> f32 {
        scale.max(ray.org.abs().max_element())
    }

    /// Whether two answers agree: the same object or a tie, at distances
    /// within the tolerance; occlusion equal.
    pub fn agree(a: Answer, b: Answer, ray: &Ray, scale: f32) -> bool {
        match (a, b) {
            (Answer::Closest(None), Answer::Closest(None)) => true,
            (Answer::Closest(Some((_, ta))), Answer::Closest(Some((_, tb)))) => {
                close(ta, tb, ray, ray_scale(ray, scale))
            }
            (Answer::Any(x), Answer::Any(y)) => x == y,
            _ => false,
        }
    }

    fn is_tie(a: Answer, b: Answer) -> bool {
        matches!((a, b), (Answer::Closest(Some((ia, _))), Answer::Closest(Some((ib, _)))) if ia != ib)
    }

    pub fn shoot(accel: &Accel, queries: &[Query]) -> Vec<Answer> {
        queries
            .iter()
            .map(|q| {
                if q.any {
                    Answer::Any(accel.occluded(&q.ray).expect("valid ray"))
                } else {
                    Answer::Closest(
                        accel
                            .closest(&q.ray)
                            .expect("valid ray")
                            .map(|h| (h.id, h.t)),
                    )
                }
            })
            .collect()
    }

    /// Distance from the line of `ray` to the segment a-b, in f64.
    fn line_segment_distance(o: DVec3, d: DVec3, a: DVec3, b: DVec3) -> f64 {
        let (e, w) = (b - a, o - a);
        let (dd, de, ee, dw, ew) = (d.dot(d), d.dot(e), e.dot(e), d.dot(w), e.dot(w));
        let den = dd * ee - de * de;
        let u = if den > 1e-300 {
            ((ew * dd - de * dw) / den).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let s = (u * de - dw) / dd;
        (w + d * s - e * u).length()
    }

    /// Where the line of `ray` crosses the plane through `v` (normal from
    /// the first three vertices, or Newell's for a polygon), in f64.
    fn plane_t(v: &[Vec3], normal: DVec3, ray: &Ray) -> Option<f64> {
        let (o, d) = (ray.org.as_dvec3(), ray.dir.as_dvec3());
        let nd = normal.dot(d);
        (nd != 0.0).then(|| normal.dot(v[0].as_dvec3() - o) / nd)
    }

    /// For an object with straight edges (triangle, polygon): how far the
    /// line of `ray` passes from its outline, and whether the plane is
    /// crossed inside the segment. `None` for curved objects.
    fn edge_distance(prim: &Primitive, ray: &Ray) -> Option<(f64, bool)> {
        let (verts, normal): (Vec<Vec3>, DVec3) = match prim {
            Primitive::Triangle(t) => (t.v.to_vec(), t.normal().as_dvec3()),
            Primitive::Polygon(p) => (p.vertices().to_vec(), p.normal().as_dvec3()),
            _ => return None,
        };
        let (o, d) = (ray.org.as_dvec3(), ray.dir.as_dvec3());
        let dist = (0..verts.len())
            .map(|i| {
                let (a, b) = (verts[i].as_dvec3(), verts[(i + 1) % verts.len()].as_dvec3());
                line_segment_distance(o, d, a, b)
            })
            .fold(f64::INFINITY, f64::min);
        let inside = plane_t(&verts, normal, ray)
            .is_some_and(|t| t > ray.tmin as f64 && t < ray.tmax as f64);
        Some((dist, inside))
    }

    /// When a difference is explained by grazing rays: the objects in
    /// dispute, each passed within [`GRAZE`] of an edge, with the largest
    /// such distance. `None` when something else differs.
    pub fn grazing(
        prims: &[Primitive],
        q: &Query,
        a: Answer,
        b: Answer,
        scale: f32,
    ) -> Option<(f64, Vec<u32>)> {
        let limit = GRAZE * ray_scale(&q.ray, scale) as f64;
        let near = |id: u32| -> Option<f64> {
            let (dist, _) = edge_distance(&prims[id as usize], &q.ray)?;
            (dist <= limit).then_some(dist)
        };
        match (a, b) {
            (Answer::Closest(x), Answer::Closest(y)) => {
                // The disputed object: the nearer answer, which the other
                // side did not find (or found at another distance).
                let id = match (x, y) {
                    (Some((i, _)), None) | (None, Some((i, _))) => i,
                    (Some((i, ti)), Some((j, tj))) => {
                        if ti <= tj {
                            i
                        } else {
                            j
                        }
                    }
                    (None, None) => return None,
                };
                near(id).map(|d| (d, vec![id]))
            }
            (Answer::Any(_), Answer::Any(_)) => {
                // The occluders by the library's tests; else any object
                // whose plane the segment crosses that close to an edge.
                let hits: Vec<u32> = (0..prims.len() as u32)
                    .filter(|&i| prims[i as usize].intersect(&q.ray).is_some())
                    .collect();
                if !hits.is_empty() {
                    let ds: Option<Vec<f64>> = hits.iter().map(|&i| near(i)).collect();
                    ds.map(|ds| (ds.into_iter().fold(0.0, f64::max), hits))
                } else {
                    (0..prims.len() as u32)
                        .filter_map(|i| {
                            let (dist, inside) = edge_distance(&prims[i as usize], &q.ray)?;
                            (inside && dist <= limit).then_some((dist, i))
                        })
                        .min_by(|x, y| x.0.total_cmp(&y.0))
                        .map(|(d, i)| (d, vec![i]))
                }
            }
            _ => None,
        }
    }

    fn describe(a: Answer, prims: &[Primitive]) -> String {
        match a {
            Answer::Closest(None) => "no hit".into(),
            Answer::Closest(Some((id, t))) => {
                format!("id {id} ({}) at t = {t:?}", prims[id as usize].kind_name())
            }
            Answer::Any(true) => "occluded".into(),
            Answer::Any(false) => "not occluded".into(),
        }
    }

    fn library_test(prims: &[Primitive], id: u32, ray: &Ray) -> String {
        let edge = match edge_distance(&prims[id as usize], ray) {
            Some((d, _)) => format!("; the ray's line passes {d:e} from its outline"),
            None => String::new(),
        };
        match prims[id as usize].intersect(ray) {
            Some(h) => format!(
                "the library's test of id {id} hits it at t = {:?}{edge}",
                h.t
            ),
            None => format!("the library's test of id {id} misses it{edge}"),
        }
    }

    /// One RSA's answers set beside a reference's.
    pub struct Comparison {
        pub scene: String,
        pub rsa: String,
        pub reference: String,
        pub rule: Rule,
        pub queries: usize,
        /// Differences not explained by grazing rays.
        pub differ: usize,
        /// Differences on grazing rays (tolerated with [`Rule::Reference`]).
        pub grazing: usize,
        pub ties: usize,
        pub report: String,
    }

    impl Comparison {
        pub fn summary(&self) -> String {
            format!(
                "{}: {} vs {}: {} queries, {} ties, {} grazing, {} differ",
                self.scene,
                self.rsa,
                self.reference,
                self.queries,
                self.ties,
                self.grazing,
                self.differ
            )
        }

        /// Why this comparison fails, if it does.
        pub fn failure(&self) -> Option<String> {
            let budget = (GRAZE_BUDGET * self.queries as f64).ceil() as usize;
            let bad = match self.rule {
                Rule::Exact => self.differ + self.grazing > 0,
                Rule::Reference => self.differ > 0 || self.grazing > budget,
            };
            bad.then(|| match self.rule {
                Rule::Exact => format!("{} (every difference counts)", self.summary()),
                Rule::Reference => format!("{} (up to {budget} grazing tolerated)", self.summary()),
            })
        }
    }

    pub fn ray_text(r: &Ray) -> String {
        format!(
            "org [{:?}, {:?}, {:?}] dir [{:?}, {:?}, {:?}] tmin {:?} tmax {:?}",
            r.org.x, r.org.y, r.org.z, r.dir.x, r.dir.y, r.dir.z, r.tmin, r.tmax
        )
    }

    /// The scale of a scene: its largest coordinate.
    pub fn scene_scale(scene: &Scene) -> f32 {
        let b = scene.bounds();
        b.lo.abs()
            .max(b.hi.abs())
            .max_element()
            .max(f32::MIN_POSITIVE)
    }

    /// One side of a comparison: the RSA's name and its answers.
    pub type Side<'a> = (&'a str, &'a [Answer]);

    /// Set `got` beside `want`, query by query, with the scene's
    /// primitives to explain the differences.
    pub fn compare(
        scene: &str,
        prims: &[Primitive],
        scale: f32,
        queries: &[Query],
        rule: Rule,
        (rsa, got): Side,
        (reference, want): Side,
    ) -> Comparison {
        let n = got.len().min(want.len()).min(queries.len());
        let mut c = Comparison {
            scene: scene.to_string(),
            rsa: rsa.to_string(),
            reference: reference.to_string(),
            rule,
            queries: n,
            differ: 0,
            grazing: 0,
            ties: 0,
            report: String::new(),
        };
        let mut shown = 0;
        for ((&a, &b), q) in got.iter().zip(want).zip(queries).take(n) {
            if agree(a, b, &q.ray, scale) {
                if is_tie(a, b) {
                    c.ties += 1;
                }
                continue;
            }
            let graze = grazing(prims, q, a, b, scale);
            let verdict = match &graze {
                Some((d, ids)) => {
                    c.grazing += 1;
                    format!("grazing: the ray's line passes {d:e} from an edge of {ids:?}")
                }
                None => {
                    c.differ += 1;
                    "NOT explained by a grazing ray".to_string()
                }
            };
            shown += 1;
            if shown > PRINT_LIMIT {
                continue;
            }
            let _ = writeln!(
                c.report,
                "{scene}: {rsa} and {reference} differ on query {} ({}), {verdict}:\n  ray {}\n  {rsa}: {}\n  {reference}: {}",
                q.index,
                q.kind,
                ray_text(&q.ray),
                describe(a, prims),
                describe(b, prims)
            );
            let mut ids: Vec<u32> = [a, b]
                .iter()
                .filter_map(|x| match x {
                    Answer::Closest(Some((id, _))) => Some(*id),
                    _ => None,
                })
                .collect();
            if let Some((_, g)) = &graze {
                ids.extend(g);
            }
            ids.sort_unstable();
            ids.dedup();
            for id in ids {
                let _ = writeln!(c.report, "  {}", library_test(prims, id, &q.ray));
            }
        }
        if shown > PRINT_LIMIT {
            let _ = writeln!(
                c.report,
                "{scene}: {rsa} vs {reference}: {} more differences not shown",
                shown - PRINT_LIMIT
            );
        }
        c
    }
}

use compare::{Comparison, Rule};

/// The RSAs under test: every registered one but the references, and
/// Embree with every primitive in its user geometry (so with the library's
/// tests: it must agree with naive exactly).
fn rsas_under_test() -> Vec<&'static str> {
    if simd_only() {
        return vec!["bvh", "bvh:width=4"];
    }
    let mut v: Vec<&str> = rsa::accel::names()
        .into_iter()
        .filter(|n| *n != "embree" && *n != "naive")
        .collect();
    v.push("embree:geometry=user");
    v
}

/// Whether this process checks only the RSAs with SIMD kernels (a
/// child of [`every_instruction_set_agrees_with_naive_and_embree`]):
/// the others' code does not change with the instruction set.
fn simd_only() -> bool {
    std::env::var_os(SIMD_ONLY).is_some()
}

const SIMD_ONLY: &str = "RSA_TEST_SIMD_ONLY";

/// Naive answers every `every`-th query; a tenth as many when only the
/// SIMD kernels are checked (Embree still answers every query).
fn naive_every(every: usize) -> usize {
    if simd_only() {
        every * 10
    } else {
        every
    }
}

fn build(scene: &Scene, name: &str) -> Accel {
    Accel::build_with_env(scene, Some(name), &|_| None)
        .unwrap_or_else(|e| panic!("building {name}: {e}"))
}

/// Where a Table 1 scene comes from: the reference NFF file when the
/// shared folder has it, else the built-in generator.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    Reference,
    Generated,
}

/// The reference NFF file of a Table 1 scene, when the shared folder has it.
fn reference_path(name: &str) -> Option<std::path::PathBuf> {
    let path = common::shared_dir()?
        .join("spd/scenes")
        .join(format!("{name}.nff"));
    path.is_file().then_some(path)
}

fn load(name: &str, source: Source) -> NffScene {
    match source {
        Source::Reference => {
            let path = reference_path(name).expect("listed only when present");
            rsa::spd::nff::read_file(&path)
                .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
        }
        Source::Generated => rsa::spd::generate::builtin(name)
            .unwrap_or_else(|| panic!("{name} is not a built-in scene"))
            .unwrap_or_else(|e| panic!("generating {name}: {e}")),
    }
}

/// The scenes to test, by name and source: the reference files when
/// present, else the generators; both with `both`.
fn scenes(both: bool) -> Vec<(String, Source)> {
    let mut out = Vec::new();
    for name in common::TABLE1 {
        let have_ref = reference_path(name).is_some();
        if have_ref {
            out.push((name.to_string(), Source::Reference));
        }
        if !have_ref || both {
            out.push((name.to_string(), Source::Generated));
        }
    }
    out
}

fn label(name: &str, source: Source) -> String {
    match source {
        Source::Reference => format!("{name} (reference file)"),
        Source::Generated => format!("{name} (generated)"),
    }
}

/// A seed per scene name, so that each scene has its own rays.
fn seed(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// Run `job` over the scenes on [`THREADS`] threads; results in scene order.
fn par_scenes<F>(list: &[(String, Source)], job: F) -> Vec<(String, Vec<Comparison>)>
where
    F: Fn(&str, Source) -> (String, Vec<Comparison>) + Sync,
{
    let next = AtomicUsize::new(0);
    type Slot = Option<(String, Vec<Comparison>)>;
    let results: Mutex<Vec<Slot>> = Mutex::new((0..list.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..THREADS.min(list.len()) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some((name, source)) = list.get(i) else {
                    break;
                };
                let r = job(name, *source);
                eprintln!("{}", r.0);
                results.lock().unwrap()[i] = Some(r);
            });
        }
    });
    results
        .into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.expect("every scene ran"))
        .collect()
}

/// Shoot `queries` through Embree and every RSA under test, and through
/// naive every `naive_every`-th of them; compare each RSA with both
/// references (with naive on that subset).
fn check_queries(
    label: &str,
    scene: &Scene,
    queries: &[Query],
    naive_every: usize,
) -> (String, Vec<Comparison>) {
    let start = Instant::now();
    let prims = scene.primitives();
    let scale = compare::scene_scale(scene);
    let naive_every = self::naive_every(naive_every);
    let subset = |a: &[Answer]| -> Vec<Answer> { a.iter().step_by(naive_every).copied().collect() };
    let sub: Vec<Query> = queries.iter().step_by(naive_every).copied().collect();
    let embree = compare::shoot(&build(scene, "embree"), queries);
    let naive = compare::shoot(&build(scene, "naive"), &sub);
    let cmp = |qs: &[Query], rule, got: compare::Side, want: compare::Side| {
        compare::compare(label, prims, scale, qs, rule, got, want)
    };
    let mut out = vec![cmp(
        &sub,
        Rule::Reference,
        ("naive", &naive),
        ("embree", &subset(&embree)),
    )];
    for name in rsas_under_test() {
        let got = compare::shoot(&build(scene, name), queries);
        out.push(cmp(
            &sub,
            Rule::Exact,
            (name, &subset(&got)),
            ("naive", &naive),
        ));
        out.push(cmp(
            queries,
            Rule::Reference,
            (name, &got),
            ("embree", &embree),
        ));
    }
    let line = format!(
        "{label}: {} objects, {} queries ({} through naive), {:.1} s",
        scene.len(),
        queries.len(),
        sub.len(),
        start.elapsed().as_secs_f64()
    );
    (line, out)
}

/// Print every comparison and fail, listing them, when any differs.
fn conclude(test: &str, results: Vec<(String, Vec<Comparison>)>) {
    let mut failed = Vec::new();
    for (line, comps) in &results {
        println!("{line}");
        for c in comps {
            println!("  {}", c.summary());
            print!("{}", c.report);
            if let Some(why) = c.failure() {
                failed.push(why);
            }
        }
    }
    assert!(
        failed.is_empty(),
        "{test}: answers differ:\n{}",
        failed.join("\n")
    );
}

fn random_rays(test: &str, naive_every: usize, both_sources: bool) {
    if !embree_install::require(test) {
        return;
    }
    let list = scenes(both_sources);
    let results = par_scenes(&list, |name, source| {
        let nff = load(name, source);
        let scene = rsa::spd::load::to_scene(&nff).expect("scene converts");
        let queries = rays::random(scene.bounds(), RANDOM_RAYS, seed(name));
        check_queries(&label(name, source), &scene, &queries, naive_every)
    });
    conclude(test, results);
}

fn spd_rays(test: &str, size: u32, naive_every: usize, both_sources: bool) {
    if !embree_install::require(test) {
        return;
    }
    let list = scenes(both_sources);
    let results = par_scenes(&list, |name, source| {
        let nff = load(name, source);
        let scene = rsa::spd::load::to_scene(&nff).expect("scene converts");
        let tracer_accel = build(&scene, rsa::accel::DEFAULT);
        let queries: Vec<Query> = rsa::spd::tracer::ray_list(&nff, &tracer_accel, size)
            .into_iter()
            .enumerate()
            .map(|(index, t)| Query {
                ray: t.ray,
                any: t.kind.is_any_hit(),
                kind: t.kind.name(),
                index,
            })
            .collect();
        let label = format!("{} SPD size {size}", label(name, source));
        check_queries(&label, &scene, &queries, naive_every)
    });
    conclude(test, results);
}

#[test]
fn random_rays_agree_with_naive_and_embree() {
    random_rays(
        "random_rays_agree_with_naive_and_embree",
        NAIVE_EVERY_DEFAULT,
        false,
    );
}

/// The same comparisons with the kernels of every lower instruction set
/// this CPU has (`RSA_ISA`, read once per process: each level runs this
/// test binary again), so that one machine checks every kernel: the
/// bvh's (the RSA with SIMD kernels) against Embree on every query and
/// against naive on every hundredth.
#[test]
fn every_instruction_set_agrees_with_naive_and_embree() {
    use rsa::isa::Level;
    if std::env::var_os("RSA_ISA").is_some() {
        // A child of this test, or a run with the cap set by hand: the
        // other tests of this process run under it already.
        return;
    }
    let exe = std::env::current_exe().unwrap();
    let best = rsa::accel::bvh::Simd::best().level();
    let mut ran = Vec::new();
    for level in Level::ALL.into_iter().filter(|l| *l < best) {
        for test in [
            "random_rays_agree_with_naive_and_embree",
            "spd_rays_agree_with_naive_and_embree",
        ] {
            let out = std::process::Command::new(&exe)
                .args(["--exact", test, "--test-threads", "1", "--nocapture"])
                .env("RSA_ISA", level.name())
                .env(SIMD_ONLY, "1")
                .output()
                .unwrap();
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(
                out.status.success() && text.contains("1 passed"),
                "{test} under RSA_ISA={}: {}\n{text}\n{}",
                level.name(),
                out.status,
                String::from_utf8_lossy(&out.stderr)
            );
        }
        ran.push(level.name());
    }
    println!(
        "every_instruction_set_agrees_with_naive_and_embree: best kernel {}, also ran {ran:?}",
        best.name()
    );
}

/// All 100,000 random rays through naive too, on the reference files and
/// the generated scenes.
#[test]
#[ignore = "minutes: naive on 100,000 rays per scene"]
fn random_rays_agree_with_naive_and_embree_full() {
    random_rays("random_rays_agree_with_naive_and_embree_full", 1, true);
}

#[test]
fn spd_rays_agree_with_naive_and_embree() {
    spd_rays(
        "spd_rays_agree_with_naive_and_embree",
        SPD_SIZE_DEFAULT,
        1,
        false,
    );
}

#[test]
#[ignore = "minutes: the SPD procedure at size 512"]
fn spd_rays_agree_with_naive_and_embree_full() {
    spd_rays(
        "spd_rays_agree_with_naive_and_embree_full",
        SPD_SIZE_FULL,
        SPD_NAIVE_EVERY_FULL,
        true,
    );
}

/// The comparison itself: ties, tolerance, occlusion.
#[test]
fn comparison_rules() {
    use compare::agree;
    let c = |id, t| Answer::Closest(Some((id, t)));
    let r = Ray::new(
        [0.0, 0.0, 0.0].into(),
        [1.0, 0.0, 0.0].into(),
        0.0,
        f32::INFINITY,
    );
    assert!(agree(c(1, 2.0), c(1, 2.0001), &r, 1.0));
    assert!(agree(c(1, 2.0), c(7, 2.0001), &r, 1.0), "a tie");
    assert!(!agree(c(1, 2.0), c(1, 2.001), &r, 1.0));
    // Near the origin the absolute tolerance rules.
    assert!(agree(c(1, 2.5e-6), c(1, 2.501e-6), &r, 1.0));
    assert!(!agree(c(1, 2.5e-6), c(1, 4.5e-6), &r, 1.0));
    assert!(!agree(c(1, 2.0), Answer::Closest(None), &r, 1.0));
    assert!(agree(Answer::Closest(None), Answer::Closest(None), &r, 1.0));
    assert!(agree(Answer::Any(true), Answer::Any(true), &r, 1.0));
    assert!(!agree(Answer::Any(true), Answer::Any(false), &r, 1.0));
}

/// Grazing rays are told apart from real differences.
#[test]
fn grazing_rays_are_recognised() {
    let mut s = Scene::new();
    s.add_triangles(&[[0., 0., 1.], [1., 0., 1.], [0., 1., 1.]], &[[0, 1, 2]])
        .unwrap();
    s.add_spheres(&[[5.0, 5.0, 5.0, 1.0]]).unwrap();
    let prims = s.primitives();
    let q = |x: f32, y: f32| Query {
        ray: Ray::new(
            [x, y, 0.0].into(),
            [0.0, 0.0, 1.0].into(),
            0.0,
            f32::INFINITY,
        ),
        any: false,
        kind: "closest",
        index: 0,
    };
    let hit = Answer::Closest(Some((0, 1.0)));
    let miss = Answer::Closest(None);
    // Just inside the edge y = 0, and well inside.
    assert!(compare::grazing(prims, &q(0.5, 1e-7), hit, miss, 1.0).is_some());
    assert!(compare::grazing(prims, &q(0.3, 0.3), hit, miss, 1.0).is_none());
    // A sphere has no edge: never grazing.
    let sphere = Answer::Closest(Some((1, 4.0)));
    assert!(compare::grazing(prims, &q(5.0, 5.0), sphere, miss, 1.0).is_none());
}

/// The generator is deterministic and its rays are valid queries.
#[test]
fn random_rays_are_seeded_and_valid() {
    let b = rsa::geometry::Aabb::new(rsa::geometry::Vec3::ZERO, rsa::geometry::Vec3::ONE);
    let a = rays::random(b, 1000, 7);
    let again = rays::random(b, 1000, 7);
    assert!(a
        .iter()
        .zip(&again)
        .all(|(x, y)| x.ray == y.ray && x.any == y.any));
    assert!(a.iter().all(|q| q.ray.invalid_reason().is_none()));
    let any = a.iter().filter(|q| q.any).count();
    assert!((250..450).contains(&any), "{any} any-hit queries of 1000");
    assert!(a.iter().any(|q| q.ray.tmax.is_finite()));
    assert!(a.iter().any(|q| q.ray.tmin > 0.0));
}

/// Embree through its RSA on a tiny scene of every primitive kind, with
/// the tests counted where Embree lets them be.
#[test]
fn embree_rsa_answers_and_counts_user_tests() {
    if !embree_install::require("embree_rsa_answers_and_counts_user_tests") {
        return;
    }
    let mut s = Scene::new();
    s.add_triangles(&[[0., 0., 5.], [1., 0., 5.], [0., 1., 5.]], &[[0, 1, 2]])
        .unwrap();
    s.add_spheres(&[[0.2, 0.2, 3.0, 0.5]]).unwrap();
    // A concave L in z = 8.
    s.add_polygon(&[
        [-1., -1., 8.],
        [2., -1., 8.],
        [2., 0., 8.],
        [0., 0., 8.],
        [0., 2., 8.],
        [-1., 2., 8.],
    ])
    .unwrap();
    s.add_cones(&[[5., 0., 0., 1., 5., 0., 4., 1.]]).unwrap();
    for name in [
        "embree",
        "embree:geometry=user",
        "embree:quality=high,robust=off,threads=2",
        "embree:geometry=user,quality=low",
    ] {
        let a = build(&s, name);
        let z = |x: f32, y: f32| {
            Ray::new(
                [x, y, 0.0].into(),
                [0.0, 0.0, 1.0].into(),
                0.0,
                f32::INFINITY,
            )
        };
        assert_eq!(
            a.closest(&z(0.2, 0.2)).unwrap().map(|h| h.id),
            Some(1),
            "{name}"
        );
        assert_eq!(
            a.closest(&z(0.9, 0.05)).unwrap().map(|h| h.id),
            Some(0),
            "{name}"
        );
        // Inside the L's arm, and in its notch (where a fan would be wrong).
        assert_eq!(
            a.closest(&z(1.5, -0.5)).unwrap().map(|h| h.id),
            Some(2),
            "{name}"
        );
        assert_eq!(
            a.closest(&z(1.0, 1.0)).unwrap().map(|h| h.id),
            None,
            "{name}"
        );
        let side = Ray::new(
            [0.0, 0.0, 2.0].into(),
            [1.0, 0.0, 0.0].into(),
            0.0,
            f32::INFINITY,
        );
        let h = a.closest(&side).unwrap().expect("hits the cone");
        assert_eq!(h.id, 3);
        assert!((h.t - 4.0).abs() < 1e-5, "{}", h.t);
        assert!(a.occluded(&z(0.2, 0.2)).unwrap());
        let short = Ray::new([0.2, 0.2, 0.0].into(), [0.0, 0.0, 1.0].into(), 0.0, 2.0);
        assert!(!a.occluded(&short).unwrap());
        let behind = Ray::new([0.2, 0.2, 4.0].into(), [0.0, 0.0, 1.0].into(), -3.0, 0.5);
        let h = a
            .closest(&behind)
            .unwrap()
            .expect("negative tmin reaches the sphere");
        assert_eq!(h.id, 1);
        assert!((h.t - -1.5).abs() < 1e-5, "{}", h.t);
        let out = a.output();
        assert_eq!((out.n_g, out.n_e, out.n_ee, out.n_er), (0, 0, 0, 0));
        assert!(
            out.n_it_succ + out.n_it_fail > 0,
            "user-geometry tests are counted"
        );
        assert!(a.output().details["sigma"]
            .as_str()
            .unwrap()
            .contains("unknown"));
    }
    for bad in [
        "embree:geometry=gpu",
        "embree:quality=best",
        "embree:threads=0",
        "embree:bvh=8",
    ] {
        let e = Accel::build_with_env(&s, Some(bad), &|_| None)
            .err()
            .unwrap_or_else(|| panic!("{bad} was accepted"));
        assert_eq!(
            e.status,
            rsa::Status::ErrInvalidArgument,
            "{bad}: {}",
            e.message
        );
    }
}

/// Rays Embree cannot take as they are (an origin beyond its bound of
/// 1.844e18 on coordinates, which its traversal asserts, a direction
/// beyond it or so short that its box test loses the boxes): the Embree
/// RSA answers them as naive does, and never hands them to Embree, whose
/// assertion would abort the process.
#[test]
fn rays_beyond_embrees_range_are_answered_as_naive_answers_them() {
    if !embree_install::require("rays_beyond_embrees_range_are_answered_as_naive_answers_them") {
        return;
    }
    let mut s = Scene::new();
    // Tilted, around the origin seen along every axis, among spheres off
    // the axes (a root node to traverse), and a unit sphere behind it.
    s.add_triangles(
        &[[-0.8, -1.3, 0.3], [-0.6, 0.9, -1.4], [1.2, 0.6, 1.3]],
        &[[0, 1, 2]],
    )
    .unwrap();
    let others: Vec<[f32; 4]> = (0..64)
        .map(|i| {
            let a = i as f32 * 0.7;
            [3.0 * a.cos(), 3.0 * a.sin(), (i % 7) as f32 - 3.0, 0.2]
        })
        .collect();
    s.add_spheres(&others).unwrap();
    s.add_spheres(&[[0.0, 0.0, 0.0, 1.0]]).unwrap();
    let mut rays = Vec::new();
    for far in [5.0f32, 1e19, 1e30, 3e38] {
        for len in [1.0f32, 1e-19, 1e-30, 1e30] {
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                for sign in [1.0f32, -1.0] {
                    let o = axis * (-sign * far);
                    rays.push(Ray::new(o, axis * (sign * len), 0.0, f32::INFINITY));
                    let d = axis * sign + Vec3::new(0.1, -0.05, 0.02) / far;
                    rays.push(Ray::new(o, d * len, 0.0, f32::INFINITY));
                    // Starting behind the origin.
                    rays.push(Ray::new(o, d * len, -1.0, f32::INFINITY));
                }
            }
        }
    }
    let naive = build(&s, "naive;count=off");
    let mut hits = 0;
    let mut wrong = Vec::new();
    for name in ["embree", "embree:geometry=user"] {
        let a = build(&s, name);
        for (i, r) in rays.iter().enumerate() {
            let want = naive.closest(r).unwrap();
            hits += want.is_some() as usize;
            let got = a.closest(r).unwrap();
            let same = match (got, want) {
                (None, None) => true,
                (Some(g), Some(w)) => (g.t - w.t).abs() <= 1e-4 * g.t.abs().max(w.t.abs()),
                _ => false,
            };
            let occluded = a.occluded(r).unwrap();
            if !same || occluded != want.is_some() {
                wrong.push(format!(
                    "[{name}] ray {i} {r:?}: {got:?} (occluded {occluded}), naive {want:?}"
                ));
            }
        }
    }
    // Counted once for each of the two RSAs.
    assert!(
        hits > rays.len(),
        "naive hit {} of {}",
        hits / 2,
        rays.len()
    );
    assert!(
        wrong.is_empty(),
        "{} wrong answers, among them:\n{}",
        wrong.len(),
        wrong[..wrong.len().min(12)].join("\n")
    );
}

/// Embree called as C calls it (the bench's straight row): a ray Embree
/// takes as it is gets, through `closest_as_is` and `occluded_as_is`,
/// the answers of the checked calls bit for bit; a ray that starts
/// behind its origin is not taken as it is.
#[test]
fn embree_as_is_answers_as_the_checked_calls() {
    use rsa::accel::embree::{Embree, Geometry};
    if !embree_install::require("embree_as_is_answers_as_the_checked_calls") {
        return;
    }
    let mut scene = Scene::new();
    let mut rng = common::Rng(11);
    for i in 0..400 {
        let c = rng.v_in(0.0, 10.0);
        if i % 3 == 0 {
            scene.add_spheres(&[[c.x, c.y, c.z, 0.3]]).unwrap();
        } else {
            let p = [c, c + rng.v_in(-1.0, 1.0), c + rng.v_in(-1.0, 1.0)].map(|v| v.to_array());
            scene.add_triangles(&p, &[[0, 1, 2]]).unwrap();
        }
    }
    let e = Embree::new(&scene, Geometry::Native, &Default::default()).unwrap();
    let s = e.embree_scene();
    let mut hits = 0;
    for i in 0..5000 {
        let ray = Ray::new(
            rng.v_in(-2.0, 12.0),
            rng.v_in(-1.0, 1.0),
            0.0,
            if i % 2 == 0 { f32::INFINITY } else { 5.0 },
        );
        assert!(s.takes_as_is(&ray), "ray {i}");
        let (a, b) = (s.closest_as_is(&ray), s.closest(&ray));
        assert_eq!(
            a.map(|h| (h.id, h.t.to_bits(), h.u.to_bits(), h.v.to_bits())),
            b.map(|h| (h.id, h.t.to_bits(), h.u.to_bits(), h.v.to_bits())),
            "ray {i}"
        );
        assert_eq!(s.occluded_as_is(&ray), s.occluded(&ray), "ray {i}");
        hits += a.is_some() as usize;
    }
    assert!(hits > 500, "{hits}");
    let behind = Ray::new(Vec3::ZERO, Vec3::X, -1.0, f32::INFINITY);
    assert!(!s.takes_as_is(&behind));
}
