//! The whole Embree 3 export surface of `librsa_embree3.so`: every `rtc*`
//! function of the real `libembree3.so.3` is defined; the packet and
//! stream forms answer exactly as `rtcIntersect1` / `rtcOccluded1` (and as
//! stock Embree does), and are forwarded and counted in passthrough mode;
//! buffer objects; unsupported functions name themselves through the error
//! callback and `rtcGetDeviceError`. The C programs are in `tests/c`.

mod shim;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use shim::{compile, compile_with, require, run, text, work, ACCELS};

/// The `rtc*` functions a shared library defines (`nm -D`).
fn defined(lib: &Path) -> BTreeSet<String> {
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(lib)
        .output()
        .unwrap_or_else(|e| panic!("nm {}: {e}", lib.display()));
    assert!(out.status.success(), "nm -D {}", lib.display());
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            let mut f = l.split_whitespace();
            let (_, kind, name) = (f.next()?, f.next()?, f.next()?);
            (kind == "T" && name.starts_with("rtc")).then(|| name.to_string())
        })
        .collect()
}

/// The real `libembree3.so.3`, where the linker finds it.
fn real_embree() -> PathBuf {
    let out = Command::new("gcc")
        .arg("-print-file-name=libembree3.so.3")
        .output()
        .unwrap();
    let p = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    assert!(p.is_absolute(), "gcc does not find libembree3.so.3");
    p.canonicalize().unwrap()
}

#[test]
fn every_rtc_function_of_libembree3_is_exported() {
    if !require("every_rtc_function_of_libembree3_is_exported") {
        return;
    }
    let real = defined(&real_embree());
    let ours = defined(&shim::shim());
    assert!(
        real.contains("rtcIntersect1") && real.contains("rtcNewDevice"),
        "no rtc* functions read from {}",
        real_embree().display()
    );
    let missing: Vec<&String> = real.difference(&ours).collect();
    assert!(
        missing.is_empty(),
        "librsa_embree3.so lacks {} of the {} rtc* functions of libembree3: {missing:?}",
        missing.len(),
        real.len()
    );
    println!("all {} rtc* functions of libembree3 exported", real.len());
}

/// One ray's reference answer: (geomID, primID, t) or None for a miss, and
/// whether it is occluded.
type Answer = (Option<(u32, u32, f64)>, bool);

fn answers(out: &str) -> BTreeMap<u32, Answer> {
    let mut m = BTreeMap::new();
    for l in out.lines().filter(|l| l.starts_with("ray ")) {
        let f: Vec<&str> = l.split_whitespace().collect();
        let i: u32 = f[1].parse().unwrap();
        let occluded = f.last().unwrap().ends_with("=1");
        let hit = (f[2] == "hit").then(|| {
            (
                f[3][1..].parse().unwrap(),
                f[4][1..].parse().unwrap(),
                f[5][2..].parse().unwrap(),
            )
        });
        m.insert(i, (hit, occluded));
    }
    m
}

