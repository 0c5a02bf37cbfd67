//! Convex polygon geometry for the operating region (behaviors.md §7.2–7.4),
//! following MOOS-IvP's `XYPolygon`, `XYPolyExpander` and the `GeomUtils`
//! segment/ray routines they use.
//!
//! * [`Polygon::contains`]: the original's edge-side test (only meaningful,
//!   and only ever true, for a convex polygon; points on an edge count as
//!   inside).
//! * [`Polygon::dist_to_point`], [`Polygon::dist_along_ray`]: distance to the
//!   nearest edge, and along a compass ray (−1 if the ray misses).
//! * [`Polygon::buffered`]: outward buffer with rounded corners (`XYPolyExpander`).
//! * [`Polygon::sample_uniform`]: points uniform in the polygon by rejection from its bounding
//!   box (the one sampler of swimmers and waypoints; it errors, never returns fewer points).
//! * [`RangeCache`]: the per-course ray distances and their normalisation
//!   used by the op-region recovery objective.

use crate::geom::{
    angle360, angle_diff, deg_to_rad, dist_point_to_point, dist_point_to_seg, port_turn,
    project_point, rel_ang,
};
use crate::node_record::push_fixed;
use thiserror::Error;

/// A polygon specification could not be parsed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolygonParseError {
    /// A vertex is not `x,y`.
    #[error("polygon vertex {index} ({text:?}) is not of the form x,y")]
    BadVertex {
        /// 0-based vertex index.
        index: usize,
        /// The offending text.
        text: String,
    },
    /// Fewer than three vertices.
    #[error("polygon needs at least 3 vertices, got {0}")]
    TooFew(usize),
    /// `pts=` without its braces.
    #[error("pts= must be followed by {{...}}")]
    NoBraces,
}

/// How many bounding-box draws [`Polygon::sample_uniform`] makes at the most.
pub const MAX_SAMPLE_DRAWS: usize = 1_000_000;

/// [`Polygon::sample_uniform`] found too few points.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "found {found} of {wanted} points inside the polygon after {draws} draws (degenerate polygon?)"
)]
pub struct SampleError {
    /// Points found.
    pub found: usize,
    /// Points asked for.
    pub wanted: usize,
    /// Draws made ([`MAX_SAMPLE_DRAWS`]).
    pub draws: usize,
}

/// A polygon with MOOS-IvP's convexity bookkeeping.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vx: Vec<f64>,
    vy: Vec<f64>,
    /// Per edge: the side (0/1) on which all other vertices lie, or −1.
    side: Vec<i8>,
    convex: bool,
}

/// Which side of the line (x1,y1)→(x2,y2) the point lies on (`XYPolygon::side`):
/// 0 below, 1 above, 2 on the line; for vertical lines right is "below".
fn side(x1: f64, y1: f64, x2: f64, y2: f64, x3: f64, y3: f64) -> i8 {
    if x1 == x2 {
        if y1 == y2 {
            return 2;
        }
        if x3 > x1 {
            return 0;
        }
        if x3 < x1 {
            return 1;
        }
        return 2;
    }
    let m = (y2 - y1) / (x2 - x1);
    let b = y2 - m * x2;
    let y = m * x3 + b;
    if y > y3 {
        0
    } else if y < y3 {
        1
    } else {
        2
    }
}

/// Cross product `(p2 − p0) × (p1 − p0)` (MOOS `threePointXProduct`).
pub fn three_point_xproduct(x0: f64, y0: f64, x1: f64, y1: f64, x2: f64, y2: f64) -> f64 {
    let ax = x2 - x0;
    let ay = y2 - y0;
    let bx = x1 - x0;
    let by = y1 - y0;
    ax * by - bx * ay
}

impl Polygon {
    /// True if both polygons have the same vertices bit for bit and the same convexity
    /// bookkeeping, so that every query gives the same bits on both (a memo key: `==` would
    /// take `-0.0` for `0.0`).
    pub fn same_bits(&self, o: &Polygon) -> bool {
        fn bits(a: &[f64], b: &[f64]) -> bool {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        }
        bits(&self.vx, &o.vx)
            && bits(&self.vy, &o.vy)
            && self.side == o.side
            && self.convex == o.convex
    }

    /// Builds a polygon from vertices (in order) and determines its convexity.
    pub fn new(points: &[(f64, f64)]) -> Self {
        let mut p = Polygon {
            vx: points.iter().map(|p| p.0).collect(),
            vy: points.iter().map(|p| p.1).collect(),
            side: vec![-1; points.len()],
            convex: false,
        };
        p.determine_convexity();
        p
    }

    /// Parses `x,y:x,y:...`, optionally wrapped as `pts={...}` (blanks allowed before the
    /// brace; other `key=value` fields of a MOOS polygon spec such as `label=` are ignored)
    /// or as `{...}`. At least three vertices; empty vertex fields are skipped.
    pub fn parse(spec: &str) -> Result<Self, PolygonParseError> {
        let s = spec.trim();
        let body = match s.find("pts=") {
            Some(i) => {
                let rest = s[i + 4..].trim_start();
                let inner = rest.strip_prefix('{').ok_or(PolygonParseError::NoBraces)?;
                inner.split('}').next().unwrap_or("")
            }
            None if s.starts_with('{') && s.ends_with('}') => &s[1..s.len() - 1],
            None => s,
        };
        let mut pts = Vec::new();
        for (index, v) in body.split(':').filter(|v| !v.trim().is_empty()).enumerate() {
            let mut it = v.split(',').map(|t| t.trim().parse::<f64>());
            match (it.next(), it.next()) {
                (Some(Ok(x)), Some(Ok(y))) if x.is_finite() && y.is_finite() => pts.push((x, y)),
                _ => return Err(PolygonParseError::BadVertex { index, text: v.to_string() }),
            }
        }
        if pts.len() < 3 {
            return Err(PolygonParseError::TooFew(pts.len()));
        }
        Ok(Polygon::new(&pts))
    }

    /// Number of vertices.
    pub fn size(&self) -> usize {
        self.vx.len()
    }

    /// Vertex `i`.
    pub fn vertex(&self, i: usize) -> (f64, f64) {
        (self.vx[i], self.vy[i])
    }

    /// All vertices.
    pub fn vertices(&self) -> Vec<(f64, f64)> {
        self.vx.iter().copied().zip(self.vy.iter().copied()).collect()
    }

