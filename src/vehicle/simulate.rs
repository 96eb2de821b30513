//! Hover simulation of a design to periodic steady state, and its cycle-averaged outputs.
//!
//! The run advances one flapping cycle at a time and stops when the cycle-mean thrust changes by
//! less than `periodic_tolerance` (relative) between two cycles, after at least `min_cycles`, or at
//! `max_cycles` with a warning. Outputs are those of the last cycle:
//!
//! - thrust: the z component (stroke-plane normal) of the aerodynamic force on both wings, in gf
//!   (1 gf = 9.80665e-3 N), docs/physics.md Gaps 21; the load cell's mean is the same, since the wings'
//!   inertial forces average to zero over a periodic cycle;
//! - roll, pitch and yaw moments: the aerodynamic moment about the vehicle reference point about
//!   x (forward), y (right) and z (up), N·mm;
//! - aerodynamic power: the rate of work of the wings on the air, −Σ (F·v + M·ω) over the air
//!   stations, mW;
//! - tip displacement: the largest distance of the rod tip from where the rigid flapping motion
//!   alone would put it (in the hub's frame), mm;
//! - passive pitch at 75 % span: half the peak-to-peak rotation of the main-wing chord about the
//!   span axis in the hub's frame, deg;
//! - mid-stroke angle of attack: the 75 %-span station's |α| where the stroke angle crosses zero
//!   (interpolated between the steps on either side), averaged over the cycle's two crossings,
//!   deg; the effective one (with the induced inflow and the elastic motion) and the geometric
//!   one, between the 75 %-span chord and the velocity the stroke alone gives that point;
//! - tip bending velocity: the largest speed of the rod tip relative to the hub, i.e. the elastic
//!   part of its velocity (0 for the rigid wing), m/s.

use nalgebra::Vector3;
use serde::Serialize;

use crate::aero::surface::{LiftingSurface, StationOutput};
use crate::solver::analysis::{DynamicSettings, Integrator, NewtonSettings};
use crate::solver::system::{LoadProvider, State, System};
use crate::vehicle::builder::{build, build_in_motion, VehicleModel};
use crate::vehicle::design::Design;
use crate::vehicle::periodic::PeriodicState;
use crate::vehicle::VehicleError;

/// Grams-force per newton.
pub const GF_PER_N: f64 = 1000.0 / 9.80665;

/// Aerodynamic moments about the vehicle reference point, by axis: roll about x (forward),
/// pitch about y (right), yaw about z (up); N·mm where used.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Moments {
    /// About x (forward).
    pub roll: f64,
    /// About y (right).
    pub pitch: f64,
    /// About z (up).
    pub yaw: f64,
}

/// The outputs of the last cycle (the module documentation defines them).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Mean thrust, gf: the z component of the aerodynamic force on both wings.
    pub mean_thrust_gf: f64,
    /// Mean aerodynamic moments, N·mm.
    pub mean_moment_nmm: Moments,
    /// Largest magnitude over the cycle, per axis.
    pub peak_moment_nmm: Moments,
    /// Mean aerodynamic power, mW.
    pub power_mw: f64,
    /// Largest distance of the right rod tip from its rigid-flapping position, mm (0 for the rigid
    /// wing).
    pub tip_displacement_mm: f64,
    /// Half the peak-to-peak passive pitch of the right main wing at 75 % span, deg.
    pub pitch_amplitude_deg: f64,
    /// Mean |α| (effective angle of attack) of the right wing's 75 %-span station where the stroke
    /// angle changes sign, deg; NaN without a crossing.
    pub mid_stroke_aoa_deg: f64,
    /// The same for the geometric angle: between the 75 %-span chord and the velocity the stroke
    /// alone gives that point (no induced inflow, no elastic motion), deg; NaN without a crossing.
    pub mid_stroke_geometric_aoa_deg: f64,
    /// Largest speed of the right rod tip relative to the hub over the cycle (its elastic velocity,
    /// the rigid-body motion removed), m/s; 0 for the rigid wing.
    pub tip_bending_velocity_m_s: f64,
    /// Mass of both wings (rods and main wings), g.
    pub wing_mass_g: f64,
    /// Mass of the whole vehicle, the body's (mechanism, control, payload) and both wings, g.
    pub vehicle_mass_g: f64,
}

