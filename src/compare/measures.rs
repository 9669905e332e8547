//! The measures of section 7 per scene and RSA, their ratios to a
//! baseline RSA, the statistics over the scenes, and the checks that make
//! a comparison fair: which scenes or RSAs are missing, whether Sigma and
//! Delta agree where two inputs measured the same, and whether the
//! conditions allow T_R - T_app to be compared at all.

use serde::Serialize;

use crate::error::{Error, Result};

use super::load::{Entry, Input, SIGMA_DELTA};
use super::statistics::{geomean, summary, GeoMean, Summary};

/// The measures of section 7: a key, its name, what it counts (for the
/// axis of its chart), and how it is made of an entry.
pub struct Measure {
    pub key: &'static str,
    pub name: &'static str,
    pub unit: &'static str,
    pub of: fn(&Entry) -> Option<f64>,
}

fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    let r = a? / b?;
    r.is_finite().then_some(r)
}

/// The key of the time measure, whose ratios need the same conditions.
pub const SHOOTING: &str = "t_shoot";

pub const MEASURES: [Measure; 10] = [
    Measure {
        key: "memory",
        name: "N_G + N_E",
        unit: "nodes",
        of: |e| Some(e.get("n_g")? + e.get("n_e")?),
    },
    Measure {
        key: "hierarchy",
        name: "N_G / N_E",
        unit: "generic / elementary nodes",
        of: |e| ratio(e.get("n_g"), e.get("n_e")),
    },
    Measure {
        key: "empty_space",
        name: "N_EE / N_E",
        unit: "empty / elementary nodes",
        of: |e| ratio(e.get("n_ee"), e.get("n_e")),
    },
    Measure {
        key: "r_itm",
        name: "r_ITM",
        unit: "tests / minimum tests",
        of: |e| e.get("r_itm"),
    },
    Measure {
        key: "n_ts",
        name: "N_TS",
        unit: "nodes visited per query",
        of: |e| e.get("n_ts"),
    },
    Measure {
        key: "empty_steps",
        name: "N_EETS / N_ETS",
        unit: "empty / elementary steps",
        of: |e| ratio(e.get("n_eets"), e.get("n_ets")),
    },
    Measure {
        key: "theta_it",
        name: "Θ_IT",
        unit: "× T_RSA_MIN",
        of: |e| e.get("theta_it"),
    },
    Measure {
        key: "theta_ts",
        name: "Θ_TS",
        unit: "× T_RSA_MIN",
        of: |e| e.get("theta_ts"),
    },
    Measure {
        key: "theta_rsa",
        name: "Θ_IT + Θ_TS",
        unit: "× T_RSA_MIN",
        of: |e| Some(e.get("theta_it")? + e.get("theta_ts")?),
    },
    Measure {
        key: SHOOTING,
        name: "T_R − T_app",
        unit: "s",
        of: |e| Some(e.get("t_r")? - e.t_app?),
    },
];

/// One RSA of one input: a column of the comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Series {
    /// The RSA's name, with `#input` where several inputs hold it.
    pub label: String,
    pub rsa: String,
    /// The index of its input.
    pub input: usize,
}

/// A measure of one RSA on one scene, and its ratio to the baseline's.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    pub value: Option<f64>,
    pub ratio: Option<f64>,
}

/// One RSA on one scene: every measure, or missing.
#[derive(Debug, Clone, Serialize)]
pub struct SceneRow {
    pub series: String,
    pub missing: bool,
    /// By the keys of [`MEASURES`], in order.
    pub measures: Vec<Cell>,
    /// The 90 % interval of Θ_IT + Θ_TS, where the input has one.
    pub theta_rsa_ci: Option<[f64; 2]>,
    /// Whether Θ_IT + Θ_TS (and so the ratio of times) differs from the
    /// baseline's beyond the noise ([`significance`]); None for the
    /// baseline, or without both intervals.
    pub significance: Option<Significance>,
}

/// Whether two measured values differ beyond their runs' noise: their 90 %
/// intervals (bootstraps over each input's runs) do not overlap. Disjoint
/// 90 % intervals of two independent, roughly normal estimates of like
/// spread put their difference beyond 2.33 of its standard errors, a
/// two-sided test at about the 2 % level;
/// overlapping ones do not rule a difference out, so the verdict errs on
/// the side of "not significant", which keeps a reader from ranking two
/// RSAs on noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Significance {
    /// Lower than the other, its interval entirely below.
    Lower,
    /// Higher, its interval entirely above.
    Higher,
    /// The intervals overlap.
    NotSignificant,
}

