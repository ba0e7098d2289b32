//! The bounded distributed flocking law of thesis eq. `equ:ch8:control`, one agent, one
//! step:
//!
//! ```text
//! a = f̃ᵀ r(Θ) − k_v tanh(v)
//! α = Θ̈_f − K1 tanh(e_Θ) − K2 tanh(Θ̇ − Θ̇_f),      e_Θ = wrap(Θ − Θ_f)
//! ```
//!
//! with `f̃` the null-space-prioritised field (eq. `equ:ch8:nsbEqFinal`, tasks
//! `{f_OA, f_α, f_G}`, [`crate::null_space`]) and `Θ_f` its orientation (eq.
//! `equ:ch8:f_i_new`, [`crate::orientation`]).
//!
//! # Choices where the printed law is open or would misbehave
//!
//! * `tanh(v)` in place of `sgn(v)`, as remark `rem:ch8:sign_approx` suggests and the
//!   simulations did.
//! * `e_Θ` is wrapped to `(−π, π]` per component: `Θ` is the integrated (unwrapped)
//!   angle, so `Θ − Θ_f` would otherwise make a vehicle unwind whole turns.
//! * `Θ̇_f` and `Θ̈_f` (left open by the thesis) are backward differences over the step
//!   `dt` of the continuity-unwrapped `Θ_f` history kept in [`FlockingMemory`]: zero on
//!   the first step (`Θ̇_f`) and the first two (`Θ̈_f`), then clamped per component to
//!   `theta_f_rate_max` and `theta_f_accel_max`. The clamp keeps `α` bounded when `f̃`
//!   jumps (a neighbour enters, the critical region is entered), where the raw
//!   difference would be up to `π/dt`.
//! * `f_OA` is a task (`f1`) only inside the critical region `‖q_i − q*‖ ≤ C` ("`f^OA`
//!   is only considered whenever the vehicle enters the critical region"); outside,
//!   `f1 = 0` and the obstacle contributes nothing. `q*` is the agent's own proximity
//!   reading ([`AgentState::proximity_point`], none when `proximity_distance` is
//!   infinite). `n_iO` is [`crate::obstacle_direction`]'s half-away, half-around vortex.
//! * The null-space projectors are damped by `nsb_damping` (see [`crate::null_space`],
//!   deviation 2; 0 = the exact projectors, with the corrected `N2`).
//! * `Θ_f` holds its previous value where it is undefined (`f̃ ≈ 0`, or `ψ_f` for a
//!   vertical `f̃`); before any value exists it holds the agent's own `Θ`.
//! * For `m = 2` every vector is projected on the horizontal plane, only the `ψ`
//!   channel is used and `α_θ = 0`, `Θ_f = [0, ψ_f]`.
//!
//! # Bounds (remark after the proof of Theorem `thm:ch8:main_result`)
//!
//! `|a| ≤ |N_i| k_ij + k_G + k_O + k_v` and `|α_k| ≤ theta_f_accel_max + K1_k + K2_k`.
//!
//! # Robustness
//!
//! A non-finite (or absurdly large) own state or step is an error
//! ([`FlockingStepError`]) and leaves the memory untouched; non-finite neighbour
//! positions are ignored (not counted in `|N_i|`); nothing panics.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{AccelerationCommand, AgentState, FlockingState};

use crate::flocking_params::FlockingParams;
use crate::null_space::{null_space_priority, NullSpacePriority};
use crate::obstacle_direction::obstacle_direction;
use crate::orientation::{direction, field_angles, wrap_angle, Dims};
use crate::potentials::{
    goal_force, goal_potential, obstacle_force, separation_force, separation_potential,
    unit_or_zero,
};

/// Own positions and neighbour positions beyond this magnitude [m] are rejected
/// (errors) or ignored (neighbours): their differences could overflow.
pub const MAX_COORDINATE: f64 = 1e9;
/// Largest accepted `|v|` [m/s] and `|Ω|` [rad/s] of the own state.
pub const MAX_RATE: f64 = 1e6;
/// Largest accepted `|Θ|` [rad] (unwrapped angles grow with turns).
pub const MAX_ANGLE: f64 = 1e9;
/// Largest accepted step [s].
pub const MAX_DT: f64 = 60.0;

/// The law's per-agent memory: the `Θ_f` history for the finite differences.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlockingMemory {
    /// `Θ_f` of the last step, continuity-unwrapped [rad].
    theta_f: Option<[f64; 2]>,
    /// `Θ̇_f` of the last step (clamped) [rad/s].
    theta_f_rate: Option<[f64; 2]>,
}

