//! Bad scenarios are refused before anything starts: exit code 2, a message naming the
//! field and the line, no process spawned, no shared memory, no recording.
//! Fixtures: `tests/data/*.toml`, each a copy of ch5 case 1 with one defect.

use std::path::Path;

use crate::support::{fixture, run, Scratch};

/// Where the error must point.
enum Line {
    /// The line whose text is exactly this (trimmed).
    Of(&'static str),
    /// A field missing from the top level: the root table starts at line 1.
    Root,
    /// A field missing from a table: the line of the table's header.
    Header(&'static str),
}

fn line_number(path: &Path, line: &Line) -> usize {
    let text = std::fs::read_to_string(path).expect("fixture");
    let wanted = match line {
        Line::Root => return 1,
        Line::Of(l) | Line::Header(l) => *l,
    };
    let hits: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == wanted)
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(
        hits.len(),
        1,
        "{}: `{wanted}` must occur once",
        path.display()
    );
    hits[0]
}

fn refused(file: &str, tag: &str, field: &str, line: Line) {
    let scratch = Scratch::new(tag);
    let path = fixture(file);
    let line = line_number(&path, &line);
    let out = run(&path, &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(2), "{file}: bad input exits 2\n{t}");
    let at = format!("{}:{line}:", path.display());
    assert!(
        out.stderr.contains(&at),
        "{file}: the message does not point at line {line} (`{at}`)\n{t}"
    );
    // Named as a field: `field` or the last step of a dotted path (`rates.control_hz`).
    assert!(
        out.stderr.contains(&format!("`{field}`")) || out.stderr.contains(&format!(".{field}`")),
        "{file}: the message does not name the field `{field}`\n{t}"
    );
    assert!(
        !out.stderr.contains("spawned"),
        "{file}: processes were spawned\n{t}"
    );
    assert!(
        !scratch.record.exists(),
        "{file}: a recording was created\n{t}"
    );
    crate::support::assert_nothing_left(&scratch, &[], &t);
}

#[test]
fn a_missing_table_is_refused() {
    refused("missing_success.toml", "bad-missing", "success", Line::Root);
}

#[test]
fn a_missing_field_is_refused_at_its_table() {
    refused(
        "missing_goal_tolerance.toml",
        "bad-missing-tol",
        "goal_tolerance",
        Line::Header("[success]"),
    );
}

#[test]
fn an_unknown_field_is_refused() {
    refused(
        "unknown_field.toml",
        "bad-unknown",
        "foo",
        Line::Of("foo = 1"),
    );
}

#[test]
fn a_wrongly_typed_field_is_refused() {
    refused(
        "wrong_type.toml",
        "bad-type",
        "physics_hz",
        Line::Of("physics_hz = \"fast\""),
    );
}

#[test]
fn a_non_positive_rate_is_refused() {
    refused(
        "zero_control_hz.toml",
        "bad-rate",
        "control_hz",
        Line::Of("control_hz = 0.0"),
    );
}

#[test]
fn a_nan_radius_is_refused() {
    refused(
        "nan_radius.toml",
        "bad-nan",
        "radius",
        Line::Of("radius = nan"),
    );
}

#[test]
fn a_goal_inside_an_obstacle_is_refused() {
    refused(
        "goal_inside_obstacle.toml",
        "bad-goal",
        "goal",
        Line::Of("goal = [0.0, 4.0, 2.0]"),
    );
}

// Sections owned by other crates are checked before anything starts too (their
// validators run in `aviary check`/`run`, and the processes parse the same way).

#[test]
fn a_switching_distance_below_d0_is_refused() {
    refused(
        "c_below_d0.toml",
        "bad-c",
        "strategy.C",
        Line::Of("C = 0.4"),
    );
}

#[test]
fn an_epsilon_band_beyond_c_is_refused() {
    refused(
        "epsilon_beyond_c.toml",
        "bad-eps",
        "strategy.epsilon",
        Line::Of("epsilon = 0.3"),
    );
}

#[test]
fn an_unknown_strategy_kind_is_refused() {
    refused(
        "unknown_strategy.toml",
        "bad-kind",
        "strategy.kind",
        Line::Of("kind = \"reactive_ch99\""),
    );
}

#[test]
fn a_zero_controller_gain_is_refused() {
    refused(
        "zero_gain.toml",
        "bad-gain",
        "control.C2[1]",
        Line::Of("C2 = [2.0, 0.0, 4.0]"),
    );
}

/// ch4: `d₀ ≥ C` (R1 at C could never precede the band around d₀).
#[test]
fn a_ch4_d0_at_c_is_refused() {
    refused("ch4_d0_at_c.toml", "bad-ch4-d0", "C", Line::Of("C = 2.5"));
}

/// ch4: `ū ≤ 0` in the strategy.
#[test]
fn a_ch4_zero_turn_bound_is_refused() {
    refused(
        "ch4_zero_u_bar.toml",
        "bad-ch4-ubar",
        "u_bar",
        Line::Of("u_bar = 0.0"),
    );
}

/// ch4: an ellipsoid semi-axis ≤ 0.
#[test]
fn a_zero_ellipsoid_axis_is_refused() {
    refused(
        "ch4_zero_axis.toml",
        "bad-ch4-axis",
        "semi_axes",
        Line::Of("semi_axes = [5.0, 0.0, 2.0]"),
    );
}

/// ch4: the vehicle model's own `ū ≤ 0` (the sim's registry).
#[test]
fn a_bad_vehicle_model_parameter_is_refused() {
    refused(
        "ch4_model_u_bar.toml",
        "bad-ch4-model",
        "u_bar",
        Line::Of("u_bar = -1.0"),
    );
}

/// ch4: a strategy speed above the model's `V_max` (checked across crates).
#[test]
fn a_strategy_speed_above_the_model_limit_is_refused() {
    refused(
        "ch4_v_bar_above_model.toml",
        "bad-ch4-vbar",
        "V_bar",
        Line::Of("V_bar = 1.0"),
    );
}
