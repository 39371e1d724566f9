//! Where a field sits in a scene file: the byte span of a dotted field path
//! (`objects[2].shape.radius`) in the TOML source, so every refusal names `file:line:column`.

use crate::error::Error;
use std::path::Path;

/// 1-based line and column of byte `offset` in `src`.
pub(super) fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A position in a parsed TOML document.
enum Node<'a> {
    Item(&'a toml_edit::Item),
    Table(&'a toml_edit::Table),
    Value(&'a toml_edit::Value),
}

impl<'a> Node<'a> {
    fn get(&self, key: &str) -> Option<Node<'a>> {
        match self {
            Node::Item(i) => match i.as_value() {
                Some(v) => Node::Value(v).get(key),
                None => i.get(key).map(Node::Item),
            },
            Node::Table(t) => t.get(key).map(Node::Item),
            Node::Value(v) => v.as_inline_table()?.get(key).map(Node::Value),
        }
    }

    fn index(&self, i: usize) -> Option<Node<'a>> {
        match self {
            Node::Item(it) => match it.as_array_of_tables() {
                Some(a) => a.get(i).map(Node::Table),
                None => Node::Value(it.as_value()?).index(i),
            },
            Node::Table(_) => None,
            Node::Value(v) => v.as_array()?.get(i).map(Node::Value),
        }
    }

    fn span(&self) -> Option<std::ops::Range<usize>> {
        match self {
            Node::Item(i) => i.span(),
            Node::Table(t) => t.span(),
            Node::Value(v) => v.span(),
        }
    }
}

/// Byte span of the value at a dotted `field` path (`objects[2].shape.radius`) in `src`, or of
/// the nearest enclosing item that has one.
fn locate(src: &str, field: &str) -> Option<std::ops::Range<usize>> {
    let doc = toml_edit::ImDocument::parse(src.to_string()).ok()?;
    let mut node = Node::Item(doc.as_item());
    let mut best = None;
    for part in field.split('.') {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (k, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let Some(next) = node.get(key) else { break };
        node = next;
        best = node.span().or(best);
        if let Some(i) = index {
            let Some(next) = node.index(i) else { break };
            node = next;
            best = node.span().or(best);
        }
    }
    best
}

/// Wraps an error with the file and, where found, the line and column of its field.
pub(super) fn at(path: &Path, src: &str, e: Error) -> Error {
    let field = match &e {
        Error::Invalid { field, .. } => Some(field.clone()),
        _ => None,
    };
    let loc = field
        .as_deref()
        .and_then(|f| locate(src, f))
        .map(|s| line_col(src, s.start));
    match (e, loc) {
        (Error::Invalid { field, value, expected }, Some((l, c))) => Error::Invalid {
            field: format!("{}:{l}:{c}: {field}", path.display()),
            value,
            expected,
        },
        (Error::Invalid { field, value, expected }, None) => Error::Invalid {
            field: format!("{}: {field}", path.display()),
            value,
            expected,
        },
        (other, _) => other,
    }
}
