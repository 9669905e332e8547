//! The per-RSA summary over the scenes, and the targets set beside
//! what a run measured.

use super::fit::PowerLaw;
use super::measure::Row;
use super::report::{Alpha, SceneResult, Summary, Sweep, TargetCheck};
use super::timing::Spread;

/// The labels of the rows, in their first order.
fn labels<'a>(rows: impl Iterator<Item = &'a Row>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for r in rows {
        if !out.contains(&r.rsa) {
            out.push(r.rsa.clone());
        }
    }
    out
}

fn geomean(xs: &[f64]) -> f64 {
    let v: Vec<f64> = xs
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if v.is_empty() {
        return f64::NAN;
    }
    (v.iter().map(|x| x.ln()).sum::<f64>() / v.len() as f64).exp()
}

fn worst(
    items: impl Iterator<Item = (f64, String)>,
    higher_is_worse: bool,
) -> Option<(f64, String)> {
    items
        .filter(|(x, _)| x.is_finite())
        .fold(None, |acc, (x, at)| match acc {
            Some((y, _)) if (higher_is_worse && y >= x) || (!higher_is_worse && y <= x) => acc,
            _ => Some((x, at)),
        })
}

fn med(s: &Option<Spread>) -> f64 {
    s.map_or(f64::NAN, |s| s.median)
}

/// One line per RSA over all scenes.
pub fn summarize(scenes: &[SceneResult]) -> Vec<Summary> {
    labels(scenes.iter().flat_map(|s| &s.rows))
        .into_iter()
        .map(|label| {
            let rows: Vec<(&str, &Row)> = scenes
                .iter()
                .flat_map(|s| s.rows.iter().map(move |r| (s.name.as_str(), r)))
                .filter(|(_, r)| r.rsa == label && r.error.is_none())
                .collect();
            let at = |f: fn(&Row) -> f64| rows.iter().map(move |(s, r)| (f(r), s.to_string()));
            Summary {
                scenes: rows.len(),
                geomean_vs_embree: geomean(
                    &rows
                        .iter()
                        .map(|(_, r)| med(&r.vs_reference()))
                        .collect::<Vec<_>>(),
                ),
                worst_vs_embree: worst(at(|r| med(&r.vs_reference())), true),
                geomean_build_vs_embree: geomean(
                    &rows
                        .iter()
                        .map(|(_, r)| med(&r.build_vs_embree))
                        .collect::<Vec<_>>(),
                ),
                worst_counting_ratio: worst(at(|r| med(&r.counting_ratio)), true),
                worst_two_threads: worst(at(|r| med(&r.two_threads)), false),
                wrong: rows
                    .iter()
                    .filter(|(_, r)| r.check.as_ref().is_some_and(|c| !c.ok()))
                    .map(|(s, _)| s.to_string())
                    .collect(),
                rsa: label,
            }
        })
        .collect()
}

/// Alpha for every RSA of the sweep: least squares of log(T per ray)
/// against log N, over the medians and round by round.
pub fn alphas(points: &[super::report::SweepPoint]) -> Vec<Alpha> {
    labels(points.iter().flat_map(|p| &p.rows))
        .into_iter()
        .map(|label| {
            let rows: Vec<(f64, &Row)> = points
                .iter()
                .filter_map(|p| {
                    p.rows
                        .iter()
                        .find(|r| r.rsa == label && r.error.is_none())
                        .map(|r| (p.triangles as f64, r))
                })
                .collect();
            let n: Vec<f64> = rows.iter().map(|(n, _)| *n).collect();
            let per_ray = |r: &Row, t: f64| t / r.queries.max(1) as f64;
            let t: Vec<f64> = rows
                .iter()
                .map(|(_, r)| per_ray(r, med(&r.t_rsa)))
                .collect();
            let fit = super::fit::power_law(&n, &t);
            let rounds = rows
                .iter()
                .map(|(_, r)| r.samples.count_off.len())
                .min()
                .unwrap_or(0);
            let per_round: Vec<f64> = (0..rounds)
                .filter_map(|k| {
                    let t: Vec<f64> = rows
                        .iter()
                        .map(|(_, r)| per_ray(r, r.samples.count_off[k]))
                        .collect();
                    super::fit::power_law(&n, &t).map(|f: PowerLaw| f.alpha)
                })
                .collect();
            Alpha {
                rsa: label,
                fit,
                per_round: Spread::of(&per_round),
            }
        })
        .collect()
}

/// The rows of RSA `name`: those labelled exactly `name`, else those whose
/// registry name it is.
fn rows_of<'a>(
    rows: impl Iterator<Item = (String, &'a Row)> + Clone,
    name: &str,
) -> Vec<(String, &'a Row)> {
    let exact: Vec<_> = rows.clone().filter(|(_, r)| r.rsa == name).collect();
    if !exact.is_empty() {
        return exact;
    }
    rows.filter(|(_, r)| r.rsa.split([':', ';']).next() == Some(name))
        .collect()
}

struct Judge<'a> {
    scenes: &'a [SceneResult],
    sweep: Option<&'a Sweep>,
}

