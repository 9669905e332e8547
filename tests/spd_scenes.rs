//! The NFF reader and the SPD generators against the reference scenes of
//! the SPD folder (`$RAYSHOOT_SHARED/spd/scenes`, or `../shared/spd/scenes`
//! next to the crate). Tests that need the files print `SKIPPED: ...` and
//! pass when the folder is absent (a user checkout has none); the others
//! need nothing but the crate.

use std::collections::HashMap;
use std::path::PathBuf;

use rsa::spd::generate::{self, KINDS, TABLE1};
use rsa::spd::nff::{self, Material, NffError, NffScene, Shape, P3};

fn scenes_dir() -> Option<PathBuf> {
    let dir = match std::env::var_os("RAYSHOOT_SHARED") {
        Some(s) => PathBuf::from(s).join("spd").join("scenes"),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/spd/scenes"),
    };
    if dir.join("balls4.nff").is_file() {
        Some(dir)
    } else {
        println!("SKIPPED: reference scenes not found at {}", dir.display());
        None
    }
}

fn reference(dir: &std::path::Path, name: &str) -> NffScene {
    let path = dir.join(format!("{name}.nff"));
    nff::read_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

// ---------------------------------------------------------------------------
// Comparison with tolerances

/// Tolerances for one scene: the files carry six significant digits, so a
/// value may be off by half a unit in its sixth digit (5e-6 relative), plus
/// a tiny absolute slack relative to the scene's size for values that are
/// zero up to rounding (such as -2.55836e-17 in tree11).
#[derive(Clone, Copy)]
struct Tol {
    abs: f64,
    rel: f64,
}

impl Tol {
    fn for_scene(s: &NffScene) -> Tol {
        let (lo, hi) = bounds(s);
        let size = (0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f64>().sqrt();
        Tol {
            abs: 1e-7 * size.max(1.0),
            rel: 6e-6,
        }
    }
    fn close(&self, a: f64, b: f64) -> bool {
        (a - b).abs() <= self.abs + self.rel * a.abs().max(b.abs())
    }
    fn close3(&self, a: P3, b: P3) -> bool {
        (0..3).all(|i| self.close(a[i], b[i]))
    }
    /// For unit normals: absolute 1e-5.
    fn close_dir(&self, a: P3, b: P3) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() <= 1e-5)
    }
    fn close_material(&self, a: &Material, b: &Material) -> bool {
        let (a, b) = (a.to_array(), b.to_array());
        (0..8).all(|i| self.close(a[i], b[i]))
    }
}

fn bounds(s: &NffScene) -> (P3, P3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut add = |p: P3, r: f64| {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i] - r);
            hi[i] = hi[i].max(p[i] + r);
        }
    };
    for o in &s.objects {
        match &o.shape {
            Shape::Sphere { center, radius } => add(*center, radius.abs()),
            Shape::Cone {
                base,
                base_radius,
                apex,
                apex_radius,
            } => {
                add(*base, base_radius.abs());
                add(*apex, apex_radius.abs());
            }
            Shape::Polygon { verts } | Shape::Patch { verts, .. } => {
                verts.iter().for_each(|v| add(*v, 0.0))
            }
        }
    }
    (lo, hi)
}

fn shapes_close(t: &Tol, a: &Shape, b: &Shape) -> bool {
    match (a, b) {
        (
            Shape::Sphere { center, radius },
            Shape::Sphere {
                center: c2,
                radius: r2,
            },
        ) => t.close3(*center, *c2) && t.close(*radius, *r2),
        (
            Shape::Cone {
                base,
                base_radius,
                apex,
                apex_radius,
            },
            Shape::Cone {
                base: b2,
                base_radius: br2,
                apex: a2,
                apex_radius: ar2,
            },
        ) => {
            t.close3(*base, *b2)
                && t.close(*base_radius, *br2)
                && t.close3(*apex, *a2)
                && t.close(*apex_radius, *ar2)
        }
        (Shape::Polygon { verts }, Shape::Polygon { verts: v2 }) => {
            cyclic_match(verts.len(), v2.len(), |i, j| t.close3(verts[i], v2[j]))
        }
        (
            Shape::Patch { verts, normals },
            Shape::Patch {
                verts: v2,
                normals: n2,
            },
        ) => cyclic_match(verts.len(), v2.len(), |i, j| {
            t.close3(verts[i], v2[j]) && t.close_dir(normals[i], n2[j])
        }),
        _ => false,
    }
}

