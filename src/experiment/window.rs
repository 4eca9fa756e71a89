//! The recorded windows the measures compare: one observed repetition of the imitatee and one
//! reproduction of the imitator, held in memory as flat `f32` tracks (a tick is one row) with a cap on
//! their length, so that a long run's memory stays flat whatever its phases last.

/// Most ticks a window holds: 120 s. A longer repetition is measured over its first two minutes.
pub const MAX_WINDOW_TICKS: usize = 12_000;

/// A matrix of `f32`, one row of `width` values per tick.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track {
    width: usize,
    data: Vec<f32>,
}

impl Track {
    /// Append a row (the first row fixes the width; a row of another width is padded or cut).
    pub fn push(&mut self, row: &[f64]) {
        if self.data.is_empty() {
            self.width = row.len();
        }
        let w = self.width;
        self.data.extend(row.iter().take(w).map(|&v| v as f32));
        self.data
            .extend(std::iter::repeat_n(0.0, w.saturating_sub(row.len())));
    }

    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.width).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `k`.
    pub fn row(&self, k: usize) -> &[f32] {
        &self.data[k * self.width..(k + 1) * self.width]
    }

    /// Every row as `f64` (for the measures).
    pub fn rows(&self) -> Vec<Vec<f64>> {
        (0..self.len())
            .map(|k| self.row(k).iter().map(|&v| v as f64).collect())
            .collect()
    }

    /// Forget the rows, keep the allocation.
    pub fn clear(&mut self) {
        self.data.clear();
    }
}

/// One avatar's take over a window of ticks: its motor neurons and joint angles, and for the imitatee's
/// demonstration the angles the imitator's temporal cortex perceived.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Take {
    /// The tick of the first row.
    pub start_tick: u64,
    /// Motor neurons (each DOF's flexor then extensor).
    pub motor: Track,
    /// Joint angles (rad, DOF order).
    pub angles: Track,
    /// The perceived joint angles (rad; the demonstration only).
    pub perceived: Track,
}

impl Take {
    /// Ticks recorded.
    pub fn len(&self) -> usize {
        self.angles.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Start again at `tick`.
    pub fn restart(&mut self, tick: u64) {
        self.start_tick = tick;
        self.motor.clear();
        self.angles.clear();
        self.perceived.clear();
    }

    /// Record one tick (`perceived` empty when not recorded), unless the window is at its cap.
    pub fn push(&mut self, motor: &[f64], angles: &[f64], perceived: &[f64]) {
        if self.len() >= MAX_WINDOW_TICKS {
            return;
        }
        self.motor.push(motor);
        self.angles.push(angles);
        if !perceived.is_empty() {
            self.perceived.push(perceived);
        }
    }
}

/// A window filled tick by tick that replaces the finished one only once complete, so the measures
/// always see the last whole window.
#[derive(Clone, Debug, Default)]
pub struct Latest {
    /// The last complete window.
    pub done: Take,
    /// The one being filled.
    filling: Take,
    /// Ticks the one being filled is to hold.
    target: usize,
    active: bool,
}

impl Latest {
    /// Start filling a window of `ticks` ticks (capped) at `tick`.
    pub fn start(&mut self, tick: u64, ticks: usize) {
        self.filling.restart(tick);
        self.target = ticks.clamp(1, MAX_WINDOW_TICKS);
        self.active = true;
    }

    /// Record a tick into the window being filled; when it is full it becomes the finished one.
    pub fn push(&mut self, motor: &[f64], angles: &[f64], perceived: &[f64]) {
        if !self.active {
            return;
        }
        self.filling.push(motor, angles, perceived);
        if self.filling.len() >= self.target {
            self.finish();
        }
    }

    /// The window being filled ends now (its phase is over): it becomes the finished one if it holds
    /// anything.
    pub fn finish(&mut self) {
        if self.active && !self.filling.is_empty() {
            std::mem::swap(&mut self.done, &mut self.filling);
        }
        self.active = false;
    }

    /// Drop the window being filled (an incomplete repetition).
    pub fn abandon(&mut self) {
        self.active = false;
    }

    pub fn filling(&self) -> bool {
        self.active
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracks_hold_rows() {
        let mut t = Track::default();
        t.push(&[1.0, 2.0]);
        t.push(&[3.0]);
        assert_eq!(t.len(), 2);
        assert_eq!(t.row(1), &[3.0, 0.0]);
        assert_eq!(t.rows(), vec![vec![1.0, 2.0], vec![3.0, 0.0]]);
    }

    #[test]
    fn the_latest_complete_window_is_kept_and_windows_are_capped() {
        let mut l = Latest::default();
        l.start(10, 3);
        for k in 0..5 {
            l.push(&[k as f64], &[k as f64], &[]);
        }
        assert_eq!(l.done.len(), 3, "full at its length");
        assert_eq!(l.done.start_tick, 10);
        // an abandoned window does not replace the finished one
        l.start(20, 3);
        l.push(&[9.0], &[9.0], &[]);
        l.abandon();
        assert_eq!(l.done.angles.row(0), &[0.0]);
        // a window that ends early does (a reproduction stopped)
        l.start(30, 3);
        l.push(&[7.0], &[7.0], &[]);
        l.finish();
        assert_eq!((l.done.len(), l.done.start_tick), (1, 30));
        let mut w = Take::default();
        for _ in 0..MAX_WINDOW_TICKS + 10 {
            w.push(&[0.0], &[0.0], &[0.0]);
        }
        assert_eq!(w.len(), MAX_WINDOW_TICKS);
    }
}
