//! End-to-end: the quick modes run every transport and size across real processes,
//! exit 0, write their JSON, and leave no process or shared memory behind. Nothing
//! about speed is asserted (speed lives in the numbers the commands print).

use std::process::{Command, Output};

/// Runs `aviary-bench ARGS --quick --json FILE`; returns its output, JSON and pid.
fn quick(command: &str) -> (Output, serde_json::Value, u32) {
    let json = std::env::temp_dir().join(format!(
        "aviary-bench-test-{command}-{}.json",
        std::process::id()
    ));
    let child = Command::new(env!("CARGO_BIN_EXE_aviary-bench"))
        .args([command, "--quick", "--json"])
        .arg(&json)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start aviary-bench");
    let pid = child.id();
    let out = child.wait_with_output().expect("wait for aviary-bench");
    assert!(
        out.status.success(),
        "{command} --quick failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&json).expect("JSON written");
    let _ = std::fs::remove_file(&json);
    let value = serde_json::from_str(&text).expect("valid JSON");
    (out, value, pid)
}

/// Shared-memory files and root directories of the namespaces of process `pid`.
fn leftovers(pid: u32) -> Vec<String> {
    let shm = format!("aviary_bench-{pid}-");
    let root = format!("bench-{pid}-");
    let list = |dir: &str, prefix: &str| -> Vec<String> {
        std::fs::read_dir(dir)
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n.starts_with(prefix))
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut all = list("/dev/shm", &shm);
    all.extend(list("/tmp/aviary", &root));
    all
}

/// Live processes whose command line names a namespace of process `pid` (its peers,
/// had any survived it).
fn peers_of(pid: u32) -> Vec<String> {
    let needle = format!("bench-{pid}-");
    std::fs::read_dir("/proc")
        .map(|d| {
            d.flatten()
                .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
                .map(|c| String::from_utf8_lossy(&c).replace('\0', " "))
                .filter(|c| c.contains(&needle))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn bus_hop_quick_runs_every_transport_and_size() {
    let (out, json, pid) = quick("bus-hop");
    let table = String::from_utf8_lossy(&out.stdout);
    for label in [
        "aviary bus",
        "bare iceoryx2",
        "uds + postcard",
        "Clock (56 B)",
        "cloud 64 KiB (5461 pts)",
        "cloud 1 MiB (87381 pts)",
        "aviary / bare",
        "socket / aviary",
    ] {
        assert!(table.contains(label), "missing `{label}` in\n{table}");
    }
    let rows = json["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 9);
    for r in rows {
        assert!(r["one_way"]["n"].as_u64().is_some_and(|n| n > 0), "{r}");
        assert!(r["stream_messages"].as_u64().is_some_and(|n| n > 0), "{r}");
    }
    assert_eq!(json["ratios"].as_array().expect("ratios").len(), 4);
    assert_eq!(leftovers(pid), Vec::<String>::new());
    assert_eq!(peers_of(pid), Vec::<String>::new());
}

#[test]
fn lockstep_quick_runs_both_loops() {
    let (out, json, pid) = quick("lockstep");
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("aviary chain") && table.contains("bare ring"),
        "{table}"
    );
    assert!(json["chain"]["n"].as_u64().is_some_and(|n| n > 0));
    assert_eq!(json["chain"]["n"], json["ring"]["n"]);
    assert!(json["ratio_p50"].as_f64().is_some());
    assert_eq!(leftovers(pid), Vec::<String>::new());
    assert_eq!(peers_of(pid), Vec::<String>::new());
}

#[test]
fn swarm_quick_measures_every_size_through_the_whole_group() {
    let (out, json, pid) = quick("swarm");
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("beacon fan-out") && table.contains("bare iceoryx2"),
        "{table}"
    );
    let sizes = json["sizes"].as_array().expect("sizes");
    assert_eq!(
        sizes
            .iter()
            .map(|s| s["agents"].as_u64())
            .collect::<Vec<_>>(),
        vec![Some(10), Some(30)]
    );
    for s in sizes {
        // Each size ran once through sim, consensus and recorder, and each part of
        // the step was measured from the recording.
        assert!(s["rtf"][0].as_f64().is_some_and(|r| r > 0.0), "{s}");
        for part in ["sim_physics_us", "law_us", "beacons_us", "recorder_busy_us"] {
            assert!(s[part].as_f64().is_some_and(|x| x > 0.0), "{part}: {s}");
        }
        assert!(
            s["exchange_aviary_p50_ns"].as_u64().is_some_and(|x| x > 0),
            "{s}"
        );
        assert!(
            s["exchange_bare_p50_ns"].as_u64().is_some_and(|x| x > 0),
            "{s}"
        );
    }
    assert_eq!(leftovers(pid), Vec::<String>::new());
    assert_eq!(peers_of(pid), Vec::<String>::new());
}
