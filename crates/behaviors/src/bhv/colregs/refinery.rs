//! RefineryCPA (lib_bhvutil, behaviors.md §4.6): course × speed boxes where the CPA for the
//! candidate maneuver is known to be at least the all-clear distance, handed to the
//! OF_Reflector as `plateau_region`s of the cpa-mode function (`use_refinery = true`).
//!
//! The boxes come from a handful of radial and angular sweeps over the domain with the CPA
//! engine, in one of three geometric cases: ownship aft of the contact, fore of it inside the
//! contact's "velocity cone" (r_γ < all-clear), or fore and outside. The sweeps, their snapping
//! rules (floor / ceiling / nearest with the domain's own `getDiscreteVal` arithmetic) and the
//! sentinel values (−1 = "no heading satisfies", −2 = "all 360 satisfy") follow the original
//! step by step, because the resulting piece layout is what the helm optimizes over.
//! Boxes the original would build from an inverted speed range (its "null box", which the
//! reflector rejects) are skipped.

use ivp_functions::IvPDomain;

use crate::cpa::CpaEngine;
use crate::geom::{angle360, rad_to_deg, rel_ang};

/// One plateau box as inclusive index bounds in domain order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlateauBox {
    /// Lower index per domain dimension.
    pub lo: Vec<i32>,
    /// Upper index per domain dimension.
    pub hi: Vec<i32>,
}

/// Snap rules of `IvPDomain::getDiscreteVal`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SnapRule {
    Floor,
    Ceil,
    Nearest,
}

/// A refinery for one build of the cpa function.
pub struct RefineryCpa<'a> {
    engine: &'a CpaEngine,
    dom: &'a IvPDomain,
    crs: usize,
    spd: usize,
    osx: f64,
    osy: f64,
    cnx: f64,
    cny: f64,
    cnh: f64,
    cnv: f64,
    tol: f64,
    max_u: f64,
    range: f64,
    range_gamma: f64,
    os_star_of_cn: bool,
    os_cn_abs_bng: f64,
    theta_delta: f64,
}

/// Inputs of [`RefineryCpa::new`] (RefineryCPA::init).
#[derive(Debug, Clone, Copy)]
pub struct RefineryInput {
    /// Ownship x.
    pub osx: f64,
    /// Ownship y.
    pub osy: f64,
    /// Contact x.
    pub cnx: f64,
    /// Contact y.
    pub cny: f64,
    /// Contact heading.
    pub cnh: f64,
    /// Contact speed.
    pub cnv: f64,
    /// Ownship time on leg (s).
    pub tol: f64,
    /// min_util_cpa_dist.
    pub min_util: f64,
    /// max_util_cpa_dist.
    pub max_util: f64,
}

impl<'a> RefineryCpa<'a> {
    /// `init`: None when the inputs are unusable (negative or inverted distances, no
    /// course/speed in the domain), in which case the original adds no regions.
    pub fn new(inp: RefineryInput, dom: &'a IvPDomain, engine: &'a CpaEngine) -> Option<Self> {
        if inp.min_util < 0.0 || inp.max_util < 0.0 || inp.tol < 0.0 {
            return None;
        }
        if inp.min_util > inp.max_util {
            return None;
        }
        let crs = dom.index_of("course")?;
        let spd = dom.index_of("speed")?;
        if crs == spd || dom.points(crs) == 0 || dom.points(spd) == 0 {
            return None;
        }
        let range = engine.range();
        // Clip to the current range (also keeps asin's argument ≤ 1).
        let max_u = inp.max_util.min(range);
        let theta_delta =
            if max_u > 0.0 && range > 0.0 { rad_to_deg((max_u / range).asin()) } else { 0.0 };
        Some(RefineryCpa {
            engine,
            dom,
            crs,
            spd,
            osx: inp.osx,
            osy: inp.osy,
            cnx: inp.cnx,
            cny: inp.cny,
            cnh: inp.cnh,
            cnv: inp.cnv,
            tol: inp.tol,
            max_u,
            range,
            range_gamma: engine.range_gamma(),
            os_star_of_cn: engine.os_star_of_cn(),
            os_cn_abs_bng: engine.os_cn_abs_bearing(),
            theta_delta,
        })
    }