#[test]
fn packets_and_streams_answer_as_rtc_intersect1_and_as_stock_embree() {
    let test = "packets_and_streams_answer_as_rtc_intersect1_and_as_stock_embree";
    if !require(test) {
        return;
    }
    let dir = work("packets");
    let exe = compile(&dir, "packets.c");
    let stock = text(&run(&dir, &exe, None, &[]));
    let reference = answers(&stock);
    assert!(reference.len() >= 1000, "{stock}");
    let hits = reference.values().filter(|a| a.0.is_some()).count();
    assert!(
        hits > reference.len() / 4 && hits < reference.len() * 3 / 4,
        "a scene that some rays miss: {hits} hits"
    );
    for accel in ACCELS {
        let ours = text(&run(&dir, &exe, Some(accel), &[]));
        // Every form agrees with rtcIntersect1 / rtcOccluded1 bit for bit,
        // and no invalid lane is touched.
        let forms: Vec<&str> = ours.lines().filter(|l| l.contains("differ")).collect();
        assert_eq!(forms.len(), 22, "RSA_ACCEL={accel}: {ours}");
        for l in &forms {
            let counts = l.rsplit(": ").next().unwrap();
            let nonzero = counts
                .split_whitespace()
                .filter_map(|w| w.parse::<u64>().ok())
                .any(|n| n != 0);
            assert!(!nonzero, "RSA_ACCEL={accel}: {l}");
        }
        assert!(ours.contains("device error 0"), "RSA_ACCEL={accel}: {ours}");
        // And rtcIntersect1 agrees with stock Embree: the same hits, t
        // within 1e-5 relative, another primitive only at the same t (a
        // tie).
        let mine = answers(&ours);
        assert_eq!(mine.len(), reference.len());
        let mut worst: f64 = 0.0;
        for ((i, a), b) in reference.iter().zip(mine.values()) {
            assert_eq!(a.1, b.1, "RSA_ACCEL={accel}: ray {i} occlusion");
            match (a.0, b.0) {
                (None, None) => {}
                (Some((g, p, t)), Some((g2, p2, t2))) => {
                    let rel = (t - t2).abs() / t.abs().max(1e-30);
                    worst = worst.max(rel);
                    assert!(rel <= 1e-5, "RSA_ACCEL={accel}: ray {i}: t {t} vs {t2}");
                    if (g, p) != (g2, p2) {
                        println!(
                            "RSA_ACCEL={accel}: ray {i}: a tie at t={t}: g{g} p{p} vs g{g2} p{p2}"
                        );
                    }
                }
                (x, y) => panic!("RSA_ACCEL={accel}: ray {i}: {x:?} under Embree, {y:?} here"),
            }
        }
        println!("RSA_ACCEL={accel}: {} rays, {hits} hits as under stock Embree, worst relative t difference {worst:.2e}", reference.len());
    }
}

#[test]
fn passthrough_forwards_the_packets_and_streams_and_counts_their_lanes() {
    let test = "passthrough_forwards_the_packets_and_streams_and_counts_their_lanes";
    if !require(test) {
        return;
    }
    let dir = work("packets-passthrough");
    let exe = compile(&dir, "packets.c");
    let stock = text(&run(&dir, &exe, None, &[]));
    let report = dir.join("report.json");
    let ours = text(&run(
        &dir,
        &exe,
        Some("embree"),
        &[("RSA_REPORT", report.to_str().unwrap())],
    ));
    assert_eq!(ours, stock, "passthrough answers as Embree itself");
    // "queries closest Q hits H any A hits B": what the program asked for
    // and saw.
    let line = stock.lines().find(|l| l.starts_with("queries ")).unwrap();
    let n: Vec<u64> = line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let q = &r["queries"];
    assert_eq!(q["closest"]["queries"], n[0], "{r}");
    assert_eq!(q["closest"]["hits"], n[1], "{r}");
    assert_eq!(q["any"]["queries"], n[2], "{r}");
    assert_eq!(q["any"]["hits"], n[3], "{r}");
    println!("passthrough counted {line}");

    // Record and replay go lane by lane through the one-ray path: the
    // replay (no Embree query) gives the program what the record run gave.
    let trace = dir.join("packets.rsat");
    let env = |mode: &'static str, report: &Path| {
        vec![
            ("RSA_MODE", mode.to_string()),
            ("RSA_TRACE", trace.to_str().unwrap().to_string()),
            ("RSA_REPORT", report.to_str().unwrap().to_string()),
        ]
    };
    let rec_report = dir.join("record.json");
    let rep_report = dir.join("replay.json");
    let with = |mode, report: &Path| {
        let e = env(mode, report);
        let e: Vec<(&str, &str)> = e.iter().map(|(k, v)| (*k, v.as_str())).collect();
        text(&run(&dir, &exe, Some("embree"), &e))
    };
    let recorded = with("record", &rec_report);
    let replayed = with("replay", &rep_report);
    assert_eq!(replayed, recorded, "the replay answers as the record run");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&rep_report).unwrap()).unwrap();
    assert_eq!(r["valid"], true, "{r}");
    assert_eq!(r["embree_query_calls"], 0, "{r}");
    assert_eq!(r["n_rays"], n[0] + n[2], "{r}");
}

/// "queries closest Q hits H any A hits B" of a test program's output.
fn counted(out: &str) -> Vec<u64> {
    let line = out.lines().find(|l| l.starts_with("queries ")).unwrap();
    line.split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect()
}

