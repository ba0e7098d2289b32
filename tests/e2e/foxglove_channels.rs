//! The Foxglove channels every recording carries beside the raw ones: decoded with the
//! official Python readers (`mcap-protobuf-support`) and checked against the raw
//! channels and the recorded scenario by `scripts/check_foxglove.py`; and
//! `--no-foxglove` leaves exactly the raw channels, byte for byte the same.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use crate::support::{aviary, python, repo_root, shipped_scenario, Recording, Scratch};

/// `aviary run <scenario> --run <scratch.run>-<tag> --record <dir>/<tag>.mcap [extra…]`;
/// `tag` has at most 3 characters (the room a scratch's run name leaves).
fn record(scratch: &Scratch, scenario: &Path, tag: &str, extra: &[&str]) -> std::path::PathBuf {
    let path = scratch.dir.join(format!("{tag}.mcap"));
    let run = format!("{}-{tag}", scratch.run);
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "run".as_ref(),
        scenario.as_os_str(),
        "--run".as_ref(),
        run.as_ref(),
        "--record".as_ref(),
        path.as_os_str(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let out = aviary(&args, scratch);
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    path
}

fn check_with_python(recording: &Path) {
    let script = repo_root().join("scripts/check_foxglove.py");
    let out = Command::new(python())
        .arg(&script)
        .arg(recording)
        .output()
        .expect("running check_foxglove.py");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "check_foxglove.py {} failed (needs mcap-protobuf-support: ./scripts/test.sh \
         installs it)\n--- stdout ---\n{stdout}--- stderr ---\n{stderr}",
        recording.display()
    );
    assert!(stdout.contains(": ok"), "{stdout}");
}

#[test]
fn the_default_and_ch4_recordings_carry_foxglove_channels_matching_the_raw_ones() {
    let scratch = Scratch::new("foxglove-check");
    // One source topic per channel. The default scenario's quadrotor has a reference
    // topic (so a path channel), the ch4 nonholonomic vehicle an avoidance topic (so an
    // avoidance channel) and no reference. `/foxglove/log` and `/foxglove/v0/log` exist
    // but may be empty (events are rare); the checker compares them with the events.
    const COMMON: [&str; 7] = [
        "/foxglove/scene",
        "/foxglove/log",
        "/foxglove/v0/tf",
        "/foxglove/v0/camera_tf",
        "/foxglove/v0/pose",
        "/foxglove/v0/cloud",
        "/foxglove/v0/log",
    ];
    for (file, tag, extra) in [
        ("default.toml", "def", &["/foxglove/v0/path"][..]),
        (
            "ch4_single_ellipsoid.toml",
            "ch4",
            &["/foxglove/v0/avoidance"][..],
        ),
    ] {
        let path = record(&scratch, &shipped_scenario(file), tag, &[]);
        let expected: Vec<&str> = COMMON.iter().chain(extra).copied().collect();
        let mut want: Vec<String> = expected.iter().map(|t| t.to_string()).collect();
        want.sort();
        let mut got: Vec<String> = channel_shapes(&path)
            .into_keys()
            .filter(|t| t.starts_with("/foxglove/"))
            .collect();
        got.sort();
        assert_eq!(got, want, "{file}: Foxglove channels");
        let rec = Recording::read(&path);
        let counts = rec.counts();
        for topic in expected
            .iter()
            .filter(|t| !matches!(**t, "/foxglove/log" | "/foxglove/v0/log"))
        {
            assert!(
                counts.get(*topic).copied().unwrap_or(0) > 0,
                "{file}: nothing on {topic}; recorded: {counts:?}"
            );
        }
        check_with_python(&path);
    }
}

/// Per raw channel: schema (name, encoding, text), message encoding, metadata.
type ChannelShape = (String, String, Vec<u8>, String, BTreeMap<String, String>);

