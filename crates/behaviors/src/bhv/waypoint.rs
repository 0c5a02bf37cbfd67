//! BHV_Waypoint: traverse a list of points (behaviors.md §8).
//!
//! Arrival logic is the [`WaypointEngine`] (capture radius, slip radius, capture line, repeat,
//! order). Each run iteration: ownship from the buffer (`NAV_X`, `NAV_Y`, `NAV_HEADING`
//! required, `NAV_SPEED` only warned about), odometry, advance the engine, post
//! `WPT_STAT`/`WPT_INDEX`/`CYCLE_INDEX`/`WPT_ODO` (with `post_suffix`), wpt/cycle flags, and
//! build the objective toward the steering point (the next point, or with `lead` a point on
//! the track line):
//! * `ipf_type = zaic` (default): speed ZAIC_PEAK (summit = speed, peak width speed/2, base
//!   width 1.6, delta 20, 0..100); course ZAIC_PEAK with wrap and two **summed** components
//!   (bearing: 0/180/50, 0..100; current heading: 30/180/5, 0..20); OF_Coupler with
//!   `crs_spd_zaic_ratio` % (default 50/50), normalized, pwt = `pwt`;
//! * `zaic_spd`: ZAIC_SPD(speed, 0.1, speed + 0.4, 70, 20) for the speed part;
//! * `roc` / `rate_of_closure`: AOF_Waypoint (0.8 rate-of-closure + 0.2 rate-of-detour
//!   scores) through the OF_Reflector with 600 uniform + 500 smart pieces.
//!
//! On completion the endflags are posted (`setComplete`); a perpetual behavior restarts its
//! traversal. `points=` (or `polygon=`, `point=`, `xpoints=`) through `updates` replaces the
//! route at run time, as the adversaries' random-point driver uses it.
//!
//! Flag macros: `wptflag` values expand `$[X]`/`$[Y]` (the point just reached), `$[NX]`/`$[NY]`
//! (the next point), `$[PX]`/`$[PY]` (the previous point) and the common macros; cycle flags
//! expand the common macros. Both are posted as repeatable.
//!
//! Deviations (also at the code): `VIEW_POINT` / `VIEW_SEGLIST` specs carry coordinates, label
//! and `active` only (viewer hints are stored, not rendered); only vertex-list specs
//! (`x,y:...`, `pts={...}`) are read, the MOOS polygon generator formats (`format=radial`,
//! `ellipse`, ...) are refused with a parameter error.

use ivp_functions::builders::{couple, AofNative, Reflector, ZaicPeak, ZaicSpd};
use ivp_functions::IvPFunction;

use super::opregion::{expand_list, parse_flag};
use crate::behavior::{
    parse_condition, parse_f64, parse_flag_bool, Behavior, BehaviorCore, ConditionRef, Flag,
    HelmContext, ParamError,
};
use crate::geom::{
    angle180, angle360, deg_to_rad, dist_point_to_point, perp_seg_int_pt, project_point, rel_ang,
};
use crate::info_buffer::InfoBuffer;
use crate::registry::Registry;
use crate::util::{compact, parse_number};
use crate::waypoint_engine::{WaypointEngine, WaypointStatus};
use mission_files::logic::VarLookup;

/// The `.bhv` type name.
pub const KIND: &str = "BHV_Waypoint";

/// Register BHV_Waypoint in `reg`.
pub fn register(reg: &mut Registry) {
    reg.register(KIND, |core| Box::new(Waypoint::new(core)));
}

/// C `atof` on a MOOS number (non-numbers read as 0).
fn atof(v: &str) -> f64 {
    parse_number(v).unwrap_or(0.0)
}

/// Why [`parse_points`] or [`parse_point`] refused a spec (the reason of the parameter's
/// [`ParamError::BadValue`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PointError {
    /// A vertex of a list that is not two numbers.
    #[error("vertex '{0}' is not of the form x,y")]
    BadVertex(String),
    /// A list without any vertex.
    #[error("no vertices")]
    NoVertices,
    /// A `x=..,y=..` point without both numbers.
    #[error("point '{0}' needs x= and y=")]
    NeedsXY(String),
    /// A point that is not two numbers.
    #[error("point '{0}' is not x,y")]
    NotXY(String),
}

/// Parse a seglist / polygon spec: `x,y:x,y:...`, `pts={x,y:...}` (other `key=value` fields
/// such as `label=` are ignored). A single `x,y` is a one-point list. `Err` for a malformed
/// vertex or no vertex at all.
pub fn parse_points(spec: &str) -> Result<Vec<(f64, f64)>, PointError> {
    let s = spec.trim();
    let body = match s.find("pts={") {
        Some(i) => s[i + 5..].split('}').next().unwrap_or(""),
        None => s,
    };
    let mut pts = Vec::new();
    for v in body.split(':').map(str::trim).filter(|v| !v.is_empty()) {
        let mut it = v.split(',').map(|t| parse_number(t.trim()));
        match (it.next(), it.next()) {
            (Some(Some(x)), Some(Some(y))) => pts.push((x, y)),
            _ => return Err(PointError::BadVertex(v.to_string())),
        }
    }
    if pts.is_empty() {
        return Err(PointError::NoVertices);
    }
    Ok(pts)
}

