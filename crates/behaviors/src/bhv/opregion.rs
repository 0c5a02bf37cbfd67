//! BHV_OpRegionV24: stay inside an operating region (behaviors.md §7).
//!
//! Three polygons: the `core_poly`, a `save_poly` (the core buffered by `save_dist`, or given
//! explicitly) and a `halt_poly` (buffered by `halt_dist`, or given). Each run iteration:
//!
//! 1. ownship from `NAV_X/NAV_Y/NAV_HEADING/NAV_SPEED`; a fresh posting of
//!    `dynamic_region_var` replaces the core polygon and rebuilds save/halt;
//! 2. halt checks (all evaluated, in this order): `max_depth` (NAV_DEPTH), `min_altitude`
//!    (NAV_ALTITUDE), `max_time` (since the parameters were completed), halt polygon with the
//!    entry/exit timers of [`HaltPolyMonitor`]. A failure posts its breach flags and a
//!    `BHV_ERROR`, so the helm halts (all-stop `BehaviorError`); no function;
//! 3. inside the save polygon: no function (commitment and save timers cleared);
//! 4. never inside the save polygon yet: no function;
//! 5. outside after having been inside: `save_flag`s once, `savex_flag`s every iteration, and
//!    the **recovery objective** (§7.4): ZAIC_Vector over the range cache of the save polygon
//!    (turn commitment masks) coupled with a ZAIC_PEAK on `recover_spd`, the coupling weights
//!    cycling with the helm iteration, pwt = `pwt`.
//!
//! Postings as the original: `COMMITTED` (repeatable, each recovery iteration),
//! `OPR_ZAIC_HDG_ERR`/`OPR_ZAIC_SPD_ERR`, `BHV_ERROR` texts `OpRegion HaltPoly Failure`,
//! `OpRegion Depth failure`, `OpRegion Altitude failure`, `OpRegion timeout failure`,
//! `VIEW_POLYGON` for the core/save/halt polygons.
//!
//! Macros in flags: `$[CORE_POLY]`, `$[SAVE_POLY]`, `$[HALT_POLY]`, `$[SAVE_DIST]`,
//! `$[HALT_DIST]`, `$[SECS_IN_HALT_POLY]`, `$[SECS_OUT_HALT_POLY]`, `$[SECS_OUT_SAVE_POLY]`,
//! `$[TIME_LEFT]`, `$[DEPTH_LEFT]`, `$[ALT_LEFT]`, `$[DIST_TO_CORE|SAVE|HALT]`,
//! `$[TRAJ_DIST_TO_*]`, `$[ETA_TO_*]`, `$[TRAJ_ETA_TO_*]`.
//!
//! Deviations (also at the code): the small ownship "status" polygons (`draw_save_status`,
//! `draw_halt_status`) are not posted and `visual_hints` are accepted but only stored;
//! `VIEW_POLYGON` specs carry the vertices (3 decimals) and a label only.

use ivp_functions::builders::{couple, ZaicPeak, ZaicVector};
use ivp_functions::IvPFunction;

use crate::behavior::{
    parse_f64, parse_flag_bool, Behavior, BehaviorCore, Flag, HelmContext, ParamError,
};
use crate::info_buffer::{InfoBuffer, Value};
use crate::opregion::{HaltPolyMonitor, BUFFER_DEG_DELTA};
use crate::polygon::{Polygon, RangeCache, TurnCommitment};
use crate::registry::Registry;
use crate::util::{compact, is_number, parse_number};
use mission_files::logic::VarLookup;

/// The `.bhv` type name.
pub const KIND: &str = "BHV_OpRegionV24";

/// Register BHV_OpRegionV24 in `reg`.
pub fn register(reg: &mut Registry) {
    reg.register(KIND, |core| Box::new(OpRegionV24::new(core)));
}

