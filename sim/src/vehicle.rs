//! One simulated vehicle: rigid body + onboard attitude controller + depth camera, and
//! the checks on what it is commanded (a bad command is rejected, never flown).

use aviary_interfaces::math::{Pose, Quat, Vec3};
use aviary_interfaces::msgs::{
    quat_to_array, AttitudeThrust, Header, State, STATUS_COLLIDING, STATUS_GOAL_REACHED,
};
use aviary_interfaces::scenario::{Preset, VehicleConfig};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::dynamics::{
    linear_acceleration, AttitudeController, AttitudeGains, AttitudeSetpoint, QuadrotorParams,
    QuadrotorState, StepError,
};
use crate::scene::{camera_params, preset_params, yaw_attitude};
use crate::world::{DepthCamera, DepthCameraError, World};

/// A vehicle could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VehicleError {
    #[error("vehicle `{name}`: camera: {source}")]
    Camera {
        name: String,
        source: DepthCameraError,
    },
    #[error("vehicle `{name}`: parameters: {source}")]
    Params {
        name: String,
        source: crate::dynamics::ParamsError,
    },
}

/// A command that was refused (the previous setpoint stays in force).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CommandError {
    #[error("thrust {0} N is not finite")]
    ThrustNotFinite(f64),
    #[error("thrust {thrust} N is outside [0, {max}] N")]
    ThrustOutOfRange { thrust: f64, max: f64 },
    #[error("attitude quaternion {0:?} is not a finite unit quaternion")]
    Attitude([f64; 4]),
    #[error("body-rate feed-forward {0:?} rad/s is not finite or above 50 rad/s")]
    BodyRate([f64; 3]),
}

/// A simulated quadrotor.
pub struct SimVehicle {
    pub index: u32,
    pub name: String,
    pub params: QuadrotorParams,
    pub state: QuadrotorState,
    pub controller: AttitudeController,
    pub setpoint: AttitudeSetpoint,
    pub camera: DepthCamera,
    pub goal: Vec3,
    pub rng: Pcg64,
    /// Currently touching an obstacle.
    pub colliding: bool,
    /// Frame at which the goal was first reached.
    pub goal_reached_at: Option<u64>,
    /// Latest clearance (centre to nearest obstacle surface) [m].
    pub clearance: f64,
}

