//! PNG figures of a run, after the paper's: snapshots of both avatars at each step (Figs. 3–5), motor-neuron
//! activity of imitatee (dashed) against imitator (solid) (Fig. 7), the M1–PM connectivity before and
//! after learning (Fig. 8), and for a recorded demonstration the hand, elbow and shoulder paths with the
//! imitator's motor neurons during replication (Fig. 6).

use std::path::Path;
use std::sync::Once;

use nalgebra::Vector3;
use plotters::prelude::*;

use crate::body::kinematics::{Placement, forward};
use crate::body::skeleton::Skeleton;
use crate::brain::premotor::{NodeKind, Premotor, node_label};

pub(super) const FONT: &str = "sans-serif";
static FONTS: Once = Once::new();

pub(super) fn init_fonts() {
    FONTS.call_once(|| {
        // egui's bundled Ubuntu Light (already a dependency): no system font lookup.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draw into a `w`×`h` RGB canvas and write it as PNG at `path` (atomically).
pub fn save_png(
    path: &Path,
    w: u32,
    h: u32,
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    init_fonts();
    let mut buffer = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    let mut png = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut png),
        &buffer,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| e.to_string())?;
    crate::fsutil::write_atomic(path, &png).map_err(|e| format!("{}: {e}", path.display()))
}

/// A figure's title, with the run it came from (scene and seed) beneath it in grey.
fn heading(area: &Area, title: &str, origin: &str) -> Result<(), String> {
    let below = area.titled(title, (FONT, 20)).map_err(err)?;
    below
        .titled(origin, (FONT, 14).into_font().color(&RGBColor(90, 90, 90)))
        .map_err(err)?;
    Ok(())
}

pub(super) fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Draw a stick figure of `angles` in `area`, front view (x, y) if `front`, else side view (z, y).
pub(super) fn stick_figure(
    area: &Area,
    skeleton: &Skeleton,
    angles: &[f64],
    front: bool,
    color: RGBColor,
) -> Result<(), String> {
    let pose = forward(skeleton, &Placement::at_x(0.0), angles);
    let (w, h) = area.dim_in_pixel();
    let scale = (h as f64 / 2.0).min(w as f64 / 1.7);
    let project = |p: Vector3<f64>| -> (i32, i32) {
        let horizontal = if front { -p.x } else { p.z };
        (
            (w as f64 / 2.0 + horizontal * scale) as i32,
            (h as f64 - 6.0 - p.y * scale) as i32,
        )
    };
    for (s, seg) in skeleton.segments.iter().enumerate() {
        // bones: from the parent's joint to this joint; leaves (fingertips, feet, head) to their end
        let width = |seg: &crate::body::skeleton::Segment| if seg.mass > 1.0 { 3 } else { 1 };
        if let Some(p) = seg.parent {
            area.draw(&PathElement::new(
                vec![project(pose.origin[p]), project(pose.origin[s])],
                color.stroke_width(width(&skeleton.segments[p])),
            ))
            .map_err(err)?;
        }
        if !skeleton.segments.iter().any(|c| c.parent == Some(s)) {
            let end = pose.point(s, &seg.end);
            area.draw(&PathElement::new(
                vec![project(pose.origin[s]), project(end)],
                color.stroke_width(width(seg)),
            ))
            .map_err(err)?;
        }
    }
    let head = skeleton.segment_index("head").expect("head");
    let centre = pose.point(head, &Vector3::new(0.0, 0.1, 0.0));
    area.draw(&Circle::new(
        project(centre),
        (0.09 * scale) as i32,
        color.stroke_width(2),
    ))
    .map_err(err)?;
    Ok(())
}

/// Steps per row of [`snapshots`].
pub const SNAPSHOTS_PER_ROW: usize = 8;

/// Figs. 3–5: both avatars at each step's posture, demonstration on top, reproduction below; a front
/// and a side view per step; [`SNAPSHOTS_PER_ROW`] steps per row. With no reproduction (an imported
/// recording's postures) only the demonstration's rows are drawn.
pub fn snapshots(
    path: &Path,
    skeleton: &Skeleton,
    title: &str,
    demo: &[Vec<f64>],
    repro: &[Vec<f64>],
) -> Result<(), String> {
    let steps = demo.len().max(repro.len()).max(1);
    let cols = steps.min(SNAPSHOTS_PER_ROW);
    let blocks = steps.div_ceil(SNAPSHOTS_PER_ROW);
    let rows_per_block = if repro.is_empty() { 1 } else { 2 };
    let cell_w = 380u32;
    let cell_h = 320u32;
    let height = (blocks * rows_per_block) as u32 * cell_h + 40;
    save_png(path, cols as u32 * cell_w, height, |root| {
        let (top, body) = root.split_vertically(40);
        top.titled(title, (FONT, 22)).map_err(err)?;
        let cells = body.split_evenly((blocks * rows_per_block, cols));
        let series: Vec<(&[Vec<f64>], &str, RGBColor)> = if repro.is_empty() {
            vec![(demo, "", RGBColor(40, 80, 170))]
        } else {
            vec![
                (demo, " — imitatee (demonstration)", RGBColor(40, 80, 170)),
                (repro, " — imitator (reproduction)", RGBColor(190, 70, 30)),
            ]
        };
        for b in 0..blocks {
            for (r, (postures, label, color)) in series.iter().enumerate() {
                for c in 0..cols {
                    let step = b * SNAPSHOTS_PER_ROW + c;
                    let Some(angles) = postures.get(step) else {
                        continue;
                    };
                    let cell = &cells[(b * rows_per_block + r) * cols + c];
                    let caption = format!("step {}{label}", step + 1);
                    let inner = cell.titled(&caption, (FONT, 13)).map_err(err)?;
                    let halves = inner.split_evenly((1, 2));
                    stick_figure(&halves[0], skeleton, angles, true, *color)?;
                    stick_figure(&halves[1], skeleton, angles, false, *color)?;
                }
            }
        }
        Ok(())
    })
}

/// Fig. 7: motor-neuron activity of the imitatee (dashed) and the imitator (solid) for `muscles`
/// (indices into the 130 motor neurons), both aligned at their first onsets.
#[allow(clippy::too_many_arguments)]
pub fn motor_neurons(
    path: &Path,
    names: &[String],
    muscles: &[usize],
    demo: &[Vec<f64>],
    repro: &[Vec<f64>],
    demo_start: usize,
    repro_start: usize,
    dt: f64,
    origin: &str,
) -> Result<(), String> {
    let n = muscles.len().max(1);
    let cols = 2usize;
    let rows = n.div_ceil(cols);
    save_png(path, 1200, 60 + rows as u32 * 150, |root| {
        let (top, body) = root.split_vertically(60);
        heading(
            &top,
            "Motor neurons: imitatee (dashed) and imitator (solid), aligned at the first onsets",
            origin,
        )?;
        let cells = body.split_evenly((rows, cols));
        let len = demo
            .len()
            .saturating_sub(demo_start)
            .min(repro.len().saturating_sub(repro_start));
        for (k, &m) in muscles.iter().enumerate() {
            let mut chart = ChartBuilder::on(&cells[k])
                .caption(&names[m], (FONT, 14))
                .margin(6)
                .x_label_area_size(22)
                .y_label_area_size(36)
                .build_cartesian_2d(0.0..(len as f64 * dt).max(dt), 0.0..1.0)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_labels(6)
                .y_labels(3)
                .label_style((FONT, 11))
                .draw()
                .map_err(err)?;
            let d: Vec<(f64, f64)> = (0..len)
                .map(|t| (t as f64 * dt, demo[demo_start + t][m]))
                .collect();
            let r: Vec<(f64, f64)> = (0..len)
                .map(|t| (t as f64 * dt, repro[repro_start + t][m]))
                .collect();
            chart
                .draw_series(DashedLineSeries::new(d, 6, 4, BLUE.stroke_width(2)))
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(r, RED.stroke_width(2)))
                .map_err(err)?;
        }
        Ok(())
    })
}

