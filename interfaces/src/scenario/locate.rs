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
    /// A key known only at run time (a field of a crate-owned section).
    Field(String),
    Index(usize),
}

impl Key {
    /// The dotted form of a path: `vehicles[0].camera.width`.
    pub fn dotted(path: &[Key]) -> String {
        let mut field = String::new();
        for k in path {
            match k {
                Key::Name(n) => push_name(&mut field, n),
                Key::Field(n) => push_name(&mut field, n),
                Key::Index(i) => field.push_str(&format!("[{i}]")),
            }
        }
        field
    }

    /// The key's name (`None` for an index).
    pub fn name(&self) -> Option<&str> {
        match self {
            Key::Name(n) => Some(n),
            Key::Field(n) => Some(n),
            Key::Index(_) => None,
        }
    }

    /// Parses a dotted path relative to a section (`C1[2]`, `camera.width`).
    pub fn parse_dotted(rel: &str) -> Vec<Key> {
        let mut out = Vec::new();
        for part in rel.split('.').filter(|p| !p.is_empty()) {
            let (name, rest) = part.split_once('[').unwrap_or((part, ""));
            if !name.is_empty() {
                out.push(Key::Field(name.to_string()));
            }
            for idx in rest.split('[') {
                if let Ok(i) = idx.trim_end_matches(']').parse() {
                    out.push(Key::Index(i));
                }
            }
        }
        out
    }
}

fn push_name(field: &mut String, n: &str) {
    if !field.is_empty() {
        field.push('.');
    }
    field.push_str(n);
}

/// Line of the deepest existing element of `path` in `text` (the key itself if
/// present), or `None` if the text does not parse or not even the first key exists.
pub fn line_of_path(text: &str, path: &[Key]) -> Option<usize> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let (_, best) = walk(root.get_ref(), path);
    best.map(|p| line_of(text, p))
}

/// The value at `path` under `root`, if every step exists.
pub fn value_at<'a, 'i>(
    root: &'a toml::de::DeTable<'i>,
    path: &[Key],
) -> Option<&'a toml::Spanned<toml::de::DeValue<'i>>> {
    walk(root, path).0.filter(|_| !path.is_empty())
}

/// Follows `path` as far as it exists: the value reached (when all of it exists) and
/// the byte offset of the deepest element found.
fn walk<'a, 'i>(
    root: &'a toml::de::DeTable<'i>,
    path: &[Key],
) -> (
    Option<&'a toml::Spanned<toml::de::DeValue<'i>>>,
    Option<usize>,
) {
    use toml::de::DeValue;
    let mut best = None;
    let mut table = Some(root);
    let mut array: Option<&toml::de::DeArray> = None;
    let mut here = None;
    for k in path {
        let value = match k.name() {
            Some(name) => {
                let Some((key, value)) = table.and_then(|t| t.get_key_value(name)) else {
                    return (None, best);
                };
                best = Some(key.span().start);
                value
            }
            None => {
                let Key::Index(i) = k else {
                    return (None, best);
                };
                let Some(v) = array.and_then(|a| a.get(*i)) else {
                    return (None, best);
                };
                best = Some(v.span().start);
                v
            }
        };
        table = None;
        array = None;
        match value.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => {}
        }
        here = Some(value);
    }
    (here, best)
}