impl Significance {
    pub fn word(self) -> &'static str {
        match self {
            Significance::Lower => "lower",
            Significance::Higher => "higher",
            Significance::NotSignificant => "not significant",
        }
    }
}

/// The significance of `a` against `b` by their intervals.
pub fn significance(a: Option<[f64; 2]>, b: Option<[f64; 2]>) -> Option<Significance> {
    let ([alo, ahi], [blo, bhi]) = (a?, b?);
    Some(if ahi < blo {
        Significance::Lower
    } else if alo > bhi {
        Significance::Higher
    } else {
        Significance::NotSignificant
    })
}

/// The same RSA on the same scene in two inputs (two machines, commits or
/// estimators): its Θ_IT + Θ_TS in each, and whether they differ beyond
/// the noise, a regression check.
#[derive(Debug, Clone, Serialize)]
pub struct SelfComparison {
    pub rsa: String,
    pub scene: String,
    pub inputs: [usize; 2],
    pub theta_rsa: [Option<f64>; 2],
    pub theta_rsa_ci: [Option<[f64; 2]>; 2],
    /// The second's ratio to the first.
    pub ratio: Option<f64>,
    pub significance: Option<Significance>,
}

/// Over the set of scenes, for one RSA and one measure.
#[derive(Debug, Clone, Serialize)]
pub struct Stat {
    pub values: Summary,
    pub ratio: GeoMean,
}

/// Where two inputs hold the same RSA and scene and Sigma or Delta differ.
#[derive(Debug, Clone, Serialize)]
pub struct Disagreement {
    pub scene: String,
    pub rsa: String,
    pub key: String,
    pub inputs: [usize; 2],
    pub values: [Option<f64>; 2],
}

/// Why the T_R − T_app ratios of a series to the baseline are withheld.
#[derive(Debug, Clone, Serialize)]
pub struct Withheld {
    pub series: String,
    /// The differing conditions, as `HW (cpu_model): A ≠ B`.
    pub differing: Vec<String>,
}

/// The comparison of the inputs.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub baseline: String,
    pub series: Vec<Series>,
    pub scenes: Vec<String>,
    /// Per scene, one row per series.
    pub per_scene: Vec<(String, Vec<SceneRow>)>,
    /// Per series, one [`Stat`] per measure.
    pub statistics: Vec<(String, Vec<Stat>)>,
    /// (scene, series) present in no input.
    pub missing: Vec<(String, String)>,
    pub disagreements: Vec<Disagreement>,
    pub withheld: Vec<Withheld>,
    /// Every RSA measured in more than one input, against itself.
    pub self_comparisons: Vec<SelfComparison>,
}

/// The conditions under which two inputs' T_R − T_app differ: the paper's
/// HW, COMP and IMPL.
pub fn differing(a: &Input, b: &Input) -> Vec<String> {
    let (Some(x), Some(y)) = (&a.conditions, &b.conditions) else {
        return vec!["the conditions are not recorded in both inputs".into()];
    };
    let comp = |c: &crate::report::conditions::Conditions| {
        format!("{}; {}; {}", c.rustc, c.build, c.target_features)
    };
    let mut v = Vec::new();
    let mut check = |what: &str, p: String, q: String| {
        if p != q {
            v.push(format!("{what}: {p} ≠ {q}"));
        }
    };
    check(
        "HW (cpu_model)",
        x.cpu_model.clone().unwrap_or_default(),
        y.cpu_model.clone().unwrap_or_default(),
    );
    check("COMP (rustc, build, target features)", comp(x), comp(y));
    check(
        "IMPL (git_commit)",
        x.git_commit.clone().unwrap_or_default(),
        y.git_commit.clone().unwrap_or_default(),
    );
    v
}

fn same(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => (x - y).abs() <= 1e-9 * x.abs().max(y.abs()),
        (None, None) => true,
        _ => false,
    }
}

