//! The second-order nonholonomic model of thesis chapter 8 (eq. `equ:ch8:model`), the
//! vehicle of the flocking law: speed and orientation rates are states, the inputs are
//! their accelerations `τ = [a, α]`.
//!
//! ```text
//! q̇ = v r(Θ),   Θ̇ = Ω,   v̇ = a,   Ω̇ = α,   |a| ≤ a_max,   ‖α‖ ≤ α_max
//! m = 3:  Θ = [θ, ψ],  r(Θ) = [cos θ cos ψ, cos θ sin ψ, sin θ]
//! m = 2:  Θ = [ψ]  (stored as [θ ≡ 0, ψ]),  r = [cos ψ, sin ψ, 0],  z fixed
//! ```
//!
//! **Convention.** `r(Θ)` is the thesis's own (section `sec:ch8:simulation`, the
//! `m = 3` orientation vector): `θ` is the flight-path angle, the elevation of the
//! direction of motion above the horizontal plane (`r_z = sin θ`, so in ENU with z up
//! `θ > 0` climbs), and `ψ` the heading, from +x counter-clockwise about +z. The
//! thesis leaves the `m = 2` vector implicit; it is the `m = 3` one at `θ = 0`. The
//! speed `v ∈ ℝ` is signed (the law's `sgn(v)` term assumes either sign), and `Θ` is
//! kept as integrated, never wrapped (the law's `tanh(Θ − Θ_f)` sees the unwrapped
//! angles; wrapping would make it jump).
//!
//! **Hold.** [`step`] holds `τ` over the step (zero-order hold). Then `v`, `Ω` and `Θ`
//! are polynomials in time and exact:
//!
//! ```text
//! v(t) = v₀ + a t,   Ω(t) = Ω₀ + α t,   Θ(t) = Θ₀ + Ω₀ t + α t²/2
//! q(t) = q₀ + ∫₀ᵗ v(s) r(Θ(s)) ds
//! ```
//!
//! The last integral (Fresnel-like, no closed form) is taken by RK4 on the
//! time-only right-hand side `f(s) = v(s) r(Θ(s))`, which is Simpson's rule on each
//! sub-step (local error O(h⁵)), on `n` equal sub-steps with `n` chosen so that `Θ`
//! sweeps at most [`MAX_SUBSTEP_SWEEP`] per sub-step (`n = 1` at the thesis's rates
//! and a 10 ms step), capped at [`MAX_SUBSTEPS`]. Each sub-step evaluates the exact
//! `v(s)`, `Θ(s)` from the step's start, so the sub-division never drifts `v`, `Θ`,
//! `Ω`. In the planar variant `sin θ = 0` exactly: `z` never changes.
//!
//! The input is checked first ([`check_input`]): nothing is clamped.

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::nalgebra::Unit;

/// Relative rounding tolerance of the bounds `|a| ≤ a_max` and `‖α‖ ≤ α_max` (as in
/// `nonholonomic3d::BOUND_TOLERANCE`): a law that saturates at the bound may land a
/// few ulp above it.
pub const BOUND_TOLERANCE: f64 = 1e-12;

/// Largest change of `Θ` [rad] (a bound on `‖ΔΘ‖`) one sub-step of the position
/// quadrature covers. Simpson's error on `v r(Θ)` over a sweep `φ` is about
/// `v h φ⁴ / 2880`, i.e. `2e-9 v h` at 0.05 rad: 1e-5 m after 1000 s at 5 m/s.
pub const MAX_SUBSTEP_SWEEP: f64 = 0.05;

/// Most sub-steps of one [`step`] (bounds its cost whatever the rates; at the cap a
/// sub-step sweeps more than [`MAX_SUBSTEP_SWEEP`] and the position error grows as
/// the fourth power of the sweep).
pub const MAX_SUBSTEPS: u32 = 1024;

/// The dimension `m` of the workspace of eq. `equ:ch8:model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dims {
    /// `m = 2`: `Θ = [ψ]`, motion in the plane `z = z₀`; `θ`, `Ω_θ`, `α_θ` are 0.
    Planar,
    /// `m = 3`: `Θ = [θ, ψ]`.
    Spatial,
}

