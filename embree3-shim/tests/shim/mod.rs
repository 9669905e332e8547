//! What the shim's tests of C programs share: gcc, `libembree-dev`,
//! binutils and `embree-tools` (for `embree_verify`; installed with
//! `apt-get install -y` when missing and root, else the test prints
//! `SKIPPED:`, and fails in CI), the built `librsa_embree3.so`, compiling a program of `tests/c` against the real
//! header and running it under stock Embree or under the shim.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

#[path = "../../../tests/common/apt.rs"]
pub mod apt;

/// The librsa accelerators every swap-mode answer is checked with.
pub const ACCELS: [&str; 4] = ["bvh", "kdtree", "grid", "naive"];

fn have() -> bool {
    Path::new("/usr/include/embree3/rtcore.h").exists()
        && Path::new("/usr/bin/embree_verify").exists()
        && Command::new("gcc").arg("--version").output().is_ok()
        && Command::new("nm").arg("--version").output().is_ok()
}

/// The Debian packages these tests need.
const PACKAGES: &str = "gcc libembree-dev binutils embree-tools";

fn ensure() -> Result<(), String> {
    static STATE: OnceLock<Result<(), String>> = OnceLock::new();
    STATE
        .get_or_init(|| apt::ensure_files(have, PACKAGES))
        .clone()
}

/// Whether the test can run; `SKIPPED:` (outside CI) when not.
pub fn require(test: &str) -> bool {
    match ensure() {
        Ok(()) => true,
        Err(e) if std::env::var_os("CI").is_some() => panic!("{test}: required in CI: {e}"),
        Err(e) => {
            eprintln!("SKIPPED: {test}: {e}");
            false
        }
    }
}

/// This profile's `librsa_embree3.so` (cargo builds the cdylib with the
/// tests, into `deps/` beside the test executable).
pub fn shim() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    for d in [deps, deps.parent().unwrap()] {
        let so = d.join("librsa_embree3.so");
        if so.is_file() {
            return so;
        }
    }
    panic!("librsa_embree3.so not found beside {}", exe.display());
}

