//! Classical fourth-order Runge–Kutta step for any vector-space state.

use std::ops::{Add, Mul};

/// One RK4 step of ẋ = f(x) over `dt`:
/// x⁺ = x + dt/6 (k₁ + 2k₂ + 2k₃ + k₄). Local error O(dt⁵), global O(dt⁴).
/// `f` is time-invariant; hold inputs constant over the step (zero-order hold).
pub fn rk4_step<S, F>(x: &S, dt: f64, f: F) -> S
where
    S: Clone + Add<Output = S> + Mul<f64, Output = S>,
    F: Fn(&S) -> S,
{
    let k1 = f(x);
    let k2 = f(&(x.clone() + k1.clone() * (0.5 * dt)));
    let k3 = f(&(x.clone() + k2.clone() * (0.5 * dt)));
    let k4 = f(&(x.clone() + k3.clone() * dt));
    x.clone() + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::math::nalgebra::Vector2;

    /// Harmonic oscillator: global error at t = 1 must drop ~16× when dt halves.
    #[test]
    fn fourth_order_on_oscillator() {
        let f = |x: &Vector2<f64>| Vector2::new(x[1], -x[0]);
        let error = |n: usize| {
            let dt = 1.0 / n as f64;
            let mut x = Vector2::new(1.0, 0.0);
            for _ in 0..n {
                x = rk4_step(&x, dt, f);
            }
            (x - Vector2::new(1.0_f64.cos(), -1.0_f64.sin())).norm()
        };
        let ratio = error(10) / error(20);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}