impl SimVehicle {
    /// A vehicle hovering at its start, seeded from the scenario seed and its index.
    pub fn new(index: u32, cfg: &VehicleConfig, seed: u64) -> Result<Self, VehicleError> {
        let params = preset_params(cfg.preset);
        params.validate().map_err(|source| VehicleError::Params {
            name: cfg.name.clone(),
            source,
        })?;
        let gains = match cfg.preset {
            Preset::Crazyflie => AttitudeGains::crazyflie(),
            Preset::Research1kg => AttitudeGains::research_1kg(),
        };
        let mut state = QuadrotorState::hover_at(Vec3::from(cfg.start), &params);
        state.attitude = yaw_attitude(cfg.start_yaw_deg);
        let camera = DepthCamera::new(camera_params(&cfg.camera)).map_err(|source| {
            VehicleError::Camera {
                name: cfg.name.clone(),
                source,
            }
        })?;
        let hover = AttitudeSetpoint::new(params.mass * params.gravity, state.attitude);
        Ok(SimVehicle {
            index,
            name: cfg.name.clone(),
            params,
            state,
            controller: AttitudeController::new(gains),
            setpoint: hover,
            camera,
            goal: Vec3::from(cfg.goal),
            // Distinct, reproducible stream per vehicle.
            rng: Pcg64::seed_from_u64(
                seed ^ (u64::from(index) + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            ),
            colliding: false,
            goal_reached_at: None,
            clearance: f64::INFINITY,
        })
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
        let q = Quat::from_quaternion(nalgebra_quat(w, x, y, z));
        self.setpoint = AttitudeSetpoint::new(cmd.thrust.min(max), q).with_body_rate(rate);
        Ok(())
    }

    /// One physics step: onboard attitude control, then RK4 of the rigid body.
    pub fn step(&mut self, dt: f64) -> Result<(), StepError> {
        let rotors = self
            .controller
            .rotor_commands(&self.params, &self.state, &self.setpoint);
        crate::dynamics::step(&self.params, &mut self.state, &rotors, dt)
    }

    /// Body (= sensor) pose, body → world.
    pub fn pose(&self) -> Pose {
        Pose::from_parts(self.state.position.into(), self.state.attitude)
    }

    /// Depth image of the world from the vehicle's camera (sensor frame points).
    pub fn capture(&mut self, world: &World, out: &mut Vec<[f32; 3]>) {
        let pose = self.pose();
        self.camera.capture(world, &pose, &mut self.rng, out);
    }

    /// Updates clearance and collision state; returns true when a contact starts.
    pub fn update_contact(&mut self, world: &World) -> bool {
        self.clearance = world
            .nearest(self.state.position)
            .map(|n| n.distance)
            .unwrap_or(f64::INFINITY);
        let touching = self.clearance <= self.params.radius;
        let started = touching && !self.colliding;
        self.colliding = touching;
        started
    }

    /// The state message of frame `frame`.
    pub fn state_message(&self, frame: u64, stamp_ns: u64) -> State {
        let s = &self.state;
        let mut status = 0;
        if self.colliding {
            status |= STATUS_COLLIDING;
        }
        if self.goal_reached_at.is_some() {
            status |= STATUS_GOAL_REACHED;
        }
        State {
            header: Header::new(self.index, frame, stamp_ns, 0),
            position: s.position.into(),
            velocity: s.velocity.into(),
            acceleration: linear_acceleration(&self.params, s).into(),
            attitude: quat_to_array(&s.attitude),
            angular_velocity: s.angular_velocity.into(),
            rotor_speeds: s.rotor_speeds,
            clearance: self.clearance,
            status,
            pad: 0,
        }
    }
}

fn nalgebra_quat(w: f64, x: f64, y: f64, z: f64) -> aviary_interfaces::nalgebra::Quaternion<f64> {
    aviary_interfaces::nalgebra::Quaternion::new(w, x, y, z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::scenario::CameraConfig;

    fn cfg() -> VehicleConfig {
        VehicleConfig {
            name: "uav0".into(),
            model: aviary_interfaces::scenario::VehicleModel::Quadrotor,
            preset: Preset::Research1kg,
            start: [0.0, 0.0, 2.0],
            start_yaw_deg: 90.0,
            goal: [0.0, 8.0, 2.0],
            i_t: None,
            camera: CameraConfig::default(),
        }
    }

    #[test]
    fn bad_commands_are_rejected_and_leave_the_setpoint() {
        let mut v = SimVehicle::new(0, &cfg(), 1).expect("vehicle");
        let before = v.setpoint;
        let mut cmd = AttitudeThrust {
            thrust: f64::NAN,
            attitude: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        };
        assert!(matches!(
            v.apply_command(&cmd),
            Err(CommandError::ThrustNotFinite(_))
        ));
        cmd.thrust = -1.0;
        assert!(matches!(
            v.apply_command(&cmd),
            Err(CommandError::ThrustOutOfRange { .. })
        ));
        cmd.thrust = 9.81;
        cmd.attitude = [0.0; 4];
        assert!(matches!(
            v.apply_command(&cmd),
            Err(CommandError::Attitude(_))
        ));
        cmd.attitude = [1.0, 0.0, 0.0, 0.0];
        cmd.body_rate = [f64::INFINITY, 0.0, 0.0];
        assert!(matches!(
            v.apply_command(&cmd),
            Err(CommandError::BodyRate(_))
        ));
        assert_eq!(v.setpoint.thrust, before.thrust);
        cmd.body_rate = [0.0; 3];
        v.apply_command(&cmd).expect("valid command");
        assert_eq!(v.setpoint.thrust, 9.81);
    }

    #[test]
    fn hover_setpoint_holds_position() {
        let mut v = SimVehicle::new(0, &cfg(), 1).expect("vehicle");
        for _ in 0..2000 {
            v.step(0.001).expect("step");
        }
        assert!((v.state.position - Vec3::new(0.0, 0.0, 2.0)).norm() < 1e-6);
    }
}
