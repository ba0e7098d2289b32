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
mod tests;
