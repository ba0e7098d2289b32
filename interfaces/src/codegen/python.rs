//! The Python module `aviary_msgs.py`: one `ctypes.Structure` per message, generated
//! from its schema, for the iceoryx2 Python binding (which takes the iceoryx2 type name
//! from a class's `type_name()` and the size and alignment from `ctypes`), plus the
//! protocol constants and the naming helpers a Python client needs.
//!
//! Every message is `#[repr(C)]` and padding-free, so the natural `ctypes` layout of its
//! fields in declaration order is the Rust layout; no `_pack_` is needed (it would lower
//! the alignment iceoryx2 sees). The module checks this at import (`_check_layouts`).

use std::fmt::Write as _;

use super::{one_paragraph, ordered_schemas, slice_topics};
use crate::msgs::{
    event_kind, frame_id, BEACON_AT_GOAL, BEACON_NEAR_OBSTACLE, CLOCK_FINAL, EVENT_SOURCE_LEN,
    EVENT_TEXT_LEN, MAX_OBSTACLES, MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT, NO_PROXIMITY,
    OBSTACLES_HEADING_INTERSECTS, RUN_LEVEL, STATUS_COLLIDING, STATUS_GOAL_REACHED,
};
use crate::schema::{FieldType, MessageSchema, Primitive};

/// File name of the generated module (import it as `aviary_msgs`).
pub const PYTHON_MODULE_FILE: &str = "aviary_msgs.py";

/// Width that generated docstrings are wrapped at.
const WRAP: usize = 88;

/// A protocol constant, named and valued by the Rust constant itself.
struct Constant {
    name: &'static str,
    value: String,
    doc: &'static str,
}

/// `constant!(path::NAME, "doc")`: the Python name is the Rust name, the value the Rust
/// value, so neither is typed twice.
macro_rules! constant {
    ($module:ident :: $name:ident, $doc:literal) => {
        Constant {
            name: stringify!($name),
            value: $module::$name.to_string(),
            doc: $doc,
        }
    };
    ($name:ident, $doc:literal) => {
        Constant {
            name: stringify!($name),
            value: $name.to_string(),
            doc: $doc,
        }
    };
}

/// Module-level constants.
fn constants() -> Vec<Constant> {
    vec![
        constant!(
            CLOCK_FINAL,
            "`Clock.flags` bit: the run's final frame; every process finishes and exits."
        ),
        constant!(
            RUN_LEVEL,
            "`Header.vehicle` of run-level messages (clock, run events, acks)."
        ),
        constant!(
            MODE_PURE_PURSUIT,
            "`TrajectoryReference.mode`: M1, pure pursuit."
        ),
        constant!(
            MODE_OBSTACLE_AVOIDANCE,
            "`TrajectoryReference.mode`: M2, obstacle avoidance."
        ),
        constant!(
            STATUS_COLLIDING,
            "`State.status` bit: the vehicle touches an obstacle now."
        ),
        constant!(
            STATUS_GOAL_REACHED,
            "`State.status` bit: the vehicle has reached its goal."
        ),
        Constant {
            name: "NO_PROXIMITY",
            // `f64::INFINITY` (the Rust value's text, `inf`, is not Python).
            value: if NO_PROXIMITY.is_infinite() {
                "float('inf')".to_string()
            } else {
                NO_PROXIMITY.to_string()
            },
            doc: "`AgentState.proximity_distance` when no obstacle is within the proximity range.",
        },
        constant!(
            BEACON_AT_GOAL,
            "`Beacon.flags` bit: the agent has reached its goal region."
        ),
        constant!(
            BEACON_NEAR_OBSTACLE,
            "`Beacon.flags` bit: the agent senses an obstacle within its critical range."
        ),
        constant!(
            MAX_OBSTACLES,
            "Capacity of `Obstacles.ellipsoids` (the first `Obstacles.count` are valid)."
        ),
        constant!(
            OBSTACLES_HEADING_INTERSECTS,
            "`Obstacles.flags` bit: the heading ray meets the nearest fitted ellipsoid (Γ = 1)."
        ),
        constant!(EVENT_SOURCE_LEN, "Capacity of `Event.source` [bytes]."),
        constant!(EVENT_TEXT_LEN, "Capacity of `Event.text` [bytes]."),
    ]
}

