//! The planar unicycle of thesis chapter 3 (eqs. `equ:ch3:model`, `equ:ch3:constraints`,
//! `equ:ch3:Rmin`): motion in the plane `z = L`, held at a fixed altitude by a separate
//! loop.
//!
//! ```text
//! ẋ = V cos θ,   ẏ = V sin θ,   θ̇ = u,   V ∈ [0, V_max],   u ∈ [−u_max, u_max]
//! R_min = V / u_max
//! ```
//!
//! [`step`] holds `(V, u)` over the step (zero-order hold) and integrates in closed form,
//! exact for any step length (an arc of radius `V/|u|`, a line for `u = 0`), written as
//! the chord of the arc so that it stays well conditioned at `u → 0`:
//!
//! ```text
//! θ(t) = θ₀ + u t
//! (x, y)(t) = (x, y)₀ + V t sinc(u t/2) (cos(θ₀ + u t/2), sin(θ₀ + u t/2))
//! ```
//!
//! `θ` is returned wrapped into `[−π, π)` (the thesis measures it in `[−π, π]` from +x,
//! counter-clockwise). The input is checked first ([`check_input`]); nothing is clamped.

use aviary_interfaces::math::Vec3;

/// Relative rounding tolerance of the bounds `|u| ≤ u_max` and `V ≤ V_max` (see
/// `nonholonomic3d::BOUND_TOLERANCE`).
pub const BOUND_TOLERANCE: f64 = 1e-12;

/// Input bounds of eq. `equ:ch3:constraints`. A plain `Copy` value; check it with
/// [`UnicycleLimits::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleLimits {
    /// `V_max` [m/s]: largest linear speed, `V ∈ [0, V_max]` (forward motion only). Thesis
    /// ch. 3 simulations: 1 m/s.
    pub v_max: f64,
    /// `u_max` [rad/s]: largest turn rate, `|u| ≤ u_max`. Thesis ch. 3 simulations:
    /// 1.5 rad/s.
    pub u_max: f64,
}

impl Default for UnicycleLimits {
    /// The chapter-3 simulation values: `V_max = 1 m/s`, `u_max = 1.5 rad/s`.
    fn default() -> Self {
        Self {
            v_max: 1.0,
            u_max: 1.5,
        }
    }
}

/// A [`UnicycleLimits`] field that fails [`UnicycleLimits::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UnicycleLimitsError {
    /// A field that must be finite and strictly positive is not.
    #[error("unicycle limit `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// `"v_max"` or `"u_max"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
}

impl UnicycleLimits {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), UnicycleLimitsError> {
        for (field, value) in [("v_max", self.v_max), ("u_max", self.u_max)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(UnicycleLimitsError::NotPositive { field, value });
            }
        }
        Ok(())
    }

    /// `R_min = V_max / u_max` [m] (eq. `equ:ch3:Rmin` at full speed).
    pub fn min_turn_radius(&self) -> f64 {
        self.v_max / self.u_max
    }
}

/// State of the unicycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleState {
    /// `x` [m], world ENU.
    pub x: f64,
    /// `y` [m], world ENU.
    pub y: f64,
    /// `θ` [rad]: heading from +x, counter-clockwise; [`step`] returns it in `[−π, π)`.
    pub theta: f64,
    /// `L` [m]: the fixed altitude `z` of the plane of motion (never changed by [`step`]).
    pub altitude: f64,
}

impl UnicycleState {
    /// `(x, y, L)` [m], world ENU.
    pub fn position(&self) -> Vec3 {
        Vec3::new(self.x, self.y, self.altitude)
    }

    /// `(cos θ, sin θ, 0)` [-]: the unit heading, world ENU.
    pub fn heading(&self) -> Vec3 {
        Vec3::new(self.theta.cos(), self.theta.sin(), 0.0)
    }
}

/// Input of the unicycle, held over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnicycleInput {
    /// `V` [m/s] ∈ [0, V_max].
    pub speed: f64,
    /// `u` [rad/s] ∈ [−u_max, u_max]: turn rate, positive counter-clockwise.
    pub turn_rate: f64,
}

