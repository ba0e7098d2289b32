//! `quadrotor`: the rigid body with rotor lag and its onboard attitude controller
//! (thesis ch5), commanded by `AttitudeThrust` (a thrust and attitude setpoint with a
//! body-rate feed-forward). Its parameters are the vehicle's `preset`.

use std::any::Any;

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::msgs::AttitudeThrust;
use aviary_interfaces::scenario::{FieldError, Preset, VehicleConfig};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::vehicles::QUADROTOR;
use schemars::JsonSchema;
use serde::Deserialize;

use super::{command_as, CommandError, Kinematics, ModelStepError, VehicleModel};
use crate::dynamics::{
    linear_acceleration, AttitudeController, AttitudeGains, AttitudeSetpoint, QuadrotorParams,
    QuadrotorState,
};
use crate::scene::{preset_params, yaw_attitude};

/// `[vehicles.model] kind = "quadrotor"`: no parameters of its own (the airframe is
/// the vehicle's `preset`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct QuadrotorConfig {}

impl QuadrotorConfig {
    /// Nothing to check.
    pub fn check(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// The quadrotor of `cfg`, hovering at its start with its start yaw.
    pub fn build(&self, cfg: &VehicleConfig) -> QuadrotorModel {
        QuadrotorModel::new(cfg)
    }
}

/// A simulated quadrotor.
pub struct QuadrotorModel {
    pub params: QuadrotorParams,
    pub state: QuadrotorState,
    pub controller: AttitudeController,
    pub setpoint: AttitudeSetpoint,
}

impl QuadrotorModel {
    /// Hovering at `cfg.start` with yaw `cfg.start_yaw_deg`; the presets' parameters
    /// are valid (a test checks every preset).
    pub fn new(cfg: &VehicleConfig) -> Self {
        let params = preset_params(cfg.preset);
        let gains = match cfg.preset {
            Preset::Crazyflie => AttitudeGains::crazyflie(),
            Preset::Research1kg => AttitudeGains::research_1kg(),
        };
        let mut state = QuadrotorState::hover_at(Vec3::from(cfg.start), &params);
        state.attitude = yaw_attitude(cfg.start_yaw_deg);
        let hover = AttitudeSetpoint::new(params.mass * params.gravity, state.attitude);
        QuadrotorModel {
            params,
            state,
            controller: AttitudeController::new(gains),
            setpoint: hover,
        }
    }

    /// Checks a command and makes it the flight controller's setpoint.
    pub fn apply_command(&mut self, cmd: &AttitudeThrust) -> Result<(), CommandError> {
        let max = self.params.max_thrust();
        if !cmd.thrust.is_finite() {
            return Err(CommandError::ThrustNotFinite(cmd.thrust));
        }
        if cmd.thrust < 0.0 || cmd.thrust > max * 1.5 {
            return Err(CommandError::ThrustOutOfRange {
                thrust: cmd.thrust,
                max: max * 1.5,
            });
        }
        let [w, x, y, z] = cmd.attitude;
        let norm = (w * w + x * x + y * y + z * z).sqrt();
        if !norm.is_finite() || !(0.9..=1.1).contains(&norm) {
            return Err(CommandError::Attitude(cmd.attitude));
        }
        let rate = Vec3::from(cmd.body_rate);
        if !rate.iter().all(|r| r.is_finite()) || rate.norm() > 50.0 {
            return Err(CommandError::BodyRate(cmd.body_rate));
        }
        let q = Quat::from_quaternion(aviary_interfaces::nalgebra::Quaternion::new(w, x, y, z));
        self.setpoint = AttitudeSetpoint::new(cmd.thrust.min(max), q).with_body_rate(rate);
        Ok(())
    }
}

impl VehicleModel for QuadrotorModel {
    fn kind(&self) -> &'static str {
        QUADROTOR
    }

    fn command_topic(&self) -> TopicKind {
        TopicKind::Command
    }

    fn apply(&mut self, command: &dyn Any) -> Result<(), CommandError> {
        let cmd = command_as::<AttitudeThrust>(command, QUADROTOR)?;
        self.apply_command(cmd)
    }

    /// Onboard attitude control, then RK4 of the rigid body.
    fn step(&mut self, dt: f64) -> Result<(), ModelStepError> {
        let rotors = self
            .controller
            .rotor_commands(&self.params, &self.state, &self.setpoint);
        crate::dynamics::step(&self.params, &mut self.state, &rotors, dt)
            .map_err(|e| ModelStepError(e.to_string()))
    }

    fn kinematics(&self) -> Kinematics {
        let s = &self.state;
        Kinematics {
            position: s.position,
            velocity: s.velocity,
            acceleration: linear_acceleration(&self.params, s),
            attitude: s.attitude,
            angular_velocity: s.angular_velocity,
            rotor_speeds: s.rotor_speeds,
        }
    }

    fn position(&self) -> Vec3 {
        self.state.position
    }

    fn radius(&self) -> f64 {
        self.params.radius
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::scenario::{CameraConfig, KindTable};

    fn cfg(preset: Preset) -> VehicleConfig {
        VehicleConfig {
            name: "uav0".into(),
            model: KindTable::of(QUADROTOR),
            sensors: vec![],
            preset,
            start: [0.0, 0.0, 2.0],
            start_yaw_deg: 90.0,
            goal: [0.0, 8.0, 2.0],
            i_t: None,
            camera: CameraConfig::default(),
        }
    }

    #[test]
    fn every_preset_is_valid() {
        for p in [Preset::Crazyflie, Preset::Research1kg] {
            preset_params(p).validate().expect("preset");
        }
    }

    #[test]
    fn bad_commands_are_rejected_and_leave_the_setpoint() {
        let mut v = QuadrotorModel::new(&cfg(Preset::Research1kg));
        let before = v.setpoint;
        let mut cmd = AttitudeThrust {
            thrust: f64::NAN,
            attitude: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        assert!(matches!(
            v.apply(&cmd),
            Err(CommandError::ThrustNotFinite(_))
        ));
        cmd.thrust = -1.0;
        assert!(matches!(
            v.apply(&cmd),
            Err(CommandError::ThrustOutOfRange { .. })
        ));
        cmd.thrust = 9.81;
        cmd.attitude = [0.0; 4];
        assert!(matches!(v.apply(&cmd), Err(CommandError::Attitude(_))));
        cmd.attitude = [1.0, 0.0, 0.0, 0.0];
        cmd.body_rate = [f64::INFINITY, 0.0, 0.0];
        assert!(matches!(v.apply(&cmd), Err(CommandError::BodyRate(_))));
        assert_eq!(v.setpoint.thrust, before.thrust);
        assert!(matches!(
            v.apply(&1.0_f64),
            Err(CommandError::WrongType { .. })
        ));
        cmd.body_rate = [0.0; 3];
        v.apply(&cmd).expect("valid command");
        assert_eq!(v.setpoint.thrust, 9.81);
    }

    #[test]
    fn hover_setpoint_holds_position() {
        let mut v = QuadrotorModel::new(&cfg(Preset::Research1kg));
        for _ in 0..2000 {
            v.step(0.001).expect("step");
        }
        assert!((v.position() - Vec3::new(0.0, 0.0, 2.0)).norm() < 1e-6);
    }
}