/// Fig. 8: M1 cells along the bottom, PM nodes on top, their links shaded by confidence; innate state
/// on the left, after learning on the right.
pub fn connectivity(
    path: &Path,
    skeleton: &Skeleton,
    before: &Premotor,
    after: &Premotor,
    origin: &str,
) -> Result<(), String> {
    save_png(path, 1400, 540, |root| {
        let (top, body) = root.split_vertically(60);
        heading(
            &top,
            "M1–PM connectivity: before learning (innate) and after learning",
            origin,
        )?;
        let halves = body.split_evenly((1, 2));
        for (half, pm, label) in [(&halves[0], before, "before"), (&halves[1], after, "after")] {
            draw_connectivity(half, skeleton, pm, label)?;
        }
        Ok(())
    })
}

fn draw_connectivity(
    area: &Area,
    skeleton: &Skeleton,
    pm: &Premotor,
    label: &str,
) -> Result<(), String> {
    let (w, h) = area.dim_in_pixel();
    let cells = 2 * skeleton.dof_count();
    let nodes = pm.kinds.len().max(1);
    let cell_x = |m: usize| 20 + (m as f64 / (cells - 1) as f64 * (w as f64 - 40.0)) as i32;
    let node_x = |n: usize| 20 + ((n as f64 + 0.5) / nodes as f64 * (w as f64 - 40.0)) as i32;
    let (y_m1, y_pm) = (h as i32 - 60, 120);
    let max_w = (0..pm.m1.up.units())
        .flat_map(|n| pm.m1.up.incoming(n).iter().map(|l| l.weight))
        .fold(1.0, f64::max);
    for n in 0..pm.m1.up.units() {
        for l in pm.m1.up.incoming(n) {
            let shade = (l.weight / max_w).clamp(0.1, 1.0);
            let grey = (220.0 * (1.0 - shade)) as u8;
            area.draw(&PathElement::new(
                vec![(cell_x(l.from), y_m1), (node_x(n), y_pm)],
                RGBColor(grey, grey, grey).stroke_width(1),
            ))
            .map_err(err)?;
        }
    }
    for m in 0..cells {
        area.draw(&Circle::new((cell_x(m), y_m1), 2, BLACK.filled()))
            .map_err(err)?;
    }
    for n in 0..pm.kinds.len() {
        let color = if matches!(pm.kinds[n], NodeKind::Innate(_)) {
            RGBColor(40, 120, 40)
        } else {
            RGBColor(190, 70, 30)
        };
        area.draw(&Circle::new((node_x(n), y_pm), 5, color.filled()))
            .map_err(err)?;
        if pm.kinds.len() <= 40 {
            area.draw(&Text::new(
                node_label(pm, n),
                (node_x(n) - 4, y_pm - 30),
                (FONT, 11).into_font().transform(FontTransform::Rotate270),
            ))
            .map_err(err)?;
        }
    }
    area.draw(&Text::new(
        "M1 cells (two per DOF, in skeleton order)",
        (20, y_m1 + 16),
        (FONT, 14),
    ))
    .map_err(err)?;
    area.draw(&Text::new(
        format!(
            "{label}: {} PM nodes, {} M1–PM links",
            pm.kinds.len(),
            pm.m1.count()
        ),
        (20, h as i32 - 20),
        (FONT, 16),
    ))
    .map_err(err)?;
    Ok(())
}

