//! # dexcore
//!
//! Planning of dexterous in-hand manipulation with multi-fingered hands, after
//! J.-P. Saut, *Planification de mouvement pour la manipulation dextre d'objets rigides*
//! (thesis, 2007). Module folders follow the thesis's parts:
//!
//! - [`math`]: scalar and geometric aliases.
//! - [`error`]: the error type.
//! - [`files`]: reading input files (regular files only, capped in size).
//! - [`geometry`]: meshes, primitives, object surfaces: sampling, projection, rays (3.3).
//! - [`kinematics`]: fingers, hand, forward and inverse kinematics (2.1.2-2.1.3).
//! - [`collision`]: the checker over palm, links, object and obstacles (2.2.1).
//! - [`grasp`]: friction cones, force closure, grasp quality (2.1.4).
//! - [`config`]: poses, configurations, metrics (2.1.1, 3.2.3).
//! - [`contact`]: rolling contacts (chapter 5).
//! - [`path`]: transfer, regrasp and GS_n paths and their validity (2.2.2, 3.1).
//! - [`manipulation`]: the method of chapter 3: sampling, the manipulation graph, local
//!   methods and decomposition, the whole solve.
//! - [`planner`]: generic planners: RRT rebound, roadmaps, nearest neighbours, smoothing (1.4-1.5).
//! - [`scene`]: TOML scenes and hand files.
//! - [`trajectory`]: trajectory files: export and independent verification.
//! - [`bench`](mod@bench): planner statistics over seeds, the figures of chapter 4.
//!
//! # Example
//!
//! Load a bundled scene, plan it, write its trajectory and check it as `dex verify` does:
//!
//! ```
//! use dexcore::manipulation::{solve_in, PlanningWorld, SolveOptions};
//! use dexcore::trajectory::{export, verify, ExportOptions};
//!
//! let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/sphere.toml");
//! let scene = dexcore::Scene::load(&path)?;
//! let world = PlanningWorld::new(&scene);
//! let options = SolveOptions { seed: Some(0), time_limit: Some(30.0), ..SolveOptions::default() };
//! let solution = solve_in(&world, &scene, &options);
//! assert!(solution.solved());
//! let file = export(&scene, &world, &solution, 0, ExportOptions { reproducible: true })?;
//! assert!(verify(&file).is_empty());
//! # Ok::<(), dexcore::Error>(())
//! ```
#![warn(missing_docs)]
// `!(x > 0.0)` is how input checks reject NaN together with the out-of-range values, on
// purpose; `partial_cmp` would hide that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod collision;
pub mod config;
pub mod contact;
pub mod error;
pub mod files;
pub mod geometry;
pub mod grasp;
pub mod kinematics;
pub mod manipulation;
pub mod math;
pub mod path;
pub mod planner;
pub mod scene;
pub mod trajectory;

pub use error::{Error, Result};
pub use scene::Scene;
