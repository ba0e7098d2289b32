//! The published JSON Schema of scenario files: what `aviary schema` prints and
//! `docs/scenario.schema.json` holds, for editors (taplo / Even Better TOML `#:schema`)
//! and other tools.
//!
//! The scenario layer's schema ([`Scenario::file_schema`]: field docs as descriptions,
//! serde's names and defaults, `deny_unknown_fields` as `additionalProperties: false`)
//! leaves the crate-owned `kind` tables open. Here, in the one crate that knows every
//! registry, each of them becomes a `oneOf` over its registered kinds: `kind` equal to
//! that kind's constant plus the kind's own parameter table ([`KindEntry::schema`],
//! closed). So the schema refuses what `aviary check` refuses while parsing (unknown
//! fields, wrong types, unknown kinds and parameters, missing required fields); the
//! range checks (`C > d0`, gains > 0, …) stay with `aviary check`.
//!
//! ```text
//! properties.strategy = { required: [kind], properties.kind.enum: [reactive_ch5, …],
//!                         propertyNames.enum: [every key of some kind],
//!                         oneOf: [ { title: reactive_ch5, kind: const, Ch5Params… }, … ] }
//! ```

use std::collections::BTreeSet;

use aviary_interfaces::scenario::{KindEntry, Scenario};
use serde_json::{json, Map, Value};

/// Every crate-owned `kind` table of a scenario: the JSON pointer of its schema in the
/// file schema, its name in messages, the registry of its kinds (the same registries
/// [`crate::scenario_check::check`] runs), and whether a bare kind string is accepted.
struct Slot {
    pointer: &'static str,
    name: &'static str,
    entries: fn() -> Vec<KindEntry>,
    bare_kind: bool,
}

const SECTIONS: [Slot; 6] = [
    Slot {
        pointer: "/$defs/VehicleConfig/properties/model",
        name: "vehicles.model",
        entries: aviary_sim::models::entries,
        bare_kind: true,
    },
    Slot {
        pointer: "/$defs/VehicleConfig/properties/sensors/items",
        name: "vehicles.sensors",
        entries: || aviary_interfaces::vehicles::sensors::SENSORS.to_vec(),
        bare_kind: false,
    },
    Slot {
        pointer: "/properties/sensing",
        name: "sensing",
        entries: || aviary_sensing::pipelines::PIPELINES.to_vec(),
        bare_kind: false,
    },
    Slot {
        pointer: "/properties/strategy",
        name: "strategy",
        entries: || {
            let mut all = aviary_planning::strategies::STRATEGIES.to_vec();
            all.extend_from_slice(aviary_consensus::laws::LAWS);
            all
        },
        bare_kind: false,
    },
    Slot {
        pointer: "/$defs/SwarmConfig/properties/model",
        name: "swarm.model",
        entries: aviary_sim::models::entries,
        bare_kind: false,
    },
    Slot {
        pointer: "/properties/control",
        name: "control",
        entries: || aviary_control::controllers::CONTROLLERS.to_vec(),
        bare_kind: false,
    },
];

/// Title of the published schema (what editors show for it).
const TITLE: &str = "Aviary scenario";

/// The JSON Schema (draft 2020-12) of a scenario file, every `kind` table closed over
/// its registry.
pub fn scenario_schema() -> Value {
    let mut root = Scenario::file_schema().to_value();
    for slot in &SECTIONS {
        close_kind_table(&mut root, slot, &(slot.entries)());
    }
    prune_defs(&mut root);
    // `$schema`, title and description first, as a reader expects them.
    let mut out = Map::new();
    if let Value::Object(mut rest) = root {
        for key in ["$schema", "title", "description"] {
            if let Some(v) = rest.remove(key) {
                out.insert(key.to_string(), v);
            }
        }
        out.insert("title".into(), json!(TITLE));
        out.extend(rest);
    }
    Value::Object(out)
}

