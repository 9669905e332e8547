//! The formats of `rayshoot table`: the paper's Table 1 one table per
//! RSA, with its costs and checks, the paper's own values and the
//! hardware-independent comparison beside it, in Markdown; the rows as
//! CSV, as LaTeX `tabular`s and as the saved JSON that `rayshoot compare`
//! reads. Their columns of parameters are [`PARAMS`], in its order.

use std::fmt::Write as _;

use crate::error::{Error, Result, Status};
use crate::report::conditions::{Conditions, SCHEMA_VERSION};
use crate::report::digits::seconds;
use crate::report::estimator::Eq10;
use crate::report::paper::{paper_row, PaperRow};
use crate::report::row::{ReplayCost, Row};
use crate::report::schema::{Cell, Field, Group, Kind, PARAMS, PARAM_KEYS};
use crate::report::{Params, Partial, Range};

/// What every table shows for a value the RSA does not know (or that could
/// not be solved), so that no reader takes it for a measured 0.
pub const UNKNOWN: &str = "—";

/// The unknown counts of `partial` as one line of text.
pub fn partial_text(partial: &[Partial]) -> String {
    partial
        .iter()
        .map(|p| format!("{} unknown ({})", p.keys.join(", "), p.why))
        .collect::<Vec<_>>()
        .join("; ")
}

fn f2(x: f64) -> String {
    if x.is_nan() {
        UNKNOWN.into()
    } else {
        format!("{x:.2}")
    }
}

fn f3(x: f64) -> String {
    if x.is_nan() {
        UNKNOWN.into()
    } else {
        format!("{x:.3}")
    }
}

fn ns(x: f64) -> String {
    if x.is_nan() {
        UNKNOWN.into()
    } else {
        format!("{:.1}", x * 1e9)
    }
}

fn pct(x: f64) -> String {
    if x.is_nan() {
        UNKNOWN.into()
    } else {
        format!("{:.1} %", x * 100.0)
    }
}

fn range2(r: Range) -> String {
    format!("{}–{}", f2(r.0), f2(r.1))
}

/// The accels of `rows`, in order of first appearance.
pub fn accels_of(rows: &[Row]) -> Vec<String> {
    let mut v: Vec<String> = Vec::new();
    for r in rows {
        if !v.contains(&r.accel) {
            v.push(r.accel.clone());
        }
    }
    v
}

/// The column heads of Table 1: the scene, then the symbols of the
/// parameters.
fn head() -> Vec<&'static str> {
    std::iter::once("Scene")
        .chain(PARAMS.iter().map(|f| f.symbol))
        .collect()
}

/// The parameters as text, in the order of [`PARAMS`]: the counts as
/// integers ("—" when unknown), each of the others by `real` given its
/// field.
fn param_cells(p: &Params, real: impl Fn(&Field, f64) -> String) -> Vec<String> {
    p.values()
        .iter()
        .zip(&PARAMS)
        .map(|(v, f)| match *v {
            Cell::Count(c) => c.map_or(UNKNOWN.to_string(), |c| c.to_string()),
            Cell::Real(x) => real(f, x),
        })
        .collect()
}

fn cells(r: &Row) -> Vec<String> {
    // Our times to the millisecond; the paper gives them to 10 ms.
    let mut v = vec![r.scene.clone()];
    v.extend(param_cells(&r.params, |f, x| {
        if f.kind == Kind::Time {
            f3(x)
        } else {
            f2(x)
        }
    }));
    v
}

fn paper_cells(p: &PaperRow) -> Vec<String> {
    let mut v = vec![p.scene.to_string()];
    v.extend(param_cells(&p.params, |_, x| f2(x)));
    v
}

fn md_table(out: &mut String, head: &[&str], body: &[Vec<String>]) {
    let _ = writeln!(out, "| {} |", head.join(" | "));
    let _ = writeln!(
        out,
        "|{}",
        head.iter()
            .enumerate()
            .map(|(i, _)| if i == 0 { "---|" } else { "---:|" })
            .collect::<String>()
    );
    for row in body {
        let _ = writeln!(out, "| {} |", row.join(" | "));
    }
}

