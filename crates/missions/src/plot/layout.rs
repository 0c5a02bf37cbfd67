//! Chart layout (margins, ranges, ticks, legend) and drawing onto a backend-neutral
//! [`Canvas`], so SVG and PNG output share every coordinate.

use super::font::{self, CAP, LINE};
use super::ticks;
use super::{Anchor, Chart, Color, Figure, Item, LegendPos, Marker, Style};

/// An axis-aligned rectangle in pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Rect {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

/// Vertical text alignment (relative to the capitals' box).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum VAlign {
    Top,
    Middle,
}

/// A text request. With `rotated` the text reads bottom to top (90° counter-clockwise) and
/// `h`/`v` apply in the text's own frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TextSpec<'a> {
    pub x: f64,
    pub y: f64,
    pub text: &'a str,
    pub scale: u32,
    pub color: Color,
    pub h: Anchor,
    pub v: VAlign,
    pub rotated: bool,
}

impl TextSpec<'_> {
    /// Offsets (along the text, across the text, downwards) of the box's start/top corner
    /// from the anchor point.
    pub(super) fn box_offsets(&self) -> (f64, f64) {
        let w = f64::from(font::text_width(self.text) * self.scale);
        let h = f64::from(CAP * self.scale);
        let u = match self.h {
            Anchor::Start => 0.0,
            Anchor::Middle => -(w / 2.0).round(),
            Anchor::End => -w,
        };
        let v = match self.v {
            VAlign::Top => 0.0,
            VAlign::Middle => -(h / 2.0).round(),
        };
        (u, v)
    }
}

/// What the chart layout draws with; pixel coordinates, y down.
pub(crate) trait Canvas {
    fn fill_rect(&mut self, r: Rect, c: Color);
    fn stroke(&mut self, pts: &[(f64, f64)], c: Color, width: f64, dashed: bool, closed: bool);
    fn fill(&mut self, pts: &[(f64, f64)], c: Color);
    fn marker(&mut self, x: f64, y: f64, m: Marker, size: f64, c: Color);
    fn text(&mut self, t: &TextSpec<'_>);
    fn clip(&mut self, r: Option<Rect>);
}

/// Where a chart's data lands in its image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotArea {
    /// Left edge of the plot area (px).
    pub left: f64,
    /// Top edge (px).
    pub top: f64,
    /// Width (px).
    pub width: f64,
    /// Height (px).
    pub height: f64,
    /// Data range shown on x.
    pub x_range: (f64, f64),
    /// Data range shown on y.
    pub y_range: (f64, f64),
}

/// Pixel coordinates are clamped to this magnitude so far-off data stays finite.
const PX_LIMIT: f64 = 1e7;

impl PlotArea {
    /// Pixel position (x right, y down) of a data point.
    pub fn to_px(&self, x: f64, y: f64) -> (f64, f64) {
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        let px = self.left + (x - x0) / (x1 - x0) * self.width;
        let py = self.top + (y1 - y) / (y1 - y0) * self.height;
        (px.clamp(-PX_LIMIT, PX_LIMIT), py.clamp(-PX_LIMIT, PX_LIMIT))
    }
    fn rect(&self) -> Rect {
        Rect { x: self.left, y: self.top, w: self.width, h: self.height }
    }
}

#[derive(Clone, Debug)]
enum Swatch {
    Line(Color, f64, bool),
    Patch(Option<Color>, Color, f64),
    Marker(Marker, f64, Color),
}

struct Layout {
    area: PlotArea,
    xticks: Vec<f64>,
    xstep: f64,
    yticks: Vec<f64>,
    ystep: f64,
    legend: Vec<(String, Swatch)>,
    /// Where the legend box goes (`None` without entries).
    legend_rect: Option<Rect>,
    title_scale: u32,
}

/// Legend row height for a text scale.
fn legend_row(s: u32) -> f64 {
    f64::from(LINE * s) + 8.0
}