pub fn work(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("embree3-shim")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `program` in `dir`, under the shim with `accel` when given; it must
/// succeed.
pub fn run(dir: &Path, program: &Path, accel: Option<&str>, env: &[(&str, &str)]) -> Output {
    run_program(dir, program, &[], accel, env)
}

/// As [`run`], with arguments, for a program found on the `PATH` too (the
/// Embree tutorials).
pub fn run_program(
    dir: &Path,
    program: impl AsRef<std::ffi::OsStr>,
    args: &[&str],
    accel: Option<&str>,
    env: &[(&str, &str)],
) -> Output {
    let program = program.as_ref();
    let mut c = Command::new(program);
    c.args(args)
        .current_dir(dir)
        .env_remove("RSA_ACCEL")
        .env_remove("RSA_REPORT")
        .env_remove("RSA_EMBREE_MASKS")
        .env_remove("RSA_EMBREE_TRIANGLES");
    if let Some(a) = accel {
        c.env("LD_PRELOAD", shim()).env("RSA_ACCEL", a);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    let name = program.to_string_lossy();
    let out = c.output().unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(
        out.status.success(),
        "{name} {args:?} under {accel:?} failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Compile `tests/c/SOURCE` against the real header and libembree3.
pub fn compile(dir: &Path, source: &str) -> PathBuf {
    compile_with(dir, source, &[], source.trim_end_matches(".c"))
}

/// As [`compile`], with more gcc flags, into `dir/exe`.
pub fn compile_with(dir: &Path, source: &str, flags: &[&str], exe: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/c")
        .join(source);
    let out = dir.join(exe);
    let st = Command::new("gcc")
        .args(["-O1", "-std=gnu11"])
        .args(flags)
        .arg(&src)
        .arg("-o")
        .arg(&out)
        .args(["-lembree3", "-lm"])
        .status()
        .unwrap();
    assert!(st.success(), "gcc {}", src.display());
    out
}

pub fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// (% of pixels equal, % off by more than 2/255) of two binary PPMs.
pub fn compare_ppm(a: &Path, b: &Path) -> (f64, f64) {
    let read = |p: &Path| {
        let d = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let mut parts = d.splitn(4, |&c| c == b'\n');
        assert_eq!(parts.next(), Some(&b"P6"[..]), "{}", p.display());
        let size = parts.next().unwrap().to_vec();
        parts.next();
        (size, parts.next().unwrap().to_vec())
    };
    let ((sa, pa), (sb, pb)) = (read(a), read(b));
    assert_eq!(sa, sb, "image sizes");
    let n = pa.len() / 3;
    let (mut equal, mut far) = (0, 0);
    for (x, y) in pa.chunks(3).zip(pb.chunks(3)) {
        if x == y {
            equal += 1;
        } else if x.iter().zip(y).any(|(p, q)| p.abs_diff(*q) > 2) {
            far += 1;
        }
    }
    (
        100.0 * equal as f64 / n as f64,
        100.0 * far as f64 / n as f64,
    )
}

/// One query of an answer log (`RSA_EMBREE_ANSWERS`, the shim's
/// `answers` module): its ray's words as given, and the answer.
#[derive(Clone, Copy, Debug)]
pub struct Logged {
    /// `rtcOccluded*` rather than `rtcIntersect*`.
    pub any: bool,
    /// The `RTCRay` before the call, as words.
    pub ray: [u32; 12],
    /// `tfar` after the call.
    pub tfar: f32,
    /// The `RTCHit` after the call (`Ng`, `u`, `v`, `primID`, `geomID`,
    /// `instID`), as words; zeros for an any-hit query.
    pub hit: [u32; 8],
}

const INVALID_ID: u32 = u32::MAX;

impl Logged {
    fn org(&self) -> [f64; 3] {
        [0, 1, 2].map(|i| f32::from_bits(self.ray[i]) as f64)
    }
    fn dir(&self) -> [f64; 3] {
        [4, 5, 6].map(|i| f32::from_bits(self.ray[i]) as f64)
    }
    /// A closest-hit query that hit: its distance, `u` and `v`.
    fn hit_at(&self) -> Option<(f64, f64, f64)> {
        (!self.any && self.hit[6] != INVALID_ID).then(|| {
            (
                self.tfar as f64,
                f32::from_bits(self.hit[3]) as f64,
                f32::from_bits(self.hit[4]) as f64,
            )
        })
    }
    /// Where a closest-hit query hit, in double precision.
    fn point(&self) -> Option<[f64; 3]> {
        let (t, _, _) = self.hit_at()?;
        let (o, d) = (self.org(), self.dir());
        Some([0, 1, 2].map(|i| o[i] + t * d[i]))
    }
    /// The same answer, bit for bit: the same `tfar` and, for a hit, the
    /// same hit record (a miss leaves the record as the application had
    /// it, which is not the answer).
    fn same_answer(&self, other: &Logged) -> bool {
        let miss = |q: &Logged| q.any || q.hit[6] == INVALID_ID;
        self.tfar.to_bits() == other.tfar.to_bits()
            && if miss(self) || miss(other) {
                miss(self) && miss(other)
            } else {
                self.hit == other.hit
            }
    }
}

/// The queries of an answer log.
pub fn read_answers(path: &Path) -> Vec<Logged> {
    let d = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        d.starts_with(b"RSAANSW1"),
        "{}: not an answer log",
        path.display()
    );
    let body = &d[8..];
    const RECORD: usize = 4 + 48 + 4 + 32;
    assert_eq!(body.len() % RECORD, 0, "{}: truncated", path.display());
    body.chunks_exact(RECORD)
        .map(|r| {
            let w = |i: usize| u32::from_le_bytes(r[4 * i..4 * i + 4].try_into().unwrap());
            Logged {
                any: w(0) == 1,
                ray: std::array::from_fn(|i| w(1 + i)),
                tfar: f32::from_bits(w(13)),
                hit: std::array::from_fn(|i| w(14 + i)),
            }
        })
        .collect()
}

/// How far inside its triangle (or quad) a ray hits, in barycentric
/// units: 0 on an edge or at a vertex. A ray that close to an edge is
/// claimed by both triangles of the edge, or by neither, depending on the
/// rounding of the edge test and on the order in which a structure
/// offers the triangles.
fn inside(u: f64, v: f64) -> f64 {
    [u, v, 1.0 - u, 1.0 - v, (1.0 - u - v).abs()]
        .into_iter()
        .fold(f64::INFINITY, f64::min)
}

/// A ray within this many barycentric units of an edge or vertex goes
/// through it: Embree's edge test in single precision decides the side
/// of such a ray by the rounding of cross products whose relative error
/// is some ulps (2^-23 each) times their condition, and a ray a pixel
/// away from an edge is some 10^-2 units from it in these images.
pub const EDGE: f64 = 1e-4;
/// Two hits within this relative distance of each other are a tie: the
/// same point of space, as far as single precision tells.
pub const TIE: f64 = 1e-5;
/// A query whose origin lies within this distance (relative to the
/// point's magnitude, at least 1) of the hit point of another query is
/// the program's next ray from that hit (a shadow or bounce ray).
pub const FROM_HIT: f64 = 1e-3;

/// What two answer logs of one program say of each other.
#[derive(Debug, Default)]
pub struct Classified {
    /// Queries with the same answer, bit for bit.
    pub same: usize,
    /// Different answers of rays through a shared edge or vertex.
    pub edge: usize,
    /// Different answers at one distance.
    pub tie: usize,
    /// Queries of one log that the other does not have, each a ray from
    /// the hit point of a query answered differently (or of another such
    /// ray): a consequence of a difference, not one of its own.
    pub derived: usize,
    /// Everything else, described.
    pub unexplained: Vec<String>,
}

/// Match the queries of `ours` with those of `stock` by their rays' bits
/// and classify each difference.
pub fn classify(stock: &[Logged], ours: &[Logged]) -> Classified {
    use std::collections::HashMap;
    // The ray's `id` and `flags` are the application's and not always
    // set (the tutorials leave them as the stack had them): not the query.
    let key = |q: &Logged| (q.any, <[u32; 10]>::try_from(&q.ray[..10]).unwrap());
    let index = |log: &[Logged]| {
        let mut m: HashMap<(bool, [u32; 10]), Vec<usize>> = HashMap::new();
        for (i, q) in log.iter().enumerate() {
            m.entry(key(q)).or_default().push(i);
        }
        m
    };
    let (si, oi) = (index(stock), index(ours));
    let mut c = Classified::default();
    // Hit points of queries answered differently: where derived rays
    // start.
    let mut starts: Vec<[f64; 3]> = Vec::new();
    for q in ours {
        let Some(matches) = si.get(&key(q)) else {
            continue;
        };
        if matches.iter().any(|&i| stock[i].same_answer(q)) {
            c.same += 1;
            continue;
        }
        let s = &stock[matches[0]];
        starts.extend(s.point());
        starts.extend(q.point());
        match (s.hit_at(), q.hit_at()) {
            (Some((ts, ..)), Some((to, ..))) if (ts - to).abs() <= TIE * ts.abs().max(to.abs()) => {
                c.tie += 1
            }
            (a, b)
                if [a, b]
                    .into_iter()
                    .flatten()
                    .any(|(_, u, v)| inside(u, v) <= EDGE) =>
            {
                c.edge += 1
            }
            (a, b) => c.unexplained.push(format!(
                "ray {:?} {:?} ({}): stock {a:?} geom/prim {}/{} tfar {}, ours {b:?} geom/prim {}/{} tfar {}",
                q.org(),
                q.dir(),
                if q.any { "occluded" } else { "closest" },
                s.hit[6] as i32,
                s.hit[5] as i32,
                s.tfar,
                q.hit[6] as i32,
                q.hit[5] as i32,
                q.tfar
            )),
        }
    }
    // The queries of either log that the other lacks, derived while one
    // starts at a known start; each derived one's hit is a start too.
    let mut lacking: Vec<Logged> = ours
        .iter()
        .filter(|q| !si.contains_key(&key(q)))
        .chain(stock.iter().filter(|q| !oi.contains_key(&key(q))))
        .copied()
        .collect();
    let near = |p: [f64; 3], s: &[f64; 3]| {
        let d = (0..3).map(|i| (p[i] - s[i]).powi(2)).sum::<f64>().sqrt();
        let m = (0..3).map(|i| p[i].abs()).fold(1.0, f64::max);
        d <= FROM_HIT * m
    };
    loop {
        let before = lacking.len();
        lacking.retain(|q| {
            if starts.iter().any(|s| near(q.org(), s)) {
                c.derived += 1;
                starts.extend(q.point());
                false
            } else {
                true
            }
        });
        if lacking.len() == before {
            break;
        }
    }
    for q in lacking.iter().take(20) {
        c.unexplained.push(format!(
            "ray {:?} {:?} ({}) in one log only, from no differing hit",
            q.org(),
            q.dir(),
            if q.any { "occluded" } else { "closest" }
        ));
    }
    if lacking.len() > 20 {
        c.unexplained
            .push(format!("and {} more in one log only", lacking.len() - 20));
    }
    c
}

/// `program`'s image under each of `accels` (with the environment `env`)
/// against stock Embree's, by the answers of their queries: the program
/// run in `cwd` with `args` and `-o IMAGE`, its images and answer logs
/// written to `dir`. Every answer that differs must be a ray through an
/// edge or a tie, every query one run lacks derived from one
/// ([`classify`]); the pixel figures are printed.
pub fn same_images_in(
    test: &str,
    cwd: &Path,
    dir: &Path,
    program: &str,
    args: &[&str],
    accels: &[&str],
    env: &[(&str, &str)],
) {
    let render = |name: &str, accel: Option<&str>, env: &[(&str, &str)]| {
        let image = dir.join(format!("{program}-{name}.ppm"));
        let log = dir.join(format!("{program}-{name}.answers"));
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["-o", image.to_str().unwrap()]);
        let mut e = env.to_vec();
        if accel.is_some() {
            e.push(("RSA_EMBREE_ANSWERS", log.to_str().unwrap()));
        }
        run_program(cwd, program, &a, accel, &e);
        (image, log)
    };
    let (stock, _) = render("stock", None, &[]);
    let (logged, stock_log) = render("stock-logged", Some("embree"), &[]);
    assert!(
        std::fs::read(&stock).unwrap() == std::fs::read(&logged).unwrap(),
        "{program}: the logged passthrough renders stock's image"
    );
    let stock_log = read_answers(&stock_log);
    assert!(!stock_log.is_empty(), "{program}: no query logged");
    for &accel in accels {
        let name = format!(
            "{accel}{}",
            env.iter()
                .map(|(k, v)| format!("-{k}={v}"))
                .collect::<String>()
        );
        let (ours, log) = render(&name, Some(accel), env);
        let (equal, far) = compare_ppm(&stock, &ours);
        let c = classify(&stock_log, &read_answers(&log));
        println!(
            "{test}: {program} RSA_ACCEL={name}: {equal:.4} % of pixels equal, {far:.4} % off by more \
             than 2/255; of {} queries {} answered the same, {} through an edge, {} ties, {} derived",
            stock_log.len(),
            c.same,
            c.edge,
            c.tie,
            c.derived
        );
        assert!(
            c.unexplained.is_empty(),
            "{program} {name}: {} answers differ for no reason of geometry:\n{}",
            c.unexplained.len(),
            c.unexplained.join("\n")
        );
        assert!(c.same > 0, "{program} {name}: no query matched");
    }
}