/// Parse a point: `x,y`, `x=..,y=..` (other fields ignored).
pub fn parse_point(spec: &str) -> Result<(f64, f64), PointError> {
    let s = spec.trim();
    if s.contains('=') {
        let mut x = None;
        let mut y = None;
        for part in s.split(',') {
            let (k, v) = part.split_once('=').unwrap_or((part, ""));
            match k.trim().to_ascii_lowercase().as_str() {
                "x" => x = parse_number(v.trim()),
                "y" => y = parse_number(v.trim()),
                _ => {}
            }
        }
        return match (x, y) {
            (Some(x), Some(y)) => Ok((x, y)),
            _ => Err(PointError::NeedsXY(s.to_string())),
        };
    }
    let (a, b) = s.split_once(',').ok_or_else(|| PointError::NotXY(s.to_string()))?;
    match (parse_number(a.trim()), parse_number(b.trim())) {
        (Some(x), Some(y)) => Ok((x, y)),
        _ => Err(PointError::NotXY(s.to_string())),
    }
}

/// Nearest-neighbour tour from `(x, y)` through every point (`greedyPath`; first on ties).
pub fn greedy_path(points: &[(f64, f64)], x: f64, y: f64) -> Vec<(f64, f64)> {
    let mut rest: Vec<(f64, f64)> = points.to_vec();
    let mut out = Vec::with_capacity(rest.len());
    let (mut cx, mut cy) = (x, y);
    while !rest.is_empty() {
        let mut best = 0;
        let mut bd = f64::INFINITY;
        for (i, &(px, py)) in rest.iter().enumerate() {
            let d = dist_point_to_point(cx, cy, px, py);
            if d < bd {
                bd = d;
                best = i;
            }
        }
        let p = rest.remove(best);
        (cx, cy) = p;
        out.push(p);
    }
    out
}

/// Printf `%.0f` as C prints it (`inf`, `nan`).
fn c_fixed0(v: f64) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{v:.0}")
    }
}

/// The objective of BHV_Waypoint toward `(ptx, pty)` from `(osx, osy)` with heading `osh`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaypointObjective {
    /// Speed summit (m/s).
    pub speed: f64,
    /// Speed used by `zaic_spd` (the original uses the cruise speed, not the alternate one).
    pub zaic_spd_speed: f64,
    /// Course weight (%), speed weight = 100 − it.
    pub course_pct: f64,
}

/// Build the `zaic` / `zaic_spd` objective (behaviors.md §8.3) over `domain`.
pub fn zaic_objective(
    domain: &ivp_functions::IvPDomain,
    obj: WaypointObjective,
    zaic_spd: bool,
    bearing: f64,
    osh: f64,
) -> Result<IvPFunction, ivp_functions::builders::BuildError> {
    let spd = if zaic_spd {
        let mut z = ZaicSpd::new(domain, "speed")?;
        let s = obj.zaic_spd_speed;
        z.set_params(s, 0.1, s + 0.4, 70.0, 20.0, 0.0, 0.0, 100.0)?;
        z.extract()?
    } else {
        let mut z = ZaicPeak::new(domain, "speed")?;
        z.set_params(obj.speed, obj.speed / 2.0, 1.6, 20.0, 0.0, 100.0, 0)?;
        z.extract()?
    };
    let mut c = ZaicPeak::new(domain, "course")?;
    c.set_value_wrap(true);
    c.set_params(bearing, 0.0, 180.0, 50.0, 0.0, 100.0, 0)?;
    let ix = c.add_component();
    c.set_params(osh, 30.0, 180.0, 5.0, 0.0, 20.0, ix)?;
    let crs = c.extract_with(false)?;
    couple(crs, spd, obj.course_pct, 100.0 - obj.course_pct)
}

/// AOF_Waypoint (`roc`): 0.8 × rate-of-closure score + 0.2 × rate-of-detour score.
pub fn aof_waypoint(
    eval_crs: f64,
    eval_spd: f64,
    angle_to_wpt: f64,
    desired: f64,
    max_spd: f64,
) -> f64 {
    let angle_diff = angle360(eval_crs - angle_to_wpt);
    let roc = deg_to_rad(angle_diff).cos() * eval_spd;
    let roc_range = 2.0 * max_spd;
    let mut roc_diff = desired - roc;
    if roc_diff < 0.0 {
        roc_diff *= -0.5;
    }
    if roc_diff > roc_range {
        roc_diff = roc_range;
    }
    let score_roc = (1.0 - roc_diff / roc_range) * 100.0;
    let a180 = angle180(angle_diff).abs();
    let rod = a180 * eval_spd.max(0.0);
    let score_rod = (1.0 - rod / (max_spd * 180.0)) * 100.0;
    0.8 * score_roc + 0.2 * score_rod
}

