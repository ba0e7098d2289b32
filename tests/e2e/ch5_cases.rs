//! Thesis ch5 cases 1–4: the real process group flies around the sphere; the recording
//! is complete (every channel, at its rate, without gaps) and the flight does what the
//! plane of avoidance says.

use aviary_interfaces::msgs::{
    event_kind, AttitudeThrust, Clock, Event, Perception, State, TrajectoryReference,
    STATUS_COLLIDING,
};

use crate::support::streams::{
    assert_channels, assert_periodic, assert_ros2_cdr, headers, vehicle_channels,
};
use crate::support::{
    assert_nothing_left, run, shipped_scenario, spawned_pids, Recording, Scratch, ROLES,
};

/// The ch5 course: start [0, 0, 2], goal [0, 8, 2], sphere of radius 0.5 at [0, 4, 2].
const GOAL: [f64; 3] = [0.0, 8.0, 2.0];
const GOAL_TOLERANCE: f64 = 0.2;
const SPHERE_CENTER: [f64; 3] = [0.0, 4.0, 2.0];
const SPHERE_RADIUS: f64 = 0.5;
const D_SAFE: f64 = 0.35;
const ALTITUDE: f64 = 2.0;
/// physics 1000 Hz: state, planning, control at 100 Hz; camera at 30 Hz.
const STATE_PERIOD: u64 = 10;
const CAMERA_PERIOD: u64 = 33;

