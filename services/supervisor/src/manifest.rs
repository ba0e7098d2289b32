//! The manifest of a live run (`/tmp/aviary/<run>/run.toml`): what started it and its
//! pid, so tools can list every live run and tell a dead run's leftovers from a live
//! one.
//!
//! A run name is *claimed* ([`RunManifest::claim`]) before anything of the run is
//! created: the manifest is hard-linked into place (`O_EXCL` semantics), so of two supervisors starting with
//! the same `--run` at once exactly one gets it, and a name whose supervisor is alive
//! is refused ([`RunNameTaken`]) instead of its files being deleted under the live run.
//! A run whose supervisor is gone (SIGKILL, a crash, a power cut) is *dead*; every
//! `aviary run` and `aviary replay` sweeps the dead runs' shared memory and directories
//! first ([`sweep_dead_runs`]), and `aviary clean` does it on demand.

use std::path::Path;
use std::time::Duration;

use anyhow::{Context, Result};
use aviary_interfaces::bus::{remove_run_resources, run_has_live_node, RUN_ROOT, SHM_DIR};
use aviary_interfaces::topics::RunName;
use serde::{Deserialize, Serialize};

/// A run directory or shared-memory files with no manifest (a supervisor writes its
/// manifest before it creates anything else, so these come from a benchmark, a test or
/// a bare iceoryx2 client) are a dead run's once no process holds an iceoryx2 node in
/// it and its newest file is this old.
pub const UNCLAIMED_GRACE: Duration = Duration::from_secs(10);

/// `--run NAME` is the name of a run whose supervisor is alive.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "run `{run}` is live ({kind} of `{scenario}`, supervisor pid {pid}): choose another \
     --run name, or stop that run first"
)]
pub struct RunNameTaken {
    pub run: String,
    pub kind: String,
    pub scenario: String,
    pub pid: u32,
}

/// What `aviary run` / `aviary replay` write when a run starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunManifest {
    /// `run` or `replay`.
    pub kind: String,
    pub scenario: String,
    /// Pid of the supervising `aviary` process.
    pub pid: u32,
    /// Start time, seconds since the Unix epoch.
    pub started_unix_s: u64,
}

/// Removes the manifest when the run ends (the run directory goes with it anyway).
#[derive(Debug)]
pub struct ManifestGuard(std::path::PathBuf);

impl Drop for ManifestGuard {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

impl RunManifest {
    /// Claims `run` for this process (module doc): sweeps the dead runs (this name's
    /// too), then links the manifest into place (`O_EXCL` semantics). A live run of that name is
    /// refused with [`RunNameTaken`] (nothing of it is touched).
    pub fn claim(run: &RunName, kind: &str, scenario: &str) -> Result<ManifestGuard> {
        sweep_dead_runs();
        let m = RunManifest {
            kind: kind.to_string(),
            scenario: scenario.to_string(),
            pid: std::process::id(),
            started_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0),
        };
        let path = run.manifest_path();
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        let text = toml::to_string(&m).context("serialising the run manifest")?;
        // The manifest is written whole to a file of this process, then hard-linked to
        // its name: the link fails if the name exists (O_EXCL semantics), and no reader
        // ever sees a half-written manifest. Twice at most: a manifest found dead is
        // removed (with the rest of its run) and the claim retried once.
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let tmp = dir.join(format!("run.toml.{}.tmp", std::process::id()));
        for _ in 0..2 {
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            std::fs::write(&tmp, &text).with_context(|| format!("writing {}", tmp.display()))?;
            let linked = std::fs::hard_link(&tmp, &path);
            let _ = std::fs::remove_file(&tmp);
            match linked {
                Ok(()) => return Ok(ManifestGuard(path)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => match Self::read(run) {
                    Some(other) if !other.alive() => {
                        remove_run_resources(run);
                    }
                    // Alive, or unreadable (not written by a supervisor: never swept
                    // while young, see `sweep_dead_runs`): taken.
                    other => {
                        return Err(RunNameTaken {
                            run: run.to_string(),
                            kind: other.as_ref().map_or("unknown".into(), |m| m.kind.clone()),
                            scenario: other.as_ref().map_or("?".into(), |m| m.scenario.clone()),
                            pid: other.map_or(0, |m| m.pid),
                        }
                        .into())
                    }
                },
                Err(e) => return Err(e).with_context(|| format!("creating {}", path.display())),
            }
        }
        let other = Self::read(run);
        Err(RunNameTaken {
            run: run.to_string(),
            kind: other.as_ref().map_or("unknown".into(), |m| m.kind.clone()),
            scenario: other.as_ref().map_or("?".into(), |m| m.scenario.clone()),
            pid: other.map_or(0, |m| m.pid),
        }
        .into())
    }

