//! Integration tests of the `dex` program and the library, one binary (as parry does).

mod bad_input;
mod check_scene_agrees;
mod common;
mod endpoint_search;
mod fewer_regrasps;
mod fuzz_scene;
mod general_method;
mod layers;
mod motion;
mod optimize;
mod output;
mod quality;
mod redundant_fingers;
mod robot_files;
mod rolling;
mod rolling_model;
mod solve_verify;
mod verify_fuzz;
mod verify_issue13;
mod verify_rules;
mod verify_support;
