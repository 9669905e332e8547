//! Every RSA against a brute force in double precision on scenes and rays
//! near the limits of single precision: far outliers that stretch the
//! scene's box (up to 1e9 of its size), a cluster 1e7 from the origin,
//! slivers, coincident primitives, origins 10^6 scene sizes away and
//! directions of lengths from 1e-19 to 1e19.
//!
//! The reference tests every primitive with the ray's own single
//! precision values taken exactly into double precision. An RSA's answer
//! agrees when it names the reference's object, or an object the
//! reference hits at the same distance (a tie: coincident primitives, a
//! shared edge), or when the ray grazes what is in dispute (within 1e-5,
//! relative, of a sphere's silhouette or of a triangle's edge), where
//! single precision cannot decide. Anything else is a wrong answer. An
//! RSA may refuse a ray it cannot answer (an error status, as Embree's
//! range of valid rays asks of the `embree` RSA), never answer it wrong.
//!
//! At the ends of the scale the scene refuses the triangles whose
//! products leave single precision's normal range
//! (`Triangle::float_range_problem`): scenes of 1e-20 and 1e15 get the
//! error, with the triangle named, and their spheres are still answered;
//! scenes of 1e-9 and 1e12, a few decades inside, are answered exactly,
//! with the rays that range is stated for (directions of unit length, or
//! of the length of the way to the target).

use rsa::geometry::triangle::Triangle;
use rsa::geometry::{Ray, Vec3};
use rsa::run::Accel;
use rsa::scene::Scene;
use rsa::Status;

/// What the reference knows of one primitive.
#[derive(Clone, Copy, Debug)]
enum Prim {
    Sphere { c: [f64; 3], r: f64 },
    Triangle([[f64; 3]; 3]),
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Where a ray meets a primitive in double precision: the distance and
/// whether single precision can decide it (the ray passes far enough
/// inside the outline: [`SPHERE_GRAZE`] of a sphere's radius; for a
/// triangle, farther from every edge than [`triangle_graze`]).
fn meet(p: &Prim, o: [f64; 3], d: [f64; 3], tmin: f64, tmax: f64) -> Option<(f64, bool)> {
    match *p {
        Prim::Sphere { c, r } => {
            // The ray's closest approach to the centre, then back along it.
            let dd = dot(d, d);
            let oc = sub(c, o);
            let tc = dot(oc, d) / dd;
            let closest = [o[0] + tc * d[0], o[1] + tc * d[1], o[2] + tc * d[2]];
            let q = sub(closest, c);
            let h2 = r * r - dot(q, q);
            if h2 < 0.0 {
                return None;
            }
            let dt = (h2 / dd).sqrt();
            // 1 - |q| / r, from h2 = r^2 - |q|^2 without cancellation.
            let inside = h2 / (r * (r + dot(q, q).sqrt()));
            [tc - dt, tc + dt]
                .into_iter()
                .find(|&t| t > tmin && t < tmax)
                .map(|t| (t, inside > SPHERE_GRAZE))
        }
        Prim::Triangle(v) => {
            let e1 = sub(v[1], v[0]);
            let e2 = sub(v[2], v[0]);
            let pv = cross(d, e2);
            let det = dot(e1, pv);
            if det == 0.0 || !det.is_finite() {
                return None;
            }
            let tv = sub(o, v[0]);
            let u = dot(tv, pv) / det;
            let qv = cross(tv, e1);
            let w = dot(d, qv) / det;
            if u < 0.0 || w < 0.0 || u + w > 1.0 {
                return None;
            }
            let t = dot(e2, qv) / det;
            // The distance of the hit point to each edge: its barycentric
            // coordinate times the height over that edge (2 area / edge).
            let area2 = dot(cross(e1, e2), cross(e1, e2)).sqrt();
            let len = |a: [f64; 3]| dot(a, a).sqrt();
            let e3 = sub(v[2], v[1]);
            let dist = [(1.0 - u - w, e3), (u, e2), (w, e1)]
                .into_iter()
                .map(|(l, e)| l * area2 / len(e))
                .fold(f64::INFINITY, f64::min);
            (t > tmin && t < tmax).then_some((t, dist > triangle_graze(o, &v)))
        }
    }
}

/// A ray through a sphere within this of its radius from the silhouette
/// grazes it (the sphere test runs in double precision; the distance is
/// rounded to single).
const SPHERE_GRAZE: f64 = 1e-5;

/// How close to a triangle's edge single precision can tell a ray's
/// side: the triangle tests take the vertices relative to the ray's
/// origin in single precision, which rounds each coordinate by half an
/// ulp (2^-24 relative) of the larger of the two, and the tests' own
/// arithmetic adds some ulps of that: 32 such ulps.
fn triangle_graze(o: [f64; 3], v: &[[f64; 3]; 3]) -> f64 {
    let m = |a: [f64; 3]| a.iter().fold(0.0f64, |x, y| x.max(y.abs()));
    let big = v.iter().map(|&x| m(x)).fold(m(o), f64::max);
    32.0 * big * f64::from(f32::EPSILON) / 2.0
}

/// A random number source, seeded, the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[(self.next() % v.len() as u64) as usize]
    }
}

