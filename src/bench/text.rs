//! The benchmark's output as text: a header naming the machine and how
//! Embree was used, then one aligned table per section.

use std::fmt::Write as _;

use super::measure::Row;
use super::report::Report;
use super::table::{num, ratio, spread, Align, Table};

const L: Align = Align::Left;
const R: Align = Align::Right;

fn check_cell(r: &Row) -> String {
    let mut s = match (&r.error, &r.check) {
        (Some(e), _) => format!("FAILED: {e}"),
        (None, Some(c)) => c.verdict(),
        (None, None) => "unchecked".into(),
    };
    if r.unstable_runs > 0 {
        let _ = write!(s, "; {} timed runs gave other hit counts", r.unstable_runs);
    }
    s
}

fn bytes(r: &Row) -> String {
    match r.bytes_per_prim {
        Some(b) => num(b),
        None => "n/a".into(),
    }
}

/// The machine's own two threads / one, one line.
pub fn ceiling(c: &[super::ceiling::Ceiling]) -> String {
    let parts: Vec<String> = c
        .iter()
        .map(|c| {
            let r = &c.two_over_one;
            let what = match c.bytes {
                0 => c.probe.to_string(),
                b => format!("{} in {} MiB", c.probe, b >> 20),
            };
            format!("{what} {:.2} ({:.2}-{:.2})", r.median, r.min, r.max)
        })
        .collect();
    format!(
        "2 threads / 1 with no ray shooting (what two threads get here at all): {}",
        parts.join(", ")
    )
}

