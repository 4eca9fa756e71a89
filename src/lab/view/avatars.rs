//! Both avatars as shaded segments (hands with fingers) following the body's joint state, and the
//! ground grid.

use std::f32::consts::FRAC_PI_2;

use bevy::prelude::*;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

use crate::body::kinematics::axis_rotation;
use crate::body::{Avatar, BodyModel, JointState, Role, Segment};

/// Avatar colours.
pub const IMITATEE_COLOR: Color = Color::srgb(0.25, 0.45, 0.9);
pub const IMITATOR_COLOR: Color = Color::srgb(0.95, 0.5, 0.15);

fn to_quat(m: &Matrix3<f64>) -> Quat {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m));
    Quat::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize()
}

fn v3(v: &nalgebra::Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// The three meshes every segment is drawn with, each at unit size: all segments of both avatars share
/// them, so the renderer draws each (mesh, colour) pair as one instanced batch — six draws for both
/// avatars instead of one per segment, which is what a software rasteriser (lavapipe) pays for.
#[derive(Clone)]
pub struct Shapes {
    cube: Handle<Mesh>,
    cylinder: Handle<Mesh>,
    sphere: Handle<Mesh>,
}

/// Give every new segment a visible shape: a capsule along the segment (a cylinder between two
/// spheres), a box for the trunk, pelvis, palm and feet, a sphere for the head.
#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
pub fn dress_avatars(
    mut commands: Commands,
    model: Res<BodyModel>,
    avatars: Query<&Avatar>,
    new_segments: Query<(Entity, &Segment), Added<Segment>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<super::flat::FlatMaterial>>,
    mut palette: Local<Option<[Handle<super::flat::FlatMaterial>; 2]>>,
    mut shapes: Local<Option<Shapes>>,
) {
    if new_segments.is_empty() {
        return;
    }
    let palette = palette.get_or_insert_with(|| {
        [IMITATEE_COLOR, IMITATOR_COLOR].map(|c| {
            materials.add(super::flat::FlatMaterial {
                base_color: c.into(),
            })
        })
    });
    let shapes = shapes
        .get_or_insert_with(|| Shapes {
            cube: meshes.add(Cuboid::new(1.0, 1.0, 1.0)),
            cylinder: meshes.add(Cylinder::new(1.0, 1.0).mesh().resolution(10)),
            sphere: meshes.add(Sphere::new(1.0).mesh().uv(10, 6)),
        })
        .clone();
    for (entity, segment) in &new_segments {
        let Ok(avatar) = avatars.get(segment.avatar) else {
            continue;
        };
        let material = palette[usize::from(avatar.role == Role::Imitator)].clone();
        let seg = &model.skeleton.segments[segment.index];
        commands
            .entity(entity)
            .insert((Transform::default(), Visibility::default()));
        if segment.index == 0 {
            commands
                .entity(segment.avatar)
                .insert(Visibility::default());
        }
        for (kind, transform) in parts(seg) {
            let mesh = match kind {
                Part::Cube => shapes.cube.clone(),
                Part::Cylinder => shapes.cylinder.clone(),
                Part::Sphere => shapes.sphere.clone(),
            };
            commands.spawn((
                Mesh3d(mesh),
                MeshMaterial3d(material.clone()),
                transform,
                ChildOf(entity),
            ));
        }
    }
}

/// A unit shape: a 1 m cube, a cylinder of radius 1 and height 1 along y, a sphere of radius 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Part {
    Cube,
    Cylinder,
    Sphere,
}

/// The parts drawn for a segment, placed and sized in its frame.
fn parts(seg: &crate::body::skeleton::Segment) -> Vec<(Part, Transform)> {
    let end = v3(&seg.end);
    let length = end.length();
    let name = seg.name.as_str();
    let box_at = |centre: Vec3, size: Vec3| {
        (
            Part::Cube,
            Transform::from_translation(centre).with_scale(size),
        )
    };
    if name == "head" {
        vec![(
            Part::Sphere,
            Transform::from_translation(Vec3::new(0.0, 0.1, 0.01)).with_scale(Vec3::splat(0.1)),
        )]
    } else if name == "waist" {
        vec![box_at(end * 0.5, Vec3::new(0.32, length * 0.95, 0.18))]
    } else if name == "pelvis" {
        vec![box_at(
            Vec3::new(0.0, 0.03, 0.0),
            Vec3::new(0.3, 0.14, 0.18),
        )]
    } else if name.ends_with("wrist") {
        vec![box_at(end * 0.5, Vec3::new(0.025, length, 0.085))]
    } else if name.ends_with("ankle") {
        vec![box_at(
            Vec3::new(0.0, -0.04, end.z * 0.5),
            Vec3::new(0.09, 0.06, length + 0.06),
        )]
    } else if seg.length < 0.06 {
        // a phalanx is a few pixels wide on screen: a box (12 triangles) draws it as well as a capsule
        let radius = (seg.radius as f32 * 0.8).max(0.006);
        let dir = if length > 0.0 {
            end / length
        } else {
            Vec3::NEG_Y
        };
        vec![(
            Part::Cube,
            Transform::from_translation(end * 0.5)
                .with_rotation(Quat::from_rotation_arc(Vec3::Y, dir))
                .with_scale(Vec3::new(1.6 * radius, length, 1.6 * radius)),
        )]
    } else {
        // a capsule from the joint to the segment's end: a cylinder between two spheres
        let radius = (seg.radius as f32 * 0.8).max(0.006);
        let dir = if length > 0.0 {
            end / length
        } else {
            Vec3::NEG_Y
        };
        let shaft = (length - 2.0 * radius).max(0.001);
        let along = Quat::from_rotation_arc(Vec3::Y, dir);
        vec![
            (
                Part::Cylinder,
                Transform::from_translation(end * 0.5)
                    .with_rotation(along)
                    .with_scale(Vec3::new(radius, shaft, radius)),
            ),
            (
                Part::Sphere,
                Transform::from_translation(dir * radius).with_scale(Vec3::splat(radius)),
            ),
            (
                Part::Sphere,
                Transform::from_translation(end - dir * radius).with_scale(Vec3::splat(radius)),
            ),
        ]
    }
}

/// Every segment's transform from its joint state (the body model is the one source of truth).
pub fn follow_joints(
    model: Res<BodyModel>,
    mut segments: Query<(&Segment, &JointState, &mut Transform)>,
) {
    for (segment, joint, mut transform) in &mut segments {
        let seg = &model.skeleton.segments[segment.index];
        let mut r = Matrix3::identity();
        for (slot, &d) in seg.dofs.iter().enumerate() {
            r *= axis_rotation(&model.skeleton.dofs[d].axis, joint.angle[slot]);
        }
        let t = Transform::from_translation(v3(&seg.offset)).with_rotation(to_quat(&r));
        if *transform != t {
            *transform = t;
        }
    }
}

pub fn draw_ground(mut gizmos: Gizmos) {
    gizmos.grid(
        Isometry3d::new(Vec3::ZERO, Quat::from_rotation_x(FRAC_PI_2)),
        UVec2::new(24, 16),
        Vec2::splat(0.25),
        Color::srgba(0.6, 0.65, 0.7, 0.35),
    );
}
