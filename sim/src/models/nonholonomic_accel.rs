//! `nonholonomic_accel`: the second-order nonholonomic vehicle of thesis ch8 (eq.
//! `equ:ch8:model`), `q̇ = v r(Θ)`, `Θ̇ = Ω`, `v̇ = a`, `Ω̇ = α`, commanded by
//! `AccelerationCommand` `τ = [a, α]` on `swarm/acceleration`; `dims = 3` (default,
//! `Θ = [θ, ψ]`) or `dims = 2` (planar, `Θ = [ψ]` at the start's altitude).
//!
//! Conventions (verified against the thesis's `m = 3` orientation vector
//! `r = [cos θ cos ψ, cos θ sin ψ, sin θ]`): `θ` is the flight-path angle, positive
//! climbing (z up, ENU), `ψ` the heading from +x counter-clockwise; `Θ` is unwrapped.
//! The body frame is `Rz(ψ) Ry(−θ)`: body x along `r(Θ)`, body y level to the left.
//! The held `τ` is integrated exactly in `v`, `Θ`, `Ω` and by RK4 in `q`
//! ([`crate::dynamics::nonholonomic_accel`]).

use std::any::Any;

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::AccelerationCommand;
use aviary_interfaces::scenario::{FieldError, VehicleConfig};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::vehicles::NONHOLONOMIC_ACCEL;
use schemars::JsonSchema;
use serde::Deserialize;

use super::{
    command_as, positive, AgentCoordinates, CommandError, Kinematics, ModelStepError, VehicleModel,
};
use crate::dynamics::nonholonomic_accel::{
    attitude, body_rates, check_input, rates_of, step, Dims, NonholonomicAccelInput,
    NonholonomicAccelLimits, NonholonomicAccelState,
};

/// Largest accepted `a_max` [m/s²]: ≈ 100 g, far beyond any UAV.
const A_MAX_LIMIT: f64 = 1000.0;
/// Largest accepted `alpha_max` [rad/s²].
const ALPHA_MAX_LIMIT: f64 = 1000.0;
/// Largest accepted `|speed|` [m/s] at the start.
const SPEED_LIMIT: f64 = 100.0;

/// `[vehicles.model] kind = "nonholonomic_accel"` (or `[swarm.model]`). The initial
/// heading `ψ(0)` is the vehicle's `start_yaw_deg`; `Ω(0) = 0`; in the planar variant
/// the altitude is the start's z.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct NonholonomicAccelConfig {
    /// `m`, the workspace dimension: 3 (default; the thesis's ch8 simulations are all
    /// `m = 3`) or 2 (planar: `Θ = [ψ]`, `α_θ` must be 0).
    pub dims: u32,
    /// `a_max` [m/s²]: bound on `|a|`, in (0, 1000]. Default 20: the thesis's law is
    /// bounded by `|a| ≤ Σ k_ij + k_G + k_O + k_v` (remark after eq.
    /// `equ:ch8:control`), ≈ 5.8 m/s² for its n = 4 parameters; 20 leaves room for a
    /// dense lattice's larger `Σ k_ij` while still refusing a runaway command.
    pub a_max: f64,
    /// `α_max` [rad/s²]: bound on `‖α‖`, in (0, 1000]. Default 50: the thesis bounds
    /// `‖α‖ ≤ ‖Θ̈_f‖ + (λmax K₁ + λmax K₂) √m` (≈ 4–8 rad/s² for its gains, plus
    /// `‖Θ̈_f‖`, which is large when the desired direction turns fast); 50 refuses
    /// only commands no vehicle could follow.
    pub alpha_max: f64,
    /// Radius of the collision sphere [m], in (0, 10]. Default 0.25: the thesis's
    /// vehicle is a point with a safety margin `d_s = 1 m`; 0.25 m is a small UAV's
    /// half-span, well inside `d_s / 2`, so the law's safety margin is what separates
    /// the agents, not a collision.
    pub radius: f64,
    /// Initial signed speed `v(0)` [m/s], in [−100, 100]. Default 0 (at rest, as the
    /// thesis's runs start).
    pub speed: f64,
    /// Initial flight-path angle `θ(0)` [deg], in [−90, 90]; must be 0 when
    /// `dims = 2`. Default 0 (level).
    pub theta_deg: f64,
}

impl Default for NonholonomicAccelConfig {
    fn default() -> Self {
        Self {
            dims: 3,
            a_max: 20.0,
            alpha_max: 50.0,
            radius: 0.25,
            speed: 0.0,
            theta_deg: 0.0,
        }
    }
}

