//! pNodeReporter (`mmocic report`): `NODE_REPORT_LOCAL` every iteration (sim.md §4.1).
//!
//! The vehicle name is the mission's `Community`.

use mission_files::config::{ConfigReader, FromProcessConfig};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::Message;

use super::{boolean, key, num, read_config, text, MailProblems, MissionContext};
use crate::node_reporter::{NodeReporter, ReporterConfig};

/// The original's name.
pub const MOOS_NAME: &str = "pNodeReporter";

impl FromProcessConfig for ReporterConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = ReporterConfig::default();
        let group = match r.string("platform_group") {
            Some(g) => g,
            None => r.string_or("group", &d.platform_group),
        };
        for k in ["crossfill_policy", "alt_nav_prefix", "alt_nav_name", "rider", "json_report"] {
            r.allow(k);
        }
        let c = ReporterConfig {
            name: d.name.clone(),
            platform_type: r.string_or("platform_type", &d.platform_type),
            platform_length: r.f64_or("platform_length", d.platform_length),
            platform_color: r.string_or("platform_color", &d.platform_color),
            platform_group: group,
            platform_vsource: r.string_or("platform_vsource", &d.platform_vsource),
            terse_reports: r.bool_or("terse_reports", d.terse_reports),
            coord_policy_global: r.bool_or("coord_policy_global", d.coord_policy_global),
            nohelm_threshold: r.f64_or("nohelm_threshold", d.nohelm_threshold),
            nav_grace_period: r.f64_or("nav_grace_period", d.nav_grace_period),
            blackout_interval: r.f64_or("blackout_interval", d.blackout_interval),
            node_report_output: r.string_or("node_report_output", &d.node_report_output),
            report_cog: r.bool_or("report_cog", d.report_cog),
            allow_color_change: r.bool_or("allow_color_change", d.allow_color_change),
        };
        if let Some(e) = r.entry("blackout_variance") {
            if e.value.parse::<f64>().map(|v| v != 0.0).unwrap_or(true) {
                r.warn_at(e, "blackout_variance is not modelled (fixed blackout_interval only)");
            }
        }
        if let Some(e) = r.entry("paused") {
            r.warn_at(e, "paused: use PNR_PAUSE mail");
        }
        c
    }
}

/// pNodeReporter as a [`MoosApp`].
pub struct ReportApp {
    ctx: MissionContext,
    cfg: Option<ReporterConfig>,
    model: Option<NodeReporter>,
    buf: String,
    xy: [Option<f64>; 2],
    latlon: [Option<f64>; 2],
    problems: MailProblems,
}

const SUBSCRIPTIONS: &[&str] = &[
    "NAV_X",
    "NAV_Y",
    "NAV_LAT",
    "NAV_LONG",
    "NAV_SPEED",
    "NAV_HEADING",
    "NAV_DEPTH",
    "NAV_YAW",
    "NAV_ALTITUDE",
    "IVPHELM_SUMMARY",
    "IVPHELM_STATE",
    "IVPHELM_ALLSTOP",
    "THRUST_MODE_REVERSE",
    "NODE_GROUP_UPDATE",
    "NODE_COLOR_CHANGE",
    "PNR_PAUSE",
];

impl ReportApp {
    /// An app for a mission (the vehicle name is its `Community`).
    pub fn new(ctx: MissionContext) -> Self {
        ReportApp {
            ctx,
            cfg: None,
            model: None,
            buf: String::new(),
            xy: [None; 2],
            latlon: [None; 2],
            problems: Default::default(),
        }
    }

    /// The model, once created (first mail or iteration).
    pub fn model(&self) -> Option<&NodeReporter> {
        self.model.as_ref()
    }

    /// Unusable mail so far.
    pub fn problems(&self) -> &MailProblems {
        &self.problems
    }

    fn ensure(&mut self, now: f64) -> Option<&mut NodeReporter> {
        if self.model.is_none() {
            let c = self.cfg.clone()?;
            self.model = Some(NodeReporter::new(c, now));
        }
        self.model.as_mut()
    }
}

