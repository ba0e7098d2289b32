//! The manifest of a live run (`/tmp/aviary/<run>/run.toml`): what started it and its
//! pid, so tools can list every live run and tell a dead run's leftovers from a live
//! one.

use std::path::Path;

use anyhow::{Context, Result};
use aviary_interfaces::topics::RunName;
use serde::{Deserialize, Serialize};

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
pub struct ManifestGuard(std::path::PathBuf);

impl Drop for ManifestGuard {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

impl RunManifest {
    /// Writes the manifest of `run`, started by this process.
    pub fn write(run: &RunName, kind: &str, scenario: &str) -> Result<ManifestGuard> {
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
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        Ok(ManifestGuard(path))
    }

    /// Reads the manifest of `run`, if it has one.
    pub fn read(run: &RunName) -> Option<RunManifest> {
        let text = std::fs::read_to_string(run.manifest_path()).ok()?;
        toml::from_str(&text).ok()
    }

    /// Whether the supervising process is still alive.
    pub fn alive(&self) -> bool {
        // SAFETY: kill(pid, 0) only checks for existence and permission.
        let r = unsafe { libc::kill(self.pid as i32, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }

    /// Every run with a live supervisor under `/tmp/aviary`, sorted by name.
    pub fn live_runs() -> Vec<(RunName, RunManifest)> {
        let mut out = Vec::new();
        let Ok(dir) = std::fs::read_dir(Path::new("/tmp/aviary")) else {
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
