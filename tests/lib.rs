//! Integration tests of the `dex` program and the library, one binary (as parry does).

mod bad_input;
mod common;
mod fuzz_scene;
mod layers;
mod motion;
mod robot_files;
mod rolling;
mod rolling_model;
mod solve_verify;
mod verify_fuzz;
mod verify_issue13;
mod verify_rules;
mod verify_support;
