//! Attach files: `[[process]]` tables (the same as in a scenario) kept apart from the
//! scenario, so the same custom processes attach to any run (`aviary run --attach`) or
//! replay (`aviary replay --attach`).

use std::path::Path;

use anyhow::Result;
use aviary_interfaces::scenario::Scenario;

/// `[[process]]` tables of an attach file.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct AttachFile {
    #[serde(default, rename = "process")]
    _processes: Vec<toml::Value>,
}

/// `base` with the attach file's processes added, validated like any scenario (errors
/// point into the attach file).
pub fn with_attached(base: &Scenario, attach: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(attach)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", attach.display()))?;
    toml::from_str::<AttachFile>(&text).map_err(|e| {
        anyhow::anyhow!(
            "{}: an attach file holds only [[process]] tables: {}",
            attach.display(),
            e.message()
        )
    })?;
    let head = base.to_toml_string()?;
    let prefix_lines = head.lines().count() + 1;
    let combined = format!("{head}\n{text}");
    crate::scenario_check::parse(&combined, &attach.display().to_string()).map_err(|e| {
        use aviary_interfaces::scenario::ScenarioError as E;
        let shift = |l: Option<usize>| l.map(|l| l.saturating_sub(prefix_lines));
        let e = match e {
            E::Invalid {
                origin,
                field,
                line,
                message,
            } => E::Invalid {
                origin,
                field,
                line: shift(line),
                message,
            },
            E::Parse {
                origin,
                line,
                message,
            } => E::Parse {
                origin,
                line: shift(line),
                message,
            },
            other => other,
        };
        anyhow::anyhow!("invalid attach file: {e}")
    })
}