/// Why [`check_input`] refused a state/input pair; `field` names the offending one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UnicycleInputError {
    /// A value is NaN or infinite.
    #[error("unicycle `{field}` is not finite")]
    NotFinite {
        /// `"speed"`, `"turn_rate"`, `"x"`, `"y"`, `"theta"` or `"altitude"`.
        field: &'static str,
    },
    /// An input outside its range.
    #[error("unicycle `{field}` = {value} must be {requirement}")]
    OutOfRange {
        /// `"speed"` or `"turn_rate"`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The violated requirement.
        requirement: &'static str,
    },
}

/// Why [`step`] refused to advance; the state is left untouched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum UnicycleStepError {
    /// `dt` is not finite and ≥ 0.
    #[error("unicycle time step must be finite and >= 0 s, got {dt}")]
    TimeStep {
        /// The rejected step [s].
        dt: f64,
    },
    /// See [`UnicycleInputError`].
    #[error(transparent)]
    Input(#[from] UnicycleInputError),
}

/// Checks `input` against `limits` (eq. `equ:ch3:constraints`) and that `state` is
/// finite. `limits` should have passed [`UnicycleLimits::validate`].
pub fn check_input(
    limits: &UnicycleLimits,
    state: &UnicycleState,
    input: &UnicycleInput,
) -> Result<(), UnicycleInputError> {
    use UnicycleInputError::{NotFinite, OutOfRange};
    for (field, value) in [
        ("x", state.x),
        ("y", state.y),
        ("theta", state.theta),
        ("altitude", state.altitude),
        ("speed", input.speed),
        ("turn_rate", input.turn_rate),
    ] {
        if !value.is_finite() {
            return Err(NotFinite { field });
        }
    }
    if !(input.speed >= 0.0 && input.speed <= limits.v_max * (1.0 + BOUND_TOLERANCE)) {
        return Err(OutOfRange {
            field: "speed",
            value: input.speed,
            requirement: "in [0, V_max]",
        });
    }
    if input.turn_rate.abs() > limits.u_max * (1.0 + BOUND_TOLERANCE) {
        return Err(OutOfRange {
            field: "turn_rate",
            value: input.turn_rate,
            requirement: "in [-u_max, u_max]",
        });
    }
    Ok(())
}

/// `θ` wrapped into `[−π, π)` [rad].
pub fn wrap_angle(theta: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (theta + PI).rem_euclid(TAU) - PI
}

/// `sin x / x`, 1 at 0.
fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        x.sin() / x
    }
}

/// The closed-form flow over `dt` [s] (module doc).
fn flow(state: &UnicycleState, input: &UnicycleInput, dt: f64) -> UnicycleState {
    let half = 0.5 * input.turn_rate * dt;
    let chord = input.speed * dt * sinc(half);
    let mid = state.theta + half;
    UnicycleState {
        x: state.x + chord * mid.cos(),
        y: state.y + chord * mid.sin(),
        theta: wrap_angle(state.theta + input.turn_rate * dt),
        altitude: state.altitude,
    }
}

