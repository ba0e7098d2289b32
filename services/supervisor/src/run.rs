//! `aviary run`: one scenario's whole process group in a fresh run namespace — the
//! built-in roles, then the scenario's custom processes — watched until it ends, then
//! stopped, cleaned up and summarised from its recording.

use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use aviary_interfaces::bus::{
    remove_run_resources, run_shm_files, waitset, Bus, WaitOutcome, Waiter,
};
use aviary_interfaces::msgs::{event_kind, RUN_LEVEL};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::{Scenario, PROCESS_ID_BASE};
use aviary_interfaces::topics::{RunName, TopicKind, Topics};

use crate::group::{
    describe_exit, exit_event_name, process_launch, role_launches, Group, MemberKind,
};
use crate::manifest::RunManifest;
use crate::summary::{summarize, RunSummary};
use crate::view::view_launch;

/// Built-in roles in start order (the sim last: it waits for the start signal); a run
/// spawns those its scenario needs ([`group_roles`]).
pub const ROLES: [Role; 6] = [
    Role::Recorder,
    Role::Sensing,
    Role::Planning,
    Role::Consensus,
    Role::Control,
    Role::Sim,
];

/// The built-in roles of a run, in start order: every role that publishes a topic
/// existing in it (the topic table's rows that apply to its vehicles), so a scenario of
/// kinematic vehicles — commanded by planning, with no `[control]` — has no control
/// process.
pub fn group_roles(topics: &Topics) -> Vec<Role> {
    ROLES.into_iter().filter(|r| topics.publishes(*r)).collect()
}

/// Why a run stopped early.
#[derive(Debug)]
pub enum Abort {
    Fault(String),
    ChildDied(String),
    Interrupted,
    StartTimeout(Vec<String>),
}

impl std::fmt::Display for Abort {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Abort::Fault(m) => write!(f, "fault: {m}"),
            Abort::ChildDied(w) => f.write_str(w),
            Abort::Interrupted => f.write_str("interrupted"),
            Abort::StartTimeout(names) => {
                write!(f, "no ready signal within 60 s from {}", names.join(", "))
            }
        }
    }
}

/// A run to start.
pub struct RunRequest<'a> {
    /// Scenario file (for messages).
    pub source: &'a Path,
    /// The effective scenario (overrides such as `--seed` applied).
    pub scenario: &'a Scenario,
    pub run: &'a RunName,
    pub output: &'a Path,
    /// Record only the raw Aviary channels, without the Foxglove ones.
    pub no_foxglove: bool,
    /// Serve the live view on this address (`--view`).
    pub view: Option<SocketAddr>,
}

/// Runs the group, cleans up, prints the summary; true when the run succeeded.
pub fn run_scenario(req: &RunRequest<'_>) -> Result<bool> {
    // Refuses a live run's name; sweeps dead runs (this name's too) first.
    let _claim = RunManifest::claim(req.run, "run", &req.scenario.name)?;
    let supervised = supervise(req);
    // Every port, node and child is gone now: remove what is left of the run.
    remove_run_resources(req.run);
    let leftovers = run_shm_files(req.run);
    if !leftovers.is_empty() {
        eprintln!("aviary: warning: shared memory left behind: {leftovers:?}");
    }
    let abort = supervised?;
    report(req.scenario, req.output, abort)
}

