//! Scenario parsing: errors name the field and its line.

use aviary_interfaces::scenario::{Scenario, ScenarioError};

fn shipped(name: &str) -> String {
    let path = format!(
        "{}/../sim/scenarios/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn error_of(text: &str) -> ScenarioError {
    Scenario::from_toml_str(text, "t.toml").expect_err("must be rejected")
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle present")
        + 1
}

#[test]
fn shipped_scenarios_are_valid() {
    for name in [
        "default",
        "ch5_case1",
        "ch5_case2",
        "ch5_case3",
        "ch5_case4",
        "ch5_no_avoidance",
        "two_vehicles",
    ] {
        let s = Scenario::from_toml_str(&shipped(name), name).unwrap_or_else(|e| panic!("{e}"));
        assert!(!s.vehicles.is_empty());
    }
}

#[test]
fn semantic_errors_name_field_and_line() {
    let base = shipped("ch5_case1");
    let cases = [
        (
            "control_hz = 100.0",
            "control_hz = 0.0",
            "rates.control_hz",
            "must be positive",
        ),
        (
            "radius = 0.5",
            "radius = nan",
            "world.obstacles[0].radius",
            "finite",
        ),
        (
            "goal = [0.0, 8.0, 2.0]",
            "goal = [0.0, 4.0, 2.0]",
            "vehicles[0].goal",
            "inside obstacle",
        ),
        (
            "rate_hz = 30.0",
            "rate_hz = -30.0",
            "vehicles[0].camera.rate_hz",
            "positive",
        ),
    ];
    for (from, to, field, why) in cases {
        let text = base.replacen(from, to, 1);
        let e = error_of(&text);
        let msg = e.to_string();
        let line = line_of(&text, to);
        assert!(msg.contains(&format!("`{field}`")), "{msg}");
        assert!(
            msg.contains(&format!("t.toml:{line}:")),
            "line {line}: {msg}"
        );
        assert!(msg.contains(why), "{msg}");
    }
}

#[test]
fn syntax_errors_name_the_line() {
    let base = shipped("ch5_case1");
    for (from, to, what) in [
        (
            "physics_hz = 1000.0",
            "physics_hz = \"fast\"",
            "invalid type",
        ),
        (
            "duration_s = 45.0",
            "duration_s = 45.0\nfoo = 1",
            "unknown field `foo`",
        ),
    ] {
        let text = base.replacen(from, to, 1);
        let msg = error_of(&text).to_string();
        assert!(msg.contains(what), "{msg}");
        let needle = to.lines().last().unwrap_or(to);
        assert!(
            msg.contains(&format!("t.toml:{}", line_of(&text, needle))),
            "{msg}"
        );
    }
    let missing = base.split("[success]").next().unwrap_or("").to_string();
    let msg = error_of(&missing).to_string();
    assert!(msg.contains("missing field `success`"), "{msg}");
}

#[test]
fn the_effective_scenario_round_trips_through_toml() {
    for name in ["default", "two_vehicles", "ch5_case4"] {
        let mut s = Scenario::from_toml_str(&shipped(name), name).unwrap_or_else(|e| panic!("{e}"));
        s.seed = 99;
        s.sim.realtime = true;
        let text = s.to_toml_string().unwrap_or_else(|e| panic!("{e}"));
        let back = Scenario::from_toml_str(&text, "effective").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, s, "{name} changed through TOML:\n{text}");
    }
}

