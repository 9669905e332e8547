//! SVG charts of a comparison, one per measure of section 7: the scenes
//! side by side, in each the RSAs' bars, so that a reader sees at a glance
//! which RSA wins where and by how much. The value axis turns logarithmic
//! where a measure's values span more than a decade (and says so), since
//! a linear axis would flatten the small ones to nothing; Θ_IT + Θ_TS
//! carries its 90 % interval as a whisker.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::compare::measures::Comparison;
use crate::compare::MEASURES;
use crate::error::{Error, Result, Status};

/// The chart of one measure.
#[derive(Debug, Clone)]
pub struct Chart {
    /// The measure's key in [`MEASURES`].
    pub key: &'static str,
    pub svg: String,
    /// Whether the value axis is logarithmic.
    pub log: bool,
    /// The bars the chart lacks, as `series on scene: why`.
    pub not_drawn: Vec<String>,
}

/// Okabe and Ito's colours: told apart with the common colour
/// blindnesses, and on paper.
pub const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

/// The colour of the `i`-th series (they repeat past eight).
pub fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

/// The spread of values past which the value axis is logarithmic.
pub const DECADE: f64 = 10.0;

const WIDTH: u32 = 640;
const HEIGHT: u32 = 420;
/// The column on the right that holds the legend.
const LEGEND: u32 = 130;

/// One bar: where it stands, its value, and its interval.
struct Bar {
    scene: usize,
    series: usize,
    value: f64,
    whisker: Option<[f64; 2]>,
}

/// The values and interval ends of `bars`: what the value axis must hold.
fn ends(bars: &[Bar]) -> impl Iterator<Item = f64> + '_ {
    bars.iter()
        .flat_map(|b| std::iter::once(b.value).chain(b.whisker.into_iter().flatten()))
        .filter(|x| x.is_finite())
}

/// An axis tick with three significant digits, in powers of ten far from
/// one.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.0e}");
    }
    let decimals = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Every measure's chart, leaving out those that no RSA knows on any
/// scene.
pub fn charts(c: &Comparison) -> Result<Vec<Chart>> {
    (0..MEASURES.len())
        .filter_map(|mi| chart(c, mi).transpose())
        .collect()
}

/// The chart of the measure `MEASURES[mi]`, or `None` where no RSA knows
/// it on any scene.
pub fn chart(c: &Comparison, mi: usize) -> Result<Option<Chart>> {
    let m = &MEASURES[mi];
    let mut bars = Vec::new();
    let mut not_drawn = Vec::new();
    for (si, (scene, rows)) in c.per_scene.iter().enumerate() {
        for (ri, r) in rows.iter().enumerate() {
            match r.measures[mi].value {
                _ if r.missing => not_drawn.push(format!("{} on {scene}: missing", r.series)),
                None => not_drawn.push(format!("{} on {scene}: unknown", r.series)),
                Some(value) => bars.push(Bar {
                    scene: si,
                    series: ri,
                    value,
                    whisker: r.theta_rsa_ci.filter(|_| m.key == "theta_rsa"),
                }),
            }
        }
    }
    if bars.is_empty() {
        return Ok(None);
    }
    let hi = ends(&bars).fold(f64::NEG_INFINITY, f64::max);
    let lo_pos = ends(&bars)
        .filter(|x| *x > 0.0)
        .fold(f64::INFINITY, f64::min);
    let log = hi / lo_pos > DECADE;
    if log {
        bars.retain(|b| {
            let drawn = b.value > 0.0;
            if !drawn {
                let (scene, rows) = &c.per_scene[b.scene];
                not_drawn.push(format!(
                    "{} on {scene}: {} is not on a log scale",
                    rows[b.series].series,
                    tick(b.value)
                ));
            }
            drawn
        });
    }
    let names: Vec<String> = c.series.iter().map(|s| s.label.clone()).collect();
    let scale = if log { ", log scale" } else { "" };
    let plot = Plot {
        title: m.name,
        y_desc: format!("{} ({}){scale}", m.name, m.unit),
        scenes: &c.scenes,
        names: &names,
        bars: &bars,
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        let drawn = if log {
            let lo = 10f64.powf(lo_pos.log10().floor());
            let top = 10f64.powf(hi.log10().ceil());
            plot.draw(&root, (lo..top).log_scale(), lo)
        } else {
            let lo = ends(&bars).fold(0.0, f64::min);
            let top = if hi > 0.0 { hi * 1.08 } else { 1.0 };
            plot.draw(&root, lo..top, 0.0)
        };
        drawn
            .map_err(|e| Error::new(Status::ErrInternal, format!("the chart of {}: {e}", m.key)))?;
    }
    Ok(Some(Chart {
        key: m.key,
        svg,
        log,
        not_drawn,
    }))
}