    /// The bounding box `((x_min, x_max), (y_min, y_max))`; infinite bounds for no vertices.
    pub fn bounding_box(&self) -> ((f64, f64), (f64, f64)) {
        let (mut x0, mut x1, mut y0, mut y1) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for (&x, &y) in self.vx.iter().zip(&self.vy) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        ((x0, x1), (y0, y1))
    }

    /// `n` points uniform in the polygon by rejection: `draw(x_range, y_range)` gives a point
    /// of the bounding box (the caller's random source and rule), kept if [`Self::contains`]
    /// it. A convex polygon with positive area accepts a positive fraction of the draws;
    /// after [`MAX_SAMPLE_DRAWS`] draws in all it is an error, never fewer points.
    pub fn sample_uniform(
        &self,
        n: usize,
        mut draw: impl FnMut((f64, f64), (f64, f64)) -> (f64, f64),
    ) -> Result<Vec<(f64, f64)>, SampleError> {
        let (xr, yr) = self.bounding_box();
        let mut out = Vec::with_capacity(n);
        let mut draws = 0;
        while out.len() < n {
            if draws >= MAX_SAMPLE_DRAWS {
                return Err(SampleError { found: out.len(), wanted: n, draws });
            }
            draws += 1;
            let (x, y) = draw(xr, yr);
            if self.contains(x, y) {
                out.push((x, y));
            }
        }
        Ok(out)
    }

    /// True if `(x, y)` lies within `offset` of the polygon (inside, or outside but no
    /// farther than `offset` from an edge): the polygon buffered outward by `offset`.
    pub fn contains_buffered(&self, x: f64, y: f64, offset: f64) -> bool {
        self.contains(x, y) || self.dist_to_point(x, y) <= offset
    }

    /// Convex with at least 3 vertices (`is_convex`).
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    fn set_side(&mut self, ix: usize) {
        let n = self.vx.len();
        if n <= 2 {
            if n >= 1 {
                self.side[n - 1] = -1;
            }
            return;
        }
        let (x1, y1) = (self.vx[ix], self.vy[ix]);
        let ixx = if ix == n - 1 { 0 } else { ix + 1 };
        let (x2, y2) = (self.vx[ixx], self.vy[ixx]);
        self.side[ix] = -1;
        let mut fresh = true;
        for j in 0..n {
            if j != ix && j != ixx {
                let s = side(x1, y1, x2, y2, self.vx[j], self.vy[j]);
                if s != 2 {
                    if fresh {
                        self.side[ix] = s;
                        fresh = false;
                    } else if s != self.side[ix] {
                        self.side[ix] = -1;
                    }
                }
            }
        }
    }

    fn determine_convexity(&mut self) {
        for i in 0..self.vx.len() {
            self.set_side(i);
        }
        self.convex = self.vx.len() >= 3 && self.side.iter().all(|&s| s != -1);
    }

