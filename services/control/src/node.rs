//! The control node: the per-frame logic of the control process, with no IPC in it, so
//! the process (`main.rs`) and re-simulation against a recording (`aviary resim`) run
//! the same code.
//!
//! For every vehicle it joins the state of each control frame k (the trigger) with the
//! reference of the last planning frame ≤ k ([`StepJoin`]), evaluates the SMC +
//! differential-flatness law ([`step`]: σ of thesis ch7 eq. `slidingsurface`, a_cmd of
//! eq. `acc_cmd`, R_des from z_B,des and ψ_r, F = m a_cmdᵀ R e₃ of eq. `thrustInput`) and
//! builds the [`AttitudeThrust`] command stamped with the trigger's frame and sim time
//! (header `seq` 0: the bus fills it). The law keeps no state between steps.
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use aviary_control::node::ControlNode;
//! use aviary_interfaces::scenario::Scenario;
//!
//! let text = include_str!("../../../sim/scenarios/default.toml");
//! let scenario = Scenario::from_toml_str(text, "default.toml")?;
//! let mut node = ControlNode::new(&scenario)?;
//! // node.push_state(0, state); node.push_reference(0, reference);
//! while let Some(command) = node.next_output(0)? {
//!     let _ = command; // publish
//! }
//! # Ok(()) }
//! ```

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{quat_to_array, AttitudeThrust, Header, State, TrajectoryReference};
use aviary_interfaces::scenario::{Scenario, ScenarioError, VehicleConfig};
use aviary_interfaces::schedule::{Schedule, StepJoin, VehicleJoins};
use aviary_interfaces::vehicles::preset_params;

use crate::controllers::SmcGains;
use crate::kinematics::{ReferencePoint, VehicleKinematics};
use crate::smc_flatness::step;
use crate::smc_params::{SmcParams, SmcParamsError};

/// Tilt limit of the tracking controller [deg].
pub const MAX_TILT_DEG: f64 = 35.0;

/// Why [`ControlNode::new`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlNodeError {
    /// The scenario's `[control]` is not a valid `smc_flatness` table.
    #[error("control: {0}")]
    Control(#[from] ScenarioError),
    /// The scenario's `[control]` gains (or the vehicle preset's limits) are invalid.
    #[error("controller parameters of vehicle `{vehicle}`: {source}")]
    Params {
        /// Vehicle name.
        vehicle: String,
        /// What [`SmcParams::validate`] said.
        source: SmcParamsError,
    },
}

pub use aviary_interfaces::schedule::UnknownVehicle;

/// The tracking-controller parameters of one vehicle: the thesis gains of the
/// scenario's `[control]` table (K₁ = C1, K₂ = C2, μ), the mass and maximum thrust of
/// the vehicle's preset, and the [`MAX_TILT_DEG`] tilt limit. Not validated.
pub fn smc_params(gains: &SmcGains, vehicle: &VehicleConfig) -> SmcParams {
    let vp = preset_params(vehicle.preset);
    gains.apply(
        SmcParams::thesis(vp.mass)
            .with_max_tilt(MAX_TILT_DEG.to_radians())
            .with_thrust_limits(0.0, vp.max_thrust()),
    )
}

/// The control role of a whole scenario: per vehicle the controller parameters and the
/// input join. The law is stateless, so the same inputs give the same commands, bit for
/// bit, from any frame on.
#[derive(Debug, Clone)]
pub struct ControlNode {
    params: Vec<SmcParams>,
    joins: VehicleJoins<State, TrajectoryReference>,
}