/// BHV_Waypoint.
pub struct Waypoint {
    core: BehaviorCore,
    engine: WaypointEngine,
    reverse: bool,
    cruise_speed: f64,
    cruise_speed_alt: f64,
    use_alt_speed: bool,
    lead_distance: f64,
    lead_damper: f64,
    lead_to_start: bool,
    lead_conditions: Vec<ConditionRef>,
    efficiency_measure: String,
    ipf_type: String,
    var_report: String,
    var_index: String,
    var_cyindex: String,
    var_suffix: String,
    var_dist_to_prev: String,
    var_dist_to_next: String,
    cycle_flags: Vec<Flag>,
    wpt_flags: Vec<Flag>,
    wptflag_on_start: bool,
    reset_on_idle: bool,
    course_pct: f64,
    greedy_tour_pending: bool,
    hints: Vec<String>,
    // state
    prevpt: Option<(f64, f64)>,
    nextpt: (f64, f64),
    trackpt: (f64, f64),
    markpt: Option<(f64, f64)>,
    started: bool,
    odo_set_flag: bool,
    odo_leg_disq: bool,
    odo_setx: f64,
    odo_sety: f64,
    odo_settime: f64,
    odo_virgin: bool,
    osx_prev: f64,
    osy_prev: f64,
    dist_leg_odo: f64,
    dist_total_odo: f64,
    dist_total_linear: f64,
    time_total_odo: f64,
    time_total_linear: f64,
    last_status: Option<WaypointStatus>,
    prev_cycle_index: u32,
    prev_waypt_index: Option<usize>,
}

impl Waypoint {
    /// A behavior around `core` with the original defaults (name `bhv_waypoint`).
    pub fn new(mut core: BehaviorCore) -> Self {
        let _ = core.set_name("bhv_waypoint");
        core.narrow_to_course_speed();
        core.add_info_vars("NAV_X, NAV_Y, NAV_SPEED, NAV_HEADING", false);
        Waypoint {
            core,
            engine: WaypointEngine::new(),
            reverse: false,
            cruise_speed: 0.0,
            cruise_speed_alt: -1.0,
            use_alt_speed: false,
            lead_distance: -1.0,
            lead_damper: -1.0,
            lead_to_start: false,
            lead_conditions: Vec::new(),
            efficiency_measure: "off".to_string(),
            ipf_type: "zaic".to_string(),
            var_report: "WPT_STAT".to_string(),
            var_index: "WPT_INDEX".to_string(),
            var_cyindex: "CYCLE_INDEX".to_string(),
            var_suffix: String::new(),
            var_dist_to_prev: String::new(),
            var_dist_to_next: String::new(),
            cycle_flags: Vec::new(),
            wpt_flags: Vec::new(),
            wptflag_on_start: false,
            reset_on_idle: false,
            course_pct: 50.0,
            greedy_tour_pending: false,
            hints: Vec::new(),
            prevpt: None,
            nextpt: (0.0, 0.0),
            trackpt: (0.0, 0.0),
            markpt: None,
            started: false,
            odo_set_flag: false,
            odo_leg_disq: false,
            odo_setx: 0.0,
            odo_sety: 0.0,
            odo_settime: 0.0,
            odo_virgin: true,
            osx_prev: 0.0,
            osy_prev: 0.0,
            dist_leg_odo: 0.0,
            dist_total_odo: 0.0,
            dist_total_linear: 0.0,
            time_total_odo: 0.0,
            time_total_linear: 0.0,
            last_status: None,
            prev_cycle_index: 0,
            prev_waypt_index: None,
        }
    }

    /// The waypoint engine (points in traversal order, index, hits, cycles).
    pub fn engine(&self) -> &WaypointEngine {
        &self.engine
    }
    /// The current steering point.
    pub fn trackpt(&self) -> (f64, f64) {
        self.trackpt
    }
    /// The engine's answer on the last run iteration.
    pub fn last_status(&self) -> Option<WaypointStatus> {
        self.last_status
    }
    /// Cruise speed (m/s).
    pub fn speed(&self) -> f64 {
        self.cruise_speed
    }

    fn speed_high(&self) -> f64 {
        self.core.domain.index_of("speed").map(|i| self.core.domain.high(i)).unwrap_or(0.0)
    }

    fn set_route(&mut self, pts: &[(f64, f64)]) {
        self.engine.set_points(pts);
        self.markpt = None;
    }

    fn var_name(&self, base: &str) -> String {
        format!("{base}{}", self.var_suffix)
    }