    /// True if `(x, y)` is inside or on the polygon (`XYPolygon::contains`);
    /// always false for a non-convex polygon.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        if !self.convex {
            return false;
        }
        let n = self.vx.len();
        for ix in 0..n {
            let (x1, y1) = (self.vx[ix], self.vy[ix]);
            if x == x1 && y == y1 {
                return true;
            }
            let ixx = if ix == n - 1 { 0 } else { ix + 1 };
            let s = side(x1, y1, self.vx[ixx], self.vy[ixx], x, y);
            if s != 2 && s != self.side[ix] {
                return false;
            }
        }
        true
    }

    /// Centre of the bounding box (`get_center_x/y`).
    pub fn center(&self) -> (f64, f64) {
        if self.vx.is_empty() {
            return (0.0, 0.0);
        }
        let mm = |v: &[f64]| {
            let mut lo = v[0];
            let mut hi = v[0];
            for &a in &v[1..] {
                if a > hi {
                    hi = a;
                }
                if a < lo {
                    lo = a;
                }
            }
            (hi + lo) / 2.0
        };
        (mm(&self.vx), mm(&self.vy))
    }

    /// Mean of the vertices (`get_centroid_x/y`).
    pub fn centroid(&self) -> (f64, f64) {
        let n = self.vx.len();
        if n == 0 {
            return (0.0, 0.0);
        }
        let mut sx = 0.0;
        let mut sy = 0.0;
        for i in 0..n {
            sx += self.vx[i];
            sy += self.vy[i];
        }
        (sx / n as f64, sy / n as f64)
    }

    /// Area (shoelace, absolute value).
    pub fn area(&self) -> f64 {
        let n = self.vx.len();
        if n < 3 {
            return 0.0;
        }
        let mut t = 0.0;
        for i in 0..n - 1 {
            t += self.vx[i] * self.vy[i + 1] - self.vx[i + 1] * self.vy[i];
        }
        t += self.vx[n - 1] * self.vy[0] - self.vx[0] * self.vy[n - 1];
        (t / 2.0).abs()
    }

    /// Vertex order is clockwise, judged by the progression of bearings
    /// from the bounding-box centre (`is_clockwise`).
    pub fn is_clockwise(&self) -> bool {
        let n = self.vx.len();
        if n < 3 {
            return false;
        }
        let (cx, cy) = self.center();
        let (mut inc, mut dec) = (0, 0);
        for i in 0..n {
            let j = if i + 1 == n { 0 } else { i + 1 };
            let a1 = rel_ang(cx, cy, self.vx[i], self.vy[i]);
            let a2 = rel_ang(cx, cy, self.vx[j], self.vy[j]);
            if a2 > a1 {
                inc += 1;
            } else {
                dec += 1;
            }
        }
        inc > dec
    }

    /// Distance from `(px, py)` to the nearest edge (`dist_to_poly(x,y)`);
    /// 0 on an edge, positive also for inside points; −1 for an empty polygon.
    pub fn dist_to_point(&self, px: f64, py: f64) -> f64 {
        let n = self.vx.len();
        match n {
            0 => -1.0,
            1 => dist_point_to_point(px, py, self.vx[0], self.vy[0]),
            2 => dist_point_to_seg(self.vx[0], self.vy[0], self.vx[1], self.vy[1], px, py),
            _ => {
                let mut d = 0.0;
                for ix in 0..n {
                    let ixx = if ix == n - 1 { 0 } else { ix + 1 };
                    let di = dist_point_to_seg(
                        self.vx[ix],
                        self.vy[ix],
                        self.vx[ixx],
                        self.vy[ixx],
                        px,
                        py,
                    );
                    if ix == 0 || di < d {
                        d = di;
                    }
                }
                d
            }
        }
    }

    /// Distance from `(px, py)` along compass direction `angle` to the
    /// nearest edge crossing, −1 if the ray misses (`dist_to_poly(x,y,angle)`).
    pub fn dist_along_ray(&self, px: f64, py: f64, angle: f64) -> f64 {
        let n = self.vx.len();
        match n {
            0 => -1.0,
            1 => {
                dist_point_to_seg_ray(self.vx[0], self.vy[0], self.vx[0], self.vy[0], px, py, angle)
            }
            2 => {
                dist_point_to_seg_ray(self.vx[0], self.vy[0], self.vx[1], self.vy[1], px, py, angle)
            }
            _ => {
                let mut dist = -1.0;
                let mut first = true;
                for ix in 0..n {
                    let ixx = if ix == n - 1 { 0 } else { ix + 1 };
                    let d = dist_point_to_seg_ray(
                        self.vx[ix],
                        self.vy[ix],
                        self.vx[ixx],
                        self.vy[ixx],
                        px,
                        py,
                        angle,
                    );
                    if d != -1.0 && (first || d < dist) {
                        dist = d;
                        first = false;
                    }
                }
                dist
            }
        }
    }

    /// [`Self::dist_along_ray`] for each of `angles`, bit for bit, with the vertex distances
    /// to `(px, py)` computed once and each direction's `sin`/`cos` once per angle (instead
    /// of both per edge and angle).
    pub fn dist_along_rays(&self, px: f64, py: f64, angles: &[f64]) -> Vec<f64> {
        let n = self.vx.len();
        if n < 3 {
            return angles.iter().map(|&a| self.dist_along_ray(px, py, a)).collect();
        }
        let d: Vec<f64> =
            (0..n).map(|i| dist_point_to_point(self.vx[i], self.vy[i], px, py)).collect();
        // Per edge (in order): both endpoints and their distances to (px, py).
        let edges: Vec<[f64; 6]> = (0..n)
            .map(|ix| {
                let ixx = if ix == n - 1 { 0 } else { ix + 1 };
                [self.vx[ix], self.vy[ix], self.vx[ixx], self.vy[ixx], d[ix], d[ixx]]
            })
            .collect();
        let moderate = |v: f64| v.abs() <= CULL_COORD_MAX;
        let safe = moderate(px)
            && moderate(py)
            && self.vx.iter().all(|&v| moderate(v))
            && self.vy.iter().all(|&v| moderate(v));
        let culls: Vec<EdgeCull> = edges.iter().map(|e| EdgeCull::new(e, safe)).collect();
        angles
            .iter()
            .map(|&angle| {
                // RayDir::project's cases, chosen once per angle instead of per edge.
                let dir = RayDir::new(angle);
                // A ray along an axis (north, south) is vertical; any other ray may be culled
                // only if it is far enough from vertical (EdgeCull's proof); an east or west
                // ray is horizontal, never culled.
                let general = dir.sin.abs() >= CULL_SIN_MIN;
                let (e, c) = (&edges[..], &culls[..]);
                match dir.axis {
                    0 => nearest_hit(e, c, true, px, py, |m| (px, py + m)),
                    1 => nearest_hit(e, c, false, px, py, |m| (px + m, py)),
                    2 => nearest_hit(e, c, true, px, py, |m| (px, py - m)),
                    3 => nearest_hit(e, c, false, px, py, |m| (px - m, py)),
                    _ => {
                        nearest_hit(e, c, general, px, py, |m| (px + dir.sin * m, py + dir.cos * m))
                    }
                }
            })
            .collect()
    }

    fn delete_vertex(&mut self, ix: usize) {
        if ix >= self.vx.len() {
            return;
        }
        self.vx.remove(ix);
        self.vy.remove(ix);
        self.side.remove(ix);
        self.determine_convexity();
    }

    /// Index of the vertex with the smallest |cross product| with its
    /// neighbours (`min_xproduct`); `None` below 3 vertices.
    fn min_xproduct(&self) -> Option<usize> {
        let n = self.vx.len();
        if n < 3 {
            return None;
        }
        let mut min = 0.0;
        let mut mi = 0;
        for i in 0..n {
            let p = if i == 0 { n - 1 } else { i - 1 };
            let q = if i == n - 1 { 0 } else { i + 1 };
            let x = three_point_xproduct(
                self.vx[p], self.vy[p], self.vx[i], self.vy[i], self.vx[q], self.vy[q],
            )
            .abs();
            if i == 0 || x < min {
                min = x;
                mi = i;
            }
        }
        Some(mi)
    }

    /// Removes the most colinear vertices until the polygon is convex
    /// (`crossProductSettle`).
    pub fn cross_product_settle(&self) -> Polygon {
        let mut p = self.clone();
        if p.convex || p.size() < 3 {
            return p;
        }
        while let Some(ix) = p.min_xproduct() {
            p.delete_vertex(ix);
            if p.convex || p.size() < 3 {
                break;
            }
        }
        p
    }

    /// Outward buffer by `buff` metres with corner arcs every `deg_delta`
    /// degrees (`XYPolyExpander::getBufferPoly`; `deg_delta` is clamped to
    /// [0.2, 45]). Returns `None` for a non-convex input (the original
    /// returns an empty polygon); if the result cannot be made convex the
    /// original polygon is returned, as in MOOS-IvP.
    pub fn buffered(&self, buff: f64, deg_delta: f64) -> Option<Polygon> {
        if !self.convex {
            return None;
        }
        let deg_delta = deg_delta.clamp(0.2, 45.0);
        let n = self.size();
        let (cx, cy) = self.centroid();
        let mut px = Vec::with_capacity(2 * n);
        let mut py = Vec::with_capacity(2 * n);
        for i in 0..n {
            let (vx1, vy1) = (self.vx[i], self.vy[i]);
            let j = if i + 1 < n { i + 1 } else { 0 };
            let (vx2, vy2) = (self.vx[j], self.vy[j]);
            let b12 = rel_ang(vx1, vy1, vx2, vy2);
            let b1c = rel_ang(vx1, vy1, cx, cy);
            let bng1 = angle360(b12 - 90.0);
            let bng2 = angle360(b12 + 90.0);
            let d1 = angle_diff(bng1, b1c);
            let d2 = angle_diff(bng2, b1c);
            let bexp = if d1 < d2 { bng2 } else { bng1 };
            let (nx1, ny1) = project_point(bexp, buff, vx1, vy1);
            let (nx2, ny2) = project_point(bexp, buff, vx2, vy2);
            px.push(nx1);
            py.push(ny1);
            px.push(nx2);
            py.push(ny2);
        }
        // Shift by one so each pair belongs to one original vertex.
        let m = px.len();
        let mut npx = vec![px[m - 1]];
        let mut npy = vec![py[m - 1]];
        npx.extend_from_slice(&px[..m - 1]);
        npy.extend_from_slice(&py[..m - 1]);
        let clockwise = self.is_clockwise();
        let mut out = Polygon { vx: Vec::new(), vy: Vec::new(), side: Vec::new(), convex: false };
        let push = |p: &mut Polygon, x: f64, y: f64| {
            p.vx.push(x);
            p.vy.push(y);
            p.side.push(-1);
        };
        for i in 0..n {
            let (p1x, p1y, p2x, p2y) = (npx[2 * i], npy[2 * i], npx[2 * i + 1], npy[2 * i + 1]);
            let (vx, vy) = (self.vx[i], self.vy[i]);
            let ang1 = rel_ang(vx, vy, p1x, p1y);
            let ang2 = rel_ang(vx, vy, p2x, p2y);
            let delta = angle_diff(ang1, ang2);
            let dsteps = (delta / deg_delta).max(0.0);
            let steps = dsteps as usize;
            push(&mut out, p1x, p1y);
            for k in 1..steps {
                let a = if clockwise {
                    angle360(ang1 + k as f64 * deg_delta)
                } else {
                    angle360(ang1 - k as f64 * deg_delta)
                };
                let (nx, ny) = project_point(a, buff, vx, vy);
                push(&mut out, nx, ny);
            }
            // add_vertex_delta(x, y, 1): skip if within 1 m of the last vertex
            // (checked only once the polygon has at least 2 vertices).
            let sz = out.vx.len();
            let skip = sz > 1 && {
                let (lx, ly) = (out.vx[sz - 1], out.vy[sz - 1]);
                (lx == p2x && ly == p2y) || (p2x - lx).hypot(p2y - ly) <= 1.0
            };
            if !skip {
                push(&mut out, p2x, p2y);
            }
        }
        out.determine_convexity();
        if !out.convex {
            out = out.cross_product_settle();
        }
        if !out.convex {
            return Some(self.clone());
        }
        Some(out)
    }

    /// `XYPolygon::get_spec()`'s vertices, `pts={x,y:x,y:...}`, each number with at most
    /// `precision` decimals and trailing zeros dropped (`doubleToStringX`); [`Self::spec`]
    /// is the fixed-decimals form BHV_OpRegion posts.
    pub fn spec_x(&self, precision: usize) -> String {
        let mut out = String::from("pts={");
        for (i, (x, y)) in self.vx.iter().zip(&self.vy).enumerate() {
            if i > 0 {
                out.push(':');
            }
            out.push_str(&crate::util::compact(*x, precision));
            out.push(',');
            out.push_str(&crate::util::compact(*y, precision));
        }
        out.push('}');
        out
    }

    /// MOOS polygon spec `pts={x,y:x,y:...}` with `precision` decimals.
    pub fn spec(&self, precision: usize) -> String {
        let mut out = String::with_capacity(8 + self.vx.len() * (2 * precision + 10));
        self.write_spec(&mut out, precision);
        out
    }

    /// Appends [`Self::spec`] to `out` (no per-vertex temporaries).
    pub fn write_spec(&self, out: &mut String, precision: usize) {
        out.push_str("pts={");
        for (i, (x, y)) in self.vx.iter().zip(&self.vy).enumerate() {
            if i > 0 {
                out.push(':');
            }
            push_fixed(out, *x, precision);
            out.push(',');
            push_fixed(out, *y, precision);
        }
        out.push('}');
    }
}

