//! `rayshoot compare` over a small `rayshoot table --json`: every measure
//! and statistic recomputed by hand from the table's JSON, the ratio of
//! times withheld when the CPU differs, a missing scene listed.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde_json::Value;

#[path = "common/schema.rs"]
mod schema;
#[path = "common/small_table.rs"]
mod small_table;

fn rayshoot() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rayshoot"))
}

fn work() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("compare");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// The table of three RSAs on three scenes, at the smallest settings.
fn table() -> &'static PathBuf {
    static A: OnceLock<PathBuf> = OnceLock::new();
    A.get_or_init(|| run_table("a"))
}

/// One invocation of `rayshoot table` at small settings, its JSON
/// `NAME.json`.
fn run_table(name: &str) -> PathBuf {
    small_table::run(&work(), name)
}

fn compare(files: &[&Path], baseline: &str) -> Value {
    // One output per call: the tests run at once.
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let o = work().join(format!("c-{n}.json"));
    let out = rayshoot()
        .arg("compare")
        .args(files)
        .args(["--baseline", baseline, "--format", "json", "-o"])
        .arg(&o)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    read(&o)
}

fn num(v: &Value) -> Option<f64> {
    v.as_f64()
}

/// Section 7's measures of a row of the table, by hand.
fn measures(r: &Value) -> Vec<(&'static str, Option<f64>)> {
    let n = |k: &str| num(&r[k]);
    let div = |a: Option<f64>, b: Option<f64>| Some(a? / b?).filter(|x| x.is_finite());
    vec![
        ("memory", n("n_g").zip(n("n_e")).map(|(g, e)| g + e)),
        ("hierarchy", div(n("n_g"), n("n_e"))),
        ("empty_space", div(n("n_ee"), n("n_e"))),
        ("r_itm", n("r_itm")),
        ("n_ts", n("n_ts")),
        ("empty_steps", div(n("n_eets"), n("n_ets"))),
        ("theta_it", n("theta_it")),
        ("theta_ts", n("theta_ts")),
        (
            "theta_rsa",
            n("theta_it").zip(n("theta_ts")).map(|(a, b)| a + b),
        ),
        ("t_shoot", n("t_r").zip(n("t_app")).map(|(r, a)| r - a)),
    ]
}

fn close(a: Option<f64>, b: Option<f64>, what: &str) {
    match (a, b) {
        (Some(x), Some(y)) => assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300),
            "{what}: {x} by hand, {y} by compare"
        ),
        (None, None) => {}
        _ => panic!("{what}: {a:?} by hand, {b:?} by compare"),
    }
}

#[test]
fn compare_agrees_with_the_measures_recomputed_by_hand() {
    let a = table();
    let rows = read(a)["rows"].as_array().unwrap().clone();
    let c = compare(&[a], "kdtree");
    assert_eq!(c["baseline"], "kdtree");
    assert!(
        c["missing"].as_array().unwrap().is_empty(),
        "{:#}",
        c["missing"]
    );
    assert!(c["disagreements"].as_array().unwrap().is_empty());
    assert!(c["t_shoot_ratios_withheld"].as_array().unwrap().is_empty());
    let scenes = ["balls4", "mount6", "tetra6"];
    let row = |scene: &str, rsa: &str| {
        rows.iter()
            .find(|r| r["scene"] == scene && r["accel"] == rsa)
            .unwrap()
    };
    for rsa in ["grid", "kdtree", "bvh"] {
        let stats = c["statistics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["series"] == rsa)
            .unwrap();
        for (mi, (key, _)) in measures(row("balls4", rsa)).iter().enumerate() {
            let mut values = Vec::new();
            let mut ratios = Vec::new();
            for scene in scenes {
                let mine = measures(row(scene, rsa))[mi].1;
                let base = measures(row(scene, "kdtree"))[mi].1;
                let ratio = mine.zip(base).map(|(x, b)| x / b).filter(|r| r.is_finite());
                let got = c["per_scene"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|s| s["scene"] == scene)
                    .unwrap()["rsas"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|r| r["series"] == rsa)
                    .unwrap();
                close(
                    mine,
                    num(&got["values"][key]),
                    &format!("{scene} {rsa} {key}"),
                );
                close(
                    ratio,
                    num(&got["ratios"][key]),
                    &format!("{scene} {rsa} {key} ratio"),
                );
                values.extend(mine);
                ratios.extend(ratio);
            }
            let s = &stats["measures"][key];
            let what = format!("{rsa} {key}");
            assert_eq!(s["values"]["n"], values.len(), "{what}");
            if !values.is_empty() {
                let n = values.len() as f64;
                let mean = values.iter().sum::<f64>() / n;
                close(Some(mean), num(&s["values"]["mean"]), &what);
                let min = values.iter().copied().fold(f64::INFINITY, f64::min);
                let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                close(Some(min), num(&s["values"]["min"]), &what);
                close(Some(max), num(&s["values"]["max"]), &what);
                let var = values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
                close(
                    (values.len() > 1).then_some(var),
                    num(&s["values"]["variance"]),
                    &what,
                );
            }
            let logs: Vec<f64> = ratios
                .iter()
                .filter(|r| **r > 0.0)
                .map(|r| r.ln())
                .collect();
            let gm =
                (!logs.is_empty()).then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp());
            close(gm, num(&s["ratio"]["geomean"]), &format!("{what} geomean"));
            if let Some(gm) = gm {
                let (lo, hi) = (
                    num(&s["ratio"]["interval"][0]).unwrap(),
                    num(&s["ratio"]["interval"][1]).unwrap(),
                );
                let pos = ratios.iter().copied().filter(|r| *r > 0.0);
                let (rmin, rmax) =
                    pos.fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r), b.max(r)));
                assert!(
                    rmin * (1.0 - 1e-12) <= lo && lo <= hi && hi <= rmax * (1.0 + 1e-12),
                    "{what}: interval {lo}–{hi} of geomean {gm}, ratios {rmin}–{rmax}"
                );
            }
        }
    }
    // The baseline's ratios to itself are 1 wherever the measure is known.
    let k = &c["statistics"].as_array().unwrap()[1];
    assert_eq!(k["series"], "kdtree");
    assert_eq!(num(&k["measures"]["memory"]["ratio"]["geomean"]), Some(1.0));
}