fn f(x: f64) -> f32 {
    x as f32
}

/// One case: a cluster at `scale` around `centre` with an outlier
/// `outlier` away, with or without its triangles, and the lengths of its
/// rays' directions.
#[derive(Clone, Copy, Debug)]
struct Case {
    scale: f64,
    centre: f64,
    outlier: f64,
    triangles: bool,
    lengths: Lengths,
}

/// The lengths of the rays' directions.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Lengths {
    /// From 1e-19 to 1e19.
    Wide,
    /// 1, or the distance to the ray's target (`t = 1` there): the rays
    /// the scene's range of triangles is stated for.
    Unit,
}

impl Case {
    const fn wide(scale: f64, centre: f64, outlier: f64) -> Case {
        Case {
            scale,
            centre,
            outlier,
            triangles: true,
            lengths: Lengths::Wide,
        }
    }
}

/// The triangles of a cluster at `scale` around `centre`, rounded to
/// single precision: slivers among them and coincident copies.
fn triangles(rng: &mut Rng, scale: f64, centre: f64) -> Vec<[[f32; 3]; 3]> {
    let p = |rng: &mut Rng| [0; 3].map(|_| f(centre + scale * rng.range(-1.0, 1.0)) as f64);
    let mut out = Vec::new();
    for i in 0..60 {
        let a = p(rng);
        let step = |rng: &mut Rng| [0; 3].map(|_| scale * rng.range(-0.3, 0.3));
        let (e1, mut e2) = (step(rng), step(rng));
        if i % 4 == 0 {
            // A sliver: its third vertex a millionth of its length off
            // the line of the first two.
            e2 = [0, 1, 2].map(|k| e1[k] * 0.5 + e2[k] * 1e-6);
        }
        let v = [
            a,
            [0, 1, 2].map(|k| a[k] + e1[k]),
            [0, 1, 2].map(|k| a[k] + e2[k]),
        ];
        // Coincident copies: the same triangle twice.
        let copies = if i % 10 == 0 { 2 } else { 1 };
        out.extend(std::iter::repeat_n(v.map(|q| q.map(f)), copies));
    }
    out
}

/// One scene near the limits: a cluster of spheres and triangles, and an
/// outlier far away.
fn scene(rng: &mut Rng, case: &Case) -> (Scene, Vec<Prim>) {
    let Case {
        scale,
        centre,
        outlier,
        ..
    } = *case;
    let mut s = Scene::new();
    let mut prims = Vec::new();
    let p = |rng: &mut Rng| [0; 3].map(|_| f(centre + scale * rng.range(-1.0, 1.0)) as f64);
    for _ in 0..40 {
        let c = p(rng);
        let r = f(scale * rng.range(0.02, 0.2)) as f64;
        let sphere = [f(c[0]), f(c[1]), f(c[2]), f(r)];
        s.add_spheres(&[sphere]).unwrap();
        prims.push(Prim::Sphere { c, r });
    }
    if case.triangles {
        let tris = triangles(rng, scale, centre);
        let (xyz, idx) = indexed(&tris);
        // A sliver that rounds to zero area is kept, never hit; the
        // reference's test of it finds no hit either.
        s.add_triangles(&xyz, &idx)
            .unwrap_or_else(|e| panic!("scale {scale:e}: {e}"));
        prims.extend(
            tris.iter()
                .map(|v| Prim::Triangle(v.map(|q| q.map(|x| x as f64)))),
        );
    }
    let far = [f(centre + outlier), f(centre), f(centre)];
    let r = f(scale * 0.1);
    s.add_spheres(&[[far[0], far[1], far[2], r]]).unwrap();
    prims.push(Prim::Sphere {
        c: far.map(|x| x as f64),
        r: r as f64,
    });
    (s, prims)
}

