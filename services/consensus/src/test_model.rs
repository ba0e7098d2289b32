//! Test support: the ch8 kinematic model (eq. `equ:ch8:model`) integrated over one
//! step with the command held, and seeded initial swarms.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{AccelerationCommand, AgentState, NO_PROXIMITY};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::orientation::{direction, Dims};

/// `n` agents drawn uniformly in the box `[min, max]`, each at least `separation` [m]
/// from those before it, at rest with random headings (level).
pub fn initial_states(
    n: usize,
    seed: u64,
    min: [f64; 3],
    max: [f64; 3],
    separation: f64,
) -> Vec<AgentState> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut states: Vec<AgentState> = Vec::with_capacity(n);
    while states.len() < n {
        let q = Vec3::new(
            rng.random_range(min[0]..=max[0]),
            rng.random_range(min[1]..=max[1]),
            rng.random_range(min[2]..=max[2]),
        );
        if states
            .iter()
            .any(|s| (s.position() - q).norm() < separation)
        {
            continue;
        }
        states.push(AgentState {
            vehicle: states.len() as u32,
            position: q.into(),
            angles: [0.0, rng.random_range(-3.0..3.0)],
            proximity_distance: NO_PROXIMITY,
            ..AgentState::default()
        });
    }
    states
}

/// One step `dt` of `q̇ = v r(Θ)`, `Θ̇ = Ω`, `v̇ = a`, `Ω̇ = α` with `a`, `α` held: `v`,
/// `Ω`, `Θ` exactly, `q` by Simpson's rule over 16 sub-intervals of the exact
/// `v(t) r(Θ(t))`.
pub fn integrate(s: &mut AgentState, c: &AccelerationCommand, dt: f64, dims: Dims) {
    let (v0, a) = (s.speed, c.acceleration);
    let at = |t: f64| -> Vec3 {
        let angles = [0, 1]
            .map(|k| s.angles[k] + s.angle_rates[k] * t + 0.5 * c.angular_acceleration[k] * t * t);
        (v0 + a * t) * direction(angles, dims)
    };
    let m = 16;
    let h = dt / m as f64;
    let mut sum = at(0.0) + at(dt);
    for j in 1..m {
        sum += at(j as f64 * h) * if j % 2 == 1 { 4.0 } else { 2.0 };
    }
    let q = s.position() + sum * (h / 3.0);
    s.position = q.into();
    for k in 0..2 {
        s.angles[k] += s.angle_rates[k] * dt + 0.5 * c.angular_acceleration[k] * dt * dt;
        s.angle_rates[k] += c.angular_acceleration[k] * dt;
    }
    s.speed = v0 + a * dt;
    s.velocity = (s.speed * direction(s.angles, dims)).into();
}
