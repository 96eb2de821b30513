//! SVG plots (plotters, rendered to a string): probe displacement histories for static and
//! dynamic runs, the frequency spectrum for modal runs, section load histories, and general
//! line-and-marker charts (the vehicle validation figures). The caller writes the file.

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
            let x_desc = if output.analysis == "static" {
                "load factor"
            } else {
                "time"
            };
            let mut series = Vec::new();
            for (name, probe) in &output.probes {
                for (axis, label) in ["x", "y", "z"].iter().enumerate() {
                    let points: Vec<(f64, f64)> = output
                        .steps
                        .iter()
                        .copied()
                        .zip(probe.displacement.iter().map(|d| d[axis]))
                        .collect();
                    series.push((format!("{name} u{label}"), points));
                }
            }
            // Components that stay at zero would only clutter the legend.
            let (y0, y1) = bounds(
                series
                    .iter()
                    .flat_map(|(_, p)| p.iter().map(|q| q.1))
                    .chain([0.0]),
            );
            series.retain(|(_, p)| p.iter().any(|(_, v)| v.abs() >= 1e-12 * (y1 - y0)));
            lines(&root, &title, x_desc, "probe displacement", &series, &[])?;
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
        let pair = |y: &[f64]| {
            h.t.iter()
                .copied()
                .zip(y.iter().copied())
                .collect::<Vec<_>>()
        };
        let series = [
            ("lift".to_string(), pair(&h.lift)),
            ("moment about pivot".to_string(), pair(&h.moment)),
        ];
        lines(
            &root,
            if title.is_empty() { "section" } else { title },
            "time",
            "per unit span",
            &series,
            &[],
        )?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Named (x, y) series as lines and marker series as dots, with a legend, axes fitted to the data
/// (and to y = 0).
fn lines(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
    markers: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let all = || series.iter().chain(markers).flat_map(|(_, p)| p.iter());
    let (x0, x1) = bounds(all().map(|q| q.0));
    let (y0, y1) = bounds(all().map(|q| q.1).chain([0.0]));
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (name, points)) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    const MARKERS: [RGBColor; 3] = [
        RGBColor(0, 0, 0),
        RGBColor(255, 127, 14),
        RGBColor(127, 127, 127),
    ];
    for (i, (name, points)) in markers.iter().enumerate() {
        let c = MARKERS[i % MARKERS.len()];
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 5, c.filled())))
            .map_err(|e| e.to_string())?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 9, y), 5, c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

/// One chart of lines and, drawn over them, marker series (measured or published points).
pub fn render_chart(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
    markers: &[(String, Vec<(f64, f64)>)],
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        lines(&root, title, x_desc, y_desc, series, markers)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
