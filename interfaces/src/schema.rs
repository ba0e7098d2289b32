//! Message schema descriptions: type name, size, alignment, fields with offsets and
//! units, and a layout hash — generated for every message by the [`message!`] macro, the
//! one place a message's layout is written. The recorder turns these into MCAP schemas,
//! replay compares layout hashes, tools decode fields from them.

use std::fmt::Write as _;

/// A primitive field type (CDR/ros2msg primitives that map 1:1 to Rust).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Primitive {
    U8,
    U32,
    U64,
    I32,
    I64,
    F32,
    F64,
}

impl Primitive {
    /// Name in ROS 2 `.msg` syntax.
    pub fn ros2_name(self) -> &'static str {
        match self {
            Primitive::U8 => "uint8",
            Primitive::U32 => "uint32",
            Primitive::U64 => "uint64",
            Primitive::I32 => "int32",
            Primitive::I64 => "int64",
            Primitive::F32 => "float32",
            Primitive::F64 => "float64",
        }
    }

    /// Size in bytes.
    pub fn size(self) -> usize {
        match self {
            Primitive::U8 => 1,
            Primitive::U32 | Primitive::I32 | Primitive::F32 => 4,
            Primitive::U64 | Primitive::I64 | Primitive::F64 => 8,
        }
    }
}

/// The type of one field.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub enum FieldType {
    Primitive(Primitive),
    /// Fixed-length array `T[N]`.
    Array(Box<FieldType>, usize),
    /// A nested message (by its schema).
    Message(fn() -> &'static MessageSchema),
}

impl FieldType {
    /// Name in ROS 2 `.msg` syntax (`float64[3]`, `aviary_msgs/Header`).
    pub fn ros2_name(&self) -> String {
        match self {
            FieldType::Primitive(p) => p.ros2_name().to_string(),
            FieldType::Array(inner, n) => format!("{}[{n}]", inner.ros2_name()),
            FieldType::Message(s) => s().ros2_short_name(),
        }
    }

    fn describe(&self, out: &mut String) {
        match self {
            FieldType::Primitive(p) => out.push_str(p.ros2_name()),
            FieldType::Array(inner, n) => {
                inner.describe(out);
                let _ = write!(out, "[{n}]");
            }
            FieldType::Message(s) => {
                let s = s();
                out.push('{');
                out.push_str(&s.canonical());
                out.push('}');
            }
        }
    }

    /// Nested message schemas used by this field (depth first, including this one).
    fn nested(&self, out: &mut Vec<&'static MessageSchema>) {
        match self {
            FieldType::Primitive(_) => {}
            FieldType::Array(inner, _) => inner.nested(out),
            FieldType::Message(s) => {
                let s = s();
                for f in &s.fields {
                    f.ty.nested(out);
                }
                if !out.iter().any(|o| o.type_name == s.type_name) {
                    out.push(s);
                }
            }
        }
    }
}

/// Types that can appear as a message field.
pub trait DescribeField {
    fn field_type() -> FieldType;
}

macro_rules! describe_primitive {
    ($($t:ty => $p:ident),*) => {$(
        impl DescribeField for $t {
            fn field_type() -> FieldType { FieldType::Primitive(Primitive::$p) }
        }
    )*};
}
describe_primitive!(u8 => U8, u32 => U32, u64 => U64, i32 => I32, i64 => I64, f32 => F32, f64 => F64);

impl<T: DescribeField, const N: usize> DescribeField for [T; N] {
    fn field_type() -> FieldType {
        FieldType::Array(Box::new(T::field_type()), N)
    }
}

/// One field of a message.
#[derive(Debug, Clone)]
pub struct FieldSchema {
    pub name: &'static str,
    /// Byte offset inside the struct.
    pub offset: usize,
    /// Size in bytes.
    pub size: usize,
    pub ty: FieldType,
    /// Unit and frame, e.g. `m/s, world ENU` (empty for dimensionless/enums).
    pub unit: &'static str,
    /// Field documentation.
    pub doc: &'static str,
}

/// A message's schema.
#[derive(Debug, Clone)]
pub struct MessageSchema {
    /// iceoryx2 type name, e.g. `aviary::State`.
    pub type_name: &'static str,
    /// Size in bytes.
    pub size: usize,
    /// Alignment in bytes.
    pub align: usize,
    pub fields: Vec<FieldSchema>,
    /// Type documentation.
    pub doc: &'static str,
}