/// The tables as Markdown: per accel its Table 1 and its costs and checks;
/// then the paper's Table 1 and the comparison of `Theta_IT + Theta_TS`.
pub fn markdown(rows: &[Row], cfg_line: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{cfg_line}\n");
    for accel in accels_of(rows) {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.accel == accel).collect();
        let _ = writeln!(
            s,
            "### Table 1 for `{accel}` (T_B, T_R in seconds; `{}`)\n",
            mine[0].rsa
        );
        md_table(
            &mut s,
            &head(),
            &mine.iter().map(|r| cells(r)).collect::<Vec<_>>(),
        );
        let eq10 = match mine[0].profile.config.eq10 {
            Eq10::Corrected => {
                "T_app (eq. 10) is eq. 10 less the ideal RSA's machinery, the one Θ_A and \
                 Θ_IT+Θ_TS use; plain: eq. 10 as the paper writes it, the machinery counted as \
                 the application's"
            }
            Eq10::Plain => "T_app (eq. 10) is the plain eq. 10, the one Θ_A and Θ_IT+Θ_TS use",
        };
        let _ = writeln!(
            s,
            "\nCosts and checks for `{accel}` (costs in ns; spreads are min–max over rounds, \
             holding the headline; the 90 % interval of Θ_IT+Θ_TS is where a rerun's falls: the \
             bootstrap's over whole rounds, widened by √2; {eq10}; T_app (clock) is T_R − t_inside; machinery: the replay runs' time \
             in the library per query less r_SI·C_succ)\n"
        );
        let head = [
            "Scene",
            "T_RSA_MIN",
            "T_app (eq. 10)",
            "T_app (plain eq. 10)",
            "T_app (clock)",
            "clock/eq.10",
            "C_succ",
            "C_fail",
            "C_TS",
            "predict_error",
            "(T_R, T_R_MIN)",
            "Θ_IT+Θ_TS",
            "90 % interval",
            "spread",
            "Θ_IT+Θ_TS (plain eq. 10)",
            "machinery ns/q",
        ];
        let body: Vec<Vec<String>> = mine
            .iter()
            .map(|r| {
                vec![
                    r.scene.clone(),
                    seconds(r.t_rsa_min, r.t_rsa_min_spread),
                    seconds(r.t_app, r.t_app_spread),
                    seconds(r.t_app_raw, r.t_app_spread),
                    seconds(r.t_app_inside, r.t_app_inside_spread),
                    f3(r.t_app_inside / r.t_app),
                    ns(r.c_succ),
                    ns(r.c_fail),
                    ns(r.c_ts),
                    pct(r.predict_error),
                    format!(
                        "{}, {}",
                        pct(r.predict_error_t_r),
                        pct(r.predict_error_t_rmin)
                    ),
                    f2(r.theta_rsa()),
                    range2(r.theta_rsa_ci),
                    range2(r.theta_rsa_spread),
                    f2(r.theta_rsa_plain),
                    ns(r.replay_cost_per_query),
                ]
            })
            .collect();
        md_table(&mut s, &head, &body);
        if !mine[0].partial.is_empty() {
            let _ = writeln!(
                s,
                "\nPartial counts for `{accel}`: {}.",
                partial_text(&mine[0].partial)
            );
        }
        let warned: Vec<&&Row> = mine.iter().filter(|r| !r.warnings.is_empty()).collect();
        for r in warned {
            for w in &r.warnings {
                let _ = writeln!(s, "\n- warning, {}: {w}", r.scene);
            }
        }
        s.push('\n');
    }
    let scenes: Vec<&str> = {
        let mut v: Vec<&str> = Vec::new();
        for r in rows {
            if !v.contains(&r.scene.as_str()) {
                v.push(&r.scene);
            }
        }
        v
    };
    let papers: Vec<&PaperRow> = scenes.iter().filter_map(|s| paper_row(s)).collect();
    if !papers.is_empty() {
        let _ = writeln!(
            s,
            "### The paper's Table 1 (Havran & Purgathofer 2000: a kd-tree, Pentium II 466 MHz)\n"
        );
        md_table(
            &mut s,
            &head(),
            &papers.iter().map(|p| paper_cells(p)).collect::<Vec<_>>(),
        );
        let _ = writeln!(
            s,
            "\n### Θ_IT + Θ_TS: how many times slower than the ideal RSA, ours over the paper's\n"
        );
        let accels = accels_of(rows);
        let mut head: Vec<String> = vec!["Scene".into(), "paper".into()];
        for a in &accels {
            let short = rows
                .iter()
                .find(|r| &r.accel == a)
                .map(|r| r.accel_name().to_string())
                .unwrap_or_default();
            head.push(short.clone());
            head.push(format!("{short} / paper"));
        }
        let head_ref: Vec<&str> = head.iter().map(|s| s.as_str()).collect();
        let body: Vec<Vec<String>> = papers
            .iter()
            .map(|p| {
                let paper = p.params.theta_it + p.params.theta_ts;
                let mut row = vec![p.scene.to_string(), f2(paper)];
                for a in &accels {
                    match rows.iter().find(|r| &r.accel == a && r.scene == p.scene) {
                        Some(r) => {
                            row.push(f2(r.theta_rsa()));
                            row.push(f3(r.theta_rsa() / paper));
                        }
                        None => {
                            row.push("".into());
                            row.push("".into());
                        }
                    }
                }
                row
            })
            .collect();
        md_table(&mut s, &head_ref, &body);
    }
    let costs: Vec<&Row> = {
        let mut seen = Vec::new();
        let mut v = Vec::new();
        for r in rows {
            if r.replay.is_some() && !seen.contains(&r.scene) {
                seen.push(r.scene.clone());
                v.push(r);
            }
        }
        v
    };
    if !costs.is_empty() {
        let _ = writeln!(
            s,
            "\n### The replay machinery, measured directly (ns per query: the ideal RSA over the procedure's queries in a loop, less the bare tests of the recorded objects; the clock's reads are the replay with the clock on less the replay with it off, each loop the fastest of {} taken in turn; the calibrated delta is what `t_inside` leaves out of each call)\n",
            ReplayCost::PASSES
        );
        let head = [
            "Scene",
            "queries",
            "bare tests",
            "replay",
            "machinery",
            "of which clock reads",
            "beyond the clock",
            "clock's calibrated delta",
            "keyed replay",
            "keyed extra",
        ];
        let body: Vec<Vec<String>> = costs
            .iter()
            .map(|r| {
                let c = r.replay.unwrap();
                vec![
                    r.scene.clone(),
                    c.queries.to_string(),
                    format!("{:.1}", c.bare_ns),
                    format!("{:.1}", c.replay_ns),
                    format!("{:.1}", c.machinery_ns()),
                    format!("{:.1}", c.clock_reads_ns()),
                    format!("{:.1}", c.unclocked_machinery_ns()),
                    format!("{:.1}", c.clock_ns),
                    format!("{:.1}", c.keyed_ns),
                    format!("{:.1}", c.keyed_extra_ns()),
                ]
            })
            .collect();
        md_table(&mut s, &head, &body);
    }
    s
}

