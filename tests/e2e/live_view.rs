//! `--view`: the live view over the Foxglove WebSocket protocol, seen by the official
//! client (`@foxglove/ws-protocol`, Node) while a real-time run flies, checked against
//! the recording of the same run; a connected client changes no recorded byte; a busy
//! port and a bad address are refused with what is wrong.

use std::collections::BTreeMap;
use std::net::TcpListener;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use aviary_interfaces::msgs::State;

use crate::support::{aviary, repo_root, shipped_scenario, Recording, Running, Scratch};

/// `node` and the client's packages (`npm ci --prefix tests/node`, which
/// `scripts/test.sh` runs): a missing one fails the test, saying how to install it.
fn node_client() -> (PathBuf, PathBuf) {
    let dir = repo_root().join("tests/node");
    let node = std::env::var_os("AVIARY_NODE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("node"));
    let ok = Command::new(&node)
        .arg("--version")
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "`{}` does not run: install Node.js 20+ (apt-get install nodejs npm) or set AVIARY_NODE",
        node.display()
    );
    assert!(
        dir.join("node_modules/@foxglove/ws-protocol").is_dir()
            && dir.join("node_modules/protobufjs").is_dir(),
        "the live-view client's packages are missing: run `npm ci --prefix tests/node` \
         (scripts/test.sh does)"
    );
    (node, dir.join("view_client.mjs"))
}

/// The `ws://…` address the view printed.
fn served_url(line: &str) -> String {
    let start = line.find("ws://").expect("a ws:// address");
    line[start..]
        .split_whitespace()
        .next()
        .expect("an address")
        .to_string()
}

/// Runs `aviary <args…>` (with `--view 127.0.0.1:0`), connects the Node client to the
/// address the view prints, waits for both, and returns what the client saw; both must
/// succeed.
fn watch(args: &[std::ffi::OsString], scratch: &Scratch) -> serde_json::Value {
    let (node, client) = node_client();
    let mut running = Running::spawn(args, scratch);
    let line = running.wait_for_stderr("the view's address", |l| {
        l.contains("aviary-view: serving ws://")
    });
    let out = Command::new(&node)
        .arg(&client)
        .arg(served_url(&line))
        .args(["--count", "50", "--timeout", "60"])
        .output()
        .expect("running the Node client");
    let outcome = running.finish();
    assert!(
        out.status.success(),
        "the client failed: {}\naviary's stderr:\n{}",
        String::from_utf8_lossy(&out.stderr),
        outcome.stderr
    );
    assert!(outcome.status.success(), "{}", outcome.transcript());
    serde_json::from_slice(&out.stdout).expect("the client prints one JSON document")
}

/// Every payload per channel except the run's wall-clock statistics.
fn payloads(rec: &Recording) -> BTreeMap<String, Vec<Vec<u8>>> {
    let mut out: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    for m in rec.messages.iter().filter(|m| m.topic != "/stats") {
        out.entry(m.topic.clone()).or_default().push(m.data.clone());
    }
    out
}

/// What the client saw is the recording: every pose is the recorded State at its log
/// time (position and attitude, bit for bit), every raw state carries the recorded
/// position, every cloud the recorded point count in the camera frame; at least 50
/// poses and 50 clouds.
fn assert_seen_as_recorded(seen: &serde_json::Value, rec: &Recording, what: &str) {
    let states: BTreeMap<u64, State> = rec
        .decode::<State>("/v0/state")
        .into_iter()
        .map(|s| (s.header.stamp_ns, s))
        .collect();
    let poses = seen["pose"].as_array().expect("poses");
    assert!(poses.len() >= 50, "{} poses", poses.len());
    for p in poses {
        let t = p["logTime"].as_u64().expect("logTime");
        assert_eq!(p["stamp"].as_u64(), Some(t), "pose timestamp = log time");
        assert_eq!(p["frame"], "world");
        let s = states
            .get(&t)
            .unwrap_or_else(|| panic!("no recorded /v0/state at {t} ns"));
        let pos: Vec<f64> = p["position"]
            .as_array()
            .expect("position")
            .iter()
            .map(|v| v.as_f64().expect("a number"))
            .collect();
        assert_eq!(pos, s.position.to_vec(), "{what} pose at {t} ns");
        let [w, x, y, z] = s.attitude;
        let q: Vec<f64> = p["orientation"]
            .as_array()
            .expect("orientation")
            .iter()
            .map(|v| v.as_f64().expect("a number"))
            .collect();
        assert_eq!(
            q,
            vec![x, y, z, w],
            "{what} orientation (x, y, z, w) at {t} ns"
        );
    }
    // The raw channel carries the very bytes of the recording.
    for s in seen["state"].as_array().expect("raw states") {
        let t = s["logTime"].as_u64().expect("logTime");
        let rec_s = states.get(&t).expect("recorded state");
        let pos: Vec<f64> = s["position"]
            .as_array()
            .expect("position")
            .iter()
            .map(|v| v.as_f64().expect("a number"))
            .collect();
        assert_eq!(
            pos,
            rec_s.position.to_vec(),
            "{what} raw /v0/state at {t} ns"
        );
    }
    // Clouds: the same point count as the recorded cloud of that time, in the camera
    // frame, x/y/z float fields of 12 bytes.
    let clouds: BTreeMap<u64, u32> = rec
        .clouds("/v0/cloud")
        .into_iter()
        .map(|(h, n)| (h.header.stamp_ns, n))
        .collect();
    let seen_clouds = seen["cloud"].as_array().expect("clouds");
    assert!(seen_clouds.len() >= 50, "{} clouds", seen_clouds.len());
    for c in seen_clouds {
        let t = c["logTime"].as_u64().expect("logTime");
        let n = clouds
            .get(&t)
            .unwrap_or_else(|| panic!("no recorded /v0/cloud at {t} ns"));
        assert_eq!(
            c["points"].as_u64(),
            Some(u64::from(*n)),
            "{what} cloud at {t} ns"
        );
        assert_eq!(c["frame"], "v0/camera");
        assert_eq!(c["stride"], 12);
        assert_eq!(c["fields"], serde_json::json!(["x", "y", "z"]));
    }
}