fn legend_box(pos: LegendPos, a: &PlotArea, lw: f64, lh: f64, cap: f64) -> Rect {
    let bottom = a.top + a.height;
    let (x, y) = match pos {
        LegendPos::Right | LegendPos::Auto => (a.left + a.width + 8.0 + cap, a.top),
        LegendPos::TopRight => (a.left + a.width - lw - 8.0, a.top + 8.0),
        LegendPos::TopLeft => (a.left + 8.0, a.top + 8.0),
        LegendPos::BottomRight => (a.left + a.width - lw - 8.0, bottom - lh - 8.0),
        LegendPos::BottomLeft | LegendPos::None => (a.left + 8.0, bottom - lh - 8.0),
    };
    Rect { x: x.round(), y: y.round(), w: lw, h: lh }
}

/// Calls `f` with points (px) along everything the chart draws, at most ~3 px apart; stops
/// early when `f` returns true. Returns whether it did.
fn any_drawn_point(chart: &Chart, a: &PlotArea, f: &mut dyn FnMut(f64, f64) -> bool) -> bool {
    fn along(pts: &[(f64, f64)], closed: bool, f: &mut dyn FnMut(f64, f64) -> bool) -> bool {
        let n = pts.len();
        let segs = if closed && n > 2 { n } else { n.saturating_sub(1) };
        for i in 0..segs {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            let len = ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt();
            let k = ((len / 3.0).ceil() as usize).clamp(1, 100_000);
            for j in 0..=k {
                let t = j as f64 / k as f64;
                if f(p.0 + (q.0 - p.0) * t, p.1 + (q.1 - p.1) * t) {
                    return true;
                }
            }
        }
        n == 1 && f(pts[0].0, pts[0].1)
    }
    for item in &chart.items {
        let hit = match item {
            Item::Line { pts, .. } => finite_runs(a, pts).iter().any(|r| along(r, false, f)),
            Item::Band { xs, lo, hi, .. } => xs.iter().zip(lo).zip(hi).any(|((&x, &l), &h)| {
                x.is_finite()
                    && l.is_finite()
                    && h.is_finite()
                    && along(&[a.to_px(x, l), a.to_px(x, h)], false, f)
            }),
            Item::Scatter { pts, style } => {
                let r = style.marker_size / 2.0;
                pts.iter().filter(|(x, y)| x.is_finite() && y.is_finite()).any(|&(x, y)| {
                    let (px, py) = a.to_px(x, y);
                    f(px - r, py - r) || f(px + r, py - r) || f(px - r, py + r) || f(px + r, py + r)
                })
            }
            Item::Polygon { pts, .. } => finite_runs(a, pts).iter().any(|r| along(r, true, f)),
            Item::Circle { center, radius, .. } => {
                let r = radius.abs();
                center.0.is_finite() && center.1.is_finite() && r.is_finite() && {
                    let poly: Vec<_> = (0..36)
                        .map(|k| {
                            let t = f64::from(k) * std::f64::consts::TAU / 36.0;
                            a.to_px(center.0 + r * t.cos(), center.1 + r * t.sin())
                        })
                        .collect();
                    along(&poly, true, f)
                }
            }
            Item::HLine { y, .. } => {
                y.is_finite() && {
                    let py = a.to_px(0.0, *y).1;
                    along(&[(a.left, py), (a.left + a.width, py)], false, f)
                }
            }
            Item::VLine { x, .. } => {
                x.is_finite() && {
                    let px = a.to_px(*x, 0.0).0;
                    along(&[(px, a.top), (px, a.top + a.height)], false, f)
                }
            }
            Item::Text { at, text, .. } | Item::PointLabel { at, text, .. } => {
                at.0.is_finite() && at.1.is_finite() && {
                    let (px, py) = a.to_px(at.0, at.1);
                    let w = f64::from(font::text_width(text) * chart.text_scale);
                    along(&[(px - w, py), (px + w, py)], false, f)
                }
            }
        };
        if hit {
            return true;
        }
    }
    false
}

const PAD: f64 = 10.0;
const TICK: f64 = 5.0;

