//! Sections owned by the crate that uses them.
//!
//! `[strategy]`, `[control]`, `[sensing]` and a vehicle's `model` are `kind`-tagged
//! tables ([`KindTable`]): the scenario layer only checks that they have a `kind`; the
//! crate registered for that kind owns one config struct (its defaults and its
//! validator), deserialises the table with [`Scenario::section`] and reports what is
//! wrong as a [`FieldError`] relative to the table. Both come back as a
//! [`ScenarioError`] naming the full field path and its line in the file, exactly as
//! the scenario layer's own checks do.
//!
//! ```text
//! [strategy]            → planning's registry: kind = "reactive_ch5" → Ch5Params
//! kind = "reactive_ch5"
//! V_bar = 0.5           → error "default.toml:47: field `strategy.V_bar`: must be > 0"
//! ```
//!
//! The JSON Schema of a scenario file follows the same split: [`Scenario::file_schema`]
//! leaves the `kind` tables open, each [`KindEntry`] gives the schema of its own table
//! ([`Scenario::section_schema`]), and the supervisor, which knows every registry,
//! composes the published schema from both.

use std::sync::Arc;

use schemars::generate::SchemaSettings;
use schemars::transform::RecursiveTransform;
use schemars::{JsonSchema, Schema};
use serde::de::{DeserializeOwned, IntoDeserializer};
use serde::{Deserialize, Serialize};

use super::locate::{key_at, line_of, line_of_path, value_at, Key};
use super::types::Scenario;
use super::validate::ScenarioError;

/// A `kind`-tagged table: the kind names the registry entry (strategy, controller,
/// perception pipeline, vehicle model) and the other keys are that entry's parameters.
///
/// Its JSON Schema is open (any parameters); the published scenario schema replaces it
/// by a `oneOf` over the registered kinds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct KindTable {
    /// Registry key, e.g. `reactive_ch5`.
    pub kind: String,
    /// The entry's parameters (validated by the crate that owns the kind).
    #[serde(flatten)]
    #[schemars(with = "std::collections::BTreeMap<String, serde_json::Value>")]
    pub params: toml::Table,
}

impl KindTable {
    /// A table of `kind` with no parameters (every parameter at its default).
    pub fn of(kind: &str) -> Self {
        Self {
            kind: kind.to_string(),
            params: toml::Table::new(),
        }
    }
}

/// What a crate's validator found wrong in its section.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("field `{field}`: {message}")]
pub struct FieldError {
    /// Dotted path relative to the section (`C`, `C1[2]`); empty for the whole table.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// The text a scenario was parsed from, so that crate-owned sections report lines.
/// Never part of comparisons or serialisation.
#[derive(Clone, Default)]
pub struct Source(Option<Arc<(String, String)>>);

impl Source {
    pub(crate) fn new(text: &str, origin: &str) -> Self {
        Self(Some(Arc::new((text.to_string(), origin.to_string()))))
    }
}

impl PartialEq for Source {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.0 {
            Some(s) => write!(f, "Source({})", s.1),
            None => f.write_str("Source(none)"),
        }
    }
}

impl Scenario {
    /// The text and origin this scenario was parsed from; a scenario built in memory
    /// is serialised (origin: its name).
    fn text_and_origin(&self) -> (String, String) {
        match &self.source.0 {
            Some(s) => (s.0.clone(), s.1.clone()),
            None => (
                self.to_toml_string().unwrap_or_default(),
                format!("{} (in memory)", self.name),
            ),
        }
    }

    /// Deserialises the `kind` table at `path` (`[Name("strategy")]`,
    /// `[Name("vehicles"), Index(0), Name("model")]`) into the owning crate's config
    /// type `T` (which should `deny_unknown_fields`; `kind` is not passed to it).
    /// Errors name the field and its line.
    pub fn section<T: DeserializeOwned>(&self, path: &[Key]) -> Result<T, ScenarioError> {
        let (text, origin) = self.text_and_origin();
        let parse_error = |message: String, span: Option<std::ops::Range<usize>>| {
            let base = Key::dotted(path);
            let unknown = message
                .strip_prefix("unknown field `")
                .and_then(|m| m.split('`').next())
                .map(str::to_string);
            let key = unknown.or_else(|| span.as_ref().and_then(|s| key_at(&text, s.start)));
            ScenarioError::Parse {
                origin: origin.clone(),
                line: span
                    .map(|s| line_of(&text, s.start))
                    .or_else(|| line_of_path(&text, path)),
                message: match key {
                    Some(k) => format!("field `{base}.{k}`: {message}"),
                    None => format!("field `{base}`: {message}"),
                },
            }
        };
        let root = toml::de::DeTable::parse(&text)
            .map_err(|e| parse_error(e.message().to_string(), e.span()))?;
        let Some(value) = value_at(root.get_ref(), path) else {
            // An absent table: every parameter at its default.
            return T::deserialize(toml::Value::Table(toml::Table::new()))
                .map_err(|e| parse_error(e.message().to_string(), None));
        };
        if let toml::de::DeValue::String(_) = value.get_ref() {
            // A bare kind (`model = "quadrotor"`): every parameter at its default.
            return T::deserialize(toml::Value::Table(toml::Table::new()))
                .map_err(|e| parse_error(e.message().to_string(), None));
        }
        let mut value = value.clone();
        if let toml::de::DeValue::Table(t) = value.get_mut() {
            t.remove("kind");
        }
        T::deserialize(value.into_deserializer())
            .map_err(|e| parse_error(e.message().to_string(), e.span()))
    }