    /// `getRefineRegions`.
    pub fn regions(&self) -> Vec<PlateauBox> {
        if self.engine.os_fore_of_cn() {
            if self.range_gamma < self.max_u {
                self.fore_in_rgam()
            } else {
                self.fore_out_rgam()
            }
        } else {
            self.aft()
        }
    }

    // ------------------------------------------------------------------ domain arithmetic

    fn eval(&self, hdg: f64, spd: f64) -> f64 {
        self.engine.eval_cpa(hdg, spd, self.tol)
    }

    /// `getDiscreteVal`, with the original's arithmetic: for "nearest" a value less than half
    /// a step above the low end gives index 0 (the C `(int)` cast truncates toward zero).
    fn disc(&self, d: usize, val: f64, snap: SnapRule) -> u32 {
        let (low, high, pts, delta) =
            (self.dom.low(d), self.dom.high(d), self.dom.points(d), self.dom.delta(d));
        if val <= low {
            return 0;
        }
        if val >= high {
            return pts.saturating_sub(1);
        }
        let idx: i64 = match snap {
            SnapRule::Floor => ((val - low) / delta) as i64,
            SnapRule::Ceil | SnapRule::Nearest => {
                let v = if snap == SnapRule::Nearest { val - delta / 2.0 } else { val };
                let dval = (v - low) / delta;
                let ival = dval as i64;
                if dval > ival as f64 {
                    ival + 1
                } else {
                    ival
                }
            }
        };
        idx.clamp(0, i64::from(pts.saturating_sub(1))) as u32
    }

    /// `getVal` (0 outside the domain, as the original).
    fn val(&self, d: usize, j: u32) -> f64 {
        if j < self.dom.points(d) {
            self.dom.low(d) + self.dom.delta(d) * f64::from(j)
        } else {
            0.0
        }
    }

    fn snapped(&self, d: usize, v: f64, snap: SnapRule) -> f64 {
        self.val(d, self.disc(d, v, snap))
    }

    fn next_lower(&self, d: usize, v: f64, snap: SnapRule, wrap: bool) -> f64 {
        let ix = self.disc(d, v, snap);
        if ix == 0 {
            return if wrap { self.dom.high(d) } else { v };
        }
        self.val(d, ix - 1)
    }

    fn next_higher(&self, d: usize, v: f64, snap: SnapRule, wrap: bool) -> f64 {
        let ix = self.disc(d, v, snap);
        if ix + 1 >= self.dom.points(d) {
            return if wrap { self.dom.low(d) } else { v };
        }
        self.val(d, ix + 1)
    }

    fn hdg_snapped_hgh(&self, h: f64) -> f64 {
        if h > self.dom.high(self.crs) {
            return 0.0;
        }
        self.snapped(self.crs, h, SnapRule::Ceil)
    }

    fn hdg_snapped_low(&self, h: f64) -> f64 {
        self.snapped(self.crs, h, SnapRule::Floor)
    }

    fn spd_snapped_hgh(&self, s: f64) -> f64 {
        self.snapped(self.spd, s, SnapRule::Ceil)
    }

    fn valid_hdg(&self, h: f64) -> bool {
        h >= self.dom.low(self.crs) && h <= self.dom.high(self.crs)
    }

    fn valid_spd(&self, s: f64) -> bool {
        s >= self.dom.low(self.spd) && s <= self.dom.high(self.spd)
    }

    fn crs_pts(&self) -> u32 {
        self.dom.points(self.crs)
    }

    fn spd_high(&self) -> f64 {
        self.dom.high(self.spd)
    }

    /// Course index `first` stepped `i` times clockwise (+) or counter-clockwise (−).
    fn cw(&self, first: u32, i: u32) -> u32 {
        let n = self.crs_pts();
        let ix = first + i;
        if ix >= n {
            ix - n
        } else {
            ix
        }
    }

    fn ccw(&self, first: u32, i: u32) -> u32 {
        let n = self.crs_pts();
        let ix = first + (n - i);
        if ix >= n {
            ix - n
        } else {
            ix
        }
    }

    /// `getHdgDiscPts` with snap "ceiling".
    fn hdg_disc_pts_ceil(&self, hmin: f64, hmax: f64) -> u32 {
        let delta = self.dom.delta(self.crs);
        if delta <= 0.0 {
            return 0;
        }
        let range = if hmin <= hmax { hmax - hmin } else { (360.0 - hmin) + hmax };
        let dcount = 1.0 + range / delta;
        let count = dcount as u32;
        if f64::from(count) != dcount {
            count + 1
        } else {
            count
        }
    }

