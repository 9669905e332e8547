//! The SVG chart of the Theta split of `rayshoot table`: per scene one bar
//! per accel, Theta_A, Theta_IT and Theta_TS stacked.

use crate::error::{Error, Result, Status};

use super::row::Row;
use super::table::accels_of;

/// An SVG chart of the Theta split: per scene one bar per accel, Theta_A,
/// Theta_IT and Theta_TS stacked.
pub fn chart_svg(rows: &[Row]) -> Result<String> {
    use plotters::prelude::*;
    let accels = accels_of(rows);
    let mut scenes: Vec<String> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene) {
            scenes.push(r.scene.clone());
        }
    }
    let top = rows
        .iter()
        .map(|r| r.params.theta_a + r.params.theta_it + r.params.theta_ts)
        .filter(|x| x.is_finite())
        .fold(1.0f64, f64::max)
        * 1.1;
    let mut svg = String::new();
    let err = |e: String| Error::new(Status::ErrInternal, format!("the chart: {e}"));
    {
        let width = (120 + 90 * scenes.len() as u32).max(640);
        let root = SVGBackend::with_string(&mut svg, (width, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let names: Vec<String> = accels
            .iter()
            .map(|a| a.split([':', ';']).next().unwrap_or(a).to_string())
            .collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Θ split per scene ({})", names.join(", ")),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..scenes.len() as f64, 0f64..top)
            .map_err(|e| err(e.to_string()))?;
        let labels = scenes.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(scenes.len() * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - i as f64 - 0.5).abs() < 0.26 && i < labels.len() {
                    labels[i].clone()
                } else {
                    String::new()
                }
            })
            .y_desc("Θ (× T_RSA_MIN)")
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let colours = [
            RGBColor(180, 180, 180),
            RGBColor(220, 90, 60),
            RGBColor(60, 110, 200),
        ];
        let parts = ["Θ_A", "Θ_IT", "Θ_TS"];
        let nb = accels.len().max(1) as f64;
        let bar = 0.8 / nb;
        for (pi, part) in parts.iter().enumerate() {
            let mut rects = Vec::new();
            for (si, scene) in scenes.iter().enumerate() {
                for (ai, accel) in accels.iter().enumerate() {
                    let Some(r) = rows.iter().find(|r| &r.scene == scene && &r.accel == accel)
                    else {
                        continue;
                    };
                    let v = [r.params.theta_a, r.params.theta_it, r.params.theta_ts].map(|x| {
                        if x.is_finite() {
                            x.max(0.0)
                        } else {
                            0.0
                        }
                    });
                    let lo: f64 = v[..pi].iter().sum();
                    let x0 = si as f64 + 0.1 + ai as f64 * bar;
                    rects.push(Rectangle::new(
                        [(x0, lo), (x0 + bar * 0.92, lo + v[pi])],
                        colours[pi].filled(),
                    ));
                }
            }
            let c = colours[pi];
            chart
                .draw_series(rects)
                .map_err(|e| err(e.to_string()))?
                .label(*part)
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], c.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        if accels.len() > 1 {
            root.draw(&Text::new(
                format!("bars left to right: {}", names.join(", ")),
                (60, 462),
                ("sans-serif", 13),
            ))
            .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(svg)
}
