//! The SMC law (100 Hz) flying the simulator's quadrotor: geometric attitude
//! controller and RK4 dynamics at 1 kHz, `research_1kg` preset.

use aviary_control::{step as smc_step, ReferencePoint, SmcParams, VehicleKinematics};
use aviary_interfaces::math::{e3, Vec3};
use aviary_sim::dynamics::{
    step as dyn_step, AttitudeController, AttitudeGains, AttitudeSetpoint, QuadrotorParams,
    QuadrotorState,
};

const DT: f64 = 1e-3;
/// Dynamics steps per SMC evaluation (1 kHz / 100 Hz).
const DECIMATION: usize = 10;

struct Run {
    /// Position error ‖p_r − p‖ [m] at every dynamics step.
    errors: Vec<f64>,
    /// Vehicle position [m] at every dynamics step.
    positions: Vec<Vec3>,
    /// Largest tilt of body z from world up [rad].
    max_tilt: f64,
    final_state: QuadrotorState,
}

fn fly(start: Vec3, seconds: f64, reference: impl Fn(f64) -> ReferencePoint) -> Run {
    let vehicle = QuadrotorParams::research_1kg();
    let smc = SmcParams::thesis(vehicle.mass).with_thrust_limits(0.0, vehicle.max_thrust());
    assert_eq!(smc.validate(), Ok(()));
    let attitude = AttitudeController::new(AttitudeGains::research_1kg());
    let mut state = QuadrotorState::hover_at(start, &vehicle);
    let mut setpoint = AttitudeSetpoint::new(vehicle.mass * vehicle.gravity, state.attitude);
    let mut run = Run {
        errors: Vec::new(),
        positions: Vec::new(),
        max_tilt: 0.0,
        final_state: state,
    };
    let steps = (seconds / DT).round() as usize;
    for k in 0..steps {
        let t = k as f64 * DT;
        if k % DECIMATION == 0 {
            let kin = VehicleKinematics {
                position: state.position,
                velocity: state.velocity,
                attitude: state.attitude,
            };
            let out = smc_step(&smc, &kin, &reference(t));
            setpoint = AttitudeSetpoint::new(out.thrust, out.attitude);
        }
        let cmd = attitude.rotor_commands(&vehicle, &state, &setpoint);
        dyn_step(&vehicle, &mut state, &cmd, DT).expect("valid step");
        assert!(state.is_finite(), "diverged at t = {t}: {state:?}");
        run.errors
            .push((reference(t + DT).position - state.position).norm());
        run.positions.push(state.position);
        run.max_tilt = run.max_tilt.max((state.attitude * e3()).z.acos());
    }
    run.final_state = state;
    run
}

fn max_after(errors: &[f64], seconds: f64) -> f64 {
    let from = (seconds / DT).round() as usize;
    errors[from..].iter().cloned().fold(0.0, f64::max)
}

#[test]
fn hover_then_one_metre_step_horizontal() {
    let start = Vec3::new(0.0, 0.0, 1.0);
    let goal = Vec3::new(1.0, 0.0, 1.0);
    let run = fly(start, 10.0, |_| ReferencePoint::hover(goal, 0.0));
    assert!(run.errors[0] > 0.99, "starts 1 m away");
    assert!(
        max_after(&run.errors, 6.0) < 5e-3,
        "{}",
        max_after(&run.errors, 6.0)
    );
    assert!(
        max_after(&run.errors, 9.0) < 1e-3,
        "{}",
        max_after(&run.errors, 9.0)
    );
    // Real closed-loop poles (−μK₁, −μK₂): no overshoot to speak of, altitude held.
    let peak_x = run.positions.iter().map(|p| p.x).fold(f64::MIN, f64::max);
    assert!(peak_x < goal.x + 0.01, "overshoot {} m", peak_x - goal.x);
    let sag = run
        .positions
        .iter()
        .map(|p| (p.z - goal.z).abs())
        .fold(0.0, f64::max);
    assert!(sag < 0.02, "altitude deviation {sag} m");
    assert!(
        run.max_tilt < 15f64.to_radians(),
        "{}",
        run.max_tilt.to_degrees()
    );
}

#[test]
fn hover_then_one_metre_step_vertical_with_yaw() {
    let start = Vec3::new(0.0, 0.0, 1.0);
    let goal = Vec3::new(0.0, 0.0, 2.0);
    let yaw = 0.8;
    let run = fly(start, 6.0, |_| ReferencePoint::hover(goal, yaw));
    assert!(
        max_after(&run.errors, 3.0) < 2e-3,
        "{}",
        max_after(&run.errors, 3.0)
    );
    let peak_z = run.positions.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    assert!(peak_z < goal.z + 0.01, "overshoot {} m", peak_z - goal.z);
    let x_b = run.final_state.attitude * Vec3::x();
    let yaw_err = x_b.y.atan2(x_b.x) - yaw;
    assert!(
        yaw_err.abs() < 0.1f64.to_radians(),
        "{}°",
        yaw_err.to_degrees()
    );
}

#[test]
fn tracks_a_straight_line_at_half_a_metre_per_second() {
    let start = Vec3::new(0.0, 0.0, 1.0);
    let velocity = Vec3::new(0.5, 0.0, 0.0);
    let line = move |t: f64| ReferencePoint {
        position: start + velocity * t,
        velocity,
        acceleration: Vec3::zeros(),
        yaw: 0.0,
    };
    let run = fly(start, 12.0, line);
    // Starts at rest, 0.5 m/s behind; converges onto the line.
    assert!(
        max_after(&run.errors, 4.0) < 0.01,
        "{}",
        max_after(&run.errors, 4.0)
    );
    assert!(
        max_after(&run.errors, 8.0) < 1e-3,
        "{}",
        max_after(&run.errors, 8.0)
    );
    assert!((run.final_state.velocity - velocity).norm() < 1e-3);
}

#[test]
fn tracks_a_climbing_diagonal_line_with_yaw() {
    let start = Vec3::new(1.0, -1.0, 1.0);
    let velocity = Vec3::new(0.3, 0.35, 0.1).normalize() * 0.5;
    let line = move |t: f64| ReferencePoint {
        position: start + velocity * t,
        velocity,
        acceleration: Vec3::zeros(),
        yaw: 0.8,
    };
    let run = fly(start, 12.0, line);
    assert!(
        max_after(&run.errors, 8.0) < 1e-3,
        "{}",
        max_after(&run.errors, 8.0)
    );
    let x_b = run.final_state.attitude * Vec3::x();
    assert!((x_b.y.atan2(x_b.x) - 0.8).abs() < 0.1f64.to_radians());
}