/// Input bounds and variant. A plain `Copy` value; check it with
/// [`NonholonomicAccelLimits::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonholonomicAccelLimits {
    /// `a_max` [m/s²]: `|a| ≤ a_max`.
    pub a_max: f64,
    /// `α_max` [rad/s²]: `‖α‖ ≤ α_max` (Euclidean norm of `[α_θ, α_ψ]`).
    pub alpha_max: f64,
    /// `m = 2` or `m = 3`.
    pub dims: Dims,
}

/// A [`NonholonomicAccelLimits`] field that fails [`NonholonomicAccelLimits::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NonholonomicAccelLimitsError {
    /// A field that must be finite and strictly positive is not.
    #[error("nonholonomic_accel limit `{field}` must be finite and > 0, got {value}")]
    NotPositive {
        /// `"a_max"` or `"alpha_max"`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
}

impl NonholonomicAccelLimits {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), NonholonomicAccelLimitsError> {
        for (field, value) in [("a_max", self.a_max), ("alpha_max", self.alpha_max)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(NonholonomicAccelLimitsError::NotPositive { field, value });
            }
        }
        Ok(())
    }
}

/// State of the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonholonomicAccelState {
    /// `q` [m], world ENU.
    pub position: Vec3,
    /// `v` [m/s]: signed speed along `r(Θ)`.
    pub speed: f64,
    /// `Θ = [θ, ψ]` [rad], unwrapped; `θ ≡ 0` in the planar variant.
    pub angles: [f64; 2],
    /// `Ω = Θ̇ = [Ω_θ, Ω_ψ]` [rad/s]; `Ω_θ ≡ 0` in the planar variant.
    pub rates: [f64; 2],
}

/// Input of the model, held over a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonholonomicAccelInput {
    /// `a` [m/s²]: `v̇`.
    pub acceleration: f64,
    /// `α = [α_θ, α_ψ]` [rad/s²]: `Ω̇`; `α_θ = 0` in the planar variant.
    pub angular_acceleration: [f64; 2],
}

/// Why [`check_input`] refused an input; `field` names the offending one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NonholonomicAccelInputError {
    /// A component is NaN or infinite.
    #[error("nonholonomic_accel `{field}` is not finite")]
    NotFinite {
        /// `"acceleration"` or `"angular_acceleration"`.
        field: &'static str,
    },
    /// A value above its bound.
    #[error("nonholonomic_accel `{field}` = {value} must be {requirement}")]
    OutOfRange {
        /// `"acceleration"` or `"angular_acceleration"` (its norm).
        field: &'static str,
        /// The offending value (a norm for `α`).
        value: f64,
        /// The violated requirement.
        requirement: &'static str,
    },
    /// The planar variant has no flight-path channel.
    #[error("nonholonomic_accel `angular_acceleration[0]` (α_θ) = {value} rad/s² must be 0 in the planar variant (dims = 2)")]
    FlightPathInPlanar {
        /// The offending `α_θ` [rad/s²].
        value: f64,
    },
}

/// Why [`step`] refused to advance; the state is left untouched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NonholonomicAccelStepError {
    /// `dt` is not finite and ≥ 0.
    #[error("nonholonomic_accel time step must be finite and >= 0 s, got {dt}")]
    TimeStep {
        /// The rejected step [s].
        dt: f64,
    },
    /// See [`NonholonomicAccelInputError`].
    #[error(transparent)]
    Input(#[from] NonholonomicAccelInputError),
    /// The state (before or after the step) is not finite, or a planar state has a
    /// non-zero `θ` or `Ω_θ`.
    #[error("nonholonomic_accel state `{field}` is {problem}")]
    State {
        /// `"position"`, `"speed"`, `"angles"` or `"rates"`.
        field: &'static str,
        /// What is wrong with it.
        problem: &'static str,
    },
}

/// Checks `input` against `limits` (finite, `|a| ≤ a_max`, `‖α‖ ≤ α_max`, `α_θ = 0`
/// when planar). `limits` should have passed [`NonholonomicAccelLimits::validate`].
pub fn check_input(
    limits: &NonholonomicAccelLimits,
    input: &NonholonomicAccelInput,
) -> Result<(), NonholonomicAccelInputError> {
    use NonholonomicAccelInputError::{FlightPathInPlanar, NotFinite, OutOfRange};
    if !input.acceleration.is_finite() {
        return Err(NotFinite {
            field: "acceleration",
        });
    }
    if input.acceleration.abs() > limits.a_max * (1.0 + BOUND_TOLERANCE) {
        return Err(OutOfRange {
            field: "acceleration",
            value: input.acceleration,
            requirement: "in [-a_max, a_max]",
        });
    }
    let [alpha_theta, alpha_psi] = input.angular_acceleration;
    if !(alpha_theta.is_finite() && alpha_psi.is_finite()) {
        return Err(NotFinite {
            field: "angular_acceleration",
        });
    }
    if limits.dims == Dims::Planar && alpha_theta != 0.0 {
        return Err(FlightPathInPlanar { value: alpha_theta });
    }
    let norm = norm2([alpha_theta, alpha_psi]);
    if norm > limits.alpha_max * (1.0 + BOUND_TOLERANCE) {
        return Err(OutOfRange {
            field: "angular_acceleration",
            value: norm,
            requirement: "of norm <= alpha_max",
        });
    }
    Ok(())
}

