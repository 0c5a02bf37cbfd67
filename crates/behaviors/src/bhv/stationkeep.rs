//! BHV_StationKeep: hold position near a station point (moos-ivp `lib_behaviors-marine`).
//!
//! Parameters (defaults): `station_pt` / `point` (`x,y`), `center_activate` (false: on each
//! activation the station becomes the current position, held for `swing_time` seconds,
//! clipped to [0, 60]), `inner_radius` (4), `outer_radius` (15), `outer_speed` (1.2),
//! `extra_speed` / `transit_speed` (2.5, raised to `outer_speed` if lower),
//! `hibernation_radius` (`off` / −1: disabled), `visual_hints`.
//!
//! Each run iteration: ownship `NAV_X/NAV_Y` (missing: `BHV_ERROR`), the station update (a
//! pending centre is applied and that iteration keeps the previous distance), the distance
//! history (last 10 s), `DIST_TO_STATION`, the hibernation state machine (`PSKEEP_MODE`), the
//! desired speed (0 inside the inner radius or while hibernating, linear from 0 to
//! `outer_speed` between the radii, `extra_speed` beyond) and the objective: course ZAIC_PEAK
//! (summit = bearing to the station, base width 180, wrap) coupled 50/50 with a speed
//! ZAIC_PEAK (summit = desired speed, base width 0.4, utilities 0..25), pwt = `pwt`.
//! Without a station point: warning `STATION_POINT_NOT_SET`, no function. Circles are posted
//! as `VIEW_POLYGON` radial specs; `BHV_SETTINGS` after the parameters are complete.
//!
//! Quirk kept: a centre change sets the hibernation state to `hibernating` even when
//! hibernation is disabled, as the original does.

use std::collections::VecDeque;

use ivp_functions::builders::{couple, ZaicPeak};
use ivp_functions::IvPFunction;

use crate::behavior::{parse_f64, Behavior, BehaviorCore, HelmContext, ParamError};
use crate::geom::rel_ang;
use crate::info_buffer::InfoBuffer;
use crate::registry::Registry;
use crate::util::{fixed, parse_number};

/// The `.bhv` type name.
pub const KIND: &str = "BHV_StationKeep";

/// Register BHV_StationKeep in `reg`.
pub fn register(reg: &mut Registry) {
    reg.register(KIND, |core| Box::new(StationKeep::new(core)));
}

/// The station-keeping speed for a distance (the original's piecewise rule).
pub fn desired_speed(
    dist: f64,
    inner: f64,
    outer: f64,
    outer_speed: f64,
    extra_speed: f64,
    hibernating: bool,
) -> f64 {
    if hibernating || dist <= inner {
        0.0
    } else if dist < outer {
        (dist - inner) / (outer - inner) * outer_speed
    } else {
        extra_speed
    }
}

fn pos(param: &str, value: &str) -> Result<f64, ParamError> {
    let v = parse_f64(param, value)?;
    if v <= 0.0 {
        return Err(ParamError::bad(param, value, "must be > 0"));
    }
    Ok(v)
}

/// BHV_StationKeep.
pub struct StationKeep {
    core: BehaviorCore,
    station: (f64, f64),
    static_station: Option<(f64, f64)>,
    outer_radius: f64,
    inner_radius: f64,
    outer_speed: f64,
    extra_speed: f64,
    center_activate: bool,
    pskeep_radius: f64,
    pskeep_variable: String,
    swing_time: f64,
    hint_vertex_color: String,
    hint_edge_color: String,
    hint_vertex_size: f64,
    hint_edge_size: f64,
    // state
    center_pending: bool,
    station_set: bool,
    pskeep_state: PskeepState,
    transit_state: Transit,
    dist_to_station: f64,
    mark_time: f64,
    history: VecDeque<(f64, f64)>,
    last_speed: Option<f64>,
}

/// The hibernation state (posted upper-cased to `pskeep_variable`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PskeepState {
    /// No hibernation radius.
    Disabled,
    /// Inside the hibernation radius: no station keeping.
    Hibernating,
    /// Outside it: going back to the station.
    SeekingStation,
}

