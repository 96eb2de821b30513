//! Warm starts against cold ones: a design started from a neighbour's periodic state must reach
//! the same periodic solution as from rest. The reference is the cold run of the same design, an
//! independent solution (it shares no state with the warm one).

use flapsweep::vehicle::design::Design;
use flapsweep::vehicle::periodic::PeriodicState;
use flapsweep::vehicle::simulate::{simulate, simulate_from, Summary, VehicleResult};

fn at(frequency_hz: f64, extra: &[(&str, serde_json::Value)]) -> Design {
    let mut changes = serde_json::Map::new();
    changes.insert("frequency_hz".into(), frequency_hz.into());
    for (k, v) in extra {
        changes.insert((*k).into(), v.clone());
    }
    Design::default()
        .with_overrides(&changes)
        .expect("valid design")
}

fn cold(design: &Design) -> VehicleResult {
    simulate(design, &mut |_| true, &|| false).expect("cold run")
}

fn warm(design: &Design, from: &PeriodicState) -> VehicleResult {
    simulate_from(design, Some(from), &mut |_| true, &|| false).expect("warm run")
}

/// The outputs compared, by name, with the scale a difference is measured against: the value
/// itself, except for the mean moments, which symmetry makes zero (roll, yaw) or nearly so (pitch,
/// 5e-4 of its peak), so a relative difference of them measures rounding; they are measured against
/// the axis's peak moment over the cycle.
fn outputs(s: &Summary) -> Vec<(&'static str, f64, f64)> {
    let m = &s.mean_moment_nmm;
    let p = &s.peak_moment_nmm;
    vec![
        ("mean_thrust_gf", s.mean_thrust_gf, s.mean_thrust_gf.abs()),
        ("mean_roll_nmm", m.roll, p.roll.max(p.pitch)),
        ("mean_pitch_nmm", m.pitch, p.pitch),
        ("mean_yaw_nmm", m.yaw, p.yaw.max(p.pitch)),
        ("peak_pitch_nmm", p.pitch, p.pitch),
        ("power_mw", s.power_mw, s.power_mw.abs()),
        (
            "tip_displacement_mm",
            s.tip_displacement_mm,
            s.tip_displacement_mm,
        ),
        (
            "pitch_amplitude_deg",
            s.pitch_amplitude_deg,
            s.pitch_amplitude_deg,
        ),
        (
            "mid_stroke_aoa_deg",
            s.mid_stroke_aoa_deg,
            s.mid_stroke_aoa_deg,
        ),
        (
            "mid_stroke_geometric_aoa_deg",
            s.mid_stroke_geometric_aoa_deg,
            s.mid_stroke_geometric_aoa_deg,
        ),
        (
            "tip_bending_velocity_m_s",
            s.tip_bending_velocity_m_s,
            s.tip_bending_velocity_m_s,
        ),
    ]
}

/// The 31-point frequency sweep 9–15 Hz in 0.2 Hz steps, each point warm-started from the one
/// before (as a sweep's workers chain them), against every point run cold: thrust within 0.1 %,
/// every other output within 1 % (the mean moments of the peak moment). Every warm point after
/// the first must start warm and stop after two cycles; the cold ones keep the seed's three.
#[test]
fn a_warm_started_frequency_sweep_reaches_the_cold_periodic_solutions() {
    let frequencies: Vec<f64> = (0..31).map(|i| 9.0 + 0.2 * i as f64).collect();
    let designs: Vec<Design> = frequencies.iter().map(|&f| at(f, &[])).collect();
    let (colds, warms) = std::thread::scope(|scope| {
        let colds = scope.spawn(|| designs.iter().map(cold).collect::<Vec<_>>());
        let mut warms = vec![cold(&designs[0])];
        for d in &designs[1..] {
            let next = warm(d, &warms[warms.len() - 1].end_state);
            warms.push(next);
        }
        (colds.join().expect("cold thread"), warms)
    });
    let mut worst_thrust = 0.0f64;
    let mut worst_other = (0.0f64, "");
    for (k, (c, w)) in colds.iter().zip(&warms).enumerate().skip(1) {
        let f = frequencies[k];
        assert!(w.diagnostics.warm_started, "{f} Hz did not start warm");
        assert!(w.diagnostics.periodic && c.diagnostics.periodic, "{f} Hz");
        assert_eq!(w.diagnostics.cycles, 2, "{f} Hz: warm cycles");
        assert!(c.diagnostics.cycles >= 3, "{f} Hz: cold cycles");
        for ((name, cv, scale), (_, wv, _)) in
            outputs(&c.summary).into_iter().zip(outputs(&w.summary))
        {
            let relative = (wv - cv).abs() / scale;
            let limit = if name == "mean_thrust_gf" { 1e-3 } else { 1e-2 };
            assert!(
                relative <= limit,
                "{f} Hz {name}: warm {wv} cold {cv} ({relative:.2e} of {scale})"
            );
            if name == "mean_thrust_gf" {
                worst_thrust = worst_thrust.max(relative);
            } else if relative > worst_other.0 {
                worst_other = (relative, name);
            }
        }
    }
    println!(
        "worst thrust difference {worst_thrust:.2e}, worst other {:.2e} ({})",
        worst_other.0, worst_other.1
    );
}