fn band_fill(style: &Style) -> Color {
    style.fill.unwrap_or(style.color.with_alpha(64))
}

fn legend_entries(chart: &Chart) -> Vec<(String, Swatch)> {
    let mut out = Vec::new();
    for item in &chart.items {
        let (style, swatch) = match item {
            Item::Line { style, .. } | Item::HLine { style, .. } | Item::VLine { style, .. } => {
                (style, Swatch::Line(style.color, style.width, style.dashed))
            }
            Item::Band { style, .. } => {
                (style, Swatch::Patch(Some(band_fill(style)), style.color, 0.0))
            }
            Item::Scatter { style, .. } => {
                (style, Swatch::Marker(style.marker, style.marker_size.min(14.0), style.color))
            }
            Item::Polygon { style, .. } | Item::Circle { style, .. } => {
                (style, Swatch::Patch(style.fill, style.color, style.width))
            }
            Item::Text { .. } | Item::PointLabel { .. } => continue,
        };
        if let Some(l) = &style.label {
            // One entry per label: items labelled alike (e.g. every swimmer) share it.
            if !l.is_empty() && !out.iter().any(|(o, _)| o == l) {
                out.push((l.clone(), swatch));
            }
        }
    }
    out
}

/// Finite data bounds (x, y) over all items.
fn data_bounds(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let mut bx = (f64::INFINITY, f64::NEG_INFINITY);
    let mut by = bx;
    let add = |b: &mut (f64, f64), v: f64| {
        if v.is_finite() {
            b.0 = b.0.min(v);
            b.1 = b.1.max(v);
        }
    };
    for item in &chart.items {
        match item {
            Item::Line { pts, .. } | Item::Scatter { pts, .. } | Item::Polygon { pts, .. } => {
                for &(x, y) in pts {
                    if x.is_finite() && y.is_finite() {
                        add(&mut bx, x);
                        add(&mut by, y);
                    }
                }
            }
            Item::Band { xs, lo, hi, .. } => {
                for ((&x, &l), &h) in xs.iter().zip(lo).zip(hi) {
                    if x.is_finite() && l.is_finite() && h.is_finite() {
                        add(&mut bx, x);
                        add(&mut by, l);
                        add(&mut by, h);
                    }
                }
            }
            Item::Circle { center, radius, .. } => {
                let r = radius.abs();
                if center.0.is_finite() && center.1.is_finite() && r.is_finite() {
                    add(&mut bx, center.0 - r);
                    add(&mut bx, center.0 + r);
                    add(&mut by, center.1 - r);
                    add(&mut by, center.1 + r);
                }
            }
            Item::HLine { y, .. } => add(&mut by, *y),
            Item::VLine { x, .. } => add(&mut bx, *x),
            Item::Text { at, .. } | Item::PointLabel { at, .. } => {
                if at.0.is_finite() && at.1.is_finite() {
                    add(&mut bx, at.0);
                    add(&mut by, at.1);
                }
            }
        }
    }
    (bx, by)
}

fn label_width(v: &[f64], step: f64, scale: u32) -> f64 {
    v.iter()
        .map(|&t| f64::from(font::text_width(&ticks::format_tick(t, step)) * scale))
        .fold(0.0, f64::max)
}

/// Widens the narrower range so one unit has the same pixel length on both axes.
fn equalize(xr: (f64, f64), yr: (f64, f64), pw: f64, ph: f64) -> ((f64, f64), (f64, f64)) {
    let sx = pw / (xr.1 - xr.0);
    let sy = ph / (yr.1 - yr.0);
    let s = sx.min(sy);
    let widen = |r: (f64, f64), len: f64| {
        let c = 0.5 * (r.0 + r.1);
        let half = 0.5 * len / s;
        (c - half, c + half)
    };
    (widen(xr, pw), widen(yr, ph))
}