/// Post a behavior-specific flag list (the original's `postFlags(vector, repeatable)`):
/// condition check at posting time, behavior macros `macros` then the common macros, a solo
/// macro that expands to a number is posted as a double, destination tags as the core flags.
pub(crate) fn post_flag_list(
    core: &mut BehaviorCore,
    info: &InfoBuffer,
    flags: &[Flag],
    repeatable: bool,
    macros: &[(&str, String)],
) {
    let key = if repeatable { "repeatable" } else { "" };
    for flag in flags {
        if let Some(c) = &flag.condition {
            if !c.eval(info as &dyn VarLookup) {
                continue;
            }
        }
        let value = match &flag.value {
            Value::Str(s) => {
                let s = expand_list(s, macros);
                let s = core.expand_macros(info, &s);
                if flag.solo_macro && is_number(&s) {
                    Value::Num(parse_number(&s).unwrap_or(0.0))
                } else {
                    Value::Str(s)
                }
            }
            Value::Num(d) => Value::Num(*d),
        };
        if matches!(flag.dest_tag.as_str(), "" | "all+" | "group+") {
            core.post_message_keyed(&flag.var, value.clone(), key);
        }
        if flag.dest_tag == "group" || flag.dest_tag == "group+" {
            let group = info
                .string(&format!("{}_NAV_GROUP", core.us().to_ascii_uppercase()))
                .unwrap_or("")
                .to_string();
            core.post_offboard("group", &flag.var, value.clone(), key, &group);
        }
        if flag.dest_tag == "all" || flag.dest_tag == "all+" {
            core.post_offboard("all", &flag.var, value.clone(), key, "");
        }
    }
}

/// Replace every `$[NAME]` / `$(NAME)` of `macros` in `text`.
pub(crate) fn expand_list(text: &str, macros: &[(&str, String)]) -> String {
    if !text.contains("$[") && !text.contains("$(") {
        return text.to_string();
    }
    let mut s = text.to_string();
    for (name, val) in macros {
        for (open, close) in [("$[", "]"), ("$(", ")")] {
            let pat = format!("{open}{name}{close}");
            if s.contains(&pat) {
                s = s.replace(&pat, val);
            }
        }
    }
    s
}

/// Parse a flag parameter value or fail naming the parameter.
pub(crate) fn parse_flag(param: &str, value: &str) -> Result<Flag, ParamError> {
    Flag::parse(value).map_err(|e| ParamError::bad(param, value, e.to_string()))
}

fn non_neg(param: &str, value: &str) -> Result<f64, ParamError> {
    let v = parse_f64(param, value)?;
    if v < 0.0 {
        return Err(ParamError::bad(param, value, "must be >= 0"));
    }
    Ok(v)
}

/// What the last recovery iteration computed (for inspection and tests).
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// The range cache of the save polygon from ownship.
    pub cache: RangeCache,
    /// The turn commitment used.
    pub commitment: TurnCommitment,
    /// Course / speed coupling weights used.
    pub weights: (f64, f64),
}

/// BHV_OpRegionV24.
pub struct OpRegionV24 {
    core: BehaviorCore,
    core_poly: Option<Polygon>,
    save_poly: Option<Polygon>,
    halt_poly: Option<Polygon>,
    save_dist: f64,
    halt_dist: f64,
    max_depth: f64,
    min_alt: f64,
    max_time: f64,
    recover_spd: f64,
    halt: HaltPolyMonitor,
    breached_poly_flags: Vec<Flag>,
    breached_time_flags: Vec<Flag>,
    breached_altitude_flags: Vec<Flag>,
    breached_depth_flags: Vec<Flag>,
    save_flags: Vec<Flag>,
    savex_flags: Vec<Flag>,
    draw_save_status: bool,
    draw_halt_status: bool,
    hints: Vec<String>,
    dynamic_region_var: String,
    // state
    start_time: f64,
    time_exited_save_poly: f64,
    secs_out_save_poly: f64,
    save_poly_entry_made: bool,
    save_flags_posted: bool,
    heading_to_poly: bool,
    committed: TurnCommitment,
    last_recovery: Option<Recovery>,
    /// The inputs `last_recovery`'s range cache was computed from (the save polygon and
    /// ownship's x and y bits), so that an iteration at the same position reuses it: the cache
    /// is a pure function of these and the course values (compared too), so the reuse gives
    /// the same bits (ownship moves only with NAV_X/Y mail, a few times per second).
    range_key: Option<(Polygon, u64, u64)>,
}

