//! Issue 12, defect 8: a recording whose recorder was killed is readable by Aviary.
//! Its file has no footer and a torn last chunk; replay, the summary, report and resim
//! read it up to the tear with a warning, and `aviary recover` rewrites what is readable
//! as a complete, indexed file that a strict reader reads whole. A device such as
//! `/dev/zero` is refused at once (it would map endless zeros).

use crate::support::{aviary, shipped_scenario, Recording, Running, Scratch};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

#[test]
fn a_killed_recorders_file_is_read_with_a_warning_and_recovered_whole() {
    let scratch = Scratch::new("crashsafe");
    let scenario = scratch.scenario_variant(
        &shipped_scenario("default.toml"),
        "rt",
        &[("duration_s = 45.0", "duration_s = 45.0\nrealtime = true")],
    );
    let mut running = Running::start(&scenario, &scratch);
    running.wait_for_stderr("the `running` line", |l| {
        l.contains("processes ready; running")
    });
    // Real time, until the planner switches to avoidance (≈ 5.5 s of sim time): the
    // recorder has closed a chunk per simulated second by then.
    running.wait_for_stderr("the switch to ObstacleAvoidance", |l| {
        l.contains("-> ObstacleAvoidance")
    });
    let recorder = running.pid_of("recorder");
    // SAFETY: kill(2) on this run's recorder, alive (the run is going).
    assert_eq!(unsafe { libc::kill(recorder as i32, libc::SIGKILL) }, 0);
    let out = running.finish();
    let t = out.transcript();
    assert_eq!(
        out.code(),
        Some(1),
        "a run without its recorder aborts\n{t}"
    );
    let bytes = std::fs::read(&scratch.record).expect("the torn recording");
    assert!(
        !bytes.ends_with(MAGIC),
        "the killed recorder finished its file?"
    );
    assert!(t.contains("is incomplete"), "the run's summary warns\n{t}");

    // Replay reads it to the tear, with the warning.
    let replay = Scratch::new("crashsafe-replay");
    let o = aviary(
        &[
            "replay".as_ref(),
            scratch.record.as_os_str(),
            "--max".as_ref(),
            "--run".as_ref(),
            replay.run.as_ref(),
        ],
        &replay,
    );
    let t = o.transcript();
    assert_eq!(o.code(), Some(0), "{t}");
    assert!(
        t.contains("is incomplete") && t.contains("aviary recover"),
        "{t}"
    );

    // Recover: a finished file, every message a strict reader can read.
    let fixed = scratch.dir.join("fixed.mcap");
    let o = aviary(
        &[
            "recover".as_ref(),
            scratch.record.as_os_str(),
            "--out".as_ref(),
            fixed.as_os_str(),
        ],
        &scratch,
    );
    let t = o.transcript();
    assert_eq!(o.code(), Some(0), "{t}");
    let fixed_bytes = std::fs::read(&fixed).expect("recovered file");
    assert!(fixed_bytes.ends_with(MAGIC), "not a finished file");
    let rec = Recording::read(&fixed);
    let n: usize = rec.counts().values().sum();
    assert!(
        t.contains(&format!("recovered {n} messages")),
        "the strict reader reads {n} messages\n{t}"
    );
    // At least 3 s of the ≥ 5 s flown, at 100 Hz, survived the kill (chunks close
    // every simulated second; the recorder lags at most `max_lag_frames`).
    assert!(rec.count("/v0/state") >= 300, "{:?}", rec.counts());
    // The recovered file's control outputs are what control computes from its inputs.
    let o = aviary(
        &[
            "resim".as_ref(),
            fixed.as_os_str(),
            "--service".as_ref(),
            "control".as_ref(),
        ],
        &scratch,
    );
    assert_eq!(o.code(), Some(0), "{}", o.transcript());
    assert!(o.stdout.starts_with("no divergence"), "{}", o.transcript());
}

#[test]
fn a_device_is_refused_as_a_recording() {
    let scratch = Scratch::new("devzero");
    for args in [
        &["replay", "/dev/zero", "--max"][..],
        &["recover", "/dev/zero"][..],
        &["report", "/dev/zero", "--out", "out"][..],
        &["resim", "/dev/zero", "--service", "control"][..],
    ] {
        let o = aviary(args, &scratch);
        let t = o.transcript();
        assert_eq!(o.code(), Some(2), "{args:?}\n{t}");
        assert!(t.contains("is not a regular file"), "{args:?}\n{t}");
    }
}
