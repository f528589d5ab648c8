//! `dex verify`: re-check a trajectory file against every rule of its format.

use std::path::Path;

use dexcore::trajectory::{io, parse, verify};

use crate::Failure;

/// Runs the command on a plain or gzip-compressed file: exit 0 when every rule holds, 1 on any violation (each printed with its
/// rule and waypoint), 2 on a file that cannot be read or parsed (its line, column and field).
pub fn run(path: &Path) -> Result<(), Failure> {
    let text = io::read_text(path).map_err(|e| Failure::input(e.to_string()))?;
    let file = parse(&text).map_err(|e| {
        let field = if e.field.is_empty() { "the file".to_string() } else { e.field.clone() };
        Failure::input(format!(
            "{}:{}:{}: not a dexcore-trajectory/1 file: {field}: {}",
            path.display(),
            e.line,
            e.column,
            e.message
        ))
    })?;
    let violations = verify(&file);
    if violations.is_empty() {
        out!("{}: valid ({} waypoints, {} segments)", path.display(), file.waypoints.len(), file.segments.len());
        return Ok(());
    }
    for v in &violations {
        out!("{v}");
    }
    Err(Failure::check(format!("{}: {} violation(s)", path.display(), violations.len())))
}
