//! Finding the line of a key path in TOML text (for semantic validation errors).

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// The key of a `key = value` line whose value starts at byte `pos` (for errors that
/// point at a value, like a wrong type).
pub fn key_at(text: &str, pos: usize) -> Option<String> {
    let pos = pos.min(text.len());
    let start = text[..pos].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let before = &text[start..pos];
    let key = before.split('=').next()?.trim();
    let valid = before.contains('=')
        && !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '"'));
    valid.then(|| key.trim_matches('"').to_string())
}

/// One step of a key path: a table key or an array index.
#[derive(Debug, Clone)]
pub enum Key {
    Name(&'static str),
    Index(usize),
}

/// Line of the deepest existing element of `path` in `text` (the key itself if
/// present), or `None` if the text does not parse.
pub fn line_of_path(text: &str, path: &[Key]) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut best = None;
    let mut table: Option<&DeTable> = Some(root.get_ref());
    let mut array: Option<&toml::de::DeArray> = None;
    for k in path {
        match k {
            Key::Name(name) => {
                let t = table?;
                let (key, value) = t.get_key_value(*name)?;
                best = Some(key.span().start);
                table = None;
                array = None;
                match value.get_ref() {
                    DeValue::Table(t) => table = Some(t),
                    DeValue::Array(a) => array = Some(a),
                    _ => {}
                }
            }
            Key::Index(i) => {
                let a = array?;
                let v = a.get(*i)?;
                best = Some(v.span().start);
                table = None;
                array = None;
                match v.get_ref() {
                    DeValue::Table(t) => table = Some(t),
                    DeValue::Array(a) => array = Some(a),
                    _ => {}
                }
            }
        }
    }
    best.map(|p| line_of(text, p))
}