/// Work and convergence of a vehicle run.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct Diagnostics {
    /// Flapping cycles run.
    pub cycles: usize,
    /// Time steps taken.
    pub steps: usize,
    /// Full Newton iterations over all steps.
    pub newton_iterations: usize,
    /// Chord iterations over all steps.
    pub chord_iterations: usize,
    /// Whether the periodicity test passed within `max_cycles`.
    pub periodic: bool,
    /// Whether the run started from another run's periodic state (a warm start) rather than from
    /// rest.
    pub warm_started: bool,
    /// Relative change of the cycle-mean thrust over the last cycle.
    pub last_change: f64,
    /// Nodal unknowns, 6 per node (the multipliers not counted).
    pub degrees_of_freedom: usize,
    /// Warnings for the user, e.g. not periodic.
    pub warnings: Vec<String>,
}

/// Histories of every time step of the run (all cycles).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct History {
    /// Time, s.
    pub t_s: Vec<f64>,
    /// Stroke angle of the right wing (the hub's rotation about z), deg.
    pub stroke_deg: Vec<f64>,
    /// Thrust (z component of the aerodynamic force on both wings), gf.
    pub thrust_gf: Vec<f64>,
    /// Roll moment about x, N·mm.
    pub roll_nmm: Vec<f64>,
    /// Pitch moment about y, N·mm.
    pub pitch_nmm: Vec<f64>,
    /// Yaw moment about z, N·mm.
    pub yaw_nmm: Vec<f64>,
    /// Right wing: the rod tip's angular velocity about the flapping axis (global z), rad/s (the
    /// hub's for the rigid wing).
    pub tip_angular_velocity_rad_s: Vec<f64>,
    /// Right wing: rotation of the main-wing chord at 75 % span from −z about +y, in the hub's frame,
    /// deg.
    pub pitch_75_deg: Vec<f64>,
    /// Right wing: effective angle of attack of the station three quarters along the span, deg.
    pub aoa_75_deg: Vec<f64>,
    /// Aerodynamic power −Σ (F·v + M·ω) over the air stations, mW.
    pub power_mw: Vec<f64>,
    /// Right wing: distance of the leading-edge rod's tip from where the rigid wing's would be,
    /// mm.
    pub tip_displacement_mm: Vec<f64>,
    /// Right wing: angle between the 75 %-span chord and the velocity the stroke alone gives that
    /// point, deg (0 to 90).
    pub geometric_aoa_75_deg: Vec<f64>,
    /// Right wing: speed of the rod tip relative to the hub, m/s.
    pub tip_bending_velocity_m_s: Vec<f64>,
}

/// What a vehicle run returns.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleResult {
    /// The design run.
    pub design: Design,
    /// Outputs of the last cycle.
    pub summary: Summary,
    /// Work and convergence.
    pub diagnostics: Diagnostics,
    /// The whole run (every step), for plots and `--history`.
    pub history: History,
    /// The state the run ended in, for warm starts of other designs.
    #[serde(skip)]
    pub end_state: PeriodicState,
}

/// Progress of a run, reported once per cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Cycles completed.
    pub cycle: usize,
    /// The design's cycle limit.
    pub max_cycles: usize,
    /// Mean thrust of the cycle just completed, gf.
    pub mean_thrust_gf: f64,
    /// Time steps completed.
    pub steps: usize,
}

/// What one step adds to the histories.
struct Sample {
    stroke: f64,
    force: Vector3<f64>,
    moment: Vector3<f64>,
    power: f64,
    tip_omega: f64,
    pitch_75: f64,
    aoa_75: f64,
    geometric_aoa_75: f64,
    tip_offset: f64,
    tip_bending_speed: f64,
}

/// The station outputs of the system's lifting surfaces (its providers, in order), as the last
/// evaluation left them.
fn surface_outputs(system: &System) -> Vec<&[StationOutput]> {
    (0..)
        .map_while(|k| system.provider::<LiftingSurface>(k))
        .map(LiftingSurface::outputs)
        .collect()
}