/// The rows as CSV (the JSON keys, spreads as lo and hi columns).
#[cfg(feature = "cli")]
pub fn csv(rows: &[Row]) -> Result<String> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    let head = ["scene", "accel"].into_iter().chain(PARAM_KEYS).chain([
        "t_rsa_min",
        "t_app",
        "t_app_raw",
        "t_machinery",
        "t_app_inside",
        "c_succ",
        "c_fail",
        "c_ts",
        "predict_error",
        "predict_error_by_run",
        "theta_rsa_plain",
        "theta_rsa_lo",
        "theta_rsa_hi",
        "theta_rsa_ci_lo",
        "theta_rsa_ci_hi",
        "t_r_lo",
        "t_r_hi",
        "replay_cost_per_query",
        "unknown",
    ]);
    let bad = |e: ::csv::Error| Error::new(Status::ErrIo, format!("CSV: {e}"));
    w.write_record(head).map_err(bad)?;
    for r in rows {
        let num = |x: f64| {
            if x.is_nan() {
                UNKNOWN.to_string()
            } else {
                format!("{x}")
            }
        };
        let mut rec = vec![r.scene.clone(), r.accel.clone()];
        rec.extend(param_cells(&r.params, |_, x| num(x)));
        rec.extend([
            num(r.t_rsa_min),
            num(r.t_app),
            num(r.t_app_raw),
            num(r.t_machinery),
            num(r.t_app_inside),
            num(r.c_succ),
            num(r.c_fail),
            num(r.c_ts),
            num(r.predict_error),
            num(r.predict_error_by_run),
            num(r.theta_rsa_plain),
            num(r.theta_rsa_spread.0),
            num(r.theta_rsa_spread.1),
            num(r.theta_rsa_ci.0),
            num(r.theta_rsa_ci.1),
            num(r.t_r_spread.0),
            num(r.t_r_spread.1),
            num(r.replay_cost_per_query),
            r.partial
                .iter()
                .flat_map(|p| p.keys.iter().cloned())
                .collect::<Vec<_>>()
                .join(" "),
        ]);
        w.write_record(rec).map_err(bad)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::new(Status::ErrIo, format!("CSV: {e}")))?;
    Ok(String::from_utf8(bytes).expect("CSV of UTF-8 fields"))
}

