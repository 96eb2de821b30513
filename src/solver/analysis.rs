//! The three analyses on an assembled [`System`]: static equilibrium (Newton with load stepping and
//! automatic cut-back), dynamics (Lie-group generalized-α of Brüls, Cardona & Arnold 2012 with a
//! fixed step and Newton on the full iteration matrix), and modal analysis (linearised about the
//! reference or a loaded static state, constraints eliminated through the null space of B).
//!
//! Results reach the caller through an observer closure, so the caller decides what to record.

use faer::{Mat, Side};
use nalgebra::{Matrix3, Vector3, Vector6};

use crate::solver::error::{NewtonReport, SolveError};
use crate::solver::lie::{so3_exp, so3_tangent};
use crate::solver::sparse::SparseLu;
use crate::solver::system::{Coefficients, State, StepParameters, System};

/// Newton controls shared by the analyses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonSettings {
    /// Largest number of full Newton iterations (assembly and factorisation of the matrix) per
    /// load step or time step; chord iterations are not counted.
    pub max_iterations: usize,
    /// Convergence when the Newton correction max(|δx|/L_ref, |δθ|) falls below this; in a time
    /// step also when the error it leaves, estimated from the contraction of the last two
    /// corrections, does (`remaining_error`).
    pub tolerance: f64,
}

/// Controls of the static analysis ([`solve_static`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticSettings {
    /// Number N of planned load steps: load factors k/N, k = 1 … N (0 counts as 1).
    pub load_steps: usize,
    /// Halvings of a load increment allowed before giving up.
    pub max_cutbacks: usize,
    /// Time at which time functions and prescribed motions are evaluated.
    pub time: f64,
    /// Newton controls of each load step.
    pub newton: NewtonSettings,
}

impl Default for StaticSettings {
    fn default() -> Self {
        Self {
            load_steps: 1,
            max_cutbacks: 10,
            time: 0.0,
            newton: NewtonSettings {
                max_iterations: 30,
                tolerance: 1e-11,
            },
        }
    }
}

/// Controls of the dynamic analysis ([`solve_dynamic`], [`Integrator`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicSettings {
    /// End time, s; [`solve_dynamic`] takes ⌈t_end/dt⌉ fixed steps.
    pub t_end: f64,
    /// Time step h, s.
    pub dt: f64,
    /// Spectral radius at infinite frequency ρ∞ ∈ [0, 1] that sets the generalized-α parameters
    /// ([`GenAlpha::new`]): 1 adds no numerical dissipation, smaller values damp high frequencies more.
    pub rho_inf: f64,
    /// Newton controls of each time step.
    pub newton: NewtonSettings,
}

impl Default for DynamicSettings {
    fn default() -> Self {
        Self {
            t_end: 1.0,
            dt: 1e-3,
            rho_inf: 0.8,
            newton: NewtonSettings {
                max_iterations: 25,
                tolerance: 1e-10,
            },
        }
    }
}

/// Work counters of an analysis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Diagnostics {
    /// Steps completed: load steps in statics, time steps in dynamics.
    pub steps: usize,
    /// Full Newton iterations (assembly of the matrix and a factorisation each).
    pub newton_iterations: usize,
    /// Chord iterations (a residual and a solve with the latest factorisation each).
    pub chord_iterations: usize,
    /// Static load increments halved after a failed attempt.
    pub cutbacks: usize,
}

/// Work of one time step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Full Newton iterations of the step.
    pub newton_iterations: usize,
    /// Chord iterations of the step (a residual and a solve with the latest factorisation each).
    pub chord_iterations: usize,
}

/// Generalized-α parameters for a spectral radius at infinity ρ∞ ∈ [0, 1] (Chung & Hulbert 1993).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenAlpha {
    /// α_m = (2ρ∞ − 1)/(ρ∞ + 1).
    pub alpha_m: f64,
    /// α_f = ρ∞/(ρ∞ + 1).
    pub alpha_f: f64,
    /// γ = ½ + α_f − α_m.
    pub gamma: f64,
    /// β = ¼(γ + ½)².
    pub beta: f64,
}

impl GenAlpha {
    /// The parameters for the spectral radius `rho_inf` (not range-checked).
    pub fn new(rho_inf: f64) -> Self {
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        let beta = 0.25 * (gamma + 0.5) * (gamma + 0.5);
        Self {
            alpha_m,
            alpha_f,
            gamma,
            beta,
        }
    }
}