#[test]
fn another_cpu_withholds_the_ratio_of_times_and_names_the_cpu() {
    let a = table();
    let mut doc = read(a);
    doc["conditions"]["cpu_model"] = "Another CPU 9000".into();
    let b = work().join("b-cpu.json");
    std::fs::write(&b, serde_json::to_string(&doc).unwrap()).unwrap();
    let c = compare(&[a, &b], "kdtree#1");
    let w = c["t_shoot_ratios_withheld"].as_array().unwrap();
    let names: Vec<&str> = w.iter().map(|w| w["series"].as_str().unwrap()).collect();
    assert_eq!(names, ["grid#2", "kdtree#2", "bvh#2"], "{w:#?}");
    let why = w[0]["differing"].to_string();
    assert!(
        why.contains("HW (cpu_model)") && why.contains("Another CPU 9000"),
        "{why}"
    );
    assert!(!why.contains("COMP") && !why.contains("IMPL"), "{why}");
    let scene = &c["per_scene"][0]["rsas"];
    let of = |s: &str| {
        scene
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["series"] == s)
            .unwrap()
            .clone()
    };
    assert!(of("grid#1")["ratios"]["t_shoot"].is_number());
    assert!(of("grid#2")["ratios"]["t_shoot"].is_null());
    // Theta is compared whatever the hardware.
    assert!(of("grid#2")["ratios"]["theta_rsa"].is_number());
    // The same Sigma and Delta: no disagreement.
    assert!(c["disagreements"].as_array().unwrap().is_empty());
}

#[test]
fn a_scene_missing_from_one_input_is_listed_and_a_changed_count_is_loud() {
    let a = table();
    let mut doc = read(a);
    let rows = doc["rows"].as_array_mut().unwrap();
    rows.retain(|r| !(r["scene"] == "tetra6" && r["accel"] == "grid"));
    let bvh = rows
        .iter_mut()
        .find(|r| r["scene"] == "mount6" && r["accel"] == "bvh")
        .unwrap();
    bvh["n_g"] = (bvh["n_g"].as_u64().unwrap() + 1).into();
    let b = work().join("b-missing.json");
    std::fs::write(&b, serde_json::to_string(&doc).unwrap()).unwrap();
    let c = compare(&[a, &b], "kdtree");
    assert_eq!(c["baseline"], "kdtree#1");
    let missing = c["missing"].as_array().unwrap();
    assert_eq!(missing.len(), 1, "{missing:#?}");
    assert_eq!(missing[0]["scene"], "tetra6");
    assert_eq!(missing[0]["series"], "grid#2");
    assert_eq!(c["scenes"].as_array().unwrap().len(), 3);
    let d = c["disagreements"].as_array().unwrap();
    assert_eq!(d.len(), 1, "{d:#?}");
    assert_eq!(
        (d[0]["rsa"].as_str(), d[0]["key"].as_str()),
        (Some("bvh"), Some("n_g"))
    );
    let md = rayshoot().arg("compare").args([a, &b]).output().unwrap();
    assert!(md.status.success());
    let text = String::from_utf8_lossy(&md.stdout);
    assert!(
        text.contains("**DISAGREEMENT**") && text.contains("missing: `grid#2` on tetra6"),
        "{text}"
    );
    assert!(String::from_utf8_lossy(&md.stderr).contains("DISAGREEMENT"));
}