    /// Reads the manifest of `run`, if it has one.
    pub fn read(run: &RunName) -> Option<RunManifest> {
        let text = std::fs::read_to_string(run.manifest_path()).ok()?;
        toml::from_str(&text).ok()
    }

    /// Whether the supervising process is still alive: its pid exists and is an
    /// `aviary` (a pid reused by another program after a crash is not).
    pub fn alive(&self) -> bool {
        if self.pid == 0 || self.pid > i32::MAX as u32 {
            return false;
        }
        // SAFETY: kill(pid, 0) only checks for existence and permission.
        let r = unsafe { libc::kill(self.pid as i32, 0) };
        let exists = r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM);
        exists
            && std::fs::read_to_string(format!("/proc/{}/comm", self.pid))
                .map_or(true, |comm| comm.trim_end().starts_with("aviary"))
    }

    /// Every run with a live supervisor under `/tmp/aviary`, sorted by name.
    pub fn live_runs() -> Vec<(RunName, RunManifest)> {
        let mut out = Vec::new();
        let Ok(dir) = std::fs::read_dir(Path::new(RUN_ROOT)) else {
            return out;
        };
        for entry in dir.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let Ok(run) = RunName::new(&name) else {
                continue;
            };
            if let Some(m) = Self::read(&run) {
                if m.alive() {
                    out.push((run, m));
                }
            }
        }
        out.sort_by(|a, b| a.0.as_str().cmp(b.0.as_str()));
        out
    }
}

/// What [`sweep_dead_runs`] removed of one dead run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweptRun {
    pub run: String,
    /// Its supervisor's pid, if its manifest was readable.
    pub pid: Option<u32>,
    /// Files and directories removed (shared memory files, the run directory).
    pub removed: usize,
}

/// Every run name with something under [`RUN_ROOT`] or a shared-memory file in
/// [`SHM_DIR`], with the age of its newest trace (`None`: unknown).
fn run_traces() -> std::collections::BTreeMap<String, Option<Duration>> {
    let mut out: std::collections::BTreeMap<String, Option<Duration>> = Default::default();
    let age = |p: &Path| {
        std::fs::metadata(p)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
    };
    let mut note = |name: String, a: Option<Duration>| {
        let e = out.entry(name).or_insert(a);
        *e = match (*e, a) {
            (Some(x), Some(y)) => Some(x.min(y)),
            _ => None,
        };
    };
    if let Ok(dir) = std::fs::read_dir(RUN_ROOT) {
        for e in dir.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if RunName::new(&name).is_ok() {
                note(name, age(&e.path()));
            }
        }
    }
    if let Ok(dir) = std::fs::read_dir(SHM_DIR) {
        for e in dir.flatten() {
            let file = e.file_name().to_string_lossy().into_owned();
            if let Some(name) = RunName::of_shm_file(&file) {
                note(name.to_string(), age(&e.path()));
            }
        }
    }
    out
}