    // ------------------------------------------------------------------ sweeps

    /// `getMaxSpdAtHdg`: highest speed, scanning down from the top, of an unbroken run of
    /// speeds whose CPA meets the all-clear distance; −1 if the top speed fails.
    fn max_spd_at_hdg(&self, hdg: f64) -> f64 {
        let n = self.dom.points(self.spd);
        let mut rval = -1.0;
        for i in 0..n {
            let s = self.val(self.spd, n - 1 - i);
            if self.eval(hdg, s) >= self.max_u {
                rval = s;
            } else {
                return rval;
            }
        }
        rval
    }

    /// `getMinFirstSatHdgAtSpd`: first satisfying heading sweeping clockwise from `hmin`.
    fn min_first_sat(&self, spd: f64, hmin: f64) -> f64 {
        if spd <= 0.0 || !self.valid_hdg(hmin) {
            return -1.0;
        }
        let first = self.disc(self.crs, hmin, SnapRule::Ceil);
        for i in 0..self.crs_pts() {
            let h = self.val(self.crs, self.cw(first, i));
            if self.eval(h, spd) >= self.max_u {
                return h;
            }
        }
        -1.0
    }

    /// `getMaxFirstSatHdgAtSpd`: first satisfying heading sweeping counter-clockwise.
    fn max_first_sat(&self, spd: f64, hmax: f64) -> f64 {
        if spd <= 0.0 || !self.valid_hdg(hmax) {
            return -1.0;
        }
        let first = self.disc(self.crs, hmax, SnapRule::Nearest);
        for i in 0..self.crs_pts() {
            let h = self.val(self.crs, self.ccw(first, i));
            if self.eval(h, spd) >= self.max_u {
                return h;
            }
        }
        -1.0
    }

    /// `getMinLastSatHdgAtSpd`: sweeping counter-clockwise from `hmax`, the last heading
    /// before the first failure (`hmax` itself if it fails); −2 if none fails.
    fn min_last_sat(&self, spd: f64, hmax: f64) -> f64 {
        if spd <= 0.0 || !self.valid_hdg(hmax) {
            return -1.0;
        }
        let first = self.disc(self.crs, hmax, SnapRule::Nearest);
        let mut prev = hmax;
        for i in 0..self.crs_pts() {
            let h = self.val(self.crs, self.ccw(first, i));
            if self.eval(h, spd) < self.max_u {
                return prev;
            }
            prev = h;
        }
        -2.0
    }

    /// `getMaxLastSatHdgAtSpd`: the clockwise mirror of [`Self::min_last_sat`].
    fn max_last_sat(&self, spd: f64, hmin: f64) -> f64 {
        if spd <= 0.0 || hmin < self.dom.low(self.crs) {
            return -1.0;
        }
        let hmin = if hmin > 359.0 && hmin < 360.0 { 359.0 } else { hmin };
        if hmin > self.dom.high(self.crs) {
            return -1.0;
        }
        let first = self.disc(self.crs, hmin, SnapRule::Nearest);
        let mut prev = hmin;
        for i in 0..self.crs_pts() {
            let h = self.val(self.crs, self.cw(first, i));
            if self.eval(h, spd) < self.max_u {
                return prev;
            }
            prev = h;
        }
        -2.0
    }

    /// `getMinSpdClockwise` / `getMinSpdCounterClock`: the largest speed (from `start`
    /// down) at which every heading of the sweep satisfies.
    fn min_spd_sweep(&self, hmin: f64, hmax: f64, start: f64, clockwise: bool) -> f64 {
        if !self.valid_hdg(hmin) || !self.valid_hdg(hmax) || !self.valid_spd(start) {
            return -1.0;
        }
        let n = self.hdg_disc_pts_ceil(hmin, hmax);
        let first = self.disc(self.crs, if clockwise { hmin } else { hmax }, SnapRule::Nearest);
        let mut cur = start;
        for i in 0..n.min(self.crs_pts()) {
            let ix = if clockwise { self.cw(first, i) } else { self.ccw(first, i) };
            let h = self.val(self.crs, ix);
            if self.eval(h, cur) < self.max_u {
                loop {
                    cur = self.next_lower(self.spd, cur, SnapRule::Floor, false);
                    if cur == 0.0 {
                        return 0.0;
                    }
                    if self.eval(h, cur) >= self.max_u {
                        break;
                    }
                }
            }
        }
        cur
    }

