//! Contact models beyond a fixed point on the object (thesis chapter 5).
//!
//! - [`rolling`]: hemispherical fingertips rolling without slipping: contact kinematics
//!   (5.1), one transfer step of Algorithm 7 per finger, the distance query of fig. 5.5, the
//!   fingertip hemisphere.
pub mod rolling;
