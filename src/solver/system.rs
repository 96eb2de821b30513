//! The assembled equations of motion of a model: the state vector, the residual
//! r = f_int + f_inertia + Bᵀλ − f_ext with the constraint equations Φ = 0, and the sparse iteration
//! matrix, for the static, dynamic and modal analyses to drive.
//!
//! Unknown corrections are per node (δx global, δθ body, right-trivialised) followed by the scaled
//! multipliers. Rows of the node equations are multiplied by `row_scale` (βh² in dynamics, 1/k in
//! statics) and the multiplier unknowns are μ = row_scale·λ, which balances the saddle-point system
//! (Bottasso, Dopico & Trainelli 2008).

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::solver::beam::{self, NodeView};
use crate::solver::constraint::{Constraints, Pose};
use crate::solver::lie::{skew, so3_exp};
use crate::solver::model::{Endpoint, Model, NodeInertia};
use crate::solver::sparse::{BlockSlots, Pattern};

/// Configuration, velocities and accelerations of all nodes, and the multipliers.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Node positions, global.
    pub position: Vec<Vector3<f64>>,
    /// Node rotations, body frame to global.
    pub rotation: Vec<UnitQuaternion<f64>>,
    /// (ẋ global, Ω body) per node.
    pub velocity: Vec<Vector6<f64>>,
    /// (ẍ global, Ω̇ body) per node.
    pub acceleration: Vec<Vector6<f64>>,
    /// Lagrange multipliers (generalised constraint forces).
    pub multipliers: Vec<f64>,
}

impl State {
    /// The reference configuration of `model`, at rest, with zero multipliers.
    pub fn reference(model: &Model) -> Self {
        let n = model.nodes.len();
        Self {
            position: model.nodes.iter().map(|n| n.position).collect(),
            rotation: model.nodes.iter().map(|n| n.orientation).collect(),
            velocity: vec![Vector6::zeros(); n],
            acceleration: vec![Vector6::zeros(); n],
            multipliers: vec![0.0; model.constraint_count()],
        }
    }

    /// Applies a configuration increment: x ← x + δx, R ← R exp(δθ).
    pub fn increment_configuration(&mut self, delta: &[f64]) {
        for i in 0..self.position.len() {
            let d = &delta[6 * i..6 * i + 6];
            self.position[i] += Vector3::new(d[0], d[1], d[2]);
            self.rotation[i] *= so3_exp(&Vector3::new(d[3], d[4], d[5]));
        }
    }

    fn node(&self, i: usize) -> NodeView<'_> {
        NodeView {
            x: &self.position[i],
            r: &self.rotation[i],
            v: &self.velocity[i],
        }
    }

    fn pose(&self, e: Endpoint) -> Pose<'_> {
        match e {
            Endpoint::Ground => Pose {
                x: &ORIGIN,
                r: &IDENTITY,
            },
            Endpoint::Node(i) => Pose {
                x: &self.position[i],
                r: &self.rotation[i],
            },
        }
    }
}

static ORIGIN: Vector3<f64> = Vector3::new(0.0, 0.0, 0.0);
static IDENTITY: UnitQuaternion<f64> =
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0));

/// A derivative block of state-dependent applied loads.
#[derive(Debug, Clone)]
pub struct LoadJacobian {
    /// Node whose load is differentiated.
    pub row: usize,
    /// Node whose state it is differentiated by.
    pub col: usize,
    /// ∂load/∂(x, θ): by the column node's configuration increments (δx global, δθ body).
    pub dq: Matrix6<f64>,
    /// ∂load/∂(ẋ, Ω): by the column node's velocities.
    pub dv: Matrix6<f64>,
    /// ∂load/∂(ẍ, Ω̇): by the column node's accelerations (apparent mass).
    pub da: Matrix6<f64>,
}

/// Loads supplied by a [`LoadProvider`] for one evaluation.
#[derive(Debug, Clone, Default)]
pub struct AppliedLoads {
    /// Per node: (global force, body moment).
    pub force: Vec<Vector6<f64>>,
    /// Derivative blocks, pushed by the providers when `want_jacobian` is set.
    pub jacobian: Vec<LoadJacobian>,
    /// Whether derivatives are wanted in this evaluation (residual-only evaluations skip them).
    pub want_jacobian: bool,
}

/// Generalized-α parameters of the step being taken, for providers with first-order internal
/// states (integrated with the velocity-level part of the same scheme).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepParameters {
    /// Time step h, s.
    pub dt: f64,
    /// Generalized-α α_m.
    pub alpha_m: f64,
    /// Generalized-α α_f.
    pub alpha_f: f64,
    /// Generalized-α γ.
    pub gamma: f64,
}

impl StepParameters {
    /// ∂ż/∂z of a first-order state within a step.
    pub fn rate_coefficient(&self) -> f64 {
        (1.0 - self.alpha_m) / ((1.0 - self.alpha_f) * self.dt * self.gamma)
    }
}

