//! The process group of a run: spawn the role processes, watch them (a thread per child
//! blocks in `wait()` and wakes the supervisor's WaitSet through an iceoryx2 event),
//! stop them all — gently, then for good — and leave no shared memory behind.

use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use aviary_interfaces::bus::{Bus, Waiter};
use aviary_interfaces::roles::Role;
use aviary_interfaces::roles::GROUP_ID_BASE;
use aviary_interfaces::scenario::{ProcessSpec, Scenario, PROCESS_ID_BASE};
use aviary_interfaces::topics::RunName;

/// What a member of the group is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MemberKind {
    /// A built-in role.
    Role(Role),
    /// A custom `[[process]]` of the scenario (index into `Scenario::processes`).
    Process { index: usize, lockstep: bool },
}

/// A child process of the group.
#[derive(Debug)]
pub struct Member {
    /// Role name or custom process name.
    pub name: String,
    pub kind: MemberKind,
    pub pid: u32,
    pub exit: Option<ExitStatus>,
}

impl Member {
    /// The built-in role, if this member is one.
    pub fn role(&self) -> Option<Role> {
        match self.kind {
            MemberKind::Role(r) => Some(r),
            MemberKind::Process { .. } => None,
        }
    }
}

/// How to start one member.
#[derive(Debug, Clone)]
pub struct Launch {
    pub name: String,
    pub kind: MemberKind,
    pub program: PathBuf,
    pub args: Vec<String>,
    pub env: Vec<(String, String)>,
}

/// How a child ended, in words.
pub fn describe_exit(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(sig)) => format!("was killed by signal {sig}{}", signal_name(sig)),
        _ => "ended".to_string(),
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGKILL => " (SIGKILL)",
        libc::SIGTERM => " (SIGTERM)",
        libc::SIGINT => " (SIGINT)",
        libc::SIGSEGV => " (SIGSEGV)",
        libc::SIGABRT => " (SIGABRT)",
        _ => "",
    }
}

/// Name of the event service child-watcher threads notify.
pub fn exit_event_name(run: &RunName) -> String {
    format!("aviary/{run}/supervisor/child-exit")
}

/// The running group.
pub struct Group {
    pub members: Vec<Member>,
    watchers: Vec<std::thread::JoinHandle<()>>,
    exits: mpsc::Receiver<(usize, ExitStatus)>,
    exit_tx: mpsc::Sender<(usize, ExitStatus)>,
    run: RunName,
}

/// A member could not be started.
#[derive(Debug, thiserror::Error)]
#[error("cannot start {name}: {message}")]
pub struct SpawnError {
    pub name: String,
    pub message: String,
}

/// Directory holding the role binaries (next to the running `aviary`).
pub fn binary_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

/// How to start built-in `role`: `--run NAME --scenario PATH [--output PATH]
/// [--no-foxglove]` (the last two for the recorder only).
pub fn role_launch(
    role: Role,
    run: &RunName,
    scenario: &Path,
    output: &Path,
    no_foxglove: bool,
) -> Result<Launch, SpawnError> {
    let exe = binary_dir().join(role.binary());
    if !exe.is_file() {
        return Err(SpawnError {
            name: role.to_string(),
            message: format!(
                "{} not found (build the workspace: cargo build --release)",
                exe.display()
            ),
        });
    }
    let mut args = vec![
        "--run".to_string(),
        run.to_string(),
        "--scenario".to_string(),
        scenario.display().to_string(),
    ];
    if role == Role::Recorder {
        args.push("--output".into());
        args.push(output.display().to_string());
        if no_foxglove {
            args.push("--no-foxglove".into());
        }
    }
    Ok(Launch {
        name: role.to_string(),
        kind: MemberKind::Role(role),
        program: exe,
        args,
        env: Vec::new(),
    })
}