    /// `updateInfoIn`: false (error posted) without position or heading.
    fn update_info_in(&mut self, info: &InfoBuffer) -> bool {
        let x = self.core.buffer_double(info, "NAV_X");
        let y = self.core.buffer_double(info, "NAV_Y");
        let h = self.core.buffer_double(info, "NAV_HEADING");
        let v = self.core.buffer_double(info, "NAV_SPEED");
        let (Some(x), Some(y)) = (x, y) else {
            self.core.post_error("No ownship X/Y info in info_buffer.");
            return false;
        };
        let Some(h) = h else {
            self.core.post_error("No ownship heading info in info_buffer.");
            return false;
        };
        self.core.osx = x;
        self.core.osy = y;
        self.core.osh = h;
        if self.greedy_tour_pending {
            self.greedy_tour_pending = false;
            let tour = greedy_path(self.engine.points(), x, y);
            self.set_route(&tour);
        }
        // A missing NAV_SPEED reads as 0 (the buffer query's default), with a warning.
        self.core.osv = v.unwrap_or(0.0);
        if v.is_none() {
            self.core.post_warning("No ownship speed info in info_buffer");
        }
        true
    }

    fn update_odo_distance(&mut self) {
        let (x, y) = (self.core.osx, self.core.osy);
        if !self.odo_virgin {
            self.dist_leg_odo += dist_point_to_point(x, y, self.osx_prev, self.osy_prev);
        } else {
            self.odo_virgin = false;
        }
        self.osx_prev = x;
        self.osy_prev = y;
    }

    fn mark_odo_leg(&mut self, now: f64) {
        if self.efficiency_measure == "off" {
            return;
        }
        let (x, y) = (self.core.osx, self.core.osy);
        if !self.odo_set_flag || self.odo_leg_disq {
            self.odo_setx = x;
            self.odo_sety = y;
            self.odo_settime = now;
            self.odo_set_flag = true;
            self.dist_leg_odo = 0.0;
            self.odo_leg_disq = false;
            return;
        }
        let dist_leg_linear = dist_point_to_point(x, y, self.odo_setx, self.odo_sety);
        self.dist_total_linear += dist_leg_linear;
        let mut time_leg_linear = 0.0;
        if self.cruise_speed > 0.0 {
            time_leg_linear = dist_leg_linear / self.cruise_speed;
            self.time_total_linear += time_leg_linear;
        }
        let dist_leg_odo = self.dist_leg_odo;
        self.dist_total_odo += dist_leg_odo;
        let time_leg_odo = now - self.odo_settime;
        self.time_total_odo += time_leg_odo;
        let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
        let leg_eff = ratio(dist_leg_linear, dist_leg_odo);
        let leg_time_eff = ratio(time_leg_linear, time_leg_odo);
        let tot_eff = ratio(self.dist_total_linear, self.dist_total_odo);
        let tot_time_eff = ratio(self.time_total_linear, self.time_total_odo);
        let summary = |us: &str,
                       name: &str,
                       ld: f64,
                       od: f64,
                       e: f64,
                       lt: f64,
                       ot: f64,
                       et: f64| {
            format!(
                "vname={us}, bhv_name={name}, linear_dist={}, odo_dist={}, efficiency_dist={}, linear_time={}, odo_time={}, efficiency_time={}",
                compact(ld, 1), compact(od, 1), compact(e, 3), compact(lt, 1), compact(ot, 1), compact(et, 3)
            )
        };
        let us = self.core.us().to_string();
        let name = self.core.name().to_string();
        let leg = summary(
            &us,
            &name,
            dist_leg_linear,
            dist_leg_odo,
            leg_eff,
            time_leg_linear,
            time_leg_odo,
            leg_time_eff,
        );
        let all = summary(
            &us,
            &name,
            self.dist_total_linear,
            self.dist_total_odo,
            tot_eff,
            self.time_total_linear,
            self.time_total_odo,
            tot_time_eff,
        );
        let v = self.var_name("WPT_EFF_SUMM_LEG");
        self.core.post_message(&v, leg);
        let v = self.var_name("WPT_EFF_SUMM_ALL");
        self.core.post_message(&v, all);
        for (base, val) in [
            ("WPT_EFF_DIST_ALL", tot_eff),
            ("WPT_EFF_TIME_ALL", tot_time_eff),
            ("WPT_EFF_DIST_LEG", leg_eff),
            ("WPT_EFF_TIME_LEG", leg_time_eff),
        ] {
            let v = self.var_name(base);
            self.core.post_message(&v, val);
        }
        self.odo_setx = x;
        self.odo_sety = y;
        self.odo_settime = now;
        self.dist_leg_odo = 0.0;
    }

    fn post_cycle_flags(&mut self, info: &InfoBuffer) {
        let flags = self.cycle_flags.clone();
        super::opregion::post_flag_list(&mut self.core, info, &flags, true, &[]);
    }

    fn post_wpt_flags(&mut self, info: &InfoBuffer, x: f64, y: f64) {
        if self.wpt_flags.is_empty() {
            return;
        }
        let (px, py) = self.prevpt.unwrap_or((x, y));
        let macros = [
            ("X", compact(x, 2)),
            ("Y", compact(y, 2)),
            ("NX", compact(self.nextpt.0, 2)),
            ("NY", compact(self.nextpt.1, 2)),
            ("PX", compact(px, 2)),
            ("PY", compact(py, 2)),
        ];
        let flags = self.wpt_flags.clone();
        super::opregion::post_flag_list(&mut self.core, info, &flags, true, &macros);
    }

