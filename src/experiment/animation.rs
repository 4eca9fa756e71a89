//! `imitation.gif`: the imitatee's demonstration and the imitator's reproduction side by side over time,
//! front view (the stick figures of `snapshots.png`), at [`GIF_FPS`] — a picture a teacher can show.
//!
//! The two takes are aligned as Fig. 7 aligns them: each from 0.2 s before its first step onset, so
//! that the same moment of the movement is side by side; the shorter one holds its last posture. At most
//! [`GIF_MAX_SECONDS`] are drawn. Frames are drawn with plotters into an RGB buffer and written with a
//! fixed 256-colour palette (a 6×6×6 cube, the avatars' two colours and 38 greys: the figures are a
//! few flat colours on white), so no per-frame colour quantisation is needed and the file is the same
//! on every machine; each frame after the first holds only the rectangle that changed.

use std::path::Path;

use plotters::prelude::*;

use super::figures::{Area, FONT, err, init_fonts, stick_figure};
use crate::body::skeleton::Skeleton;

/// Frames per second of the GIF (a GIF's delay is in hundredths of a second: 4 cs).
pub const GIF_FPS: f64 = 25.0;
/// The longest stretch drawn (s).
pub const GIF_MAX_SECONDS: f64 = 20.0;
/// Frame size (pixels).
pub const GIF_SIZE: (u32, u32) = (640, 380);

/// One avatar's take: its joint angles per tick and the tick it is shown from.
#[derive(Clone, Copy, Debug)]
pub struct Take<'a> {
    pub label: &'a str,
    pub angles: &'a [Vec<f64>],
    pub start: usize,
}

/// For each GIF frame, the row of each take it shows (`None`: that take is empty), `dt` seconds per
/// row: from each take's start to the end of the longer, at most [`GIF_MAX_SECONDS`].
pub fn frame_rows(takes: [Take; 2], dt: f64) -> Vec<[Option<usize>; 2]> {
    let remaining = |t: &Take| t.angles.len().saturating_sub(t.start.min(t.angles.len()));
    let rows = remaining(&takes[0]).max(remaining(&takes[1]));
    let seconds = (rows as f64 * dt).min(GIF_MAX_SECONDS);
    let frames = (seconds * GIF_FPS).round() as usize;
    (0..frames)
        .map(|f| {
            let offset = (f as f64 / GIF_FPS / dt).round() as usize;
            takes
                .map(|t| (!t.angles.is_empty()).then(|| (t.start + offset).min(t.angles.len() - 1)))
        })
        .collect()
}

/// The palette: a 6×6×6 colour cube, the two avatars' colours, then 38 greys.
fn palette() -> Vec<[u8; 3]> {
    let mut p = Vec::with_capacity(256);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.push([r * 51, g * 51, b * 51]);
            }
        }
    }
    for c in COLOURS {
        p.push([c.0, c.1, c.2]);
    }
    for k in 0..38u32 {
        let v = (k * 255 / 37) as u8;
        p.push([v, v, v]);
    }
    p
}

/// Nearest palette entry of every colour with 5 bits per channel.
fn lookup(palette: &[[u8; 3]]) -> Vec<u8> {
    (0..32768u32)
        .map(|c| {
            let rgb = [(c >> 10) & 31, (c >> 5) & 31, c & 31].map(|v| (v * 255 / 31) as i32);
            (0..palette.len())
                .min_by_key(|&k| {
                    (0..3)
                        .map(|i| (rgb[i] - palette[k][i] as i32).pow(2))
                        .sum::<i32>()
                })
                .unwrap_or(0) as u8
        })
        .collect()
}

const COLOURS: [RGBColor; 2] = [RGBColor(40, 80, 170), RGBColor(190, 70, 30)];

