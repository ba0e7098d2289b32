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
use aviary_interfaces::topics::RunName;

/// A child process of the group.
#[derive(Debug)]
pub struct Member {
    pub role: Role,
    pub pid: u32,
    pub exit: Option<ExitStatus>,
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
    run: RunName,
}

/// A role binary was not found.
#[derive(Debug, thiserror::Error)]
#[error("cannot start {role}: {message}")]
pub struct SpawnError {
    pub role: Role,
    pub message: String,
}

/// Directory holding the role binaries (next to the running `aviary`).
pub fn binary_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("."))
}

impl Group {
    /// Spawns every role of `roles` with the common arguments. Children die with the
    /// supervisor (PR_SET_PDEATHSIG), so even a SIGKILLed supervisor leaves none.
    pub fn spawn(
        run: &RunName,
        roles: &[Role],
        scenario: &Path,
        output: &Path,
    ) -> Result<Group, SpawnError> {
        let dir = binary_dir();
        let (tx, rx) = mpsc::channel();
        let mut members = Vec::new();
        let mut watchers = Vec::new();
        for (index, role) in roles.iter().enumerate() {
            let exe = dir.join(role.binary());
            if !exe.is_file() {
                return Err(SpawnError {
                    role: *role,
                    message: format!(
                        "{} not found (build the workspace: cargo build --release)",
                        exe.display()
                    ),
                });
            }
            let mut cmd = Command::new(&exe);
            cmd.arg("--run")
                .arg(run.as_str())
                .arg("--scenario")
                .arg(scenario)
                .stdin(Stdio::null());
            if *role == Role::Recorder {
                cmd.arg("--output").arg(output);
            }
            // SAFETY: only async-signal-safe calls between fork and exec.
            unsafe {
                cmd.pre_exec(|| {
                    libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                    Ok(())
                });
            }
            let child: Child = cmd.spawn().map_err(|e| SpawnError {
                role: *role,
                message: format!("{}: {e}", exe.display()),
            })?;
            let pid = child.id();
            members.push(Member {
                role: *role,
                pid,
                exit: None,
            });
            let tx = tx.clone();
            let run = run.clone();
            let handle = std::thread::Builder::new()
                .name(format!("watch-{role}"))
                .spawn(move || watch(child, index, run, tx))
                .map_err(|e| SpawnError {
                    role: *role,
                    message: format!("watcher thread: {e}"),
                })?;
            watchers.push(handle);
        }
        Ok(Group {
            members,
            watchers,
            exits: rx,
            run: run.clone(),
        })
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
