//! `aviary`: runs a scenario's whole process group (sim, sensing, planning, control,
//! recorder) in a fresh run namespace, watches it, stops it, and summarises the MCAP
//! recording. Exit codes: 0 success, 1 run failed (criteria or abort), 2 bad input.

use std::collections::BTreeSet;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use aviary_interfaces::bus::{
    remove_run_resources, run_shm_files, waitset, Bus, WaitOutcome, Waiter,
};
use aviary_interfaces::msgs::{event_kind, RUN_LEVEL};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{RunName, Topics};
use aviary_supervisor::group::{describe_exit, exit_event_name, Group};
use aviary_supervisor::summary::{summarize, RunSummary};
use clap::{Parser, Subcommand};

/// Default scenario, relative to the repository root.
const DEFAULT_SCENARIO: &str = "sim/scenarios/default.toml";

#[derive(Parser)]
#[command(
    name = "aviary",
    version,
    about = "Aviary: a zero-copy autonomy stack for quadrotors"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario (default: sim/scenarios/default.toml) as a process group.
    Run {
        /// Scenario TOML file.
        scenario: Option<PathBuf>,
        /// Run namespace (default: generated and printed).
        #[arg(long)]
        run: Option<String>,
        /// Recording path (default: recordings/<scenario>-<run>.mcap).
        #[arg(long)]
        record: Option<PathBuf>,
    },
    /// Validate a scenario file without running it.
    Check { scenario: PathBuf },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Check { scenario } => match Scenario::from_file(&scenario) {
            Ok(s) => {
                println!(
                    "{}: ok ({} vehicle(s))",
                    scenario.display(),
                    s.vehicles.len()
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("aviary: invalid scenario: {e}");
                ExitCode::from(2)
            }
        },
        Cmd::Run {
            scenario,
            run,
            record,
        } => {
            let path = scenario.unwrap_or_else(default_scenario);
            let scenario = match Scenario::from_file(&path) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("aviary: invalid scenario: {e}");
                    return ExitCode::from(2);
                }
            };
            let run = match run.map(|r| RunName::new(&r)).transpose() {
                Ok(r) => r.unwrap_or_else(generated_run_name),
                Err(e) => {
                    eprintln!("aviary: {e}");
                    return ExitCode::from(2);
                }
            };
            let output = record.unwrap_or_else(|| {
                PathBuf::from("recordings").join(format!("{}-{}.mcap", scenario.name, run))
            });
            match run_scenario(&path, &scenario, &run, &output) {
                Ok(true) => ExitCode::SUCCESS,
                Ok(false) => ExitCode::from(1),
                Err(e) => {
                    eprintln!("aviary: error: {e:#}");
                    ExitCode::from(1)
                }
            }
        }
    }
}

fn default_scenario() -> PathBuf {
    let local = PathBuf::from(DEFAULT_SCENARIO);
    if local.is_file() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(DEFAULT_SCENARIO)
}

fn generated_run_name() -> RunName {
    let t = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros())
        .unwrap_or(0);
    let id = (t as u64) ^ (u64::from(std::process::id()) << 40);
    RunName::new(&format!("r{:x}", id & 0xff_ffff_ffff)).unwrap_or_else(|_| unreachable_run())
}

fn unreachable_run() -> RunName {
    // "run" is always a valid name.
    RunName::new("run").expect("valid literal")
}

/// Why a run stopped early.
enum Abort {
    Fault(String),
    ChildDied(String),
    Interrupted,
    StartTimeout(Vec<Role>),
}

fn run_scenario(path: &Path, scenario: &Scenario, run: &RunName, output: &Path) -> Result<bool> {
    // A crashed earlier run of the same name may have left resources behind.
    remove_run_resources(run);
    let supervised = supervise(path, scenario, run, output);
    // Every port, node and child is gone now: remove what is left of the run.
    remove_run_resources(run);
    let leftovers = run_shm_files(run);
    if !leftovers.is_empty() {
        eprintln!("aviary: warning: shared memory left behind: {leftovers:?}");
    }
    let abort = supervised?;
    report(scenario, output, abort)
}