/// MOOS `linesCross`: intersection of the infinite lines through the two
/// segments, `None` for distinct parallel lines.
#[allow(clippy::too_many_arguments)]
pub fn lines_cross(
    x1: f64,
    y1: f64,
    x2: f64,
    y2: f64,
    x3: f64,
    y3: f64,
    x4: f64,
    y4: f64,
) -> Option<(f64, f64)> {
    let l1v = x1 == x2;
    let l1h = y1 == y2;
    let l2v = x3 == x4;
    let l2h = y3 == y4;
    if l1v && l2v {
        return if x1 == x3 { Some((x1, 0.0)) } else { None };
    }
    if l1h && l2h {
        return if y1 == y3 { Some((0.0, y1)) } else { None };
    }
    if l1h && l2v {
        return Some((x3, y1));
    }
    if l1v && l2h {
        return Some((x1, y3));
    }
    if l1v && !l2h && !l2v {
        let sb = (y4 - y3) / (x4 - x3);
        let ib = y3 - sb * x3;
        return Some((x1, sb * x1 + ib));
    }
    if l1h && !l2h && !l2v {
        let sb = (y4 - y3) / (x4 - x3);
        let ib = y3 - sb * x3;
        return Some(((y1 - ib) / sb, y1));
    }
    if !l1v && !l1h && l2v {
        let sa = (y2 - y1) / (x2 - x1);
        let ia = y1 - sa * x1;
        return Some((x3, sa * x3 + ia));
    }
    if !l1h && !l1v && l2h {
        let sa = (y2 - y1) / (x2 - x1);
        let ia = y1 - sa * x1;
        return Some(((y3 - ia) / sa, y3));
    }
    let sa = (y2 - y1) / (x2 - x1);
    let sb = (y4 - y3) / (x4 - x3);
    let ia = y1 - sa * x1;
    let ib = y3 - sb * x3;
    if sa == sb {
        return if ia == ib { Some((x1, y1)) } else { None };
    }
    let ix = (ia - ib) / (sb - sa);
    Some((ix, sa * ix + ia))
}

