//! Multiple run profiling end to end: `rayshoot profile -- COMMAND` on an
//! external program (the probe example `c-examples/probe_grid.c`, built
//! here with the system C compiler against this build's `librsa.so`),
//! `rayshoot table` in every format at a small size, and the refusals of
//! a replay whose program changed.

#[path = "common/apt.rs"]
mod apt;
#[path = "common/cbuild.rs"]
mod cbuild;
mod common;
#[path = "common/schema.rs"]
mod schema;
use cbuild::{lib_dir, root, text};

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn rayshoot() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rayshoot"));
    for (k, _) in std::env::vars() {
        if k.starts_with("RSA_") {
            c.env_remove(k);
        }
    }
    c
}

fn work() -> PathBuf {
    cbuild::work_dir("profile")
}

/// `probe_grid` built once, with a `librsa.so.0` beside it (rpath
/// `$ORIGIN`), so that it runs under `rayshoot profile` without
/// LD_LIBRARY_PATH.
fn probe_grid() -> &'static PathBuf {
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    BUILT.get_or_init(|| {
        let dir = work().join("bin");
        std::fs::create_dir_all(&dir).unwrap();
        let link = dir.join("librsa.so.0");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(lib_dir().join("librsa.so"), &link).unwrap();
        let exe = dir.join("probe_grid");
        let out = Command::new("cc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
            .arg(root().join("include"))
            .arg(root().join("c-examples/probe_grid.c"))
            .arg("-o")
            .arg(&exe)
            .arg("-L")
            .arg(lib_dir())
            .args(["-lrsa", "-lm", "-Wl,-rpath,$ORIGIN"])
            .output()
            .expect("run the system C compiler cc");
        assert!(
            out.status.success(),
            "probe_grid.c does not build:\n{}",
            text(&out)
        );
        exe
    })
}

/// An SPD scene written as NFF by `rayshoot spd`.
fn nff(kind: &str, size: u32) -> PathBuf {
    let p = work().join(format!("{kind}{size}.nff"));
    if !p.exists() {
        let out = rayshoot()
            .args(["spd", kind, &size.to_string(), "-o"])
            .arg(&p)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", text(&out));
    }
    p
}

#[test]
fn the_probe_example_records_and_replays_the_same_image() {
    let scene = nff("balls", 1);
    let trace = work().join("probe-balls1.rsat");
    let run = |mode: &str| {
        let report = work().join(format!("probe-{mode}.json"));
        let out = Command::new(probe_grid())
            .arg(&scene)
            .arg("24")
            .env("RSA_MODE", mode)
            .env("RSA_TRACE", &trace)
            .env("RSA_REPORT", &report)
            .env("RSA_K", "2")
            .output()
            .unwrap();
        assert!(out.status.success(), "{mode}: {}", text(&out));
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        let checksum = stdout
            .split("checksum ")
            .nth(1)
            .and_then(|s| s.split_whitespace().next())
            .unwrap()
            .to_string();
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        schema::validate("report", &json);
        (checksum, json)
    };
    let (c1, rec) = run("record");
    let (c2, rep) = run("replay");
    let (c3, ver) = run("verify");
    assert_eq!(c1, c2, "the ideal RSA draws the same image");
    assert_eq!(c1, c3);
    assert_eq!(rec["n_rays"], rep["n_rays"]);
    assert_eq!(rec["k"], 2);
    assert!(rec["n_e"].as_u64().unwrap() > 1 && rec["n_g"] == 1);
    assert!(rec["n_ts"].as_f64().unwrap() > 1.0);
    assert_eq!(rep["n_e"], 0, "{rep:#}");
    assert_eq!(rep["n_it_fail"], 0);
    assert_eq!(rep["n_it_succ"], rep["n_hits"]);
    assert_eq!(rep["diverged_at"], serde_json::Value::Null);
    assert_eq!(ver["differences"], 0, "{ver:#}");
    assert_eq!(ver["mode"], 3);
}