impl NonholonomicAccelConfig {
    /// Every field in range; the error names the first bad one.
    pub fn check(&self) -> Result<(), FieldError> {
        if !matches!(self.dims, 2 | 3) {
            return Err(FieldError::new(
                "dims",
                format!("{} must be 2 or 3", self.dims),
            ));
        }
        positive("a_max", self.a_max, A_MAX_LIMIT)?;
        positive("alpha_max", self.alpha_max, ALPHA_MAX_LIMIT)?;
        positive("radius", self.radius, 10.0)?;
        if !(self.speed.is_finite() && self.speed.abs() <= SPEED_LIMIT) {
            return Err(FieldError::new(
                "speed",
                format!(
                    "{} must be finite and in [-{SPEED_LIMIT}, {SPEED_LIMIT}]",
                    self.speed
                ),
            ));
        }
        if !(self.theta_deg.is_finite() && self.theta_deg.abs() <= 90.0) {
            return Err(FieldError::new(
                "theta_deg",
                format!("{} must be finite and in [-90, 90]", self.theta_deg),
            ));
        }
        if self.dims == 2 && self.theta_deg != 0.0 {
            return Err(FieldError::new(
                "theta_deg",
                format!("{} must be 0 when dims = 2 (planar)", self.theta_deg),
            ));
        }
        Ok(())
    }

    /// The variant of [`NonholonomicAccelConfig::dims`] (3 unless it is 2).
    pub fn dims(&self) -> Dims {
        if self.dims == 2 {
            Dims::Planar
        } else {
            Dims::Spatial
        }
    }

    /// The vehicle of `cfg` at its start: `q(0)` its start, `v(0) = speed`,
    /// `Θ(0) = [theta_deg, start_yaw_deg]`, `Ω(0) = 0`, holding `τ = 0` until the first
    /// command.
    pub fn build(&self, cfg: &VehicleConfig) -> NonholonomicAccelModel {
        let dims = self.dims();
        let theta = match dims {
            Dims::Planar => 0.0,
            Dims::Spatial => self.theta_deg.to_radians(),
        };
        NonholonomicAccelModel {
            limits: NonholonomicAccelLimits {
                a_max: self.a_max,
                alpha_max: self.alpha_max,
                dims,
            },
            radius: self.radius,
            state: NonholonomicAccelState {
                position: Vec3::from(cfg.start),
                speed: self.speed,
                angles: [theta, cfg.start_yaw_deg.to_radians()],
                rates: [0.0; 2],
            },
            input: NonholonomicAccelInput {
                acceleration: 0.0,
                angular_acceleration: [0.0; 2],
            },
        }
    }
}

/// A simulated `nonholonomic_accel` vehicle.
pub struct NonholonomicAccelModel {
    pub limits: NonholonomicAccelLimits,
    pub radius: f64,
    pub state: NonholonomicAccelState,
    /// The held `τ`.
    pub input: NonholonomicAccelInput,
}

