//! The manipulation graph (thesis 3.2.1, Algorithms 3 and 4).
//!
//! - [`roadmap`]: [`Roadmap`](roadmap::Roadmap), the graph of GS_n configurations joined by
//!   GS_n paths (visibility-PRM insertion) and by manipulation edges from merging
//!   (Algorithm 4); with [`Method::Classical`](roadmap::Method) the thesis's baseline (4.2.1).
//! - [`guided`]: growing the graph along the object path: poses drawn on it, nodes carried
//!   along it by transfers, finger gaits where a finger runs out of room (beyond 4.2.5).
pub mod guided;
pub mod roadmap;
