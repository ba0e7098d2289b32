//! With avoidance disabled the vehicle flies into the sphere: the run fails and says so,
//! the planner never switched mode, and the recorded clearance went down to the
//! vehicle's collision radius (it touched the sphere).

use aviary_interfaces::msgs::{event_kind, Event, State};
use aviary_interfaces::vehicles::QuadrotorParams;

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
    let switches = events
        .iter()
        .filter(|e| e.kind == event_kind::MODE_SWITCH)
        .count();
    assert_eq!(
        switches, 0,
        "avoidance is off, yet the planner switched mode\n{t}"
    );
    // `State.clearance` is the distance from the centre of mass to the nearest surface:
    // a collision means it came within the vehicle's collision radius.
    let radius = QuadrotorParams::research_1kg().radius;
    let lowest = rec
        .decode::<State>("/v0/state")
        .iter()
        .map(|s| s.clearance)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest <= radius,
        "the recorded clearance only fell to {lowest} m (collision radius {radius} m)\n{t}"
    );
}