    /// `getPassHdgClockwise` (`clockwise`) / `getPassHdgCounterClock`.
    fn pass_hdg(&self, hdg: f64, start: f64, end: f64, clockwise: bool) -> f64 {
        if !self.valid_hdg(hdg) || !self.valid_spd(start) {
            return -1.0;
        }
        let hdgx =
            if clockwise { self.max_last_sat(start, hdg) } else { self.min_last_sat(start, hdg) };
        if hdgx < 0.0 {
            return hdg;
        }
        let first = self.disc(self.crs, hdgx, SnapRule::Nearest);
        let mut cur = start;
        for i in 0..self.crs_pts() {
            // The second sweep runs back the other way.
            let ix = if clockwise { self.ccw(first, i) } else { self.cw(first, i) };
            let h = self.val(self.crs, ix);
            if self.eval(h, cur) >= self.max_u {
                let mut prev = cur;
                loop {
                    cur = self.next_lower(self.spd, cur, SnapRule::Floor, false);
                    if cur == 0.0 || cur <= end {
                        return h;
                    }
                    if self.eval(h, cur) < self.max_u {
                        cur = prev;
                        break;
                    }
                    prev = cur;
                }
            } else {
                loop {
                    let next = self.next_higher(self.spd, cur, SnapRule::Floor, false);
                    if next == cur {
                        break;
                    }
                    cur = next;
                    if self.eval(h, cur) >= self.max_u {
                        break;
                    }
                }
            }
        }
        hdg
    }

    // ------------------------------------------------------------------ boxes

    fn make_box(&self, c: (u32, u32), s: (u32, u32)) -> PlateauBox {
        let mut lo = vec![0; self.dom.size()];
        let mut hi = vec![0; self.dom.size()];
        lo[self.crs] = c.0 as i32;
        hi[self.crs] = c.1 as i32;
        lo[self.spd] = s.0 as i32;
        hi[self.spd] = s.1 as i32;
        PlateauBox { lo, hi }
    }

    fn spd_span(&self, smin: f64, smax: f64) -> (u32, u32) {
        let mut lo = self.disc(self.spd, smin, SnapRule::Ceil);
        let mut hi = self.disc(self.spd, smax, SnapRule::Floor);
        if lo > hi {
            lo = self.disc(self.spd, (smin + smax) / 2.0, SnapRule::Nearest);
            hi = lo;
        }
        (lo, hi)
    }

    /// `buildBoxHdgAll`: all courses × [smin, smax]; None for the original's null box.
    fn box_hdg_all(&self, smin: f64, smax: f64) -> Option<PlateauBox> {
        if smin > smax {
            return None;
        }
        Some(self.make_box((0, self.crs_pts() - 1), self.spd_span(smin, smax)))
    }

    /// `buildBoxesHdgSpd` (`speeds` None: `buildBoxesSpdAll`, every speed): one box, or two
    /// when the heading interval wraps through north.
    fn boxes(&self, hmin: f64, hmax: f64, speeds: Option<(f64, f64)>) -> Vec<PlateauBox> {
        let s = match speeds {
            Some((smin, smax)) => self.spd_span(smin, smax),
            None => (0, self.dom.points(self.spd) - 1),
        };
        let n = self.crs_pts();
        let mut lo = self.disc(self.crs, hmin, SnapRule::Ceil);
        let mut hi = self.disc(self.crs, hmax, SnapRule::Floor);
        if hmin <= hmax {
            if lo > hi {
                lo = self.disc(self.crs, (hmin + hmax) / 2.0, SnapRule::Nearest);
                hi = lo;
            }
            return vec![self.make_box((lo, hi), s)];
        }
        if hi > lo {
            lo = self.disc(self.crs, (hmin + hmax) / 2.0, SnapRule::Nearest);
            hi = lo;
        }
        vec![self.make_box((0, hi), s), self.make_box((lo, n - 1), s)]
    }

    // ------------------------------------------------------------------ the three cases