    /// `setNextWaypoint`: advance the engine; false if there is nothing to steer to.
    fn set_next_waypoint(&mut self, info: &InfoBuffer) -> bool {
        if self.engine.points().is_empty() {
            return false;
        }
        self.engine.set_prev_point(self.prevpt);
        let (x, y) = (self.core.osx, self.core.osy);
        let st = self.engine.set_next_waypoint(x, y);
        self.last_status = Some(st);
        if st == WaypointStatus::EmptySeglist {
            return false;
        }
        if st != WaypointStatus::InTransit {
            self.mark_odo_leg(info.now());
        }
        let v = self.var_name("WPT_ODO");
        self.core.post_message(&v, self.dist_leg_odo);
        if matches!(st, WaypointStatus::Completed | WaypointStatus::Cycled) {
            if !self.var_report.eq_ignore_ascii_case("silent") {
                let v = self.var_name(&self.var_report.clone());
                let msg = format!("behavior-name={},{}", self.core.name(), st.as_str());
                self.core.post_message(&v, msg);
            }
            self.post_cycle_flags(info);
        }
        if st == WaypointStatus::Completed {
            if let Some((px, py)) = self.engine.curr_point() {
                self.post_wpt_flags(info, px, py);
            }
            self.core.set_complete();
            self.markpt = None;
            if self.core.perpetual() {
                self.engine.reset_for_new_traversal();
            }
            return false;
        }
        let Some(next) = self.engine.curr_point() else { return false };
        self.nextpt = next;
        self.trackpt = next;
        // checkLeadConditions: every lead condition must hold.
        let lead_ok = self.lead_conditions.iter().all(|c| c.eval(info as &dyn VarLookup));
        if self.lead_distance >= 0.0 && lead_ok {
            let cur = self.engine.curr_index();
            let pts = self.engine.points();
            let anchor = if cur > 0 {
                Some(pts[cur - 1])
            } else if self.engine.cycle_count() > 0 {
                pts.last().copied()
            } else if self.lead_to_start {
                if self.markpt.is_none() {
                    self.markpt = Some((x, y));
                }
                self.markpt
            } else {
                None
            };
            if let Some((tx, ty)) = anchor {
                let (nx, ny) = perp_seg_int_pt(tx, ty, next.0, next.1, x, y);
                let mut damper = 1.0;
                if self.lead_damper > 0.0 {
                    let d = (nx - x).hypot(ny - y);
                    if d < self.lead_damper {
                        damper += 2.0 * (1.0 - d / self.lead_damper);
                    }
                }
                let angle = rel_ang(tx, ty, next.0, next.1);
                let dist =
                    dist_point_to_point(nx, ny, next.0, next.1).min(self.lead_distance * damper);
                self.trackpt = project_point(angle, dist, nx, ny);
            }
        }
        true
    }

    fn post_status_report(&mut self) {
        let e = &self.engine;
        let (x, y) = (self.core.osx, self.core.osy);
        let dist = (x - self.nextpt.0).hypot(y - self.nextpt.1);
        let eta = dist / self.core.osv;
        let stat = format!(
            "vname={},behavior-name={},index={},hits={}/{},cycles={},dist={},eta={}",
            self.core.us(),
            self.core.name(),
            e.curr_index(),
            e.capture_hits(),
            e.capture_hits() + e.nonmono_hits(),
            e.cycle_count(),
            c_fixed0(dist),
            c_fixed0(eta)
        );
        let ix = e.curr_index() as f64;
        if !self.var_report.eq_ignore_ascii_case("silent") {
            let v = self.var_name(&self.var_report.clone());
            self.core.post_message(&v, stat);
        }
        // Posted on change only (and the helm de-duplicates as well).
        if !self.var_index.eq_ignore_ascii_case("silent")
            && self.prev_waypt_index != Some(e.curr_index())
        {
            self.prev_waypt_index = Some(self.engine.curr_index());
            let v = self.var_name(&self.var_index.clone());
            self.core.post_message(&v, ix);
        }
    }

    fn seglist_spec(&self, active: bool) -> String {
        // Deviation: viewer hints (colours, sizes) are not rendered.
        let pts: Vec<String> = self
            .engine
            .points()
            .iter()
            .map(|(x, y)| format!("{},{}", compact(*x, 2), compact(*y, 2)))
            .collect();
        let mut s =
            format!("pts={{{}}},label={}_{}", pts.join(":"), self.core.us(), self.core.name());
        if !active {
            s.push_str(",active=false");
        }
        s
    }

    fn point_spec(&self, p: (f64, f64), what: &str, active: bool) -> String {
        format!(
            "x={},y={},label={}'s {what},active={active}",
            compact(p.0, 2),
            compact(p.1, 2),
            self.core.us()
        )
    }

    fn post_erasables(&mut self) {
        let trk = self.point_spec(self.trackpt, "track-point", false);
        let wpt = self.point_spec(self.nextpt, "next waypoint", false);
        let seg = self.seglist_spec(false);
        self.core.post_message_keyed("VIEW_POINT", trk, "trk");
        self.core.post_message_keyed("VIEW_POINT", wpt, "wpt");
        self.core.post_message("VIEW_SEGLIST", seg);
    }

