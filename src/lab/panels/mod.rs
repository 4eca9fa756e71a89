//! The panels, one file each; each draws from the simulation's state and the UI's own and returns the
//! commands and intents its widgets produced — it never changes the simulation itself. The layout
//! ([`crate::lab::layout`]) places them.

pub mod connectivity;
pub mod drive;
pub mod help;
pub mod network;
pub mod parameters;
pub mod plots;
pub mod status;
pub mod teach;