    fn aft(&self) -> Vec<PlateauBox> {
        let mut out = Vec::new();
        let os_to_cn = rel_ang(self.osx, self.osy, self.cnx, self.cny);
        let cn_to_os = angle360(os_to_cn + 180.0);
        let max_spd = self.spd_high();
        // Part A: all headings up to the speed that cannot close the range in time.
        let cn_spd_in_os_pos = self.engine.cn_spd_in_os_pos();
        if cn_spd_in_os_pos > 0.0 {
            return out;
        }
        let range_to_close = self.range - self.max_u;
        let mut inner = -cn_spd_in_os_pos;
        if range_to_close > 0.0 && self.tol > 0.0 {
            inner += range_to_close / self.tol;
        }
        let inner = self.next_lower(self.spd, inner, SnapRule::Floor, false);
        if inner > 0.0 {
            out.extend(self.box_hdg_all(0.0, inner));
        }
        // Part B: the pieces to either side of the contact.
        let mut pass = self.cnh;
        let mut cross;
        if self.os_star_of_cn {
            cross = angle360(self.os_cn_abs_bng - self.theta_delta);
            cross = self.next_lower(self.crs, cross, SnapRule::Ceil, true);
        } else {
            cross = angle360(self.os_cn_abs_bng + self.theta_delta);
            cross = self.next_higher(self.crs, cross, SnapRule::Floor, true);
        }
        if self.range_gamma < self.max_u {
            if self.os_star_of_cn {
                pass = angle360(self.os_cn_abs_bng + self.theta_delta);
                pass = self.min_last_sat(max_spd, pass);
            } else {
                pass = angle360(self.os_cn_abs_bng - self.theta_delta);
                pass = self.max_last_sat(max_spd, pass);
            }
        }
        cross = if self.os_star_of_cn {
            self.max_last_sat(max_spd, cross)
        } else {
            self.min_last_sat(max_spd, cross)
        };
        let min_hdg = angle_min_contains(pass, cross, cn_to_os);
        let max_hdg = angle_max_contains(pass, cross, cn_to_os);
        let inner_next = self.next_higher(self.spd, inner, SnapRule::Ceil, false);
        out.extend(self.boxes(min_hdg, max_hdg, Some((inner_next, max_spd))));
        out
    }

