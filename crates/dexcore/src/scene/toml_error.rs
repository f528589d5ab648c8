//! TOML parsing with errors that name file, line and column.

use std::path::Path;

use crate::error::{Error, Result};

/// Parses `text` (the contents of `file`) into `T`; on failure the error carries the 1-based
/// line and column of the offending span and the parser's message, on one line.
///
/// # Errors
/// [`Error::Parse`] on malformed TOML or a schema mismatch (unknown key, wrong type, ...).
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &Path) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((1, 1), |span| line_column(text, span.start));
        Error::Parse { file: file.to_path_buf(), line, column, message: e.message().trim().replace('\n', " ") }
    })
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
    }
}
