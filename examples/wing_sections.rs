//! The main wing's section stiffness along the span, from the thin-wall sums and from the
//! finite-element analysis of the meshed section (`section_model = "thin"` and `"fe"`), at each
//! beam element's midpoint of the right wing: the numbers docs/validation.md ("The two section
//! models") explains the two models' results by.
//!
//! Run with `cargo run --release --example wing_sections [-- FIELD=VALUE ... [--plot FILE.svg]]`:
//! each assignment changes a design field of the seed (`vein_layout=none`, say); `--plot` draws
//! the finite-element stiffnesses as ratios to the thin ones, on a log scale (with the default
//! `service` feature, whose plots it uses). The stiffnesses are the builder's, the design's
//! scales included.

use flapsweep::section::shear_centre_m;
use flapsweep::vehicle::builder::{build, fe_wing_section};
use flapsweep::vehicle::design::{Design, SectionModel};
use flapsweep::vehicle::fe_section::wing_mesh;
use nalgebra::Matrix6;

/// One element's stiffnesses, thin and finite-element, in the solver's order.
struct Station {
    x: f64,
    veins: usize,
    elements: usize,
    thin: [f64; 6],
    fe: [f64; 6],
    free_shear_torsion: f64,
    shear_centre_mm: [f64; 2],
}

/// The right main wing's element stiffnesses as the builder gives them with `section_model`.
fn wing_stiffness(d: &Design, section_model: SectionModel) -> Result<Vec<Matrix6<f64>>, String> {
    let vehicle = build(&Design {
        section_model,
        ..d.clone()
    })
    .map_err(|e| e.to_string())?;
    let beam = vehicle
        .model
        .beams
        .iter()
        .find(|b| b.name == "right wing")
        .ok_or("the model has no right wing beam (a rigid wing?)")?;
    Ok(beam
        .elements
        .iter()
        .map(|&e| vehicle.model.elements[e].stiffness)
        .collect())
}

fn stations(d: &Design) -> Result<Vec<Station>, String> {
    let thin = wing_stiffness(d, SectionModel::Thin)?;
    let fe = wing_stiffness(d, SectionModel::Fe)?;
    let diagonal = |k: &Matrix6<f64>| std::array::from_fn(|i| k[(i, i)]);
    (0..d.elements)
        .map(|e| {
            let x = (e as f64 + 0.5) / d.elements as f64;
            let section = fe_wing_section(d, x, 1.0);
            let (mesh, _) = wing_mesh(&section).map_err(|e| e.to_string())?;
            let compliance = fe[e].try_inverse().ok_or("a singular fe stiffness")?;
            Ok(Station {
                x,
                veins: section.veins.len(),
                elements: mesh.elements.len(),
                thin: diagonal(&thin[e]),
                fe: diagonal(&fe[e]),
                free_shear_torsion: 1.0 / compliance[(3, 3)],
                shear_centre_mm: shear_centre_m(&compliance).map(|c| 1e3 * c),
            })
        })
        .collect()
}

fn main() -> Result<(), String> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let plot = match args.iter().position(|a| a == "--plot") {
        Some(i) if i + 1 < args.len() => {
            let path = args.remove(i + 1);
            args.remove(i);
            Some(path)
        }
        Some(_) => return Err("--plot needs a file".into()),
        None => None,
    };
    let mut changes = serde_json::Map::new();
    for a in &args {
        let (field, value) = Design::parse_assignment(a).map_err(|e| e.to_string())?;
        changes.insert(field, value);
    }
    let d = Design::default()
        .with_overrides(&changes)
        .map_err(|e| e.to_string())?;
    let stations = stations(&d)?;
    println!(
        "| x | veins | elements | EA fe/thin | GA₂ fe/thin | GA₃ fe/thin | K₄₄ at the rod fe/thin | \
         GJ shear free fe/thin | EI₂ fe/thin | EI₃ fe/thin | shear centre (mm) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for s in &stations {
        let r = |i: usize| s.fe[i] / s.thin[i];
        println!(
            "| {:.3} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.4} | {:.3} | ({:.2}, {:.3}) |",
            s.x,
            s.veins,
            s.elements,
            r(0),
            r(1),
            r(2),
            r(3),
            s.free_shear_torsion / s.thin[3],
            r(4),
            r(5),
            s.shear_centre_mm[0],
            s.shear_centre_mm[1]
        );
    }
    println!("\nthin sums (SI): x, EA, GA₂, GA₃, GJ, EI₂, EI₃");
    for s in &stations {
        println!(
            "  {:.3}: {}",
            s.x,
            s.thin.map(|v| format!("{v:.4e}")).join(", ")
        );
    }
    if let Some(path) = plot {
        draw(&stations, &path)?;
    }
    Ok(())
}

/// The finite-element stiffnesses over the thin ones along the span, on a log scale.
#[cfg(feature = "service")]
fn draw(stations: &[Station], path: &str) -> Result<(), String> {
    // EI₃ follows EA to 3 % (both lose the crossing veins' second sheet); six lines keep
    // six colours.
    let names = [
        ("EA", 0),
        ("GA₂ (chordwise shear)", 1),
        ("GA₃ (normal shear)", 2),
        ("K₄₄ (twist about the rod)", 3),
        ("EI₂ (flap)", 4),
    ];
    let mut series: Vec<(String, Vec<(f64, f64)>)> = names
        .iter()
        .map(|&(name, i)| {
            let points = stations
                .iter()
                .map(|s| (s.x, (s.fe[i] / s.thin[i]).log10()));
            (name.to_string(), points.collect())
        })
        .collect();
    series.push((
        "GJ, shear free".into(),
        stations
            .iter()
            .map(|s| (s.x, (s.free_shear_torsion / s.thin[3]).log10()))
            .collect(),
    ));
    let svg = flapsweep::plot::render_chart_with_legend(
        (
            "Finite-element section stiffness over the thin sums'",
            "span fraction x (element midpoints)",
            "log₁₀ (fe / thin)",
        ),
        &series,
        &[],
        // In the gap between the shear ratios, clear of every line.
        flapsweep::plot::LegendPosition::Coordinate(240, 240),
    )?;
    std::fs::write(path, svg).map_err(|e| format!("{path}: {e}"))?;
    Ok(())
}

#[cfg(not(feature = "service"))]
fn draw(_: &[Station], _: &str) -> Result<(), String> {
    Err("--plot draws with the `service` feature's plots; build with it".into())
}