/// Checks `state`: finite, and `θ = Ω_θ = 0` when planar.
pub fn check_state(
    limits: &NonholonomicAccelLimits,
    state: &NonholonomicAccelState,
) -> Result<(), NonholonomicAccelStepError> {
    let bad = |field, problem| Err(NonholonomicAccelStepError::State { field, problem });
    if !state.position.iter().all(|x| x.is_finite()) {
        return bad("position", "not finite");
    }
    if !state.speed.is_finite() {
        return bad("speed", "not finite");
    }
    if !state.angles.iter().all(|x| x.is_finite()) {
        return bad("angles", "not finite");
    }
    if !state.rates.iter().all(|x| x.is_finite()) {
        return bad("rates", "not finite");
    }
    if limits.dims == Dims::Planar {
        if state.angles[0] != 0.0 {
            return bad("angles", "planar with a non-zero flight-path angle θ");
        }
        if state.rates[0] != 0.0 {
            return bad("rates", "planar with a non-zero flight-path rate Ω_θ");
        }
    }
    Ok(())
}

/// `r(Θ)` (module doc): the unit direction of motion, world ENU.
pub fn direction(angles: [f64; 2]) -> Vec3 {
    let [theta, psi] = angles;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Vec3::new(ct * cp, ct * sp, st)
}

/// `(∂r/∂θ, ∂r/∂ψ)` at `Θ`.
pub fn direction_partials(angles: [f64; 2]) -> (Vec3, Vec3) {
    let [theta, psi] = angles;
    partials_of(theta.sin_cos(), psi.sin_cos())
}

/// `(∂r/∂θ, ∂r/∂ψ)` from `(sin θ, cos θ)` and `(sin ψ, cos ψ)`.
fn partials_of((st, ct): (f64, f64), (sp, cp): (f64, f64)) -> (Vec3, Vec3) {
    (
        Vec3::new(-st * cp, -st * sp, ct),
        Vec3::new(-ct * sp, ct * cp, 0.0),
    )
}

/// `q̇ = v r(Θ)` [m/s], world ENU.
pub fn velocity(state: &NonholonomicAccelState) -> Vec3 {
    direction(state.angles) * state.speed
}

/// `q̈ = a r(Θ) + v (∂r/∂θ Ω_θ + ∂r/∂ψ Ω_ψ)` [m/s²], world ENU, under `input`.
pub fn acceleration(state: &NonholonomicAccelState, input: &NonholonomicAccelInput) -> Vec3 {
    rates_of(state, input).1
}

/// `(q̇, q̈)` ([`velocity`], [`acceleration`]) from one `sin_cos` per angle.
pub fn rates_of(state: &NonholonomicAccelState, input: &NonholonomicAccelInput) -> (Vec3, Vec3) {
    let (theta, psi) = (state.angles[0].sin_cos(), state.angles[1].sin_cos());
    let ((st, ct), (sp, cp)) = (theta, psi);
    let r = Vec3::new(ct * cp, ct * sp, st);
    let (d_theta, d_psi) = partials_of(theta, psi);
    (
        r * state.speed,
        r * input.acceleration + (d_theta * state.rates[0] + d_psi * state.rates[1]) * state.speed,
    )
}

/// Body → world `R = Rz(ψ) Ry(−θ)`: body x = `r(Θ)`, body y = `[−sin ψ, cos ψ, 0]`
/// (level, to the left), body z = x × y (up for `|θ| < π/2`). Smooth in `Θ`, also
/// through the vertical and past it (the angles are unwrapped).
pub fn attitude(angles: [f64; 2]) -> Quat {
    let [theta, psi] = angles;
    Quat::from_axis_angle(&Vec3::z_axis(), psi)
        * Quat::from_axis_angle(&Unit::new_unchecked(Vec3::y()), -theta)
}

