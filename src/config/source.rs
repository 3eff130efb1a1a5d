//! A configuration file held in memory, able to say where a field is written.

use super::ConfigError;
use serde::de::DeserializeOwned;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The text of a TOML file and its path, for parsing with errors that point into it.
#[derive(Debug, Clone)]
pub struct SourceFile {
    path: PathBuf,
    text: String,
}

impl SourceFile {
    /// Reads a file from disk.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = super::budget::read_text_file(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self::from_text(path, text))
    }

    /// A file whose text is already in memory (an embedded default, a test).
    pub fn from_text(path: impl Into<PathBuf>, text: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            text: text.into(),
        }
    }

    /// The file's path as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file's text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Deserializes the whole file, turning syntax errors, unknown keys and wrong types
    /// into a [`ConfigError`] with line, column and the field's dotted path.
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, ConfigError> {
        toml::from_str(&self.text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let message = e.message().trim();
            let field = if message.starts_with("missing field") && span.is_empty() {
                // A key missing from the top level: the whole file's.
                Some("(top level)".to_string())
            } else {
                // (A file that does not parse, e.g. a key given twice, names the key at
                // the span.)
                let found = self.field_at(&span).filter(|f| !f.is_empty());
                found.or_else(|| self.bare_key_at(&span))
            };
            let field = field.unwrap_or_else(|| "(syntax)".into());
            self.error_at_span(span.start, field, message)
        })
    }

    /// An error about the field at dotted path `field` (e.g. `places[3].center`).
    /// When the field is not written in the file (a default), the nearest enclosing
    /// table or array that is written is pointed at.
    pub fn error(&self, field: &str, message: impl Into<String>) -> ConfigError {
        let offset = self.locate(field).map_or(0, |s| s.start);
        self.error_at_span(offset, field.to_string(), message)
    }

    /// Fails unless `value` (of `field`) is finite and positive.
    pub fn check_positive(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(self.error(field, format!("must be positive, got {value}")))
        }
    }

    /// Fails unless `value` (of `field`) is finite and zero or positive.
    pub fn check_non_negative(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            Err(self.error(field, format!("must be zero or positive, got {value}")))
        }
    }

    /// Fails unless `value` (of `field`) is finite and in `lo..=hi` (with `lo` itself
    /// excluded if `open_low`); `why` says why the bounds are what they are.
    pub fn check_within(
        &self,
        field: &str,
        value: f64,
        (lo, hi): (f64, f64),
        open_low: bool,
        why: &str,
    ) -> Result<(), ConfigError> {
        let above_low = if open_low { value > lo } else { value >= lo };
        if value.is_finite() && above_low && value <= hi {
            return Ok(());
        }
        let low = if open_low { "(" } else { "[" };
        Err(self.error(
            field,
            format!("must be in {low}{lo}, {hi}] ({why}), got {value}"),
        ))
    }

    /// Fails unless the count `value` (of `field`) is in `lo..=hi`; `why` says why.
    pub fn check_count(
        &self,
        field: &str,
        value: usize,
        (lo, hi): (usize, usize),
        why: &str,
    ) -> Result<(), ConfigError> {
        if (lo..=hi).contains(&value) {
            return Ok(());
        }
        Err(self.error(
            field,
            format!("must be in {lo}..={hi} ({why}), got {value}"),
        ))
    }

    fn error_at_span(
        &self,
        offset: usize,
        field: String,
        message: impl Into<String>,
    ) -> ConfigError {
        let (line, column) = line_column(&self.text, offset);
        ConfigError::Invalid {
            path: self.path.clone(),
            line,
            column,
            field,
            message: message.into(),
        }
    }

    fn document(&self) -> Option<Spanned<DeTable<'_>>> {
        DeTable::parse(&self.text).ok()
    }

    /// The span of the value at `field`, or of its nearest written ancestor.
    fn locate(&self, field: &str) -> Option<Range<usize>> {
        let doc = self.document()?;
        let mut span = doc.span();
        let mut table: Option<&DeTable> = Some(doc.get_ref());
        let mut value: Option<&Spanned<DeValue>> = None;
        for segment in parse_path(field) {
            let next = match segment {
                Segment::Key(key) => table.and_then(|t| {
                    t.iter()
                        .find(|(k, _)| k.get_ref().as_ref() == key)
                        .map(|(_, v)| v)
                }),
                Segment::Index(i) => match value.map(|v| v.get_ref()) {
                    Some(DeValue::Array(items)) => items.get(i),
                    _ => None,
                },
            };
            let Some(v) = next else { break };
            span = v.span();
            value = Some(v);
            table = match v.get_ref() {
                DeValue::Table(t) => Some(t),
                _ => None,
            };
        }
        Some(span)
    }

    /// The text at `span` if it is a bare TOML key (letters, digits, `_`, `-`).
    fn bare_key_at(&self, span: &Range<usize>) -> Option<String> {
        let text = self.text.get(span.clone())?.trim();
        let bare = !text.is_empty()
            && text
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        bare.then(|| text.to_string())
    }

    /// The dotted path of the innermost key or value whose span contains `span`.
    fn field_at(&self, span: &Range<usize>) -> Option<String> {
        let doc = self.document()?;
        let mut path = String::new();
        find_in_table(doc.get_ref(), span, &mut path);
        Some(path)
    }
}

