//! The 3D nonholonomic kinematic model of thesis chapter 4 (eq. `equ:ch4:model3D`, after
//! Matveev, Hoy, Savkin 2014), used by the kinematic chapters 4, 6 and 8.
//!
//! ```text
//! ṡ = V a,   ȧ = u,   a·u = 0,   ‖u‖ ≤ ū,   V ∈ [0, V_max],   ‖a‖ = 1
//! R_min = V / ū                                     (minimum turning radius)
//! ```
//!
//! [`step`] holds `(V, u)` over the step (zero-order hold) in the only sense the
//! constraint `a·u = 0` allows: the heading turns at the constant rate `‖u‖` in the
//! fixed plane span{a, u}, i.e. it rotates about the constant axis `a(0) × u/‖u‖`
//! (angular velocity `ω = a(0) × u`, so `ȧ = ω × a` equals `u` at the start and stays
//! ⟂ `a`). Both the heading and the position then have closed forms, with
//! `θ = ‖u‖ t` and `û = u/‖u‖`:
//!
//! ```text
//! a(t) = a₀ cos θ + û sin θ
//! s(t) = s₀ + V t [ a₀ sinc θ + û (1 − cos θ)/θ ]
//! ```
//!
//! so a step of any length is exact (a circle of radius `V/‖u‖`, a line for `u = 0`).
//! The heading is renormalised afterwards, so ‖a‖ = 1 to rounding however many steps
//! are taken. The input is checked first ([`check_input`]): nothing is clamped or
//! silently projected beyond the documented rounding tolerances.

use aviary_interfaces::math::Vec3;

/// `|a·u|` [1/s] up to which `u` counts as perpendicular to the heading; its (tiny)
/// component along `a` is then dropped before the step. A larger one is refused with
/// [`Nonholonomic3dInputError::AlongHeading`].
///
/// A law that builds `u` as a multiple of a vector `a × n` leaves `|a·u| ≈ 1e-16 ‖u‖`,
/// six orders below this; a 1e-9 1/s component would tilt the heading by 1e-9 rad per
/// second, far below anything a kinematic scenario can show.
pub const PERPENDICULAR_TOLERANCE: f64 = 1e-9;

/// Relative rounding tolerance of the bounds `‖u‖ ≤ ū` and `V ≤ V_max`: a law that
/// scales a unit vector by `ū` gets a norm within a few ulp of `ū`, which is accepted
/// (`‖u‖ ≤ ū (1 + BOUND_TOLERANCE)`).
pub const BOUND_TOLERANCE: f64 = 1e-12;

/// `|‖a‖ − 1|` up to which a state's heading counts as unit.
pub const UNIT_TOLERANCE: f64 = 1e-9;

/// Input bounds of eq. `equ:ch4:model3D`. A plain `Copy` value; check it with
/// [`Nonholonomic3dLimits::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nonholonomic3dLimits {
    /// `V_max` [m/s]: largest linear speed, `V ∈ [0, V_max]`. Thesis ch. 4: 1 m/s.
    pub v_max: f64,
    /// `ū` [rad/s]: bound on the turning input, `‖u‖ ≤ ū`. Thesis ch. 4: 1.5 rad/s.
    pub u_bar: f64,
}

impl Default for Nonholonomic3dLimits {
    /// The chapter-4 simulation values: `V_max = 1 m/s`, `ū = 1.5 rad/s`.
    fn default() -> Self {
        Self {
            v_max: 1.0,
            u_bar: 1.5,
        }
    }
}

/// A [`Nonholonomic3dLimits`] field that fails [`Nonholonomic3dLimits::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Nonholonomic3dLimitsError {
    /// A field that must be finite and strictly positive is not.
    #[error("nonholonomic3d limit `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// `"v_max"` or `"u_bar"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
}

impl Nonholonomic3dLimits {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), Nonholonomic3dLimitsError> {
        for (field, value) in [("v_max", self.v_max), ("u_bar", self.u_bar)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Nonholonomic3dLimitsError::NotPositive { field, value });
            }
        }
        Ok(())
    }

    /// `R_min = V_max / ū` [m]: the smallest turning radius at full speed.
    pub fn min_turn_radius(&self) -> f64 {
        self.v_max / self.u_bar
    }
}

/// State of the model: position and unit heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nonholonomic3dState {
    /// `s` [m], world ENU.
    pub position: Vec3,
    /// `a` [-], unit heading (direction of motion), world ENU.
    pub heading: Vec3,
}

/// Input of the model, held over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nonholonomic3dInput {
    /// `V` [m/s] ∈ [0, V_max]: linear speed along the heading.
    pub speed: f64,
    /// `u` [1/s], world ENU: rate of change of the heading, `a·u = 0`, `‖u‖ ≤ ū`.
    pub turn_rate: Vec3,
}