/// Whether the two vertex cycles agree for some cyclic start (same
/// orientation).
fn cyclic_match(n: usize, m: usize, eq: impl Fn(usize, usize) -> bool) -> bool {
    n == m && (0..n).any(|k| (0..n).all(|i| eq(i, (i + k) % n)))
}

/// A point that represents the object, independent of the cyclic start.
fn key_point(s: &Shape) -> P3 {
    match s {
        Shape::Sphere { center, .. } => *center,
        Shape::Cone { base, apex, .. } => [
            (base[0] + apex[0]) / 2.0,
            (base[1] + apex[1]) / 2.0,
            (base[2] + apex[2]) / 2.0,
        ],
        Shape::Polygon { verts } | Shape::Patch { verts, .. } => {
            let mut c = [0.0; 3];
            for v in verts {
                for i in 0..3 {
                    c[i] += v[i] / verts.len() as f64;
                }
            }
            c
        }
    }
}

fn describe(s: &Shape) -> String {
    match s {
        Shape::Sphere { center, radius } => format!("s {center:?} {radius}"),
        Shape::Cone {
            base,
            base_radius,
            apex,
            apex_radius,
        } => format!("c {base:?} {base_radius} {apex:?} {apex_radius}"),
        Shape::Polygon { verts } => format!("p {} {:?}", verts.len(), &verts[..verts.len().min(4)]),
        Shape::Patch { verts, normals } => format!("pp {} {verts:?} {normals:?}", verts.len()),
    }
}