    fn fore_out_rgam(&self) -> Vec<PlateauBox> {
        let mut out = Vec::new();
        let max_spd = self.spd_high();
        let star = self.os_star_of_cn;
        // Part A: a tight crossing-side bound at full speed.
        let mut pass = self.cnh;
        let cross;
        let (mut min_hdg, mut max_hdg);
        if star {
            let c = angle360(self.os_cn_abs_bng - self.theta_delta);
            let c = self.snapped(self.crs, c, SnapRule::Floor);
            cross = self.max_last_sat(max_spd, c);
            min_hdg = pass;
            max_hdg = cross;
        } else {
            let c = angle360(self.os_cn_abs_bng + self.theta_delta);
            let c = self.hdg_snapped_hgh(c);
            cross = self.min_last_sat(max_spd, c);
            min_hdg = cross;
            max_hdg = pass;
        }
        // Every heading satisfies at full speed: one piece.
        if cross == -2.0 {
            out.extend(self.box_hdg_all(0.0, max_spd));
            return out;
        }
        // Part B: all headings below the slowest speed that keeps the whole interval clear.
        let max_inner = self.min_spd_sweep(max_hdg, min_hdg, max_spd, star);
        if max_inner > 0.0 {
            out.extend(self.box_hdg_all(0.0, max_inner));
        }
        // Part C: tighten the passing side now that max_inner is known.
        if star {
            pass = self.pass_hdg(pass, max_spd, max_inner, false);
            min_hdg = pass;
            max_hdg = cross;
        } else {
            pass = self.pass_hdg(pass, max_spd, max_inner, true);
            min_hdg = cross;
            max_hdg = pass;
        }
        out.extend(self.boxes(min_hdg, max_hdg, None));
        // Part D: the shadow zone beyond the cone.
        let cnv_up = self.snapped(self.spd, self.cnv, SnapRule::Ceil);
        let mut do_shadows = cnv_up < max_spd;
        let mid1 = (max_spd - cnv_up) * 2.0 / 3.0 + cnv_up;
        let mid2 = (max_spd - cnv_up) / 3.0 + cnv_up;
        let mut mid1 = self.snapped(self.spd, mid1, SnapRule::Ceil);
        let mut mid2 = self.snapped(self.spd, mid2, SnapRule::Ceil);
        let midx = self.next_lower(self.spd, mid1, SnapRule::Nearest, false);
        if mid1 > max_spd {
            mid1 = max_spd;
        }
        if mid2 < cnv_up {
            mid2 = cnv_up;
        }
        if mid1 <= mid2 {
            do_shadows = false;
        }
        if do_shadows {
            if star {
                let h1 = self.min_last_sat(mid1, min_hdg);
                out.extend(self.boxes(h1, min_hdg, Some((mid1, max_spd))));
                let h2 = self.min_last_sat(mid2, min_hdg);
                out.extend(self.boxes(h2, min_hdg, Some((mid2, midx))));
            } else {
                let h1 = self.max_last_sat(mid1, max_hdg);
                out.extend(self.boxes(max_hdg, h1, Some((mid1, max_spd))));
                let h2 = self.max_last_sat(mid2, max_hdg);
                out.extend(self.boxes(max_hdg, h2, Some((mid2, midx))));
            }
        }
        // Part E: a piece of the fore shadow (front of the cone).
        let fore_spdx = if max_inner > 0.0 {
            self.next_higher(self.spd, max_inner, SnapRule::Nearest, false)
        } else {
            0.0
        };
        let fore1 = (cnv_up - max_inner) / 3.0 + max_inner;
        let mut fore1 = self.snapped(self.spd, fore1, SnapRule::Ceil);
        if fore1 >= max_spd {
            fore1 = max_spd;
        }
        if fore1 > fore_spdx {
            if star {
                let mh = self.snapped(self.crs, max_hdg, SnapRule::Floor);
                let h1 = self.max_last_sat(fore1, mh);
                let h1 = self.snapped(self.crs, h1, SnapRule::Floor);
                out.extend(self.boxes(mh, h1, Some((fore_spdx, fore1))));
            } else {
                let mh = self.hdg_snapped_hgh(min_hdg);
                let h1 = self.min_last_sat(fore1, mh);
                let h1 = self.snapped(self.crs, h1, SnapRule::Ceil);
                out.extend(self.boxes(h1, mh, Some((fore_spdx, fore1))));
            }
        }
        out
    }

    fn fore_in_rgam(&self) -> Vec<PlateauBox> {
        let mut out = Vec::new();
        // Part A: directions relative to the contact's track.
        let port_hdg = angle360(self.cnh - 90.0);
        let star_hdg = angle360(self.cnh + 90.0);
        let flee = angle360(self.cnh - 180.0);
        let flee_down = self.hdg_snapped_low(flee);
        let flee_up = self.hdg_snapped_hgh(flee);
        // Part B: the initial wedge.
        let port_speed = self.max_spd_at_hdg(port_hdg);
        let star_speed = self.max_spd_at_hdg(star_hdg);
        let flee_speed = self.spd_snapped_hgh(self.cnv);
        let mut inner = flee_speed;
        if port_speed > inner {
            inner = port_speed;
        }
        if star_speed > inner {
            inner = star_speed;
        }
        if self.eval(0.0, 0.0) >= self.max_u {
            if self.tol != 0.0 {
                inner = (self.range / self.tol) - self.cnv;
            }
            inner = self.spd_snapped_hgh(inner);
        }
        let port_bnd = self.min_first_sat(inner, flee_up);
        let star_bnd = self.max_first_sat(inner, flee_down);
        let inner = self.next_higher(self.spd, inner, SnapRule::Floor, false);
        let max_spd = self.spd_high();
        if port_bnd >= 0.0 && star_bnd >= 0.0 {
            out.extend(self.boxes(port_bnd, star_bnd, Some((inner, max_spd))));
        }
        // Part C: inner areas on either side not in the initial piece.
        let inner_m1 = self.next_lower(self.spd, inner, SnapRule::Ceil, false);
        if port_speed > 0.0 {
            let pis = self.spd_snapped_hgh((flee_speed - port_speed) / 4.0 + port_speed);
            let pmin = self.min_first_sat(pis, flee_up);
            let pmax = self.max_last_sat(pis, pmin);
            if pis < inner_m1 {
                out.extend(self.boxes(pmin, pmax, Some((pis, inner_m1))));
            }
        }
        if star_speed > 0.0 {
            let sis = self.spd_snapped_hgh((flee_speed - star_speed) / 4.0 + star_speed);
            let smax = self.max_first_sat(sis, flee_down);
            let smin = self.min_last_sat(sis, smax);
            if sis < inner_m1 {
                out.extend(self.boxes(smin, smax, Some((sis, inner_m1))));
            }
        }
        out
    }
}