/// State-dependent loads (the aerodynamics): called at every Newton iteration with the current
/// state; the derivatives make the coupling implicit.
///
/// A provider may own first-order internal states z (the inflow states). It then eliminates them
/// exactly from each Newton iteration: `evaluate` reports loads and derivatives already condensed
/// over z (Schur complement), and `correct` receives the nodal corrections δ of that iteration and
/// updates z by the same linearisation, so z is a Newton unknown like any other. In statics
/// (`rate_coefficient` = 0) the states are kept at their steady value.
///
/// A provider is owned by its [`System`]; [`System::provider`] lends it back as its concrete type,
/// so a caller can read what it recorded (the lifting surfaces' station outputs).
pub trait LoadProvider: Send + std::any::Any {
    /// Node blocks (row node, column node) whose derivatives `evaluate` may report.
    fn couplings(&self) -> Vec<(usize, usize)>;
    /// Fills `out.force` (already sized and zeroed) and pushes derivatives into `out.jacobian`.
    /// `rate_coefficient` is ∂ż/∂z of the current step (0 in statics).
    fn evaluate(&mut self, time: f64, state: &State, rate_coefficient: f64, out: &mut AppliedLoads);
    /// Nodal corrections of the last solve: configuration δx (rotations δθ), velocity γ′δx and
    /// acceleration β′δx are implied by `gamma_prime` and `beta_prime` (both 0 in statics).
    fn correct(&mut self, _state: &State, _delta: &[f64], _gamma_prime: f64, _beta_prime: f64) {}
    /// A time step begins (predict internal states).
    fn begin_step(&mut self, _step: &StepParameters) {}
    /// The step converged (commit internal states).
    fn end_step(&mut self, _step: &StepParameters) {}
    /// Internal states at t = 0 for the initial state.
    fn initialize(&mut self, _time: f64, _state: &State) {}
    /// The internal states as a flat list, for starting another run where this one ended; empty
    /// for a provider without any.
    fn internal_states(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Sets the internal states from [`LoadProvider::internal_states`] of a provider of the same
    /// structure whose motion was `rate` times slower than this one's (each state scaled as its
    /// dimension says: a velocity by `rate`, its rate of change by `rate²`). False, and nothing
    /// changed, if `states` has another length.
    fn restore_internal_states(&mut self, states: &[f64], _rate: f64) -> bool {
        states.is_empty()
    }
}

/// How the iteration matrix combines its parts: row_scale·(mass·M + damping·G + K·T) for the node
/// equations, where T is the rotation tangent of the step increment (identity if `None`).
pub struct Coefficients<'a> {
    /// Factor on every node-equation row: βh² in a time step, 1/k in statics; the multiplier
    /// unknowns are row_scale·λ.
    pub row_scale: f64,
    /// Factor on the mass matrix M (β′ in a time step).
    pub mass: f64,
    /// Factor on the damping matrix G (γ′ in a time step).
    pub damping: f64,
    /// Multiplies the configuration derivative K (0 when only M and B are wanted).
    pub stiffness: f64,
    /// Per node, the SO(3) tangent T of the step's rotation increment, applied to the rotation
    /// columns of K and B; `None` for the identity.
    pub rotation_tangent: Option<&'a [Matrix3<f64>]>,
    /// Time at which time functions and prescribed motions are evaluated, s.
    pub time: f64,
    /// Multiplies every prescribed (non-state-dependent) load: the static load factor, 1 in dynamics.
    pub load_factor: f64,
    /// Whether inertial forces are included (false in statics).
    pub inertia: bool,
    /// ∂ż/∂z for providers' first-order states (0 in statics: steady states).
    pub first_order_rate: f64,
}

/// Precomputed slot indices of one constraint equation.
struct EquationSlots {
    /// (node, the equation row's slots in the node's six columns, node rows' slot in the equation column).
    nodes: Vec<(usize, BlockSlots, usize)>,
}

/// The assembled system of a model, with storage reused across evaluations.
///
/// A rigid pendulum from code: a 0.1 kg point-like body 0.5 m out from a revolute about y, under
/// gravity. At rest in the reference configuration, with the multipliers still zero, the node
/// rows of the residual hold the unbalanced weight and the constraint equations are satisfied
/// exactly.
///
/// ```
/// use flapsweep::prelude::*;
/// use flapsweep::solver::model::{frame_with_axis, Endpoint, Joint, JointKind};
/// use flapsweep::solver::system::Coefficients;
/// use nalgebra::{Matrix3, UnitQuaternion, Vector3};
///
/// let mut model = Model::default();
/// model.gravity = Vector3::new(0.0, 0.0, -9.81);
/// let bob = Vector3::new(0.5, 0.0, 0.0);
/// let body = model.add_body("bob", 0.1, Matrix3::identity() * 1e-6, bob, bob, UnitQuaternion::identity());
/// model.joints.push(Joint {
///     name: "pivot".into(),
///     kind: JointKind::Revolute { stiffness: 0.0, damping: 0.0, prescribed: None, stop: None },
///     a: Endpoint::Ground,
///     b: Endpoint::Node(body),
///     point: Vector3::zeros(),
///     frame: frame_with_axis(&Vector3::y()),
/// });
/// let mut system = System::new(model, Vec::new());
/// let state = State::reference(&system.model);
/// let statics = Coefficients {
///     row_scale: 1.0, mass: 0.0, damping: 0.0, stiffness: 1.0, rotation_tangent: None,
///     time: 0.0, load_factor: 1.0, inertia: false, first_order_rate: 0.0,
/// };
/// system.assemble(&state, &statics, true);
/// // Node rows: gravity −m g on z enters as −f_ext, so +0.981 N; the constraint rows vanish.
/// assert!((system.residual[2] - 0.981).abs() < 1e-12);
/// assert!(system.residual[6..].iter().all(|r| r.abs() < 1e-12));
/// ```
pub struct System {
    /// The model.
    pub model: Model,
    /// Its constraint equations and hinge spring–dampers.
    pub constraints: Constraints,
    /// Sparsity pattern of the iteration matrix.
    pub pattern: Pattern,
    element_slots: Vec<[BlockSlots; 4]>,
    node_slots: Vec<BlockSlots>,
    equation_slots: Vec<EquationSlots>,
    providers: Vec<Box<dyn LoadProvider>>,
    applied: AppliedLoads,
    /// Iteration matrix values in the pattern's order.
    pub values: Vec<f64>,
    /// Residual: node equations, then constraint equations.
    pub residual: Vec<f64>,
}

