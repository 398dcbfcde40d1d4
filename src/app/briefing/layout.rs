//! The briefing's layout, worked out before anything is drawn, so that tests can
//! read it: where every label on the map goes (never on another one: offset along
//! a leader line where its anchor is crowded; a label covers no other label's
//! anchor, and no leader runs through a label, wherever the map leaves room),
//! and the contrast of every text colour against its background (WCAG 2.1).

use egui::{Color32, Pos2, Rect, Vec2, pos2, vec2};

/// What a label on the map marks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LabelKind {
    /// An instruction's number.
    Instruction(usize),
    /// A turn's name (T1, …).
    Turn(usize),
    /// The start/finish line.
    Start,
    /// A stop line.
    Stop,
}

/// A label placed on the map (coordinates of the map image, pixels).
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    pub kind: LabelKind,
    pub text: String,
    /// The point it marks.
    pub anchor: Pos2,
    /// Where it is drawn.
    pub rect: Rect,
}

impl Placed {
    /// Whether it sits away from its anchor (and needs a leader line).
    pub fn offset(&self) -> bool {
        !self.rect.expand(2.0).contains(self.anchor)
    }

    /// The leader line as drawn: from the label's centre to its anchor (None when
    /// the label sits on its anchor).
    pub fn leader(&self) -> Option<(Pos2, Pos2)> {
        self.offset().then_some((self.rect.center(), self.anchor))
    }
}

