//! The comparison as Markdown, CSV or JSON.

use std::fmt::Write as _;

use serde_json::{json, Value};

use crate::error::{Error, Result, Status};
use crate::report::conditions::SCHEMA_VERSION;

use super::load::Input;
use super::measures::{Comparison, MEASURES};
use super::statistics::{COVERAGE, RESAMPLES, SEED};

/// What the tables show for an unknown or missing value.
const UNKNOWN: &str = "—";

/// A value as the tables show it: four decimals, or [`UNKNOWN`].
pub fn g(x: Option<f64>) -> String {
    x.map_or(UNKNOWN.into(), |x| format!("{x:.4}"))
}

/// How "vs baseline" and the self-comparisons decide, in words.
pub const SIGNIFICANCE: &str = "a difference of Θ_IT + Θ_TS (and so of the ratio of times) is significant when the two 90 % intervals (bootstraps over each input's runs) do not overlap: about a 2 % two-sided test for independent estimates of like spread; overlapping intervals are \"not significant\"";

/// How the statistics are made, in words.
pub fn method() -> String {
    format!(
        "statistics over the scenes where a measure is known: minimum, maximum, average and sample variance (n − 1; the paper does not say which); ratios to the baseline per scene, their geometric mean over the scenes with a {:.0} % percentile bootstrap interval ({RESAMPLES} resamples of the scenes, seed {SEED:#x})",
        COVERAGE * 100.0
    )
}

/// The comparison as JSON, with the inputs' conditions.
pub fn json(inputs: &[Input], c: &Comparison) -> String {
    let keys: Vec<Value> = MEASURES
        .iter()
        .map(|m| json!({"key": m.key, "name": m.name}))
        .collect();
    let per_scene: Vec<Value> = c
        .per_scene
        .iter()
        .map(|(scene, rows)| {
            let rows: Vec<Value> = rows
                .iter()
                .map(|r| {
                    let mut values = serde_json::Map::new();
                    let mut ratios = serde_json::Map::new();
                    for (m, cell) in MEASURES.iter().zip(&r.measures) {
                        values.insert(m.key.into(), json!(cell.value));
                        ratios.insert(m.key.into(), json!(cell.ratio));
                    }
                    json!({"series": r.series, "missing": r.missing, "values": values,
                           "ratios": ratios, "theta_rsa_ci": r.theta_rsa_ci,
                           "significance": r.significance})
                })
                .collect();
            json!({"scene": scene, "rsas": rows})
        })
        .collect();
    let statistics: Vec<Value> = c
        .statistics
        .iter()
        .map(|(series, stats)| {
            let mut m = serde_json::Map::new();
            for (k, s) in MEASURES.iter().zip(stats) {
                m.insert(k.key.into(), json!(s));
            }
            json!({"series": series, "measures": m})
        })
        .collect();
    let doc = json!({
        "schema_version": SCHEMA_VERSION,
        "inputs": inputs.iter().map(|i| json!({"path": i.path, "conditions": i.conditions})).collect::<Vec<_>>(),
        "baseline": c.baseline,
        "series": c.series,
        "scenes": c.scenes,
        "measures": keys,
        "method": method(),
        "per_scene": per_scene,
        "statistics": statistics,
        "missing": c.missing.iter().map(|(s, r)| json!({"scene": s, "series": r})).collect::<Vec<_>>(),
        "disagreements": c.disagreements,
        "t_shoot_ratios_withheld": c.withheld,
        "self_comparisons": c.self_comparisons,
        "significance_method": SIGNIFICANCE,
    });
    serde_json::to_string_pretty(&doc).expect("a comparison serialises")
}

fn md_table(out: &mut String, head: &[String], body: &[Vec<String>]) {
    let _ = writeln!(out, "| {} |", head.join(" | "));
    let _ = writeln!(out, "|---|{}", "---:|".repeat(head.len().saturating_sub(1)));
    for row in body {
        let _ = writeln!(out, "| {} |", row.join(" | "));
    }
}

