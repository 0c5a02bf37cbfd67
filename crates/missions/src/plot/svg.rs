//! The SVG backend: one self-contained document, text escaped, monospace text sized like the
//! bitmap font (so SVG and PNG layouts agree).

use std::fmt::Write as _;

use super::font::CAP;
use super::layout::{Canvas, Rect, TextSpec};
use super::{Anchor, Color, Marker};

pub(crate) struct SvgCanvas {
    out: String,
    clip_id: usize,
    in_clip: bool,
}

/// Escapes text for SVG character data and attribute values; drops characters XML forbids.
pub(crate) fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\t' | '\n' | '\r' => o.push(' '),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => o.push(c),
        }
    }
    o
}

fn num(v: f64) -> String {
    let r = (v * 100.0).round() / 100.0;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

fn paint(attr: &str, c: Color) -> String {
    if c.a == 255 {
        format!(r#" {attr}="{}""#, c.hex())
    } else {
        format!(r#" {attr}="{}" {attr}-opacity="{:.3}""#, c.hex(), f64::from(c.a) / 255.0)
    }
}

fn points(pts: &[(f64, f64)]) -> String {
    let mut s = String::with_capacity(pts.len() * 14);
    for (i, &(x, y)) in pts.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{},{}", num(x), num(y));
    }
    s
}

/// Dash pattern (on, off) in px for a stroke width; the rasterizer uses the same.
pub(crate) fn dash_pattern(width: f64) -> (f64, f64) {
    ((4.0 * width).max(6.0), (3.0 * width).max(4.0))
}

impl SvgCanvas {
    pub(super) fn new(w: u32, h: u32) -> Self {
        let mut out = String::new();
        let _ = write!(
            out,
            r#"<?xml version="1.0" encoding="UTF-8"?>
<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans Mono, Menlo, Consolas, monospace">
"#
        );
        Self { out, clip_id: 0, in_clip: false }
    }
    pub(super) fn finish(mut self) -> String {
        self.clip(None);
        self.out.push_str("</svg>\n");
        self.out
    }
}

impl Canvas for SvgCanvas {
    fn fill_rect(&mut self, r: Rect, c: Color) {
        let _ = writeln!(
            self.out,
            r#"<rect x="{}" y="{}" width="{}" height="{}"{}/>"#,
            num(r.x),
            num(r.y),
            num(r.w),
            num(r.h),
            paint("fill", c)
        );
    }

    fn stroke(&mut self, pts: &[(f64, f64)], c: Color, width: f64, dashed: bool, closed: bool) {
        let tag = if closed { "polygon" } else { "polyline" };
        let dash = if dashed {
            let (on, off) = dash_pattern(width);
            format!(r#" stroke-dasharray="{},{}""#, num(on), num(off))
        } else {
            String::new()
        };
        let _ = writeln!(
            self.out,
            r#"<{tag} points="{}" fill="none"{} stroke-width="{}" stroke-linejoin="round" stroke-linecap="{}"{dash}/>"#,
            points(pts),
            paint("stroke", c),
            num(width),
            if dashed { "butt" } else { "round" },
        );
    }

    fn fill(&mut self, pts: &[(f64, f64)], c: Color) {
        let _ = writeln!(
            self.out,
            r#"<polygon points="{}"{} stroke="none"/>"#,
            points(pts),
            paint("fill", c)
        );
    }

    fn marker(&mut self, x: f64, y: f64, m: Marker, size: f64, c: Color) {
        let r = size / 2.0;
        match m {
            Marker::Circle => {
                let _ = writeln!(
                    self.out,
                    r#"<circle cx="{}" cy="{}" r="{}"{}/>"#,
                    num(x),
                    num(y),
                    num(r),
                    paint("fill", c)
                );
            }
            Marker::Cross | Marker::Plus => {
                let segs = super::raster::marker_strokes(x, y, m, size);
                let mut d = String::new();
                for (a, b) in segs {
                    let _ = write!(d, "M{},{}L{},{}", num(a.0), num(a.1), num(b.0), num(b.1));
                }
                let _ = writeln!(
                    self.out,
                    r#"<path d="{d}" fill="none"{} stroke-width="{}"/>"#,
                    paint("stroke", c),
                    num((size / 5.0).max(1.5))
                );
            }
            _ => {
                let poly = super::raster::marker_polygon(x, y, m, size);
                self.fill(&poly, c);
            }
        }
    }

    fn text(&mut self, t: &TextSpec<'_>) {
        if t.text.is_empty() {
            return;
        }
        let (_, v) = t.box_offsets();
        let anchor = match t.h {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        let baseline = v + f64::from(CAP * t.scale);
        let size = 10 * t.scale;
        let (x, y, transform) = if t.rotated {
            (t.x, t.y + baseline, format!(r#" transform="rotate(-90 {} {})""#, num(t.x), num(t.y)))
        } else {
            (t.x, t.y + baseline, String::new())
        };
        // Monospace capitals are ~0.7 em tall and ~0.6 em wide: font-size 10*scale matches
        // the bitmap font's 7*scale capitals and 6*scale advance.
        let _ = writeln!(
            self.out,
            r#"<text x="{}" y="{}" font-size="{size}" text-anchor="{anchor}"{}{transform}>{}</text>"#,
            num(x),
            num(y),
            paint("fill", t.color),
            escape(t.text)
        );
    }

    fn clip(&mut self, r: Option<Rect>) {
        if self.in_clip {
            self.out.push_str("</g>\n");
            self.in_clip = false;
        }
        if let Some(r) = r {
            self.clip_id += 1;
            let id = self.clip_id;
            let _ = writeln!(
                self.out,
                r#"<clipPath id="clip{id}"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath>
<g clip-path="url(#clip{id})">"#,
                num(r.x),
                num(r.y),
                num(r.w),
                num(r.h)
            );
            self.in_clip = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup() {
        assert_eq!(escape("a<b & \"c\"\u{1}"), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(1.234567), "1.23");
    }
}
