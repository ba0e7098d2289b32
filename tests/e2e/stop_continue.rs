//! Issue 12, defect 1: a signal that only interrupts a wait is not taken for
//! termination. `kill -STOP` then `kill -CONT` (what Ctrl-Z then `fg` does, and what a
//! tracer or debugger causes) makes every blocked `epoll_wait` of the continued process
//! return EINTR; before the fix each process took that for SIGINT/SIGTERM, so the run
//! ended "interrupted" (exit 1). Now the run goes on: every process of the group —
//! supervisor, sim, sensing, planning, control, recorder — is stopped and continued
//! over and over during the default run, which still succeeds, records everything and
//! leaves nothing behind. SIGINT still ends a run (`live_tools.rs`).

use std::time::Duration;

use crate::support::{
    assert_nothing_left, shipped_scenario, spawned_pids, Recording, Running, Scratch,
};

#[test]
fn a_stop_and_continue_is_not_taken_for_termination() {
    let scratch = Scratch::new("stopcont");
    let mut running = Running::start(&shipped_scenario("default.toml"), &scratch);
    running.wait_for_stderr("the `running` line", |l| {
        l.contains("processes ready; running")
    });
    let roles = ["sim", "sensing", "planning", "control", "recorder"];
    let mut pids: Vec<i32> = vec![running.child_pid() as i32];
    pids.extend(roles.iter().map(|r| running.pid_of(r) as i32));
    // Round-robin STOP, 5 ms, CONT, 5 ms over the group until the run ends (a
    // process that has exited answers ESRCH, which ends the cycling).
    let mut cycles = 0u32;
    'cycling: for _ in 0..400 {
        for &pid in &pids {
            // SAFETY: kill(2) on this run's processes (aviary is not reaped before
            // `finish`; a role that exited makes kill fail with ESRCH, no other process
            // can have its pid within the run's few seconds).
            if unsafe { libc::kill(pid, libc::SIGSTOP) } != 0 {
                break 'cycling;
            }
            std::thread::sleep(Duration::from_millis(5));
            // SAFETY: as above.
            unsafe { libc::kill(pid, libc::SIGCONT) };
            std::thread::sleep(Duration::from_millis(5));
            cycles += 1;
        }
    }
    let out = running.finish();
    let t = out.transcript();
    assert!(
        cycles >= 12,
        "only {cycles} stop/continue cycles happened\n{t}"
    );
    assert_eq!(
        out.code(),
        Some(0),
        "after {cycles} stop/continue cycles\n{t}"
    );
    assert!(t.contains("result: SUCCESS"), "{t}");
    assert!(!t.contains("interrupted"), "{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
    let rec = Recording::read(&scratch.record);
    assert!(rec.count("/v0/state") > 400, "{:?}", rec.counts());
}

/// Issue 12, defect 5 ("the sim has no heartbeat"): a SIGSTOPped sim was noticed only
/// after 123 s, by the recorder ("no clock for 120 s"). The sim now beats while it
/// blocks, and the supervisor names a sim that neither advances nor beats for
/// `lockstep.timeout_s` (2 s here); the group is stopped and nothing is left.
#[test]
fn a_stopped_sim_is_named_after_the_lockstep_timeout() {
    let scratch = Scratch::new("stopsim");
    let scenario = scratch.scenario_variant(
        &shipped_scenario("default.toml"),
        "stopsim",
        &[
            ("timeout_s = 20.0", "timeout_s = 2.0"),
            ("duration_s = 45.0", "duration_s = 45.0\nrealtime = true"),
        ],
    );
    let mut running = Running::start(&scenario, &scratch);
    running.wait_for_stderr("the `running` line", |l| {
        l.contains("processes ready; running")
    });
    let sim = running.pid_of("sim");
    // SAFETY: kill(2) on this run's sim, alive (the run is going).
    assert_eq!(unsafe { libc::kill(sim as i32, libc::SIGSTOP) }, 0);
    let out = running.finish();
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "{t}");
    assert!(
        t.contains(&format!(
            "sim (pid {sim}): no frame and no heartbeat for 2.0 s"
        )),
        "the supervisor does not name the stopped sim\n{t}"
    );
    assert!(!t.contains("no clock for"), "the recorder was blamed\n{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
}