    fn build_of(&mut self) -> Option<IvPFunction> {
        let domain = self.core.domain.clone();
        let (x, y, h) = (self.core.osx, self.core.osy, self.core.osh);
        let mut speed = self.cruise_speed;
        if self.use_alt_speed && self.cruise_speed_alt >= 0.0 {
            speed = self.cruise_speed_alt;
        }
        let bearing = rel_ang(x, y, self.trackpt.0, self.trackpt.1);
        if self.ipf_type == "roc" || self.ipf_type == "rate_of_closure" {
            let (Some(ci), Some(si)) = (domain.index_of("course"), domain.index_of("speed")) else {
                return None;
            };
            let max_spd = domain.high(si);
            let aof = AofNative(|v: &[f64]| aof_waypoint(v[ci], v[si], bearing, speed, max_spd));
            let built = Reflector::new(&domain).and_then(|mut r| {
                r.set_params("uniform_amount=600 # smart_amount=500")?;
                r.build(&aof, true)
            });
            return match built {
                Ok(f) => Some(f),
                Err(e) => {
                    self.core.post_warning(&format!("Failure on the ROC reflector: {e}"));
                    None
                }
            };
        }
        let obj = WaypointObjective {
            speed,
            zaic_spd_speed: self.cruise_speed,
            course_pct: self.course_pct,
        };
        match zaic_objective(&domain, obj, self.ipf_type == "zaic_spd", bearing, h) {
            Ok(f) => Some(f),
            Err(e) => {
                self.core.post_warning(&format!("Failure on the CRS_SPD ZAIC/COUPLER: {e}"));
                None
            }
        }
    }
}

