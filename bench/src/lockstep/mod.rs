//! `aviary-bench lockstep`: per-frame time of the lockstep chain
//! sim → sensing → planning → control → sim (4 processes, Aviary's bus, the real
//! message types, trivial algorithms), against the same 4 processes doing the same 4
//! bare iceoryx2 event wake-ups per frame in a ring. Both sets of processes live for
//! the whole invocation; this process is the sim of both and alternates them in blocks.

mod stage;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use aviary_bench::report::LockstepReport;
use aviary_bench::stats::Summary;
use aviary_interfaces::bus::{waitset, Bus, Publisher, Subscriber, WaitOutcome, Waiter};
use aviary_interfaces::msgs::{AttitudeThrust, State};
use aviary_interfaces::topics::RunName;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;

use crate::iox::{event, io, node, Svc};
use crate::process::{load_average, pin_to_one_cpu, remove_stale_namespaces, Namespaces, Peer};
use stage::{EVENT_IDS, TIMEOUT};

/// `aviary-bench lockstep`.
#[derive(Debug, clap::Args)]
pub struct LockstepArgs {
    /// CI smoke test: tiny frame counts (seconds). Asserts only that every frame
    /// makes it round both loops, nothing about speed.
    #[arg(long)]
    quick: bool,
    /// Timed frames per variant [default: 200000, quick: 200].
    #[arg(long, value_name = "N")]
    frames: Option<usize>,
    /// Write the results as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Let the scheduler place the processes instead of pinning them all to one CPU.
    #[arg(long)]
    no_pin: bool,
}

/// Which loop a stage process belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Variant {
    Chain,
    Ring,
}

/// The hidden stage subcommand (`__stage`).
#[derive(Debug, clap::Args)]
pub struct StageArgs {
    #[arg(long, value_enum)]
    variant: Variant,
    /// 1 sensing, 2 planning, 3 control.
    #[arg(long)]
    stage: u32,
    #[arg(long)]
    run: String,
    /// Frames to expect (warm-up included).
    #[arg(long)]
    count: u64,
}

/// A stage process.
pub fn stage(args: &StageArgs) -> Result<()> {
    let run = RunName::new(&args.run)?;
    match args.variant {
        Variant::Chain => stage::chain_stage(&run, args.stage, args.count),
        Variant::Ring => stage::ring_stage(&run, args.stage, args.count),
    }
}

/// The sim's ports on the chain.
struct Chain<'a> {
    states: Publisher<State>,
    commands: &'a Subscriber<AttitudeThrust>,
    waiter: Waiter<'a>,
}

impl Chain<'_> {
    /// Frames `first..first + n`; per-frame time [ns] from publishing the state to
    /// receiving the command.
    fn frames(&mut self, first: u64, n: usize, out: &mut Vec<u64>) -> Result<()> {
        for frame in first..first + n as u64 {
            let t0 = Instant::now();
            self.states.publish(stage::state(frame))?;
            let mut back = false;
            while !back {
                match self.waiter.wait(TIMEOUT)? {
                    WaitOutcome::Notified => {}
                    WaitOutcome::TimedOut => bail!("chain: frame {frame} lost"),
                    WaitOutcome::Terminate => bail!("interrupted"),
                }
                while let Some(c) = self.commands.receive()? {
                    if back || !stage::command_matches(&c, frame) {
                        bail!(
                            "chain: frame {frame} got command of frame {}",
                            c.header.frame
                        );
                    }
                    back = true;
                }
            }
            out.push(t0.elapsed().as_nanos() as u64);
        }
        Ok(())
    }
}

/// The sim's ports on the ring.
struct Ring {
    notifier: Notifier<Svc>,
    listener: Listener<Svc>,
}

impl Ring {
    /// Frames `first..first + n`; per-frame time [ns] from the first notify to the
    /// last wake-up.
    fn frames(&mut self, first: u64, n: usize, out: &mut Vec<u64>) -> Result<()> {
        let mut ids = Vec::with_capacity(4);
        for frame in first..first + n as u64 {
            let t0 = Instant::now();
            let id = (frame % EVENT_IDS) as usize;
            io(
                "notify",
                self.notifier.notify_with_custom_event_id(EventId::new(id)),
            )?;
            while ids.is_empty() {
                io(
                    "wait",
                    self.listener
                        .timed_wait(|a| ids.push(a.id.as_value()), TIMEOUT),
                )?;
                if ids.is_empty() && t0.elapsed() >= TIMEOUT {
                    bail!("ring: frame {frame} lost");
                }
            }
            if ids.as_slice() != [id] {
                bail!("ring: frame {frame} (event {id}) woke with {ids:?}");
            }
            ids.clear();
            out.push(t0.elapsed().as_nanos() as u64);
        }
        Ok(())
    }
}