/// Removes what dead runs left behind (module doc): every run whose manifest names a
/// supervisor that is gone (its children die with it: `PR_SET_PDEATHSIG`), and every
/// run without a manifest in which no process holds a live iceoryx2 node and whose
/// newest file is older than [`UNCLAIMED_GRACE`]. Live runs and runs being started
/// are not touched.
pub fn sweep_dead_runs() -> Vec<SweptRun> {
    let mut swept = Vec::new();
    for (name, age) in run_traces() {
        let Ok(run) = RunName::new(&name) else {
            continue;
        };
        let manifest = RunManifest::read(&run);
        let dead = match &manifest {
            Some(m) => !m.alive(),
            None => age.is_some_and(|a| a >= UNCLAIMED_GRACE) && !run_has_live_node(&run),
        };
        if dead {
            let removed = remove_run_resources(&run);
            swept.push(SweptRun {
                run: name,
                pid: manifest.map(|m| m.pid),
                removed,
            });
        }
    }
    swept
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sweeping is global (every run under `/tmp/aviary`): the tests that sweep or
    /// claim (which sweeps) run one at a time, so none sweeps another's dead run.
    static SWEEPING: std::sync::Mutex<()> = std::sync::Mutex::new(());

    fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
        SWEEPING.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A run name unique to this test process.
    fn name(tag: &str) -> RunName {
        RunName::new(&format!("m{tag}{}", std::process::id())).expect("valid")
    }

    /// Fakes what a run leaves behind: a manifest naming `pid` (none: no manifest),
    /// one shared-memory file.
    fn leave_behind(run: &RunName, pid: Option<u32>) -> std::path::PathBuf {
        std::fs::create_dir_all(run.root_path()).expect("run dir");
        if let Some(pid) = pid {
            let m = RunManifest {
                kind: "run".into(),
                scenario: "default".into(),
                pid,
                started_unix_s: 0,
            };
            std::fs::write(run.manifest_path(), toml::to_string(&m).expect("toml"))
                .expect("manifest");
        }
        let shm = Path::new(SHM_DIR).join(format!("{}0123.data", run.shm_prefix()));
        std::fs::write(&shm, b"x").expect("shm file");
        shm
    }

    /// The pid of a process that has exited.
    fn dead_pid() -> u32 {
        let mut child = std::process::Command::new("true").spawn().expect("true");
        let pid = child.id();
        child.wait().expect("reaped");
        pid
    }

    #[test]
    fn a_dead_supervisors_run_is_swept_and_a_live_ones_is_not() {
        let _serial = one_at_a_time();
        let (dead, live) = (name("dead"), name("live"));
        let dead_shm = leave_behind(&dead, Some(dead_pid()));
        // This test binary is an `aviary…` process, alive.
        let live_shm = leave_behind(&live, Some(std::process::id()));
        let swept = sweep_dead_runs();
        let ours: Vec<&SweptRun> = swept
            .iter()
            .filter(|r| r.run == dead.as_str() || r.run == live.as_str())
            .collect();
        assert_eq!(ours.len(), 1, "{swept:?}");
        assert_eq!(ours[0].run, dead.as_str());
        assert!(ours[0].removed >= 2, "{:?}", ours[0]);
        assert!(!dead_shm.exists() && !Path::new(&dead.root_path()).exists());
        assert!(live_shm.exists() && live.manifest_path().exists());
        remove_run_resources(&live);
    }

    #[test]
    fn a_live_runs_name_is_refused_and_a_dead_ones_is_reclaimed() {
        let _serial = one_at_a_time();
        let run = name("claim");
        leave_behind(&run, Some(std::process::id()));
        let err = RunManifest::claim(&run, "run", "ch5_case1").expect_err("live");
        let taken = err.downcast_ref::<RunNameTaken>().expect("RunNameTaken");
        assert_eq!(taken.pid, std::process::id());
        assert!(err.to_string().contains("is live"), "{err}");
        assert!(
            run.manifest_path().exists(),
            "the live run's manifest stays"
        );

        let shm = leave_behind(&run, Some(dead_pid()));
        let guard = RunManifest::claim(&run, "run", "ch5_case1").expect("a dead run's name");
        assert!(!shm.exists(), "the dead run's shared memory was removed");
        let m = RunManifest::read(&run).expect("our manifest");
        assert_eq!(
            (m.pid, m.scenario.as_str()),
            (std::process::id(), "ch5_case1")
        );
        drop(guard);
        remove_run_resources(&run);
    }

    #[test]
    fn an_unclaimed_fresh_run_directory_is_left_alone() {
        let _serial = one_at_a_time();
        let run = name("fresh");
        let shm = leave_behind(&run, None);
        let swept = sweep_dead_runs();
        assert!(!swept.iter().any(|r| r.run == run.as_str()), "{swept:?}");
        assert!(shm.exists());
        remove_run_resources(&run);
    }
}
