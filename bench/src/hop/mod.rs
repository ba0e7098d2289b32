//! `aviary-bench bus-hop`: one-way hop latency (ping-pong round trip / 2) and
//! streaming throughput between two processes, for the clock, a 64 KiB and a 1 MiB
//! cloud, over Aviary's bus, bare iceoryx2 and a serialized socket baseline.
//!
//! For each payload and mode, the three transports' links are open at once (each in
//! its own namespace, with its own peer process) and take short turns, rotating the
//! order, so the slow phases of this shared machine hit all of them alike and their
//! ratios stay comparable.

mod aviary;
mod bare;
mod drive;
mod endpoint;
mod socket;

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use aviary_bench::payload::Payload;
use aviary_bench::report::{hop_ratios, HopReport, HopRow};
use aviary_bench::stats::Summary;
use aviary_bench::Transport;
use aviary_interfaces::topics::RunName;

use endpoint::{Endpoint, Mode, Side, Spec};

use crate::process::{
    announce_ready, load_average, pin_to_one_cpu, remove_stale_namespaces, Namespaces, Peer,
};

/// `aviary-bench bus-hop`.
#[derive(Debug, clap::Args)]
pub struct HopArgs {
    /// CI smoke test: tiny iteration counts (seconds). Asserts only that every
    /// transport delivers every message of every size intact, nothing about speed.
    #[arg(long)]
    quick: bool,
    /// Timed round trips (and streamed messages) per transport × payload
    /// [default: 5000, quick: 40].
    #[arg(long, value_name = "N")]
    iterations: Option<usize>,
    /// Write the results as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Let the scheduler place the processes instead of pinning them all to one CPU.
    #[arg(long)]
    no_pin: bool,
}

/// The hidden peer subcommand (`__hop-peer`).
#[derive(Debug, clap::Args)]
pub struct PeerArgs {
    #[arg(long)]
    transport: Transport,
    #[arg(long)]
    payload: Payload,
    #[arg(long, value_enum)]
    mode: Mode,
    #[arg(long)]
    run: String,
    #[arg(long)]
    socket: PathBuf,
    /// Messages to expect (warm-up included).
    #[arg(long)]
    count: usize,
}

/// Iteration counts of one invocation.
#[derive(Debug, Clone, Copy)]
struct Plan {
    /// Timed round trips (and streamed messages) per transport × payload.
    n: usize,
    /// Untimed round trips (and streamed messages) per transport before timing.
    warmup: usize,
    /// Round trips per turn: the transports take turns of this many.
    turn: usize,
    /// Streamed messages per turn.
    stream_turn: usize,
    /// Most messages in flight while streaming.
    window: usize,
}

impl Plan {
    fn new(quick: bool, iterations: Option<usize>) -> Plan {
        let (default, warmup, turn, stream_turn) = if quick {
            (40, 5, 10, 20)
        } else {
            (5000, 100, 50, 200)
        };
        let n = iterations.unwrap_or(default).max(1);
        Plan {
            n,
            warmup,
            turn: turn.min(n),
            stream_turn: stream_turn.min(n),
            window: 4,
        }
    }

    /// Turns of `size` messages that cover `n`, the last one shorter.
    fn turns(&self, size: usize) -> Vec<usize> {
        let mut left = self.n;
        let mut out = Vec::new();
        while left > 0 {
            let t = size.min(left);
            out.push(t);
            left -= t;
        }
        out
    }
}

/// The payloads: the real Clock, a 64 KiB and a 1 MiB cloud.
fn payloads() -> [Payload; 3] {
    [
        Payload::Clock,
        Payload::cloud_of_bytes(64 << 10),
        Payload::cloud_of_bytes(1 << 20),
    ]
}

/// What one transport measured at one payload.
#[derive(Default)]
struct Acc {
    one_way: Vec<u64>,
    stream_messages: u64,
    stream_time: Duration,
}

/// Runs `f` with the endpoint of `spec`'s transport.
fn with_endpoint(
    spec: &Spec,
    ready: &mut dyn FnMut() -> Result<()>,
    f: &mut dyn FnMut(&mut dyn Endpoint) -> Result<()>,
) -> Result<()> {
    match spec.transport {
        Transport::Aviary => aviary::with_endpoint(spec, ready, f),
        Transport::Bare => bare::with_endpoint(spec, ready, f),
        Transport::Socket => socket::with_endpoint(spec, ready, f),
    }
}

/// The driver's spec of `transport` in a fresh namespace, and its peer's arguments.
fn link(
    namespaces: &mut Namespaces,
    transport: Transport,
    payload: Payload,
    mode: Mode,
    count: usize,
) -> Result<(Spec, Vec<String>)> {
    let run = namespaces.fresh()?;
    let root = PathBuf::from(run.root_path());
    std::fs::create_dir_all(&root).with_context(|| format!("create {}", root.display()))?;
    let spec = Spec {
        transport,
        payload,
        mode,
        side: Side::Driver,
        socket: root.join("hop.sock"),
        run,
    };
    let args = [
        "__hop-peer",
        "--transport",
        transport.name(),
        "--payload",
        &payload.to_string(),
        "--mode",
        match mode {
            Mode::PingPong => "ping-pong",
            Mode::Stream => "stream",
        },
        "--run",
        spec.run.as_str(),
        "--socket",
        &spec.socket.display().to_string(),
        "--count",
        &count.to_string(),
    ]
    .map(String::from)
    .to_vec();
    Ok((spec, args))
}