impl System {
    /// The system of `model` with its state-dependent load providers: constraints, the sparsity
    /// pattern (elements, constraints, springs and the providers' couplings) and the slot maps.
    pub fn new(model: Model, providers: Vec<Box<dyn LoadProvider>>) -> Self {
        let constraints = Constraints::new(&model);
        let n = model.nodes.len();
        let mut pairs: Vec<(usize, usize)> = model
            .elements
            .iter()
            .map(|e| (e.nodes[0], e.nodes[1]))
            .collect();
        pairs.extend(constraints.node_pairs());
        for p in &providers {
            pairs.extend(p.couplings());
        }
        let pattern = Pattern::new(n, &pairs, &constraints.equation_nodes());
        let block = |i, j| {
            pattern
                .block(i, j)
                .expect("pattern contains every coupled block")
        };
        let element_slots = model
            .elements
            .iter()
            .map(|e| {
                let [a, b] = e.nodes;
                [block(a, a), block(a, b), block(b, a), block(b, b)]
            })
            .collect();
        let node_slots = (0..n).map(|i| block(i, i)).collect();
        let equation_slots = constraints
            .equation_nodes()
            .iter()
            .enumerate()
            .map(|(k, nodes)| EquationSlots {
                nodes: nodes
                    .iter()
                    .map(|&i| {
                        (
                            i,
                            pattern
                                .equation_row_slots(k, i)
                                .expect("equation row in pattern"),
                            pattern
                                .equation_column_slot(k, i)
                                .expect("equation column in pattern"),
                        )
                    })
                    .collect(),
            })
            .collect();
        let values = vec![0.0; pattern.nnz()];
        let residual = vec![0.0; pattern.size];
        Self {
            model,
            constraints,
            pattern,
            element_slots,
            node_slots,
            equation_slots,
            providers,
            applied: AppliedLoads {
                force: vec![Vector6::zeros(); n],
                jacobian: Vec::new(),
                want_jacobian: true,
            },
            values,
            residual,
        }
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.model.nodes.len()
    }

    /// Number of unknowns: 6 per node plus one per constraint equation.
    pub fn size(&self) -> usize {
        self.pattern.size
    }

    /// Evaluates the residual and, if `matrix`, the iteration matrix at `state`.
    pub fn assemble(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        self.residual.iter_mut().for_each(|r| *r = 0.0);
        if matrix {
            self.values.iter_mut().for_each(|v| *v = 0.0);
        }
        self.assemble_elements(state, c, matrix);
        self.assemble_inertia(state, c, matrix);
        self.assemble_point_loads(state, c, matrix);
        self.assemble_distributed_loads(state, c, matrix);
        self.assemble_providers(state, c, matrix);
        self.assemble_springs(state, c, matrix);
        self.assemble_constraints(state, c, matrix);
    }

    /// Beam elements: internal forces, stiffness and damping.
    #[inline(always)]
    fn assemble_elements(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        let s = c.row_scale;
        let tcol = |j: usize| c.rotation_tangent.map(|t| &t[j]);
        for (e, slots) in self.model.elements.iter().zip(&self.element_slots) {
            let [a, b] = e.nodes;
            let out = beam::evaluate(e, &state.node(a), &state.node(b), matrix);
            add_rows(&mut self.residual, a, &(s * out.force[0]));
            add_rows(&mut self.residual, b, &(s * out.force[1]));
            if matrix {
                for (bi, (i, j)) in [(0, 0), (0, 1), (1, 0), (1, 1)].iter().enumerate() {
                    let k = out.stiffness.fixed_view::<6, 6>(6 * i, 6 * j).into_owned();
                    let g = out.damping.fixed_view::<6, 6>(6 * i, 6 * j).into_owned();
                    let node_j = e.nodes[*j];
                    let m = s * (c.stiffness * times_tangent(&k, tcol(node_j)) + c.damping * g);
                    add_block(&mut self.values, &slots[bi], &m);
                }
            }
        }
    }

    /// Nodal inertia and gravity.
    #[inline(always)]
    fn assemble_inertia(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        let s = c.row_scale;
        let tcol = |j: usize| c.rotation_tangent.map(|t| &t[j]);
        let gravity = self.model.gravity * c.load_factor;
        for (i, node) in self.model.nodes.iter().enumerate() {
            let lin = inertia(
                &node.inertia,
                &state.rotation[i],
                &state.velocity[i],
                &state.acceleration[i],
                &gravity,
                c.inertia,
            );
            add_rows(&mut self.residual, i, &(s * lin.force));
            if matrix {
                let m = s
                    * (c.mass * lin.mass
                        + c.damping * lin.gyro
                        + c.stiffness * times_tangent(&lin.stiffness, tcol(i)));
                add_block(&mut self.values, &self.node_slots[i], &m);
            }
        }
    }