/// Characteristic length for the translational convergence test: the bounding-box diagonal of the
/// nodes and joint points, or the longest element, whichever is larger (1 for a degenerate model).
fn reference_length(system: &System) -> f64 {
    let points = system
        .model
        .nodes
        .iter()
        .map(|n| n.position)
        .chain(system.model.joints.iter().map(|j| j.point));
    let mut bounds: Option<(Vector3<f64>, Vector3<f64>)> = None;
    for p in points {
        bounds = Some(match bounds {
            None => (p, p),
            Some((lo, hi)) => (lo.inf(&p), hi.sup(&p)),
        });
    }
    let diagonal = bounds.map(|(lo, hi)| (hi - lo).norm()).unwrap_or(0.0);
    let longest = system
        .model
        .elements
        .iter()
        .map(|e| e.length)
        .fold(0.0, f64::max);
    let length = diagonal.max(longest);
    if length > 0.0 {
        length
    } else {
        1.0
    }
}

/// A chord iteration is kept when its correction is at most this fraction of the previous one.
/// A chord iteration costs a residual and a solve, a full one the matrix and its factorisation as
/// well, several times more; on the seed vehicle 0.2 takes 1420 full and 3438 chord iterations
/// where 0.1 takes 1782 and 2984, 10 % fewer instructions, and 0.3 or 0.5 gain nothing more
/// (docs/performance.md).
const CHORD_CONTRACTION: f64 = 0.2;
/// Chord iterations per step before the matrix is rebuilt regardless.
const MAX_CHORD_ITERATIONS: usize = 6;

/// The error left after a correction of norm `increment` that followed one of norm `previous`:
/// with the contraction θ = increment/previous, the corrections still to come sum to at most
/// θ/(1 − θ)·increment if they keep contracting at θ (Hairer & Wanner, Solving Ordinary
/// Differential Equations II, §IV.8, eq. 8.10, the test of RADAU5 and of SUNDIALS' Newton solvers).
/// Infinite when there is no previous correction or the iteration does not contract.
fn remaining_error(increment: f64, previous: f64) -> f64 {
    let theta = increment / previous;
    if previous.is_finite() && theta < 1.0 {
        theta / (1.0 - theta) * increment
    } else {
        f64::INFINITY
    }
}

/// Norm used for convergence: translations relative to `length`, rotations in radians.
fn increment_norm(delta: &[f64], nodes: usize, length: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..nodes {
        for c in 0..6 {
            let v = delta[6 * i + c].abs();
            worst = worst.max(if c < 3 { v / length } else { v });
        }
    }
    worst
}

fn worst_dof(system: &System) -> String {
    let (i, _) = system
        .residual
        .iter()
        .enumerate()
        .fold((0, -1.0), |(bi, bv), (i, &v)| {
            if v.abs() > bv {
                (i, v.abs())
            } else {
                (bi, bv)
            }
        });
    system.describe_dof(i)
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, &x| m.max(x.abs()))
}

fn finite(state: &State) -> bool {
    state
        .position
        .iter()
        .all(|x| x.iter().all(|v| v.is_finite()))
        && state
            .rotation
            .iter()
            .all(|q| q.coords.iter().all(|v| v.is_finite()))
        && state.multipliers.iter().all(|v| v.is_finite())
}

/// Scale of the static node equations: the largest sectional stiffness over element length, so that
/// the saddle-point blocks are of comparable size.
fn static_row_scale(system: &System) -> f64 {
    let k = system
        .model
        .elements
        .iter()
        .map(|e| (0..6).map(|i| e.stiffness[(i, i)]).fold(0.0, f64::max) / e.length)
        .fold(0.0, f64::max);
    if k > 0.0 {
        1.0 / k
    } else {
        1.0
    }
}

/// Static equilibrium at load factor `factor`, Newton from `state` (modified in place).
fn static_newton(
    system: &mut System,
    lu: &mut SparseLu,
    state: &mut State,
    factor: f64,
    settings: &StaticSettings,
    length: f64,
) -> Result<usize, SolveError> {
    let s = static_row_scale(system);
    let n = system.node_count();
    let stage = format!("static load factor {factor}");
    let mut residuals = Vec::new();
    let mut increments = Vec::new();
    let mut rhs = vec![0.0; system.size()];
    for it in 1..=settings.newton.max_iterations {
        let coeffs = Coefficients {
            row_scale: s,
            mass: 0.0,
            damping: 0.0,
            stiffness: 1.0,
            rotation_tangent: None,
            time: settings.time,
            load_factor: factor,
            inertia: false,
            first_order_rate: 0.0,
        };
        system.assemble(state, &coeffs, true);
        residuals.push(inf_norm(&system.residual));
        lu.factor(&system.values)
            .map_err(|_| SolveError::Singular {
                stage: stage.clone(),
            })?;
        for (r, v) in rhs.iter_mut().zip(&system.residual) {
            *r = -v;
        }
        lu.solve(&mut rhs);
        if rhs.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::Singular { stage });
        }
        state.increment_configuration(&rhs[..6 * n]);
        system.correct_providers(state, &rhs[..6 * n], 0.0, 0.0);
        for (l, d) in state.multipliers.iter_mut().zip(&rhs[6 * n..]) {
            *l += d / s;
        }
        if !finite(state) {
            return Err(SolveError::NonFinite { stage });
        }
        let inc = increment_norm(&rhs, n, length);
        increments.push(inc);
        if inc <= settings.newton.tolerance {
            return Ok(it);
        }
    }
    Err(SolveError::NotConverged {
        stage,
        report: NewtonReport {
            iterations: settings.newton.max_iterations,
            residual_norms: residuals,
            increment_norms: increments,
            worst_dof: worst_dof(system),
        },
    })
}

