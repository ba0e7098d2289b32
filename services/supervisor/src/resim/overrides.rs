//! `--set KEY=VALUE` scenario overrides: a TOML dotted path and a TOML value, applied to
//! the scenario text and re-validated through [`crate::scenario_check::parse`] (every crate's checks).

use std::fmt;
use std::str::FromStr;

use aviary_interfaces::scenario::{Scenario, ScenarioError};

use super::ResimError;

/// A `--set KEY=VALUE` scenario override, parsed (the key split into its path, the
/// value parsed as TOML); applied by [`apply_overrides`].
#[derive(Debug, Clone, PartialEq)]
pub struct SetOverride {
    /// The key as given (`strategy.v_bar`).
    pub key: String,
    /// Its segments (`["strategy", "v_bar"]`); `vehicles[0]` is `vehicles`, `0`.
    pub path: Vec<String>,
    /// The value.
    pub value: toml::Value,
}

/// A `--set` override that cannot be parsed or applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OverrideError {
    #[error(
        "--set `{arg}`: expected KEY=VALUE with KEY a TOML dotted path (e.g. strategy.V_bar=1.2)"
    )]
    Syntax { arg: String },
    #[error("--set {key}: `{value}` is not a TOML value: {message}")]
    Value {
        key: String,
        value: String,
        message: String,
    },
    #[error("--set {key}: unknown key `{key}` ({message})")]
    UnknownKey { key: String, message: String },
    #[error("--set {key}: `{prefix}` is not a table or array")]
    NotATable { key: String, prefix: String },
    #[error("--set {key}: `{prefix}` has {len} element(s), no index `{index}`")]
    Index {
        key: String,
        prefix: String,
        index: String,
        len: usize,
    },
    #[error("--set {key}: the scenario is invalid with it: {source}")]
    Invalid {
        key: String,
        #[source]
        source: ScenarioError,
    },
}

impl FromStr for SetOverride {
    type Err = OverrideError;

    fn from_str(arg: &str) -> Result<Self, OverrideError> {
        let syntax = || OverrideError::Syntax {
            arg: arg.to_string(),
        };
        let (key, value) = arg.split_once('=').ok_or_else(syntax)?;
        let key = key.trim();
        let mut path = Vec::new();
        for seg in key.split('.') {
            // `name[0][1]` → `name`, `0`, `1`.
            let (name, mut rest) = seg.split_once('[').map_or((seg, ""), |(n, r)| (n, r));
            if name.trim().is_empty() {
                return Err(syntax());
            }
            path.push(name.trim().to_string());
            if !rest.is_empty() {
                rest = rest.strip_suffix(']').ok_or_else(syntax)?;
                for index in rest.split("][") {
                    if index.is_empty() || !index.bytes().all(|b| b.is_ascii_digit()) {
                        return Err(syntax());
                    }
                    path.push(index.to_string());
                }
            }
        }
        let value_text = value.trim();
        let value = value_text
            .parse::<toml::Value>()
            .map_err(|e| OverrideError::Value {
                key: key.to_string(),
                value: value_text.to_string(),
                message: e.message().trim().to_string(),
            })?;
        Ok(SetOverride {
            key: key.to_string(),
            path,
            value,
        })
    }
}

impl fmt::Display for SetOverride {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key, self.value)
    }
}

/// The key of `table` that `segment` names: itself, else the one key equal to it up to
/// ASCII case (`v_bar` → `V_bar`).
fn resolve_key(table: &toml::Table, segment: &str) -> Option<String> {
    if table.contains_key(segment) {
        return Some(segment.to_string());
    }
    let mut matches = table.keys().filter(|k| k.eq_ignore_ascii_case(segment));
    match (matches.next(), matches.next()) {
        (Some(k), None) => Some(k.clone()),
        _ => None,
    }
}

