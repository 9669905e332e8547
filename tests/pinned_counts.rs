//! Sigma and Delta of kdtree and bvh on the ten SPD scenes of Table 1,
//! pinned to the values checked in at `tests/data/pinned_counts.txt`: the
//! counting run of `rayshoot table` (the full 513 x 513 procedure, its
//! secondary rays included), one line per scene and RSA. They are
//! properties of the build and the traversal order, not of the machine, so
//! they must come out the same bit for bit on every CPU and at every
//! instruction set level the kernels may use (each level this machine has
//! is run in a child process, `RSA_ISA` capping it). A change of the build
//! or the traversal that changes them is a deliberate one: rewrite the file
//! with `RSA_PIN_UPDATE=1 cargo test --test pinned_counts` and say why in
//! the commit.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::Command;

use rsa::profile::spd::SpdRunner;
use rsa::profile::table::table1_scenes;
use rsa::profile::{RunKind, RunReport, RunSpec, Runner};
use rsa::spd::{load, tracer};

const ACCELS: [&str; 2] = ["kdtree", "bvh"];

/// The columns of a line, after the scene and the RSA.
const COLUMNS: &str = "n_rays n_hits n_g n_e n_ee n_er n_it_succ n_it_fail r_itm n_ts n_ets n_eets";

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/pinned_counts.txt")
}

fn count(x: Option<u64>) -> String {
    x.map_or("-".into(), |x| x.to_string())
}

/// One line: the scene, the RSA and the counts (reals in their shortest
/// exact form).
fn line(scene: &str, accel: &str, r: &RunReport) -> String {
    format!(
        "{scene} {accel} {} {} {} {} {} {} {} {} {:?} {:?} {:?} {:?}",
        r.n_rays,
        r.n_hits,
        count(r.n_g),
        count(r.n_e),
        count(r.n_ee),
        count(r.n_er),
        r.n_it_succ,
        r.n_it_fail,
        r.r_itm,
        r.n_ts,
        r.n_ets,
        r.n_eets
    )
}

/// Every scene's counting run with both RSAs, as the file's lines.
fn measure() -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("rsa-pinned-{}", std::process::id()));
    let spec = RunSpec {
        kind: RunKind::Normal,
        k: 1,
        count: true,
    };
    let mut lines = Vec::new();
    for scene in table1_scenes() {
        let nff = load::load(&scene).expect("a built-in scene");
        let mut runner = SpdRunner::new(&scene, nff, tracer::Options::with_size(512), &dir)
            .expect("the scene loads");
        for accel in ACCELS {
            let r = runner.run(accel, &spec).expect("the counting run");
            assert!(r.valid && r.counting, "{scene} {accel}: {:?}", r.error);
            lines.push(line(&scene, accel, &r));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    lines
}

fn pinned() -> Vec<String> {
    std::fs::read_to_string(data())
        .expect("tests/data/pinned_counts.txt")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(str::to_string)
        .collect()
}

/// The lines that differ, as a message.
fn differences(got: &[String], want: &[String]) -> String {
    let mut s = String::new();
    for (g, w) in got.iter().zip(want) {
        if g != w {
            let _ = writeln!(s, "  pinned {w}\n  now    {g}");
        }
    }
    if got.len() != want.len() {
        let _ = writeln!(s, "  {} lines pinned, {} now", want.len(), got.len());
    }
    s
}

#[test]
fn sigma_and_delta_are_the_pinned_ones() {
    let got = measure();
    if std::env::var_os("RSA_PIN_UPDATE").is_some() && std::env::var_os("RSA_ISA").is_none() {
        let mut text = format!(
            "# Sigma and Delta of the counting run of `rayshoot table` (tests/pinned_counts.rs)\n# scene accel {COLUMNS}\n"
        );
        for l in &got {
            text.push_str(l);
            text.push('\n');
        }
        std::fs::write(data(), text).expect("write the pinned counts");
        eprintln!("rewrote {}", data().display());
        return;
    }
    let want = pinned();
    let diff = differences(&got, &want);
    assert!(
        diff.is_empty(),
        "Sigma and Delta changed (RSA_ISA {:?}):\n{diff}",
        std::env::var("RSA_ISA").ok()
    );
}

#[test]
fn every_instruction_set_level_gives_the_same_counts() {
    if std::env::var_os("RSA_ISA").is_some() {
        return; // a child: the other test checks
    }
    let exe = std::env::current_exe().expect("the test binary");
    let mut levels = vec!["scalar", "sse2"];
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        levels.push("avx2");
    }
    if std::is_x86_feature_detected!("avx512f") {
        levels.push("avx512");
    } else {
        eprintln!("this CPU has no AVX-512: the avx512 kernels are not compared here");
    }
    for level in levels {
        let out = Command::new(&exe)
            .args([
                "--exact",
                "sigma_and_delta_are_the_pinned_ones",
                "--nocapture",
            ])
            .env("RSA_ISA", level)
            .output()
            .expect("run the test binary again");
        assert!(
            out.status.success(),
            "RSA_ISA={level}:\n{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// The kd-tree takes at most the traversal steps a ray of the paper's
/// kd-tree took (Table 1's N_TS) on each of the ten scenes: the pinned
/// counts are the measured ones (the test above), so this holds of the
/// tree as built.
#[test]
fn the_kd_trees_steps_are_at_most_table_1s() {
    let mut scenes = 0;
    for l in pinned() {
        let f: Vec<&str> = l.split_whitespace().collect();
        if f[1] != "kdtree" {
            continue;
        }
        let n_ts: f64 = f[11].parse().unwrap();
        let paper = rsa::report::paper::paper_row(f[0]).unwrap_or_else(|| panic!("{}", f[0]));
        assert!(
            n_ts <= paper.params.n_ts,
            "{}: N_TS {n_ts:.2} above Table 1's {}",
            f[0],
            paper.params.n_ts
        );
        scenes += 1;
    }
    assert_eq!(scenes, 10);
}