    /// A crate validator's [`FieldError`] in the section at `path`, as a scenario
    /// error naming the full field and its line.
    pub fn section_error(&self, path: &[Key], e: FieldError) -> ScenarioError {
        let (text, origin) = self.text_and_origin();
        let mut full: Vec<Key> = path.to_vec();
        full.extend(Key::parse_dotted(&e.field));
        ScenarioError::Invalid {
            origin,
            line: line_of_path(&text, &full),
            field: Key::dotted(&full),
            message: e.message,
        }
    }
}

/// Schema settings of scenario tables: JSON Schema draft 2020-12; an `Option` field is
/// an optional key and never `null` (TOML has no null).
fn schema_settings() -> SchemaSettings {
    SchemaSettings::draft2020_12().with_transform(RecursiveTransform(no_null))
}

/// Removes what schemars adds for `Option`: `null` from `type`, the `{"type": "null"}`
/// branch of `anyOf` (a single remaining branch is merged into the schema) and
/// `"default": null`.
fn no_null(schema: &mut Schema) {
    let Some(obj) = schema.as_object_mut() else {
        return;
    };
    if obj.get("default").is_some_and(serde_json::Value::is_null) {
        obj.remove("default");
    }
    if let Some(serde_json::Value::Array(types)) = obj.get_mut("type") {
        types.retain(|t| t != "null");
        if let [only] = types.as_slice() {
            let only = only.clone();
            obj.insert("type".into(), only);
        }
    }
    if let Some(serde_json::Value::Array(any)) = obj.get_mut("anyOf") {
        any.retain(|s| *s != serde_json::json!({ "type": "null" }));
        if any.len() == 1 {
            if let Some(serde_json::Value::Object(only)) = any.pop() {
                obj.remove("anyOf");
                for (k, v) in only {
                    obj.entry(k).or_insert(v);
                }
            }
        }
    }
}

impl Scenario {
    /// The JSON Schema (draft 2020-12) of a scenario file as the scenario layer parses
    /// it: field docs as descriptions, serde's names, defaults and
    /// `deny_unknown_fields` (`additionalProperties: false`); the crate-owned `kind`
    /// tables are left open (`KindTable`).
    pub fn file_schema() -> Schema {
        schema_settings()
            .into_generator()
            .into_root_schema_for::<Scenario>()
    }

    /// The JSON Schema of a crate-owned section of type `T` (what [`Scenario::section`]
    /// deserialises), with the settings of [`Scenario::file_schema`]; a [`KindEntry`]'s
    /// `schema`.
    pub fn section_schema<T: JsonSchema>() -> Schema {
        schema_settings()
            .into_generator()
            .into_root_schema_for::<T>()
    }
}

/// What a registry offers for one kind of a section: its name, a one-line summary,
/// the validation `aviary check` runs and the JSON Schema of its table.
#[derive(Clone, Copy)]
pub struct KindEntry {
    /// The `kind` value.
    pub kind: &'static str,
    /// One line for `aviary check --list` and the schema.
    pub summary: &'static str,
    /// Parses and validates the section of `scenario` at `path`.
    pub check: fn(&Scenario, &[Key]) -> Result<(), ScenarioError>,
    /// The JSON Schema of the kind's parameter table, without `kind` (normally
    /// [`Scenario::section_schema`] of the config type `check` parses).
    pub schema: fn() -> Schema,
}

impl std::fmt::Debug for KindEntry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KindEntry")
            .field("kind", &self.kind)
            .finish()
    }
}

/// Finds the entry for the `kind` of the table at `path` among `entries`, or an error
/// naming `<path>.kind`, its line and the known kinds.
pub fn lookup<'a>(
    scenario: &Scenario,
    path: &[Key],
    table: &KindTable,
    what: &str,
    entries: &'a [KindEntry],
) -> Result<&'a KindEntry, ScenarioError> {
    entries
        .iter()
        .find(|e| e.kind == table.kind)
        .ok_or_else(|| {
            let known: Vec<&str> = entries.iter().map(|e| e.kind).collect();
            scenario.section_error(
                path,
                FieldError::new(
                    "kind",
                    format!(
                        "unknown {what} `{}`; known: {}",
                        table.kind,
                        known.join(", ")
                    ),
                ),
            )
        })
}

/// The standard check of a kind: deserialise `T` from the table at `path` and run its
/// validator.
pub fn check_section<T: DeserializeOwned>(
    scenario: &Scenario,
    path: &[Key],
    validate: impl FnOnce(&T) -> Result<(), FieldError>,
) -> Result<T, ScenarioError> {
    let t: T = scenario.section(path)?;
    validate(&t).map_err(|e| scenario.section_error(path, e))?;
    Ok(t)
}