fn x_ticks(xr: (f64, f64), pw: f64, scale: u32, integer: bool) -> (Vec<f64>, f64) {
    let mut target = ((pw / 90.0) as usize).clamp(3, 10);
    loop {
        let (mut t, mut step) = ticks::ticks(xr.0, xr.1, target);
        if integer && step.fract() != 0.0 {
            // A whole step (1, 2, 3, 5, ...) at its multiples in the range.
            step = step.ceil();
            let first = (xr.0 / step).ceil() as i64;
            let last = (xr.1 / step).floor() as i64;
            t = (first..=last).map(|k| k as f64 * step).collect();
        }
        let lw = label_width(&t, step, scale) + 14.0;
        let spacing = if t.len() > 1 { pw * step / (xr.1 - xr.0) } else { f64::INFINITY };
        if lw <= spacing || target <= 2 {
            return (t, step);
        }
        target -= 1;
    }
}

fn compute_layout(chart: &Chart, ox: f64, oy: f64) -> Layout {
    if chart.legend != LegendPos::Auto {
        return compute_with(chart, ox, oy, chart.legend);
    }
    let mut inside = compute_with(chart, ox, oy, LegendPos::TopRight);
    let Some(r0) = inside.legend_rect else {
        return inside;
    };
    let s = f64::from(CAP * chart.text_scale);
    for pos in
        [LegendPos::TopRight, LegendPos::TopLeft, LegendPos::BottomRight, LegendPos::BottomLeft]
    {
        let r = legend_box(pos, &inside.area, r0.w, r0.h, s);
        let m = 4.0;
        let fits = r.w + 16.0 <= inside.area.width && r.h + 16.0 <= inside.area.height;
        let covered = any_drawn_point(chart, &inside.area, &mut |x, y| {
            x >= r.x - m && x <= r.x + r.w + m && y >= r.y - m && y <= r.y + r.h + m
        });
        if fits && !covered {
            inside.legend_rect = Some(r);
            return inside;
        }
    }
    compute_with(chart, ox, oy, LegendPos::Right)
}

fn compute_with(chart: &Chart, ox: f64, oy: f64, legend_pos: LegendPos) -> Layout {
    let s = chart.text_scale;
    let cap = f64::from(CAP * s);
    let w = f64::from(chart.width);
    let h = f64::from(chart.height);
    let (bx, by) = data_bounds(chart);
    let xr0 = chart.x_range.unwrap_or_else(|| ticks::padded_range(bx.0, bx.1, 0.04));
    let yr0 = chart.y_range.unwrap_or_else(|| ticks::padded_range(by.0, by.1, 0.04));

    // A larger title where the chart is wide enough for it.
    let mut title_scale = if w >= 600.0 { s + 1 } else { s };
    while title_scale > 1 && f64::from(font::text_width(&chart.title) * title_scale) > w - 2.0 * PAD
    {
        title_scale -= 1;
    }
    let top = if chart.title.is_empty() {
        PAD + cap / 2.0
    } else {
        PAD + f64::from(CAP * title_scale) + 2.0 * PAD
    };
    let bottom = TICK + 6.0 + cap + if chart.x_label.is_empty() { 0.0 } else { 12.0 + cap } + PAD;
    let mut legend =
        if chart.legend == LegendPos::None { Vec::new() } else { legend_entries(chart) };
    // Labels longer than ~40% of the chart width are shortened with "...".
    let max_chars = (((w * 0.4 - 52.0) / f64::from(font::ADVANCE * s)) as usize).max(6);
    for (l, _) in &mut legend {
        if l.chars().count() > max_chars {
            *l = l.chars().take(max_chars - 3).chain("...".chars()).collect();
        }
    }
    let legend_text_w =
        legend.iter().map(|(l, _)| f64::from(font::text_width(l) * s)).fold(0.0, f64::max);
    let legend_w = if legend.is_empty() { 0.0 } else { legend_text_w + 28.0 + 8.0 + 16.0 };
    let right = PAD
        + cap * 2.0
        + if legend_pos == LegendPos::Right && !legend.is_empty() { legend_w + 8.0 } else { 0.0 };
    let ph = (h - top - bottom).max(10.0);
    let ytarget = ((ph / 60.0) as usize).clamp(3, 10);
    let y_label_w = if chart.y_label.is_empty() { 0.0 } else { cap + 12.0 };

    let mut xr = xr0;
    let mut yr = yr0;
    let mut left = PAD + y_label_w + cap * 3.0;
    for _ in 0..3 {
        let pw = (w - left - right).max(10.0);
        if chart.equal_aspect {
            (xr, yr) = equalize(xr0, yr0, pw, ph);
        }
        let (yt, ystep) = ticks::ticks(yr.0, yr.1, ytarget);
        left = (PAD + y_label_w + label_width(&yt, ystep, s) + 6.0 + TICK).round();
    }
    let pw = (w - left - right).max(10.0).round();
    if chart.equal_aspect {
        (xr, yr) = equalize(xr0, yr0, pw, ph.round());
    }
    let (yticks, ystep) = ticks::ticks(yr.0, yr.1, ytarget);
    let (xticks, xstep) = x_ticks(xr, pw, s, chart.integer_x);
    let area = PlotArea {
        left: ox + left,
        top: (oy + top).round(),
        width: pw,
        height: ph.round(),
        x_range: xr,
        y_range: yr,
    };
    let legend_rect = (!legend.is_empty()).then(|| {
        let lh = legend_row(s) * legend.len() as f64 + 8.0;
        legend_box(legend_pos, &area, legend_w, lh, cap)
    });
    Layout { area, xticks, xstep, yticks, ystep, legend, legend_rect, title_scale }
}