#[test]
fn passthrough_counts_every_threads_queries_nested_ones_and_those_of_threads_gone_or_alive_at_exit()
{
    let test = "passthrough_counts_every_threads_queries_nested_ones_and_those_of_threads_gone_or_alive_at_exit";
    if !require(test) {
        return;
    }
    let dir = work("threads");
    let exe = compile_with(&dir, "threads.c", &["-pthread"], "threads");
    let stock = text(&run(&dir, &exe, None, &[]));
    let n = counted(&stock);
    assert!(n[0] > 60_000 && n[2] > 60_000, "{stock}");
    assert!(
        n[1] > 1000 && n[3] > 1000 && n[1] < n[0] && n[3] < n[2],
        "{stock}"
    );
    let nested = n[4];
    assert!(nested > 10_000, "{stock}");
    // The clock's rate: the default; every call timed (the Rust path
    // only); gaps of 1 to 3 calls (the assembly's countdown at 1 after
    // every other call).
    for rate in [None, Some("1"), Some("2")] {
        let report = dir.join("report.json");
        let mut env = vec![("RSA_REPORT", report.to_str().unwrap())];
        if let Some(r) = rate {
            env.push(("RSA_CLOCK_SAMPLE", r));
        }
        let ours = text(&run(&dir, &exe, Some("embree"), &env));
        assert_eq!(
            ours, stock,
            "rate {rate:?}: passthrough answers as Embree itself"
        );
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let q = &r["queries"];
        assert_eq!(q["closest"]["queries"], n[0], "rate {rate:?}: {r}");
        assert_eq!(q["closest"]["hits"], n[1], "rate {rate:?}: {r}");
        assert_eq!(q["any"]["queries"], n[2], "rate {rate:?}: {r}");
        assert_eq!(q["any"]["hits"], n[3], "rate {rate:?}: {r}");
        assert_eq!(r["embree_query_calls"], n[0] + n[2], "rate {rate:?}: {r}");
        // The nested queries are never timed: their time is inside the
        // queries they are made in.
        assert_eq!(r["t_inside_nested_calls"], nested, "rate {rate:?}: {r}");
        if rate == Some("1") {
            assert_eq!(r["t_inside_timed_queries"], n[0] + n[2] - nested, "{r}");
        }
        let t_inside = r["t_inside"].as_f64().unwrap();
        assert!(t_inside > 0.0, "rate {rate:?}: {r}");
        println!(
            "rate {rate:?}: {} timed queries, t_inside {t_inside:.4} s of T_R {:.4} s",
            r["t_inside_timed_queries"], r["t_r"]
        );
    }
}

#[test]
fn buffer_objects_answer_as_new_geometry_buffers_and_stay_alive_while_used() {
    let test = "buffer_objects_answer_as_new_geometry_buffers_and_stay_alive_while_used";
    if !require(test) {
        return;
    }
    let dir = work("buffers");
    let exe = compile(&dir, "buffers.c");
    let stock = text(&run(&dir, &exe, None, &[]));
    assert!(
        stock.contains("rays answered differently: 0, occlusion: 0"),
        "{stock}"
    );
    // Stock Embree 3.13 accepts a triangle view larger than its buffer
    // (and would read past it); the shim refuses it.
    let without = |s: &str| -> String {
        s.lines()
            .filter(|l| !l.starts_with("view too large") && *l != "error 2")
            .collect::<Vec<_>>()
            .join("\n")
    };
    for accel in ACCELS.iter().copied().chain(["embree"]) {
        let ours = text(&run(&dir, &exe, Some(accel), &[]));
        if accel == "embree" {
            assert_eq!(ours, stock, "passthrough");
            continue;
        }
        assert_eq!(without(&ours), without(&stock), "RSA_ACCEL={accel}");
        assert!(
            ours.contains("error 2\nview too large: error 2\nview that fits: error 0"),
            "RSA_ACCEL={accel}: {ours}"
        );
    }
}

