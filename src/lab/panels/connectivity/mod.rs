//! The connectivity view: the M1–PM network drawn as in the paper's Fig. 8 (M1 cells along the bottom,
//! PM nodes on top, links shaded by confidence) and the cerebellum ↔ PM graph below it (the sequence
//! and its timing); the neuron under the pointer shows its activity and links. Geometry in [`layout`];
//! this file paints.

pub mod layout;

use bevy::prelude::*;
use bevy_egui::egui;

use crate::body::BodyModel;
use crate::brain::cerebellum::Cerebellum;
use crate::brain::premotor::{NodeKind, Premotor, node_label};
use crate::drama::{Connections, DramaNetwork};
use crate::lab::state::{NetworkView, color32};
use crate::lab::view::avatars::IMITATOR_COLOR;
use crate::schedule::TICK_SECONDS;
use layout::{Frame, Point, TwoRows};

fn pos(p: Point) -> egui::Pos2 {
    egui::pos2(p.x, p.y)
}

fn point(p: egui::Pos2) -> Point {
    Point { x: p.x, y: p.y }
}

fn frame(rect: egui::Rect) -> Frame {
    Frame {
        left: rect.left(),
        top: rect.top(),
        width: rect.width(),
        height: rect.height(),
    }
}

/// Every link into the first `upper` units of `c` (the ones drawn).
fn links_into(c: &Connections, upper: usize) -> Vec<layout::Link> {
    (0..c.units().min(upper))
        .flat_map(|to| {
            c.incoming(to).iter().map(move |l| layout::Link {
                weight: l.weight,
                from: l.from,
                to,
            })
        })
        .collect()
}

/// The panel: both graphs.
pub fn show(ui: &mut egui::Ui, model: &BodyModel, nets: &NetworkView) {
    ui.heading("Connectivity");
    let (Ok(pm), Ok(cb)) = (nets.premotor.single(), nets.cerebellum.single()) else {
        ui.label("no network");
        return;
    };
    fig8(ui, model, pm, nets);
    ui.label("Cerebellum ↔ PM (the sequence and its timing)");
    sequence(ui, pm, cb, nets);
}