impl PskeepState {
    /// The original's name of the state.
    fn as_str(self) -> &'static str {
        match self {
            PskeepState::Disabled => "disabled",
            PskeepState::Hibernating => "hibernating",
            PskeepState::SeekingStation => "seeking_station",
        }
    }
}

/// Where the vehicle is on its way back to the station (the original's transit state).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Transit {
    Disabled,
    Hibernating,
    PendingProgressStart,
    NotedProgressStart,
    NotedProgressEnd,
}

impl StationKeep {
    /// A behavior around `core` with the original defaults (name `station_keep`).
    pub fn new(mut core: BehaviorCore) -> Self {
        let _ = core.set_name("station_keep");
        core.narrow_to_course_speed();
        core.add_info_vars("NAV_X, NAV_Y", false);
        StationKeep {
            core,
            station: (0.0, 0.0),
            static_station: None,
            outer_radius: 15.0,
            inner_radius: 4.0,
            outer_speed: 1.2,
            extra_speed: 2.5,
            center_activate: false,
            pskeep_radius: -1.0,
            pskeep_variable: "PSKEEP_MODE".to_string(),
            swing_time: 0.0,
            hint_vertex_color: String::new(),
            hint_edge_color: "light_blue".to_string(),
            hint_vertex_size: 1.0,
            hint_edge_size: 1.0,
            center_pending: false,
            station_set: false,
            pskeep_state: PskeepState::Disabled,
            transit_state: Transit::Disabled,
            dist_to_station: -1.0,
            mark_time: -1.0,
            history: VecDeque::new(),
            last_speed: None,
        }
    }

