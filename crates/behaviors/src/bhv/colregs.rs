//! BHV_AvdColregsV22: COLREGs collision avoidance (behaviors.md §4).
//!
//! Built on [`ContactBase`] (IvPContactBehavior). Every run iteration it updates the contact
//! state, determines the COLREGs mode (§4.3: overtaking, head-on, stand-on when overtaken,
//! give-way, stand-on, cpa, with their sub-modes, in the original's order), grades the
//! relevance (§4.4) and builds the mode's objective function (§4.5) with the OF_Reflector over
//! the mode's analytic function ([`AofCpa`], [`AofR14`], [`AofR13`], [`AofR16`]) or, for
//! stand-on, a ZAIC_HDG × ZAIC_SPD coupling. The function is normalized to [0, 100] and
//! weighted with relevance × pwt. With `use_refinery = true` the cpa-mode function (also
//! stand-on in extremis) gets the plateau regions of [`refinery::RefineryCpa`], a port of
//! RefineryCPA, as the original (it moves the argmax by up to 50 utility points near the
//! all-clear distance).
//!
//! As IvPContactBehavior, the platform info is updated in `onEveryState` (every iteration, every
//! state) and again in the state hook; see the [quirk] noted in `on_every_state`.
//!
//! Register with [`register`] (type name `BHV_AvdColregsV22`).
//!
//! Deliberate deviations (also commented at the code):
//! * The CPA metric (AOF_CPA, R14, R16) returns 0 instead of NaN when the CPA equals both the
//!   collision and the all-clear distance (the original divides 0 by 0).
//! * The alert request is posted by any behavior with an `updates` variable that was not itself
//!   spawned (the core does not tell us whether the block was a `templating = spawn` template).
//! * No bearing lines (`VIEW_SEGLIST`) are posted (viewer output only).

use std::cell::Cell;
use std::collections::VecDeque;

use ivp_functions::builders::{couple, Reflector, ZaicHdg, ZaicSpd};
use ivp_functions::IvPFunction;

mod aof;
mod mode;
pub mod refinery;
mod zero_weight;

use self::aof::{build_memo, CpaOnGrid, Tabled};
pub use self::aof::{cpa_metric, AofCpa, AofR13, AofR14, AofR16, CrsSpd, GridMemo, PassingSide};
pub use self::mode::{AvoidMode, AvoidSubmode};
pub use self::zero_weight::{set_zero_weight_skip, zero_weight_skips};

use self::refinery::{RefineryCpa, RefineryInput};
use super::contact::{ContactBase, UpdateOutcome};
use crate::behavior::{
    parse_f64, parse_flag_bool, Behavior, BehaviorCore, HelmContext, ParamError,
};
use crate::contact_state::ContactState;
use crate::cpa::CpaEngine;
use crate::geom::{
    abs_rel_bearing, angle360, perp_line_int_pt, project_point, rel_bearing, speed_in_heading,
};
use crate::registry::Registry;
use crate::util::{compact, is_number, parse_number};

/// The `.bhv` type name.
pub const KIND: &str = "BHV_AvdColregsV22";

/// Register BHV_AvdColregsV22 in `reg`.
pub fn register(reg: &mut Registry) {
    reg.register(KIND, |core| Box::new(AvdColregsV22::new(core)));
}

// ------------------------------------------------------------------------------------------
// The behavior
// ------------------------------------------------------------------------------------------

/// Relevance grade (`pwt_grade`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grade {
    /// d.
    Linear,
    /// d².
    Quadratic,
    /// d^1.5.
    Quasi,
}

/// `velocity_filter = min_spd=..,max_spd=..,pct=..` (VelocityFilter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityFilter {
    /// Below this evaluation speed the percentage is `pct`.
    pub min_spd: f64,
    /// At or above this speed the filter returns 100 [quirk, see `filter_pct`].
    pub max_spd: f64,
    /// Percentage at `min_spd`.
    pub pct: f64,
}

impl VelocityFilter {
    /// Parse the parameter value.
    pub fn parse(text: &str) -> Option<VelocityFilter> {
        let (mut min, mut max, mut pct) = (-1.0, -1.0, -1.0);
        for item in text.split(',') {
            let (k, v) = crate::util::bite(item, '=');
            let v = parse_number(v.trim())?;
            match k.trim().to_ascii_lowercase().as_str() {
                "min_spd" => min = v,
                "max_spd" => max = v,
                "pct" => pct = v,
                _ => return None,
            }
        }
        let f = VelocityFilter { min_spd: min, max_spd: max, pct };
        // valid(): as the original (which tests min_spd twice and never pct < 0).
        if min < 0.0 || max < 0.0 || pct > 100.0 || min > max {
            return None;
        }
        Some(f)
    }

    /// `getFilterPct` for the larger of the two speeds.
    ///
    /// [quirk] reproduced: outside the speed range the original returns the raw percentage
    /// (100, or `pct`) instead of a fraction, which scales the utility distances by up to 100.
    pub fn filter_pct(&self, osv: f64, cnv: f64) -> f64 {
        let v = osv.max(cnv);
        if v >= self.max_spd {
            return 100.0;
        }
        if v <= self.min_spd {
            return self.pct;
        }
        let rng = self.max_spd - self.min_spd;
        if rng <= 0.0 {
            return 100.0;
        }
        let p = (self.pct + (v - self.min_spd) / rng * (100.0 - self.pct)) / 100.0;
        p.clamp(0.0, 1.0)
    }
}

/// BHV_AvdColregsV22.
pub struct AvdColregsV22 {
    core: BehaviorCore,
    /// The contact-behavior base.
    pub base: ContactBase,
    pwt_outer_dist: f64,
    pwt_inner_dist: f64,
    completed_dist: f64,
    min_util_cpa_dist: f64,
    max_util_cpa_dist: f64,
    pwt_grade: Grade,
    headon_only: bool,
    use_refinery: bool,
    giveway_bow_dist: f64,
    turn_radius: f64,
    pts_port_turns_ok: bool,
    vfilter: Option<VelocityFilter>,
    no_alert_request: bool,
    contact_type_required: String,
    post_status_info_on_idle: bool,
    verbose: bool,
    check_plateaus: bool,
    check_validity: bool,
    pcheck_thresh: f64,
    can_disable: bool,
    domain_ok: bool,

    avoid_mode: AvoidMode,
    avoid_submode: AvoidSubmode,
    avoid_mode_ix: u32,
    avoid_mode_start_time: f64,
    avoid_submode_start_time: f64,
    iterations: u64,
    cn_crossed_os_port_star: bool,
    standon_set: bool,
    osh_orig_standon: f64,
    spd_orig_standon: f64,
    cn_headings: VecDeque<(f64, f64)>,
    cn_rel_bngs: VecDeque<(f64, f64)>,
    actual_pwt: f64,
    relevance: f64,
    reflector: Option<(String, Reflector)>,
    /// Reusable [`GridMemo`] cells (one per domain grid point).
    memo: Vec<Cell<f64>>,
    /// (helm iteration, time bits, outcome) of the update made in `on_every_state`.
    every_state_update: Option<(u64, u64, UpdateOutcome)>,
}