    /// Prescribed point loads (follower or fixed in space).
    #[inline(always)]
    fn assemble_point_loads(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        let s = c.row_scale;
        let tcol = |j: usize| c.rotation_tangent.map(|t| &t[j]);
        for load in &self.model.point_loads {
            let f = c.load_factor * load.time.value(c.time);
            let i = load.node;
            let r = &state.rotation[i];
            let r0 = &self.model.nodes[i].orientation;
            let mut k = Matrix6::zeros();
            let (force, moment_body) = if load.follower {
                let fb = r0.inverse_transform_vector(&load.force) * f;
                let mb = r0.inverse_transform_vector(&load.moment) * f;
                // −∂(R f_b)/∂θ = R f̃_b
                k.fixed_view_mut::<3, 3>(0, 3)
                    .copy_from(&(r.to_rotation_matrix().matrix() * skew(&fb)));
                (r * fb, mb)
            } else {
                let mb = r.inverse_transform_vector(&load.moment) * f;
                // −∂(Rᵀm)/∂θ = −(Rᵀm)~
                k.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-skew(&mb)));
                (load.force * f, mb)
            };
            let g = Vector6::new(
                force.x,
                force.y,
                force.z,
                moment_body.x,
                moment_body.y,
                moment_body.z,
            );
            add_rows(&mut self.residual, i, &(-s * g));
            if matrix {
                add_block(
                    &mut self.values,
                    &self.node_slots[i],
                    &(s * c.stiffness * times_tangent(&k, tcol(i))),
                );
            }
        }
    }

    /// Prescribed distributed loads, lumped half to each node of an element.
    #[inline(always)]
    fn assemble_distributed_loads(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        let s = c.row_scale;
        let tcol = |j: usize| c.rotation_tangent.map(|t| &t[j]);
        for load in &self.model.distributed_loads {
            let f = c.load_factor * load.time.value(c.time);
            for &e in &load.elements {
                let el = &self.model.elements[e];
                let half = 0.5 * el.length * f;
                for &i in &el.nodes {
                    let r = &state.rotation[i];
                    let mb = r.inverse_transform_vector(&load.moment_per_length) * half;
                    let fg = load.force_per_length * half;
                    add_rows(
                        &mut self.residual,
                        i,
                        &(-s * Vector6::new(fg.x, fg.y, fg.z, mb.x, mb.y, mb.z)),
                    );
                    if matrix {
                        let mut k = Matrix6::zeros();
                        k.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-skew(&mb)));
                        add_block(
                            &mut self.values,
                            &self.node_slots[i],
                            &(s * c.stiffness * times_tangent(&k, tcol(i))),
                        );
                    }
                }
            }
        }
    }

    /// State-dependent loads from the providers, with their Jacobians when `matrix`.
    #[inline(always)]
    fn assemble_providers(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        let s = c.row_scale;
        let tcol = |j: usize| c.rotation_tangent.map(|t| &t[j]);
        if !self.providers.is_empty() {
            let n = self.model.nodes.len();
            self.applied
                .force
                .iter_mut()
                .for_each(|f| *f = Vector6::zeros());
            self.applied.jacobian.clear();
            // A residual alone (a chord iteration) needs no load derivatives.
            self.applied.want_jacobian = matrix;
            for p in self.providers.iter_mut() {
                p.evaluate(c.time, state, c.first_order_rate, &mut self.applied);
            }
            for i in 0..n {
                let f = self.applied.force[i];
                add_rows(&mut self.residual, i, &(-s * f));
            }
            if matrix {
                for jb in &self.applied.jacobian {
                    if let Some(slots) = self.pattern.block(jb.row, jb.col) {
                        let m = -s
                            * (c.mass * jb.da
                                + c.damping * jb.dv
                                + c.stiffness * times_tangent(&jb.dq, tcol(jb.col)));
                        add_block(&mut self.values, &slots, &m);
                    }
                }
            }
        }
    }

    /// Hinge springs and dampers.
    #[inline(always)]
    fn assemble_springs(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        let s = c.row_scale;
        let tcol = |j: usize| c.rotation_tangent.map(|t| &t[j]);
        for spring in &self.constraints.springs {
            let zero = Vector6::zeros();
            let vel = |e: Endpoint| match e {
                Endpoint::Ground => zero,
                Endpoint::Node(i) => state.velocity[i],
            };
            let lin = spring.linearize(
                &state.pose(spring.a),
                &state.pose(spring.b),
                &vel(spring.a),
                &vel(spring.b),
            );
            let ends = [spring.a, spring.b];
            for (ei, e) in ends.iter().enumerate() {
                let Endpoint::Node(i) = *e else { continue };
                add_rows(&mut self.residual, i, &(s * lin.force[ei]));
                if !matrix {
                    continue;
                }
                for (ej, f) in ends.iter().enumerate() {
                    let Endpoint::Node(j) = *f else { continue };
                    let m = s
                        * (c.stiffness * times_tangent(&lin.k[2 * ei + ej], tcol(j))
                            + c.damping * lin.g[2 * ei + ej]);
                    if let Some(slots) = self.pattern.block(i, j) {
                        add_block(&mut self.values, &slots, &m);
                    }
                }
            }
        }
    }

    /// Constraints: Bᵀλ in the node rows, Φ in the equation rows, B·T and Bᵀ in the matrix.
    #[inline(always)]
    fn assemble_constraints(&mut self, state: &State, c: &Coefficients, matrix: bool) {
        let s = c.row_scale;
        let base = 6 * self.model.nodes.len();
        let residual = &mut self.residual;
        let values = &mut self.values;
        let equation_slots = &self.equation_slots;
        let pattern = &self.pattern;
        let tangent = c.rotation_tangent;
        self.constraints.for_each(
            c.time,
            &state.multipliers,
            matrix,
            |e| state.pose(e),
            |ea, eb, k0, lin| {
                let ends = [ea, eb];
                for r in 0..lin.rows {
                    let k = k0 + r;
                    residual[base + k] = lin.value[r];
                    let lambda = state.multipliers[k];
                    for (ei, e) in ends.iter().enumerate() {
                        let Endpoint::Node(i) = *e else { continue };
                        let row = &lin.jac[ei][r];
                        for cc in 0..6 {
                            residual[6 * i + cc] += s * row[cc] * lambda;
                        }
                        if !matrix {
                            continue;
                        }
                        let mut row_t = *row;
                        if let Some(t) = tangent {
                            let rot = t[i].transpose() * row.fixed_rows::<3>(3);
                            row_t.fixed_rows_mut::<3>(3).copy_from(&rot);
                        }
                        let Some(&(_, row_slots, col_slot)) =
                            equation_slots[k].nodes.iter().find(|(n, _, _)| *n == i)
                        else {
                            continue;
                        };
                        for cc in 0..6 {
                            values[row_slots[cc]] += row_t[cc];
                            values[col_slot + cc] += row[cc];
                        }
                    }
                }
                if matrix {
                    for (ei, e) in ends.iter().enumerate() {
                        let Endpoint::Node(i) = *e else { continue };
                        for (ej, f) in ends.iter().enumerate() {
                            let Endpoint::Node(j) = *f else { continue };
                            let m = s
                                * c.stiffness
                                * times_tangent(&lin.k[2 * ei + ej], tangent.map(|t| &t[j]));
                            if let Some(slots) = pattern.block(i, j) {
                                add_block(values, &slots, &m);
                            }
                        }
                    }
                }
            },
        );
    }

    /// Passes the nodal part of a Newton correction to the providers' internal states.
    pub fn correct_providers(
        &mut self,
        state: &State,
        delta: &[f64],
        gamma_prime: f64,
        beta_prime: f64,
    ) {
        for p in self.providers.iter_mut() {
            p.correct(state, delta, gamma_prime, beta_prime);
        }
    }

    /// Tells the providers that a time step begins.
    pub fn begin_step(&mut self, step: &StepParameters) {
        for p in self.providers.iter_mut() {
            p.begin_step(step);
        }
    }

    /// Tells the providers that the step converged.
    pub fn end_step(&mut self, step: &StepParameters) {
        for p in self.providers.iter_mut() {
            p.end_step(step);
        }
    }

    /// Sets the providers' internal states for `state` at `time`.
    pub fn initialize_providers(&mut self, time: f64, state: &State) {
        for p in self.providers.iter_mut() {
            p.initialize(time, state);
        }
    }

    /// Each provider's internal states, in order ([`LoadProvider::internal_states`]).
    pub fn provider_states(&self) -> Vec<Vec<f64>> {
        self.providers.iter().map(|p| p.internal_states()).collect()
    }

    /// Restores every provider's internal states ([`LoadProvider::restore_internal_states`]);
    /// false if the providers or their state counts differ (states already restored stay).
    pub fn restore_provider_states(&mut self, states: &[Vec<f64>], rate: f64) -> bool {
        states.len() == self.providers.len()
            && self
                .providers
                .iter_mut()
                .zip(states)
                .all(|(p, s)| p.restore_internal_states(s, rate))
    }

    /// The load provider at `index` (in the order given to [`System::new`]) as its concrete type
    /// `T`; `None` if there is no provider at `index` or it is of another type.
    pub fn provider<T: LoadProvider>(&self, index: usize) -> Option<&T> {
        let provider: &dyn std::any::Any = self.providers.get(index)?.as_ref();
        provider.downcast_ref::<T>()
    }

    /// Describes the unknown or equation with index `dof`, for diagnostics.
    pub fn describe_dof(&self, dof: usize) -> String {
        let n = self.model.nodes.len();
        if dof < 6 * n {
            let names = [
                "force x", "force y", "force z", "moment 1", "moment 2", "moment 3",
            ];
            format!(
                "{} equation of {}",
                names[dof % 6],
                self.model.nodes[dof / 6].label
            )
        } else {
            let mut k = dof - 6 * n;
            for j in &self.model.joints {
                let m = j.kind.equations();
                if k < m {
                    return format!("constraint equation {k} of joint '{}'", j.name);
                }
                k -= m;
            }
            format!("equation {dof}")
        }
    }

    /// Kinetic energy of all nodal inertias.
    pub fn kinetic_energy(&self, state: &State) -> f64 {
        self.model
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let m = mass_matrix(&n.inertia, &state.rotation[i]);
                let v = state.velocity[i];
                0.5 * (v.transpose() * m * v)[0]
            })
            .sum()
    }

    /// Strain energy of all beam elements.
    pub fn strain_energy(&self, state: &State) -> f64 {
        self.model
            .elements
            .iter()
            .map(|e| beam::strain_energy(e, &state.node(e.nodes[0]), &state.node(e.nodes[1])))
            .sum()
    }

    /// Constraint values at `state`, time `t`.
    pub fn constraint_values(&self, state: &State, t: f64) -> Vec<f64> {
        self.constraints.values(t, |e| state.pose(e))
    }
}