/// Replaces the open schema of the `kind` table at `slot.pointer` by a `oneOf` over
/// `entries`, keeping its description and default (a slot that accepts a bare kind
/// becomes `anyOf` that enum and the table); the definitions the kinds' schemas use
/// move to `root`'s `$defs`.
fn close_kind_table(root: &mut Value, slot: &Slot, entries: &[KindEntry]) {
    let key = slot.name;
    let branches: Vec<Value> = entries.iter().map(|e| kind_branch(root, e)).collect();
    let kinds: Vec<&str> = entries.iter().map(|e| e.kind).collect();
    // Every key some kind knows: a key no kind knows gets an error naming it (a failed
    // `oneOf` only names the table).
    let mut keys: Vec<&str> = Vec::new();
    for b in &branches {
        for k in b["properties"].as_object().into_iter().flat_map(Map::keys) {
            if !keys.contains(&k.as_str()) {
                keys.push(k);
            }
        }
    }
    let mut table = Map::new();
    let old = root.pointer(slot.pointer).cloned().unwrap_or(Value::Null);
    if let Some(d) = old.get("description") {
        table.insert("description".into(), d.clone());
    }
    table.insert("type".into(), json!("object"));
    table.insert(
        "properties".into(),
        json!({ "kind": {
            "description": format!("Selects the `[{key}]` entry; its parameters follow."),
            "enum": kinds,
        }}),
    );
    table.insert("required".into(), json!(["kind"]));
    table.insert("propertyNames".into(), json!({ "enum": keys }));
    table.insert("oneOf".into(), Value::Array(branches));
    let mut closed = Value::Object(table);
    if slot.bare_kind {
        let description = closed.as_object_mut().and_then(|t| t.remove("description"));
        let mut either = Map::new();
        if let Some(d) = description {
            either.insert("description".into(), d);
        }
        if let Some(d) = old.get("default") {
            either.insert("default".into(), d.clone());
        }
        either.insert(
            "anyOf".into(),
            json!([{ "type": "string", "enum": kinds }, closed]),
        );
        closed = Value::Object(either);
    } else if let (Some(d), Some(t)) = (old.get("default"), closed.as_object_mut()) {
        t.insert("default".into(), d.clone());
    }
    if let Some(at) = root.pointer_mut(slot.pointer) {
        *at = closed;
    }
}

/// The schema of one kind's table: `kind` = its constant, then its own parameters.
fn kind_branch(root: &mut Value, entry: &KindEntry) -> Value {
    let mut branch = match (entry.schema)().to_value() {
        Value::Object(o) => o,
        // A boolean schema (`true`: any parameters) constrains through `allOf`.
        other => Map::from_iter([("allOf".to_string(), json!([other]))]),
    };
    branch.remove("$schema");
    let defs = match branch.remove("$defs") {
        Some(Value::Object(d)) => d,
        _ => Map::new(),
    };
    hoist_defs(root, entry.kind, defs, &mut branch);

    let mut properties = Map::new();
    properties.insert(
        "kind".into(),
        json!({ "description": entry.summary, "const": entry.kind }),
    );
    if let Some(Value::Object(p)) = branch.remove("properties") {
        properties.extend(p);
    }
    let mut required = vec![json!("kind")];
    if let Some(Value::Array(r)) = branch.remove("required") {
        required.extend(r);
    }
    let mut out = Map::new();
    out.insert("title".into(), json!(entry.kind));
    out.insert("description".into(), json!(entry.summary));
    branch.remove("title");
    branch.remove("description");
    out.insert("properties".into(), Value::Object(properties));
    out.insert("required".into(), Value::Array(required));
    out.extend(branch);
    Value::Object(out)
}

/// Moves a kind schema's `defs` into `root`'s `$defs`: under the same name when it is
/// free or holds the same definition, else as `<kind>.<name>`, with the kind's `$ref`s
/// (in `branch` and in `defs`) rewritten to match.
fn hoist_defs(
    root: &mut Value,
    kind: &str,
    defs: Map<String, Value>,
    branch: &mut Map<String, Value>,
) {
    if root.get("$defs").is_none_or(|d| !d.is_object()) {
        root["$defs"] = Value::Object(Map::new());
    }
    let root_defs = &mut root["$defs"];
    let renames: Vec<(String, String)> = defs
        .iter()
        .filter(|(name, def)| root_defs.get(name.as_str()).is_some_and(|d| d != *def))
        .map(|(name, _)| (name.clone(), format!("{kind}.{name}")))
        .collect();
    rewrite_refs_in(branch, &renames);
    for (name, mut def) in defs {
        rewrite_refs(&mut def, &renames);
        let target = renames
            .iter()
            .find(|(from, _)| *from == name)
            .map_or(name, |(_, to)| to.clone());
        root_defs[target] = def;
    }
}

/// Rewrites every `"$ref": "#/$defs/<from>"` in `value` to `#/$defs/<to>`.
fn rewrite_refs(value: &mut Value, renames: &[(String, String)]) {
    match value {
        Value::Object(o) => rewrite_refs_in(o, renames),
        Value::Array(a) => a.iter_mut().for_each(|v| rewrite_refs(v, renames)),
        _ => {}
    }
}

