//! Buffer sizing of the run's topics against the lockstep protocol that bounds every
//! consumer's lag.

use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_interfaces::topics::{RunName, Topics};

fn two_vehicles() -> Scenario {
    let text = std::fs::read_to_string(format!(
        "{}/../sim/scenarios/two_vehicles.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("scenario");
    Scenario::from_toml_str(&text, "two_vehicles").expect("valid")
}

/// The most clocks published and not yet acknowledged at any moment, when the slowest
/// consumer acknowledges as late as the sim lets it: after publishing at frame k the sim
/// waits for the last clock at or before k − max_lag, and not for anything newer.
fn most_unacknowledged(s: &Schedule, frames: u64) -> usize {
    let mut published: Vec<u64> = Vec::new();
    let mut acked = 0; // clocks acknowledged (a prefix of `published`)
    let mut most = 0;
    for k in 0..frames {
        if s.publishes_at(k) {
            published.push(k);
        }
        most = most.max(published.len() - acked);
        if k >= s.max_lag {
            let limit = k - s.max_lag;
            let need = published.iter().take_while(|f| **f <= limit).count();
            acked = acked.max(need);
        }
    }
    most
}

#[test]
fn clock_buffers_hold_every_clock_the_lag_bound_allows() {
    let run = RunName::new("itest-topics-sizing").expect("name");
    // Camera rates that are not multiples of the state rate put clocks on the union
    // of both schedules (90 Hz at 1 kHz: every 11 frames, against 10 for the state).
    for (state_hz, cameras, max_lag) in [
        (100.0, [30.0, 30.0], 100),
        (100.0, [90.0, 90.0], 100),
        (100.0, [90.0, 70.0], 100),
        (50.0, [45.0, 33.0], 37),
        (200.0, [60.0, 90.0], 500),
        (100.0, [1000.0, 7.0], 3),
    ] {
        let mut sc = two_vehicles();
        sc.rates.state_hz = state_hz;
        sc.vehicles[0].camera.rate_hz = cameras[0];
        sc.vehicles[1].camera.rate_hz = cameras[1];
        sc.lockstep.max_lag_frames = max_lag;
        let topics = Topics::new(&run, &sc);
        let need = most_unacknowledged(&Schedule::new(&sc), 20 * max_lag + 2000);
        let what = format!("state {state_hz} Hz, cameras {cameras:?} Hz, max_lag {max_lag}");
        for (name, buffer) in [
            ("clock", topics.clock().qos.buffer),
            ("recorder/ack", topics.recorder_ack().qos.buffer),
            ("proc/x/ack", topics.process_ack("x").qos.buffer),
        ] {
            assert!(
                buffer >= need,
                "{what}: `{name}` buffers {buffer}, but {need} clocks can be unacknowledged"
            );
        }
    }
}