/// MOOS `segmentsCross` (boolean result): do the closed segments
/// (x1,y1)–(x2,y2) and (x3,y3)–(x4,y4) intersect?
#[allow(clippy::too_many_arguments)]
pub fn segments_cross(
    x1: f64,
    y1: f64,
    x2: f64,
    y2: f64,
    x3: f64,
    y3: f64,
    x4: f64,
    y4: f64,
) -> bool {
    if (x1 == x3 && y1 == y3)
        || (x1 == x4 && y1 == y4)
        || (x2 == x3 && y2 == y3)
        || (x2 == x4 && y2 == y4)
    {
        return true;
    }
    let s1v = x1 == x2;
    let s1h = y1 == y2;
    let s2v = x3 == x4;
    let s2h = y3 == y4;
    if s1v && s2v {
        if x1 != x3 {
            return false;
        }
        if y1 < y2 {
            return !((y3 > y2 && y4 > y2) || (y3 < y1 && y4 < y1));
        }
        return !((y3 > y1 && y4 > y1) || (y3 < y2 && y4 < y2));
    }
    if s1h && s2h {
        if y1 != y3 {
            return false;
        }
        if x1 < x2 {
            return !((x3 > x2 && x4 > x2) || (x3 < x1 && x4 < x1));
        }
        return !((x3 > x1 && x4 > x1) || (x3 < x2 && x4 < x2));
    }
    if s1h && s2v {
        return !((y1 > y3 && y1 > y4)
            || (y1 < y3 && y1 < y4)
            || (x1 < x3 && x2 < x3)
            || (x1 > x3 && x2 > x3));
    }
    if s1v && s2h {
        return !((y3 > y1 && y3 > y2)
            || (y3 < y1 && y3 < y2)
            || (x3 < x1 && x4 < x1)
            || (x3 > x1 && x4 > x1));
    }
    if s1v && !s2v && !s2h {
        if (x1 > x3 && x1 > x4) || (x1 < x3 && x1 < x4) {
            return false;
        }
        let slope = (y4 - y3) / (x4 - x3);
        let icpt = y4 - slope * x4;
        let iy = slope * x1 + icpt;
        return !((iy > y1 && iy > y2) || (iy < y1 && iy < y2));
    }
    if s1h && !s2v && !s2h {
        if (y1 > y3 && y1 > y4) || (y1 < y3 && y1 < y4) {
            return false;
        }
        let slope = (y4 - y3) / (x4 - x3);
        let icpt = y4 - slope * x4;
        let ix = (y1 - icpt) / slope;
        return !((ix > x1 && ix > x2) || (ix < x1 && ix < x2));
    }
    if !s1v && !s1h && s2v {
        if (x3 > x1 && x3 > x2) || (x3 < x1 && x3 < x2) {
            return false;
        }
        let slope = (y2 - y1) / (x2 - x1);
        let icpt = y2 - slope * x2;
        let iy = slope * x3 + icpt;
        return !((iy > y3 && iy > y4) || (iy < y3 && iy < y4));
    }
    if !s1v && !s1h && s2h {
        if (y3 < y1 && y3 < y2) || (y3 > y1 && y3 > y2) {
            return false;
        }
        let slope = (y2 - y1) / (x2 - x1);
        let icpt = y2 - slope * x2;
        let ix = (y3 - icpt) / slope;
        return !((ix > x3 && ix > x4) || (ix < x3 && ix < x4));
    }
    if !s1v && !s1h && !s2v && !s2h {
        let s1 = (y2 - y1) / (x2 - x1);
        let i1 = y2 - s1 * x2;
        let s2 = (y4 - y3) / (x4 - x3);
        let i2 = y4 - s2 * x4;
        if s1 == s2 {
            if i1 != i2 {
                return false;
            }
            let (mn, mx) = if x1 > x2 { (x2, x1) } else { (x1, x2) };
            return !((x3 < mn && x4 < mn) || (x3 > mx && x4 > mx));
        }
        let ix = (i2 - i1) / (s1 - s2);
        return !((ix < x1 && ix < x2)
            || (ix > x1 && ix > x2)
            || (ix < x3 && ix < x4)
            || (ix > x3 && ix > x4));
    }
    false
}

/// Distance from `(px, py)` along compass `angle` to the segment
/// (x1,y1)–(x2,y2), −1 if the ray misses (MOOS `distPointToSeg(..., angle)`).
#[allow(clippy::too_many_arguments)]
pub fn dist_point_to_seg_ray(
    x1: f64,
    y1: f64,
    x2: f64,
    y2: f64,
    px: f64,
    py: f64,
    angle: f64,
) -> f64 {
    let d1 = dist_point_to_point(x1, y1, px, py);
    let d2 = dist_point_to_point(x2, y2, px, py);
    seg_ray(x1, y1, x2, y2, d1, d2, px, py, &RayDir::new(angle))
}

/// A compass direction prepared for repeated [`project_point`] calls: the same
/// reduction by [`angle360`], the same exact axis cases and the same `sin`/`cos`
/// of the same radian value, computed once instead of once per projection.
#[derive(Debug, Clone, Copy)]
struct RayDir {
    /// 0 north, 1 east, 2 south, 3 west (exact cases), 4 any other direction.
    axis: u8,
    sin: f64,
    cos: f64,
}

impl RayDir {
    fn new(deg: f64) -> RayDir {
        let deg = if !(0.0..360.0).contains(&deg) { angle360(deg) } else { deg };
        let axis = if deg == 0.0 {
            0
        } else if deg == 90.0 {
            1
        } else if deg == 180.0 {
            2
        } else if deg == 270.0 {
            3
        } else {
            4
        };
        if axis < 4 {
            return RayDir { axis, sin: 0.0, cos: 0.0 };
        }
        let r = deg_to_rad(deg);
        RayDir { axis, sin: r.sin(), cos: r.cos() }
    }

    /// `project_point(deg, dist, cx, cy)` bit for bit.
    #[inline]
    fn project(&self, dist: f64, cx: f64, cy: f64) -> (f64, f64) {
        match self.axis {
            0 => (cx, cy + dist),
            1 => (cx + dist, cy),
            2 => (cx, cy - dist),
            3 => (cx - dist, cy),
            _ => (cx + self.sin * dist, cy + self.cos * dist),
        }
    }
}

