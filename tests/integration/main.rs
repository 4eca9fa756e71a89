//! Mimesis integration tests: one test binary (every test binary links Bevy), one module per concern.

mod architecture;
mod body;
mod common;
mod controls;
mod drama_cli;
mod drama_ecs;
mod generated;
mod imitation;
mod lab_flow;
mod lab_window;
mod mocap;
mod motion_out;
mod persistence;
mod repertoire;
mod run_cli;
mod teaching;