/// A program whose queries come from two threads is profiled without a
/// flag: the record knows how many threads asked, the replays go by the
/// queries' fingerprints, and the profile says so.
#[test]
fn rayshoot_profile_of_a_two_threaded_program_needs_no_flag() {
    let out = rayshoot()
        .args(["profile", "--runs", "2", "--"])
        .arg(env!("CARGO_BIN_EXE_rayshoot"))
        .args(["trace", "balls1", "--size", "128", "--threads", "2"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Keyed from the record, or (when one thread happened to ask every
    // query of the record run, which a small image made possible) from the
    // first replay that diverged.
    assert!(
        stdout.contains("replay       keyed: the record had 2 threads asking")
            || stderr.contains("replaying keyed, by the queries' fingerprints"),
        "{}",
        text(&out)
    );
    assert!(stdout.contains("Theta_IT+TS "), "{stdout}");
}

/// A program whose record run happened to ask from one thread and whose
/// later runs ask from two: the first replay in sequence diverges, and the
/// profile replays keyed from there on, and says so.
#[test]
fn a_replay_that_diverges_in_sequence_is_run_again_keyed() {
    let flag = work().join("diverging-program-ran");
    let _ = std::fs::remove_file(&flag);
    let exe = env!("CARGO_BIN_EXE_rayshoot");
    let script = format!(
        "if [ -e '{f}' ]; then t=2; else : > '{f}'; t=1; fi; exec '{exe}' trace balls1 --size 96 --threads $t",
        f = flag.display()
    );
    let out = rayshoot()
        .args(["profile", "--runs", "2", "--", "sh", "-c", &script])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("a replay in sequence diverged") && stderr.contains("replaying keyed"),
        "{}",
        text(&out)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("Theta_IT+TS "));
}

#[test]
fn rayshoot_profile_measures_an_external_program() {
    let scene = nff("balls", 1);
    let json = work().join("profile.json");
    let out = rayshoot()
        .args(["profile", "--runs", "2", "--json"])
        .arg(&json)
        .arg("--")
        .arg(probe_grid())
        .arg(&scene)
        .arg("32")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    for want in [
        "accel        probe_grid",
        "Sigma        N_G 1  N_E ",
        "Delta        r_ITM ",
        "Theta_A ",
        "Theta_IT ",
        "Theta_TS ",
        "T_B ",
        "T_R ",
        "C_succ ",
        "C_fail ",
        "C_TS ",
        "T_RSA_MIN ",
        "(eq. 10 less the ideal RSA's machinery",
        "(the plain eq. 10, the machinery counted as the application's",
        "(in-library clock",
        "predict_error ",
        "replay cost ",
    ] {
        assert!(stdout.contains(want), "no {want:?}:\n{}", text(&out));
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["schema_version"], 1);
    schema::validate("profile_output", &v);
    assert!(v["conditions"]["rustc"]
        .as_str()
        .unwrap()
        .starts_with("rustc "));
    assert!(v["conditions"]["estimator"]
        .as_str()
        .unwrap()
        .contains("in-library clock"));
    let p = &v["profiles"][0];
    for key in [
        "c_succ",
        "c_fail",
        "c_ts",
        "t_app",
        "t_rsa_min",
        "theta_a",
        "theta_it",
        "theta_ts",
    ] {
        assert!(p["solution"][key].is_number(), "{key}: {p:#}");
    }
    assert_eq!(p["runs"].as_array().unwrap().len(), 2 * 6);
    assert!(p["check"]["predict_error"].is_number());
}

#[test]
fn rayshoot_profile_stops_when_the_program_asks_other_queries_in_replay() {
    let scene = nff("balls", 1);
    // The same program, another image size when replaying: the testing
    // procedure changed.
    let script = format!(
        "if [ \"$RSA_MODE\" = replay ]; then exec '{0}' '{1}' 20; else exec '{0}' '{1}' 24; fi",
        probe_grid().display(),
        scene.display()
    );
    let out = rayshoot()
        .args(["profile", "--runs", "1", "--", "sh", "-c", &script])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("diverged at query "), "{}", text(&out));
}

#[test]
fn rayshoot_profile_refuses_bad_arguments() {
    let out = rayshoot()
        .args(["profile", "--r-corr", "1,2", "--", "true"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let out = rayshoot().args(["profile", "--", "true"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("wrote no report"));
    let out = rayshoot()
        .args(["profile", "--preload", "/nonexistent/lib.so", "--", "true"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--preload /nonexistent/lib.so"));
}

#[test]
fn rayshoot_table_in_every_format() {
    let dir = work().join("table");
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("chart.svg");
    let base = |fmt: &str, o: &Path, extra: &[&str]| {
        let out = rayshoot()
            .args([
                "table",
                "--scenes",
                "balls1,tetra1",
                "--accel",
                "kdtree,grid",
                "--runs",
                "1",
                "--replays",
                "1",
                "--size",
                "16",
                "--no-replay-cost",
                "--format",
                fmt,
                "--svg",
            ])
            .arg(&svg)
            .arg("-o")
            .arg(o)
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{fmt}: {}", text(&out));
        std::fs::read_to_string(o).unwrap()
    };
    let json = base("json", &dir.join("t.json"), &[]);
    let doc: serde_json::Value = serde_json::from_str(&json).unwrap();
    schema::validate("table", &doc);
    let c = &doc["conditions"];
    assert_eq!(c["procedure"]["image_size"], 16, "{c:#}");
    assert_eq!(c["procedure"]["scenes"][1]["name"], "tetra1", "{c:#}");
    assert!(c["load_average"]["end"].is_array(), "{c:#}");
    let kind = c["procedure"]["kind"].as_str().unwrap();
    assert!(kind.contains("in a worker process of its own"), "{kind}");
    let rows = doc["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for key in ["scene", "accel"].into_iter().chain(common::PARAMS).chain([
        "t_rsa_min",
        "t_app",
        "c_succ",
        "c_fail",
        "c_ts",
        "predict_error",
        "theta_rsa_spread",
        "t_r_spread",
    ]) {
        assert!(rows[0].get(key).is_some(), "no {key} in {:#}", rows[0]);
    }
    assert_eq!(rows[0]["scene"], "balls1");
    assert_eq!(rows[1]["accel"], "grid");
    let md = base("md", &dir.join("t.md"), &[]);
    assert!(
        md.contains("each round's timed runs in a process of its own"),
        "{md}"
    );
    assert!(md.contains("### Table 1 for `kdtree`"), "{md}");
    assert!(md.contains("| Scene | N_OBJ | N_G | N_E | N_EE | N_ER | r_ITM | N_TS | N_ETS | N_EETS | Θ_A | Θ_IT | Θ_TS | T_B | T_R |"));
    // The rounds in the table's own process give the same rows.
    let csv = base("csv", &dir.join("t.csv"), &["--in-process"]);
    assert!(csv.starts_with("scene,accel,n_obj,"), "{csv}");
    assert_eq!(csv.lines().count(), 5);
    let tex = base("latex", &dir.join("t.tex"), &[]);
    assert!(tex.contains("\\begin{tabular}"));
    let chart = std::fs::read_to_string(&svg).unwrap();
    assert!(
        chart.contains("<svg") && chart.contains("tetra1"),
        "{chart}"
    );
}

/// The project's main job at full size: both default accels on the ten
/// scenes, in under 10 minutes on 2 cores.
#[test]
#[ignore]
fn rayshoot_table_full_size() {
    let dir = work().join("full");
    std::fs::create_dir_all(&dir).unwrap();
    let t = std::time::Instant::now();
    let out = rayshoot()
        .args(["table", "--format", "json", "-o"])
        .arg(dir.join("table.json"))
        .arg("--svg")
        .arg(dir.join("table.svg"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    assert!(t.elapsed().as_secs() < 600, "took {:?}", t.elapsed());
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("table.json")).unwrap()).unwrap();
    assert_eq!(rows["rows"].as_array().unwrap().len(), 20);
}

/// `--preload embree3`: an unmodified Embree program (the embree-tools
/// tutorial `triangle_geometry`) profiled through the Embree 3 shim.
#[test]
fn rayshoot_profile_preloads_the_embree_shim_into_an_embree_program() {
    let shim = Path::new(env!("CARGO_BIN_EXE_rayshoot"))
        .parent()
        .unwrap()
        .join("librsa_embree3.so");
    let tutorial = Path::new("/usr/bin/triangle_geometry");
    if !shim.is_file() || !tutorial.is_file() {
        println!(
            "SKIPPED: needs {} (cargo build -p rsa_embree3) and {} (embree-tools)",
            shim.display(),
            tutorial.display()
        );
        assert!(
            std::env::var_os("CI").is_none(),
            "CI builds the shim and installs embree-tools"
        );
        return;
    }
    let image = work().join("preload.ppm");
    let out = rayshoot()
        .args([
            "profile",
            "--preload",
            "embree3",
            "--accel",
            "bvh",
            "--runs",
            "1",
            "--keyed",
            "--",
        ])
        .arg(tutorial)
        .args(["--size", "64", "64", "-o"])
        .arg(&image)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    for want in ["accel        bvh", "N_rays ", "Theta_IT ", "predict_error"] {
        assert!(stdout.contains(want), "no {want:?} in:\n{stdout}");
    }
}

/// The Embree 3 shim beside `rayshoot`, a folder `name` of the test's
/// work folder, and `c-examples/embree_trace` compiled in it against
/// Embree: `(shim, folder, program)`, or `None` (the test skipped, said so)
/// where the shim or Embree's headers are missing, which CI never allows.
fn embree_trace_under_the_shim(test: &str, name: &str) -> Option<(PathBuf, PathBuf, PathBuf)> {
    let shim = Path::new(env!("CARGO_BIN_EXE_rayshoot"))
        .parent()
        .unwrap()
        .join("librsa_embree3.so");
    let headers = apt::ensure_files(
        || Path::new("/usr/include/embree3/rtcore.h").is_file(),
        "libembree-dev",
    );
    if !shim.is_file() || headers.is_err() {
        println!(
            "SKIPPED: {test}: needs {} (cargo build -p rsa_embree3) and Embree 3's headers ({headers:?})",
            shim.display()
        );
        assert!(
            std::env::var_os("CI").is_none(),
            "CI builds the shim and installs libembree-dev"
        );
        return None;
    }
    let dir = work().join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let exe = dir.join("embree_trace");
    let mut sources = vec![root().join("c-examples/embree_trace.c")];
    sources.extend(cbuild::spd_sources());
    let mut flags = cbuild::C_FLAGS.to_vec();
    flags.extend(["-ffp-contract=off", "-pthread"]);
    cbuild::compile("cc", &flags, &sources, &exe, &["-lembree3", "-lm"]);
    Some((shim, dir, exe))
}

/// `--preload embree3 --accel embree,kdtree,bvh` on `c-examples/embree_trace`
/// (the SPD tracer written against Embree 3 directly) on a triangle-only
/// SPD scene: Embree itself profiled through the shim's passthrough modes
/// beside librsa's accels in swap mode, on the same program and scene.
#[test]
fn rayshoot_profile_gives_theta_for_embree_beside_the_librsa_accels() {
    let Some((shim, dir, exe)) = embree_trace_under_the_shim(
        "rayshoot_profile_gives_theta_for_embree_beside_the_librsa_accels",
        "embree-theta",
    ) else {
        return;
    };
    // teapot6: 2,292 triangles that fill the view. On a sparser scene
    // (tetra5: four rays in five miss) Embree answers a query in little
    // more than the replay machinery's ~30 ns, and T_R - T_app is lost in
    // the noise of a loaded machine.
    let scene = nff("teapot", 6);
    let keep = dir.join("runs");
    let _ = std::fs::remove_dir_all(&keep);
    let json = dir.join("profiles.json");
    // K = 6: the ideal RSA's share of T_R_MIN is small, and six tests a
    // hit stand well out of the noise.
    let out = rayshoot()
        .args([
            "profile",
            "--preload",
            "embree3",
            "--accel",
            "embree,kdtree,bvh",
            "--runs",
            "3",
            "--replays",
            "3",
            "--k",
            "6",
            "--check-k",
            "9",
            "--json",
        ])
        .arg(&json)
        .arg("--keep")
        .arg(&keep)
        .arg("--")
        .arg(&exe)
        .arg(&scene)
        .args(["--size", "160", "--threads", "1"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    for want in [
        "accel        embree (passthrough to libembree3.so.3)",
        "Theta_IT     unknown",
        "T_R(6)       not run",
        "UNKNOWN      the RSA does not expose its traversal steps",
        "Theta of each RSA on",
    ] {
        assert!(stdout.contains(want), "no {want:?} in:\n{stdout}");
    }
    // Every run of every mode timed each of its calls: a clock that times
    // one call in many overstates the calls it times, by the most for the
    // slowest, and the RSAs' T_app would differ by it.
    let mut timed = 0;
    for f in std::fs::read_dir(&keep).unwrap() {
        let f = f.unwrap().path();
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("run-") && name.ends_with(".json") {
            let r: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
            assert_eq!(r["clock_sample"], 1, "{name}: {r:#}");
            timed += 1;
        }
    }
    assert!(timed >= 3 * 4, "{timed} run reports in {}", keep.display());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    schema::validate("profile_output", &v);
    let ps = v["profiles"].as_array().unwrap();
    assert_eq!(ps.len(), 3);
    let e = &ps[0];
    let s = &e["solution"];
    assert!(
        e["accel"]
            .as_str()
            .unwrap()
            .starts_with("embree (passthrough"),
        "{e:#}"
    );
    // Embree at this size is about as fast as the shim's ideal RSA (whose
    // replay machinery, some 70 ns a query, is the application's time):
    // its Theta_IT + Theta_TS is near 0, and on a busy machine it may come
    // out negative. Then it must be printed as it is, with a warning.
    let theta = s["theta_rsa"].as_f64().unwrap();
    assert!(theta.is_finite(), "{s:#}\n{stdout}");
    if theta <= 0.0 {
        assert!(
            stdout.contains("WARNING"),
            "a non-positive Theta without its warning:\n{stdout}"
        );
    }
    assert!(s["t_app"].as_f64().unwrap() > 0.0, "{s:#}");
    // One ideal RSA for all: the records that gave the same answers share
    // their replays, so that the Thetas are ratios to one T_RSA_MIN.
    let shares = |i: usize, name: &str| {
        ps[i]["replays_shared_with"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x == name)
    };
    assert!(shares(1, "bvh") && shares(2, "kdtree"), "{v:#}");
    let t_rsa_min = |i: usize| ps[i]["solution"]["t_rsa_min"].as_f64().unwrap();
    // The same runs, summed in another order.
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    assert!(same(t_rsa_min(1), t_rsa_min(2)), "{v:#}");
    if shares(0, "bvh") {
        assert!(same(t_rsa_min(0), t_rsa_min(2)), "{v:#}");
    }
    assert!(s["c_succ"].as_f64().unwrap() > 0.0, "{s:#}");
    for unknown in ["theta_it", "theta_ts", "c_fail", "c_ts"] {
        assert!(s[unknown].is_null(), "{unknown} is unknown: {s:#}");
    }
    assert!(e["record"]["n_ts"].is_null(), "{:#}", e["record"]);
    // Sigma is unknown, not 0, and the profile says which counts are.
    assert!(e["record"]["n_g"].is_null(), "{:#}", e["record"]);
    assert_eq!(e["partial"][0]["keys"][0], "n_g", "{:#}", e["partial"]);
    assert!(v["conditions"]["embree_versions"][0]
        .as_str()
        .unwrap()
        .contains("libembree3"));
    assert_eq!(e["counts"]["tests_known"], false);
    assert!(e["runs"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| !r["label"].as_str().unwrap().starts_with("T_R(")));
    for p in &ps[1..] {
        let s = &p["solution"];
        assert!(
            s["theta_it"].is_number() && s["theta_ts"].is_number(),
            "{p:#}"
        );
        assert!(s["theta_rsa"].as_f64().unwrap() > 0.0, "{s:#}");
    }
    assert!(ps[1]["accel"].as_str().unwrap().starts_with("kdtree"));
    // The ideal RSA over Embree's trace, counting: one test per hit and
    // no Embree query.
    let report = dir.join("replay.json");
    let out = Command::new(&exe)
        .arg(&scene)
        .args(["--size", "160", "--threads", "1"])
        .env("LD_PRELOAD", &shim)
        .env("RSA_ACCEL", "embree")
        .env("RSA_MODE", "replay")
        .env("RSA_COUNT", "on")
        .env("RSA_TRACE", keep.join("trace-embree.rsat"))
        .env("RSA_REPORT", &report)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert_eq!(r["valid"], true, "{r:#}");
    assert_eq!(r["embree_query_calls"], 0, "{r:#}");
    let hits = r["n_hits"].as_u64().unwrap();
    assert!(hits > 1000, "{r:#}");
    assert_eq!(
        r["n_it_succ"].as_u64().unwrap() + r["n_it_fail"].as_u64().unwrap(),
        hits,
        "{r:#}"
    );
    assert_eq!(r["n_ts"], 0.0);
}

/// One program, one ideal RSA: the replays of `c-examples/embree_trace`
/// over the traces of Embree (passthrough) and of librsa's accels (swap
/// mode) make the same intersection test, the one Embree gives the scene
/// (its Möller-Trumbore variant: the scene has no
/// `RTC_SCENE_FLAG_ROBUST`), for the same queries and hits, and every
/// recorded hit is confirmed by it; the clock of both modes samples the
/// calls alike, at the shim's entry points.
#[test]
fn the_ideal_rsa_of_an_embree_program_is_the_same_in_both_modes_of_the_shim() {
    let Some((shim, dir, exe)) = embree_trace_under_the_shim(
        "the_ideal_rsa_of_an_embree_program_is_the_same_in_both_modes_of_the_shim",
        "one-ideal",
    ) else {
        return;
    };
    let scene = nff("teapot", 4);
    let run = |accel: &str, mode: &str, report: Option<&Path>| {
        let mut c = Command::new(&exe);
        c.arg(&scene)
            .args(["--size", "64", "--threads", "1"])
            .env("LD_PRELOAD", &shim)
            .env("RSA_ACCEL", accel)
            .env("RSA_MODE", mode)
            .env("RSA_TRACE", dir.join(format!("trace-{accel}.rsat")));
        for (k, _) in std::env::vars() {
            if k.starts_with("RSA_") && !["RSA_ACCEL", "RSA_MODE", "RSA_TRACE"].contains(&&*k) {
                c.env_remove(k);
            }
        }
        if let Some(r) = report {
            c.env("RSA_COUNT", "on").env("RSA_REPORT", r);
        }
        let out = c.output().unwrap();
        assert!(out.status.success(), "{accel} {mode}: {}", text(&out));
    };
    let mut replays = Vec::new();
    for accel in ["embree", "bvh", "kdtree"] {
        run(accel, "record", None);
        let report = dir.join(format!("replay-{accel}.json"));
        run(accel, "replay", Some(&report));
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
        assert_eq!(r["valid"], true, "{accel}: {r:#}");
        replays.push((accel, r));
    }
    let (_, e) = &replays[0];
    assert_eq!(
        e["replay_tests"],
        serde_json::json!(["triangle (Embree's test)"]),
        "{e:#}"
    );
    let hits = e["n_hits"].as_u64().unwrap();
    assert!(hits > 100, "{e:#}");
    for (accel, r) in &replays {
        for same in ["replay_tests", "n_rays", "n_hits", "clock_sample"] {
            assert_eq!(r[same], e[same], "{accel} against embree: {same}\n{r:#}");
        }
        // Each recorded hit's object, tested once, is hit: the test is the
        // one that found it.
        assert_eq!(r["n_it_succ"].as_u64(), Some(hits), "{accel}: {r:#}");
        assert_eq!(r["n_it_fail"].as_u64(), Some(0), "{accel}: {r:#}");
    }
    for (accel, r) in &replays[1..] {
        assert_eq!(r["clock_at"], "the shim's entry points", "{accel}: {r:#}");
    }
}
