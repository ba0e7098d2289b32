//! `aviary-bench swarm`: how the ch8 swarm's cost grows with its size, against
//! baselines measured in the same invocation.
//!
//! 1. **Whole group.** For each size `n` (default 10, 30, 100, 300, 1000), `aviary run`
//!    of [`swarm_scenario`] (sim, consensus, recorder with its Foxglove channels),
//!    repeated `--runs` times with the sizes interleaved (the order rotates per
//!    round). Each run's real-time factor and its per-step split come from its own
//!    recording, through the run summary: the sim's `/stats` (physics, publish), each
//!    consensus process's last `swarm/consensus_stats` (beacons, fan-out, law,
//!    commands) and the recorder's `aviary.recorder` metadata (busy time).
//! 2. **Beacon exchange.** One frame's beacons of `n` agents, published and joined
//!    as a consensus process does it (`SlicePublisher` on `swarm/beacon`, its
//!    `SliceSubscriber`, `SwarmJoin`), against a bare iceoryx2 slice publish of the
//!    same bytes (loan, write in place, send, notify, receive, copy out), in one
//!    process, turns interleaved.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, ensure, Context, Result};
use aviary_bench::stats::Summary;
use aviary_bench::swarm_scenario::{swarm_scenario, swarm_scenario_toml, MAX_AGENTS};
use aviary_interfaces::bus::Bus;
use aviary_interfaces::msgs::{Beacon, Header, SwarmHeader, RUN_LEVEL};
use aviary_interfaces::swarm_join::SwarmJoin;
use aviary_interfaces::topics::Topics;
use aviary_supervisor::summary::{summarize, SwarmSplit};

use crate::iox::{event, io, node, service_name};
use crate::process::Namespaces;
use crate::stack::{Scratch, Spread};

