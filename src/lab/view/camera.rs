//! The orbiting camera: left drag orbits, right or middle drag (or shift + left) pans, the wheel zooms —
//! only for pointer input that starts inside the 3D view and that egui does not take (a drag begun on a
//! panel, the wheel over a panel or a window, never reach the camera). "Frame the avatars" puts both
//! back in view.

use bevy::input::mouse::AccumulatedMouseScroll;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

use crate::body::{Avatar, SegmentPose};
use crate::lab::state::LabIntent;

/// The orbiting camera.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct OrbitCamera {
    pub target: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            target: Vec3::new(0.0, 0.95, 0.0),
            yaw: 0.0,
            pitch: 0.15,
            distance: 5.0,
        }
    }
}

impl OrbitCamera {
    pub fn transform(&self) -> Transform {
        let offset = Quat::from_euler(EulerRot::YXZ, self.yaw, -self.pitch, 0.0)
            * Vec3::new(0.0, 0.0, self.distance);
        Transform::from_translation(self.target + offset).looking_at(self.target, Vec3::Y)
    }
}

/// Nearest and farthest zoom (m).
pub const DISTANCE_RANGE: (f32, f32) = (0.5, 30.0);

/// The camera that shows every point, from the front a little above (as at start): aimed at the centre
/// of their bounding box, far enough that a sphere around it fits the narrower field of view (vertical
/// `fov_y`, width/height `aspect`), with a margin.
pub fn framing(points: &[Vec3], fov_y: f32, aspect: f32) -> OrbitCamera {
    let home = OrbitCamera::default();
    let Some(first) = points.first() else {
        return home;
    };
    let (lo, hi) = points
        .iter()
        .fold((*first, *first), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let centre = (lo + hi) / 2.0;
    let radius = ((hi - lo).length() / 2.0).max(0.3);
    let fov_x = 2.0 * ((fov_y / 2.0).tan() * aspect.max(0.1)).atan();
    let half = fov_y.min(fov_x) / 2.0;
    let distance = (1.15 * radius / half.sin()).clamp(DISTANCE_RANGE.0, DISTANCE_RANGE.1);
    OrbitCamera {
        target: centre,
        distance,
        ..home
    }
}

/// Where the 3D view is and whether the pointer is free for it (written by the layout every frame).
#[derive(Resource, Debug, Default, Clone, Copy)]
pub struct ViewportArea {
    /// The 3D view's rectangle in logical window coordinates.
    pub rect: Option<Rect>,
    /// egui neither uses the pointer nor has a window or popup under it.
    pub pointer_free: bool,
}

/// Which button's drag the camera follows (one that was pressed inside the 3D view), and where the
/// cursor was last frame: a drag moves the camera by the cursor's own motion in the window.
#[derive(Default)]
pub struct Grab {
    button: Option<MouseButton>,
    cursor: Option<Vec2>,
}

#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
pub fn orbit(
    buttons: Res<ButtonInput<MouseButton>>,
    keys: Res<ButtonInput<KeyCode>>,
    scroll: Res<AccumulatedMouseScroll>,
    area: Res<ViewportArea>,
    window: Query<&Window, With<PrimaryWindow>>,
    mut cameras: Query<(&mut OrbitCamera, &mut Transform)>,
    limbs: Res<super::drag::LimbDrag>,
    mut grab: Local<Grab>,
) {
    let Ok((mut orbit, mut transform)) = cameras.single_mut() else {
        return;
    };
    let cursor = window.single().ok().and_then(Window::cursor_position);
    let delta = match (grab.cursor, cursor) {
        (Some(a), Some(b)) => b - a,
        _ => Vec2::ZERO,
    };
    grab.cursor = cursor;
    let grab = &mut grab.button;
    let in_view = area.pointer_free && cursor.zip(area.rect).is_some_and(|(p, r)| r.contains(p));
    // a press on a limb is the teacher's, not the camera's; so is the wheel over a twistable segment
    let on_limb = limbs.dragging();
    let twisting = limbs.twistable;
    for b in [MouseButton::Left, MouseButton::Right, MouseButton::Middle] {
        if buttons.just_pressed(b)
            && grab.is_none()
            && in_view
            && !(on_limb && b == MouseButton::Left)
        {
            *grab = Some(b);
        }
    }
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    // the motion of the frame the button is released in still belongs to the drag
    let held = grab.filter(|&b| buttons.pressed(b) || buttons.just_released(b));
    if grab.is_some_and(|b| !buttons.pressed(b)) {
        *grab = None;
    }
    match held {
        Some(MouseButton::Left) if !shift => {
            orbit.yaw -= delta.x * 0.006;
            orbit.pitch = (orbit.pitch + delta.y * 0.006).clamp(-1.4, 1.4);
        }
        Some(_) => {
            let (right, up) = (transform.right(), transform.up());
            let scale = orbit.distance * 0.0015;
            orbit.target += (-delta.x * scale) * right + (delta.y * scale) * up;
        }
        None => {}
    }
    if in_view && scroll.delta.y != 0.0 && !twisting {
        orbit.distance = (orbit.distance * (1.0 - scroll.delta.y * 0.1))
            .clamp(DISTANCE_RANGE.0, DISTANCE_RANGE.1);
    }
    let t = orbit.transform();
    if *transform != t {
        *transform = t;
    }
}

/// "Frame the avatars": both avatars' joints in view again.
pub fn frame_avatars(
    mut intents: MessageReader<LabIntent>,
    avatars: Query<&Avatar>,
    poses: Query<&SegmentPose>,
    mut cameras: Query<(&mut OrbitCamera, &Camera, &Projection)>,
) {
    if !intents.read().any(|i| *i == LabIntent::FrameAvatars) {
        return;
    }
    let Ok((mut orbit, camera, projection)) = cameras.single_mut() else {
        return;
    };
    let points: Vec<Vec3> = avatars
        .iter()
        .flat_map(|a| a.segments.iter())
        .filter_map(|&e| poses.get(e).ok())
        .map(|p| Vec3::new(p.origin.x as f32, p.origin.y as f32, p.origin.z as f32))
        .collect();
    let fov = match projection {
        Projection::Perspective(p) => p.fov,
        _ => std::f32::consts::FRAC_PI_4,
    };
    // the view's own shape: the camera draws the whole window, the view is its sub-view's centre
    let aspect = camera
        .sub_camera_view
        .map(|v| v.full_size.as_vec2())
        .or_else(|| camera.logical_viewport_size())
        .map(|s| s.x / s.y.max(1.0))
        .unwrap_or(1.6);
    *orbit = framing(&points, fov, aspect);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framing_shows_every_point() {
        // two avatars, 1.8 m apart, 1.8 m tall
        let points: Vec<Vec3> = (0..=10)
            .flat_map(|k| {
                let y = k as f32 * 0.18;
                [Vec3::new(-0.9, y, 0.0), Vec3::new(0.9, y, 0.0)]
            })
            .collect();
        for aspect in [0.5, 1.0, 2.0] {
            let fov = std::f32::consts::FRAC_PI_4;
            let cam = framing(&points, fov, aspect);
            assert!((cam.target - Vec3::new(0.0, 0.9, 0.0)).length() < 1e-5);
            let t = cam.transform();
            let half_y = (fov / 2.0).tan();
            let half_x = half_y * aspect;
            for p in &points {
                let local = t.compute_affine().inverse().transform_point3(*p);
                let depth = -local.z;
                assert!(depth > 0.0, "in front");
                assert!(local.x.abs() / depth < half_x && local.y.abs() / depth < half_y);
            }
        }
        // far-away points are brought back, and nothing to frame keeps the home view
        let far = framing(&[Vec3::splat(50.0), Vec3::splat(51.0)], 0.8, 1.5);
        assert!(far.target.x > 49.0 && far.distance <= DISTANCE_RANGE.1);
        assert_eq!(framing(&[], 0.8, 1.5), OrbitCamera::default());
    }
}
