//! Granting a vehicle's command topic to a custom process hands it over: control
//! leaves the single publisher slot free, the process gets it, the sim validates what
//! it sends (a NaN command is rejected, naming the process) and waits for it (a missing
//! command is a lockstep fault that names the process, not control).

use aviary_interfaces::msgs::{event_kind, AttitudeThrust, Event, State};
use aviary_interfaces::scenario::Scenario;

use crate::support::{
    assert_nothing_left, aviary, python, shipped_scenario, spawned_pids, Recording, Scratch,
};

/// A pilot that takes the command slot, announces readiness, sends one NaN command for
/// frame 0 and then nothing.
const PILOT: &str = r#"
import os, signal, sys
sys.path.insert(0, sys.argv[1])
import iceoryx2 as iox2
import aviary_msgs as m

run = os.environ["AVIARY_RUN"]
cfg = iox2.config.default()
cfg.global_cfg.prefix = iox2.FileName.new(m.shm_prefix(run))
cfg.global_cfg.root_path = iox2.Path.new(m.root_path(run))
node = iox2.NodeBuilder.new().name(iox2.NodeName.new("pilot")).config(cfg).create(iox2.ServiceType.Ipc)
name = iox2.ServiceName.new(m.topic(run, "v0/command"))
pub = node.service_builder(name).publish_subscribe(m.AttitudeThrust).open().publisher_builder().create()
cmd_event = node.service_builder(name).event().open().notifier_builder().create()
ready = node.service_builder(iox2.ServiceName.new(m.topic(run, "ready"))).event().open().notifier_builder().create()
ready.notify_with_custom_event_id(iox2.EventId.new(int(os.environ["AVIARY_PROCESS_ID"])))
cmd = m.AttitudeThrust()
cmd.header.vehicle = 0
cmd.header.frame = 0
cmd.thrust = float("nan")
cmd.attitude[0] = 1.0
pub.send_copy(cmd)
cmd_event.notify()
print("pilot: sent a NaN command", file=sys.stderr, flush=True)
signal.pause()  # until the supervisor stops the group
"#;

#[test]
fn a_granted_command_topic_is_handed_over_and_its_owner_is_validated_and_blamed() {
    let scratch = Scratch::new("handover");
    let msgs = aviary(&["interfaces", "--python"], &scratch);
    assert_eq!(msgs.code(), Some(0), "{}", msgs.transcript());
    std::fs::write(scratch.dir.join("aviary_msgs.py"), msgs.stdout).expect("writing");
    let pilot = scratch.dir.join("pilot.py");
    std::fs::write(&pilot, PILOT).expect("writing pilot.py");
    let scenario = scratch.scenario_variant(
        &shipped_scenario("default.toml"),
        "handover",
        &[("timeout_s = 20.0", "timeout_s = 2.0")],
    );
    let attach = scratch.dir.join("pilot.toml");
    std::fs::write(
        &attach,
        format!(
            "[[process]]\nname = \"pilot\"\ncommand = \"{}\"\nargs = [\"{}\", \"{}\"]\npublish = [\"v0/command\"]\n",
            python().display(),
            pilot.display(),
            scratch.dir.display()
        ),
    )
    .expect("writing pilot.toml");

    let out = aviary(
        &[
            "run".as_ref(),
            scenario.as_os_str(),
            "--attach".as_ref(),
            attach.as_os_str(),
            "--run".as_ref(),
            scratch.run.as_ref(),
            "--record".as_ref(),
            scratch.record.as_os_str(),
        ],
        &scratch,
    );
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "the run must abort\n{t}");
    assert!(
        out.stderr.contains("pilot: sent a NaN command"),
        "the pilot got no slot\n{t}"
    );
    assert!(
        out.stderr
            .lines()
            .any(|l| l.contains("fault (pilot)") && l.contains("rejected command of vehicle 0")),
        "the NaN command was not rejected naming the pilot\n{t}"
    );
    assert!(
        out.stderr.lines().any(|l| l.contains("run aborted")
            && l.contains("process `pilot` is late")
            && l.contains("command of vehicle 0")),
        "the missing command does not blame the pilot\n{t}"
    );
    let children = spawned_pids(&out.stderr);
    assert_nothing_left(&scratch, &children, &t);

    // The recording: the pilot's NaN command is there, so is the sim's FAULT naming
    // the pilot, and the vehicle never flew it (finite states, held at its start by
    // the previous setpoint until the run was stopped).
    let rec = Recording::read(&scratch.record);
    let commands = rec.decode::<AttitudeThrust>("/v0/command");
    assert!(
        commands.iter().any(|c| c.thrust.is_nan()),
        "the NaN command was not recorded: {commands:?}"
    );
    let faults: Vec<Event> = rec
        .decode::<Event>("/events")
        .into_iter()
        .filter(|e| e.kind == event_kind::FAULT)
        .collect();
    assert!(
        faults
            .iter()
            .any(|e| e.source_str() == "pilot"
                && e.text_str().contains("rejected command of vehicle 0")),
        "no recorded FAULT names the pilot: {:?}",
        faults
            .iter()
            .map(|e| (e.source_str(), e.text_str()))
            .collect::<Vec<_>>()
    );
    let start = Scenario::from_file(&scenario).expect("scenario").vehicles[0].start;
    let states = rec.decode::<State>("/v0/state");
    // Frame 0 (the NaN answered) and the next state frame, integrated with the held
    // setpoint; then the lockstep waits for the silent pilot until the timeout.
    assert!(states.len() >= 2, "{} states", states.len());
    for s in &states {
        let off: f64 = (0..3)
            .map(|k| (s.position[k] - start[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            s.position.iter().all(|x| x.is_finite()) && off < 0.5,
            "frame {}: the vehicle moved {off} m from its start (flew the NaN?)",
            s.header.frame
        );
    }
}
