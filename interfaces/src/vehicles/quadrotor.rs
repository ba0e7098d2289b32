//! Physical parameters of one quadrotor, with cited presets.

use crate::math::{Vec3, GRAVITY};

/// Physical parameters of an X-configuration quadrotor.
///
/// A plain `Copy` value: the dynamics step and the flight controller read it, nobody
/// mutates it. Build one from a preset and check it with [`QuadrotorParams::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadrotorParams {
    /// Total mass [kg].
    pub mass: f64,
    /// Diagonal of the inertia matrix about the centre of mass, body axes
    /// (x forward, y left, z up) [kg m²].
    pub inertia: Vec3,
    /// Distance from the centre of mass to each rotor axis [m]; rotors sit at ±45° and
    /// ±135° from body x (X configuration).
    pub arm_length: f64,
    /// Rotor thrust coefficient: thrust = `k_thrust` ω² [N/(rad/s)²].
    pub k_thrust: f64,
    /// Rotor drag-torque coefficient: reaction torque = `k_torque` ω² [N m/(rad/s)²].
    pub k_torque: f64,
    /// First-order motor time constant τ_m of ω̇ = (ω_cmd − ω)/τ_m [s].
    pub motor_time_constant: f64,
    /// Lowest rotor speed the motors hold while armed [rad/s].
    pub rotor_speed_min: f64,
    /// Highest rotor speed [rad/s].
    pub rotor_speed_max: f64,
    /// Radius of the sphere enclosing the vehicle, rotors included, for collisions [m].
    pub radius: f64,
    /// Gravitational acceleration g [m/s²] (thesis uses 9.81).
    pub gravity: f64,
}

/// A [`QuadrotorParams`] field that fails [`QuadrotorParams::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// A field that must be finite and strictly positive is not.
    #[error("quadrotor parameter `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// Field name, e.g. `"mass"` or `"inertia.y"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// `rotor_speed_min` is negative, not finite, or not below `rotor_speed_max`.
    #[error("quadrotor parameter `rotor_speed_min` = {min} must be finite, >= 0 and < rotor_speed_max = {max}")]
    RotorSpeedRange {
        /// `rotor_speed_min` [rad/s].
        min: f64,
        /// `rotor_speed_max` [rad/s].
        max: f64,
    },
    /// The rotors at full speed cannot lift the vehicle.
    #[error("quadrotor cannot hover: maximum thrust {max_thrust} N < weight {weight} N (check `rotor_speed_max`, `k_thrust`, `mass`)")]
    CannotHover {
        /// 4 `k_thrust` `rotor_speed_max`² [N].
        max_thrust: f64,
        /// `mass` `gravity` [N].
        weight: f64,
    },
}

impl QuadrotorParams {
    /// A ~1 kg research quadrotor: the AscTec Pelican model of the RotorS simulator
    /// (Furrer, Burri, Achtelik, Siegwart, "RotorS — A Modular Gazebo MAV Simulator
    /// Framework", in *Robot Operating System (ROS): The Complete Reference*, Springer
    /// 2016; parameter file `rotors_description/urdf/pelican.xacro`):
    /// mass 1.0 kg (body; the four 10 g rotor links are neglected),
    /// J = diag(0.01, 0.01, 0.02) kg m², arm 0.21 m,
    /// motor constant 9.9865e-6 N/(rad/s)², moment constant 0.016 m
    /// (k_torque = 0.016 · 9.9865e-6), spin-up time constant 0.0125 s (RotorS spins
    /// down with 0.025 s; one symmetric lag is used here), max 838 rad/s, rotor radius
    /// 0.128 m. RotorS mounts the Pelican's rotors in "+"; here the same numbers drive
    /// an X mixer. Hover ≈ 496 rad/s, thrust-to-weight ≈ 2.9.
    pub fn research_1kg() -> Self {
        let k_thrust = 9.9865e-6;
        Self {
            mass: 1.0,
            inertia: Vec3::new(0.01, 0.01, 0.02),
            arm_length: 0.21,
            k_thrust,
            k_torque: 0.016 * k_thrust,
            motor_time_constant: 0.0125,
            rotor_speed_min: 0.0,
            rotor_speed_max: 838.0,
            // Arm plus rotor radius: 0.21 + 0.128.
            radius: 0.34,
            gravity: GRAVITY,
        }
    }

