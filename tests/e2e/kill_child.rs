//! A child killed mid-run: the supervisor notices, names it, stops the rest, and leaves
//! no process, shared memory or iceoryx2 directory behind.

use crate::support::leftovers::role_process_state;
use crate::support::scenarios::long_course;
use crate::support::{assert_nothing_left, spawned_pids, Recording, Running, Scratch, ROLES};

#[test]
fn a_child_killed_mid_run_aborts_the_run_and_leaves_nothing_behind() {
    let scratch = Scratch::new("kill");
    let scenario = long_course(&scratch, &[]);
    let mut running = Running::start(&scenario, &scratch);
    running.wait_for_stderr("the `running` line", |l| {
        l.contains("aviary: all 5 processes ready; running")
    });
    // Frames have passed once the planner switched mode (sim time ≈ 5.5 s of 200 s).
    running.wait_for_stderr("the switch to ObstacleAvoidance", |l| {
        l.contains("-> ObstacleAvoidance")
    });
    let sensing = running.pid_of("sensing");
    let state = role_process_state("sensing", sensing);
    assert!(
        matches!(state, Some(s) if s != 'Z'),
        "sensing (pid {sensing}) is not alive (state {state:?}) when the test wants to kill it"
    );
    // SAFETY: kill(2) on a pid just checked to be this run's sensing process.
    let r = unsafe { libc::kill(sensing as i32, libc::SIGKILL) };
    assert_eq!(r, 0, "kill(sensing): {}", std::io::Error::last_os_error());

    let out = running.finish();
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "an aborted run exits 1\n{t}");
    assert!(
        out.stderr
            .lines()
            .any(|l| l.contains(&format!("sensing (pid {sensing})"))
                && l.contains("killed by signal 9")),
        "stderr does not say that sensing was killed by signal 9\n{t}"
    );
    assert!(
        !out.stdout.contains("result: SUCCESS"),
        "an aborted run reports SUCCESS\n{t}"
    );

    let children = spawned_pids(&out.stderr);
    assert_eq!(children.len(), ROLES.len(), "spawned lines\n{t}");
    assert_nothing_left(&scratch, &children, &t);
    // The others were stopped gently: the recorder finished its file (footer and
    // closing magic), which a strict reader reads whole.
    let bytes = std::fs::read(&scratch.record).expect("the recording");
    assert!(
        bytes.ends_with(b"\x89MCAP0\r\n"),
        "the recorder did not finish its file\n{t}"
    );
    let rec = Recording::read(&scratch.record);
    assert!(
        rec.count("/v0/state") > 0,
        "the recording of the aborted run has no states"
    );
}