fn sample(vm: &VehicleModel, state: &State, outputs: &[&[StationOutput]]) -> Sample {
    let mut force = Vector3::zeros();
    let mut moment = Vector3::zeros();
    let mut power = 0.0;
    for out in outputs {
        for o in out.iter() {
            let f = o.force * o.width;
            let m = o.moment * o.width;
            force += f;
            moment += o.position.cross(&f) + m;
            power -= f.dot(&o.velocity) + m.dot(&o.angular_velocity);
        }
    }
    let right = &vm.wings[0];
    let hub = state.rotation[right.hub];
    let hub0 = vm.model.nodes[right.hub].orientation;
    // Stroke angle: the hub's rotation about z.
    let stroke = (hub * hub0.inverse()).scaled_axis().z;
    let tip = *right.rod_nodes.last().unwrap_or(&right.hub);
    let omega_body = state.velocity[tip].fixed_rows::<3>(3).into_owned();
    let tip_omega = (state.rotation[tip] * omega_body).z;
    // Tip offset from rigid flapping, in the hub frame.
    let rel = hub * hub0.inverse();
    let rigid = vm.model.nodes[right.hub].position
        + rel * (vm.model.nodes[tip].position - vm.model.nodes[right.hub].position);
    let tip_offset = (state.position[tip] - rigid).norm();
    // The hub turns about its hinge, which stays put: a point fixed in the hub moves at ω × r.
    let hinge = state.position[right.hub];
    let hub_omega = hub * state.velocity[right.hub].fixed_rows::<3>(3).into_owned();
    let carried = |at: Vector3<f64>| hub_omega.cross(&(at - hinge));
    let tip_velocity = state.velocity[tip].fixed_rows::<3>(0).into_owned();
    let tip_bending_speed = (tip_velocity - carried(state.position[tip])).norm();
    let k75 = ((0.75 * (right.wing_nodes.len() - 1) as f64).round() as usize)
        .min(right.wing_nodes.len() - 1);
    let node = right.wing_nodes[k75];
    // Chord direction (section axis 2) in the hub frame, angle from −z about the span axis.
    let chord = rel.inverse() * (state.rotation[node] * Vector3::y());
    let pitch_75 = (-chord.x).atan2(-chord.z);
    let stroke_velocity = carried(state.position[node]);
    let chord_global = state.rotation[node] * Vector3::y();
    let geometric_aoa_75 = match stroke_velocity.try_normalize(1e-12) {
        Some(along) => chord_global.dot(&along).abs().min(1.0).acos(),
        None => f64::NAN,
    };
    let station = outputs
        .first()
        .and_then(|o| o.get(o.len() * 3 / 4))
        .map_or(0.0, |o| o.alpha);
    Sample {
        stroke,
        force,
        moment,
        power,
        tip_omega,
        pitch_75,
        aoa_75: station,
        geometric_aoa_75,
        tip_offset,
        tip_bending_speed,
    }
}

/// The system of a built vehicle, its lifting surfaces moved in as load providers 0 and 1 (right
/// and left wing); `System::provider::<LiftingSurface>` reads their station outputs back.
pub fn system_of(vm: &mut VehicleModel) -> System {
    let providers: Vec<Box<dyn LoadProvider>> = std::mem::take(&mut vm.surfaces)
        .into_iter()
        .map(|s| Box::new(s) as Box<dyn LoadProvider>)
        .collect();
    System::new(vm.model.clone(), providers)
}

/// The time integration of a design: Δt = T/steps_per_cycle, ρ∞ = 0.7 (docs/physics.md Gaps 17).
/// Newton stops at an (estimated) error of 1e-8 of the model size or 1e-8 rad: the 31 validation
/// points are the same to 0.001 gf as at 1e-9, and four orders of magnitude below the time
/// step's error (T/300 and T/400 differ by about 3e-4; docs/validation.md).
pub fn dynamic_settings(design: &Design) -> DynamicSettings {
    DynamicSettings {
        t_end: design.period_s() * design.max_cycles as f64,
        dt: design.time_step_s(),
        rho_inf: 0.7,
        newton: NewtonSettings {
            max_iterations: 25,
            tolerance: 1e-8,
        },
    }
}

/// A run ready to step: the built vehicle, its system and state, and the integrator.
type Started = (VehicleModel, System, State, Integrator);

/// A run in progress: the built vehicle, its system and state, the integrator, and what has been
/// recorded so far.
struct Run<'a> {
    design: &'a Design,
    vm: VehicleModel,
    system: System,
    state: State,
    integrator: Integrator,
    diag: Diagnostics,
    history: History,
}

