//! Planar polygons cut into triangles, for what takes triangles only:
//! Embree's native geometry and the triangles handed out through the C
//! ABI (`rsa_scene_triangles`), so that both get the same pieces.

use glam::{DVec2, DVec3, Vec3};

use super::polygon::Polygon;

/// The triangles of `poly`, as Embree gets them: its ear clipping
/// ([`triangulate`]), pieces whose area is exactly zero left out (they
/// bound nothing, and Embree's rounding could hit them). A polygon that
/// is not simple is cut the same way, its pieces covering its outline
/// rather than its even-odd inside.
pub fn pieces(poly: &Polygon) -> Vec<[Vec3; 3]> {
    let v = poly.vertices();
    triangulate(v, poly.normal())
        .into_iter()
        .map(|t| t.map(|i| v[i as usize]))
        .filter(|t| (t[1] - t[0]).as_dvec3().cross((t[2] - t[0]).as_dvec3()) != DVec3::ZERO)
        .collect()
}

/// Cut a simple planar polygon, convex or concave, into triangles (vertex
/// index triples) by ear clipping in its plane, projected along the
/// dominant axis of `normal`. Collinear and repeated vertices are dropped
/// (they bound no area). A polygon that is not simple has no ear at some
/// point; the most convex corner is cut then, so the result always covers
/// the polygon's outline with `n - 2` or fewer triangles.
pub fn triangulate(verts: &[Vec3], normal: Vec3) -> Vec<[u32; 3]> {
    let a = normal.abs();
    let drop = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    let (ax, ay) = ((drop + 1) % 3, (drop + 2) % 3);
    let p: Vec<DVec2> = verts
        .iter()
        .map(|v| DVec2::new(v[ax] as f64, v[ay] as f64))
        .collect();
    let mut idx: Vec<usize> = (0..verts.len()).collect();
    idx.dedup_by(|b, a| p[*a] == p[*b]);
    while idx.len() > 1 && p[idx[0]] == p[idx[idx.len() - 1]] {
        idx.pop();
    }
    if idx.len() < 3 {
        return Vec::new();
    }
    let area2: f64 = (0..idx.len())
        .map(|i| p[idx[i]].perp_dot(p[idx[(i + 1) % idx.len()]]))
        .sum();
    if area2 == 0.0 {
        return Vec::new();
    }
    let o = area2.signum();
    // > 0 at a convex corner a-b-c, < 0 at a reflex one.
    let turn = |a: usize, b: usize, c: usize| (p[b] - p[a]).perp_dot(p[c] - p[b]) * o;
    // q inside or on the boundary of the (convex-oriented) triangle a b c.
    let inside = |q: DVec2, a: usize, b: usize, c: usize| {
        let (pa, pb, pc) = (p[a], p[b], p[c]);
        (pb - pa).perp_dot(q - pa) * o >= 0.0
            && (pc - pb).perp_dot(q - pb) * o >= 0.0
            && (pa - pc).perp_dot(q - pc) * o >= 0.0
    };
    let mut out = Vec::with_capacity(idx.len() - 2);
    let mut k = 0;
    let mut misses = 0;
    while idx.len() > 3 {
        let m = idx.len();
        k %= m;
        let (a, b, c) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
        let t = turn(a, b, c);
        let clip = if t == 0.0 {
            // No area: drop the corner without a triangle.
            Some(false)
        } else if t > 0.0
            && !idx.iter().any(|&j| {
                j != a
                    && j != b
                    && j != c
                    && p[j] != p[a]
                    && p[j] != p[b]
                    && p[j] != p[c]
                    && inside(p[j], a, b, c)
            })
        {
            Some(true)
        } else if misses > m {
            // No ear in a whole round: not a simple polygon (or rounding
            // made it look so). Cut the most convex corner.
            let best = (0..m)
                .max_by(|&i, &j| {
                    let ti = turn(idx[(i + m - 1) % m], idx[i], idx[(i + 1) % m]);
                    let tj = turn(idx[(j + m - 1) % m], idx[j], idx[(j + 1) % m]);
                    ti.total_cmp(&tj)
                })
                .unwrap_or(0);
            k = best;
            Some(true)
        } else {
            None
        };
        match clip {
            None => {
                k += 1;
                misses += 1;
            }
            Some(emit) => {
                let (a, b, c) = (idx[(k + m - 1) % m], idx[k], idx[(k + 1) % m]);
                if emit {
                    out.push([a as u32, b as u32, c as u32]);
                }
                idx.remove(k);
                // Go on from the previous corner, which may have become an ear.
                k = (k + m - 2) % (m - 1);
                misses = 0;
            }
        }
    }
    if turn(idx[0], idx[1], idx[2]) != 0.0 {
        out.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(v: &[Vec3], tris: &[[u32; 3]]) -> f64 {
        tris.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| v[i as usize].as_dvec3());
                (b - a).cross(c - a).length() / 2.0
            })
            .sum()
    }

    #[test]
    fn convex_and_concave_polygons_are_covered_exactly() {
        // A square, and an L (concave), in the plane z = 1.
        let sq = [[0., 0.], [2., 0.], [2., 2.], [0., 2.]];
        let l = [[0., 0.], [3., 0.], [3., 1.], [1., 1.], [1., 3.], [0., 3.]];
        for (pts, want) in [(&sq[..], 4.0), (&l[..], 5.0)] {
            for rev in [false, true] {
                let mut v: Vec<Vec3> = pts.iter().map(|p| Vec3::new(p[0], p[1], 1.0)).collect();
                if rev {
                    v.reverse();
                }
                let tris = triangulate(&v, Vec3::Z);
                assert_eq!(tris.len(), v.len() - 2);
                assert!((area(&v, &tris) - want).abs() < 1e-9, "{pts:?} {tris:?}");
            }
        }
    }

    #[test]
    fn a_star_is_triangulated_inside_its_outline() {
        // A 10-pointed star: every other vertex reflex; total area by shoelace.
        let v: Vec<Vec3> = (0..20)
            .map(|i| {
                let a = i as f32 * std::f32::consts::PI / 10.0;
                let r = if i % 2 == 0 { 1.0 } else { 0.4 };
                Vec3::new(r * a.cos(), 0.5, r * a.sin())
            })
            .collect();
        let shoelace: f64 = (0..20)
            .map(|i| {
                let (a, b) = (v[i].as_dvec3(), v[(i + 1) % 20].as_dvec3());
                a.x * b.z - b.x * a.z
            })
            .sum::<f64>()
            .abs()
            / 2.0;
        let tris = triangulate(&v, Vec3::Y);
        assert_eq!(tris.len(), 18);
        assert!((area(&v, &tris) - shoelace).abs() < 1e-6);
    }

    #[test]
    fn collinear_and_repeated_vertices_add_no_triangles() {
        let v: Vec<Vec3> = [
            [0., 0.],
            [1., 0.],
            [2., 0.],
            [2., 0.],
            [2., 2.],
            [0., 2.],
            [0., 0.],
        ]
        .iter()
        .map(|p| Vec3::new(p[0], 0.0, p[1]))
        .collect();
        let tris = triangulate(&v, Vec3::Y);
        assert!((area(&v, &tris) - 4.0).abs() < 1e-9);
        assert!(tris.iter().all(|t| {
            let [a, b, c] = t.map(|i| v[i as usize].as_dvec3());
            (b - a).cross(c - a).length() > 0.0
        }));
    }
}
