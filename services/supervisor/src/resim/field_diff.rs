//! Field-by-field comparison of two messages of one type, decoded from the message
//! schema (`MessageSchema.fields`: names, offsets, types) down to every leaf by the
//! shared [`leaf_fields`] decoder.

use std::fmt;

use aviary_interfaces::decode::{leaf_fields, Scalar};
use aviary_interfaces::schema::{FieldSchema, FieldType, MessageSchema, Primitive};

/// The value of one leaf field.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FieldValue {
    Unsigned(u64),
    Signed(i64),
    Float(f64),
    /// A `u8` array holding NUL-padded UTF-8 text.
    Text(String),
    /// Anything else, raw.
    Bytes(Vec<u8>),
}

impl fmt::Display for FieldValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FieldValue::Unsigned(x) => write!(f, "{x}"),
            FieldValue::Signed(x) => write!(f, "{x}"),
            FieldValue::Float(x) => write!(f, "{x}"),
            FieldValue::Text(s) => write!(f, "{s:?}"),
            FieldValue::Bytes(b) => {
                f.write_str("0x")?;
                b.iter().try_for_each(|x| write!(f, "{x:02x}"))
            }
        }
    }
}

/// One leaf field that differs between a recorded and a re-simulated message.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldDiff {
    /// Path of the leaf, e.g. `velocity[1]`, `header.stamp_ns`.
    pub field: String,
    pub recorded: FieldValue,
    pub resim: FieldValue,
}

impl fmt::Display for FieldDiff {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: recorded {} resim {}",
            self.field, self.recorded, self.resim
        )?;
        if let (FieldValue::Float(a), FieldValue::Float(b)) = (&self.recorded, &self.resim) {
            let d = b - a;
            if d.is_finite() {
                write!(f, " (Δ {d:+.3e})")?;
            }
        }
        Ok(())
    }
}

