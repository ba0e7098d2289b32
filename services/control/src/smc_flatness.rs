//! The thesis' sliding-mode trajectory-tracking law on the differentially flat
//! quadrotor model: reference (p_r, v_r, a_r, ψ_r) and vehicle state in, collective
//! thrust and desired attitude out (for the onboard attitude controller).
//!
//! Thesis ch7 §Control:
//!
//! ```text
//! e_c = p_r − p,  e_V = v_r − v                                  (eq. `errors`)
//! σ   = e_V + K₁ tanh(μ e_c)                                     (eq. `slidingsurface`)
//! σ̇   = a_r − v̇ + μ K₁ (e_V ⊙ sech²(μ e_c))                      (eq. `Sdot`)
//! a_cmd = a_r + g e₃ + μ K₁ (e_V ⊙ sech²(μ e_c)) + K₂ tanh(μ σ)   (eq. `acc_cmd`)
//! ```
//!
//! With v̇ = −g e₃ + T R e₃ and T R e₃ = a_cmd this gives σ̇ = −K₂ tanh(μσ)
//! (eq. `Sdot_final`). Then z_B,des, R_des ([`crate::flatness`]) and the
//! mass-normalised thrust T = a_cmdᵀ R e₃ (eq. `thrustInput`, with the *current* R),
//! collective thrust F = m T.

use aviary_interfaces::math::{e3, Quat, Vec3};

use crate::flatness::{desired_attitude, thrust_direction};
use crate::kinematics::{ReferencePoint, VehicleKinematics};
use crate::smc_params::SmcParams;

/// What one evaluation of the law commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Collective thrust F = m T [N] along the current body z, clamped to
    /// [`SmcParams::thrust_min`, `SmcParams::thrust_max`].
    pub thrust: f64,
    /// Desired attitude R_des, body → world.
    pub attitude: Quat,
    /// Command acceleration a_cmd of eq. (ch7 `acc_cmd`) [m/s²], world ENU, before any
    /// tilt limit (it includes + g e₃: hover is a_cmd = g e₃).
    pub a_cmd: Vec3,
    /// Sliding variable σ of eq. (ch7 `slidingsurface`) [m/s], world ENU.
    pub sigma: Vec3,
    /// True when the tilt limit or the thrust limits changed the command, so the plant
    /// no longer follows eq. (ch7 `Sdot_final`) exactly.
    pub limited: bool,
}

/// sech²(x) = 1 − tanh²(x), finite for every finite x.
fn sech2(x: f64) -> f64 {
    let t = x.tanh();
    1.0 - t * t
}

/// Sliding variable σ = e_V + K₁ tanh(μ e_c) (thesis eq. ch7 `slidingsurface`) [m/s].
pub fn sliding_variable(params: &SmcParams, e_c: &Vec3, e_v: &Vec3) -> Vec3 {
    e_v + params.k1.component_mul(&(e_c * params.mu).map(f64::tanh))
}

/// Command acceleration a_cmd (thesis eq. ch7 `acc_cmd`) [m/s²] and σ [m/s].
pub fn command_acceleration(
    params: &SmcParams,
    vehicle: &VehicleKinematics,
    reference: &ReferencePoint,
) -> (Vec3, Vec3) {
    let mu = params.mu;
    let e_c = reference.position - vehicle.position;
    let e_v = reference.velocity - vehicle.velocity;
    let sigma = sliding_variable(params, &e_c, &e_v);
    let surface_rate = params
        .k1
        .component_mul(&e_v.component_mul(&(e_c * mu).map(sech2)))
        * mu;
    let reaching = params.k2.component_mul(&(sigma * mu).map(f64::tanh));
    let a_cmd = reference.acceleration + e3() * params.gravity + surface_rate + reaching;
    (a_cmd, sigma)
}

