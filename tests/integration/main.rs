//! Mimesis integration tests: one test binary (every test binary links Bevy), one module per concern.

mod common;
mod body;
mod drama_cli;
mod drama_ecs;
mod imitation;
mod persistence;
mod run_cli;
