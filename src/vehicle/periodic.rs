//! The state a vehicle run ends in, kept so that a neighbouring design can start from it (a warm
//! start), and its compact byte form for the store.
//!
//! A run ends after whole cycles, so its last state is at phase zero of the flapping motion, where
//! every design's run begins. What is kept: each node's position, rotation, velocity and
//! acceleration, the constraint multipliers, and each load provider's internal states (the
//! inflow). The accelerations are kept rather than solved afresh from the equations of motion:
//! on the seed the fresh solve differs from what the steps left by up to ten times the largest
//! acceleration, at the low-inertia rotations of the wing's nodes, and that difference starts a
//! transient of about 1 % in the first cycle's thrust, even when a design restarts from its own
//! state (which with the kept accelerations continues the run to 1e-5 gf).
//!
//! A design flapping `rate` times faster at the same amplitude passes through the same shapes
//! `rate` times faster, so velocities are scaled by `rate` and accelerations and multipliers
//! (inertial and aerodynamic forces, both quadratic in speed) by `rate²` when the state is applied;
//! the providers scale theirs as their dimensions say. Positions are taken as they are; what the
//! new design changes in the deformation, the first cycle settles.

use std::fmt;

use nalgebra::{Quaternion, UnitQuaternion, Vector3, Vector6};

use crate::solver::system::{State, System};

/// What a design must share with a state's source to start from it: the same nodes, elements,
/// constraint equations and provider states.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Structure {
    /// Nodes.
    pub nodes: usize,
    /// Beam elements.
    pub elements: usize,
    /// Constraint equations.
    pub constraints: usize,
    /// Internal states of each load provider (inflow states of each wing's stations).
    pub provider_states: Vec<usize>,
}

impl Structure {
    /// The structure of a system.
    pub fn of(system: &System) -> Self {
        Self {
            nodes: system.model.nodes.len(),
            elements: system.model.elements.len(),
            constraints: system.model.constraint_count(),
            provider_states: system.provider_states().iter().map(Vec::len).collect(),
        }
    }
}

impl fmt::Display for Structure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let providers: Vec<String> = self
            .provider_states
            .iter()
            .map(ToString::to_string)
            .collect();
        write!(
            f,
            "{} nodes, {} elements, {} constraint equations, provider states [{}]",
            self.nodes,
            self.elements,
            self.constraints,
            providers.join(", ")
        )
    }
}

/// The end state of a periodic run (module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicState {
    /// Flapping frequency of the run it ends, Hz.
    pub frequency_hz: f64,
    /// The structure of the run's model.
    pub structure: Structure,
    position: Vec<Vector3<f64>>,
    rotation: Vec<UnitQuaternion<f64>>,
    velocity: Vec<Vector6<f64>>,
    acceleration: Vec<Vector6<f64>>,
    multipliers: Vec<f64>,
    provider_states: Vec<Vec<f64>>,
}

/// Why bytes are not a periodic state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("not a periodic state: {0}")]
pub struct MalformedState(String);

/// Leads the byte form, with its version.
const MAGIC: &[u8; 8] = b"FSWARM01";

impl PeriodicState {
    /// The state of `system` at the end of a run at `frequency_hz`.
    pub fn capture(frequency_hz: f64, system: &System, state: &State) -> Self {
        Self {
            frequency_hz,
            structure: Structure::of(system),
            position: state.position.clone(),
            rotation: state.rotation.clone(),
            velocity: state.velocity.clone(),
            acceleration: state.acceleration.clone(),
            multipliers: state.multipliers.clone(),
            provider_states: system.provider_states(),
        }
    }

    /// Sets `state` and the providers of `system` (of a design flapping at `frequency_hz`) to this
    /// state, scaled by the frequency ratio (module documentation). Refused, with nothing changed, when the
    /// structures differ: the error says how.
    pub fn apply(
        &self,
        frequency_hz: f64,
        system: &mut System,
        state: &mut State,
    ) -> Result<(), String> {
        let here = Structure::of(system);
        if here != self.structure {
            return Err(format!(
                "the source has {}, this design {here}",
                self.structure
            ));
        }
        let rate = frequency_hz / self.frequency_hz;
        if !system.restore_provider_states(&self.provider_states, rate) {
            return Err("the providers refused their states".into());
        }
        state.position.clone_from(&self.position);
        state.rotation.clone_from(&self.rotation);
        state.velocity = self.velocity.iter().map(|v| v * rate).collect();
        state.acceleration = self.acceleration.iter().map(|a| a * rate * rate).collect();
        state.multipliers = self.multipliers.iter().map(|l| l * rate * rate).collect();
        Ok(())
    }

