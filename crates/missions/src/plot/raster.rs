//! The PNG backend: a small scanline rasterizer (non-zero winding fills with 4x4 coverage
//! anti-aliasing, strokes as unions of segment quads and round joins, bitmap-font text) on
//! an RGB buffer of the output size.

use super::font::{self, ADVANCE};
use super::layout::{Canvas, Rect, TextSpec};
use super::{Color, Marker};

/// Coverage samples per pixel and axis.
const SS: usize = 4;

/// An 8-bit RGB image (row-major, 3 bytes per pixel).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 3` bytes.
    pub data: Vec<u8>,
}

impl RgbImage {
    /// The pixel at `(x, y)`, if inside.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        Some([self.data[i], self.data[i + 1], self.data[i + 2]])
    }
    /// Encodes as PNG.
    pub fn to_png(&self) -> Vec<u8> {
        super::png::encode_rgb(self.width, self.height, &self.data)
    }
}

pub(crate) struct Raster {
    w: usize,
    h: usize,
    buf: Vec<u8>,
    /// Clip in pixels: x0, y0, x1, y1 (exclusive).
    clip: (usize, usize, usize, usize),
    /// Per-pixel sample counts of the pixel row being filled.
    cov: Vec<u16>,
}

#[derive(Clone, Copy)]
struct Edge {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    dir: i32,
}

fn signed_area(p: &[(f64, f64)]) -> f64 {
    let mut a = 0.0;
    for i in 0..p.len() {
        let (x0, y0) = p[i];
        let (x1, y1) = p[(i + 1) % p.len()];
        a += x0 * y1 - x1 * y0;
    }
    a / 2.0
}

fn disc(cx: f64, cy: f64, r: f64) -> Vec<(f64, f64)> {
    let n = ((r * 2.0) as usize).clamp(8, 40);
    (0..n)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / n as f64;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect()
}

/// The filled outline of a marker (for the polygon markers).
pub(crate) fn marker_polygon(x: f64, y: f64, m: Marker, size: f64) -> Vec<(f64, f64)> {
    let r = size / 2.0;
    match m {
        Marker::Square => {
            let h = r * 0.85;
            vec![(x - h, y - h), (x + h, y - h), (x + h, y + h), (x - h, y + h)]
        }
        Marker::Diamond => {
            let h = r * 1.1;
            vec![(x, y - h), (x + h, y), (x, y + h), (x - h, y)]
        }
        Marker::Triangle => {
            let h = r * 1.15;
            [-90.0f64, 30.0, 150.0]
                .iter()
                .map(|d| {
                    let a = d.to_radians();
                    (x + h * a.cos(), y + h * a.sin())
                })
                .collect()
        }
        Marker::Circle | Marker::Cross | Marker::Plus => disc(x, y, r),
    }
}

/// The two strokes of a cross or plus marker.
pub(crate) fn marker_strokes(
    x: f64,
    y: f64,
    m: Marker,
    size: f64,
) -> [((f64, f64), (f64, f64)); 2] {
    let r = size / 2.0;
    if m == Marker::Plus {
        [((x - r, y), (x + r, y)), ((x, y - r), (x, y + r))]
    } else {
        let d = r * 0.8;
        [((x - d, y - d), (x + d, y + d)), ((x - d, y + d), (x + d, y - d))]
    }
}

/// Splits a polyline into dashes of `on` px separated by `off` px.
fn dashes(pts: &[(f64, f64)], on: f64, off: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = vec![pts[0]];
    let mut drawing = true;
    let mut left = on;
    for w in pts.windows(2) {
        let (mut p, q) = (w[0], w[1]);
        let mut seg = ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt();
        while seg > left {
            let t = left / seg;
            let m = (p.0 + (q.0 - p.0) * t, p.1 + (q.1 - p.1) * t);
            if drawing {
                cur.push(m);
                out.push(std::mem::take(&mut cur));
            } else {
                cur = vec![m];
            }
            drawing = !drawing;
            seg -= left;
            p = m;
            left = if drawing { on } else { off };
        }
        left -= seg;
        if drawing {
            cur.push(q);
        }
    }
    if drawing && cur.len() >= 2 {
        out.push(cur);
    }
    out
}