/// Fig. 6 (recorded demonstrations): top, the demonstration's hand (stars), elbow (dots) and shoulder
/// positions in the tracker's plane, with the line linking the shoulders; bottom, the imitator's motor
/// neurons during replication.
#[allow(clippy::too_many_arguments)]
pub fn recorded_demonstration(
    path: &Path,
    points: &[[(f64, f64); 6]],
    names: &[String],
    muscles: &[usize],
    repro: &[Vec<f64>],
    dt: f64,
    origin: &str,
) -> Result<(), String> {
    save_png(path, 1000, 950, |root| {
        let (head, root) = root.split_vertically(50);
        heading(
            &head,
            "Fig. 6: the recorded demonstration and its replication",
            origin,
        )?;
        let (top, bottom) = root.split_vertically(440);
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for f in points {
            for &(x, y) in f {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if !x0.is_finite() {
            (x0, x1, y0, y1) = (-1.0, 1.0, 0.0, 2.0);
        }
        let pad = 0.05;
        let mut chart = ChartBuilder::on(&top)
            .caption(
                "Demonstration: hands (x), elbows (.), shoulders (black, linked); left arm blue, right orange",
                (FONT, 18),
            )
            .margin(10)
            .x_label_area_size(28)
            .y_label_area_size(40)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0 - pad)..(y1 + pad))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("m")
            .y_desc("m")
            .label_style((FONT, 11))
            .draw()
            .map_err(err)?;
        // order: left shoulder, left elbow, left hand, right shoulder, right elbow, right hand
        for f in points.iter().step_by(2) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![f[0], f[3]],
                    RGBColor(160, 160, 160).stroke_width(1),
                )))
                .map_err(err)?;
            for (k, &(x, y)) in f.iter().enumerate() {
                let color = if k < 3 {
                    RGBColor(40, 80, 170)
                } else {
                    RGBColor(190, 70, 30)
                };
                match k % 3 {
                    2 => chart
                        .draw_series(std::iter::once(Cross::new(
                            (x, y),
                            3,
                            color.stroke_width(1),
                        )))
                        .map(|_| ()),
                    1 => chart
                        .draw_series(std::iter::once(Circle::new((x, y), 1, color.filled())))
                        .map(|_| ()),
                    _ => chart
                        .draw_series(std::iter::once(Circle::new((x, y), 2, BLACK.filled())))
                        .map(|_| ()),
                }
                .map_err(err)?;
            }
        }
        let len = repro.len();
        let (lo, hi) = muscles
            .iter()
            .flat_map(|&m| repro.iter().map(move |r| r[m]))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        let (lo, hi) = if lo.is_finite() {
            ((lo - 0.02).max(0.0), (hi + 0.02).min(1.0))
        } else {
            (0.0, 1.0)
        };
        let mut chart = ChartBuilder::on(&bottom)
            .caption("Imitator's motor neurons during replication", (FONT, 18))
            .margin(10)
            .x_label_area_size(28)
            .y_label_area_size(40)
            .build_cartesian_2d(0.0..(len as f64 * dt).max(dt), lo..hi.max(lo + 0.05))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("s")
            .label_style((FONT, 11))
            .draw()
            .map_err(err)?;
        for (k, &m) in muscles.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let series: Vec<(f64, f64)> = (0..len).map(|t| (t as f64 * dt, repro[t][m])).collect();
            chart
                .draw_series(LineSeries::new(series, color.stroke_width(2)))
                .map_err(err)?
                .label(names[m].clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 11))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        Ok(())
    })
}
