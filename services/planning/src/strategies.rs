//! The registry of navigation strategies behind `[strategy] kind`.
//!
//! Each entry is a type implementing [`Strategy`], which owns its parameter struct (one
//! set of defaults, one validator) and its cross-checks against the rest of the
//! scenario. `aviary check` runs [`check`]; the planning process picks the strategy
//! type with [`visit`] and builds its node from the same parse ([`config`]), so nothing
//! that `check` accepts can fail validation after spawn. Adding a strategy is its own
//! files plus one line in the `registry!` list below, which defines both [`STRATEGIES`]
//! (for `check`, the schema and `check --list`) and [`visit`] (for the process).
//!
//! | kind | strategy | vehicles | sensing | observation → command |
//! |---|---|---|---|---|
//! | `reactive_ch5` | [`Ch5Strategy`] | `quadrotor` | any | `Perception` → `TrajectoryReference` |
//! | `reactive_ch4` | [`Ch4Strategy`] | `nonholonomic3d` | `ellipsoids` | `Obstacles` → `SteeringCommand` (+ `AvoidanceState`) |

use aviary_interfaces::scenario::{
    check_section, lookup, FieldError, Key, KindEntry, Scenario, ScenarioError, DEFAULT_SENSING,
};

use crate::ch4_params::Ch4Params;
use crate::ch4_strategy::Ch4Strategy;
use crate::ch5_params::Ch5Params;
use crate::ch5_strategy::Ch5Strategy;
use crate::strategy::Strategy;
use crate::strategy_node::StrategyNode;

/// `kind` of the chapter-5 reactive trajectory generator.
pub const REACTIVE_CH5: &str = "reactive_ch5";

/// `kind` of the chapter-4 3D reactive navigation law.
pub const REACTIVE_CH4: &str = "reactive_ch4";

/// Path of the strategy table in a scenario.
pub const PATH: [Key; 1] = [Key::Name("strategy")];

/// Something to do with the strategy type of a scenario (the process serves it, a tool
/// builds its node): [`visit`] calls [`StrategyVisitor::visit`] with the type
/// registered under `[strategy] kind`.
pub trait StrategyVisitor {
    /// What the visit returns.
    type Output;
    /// Called with the scenario's strategy type.
    fn visit<S: Strategy>(self) -> Self::Output;
}

/// The registry entry of `S`: its kind, summary, check and table schema.
const fn kind_entry<S: Strategy>() -> KindEntry {
    KindEntry {
        kind: S::KIND,
        summary: S::SUMMARY,
        check: check_kind::<S>,
        schema: Scenario::section_schema::<S::Config>,
    }
}

/// The whole check of a `kind = S::KIND` scenario: its table, then its cross-checks.
fn check_kind<S: Strategy>(scenario: &Scenario, path: &[Key]) -> Result<(), ScenarioError> {
    let config = check_section::<S::Config>(scenario, path, S::check_config)?;
    S::check_scenario(&config, scenario)
}

/// One line per strategy: defines [`STRATEGIES`] and [`visit`] from the same list.
macro_rules! registry {
    ($($strategy:ty),+ $(,)?) => {
        /// Every strategy `kind` and its check.
        pub const STRATEGIES: &[KindEntry] = &[$(kind_entry::<$strategy>()),+];

        /// Calls `visitor` with the strategy type of the scenario's `[strategy] kind`;
        /// an unknown kind is an error naming `strategy.kind` and the known kinds.
        pub fn visit<V: StrategyVisitor>(
            scenario: &Scenario,
            visitor: V,
        ) -> Result<V::Output, ScenarioError> {
            let kind = scenario.strategy.kind.as_str();
            $(
                if kind == <$strategy as Strategy>::KIND {
                    return Ok(visitor.visit::<$strategy>());
                }
            )+
            lookup(scenario, &PATH, &scenario.strategy, "strategy", STRATEGIES)?;
            Err(scenario.section_error(&PATH, FieldError::new("kind", "not registered")))
        }
    };
}

registry!(Ch5Strategy, Ch4Strategy);

/// Builds the planning node of the scenario's strategy exactly as the process does
/// ([`StrategyNode::new`] of the registered type), for "what `check` accepts, every
/// role accepts" tests; errors name the field and its line.
pub fn check_node(scenario: &Scenario) -> Result<(), ScenarioError> {
    struct Build<'a>(&'a Scenario);
    impl StrategyVisitor for Build<'_> {
        type Output = Result<(), ScenarioError>;
        fn visit<S: Strategy>(self) -> Self::Output {
            StrategyNode::<S>::new(self.0).map(|_| ())
        }
    }
    visit(scenario, Build(scenario))?
}

/// Validates the scenario's `[strategy]` (its kind, every parameter and the strategy's
/// cross-checks); errors name the field and its line.
pub fn check(scenario: &Scenario) -> Result<(), ScenarioError> {
    let entry = lookup(scenario, &PATH, &scenario.strategy, "strategy", STRATEGIES)?;
    (entry.check)(scenario, &PATH)
}

/// The validated table of a `kind = S::KIND` scenario (every check of [`check`]); a
/// scenario of another kind is an error naming `strategy.kind`.
pub fn config<S: Strategy>(scenario: &Scenario) -> Result<S::Config, ScenarioError> {
    let entry = lookup(scenario, &PATH, &scenario.strategy, "strategy", STRATEGIES)?;
    if entry.kind != S::KIND {
        return Err(scenario.section_error(
            &PATH,
            FieldError::new(
                "kind",
                format!("`{}`: this node runs `{}`", entry.kind, S::KIND),
            ),
        ));
    }
    let config = check_section::<S::Config>(scenario, &PATH, S::check_config)?;
    S::check_scenario(&config, scenario)?;
    Ok(config)
}

/// The chapter-5 parameters of a `reactive_ch5` scenario, validated.
pub fn ch5_params(scenario: &Scenario) -> Result<Ch5Params, ScenarioError> {
    config::<Ch5Strategy>(scenario)
}

/// The chapter-4 parameters of a `reactive_ch4` scenario, validated.
pub fn ch4_params(scenario: &Scenario) -> Result<Ch4Params, ScenarioError> {
    config::<Ch4Strategy>(scenario)
}

/// Cross-check: every vehicle's model is `model`; the error names `vehicles[i].model`.
pub fn require_models(
    scenario: &Scenario,
    strategy: &str,
    model: &str,
) -> Result<(), ScenarioError> {
    match scenario.vehicles.iter().position(|v| v.model.kind != model) {
        None => Ok(()),
        Some(i) => Err(scenario.section_error(
            &[],
            FieldError::new(
                format!("vehicles[{i}].model"),
                format!(
                    "`{}`: strategy `{strategy}` flies `{model}` vehicles only",
                    scenario.vehicles[i].model.kind
                ),
            ),
        )),
    }
}

/// Cross-check: `[sensing] kind` is `sensing`; the error names `sensing.kind`.
pub fn require_sensing(
    scenario: &Scenario,
    strategy: &str,
    sensing: &str,
) -> Result<(), ScenarioError> {
    let kind = scenario.sensing_kind();
    if kind == sensing {
        return Ok(());
    }
    let got = match &scenario.sensing {
        Some(_) => format!("`{kind}`"),
        None => format!("absent (`{DEFAULT_SENSING}`)"),
    };
    Err(scenario.section_error(
        &[],
        FieldError::new(
            "sensing.kind",
            format!("{got}: strategy `{strategy}` needs `[sensing] kind = \"{sensing}\"`"),
        ),
    ))
}