/// [`rewrite_refs`] of an object schema.
fn rewrite_refs_in(object: &mut Map<String, Value>, renames: &[(String, String)]) {
    for (k, v) in object.iter_mut() {
        if k != "$ref" {
            rewrite_refs(v, renames);
            continue;
        }
        let renamed = v.as_str().and_then(|r| {
            renames
                .iter()
                .find(|(from, _)| r == format!("#/$defs/{from}"))
                .map(|(_, to)| format!("#/$defs/{to}"))
        });
        if let Some(to) = renamed {
            *v = Value::String(to);
        }
    }
}

/// Removes the `$defs` no longer referenced (the open `KindTable`), until none is left.
fn prune_defs(root: &mut Value) {
    loop {
        let mut used = BTreeSet::new();
        collect_refs(root, &mut used);
        let Some(Value::Object(defs)) = root.get_mut("$defs") else {
            return;
        };
        let before = defs.len();
        defs.retain(|name, _| used.contains(&format!("#/$defs/{name}")));
        if defs.len() == before {
            return;
        }
    }
}

/// Every `$ref` string in `value`.
fn collect_refs(value: &Value, out: &mut BTreeSet<String>) {
    match value {
        Value::Object(o) => {
            for (k, v) in o {
                match (k.as_str(), v) {
                    ("$ref", Value::String(r)) => {
                        out.insert(r.clone());
                    }
                    _ => collect_refs(v, out),
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|v| collect_refs(v, out)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use aviary_control::controllers::SmcGains;
    use aviary_interfaces::scenario::{CameraConfig, LockstepConfig, Rates};
    use aviary_planning::Ch5Params;
    use serde::de::DeserializeOwned;

    use super::*;
    use crate::scenario_check;

    /// The committed artefact, relative to the repository root.
    const PUBLISHED: &str = "docs/scenario.schema.json";

    fn repo(path: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(path)
    }

    fn read(path: &Path) -> String {
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// A scenario file as the JSON document the schema describes.
    fn toml_to_json(text: &str, origin: &str) -> Value {
        let table: toml::Table = toml::from_str(text).unwrap_or_else(|e| panic!("{origin}: {e}"));
        serde_json::to_value(table).unwrap_or_else(|e| panic!("{origin}: {e}"))
    }

    fn shipped() -> Vec<PathBuf> {
        let dir = repo("sim/scenarios");
        let mut out: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        out.sort();
        out
    }

    /// Validators of the schema: by its `$schema` (draft 2020-12), and as draft 07 (what
    /// older editor TOML servers such as taplo's run), which must give the same verdicts.
    fn validators() -> [(&'static str, jsonschema::Validator); 2] {
        let schema = scenario_schema();
        let built = |r: Result<jsonschema::Validator, _>| r.unwrap_or_else(|e| panic!("{e}"));
        [
            ("2020-12", built(jsonschema::validator_for(&schema))),
            ("draft 07", built(jsonschema::draft7::new(&schema))),
        ]
    }

    /// The schema's complaints about `doc`, one line each.
    fn errors(v: &jsonschema::Validator, doc: &Value) -> Vec<String> {
        v.iter_errors(doc)
            .map(|e| format!("{}: {e}", e.instance_path()))
            .collect()
    }

    #[test]
    fn published_schema_is_up_to_date() {
        let regenerate = format!(
            "regenerate it from the repository root with\n    \
             cargo run -p aviary-supervisor --bin aviary -- schema > {PUBLISHED}"
        );
        let path = repo(PUBLISHED);
        let published: Value = std::fs::read_to_string(&path)
            .map_err(|e| e.to_string())
            .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
            .unwrap_or_else(|e| panic!("{PUBLISHED}: {e}; {regenerate}"));
        assert!(
            published == scenario_schema(),
            "{PUBLISHED} is out of date with the scenario types and registries; {regenerate}"
        );
    }

    #[test]
    fn schema_is_valid_draft_2020_12() {
        let schema = scenario_schema();
        assert_eq!(
            schema["$schema"],
            json!("https://json-schema.org/draft/2020-12/schema")
        );
        if let Err(e) = jsonschema::meta::validate(&schema) {
            panic!("not a valid JSON Schema: {e} at {}", e.instance_path());
        }
    }

    #[test]
    fn every_kind_is_a_closed_branch_requiring_its_constant() {
        let schema = scenario_schema();
        for slot in &SECTIONS {
            let (key, entries) = (slot.name, (slot.entries)());
            let at = schema.pointer(slot.pointer).cloned().unwrap_or_default();
            let table = if slot.bare_kind {
                at["anyOf"][1].clone()
            } else {
                at
            };
            let table = &table;
            let kinds: Vec<Value> = entries.iter().map(|e| json!(e.kind)).collect();
            assert_eq!(table["properties"]["kind"]["enum"], Value::Array(kinds));
            let branches = table["oneOf"].as_array().cloned().unwrap_or_default();
            assert_eq!(branches.len(), entries.len(), "{key}");
            let known = table["propertyNames"]["enum"].as_array().cloned();
            let known = known.unwrap_or_default();
            for (b, e) in branches.iter().zip(&entries) {
                assert_eq!(b["properties"]["kind"]["const"], json!(e.kind));
                assert_eq!(b["required"][0], json!("kind"));
                assert_eq!(b["additionalProperties"], json!(false), "{}", e.kind);
                let params = b["properties"].as_object().cloned().unwrap_or_default();
                for k in params.keys() {
                    assert!(known.contains(&json!(k)), "{}: `{k}` not known", e.kind);
                }
            }
        }
        // Every `$ref` resolves, and the open `KindTable` is gone.
        let mut refs = BTreeSet::new();
        collect_refs(&schema, &mut refs);
        for r in &refs {
            let pointer = r.trim_start_matches('#');
            assert!(schema.pointer(pointer).is_some(), "dangling {r}");
        }
        assert!(schema.pointer("/$defs/KindTable").is_none());
    }

    #[test]
    fn every_shipped_scenario_validates() {
        let files = shipped();
        assert!(files.len() >= 7, "{files:?}");
        for (draft, v) in validators() {
            for path in &files {
                let origin = path.display().to_string();
                let doc = toml_to_json(&read(path), &origin);
                let errs = errors(&v, &doc);
                assert!(errs.is_empty(), "{draft}: {origin}:\n{}", errs.join("\n"));
            }
        }
    }

    /// `default.toml` with the value at JSON pointer `at` (`/strategy/V_bar`) set, or
    /// removed for `None`.
    fn edited(at: &str, value: Option<Value>) -> Value {
        let path = repo("sim/scenarios/default.toml");
        let mut doc = toml_to_json(&read(&path), "default.toml");
        let (table, key) = at.rsplit_once('/').unwrap_or(("", at));
        let Some(Value::Object(table)) = doc.pointer_mut(table) else {
            panic!("default.toml has no table at {at}")
        };
        match value {
            Some(v) => table.insert(key.to_string(), v),
            None => table.remove(key),
        };
        doc
    }

    #[test]
    fn what_the_schema_refuses_check_refuses() {
        let mut cases: Vec<(String, Value)> = [
            "unknown_field.toml",
            "wrong_type.toml",
            "unknown_strategy.toml",
            "missing_success.toml",
            "missing_goal_tolerance.toml",
        ]
        .iter()
        .map(|f| {
            let path = repo(&format!("tests/data/{f}"));
            (f.to_string(), toml_to_json(&read(&path), f))
        })
        .collect();
        let edits: [(&str, &str, Option<Value>); 10] = [
            (
                "unknown strategy parameter",
                "/strategy/V_max",
                Some(json!(1.0)),
            ),
            (
                "strategy parameter of a wrong type",
                "/strategy/V_bar",
                Some(json!("x")),
            ),
            (
                "unknown distance source",
                "/strategy/distance_source",
                Some(json!("lidar")),
            ),
            (
                "yaw_deg not a number",
                "/strategy/yaw_deg",
                Some(json!("north")),
            ),
            ("strategy without kind", "/strategy/kind", None),
            ("unknown controller", "/control/kind", Some(json!("pid"))),
            (
                "unknown control parameter",
                "/control/C3",
                Some(json!([1.0, 1.0, 1.0])),
            ),
            ("gain vector of two", "/control/C1", Some(json!([1.0, 1.0]))),
            (
                "unknown obstacle field",
                "/world/obstacles/0/mass",
                Some(json!(1.0)),
            ),
            (
                "unknown obstacle type",
                "/world/obstacles/0/type",
                Some(json!("torus")),
            ),
        ];
        for (what, at, value) in edits {
            cases.push((what.to_string(), edited(at, value)));
        }
        for (what, doc) in cases {
            for (draft, v) in validators() {
                assert!(!v.is_valid(&doc), "{draft}: the schema accepts: {what}");
            }
            let text = toml::to_string(&doc).unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(
                scenario_check::parse(&text, &what).is_err(),
                "check accepts what the schema refuses: {what}"
            );
        }
    }

    #[test]
    fn a_kind_table_of_defaults_validates() {
        for (draft, v) in validators() {
            for slot in &SECTIONS {
                // In the default scenario: the top-level tables, vehicle 0's model and
                // a one-sensor list.
                let (at, wrap) = match slot.name {
                    "vehicles.model" => ("/vehicles/0/model".to_string(), false),
                    "vehicles.sensors" => ("/vehicles/0/sensors".to_string(), true),
                    name => (format!("/{name}"), false),
                };
                let key = slot.name;
                for e in (slot.entries)() {
                    let table = json!({ "kind": e.kind });
                    let value = if wrap { json!([table]) } else { table };
                    // A swarm's model sits in a whole `[swarm]` table.
                    let (at, value) = if key == "swarm.model" {
                        let swarm = json!({
                            "count": 2, "start_min": [0.0, 0.0, 0.0],
                            "start_max": [9.0, 9.0, 9.0], "goal": [20.0, 0.0, 0.0],
                            "goal_radius": 5.0, "model": value,
                        });
                        ("/swarm".to_string(), swarm)
                    } else {
                        (at.clone(), value)
                    };
                    let doc = edited(&at, Some(value));
                    let errs = errors(&v, &doc);
                    let table = format!("{draft}: [{key}] kind = {}", e.kind);
                    assert!(errs.is_empty(), "{table}: {}", errs.join("; "));
                }
            }
        }
    }

    /// The `default` of every property of `schema` (an object schema).
    fn defaults(schema: &Value) -> Value {
        let props = schema["properties"]
            .as_object()
            .cloned()
            .unwrap_or_default();
        Value::Object(
            props
                .into_iter()
                .filter_map(|(k, p)| p.get("default").map(|d| (k, d.clone())))
                .collect(),
        )
    }

    fn assert_defaults_are<T: DeserializeOwned + Default + PartialEq + std::fmt::Debug>(
        what: &str,
        schema: &Value,
    ) {
        let d = defaults(schema);
        assert!(
            d.as_object().is_some_and(|o| !o.is_empty()),
            "{what}: no defaults"
        );
        let parsed: T = serde_json::from_value(d.clone()).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(parsed, T::default(), "{what}: {d}");
    }

    #[test]
    fn the_schema_defaults_are_the_parser_defaults() {
        let schema = scenario_schema();
        let branch = |key: &str, kind: &str| {
            schema["properties"][key]["oneOf"]
                .as_array()
                .and_then(|b| b.iter().find(|b| b["title"] == json!(kind)))
                .cloned()
                .unwrap_or_else(|| panic!("no branch {key}.{kind}"))
        };
        let strategy = branch("strategy", aviary_planning::strategies::REACTIVE_CH5);
        let mut params = strategy.clone();
        if let Some(p) = params["properties"].as_object_mut() {
            p.remove("kind");
        }
        assert_defaults_are::<Ch5Params>("reactive_ch5", &params);
        let mut gains = branch("control", aviary_control::controllers::SMC_FLATNESS);
        if let Some(p) = gains["properties"].as_object_mut() {
            p.remove("kind");
        }
        assert_defaults_are::<SmcGains>("smc_flatness", &gains);
        assert_defaults_are::<Rates>("Rates", &schema["$defs"]["Rates"]);
        assert_defaults_are::<LockstepConfig>("LockstepConfig", &schema["$defs"]["LockstepConfig"]);
        assert_defaults_are::<CameraConfig>("CameraConfig", &schema["$defs"]["CameraConfig"]);
    }

    #[test]
    fn clashing_definitions_of_a_kind_are_renamed() {
        let mut root = json!({
            "properties": {
                "strategy": { "$ref": "#/$defs/KindTable" },
                "other": { "$ref": "#/$defs/Mode" },
            },
            "$defs": { "KindTable": {}, "Mode": { "const": "root" } },
        });
        let entry = KindEntry {
            kind: "k",
            summary: "test kind",
            check: |_, _| Ok(()),
            schema: || {
                schemars::json_schema!({
                    "type": "object",
                    "properties": { "mode": { "$ref": "#/$defs/Mode" } },
                    "additionalProperties": false,
                    "$defs": { "Mode": { "const": "kind" } },
                })
            },
        };
        let slot = Slot {
            pointer: "/properties/strategy",
            name: "strategy",
            entries: Vec::new,
            bare_kind: false,
        };
        close_kind_table(&mut root, &slot, &[entry]);
        prune_defs(&mut root);
        assert_eq!(root["$defs"]["Mode"], json!({ "const": "root" }));
        assert_eq!(root["$defs"]["k.Mode"], json!({ "const": "kind" }));
        let mode = &root["properties"]["strategy"]["oneOf"][0]["properties"]["mode"];
        assert_eq!(mode["$ref"], json!("#/$defs/k.Mode"));
        // The open table is no longer referenced.
        assert!(root["$defs"].get("KindTable").is_none());
    }
}