impl Behavior for Waypoint {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        let value = value.trim();
        let dval = atof(value);
        let lower = value.to_ascii_lowercase();
        let silent_ok = |v: &str| -> Result<String, ParamError> {
            if v.is_empty() || v.contains(char::is_whitespace) {
                return Err(ParamError::bad(param, v, "must be a variable name"));
            }
            Ok(if v.eq_ignore_ascii_case("silent") { "silent".to_string() } else { v.to_string() })
        };
        match param {
            "points" | "polygon" | "xpoints" => {
                let pts = if lower == "empty" {
                    Vec::new()
                } else if lower == "start" {
                    vec![(self.core.osx, self.core.osy)]
                } else {
                    parse_points(value).map_err(|e| ParamError::bad(param, value, e.to_string()))?
                };
                if param == "xpoints" {
                    // Same number of points required; the current index is kept.
                    if pts.len() != self.engine.points().len() {
                        return Err(ParamError::bad(param, value, "xpoints must keep the size"));
                    }
                    let ix = self.engine.curr_index();
                    let done = self.engine.is_complete();
                    self.set_route(&pts);
                    if !done {
                        self.engine.set_curr_index(ix);
                    }
                } else {
                    self.set_route(&pts);
                }
            }
            "point" => {
                let p = if lower == "start" {
                    (self.core.osx, self.core.osy)
                } else {
                    parse_point(value).map_err(|e| ParamError::bad(param, value, e.to_string()))?
                };
                self.set_route(&[p]);
            }
            "speed" => {
                let v = parse_f64(param, value)?;
                if v < 0.0 {
                    return Err(ParamError::bad(param, value, "must be >= 0"));
                }
                let v = v.min(self.speed_high());
                if v != self.cruise_speed {
                    self.odo_leg_disq = true;
                }
                self.cruise_speed = v;
            }
            "speed_alt" => {
                let v = parse_f64(param, value)?;
                if v < 0.0 {
                    return Err(ParamError::bad(param, value, "must be >= 0"));
                }
                if v != self.cruise_speed_alt {
                    self.odo_leg_disq = true;
                }
                self.cruise_speed_alt = v;
            }
            "use_alt_speed" => {
                let prev = self.use_alt_speed;
                self.use_alt_speed = parse_flag_bool(param, prev, value)?;
                if prev != self.use_alt_speed {
                    self.odo_leg_disq = true;
                }
            }
            "currix" => {
                if dval < 0.0 {
                    return Err(ParamError::bad(param, value, "must be >= 0"));
                }
                self.engine.set_curr_index(dval as usize);
            }
            "greedy_tour" | "shortest_tour" => {
                self.greedy_tour_pending = parse_flag_bool(param, self.greedy_tour_pending, value)?
            }
            "wpt_status" | "wpt_status_var" => self.var_report = silent_ok(value)?,
            "wpt_index" | "wpt_index_var" => self.var_index = silent_ok(value)?,
            "cycle_index_var" => self.var_cyindex = silent_ok(value)?,
            "wpt_dist_to_prev" | "wpt_dist_to_next" => {
                if value.contains(char::is_whitespace) {
                    return Err(ParamError::bad(param, value, "must be a variable name"));
                }
                let v = if value.is_empty() || lower == "silent" { "" } else { value };
                if param == "wpt_dist_to_prev" {
                    self.var_dist_to_prev = v.to_string();
                } else {
                    self.var_dist_to_next = v.to_string();
                }
            }
            "post_suffix" => {
                if value.contains(char::is_whitespace) {
                    return Err(ParamError::bad(param, value, "no blanks allowed"));
                }
                self.var_suffix = if !value.is_empty() && !value.starts_with('_') {
                    format!("_{value}")
                } else {
                    value.to_string()
                };
            }
            "cycleflag" | "cycle_flag" => self.cycle_flags.push(parse_flag(param, value)?),
            "wptflag" | "wpt_flag" => self.wpt_flags.push(parse_flag(param, value)?),
            "wptflag_on_start" => {
                self.wptflag_on_start = parse_flag_bool(param, self.wptflag_on_start, value)?
            }
            "reset_on_idle" => {
                self.reset_on_idle = parse_flag_bool(param, self.reset_on_idle, value)?
            }
            "ipf-type" | "ipf_type" => {
                // As the original: unknown types are ignored (still accepted).
                if matches!(lower.as_str(), "zaic" | "zaic_spd" | "roc" | "rate_of_closure") {
                    self.ipf_type = lower;
                }
            }
            "lead" => self.lead_distance = if dval <= 0.0 { -1.0 } else { dval },
            "lead_to_start" => {
                self.lead_to_start = parse_flag_bool(param, self.lead_to_start, value)?
            }
            "lead_damper" => {
                if dval <= 0.0 {
                    return Err(ParamError::bad(param, value, "must be > 0"));
                }
                self.lead_damper = dval;
            }
            "lead_condition" => {
                let c = parse_condition(&value.replace(',', "="))
                    .map_err(|e| ParamError::bad(param, value, e.to_string()))?;
                let vars = c.var_names().join(",");
                self.core.add_info_vars(&vars, true);
                self.lead_conditions.push(c);
            }
            "order" => match value {
                "reverse" | "reversed" | "normal" => {
                    self.reverse = value != "normal";
                    self.engine.set_reverse(self.reverse);
                }
                "toggle" => {
                    self.reverse = !self.reverse;
                    self.engine.set_reverse(self.reverse);
                }
                _ => return Err(ParamError::bad(param, value, "normal, reverse or toggle")),
            },
            "repeat" if lower == "forever" => {
                self.core.set_param("perpetual", "true")?;
                self.engine.set_repeats_endless(true);
            }
            "repeat" => {
                let n = parse_number(value)
                    .filter(|v| *v >= 0.0)
                    .ok_or_else(|| ParamError::bad(param, value, "must be an integer >= 0"))?;
                let n = n.trunc() as u32;
                if n > 0 {
                    self.core.set_param("perpetual", "true")?;
                }
                self.engine.set_repeats(n);
                self.engine.set_repeats_endless(false);
            }
            "efficiency_measure" => {
                if lower != "all" && lower != "off" {
                    return Err(ParamError::bad(param, value, "all or off"));
                }
                self.efficiency_measure = lower;
            }
            "radius" | "capture_radius" => {
                if dval <= 0.0 {
                    return Err(ParamError::bad(param, value, "must be > 0"));
                }
                self.engine.set_capture_radius(dval);
            }
            "nm_radius" | "slip_radius" => {
                if dval < 0.0 {
                    return Err(ParamError::bad(param, value, "must be >= 0"));
                }
                self.engine.set_slip_radius(dval);
            }
            "capture_line" => {
                let on = match lower.as_str() {
                    "absolute" => {
                        self.engine.set_slip_radius(0.0);
                        self.engine.set_capture_radius(0.0);
                        true
                    }
                    _ => parse_flag_bool(param, false, &lower)?,
                };
                self.engine.set_capture_line(on);
            }
            "crs_spd_zaic_ratio" | "patience" => {
                if !(1.0..=99.0).contains(&dval) {
                    return Err(ParamError::bad(param, value, "must be in [1, 99]"));
                }
                self.course_pct = dval;
            }
            // Deviation: hints are stored, not rendered (viewer output only).
            "visual_hints" => self.hints.push(value.to_string()),
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn on_idle_state(&mut self, ctx: &HelmContext<'_>) {
        self.update_info_in(ctx.info);
    }

    fn on_idle_to_run_state(&mut self, ctx: &HelmContext<'_>) {
        if !self.update_info_in(ctx.info) {
            return;
        }
        self.odo_leg_disq = true;
        self.odo_virgin = true;
    }

    fn on_run_to_idle_state(&mut self, _ctx: &HelmContext<'_>) {
        self.post_erasables();
        // resetCPA: re-selecting the current index restarts the closest-approach tracking.
        let ix = self.engine.curr_index();
        self.engine.set_curr_index(ix);
        if self.reset_on_idle {
            self.engine.reset_for_new_traversal();
            self.prevpt = None;
            self.started = false;
        }
        self.odo_set_flag = false;
        self.odo_leg_disq = true;
        for v in [self.var_dist_to_prev.clone(), self.var_dist_to_next.clone()] {
            if !v.is_empty() {
                self.core.post_message(&v, -1.0);
            }
        }
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        let info = ctx.info;
        self.engine.set_perpetual(self.core.perpetual());
        if !self.update_info_in(info) {
            let s = self.point_spec(self.nextpt, "next waypoint", false);
            self.core.post_message_keyed("VIEW_POINT", s, "wpt");
            return None;
        }
        self.update_odo_distance();
        let (x, y) = (self.core.osx, self.core.osy);
        let this = self.engine.curr_point();
        if self.prevpt.is_none() {
            self.prevpt = Some((x, y));
        }
        if !self.started {
            self.started = true;
            if self.wptflag_on_start {
                self.post_wpt_flags(info, x, y);
            }
        }
        let next_point = self.set_next_waypoint(info);
        let next = self.engine.curr_point();
        if next != this {
            if let Some((tx, ty)) = this {
                self.prevpt = Some((tx, ty));
                self.post_wpt_flags(info, tx, ty);
            }
        }
        // Posted on change only; nothing before the first cycle.
        let cycles = self.engine.cycle_count();
        if !self.var_cyindex.eq_ignore_ascii_case("silent") && cycles != self.prev_cycle_index {
            self.prev_cycle_index = cycles;
            let v = self.var_name(&self.var_cyindex.clone());
            self.core.post_message(&v, cycles as f64);
        }
        if !next_point {
            let s = self.point_spec(self.nextpt, "next waypoint", false);
            self.core.post_message_keyed("VIEW_POINT", s, "wpt");
            return None;
        }
        self.post_status_report();
        let seg = self.seglist_spec(true);
        self.core.post_message("VIEW_SEGLIST", seg);
        let wpt = self.point_spec(self.nextpt, "next waypoint", true);
        self.core.post_message_keyed("VIEW_POINT", wpt, "wpt");
        let far = (self.nextpt.0 - self.trackpt.0).hypot(self.nextpt.1 - self.trackpt.1) > 5.0;
        let trk = self.point_spec(self.trackpt, "track-point", far);
        self.core.post_message_keyed("VIEW_POINT", trk, "trk");
        if !self.var_dist_to_prev.is_empty() {
            let v = self.var_dist_to_prev.clone();
            self.core.post_message(&v, self.engine.dist_to_prev(x, y));
        }
        if !self.var_dist_to_next.is_empty() {
            let v = self.var_dist_to_next.clone();
            self.core.post_message(&v, self.engine.dist_to_next(x, y));
        }
        self.build_of().map(|f| f.with_pwt(self.core.pwt()))
    }

    fn expand_macros(&mut self, text: String) -> String {
        if !text.contains("$[") && !text.contains("$(") {
            return text;
        }
        let m = [
            ("SPEED", compact(self.cruise_speed, 3)),
            ("NX", compact(self.nextpt.0, 2)),
            ("NY", compact(self.nextpt.1, 2)),
        ];
        expand_list(&text, &m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsing_points() {
        assert_eq!(parse_points("1,2:3,4").expect("pts"), vec![(1.0, 2.0), (3.0, 4.0)]);
        assert_eq!(parse_points("pts={1,2:3,4},label=a").expect("pts").len(), 2);
        assert_eq!(parse_points("5,6").expect("pt"), vec![(5.0, 6.0)]);
        assert!(parse_points("1,x").is_err() && parse_points("").is_err());
        assert_eq!(parse_point("x=1,y=2").expect("p"), (1.0, 2.0));
        assert_eq!(parse_point("3, 4").expect("p"), (3.0, 4.0));
        assert_eq!(parse_point("3"), Err(PointError::NotXY("3".into())));
        assert_eq!(
            parse_point("3,b").map_err(|e| e.to_string()),
            Err("point '3,b' is not x,y".into())
        );
        assert_eq!(
            parse_point("x=1").map_err(|e| e.to_string()),
            Err("point 'x=1' needs x= and y=".into())
        );
        assert_eq!(parse_points("").map_err(|e| e.to_string()), Err("no vertices".into()));
        assert_eq!(
            parse_points("1,2:3").map_err(|e| e.to_string()),
            Err("vertex '3' is not of the form x,y".into())
        );
        assert_eq!(greedy_path(&[(10.0, 0.0), (1.0, 0.0), (5.0, 0.0)], 0.0, 0.0)[0], (1.0, 0.0));
        assert_eq!(c_fixed0(f64::INFINITY), "inf");
    }

    #[test]
    fn roc_metric() {
        // Straight at the point at the desired speed: full score.
        assert!((aof_waypoint(90.0, 1.0, 90.0, 1.0, 3.0) - 100.0).abs() < 1e-9);
        // Opposite direction is worse than perpendicular.
        let back = aof_waypoint(270.0, 1.0, 90.0, 1.0, 3.0);
        let side = aof_waypoint(0.0, 1.0, 90.0, 1.0, 3.0);
        assert!(back < side && side < 100.0);
    }
}
