//! The sensing process: one perception pipeline per vehicle, of the kind `[sensing]`
//! names ([`aviary_sensing::pipelines`]), in a [`SensingNode`] (no IPC; the in-process
//! runner steps the same node); for every cloud of every vehicle it steps the pipeline
//! and publishes, stamped with the cloud's frame, first the pipeline's extra
//! message (`Obstacles` of the `ellipsoids` pipeline), then `Perception`, which the
//! lockstep waits for. Blocks on the clouds' events; exits on the final clock.

use anyhow::{ensure, Context, Result};
use aviary_interfaces::bus::{exit_on_error, ProcessContext};
use aviary_interfaces::roles::Role;
use aviary_sensing::pipelines::ELLIPSOIDS;
use aviary_sensing::SensingNode;

fn main() {
    exit_on_error("aviary-sensing", run());
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Sensing).context("sensing start-up")?;
    let t = &ctx.topics;
    let n = t.vehicles();
    let mut node = SensingNode::new(&ctx.scenario).context("perception pipelines")?;
    ensure!(
        node.vehicles() == n as usize,
        "{} pipelines for {n} vehicles",
        node.vehicles()
    );
    let clock = ctx.bus.subscriber(&t.clock())?;
    let clouds = (0..n)
        .map(|v| ctx.bus.cloud_subscriber(&t.cloud(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let states = (0..n)
        .map(|v| ctx.bus.subscriber(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    // A vehicle whose perception is granted to a custom process is its business.
    let mut perception_out = (0..n)
        .map(|v| ctx.owned_publisher(&t.perception(v)))
        .collect::<Result<Vec<_>, _>>()?;
    // The `obstacles` rows exist only for the `ellipsoids` pipeline.
    let mut obstacles_out = (0..n)
        .map(|v| match node.kind(v as usize) {
            Some(ELLIPSOIDS) => ctx.owned_publisher(&t.obstacles(v)),
            _ => Ok(None),
        })
        .collect::<Result<Vec<_>, _>>()?;

    let mut points: Vec<[f32; 3]> = Vec::new();
    let inputs = clouds.iter().map(|c| c.listener()).collect();
    ctx.serve(&clock, inputs, || -> Result<()> {
        for v in 0..n as usize {
            if perception_out[v].is_none() && obstacles_out[v].is_none() {
                continue;
            }
            loop {
                let mut header = None;
                let got = clouds[v].receive_with(|h, pts| {
                    points.clear();
                    points.extend(pts.iter().map(|p| [p.x, p.y, p.z]));
                    header = Some(*h);
                })?;
                let Some(h) = header.filter(|_| got) else {
                    break;
                };
                // States after the cloud: the sim publishes every state up to a cloud's
                // frame before that cloud, so once the cloud is in, so are they. (Draining
                // before receiving raced: a state and its cloud published between the two
                // steps gave the cloud the previous state.)
                let mut pushed = Ok(());
                states[v].drain(|s| pushed = pushed.and(node.push_state(v, s)))?;
                pushed?;
                let out = node.process(v, &h, &points)?;
                // Obstacles first: the lockstep moves on once Perception has arrived.
                if let (Some(publisher), Some(msg)) = (obstacles_out[v].as_mut(), out.obstacles) {
                    publisher.publish(msg)?;
                }
                if let Some(publisher) = perception_out[v].as_mut() {
                    publisher.publish(out.perception)?;
                }
            }
        }
        Ok(())
    })
}
