//! Integration tests of the `dex` program and the library, one binary (as parry does).

mod bad_input;
mod common;
mod rolling;
mod solve_verify;
mod verify_fuzz;
mod verify_issue13;
mod verify_rules;
mod verify_support;