    /// The station point, once set.
    pub fn station(&self) -> Option<(f64, f64)> {
        self.station_set.then_some(self.station)
    }
    /// The hibernation state (`disabled`, `hibernating`, `seeking_station`).
    pub fn pskeep_state(&self) -> &'static str {
        self.pskeep_state.as_str()
    }
    /// The distance to the station used on the last iteration.
    pub fn dist_to_station(&self) -> f64 {
        self.dist_to_station
    }
    /// The desired speed of the last function.
    pub fn last_speed(&self) -> Option<f64> {
        self.last_speed
    }

    fn handle_hint(&mut self, hint: &str) {
        let (p, v) = hint.split_once('=').unwrap_or((hint, ""));
        let (p, v) = (p.trim().to_ascii_lowercase(), v.trim());
        match p.as_str() {
            "vertex_color" if !v.is_empty() => self.hint_vertex_color = v.to_string(),
            "edge_color" if !v.is_empty() => self.hint_edge_color = v.to_string(),
            "edge_size" => {
                if let Some(d) = parse_number(v) {
                    self.hint_edge_size = d;
                }
            }
            "vertex_size" => {
                if let Some(d) = parse_number(v) {
                    self.hint_vertex_size = d;
                }
            }
            _ => {}
        }
    }

    /// `updateInfoIn`: false without a position (error posted).
    fn update_info_in(&mut self, info: &InfoBuffer) -> bool {
        let now = info.now();
        let x = self.core.buffer_double(info, "NAV_X");
        let y = self.core.buffer_double(info, "NAV_Y");
        if self.mark_time == -1.0 {
            self.mark_time = now;
        }
        let (Some(x), Some(y)) = (x, y) else {
            self.core.post_error("No ownship X/Y info in info_buffer.");
            return false;
        };
        self.core.osx = x;
        self.core.osy = y;
        let mut ctr_changed = false;
        if self.center_pending {
            if self.center_activate {
                self.station = (x, y);
                self.station_set = true;
                ctr_changed = true;
                if now >= self.mark_time + self.swing_time {
                    self.center_pending = false;
                }
            } else if let Some(p) = self.static_station {
                self.station = p;
                self.station_set = true;
                self.center_pending = false;
                ctr_changed = true;
            }
        }
        if ctr_changed {
            self.pskeep_state = PskeepState::Hibernating;
            self.transit_state = Transit::Hibernating;
            return true;
        }
        self.dist_to_station = (x - self.station.0).hypot(y - self.station.1);
        self.history.push_front((self.dist_to_station, now));
        while self.history.back().is_some_and(|&(_, t)| now - t > 10.0) {
            self.history.pop_back();
        }
        true
    }

    /// Closing rate over the history if it spans more than 5 s (`None` otherwise).
    fn history_rate(&self) -> Option<f64> {
        let (nd, nt) = *self.history.front()?;
        let (od, ot) = *self.history.back()?;
        let dt = nt - ot;
        if dt <= 5.0 {
            return None;
        }
        Some((nd - od) / dt)
    }

    fn update_hibernation_state(&mut self) {
        if self.pskeep_state == PskeepState::Disabled {
            return;
        }
        let d = self.dist_to_station;
        if self.transit_state == Transit::PendingProgressStart {
            if d <= self.pskeep_radius && self.history_rate().is_some_and(|r| r <= 0.0) {
                self.history.clear();
                self.transit_state = Transit::NotedProgressStart;
            }
        } else if self.transit_state == Transit::NotedProgressStart
            && self.history_rate().is_some_and(|r| r >= 0.0)
        {
            self.transit_state = Transit::NotedProgressEnd;
        }
        if self.pskeep_state == PskeepState::Hibernating {
            if d > self.pskeep_radius {
                self.pskeep_state = PskeepState::SeekingStation;
                self.history.clear();
                self.transit_state = Transit::PendingProgressStart;
            }
            return;
        }
        if self.pskeep_state == PskeepState::SeekingStation
            && (d <= self.inner_radius
                || (self.transit_state == Transit::NotedProgressEnd && d <= self.pskeep_radius))
        {
            self.pskeep_state = PskeepState::Hibernating;
            self.transit_state = Transit::Hibernating;
            self.history.clear();
        }
    }

    fn post_station_message(&mut self, post: bool) {
        let mut base = format!(
            "radial:: x={},y={},source={}:{},pts=32",
            fixed(self.station.0, 1),
            fixed(self.station.1, 1),
            self.core.us(),
            self.core.name()
        );
        if self.hint_edge_size >= 0.0 {
            base.push_str(&format!(",edge_size={}", fixed(self.hint_edge_size, 5)));
        }
        if self.hint_vertex_size >= 0.0 {
            base.push_str(&format!(",vertex_size={}", fixed(self.hint_vertex_size, 5)));
        }
        if !self.hint_edge_color.is_empty() {
            base.push_str(&format!(",edge_color={}", self.hint_edge_color));
        }
        if !self.hint_vertex_color.is_empty() {
            base.push_str(&format!(",vertex_color={}", self.hint_vertex_color));
        }
        let us = self.core.us().to_string();
        let circle = |label: &str, r: f64| {
            let mut s = format!("{base},label={us}:station-keep-{label},radius={}", fixed(r, 1));
            if !post {
                s.push_str(",active=false");
            }
            s
        };
        let outer = circle("out", self.outer_radius);
        let inner = circle("in", self.inner_radius);
        let hiber = circle("hiber", self.pskeep_radius);
        self.core.post_message_keyed("VIEW_POLYGON", outer, "outer");
        if self.inner_radius < self.outer_radius || !post {
            self.core.post_message_keyed("VIEW_POLYGON", inner, "inner");
        }
        if self.pskeep_radius > self.outer_radius || !post {
            self.core.post_message_keyed("VIEW_POLYGON", hiber, "hiber");
        }
    }
}