impl Raster {
    pub(super) fn new(w: u32, h: u32) -> Self {
        let (w, h) = (w as usize, h as usize);
        Self { w, h, buf: vec![255; w * h * 3], clip: (0, 0, w, h), cov: vec![0; w] }
    }

    pub(super) fn finish(self) -> RgbImage {
        RgbImage { width: self.w as u32, height: self.h as u32, data: self.buf }
    }

    /// Blends `c` at alpha `a` over pixels `x0..x1` of row `y`.
    fn blend_span(&mut self, y: usize, x0: usize, x1: usize, c: Color, a: u32) {
        let row = &mut self.buf[(y * self.w + x0) * 3..(y * self.w + x1) * 3];
        if a >= 255 {
            for p in row.chunks_exact_mut(3) {
                p.copy_from_slice(&[c.r, c.g, c.b]);
            }
        } else {
            let mix = |dst: u8, src: u8| {
                ((u32::from(src) * a + u32::from(dst) * (255 - a) + 127) / 255) as u8
            };
            for p in row.chunks_exact_mut(3) {
                p[0] = mix(p[0], c.r);
                p[1] = mix(p[1], c.g);
                p[2] = mix(p[2], c.b);
            }
        }
    }

    /// Fills a rectangle given in pixels (rounded to whole pixels, clipped).
    fn fill_px_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Color) {
        let (cx0, cy0, cx1, cy1) = self.clip;
        let cl = |v: f64, lo: usize, hi: usize| (v.round().clamp(0.0, 1e9) as usize).clamp(lo, hi);
        let (xa, xb) = (cl(x0, cx0, cx1), cl(x1, cx0, cx1));
        let (ya, yb) = (cl(y0, cy0, cy1), cl(y1, cy0, cy1));
        if xb > xa {
            for y in ya..yb {
                self.blend_span(y, xa, xb, c, u32::from(c.a));
            }
        }
    }

    /// Blends the accumulated coverage of pixel row `y` over `x0..=x1` and clears it.
    fn flush_row(&mut self, y: usize, x0: usize, x1: usize, c: Color) {
        const FULL: u32 = (SS * SS) as u32;
        let mut x = x0;
        while x <= x1 {
            let n = u32::from(self.cov[x]);
            if n == 0 {
                x += 1;
                continue;
            }
            // Runs of equal coverage blend together (full runs are the common case).
            let mut e = x + 1;
            while e <= x1 && self.cov[e] == self.cov[x] {
                e += 1;
            }
            let a = (u32::from(c.a) * n.min(FULL) + FULL / 2) / FULL;
            if a > 0 {
                self.blend_span(y, x, e, c, a);
            }
            self.cov[x..e].fill(0);
            x = e;
        }
    }

    /// Fills the union (non-zero winding) of closed subpaths given in pixels.
    fn fill_paths(&mut self, paths: &[Vec<(f64, f64)>], c: Color) {
        if c.a == 0 {
            return;
        }
        let s = SS as f64;
        let mut edges = Vec::new();
        let (mut ymin, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in paths {
            if p.len() < 3 {
                continue;
            }
            for i in 0..p.len() {
                let (ax, ay) = (p[i].0 * s, p[i].1 * s);
                let (bx, by) = (p[(i + 1) % p.len()].0 * s, p[(i + 1) % p.len()].1 * s);
                if !(ax.is_finite() && ay.is_finite() && bx.is_finite() && by.is_finite())
                    || ay == by
                {
                    continue;
                }
                let e = if ay < by {
                    Edge { x0: ax, y0: ay, x1: bx, y1: by, dir: 1 }
                } else {
                    Edge { x0: bx, y0: by, x1: ax, y1: ay, dir: -1 }
                };
                ymin = ymin.min(e.y0);
                ymax = ymax.max(e.y1);
                edges.push(e);
            }
        }
        if edges.is_empty() {
            return;
        }
        edges.sort_by(|a, b| a.y0.total_cmp(&b.y0));
        let (cx0, cy0, cx1, cy1) = self.clip;
        if cx1 <= cx0 {
            return;
        }
        let (sx0, sx1) = ((cx0 * SS) as f64, (cx1 * SS) as f64);
        let row0 = ((ymin / s).floor().max(cy0 as f64)) as usize;
        let row1 = ((ymax / s).ceil().min(cy1 as f64).max(row0 as f64)) as usize;
        let mut next = 0;
        let mut active: Vec<Edge> = Vec::new();
        let mut xs: Vec<(f64, i32)> = Vec::new();
        for row in row0..row1 {
            let (mut lo, mut hi) = (usize::MAX, 0usize);
            for k in 0..SS {
                let yc = (row * SS + k) as f64 + 0.5;
                while next < edges.len() && edges[next].y0 <= yc {
                    active.push(edges[next]);
                    next += 1;
                }
                active.retain(|e| e.y1 > yc);
                xs.clear();
                for e in &active {
                    if e.y0 <= yc {
                        xs.push((e.x0 + (yc - e.y0) * (e.x1 - e.x0) / (e.y1 - e.y0), e.dir));
                    }
                }
                xs.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut wind = 0;
                let mut start = 0.0;
                for &(x, d) in &xs {
                    let was = wind;
                    wind += d;
                    if was == 0 && wind != 0 {
                        start = x;
                    } else if was != 0 && wind == 0 {
                        // Samples whose centres lie in [start, x).
                        let a = (start - 0.5).ceil().clamp(sx0, sx1) as usize;
                        let b = (x - 0.5).ceil().clamp(sx0, sx1) as usize;
                        if b > a {
                            let (pa, pb) = (a / SS, (b - 1) / SS);
                            if pa == pb {
                                self.cov[pa] += (b - a) as u16;
                            } else {
                                self.cov[pa] += (SS - a % SS) as u16;
                                for v in &mut self.cov[pa + 1..pb] {
                                    *v += SS as u16;
                                }
                                self.cov[pb] += ((b - 1) % SS + 1) as u16;
                            }
                            lo = lo.min(pa);
                            hi = hi.max(pb);
                        }
                    }
                }
            }
            if lo <= hi {
                self.flush_row(row, lo, hi, c);
            }
            if active.is_empty() && next >= edges.len() {
                break;
            }
        }
    }

    /// Outline pieces (segment quads and round joins) of a solid polyline, all oriented alike.
    fn stroke_paths(pts: &[(f64, f64)], width: f64, caps: bool, out: &mut Vec<Vec<(f64, f64)>>) {
        let hw = width.max(0.4) / 2.0;
        for w in pts.windows(2) {
            let (p, q) = (w[0], w[1]);
            let (dx, dy) = (q.0 - p.0, q.1 - p.1);
            let len = (dx * dx + dy * dy).sqrt();
            if !(len > 0.0 && len.is_finite()) {
                continue;
            }
            let (nx, ny) = (-dy / len * hw, dx / len * hw);
            out.push(vec![
                (p.0 + nx, p.1 + ny),
                (q.0 + nx, q.1 + ny),
                (q.0 - nx, q.1 - ny),
                (p.0 - nx, p.1 - ny),
            ]);
        }
        let n = pts.len();
        for (i, &(x, y)) in pts.iter().enumerate() {
            if caps || (i > 0 && i + 1 < n) {
                out.push(disc(x, y, hw));
            }
        }
        for p in out.iter_mut() {
            if signed_area(p) < 0.0 {
                p.reverse();
            }
        }
    }
}