impl<'a> Run<'a> {
    /// From `warm`'s state when given and of the same structure, else from rest (with a warning
    /// saying why when a warm start was refused).
    fn start(design: &'a Design, warm: Option<&PeriodicState>) -> Result<Self, VehicleError> {
        design.validate()?;
        let mut diag = Diagnostics::default();
        let warm_start = match warm {
            Some(from) => match Self::warm(design, from)? {
                Ok(started) => Some(started),
                Err(why) => {
                    diag.warnings
                        .push(format!("warm start refused ({why}); ran from rest"));
                    None
                }
            },
            None => None,
        };
        diag.warm_started = warm_start.is_some();
        let (vm, system, state, integrator) = match warm_start {
            Some(started) => started,
            None => {
                let mut vm = build(design)?;
                let mut system = system_of(&mut vm);
                let mut state = State::reference(&system.model);
                let integrator =
                    Integrator::new(&mut system, &mut state, &dynamic_settings(design))?;
                (vm, system, state, integrator)
            }
        };
        diag.degrees_of_freedom = 6 * system.model.nodes.len();
        Ok(Self {
            design,
            vm,
            system,
            state,
            integrator,
            diag,
            history: History::default(),
        })
    }

    /// The design's model in motion from `from`'s state, or why it cannot start from it.
    fn warm(
        design: &Design,
        from: &PeriodicState,
    ) -> Result<Result<Started, String>, VehicleError> {
        let mut vm = build_in_motion(design)?;
        let mut system = system_of(&mut vm);
        let mut state = State::reference(&system.model);
        // The providers' states are set for the new state first, so that whatever a provider
        // does not restore is consistent with it.
        system.initialize_providers(0.0, &state);
        if let Err(why) = from.apply(design.frequency_hz, &mut system, &mut state) {
            return Ok(Err(why));
        }
        let integrator = Integrator::resume(&system, &state, &dynamic_settings(design));
        Ok(Ok((vm, system, state, integrator)))
    }

    /// One cycle of steps, recorded; its range in the histories.
    fn cycle(&mut self, cancel: &dyn Fn() -> bool) -> Result<std::ops::Range<usize>, VehicleError> {
        let start = self.history.t_s.len();
        for _ in 0..self.design.steps_per_cycle {
            if cancel() {
                return Err(VehicleError::Cancelled {
                    steps: self.diag.steps,
                });
            }
            let report = self.integrator.step(&mut self.system, &mut self.state)?;
            self.diag.steps += 1;
            self.diag.newton_iterations += report.newton_iterations;
            self.diag.chord_iterations += report.chord_iterations;
            let s = sample(&self.vm, &self.state, &surface_outputs(&self.system));
            if !(s.force.iter().chain(s.moment.iter()).all(|v| v.is_finite())
                && s.pitch_75.is_finite())
            {
                return Err(VehicleError::Diverged {
                    time_s: self.integrator.time(),
                });
            }
            self.record(&s);
        }
        Ok(start..self.history.t_s.len())
    }

    fn record(&mut self, s: &Sample) {
        let history = &mut self.history;
        history.t_s.push(self.integrator.time());
        history.stroke_deg.push(s.stroke.to_degrees());
        history.thrust_gf.push(s.force.z * GF_PER_N);
        history.roll_nmm.push(s.moment.x * 1e3);
        history.pitch_nmm.push(s.moment.y * 1e3);
        history.yaw_nmm.push(s.moment.z * 1e3);
        history.power_mw.push(s.power * 1e3);
        history.tip_angular_velocity_rad_s.push(s.tip_omega);
        history.pitch_75_deg.push(s.pitch_75.to_degrees());
        history.aoa_75_deg.push(s.aoa_75.to_degrees());
        history.tip_displacement_mm.push(1e3 * s.tip_offset);
        history
            .geometric_aoa_75_deg
            .push(s.geometric_aoa_75.to_degrees());
        history.tip_bending_velocity_m_s.push(s.tip_bending_speed);
    }

