//! `nonholonomic3d`: the 3D kinematic vehicle of thesis ch4 (eq. `equ:ch4:model3D`),
//! `ṡ = V a`, `ȧ = u`, `a·u = 0`, `‖u‖ ≤ ū`, `V ∈ [0, V_max]`, commanded by
//! `SteeringCommand` `(V, u)`.
//!
//! **Hold between commands.** A command `(V, u)` with `u ⟂ a` is a turn at the rate
//! `‖u‖` in the plane spanned by `a` and `u`. It is held as that turn: each physics step
//! integrates it exactly ([`crate::dynamics::nonholonomic3d::step`], a great-circle
//! motion of `a`) and turns `u` with `a` (`û ← −a sin θ + û cos θ`, `θ = ‖u‖ dt`), so
//! `a·u = 0` holds at every step, not only at the frame the command was computed for.
//! With one physics step per planning step (the ch4 scenarios) this is the plain
//! zero-order hold.

use std::any::Any;

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::SteeringCommand;
use aviary_interfaces::scenario::{FieldError, VehicleConfig};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::vehicles::NONHOLONOMIC3D;
use schemars::JsonSchema;
use serde::Deserialize;

use super::{
    command_as, heading_attitude, positive, toward, CommandError, Kinematics, ModelStepError,
    VehicleModel,
};
use crate::dynamics::nonholonomic3d::{
    check_input, step, Nonholonomic3dInput, Nonholonomic3dLimits, Nonholonomic3dState,
};

/// `[vehicles.model] kind = "nonholonomic3d"`.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Nonholonomic3dConfig {
    /// `V_max` [m/s], in (0, 100]. Default 1 (thesis ch4 simulations: `V_max = 1`).
    pub v_max: f64,
    /// `ū` [rad/s]: bound on `‖u‖`, in (0, 100]. Default 1.5 (thesis ch4 simulations).
    pub u_bar: f64,
    /// Radius of the collision sphere [m], in (0, 10]. Default 0.1: the thesis's
    /// vehicle is a point; 0.1 m is a small UAV's half-span, well below `d_safe`.
    pub radius: f64,
    /// Initial heading `a(0)` (any non-zero length; normalised). Absent: towards the
    /// goal (Assumption `assmp:1`: the vehicle starts oriented to `G`).
    pub heading: Option<[f64; 3]>,
}

impl Default for Nonholonomic3dConfig {
    fn default() -> Self {
        Self {
            v_max: 1.0,
            u_bar: 1.5,
            radius: 0.1,
            heading: None,
        }
    }
}

impl Nonholonomic3dConfig {
    /// Every field in range; the error names the first bad one.
    pub fn check(&self) -> Result<(), FieldError> {
        positive("v_max", self.v_max, 100.0)?;
        positive("u_bar", self.u_bar, 100.0)?;
        positive("radius", self.radius, 10.0)?;
        if let Some(h) = self.heading {
            let n = Vec3::from(h).norm();
            if !(n.is_finite() && n > 1e-9) {
                return Err(FieldError::new(
                    "heading",
                    format!("{h:?} must be finite and non-zero"),
                ));
            }
        }
        Ok(())
    }

    /// The vehicle of `cfg` at its start, heading per [`Nonholonomic3dConfig::heading`],
    /// at rest (`V = 0`, `u = 0`) until the first command.
    pub fn build(&self, cfg: &VehicleConfig) -> Nonholonomic3dModel {
        let heading = self
            .heading
            .and_then(|h| Vec3::from(h).try_normalize(1e-9))
            .unwrap_or_else(|| toward(cfg.start, cfg.goal, cfg.start_yaw_deg));
        Nonholonomic3dModel {
            limits: Nonholonomic3dLimits {
                v_max: self.v_max,
                u_bar: self.u_bar,
            },
            radius: self.radius,
            state: Nonholonomic3dState {
                position: Vec3::from(cfg.start),
                heading,
            },
            input: Nonholonomic3dInput {
                speed: 0.0,
                turn_rate: Vec3::zeros(),
            },
        }
    }
}

/// A simulated `nonholonomic3d` vehicle.
pub struct Nonholonomic3dModel {
    pub limits: Nonholonomic3dLimits,
    pub radius: f64,
    pub state: Nonholonomic3dState,
    /// The held input; `turn_rate` ⟂ the current heading.
    pub input: Nonholonomic3dInput,
}