/// Why [`flocking_step`] refused to compute a command.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FlockingStepError {
    /// A field of the agent's own state is not finite or out of range.
    #[error("vehicle {vehicle}: {field} = {value} is not finite or out of range")]
    BadState {
        /// The agent.
        vehicle: u32,
        /// The offending field of [`AgentState`].
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The step is not in `(0, MAX_DT]`.
    #[error("dt = {dt} s must be in (0, {MAX_DT}]")]
    BadStep {
        /// The step [s].
        dt: f64,
    },
    /// The command came out non-finite (only with unvalidated parameters).
    #[error("vehicle {vehicle}: non-finite command (are the parameters validated?)")]
    NonFiniteOutput {
        /// The agent.
        vehicle: u32,
    },
}

/// The forces, potentials and prioritised field of one agent (the `q`-dependent part of
/// the law, before orientation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlockingField {
    /// `f_{i,α}` (eq. `equ:ch8:sep_gradient`).
    pub f_alpha: Vec3,
    /// `f_{i,G}` (eq. `equ:ch8:goal_gradient`).
    pub f_goal: Vec3,
    /// `f_{i,O}` as used: eq. `equ:ch8:obs_gradient` inside the critical region, 0
    /// outside it or with no obstacle sensed.
    pub f_obstacle: Vec3,
    /// The null-space priority of `{f_OA, f_α, f_G}` (`f̃ = priority.field`).
    pub priority: NullSpacePriority,
    /// `U_{i,α} + U_{i,G}` (eqs. `equ:ch8:U_i_ca` and the softplus `U_G`; the thesis
    /// defines no `U_O` for a vortex field).
    pub potential: f64,
    /// Neighbours used (`|N_i|`).
    pub neighbours: usize,
    /// Whether the agent is in an obstacle's critical region (`f_OA` active).
    pub in_critical_region: bool,
}

fn valid_neighbour(q: &Vec3) -> bool {
    q.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)
}

/// The forces and `f̃` of agent `own` given its neighbours' positions (already
/// restricted to `N_i`; non-finite ones are skipped). Expects a checked `own` (see
/// [`flocking_step`]).
pub fn flocking_field(
    params: &FlockingParams,
    own: &AgentState,
    neighbours: &[Vec3],
) -> FlockingField {
    let dims = params.dims();
    let q = dims.project(own.position());
    let used: Vec<Vec3> = neighbours
        .iter()
        .filter(|q| valid_neighbour(q))
        .map(|&q| dims.project(q))
        .collect();
    let f_alpha = separation_force(q, &used, params.k_ij, params.d_ij);
    let u_alpha = separation_potential(q, &used, params.k_ij, params.d_ij);
    let q_g = dims.project(Vec3::from(params.goal_center));
    let f_goal = goal_force(q, q_g, params.goal_radius, params.k_g, params.gamma_goal);
    let u_goal = goal_potential(q, q_g, params.goal_radius, params.k_g, params.gamma_goal);

    let q_star = Vec3::from(own.proximity_point);
    let sensed = own.proximity_distance.is_finite() && valid_neighbour(&q_star);
    let away = q - dims.project(q_star);
    let distance = away.norm();
    let in_critical_region = sensed && distance <= params.c;
    let f_obstacle = if in_critical_region {
        let heading = direction(own.angles, dims);
        let n_o = obstacle_direction(away, unit_or_zero(q_g - q), heading, dims);
        obstacle_force(distance, params.c, params.k_o, params.gamma_obstacle, n_o)
    } else {
        Vec3::zeros()
    };
    FlockingField {
        f_alpha,
        f_goal,
        f_obstacle,
        priority: null_space_priority(f_obstacle, f_alpha, f_goal, params.nsb_damping),
        potential: u_alpha + u_goal,
        neighbours: used.len(),
        in_critical_region,
    }
}

fn check_state(own: &AgentState) -> Result<(), FlockingStepError> {
    let bad = |field, value| FlockingStepError::BadState {
        vehicle: own.vehicle,
        field,
        value,
    };
    let within = |x: f64, max: f64| x.is_finite() && x.abs() <= max;
    for (field, x) in ["position.x", "position.y", "position.z"]
        .into_iter()
        .zip(own.position)
    {
        if !within(x, MAX_COORDINATE) {
            return Err(bad(field, x));
        }
    }
    if !within(own.speed, MAX_RATE) {
        return Err(bad("speed", own.speed));
    }
    for (field, x) in ["angles[0]", "angles[1]"].into_iter().zip(own.angles) {
        if !within(x, MAX_ANGLE) {
            return Err(bad(field, x));
        }
    }
    for (field, x) in ["angle_rates[0]", "angle_rates[1]"]
        .into_iter()
        .zip(own.angle_rates)
    {
        if !within(x, MAX_RATE) {
            return Err(bad(field, x));
        }
    }
    // +inf is "no obstacle"; NaN is a sensor fault.
    if own.proximity_distance.is_nan() {
        return Err(bad("proximity_distance", own.proximity_distance));
    }
    Ok(())
}