const MEMORY_TIME: f64 = 5.0;
const OVERTAKING_BNG_RANGE: f64 = 67.5;
const HEADON_THRESH: f64 = 12.0;

impl AvdColregsV22 {
    /// Wrap a core prepared by the helm (defaults of behaviors.md §4.1).
    pub fn new(mut core: BehaviorCore) -> Self {
        // Not an input path: fixed, valid values.
        let _ = core.set_param("build_info", "uniform_piece=discrete@course:3,speed:3");
        let _ = core.set_param("build_info", "uniform_grid=course:9,speed:6");
        let domain_ok = match core.domain.sub_domain(&["course", "speed"]) {
            Some(d) => {
                core.domain = d;
                true
            }
            None => false,
        };
        core.add_info_vars("NAV_X, NAV_Y, NAV_SPEED, NAV_HEADING", false);
        let mut base = ContactBase::default();
        base.time_on_leg = 120.0;
        AvdColregsV22 {
            core,
            base,
            pwt_outer_dist: 100.0,
            pwt_inner_dist: 90.0,
            completed_dist: 100.0,
            min_util_cpa_dist: 10.0,
            max_util_cpa_dist: 75.0,
            pwt_grade: Grade::Linear,
            headon_only: false,
            use_refinery: false,
            giveway_bow_dist: -1.0,
            turn_radius: 0.0,
            pts_port_turns_ok: true,
            vfilter: None,
            no_alert_request: false,
            contact_type_required: String::new(),
            post_status_info_on_idle: false,
            verbose: false,
            check_plateaus: false,
            check_validity: false,
            pcheck_thresh: 0.001,
            can_disable: false,
            domain_ok,
            avoid_mode: AvoidMode::None,
            avoid_submode: AvoidSubmode::None,
            avoid_mode_ix: 0,
            avoid_mode_start_time: 0.0,
            avoid_submode_start_time: 0.0,
            iterations: 0,
            cn_crossed_os_port_star: false,
            standon_set: false,
            osh_orig_standon: 0.0,
            spd_orig_standon: 0.0,
            cn_headings: VecDeque::new(),
            cn_rel_bngs: VecDeque::new(),
            actual_pwt: 0.0,
            relevance: 0.0,
            reflector: None,
            every_state_update: None,
            memo: Vec::new(),
        }
    }

    /// Current mode.
    pub fn avoid_mode(&self) -> AvoidMode {
        self.avoid_mode
    }
    /// Current submode.
    pub fn avoid_submode(&self) -> AvoidSubmode {
        self.avoid_submode
    }
    /// `mode#[submode]` as the traces print it.
    pub fn full_mode(&self) -> String {
        format!("{}#[{}]", self.avoid_mode, self.avoid_submode)
    }
    /// Numeric mode index (status).
    pub fn avoid_mode_ix(&self) -> u32 {
        self.avoid_mode_ix
    }
    /// Relevance of the last run iteration.
    pub fn relevance(&self) -> f64 {
        self.relevance
    }
    /// relevance × pwt of the last function built.
    pub fn actual_pwt(&self) -> f64 {
        self.actual_pwt
    }
    /// (inner, outer, completed, min_util, max_util) distances.
    pub fn distances(&self) -> (f64, f64, f64, f64, f64) {
        (
            self.pwt_inner_dist,
            self.pwt_outer_dist,
            self.completed_dist,
            self.min_util_cpa_dist,
            self.max_util_cpa_dist,
        )
    }
    /// The current contact state (after the last update).
    pub fn state(&self) -> Option<&ContactState> {
        self.base.state.as_ref()
    }

    fn cnos(&self) -> Option<&ContactState> {
        self.base.state.as_ref()
    }

    fn reset_modes(&mut self, mode: AvoidMode, submode: AvoidSubmode) -> bool {
        // resetAvoidModes: only these combinations are accepted.
        if !mode.accepts(submode) {
            return false;
        }
        self.avoid_mode = mode;
        self.avoid_submode = submode;
        true
    }

    fn reset(&mut self) {
        self.avoid_mode = AvoidMode::None;
        self.avoid_submode = AvoidSubmode::None;
    }

    fn per_contact(&self) -> bool {
        self.base.post_per_contact_info
    }

    // ---------------------------------------------------------------------- parameters

    fn safety_check(&mut self) {
        if self.completed_dist < self.pwt_outer_dist {
            self.completed_dist = self.pwt_outer_dist;
        }
    }