/// Compare `inputs`, ratios to the series `baseline` names (a label or an
/// RSA; the first series by default).
pub fn compare(inputs: &[Input], baseline: Option<&str>) -> Result<Comparison> {
    let mut series: Vec<Series> = Vec::new();
    let mut scenes: Vec<String> = Vec::new();
    for (i, input) in inputs.iter().enumerate() {
        for e in &input.entries {
            if !series.iter().any(|s| s.input == i && s.rsa == e.rsa) {
                series.push(Series {
                    label: e.rsa.clone(),
                    rsa: e.rsa.clone(),
                    input: i,
                });
            }
            if !scenes.contains(&e.scene) {
                scenes.push(e.scene.clone());
            }
        }
    }
    let shared: Vec<bool> = series
        .iter()
        .map(|s| series.iter().filter(|t| t.rsa == s.rsa).count() > 1)
        .collect();
    for (s, shared) in series.iter_mut().zip(shared) {
        if shared {
            s.label = format!("{}#{}", s.rsa, s.input + 1);
        }
    }
    let base = match baseline {
        None => series
            .first()
            .ok_or_else(|| Error::invalid("the inputs hold no measurement"))?,
        Some(b) => series
            .iter()
            .find(|s| s.label == b)
            .or_else(|| series.iter().find(|s| s.rsa == b))
            .ok_or_else(|| {
                Error::invalid(format!(
                    "--baseline {b}: no such RSA in the inputs ({})",
                    series
                        .iter()
                        .map(|s| s.label.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?,
    }
    .clone();
    let entry = |s: &Series, scene: &str| {
        inputs[s.input]
            .entries
            .iter()
            .find(|e| e.rsa == s.rsa && e.scene == scene)
    };
    let withheld: Vec<Withheld> = series
        .iter()
        .filter_map(|s| {
            let d = differing(&inputs[s.input], &inputs[base.input]);
            (!d.is_empty()).then(|| Withheld {
                series: s.label.clone(),
                differing: d,
            })
        })
        .collect();
    let time_ok = |s: &Series| !withheld.iter().any(|w| w.series == s.label);
    let mut per_scene = Vec::new();
    let mut missing = Vec::new();
    for scene in &scenes {
        let b = entry(&base, scene);
        let rows: Vec<SceneRow> = series
            .iter()
            .map(|s| {
                let e = entry(s, scene);
                if e.is_none() {
                    missing.push((scene.clone(), s.label.clone()));
                }
                let measures = MEASURES
                    .iter()
                    .map(|m| {
                        let value = e.and_then(m.of);
                        let given = m.key != SHOOTING || time_ok(s);
                        Cell {
                            value,
                            ratio: ratio(value, b.and_then(m.of)).filter(|_| given),
                        }
                    })
                    .collect();
                let ci = e.and_then(|e| e.theta_rsa_ci);
                let is_base = s.label == base.label;
                SceneRow {
                    series: s.label.clone(),
                    missing: e.is_none(),
                    measures,
                    theta_rsa_ci: ci,
                    significance: significance(ci, b.and_then(|b| b.theta_rsa_ci))
                        .filter(|_| !is_base),
                }
            })
            .collect();
        per_scene.push((scene.clone(), rows));
    }
    let statistics = series
        .iter()
        .enumerate()
        .map(|(si, s)| {
            let stats = (0..MEASURES.len())
                .map(|mi| {
                    let cells = per_scene.iter().map(|(_, rows)| &rows[si].measures[mi]);
                    let values: Vec<f64> = cells.clone().filter_map(|c| c.value).collect();
                    let ratios: Vec<f64> = cells.filter_map(|c| c.ratio).collect();
                    Stat {
                        values: summary(&values),
                        ratio: geomean(&ratios),
                    }
                })
                .collect();
            (s.label.clone(), stats)
        })
        .collect();
    let mut disagreements = Vec::new();
    let mut self_comparisons = Vec::new();
    let theta = |e: &Entry| Some(e.get("theta_it")? + e.get("theta_ts")?);
    for (i, a) in series.iter().enumerate() {
        for b in series[i + 1..].iter().filter(|b| b.rsa == a.rsa) {
            for scene in &scenes {
                let (Some(x), Some(y)) = (entry(a, scene), entry(b, scene)) else {
                    continue;
                };
                self_comparisons.push(SelfComparison {
                    rsa: a.rsa.clone(),
                    scene: scene.clone(),
                    inputs: [a.input, b.input],
                    theta_rsa: [theta(x), theta(y)],
                    theta_rsa_ci: [x.theta_rsa_ci, y.theta_rsa_ci],
                    ratio: ratio(theta(y), theta(x)),
                    significance: significance(y.theta_rsa_ci, x.theta_rsa_ci),
                });
                for key in SIGMA_DELTA {
                    if !same(x.get(key), y.get(key)) {
                        disagreements.push(Disagreement {
                            scene: scene.clone(),
                            rsa: a.rsa.clone(),
                            key: key.to_string(),
                            inputs: [a.input, b.input],
                            values: [x.get(key), y.get(key)],
                        });
                    }
                }
            }
        }
    }
    Ok(Comparison {
        baseline: base.label.clone(),
        series,
        scenes,
        per_scene,
        statistics,
        missing,
        disagreements,
        withheld,
        self_comparisons,
    })
}