#[test]
fn unsupported_functions_name_themselves_through_the_error_callback() {
    let test = "unsupported_functions_name_themselves_through_the_error_callback";
    if !require(test) {
        return;
    }
    let dir = work("unsupported");
    let exe = compile(&dir, "unsupported.c");
    let out = run(&dir, &exe, Some("bvh"), &[]);
    let t = text(&out);
    for name in [
        "rtcSetGeometryTessellationRate",
        "rtcBuildBVH",
        "rtcPointQuery",
        "rtcCollide",
        "rtcSetGeometryUserPrimitiveCount",
    ] {
        let said = t
            .lines()
            .find(|l| l.starts_with(&format!("error 3: {name}: ")))
            .unwrap_or_else(|| panic!("no error callback naming {name}: {t}"));
        assert!(said.contains("not supported"), "{said}");
        assert!(
            t.contains(&format!("after {name}: device error 3, thread error 0")),
            "rtcGetDeviceError after {name}: {t}"
        );
    }
    // rtcInterpolateN is Embree's, on a real copy of the geometry: P at
    // (u, v) = (0.25, 0.25) of (-1, -1, 0), (1, -1, 0), (0, 1, 0).
    assert!(t.contains("rtcInterpolateN P -0.250 -0.500 0.000"), "{t}");
    assert!(t.contains("after rtcInterpolateN: device error 0"), "{t}");
    // A BVH object is made (so that rtcBuildBVH can report to its device).
    assert!(t.contains("after rtcNewBVH: device error 0"), "{t}");
    assert!(t.contains("rtcBuildBVH returned NULL"), "{t}");
    // Without a handle of this library's the error is the thread's, and
    // the message goes to stderr.
    assert!(
        t.contains("after rtcFilterIntersection: device error 0, thread error 3"),
        "{t}"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("rtcFilterIntersection is not supported"),
        "{err}"
    );
    assert!(t.contains("still answering: geomID 0 t=1.000"), "{t}");
}

/// Scenes with what swap mode lacks (sphere points, an instance, motion
/// blur, a user geometry beside points that calls `rtcFilterIntersection`
/// into a geometry filter) go whole to Embree and answer as under stock
/// Embree, beside a native triangle scene; each reason is told once on
/// stderr and the report lists every such scene with its queries. With
/// the fallback off they are errors that name themselves.
#[test]
fn scenes_swap_mode_lacks_go_whole_to_embree_and_answer_as_under_it() {
    let test = "scenes_swap_mode_lacks_go_whole_to_embree_and_answer_as_under_it";
    if !require(test) {
        return;
    }
    let dir = work("forwarded");
    let exe = compile(&dir, "forwarded.c");
    let stock = text(&run(&dir, &exe, None, &[]));
    assert!(
        stock.contains("instance (10, 0) t=0: geomID 0 primID 0 instID 3 t 5.0000"),
        "{stock}"
    );
    assert!(
        stock.contains("motion blur (4, 0) t=1: geomID 0"),
        "{stock}"
    );
    assert!(stock.contains("filter calls 2"), "{stock}");
    assert!(
        stock.contains("robust 1e15 (0, 0) t=0: geomID 0"),
        "{stock}"
    );
    assert!(!stock.lines().any(|l| l.starts_with("error")), "{stock}");
    for accel in ACCELS {
        let report = dir.join(format!("report-{accel}.json"));
        let out = run(
            &dir,
            &exe,
            Some(accel),
            &[("RSA_REPORT", report.to_str().unwrap())],
        );
        assert_eq!(text(&out), stock, "RSA_ACCEL={accel}");
        let err = String::from_utf8_lossy(&out.stderr);
        for what in [
            "RTC_GEOMETRY_TYPE_SPHERE_POINT",
            "motion blur (2 time steps)",
        ] {
            let told = err
                .lines()
                .filter(|l| l.contains(&format!("does not implement {what}:")))
                .count();
            assert_eq!(told, 1, "RSA_ACCEL={accel}: told once: {err}");
        }
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let listed = json["forwarded_scenes"].as_array().unwrap();
        let scenes: Vec<(u64, u64)> = listed
            .iter()
            .map(|e| (e["scene"].as_u64().unwrap(), e["queries"].as_u64().unwrap()))
            .collect();
        // Scenes 2 to 5 in the order the program makes them; two queries
        // (intersect and occluded) per ray shot.
        assert_eq!(
            scenes,
            // Scene 6: robust triangles of size 1e15, beyond librsa's
            // watertight test in single precision.
            [(2, 6), (3, 6), (4, 8), (5, 8), (6, 2)],
            "RSA_ACCEL={accel}: {json}"
        );
        assert!(
            listed[2]["why"].as_str().unwrap().contains("motion blur"),
            "{json}"
        );
    }
    let off = text(&run(
        &dir,
        &exe,
        Some("bvh"),
        &[("RSA_EMBREE_FORWARD", "off")],
    ));
    assert!(
        off.contains(
            "RTC_GEOMETRY_TYPE_SPHERE_POINT) is not implemented by rsa_embree3 in swap mode"
        ),
        "{off}"
    );
    assert!(off.contains("after points: device error 3"), "{off}");
    assert!(
        off.contains("triangles again (0, 0) t=0: geomID 0"),
        "{off}"
    );
}