/// Constants grouped like their Rust module (`event_kind::FAULT` → `event_kind.FAULT`).
fn namespaces() -> Vec<(&'static str, &'static str, Vec<Constant>)> {
    vec![
        (
            "event_kind",
            "Kinds of `Event` (`Event.kind`).",
            vec![
                constant!(
                    event_kind::MODE_SWITCH,
                    "Planner mode switch; `code` = new mode, `value` = old mode."
                ),
                constant!(
                    event_kind::GOAL_REACHED,
                    "Vehicle reached its goal; `value` = sim time [s]."
                ),
                constant!(
                    event_kind::COLLISION,
                    "Start of a contact with an obstacle; `value` = clearance [m]."
                ),
                constant!(
                    event_kind::FAULT,
                    "A late or dead process, a rejected message; `source` names it."
                ),
                constant!(event_kind::INFO, "Informational."),
                constant!(
                    event_kind::GEOFENCE,
                    "A vehicle left (`code` 1) or re-entered (`code` 0) a geofence; `value` = \
                     distance outside the fence [m]."
                ),
            ],
        ),
        (
            "frame_id",
            "Coordinate frames (`Header.frame_id`).",
            vec![
                constant!(frame_id::WORLD, "World frame, ENU, z up."),
                constant!(
                    frame_id::BODY,
                    "Vehicle body frame (x forward, y left, z up)."
                ),
                constant!(
                    frame_id::SENSOR,
                    "Sensor frame (x forward along the optical axis, y left, z up)."
                ),
            ],
        ),
    ]
}

/// Naming helpers, mirroring `topics::Topic::new`, `RunName::shm_prefix` and
/// `RunName::root_path` (the codegen tests compare them with the Rust values).
const HELPERS: &str = r#"
def topic(run: str, rel: str) -> str:
    """iceoryx2 service name of topic `rel` (e.g. `v0/state`, `clock`) of run `run`."""
    return f"aviary/{run}/{rel}"


def shm_prefix(run: str) -> str:
    """iceoryx2 global prefix of run `run` (`config.global_cfg.prefix`)."""
    return f"aviary_{run}."


def root_path(run: str) -> str:
    """iceoryx2 root path of run `run` (`config.global_cfg.root_path`)."""
    return f"/tmp/aviary/{run}/"


def text(buf) -> str:
    """A NUL-padded UTF-8 byte array field (`Event.source`, `Event.text`) as `str`."""
    raw = bytes(buf)
    end = raw.find(b"\0")
    return (raw if end < 0 else raw[:end]).decode("utf-8", errors="replace")
"#;

/// Checks run at import: `ctypes` must lay every class out exactly as Rust does.
const LAYOUT_CHECK: &str = r#"
def _check_layouts() -> None:
    """Raises ImportError when ctypes lays a class out differently from Rust."""
    for cls in MESSAGES:
        problems = []
        if ctypes.sizeof(cls) != cls.SIZE:
            problems.append(f"sizeof {ctypes.sizeof(cls)} != {cls.SIZE}")
        if ctypes.alignment(cls) != cls.ALIGN:
            problems.append(f"alignment {ctypes.alignment(cls)} != {cls.ALIGN}")
        for name, offset in cls.OFFSETS.items():
            if getattr(cls, name).offset != offset:
                problems.append(f"{name} at {getattr(cls, name).offset} != {offset}")
        if problems:
            raise ImportError(f"aviary_msgs.{cls.__name__}: " + "; ".join(problems))


_check_layouts()
"#;

