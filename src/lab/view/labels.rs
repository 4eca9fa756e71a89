//! "imitatee" and "imitator" above each avatar's head, kept apart when the avatars are close on screen
//! (a far camera).

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};

use super::avatars::{IMITATEE_COLOR, IMITATOR_COLOR};
use super::camera::OrbitCamera;
use crate::body::{Avatar, Avatars, BodyModel, Role, SegmentPose};
use crate::lab::state::color32;

/// Horizontal centres for two labels of widths `wa` (the left one) and `wb` anchored at `a` ≤ `b` that
/// do not overlap: where they would, both move apart symmetrically about their midpoint, leaving `gap`.
pub fn separate(a: f32, b: f32, wa: f32, wb: f32, gap: f32) -> (f32, f32) {
    let need = (wa + wb) / 2.0 + gap;
    if b - a >= need {
        return (a, b);
    }
    let mid = (a + b) / 2.0;
    (mid - need / 2.0, mid + need / 2.0)
}

pub fn overlay_labels(
    mut contexts: EguiContexts,
    model: Res<BodyModel>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    poses: Query<&SegmentPose>,
    camera: Query<(&Camera, &GlobalTransform), With<OrbitCamera>>,
) -> Result {
    let ctx = contexts.ctx_mut()?;
    let (Some(avatars), Ok((camera, cam_t))) = (avatars, camera.single()) else {
        return Ok(());
    };
    let Some(head) = model.skeleton.segment_index("head") else {
        return Ok(());
    };
    let font = egui::FontId::proportional(16.0);
    let mut placed = Vec::new();
    for (role, color, text) in [
        (Role::Imitatee, IMITATEE_COLOR, "imitatee (demonstrator)"),
        (Role::Imitator, IMITATOR_COLOR, "imitator (learner)"),
    ] {
        let Some(pose) = avatar_q
            .get(avatars.get(role))
            .ok()
            .and_then(|a| poses.get(a.segments[head]).ok())
        else {
            continue;
        };
        let top = pose.origin + pose.rotation * nalgebra::Vector3::new(0.0, 0.32, 0.0);
        let world = Vec3::new(top.x as f32, top.y as f32, top.z as f32);
        if let Ok(p) = camera.world_to_viewport(cam_t, world) {
            let galley =
                ctx.fonts_mut(|f| f.layout_no_wrap(text.to_string(), font.clone(), color32(color)));
            placed.push((p, galley));
        }
    }
    if let [(a, ga), (b, gb)] = placed.as_mut_slice() {
        let (wa, wb) = (ga.size().x, gb.size().x);
        let (xa, xb) = if a.x <= b.x {
            separate(a.x, b.x, wa, wb, 8.0)
        } else {
            let (xb, xa) = separate(b.x, a.x, wb, wa, 8.0);
            (xa, xb)
        };
        a.x = xa;
        b.x = xb;
    }
    let painter = ctx.layer_painter(egui::LayerId::new(
        egui::Order::Foreground,
        egui::Id::new("labels"),
    ));
    for (p, galley) in placed {
        let size = galley.size();
        painter.galley(
            egui::pos2(p.x - size.x / 2.0, p.y - size.y),
            galley,
            egui::Color32::WHITE,
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_never_overlap() {
        for (a, b) in [(100.0, 400.0), (300.0, 310.0), (200.0, 200.0), (0.0, 50.0)] {
            let (xa, xb) = separate(a, b, 180.0, 140.0, 8.0);
            assert!(xb - xa >= 160.0 + 8.0 - 1e-3, "{a} {b}: {xa} {xb}");
            assert!(((xa + xb) / 2.0 - (a + b) / 2.0).abs() < 1e-3 || (xa, xb) == (a, b));
        }
        // far enough apart: unchanged
        assert_eq!(separate(100.0, 400.0, 180.0, 140.0, 8.0), (100.0, 400.0));
    }
}
