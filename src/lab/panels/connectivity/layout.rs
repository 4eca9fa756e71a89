//! Where the connectivity view draws each neuron: plain geometry on plain numbers (no egui), so that it
//! is tested alone. Two graphs share one scheme — a row of lower neurons, a row of upper ones, spread
//! evenly across a box:
//!
//! * Fig. 8 of the paper: the M1 cells along the bottom, the PM nodes along the top;
//! * the cerebellum ↔ PM graph: the cerebellar units along the bottom, the PM nodes along the top.

/// A point in the view (logical pixels, y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub x: f32,
    pub y: f32,
}

impl Point {
    pub fn distance(self, other: Point) -> f32 {
        ((self.x - other.x).powi(2) + (self.y - other.y).powi(2)).sqrt()
    }
}

/// A box: left, top, width, height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub left: f32,
    pub top: f32,
    pub width: f32,
    pub height: f32,
}

/// The positions of a two-row graph.
#[derive(Clone, Debug, PartialEq)]
pub struct TwoRows {
    pub lower: Vec<Point>,
    pub upper: Vec<Point>,
}

/// `n` positions spread evenly across `[left + margin, left + width − margin]` at height `y`: `n`
/// slots, each neuron in the middle of its slot (or, with `ends`, the first and last at the margins).
fn row(n: usize, frame: &Frame, margin: f32, y: f32, ends: bool) -> Vec<Point> {
    let span = (frame.width - 2.0 * margin).max(0.0);
    (0..n)
        .map(|k| {
            let u = if ends {
                if n > 1 {
                    k as f32 / (n - 1) as f32
                } else {
                    0.5
                }
            } else {
                (k as f32 + 0.5) / n as f32
            };
            Point {
                x: frame.left + margin + u * span,
                y,
            }
        })
        .collect()
}

/// Fig. 8: `cells` M1 cells along the bottom edge (from margin to margin), `nodes` PM nodes along the top.
pub fn fig8(cells: usize, nodes: usize, frame: &Frame) -> TwoRows {
    TwoRows {
        lower: row(cells, frame, 8.0, frame.top + frame.height - 14.0, true),
        upper: row(nodes, frame, 8.0, frame.top + 20.0, false),
    }
}

/// The cerebellum ↔ PM graph: `units` cerebellar units near the bottom, `nodes` PM nodes along the top.
pub fn sequence(units: usize, nodes: usize, frame: &Frame) -> TwoRows {
    TwoRows {
        lower: row(units, frame, 14.0, frame.top + frame.height - 30.0, false),
        upper: row(nodes, frame, 8.0, frame.top + 16.0, false),
    }
}

/// The point among `points` nearest to `pointer`, if within `radius`.
pub fn hit(points: &[Point], pointer: Point, radius: f32) -> Option<usize> {
    points
        .iter()
        .enumerate()
        .map(|(k, p)| (k, p.distance(pointer)))
        .filter(|&(_, d)| d < radius)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// The bend of a cerebellum → cerebellum link drawn below its row (a chain reads left to right).
pub fn below(a: Point, b: Point, drop: f32) -> Point {
    Point {
        x: (a.x + b.x) / 2.0,
        y: a.y.max(b.y) + drop,
    }
}

/// Most links each graph draws (the strongest): past a few hundred the picture is one grey sheet, and
/// a software rasteriser pays for every line (a 13 s recording's PM learned 3 500–6 000 links, and
/// the lab drew 12 frames a second where sequence 1, about 600 links, draws 23).
pub const MOST_LINKS_DRAWN: usize = 600;

/// A link to draw: its weight, and the lower and upper neurons it joins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    pub weight: f64,
    pub from: usize,
    pub to: usize,
}

/// Keep the `most` strongest of `links` (ties broken by a fixed scatter of the neurons, so the same
/// network always draws the same lines, spread across it), in the order they came; returns how many
/// there were.
pub fn strongest(links: &mut Vec<Link>, most: usize) -> usize {
    let total = links.len();
    if total > most {
        // among equal weights (a cerebellum's links are all alike) a scatter, not the first nodes'
        let scatter = |l: &Link| {
            (l.to as u64)
                .wrapping_mul(0x9E37_79B9_7F4A_7C15)
                .wrapping_add((l.from as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F))
                .rotate_left(29)
        };
        let first = |a: &Link, b: &Link| {
            b.weight
                .total_cmp(&a.weight)
                .then(scatter(a).cmp(&scatter(b)))
                .then(a.to.cmp(&b.to))
                .then(a.from.cmp(&b.from))
        };
        let mut order: Vec<usize> = (0..total).collect();
        if most > 0 {
            order.select_nth_unstable_by(most - 1, |&a, &b| first(&links[a], &links[b]));
        }
        let mut keep = vec![false; total];
        for &k in &order[..most] {
            keep[k] = true;
        }
        let mut k = 0;
        links.retain(|_| {
            k += 1;
            keep[k - 1]
        });
    }
    total
}

