//! The lab in a real window (Xvfb + Mesa's software Vulkan): the screenshot shows both avatars and the
//! panels. Needs `xvfb-run` and `mesa-vulkan-drivers`; `.ci/run` installs them and runs it.

use std::process::Command;

use crate::common::{repo, scratch_dir};

#[test]
#[ignore = "needs a display server: run with -- --include-ignored (xvfb and mesa-vulkan-drivers installed)"]
fn the_lab_window_shows_both_avatars_and_the_panels() {
    let dir = scratch_dir("lab-window");
    let shot = dir.join("lab.png");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_mimesis"))
        .args(["lab", "--screenshot"])
        .arg(&shot)
        .args(["--frames", "90"])
        .current_dir(repo())
        .output()
        .expect("xvfb-run (install xvfb)");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "lab failed: {}\n{}",
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{stdout}");
    let img = image::open(&shot).expect("screenshot written").to_rgb8();
    assert_eq!((img.width(), img.height()), (1280, 800));
    let count = |x0: u32, x1: u32, y0: u32, y1: u32, pred: &dyn Fn([u8; 3]) -> bool| -> usize {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| pred(img.get_pixel(x, y).0))
            .count()
    };
    let blue = |p: [u8; 3]| p[2] as i32 > p[0] as i32 + 60 && p[2] > 120;
    let orange = |p: [u8; 3]| p[0] as i32 > p[2] as i32 + 80 && p[0] > 150 && p[1] > 60;
    // the 3D view between the panels: the imitatee (blue) on the left, the imitator (orange) on the right
    let (view_left, view_mid, view_right) = (335, 615, 895);
    let imitatee = count(view_left, view_mid, 150, 600, &blue);
    let imitator = count(view_mid, view_right, 150, 600, &orange);
    assert!(imitatee > 1500, "imitatee pixels: {imitatee}");
    assert!(imitator > 1500, "imitator pixels: {imitator}");
    assert!(
        count(view_mid, view_right, 150, 600, &blue) < imitatee / 4,
        "the avatars are where the layout says"
    );
    // the panels: dark backgrounds covered with light text
    let text = |p: [u8; 3]| p.iter().all(|&c| c > 150);
    let dark = |p: [u8; 3]| p.iter().all(|&c| c < 60);
    for (name, x0, x1, y0, y1) in [
        ("left panel", 0, 320, 0, 600),
        ("right panel", 910, 1280, 0, 600),
        ("plots and status bar", 0, 1280, 600, 800),
    ] {
        let area = ((x1 - x0) * (y1 - y0)) as usize;
        let t = count(x0, x1, y0, y1, &text);
        let d = count(x0, x1, y0, y1, &dark);
        assert!(
            d > area / 3,
            "{name}: a panel background ({d} dark of {area})"
        );
        assert!(t > 300, "{name}: text and drawings ({t} light pixels)");
    }
}

/// An X server of its own for a test (Xvfb on a free display), stopped when dropped.
struct Display {
    server: std::process::Child,
    name: String,
}

impl Display {
    fn start() -> Display {
        use std::io::Read;
        let mut server = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1280x800x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("Xvfb (install xvfb)");
        let mut out = server.stdout.take().unwrap();
        let mut number = String::new();
        let mut byte = [0u8; 1];
        while out.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
            number.push(byte[0] as char);
        }
        assert!(!number.trim().is_empty(), "Xvfb gave no display");
        Display {
            server,
            name: format!(":{}", number.trim()),
        }
    }

    /// Run xdotool on this display.
    fn xdotool(&self, args: &[&str]) {
        let status = Command::new("xdotool")
            .args(args)
            .env("DISPLAY", &self.name)
            .status()
            .expect("xdotool (install xdotool)");
        assert!(status.success(), "xdotool {args:?}");
        std::thread::sleep(std::time::Duration::from_millis(120));
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        let _ = self.server.kill();
        let _ = self.server.wait();
    }
}