/// Appends to `path` the keys leading to the innermost key or value containing `span`.
/// Tables and arrays of tables are searched by their entries, since the span of a
/// `[table]` header does not cover its body.
fn find_in_table(table: &DeTable, span: &Range<usize>, path: &mut String) -> bool {
    for (key, value) in table.iter() {
        let mark = path.len();
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(key.get_ref());
        if contains(&key.span(), span) || find_in_value(value, span, path) {
            return true;
        }
        path.truncate(mark);
    }
    false
}

fn find_in_value(value: &Spanned<DeValue>, span: &Range<usize>, path: &mut String) -> bool {
    match value.get_ref() {
        DeValue::Table(t) => find_in_table(t, span, path) || contains(&value.span(), span),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let mark = path.len();
                path.push_str(&format!("[{i}]"));
                if find_in_value(item, span, path) {
                    return true;
                }
                path.truncate(mark);
            }
            contains(&value.span(), span)
        }
        _ => contains(&value.span(), span),
    }
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end.max(outer.start + 1)
}

enum Segment<'a> {
    Key(&'a str),
    Index(usize),
}

/// Splits `places[3].center` into `places`, `3`, `center`.
fn parse_path(field: &str) -> Vec<Segment<'_>> {
    let mut out = Vec::new();
    for part in field.split('.').filter(|p| !p.is_empty()) {
        let mut pieces = part.split('[');
        if let Some(key) = pieces.next().filter(|k| !k.is_empty()) {
            out.push(Segment::Key(key));
        }
        for index in pieces {
            if let Ok(i) = index.trim_end_matches(']').parse() {
                out.push(Segment::Index(i));
            }
        }
    }
    out
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str =
        "name = \"x\"\n\n[[places]]\nid = \"a\"\n\n[[places]]\nid = \"b\"\ncenter = [1, 2]\n";

    #[test]
    fn a_parse_error_always_names_a_field() {
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct File {
            name: String,
            size: u32,
        }
        let error = |text: &str| {
            let e = SourceFile::from_text("w.toml", text)
                .parse::<File>()
                .unwrap_err();
            e.to_string()
        };
        // Issue 27: these printed an empty field (`w.toml:2:1: : duplicate key`).
        assert_eq!(
            error("name = \"a\"\nname = \"b\"\n"),
            "w.toml:2:1: name: duplicate key"
        );
        assert_eq!(
            error("# a world\nname = \"a\"\n"),
            "w.toml:1:1: (top level): missing field `size`"
        );
        assert!(error("name = \"a\n").starts_with("w.toml:1:10: (syntax): "));
        assert!(error("name = \"a\"\nsize = -3\n").starts_with("w.toml:2:8: size: "));
    }

    #[test]
    fn locates_fields_in_arrays_of_tables() {
        let src = SourceFile::from_text("w.toml", TEXT);
        match src.error("places[1].center", "bad") {
            ConfigError::Invalid { line, column, .. } => assert_eq!((line, column), (8, 10)),
            e => panic!("{e}"),
        }
    }

    #[test]
    fn unwritten_field_points_at_its_table() {
        let src = SourceFile::from_text("w.toml", TEXT);
        match src.error("places[0].size", "missing") {
            ConfigError::Invalid { line, .. } => assert_eq!(line, 3),
            e => panic!("{e}"),
        }
    }

    #[test]
    fn unknown_key_names_its_path() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct P {
            id: String,
        }
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct W {
            places: Vec<P>,
        }
        let src = SourceFile::from_text("w.toml", "[[places]]\nid = \"a\"\ncolour = 3\n");
        let err = src.parse::<W>().unwrap_err().to_string();
        assert!(
            err.starts_with("w.toml:3:1: places[0].colour: unknown field `colour`"),
            "{err}"
        );
    }
}
