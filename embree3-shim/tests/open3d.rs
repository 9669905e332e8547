//! Debian's Open3D 0.16 (`python3-open3d`, its `RaycastingScene` over
//! Embree 3) under the shim. `tests/open3d_rays.py` builds four scenes
//! (sphere, torus, a soup of random triangles, a torus and a sphere as two
//! geometries) and writes what `cast_rays`, `test_occlusions` and
//! `count_intersections` answer for camera and random rays.
//!
//! Open3D sends every ray with mask 0 and this Embree has ray masks
//! compiled in, so stock Open3D hits nothing: the first test shows it, and
//! that the shim reproduces it unless told `RSA_EMBREE_MASKS=ignore`. The
//! reference "real Embree when masks are not in the way" is passthrough
//! with masks ignored (every ray forwarded with mask 0xFFFFFFFF); every
//! librsa accel in swap mode with masks ignored must answer as it does.
//!
//! Needs `/usr/bin/python3` with Open3D: `apt-get install -y
//! python3-open3d` when missing and root, else the tests print `SKIPPED:`
//! (and fail in CI).

mod shim;

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use shim::{apt, shim, ACCELS};

const PYTHON: &str = "/usr/bin/python3";
const INVALID: u32 = u32::MAX;

/// t_hit agreement, relative (the issue's bound).
const T_REL: f32 = 1e-4;
/// The fraction of rays (per scene and ray set) allowed to differ at ties
/// and grazing hits, and the same for occlusion and counts.
const EDGE_FRACTION: f64 = 0.001;
/// A hit within this barycentric distance of a triangle edge "grazes" it.
const EDGE_UV: f32 = 1e-4;
/// Barycentric agreement at normal incidence. Embree's Moeller test and
/// librsa's watertight one round differently; the error of (u, v) grows
/// as the triangle gets thinner (measured up to 2.4e-5 on the sphere's
/// slivers at its pole) and as 1/cos of the ray's angle to the normal
/// (2.4e-4 at cos 0.006), so the bound is this over max(cos, 0.01).
const UV_AT_NORMAL: f32 = 1e-4;
/// Unit normals of the same triangle.
const NORMAL_ABS: f32 = 1e-4;