/// The tables as LaTeX `tabular`s, one per accel, in the paper's layout.
pub fn latex(rows: &[Row]) -> String {
    let mut s = String::new();
    for accel in accels_of(rows) {
        let _ = writeln!(s, "% {accel}");
        if let Some(r) = rows
            .iter()
            .find(|r| r.accel == accel && !r.partial.is_empty())
        {
            let _ = writeln!(s, "% partial counts: {}", partial_text(&r.partial));
        }
        s.push_str(&latex_head());
        for r in rows.iter().filter(|r| r.accel == accel) {
            let _ = writeln!(s, "{} \\\\", cells(r).join(" & "));
        }
        let _ = writeln!(s, "\\end{{tabular}}\n");
    }
    s
}

/// The saved output: the schema's version, the test conditions and the
/// rows, which `rayshoot compare` reads.
pub fn json(rows: &[Row], conditions: &Conditions) -> String {
    let doc = serde_json::json!({
        "schema_version": SCHEMA_VERSION,
        "conditions": conditions,
        "rows": rows,
    });
    serde_json::to_string_pretty(&doc).expect("rows serialise")
}

/// The head of a LaTeX Table 1: the `tabular` line, the groups of the
/// paper (Sigma with N_OBJ, Delta, Theta with T_B and T_R) over their
/// columns, and the columns' symbols.
fn latex_head() -> String {
    let span = |gs: &[Group]| PARAMS.iter().filter(|f| gs.contains(&f.group)).count();
    let groups = [
        ("\\Sigma", span(&[Group::Scene, Group::Sigma])),
        ("\\Delta", span(&[Group::Delta])),
        ("\\Theta", span(&[Group::Theta])),
    ];
    let cols: Vec<String> = groups.iter().map(|(_, n)| "r".repeat(*n)).collect();
    let over: Vec<String> = groups
        .iter()
        .enumerate()
        .map(|(i, (g, n))| {
            let bar = if i + 1 < groups.len() { "|" } else { "" };
            format!("\\multicolumn{{{n}}}{{c{bar}}}{{${g}$}}")
        })
        .collect();
    let symbols: Vec<String> = PARAMS.iter().map(|f| format!("${}$", f.latex)).collect();
    format!(
        "\\begin{{tabular}}{{l|{}}}\nScene & {} \\\\\n & {} \\\\ \\hline\n",
        cols.join("|"),
        over.join(" & "),
        symbols.join(" & ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heads_are_those_of_the_paper() {
        assert_eq!(
            head().join(" | "),
            "Scene | N_OBJ | N_G | N_E | N_EE | N_ER | r_ITM | N_TS | N_ETS | N_EETS | Θ_A | Θ_IT | Θ_TS | T_B | T_R"
        );
        let want = concat!(
            "\\begin{tabular}{l|rrrrr|rrrr|rrrrr}\n",
            "Scene & \\multicolumn{5}{c|}{$\\Sigma$} & \\multicolumn{4}{c|}{$\\Delta$} & \\multicolumn{5}{c}{$\\Theta$} \\\\\n",
            " & $N_{OBJ}$ & $N_G$ & $N_E$ & $N_{EE}$ & $N_{ER}$ & $r_{ITM}$ & $\\tilde N_{TS}$ & $\\tilde N_{ETS}$ & $\\tilde N_{EETS}$ & $\\Theta_A$ & $\\Theta_{IT}$ & $\\Theta_{TS}$ & $T_B$ & $T_R$ \\\\ \\hline\n",
        );
        assert_eq!(latex_head(), want);
    }

    #[test]
    fn a_paper_row_reads_as_the_paper_prints_it() {
        let p = paper_row("tetra6").unwrap();
        assert_eq!(
            paper_cells(p).join(" "),
            "tetra6 4096 2971 2972 1948 4096 10.47 14.83 2.79 2.31 29.00 6.37 22.30 0.31 1.73"
        );
    }
}