/// Static analysis: load factors k/N, k = 1..N; a step that fails is retried with half the
/// increment, up to `max_cutbacks` halvings. `observe(load_factor, system, state)` is called after
/// every planned load step; the system lends its load providers back (`System::provider`).
pub fn solve_static(
    system: &mut System,
    state: &mut State,
    settings: &StaticSettings,
    mut observe: impl FnMut(f64, &System, &State),
) -> Result<Diagnostics, SolveError> {
    let steps = settings.load_steps.max(1);
    let mut lu = SparseLu::new(&system.pattern);
    let length = reference_length(system);
    let mut diag = Diagnostics::default();
    let mut current = 0.0;
    system.initialize_providers(settings.time, state);
    for k in 1..=steps {
        let target = k as f64 / steps as f64;
        let start_of_step = current;
        let mut increment = target - current;
        let min_increment = increment / 2f64.powi(settings.max_cutbacks as i32);
        while current < target {
            let trial = (current + increment).min(target);
            let saved = state.clone();
            match static_newton(system, &mut lu, state, trial, settings, length) {
                Ok(it) => {
                    diag.newton_iterations += it;
                    current = trial;
                    // After a cut-back, let the increment grow again towards the planned one.
                    increment = (2.0 * increment).min(target - start_of_step);
                }
                Err(err @ SolveError::Singular { .. }) => return Err(err),
                Err(err) => {
                    *state = saved;
                    diag.cutbacks += 1;
                    increment *= 0.5;
                    if increment < min_increment * (1.0 - 1e-12) {
                        return Err(SolveError::CutBackExhausted {
                            load_factor: current,
                            min_increment,
                            last_failure: Box::new(err),
                        });
                    }
                }
            }
        }
        diag.steps += 1;
        observe(target, system, state);
    }
    Ok(diag)
}

/// Consistent initial accelerations and multipliers: M a + Bᵀλ = −(f_int + g − f_ext), B a = −Φ_tt.
pub fn initial_accelerations(
    system: &mut System,
    state: &mut State,
    t: f64,
) -> Result<(), SolveError> {
    let n = system.node_count();
    state
        .acceleration
        .iter_mut()
        .for_each(|a| *a = Vector6::zeros());
    state.multipliers.iter_mut().for_each(|l| *l = 0.0);
    let coeffs = Coefficients {
        row_scale: 1.0,
        mass: 1.0,
        damping: 0.0,
        stiffness: 0.0,
        rotation_tangent: None,
        time: t,
        load_factor: 1.0,
        inertia: true,
        first_order_rate: 0.0,
    };
    system.initialize_providers(t, state);
    system.assemble(state, &coeffs, true);
    let mut lu = SparseLu::new(&system.pattern);
    lu.factor(&system.values)
        .map_err(|_| SolveError::Singular {
            stage: format!("initial accelerations at t={t} (a node without mass?)"),
        })?;
    let h = 1e-4 * (1.0 + t.abs());
    let (p, c, m) = (
        system.constraint_values(state, t + h),
        system.constraint_values(state, t),
        system.constraint_values(state, t - h),
    );
    let mut rhs: Vec<f64> = system.residual[..6 * n].iter().map(|v| -v).collect();
    rhs.extend(
        p.iter()
            .zip(&c)
            .zip(&m)
            .map(|((p, c), m)| -(p - 2.0 * c + m) / (h * h)),
    );
    lu.solve(&mut rhs);
    for i in 0..n {
        state.acceleration[i] = Vector6::from_column_slice(&rhs[6 * i..6 * i + 6]);
    }
    state.multipliers.copy_from_slice(&rhs[6 * n..]);
    Ok(())
}

