//! Two vehicles in one run: each has its own complete set of channels, both reach their
//! goals safely, and the lockstep gives both the same number of states.

use aviary_interfaces::msgs::{
    event_kind, AttitudeThrust, Event, Perception, State, TrajectoryReference, STATUS_COLLIDING,
};
use aviary_interfaces::scenario::Scenario;

use crate::support::streams::{
    assert_channels, assert_periodic, assert_ros2_cdr, headers, vehicle_channels,
};
use crate::support::{
    assert_nothing_left, run, shipped_scenario, spawned_pids, Recording, Scratch,
};

const STATE_PERIOD: u64 = 10;
const CAMERA_PERIOD: u64 = 33;

#[test]
fn two_vehicles_both_reach_their_goals_with_complete_channels() {
    let path = shipped_scenario("two_vehicles.toml");
    // Goals and criteria come from the file (inputs of the check, not its verdict).
    let scenario = Scenario::from_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        scenario.vehicles.len(),
        2,
        "two_vehicles.toml has two vehicles"
    );
    let scratch = Scratch::new("two");
    let out = run(&path, &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "two_vehicles must succeed\n{t}");
    assert!(
        out.stdout.contains("result: SUCCESS"),
        "no SUCCESS line\n{t}"
    );
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);

    let rec = Recording::read(&scratch.record);
    assert_ros2_cdr(&rec);
    let mut expected = vec!["/clock".to_string(), "/stats".to_string()];
    expected.extend(vehicle_channels(0));
    expected.extend(vehicle_channels(1));
    assert_channels(&rec, &expected);
    let frames = rec.stats().frames;

    let mut state_counts = Vec::new();
    for (i, v) in scenario.vehicles.iter().enumerate() {
        let vi = i as u32;
        let topic = |c: &str| format!("/v{vi}/{c}");
        let states = rec.decode::<State>(&topic("state"));
        assert_periodic(&topic("state"), &headers(&states), STATE_PERIOD, frames, vi);
        let refs = rec.decode::<TrajectoryReference>(&topic("reference"));
        assert_periodic(
            &topic("reference"),
            &headers(&refs),
            STATE_PERIOD,
            frames,
            vi,
        );
        let cmds = rec.decode::<AttitudeThrust>(&topic("command"));
        assert_periodic(&topic("command"), &headers(&cmds), STATE_PERIOD, frames, vi);
        let clouds: Vec<_> = rec
            .clouds(&topic("cloud"))
            .iter()
            .map(|(h, _)| h.header)
            .collect();
        assert_periodic(&topic("cloud"), &clouds, CAMERA_PERIOD, frames, vi);
        let perc = rec.decode::<Perception>(&topic("perception"));
        assert_periodic(
            &topic("perception"),
            &headers(&perc),
            CAMERA_PERIOD,
            frames,
            vi,
        );
        assert_eq!(
            perc.len(),
            clouds.len(),
            "{}: one perception per cloud",
            v.name
        );

        let events = rec.decode::<Event>(&topic("events"));
        assert!(
            events.iter().any(|e| e.kind == event_kind::GOAL_REACHED),
            "{}: no GOAL_REACHED event on {}",
            v.name,
            topic("events")
        );
        assert!(
            !events.iter().any(|e| e.kind == event_kind::COLLISION)
                && !states.iter().any(|s| s.status & STATUS_COLLIDING != 0),
            "{}: collided",
            v.name
        );
        let last = states.last().expect("states");
        let d: f64 = (0..3)
            .map(|k| (last.position[k] - v.goal[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            d < scenario.success.goal_tolerance,
            "{}: final position {:?} is {d:.3} m from its goal {:?}",
            v.name,
            last.position,
            v.goal
        );
        let min_clearance = states
            .iter()
            .map(|s| s.clearance)
            .fold(f64::INFINITY, f64::min);
        assert!(
            min_clearance >= scenario.success.min_clearance,
            "{}: minimum clearance {min_clearance:.3} m < {}",
            v.name,
            scenario.success.min_clearance
        );
        state_counts.push(states.len());
    }
    assert_eq!(
        state_counts[0], state_counts[1],
        "both vehicles are stepped in lockstep: same number of states"
    );
}