/// How to start `role` for `scenario`, with the ready-event id of each launch: one
/// process, or for the consensus role one per agent group (`--group g`, named after
/// the agents it hosts).
pub fn role_launches(
    role: Role,
    run: &RunName,
    scenario: &Scenario,
    scenario_path: &Path,
    output: &Path,
    no_foxglove: bool,
) -> Result<Vec<(Launch, u64)>, SpawnError> {
    let one = role_launch(role, run, scenario_path, output, no_foxglove)?;
    if role != Role::Consensus {
        return Ok(vec![(one, role.id() as u64)]);
    }
    Ok(scenario
        .consensus_groups()
        .into_iter()
        .enumerate()
        .map(|(g, (first, count))| {
            let mut l = one.clone();
            l.name = group_member_name(g, first, count);
            l.args.extend(["--group".to_string(), g.to_string()]);
            (l, (GROUP_ID_BASE + g) as u64)
        })
        .collect())
}

/// The name of consensus process `g` hosting agents `[first, first + count)`.
pub fn group_member_name(g: usize, first: u32, count: u32) -> String {
    format!(
        "consensus process {g} (agents {first}–{})",
        first + count.saturating_sub(1)
    )
}

/// Resolves a custom process's program: a path if it contains `/` (relative to the
/// working directory), else next to `aviary`, else on `PATH`.
pub fn resolve_program(command: &str) -> Result<PathBuf, String> {
    if command.contains('/') {
        let p = PathBuf::from(command);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("`{command}` does not exist"))
        };
    }
    let local = binary_dir().join(command);
    if local.is_file() {
        return Ok(local);
    }
    if let Some(path) = std::env::var_os("PATH") {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(command);
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(format!(
        "`{command}` not found next to aviary ({}) or on PATH",
        binary_dir().display()
    ))
}

/// How to start custom process `index` of the scenario: its arguments with `{run}`,
/// `{scenario}` and `{name}` substituted, and the `AVIARY_*` environment.
pub fn process_launch(
    spec: &ProcessSpec,
    index: usize,
    run: &RunName,
    scenario: &Path,
) -> Result<Launch, SpawnError> {
    let program = resolve_program(&spec.command).map_err(|message| SpawnError {
        name: format!("process `{}`", spec.name),
        message,
    })?;
    let scenario_s = scenario.display().to_string();
    let subst = |a: &str| {
        a.replace("{run}", run.as_str())
            .replace("{scenario}", &scenario_s)
            .replace("{name}", &spec.name)
    };
    let mut env: Vec<(String, String)> = spec
        .env
        .iter()
        .map(|(k, v)| (k.clone(), subst(v)))
        .collect();
    env.extend([
        ("AVIARY_RUN".to_string(), run.to_string()),
        ("AVIARY_SCENARIO".to_string(), scenario_s.clone()),
        ("AVIARY_PROCESS".to_string(), spec.name.clone()),
        (
            "AVIARY_PROCESS_ID".to_string(),
            (PROCESS_ID_BASE + index as u64).to_string(),
        ),
        (
            "AVIARY_LOCKSTEP".to_string(),
            if spec.lockstep { "1" } else { "0" }.to_string(),
        ),
    ]);
    Ok(Launch {
        name: spec.name.clone(),
        kind: MemberKind::Process {
            index,
            lockstep: spec.lockstep,
        },
        program,
        args: spec.args.iter().map(|a| subst(a)).collect(),
        env,
    })
}

impl Group {
    /// An empty group of run `run`.
    pub fn new(run: &RunName) -> Group {
        let (tx, rx) = mpsc::channel();
        Group {
            members: Vec::new(),
            watchers: Vec::new(),
            exits: rx,
            exit_tx: tx,
            run: run.clone(),
        }
    }