/// The Lie-group generalized-α time stepper (Brüls, Cardona & Arnold 2012) on R³ × SO(3) per node.
///
/// Per step, with the auxiliary acceleration a and step increment hΔq (rotations composed on the
/// right, q_{n+1} = q_n ∘ exp(hΔq)): predict with unchanged accelerations, then Newton on the
/// correction δx of hΔq with v += γ′δx, v̇ += β′δx, the iteration matrix
/// βh²(β′M + γ′G + K T(hΔq)) with Bᵀ and B T(hΔq) in the saddle-point blocks, and μ = βh²λ.
///
/// A pendulum of length 1 m released from the horizontal swings down through the bottom at
/// √(2gL) (energy conservation; the numerical damping of ρ∞ = 0.9 costs little in a quarter
/// period):
///
/// ```
/// use flapsweep::prelude::*;
/// use flapsweep::solver::model::{frame_with_axis, Endpoint, Joint, JointKind};
/// use nalgebra::{Matrix3, UnitQuaternion, Vector3};
///
/// let (g, length) = (9.81, 1.0);
/// let mut model = Model::default();
/// model.gravity = Vector3::new(0.0, 0.0, -g);
/// let bob = Vector3::new(length, 0.0, 0.0);
/// let body = model.add_body("bob", 1.0, Matrix3::identity() * 1e-6, bob, bob, UnitQuaternion::identity());
/// model.joints.push(Joint {
///     name: "pivot".into(),
///     kind: JointKind::Revolute { stiffness: 0.0, damping: 0.0, prescribed: None, stop: None },
///     a: Endpoint::Ground,
///     b: Endpoint::Node(body),
///     point: Vector3::zeros(),
///     frame: frame_with_axis(&Vector3::y()),
/// });
/// let mut system = System::new(model, Vec::new());
/// let mut state = State::reference(&system.model);
/// let settings = DynamicSettings {
///     t_end: 1.0,
///     dt: 1e-3,
///     rho_inf: 0.9,
///     newton: NewtonSettings { max_iterations: 20, tolerance: 1e-10 },
/// };
/// let mut integrator = Integrator::new(&mut system, &mut state, &settings)?;
/// let mut fastest = 0.0f64;
/// while integrator.time() < 0.8 {
///     integrator.step(&mut system, &mut state)?;
///     fastest = fastest.max(state.velocity[body].fixed_rows::<3>(0).norm());
/// }
/// let bottom = (2.0 * g * length).sqrt();
/// assert!((fastest - bottom).abs() < 1e-2 * bottom, "{fastest} against {bottom}");
/// # Ok::<(), SolveError>(())
/// ```
pub struct Integrator {
    settings: DynamicSettings,
    params: GenAlpha,
    beta_prime: f64,
    gamma_prime: f64,
    row_scale: f64,
    length: f64,
    lu: SparseLu,
    aux: Vec<Vector6<f64>>,
    tangents: Vec<Matrix3<f64>>,
    increments: Vec<Vector6<f64>>,
    rhs: Vec<f64>,
    start_position: Vec<Vector3<f64>>,
    start_rotation: Vec<nalgebra::UnitQuaternion<f64>>,
    start_velocity: Vec<Vector6<f64>>,
    start_acceleration: Vec<Vector6<f64>>,
    step: usize,
}

impl Integrator {
    /// Prepares the stepper from `state` at t = 0, computing consistent initial accelerations.
    pub fn new(
        system: &mut System,
        state: &mut State,
        settings: &DynamicSettings,
    ) -> Result<Self, SolveError> {
        initial_accelerations(system, state, 0.0)?;
        Ok(Self::prepared(system, state, settings))
    }

    /// Prepares the stepper from `state` at t = 0 as it is, its accelerations and multipliers
    /// included, with the providers' internal states as they are: a warm start from the end of
    /// another run. (Accelerations solved afresh from the equations of motion would not be the
    /// ones the run's steps left, and the difference starts a transient that costs cycles.)
    pub fn resume(system: &System, state: &State, settings: &DynamicSettings) -> Self {
        Self::prepared(system, state, settings)
    }