/// Everything that differs between a generated scene and a reference file,
/// objects matched up in any order.
fn compare(gen: &NffScene, reference: &NffScene) -> Vec<String> {
    let t = Tol::for_scene(reference);
    let mut problems = Vec::new();
    if !t.close3(gen.background, reference.background) {
        problems.push(format!(
            "background {:?} != {:?}",
            gen.background, reference.background
        ));
    }
    match (&gen.view, &reference.view) {
        (Some(a), Some(b)) => {
            if !(t.close3(a.from, b.from)
                && t.close3(a.at, b.at)
                && t.close3(a.up, b.up)
                && t.close(a.angle, b.angle)
                && t.close(a.hither, b.hither)
                && a.resolution == b.resolution)
            {
                problems.push(format!("view {a:?} != {b:?}"));
            }
        }
        (a, b) => problems.push(format!("view {a:?} != {b:?}")),
    }
    if gen.lights.len() != reference.lights.len()
        || gen
            .lights
            .iter()
            .zip(&reference.lights)
            .any(|(a, b)| !t.close3(a.pos, b.pos) || a.color.is_some() != b.color.is_some())
    {
        problems.push(format!("lights {:?} != {:?}", gen.lights, reference.lights));
    }
    if gen.materials.len() != reference.materials.len() {
        problems.push(format!(
            "{} distinct materials, the file has {}",
            gen.materials.len(),
            reference.materials.len()
        ));
    }
    if gen.counts() != reference.counts() {
        problems.push(format!(
            "counts {:?} != {:?}",
            gen.counts(),
            reference.counts()
        ));
    }

    // spatial hash of the reference objects
    let (lo, hi) = bounds(reference);
    let size = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max).max(1e-9);
    let cell = 1e-4 * size;
    let cell_of = |p: P3| -> [i64; 3] {
        [
            ((p[0] - lo[0]) / cell).floor() as i64,
            ((p[1] - lo[1]) / cell).floor() as i64,
            ((p[2] - lo[2]) / cell).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, o) in reference.objects.iter().enumerate() {
        grid.entry(cell_of(key_point(&o.shape)))
            .or_default()
            .push(i);
    }
    let mut used = vec![false; reference.objects.len()];
    let mut unmatched = Vec::new();
    let mut wrong_material = Vec::new();
    for (gi, o) in gen.objects.iter().enumerate() {
        let c = cell_of(key_point(&o.shape));
        let mut found = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        for &ri in list {
                            if !used[ri] && shapes_close(&t, &o.shape, &reference.objects[ri].shape)
                            {
                                found = Some(ri);
                                break 'search;
                            }
                        }
                    }
                }
            }
        }
        match found {
            Some(ri) => {
                used[ri] = true;
                if !t.close_material(gen.material_of(gi), reference.material_of(ri)) {
                    wrong_material.push((gi, ri));
                }
            }
            None => unmatched.push(gi),
        }
    }
    if !unmatched.is_empty() {
        problems.push(format!(
            "{} generated objects have no match in the file; the first ones:",
            unmatched.len()
        ));
        for &gi in unmatched.iter().take(5) {
            let s = &gen.objects[gi].shape;
            // the nearest reference object of the same type, for the diagnosis
            let kp = key_point(s);
            let nearest = reference
                .objects
                .iter()
                .enumerate()
                .filter(|(ri, r)| !used[*ri] && r.shape.keyword() == s.keyword())
                .map(|(_, r)| {
                    let q = key_point(&r.shape);
                    let d = (0..3).map(|i| (q[i] - kp[i]).powi(2)).sum::<f64>().sqrt();
                    (d, &r.shape)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            problems.push(format!("  object {gi}: {}", describe(s)));
            if let Some((d, r)) = nearest {
                problems.push(format!(
                    "    nearest unmatched in file (at {d:.3e}): {}",
                    describe(r)
                ));
            }
        }
        let left = used.iter().filter(|u| !**u).count();
        problems.push(format!("{left} objects of the file are not matched"));
    }
    if !wrong_material.is_empty() {
        problems.push(format!(
            "{} objects have another material; the first ones:",
            wrong_material.len()
        ));
        for &(gi, ri) in wrong_material.iter().take(5) {
            problems.push(format!(
                "  object {gi} {:?} vs file object {ri} {:?}",
                gen.material_of(gi),
                reference.material_of(ri)
            ));
        }
    }
    problems
}

// ---------------------------------------------------------------------------

#[test]
fn reference_files_parse_with_the_readme_counts() {
    let Some(dir) = scenes_dir() else { return };
    // scene, s, c, p, pp, total (README section "The ten scenes of Table 1")
    let table: [(&str, u64, u64, u64, u64, u64); 11] = [
        ("balls4", 7381, 0, 1, 0, 7382),
        ("balls4_pre2021", 7381, 0, 1, 0, 7382),
        ("gears4", 0, 0, 9345, 0, 9345),
        ("jacks4", 3510, 1755, 0, 0, 5265),
        ("lattice12", 2197, 6084, 0, 0, 8281),
        ("mount6", 4, 0, 8192, 0, 8196),
        ("rings7", 4200, 4200, 1, 0, 8401),
        ("sombrero2", 0, 0, 7938, 0, 7938),
        ("teapot12", 0, 0, 144, 9120, 9264),
        ("tetra6", 0, 0, 4096, 0, 4096),
        ("tree11", 4095, 4095, 1, 0, 8191),
    ];
    for (name, s, c, p, pp, total) in table {
        let text = std::fs::read_to_string(dir.join(format!("{name}.nff"))).unwrap();
        let t0 = std::time::Instant::now();
        let scene = nff::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
        let dt = t0.elapsed();
        println!("{name}: {} bytes parsed in {dt:?}", text.len());
        let n = scene.counts();
        assert_eq!(
            (n.spheres, n.cones, n.polygons, n.patches, n.total()),
            (s, c, p, pp, total),
            "{name}"
        );
        assert!(scene.view.is_some(), "{name}");
        assert!(!scene.lights.is_empty(), "{name}");
    }
    // a few facts of the README
    let gears = reference(&dir, "gears4");
    let faces = gears
        .objects
        .iter()
        .filter(|o| matches!(&o.shape, Shape::Polygon { verts } if verts.len() == 144))
        .count();
    assert_eq!(faces, 128);
    let transparent: std::collections::HashSet<usize> = gears
        .objects
        .iter()
        .filter(|o| gears.materials[o.material].t > 0.0)
        .map(|o| o.material)
        .collect();
    assert_eq!(transparent.len(), 13);
    assert_eq!(reference(&dir, "lattice12").materials.len(), 4);
    assert_eq!(
        reference(&dir, "jacks4").view.unwrap().resolution,
        [256, 256]
    );
}

#[test]
fn generators_reproduce_the_reference_files() {
    let Some(dir) = scenes_dir() else { return };
    let mut failures = Vec::new();
    for name in TABLE1 {
        let file = reference(&dir, name);
        let t0 = std::time::Instant::now();
        let gen = generate::builtin(name).expect("a built-in name").unwrap();
        let dt = t0.elapsed();
        let problems = compare(&gen, &file);
        println!(
            "{name}: generated {} objects in {dt:?}: {}",
            gen.objects.len(),
            if problems.is_empty() {
                "matches the file"
            } else {
                "DIFFERS"
            }
        );
        if !problems.is_empty() {
            failures.push(format!("{name}:\n  {}", problems.join("\n  ")));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn writer_reproduces_the_reference_files_byte_for_byte() {
    // The writer uses the SPD's layout and C's %g, so reading and writing a
    // reference file gives it back unchanged. The generators compute in the
    // SPD's order of operations, so on the platform the files were made on
    // (x86-64 with glibc's libm) their output is the file itself; other
    // libms may round a last bit differently (the tolerance comparison
    // above still applies there).
    let Some(dir) = scenes_dir() else { return };
    let strict = cfg!(all(
        target_arch = "x86_64",
        target_os = "linux",
        target_env = "gnu"
    ));
    let mut differ = Vec::new();
    for name in TABLE1.iter().copied().chain(["balls4_pre2021"]) {
        let text = std::fs::read_to_string(dir.join(format!("{name}.nff"))).unwrap();
        let again = nff::write(&nff::parse(&text).unwrap());
        assert!(
            again == text,
            "{name}: write(parse(file)) differs from the file"
        );
        if name.ends_with("pre2021") {
            continue;
        }
        let gen = nff::write(&generate::builtin(name).unwrap().unwrap());
        if gen != text {
            let first = gen
                .lines()
                .zip(text.lines())
                .enumerate()
                .find(|(_, (a, b))| a != b)
                .map(|(i, (a, b))| format!("line {}: generated '{a}', file '{b}'", i + 1))
                .unwrap_or_else(|| "lengths differ".to_string());
            differ.push(format!("{name}: {first}"));
        }
    }
    if !differ.is_empty() {
        println!(
            "generated text differs from the file:\n{}",
            differ.join("\n")
        );
        assert!(!strict, "generated text differs:\n{}", differ.join("\n"));
    } else {
        println!("all ten generated scenes are byte-identical to the files");
    }
}

#[test]
fn pre2021_balls_differ_only_in_one_cluster() {
    // The generator reproduces the fixed sphereflake; the old file differs
    // in the 90 spheres that the fix turned (README, balls4).
    let Some(dir) = scenes_dir() else { return };
    let old = reference(&dir, "balls4_pre2021");
    let gen = generate::generate("balls", 4).unwrap();
    let problems = compare(&gen, &old);
    let line = problems
        .iter()
        .find(|p| p.contains("generated objects have no match"))
        .expect("the old file should differ");
    assert!(line.starts_with("90 "), "{problems:?}");
}

#[test]
fn generator_counts_and_round_trips() {
    for kind in KINDS {
        for n in 1..=generate::table1_size(kind) {
            let expected = generate::expected_count(kind, n);
            if expected > 300_000 {
                continue;
            }
            let scene = generate::generate(kind, n).unwrap();
            assert_eq!(scene.objects.len() as u64, expected, "{kind}{n}");
            assert_eq!(scene.counts().total(), expected, "{kind}{n}");
            let text = nff::write(&scene);
            let back = nff::parse(&text).unwrap_or_else(|e| panic!("{kind}{n}: {e}"));
            assert_eq!(back.counts(), scene.counts(), "{kind}{n}");
            assert_eq!(back.materials.len(), scene.materials.len(), "{kind}{n}");
            assert_eq!(back.lights.len(), scene.lights.len(), "{kind}{n}");
            // same objects in the same order, up to %g rounding
            let t = Tol::for_scene(&scene);
            for (i, (a, b)) in scene.objects.iter().zip(&back.objects).enumerate() {
                assert!(
                    shapes_close(&t, &a.shape, &b.shape),
                    "{kind}{n} object {i}: {} vs {}",
                    describe(&a.shape),
                    describe(&b.shape)
                );
                assert_eq!(a.material, b.material, "{kind}{n} object {i}");
            }
            for (a, b) in scene.materials.iter().zip(&back.materials) {
                assert!(t.close_material(a, b), "{kind}{n}: {a:?} vs {b:?}");
            }
            // and writing the parsed scene again gives the same text
            assert_eq!(nff::write(&back), text, "{kind}{n}");
        }
    }
}

#[test]
fn generated_scenes_are_sound() {
    // properties the README states for the Table 1 scenes
    for name in TABLE1 {
        let s = generate::builtin(name).unwrap().unwrap();
        for o in &s.objects {
            match &o.shape {
                Shape::Sphere { radius, .. } => assert!(*radius > 0.0, "{name}"),
                Shape::Cone {
                    base,
                    base_radius,
                    apex,
                    apex_radius,
                } => {
                    assert!(*apex_radius > 0.0 && apex_radius <= base_radius, "{name}");
                    assert!(base != apex, "{name}");
                }
                Shape::Polygon { verts } => assert!(verts.len() >= 3, "{name}"),
                Shape::Patch { verts, normals } => {
                    assert_eq!(verts.len(), 3, "{name}");
                    for n in normals {
                        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                        assert!((l - 1.0).abs() < 1e-9, "{name}: normal {n:?}");
                    }
                }
            }
            assert!(o.material < s.materials.len());
        }
    }
}

fn err(text: &str) -> NffError {
    nff::parse(text).expect_err("malformed NFF should be rejected")
}

#[test]
fn malformed_nff_reports_the_line() {
    let head = "b 0 0 0\nv\nfrom 0 0 -5\nat 0 0 0\nup 0 1 0\nangle 45\nhither 1\nresolution 512 512\nl 1 1 1\n";
    // line 10 is the first after the header
    let cases: &[(&str, usize, &str)] = &[
        ("f 1 1 1 1 0 0 0 1\ns 0 0 0 abc\n", 11, "expected a number for the sphere radius, found 'abc'"),
        ("s 0 0 0 1\n\nq 1 2 3\n", 12, "unknown entity 'q'"),
        ("p 3\n0 0 0\n1 0 0\n", 12, "unexpected end of file in polygon (expected 1 more vertex)"),
        ("p 5\n0 0 0\n1 0 0\n0 1\n", 13, "unexpected end of file in polygon (expected 3 more vertices)"),
        ("s 1 1 1 1\np 2\n0 0 0\n1 1 1\n", 11, "polygon with 2 vertices"),
        ("pp -1\n", 10, "negative vertex count"),
        ("c 0 0 0 1\n0 0 nan 1\n", 11, "finite number for the cone apex centre"),
        ("c\n0 0 0 1\n0 0 1\n", 12, "unexpected end of file in cone"),
        ("l 1 2 3 0.5 x\n", 10, "a number for the light colour"),
        ("f 1 1 1 1 0 0 0\n", 10, "unexpected end of file in surface"),
        ("s 0 0 0 1 # fine\n# comment with p 3 inside\npp 3\n0 0 0 0 0 1\n1 0 0 0 0 1 0 1 0 0 0 one\n", 14, "found 'one'"),
    ];
    for &(body, line, msg) in cases {
        let text = format!("{head}{body}");
        let e = err(&text);
        assert_eq!(e.line(), Some(line), "{body:?}: {e}");
        assert!(e.to_string().contains(msg), "{body:?}: {e}");
        assert!(e.to_string().starts_with(&format!("line {line}: ")), "{e}");
    }
    // errors inside the view block
    let e = err("v\nfrom 0 0 0\nat 0 0 1\nup 0 1 0\nangel 45\n");
    assert_eq!(
        e.to_string(),
        "line 5: expected 'angle' in the view, found 'angel'"
    );
    let e =
        err("b 0 0 0\nv\nfrom 0 0 0\nat 0 0 1\nup 0 1 0\nangle 45\nhither 1\nresolution 512 x\n");
    assert_eq!(e.line(), Some(8));
    // reading a missing file names it
    let e = nff::read_file(std::path::Path::new("/nonexistent/scene.nff")).unwrap_err();
    assert!(e.line().is_none());
    assert!(e.to_string().contains("/nonexistent/scene.nff"), "{e}");
}

#[test]
fn truncated_reference_files_never_panic() {
    let Some(dir) = scenes_dir() else { return };
    for name in ["gears4", "teapot12", "jacks4"] {
        let text = std::fs::read(dir.join(format!("{name}.nff"))).unwrap();
        let mut x: u64 = 0x2545f4914f6cdd1d;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..60 {
            let cut = (next() % text.len() as u64) as usize;
            match nff::parse_bytes(&text[..cut]) {
                Ok(_) => {}
                Err(e) => assert!(e.line().is_some(), "{e}"),
            }
            let mut t = text[..cut.max(1)].to_vec();
            let i = (next() % t.len() as u64) as usize;
            t[i] = b"x-.e9 \n#"[(next() % 8) as usize];
            let _ = nff::parse_bytes(&t);
        }
    }
}

/// A self-intersecting `p 4`, a bow tie: its edges cross at the centre,
/// and by the even-odd rule its inside is the two side lobes; the wedges
/// above and below the crossing are outside. Its lobes cancel in Newell's
/// normal, which once made it a polygon "of zero area" and the triangle of
/// its first three vertices: a hit in the lower wedge, a miss in the left
/// lobe. Every RSA, Embree's triangles included, answers it as drawn.
#[test]
fn a_bow_tie_polygon_is_answered_as_drawn() {
    use rsa::geometry::{Ray, Vec3};
    use rsa::run::Accel;
    let text = "f 1 0 0 1 0 0 0 0\np 4\n0 0 0\n1 1 0\n1 0 0\n0 1 0\n";
    let scene = rsa::spd::load::to_scene(&nff::parse(text).unwrap()).unwrap();
    assert_eq!(scene.len(), 1);
    assert_eq!(scene.degenerate_count(), 0);
    // (x, y, inside): lobes left and right, wedges below and above.
    let probes = [
        (0.15f32, 0.5f32, true),
        (0.1, 0.2, true),
        (0.85, 0.5, true),
        (0.9, 0.8, true),
        (0.5, 0.15, false),
        (0.2, 0.1, false),
        (0.5, 0.85, false),
        (0.8, 0.9, false),
    ];
    for accel in [
        "naive",
        "grid",
        "kdtree",
        "bvh",
        "embree",
        "embree:geometry=user",
    ] {
        let a = Accel::build(&scene, Some(accel)).unwrap();
        for &(x, y, inside) in &probes {
            for dz in [-1.0f32, 1.0] {
                let ray = Ray::new(Vec3::new(x, y, -dz), Vec3::new(0.0, 0.0, dz), 0.0, 10.0);
                let h = a.closest(&ray).unwrap();
                assert_eq!(h.is_some(), inside, "{accel}: ({x}, {y}) from z = {}", -dz);
                if let Some(h) = h {
                    assert_eq!((h.id, h.t), (0, 1.0), "{accel}");
                }
                assert_eq!(a.occluded(&ray).unwrap(), inside, "{accel}");
            }
        }
    }
}