/// A design restarted from its own periodic state continues the periodic solution: its first
/// cycle's thrust is the periodic thrust to 1e-4 relative (a state missing a part, such as the
/// accelerations, starts a transient of about 1 % there).
#[test]
fn a_design_restarted_from_its_own_end_state_continues_its_periodic_solution() {
    let design = at(14.0, &[]);
    let first = cold(&design);
    let mut cycle_means = Vec::new();
    let again = simulate_from(
        &design,
        Some(&first.end_state),
        &mut |p| {
            cycle_means.push(p.mean_thrust_gf);
            true
        },
        &|| false,
    )
    .expect("restart");
    assert!(again.diagnostics.warm_started);
    let periodic = first.summary.mean_thrust_gf;
    let relative = (cycle_means[0] - periodic).abs() / periodic;
    assert!(
        relative < 1e-4,
        "first cycle {} against {periodic}",
        cycle_means[0]
    );
}

/// A design of another structure (more elements, or more inflow states) does not start from the
/// state: it runs from rest, with a warning that names the difference, and gives the cold result
/// bit for bit.
#[test]
fn a_warm_start_from_another_structure_is_refused_and_runs_cold() {
    let source = cold(&at(14.0, &[]));
    for change in [("elements", 14), ("inflow_states", 4)] {
        let design = at(14.0, &[(change.0, change.1.into())]);
        let refused = warm(&design, &source.end_state);
        assert!(!refused.diagnostics.warm_started, "{change:?}");
        let warning = refused.diagnostics.warnings.join("; ");
        assert!(warning.contains("warm start refused"), "{warning}");
        assert_eq!(refused.summary, cold(&design).summary, "{change:?}");
    }
}

/// The byte form reads back to the same state, and damaged bytes are refused with a reason
/// instead of a state.
#[test]
fn the_byte_form_round_trips_and_damage_is_refused() {
    let mut design = at(
        14.0,
        &[("elements", 4.into()), ("aero_stations", 16.into())],
    );
    design.steps_per_cycle = 200;
    design.min_cycles = 2;
    design.max_cycles = 2;
    let state = cold(&design).end_state;
    let bytes = state.to_bytes();
    assert_eq!(
        PeriodicState::from_bytes(&bytes).expect("round trip"),
        state
    );
    for (what, damaged) in [
        ("magic", [b"XXXXXXXX".as_slice(), &bytes[8..]].concat()),
        ("truncated", bytes[..bytes.len() - 8].to_vec()),
        ("partial word", bytes[..bytes.len() - 3].to_vec()),
        ("header only", bytes[..16].to_vec()),
    ] {
        let err = PeriodicState::from_bytes(&damaged).expect_err(what);
        assert!(
            err.to_string().starts_with("not a periodic state"),
            "{what}: {err}"
        );
    }
}

/// A warm start that goes wrong is run again from rest: a state of the right structure whose
/// velocities are fifty times too large either fails the first steps or never becomes periodic,
/// and the design's result is then its cold one, bit for bit, with a warning saying so.
#[test]
fn a_warm_start_that_fails_runs_again_from_rest() {
    let design = at(14.0, &[]);
    let reference = cold(&design);
    let mut bytes = reference.end_state.to_bytes();
    let s = &reference.end_state.structure;
    // The byte form's layout: the magic, the counts, the frequency, positions, rotations, then the
    // velocities.
    let velocities = 8 + 8 * (4 + s.provider_states.len()) + 8 * (1 + 7 * s.nodes);
    for word in bytes[velocities..velocities + 8 * 6 * s.nodes].chunks_exact_mut(8) {
        let v = 50.0 * f64::from_le_bytes(word.try_into().expect("word"));
        word.copy_from_slice(&v.to_le_bytes());
    }
    let damaged = PeriodicState::from_bytes(&bytes).expect("still well formed");
    let result = warm(&design, &damaged);
    assert!(!result.diagnostics.warm_started);
    let warning = result.diagnostics.warnings.join("; ");
    assert!(warning.starts_with("warm start failed"), "{warning}");
    assert_eq!(result.summary, reference.summary);
}
