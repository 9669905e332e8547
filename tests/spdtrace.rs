//! `c-examples/spdtrace.c`, the SPD testing procedure written in C
//! against librsa, against the Rust procedure (`rayshoot trace`): the
//! same scene gives the same image (pixel by pixel, within 1/255) and the
//! same counts (N_rays, r_SI, Havran's invariants) exactly; on every
//! thread count; with the accelerator chosen by `--accel` or by
//! `RSA_ACCEL` without relinking; clear errors on bad input (the C NFF
//! parser's messages are the Rust reader's); and no memory error or leak
//! under valgrind.

#[path = "common/apt.rs"]
mod apt;
#[path = "common/cbuild.rs"]
mod cbuild;
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cbuild::{command, spdtrace, text, work_dir};
use rsa::spd::{generate, nff};
use serde_json::Value;

/// A built-in SPD scene written as its NFF file (byte for byte the SPD's
/// at the Table 1 sizes), once per test binary.
fn scene_file(name: &str) -> PathBuf {
    let path = work_dir("spdtrace").join(format!("{name}.nff"));
    if !path.is_file() {
        let scene = generate::builtin(name)
            .unwrap_or_else(|| panic!("{name} is not a built-in scene"))
            .unwrap();
        let tmp = path.with_extension(format!("nff.{}", std::process::id()));
        std::fs::write(&tmp, nff::write(&scene)).unwrap();
        std::fs::rename(&tmp, &path).unwrap();
    }
    path
}

struct Run {
    rgb: Vec<u8>,
    size: usize,
    json: Value,
    stdout: String,
}

fn read_ppm(path: &Path) -> (usize, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    // "P6\n<w> <h>\n255\n" then the pixels
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 {
        while bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).into_owned());
    }
    pos += 1;
    assert_eq!(fields[0], "P6", "{}", path.display());
    assert_eq!(fields[3], "255", "{}", path.display());
    let (w, h): (usize, usize) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    assert_eq!(w, h, "{}", path.display());
    assert_eq!(bytes.len() - pos, w * h * 3, "{}", path.display());
    (w, bytes[pos..].to_vec())
}

/// Runs `cmd` (a tracer with the common command line) writing image and
/// JSON into `dir` under `tag`.
fn run_tracer(mut cmd: Command, dir: &Path, tag: &str) -> Run {
    let ppm = dir.join(format!("{tag}.ppm"));
    let json = dir.join(format!("{tag}.json"));
    let out = cmd
        .arg("-o")
        .arg(&ppm)
        .arg("--json")
        .arg(&json)
        .output()
        .expect("run the tracer");
    assert!(out.status.success(), "{tag} failed:\n{}", text(&out));
    let (size, rgb) = read_ppm(&ppm);
    let json: Value = serde_json::from_slice(&std::fs::read(&json).unwrap())
        .unwrap_or_else(|e| panic!("{tag}: the JSON report does not parse: {e}"));
    Run {
        rgb,
        size,
        json,
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
    }
}

fn rust(scene: &Path, size: u32, args: &[&str], tag: &str) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rayshoot"));
    cmd.arg("trace")
        .arg(scene)
        .args(["--size", &size.to_string()])
        .args(args);
    for (k, _) in std::env::vars() {
        if k.starts_with("RSA_") {
            cmd.env_remove(k);
        }
    }
    run_tracer(cmd, &work_dir("spdtrace"), tag)
}

fn c(scene: &Path, size: u32, args: &[&str], env: &[(&str, &str)], tag: &str) -> Run {
    let mut cmd = command(spdtrace());
    cmd.arg(scene)
        .args(["--size", &size.to_string()])
        .args(args)
        .envs(env.iter().copied());
    run_tracer(cmd, &work_dir("spdtrace"), tag)
}

/// Pixels that differ at all, and the largest difference of a channel.
fn image_difference(a: &Run, b: &Run) -> (usize, u8) {
    assert_eq!(a.size, b.size, "image sizes");
    let mut differ = 0;
    let mut max = 0u8;
    for (pa, pb) in a.rgb.chunks(3).zip(b.rgb.chunks(3)) {
        let d = pa
            .iter()
            .zip(pb)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap();
        differ += (d > 0) as usize;
        max = max.max(d);
    }
    (differ, max)
}

fn u(v: &Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("no count {key} in {v}"))
}