/// Each RSA's Θ_IT + Θ_TS against the baseline's is "lower", "higher" or
/// "not significant" exactly as their 90 % intervals lie, recomputed from
/// the table's JSON.
#[test]
fn each_ratio_of_times_says_whether_it_is_significant() {
    let a = table();
    let doc = read(a);
    let c = compare(&[a], "kdtree");
    let rows = doc["rows"].as_array().unwrap();
    let ci = |scene: &str, rsa: &str| -> Option<[f64; 2]> {
        let r = rows
            .iter()
            .find(|r| r["scene"] == scene && r["accel"] == rsa)?;
        let v = r["theta_rsa_ci"].as_array()?;
        Some([v[0].as_f64()?, v[1].as_f64()?])
    };
    let mut seen = 0;
    for s in c["per_scene"].as_array().unwrap() {
        let scene = s["scene"].as_str().unwrap();
        for r in s["rsas"].as_array().unwrap() {
            let rsa = r["series"].as_str().unwrap();
            let got = r["significance"].as_str();
            if rsa == "kdtree" {
                assert_eq!(got, None, "the baseline against itself");
                continue;
            }
            let (Some([lo, hi]), Some([blo, bhi])) = (ci(scene, rsa), ci(scene, "kdtree")) else {
                assert_eq!(got, None, "{scene} {rsa}: no intervals");
                continue;
            };
            let want = if hi < blo {
                "lower"
            } else if lo > bhi {
                "higher"
            } else {
                "not_significant"
            };
            assert_eq!(
                got,
                Some(want),
                "{scene} {rsa}: [{lo}, {hi}] against [{blo}, {bhi}]"
            );
            seen += 1;
        }
    }
    assert!(seen >= 6, "{seen} verdicts");
    assert!(c["significance_method"]
        .as_str()
        .unwrap()
        .contains("do not overlap"));
}

/// Two invocations on the same machine: the same conditions (no ratio
/// withheld), Σ and Δ identical, and each RSA compared with itself.
#[test]
fn two_invocations_agree_on_sigma_and_delta_and_their_conditions() {
    let a = table();
    let b = run_table("b-again");
    let c = compare(&[a, &b], "kdtree#1");
    assert!(
        c["disagreements"].as_array().unwrap().is_empty(),
        "{:#?}",
        c["disagreements"]
    );
    assert!(
        c["t_shoot_ratios_withheld"].as_array().unwrap().is_empty(),
        "{:#?}",
        c["t_shoot_ratios_withheld"]
    );
    let selfs = c["self_comparisons"].as_array().unwrap();
    assert_eq!(selfs.len(), 9, "3 RSAs on 3 scenes: {selfs:#?}");
    for x in selfs {
        let (t0, t1) = (
            x["theta_rsa"][0].as_f64().unwrap(),
            x["theta_rsa"][1].as_f64().unwrap(),
        );
        let r = x["ratio"].as_f64().unwrap();
        assert!((r - t1 / t0).abs() <= 1e-12 * r.abs(), "{x}");
        assert!(x["significance"].is_string(), "{x}");
    }
    // A copy compared with its original: ratio 1, not significant.
    let copy = work().join("a-copy.json");
    std::fs::copy(a, &copy).unwrap();
    let c = compare(&[a, &copy], "kdtree#1");
    for x in c["self_comparisons"].as_array().unwrap() {
        assert_eq!(x["ratio"].as_f64(), Some(1.0), "{x}");
        assert_eq!(x["significance"], "not_significant", "{x}");
    }
}

/// `--format latex`: a `tabular` per scene and one over the scenes, every
/// value of the JSON comparison in it, names escaped.
#[test]
fn the_latex_comparison_holds_every_value_with_names_escaped() {
    let a = table();
    let copy = work().join("a-latex.json");
    std::fs::copy(a, &copy).unwrap();
    let out = rayshoot()
        .arg("compare")
        .args([a, &copy])
        .args(["--baseline", "kdtree#1", "--format", "latex"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tex = String::from_utf8_lossy(&out.stdout);
    assert_eq!(tex.matches("\\begin{tabular}").count(), 3 + 1, "{tex}");
    assert_eq!(
        tex.matches("\\begin{tabular}").count(),
        tex.matches("\\end{tabular}").count()
    );
    assert!(
        tex.contains("kdtree\\#1 & ") && !tex.contains("kdtree#1 &"),
        "{tex}"
    );
    let c = compare(&[a, &copy], "kdtree#1");
    for s in c["per_scene"].as_array().unwrap() {
        for r in s["rsas"].as_array().unwrap() {
            for v in r["values"].as_object().unwrap().values() {
                if let Some(x) = v.as_f64() {
                    assert!(tex.contains(&format!("{x:.4}")), "{x:.4} missing: {tex}");
                }
            }
        }
    }
}