impl Canvas for Raster {
    fn fill_rect(&mut self, r: Rect, c: Color) {
        self.fill_px_rect(r.x, r.y, r.x + r.w, r.y + r.h, c);
    }

    fn stroke(&mut self, pts: &[(f64, f64)], c: Color, width: f64, dashed: bool, closed: bool) {
        if pts.len() < 2 || c.a == 0 {
            return;
        }
        let mut path = pts.to_vec();
        if closed {
            path.push(pts[0]);
        }
        let mut pieces = Vec::new();
        if dashed {
            let (on, off) = super::svg::dash_pattern(width);
            for d in dashes(&path, on, off) {
                Self::stroke_paths(&d, width, false, &mut pieces);
            }
        } else {
            Self::stroke_paths(&path, width, true, &mut pieces);
        }
        self.fill_paths(&pieces, c);
    }

    fn fill(&mut self, pts: &[(f64, f64)], c: Color) {
        self.fill_paths(&[pts.to_vec()], c);
    }

    fn marker(&mut self, x: f64, y: f64, m: Marker, size: f64, c: Color) {
        match m {
            Marker::Cross | Marker::Plus => {
                let mut pieces = Vec::new();
                for (a, b) in marker_strokes(x, y, m, size) {
                    Self::stroke_paths(&[a, b], (size / 5.0).max(1.5), false, &mut pieces);
                }
                self.fill_paths(&pieces, c);
            }
            _ => {
                let p = marker_polygon(x, y, m, size);
                self.fill_paths(&[p], c);
            }
        }
    }