/// The camera the lab reports when it exits: (yaw, distance).
fn camera_after(display: &Display, input: impl FnOnce(&Display)) -> (f64, f64) {
    use std::io::BufRead;
    let dir = scratch_dir("lab-input");
    let mut lab = Command::new(env!("CARGO_BIN_EXE_mimesis"))
        .args(["lab", "--screenshot"])
        .arg(dir.join("shot.png"))
        .args(["--frames", "160"])
        .env("DISPLAY", &display.name)
        .current_dir(repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("mimesis lab");
    let mut lines = std::io::BufReader::new(lab.stdout.take().unwrap()).lines();
    for line in lines.by_ref() {
        if line.unwrap() == "ready" {
            break;
        }
    }
    input(display);
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(lab.wait().unwrap().success(), "{rest:?}");
    let camera = rest
        .iter()
        .find(|l| l.starts_with("camera:"))
        .unwrap_or_else(|| panic!("no camera line: {rest:?}"));
    let number = |key: &str| -> f64 {
        camera
            .split(key)
            .nth(1)
            .and_then(|r| r.trim().split([',', ' ']).next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{key} in {camera}"))
    };
    (number("yaw"), number("distance"))
}

#[test]
#[ignore = "needs Xvfb and xdotool: run with -- --include-ignored"]
fn wheel_and_drags_over_panels_never_reach_the_camera() {
    let display = Display::start();
    // the wheel over the left panel, the plots and the connectivity, and a drag that starts on a
    // panel and crosses the 3D view: the camera stays where it was
    let (yaw, distance) = camera_after(&display, |d| {
        for (x, y) in [("150", "400"), ("640", "720"), ("1100", "500")] {
            d.xdotool(&["mousemove", x, y]);
            for _ in 0..4 {
                d.xdotool(&["click", "5"]);
            }
        }
        d.xdotool(&["mousemove", "30", "560", "mousedown", "1"]);
        for x in ["200", "400", "600"] {
            d.xdotool(&["mousemove", x, "300"]);
        }
        d.xdotool(&["mouseup", "1"]);
    });
    assert_eq!((yaw, distance), (0.0, 5.0), "the camera moved");
    // the control: the same wheel and a drag over the 3D view do move it
    let (yaw, distance) = camera_after(&display, |d| {
        d.xdotool(&["mousemove", "620", "350"]);
        for _ in 0..4 {
            d.xdotool(&["click", "5"]);
        }
        d.xdotool(&["mousemove", "600", "300", "mousedown", "1"]);
        for x in ["640", "680", "720"] {
            d.xdotool(&["mousemove", x, "300"]);
        }
        d.xdotool(&["mouseup", "1"]);
    });
    assert!(distance > 5.5, "the wheel over the view zooms: {distance}");
    assert!(yaw.abs() > 0.1, "a drag in the view orbits: {yaw}");
}

/// The lab at rest for 20 s (its one step comes late): what a teacher drags.
const STILL_SCENE: &str = r#"(
    format_version: 1,
    name: "still",
    demonstration: Program((repetition_seconds: 30.0, steps: [(at: 25.0, targets: {"left_elbow.flexion": 30.0})])),
    phases: [Observe(repetitions: 1)],
)"#;

/// Run the lab on the still scene with `input`; its stdout and the screenshot.
fn lab_with(
    display: &Display,
    tag: &str,
    input: impl FnOnce(&Display, (i32, i32)),
) -> (Vec<String>, image::RgbImage) {
    use std::io::BufRead;
    let dir = scratch_dir(tag);
    let scene = dir.join("still.ron");
    std::fs::write(&scene, STILL_SCENE).unwrap();
    let shot = dir.join("shot.png");
    let mut lab = Command::new(env!("CARGO_BIN_EXE_mimesis"))
        .args(["lab"])
        .arg(&scene)
        .arg("--screenshot")
        .arg(&shot)
        .args(["--frames", "110"])
        .env("DISPLAY", &display.name)
        .current_dir(repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("mimesis lab");
    let mut lines = std::io::BufReader::new(lab.stdout.take().unwrap()).lines();
    let mut forearm = None;
    for line in lines.by_ref() {
        let line = line.unwrap();
        if let Some(xy) = line.strip_prefix("limb right_elbow: ") {
            let v: Vec<i32> = xy.split(' ').map(|v| v.parse().unwrap()).collect();
            forearm = Some((v[0], v[1]));
        }
        if line == "ready" {
            break;
        }
    }
    let forearm = forearm.expect("the lab says where the forearm is");
    input(display, forearm);
    let mut rest: Vec<String> = lines.map_while(Result::ok).collect();
    assert!(lab.wait().unwrap().success(), "{rest:?}");
    rest.push(format!("forearm {} {}", forearm.0, forearm.1));
    (rest, image::open(&shot).expect("screenshot").to_rgb8())
}

#[test]
#[ignore = "needs Xvfb and xdotool: run with -- --include-ignored"]
fn a_hand_dragged_in_the_view_moves_the_imitatees_arm() {
    let display = Display::start();
    let target = |(x, y): (i32, i32)| (x - 50, y - 100);
    let drag = |d: &Display, from: (i32, i32)| {
        let (tx, ty) = target(from);
        d.xdotool(&[
            "mousemove",
            &from.0.to_string(),
            &from.1.to_string(),
            "mousedown",
            "1",
        ]);
        for k in 1..=5 {
            let x = from.0 + (tx - from.0) * k / 5;
            let y = from.1 + (ty - from.1) * k / 5;
            d.xdotool(&["mousemove", &x.to_string(), &y.to_string()]);
            std::thread::sleep(std::time::Duration::from_millis(250));
        }
        d.xdotool(&["mouseup", "1"]);
    };
    let (out, shot) = lab_with(&display, "lab-drag", drag);
    let (control_out, control) = lab_with(&display, "lab-drag-control", |_, _| {});
    let pose = out
        .iter()
        .find(|l| l.starts_with("pose:"))
        .expect("pose line");
    assert!(
        pose.contains("right_shoulder.") && pose.contains("right_elbow."),
        "{pose}"
    );
    assert!(control_out.iter().any(|l| l == "pose: "), "{control_out:?}");
    let camera = |o: &[String]| o.iter().find(|l| l.starts_with("camera:")).cloned();
    assert_eq!(
        camera(&out),
        camera(&control_out),
        "the drag was the limb's, not the camera's"
    );
    // the screenshot: the imitatee's blue is now where the hand was dragged, and was not before
    let forearm: Vec<i32> = out
        .last()
        .unwrap()
        .split(' ')
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    let (tx, ty) = target((forearm[0], forearm[1]));
    let blue_near = |img: &image::RgbImage| {
        let mut n = 0;
        for y in (ty - 25).max(0)..(ty + 25) {
            for x in (tx - 25).max(0)..(tx + 25) {
                let p = img.get_pixel(x as u32, y as u32).0;
                if p[2] as i32 > p[0] as i32 + 60 && p[2] > 120 {
                    n += 1;
                }
            }
        }
        n
    };
    let (after, before) = (blue_near(&shot), blue_near(&control));
    assert!(
        after > 80 && before < 20,
        "blue pixels at the target: {after} dragged, {before} not"
    );
}
