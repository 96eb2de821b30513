//! The main wing's section stiffness along the span, from the thin-wall sums and from the
//! finite-element analysis of the meshed section (`section_model = "thin"` and `"fe"`), at each
//! beam element's midpoint of the right wing: the numbers docs/validation.md ("The two section
//! models") explains the two models' results by.
//!
//! Run with `cargo run --release --example wing_sections [-- FIELD=VALUE ... [--plot FILE.svg]]`:
//! each assignment changes a design field of the seed (`vein_layout=none`, say); `--plot` draws
//! the finite-element stiffnesses as ratios to the thin ones, on a log scale.

use flapsweep::section::analyse;
use flapsweep::vehicle::builder::{fe_wing_section, wing_section_properties};
use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::fe_section::wing_mesh;

/// One station's stiffnesses, thin and finite-element, in the solver's order.
struct Station {
    x: f64,
    veins: usize,
    elements: usize,
    thin: [f64; 6],
    fe: [f64; 6],
    free_shear_torsion: f64,
    shear_centre_mm: [f64; 2],
}

fn station(d: &Design, x: f64) -> Result<Station, String> {
    let thin = wing_section_properties(d, x, 1.0);
    let section = fe_wing_section(d, x, 1.0);
    let (mesh, materials) = wing_mesh(&section).map_err(|e| e.to_string())?;
    let p = analyse(&mesh, &materials, faer::Par::Seq).map_err(|e| e.to_string())?;
    // The design's stiffness scales, as the builder applies them to either model: the twist's
    // on the twist, the bending scale on the rest.
    let (b, t) = (d.bending_stiffness_scale, d.twist_stiffness_scale);
    let k = p.stiffness;
    Ok(Station {
        x,
        veins: section.veins.len(),
        elements: mesh.elements.len(),
        thin: [
            thin.ea,
            thin.ga_chord,
            thin.ga_normal,
            thin.gj,
            thin.ei_flap,
            thin.ei_lag,
        ],
        fe: [
            b * k[(0, 0)],
            b * k[(1, 1)],
            b * k[(2, 2)],
            t * k[(3, 3)],
            b * k[(4, 4)],
            b * k[(5, 5)],
        ],
        free_shear_torsion: t / p.compliance[(3, 3)],
        shear_centre_mm: p.shear_centre_m.map(|c| 1e3 * c),
    })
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
    let stations = (0..d.elements)
        .map(|e| station(&d, (e as f64 + 0.5) / d.elements as f64))
        .collect::<Result<Vec<_>, _>>()?;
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
        std::fs::write(&path, svg).map_err(|e| format!("{path}: {e}"))?;
    }
    Ok(())
}