    fn prepared(system: &System, state: &State, settings: &DynamicSettings) -> Self {
        let h = settings.dt;
        let params = GenAlpha::new(settings.rho_inf);
        let n = system.node_count();
        Self {
            settings: *settings,
            params,
            beta_prime: (1.0 - params.alpha_m) / (h * h * params.beta * (1.0 - params.alpha_f)),
            gamma_prime: params.gamma / (h * params.beta),
            row_scale: params.beta * h * h,
            length: reference_length(system),
            lu: SparseLu::new(&system.pattern),
            // The auxiliary acceleration starts equal to the true one.
            aux: state.acceleration.clone(),
            tangents: vec![Matrix3::identity(); n],
            increments: vec![Vector6::zeros(); n],
            rhs: vec![0.0; system.size()],
            start_position: state.position.clone(),
            start_rotation: state.rotation.clone(),
            start_velocity: state.velocity.clone(),
            start_acceleration: state.acceleration.clone(),
            step: 0,
        }
    }

    /// Time reached after the steps taken so far.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.settings.dt
    }

    fn set_configuration(&mut self, state: &mut State) {
        for i in 0..state.position.len() {
            let d = &self.increments[i];
            state.position[i] = self.start_position[i] + Vector3::new(d[0], d[1], d[2]);
            let rot = Vector3::new(d[3], d[4], d[5]);
            state.rotation[i] = self.start_rotation[i] * so3_exp(&rot);
            self.tangents[i] = so3_tangent(&rot);
        }
    }

    /// Advances `state` by one step; reports the full Newton and the chord iterations it took.
    pub fn step(
        &mut self,
        system: &mut System,
        state: &mut State,
    ) -> Result<StepReport, SolveError> {
        let step_parameters = self.predict(system, state);
        let t = self.time();
        let mut residuals = Vec::new();
        let mut increment_norms = Vec::new();
        // After a full Newton correction, the next residual is first solved with the factorisation
        // just used (a chord iteration: one residual evaluation, no assembly of the matrix, no
        // factorisation). Its correction is applied when it contracts at least as fast as
        // CHORD_CONTRACTION, which near the solution it does at the rate the Newton step itself
        // contracted; otherwise the matrix is rebuilt at the same state and Newton continues.
        let mut check_with_previous = false;
        let mut iteration = 0;
        let mut chord_iterations = 0;
        let mut previous_increment = f64::INFINITY;
        while iteration < self.settings.newton.max_iterations {
            let full = !check_with_previous;
            if full {
                iteration += 1;
            }
            let inc =
                self.solve_correction(system, state, &step_parameters, full, &mut residuals)?;
            if !full {
                chord_iterations += 1;
                let contracting = inc <= CHORD_CONTRACTION * previous_increment
                    && chord_iterations <= MAX_CHORD_ITERATIONS;
                if inc > self.settings.newton.tolerance && !contracting {
                    // Too slow: redo this iteration with the matrix at the current state.
                    check_with_previous = false;
                    continue;
                }
            }
            self.apply_correction(system, state);
            increment_norms.push(inc);
            // The step's iterations contract linearly (chord iterations, or Newton on the cubic
            // twist stiffness of wide sections), so the correction just applied overstates the
            // error it leaves; stopping on the estimate saves the iteration that would only
            // confirm it.
            let converged = inc <= self.settings.newton.tolerance
                || remaining_error(inc, previous_increment) <= self.settings.newton.tolerance;
            previous_increment = inc;
            if converged {
                self.finish(system, state, &step_parameters);
                return Ok(StepReport {
                    newton_iterations: iteration,
                    chord_iterations,
                });
            }
            check_with_previous = true;
        }
        Err(SolveError::NotConverged {
            stage: format!("time {t} (step {})", self.step),
            report: NewtonReport {
                iterations: self.settings.newton.max_iterations,
                residual_norms: residuals,
                increment_norms,
                worst_dof: worst_dof(system),
            },
        })
    }

    /// Starts a step: keeps the start state, tells the providers, and predicts the increment and
    /// velocities with unchanged accelerations.
    fn predict(&mut self, system: &mut System, state: &mut State) -> StepParameters {
        let h = self.settings.dt;
        let p = self.params;
        self.step += 1;
        self.start_position.clone_from(&state.position);
        self.start_rotation.clone_from(&state.rotation);
        self.start_velocity.clone_from(&state.velocity);
        self.start_acceleration.clone_from(&state.acceleration);
        let step_parameters = StepParameters {
            dt: h,
            alpha_m: p.alpha_m,
            alpha_f: p.alpha_f,
            gamma: p.gamma,
        };
        system.begin_step(&step_parameters);
        for i in 0..state.position.len() {
            let (v0, vd0, aux) = (
                self.start_velocity[i],
                self.start_acceleration[i],
                self.aux[i],
            );
            let a_new = (vd0 - p.alpha_m * aux) / (1.0 - p.alpha_m);
            self.increments[i] = h * v0 + h * h * ((0.5 - p.beta) * aux + p.beta * a_new);
            state.velocity[i] = v0 + h * ((1.0 - p.gamma) * aux + p.gamma * a_new);
        }
        step_parameters
    }

    /// One iteration's correction into `rhs`: the residual at the current increment and, when
    /// `full`, the iteration matrix assembled and factorised (its residual norm pushed to
    /// `residuals`); otherwise the last factorisation solves (a chord iteration). Returns the
    /// correction's scaled norm.
    fn solve_correction(
        &mut self,
        system: &mut System,
        state: &mut State,
        step_parameters: &StepParameters,
        full: bool,
        residuals: &mut Vec<f64>,
    ) -> Result<f64, SolveError> {
        let t = self.time();
        self.set_configuration(state);
        let coeffs = Coefficients {
            row_scale: self.row_scale,
            mass: self.beta_prime,
            damping: self.gamma_prime,
            stiffness: 1.0,
            rotation_tangent: Some(&self.tangents),
            time: t,
            load_factor: 1.0,
            inertia: true,
            first_order_rate: step_parameters.rate_coefficient(),
        };
        system.assemble(state, &coeffs, full);
        if full {
            residuals.push(inf_norm(&system.residual));
            self.lu
                .factor(&system.values)
                .map_err(|_| SolveError::Singular {
                    stage: format!("time {t}"),
                })?;
        }
        for (r, v) in self.rhs.iter_mut().zip(&system.residual) {
            *r = -v;
        }
        self.lu.solve(&mut self.rhs);
        let inc = increment_norm(&self.rhs, state.position.len(), self.length);
        if !inc.is_finite() {
            return Err(SolveError::NonFinite {
                stage: format!("time {t}"),
            });
        }
        Ok(inc)
    }

    /// Applies the correction in `rhs` to the increment, velocities, accelerations, multipliers
    /// and the providers' states.
    fn apply_correction(&mut self, system: &mut System, state: &mut State) {
        let n = state.position.len();
        for i in 0..n {
            let d = Vector6::from_column_slice(&self.rhs[6 * i..6 * i + 6]);
            self.increments[i] += d;
            state.velocity[i] += self.gamma_prime * d;
            state.acceleration[i] += self.beta_prime * d;
        }
        system.correct_providers(state, &self.rhs[..6 * n], self.gamma_prime, self.beta_prime);
        for (l, d) in state.multipliers.iter_mut().zip(&self.rhs[6 * n..]) {
            *l += d / self.row_scale;
        }
    }

    /// Ends a converged step: the final configuration, the providers' commit, and the auxiliary
    /// accelerations for the next step.
    fn finish(&mut self, system: &mut System, state: &mut State, step_parameters: &StepParameters) {
        let p = self.params;
        self.set_configuration(state);
        system.end_step(step_parameters);
        for i in 0..state.position.len() {
            self.aux[i] = (p.alpha_f * self.start_acceleration[i]
                + (1.0 - p.alpha_f) * state.acceleration[i]
                - p.alpha_m * self.aux[i])
                / (1.0 - p.alpha_m);
        }
    }
}

