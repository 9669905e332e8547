//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use rsa::geometry::{Ray, Vec3};
use rsa::scene::Scene;

/// The reference data folder (`../shared` beside the checkout, or
/// `$RAYSHOOT_SHARED`), when it is there. A user's checkout has none: tests
/// that need it say that they skipped.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("RAYSHOOT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"));
    dir.join("spd/scenes").is_dir().then_some(dir)
}

/// The path of a reference NFF file such as `balls4`, or `None` after
/// printing why the caller skips.
pub fn reference_scene(name: &str) -> Option<PathBuf> {
    match shared_dir() {
        Some(d) => Some(d.join("spd/scenes").join(format!("{name}.nff"))),
        None => {
            eprintln!(
                "SKIPPED: reference scenes not found (set RAYSHOOT_SHARED or put shared/ beside the checkout)"
            );
            None
        }
    }
}

/// The ten scenes of the paper's Table 1 (not every test uses them).
#[allow(unused_imports)]
pub use rsa::spd::generate::TABLE1;

/// Rays from around a scene's box towards random points in it.
pub fn rays_for(scene: &Scene, n: usize) -> Vec<Ray> {
    let b = scene.bounds();
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let e = b.extent() * 1.5;
            let o = b.center() + (Vec3::new(rnd(), rnd(), rnd()) - 0.5) * e;
            let t = b.lo + Vec3::new(rnd(), rnd(), rnd()) * b.extent();
            Ray::new(
                o,
                t - o,
                1e-4,
                if rnd() < 0.5 { 1.0 } else { f32::INFINITY },
            )
        })
        .collect()
}

/// The invariants of METHOD.md between the parameters of one run: an
/// elementary node is empty or not, every object that can be hit is
/// referenced at least once (zero-area ones are placed nowhere), a query
/// visits at least one node, and the elementary (empty) nodes visited are
/// among those visited.
pub fn assert_method_invariants(what: &str, o: &rsa::report::Output) {
    assert!(o.n_ee <= o.n_e, "{what}: N_EE {} > N_E {}", o.n_ee, o.n_e);
    assert!(
        o.n_er >= o.n_obj - o.n_degenerate,
        "{what}: N_ER {} < N_OBJ {} - n_degenerate {}",
        o.n_er,
        o.n_obj,
        o.n_degenerate
    );
    assert!(o.n_ts >= 1.0, "{what}: N_TS {} < 1", o.n_ts);
    assert!(
        o.n_ets <= o.n_ts,
        "{what}: N_ETS {} > N_TS {}",
        o.n_ets,
        o.n_ts
    );
    assert!(
        o.n_eets <= o.n_ets,
        "{what}: N_EETS {} > N_ETS {}",
        o.n_eets,
        o.n_ets
    );
}

/// The paper's parameters as a run report's JSON and a table row's name
/// them, in the order of its Table 1: N_OBJ, Sigma, Delta, Theta, T_B and
/// T_R.
pub const PARAMS: [&str; 14] = [
    "n_obj", "n_g", "n_e", "n_ee", "n_er", "r_itm", "n_ts", "n_ets", "n_eets", "theta_a",
    "theta_it", "theta_ts", "t_b", "t_r",
];

/// A xorshift generator of the tests' random scenes: the same scene for
/// the same seed (not 0), on every machine.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1), on a grid of 2^-24.
    pub fn f(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A point in the unit cube.
    pub fn v(&mut self) -> Vec3 {
        Vec3::new(self.f(), self.f(), self.f())
    }

    /// A point in the cube [lo, hi]^3.
    pub fn v_in(&mut self, lo: f32, hi: f32) -> Vec3 {
        self.v() * (hi - lo) + Vec3::splat(lo)
    }

    /// A coordinate on a coarse grid, so that many objects share planes.
    pub fn g(&mut self) -> f32 {
        (self.f() * 8.0).floor() / 8.0
    }
}

/// A tmpfs of `size` mounted on `dir`, unmounted when dropped; `None`
/// (after saying why the caller skips) when this process may not mount.
pub struct Mount(PathBuf);

impl Mount {
    pub fn tmpfs(dir: &std::path::Path, size: &str) -> Option<Mount> {
        std::fs::create_dir_all(dir).unwrap();
        let o = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .output();
        match o {
            Ok(o) if o.status.success() => Some(Mount(dir.to_path_buf())),
            Ok(o) => {
                println!(
                    "SKIPPED: cannot mount a tmpfs: {}",
                    String::from_utf8_lossy(&o.stderr).trim()
                );
                None
            }
            Err(e) => {
                println!("SKIPPED: cannot run mount: {e}");
                None
            }
        }
    }

    pub fn read_only(&self) -> bool {
        let o = std::process::Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(&self.0)
            .output()
            .unwrap();
        if !o.status.success() {
            println!(
                "SKIPPED: cannot remount read-only: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            );
        }
        o.status.success()
    }
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

/// A sphere of radius 1 with bumps, `2 * n * (n - 1)` triangles (the
/// poles' zero-area ones left out).
pub fn bumpy_sphere(n: u32) -> Scene {
    let mut xyz = Vec::with_capacity(((n + 1) * (n + 1)) as usize);
    for j in 0..=n {
        let th = std::f32::consts::PI * j as f32 / n as f32;
        for i in 0..=n {
            let ph = 2.0 * std::f32::consts::PI * i as f32 / n as f32;
            let r = 1.0 + 0.05 * (12.0 * th).sin() * (12.0 * ph).sin();
            xyz.push([
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ]);
        }
    }
    let mut idx = Vec::with_capacity((2 * n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
            // Skip the zero-area triangles at the poles.
            if j != 0 {
                idx.push([a, b, d]);
            }
            if j != n - 1 {
                idx.push([a, d, c]);
            }
        }
    }
    let mut s = Scene::new();
    s.add_triangles(&xyz, &idx).unwrap();
    s
}

/// A folded height field of `2 (n - 1)^2` triangles over the unit square.
pub fn height_field(n: usize) -> Scene {
    let mut xyz = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let (u, v) = (i as f32 / (n - 1) as f32, j as f32 / (n - 1) as f32);
            let h = 0.1 * ((u * 40.0).sin() * (v * 37.0).cos()) + 0.3 * (u * 3.0).sin();
            xyz.push([u, v, h]);
        }
    }
    let mut idx = Vec::with_capacity(2 * (n - 1) * (n - 1));
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32, a + n as u32 + 1);
            idx.push([a, b, d]);
            idx.push([a, d, c]);
        }
    }
    let mut s = Scene::new();
    s.add_triangles(&xyz, &idx).unwrap();
    s
}

/// The triangles of an `n` x `n` grid of quads whose `(n + 1)^2`
/// vertices are numbered row by row, two a quad.
pub fn grid_triangles(n: u32) -> Vec<[u32; 3]> {
    let mut idx = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            idx.push([a, a + 1, a + n + 2]);
            idx.push([a, a + n + 2, a + n + 1]);
        }
    }
    idx
}