impl Behavior for StationKeep {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        let value = value.trim();
        match param {
            "station_pt" | "point" => {
                let (l, r) = value.split_once(',').unwrap_or((value, ""));
                match (parse_number(l.trim()), parse_number(r.trim())) {
                    (Some(x), Some(y)) => {
                        self.static_station = Some((x, y));
                        self.center_pending = true;
                    }
                    _ => return Err(ParamError::bad(param, value, "expected x,y")),
                }
            }
            "hibernation_radius" => {
                if value.eq_ignore_ascii_case("off") || value == "-1" {
                    self.pskeep_state = PskeepState::Disabled;
                    self.pskeep_radius = -1.0;
                } else {
                    self.pskeep_radius = pos(param, value)?;
                    if self.pskeep_state == PskeepState::Disabled {
                        self.pskeep_state = PskeepState::Hibernating;
                    }
                }
            }
            "center_activate" => {
                self.center_activate = match value.to_ascii_lowercase().as_str() {
                    "true" => true,
                    "false" => false,
                    _ => return Err(ParamError::bad(param, value, "true or false")),
                };
                self.center_pending = true;
            }
            "outer_radius" => self.outer_radius = pos(param, value)?,
            "inner_radius" => self.inner_radius = pos(param, value)?,
            "outer_speed" => {
                self.outer_speed = pos(param, value)?;
                if self.extra_speed < self.outer_speed {
                    self.extra_speed = self.outer_speed;
                }
            }
            "swing_time" => self.swing_time = parse_f64(param, value)?.clamp(0.0, 60.0),
            "extra_speed" | "transit_speed" => self.extra_speed = pos(param, value)?,
            "visual_hints" => {
                for h in crate::util::split_quoted(value, ',') {
                    self.handle_hint(&h);
                }
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn on_set_param_complete(&mut self, _ctx: &HelmContext<'_>) {
        let (sx, sy) = self.static_station.unwrap_or((0.0, 0.0));
        let s = format!(
            "type=BHV_StationKeep,name={},x={},y={},inner_radius={},outer_radius={},hibernation_radius={},outer_speed={},center_activate={}",
            self.core.name(),
            fixed(sx, 2),
            fixed(sy, 2),
            fixed(self.inner_radius, 1),
            fixed(self.outer_radius, 1),
            fixed(self.pskeep_radius, 1),
            fixed(self.outer_speed, 1),
            self.center_activate
        );
        self.core.post_repeatable("BHV_SETTINGS", s);
    }

    fn on_run_to_idle_state(&mut self, _ctx: &HelmContext<'_>) {
        self.history.clear();
        self.post_station_message(false);
        if self.center_activate {
            self.center_pending = true;
        }
        self.mark_time = -1.0;
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        if !self.update_info_in(ctx.info) {
            return None;
        }
        self.core.post_message("DIST_TO_STATION", self.dist_to_station);
        if !self.station_set {
            self.core.post_warning("STATION_POINT_NOT_SET");
            self.post_station_message(false);
            return None;
        }
        if self.inner_radius > self.outer_radius {
            self.outer_radius = self.inner_radius;
        }
        self.update_hibernation_state();
        let var = self.pskeep_variable.clone();
        self.core.post_message(&var, self.pskeep_state.as_str().to_ascii_uppercase());
        self.post_station_message(true);
        let (x, y) = (self.core.osx, self.core.osy);
        let angle = rel_ang(x, y, self.station.0, self.station.1);
        let speed = desired_speed(
            self.dist_to_station,
            self.inner_radius,
            self.outer_radius,
            self.outer_speed,
            self.extra_speed,
            self.pskeep_state == PskeepState::Hibernating,
        );
        self.last_speed = Some(speed);
        let domain = self.core.domain.clone();
        let built = (|| {
            let mut s = ZaicPeak::new(&domain, "speed")?;
            s.set_summit(speed, 0)?;
            s.set_base_width(0.4, 0)?;
            s.set_peak_width(0.0, 0)?;
            s.set_summit_delta(0.0, 0)?;
            s.set_min_max_util(0.0, 25.0, 0)?;
            let spd = s.extract()?;
            let mut c = ZaicPeak::new(&domain, "course")?;
            c.set_summit(angle, 0)?;
            c.set_base_width(180.0, 0)?;
            c.set_value_wrap(true);
            let crs = c.extract()?;
            couple(crs, spd, 50.0, 50.0)
        })();
        match built {
            Ok(f) => Some(f.with_pwt(self.core.pwt())),
            Err(e) => {
                self.core.post_warning(&format!("Failure on the station-keep ZAICs: {e}"));
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_rule() {
        assert_eq!(desired_speed(3.0, 4.0, 15.0, 1.2, 2.5, false), 0.0);
        assert!((desired_speed(9.5, 4.0, 15.0, 1.2, 2.5, false) - 0.6).abs() < 1e-12);
        assert_eq!(desired_speed(15.0, 4.0, 15.0, 1.2, 2.5, false), 2.5);
        assert_eq!(desired_speed(50.0, 4.0, 15.0, 1.2, 2.5, true), 0.0);
    }
}