#[inline]
fn add_rows(residual: &mut [f64], node: usize, f: &Vector6<f64>) {
    for c in 0..6 {
        residual[6 * node + c] += f[c];
    }
}

#[inline]
fn add_block(values: &mut [f64], slots: &BlockSlots, m: &Matrix6<f64>) {
    for (c, &slot) in slots.iter().enumerate() {
        for r in 0..6 {
            values[slot + r] += m[(r, c)];
        }
    }
}

/// K with its rotation columns multiplied by the column node's tangent T.
#[inline]
fn times_tangent(k: &Matrix6<f64>, t: Option<&Matrix3<f64>>) -> Matrix6<f64> {
    match t {
        None => *k,
        Some(t) => {
            let mut out = *k;
            let rot = k.fixed_columns::<3>(3) * t;
            out.fixed_columns_mut::<3>(3).copy_from(&rot);
            out
        }
    }
}

/// The mass matrix of a node with respect to (ẍ, Ω̇): [[m I, −R s~], [s~ Rᵀ, J]].
pub fn mass_matrix(n: &NodeInertia, r: &UnitQuaternion<f64>) -> Matrix6<f64> {
    let rm = r.to_rotation_matrix().into_inner();
    let s = skew(&n.first_moment);
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * n.mass));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-rm * s));
    m.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(s * rm.transpose()));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&n.inertia);
    m
}