/// Dynamic analysis from `state` at t = 0 to `t_end` with fixed steps. `observe(t, system, state)`
/// is called at t = 0 and after every step.
pub fn solve_dynamic(
    system: &mut System,
    state: &mut State,
    settings: &DynamicSettings,
    mut observe: impl FnMut(f64, &System, &State),
) -> Result<Diagnostics, SolveError> {
    let mut integrator = Integrator::new(system, state, settings)?;
    let mut diag = Diagnostics::default();
    observe(0.0, system, state);
    let steps = (settings.t_end / settings.dt - 1e-9).ceil().max(0.0) as usize;
    for _ in 0..steps {
        let report = integrator.step(system, state)?;
        diag.newton_iterations += report.newton_iterations;
        diag.chord_iterations += report.chord_iterations;
        diag.steps += 1;
        observe(integrator.time(), system, state);
    }
    Ok(diag)
}

/// Natural frequencies and mode shapes.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// Ascending; negative values flag negative eigenvalues (unstable or unconstrained directions).
    pub frequencies_hz: Vec<f64>,
    /// One vector per mode over all node unknowns (δx global, δθ body), mass-normalised.
    pub shapes: Vec<Vec<f64>>,
}

/// Modes of the linearisation about `state` (the reference, or a converged static state whose
/// multipliers and load factor 1 define the geometric stiffness).
pub fn solve_modal(
    system: &mut System,
    state: &State,
    count: usize,
    time: f64,
    loaded: bool,
) -> Result<Modes, SolveError> {
    let n6 = 6 * system.node_count();
    let nc = state.multipliers.len();
    let dense = |system: &System| -> Mat<f64> {
        let size = system.size();
        let mut m = Mat::<f64>::zeros(size, size);
        for col in 0..size {
            for (row, v) in system
                .pattern
                .column(col)
                .zip(system.pattern.column_values(col, &system.values))
            {
                m[(row, col)] += v;
            }
        }
        m
    };
    let mut coeffs = Coefficients {
        row_scale: 1.0,
        mass: 0.0,
        damping: 0.0,
        stiffness: 1.0,
        rotation_tangent: None,
        time,
        load_factor: if loaded { 1.0 } else { 0.0 },
        inertia: false,
        first_order_rate: 0.0,
    };
    let mut st = state.clone();
    st.velocity.iter_mut().for_each(|v| *v = Vector6::zeros());
    st.acceleration
        .iter_mut()
        .for_each(|v| *v = Vector6::zeros());
    if !loaded {
        st.multipliers.iter_mut().for_each(|l| *l = 0.0);
    }
    system.assemble(&st, &coeffs, true);
    let full_k = dense(system);
    coeffs.stiffness = 0.0;
    coeffs.mass = 1.0;
    coeffs.inertia = true;
    system.assemble(&st, &coeffs, true);
    let full_m = dense(system);
    let k = full_k.submatrix(0, 0, n6, n6).to_owned();
    let m = full_m.submatrix(0, 0, n6, n6).to_owned();
    // Null space of B (rows n6.. of the constraint block).
    let basis: Mat<f64> = if nc == 0 {
        Mat::identity(n6, n6)
    } else {
        let b = full_k.submatrix(n6, 0, nc, n6).to_owned();
        let svd = b.svd().map_err(|e| {
            SolveError::Modal(format!("SVD of the constraint Jacobian failed: {e:?}"))
        })?;
        let sv = svd.S().column_vector();
        let smax = (0..sv.nrows()).map(|i| sv[i]).fold(0.0, f64::max);
        let rank = (0..sv.nrows()).filter(|&i| sv[i] > 1e-10 * smax).count();
        svd.V().submatrix(0, rank, n6, n6 - rank).to_owned()
    };
    let kr = basis.transpose() * &k * &basis;
    let kr = (&kr + kr.transpose()) * 0.5;
    let mr = basis.transpose() * &m * &basis;
    let mr = (&mr + mr.transpose()) * 0.5;
    let (eigenvalues, vectors) = symmetric_generalized_eigen(&kr, &mr)?;
    let take = count.min(eigenvalues.len());
    let mut frequencies_hz = Vec::with_capacity(take);
    let mut shapes = Vec::with_capacity(take);
    for (lam, y) in eigenvalues.iter().zip(&vectors).take(take) {
        frequencies_hz.push(lam.signum() * lam.abs().sqrt() / std::f64::consts::TAU);
        let x = &basis * y;
        shapes.push((0..n6).map(|i| x[(i, 0)]).collect());
    }
    Ok(Modes {
        frequencies_hz,
        shapes,
    })
}

