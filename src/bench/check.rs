//! Checking answers before they are timed: every RSA's answers on a list
//! set beside Embree's ("never time an answer you have not checked").
//!
//! Two closest-hit answers agree when both miss, or both hit at distances
//! within [`REL_TOL`] relative (plus a few ulps of the scene's scale), the
//! same object or another one at that distance (a tie); any-hit answers
//! must be equal. Embree has its own triangle test, so a ray grazing an
//! edge may be decided differently by f32 rounding: up to [`BUDGET`] of
//! the queries may differ before a list is called wrong. Every difference
//! is counted and the first few are kept with their rays.

use serde::Serialize;

use super::rays::Query;

/// Relative tolerance on distances.
pub const REL_TOL: f32 = 1e-4;
/// Absolute tolerance, as a fraction of the scene's scale.
pub const ABS_TOL: f32 = 1e-6;
/// Differences tolerated, per query, before the answers are called wrong.
pub const BUDGET: f64 = 1e-4;
/// Differences kept in full.
const EXAMPLES: usize = 5;

/// One query's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Answer {
    /// The object hit and its distance.
    Closest(Option<(u32, f32)>),
    Any(bool),
}

impl Answer {
    pub fn is_hit(self) -> bool {
        matches!(self, Answer::Closest(Some(_)) | Answer::Any(true))
    }
}

/// The outcome of one comparison.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Check {
    pub queries: usize,
    /// Answers that do not agree.
    pub differ: usize,
    /// Agreeing answers that name different objects at the same distance.
    pub ties: usize,
    /// Hits of the checked side (the timed runs must give as many).
    pub hits: u64,
    /// The first differences, with their rays.
    pub examples: Vec<String>,
}

impl Check {
    /// Whether the differences stay within [`BUDGET`].
    pub fn ok(&self) -> bool {
        self.differ as f64 <= (BUDGET * self.queries as f64).ceil()
    }

    /// "ok", "ok (3 differ)" or "WRONG (1234 differ)".
    pub fn verdict(&self) -> String {
        match (self.differ, self.ok()) {
            (0, _) => "ok".to_string(),
            (d, true) => format!("ok ({d} differ)"),
            (d, false) => format!("WRONG ({d} differ)"),
        }
    }
}

/// The scale of a scene for distance tolerances: its largest coordinate.
pub fn scale_of(bounds: &crate::geometry::Aabb) -> f32 {
    bounds
        .lo
        .abs()
        .max(bounds.hi.abs())
        .max_element()
        .max(f32::MIN_POSITIVE)
}

fn close(a: f32, b: f32, q: &Query, scale: f32) -> bool {
    let scale = scale.max(q.ray.org.abs().max_element());
    let abs = ABS_TOL * scale / q.ray.dir.length();
    (a - b).abs() <= REL_TOL * a.abs().max(b.abs()) + abs
}

fn describe(a: Answer) -> String {
    match a {
        Answer::Closest(None) => "no hit".into(),
        Answer::Closest(Some((id, t))) => format!("id {id} at t = {t:?}"),
        Answer::Any(true) => "occluded".into(),
        Answer::Any(false) => "not occluded".into(),
    }
}

/// `got` beside `want`, query by query.
pub fn compare(list: &[Query], got: &[Answer], want: &[Answer], scale: f32) -> Check {
    let mut c = Check {
        queries: list.len().min(got.len()).min(want.len()),
        hits: got.iter().filter(|a| a.is_hit()).count() as u64,
        ..Default::default()
    };
    for (i, ((q, &a), &b)) in list.iter().zip(got).zip(want).enumerate() {
        let agree = match (a, b) {
            (Answer::Closest(None), Answer::Closest(None)) => true,
            (Answer::Closest(Some((ia, ta))), Answer::Closest(Some((ib, tb)))) => {
                let ok = close(ta, tb, q, scale);
                if ok && ia != ib {
                    c.ties += 1;
                }
                ok
            }
            (Answer::Any(x), Answer::Any(y)) => x == y,
            _ => false,
        };
        if agree {
            continue;
        }
        c.differ += 1;
        if c.examples.len() < EXAMPLES {
            let r = &q.ray;
            c.examples.push(format!(
                "query {i}: org [{:?}, {:?}, {:?}] dir [{:?}, {:?}, {:?}] tmin {:?} tmax {:?}: {} vs Embree's {}",
                r.org.x,
                r.org.y,
                r.org.z,
                r.dir.x,
                r.dir.y,
                r.dir.z,
                r.tmin,
                r.tmax,
                describe(a),
                describe(b)
            ));
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use glam::Vec3;

    #[test]
    fn ties_agree_and_misses_do_not() {
        let q = Query {
            ray: Ray::new(Vec3::ZERO, Vec3::X, 0.0, f32::INFINITY),
            any: false,
        };
        let list = [q, q, q];
        let got = [
            Answer::Closest(Some((1, 2.0))),
            Answer::Closest(Some((2, 2.0001))),
            Answer::Closest(None),
        ];
        let want = [
            Answer::Closest(Some((1, 2.0))),
            Answer::Closest(Some((3, 2.0))),
            Answer::Closest(Some((3, 2.0))),
        ];
        let c = compare(&list, &got, &want, 1.0);
        assert_eq!((c.queries, c.differ, c.ties, c.hits), (3, 1, 1, 2));
        // One difference in three queries is within ceil(1e-4 * 3) = 1.
        assert_eq!(c.verdict(), "ok (1 differ)");
        assert_eq!(c.examples.len(), 1);
        let c = compare(&list, &got[2..].repeat(3), &want[2..].repeat(3), 1.0);
        assert_eq!(c.verdict(), "WRONG (3 differ)");
    }
}
