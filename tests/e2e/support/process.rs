//! Launching `aviary run` as a child process: binaries located next to the test
//! executable, stdout/stderr captured by reader threads, stderr also streamed line by
//! line to the test, and a watchdog that SIGKILLs `aviary` if a run hangs (its children
//! die with it through PR_SET_PDEATHSIG, which closes the pipes).

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::scratch::Scratch;

/// Upper bound on one `aviary` invocation (a run takes seconds; this only guards hangs).
const WATCHDOG: Duration = Duration::from_secs(300);
/// How long aviary's pipes may stay open after it exited (held by a leaked child).
const ORPHAN_GRACE: Duration = Duration::from_secs(60);

/// The five role processes `aviary run` spawns.
pub const ROLES: [&str; 5] = ["recorder", "sensing", "planning", "control", "sim"];

/// `target/<profile>/`, found from this test executable (`target/<profile>/deps/e2e-…`).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe.parent().expect("test executable has a directory");
    deps.parent()
        .expect("test executable lives in target/<profile>/deps")
        .to_path_buf()
}

/// The `aviary` binary (and, checked here too, every role binary beside it).
pub fn aviary_exe() -> PathBuf {
    let dir = bin_dir();
    for name in [
        "aviary",
        "aviary-sim",
        "aviary-sensing",
        "aviary-planning",
        "aviary-control",
        "aviary-recorder",
    ] {
        let p = dir.join(name);
        assert!(
            p.is_file(),
            "{} is missing: build first: cargo build --release --workspace",
            p.display()
        );
    }
    dir.join("aviary")
}

/// Repository root (the workspace directory).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// A scenario shipped with the repository (`sim/scenarios/<file>`).
pub fn shipped_scenario(file: &str) -> PathBuf {
    repo_root().join("sim/scenarios").join(file)
}

/// A fixture of this crate (`tests/data/<file>`).
pub fn fixture(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(file)
}

/// How a finished `aviary` invocation ended.
#[derive(Debug)]
pub struct Outcome {
    pub status: ExitStatus,
    pub stdout: String,
    pub stderr: String,
}

impl Outcome {
    /// Exit code (`None` if `aviary` itself was killed by a signal, e.g. the watchdog).
    pub fn code(&self) -> Option<i32> {
        self.status.code()
    }

    /// Everything `aviary` printed, for assertion messages.
    pub fn transcript(&self) -> String {
        format!(
            "exit status: {}\n--- stdout ---\n{}--- stderr ---\n{}",
            self.status, self.stdout, self.stderr
        )
    }
}

/// A running `aviary run`.
pub struct Running {
    child: Child,
    lines: mpsc::Receiver<String>,
    /// Stderr lines received so far.
    seen: Vec<String>,
    stdout: Option<JoinHandle<String>>,
    /// Dropping it disarms the watchdog.
    watchdog: Option<mpsc::Sender<()>>,
    /// `finish` reaped the child.
    reaped: bool,
}