/// Inertial minus gravity forces of a node and their derivatives ([`inertia`]).
pub struct InertiaLinearization {
    /// (global force, body moment).
    pub force: Vector6<f64>,
    /// Mass matrix: derivative by (ẍ, Ω̇).
    pub mass: Matrix6<f64>,
    /// Derivative by (ẋ, Ω): gyroscopic terms (zero in statics).
    pub gyro: Matrix6<f64>,
    /// Derivative by (x, θ): configuration terms, gravity's included.
    pub stiffness: Matrix6<f64>,
}

/// Inertial minus gravity forces of a node (a rigid body about a point that is not its centre):
/// force  m ẍ − R s~ Ω̇ + R Ω~Ω~ s − m g,
/// moment s~ Rᵀ ẍ + J Ω̇ + Ω~ J Ω − s~ Rᵀ g,   with s = m η the first moment.
pub fn inertia(
    n: &NodeInertia,
    r: &UnitQuaternion<f64>,
    v: &Vector6<f64>,
    a: &Vector6<f64>,
    gravity: &Vector3<f64>,
    dynamic: bool,
) -> InertiaLinearization {
    let rm = r.to_rotation_matrix().into_inner();
    let s = n.first_moment;
    let ss = skew(&s);
    let g_body = rm.transpose() * gravity;
    let mut force = Vector6::zeros();
    let mut stiffness = Matrix6::zeros();
    let mut gyro = Matrix6::zeros();
    // Gravity.
    force.fixed_rows_mut::<3>(0).copy_from(&(-n.mass * gravity));
    force.fixed_rows_mut::<3>(3).copy_from(&(-ss * g_body));
    stiffness
        .fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(-ss * skew(&g_body)));
    let mass = mass_matrix(n, r);
    if dynamic {
        let xdd = Vector3::new(a[0], a[1], a[2]);
        let wd = Vector3::new(a[3], a[4], a[5]);
        let w = Vector3::new(v[3], v[4], v[5]);
        let wt = skew(&w);
        let jw = n.inertia * w;
        let body = -ss * wd + wt * (wt * s);
        let f_lin = n.mass * xdd + rm * body;
        let xdd_body = rm.transpose() * xdd;
        let f_rot = ss * xdd_body + n.inertia * wd + wt * jw;
        force += Vector6::new(f_lin.x, f_lin.y, f_lin.z, f_rot.x, f_rot.y, f_rot.z);
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-rm * skew(&body)));
        k.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(ss * skew(&xdd_body)));
        stiffness += k;
        gyro.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(rm * (-skew(&(wt * s)) - wt * ss)));
        gyro.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(wt * n.inertia - skew(&jw)));
    }
    InertiaLinearization {
        force,
        mass,
        gyro,
        stiffness,
    }
}

