//! A smoke test of `rayshoot bench` at tiny sizes: the harness runs end to
//! end (ray lists, checks against Embree, interleaved rounds, the sweep and
//! its fit, the 2-thread check, the tables, the JSON), every column is
//! printed and every ratio is finite. It asserts nothing about speed: the
//! benchmark measures, it does not judge in a test.

#[path = "common/embree_install.rs"]
mod embree_install;

use std::process::Command;

use rsa::bench::{self, Config};

fn tiny() -> Config {
    let mut c = Config::quick();
    // balls1: spheres and a polygon; gears1: concave 144-gons; teapot2:
    // triangles and squares.
    c.scenes = vec!["balls1".into(), "gears1".into(), "teapot2".into()];
    c.accels = vec!["naive".into(), "grid".into(), "bvh".into(), "kdtree".into()];
    c.size = 8;
    c.rounds = 2;
    c.sweep_max = 4_000;
    c.sweep_points = 3;
    c.sweep_rays = 2_000;
    c.threads_check = true;
    c
}

#[test]
fn bench_runs_and_prints_every_column() {
    if !embree_install::require("bench_runs_and_prints_every_column") {
        return;
    }
    let report = bench::run(&tiny(), &mut |_| {}).expect("the benchmark runs");
    let text = bench::text::render(&report);
    for column in [
        "T_B ms",
        "T_RSA ms",
        "Mrays/s",
        "xEmbree",
        "x wrapped",
        "build xE",
        "on/off",
        "2T/1T",
        "B/prim",
        "check",
        "ns/ray",
        "alpha",
        "Targets",
        "machine:",
        "embree:",
        "user geometry",
        "ear clipping",
    ] {
        assert!(text.contains(column), "no '{column}' in:\n{text}");
    }
    assert_eq!(report.scenes.len(), 3);
    for sc in &report.scenes {
        // Four RSAs, Embree, straight Embree.
        assert_eq!(sc.rows.len(), 6, "{}", sc.name);
        assert!(sc.queries > 0);
        for r in &sc.rows {
            assert!(r.error.is_none(), "{} {}: {:?}", sc.name, r.rsa, r.error);
            let c = r.check.as_ref().expect("checked");
            assert!(c.ok(), "{} {}: {}", sc.name, r.rsa, c.verdict());
            for (what, s) in [
                ("T_RSA", r.t_rsa),
                ("Mrays/s", r.mrays),
                ("xEmbree", r.vs_direct),
                ("x wrapped", r.vs_embree),
                ("2T/1T", r.two_threads),
            ] {
                let s = s.unwrap_or_else(|| panic!("{} {}: no {what}", sc.name, r.rsa));
                assert!(
                    s.median.is_finite()
                        && s.median > 0.0
                        && s.min <= s.median
                        && s.median <= s.max,
                    "{} {}: {what} {s:?}",
                    sc.name,
                    r.rsa
                );
                // Two threads / one twice a round.
                assert_eq!(s.n, if what == "2T/1T" { 4 } else { 2 }, "{what}");
            }
            if r.rsa == bench::measure::DIRECT {
                let own = r.vs_direct.expect("the straight row's own ratio");
                assert_eq!((own.min, own.max), (1.0, 1.0), "{}", sc.name);
            }
            if r.rsa != bench::measure::DIRECT {
                // Counting on / off: both sides timed chunk by chunk in
                // each round, with the same answers as the plain runs.
                let (on, off) = (&r.samples.count_on, &r.samples.count_on_paired_off);
                assert!(
                    on.len() == 2 && off.len() == 2 && on.iter().chain(off).all(|&t| t > 0.0),
                    "{} {}: {on:?} {off:?}",
                    sc.name,
                    r.rsa
                );
                assert_eq!(r.unstable_runs, 0, "{} {}", sc.name, r.rsa);
            }
            {
                // Two threads / one: both sides timed chunk by chunk too,
                // twice a round.
                let (one, two) = (&r.samples.two_threads_paired_one, &r.samples.two_threads);
                assert!(
                    one.len() == 4 && two.len() == 4 && one.iter().chain(two).all(|&t| t > 0.0),
                    "{} {}: {one:?} {two:?}",
                    sc.name,
                    r.rsa
                );
            }
            if r.rsa != bench::measure::DIRECT {
                for s in [r.build, r.counting_ratio] {
                    assert!(
                        s.is_some_and(|s| s.median.is_finite()),
                        "{} {}",
                        sc.name,
                        r.rsa
                    );
                }
            }
        }
    }
    let gears = &report.scenes[1];
    assert!(gears.embree.polygons_triangulated > 0);
    assert!(gears.embree.triangles > gears.kinds.polygons as u64);
    let balls = &report.scenes[0];
    assert_eq!(balls.embree.user_primitives as usize, balls.kinds.spheres);

    // What two threads get at all here, beside what the RSAs get.
    assert_eq!(report.two_thread_ceiling.len(), 3);
    assert!(text.contains("pointer chase in 2 MiB"), "{text}");
    assert!(text.contains("arithmetic"), "{text}");
    for c in &report.two_thread_ceiling {
        assert!(
            c.two_over_one.median.is_finite() && c.two_over_one.median > 0.0,
            "{c:?}"
        );
    }
    let sweep = report.sweep.as_ref().expect("the sweep ran");
    assert_eq!(sweep.points.len(), 3);
    // Two threads on the largest mesh only.
    let last = sweep.points.len() - 1;
    for (k, p) in sweep.points.iter().enumerate() {
        for r in &p.rows {
            assert_eq!(r.two_threads.is_some(), k == last, "mesh {k} {}", r.rsa);
        }
    }
    assert!(sweep
        .points
        .windows(2)
        .all(|w| w[0].triangles < w[1].triangles));
    // naive is left out of the sweep: grid, bvh, kdtree, Embree, straight Embree.
    assert_eq!(sweep.alpha.len(), 5);
    for a in &sweep.alpha {
        let f = a.fit.unwrap_or_else(|| panic!("{}: no fit", a.rsa));
        assert!(f.alpha.is_finite() && f.points == 3, "{}: {f:?}", a.rsa);
    }
    assert!(report
        .targets
        .iter()
        .all(|t| t.measured.is_some_and(f64::is_finite)));

    let json: serde_json::Value = serde_json::from_str(&report.to_json()).expect("valid JSON");
    assert!(json["scenes"][0]["rows"][0]["vs_embree"]["median"].is_number());
    assert!(json["scenes"][0]["rows"][0]["vs_direct"]["median"].is_number());
    assert!(json["sweep"]["alpha"][0]["fit"]["alpha"].is_number());
}

#[test]
fn the_command_line_runs_and_writes_json() {
    if !embree_install::require("the_command_line_runs_and_writes_json") {
        return;
    }
    let dir = std::env::temp_dir().join(format!("rsa-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("bench.json");
    let out = Command::new(env!("CARGO_BIN_EXE_rayshoot"))
        .args([
            "bench", "--quick", "--scenes", "balls1", "--accel", "grid,bvh",
        ])
        .args(["--size", "4", "--rounds", "1", "--no-sweep", "--json"])
        .arg(&json)
        .output()
        .expect("rayshoot runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("balls1") && text.contains("xEmbree"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).expect("valid JSON");
    assert_eq!(v["scenes"][0]["rows"].as_array().map(Vec::len), Some(4));
    std::fs::remove_dir_all(&dir).ok();

    // Fewer than 5 rounds without --quick is bad usage.
    let out = Command::new(env!("CARGO_BIN_EXE_rayshoot"))
        .args(["bench", "--rounds", "2", "--no-sweep"])
        .output()
        .expect("rayshoot runs");
    assert_eq!(out.status.code(), Some(2));
}
