//! The kd-tree's build time against Embree's and the bvh's, on the meshes
//! where it matters: a closed bumpy sphere (most triangles straddle the
//! planes that cut it), a soup of small random triangles, and a height
//! field; every build on one thread.
//!
//! `cargo test --release --test kd_build -- --ignored --nocapture`;
//! `KD_BUILD_SCENES` picks scenes (sphere, soup, field, the same with a
//! size, and Table 1 names, comma-separated), `KD_BUILD_ACCELS` the accelerator strings
//! (';'-separated, each built with `threads=1` unless it says otherwise),
//! `KD_BUILD_ROUNDS` the rounds (median of, default 3).
//!
//! Two times a build: T_B as the library reports it (wall time, what the
//! bench's `build xE` divides), and the CPU time of the whole process over
//! the build (all its threads, so Embree's too), which other processes on
//! a shared machine do not inflate; the ratios to Embree are of CPU times.

use cpu_time::ProcessTime;
use rsa::geometry::Vec3;
use rsa::run::Accel;
use rsa::scene::Scene;

mod common;
use common::{bumpy_sphere, height_field, Rng};

fn no_env(_: &str) -> Option<String> {
    None
}

/// `n` triangles in the unit box, each a random corner and two random
/// edges of about `edge`.
fn soup(n: usize, edge: f32) -> Scene {
    let mut r = Rng(0x9E37_79B9_7F4A_7C15);
    let mut xyz = Vec::with_capacity(3 * n);
    let mut idx = Vec::with_capacity(n);
    for i in 0..n {
        let a = r.v_in(edge, 1.0 - edge);
        let b = a + r.v_in(-edge, edge);
        let c = a + r.v_in(-edge, edge);
        xyz.extend([a, b, c].map(|v: Vec3| v.to_array()));
        let k = 3 * i as u32;
        idx.push([k, k + 1, k + 2]);
    }
    let mut s = Scene::new();
    s.add_triangles(&xyz, &idx).unwrap();
    s
}

fn size<T: std::str::FromStr>(text: &str) -> T {
    text.parse()
        .unwrap_or_else(|_| panic!("KD_BUILD_SCENES: a size, not {text:?}"))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The accelerator string with `threads=1` unless it names a count.
fn one_thread(text: &str) -> String {
    if text.contains("threads=") {
        text.to_string()
    } else if text.contains(':') {
        format!("{text},threads=1")
    } else {
        format!("{text}:threads=1")
    }
}

#[test]
#[ignore]
fn build_times_against_embree() {
    let scenes = std::env::var("KD_BUILD_SCENES").unwrap_or_else(|_| "sphere,soup,field".into());
    let accels: Vec<String> = std::env::var("KD_BUILD_ACCELS")
        .unwrap_or_else(|_| "bvh;kdtree;embree".into())
        .split(';')
        .map(one_thread)
        .collect();
    let rounds: usize = std::env::var("KD_BUILD_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let embree = accels.iter().position(|a| a.starts_with("embree"));
    println!(
        "median of {rounds} interleaved rounds: T_B (wall) ms, process CPU ms, x = CPU / CPU of {}",
        embree.map_or("(no embree)", |i| accels[i].as_str())
    );
    for name in scenes.split(',') {
        let scene = match name {
            "sphere" => bumpy_sphere(494),
            "soup" => soup(100_000, 0.01),
            "field" => height_field(401),
            // Other sizes: sphereN (2 N^2 triangles), fieldN (2 (N - 1)^2),
            // soupN (N triangles, the edge scaled with the spacing).
            t if t.starts_with("sphere") => bumpy_sphere(size(&t[6..])),
            t if t.starts_with("field") => height_field(size(&t[5..])),
            t if t.starts_with("soup") => {
                let n: usize = size(&t[4..]);
                soup(n, 0.01 * (100_000.0 / n as f32).cbrt())
            }
            t => rsa::spd::load::to_scene(&rsa::spd::load::load(t).unwrap()).unwrap(),
        };
        let mut t = vec![Vec::new(); accels.len()];
        let mut cpu = vec![Vec::new(); accels.len()];
        let mut details = vec![String::new(); accels.len()];
        for _ in 0..rounds {
            for (i, text) in accels.iter().enumerate() {
                let c = ProcessTime::now();
                let a = Accel::build_with_env(&scene, Some(text), &no_env)
                    .unwrap_or_else(|e| panic!("{text}: {e}"));
                cpu[i].push(c.elapsed().as_secs_f64() * 1e3);
                t[i].push(a.build_seconds() * 1e3);
                let d = a.output().details;
                if let Some(c) = d.get("sah_cost") {
                    details[i] = format!(
                        "SAH {:.4}, depth {}, N_ER {}, limited {}/{}",
                        c.as_f64().unwrap_or(0.0),
                        d["depth"],
                        d["references"],
                        d["leaves"]["depth_limited"],
                        d["leaves"]["budget_limited"]
                    );
                }
                if let Some(ms) = d.get("build_ms") {
                    details[i] += &format!(
                        ", ms: refs {:.1}, binary {:.1}, collapse {:.1}",
                        ms["refs"].as_f64().unwrap_or(0.0),
                        ms["binary_sah"].as_f64().unwrap_or(0.0),
                        ms["collapse"].as_f64().unwrap_or(0.0)
                    );
                }
            }
        }
        let med: Vec<f64> = t.into_iter().map(median).collect();
        let cpu: Vec<f64> = cpu.into_iter().map(median).collect();
        for (i, text) in accels.iter().enumerate() {
            let x = embree.map_or(String::new(), |e| format!("{:6.2}x", cpu[i] / cpu[e]));
            println!(
                "{name:<9} {:>7} obj  {text:<22} {:>8.1} ms {:>8.1} ms CPU {x}  {}",
                scene.len(),
                med[i],
                cpu[i],
                details[i]
            );
        }
    }
}
