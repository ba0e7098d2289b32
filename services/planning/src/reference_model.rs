//! The chapter-5 reference model (thesis eq. `equ:ch5:model3D`) and its exact-heading
//! integration.
//!
//! ```text
//! ṗ_r = V s_r            ‖s_r‖ = 1
//! ṡ_r = Ω                s_r·Ω = 0, ‖Ω‖ ≤ Ω_max   (eqs. constraints1–2)
//! V̇   = c_v tanh(μ (V₀ − V))
//! v_r = V s_r
//! a_r = c_v tanh(μ (V₀ − V)) s_r + V Ω
//! ```
//!
//! [`ReferenceState::advance`] holds `V₀` and `Ω` constant over the step (zero-order hold)
//! and integrates without Euler error in heading or speed:
//! * heading: `s_r` turns in the plane span{s_r, Ω} by the angle ‖Ω‖dt, i.e. it is rotated
//!   about the axis `s_r × Ω/‖Ω‖` (the angular velocity whose cross product with `s_r` is
//!   `Ω`). This is exact for a constant turn rate in a fixed plane and keeps ‖s_r‖ = 1;
//! * speed: closed form of `V̇ = c_v tanh(μ(V₀−V))` — with `u = μ(V₀−V)`,
//!   `sinh u(t) = sinh u(0) · e^{−μ c_v t}` — exact and unconditionally stable for any dt;
//! * position: Simpson's rule on `V(t) s_r(t)` (error O(dt⁵) per step).

use aviary_interfaces::math::Vec3;

/// Above this |μ(V₀−V)| `tanh` equals ±1 to double precision, so `V̇ = ±c_v` is integrated
/// linearly (keeps `sinh` far from overflow).
const LINEAR_SPEED_REGION: f64 = 20.0;

/// Constants of the speed equation of eq. `equ:ch5:model3D`. `Copy`; both must be > 0
/// (checked by `Ch5Params::validate`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceModel {
    /// `c_v` [m/s²]: maximum magnitude of the speed rate V̇.
    pub c_v: f64,
    /// `μ` [1/(m/s)]: steepness of `tanh` around 0.
    pub mu: f64,
}

impl ReferenceModel {
    /// `V̇ = c_v tanh(μ (V₀ − V))` [m/s²].
    pub fn speed_rate(&self, v0: f64, speed: f64) -> f64 {
        self.c_v * (self.mu * (v0 - speed)).tanh()
    }

    /// Exact solution `V(t)` [m/s] of `V̇ = c_v tanh(μ(V₀ − V))` from `V(0) = speed` with
    /// constant `V₀`, for `t ≥ 0` [s].
    pub fn speed_after(&self, v0: f64, speed: f64, t: f64) -> f64 {
        let rate = self.mu * self.c_v;
        let mut u = self.mu * (v0 - speed);
        let mut t = t;
        if u.abs() > LINEAR_SPEED_REGION {
            // tanh(u) = ±1 here: V moves linearly at c_v until |u| = LINEAR_SPEED_REGION.
            let t_linear = (u.abs() - LINEAR_SPEED_REGION) / rate;
            if t <= t_linear {
                return speed + self.c_v * u.signum() * t;
            }
            u = LINEAR_SPEED_REGION * u.signum();
            t -= t_linear;
        }
        let u_t = (u.sinh() * (-rate * t).exp()).asinh();
        v0 - u_t / self.mu
    }
}

/// State of the reference model: `p_r`, `s_r`, `V`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceState {
    /// `p_r` [m], world ENU.
    pub position: Vec3,
    /// `s_r` [-], unit heading (direction of `v_r`), world ENU.
    pub heading: Vec3,
    /// `V` [m/s], linear speed along `s_r`.
    pub speed: f64,
}

impl ReferenceState {
    /// Initial conditions of the thesis remark after eq. `equ:ch5:model3D`:
    /// `p_r(0) = p(0)`, `V(0) = ‖v(0)‖`, `s_r(0) = v(0)/V(0)`; when hovering
    /// (`‖v(0)‖ ≤ hover_speed` [m/s]) `s_r(0) = (p_goal − p(0))/‖·‖` instead, and `+x` if
    /// the vehicle already sits on the goal. Inputs are assumed finite.
    pub fn from_vehicle(position: Vec3, velocity: Vec3, goal: Vec3, hover_speed: f64) -> Self {
        let speed = velocity.norm();
        let heading = if speed > hover_speed {
            velocity / speed
        } else {
            let to_goal = goal - position;
            let n = to_goal.norm();
            if n > 0.0 {
                to_goal / n
            } else {
                Vec3::x()
            }
        };
        Self {
            position,
            heading,
            speed,
        }
    }