/// Rays at the cluster from near and far, with directions of the case's
/// lengths, and some at the outlier.
fn rays(rng: &mut Rng, case: &Case, n: usize) -> Vec<Ray> {
    let Case {
        scale,
        centre,
        outlier,
        ..
    } = *case;
    (0..n)
        .map(|i| {
            let target = if i % 10 == 0 {
                [centre + outlier, centre, centre]
            } else {
                [0; 3].map(|_| centre + scale * rng.range(-1.0, 1.0))
            };
            let away = scale * rng.pick(&[2.0, 10.0, 1e3, 1e6]);
            let from = [0; 3].map(|_| rng.range(-1.0, 1.0));
            let o = [0, 1, 2].map(|k| target[k] + away * from[k]);
            let d = sub(target, o);
            let n = dot(d, d).sqrt();
            let len = match case.lengths {
                Lengths::Wide => rng.pick(&[1e-19, 1e-6, 1.0, 1e6, 1e19]),
                Lengths::Unit => rng.pick(&[1.0, n]),
            };
            let d = d.map(|x| x / n * len);
            let v = |a: [f64; 3]| Vec3::new(f(a[0]), f(a[1]), f(a[2]));
            Ray::new(v(o), v(d), 0.0, f32::INFINITY)
        })
        .collect()
}

/// What the reference says of a ray: the closest hit, and every object
/// hit or grazed.
struct Reference {
    closest: Option<(u32, f64)>,
    /// Every object hit, with its distance and whether the hit is
    /// decidable in single precision.
    hits: Vec<(u32, f64, bool)>,
    /// Objects the ray passes just outside of, too close to tell.
    near_misses: Vec<u32>,
}

fn reference(prims: &[Prim], ray: &Ray) -> Reference {
    let o = [ray.org.x, ray.org.y, ray.org.z].map(|x| x as f64);
    let d = [ray.dir.x, ray.dir.y, ray.dir.z].map(|x| x as f64);
    let hits: Vec<(u32, f64, bool)> = prims
        .iter()
        .enumerate()
        .filter_map(|(i, p)| {
            meet(p, o, d, ray.tmin as f64, ray.tmax as f64).map(|(t, m)| (i as u32, t, m))
        })
        .collect();
    let closest = hits
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|&(i, t, _)| (i, t));
    let near_misses = prims
        .iter()
        .enumerate()
        .filter(|(i, p)| !hits.iter().any(|h| h.0 == *i as u32) && near_miss(p, o, d))
        .map(|(i, _)| i as u32)
        .collect();
    Reference {
        closest,
        hits,
        near_misses,
    }
}

/// Whether the ray passes just outside `p`, too close for single
/// precision to tell: it hits a copy of `p` grown by the grazing margin.
fn near_miss(p: &Prim, o: [f64; 3], d: [f64; 3]) -> bool {
    match *p {
        Prim::Sphere { c, r } => meet(
            &Prim::Sphere {
                c,
                r: r * (1.0 + 2.0 * SPHERE_GRAZE),
            },
            o,
            d,
            f64::NEG_INFINITY,
            f64::INFINITY,
        )
        .is_some(),
        Prim::Triangle(v) => {
            // Grown about its centroid by the margin over its inradius.
            let g = [0, 1, 2].map(|k| (v[0][k] + v[1][k] + v[2][k]) / 3.0);
            let e = |a: [f64; 3], b: [f64; 3]| dot(sub(a, b), sub(a, b)).sqrt();
            let area2 = dot(
                cross(sub(v[1], v[0]), sub(v[2], v[0])),
                cross(sub(v[1], v[0]), sub(v[2], v[0])),
            )
            .sqrt();
            let perimeter = e(v[0], v[1]) + e(v[1], v[2]) + e(v[2], v[0]);
            if area2 == 0.0 {
                return false;
            }
            let inradius = area2 / perimeter;
            let s = 1.0 + 2.0 * triangle_graze(o, &v) / inradius;
            let grown = v.map(|q| [0, 1, 2].map(|k| g[k] + (q[k] - g[k]) * s));
            meet(
                &Prim::Triangle(grown),
                o,
                d,
                f64::NEG_INFINITY,
                f64::INFINITY,
            )
            .is_some()
        }
    }
}