impl OpRegionV24 {
    /// A behavior around `core` with the original defaults (name `opregx`).
    pub fn new(mut core: BehaviorCore) -> Self {
        let _ = core.set_name("opregx");
        core.narrow_to_course_speed();
        core.add_info_vars("NAV_X, NAV_Y, NAV_HEADING, NAV_SPEED", false);
        OpRegionV24 {
            core,
            core_poly: None,
            save_poly: None,
            halt_poly: None,
            save_dist: -1.0,
            halt_dist: -1.0,
            max_depth: 0.0,
            min_alt: 0.0,
            max_time: 0.0,
            recover_spd: 0.8,
            halt: HaltPolyMonitor::default(),
            breached_poly_flags: Vec::new(),
            breached_time_flags: Vec::new(),
            breached_altitude_flags: Vec::new(),
            breached_depth_flags: Vec::new(),
            save_flags: Vec::new(),
            savex_flags: Vec::new(),
            draw_save_status: true,
            draw_halt_status: true,
            hints: Vec::new(),
            dynamic_region_var: String::new(),
            start_time: 0.0,
            time_exited_save_poly: 0.0,
            secs_out_save_poly: 0.0,
            save_poly_entry_made: false,
            save_flags_posted: false,
            heading_to_poly: false,
            committed: TurnCommitment::None,
            last_recovery: None,
            range_key: None,
        }
    }

    /// The core polygon, if set.
    pub fn core_poly(&self) -> Option<&Polygon> {
        self.core_poly.as_ref()
    }
    /// The save polygon, if any.
    pub fn save_poly(&self) -> Option<&Polygon> {
        self.save_poly.as_ref()
    }
    /// The halt polygon, if any.
    pub fn halt_poly(&self) -> Option<&Polygon> {
        self.halt_poly.as_ref()
    }
    /// The halt-polygon timers.
    pub fn halt_monitor(&self) -> &HaltPolyMonitor {
        &self.halt
    }
    /// The current turn commitment.
    pub fn commitment(&self) -> TurnCommitment {
        self.committed
    }
    /// Forget the range cache kept from the last recovery iteration, so that the next one
    /// computes it afresh (for the test that shows the reuse changes nothing).
    #[doc(hidden)]
    pub fn forget_range_cache(&mut self) {
        self.range_key = None;
    }

    /// The last recovery computation (only iterations that built a function).
    pub fn last_recovery(&self) -> Option<&Recovery> {
        self.last_recovery.as_ref()
    }
    /// Whether the vehicle has been inside the save polygon.
    pub fn save_poly_entry_made(&self) -> bool {
        self.save_poly_entry_made
    }

    fn set_poly(param: &str, value: &str) -> Result<Polygon, ParamError> {
        Polygon::parse(value).map_err(|e| ParamError::bad(param, value, e.to_string()))
    }

    /// `updateRegionPolys`: rebuild save/halt from the core when a distance is used. Keeps the
    /// previous polygons if the core is missing or not convex (as the original).
    fn update_region_polys(&mut self) -> bool {
        if self.save_dist >= 0.0 || self.halt_dist >= 0.0 {
            match &self.core_poly {
                Some(c) if c.is_convex() => {}
                _ => return false,
            }
        }
        let Some(core) = self.core_poly.clone() else { return true };
        let build = |d: f64| -> Option<Polygon> {
            if d == 0.0 {
                Some(core.clone())
            } else {
                core.buffered(d, BUFFER_DEG_DELTA)
            }
        };
        if self.save_dist >= 0.0 {
            self.save_poly = build(self.save_dist);
        }
        if self.halt_dist >= 0.0 {
            self.halt_poly = build(self.halt_dist);
        }
        true
    }