/// The comparison as Markdown: the warnings first, then per scene every
/// measure and its ratio, then the statistics over the scenes.
pub fn markdown(inputs: &[Input], c: &Comparison) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Comparison (section 7), baseline `{}`\n", c.baseline);
    for (i, input) in inputs.iter().enumerate() {
        let cond = input.conditions.as_ref();
        let _ = writeln!(
            s,
            "- input {}: `{}` — CPU {}, {}, commit {}, {}",
            i + 1,
            input.path,
            cond.and_then(|c| c.cpu_model.clone())
                .unwrap_or_else(|| "not recorded".into()),
            cond.map_or("compiler not recorded".into(), |c| c.rustc.clone()),
            cond.and_then(|c| c.git_commit.clone())
                .unwrap_or_else(|| "not recorded".into()),
            cond.map_or("estimator not recorded".into(), |c| c.estimator.clone()),
        );
    }
    for d in &c.disagreements {
        let _ = writeln!(
            s,
            "\n**DISAGREEMENT**: {} on {}: {} is {} in input {} but {} in input {} (Sigma and Delta must not depend on the machine)",
            d.rsa,
            d.scene,
            d.key,
            g(d.values[0]),
            d.inputs[0] + 1,
            g(d.values[1]),
            d.inputs[1] + 1
        );
    }
    for w in &c.withheld {
        let _ = writeln!(
            s,
            "\nT_R − T_app ratios of `{}` to `{}` withheld: {}",
            w.series,
            c.baseline,
            w.differing.join("; ")
        );
    }
    for (scene, series) in &c.missing {
        let _ = writeln!(s, "\nmissing: `{series}` on {scene}");
    }
    if !c.self_comparisons.is_empty() {
        let _ = writeln!(
            s,
            "\n### The same RSA in two inputs (a regression check)\n\n{SIGNIFICANCE}.\n"
        );
        let (head, body) = self_comparison_cells(c);
        md_table(&mut s, &head, &body);
    }
    let mut head = vec!["RSA".to_string()];
    head.extend(MEASURES.iter().map(|m| m.name.to_string()));
    head.push("Θ_IT + Θ_TS 90 %".into());
    head.push("vs baseline".into());
    for (scene, rows) in &c.per_scene {
        let _ = writeln!(
            s,
            "\n### {scene} (each value, and its ratio to `{}`)\n",
            c.baseline
        );
        let body: Vec<Vec<String>> = rows
            .iter()
            .map(|r| {
                let mut v = vec![r.series.clone()];
                if r.missing {
                    v.extend(std::iter::repeat_n(
                        "missing".to_string(),
                        MEASURES.len() + 2,
                    ));
                    return v;
                }
                v.extend(
                    r.measures
                        .iter()
                        .map(|c| format!("{} ({})", g(c.value), g(c.ratio))),
                );
                v.push(
                    r.theta_rsa_ci
                        .map_or(UNKNOWN.into(), |[lo, hi]| format!("{lo:.4}–{hi:.4}")),
                );
                v.push(r.significance.map_or(UNKNOWN.into(), |x| x.word().into()));
                v
            })
            .collect();
        md_table(&mut s, &head, &body);
    }
    let _ = writeln!(
        s,
        "\n### Over the {} scenes\n\n{}\n",
        c.scenes.len(),
        method()
    );
    let mut head = vec!["RSA".to_string(), "measure".to_string()];
    head.extend(
        [
            "n",
            "min",
            "max",
            "average",
            "variance",
            "geo. mean ratio",
            "90 % interval",
        ]
        .map(String::from),
    );
    let mut body = Vec::new();
    for (series, stats) in &c.statistics {
        for (m, st) in MEASURES.iter().zip(stats) {
            let v = &st.values;
            body.push(vec![
                series.clone(),
                m.name.to_string(),
                v.n.to_string(),
                g(v.min),
                g(v.max),
                g(v.mean),
                g(v.variance),
                g(st.ratio.geomean),
                st.ratio
                    .interval
                    .map_or(UNKNOWN.into(), |[lo, hi]| format!("{lo:.4}–{hi:.4}")),
            ]);
        }
    }
    md_table(&mut s, &head, &body);
    s
}

/// A measure's symbol in LaTeX.
fn latex_symbol(key: &str) -> &'static str {
    match key {
        "memory" => "$N_G + N_E$",
        "hierarchy" => "$N_G / N_E$",
        "empty_space" => "$N_{EE} / N_E$",
        "r_itm" => "$r_{ITM}$",
        "n_ts" => "$N_{TS}$",
        "empty_steps" => "$N_{EETS} / N_{ETS}$",
        "theta_it" => "$\\Theta_{IT}$",
        "theta_ts" => "$\\Theta_{TS}$",
        "theta_rsa" => "$\\Theta_{IT} + \\Theta_{TS}$",
        "t_shoot" => "$T_R - T_{app}$",
        _ => "?",
    }
}

/// Text set as itself in LaTeX.
fn latex_escape(t: &str) -> String {
    let mut s = String::new();
    for c in t.chars() {
        match c {
            '\\' => s.push_str("\\textbackslash{}"),
            '&' | '%' | '$' | '#' | '_' | '{' | '}' => {
                s.push('\\');
                s.push(c);
            }
            '~' => s.push_str("\\textasciitilde{}"),
            '^' => s.push_str("\\textasciicircum{}"),
            _ => s.push(c),
        }
    }
    s
}

