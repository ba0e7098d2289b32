//! A process that stops answering (alive, but SIGSTOPped) is a lockstep fault naming
//! it: the sim publishes the fault, the supervisor aborts and cleans up.

use aviary_interfaces::msgs::{event_kind, Event};

use crate::support::leftovers::{role_process_state, surviving};
use crate::support::process::Outcome;
use crate::support::scenarios::long_course;
use crate::support::{assert_nothing_left, spawned_pids, Recording, Running, Scratch, ROLES};

/// Resumes and kills the stopped process if it is still there, so nothing stays
/// frozen even when a test ends early (aviary's children also die with it).
struct Frozen {
    role: &'static str,
    pid: u32,
}

impl Frozen {
    fn release(&self) {
        if role_process_state(self.role, self.pid).is_some() {
            // SAFETY: kill(2) on a pid just checked to be this run's process.
            unsafe {
                libc::kill(self.pid as i32, libc::SIGCONT);
                libc::kill(self.pid as i32, libc::SIGKILL);
            }
        }
    }
}

impl Drop for Frozen {
    fn drop(&mut self) {
        self.release();
    }
}

/// A long ch5 run with a 2 s lockstep timeout whose planner is SIGSTOPped once
/// running. Returns the outcome, the spawned children and which of them were still
/// there when aviary had exited (looked at before the frozen planner is released).
fn freeze_the_planner(scratch: &Scratch) -> (Outcome, Vec<(String, u32)>, Vec<String>) {
    let scenario = long_course(scratch, &[("timeout_s = 20.0", "timeout_s = 2.0")]);
    let mut running = Running::start(&scenario, scratch);
    running.wait_for_stderr("the `running` line", |l| {
        l.contains("aviary: all 5 processes ready; running")
    });
    let pid = running.pid_of("planning");
    // SAFETY: kill(2) on this run's planning process (not reaped: aviary runs).
    let r = unsafe { libc::kill(pid as i32, libc::SIGSTOP) };
    assert_eq!(
        r,
        0,
        "SIGSTOP planning: {}",
        std::io::Error::last_os_error()
    );
    let frozen = Frozen {
        role: "planning",
        pid,
    };
    let out = running.finish();
    let children = spawned_pids(&out.stderr);
    let survivors = surviving(&children);
    frozen.release();
    (out, children, survivors)
}

#[test]
fn a_stopped_planner_is_reported_late_and_the_run_aborts() {
    let scratch = Scratch::new("late");
    let (out, children, survivors) = freeze_the_planner(&scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "an aborted run exits 1\n{t}");
    assert!(
        out.stderr
            .lines()
            .any(|l| l.contains("planning") && l.contains("late")),
        "stderr has no line naming planning as late\n{t}"
    );
    assert!(
        !out.stdout.contains("result: SUCCESS"),
        "an aborted run reports SUCCESS\n{t}"
    );
    assert_eq!(children.len(), ROLES.len(), "spawned lines\n{t}");
    assert!(
        survivors.is_empty(),
        "processes outlived aviary: {survivors:?}\n{t}"
    );
    assert_nothing_left(&scratch, &children, &t);
}

/// The recorder records every topic, so the fault that ended the run is in the file.
#[test]
fn the_recording_of_a_late_fault_contains_the_fault_event() {
    let scratch = Scratch::new("late-rec");
    let (out, _, _) = freeze_the_planner(&scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "an aborted run exits 1\n{t}");
    let rec = Recording::read(&scratch.record);
    let faults = rec.decode::<Event>("/events");
    assert!(
        faults
            .iter()
            .any(|e| e.kind == event_kind::FAULT && e.source_str() == "planning"),
        "no FAULT event with source `planning` on /events (events: {:?}; channels: {:?})\n{t}",
        faults
            .iter()
            .map(|e| (e.kind, e.source_str(), e.text_str()))
            .collect::<Vec<_>>(),
        rec.counts()
    );
}

/// Issue 12, defect 3: a `[[process]]` that exits 0 at once, before announcing
/// readiness, held the start for the 60 s startup timeout. It is reported at once,
/// naming it, and the group is stopped.
#[test]
fn a_process_that_exits_before_it_is_ready_is_reported_at_once() {
    let scratch = Scratch::new("quitter");
    let attach = scratch.dir.join("quit.toml");
    std::fs::write(
        &attach,
        "[[process]]\nname = \"quitter\"\ncommand = \"true\"\n",
    )
    .expect("attach file");
    let out = crate::support::aviary(
        &[
            "run".as_ref(),
            crate::support::shipped_scenario("default.toml").as_os_str(),
            "--run".as_ref(),
            scratch.run.as_ref(),
            "--record".as_ref(),
            scratch.record.as_os_str(),
            "--attach".as_ref(),
            attach.as_os_str(),
        ],
        &scratch,
    );
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "{t}");
    assert!(
        t.lines().any(|l| l.contains("process `quitter` (pid ")
            && l.contains("before it announced readiness (event id 16")),
        "{t}"
    );
    assert!(
        !t.contains("no ready signal"),
        "it waited for the startup timeout\n{t}"
    );
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
}