/// Runs the group until it ends or must be stopped; returns why it stopped early.
fn supervise(
    path: &Path,
    scenario: &Scenario,
    run: &RunName,
    output: &Path,
) -> Result<Option<Abort>> {
    let topics = Topics::new(run, scenario);
    let bus = Bus::open(run, "supervisor").context("opening the run's bus")?;
    // Listeners before any child exists: no notification is lost.
    let ready = bus.listener(&topics.ready_event())?;
    let start = bus.notifier(&topics.start_event())?;
    let child_exit = bus.listener(&exit_event_name(run))?;
    let run_events = bus.subscriber(&topics.run_events())?;
    let vehicle_events = (0..topics.vehicles())
        .map(|v| bus.subscriber(&topics.vehicle_events(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let clock = bus.subscriber(&topics.clock())?;

    let ws = waitset()?;
    let mut listeners = vec![&ready, &child_exit, run_events.listener(), clock.listener()];
    listeners.extend(vehicle_events.iter().map(|s| s.listener()));
    let waiter = Waiter::new(&ws, listeners)?;
    let exit_ws = waitset()?;
    let exit_waiter = Waiter::new(&exit_ws, vec![&child_exit])?;

    eprintln!(
        "aviary: run `{run}`: scenario `{}` ({} vehicle(s), {:.0} s max) from {}",
        scenario.name,
        scenario.vehicles.len(),
        scenario.sim.duration_s,
        path.display()
    );
    let roles = [
        Role::Recorder,
        Role::Sensing,
        Role::Planning,
        Role::Control,
        Role::Sim,
    ];
    let mut group = Group::spawn(run, &roles, path, output)?;
    for m in &group.members {
        eprintln!("aviary: spawned {} (pid {})", m.role, m.pid);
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
    let mut ready_roles = BTreeSet::new();
    let mut started = false;
    let mut last_frame = 0u64;
    let mut sim_done = false;
    let mut final_seen = false;
    let startup_deadline = Instant::now() + Duration::from_secs(60);
    let timeout = Duration::from_secs_f64(scenario.lockstep.timeout_s);
    let mut sim_exit_at: Option<Instant> = None;

    let abort: Option<Abort> = loop {
        let outcome = waiter.wait_with(Duration::from_millis(250), |listener, id| {
            if listener == 0 {
                if let Some(r) = Role::from_id(id) {
                    ready_roles.insert(r);
                }
            }
        })?;
        if outcome == WaitOutcome::Terminate {
            break Some(Abort::Interrupted);
        }
        // Readiness.
        if !started {
            if roles.iter().all(|r| ready_roles.contains(r)) {
                start.notify()?;
                started = true;
                eprintln!("aviary: all {} processes ready; running", roles.len());
            } else if Instant::now() > startup_deadline {
                let missing = roles
                    .iter()
                    .filter(|r| !ready_roles.contains(r))
                    .copied()
                    .collect();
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
                if matches!(
                    e.kind,
                    event_kind::GOAL_REACHED | event_kind::COLLISION | event_kind::MODE_SWITCH
                ) {
                    let line = format!(
                        "aviary: [t={:7.2} s] {}",
                        e.header.stamp_ns as f64 * 1e-9,
                        e.text_str()
                    );
                    match &progress {
                        Some(pb) => pb.println(line),
                        None => eprintln!("{line}"),
                    }
                }
            })?;
        }
        clock.drain(|c| {
            last_frame = c.header.frame;
            final_seen |= c.is_final();
        })?;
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
            // After the final clock every role exits 0 by itself; before it, any
            // exit (even code 0) of a role is a failure of the run.
            if status.success() && (m.role == Role::Sim || final_seen || sim_done) {
                if m.role == Role::Sim {
                    sim_done = true;
                    sim_exit_at.get_or_insert_with(Instant::now);
                }
                continue;
            }
            if m.role == Role::Sim && status.code() == Some(3) {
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
            let what = format!(
                "{} (pid {}) {} at frame {last_frame}",
                m.role,
                m.pid,
                describe_exit(&status)
            );
            group.members[i].exit = Some(status);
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
        if let Some(t) = sim_exit_at {
            if t.elapsed() > timeout {
                let left: Vec<_> = group.alive().map(|m| m.role.to_string()).collect();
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
fn stop_group(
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
        let msg = match a {
            Abort::Fault(f) => format!("run aborted: fault: {f}"),
            Abort::ChildDied(w) => format!("run aborted: {w}"),
            Abort::Interrupted => "run interrupted".to_string(),
            Abort::StartTimeout(r) => format!(
                "run aborted: no ready signal within 60 s from {}",
                r.iter()
                    .map(|r| r.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        eprintln!("aviary: {msg}");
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
    for v in &s.vehicles {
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
    for f in &s.faults {
        println!("  fault: {f}");
    }
    let total: u64 = s.channel_counts.values().sum();
    println!(
        "  recording: {} ({} messages, {} channels)",
        output.display(),
        total,
        s.channel_counts.len()
    );
}
