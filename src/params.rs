//! Every tunable parameter in one place: its default (the paper's value where the paper gives one), its
//! valid range, its unit and the name used by scenes, `--set name=value` and the lab's controls. One
//! [`Params`] resource holds the live values. The ranges are defined here once ([`PARAMETERS`]) and
//! every check uses them: the lab's sliders, [`Params::set`], scene validation and loading a save.
//! What each module derives from the values (the muscles' constants, the DRAMA networks' parameters)
//! is derived where it is used, below.

use bevy::prelude::Resource;
use serde::{Deserialize, Serialize};

/// Static description of one parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
    pub group: &'static str,
    pub doc: &'static str,
    /// Changing it alters the meaning of what is already learned.
    pub reinterprets_learning: bool,
}

macro_rules! parameters {
    ($( $field:ident : $default:expr, [$min:expr, $max:expr], $unit:expr, $group:expr, $reinterp:expr, $doc:expr; )*) => {
        /// The live parameter values.
        #[derive(Resource, Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct Params {
            $( #[doc = $doc] pub $field: f64, )*
        }

        impl Default for Params {
            fn default() -> Self {
                Self { $( $field: $default, )* }
            }
        }

        /// Every parameter, in display order.
        pub const PARAMETERS: &[ParamSpec] = &[
            $( ParamSpec {
                name: stringify!($field), default: $default, min: $min, max: $max, unit: $unit,
                group: $group, doc: $doc, reinterprets_learning: $reinterp,
            }, )*
        ];

        impl Params {
            /// The value of a parameter by name.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($field) => Some(self.$field), )*
                    _ => None,
                }
            }

            /// Mutable access by name (the caller validates).
            pub fn get_mut(&mut self, name: &str) -> Option<&mut f64> {
                match name {
                    $( stringify!($field) => Some(&mut self.$field), )*
                    _ => None,
                }
            }
        }
    };
}

parameters! {
    epsilon: 0.1, [0.001, 1.0], "", "DRAMA", false,
        "ε: relative width of DRAMA's temporal window (paper: 0.1, a 10% imprecision on learned delays).";
    theta: 2.0, [1.0, 10.0], "", "DRAMA", false,
        "θ: a link is retrieved if its confidence is at least max w / θ (paper: 2).";
    epsilon_mode: 0.0, [0.0, 1.0], "", "DRAMA", false,
        "0 (fixed): every link's temporal window is ε (the paper). 1 (adaptive): each cerebellar link's window follows the spread of the delays it observed. `--set epsilon_mode=adaptive`.";
    increment: 1.0, [0.01, 10.0], "", "DRAMA", true,
        "a: confidence increment of eq. 3; τ is a running mean over w/a observations.";
    cerebellum_decay: 0.94, [0.5, 0.999], "", "DRAMA", true,
        "Self-decay τ_ii of cerebellar units per 10 ms tick: sets which delays are learnable and how early replay fires.";
    cerebellum_floor: 1e-13, [1e-15, 0.1], "", "DRAMA", true,
        "Cerebellar activities below this are 0: the longest learnable delay is ln(floor/(1-ε))/ln(decay) ticks.";
    premotor_decay: 0.0, [0.0, 0.99], "", "DRAMA", true,
        "Self-decay of PM posture nodes (0: a posture node is active only while driven; time is the cerebellum's).";
    attention_threshold: 0.02, [0.001, 1.0], "m/s", "Attention", false,
        "A limb moves significantly when an observed point moves faster than this between ticks.";
    attention_window: 0.35, [0.05, 2.0], "s", "Attention", false,
        "How long attention stays open after a movement onset; the posture is recognised at its end.";
    observation_noise: 0.0, [0.0, 0.05], "m", "Vision", false,
        "σ of Gaussian noise added to every observed position (m).";
    visual_smoothing: 0.02, [0.0, 0.5], "s", "Vision", false,
        "Time constant of the visual low-pass filter on observed positions (0: none).";
    k_e: 0.3, [0.01, 3.0], "", "Muscles", false, "Extensor spring constant (paper: 0.3).";
    k_f: 0.3, [0.01, 3.0], "", "Muscles", false, "Flexor spring constant (paper: 0.3).";
    kp_e: 30.0, [0.0, 300.0], "", "Muscles", false, "Extensor damping constant (paper: 30).";
    kp_f: 30.0, [0.0, 300.0], "", "Muscles", false, "Flexor damping constant (paper: 30).";
    alpha: 5.0, [0.1, 50.0], "", "Muscles", false, "α: conversion of motor-neuron excitation into muscle strength (paper: 5).";
    mass_scale: 1.0, [0.1, 3.0], "", "Muscles", false, "Multiplies every segment's mass (load and inertia).";
    gravity: 9.81, [0.0, 30.0], "m/s²", "Muscles", false, "g (paper: 9.81).";
    tone: 0.6, [0.05, 1.0], "", "Spinal cord", false,
        "Co-contraction: E + F of every muscle pair; higher is stiffer.";
    motor_time_constant: 0.02, [0.001, 0.2], "s", "Spinal cord", false,
        "Membrane time constant of the motor neurons (leaky integrators).";
}

