//! *Compare*: while the imitator reproduces a skill, the posture the imitatee demonstrated at the same
//! moment of its last observed repetition is drawn over the imitator as a translucent stick figure, so
//! a teacher sees where the reproduction departs from the lesson.

use bevy::prelude::*;

use crate::body::kinematics::forward;
use crate::body::{Avatar, Avatars, BodyModel};
use crate::experiment::recorder::Recorder;
use crate::lab::state::UiState;
use crate::plan::{Drive, Phase};

/// The ghost's colour: the imitatee's blue, translucent.
pub const GHOST_COLOR: Color = Color::srgba(0.45, 0.65, 1.0, 0.55);

pub fn draw_ghost(
    ui: Res<UiState>,
    drive: Res<Drive>,
    recorder: Res<Recorder>,
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    mut gizmos: Gizmos,
) {
    if !ui.teach.ghost || drive.phase != Phase::Reproduce {
        return;
    }
    let Some(take) = recorder.skills.get(drive.skill).map(|t| &t.demonstration) else {
        return;
    };
    if take.angles.is_empty() {
        return;
    }
    let Some(placement) = avatars
        .and_then(|a| avatar_q.get(a.imitator).ok())
        .map(|a| a.placement)
    else {
        return;
    };
    let k = (drive.phase_ticks() as usize % take.angles.len().max(1)).min(take.angles.len() - 1);
    let angles: Vec<f64> = take.angles.row(k).iter().map(|&v| v as f64).collect();
    let sk = &model.skeleton;
    let pose = forward(sk, &placement, &angles);
    let v = |p: nalgebra::Vector3<f64>| Vec3::new(p.x as f32, p.y as f32, p.z as f32);
    for (s, seg) in sk.segments.iter().enumerate() {
        let from = pose.origin[s];
        let to = pose.point(s, &seg.end);
        gizmos.line(v(from), v(to), GHOST_COLOR);
        if let Some(p) = seg.parent
            && s > 0
        {
            gizmos.line(v(pose.origin[p]), v(from), GHOST_COLOR);
        }
    }
}
