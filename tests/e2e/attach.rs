//! Custom processes attached to a live run and to a replay of its recording: the Rust
//! geofence example (interfaces crate) and the Python example (PyPI iceoryx2 + the
//! generated ctypes module), both lockstep participants, receive every state; the
//! geofence's grant lets it publish events that end up in the recording.

use std::path::{Path, PathBuf};

use aviary_interfaces::msgs::{event_kind, Event, State};

use aviary_interfaces::topics::RunName;

use crate::support::{
    assert_nothing_left, assert_run_left_nothing, aviary, python, repo_root, shipped_scenario,
    spawned_pids, Recording, Scratch,
};

/// `aviary interfaces --python` into `dir/aviary_msgs.py`.
fn generate_msgs(dir: &Path, scratch: &Scratch) {
    let out = aviary(&["interfaces", "--python"], scratch);
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    std::fs::write(dir.join("aviary_msgs.py"), out.stdout).expect("writing aviary_msgs.py");
}

/// An attach file with the shipped geofence and the Python listener writing every
/// state it receives to `states_<run>.jsonl` in the scratch directory.
fn attach_file(scratch: &Scratch) -> PathBuf {
    generate_msgs(&scratch.dir, scratch);
    let geofence = std::fs::read_to_string(repo_root().join("examples/geofence/attach.toml"))
        .expect("reading examples/geofence/attach.toml");
    let listener = repo_root().join("examples/python/state_listener.py");
    let text = format!(
        "{geofence}\n[[process]]\nname = \"pylistener\"\ncommand = \"{}\"\nargs = [\"{}\", \"--msgs-dir\", \"{}\", \"--out\", \"states_{{run}}.jsonl\"]\nsubscribe = [\"clock\", \"v0/state\"]\nlockstep = true\n",
        python().display(),
        listener.display(),
        scratch.dir.display(),
    );
    let path = scratch.dir.join("attach.toml");
    std::fs::write(&path, text).expect("writing attach.toml");
    path
}

/// `(frame, seq)` of every line the Python listener wrote.
fn python_states(path: &Path) -> Vec<(u64, u64)> {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("the Python listener wrote no {}: {e}", path.display()));
    text.lines()
        .map(|l| {
            let field = |name: &str| -> u64 {
                let key = format!("\"{name}\": ");
                let at = l.find(&key).unwrap_or_else(|| panic!("no {name} in `{l}`")) + key.len();
                l[at..]
                    .chars()
                    .take_while(char::is_ascii_digit)
                    .collect::<String>()
                    .parse()
                    .unwrap_or_else(|e| panic!("{name} in `{l}`: {e}"))
            };
            (field("frame"), field("seq"))
        })
        .collect()
}

fn geofence_events(rec: &Recording) -> Vec<Event> {
    rec.decode::<Event>("/v0/events")
        .into_iter()
        .filter(|e| e.kind == event_kind::GEOFENCE)
        .collect()
}

#[test]
fn rust_and_python_processes_attach_to_a_run_and_to_its_replay_and_see_every_state() {
    let scratch = Scratch::new("attach");
    let attach = attach_file(&scratch);
    let default = shipped_scenario("default.toml");

    // 1. Live run with both attached.
    let out = aviary(
        &[
            "run".as_ref(),
            default.as_os_str(),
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
    assert_eq!(
        out.code(),
        Some(0),
        "the run with attached processes failed\n{t}"
    );
    for name in ["geofence", "pylistener"] {
        assert!(
            out.stderr
                .contains(&format!("aviary: spawned process `{name}` (pid ")),
            "`{name}` was not launched\n{t}"
        );
    }
    let rec = Recording::read(&scratch.record);
    let states = rec.decode::<State>("/v0/state");
    assert!(states.len() > 1000, "only {} states recorded", states.len());

    // The Python participant received every recorded state, in order, none lost.
    let got = python_states(&scratch.dir.join(format!("states_{}.jsonl", scratch.run)));
    let want: Vec<(u64, u64)> = states
        .iter()
        .map(|s| (s.header.frame, s.header.seq))
        .collect();
    assert_eq!(
        got.len(),
        want.len(),
        "Python received a different number of states\n{t}"
    );
    assert!(
        got == want,
        "Python's (frame, seq) differ from the recording"
    );

    // The geofence (granted v0/events) reported the dip below 1.2 m and the return,
    // at the states where the recorded altitude crossed it.
    let ev = geofence_events(&rec);
    let crossings: Vec<u64> = states
        .windows(2)
        .filter(|w| (w[0].position[2] >= 1.2) != (w[1].position[2] >= 1.2))
        .map(|w| w[1].header.frame)
        .collect();
    assert_eq!(
        ev.iter().map(|e| e.header.frame).collect::<Vec<_>>(),
        crossings,
        "geofence events are not at the recorded crossings of z = 1.2 m: {:?}",
        ev.iter().map(|e| e.text_str()).collect::<Vec<_>>()
    );
    assert_eq!(
        ev.iter().map(|e| e.code).collect::<Vec<_>>(),
        [1, 0],
        "expected a breach then a re-entry"
    );
    assert!(ev.iter().all(|e| e.source_str() == "geofence"));
    let mut children = spawned_pids(&out.stderr);
    assert_nothing_left(&scratch, &children, &t);

    // 2. Replay of that recording as fast as the participants allow, both attached.
    let replay_run = format!("{}-r", scratch.run);
    let out = aviary(
        &[
            "replay".as_ref(),
            scratch.record.as_os_str(),
            "--max".as_ref(),
            "--run".as_ref(),
            replay_run.as_ref(),
            "--attach".as_ref(),
            attach.as_os_str(),
        ],
        &scratch,
    );
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "the replay failed\n{t}");
    let got = python_states(&scratch.dir.join(format!("states_{replay_run}.jsonl")));
    assert!(
        got == want,
        "during the replay Python received {} states, the recording has {}",
        got.len(),
        want.len()
    );
    assert!(
        out.stderr.contains(&format!(
            "aviary-geofence: done, {} states checked",
            want.len()
        )),
        "the geofence did not check every replayed state\n{t}"
    );
    children.extend(spawned_pids(&out.stderr));
    let replay_name = RunName::new(&replay_run).expect("valid run name");
    assert_run_left_nothing(&replay_name, &children, &t);
}