/// Angular velocity [rad/s] in the body frame of [`attitude`]:
/// `ω_world = Ω_ψ e_z − Ω_θ Rz(ψ) e_y`, i.e. `ω_body = [Ω_ψ sin θ, −Ω_θ, Ω_ψ cos θ]`
/// (nose up is a negative rotation about body y).
pub fn body_rates(angles: [f64; 2], rates: [f64; 2]) -> Vec3 {
    let (st, ct) = angles[0].sin_cos();
    let [omega_theta, omega_psi] = rates;
    Vec3::new(omega_psi * st, -omega_theta, omega_psi * ct)
}

/// Largest angle offset [rad] for which [`AngleTrig`] uses its series (module doc of
/// the type): the truncation error is below 1e-16 there.
const SERIES_OFFSET: f64 = 0.0625;

/// `sin` and `cos` of angles near `Θ(0)` from one `sin_cos` of `Θ(0)` per step: for an
/// offset `δ = x − x₀` with `|δ| ≤ 0.0625`, `sin x = sin x₀ cos δ + cos x₀ sin δ` and
/// `cos x = cos x₀ cos δ − sin x₀ sin δ`, with `sin δ`, `cos δ` from their Taylor series
/// to `δ⁷` and `δ⁸` (remainders `δ⁹/9!` < 4e-17 and `δ¹⁰/10!` < 3e-19). Larger offsets
/// take `sin_cos` directly. The quadrature evaluates `r(Θ)` three times per sub-step,
/// so this turns six `sin_cos` calls of a step into two.
#[derive(Debug, Clone, Copy)]
struct AngleTrig {
    base: [f64; 2],
    sin: [f64; 2],
    cos: [f64; 2],
}

impl AngleTrig {
    fn at(base: [f64; 2]) -> Self {
        let (s0, c0) = base[0].sin_cos();
        let (s1, c1) = base[1].sin_cos();
        AngleTrig {
            base,
            sin: [s0, s1],
            cos: [c0, c1],
        }
    }

    /// `(sin x, cos x)` for angle `k` (0: θ, 1: ψ).
    fn sin_cos(&self, k: usize, x: f64) -> (f64, f64) {
        let d = x - self.base[k];
        if d.abs() > SERIES_OFFSET || !d.is_finite() {
            return x.sin_cos();
        }
        let d2 = d * d;
        let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
        let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
        let (s0, c0) = (self.sin[k], self.cos[k]);
        (s0 * cd + c0 * sd, c0 * cd - s0 * sd)
    }

    /// [`direction`] at `angles`.
    fn direction(&self, angles: [f64; 2]) -> Vec3 {
        let (st, ct) = self.sin_cos(0, angles[0]);
        let (sp, cp) = self.sin_cos(1, angles[1]);
        Vec3::new(ct * cp, ct * sp, st)
    }
}

/// `‖w‖` of a 2-vector. Not `f64::hypot` (several times slower, and its guard against
/// overflow is not needed: beyond 1e154 the result is `inf` and refused as out of
/// range, as it should be).
fn norm2(w: [f64; 2]) -> f64 {
    (w[0] * w[0] + w[1] * w[1]).sqrt()
}

/// `(v, Θ, Ω)` at time `t` [s] into a step from `state` under `input` (exact).
fn at(
    state: &NonholonomicAccelState,
    input: &NonholonomicAccelInput,
    t: f64,
) -> (f64, [f64; 2], [f64; 2]) {
    let [a0, a1] = input.angular_acceleration;
    let [w0, w1] = state.rates;
    let [t0, t1] = state.angles;
    (
        state.speed + input.acceleration * t,
        [
            t0 + w0 * t + 0.5 * a0 * t * t,
            t1 + w1 * t + 0.5 * a1 * t * t,
        ],
        [w0 + a0 * t, w1 + a1 * t],
    )
}