/// Draw one frame: the title, the time, and each take's posture at its row.
fn draw(
    root: &Area,
    skeleton: &Skeleton,
    title: &str,
    takes: [Take; 2],
    rows: [Option<usize>; 2],
    seconds: f64,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let (top, body) = root.split_vertically(48);
    top.draw(&Text::new(title, (10, 6), (FONT, 17)))
        .map_err(err)?;
    top.draw(&Text::new(
        format!("t = {seconds:.2} s"),
        (10, 27),
        (FONT, 14).into_font().color(&RGBColor(90, 90, 90)),
    ))
    .map_err(err)?;
    let halves = body.split_evenly((1, 2));
    for (k, (take, row)) in takes.iter().zip(rows).enumerate() {
        let inner = halves[k].titled(take.label, (FONT, 14)).map_err(err)?;
        match row {
            Some(r) => stick_figure(&inner, skeleton, &take.angles[r], true, COLOURS[k])?,
            None => {
                inner
                    .draw(&Text::new("(nothing recorded)", (90, 120), (FONT, 14)))
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}

/// Write the GIF of `takes` (`dt` seconds per row) to `path`; returns the number of frames (none are
/// written, and no file, when both takes are empty).
pub fn imitation_gif(
    path: &Path,
    skeleton: &Skeleton,
    title: &str,
    takes: [Take; 2],
    dt: f64,
) -> Result<usize, String> {
    let frames = frame_rows(takes, dt);
    if frames.is_empty() {
        return Ok(0);
    }
    init_fonts();
    let (w, h) = GIF_SIZE;
    let colours = palette();
    let nearest = lookup(&colours);
    let flat: Vec<u8> = colours.iter().flatten().copied().collect();
    let mut bytes = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut bytes, w as u16, h as u16, &flat).map_err(err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        let mut previous: Option<Vec<u8>> = None;
        for (f, rows) in frames.iter().enumerate() {
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                draw(&root, skeleton, title, takes, *rows, f as f64 / GIF_FPS)?;
                root.present().map_err(err)?;
            }
            let indices: Vec<u8> = rgb
                .chunks_exact(3)
                .map(|p| {
                    let c = ((p[0] as usize >> 3) << 10)
                        | ((p[1] as usize >> 3) << 5)
                        | (p[2] as usize >> 3);
                    nearest[c]
                })
                .collect();
            // only the rectangle that changed since the previous frame is written (the rest is kept)
            let (x0, y0, x1, y1) = match &previous {
                Some(p) => changed(p, &indices, w as usize, h as usize),
                None => (0, 0, w as usize, h as usize),
            };
            let mut patch = Vec::with_capacity((x1 - x0) * (y1 - y0));
            for y in y0..y1 {
                patch.extend_from_slice(&indices[y * w as usize + x0..y * w as usize + x1]);
            }
            let mut frame =
                gif::Frame::from_indexed_pixels((x1 - x0) as u16, (y1 - y0) as u16, patch, None);
            frame.left = x0 as u16;
            frame.top = y0 as u16;
            frame.dispose = gif::DisposalMethod::Keep;
            frame.delay = (100.0 / GIF_FPS).round() as u16;
            encoder.write_frame(&frame).map_err(err)?;
            previous = Some(indices);
        }
    }
    crate::fsutil::write_atomic(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(frames.len())
}

/// The smallest rectangle `(x0, y0, x1, y1)` (ends exclusive) holding every pixel that differs
/// between two `w`×`h` frames; one pixel when none does (a GIF frame cannot be empty).
fn changed(a: &[u8], b: &[u8], w: usize, h: usize) -> (usize, usize, usize, usize) {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for y in 0..h {
        let (ra, rb) = (&a[y * w..(y + 1) * w], &b[y * w..(y + 1) * w]);
        if ra == rb {
            continue;
        }
        y0 = y0.min(y);
        y1 = y + 1;
        let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
        let last = ra.iter().zip(rb).rposition(|(p, q)| p != q).unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last + 1);
    }
    if x1 == 0 {
        (0, 0, 1, 1)
    } else {
        (x0, y0, x1, y1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn take(angles: &[Vec<f64>], start: usize) -> Take<'_> {
        Take {
            label: "",
            angles,
            start,
        }
    }

    #[test]
    fn frames_run_to_the_longer_take_from_each_start() {
        let a = vec![vec![0.0]; 300]; // 3 s
        let b = vec![vec![0.0]; 150];
        let rows = frame_rows([take(&a, 100), take(&b, 0)], 0.01);
        // 2 s from the start of either: 50 frames; row 4 ticks apart per frame
        assert_eq!(rows.len(), 50);
        assert_eq!(rows[1], [Some(104), Some(4)]);
        assert_eq!(rows[49], [Some(296), Some(149)]);
        let long = vec![vec![0.0]; 10_000];
        let rows = frame_rows([take(&long, 0), take(&[], 0)], 0.01);
        assert_eq!(rows.len(), (GIF_MAX_SECONDS * GIF_FPS) as usize);
        assert_eq!(rows[0][1], None);
        assert!(frame_rows([take(&[], 0), take(&[], 0)], 0.01).is_empty());
    }

    #[test]
    fn the_palette_finds_the_figures_colours() {
        let p = palette();
        assert_eq!(p.len(), 256);
        let nearest = lookup(&p);
        let index = |c: [u8; 3]| {
            nearest
                [((c[0] as usize >> 3) << 10) | ((c[1] as usize >> 3) << 5) | (c[2] as usize >> 3)]
                as usize
        };
        assert_eq!(p[index([255, 255, 255])], [255, 255, 255]);
        for c in COLOURS {
            let got = p[index([c.0, c.1, c.2])];
            let d: i32 = (0..3)
                .map(|i| (got[i] as i32 - [c.0, c.1, c.2][i] as i32).abs())
                .max()
                .unwrap();
            assert!(d <= 4, "{c:?} → {got:?}");
        }
    }

    #[test]
    fn the_gif_shows_the_motion() {
        let sk = Skeleton::humanoid();
        let n = sk.dof_count();
        let d = sk.dof_index("left_shoulder.flexion").unwrap();
        let raising: Vec<Vec<f64>> = (0..100)
            .map(|k| {
                let mut q = vec![0.0; n];
                q[d] = k as f64 * 0.03;
                q
            })
            .collect();
        let still = vec![vec![0.0; n]; 100];
        let dir = std::env::temp_dir().join(format!("mimesis-gif-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.gif");
        let frames = imitation_gif(
            &path,
            &sk,
            "test",
            [take(&raising, 0), take(&still, 0)],
            0.01,
        )
        .unwrap();
        assert_eq!(frames, 25);
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options
            .read_info(std::fs::File::open(&path).unwrap())
            .unwrap();
        let (w, h) = (decoder.width() as usize, decoder.height() as usize);
        assert_eq!((w, h), (GIF_SIZE.0 as usize, GIF_SIZE.1 as usize));
        // composite the frames (each writes the rectangle that changed)
        let mut canvas = vec![0u8; w * h];
        let mut decoded = Vec::new();
        while let Some(f) = decoder.read_next_frame().unwrap() {
            assert_eq!(f.delay, 4);
            let (l, t, fw) = (f.left as usize, f.top as usize, f.width as usize);
            for (k, &p) in f.buffer.iter().enumerate() {
                canvas[(t + k / fw) * w + l + k % fw] = p;
            }
            decoded.push(canvas.clone());
        }
        assert_eq!(decoded.len(), 25);
        // the left half changes (the arm rises), the right half does not (below the time caption)
        let differs = |x0: usize, x1: usize| {
            (60..h).any(|y| (x0..x1).any(|x| decoded[0][y * w + x] != decoded[24][y * w + x]))
        };
        assert!(differs(0, w / 2));
        assert!(!differs(w / 2, w));
        std::fs::remove_dir_all(&dir).ok();
    }
}
