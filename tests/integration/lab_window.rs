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
        ("plots", 0, 1280, 640, 800),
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
