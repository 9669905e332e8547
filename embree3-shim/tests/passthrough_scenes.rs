//! The passthrough trace's keys: a query is its ray, its kind, the ray's
//! mask and the scene asked (in its state at its last commit), so that
//! keyed replay and verify, which look answers up by key, tell apart the
//! same ray shot at two scenes (tests/c/two_scenes.c) or at one scene
//! before and after a change (the conformance program's filter and
//! detach), and a trace keyed by the ray alone is refused.

mod shim;

use std::path::Path;

use rsa::ideal::{Recorder, Trace};
use rsa::stats::QueryKind;
use shim::{compile, require, run, text, work};

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Runs `exe` under the shim in `mode` (with `RSA_REPLAY=replay`) on
/// `trace`: its output and report.
fn under(
    dir: &Path,
    exe: &Path,
    mode: &str,
    replay: &str,
    trace: &Path,
) -> (String, serde_json::Value) {
    let json = dir.join(format!("{mode}-{replay}.json"));
    let o = run(
        dir,
        exe,
        Some("embree"),
        &[
            ("RSA_MODE", mode),
            ("RSA_REPLAY", replay),
            ("RSA_COUNT", "on"),
            ("RSA_TRACE", trace.to_str().unwrap()),
            ("RSA_REPORT", json.to_str().unwrap()),
        ],
    );
    (text(&o), report(&json))
}

#[test]
fn the_same_rays_at_two_scenes_are_answered_each_from_its_own() {
    let test = "the_same_rays_at_two_scenes_are_answered_each_from_its_own";
    if !require(test) {
        return;
    }
    let dir = work("scenes");
    let exe = compile(&dir, "two_scenes.c");
    let trace = dir.join("two_scenes.rsat");
    let stock = text(&run(&dir, &exe, None, &[]));
    // Scenes A and B answer the same ray differently, and so do A and C
    // (C: A's triangles with another mask) for a ray of mask 1.
    let line = |s: &str| {
        stock
            .lines()
            .find(|l| l.starts_with(s))
            .unwrap_or_else(|| panic!("no {s:?} in {stock}"))
            .split(": ")
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_ne!(
        line("ray 1 mask ffffffff scene A"),
        line("ray 1 mask ffffffff scene B")
    );
    assert_ne!(line("ray 1 mask 1 scene A"), line("ray 1 mask 1 scene C"));
    assert_eq!(
        line("ray 1 mask ffffffff scene A"),
        line("ray 1 mask ffffffff scene C")
    );

    let (recorded, rec) = under(&dir, &exe, "record", "sequence", &trace);
    assert_eq!(recorded, stock, "record");
    assert_eq!(rec["valid"], true, "{rec:#}");
    let queries = rec["trace_queries"].as_u64().unwrap();
    assert_eq!(queries, 5 * 2 * 3 * 2, "{rec:#}");

    // Each entry says which scene asked (1, 2, 3: the order of first
    // commits) and with which mask, beside Embree's answer.
    let t = Trace::read(&trace).unwrap();
    assert_eq!(
        t.header.extra,
        rsa_embree3::passthrough::answer::ANSWER_BYTES
    );
    let word = |e: usize, w: usize| {
        let b = &t.extra[e * t.header.extra as usize + 4 * w..][..4];
        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
    };
    let scenes: Vec<u32> = (0..6).map(|e| word(2 * e, 10)).collect();
    assert_eq!(scenes, [1, 2, 3, 1, 2, 3]);
    let masks: Vec<u32> = (0..6).map(|e| word(2 * e, 11)).collect();
    assert_eq!(masks, [!0, !0, !0, 1, 1, 1]);

    for replay in ["keyed", "sequence"] {
        let (replayed, rep) = under(&dir, &exe, "replay", replay, &trace);
        assert_eq!(
            replayed, stock,
            "{replay} replay: each answer from its own scene"
        );
        assert_eq!(rep["valid"], true, "{rep:#}");
        assert_eq!(rep["embree_query_calls"], 0, "{rep:#}");
        assert_eq!(rep["replay_answered"], queries, "{rep:#}");
        assert!(rep.get("replay_conflicts").is_none(), "{rep:#}");
    }
    let (verified, ver) = under(&dir, &exe, "verify", "sequence", &trace);
    assert_eq!(verified, stock);
    assert_eq!(ver["valid"], true, "{ver:#}");
    assert_eq!(ver["compared"], queries, "{ver:#}");
    assert_eq!(ver["unmatched"], 0, "{ver:#}");
    assert_eq!(ver["differences"], 0, "{ver:#}");

    // A trace of the same scene keyed by the ray alone (as an earlier
    // rsa_embree3 wrote them: 40 bytes of answer) is refused, saying why.
    let old = dir.join("ray_keyed.rsat");
    let r = Recorder::create_extra(
        &old,
        t.header.scene_hash,
        t.header.n_obj,
        &t.header.accel,
        rsa_embree3::passthrough::answer::ANSWER_BYTES_RAY_KEYED,
    )
    .unwrap();
    let ray = rsa::geometry::Ray::new(
        rsa::geometry::Vec3::ZERO,
        rsa::geometry::Vec3::Z,
        0.0,
        f32::INFINITY,
    );
    r.push_extra(
        &ray,
        QueryKind::Closest,
        rsa::geometry::NO_HIT,
        f32::NAN,
        &[0; 40],
    );
    r.close().unwrap();
    let (_, refused) = under(&dir, &exe, "replay", "keyed", &old);
    assert_eq!(refused["valid"], false, "{refused:#}");
    let msg = refused["error"].as_str().unwrap();
    assert!(
        msg.contains("keyed by the ray alone") && msg.contains("record the trace again"),
        "{msg}"
    );
    assert_eq!(refused["embree_query_calls"], 0);
}

/// The conformance program asks the same rays with other masks, after a
/// filter function is set and after a geometry is detached: keyed replay
/// gives every answer back (but for its filter's count of rejections,
/// which a replay never calls) and verify finds no difference (8 of 34
/// when the key was the ray alone).
#[test]
fn the_conformance_program_verifies_and_replays_keyed_without_confusion() {
    let test = "the_conformance_program_verifies_and_replays_keyed_without_confusion";
    if !require(test) {
        return;
    }
    let dir = work("scenes-conformance");
    let exe = compile(&dir, "conformance.c");
    let trace = dir.join("conformance.rsat");
    let stock = text(&run(&dir, &exe, None, &[]));
    let (recorded, rec) = under(&dir, &exe, "record", "sequence", &trace);
    assert_eq!(recorded, stock);
    let queries = rec["trace_queries"].as_u64().unwrap();
    let (replayed, rep) = under(&dir, &exe, "replay", "keyed", &trace);
    let differ: Vec<(&str, &str)> = stock
        .lines()
        .zip(replayed.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(differ, [("rejected 1", "rejected 0")], "keyed replay");
    assert_eq!(rep["valid"], true, "{rep:#}");
    assert!(rep.get("replay_conflicts").is_none(), "{rep:#}");
    let (_, ver) = under(&dir, &exe, "verify", "sequence", &trace);
    assert_eq!(ver["compared"], queries, "{ver:#}");
    assert_eq!(ver["differences"], 0, "{ver:#}");
    assert_eq!(ver["ties"], 0, "{ver:#}");
}