    /// The byte form: the magic, the structure's counts (u64), then the frequency, positions,
    /// rotations (w, i, j, k), velocities, accelerations, multipliers and provider states (f64),
    /// all little-endian.
    pub fn to_bytes(&self) -> Vec<u8> {
        let s = &self.structure;
        let counts = [s.nodes, s.elements, s.constraints, s.provider_states.len()]
            .into_iter()
            .chain(s.provider_states.iter().copied());
        let position = self.position.iter().flat_map(|p| p.iter().copied());
        let rotation = self.rotation.iter().flat_map(|q| {
            let q = q.quaternion();
            [q.w, q.i, q.j, q.k]
        });
        let velocity = self.velocity.iter().flat_map(|v| v.iter().copied());
        let acceleration = self.acceleration.iter().flat_map(|a| a.iter().copied());
        let values = std::iter::once(self.frequency_hz)
            .chain(position)
            .chain(rotation)
            .chain(velocity)
            .chain(acceleration)
            .chain(self.multipliers.iter().copied())
            .chain(self.provider_states.iter().flatten().copied());
        let mut out = MAGIC.to_vec();
        for c in counts {
            out.extend_from_slice(&(c as u64).to_le_bytes());
        }
        for v in values {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Reads [`PeriodicState::to_bytes`]'s form back.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, MalformedState> {
        let body = bytes
            .strip_prefix(MAGIC.as_slice())
            .ok_or_else(|| MalformedState("it does not start with the format's magic".into()))?;
        let mut words = body
            .chunks(8)
            .map(|c| <[u8; 8]>::try_from(c).map_err(|_| MalformedState("a partial word".into())));
        let mut count = || -> Result<usize, MalformedState> {
            let word = words
                .next()
                .ok_or_else(|| MalformedState("it ends in its header".into()))??;
            usize::try_from(u64::from_le_bytes(word))
                .ok()
                .filter(|&c| c <= body.len() / 8)
                .ok_or_else(|| MalformedState("a count larger than the data".into()))
        };
        let (nodes, elements, constraints, providers) = (count()?, count()?, count()?, count()?);
        let provider_states = (0..providers)
            .map(|_| count())
            .collect::<Result<Vec<_>, _>>()?;
        let values = words
            .map(|w| w.map(f64::from_le_bytes))
            .collect::<Result<Vec<f64>, _>>()?;
        if !values.iter().all(|v| v.is_finite()) {
            return Err(MalformedState("a value that is not finite".into()));
        }
        let expected = 1 + 19 * nodes + constraints + provider_states.iter().sum::<usize>();
        if values.len() != expected {
            return Err(MalformedState(format!(
                "{} values for {expected} the header announces",
                values.len()
            )));
        }
        let (frequency, rest) = values.split_at(1);
        let (position, rest) = rest.split_at(3 * nodes);
        let (rotation, rest) = rest.split_at(4 * nodes);
        let (velocity, rest) = rest.split_at(6 * nodes);
        let (acceleration, rest) = rest.split_at(6 * nodes);
        let (multipliers, mut rest) = rest.split_at(constraints);
        let mut states = Vec::with_capacity(providers);
        for &len in &provider_states {
            let (these, after) = rest.split_at(len);
            states.push(these.to_vec());
            rest = after;
        }
        Ok(Self {
            frequency_hz: frequency[0],
            structure: Structure {
                nodes,
                elements,
                constraints,
                provider_states,
            },
            position: position
                .chunks_exact(3)
                .map(Vector3::from_column_slice)
                .collect(),
            rotation: rotation
                .chunks_exact(4)
                .map(|q| unit(Quaternion::new(q[0], q[1], q[2], q[3])))
                .collect::<Result<_, _>>()?,
            velocity: velocity
                .chunks_exact(6)
                .map(Vector6::from_column_slice)
                .collect(),
            acceleration: acceleration
                .chunks_exact(6)
                .map(Vector6::from_column_slice)
                .collect(),
            multipliers: multipliers.to_vec(),
            provider_states: states,
        })
    }
}

/// A stored rotation, which must still be a unit quaternion (kept bit for bit).
fn unit(q: Quaternion<f64>) -> Result<UnitQuaternion<f64>, MalformedState> {
    if (q.norm() - 1.0).abs() > 1e-9 {
        return Err(MalformedState(format!(
            "a rotation of norm {} (not a unit quaternion)",
            q.norm()
        )));
    }
    Ok(UnitQuaternion::new_unchecked(q))
}