impl MoosApp for ReportApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let mut c: ReporterConfig = read_config(cfg)?;
        // Deviation: the original runs on as "unknown" without a Community; the name is what
        // every receiver keys contacts on, so a missing one is refused.
        c.name = self.ctx.community.clone().ok_or_else(|| {
            AppError::config_plain("pNodeReporter needs the mission's Community (the vehicle name)")
        })?;
        self.cfg = Some(c);
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        SUBSCRIPTIONS.iter().map(|v| Subscription::var(*v, 0.0)).collect()
    }

    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting> {
        if self.ensure(now).is_none() {
            return Vec::new();
        }
        for m in mail {
            let k = key(m);
            let (t, n, b) = (text(m).map(str::to_string), num(m), boolean(m));
            let mut bad: Option<&str> = None;
            let Some(rep) = self.model.as_mut() else { break };
            match k {
                "NAV_X" | "NAV_Y" | "NAV_LAT" | "NAV_LONG" | "NAV_SPEED" | "NAV_HEADING"
                | "NAV_DEPTH" | "NAV_YAW" | "NAV_ALTITUDE" => match n {
                    Some(v) => match k {
                        // The record takes coordinates in pairs: a pair is set once both
                        // halves have arrived (a report needs both anyway).
                        "NAV_X" | "NAV_Y" => {
                            let i = usize::from(k == "NAV_Y");
                            self.xy[i] = Some(v);
                            if let [Some(x), Some(y)] = self.xy {
                                rep.set_nav_xy(x, y);
                            }
                        }
                        "NAV_LAT" | "NAV_LONG" => {
                            let i = usize::from(k == "NAV_LONG");
                            self.latlon[i] = Some(v);
                            if let [Some(lat), Some(lon)] = self.latlon {
                                rep.set_nav_latlon(lat, lon);
                            }
                        }
                        "NAV_SPEED" => rep.set_nav_speed(v),
                        "NAV_HEADING" => rep.set_nav_heading(v),
                        "NAV_DEPTH" => rep.set_nav_depth(v),
                        "NAV_YAW" => rep.set_nav_yaw(v),
                        _ => rep.set_nav_altitude(v),
                    },
                    None => bad = Some("not a number"),
                },
                "IVPHELM_SUMMARY" | "IVPHELM_STATE" | "IVPHELM_ALLSTOP" | "NODE_GROUP_UPDATE"
                | "NODE_COLOR_CHANGE" => match t {
                    Some(s) => match k {
                        "IVPHELM_SUMMARY" => rep.set_helm_summary(&s, now),
                        "IVPHELM_STATE" => rep.set_helm_state(&s, now),
                        "IVPHELM_ALLSTOP" => rep.set_helm_allstop(&s, now),
                        "NODE_GROUP_UPDATE" => rep.set_group(&s),
                        _ => rep.set_color_change(&s),
                    },
                    None => bad = Some("not a string"),
                },
                "PNR_PAUSE" | "THRUST_MODE_REVERSE" => match b {
                    Some(v) if k == "PNR_PAUSE" => rep.set_paused(v),
                    Some(v) => rep.set_thrust_mode_reverse(v),
                    None => bad = Some("not a boolean"),
                },
                _ => {}
            }
            if let Some(why) = bad {
                self.problems.note(MOOS_NAME, k, why);
            }
        }
        Vec::new()
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let mut buf = std::mem::take(&mut self.buf);
        let Some(rep) = self.ensure(now) else { return Vec::new() };
        let out = match rep.iterate_into(now, &mut buf) {
            Some(p) => {
                let var = rep.config().node_report_output.clone();
                let mut v = Vec::with_capacity(2);
                if p.first {
                    v.push(Posting::notify(format!("{var}_FIRST"), buf.clone()));
                }
                v.push(Posting::notify(var, buf.clone()));
                v
            }
            None => Vec::new(),
        };
        self.buf = buf;
        out
    }
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = pNodeReporter\n{\n  AppTick   = 4\n  CommsTick = 4\n\n  \
     platform_type   = KAYAK          // default unknown\n  \
     platform_length = 3              // 0: guessed from the type\n  \
     platform_color  = yellow\n  platform_group  = grp\n  platform_vsource =\n  \
     terse_reports   = false\n  coord_policy_global = false\n  \
     nohelm_threshold = 5\n  nav_grace_period = 60\n  blackout_interval = 0\n  \
     node_report_output = NODE_REPORT_LOCAL\n  report_cog = false\n  \
     allow_color_change = false\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    format!(
        "pNodeReporter (mmocic report): node reports of this vehicle (name = Community)\n\n\
         SUBSCRIPTIONS:\n  {}\n\n\
         PUBLICATIONS:\n  NODE_REPORT_LOCAL (string): every iteration once the record is valid \
         (node_report_output)\n  NODE_REPORT_LOCAL_FIRST (string): the first report\n  \
         PNODEREPORTER_STATUS (string): harness status every 2 s\n",
        SUBSCRIPTIONS.join(", ")
    )
}
