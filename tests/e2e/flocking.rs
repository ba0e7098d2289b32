//! Thesis ch8 flocking through the real process group: the consensus role's
//! processes, the swarm topics and the recording, read back.
//!
//! - the n = 4 case with its obstacle meets its stated criteria (exit 0), and the
//!   recording shows why: clearance ≥ d_s, inter-agent distance ≥ d_s; `aviary
//!   report` draws its chapter-8 figures (`report::check_swarm_report`);
//! - on an obstacle-free, fixed-topology run the Lyapunov function of eq.
//!   `equ:ch8:lyap`, computed from the recorded states and law records, does not rise
//!   (up to the steps where the law's documented Θ_f-derivative clamps act);
//! - the grouping of agents into processes (1, 4, 20 processes for n = 20) changes
//!   nothing in the recording, bit for bit;
//! - a killed consensus process aborts the run, naming it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use aviary_consensus::laws::flocking_setup;
use aviary_consensus::lyapunov;
use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{AccelerationCommand, AgentState, FlockingState};
use aviary_interfaces::scenario::Scenario;

use crate::report::check_swarm_report;
use crate::support::leftovers::role_process_state;
use crate::support::{
    assert_nothing_left, aviary, shipped_scenario, spawned_pids, Recording, Running, Scratch,
};

pub(crate) fn record(scratch: &Scratch, scenario: &Path, tag: &str) -> (Recording, String) {
    let path = scratch.dir.join(format!("{tag}.mcap"));
    let run = format!("{}-{tag}", scratch.run);
    let out = aviary(
        &[
            "run".as_ref(),
            scenario.as_os_str(),
            "--run".as_ref(),
            run.as_ref(),
            "--record".as_ref(),
            path.as_os_str(),
        ],
        scratch,
    );
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "{t}");
    (Recording::read(&path), t)
}

#[test]
fn planar_agents_flock_into_the_goal_disc_without_leaving_their_plane() {
    // m = 2 (`dims = 2`): Θ = [ψ] only. Every recorded state keeps z = 10 m and
    // θ = Ω_θ = 0 exactly, every command has α_θ = 0, and the criteria hold.
    let scratch = Scratch::new("ch8planar");
    let scenario = shipped_scenario("ch8_n4_planar.toml");
    let (rec, t) = record(&scratch, &scenario, "run");
    assert!(t.contains("result: SUCCESS"), "{t}");
    let states = rec.swarm::<AgentState>("/swarm/state");
    assert!(states.len() > 1000, "{} swarm/state frames", states.len());
    for (h, s) in &states {
        for a in s {
            assert_eq!(
                a.position[2], 10.0,
                "frame {}: z of agent {}",
                h.header.frame, a.vehicle
            );
            assert_eq!(
                (a.angles[0], a.angle_rates[0]),
                (0.0, 0.0),
                "frame {}",
                h.header.frame
            );
        }
    }
    let commands = rec.swarm::<AccelerationCommand>("/swarm/acceleration");
    assert!(!commands.is_empty());
    assert!(commands
        .iter()
        .all(|(_, c)| c.iter().all(|c| c.angular_acceleration[0] == 0.0)));
    let (_, last) = states.last().expect("frames");
    assert!(last
        .iter()
        .all(|a| (a.position() - Vec3::new(50.0, 50.0, 10.0)).norm() <= 10.0));
}

#[test]
fn a_replayed_swarm_recording_serves_its_joined_frames_to_topic_echo() {
    // `aviary replay` publishes the recorded (joined) swarm slices; `topic echo`
    // decodes one as the recording holds it, element for element.
    let scratch = Scratch::new("ch8replay");
    let scenario = shipped_scenario("ch8_n4_obstacle.toml");
    let (rec, _) = record(&scratch, &scenario, "run");
    let path = scratch.dir.join("run.mcap");
    let replay = Scratch::new("ch8replay-play");
    let mut playing = Running::spawn(
        &[
            "replay".as_ref(),
            path.as_os_str(),
            "--run".as_ref(),
            replay.run.as_ref(),
            "--end".as_ref(),
            "4".as_ref(),
        ],
        &replay,
    );
    playing.wait_for_stderr("the replay start", |l| l.contains("aviary: replaying"));
    let echo = aviary(
        &[
            "topic",
            "echo",
            "swarm/state",
            "--run",
            &replay.run,
            "-n",
            "1",
            "--json",
        ],
        &replay,
    );
    assert_eq!(echo.code(), Some(0), "{}", echo.transcript());
    let line = echo.stdout.lines().next().expect("one echoed frame");
    let v: serde_json::Value = serde_json::from_str(line).expect("JSON");
    assert_eq!(
        (
            v["first"].as_u64(),
            v["count"].as_u64(),
            v["total"].as_u64()
        ),
        (Some(0), Some(4), Some(4)),
        "{line}"
    );
    let frame = v["header"]["frame"].as_u64().expect("frame");
    let states = rec.swarm::<AgentState>("/swarm/state");
    let (_, recorded) = states
        .iter()
        .find(|(h, _)| h.header.frame == frame)
        .expect("the echoed frame is in the recording");
    let echoed: Vec<f64> = v["first_elements"][0]["position"]
        .as_array()
        .expect("position")
        .iter()
        .filter_map(serde_json::Value::as_f64)
        .collect();
    assert_eq!(echoed, recorded[0].position.to_vec(), "{line}");
    let out = playing.finish();
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    assert_nothing_left(&replay, &[], &out.transcript());
}