/// Whether two floats are equal: bit for bit at `tolerance` 0, else within it (NaN
/// equals NaN, an infinity only itself).
fn floats_equal(a: f64, b: f64, tolerance: f64) -> bool {
    if tolerance == 0.0 {
        a.to_bits() == b.to_bits()
    } else {
        (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= tolerance
    }
}

impl From<Scalar> for FieldValue {
    fn from(s: Scalar) -> Self {
        match s {
            Scalar::U(x) => FieldValue::Unsigned(x),
            Scalar::I(x) => FieldValue::Signed(x),
            Scalar::F(x) => FieldValue::Float(x),
        }
    }
}

fn text_or_bytes(b: &[u8]) -> FieldValue {
    let end = b.iter().position(|x| *x == 0).unwrap_or(b.len());
    match std::str::from_utf8(&b[..end]) {
        Ok(s) if b[end..].iter().all(|x| *x == 0) => FieldValue::Text(s.to_string()),
        _ => FieldValue::Bytes(b.to_vec()),
    }
}

/// A top-level `u8[N]` field (NUL-padded text such as `Event::text`).
fn is_text(f: &FieldSchema) -> bool {
    matches!(&f.ty, FieldType::Array(inner, _) if matches!(**inner, FieldType::Primitive(Primitive::U8)))
}

/// Every leaf field of two messages of `schema` (raw struct bytes) that differs, in
/// layout order: the leaves of [`leaf_fields`] (`velocity[1]`, `header.stamp_ns`), with
/// top-level `u8` arrays compared as a whole (as text). Float leaves differ when not
/// bit-equal (`tolerance` 0) or more than `tolerance` apart; leaves whose path is in
/// `ignore` are skipped. Bytes that do not hold a `schema` message give one `<message>`
/// difference of the raw bytes.
pub fn diff_fields(
    schema: &MessageSchema,
    recorded: &[u8],
    resim: &[u8],
    tolerance: f64,
    ignore: &[&str],
) -> Vec<FieldDiff> {
    let (Ok(a), Ok(b)) = (leaf_fields(schema, recorded), leaf_fields(schema, resim)) else {
        return if recorded == resim {
            Vec::new()
        } else {
            vec![FieldDiff {
                field: "<message>".to_string(),
                recorded: FieldValue::Bytes(recorded.to_vec()),
                resim: FieldValue::Bytes(resim.to_vec()),
            }]
        };
    };
    let mut out = Vec::new();
    let mut leaves = a.into_iter().zip(b).peekable();
    for f in &schema.fields {
        // The leaves of `f`: `name`, `name[…]`, `name.…` (layout order = field order).
        let mut own = std::iter::from_fn(|| {
            leaves.next_if(|((path, _), _)| {
                path.strip_prefix(f.name)
                    .is_some_and(|rest| rest.is_empty() || rest.starts_with(['[', '.']))
            })
        });
        if is_text(f) {
            own.by_ref().for_each(drop);
            let range = f.offset..f.offset + f.size;
            let (x, y) = (&recorded[range.clone()], &resim[range]);
            if x != y && !ignore.contains(&f.name) {
                out.push(FieldDiff {
                    field: f.name.to_string(),
                    recorded: text_or_bytes(x),
                    resim: text_or_bytes(y),
                });
            }
            continue;
        }
        for ((path, x), (_, y)) in own {
            let equal = match (x, y) {
                (Scalar::F(x), Scalar::F(y)) => floats_equal(x, y, tolerance),
                _ => x == y,
            };
            if !equal && !ignore.contains(&path.as_str()) {
                out.push(FieldDiff {
                    field: path,
                    recorded: x.into(),
                    resim: y.into(),
                });
            }
        }
    }
    out
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use aviary_interfaces::msgs::{event_kind, Event, Header, TrajectoryReference};
    use aviary_interfaces::schema::Schema;
    use aviary_interfaces::zero_copy::as_bytes;

    pub(crate) fn reference() -> TrajectoryReference {
        TrajectoryReference {
            header: Header::new(0, 40, 40_000_000, 0),
            position: [0.0, 1.0, 2.0],
            velocity: [0.0, 0.5123, 0.0],
            acceleration: [0.0, 0.0, 0.0],
            yaw: 1.5,
            mode: 1,
            ..Default::default()
        }
    }

    pub(crate) fn diff(
        a: &TrajectoryReference,
        b: &TrajectoryReference,
        tol: f64,
    ) -> Vec<FieldDiff> {
        diff_fields(
            TrajectoryReference::schema(),
            as_bytes(a),
            as_bytes(b),
            tol,
            &["header.seq"],
        )
    }

    #[test]
    fn the_field_diff_names_every_differing_leaf_and_ignores_seq() {
        let a = reference();
        let mut b = a;
        assert_eq!(diff(&a, &b, 0.0), []);
        b.header.seq = 7;
        assert_eq!(diff(&a, &b, 0.0), [], "seq is the bus's");
        b.velocity[1] = 0.5301;
        b.header.stamp_ns += 1;
        b.mode = 2;
        let d = diff(&a, &b, 0.0);
        let names: Vec<&str> = d.iter().map(|x| x.field.as_str()).collect();
        assert_eq!(names, ["header.stamp_ns", "velocity[1]", "mode"]);
        assert_eq!(d[1].recorded, FieldValue::Float(0.5123));
        assert_eq!(d[1].resim, FieldValue::Float(0.5301));
        assert!(
            d[1].to_string()
                .starts_with("velocity[1]: recorded 0.5123 resim 0.5301"),
            "{}",
            d[1]
        );
        assert_eq!(d[0].resim, FieldValue::Unsigned(40_000_001));
    }

    #[test]
    fn tolerance_zero_is_bit_equality() {
        let a = reference();
        let mut b = a;
        b.position[0] = -0.0;
        assert_eq!(diff(&a, &b, 0.0).len(), 1, "-0 and +0 differ in bits");
        assert_eq!(diff(&a, &b, 1e-12), []);
        b.position[0] = 1e-9;
        assert_eq!(diff(&a, &b, 1e-6), []);
        assert_eq!(diff(&a, &b, 1e-10).len(), 1);
        b.position[0] = f64::NAN;
        assert_eq!(
            diff(&a, &b, 1.0).len(),
            1,
            "NaN is not within any tolerance of 0"
        );
    }

    #[test]
    fn text_fields_are_compared_as_text() {
        let h = Header::new(0, 10, 10_000_000, 0);
        let a = Event::new(
            h,
            event_kind::MODE_SWITCH,
            2,
            1.0,
            "planning",
            "at d = 0.769 m",
        );
        let b = Event::new(
            h,
            event_kind::MODE_SWITCH,
            2,
            1.0,
            "planning",
            "at d = 0.770 m",
        );
        let d = diff_fields(Event::schema(), as_bytes(&a), as_bytes(&b), 0.0, &[]);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].field, "text");
        assert_eq!(d[0].recorded, FieldValue::Text("at d = 0.769 m".into()));
    }
}
