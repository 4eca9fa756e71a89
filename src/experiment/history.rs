//! The lab's bounded history of the last two minutes of every signal it plots (a ring per signal), and
//! its CSV export.

use std::collections::VecDeque;

use super::recorder::Frame;
use crate::plan::Phase;
use crate::schedule::TICK_SECONDS;

/// Bounded history for the lab: the last [`History::CAPACITY`] ticks.
#[derive(Clone, Debug, Default)]
pub struct History {
    pub ticks: VecDeque<u64>,
    pub motor: [VecDeque<Vec<f32>>; 2],
    pub angles: [VecDeque<Vec<f32>>; 2],
    pub tc_cells: VecDeque<Vec<f32>>,
    pub gate: VecDeque<bool>,
    pub phase: VecDeque<Phase>,
}

impl History {
    /// 120 s at 100 ticks per second.
    pub const CAPACITY: usize = 12_000;

    pub(super) fn push(&mut self, frame: &Frame, tc: Vec<f32>, gate: bool, phase: Phase) {
        if self.ticks.len() == Self::CAPACITY {
            self.ticks.pop_front();
            for k in 0..2 {
                self.motor[k].pop_front();
                self.angles[k].pop_front();
            }
            self.tc_cells.pop_front();
            self.gate.pop_front();
            self.phase.pop_front();
        }
        self.ticks.push_back(frame.tick);
        for k in 0..2 {
            self.motor[k].push_back(frame.motor[k].iter().map(|&v| v as f32).collect());
            self.angles[k].push_back(frame.angles[k].iter().map(|&v| v as f32).collect());
        }
        self.tc_cells.push_back(tc);
        self.gate.push_back(gate);
        self.phase.push_back(phase);
    }

    pub fn len(&self) -> usize {
        self.ticks.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ticks.is_empty()
    }
}

/// What a history export holds (the channels a plot shows).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum HistorySeries {
    /// Motor neurons by muscle index, each of both avatars.
    Motor(Vec<usize>),
    /// TC cells by index.
    Cells(Vec<usize>),
    /// The attention gate and the drive's phase.
    Gate,
}

impl History {
    /// The history as CSV: a `# about` line, a header (`time` and the channels, named by
    /// `muscle_names` / `cell_names`), then one row per recorded tick. A channel a row does not hold is
    /// left empty. Returns the text and the number of rows.
    pub fn csv(
        &self,
        series: &HistorySeries,
        muscle_names: &[String],
        cell_names: &[String],
        about: &str,
    ) -> (String, usize) {
        let name = |names: &[String], i: usize| names.get(i).cloned().unwrap_or(format!("#{i}"));
        let mut out = format!("# {about}\ntime");
        match series {
            HistorySeries::Motor(muscles) => {
                for &m in muscles {
                    out.push_str(&format!(
                        ",imitatee.{0},imitator.{0}",
                        name(muscle_names, m)
                    ));
                }
            }
            HistorySeries::Cells(cells) => {
                for &c in cells {
                    out.push_str(&format!(",{}", name(cell_names, c)));
                }
            }
            HistorySeries::Gate => out.push_str(",attention_gate,phase"),
        }
        out.push('\n');
        let value = |row: Option<&Vec<f32>>, i: usize| {
            row.and_then(|r| r.get(i))
                .map(|v| v.to_string())
                .unwrap_or_default()
        };
        for k in 0..self.len() {
            out.push_str(&(self.ticks[k] as f64 * TICK_SECONDS).to_string());
            match series {
                HistorySeries::Motor(muscles) => {
                    for &m in muscles {
                        out.push(',');
                        out.push_str(&value(self.motor[0].get(k), m));
                        out.push(',');
                        out.push_str(&value(self.motor[1].get(k), m));
                    }
                }
                HistorySeries::Cells(cells) => {
                    for &c in cells {
                        out.push(',');
                        out.push_str(&value(self.tc_cells.get(k), c));
                    }
                }
                HistorySeries::Gate => out.push_str(&format!(
                    ",{},{}",
                    u8::from(self.gate.get(k).copied().unwrap_or(false)),
                    self.phase.get(k).map(|p| p.name()).unwrap_or("")
                )),
            }
            out.push('\n');
        }
        (out, self.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_is_bounded() {
        let mut h = History::default();
        let f = Frame {
            tick: 0,
            motor: [vec![0.0; 4], vec![0.0; 4]],
            angles: [vec![0.0; 2], vec![0.0; 2]],
        };
        for t in 0..(History::CAPACITY + 500) {
            let mut g = f.clone();
            g.tick = t as u64;
            h.push(&g, vec![], false, Phase::Idle);
        }
        assert_eq!(h.len(), History::CAPACITY);
        assert_eq!(h.ticks.front().copied(), Some(500));
    }

    #[test]
    fn an_export_never_panics_on_short_rows() {
        let mut h = History::default();
        // a tick recorded with no motor neurons at all (an empty vector)
        let f = Frame {
            tick: 3,
            motor: [vec![], vec![0.5; 4]],
            angles: [vec![], vec![]],
        };
        h.push(&f, vec![0.25], true, Phase::Observe);
        let names: Vec<String> = (0..4).map(|i| format!("m{i}")).collect();
        let (text, rows) = h.csv(&HistorySeries::Motor(vec![1, 9]), &names, &[], "test");
        assert_eq!(rows, 1);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "# test");
        assert_eq!(
            lines[1],
            "time,imitatee.m1,imitator.m1,imitatee.#9,imitator.#9"
        );
        assert_eq!(lines[2], "0.03,,0.5,,");
        let (text, _) = h.csv(&HistorySeries::Gate, &[], &[], "g");
        assert!(text.ends_with("0.03,1,observe\n"), "{text}");
    }
}