/// Frame counts of one invocation.
struct Plan {
    rounds: usize,
    per_round: usize,
    warmup: usize,
}

impl Plan {
    fn new(quick: bool, frames: Option<usize>) -> Plan {
        let (default, rounds, warmup) = if quick {
            (200, 2, 20)
        } else {
            (200_000, 100, 500)
        };
        let n = frames.unwrap_or(default).max(1);
        let rounds = rounds.min(n);
        Plan {
            rounds,
            per_round: n.div_ceil(rounds),
            warmup,
        }
    }

    fn total(&self) -> u64 {
        (self.warmup + self.rounds * self.per_round) as u64
    }
}

fn spawn_stages(variant: Variant, run: &RunName, total: u64) -> Result<Vec<Peer>> {
    let mut peers = Vec::new();
    for stage in 1..=3u32 {
        let args: Vec<String> = [
            "__stage",
            "--variant",
            match variant {
                Variant::Chain => "chain",
                Variant::Ring => "ring",
            },
            "--stage",
            &stage.to_string(),
            "--run",
            run.as_str(),
            "--count",
            &total.to_string(),
        ]
        .map(String::from)
        .to_vec();
        let mut p = Peer::spawn(&format!("{variant:?} stage {stage}"), &args)?;
        p.wait_ready()?;
        peers.push(p);
    }
    Ok(peers)
}

/// `aviary-bench lockstep`.
pub fn run(args: &LockstepArgs) -> Result<()> {
    let plan = Plan::new(args.quick, args.frames);
    remove_stale_namespaces();
    let pinned_cpu = if args.no_pin {
        None
    } else {
        Some(pin_to_one_cpu()?)
    };
    let load_before = load_average();
    let mut namespaces = Namespaces::default();
    let chain_run = namespaces.fresh()?;
    let ring_run = namespaces.fresh()?;

    // The sim's ports first (subscriber and listener before any stage can notify).
    let topics = stage::chain_topics(&chain_run)?;
    let bus = Bus::open(&chain_run, "sim")?;
    let commands = bus.subscriber(&topics.command(0))?;
    let states = bus.publisher(&topics.state(0))?;
    let ws = waitset()?;
    let waiter = Waiter::new(&ws, vec![commands.listener()])?;
    let mut chain = Chain {
        states,
        commands: &commands,
        waiter,
    };
    let ring_node = node(&ring_run, "sim")?;
    let listener = io(
        "create listener",
        event(&ring_node, &stage::ring_event(3))?
            .listener_builder()
            .create(),
    )?;
    let notifier = io(
        "create notifier",
        event(&ring_node, &stage::ring_event(0))?
            .notifier_builder()
            .create(),
    )?;
    let mut ring = Ring { notifier, listener };

    let total = plan.total();
    let mut peers = spawn_stages(Variant::Chain, &chain_run, total)?;
    peers.extend(spawn_stages(Variant::Ring, &ring_run, total)?);

    let mut chain_ns = Vec::with_capacity(plan.rounds * plan.per_round);
    let mut ring_ns = Vec::with_capacity(plan.rounds * plan.per_round);
    let mut discard = Vec::with_capacity(plan.warmup);
    let measured = (|| -> Result<()> {
        chain.frames(0, plan.warmup, &mut discard)?;
        ring.frames(0, plan.warmup, &mut discard)?;
        for round in 0..plan.rounds {
            let first = (plan.warmup + round * plan.per_round) as u64;
            // Alternate which variant goes first.
            if round % 2 == 0 {
                chain.frames(first, plan.per_round, &mut chain_ns)?;
                ring.frames(first, plan.per_round, &mut ring_ns)?;
            } else {
                ring.frames(first, plan.per_round, &mut ring_ns)?;
                chain.frames(first, plan.per_round, &mut chain_ns)?;
            }
        }
        Ok(())
    })();
    if let Err(e) = measured {
        let states: Vec<String> = peers.iter_mut().map(|p| p.state()).collect();
        return Err(e.context(format!("stage processes: {}", states.join(", "))));
    }
    for p in peers {
        p.finish()?;
    }

    let mut report = LockstepReport::new(
        std::env::args().collect::<Vec<_>>().join(" "),
        args.quick,
        plan.rounds * plan.per_round,
        plan.warmup,
        plan.rounds,
        (load_before, load_average()),
        Summary::of(&mut chain_ns).context("no chain frames")?,
        Summary::of(&mut ring_ns).context("no ring frames")?,
    );
    report.pinned_cpu = pinned_cpu;
    print!("{}", report.table());
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text + "\n").with_context(|| format!("write {}", path.display()))?;
    }
    Ok(())
}
