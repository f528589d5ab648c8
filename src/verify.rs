//! `dex verify`: re-check a trajectory file against TRAJECTORY.md.

use std::path::Path;

use dexcore::files::FileKind;
use dexcore::trajectory::{verify, TrajectoryFile};

use crate::Failure;

/// Runs the command: exit 0 when every rule holds, 1 on any violation, 2 on an unreadable file.
pub fn run(path: &Path) -> Result<(), Failure> {
    let text = dexcore::files::read_text(path, FileKind::Trajectory).map_err(|e| Failure::input(e.to_string()))?;
    let file: TrajectoryFile = serde_json::from_str(&text).map_err(|e| {
        Failure::input(format!("{}:{}:{}: not a dexcore-trajectory/1 file: {e}", path.display(), e.line(), e.column()))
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