    /// `<spec>,label=<label>` of a viewable polygon: `core<us>` or `opreg_<which>_<us>`.
    fn viewable_spec(&self, p: &Polygon, which: &str) -> String {
        let us = self.core.us();
        let mut s = String::with_capacity(32 + p.size() * 16 + us.len());
        p.write_spec(&mut s, 3);
        s.push_str(",label=");
        if which == "core" {
            s.push_str("core");
        } else {
            s.push_str("opreg_");
            s.push_str(which);
            s.push('_');
        }
        s.push_str(us);
        s
    }

    fn post_viewable_polys(&mut self) {
        // Deviation: the viewer hints (colours, sizes) are not rendered into the spec.
        let mut posts = Vec::new();
        if let Some(p) = &self.core_poly {
            posts.push(self.viewable_spec(p, "core"));
        }
        if self.save_dist > 0.0 {
            if let Some(p) = &self.save_poly {
                posts.push(self.viewable_spec(p, "save"));
            }
        }
        if self.halt_dist > 0.0 {
            if let Some(p) = &self.halt_poly {
                posts.push(self.viewable_spec(p, "halt"));
            }
        }
        for s in posts {
            self.core.post_message("VIEW_POLYGON", s);
        }
    }

    /// `reset = true` (`handleConfigReset`).
    fn handle_reset(&mut self, value: &str) -> Result<(), ParamError> {
        if !value.trim().eq_ignore_ascii_case("true") {
            return Err(ParamError::bad("reset", value, "only 'true' is accepted"));
        }
        self.start_time = 0.0;
        self.halt.reset();
        self.secs_out_save_poly = 0.0;
        self.time_exited_save_poly = 0.0;
        self.save_poly_entry_made = false;
        Ok(())
    }

    /// Ownship pose and the dynamic region (`updateInfoIn`). False: no function this iteration.
    fn update_info_in(&mut self, ctx: &HelmContext<'_>) -> bool {
        let info = ctx.info;
        let x = self.core.buffer_double(info, "NAV_X");
        let y = self.core.buffer_double(info, "NAV_Y");
        let h = self.core.buffer_double(info, "NAV_HEADING");
        let v = self.core.buffer_double(info, "NAV_SPEED");
        let (Some(x), Some(y), Some(h), Some(v)) = (x, y, h, v) else {
            // Deviation: the exact text of IvPBehavior::updatePlatformInfo's error was not
            // verified; the contact-behavior text is used.
            self.core.post_error("ownship x,y,heading, or speed info not found.");
            return false;
        };
        self.core.osx = x;
        self.core.osy = y;
        self.core.osh = crate::geom::angle360(h);
        self.core.osv = v;
        let var = self.dynamic_region_var.clone();
        if !var.is_empty() && info.is_known(&var) && info.time_since(&var) == 0.0 {
            let spec = self.core.buffer_string(info, &var);
            let ok = match spec.as_deref().map(|s| Self::set_poly("core_poly", s)) {
                Some(Ok(p)) => {
                    self.core_poly = Some(p);
                    true
                }
                Some(Err(e)) => {
                    tracing::warn!(var = %var, error = %e, "BHV_OpRegionV24: bad dynamic region");
                    false
                }
                None => false,
            };
            self.param_complete(ctx.now());
            if !ok {
                return false;
            }
        }
        true
    }

    fn param_complete(&mut self, now: f64) {
        self.update_region_polys();
        if self.start_time == 0.0 {
            self.start_time = now;
        }
        self.post_viewable_polys();
    }

