//! A comparison as one self-contained HTML page: what is missing or
//! withheld and why, a chart per measure, the statistics over the scenes,
//! the tables per scene and the inputs' test conditions (charts first:
//! what a reader looks at before reading). It is the
//! Markdown report's content (the same [`Comparison`], the same figures),
//! laid out to be looked at: a file to mail or archive that opens offline
//! and prints. Nothing is fetched: the charts are inline SVG, the style
//! is inline, and a Content-Security-Policy forbids every load and every
//! script, so a page that tried would say so in the browser's console.

use std::borrow::Cow;
use std::fmt::Write as _;

use crate::compare::charts;
use crate::compare::format::{g, method};
use crate::compare::load::Input;
use crate::compare::measures::Comparison;
use crate::compare::MEASURES;
use crate::error::Result;
use crate::report::conditions::Conditions;

/// Forbids the page every load and every script.
pub const CSP: &str = "default-src 'none'; style-src 'unsafe-inline'";

const STYLE: &str = "
body { font: 14px/1.45 system-ui, sans-serif; color: #111; max-width: 1320px; margin: 1.5em auto; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: .2em; }
h2 { border-bottom: 1px solid #ccc; margin-top: 1.6em; }
table { border-collapse: collapse; margin: .5em 0 1.4em; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #bbb; padding: .2em .55em; text-align: right; vertical-align: top; }
th[scope=row], td.text { text-align: left; }
thead th { background: #eee; }
td.text { overflow-wrap: anywhere; max-width: 34em; }
.ratio { color: #555; font-size: 85%; }
.warn { border-left: 4px solid #d55e00; background: #fff4ec; padding: .3em .8em; margin: .4em 0; }
.charts { display: flex; flex-wrap: wrap; gap: 1.2em; }
figure { margin: 0; flex: 1 1 520px; max-width: 660px; }
figure svg { display: block; max-width: 100%; height: auto; }
figcaption { font-size: 85%; color: #444; }
@media print {
  body { max-width: none; margin: 0; font-size: 9.5pt; }
  h2 { break-after: avoid; }
  figure, tr { break-inside: avoid; }
  .warn { background: none; }
}
";

/// `s` escaped for HTML text and quoted attributes alike.
fn e(s: &str) -> Cow<'_, str> {
    html_escape::encode_quoted_attribute(s)
}

fn interval(x: Option<[f64; 2]>) -> String {
    x.map_or(g(None), |[lo, hi]| {
        format!("{}–{}", g(Some(lo)), g(Some(hi)))
    })
}

/// A table whose first column heads its rows; `head` and `rows` are HTML.
fn table(out: &mut String, head: &[String], rows: &[Vec<String>]) {
    out.push_str("<table>\n<thead><tr>");
    for h in head {
        let _ = write!(out, "<th scope=\"col\">{h}</th>");
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for r in rows {
        out.push_str("<tr>");
        for (i, cell) in r.iter().enumerate() {
            if i == 0 {
                let _ = write!(out, "<th scope=\"row\">{cell}</th>");
            } else {
                let _ = write!(out, "<td>{cell}</td>");
            }
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody>\n</table>\n");
}

/// What a row of the conditions table shows of an input's conditions.
type Row = (&'static str, fn(&Conditions) -> String);

/// The rows of the conditions table: what section 7 asks a comparison to
/// state (HW, COMP, IMPL) and what else changes a time.
const CONDITION_ROWS: [Row; 17] = [
    ("CPU", |c| c.cpu_model.clone().unwrap_or_else(|| g(None))),
    ("cores", |c| c.cores.to_string()),
    ("BVH kernel (ISA)", |c| c.kernel_isa.clone()),
    ("system", |c| format!("{} {} {}", c.os, c.kernel, c.machine)),
    ("rustc", |c| c.rustc.clone()),
    ("build", |c| c.build.clone()),
    ("target features", |c| c.target_features.clone()),
    ("librsa", |c| c.librsa_version.clone()),
    ("commit", |c| {
        c.git_commit.clone().unwrap_or_else(|| g(None))
    }),
    ("Embree", |c| c.embree_versions.join(", ")),
    ("procedure", |c| {
        let p = &c.procedure;
        let mut v = vec![p.kind.clone()];
        v.extend(p.image_size.map(|n| format!("image {n}")));
        v.extend(p.max_depth.map(|d| format!("depth {d}")));
        v.extend(p.threads.map(|t| format!("{t} threads")));
        if !p.t_r.is_empty() {
            v.push(format!("T_R: {}", p.t_r));
        }
        v.join("; ")
    }),
    ("scenes", |c| {
        let s = &c.procedure.scenes;
        s.iter()
            .map(|s| s.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }),
    ("RSAs", |c| c.rsa_options.join("; ")),
    ("estimator", |c| c.estimator.clone()),
    ("date (UTC)", |c| c.date_utc.clone()),
    ("load at start, end (1, 5, 15 min)", |c| {
        let l =
            |x: Option<[f64; 3]>| x.map_or(g(None), |[a, b, c]| format!("{a:.2}, {b:.2}, {c:.2}"));
        format!("{}; {}", l(c.load_average.start), l(c.load_average.end))
    }),
    ("command line", |c| c.command_line.join(" ")),
];

fn conditions(out: &mut String, inputs: &[Input]) {
    out.push_str("<h2>Test conditions</h2>\n<table>\n<thead><tr><th scope=\"col\"></th>");
    for (i, input) in inputs.iter().enumerate() {
        let _ = write!(
            out,
            "<th scope=\"col\">input {}<br><code>{}</code></th>",
            i + 1,
            e(&input.path)
        );
    }
    out.push_str("</tr></thead>\n<tbody>\n");
    for (name, of) in CONDITION_ROWS {
        let _ = write!(out, "<tr><th scope=\"row\">{name}</th>");
        for input in inputs {
            let text = input
                .conditions
                .as_ref()
                .map_or_else(|| "not recorded".to_string(), of);
            let _ = write!(out, "<td class=\"text\">{}</td>", e(&text));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody>\n</table>\n");
}

fn warnings(out: &mut String, c: &Comparison) {
    if c.disagreements.is_empty() && c.withheld.is_empty() && c.missing.is_empty() {
        return;
    }
    out.push_str("<h2>Missing, withheld, disagreeing</h2>\n");
    for d in &c.disagreements {
        let _ = writeln!(
            out,
            "<p class=\"warn\"><strong>DISAGREEMENT</strong>: {} on {}: {} is {} in input {} but {} in input {} (Sigma and Delta must not depend on the machine)</p>",
            e(&d.rsa),
            e(&d.scene),
            e(&d.key),
            g(d.values[0]),
            d.inputs[0] + 1,
            g(d.values[1]),
            d.inputs[1] + 1
        );
    }
    for w in &c.withheld {
        let _ = writeln!(
            out,
            "<p class=\"warn\">T_R − T_app ratios of <code>{}</code> to <code>{}</code> withheld: {}</p>",
            e(&w.series),
            e(&c.baseline),
            e(&w.differing.join("; "))
        );
    }
    if !c.missing.is_empty() {
        out.push_str("<p class=\"warn\">missing (in no input): ");
        let list: Vec<String> = c
            .missing
            .iter()
            .map(|(scene, series)| format!("<code>{}</code> on {}", e(series), e(scene)))
            .collect();
        out.push_str(&list.join("; "));
        out.push_str("</p>\n");
    }
}

fn figures(out: &mut String, c: &Comparison) -> Result<()> {
    out.push_str("<h2>Charts</h2>\n<div class=\"charts\">\n");
    for chart in charts::charts(c)? {
        let m = MEASURES
            .iter()
            .find(|m| m.key == chart.key)
            .expect("a chart is of a measure");
        let _ = write!(
            out,
            "<figure id=\"chart-{}\">\n{}<figcaption>{} ({}) per scene{}{}",
            e(m.key),
            chart.svg,
            e(m.name),
            e(m.unit),
            if chart.log {
                ", on a log scale: the values span more than a decade"
            } else {
                ""
            },
            if chart.key == "theta_rsa" {
                "; whiskers: the 90 % interval"
            } else {
                ""
            },
        );
        if !chart.not_drawn.is_empty() {
            let _ = write!(out, ". No bar: {}", e(&chart.not_drawn.join("; ")));
        }
        out.push_str(".</figcaption>\n</figure>\n");
    }
    out.push_str("</div>\n");
    Ok(())
}

fn statistics(out: &mut String, c: &Comparison) {
    let _ = writeln!(
        out,
        "<h2>Over the {} scenes</h2>\n<p>{}.</p>",
        c.scenes.len(),
        e(&method())
    );
    let _ = writeln!(
        out,
        "<h3>Geometric mean of the ratios to <code>{}</code>, and its 90 % interval</h3>",
        e(&c.baseline)
    );
    let mut head = vec!["measure".to_string()];
    head.extend(c.statistics.iter().map(|(s, _)| e(s).into_owned()));
    let rows: Vec<Vec<String>> = MEASURES
        .iter()
        .enumerate()
        .map(|(mi, m)| {
            let mut r = vec![e(m.name).into_owned()];
            r.extend(c.statistics.iter().map(|(_, st)| {
                let st = &st[mi].ratio;
                format!(
                    "{}<br><span class=\"ratio\">{}</span>",
                    g(st.geomean),
                    interval(st.interval)
                )
            }));
            r
        })
        .collect();
    table(out, &head, &rows);
    out.push_str("<h3>Per RSA and measure</h3>\n");
    let head: Vec<String> = [
        "RSA",
        "measure",
        "n",
        "min",
        "max",
        "average",
        "variance",
        "geo. mean ratio",
        "90 % interval",
    ]
    .map(String::from)
    .to_vec();
    let mut rows = Vec::new();
    for (series, stats) in &c.statistics {
        for (m, st) in MEASURES.iter().zip(stats) {
            let v = &st.values;
            rows.push(vec![
                e(series).into_owned(),
                e(m.name).into_owned(),
                v.n.to_string(),
                g(v.min),
                g(v.max),
                g(v.mean),
                g(v.variance),
                g(st.ratio.geomean),
                interval(st.ratio.interval),
            ]);
        }
    }
    table(out, &head, &rows);
}

fn per_scene(out: &mut String, c: &Comparison) {
    out.push_str("<h2>Per scene</h2>\n");
    for (scene, rows) in &c.per_scene {
        let _ = writeln!(
            out,
            "<h3>{} <span class=\"ratio\">(each value, and its ratio to <code>{}</code>)</span></h3>",
            e(scene),
            e(&c.baseline)
        );
        let mut head = vec!["measure".to_string(), "unit".to_string()];
        head.extend(rows.iter().map(|r| e(&r.series).into_owned()));
        let mut body: Vec<Vec<String>> = MEASURES
            .iter()
            .enumerate()
            .map(|(mi, m)| {
                let mut v = vec![e(m.name).into_owned(), e(m.unit).into_owned()];
                v.extend(rows.iter().map(|r| {
                    if r.missing {
                        return "missing".to_string();
                    }
                    let cell = &r.measures[mi];
                    format!(
                        "{}<br><span class=\"ratio\">({})</span>",
                        g(cell.value),
                        g(cell.ratio)
                    )
                }));
                v
            })
            .collect();
        let mut ci = vec!["Θ_IT + Θ_TS 90 %".to_string(), "× T_RSA_MIN".to_string()];
        ci.extend(rows.iter().map(|r| {
            if r.missing {
                "missing".to_string()
            } else {
                interval(r.theta_rsa_ci)
            }
        }));
        body.push(ci);
        let mut sig = vec!["vs baseline".to_string(), String::new()];
        sig.extend(rows.iter().map(|r| {
            r.significance
                .map_or_else(|| g(None), |x| x.word().to_string())
        }));
        body.push(sig);
        table(out, &head, &body);
    }
}

/// Every RSA measured in two inputs, against itself.
fn self_comparisons(out: &mut String, c: &Comparison) {
    if c.self_comparisons.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "<h2>The same RSA in two inputs</h2>\n<p>A regression check: {}.</p>",
        e(crate::compare::format::SIGNIFICANCE)
    );
    let (head, body) = crate::compare::format::self_comparison_cells(c);
    let body: Vec<Vec<String>> = body
        .iter()
        .map(|row| row.iter().map(|x| e(x).into_owned()).collect())
        .collect();
    table(out, &head, &body);
}

/// The comparison as one HTML page.
pub fn html(inputs: &[Input], c: &Comparison) -> Result<String> {
    let mut s = String::new();
    let title = format!("Ray shooting algorithms compared, baseline {}", c.baseline);
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        e(&title),
        e(&title)
    );
    let names: Vec<String> = c.series.iter().map(|x| e(&x.label).into_owned()).collect();
    let _ = writeln!(
        s,
        "<p>Section 7 of Havran and Purgathofer's comparison methodology: {} RSAs ({}) on {} scenes, each measure and its ratio to <code>{}</code>; “{}” is unknown. The test conditions of each input close the page.</p>",
        c.series.len(),
        names.join(", "),
        c.scenes.len(),
        e(&c.baseline),
        g(None)
    );
    warnings(&mut s, c);
    figures(&mut s, c)?;
    statistics(&mut s, c);
    per_scene(&mut s, c);
    self_comparisons(&mut s, c);
    conditions(&mut s, inputs);
    s.push_str("</body>\n</html>\n");
    Ok(s)
}
