//! The `reactive_ch4` registry entry: its table parses into `Ch4Params` (thesis names,
//! thesis defaults), every violated rule is refused naming the field and its line, and
//! the cross-checks of both strategies (vehicle model, perception pipeline) hold.

use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_planning::strategies::{self, StrategyVisitor, REACTIVE_CH4, REACTIVE_CH5};
use aviary_planning::{Ch4Params, Ch4Strategy, Ch5Strategy, PursuitLaw, Strategy, StrategyNode};

/// A chapter-4 scenario: one nonholonomic vehicle, one sphere on its course, the
/// ellipsoid pipeline, every thesis parameter spelled out.
pub const CH4: &str = r#"
name = "ch4_sphere"
description = "ch4 reactive navigation around a sphere"

[sim]
physics_hz = 100.0
duration_s = 40.0

[rates]
state_hz = 100.0
planning_hz = 100.0
control_hz = 100.0

[[world.obstacles]]
type = "sphere"
center = [0.0, 6.0, 2.0]
radius = 1.0

[[vehicles]]
name = "nh0"
model = "nonholonomic3d"
start = [0.0, 0.0, 2.0]
start_yaw_deg = 90.0
goal = [0.5, 12.0, 2.5]

[sensing]
kind = "ellipsoids"

[strategy]
kind = "reactive_ch4"
V_bar = 1.0
u_bar = 1.5
d0 = 1.0
epsilon = 0.5
C = 2.5
delta = 0.5
gamma = 1.0
epsilon_bar = 0.05
c_tolerance = 0.05
goal_tolerance = 0.05
pursuit = "max_rate"

[success]
goal_reached = true
goal_tolerance = 0.2
min_clearance = 0.5
no_collision = true
max_mission_time_s = 40.0
"#;

const DEFAULT: &str = include_str!("../../../../sim/scenarios/default.toml");

fn parse(text: &str) -> Scenario {
    Scenario::from_toml_str(text, "ch4.toml").expect("the scenario layer accepts it")
}