/// `angleMinContains`: the start of the arc from one angle to the other that contains `a3`
/// (as implemented: the smaller angle if `a3` lies between them numerically, else the larger).
pub fn angle_min_contains(a1: f64, a2: f64, a3: f64) -> f64 {
    if a1 == a2 {
        return a1;
    }
    let (lo, hi) = if a1 > a2 { (a2, a1) } else { (a1, a2) };
    if a3 >= lo && a3 <= hi {
        lo
    } else {
        hi
    }
}

/// `angleMaxContains`: the end of that arc.
pub fn angle_max_contains(a1: f64, a2: f64, a3: f64) -> f64 {
    if a1 == a2 {
        return a1;
    }
    let (lo, hi) = if a1 > a2 { (a2, a1) } else { (a1, a2) };
    if a3 >= lo && a3 <= hi {
        hi
    } else {
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_contains_as_implemented() {
        assert_eq!(angle_min_contains(10.0, 350.0, 2.0), 350.0);
        assert_eq!(angle_max_contains(10.0, 350.0, 2.0), 10.0);
        assert_eq!(angle_min_contains(89.0, 271.0, 180.0), 89.0);
        assert_eq!(angle_max_contains(89.0, 271.0, 180.0), 271.0);
        // The original's comment says 10 / 20 here; its code gives the other end.
        assert_eq!(angle_min_contains(10.0, 20.0, 5.0), 20.0);
        assert_eq!(angle_max_contains(10.0, 20.0, 5.0), 10.0);
        assert_eq!(angle_min_contains(7.0, 7.0, 100.0), 7.0);
    }

    #[test]
    fn discrete_snapping_matches_get_discrete_val() {
        let dom = match IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31") {
            Ok(d) => d,
            Err(e) => panic!("domain: {e}"),
        };
        let e = CpaEngine::new(0.0, 20.0, 180.0, 1.0, 0.0, 0.0);
        let inp = RefineryInput {
            osx: 0.0,
            osy: 0.0,
            cnx: 0.0,
            cny: 20.0,
            cnh: 180.0,
            cnv: 1.0,
            tol: 120.0,
            min_util: 10.0,
            max_util: 13.0,
        };
        let r = match RefineryCpa::new(inp, &dom, &e) {
            Some(r) => r,
            None => panic!("refinery refused valid inputs"),
        };
        // Nearest: less than half a step above the low end is index 0 (C truncation).
        assert_eq!(r.disc(1, 0.04, SnapRule::Nearest), 0);
        assert_eq!(r.disc(1, 0.06, SnapRule::Nearest), 1);
        assert_eq!(r.disc(1, 0.21, SnapRule::Floor), 2);
        assert_eq!(r.disc(1, 0.21, SnapRule::Ceil), 3);
        assert_eq!(r.disc(0, 359.5, SnapRule::Ceil), 359);
        assert_eq!(r.next_lower(0, 0.0, SnapRule::Floor, true), 359.0);
        assert_eq!(r.next_higher(0, 359.0, SnapRule::Floor, true), 0.0);
        assert_eq!(r.next_higher(1, 3.0, SnapRule::Floor, false), 3.0);
        assert_eq!(r.hdg_snapped_hgh(359.5), 0.0);
        // Inverted or negative distances: no refinery.
        let bad = RefineryInput { min_util: 14.0, ..inp };
        assert!(RefineryCpa::new(bad, &dom, &e).is_none());
        // Head-on at 20 m, clear distance 13: boxes exist and lie in the domain.
        let regions = r.regions();
        assert!(!regions.is_empty());
        for b in &regions {
            assert!(b.lo[0] >= 0 && b.lo[0] <= b.hi[0] && b.hi[0] < 360, "{b:?}");
            assert!(b.lo[1] >= 0 && b.lo[1] <= b.hi[1] && b.hi[1] < 31, "{b:?}");
        }
    }
}
