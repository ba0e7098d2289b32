//! `integrator`: the single integrator of thesis ch9 (eqs. `equ:ch9model`,
//! `equ:ch9:maxInput`), `ṗ = u`, `‖u‖ ≤ u_max`, commanded by `VelocityCommand`. Its
//! body frame keeps the start yaw (`start_yaw_deg`): a point has no heading.

use std::any::Any;

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::msgs::VelocityCommand;
use aviary_interfaces::scenario::{FieldError, VehicleConfig};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::vehicles::INTEGRATOR;
use schemars::JsonSchema;
use serde::Deserialize;

use super::{command_as, positive, CommandError, Kinematics, ModelStepError, VehicleModel};
use crate::dynamics::integrator::{
    check_input, step, IntegratorInput, IntegratorLimits, IntegratorState,
};
use crate::scene::yaw_attitude;

/// `[vehicles.model] kind = "integrator"`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct IntegratorConfig {
    /// `u_max` [m/s], in (0, 100]. Default 1.
    pub u_max: f64,
    /// Radius of the collision sphere [m], in (0, 10]. Default 0.1.
    pub radius: f64,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self {
            u_max: 1.0,
            radius: 0.1,
        }
    }
}

impl IntegratorConfig {
    /// Every field in range; the error names the first bad one.
    pub fn check(&self) -> Result<(), FieldError> {
        positive("u_max", self.u_max, 100.0)?;
        positive("radius", self.radius, 10.0)
    }

    /// The vehicle of `cfg` at its start, at rest.
    pub fn build(&self, cfg: &VehicleConfig) -> IntegratorModel {
        IntegratorModel {
            limits: IntegratorLimits { u_max: self.u_max },
            radius: self.radius,
            state: IntegratorState {
                position: Vec3::from(cfg.start),
            },
            input: IntegratorInput {
                velocity: Vec3::zeros(),
            },
            attitude: yaw_attitude(cfg.start_yaw_deg),
        }
    }
}

/// A simulated single integrator.
pub struct IntegratorModel {
    pub limits: IntegratorLimits,
    pub radius: f64,
    pub state: IntegratorState,
    pub input: IntegratorInput,
    /// Fixed body frame (start yaw).
    pub attitude: Quat,
}

impl VehicleModel for IntegratorModel {
    fn kind(&self) -> &'static str {
        INTEGRATOR
    }

    fn command_topic(&self) -> TopicKind {
        TopicKind::Velocity
    }

    fn apply(&mut self, command: &dyn Any) -> Result<(), CommandError> {
        let cmd = command_as::<VelocityCommand>(command, INTEGRATOR)?;
        let input = IntegratorInput {
            velocity: Vec3::from(cmd.velocity),
        };
        check_input(&self.limits, &self.state, &input)
            .map_err(|e| CommandError::Input(e.to_string()))?;
        self.input = input;
        Ok(())
    }

    fn step(&mut self, dt: f64) -> Result<(), ModelStepError> {
        step(&self.limits, &mut self.state, &self.input, dt)
            .map_err(|e| ModelStepError(e.to_string()))
    }

    fn kinematics(&self) -> Kinematics {
        Kinematics {
            position: self.state.position,
            velocity: self.input.velocity,
            acceleration: Vec3::zeros(),
            attitude: self.attitude,
            angular_velocity: Vec3::zeros(),
            rotor_speeds: [0.0; 4],
        }
    }

    fn position(&self) -> Vec3 {
        self.state.position
    }

    fn radius(&self) -> f64 {
        self.radius
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::msgs::Header;
    use aviary_interfaces::scenario::{CameraConfig, KindTable, Preset};

    #[test]
    fn moves_at_the_commanded_velocity_and_refuses_too_fast() {
        let cfg = VehicleConfig {
            name: "p".into(),
            model: KindTable::of(INTEGRATOR),
            sensors: vec![],
            preset: Preset::Research1kg,
            start: [0.0, 0.0, 1.0],
            start_yaw_deg: 0.0,
            goal: [1.0, 0.0, 1.0],
            i_t: None,
            camera: CameraConfig::default(),
        };
        let mut m = IntegratorConfig::default().build(&cfg);
        let cmd = VelocityCommand {
            header: Header::new(0, 0, 0, 0),
            velocity: [0.6, 0.8, 0.0],
        };
        m.apply(&cmd).expect("valid");
        for _ in 0..100 {
            m.step(0.01).expect("step");
        }
        assert!((m.position() - Vec3::new(0.6, 0.8, 1.0)).norm() < 1e-12);
        let fast = VelocityCommand {
            velocity: [1.0, 1.0, 0.0],
            ..cmd
        };
        assert!(m.apply(&fast).is_err());
        assert_eq!(m.input.velocity, Vec3::new(0.6, 0.8, 0.0));
    }
}
