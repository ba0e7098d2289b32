//! Scenario variants generated into a test's scratch directory.

use std::path::PathBuf;

use super::process::shipped_scenario;
use super::scratch::Scratch;

/// ch5 case 1 with the goal 60 m away (and time limits to match): the same sphere and
/// the same avoidance manoeuvre early on, then a long cruise, so a test that acts after
/// the manoeuvre acts while the run is still going. `extra` edits are applied too.
pub fn long_course(scratch: &Scratch, extra: &[(&str, &str)]) -> PathBuf {
    let mut edits = vec![
        ("name = \"ch5_case1\"", "name = \"e2e_long_course\""),
        ("duration_s = 45.0", "duration_s = 200.0"),
        ("goal = [0.0, 8.0, 2.0]", "goal = [0.0, 60.0, 2.0]"),
        ("max_mission_time_s = 40.0", "max_mission_time_s = 200.0"),
    ];
    edits.extend_from_slice(extra);
    scratch.scenario_variant(&shipped_scenario("ch5_case1.toml"), "long_course", &edits)
}