    fn depth_verify(&mut self, info: &InfoBuffer) -> bool {
        if self.max_depth <= 0.0 {
            return true;
        }
        let Some(depth) = self.core.buffer_double(info, "NAV_DEPTH") else {
            self.core.post_error("No ownship depth in info_buffer.");
            return false;
        };
        if depth > self.max_depth {
            let flags = self.breached_depth_flags.clone();
            self.post_my_flags(info, &flags);
            self.core.post_error("OpRegion Depth failure");
            return false;
        }
        true
    }

    fn altitude_verify(&mut self, info: &InfoBuffer) -> bool {
        if self.min_alt <= 0.0 {
            return true;
        }
        let Some(alt) = self.core.buffer_double(info, "NAV_ALTITUDE") else {
            self.core.post_error("No ownship altitude in info_buffer.");
            return false;
        };
        if alt < self.min_alt {
            let flags = self.breached_altitude_flags.clone();
            self.post_my_flags(info, &flags);
            self.core.post_error("OpRegion Altitude failure");
            return false;
        }
        true
    }

    fn timeout_verify(&mut self, info: &InfoBuffer) -> bool {
        if self.max_time <= 0.0 {
            return true;
        }
        if info.now() - self.start_time > self.max_time {
            let flags = self.breached_time_flags.clone();
            self.post_my_flags(info, &flags);
            self.core.post_error("OpRegion timeout failure");
            return false;
        }
        true
    }

    fn halt_poly_verify(&mut self, info: &InfoBuffer) -> bool {
        let (x, y) = (self.core.osx, self.core.osy);
        let contained = self.halt_poly.as_ref().is_some_and(|p| p.contains(x, y));
        if self.halt.verify(contained, info.now()) {
            return true;
        }
        let flags = self.breached_poly_flags.clone();
        self.post_my_flags(info, &flags);
        self.core.post_error("OpRegion HaltPoly Failure");
        false
    }

    fn post_my_flags(&mut self, info: &InfoBuffer, flags: &[Flag]) {
        if flags.is_empty() {
            return;
        }
        let macros = self.macro_values(info);
        let refs: Vec<(&str, String)> = macros.iter().map(|(k, v)| (*k, v.clone())).collect();
        post_flag_list(&mut self.core, info, flags, false, &refs);
    }

    /// The behavior's macro values (`expandMacros`).
    fn macro_values(&self, info: &InfoBuffer) -> Vec<(&'static str, String)> {
        let num = |v: f64| compact(v, 3);
        let spec = |p: &Option<Polygon>| p.as_ref().map(|p| p.spec(3)).unwrap_or_default();
        let mut m = vec![
            ("CORE_POLY", spec(&self.core_poly)),
            ("SAVE_DIST", num(self.save_dist)),
            ("HALT_DIST", num(self.halt_dist)),
            ("SAVE_POLY", spec(&self.save_poly)),
            ("HALT_POLY", spec(&self.halt_poly)),
            ("SECS_IN_HALT_POLY", num(self.halt.secs_in())),
            ("SECS_OUT_HALT_POLY", num(self.halt.secs_out())),
            ("SECS_OUT_SAVE_POLY", num(self.secs_out_save_poly)),
        ];
        if self.max_time > 0.0 {
            let left = (self.max_time - (info.now() - self.start_time)).max(0.0);
            m.push(("TIME_LEFT", num(left)));
        }
        if self.max_depth > 0.0 {
            let depth = info.double("NAV_DEPTH").unwrap_or(0.0);
            m.push(("DEPTH_LEFT", num((self.max_depth - depth).max(0.0).trunc())));
        }
        if self.min_alt > 0.0 {
            let alt = info.double("NAV_ALTITUDE").unwrap_or(0.0);
            m.push(("ALT_LEFT", num((alt - self.min_alt).max(0.0).trunc())));
        }
        let max_osv =
            self.core.domain.index_of("speed").map(|i| self.core.domain.high(i)).unwrap_or(0.0);
        let (x, y, h) = (self.core.osx, self.core.osy, self.core.osh);
        for (name, poly) in
            [("CORE", &self.core_poly), ("SAVE", &self.save_poly), ("HALT", &self.halt_poly)]
        {
            let Some(p) = poly else { continue };
            let d = p.dist_to_point(x, y);
            let tr = p.dist_along_ray(x, y, h);
            // Quirk kept: the original expands TRAJ_DIST_TO_CORE with the plain distance.
            let trd = if name == "CORE" { d } else { tr };
            m.push((dist_name(name), num(d)));
            m.push((traj_dist_name(name), num(trd)));
            if max_osv > 0.0 {
                m.push((eta_name(name), num(d / max_osv)));
                m.push((traj_eta_name(name), num(tr / max_osv)));
            }
        }
        m
    }