impl Judge<'_> {
    fn scene_rows(&self, name: &str) -> Vec<(String, &Row)> {
        rows_of(
            self.scenes
                .iter()
                .flat_map(|s| s.rows.iter().map(move |r| (s.name.clone(), r))),
            name,
        )
    }

    fn largest_rows(&self, name: &str) -> Vec<(String, &Row)> {
        let Some(p) = self
            .sweep
            .and_then(|s| s.points.iter().max_by_key(|p| p.triangles))
        else {
            return Vec::new();
        };
        rows_of(
            p.rows
                .iter()
                .map(move |r| (format!("teapot mesh {} triangles", p.triangles), r)),
            name,
        )
    }

    /// The SPD scenes' rows and the sweep's.
    fn all_rows(&self, name: &str) -> Vec<(String, &Row)> {
        let mut rows = self.scene_rows(name);
        rows.extend(self.sweep_rows(name));
        rows
    }

    fn sweep_rows(&self, name: &str) -> Vec<(String, &Row)> {
        let Some(s) = self.sweep else {
            return Vec::new();
        };
        rows_of(
            s.points.iter().flat_map(|p| {
                p.rows
                    .iter()
                    .map(move |r| (format!("teapot mesh {} triangles", p.triangles), r))
            }),
            name,
        )
    }
}

fn target(
    what: String,
    upper: bool,
    limit: f64,
    rows: Vec<(String, &Row)>,
    value: fn(&Row) -> f64,
) -> TargetCheck {
    let wrong: Vec<String> = rows
        .iter()
        .filter(|(_, r)| r.check.as_ref().is_some_and(|c| !c.ok()) || r.error.is_some())
        .map(|(at, _)| at.clone())
        .collect();
    let w = worst(rows.iter().map(|(at, r)| (value(r), at.clone())), upper);
    let (measured, mut at, mut met) = match w {
        None => (None, "not measured in this run".to_string(), None),
        Some((x, at)) => (
            Some(x),
            at,
            Some(if upper { x <= limit } else { x >= limit }),
        ),
    };
    if !wrong.is_empty() {
        at = format!("{at}; answers wrong or failed on {}", wrong.join(", "));
        met = Some(false);
    }
    TargetCheck {
        target: what,
        relation: if upper { "<=" } else { ">=" }.into(),
        limit,
        measured,
        at,
        met,
    }
}

/// The targets of the race against Embree (Embree called straight where
/// it was measured): the worst median of each over where it applies.
pub fn judge(scenes: &[SceneResult], sweep: Option<&Sweep>) -> Vec<TargetCheck> {
    let j = Judge { scenes, sweep };
    let mut out = Vec::new();
    // T_RSA against Embree called straight: bvh at most 1.0 on every SPD
    // scene and 1.1 on the meshes, never above 1.25; the kd-tree at most
    // 2.0 everywhere.
    for (name, over, limit, rows) in [
        ("bvh", "every SPD scene", 1.0, j.scene_rows("bvh")),
        ("bvh", "the meshes of the sweep", 1.1, j.sweep_rows("bvh")),
        ("bvh", "anywhere", 1.25, j.all_rows("bvh")),
        (
            "kdtree",
            "every SPD scene and mesh",
            2.0,
            j.all_rows("kdtree"),
        ),
    ] {
        out.push(target(
            format!("{name} T_RSA / Embree T_RSA, {over}"),
            true,
            limit,
            rows,
            |r| med(&r.vs_reference()),
        ));
    }
    for (name, limit) in [("bvh", 1.5), ("kdtree", 4.0)] {
        out.push(target(
            format!("{name} T_B (1 thread) / Embree T_B (1 thread)"),
            true,
            limit,
            j.all_rows(name),
            |r| med(&r.build_vs_embree),
        ));
    }
    for name in ["kdtree", "bvh"] {
        out.push(target(
            format!("{name} T_RSA counting on / counting off"),
            true,
            1.02,
            j.scene_rows(name),
            |r| med(&r.counting_ratio),
        ));
    }
    let alpha = sweep.and_then(|s| {
        s.alpha.iter().find(|a| a.rsa == "bvh").or_else(|| {
            s.alpha
                .iter()
                .find(|a| a.rsa.split([':', ';']).next() == Some("bvh"))
        })
    });
    out.push(TargetCheck {
        target: "bvh alpha of T_RSA per ray ~ N^alpha over the sweep".into(),
        relation: "<=".into(),
        limit: 0.2,
        measured: alpha.and_then(|a| a.fit.map(|f| f.alpha)),
        at: match (sweep, alpha.and_then(|a| a.fit)) {
            (Some(s), Some(f)) => format!(
                "{} meshes, {}-{} triangles, r2 {:.3}",
                f.points,
                s.points.iter().map(|p| p.triangles).min().unwrap_or(0),
                s.points.iter().map(|p| p.triangles).max().unwrap_or(0),
                f.r2
            ),
            _ => "not measured in this run".into(),
        },
        met: alpha.and_then(|a| a.fit.map(|f| f.alpha <= 0.2)),
    });
    for name in ["bvh", "kdtree"] {
        out.push(target(
            format!("{name} throughput from 2 threads at once / from 1, SPD scenes"),
            false,
            1.8,
            j.scene_rows(name)
                .into_iter()
                .filter(|(_, r)| r.two_threads.is_some())
                .collect(),
            |r| med(&r.two_threads),
        ));
        out.push(target(
            format!("{name} throughput from 2 threads at once / from 1, the largest mesh"),
            false,
            1.8,
            j.largest_rows(name)
                .into_iter()
                .filter(|(_, r)| r.two_threads.is_some())
                .collect(),
            |r| med(&r.two_threads),
        ));
    }
    out
}