/// Number of position sub-steps over `dt` (module doc): `‖ΔΘ‖ ≤ max ‖Ω‖ h + ‖α‖ h²/2`
/// per sub-step `h` is kept ≤ [`MAX_SUBSTEP_SWEEP`].
fn substeps(state: &NonholonomicAccelState, input: &NonholonomicAccelInput, dt: f64) -> u32 {
    let norm = norm2;
    let (_, _, end_rates) = at(state, input, dt);
    // ‖Ω(t)‖ is convex in t: its maximum over the step is at an end.
    let rate = norm(state.rates).max(norm(end_rates));
    let sweep = rate * dt + 0.5 * norm(input.angular_acceleration) * dt * dt;
    let n = (sweep / MAX_SUBSTEP_SWEEP).ceil();
    if n.is_finite() && n >= 1.0 {
        // In [1, MAX_SUBSTEPS] after `min`, so the cast is exact.
        n.min(f64::from(MAX_SUBSTEPS)) as u32
    } else {
        1
    }
}

/// The flow over `dt` (module doc); no checks.
fn flow(
    state: &NonholonomicAccelState,
    input: &NonholonomicAccelInput,
    dt: f64,
) -> NonholonomicAccelState {
    flow_in(state, input, dt, substeps(state, input, dt))
}

/// [`flow`] with the position quadrature on `n` (≥ 1) sub-steps.
fn flow_in(
    state: &NonholonomicAccelState,
    input: &NonholonomicAccelInput,
    dt: f64,
    n: u32,
) -> NonholonomicAccelState {
    let n = n.max(1);
    let trig = AngleTrig::at(state.angles);
    let f = |t: f64| {
        let (v, angles, _) = at(state, input, t);
        trig.direction(angles) * v
    };
    let h = dt / f64::from(n);
    let mut position = state.position;
    let mut left = f(0.0);
    for k in 0..n {
        let t = h * f64::from(k);
        let mid = f(t + 0.5 * h);
        let right = f(t + h);
        // RK4 on ẋ = f(t): k₂ = k₃ = f(t + h/2), i.e. Simpson's rule.
        position += (left + mid * 4.0 + right) * (h / 6.0);
        left = right;
    }
    let (speed, angles, rates) = at(state, input, dt);
    NonholonomicAccelState {
        position,
        speed,
        angles,
        rates,
    }
}