fn have_open3d() -> bool {
    Command::new(PYTHON)
        .args(["-c", "import open3d"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn require(test: &str) -> bool {
    match apt::ensure_files(have_open3d, "python3-open3d") {
        Ok(()) => true,
        Err(e) if std::env::var_os("CI").is_some() => {
            panic!("{test}: Open3D (python3-open3d) is required in CI: {e}")
        }
        Err(e) => {
            eprintln!("SKIPPED: {test}: Open3D for {PYTHON} (python3-open3d): {e}");
            false
        }
    }
}

enum Data {
    F32(Vec<f32>),
    U32(Vec<u32>),
    I32(Vec<i32>),
    Bool(Vec<bool>),
}

struct SceneOut {
    name: String,
    arrays: HashMap<String, Data>,
}

impl SceneOut {
    fn get(&self, key: &str) -> &Data {
        self.arrays
            .get(key)
            .unwrap_or_else(|| panic!("{}: no array {key}", self.name))
    }
    fn f32s(&self, key: &str) -> &[f32] {
        match self.get(key) {
            Data::F32(v) => v,
            _ => panic!("{}: {key} is not float32", self.name),
        }
    }
    fn u32s(&self, key: &str) -> &[u32] {
        match self.get(key) {
            Data::U32(v) => v,
            _ => panic!("{}: {key} is not uint32", self.name),
        }
    }
    fn i32s(&self, key: &str) -> &[i32] {
        match self.get(key) {
            Data::I32(v) => v,
            _ => panic!("{}: {key} is not int32", self.name),
        }
    }
    fn bools(&self, key: &str) -> &[bool] {
        match self.get(key) {
            Data::Bool(v) => v,
            _ => panic!("{}: {key} is not bool", self.name),
        }
    }
}

/// The arrays the script wrote (`results.json` and raw little-endian
/// files).
fn load(dir: &Path) -> Vec<SceneOut> {
    let manifest = dir.join("results.json");
    let m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&manifest)
            .unwrap_or_else(|e| panic!("{}: {e}", manifest.display())),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", manifest.display()));
    let mut scenes = Vec::new();
    for s in m["scenes"].as_array().expect("scenes") {
        let name = s["name"].as_str().expect("name").to_string();
        let mut arrays = HashMap::new();
        for (key, a) in s["arrays"].as_object().expect("arrays") {
            let file = dir.join(a["file"].as_str().expect("file"));
            let bytes = std::fs::read(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let n: usize = a["shape"]
                .as_array()
                .expect("shape")
                .iter()
                .map(|d| d.as_u64().expect("dimension") as usize)
                .product();
            let dtype = a["dtype"].as_str().expect("dtype");
            let width = if dtype == "|b1" { 1 } else { 4 };
            assert_eq!(bytes.len(), n * width, "{}: size", file.display());
            let words = || {
                bytes
                    .chunks_exact(4)
                    .map(|c| [c[0], c[1], c[2], c[3]])
                    .collect::<Vec<_>>()
            };
            let data = match dtype {
                "<f4" => Data::F32(words().into_iter().map(f32::from_le_bytes).collect()),
                "<u4" => Data::U32(words().into_iter().map(u32::from_le_bytes).collect()),
                "<i4" => Data::I32(words().into_iter().map(i32::from_le_bytes).collect()),
                "|b1" => Data::Bool(bytes.iter().map(|&b| b != 0).collect()),
                _ => panic!("{}: unexpected dtype {dtype}", file.display()),
            };
            arrays.insert(key.clone(), data);
        }
        scenes.push(SceneOut { name, arrays });
    }
    assert!(!scenes.is_empty(), "{}: no scenes", manifest.display());
    scenes
}

/// Runs the script into a directory of its own, under the shim with
/// `RSA_ACCEL=accel` when given, and loads what it wrote.
fn shoot(label: &str, accel: Option<&str>, masks_ignored: bool) -> Vec<SceneOut> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("embree3-shim/open3d")
        .join(label);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/open3d_rays.py");
    let mut c = Command::new(PYTHON);
    c.arg(&script)
        .arg(&dir)
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT")
        .env_remove("RSA_EMBREE_MASKS");
    if let Some(a) = accel {
        c.env("LD_PRELOAD", shim()).env("RSA_ACCEL", a);
    }
    if masks_ignored {
        c.env("RSA_EMBREE_MASKS", "ignore");
    }
    let start = Instant::now();
    let out = c.output().unwrap_or_else(|e| panic!("{PYTHON}: {e}"));
    assert!(
        out.status.success(),
        "{label}: {PYTHON} {} failed: {}\n{}",
        script.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{label}: {:.1} s", start.elapsed().as_secs_f64());
    load(&dir)
}

fn rel(a: f32, b: f32) -> f32 {
    (a - b).abs() / a.abs().max(f32::MIN_POSITIVE)
}

/// The smallest barycentric coordinate: 0 on an edge.
fn edge_distance(uv: &[f32]) -> f32 {
    uv[0].min(uv[1]).min(1.0 - uv[0] - uv[1])
}

/// How one set of `cast_rays` answers compares with the reference's.
#[derive(Default)]
struct Tally {
    rays: usize,
    hits: usize,
    /// Same geometry and primitive, t, u, v and normal within bounds.
    same: usize,
    /// Different ids, t within T_REL (shared edges, coplanar overlaps).
    ties: usize,
    /// A hit on one side only, or a nearer one, within EDGE_UV of an edge.
    grazes: usize,
    worst_t: f32,
    worst_uv: f32,
    /// Anything else: none allowed.
    wrong: usize,
    examples: Vec<String>,
}

fn compare_cast(reference: &SceneOut, ours: &SceneOut, kind: &str) -> Tally {
    let key = |k: &str| format!("{kind}.{k}");
    let (t0, t1) = (reference.f32s(&key("t_hit")), ours.f32s(&key("t_hit")));
    let (g0, g1) = (
        reference.u32s(&key("geometry_ids")),
        ours.u32s(&key("geometry_ids")),
    );
    let (p0, p1) = (
        reference.u32s(&key("primitive_ids")),
        ours.u32s(&key("primitive_ids")),
    );
    let (uv0, uv1) = (
        reference.f32s(&key("primitive_uvs")),
        ours.f32s(&key("primitive_uvs")),
    );
    let (n0, n1) = (
        reference.f32s(&key("primitive_normals")),
        ours.f32s(&key("primitive_normals")),
    );
    let rays = reference.f32s(&key("rays"));
    assert_eq!(t0.len(), t1.len(), "{kind}: ray counts");
    let mut tally = Tally {
        rays: t0.len(),
        ..Tally::default()
    };
    for i in 0..t0.len() {
        let (hit0, hit1) = (g0[i] != INVALID, g1[i] != INVALID);
        tally.hits += hit0 as usize;
        let wrong = |tally: &mut Tally, what: String| {
            tally.wrong += 1;
            if tally.examples.len() < 10 {
                tally.examples.push(format!(
                    "{kind} ray {i} {:?}: {what} (reference geom {} prim {} t {}; ours geom {} prim {} t {})",
                    &rays[6 * i..6 * i + 6],
                    g0[i] as i64,
                    p0[i] as i64,
                    t0[i],
                    g1[i] as i64,
                    p1[i] as i64,
                    t1[i]
                ));
            }
        };
        if !hit0 && !hit1 {
            if t0[i].is_finite() || t1[i].is_finite() || p1[i] != INVALID {
                wrong(
                    &mut tally,
                    "a miss with a finite t_hit or a primitive id".into(),
                );
            } else {
                tally.same += 1;
            }
            continue;
        }
        if hit0 && hit1 && g0[i] == g1[i] && p0[i] == p1[i] {
            let dt = rel(t0[i], t1[i]);
            tally.worst_t = tally.worst_t.max(dt);
            let d = &rays[6 * i + 3..6 * i + 6];
            let n = &n0[3 * i..3 * i + 3];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let cos = ((d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) / len).abs();
            let duv = (uv0[2 * i] - uv1[2 * i])
                .abs()
                .max((uv0[2 * i + 1] - uv1[2 * i + 1]).abs());
            let uv_bound = UV_AT_NORMAL / cos.max(0.01);
            tally.worst_uv = tally.worst_uv.max(duv / uv_bound);
            let dn = (0..3)
                .map(|k| (n0[3 * i + k] - n1[3 * i + k]).abs())
                .fold(0.0, f32::max);
            if dt > T_REL {
                wrong(&mut tally, format!("t_hit off by {dt} relative"));
            } else if duv > uv_bound {
                wrong(
                    &mut tally,
                    format!("u, v off by {duv} (bound {uv_bound} at cos {cos})"),
                );
            } else if dn > NORMAL_ABS {
                wrong(&mut tally, format!("normal off by {dn}"));
            } else {
                tally.same += 1;
            }
            continue;
        }
        if hit0 && hit1 && rel(t0[i], t1[i]) <= T_REL {
            tally.ties += 1;
            continue;
        }
        // One side saw a nearer surface (or any) that the other missed: a
        // graze if that hit is at an edge of its triangle.
        let nearer_uv = if t1[i] < t0[i] {
            &uv1[2 * i..2 * i + 2]
        } else {
            &uv0[2 * i..2 * i + 2]
        };
        if edge_distance(nearer_uv) <= EDGE_UV {
            tally.grazes += 1;
        } else {
            wrong(
                &mut tally,
                format!(
                    "a different hit, {} from the nearer one's edges",
                    edge_distance(nearer_uv)
                ),
            );
        }
    }
    tally
}

/// Per-ray disagreements of two boolean or count arrays.
fn mismatches<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).filter(|(x, y)| x != y).count()
}

#[test]
fn stock_open3d_hits_nothing_since_it_sends_mask_0_and_so_does_the_shim_unless_told() {
    let test = "stock_open3d_hits_nothing_since_it_sends_mask_0_and_so_does_the_shim_unless_told";
    if !require(test) {
        return;
    }
    for (label, accel) in [
        ("stock", None),
        ("embree-masks", Some("embree")),
        ("bvh-masks", Some("bvh")),
    ] {
        for s in shoot(label, accel, false) {
            for kind in ["camera", "random"] {
                let hits = s
                    .u32s(&format!("{kind}.geometry_ids"))
                    .iter()
                    .filter(|&&g| g != INVALID)
                    .count();
                let finite = s
                    .f32s(&format!("{kind}.t_hit"))
                    .iter()
                    .filter(|t| t.is_finite())
                    .count();
                assert_eq!(
                    (hits, finite),
                    (0, 0),
                    "{label} {} {kind}: Debian's Open3D sends mask 0, which this Embree \
                     (masks compiled in) never hits; if it now hits, the Debian bug that \
                     RSA_EMBREE_MASKS=ignore works around is gone",
                    s.name
                );
            }
            for k in [
                "camera.occluded",
                "random.occluded_0_1",
                "random.occluded_inner",
            ] {
                assert!(
                    s.bools(k).iter().all(|o| !o),
                    "{label} {}: {k} found occlusions with mask 0",
                    s.name
                );
            }
            assert!(
                s.i32s("random.count").iter().all(|&c| c == 0),
                "{label} {}: count_intersections counted hits with mask 0",
                s.name
            );
        }
    }
}

#[test]
fn open3d_with_masks_ignored_answers_under_every_accel_as_real_embree_with_masks_open() {
    let test = "open3d_with_masks_ignored_answers_under_every_accel_as_real_embree_with_masks_open";
    if !require(test) {
        return;
    }
    let reference = shoot("embree-ignore", Some("embree"), true);
    // The reference itself: masks out of the way, Embree hits.
    for s in &reference {
        for kind in ["camera", "random"] {
            let hits = s
                .u32s(&format!("{kind}.geometry_ids"))
                .iter()
                .filter(|&&g| g != INVALID)
                .count();
            assert!(
                hits > 0,
                "passthrough with masks ignored: {} {kind}: no hits",
                s.name
            );
        }
    }
    let mut failures = Vec::new();
    for accel in ACCELS {
        let ours = shoot(&format!("{accel}-ignore"), Some(accel), true);
        assert_eq!(ours.len(), reference.len());
        for (r, o) in reference.iter().zip(&ours) {
            assert_eq!(r.name, o.name);
            for kind in ["camera", "random"] {
                let t = compare_cast(r, o, kind);
                let edge = t.ties + t.grazes;
                println!(
                    "{accel} {} {kind}: {} rays, {} hits: {} same, {} ties, {} grazes, {} wrong; \
                     worst t_hit {:.2e} relative, worst u,v {:.2} of its bound",
                    r.name,
                    t.rays,
                    t.hits,
                    t.same,
                    t.ties,
                    t.grazes,
                    t.wrong,
                    t.worst_t,
                    t.worst_uv
                );
                if t.wrong > 0 || edge as f64 > EDGE_FRACTION * t.rays as f64 {
                    failures.push(format!(
                        "{accel} {} {kind}: {} ties and grazes of {} rays, {} wrong:\n  {}",
                        r.name,
                        edge,
                        t.rays,
                        t.wrong,
                        t.examples.join("\n  ")
                    ));
                }
            }
            for k in [
                "camera.occluded",
                "random.occluded_0_1",
                "random.occluded_inner",
            ] {
                let (a, b) = (r.bools(k), o.bools(k));
                let off = mismatches(a, b);
                println!(
                    "{accel} {} {k}: {} of {} occluded (reference {}), {off} differ",
                    r.name,
                    b.iter().filter(|x| **x).count(),
                    b.len(),
                    a.iter().filter(|x| **x).count()
                );
                if off as f64 > EDGE_FRACTION * a.len() as f64 {
                    failures.push(format!(
                        "{accel} {} {k}: {off} of {} differ",
                        r.name,
                        a.len()
                    ));
                }
            }
            let (a, b) = (r.i32s("random.count"), o.i32s("random.count"));
            let off = mismatches(a, b);
            println!(
                "{accel} {} count_intersections: {} hits (reference {}), {off} rays differ",
                r.name,
                b.iter().sum::<i32>(),
                a.iter().sum::<i32>()
            );
            if off as f64 > EDGE_FRACTION * a.len() as f64 {
                failures.push(format!(
                    "{accel} {} count_intersections: {off} of {} rays differ",
                    r.name,
                    a.len()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Open3D's error callback throws a C++ exception (`open3d::utility::LogError`);
/// through Embree it reaches Python as a `RuntimeError`. The shim's exports
/// are `extern "C-unwind"` and call the callback outside Rust's
/// `catch_unwind`, so an unsupported call (`rtcPointQuery` in swap mode)
/// does the same instead of aborting the process, and the scene still
/// answers afterwards.
#[test]
fn an_exception_from_open3ds_error_callback_reaches_python_through_the_shim() {
    let test = "an_exception_from_open3ds_error_callback_reaches_python_through_the_shim";
    if !require(test) {
        return;
    }
    let script = r#"
import open3d as o3d
m = o3d.t.geometry.TriangleMesh.from_legacy(o3d.geometry.TriangleMesh.create_sphere())
s = o3d.t.geometry.RaycastingScene()
s.add_triangles(m)
try:
    s.compute_distance(o3d.core.Tensor([[0.0, 0.0, 2.0]], dtype=o3d.core.Dtype.Float32))
    print("no exception")
except RuntimeError as e:
    print("caught:", "rtcPointQuery" in str(e))
r = s.cast_rays(o3d.core.Tensor([[0, 0, 3, 0, 0, -1]], dtype=o3d.core.Dtype.Float32))
print("t_hit after: %.4f" % r["t_hit"].numpy()[0])
"#;
    for accel in ["bvh", "kdtree"] {
        let out = Command::new(PYTHON)
            .args(["-c", script])
            .env("LD_PRELOAD", shim())
            .env("RSA_ACCEL", accel)
            .env("RSA_EMBREE_MASKS", "ignore")
            .env_remove("RSA_REPORT")
            .output()
            .unwrap_or_else(|e| panic!("{PYTHON}: {e}"));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{accel}: the process did not survive the exception ({}):\n{stdout}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains("caught: True"), "{accel}: {stdout}");
        // The unit sphere seen from z = 3: the hit is at t = 2 (the
        // tessellated sphere's pole vertex lies on the sphere).
        assert!(stdout.contains("t_hit after: 2.0000"), "{accel}: {stdout}");
    }
}
