//! pNodeReporter (vehicle side), sans IO: what it posts when (sim.md §4.1).
//!
//! Each iteration (4 Hz) it posts `NODE_REPORT_LOCAL` (the first one also as
//! `NODE_REPORT_LOCAL_FIRST`) once the record is valid (name, speed, heading and x/y or
//! lat/lon); during the nav grace period (60 s) a record with a position but without
//! speed/heading is posted too. Positions are whatever NAV_* were last received.
//!
//! Not modelled (deliberate): riders, platform reports, alt-nav (`_GT`) reports, JSON
//! reports, extrapolation pruning, MISSION_HASH odometry, blackout variance randomness
//! (the fixed `blackout_interval` is modelled).

use behaviors::geom::{angle360, rel_ang};
use behaviors::node_record::NodeRecord;

use crate::sim::NavOutput;

/// pNodeReporter configuration (`Default` = app defaults; [`ReporterConfig::mission`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ReporterConfig {
    /// Vehicle (community) name.
    pub name: String,
    /// `platform_type` ("unknown").
    pub platform_type: String,
    /// `platform_length` (0 → guessed from the type).
    pub platform_length: f64,
    /// `platform_color` ("").
    pub platform_color: String,
    /// `platform_group` ("").
    pub platform_group: String,
    /// `platform_vsource` ("").
    pub platform_vsource: String,
    /// `terse_reports` (false).
    pub terse_reports: bool,
    /// `coord_policy_global` (false).
    pub coord_policy_global: bool,
    /// `nohelm_threshold` (5 s).
    pub nohelm_threshold: f64,
    /// `nav_grace_period` (60 s; ≤ 0 = none).
    pub nav_grace_period: f64,
    /// `blackout_interval` (0).
    pub blackout_interval: f64,
    /// `node_report_output` ("NODE_REPORT_LOCAL").
    pub node_report_output: String,
    /// `report_cog` (false).
    pub report_cog: bool,
    /// `allow_color_change` (false).
    pub allow_color_change: bool,
}

impl Default for ReporterConfig {
    fn default() -> Self {
        Self {
            name: "unknown".into(),
            platform_type: "unknown".into(),
            platform_length: 0.0,
            platform_color: String::new(),
            platform_group: String::new(),
            platform_vsource: String::new(),
            terse_reports: false,
            coord_policy_global: false,
            nohelm_threshold: 5.0,
            nav_grace_period: 60.0,
            blackout_interval: 0.0,
            node_report_output: "NODE_REPORT_LOCAL".into(),
            report_cog: false,
            allow_color_change: false,
        }
    }
}

impl ReporterConfig {
    /// A rescue vehicle of the mission: type KAYAK, length 3, the given color.
    pub fn mission(name: &str, color: &str) -> Self {
        Self {
            name: name.into(),
            platform_type: "KAYAK".into(),
            platform_length: 3.0,
            platform_color: color.into(),
            ..Self::default()
        }
    }
}

/// pNodeReporter's length guess for a type when `platform_length` is 0.
pub fn reporter_length_for_type(vtype: &str) -> Option<f64> {
    match vtype.to_ascii_lowercase().as_str() {
        "kayak" | "mokai" | "auv" | "uuv" => Some(4.0),
        "cray" | "crayx" | "bcray" | "bcrayx" | "glider" | "heron" | "swimmer" | "buoy" => {
            Some(3.0)
        }
        "ship" => Some(8.0),
        "longship" => Some(15.0),
        "usv" | "smr" => Some(6.0),
        _ => None,
    }
}

/// One posted report.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReportPosted {
    /// True for the very first report (also posted as `<output>_FIRST`).
    pub first: bool,
}

/// The node reporter state.
#[derive(Debug, Clone)]
pub struct NodeReporter {
    cfg: ReporterConfig,
    record: NodeRecord,
    last_formed_xy: Option<(f64, f64)>,
    helm_lastmsg: f64,
    helm_status_primary: String,
    helm_status_standby: String,
    helm_mode: String,
    helm_allstop: String,
    reports_posted: u64,
    start_time: f64,
    last_post_time: f64,
    paused: bool,
}