/// Eigenpairs of K x = λ M x (both symmetric, M positive definite), ascending in λ, with
/// M-normalised vectors.
///
/// When K is positive definite (a constrained structure) the inverse problem M x = μ K x is solved
/// instead, μ = 1/λ: the low modes then carry the largest eigenvalues, so round-off, which scales
/// with the largest eigenvalue, no longer swamps them when stiff axial or shear modes sit ten or
/// more decades above the bending modes. Otherwise (rigid-body or unstable directions) the direct
/// form L⁻¹ K L⁻ᵀ with M = LLᵀ is used.
fn symmetric_generalized_eigen(
    k: &Mat<f64>,
    m: &Mat<f64>,
) -> Result<(Vec<f64>, Vec<Mat<f64>>), SolveError> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let n = k.nrows();
    // A = L⁻¹ B L⁻ᵀ for B symmetric and L lower triangular.
    let congruence = |l: &Mat<f64>, b: &Mat<f64>| -> Mat<f64> {
        let mut a = b.clone();
        solve_lower_triangular_in_place(l.as_ref(), a.as_mut(), faer::Par::Seq);
        let mut at = a.transpose().to_owned();
        solve_lower_triangular_in_place(l.as_ref(), at.as_mut(), faer::Par::Seq);
        (&at + at.transpose()) * 0.5
    };
    let eigen = |a: &Mat<f64>| {
        a.self_adjoint_eigen(Side::Lower)
            .map_err(|e| SolveError::Modal(format!("eigen-decomposition failed: {e:?}")))
    };
    let (inverse, l) = match k.llt(Side::Lower) {
        Ok(llt) => (true, llt.L().to_owned()),
        Err(_) => {
            let llt = m.llt(Side::Lower).map_err(|_| {
                SolveError::Modal(
                    "the reduced mass matrix is not positive definite: every free motion needs mass (give beams rotary inertia and bodies a full inertia tensor)".into(),
                )
            })?;
            (false, llt.L().to_owned())
        }
    };
    let a = congruence(&l, if inverse { m } else { k });
    let eig = eigen(&a)?;
    let values = eig.S().column_vector();
    let u = eig.U();
    let lt = l.transpose().to_owned();
    let mut pairs: Vec<(f64, Mat<f64>)> = (0..n)
        .filter_map(|j| {
            let v = values[j];
            let lambda = if inverse {
                if v <= 0.0 {
                    return None;
                }
                1.0 / v
            } else {
                v
            };
            let mut y = u.col(j).to_owned().as_mat().to_owned();
            solve_upper_triangular_in_place(lt.as_ref(), y.as_mut(), faer::Par::Seq);
            let norm = (y.transpose() * m * &y)[(0, 0)].sqrt();
            Some((lambda, y * (1.0 / norm)))
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(pairs.into_iter().unzip())
}

#[cfg(test)]
impl Integrator {
    /// Starts a step, takes its first full iteration, and returns the iteration matrix at the
    /// iterate it reaches together with central differences (step `h`) of the step's residual
    /// there, by columns of the correction: the residual after `apply_correction` of ±h eⱼ,
    /// each evaluated in full as a Newton iteration sees it. The providers' auxiliary rates are
    /// reset by the restores, so the run is not to be continued.
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn iteration_matrix_against_differences(
        &mut self,
        system: &mut System,
        state: &mut State,
        h: f64,
    ) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let step_parameters = self.predict(system, state);
        let mut residuals = Vec::new();
        self.solve_correction(system, state, &step_parameters, true, &mut residuals)
            .expect("first iteration");
        self.apply_correction(system, state);
        let n = system.size();
        let evaluate = |me: &mut Self, system: &mut System, state: &mut State| {
            me.solve_correction(system, state, &step_parameters, true, &mut Vec::new())
                .expect("evaluation");
            system.residual.clone()
        };
        evaluate(self, system, state);
        let matrix = system.dense_matrix();
        let (increments, saved, providers) = (
            self.increments.clone(),
            state.clone(),
            system.provider_states(),
        );
        let mut differences = vec![vec![0.0; n]; n];
        for col in 0..n {
            let mut sides = Vec::new();
            for sign in [1.0, -1.0] {
                // Re-linearise at the iterate, which `correct` reads.
                evaluate(self, system, state);
                self.rhs.fill(0.0);
                self.rhs[col] = sign * h;
                self.apply_correction(system, state);
                sides.push(evaluate(self, system, state));
                self.increments.clone_from(&increments);
                *state = saved.clone();
                system.restore_provider_states(&providers, 1.0);
            }
            for row in 0..n {
                differences[row][col] = (sides[0][row] - sides[1][row]) / (2.0 * h);
            }
        }
        (matrix, differences)
    }
}

