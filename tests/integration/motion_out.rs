//! Motion out of a run: `demonstration.bvh` and `reproduction.bvh` hold the avatar's own hierarchy and
//! the very angles the avatars had (compared with `joints.csv`, every DOF), come back channel by
//! channel through Mimesis's importer, and the scene `import --scene-out` writes for them runs;
//! `imitation.gif` shows both avatars over time. The lab's *Export motion* writes the same files.

use std::path::Path;

use mimesis::body::skeleton::Skeleton;
use mimesis::demonstration::angles::{self, Avatar};
use mimesis::demonstration::recording;

use crate::common::{mimesis, mimesis_ok, repo, scratch_dir};

/// Every tick's angles of one avatar in a run's `joints.csv` (DOF order, radians).
fn joints_csv(dir: &Path, avatar: Avatar) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(dir.join("joints.csv")).unwrap();
    let r = angles::parse("joints.csv", &text).unwrap();
    angles::to_skeleton(
        "joints.csv",
        r.angles.as_ref().unwrap(),
        avatar,
        &Skeleton::humanoid(),
    )
    .unwrap()
    .0
}

/// The BVH read back by Mimesis's importer: its frame time and its angles, channel by channel.
fn bvh_angles(path: &Path) -> (f64, Vec<Vec<f64>>) {
    let r = recording::load(path, None).unwrap();
    assert_eq!(r.format, recording::Format::Bvh);
    let track = r
        .angles
        .as_ref()
        .expect("the avatar's own hierarchy is read channel by channel");
    assert_eq!(track.columns.len(), 65);
    let (q, mapped) =
        angles::to_skeleton("bvh", track, Avatar::Imitatee, &Skeleton::humanoid()).unwrap();
    assert!(mapped.iter().all(|&m| m), "all 65 DOF determined");
    (r.frame_time, q)
}

/// The largest difference (degrees, over every DOF and frame) between `take` and the rows of `run`
/// it is a window of, at the offset that matches best.
fn worst_at_best_offset(take: &[Vec<f64>], run: &[Vec<f64>]) -> f64 {
    let worst = |o: usize| {
        take.iter()
            .zip(&run[o..])
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0f64, f64::max)
    };
    (0..=run.len() - take.len())
        .map(worst)
        .fold(f64::INFINITY, f64::min)
        .to_degrees()
}

#[test]
fn a_run_s_motion_is_written_as_bvh_and_comes_back_channel_by_channel() {
    let dir = scratch_dir("motion-out");
    mimesis_ok(
        &[
            "run",
            "scenes/sequence1.ron",
            "--out",
            dir.to_str().unwrap(),
        ],
        &repo(),
    );
    for (file, avatar) in [
        ("demonstration.bvh", Avatar::Imitatee),
        ("reproduction.bvh", Avatar::Imitator),
    ] {
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        assert!(text.starts_with("HIERARCHY\nROOT pelvis\n"), "{file}");
        assert!(
            text.contains("JOINT left_thumb_2"),
            "{file}: the fingers are in the hierarchy"
        );
        let (frame_time, take) = bvh_angles(&dir.join(file));
        assert!((frame_time - 0.01).abs() < 1e-9, "100 Hz by default");
        assert!(take.len() > 300, "{file}: {} frames", take.len());
        // the take is the avatar's own motion: every DOF within 0.5° of joints.csv
        let run = joints_csv(&dir, avatar);
        let worst = worst_at_best_offset(&take, &run);
        assert!(worst < 0.5, "{file}: {worst}° off the avatar's angles");
        // … and the take moved (an all-rest file would match any still stretch)
        let range = take
            .iter()
            .map(|q| q.iter().map(|a| a.abs()).fold(0.0, f64::max))
            .fold(0.0, f64::max);
        assert!(range.to_degrees() > 20.0, "{file} does not move");
    }

    // the importer says what it read, and the scene it writes runs
    let scene = dir.join("again.ron");
    let out = mimesis_ok(
        &[
            "import",
            dir.join("demonstration.bvh").to_str().unwrap(),
            "--scene-out",
            scene.to_str().unwrap(),
        ],
        &repo(),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("channel by channel: 65 of the avatar's 65 DOF"),
        "{text}"
    );
    let out = mimesis_ok(&["run", scene.to_str().unwrap()], &repo());
    let metrics: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        metrics["steps_demonstrated"].as_u64().unwrap() >= 2,
        "{metrics}"
    );

    // the GIF: both avatars side by side, 25 fps
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(dir.join("imitation.gif")).unwrap())
        .unwrap();
    let (w, h) = (decoder.width() as usize, decoder.height() as usize);
    let mut canvas = vec![0u8; w * h * 4];
    let mut frames = 0;
    let mut first = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!(f.delay, 4, "25 fps");
        let (l, t, fw) = (f.left as usize, f.top as usize, f.width as usize);
        for (k, px) in f.buffer.chunks(4).enumerate() {
            let o = ((t + k / fw) * w + l + k % fw) * 4;
            canvas[o..o + 4].copy_from_slice(px);
        }
        if frames == 0 {
            first = canvas.clone();
        }
        frames += 1;
    }
    assert!(frames >= 75, "{frames} frames: a few seconds");
    assert_ne!(first, canvas, "the avatars move");
    // blue imitatee on the left, orange imitator on the right
    let count = |x0: usize, x1: usize, wanted: fn(&[u8]) -> bool| {
        (0..h)
            .flat_map(|y| (x0..x1).map(move |x| (y * w + x) * 4))
            .filter(|&o| wanted(&first[o..o + 3]))
            .count()
    };
    let blue = |p: &[u8]| p[2] > 120 && p[0] < 90;
    let orange = |p: &[u8]| p[0] > 150 && p[2] < 90;
    assert!(count(0, w / 2, blue) > 500 && count(0, w / 2, orange) == 0);
    assert!(count(w / 2, w, orange) > 500 && count(w / 2, w, blue) == 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bvh_frame_rate_is_chosen_and_checked() {
    let dir = scratch_dir("motion-out-fps");
    mimesis_ok(
        &[
            "run",
            "scenes/sequence1.ron",
            "--out",
            dir.to_str().unwrap(),
            "--bvh-fps",
            "30",
        ],
        &repo(),
    );
    let (frame_time, take) = bvh_angles(&dir.join("reproduction.bvh"));
    assert!((frame_time - 1.0 / 30.0).abs() < 1e-6, "{frame_time}");
    let run = joints_csv(&dir, Avatar::Imitator);
    let ticks = (take.len() as f64 - 1.0) * frame_time / 0.01;
    assert!(ticks > 300.0 && ticks < run.len() as f64, "{ticks}");
    for bad in ["0", "-5", "5000", "NaN"] {
        let out = mimesis(
            &[
                "run",
                "scenes/sequence1.ron",
                "--out",
                dir.to_str().unwrap(),
                &format!("--bvh-fps={bad}"),
            ],
            &repo(),
        );
        assert_eq!(out.status.code(), Some(1), "--bvh-fps {bad}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains("--bvh-fps") && e.contains("1 to 1000"), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