    /// Starts one member. Children die with the supervisor (PR_SET_PDEATHSIG), so even
    /// a SIGKILLed supervisor leaves none.
    pub fn spawn(&mut self, launch: Launch) -> Result<u32, SpawnError> {
        let fail = |message: String| SpawnError {
            name: launch.name.clone(),
            message,
        };
        let mut cmd = Command::new(&launch.program);
        cmd.args(&launch.args).stdin(Stdio::null());
        for (k, v) in &launch.env {
            cmd.env(k, v);
        }
        // SAFETY: only async-signal-safe calls between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                Ok(())
            });
        }
        let child: Child = cmd
            .spawn()
            .map_err(|e| fail(format!("{}: {e}", launch.program.display())))?;
        let pid = child.id();
        let index = self.members.len();
        self.members.push(Member {
            name: launch.name.clone(),
            kind: launch.kind.clone(),
            pid,
            exit: None,
        });
        let tx = self.exit_tx.clone();
        let run = self.run.clone();
        let handle = std::thread::Builder::new()
            .name(format!("watch-{index}"))
            .spawn(move || watch(child, index, run, tx))
            .map_err(|e| fail(format!("watcher thread: {e}")))?;
        self.watchers.push(handle);
        Ok(pid)
    }

    /// Records every exit reported so far; returns the newly exited members' indices.
    pub fn collect_exits(&mut self) -> Vec<usize> {
        let mut out = Vec::new();
        while let Ok((i, status)) = self.exits.try_recv() {
            if let Some(m) = self.members.get_mut(i) {
                m.exit = Some(status);
                out.push(i);
            }
        }
        out
    }

    /// Members still running.
    pub fn alive(&self) -> impl Iterator<Item = &Member> {
        self.members.iter().filter(|m| m.exit.is_none())
    }

    pub fn all_exited(&self) -> bool {
        self.members.iter().all(|m| m.exit.is_some())
    }

    fn signal_alive(&self, sig: i32) {
        for m in self.alive() {
            // SAFETY: plain kill(2) on our own child's pid (not yet reaped: its watcher
            // has not reported an exit).
            unsafe {
                libc::kill(m.pid as i32, sig);
            }
        }
    }

    /// Asks every member still running to stop (SIGTERM).
    pub fn terminate_alive(&self) {
        self.signal_alive(libc::SIGTERM);
    }

    /// Waits (blocking on the child-exit event) until every member has exited or
    /// `timeout` passes.
    pub fn wait_all(&mut self, waiter: &Waiter<'_>, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        loop {
            self.collect_exits();
            if self.all_exited() {
                return;
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return;
            }
            // Termination requests are ignored here: we are already stopping.
            let _ = waiter.wait(left);
        }
    }

    /// Stops the group: SIGTERM (each role finishes cleanly, the recorder closes its
    /// file), then SIGKILL whatever is left after `grace`.
    pub fn stop(&mut self, waiter: &Waiter<'_>, grace: Duration) {
        self.collect_exits();
        self.signal_alive(libc::SIGTERM);
        self.wait_all(waiter, grace);
        if !self.all_exited() {
            self.signal_alive(libc::SIGKILL);
            self.wait_all(waiter, Duration::from_secs(10));
        }
    }

    pub fn run(&self) -> &RunName {
        &self.run
    }

    /// Joins the watcher threads (after every member exited), so their bus nodes are
    /// gone before the run's resources are removed.
    pub fn join_watchers(&mut self) {
        for h in self.watchers.drain(..) {
            let _ = h.join();
        }
    }
}

fn watch(mut child: Child, index: usize, run: RunName, tx: mpsc::Sender<(usize, ExitStatus)>) {
    // The notifier exists before the child can exit; the thread (and its node) ends
    // right after notifying, and the supervisor joins it before cleaning up.
    let bus = Bus::open(&run, &format!("watch-{index}")).ok();
    let notifier = bus
        .as_ref()
        .and_then(|b| b.notifier(&exit_event_name(&run)).ok());
    let status = match child.wait() {
        Ok(s) => s,
        Err(_) => ExitStatus::from_raw(1 << 8),
    };
    let _ = tx.send((index, status));
    // Wake the supervisor's WaitSet (the channel above carries the data).
    if let Some(n) = &notifier {
        let _ = n.notify();
    }
    drop(notifier);
    drop(bus);
}