/// The `embree_verify` tests (Debian's `embree-tools`) of triangles and
/// quads, through every query form (1, 4, 8, 16, 1M, 1Mp, NM with N = 1,
/// 3, 4, 8, 16, Np), filters, inactive rays, ray alignment, buffer
/// strides, bounds and interpolation; the ids of geometries attached,
/// detached, enabled, disabled and deleted; and, through the fallback to
/// Embree, the same tests of grids, subdivision surfaces, curves, points
/// and motion blur, and the regression scenes that mix them all. The
/// selection's regular expressions are `embree_verify`'s own (whole names,
/// no groups; one `--run` each). The SSE2 variants run on any x86-64;
/// under the shim the ISA changes nothing. Left out for the time they
/// take (they pass; the script runs them): `watertight_*`, the other
/// `regression_*` scenes and the ray alignment of curves and points; `ray_masks` fails under stock Debian
/// Embree too (built without ray masks); and `geometry_state_tests` and
/// `scene_modified_geometry_tests` call methods of Embree's internal C++
/// objects through the handles (`embree_verify` is built with Embree's
/// kernel headers), which no other library's handles can stand in for.
/// `scripts/embree_verify_families.py` runs every family, one by one.
const VERIFY: [&str; 18] = [
    r"SSE2\.triangle_hit\..*",
    r"SSE2\.quad_hit\..*",
    r"SSE2\.inactive_rays\..*",
    r"SSE2\.intersection_filter\..*",
    r"SSE2\.buffer_stride\..*",
    r"SSE2\.ray_alignment_test\..*triangles",
    r"SSE2\.ray_alignment_test\..*quads",
    r"SSE2\.ray_alignment_test\..*grids",
    r"SSE2\.get_bounds\..*",
    r"SSE2\.get_linear_bounds\..*",
    r"SSE2\.empty_scene\..*",
    r"SSE2\.empty_geometry\..*",
    r"SSE2\.interpolate\..*",
    r"SSE2\.user_geometry_id\..*",
    r"SSE2\.enable_disable_geometry\..*",
    r"SSE2\.disable_detach_geometry\..*",
    r"SSE2\.new_delete_geometry\..*",
    r"SSE2\.regression_static",
];

/// (passed, failed) of one `embree_verify` run.
fn verify(dir: &Path, accel: Option<&str>) -> (u64, u64) {
    let mut c = Command::new("embree_verify");
    c.arg("--no-colors")
        .current_dir(dir)
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT");
    for r in VERIFY {
        c.args(["--run", r]);
    }
    if let Some(a) = accel {
        c.env("LD_PRELOAD", shim::shim()).env("RSA_ACCEL", a);
    }
    let out = c.output().expect("embree_verify");
    let t = text(&out);
    let count = |what: &str| -> u64 {
        t.lines()
            .find_map(|l| l.trim().strip_prefix(what))
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or_else(|| panic!("no '{what}' in embree_verify's output under {accel:?}: {t}"))
    };
    (count("Tests passed:"), count("Tests failed:"))
}