/// What one chart shows.
struct Plot<'a> {
    title: &'a str,
    y_desc: String,
    scenes: &'a [String],
    names: &'a [String],
    bars: &'a [Bar],
}

impl Plot<'_> {
    /// Draws on `root` with the value axis `y`, the bars rising from
    /// `base`.
    fn draw<Y>(
        &self,
        root: &DrawingArea<SVGBackend<'_>, Shift>,
        y: Y,
        base: f64,
    ) -> std::result::Result<(), String>
    where
        Y: AsRangedCoord<Value = f64>,
        Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let s = |e: &dyn std::fmt::Display| e.to_string();
        root.fill(&WHITE).map_err(|e| s(&e))?;
        let (area, side) = root.split_horizontally(WIDTH - LEGEND);
        let n = self.scenes.len();
        let mut chart = ChartBuilder::on(&area)
            .caption(self.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0f64..n as f64, y)
            .map_err(|e| s(&e))?;
        // The scenes are categories: their names under their groups, not
        // numbered ticks.
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(0)
            .y_label_formatter(&|v| tick(*v))
            .x_desc("scene")
            .y_desc(self.y_desc.as_str())
            .axis_desc_style(("sans-serif", 12))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| s(&e))?;
        let bottom = chart.plotting_area().get_pixel_range().1.end;
        let below =
            TextStyle::from(("sans-serif", 12).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        for (i, scene) in self.scenes.iter().enumerate() {
            let (x, _) = chart.backend_coord(&(i as f64 + 0.5, base));
            root.draw(&Text::new(scene.as_str(), (x, bottom + 6), below.clone()))
                .map_err(|e| s(&e))?;
        }
        let width = 0.8 / self.names.len().max(1) as f64;
        let left = |b: &Bar| b.scene as f64 + 0.1 + b.series as f64 * width;
        chart
            .draw_series(self.bars.iter().map(|b| {
                let x = left(b);
                Rectangle::new(
                    [(x, base), (x + width * 0.9, b.value)],
                    colour(b.series).filled(),
                )
            }))
            .map_err(|e| s(&e))?;
        chart
            .draw_series(self.bars.iter().filter_map(|b| {
                let [lo, hi] = b.whisker?;
                let x = left(b) + width * 0.45;
                Some(ErrorBar::new_vertical(
                    x,
                    lo.max(base),
                    b.value,
                    hi,
                    BLACK.stroke_width(1),
                    8,
                ))
            }))
            .map_err(|e| s(&e))?;
        for (i, name) in self.names.iter().enumerate() {
            let y = 44 + 22 * i as i32;
            side.draw(&Rectangle::new(
                [(6, y - 7), (20, y + 7)],
                colour(i).filled(),
            ))
            .map_err(|e| s(&e))?;
            side.draw(&Text::new(name.as_str(), (26, y - 7), ("sans-serif", 13)))
                .map_err(|e| s(&e))?;
        }
        if self.bars.iter().any(|b| b.whisker.is_some()) {
            let y = 44 + 22 * self.names.len() as i32;
            side.draw(&Text::new("whisker: 90 %", (6, y - 7), ("sans-serif", 12)))
                .map_err(|e| s(&e))?;
            side.draw(&Text::new("interval", (6, y + 8), ("sans-serif", 12)))
                .map_err(|e| s(&e))?;
        }
        root.present().map_err(|e| s(&e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::load::{Entry, Input, KEYS};

    /// An entry whose every parameter is `x`, but N_G = `n_g`.
    fn entry(scene: &str, rsa: &str, x: f64, n_g: f64) -> Entry {
        let mut values = [Some(x); 14];
        values[KEYS.iter().position(|k| *k == "n_g").unwrap()] = Some(n_g);
        Entry {
            scene: scene.into(),
            rsa: rsa.into(),
            rsa_full: rsa.into(),
            values,
            t_app: Some(0.0),
            theta_rsa_ci: Some([1.5 * x, 2.5 * x]),
        }
    }

    fn comparison() -> Comparison {
        let input = Input {
            path: "x.json".into(),
            conditions: None,
            entries: vec![
                entry("s1", "a", 1.0, 0.0),
                entry("s1", "b", 2.0, 1.0),
                entry("s2", "a", 1.0, 1.0),
                entry("s2", "b", 300.0, 5.0),
                entry("s3", "a", 1.0, 1.0),
            ],
        };
        crate::compare::compare(&[input], Some("a")).unwrap()
    }

    fn of<'a>(charts: &'a [Chart], key: &str) -> &'a Chart {
        charts.iter().find(|c| c.key == key).unwrap()
    }

    #[test]
    fn a_bar_per_known_value_a_log_axis_past_a_decade_and_whiskers() {
        let charts = charts(&comparison()).unwrap();
        assert_eq!(charts.len(), MEASURES.len());
        let rects = |c: &Chart| c.svg.matches("<rect").count();
        // N_G / N_E: 0, 0.5, 1, 1/60, 1, missing: a log axis without the 0.
        let h = of(&charts, "hierarchy");
        assert!(h.log && h.svg.contains("log scale"), "{}", h.svg);
        assert_eq!(
            h.not_drawn,
            ["b on s3: missing", "a on s1: 0 is not on a log scale"]
        );
        // N_TS: 1, 2, 1, 300, 1; Θ_IT + Θ_TS: twice that, with whiskers
        // to 5 x 300, so both span more than a decade.
        let (n_ts, theta) = (of(&charts, "n_ts"), of(&charts, "theta_rsa"));
        assert!(n_ts.log && theta.log);
        // The background, the bars and the legend's swatches.
        assert_eq!(rects(n_ts), 1 + 5 + 2);
        assert!(!n_ts.svg.contains("whisker") && theta.svg.contains("whisker"));
        assert_eq!(
            rects(&charts[0]) - rects(h),
            1,
            "N_G + N_E draws the bar that N_G / N_E cannot"
        );
        for c in &charts {
            assert!(c
                .svg
                .contains(MEASURES.iter().find(|m| m.key == c.key).unwrap().unit));
        }
    }

    #[test]
    fn values_within_a_decade_keep_a_linear_axis() {
        // Θ_IT of s1 and s3 alone: 1 and 2.
        let mut c = comparison();
        c.per_scene.remove(1);
        c.scenes.remove(1);
        let n_ts = of(&charts(&c).unwrap(), "n_ts").clone();
        assert!(!n_ts.log && !n_ts.svg.contains("log scale"));
    }

    #[test]
    fn ticks_keep_three_digits_and_go_to_powers_far_from_one() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(1.0), "1");
        assert_eq!(tick(12.345), "12.3");
        assert_eq!(tick(0.0125), "0.0125");
        assert_eq!(tick(2500.0), "2500");
        assert_eq!(tick(1e6), "1e6");
        assert_eq!(tick(2e-5), "2e-5");
    }
}