/// A tie: two distances within this (relative) of each other.
const TIE: f64 = 1e-4;

/// Why an RSA's closest-hit answer is wrong, if it is.
fn judge(r: &Reference, got: Option<(u32, f32)>) -> Option<String> {
    let grazes = |id: u32| {
        r.hits.iter().any(|&(i, _, sure)| i == id && !sure) || r.near_misses.contains(&id)
    };
    match (r.closest, got) {
        (None, None) => None,
        (Some((want, _)), None) if grazes(want) => None,
        (Some((want, t)), None) => Some(format!("missed object {want} at t = {t:e}")),
        (_, Some((id, _))) if grazes(id) => None,
        (None, Some((id, t))) => Some(format!(
            "hit object {id} at t = {t:e}, which the ray misses"
        )),
        (Some((want, tw)), Some((id, t))) => {
            if id == want {
                return ((t as f64 - tw).abs() > TIE * tw.abs())
                    .then(|| format!("object {id} at t = {t:e}, not {tw:e}"));
            }
            // Another object: a tie, or a graze of the closest.
            let tie = r
                .hits
                .iter()
                .any(|&(i, ti, _)| i == id && (ti - tw).abs() <= TIE * tw.abs());
            (!tie && !grazes(want)).then(|| {
                format!("hit object {id} at t = {t:e}, but object {want} is closer at {tw:e}")
            })
        }
    }
}

/// librsa's RSAs; the `embree` RSA is Embree's own arithmetic, checked
/// against the others in `against_embree`.
const RSAS: [&str; 5] = ["naive", "grid", "kdtree", "bvh", "bvh:width=4"];

#[test]
fn every_rsa_agrees_with_double_precision_near_the_limits_of_float() {
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let cases = [
        // Unit scenes with outliers up to 1e9, a cluster at 1e7 from the
        // origin, a small one with an outlier 1e9 of its size away.
        Case::wide(1.0, 0.0, 1e3),
        Case::wide(1.0, 0.0, 1e9),
        Case::wide(1.0, 1e7, 1e2),
        Case::wide(1e-3, 1.0, 1e6),
        // Just inside the range of triangles single precision answers
        // (`float_range_problem`): the products of the slivers of 1e-9
        // come within 300 times of its lower end, those of the largest
        // triangles of 1e12 within 2,300 times of its upper end.
        Case {
            lengths: Lengths::Unit,
            ..Case::wide(1e-9, 0.0, 1e-6)
        },
        Case {
            lengths: Lengths::Unit,
            ..Case::wide(1e12, 0.0, 1e14)
        },
        // Beyond it: the triangles are refused (see below), the spheres
        // are answered in double precision.
        Case {
            triangles: false,
            lengths: Lengths::Unit,
            ..Case::wide(1e-20, 0.0, 1e-17)
        },
        Case {
            triangles: false,
            lengths: Lengths::Unit,
            ..Case::wide(1e15, 0.0, 1e17)
        },
    ];
    let mut failures = Vec::new();
    let mut checked = 0;
    let mut refused = 0;
    for case in &cases {
        let Case {
            scale,
            centre,
            outlier,
            ..
        } = *case;
        let (scene, prims) = scene(&mut rng, case);
        if case.triangles && case.lengths == Lengths::Unit {
            // How close to the ends of the range the case comes.
            let ps: Vec<(f64, f64)> = prims
                .iter()
                .filter_map(|p| match p {
                    Prim::Triangle(v) => products(v),
                    Prim::Sphere { .. } => None,
                })
                .collect();
            let lo = ps
                .iter()
                .map(|p| p.0.min(p.1))
                .fold(f64::INFINITY, f64::min);
            let hi = ps.iter().map(|p| p.0.max(p.1)).fold(0.0f64, f64::max);
            let margin = (lo / f32::MIN_POSITIVE as f64).min(f32::MAX as f64 / hi);
            println!("scale {scale:e}: the triangles' products from {lo:.1e} to {hi:.1e}");
            assert!(margin < 1e4, "scale {scale:e}: {margin:e} inside the range");
        }
        let rays = rays(&mut rng, case, 2000);
        let refs: Vec<Reference> = rays.iter().map(|r| reference(&prims, r)).collect();
        for name in RSAS {
            let accel = Accel::build(&scene, Some(name))
                .unwrap_or_else(|e| panic!("{name} at scale {scale:e}: {e}"));
            for (ray, r) in rays.iter().zip(&refs) {
                let got = match accel.closest(ray) {
                    Ok(h) => h.map(|h| (h.id, h.t)),
                    Err(_) => {
                        refused += 1;
                        continue;
                    }
                };
                checked += 1;
                if let Some(why) = judge(r, got) {
                    failures.push(format!(
                        "{name}, scale {scale:e} centre {centre:e} outlier {outlier:e}: ray {:?} {:?}: {why}",
                        ray.org, ray.dir
                    ));
                }
                // Occlusion agrees with the closest hit's existence.
                if let Ok(blocked) = accel.occluded(ray) {
                    let decidable =
                        r.hits.iter().all(|&(_, _, sure)| sure) && r.near_misses.is_empty();
                    if decidable && blocked != r.closest.is_some() {
                        failures.push(format!(
                            "{name}, scale {scale:e}: ray {:?} {:?}: occluded {blocked}, the reference {}",
                            ray.org,
                            ray.dir,
                            r.closest.is_some()
                        ));
                    }
                }
            }
        }
    }
    println!(
        "every_rsa_agrees_with_double_precision_near_the_limits_of_float: {checked} answers checked, {refused} refused, {} wrong",
        failures.len()
    );
    let mut by_case = std::collections::BTreeMap::new();
    for f in &failures {
        *by_case
            .entry(f.split(": ray").next().unwrap_or("").to_string())
            .or_insert(0) += 1;
    }
    for (case, n) in &by_case {
        println!("  {n} wrong: {case}");
    }
    assert!(
        failures.is_empty(),
        "{} wrong answers:\n{}",
        failures.len(),
        failures
            .iter()
            .take(40)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n")
    );
}