#[test]
fn embree_verify_passes_its_tests_under_the_shim_natively_or_through_embree() {
    let test = "embree_verify_passes_its_tests_under_the_shim_natively_or_through_embree";
    if !require(test) {
        return;
    }
    let dir = work("embree_verify");
    let (stock, stock_failed) = verify(&dir, None);
    assert!(
        stock > 1000 && stock_failed == 0,
        "stock Embree: {stock} passed, {stock_failed} failed"
    );
    for accel in ["bvh", "kdtree", "grid"] {
        let (passed, failed) = verify(&dir, Some(accel));
        println!(
            "embree_verify RSA_ACCEL={accel}: {passed} passed, {failed} failed (stock: {stock})"
        );
        assert_eq!((passed, failed), (stock, 0), "RSA_ACCEL={accel}");
    }
}

/// A program linked with `-z now` (every import bound at start, as the
/// `BIND_NOW` clients of CLIENTS.md are) runs with the shim standing in
/// for `libembree3.so.3` through `LD_LIBRARY_PATH`, no real Embree loaded.
#[test]
fn a_bind_now_program_runs_on_the_shim_in_place_of_libembree3() {
    let test = "a_bind_now_program_runs_on_the_shim_in_place_of_libembree3";
    if !require(test) {
        return;
    }
    let dir = work("bind-now");
    let lib = dir.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    let link = lib.join("libembree3.so.3");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(shim::shim(), &link).unwrap();
    let exe = compile_with(&dir, "packets.c", &["-Wl,-z,now"], "packets-now");
    let stock = text(&run(&dir, &exe, None, &[]));
    let out = Command::new(&exe)
        .current_dir(&dir)
        .env("LD_LIBRARY_PATH", &lib)
        .env("LD_BIND_NOW", "1")
        .env("RSA_ACCEL", "bvh")
        .env_remove("LD_PRELOAD")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ours = text(&out);
    // The shim answered (every form agrees with rtcIntersect1 bit for bit,
    // which stock Embree's own kernels do not quite), with the same hits.
    let hits = |s: &str| answers(s).values().filter(|a| a.0.is_some()).count();
    assert!(ours.contains("rtcIntersect4: 0 lanes differ"), "{ours}");
    assert_eq!(hits(&ours), hits(&stock));
}

/// The `intersection_filter` tutorial (filter functions written for any
/// N, on a ray structure extended by the application, in normal and
/// stream mode) renders as under stock Embree.
#[test]
fn the_intersection_filter_tutorial_renders_as_under_stock_embree() {
    let test = "the_intersection_filter_tutorial_renders_as_under_stock_embree";
    if !require(test) {
        return;
    }
    let dir = work("intersection_filter");
    for mode in ["normal", "stream"] {
        shim::same_images_in(
            test,
            &dir,
            &dir,
            "intersection_filter",
            &["--mode", mode, "--size", "128", "128"],
            &["bvh", "kdtree"],
            &[],
        );
    }
}

/// Empty geometries (committed without buffers, or with zero items),
/// geometries disabled and enabled (effective at the scene's next commit),
/// detached, released while attached and replaced: the same answers,
/// errors and ids as under stock Embree, in swap mode and in passthrough
/// mode, whose tracking of geometries ends empty when every geometry of
/// the 20000 made has been deleted.
#[test]
fn geometries_are_empty_disabled_detached_and_deleted_as_in_embree() {
    let test = "geometries_are_empty_disabled_detached_and_deleted_as_in_embree";
    if !require(test) {
        return;
    }
    let dir = work("geometries");
    let exe = compile(&dir, "geometries.c");
    let churn = shim::run_program(&dir, &exe, &["churn"], None, &[]);
    let stock = text(&churn);
    assert!(
        stock.contains("a detached twice: device error 3"),
        "{stock}"
    );
    assert!(stock.contains("c: geomID 5 primID 0"), "{stock}");
    for accel in ACCELS {
        let args: &[&str] = if accel == "naive" { &[] } else { &["churn"] };
        let ours = text(&shim::run_program(&dir, &exe, args, Some(accel), &[]));
        let want: String = if args.is_empty() {
            stock
                .lines()
                .take_while(|l| !l.starts_with("after churn"))
                .map(|l| format!("{l}\n"))
                .collect()
        } else {
            stock.clone()
        };
        assert_eq!(ours, want, "RSA_ACCEL={accel}");
    }
    let report = dir.join("report.json");
    let trace = dir.join("geometries.rsat");
    let ours = text(&shim::run_program(
        &dir,
        &exe,
        &["churn"],
        Some("embree"),
        &[
            ("RSA_MODE", "record"),
            ("RSA_TRACE", trace.to_str().unwrap()),
            ("RSA_REPORT", report.to_str().unwrap()),
        ],
    ));
    assert_eq!(ours, stock, "passthrough");
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["geometries_tracked_at_exit"], 0, "{r:#}");
    assert_eq!(r["scene_tables_at_exit"], 0, "{r:#}");
}