    /// Crazyflie 2.x nano quadrotor. Inertia and rotor coefficients from the system
    /// identification of J. Förster, "System Identification of the Crazyflie 2.0 Nano
    /// Quadrocopter", ETH Zürich 2015: J = diag(16.571710, 16.655602, 29.261652)e-6
    /// kg m² (off-diagonals dropped), thrust coefficient 1.28192e-8 N/(rad/s)²,
    /// torque-to-thrust ratio 0.005964552 m. Mass 0.027 kg and 92 mm motor-to-motor
    /// diagonal (arm 0.046 m) from the Bitcraze Crazyflie 2.0 datasheet. Motor time
    /// constant 0.0125 s and max speed 2618 rad/s as in CrazyS (Silano et al., "CrazyS:
    /// a software-in-the-loop platform for the Crazyflie 2.0 nano-quadcopter", MED
    /// 2018). Hover ≈ 2273 rad/s, thrust-to-weight ≈ 1.3.
    pub fn crazyflie() -> Self {
        let k_thrust = 1.28192e-8;
        Self {
            mass: 0.027,
            inertia: Vec3::new(16.571710e-6, 16.655602e-6, 29.261652e-6),
            arm_length: 0.046,
            k_thrust,
            k_torque: 0.005964552 * k_thrust,
            motor_time_constant: 0.0125,
            rotor_speed_min: 0.0,
            rotor_speed_max: 2618.0,
            // Arm plus 23 mm propeller radius, rounded up.
            radius: 0.07,
            gravity: GRAVITY,
        }
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let positive = [
            ("mass", self.mass),
            ("inertia.x", self.inertia.x),
            ("inertia.y", self.inertia.y),
            ("inertia.z", self.inertia.z),
            ("arm_length", self.arm_length),
            ("k_thrust", self.k_thrust),
            ("k_torque", self.k_torque),
            ("motor_time_constant", self.motor_time_constant),
            ("rotor_speed_max", self.rotor_speed_max),
            ("radius", self.radius),
            ("gravity", self.gravity),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamsError::NotPositive { field, value });
            }
        }
        let (min, max) = (self.rotor_speed_min, self.rotor_speed_max);
        if !(min.is_finite() && min >= 0.0 && min < max) {
            return Err(ParamsError::RotorSpeedRange { min, max });
        }
        let max_thrust = 4.0 * self.k_thrust * max * max;
        let weight = self.mass * self.gravity;
        if max_thrust <= weight {
            return Err(ParamsError::CannotHover { max_thrust, weight });
        }
        Ok(())
    }

    /// Rotor speed at which four rotors carry the weight [rad/s].
    pub fn hover_rotor_speed(&self) -> f64 {
        (self.mass * self.gravity / (4.0 * self.k_thrust)).sqrt()
    }

    /// Collective thrust with every rotor at `rotor_speed_max` [N].
    pub fn max_thrust(&self) -> f64 {
        4.0 * self.k_thrust * self.rotor_speed_max * self.rotor_speed_max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        assert_eq!(QuadrotorParams::research_1kg().validate(), Ok(()));
        assert_eq!(QuadrotorParams::crazyflie().validate(), Ok(()));
    }

    #[test]
    fn presets_hover_below_max_speed() {
        for p in [
            QuadrotorParams::research_1kg(),
            QuadrotorParams::crazyflie(),
        ] {
            let w = p.hover_rotor_speed();
            assert!(w > p.rotor_speed_min && w < p.rotor_speed_max, "{w}");
            let thrust = 4.0 * p.k_thrust * w * w;
            assert!((thrust - p.mass * p.gravity).abs() < 1e-12);
        }
    }

    fn field_of(err: ParamsError) -> &'static str {
        match err {
            ParamsError::NotPositive { field, .. } => field,
            ParamsError::RotorSpeedRange { .. } => "rotor_speed_min",
            ParamsError::CannotHover { .. } => "rotor_speed_max",
        }
    }

    #[test]
    fn validate_names_the_bad_field() {
        let good = QuadrotorParams::research_1kg();
        let cases: [(&str, QuadrotorParams); 8] = [
            ("mass", QuadrotorParams { mass: 0.0, ..good }),
            (
                "mass",
                QuadrotorParams {
                    mass: f64::NAN,
                    ..good
                },
            ),
            (
                "inertia.y",
                QuadrotorParams {
                    inertia: Vec3::new(0.01, -0.01, 0.02),
                    ..good
                },
            ),
            (
                "k_thrust",
                QuadrotorParams {
                    k_thrust: -1.0,
                    ..good
                },
            ),
            (
                "motor_time_constant",
                QuadrotorParams {
                    motor_time_constant: 0.0,
                    ..good
                },
            ),
            (
                "rotor_speed_min",
                QuadrotorParams {
                    rotor_speed_min: 900.0,
                    ..good
                },
            ),
            (
                "rotor_speed_max",
                QuadrotorParams {
                    rotor_speed_max: 100.0,
                    ..good
                },
            ),
            (
                "radius",
                QuadrotorParams {
                    radius: 0.0,
                    ..good
                },
            ),
        ];
        for (field, params) in cases {
            let err = params.validate().expect_err(field);
            assert!(err.to_string().contains(field), "{err}");
            assert_eq!(field_of(err), field);
        }
    }
}