impl VehicleModel for Nonholonomic3dModel {
    fn kind(&self) -> &'static str {
        NONHOLONOMIC3D
    }

    fn command_topic(&self) -> TopicKind {
        TopicKind::Steering
    }

    fn apply(&mut self, command: &dyn Any) -> Result<(), CommandError> {
        let cmd = command_as::<SteeringCommand>(command, NONHOLONOMIC3D)?;
        let input = Nonholonomic3dInput {
            speed: cmd.speed,
            turn_rate: Vec3::from(cmd.turn_rate),
        };
        check_input(&self.limits, &self.state, &input)
            .map_err(|e| CommandError::Input(e.to_string()))?;
        self.input = input;
        Ok(())
    }

    fn step(&mut self, dt: f64) -> Result<(), ModelStepError> {
        let a0 = self.state.heading;
        step(&self.limits, &mut self.state, &self.input, dt)
            .map_err(|e| ModelStepError(e.to_string()))?;
        // Turn the held u with a (module doc).
        let u = self.input.turn_rate;
        let rate = u.norm();
        if rate > 0.0 {
            let theta = rate * dt;
            let u_hat = u / rate;
            let turned = u_hat * theta.cos() - a0 * theta.sin();
            let a = self.state.heading;
            let perp = (turned - a * a.dot(&turned))
                .try_normalize(0.0)
                .unwrap_or_else(Vec3::zeros);
            self.input.turn_rate = perp * rate;
        }
        Ok(())
    }

    fn kinematics(&self) -> Kinematics {
        let a = self.state.heading;
        let (v, u) = (self.input.speed, self.input.turn_rate);
        let attitude = heading_attitude(&a);
        Kinematics {
            position: self.state.position,
            velocity: a * v,
            acceleration: u * v,
            attitude,
            angular_velocity: attitude.inverse() * a.cross(&u),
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

    fn vehicle() -> VehicleConfig {
        VehicleConfig {
            name: "uav0".into(),
            model: KindTable::of(NONHOLONOMIC3D),
            sensors: vec![],
            preset: Preset::Research1kg,
            start: [5.0, 12.0, 2.0],
            start_yaw_deg: 0.0,
            goal: [5.0, -6.0, 1.0],
            i_t: None,
            camera: CameraConfig::default(),
        }
    }

    fn steer(speed: f64, u: Vec3) -> SteeringCommand {
        SteeringCommand {
            header: Header::new(0, 0, 0, 0),
            speed,
            turn_rate: u.into(),
        }
    }

    #[test]
    fn starts_towards_the_goal_at_rest() {
        let m = Nonholonomic3dConfig::default().build(&vehicle());
        let k = m.kinematics();
        assert!((k.attitude * Vec3::x() - Vec3::new(0.0, -18.0, -1.0).normalize()).norm() < 1e-12);
        assert_eq!(k.velocity, Vec3::zeros());
    }

    #[test]
    fn a_held_turn_keeps_a_perpendicular_to_u_and_a_unit() {
        let mut m = Nonholonomic3dConfig::default().build(&vehicle());
        let a = m.state.heading;
        let u = (Vec3::z() - a * a.z).normalize() * 1.5;
        m.apply(&steer(1.0, u)).expect("valid");
        for _ in 0..1000 {
            m.step(0.01).expect("step");
            let (a, u) = (m.state.heading, m.input.turn_rate);
            assert!(a.dot(&u).abs() < 1e-12);
            assert!((a.norm() - 1.0).abs() < 1e-12);
            assert!((u.norm() - 1.5).abs() < 1e-9);
        }
        // A circle of radius V/ū: after 2π/ū s back at the start.
        let mut m = Nonholonomic3dConfig::default().build(&vehicle());
        let s0 = m.state.position;
        m.apply(&steer(1.0, u)).expect("valid");
        let n = 1000;
        let dt = std::f64::consts::TAU / 1.5 / n as f64;
        for _ in 0..n {
            m.step(dt).expect("step");
        }
        assert!((m.state.position - s0).norm() < 1e-9);
    }

    #[test]
    fn bad_commands_are_refused_naming_the_field() {
        let mut m = Nonholonomic3dConfig::default().build(&vehicle());
        let a = m.state.heading;
        for (cmd, field) in [
            (steer(f64::NAN, Vec3::zeros()), "speed"),
            (steer(1.5, Vec3::zeros()), "speed"),
            (steer(1.0, a * 0.1), "heading"),
            (steer(1.0, Vec3::new(f64::INFINITY, 0.0, 0.0)), "turn_rate"),
        ] {
            let e = m.apply(&cmd).expect_err("refused").to_string();
            assert!(e.contains(field) || e.contains("a·u"), "{e}");
        }
        assert_eq!(m.input.speed, 0.0);
    }

    #[test]
    fn config_errors_name_the_field() {
        for (c, f) in [
            (
                Nonholonomic3dConfig {
                    u_bar: 0.0,
                    ..Default::default()
                },
                "u_bar",
            ),
            (
                Nonholonomic3dConfig {
                    v_max: f64::NAN,
                    ..Default::default()
                },
                "v_max",
            ),
            (
                Nonholonomic3dConfig {
                    heading: Some([0.0; 3]),
                    ..Default::default()
                },
                "heading",
            ),
        ] {
            assert_eq!(c.check().expect_err("refused").field, f);
        }
    }
}