#[cfg(test)]
mod tests {
    use super::remaining_error;

    /// A linear iteration e_{k+1} = θ e_k leaves after a correction e_k − e_{k+1} = (1 − θ)e_k the
    /// error e_{k+1} = θ/(1 − θ)·(e_k − e_{k+1}) exactly: the geometric series the estimate sums.
    #[test]
    fn remaining_error_is_exact_for_a_geometric_iteration() {
        for theta in [0.5, 0.1, 1e-3] {
            let errors: Vec<f64> = (0..6).map(|k| 1e-2 * f64::powi(theta, k)).collect();
            let corrections: Vec<f64> = errors.windows(2).map(|w| w[0] - w[1]).collect();
            for k in 1..corrections.len() {
                let left = errors[k + 1];
                let estimate = remaining_error(corrections[k], corrections[k - 1]);
                assert!(
                    (estimate - left).abs() <= 1e-12 * left,
                    "θ = {theta}, correction {k}: estimate {estimate:e}, error left {left:e}"
                );
            }
        }
    }

    /// Without a previous correction, or when the corrections grow, there is no estimate.
    #[test]
    fn remaining_error_needs_a_contraction() {
        assert_eq!(remaining_error(1e-12, f64::INFINITY), f64::INFINITY);
        assert_eq!(remaining_error(2e-6, 1e-6), f64::INFINITY);
        assert_eq!(remaining_error(1e-6, 1e-6), f64::INFINITY);
    }
}