    /// The cycle-averaged outputs over `range` (the last cycle).
    fn summary(&self, range: std::ops::Range<usize>) -> Summary {
        let history = &self.history;
        let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let pitch = &history.pitch_75_deg[range.clone()];
        let (lo, hi) = pitch
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        let stroke = &history.stroke_deg[range.clone()];
        let aoa = &history.aoa_75_deg[range.clone()];
        let crossings = stroke_crossings(stroke);
        let at_crossings = |angle: &[f64]| {
            if crossings.is_empty() {
                return f64::NAN;
            }
            let at =
                |&(i, j, w): &(usize, usize, f64)| (1.0 - w) * angle[i].abs() + w * angle[j].abs();
            mean(&crossings.iter().map(at).collect::<Vec<_>>())
        };
        let geometric = &history.geometric_aoa_75_deg[range.clone()];
        let body_g = self.design.body_mass_g();
        let wing_mass_g = 2.0 * self.vm.wing_mass_kg * 1e3;
        Summary {
            mean_thrust_gf: mean(&history.thrust_gf[range.clone()]),
            mean_moment_nmm: Moments {
                roll: mean(&history.roll_nmm[range.clone()]),
                pitch: mean(&history.pitch_nmm[range.clone()]),
                yaw: mean(&history.yaw_nmm[range.clone()]),
            },
            peak_moment_nmm: Moments {
                roll: peak(&history.roll_nmm[range.clone()]),
                pitch: peak(&history.pitch_nmm[range.clone()]),
                yaw: peak(&history.yaw_nmm[range.clone()]),
            },
            power_mw: mean(&history.power_mw[range.clone()]),
            tip_displacement_mm: peak(&history.tip_displacement_mm[range.clone()]),
            pitch_amplitude_deg: 0.5 * (hi - lo),
            mid_stroke_aoa_deg: at_crossings(aoa),
            mid_stroke_geometric_aoa_deg: at_crossings(geometric),
            tip_bending_velocity_m_s: peak(&history.tip_bending_velocity_m_s[range.clone()]),
            wing_mass_g,
            vehicle_mass_g: body_g + wing_mass_g,
        }
    }
}

/// Runs a design to periodic steady state. `progress` is called after every cycle; returning
/// false cancels the run (checked between cycles and, through `cancel`, between steps).
///
/// ```no_run
/// use flapsweep::prelude::*;
///
/// // The seed vehicle (every field at its default) flapping at 14 Hz.
/// let seed = Design::default();
/// let mut changes = serde_json::Map::new();
/// changes.insert("frequency_hz".into(), 14.0.into());
/// let design = seed.with_overrides(&changes)?;
/// let result = simulate(&design, &mut |_| true, &|| false)?;
/// println!("{:.2} gf", result.summary.mean_thrust_gf);
/// # Ok::<(), VehicleError>(())
/// ```
pub fn simulate(
    design: &Design,
    progress: &mut dyn FnMut(Progress) -> bool,
    cancel: &dyn Fn() -> bool,
) -> Result<VehicleResult, VehicleError> {
    simulate_from(design, None, progress, cancel)
}

/// [`simulate`], started from `warm`'s state when given (a warm start). A warm start needs the same
/// structure (nodes, elements, constraints, inflow states: [`PeriodicState::apply`]); otherwise
/// the run starts from rest and says why in a warning. A warm-started run may stop after two
/// cycles when the periodicity test holds between them; from rest it keeps `min_cycles`, since its
/// first cycle carries the fade-in. A warm start that fails (a neighbour too far away for the
/// first step's Newton iteration, say) or does not become periodic within `max_cycles` is run
/// again from rest, with a warning: a warm start never fails a design that runs from rest.
pub fn simulate_from(
    design: &Design,
    warm: Option<&PeriodicState>,
    progress: &mut dyn FnMut(Progress) -> bool,
    cancel: &dyn Fn() -> bool,
) -> Result<VehicleResult, VehicleError> {
    let failure = match run_to_periodic(design, warm, progress, cancel) {
        Err(e) if warm.is_some() && !matches!(e, VehicleError::Cancelled { .. }) => e.to_string(),
        Ok(r) if r.diagnostics.warm_started && !r.diagnostics.periodic => {
            format!("not periodic after {} cycles", r.diagnostics.cycles)
        }
        other => return other,
    };
    let mut cold = run_to_periodic(design, None, progress, cancel)?;
    let warning = format!("warm start failed ({failure}); ran from rest");
    cold.diagnostics.warnings.insert(0, warning);
    Ok(cold)
}