impl VehicleModel for NonholonomicAccelModel {
    fn kind(&self) -> &'static str {
        NONHOLONOMIC_ACCEL
    }

    fn command_topic(&self) -> TopicKind {
        TopicKind::Acceleration
    }

    fn apply(&mut self, command: &dyn Any) -> Result<(), CommandError> {
        let cmd = command_as::<AccelerationCommand>(command, NONHOLONOMIC_ACCEL)?;
        let input = NonholonomicAccelInput {
            acceleration: cmd.acceleration,
            angular_acceleration: cmd.angular_acceleration,
        };
        check_input(&self.limits, &input).map_err(|e| CommandError::Input(e.to_string()))?;
        self.input = input;
        Ok(())
    }

    fn step(&mut self, dt: f64) -> Result<(), ModelStepError> {
        step(&self.limits, &mut self.state, &self.input, dt)
            .map_err(|e| ModelStepError(e.to_string()))
    }

    fn kinematics(&self) -> Kinematics {
        let s = &self.state;
        let (velocity, acceleration) = rates_of(s, &self.input);
        Kinematics {
            position: s.position,
            velocity,
            acceleration,
            attitude: attitude(s.angles),
            angular_velocity: body_rates(s.angles, s.rates),
            rotor_speeds: [0.0; 4],
        }
    }

    fn agent_coordinates(&self) -> AgentCoordinates {
        AgentCoordinates {
            speed: self.state.speed,
            angles: self.state.angles,
            angle_rates: self.state.rates,
        }
    }

    fn position(&self) -> Vec3 {
        self.state.position
    }

    fn is_finite(&self) -> bool {
        // Kinematics are finite iff the state is (r(Θ) is bounded): no trigonometry.
        let s = &self.state;
        s.position.iter().all(|x| x.is_finite())
            && s.speed.is_finite()
            && s.angles.iter().chain(&s.rates).all(|x| x.is_finite())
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
    use aviary_interfaces::scenario::{CameraConfig, KindTable, Preset, Scenario, ScenarioError};

    fn vehicle() -> VehicleConfig {
        VehicleConfig {
            name: "agent0".into(),
            model: KindTable::of(NONHOLONOMIC_ACCEL),
            sensors: vec![],
            preset: Preset::Research1kg,
            start: [1.0, 2.0, 3.0],
            start_yaw_deg: 90.0,
            goal: [50.0, 50.0, 80.0],
            i_t: None,
            camera: CameraConfig::default(),
        }
    }

    fn tau(a: f64, alpha: [f64; 2]) -> AccelerationCommand {
        AccelerationCommand {
            vehicle: 0,
            pad: 0,
            acceleration: a,
            angular_acceleration: alpha,
        }
    }

    fn planar() -> NonholonomicAccelConfig {
        NonholonomicAccelConfig {
            dims: 2,
            ..Default::default()
        }
    }

    #[test]
    fn starts_at_the_configured_coordinates() {
        let cfg = NonholonomicAccelConfig {
            speed: 2.0,
            theta_deg: 30.0,
            ..Default::default()
        };
        let m = cfg.build(&vehicle());
        let c = m.agent_coordinates();
        assert_eq!(c.speed, 2.0);
        assert!((c.angles[0] - 30f64.to_radians()).abs() < 1e-15);
        assert!((c.angles[1] - 90f64.to_radians()).abs() < 1e-15);
        assert_eq!(c.angle_rates, [0.0; 2]);
        let k = m.kinematics();
        let r = Vec3::new(0.0, 30f64.to_radians().cos(), 0.5);
        assert!((k.velocity - r * 2.0).norm() < 1e-15);
        assert!((k.attitude * Vec3::x() - r).norm() < 1e-15);
        assert_eq!(k.position, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(k.rotor_speeds, [0.0; 4]);
        assert!(k.is_finite());
        assert_eq!(m.command_topic(), TopicKind::Acceleration);
        assert_eq!(m.kind(), NONHOLONOMIC_ACCEL);
    }

    #[test]
    fn a_held_command_accelerates_and_turns() {
        let mut m = NonholonomicAccelConfig::default().build(&vehicle());
        m.apply(&tau(1.0, [0.0, 0.5])).expect("valid");
        for _ in 0..100 {
            m.step(0.01).expect("step");
        }
        let c = m.agent_coordinates();
        assert!((c.speed - 1.0).abs() < 1e-12);
        assert!((c.angle_rates[1] - 0.5).abs() < 1e-12);
        assert!((c.angles[1] - (90f64.to_radians() + 0.25)).abs() < 1e-12);
        // The default coordinates from the kinematics agree with the exact ones here
        // (forward speed, |θ| < π/2), except the rates.
        let k = m.kinematics();
        let x = k.attitude * Vec3::x();
        assert!((k.velocity.norm() - c.speed).abs() < 1e-12);
        assert!((x.y.atan2(x.x) - c.angles[1]).abs() < 1e-12);
    }

    #[test]
    fn refused_commands_leave_the_previous_input() {
        let mut m = NonholonomicAccelConfig::default().build(&vehicle());
        let good = tau(2.0, [0.1, -0.2]);
        m.apply(&good).expect("valid");
        let held = m.input;
        for (cmd, field) in [
            (tau(f64::NAN, [0.0; 2]), "acceleration"),
            (tau(20.5, [0.0; 2]), "acceleration"),
            (tau(0.0, [f64::INFINITY, 0.0]), "angular_acceleration"),
            (tau(0.0, [40.0, 40.0]), "angular_acceleration"),
        ] {
            let e = m.apply(&cmd).expect_err("refused");
            assert!(matches!(e, CommandError::Input(_)), "{e:?}");
            assert!(e.to_string().contains(field), "{e}");
            assert_eq!(m.input, held);
        }
        // α_θ ≠ 0 is refused in the planar variant (and accepted in 3D).
        let mut p = planar().build(&vehicle());
        p.apply(&tau(1.0, [0.0, 0.3])).expect("valid");
        let held = p.input;
        let e = p.apply(&tau(1.0, [0.01, 0.3])).expect_err("refused");
        assert!(e.to_string().contains("angular_acceleration[0]"), "{e}");
        assert_eq!(p.input, held);
        m.apply(&tau(1.0, [0.01, 0.3])).expect("3D accepts α_θ");
        // A command of another model's type is a wiring error.
        assert!(matches!(
            m.apply(&3.0_f64),
            Err(CommandError::WrongType { .. })
        ));
    }

    #[test]
    fn planar_vehicle_keeps_its_start_altitude() {
        let mut p = planar().build(&vehicle());
        p.apply(&tau(1.5, [0.0, 2.0])).expect("valid");
        for _ in 0..1000 {
            p.step(0.01).expect("step");
            assert_eq!(p.position().z, 3.0);
            assert_eq!(p.kinematics().velocity.z, 0.0);
        }
    }

    #[test]
    fn config_errors_name_the_field() {
        assert_eq!(NonholonomicAccelConfig::default().check(), Ok(()));
        assert_eq!(planar().check(), Ok(()));
        let d = NonholonomicAccelConfig::default;
        for (c, f) in [
            (NonholonomicAccelConfig { dims: 4, ..d() }, "dims"),
            (NonholonomicAccelConfig { a_max: 0.0, ..d() }, "a_max"),
            (
                NonholonomicAccelConfig {
                    a_max: f64::NAN,
                    ..d()
                },
                "a_max",
            ),
            (
                NonholonomicAccelConfig {
                    alpha_max: 2000.0,
                    ..d()
                },
                "alpha_max",
            ),
            (
                NonholonomicAccelConfig {
                    radius: -1.0,
                    ..d()
                },
                "radius",
            ),
            (
                NonholonomicAccelConfig {
                    speed: f64::INFINITY,
                    ..d()
                },
                "speed",
            ),
            (
                NonholonomicAccelConfig {
                    speed: -101.0,
                    ..d()
                },
                "speed",
            ),
            (
                NonholonomicAccelConfig {
                    theta_deg: 91.0,
                    ..d()
                },
                "theta_deg",
            ),
            (
                NonholonomicAccelConfig {
                    theta_deg: 10.0,
                    ..planar()
                },
                "theta_deg",
            ),
        ] {
            assert_eq!(c.check().expect_err("refused").field, f, "{c:?}");
        }
    }

    /// A swarm scenario whose agents' model is `[swarm.model]` with `extra` lines.
    fn swarm_scenario(extra: &str) -> Result<Scenario, ScenarioError> {
        let text = format!(
            r#"
name = "swarm_model"
seed = 3
[sim]
physics_hz = 100.0
duration_s = 10.0
[swarm]
count = 3
start_min = [0.0, 0.0, 4.0]
start_max = [20.0, 20.0, 4.0]
goal = [50.0, 50.0, 4.0]
goal_radius = 10.0
[swarm.model]
kind = "nonholonomic_accel"
{extra}
[consensus]
[strategy]
kind = "flocking"
[success]
goal_tolerance = 10.0
min_clearance = 0.5
max_mission_time_s = 10.0
"#
        );
        Scenario::from_toml_str(&text, "test")
    }

    #[test]
    fn a_swarm_reads_its_agents_model_from_the_swarm_table() {
        let sc = swarm_scenario("dims = 2\na_max = 8.0").expect("valid scenario");
        crate::models::check(&sc).expect("model tables valid");
        for v in 0..sc.vehicles.len() {
            let mut m = crate::models::build(&sc, v).expect("builds");
            assert_eq!(m.kind(), NONHOLONOMIC_ACCEL);
            let m = m
                .as_any_mut()
                .downcast_mut::<NonholonomicAccelModel>()
                .expect("the accel model");
            assert_eq!(m.limits.dims, Dims::Planar);
            assert_eq!(m.limits.a_max, 8.0);
        }
        // A bad field is reported under `swarm.model`.
        let sc = swarm_scenario("alpha_max = -1.0").expect("valid scenario");
        let e = crate::models::check(&sc).expect_err("refused").to_string();
        assert!(e.contains("swarm.model.alpha_max"), "{e}");
        let sc = swarm_scenario("amax = 1.0").expect("valid scenario");
        let e = crate::models::check(&sc).expect_err("refused").to_string();
        assert!(e.contains("amax"), "{e}");
    }
}
