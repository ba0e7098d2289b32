//! The whole validation of a scenario: the scenario layer's own checks
//! ([`Scenario::from_toml_str`]), then every crate's validation of the sections it owns
//! (vehicle models and sensors by the sim, `[sensing]` by sensing, `[strategy]` by planning —
//! or by consensus in a swarm run —, `[control]` by
//! control). `aviary check`, `aviary run`,
//! attach files and `resim --set` all go through here, so nothing they accept fails
//! validation after the processes are spawned.

use std::path::Path;

use aviary_interfaces::scenario::{check_section, FieldError, Key, Scenario, ScenarioError};
use aviary_sim::models::{model_path, Nonholonomic3dConfig};

/// Every crate-owned check of a parsed scenario; the first error names its field and
/// line.
pub fn check(scenario: &Scenario) -> Result<(), ScenarioError> {
    aviary_sim::models::check(scenario)?;
    aviary_sensing::pipelines::check(scenario)?;
    if aviary_consensus::laws::serves(scenario) || scenario.is_swarm() {
        aviary_consensus::laws::check(scenario)?;
    } else {
        aviary_planning::strategies::check(scenario)?;
    }
    aviary_control::controllers::check(scenario)?;
    commands_fit_the_models(scenario)?;
    Ok(())
}

/// Across crates: a kinematic strategy's `V̄` and `ū` within every vehicle model's
/// limits (else the sim refuses every command the planner sends).
fn commands_fit_the_models(sc: &Scenario) -> Result<(), ScenarioError> {
    if sc.strategy.kind != aviary_planning::strategies::REACTIVE_CH4 {
        return Ok(());
    }
    let p = aviary_planning::strategies::ch4_params(sc)?;
    for v in 0..sc.vehicles.len() {
        let m = check_section::<Nonholonomic3dConfig>(sc, &model_path(v), |m| m.check())?;
        for (field, value, limit, name) in [
            ("V_bar", p.v_bar, m.v_max, "v_max"),
            ("u_bar", p.u_bar, m.u_bar, "u_bar"),
        ] {
            if value > limit {
                return Err(sc.section_error(
                    &[Key::Name("strategy")],
                    FieldError::new(
                        field,
                        format!(
                            "{value} exceeds vehicles[{v}].model.{name} = {limit}: the sim \
                             would refuse every command"
                        ),
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Parses `text` (from `origin`) and runs every check.
pub fn parse(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
    let scenario = Scenario::from_toml_str(text, origin)?;
    check(&scenario)?;
    Ok(scenario)
}

/// Reads, parses and checks a scenario file.
pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
    let scenario = Scenario::from_file(path)?;
    check(&scenario)?;
    Ok(scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn files(dir: &str) -> Vec<std::path::PathBuf> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(dir);
        let mut out: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        out.sort();
        out
    }

    /// Whether every role that parses a section of `s` accepts it.
    fn roles_accept(s: &Scenario) -> Result<(), String> {
        for v in 0..s.vehicles.len() {
            aviary_sim::models::build(s, v).map_err(|e| e.to_string())?;
        }
        aviary_sensing::pipelines::build(s).map_err(|e| e.to_string())?;
        if aviary_consensus::laws::serves(s) {
            let setup = aviary_consensus::laws::flocking_setup(s).map_err(|e| e.to_string())?;
            let n = s.vehicles.len() as u32;
            for (first, count) in s.consensus_groups() {
                aviary_consensus::consensus_node::ConsensusNode::new(
                    &setup,
                    first,
                    count,
                    n,
                    s.period_frames(s.rates.planning_hz),
                    16,
                )
                .map_err(|e| e.to_string())?;
            }
        } else {
            aviary_planning::strategies::check_node(s).map_err(|e| e.to_string())?;
        }
        // Each role accepts a V̄ above the model's V_max on its own; the sim then
        // refuses every command the planner sends (a fault after spawn).
        commands_fit_the_models(s).map_err(|e| e.to_string())?;
        if s.control.is_some() {
            aviary_control::ControlNode::new(s).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    #[test]
    fn what_check_accepts_every_role_accepts() {
        let shipped = files("sim/scenarios");
        assert!(shipped.len() >= 7, "{shipped:?}");
        for path in shipped {
            let s = load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            roles_accept(&s).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        }
    }

    #[test]
    fn what_a_role_refuses_check_refuses_first() {
        let fixtures = files("tests/data");
        assert!(fixtures.len() >= 11, "{fixtures:?}");
        for path in fixtures {
            let err = load(&path).expect_err(&format!("{} must be refused", path.display()));
            let msg = err.to_string();
            let origin = format!("{}:", path.display());
            assert!(msg.starts_with(&origin), "no line: {msg}");
            assert!(
                msg.contains("field `") || msg.contains("missing field"),
                "{msg}"
            );
            // A fixture the scenario layer accepts fails in a role: check caught it.
            if let Ok(s) = Scenario::from_file(&path) {
                assert!(
                    roles_accept(&s).is_err(),
                    "{}: check refuses what roles accept",
                    path.display()
                );
            }
        }
    }
}
