//! Integration tests of the `dex` program and the library, one binary (as parry does).

mod bad_input;
mod common;
mod solve_verify;
