//! Mimesis: a lab for learning motor skills by imitation, after Billard & Matarić (2000), "A biologically
//! inspired robotic model for learning by imitation".
//!
//! Layers, each using only those below it: `lab` (window and UI) → `experiment` (headless runs, metrics,
//! figures) → `persist`, `scene` → `brain` (one plugin per brain area) → `demonstration` → `body` →
//! `drama`, `neural`, `params`, `schedule`.

pub mod body;
pub mod cli;
pub mod drama;
pub mod fsutil;
pub mod neural;
pub mod params;
pub mod schedule;