/// The plot area of a chart placed at `(ox, oy)`.
pub(crate) fn compute(chart: &Chart, ox: f64, oy: f64) -> PlotArea {
    compute_layout(chart, ox, oy).area
}

/// Splits points into runs of finite points, mapped to pixels.
fn finite_runs(area: &PlotArea, pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for &(x, y) in pts {
        if x.is_finite() && y.is_finite() {
            cur.push(area.to_px(x, y));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

fn draw_item(item: &Item, area: &PlotArea, scale: u32, c: &mut dyn Canvas) {
    match item {
        Item::Line { pts, style } => {
            for run in finite_runs(area, pts) {
                if run.len() >= 2 {
                    c.stroke(&run, style.color, style.width, style.dashed, false);
                }
            }
        }
        Item::Band { xs, lo, hi, style } => {
            let mut upper = Vec::new();
            let mut lower = Vec::new();
            let fill = band_fill(style);
            let mut flush = |upper: &mut Vec<(f64, f64)>, lower: &mut Vec<(f64, f64)>| {
                if upper.len() >= 2 {
                    let mut poly = std::mem::take(upper);
                    poly.extend(lower.drain(..).rev());
                    c.fill(&poly, fill);
                }
                upper.clear();
                lower.clear();
            };
            for ((&x, &l), &h) in xs.iter().zip(lo).zip(hi) {
                if x.is_finite() && l.is_finite() && h.is_finite() {
                    upper.push(area.to_px(x, h));
                    lower.push(area.to_px(x, l));
                } else {
                    flush(&mut upper, &mut lower);
                }
            }
            flush(&mut upper, &mut lower);
        }
        Item::Scatter { pts, style } => {
            for &(x, y) in pts {
                if x.is_finite() && y.is_finite() {
                    let (px, py) = area.to_px(x, y);
                    c.marker(px, py, style.marker, style.marker_size, style.color);
                }
            }
        }
        Item::Polygon { pts, style } => {
            let poly: Vec<_> = pts
                .iter()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|&(x, y)| area.to_px(x, y))
                .collect();
            draw_shape(&poly, style, c);
        }
        Item::Circle { center, radius, style } => {
            let r = radius.abs();
            if center.0.is_finite() && center.1.is_finite() && r.is_finite() {
                let poly: Vec<_> = (0..72)
                    .map(|k| {
                        let a = f64::from(k) * std::f64::consts::TAU / 72.0;
                        area.to_px(center.0 + r * a.cos(), center.1 + r * a.sin())
                    })
                    .collect();
                draw_shape(&poly, style, c);
            }
        }
        Item::HLine { y, style } => {
            if y.is_finite() {
                let (_, py) = area.to_px(area.x_range.0, *y);
                let pts = [(area.left, py), (area.left + area.width, py)];
                c.stroke(&pts, style.color, style.width, style.dashed, false);
            }
        }
        Item::VLine { x, style } => {
            if x.is_finite() {
                let (px, _) = area.to_px(*x, area.y_range.0);
                let pts = [(px, area.top), (px, area.top + area.height)];
                c.stroke(&pts, style.color, style.width, style.dashed, false);
            }
        }
        Item::PointLabel { .. } => {} // placed together by `draw_point_labels`
        Item::Text { at, text, anchor, style } => {
            if at.0.is_finite() && at.1.is_finite() {
                let (px, py) = area.to_px(at.0, at.1);
                c.text(&TextSpec {
                    x: px.round(),
                    y: py.round(),
                    text,
                    scale,
                    color: style.color,
                    h: *anchor,
                    v: VAlign::Middle,
                    rotated: false,
                });
            }
        }
    }
}

/// Places and draws every [`Item::PointLabel`], in order: each at the first of the
/// candidate places around its point (right, left, above, below, the diagonals; then the
/// same further out, with a leader line) whose box stays in the plot area and overlaps no
/// label placed before and no scatter marker. A label with no such place is left out.
fn draw_point_labels(chart: &Chart, a: &PlotArea, scale: u32, c: &mut dyn Canvas) {
    let h = f64::from(CAP * scale);
    let overlaps = |p: &Rect, q: &Rect| {
        p.x < q.x + q.w && q.x < p.x + p.w && p.y < q.y + q.h && q.y < p.y + p.h
    };
    // Scatter markers (and the label points themselves) are obstacles.
    let mut taken: Vec<Rect> = Vec::new();
    for item in &chart.items {
        let (pts, r): (Vec<(f64, f64)>, f64) = match item {
            Item::Scatter { pts, style } => (pts.clone(), style.marker_size / 2.0 + 1.0),
            Item::PointLabel { at, .. } => (vec![*at], 3.0),
            _ => continue,
        };
        for (x, y) in pts.into_iter().filter(|(x, y)| x.is_finite() && y.is_finite()) {
            let (px, py) = a.to_px(x, y);
            taken.push(Rect { x: px - r, y: py - r, w: 2.0 * r, h: 2.0 * r });
        }
    }
    let area = a.rect();
    for item in &chart.items {
        let Item::PointLabel { at, text, style } = item else { continue };
        if !(at.0.is_finite() && at.1.is_finite()) {
            continue;
        }
        let (px, py) = a.to_px(at.0, at.1);
        let w = f64::from(font::text_width(text) * scale);
        let mut placed = None;
        'search: for ring in 1..=6 {
            let d = 6.0 * f64::from(ring) + if ring > 1 { 6.0 } else { 0.0 };
            // Box top-left corners around the point at distance d.
            let cands = [
                (px + d, py - h / 2.0),
                (px - d - w, py - h / 2.0),
                (px - w / 2.0, py - d - h),
                (px - w / 2.0, py + d),
                (px + d * 0.7, py - d * 0.7 - h),
                (px - d * 0.7 - w, py - d * 0.7 - h),
                (px + d * 0.7, py + d * 0.7),
                (px - d * 0.7 - w, py + d * 0.7),
            ];
            for (x, y) in cands {
                let r = Rect { x: x.round(), y: y.round(), w, h };
                let inside = r.x >= area.x
                    && r.y >= area.y
                    && r.x + r.w <= area.x + area.w
                    && r.y + r.h <= area.y + area.h;
                if inside && !taken.iter().any(|t| overlaps(t, &r)) {
                    placed = Some((r, ring));
                    break 'search;
                }
            }
        }
        let Some((r, ring)) = placed else { continue };
        taken.push(Rect { x: r.x - 1.0, y: r.y - 1.0, w: r.w + 2.0, h: r.h + 2.0 });
        if ring > 1 {
            // Leader from the point to the nearest point of the box.
            let (qx, qy) = (px.clamp(r.x, r.x + r.w), py.clamp(r.y, r.y + r.h));
            c.stroke(&[(px, py), (qx, qy)], style.color.with_alpha(160), 1.0, false, false);
        }
        c.text(&TextSpec {
            x: r.x,
            y: r.y,
            text,
            scale,
            color: style.color,
            h: Anchor::Start,
            v: VAlign::Top,
            rotated: false,
        });
    }
}

fn draw_shape(poly: &[(f64, f64)], style: &Style, c: &mut dyn Canvas) {
    if poly.len() < 2 {
        return;
    }
    if let Some(f) = style.fill {
        if poly.len() >= 3 {
            c.fill(poly, f);
        }
    }
    if style.width > 0.0 && style.color.a > 0 {
        c.stroke(poly, style.color, style.width, style.dashed, poly.len() >= 3);
    }
}

fn draw_swatch(sw: &Swatch, x: f64, yc: f64, c: &mut dyn Canvas) {
    match *sw {
        Swatch::Line(col, w, dashed) => {
            c.stroke(&[(x, yc), (x + 28.0, yc)], col, w.min(4.0), dashed, false);
        }
        Swatch::Patch(fill, stroke, w) => {
            let r = Rect { x: x + 2.0, y: yc - 7.0, w: 24.0, h: 14.0 };
            if let Some(f) = fill {
                c.fill_rect(r, f);
            }
            if w > 0.0 && stroke.a > 0 {
                let pts = [(r.x, r.y), (r.x + r.w, r.y), (r.x + r.w, r.y + r.h), (r.x, r.y + r.h)];
                c.stroke(&pts, stroke, w.min(3.0), false, true);
            }
        }
        Swatch::Marker(m, size, col) => c.marker(x + 14.0, yc, m, size, col),
    }
}

fn text<'a>(x: f64, y: f64, s: &'a str, scale: u32, h: Anchor, v: VAlign) -> TextSpec<'a> {
    TextSpec { x, y, text: s, scale, color: Color::BLACK, h, v, rotated: false }
}

