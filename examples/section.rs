//! A rigid 2D section in a 10 m/s stream, pitching ±2° about its quarter chord and plunging, with
//! Peters' finite-state inflow (8 states) and the thin-airfoil coefficients: the peak lift over
//! the last period and the mean drag, negative when the plunging section makes thrust
//! (Knoller–Betz).
//!
//! Run with `cargo run --release --example section`.

use flapsweep::aero::coefficients::ThinAirfoil;
use flapsweep::aero::section::{SectionData, WakeForcing};
use flapsweep::aero::simulate::{run, SectionCase, Signal};

fn main() -> Result<(), String> {
    let (speed_m_s, semichord_m, frequency_hz) = (10.0, 0.05, 5.0);
    let case = SectionCase {
        data: SectionData {
            semichord: semichord_m,
            air_density: 1.225,
            wake_forcing: WakeForcing::Kinematic,
        },
        freestream: speed_m_s,
        pivot: -0.5,
        inflow_states: 8,
        t_end: 4.0 / frequency_hz,
        dt: 1e-3 / frequency_hz,
        pitch: Signal::Sinusoid {
            amplitude: 2f64.to_radians(),
            frequency_hz,
            phase_rad: 0.0,
            offset: 0.0,
        },
        plunge: Signal::Sinusoid {
            amplitude: 0.2 * semichord_m,
            frequency_hz,
            phase_rad: std::f64::consts::FRAC_PI_2,
            offset: 0.0,
        },
        wake_speed_floor: 0.05 * speed_m_s,
    };
    let history = run(&case, &ThinAirfoil, &mut |_| {})?;
    let last_period = history.t.len() - history.t.len() / 4;
    let lift = &history.lift[last_period..];
    let drag = &history.drag[last_period..];
    let peak_lift = lift.iter().fold(0.0f64, |m, l| m.max(l.abs()));
    let mean_drag = drag.iter().sum::<f64>() / drag.len() as f64;
    let k = 2.0 * std::f64::consts::PI * frequency_hz * semichord_m / speed_m_s;
    println!("reduced frequency k = {k:.3}");
    println!("last period: peak lift {peak_lift:.4} N/m, mean drag {mean_drag:.5} N/m");
    Ok(())
}
