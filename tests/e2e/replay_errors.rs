//! Bad replay input is refused with exit code 2 and a message naming what is wrong,
//! before anything is published: a recording whose message layout differs from this
//! build's, a file that is not a recording, an attach file granting what cannot be
//! granted, a bad speed, a recorded scenario out of its bounds (issue 12, defect 2:
//! `--speed 1e-300` and a recorded `timeout_s = 1e300` panicked), and `topic hz` with a
//! window past its bound (`--window 1e300` panicked).

use std::collections::BTreeMap;

use aviary_interfaces::msgs::{Header, State};
use aviary_interfaces::schema::{ros2msg_text, Schema};
use aviary_recorder::{encode_cdr, ChannelSpec, McapRecorder};

use crate::support::{aviary, shipped_scenario, Scratch};

/// A one-message recording of the default scenario whose `/v0/state` channel claims
/// layout `hash`.
fn recording_with_layout(scratch: &Scratch, hash: u64) -> std::path::PathBuf {
    let scenario = std::fs::read_to_string(shipped_scenario("default.toml")).expect("scenario");
    recording_of(scratch, &format!("layout-{hash:x}"), &scenario, hash)
}

/// A one-message recording (`/v0/state`, layout `hash`) of the scenario `scenario`.
fn recording_of(scratch: &Scratch, name: &str, scenario: &str, hash: u64) -> std::path::PathBuf {
    let path = scratch.dir.join(format!("{name}.mcap"));
    let mut mcap = McapRecorder::create(&path).expect("creating the MCAP");
    let scenario = scenario.to_string();
    let mut meta = BTreeMap::new();
    meta.insert("scenario_toml".to_string(), scenario);
    mcap.metadata("aviary.run", meta).expect("metadata");
    let s = State::schema();
    let ch = mcap
        .add_channel(&ChannelSpec {
            topic: "/v0/state".into(),
            schema_name: s.ros2_schema_name(),
            schema_text: ros2msg_text(s),
            type_name: s.type_name.into(),
            layout_hash: hash,
        })
        .expect("channel");
    let mut buf = Vec::new();
    let msg = State {
        header: Header::new(0, 0, 0, 0),
        ..Default::default()
    };
    encode_cdr(&msg, &mut buf);
    mcap.write(ch, 0, 0, &buf).expect("message");
    mcap.finish().expect("finishing");
    path
}

fn refused(args: &[&std::ffi::OsStr], scratch: &Scratch, needles: &[&str]) {
    let out = aviary(args, scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(2), "bad input must exit 2\n{t}");
    for n in needles {
        assert!(
            out.stderr.contains(n),
            "the error does not mention `{n}`\n{t}"
        );
    }
    assert!(
        !out.stdout.contains("replayed"),
        "something was replayed\n{t}"
    );
}

#[test]
fn bad_replay_input_is_refused_naming_the_problem() {
    let scratch = Scratch::new("replay-bad");
    let run = scratch.run.as_str();

    // The same layout replays (control case), a changed one is refused naming the type.
    let good = recording_with_layout(&scratch, State::schema().layout_hash());
    let out = aviary(
        &[
            "replay".as_ref(),
            good.as_os_str(),
            "--max".as_ref(),
            "--run".as_ref(),
            run.as_ref(),
        ],
        &scratch,
    );
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    assert!(
        out.stdout.contains("replayed 1 messages"),
        "{}",
        out.transcript()
    );
    let changed = recording_with_layout(&scratch, State::schema().layout_hash() ^ 1);
    refused(
        &[
            "replay".as_ref(),
            changed.as_os_str(),
            "--run".as_ref(),
            run.as_ref(),
        ],
        &scratch,
        &["/v0/state", "`aviary::State`", "layout", "changed"],
    );

    // Not a recording.
    let text = scratch.dir.join("not.mcap");
    std::fs::write(&text, "hello").expect("writing");
    refused(
        &[
            "replay".as_ref(),
            text.as_os_str(),
            "--run".as_ref(),
            run.as_ref(),
        ],
        &scratch,
        &["cannot read recording", "not.mcap"],
    );

    // An attach file granting the vehicle state (the sim's) is refused at its line.
    let attach = scratch.dir.join("grab.toml");
    std::fs::write(
        &attach,
        "[[process]]\nname = \"grabber\"\ncommand = \"true\"\npublish = [\"v0/state\"]\n",
    )
    .expect("writing");
    refused(
        &[
            "replay".as_ref(),
            good.as_os_str(),
            "--attach".as_ref(),
            attach.as_os_str(),
            "--run".as_ref(),
            run.as_ref(),
        ],
        &scratch,
        &["grab.toml:4", "process[0].publish[0]", "cannot be granted"],
    );

    // A bad speed: zero, below and above the bounds, not a number.
    for speed in ["0", "1e-300", "1e300", "NaN"] {
        refused(
            &[
                "replay".as_ref(),
                good.as_os_str(),
                "--speed".as_ref(),
                speed.as_ref(),
            ],
            &scratch,
            &["--speed must be between 0.001 and 1000000", speed],
        );
    }

    // A recorded scenario out of its bounds (a file written by another tool, or an
    // older build) is refused naming the field, as `aviary check` would.
    let scenario = std::fs::read_to_string(shipped_scenario("default.toml")).expect("scenario");
    let huge = scenario.replacen("timeout_s = 20.0", "timeout_s = 1e300", 1);
    assert_ne!(huge, scenario);
    let huge = recording_of(
        &scratch,
        "huge-timeout",
        &huge,
        State::schema().layout_hash(),
    );
    refused(
        &[
            "replay".as_ref(),
            huge.as_os_str(),
            "--max".as_ref(),
            "--run".as_ref(),
            run.as_ref(),
        ],
        &scratch,
        &["lockstep.timeout_s", "must be at most 86400 s"],
    );
}

#[test]
fn topic_hz_refuses_a_window_past_its_bound() {
    let scratch = Scratch::new("hz-window");
    for window in ["1e300", "0", "NaN", "3600.5"] {
        let out = aviary(&["topic", "hz", "v0/state", "--window", window], &scratch);
        let t = out.transcript();
        assert_eq!(out.code(), Some(2), "--window {window}\n{t}");
        assert!(
            out.stderr
                .contains("--window must be above 0 and at most 3600 s"),
            "{t}"
        );
    }
}