/// The complete `aviary_msgs.py` (importable as is).
pub fn python_module() -> String {
    let schemas = ordered_schemas();
    let mut out = String::new();
    out.push_str("# generated by `aviary interfaces --python`; do not edit\n");
    out.push_str(
        "\"\"\"Aviary messages as ctypes structures for the iceoryx2 Python binding.\n\n\
         Each class has the exact iceoryx2 type name (`type_name()`), size and field offsets\n\
         of the Rust message, so `node.service_builder(name).publish_subscribe(State)`\n\
         opens the services the Rust processes create. Point clouds are\n\
         `iox2.Slice[CLOUD_ELEMENT]` with user header `CLOUD_USER_HEADER`.\n\"\"\"\n\n",
    );
    out.push_str("import ctypes\n\n");

    for c in constants() {
        comment(&mut out, "", c.doc);
        let _ = writeln!(out, "{} = {}", c.name, c.value);
    }
    for (name, doc, consts) in namespaces() {
        let _ = writeln!(
            out,
            "\n\nclass {name}:  # noqa: N801 (mirrors the Rust module)"
        );
        let _ = writeln!(out, "    {}\n", docstring(doc, "    "));
        for c in consts {
            comment(&mut out, "    ", c.doc);
            let _ = writeln!(out, "    {} = {}", c.name, c.value);
        }
    }
    out.push('\n');
    out.push_str(HELPERS);

    for s in &schemas {
        class(&mut out, s);
    }

    out.push_str("\n\n# Slice topics: payload iox2.Slice[element], user header.\n");
    for t in slice_topics() {
        let upper = t.name.to_uppercase();
        comment(&mut out, "", t.doc);
        let _ = writeln!(out, "{upper}_ELEMENT = {}", t.element.short_name());
        let _ = writeln!(out, "{upper}_USER_HEADER = {}", t.user_header.short_name());
        let _ = writeln!(
            out,
            "#: Topic of the {} slice relative to `aviary/<run>/`.",
            t.name
        );
        let _ = writeln!(out, "{upper}_TOPIC = {}", py_string(t.topic));
    }

    out.push_str("\n#: Every message class.\nMESSAGES = (\n");
    for s in &schemas {
        let _ = writeln!(out, "    {},", s.short_name());
    }
    out.push_str(")\n#: Message classes by iceoryx2 type name.\n");
    out.push_str("BY_TYPE_NAME = {cls.TYPE_NAME: cls for cls in MESSAGES}\n\n");
    out.push_str(LAYOUT_CHECK);
    out
}

/// One `ctypes.Structure` subclass.
fn class(out: &mut String, s: &MessageSchema) {
    let name = s.short_name();
    let _ = writeln!(out, "\n\nclass {name}(ctypes.Structure):");

    let mut doc = one_paragraph(s.doc);
    doc.push_str("\n\nFields:\n");
    for f in &s.fields {
        let unit = if f.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", f.unit)
        };
        let fdoc = one_paragraph(f.doc);
        let sep = if fdoc.is_empty() { "" } else { ": " };
        let _ = writeln!(
            doc,
            "    {} ({}){unit}{sep}{fdoc}",
            f.name,
            f.ty.ros2_name()
        );
    }
    let _ = writeln!(out, "    {}\n", docstring(doc.trim_end(), "    "));

    out.push_str("    _fields_ = [\n");
    for f in &s.fields {
        let _ = writeln!(out, "        ({}, {}),", py_string(f.name), ctype(&f.ty));
    }
    out.push_str("    ]\n\n");

    let _ = writeln!(out, "    #: iceoryx2 type name (Rust `#[type_name]`).");
    let _ = writeln!(out, "    TYPE_NAME = {}", py_string(s.type_name));
    let _ = writeln!(out, "    #: Size [bytes] of the Rust type.");
    let _ = writeln!(out, "    SIZE = {}", s.size);
    let _ = writeln!(out, "    #: Alignment [bytes] of the Rust type.");
    let _ = writeln!(out, "    ALIGN = {}", s.align);
    let _ = writeln!(
        out,
        "    #: Rust `MessageSchema::layout_hash()` (FNV-1a 64)."
    );
    let _ = writeln!(out, "    LAYOUT_HASH = 0x{:016X}", s.layout_hash());
    let _ = writeln!(out, "    #: Field offsets [bytes] of the Rust type.");
    let _ = writeln!(
        out,
        "    OFFSETS = {}",
        py_dict(s.fields.iter().map(|f| (f.name, f.offset.to_string())))
    );
    let _ = writeln!(out, "    #: Field units (empty: dimensionless or enum).");
    let _ = writeln!(
        out,
        "    UNITS = {}",
        py_dict(s.fields.iter().map(|f| (f.name, py_string(f.unit))))
    );
    out.push_str("\n    @staticmethod\n    def type_name() -> str:\n");
    out.push_str("        \"\"\"The iceoryx2 type name the Python binding registers.\"\"\"\n");
    let _ = writeln!(out, "        return {}", py_string(s.type_name));
}

