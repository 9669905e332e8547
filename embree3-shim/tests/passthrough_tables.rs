//! The passthrough modes' scene tables (the triangles the shim reads at
//! every `rtcCommitScene` in record, replay and verify): an animation that
//! recommits its scene every frame keeps the memory of one table, not of
//! one a frame, and a released scene's table goes; record, replay (in
//! sequence and keyed) and verify give Embree's answers (tests/c/recommit.c).

mod shim;

use std::path::Path;

use shim::{compile, require, run_program, text, work};

const TRIANGLES: u32 = 1000;

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The program's answers (its output without the peak size) and its peak
/// resident size in kB.
fn split(out: &str) -> (String, u64) {
    let mut peak = None;
    let mut answers = String::new();
    for line in out.lines() {
        match line.strip_prefix("peak_rss_kb ") {
            Some(kb) => peak = kb.trim().parse::<u64>().ok(),
            None => {
                answers.push_str(line);
                answers.push('\n');
            }
        }
    }
    (
        answers,
        peak.unwrap_or_else(|| panic!("no peak size in {out:?}")),
    )
}

#[test]
fn a_recommitted_scene_keeps_one_table_and_round_trips() {
    let test = "a_recommitted_scene_keeps_one_table_and_round_trips";
    if !require(test) {
        return;
    }
    let dir = work("tables");
    let exe = compile(&dir, "recommit.c");
    let trace = dir.join("recommit.rsat");
    let json = dir.join("recommit.json");
    let tri = TRIANGLES.to_string();
    let go = |mode: Option<&str>, frames: u32, extra: &[(&str, &str)]| {
        let frames = frames.to_string();
        let args = [frames.as_str(), tri.as_str(), "release"];
        let mut env = vec![
            ("RSA_TRACE", trace.to_str().unwrap()),
            ("RSA_REPORT", json.to_str().unwrap()),
        ];
        if let Some(m) = mode {
            env.push(("RSA_MODE", m));
        }
        env.extend_from_slice(extra);
        let o = run_program(&dir, &exe, &args, mode.map(|_| "embree"), &env);
        let (answers, peak) = split(&text(&o));
        let r = mode.map(|_| report(&json));
        (answers, peak, r)
    };

    // The peak at 200 and at 2000 frames, recording. A table per commit
    // kept (two commits a frame) would add at least the triangles' 36
    // bytes each (three f32 vertices) per commit: the peak may grow by a
    // quarter of that at most (the trace's buffered entries grow too:
    // 32 a frame, 56 bytes each).
    let (few, many) = (200u32, 2000u32);
    let (_, peak_few, _) = go(Some("record"), few, &[]);
    let (stock, _, _) = go(None, many, &[]);
    let (recorded, peak_many, rec) = go(Some("record"), many, &[]);
    let rec = rec.unwrap();
    let leak_kb = u64::from(2 * (many - few)) * u64::from(TRIANGLES) * 36 / 1024;
    println!(
        "record, {TRIANGLES} triangles: peak {peak_few} kB at {few} frames, {peak_many} kB at {many} \
         (a table kept per commit: +{leak_kb} kB at least)"
    );
    assert!(
        peak_many < peak_few + leak_kb / 4,
        "peak {peak_few} kB at {few} frames, {peak_many} kB at {many}: the tables are kept"
    );
    assert_eq!(recorded, stock, "record answers as stock Embree");
    assert_eq!(rec["valid"], true, "{rec:#}");
    assert_eq!(rec["trace_queries"], u64::from(many) * 32, "{rec:#}");
    // Every scene released before exit: no table left.
    assert_eq!(rec["scene_tables_at_exit"], 0, "{rec:#}");

    let (replayed, _, rep) = go(Some("replay"), many, &[("RSA_COUNT", "on")]);
    let rep = rep.unwrap();
    assert_eq!(replayed, stock, "replay gives Embree's answers back");
    assert_eq!(rep["valid"], true, "{rep:#}");
    assert_eq!(rep["embree_query_calls"], 0, "{rep:#}");
    assert_eq!(rep["diverged_at"], serde_json::Value::Null, "{rep:#}");
    assert_eq!(rep["scene_tables_at_exit"], 0, "{rep:#}");
    // One test per hit, each with the triangle of its own frame's table.
    assert_eq!(rep["n_it_succ"], rep["n_hits"], "{rep:#}");
    assert_eq!(rep["n_it_fail"], 0, "{rep:#}");

    // Keyed: the same rays every frame, answered from their own frame's
    // scene (the scene's state is in the key).
    let (keyed, _, rep) = go(Some("replay"), many, &[("RSA_REPLAY", "keyed")]);
    let rep = rep.unwrap();
    assert_eq!(keyed, stock, "keyed replay");
    assert_eq!(rep["valid"], true, "{rep:#}");
    assert!(rep.get("replay_conflicts").is_none(), "{rep:#}");

    let (verified, _, ver) = go(Some("verify"), many, &[]);
    let ver = ver.unwrap();
    assert_eq!(verified, stock, "verify");
    assert_eq!(ver["valid"], true, "{ver:#}");
    assert_eq!(ver["differences"], 0, "{ver:#}");
    assert_eq!(ver["compared"], rec["trace_queries"], "{ver:#}");
}