fn draw_chart(chart: &Chart, ox: f64, oy: f64, cw: f64, ch: f64, c: &mut dyn Canvas) {
    let lay = compute_layout(chart, ox, oy);
    let a = lay.area;
    let s = chart.text_scale;
    let cap = f64::from(CAP * s);
    c.fill_rect(Rect { x: ox, y: oy, w: cw, h: ch }, Color::WHITE);
    // Grid.
    let (_, x_bottom) = (a.left, a.top + a.height);
    if chart.grid {
        for &t in &lay.xticks {
            let px = a.to_px(t, 0.0).0.round() + 0.5;
            c.stroke(&[(px, a.top), (px, x_bottom)], Color::LIGHT_GRAY, 1.0, false, false);
        }
        for &t in &lay.yticks {
            let py = a.to_px(0.0, t).1.round() + 0.5;
            c.stroke(&[(a.left, py), (a.left + a.width, py)], Color::LIGHT_GRAY, 1.0, false, false);
        }
    }
    // Data.
    c.clip(Some(a.rect()));
    for item in &chart.items {
        draw_item(item, &a, s, c);
    }
    draw_point_labels(chart, &a, s, c);
    c.clip(None);
    // Frame, ticks and tick labels.
    let frame = [
        (a.left + 0.5, a.top + 0.5),
        (a.left + a.width - 0.5, a.top + 0.5),
        (a.left + a.width - 0.5, x_bottom - 0.5),
        (a.left + 0.5, x_bottom - 0.5),
    ];
    c.stroke(&frame, Color::BLACK, 1.0, false, true);
    for &t in &lay.xticks {
        let px = a.to_px(t, 0.0).0.round() + 0.5;
        c.stroke(&[(px, x_bottom), (px, x_bottom + TICK)], Color::BLACK, 1.0, false, false);
        let l = ticks::format_tick(t, lay.xstep);
        c.text(&text(px.floor(), x_bottom + TICK + 6.0, &l, s, Anchor::Middle, VAlign::Top));
    }
    for &t in &lay.yticks {
        let py = a.to_px(0.0, t).1.round() + 0.5;
        c.stroke(&[(a.left - TICK, py), (a.left, py)], Color::BLACK, 1.0, false, false);
        let l = ticks::format_tick(t, lay.ystep);
        c.text(&text(a.left - TICK - 6.0, py.floor(), &l, s, Anchor::End, VAlign::Middle));
    }
    // Title and axis labels.
    if !chart.title.is_empty() {
        let tx = (a.left + a.width / 2.0).round();
        let tw = f64::from(font::text_width(&chart.title) * lay.title_scale);
        // Keep the title inside the cell when the plot area is off-centre.
        let tx = tx.clamp(ox + PAD + tw / 2.0, (ox + cw - PAD - tw / 2.0).max(ox + PAD + tw / 2.0));
        c.text(&text(
            tx.round(),
            oy + PAD + 4.0,
            &chart.title,
            lay.title_scale,
            Anchor::Middle,
            VAlign::Top,
        ));
    }
    if !chart.x_label.is_empty() {
        let y = x_bottom + TICK + 6.0 + cap + 12.0;
        c.text(&text(
            (a.left + a.width / 2.0).round(),
            y,
            &chart.x_label,
            s,
            Anchor::Middle,
            VAlign::Top,
        ));
    }
    if !chart.y_label.is_empty() {
        let mut t = text(
            ox + PAD,
            (a.top + a.height / 2.0).round(),
            &chart.y_label,
            s,
            Anchor::Middle,
            VAlign::Top,
        );
        t.rotated = true;
        c.text(&t);
    }
    // Legend.
    if let Some(r) = lay.legend_rect {
        let row = legend_row(s);
        let Rect { x: lx, y: ly, w: lw, h: lh } = r;
        c.fill_rect(r, Color::rgba(255, 255, 255, 230));
        let border = [
            (lx + 0.5, ly + 0.5),
            (lx + lw - 0.5, ly + 0.5),
            (lx + lw - 0.5, ly + lh - 0.5),
            (lx + 0.5, ly + lh - 0.5),
        ];
        c.stroke(&border, Color::rgb(160, 160, 160), 1.0, false, true);
        for (i, (label, sw)) in lay.legend.iter().enumerate() {
            let yc = (ly + 4.0 + row * (i as f64 + 0.5)).round();
            draw_swatch(sw, lx + 8.0, yc, c);
            c.text(&text(lx + 8.0 + 28.0 + 8.0, yc, label, s, Anchor::Start, VAlign::Middle));
        }
    }
}