fn run_to_periodic(
    design: &Design,
    warm: Option<&PeriodicState>,
    progress: &mut dyn FnMut(Progress) -> bool,
    cancel: &dyn Fn() -> bool,
) -> Result<VehicleResult, VehicleError> {
    let mut run = Run::start(design, warm)?;
    let (min_cycles, min_means) = if run.diag.warm_started {
        (2, 2)
    } else {
        (design.min_cycles, 3)
    };
    let mut cycle_means: Vec<f64> = Vec::new();
    let mut last_cycle = 0..0;
    for cycle in 1..=design.max_cycles {
        let range = run.cycle(cancel)?;
        let mean = mean(&run.history.thrust_gf[range.clone()]);
        run.diag.cycles = cycle;
        last_cycle = range;
        if let Some(&previous) = cycle_means.last() {
            run.diag.last_change = ((mean - previous) / mean.abs().max(1e-12)).abs();
        }
        cycle_means.push(mean);
        let keep_going = progress(Progress {
            cycle,
            max_cycles: design.max_cycles,
            mean_thrust_gf: mean,
            steps: run.diag.steps,
        });
        if !keep_going {
            return Err(VehicleError::Cancelled {
                steps: run.diag.steps,
            });
        }
        if cycle >= min_cycles
            && cycle_means.len() >= min_means
            && run.diag.last_change < design.periodic_tolerance
        {
            run.diag.periodic = true;
            break;
        }
    }
    if !run.diag.periodic {
        let warning = format!(
            "not periodic after {} cycles: the cycle-mean thrust still changed by {:.2} % in the last cycle",
            run.diag.cycles,
            100.0 * run.diag.last_change
        );
        run.diag.warnings.push(warning);
    }
    let summary = run.summary(last_cycle);
    let end_state = PeriodicState::capture(design.frequency_hz, &run.system, &run.state);
    Ok(VehicleResult {
        design: design.clone(),
        summary,
        diagnostics: run.diag,
        history: run.history,
        end_state,
    })
}

/// Where the stroke angle of one periodic cycle changes sign (mid-stroke), as (sample before,
/// sample after, weight of the one after) for linear interpolation between them. The cycle is
/// periodic, so its last sample also precedes its first. The stroke is zero exactly at the steps
/// at whole and half periods, where rounding puts ±1e-16 of either sign: interpolating gives the
/// value at the crossing whichever side rounding chose, where picking a sample would take one
/// step or the next by the sign of the rounding error.
fn stroke_crossings(stroke: &[f64]) -> Vec<(usize, usize, f64)> {
    let n = stroke.len();
    if n < 2 {
        return Vec::new();
    }
    (0..n)
        .map(|j| ((j + n - 1) % n, j))
        .filter(|&(i, j)| (stroke[i] < 0.0) != (stroke[j] < 0.0))
        .map(|(i, j)| {
            let (a, b) = (stroke[i], stroke[j]);
            let w = if a == b { 0.0 } else { a / (a - b) };
            (i, j, w.clamp(0.0, 1.0))
        })
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.iter().sum::<f64>() / v.len() as f64
}

