//! The registry of navigation strategies behind `[strategy] kind`.
//!
//! Each entry owns its parameter struct (one set of defaults, one validator); `aviary
//! check` runs [`check`], and the planning process builds its node from the same
//! parse, so nothing that `check` accepts can fail validation after spawn. Adding a
//! strategy is its own files plus one [`STRATEGIES`] entry.

use aviary_interfaces::scenario::{check_section, lookup, Key, KindEntry, Scenario, ScenarioError};

use crate::ch5_params::Ch5Params;

/// `kind` of the chapter-5 reactive trajectory generator.
pub const REACTIVE_CH5: &str = "reactive_ch5";

/// Path of the strategy table in a scenario.
pub const PATH: [Key; 1] = [Key::Name("strategy")];

/// Every strategy `kind` and its check.
pub const STRATEGIES: &[KindEntry] = &[KindEntry {
    kind: REACTIVE_CH5,
    summary: "thesis ch5: reactive trajectory generation (pure pursuit with the map F, \
              obstacle avoidance in a plane of avoidance, rules R1/R2) for a tracking \
              controller",
    check: |s, path| check_section::<Ch5Params>(s, path, Ch5Params::check).map(|_| ()),
    schema: Scenario::section_schema::<Ch5Params>,
}];

/// Validates the scenario's `[strategy]` (its kind and every parameter); errors name
/// the field and its line.
pub fn check(scenario: &Scenario) -> Result<(), ScenarioError> {
    let entry = lookup(scenario, &PATH, &scenario.strategy, "strategy", STRATEGIES)?;
    (entry.check)(scenario, &PATH)
}

/// The chapter-5 parameters of a `reactive_ch5` scenario, validated.
pub fn ch5_params(scenario: &Scenario) -> Result<Ch5Params, ScenarioError> {
    lookup(
        scenario,
        &PATH,
        &scenario.strategy,
        "strategy",
        &STRATEGIES[..1],
    )?;
    check_section::<Ch5Params>(scenario, &PATH, Ch5Params::check)
}
