//! What a finished run must not leave behind: role processes (alive or unreaped),
//! shared memory of its iceoryx2 namespace, its iceoryx2 root directory.

use std::path::Path;

use aviary_interfaces::bus::run_shm_files;
use aviary_interfaces::topics::RunName;

use super::scratch::Scratch;

/// Executable of a role, truncated like `/proc/<pid>/stat`'s `comm` (15 bytes).
fn comm_of(role: &str) -> String {
    let mut c = format!("aviary-{role}");
    c.truncate(15);
    c
}

/// If `pid` is still a process of `role` (running, stopped or a zombie nobody reaped),
/// its `/proc` state letter. A pid that no longer exists, or was reused by an unrelated
/// process, is gone.
pub fn role_process_state(role: &str, pid: u32) -> Option<char> {
    // SAFETY: signal 0 only checks for existence and permission.
    let r = unsafe { libc::kill(pid as i32, 0) };
    if r != 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH) {
        return None;
    }
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // `pid (comm) S …`; comm may contain spaces or parentheses: take the last `)`.
    let open = stat.find('(')?;
    let close = stat.rfind(')')?;
    let comm = &stat[open + 1..close];
    let state = stat[close + 1..].trim_start().chars().next()?;
    (comm == comm_of(role)).then_some(state)
}

/// Descriptions of every `(role, pid)` that still exists.
pub fn surviving(children: &[(String, u32)]) -> Vec<String> {
    children
        .iter()
        .filter_map(|(role, pid)| {
            role_process_state(role, *pid).map(|s| format!("{role} (pid {pid}, state {s})"))
        })
        .collect()
}

/// Asserts the run left nothing behind: no process of `children`, no /dev/shm file
/// with the run's prefix, no `/tmp/aviary/<run>/`.
pub fn assert_nothing_left(scratch: &Scratch, children: &[(String, u32)], context: &str) {
    assert_run_left_nothing(&scratch.run_name(), children, context);
}

/// [`assert_nothing_left`] for any run name (e.g. a replay's).
pub fn assert_run_left_nothing(run: &RunName, children: &[(String, u32)], context: &str) {
    let procs = surviving(children);
    let shm = run_shm_files(run);
    let root = run.root_path();
    let root_exists = Path::new(&root).exists();
    assert!(
        procs.is_empty() && shm.is_empty() && !root_exists,
        "run `{run}` left things behind:\n  processes: {procs:?}\n  /dev/shm files: {shm:?}\n  {root} exists: {root_exists}\n{context}"
    );
}