/// Coordinates (of the vertices and the ray origin) up to this magnitude allow the x-range
/// cull of [`EdgeCull`].
const CULL_COORD_MAX: f64 = 1e6;
/// The least `|x2 - x1|` of a non-vertical edge, the least ray length and the least `|sin|`
/// of a general ray direction for the cull of [`EdgeCull`].
const CULL_EDGE_DX_MIN: f64 = 1e-9;
const CULL_RAY_MIN: f64 = 1e-6;
const CULL_SIN_MIN: f64 = 1e-12;

/// When [`segments_cross`] of an edge (segment 1) and a ray segment (segment 2) is known to
/// be false without evaluating it: their x-ranges are disjoint, the edge is not horizontal
/// and the ray is not horizontal.
///
/// Why that is exact: every case of `segments_cross` that can return true, except "segment
/// 1 horizontal, segment 2 general" and "segment 1 general, segment 2 horizontal", requires
/// the x-ranges to overlap through exact comparisons of the inputs or of one computed
/// abscissa `ix` (the shared-endpoint test needs a common point; the vertical, horizontal
/// and parallel cases compare the inputs; the general case needs `ix` inside both ranges).
/// The one way around that is a NaN `ix` in the general case (all its comparisons are then
/// false), which needs an infinite or NaN slope or intercept. The cull is only used when that
/// cannot happen: every coordinate at most [`CULL_COORD_MAX`] in magnitude, an edge's
/// `|x2 - x1|` zero or at least [`CULL_EDGE_DX_MIN`], the ray length (twice the farther
/// endpoint distance) at least [`CULL_RAY_MIN`] and the ray's `|sin|` at least
/// [`CULL_SIN_MIN`] (or the ray exactly vertical). Then `|dx|` of the ray is 0 or at least
/// about 1e-34, both slopes are below about 1e41 and the intercepts below 1e48, so `ix` is
/// a finite number or an infinity, never NaN. Checked against the uncut loop by
/// `dist_along_rays_is_dist_along_ray` and `issue_12_ray_cull_keeps_bits`.
#[derive(Debug, Clone, Copy)]
struct EdgeCull {
    /// The cull may be applied to this edge.
    ok: bool,
    xmin: f64,
    xmax: f64,
}

impl EdgeCull {
    fn new(e: &[f64; 6], safe: bool) -> EdgeCull {
        let [x1, y1, x2, y2, d1, d2] = *e;
        let dx = (x2 - x1).abs();
        let max = if d2 > d1 { d2 } else { d1 };
        let ok =
            safe && y1 != y2 && (dx == 0.0 || dx >= CULL_EDGE_DX_MIN) && max * 2.0 >= CULL_RAY_MIN;
        let (xmin, xmax) = if x1 < x2 { (x1, x2) } else { (x2, x1) };
        EdgeCull { ok, xmin, xmax }
    }
}

/// [`Polygon::dist_along_ray`]'s loop over `edges` (`[x1, y1, x2, y2, d1, d2]`), with the
/// ray end for a length given by `project` (one of [`RayDir::project`]'s cases). With
/// `cull_dir`, edges whose [`EdgeCull`] shows the ray cannot cross them are skipped (the
/// same result as evaluating them: no hit).
#[inline(always)]
fn nearest_hit(
    edges: &[[f64; 6]],
    culls: &[EdgeCull],
    cull_dir: bool,
    px: f64,
    py: f64,
    project: impl Fn(f64) -> (f64, f64),
) -> f64 {
    let mut dist = -1.0;
    let mut first = true;
    for (&[x1, y1, x2, y2, d1, d2], c) in edges.iter().zip(culls) {
        let max = if d2 > d1 { d2 } else { d1 };
        let (px2, py2) = project(max * 2.0);
        if cull_dir && c.ok && py2 != py {
            let (rmin, rmax) = if px2 < px { (px2, px) } else { (px, px2) };
            if c.xmax < rmin || c.xmin > rmax {
                continue;
            }
        }
        let r = seg_ray_to(x1, y1, x2, y2, px, py, px2, py2);
        if r != -1.0 && (first || r < dist) {
            dist = r;
            first = false;
        }
    }
    dist
}

/// [`dist_point_to_seg_ray`] with the endpoint distances `d1`, `d2` to `(px, py)` and the
/// prepared direction given.
#[allow(clippy::too_many_arguments)]
#[inline]
fn seg_ray(
    x1: f64,
    y1: f64,
    x2: f64,
    y2: f64,
    d1: f64,
    d2: f64,
    px: f64,
    py: f64,
    dir: &RayDir,
) -> f64 {
    let max = if d2 > d1 { d2 } else { d1 };
    let (px2, py2) = dir.project(max * 2.0, px, py);
    seg_ray_to(x1, y1, x2, y2, px, py, px2, py2)
}

/// Distance from `(px, py)` to where the ray segment to `(px2, py2)` crosses the segment
/// (x1,y1)–(x2,y2), −1 if it does not.
#[allow(clippy::too_many_arguments)]
#[inline]
fn seg_ray_to(x1: f64, y1: f64, x2: f64, y2: f64, px: f64, py: f64, px2: f64, py2: f64) -> f64 {
    if !segments_cross(x1, y1, x2, y2, px, py, px2, py2) {
        return -1.0;
    }
    match lines_cross(x1, y1, x2, y2, px, py, px2, py2) {
        Some((ix, iy)) => dist_point_to_point(px, py, ix, iy),
        // Deviation: the original would use (0,0) left by linesCross; a
        // crossing pair of segments always yields an intersection here.
        None => -1.0,
    }
}

/// Direction of the recovery turn BHV_OpRegionV24 commits to while its
/// current heading does not point at the save polygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnCommitment {
    /// No commitment (the current heading's ray hits the polygon).
    None,
    /// Committed to a port turn: starboard-turn courses are masked.
    Left,
    /// Committed to a starboard turn: port-turn courses are masked.
    Right,
}

/// Per-course ray distances to a polygon and their normalisation
/// (BHV_OpRegionV24 `updateRangeCache`, behaviors.md §7.4).
#[derive(Debug, Clone, PartialEq)]
pub struct RangeCache {
    /// The evaluated course values (the helm's course domain values).
    pub headings: Vec<f64>,
    /// D(h): distance along the ray at each course, −1 if it misses.
    pub dist: Vec<f64>,
    /// N(h) = 100·(Dmax − D(h))/(Dmax − Dmin) for hitting rays, else 0
    /// (all zero if no ray hits or Dmin ≥ Dmax).
    pub norm: Vec<f64>,
    /// Smallest hit distance (−1 if none).
    pub min_dist: f64,
    /// Largest hit distance (−1 if none).
    pub max_dist: f64,
}

