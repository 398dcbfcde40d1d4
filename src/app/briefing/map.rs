//! The sheet's map: the labels wanted and where they go (numbered instructions, the
//! start/finish and stop lines, the turns), and the map drawn with its decorations.

use super::*;

/// The map's labels, most important first: the instruction numbers, then the
/// start and stop lines, then the turns; `at` places a lap distance on the map.
pub(super) fn map_labels(
    scenario: &Scenario,
    plan: &[Instruction],
    turns: &[Turn],
    at: &impl Fn(f64) -> Option<Pos2>,
) -> Vec<Wanted> {
    let mut wanted: Vec<Wanted> = plan
        .iter()
        .enumerate()
        .filter_map(|(k, i)| {
            at(i.from_m).map(|anchor| Wanted {
                kind: LabelKind::Instruction(k + 1),
                text: (k + 1).to_string(),
                size: vec2(2.0 * MARKER_R, 2.0 * MARKER_R),
                anchor,
            })
        })
        .collect();
    if let Some(a) = at(0.0) {
        wanted.push(Wanted {
            kind: LabelKind::Start,
            text: if scenario.track.closed {
                "START / FINISH".into()
            } else {
                "START".into()
            },
            size: vec2(190.0, 30.0),
            anchor: a,
        });
    }
    for &d in &scenario.race.stops_m {
        if let Some(a) = at(d) {
            wanted.push(Wanted {
                kind: LabelKind::Stop,
                text: format!("STOP {d:.0} m"),
                size: vec2(150.0, 30.0),
                anchor: a,
            });
        }
    }
    for t in turns {
        if let Some(a) = at(t.apex_m) {
            wanted.push(Wanted {
                kind: LabelKind::Turn(t.number),
                text: format!("T{}", t.number),
                size: vec2(50.0, 30.0),
                anchor: turn_label_anchor(a, t, at),
            });
        }
    }
    wanted
}

/// A turn's label goes on the outside of the bend: away from the centre of the
/// circle through the points 40 m either side of the apex.
pub(super) fn turn_label_anchor(apex: Pos2, t: &Turn, at: &impl Fn(f64) -> Option<Pos2>) -> Pos2 {
    let (Some(a), Some(b)) = (at(t.apex_m - 40.0), at(t.apex_m + 40.0)) else {
        return apex;
    };
    let chord_mid = pos2(0.5 * (a.x + b.x), 0.5 * (a.y + b.y));
    let out = apex - chord_mid;
    if out.length() < 1e-3 {
        apex
    } else {
        apex + out.normalized() * 34.0
    }
}

/// Text painted on the map: a paper box with a dark outline and ink.
pub(super) fn map_text(
    painter: &egui::Painter,
    st: &mut SheetLayout,
    rect: Rect,
    text: &str,
    size: f32,
) {
    painter.rect(
        rect,
        4.0,
        PAPER,
        Stroke::new(2.0, INK),
        egui::StrokeKind::Inside,
    );
    painter.text(
        rect.center(),
        Align2::CENTER_CENTER,
        text,
        FontId::proportional(size),
        INK,
    );
    st.texts.push((INK, PAPER));
}

pub(super) fn map_ui(ui: &mut egui::Ui, st: &mut Sheet, tex: &egui::TextureHandle, rect: Rect) {
    let painter = ui.painter_at(rect);
    painter.image(
        tex.id(),
        rect,
        Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
        Color32::WHITE,
    );
    let o = rect.min.to_vec2();
    // Start and stop lines across the track.
    for (p, across) in &st.lines {
        let p = *p + o;
        painter.line_segment(
            [p - *across * 16.0, p + *across * 16.0],
            Stroke::new(5.0, INK),
        );
    }
    // Direction of travel.
    if let Some((tail, tip)) = st.arrow {
        painter.arrow(tail + o, tip - tail, Stroke::new(6.0, INK));
    }
    let l = &mut st.layout;
    for p in &l.labels.clone() {
        let r = p.rect.translate(o);
        let anchor = p.anchor + o;
        if p.offset() {
            // From the label's centre: the label, drawn after, covers its part.
            painter.line_segment([r.center(), anchor], Stroke::new(2.0, INK));
            painter.circle_filled(anchor, 4.0, INK);
        }
        match p.kind {
            LabelKind::Instruction(k) => {
                let kind = st.instructions[k - 1].kind;
                painter.circle(
                    r.center(),
                    MARKER_R,
                    PAPER,
                    Stroke::new(5.0, readable_on(kind_color(kind), PAPER)),
                );
                painter.text(
                    r.center(),
                    Align2::CENTER_CENTER,
                    &p.text,
                    FontId::proportional(22.0),
                    INK,
                );
                l.texts.push((INK, PAPER));
            }
            _ => map_text(&painter, l, r, &p.text, 20.0),
        }
    }
    // Scale bar, bottom right.
    let (bar_px, bar_m) = st.scale;
    let y = rect.bottom() - 30.0;
    let x0 = rect.right() - 20.0 - bar_px;
    painter.rect_filled(
        Rect::from_min_size(pos2(x0 - 8.0, y - 38.0), vec2(bar_px + 16.0, 58.0)),
        4.0,
        PAPER,
    );
    painter.line_segment([pos2(x0, y), pos2(x0 + bar_px, y)], Stroke::new(6.0, INK));
    for x in [x0, x0 + bar_px] {
        painter.line_segment(
            [pos2(x, y - 10.0), pos2(x, y + 10.0)],
            Stroke::new(3.0, INK),
        );
    }
    painter.text(
        pos2(x0 + 0.5 * bar_px, y - 14.0),
        Align2::CENTER_BOTTOM,
        format!("{bar_m:.0} m"),
        FontId::proportional(20.0),
        INK,
    );
    l.texts.push((INK, PAPER));
    // North arrow, top right.
    let c = pos2(rect.right() - 45.0, rect.top() + 75.0);
    painter.circle_filled(c, 36.0, PAPER);
    painter.arrow(c - st.north * 26.0, st.north * 52.0, Stroke::new(5.0, INK));
    painter.text(
        c + st.north * 50.0,
        Align2::CENTER_CENTER,
        "N",
        FontId::proportional(22.0),
        INK,
    );
    l.texts.push((INK, PAPER));
}
