//! Per-test isolation: a unique run name (its own iceoryx2 namespace) and a private
//! directory under the system temp dir for the recording and generated scenarios, so
//! tests run in parallel with each other and with a developer's runs.

use std::path::{Path, PathBuf};

use aviary_interfaces::topics::RunName;

/// One test's run name and files. The directory is removed when a test passes and kept
/// (for inspection) when it fails.
pub struct Scratch {
    /// `e<pid>-<n>-<tag>` (truncated to 20 characters): unique per test and per test
    /// process.
    pub run: String,
    /// `<temp>/aviary-e2e-<pid>/<tag>/`.
    pub dir: PathBuf,
    /// Where `aviary run --record` writes the MCAP.
    pub record: PathBuf,
}

impl Scratch {
    /// `tag` names the test (`[a-z0-9-]`); the run name is `e<pid>-<n>-<tag>` (`n` counts
    /// the scratches of this process, so truncating it to 20 characters, which leaves a
    /// test 4 for a suffix of its own, never makes two tests share a run).
    pub fn new(tag: &str) -> Scratch {
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let pid = std::process::id();
        let mut run = format!("e{pid}-{n}-{tag}");
        // Room for a test's own `-<x>` suffix (a replay's run, a second recording).
        run.truncate(aviary_interfaces::topics::MAX_RUN_NAME - 4);
        let run = run.trim_end_matches('-').to_string();
        RunName::new(&run).unwrap_or_else(|e| panic!("test tag `{tag}`: {e}"));
        let dir = std::env::temp_dir()
            .join(format!("aviary-e2e-{pid}"))
            .join(tag);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("creating {}: {e}", dir.display()));
        let record = dir.join(format!("{tag}.mcap"));
        Scratch { run, dir, record }
    }

    pub fn run_name(&self) -> RunName {
        RunName::new(&self.run).expect("validated in Scratch::new")
    }

    /// Writes `base` (a shipped scenario) with each `(from, to)` text substitution
    /// applied into this test's directory. Every `from` must occur exactly once, so a
    /// change of the shipped file cannot silently make the variant meaningless.
    pub fn scenario_variant(&self, base: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
        let mut text = std::fs::read_to_string(base)
            .unwrap_or_else(|e| panic!("reading {}: {e}", base.display()));
        for (from, to) in edits {
            let n = text.matches(from).count();
            assert_eq!(
                n,
                1,
                "{}: expected `{from}` exactly once to derive the `{name}` variant, found it {n} times",
                base.display()
            );
            text = text.replacen(from, to, 1);
        }
        let path = self.dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
        path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.dir);
            // The per-process parent goes with the last test's directory.
            if let Some(parent) = self.dir.parent() {
                let _ = std::fs::remove_dir(parent);
            }
        }
    }
}
