//! Decoding raw message bytes field by field from a [`MessageSchema`] — what `aviary
//! topic echo` prints and what diffs of recorded messages compare. Nothing here knows a
//! concrete message type: adding a message needs no change.

use crate::schema::{FieldType, MessageSchema, Primitive};

/// One leaf value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scalar {
    U(u64),
    I(i64),
    F(f64),
}

impl Scalar {
    /// The value as f64 (for tolerances).
    pub fn as_f64(self) -> f64 {
        match self {
            Scalar::U(u) => u as f64,
            Scalar::I(i) => i as f64,
            Scalar::F(f) => f,
        }
    }
}

impl std::fmt::Display for Scalar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Scalar::U(u) => write!(f, "{u}"),
            Scalar::I(i) => write!(f, "{i}"),
            Scalar::F(x) => write!(f, "{x}"),
        }
    }
}

/// Bytes shorter than the schema says.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{type_name}: {len} bytes, the schema needs {size}")]
pub struct DecodeError {
    pub type_name: &'static str,
    pub len: usize,
    pub size: usize,
}

fn read<const N: usize>(b: &[u8], at: usize) -> [u8; N] {
    let mut out = [0u8; N];
    out.copy_from_slice(&b[at..at + N]);
    out
}

fn scalar(p: Primitive, b: &[u8], at: usize) -> Scalar {
    match p {
        Primitive::U8 => Scalar::U(u64::from(b[at])),
        Primitive::U32 => Scalar::U(u64::from(u32::from_ne_bytes(read(b, at)))),
        Primitive::U64 => Scalar::U(u64::from_ne_bytes(read(b, at))),
        Primitive::I32 => Scalar::I(i64::from(i32::from_ne_bytes(read(b, at)))),
        Primitive::I64 => Scalar::I(i64::from_ne_bytes(read(b, at))),
        Primitive::F32 => Scalar::F(f64::from(f32::from_ne_bytes(read(b, at)))),
        Primitive::F64 => Scalar::F(f64::from_ne_bytes(read(b, at))),
        // `Primitive` is non-exhaustive for other crates only.
    }
}

fn element_size(ty: &FieldType) -> usize {
    match ty {
        FieldType::Primitive(p) => p.size(),
        FieldType::Array(inner, n) => element_size(inner) * n,
        FieldType::Message(s) => s().size,
    }
}

fn check(schema: &MessageSchema, bytes: &[u8]) -> Result<(), DecodeError> {
    if bytes.len() < schema.size {
        Err(DecodeError {
            type_name: schema.type_name,
            len: bytes.len(),
            size: schema.size,
        })
    } else {
        Ok(())
    }
}

/// Every leaf field as `(path, value)`, e.g. `("header.frame", U(120))`,
/// `("position[2]", F(1.5))`, in layout order.
pub fn leaf_fields(
    schema: &MessageSchema,
    bytes: &[u8],
) -> Result<Vec<(String, Scalar)>, DecodeError> {
    check(schema, bytes)?;
    let mut out = Vec::new();
    fn walk(ty: &FieldType, b: &[u8], at: usize, path: String, out: &mut Vec<(String, Scalar)>) {
        match ty {
            FieldType::Primitive(p) => out.push((path, scalar(*p, b, at))),
            FieldType::Array(inner, n) => {
                let step = element_size(inner);
                for i in 0..*n {
                    walk(inner, b, at + i * step, format!("{path}[{i}]"), out);
                }
            }
            FieldType::Message(s) => {
                for f in &s().fields {
                    walk(&f.ty, b, at + f.offset, format!("{path}.{}", f.name), out);
                }
            }
        }
    }
    for f in &schema.fields {
        walk(&f.ty, bytes, f.offset, f.name.to_string(), &mut out);
    }
    Ok(out)
}

/// The message as a JSON object (nested messages as objects, arrays as arrays, `u8`
/// arrays holding UTF-8 text — event texts — as strings).
pub fn to_json(schema: &MessageSchema, bytes: &[u8]) -> Result<serde_json::Value, DecodeError> {
    check(schema, bytes)?;
    fn value(ty: &FieldType, b: &[u8], at: usize) -> serde_json::Value {
        use serde_json::Value;
        match ty {
            FieldType::Primitive(p) => match scalar(*p, b, at) {
                Scalar::U(u) => Value::from(u),
                Scalar::I(i) => Value::from(i),
                Scalar::F(f) => serde_json::Number::from_f64(f)
                    .map(Value::Number)
                    .unwrap_or_else(|| Value::String(f.to_string())),
            },
            FieldType::Array(inner, n) => {
                if matches!(**inner, FieldType::Primitive(Primitive::U8)) {
                    let raw = &b[at..at + n];
                    let end = raw.iter().position(|c| *c == 0).unwrap_or(*n);
                    if let Ok(text) = std::str::from_utf8(&raw[..end]) {
                        if raw[end..].iter().all(|c| *c == 0) {
                            return Value::String(text.to_string());
                        }
                    }
                }
                let step = element_size(inner);
                Value::Array((0..*n).map(|i| value(inner, b, at + i * step)).collect())
            }
            FieldType::Message(s) => object(s(), b, at),
        }
    }
    fn object(s: &MessageSchema, b: &[u8], at: usize) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        for f in &s.fields {
            map.insert(f.name.to_string(), value(&f.ty, b, at + f.offset));
        }
        serde_json::Value::Object(map)
    }
    Ok(object(schema, bytes, 0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{Event, Header, State};
    use crate::schema::Schema;
    use crate::zero_copy::as_bytes;

    #[test]
    fn leaves_follow_the_layout() {
        let mut s = State {
            header: Header::new(3, 120, 120_000_000, 0),
            ..Default::default()
        };
        s.position = [1.0, -2.0, 1.5];
        let leaves = leaf_fields(State::schema(), as_bytes(&s)).expect("decodes");
        let get = |p: &str| leaves.iter().find(|(k, _)| k == p).map(|(_, v)| *v);
        assert_eq!(get("header.frame"), Some(Scalar::U(120)));
        assert_eq!(get("header.vehicle"), Some(Scalar::U(3)));
        assert_eq!(get("position[2]"), Some(Scalar::F(1.5)));
        // Every byte of the struct is covered exactly once by the leaves.
        let total: usize = State::schema()
            .fields
            .iter()
            .map(|f| element_size(&f.ty))
            .sum();
        assert_eq!(total, State::schema().size);
    }

    #[test]
    fn json_shows_event_text_as_a_string() {
        let e = Event::new(
            Header::new(0, 5, 5_000_000, 0),
            2,
            7,
            0.5,
            "geofence",
            "left the box",
        );
        let j = to_json(Event::schema(), as_bytes(&e)).expect("decodes");
        assert_eq!(j["source"], "geofence");
        assert_eq!(j["text"], "left the box");
        assert_eq!(j["header"]["frame"], 5);
    }

    #[test]
    fn short_input_is_an_error_naming_the_type() {
        let err = leaf_fields(State::schema(), &[0u8; 8]).expect_err("too short");
        assert!(err.to_string().contains("aviary::State"), "{err}");
    }
}