#[cfg(test)]
impl System {
    /// The assembled iteration matrix as dense rows.
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn dense_matrix(&self) -> Vec<Vec<f64>> {
        let n = self.size();
        let mut m = vec![vec![0.0; n]; n];
        for col in 0..n {
            for (row, v) in self
                .pattern
                .column(col)
                .zip(self.pattern.column_values(col, &self.values))
            {
                m[row][col] += v;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::functions::{Motion, MotionKind, TimeFunction};
    use crate::solver::model::{
        BeamSpec, DistributedLoad, Joint, JointKind, PointLoad, ReferenceLine, Section,
    };

    /// A model that exercises every contribution: a curved, twisted, damped beam with mass offsets,
    /// a clamp, a rigid body on a sprung revolute, a prescribed revolute, a spherical joint, a rigid
    /// connection with offset, dead and follower loads, a distributed load and gravity.
    fn kitchen_sink() -> Model {
        let mut model = Model {
            gravity: Vector3::new(0.3, -9.81, 0.5),
            ..Model::default()
        };
        let mut c = Matrix6::from_diagonal(&Vector6::new(1e3, 4e2, 5e2, 20.0, 10.0, 15.0));
        c[(0, 4)] = 3.0;
        c[(4, 0)] = 3.0;
        let mut m = Matrix6::zeros();
        let s = skew(&Vector3::new(0.0, 0.02, -0.01));
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * 0.5));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-0.5 * s));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&(0.5 * s));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&Matrix3::from_diagonal(&Vector3::new(0.02, 0.01, 0.015)));
        model
            .add_beam(&BeamSpec {
                graded_sections: Vec::new(),
                name: "b".into(),
                line: ReferenceLine::Arc {
                    center: Vector3::new(0.0, 2.0, 0.0),
                    start: Vector3::zeros(),
                    sweep_rad: 0.8,
                    normal: Vector3::z(),
                },
                elements: 3,
                section_axis2: None,
                twist_rad: vec![0.0, 0.4],
                section: Section {
                    stiffness: c,
                    mass: m,
                    damping_s: Vector6::from_element(0.01),
                    wagner: None,
                },
                stations: vec![],
            })
            .unwrap();
        let hub = model.add_body(
            "hub",
            0.7,
            Matrix3::new(0.03, 0.001, 0.0, 0.001, 0.02, 0.002, 0.0, 0.002, 0.025),
            Vector3::new(1.5, 0.4, 0.2),
            Vector3::new(1.45, 0.42, 0.18),
            UnitQuaternion::from_scaled_axis(Vector3::new(0.2, 0.1, -0.3)),
        );
        let arm = model.add_body(
            "arm",
            0.3,
            Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.03)),
            Vector3::new(1.0, 1.0, 0.5),
            Vector3::new(1.0, 1.0, 0.5),
            UnitQuaternion::identity(),
        );
        model.add_point_mass(
            1,
            0.2,
            Vector3::new(0.05, -0.03, 0.02),
            Matrix3::from_diagonal(&Vector3::new(1e-3, 2e-3, 3e-3)),
        );
        let tip = *model.beams[0].nodes.last().unwrap();
        let frame = Matrix3::from_columns(&[Vector3::x(), Vector3::y(), Vector3::z()]);
        let tilted = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.1))
            .to_rotation_matrix()
            .into_inner();
        model.joints.push(Joint {
            name: "clamp".into(),
            kind: JointKind::Clamp,
            a: Endpoint::Ground,
            b: Endpoint::Node(0),
            point: Vector3::zeros(),
            frame,
        });
        model.joints.push(Joint {
            name: "hinge".into(),
            kind: JointKind::Revolute {
                stiffness: 5.0,
                damping: 0.3,
                prescribed: None,
                stop: None,
            },
            a: Endpoint::Node(tip),
            b: Endpoint::Node(hub),
            point: Vector3::new(1.2, 0.5, 0.1),
            frame: tilted,
        });
        model.joints.push(Joint {
            name: "drive".into(),
            kind: JointKind::Revolute {
                stiffness: 0.0,
                damping: 0.0,
                prescribed: Some(Motion {
                    kind: MotionKind::Sinusoid {
                        amplitude_rad: 0.5,
                        frequency_hz: 2.0,
                        phase_rad: 0.3,
                        offset_rad: 0.1,
                    },
                    ramp_s: 0.0,
                }),
                stop: None,
            },
            a: Endpoint::Node(hub),
            b: Endpoint::Node(arm),
            point: Vector3::new(1.3, 0.8, 0.3),
            frame,
        });
        model.joints.push(Joint {
            name: "ball".into(),
            kind: JointKind::Spherical,
            a: Endpoint::Ground,
            b: Endpoint::Node(arm),
            point: Vector3::new(1.0, 1.2, 0.5),
            frame,
        });
        model.joints.push(Joint {
            name: "weld".into(),
            kind: JointKind::Rigid,
            a: Endpoint::Node(1),
            b: Endpoint::Node(arm),
            point: Vector3::new(0.9, 0.9, 0.4),
            frame,
        });
        model.point_loads.push(PointLoad {
            node: tip,
            force: Vector3::new(1.0, 2.0, -0.5),
            moment: Vector3::new(0.3, -0.2, 0.4),
            follower: false,
            time: TimeFunction::Constant,
        });
        model.point_loads.push(PointLoad {
            node: hub,
            force: Vector3::new(-0.4, 0.2, 0.9),
            moment: Vector3::new(0.1, 0.5, -0.3),
            follower: true,
            time: TimeFunction::Constant,
        });
        model.distributed_loads.push(DistributedLoad {
            elements: vec![0, 1, 2],
            force_per_length: Vector3::new(0.2, 0.1, 0.3),
            moment_per_length: Vector3::new(0.05, -0.02, 0.04),
            time: TimeFunction::Constant,
        });
        model
    }

    fn perturbed_state(model: &Model) -> State {
        let mut st = State::reference(model);
        for i in 0..st.position.len() {
            let f = i as f64 + 1.0;
            st.position[i] +=
                Vector3::new(0.01 * f.sin(), 0.02 * f.cos(), -0.015 * (2.0 * f).sin());
            st.rotation[i] *= so3_exp(&Vector3::new(
                0.1 * f.cos(),
                -0.2 * f.sin(),
                0.15 * (3.0 * f).cos(),
            ));
            st.velocity[i] = Vector6::new(
                0.3 * f.sin(),
                -0.2,
                0.1 * f,
                0.5 * f.cos(),
                -0.4,
                0.2 * f.sin(),
            );
            st.acceleration[i] = Vector6::new(-0.5, 0.7 * f.cos(), 0.2, 0.3, -0.6 * f.sin(), 0.9);
        }
        for (k, l) in st.multipliers.iter_mut().enumerate() {
            *l = 0.7 * (k as f64 + 0.5).sin();
        }
        st
    }

    fn dense(system: &System) -> Vec<Vec<f64>> {
        system.dense_matrix()
    }

    /// The assembled iteration matrix is the derivative of the residual: node columns against
    /// central differences with right rotation increments, multiplier columns against Bᵀ, and
    /// velocity/acceleration parts against differences in v and a. Springs drop the φ-curvature term
    /// and damped beams the configuration dependence of their damping forces, so both are off here
    /// for the configuration check; tolerance 1e-6 relative to the matrix scale.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn iteration_matrix_is_the_residual_derivative() {
        let mut model = kitchen_sink();
        for j in model.joints.iter_mut() {
            if let JointKind::Revolute { damping, .. } = &mut j.kind {
                *damping = 0.0;
            }
        }
        let mut undamped = model.clone();
        for e in undamped.elements.iter_mut() {
            e.damping_s = Vector6::zeros();
        }
        for j in undamped.joints.iter_mut() {
            if let JointKind::Revolute { stiffness, .. } = &mut j.kind {
                *stiffness = 0.0;
            }
        }
        let mut system = System::new(undamped, Vec::new());
        let state = perturbed_state(&system.model);
        let n = system.node_count();
        let coeffs = |mass: f64, damping: f64, stiffness: f64| Coefficients {
            row_scale: 1.0,
            mass,
            damping,
            stiffness,
            rotation_tangent: None,
            time: 0.37,
            load_factor: 1.0,
            inertia: true,
            first_order_rate: 0.0,
        };
        system.assemble(&state, &coeffs(0.0, 0.0, 1.0), true);
        let k = dense(&system);
        let scale = k.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let h = 1e-6;
        let residual_at = |system: &mut System, st: &State| {
            system.assemble(st, &coeffs(0.0, 0.0, 1.0), false);
            system.residual.clone()
        };
        for col in 0..system.size() {
            let (mut sp, mut sm) = (state.clone(), state.clone());
            if col < 6 * n {
                let mut d = vec![0.0; 6 * n];
                d[col] = h;
                sp.increment_configuration(&d);
                d[col] = -h;
                sm.increment_configuration(&d);
            } else {
                sp.multipliers[col - 6 * n] += h;
                sm.multipliers[col - 6 * n] -= h;
            }
            let (rp, rm) = (residual_at(&mut system, &sp), residual_at(&mut system, &sm));
            for row in 0..system.size() {
                let fd = (rp[row] - rm[row]) / (2.0 * h);
                let err = (fd - k[row][col]).abs();
                assert!(
                    err < 1e-9 * scale,
                    "∂r/∂q mismatch at row {row} ({}), col {col} ({}): fd {fd}, matrix {}",
                    system.describe_dof(row),
                    system.describe_dof(col),
                    k[row][col]
                );
            }
        }
        // Velocity and acceleration derivatives, with damping and springs on.
        let mut system = System::new(model, Vec::new());
        for (which, c) in [(0usize, coeffs(0.0, 1.0, 0.0)), (1, coeffs(1.0, 0.0, 0.0))] {
            system.assemble(&state, &c, true);
            let m = dense(&system);
            for col in 0..6 * n {
                let (mut sp, mut sm) = (state.clone(), state.clone());
                let (node, comp) = (col / 6, col % 6);
                if which == 0 {
                    sp.velocity[node][comp] += h;
                    sm.velocity[node][comp] -= h;
                } else {
                    sp.acceleration[node][comp] += h;
                    sm.acceleration[node][comp] -= h;
                }
                let (rp, rm) = (residual_at(&mut system, &sp), residual_at(&mut system, &sm));
                for row in 0..6 * n {
                    let fd = (rp[row] - rm[row]) / (2.0 * h);
                    let err = (fd - m[row][col]).abs();
                    assert!(
                        err < 1e-6 * scale.max(1.0),
                        "{} derivative at row {row}, col {col}: fd {fd}, matrix {}",
                        ["velocity", "acceleration"][which],
                        m[row][col]
                    );
                }
            }
        }
    }
}
