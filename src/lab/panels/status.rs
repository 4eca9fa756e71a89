//! The status bar (always visible, at the window's foot: the latest message, an error in red, the
//! frame rate, and a warning when the simulation cannot keep the speed asked for) and the log of
//! recent messages.

use bevy_egui::egui;

use crate::control::ControlStatus;
use crate::lab::state::{ERROR_COLOR, UiState};

/// The latest message: the lab's own notice if it is newer than the simulation's last line.
pub fn latest<'a>(state: &'a UiState, status: &'a ControlStatus) -> Option<(&'a str, bool)> {
    match (&state.notice, status.log.back()) {
        (Some(n), _) if n.after >= status.posted => Some((n.text.as_str(), n.error)),
        (_, Some(line)) => Some((line.text.as_str(), line.error)),
        (Some(n), None) => Some((n.text.as_str(), n.error)),
        (None, None) => None,
    }
}

/// How fast the simulation runs in real time, measured over windows of a second of running. Bevy's
/// fixed step catches up when frames are slow, up to a quarter of a second per frame; beyond that
/// (or when the ticks themselves take longer than real time) the simulation falls behind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pace {
    real: f64,
    simulated: f64,
    last_tick: u64,
    /// Simulated seconds per real second over the last whole window (None: not running).
    pub achieved: Option<f64>,
}

impl Pace {
    /// A frame of `real_dt` seconds after which the clock is at `tick`.
    pub fn frame(&mut self, real_dt: f64, tick: u64, running: bool) {
        if !running || tick < self.last_tick {
            // paused, or a new scene's clock: start afresh
            *self = Pace {
                last_tick: tick,
                ..Default::default()
            };
            return;
        }
        self.simulated += (tick - self.last_tick) as f64 * crate::schedule::TICK_SECONDS;
        self.last_tick = tick;
        self.real += real_dt.max(0.0);
        if self.real >= 1.0 {
            self.achieved = Some(self.simulated / self.real);
            self.real = 0.0;
            self.simulated = 0.0;
        }
    }

    /// A warning when the simulation ran more than 5 % slower than `speed` asks.
    pub fn behind(&self, speed: f64) -> Option<String> {
        let achieved = self.achieved?;
        (speed > 0.0 && achieved < 0.95 * speed).then(|| {
            format!("the simulation cannot keep up: {achieved:.2}× real time of the {speed}× asked")
        })
    }
}

/// The bar.
pub fn bar(ui: &mut egui::Ui, state: &UiState, status: &ControlStatus) {
    ui.horizontal(|ui| {
        ui.label(format!("{:.0} fps", state.fps))
            .on_hover_text("frames per second the lab draws");
        ui.separator();
        if let Some(warning) = state.pace.behind(status.speed) {
            ui.colored_label(ERROR_COLOR, warning).on_hover_text(
                "frames or ticks take longer than real time allows; lower the speed",
            );
            ui.separator();
        }
        match latest(state, status) {
            Some((text, true)) => {
                ui.colored_label(ERROR_COLOR, text);
            }
            Some((text, false)) => {
                ui.label(text);
            }
            None => {
                ui.weak("ready");
            }
        }
    });
}

/// The log: the last lines, newest first.
pub fn log(ui: &mut egui::Ui, status: &ControlStatus) {
    for line in status.log.iter().rev().take(8) {
        if line.error {
            ui.colored_label(ERROR_COLOR, &line.text);
        } else {
            ui.label(&line.text);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falling_behind_the_speed_asked_is_reported() {
        let mut p = Pace::default();
        // 5 frames a second, 20 ticks each: real time at 1×
        for k in 1..=10 {
            p.frame(0.2, 20 * k, true);
        }
        assert_eq!(p.behind(1.0), None);
        assert!(p.behind(2.0).is_some(), "2× asked, 1× achieved");
        // frames of 0.5 s of which only 0.25 s is simulated (Bevy's catch-up limit)
        for k in 1..=4 {
            p.frame(0.5, 200 + 25 * k, true);
        }
        let w = p.behind(1.0).expect("behind");
        assert!(w.contains("0.50×"), "{w}");
        // pausing forgets it
        p.frame(0.1, 300, false);
        assert_eq!(p.behind(1.0), None);
    }
}