/// Advances `state` by `dt` [s] (≥ 0) with `input` held over the step: the flow of the
/// module doc after [`check_state`] and [`check_input`]. Keeps no state of its own: the
/// same inputs give the same output bit for bit. A refused step (or one whose result
/// would not be finite) leaves `state` untouched.
pub fn step(
    limits: &NonholonomicAccelLimits,
    state: &mut NonholonomicAccelState,
    input: &NonholonomicAccelInput,
    dt: f64,
) -> Result<(), NonholonomicAccelStepError> {
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(NonholonomicAccelStepError::TimeStep { dt });
    }
    check_state(limits, state)?;
    check_input(limits, input)?;
    let next = flow(state, input, dt);
    check_state(limits, &next)?;
    *state = next;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::rk4::rk4_step;
    use aviary_interfaces::math::nalgebra::{Vector3, Vector4};
    use std::f64::consts::{FRAC_PI_2, PI, TAU};

    const SPATIAL: NonholonomicAccelLimits = NonholonomicAccelLimits {
        a_max: 20.0,
        alpha_max: 50.0,
        dims: Dims::Spatial,
    };
    const PLANAR: NonholonomicAccelLimits = NonholonomicAccelLimits {
        dims: Dims::Planar,
        ..SPATIAL
    };

    fn start() -> NonholonomicAccelState {
        NonholonomicAccelState {
            position: Vec3::new(5.0, 12.0, 2.0),
            speed: 1.5,
            angles: [0.3, -0.7],
            rates: [0.2, -0.4],
        }
    }

    fn input(a: f64, alpha: [f64; 2]) -> NonholonomicAccelInput {
        NonholonomicAccelInput {
            acceleration: a,
            angular_acceleration: alpha,
        }
    }

    /// The full model `ẋ = F(x)`, x = (q, v, θ, ψ, Ω_θ, Ω_ψ), under a held `τ`, by
    /// plain RK4 on all eight states: the reference of the exact-in-time step.
    fn reference(
        s: &NonholonomicAccelState,
        u: &NonholonomicAccelInput,
        dt: f64,
        n: u32,
    ) -> NonholonomicAccelState {
        type X = aviary_interfaces::math::nalgebra::SVector<f64, 8>;
        let f = |x: &X| {
            let r = direction([x[4], x[5]]);
            let mut d = X::zeros();
            d.fixed_rows_mut::<3>(0).copy_from(&(r * x[3]));
            d[3] = u.acceleration;
            d[4] = x[6];
            d[5] = x[7];
            d[6] = u.angular_acceleration[0];
            d[7] = u.angular_acceleration[1];
            d
        };
        let mut x = X::from_column_slice(&[
            s.position.x,
            s.position.y,
            s.position.z,
            s.speed,
            s.angles[0],
            s.angles[1],
            s.rates[0],
            s.rates[1],
        ]);
        let h = dt / f64::from(n);
        for _ in 0..n {
            x = rk4_step(&x, h, f);
        }
        NonholonomicAccelState {
            position: Vec3::new(x[0], x[1], x[2]),
            speed: x[3],
            angles: [x[4], x[5]],
            rates: [x[6], x[7]],
        }
    }

    fn distance(a: &NonholonomicAccelState, b: &NonholonomicAccelState) -> f64 {
        let d = |x: [f64; 2], y: [f64; 2]| (x[0] - y[0]).hypot(x[1] - y[1]);
        (a.position - b.position).norm()
            + (a.speed - b.speed).abs()
            + d(a.angles, b.angles)
            + d(a.rates, b.rates)
    }

    #[test]
    fn angle_trig_matches_sin_cos_to_rounding() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut worst: f64 = 0.0;
        for _ in 0..20_000 {
            let base = [rng.random_range(-10.0..10.0), rng.random_range(-1e3..1e3)];
            let trig = AngleTrig::at(base);
            let spread = if rng.random_bool(0.8) {
                SERIES_OFFSET
            } else {
                1.0
            };
            let angles = base.map(|b| b + rng.random_range(-spread..spread));
            let got = trig.direction(angles);
            let want = direction(angles);
            worst = worst.max((got - want).amax());
        }
        assert!(worst < 4e-16, "largest difference {worst:e}");
    }

    #[test]
    fn limits_errors_name_the_field() {
        assert_eq!(SPATIAL.validate(), Ok(()));
        for (limits, name) in [
            (
                NonholonomicAccelLimits {
                    a_max: 0.0,
                    ..SPATIAL
                },
                "a_max",
            ),
            (
                NonholonomicAccelLimits {
                    alpha_max: f64::NAN,
                    ..SPATIAL
                },
                "alpha_max",
            ),
        ] {
            match limits.validate() {
                Err(NonholonomicAccelLimitsError::NotPositive { field, .. }) => {
                    assert_eq!(field, name)
                }
                other => panic!("{name}: {other:?}"),
            }
        }
    }

    #[test]
    fn input_check_refuses_and_names_the_field() {
        let field_of =
            |l: &NonholonomicAccelLimits, i: &NonholonomicAccelInput| match check_input(l, i) {
                Err(NonholonomicAccelInputError::NotFinite { field })
                | Err(NonholonomicAccelInputError::OutOfRange { field, .. }) => field,
                Err(NonholonomicAccelInputError::FlightPathInPlanar { .. }) => {
                    "angular_acceleration[0]"
                }
                other => panic!("{other:?}"),
            };
        assert_eq!(check_input(&SPATIAL, &input(-20.0, [30.0, -40.0])), Ok(()));
        assert_eq!(check_input(&PLANAR, &input(3.0, [0.0, -50.0])), Ok(()));
        for (l, i, name) in [
            (SPATIAL, input(f64::NAN, [0.0; 2]), "acceleration"),
            (SPATIAL, input(20.1, [0.0; 2]), "acceleration"),
            (SPATIAL, input(-f64::INFINITY, [0.0; 2]), "acceleration"),
            (SPATIAL, input(0.0, [f64::NAN, 0.0]), "angular_acceleration"),
            (SPATIAL, input(0.0, [30.0, 40.1]), "angular_acceleration"),
            (PLANAR, input(0.0, [1e-9, 0.0]), "angular_acceleration[0]"),
            (PLANAR, input(0.0, [0.0, 50.1]), "angular_acceleration"),
        ] {
            assert_eq!(field_of(&l, &i), name, "{i:?}");
        }
        let text = check_input(&PLANAR, &input(0.0, [0.5, 0.0]))
            .expect_err("refused")
            .to_string();
        assert!(text.contains("angular_acceleration[0]") && text.contains("dims = 2"));
        // A refused step leaves the state untouched.
        let s0 = start();
        let mut s = s0;
        assert!(step(&SPATIAL, &mut s, &input(21.0, [0.0; 2]), 0.01).is_err());
        assert!(matches!(
            step(&SPATIAL, &mut s, &input(0.0, [0.0; 2]), -0.01),
            Err(NonholonomicAccelStepError::TimeStep { .. })
        ));
        assert!(matches!(
            step(&PLANAR, &mut s, &input(0.0, [0.0; 2]), 0.01),
            Err(NonholonomicAccelStepError::State {
                field: "angles",
                ..
            })
        ));
        assert_eq!(s, s0);
    }

    #[test]
    fn speed_rates_and_angles_are_exact_polynomials() {
        let s0 = start();
        let u = input(-2.0, [0.7, 1.3]);
        let mut s = s0;
        let (n, dt) = (1000, 0.007);
        for _ in 0..n {
            step(&SPATIAL, &mut s, &u, dt).expect("valid");
        }
        let t = dt * f64::from(n);
        assert!((s.speed - (1.5 - 2.0 * t)).abs() < 1e-12);
        for k in 0..2 {
            let a = u.angular_acceleration[k];
            assert!((s.rates[k] - (s0.rates[k] + a * t)).abs() < 1e-12);
            let theta = s0.angles[k] + s0.rates[k] * t + 0.5 * a * t * t;
            assert!((s.angles[k] - theta).abs() < 1e-10, "{k}");
        }
        // Unwrapped: ψ went well past −π … π.
        assert!(s.angles[1] > PI);
    }

    #[test]
    fn one_step_matches_a_fine_reference_with_fifth_order_local_error() {
        let s = start();
        let u = input(1.7, [-3.0, 2.2]);
        // At a 10 ms step (one sub-step) the step agrees with the reference to
        // rounding.
        assert_eq!(substeps(&s, &u, 0.01), 1);
        let e = distance(&flow(&s, &u, 0.01), &reference(&s, &u, 0.01, 4000));
        assert!(e < 1e-11, "{e}");
        // Local error O(dt⁵) of one Simpson/RK4 sub-step: halving dt divides it by
        // ~32. Fast rates, so that the error is well above rounding.
        let fast = NonholonomicAccelState {
            rates: [1.5, -2.5],
            ..s
        };
        let error = |dt: f64| {
            distance(
                &flow_in(&fast, &u, dt, 1),
                &reference(&fast, &u, dt, 20_000),
            )
        };
        let (e1, e2) = (error(0.2), error(0.1));
        let ratio = e1 / e2;
        assert!(e2 > 1e-10, "{e2}");
        assert!((26.0..38.0).contains(&ratio), "ratio {ratio} ({e1}, {e2})");
        // A long step is sub-divided and stays accurate.
        for dt in [0.2, 2.0] {
            assert!(substeps(&fast, &u, dt) > 1);
            let e = distance(&flow(&fast, &u, dt), &reference(&fast, &u, dt, 200_000));
            assert!(e < 1e-8, "dt {dt}: {e}");
        }
    }

    #[test]
    fn the_step_is_rk4_on_the_time_only_position_equation() {
        // RK4 on y = (q, t) with ẏ = (v(t) r(Θ(t)), 1) is what `flow` does (n = 1).
        let s = start();
        let u = input(0.9, [0.4, -1.1]);
        let dt = 0.03;
        assert_eq!(substeps(&s, &u, dt), 1);
        let g = |y: &Vector4<f64>| {
            let (v, angles, _) = at(&s, &u, y[3]);
            let d = direction(angles) * v;
            Vector4::new(d.x, d.y, d.z, 1.0)
        };
        let y = rk4_step(
            &Vector4::new(s.position.x, s.position.y, s.position.z, 0.0),
            dt,
            g,
        );
        let q = Vector3::new(y[0], y[1], y[2]);
        assert!((flow(&s, &u, dt).position - q).norm() < 1e-15);
    }

    #[test]
    fn no_turn_is_an_exact_straight_line() {
        let s0 = NonholonomicAccelState {
            rates: [0.0; 2],
            ..start()
        };
        let r = direction(s0.angles);
        let mut s = s0;
        let u = input(0.5, [0.0; 2]);
        for k in 1..=1000 {
            step(&SPATIAL, &mut s, &u, 0.01).expect("valid");
            let t = 0.01 * f64::from(k);
            let expected = s0.position + r * (1.5 * t + 0.25 * t * t);
            assert!((s.position - expected).norm() < 1e-11, "{k}");
            assert_eq!(s.angles, s0.angles);
        }
    }

    #[test]
    fn a_constant_turn_closes_its_circle() {
        // v and Ω_ψ constant, θ = 0: a circle of radius v/Ω_ψ, closed after 2π/Ω_ψ s.
        for (speed, rate) in [(2.0, 0.5), (1.0, 3.0)] {
            let s0 = NonholonomicAccelState {
                position: Vec3::new(1.0, -2.0, 7.0),
                speed,
                angles: [0.0, 0.4],
                rates: [0.0, rate],
            };
            let radius = speed / rate;
            let centre = s0.position + Vec3::new(-(0.4_f64).sin(), 0.4_f64.cos(), 0.0) * radius;
            let n = 1000;
            let dt = (TAU / rate) / f64::from(n);
            let mut s = s0;
            for _ in 0..n {
                step(&PLANAR, &mut s, &input(0.0, [0.0; 2]), dt).expect("valid");
                assert!(((s.position - centre).norm() - radius).abs() < 1e-9);
                assert_eq!(s.position.z, 7.0);
            }
            assert!((s.position - s0.position).norm() < 1e-9, "{speed} {rate}");
        }
        // The same in 3D at a climb angle: a helix whose horizontal trace closes.
        let s0 = NonholonomicAccelState {
            position: Vec3::zeros(),
            speed: 1.0,
            angles: [0.2, 0.0],
            rates: [0.0, 1.0],
        };
        let mut s = s0;
        let n = 2000;
        for _ in 0..n {
            step(&SPATIAL, &mut s, &input(0.0, [0.0; 2]), TAU / f64::from(n)).expect("valid");
        }
        assert!(s.position.xy().norm() < 1e-9);
        assert!((s.position.z - TAU * 0.2_f64.sin()).abs() < 1e-12);
    }

    #[test]
    fn planar_variant_keeps_the_altitude() {
        let mut s = NonholonomicAccelState {
            position: Vec3::new(0.0, 0.0, 3.25),
            speed: 0.0,
            angles: [0.0, 1.0],
            rates: [0.0, 0.0],
        };
        for k in 0..5000 {
            let alpha = [0.0, (f64::from(k) * 0.01).sin() * 5.0];
            step(
                &PLANAR,
                &mut s,
                &input(2.0 * (f64::from(k) * 0.003).cos(), alpha),
                0.01,
            )
            .expect("valid");
            assert_eq!(s.position.z, 3.25);
            assert_eq!((s.angles[0], s.rates[0]), (0.0, 0.0));
        }
    }

    #[test]
    fn attitude_body_x_is_r_and_rates_match_its_derivative() {
        for angles in [
            [0.0, 0.0],
            [0.3, -0.7],
            [-1.2, 2.5],
            [FRAC_PI_2, 0.4],
            [2.0, -4.0],
        ] {
            let q = attitude(angles);
            assert!(
                (q * Vec3::x() - direction(angles)).norm() < 1e-15,
                "{angles:?}"
            );
            let y = q * Vec3::y();
            assert!(y.z.abs() < 1e-15, "body y level");
            if angles[0].abs() < FRAC_PI_2 {
                assert!((q * Vec3::z()).z > 0.0, "body z up");
            }
            // Finite-difference the attitude along Θ(t) = Θ + Ω t.
            let rates = [0.37, -0.81];
            let h = 1e-6;
            let shifted = |t: f64| attitude([angles[0] + rates[0] * t, angles[1] + rates[1] * t]);
            // q(t+h) = q(t) exp(ω_body h) to first order.
            let dq = shifted(-h).inverse() * shifted(h);
            let omega = dq.scaled_axis() / (2.0 * h);
            assert!(
                (omega - body_rates(angles, rates)).norm() < 1e-8,
                "{angles:?}: {omega} vs {}",
                body_rates(angles, rates)
            );
        }
    }

    #[test]
    fn acceleration_is_the_derivative_of_the_velocity() {
        let s = start();
        let u = input(1.3, [0.6, -0.9]);
        let h = 1e-5;
        let v = |t: f64| {
            let (speed, angles, rates) = at(&s, &u, t);
            velocity(&NonholonomicAccelState {
                speed,
                angles,
                rates,
                ..s
            })
        };
        let fd = (v(h) - v(-h)) / (2.0 * h);
        assert!((fd - acceleration(&s, &u)).norm() < 1e-8);
    }
}
