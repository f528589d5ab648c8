//! Trajectory files in the `dexcore-trajectory/1` format: what a
//! solve writes, and an independent re-check of every rule.
//!
//! - [`format`](mod@format): the serde schema.
//! - [`export`](mod@export): a [`crate::manipulation::Solution`] to a self-contained file.
//! - [`io`]: reading and writing files, plain JSON or gzip (`.json.gz`).
//! - [`verify`](mod@verify): re-checks a file on its own (its own wrench and hull code, parry on the
//!   exported meshes, kinematic consistency from the link poses alone).

pub mod export;
pub mod format;
pub mod io;
pub mod verify;

pub use export::{export, ExportOptions};
pub use format::TrajectoryFile;
pub use format::{parse, ParseError};
pub use io::Encoding;
pub use verify::{verify, Rule, Violation};