/// The radius of `n` discs in a row `span` wide: `largest`, or half a slot when they are more than
/// fit (never under a pixel, so each stays visible).
pub fn disc_radius(n: usize, span: f32, largest: f32) -> f32 {
    if n == 0 {
        return largest;
    }
    (span.max(0.0) / n as f32 / 2.0).clamp(1.0, largest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discs_shrink_to_their_slots() {
        assert_eq!(disc_radius(10, 400.0, 6.0), 6.0);
        assert_eq!(disc_radius(100, 400.0, 6.0), 2.0);
        assert_eq!(disc_radius(10_000, 400.0, 6.0), 1.0);
        assert_eq!(disc_radius(0, 400.0, 6.0), 6.0);
    }

    #[test]
    fn the_strongest_links_are_kept_in_their_order() {
        let mut links: Vec<Link> = (0..10)
            .map(|k| Link {
                weight: ((k * 7) % 10) as f64,
                from: k,
                to: 0,
            })
            .collect();
        assert_eq!(strongest(&mut links, 3), 10);
        // weights 9, 8, 7 are those of k = 7, 4, 1; kept in the order they came
        let kept: Vec<usize> = links.iter().map(|l| l.from).collect();
        assert_eq!(kept, vec![1, 4, 7]);
        // under the cap nothing is dropped
        assert_eq!(strongest(&mut links, 3), 3);
        assert_eq!(links.len(), 3);
        let mut none: Vec<Link> = Vec::new();
        assert_eq!(strongest(&mut none, 0), 0);
        // equal weights: the kept ones spread over the nodes, not the first few
        let mut equal: Vec<Link> = (0..1000)
            .map(|k| Link {
                weight: 1.0,
                from: k,
                to: k / 10,
            })
            .collect();
        strongest(&mut equal, 100);
        let nodes: std::collections::BTreeSet<usize> = equal.iter().map(|l| l.to).collect();
        assert!(nodes.len() > 50, "{} of 100 nodes", nodes.len());
    }

    const BOX: Frame = Frame {
        left: 10.0,
        top: 5.0,
        width: 300.0,
        height: 260.0,
    };

    #[test]
    fn rows_fill_the_box_in_order() {
        let g = fig8(130, 17, &BOX);
        assert_eq!((g.lower.len(), g.upper.len()), (130, 17));
        assert_eq!(g.lower[0].x, BOX.left + 8.0);
        assert!((g.lower[129].x - (BOX.left + BOX.width - 8.0)).abs() < 1e-3);
        for row in [&g.lower, &g.upper] {
            assert!(row.windows(2).all(|w| w[1].x > w[0].x), "left to right");
            assert!(
                row.iter()
                    .all(|p| p.x >= BOX.left && p.x <= BOX.left + BOX.width)
            );
            assert!(
                row.iter()
                    .all(|p| p.y >= BOX.top && p.y <= BOX.top + BOX.height)
            );
        }
        assert!(g.upper[0].y < g.lower[0].y, "PM above M1");
        let s = sequence(5, 17, &BOX);
        assert!(
            s.lower
                .windows(2)
                .all(|w| (w[1].x - w[0].x - 272.0 / 5.0).abs() < 1e-3)
        );
        // degenerate sizes do not panic
        assert_eq!(fig8(1, 0, &BOX).lower[0].x, BOX.left + 8.0 + 142.0);
        assert!(sequence(0, 0, &BOX).lower.is_empty());
    }

    #[test]
    fn the_pointer_finds_the_nearest_neuron() {
        let g = sequence(5, 3, &BOX);
        let p = g.lower[2];
        assert_eq!(
            hit(
                &g.lower,
                Point {
                    x: p.x + 3.0,
                    y: p.y - 2.0
                },
                8.0
            ),
            Some(2)
        );
        assert_eq!(
            hit(
                &g.lower,
                Point {
                    x: p.x,
                    y: p.y - 50.0
                },
                8.0
            ),
            None
        );
        let bend = below(g.lower[0], g.lower[1], 18.0);
        assert!(bend.y > g.lower[0].y && bend.x > g.lower[0].x && bend.x < g.lower[1].x);
    }
}
