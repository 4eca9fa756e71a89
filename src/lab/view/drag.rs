//! Posing in the 3D view: press on the imitatee's hand, foot, elbow, knee or head and drag it; the
//! wheel over a segment turns its twist DOF. Bevy's mesh picking finds the segment under the pointer,
//! and only where no panel is (the layout's [`ViewportArea`]: egui neither uses the pointer nor has a
//! window there), so a click on a panel never reaches the view. The dragged point
//! moves on the plane through it facing the camera, and each new position is a
//! [`TeachCommand::Drag`], which solves IK on the limb's chain ([`crate::body::ik`]). A press on empty
//! space is the camera's (orbit, pan), as is the wheel anywhere else.

use bevy::input::mouse::AccumulatedMouseScroll;
use bevy::picking::mesh_picking::ray_cast::{MeshRayCast, MeshRayCastSettings};
use bevy::picking::pointer::{PointerAction, PointerButton, PointerInput};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;

use super::camera::{OrbitCamera, ViewportArea};
use crate::body::ik::{handle_for, handle_position, twist_dof};
use crate::body::{Avatar, Avatars, BodyModel, Segment};
use crate::control::SimCommand;
use crate::experiment::teaching::{TeachCommand, Teaching};

/// The limb being dragged, and the imitatee segment under the pointer.
#[derive(Resource, Debug, Default, Clone)]
pub struct LimbDrag {
    /// The imitatee's segment under the pointer (skeleton index).
    pub hovered: Option<usize>,
    /// The segment under the pointer has a twist DOF (the wheel turns it, not the camera's zoom).
    pub twistable: bool,
    pub active: Option<ActiveDrag>,
}

/// A drag in progress: the segment pressed and the plane the handle moves on.
#[derive(Debug, Clone)]
pub struct ActiveDrag {
    pub segment: usize,
    pub plane_point: Vec3,
    pub plane_normal: Vec3,
    pub last_target: Option<Vec3>,
}

impl LimbDrag {
    /// The camera keeps its hands off the pointer: a limb is dragged.
    pub fn dragging(&self) -> bool {
        self.active.is_some()
    }
}

/// Where a ray meets a plane (in front of the ray's origin), if it does.
pub fn ray_plane(origin: Vec3, direction: Vec3, point: Vec3, normal: Vec3) -> Option<Vec3> {
    let d = direction.dot(normal);
    if d.abs() < 1e-6 {
        return None;
    }
    let t = (point - origin).dot(normal) / d;
    (t > 0.0).then(|| origin + direction * t)
}

#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
pub fn drag_limbs(
    buttons: Res<ButtonInput<MouseButton>>,
    scroll: Res<AccumulatedMouseScroll>,
    area: Res<ViewportArea>,
    model: Res<BodyModel>,
    teaching: Res<Teaching>,
    avatars: Option<Res<Avatars>>,
    avatar_q: Query<&Avatar>,
    mut ray_cast: MeshRayCast,
    mut inputs: MessageReader<PointerInput>,
    parents: Query<&ChildOf>,
    segments: Query<&Segment>,
    window: Query<&Window, With<PrimaryWindow>>,
    cameras: Query<(&Camera, &GlobalTransform), With<OrbitCamera>>,
    mut drag: ResMut<LimbDrag>,
    mut commands: MessageWriter<SimCommand>,
) {
    let Some(avatars) = avatars else { return };
    let sk = &model.skeleton;
    let cursor = window.single().ok().and_then(Window::cursor_position);
    let Ok((camera, cam_transform)) = cameras.single() else {
        return;
    };
    // the imitatee's segment under the pointer, where no panel is: a ray from the camera through the
    // pointer, cast against the imitatee's segment meshes (each a child of its segment entity)
    let imitatee_segment = |mesh: Entity| {
        parents
            .get(mesh)
            .ok()
            .and_then(|p| segments.get(p.parent()).ok())
            .filter(|s| s.avatar == avatars.imitatee)
            .map(|s| s.index)
    };
    let mut segment_at = |at: Option<Vec2>| {
        let ray = at
            .zip(area.rect)
            .filter(|(c, r)| area.pointer_free && r.contains(*c))
            // (the camera takes window coordinates: it draws the whole window, the view through its sub-view)
            .and_then(|(c, _)| camera.viewport_to_world(cam_transform, c).ok())?;
        let only = |e: Entity| imitatee_segment(e).is_some();
        let settings = MeshRayCastSettings::default().with_filter(&only);
        ray_cast
            .cast_ray(ray, &settings)
            .first()
            .and_then(|(e, _)| imitatee_segment(*e))
    };
    drag.hovered = segment_at(cursor);
    // where the button went down (a slow frame may also hold the moves after it)
    let pressed_at = inputs
        .read()
        .find(|i| matches!(i.action, PointerAction::Press(PointerButton::Primary)))
        .map(|i| i.location.position);
    let pressed_on = if buttons.just_pressed(MouseButton::Left) {
        segment_at(pressed_at.or(cursor))
    } else {
        None
    };
    drag.twistable = drag.hovered.is_some_and(|s| twist_dof(sk, s).is_some());
    let placement = avatar_q
        .get(avatars.imitatee)
        .map(|a| a.placement)
        .unwrap_or_default();
    if let Some(s) = pressed_on
        && let Some(handle) = handle_for(sk, s)
    {
        let p = handle_position(sk, &placement, &teaching.pose, &handle);
        drag.active = Some(ActiveDrag {
            segment: s,
            plane_point: Vec3::new(p.x as f32, p.y as f32, p.z as f32),
            plane_normal: cam_transform.forward().as_vec3(),
            last_target: None,
        });
    }
    // (a slow frame may hold the whole drag, press to release: it still ends where the pointer did)
    let releasing = !buttons.pressed(MouseButton::Left);
    if releasing && !buttons.just_released(MouseButton::Left) {
        drag.active = None;
    }
    if let Some(active) = drag.active.as_mut()
        && let Some(cursor) = cursor
        && let Ok(ray) = camera.viewport_to_world(cam_transform, cursor)
        && let Some(target) = ray_plane(
            ray.origin,
            *ray.direction,
            active.plane_point,
            active.plane_normal,
        )
        && active
            .last_target
            .is_none_or(|last| last.distance(target) > 0.002)
    {
        active.last_target = Some(target);
        commands.write(SimCommand::Teach(TeachCommand::Drag {
            segment: sk.segments[active.segment].name.clone(),
            target: [target.x as f64, target.y as f64, target.z as f64],
        }));
    }
    if releasing {
        drag.active = None;
    }
    if scroll.delta.y != 0.0
        && drag.active.is_none()
        && let Some(s) = drag.hovered
        && twist_dof(sk, s).is_some()
    {
        commands.write(SimCommand::Teach(TeachCommand::Twist {
            segment: sk.segments[s].name.clone(),
            degrees: (scroll.delta.y * 5.0) as f64,
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_meets_the_plane_facing_the_camera() {
        let hit = ray_plane(Vec3::new(0.0, 1.0, 5.0), Vec3::NEG_Z, Vec3::ZERO, Vec3::Z).unwrap();
        assert!((hit - Vec3::new(0.0, 1.0, 0.0)).length() < 1e-6);
        assert!(
            ray_plane(Vec3::ZERO, Vec3::X, Vec3::ZERO, Vec3::Z).is_none(),
            "parallel"
        );
        assert!(
            ray_plane(Vec3::new(0.0, 0.0, 5.0), Vec3::Z, Vec3::ZERO, Vec3::Z).is_none(),
            "behind"
        );
    }
}