impl RangeCache {
    /// Computes the cache for ownship at `(osx, osy)` over the mission's
    /// course domain `course:0:359:360` (integer courses 0..359).
    pub fn new(poly: &Polygon, osx: f64, osy: f64) -> RangeCache {
        let headings: Vec<f64> = (0..360).map(|k| k as f64).collect();
        Self::with_headings(poly, osx, osy, &headings)
    }

    /// Computes the cache for arbitrary course values (the domain's `getVal`s).
    pub fn with_headings(poly: &Polygon, osx: f64, osy: f64, headings: &[f64]) -> RangeCache {
        let dist = poly.dist_along_rays(osx, osy, headings);
        let mut min_dist = -1.0;
        let mut max_dist = -1.0;
        for &d in &dist {
            if d != -1.0 {
                if min_dist == -1.0 || d < min_dist {
                    min_dist = d;
                }
                if max_dist == -1.0 || d > max_dist {
                    max_dist = d;
                }
            }
        }
        let mut norm = vec![0.0; headings.len()];
        if min_dist != -1.0 && max_dist != -1.0 && min_dist < max_dist {
            let range = max_dist - min_dist;
            for (n, d) in norm.iter_mut().zip(&dist) {
                if *d != -1.0 {
                    *n = 100.0 * (max_dist - d) / range;
                }
            }
        }
        RangeCache { headings: headings.to_vec(), dist, norm, min_dist, max_dist }
    }

