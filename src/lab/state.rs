//! The lab's own state — what is shown and chosen, never what is simulated — and the read-only view of
//! the simulation that the panels draw from.

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;

use crate::body::BodyModel;
use crate::brain::cerebellum::Cerebellum;
use crate::brain::premotor::Premotor;
use crate::control::ControlStatus;
use crate::drama::DramaNetwork;
use crate::experiment::recorder::Recorder;
use crate::experiment::stage::CurrentScene;
use crate::neural::LayersRead;
use crate::params::Params;
use crate::plan::Drive;
use crate::schedule::{SimClock, SimControl};

/// What the plots show.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotChoice {
    /// Muscles (motor neurons) plotted, by index.
    pub muscles: Vec<usize>,
    /// TC cells plotted, by index.
    pub cells: Vec<usize>,
    pub muscle_filter: String,
    pub cell_filter: String,
    /// Show the last `window_seconds` (else the whole history).
    pub follow: bool,
    pub window_seconds: f64,
}

/// A message of the lab's own (a dialog that could not open, a path refused before it reached the
/// simulation), shown in the status bar until the simulation reports something newer.
#[derive(Clone, Debug, PartialEq)]
pub struct Notice {
    pub text: String,
    pub error: bool,
    /// [`ControlStatus::posted`] when it was posted.
    pub after: u64,
}

/// The UI's own state.
#[derive(Resource, Debug)]
pub struct UiState {
    pub repetitions: u32,
    pub cycles: u32,
    pub step_count: u32,
    pub show_help: bool,
    pub plots: PlotChoice,
    /// The network file of Save / Load (empty: `saves/<scene>.ron`).
    pub network_path: String,
    /// Frames per second, smoothed.
    pub fps: f64,
    /// How fast the simulation really runs, against the speed asked for.
    pub pace: super::panels::status::Pace,
    pub notice: Option<Notice>,
    /// The skill being renamed and the name typed.
    pub renaming: Option<(String, String)>,
    pub teach: super::panels::teach::TeachUi,
}

impl Default for UiState {
    fn default() -> Self {
        let sk = crate::body::skeleton::Skeleton::humanoid();
        let muscles = sk.muscle_names();
        let cells = crate::body::pose::cell_names(&sk);
        let find = |names: &[String], wanted: &[&str]| -> Vec<usize> {
            wanted
                .iter()
                .filter_map(|w| names.iter().position(|n| n == w))
                .collect()
        };
        Self {
            repetitions: 3,
            cycles: 1,
            step_count: 1,
            show_help: false,
            plots: PlotChoice {
                muscles: find(
                    &muscles,
                    &[
                        "left_shoulder.abduction.flexor",
                        "left_elbow.flexion.flexor",
                        "right_hip.flexion.flexor",
                        "right_knee.flexion.flexor",
                    ],
                ),
                cells: find(
                    &cells,
                    &[
                        "left_shoulder.abduction+",
                        "left_elbow.flexion+",
                        "right_hip.flexion+",
                    ],
                ),
                muscle_filter: String::new(),
                cell_filter: String::new(),
                follow: true,
                window_seconds: 12.0,
            },
            network_path: String::new(),
            fps: 0.0,
            pace: Default::default(),
            notice: None,
            renaming: None,
            teach: Default::default(),
        }
    }
}

impl UiState {
    /// Post a lab notice (shown until the simulation reports something newer).
    pub fn notify(&mut self, status: &ControlStatus, text: impl Into<String>, error: bool) {
        self.notice = Some(Notice {
            text: text.into(),
            error,
            after: status.posted,
        });
    }

    /// The file Save and Ctrl+S write: the typed path, else `saves/<scene>.ron`.
    pub fn network_target(&self, scene: Option<&CurrentScene>) -> std::path::PathBuf {
        if self.network_path.trim().is_empty() {
            let stem = scene
                .map(CurrentScene::stem)
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| "network".into());
            std::path::PathBuf::from(format!("saves/{stem}.ron"))
        } else {
            std::path::PathBuf::from(self.network_path.trim())
        }
    }
}

/// The lab's own intents (what a key or a button asks of the lab itself, not of the simulation).
#[derive(Message, Clone, Debug, PartialEq)]
pub enum LabIntent {
    ToggleHelp,
    /// Put both avatars back in the 3D view.
    FrameAvatars,
    /// Ask for a file (typed, or with the desktop's file dialog where there is one).
    AskForFile(crate::lab::dialogs::FilePurpose),
}

/// The simulation's state the panels show (read only).
#[derive(SystemParam)]
pub struct SimView<'w> {
    pub time: Res<'w, Time<Real>>,
    pub clock: Res<'w, SimClock>,
    pub drive: Res<'w, Drive>,
    pub control: Res<'w, SimControl>,
    pub params: Res<'w, Params>,
    pub status: Res<'w, ControlStatus>,
    pub recorder: Res<'w, Recorder>,
    pub model: Res<'w, BodyModel>,
    pub scene: Option<Res<'w, CurrentScene>>,
    pub teaching: Res<'w, crate::experiment::teaching::Teaching>,
    pub judgement: Res<'w, crate::experiment::teaching::judge::Judgement>,
}

/// The imitator's learned networks as the panels show them.
#[derive(SystemParam)]
pub struct NetworkView<'w, 's> {
    pub premotor: Query<'w, 's, (Entity, &'static Premotor, &'static DramaNetwork)>,
    pub cerebellum:
        Query<'w, 's, (Entity, &'static Cerebellum, &'static DramaNetwork), Without<Premotor>>,
    pub layers: LayersRead<'w, 's>,
    pub recognition: Res<'w, crate::brain::mirror::Recognition>,
}

/// An egui colour for a Bevy colour.
pub fn color32(c: Color) -> bevy_egui::egui::Color32 {
    let s = c.to_srgba();
    bevy_egui::egui::Color32::from_rgb(
        (s.red * 255.0) as u8,
        (s.green * 255.0) as u8,
        (s.blue * 255.0) as u8,
    )
}

/// The colour of error text.
pub const ERROR_COLOR: bevy_egui::egui::Color32 = bevy_egui::egui::Color32::from_rgb(240, 90, 80);
