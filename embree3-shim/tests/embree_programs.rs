//! The shim against stock Embree: the ABI layouts against the real header,
//! a conformance program (tests/c/conformance.c) and the Debian Embree
//! tutorials (`embree-tools`), each run under stock Embree and under
//! `LD_PRELOAD=librsa_embree3.so` with every librsa accel.
//!
//! Needs gcc, `libembree-dev` and `embree-tools`: installed with
//! `apt-get install -y` when missing and root, else the test prints
//! `SKIPPED:` (and fails in CI).

mod shim;

use std::path::{Path, PathBuf};
use std::process::Command;

use shim::{compile_with, require, run_program as run, same_images_in, work, ACCELS};

fn compile(dir: &Path, source: &str, exe: &str) -> PathBuf {
    compile_with(dir, source, &[], exe)
}

#[test]
fn the_abi_types_match_the_real_header() {
    if !require("the_abi_types_match_the_real_header") {
        return;
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/c/layout.c");
    let out = Command::new("gcc")
        .args(["-std=c11", "-fsyntax-only"])
        .arg(&src)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_conformance_program_answers_as_under_stock_embree() {
    if !require("the_conformance_program_answers_as_under_stock_embree") {
        return;
    }
    let dir = work("conformance");
    let exe = compile(&dir, "conformance.c", "conformance");
    let exe = exe.to_str().unwrap();
    let stock = run(&dir, exe, &[], None, &[]).stdout;
    for accel in ACCELS.iter().copied().chain(["embree"]) {
        let ours = run(&dir, exe, &[], Some(accel), &[]).stdout;
        assert_eq!(
            String::from_utf8_lossy(&ours),
            String::from_utf8_lossy(&stock),
            "RSA_ACCEL={accel}"
        );
    }
    // An unsupported function names itself through the error callback
    // and leaves RTC_ERROR_INVALID_OPERATION.
    let out = run(&dir, exe, &[], Some("bvh"), &[("CONF_UNSUPPORTED", "1")]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("error 3: rtcSetGeometryTransform: rtcSetGeometryTransform is not supported"),
        "{text}"
    );
    assert!(text.contains("after unsupported: device error 3"), "{text}");
}

/// Every program's image under every accel against stock Embree's, by
/// their answers: each run logs its queries (`RSA_EMBREE_ANSWERS`), the
/// stock run in passthrough (whose image must be stock's, bit for bit),
/// and every query whose answer differs must be a ray through a shared
/// edge or vertex or a tie at one distance ([`classify`]); a query
/// that only one run shot must start at a hit point of such a query. A
/// pixel is a function of its queries' answers, so every differing pixel
/// is then accounted for, on any CPU's rounding: the shim tests triangles
/// with Embree's own test, bit for bit (the `moeller` test of the
/// workspace root checks that against Embree), so what differs is what no
/// test can decide: a ray through an edge that two triangles claim at the
/// same distance goes to the one its structure tests first, and Embree's
/// traversal (not robust) sometimes culls a box that such a ray touches
/// only on its boundary, so that the ray leaks through to what lies
/// behind. The pixel figures are printed, not bounded.
fn same_images(test: &str, dir: &Path, program: &str, args: &[&str]) {
    same_images_in(test, dir, dir, program, args, &ACCELS, &[]);
}

#[test]
fn triangle_geometry_renders_the_same_image_with_the_hit_counts_of_stock_embree() {
    let test = "triangle_geometry_renders_the_same_image_with_the_hit_counts_of_stock_embree";
    if !require(test) {
        return;
    }
    let dir = work("triangle_geometry");
    same_images(test, &dir, "triangle_geometry", &["--size", "256", "256"]);
    // librsa's own watertight test instead of Embree's: the same image
    // but for the edge rays that the two tests give to different
    // triangles.
    same_images_in(
        test,
        &dir,
        &dir,
        "triangle_geometry",
        &["--size", "256", "256"],
        &["bvh"],
        &[("RSA_EMBREE_TRIANGLES", "watertight")],
    );
    // The counts of CLIENTS.md exactly, in passthrough mode and with a
    // librsa accel (whose triangles get Embree's test: the shadow rays
    // start from the same hit points, bit for bit).
    for accel in ["embree", "bvh"] {
        let report = dir.join(format!("report-{accel}.json"));
        let out = dir.join("x.ppm");
        run(
            &dir,
            "triangle_geometry",
            &["--size", "256", "256", "-o", out.to_str().unwrap()],
            Some(accel),
            &[("RSA_REPORT", report.to_str().unwrap())],
        );
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        let q = &r["queries"];
        assert_eq!(q["closest"]["queries"], 65536, "{accel}: {r}");
        assert_eq!(q["closest"]["hits"], 45344, "{accel}: {r}");
        assert_eq!(q["any"]["queries"], 45344, "{accel}: {r}");
        let any_hits = q["any"]["hits"].as_i64().unwrap();
        println!("{test}: RSA_ACCEL={accel}: {any_hits} occluded shadow rays (stock: 13995)");
        assert!(any_hits == 13995, "{accel}: {any_hits} occluded");
    }
}

/// The other tutorials of CLIENTS.md that shoot triangles: `pathtracer`
/// on embree-tools' Cornell box (occlusion filter functions on every
/// geometry, shared buffers, 4 paths a pixel at 128 x 128: every query
/// logged, some 550,000), `dynamic_scene` (its spheres moved and committed
/// again; too many triangles for the naive accel, which took over ten
/// minutes), in swap mode and in passthrough, and `minimal`'s two
/// answers word for word.
#[test]
fn pathtracer_dynamic_scene_and_minimal_run_as_under_stock_embree() {
    let test = "pathtracer_dynamic_scene_and_minimal_run_as_under_stock_embree";
    if !require(test) {
        return;
    }
    let dir = work("more_tutorials");
    let models = Path::new("/usr/share/doc/embree3/models");
    assert!(
        models.join("cornell_box.ecs").is_file(),
        "embree-tools installs {}",
        models.display()
    );
    let every: Vec<&str> = ACCELS.iter().copied().chain(["embree"]).collect();
    same_images_in(
        test,
        models,
        &dir,
        "pathtracer",
        &[
            "-c",
            "cornell_box.ecs",
            "--size",
            "128",
            "128",
            "--spp",
            "4",
        ],
        &every,
        &[],
    );
    let not_naive: Vec<&str> = every.iter().copied().filter(|a| *a != "naive").collect();
    same_images_in(
        test,
        &dir,
        &dir,
        "dynamic_scene",
        &["--size", "256", "256"],
        &not_naive,
        &[],
    );
    let stock = run(&dir, "minimal", &[], None, &[]).stdout;
    assert!(
        String::from_utf8_lossy(&stock).contains("Found intersection on geometry 0, primitive 0"),
        "{}",
        String::from_utf8_lossy(&stock)
    );
    for &accel in &every {
        let ours = run(&dir, "minimal", &[], Some(accel), &[]).stdout;
        assert_eq!(
            String::from_utf8_lossy(&ours),
            String::from_utf8_lossy(&stock),
            "minimal under RSA_ACCEL={accel}"
        );
    }
}

/// The arguments of `viewer` and `viewer_stream` that render `obj` from
/// (0, 0, 3) towards the origin in a square image of `size` pixels.
fn viewer_args<'a>(obj: &'a Path, size: &'a str) -> [&'a str; 13] {
    [
        "-i",
        obj.to_str().unwrap(),
        "--vp",
        "0",
        "0",
        "3",
        "--vi",
        "0",
        "0",
        "0",
        "--size",
        size,
        size,
    ]
}

/// A bumpy sphere as an OBJ file (3968 triangles).
fn mesh(dir: &Path) -> PathBuf {
    let (n, m) = (64, 32);
    let mut text = String::new();
    for j in 0..=m {
        let th = std::f64::consts::PI * j as f64 / m as f64;
        for i in 0..n {
            let ph = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let r = 1.0 + 0.05 * (7.0 * th).sin() * (5.0 * ph).cos();
            text += &format!(
                "v {} {} {}\n",
                r * th.sin() * ph.cos(),
                r * th.cos(),
                r * th.sin() * ph.sin()
            );
        }
    }
    for j in 0..m {
        for i in 0..n {
            let (a, b) = (j * n + i + 1, j * n + (i + 1) % n + 1);
            let (c, d) = (a + n, b + n);
            if j > 0 {
                text += &format!("f {a} {b} {d}\n");
            }
            if j < m - 1 {
                text += &format!("f {a} {d} {c}\n");
            }
        }
    }
    let p = dir.join("mesh.obj");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn viewer_and_viewer_stream_render_a_mesh_as_under_stock_embree() {
    let test = "viewer_and_viewer_stream_render_a_mesh_as_under_stock_embree";
    if !require(test) {
        return;
    }
    let dir = work("viewer");
    let obj = mesh(&dir);
    let args = viewer_args(&obj, "512");
    same_images(test, &dir, "viewer", &args);
    same_images(test, &dir, "viewer_stream", &args);
}

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Passthrough record, replay (the ideal RSA: no Embree query, one test
/// per hit in librsa's triangle test, Embree's recorded answers given
/// back bit for bit) and verify, on the single-ray tutorial
/// (multithreaded: keyed replay) and on the stream one.
#[test]
fn passthrough_records_and_replays_embree_bit_for_bit() {
    let test = "passthrough_records_and_replays_embree_bit_for_bit";
    if !require(test) {
        return;
    }
    let dir = work("passthrough");
    let obj = mesh(&dir);
    let viewer_args = viewer_args(&obj, "128");
    for (program, args) in [
        ("triangle_geometry", &["--size", "128", "128"][..]),
        ("viewer_stream", &viewer_args[..]),
    ] {
        let trace = dir.join(format!("{program}.rsat"));
        let image = |name: &str| dir.join(format!("{program}-{name}.ppm"));
        let go = |mode: Option<&str>, name: &str, extra: &[(&str, &str)]| {
            let json = dir.join(format!("{program}-{name}.json"));
            let out = image(name);
            let mut a: Vec<&str> = args.to_vec();
            a.extend(["-o", out.to_str().unwrap()]);
            let mut env = vec![
                ("RSA_TRACE", trace.to_str().unwrap()),
                ("RSA_REPORT", json.to_str().unwrap()),
                ("RSA_REPLAY", "keyed"),
            ];
            if let Some(m) = mode {
                env.push(("RSA_MODE", m));
            }
            env.extend_from_slice(extra);
            run(&dir, program, &a, mode.map(|_| "embree"), &env);
            if mode.is_some() {
                report(&json)
            } else {
                serde_json::Value::Null
            }
        };
        go(None, "stock", &[]);
        let rec = go(Some("record"), "record", &[]);
        let rep = go(
            Some("replay"),
            "replay",
            &[("RSA_COUNT", "on"), ("RSA_K", "2")],
        );
        let ver = go(Some("verify"), "verify", &[]);
        let bytes = |n: &str| std::fs::read(image(n)).unwrap();
        assert!(bytes("record") == bytes("stock"), "{program}: record");
        assert!(bytes("replay") == bytes("stock"), "{program}: replay");
        assert!(bytes("verify") == bytes("stock"), "{program}: verify");
        for r in [&rec, &rep, &ver] {
            assert_eq!(r["valid"], true, "{program}: {r:#}");
        }
        assert!(rec["n_rays"].as_u64().unwrap() > 10_000, "{rec:#}");
        assert_eq!(rep["n_rays"], rec["n_rays"]);
        assert_eq!(rep["n_hits"], rec["n_hits"]);
        assert_eq!(rec["tests_repeatable"], false);
        assert!(
            rec["n_ts"].is_null() && rec["n_it_succ"].is_null(),
            "{rec:#}"
        );
        assert_eq!(rec["trace_complete"], true);
        // The ideal RSA: no Embree query, one test per hit. librsa's
        // watertight test gives a ray through an edge to one neighbour,
        // Embree's may give it to the other: a failed test (the mesh's
        // meridian at x = 0 lies in the plane of a column of camera rays).
        assert_eq!(rep["embree_query_calls"], 0, "{rep:#}");
        assert!(rec["embree_query_calls"].as_u64().unwrap() > 0);
        let tests = rep["n_it_succ"].as_u64().unwrap() + rep["n_it_fail"].as_u64().unwrap();
        assert_eq!(tests, rep["n_hits"].as_u64().unwrap(), "{rep:#}");
        assert!(
            rep["n_it_fail"].as_u64().unwrap() * 100 <= 3 * tests,
            "{program}: {rep:#}"
        );
        assert_eq!(rep["n_ts"], 0.0);
        assert_eq!(rep["k"], 2);
        assert_eq!(rep["diverged_at"], serde_json::Value::Null);
        assert_eq!(ver["differences"], 0, "{ver:#}");
        assert!(rep["t_r"].as_f64().unwrap() > 0.0 && rep["t_r_cpu"].as_f64().is_some());
    }
    // The conformance program (triangles and a quad, masks, filters,
    // streams) replayed in sequence: the same answers as stock Embree; only
    // its filter function, which a replay does not call, sees no
    // rejection.
    let exe = compile(&dir, "conformance.c", "conformance");
    let exe = exe.to_str().unwrap();
    let stock = String::from_utf8(run(&dir, exe, &[], None, &[]).stdout).unwrap();
    let trace = dir.join("conformance.rsat");
    let json = dir.join("conformance.json");
    let mut outs = Vec::new();
    for mode in ["record", "replay"] {
        let o = run(
            &dir,
            exe,
            &[],
            Some("embree"),
            &[
                ("RSA_MODE", mode),
                ("RSA_TRACE", trace.to_str().unwrap()),
                ("RSA_REPORT", json.to_str().unwrap()),
                ("RSA_COUNT", "on"),
            ],
        );
        assert_eq!(report(&json)["valid"], true, "{mode}: {:#}", report(&json));
        outs.push(String::from_utf8(o.stdout).unwrap());
    }
    assert_eq!(outs[0], stock, "record");
    let differ: Vec<(&str, &str)> = stock
        .lines()
        .zip(outs[1].lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(differ, [("rejected 1", "rejected 0")], "replay");
    let r = report(&json);
    assert_eq!(r["embree_query_calls"], 0, "{r:#}");
    assert_eq!(r["n_it_succ"], r["n_hits"], "{r:#}");

    // A trace of another scene is refused, and the run is invalid.
    let json = dir.join("other.json");
    let out = dir.join("other.ppm");
    let trace = dir.join("triangle_geometry.rsat");
    let mut a: Vec<&str> = viewer_args.to_vec();
    a.extend(["-o", out.to_str().unwrap()]);
    let o = run(
        &dir,
        "viewer",
        &a,
        Some("embree"),
        &[
            ("RSA_MODE", "replay"),
            ("RSA_TRACE", trace.to_str().unwrap()),
            ("RSA_REPORT", json.to_str().unwrap()),
        ],
    );
    let r = report(&json);
    assert_eq!(r["valid"], false, "{r:#}");
    let msg = r["error"].as_str().unwrap();
    assert!(msg.contains("recorded on another scene"), "{msg}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("recorded on another scene"));
    assert_eq!(r["embree_query_calls"], 0);
}