    /// The recovery objective (`buildOF`, behaviors.md §7.4).
    fn build_of(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        let (x, y, h) = (self.core.osx, self.core.osy, self.core.osh);
        let domain = self.core.domain.clone();
        let var = if domain.has_var("course") { "course" } else { "heading" };
        let Some(save) = self.save_poly.clone() else {
            self.core.post_repeatable("OPR_ZAIC_HDG_ERR", "no save polygon");
            return None;
        };
        let Some(ix) = domain.index_of(var) else {
            self.core.post_repeatable("OPR_ZAIC_HDG_ERR", "no course domain");
            return None;
        };
        let headings: Vec<f64> = (0..domain.points(ix)).map(|j| domain.val(ix, j)).collect();
        let memo = match (&self.range_key, &self.last_recovery) {
            (Some((p, kx, ky)), Some(r))
                if *kx == x.to_bits()
                    && *ky == y.to_bits()
                    && p.same_bits(&save)
                    && r.cache.headings.len() == headings.len()
                    && r.cache
                        .headings
                        .iter()
                        .zip(&headings)
                        .all(|(a, b)| a.to_bits() == b.to_bits()) =>
            {
                Some(r.cache.clone())
            }
            _ => None,
        };
        let cache = memo.unwrap_or_else(|| RangeCache::with_headings(&save, x, y, &headings));
        if save.dist_along_ray(x, y, h) != -1.0 {
            self.heading_to_poly = true;
        }
        self.committed = cache.update_commitment(&save, x, y, h, self.committed);
        let committed = match self.committed {
            TurnCommitment::None => "none",
            TurnCommitment::Left => "left",
            TurnCommitment::Right => "right",
        };
        self.core.post_repeatable("COMMITTED", committed);

        let vals = cache.course_values(h, self.committed);
        let hdg = (|| {
            let mut z = ZaicVector::new(&domain, var)?;
            z.set_domain_vals(&headings)?;
            z.set_tolerance(0.5)?;
            z.set_range_vals(&vals)?;
            z.extract()
        })();
        let hdg = match hdg {
            Ok(f) => f,
            Err(e) => {
                self.core.post_repeatable("OPR_ZAIC_HDG_ERR", e.to_string());
                return None;
            }
        };
        let spd = (|| {
            let mut z = ZaicPeak::new(&domain, "speed")?;
            z.set_params(self.recover_spd, self.recover_spd / 2.0, 0.2, 20.0, 0.0, 100.0, 0)?;
            z.extract()
        })();
        let spd = match spd {
            Ok(f) => f,
            Err(e) => {
                self.core.post_repeatable("OPR_ZAIC_SPD_ERR", e.to_string());
                return None;
            }
        };
        let weights = match ctx.iteration % 5 {
            0 => (95.0, 5.0),
            1 => (80.0, 20.0),
            2 => (50.0, 50.0),
            3 => (20.0, 80.0),
            _ => (5.0, 95.0),
        };
        self.last_recovery = Some(Recovery { cache, commitment: self.committed, weights });
        self.range_key = Some((save, x.to_bits(), y.to_bits()));
        match couple(hdg, spd, weights.0, weights.1) {
            Ok(f) => Some(f.with_pwt(self.core.pwt())),
            Err(e) => {
                tracing::warn!(error = %e, "BHV_OpRegionV24: coupler failed");
                self.core.post_warning("Failure on the CRS_SPD COUPLER");
                None
            }
        }
    }
}