/// One evaluation of the tracking law; pure, no state kept between calls.
///
/// Degenerate cases give finite output: ‖a_cmd‖ ≈ 0 (free fall commanded) gives a
/// level R_des and the minimum thrust; z_B,des parallel to the heading x_C takes the
/// heading from y_C ([`desired_attitude`]); a negative projection a_cmd · R e₃
/// (vehicle tilted away) gives the minimum thrust. Non-finite inputs give non-finite
/// a_cmd/σ but a level attitude and finite thrust.
pub fn step(
    params: &SmcParams,
    vehicle: &VehicleKinematics,
    reference: &ReferencePoint,
) -> ControlOutput {
    let (a_cmd, sigma) = command_acceleration(params, vehicle, reference);
    let z_des = thrust_direction(&a_cmd, params.max_tilt);
    let unlimited = a_cmd.norm();
    // The acceleration actually asked for: a_cmd itself unless the tilt limit moved
    // its direction, then its component along the allowed z_B,des.
    let tilted = unlimited > 0.0 && (a_cmd / unlimited - z_des).norm() > 1e-12;
    let a_used = if tilted {
        z_des * a_cmd.dot(&z_des).max(0.0)
    } else {
        a_cmd
    };
    let body_z = vehicle.attitude * e3();
    let specific = a_used.dot(&body_z);
    let wanted = params.mass * specific;
    let thrust = if wanted.is_finite() {
        wanted.clamp(params.thrust_min, params.thrust_max)
    } else {
        params.thrust_min
    };
    ControlOutput {
        thrust,
        attitude: desired_attitude(&z_des, finite_or_zero(reference.yaw)),
        a_cmd,
        sigma,
        limited: tilted || thrust != wanted,
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::math::Mat3;

    const MASS: f64 = 1.3;

    fn params() -> SmcParams {
        SmcParams::thesis(MASS)
    }

    /// A smooth 3D reference (circle in xy, bobbing z, turning yaw) with exact
    /// derivatives.
    fn reference(t: f64) -> ReferencePoint {
        let (r, w) = (2.0, 0.5);
        ReferencePoint {
            position: Vec3::new(r * (w * t).cos(), r * (w * t).sin(), 1.0 + 0.3 * t.sin()),
            velocity: Vec3::new(-r * w * (w * t).sin(), r * w * (w * t).cos(), 0.3 * t.cos()),
            acceleration: Vec3::new(
                -r * w * w * (w * t).cos(),
                -r * w * w * (w * t).sin(),
                -0.3 * t.sin(),
            ),
            yaw: 0.5 * t,
        }
    }

    fn vehicle(position: Vec3, velocity: Vec3, attitude: Quat) -> VehicleKinematics {
        VehicleKinematics {
            position,
            velocity,
            attitude,
        }
    }

    fn off_reference() -> VehicleKinematics {
        vehicle(
            Vec3::new(1.2, 0.4, 0.5),
            Vec3::new(-0.3, 0.8, 0.2),
            Quat::from_euler_angles(0.1, -0.2, 0.4),
        )
    }

    #[test]
    fn hover_reference_gives_g_and_level() {
        let p = params();
        let here = Vec3::new(1.0, 2.0, 3.0);
        for yaw in [0.0, 1.0, -2.0] {
            let out = step(
                &p,
                &vehicle(here, Vec3::zeros(), Quat::identity()),
                &ReferencePoint::hover(here, yaw),
            );
            assert!((out.thrust - MASS * p.gravity).abs() < 1e-12);
            assert!((out.a_cmd - e3() * p.gravity).norm() < 1e-12);
            assert!(out.sigma.norm() < 1e-15);
            let want = Quat::from_axis_angle(&Vec3::z_axis(), yaw);
            assert!(out.attitude.angle_to(&want) < 1e-9, "{yaw}");
            assert!(!out.limited);
        }
    }

    #[test]
    fn thrust_and_attitude_reproduce_a_cmd() {
        let p = params();
        for t in [0.0, 1.0, 2.5, 7.0] {
            let r = reference(t);
            let first = step(&p, &off_reference(), &r);
            // The vehicle already at R_des: m⁻¹ F R_des e₃ = a_cmd.
            let v = VehicleKinematics {
                attitude: first.attitude,
                ..off_reference()
            };
            let out = step(&p, &v, &r);
            let realised = out.attitude * e3() * (out.thrust / MASS);
            assert!(
                (realised - out.a_cmd).norm() < 1e-12,
                "{realised} vs {}",
                out.a_cmd
            );
            // Elsewhere the thrust is the projection on the current body z.
            let proj = first.a_cmd.dot(&(off_reference().attitude * e3())) * MASS;
            assert!((first.thrust - proj).abs() < 1e-12);
        }
    }

    #[test]
    fn r_des_is_proper_rotation_with_heading() {
        let p = params();
        for t in [0.0, 0.7, 3.0, 9.0] {
            let r = reference(t);
            let out = step(&p, &off_reference(), &r);
            let m = out.attitude.to_rotation_matrix().into_inner();
            assert!((m.transpose() * m - Mat3::identity()).norm() < 1e-12);
            assert!((m.determinant() - 1.0).abs() < 1e-12);
            assert!((m.column(2) - out.a_cmd.normalize()).norm() < 1e-12);
            let x_c = Vec3::new(r.yaw.cos(), r.yaw.sin(), 0.0);
            assert!(m.column(1).dot(&x_c).abs() < 1e-12);
            assert!(m.column(0).dot(&x_c) > 0.0);
        }
    }

    /// Point-mass plant with perfect attitude: v̇ = (F/m) R_des e₃ − g e₃.
    fn plant_acceleration(p: &SmcParams, out: &ControlOutput) -> Vec3 {
        out.attitude * e3() * (out.thrust / p.mass) - e3() * p.gravity
    }

    #[test]
    fn sigma_obeys_sdot_final() {
        // σ̇ from a central difference along the closed-loop flow equals
        // −K₂ tanh(μσ) (thesis eq. ch7 `Sdot_final`).
        let p = SmcParams {
            mu: 0.8,
            ..params()
        };
        let h = 1e-5;
        for t in [0.0, 1.5, 4.0] {
            let v0 = off_reference();
            let out = step(&p, &v0, &reference(t));
            let v0 = VehicleKinematics {
                attitude: out.attitude,
                ..v0
            };
            let out = step(&p, &v0, &reference(t));
            let acc = plant_acceleration(&p, &out);
            let at = |dt: f64| {
                let v = VehicleKinematics {
                    position: v0.position + v0.velocity * dt + acc * (0.5 * dt * dt),
                    velocity: v0.velocity + acc * dt,
                    attitude: v0.attitude,
                };
                step(&p, &v, &reference(t + dt)).sigma
            };
            let sigma_dot = (at(h) - at(-h)) / (2.0 * h);
            let want = -p.k2.component_mul(&(out.sigma * p.mu).map(f64::tanh));
            assert!((sigma_dot - want).norm() < 1e-6, "{sigma_dot} vs {want}");
            assert!(want.norm() > 0.1, "the case must be off the surface");
        }
    }

    #[test]
    fn point_mass_tracks_moving_reference() {
        // Closed loop of the law with the point-mass plant, RK4 at 1 kHz (law evaluated
        // inside each stage: the continuous-time loop).
        let p = params();
        let f = |t: f64, x: &(Vec3, Vec3)| {
            let v = vehicle(x.0, x.1, Quat::identity());
            let first = step(&p, &v, &reference(t));
            let v = VehicleKinematics {
                attitude: first.attitude,
                ..v
            };
            (x.1, plant_acceleration(&p, &step(&p, &v, &reference(t))))
        };
        let dt = 1e-3;
        let mut x = (Vec3::new(0.5, -1.0, 0.0), Vec3::zeros());
        let start = (x.0 - reference(0.0).position).norm();
        let mut t = 0.0;
        for _ in 0..15_000 {
            let k1 = f(t, &x);
            let s = |k: &(Vec3, Vec3), a: f64| (x.0 + k.0 * a, x.1 + k.1 * a);
            let k2 = f(t + 0.5 * dt, &s(&k1, 0.5 * dt));
            let k3 = f(t + 0.5 * dt, &s(&k2, 0.5 * dt));
            let k4 = f(t + dt, &s(&k3, dt));
            x.0 += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (dt / 6.0);
            x.1 += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (dt / 6.0);
            t += dt;
        }
        let r = reference(t);
        let e = (x.0 - r.position).norm();
        assert!(start > 1.0);
        assert!(e < 1e-4, "position error after 15 s: {e}");
        assert!((x.1 - r.velocity).norm() < 1e-4);
    }

    #[test]
    fn zero_command_is_finite() {
        // a_r = −g e₃ at zero error: a_cmd = 0 (free fall).
        let p = params();
        let here = Vec3::new(0.0, 0.0, 5.0);
        let r = ReferencePoint {
            acceleration: -e3() * p.gravity,
            ..ReferencePoint::hover(here, 0.3)
        };
        let out = step(&p, &vehicle(here, Vec3::zeros(), Quat::identity()), &r);
        assert!(out.a_cmd.norm() < 1e-12);
        assert_eq!(out.thrust, p.thrust_min);
        assert!(out.attitude.coords.iter().all(|c| c.is_finite()));
        assert!((out.attitude * e3() - e3()).norm() < 1e-12);
    }

    #[test]
    fn horizontal_command_along_heading_is_finite() {
        // a_cmd = (g, 0, 0) with ψ_r = 0: z_B,des ∥ x_C.
        let p = params();
        let here = Vec3::zeros();
        let r = ReferencePoint {
            acceleration: Vec3::new(p.gravity, 0.0, -p.gravity),
            ..ReferencePoint::hover(here, 0.0)
        };
        let out = step(&p, &vehicle(here, Vec3::zeros(), Quat::identity()), &r);
        assert!((out.a_cmd - Vec3::new(p.gravity, 0.0, 0.0)).norm() < 1e-12);
        let m = out.attitude.to_rotation_matrix().into_inner();
        assert!(m.iter().all(|c| c.is_finite()));
        assert!((m.determinant() - 1.0).abs() < 1e-12);
        assert!((m.column(2) - Vec3::x()).norm() < 1e-12);
    }

    #[test]
    fn limits_are_applied_and_reported() {
        let p = params()
            .with_max_tilt(5f64.to_radians())
            .with_thrust_limits(1.0, 15.0);
        let out = step(
            &p,
            &vehicle(Vec3::zeros(), Vec3::zeros(), Quat::identity()),
            &ReferencePoint::hover(Vec3::new(10.0, 0.0, 10.0), 0.0),
        );
        assert!(out.limited);
        let tilt = (out.attitude * e3()).z.acos();
        assert!(
            (tilt - 5f64.to_radians()).abs() < 1e-9,
            "{}",
            tilt.to_degrees()
        );
        assert!(out.thrust <= 15.0);
        let out = step(
            &p,
            &vehicle(Vec3::zeros(), Vec3::zeros(), Quat::identity()),
            &ReferencePoint::hover(Vec3::zeros(), 0.0),
        );
        assert!(!out.limited);
    }
}
