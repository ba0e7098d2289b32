//! `aviary replay`: publishes a recording's payloads back onto the same typed topics of
//! a fresh run namespace, with the recorded timing (scaled) or as fast as the attached
//! lockstep participants allow (`--max`), so any subscriber sees what it would have
//! seen live. Custom processes can be attached (`--attach FILE` with `[[process]]`
//! tables); lockstep participants among them receive every message.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use aviary_interfaces::bus::{remove_run_resources, waitset, Bus, SliceData, WaitOutcome, Waiter};
use aviary_interfaces::msgs::{Clock, Stamped};
use aviary_interfaces::scenario::{Scenario, PROCESS_ID_BASE};
use aviary_interfaces::schema::Schema;
use aviary_interfaces::topics::{RunName, Topic, TopicKind, Topics};
use aviary_interfaces::zero_copy::{from_bytes, PlainOldDataWithoutPadding, ZeroCopySend};
use aviary_recorder::{decode_cdr, decode_slice_cdr};

use crate::attach::with_attached;
use crate::group::{describe_exit, exit_event_name, process_launch, Group, MemberKind};
use crate::manifest::RunManifest;
use crate::recording::{RecordedMessage, Recording};
use crate::run::{stop_group, write_run_scenario, Abort};
use crate::view::{check_port, parse_view_addr, view_launch};
use aviary_interfaces::roles::Role;

/// `aviary replay` arguments.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The recording (MCAP) to replay.
    pub file: PathBuf,
    /// Run namespace to publish into (default: generated and printed).
    #[arg(long)]
    pub run: Option<String>,
    /// Playback speed (1 = recorded timing), from 0.001 to 1000000 (`--max`: as fast as
    /// the attached participants allow).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// As fast as possible (bounded by the attached lockstep participants).
    #[arg(long, conflicts_with = "speed")]
    pub max: bool,
    /// Only these channels (globs on relative names: `v0/*`, `clock`).
    #[arg(long, num_args = 1..)]
    pub topics: Vec<String>,
    /// Start over at the end (until Ctrl-C).
    #[arg(long = "loop")]
    pub repeat: bool,
    /// Start at this sim time [s].
    #[arg(long)]
    pub start: Option<f64>,
    /// End at this sim time [s].
    #[arg(long)]
    pub end: Option<f64>,
    /// Custom processes to attach: a TOML file of `[[process]]` tables.
    #[arg(long)]
    pub attach: Option<PathBuf>,
    /// Serve the replay over the Foxglove WebSocket protocol (default address
    /// 127.0.0.1:8765; PORT, HOST:PORT or [IPv6]:PORT).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
    pub view: Option<String>,
}

/// What a replay did.
#[derive(Debug)]
pub struct ReplayOutcome {
    pub messages: u64,
    pub channels: usize,
    pub wall_s: f64,
    pub sim_s: f64,
    pub abort: Option<Abort>,
}

/// Bad replay input (exit code 2), as opposed to a failure while replaying.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

fn bad(msg: impl Into<String>) -> anyhow::Error {
    BadInput(msg.into()).into()
}

