//! Runs the analysis a validated deck asks for and collects what `flapsweep solve` writes:
//! per-step probe histories, modes, and work diagnostics. Knows no files; the binary does the I/O.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::aero::surface::LiftingSurface;
use crate::deck::{Analysis, ModelDeck};
use crate::solver::analysis::{
    solve_dynamic, solve_modal, solve_static, Diagnostics, StaticSettings,
};
use crate::solver::error::SolveError;
use crate::solver::system::{LoadProvider, State, System};

/// The history of a probed node, one entry per recorded step.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct ProbeHistory {
    /// Position, global.
    pub position: Vec<[f64; 3]>,
    /// Displacement from the reference position, global.
    pub displacement: Vec<[f64; 3]>,
    /// Rotation vector (global components) from the reference orientation, kept continuous from
    /// step to step so that angles beyond π (a beam rolled into a full circle) are reported whole.
    pub rotation: Vec<[f64; 3]>,
}

/// One mode's shape at a probed node.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ModeShapeAtProbe {
    /// Translation, global components.
    pub translation: [f64; 3],
    /// Rotation, global components (turned from the node's body components).
    pub rotation: [f64; 3],
}

/// Results of a modal analysis.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ModesOutput {
    /// Natural frequencies, Hz, ascending; negative for a negative eigenvalue.
    pub frequencies_hz: Vec<f64>,
    /// Per probe, one entry per mode (mass-normalised shapes).
    pub shapes: BTreeMap<String, Vec<ModeShapeAtProbe>>,
}

/// Work and size of a run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunDiagnostics {
    /// Load steps (static, also before a modal analysis) or time steps (dynamic) completed.
    pub steps: usize,
    /// Full Newton iterations.
    pub newton_iterations: usize,
    /// Chord iterations (dynamics).
    pub chord_iterations: usize,
    /// Static load-increment halvings.
    pub cutbacks: usize,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
    /// Number of nodes.
    pub nodes: usize,
    /// Nodal unknowns, 6 per node.
    pub degrees_of_freedom: usize,
    /// Scalar constraint equations (one multiplier each).
    pub constraint_equations: usize,
}

/// Section quantities at one air station, per recorded step.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct AeroProbeHistory {
    /// Arc length of the station along its beam.
    pub s: f64,
    /// Effective angle of attack, deg.
    pub alpha_deg: Vec<f64>,
    /// Induced inflow λ0.
    pub lambda0: Vec<f64>,
    /// Force per unit span at the air station (quarter chord), global.
    pub force: Vec<[f64; 3]>,
    /// Moment per unit span about the air station, global.
    pub moment: Vec<[f64; 3]>,
}

/// What `flapsweep solve` writes for a deck.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunOutput {
    /// The deck's title.
    pub title: String,
    /// The analysis run: `static`, `dynamic` or `modal`.
    pub analysis: String,
    /// Load factor (static) or time (dynamic) of each recorded step.
    pub steps: Vec<f64>,
    /// Node probe histories by probe name.
    pub probes: BTreeMap<String, ProbeHistory>,
    /// Air-station probe histories by name (left out when empty).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub aero_probes: BTreeMap<String, AeroProbeHistory>,
    /// Modes, for a modal analysis.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<ModesOutput>,
    /// Work and size of the run.
    pub diagnostics: RunDiagnostics,
}

struct Recorder<'a> {
    probes: &'a BTreeMap<String, usize>,
    reference: Vec<(Vector3<f64>, UnitQuaternion<f64>)>,
    steps: Vec<f64>,
    histories: BTreeMap<String, ProbeHistory>,
    /// Aero probes: name, the surface's index among the system's providers, the station.
    aero: Vec<(String, usize, usize)>,
    aero_histories: BTreeMap<String, AeroProbeHistory>,
}