/// The products the scene's check of a triangle looks at, computed here
/// on their own: the largest component `n` of its edges' cross product
/// and `n` times its largest coordinate. `None` for zero area.
fn products(v: &[[f64; 3]; 3]) -> Option<(f64, f64)> {
    let c = cross(sub(v[1], v[0]), sub(v[2], v[0]));
    let n = c.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let m = v.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    (n > 0.0).then_some((n, n * m))
}

/// Whether single precision's normal range holds both products.
fn in_float_range(v: &[[f32; 3]; 3]) -> bool {
    let normal = |x: f64| (f32::MIN_POSITIVE as f64..=f32::MAX as f64).contains(&x);
    products(&v.map(|q| q.map(|x| x as f64))).is_none_or(|(n, nm)| normal(n) && normal(nm))
}

fn indexed(tris: &[[[f32; 3]; 3]]) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let xyz = tris.iter().flatten().copied().collect();
    let idx = (0..tris.len() as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    (xyz, idx)
}

const RANGE_ERROR: &str = "has coordinates whose products leave single precision's normal range";

/// Scenes of 1e-20 and 1e15, whose triangles every RSA answered wrong
/// (a determinant that underflows, a distance numerator that overflows),
/// are refused with the first such triangle named, the scene unchanged;
/// zero-area triangles and spheres of those sizes are still accepted.
#[test]
fn triangles_beyond_float_range_are_refused() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for scale in [1e-20, 1e15] {
        let tris = triangles(&mut rng, scale, 0.0);
        let first = tris
            .iter()
            .position(|v| !in_float_range(v))
            .unwrap_or_else(|| panic!("scale {scale:e}: no triangle out of range"));
        let mut s = Scene::new();
        s.add_spheres(&[[0.0, 0.0, 0.0, f(scale)]]).unwrap();
        let (xyz, idx) = indexed(&tris);
        let e = s.add_triangles(&xyz, &idx).unwrap_err();
        assert_eq!(e.status, Status::ErrInvalidArgument, "{e}");
        let want = format!("triangle {first} {RANGE_ERROR}");
        assert!(e.message.starts_with(&want), "scale {scale:e}: {e}");
        assert_eq!(s.len(), 1, "a refused call leaves the scene as it was");
        // Repeated and collinear vertices: zero area, kept and never hit.
        let x = f(scale);
        let zero = [
            [[x, x, x], [x, x, x], [2.0 * x, x, x]],
            [[0.0, 0.0, 0.0], [x, 0.0, 0.0], [2.0 * x, 0.0, 0.0]],
        ];
        let (xyz, idx) = indexed(&zero);
        s.add_triangles(&xyz, &idx).unwrap();
        assert_eq!(s.degenerate_count(), 2);
        // One such triangle, tested anyway with a unit-length direction,
        // misses: the refusal is needed, not only cautious.
        let big = Triangle {
            v: [Vec3::ZERO, Vec3::new(x, 0.0, 0.0), Vec3::new(0.0, x, 0.0)],
        };
        let ray = Ray::new(Vec3::new(x / 4.0, x / 4.0, x), -Vec3::Z, 0.0, f32::INFINITY);
        assert_eq!(big.intersect(&ray), None, "scale {scale:e}");
        assert!(big.float_range_problem().is_some());
    }

    // A three-vertex polygon is the same triangle, from the C API or from
    // an NFF file; one of more vertices is tested in double precision.
    let x = 1e15f32;
    let tri = [[0.0, 0.0, 0.0], [x, 0.0, 0.0], [0.0, x, 0.0]];
    let e = Scene::new().add_polygon(&tri).unwrap_err();
    assert_eq!(e.status, Status::ErrInvalidArgument);
    assert!(
        e.message.starts_with(&format!("polygon {RANGE_ERROR}")),
        "{e}"
    );
    let nff = rsa::spd::nff::parse("p 3\n0 0 0\n1e15 0 0\n0 1e15 0\n").unwrap();
    let e = rsa::spd::load::to_scene(&nff).unwrap_err();
    assert!(
        e.message
            .starts_with(&format!("NFF object 0: polygon {RANGE_ERROR}")),
        "{e}"
    );
    let mut quad = Scene::new();
    quad.add_polygon(&[[0.0, 0.0, 0.0], [x, 0.0, 0.0], [x, x, 0.0], [0.0, x, 0.0]])
        .unwrap();
    let ray = Ray::new(Vec3::new(x / 4.0, x / 4.0, x), -Vec3::Z, 0.0, f32::INFINITY);
    let hit = Accel::build(&quad, Some("naive")).unwrap().closest(&ray);
    assert_eq!(hit.unwrap().map(|h| (h.id, h.t)), Some((0, x)));
}

