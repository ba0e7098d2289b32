//! The scenario of one `aviary-bench swarm` size: the ch8 law of `ch8_n100` (k_ij = 1,
//! k_G = 0.75, k_v = 2, K1 = diag(1, 2.5), K2 = 2 I, r_c = 12, d_ij = 5, two nearest
//! neighbours) for `n` agents at the density of `ch8_n100` (a start cube of side
//! 40 (n/100)^⅓ m), flying towards a goal ball well outside it, so every size does the
//! same work per agent: the benchmark measures how the cost grows with `n`.

use aviary_interfaces::scenario::{Scenario, ScenarioError};

/// Most agents a benchmark size may have (the `[swarm] count` bound).
pub const MAX_AGENTS: u32 = 4096;

/// The TOML of size `n` simulating `sim_s` seconds with `processes` consensus
/// processes (`agents_per_process = ⌈n / processes⌉`).
pub fn swarm_scenario_toml(n: u32, sim_s: f64, processes: u32) -> String {
    let scale = (f64::from(n) / 100.0).cbrt();
    let side = 40.0 * scale;
    let goal = [2.0 * side, 2.0 * side, 2.5 * side];
    let goal_radius = (25.0 * scale).max(10.0);
    let per_process = n.div_ceil(processes.max(1));
    format!(
        r#"# aviary-bench swarm: {n} agents (generated)
name = "bench_swarm_n{n}"
seed = 8

[sim]
physics_hz = 100.0
duration_s = {sim_s:?}
settle_s = 0.0

[rates]
state_hz = 10.0
planning_hz = 10.0
control_hz = 10.0

[swarm]
count = {n}
start_min = [0.0, 0.0, 0.0]
start_max = [{side:?}, {side:?}, {side:?}]
min_separation = 2.0
goal = [{g0:?}, {g1:?}, {g2:?}]
goal_radius = {goal_radius:?}
model = {{ kind = "nonholonomic_accel" }}

[consensus]
agents_per_process = {per_process}

[consensus.radio]
r_c = 12.0

[strategy]
kind = "flocking"
k_ij = 1.0
k_G = 0.75
k_v = 2.0
K1 = [1.0, 2.5]
K2 = [2.0, 2.0]
d_ij = 5.0
d_s = 1.0
neighbours = {{ nearest = 2 }}

# The outcome does not matter here (the runs are short), only what they cost.
[success]
goal_reached = false
goal_tolerance = {goal_radius:?}
min_clearance = 1.0
no_collision = false
max_mission_time_s = {sim_s:?}
"#,
        g0 = goal[0],
        g1 = goal[1],
        g2 = goal[2],
    )
}

/// [`swarm_scenario_toml`], parsed.
pub fn swarm_scenario(n: u32, sim_s: f64, processes: u32) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(
        &swarm_scenario_toml(n, sim_s, processes),
        "aviary-bench swarm scenario",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_size_parses_with_its_agents_and_processes() {
        for (n, processes) in [(10, 1), (100, 4), (1000, 1), (1000, 3)] {
            let text = swarm_scenario_toml(n, 30.0, processes);
            let path =
                std::env::temp_dir().join(format!("aviary-bench-swarm-test-{n}-{processes}.toml"));
            std::fs::write(&path, &text).expect("write");
            // What `aviary run` will load (the laws' checks included).
            let checked = aviary_supervisor::scenario_check::load(&path);
            std::fs::remove_file(&path).ok();
            assert!(checked.is_ok(), "n = {n}: {:?}", checked.err());
            let s = swarm_scenario(n, 30.0, processes).expect("scenario");
            assert_eq!(s.vehicles.len(), n as usize);
            assert!(s.is_swarm());
            assert_eq!(s.consensus_groups().len(), processes as usize, "n = {n}");
        }
    }
}