/// One step of [`apply_one`]: descends `here` by `seg`, or (with `value`) stores it.
fn step_into<'a>(
    here: &'a mut toml::Value,
    seg: &str,
    key: &str,
    prefix: &str,
    value: Option<toml::Value>,
) -> Result<Option<&'a mut toml::Value>, OverrideError> {
    let shown = if prefix.is_empty() { "<root>" } else { prefix };
    match here {
        toml::Value::Table(t) => {
            let k = resolve_key(t, seg).unwrap_or_else(|| seg.to_string());
            match value {
                Some(v) => {
                    t.insert(k, v);
                    Ok(None)
                }
                None => Ok(Some(
                    t.entry(k)
                        .or_insert_with(|| toml::Value::Table(toml::Table::new())),
                )),
            }
        }
        toml::Value::Array(a) => {
            let len = a.len();
            let slot = seg
                .parse::<usize>()
                .ok()
                .and_then(|i| a.get_mut(i))
                .ok_or_else(|| OverrideError::Index {
                    key: key.to_string(),
                    prefix: shown.to_string(),
                    index: seg.to_string(),
                    len,
                })?;
            match value {
                Some(v) => {
                    *slot = v;
                    Ok(None)
                }
                None => Ok(Some(slot)),
            }
        }
        _ => Err(OverrideError::NotATable {
            key: key.to_string(),
            prefix: shown.to_string(),
        }),
    }
}

/// `e` without its line number (which would point into re-serialised text).
fn without_line(e: ScenarioError) -> ScenarioError {
    match e {
        ScenarioError::Parse {
            origin, message, ..
        } => ScenarioError::Parse {
            origin,
            line: None,
            message,
        },
        ScenarioError::Invalid {
            origin,
            field,
            message,
            ..
        } => ScenarioError::Invalid {
            origin,
            field,
            line: None,
            message,
        },
        other => other,
    }
}

/// Parses and validates the scenario `text` (from `origin`), then applies each
/// override in order, re-validating through [`crate::scenario_check::parse`] after each, so
/// an error names the override that caused it (an unknown key is
/// [`OverrideError::UnknownKey`]). Returns the effective scenario.
pub fn apply_overrides(
    text: &str,
    origin: &str,
    overrides: &[SetOverride],
) -> Result<Scenario, ResimError> {
    let mut scenario = crate::scenario_check::parse(text, origin).map_err(ResimError::Scenario)?;
    if overrides.is_empty() {
        return Ok(scenario);
    }
    // A valid scenario is valid TOML.
    let mut table: toml::Table = toml::from_str(text).map_err(|e| {
        ResimError::Scenario(ScenarioError::Parse {
            origin: origin.to_string(),
            line: None,
            message: e.message().to_string(),
        })
    })?;
    for ov in overrides {
        apply_one(&mut table, ov)?;
        let edited = toml::to_string(&table).map_err(|e| OverrideError::Invalid {
            key: ov.key.clone(),
            source: ScenarioError::Parse {
                origin: origin.to_string(),
                line: None,
                message: format!("cannot serialise: {e}"),
            },
        })?;
        scenario = crate::scenario_check::parse(&edited, origin).map_err(|e| match e {
            ScenarioError::Parse { message, .. } if message.contains("unknown field") => {
                OverrideError::UnknownKey {
                    key: ov.key.clone(),
                    message,
                }
            }
            e => OverrideError::Invalid {
                key: ov.key.clone(),
                source: without_line(e),
            },
        })?;
    }
    Ok(scenario)
}