/// Why a parameter value is refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("unknown parameter `{name}`; valid names: {valid}")]
    Unknown { name: String, valid: String },
    #[error("{name} = {value} is out of range: valid range [{min}, {max}]{unit}")]
    OutOfRange {
        name: String,
        value: f64,
        min: f64,
        max: f64,
        unit: String,
    },
    #[error("`{text}` is not `name=value` with a number")]
    Malformed { text: String },
    #[error("{name} = {value} is not one of its choices: {choices}")]
    NotAChoice {
        name: String,
        value: f64,
        choices: String,
    },
}

/// Parameters that take one of a few values, with the words `--set` also accepts for them.
pub const CHOICES: &[(&str, &[(&str, f64)])] =
    &[("epsilon_mode", &[("fixed", 0.0), ("adaptive", 1.0)])];

/// The spec of a parameter by name.
pub fn spec(name: &str) -> Option<&'static ParamSpec> {
    PARAMETERS.iter().find(|p| p.name == name)
}

fn valid_names() -> String {
    PARAMETERS
        .iter()
        .map(|p| p.name)
        .collect::<Vec<_>>()
        .join(", ")
}

impl Params {
    /// Set a parameter, refusing unknown names and values outside the valid range.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let spec = spec(name).ok_or_else(|| ParamError::Unknown {
            name: name.to_string(),
            valid: valid_names(),
        })?;
        if !value.is_finite() || value < spec.min || value > spec.max {
            return Err(ParamError::OutOfRange {
                name: name.to_string(),
                value,
                min: spec.min,
                max: spec.max,
                unit: if spec.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", spec.unit)
                },
            });
        }
        if let Some((_, choices)) = CHOICES.iter().find(|(n, _)| *n == name)
            && !choices.iter().any(|&(_, v)| v == value)
        {
            return Err(ParamError::NotAChoice {
                name: name.to_string(),
                value,
                choices: choices
                    .iter()
                    .map(|(word, v)| format!("{v} ({word})"))
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
        *self.get_mut(name).expect("spec and struct agree") = value;
        Ok(())
    }

    /// The cerebellum's links have adaptive windows.
    pub fn adaptive_epsilon(&self) -> bool {
        self.epsilon_mode == 1.0
    }

    /// Apply `name=value`.
    pub fn apply_assignment(&mut self, text: &str) -> Result<(), ParamError> {
        let (name, value) = text.split_once('=').ok_or_else(|| ParamError::Malformed {
            text: text.to_string(),
        })?;
        let word = CHOICES
            .iter()
            .find(|(n, _)| *n == name.trim())
            .and_then(|(_, c)| c.iter().find(|(w, _)| *w == value.trim()))
            .map(|&(_, v)| v);
        let value: f64 = match word {
            Some(v) => v,
            None => value.trim().parse().map_err(|_| ParamError::Malformed {
                text: text.to_string(),
            })?,
        };
        self.set(name.trim(), value)
    }

    /// Check every value against its range.
    pub fn validate(&self) -> Result<(), ParamError> {
        for p in PARAMETERS {
            let mut copy = self.clone();
            copy.set(p.name, self.get(p.name).unwrap())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_specs() {
        let p = Params::default();
        p.validate().unwrap();
        for s in PARAMETERS {
            assert_eq!(p.get(s.name), Some(s.default));
            assert!(s.min <= s.default && s.default <= s.max, "{}", s.name);
        }
    }

    #[test]
    fn set_refuses_out_of_range_and_unknown() {
        let mut p = Params::default();
        let e = p.set("epsilon", -0.1).unwrap_err();
        assert!(e.to_string().contains("[0.001, 1]"), "{e}");
        assert!(p.set("theta", 0.5).is_err());
        assert!(p.set("theta", f64::NAN).is_err());
        assert!(p.set("alpha", f64::INFINITY).is_err());
        let e = p.set("epsilonn", 0.1).unwrap_err();
        assert!(e.to_string().contains("epsilon, theta"), "{e}");
        p.apply_assignment("epsilon=0.05").unwrap();
        assert_eq!(p.epsilon, 0.05);
        assert!(p.apply_assignment("epsilon").is_err());
        assert!(p.apply_assignment("epsilon=abc").is_err());
    }

    #[test]
    fn epsilon_mode_is_a_choice_by_number_or_word() {
        let mut p = Params::default();
        assert!(!p.adaptive_epsilon());
        p.apply_assignment("epsilon_mode=adaptive").unwrap();
        assert!(p.adaptive_epsilon());
        p.apply_assignment("epsilon_mode=0").unwrap();
        assert!(!p.adaptive_epsilon());
        let e = p.set("epsilon_mode", 0.5).unwrap_err();
        assert!(e.to_string().contains("1 (adaptive)"), "{e}");
        assert!(p.apply_assignment("epsilon_mode=sometimes").is_err());
    }
}
