//! SVG plots of run results (plotters, rendered to a string): probe displacement histories for
//! static and dynamic runs, the frequency spectrum for modal runs. The caller writes the file.

use plotters::prelude::*;

use crate::aero::simulate::SectionHistory;
use crate::run::RunOutput;

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// An SVG picture of the run: displacement components of every probe against the load factor or
/// time, or the natural frequencies against mode number.
pub fn render(output: &RunOutput) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let title = if output.title.is_empty() {
            output.analysis.clone()
        } else {
            output.title.clone()
        };
        if let Some(modes) = &output.modes {
            let f = &modes.frequencies_hz;
            let (lo, hi) = bounds(f.iter().copied().chain([0.0]));
            let mut chart = ChartBuilder::on(&root)
                .caption(&title, ("sans-serif", 20))
                .margin(16)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.5f64..(f.len() as f64 + 0.5), lo..hi)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc("mode")
                .y_desc("frequency (Hz)")
                .draw()
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(f.iter().enumerate().map(|(i, &v)| {
                    PathElement::new(
                        vec![((i + 1) as f64, 0.0), ((i + 1) as f64, v)],
                        COLOURS[0].stroke_width(3),
                    )
                }))
                .map_err(|e| e.to_string())?;
            chart
                .draw_series(
                    f.iter()
                        .enumerate()
                        .map(|(i, &v)| Circle::new(((i + 1) as f64, v), 4, COLOURS[0].filled())),
                )
                .map_err(|e| e.to_string())?;
        } else {
            let steps = &output.steps;
            let (x0, x1) = bounds(steps.iter().copied().chain([0.0]));
            let all = output
                .probes
                .values()
                .flat_map(|p| p.displacement.iter().flat_map(|d| d.iter().copied()));
            let (y0, y1) = bounds(all.chain([0.0]));
            let x_desc = if output.analysis == "static" {
                "load factor"
            } else {
                "time"
            };
            let mut chart = ChartBuilder::on(&root)
                .caption(&title, ("sans-serif", 20))
                .margin(16)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc("probe displacement")
                .draw()
                .map_err(|e| e.to_string())?;
            let mut colour = 0;
            for (name, probe) in &output.probes {
                for (axis, label) in ["x", "y", "z"].iter().enumerate() {
                    let series: Vec<(f64, f64)> = steps
                        .iter()
                        .copied()
                        .zip(probe.displacement.iter().map(|d| d[axis]))
                        .collect();
                    if series.iter().all(|(_, v)| v.abs() < 1e-12 * (y1 - y0)) {
                        continue;
                    }
                    let c = COLOURS[colour % COLOURS.len()];
                    colour += 1;
                    chart
                        .draw_series(LineSeries::new(series, c.stroke_width(2)))
                        .map_err(|e| e.to_string())?
                        .label(format!("{name} u{label}"))
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                        });
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// An SVG picture of a section run: lift and moment per unit span against time.
pub fn render_section(title: &str, h: &SectionHistory) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1) = bounds(h.t.iter().copied());
        let (y0, y1) = bounds(h.lift.iter().chain(&h.moment).copied().chain([0.0]));
        let mut chart = ChartBuilder::on(&root)
            .caption(
                if title.is_empty() { "section" } else { title },
                ("sans-serif", 20),
            )
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("time")
            .y_desc("per unit span")
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (name, series)) in [("lift", &h.lift), ("moment about pivot", &h.moment)]
            .into_iter()
            .enumerate()
        {
            let c = COLOURS[i];
            chart
                .draw_series(LineSeries::new(
                    h.t.iter().copied().zip(series.iter().copied()),
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