/// Draws a whole figure (title, then its charts on the grid).
pub(crate) fn draw_figure(fig: &Figure, c: &mut dyn Canvas) {
    let (cols, rows) = fig.grid_shape();
    let (cw, ch) = fig.cell();
    let th = fig.title_height();
    let total_w = f64::from(cw) * cols as f64;
    let total_h = f64::from(ch) * rows as f64 + f64::from(th);
    c.fill_rect(Rect { x: 0.0, y: 0.0, w: total_w, h: total_h }, Color::WHITE);
    if th > 0 {
        let mut scale = fig.charts.first().map_or(2, |c| c.text_scale) + 1;
        while scale > 1 && f64::from(font::text_width(&fig.title) * scale) > total_w - 2.0 * PAD {
            scale -= 1;
        }
        c.text(&text(
            (total_w / 2.0).round(),
            12.0,
            &fig.title,
            scale,
            Anchor::Middle,
            VAlign::Top,
        ));
    }
    for (i, chart) in fig.charts.iter().enumerate() {
        let (col, row) = (i % cols, i / cols);
        let ox = f64::from(cw) * col as f64;
        let oy = f64::from(th) + f64::from(ch) * row as f64;
        draw_chart(chart, ox, oy, f64::from(chart.width), f64::from(chart.height), c);
    }
}