    fn set_colregs_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        let v = value.trim();
        let num = || parse_f64(param, v);
        let non_neg = || -> Result<f64, ParamError> {
            let d = parse_f64(param, v)?;
            if d < 0.0 {
                return Err(ParamError::bad(param, v, "must be non-negative"));
            }
            Ok(d)
        };
        match param {
            // setMinPartOfPairOnString / setMaxPartOfPairOnString (negok false: a negative
            // distance is refused): return without the completed-distance safety check, as
            // the original.
            "pwt_inner_dist" => {
                set_pair(&mut self.pwt_inner_dist, &mut self.pwt_outer_dist, Low(non_neg()?))
            }
            "pwt_outer_dist" => {
                set_pair(&mut self.pwt_inner_dist, &mut self.pwt_outer_dist, High(non_neg()?))
            }
            "min_util_cpa_dist" => {
                set_pair(&mut self.min_util_cpa_dist, &mut self.max_util_cpa_dist, Low(non_neg()?))
            }
            "max_util_cpa_dist" => {
                set_pair(&mut self.min_util_cpa_dist, &mut self.max_util_cpa_dist, High(non_neg()?))
            }
            "completed_dist" => {
                self.completed_dist = non_neg()?;
                if self.completed_dist < self.pwt_outer_dist {
                    self.pwt_outer_dist = self.completed_dist;
                }
                if self.completed_dist < self.pwt_inner_dist {
                    self.pwt_inner_dist = self.completed_dist;
                }
                self.safety_check();
            }
            "giveway_bow_dist" => {
                let d = non_neg()?;
                self.giveway_bow_dist = d.max(self.min_util_cpa_dist).min(self.max_util_cpa_dist);
                self.safety_check();
            }
            "turn_radius" => {
                self.turn_radius = non_neg()?;
                self.safety_check();
            }
            "avoid_mode" => {
                let sub = self.avoid_submode;
                let ok = AvoidMode::parse(v).is_some_and(|m| {
                    self.reset_modes(m, sub) || self.reset_modes(m, AvoidSubmode::None)
                });
                if !ok {
                    return Err(ParamError::bad(param, v, "unknown avoid mode"));
                }
            }
            "avoid_submode" => {
                let m = self.avoid_mode;
                if !AvoidSubmode::parse(v).is_some_and(|s| self.reset_modes(m, s)) {
                    return Err(ParamError::bad(param, v, "submode not valid for the mode"));
                }
            }
            "no_alert_request" => {
                self.no_alert_request = parse_flag_bool(param, self.no_alert_request, v)?
            }
            "headon_only" => self.headon_only = parse_flag_bool(param, self.headon_only, v)?,
            "contact_type_required" => {
                if v.is_empty() {
                    return Ok(false);
                }
                self.contact_type_required = v.to_ascii_lowercase();
            }
            "verbose" => self.verbose = parse_flag_bool(param, self.verbose, v)?,
            "use_refinery" => self.use_refinery = parse_flag_bool(param, self.use_refinery, v)?,
            "check_plateaus" => {
                self.check_plateaus = parse_flag_bool(param, self.check_plateaus, v)?
            }
            "check_validity" => {
                self.check_validity = parse_flag_bool(param, self.check_validity, v)?
            }
            "pcheck_thresh" => self.pcheck_thresh = non_neg()?,
            "eval_tol" => {
                let d = num()?;
                if !(5.0..=300.0).contains(&d) {
                    return Err(ParamError::bad(param, v, "must be in [5, 300]"));
                }
                self.base.time_on_leg = d;
            }
            "velocity_filter" => match VelocityFilter::parse(v) {
                Some(f) => self.vfilter = Some(f),
                None => return Err(ParamError::bad(param, v, "min_spd=..,max_spd=..,pct=..")),
            },
            "post_status_info_on_idle" => {
                self.post_status_info_on_idle =
                    parse_flag_bool(param, self.post_status_info_on_idle, v)?
            }
            "pts_port_turns_ok" => {
                self.pts_port_turns_ok = parse_flag_bool(param, self.pts_port_turns_ok, v)?
            }
            "pwt_grade" => {
                self.pwt_grade = match v.to_ascii_lowercase().as_str() {
                    "linear" => Grade::Linear,
                    "quadratic" => Grade::Quadratic,
                    "quasi" => Grade::Quasi,
                    _ => return Err(ParamError::bad(param, v, "linear, quadratic or quasi")),
                }
            }
            "can_disable" => {
                self.can_disable = parse_flag_bool(param, self.can_disable, v)?;
                let c = self.can_disable;
                self.core.set_can_disable(c);
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    // ---------------------------------------------------------------------- histories

    fn add_heading(&mut self, h: f64, t: f64) {
        self.cn_headings.push_back((h, t));
        while let Some(&(_, ft)) = self.cn_headings.front() {
            if t - ft < MEMORY_TIME {
                break;
            }
            self.cn_headings.pop_front();
        }
    }

    fn add_rel_bng(&mut self, b: f64, t: f64) {
        self.cn_rel_bngs.push_back((b, t));
        while let Some(&(_, ft)) = self.cn_rel_bngs.front() {
            if t - ft < MEMORY_TIME {
                break;
            }
            self.cn_rel_bngs.pop_front();
        }
    }

    /// Contact turn rate (deg/s) over the heading history, if it spans at least `min_secs`.
    fn heading_rate(&self, min_secs: f64) -> Option<f64> {
        if self.cn_headings.len() <= 1 {
            return None;
        }
        let (front, back) = (self.cn_headings.front()?, self.cn_headings.back()?);
        let total_time = back.1 - front.1;
        if total_time < min_secs {
            return None;
        }
        let mut total = 0.0;
        let mut prev: Option<f64> = None;
        for &(h, _) in &self.cn_headings {
            if let Some(p) = prev {
                let mut d = h - p;
                if d < -180.0 {
                    d += 360.0;
                } else if d > 180.0 {
                    d -= 360.0;
                }
                total += d;
            }
            prev = Some(h);
        }
        Some(total / total_time)
    }

    // ---------------------------------------------------------------------- modes

    fn update_avoid_mode(&mut self, now: f64) {
        let prev_mode = self.avoid_mode;
        let prev_sub = self.avoid_submode;
        let m = |s: &Self, own: AvoidMode| s.avoid_mode.is_open() || s.avoid_mode == own;
        if m(self, AvoidMode::Overtaking) {
            self.check_overtaking();
        }
        if m(self, AvoidMode::HeadOn) {
            self.check_headon();
        }
        if m(self, AvoidMode::StandOnOt) {
            self.check_standon_ot();
        }
        if m(self, AvoidMode::GiveWay) {
            self.check_giveway();
        }
        if m(self, AvoidMode::StandOn) {
            self.check_standon();
        }
        if self.avoid_mode.is_open() {
            self.check_cpa();
        }
        if prev_mode != self.avoid_mode {
            self.avoid_mode_start_time = now;
        }
        if prev_mode != self.avoid_mode || prev_sub != self.avoid_submode {
            self.avoid_submode_start_time = now;
        }
        if !prev_mode.is_standon() && self.avoid_mode.is_standon() {
            if !self.standon_set {
                self.osh_orig_standon = self.base.os.heading;
                self.spd_orig_standon = self.base.os.speed;
                self.standon_set = true;
            }
        } else {
            self.standon_set = false;
        }
        if self.headon_only
            && matches!(
                self.avoid_mode,
                AvoidMode::Overtaking
                    | AvoidMode::GiveWay
                    | AvoidMode::StandOnOt
                    | AvoidMode::StandOn
            )
        {
            self.avoid_mode = AvoidMode::Cpa;
            self.avoid_submode = AvoidSubmode::None;
        }
        self.set_mode_index();
    }

    fn set_mode_index(&mut self) {
        self.avoid_mode_ix = self.avoid_mode.index(self.avoid_submode);
    }

    fn check_overtaking(&mut self) {
        let Some(s) = self.cnos().cloned() else { return };
        let range = self.base.contact_range;
        if range >= self.pwt_outer_dist || s.rate_of_closure < 0.0 {
            self.reset();
            return;
        }
        if self.avoid_mode == AvoidMode::Overtaking {
            if s.cn_os_rel_bng > 337.5 || s.cn_os_rel_bng < 22.5 {
                self.reset_modes(AvoidMode::Cpa, AvoidSubmode::Cpa);
            }
            let thrash = 5.0;
            if self.avoid_submode == AvoidSubmode::Port {
                if s.os_cn_rel_bng > 180.0 && s.os_cn_rel_bng < 360.0 - thrash {
                    self.avoid_submode = AvoidSubmode::Starboard;
                }
            } else if s.os_cn_rel_bng < thrash {
                self.avoid_submode = AvoidSubmode::Port;
            }
            return;
        }
        let (lo, hi) = (180.0 - OVERTAKING_BNG_RANGE, 180.0 + OVERTAKING_BNG_RANGE);
        if s.cn_os_rel_bng < lo || s.cn_os_rel_bng > hi || !s.os_passes_cn {
            self.reset();
            return;
        }
        self.avoid_mode = AvoidMode::Overtaking;
        self.avoid_submode =
            if s.cn_port_of_os { AvoidSubmode::Starboard } else { AvoidSubmode::Port };
    }

    fn headon_debug(&mut self, msg: &str) {
        if self.per_contact() {
            let var = format!("HEADON_DEBUG_{}", self.core.us().to_ascii_uppercase());
            let text = format!("contact={},{msg}", self.base.contact);
            self.core.post_message(&var, text);
        }
    }

    fn check_headon(&mut self) {
        let Some(s) = self.cnos().cloned() else { return };
        let range = self.base.contact_range;
        if self.avoid_mode == AvoidMode::HeadOn {
            if range > self.min_util_cpa_dist && s.rate_of_closure < 0.0 {
                self.headon_debug("release due to opening range");
                self.reset();
            }
            if s.os_aft_of_cn {
                self.headon_debug("release due to os aft of cn");
                self.reset();
            }
            if s.os_star_of_cn && s.cn_star_of_os {
                let os_extra = s.os_cn_rel_bng - HEADON_THRESH;
                let cn_extra = s.cn_os_rel_bng - HEADON_THRESH;
                if os_extra > 5.0 || cn_extra > 5.0 || os_extra + cn_extra > 7.5 {
                    self.reset();
                    self.headon_debug("release due to passing to port");
                }
            }
            return;
        }
        if range >= self.pwt_outer_dist * 2.0 {
            self.reset();
            self.headon_debug("not entered due to range");
            return;
        }
        let (os, cn) = (self.base.os, self.base.cn);
        let os_abs = abs_rel_bearing(os.x, os.y, os.heading, cn.x, cn.y);
        let cn_abs = abs_rel_bearing(cn.x, cn.y, cn.heading, os.x, os.y);
        if os_abs > HEADON_THRESH || cn_abs > HEADON_THRESH {
            self.headon_debug("not entered due to rel bearing");
            self.reset();
            return;
        }
        self.headon_debug("entered head-on mode");
        self.avoid_mode = AvoidMode::HeadOn;
        self.avoid_submode = AvoidSubmode::None;
    }

    fn check_standon_ot(&mut self) {
        let Some(s) = self.cnos().cloned() else { return };
        let range = self.base.contact_range;
        if range >= self.pwt_outer_dist {
            self.reset();
            return;
        }
        if self.avoid_mode == AvoidMode::StandOnOt {
            if self.cn_crossed_os_port_star || s.rate_of_closure < 0.0 {
                self.reset();
                return;
            }
        } else if s.os_cn_rel_bng < 112.5
            || s.os_cn_rel_bng > 247.5
            || !s.cn_passes_os
            || s.os_curr_cpa_dist > self.max_util_cpa_dist
        {
            self.reset();
            return;
        }
        self.avoid_mode = AvoidMode::StandOnOt;
        // The submode is reset just before its guard, so the "keep inextremis" guard never
        // triggers [quirk]: it is recomputed every iteration.
        self.avoid_submode =
            if range <= self.max_util_cpa_dist && s.os_curr_cpa_dist <= self.min_util_cpa_dist {
                AvoidSubmode::InExtremis
            } else if s.cn_port_of_os {
                AvoidSubmode::Port
            } else {
                AvoidSubmode::Starboard
            };
    }

    fn turn_gap(&self) -> f64 {
        let (os, cn) = (self.base.os, self.base.cn);
        let (cx2, cy2) = project_point(cn.heading, 100.0, cn.x, cn.y);
        let ang = angle360(os.heading + 90.0);
        let (ccx, ccy) = project_point(ang, self.turn_radius, os.x, os.y);
        let (px, py) = perp_line_int_pt(cn.x, cn.y, cx2, cy2, ccx, ccy);
        // distCircleToLine: the gap beyond the radius, 0 when the circle meets the line.
        ((px - ccx).hypot(py - ccy) - self.turn_radius).max(0.0)
    }

    fn check_giveway(&mut self) {
        let Some(s) = self.cnos().cloned() else { return };
        let range = self.base.contact_range;
        if range >= self.pwt_outer_dist {
            self.reset();
            return;
        }
        if self.avoid_mode == AvoidMode::GiveWay {
            if range > self.min_util_cpa_dist && s.rate_of_closure < 0.0 {
                self.reset_modes(AvoidMode::Cpa, AvoidSubmode::None);
            }
            if s.os_star_of_cn {
                self.reset_modes(AvoidMode::Cpa, AvoidSubmode::None);
            }
            return;
        }
        if s.cn_os_rel_bng < 247.5 || s.os_cn_rel_bng > 112.5 {
            self.reset();
            return;
        }
        self.avoid_mode = AvoidMode::GiveWay;
        self.avoid_submode = AvoidSubmode::Stern;
        if self.per_contact() {
            let var = format!("XCN_BOW_DIST_{}", self.base.contact.to_ascii_uppercase());
            self.core.post_message(&var, s.os_crosses_cn_bow_dist);
        }
        if s.os_crosses_cn_bow {
            let mut acceptable = (2.0 * self.max_util_cpa_dist + self.min_util_cpa_dist) / 3.0;
            if self.giveway_bow_dist > 0.0 {
                acceptable = self.giveway_bow_dist;
            }
            if s.os_crosses_cn_bow_dist > acceptable {
                self.avoid_submode = AvoidSubmode::Bow;
            }
            let gap = self.turn_gap();
            if gap < acceptable {
                self.avoid_submode = AvoidSubmode::Bow;
            }
            if self.per_contact() {
                let var = format!("XCN_BOW_TURN_GAP_{}", self.base.contact.to_ascii_uppercase());
                self.core.post_message(&var, gap);
            }
        }
        let os = self.base.os;
        if !s.os_crosses_cn_bow_or_stern
            && speed_in_heading(os.heading, os.speed, self.base.cn.heading) > 0.0
        {
            self.avoid_submode = AvoidSubmode::Bow;
        }
    }

    fn check_standon(&mut self) {
        let Some(s) = self.cnos().cloned() else { return };
        let range = self.base.contact_range;
        if range >= self.pwt_outer_dist {
            self.reset();
            return;
        }
        if self.avoid_mode == AvoidMode::StandOn {
            if self.cn_crossed_os_port_star {
                self.reset();
                return;
            }
            if range > self.min_util_cpa_dist && s.rate_of_closure < 0.0 {
                self.reset();
                return;
            }
        }
        // Entry/refresh: failing returns without a reset.
        if s.os_cn_rel_bng < 247.5 || s.cn_os_rel_bng > 112.5 {
            return;
        }
        if !s.cn_crosses_os_bow_or_stern || s.rate_of_closure < 0.0 {
            return;
        }
        self.avoid_mode = AvoidMode::StandOn;
        self.avoid_submode = AvoidSubmode::Unsure;
        // [quirk] the submode was just reset to "unsure": the keep-bow/stern/neither/
        // inextremis guards of the original never trigger.
        let (min_u, max_u) = (self.min_util_cpa_dist, self.max_util_cpa_dist);
        if range <= max_u && s.os_curr_cpa_dist <= min_u {
            self.avoid_submode = AvoidSubmode::InExtremis;
            return;
        }
        if s.os_port_of_cn {
            self.avoid_submode = AvoidSubmode::Neither;
            return;
        }
        let rate = self.heading_rate(4.0);
        let lt = |x: f64| rate.is_some_and(|r| r < x);
        let half = (max_u + min_u) / 2.0;
        let b = s.os_cn_rel_bng;
        let d = s.cn_crosses_os_bow_dist;
        use AvoidSubmode as S;
        self.avoid_submode = if b > 350.0 {
            if d >= min_u {
                if lt(0.0) {
                    S::Bow
                } else {
                    S::UnsureBow
                }
            } else if d > 0.0 {
                if lt(0.0) {
                    S::UnsureBow
                } else {
                    S::Unsure
                }
            } else {
                S::UnsureStern
            }
        } else if b > 315.0 {
            if d >= half {
                if lt(3.0) {
                    S::Bow
                } else {
                    S::UnsureBow
                }
            } else if d >= min_u {
                if lt(0.1) {
                    S::Bow
                } else {
                    S::UnsureBow
                }
            } else if d > 0.0 {
                if lt(0.0) {
                    S::UnsureBow
                } else {
                    S::Unsure
                }
            } else {
                S::Stern
            }
        } else if b >= 270.0 {
            if d >= max_u {
                S::Bow
            } else if d >= half {
                if lt(0.1) {
                    S::Bow
                } else {
                    S::UnsureBow
                }
            } else if d > 0.0 {
                if lt(0.0) {
                    S::UnsureBow
                } else {
                    S::Unsure
                }
            } else {
                S::Stern
            }
        } else if d >= half {
            if lt(0.1) {
                S::UnsureBow
            } else {
                S::Unsure
            }
        } else if d > 0.0 {
            S::Unsure
        } else {
            S::Stern
        };
    }

    fn check_cpa(&mut self) {
        if !self.avoid_mode.is_open() {
            return;
        }
        if self.base.contact_range > self.pwt_outer_dist {
            self.reset();
            return;
        }
        self.avoid_mode = AvoidMode::Cpa;
        self.avoid_submode = AvoidSubmode::None;
    }

    /// Relevance (§4.4) for the current range.
    pub fn compute_relevance(&self) -> f64 {
        let (os, cn) = (self.base.os, self.base.cn);
        let range = (os.x - cn.x).hypot(os.y - cn.y);
        let (outer, inner) = (self.pwt_outer_dist, self.pwt_inner_dist);
        if range >= outer {
            return 0.0;
        }
        if range <= inner {
            return 1.0;
        }
        let d = ((outer - self.base.contact_range) / (outer - inner)).clamp(0.0, 1.0);
        let g = match self.pwt_grade {
            Grade::Linear => d,
            Grade::Quadratic => d * d,
            Grade::Quasi => d.powf(1.5),
        };
        g.clamp(0.0, 1.0)
    }

    // ---------------------------------------------------------------------- functions

    fn reflector(&mut self) -> Result<&mut Reflector, String> {
        let info = self.core.build_info().to_string();
        let stale = !matches!(&self.reflector, Some((s, _)) if *s == info);
        if stale {
            let mut r = Reflector::new(&self.core.domain).map_err(|e| e.to_string())?;
            r.set_params(&info).map_err(|e| e.to_string())?;
            self.reflector = Some((info, r));
        }
        match &mut self.reflector {
            Some((_, r)) => Ok(r),
            None => Err("no reflector".to_string()),
        }
    }

    /// The state hooks' `updatePlatformInfo`. The original repeats the update made moments
    /// before in `onEveryState`; with the same info buffer and ledger in one helm iteration
    /// the result is identical (the archived previous state then equals the current one, which
    /// is what makes `cn_crossed_os_port_star` false), so the second update is skipped: same
    /// state, same flags, half the CPA-engine constructions.
    fn platform_update(&mut self, ctx: &HelmContext<'_>) -> UpdateOutcome {
        if let Some((it, t, outcome)) = self.every_state_update.take() {
            if it == ctx.iteration && t == ctx.now().to_bits() {
                return outcome;
            }
        }
        self.base.update_platform_info(&mut self.core, ctx)
    }

    fn collision_dist(&self) -> f64 {
        if self.base.contact_range <= self.min_util_cpa_dist {
            self.base.contact_range / 2.0
        } else {
            self.min_util_cpa_dist
        }
    }

    /// Build the function of the current mode (without the final weighting). `None` if the
    /// mode has no function or the build failed (a warning or error is posted).
    pub fn build_mode_function(&mut self) -> Option<IvPFunction> {
        // Borrow the engine out of the base for the build (no copy of its caches).
        let engine = self.base.engine.take()?;
        let mut memo = std::mem::take(&mut self.memo);
        let f = self.build_with(&engine, &mut memo);
        self.memo = memo;
        self.base.engine = Some(engine);
        f
    }

    fn build_with(&mut self, engine: &CpaEngine, memo: &mut Vec<Cell<f64>>) -> Option<IvPFunction> {
        let vars = CrsSpd::of(&self.core.domain)?;
        let dom = &self.core.domain;
        let points1 = if dom.size() == 2 { dom.points(1) as usize } else { 0 };
        let cells = if dom.size() == 2 { dom.points(0) as usize * points1 } else { 0 };
        let c = self.collision_dist();
        let a = self.max_util_cpa_dist;
        let tol_leg = self.base.time_on_leg;
        let (osx, osy, osh) = (self.base.os.x, self.base.os.y, self.base.os.heading);
        let mode = self.avoid_mode;
        let sub = self.avoid_submode;
        if mode.is_standon() && sub != AvoidSubmode::InExtremis {
            return self.build_standon();
        }
        // The AOFs query the engine at every course of the domain.
        engine.use_tables();
        let pass_to_stern = sub != AvoidSubmode::Bow;
        let side = match sub {
            AvoidSubmode::Port => PassingSide::Port,
            AvoidSubmode::Starboard => PassingSide::Starboard,
            _ => PassingSide::None,
        };
        let port_ok = self.pts_port_turns_ok;
        let cpa_like = mode.is_cpa_like();
        let on_grid = CpaOnGrid::fits(&self.core.domain, vars.crs);
        let plateaus = if self.use_refinery && cpa_like {
            let cn = self.base.cn;
            let inp = RefineryInput {
                osx,
                osy,
                cnx: cn.x,
                cny: cn.y,
                cnh: cn.heading,
                cnv: cn.speed,
                tol: tol_leg,
                min_util: self.min_util_cpa_dist,
                max_util: self.max_util_cpa_dist,
            };
            RefineryCpa::new(inp, &self.core.domain, engine).map(|r| r.regions())
        } else {
            None
        };
        let refl = match self.reflector() {
            Ok(r) => r,
            Err(e) => {
                self.core.post_error(&format!("OF_Reflector: {e}"));
                return None;
            }
        };
        let res = match mode {
            AvoidMode::HeadOn => {
                let aof = AofR14::new(engine, osx, osy, tol_leg, c, a, vars);
                let tab = Tabled { aof: &aof, tabs: engine.tables(), on_grid };
                build_memo(refl, &tab, points1, cells, memo)
            }
            AvoidMode::Overtaking => {
                let aof = AofR13 { engine, tol: tol_leg, collision: c, all_clear: a, side, vars };
                let tab = Tabled { aof: &aof, tabs: engine.tables(), on_grid };
                build_memo(refl, &tab, points1, cells, memo)
            }
            AvoidMode::GiveWay => {
                let aof = AofR16 {
                    engine,
                    tol: 120.0,
                    collision: c,
                    all_clear: a,
                    osh,
                    pass_to_stern,
                    port_turns_ok: port_ok,
                    vars,
                };
                let tab = Tabled { aof: &aof, tabs: engine.tables(), on_grid };
                build_memo(refl, &tab, points1, cells, memo)
            }
            AvoidMode::Cpa | AvoidMode::StandOn | AvoidMode::StandOnOt => {
                let aof = AofCpa { engine, tol: 120.0, collision: c, all_clear: a, vars };
                let p = refl.params_mut();
                p.clear_plateaus_and_basins();
                let mut bad = None;
                for b in plateaus.iter().flatten() {
                    if let Err(e) = p.add_plateau(&b.lo, &b.hi) {
                        bad = Some(e);
                    }
                }
                let res = match bad {
                    Some(e) => Err(e),
                    None if on_grid => {
                        let grid = CpaOnGrid { aof, table: engine.terms_table() };
                        build_memo(refl, &grid, points1, cells, memo)
                    }
                    None => build_memo(refl, &aof, points1, cells, memo),
                };
                refl.params_mut().clear_plateaus_and_basins();
                res
            }
            _ => return None,
        };
        match res {
            Ok(f) => Some(f),
            Err(e) => {
                self.core.post_error(&format!("Unable to build the {mode} function: {e}"));
                None
            }
        }
    }

    fn build_standon(&mut self) -> Option<IvPFunction> {
        let dom = self.core.domain.clone();
        let med = self.spd_orig_standon;
        let spd = (|| {
            let mut z = ZaicSpd::new(&dom, "speed")?;
            z.set_med_speed(med)?;
            z.set_low_speed(0.1)?;
            z.set_hgh_speed(med + 0.4)?;
            z.set_low_speed_util(50.0)?;
            z.set_hgh_speed_util(50.0)?;
            z.extract()
        })();
        let summit = self.osh_orig_standon;
        let crs = (|| {
            let mut z = ZaicHdg::new(&dom, "course")?;
            z.set_summit(summit)?;
            z.set_low_delta(20.0)?;
            z.set_high_delta(20.0)?;
            z.set_low_delta_util(25.0)?;
            z.set_high_delta_util(25.0)?;
            z.extract()
        })();
        let (crs, spd) = match (crs, spd) {
            (Ok(c), Ok(s)) => (c, s),
            (Err(e), _) => {
                self.core.post_warning(&format!("Failure on the CRS ZAIC: {e}"));
                return None;
            }
            (_, Err(e)) => {
                self.core.post_warning(&format!("Failure on the SPD ZAIC: {e}"));
                return None;
            }
        };
        match couple(crs, spd, 0.5, 0.5) {
            Ok(f) => Some(f),
            Err(e) => {
                self.core.post_warning(&format!("Failure on the CRS_SPD COUPLER: {e}"));
                None
            }
        }
    }

    fn post_status_info(&mut self) {
        if !self.per_contact() {
            return;
        }
        let Some(s) = self.cnos().cloned() else { return };
        let mut full = self.avoid_mode.to_string();
        if self.avoid_submode != AvoidSubmode::None {
            full.push(':');
            full.push_str(self.avoid_submode.as_str());
        }
        let suffix = format!("_{}", self.base.contact.to_ascii_uppercase());
        let b = |v: bool| if v { 1.0 } else { 0.0 };
        let core = &mut self.core;
        core.post_message(&format!("CN_FORE_OF_OS{suffix}"), b(s.cn_fore_of_os));
        // [quirk] the original's variable name has a doubled underscore.
        core.post_message(&format!("CN_PORT_OF_OS_{suffix}"), b(s.cn_port_of_os));
        core.post_message(
            &format!("CN_CROSSED_OS_PORT_STAR{suffix}"),
            b(self.cn_crossed_os_port_star),
        );
        core.post_message(&format!("AVDCOL_RANGE{suffix}"), self.base.contact_range);
        core.post_message(&format!("COLREGS_AVOID_MODE{suffix}"), full);
        core.post_message(
            &format!("COLREGS_SUMMARY{suffix}"),
            format!("mode={}:{}", self.avoid_mode, self.avoid_submode),
        );
        core.post_repeatable(&format!("COLREGS_AVOID_IX{suffix}"), f64::from(self.avoid_mode_ix));
        core.post_repeatable(&format!("COLREGS_AVOID_PWT{suffix}"), self.actual_pwt);
        core.post_message(&format!("COLREGS_CONTACT_HDG{suffix}"), self.base.cn.heading);
    }

    fn complete_range(&self) -> bool {
        self.base.contact_range >= self.completed_dist * 1.1
    }
}

impl Behavior for AvdColregsV22 {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        // IvPContactBehavior::setParam first, then the subclass (as the original).
        if self.base.set_param(&mut self.core, param, value)? {
            return Ok(true);
        }
        self.set_colregs_param(param, value)
    }

    fn check_config(&self) -> Result<(), crate::behavior::ConfigError> {
        if !self.domain_ok {
            return Err(crate::behavior::ConfigError::NeedsCourseSpeed {
                kind: "BHV_AvdColregsV22",
                domain: "a domain",
            });
        }
        Ok(())
    }

    fn on_helm_start(&mut self, _ctx: &HelmContext<'_>) {
        if self.no_alert_request || self.core.update_var().is_empty() || self.core.is_spawned() {
            return;
        }
        let mut req = format!(
            "id={}, on_flag={}=name=$[VNAME] # contact=$[VNAME],alert_range={}, cpa_range={}",
            self.core.name(),
            self.core.update_var(),
            crate::node_record::double_to_string_x(self.pwt_outer_dist, 1),
            crate::node_record::double_to_string_x(self.completed_dist, 1),
        );
        req.push_str(&self.base.filter_summary());
        self.core.post_message("BCM_ALERT_REQUEST", req);
    }

    fn on_every_state(&mut self, ctx: &HelmContext<'_>, state: crate::behavior::BehaviorState) {
        // IvPContactBehavior::onEveryState updates the platform info on every iteration, in
        // every state, before the state hooks (which update it again). [quirk] reproduced:
        // onRunState reads `cn_port_of_os` as its "previous" value *after* this update, so
        // `cn_crossed_os_port_star` only fires if the contact moved between the two updates
        // of one iteration, i.e. practically never (verified: the stand-on golden trace keeps
        // standon#[inextremis] after the contact crossed ahead of ownship).
        let outcome = self.platform_update(ctx);
        self.every_state_update = Some((ctx.iteration, ctx.now().to_bits(), outcome));
        if state != crate::behavior::BehaviorState::Running
            || self.base.cnflags.is_empty()
            || self.base.state.is_none()
        {
            return;
        }
        for f in self.base.triggered_flags() {
            let v = self.expand_macros(f.value.clone());
            let v = self.core.expand_macros(ctx.info, &v);
            if is_number(&v) {
                self.core.post_message(&f.var, parse_number(&v).unwrap_or(0.0));
            } else {
                self.core.post_message(&f.var, v);
            }
        }
    }

    fn on_idle_state(&mut self, ctx: &HelmContext<'_>) {
        if !self.platform_update(ctx).ok() {
            return;
        }
        if self.post_status_info_on_idle {
            self.post_status_info();
        }
        if !self.base.filter_check_holds() || self.complete_range() {
            self.core.set_complete();
        }
    }

    fn on_disabled_state(&mut self, _ctx: &HelmContext<'_>) {
        if !self.base.filter_check_holds() || self.complete_range() {
            self.core.set_complete();
        }
    }

    fn on_complete_state(&mut self, _ctx: &HelmContext<'_>) {
        self.avoid_mode = AvoidMode::Complete;
        self.set_mode_index();
        self.post_status_info();
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        self.iterations += 1;
        let prev_cn_port = self.cnos().is_some_and(|s| s.cn_port_of_os);
        let outcome = self.platform_update(ctx);
        if outcome != UpdateOutcome::Updated {
            return None;
        }
        let cn_port = self.cnos().is_some_and(|s| s.cn_port_of_os);
        self.cn_crossed_os_port_star = self.iterations > 1 && cn_port != prev_cn_port;
        if !self.base.filter_check_holds() || self.complete_range() {
            self.core.set_complete();
            return None;
        }
        let now = ctx.now();
        let (os, cn) = (self.base.os, self.base.cn);
        self.add_heading(cn.heading, now);
        self.add_rel_bng(rel_bearing(os.x, os.y, os.heading, cn.x, cn.y), now);
        self.update_avoid_mode(now);
        let relevance = self.compute_relevance();
        self.relevance = relevance;
        let upper = self.base.contact.to_ascii_uppercase();
        if self.per_contact() {
            self.core.post_message(&format!("COL22_RELEVANCE_{upper}"), relevance);
        }
        let held = (self.min_util_cpa_dist, self.max_util_cpa_dist);
        if let Some(f) = self.vfilter {
            let pct = f.filter_pct(os.speed, cn.speed);
            self.min_util_cpa_dist *= pct;
            self.max_util_cpa_dist *= pct;
        }
        let mut ipf = None;
        if relevance > 0.0 {
            if self.skip_zero_weight_build() {
                // The helm would drop the function (pwt <= 0); its build cannot fail or
                // produce a NaN (zero_weight.rs), so only the weight it would carry remains.
                self.actual_pwt = relevance * self.core.pwt();
            } else {
                ipf = self.build_mode_function();
            }
        }
        if self.per_contact() {
            let m = self.avoid_mode.as_str();
            self.core.post_message(&format!("COL22_AVOID_MODE_{upper}"), m);
        }
        (self.min_util_cpa_dist, self.max_util_cpa_dist) = held;
        if let Some(f) = ipf.as_mut() {
            self.actual_pwt = relevance * self.core.pwt();
            f.normalize(0.0, 100.0);
            f.set_pwt(self.actual_pwt);
        }
        self.post_status_info();
        ipf
    }

    fn is_contact_behavior(&self) -> bool {
        true
    }

    fn is_constraint(&self) -> bool {
        true
    }

    fn expand_macros(&mut self, text: String) -> String {
        let mut s = self.base.expand_macros(text);
        if !s.contains("$[") {
            return s;
        }
        let full = format!("{}:{}", self.avoid_mode, self.avoid_submode);
        for (k, v) in [
            ("AVD_MODE", self.avoid_mode.to_string()),
            ("AVD_SMODE", self.avoid_submode.to_string()),
            ("APWT", compact(self.actual_pwt, 3)),
            ("MODE_ID", self.avoid_mode_ix.to_string()),
            ("FULL_MODE", full),
        ] {
            let pat = format!("$[{k}]");
            if s.contains(&pat) {
                s = s.replace(&pat, &v);
            }
        }
        s
    }
}

/// Which end of a (low, high) parameter pair a value sets.
enum PairEnd {
    Low(f64),
    High(f64),
}
use PairEnd::{High, Low};

/// MOOS-IvP's `setMinPartOfPairOnString` / `setMaxPartOfPairOnString`: a low end above the
/// high end raises it, a high end below the low end lowers it.
fn set_pair(low: &mut f64, high: &mut f64, end: PairEnd) {
    match end {
        Low(v) => {
            *low = v;
            *high = high.max(v);
        }
        High(v) => {
            *high = v;
            *low = low.min(v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivp_functions::builders::Aof;
    use ivp_functions::IvPDomain;

    fn bhv() -> AvdColregsV22 {
        let dom = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").expect("domain");
        AvdColregsV22::new(BehaviorCore::new(KIND, dom))
    }

    #[test]
    fn mission_parameter_coupling() {
        let mut b = bhv();
        for (p, v) in [
            ("pwt_outer_dist", "20"),
            ("pwt_inner_dist", "10"),
            ("completed_dist", "30"),
            ("min_util_cpa_dist", "10"),
            ("max_util_cpa_dist", "13"),
        ] {
            assert_eq!(b.set_param(p, v), Ok(true), "{p}");
        }
        assert_eq!(b.distances(), (10.0, 20.0, 30.0, 10.0, 13.0));
        let mut b = bhv();
        assert_eq!(b.set_param("pwt_inner_dist", "150"), Ok(true));
        assert_eq!(b.distances().1, 150.0);
        assert_eq!(b.set_param("completed_dist", "50"), Ok(true));
        assert_eq!(b.distances(), (50.0, 50.0, 50.0, 10.0, 75.0));
        assert!(b.set_param("pwt_grade", "cubic").is_err());
        assert!(b.set_param("eval_tol", "400").is_err());
        assert!(b.set_param("completed_dist", "-3").is_err());
        // setMin/MaxPartOfPairOnString refuse negatives (negok defaults to false).
        for p in ["pwt_inner_dist", "pwt_outer_dist", "min_util_cpa_dist", "max_util_cpa_dist"] {
            assert!(b.set_param(p, "-1").is_err(), "{p}");
            assert!(b.set_param(p, "abc").is_err(), "{p}");
        }
        assert_eq!(b.distances(), (50.0, 50.0, 50.0, 10.0, 75.0));
        assert_eq!(b.set_param("max_util_cpa_dist", "4"), Ok(true));
        assert_eq!((b.distances().3, b.distances().4), (4.0, 4.0));
        assert_eq!(b.set_param("bogus", "1"), Ok(false));
    }

    #[test]
    fn metric_examples() {
        assert_eq!(cpa_metric(11.5, 10.0, 13.0), 62.5);
        assert_eq!(cpa_metric(9.99, 10.0, 13.0), 0.0);
        assert_eq!(cpa_metric(13.01, 10.0, 13.0), 100.0);
        assert_eq!(cpa_metric(10.0, 10.0, 10.0), 0.0);
    }

    /// The grid-indexed AOFs ([`CpaOnGrid`], [`Tabled`] with `on_grid`) give their
    /// reference's bits at every point of course and speed lines, for every AOF, in
    /// geometries all around, also with the course second in the domain; through `eval` and
    /// through the reflector's `eval2`.
    #[test]
    fn grid_aofs_match_eval() {
        let speeds: Vec<f64> = (0..31).map(|j| f64::from(j) * 0.1).collect();
        let idx: Vec<i32> = (0..31).collect();
        // Course lines (grid index j at native j, as course:0:359:360) and speed lines.
        let courses: Vec<f64> = (0..31).map(f64::from).collect();
        // `aof`'s eval against `reference`'s eval.
        let check2 = |aof: &dyn Aof, reference: &dyn Aof, vars: CrsSpd, what: &str| {
            for c in (0..360).step_by(7) {
                let crs = f64::from(c);
                let (mut ix, mut nat) = ([0i32; 2], [0.0f64; 2]);
                (ix[vars.crs], nat[vars.crs]) = (c, crs);
                for d in 0..2 {
                    let line = if d == vars.crs { &courses } else { &speeds };
                    for k in 0..line.len() {
                        let (mut pi, mut pn) = (ix, nat);
                        (pi[d], pn[d]) = (idx[k], line[k]);
                        let want = reference.eval(&pi, &pn);
                        let got = aof.eval(&pi, &pn);
                        assert_eq!(got.to_bits(), want.to_bits(), "{what} crs {c} dim {d} k {k}");
                        // The reflector's two-variable entry point: the same bits.
                        let got2 = aof.eval2(pi[0], pi[1], pn[0], pn[1]);
                        assert_eq!(got2.to_bits(), want.to_bits(), "{what} eval2 crs {c} k {k}");
                    }
                }
            }
        };
        let check = |aof: &dyn Aof, vars: CrsSpd, what: &str| check2(aof, aof, vars, what);
        for k in 0..24 {
            let kf = f64::from(k);
            let ang = (kf * 41.0).to_radians();
            let (cnx, cny) = (25.0 * ang.sin(), 25.0 * ang.cos());
            let e = CpaEngine::new(cnx, cny, (kf * 67.0) % 360.0, f64::from(k % 4) * 0.6, 0.0, 0.0);
            e.use_tables();
            for vars in [CrsSpd { crs: 0, spd: 1 }, CrsSpd { crs: 1, spd: 0 }] {
                // All-clear beyond the range: few values saturate at 100.
                let (c, a) = (8.0, 40.0);
                let cpa = AofCpa { engine: &e, tol: 120.0, collision: c, all_clear: a, vars };
                check(&cpa, vars, "cpa");
                // Course grid index j has native value j (course:0:359:360).
                let grid = CpaOnGrid { aof: cpa, table: e.terms_table() };
                check2(&grid, &cpa, vars, "cpa grid");
                let r14 = AofR14::new(&e, 0.0, 0.0, 60.0, c, a, vars);
                let (plain, grid) = (
                    Tabled { aof: &r14, tabs: e.tables(), on_grid: false },
                    Tabled { aof: &r14, tabs: e.tables(), on_grid: true },
                );
                check(&plain, vars, "r14");
                check2(&grid, &plain, vars, "r14 grid");
                for side in [PassingSide::Port, PassingSide::Starboard, PassingSide::None] {
                    let tol = 60.0;
                    let r13 = AofR13 { engine: &e, tol, collision: c, all_clear: a, side, vars };
                    let (plain, grid) = (
                        Tabled { aof: &r13, tabs: e.tables(), on_grid: false },
                        Tabled { aof: &r13, tabs: e.tables(), on_grid: true },
                    );
                    check(&plain, vars, "r13");
                    check2(&grid, &plain, vars, "r13 grid");
                }
                for (pass_to_stern, port_turns_ok) in [(true, true), (true, false), (false, true)] {
                    let r16 = AofR16 {
                        engine: &e,
                        tol: 120.0,
                        collision: c,
                        all_clear: a,
                        osh: kf * 13.0,
                        pass_to_stern,
                        port_turns_ok,
                        vars,
                    };
                    let (plain, grid) = (
                        Tabled { aof: &r16, tabs: e.tables(), on_grid: false },
                        Tabled { aof: &r16, tabs: e.tables(), on_grid: true },
                    );
                    check(&plain, vars, "r16");
                    check2(&grid, &plain, vars, "r16 grid");
                }
            }
        }
    }

    #[test]
    fn velocity_filter_quirk() {
        let f = VelocityFilter::parse("min_spd=0.5,max_spd=1.5,pct=50").expect("valid");
        assert_eq!(f.filter_pct(1.0, 0.2), 0.75);
        assert_eq!(f.filter_pct(2.0, 0.0), 100.0);
        assert_eq!(f.filter_pct(0.1, 0.1), 50.0);
        assert!(VelocityFilter::parse("min_spd=2,max_spd=1,pct=5").is_none());
    }
}