/// Writes the effective scenario where every process of the run reads it.
pub fn write_run_scenario(run: &RunName, scenario: &Scenario) -> Result<PathBuf> {
    let path = run.scenario_path();
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let text = scenario
        .to_toml_string()
        .context("serialising the effective scenario")?;
    std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// Runs the group until it ends or must be stopped; returns why it stopped early.
fn supervise(req: &RunRequest<'_>) -> Result<Option<Abort>> {
    let (scenario, run) = (req.scenario, req.run);
    let topics = Topics::new(run, scenario);
    let bus = Bus::open(run, "supervisor").context("opening the run's bus")?;
    let scenario_path = write_run_scenario(run, scenario)?;
    // Listeners before any child exists: no notification is lost.
    let ready = bus.listener(&topics.ready_event())?;
    let start = bus.notifier(&topics.start_event())?;
    let child_exit = bus.listener(&exit_event_name(run))?;
    let heartbeat = bus.listener(&topics.heartbeat_event())?;
    let run_events = bus.subscriber(&topics.run_events())?;
    let vehicle_events = (0..topics.vehicles())
        .filter(|v| topics.vehicle_spec(TopicKind::Events, *v).is_some())
        .map(|v| bus.subscriber(&topics.vehicle_events(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let clock = bus.subscriber(&topics.clock())?;

    let ws = waitset()?;
    // Not the clock's listener: the supervisor only needs the latest frame for its
    // progress line, read on every wake-up (at least every 250 ms); waking it on each
    // of thousands of clock frames would take CPU from the lockstep chain.
    let mut listeners = vec![&ready, &child_exit, &heartbeat, run_events.listener()];
    listeners.extend(vehicle_events.iter().map(|s| s.listener()));
    let waiter = Waiter::new(&ws, listeners)?;
    let exit_ws = waitset()?;
    let exit_waiter = Waiter::new(&exit_ws, vec![&child_exit])?;

    eprintln!(
        "aviary: run `{run}`: scenario `{}` ({} vehicle(s), {:.0} s max, seed {}{}) from {}",
        scenario.name,
        scenario.vehicles.len(),
        scenario.sim.duration_s,
        scenario.seed,
        if scenario.sim.realtime {
            ", real time"
        } else {
            ""
        },
        req.source.display()
    );
    let mut group = Group::new(run);
    let mut roles = group_roles(&topics);
    if let Some(addr) = req.view {
        // Before the roles: its subscribers exist before anything is published.
        let pid = group.spawn(view_launch(
            run,
            &scenario_path,
            addr,
            scenario.sim.realtime,
        )?)?;
        eprintln!("aviary: spawned view (pid {pid})");
        roles.push(Role::View);
    }
    // Every role process with the id of its ready notification.
    let mut role_ids: Vec<(String, u64)> = Vec::new();
    if roles.contains(&Role::View) {
        role_ids.push((Role::View.to_string(), Role::View.id() as u64));
    }
    for role in roles.iter().copied().filter(|r| *r != Role::View) {
        for (launch, id) in role_launches(
            role,
            run,
            scenario,
            &scenario_path,
            req.output,
            req.no_foxglove,
        )? {
            let name = launch.name.clone();
            let pid = group.spawn(launch)?;
            eprintln!("aviary: spawned {name} (pid {pid})");
            role_ids.push((name, id));
        }
    }

    let progress = if std::io::stderr().is_terminal() {
        let pb = indicatif::ProgressBar::new(scenario.final_frame());
        pb.set_style(
            indicatif::ProgressStyle::with_template("{spinner} sim {msg} [{bar:30}] {percent}%")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(pb)
    } else {
        None
    };

    let wall0 = Instant::now();
    let mut ready_ids = BTreeSet::new();
    let mut processes_spawned = scenario.processes.is_empty();
    let mut started = false;
    let mut last_frame = 0u64;
    let mut sim_done = false;
    let mut final_seen = false;
    let mut startup_deadline = Instant::now() + Duration::from_secs(60);
    let timeout = Duration::from_secs_f64(scenario.lockstep.timeout_s);
    let mut roles_done_at: Option<Instant> = None;
    let process_ids: Vec<u64> = (0..scenario.processes.len())
        .map(|i| PROCESS_ID_BASE + i as u64)
        .collect();

    // The sim's last sign of life (a new clock frame or a heartbeat), and the end of
    // the supervisor's last wait (a long gap: the supervisor itself was stopped).
    let mut sim_alive_at = Instant::now();
    let mut woke_at = Instant::now();
    let abort: Option<Abort> = loop {
        let mut beat = false;
        let outcome =
            waiter.wait_with(Duration::from_millis(250), |listener, id| match listener {
                0 => {
                    ready_ids.insert(id as u64);
                }
                2 => beat = true,
                _ => {}
            })?;
        if outcome == WaitOutcome::Terminate {
            break Some(Abort::Interrupted);
        }
        if beat || woke_at.elapsed() > Duration::from_secs(1) {
            sim_alive_at = Instant::now();
        }
        woke_at = Instant::now();
        // Readiness: roles first, then the custom processes (whose topics exist by
        // then), then the start signal.
        if !started {
            let roles_ready = role_ids.iter().all(|(_, id)| ready_ids.contains(id));
            if roles_ready && !processes_spawned {
                for (i, p) in scenario.processes.iter().enumerate() {
                    let pid = group.spawn(process_launch(p, i, run, &scenario_path)?)?;
                    eprintln!("aviary: spawned process `{}` (pid {pid})", p.name);
                }
                processes_spawned = true;
                startup_deadline = Instant::now() + Duration::from_secs(60);
            }
            let procs_ready = process_ids.iter().all(|id| ready_ids.contains(id));
            if roles_ready && processes_spawned && procs_ready {
                start.notify()?;
                started = true;
                sim_alive_at = Instant::now();
                eprintln!(
                    "aviary: all {} processes ready; running",
                    role_ids.len() + scenario.processes.len()
                );
            } else if Instant::now() > startup_deadline {
                let mut missing: Vec<String> = role_ids
                    .iter()
                    .filter(|(_, id)| !ready_ids.contains(id))
                    .map(|(name, _)| name.clone())
                    .collect();
                if processes_spawned {
                    missing.extend(
                        scenario
                            .processes
                            .iter()
                            .zip(&process_ids)
                            .filter(|(_, id)| !ready_ids.contains(id))
                            .map(|(p, _)| format!("process `{}`", p.name)),
                    );
                }
                break Some(Abort::StartTimeout(missing));
            }
        }
        // Fatal faults.
        let mut fatal = None;
        run_events.drain(|e| {
            if e.kind == event_kind::FAULT {
                let text = e.text_str();
                if e.header.vehicle == RUN_LEVEL {
                    fatal.get_or_insert(format!("{}: {text}", e.source_str()));
                } else {
                    eprintln!("aviary: fault ({}): {text}", e.source_str());
                }
            }
        })?;
        if let Some(f) = fatal {
            break Some(Abort::Fault(f));
        }
        for sub in &vehicle_events {
            sub.drain(|e| {
                let builtin = matches!(
                    e.kind,
                    event_kind::GOAL_REACHED | event_kind::COLLISION | event_kind::MODE_SWITCH
                );
                // Events of custom processes are shown too (they are why one attaches).
                let custom = !matches!(
                    e.source_str().as_str(),
                    "sim" | "sensing" | "planning" | "control"
                );
                if builtin || custom {
                    let line = format!(
                        "aviary: [t={:7.2} s] {}{}",
                        e.header.stamp_ns as f64 * 1e-9,
                        if custom {
                            format!("{}: ", e.source_str())
                        } else {
                            String::new()
                        },
                        e.text_str()
                    );
                    match &progress {
                        Some(pb) => pb.println(line),
                        None => eprintln!("{line}"),
                    }
                }
            })?;
        }
        let frame_before = last_frame;
        clock.drain(|c| {
            last_frame = c.header.frame;
            final_seen |= c.is_final();
        })?;
        if last_frame != frame_before {
            sim_alive_at = Instant::now();
        }
        // A sim that neither advances nor beats for the lockstep timeout is hung or
        // stopped: name it (nobody else can, its waits are the others' deadlines).
        if started && !final_seen && !sim_done && sim_alive_at.elapsed() > timeout {
            let pid = group
                .members
                .iter()
                .find(|m| m.role() == Some(Role::Sim))
                .map_or(0, |m| m.pid);
            break Some(Abort::Fault(format!(
                "sim (pid {pid}): no frame and no heartbeat for {:.1} s at frame {last_frame}: \
                 hung or stopped",
                timeout.as_secs_f64()
            )));
        }
        if let Some(pb) = &progress {
            pb.set_position(last_frame);
            let sim_s = last_frame as f64 * scenario.dt();
            pb.set_message(format!(
                "{sim_s:6.2} s ({:.1}x real time)",
                sim_s / wall0.elapsed().as_secs_f64().max(1e-9)
            ));
        }
        // Exits.
        for i in group.collect_exits() {
            let m = &group.members[i];
            let Some(status) = m.exit else { continue };
            let ended_normally = final_seen || sim_done;
            match m.kind {
                MemberKind::Role(role) => {
                    // After the final clock every role exits 0 by itself; before it, any
                    // exit (even code 0) of a role is a failure of the run.
                    if status.success() && (role == Role::Sim || ended_normally) {
                        if role == Role::Sim {
                            sim_done = true;
                        }
                        continue;
                    }
                    if role == Role::Sim && status.code() == Some(3) {
                        // The sim published the fault event naming the late process.
                        let mut f = None;
                        run_events.drain(|e| {
                            if e.kind == event_kind::FAULT && e.header.vehicle == RUN_LEVEL {
                                f.get_or_insert(format!("{}: {}", e.source_str(), e.text_str()));
                            }
                        })?;
                        let msg = f.unwrap_or_else(|| {
                            format!("the sim reported a lockstep fault at frame {last_frame}")
                        });
                        return Ok(stop_group(
                            &mut group,
                            &exit_waiter,
                            Some(Abort::Fault(msg)),
                            progress,
                        ));
                    }
                }
                MemberKind::Process { index, lockstep } => {
                    // A custom process may finish early unless the lockstep waits for
                    // it; after the run it may end by SIGTERM (we sent it). One that
                    // ends before announcing readiness would hold the start for the
                    // startup timeout: it is reported at once.
                    let by_sigterm = std::os::unix::process::ExitStatusExt::signal(&status)
                        == Some(libc::SIGTERM);
                    let was_ready = ready_ids.contains(&(PROCESS_ID_BASE + index as u64));
                    if (status.success() && (!lockstep || ended_normally) && was_ready)
                        || (by_sigterm && roles_done_at.is_some())
                    {
                        continue;
                    }
                }
            }
            let who = match m.kind {
                MemberKind::Role(_) => m.name.clone(),
                MemberKind::Process { .. } => format!("process `{}`", m.name),
            };
            let before_ready = match m.kind {
                MemberKind::Process { index, .. } if !started => {
                    !ready_ids.contains(&(PROCESS_ID_BASE + index as u64))
                }
                _ => false,
            };
            let what = match before_ready {
                true => format!(
                    "{who} (pid {}) {} before it announced readiness (event id {} on \
                     aviary/<run>/ready, docs/attach.md)",
                    m.pid,
                    describe_exit(&status),
                    match m.kind {
                        MemberKind::Process { index, .. } => PROCESS_ID_BASE + index as u64,
                        MemberKind::Role(r) => r.id() as u64,
                    }
                ),
                false => format!(
                    "{who} (pid {}) {} at frame {last_frame}",
                    m.pid,
                    describe_exit(&status)
                ),
            };
            return Ok(stop_group(
                &mut group,
                &exit_waiter,
                Some(Abort::ChildDied(what)),
                progress,
            ));
        }
        if group.all_exited() {
            break None;
        }
        // Every role is done: custom processes still running are asked to stop.
        let roles_alive = group.alive().any(|m| m.role().is_some());
        if sim_done && !roles_alive && roles_done_at.is_none() {
            roles_done_at = Some(Instant::now());
            group.terminate_alive();
        }
        if sim_done {
            let since = *roles_done_at.get_or_insert_with(Instant::now);
            if since.elapsed() > timeout {
                let left: Vec<_> = group.alive().map(|m| m.name.clone()).collect();
                break Some(Abort::ChildDied(format!(
                    "{} did not exit after the sim finished",
                    left.join(", ")
                )));
            }
        }
    };
    let abort = stop_group(&mut group, &exit_waiter, abort, progress);
    let _ = bus.node().try_cleanup_dead_nodes();
    Ok(abort)
}

/// Stops the group (gently if it ended by itself) and joins the watcher threads.
pub fn stop_group(
    group: &mut Group,
    exit_waiter: &Waiter<'_>,
    abort: Option<Abort>,
    progress: Option<indicatif::ProgressBar>,
) -> Option<Abort> {
    if let Some(pb) = progress {
        pb.finish_and_clear();
    }
    if abort.is_none() {
        group.wait_all(exit_waiter, Duration::from_secs(10));
    }
    group.stop(exit_waiter, Duration::from_secs(3));
    group.join_watchers();
    abort
}

/// Prints why the run stopped, the summary read back from the recording and the
/// criteria; true when the run succeeded.
fn report(scenario: &Scenario, output: &Path, abort: Option<Abort>) -> Result<bool> {
    if let Some(a) = &abort {
        match a {
            Abort::Interrupted => eprintln!("aviary: run interrupted"),
            other => eprintln!("aviary: run aborted: {other}"),
        }
    }
    // The summary is read back from the recording.
    let summary = match summarize(output, scenario) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("aviary: no summary: {e}");
            return Ok(false);
        }
    };
    print_summary(&summary, scenario, output);
    let failures = summary.failures(scenario);
    for f in &failures {
        println!("  FAILED: {f}");
    }
    let ok = abort.is_none() && failures.is_empty();
    println!("result: {}", if ok { "SUCCESS" } else { "FAILURE" });
    Ok(ok)
}

fn print_summary(s: &RunSummary, scenario: &Scenario, output: &Path) {
    println!("== {} ==", scenario.name);
    // A swarm prints one line per agent only while that stays readable.
    let lines = if s.swarm.is_some() { 20 } else { usize::MAX };
    if s.vehicles.len() > lines {
        let reached = s
            .vehicles
            .iter()
            .filter(|v| v.goal_reached_s.is_some())
            .count();
        let clearance = s
            .vehicles
            .iter()
            .map(|v| v.min_clearance)
            .fold(f64::INFINITY, f64::min);
        let collisions: u64 = s.vehicles.iter().map(|v| v.collisions).sum();
        println!(
            "  {} agents: {reached} reached the goal region, min clearance {clearance:.3} m (d_safe {:.3} m), collisions {collisions}",
            s.vehicles.len(),
            scenario.success.min_clearance,
        );
    }
    for v in s.vehicles.iter().take(lines) {
        println!(
            "  {}: goal {}, min clearance {:.3} m (d_safe {:.3} m), collisions {}, path {:.2} m, mode switches {}",
            v.name,
            match v.goal_reached_s {
                Some(t) => format!("reached at {t:.2} s"),
                None => format!("NOT reached ({:.2} m away)", v.final_goal_distance),
            },
            v.min_clearance,
            scenario.success.min_clearance,
            v.collisions,
            v.path_length,
            v.mode_switches,
        );
    }
    if let Some(t) = s.mission_time_s() {
        println!("  mission time: {t:.2} s");
    }
    if let Some(w) = &s.swarm {
        println!(
            "  swarm: min inter-agent distance {:.3} m (t = {:.1} s), graph {}, min λ2 {}; at the end: formation error {:.3} m, velocity spread {:.3} m/s, {} of {} in the goal region",
            w.min_distance,
            w.min_distance_at_s,
            if w.always_connected { "connected throughout".to_string() } else { format!("disconnected at t = {:.1} s", w.disconnected_at_s.unwrap_or(0.0)) },
            w.min_lambda2.map_or_else(|| "not computed (> 200 agents)".to_string(), |l| format!("{l:.3} ({} frames)", w.lambda2_frames)),
            w.final_formation_error,
            w.final_velocity_spread,
            w.final_in_goal,
            s.vehicles.len(),
        );
    }
    if let Some(st) = &s.stats {
        let frames = st.frames.max(1) as f64;
        println!(
            "  frames: {} ({:.2} s simulated in {:.2} s wall), real-time factor {:.1}x",
            st.frames,
            st.sim_ns as f64 * 1e-9,
            st.wall_ns as f64 * 1e-9,
            s.real_time_factor().unwrap_or(0.0)
        );
        println!(
            "  per frame: physics {:.1} µs, camera {:.1} µs, publish {:.1} µs, lockstep wait {:.1} µs; control-frame round trip p50 {:.1} µs, p99 {:.1} µs",
            st.physics_ns as f64 / frames / 1e3,
            st.camera_ns as f64 / frames / 1e3,
            st.publish_ns as f64 / frames / 1e3,
            st.wait_ns as f64 / frames / 1e3,
            st.sync_p50_ns as f64 / 1e3,
            st.sync_p99_ns as f64 / 1e3,
        );
    }
    if let Some(x) = s.swarm_split() {
        println!(
            "  per lockstep step ({} steps, wall {:.1} µs): sim physics {:.1} µs, sim publish {:.1} µs; consensus ({} process{}, mean): beacons {:.1} µs, fan-out {:.1} µs, law {:.1} µs, commands {:.1} µs; recorder busy {}",
            x.steps,
            x.wall_us,
            x.sim_physics_us,
            x.sim_publish_us,
            x.processes,
            if x.processes == 1 { "" } else { "es" },
            x.beacons_us,
            x.fanout_us,
            x.law_us,
            x.commands_us,
            x.recorder_busy_us.map_or_else(|| "unknown".to_string(), |r| format!("{r:.1} µs")),
        );
    }
    for f in &s.faults {
        println!("  fault: {f}");
    }
    let (channels, messages) = s.aviary_channels();
    let (fox_channels, fox_messages) = s.other_channels();
    println!(
        "  recording: {} ({messages} messages on {channels} Aviary channels; {fox_messages} on {fox_channels} Foxglove channels)",
        output.display(),
    );
}