/// A user geometry (spheres, beside a triangle) with Embree's callbacks:
/// the bounds callback's boxes, the intersect callback writing the hit,
/// the occluded callback blocking, both through `rtcFilterIntersection` /
/// `rtcFilterOcclusion` and the geometry's filter: the same answers as
/// under stock Embree with every accel, and in passthrough mode.
#[test]
fn user_geometries_answer_through_their_callbacks_as_under_stock_embree() {
    let test = "user_geometries_answer_through_their_callbacks_as_under_stock_embree";
    if !require(test) {
        return;
    }
    let dir = work("user");
    let exe = compile(&dir, "user.c");
    let stock = text(&run(&dir, &exe, None, &[]));
    assert!(stock.contains("geomID 0 primID 2"), "{stock}");
    assert!(
        stock.contains("filter called: yes, device error 0"),
        "{stock}"
    );
    for accel in ACCELS.iter().copied().chain(["embree"]) {
        let ours = text(&run(&dir, &exe, Some(accel), &[]));
        assert_eq!(ours, stock, "RSA_ACCEL={accel}");
    }
}

/// The `user_geometry` tutorial (spheres as user primitives, and user
/// instances whose callbacks query other scenes with the instance's id in
/// the context, shadows through occluded callbacks) renders the image of
/// stock Embree, byte for byte. (Its answer logs are not compared: the
/// instances' callbacks are queries themselves, whose rays depend on the
/// order in which the accel reaches the instances.)
#[test]
fn the_user_geometry_tutorial_renders_as_under_stock_embree() {
    let test = "the_user_geometry_tutorial_renders_as_under_stock_embree";
    if !require(test) {
        return;
    }
    let dir = work("user_geometry");
    let render = |name: &str, accel: Option<&str>| {
        let image = dir.join(format!("user_geometry-{name}.ppm"));
        let args = ["--size", "128", "128", "-o", image.to_str().unwrap()];
        shim::run_program(&dir, "user_geometry", &args, accel, &[]);
        std::fs::read(&image).unwrap()
    };
    let stock = render("stock", None);
    for accel in ["bvh", "kdtree", "grid"] {
        assert!(render(accel, Some(accel)) == stock, "RSA_ACCEL={accel}");
    }
}

/// C++ exceptions thrown from filter functions (`tests/c/exceptions.cpp`:
/// a `std::runtime_error`, a `std::bad_alloc`, an `int`): stock Embree
/// catches them in the query function, reports them to the error callback
/// (`RTC_ERROR_UNKNOWN` with the message, `RTC_ERROR_OUT_OF_MEMORY`) and
/// returns; so does the shim, in swap mode and in passthrough, and the
/// program runs on to its end with the same output.
#[test]
fn exceptions_from_callbacks_are_reported_as_embree_reports_them() {
    let test = "exceptions_from_callbacks_are_reported_as_embree_reports_them";
    if !require(test) {
        return;
    }
    let dir = work("exceptions");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c/exceptions.cpp");
    let exe = dir.join("exceptions");
    let st = Command::new("g++")
        .args(["-O1", "-std=c++17"])
        .arg(&src)
        .arg("-o")
        .arg(&exe)
        .arg("-lembree3")
        .status()
        .unwrap();
    assert!(st.success(), "g++ {}", src.display());
    let stock = text(&run(&dir, &exe, None, &[]));
    assert!(
        stock.contains("query 1: errors 1, code 1, says 'filter says no': yes"),
        "{stock}"
    );
    assert!(stock.ends_with("survived\n"), "{stock}");
    for accel in ACCELS.iter().copied().chain(["embree"]) {
        let ours = text(&run(&dir, &exe, Some(accel), &[]));
        assert_eq!(ours, stock, "RSA_ACCEL={accel}");
    }
}