impl NodeReporter {
    /// A reporter started at MOOS time `start_time`.
    pub fn new(cfg: ReporterConfig, start_time: f64) -> Self {
        let mut record = NodeRecord::new(cfg.name.clone());
        record.vtype = cfg.platform_type.clone();
        record.color = cfg.platform_color.clone();
        record.group = cfg.platform_group.clone();
        record.vsource = cfg.platform_vsource.clone();
        let len = if cfg.platform_length > 0.0 {
            cfg.platform_length
        } else {
            reporter_length_for_type(&cfg.platform_type).unwrap_or(0.0)
        };
        record.length = Some(len);
        record.coord_policy_global = cfg.coord_policy_global;
        Self {
            cfg,
            record,
            last_formed_xy: None,
            helm_lastmsg: -1.0,
            helm_status_primary: "unknown".into(),
            helm_status_standby: String::new(),
            helm_mode: "none".into(),
            helm_allstop: "unknown".into(),
            reports_posted: 0,
            start_time,
            last_post_time: -1.0,
            paused: false,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ReporterConfig {
        &self.cfg
    }

    /// The record being built from NAV_* mail.
    pub fn record(&self) -> &NodeRecord {
        &self.record
    }

    /// Number of reports posted.
    pub fn reports_posted(&self) -> u64 {
        self.reports_posted
    }

    /// NAV_X / NAV_Y.
    pub fn set_nav_xy(&mut self, x: f64, y: f64) {
        self.record.x = Some(x);
        self.record.y = Some(y);
    }

    /// NAV_LAT / NAV_LONG.
    pub fn set_nav_latlon(&mut self, lat: f64, lon: f64) {
        self.record.lat = Some(lat);
        self.record.lon = Some(lon);
    }

    /// NAV_SPEED.
    pub fn set_nav_speed(&mut self, v: f64) {
        self.record.speed = Some(v);
    }

    /// NAV_HEADING (stored as angle360).
    pub fn set_nav_heading(&mut self, h: f64) {
        self.record.heading = Some(angle360(h));
    }

    /// NAV_DEPTH.
    pub fn set_nav_depth(&mut self, d: f64) {
        self.record.depth = Some(d);
    }

    /// NAV_YAW (makes the report carry YAW).
    pub fn set_nav_yaw(&mut self, yaw: f64) {
        self.record.yaw = Some(yaw);
    }

    /// NAV_ALTITUDE.
    pub fn set_nav_altitude(&mut self, a: f64) {
        self.record.altitude = Some(a);
    }

    /// All NAV_* the simulator posts in one go (x, y, speed, heading, depth, altitude).
    pub fn set_nav(&mut self, nav: &NavOutput) {
        self.set_nav_xy(nav.x, nav.y);
        self.set_nav_speed(nav.speed);
        self.set_nav_heading(nav.heading);
        self.set_nav_depth(nav.depth);
        if let Some(a) = nav.altitude {
            self.set_nav_altitude(a);
        }
    }

    /// IVPHELM_SUMMARY at `now` (its `modes=` field becomes the mode in DRIVE).
    pub fn set_helm_summary(&mut self, summary: &str, now: f64) {
        self.helm_lastmsg = now;
        for part in summary.split(',') {
            if let Some((k, v)) = part.split_once('=') {
                if k.trim() == "modes" {
                    self.helm_mode = v.trim().to_string();
                }
            }
        }
    }

    /// IVPHELM_STATE at `now` (DRIVE, PARK, MALCONFIG, DISABLED; `+` / STANDBY variants).
    pub fn set_helm_state(&mut self, state: &str, now: f64) {
        self.helm_lastmsg = now;
        let s = state.trim();
        match s {
            "DRIVE" | "PARK" | "MALCONFIG" | "DISABLED" => self.helm_status_primary = s.into(),
            "DRIVE+" | "PARK+" | "MALCONFIG+" | "STANDBY" => self.helm_status_standby = s.into(),
            _ => {}
        }
        if s.starts_with("MALCONFIG") {
            self.helm_allstop = "n/a".into();
        }
    }

    /// IVPHELM_ALLSTOP at `now`.
    pub fn set_helm_allstop(&mut self, v: &str, now: f64) {
        self.helm_lastmsg = now;
        self.helm_allstop = v.to_string();
    }

    /// NODE_GROUP_UPDATE.
    pub fn set_group(&mut self, g: &str) {
        self.record.group = g.to_string();
    }

    /// NODE_COLOR_CHANGE (only if `allow_color_change`).
    pub fn set_color_change(&mut self, c: &str) {
        if self.cfg.allow_color_change {
            self.record.color = c.to_string();
        }
    }

    /// PNR_PAUSE.
    pub fn set_paused(&mut self, p: bool) {
        self.paused = p;
    }

    /// THRUST_MODE_REVERSE.
    pub fn set_thrust_mode_reverse(&mut self, r: bool) {
        self.record.thrust_mode_reverse = r;
    }

    /// Writes the MODE field into the record (allocation-free in the common case).
    fn update_mode(&mut self, now: f64) {
        let mode = &mut self.record.mode;
        mode.clear();
        if (now - self.helm_lastmsg) > self.cfg.nohelm_threshold {
            if self.helm_lastmsg > 0.0 {
                use std::fmt::Write as _;
                let _ = write!(mode, "NOHELM-{:.0}", now - self.helm_lastmsg);
            } else {
                mode.push_str("NOHELM-EVER");
            }
        } else {
            let mut status = self.helm_status_primary.as_str();
            if self.helm_status_standby == "DRIVE+" || self.helm_status_standby == "PARK+" {
                status = &self.helm_status_standby;
            }
            if (status == "DRIVE" || status == "DRIVE+")
                && self.helm_mode != "none"
                && !self.helm_mode.is_empty()
            {
                mode.push_str(&self.helm_mode);
            } else {
                mode.push_str(status);
            }
        }
    }

    /// One iteration at `now`. If a report is due, writes it into `out` (cleared first) and
    /// returns `Some`; post it as `config().node_report_output` (and `<output>_FIRST` when
    /// `first`).
    pub fn iterate_into(&mut self, now: f64, out: &mut String) -> Option<ReportPosted> {
        let time_to_post = self.last_post_time == -1.0
            || self.cfg.blackout_interval <= 0.0
            || (now - self.last_post_time) > self.cfg.blackout_interval;
        let in_grace =
            self.cfg.nav_grace_period > 0.0 && (now - self.start_time) < self.cfg.nav_grace_period;
        let ok_nav = self.record.is_valid() || in_grace;
        self.record.time = Some(now);
        let mut post = ok_nav && time_to_post;
        if !self.record.has_xy() && !self.record.has_latlon() && in_grace {
            post = false;
        }
        let mut result = None;
        if post {
            self.record.index = self.reports_posted;
            self.update_mode(now);
            self.record.allstop.clone_from(&self.helm_allstop);
            if !self.paused {
                out.clear();
                self.record.write_spec(out, self.cfg.terse_reports);
                result = Some(ReportPosted { first: self.reports_posted == 0 });
                self.reports_posted += 1;
            }
            self.last_post_time = now;
        }
        let xy = match (self.record.x, self.record.y) {
            (Some(x), Some(y)) => Some((x, y)),
            _ => None,
        };
        if self.cfg.report_cog {
            if let (Some((px, py)), Some((x, y))) = (self.last_formed_xy, xy) {
                // Applies to the *next* report, as in the original (cogRecord after posting).
                self.record.cog = Some(rel_ang(px, py, x, y));
            }
        }
        self.last_formed_xy = xy;
        self.record.load_warning.clear();
        result
    }

    /// Convenience: returns the report string if one is due.
    pub fn iterate(&mut self, now: f64) -> Option<(ReportPosted, String)> {
        let mut s = String::new();
        self.iterate_into(now, &mut s).map(|p| (p, s))
    }
}