/// Which way the avoidance manoeuvre leaves the straight line.
#[derive(Debug, Clone, Copy)]
enum Detour {
    /// Vertical (y-z) plane, i_T pointing down: dips below the flight altitude.
    Below,
    /// Vertical plane, i_T pointing up: climbs above it.
    Above,
    /// Horizontal plane: passes beside the sphere at the flight altitude.
    Sideways,
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

fn fly(file: &str, tag: &str, detour: Detour) {
    let scratch = Scratch::new(tag);
    let out = run(&shipped_scenario(file), &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "{file} must succeed\n{t}");
    assert!(
        out.stdout.contains("result: SUCCESS"),
        "{file}: no SUCCESS line\n{t}"
    );
    let children = spawned_pids(&out.stderr);
    assert_eq!(children.len(), ROLES.len(), "spawned lines\n{t}");
    assert_nothing_left(&scratch, &children, &t);

    let rec = Recording::read(&scratch.record);
    check_recording(&rec, file);
    check_flight(
        &rec.decode::<State>("/v0/state"),
        &rec.decode::<Event>("/v0/events"),
        file,
        detour,
    );
}

/// Completeness of the recording of a one-vehicle ch5 run.
fn check_recording(rec: &Recording, file: &str) {
    assert_ros2_cdr(rec);
    let mut expected = vec!["/clock".to_string(), "/stats".to_string()];
    expected.extend(vehicle_channels(0));
    assert_channels(rec, &expected);
    assert_eq!(
        rec.count("/recorder/ack"),
        0,
        "{file}: the recorder records its own acks"
    );

    let frames = rec.stats().frames;
    assert!(frames > 1000, "{file}: only {frames} frames simulated");
    let states = rec.decode::<State>("/v0/state");
    assert_periodic("/v0/state", &headers(&states), STATE_PERIOD, frames, 0);
    let references = rec.decode::<TrajectoryReference>("/v0/reference");
    assert_periodic(
        "/v0/reference",
        &headers(&references),
        STATE_PERIOD,
        frames,
        0,
    );
    let commands = rec.decode::<AttitudeThrust>("/v0/command");
    assert_periodic("/v0/command", &headers(&commands), STATE_PERIOD, frames, 0);
    let clouds = rec.clouds("/v0/cloud");
    assert_periodic(
        "/v0/cloud",
        &clouds.iter().map(|(h, _)| h.header).collect::<Vec<_>>(),
        CAMERA_PERIOD,
        frames,
        0,
    );
    let perceptions = rec.decode::<Perception>("/v0/perception");
    assert_periodic(
        "/v0/perception",
        &headers(&perceptions),
        CAMERA_PERIOD,
        frames,
        0,
    );
    assert_eq!(
        perceptions.len(),
        clouds.len(),
        "{file}: one perception per cloud"
    );
    assert!(
        clouds.iter().any(|(_, n)| *n > 0),
        "{file}: the camera never saw the sphere"
    );

    // The clock: in frame order, seq 0, 1, 2, …, ending with the final flag.
    let clock = rec.decode::<Clock>("/clock");
    for (i, c) in clock.iter().enumerate() {
        assert_eq!(
            c.header.seq, i as u64,
            "/clock: message #{i} has seq {}",
            c.header.seq
        );
        if i > 0 {
            assert!(
                c.header.frame > clock[i - 1].header.frame,
                "/clock: frame {} after {}",
                c.header.frame,
                clock[i - 1].header.frame
            );
        }
    }
    let last = clock.last().expect("clock messages");
    assert!(
        last.is_final(),
        "{file}: the last recorded clock (frame {}) is not final",
        last.header.frame
    );

    // A clean run has no faults at all.
    let faults: Vec<String> = rec
        .decode::<Event>("/v0/events")
        .into_iter()
        .chain(rec.decode::<Event>("/events"))
        .filter(|e| e.kind == event_kind::FAULT)
        .map(|e| format!("{}: {}", e.source_str(), e.text_str()))
        .collect();
    assert!(
        faults.is_empty(),
        "{file}: faults in a successful run: {faults:?}"
    );
}

/// Safety, goal and shape of the ch5 flight.
fn check_flight(states: &[State], events: &[Event], file: &str, detour: Detour) {
    assert!(
        events.iter().any(|e| e.kind == event_kind::GOAL_REACHED),
        "{file}: no GOAL_REACHED event in /v0/events"
    );
    let collisions: Vec<_> = events
        .iter()
        .filter(|e| e.kind == event_kind::COLLISION)
        .map(|e| e.text_str())
        .collect();
    assert!(
        collisions.is_empty(),
        "{file}: collision events {collisions:?}"
    );
    if let Some(s) = states.iter().find(|s| s.status & STATUS_COLLIDING != 0) {
        panic!(
            "{file}: state at frame {} has STATUS_COLLIDING",
            s.header.frame
        );
    }

    let last = states.last().expect("states");
    let d = dist(last.position, GOAL);
    assert!(
        d < GOAL_TOLERANCE,
        "{file}: final position {:?} is {d:.3} m from the goal {GOAL:?}",
        last.position
    );

    let min_clearance = states
        .iter()
        .map(|s| s.clearance)
        .fold(f64::INFINITY, f64::min);
    assert!(
        min_clearance >= D_SAFE,
        "{file}: minimum clearance {min_clearance:.3} m < d_safe {D_SAFE} m"
    );

    let fold = |f: fn(&State) -> f64, init: f64, pick: fn(f64, f64) -> f64| {
        states.iter().map(f).fold(init, pick)
    };
    let min_z = fold(|s| s.position[2], f64::INFINITY, f64::min);
    let max_z = fold(|s| s.position[2], f64::NEG_INFINITY, f64::max);
    let max_abs_x = fold(|s| s.position[0].abs(), 0.0, f64::max);
    let max_dz = fold(|s| (s.position[2] - ALTITUDE).abs(), 0.0, f64::max);
    let shape = format!(
        "min z {min_z:.3}, max z {max_z:.3}, max |x| {max_abs_x:.3}, max |z - 2| {max_dz:.3}"
    );
    match detour {
        Detour::Below => assert!(
            min_z < ALTITUDE - 0.3 && max_abs_x < 0.1,
            "{file}: expected a detour below the sphere in the y-z plane: {shape}"
        ),
        Detour::Above => assert!(
            max_z > ALTITUDE + 0.3 && max_abs_x < 0.1,
            "{file}: expected a detour above the sphere in the y-z plane: {shape}"
        ),
        Detour::Sideways => assert!(
            max_abs_x > 0.3 && max_dz < 0.1,
            "{file}: expected a detour sideways in the horizontal plane: {shape}"
        ),
    }
    // Last: the frame-by-frame consistency of the recorded clearance with geometry.
    let inconsistent: Vec<String> = states
        .iter()
        .filter_map(|s| {
            let geometric = dist(s.position, SPHERE_CENTER) - SPHERE_RADIUS;
            ((s.clearance - geometric).abs() >= 1e-6).then(|| {
                format!(
                    "frame {}: recorded {} m, geometric {geometric:.6} m",
                    s.header.frame, s.clearance
                )
            })
        })
        .collect();
    assert!(
        inconsistent.is_empty(),
        "{file}: {} of {} states record a clearance that is not the distance to the sphere, e.g. {:?}",
        inconsistent.len(),
        states.len(),
        &inconsistent[..inconsistent.len().min(5)]
    );
}

/// Case 1, i_T = [0, 2, −1]: the plane of avoidance is y-z, the vehicle dips below.
#[test]
fn ch5_case1_detours_below_the_sphere() {
    fly("ch5_case1.toml", "case1", Detour::Below);
}

/// Case 2, i_T = [0, 0, −1]: straight down, same plane.
#[test]
fn ch5_case2_detours_below_the_sphere() {
    fly("ch5_case2.toml", "case2", Detour::Below);
}

/// Case 3, i_T = [−1, 0, 0]: the plane of avoidance is horizontal; the vehicle passes
/// beside the sphere at altitude. (In the thesis the course runs along +x, so this i_T
/// is antiparallel to it and the planner falls back to the horizontal plane; here the
/// course runs along +y and i_T spans the horizontal plane directly.)
#[test]
fn ch5_case3_detours_sideways_in_the_horizontal_plane() {
    fly("ch5_case3.toml", "case3", Detour::Sideways);
}

/// Case 4, i_T = [0, 3, 1]: the vehicle climbs over.
#[test]
fn ch5_case4_detours_above_the_sphere() {
    fly("ch5_case4.toml", "case4", Detour::Above);
}