#[test]
fn four_agents_flock_around_the_obstacle_into_the_goal_region() {
    let scratch = Scratch::new("ch8n4");
    let scenario = shipped_scenario("ch8_n4_obstacle.toml");
    let (rec, t) = record(&scratch, &scenario, "run");
    assert!(t.contains("result: SUCCESS"), "{t}");
    assert!(t.contains("4 of 4 in the goal region"), "{t}");
    let states = rec.swarm::<AgentState>("/swarm/state");
    assert!(states.len() > 1000, "{} swarm/state frames", states.len());
    let (mut min_clearance, mut min_pair) = (f64::INFINITY, f64::INFINITY);
    for (h, s) in &states {
        assert!(
            h.is_whole() && s.len() == 4,
            "frame {} is not whole",
            h.header.frame
        );
        for (i, a) in s.iter().enumerate() {
            assert_eq!(a.vehicle as usize, i);
            min_clearance = min_clearance.min(a.clearance);
            for b in &s[i + 1..] {
                min_pair = min_pair.min((a.position() - b.position()).norm());
            }
        }
    }
    // G3 and G4 with d_s = 1; the obstacle was approached (critical region C = 5.5).
    assert!(min_pair >= 1.0, "min inter-agent distance {min_pair}");
    assert!(min_clearance >= 1.0, "min clearance {min_clearance}");
    assert!(
        min_clearance < 5.5,
        "no agent came within C of the obstacle ({min_clearance})"
    );
    // The obstacle force acted: some record has f_O ≠ 0.
    let records = rec.swarm::<FlockingState>("/swarm/flocking");
    assert!(records
        .iter()
        .any(|(_, r)| r.iter().any(|f| f.f_obstacle.iter().any(|x| *x != 0.0))));
    // `aviary report` of this recording draws the chapter-8 figures.
    check_swarm_report(&scratch, &scratch.dir.join("run.mcap"), states.len(), 4);
}

#[test]
fn the_lyapunov_function_does_not_rise_on_an_obstacle_free_run() {
    let scratch = Scratch::new("ch8lyap");
    // The n = 4 case without its obstacle and with every agent in range of every
    // other for the whole run (r_c = 1000 m): the fixed topology of Theorem 1.
    let scenario = scratch.scenario_variant(
        &shipped_scenario("ch8_n4_obstacle.toml"),
        "free",
        &[
            (
                "[[world.obstacles]]\ntype = \"sphere\"\ncenter = [30.0, 30.0, 45.0]\nradius = 5.0\n",
                "",
            ),
            ("r_c = 20.0", "r_c = 1000.0"),
            ("duration_s = 900.0", "duration_s = 700.0"),
            ("max_mission_time_s = 900.0", "max_mission_time_s = 700.0"),
            ("goal_reached = true", "goal_reached = false"),
            ("in_goal_at_end = true", "in_goal_at_end = false"),
            ("formation_tolerance = 0.5", "formation_tolerance = 100.0"),
            ("velocity_tolerance = 0.05", "velocity_tolerance = 100.0"),
        ],
    );
    let sc = Scenario::from_file(&scenario).expect("the variant parses");
    let setup = flocking_setup(&sc).expect("the variant checks");
    let (rec, _) = record(&scratch, &scenario, "run");
    let states: BTreeMap<u64, Vec<AgentState>> = rec
        .swarm::<AgentState>("/swarm/state")
        .into_iter()
        .map(|(h, s)| (h.header.frame, s))
        .collect();
    let records = rec.swarm::<FlockingState>("/swarm/flocking");
    assert!(records.len() > 2000, "{} law steps", records.len());
    let p = &setup.params;
    let clamped = |r: &[FlockingState]| {
        r.iter().any(|f| {
            (0..2).any(|k| {
                f.theta_f_rate[k].abs() >= p.theta_f_rate_max - 1e-12
                    || f.theta_f_accel[k].abs() >= p.theta_f_accel_max - 1e-12
            })
        })
    };
    let mut v_prev: Option<f64> = None;
    let (mut v0, mut v_end, mut worst_rise, mut clamped_rise) = (0.0, 0.0, 0.0f64, 0.0);
    for (step, (h, r)) in records.iter().enumerate() {
        let s = &states[&h.header.frame];
        let v = lyapunov(p, s, r).expect("V of a recorded frame").total();
        if step == 0 {
            v0 = v;
        }
        if let Some(prev) = v_prev {
            let rise = v - prev;
            // The first two steps (Θ_f's derivatives start at 0) and the clamped
            // steps are where the implemented law departs from eq. ch8:control.
            if step > 2 && !clamped(r) {
                worst_rise = worst_rise.max(rise);
            } else if rise > 0.0 {
                clamped_rise += rise;
            }
        }
        v_prev = Some(v);
        v_end = v;
    }
    assert!(v0 > 10.0, "V(0) = {v0}");
    assert!(
        worst_rise <= 1e-6 * v0,
        "V rose by {worst_rise} (V(0) = {v0}) on an unclamped step"
    );
    assert!(
        clamped_rise <= 0.01 * v0,
        "V rose by {clamped_rise} on clamped steps"
    );
    assert!(v_end < 0.05 * v0, "V fell only from {v0} to {v_end}");
}

