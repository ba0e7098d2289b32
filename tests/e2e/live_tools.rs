//! `aviary topic list|echo|hz` on a live `--realtime` run and on a replay, and the
//! read-only rule: a process the scenario did not grant a topic cannot publish on it.

use aviary_interfaces::bus::{Bus, BusError};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::Topics;

use crate::support::{assert_nothing_left, aviary, shipped_scenario, Running, Scratch};

/// The rates `aviary topic hz` printed: (wall Hz, sim Hz).
fn rates(line: &str) -> (f64, f64) {
    let num_before = |unit: &str| -> f64 {
        let at = line
            .find(unit)
            .unwrap_or_else(|| panic!("no `{unit}` in `{line}`"));
        line[..at]
            .trim_end()
            .rsplit([' ', ','])
            .next()
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no number before `{unit}` in `{line}`"))
    };
    (num_before("Hz wall"), num_before("Hz sim"))
}

fn tool(args: &[&str], scratch: &Scratch) -> String {
    let out = aviary(args, scratch);
    assert_eq!(out.code(), Some(0), "aviary {args:?}\n{}", out.transcript());
    out.stdout
}

#[test]
fn topic_tools_work_on_a_realtime_run_and_on_a_replay_and_foreign_publishers_are_refused() {
    let scratch = Scratch::new("tools");
    let default = shipped_scenario("default.toml");
    let mut running = Running::spawn(
        &[
            "run".as_ref(),
            default.as_os_str(),
            "--realtime".as_ref(),
            "--run".as_ref(),
            scratch.run.as_ref(),
            "--record".as_ref(),
            scratch.record.as_os_str(),
        ],
        &scratch,
    );
    running.wait_for_stderr("the `running` line", |l| {
        l.contains("processes ready; running")
    });
    let run = scratch.run.as_str();

    // list: every topic with its type and port counts; without --run, every live run.
    let list = tool(&["topic", "list", "--run", run], &scratch);
    let row = |topic: &str| {
        list.lines()
            .find(|l| l.split_whitespace().next() == Some(topic))
            .unwrap_or_else(|| panic!("no `{topic}` row in\n{list}"))
            .to_string()
    };
    assert!(row("v0/state").contains("aviary::State"), "{list}");
    assert!(row("v0/state").contains("1/1 pub"), "{list}");
    assert!(
        row("v0/command").contains("aviary::AttitudeThrust"),
        "{list}"
    );
    assert!(
        row("v0/cloud").contains("[aviary::Point] + aviary::CloudHeader"),
        "{list}"
    );
    let all = tool(&["topic", "list"], &scratch);
    assert!(
        all.contains(&format!("run `{run}` (run, scenario `default`")),
        "{all}"
    );

    // echo: decoded field by field, one JSON object per line.
    let echo = tool(
        &[
            "topic", "echo", "v0/state", "--run", run, "-n", "3", "--json",
        ],
        &scratch,
    );
    let frames: Vec<u64> = echo
        .lines()
        .map(|l| {
            let at = l
                .find("\"frame\":")
                .unwrap_or_else(|| panic!("no frame in {l}"))
                + 8;
            l[at..]
                .chars()
                .take_while(char::is_ascii_digit)
                .collect::<String>()
                .parse()
                .expect("frame number")
        })
        .collect();
    assert_eq!(frames.len(), 3, "{echo}");
    assert!(
        frames.windows(2).all(|w| w[1] == w[0] + 10),
        "100 Hz states are 10 frames apart: {frames:?}"
    );
    let text = tool(
        &["topic", "echo", "v0/state", "--run", run, "-n", "1"],
        &scratch,
    );
    assert!(text.contains("header.vehicle: 0"), "{text}");
    assert!(text.contains("position: ["), "{text}");

    // hz: the scenario's rates, in sim time exactly and in wall time (real time).
    let hz = tool(
        &[
            "topic", "hz", "v0/state", "--run", run, "-n", "1", "--window", "1.5",
        ],
        &scratch,
    );
    let (wall, sim) = rates(hz.trim());
    assert!((sim - 100.0).abs() < 0.5, "state sim rate {sim} Hz\n{hz}");
    assert!(
        (wall - 100.0).abs() < 25.0,
        "state wall rate {wall} Hz at real time\n{hz}"
    );
    let hz = tool(
        &[
            "topic", "hz", "v0/cloud", "--run", run, "-n", "1", "--window", "1.5",
        ],
        &scratch,
    );
    let (_, sim) = rates(hz.trim());
    assert!(
        (sim - 1000.0 / 33.0).abs() < 0.5,
        "cloud sim rate {sim} Hz\n{hz}"
    );
    assert!(hz.contains("0 lost"), "{hz}");

    // Read-only by default: the command topic's single slot is control's, the
    // state's the sim's; an attached process that was not granted them is refused.
    {
        let name = scratch.run_name();
        let scenario = Scenario::from_file(name.scenario_path()).expect("the run's scenario");
        let topics = Topics::new(&name, &scenario);
        let bus = Bus::open(&name, "intruder").expect("attaching");
        for result in [
            bus.publisher(&topics.command(0)).map(|_| ()),
            bus.publisher(&topics.state(0)).map(|_| ()),
        ] {
            match result {
                Err(e @ BusError::PublisherSlotTaken { .. }) => {
                    let msg = e.to_string();
                    assert!(msg.contains("grant"), "the refusal does not say how: {msg}");
                }
                Err(e) => panic!("refused for the wrong reason: {e}"),
                Ok(()) => panic!("a foreign publisher was accepted"),
            }
        }
    }

    // Ctrl-C ends the run cleanly.
    running.signal(libc::SIGINT);
    let out = running.finish();
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "{t}");
    assert!(out.stderr.contains("run interrupted"), "{t}");
    let children = crate::support::spawned_pids(&out.stderr);
    assert_nothing_left(&scratch, &children, &t);

    // The same tools on a replay of that (interrupted, still readable) recording.
    let replay = Scratch::new("tools-replay");
    let mut playing = Running::spawn(
        &[
            "replay".as_ref(),
            scratch.record.as_os_str(),
            "--run".as_ref(),
            replay.run.as_ref(),
            "--end".as_ref(),
            "3.5".as_ref(),
        ],
        &replay,
    );
    playing.wait_for_stderr("the replay start", |l| l.contains("aviary: replaying"));
    let list = tool(&["topic", "list", "--run", &replay.run], &replay);
    assert!(list.contains("(replay, scenario `default`"), "{list}");
    let hz = tool(
        &[
            "topic",
            "hz",
            "v0/state",
            "--run",
            &replay.run,
            "-n",
            "1",
            "--window",
            "1",
        ],
        &replay,
    );
    let (wall, sim) = rates(hz.trim());
    assert!(
        (sim - 100.0).abs() < 0.5,
        "replayed state sim rate {sim} Hz\n{hz}"
    );
    assert!(
        (wall - 100.0).abs() < 25.0,
        "replay at speed 1: wall rate {wall} Hz\n{hz}"
    );
    let echo = tool(
        &[
            "topic",
            "echo",
            "v0/perception",
            "--run",
            &replay.run,
            "-n",
            "1",
            "--json",
        ],
        &replay,
    );
    assert!(echo.contains("\"distance\":"), "{echo}");
    let bad = aviary(
        &[
            "topic",
            "echo",
            "v0/nothing",
            "--run",
            &replay.run,
            "-n",
            "1",
        ],
        &replay,
    );
    assert_eq!(bad.code(), Some(2), "{}", bad.transcript());
    assert!(
        bad.stderr.contains("no topic `aviary/"),
        "{}",
        bad.transcript()
    );
    let out = playing.finish();
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    assert_nothing_left(&replay, &[], &out.transcript());

    // Channel and time selection: the states stamped in [1 s, 2 s], nothing else.
    let states = crate::support::Recording::read(&scratch.record)
        .decode::<aviary_interfaces::msgs::State>("/v0/state")
        .iter()
        .filter(|s| (1_000_000_000..=2_000_000_000).contains(&s.header.stamp_ns))
        .count();
    assert!(
        states > 50,
        "the interrupted recording is too short: {states} states in [1, 2] s"
    );
    let out = aviary(
        &[
            "replay".as_ref(),
            scratch.record.as_os_str(),
            "--max".as_ref(),
            "--topics".as_ref(),
            "v0/state".as_ref(),
            "--start".as_ref(),
            "1".as_ref(),
            "--end".as_ref(),
            "2".as_ref(),
            "--run".as_ref(),
            replay.run.as_ref(),
        ],
        &replay,
    );
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    assert!(
        out.stdout
            .contains(&format!("replayed {states} messages on 1 channels")),
        "expected exactly the {states} states of [1, 2] s\n{}",
        out.transcript()
    );
}
