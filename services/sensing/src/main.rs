//! The sensing process: for every cloud of every vehicle, the nearest obstacle (d, ḋ,
//! nearest point) and the safe direction i_T, published as `Perception` stamped with
//! the cloud's frame. Blocks on the clouds' events; exits on the final clock.

use anyhow::{Context, Result};
use aviary_interfaces::bus::{exit_on_error, ProcessContext};
use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{Header, Perception, State};
use aviary_interfaces::roles::Role;
use aviary_interfaces::schedule::InputQueue;
use aviary_sensing::{perceive, CloudInput, SensingParams, SensingState};

fn main() {
    exit_on_error("aviary-sensing", run());
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Sensing).context("sensing start-up")?;
    let t = &ctx.topics;
    let n = t.vehicles();
    let clock = ctx.bus.subscriber(&t.clock())?;
    let clouds = (0..n)
        .map(|v| ctx.bus.cloud_subscriber(&t.cloud(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let states = (0..n)
        .map(|v| ctx.bus.subscriber(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    // A vehicle whose perception is granted to a custom process is its business.
    let mut out = (0..n)
        .map(|v| ctx.owned_publisher(&t.perception(v)))
        .collect::<Result<Vec<_>, _>>()?;

    let mut params = Vec::new();
    for v in &ctx.scenario.vehicles {
        let mut p = SensingParams::default();
        p.max_range = p.max_range.min(v.camera.range_max);
        p.safe_direction.override_direction = v.i_t.map(Vec3::from);
        p.validate()
            .with_context(|| format!("sensing parameters of vehicle `{}`", v.name))?;
        params.push(p);
    }
    let goals: Vec<Vec3> = ctx
        .scenario
        .vehicles
        .iter()
        .map(|v| Vec3::from(v.goal))
        .collect();
    let mut state: Vec<SensingState> = (0..n).map(|_| SensingState::default()).collect();
    let mut latest: Vec<InputQueue<State>> = (0..n).map(|_| InputQueue::default()).collect();

    let mut points: Vec<[f32; 3]> = Vec::new();
    let inputs = clouds.iter().map(|c| c.listener()).collect();
    ctx.serve(&clock, inputs, || -> Result<()> {
        for v in 0..n as usize {
            let Some(out) = out[v].as_mut() else {
                continue;
            };
            loop {
                // States before each cloud: every state up to a cloud's frame was sent
                // before that cloud, so draining right before receiving the cloud has
                // them all — even when more clouds arrived while one was processed.
                states[v].drain(|s| latest[v].push(s.header.frame, s))?;
                let mut header = None;
                let got = clouds[v].receive_with(|h, pts| {
                    points.clear();
                    points.extend(pts.iter().map(|p| [p.x, p.y, p.z]));
                    header = Some(*h);
                })?;
                let Some(h) = header.filter(|_| got) else {
                    break;
                };
                let frame = h.header.frame;
                let vehicle_state = latest[v].latest_until(frame);
                let (position, velocity) = match &vehicle_state {
                    Some(s) => (s.position(), s.velocity()),
                    None => (Vec3::from(h.sensor_position), Vec3::zeros()),
                };
                let p = perceive(
                    &mut state[v],
                    &params[v],
                    &CloudInput {
                        points: &points,
                        sensor_pose: h.sensor_pose(),
                        vehicle_position: position,
                        vehicle_velocity: velocity,
                        goal: goals[v],
                        stamp: h.header.stamp_ns as f64 * 1e-9,
                    },
                );
                out.publish(Perception {
                    header: Header::new(v as u32, frame, h.header.stamp_ns, 0),
                    distance: p.d,
                    distance_rate: p.d_dot,
                    nearest_point: p.nearest_point.into(),
                    safe_direction: p.safe_direction.into(),
                    cloud_points: p.cloud_points as u32,
                    obstacle_seen: u32::from(p.obstacle_seen),
                })?;
            }
        }
        Ok(())
    })
}
