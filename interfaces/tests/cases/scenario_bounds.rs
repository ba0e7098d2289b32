//! Issue 12, defects 2 and 3: every time and coordinate of a scenario has a bound that
//! `check` enforces (`MAX_SIM_TIME_S`, `MAX_TIMEOUT_S`, `MAX_COORDINATE_M`), and what
//! would only fail at run time is refused here, naming the field and its line.

use aviary_interfaces::scenario::{
    Scenario, ScenarioError, MAX_COORDINATE_M, MAX_SIM_TIME_S, MAX_TIMEOUT_S,
};

fn shipped(name: &str) -> String {
    let path = format!(
        "{}/../sim/scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// `text` must be refused on `field`, at the line holding `needle`, saying `why`.
fn refused(text: &str, needle: &str, field: &str, why: &str) {
    let e: ScenarioError =
        Scenario::from_toml_str(text, "t.toml").expect_err(&format!("`{needle}` must be refused"));
    let msg = e.to_string();
    let line = text
        .lines()
        .position(|l| l.contains(needle))
        .expect("needle present")
        + 1;
    assert!(msg.contains(&format!("`{field}`")), "{needle}: {msg}");
    assert!(
        msg.contains(&format!("t.toml:{line}:")),
        "line {line}: {msg}"
    );
    assert!(msg.contains(why), "{needle}: {msg}");
}

fn replaced(base: &str, from: &str, to: &str) -> String {
    assert!(base.contains(from), "`{from}` not in the base scenario");
    base.replacen(from, to, 1)
}

#[test]
fn huge_time_values_are_refused_naming_the_field() {
    // 1e20 panicked the supervisor, 4e18 the recorder, 1e19 the sim.
    let base = shipped("default");
    let with_timeout = |t: &str| replaced(&base, "timeout_s = 20.0", &format!("timeout_s = {t}"));
    for t in ["1e20", "4e18", "1e19", "1e300", "86400.5"] {
        refused(
            &with_timeout(t),
            &format!("timeout_s = {t}"),
            "lockstep.timeout_s",
            &format!("must be at most {MAX_TIMEOUT_S} s"),
        );
    }
    assert!(Scenario::from_toml_str(&with_timeout("86400"), "t.toml").is_ok());
    for (from, to, field) in [
        ("duration_s = 45.0", "duration_s = 1e300", "sim.duration_s"),
        (
            "duration_s = 45.0",
            "duration_s = 1000001.0",
            "sim.duration_s",
        ),
        (
            "max_mission_time_s = 40.0",
            "max_mission_time_s = 1e300",
            "success.max_mission_time_s",
        ),
    ] {
        refused(
            &replaced(&base, from, to),
            to,
            field,
            &format!("must be at most {MAX_SIM_TIME_S} s"),
        );
    }
    refused(
        &replaced(&base, "settle_s = 1.0", "settle_s = 1e300"),
        "settle_s = 1e300",
        "sim.settle_s",
        "must be at most",
    );
}

#[test]
fn a_mesh_vertex_far_outside_the_world_is_refused() {
    // A vertex at 1e300 (or 1e154) panicked the sim inside parry.
    let base = shipped("ch5_case1");
    for x in ["1e300", "1e154", "1000000.5"] {
        let text = format!(
            "{base}\n[[world.obstacles]]\ntype = \"mesh\"\n\
             vertices = [[30.0, 0.0, 0.0], [{x}, 1.0, 0.0], [30.0, 0.0, 1.0]]\n\
             triangles = [[0, 1, 2]]\n"
        );
        let k = Scenario::from_toml_str(&base, "base")
            .expect("valid base")
            .world
            .obstacles
            .len();
        refused(
            &text,
            &format!("[{x}, 1.0, 0.0]"),
            &format!("world.obstacles[{k}].vertices[1]"),
            &format!("within ±{MAX_COORDINATE_M} m"),
        );
    }
    let base = shipped("default");
    refused(
        &replaced(&base, "goal = [0.0, 8.0, 2.0]", "goal = [1e7, 8.0, 2.0]"),
        "goal = [1e7, 8.0, 2.0]",
        "vehicles[0].goal",
        "within ±",
    );
}

#[test]
fn a_run_shorter_than_a_step_or_than_a_rate_period_is_refused() {
    let base = shipped("default");
    // Was reported at run time as "sensing is late".
    refused(
        &replaced(&base, "duration_s = 45.0", "duration_s = 1e-9"),
        "duration_s = 1e-9",
        "sim.duration_s",
        "shorter than one physics step",
    );
    // Was reported at run time as a recorder gap.
    refused(
        &replaced(&base, "control_hz = 100.0", "control_hz = 1e-9"),
        "control_hz = 1e-9",
        "rates.control_hz",
        "is longer than the run",
    );
    refused(
        &replaced(&base, "rate_hz = 30.0", "rate_hz = 0.001"),
        "rate_hz = 0.001",
        "vehicles[0].camera.rate_hz",
        "is longer than the run",
    );
}

#[test]
fn vehicle_names_with_control_characters_are_refused() {
    let base = shipped("default");
    let name = Scenario::from_toml_str(&base, "base")
        .expect("valid")
        .vehicles[0]
        .name
        .clone();
    let from = format!("name = \"{name}\"");
    for bad in ["a\\u0000b", "a\\nb", "tab\\there"] {
        let to = format!("name = \"{bad}\"");
        refused(
            &replaced(&base, &from, &to),
            &to,
            "vehicles[0].name",
            "control character",
        );
    }
}

#[test]
fn every_shipped_scenario_is_within_the_bounds() {
    let dir = format!("{}/../sim/scenarios", env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("scenario dir") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "toml") {
            Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 10, "{n} shipped scenarios");
}

#[test]
fn an_array_longer_than_its_field_is_refused() {
    // `start` with 4 elements was accepted (serde kept the first three).
    let base = shipped("default");
    refused(
        &replaced(
            &base,
            "goal = [0.0, 8.0, 2.0]",
            "goal = [0.0, 8.0, 2.0, 5.0]",
        ),
        "goal = [0.0, 8.0, 2.0, 5.0]",
        "vehicles[0].goal",
        "4 elements given, the field holds 3",
    );
    let n4 = shipped("ch8_n4_obstacle");
    refused(
        &replaced(
            &n4,
            "goal = [50.0, 50.0, 80.0]",
            "goal = [50.0, 50.0, 80.0, 1.0]",
        ),
        "goal = [50.0, 50.0, 80.0, 1.0]",
        "swarm.goal",
        "4 elements given",
    );
}
