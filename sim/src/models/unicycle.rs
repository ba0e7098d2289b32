//! `unicycle`: the planar vehicle of thesis ch3 (eqs. `equ:ch3:model`,
//! `equ:ch3:constraints`) at the fixed altitude of its start, commanded by
//! `PlanarSteering` `(V, u)`, held over each step and integrated exactly.

use std::any::Any;

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::PlanarSteering;
use aviary_interfaces::scenario::{FieldError, VehicleConfig};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::vehicles::UNICYCLE;
use schemars::JsonSchema;
use serde::Deserialize;

use super::{command_as, positive, CommandError, Kinematics, ModelStepError, VehicleModel};
use crate::dynamics::unicycle::{
    check_input, step, wrap_angle, UnicycleInput, UnicycleLimits, UnicycleState,
};
use crate::scene::yaw_attitude;

/// `[vehicles.model] kind = "unicycle"`. The altitude `L` is the start's z and the
/// initial heading `θ(0)` the vehicle's `start_yaw_deg`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct UnicycleConfig {
    /// `V_max` [m/s], in (0, 100]. Default 1 (thesis ch3 simulations).
    pub v_max: f64,
    /// `u_max` [rad/s], in (0, 100]. Default 1.5 (thesis ch3 simulations).
    pub u_max: f64,
    /// Radius of the collision disc/sphere [m], in (0, 10]. Default 0.1.
    pub radius: f64,
}

impl Default for UnicycleConfig {
    fn default() -> Self {
        let l = UnicycleLimits::default();
        Self {
            v_max: l.v_max,
            u_max: l.u_max,
            radius: 0.1,
        }
    }
}

impl UnicycleConfig {
    /// Every field in range; the error names the first bad one.
    pub fn check(&self) -> Result<(), FieldError> {
        positive("v_max", self.v_max, 100.0)?;
        positive("u_max", self.u_max, 100.0)?;
        positive("radius", self.radius, 10.0)
    }

    /// The vehicle of `cfg` at its start, at rest.
    pub fn build(&self, cfg: &VehicleConfig) -> UnicycleModel {
        UnicycleModel {
            limits: UnicycleLimits {
                v_max: self.v_max,
                u_max: self.u_max,
            },
            radius: self.radius,
            state: UnicycleState {
                x: cfg.start[0],
                y: cfg.start[1],
                theta: wrap_angle(cfg.start_yaw_deg.to_radians()),
                altitude: cfg.start[2],
            },
            input: UnicycleInput {
                speed: 0.0,
                turn_rate: 0.0,
            },
        }
    }
}

/// A simulated unicycle.
pub struct UnicycleModel {
    pub limits: UnicycleLimits,
    pub radius: f64,
    pub state: UnicycleState,
    pub input: UnicycleInput,
}

impl VehicleModel for UnicycleModel {
    fn kind(&self) -> &'static str {
        UNICYCLE
    }

    fn command_topic(&self) -> TopicKind {
        TopicKind::PlanarSteering
    }

    fn apply(&mut self, command: &dyn Any) -> Result<(), CommandError> {
        let cmd = command_as::<PlanarSteering>(command, UNICYCLE)?;
        let input = UnicycleInput {
            speed: cmd.speed,
            turn_rate: cmd.turn_rate,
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
        let (v, u) = (self.input.speed, self.input.turn_rate);
        let (s, c) = self.state.theta.sin_cos();
        Kinematics {
            position: self.state.position(),
            velocity: Vec3::new(c, s, 0.0) * v,
            acceleration: Vec3::new(-s, c, 0.0) * (v * u),
            attitude: yaw_attitude(self.state.theta.to_degrees()),
            angular_velocity: Vec3::new(0.0, 0.0, u),
            rotor_speeds: [0.0; 4],
        }
    }

    fn position(&self) -> Vec3 {
        self.state.position()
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
    fn turns_on_a_circle_at_its_altitude_and_refuses_bad_input() {
        let cfg = VehicleConfig {
            name: "u".into(),
            model: KindTable::of(UNICYCLE),
            sensors: vec![],
            preset: Preset::Research1kg,
            start: [1.0, 2.0, 3.0],
            start_yaw_deg: 90.0,
            goal: [0.0, 0.0, 3.0],
            i_t: None,
            camera: CameraConfig::default(),
        };
        let mut m = UnicycleConfig::default().build(&cfg);
        let cmd = PlanarSteering {
            header: Header::new(0, 0, 0, 0),
            speed: 1.0,
            turn_rate: 1.0,
        };
        m.apply(&cmd).expect("valid");
        let k = m.kinematics();
        assert!((k.attitude * Vec3::x() - Vec3::y()).norm() < 1e-12);
        for _ in 0..628 {
            m.step(0.01).expect("step");
        }
        // Radius V/u = 1 around (0, 2): after ≈ 2π s near the start, altitude kept.
        assert!((m.position() - Vec3::new(1.0, 2.0, 3.0)).norm() < 0.01);
        let bad = PlanarSteering {
            turn_rate: 2.0,
            ..cmd
        };
        let e = m.apply(&bad).expect_err("over u_max").to_string();
        assert!(e.contains("turn_rate"), "{e}");
        assert_eq!(m.input.turn_rate, 1.0);
    }
}
