//! `ch5_flank_cylinder`: chapter 5's law beside a cylinder that the heading misses, with
//! the fixed `i_T` pointing at it. Read back from the recording: `Γ = −1` (the thesis's
//! definition) turns the vehicle away, so it passes on its own side of the cylinder
//! (`x` never grows by more than 5 cm, and abeam it is ≥ `d₀ − 0.1 m` off the surface),
//! flies at most 5 % more
//! than the straight 8 m, keeps the clearance ≥ `d₀ − 0.1 m` and reaches G; and while it
//! avoids, the sensed `d` (the camera's memory of the flank) exceeds the true clearance
//! by at most 1 cm (the vehicle's travel since the latest state included).

use aviary_interfaces::msgs::{
    event_kind, Event, Perception, State, TrajectoryReference, MODE_OBSTACLE_AVOIDANCE,
};

use crate::support::{
    assert_nothing_left, run, shipped_scenario, spawned_pids, Recording, Scratch,
};

const FILE: &str = "ch5_flank_cylinder.toml";
/// The cylinder's axis (x, y) and radius [m]; the course runs along x = 0.
const AXIS_X: f64 = 0.85;
const RADIUS: f64 = 0.5;
const D0: f64 = 0.5;
const TOLERANCE: f64 = 0.1;
/// Physics step [s] (1000 Hz).
const DT: f64 = 1e-3;

#[test]
fn ch5_turns_away_from_a_cylinder_its_heading_misses_and_senses_its_flank() {
    let scratch = Scratch::new("flank");
    let out = run(&shipped_scenario(FILE), &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "{FILE} must succeed\n{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
    let rec = Recording::read(&scratch.record);
    let states = rec.decode::<State>("/v0/state");
    let events = rec.decode::<Event>("/v0/events");
    assert!(
        events.iter().any(|e| e.kind == event_kind::GOAL_REACHED),
        "{t}"
    );

    let max_x = states
        .iter()
        .map(|s| s.position[0])
        .fold(f64::MIN, f64::max);
    assert!(
        max_x < 0.05,
        "turned towards the cylinder (axis at x = {AXIS_X}): x up to {max_x:.3}"
    );
    let abeam = states
        .iter()
        .filter(|s| (s.position[1] - 4.0).abs() < 0.1)
        .map(|s| s.position[0])
        .fold(f64::MIN, f64::max);
    assert!(
        abeam <= AXIS_X - RADIUS - (D0 - TOLERANCE),
        "abeam of the cylinder at x = {abeam:.3}"
    );
    let flown: f64 = states
        .windows(2)
        .map(|w| {
            (0..3)
                .map(|i| (w[1].position[i] - w[0].position[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    assert!(flown < 1.05 * 8.0, "flew {flown:.2} m for 8 m");
    let lowest = states
        .iter()
        .map(|s| s.clearance)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest >= D0 - TOLERANCE, "clearance {lowest:.3}");

    // While avoiding: sensed d against the exact clearance of the latest state.
    let avoiding: Vec<u64> = rec
        .decode::<TrajectoryReference>("/v0/reference")
        .iter()
        .filter(|r| r.mode == MODE_OBSTACLE_AVOIDANCE)
        .map(|r| r.header.frame)
        .collect();
    assert!(!avoiding.is_empty(), "R1 must fire");
    let mut compared = 0;
    for p in rec.decode::<Perception>("/v0/perception") {
        let k = p.header.frame;
        if avoiding.binary_search(&k).is_err() {
            continue;
        }
        let Some(s) = states.iter().rev().find(|s| s.header.frame <= k) else {
            continue;
        };
        let speed = s.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
        let travel = (k - s.header.frame) as f64 * DT * speed;
        let excess = p.distance - s.clearance - travel;
        assert!(
            excess <= 0.01,
            "frame {k}: sensed d {:.4} vs clearance {:.4} (travel {travel:.4})",
            p.distance,
            s.clearance
        );
        compared += 1;
    }
    assert!(compared >= 5, "{compared} perceptions while avoiding");
}