/// Channel selection by globs on relative names.
fn selector(globs: &[String]) -> Result<impl Fn(&str) -> bool> {
    let pats = globs
        .iter()
        .map(|g| {
            glob::Pattern::new(g.trim_start_matches('/'))
                .map_err(|e| bad(format!("--topics `{g}`: {e}")))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(move |channel: &str| {
        let rel = channel.trim_start_matches('/');
        // Acknowledgements are the replay's own business, never replayed.
        rel != "recorder/ack"
            && !rel.starts_with("proc/")
            && (pats.is_empty() || pats.iter().any(|p| p.matches(rel)))
    })
}

type Sink = Box<dyn FnMut(&[u8]) -> Result<()>>;

/// What the replay waits for, given the ready ids and acknowledged frames so far:
/// `Some(description)` while something is missing.
type Pending<'a> = dyn Fn(&BTreeSet<u64>, &[Option<u64>]) -> Option<String> + 'a;

fn fixed<T>(bus: &Bus, topic: &Topic<T>) -> Result<Sink>
where
    T: Stamped + Schema + PlainOldDataWithoutPadding + std::fmt::Debug + ZeroCopySend + Copy,
{
    let mut p = bus.publisher(topic)?;
    let channel = topic.channel.clone();
    Ok(Box::new(move |data: &[u8]| {
        let msg = decode_cdr::<T>(data).with_context(|| {
            format!(
                "a message on `{channel}` does not decode as {}",
                T::schema().type_name
            )
        })?;
        p.publish_verbatim(msg)?;
        Ok(())
    }))
}

/// Replays a slice channel (a cloud, or a joined swarm topic: one whole part per
/// frame, which readers join like any grouping).
fn slice<E, H>(bus: &Bus, topic: &Topic<aviary_interfaces::topics::Slice<E, H>>) -> Result<Sink>
where
    E: SliceData + PlainOldDataWithoutPadding,
    H: SliceData + Stamped + PlainOldDataWithoutPadding,
{
    let mut p = bus.slice_publisher(topic)?;
    let channel = topic.channel.clone();
    let esize = std::mem::size_of::<E>();
    let mut elements: Vec<E> = Vec::new();
    Ok(Box::new(move |data: &[u8]| {
        let (header, raw, _) = decode_slice_cdr::<E, H>(data)
            .with_context(|| format!("a message on `{channel}` is malformed"))?;
        elements.clear();
        elements.extend(raw.chunks_exact(esize).filter_map(from_bytes::<E>));
        p.send_verbatim(header, &elements)?;
        Ok(())
    }))
}

/// A publisher for every replayed channel (skipping topics handed to attached
/// processes: those publish them now).
fn sinks(
    bus: &Bus,
    topics: &Topics,
    scenario: &Scenario,
    channels: &BTreeSet<String>,
) -> Result<BTreeMap<String, Sink>> {
    let mut out = BTreeMap::new();
    for ch in channels {
        let rel = ch.trim_start_matches('/');
        if scenario.granted(rel).is_some() && !rel.ends_with("/events") && rel != "events" {
            eprintln!("aviary: not replaying `{rel}`: granted to an attached process");
            continue;
        }
        let Some((spec, v, process)) = aviary_interfaces::topics::parse_spec(rel) else {
            continue;
        };
        // Acknowledgements are live bookkeeping, never replayed.
        if !spec.recorded {
            continue;
        }
        let topic = topics.of_spec::<()>(spec, v, process.as_deref()).erased();
        let sink = aviary_interfaces::with_message_type!(spec.kind, T => {
            fixed(bus, &topic.typed::<T>())?
        }, slice E, H => slice::<E, H>(bus, &topic.typed())?);
        out.insert(ch.clone(), sink);
    }
    Ok(out)
}

/// An attached process that failed: exited non-zero, or a lockstep participant that
/// exited at all (while the replay still needs it).
fn failed_member(group: &mut Group) -> Option<Abort> {
    for i in group.collect_exits() {
        let m = &group.members[i];
        let Some(status) = m.exit else { continue };
        let lockstep = matches!(m.kind, MemberKind::Process { lockstep: true, .. });
        if !status.success() || lockstep {
            return Some(Abort::ChildDied(format!(
                "process `{}` (pid {}) {}",
                m.name,
                m.pid,
                describe_exit(&status)
            )));
        }
    }
    None
}

/// Slowest `--speed`: a thousandth of the recorded timing (a 10⁶ s recording, the
/// longest a scenario can make, then lasts 10⁹ s: still a valid `Instant` offset).
pub const MIN_SPEED: f64 = 1e-3;
/// Fastest `--speed` (beyond it, use `--max`).
pub const MAX_SPEED: f64 = 1e6;

/// Runs a replay; prints what it did.
pub fn replay(args: &ReplayArgs) -> Result<ReplayOutcome> {
    if !(MIN_SPEED..=MAX_SPEED).contains(&args.speed) {
        return Err(bad(format!(
            "--speed must be between {MIN_SPEED} and {MAX_SPEED}, got {:?}",
            args.speed
        )));
    }
    for (name, v) in [("--start", args.start), ("--end", args.end)] {
        if v.is_some_and(|s| !(s.is_finite() && s >= 0.0)) {
            return Err(bad(format!("{name} must be a time ≥ 0 s")));
        }
    }
    if let (Some(s), Some(e)) = (args.start, args.end) {
        if e <= s {
            return Err(bad(format!("--end {e} s is not after --start {s} s")));
        }
    }
    let view = match &args.view {
        Some(text) => {
            let addr = parse_view_addr(text).map_err(|e| bad(e.to_string()))?;
            check_port(addr).map_err(|e| bad(e.to_string()))?;
            Some(addr)
        }
        None => None,
    };
    let keep = selector(&args.topics)?;
    let rec = Recording::load(&args.file, keep).map_err(|e| bad(e.to_string()))?;
    if rec.partial {
        eprintln!("aviary: {}", crate::recording::partial_warning(&args.file));
    }
    let mut scenario = rec.scenario.clone();
    scenario.processes.clear();
    if let Some(a) = &args.attach {
        scenario = with_attached(&scenario, a).map_err(|e| bad(format!("{e:#}")))?;
    }
    let participants = scenario.processes.iter().any(|p| p.lockstep);
    if args.repeat && participants {
        return Err(bad(
            "--loop cannot be combined with lockstep participants (their frames would go back)",
        ));
    }
    if participants
        && !rec
            .messages
            .iter()
            .any(|m| m.topic.kind == TopicKind::Clock)
    {
        return Err(bad(
            "the attached lockstep participants need the clock: add `clock` to --topics",
        ));
    }
    let start_ns = args.start.map(|s| (s * 1e9) as u64).unwrap_or(0);
    let end_ns = args.end.map(|s| (s * 1e9) as u64).unwrap_or(u64::MAX);
    let messages: Vec<&RecordedMessage> = rec
        .messages
        .iter()
        .filter(|m| m.log_time >= start_ns && m.log_time <= end_ns)
        .collect();
    if messages.is_empty() {
        return Err(bad(format!(
            "{}: no message to replay in the selected channels and time range",
            args.file.display()
        )));
    }
    let run = match &args.run {
        Some(r) => RunName::new(r).map_err(|e| bad(e.to_string()))?,
        None => generated_replay_name(),
    };
    let _claim = RunManifest::claim(&run, "replay", &scenario.name).map_err(|e| {
        match e.downcast::<crate::manifest::RunNameTaken>() {
            Ok(taken) => bad(taken.to_string()),
            Err(e) => e,
        }
    })?;
    let result = play(args, &rec, &scenario, &run, &messages, view);
    remove_run_resources(&run);
    result
}

fn generated_replay_name() -> RunName {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros() as u64)
        .unwrap_or(0);
    RunName::new(&format!(
        "replay{:x}",
        (t ^ u64::from(std::process::id())) & 0xff_ffff
    ))
    .unwrap_or_else(|_| unreachable!("replay names are [a-z0-9]"))
}

fn play(
    args: &ReplayArgs,
    rec: &Recording,
    scenario: &Scenario,
    run: &RunName,
    messages: &[&RecordedMessage],
    view: Option<SocketAddr>,
) -> Result<ReplayOutcome> {
    let topics = Topics::new(run, scenario);
    let bus = Bus::open(run, "replay").context("opening the run's bus")?;
    let scenario_path = write_run_scenario(run, scenario)?;
    let ready = bus.listener(&topics.ready_event())?;
    let child_exit = bus.listener(&exit_event_name(run))?;
    let names: Vec<String> = topics.participants().to_vec();
    let acks = names
        .iter()
        .map(|n| bus.subscriber(&topics.process_ack(n)))
        .collect::<Result<Vec<_>, _>>()?;
    let channels: BTreeSet<String> = messages.iter().map(|m| m.channel.clone()).collect();
    let mut sinks = sinks(&bus, &topics, scenario, &channels)?;

    let ws = waitset()?;
    let mut listeners = vec![&ready, &child_exit];
    listeners.extend(acks.iter().map(|a| a.listener()));
    let waiter = Waiter::new(&ws, listeners)?;
    let exit_ws = waitset()?;
    let exit_waiter = Waiter::new(&exit_ws, vec![&child_exit])?;

    eprintln!(
        "aviary: replaying {} into run `{run}` ({} messages on {} channels, {})",
        rec.path.display(),
        messages.len(),
        sinks.len(),
        if args.max {
            "as fast as possible".to_string()
        } else {
            format!("{}x", args.speed)
        }
    );
    let mut group = Group::new(run);
    let mut ready_ids = BTreeSet::new();
    for (i, p) in scenario.processes.iter().enumerate() {
        let pid = group.spawn(process_launch(p, i, run, &scenario_path)?)?;
        eprintln!("aviary: spawned process `{}` (pid {pid})", p.name);
    }
    if let Some(addr) = view {
        // Paced replays are followed frame by frame; `--max` outruns any viewer.
        let mut launch = view_launch(run, &scenario_path, addr, !args.max)?;
        if args.repeat {
            // The final clock comes round again: keep serving until stopped.
            launch.args.push("--keep-serving".into());
        }
        let pid = group.spawn(launch)?;
        eprintln!("aviary: spawned view (pid {pid})");
    }
    let mut acked: Vec<Option<u64>> = vec![None; names.len()];
    let timeout = Duration::from_secs_f64(scenario.lockstep.timeout_s);
    let max_lag = scenario.lockstep.max_lag_frames;
    let dt_ns = scenario.dt_ns().max(1);

    // Blocks until `done()`; handles readiness, acks, child exits and Ctrl-C.
    let mut wait_for = |what: &Pending<'_>,
                        deadline: Option<Instant>,
                        group: &mut Group|
     -> Result<Option<Abort>> {
        loop {
            for (i, a) in acks.iter().enumerate() {
                a.drain(|m| acked[i] = Some(m.header().frame))?;
            }
            let Some(missing) = what(&ready_ids, &acked) else {
                return Ok(None);
            };
            if let Some(a) = failed_member(group) {
                return Ok(Some(a));
            }
            let left = match deadline {
                Some(d) => {
                    let left = d.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        return Ok(Some(Abort::Fault(missing)));
                    }
                    left
                }
                None => Duration::from_secs(3600),
            };
            let outcome = waiter.wait_with(left, |listener, id| {
                if listener == 0 {
                    ready_ids.insert(id as u64);
                }
            })?;
            if outcome == WaitOutcome::Terminate {
                return Ok(Some(Abort::Interrupted));
            }
            if deadline.is_none() && outcome == WaitOutcome::TimedOut {
                return Ok(None);
            }
        }
    };

    let mut ids: Vec<(u64, String)> = scenario
        .processes
        .iter()
        .enumerate()
        .map(|(i, p)| (PROCESS_ID_BASE + i as u64, p.name.clone()))
        .collect();
    if view.is_some() {
        ids.push((Role::View.id() as u64, "view".to_string()));
    }
    let mut abort = wait_for(
        &|ready: &BTreeSet<u64>, _: &[Option<u64>]| {
            let missing: Vec<&str> = ids
                .iter()
                .filter(|(id, _)| !ready.contains(id))
                .map(|(_, n)| n.as_str())
                .collect();
            (!missing.is_empty())
                .then(|| format!("no ready signal within 60 s from {}", missing.join(", ")))
        },
        Some(Instant::now() + Duration::from_secs(60)),
        &mut group,
    )?;

    let t0 = Instant::now();
    let first_ns = messages.first().map(|m| m.log_time).unwrap_or(0);
    let last_ns = messages.last().map(|m| m.log_time).unwrap_or(0);
    let mut published = 0u64;
    let mut clocks: VecDeque<u64> = VecDeque::new();
    let mut last_clock: Option<u64> = None;
    'outer: while abort.is_none() {
        let pass0 = Instant::now();
        for m in messages {
            // Timing: the recorded sim time, scaled.
            if !args.max {
                // Bounded: log times of a foreign file may be anything (u64 ns: at most
                // 1.8e10 s, so 1.8e13 s at the slowest speed, a valid offset).
                let offset = m.log_time.saturating_sub(first_ns) as f64 * 1e-9 / args.speed;
                let due = pass0
                    .checked_add(Duration::try_from_secs_f64(offset).unwrap_or(Duration::MAX))
                    .unwrap_or(pass0 + Duration::from_secs(1 << 40));
                loop {
                    let left = due.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        break;
                    }
                    if waiter.wait(left)? == WaitOutcome::Terminate {
                        abort = Some(Abort::Interrupted);
                        break 'outer;
                    }
                    if let Some(a) = failed_member(&mut group) {
                        abort = Some(a);
                        break 'outer;
                    }
                }
            }
            // Flow control: never more than max_lag frames ahead of the participants.
            let frame = m.log_time / dt_ns;
            if !names.is_empty() {
                let need = clocks
                    .iter()
                    .take_while(|c| **c + max_lag <= frame)
                    .last()
                    .copied();
                if let Some(need) = need {
                    abort = wait_for(
                        &|_, acked: &[Option<u64>]| {
                            names
                                .iter()
                                .zip(acked)
                                .find(|(_, a)| a.is_none_or(|a| a < need))
                                .map(|(n, _)| {
                                    format!(
                                        "{n}: process `{n}` is late: no acknowledgement for \
                                         frame {need} after {:.1} s",
                                        timeout.as_secs_f64()
                                    )
                                })
                        },
                        Some(Instant::now() + timeout),
                        &mut group,
                    )?;
                    if abort.is_some() {
                        break 'outer;
                    }
                    while clocks.front().is_some_and(|c| *c <= need) {
                        clocks.pop_front();
                    }
                }
            }
            if let Some(sink) = sinks.get_mut(&m.channel) {
                sink(&m.data)?;
                published += 1;
                if m.topic.kind == TopicKind::Clock {
                    if let Some(c) = decode_cdr::<Clock>(&m.data) {
                        clocks.push_back(c.header.frame);
                        last_clock = Some(c.header.frame);
                    }
                }
            }
        }
        if !args.repeat {
            break;
        }
    }
    // Participants must acknowledge the last clock before the replay ends.
    if abort.is_none() {
        if let Some(last) = last_clock {
            abort = wait_for(
                &|_, acked: &[Option<u64>]| {
                    names
                        .iter()
                        .zip(acked)
                        .find(|(_, a)| a.is_none_or(|a| a < last))
                        .map(|(n, _)| {
                            format!("{n}: process `{n}` did not acknowledge the final frame {last}")
                        })
                },
                Some(Instant::now() + timeout * 3),
                &mut group,
            )?;
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    // Attached processes exit by themselves after the final clock; then SIGTERM.
    if abort.is_none() {
        group.wait_all(&exit_waiter, Duration::from_secs(5));
        for i in group.collect_exits() {
            let m = &group.members[i];
            if let Some(status) = m.exit {
                if !status.success() {
                    abort = Some(Abort::ChildDied(format!(
                        "process `{}` (pid {}) {}",
                        m.name,
                        m.pid,
                        describe_exit(&status)
                    )));
                }
            }
        }
    }
    let abort = stop_group(&mut group, &exit_waiter, abort, None);
    drop(sinks);
    let _ = bus.node().try_cleanup_dead_nodes();
    Ok(ReplayOutcome {
        messages: published,
        channels: channels.len(),
        wall_s,
        sim_s: (last_ns - first_ns) as f64 * 1e-9,
        abort,
    })
}