/// The rotation vector equivalent to `v` (same rotation) closest to `previous`.
fn unwrap_rotation(v: Vector3<f64>, previous: Option<[f64; 3]>) -> Vector3<f64> {
    let Some(p) = previous else { return v };
    let prev = Vector3::new(p[0], p[1], p[2]);
    let angle = v.norm();
    if angle < 1e-12 {
        // Identity: nearest multiple of 2π along the previous axis.
        let pa = prev.norm();
        if pa < 1e-12 {
            return v;
        }
        let k = (pa / std::f64::consts::TAU).round();
        return prev / pa * (k * std::f64::consts::TAU);
    }
    let axis = v / angle;
    let mut best = v;
    let mut best_d = (v - prev).norm();
    // All rotation vectors of the same rotation: axis·(θ + 2πk).
    for k in -3..=3 {
        let cand = axis * (angle + k as f64 * std::f64::consts::TAU);
        let d = (cand - prev).norm();
        if d < best_d {
            best = cand;
            best_d = d;
        }
    }
    best
}

impl<'a> Recorder<'a> {
    fn new(probes: &'a BTreeMap<String, usize>, state: &State) -> Self {
        Self {
            probes,
            reference: state
                .position
                .iter()
                .copied()
                .zip(state.rotation.iter().copied())
                .collect(),
            steps: Vec::new(),
            histories: probes
                .keys()
                .map(|k| (k.clone(), ProbeHistory::default()))
                .collect(),
            aero: Vec::new(),
            aero_histories: BTreeMap::new(),
        }
    }

    fn record(&mut self, step: f64, system: &System, state: &State) {
        self.steps.push(step);
        for (name, &node) in self.probes {
            let h = self.histories.get_mut(name).expect("history per probe");
            let x = state.position[node];
            let (x0, r0) = self.reference[node];
            let rel = state.rotation[node] * r0.inverse();
            let rot = unwrap_rotation(rel.scaled_axis(), h.rotation.last().copied());
            h.position.push(x.into());
            h.displacement.push((x - x0).into());
            h.rotation.push(rot.into());
        }
        for (name, provider, station) in &self.aero {
            let h = self
                .aero_histories
                .get_mut(name)
                .expect("history per aero probe");
            let Some(&out) = system
                .provider::<LiftingSurface>(*provider)
                .and_then(|s| s.outputs().get(*station))
            else {
                continue;
            };
            h.alpha_deg.push(out.alpha.to_degrees());
            h.lambda0.push(out.lambda0);
            h.force.push(out.force.into());
            h.moment.push(out.moment.into());
        }
    }
}