fn fig8(
    ui: &mut egui::Ui,
    model: &BodyModel,
    (pm_e, pm, _): (Entity, &Premotor, &DramaNetwork),
    nets: &NetworkView,
) {
    let width = ui.available_width();
    let (rect, response) = ui.allocate_exact_size(egui::vec2(width, 260.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 4.0, egui::Color32::from_gray(24));
    let g = layout::fig8(2 * model.skeleton.dof_count(), pm.kinds.len(), &frame(rect));
    let pm_y = nets.layers.activities(pm_e);
    let recognised = recognised_nodes(nets);
    let mut links = links_into(&pm.m1.up, g.upper.len());
    let max_w = links.iter().map(|l| l.weight).fold(1.0, f64::max);
    let total = layout::strongest(&mut links, layout::MOST_LINKS_DRAWN);
    for l in &links {
        let a = (40.0 + 215.0 * (l.weight / max_w)) as u8;
        if let Some(&cell) = g.lower.get(l.from) {
            painter.line_segment(
                [pos(cell), pos(g.upper[l.to])],
                egui::Stroke::new(1.0, egui::Color32::from_rgba_unmultiplied(200, 200, 210, a)),
            );
        }
    }
    for &c in &g.lower {
        painter.circle_filled(pos(c), 1.8, egui::Color32::from_gray(170));
    }
    let node_radius = layout::disc_radius(g.upper.len(), rect.width() - 16.0, 4.5);
    for (n, &p) in g.upper.iter().enumerate() {
        let base = match pm.kinds[n] {
            NodeKind::Innate(_) => egui::Color32::from_rgb(70, 160, 80),
            NodeKind::Learned => color32(IMITATOR_COLOR),
        };
        let active = pm_y.get(n).copied().unwrap_or(0.0) > 0.0;
        painter.circle_filled(
            pos(p),
            node_radius,
            if active { egui::Color32::WHITE } else { base },
        );
        if recognised.contains(&n) {
            painter.circle_stroke(
                pos(p),
                node_radius + 2.5,
                egui::Stroke::new(1.5, RECOGNISED),
            );
        }
    }
    let small = egui::FontId::proportional(10.0);
    let gray = egui::Color32::GRAY;
    painter.text(
        rect.left_bottom() + egui::vec2(6.0, -2.0),
        egui::Align2::LEFT_BOTTOM,
        "M1 cells",
        small.clone(),
        gray,
    );
    painter.text(
        rect.left_top() + egui::vec2(6.0, 2.0),
        egui::Align2::LEFT_TOP,
        "PM",
        small.clone(),
        gray,
    );
    if total > links.len() {
        painter.text(
            rect.right_bottom() + egui::vec2(-6.0, -2.0),
            egui::Align2::RIGHT_BOTTOM,
            format!("the strongest {} of {total} links", links.len()),
            small,
            gray,
        );
    }
    if let Some(pointer) = response.hover_pos().map(point) {
        let text = if let Some(n) = layout::hit(&g.upper, pointer, 8.0) {
            Some(pm_node_text(model, pm, nets, pm_e, n))
        } else {
            layout::hit(&g.lower, pointer, 5.0).map(|m| m1_cell_text(model, pm, m))
        };
        if let Some(text) = text {
            response.on_hover_text_at_pointer(text);
        }
    }
}

fn pm_node_text(
    model: &BodyModel,
    pm: &Premotor,
    nets: &NetworkView,
    pm_e: Entity,
    n: usize,
) -> String {
    let names = crate::body::pose::cell_names(&model.skeleton);
    let y = nets.layers.activities(pm_e).get(n).copied().unwrap_or(0.0);
    let mut text = format!("{} — activity {y:.3}\n", node_label(pm, n));
    let mut links: Vec<_> = pm.m1.up.incoming(n).to_vec();
    links.sort_by(|a, b| b.tau.total_cmp(&a.tau));
    for l in links.iter().take(12) {
        let cell = names.get(l.from).map(String::as_str).unwrap_or("?");
        text.push_str(&format!(
            "{cell} → {}: τ {:.3}, w {:.0}\n",
            node_label(pm, n),
            l.tau,
            l.weight
        ));
    }
    if links.len() > 12 {
        text.push_str(&format!("… {} more\n", links.len() - 12));
    }
    if let Ok((_, cb, _)) = nets.cerebellum.single()
        && n < cb.pm.up.units()
    {
        for l in cb.pm.up.incoming(n) {
            text.push_str(&format!(
                "cb_{} → {}: τ {:.3}, w {:.0}\n",
                l.from,
                node_label(pm, n),
                l.tau,
                l.weight
            ));
        }
    }
    text
}

fn m1_cell_text(model: &BodyModel, pm: &Premotor, m: usize) -> String {
    let names = crate::body::pose::cell_names(&model.skeleton);
    let mut text = format!(
        "M1 cell {}\n",
        names.get(m).map(String::as_str).unwrap_or("?")
    );
    if m < pm.m1.down.units() {
        for l in pm.m1.down.incoming(m) {
            text.push_str(&format!(
                "{} → cell: τ {:.3} (amplitude {:.3}), w {:.0}\n",
                node_label(pm, l.from),
                l.tau,
                1.0 / l.tau,
                l.weight
            ));
        }
    }
    text
}

fn sequence(
    ui: &mut egui::Ui,
    (pm_e, pm, _): (Entity, &Premotor, &DramaNetwork),
    (cb_e, cb, cb_net): (Entity, &Cerebellum, &DramaNetwork),
    nets: &NetworkView,
) {
    let width = ui.available_width();
    let (rect, response) = ui.allocate_exact_size(egui::vec2(width, 150.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 4.0, egui::Color32::from_gray(24));
    let units = cb_net.connections.units();
    let g: TwoRows = layout::sequence(units, pm.kinds.len(), &frame(rect));
    let mut links = links_into(&cb.pm.up, g.upper.len());
    layout::strongest(&mut links, layout::MOST_LINKS_DRAWN);
    for l in &links {
        if let Some(&u) = g.lower.get(l.from) {
            painter.line_segment(
                [pos(u), pos(g.upper[l.to])],
                egui::Stroke::new(1.0, egui::Color32::from_rgb(120, 150, 220)),
            );
        }
    }
    // a unit's disc no wider than its slot: hundreds of units (a long recording) overlapped into one
    // band that a software rasteriser filled many times over
    let radius = layout::disc_radius(g.lower.len(), rect.width() - 28.0, 6.0);
    // each skill's chain in its own colour
    let skill_of = |u: usize| cb.skill_of.get(u).copied().unwrap_or(0);
    let mut chain_links = links_into(&cb_net.connections, units);
    layout::strongest(&mut chain_links, layout::MOST_LINKS_DRAWN);
    for l in &chain_links {
        let (a, b) = (g.lower[l.from], g.lower[l.to]);
        let mid = layout::below(a, b, 18.0);
        let chain = egui::Stroke::new(1.5, skill_color(skill_of(l.from)));
        painter.line_segment([pos(a), pos(mid)], chain);
        painter.line_segment([pos(mid), pos(b)], chain);
    }
    let pm_y = nets.layers.activities(pm_e);
    let recognised = recognised_nodes(nets);
    let node_radius = layout::disc_radius(g.upper.len(), rect.width() - 16.0, 3.5);
    for (n, &p) in g.upper.iter().enumerate() {
        let active = pm_y.get(n).copied().unwrap_or(0.0) > 0.0;
        painter.circle_filled(
            pos(p),
            node_radius,
            if active {
                egui::Color32::WHITE
            } else {
                egui::Color32::from_gray(150)
            },
        );
        if recognised.contains(&n) {
            painter.circle_stroke(
                pos(p),
                node_radius + 2.5,
                egui::Stroke::new(1.5, RECOGNISED),
            );
        }
    }
    let cb_y = nets.layers.activities(cb_e);
    for (u, &p) in g.lower.iter().enumerate() {
        let y = cb_y.get(u).copied().unwrap_or(0.0) as f32;
        let color = egui::Color32::from_rgb(60 + (195.0 * y) as u8, 60 + (140.0 * y) as u8, 200);
        painter.circle_filled(pos(p), radius, color);
        if cb.skills.len() > 1 {
            painter.circle_stroke(
                pos(p),
                radius + 0.5,
                egui::Stroke::new(1.5, skill_color(skill_of(u))),
            );
        }
    }
    if let Some(u) = response
        .hover_pos()
        .and_then(|p| layout::hit(&g.lower, point(p), 8.0))
    {
        response.on_hover_text_at_pointer(unit_text(pm, cb, cb_net, &cb_y, u));
    }
}

/// The ring around the PM nodes of the skill being recognised.
const RECOGNISED: egui::Color32 = egui::Color32::from_rgb(250, 210, 60);

/// A skill's colour (a fixed palette, repeating after eight).
pub fn skill_color(k: usize) -> egui::Color32 {
    const PALETTE: [(u8, u8, u8); 8] = [
        (230, 200, 90),
        (90, 200, 230),
        (230, 120, 170),
        (140, 220, 120),
        (200, 150, 250),
        (250, 160, 90),
        (120, 230, 200),
        (220, 220, 220),
    ];
    let (r, g, b) = PALETTE[k % PALETTE.len()];
    egui::Color32::from_rgb(r, g, b)
}

/// While a cue is shown: the PM nodes of the recognised skill's chain that the cue has activated (the
/// nodes the imitator fires again when it performs the skill).
fn recognised_nodes(nets: &NetworkView) -> Vec<usize> {
    let r = &nets.recognition;
    if !r.watching {
        return Vec::new();
    }
    let Some((skill, _)) = r.answer else {
        return r.active_nodes.clone();
    };
    let chain = r.chains.get(skill).cloned().unwrap_or_default();
    r.active_nodes
        .iter()
        .copied()
        .filter(|&n| {
            r.leads
                .get(n)
                .is_some_and(|units| units.iter().any(|u| chain.contains(u)))
        })
        .collect()
}

fn unit_text(pm: &Premotor, cb: &Cerebellum, net: &DramaNetwork, cb_y: &[f64], u: usize) -> String {
    let mut text = format!(
        "cb_{u} — activity {:.3e}\n",
        cb_y.get(u).copied().unwrap_or(0.0)
    );
    for l in net.connections.incoming(u) {
        let ticks = l.tau.ln() / net.params.decay.ln();
        text.push_str(&format!(
            "cb_{} → cb_{u}: τ {:.3e} ({:.2} s), w {:.0}\n",
            l.from,
            l.tau,
            ticks * TICK_SECONDS,
            l.weight
        ));
    }
    for n in 0..cb.pm.up.units() {
        if let Some(l) = cb.pm.up.get(u, n) {
            text.push_str(&format!(
                "cb_{u} → {}: τ {:.3}, w {:.0}\n",
                node_label(pm, n),
                l.tau,
                l.weight
            ));
        }
    }
    text
}
