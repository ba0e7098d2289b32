//! With avoidance disabled the vehicle flies into the sphere: the run fails and says so.

use aviary_interfaces::msgs::{event_kind, Event};

use crate::support::{
    assert_nothing_left, run, shipped_scenario, spawned_pids, Recording, Scratch,
};

#[test]
fn without_avoidance_the_vehicle_collides_and_the_run_fails() {
    let scratch = Scratch::new("noavoid");
    let out = run(&shipped_scenario("ch5_no_avoidance.toml"), &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "a failed run exits 1\n{t}");
    assert!(
        out.stdout.to_lowercase().contains("collision"),
        "stdout does not mention the collision\n{t}"
    );
    assert!(
        out.stdout.contains("result: FAILURE"),
        "no FAILURE line\n{t}"
    );
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);

    let rec = Recording::read(&scratch.record);
    let events = rec.decode::<Event>("/v0/events");
    assert!(
        events.iter().any(|e| e.kind == event_kind::COLLISION),
        "no COLLISION event in /v0/events; events: {:?}\n{t}",
        events
            .iter()
            .map(|e| (e.kind, e.text_str()))
            .collect::<Vec<_>>()
    );
}