/// Runs the deck's analysis. `providers` add state-dependent loads (none for a purely structural
/// deck); `progress(fraction)` is called as the run advances.
pub fn run_deck(
    deck: &ModelDeck,
    providers: Vec<Box<dyn LoadProvider>>,
    progress: &mut dyn FnMut(f64),
) -> Result<RunOutput, SolveError> {
    let start = Instant::now();
    let mut providers = providers;
    let mut surface_index = Vec::new();
    for s in &deck.surfaces {
        let model = s.coefficients.build(&s.spec.name).map_err(|e| {
            SolveError::Model(crate::solver::error::ModelError::invalid(
                &s.spec.name,
                e.to_string(),
            ))
        })?;
        let surface =
            LiftingSurface::new(s.spec.clone(), deck.air.clone(), model).map_err(|e| {
                SolveError::Model(crate::solver::error::ModelError::invalid(&s.spec.name, e))
            })?;
        surface_index.push(providers.len());
        providers.push(Box::new(surface));
    }
    let mut system = System::new(deck.model.clone(), providers);
    let mut state = State::reference(&system.model);
    let mut recorder = Recorder::new(&deck.probes, &state);
    for (name, &(k, station)) in &deck.aero_probes {
        recorder
            .aero
            .push((name.clone(), surface_index[k], station));
        recorder.aero_histories.insert(
            name.clone(),
            AeroProbeHistory {
                s: deck.surfaces[k].spec.stations[station].s,
                ..Default::default()
            },
        );
    }
    let mut modes = None;
    let (name, diag): (&str, Diagnostics) = match &deck.analysis {
        Analysis::Static(settings) => {
            let d = solve_static(&mut system, &mut state, settings, |f, system, s| {
                recorder.record(f, system, s);
                progress(f);
            })?;
            ("static", d)
        }
        Analysis::Dynamic {
            settings,
            output_every,
        } => {
            let mut count = 0usize;
            let every = *output_every;
            let t_end = settings.t_end;
            let d = solve_dynamic(&mut system, &mut state, settings, |t, system, s| {
                if count.is_multiple_of(every) {
                    recorder.record(t, system, s);
                }
                count += 1;
                progress(t / t_end);
            })?;
            ("dynamic", d)
        }
        Analysis::Modal {
            modes: count,
            about_static,
        } => {
            let (d, m) = run_modal(
                (&mut system, &mut state),
                (*count, about_static.as_ref()),
                &deck.probes,
                &mut recorder,
                progress,
            )?;
            modes = Some(m);
            ("modal", d)
        }
    };
    let nodes = system.node_count();
    Ok(RunOutput {
        title: deck.title.clone(),
        analysis: name.to_string(),
        steps: recorder.steps,
        probes: recorder.histories,
        aero_probes: recorder.aero_histories,
        modes,
        diagnostics: RunDiagnostics {
            steps: diag.steps,
            newton_iterations: diag.newton_iterations,
            chord_iterations: diag.chord_iterations,
            cutbacks: diag.cutbacks,
            wall_time_s: start.elapsed().as_secs_f64(),
            nodes,
            degrees_of_freedom: 6 * nodes,
            constraint_equations: system.constraints.count,
        },
    })
}

/// A modal analysis, about a static equilibrium first if `about_static` is given: the recorded
/// state and the frequencies with the mode shapes at the probes (rotations in global components).
fn run_modal(
    (system, state): (&mut System, &mut State),
    (count, about_static): (usize, Option<&StaticSettings>),
    probes: &BTreeMap<String, usize>,
    recorder: &mut Recorder,
    progress: &mut dyn FnMut(f64),
) -> Result<(Diagnostics, ModesOutput), SolveError> {
    let mut d = Diagnostics::default();
    let time = about_static.map(|s| s.time).unwrap_or(0.0);
    if let Some(settings) = about_static {
        d = solve_static(system, state, settings, |f, _, _| progress(0.5 * f))?;
    }
    let load_factor = if about_static.is_some() { 1.0 } else { 0.0 };
    recorder.record(load_factor, system, state);
    let m = solve_modal(system, state, count, time, about_static.is_some())?;
    let mut shapes = BTreeMap::new();
    for (probe, &node) in probes {
        let r = state.rotation[node];
        let list = m
            .shapes
            .iter()
            .map(|s| {
                let t = Vector3::new(s[6 * node], s[6 * node + 1], s[6 * node + 2]);
                let th = r * Vector3::new(s[6 * node + 3], s[6 * node + 4], s[6 * node + 5]);
                ModeShapeAtProbe {
                    translation: t.into(),
                    rotation: th.into(),
                }
            })
            .collect();
        shapes.insert(probe.clone(), list);
    }
    progress(1.0);
    Ok((
        d,
        ModesOutput {
            frequencies_hz: m.frequencies_hz,
            shapes,
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_unwrapping_continues_past_pi() {
        let pi = std::f64::consts::PI;
        let mut prev: Option<[f64; 3]> = None;
        for k in 0..=40 {
            // Steps of exactly 0.1π pass through π, where the tie between θ and −(2π − θ) must be
            // broken by the rotation, not by the order of candidates.
            let angle = 0.1 * pi * k as f64;
            let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
            let v = unwrap_rotation(q.scaled_axis(), prev);
            assert!((v.z - angle).abs() < 1e-9, "angle {angle}: got {v:?}");
            prev = Some(v.into());
        }
    }
}