/// Same image within 1/255, same N_rays, r_SI, test counts and ray
/// statistics; returns a line for the log.
#[track_caller]
fn assert_same(name: &str, r: &Run, c: &Run) -> String {
    let (differ, max) = image_difference(r, c);
    assert!(
        max <= 1,
        "{name}: {differ} pixels differ, by up to {max}/255, from the Rust image"
    );
    for key in [
        "n_rays",
        "n_hits",
        "n_it_succ",
        "n_it_fail",
        "n_obj",
        "n_invalid",
    ] {
        assert_eq!(u(&r.json, key), u(&c.json, key), "{name}: {key}");
    }
    let (rsi_r, rsi_c) = (r.json["r_si"].as_f64(), c.json["r_si"].as_f64());
    assert!(rsi_r.is_some(), "{name}: no r_si in {}", r.json);
    assert_eq!(rsi_r, rsi_c, "{name}: r_SI");
    assert_eq!(
        r.json["ray_stats"]
            .as_object()
            .map(|m| m.iter().filter(|(_, v)| v.is_u64()).count()),
        Some(13),
        "{name}: the Rust ray statistics"
    );
    for (k, v) in r.json["ray_stats"].as_object().unwrap() {
        if v.is_u64() {
            assert_eq!(Some(v), c.json["ray_stats"].get(k), "{name}: {k}");
        }
    }
    assert_eq!(r.json["accel"], c.json["accel"], "{name}: the accel");
    format!(
        "{name:<10} {} x {} pixels, {differ} differ (max {max}/255); N_rays {} = {}; r_SI {} = {}; UsedIntPrimRay {}, ShadowRay {}, SecondaryRay {}",
        r.size,
        r.size,
        u(&r.json, "n_rays"),
        u(&c.json, "n_rays"),
        rsi_r.unwrap(),
        rsi_c.unwrap(),
        u(&c.json["ray_stats"], "UsedIntPrimRay"),
        u(&c.json["ray_stats"], "ShadowRay"),
        u(&c.json["ray_stats"], "SecondaryRay"),
    )
}

/// The three scenes, and the seven others (cones, glass spheres,
/// height fields), at size 129 (130 x 130 eye rays), two threads each.
#[test]
fn spdtrace_matches_the_rust_procedure_on_the_table1_scenes_at_129() {
    let mut log = Vec::new();
    for name in common::TABLE1 {
        let scene = scene_file(name);
        let r = rust(&scene, 129, &["--threads", "2"], &format!("{name}-rust"));
        let c = c(&scene, 129, &["--threads", "2"], &[], &format!("{name}-c"));
        log.push(assert_same(name, &r, &c));
    }
    for line in log {
        println!("{line}");
    }
}

#[test]
fn the_thread_count_changes_nothing() {
    let scene = scene_file("gears2");
    let one = c(&scene, 48, &["--threads", "1"], &[], "gears2-t1");
    let three = c(&scene, 48, &["--threads", "3"], &[], "gears2-t3");
    assert_eq!(one.rgb, three.rgb, "the images differ");
    assert_eq!(one.json["ray_stats"], three.json["ray_stats"]);
    assert_eq!(u(&one.json, "n_rays"), u(&three.json, "n_rays"));
    assert!(one.json["ray_stats"]["RefractionRay"].as_u64() > Some(0));
    // one thread: T_app = T_R - T_inside is this program's own time
    let t_r = one.json["t_r"].as_f64().unwrap();
    let t_app = one.json["t_app"].as_f64().expect("t_app on one thread");
    assert!(t_app >= 0.0 && t_app <= t_r, "T_app {t_app}, T_R {t_r}");
    assert!(one.stdout.contains("T_app "), "{}", one.stdout);
    assert!(three.json["t_app"].is_null(), "{}", three.json["t_app"]);
}

