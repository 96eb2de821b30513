//! One design point of the seed vehicle with a changed field: the wing flapping at 14 Hz with an
//! aspect ratio of 4.5, flown to periodic steady state, against the seed at the same frequency.
//!
//! Run with `cargo run --release --example design_point` (a few seconds).

use flapsweep::prelude::*;

fn fly(design: &Design) -> Result<VehicleResult, VehicleError> {
    simulate(
        design,
        &mut |p| {
            eprintln!(
                "  cycle {}/{}: {:.3} gf",
                p.cycle, p.max_cycles, p.mean_thrust_gf
            );
            true
        },
        &|| false,
    )
}

fn main() -> Result<(), VehicleError> {
    let mut at_14_hz = serde_json::Map::new();
    at_14_hz.insert("frequency_hz".into(), 14.0.into());
    let seed = Design::default().with_overrides(&at_14_hz)?;
    let mut slender = at_14_hz.clone();
    slender.insert("aspect_ratio".into(), 4.5.into());
    let changed = seed.with_overrides(&slender)?;
    for (label, design) in [("seed", &seed), ("aspect ratio 4.5", &changed)] {
        eprintln!("{label}:");
        let r = fly(design)?;
        let s = &r.summary;
        println!(
            "{label:>16}: thrust {:.2} gf, power {:.1} mW, wings {:.3} g, tip {:.2} mm",
            s.mean_thrust_gf, s.power_mw, s.wing_mass_g, s.tip_displacement_mm
        );
    }
    Ok(())
}
