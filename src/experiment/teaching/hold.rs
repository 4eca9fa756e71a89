//! The teacher's hand on the imitatee: while the drive is in its pose phase the imitatee's spinal
//! postural interneurons hold the teacher's pose — the path a program step takes
//! ([`crate::demonstration::program`]) — and a live recording samples the imitatee every tick.

use bevy::prelude::*;

use super::Teaching;
use crate::body::pose::hold_angle;
use crate::body::spinal_cord::SpinalCord;
use crate::body::{Avatar, Avatars, BodyModel, JointState, MotorNeurons};
use crate::neural::Layers;
use crate::plan::{Drive, Phase};

/// Hold the pose while posing; a phase the drive starts ends the posing.
pub fn hold_pose(
    drive: Res<Drive>,
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    cords: Query<&SpinalCord>,
    mut teaching: ResMut<Teaching>,
    mut layers: Layers,
    mut cells: Local<Vec<f64>>,
) {
    if drive.phase != Phase::Pose {
        if teaching.posing && drive.request.is_none() {
            teaching.posing = false;
            if std::mem::take(&mut teaching.recording) {
                teaching.source = super::Source::Recording;
            }
        }
        return;
    }
    let Some(cord) = avatars.and_then(|a| cords.get(a.imitatee).ok()) else {
        return;
    };
    let sk = &model.skeleton;
    cells.clear();
    cells.resize(2 * sk.dof_count(), 0.0);
    for (d, &q) in teaching.pose.iter().enumerate() {
        hold_angle(sk, &mut cells, d, q);
    }
    layers.set_activities(cord.posture, &cells);
}

/// Sample the imitatee's joint angles into the live recording (after the tick's body update).
pub fn sample_live(
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    segments: Query<(&JointState, &MotorNeurons)>,
    mut teaching: ResMut<Teaching>,
    mut buffers: Local<(Vec<f64>, Vec<f64>)>,
) {
    if !teaching.recording {
        return;
    }
    let Some(a) = avatars.and_then(|a| avatar_q.get(a.imitatee).ok()) else {
        return;
    };
    let (motor, angles) = &mut *buffers;
    crate::experiment::recorder::gather(&model, a, &segments, motor, angles);
    if !teaching.take.push(angles) {
        teaching.recording = false;
        teaching.source = super::Source::Recording;
    }
}
