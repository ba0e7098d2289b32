//! Peer processes (this binary re-executed under a hidden subcommand) and run
//! namespaces. Peers die with their parent (PR_SET_PDEATHSIG, like the supervisor's
//! group) and are killed and reaped when dropped unfinished, so no exit path leaves an
//! orphan; every namespace's shared memory is removed when it drops.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::process::{Child, ChildStdout, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};

use anyhow::{bail, Context, Result};
use aviary_interfaces::bus::remove_run_resources;
use aviary_interfaces::topics::RunName;

/// The line a peer prints on stdout once its ports exist.
const READY: &str = "ready";

static NEXT_RUN: AtomicU32 = AtomicU32::new(0);

/// Run namespaces of this process, removed (shared memory, root directory) on drop.
#[derive(Default)]
pub struct Namespaces {
    runs: Vec<RunName>,
}

impl Namespaces {
    /// A fresh run name, unique on this machine while this process lives:
    /// `bench-<pid>-<n>`.
    pub fn fresh(&mut self) -> Result<RunName> {
        let n = NEXT_RUN.fetch_add(1, Ordering::Relaxed);
        let run = RunName::new(&format!("bench-{}-{n}", std::process::id()))?;
        // Leftovers of an earlier process with the same pid.
        remove_run_resources(&run);
        self.runs.push(run.clone());
        Ok(run)
    }
}

/// Removes the namespaces of earlier benchmark processes that no longer run (a
/// SIGKILLed `aviary-bench` cannot clean up after itself). Returns how many.
pub fn remove_stale_namespaces() -> usize {
    let Ok(dir) = std::fs::read_dir("/tmp/aviary") else {
        return 0;
    };
    let mut removed = 0;
    for entry in dir.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = name
            .strip_prefix("bench-")
            .and_then(|rest| rest.split('-').next())
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        let alive = std::path::Path::new(&format!("/proc/{pid}")).exists();
        if alive {
            continue;
        }
        if let Ok(run) = RunName::new(&name) {
            remove_run_resources(&run);
            removed += 1;
        }
    }
    removed
}

impl Drop for Namespaces {
    fn drop(&mut self) {
        for run in &self.runs {
            remove_run_resources(run);
        }
    }
}

/// How a child ended, in words.
pub fn describe(status: &ExitStatus) -> String {
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(s)) => format!("was killed by signal {s}"),
        _ => "ended".into(),
    }
}

/// A running peer process.
pub struct Peer {
    name: String,
    child: Option<Child>,
    stdout: Option<BufReader<ChildStdout>>,
}

impl Peer {
    /// Starts this binary with `args` (stdout piped for the readiness line, stderr
    /// inherited so its errors show).
    pub fn spawn(name: &str, args: &[String]) -> Result<Peer> {
        let exe = std::env::current_exe().context("locate this binary")?;
        let parent = std::process::id() as libc::pid_t;
        let mut cmd = Command::new(exe);
        cmd.args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        // SAFETY: only async-signal-safe calls (prctl, getppid) between fork and exec.
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // The parent may have died before prctl took effect.
                if libc::getppid() != parent {
                    return Err(std::io::Error::other("parent exited"));
                }
                Ok(())
            });
        }
        let mut child = cmd.spawn().with_context(|| format!("start {name}"))?;
        let stdout = child.stdout.take().map(BufReader::new);
        Ok(Peer {
            name: name.to_string(),
            child: Some(child),
            stdout,
        })
    }

    /// Blocks until the peer printed its readiness line (or ended).
    pub fn wait_ready(&mut self) -> Result<()> {
        let mut line = String::new();
        if let Some(out) = self.stdout.as_mut() {
            out.read_line(&mut line)
                .with_context(|| format!("read {}'s readiness", self.name))?;
        }
        if line.trim_end() == READY {
            return Ok(());
        }
        let state = if line.is_empty() {
            // Stdout closed: the peer is exiting; its status says why.
            match self.child.take().map(|mut c| c.wait()) {
                Some(Ok(status)) => describe(&status),
                Some(Err(e)) => format!("cannot be waited for ({e})"),
                None => "was already reaped".into(),
            }
        } else {
            format!("printed {line:?}")
        };
        bail!("{} did not start: it {state}", self.name)
    }

    /// What the peer is doing, for error messages ("is still running", "exited …").
    pub fn state(&mut self) -> String {
        match self.child.as_mut().map(|c| c.try_wait()) {
            Some(Ok(Some(status))) => describe(&status),
            Some(Ok(None)) => "is still running".into(),
            Some(Err(e)) => format!("cannot be waited for ({e})"),
            None => "was already reaped".into(),
        }
    }

    /// Waits for the peer to end; an error unless it exited 0.
    pub fn finish(mut self) -> Result<()> {
        let Some(mut child) = self.child.take() else {
            return Ok(());
        };
        let status = child
            .wait()
            .with_context(|| format!("wait for {}", self.name))?;
        if !status.success() {
            bail!("{} {}", self.name, describe(&status));
        }
        Ok(())
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Peer side: tells the parent this process's ports exist.
pub fn announce_ready() -> Result<()> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{READY}")?;
    out.flush()?;
    Ok(())
}

/// Pins this process, and so every peer it starts afterwards (the mask is inherited),
/// to the highest-numbered CPU it may run on. Returns that CPU.
///
/// On a small shared VM a cross-CPU wake-up costs 20–40 µs whenever the other vCPU
/// is busy or halted, and where the scheduler puts each peer is a lottery that differs
/// per process; on one CPU every hop is a same-CPU handoff, alike for all transports.
pub fn pin_to_one_cpu() -> Result<usize> {
    // SAFETY: cpu_set_t is plain data; the calls get and set this process's mask.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Err(std::io::Error::last_os_error()).context("sched_getaffinity");
        }
        let cpu = (0..libc::CPU_SETSIZE as usize)
            .rev()
            .find(|&c| libc::CPU_ISSET(c, &set))
            .context("no CPU in this process's affinity mask")?;
        let mut one: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut one);
        if libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &one) != 0 {
            return Err(std::io::Error::last_os_error()).context("sched_setaffinity");
        }
        Ok(cpu)
    }
}

/// `/proc/loadavg`'s first three fields (for the report; "?" if unreadable).
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "?".into())
}