impl MessageSchema {
    /// Short name, e.g. `State` for `aviary::State`.
    pub fn short_name(&self) -> &'static str {
        self.type_name.rsplit("::").next().unwrap_or(self.type_name)
    }

    /// `aviary_msgs/State` (ros2msg reference form, used inside schema text).
    pub fn ros2_short_name(&self) -> String {
        format!("aviary_msgs/{}", self.short_name())
    }

    /// `aviary_msgs/msg/State` (ros2msg schema name, as MCAP/Foxglove expect).
    pub fn ros2_schema_name(&self) -> String {
        format!("aviary_msgs/msg/{}", self.short_name())
    }

    /// A canonical one-line description of the layout (names, types, offsets, size).
    pub fn canonical(&self) -> String {
        let mut s = format!(
            "{} size={} align={}:",
            self.type_name, self.size, self.align
        );
        for f in &self.fields {
            let _ = write!(s, " {}@{}:", f.name, f.offset);
            f.ty.describe(&mut s);
        }
        s
    }

    /// 64-bit FNV-1a hash of [`canonical`](Self::canonical): changes whenever a field is
    /// renamed, retyped, moved or added anywhere in the (nested) layout.
    pub fn layout_hash(&self) -> u64 {
        fnv1a64(self.canonical().as_bytes())
    }

    /// The body of a ROS 2 `.msg` definition of this type alone.
    pub fn ros2_fields(&self) -> String {
        let mut out = String::new();
        for f in &self.fields {
            let _ = write!(out, "{} {}", f.ty.ros2_name(), f.name);
            if !f.unit.is_empty() {
                let _ = write!(out, "  # [{}]", f.unit);
            }
            out.push('\n');
        }
        out
    }

    /// Nested message types this schema refers to (depth first, deduplicated).
    pub fn dependencies(&self) -> Vec<&'static MessageSchema> {
        let mut deps = Vec::new();
        for f in &self.fields {
            f.ty.nested(&mut deps);
        }
        deps
    }
}

/// Appends the ros2msg definitions of `deps` (the `====`/`MSG:` trailer).
pub fn ros2_dependency_text(out: &mut String, deps: &[&'static MessageSchema]) {
    for d in deps {
        out.push_str(&"=".repeat(80));
        out.push('\n');
        let _ = writeln!(out, "MSG: {}", d.ros2_short_name());
        out.push_str(&d.ros2_fields());
    }
}

/// Full ros2msg schema text of a fixed-size message (fields + nested definitions).
pub fn ros2msg_text(schema: &MessageSchema) -> String {
    let mut out = schema.ros2_fields();
    ros2_dependency_text(&mut out, &schema.dependencies());
    out
}

/// 64-bit FNV-1a.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A message type with a schema (implemented by [`message!`]).
pub trait Schema: Sized + 'static {
    fn schema() -> &'static MessageSchema;
}

/// Defines a `#[repr(C)]`, padding-free (checked at compile time), `ZeroCopySend`
/// message with an explicit iceoryx2 type name, and its [`Schema`] — so the layout and
/// its description cannot drift apart.
///
/// Each field is written `/// doc` `[unit] pub name: Type,`.
#[macro_export]
macro_rules! message {
    (
        $(#[doc = $doc:literal])*
        #[type_name = $tn:literal]
        pub struct $name:ident {
            $(
                $(#[doc = $fdoc:literal])*
                [$unit:literal] pub $field:ident : $ty:ty
            ),* $(,)?
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(
            Debug, Clone, Copy, PartialEq,
            $crate::zero_copy::ZeroCopySend,
            $crate::zero_copy::Zeroable,
            $crate::zero_copy::PlainOldDataWithoutPadding
        )]
        #[repr(C)]
        #[type_name($tn)]
        pub struct $name {
            $(
                $(#[doc = $fdoc])*
                pub $field: $ty,
            )*
        }

        impl ::core::default::Default for $name {
            /// All fields zero.
            fn default() -> Self {
                // SAFETY: plain old data without padding: all-zero bytes are valid.
                unsafe { ::core::mem::zeroed() }
            }
        }

        impl $crate::schema::Schema for $name {
            fn schema() -> &'static $crate::schema::MessageSchema {
                static SCHEMA: ::std::sync::OnceLock<$crate::schema::MessageSchema> =
                    ::std::sync::OnceLock::new();
                SCHEMA.get_or_init(|| $crate::schema::MessageSchema {
                    type_name: $tn,
                    size: ::core::mem::size_of::<$name>(),
                    align: ::core::mem::align_of::<$name>(),
                    doc: concat!($($doc, "\n"),*).trim_ascii(),
                    fields: vec![$(
                        $crate::schema::FieldSchema {
                            name: stringify!($field),
                            offset: ::core::mem::offset_of!($name, $field),
                            size: ::core::mem::size_of::<$ty>(),
                            ty: <$ty as $crate::schema::DescribeField>::field_type(),
                            unit: $unit,
                            doc: concat!($($fdoc),*).trim_ascii(),
                        }
                    ),*],
                })
            }
        }

        impl $crate::schema::DescribeField for $name {
            fn field_type() -> $crate::schema::FieldType {
                $crate::schema::FieldType::Message(<$name as $crate::schema::Schema>::schema)
            }
        }
    };
}