    fn text(&mut self, t: &TextSpec<'_>) {
        let (u, v) = t.box_offsets();
        let sc = f64::from(t.scale);
        let (x, y) = (t.x.round(), t.y.round());
        for (ci, ch) in t.text.chars().enumerate() {
            let g = font::glyph(ch);
            let base = (ci as u32 * ADVANCE) as f64;
            for (gy, bits) in g.iter().enumerate() {
                for gx in 0..5u32 {
                    if bits & (1 << (4 - gx)) == 0 {
                        continue;
                    }
                    let along = u + (base + f64::from(gx)) * sc;
                    let across = v + gy as f64 * sc;
                    let (px, py) = if t.rotated {
                        (x + across, y - along - sc)
                    } else {
                        (x + along, y + across)
                    };
                    self.fill_px_rect(px, py, px + sc, py + sc, t.color);
                }
            }
        }
    }

    fn clip(&mut self, r: Option<Rect>) {
        self.clip = match r {
            None => (0, 0, self.w, self.h),
            Some(r) => {
                let cl = |v: f64, hi: usize| (v.round().clamp(0.0, 1e9) as usize).min(hi);
                (cl(r.x, self.w), cl(r.y, self.h), cl(r.x + r.w, self.w), cl(r.y + r.h, self.h))
            }
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_alternate() {
        let d = dashes(&[(0.0, 0.0), (25.0, 0.0)], 6.0, 4.0);
        assert_eq!(d.len(), 3);
        assert_eq!(d[0], vec![(0.0, 0.0), (6.0, 0.0)]);
        assert_eq!(d[1], vec![(10.0, 0.0), (16.0, 0.0)]);
        assert_eq!(d[2], vec![(20.0, 0.0), (25.0, 0.0)]);
    }

    #[test]
    fn filled_square_covers_its_pixels() {
        let mut r = Raster::new(64, 64);
        r.fill(&[(10.0, 10.0), (20.0, 10.0), (20.0, 20.0), (10.0, 20.0)], Color::RED);
        let img = r.finish();
        assert_eq!(img.pixel(15, 15), Some([214, 39, 40]));
        assert_eq!(img.pixel(9, 15), Some([255, 255, 255]));
        assert_eq!(img.pixel(20, 15), Some([255, 255, 255]));
    }
}
