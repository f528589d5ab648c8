//! # dexcore
//!
//! Planning of dexterous in-hand manipulation with multi-fingered hands, after
//! J.-P. Saut, *Planification de mouvement pour la manipulation dextre d'objets rigides*
//! (thesis, 2007). Module folders follow the thesis's parts:
//!
//! - [`math`]: scalar and geometric aliases.
//! - [`error`]: the error type.
#![warn(missing_docs)]

pub mod error;
pub mod math;

pub use error::{Error, Result};