pub(crate) fn n20(scratch: &Scratch, per_process: Option<u32>) -> PathBuf {
    let name = per_process.map_or("all".to_string(), |p| format!("per{p}"));
    let mut edits = vec![
        ("duration_s = 900.0", "duration_s = 40.0"),
        ("max_mission_time_s = 900.0", "max_mission_time_s = 40.0"),
        ("goal_reached = true", "goal_reached = false"),
        ("in_goal_at_end = true", "in_goal_at_end = false"),
        ("formation_tolerance = 1.0", "formation_tolerance = 100.0"),
        ("velocity_tolerance = 0.05", "velocity_tolerance = 100.0"),
        // The radio's loss and delay draws must not depend on the grouping either.
        ("r_c = 12.0", "r_c = 12.0\nloss = 0.1\ndelay_frames = 2"),
        // 20 processes on 2 shared cores beside the other tests: room to be slow.
        ("[sim]\n", "[lockstep]\ntimeout_s = 60.0\n\n[sim]\n"),
    ];
    let line;
    if let Some(p) = per_process {
        line = format!("[consensus]\nagents_per_process = {p}\n");
        edits.push(("[consensus]\n", line.as_str()));
    }
    scratch.scenario_variant(&shipped_scenario("ch8_n20.toml"), &name, &edits)
}

#[test]
fn grouping_agents_into_processes_changes_nothing_in_the_recording() {
    let scratch = Scratch::new("ch8group");
    let (one, t1) = record(&scratch, &n20(&scratch, None), "one");
    assert!(
        t1.contains("spawned consensus process 0 (agents 0–19)"),
        "{t1}"
    );
    let base = one.payloads();
    assert!(base["/swarm/beacon"].len() >= 400, "beacon frames");
    for per in [4, 1] {
        let (rec, t) = record(&scratch, &n20(&scratch, Some(per)), &format!("per{per}"));
        let processes = 20 / per;
        assert!(
            t.contains(&format!(
                "spawned consensus process {} (agents {}–19)",
                processes - 1,
                20 - per
            )),
            "{t}"
        );
        let other = rec.payloads();
        assert_eq!(
            base.keys().collect::<Vec<_>>(),
            other.keys().collect::<Vec<_>>(),
            "{processes} processes: different channels"
        );
        for (channel, msgs) in &base {
            let o = &other[channel];
            assert_eq!(
                msgs.len(),
                o.len(),
                "{processes} processes: {channel} counts"
            );
            if let Some(i) = (0..msgs.len()).find(|&i| msgs[i] != o[i]) {
                panic!("{channel}: message #{i} differs with {processes} consensus processes");
            }
        }
    }
}

#[test]
fn a_killed_consensus_process_aborts_the_run_naming_it() {
    let scratch = Scratch::new("ch8kill");
    let scenario = scratch.scenario_variant(
        &shipped_scenario("ch8_n20.toml"),
        "slow",
        &[
            ("[consensus]\n", "[consensus]\nagents_per_process = 5\n"),
            ("settle_s = 60.0", "settle_s = 60.0\nrealtime = true"),
        ],
    );
    let mut running = Running::start(&scenario, &scratch);
    running.wait_for_stderr("the `running` line", |l| {
        l.contains("processes ready; running")
    });
    let name = "consensus process 2 (agents 10–14)";
    let pid = running.pid_of(name);
    let state = role_process_state("consensus", pid);
    assert!(
        matches!(state, Some(s) if s != 'Z'),
        "{name} is not alive ({state:?})"
    );
    // SAFETY: kill(2) on a pid of this run's consensus process, just checked alive.
    let r = unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    assert_eq!(r, 0, "kill: {}", std::io::Error::last_os_error());
    let out = running.finish();
    let t = out.transcript();
    assert_eq!(out.code(), Some(1), "{t}");
    assert!(
        out.stderr
            .lines()
            .any(|l| l.contains(&format!("{name} (pid {pid})")) && l.contains("killed by signal 9")),
        "stderr does not name the killed process\n{t}"
    );
    let children = spawned_pids(&out.stderr);
    // Recorder, 4 consensus processes, sim.
    assert_eq!(children.len(), 6, "{t}");
    assert_nothing_left(&scratch, &children, &t);
}