impl ControlNode {
    /// The node of `scenario` (its `[control]` gains, vehicle presets, rates); validates
    /// every vehicle's parameters.
    pub fn new(scenario: &Scenario) -> Result<Self, ControlNodeError> {
        let schedule = Schedule::new(scenario);
        let gains = crate::controllers::smc_gains(scenario)?;
        let params = scenario
            .vehicles
            .iter()
            .map(|v| {
                let p = smc_params(&gains, v);
                p.validate()
                    .map(|_| p)
                    .map_err(|source| ControlNodeError::Params {
                        vehicle: v.name.clone(),
                        source,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let joins = VehicleJoins::new(params.len(), |_| {
            StepJoin::new(schedule.control_period, schedule.planning_period)
        });
        Ok(ControlNode { params, joins })
    }

    /// Controller parameters of vehicle `v`.
    pub fn params(&self, v: usize) -> Option<&SmcParams> {
        self.params.get(v)
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> usize {
        self.joins.len()
    }

    /// A state of vehicle `v` (in frame order); only control frames trigger a step.
    pub fn push_state(&mut self, v: usize, state: State) -> Result<(), UnknownVehicle> {
        self.joins.push_trigger(v, state.header.frame, state)
    }

    /// A reference of vehicle `v` (in frame order).
    pub fn push_reference(
        &mut self,
        v: usize,
        reference: TrajectoryReference,
    ) -> Result<(), UnknownVehicle> {
        self.joins.push_input(v, reference.header.frame, reference)
    }

    /// The command of vehicle `v`'s next due step, if its inputs are there: `None` while
    /// the oldest pending control frame still waits for its reference. Call until
    /// `None`.
    pub fn next_output(&mut self, v: usize) -> Result<Option<AttitudeThrust>, UnknownVehicle> {
        let Some((k, s, r)) = self.joins.next_step(v)? else {
            return Ok(None);
        };
        let out = step(
            &self.params[v],
            &VehicleKinematics {
                position: s.position(),
                velocity: s.velocity(),
                attitude: s.attitude(),
            },
            &ReferencePoint {
                position: Vec3::from(r.position),
                velocity: Vec3::from(r.velocity),
                acceleration: Vec3::from(r.acceleration),
                yaw: r.yaw,
            },
        );
        Ok(Some(AttitudeThrust {
            header: Header::new(v as u32, k, s.header.stamp_ns, 0),
            thrust: out.thrust,
            attitude: quat_to_array(&out.attitude),
            body_rate: [0.0; 3],
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::zero_copy::as_bytes;

    const DEFAULT: &str = include_str!("../../../sim/scenarios/default.toml");

    fn scenario() -> Scenario {
        Scenario::from_toml_str(DEFAULT, "default.toml").expect("the shipped default is valid")
    }

    /// Hovering at the start, slightly off: a little tilted and drifting.
    fn state(sc: &Scenario, frame: u64) -> State {
        let start = sc.vehicles[0].start;
        State {
            header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
            position: [start[0] + 0.01, start[1], start[2] - 0.02],
            velocity: [0.0, 0.05, 0.01],
            attitude: [0.9998, 0.02, 0.0, 0.0],
            clearance: f64::INFINITY,
            ..Default::default()
        }
    }

    /// The reference of planning frame `frame`: moving along +y.
    fn reference(sc: &Scenario, frame: u64) -> TrajectoryReference {
        let start = sc.vehicles[0].start;
        let t = frame as f64 * sc.dt();
        TrajectoryReference {
            header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
            position: [start[0], start[1] + 0.5 * t, start[2]],
            velocity: [0.0, 0.5, 0.0],
            acceleration: [0.0, 0.1, 0.0],
            yaw: 90f64.to_radians(),
            ..Default::default()
        }
    }

    fn fly(sc: &Scenario, last: u64) -> Vec<AttitudeThrust> {
        let sch = Schedule::new(sc);
        let mut node = ControlNode::new(sc).expect("valid gains");
        let mut outs = Vec::new();
        for f in 0..=last {
            if Schedule::due(sch.state_period, f) {
                node.push_state(0, state(sc, f)).expect("vehicle 0");
            }
            if Schedule::due(sch.planning_period, f) {
                node.push_reference(0, reference(sc, f)).expect("vehicle 0");
            }
            while let Some(c) = node.next_output(0).expect("step") {
                outs.push(c);
            }
        }
        outs
    }

    #[test]
    fn commands_appear_exactly_at_control_frames_with_the_trigger_stamp() {
        let sc = scenario();
        let sch = Schedule::new(&sc);
        let last = 300;
        let outs = fly(&sc, last);
        let frames: Vec<u64> = outs.iter().map(|c| c.header.frame).collect();
        let expected: Vec<u64> = (0..=last)
            .filter(|f| Schedule::due(sch.control_period, *f))
            .collect();
        assert_eq!(frames, expected);
        let p = ControlNode::new(&sc).expect("valid gains").params[0];
        for c in &outs {
            assert_eq!(c.header.stamp_ns, sch.stamp_ns(c.header.frame));
            assert_eq!((c.header.vehicle, c.header.seq), (0, 0));
            assert!(c.thrust > 0.0 && c.thrust <= p.thrust_max, "{}", c.thrust);
            let norm: f64 = c.attitude.iter().map(|q| q * q).sum::<f64>().sqrt();
            assert!((norm - 1.0).abs() < 1e-12, "unit quaternion");
        }
    }

    #[test]
    fn a_command_uses_the_reference_of_its_last_planning_frame() {
        let sc = scenario();
        let mut node = ControlNode::new(&sc).expect("valid gains");
        node.push_state(0, state(&sc, 0)).expect("vehicle 0");
        assert_eq!(node.next_output(0), Ok(None), "no reference yet");
        node.push_reference(0, reference(&sc, 0))
            .expect("vehicle 0");
        let first = node.next_output(0).expect("vehicle 0").expect("due");
        let direct = step(
            &node.params[0],
            &VehicleKinematics {
                position: state(&sc, 0).position(),
                velocity: state(&sc, 0).velocity(),
                attitude: state(&sc, 0).attitude(),
            },
            &ReferencePoint {
                position: Vec3::from(reference(&sc, 0).position),
                velocity: Vec3::from(reference(&sc, 0).velocity),
                acceleration: Vec3::from(reference(&sc, 0).acceleration),
                yaw: reference(&sc, 0).yaw,
            },
        );
        assert_eq!(first.thrust.to_bits(), direct.thrust.to_bits());
        assert_eq!(first.attitude, quat_to_array(&direct.attitude));
    }

    #[test]
    fn the_same_inputs_give_bit_identical_commands() {
        let sc = scenario();
        let a = fly(&sc, 2000);
        let b = fly(&sc, 2000);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(as_bytes(x), as_bytes(y));
        }
    }

    #[test]
    fn parameters_come_from_the_scenario_and_the_preset() {
        let sc = scenario();
        let node = ControlNode::new(&sc).expect("valid gains");
        let p = node.params(0).expect("vehicle 0");
        let gains = crate::controllers::smc_gains(&sc).expect("valid gains");
        assert_eq!(p.k1, Vec3::from(gains.c1));
        assert_eq!(p.mass, preset_params(sc.vehicles[0].preset).mass);
        assert_eq!(p.max_tilt, Some(MAX_TILT_DEG.to_radians()));
        assert_eq!(node.params(1), None);

        let text = DEFAULT.replace("mu = 1.0", "mu = 0.0");
        let bad =
            Scenario::from_toml_str(&text, "bad.toml").expect("the scenario layer accepts it");
        match ControlNode::new(&bad) {
            Err(ControlNodeError::Control(ScenarioError::Invalid { field, line, .. })) => {
                assert_eq!(field, "control.mu");
                let expected = text.lines().position(|l| l == "mu = 0.0").map(|i| i + 1);
                assert_eq!(line, expected);
            }
            other => panic!("{other:?}"),
        }
    }
}