    /// `v_r = V s_r` [m/s], world ENU.
    pub fn velocity(&self) -> Vec3 {
        self.heading * self.speed
    }

    /// `a_r = c_v tanh(μ(V₀ − V)) s_r + V Ω` [m/s²], world ENU, with the part of `Ω`
    /// along `s_r` removed (see [`perpendicular_rate`]).
    pub fn acceleration(&self, model: &ReferenceModel, v0: f64, omega: &Vec3) -> Vec3 {
        let omega = perpendicular_rate(&self.heading, omega);
        self.heading * model.speed_rate(v0, self.speed) + omega * self.speed
    }

    /// The state after `dt` [s] with `V₀` [m/s] and `Ω` [1/s] held constant.
    /// A non-finite or non-positive `dt` returns the state unchanged.
    pub fn advance(&self, model: &ReferenceModel, v0: f64, omega: &Vec3, dt: f64) -> Self {
        if !(dt.is_finite() && dt > 0.0) {
            return *self;
        }
        let omega = perpendicular_rate(&self.heading, omega);
        let turn_rate = omega.norm();
        let turn_dir = if turn_rate > 0.0 {
            omega / turn_rate
        } else {
            Vec3::zeros()
        };
        let heading_at = |t: f64| {
            let angle = turn_rate * t;
            self.heading * angle.cos() + turn_dir * angle.sin()
        };
        let speed_at = |t: f64| model.speed_after(v0, self.speed, t);
        let (s_mid, s_end) = (heading_at(0.5 * dt), heading_at(dt));
        let (v_mid, v_end) = (speed_at(0.5 * dt), speed_at(dt));
        let position = self.position
            + (self.heading * self.speed + s_mid * (4.0 * v_mid) + s_end * v_end) * (dt / 6.0);
        Self {
            position,
            // The rotation preserves the norm; the division only removes round-off.
            heading: s_end / s_end.norm(),
            speed: v_end,
        }
    }
}

/// `Ω − (Ω·s_r) s_r`: the part of `Ω` that satisfies constraint `s_r·Ω = 0`
/// (eq. `equ:ch5:constraints1`); the laws already produce it, this guards round-off.
pub fn perpendicular_rate(heading: &Vec3, omega: &Vec3) -> Vec3 {
    omega - heading * heading.dot(omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: ReferenceModel = ReferenceModel { c_v: 4.0, mu: 5.0 };

    #[test]
    fn closed_form_speed_matches_fine_integration() {
        for &(v0, v) in &[(0.5, 0.0), (0.0, 0.5), (0.5, 12.0), (30.0, 0.0)] {
            let exact = MODEL.speed_after(v0, v, 0.3);
            let mut x = v;
            let h = 1e-5;
            for _ in 0..30_000 {
                let k1 = MODEL.speed_rate(v0, x);
                let k2 = MODEL.speed_rate(v0, x + 0.5 * h * k1);
                let k3 = MODEL.speed_rate(v0, x + 0.5 * h * k2);
                let k4 = MODEL.speed_rate(v0, x + h * k3);
                x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            assert!((exact - x).abs() < 1e-9, "v0={v0} v={v}: {exact} vs {x}");
        }
    }

    #[test]
    fn hovering_start_heads_to_goal() {
        let s = ReferenceState::from_vehicle(
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.01, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 1.0),
            0.05,
        );
        assert!((s.heading - Vec3::y()).norm() < 1e-15);
        assert!((s.speed - 0.01).abs() < 1e-15);
        let moving = ReferenceState::from_vehicle(
            Vec3::zeros(),
            Vec3::new(0.0, 0.0, -0.4),
            Vec3::new(5.0, 0.0, 0.0),
            0.05,
        );
        assert!((moving.heading + Vec3::z()).norm() < 1e-15);
        assert!((moving.speed - 0.4).abs() < 1e-15);
    }
}