/// Why [`check_input`] refused a state/input pair; `field` names the offending one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Nonholonomic3dInputError {
    /// A component is NaN or infinite.
    #[error("nonholonomic3d `{field}` is not finite")]
    NotFinite {
        /// `"speed"`, `"turn_rate"`, `"position"` or `"heading"`.
        field: &'static str,
    },
    /// A value outside its range.
    #[error("nonholonomic3d `{field}` = {value} must be {requirement}")]
    OutOfRange {
        /// `"speed"`, `"turn_rate"` (its norm) or `"heading"` (its norm).
        field: &'static str,
        /// The offending value (a norm for vectors).
        value: f64,
        /// The violated requirement.
        requirement: &'static str,
    },
    /// `u` has a component along the heading beyond [`PERPENDICULAR_TOLERANCE`].
    #[error("nonholonomic3d `turn_rate` has a component {component} 1/s along the heading (constraint a·u = 0, tolerance {PERPENDICULAR_TOLERANCE})")]
    AlongHeading {
        /// `a·u` [1/s].
        component: f64,
    },
}

/// Why [`step`] refused to advance; the state is left untouched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Nonholonomic3dStepError {
    /// `dt` is not finite and ≥ 0.
    #[error("nonholonomic3d time step must be finite and >= 0 s, got {dt}")]
    TimeStep {
        /// The rejected step [s].
        dt: f64,
    },
    /// See [`Nonholonomic3dInputError`].
    #[error(transparent)]
    Input(#[from] Nonholonomic3dInputError),
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Checks `input` against `limits` and the constraint `a·u = 0` at `state` (finite,
/// unit heading within [`UNIT_TOLERANCE`]). `limits` should have passed
/// [`Nonholonomic3dLimits::validate`].
pub fn check_input(
    limits: &Nonholonomic3dLimits,
    state: &Nonholonomic3dState,
    input: &Nonholonomic3dInput,
) -> Result<(), Nonholonomic3dInputError> {
    use Nonholonomic3dInputError::{AlongHeading, NotFinite, OutOfRange};
    if !finite(&state.position) {
        return Err(NotFinite { field: "position" });
    }
    if !finite(&state.heading) {
        return Err(NotFinite { field: "heading" });
    }
    let heading_norm = state.heading.norm();
    if (heading_norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err(OutOfRange {
            field: "heading",
            value: heading_norm,
            requirement: "a unit vector (|‖a‖ − 1| ≤ 1e-9)",
        });
    }
    if !input.speed.is_finite() {
        return Err(NotFinite { field: "speed" });
    }
    if !(input.speed >= 0.0 && input.speed <= limits.v_max * (1.0 + BOUND_TOLERANCE)) {
        return Err(OutOfRange {
            field: "speed",
            value: input.speed,
            requirement: "in [0, V_max]",
        });
    }
    if !finite(&input.turn_rate) {
        return Err(NotFinite { field: "turn_rate" });
    }
    let rate = input.turn_rate.norm();
    if rate > limits.u_bar * (1.0 + BOUND_TOLERANCE) {
        return Err(OutOfRange {
            field: "turn_rate",
            value: rate,
            requirement: "of norm <= u_bar",
        });
    }
    let component = state.heading.dot(&input.turn_rate);
    if component.abs() > PERPENDICULAR_TOLERANCE {
        return Err(AlongHeading { component });
    }
    Ok(())
}

/// `(sin θ / θ, (1 − cos θ) / θ)`, well conditioned at θ → 0 (the second written as
/// `2 sin²(θ/2)/θ`, without cancellation).
fn turn_integrals(theta: f64) -> (f64, f64) {
    if theta == 0.0 {
        (1.0, 0.0)
    } else {
        let half = (0.5 * theta).sin();
        (theta.sin() / theta, 2.0 * half * half / theta)
    }
}

/// The closed-form flow over `dt` [s] (module doc), `u`'s component along `a` removed.
fn flow(state: &Nonholonomic3dState, input: &Nonholonomic3dInput, dt: f64) -> Nonholonomic3dState {
    let a = state.heading;
    let u = input.turn_rate - a * a.dot(&input.turn_rate);
    let rate = u.norm();
    let u_hat = if rate > 0.0 { u / rate } else { Vec3::zeros() };
    let theta = rate * dt;
    let (sinc, versinc) = turn_integrals(theta);
    let position = state.position + (a * sinc + u_hat * versinc) * (input.speed * dt);
    let heading = a * theta.cos() + u_hat * theta.sin();
    Nonholonomic3dState {
        position,
        // The rotation preserves the norm; the division only removes round-off.
        heading: heading / heading.norm(),
    }
}

/// Advances `state` by `dt` [s] (≥ 0) with `input` held over the step: the exact flow of
/// the module doc after [`check_input`]. Keeps no state of its own: the same inputs give
/// the same output bit for bit.
pub fn step(
    limits: &Nonholonomic3dLimits,
    state: &mut Nonholonomic3dState,
    input: &Nonholonomic3dInput,
    dt: f64,
) -> Result<(), Nonholonomic3dStepError> {
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(Nonholonomic3dStepError::TimeStep { dt });
    }
    check_input(limits, state, input)?;
    *state = flow(state, input, dt);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::rk4::rk4_step;
    use aviary_interfaces::math::nalgebra::Vector6;

    const LIMITS: Nonholonomic3dLimits = Nonholonomic3dLimits {
        v_max: 1.0,
        u_bar: 1.5,
    };

    fn start() -> Nonholonomic3dState {
        Nonholonomic3dState {
            position: Vec3::new(5.0, 12.0, 2.0),
            heading: Vec3::new(0.0, -1.0, -0.2).normalize(),
        }
    }

    /// `u` of norm `rate` [1/s] perpendicular to `a`, turning towards `towards`.
    fn turn(a: &Vec3, towards: &Vec3, rate: f64) -> Vec3 {
        (towards - a * a.dot(towards)).normalize() * rate
    }

    #[test]
    fn limits_errors_name_the_field() {
        assert_eq!(LIMITS.validate(), Ok(()));
        assert_eq!(Nonholonomic3dLimits::default(), LIMITS);
        for (limits, name) in [
            (
                Nonholonomic3dLimits {
                    v_max: 0.0,
                    ..LIMITS
                },
                "v_max",
            ),
            (
                Nonholonomic3dLimits {
                    u_bar: f64::NAN,
                    ..LIMITS
                },
                "u_bar",
            ),
            (
                Nonholonomic3dLimits {
                    u_bar: -1.5,
                    ..LIMITS
                },
                "u_bar",
            ),
        ] {
            match limits.validate() {
                Err(Nonholonomic3dLimitsError::NotPositive { field, .. }) => {
                    assert_eq!(field, name)
                }
                other => panic!("{name}: {other:?}"),
            }
        }
        assert!((LIMITS.min_turn_radius() - 1.0 / 1.5).abs() < 1e-15);
    }

    #[test]
    fn input_check_refuses_and_names_the_field() {
        let s = start();
        let ok = Nonholonomic3dInput {
            speed: 1.0,
            turn_rate: turn(&s.heading, &Vec3::x(), 1.5),
        };
        assert_eq!(check_input(&LIMITS, &s, &ok), Ok(()));
        let along = |k: f64| Nonholonomic3dInput {
            turn_rate: ok.turn_rate + s.heading * k,
            ..ok
        };
        // Within the tolerance: accepted; beyond: an error, not silently removed.
        assert_eq!(check_input(&LIMITS, &s, &along(0.5e-9)), Ok(()));
        assert!(matches!(
            check_input(&LIMITS, &s, &along(1e-6)),
            Err(Nonholonomic3dInputError::AlongHeading { .. })
        ));
        let field_of =
            |s: &Nonholonomic3dState, i: &Nonholonomic3dInput| match check_input(&LIMITS, s, i) {
                Err(Nonholonomic3dInputError::NotFinite { field })
                | Err(Nonholonomic3dInputError::OutOfRange { field, .. }) => field,
                other => panic!("{other:?}"),
            };
        let cases = [
            (
                Nonholonomic3dInput {
                    speed: f64::NAN,
                    ..ok
                },
                "speed",
            ),
            (Nonholonomic3dInput { speed: -0.1, ..ok }, "speed"),
            (Nonholonomic3dInput { speed: 1.01, ..ok }, "speed"),
            (
                Nonholonomic3dInput {
                    turn_rate: ok.turn_rate * 1.01,
                    ..ok
                },
                "turn_rate",
            ),
            (
                Nonholonomic3dInput {
                    turn_rate: Vec3::new(f64::INFINITY, 0.0, 0.0),
                    ..ok
                },
                "turn_rate",
            ),
        ];
        for (input, name) in cases {
            assert_eq!(field_of(&s, &input), name);
        }
        let bad_heading = Nonholonomic3dState {
            heading: s.heading * 1.1,
            ..s
        };
        assert_eq!(field_of(&bad_heading, &ok), "heading");
        let bad_position = Nonholonomic3dState {
            position: Vec3::new(0.0, f64::NAN, 0.0),
            ..s
        };
        assert_eq!(field_of(&bad_position, &ok), "position");
        // A refused step leaves the state untouched.
        let mut t = s;
        assert!(step(&LIMITS, &mut t, &along(1e-3), 0.01).is_err());
        assert!(matches!(
            step(&LIMITS, &mut t, &ok, f64::NAN),
            Err(Nonholonomic3dStepError::TimeStep { .. })
        ));
        assert_eq!(t, s);
    }

    #[test]
    fn heading_stays_unit_over_a_million_steps() {
        let mut s = start();
        let mut worst = 0.0_f64;
        for k in 0..1_000_000u32 {
            // A turn that changes plane every step, at full rate.
            let phase = f64::from(k) * 0.001;
            let towards = Vec3::new(phase.cos(), phase.sin(), (3.0 * phase).sin());
            let mut u = towards - s.heading * s.heading.dot(&towards);
            if u.norm() > 0.0 {
                u = u.normalize() * LIMITS.u_bar;
            }
            let input = Nonholonomic3dInput {
                speed: 1.0,
                turn_rate: u,
            };
            step(&LIMITS, &mut s, &input, 0.01).expect("valid input");
            worst = worst.max((s.heading.norm() - 1.0).abs());
        }
        assert!(worst < 1e-12, "‖a‖ − 1 reached {worst}");
    }

    #[test]
    fn exact_step_matches_fine_rk4() {
        // ṡ = V a, ȧ = ω × a with ω = a₀ × u constant over the step.
        let s = start();
        let u = turn(&s.heading, &Vec3::new(1.0, 0.3, 0.5), 1.2);
        let input = Nonholonomic3dInput {
            speed: 0.8,
            turn_rate: u,
        };
        let omega = s.heading.cross(&u);
        let f = |x: &Vector6<f64>| {
            let a = Vec3::new(x[3], x[4], x[5]);
            let da = omega.cross(&a);
            let ds = a * input.speed;
            Vector6::new(ds.x, ds.y, ds.z, da.x, da.y, da.z)
        };
        for dt in [0.01, 0.5, 3.0] {
            let exact = flow(&s, &input, dt);
            let n = 20_000;
            let h = dt / f64::from(n);
            let mut x = Vector6::new(
                s.position.x,
                s.position.y,
                s.position.z,
                s.heading.x,
                s.heading.y,
                s.heading.z,
            );
            for _ in 0..n {
                x = rk4_step(&x, h, f);
            }
            let p = Vec3::new(x[0], x[1], x[2]);
            let a = Vec3::new(x[3], x[4], x[5]);
            assert!(
                (exact.position - p).norm() < 1e-11,
                "dt {dt}: {}",
                (exact.position - p).norm()
            );
            assert!((exact.heading - a).norm() < 1e-11, "dt {dt}");
        }
    }

    #[test]
    fn constant_turn_is_a_circle_of_radius_v_over_u() {
        // u = ‖u‖ (n × a): the turn stays in the plane ⟂ n; the centre is s₀ + R û₀.
        let mut s = start();
        let n = s.heading.cross(&Vec3::x()).normalize();
        for (speed, rate) in [(1.0, LIMITS.u_bar), (0.6, 0.4)] {
            let radius = speed / rate;
            let u0 = n.cross(&s.heading) * rate;
            let centre = s.position + u0.normalize() * radius;
            let dt = 0.013;
            let steps = (2.0 * std::f64::consts::PI / (rate * dt)).ceil() as usize;
            for _ in 0..steps {
                let input = Nonholonomic3dInput {
                    speed,
                    turn_rate: n.cross(&s.heading) * rate,
                };
                step(&LIMITS, &mut s, &input, dt).expect("valid input");
                let rel = s.position - centre;
                assert!(
                    (rel.norm() - radius).abs() < 1e-12,
                    "{}",
                    rel.norm() - radius
                );
                assert!(rel.dot(&n).abs() < 1e-12);
            }
        }
        // R_min at full speed and full turn.
        let full = 1.0 / LIMITS.u_bar;
        assert!((LIMITS.min_turn_radius() - full).abs() < 1e-15);
    }

    #[test]
    fn zero_turn_is_a_straight_line() {
        let s0 = start();
        let mut s = s0;
        let input = Nonholonomic3dInput {
            speed: 0.7,
            turn_rate: Vec3::zeros(),
        };
        for k in 1..=1000 {
            step(&LIMITS, &mut s, &input, 0.01).expect("valid input");
            let expected = s0.position + s0.heading * (0.7 * 0.01 * f64::from(k));
            assert!((s.position - expected).norm() < 1e-12);
            assert!((s.heading - s0.heading).norm() < 1e-15);
        }
    }
}
