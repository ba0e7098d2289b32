//! Scenario files (TOML): typed, `deny_unknown_fields`, validated raw → checked before
//! anything starts. Parameters of the navigation strategy keep the thesis's names.
//!
//! ```text
//! let scenario = Scenario::from_file("sim/scenarios/ch5_case1.toml")?;  // parse + validate
//! ```

mod locate;
mod section;
mod swarm;
mod types;
mod validate;

pub use locate::Key;
pub use section::{check_section, lookup, FieldError, KindEntry, KindTable, Source};
pub use swarm::{
    ConsensusConfig, SwarmConfig, SwarmError, MAX_AGENTS, MAX_CONSENSUS_PROCESSES, RADIO_PATH,
};
pub use types::*;
pub use validate::ScenarioError;

use std::path::Path;

impl Scenario {
    /// Parses and validates a scenario; errors name the field and its line.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let mut scenario: Scenario = toml::from_str(text).map_err(|e| {
            let key = e.span().and_then(|s| locate::key_at(text, s.start));
            ScenarioError::Parse {
                origin: origin.to_string(),
                line: e.span().map(|s| locate::line_of(text, s.start)),
                message: match key {
                    Some(k) => format!("field `{k}`: {}", e.message()),
                    None => e.message().to_string(),
                },
            }
        })?;
        validate::array_lengths(&scenario, text, origin)?;
        validate::expand_swarm(&mut scenario, text, origin)?;
        validate::validate(&scenario, text, origin)?;
        Ok(Scenario {
            source: Source::new(text, origin),
            ..scenario
        })
    }

    /// The scenario as TOML (what `aviary run` hands its processes after applying
    /// command-line overrides); parses back to an equal scenario.
    pub fn to_toml_string(&self) -> Result<String, ScenarioError> {
        let generated;
        let this = if self.swarm.is_some() {
            // The agents are generated again from `[swarm]` when it is parsed back.
            generated = Scenario {
                vehicles: Vec::new(),
                ..self.clone()
            };
            &generated
        } else {
            self
        };
        toml::to_string(this).map_err(|e| ScenarioError::Parse {
            origin: self.name.clone(),
            line: None,
            message: format!("cannot serialise: {e}"),
        })
    }

    /// Reads, parses and validates a scenario file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }
}