impl Drop for Running {
    /// A test that panics before `finish` does not leave its run going: SIGKILL aviary
    /// (its children die with it) and reap it.
    fn drop(&mut self) {
        if !self.reaped {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

impl Running {
    /// `aviary run <scenario> --run <scratch.run> --record <scratch.record>`.
    pub fn start(scenario: &Path, scratch: &Scratch) -> Running {
        let args: Vec<std::ffi::OsString> = vec![
            "run".into(),
            scenario.into(),
            "--run".into(),
            scratch.run.clone().into(),
            "--record".into(),
            scratch.record.clone().into(),
        ];
        Running::spawn(&args, scratch)
    }

    /// `aviary <args…>` in the scratch directory, output captured, under the watchdog.
    pub fn spawn<S: AsRef<std::ffi::OsStr>>(args: &[S], scratch: &Scratch) -> Running {
        let mut child = Command::new(aviary_exe())
            .args(args)
            .current_dir(&scratch.dir)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawning aviary");
        let pid = child.id() as i32;

        let mut out = child.stdout.take().expect("piped stdout");
        let stdout = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = out.read_to_string(&mut s);
            s
        });
        let err = child.stderr.take().expect("piped stderr");
        let (tx, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let (arm, disarmed) = mpsc::channel::<()>();
        let run = scratch.run.clone();
        std::thread::spawn(move || {
            if let Err(mpsc::RecvTimeoutError::Timeout) = disarmed.recv_timeout(WATCHDOG) {
                eprintln!("e2e watchdog: run `{run}` still going after {WATCHDOG:?}; SIGKILL aviary (pid {pid})");
                // SAFETY: kill(2) on our unreaped child (the watchdog is disarmed only
                // after `wait` returned).
                unsafe {
                    libc::kill(pid, libc::SIGKILL);
                }
            }
        });
        Running {
            child,
            lines,
            seen: Vec::new(),
            stdout: Some(stdout),
            watchdog: Some(arm),
            reaped: false,
        }
    }

    /// Reads stderr until a line satisfies `pred` and returns it. Panics (with the
    /// stderr so far) if stderr ends first — `aviary` and all its children are gone.
    pub fn wait_for_stderr(&mut self, what: &str, pred: impl Fn(&str) -> bool) -> String {
        loop {
            match self.lines.recv() {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if pred(&line) {
                        return line;
                    }
                }
                Err(_) => panic!(
                    "aviary's stderr ended before {what}; stderr:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    /// Pid of a role, from `aviary: spawned <role> (pid N)` lines read so far.
    pub fn pid_of(&self, role: &str) -> u32 {
        spawned_pids(&self.seen.join("\n"))
            .into_iter()
            .find(|(r, _)| r == role)
            .map(|(_, p)| p)
            .unwrap_or_else(|| {
                panic!(
                    "no `aviary: spawned {role} (pid N)` line yet; stderr:\n{}",
                    self.seen.join("\n")
                )
            })
    }

    /// Pid of `aviary` itself (the supervisor).
    pub fn child_pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends `sig` to `aviary` (e.g. SIGINT, as Ctrl-C does).
    pub fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child, not yet reaped (`finish` consumes self).
        let r = unsafe { libc::kill(self.child.id() as i32, sig) };
        assert_eq!(
            r,
            0,
            "kill(aviary, {sig}): {}",
            std::io::Error::last_os_error()
        );
    }

    /// Waits for `aviary` to exit and collects everything it printed.
    pub fn finish(mut self) -> Outcome {
        let status = self.child.wait().expect("waiting for aviary");
        self.reaped = true;
        self.watchdog.take();
        // The children share aviary's pipes: they close once every child has exited
        // too. A child that outlives aviary is a leak, reported instead of hanging.
        let deadline = Instant::now() + ORPHAN_GRACE;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => self.seen.push(line),
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => panic!(
                    "aviary exited ({status}) but its stderr was still open {ORPHAN_GRACE:?} later: \
                     a child process outlived it; stderr:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
        let stdout = self
            .stdout
            .take()
            .map(|h| h.join().expect("stdout reader"))
            .unwrap_or_default();
        let mut stderr = self.seen.join("\n");
        stderr.push('\n');
        Outcome {
            status,
            stdout,
            stderr,
        }
    }
}

/// The Python interpreter with the pinned `iceoryx2` package: `$AVIARY_PYTHON`, else
/// `target/py-venv/bin/python` (what `scripts/test.sh` installs).
pub fn python() -> PathBuf {
    let p = std::env::var_os("AVIARY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join("target/py-venv/bin/python"));
    let ok = Command::new(&p)
        .args(["-c", "import iceoryx2"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "{} cannot import iceoryx2: run the tests through ./scripts/test.sh (it installs \
         the pinned iceoryx2==0.10.0 into target/py-venv) or set AVIARY_PYTHON",
        p.display()
    );
    p
}

/// Runs `aviary <args…>` to its end.
pub fn aviary<S: AsRef<std::ffi::OsStr>>(args: &[S], scratch: &Scratch) -> Outcome {
    Running::spawn(args, scratch).finish()
}

/// Runs a scenario to its end.
pub fn run(scenario: &Path, scratch: &Scratch) -> Outcome {
    Running::start(scenario, scratch).finish()
}

/// `(role, pid)` of every `aviary: spawned <role> (pid N)` line. The children share
/// aviary's stderr, so a line may carry another process's text after it.
pub fn spawned_pids(stderr: &str) -> Vec<(String, u32)> {
    stderr
        .lines()
        .filter_map(|l| {
            let rest = &l[l.find("aviary: spawned ")? + "aviary: spawned ".len()..];
            let (role, rest) = rest.split_once(" (pid ")?;
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            rest[digits.len()..].starts_with(')').then_some(())?;
            Some((role.to_string(), digits.parse().ok()?))
        })
        .collect()
}
