//! Screenshot mode (`mimesis lab --screenshot FILE --frames N`): render N frames, report the frame rate
//! and the camera, write the window to a PNG and exit. It says `ready` once the window is up, so that a
//! test can drive it with real input events meanwhile.

use std::path::PathBuf;
use std::time::Instant;

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};

/// Screenshot mode's progress.
#[derive(Resource, Debug)]
struct ScreenshotPlan {
    path: PathBuf,
    frames: u32,
    frame: u32,
    requested_at: Option<u32>,
    started: Option<Instant>,
    /// The process's CPU seconds (every thread, the software rasteriser's too) when the timing started.
    cpu_at_start: Option<f64>,
}

/// Take a screenshot of `path` after `frames` frames.
pub fn plan(app: &mut App, path: PathBuf, frames: u32) {
    app.insert_resource(ScreenshotPlan {
        path,
        frames: frames.max(1),
        frame: 0,
        requested_at: None,
        started: None,
        cpu_at_start: None,
    })
    .add_systems(Last, take_screenshot);
}

/// The frame after which the lab says it is `ready` (for a test driving it from outside).
pub const READY_FRAME: u32 = 10;

/// Where the imitatee's limbs are on the screen (window pixels), for a test that drags them: the
/// forearm's middle (which drags the hand) of each arm.
fn print_limbs(
    model: &crate::body::BodyModel,
    avatars: Option<&crate::body::Avatars>,
    poses: &Query<&crate::body::SegmentPose>,
    avatar_q: &Query<&crate::body::Avatar>,
    camera: &Query<(&Camera, &GlobalTransform), With<crate::lab::view::camera::OrbitCamera>>,
) {
    let (Some(avatars), Ok((cam, at))) = (avatars, camera.single()) else {
        return;
    };
    let Ok(avatar) = avatar_q.get(avatars.imitatee) else {
        return;
    };
    for name in ["right_elbow", "left_elbow"] {
        let Some(s) = model.skeleton.segment_index(name) else {
            continue;
        };
        let Ok(p) = poses.get(avatar.segments[s]) else {
            continue;
        };
        let mid = p.origin + p.rotation * (model.skeleton.segments[s].end * 0.5);
        let world = Vec3::new(mid.x as f32, mid.y as f32, mid.z as f32);
        if let Ok(px) = cam.world_to_viewport(at, world) {
            println!("limb {name}: {:.0} {:.0}", px.x, px.y);
        }
    }
}

/// User plus system CPU seconds of the whole process, from `/proc/self/stat` (Linux; its clock ticks
/// are 1/100 s on every architecture Linux exports `USER_HZ` for).
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the parenthesised command name, which may itself hold spaces
    let rest = &stat[stat.rfind(')')? + 2..];
    let mut fields = rest.split_whitespace().skip(11);
    let user: f64 = fields.next()?.parse().ok()?;
    let system: f64 = fields.next()?.parse().ok()?;
    Some((user + system) / 100.0)
}

/// The frame the frame rate is timed from.
fn timed_from(frames: u32) -> u32 {
    (frames / 2).clamp(2, 30)
}

#[allow(clippy::too_many_arguments)] // a Bevy system: one parameter per resource or query it reads
fn take_screenshot(
    mut commands: Commands,
    mut plan: ResMut<ScreenshotPlan>,
    mut exit: MessageWriter<AppExit>,
    camera: Query<&crate::lab::view::camera::OrbitCamera>,
    cameras: Query<(&Camera, &GlobalTransform), With<crate::lab::view::camera::OrbitCamera>>,
    model: Res<crate::body::BodyModel>,
    avatars: Option<Res<crate::body::Avatars>>,
    poses: Query<&crate::body::SegmentPose>,
    avatar_q: Query<&crate::body::Avatar>,
    teaching: Res<crate::experiment::teaching::Teaching>,
) {
    use std::io::Write as _;
    plan.frame += 1;
    // the frame rate is timed from the frame after the first half (at most 30 frames in), when the
    // shaders are compiled (a software rasteriser spends seconds on them)
    if plan.frame == timed_from(plan.frames) {
        plan.started = Some(Instant::now());
        plan.cpu_at_start = process_cpu_seconds();
    }
    if plan.frame == READY_FRAME.min(plan.frames) {
        print_limbs(&model, avatars.as_deref(), &poses, &avatar_q, &cameras);
        println!("ready");
        let _ = std::io::stdout().flush();
    }
    if plan.frame == plan.frames && plan.requested_at.is_none() {
        let moved: Vec<String> = model
            .skeleton
            .dofs
            .iter()
            .zip(&teaching.pose)
            .filter(|(_, q)| q.abs() > 1e-6)
            .map(|(d, q)| format!("{}={:.1}", d.name, q.to_degrees()))
            .collect();
        println!("pose: {}", moved.join(" "));
        if let Ok(c) = camera.single() {
            println!(
                "camera: target {:.3} {:.3} {:.3}, yaw {:.4}, pitch {:.4}, distance {:.4}",
                c.target.x, c.target.y, c.target.z, c.yaw, c.pitch, c.distance
            );
        }
        if let Some(start) = plan.started {
            let seconds = start.elapsed().as_secs_f64();
            let timed = plan.frames - timed_from(plan.frames);
            // CPU time per frame is the steadier figure on a shared machine, where other guests take
            // wall time from this one
            let cpu = match (plan.cpu_at_start, process_cpu_seconds()) {
                (Some(a), Some(b)) => {
                    format!(", {:.0} ms of CPU per frame", 1e3 * (b - a) / timed as f64)
                }
                _ => String::new(),
            };
            println!(
                "rendered {timed} frames in {seconds:.1} s: {:.1} frames per second{cpu}",
                timed as f64 / seconds.max(1e-9)
            );
        }
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(plan.path.clone()));
        plan.requested_at = Some(plan.frame);
    }
    if let Some(at) = plan.requested_at {
        let written = std::fs::metadata(&plan.path)
            .map(|m| m.len() > 0)
            .unwrap_or(false);
        if written && plan.frame > at + 3 {
            exit.write(AppExit::Success);
        } else if plan.frame > at + 600 {
            eprintln!("error: the screenshot was not written");
            exit.write(AppExit::error());
        }
    }
}