/// Whether the segment a–b passes through `r` (Liang–Barsky clipping).
pub fn segment_hits(a: Pos2, b: Pos2, r: Rect) -> bool {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [
        (-d.x, a.x - r.min.x),
        (d.x, r.max.x - a.x),
        (-d.y, a.y - r.min.y),
        (d.y, r.max.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Pairs (leader's label, label crossed) where a leader line runs through
/// another label.
pub fn crossed_leaders(placed: &[Placed]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (i, p) in placed.iter().enumerate() {
        let Some((a, b)) = p.leader() else { continue };
        for (j, q) in placed.iter().enumerate() {
            if i != j && segment_hits(a, b, q.rect) {
                out.push((i, j));
            }
        }
    }
    out
}

/// A label to place: what, its size, and the point it marks.
pub struct Wanted {
    pub kind: LabelKind,
    pub text: String,
    pub size: Vec2,
    pub anchor: Pos2,
}

/// Gap kept between labels, px.
const GAP_PX: f32 = 4.0;

/// Places `wanted` in order on a map of `bounds`, each at the first free spot of
/// a spiral around its anchor (on it, then rings further out), never overlapping a
/// label placed before it or `keep_clear` and never leaving `bounds`. A label that
/// finds no free spot within the spiral goes to the free spot nearest its anchor
/// on a coarse scan of the whole map; only a map too full for that leaves it where
/// its spiral ended (the layout test would then fail).
pub fn place(wanted: Vec<Wanted>, bounds: Rect, keep_clear: &[Rect]) -> Vec<Placed> {
    let anchors: Vec<Pos2> = wanted.iter().map(|w| w.anchor).collect();
    let mut placed: Vec<Placed> = Vec::with_capacity(wanted.len());
    for (idx, w) in wanted.into_iter().enumerate() {
        let anchor = w.anchor;
        // Free: inside the map, on no other label or kept-clear area. `tidy` also
        // asks that it covers no other label's anchor (so no leader ends under a
        // label), that its own leader runs through no label, and that it lies on
        // no leader drawn before it.
        let free = |r: &Rect, placed: &[Placed], tidy: bool| {
            let leader = (!r.expand(2.0).contains(anchor)).then_some((r.center(), anchor));
            bounds.contains_rect(*r)
                && placed.iter().all(|p| !p.rect.expand(GAP_PX).intersects(*r))
                && keep_clear.iter().all(|k| !k.intersects(*r))
                && (!tidy
                    || (anchors
                        .iter()
                        .enumerate()
                        .all(|(k, a)| k == idx || !r.expand(3.0).contains(*a))
                        && leader.is_none_or(|(a, b)| {
                            placed
                                .iter()
                                .all(|p| !segment_hits(a, b, p.rect.expand(1.0)))
                        })
                        && placed.iter().all(|p| {
                            p.leader()
                                .is_none_or(|(a, b)| !segment_hits(a, b, r.expand(1.0)))
                        })))
        };
        let at = |c: Pos2| Rect::from_center_size(c, w.size);
        let step = w.size.max_elem().max(8.0);
        let spiral = |tidy: bool, rings: usize| {
            for ring in 0..rings {
                let radius = ring as f32 * step * 0.75;
                let around = if ring == 0 { 1 } else { 8 + 4 * ring };
                for i in 0..around {
                    let a = std::f32::consts::TAU * i as f32 / around as f32;
                    let r = at(w.anchor + radius * vec2(a.cos(), a.sin()));
                    if free(&r, &placed, tidy) {
                        return Some(r);
                    }
                }
            }
            None
        };
        // A tidy spot near the anchor first, then any free one near it.
        let spot = spiral(true, 14).or_else(|| spiral(false, 10));
        let rect = spot.unwrap_or_else(|| {
            let mut best: Option<(f32, Rect)> = None;
            let (nx, ny) = (
                (bounds.width() / step) as usize,
                (bounds.height() / step) as usize,
            );
            for ix in 0..=nx {
                for iy in 0..=ny {
                    let c = bounds.min + vec2(ix as f32, iy as f32) * step;
                    let r = at(c);
                    let d = c.distance(w.anchor);
                    if free(&r, &placed, false) && best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, r));
                    }
                }
            }
            best.map_or(at(w.anchor), |(_, r)| r)
        });
        placed.push(Placed {
            kind: w.kind,
            text: w.text,
            anchor: w.anchor,
            rect,
        });
    }
    placed
}

/// Whether any two labels overlap (the pairs, by index).
pub fn overlaps(placed: &[Placed]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..placed.len() {
        for j in i + 1..placed.len() {
            if placed[i].rect.intersects(placed[j].rect) {
                out.push((i, j));
            }
        }
    }
    out
}

/// Relative luminance of an sRGB colour (WCAG 2.1).
pub fn luminance(c: Color32) -> f64 {
    let lin = |u: u8| {
        let x = u as f64 / 255.0;
        if x <= 0.040_45 {
            x / 12.92
        } else {
            ((x + 0.055) / 1.055).powf(2.4)
        }
    };
    0.2126 * lin(c.r()) + 0.7152 * lin(c.g()) + 0.0722 * lin(c.b())
}

/// The contrast ratio of two colours, 1 to 21.
pub fn contrast(a: Color32, b: Color32) -> f64 {
    let (la, lb) = (luminance(a), luminance(b));
    (la.max(lb) + 0.05) / (la.min(lb) + 0.05)
}

/// WCAG AA for normal text.
pub const MIN_CONTRAST: f64 = 4.5;

/// `c` darkened (towards black, keeping its hue) until it reads on `background`
/// with at least [`MIN_CONTRAST`].
pub fn readable_on(c: Color32, background: Color32) -> Color32 {
    let mut k = 1.0f32;
    let mut out = c;
    while contrast(out, background) < MIN_CONTRAST && k > 0.0 {
        k -= 0.05;
        out = Color32::from_rgb(
            (c.r() as f32 * k) as u8,
            (c.g() as f32 * k) as u8,
            (c.b() as f32 * k) as u8,
        );
    }
    out
}

/// The rectangle of a map image of `side` px at the origin.
pub fn map_bounds(side: f32) -> Rect {
    Rect::from_min_size(pos2(0.0, 0.0), vec2(side, side))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crowded_labels_do_not_overlap() {
        let wanted: Vec<Wanted> = (0..30)
            .map(|i| Wanted {
                kind: LabelKind::Instruction(i),
                text: i.to_string(),
                size: vec2(36.0, 36.0),
                anchor: pos2(200.0 + i as f32, 200.0),
            })
            .collect();
        let placed = place(wanted, map_bounds(600.0), &[]);
        assert!(overlaps(&placed).is_empty());
        assert!(placed[1].offset());
    }

    /// Two labels for one point (the start line and the first instruction): each
    /// leaves the point free for the other, and neither leader runs through a label.
    #[test]
    fn labels_of_one_point_leave_it_free_and_leaders_cross_no_label() {
        let wanted = vec![
            Wanted {
                kind: LabelKind::Instruction(1),
                text: "1".into(),
                size: vec2(36.0, 36.0),
                anchor: pos2(300.0, 300.0),
            },
            Wanted {
                kind: LabelKind::Instruction(2),
                text: "2".into(),
                size: vec2(36.0, 36.0),
                anchor: pos2(330.0, 300.0),
            },
            Wanted {
                kind: LabelKind::Start,
                text: "START / FINISH".into(),
                size: vec2(150.0, 26.0),
                anchor: pos2(301.0, 302.0),
            },
        ];
        let placed = place(wanted, map_bounds(600.0), &[]);
        assert!(overlaps(&placed).is_empty());
        assert!(
            crossed_leaders(&placed).is_empty(),
            "{:?}",
            crossed_leaders(&placed)
        );
        for (i, p) in placed.iter().enumerate() {
            for (j, q) in placed.iter().enumerate() {
                assert!(
                    i == j || !p.rect.contains(q.anchor),
                    "{i} covers {j}'s point"
                );
            }
        }
    }

    #[test]
    fn a_segment_meets_a_rectangle_only_where_it_passes_through() {
        let r = Rect::from_min_max(pos2(10.0, 10.0), pos2(20.0, 20.0));
        assert!(segment_hits(pos2(0.0, 15.0), pos2(30.0, 15.0), r));
        assert!(
            segment_hits(pos2(15.0, 15.0), pos2(40.0, 40.0), r),
            "from inside"
        );
        assert!(!segment_hits(pos2(0.0, 0.0), pos2(30.0, 5.0), r));
        assert!(
            !segment_hits(pos2(0.0, 15.0), pos2(9.0, 15.0), r),
            "stops short"
        );
        assert!(
            !segment_hits(pos2(25.0, 0.0), pos2(25.0, 30.0), r),
            "parallel, beside"
        );
    }

    #[test]
    fn contrast_follows_wcag() {
        assert!((contrast(Color32::BLACK, Color32::WHITE) - 21.0).abs() < 1e-9);
        let green = Color32::from_rgb(41, 199, 77);
        assert!(contrast(green, Color32::WHITE) < MIN_CONTRAST);
        assert!(contrast(readable_on(green, Color32::WHITE), Color32::WHITE) >= MIN_CONTRAST);
    }
}