/// `aviary-bench swarm`.
#[derive(Debug, clap::Args)]
pub struct SwarmArgs {
    /// Swarm sizes, comma-separated [default: 10,30,100,300,1000; quick: 10,30].
    #[arg(long, value_delimiter = ',', value_name = "N,…")]
    agents: Option<Vec<u32>>,
    /// Runs per size, interleaved [default: 3; quick: 1].
    #[arg(long, value_name = "N")]
    runs: Option<usize>,
    /// Simulated seconds per run [default: 60; quick: 5].
    #[arg(long, value_name = "S")]
    sim_s: Option<f64>,
    /// Consensus processes per run (`agents_per_process = ⌈n / P⌉`).
    #[arg(long, value_name = "P", default_value_t = 1)]
    processes: u32,
    /// Timed beacon exchanges per size and transport [default: 2000; quick: 50].
    #[arg(long, value_name = "N")]
    exchanges: Option<usize>,
    /// CI smoke test: two small sizes, one short run each, few exchanges. Asserts
    /// only that every run recorded its split and every exchange arrived intact.
    #[arg(long)]
    quick: bool,
    /// Write the results as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

/// Most runs per size, simulated seconds and exchanges accepted.
const MAX_RUNS: usize = 100;
const MAX_SIM_S: f64 = 3600.0;
const MAX_EXCHANGES: usize = 1_000_000;
/// Exchanges per turn: the two transports alternate turns of this many.
const TURN: usize = 50;

struct Plan {
    agents: Vec<u32>,
    runs: usize,
    sim_s: f64,
    processes: u32,
    exchanges: usize,
}

fn plan(a: &SwarmArgs) -> Result<Plan> {
    let agents = a.agents.clone().unwrap_or_else(|| {
        if a.quick {
            vec![10, 30]
        } else {
            vec![10, 30, 100, 300, 1000]
        }
    });
    ensure!(!agents.is_empty(), "--agents: give at least one size");
    for &n in &agents {
        ensure!(
            (2..=MAX_AGENTS).contains(&n),
            "--agents: {n} is not in [2, {MAX_AGENTS}]"
        );
    }
    let runs = a.runs.unwrap_or(if a.quick { 1 } else { 3 });
    ensure!(
        (1..=MAX_RUNS).contains(&runs),
        "--runs: {runs} is not in [1, {MAX_RUNS}]"
    );
    let sim_s = a.sim_s.unwrap_or(if a.quick { 5.0 } else { 60.0 });
    ensure!(
        sim_s.is_finite() && (1.0..=MAX_SIM_S).contains(&sim_s),
        "--sim-s: {sim_s} is not in [1, {MAX_SIM_S}]"
    );
    ensure!(
        (1..=64).contains(&a.processes),
        "--processes: {} is not in [1, 64]",
        a.processes
    );
    for &n in &agents {
        ensure!(
            a.processes <= n,
            "--processes: {} processes for {n} agents",
            a.processes
        );
    }
    let exchanges = a.exchanges.unwrap_or(if a.quick { 50 } else { 2000 });
    ensure!(
        (1..=MAX_EXCHANGES).contains(&exchanges),
        "--exchanges: {exchanges} is not in [1, {MAX_EXCHANGES}]"
    );
    Ok(Plan {
        agents,
        runs,
        sim_s,
        processes: a.processes,
        exchanges,
    })
}

/// One whole-group run of one size.
#[derive(Debug, Clone, Copy)]
struct GroupRun {
    rtf: f64,
    split: SwarmSplit,
    recording_mb: f64,
}

/// The beacon exchange of one size: per-exchange nanoseconds.
struct Exchange {
    bytes: usize,
    aviary: Summary,
    bare: Summary,
}

pub fn run(a: &SwarmArgs) -> Result<()> {
    let p = plan(a)?;
    crate::process::remove_stale_namespaces();
    let scratch = Scratch::new("swarm")?;
    let mut group: Vec<Vec<GroupRun>> = vec![Vec::new(); p.agents.len()];
    for round in 0..p.runs {
        for k in 0..p.agents.len() {
            let i = (k + round) % p.agents.len();
            let n = p.agents[i];
            let r = group_run(&scratch, n, &p, round)
                .with_context(|| format!("{n} agents, run {round}"))?;
            eprintln!(
                "aviary-bench swarm: n = {n}, run {round}: {:.1}x, {:.0} µs per step",
                r.rtf, r.split.wall_us
            );
            group[i].push(r);
        }
    }
    let mut exchanges = Vec::new();
    for &n in &p.agents {
        exchanges.push(
            exchange(n, p.exchanges).with_context(|| format!("beacon exchange, {n} agents"))?,
        );
    }
    print_report(&p, &group, &exchanges);
    if let Some(path) = &a.json {
        let json = report_json(&p, &group, &exchanges);
        std::fs::write(path, serde_json::to_string_pretty(&json)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

fn group_run(scratch: &Scratch, n: u32, p: &Plan, round: usize) -> Result<GroupRun> {
    let path = scratch.0.join(format!("swarm-n{n}.toml"));
    std::fs::write(&path, swarm_scenario_toml(n, p.sim_s, p.processes))
        .with_context(|| format!("writing {}", path.display()))?;
    let scenario = aviary_supervisor::scenario_check::load(&path)
        .map_err(|e| anyhow::anyhow!("{e}"))
        .context("the generated scenario")?;
    let record = scratch.0.join(format!("swarm-n{n}-{round}.mcap"));
    let run = format!("bench-{}-swarm{n}-{round}", std::process::id());
    let status = std::process::Command::new(crate::stack::aviary_exe()?)
        .arg("run")
        .arg(&path)
        .args(["--run", &run, "--record"])
        .arg(&record)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .context("starting aviary")?;
    if status.code().is_none() {
        bail!("aviary run ended by a signal");
    }
    let summary = summarize(&record, &scenario).map_err(|e| anyhow::anyhow!("{e}"))?;
    let rtf = summary
        .real_time_factor()
        .context("the recording has no /stats")?;
    let split = summary
        .swarm_split()
        .context("the recording has no swarm/consensus_stats")?;
    ensure!(
        split.recorder_busy_us.is_some(),
        "the recording has no aviary.recorder metadata"
    );
    let recording_mb = std::fs::metadata(&record).map(|m| m.len()).unwrap_or(0) as f64 / 1e6;
    std::fs::remove_file(&record).ok();
    Ok(GroupRun {
        rtf,
        split,
        recording_mb,
    })
}

/// The beacons of frame `frame`: each field derives from (frame, agent), so a
/// receiver can check what arrived.
fn beacon(frame: u64, i: usize) -> Beacon {
    let x = frame as f64 + i as f64 * 1e-3;
    Beacon {
        position: [x, -x, 2.0 * x],
        velocity: [1.0, 0.0, x],
        heading: [0.0, 1.0, 0.0],
        vehicle: i as u32,
        ..Beacon::default()
    }
}

fn check(frame: u64, joined: &[Beacon], n: usize) -> Result<()> {
    ensure!(
        joined.len() == n,
        "frame {frame}: {} of {n} beacons",
        joined.len()
    );
    for i in [0, n / 2, n - 1] {
        ensure!(
            joined[i] == beacon(frame, i),
            "frame {frame}: beacon {i} is not the one sent"
        );
    }
    Ok(())
}

fn header(frame: u64, n: u32) -> SwarmHeader {
    SwarmHeader::part(
        Header::new(RUN_LEVEL, frame, frame * 100_000_000, 0),
        0,
        n,
        n,
    )
}

fn exchange(n: u32, count: usize) -> Result<Exchange> {
    let mut namespaces = Namespaces::default();
    let run = namespaces.fresh()?;
    let len = n as usize;
    let sent: Vec<Vec<Beacon>> = (0..2)
        .map(|f| (0..len).map(|i| beacon(f, i)).collect())
        .collect();

    // Aviary: what a consensus process does with its own part.
    let scenario = swarm_scenario(n, 10.0, 1).map_err(|e| anyhow::anyhow!("{e}"))?;
    let topics = Topics::new(&run, &scenario);
    let bus = Bus::open(&run, "swarm-bench")?;
    let sub = bus.slice_subscriber(&topics.beacons())?;
    let mut publisher = bus.slice_publisher(&topics.beacons())?;
    let mut join = SwarmJoin::<Beacon>::new(n, 4);
    let mut aviary = |frame: u64| -> Result<()> {
        publisher.send(header(frame, n), &sent[(frame % 2) as usize])?;
        let mut joined = None;
        let mut err = Ok(());
        sub.receive_with(|h, part| match join.push(h, part) {
            Ok(Some((_, all))) => joined = Some(all),
            Ok(None) => {}
            Err(e) => err = Err(e),
        })?;
        err?;
        let all = joined.context("the part did not complete its frame")?;
        check(frame % 2, &all, len)
    };

    // Bare iceoryx2: the same bytes under the same user header.
    let node = node(&run, "swarm-bench-bare")?;
    let svc = io(
        "open service",
        node.service_builder(&service_name("bare/beacons")?)
            .publish_subscribe::<[Beacon]>()
            .user_header::<SwarmHeader>()
            .max_publishers(1)
            .max_subscribers(1)
            .subscriber_max_buffer_size(4)
            .history_size(0)
            .enable_safe_overflow(true)
            .open_or_create(),
    )?;
    let bare_pub = io(
        "create publisher",
        svc.publisher_builder().initial_max_slice_len(len).create(),
    )?;
    let bare_sub = io("create subscriber", svc.subscriber_builder().create())?;
    let ev = event(&node, "bare/beacons/event")?;
    let notifier = io("create notifier", ev.notifier_builder().create())?;
    let _listener = io("create listener", ev.listener_builder().create())?;
    let mut out: Vec<Beacon> = Vec::with_capacity(len);
    let mut bare = |frame: u64| -> Result<()> {
        let beacons = &sent[(frame % 2) as usize];
        let mut sample = io("loan", bare_pub.loan_slice_uninit(len))?;
        *sample.user_header_mut() = header(frame, n);
        let sample = sample.write_from_fn(|i| beacons[i]);
        io("send", sample.send())?;
        io("notify", notifier.notify())?;
        let got = io("receive", bare_sub.receive())?.context("no sample")?;
        out.clear();
        out.extend_from_slice(got.payload());
        check(frame % 2, &out, len)
    };

    // Warm-up, then interleaved turns.
    for f in 0..TURN as u64 {
        aviary(f)?;
        bare(f)?;
    }
    let (mut a_ns, mut b_ns) = (Vec::with_capacity(count), Vec::with_capacity(count));
    let mut frame = TURN as u64;
    while a_ns.len() < count {
        let turn = TURN.min(count - a_ns.len());
        // Which transport goes first alternates per turn.
        let aviary_first = (a_ns.len() / TURN).is_multiple_of(2);
        for side in [aviary_first, !aviary_first] {
            for _ in 0..turn {
                let t = Instant::now();
                if side {
                    aviary(frame)?;
                    a_ns.push(t.elapsed().as_nanos() as u64);
                } else {
                    bare(frame)?;
                    b_ns.push(t.elapsed().as_nanos() as u64);
                }
                frame += 1;
            }
        }
    }
    Ok(Exchange {
        bytes: size_of::<SwarmHeader>() + len * size_of::<Beacon>(),
        aviary: Summary::of(&mut a_ns).context("no samples")?,
        bare: Summary::of(&mut b_ns).context("no samples")?,
    })
}

/// Median over runs of one split component.
fn med(runs: &[GroupRun], f: impl Fn(&GroupRun) -> f64) -> f64 {
    Spread::of(&runs.iter().map(f).collect::<Vec<_>>()).median
}

fn print_report(p: &Plan, group: &[Vec<GroupRun>], exchanges: &[Exchange]) {
    println!(
        "## aviary-bench swarm: {} run(s) per size of {} s simulated, {} consensus process(es), load {}",
        p.runs,
        p.sim_s,
        p.processes,
        crate::process::load_average()
    );
    println!();
    println!("| agents | real-time factor (median [min–max]) | wall per step | sim physics | sim publish | beacons | beacon fan-out | law | commands | recorder busy | law per agent | recording |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (n, runs) in p.agents.iter().zip(group) {
        let rtf = Spread::of(&runs.iter().map(|r| r.rtf).collect::<Vec<_>>());
        let law = med(runs, |r| r.split.law_us);
        println!(
            "| {n} | {:.1}× [{:.1}–{:.1}×] | {:.0} µs | {:.0} µs | {:.0} µs | {:.0} µs | {:.0} µs | {:.0} µs | {:.0} µs | {:.0} µs | {:.2} µs | {:.1} MB |",
            rtf.median,
            rtf.min,
            rtf.max,
            med(runs, |r| r.split.wall_us),
            med(runs, |r| r.split.sim_physics_us),
            med(runs, |r| r.split.sim_publish_us),
            med(runs, |r| r.split.beacons_us),
            med(runs, |r| r.split.fanout_us),
            law,
            med(runs, |r| r.split.commands_us),
            med(runs, |r| r.split.recorder_busy_us.unwrap_or(f64::NAN)),
            law / f64::from(*n),
            med(runs, |r| r.recording_mb),
        );
    }
    println!();
    println!("| agents | beacon bytes | aviary publish + join p50 | bare iceoryx2 p50 | ratio | aviary p99 | bare p99 |");
    println!("|---|---|---|---|---|---|---|");
    for (n, e) in p.agents.iter().zip(exchanges) {
        println!(
            "| {n} | {} | {:.2} µs | {:.2} µs | {:.2} | {:.2} µs | {:.2} µs |",
            e.bytes,
            e.aviary.p50_ns as f64 / 1e3,
            e.bare.p50_ns as f64 / 1e3,
            e.aviary.p50_ns as f64 / e.bare.p50_ns.max(1) as f64,
            e.aviary.p99_ns as f64 / 1e3,
            e.bare.p99_ns as f64 / 1e3,
        );
    }
}

fn report_json(p: &Plan, group: &[Vec<GroupRun>], exchanges: &[Exchange]) -> serde_json::Value {
    let sizes: Vec<serde_json::Value> = p
        .agents
        .iter()
        .zip(group)
        .zip(exchanges)
        .map(|((n, runs), e)| {
            serde_json::json!({
                "agents": n,
                "rtf": runs.iter().map(|r| r.rtf).collect::<Vec<_>>(),
                "wall_us_per_step": med(runs, |r| r.split.wall_us),
                "sim_physics_us": med(runs, |r| r.split.sim_physics_us),
                "sim_publish_us": med(runs, |r| r.split.sim_publish_us),
                "beacons_us": med(runs, |r| r.split.beacons_us),
                "fanout_us": med(runs, |r| r.split.fanout_us),
                "law_us": med(runs, |r| r.split.law_us),
                "commands_us": med(runs, |r| r.split.commands_us),
                "recorder_busy_us": med(runs, |r| r.split.recorder_busy_us.unwrap_or(f64::NAN)),
                "recording_mb": med(runs, |r| r.recording_mb),
                "exchange_bytes": e.bytes,
                "exchange_aviary_p50_ns": e.aviary.p50_ns,
                "exchange_bare_p50_ns": e.bare.p50_ns,
            })
        })
        .collect();
    serde_json::json!({
        "runs": p.runs,
        "sim_s": p.sim_s,
        "processes": p.processes,
        "sizes": sizes,
    })
}
