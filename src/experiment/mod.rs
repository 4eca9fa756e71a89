//! Headless runs and their outputs: the run itself ([`run`]), the recorder ([`recorder`]), the measures
//! of imitation ([`metrics`]) and the figures ([`figures`]).

pub mod figures;
pub mod metrics;
pub mod recorder;
pub mod run;