/// The comparison as LaTeX `tabular`s, for a paper: per scene, each RSA's
/// measures with their ratios to the baseline below them; then, over the
/// scenes, each measure's average and the geometric mean of its ratios.
pub fn latex(c: &Comparison) -> String {
    let mut s = String::new();
    let cols = format!("l{}", "r".repeat(MEASURES.len()));
    let head: Vec<&str> = MEASURES.iter().map(|m| latex_symbol(m.key)).collect();
    let cell = |x: Option<f64>| x.map_or("---".to_string(), |x| format!("{x:.4}"));
    let _ = writeln!(
        s,
        "% section 7 comparison, baseline {}; in parentheses each value's ratio to it",
        c.baseline
    );
    for (scene, rows) in &c.per_scene {
        let _ = writeln!(s, "% {}", scene);
        let _ = writeln!(s, "\\begin{{tabular}}{{{cols}}}");
        let _ = writeln!(
            s,
            "\\multicolumn{{{}}}{{l}}{{{}}} \\\\",
            MEASURES.len() + 1,
            latex_escape(scene)
        );
        let _ = writeln!(s, "RSA & {} \\\\ \\hline", head.join(" & "));
        for r in rows {
            let name = latex_escape(&r.series);
            if r.missing {
                let _ = writeln!(
                    s,
                    "{name} & \\multicolumn{{{}}}{{c}}{{missing}} \\\\",
                    MEASURES.len()
                );
                continue;
            }
            let values: Vec<String> = r.measures.iter().map(|m| cell(m.value)).collect();
            let ratios: Vec<String> = r
                .measures
                .iter()
                .map(|m| m.ratio.map_or("---".into(), |x| format!("({x:.4})")))
                .collect();
            let _ = writeln!(s, "{name} & {} \\\\", values.join(" & "));
            let _ = writeln!(s, " & {} \\\\", ratios.join(" & "));
        }
        let _ = writeln!(s, "\\end{{tabular}}\n");
    }
    let _ = writeln!(
        s,
        "% over the {} scenes: average (geometric mean of the ratios)",
        c.scenes.len()
    );
    let _ = writeln!(s, "\\begin{{tabular}}{{{cols}}}");
    let _ = writeln!(s, "RSA & {} \\\\ \\hline", head.join(" & "));
    for (series, stats) in &c.statistics {
        let v: Vec<String> = stats
            .iter()
            .map(|st| {
                format!(
                    "{} ({})",
                    cell(st.values.mean),
                    st.ratio.geomean.map_or("---".into(), |x| format!("{x:.4}"))
                )
            })
            .collect();
        let _ = writeln!(s, "{} & {} \\\\", latex_escape(series), v.join(" & "));
    }
    let _ = writeln!(s, "\\end{{tabular}}");
    s
}

/// The head and the rows of the table of every RSA against itself, as
/// plain text (the HTML page escapes them).
pub fn self_comparison_cells(c: &Comparison) -> (Vec<String>, Vec<Vec<String>>) {
    let head = [
        "RSA",
        "scene",
        "inputs",
        "Θ_IT + Θ_TS",
        "90 % intervals",
        "ratio",
        "difference",
    ]
    .map(String::from)
    .to_vec();
    let ci = |x: Option<[f64; 2]>| x.map_or(UNKNOWN.into(), |[lo, hi]| format!("{lo:.4}–{hi:.4}"));
    let body = c
        .self_comparisons
        .iter()
        .map(|x| {
            vec![
                x.rsa.clone(),
                x.scene.clone(),
                format!("{} → {}", x.inputs[0] + 1, x.inputs[1] + 1),
                format!("{} → {}", g(x.theta_rsa[0]), g(x.theta_rsa[1])),
                format!("{} / {}", ci(x.theta_rsa_ci[0]), ci(x.theta_rsa_ci[1])),
                g(x.ratio),
                x.significance.map_or(UNKNOWN.into(), |v| v.word().into()),
            ]
        })
        .collect();
    (head, body)
}

/// The comparison as CSV: one line per scene, RSA and measure.
pub fn csv(c: &Comparison) -> Result<String> {
    let bad = |e: ::csv::Error| Error::new(Status::ErrIo, format!("CSV: {e}"));
    let mut w = ::csv::Writer::from_writer(Vec::new());
    w.write_record(["scene", "rsa", "measure", "value", "ratio", "missing"])
        .map_err(bad)?;
    for (scene, rows) in &c.per_scene {
        for r in rows {
            for (m, cell) in MEASURES.iter().zip(&r.measures) {
                let f = |x: Option<f64>| x.map_or(UNKNOWN.to_string(), |x| x.to_string());
                w.write_record([
                    scene.as_str(),
                    &r.series,
                    m.key,
                    &f(cell.value),
                    &f(cell.ratio),
                    if r.missing { "missing" } else { "" },
                ])
                .map_err(bad)?;
            }
        }
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::new(Status::ErrIo, format!("CSV: {e}")))?;
    Ok(String::from_utf8(bytes).expect("CSV of UTF-8 fields"))
}