/// One step of eq. `equ:ch8:control` for agent `own` with neighbour positions
/// `neighbours` (its `N_i`, sorted by vehicle index for reproducibility) over the step
/// `dt` [s]: the command and what the law computed. Updates `memory` only on success.
pub fn flocking_step(
    params: &FlockingParams,
    memory: &mut FlockingMemory,
    own: &AgentState,
    neighbours: &[Vec3],
    dt: f64,
) -> Result<(AccelerationCommand, FlockingState), FlockingStepError> {
    check_state(own)?;
    if !(dt.is_finite() && dt > 0.0 && dt <= MAX_DT) {
        return Err(FlockingStepError::BadStep { dt });
    }
    let dims = params.dims();
    let field = flocking_field(params, own, neighbours);
    let f_tilde = field.priority.field;

    // Θ_f, unwrapped for continuity with the last step.
    let own_angles = match dims {
        Dims::Two => [0.0, own.angles[1]],
        Dims::Three => own.angles,
    };
    let previous = memory.theta_f.unwrap_or(own_angles);
    let wrapped = field_angles(f_tilde, previous, dims);
    let unwrapped = [0, 1].map(|k| previous[k] + wrap_angle(wrapped[k] - previous[k]));
    let clamp = |x: f64, max: f64| x.clamp(-max, max);
    let rate = match memory.theta_f {
        Some(last) => [0, 1].map(|k| clamp((unwrapped[k] - last[k]) / dt, params.theta_f_rate_max)),
        None => [0.0; 2],
    };
    let accel = match memory.theta_f_rate {
        Some(last) => [0, 1].map(|k| clamp((rate[k] - last[k]) / dt, params.theta_f_accel_max)),
        None => [0.0; 2],
    };

    let heading = direction(own.angles, dims);
    let a = f_tilde.dot(&heading) - params.k_v * own.speed.tanh();
    let mut alpha = [0, 1].map(|k| {
        let e = wrap_angle(own.angles[k] - wrapped[k]);
        let e_rate = own.angle_rates[k] - rate[k];
        accel[k] - params.k1[k] * e.tanh() - params.k2[k] * e_rate.tanh()
    });
    if dims == Dims::Two {
        alpha[0] = 0.0;
    }
    if !(a.is_finite() && alpha.iter().all(|x| x.is_finite())) {
        return Err(FlockingStepError::NonFiniteOutput {
            vehicle: own.vehicle,
        });
    }
    // A rate exists only from the second step on (the first is a placeholder 0).
    memory.theta_f_rate = memory.theta_f.map(|_| rate);
    memory.theta_f = Some(unwrapped);

    let command = AccelerationCommand {
        vehicle: own.vehicle,
        pad: 0,
        acceleration: a,
        angular_acceleration: alpha,
    };
    let state = FlockingState {
        vehicle: own.vehicle,
        neighbours: u32::try_from(field.neighbours).unwrap_or(u32::MAX),
        potential: field.potential,
        field: f_tilde.into(),
        f_alpha: field.f_alpha.into(),
        f_goal: field.f_goal.into(),
        f_obstacle: field.f_obstacle.into(),
        xi_norm: field.priority.xi.norm(),
        theta_f: wrapped,
        theta_f_rate: rate,
        theta_f_accel: accel,
    };
    Ok((command, state))
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::msgs::NO_PROXIMITY;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;
    use std::f64::consts::PI;

    fn state(q: Vec3, speed: f64, angles: [f64; 2], rates: [f64; 2]) -> AgentState {
        AgentState {
            vehicle: 0,
            position: q.into(),
            speed,
            angles,
            angle_rates: rates,
            proximity_distance: NO_PROXIMITY,
            ..AgentState::default()
        }
    }

    fn random_state(rng: &mut Pcg64) -> AgentState {
        let mut s = state(
            Vec3::new(
                rng.random_range(-50.0..100.0),
                rng.random_range(-50.0..100.0),
                rng.random_range(-50.0..100.0),
            ),
            rng.random_range(-5.0..5.0),
            [rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0)],
            [rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)],
        );
        if rng.random_bool(0.5) {
            let offset = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * rng.random_range(0.0..8.0);
            s.proximity_point = (s.position() + offset).into();
            s.proximity_distance = offset.norm();
        }
        s
    }

    fn random_neighbours(rng: &mut Pcg64, own: Vec3) -> Vec<Vec3> {
        let n = rng.random_range(0..8);
        (0..n)
            .map(|_| {
                own + Vec3::new(
                    rng.random_range(-15.0..15.0),
                    rng.random_range(-15.0..15.0),
                    rng.random_range(-15.0..15.0),
                )
            })
            .collect()
    }

    fn random_params(rng: &mut Pcg64) -> FlockingParams {
        let p = FlockingParams {
            k_ij: rng.random_range(0.1..2.0),
            k_g: rng.random_range(0.1..2.0),
            k_o: rng.random_range(0.1..2.0),
            k_v: rng.random_range(0.1..5.0),
            k1: [rng.random_range(0.1..3.0), rng.random_range(0.1..3.0)],
            k2: [rng.random_range(0.1..3.0), rng.random_range(0.1..3.0)],
            dims: if rng.random_bool(0.3) { 2 } else { 3 },
            ..FlockingParams::default()
        };
        assert_eq!(p.validate(), Ok(()));
        p
    }

    /// The bounds remark: `|a| ≤ |N_i| k_ij + k_G + k_O + k_v` and each `|α_k|` ≤
    /// `theta_f_accel_max + K1_k + K2_k`, over random states, neighbourhoods,
    /// obstacles, gains and histories.
    #[test]
    fn commands_respect_the_control_bounds() {
        let mut rng = Pcg64::seed_from_u64(60);
        for _ in 0..3000 {
            let p = random_params(&mut rng);
            let mut memory = FlockingMemory::default();
            for _ in 0..4 {
                let own = random_state(&mut rng);
                let nb = random_neighbours(&mut rng, own.position());
                let (cmd, fs) = flocking_step(&p, &mut memory, &own, &nb, 0.1).expect("step");
                let bound = nb.len() as f64 * p.k_ij + p.k_g + p.k_o + p.k_v;
                assert!(
                    cmd.acceleration.abs() <= bound,
                    "{} > {bound}",
                    cmd.acceleration
                );
                for k in 0..2 {
                    let b = p.theta_f_accel_max + p.k1[k] + p.k2[k];
                    assert!(cmd.angular_acceleration[k].abs() <= b);
                    assert!(fs.theta_f_rate[k].abs() <= p.theta_f_rate_max);
                    assert!(fs.theta_f_accel[k].abs() <= p.theta_f_accel_max);
                    assert!(fs.theta_f[k] > -PI && fs.theta_f[k] <= PI);
                }
                // The record is consistent: f̃ = f + ξ and ‖ξ‖ ≤ ‖f_α‖ + ‖f_G‖.
                let f = Vec3::from(fs.f_alpha) + Vec3::from(fs.f_goal) + Vec3::from(fs.f_obstacle);
                let xi = Vec3::from(fs.field) - f;
                assert!((xi.norm() - fs.xi_norm).abs() < 1e-9);
                assert!(
                    fs.xi_norm
                        <= Vec3::from(fs.f_alpha).norm() + Vec3::from(fs.f_goal).norm() + 1e-12
                );
                assert_eq!(fs.neighbours as usize, nb.len());
                if p.dims == 2 {
                    assert_eq!(cmd.angular_acceleration[0], 0.0);
                    assert_eq!((fs.theta_f[0], fs.field[2]), (0.0, 0.0));
                }
            }
        }
    }

    #[test]
    fn first_steps_have_zero_derivatives_then_finite_differences() {
        let p = FlockingParams::default();
        let mut memory = FlockingMemory::default();
        let own = state(Vec3::new(0.0, 0.0, 80.0), 0.0, [0.0, 0.0], [0.0, 0.0]);
        let (_, s0) = flocking_step(&p, &mut memory, &own, &[], 0.1).expect("step");
        assert_eq!((s0.theta_f_rate, s0.theta_f_accel), ([0.0; 2], [0.0; 2]));
        // Goal along +x +y: ψ_f = π/4, θ_f = 0.
        assert!((s0.theta_f[1] - PI / 4.0).abs() < 1e-12 && s0.theta_f[0].abs() < 1e-12);
        // Move so that ψ_f turns by a small known angle.
        let own1 = state(Vec3::new(0.5, 0.0, 80.0), 0.0, [0.0, 0.0], [0.0, 0.0]);
        let (_, s1) = flocking_step(&p, &mut memory, &own1, &[], 0.1).expect("step");
        let turn = s1.theta_f[1] - s0.theta_f[1];
        assert!((s1.theta_f_rate[1] - turn / 0.1).abs() < 1e-12);
        assert_eq!(s1.theta_f_accel, [0.0; 2]);
        let (_, s2) = flocking_step(&p, &mut memory, &own1, &[], 0.1).expect("step");
        assert_eq!(s2.theta_f_rate, [0.0; 2]);
        assert!((s2.theta_f_accel[1] - (0.0 - s1.theta_f_rate[1]) / 0.1).abs() < 1e-9);
    }

    #[test]
    fn theta_f_is_unwrapped_across_pi_and_jumps_are_clamped() {
        let p = FlockingParams {
            goal_center: [0.0, 0.0, 0.0],
            goal_radius: 1.0,
            ..FlockingParams::default()
        };
        // The goal direction crosses ψ = ±π between two steps: a small turn, not 2π/dt.
        let mut memory = FlockingMemory::default();
        let a = state(Vec3::new(50.0, 0.01, 0.0), 0.0, [0.0, 0.0], [0.0, 0.0]);
        let b = state(Vec3::new(50.0, -0.01, 0.0), 0.0, [0.0, 0.0], [0.0, 0.0]);
        let (_, sa) = flocking_step(&p, &mut memory, &a, &[], 0.1).expect("step");
        let (_, sb) = flocking_step(&p, &mut memory, &b, &[], 0.1).expect("step");
        assert!(sa.theta_f[1] < -PI + 0.01 && sb.theta_f[1] > PI - 0.01);
        assert!(sb.theta_f_rate[1].abs() < 0.01, "{}", sb.theta_f_rate[1]);
        // A neighbour appears right in front and flips f̃: the raw rate would be
        // ≈ π/dt; the clamp holds it and α stays bounded.
        let mut memory = FlockingMemory::default();
        let own = state(Vec3::new(50.0, 0.0, 0.0), 0.0, [0.0, PI], [0.0, 0.0]);
        let (_, s0) = flocking_step(&p, &mut memory, &own, &[], 0.1).expect("step");
        let close = [Vec3::new(49.5, 0.0, 0.0), Vec3::new(49.5, 0.1, 0.0)];
        let (cmd, s1) = flocking_step(&p, &mut memory, &own, &close, 0.1).expect("step");
        assert!(wrap_angle(s1.theta_f[1] - s0.theta_f[1]).abs() > 2.0);
        assert_eq!(s1.theta_f_rate[1].abs(), p.theta_f_rate_max);
        let (_, s2) = flocking_step(&p, &mut memory, &own, &close, 0.1).expect("step");
        assert!(s2.theta_f_accel[1].abs() <= p.theta_f_accel_max);
        assert!(cmd.angular_acceleration[1].abs() <= p.theta_f_accel_max + p.k1[1] + p.k2[1]);
    }

    #[test]
    fn orientation_error_is_wrapped() {
        let p = FlockingParams::default();
        for turns in [-3.0, -1.0, 0.0, 2.0, 1000.0] {
            let mut memory = FlockingMemory::default();
            // Goal straight along +x from here (level): Θ_f = [0, 0].
            let own = state(
                Vec3::new(0.0, 50.0, 80.0),
                0.0,
                [0.0, 2.0 * PI * turns],
                [0.0, 0.0],
            );
            let (cmd, s) = flocking_step(&p, &mut memory, &own, &[], 0.1).expect("step");
            assert!(s.theta_f[1].abs() < 1e-12);
            // Aligned up to whole turns: no correction, full push along r.
            assert!(cmd.angular_acceleration[1].abs() < 1e-9, "{turns}: {cmd:?}");
            assert!((cmd.acceleration - Vec3::from(s.field).norm()).abs() < 1e-9);
        }
        // 0.5 rad off after five whole turns: corrected by 0.5 rad, not 10π + 0.5.
        let mut memory = FlockingMemory::default();
        let own = state(
            Vec3::new(0.0, 50.0, 80.0),
            0.0,
            [0.0, 2.0 * PI * 5.0 + 0.5],
            [0.0, 0.0],
        );
        let (cmd, _) = flocking_step(&p, &mut memory, &own, &[], 0.1).expect("step");
        assert!(cmd.angular_acceleration[1] < 0.0);
    }

    #[test]
    fn speed_is_damped_against_its_sign() {
        let p = FlockingParams::default();
        let mut rng = Pcg64::seed_from_u64(61);
        for _ in 0..1000 {
            // Deep inside the goal with no neighbours: f̃ ≈ 0, so a ≈ −k_v tanh(v).
            let v = rng.random_range(-3.0..3.0);
            let own = state(Vec3::new(50.0, 50.0, 80.0 + 0.5), v, [0.3, 1.0], [0.0, 0.0]);
            let (cmd, _) =
                flocking_step(&p, &mut FlockingMemory::default(), &own, &[], 0.1).expect("step");
            assert!(cmd.acceleration * v <= 0.0);
            assert!((cmd.acceleration + p.k_v * v.tanh()).abs() < 1e-3);
        }
    }

    #[test]
    fn obstacle_force_acts_only_inside_the_critical_region() {
        let p = FlockingParams::default();
        for (distance, active) in [
            (p.c + 0.01, false),
            (p.c - 0.01, true),
            (1.0, true),
            (20.0, false),
        ] {
            let mut own = state(Vec3::new(0.0, 0.0, 0.0), 1.0, [0.0, 0.0], [0.0, 0.0]);
            own.proximity_point = [distance, 0.0, 0.0];
            own.proximity_distance = distance;
            let f = flocking_field(&p, &own, &[]);
            assert_eq!(f.in_critical_region, active);
            if active {
                // Away from the obstacle (it is on +x), and the top task survives: f̃'s
                // component along it is ‖f_OA‖ up to the damping's leak (1 − w1).
                assert!(f.f_obstacle.x < 0.0);
                let along = f.priority.field.dot(&f.f_obstacle.normalize());
                let leak = (1.0 - f.priority.weights[0]) * (f.f_alpha.norm() + f.f_goal.norm());
                assert!((along - f.f_obstacle.norm()).abs() <= leak + 1e-12);
                assert!(f.priority.weights[0] > 0.96);
            } else {
                assert_eq!(f.f_obstacle, Vec3::zeros());
                assert_eq!(f.priority.field, f.f_alpha + (f.priority.n2_f3));
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors_or_ignored_never_panics() {
        let p = FlockingParams::default();
        let good = state(Vec3::new(1.0, 2.0, 3.0), 0.5, [0.1, 0.2], [0.0, 0.0]);
        let mut memory = FlockingMemory::default();
        for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e300] {
            for k in 0..7 {
                let mut s = good;
                match k {
                    0 => s.position[1] = bad,
                    1 => s.speed = bad,
                    2 => s.angles[0] = bad,
                    3 => s.angle_rates[1] = bad,
                    4 => s.proximity_distance = f64::NAN,
                    5 => {
                        // A non-finite proximity point: no obstacle.
                        s.proximity_point = [bad, 0.0, 0.0];
                        s.proximity_distance = 1.0;
                        assert!(flocking_step(&p, &mut memory, &s, &[], 0.1).is_ok());
                        continue;
                    }
                    _ => {
                        assert!(flocking_step(&p, &mut memory, &good, &[], bad).is_err());
                        continue;
                    }
                }
                let before = memory;
                assert!(
                    flocking_step(&p, &mut memory, &s, &[], 0.1).is_err(),
                    "{k} {bad}"
                );
                assert_eq!(memory, before);
            }
        }
        for dt in [0.0, -0.1, 1e3] {
            assert!(matches!(
                flocking_step(&p, &mut memory, &good, &[], dt),
                Err(FlockingStepError::BadStep { .. })
            ));
        }
        // Non-finite and coincident neighbours are skipped or harmless.
        let nb = [
            Vec3::new(f64::NAN, 0.0, 0.0),
            Vec3::new(f64::INFINITY, 0.0, 0.0),
            good.position(),
            Vec3::new(3.0, 2.0, 3.0),
        ];
        let (cmd, s) = flocking_step(&p, &mut memory, &good, &nb, 0.1).expect("step");
        assert_eq!(s.neighbours, 2);
        assert!(cmd.acceleration.is_finite());
        // Unvalidated parameters give an error, not NaN commands.
        let broken = FlockingParams { k_v: f64::NAN, ..p };
        assert!(matches!(
            flocking_step(&broken, &mut memory, &good, &[], 0.1),
            Err(FlockingStepError::NonFiniteOutput { .. })
        ));
    }
}