    /// Indices of the courses whose ray hits the polygon.
    pub fn hitting(&self) -> impl Iterator<Item = usize> + '_ {
        self.dist.iter().enumerate().filter(|(_, d)| **d != -1.0).map(|(i, _)| i)
    }

    /// `norm` with every port turn from `osh` masked to 0 (`norm_no_lft`).
    pub fn norm_no_left(&self, osh: f64) -> Vec<f64> {
        self.headings
            .iter()
            .zip(&self.norm)
            .map(|(&h, &n)| if port_turn(osh, h) { 0.0 } else { n })
            .collect()
    }

    /// `norm` with every starboard turn from `osh` masked to 0 (`norm_no_rgt`).
    pub fn norm_no_right(&self, osh: f64) -> Vec<f64> {
        self.headings
            .iter()
            .zip(&self.norm)
            .map(|(&h, &n)| if port_turn(osh, h) { n } else { 0.0 })
            .collect()
    }

    /// The turn toward the hitting course closest to `osh`
    /// (`determineInitialTurn`; first such course on ties). With no hitting
    /// course the original compares against course 0.
    pub fn initial_turn(&self, osh: f64) -> TurnCommitment {
        let mut lowest = -1.0;
        let mut hdg = 0.0;
        for i in self.hitting() {
            let h = self.headings[i];
            let d = angle_diff(osh, h);
            if lowest == -1.0 || d < lowest {
                lowest = d;
                hdg = h;
            }
        }
        let right = if osh < hdg { hdg - osh < 180.0 } else { osh - hdg >= 180.0 };
        if right {
            TurnCommitment::Right
        } else {
            TurnCommitment::Left
        }
    }

    /// One iteration of the commitment rule: if the current heading's ray
    /// hits `poly`, no commitment; else keep an existing commitment or
    /// commit to [`Self::initial_turn`].
    pub fn update_commitment(
        &self,
        poly: &Polygon,
        osx: f64,
        osy: f64,
        osh: f64,
        current: TurnCommitment,
    ) -> TurnCommitment {
        if poly.dist_along_ray(osx, osy, osh) != -1.0 {
            TurnCommitment::None
        } else if current == TurnCommitment::None {
            self.initial_turn(osh)
        } else {
            current
        }
    }

    /// The course values of the recovery heading function for a commitment.
    pub fn course_values(&self, osh: f64, commitment: TurnCommitment) -> Vec<f64> {
        match commitment {
            TurnCommitment::Left => self.norm_no_right(osh),
            TurnCommitment::Right => self.norm_no_left(osh),
            TurnCommitment::None => self.norm.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_17_the_one_sampler_errors_instead_of_returning_fewer_points() {
        let sq = Polygon::parse("pts={0,0:10,0:10,10:0,10}").expect("parse");
        let mut k = 0u32;
        // A deterministic walk over the box: every draw inside.
        let pts = sq
            .sample_uniform(5, |(x0, x1), (y0, y1)| {
                k += 1;
                (x0 + (x1 - x0) * f64::from(k) / 10.0, y0 + (y1 - y0) / 2.0)
            })
            .expect("inside");
        assert_eq!(pts.len(), 5);
        assert_eq!(pts[0], (1.0, 5.0));
        // Draws that never land inside: an error naming what was found, not a short list.
        let e = sq.sample_uniform(3, |_, _| (20.0, 20.0)).unwrap_err();
        assert_eq!(e, SampleError { found: 0, wanted: 3, draws: MAX_SAMPLE_DRAWS });
        assert!(e.to_string().contains("found 0 of 3 points"), "{e}");
    }

    #[test]
    fn issue_17_parse_takes_the_swim_file_forms() {
        let a = Polygon::parse("pts={0,0:10,0:10,10}").unwrap();
        assert_eq!(Polygon::parse("pts= {0,0:10,0:10,10},label=r").unwrap(), a);
        assert_eq!(Polygon::parse("{0,0:10,0:10,10}").unwrap(), a);
        assert_eq!(Polygon::parse("0,0:10,0:10,10").unwrap(), a);
        assert_eq!(Polygon::parse("pts=0,0:10,0"), Err(PolygonParseError::NoBraces));
        assert_eq!(a.spec_x(2), "pts={0,0:10,0:10,10}");
        assert_eq!(a.spec(1), "pts={0.0,0.0:10.0,0.0:10.0,10.0}");
        assert!(a.contains_buffered(11.0, 5.0, 1.5) && !a.contains_buffered(12.0, 5.0, 1.5));
    }

    #[test]
    fn square_basics() {
        let sq = Polygon::parse("pts={0,0:10,0:10,10:0,10}").expect("parse");
        assert!(sq.is_convex());
        assert!(sq.contains(5.0, 5.0) && sq.contains(0.0, 5.0) && !sq.contains(11.0, 5.0));
        assert_eq!(sq.dist_to_point(13.0, 5.0), 3.0);
        assert_eq!(sq.dist_along_ray(-5.0, 5.0, 90.0), 5.0);
        assert_eq!(sq.dist_along_ray(-5.0, 5.0, 270.0), -1.0);
        assert_eq!(sq.area(), 100.0);
        assert!(!sq.is_clockwise());
        let b = sq.buffered(1.0, 15.0).expect("buffer");
        assert!(b.is_convex() && b.contains(-0.9, 5.0) && !b.contains(-1.1, 5.0));
        let bowtie = Polygon::new(&[(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)]);
        assert!(!bowtie.is_convex() && !bowtie.contains(5.0, 5.0));
        assert!(bowtie.buffered(1.0, 15.0).is_none());
        assert!(Polygon::parse("0,0:1,1").is_err());
        assert!(Polygon::parse("0,0:1,x:2,2").is_err());
    }

    /// The x-range cull of the batched ray distances ([`EdgeCull`]) keeps every bit on
    /// geometry made to sit on its edges: integer polygons with horizontal and vertical
    /// edges, origins sharing an abscissa with vertices or lying on edges, rays along and
    /// within a hair of the axes, tiny and near-vertical edges, and coordinates beyond the
    /// cull's range (where it must stand aside).
    #[test]
    fn issue_12_ray_cull_keeps_bits() {
        let mut rng = crate::test_rng::XorShift::new(0x51ed_2701_aa55_0f0f);
        let mut next = move || rng.next_f64();
        let mut angles: Vec<f64> = (0..720).map(|k| f64::from(k) * 0.5).collect();
        for a in [0.0f64, 90.0, 180.0, 270.0, 360.0] {
            for e in [1e-13, 1e-11, 1e-9, 1e-6] {
                angles.extend([a - e, a + e]);
            }
        }
        let mut polys = Vec::new();
        for _ in 0..60 {
            let k = 3 + (next() * 7.0) as usize;
            let scale = [1.0, 10.0, 1e-5, 2e6][(next() * 4.0) as usize];
            let pts: Vec<(f64, f64)> = (0..k)
                .map(|_| {
                    let (x, y) = ((next() * 8.0).floor() - 4.0, (next() * 8.0).floor() - 4.0);
                    (x * scale, y * scale)
                })
                .collect();
            polys.push(Polygon::new(&pts));
        }
        // Near-vertical and tiny edges.
        polys.push(Polygon::new(&[(0.0, 0.0), (1e-10, 5.0), (3.0, 5.0)]));
        polys.push(Polygon::new(&[(0.0, 0.0), (2e-9, 5.0), (3.0, 5.0)]));
        polys.push(Polygon::new(&[(1.0, 1.0), (1.0 + 1e-7, 1.0 + 1e-7), (1.0, 1.0 + 2e-7)]));
        polys.push(Polygon::new(&[(-3.0, -1.0), (3.0, -1.0), (3.0, 1.0), (-3.0, 1.0)]));
        for p in &polys {
            let mut points = vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (-4.0, 4.0), (1e-7, 0.0)];
            for i in 0..p.size() {
                let (x, y) = p.vertex(i);
                let (u, v) = p.vertex((i + 1) % p.size());
                points.extend([(x, y), (x, y + 1.0), (x, y - 2.5), ((x + u) / 2.0, (y + v) / 2.0)]);
            }
            points.extend((0..6).map(|_| (next() * 20.0 - 10.0, next() * 20.0 - 10.0)));
            for &(x, y) in &points {
                let batch = p.dist_along_rays(x, y, &angles);
                for (a, d) in angles.iter().zip(&batch) {
                    let one = p.dist_along_ray(x, y, *a);
                    assert_eq!(d.to_bits(), one.to_bits(), "poly {p:?} from ({x},{y}) at {a}");
                }
            }
        }
    }

    /// The batched ray distances are the per-angle ones bit for bit (buffered polygons with
    /// arcs, axis-aligned edges, vertices on the ray, out-of-range and axis angles).
    #[test]
    fn dist_along_rays_is_dist_along_ray() {
        let mut rng = crate::test_rng::XorShift::new(0x9e37_79b9_7f4a_7c15);
        let mut next = move || rng.next_f64();
        let mut angles: Vec<f64> = (0..360).map(f64::from).collect();
        angles.extend([-90.0, 360.0, 450.0, 719.5, 12.25, 359.999, -0.0]);
        let mut polys = vec![
            Polygon::parse("pts={0,0:10,0:10,10:0,10}").expect("square"),
            Polygon::new(&[(0.0, 0.0), (10.0, 10.0), (10.0, 0.0), (0.0, 10.0)]),
            Polygon::new(&[(0.0, 0.0), (5.0, 1.0)]),
            Polygon::new(&[(3.0, 4.0)]),
        ];
        for _ in 0..6 {
            let (cx, cy, r) = (next() * 200.0 - 100.0, next() * 200.0 - 100.0, 5.0 + next() * 80.0);
            let k = 3 + (next() * 6.0) as usize;
            let pts: Vec<(f64, f64)> = (0..k)
                .map(|i| {
                    let a = (i as f64 + 0.3 * next()) * std::f64::consts::TAU / k as f64;
                    (cx + r * a.cos(), cy + r * a.sin())
                })
                .collect();
            let p = Polygon::new(&pts);
            polys.push(p.buffered(2.0 + next() * 10.0, 15.0).expect("convex"));
            polys.push(p);
        }
        for p in &polys {
            let mut points = vec![(0.0, 0.0), (-5.0, 5.0), (10.0, 5.0), (5.0, 0.0)];
            points.extend((0..p.size()).map(|i| p.vertex(i)));
            points.extend((0..12).map(|_| (next() * 300.0 - 150.0, next() * 300.0 - 150.0)));
            for &(x, y) in &points {
                let batch = p.dist_along_rays(x, y, &angles);
                for (a, d) in angles.iter().zip(&batch) {
                    let one = p.dist_along_ray(x, y, *a);
                    assert_eq!(d.to_bits(), one.to_bits(), "poly {p:?} from ({x},{y}) at {a}");
                }
            }
        }
    }
}