/// `text` with the first line starting with `prefix` replaced by `line`.
pub fn with(text: &str, prefix: &str, line: &str) -> String {
    let mut found = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with(prefix) && !found {
                found = true;
                line.to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(found, "no line `{prefix}`");
    out.join("\n")
}

/// 1-based line of the first line of `text` starting with `prefix`.
fn line_of(text: &str, prefix: &str) -> Option<usize> {
    text.lines()
        .position(|l| l.starts_with(prefix))
        .map(|i| i + 1)
}

/// The `Invalid` error of `r`: (field, line, message).
fn invalid<T: std::fmt::Debug>(r: Result<T, ScenarioError>) -> (String, Option<usize>, String) {
    match r {
        Err(ScenarioError::Invalid {
            field,
            line,
            message,
            ..
        }) => (field, line, message),
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn the_table_parses_into_ch4_params_with_thesis_defaults() {
    let sc = parse(CH4);
    strategies::check(&sc).expect("a valid ch4 scenario");
    let p = strategies::ch4_params(&sc).expect("valid");
    assert_eq!(p, Ch4Params::default(), "the file spells out the defaults");

    // An empty table is every default: the thesis values.
    let (head, rest) = CH4.split_once("[strategy]").expect("a strategy table");
    let (_, tail) = rest.split_once("[success]").expect("a success table");
    let bare = format!("{head}[strategy]\nkind = \"reactive_ch4\"\n\n[success]{tail}");
    let p = strategies::ch4_params(&parse(&bare)).expect("defaults are valid");
    assert_eq!(
        (p.v_bar, p.u_bar, p.d0, p.epsilon, p.c, p.delta, p.gamma),
        (1.0, 1.5, 1.0, 0.5, 2.5, 0.5, 1.0)
    );
    assert_eq!(p, Ch4Params::default());

    let prop = with(
        CH4,
        "pursuit =",
        "pursuit = { proportional = { gain = 2.0 } }",
    );
    let p = strategies::ch4_params(&parse(&prop)).expect("valid");
    assert_eq!(p.pursuit, PursuitLaw::Proportional { gain: 2.0 });
}

#[test]
fn bad_parameters_are_refused_naming_the_field_and_its_line() {
    // (key to edit, its new line, the field named, the key whose line is named)
    let cases: &[(&str, &str, &str, &str)] = &[
        ("u_bar", "u_bar = 0.0", "strategy.u_bar", "u_bar"),
        ("u_bar", "u_bar = -1.5", "strategy.u_bar", "u_bar"),
        ("u_bar", "u_bar = nan", "strategy.u_bar", "u_bar"),
        ("V_bar", "V_bar = -1.0", "strategy.V_bar", "V_bar"),
        ("V_bar", "V_bar = inf", "strategy.V_bar", "V_bar"),
        ("gamma", "gamma = nan", "strategy.gamma", "gamma"),
        ("delta", "delta = 0.0", "strategy.delta", "delta"),
        ("d0", "d0 = 0.0", "strategy.d0", "d0"),
        // ε ≥ d₀.
        ("epsilon", "epsilon = 1.0", "strategy.epsilon", "epsilon"),
        // d₀ ≥ C.
        ("d0", "d0 = 3.0", "strategy.C", "C ="),
        // d₀ + ε ≥ C.
        ("C", "C = 1.4", "strategy.C", "C ="),
        ("C", "C = 1.5", "strategy.C", "C ="),
        (
            "epsilon_bar",
            "epsilon_bar = 0.0",
            "strategy.epsilon_bar",
            "epsilon_bar",
        ),
        (
            "epsilon_bar",
            "epsilon_bar = 3.2",
            "strategy.epsilon_bar",
            "epsilon_bar",
        ),
        (
            "c_tolerance",
            "c_tolerance = -0.01",
            "strategy.c_tolerance",
            "c_tolerance",
        ),
        (
            "goal_tolerance",
            "goal_tolerance = 0.0",
            "strategy.goal_tolerance",
            "goal_tolerance",
        ),
        // Cross-check with the planning step: V̄ dt / 2 = 5 mm at 100 Hz.
        (
            "goal_tolerance",
            "goal_tolerance = 0.004",
            "strategy.goal_tolerance",
            "goal_tolerance",
        ),
        (
            "pursuit",
            "pursuit = { proportional = { gain = 0.0 } }",
            "strategy.pursuit.proportional.gain",
            "pursuit",
        ),
    ];
    for (key, line, field, at) in cases {
        let text = with(CH4, &format!("{key} ="), line);
        let sc = parse(&text);
        let (f, l, message) = invalid(strategies::check(&sc));
        assert_eq!(&f, field, "{line}: {message}");
        assert_eq!(l, line_of(&text, at), "{line}: line of `{at}`");
        // The process builds from the same checks: it refuses the same way.
        let (f2, ..) = invalid(strategies::ch4_params(&sc));
        assert_eq!(&f2, field, "{line}");
        assert!(StrategyNode::<Ch4Strategy>::new(&sc).is_err(), "{line}");
    }
}

#[test]
fn unknown_keys_and_wrong_types_are_refused_at_parse() {
    for (key, line, named) in [
        ("V_bar", "V_max = 1.0", "strategy.V_max"),
        ("u_bar", "u_bar = \"fast\"", "strategy.u_bar"),
        ("pursuit", "pursuit = \"sideways\"", "strategy.pursuit"),
    ] {
        let text = with(CH4, &format!("{key} ="), line);
        match strategies::check(&parse(&text)) {
            Err(ScenarioError::Parse {
                line: l, message, ..
            }) => {
                assert!(message.contains(named), "{line}: {message}");
                assert!(l.is_some(), "{line}: no line");
            }
            other => panic!("{line}: {other:?}"),
        }
    }
}

#[test]
fn reactive_ch4_needs_nonholonomic3d_vehicles_and_the_ellipsoid_pipeline() {
    // A quadrotor (the default model when `model` is absent).
    let text = with(CH4, "model =", "model = \"quadrotor\"");
    let (field, line, message) = invalid(strategies::check(&parse(&text)));
    assert_eq!(field, "vehicles[0].model");
    assert_eq!(line, line_of(&text, "model ="));
    assert!(message.contains("nonholonomic3d"), "{message}");

    // The second of two vehicles.
    let two = CH4.replace(
        "[sensing]",
        "[[vehicles]]\nname = \"q1\"\nmodel = { kind = \"unicycle\" }\nstart = [5.0, 0.0, 2.0]\ngoal = [5.0, 12.0, 2.0]\n\n[sensing]",
    );
    let (field, line, _) = invalid(strategies::check(&parse(&two)));
    assert_eq!(field, "vehicles[1].model");
    assert_eq!(line, line_of(&two, "model = { kind"));

    // Another pipeline, or none (the default `nearest_obstacle`).
    let text = with(CH4, "kind = \"ellipsoids\"", "kind = \"nearest_obstacle\"");
    let (field, line, message) = invalid(strategies::check(&parse(&text)));
    assert_eq!(field, "sensing.kind");
    assert_eq!(line, line_of(&text, "kind = \"nearest_obstacle\""));
    assert!(message.contains("ellipsoids"), "{message}");
    let text = CH4.replace("[sensing]\nkind = \"ellipsoids\"\n", "");
    let (field, _, message) = invalid(strategies::check(&parse(&text)));
    assert_eq!(field, "sensing.kind");
    assert!(message.contains("absent"), "{message}");
}

#[test]
fn reactive_ch5_needs_quadrotors() {
    let sc = parse(DEFAULT);
    strategies::check(&sc).expect("the shipped default");
    let text = DEFAULT.replace(
        "preset = \"research_1kg\"",
        "preset = \"research_1kg\"\nmodel = \"nonholonomic3d\"",
    );
    let (field, line, message) = invalid(strategies::check(&parse(&text)));
    assert_eq!(field, "vehicles[0].model");
    assert_eq!(line, line_of(&text, "model ="));
    assert!(message.contains("quadrotor"), "{message}");
}

#[test]
fn each_node_refuses_the_other_kind_and_unknown_kinds() {
    let ch4 = parse(CH4);
    let ch5 = parse(DEFAULT);
    let (field, ..) = invalid(strategies::ch5_params(&ch4));
    assert_eq!(field, "strategy.kind");
    let (field, ..) = invalid(strategies::ch4_params(&ch5));
    assert_eq!(field, "strategy.kind");
    assert!(aviary_planning::PlanningNode::new(&ch4).is_err());

    let text = with(CH4, "kind = \"reactive_ch4\"", "kind = \"reactive_ch99\"");
    let (field, line, message) = invalid(strategies::check(&parse(&text)));
    assert_eq!(field, "strategy.kind");
    assert_eq!(line, line_of(&text, "kind = \"reactive_ch99\""));
    assert!(
        message.contains(REACTIVE_CH5) && message.contains(REACTIVE_CH4),
        "{message}"
    );
}

/// What [`strategies::visit`] picks.
struct Kind;

impl StrategyVisitor for Kind {
    type Output = &'static str;
    fn visit<S: Strategy>(self) -> &'static str {
        S::KIND
    }
}

#[test]
fn the_registry_lists_both_kinds_and_visit_picks_by_kind() {
    let kinds: Vec<&str> = strategies::STRATEGIES.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [REACTIVE_CH5, REACTIVE_CH4]);
    assert_eq!(strategies::visit(&parse(CH4), Kind), Ok(Ch4Strategy::KIND));
    assert_eq!(
        strategies::visit(&parse(DEFAULT), Kind),
        Ok(Ch5Strategy::KIND)
    );
    assert_eq!(strategies::check_node(&parse(CH4)), Ok(()));
    assert_eq!(strategies::check_node(&parse(DEFAULT)), Ok(()));
    let bad = with(CH4, "kind = \"reactive_ch4\"", "kind = \"nope\"");
    assert!(strategies::visit(&parse(&bad), Kind).is_err());
}

#[test]
fn the_ch4_schema_is_closed_and_carries_the_defaults() {
    let entry = strategies::STRATEGIES
        .iter()
        .find(|e| e.kind == REACTIVE_CH4)
        .expect("registered");
    let schema = (entry.schema)().to_value();
    assert_eq!(schema["additionalProperties"].as_bool(), Some(false));
    let props = schema["properties"].as_object().expect("properties");
    let d = Ch4Params::default();
    for (key, value) in [
        ("V_bar", d.v_bar),
        ("u_bar", d.u_bar),
        ("d0", d.d0),
        ("epsilon", d.epsilon),
        ("C", d.c),
        ("delta", d.delta),
        ("gamma", d.gamma),
        ("epsilon_bar", d.epsilon_bar),
        ("c_tolerance", d.r1_tolerance),
        ("goal_tolerance", d.goal_tolerance),
    ] {
        assert_eq!(props[key]["default"].as_f64(), Some(value), "{key}");
        let doc = props[key]["description"].as_str().unwrap_or_default();
        assert!(!doc.is_empty(), "{key} has no description");
    }
    assert_eq!(props["pursuit"]["default"].as_str(), Some("max_rate"));
}