/// Sets `ov.path` in `table` to `ov.value`, creating missing tables and keys (serde
/// then rejects the ones the scenario does not have).
fn apply_one(table: &mut toml::Table, ov: &SetOverride) -> Result<(), OverrideError> {
    let mut root = toml::Value::Table(std::mem::take(table));
    let mut result = Ok(());
    {
        let mut here = &mut root;
        let mut prefix = String::new();
        let n = ov.path.len();
        for (i, seg) in ov.path.iter().enumerate() {
            let value = (i + 1 == n).then(|| ov.value.clone());
            match step_into(here, seg, &ov.key, &prefix, value) {
                Ok(Some(next)) => here = next,
                Ok(None) => break,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
            if !prefix.is_empty() {
                prefix.push('.');
            }
            prefix.push_str(seg);
        }
    }
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEFAULT: &str = include_str!("../../../../sim/scenarios/default.toml");

    fn set(arg: &str) -> SetOverride {
        arg.parse()
            .unwrap_or_else(|e| panic!("`{arg}` should parse: {e}"))
    }

    fn apply(args: &[&str]) -> Result<Scenario, ResimError> {
        let ovs: Vec<SetOverride> = args.iter().map(|a| set(a)).collect();
        apply_overrides(DEFAULT, "default.toml", &ovs)
    }

    fn v_bar(s: &Scenario) -> f64 {
        aviary_planning::strategies::ch5_params(s)
            .expect("a ch5 strategy")
            .v_bar
    }

    #[test]
    fn override_keys_split_into_paths_and_values_parse_as_toml() {
        let o = set("strategy.v_bar=1.2");
        assert_eq!(o.path, ["strategy", "v_bar"]);
        assert_eq!(o.value, toml::Value::Float(1.2));
        let o = set(" control.C1 = [1, 1, 2] ");
        assert_eq!(o.key, "control.C1");
        assert_eq!(o.value.as_array().map(Vec::len), Some(3));
        assert_eq!(
            set("vehicles[0].goal=[0,9,2]").path,
            ["vehicles", "0", "goal"]
        );
        assert_eq!(set("name=\"x\"").value, toml::Value::String("x".into()));
        for bad in ["strategy.v_bar", "=1", "a..b=1", "a[x]=1", "a[0=1"] {
            assert!(
                matches!(
                    bad.parse::<SetOverride>(),
                    Err(OverrideError::Syntax { .. })
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn a_bad_value_is_an_error_naming_the_key() {
        for bad in ["strategy.v_bar=abc", "strategy.v_bar=", "control.C1=[1,2"] {
            match bad.parse::<SetOverride>() {
                Err(e @ OverrideError::Value { .. }) => {
                    let msg = e.to_string();
                    assert!(
                        msg.contains("strategy.v_bar") || msg.contains("control.C1"),
                        "{msg}"
                    );
                }
                other => panic!("{bad}: {other:?}"),
            }
        }
    }

    #[test]
    fn overrides_change_the_scenario_through_validation() {
        let s = apply(&["strategy.V_bar=1.2"]).expect("valid override");
        assert_eq!(v_bar(&s), 1.2);
        // Loose key case; integers where floats are expected.
        let s = apply(&["strategy.v_bar=1", "control.c1=[1,1,2]"]).expect("valid overrides");
        assert_eq!(v_bar(&s), 1.0);
        let g = aviary_control::controllers::smc_gains(&s).expect("smc gains");
        assert_eq!(g.c1, [1.0, 1.0, 2.0]);
        // Array elements; keys absent from the file but known to the scenario.
        let s = apply(&[
            "vehicles.0.goal=[0, 9, 2]",
            "vehicles[0].camera.noise_std=0.01",
        ])
        .expect("valid overrides");
        assert_eq!(s.vehicles[0].goal, [0.0, 9.0, 2.0]);
        assert_eq!(s.vehicles[0].camera.noise_std, 0.01);
        // No override: the scenario as written.
        let plain = apply(&[]).expect("the default is valid");
        assert_eq!(v_bar(&plain), 0.5);
    }

    #[test]
    fn unknown_keys_are_errors_naming_the_key() {
        for (arg, key) in [
            ("strategy.v_barr=1.2", "strategy.v_barr"),
            ("nosuch.table=1", "nosuch.table"),
            ("vehicles.0.colour=\"red\"", "vehicles.0.colour"),
        ] {
            match apply(&[arg]) {
                Err(ResimError::Override(e @ OverrideError::UnknownKey { .. })) => {
                    let msg = e.to_string();
                    assert!(msg.contains(&format!("unknown key `{key}`")), "{msg}");
                }
                other => panic!("{arg}: {other:?}"),
            }
        }
    }

    #[test]
    fn wrong_types_and_paths_are_errors_naming_the_key() {
        match apply(&["strategy.v_bar=true"]) {
            Err(ResimError::Override(e @ OverrideError::Invalid { .. })) => {
                let msg = e.to_string();
                assert!(msg.starts_with("--set strategy.v_bar: "), "{msg}");
                assert!(msg.contains("expected f64"), "{msg}");
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            apply(&["vehicles.3.goal=[0,0,0]"]),
            Err(ResimError::Override(OverrideError::Index { len: 1, .. }))
        ));
        assert!(matches!(
            apply(&["sim.physics_hz.x=1"]),
            Err(ResimError::Override(OverrideError::NotATable { .. }))
        ));
    }
}
