//! Issue 12, defects 6 and 7: run names and dead runs.
//!
//! - A second `aviary run` with a live run's `--run` name is refused (exit 2, naming the
//!   live supervisor's pid) and touches nothing of it: before, it deleted the live run's
//!   files, which then lost its events and reported FAILURE for a vehicle at its goal.
//! - A SIGKILLed supervisor's run (its children die with it) is swept: by the next
//!   `aviary run` of any name, and by `aviary clean`, which never touches a live run.

use std::path::Path;

use aviary_interfaces::bus::run_shm_files;
use aviary_interfaces::topics::RunName;

use crate::support::{
    assert_nothing_left, aviary, run, shipped_scenario, spawned_pids, Running, Scratch,
};

/// The default scenario in real time for `seconds`, judged only on safety.
fn realtime(scratch: &Scratch, seconds: &str) -> std::path::PathBuf {
    scratch.scenario_variant(
        &shipped_scenario("default.toml"),
        "rt",
        &[
            (
                "duration_s = 45.0",
                &format!("duration_s = {seconds}\nrealtime = true"),
            ),
            ("goal_reached = true", "goal_reached = false"),
        ],
    )
}

#[test]
fn a_second_run_with_a_live_run_name_is_refused() {
    let scratch = Scratch::new("livename");
    let mut live = Running::start(&realtime(&scratch, "3.0"), &scratch);
    live.wait_for_stderr("the `running` line", |l| {
        l.contains("processes ready; running")
    });
    let second = Scratch::new("livename2");
    let out = aviary(
        &[
            "run",
            shipped_scenario("default.toml").to_str().expect("utf-8"),
            "--run",
            scratch.run.as_str(),
            "--record",
            second.record.to_str().expect("utf-8"),
        ],
        &second,
    );
    let t = out.transcript();
    assert_eq!(out.code(), Some(2), "{t}");
    assert!(
        t.contains(&format!("run `{}` is live", scratch.run))
            && t.contains(&format!("supervisor pid {}", live.child_pid())),
        "{t}"
    );
    assert!(
        !second.record.exists(),
        "the refused run recorded something"
    );
    let out = live.finish();
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "the live run was disturbed\n{t}");
    assert!(t.contains("result: SUCCESS"), "{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
}

/// Starts a real-time run and SIGKILLs its supervisor once it runs; its run name.
fn killed_run(scratch: &Scratch) -> RunName {
    let mut r = Running::start(&realtime(scratch, "30.0"), scratch);
    r.wait_for_stderr("the `running` line", |l| {
        l.contains("processes ready; running")
    });
    r.signal(libc::SIGKILL);
    // Returns once every child has closed the shared stderr: they died with it.
    let out = r.finish();
    assert_eq!(out.code(), None, "killed by a signal\n{}", out.transcript());
    scratch.run_name()
}

/// What a run still has: shared-memory files and whether its directory exists.
fn traces(run: &RunName) -> (usize, bool) {
    (
        run_shm_files(run).len(),
        Path::new(&run.root_path()).exists(),
    )
}

#[test]
fn a_killed_supervisors_run_is_swept_by_the_next_run_and_by_clean() {
    // Another process (a parallel test's run) may sweep it first: that is the
    // feature too, so the leftovers are only reported, and the end state is checked.
    let first = Scratch::new("swept");
    let dead = killed_run(&first);
    eprintln!("left by the killed run: {:?}", traces(&dead));
    let other = Scratch::new("sweeper");
    let out = run(&shipped_scenario("default.toml"), &other);
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    assert_eq!(
        traces(&dead),
        (0, false),
        "the next run did not sweep `{dead}`"
    );

    let second = Scratch::new("cleaned");
    let dead = killed_run(&second);
    let left = traces(&dead);
    let out = aviary(&["clean"], &second);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "{t}");
    assert!(t.contains("dead run(s) removed"), "{t}");
    if left.0 > 0 {
        assert!(
            t.contains(&format!("removed run `{dead}`")) || traces(&dead) == (0, false),
            "{t}"
        );
    }
    assert_eq!(
        traces(&dead),
        (0, false),
        "`aviary clean` left `{dead}`\n{t}"
    );
}
