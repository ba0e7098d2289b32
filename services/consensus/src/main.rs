//! The consensus process `g` of a swarm run (`--group g`): hosts the agents of its
//! range (`[consensus] agents_per_process`) and wires a [`ConsensusNode`] to the
//! bus: `swarm/state` in → its part of `swarm/beacon` out; every part of
//! `swarm/beacon` in → its parts of `swarm/flocking` and `swarm/acceleration` out.
//! Blocks on events (WaitSet); exits on the final clock or SIGINT/SIGTERM.

use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use aviary_consensus::consensus_node::ConsensusNode;
use aviary_consensus::laws::{self, flocking_setup};
use aviary_interfaces::bus::{exit_on_error, waitset, ProcessContext, WaitOutcome, Waiter};
use aviary_interfaces::msgs::{ConsensusStats, Header, SwarmHeader, RUN_LEVEL};
use aviary_interfaces::roles::Role;

fn main() {
    exit_on_error("aviary-consensus", run());
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Consensus).context("consensus start-up")?;
    let sc = &ctx.scenario;
    let t = &ctx.topics;
    let g = ctx.args.group.unwrap_or(0);
    let groups = sc.consensus_groups();
    let Some(&(first, count)) = groups.get(g) else {
        bail!(
            "--group {g}: the scenario has {} consensus processes",
            groups.len()
        );
    };
    if sc.strategy.kind != laws::FLOCKING {
        bail!("no multi-agent law `{}`", sc.strategy.kind);
    }
    let setup = flocking_setup(sc).context("the flocking law")?;
    let n = t.vehicles();
    let period = sc.period_frames(sc.rates.planning_hz);
    let max_pending = sc.lockstep.max_lag_frames as usize + 16;
    let mut node = ConsensusNode::new(&setup, first, count, n, period, max_pending)?;

    // Subscribers (and their listeners) first, then the publishers.
    let clock = ctx.bus.subscriber(&t.clock())?;
    let states = ctx.bus.slice_subscriber(&t.swarm_state())?;
    let beacons_in = ctx.bus.slice_subscriber(&t.beacons())?;
    let mut beacons_out = ctx.bus.slice_publisher(&t.beacons())?;
    let mut records_out = ctx.bus.slice_publisher(&t.flocking())?;
    let mut commands_out = ctx.bus.slice_publisher(&t.accelerations())?;
    let mut stats_out = ctx.bus.publisher(&t.consensus_stats())?;

    let ws = waitset()?;
    let waiter = Waiter::new(
        &ws,
        vec![clock.listener(), states.listener(), beacons_in.listener()],
    )?;
    ctx.notify_ready()?;
    let part = |frame: u64, stamp: u64| {
        SwarmHeader::part(Header::new(RUN_LEVEL, frame, stamp, 0), first, count, n)
    };
    let mut stats = ConsensusStats {
        group: g as u32,
        first,
        count,
        ..ConsensusStats::default()
    };
    // When this process's beacons of the waiting step went out.
    let mut beacons_sent: Option<Instant> = None;
    let ns = |t: Instant| t.elapsed().as_nanos() as u64;
    loop {
        if waiter.wait(Duration::from_secs(3600))? == WaitOutcome::Terminate {
            return Ok(());
        }
        let mut final_seen = false;
        clock.drain(|c| final_seen |= c.is_final())?;
        loop {
            let mut res = Ok(None);
            let mut stamp = (0, 0);
            let t0 = Instant::now();
            let got = states.receive_with(|h, s| {
                stamp = (h.header.frame, h.header.stamp_ns);
                res = node.on_states(h, s);
            })?;
            if let Some(b) = res? {
                beacons_out.send(part(stamp.0, stamp.1), &b)?;
                stats.beacons_ns += ns(t0);
                beacons_sent = Some(Instant::now());
            }
            if !got {
                break;
            }
        }
        loop {
            let mut res = Ok(None);
            let mut joined_at = None;
            let got = beacons_in.receive_with(|h, b| {
                res = node.on_beacons_timed(h, b, &mut joined_at);
            })?;
            if let Some(out) = res? {
                if let (Some(sent), Some(joined)) = (beacons_sent.take(), joined_at) {
                    stats.fanout_ns += joined.duration_since(sent).as_nanos() as u64;
                    stats.law_ns += ns(joined);
                }
                let t0 = Instant::now();
                records_out.send(part(out.frame, out.stamp_ns), &out.records)?;
                commands_out.send(part(out.frame, out.stamp_ns), &out.commands)?;
                stats.publish_ns += ns(t0);
                stats.steps += 1;
                stats.header = Header::new(RUN_LEVEL, out.frame, out.stamp_ns, 0);
                stats_out.publish(stats)?;
            }
            if !got {
                break;
            }
        }
        if final_seen {
            return Ok(());
        }
    }
}