fn dist_name(p: &str) -> &'static str {
    match p {
        "CORE" => "DIST_TO_CORE",
        "SAVE" => "DIST_TO_SAVE",
        _ => "DIST_TO_HALT",
    }
}
fn traj_dist_name(p: &str) -> &'static str {
    match p {
        "CORE" => "TRAJ_DIST_TO_CORE",
        "SAVE" => "TRAJ_DIST_TO_SAVE",
        _ => "TRAJ_DIST_TO_HALT",
    }
}
fn eta_name(p: &str) -> &'static str {
    match p {
        "CORE" => "ETA_TO_CORE",
        "SAVE" => "ETA_TO_SAVE",
        _ => "ETA_TO_HALT",
    }
}
fn traj_eta_name(p: &str) -> &'static str {
    match p {
        "CORE" => "TRAJ_ETA_TO_CORE",
        "SAVE" => "TRAJ_ETA_TO_SAVE",
        _ => "TRAJ_ETA_TO_HALT",
    }
}

impl Behavior for OpRegionV24 {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        let value = value.trim();
        match param {
            "core_poly" => self.core_poly = Some(Self::set_poly(param, value)?),
            "save_poly" => self.save_poly = Some(Self::set_poly(param, value)?),
            "halt_poly" => self.halt_poly = Some(Self::set_poly(param, value)?),
            "save_dist" => self.save_dist = non_neg(param, value)?,
            "halt_dist" => self.halt_dist = non_neg(param, value)?,
            "max_depth" => self.max_depth = non_neg(param, value)?,
            "min_altitude" => self.min_alt = non_neg(param, value)?,
            "max_time" => self.max_time = non_neg(param, value)?,
            "recover_spd" | "recover_speed" => {
                let v = parse_f64(param, value)?;
                if v <= 0.0 {
                    return Err(ParamError::bad(param, value, "must be > 0"));
                }
                self.recover_spd = v;
            }
            "reset" => self.handle_reset(value)?,
            "trigger_on_poly_entry" => {
                self.halt.trigger_on_poly_entry =
                    parse_flag_bool(param, self.halt.trigger_on_poly_entry, value)?
            }
            "trigger_entry_time" => self.halt.trigger_entry_time = non_neg(param, value)?,
            "trigger_exit_time" => self.halt.trigger_exit_time = non_neg(param, value)?,
            "breached_poly_flag" => self.breached_poly_flags.push(parse_flag(param, value)?),
            "breached_time_flag" => self.breached_time_flags.push(parse_flag(param, value)?),
            "breached_altitude_flag" => {
                self.breached_altitude_flags.push(parse_flag(param, value)?)
            }
            "breached_depth_flag" => self.breached_depth_flags.push(parse_flag(param, value)?),
            "save_flag" => self.save_flags.push(parse_flag(param, value)?),
            "savex_flag" => self.savex_flags.push(parse_flag(param, value)?),
            "draw_save_status" => {
                self.draw_save_status = parse_flag_bool(param, self.draw_save_status, value)?
            }
            "draw_halt_status" => {
                self.draw_halt_status = parse_flag_bool(param, self.draw_halt_status, value)?
            }
            // Deviation: hints are stored, not rendered (viewer output only).
            "visual_hints" => self.hints.push(value.to_string()),
            "dynamic_region_var" => {
                if value.is_empty() || value.contains(char::is_whitespace) {
                    return Err(ParamError::bad(param, value, "must be a variable name"));
                }
                self.dynamic_region_var = value.to_string();
                self.core.add_info_vars(value, false);
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn on_set_param_complete(&mut self, ctx: &HelmContext<'_>) {
        self.param_complete(ctx.now());
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        if !self.update_info_in(ctx) {
            return None;
        }
        let info = ctx.info;
        let ok_dep = self.depth_verify(info);
        let ok_alt = self.altitude_verify(info);
        let ok_time = self.timeout_verify(info);
        let ok_poly = self.halt_poly_verify(info);
        if !(ok_dep && ok_alt && ok_time && ok_poly) {
            return None;
        }
        let (x, y) = (self.core.osx, self.core.osy);
        // Deviation: the ownship status polygons of `draw_save_status` / `draw_halt_status`
        // (small regular polygons around ownship, viewer output only) are not posted.
        if self.save_poly.as_ref().is_some_and(|p| p.contains(x, y)) {
            self.committed = TurnCommitment::None;
            self.heading_to_poly = false;
            self.save_flags_posted = false;
            self.secs_out_save_poly = 0.0;
            self.save_poly_entry_made = true;
            return None;
        }
        if !self.save_poly_entry_made {
            return None;
        }
        let now = info.now();
        if !self.save_flags_posted {
            self.save_flags_posted = true;
            self.time_exited_save_poly = now;
            let flags = self.save_flags.clone();
            self.post_my_flags(info, &flags);
        }
        self.secs_out_save_poly = now - self.time_exited_save_poly;
        let flags = self.savex_flags.clone();
        self.post_my_flags(info, &flags);
        let ipf = self.build_of(ctx);
        self.post_viewable_polys();
        ipf
    }

    fn expand_macros(&mut self, text: String) -> String {
        // Only the values that need no info buffer are known here; the buffer-dependent
        // ones are expanded by `post_my_flags`.
        if !text.contains("$[") && !text.contains("$(") {
            return text;
        }
        let num = |v: f64| compact(v, 3);
        let spec = |p: &Option<Polygon>| p.as_ref().map(|p| p.spec(3)).unwrap_or_default();
        let m = [
            ("CORE_POLY", spec(&self.core_poly)),
            ("SAVE_DIST", num(self.save_dist)),
            ("HALT_DIST", num(self.halt_dist)),
            ("SAVE_POLY", spec(&self.save_poly)),
            ("HALT_POLY", spec(&self.halt_poly)),
            ("SECS_IN_HALT_POLY", num(self.halt.secs_in())),
            ("SECS_OUT_HALT_POLY", num(self.halt.secs_out())),
            ("SECS_OUT_SAVE_POLY", num(self.secs_out_save_poly)),
        ];
        expand_list(&text, &m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ivp_functions::IvPDomain;

    fn domain() -> IvPDomain {
        IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").expect("domain")
    }

    #[test]
    fn params_defaults_and_refusals() {
        let mut b = OpRegionV24::new(BehaviorCore::new(KIND, domain()));
        assert_eq!(b.core().name(), "opregx");
        assert_eq!(b.set_param("save_dist", "2"), Ok(true));
        assert!(b.set_param("save_dist", "-1").is_err());
        assert!(b.set_param("recover_spd", "0").is_err());
        assert!(b.set_param("reset", "false").is_err());
        assert!(b.set_param("core_poly", "0,0:1,1").is_err());
        assert!(b.set_param("dynamic_region_var", "A B").is_err());
        assert_eq!(b.set_param("breached_poly_flag", "OUT = true"), Ok(true));
        assert_eq!(b.set_param("nonsense", "1"), Ok(false));
        assert_eq!(b.set_param("core_poly", "pts={0,0:10,0:10,10:0,10}"), Ok(true));
        assert!(b.update_region_polys());
        let save = b.save_poly().expect("save");
        assert!(save.contains(-1.5, 5.0) && !save.contains(-2.5, 5.0));
        assert!(b.halt_poly().is_none(), "halt_dist unset: no halt polygon");
    }

    #[test]
    fn macros_expand() {
        let mut b = OpRegionV24::new(BehaviorCore::new(KIND, domain()));
        b.set_param("save_dist", "2").expect("p");
        let s = b.expand_macros("d=$[SAVE_DIST],h=$(HALT_DIST)".to_string());
        assert_eq!(s, "d=2,h=-1");
    }
}