/// Starts a peer and waits until its ports exist.
fn start_peer(slot: &mut Option<Peer>, spec: &Spec, args: &[String]) -> Result<()> {
    let name = format!(
        "{} peer ({:?}, {})",
        spec.transport.label(),
        spec.mode,
        spec.payload.label()
    );
    let mut p = Peer::spawn(&name, args)?;
    p.wait_ready()?;
    *slot = Some(p);
    Ok(())
}

/// The interleaved measurement of one payload in one mode: the three transports'
/// links (each its own namespace and peer process) are open at once and take turns,
/// so slow phases of this shared machine hit them alike.
fn measure(payload: Payload, mode: Mode, plan: &Plan, acc: &mut [Acc; 3]) -> Result<()> {
    let mut namespaces = Namespaces::default();
    let count = plan.warmup + plan.n;
    let [(s0, a0), (s1, a1), (s2, a2)] = Transport::ALL
        .map(|t| link(&mut namespaces, t, payload, mode, count))
        .into_iter()
        .collect::<Result<Vec<_>>>()?
        .try_into()
        .map_err(|_| anyhow::anyhow!("three links"))?;
    let (mut p0, mut p1, mut p2) = (None, None, None);
    let result = with_endpoint(&s0, &mut || start_peer(&mut p0, &s0, &a0), &mut |e0| {
        with_endpoint(&s1, &mut || start_peer(&mut p1, &s1, &a1), &mut |e1| {
            with_endpoint(&s2, &mut || start_peer(&mut p2, &s2, &a2), &mut |e2| {
                let mut eps: [&mut dyn Endpoint; 3] = [&mut *e0, &mut *e1, &mut *e2];
                interleave(&mut eps, mode, plan, acc)
            })
        })
    });
    let mut peers = [p0, p1, p2];
    if let Err(e) = result {
        let states: Vec<String> = peers
            .iter_mut()
            .zip(Transport::ALL)
            .map(|(p, t)| {
                let state = p.as_mut().map_or("not started".into(), |p| p.state());
                format!("{} peer {state}", t.label())
            })
            .collect();
        return Err(e.context(format!(
            "{mode:?} {} ({})",
            payload.label(),
            states.join(", ")
        )));
    }
    for p in peers.into_iter().flatten() {
        p.finish()?;
    }
    Ok(())
}

/// Warm-up, then turns (transport order rotated every turn).
fn interleave(
    eps: &mut [&mut dyn Endpoint; 3],
    mode: Mode,
    plan: &Plan,
    acc: &mut [Acc; 3],
) -> Result<()> {
    for ep in eps.iter_mut() {
        match mode {
            Mode::PingPong => drop(drive::ping_pong(*ep, 0, plan.warmup)?),
            Mode::Stream => drop(drive::stream(*ep, 0, plan.warmup, plan.window)?),
        }
    }
    let size = match mode {
        Mode::PingPong => plan.turn,
        Mode::Stream => plan.stream_turn,
    };
    let mut next = plan.warmup as u64;
    for (k, n) in plan.turns(size).into_iter().enumerate() {
        for j in 0..eps.len() {
            let i = (j + k) % eps.len();
            match mode {
                Mode::PingPong => acc[i].one_way.extend(drive::ping_pong(eps[i], next, n)?),
                Mode::Stream => {
                    acc[i].stream_time += drive::stream(eps[i], next, n, plan.window)?;
                    acc[i].stream_messages += n as u64;
                }
            }
        }
        next += n as u64;
    }
    Ok(())
}

/// `aviary-bench bus-hop`.
pub fn run(args: &HopArgs) -> Result<()> {
    let plan = Plan::new(args.quick, args.iterations);
    remove_stale_namespaces();
    let pinned_cpu = if args.no_pin {
        None
    } else {
        Some(pin_to_one_cpu()?)
    };
    let load_before = load_average();
    let mut rows = Vec::new();
    for payload in payloads() {
        let mut acc: [Acc; 3] = Default::default();
        for mode in [Mode::PingPong, Mode::Stream] {
            measure(payload, mode, &plan, &mut acc)?;
        }
        for (a, transport) in acc.iter_mut().zip(Transport::ALL) {
            let one_way = Summary::of(&mut a.one_way).context("no round trips measured")?;
            rows.push(HopRow::new(
                payload.label(),
                payload.bytes(),
                transport,
                one_way,
                a.stream_messages,
                a.stream_time.as_secs_f64(),
            ));
        }
    }
    let report = HopReport {
        command: std::env::args().collect::<Vec<_>>().join(" "),
        quick: args.quick,
        round_trips: plan.n,
        warmup: plan.warmup,
        turn: plan.turn,
        stream_turn: plan.stream_turn,
        window: plan.window,
        pinned_cpu,
        load_before,
        load_after: load_average(),
        ratios: hop_ratios(&rows),
        rows,
    };
    print!("{}", report.table());
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text + "\n").with_context(|| format!("write {}", path.display()))?;
    }
    Ok(())
}

/// The peer process of one link.
pub fn peer(args: &PeerArgs) -> Result<()> {
    let spec = Spec {
        transport: args.transport,
        payload: args.payload,
        mode: args.mode,
        side: Side::Peer,
        run: RunName::new(&args.run)?,
        socket: args.socket.clone(),
    };
    with_endpoint(&spec, &mut announce_ready, &mut |ep| match args.mode {
        Mode::PingPong => drive::echo(ep, args.count),
        Mode::Stream => drive::sink(ep, args.count),
    })
}