/// The ends of the range, for right triangles of legs `s` at the origin
/// (`n * m = s^3`): a tenth inside, accepted and answered exactly by every
/// RSA with a direction of unit length and of length `s`; a tenth
/// outside, refused.
#[test]
fn the_range_of_triangles_is_tight() {
    let max = (f32::MAX as f64).cbrt();
    let min = (f32::MIN_POSITIVE as f64).cbrt();
    for (s, inside) in [
        (max * 0.9, true),
        (max * 1.1, false),
        (min * 1.1, true),
        (min * 0.9, false),
    ] {
        let x = f(s);
        let v = [[0.0, 0.0, 0.0], [x, 0.0, 0.0], [0.0, x, 0.0]];
        assert_eq!(in_float_range(&v), inside, "legs {x:e}");
        let mut scene = Scene::new();
        let added = scene.add_triangles(&v, &[[0, 1, 2]]);
        if !inside {
            let e = added.unwrap_err();
            assert!(
                e.message.starts_with(&format!("triangle 0 {RANGE_ERROR}")),
                "{e}"
            );
            continue;
        }
        added.unwrap_or_else(|e| panic!("legs {x:e}: {e}"));
        for name in RSAS {
            let accel = Accel::build(&scene, Some(name)).unwrap();
            for len in [1.0, x] {
                let o = Vec3::new(x / 4.0, x / 4.0, x);
                let ray = Ray::new(o, -Vec3::Z * len, 0.0, f32::INFINITY);
                let hit = accel.closest(&ray).unwrap();
                let t = hit.map(|h| h.t as f64).unwrap_or(f64::NAN);
                let want = x as f64 / len as f64;
                assert!(
                    ((t - want) / want).abs() < 1e-6,
                    "{name}, legs {x:e}, direction {len:e}: {hit:?}, want t = {want:e}"
                );
            }
        }
    }
}