/// The whole report.
pub fn render(rep: &Report) -> String {
    let mut s = String::new();
    let st = &rep.settings;
    let _ = writeln!(s, "rayshoot bench: {}", rep.command);
    let _ = writeln!(s, "machine: {}", rep.machine.summary());
    if !rep.two_thread_ceiling.is_empty() {
        let _ = writeln!(s, "         {}", ceiling(&rep.two_thread_ceiling));
    }
    let _ = writeln!(
        s,
        "embree:  Debian's Embree {} ({}, tasking {}), as the RSA `{}`: one ray per rtcIntersect1 / rtcOccluded1",
        rep.embree.version, rep.embree.library, rep.embree.tasking_system, rep.embree.accel
    );
    for p in &rep.embree.primitives {
        let _ = writeln!(s, "         {p}");
    }
    let _ = writeln!(
        s,
        "runs:    {} interleaved rounds (order rotated per round), single-threaded shooting and builds; \
         every cell is the median with (min-max) over the rounds; ratios are taken round by round",
        st.rounds
    );
    if !rep.scenes.is_empty() {
        let _ = writeln!(
        s,
        "lists:   the queries of the SPD testing procedure at image size {} ({}x{} eye rays, depth 5), traced once with `{}`, \
         kept in memory, checked against Embree before any timing",
        st.size,
        st.size + 1,
        st.size + 1,
        st.list_accel
    );
    }
    let _ = writeln!(
        s,
        "columns: T_B build ms; T_RSA ms to shoot the whole list (closest for eye/secondary, occluded for shadow), counting off, \
         as the shooting thread's CPU time; xEmbree = T_RSA / the T_RSA of Embree called straight (its row below), x wrapped = T_RSA / Embree's T_RSA through this library's Accel wrapper; build xE = T_B / Embree's T_B; on/off = T_RSA counting on / off; \
         2T/1T = throughput from 2 threads at once / 1 thread, in wall-clock time; B/prim = memory_bytes() / N_OBJ"
    );
    let _ = writeln!(
        s,
        "         `{}` is Embree called straight, without this library's Accel wrapper (counters, ray check, hit fix-up)",
        super::measure::DIRECT
    );
    s.push('\n');

    if !rep.scenes.is_empty() {
        let _ = writeln!(s, "SPD scenes");
        let mut t = Table::new(&[
            ("scene", L),
            ("N_OBJ", R),
            ("tri", R),
            ("poly", R),
            ("sph", R),
            ("cone", R),
            ("Embree tri", R),
            ("Embree user", R),
            ("queries", R),
            ("eye", R),
            ("shadow", R),
            ("refl", R),
            ("refr", R),
            ("trace s", R),
        ]);
        for sc in &rep.scenes {
            let q = |k: &str| sc.query_kinds.get(k).copied().unwrap_or(0).to_string();
            t.row(vec![
                sc.name.clone(),
                sc.n_obj.to_string(),
                sc.kinds.triangles.to_string(),
                sc.kinds.polygons.to_string(),
                sc.kinds.spheres.to_string(),
                sc.kinds.cones.to_string(),
                sc.embree.triangles.to_string(),
                sc.embree.user_primitives.to_string(),
                sc.queries.to_string(),
                q("eye"),
                q("shadow"),
                q("reflection"),
                q("refraction"),
                num(sc.list_seconds),
            ]);
        }
        s.push_str(&t.render());
        s.push('\n');

        let _ = writeln!(s, "SPD scenes: times");
        let mut t = Table::new(&[
            ("scene", L),
            ("RSA", L),
            ("T_B ms", R),
            ("T_RSA ms", R),
            ("Mrays/s", R),
            ("xEmbree", R),
            ("x wrapped", R),
            ("build xE", R),
            ("on/off", R),
            ("2T/1T", R),
            ("B/prim", R),
            ("check", L),
        ]);
        for sc in &rep.scenes {
            for r in &sc.rows {
                t.row(vec![
                    sc.name.clone(),
                    r.rsa.clone(),
                    spread(r.build, 1e3, num),
                    spread(r.t_rsa, 1e3, num),
                    spread(r.mrays, 1.0, num),
                    spread(r.vs_reference(), 1.0, ratio),
                    spread(r.vs_embree, 1.0, ratio),
                    spread(r.build_vs_embree, 1.0, ratio),
                    spread(r.counting_ratio, 1.0, ratio),
                    spread(r.two_threads, 1.0, ratio),
                    bytes(r),
                    check_cell(r),
                ]);
            }
        }
        s.push_str(&t.render());
        s.push('\n');

        let _ = writeln!(s, "SPD scenes: per RSA over all scenes (of the medians)");
        let mut t = Table::new(&[
            ("RSA", L),
            ("scenes", R),
            ("geomean xEmbree", R),
            ("worst xEmbree", L),
            ("geomean build xE", R),
            ("worst on/off", L),
            ("worst 2T/1T", L),
            ("wrong on", L),
        ]);
        let at = |w: &Option<(f64, String)>| match w {
            Some((x, at)) => format!("{} {at}", ratio(*x)),
            None => "n/a".into(),
        };
        for sm in &rep.summary {
            t.row(vec![
                sm.rsa.clone(),
                sm.scenes.to_string(),
                ratio(sm.geomean_vs_embree),
                at(&sm.worst_vs_embree),
                ratio(sm.geomean_build_vs_embree),
                at(&sm.worst_counting_ratio),
                at(&sm.worst_two_threads),
                if sm.wrong.is_empty() {
                    "-".into()
                } else {
                    sm.wrong.join(" ")
                },
            ]);
        }
        s.push_str(&t.render());
        s.push('\n');
    }

    if let Some(sw) = &rep.sweep {
        let _ = writeln!(
            s,
            "Triangle-mesh sweep: the SPD teapot as a pure triangle mesh (checkerboard squares cut in two); \
             {} rays per mesh: camera corner rays (closest), random rays from inside the box (half closest, half occluded on a random segment); counting off",
            sw.points.first().map_or(0, |p| p.queries)
        );
        let mut t = Table::new(&[
            ("teapot", R),
            ("triangles", R),
            ("RSA", L),
            ("T_B ms", R),
            ("build xE", R),
            ("ns/ray", R),
            ("Mrays/s", R),
            ("xEmbree", R),
            ("B/prim", R),
            ("check", L),
        ]);
        for p in &sw.points {
            for r in &p.rows {
                t.row(vec![
                    p.teapot_size.to_string(),
                    p.triangles.to_string(),
                    r.rsa.clone(),
                    spread(r.build, 1e3, num),
                    spread(r.build_vs_embree, 1.0, ratio),
                    spread(r.t_rsa, 1e9 / p.queries.max(1) as f64, num),
                    spread(r.mrays, 1.0, num),
                    spread(r.vs_reference(), 1.0, ratio),
                    bytes(r),
                    check_cell(r),
                ]);
            }
        }
        s.push_str(&t.render());
        s.push('\n');
        let _ = writeln!(
            s,
            "Sweep: alpha of T_RSA per ray ~ N^alpha (least squares of log T against log N)"
        );
        let mut t = Table::new(&[
            ("RSA", L),
            ("alpha", R),
            ("alpha per round (min-max)", R),
            ("r2", R),
            ("points", R),
        ]);
        for a in &sw.alpha {
            t.row(vec![
                a.rsa.clone(),
                a.fit.map_or("n/a".into(), |f| format!("{:.3}", f.alpha)),
                a.per_round.map_or("n/a".into(), |p| {
                    format!("{:.3} ({:.3}-{:.3})", p.median, p.min, p.max)
                }),
                a.fit.map_or("n/a".into(), |f| format!("{:.3}", f.r2)),
                a.fit.map_or("0".into(), |f| f.points.to_string()),
            ]);
        }
        s.push_str(&t.render());
        s.push('\n');
    }

    let _ = writeln!(s, "Targets (worst median over where each applies)");
    let mut t = Table::new(&[
        ("target", L),
        ("limit", R),
        ("measured", R),
        ("met", L),
        ("where", L),
    ]);
    for tc in &rep.targets {
        t.row(vec![
            tc.target.clone(),
            format!("{} {}", tc.relation, tc.limit),
            tc.measured.map_or("n/a".into(), |x| format!("{x:.3}")),
            match tc.met {
                Some(true) => "yes".into(),
                Some(false) => "NO".into(),
                None => "-".into(),
            },
            tc.at.clone(),
        ]);
    }
    s.push_str(&t.render());
    let _ = writeln!(s, "\ntotal {:.0} s", rep.seconds);
    s
}