/// A `#:` documentation comment, wrapped at [`WRAP`] columns.
fn comment(out: &mut String, indent: &str, text: &str) {
    for line in wrap(text, WRAP.saturating_sub(indent.len() + 3)) {
        let _ = writeln!(out, "{indent}#: {line}");
    }
}

/// The `ctypes` expression of a field type.
fn ctype(ty: &FieldType) -> String {
    match ty {
        FieldType::Primitive(p) => format!("ctypes.{}", ctype_primitive(*p)),
        FieldType::Array(inner, n) => format!("({} * {n})", ctype(inner)),
        FieldType::Message(schema) => schema().short_name().to_string(),
    }
}

fn ctype_primitive(p: Primitive) -> &'static str {
    match p {
        Primitive::U8 => "c_uint8",
        Primitive::U32 => "c_uint32",
        Primitive::U64 => "c_uint64",
        Primitive::I32 => "c_int32",
        Primitive::I64 => "c_int64",
        Primitive::F32 => "c_float",
        Primitive::F64 => "c_double",
    }
}

/// `{"a": v, ...}` from name/value-expression pairs: on one line when it fits a class
/// attribute line (`    NAME = `, [`WRAP`] columns), else one entry per line.
fn py_dict<'a>(items: impl Iterator<Item = (&'a str, String)>) -> String {
    let entries: Vec<String> = items
        .map(|(k, v)| format!("{}: {v}", py_string(k)))
        .collect();
    let one_line = format!("{{{}}}", entries.join(", "));
    if one_line.chars().count() + "    OFFSETS = ".len() <= WRAP {
        return one_line;
    }
    let mut out = String::from("{\n");
    for e in &entries {
        let _ = writeln!(out, "        {e},");
    }
    out.push_str("    }");
    out
}

/// A Python string literal (double quoted, escaped).
fn py_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A triple-quoted docstring: each line of `text` wrapped at [`WRAP`] columns (indented
/// lines, the field list, with a hanging indent), lines after the first indented by
/// `indent`.
fn docstring(text: &str, indent: &str) -> String {
    let escaped = text.replace('\\', "\\\\").replace('"', "\\\"");
    let mut lines: Vec<String> = Vec::new();
    for line in escaped.lines() {
        let body = line.trim_start();
        let lead = line.len() - body.len();
        let width = WRAP.saturating_sub(indent.len() + lead + 3);
        for (i, wrapped) in wrap(body, width).into_iter().enumerate() {
            // Hanging indent for continued field lines.
            let pad = if i > 0 && lead > 0 { lead + 4 } else { lead };
            lines.push(format!("{}{wrapped}", " ".repeat(pad)));
        }
        if body.is_empty() {
            lines.push(String::new());
        }
    }
    let mut out = String::from("\"\"\"");
    for (i, line) in lines.iter().enumerate() {
        if i > 0 {
            out.push('\n');
            if !line.is_empty() {
                out.push_str(indent);
            }
        }
        out.push_str(line);
    }
    if lines.len() > 1 {
        out.push('\n');
        out.push_str(indent);
    }
    out.push_str("\"\"\"");
    out
}

/// Greedy word wrap.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}
