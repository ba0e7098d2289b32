//! `aviary`: runs a scenario's whole process group (sim, sensing, planning, control,
//! recorder) in a fresh run namespace, watches it, stops it, and summarises the MCAP
//! recording. Exit codes: 0 success, 1 run failed (criteria or abort), 2 bad input.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use aviary_interfaces::topics::RunName;
use aviary_supervisor::attach::with_attached;
use aviary_supervisor::manifest::{sweep_dead_runs, RunManifest, RunNameTaken};
use aviary_supervisor::recover::{recover, RecoverArgs};
use aviary_supervisor::replay::{replay, BadInput, ReplayArgs};
use aviary_supervisor::report::{report, ReportArgs};
use aviary_supervisor::resim::{resim, ResimArgs};
use aviary_supervisor::run::{run_scenario, RunRequest};
use aviary_supervisor::scenario_check;
use aviary_supervisor::scenario_schema::scenario_schema;
use aviary_supervisor::topic::{topic, TopicCmd};
use aviary_supervisor::view::{check_port, parse_view_addr};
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
        /// Seed of every random number generator (overrides the scenario's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Pace frames to the wall clock, so a person can watch and attach.
        #[arg(long)]
        realtime: bool,
        /// Recording path (default: recordings/<scenario>-<run>.mcap).
        #[arg(long)]
        record: Option<PathBuf>,
        /// Custom processes to attach: a TOML file of `[[process]]` tables (added to
        /// the scenario's own).
        #[arg(long)]
        attach: Option<PathBuf>,
        /// Record only the raw Aviary channels (no `/foxglove/...` channels).
        #[arg(long)]
        no_foxglove: bool,
        /// Serve the run live over the Foxglove WebSocket protocol (default address
        /// 127.0.0.1:8765; PORT, HOST:PORT or [IPv6]:PORT).
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
        view: Option<String>,
    },
    /// Validate a scenario file without running it.
    Check { scenario: PathBuf },
    /// Print the JSON Schema of scenario files (docs/scenario.schema.json), for editors
    /// and validators.
    Schema,
    /// Publish a recording back onto the typed topics of a run namespace.
    Replay(ReplayArgs),
    /// Re-run one service against a recording's inputs and diff its outputs with the
    /// recorded ones, frame by frame (exit 0: identical, 1: divergence, 2: bad input).
    Resim(ResimArgs),
    /// Draw thesis-style figures (SVG, PNG) and an index.html from a recording alone
    /// (exit 0: written, 1: could not draw or write, 2: bad recording).
    Report(ReportArgs),
    /// Inspect the topics of live runs.
    Topic {
        #[command(subcommand)]
        cmd: TopicCmd,
    },
    /// Rewrite what is readable of a recording its recorder did not finish (killed) as
    /// a complete, indexed MCAP file (exit 0: written, 1: could not write, 2: bad input).
    Recover(RecoverArgs),
    /// Remove what dead runs left behind (shared memory under /dev/shm, run
    /// directories under /tmp/aviary): runs whose supervisor is gone. Live runs are
    /// never touched; `aviary run` and `aviary replay` do the same at every start.
    Clean,
    /// Print the message definitions, generated from the schemas.
    Interfaces {
        /// ctypes definitions (a Python module).
        #[arg(long, conflicts_with = "json")]
        python: bool,
        /// The schemas as JSON.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Check { scenario } => match scenario_check::load(&scenario) {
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
        Cmd::Schema => {
            out(format_args!("{:#}\n", scenario_schema()));
            ExitCode::SUCCESS
        }
        Cmd::Replay(args) => match replay(&args) {
            Ok(out) => {
                println!(
                    "replayed {} messages on {} channels ({:.2} s of sim time) in {:.2} s wall",
                    out.messages, out.channels, out.sim_s, out.wall_s
                );
                match out.abort {
                    None => ExitCode::SUCCESS,
                    Some(a) => {
                        eprintln!("aviary: replay aborted: {a}");
                        ExitCode::from(1)
                    }
                }
            }
            Err(e) if e.downcast_ref::<BadInput>().is_some() => {
                eprintln!("aviary: {e:#}");
                ExitCode::from(2)
            }
            Err(e) => {
                eprintln!("aviary: error: {e:#}");
                ExitCode::from(1)
            }
        },
        Cmd::Report(args) => match report(&args) {
            Ok(done) => {
                println!(
                    "report: {} figure(s) in {} (read {:.2} s, drew {:.2} s); open {}",
                    done.figures.len(),
                    done.dir.display(),
                    done.read_s,
                    done.draw_s,
                    done.index.display()
                );
                ExitCode::SUCCESS
            }
            Err(e) if e.is_bad_input() => {
                eprintln!("aviary report: {e}");
                ExitCode::from(2)
            }
            Err(e) => {
                eprintln!("aviary report: error: {e}");
                ExitCode::from(1)
            }
        },
        Cmd::Resim(args) => match resim(&args) {
            Ok(report) => {
                out(format_args!("{report}"));
                if report.identical() {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::from(1)
                }
            }
            Err(e) => {
                eprintln!("aviary resim: {e}");
                ExitCode::from(2)
            }
        },
        Cmd::Topic { cmd } => match topic(&cmd) {
            Ok(()) => ExitCode::SUCCESS,
            // `aviary topic echo … | head`: the reader is done, so are we.
            Err(e) if broken_pipe(&e) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("aviary: error: {e:#}");
                ExitCode::from(2)
            }
        },
        Cmd::Recover(args) => {
            match recover(&args) {
                Ok(r) => {
                    println!(
                    "recovered {} messages on {} channel(s) and {} metadata record(s){} into {}{}",
                    r.messages,
                    r.channels,
                    r.metadata,
                    r.last_log_time
                        .map_or(String::new(), |t| format!(", up to t = {:.3} s", t as f64 * 1e-9)),
                    r.out.display(),
                    if r.input_was_finished {
                        " (the input was already complete)"
                    } else {
                        ""
                    }
                );
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("aviary recover: {e}");
                    ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
                }
            }
        }
        Cmd::Clean => {
            let swept = sweep_dead_runs();
            for r in &swept {
                let pid = r
                    .pid
                    .map_or(String::new(), |p| format!(" (supervisor pid {p}, gone)"));
                println!(
                    "removed run `{}`{pid}: {} file(s) and directories",
                    r.run, r.removed
                );
            }
            let live = RunManifest::live_runs();
            println!(
                "{} dead run(s) removed; {} live run(s) left alone{}",
                swept.len(),
                live.len(),
                match live.is_empty() {
                    true => String::new(),
                    false => format!(
                        ": {}",
                        live.iter()
                            .map(|(r, m)| format!("{r} (pid {})", m.pid))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                }
            );
            ExitCode::SUCCESS
        }
        Cmd::Interfaces { python, json } => {
            if python {
                out(format_args!(
                    "{}",
                    aviary_interfaces::codegen::python_module()
                ));
            } else if json {
                out(format_args!(
                    "{}\n",
                    aviary_interfaces::codegen::json_schemas()
                ));
            } else {
                eprintln!("aviary: choose --python or --json");
                return ExitCode::from(2);
            }
            ExitCode::SUCCESS
        }
        Cmd::Run {
            scenario,
            run,
            seed,
            realtime,
            record,
            attach,
            no_foxglove,
            view,
        } => {
            let view = match view.as_deref().map(view_address).transpose() {
                Ok(v) => v,
                Err(e) => {
                    eprintln!("aviary: {e}");
                    return ExitCode::from(2);
                }
            };
            let path = scenario.unwrap_or_else(default_scenario);
            let mut scenario = match scenario_check::load(&path) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("aviary: invalid scenario: {e}");
                    return ExitCode::from(2);
                }
            };
            if let Some(a) = &attach {
                scenario = match with_attached(&scenario, a) {
                    Ok(s) => s,
                    Err(e) => {
                        eprintln!("aviary: {e:#}");
                        return ExitCode::from(2);
                    }
                };
            }
            if let Some(seed) = seed {
                scenario.seed = seed;
            }
            scenario.sim.realtime |= realtime;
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
            let req = RunRequest {
                source: &path,
                scenario: &scenario,
                run: &run,
                output: &output,
                no_foxglove,
                view,
            };
            match run_scenario(&req) {
                Ok(true) => ExitCode::SUCCESS,
                Ok(false) => ExitCode::from(1),
                Err(e) if e.downcast_ref::<RunNameTaken>().is_some() => {
                    eprintln!("aviary: {e:#}");
                    ExitCode::from(2)
                }
                Err(e) => {
                    eprintln!("aviary: error: {e:#}");
                    ExitCode::from(1)
                }
            }
        }
    }
}

/// A `--view` value, checked to be an address whose port is free.
fn view_address(text: &str) -> Result<std::net::SocketAddr, String> {
    let addr = parse_view_addr(text).map_err(|e| e.to_string())?;
    check_port(addr).map_err(|e| e.to_string())?;
    Ok(addr)
}

/// Writes to stdout; a closed pipe (`| head`) is not an error of ours.
fn out(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = std::io::stdout().lock().write_fmt(args);
}

fn broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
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