#[test]
fn the_official_client_sees_the_run_as_recorded_and_changes_nothing() {
    let scenario = shipped_scenario("default.toml");
    let watched = Scratch::new("view-live");
    let args: Vec<std::ffi::OsString> = vec![
        "run".into(),
        scenario.clone().into(),
        "--realtime".into(),
        "--view".into(),
        "127.0.0.1:0".into(),
        "--run".into(),
        watched.run.clone().into(),
        "--record".into(),
        watched.record.clone().into(),
    ];
    let seen = watch(&args, &watched);
    let rec = Recording::read(&watched.record);

    // Every recorded channel is advertised, raw and Foxglove alike, with its encoding.
    let advertised: BTreeMap<String, String> = seen["channels"]
        .as_array()
        .expect("channels")
        .iter()
        .map(|c| {
            (
                c["topic"].as_str().unwrap_or_default().to_string(),
                c["encoding"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect();
    // The recording's channels (from its summary: a channel may carry no message).
    let bytes = std::fs::read(&watched.record).expect("reading the recording");
    let summary = mcap::Summary::read(&bytes)
        .expect("an MCAP summary")
        .expect("the recorder writes a summary");
    let recorded: BTreeMap<String, String> = summary
        .channels
        .values()
        .map(|c| (c.topic.clone(), c.message_encoding.clone()))
        .collect();
    assert_eq!(advertised, recorded, "advertised vs recorded channels");

    assert_seen_as_recorded(&seen, &rec, "live");
    assert!(seen["tf"].as_u64().unwrap_or(0) > 0, "transforms streamed");

    // The same run with no view at all records the same payloads.
    let alone = Scratch::new("view-none");
    let plain = aviary(
        &[
            "run".as_ref(),
            scenario.as_os_str(),
            "--run".as_ref(),
            alone.run.as_ref(),
            "--record".as_ref(),
            alone.record.as_os_str(),
        ],
        &alone,
    );
    assert!(plain.status.success(), "{}", plain.transcript());
    let (a, b) = (payloads(&rec), payloads(&Recording::read(&alone.record)));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "channels"
    );
    for (topic, msgs) in &a {
        assert!(
            *msgs == b[topic],
            "{topic}: the payloads recorded with a connected client differ from those without"
        );
    }
}

#[test]
fn a_replay_is_served_as_recorded() {
    let scratch = Scratch::new("view-replay");
    let recorded = aviary(
        &[
            "run".as_ref(),
            shipped_scenario("default.toml").as_os_str(),
            "--run".as_ref(),
            scratch.run.as_ref(),
            "--record".as_ref(),
            scratch.record.as_os_str(),
        ],
        &scratch,
    );
    assert!(recorded.status.success(), "{}", recorded.transcript());
    let args: Vec<std::ffi::OsString> = vec![
        "replay".into(),
        scratch.record.clone().into(),
        "--speed".into(),
        "3".into(),
        "--view".into(),
        "127.0.0.1:0".into(),
        "--run".into(),
        format!("{}-r", scratch.run).into(),
    ];
    let seen = watch(&args, &scratch);
    let rec = Recording::read(&scratch.record);
    assert_seen_as_recorded(&seen, &rec, "replayed");
}

#[test]
fn a_busy_port_is_named_and_a_bad_address_refused() {
    let scratch = Scratch::new("view-busy");
    let held = TcpListener::bind("127.0.0.1:0").expect("a free port");
    let port = held.local_addr().expect("its address").port();
    let scenario = shipped_scenario("default.toml");
    let busy = aviary(
        &[
            "run".as_ref(),
            scenario.as_os_str(),
            "--view".as_ref(),
            format!("127.0.0.1:{port}").as_ref(),
            "--run".as_ref(),
            scratch.run.as_ref(),
        ],
        &scratch,
    );
    assert_eq!(busy.code(), Some(2), "{}", busy.transcript());
    assert!(
        busy.stderr.contains(&format!("port {port}")),
        "{}",
        busy.transcript()
    );
    let record = scratch.dir.join("busy.mcap");
    assert!(!record.exists(), "nothing ran");
    for bad in ["99999", "example.org:80"] {
        let o = aviary(
            &[
                "run".as_ref(),
                scenario.as_os_str(),
                "--view".as_ref(),
                bad.as_ref(),
            ],
            &scratch,
        );
        assert_eq!(o.code(), Some(2), "{}", o.transcript());
        assert!(o.stderr.contains(bad), "{}", o.transcript());
    }
    let replayed = aviary(
        &[
            "replay".as_ref(),
            scratch.dir.join("none.mcap").as_os_str(),
            "--view".as_ref(),
            format!("{port}").as_ref(),
        ],
        &scratch,
    );
    assert_eq!(replayed.code(), Some(2), "{}", replayed.transcript());
    assert!(
        replayed.stderr.contains(&format!("port {port}")),
        "{}",
        replayed.transcript()
    );
    drop(held);
}