/// Zero-phase second-order Butterworth low-pass (forward and backward), as the paper filtered its
/// load-cell data at 100 Hz. `dt_s` is the sample spacing.
pub fn low_pass(signal: &[f64], cutoff_hz: f64, dt_s: f64) -> Vec<f64> {
    if signal.len() < 3 || cutoff_hz <= 0.0 || cutoff_hz * dt_s >= 0.5 {
        return signal.to_vec();
    }
    // Bilinear transform with prewarping.
    let k = (std::f64::consts::PI * cutoff_hz * dt_s).tan();
    let q = std::f64::consts::FRAC_1_SQRT_2;
    let norm = 1.0 / (1.0 + k / q + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - k / q + k * k) * norm;
    let pass = |x: &[f64]| {
        let mut y = vec![0.0; x.len()];
        // Start from the steady state of the first sample to avoid a start-up transient.
        let (mut x1, mut x2, mut y1, mut y2) = (x[0], x[0], x[0], x[0]);
        for (i, &xi) in x.iter().enumerate() {
            let yi = b0 * xi + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            y[i] = yi;
            (x2, x1, y2, y1) = (x1, xi, y1, yi);
        }
        y
    };
    let forward = pass(signal);
    let mut reversed: Vec<f64> = forward.into_iter().rev().collect();
    reversed = pass(&reversed);
    reversed.reverse();
    reversed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The zero-phase Butterworth passes a constant exactly, leaves a 10 Hz sine within 1e-3 of
    /// unity gain (|H|² = 1/(1 + (f/fc)⁴) twice: 0.9999 at 10/100 Hz) and cuts 1 kHz by more than
    /// 40 dB (|H|² = 1e-4 at f = 10 fc) — the closed-form Butterworth response.
    #[test]
    fn low_pass_has_the_butterworth_response() {
        let dt = 1e-4;
        let n = 20000;
        let constant = low_pass(&vec![3.0; 100], 100.0, dt);
        assert!(constant.iter().all(|v| (v - 3.0).abs() < 1e-12));
        let sine = |f: f64| -> Vec<f64> {
            (0..n)
                .map(|i| (2.0 * std::f64::consts::PI * f * i as f64 * dt).sin())
                .collect()
        };
        let amplitude = |x: &[f64]| {
            x[n / 4..3 * n / 4]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let low = amplitude(&low_pass(&sine(10.0), 100.0, dt));
        assert!((low - 1.0).abs() < 1e-3, "{low}");
        let high = amplitude(&low_pass(&sine(1000.0), 100.0, dt));
        assert!(high < 1e-2, "{high}");
    }

    /// The worst difference between the iteration matrix of `design` and central differences
    /// (h = 1e-7) of its step residual after a correction, each evaluated as a Newton iteration
    /// sees it, at the first iterate of step 801 (early in the third cycle), relative to its
    /// row's largest entry; and where it is.
    fn worst_matrix_error(design: &Design) -> (f64, String) {
        let mut vm = build(design).expect("seed builds");
        let mut system = system_of(&mut vm);
        let mut state = State::reference(&system.model);
        let mut integrator = Integrator::new(&mut system, &mut state, &dynamic_settings(design))
            .expect("seed starts");
        for _ in 0..800 {
            integrator.step(&mut system, &mut state).expect("step");
        }
        let (matrix, differences) =
            integrator.iteration_matrix_against_differences(&mut system, &mut state, 1e-7);
        let mut worst = (0.0f64, 0, 0);
        for (r, (row, fd_row)) in matrix.iter().zip(&differences).enumerate() {
            let scale = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (c, (m, fd)) in row.iter().zip(fd_row).enumerate() {
                let error = (m - fd).abs() / scale;
                if error > worst.0 {
                    worst = (error, r, c);
                }
            }
        }
        let (error, r, c) = worst;
        let place = format!(
            "row {r} ({}), column {c} ({}): matrix {}, differences {}",
            system.describe_dof(r),
            system.describe_dof(c),
            matrix[r][c],
            differences[r][c]
        );
        (error, place)
    }

    /// The seed vehicle's iteration matrix, with every part of the real model in it (beams with
    /// the veins' trapeze terms, the pitch hinges and the root attachment's stops, the prescribed
    /// drives, both lifting surfaces with their condensed inflow states), is the derivative of
    /// the step's residual (`worst_matrix_error`): 1e-6 of a row's largest entry with the beams'
    /// structural damping and the hinge dampers off (measured 3e-9).
    ///
    /// Their tangents leave out the configuration dependence of the damping forces
    /// (`solver::beam`, `HingeSpring`): with the beams' damping on the same comparison finds up
    /// to 5e-3 of the row, with the hinge dampers alone 1.5e-4, the linear part of the step
    /// iterations' contraction (docs/performance.md, "Where the floor is"). Those stay below 1e-2,
    /// the tangent's accuracy with the terms left out. `--nocapture` prints the three figures.
    #[test]
    fn the_seed_iteration_matrix_is_the_derivative_of_its_step_residual() {
        let seed =
            Design::from_toml(include_str!("../../configs/vehicles/seed.toml")).expect("seed");
        let mut undamped = seed.clone();
        undamped.structural_damping_s = 0.0;
        undamped.pitch_damping_nmms_per_rad = 0.0;
        let mut hinges_only = seed.clone();
        hinges_only.structural_damping_s = 0.0;
        for (name, design, bound) in [
            ("no damping", &undamped, 1e-6),
            ("hinge dampers only", &hinges_only, 1e-2),
            ("the seed's damping", &seed, 1e-2),
        ] {
            let (error, place) = worst_matrix_error(design);
            eprintln!("{name}: worst {error:.2e} of the row at {place}");
            assert!(error < bound, "{name}: {error:.2e} of the row at {place}");
        }
    }
}
