//! The single-integrator model of thesis chapter 9 (eqs. `equ:ch9model`,
//! `equ:ch9:maxInput`): the vehicle's velocity is its input.
//!
//! ```text
//! ṗ = u,   ‖u‖ ≤ u_max
//! ```
//!
//! [`step`] holds `u` over the step, so `p(t) = p₀ + u t` is exact. The input is checked
//! first ([`check_input`]); nothing is clamped.

use aviary_interfaces::math::Vec3;

/// Relative rounding tolerance of the bound `‖u‖ ≤ u_max` (see
/// `nonholonomic3d::BOUND_TOLERANCE`).
pub const BOUND_TOLERANCE: f64 = 1e-12;

/// Input bound of eq. `equ:ch9:maxInput`. A plain `Copy` value; check it with
/// [`IntegratorLimits::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorLimits {
    /// `u_max` [m/s]: largest speed, `‖u‖ ≤ u_max`.
    pub u_max: f64,
}

/// A [`IntegratorLimits`] field that fails [`IntegratorLimits::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntegratorLimitsError {
    /// A field that must be finite and strictly positive is not.
    #[error("integrator limit `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// `"u_max"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
}

impl IntegratorLimits {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), IntegratorLimitsError> {
        if !(self.u_max.is_finite() && self.u_max > 0.0) {
            return Err(IntegratorLimitsError::NotPositive {
                field: "u_max",
                value: self.u_max,
            });
        }
        Ok(())
    }
}

/// State of the single integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorState {
    /// `p` [m], world ENU.
    pub position: Vec3,
}

/// Input of the single integrator, held over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntegratorInput {
    /// `u` [m/s], world ENU: the velocity, `‖u‖ ≤ u_max`.
    pub velocity: Vec3,
}

/// Why [`check_input`] refused a state/input pair; `field` names the offending one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntegratorInputError {
    /// A component is NaN or infinite.
    #[error("integrator `{field}` is not finite")]
    NotFinite {
        /// `"position"` or `"velocity"`.
        field: &'static str,
    },
    /// `‖u‖ > u_max`.
    #[error("integrator `{field}` has norm {value} > u_max")]
    OutOfRange {
        /// `"velocity"`.
        field: &'static str,
        /// `‖u‖` [m/s].
        value: f64,
    },
}

/// Why [`step`] refused to advance; the state is left untouched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntegratorStepError {
    /// `dt` is not finite and ≥ 0.
    #[error("integrator time step must be finite and >= 0 s, got {dt}")]
    TimeStep {
        /// The rejected step [s].
        dt: f64,
    },
    /// See [`IntegratorInputError`].
    #[error(transparent)]
    Input(#[from] IntegratorInputError),
}

/// Checks `input` against `limits` (eq. `equ:ch9:maxInput`) and that `state` is finite.
/// `limits` should have passed [`IntegratorLimits::validate`].
pub fn check_input(
    limits: &IntegratorLimits,
    state: &IntegratorState,
    input: &IntegratorInput,
) -> Result<(), IntegratorInputError> {
    for (field, v) in [("position", &state.position), ("velocity", &input.velocity)] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(IntegratorInputError::NotFinite { field });
        }
    }
    let speed = input.velocity.norm();
    if speed > limits.u_max * (1.0 + BOUND_TOLERANCE) {
        return Err(IntegratorInputError::OutOfRange {
            field: "velocity",
            value: speed,
        });
    }
    Ok(())
}

/// Advances `state` by `dt` [s] (≥ 0): `p ← p + u dt`, exact, after [`check_input`].
pub fn step(
    limits: &IntegratorLimits,
    state: &mut IntegratorState,
    input: &IntegratorInput,
    dt: f64,
) -> Result<(), IntegratorStepError> {
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(IntegratorStepError::TimeStep { dt });
    }
    check_input(limits, state, input)?;
    state.position += input.velocity * dt;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: IntegratorLimits = IntegratorLimits { u_max: 2.0 };

    #[test]
    fn limits_errors_name_the_field() {
        assert_eq!(LIMITS.validate(), Ok(()));
        for u_max in [0.0, -1.0, f64::NAN] {
            match (IntegratorLimits { u_max }).validate() {
                Err(IntegratorLimitsError::NotPositive { field, .. }) => assert_eq!(field, "u_max"),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn input_check_refuses_and_names_the_field() {
        let s = IntegratorState {
            position: Vec3::new(1.0, 2.0, 3.0),
        };
        let at_bound = IntegratorInput {
            velocity: Vec3::new(1.0, -1.0, 1.0).normalize() * 2.0,
        };
        assert_eq!(check_input(&LIMITS, &s, &at_bound), Ok(()));
        let fast = IntegratorInput {
            velocity: at_bound.velocity * 1.001,
        };
        assert!(matches!(
            check_input(&LIMITS, &s, &fast),
            Err(IntegratorInputError::OutOfRange {
                field: "velocity",
                ..
            })
        ));
        let nan = IntegratorInput {
            velocity: Vec3::new(0.0, f64::NAN, 0.0),
        };
        assert_eq!(
            check_input(&LIMITS, &s, &nan),
            Err(IntegratorInputError::NotFinite { field: "velocity" })
        );
        let lost = IntegratorState {
            position: Vec3::new(f64::INFINITY, 0.0, 0.0),
        };
        assert_eq!(
            check_input(&LIMITS, &lost, &at_bound),
            Err(IntegratorInputError::NotFinite { field: "position" })
        );
        let mut t = s;
        assert!(step(&LIMITS, &mut t, &fast, 0.1).is_err());
        assert!(step(&LIMITS, &mut t, &at_bound, f64::INFINITY).is_err());
        assert_eq!(t, s);
    }

    #[test]
    fn constant_input_moves_linearly() {
        let s0 = IntegratorState {
            position: Vec3::new(-1.0, 0.5, 2.0),
        };
        let u = IntegratorInput {
            velocity: Vec3::new(0.3, -1.2, 0.4),
        };
        let mut s = s0;
        for k in 1..=1000 {
            step(&LIMITS, &mut s, &u, 0.01).expect("valid input");
            let expected = s0.position + u.velocity * (0.01 * f64::from(k));
            assert!((s.position - expected).norm() < 1e-12);
        }
        // One long step lands on the same line.
        let mut long = s0;
        step(&LIMITS, &mut long, &u, 10.0).expect("valid input");
        assert!((long.position - s.position).norm() < 1e-12);
    }
}
