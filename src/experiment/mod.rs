//! Experiments and their outputs: installing a scene ([`stage`]), the headless run ([`run`]), the
//! recorder ([`recorder`]), the measures of imitation ([`metrics`]), the figures ([`figures`]), the
//! motion out ([`motion_out`]: BVH and the GIF) and `mimesis import` ([`import`]).

pub mod animation;
pub mod epsilon;
pub mod figures;
pub mod history;
pub mod import;
pub mod metrics;
pub mod motion_out;
pub mod outputs;
pub mod recorder;
pub mod report;
pub mod run;
pub mod stage;
pub mod sweep;
pub mod teaching;
pub mod window;