#[test]
fn custom_processes_are_validated_with_field_and_line() {
    let base = shipped("ch5_case1");
    let ok = "[[process]]\nname = \"geofence\"\ncommand = \"aviary-geofence\"\nsubscribe = [\"clock\", \"v0/state\"]\npublish = [\"v0/events\"]\nlockstep = true\n";
    let s = Scenario::from_toml_str(&format!("{base}\n{ok}"), "t.toml").expect("valid process");
    assert_eq!(s.processes.len(), 1);
    assert_eq!(s.grants("v0/events"), 1);
    let cases = [
        (
            "name = \"geofence\"",
            "name = \"Geo Fence\"",
            "process[0].name",
            "[a-z0-9_-]",
        ),
        (
            "name = \"geofence\"",
            "name = \"planning\"",
            "process[0].name",
            "built-in",
        ),
        (
            "command = \"aviary-geofence\"",
            "command = \" \"",
            "process[0].command",
            "empty",
        ),
        (
            "\"v0/state\"]",
            "\"v3/state\"]",
            "process[0].subscribe[1]",
            "no topic `v3/state`",
        ),
        (
            "publish = [\"v0/events\"]",
            "publish = [\"clock\"]",
            "process[0].publish[0]",
            "cannot be granted",
        ),
        (
            "lockstep = true",
            "lockstep = true\nenv = { AVIARY_RUN = \"x\" }",
            "process[0].env",
            "AVIARY_",
        ),
    ];
    for (from, to, field, why) in cases {
        let text = format!("{base}\n{}", ok.replacen(from, to, 1));
        let msg = error_of(&text).to_string();
        let line = line_of(&text, to.lines().last().unwrap_or(to));
        assert!(msg.contains(&format!("`{field}`")), "{msg}");
        assert!(
            msg.contains(&format!("t.toml:{line}:")),
            "line {line}: {msg}"
        );
        assert!(msg.contains(why), "{msg}");
    }
    // Two owners of one vehicle's command; a duplicate name.
    let twice = format!(
        "{base}\n[[process]]\nname = \"a\"\ncommand = \"x\"\npublish = [\"v0/command\"]\n[[process]]\nname = \"b\"\ncommand = \"x\"\npublish = [\"v0/command\"]\n"
    );
    assert!(error_of(&twice)
        .to_string()
        .contains("more than one process"));
    let dup = format!("{base}\n{ok}\n{ok}");
    assert!(error_of(&dup)
        .to_string()
        .contains("duplicate process `geofence`"));
}

/// An ellipsoid obstacle placed first in `ch5_case1`.
fn with_ellipsoid(ellipsoid: &str) -> String {
    shipped("ch5_case1").replacen(
        "[[world.obstacles]]",
        &format!("[[world.obstacles]]\ntype = \"ellipsoid\"\n{ellipsoid}\n\n[[world.obstacles]]"),
        1,
    )
}

#[test]
fn ellipsoid_obstacles_are_validated_with_field_and_line() {
    let text = with_ellipsoid("center = [5.0, 3.0, -3.0]\nsemi_axes = [5.0, 0.0, 2.0]");
    let msg = error_of(&text).to_string();
    let line = line_of(&text, "semi_axes = [5.0, 0.0, 2.0]");
    assert!(msg.contains("`world.obstacles[0].semi_axes`"), "{msg}");
    assert!(
        msg.contains(&format!("t.toml:{line}:")),
        "line {line}: {msg}"
    );
    assert!(msg.contains("must be positive"), "{msg}");

    let text = with_ellipsoid(
        "center = [5.0, 3.0, -3.0]\nsemi_axes = [5.0, 7.0, 2.0]\nrotation_deg = [0.0, nan, 0.0]",
    );
    let msg = error_of(&text).to_string();
    assert!(msg.contains("`world.obstacles[0].rotation_deg`"), "{msg}");
    assert!(msg.contains(&format!("t.toml:{}:", line_of(&text, "rotation_deg"))));

    // A goal inside a rotated ellipsoid (long axis turned onto the course) is refused;
    // unrotated, the same ellipsoid misses it.
    let around_goal = |yaw: f64| {
        with_ellipsoid(&format!(
            "center = [3.0, 8.0, 2.0]\nsemi_axes = [4.0, 0.5, 0.5]\nrotation_deg = [0.0, 0.0, {yaw:?}]"
        ))
    };
    let msg = error_of(&around_goal(0.0)).to_string();
    assert!(msg.contains("inside obstacle world.obstacles[0]"), "{msg}");
    let rotated = Scenario::from_toml_str(&around_goal(90.0), "t.toml");
    assert!(rotated.is_ok(), "{rotated:?}");
}

#[test]
fn ellipsoid_rotation_defaults_to_zero_and_round_trips() {
    let text = with_ellipsoid("center = [20.0, 20.0, 20.0]\nsemi_axes = [5.0, 7.0, 2.0]");
    let s = Scenario::from_toml_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        s.world.obstacles[0],
        aviary_interfaces::scenario::ObstacleConfig::Ellipsoid {
            center: [20.0, 20.0, 20.0],
            semi_axes: [5.0, 7.0, 2.0],
            rotation_deg: [0.0; 3],
        }
    );
    let again = s.to_toml_string().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(Scenario::from_toml_str(&again, "again.toml"), Ok(s));
}
