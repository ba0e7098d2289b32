//! The control process: the SMC + differential-flatness tracking controller for every
//! vehicle. At each control frame k it takes the state of k and the reference of the
//! last planning frame ≤ k and publishes the attitude-thrust command stamped k (the
//! sim waits for it). Blocks on events; exits on the final clock.

use anyhow::{Context, Result};
use aviary_control::{step, ReferencePoint, SmcParams, VehicleKinematics};
use aviary_interfaces::bus::{exit_on_error, ProcessContext};
use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{quat_to_array, AttitudeThrust, Header, State, TrajectoryReference};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::ControlConfig;
use aviary_interfaces::schedule::{Schedule, StepJoin};
use aviary_sim::scene::preset_params;

/// Tilt limit of the tracking controller [deg].
const MAX_TILT_DEG: f64 = 35.0;

fn main() {
    exit_on_error("aviary-control", run());
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Control).context("control start-up")?;
    let t = &ctx.topics;
    let sc = &ctx.scenario;
    let schedule = Schedule::new(sc);
    let n = t.vehicles();
    let ControlConfig::SmcFlatness(gains) = &sc.control;
    let params: Vec<SmcParams> = sc
        .vehicles
        .iter()
        .map(|v| {
            let vp = preset_params(v.preset);
            let mut p = SmcParams::thesis(vp.mass)
                .with_max_tilt(MAX_TILT_DEG.to_radians())
                .with_thrust_limits(0.0, vp.max_thrust());
            p.k1 = Vec3::from(gains.c1);
            p.k2 = Vec3::from(gains.c2);
            p.mu = gains.mu;
            p.validate()
                .map(|_| p)
                .with_context(|| format!("controller parameters of vehicle `{}`", v.name))
        })
        .collect::<Result<_>>()?;

    let clock = ctx.bus.subscriber(&t.clock())?;
    let states = (0..n)
        .map(|v| ctx.bus.subscriber(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let refs = (0..n)
        .map(|v| ctx.bus.subscriber(&t.reference(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut cmds = (0..n)
        .map(|v| ctx.bus.publisher(&t.command(v)))
        .collect::<Result<Vec<_>, _>>()?;

    let mut joins: Vec<StepJoin<State, TrajectoryReference>> = (0..n)
        .map(|_| StepJoin::new(schedule.control_period, schedule.planning_period))
        .collect();
    let mut inputs: Vec<_> = states.iter().map(|s| s.listener()).collect();
    inputs.extend(refs.iter().map(|s| s.listener()));

    ctx.serve(&clock, inputs, || -> Result<()> {
        for v in 0..n as usize {
            states[v].drain(|s| joins[v].push_trigger(s.header.frame, s))?;
            refs[v].drain(|r| joins[v].push_input(r.header.frame, r))?;
            while let Some((k, s, r)) = joins[v].next_step() {
                let out = step(
                    &params[v],
                    &VehicleKinematics {
                        position: s.position(),
                        velocity: s.velocity(),
                        attitude: s.attitude(),
                    },
                    &ReferencePoint {
                        position: Vec3::from(r.position),
                        velocity: Vec3::from(r.velocity),
                        acceleration: Vec3::from(r.acceleration),
                        yaw: r.yaw,
                    },
                );
                cmds[v].publish(AttitudeThrust {
                    header: Header::new(v as u32, k, s.header.stamp_ns, 0),
                    thrust: out.thrust,
                    attitude: quat_to_array(&out.attitude),
                    body_rate: [0.0; 3],
                })?;
            }
        }
        Ok(())
    })
}