/// Advances `state` by `dt` [s] (≥ 0) with `input` held over the step: the exact flow of
/// the module doc after [`check_input`]. Same inputs, same output bit for bit.
pub fn step(
    limits: &UnicycleLimits,
    state: &mut UnicycleState,
    input: &UnicycleInput,
    dt: f64,
) -> Result<(), UnicycleStepError> {
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(UnicycleStepError::TimeStep { dt });
    }
    check_input(limits, state, input)?;
    *state = flow(state, input, dt);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::rk4::rk4_step;
    use aviary_interfaces::math::nalgebra::Vector3;
    use std::f64::consts::PI;

    const LIMITS: UnicycleLimits = UnicycleLimits {
        v_max: 1.0,
        u_max: 1.5,
    };

    fn start() -> UnicycleState {
        UnicycleState {
            x: 1.0,
            y: -2.0,
            theta: 3.0,
            altitude: 2.5,
        }
    }

    #[test]
    fn limits_errors_name_the_field() {
        assert_eq!(LIMITS.validate(), Ok(()));
        assert_eq!(UnicycleLimits::default(), LIMITS);
        for (limits, name) in [
            (
                UnicycleLimits {
                    v_max: -1.0,
                    ..LIMITS
                },
                "v_max",
            ),
            (
                UnicycleLimits {
                    u_max: 0.0,
                    ..LIMITS
                },
                "u_max",
            ),
            (
                UnicycleLimits {
                    u_max: f64::INFINITY,
                    ..LIMITS
                },
                "u_max",
            ),
        ] {
            match limits.validate() {
                Err(UnicycleLimitsError::NotPositive { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    #[test]
    fn input_check_refuses_and_names_the_field() {
        let s = start();
        let ok = UnicycleInput {
            speed: 1.0,
            turn_rate: -1.5,
        };
        assert_eq!(check_input(&LIMITS, &s, &ok), Ok(()));
        let cases = [
            (s, UnicycleInput { speed: -0.01, ..ok }, "speed"),
            (s, UnicycleInput { speed: 1.2, ..ok }, "speed"),
            (
                s,
                UnicycleInput {
                    turn_rate: 1.6,
                    ..ok
                },
                "turn_rate",
            ),
            (
                s,
                UnicycleInput {
                    turn_rate: f64::NAN,
                    ..ok
                },
                "turn_rate",
            ),
            (
                UnicycleState {
                    theta: f64::NAN,
                    ..s
                },
                ok,
                "theta",
            ),
            (
                UnicycleState {
                    altitude: f64::INFINITY,
                    ..s
                },
                ok,
                "altitude",
            ),
        ];
        for (state, input, name) in cases {
            match check_input(&LIMITS, &state, &input) {
                Err(UnicycleInputError::NotFinite { field })
                | Err(UnicycleInputError::OutOfRange { field, .. }) => assert_eq!(field, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let mut t = s;
        assert!(step(&LIMITS, &mut t, &UnicycleInput { speed: 2.0, ..ok }, 0.1).is_err());
        assert!(step(&LIMITS, &mut t, &ok, -0.1).is_err());
        assert_eq!(t, s);
    }

    #[test]
    fn exact_step_matches_fine_rk4() {
        let s = start();
        let input = UnicycleInput {
            speed: 0.9,
            turn_rate: 1.1,
        };
        let f = |x: &Vector3<f64>| {
            Vector3::new(
                input.speed * x[2].cos(),
                input.speed * x[2].sin(),
                input.turn_rate,
            )
        };
        for dt in [0.01, 0.7, 4.0] {
            let exact = flow(&s, &input, dt);
            let n = 20_000;
            let h = dt / f64::from(n);
            let mut x = Vector3::new(s.x, s.y, s.theta);
            for _ in 0..n {
                x = rk4_step(&x, h, f);
            }
            assert!(
                (exact.x - x[0]).abs() < 1e-11 && (exact.y - x[1]).abs() < 1e-11,
                "dt {dt}"
            );
            assert!(wrap_angle(exact.theta - x[2]).abs() < 1e-11, "dt {dt}");
            assert_eq!(exact.altitude, s.altitude);
        }
    }

    #[test]
    fn full_turn_is_a_circle_of_radius_r_min() {
        let mut s = start();
        let radius = LIMITS.min_turn_radius();
        // Turning left (u > 0): the centre is R to the left of the heading.
        let centre = (s.x - radius * s.theta.sin(), s.y + radius * s.theta.cos());
        let input = UnicycleInput {
            speed: LIMITS.v_max,
            turn_rate: LIMITS.u_max,
        };
        for _ in 0..1000 {
            step(&LIMITS, &mut s, &input, 0.01).expect("valid input");
            let r = (s.x - centre.0).hypot(s.y - centre.1);
            assert!((r - radius).abs() < 1e-12, "{}", r - radius);
            assert!((-PI..PI).contains(&s.theta));
            assert_eq!(s.altitude, 2.5);
        }
    }

    #[test]
    fn zero_turn_is_a_straight_line() {
        let s0 = start();
        let mut s = s0;
        let input = UnicycleInput {
            speed: 0.5,
            turn_rate: 0.0,
        };
        for k in 1..=500 {
            step(&LIMITS, &mut s, &input, 0.02).expect("valid input");
            let d = 0.5 * 0.02 * f64::from(k);
            let expected = s0.position() + s0.heading() * d;
            assert!((s.position() - expected).norm() < 1e-12);
            assert_eq!(s.theta, s0.theta);
        }
    }

    #[test]
    fn angles_wrap_into_minus_pi_pi() {
        for (theta, expected) in [
            (0.0, 0.0),
            (PI, -PI),
            (-PI, -PI),
            (3.0 * PI / 2.0, -PI / 2.0),
        ] {
            assert!((wrap_angle(theta) - expected).abs() < 1e-15, "{theta}");
        }
    }
}