fn channel_shapes(path: &Path) -> BTreeMap<String, (u16, ChannelShape)> {
    let bytes = std::fs::read(path).expect("reading the recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("an MCAP file")
        .expect("a summary section");
    summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (
                c.topic.clone(),
                (
                    c.id,
                    (
                        s.name.clone(),
                        s.encoding.clone(),
                        s.data.to_vec(),
                        c.message_encoding.clone(),
                        c.metadata.clone(),
                    ),
                ),
            )
        })
        .collect()
}

#[test]
fn no_foxglove_leaves_exactly_the_raw_channels_with_identical_payloads() {
    let scratch = Scratch::new("foxglove-off");
    let scenario = shipped_scenario("default.toml");
    let with = record(&scratch, &scenario, "fox", &[]);
    let without = record(&scratch, &scenario, "raw", &["--no-foxglove"]);

    let shapes_with = channel_shapes(&with);
    let shapes_without = channel_shapes(&without);
    assert!(
        shapes_without.keys().all(|t| !t.starts_with("/foxglove/")),
        "--no-foxglove wrote Foxglove channels: {:?}",
        shapes_without.keys()
    );
    let raw_with: BTreeMap<_, _> = shapes_with
        .iter()
        .filter(|(t, _)| !t.starts_with("/foxglove/"))
        .map(|(t, s)| (t.clone(), s.clone()))
        .collect();
    assert!(
        raw_with.len() < shapes_with.len(),
        "no Foxglove channels by default"
    );
    // Same raw channels, same ids, schemas, encodings and metadata.
    assert_eq!(raw_with, shapes_without);

    // Same raw payloads, message by message (the wall-clock `/stats` excepted).
    let payloads = |path: &Path| {
        let mut out: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
        for m in Recording::read(path).messages {
            if m.topic != "/stats" && !m.topic.starts_with("/foxglove/") {
                out.entry(m.topic).or_default().push(m.data);
            }
        }
        out
    };
    let a = payloads(&with);
    let b = payloads(&without);
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (topic, msgs) in &a {
        let other = &b[topic];
        assert_eq!(msgs.len(), other.len(), "{topic}: message counts differ");
        if let Some(i) = (0..msgs.len()).find(|&i| msgs[i] != other[i]) {
            panic!("{topic}: message #{i} differs with and without the Foxglove channels");
        }
    }
}

#[test]
fn a_swarm_run_with_states_between_consensus_frames_draws_every_state_frame() {
    // States at 20 Hz, consensus at 10 Hz: every other state frame waits in the
    // converter for the next beacons. The run ends at frame 2008, so the last state
    // frame (2005) never gets them; the recorder writes what still waits when the run
    // ends, so `/foxglove/swarm` has one scene per `/swarm/state` frame
    // (check_foxglove.py checks each against its raw frame). Without that flush the
    // last scene is missing.
    let scratch = Scratch::new("foxglove-swarm");
    let scenario = scratch.scenario_variant(
        &shipped_scenario("ch8_n4_obstacle.toml"),
        "n4-20hz",
        &[
            ("state_hz = 10.0", "state_hz = 20.0"),
            ("duration_s = 900.0", "duration_s = 20.08"),
            ("goal_reached = true", "goal_reached = false"),
            ("max_mission_time_s = 900.0", "max_mission_time_s = 20.0"),
            ("formation_tolerance = 0.5", "formation_tolerance = 100.0"),
            ("velocity_tolerance = 0.05", "velocity_tolerance = 100.0"),
            ("in_goal_at_end = true", "in_goal_at_end = false"),
        ],
    );
    let path = record(&scratch, &scenario, "n4", &[]);
    let counts = Recording::read(&path).counts();
    let states = counts.get("/swarm/state").copied().unwrap_or(0);
    assert!(states > 300, "{counts:?}");
    assert_eq!(
        counts.get("/foxglove/swarm").copied().unwrap_or(0),
        states,
        "one scene per state frame: {counts:?}"
    );
    check_with_python(&path);
}