#[test]
fn the_accelerator_is_chosen_without_relinking() {
    let scene = scene_file("balls2");
    for accel in ["grid", "kdtree", "naive"] {
        let r = rust(
            &scene,
            32,
            &["--accel", accel],
            &format!("balls2-{accel}-rust"),
        );
        let by_env = c(
            &scene,
            32,
            &[],
            &[("RSA_ACCEL", accel)],
            &format!("balls2-{accel}-env"),
        );
        assert!(
            by_env.stdout.contains(&format!("accel        {accel}")),
            "RSA_ACCEL={accel}:\n{}",
            by_env.stdout
        );
        assert_same(&format!("balls2 {accel}"), &r, &by_env);
        let by_arg = c(
            &scene,
            32,
            &["--accel", accel],
            &[],
            &format!("balls2-{accel}-arg"),
        );
        assert_same(&format!("balls2 {accel}"), &r, &by_arg);
    }
    let out = command(spdtrace())
        .arg(scene_file("balls2"))
        .args(["--accel", "kdtre"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown accelerator 'kdtre' (known: naive, grid"),
        "{}",
        text(&out)
    );
}

fn run_c(args: &[&str]) -> Output {
    command(spdtrace()).args(args).output().unwrap()
}

/// Malformed NFF: the C parser names the line and says what it expected
/// and found, in the words of the library's reader, and exits with 1.
#[test]
fn malformed_nff_gives_the_line_and_the_reason() {
    let cases = [
        "s 0 0 0 1\nq 1 2 3\n",
        "s 0 0 0\n1 x\n",
        "s 0 0 0 inf\n",
        "b 0 0 0\nf 1 1 1 1 0 0 0\n",
        "p 4\n0 0 0\n1 0 0\n1 1 0\n",
        "p 2\n0 0 0\n1 0 0\n",
        "pp -3\n",
        "p 3.5\n",
        "p x\n",
        "v\nfrom 0 0 0\nat 0 0 1\nup 0 1 0\nangle 45\nhither 1\nresolution 512 -1\n",
        "v\nfrom 0 0 0\nto 0 0 1\n",
        "v\nfrom 0 0 0\nat 0 0 1\nup 0 1 0\nangle 45\n",
        "c 0 0 0 1\n# a comment\n0 0 1 zz\n",
        "l 1 2 3\nl 1 2\n",
    ];
    let dir = work_dir("spdtrace");
    for (i, case) in cases.iter().enumerate() {
        let want = nff::parse(case)
            .expect_err("a malformed case parses in Rust")
            .to_string();
        assert!(want.starts_with("line "), "{want}");
        let path = dir.join(format!("bad{i}.nff"));
        std::fs::write(&path, case).unwrap();
        let out = run_c(&[path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{case:?}:\n{}", text(&out));
        assert!(
            err.contains(&format!("{}: {want}", path.display())),
            "{case:?}: expected {want:?}:\n{}",
            text(&out)
        );
    }
}

#[test]
fn bad_command_lines_and_scenes_are_refused() {
    let scene = scene_file("tetra1");
    let s = scene.to_str().unwrap();
    let cases: [(&[&str], i32, &str); 8] = [
        (
            &[s, "--size", "0"],
            2,
            "--size '0': expected a whole number from 1 to 8192",
        ),
        (&[s, "--size", "12x"], 2, "--size '12x'"),
        (&[s, "--threads", "0"], 2, "--threads '0'"),
        (&[s, "--depth"], 2, "a value must follow it"),
        (
            &[s, "--frobnicate", "1"],
            2,
            "unknown option '--frobnicate'",
        ),
        (&[], 2, "no scene given"),
        (
            &["/nonexistent/x.nff"],
            1,
            "/nonexistent/x.nff: No such file",
        ),
        (
            &[s, "-o", "/nonexistent/dir/x.ppm", "--size", "4"],
            1,
            "cannot write '/nonexistent/dir/x.ppm'",
        ),
    ];
    for (args, code, msg) in cases {
        let out = run_c(args);
        assert_eq!(out.status.code(), Some(code), "{args:?}:\n{}", text(&out));
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(msg),
            "{args:?}: expected {msg:?}:\n{}",
            text(&out)
        );
    }
    let no_view = work_dir("spdtrace").join("noview.nff");
    std::fs::write(&no_view, "s 0 0 0 1\n").unwrap();
    let out = run_c(&[no_view.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("the scene has no view"),
        "{}",
        text(&out)
    );
    let bad_polygon = work_dir("spdtrace").join("flat.nff");
    let mut t = nff::write(&generate::builtin("tetra1").unwrap().unwrap());
    // Not planar (a collinear one is accepted, of zero area, never hit).
    t.push_str("p 4\n0 0 0\n1 0 0\n1 1 0\n0 1 5\n");
    std::fs::write(&bad_polygon, t).unwrap();
    let out = run_c(&[bad_polygon.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("NFF object 4: rsa_scene_add_polygon"),
        "{}",
        text(&out)
    );
    let help = run_c(&["--help"]);
    assert!(help.status.success(), "{}", text(&help));
    assert!(String::from_utf8_lossy(&help.stdout).contains("usage: spdtrace SCENE.nff"));
}

/// Every kind of object and every rule of the procedure in one small
/// scene: a glass sphere and a glass cube (refraction, total internal
/// reflection, ray paths inside), a mirror cone, a concave polygon, a smooth patch, comments and a cone
/// written over three lines.
const ALL_KINDS: &str = "\
# every NFF entity
b 0.1 0.2 0.3
v
from 0 -6 1.5
at 0 0 0.5
up 0 0 1
angle 50
hither 0.1
resolution 64 64
l 4 -3 6
l -4 -4 5 1 1 1
f 0.9 0.9 0.9 0.8 0.2 20 0 1
p 4
-4 -4 0
4 -4 0
4 4 0
-4 4 0
f 1 1 1 0.1 0.1 100 0.9 1.5
s 0 0 1 0.8
f 0.8 0.3 0.2 0.6 0.6 8 0 0
c
1.8 1 0 0.4
1.8 1 1.5 0.2
f 0.2 0.8 0.3 0.9 0 100000 0 0
p 6
-2.5 1 0.1
-1.5 1 0.1
-1.5 1 1.1
-2 1 0.6
-2.5 1 1.1
-3 1 0.6
pp 3
-1 2 0.2 0 -0.6 0.8
1 2 0.2 0.2 -0.6 0.77
0 2 1.8 0 -0.7 0.714
f 0.9 1 0.9 0.1 0 100000 0.9 1.5
p 4
-1.6 -2.2 0.05
-1.6 -1.4 0.05
-0.8 -1.4 0.05
-0.8 -2.2 0.05
p 4
-1.6 -2.2 0.85
-0.8 -2.2 0.85
-0.8 -1.4 0.85
-1.6 -1.4 0.85
p 4
-1.6 -2.2 0.05
-0.8 -2.2 0.05
-0.8 -2.2 0.85
-1.6 -2.2 0.85
p 4
-1.6 -1.4 0.05
-1.6 -1.4 0.85
-0.8 -1.4 0.85
-0.8 -1.4 0.05
p 4
-1.6 -2.2 0.05
-1.6 -2.2 0.85
-1.6 -1.4 0.85
-1.6 -1.4 0.05
p 4
-0.8 -2.2 0.05
-0.8 -1.4 0.05
-0.8 -1.4 0.85
-0.8 -2.2 0.85
";

#[test]
fn a_scene_with_every_kind_matches_too() {
    let scene = work_dir("spdtrace").join("all_kinds.nff");
    std::fs::write(&scene, ALL_KINDS).unwrap();
    let r = rust(&scene, 64, &["--threads", "2"], "all-kinds-rust");
    let c = c(&scene, 64, &["--threads", "2"], &[], "all-kinds-c");
    let line = assert_same("all_kinds", &r, &c);
    let st = &c.json["ray_stats"];
    assert!(
        u(st, "RefractionRay") > 0 && u(st, "TotalInternalReflections") > 0,
        "{st}"
    );
    println!("{line}");
}

/// memcheck: no invalid access, no use of uninitialised values, no
/// definite or indirect leak, on two threads, for scenes that take every
/// path of the tracer.
#[test]
fn valgrind_finds_no_error() {
    if !apt::require("valgrind_finds_no_error", "valgrind", "valgrind") {
        return;
    }
    let all = work_dir("spdtrace").join("all_kinds_vg.nff");
    std::fs::write(&all, ALL_KINDS).unwrap();
    for (scene, size) in [(all, 24), (scene_file("teapot2"), 16)] {
        let ppm = work_dir("spdtrace").join("valgrind.ppm");
        let out = Command::new("valgrind")
            .args([
                "--error-exitcode=1",
                "--leak-check=full",
                "--errors-for-leak-kinds=definite,indirect",
                "--show-leak-kinds=definite,indirect",
                "--track-origins=yes",
            ])
            .arg(spdtrace())
            .arg(&scene)
            .args([
                "--size",
                &size.to_string(),
                "--threads",
                "2",
                "--accel",
                "grid",
                "-o",
            ])
            .arg(&ppm)
            .env("LD_LIBRARY_PATH", cbuild::soname_dir())
            .env_remove("RSA_ACCEL")
            .output()
            .expect("run valgrind");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success(),
            "valgrind on {}:\n{}",
            scene.display(),
            text(&out)
        );
        let summary = err
            .lines()
            .find(|l| l.contains("ERROR SUMMARY"))
            .unwrap_or_else(|| panic!("no valgrind summary:\n{err}"));
        assert!(summary.contains("ERROR SUMMARY: 0 errors"), "{summary}");
        println!(
            "{}: {}",
            scene.display(),
            summary.trim_start_matches(|c| c != 'E')
        );
    }
}
