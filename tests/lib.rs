//! Integration tests of the `dex` program and the library, one binary (as parry does).

mod bad_input;
mod common;
mod fuzz_scene;
mod rolling;
mod solve_verify;
