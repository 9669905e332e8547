//! The `rayshoot` command line, run as a program.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_rayshoot");

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT")
        .env_remove("RSA_MODE")
        .output()
        .expect("rayshoot runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh directory for one test.
fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rayshoot_cli_{}_{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(
        o.status.success(),
        "rayshoot {args:?} failed ({:?}): {}",
        o.status.code(),
        stderr(&o)
    );
    stdout(&o)
}

/// The rest of the report line that starts with `key`, trimmed.
fn field(report: &str, key: &str) -> Option<String> {
    report.lines().find_map(|l| {
        let l = l.trim_start();
        let rest = l.strip_prefix(key)?;
        rest.starts_with(' ').then(|| rest.trim().to_string())
    })
}

/// The report without its time lines (those start with `T_`).
fn timeless(report: &str) -> Vec<&str> {
    report.lines().filter(|l| !l.starts_with("T_")).collect()
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn builtin_and_reference_file_give_the_same_run() {
    let Some(file) = common::reference_scene("balls4") else {
        return;
    };
    let d = scratch("same_run");
    let (a, b) = (d.join("A.ppm"), d.join("B.ppm"));
    let ra = ok(&[
        "trace",
        "balls4",
        "--accel",
        "grid",
        "-o",
        p(&a),
        "--size",
        "64",
    ]);
    let rb = ok(&[
        "trace",
        p(&file),
        "--accel",
        "grid",
        "-o",
        p(&b),
        "--size",
        "64",
    ]);
    let (ia, ib) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(ia.starts_with(b"P6\n64 64\n255\n"));
    assert_eq!(ia.len(), "P6\n64 64\n255\n".len() + 64 * 64 * 3);
    assert!(ia == ib, "the images differ");
    assert_eq!(timeless(&ra), timeless(&rb), "reports differ:\n{ra}\n{rb}");
    assert_eq!(field(&ra, "scene").as_deref(), Some("balls4"));
    assert!(field(&ra, "N_OBJ").unwrap().starts_with("7382 "));
    assert!(field(&ra, "accel").unwrap().starts_with("grid:"));
    assert!(field(&ra, "PrimaryRay").unwrap().starts_with("4225"));
    assert!(field(&ra, "UsedIntPrimRay").unwrap().starts_with("4225 "));
    for key in [
        "Sigma",
        "Delta",
        "T_B",
        "T_R",
        "N_rays",
        "r_SI",
        "tests/query",
        "closest",
        "any",
        "ShadowRay",
        "UsedIntShadRay",
        "SecondaryRay",
        "UsedIntSecRay",
        "TotalIntRefl",
        "AllRays",
        "IntersRequired",
    ] {
        assert!(field(&ra, key).is_some(), "no '{key}' in:\n{ra}");
    }
    for key in ["N_G", "N_E", "N_EE", "N_ER"] {
        assert!(field(&ra, "Sigma").unwrap().contains(key));
    }
    for key in ["r_ITM", "N_TS", "N_ETS", "N_EETS"] {
        assert!(field(&ra, "Delta").unwrap().contains(key));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn threads_do_not_change_the_report() {
    let a = ok(&["trace", "gears2", "--size", "24", "--threads", "1"]);
    let b = ok(&["trace", "gears2", "--size", "24", "--threads", "3"]);
    assert_eq!(timeless(&a), timeless(&b));
}

#[test]
fn json_report_carries_the_ray_stats() {
    let d = scratch("json");
    let j = d.join("r.json");
    let text = ok(&[
        "trace",
        "tetra3",
        "--accel",
        "naive",
        "--size",
        "16",
        "--json",
        p(&j),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&j).unwrap()).unwrap();
    assert_eq!(v["scene"], "tetra3");
    assert_eq!(v["n_obj"], 64);
    assert_eq!(v["accel"], "naive");
    let rs = &v["ray_stats"];
    assert_eq!(rs["PrimaryRay"], 17 * 17);
    assert_eq!(
        rs["AllRays"].as_u64().unwrap(),
        v["n_rays"].as_u64().unwrap(),
        "AllRays vs N_rays"
    );
    assert_eq!(v["queries"]["any"]["queries"], rs["ShadowRay"]);
    assert_eq!(v["procedure"]["size"], 16);
    assert_eq!(
        field(&text, "AllRays"),
        Some(rs["AllRays"].to_string()),
        "{text}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn spd_writes_a_scene_that_reads_back() {
    let d = scratch("spd");
    let f = d.join("t.nff");
    let o = ok(&["spd", "tetra", "3", "-o", p(&f)]);
    assert!(o.is_empty());
    let s = rsa::spd::nff::read_file(&f).unwrap();
    assert_eq!(s.objects.len(), 64);
    assert!(s.view.is_some());
    // to standard output
    let text = ok(&["spd", "balls", "2"]);
    let s = rsa::spd::nff::parse(&text).unwrap();
    assert_eq!(s.objects.len(), 91 + 1);
    // and the file traces like the built-in scene
    let ra = ok(&["trace", "tetra3", "--size", "8", "--accel", "grid"]);
    let rb = ok(&["trace", p(&f), "--size", "8", "--accel", "grid"]);
    assert_eq!(timeless(&ra)[1..], timeless(&rb)[1..]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn accels_lists_the_registry() {
    let o = ok(&["accels"]);
    for e in rsa::accel::registry() {
        let line = o
            .lines()
            .find(|l| l.split_whitespace().next() == Some(e.name))
            .unwrap_or_else(|| panic!("{} not listed:\n{o}", e.name));
        assert!(line.contains(e.about), "{line}");
    }
}

/// Runs a command that must fail with `code` and a message containing
/// `needle`.
fn fails(args: &[&str], code: i32, needle: &str) {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "rayshoot {args:?}: {err}");
    assert!(err.starts_with("rayshoot: "), "rayshoot {args:?}: {err}");
    assert!(
        err.contains(needle),
        "rayshoot {args:?}: expected '{needle}' in: {err}"
    );
    assert!(
        o.stdout.is_empty(),
        "rayshoot {args:?} printed {}",
        stdout(&o)
    );
}

#[test]
fn bad_arguments_fail_clearly() {
    let d = scratch("bad");
    let missing = d.join("missing.nff");
    fails(&["frobnicate"], 2, "frobnicate");
    fails(&["trace"], 2, "SCENE");
    fails(&["trace", "balls4", "--size", "0"], 2, "--size");
    fails(&["trace", "balls4", "--size", "many"], 2, "many");
    fails(&["trace", "balls4", "--threads", "0"], 2, "--threads");
    fails(&["trace", "balls4", "--bogus"], 2, "--bogus");
    fails(
        &["trace", "tetra1", "--accel", "kdtre"],
        2,
        "unknown accelerator 'kdtre'",
    );
    fails(
        &["trace", "tetra1", "--accel", "grid:colour=red"],
        2,
        "colour",
    );
    fails(&["trace", "tetra1", "--epsilon=-1"], 2, "--epsilon");
    fails(&["trace", p(&missing)], 1, "missing.nff");
    fails(&["trace", "balls0"], 2, "size factor 0");
    fails(
        &["spd", "nosuch", "3"],
        2,
        "unknown SPD scene type 'nosuch'",
    );
    fails(&["spd", "balls", "0"], 2, "size factor 0");
    fails(&["spd", "balls"], 2, "SIZE");
    fails(&["spd", "balls", "two"], 2, "two");
    let bad_nff = d.join("bad.nff");
    std::fs::write(&bad_nff, "b 0 0 0\ns 1 2 3 abc\n").unwrap();
    fails(&["trace", p(&bad_nff)], 1, "line 2");
    let no_view = d.join("noview.nff");
    std::fs::write(&no_view, "s 0 0 0 1\n").unwrap();
    fails(&["trace", p(&no_view)], 1, "no view");
    let unwritable = d.join("no/such/dir/x.ppm");
    fails(
        &["trace", "tetra1", "--size", "4", "-o", p(&unwritable)],
        1,
        "cannot write",
    );
    fails(&["spd", "tetra", "1", "-o", p(&unwritable)], 1, "x.ppm");
    assert!(
        std::fs::read_dir(&d).unwrap().count() == 2,
        "stray files left"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn help_and_version_succeed() {
    let o = run(&["--help"]);
    assert!(o.status.success());
    let h = stdout(&o);
    for c in ["trace", "spd", "accels"] {
        assert!(h.contains(c), "{h}");
    }
    let o = run(&["trace", "--help"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("--size"));
    assert!(run(&["--version"]).status.success());
}

/// `rayshoot` with the run environment `env` (RSA_MODE, RSA_TRACE, ...),
/// killed and failed when it takes more than a minute: reading a FIFO
/// with no writer would otherwise hang the test.
fn run_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT")
        .env_remove("RSA_MODE")
        .env_remove("RSA_TRACE")
        .env_remove("RSA_REPLAY")
        .envs(env.iter().copied())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let mut child = cmd.spawn().expect("rayshoot runs");
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("rayshoot {args:?} with {env:?} did not end in a minute");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// Names in `dir`, sorted (temporary files start with a dot).
fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Temporary files of this library's writes left in `dir`.
fn temporaries_in(dir: &Path) -> Vec<String> {
    names_in(dir)
        .into_iter()
        .filter(|n| n.contains(".tmp."))
        .collect()
}

/// A trace recorded from two threads is in one interleaving of their
/// queries; replayed from two threads, without asking for anything, it
/// replays keyed and says so.
#[test]
fn a_trace_recorded_by_two_threads_replays_from_two_threads() {
    let d = scratch("two_threads");
    let t = d.join("balls1.trace");
    let args = ["trace", "balls1", "--size", "96", "--threads", "2"];
    let rec = run_env(&args, &[("RSA_MODE", "record"), ("RSA_TRACE", p(&t))]);
    assert!(rec.status.success(), "{}", stderr(&rec));
    assert_eq!(field(&stdout(&rec), "trace_threads").as_deref(), Some("2"));
    for _ in 0..3 {
        let rep = run_env(&args, &[("RSA_MODE", "replay"), ("RSA_TRACE", p(&t))]);
        let out = stdout(&rep);
        assert!(rep.status.success(), "{}{out}", stderr(&rep));
        assert_eq!(field(&out, "diverged_at").as_deref(), Some("null"), "{out}");
        assert_eq!(field(&out, "replay").as_deref(), Some("\"keyed\""), "{out}");
        assert_eq!(field(&out, "trace_threads").as_deref(), Some("2"), "{out}");
        let why = field(&out, "replay_keyed_because").unwrap_or_default();
        assert!(why.contains("recorded by 2 threads"), "{out}");
        assert_eq!(field(&out, "replay_answered"), field(&out, "trace_queries"));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// A trace recorded by one thread still replays in sequence, and one that
/// diverges names the way out.
#[test]
fn a_diverging_sequence_replay_names_the_way_out() {
    let d = scratch("way_out");
    let t = d.join("balls1.trace");
    let one = ["trace", "balls1", "--size", "16", "--threads", "1"];
    let rec = run_env(&one, &[("RSA_MODE", "record"), ("RSA_TRACE", p(&t))]);
    assert!(rec.status.success(), "{}", stderr(&rec));
    assert_eq!(field(&stdout(&rec), "trace_threads").as_deref(), Some("1"));
    let rep = run_env(&one, &[("RSA_MODE", "replay"), ("RSA_TRACE", p(&t))]);
    assert!(rep.status.success(), "{}", stderr(&rep));
    assert_eq!(
        field(&stdout(&rep), "replay").as_deref(),
        Some("\"sequence\"")
    );
    let other = ["trace", "balls1", "--size", "17", "--threads", "1"];
    let rep = run_env(&other, &[("RSA_MODE", "replay"), ("RSA_TRACE", p(&t))]);
    assert!(!rep.status.success());
    let e = stderr(&rep);
    assert!(e.contains("diverged at query"), "{e}");
    assert!(e.contains("RSA_REPLAY=keyed"), "{e}");
    assert!(e.contains("record and replay with one thread"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A device, a FIFO or a directory is never written over nor read from:
/// the run fails at once with a message that says what the path is.
#[test]
fn special_files_are_neither_replaced_nor_read() {
    let d = scratch("special");
    let small = ["trace", "balls1", "--size", "8", "--threads", "1"];
    let full = Path::new("/dev/full");
    let is_device = || {
        use std::os::unix::fs::FileTypeExt;
        std::fs::symlink_metadata(full)
            .unwrap()
            .file_type()
            .is_char_device()
    };
    assert!(is_device());
    let dev_before = temporaries_in(Path::new("/dev"));

    let rec = run_env(
        &small,
        &[("RSA_MODE", "record"), ("RSA_TRACE", "/dev/full")],
    );
    assert!(!rec.status.success());
    assert!(
        stderr(&rec).contains("'/dev/full': it is a character device"),
        "{}",
        stderr(&rec)
    );
    let mut json = small.to_vec();
    json.extend(["--json", "/dev/full"]);
    let o = run_env(&json, &[]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("character device"), "{}", stderr(&o));
    let rep = run_env(&small, &[("RSA_REPORT", "/dev/full")]);
    assert!(!rep.status.success());
    assert!(
        stderr(&rep).contains("character device"),
        "{}",
        stderr(&rep)
    );
    assert!(is_device(), "/dev/full is still the device");
    assert_eq!(temporaries_in(Path::new("/dev")), dev_before);

    let folder = d.join("folder.trace");
    std::fs::create_dir(&folder).unwrap();
    let rec = run_env(&small, &[("RSA_MODE", "record"), ("RSA_TRACE", p(&folder))]);
    assert!(!rec.status.success());
    assert!(
        stderr(&rec).contains("it is a directory"),
        "{}",
        stderr(&rec)
    );
    assert!(folder.is_dir());

    for dev in ["/dev/zero", "/dev/full", "/dev/null"] {
        for mode in ["replay", "verify"] {
            let o = run_env(&small, &[("RSA_MODE", mode), ("RSA_TRACE", dev)]);
            assert!(!o.status.success());
            assert!(stderr(&o).contains("character device"), "{}", stderr(&o));
        }
    }
    let fifo = d.join("fifo.trace");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let o = run_env(&small, &[("RSA_MODE", "replay"), ("RSA_TRACE", p(&fifo))]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("a FIFO"), "{}", stderr(&o));
    let o = run_env(&small, &[("RSA_MODE", "record"), ("RSA_TRACE", p(&fifo))]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("a FIFO"), "{}", stderr(&o));
    let o = run_env(&small, &[("RSA_MODE", "replay"), ("RSA_TRACE", p(&folder))]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("a directory"), "{}", stderr(&o));
    assert_eq!(names_in(&d), ["fifo.trace", "folder.trace"]);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A full disk: a trace larger than the file system, and a report on a
/// file system already full, fail with the system's message and leave
/// neither the file nor a temporary one.
#[test]
fn a_full_disk_leaves_no_file_behind() {
    let d = scratch("full_disk");
    let mnt = d.join("mnt");
    let Some(m) = common::Mount::tmpfs(&mnt, "64k") else {
        return;
    };
    let t = mnt.join("big.trace");
    // About 19 000 queries of 16 bytes: more than 64 KiB.
    let args = ["trace", "balls1", "--size", "64", "--threads", "2"];
    let rec = run_env(&args, &[("RSA_MODE", "record"), ("RSA_TRACE", p(&t))]);
    assert!(!rec.status.success());
    assert!(
        stderr(&rec).contains("No space left on device"),
        "{}",
        stderr(&rec)
    );
    assert_eq!(names_in(&mnt), Vec::<String>::new());

    // Fill it, then ask for a report there.
    let filler = mnt.join("filler");
    let mut f = std::fs::File::create(&filler).unwrap();
    let chunk = [0u8; 4096];
    while std::io::Write::write_all(&mut f, &chunk).is_ok() {}
    drop(f);
    let json = mnt.join("report.json");
    let a = ["trace", "balls1", "--size", "8", "--json", p(&json)];
    let o = run_env(&a, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("No space left on device"),
        "{}",
        stderr(&o)
    );
    let o = run_env(&a[..4], &[("RSA_REPORT", p(&json))]);
    assert!(!o.status.success());
    assert_eq!(names_in(&mnt), ["filler"]);
    drop(m);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A read-only file system: the trace and the report fail at once with
/// the system's message, and nothing is left there.
#[test]
fn a_read_only_folder_gets_a_clear_error() {
    let d = scratch("read_only");
    let mnt = d.join("mnt");
    let Some(m) = common::Mount::tmpfs(&mnt, "1m") else {
        return;
    };
    if !m.read_only() {
        return;
    }
    let small = ["trace", "balls1", "--size", "8", "--threads", "1"];
    let t = mnt.join("t.trace");
    let rec = run_env(&small, &[("RSA_MODE", "record"), ("RSA_TRACE", p(&t))]);
    assert!(!rec.status.success());
    let e = stderr(&rec);
    assert!(
        e.contains("cannot create trace") && e.contains("Read-only file system"),
        "{e}"
    );
    let json = mnt.join("r.json");
    let mut a = small.to_vec();
    a.extend(["--json", p(&json)]);
    let o = run_env(&a, &[]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("Read-only file system"),
        "{}",
        stderr(&o)
    );
    assert_eq!(names_in(&mnt), Vec::<String>::new());
    drop(m);
    std::fs::remove_dir_all(&d).unwrap();
}

/// A file too large for the process's limit (`ulimit -f`, SIGXFSZ
/// ignored so that the write fails instead of killing the process): the
/// trace fails with the system's message and leaves nothing.
#[test]
fn a_file_too_large_leaves_no_file_behind() {
    let d = scratch("too_large");
    let t = d.join("big.trace");
    let script =
        format!("trap '' XFSZ; ulimit -f 16 && exec '{BIN}' trace balls1 --size 64 --threads 2");
    let o = Command::new("sh")
        .args(["-c", &script])
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT")
        .env_remove("RSA_REPLAY")
        .env("RSA_MODE", "record")
        .env("RSA_TRACE", &t)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(stderr(&o).contains("File too large"), "{}", stderr(&o));
    assert_eq!(names_in(&d), Vec::<String>::new());
    std::fs::remove_dir_all(&d).unwrap();
}

/// The SPD teapot at size 1 has four triangles of zero area: trace keeps
/// them (the file's numbering) and says how many there are.
#[test]
fn trace_prints_the_zero_area_count() {
    let d = scratch("zero_area");
    let img = d.join("t.ppm");
    let r = ok(&["trace", "teapot1", "-o", p(&img), "--size", "16"]);
    let n_obj = field(&r, "N_OBJ").unwrap();
    assert!(n_obj.contains("n_degenerate 4 "), "{n_obj}");
}

/// `rayshoot mesh` writes each kind in either format, and the file is a
/// scene to `trace`, its triangles the objects.
#[test]
fn mesh_writes_a_file_that_reads_back_and_traces() {
    let d = scratch("mesh");
    for (kind, name) in [("sphere", "s.ply"), ("hair", "h.obj")] {
        let f = d.join(name);
        let o = ok(&[
            "mesh",
            kind,
            "--triangles",
            "3000",
            "--seed",
            "4",
            "--out",
            p(&f),
        ]);
        let m = rsa::mesh::file::read(&f).unwrap();
        assert_eq!(m, rsa::mesh::generate::generate(kind, 3000, 4).unwrap());
        assert!(
            o.contains(&format!("{kind} {} triangles", m.triangles.len())),
            "{o}"
        );
        let r = ok(&["trace", p(&f), "--size", "8", "--accel", "grid"]);
        let n_obj = field(&r, "N_OBJ").unwrap();
        assert!(n_obj.starts_with(&m.triangles.len().to_string()), "{n_obj}");
    }
    fails(
        &["mesh", "cube", "--out", p(&d.join("c.ply"))],
        2,
        "unknown mesh kind 'cube'",
    );
    fails(
        &["mesh", "soup", "--out", p(&d.join("c.stl"))],
        2,
        ".ply or .obj",
    );
    fails(
        &[
            "mesh",
            "soup",
            "--triangles",
            "0",
            "--out",
            p(&d.join("c.ply")),
        ],
        2,
        "0 is not in",
    );
    assert_eq!(names_in(&d), ["h.obj", "s.ply"]);
    std::fs::remove_dir_all(&d).unwrap();
}
