//! pContactMgrV20 (`mmocic contacts`): contact ledger, alerts and summaries (behaviors.md §6).
//!
//! The ownship is the mission's `Community`.

use mission_files::config::{ConfigReader, FromProcessConfig};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::Message;

use super::{flags, key, num, read_config, text, to_app_all, MailProblems, MissionContext};
use crate::contact_mgr::{ContactMgr, ContactMgrConfig};

/// The original's name.
pub const MOOS_NAME: &str = "pContactMgrV20";

/// pContactMgrV20's configuration: the model's plus the static `alert`s.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactsConfig {
    /// The model's settings (ownship filled in from the mission).
    pub mgr: ContactMgrConfig,
    /// `alert = ...` lines (same syntax as BCM_ALERT_REQUEST), with where they were written.
    pub alerts: Vec<(String, String)>,
}

fn off_or_number(s: &str) -> Result<Option<f64>, String> {
    if s.eq_ignore_ascii_case("off") {
        return Ok(None);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(format!("'{s}' is neither a number nor off")),
    }
}

impl FromProcessConfig for ContactsConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = ContactMgrConfig::default();
        let mut decay = d.decay;
        if let Some(e) = r.entry("decay") {
            let parts: Vec<Option<f64>> =
                e.value.split(',').map(|p| p.trim().parse::<f64>().ok()).collect();
            match parts.as_slice() {
                [Some(a), Some(b)] if *a >= 0.0 && a <= b => decay = (*a, *b),
                _ => r.error_at(e, "decay must be START,END with 0 <= START <= END"),
            }
        }
        let reject_range = r.parse_with("reject_range", off_or_number).unwrap_or(d.reject_range);
        let recap_interval = r
            .parse_with("recap_interval", off_or_number)
            .map(|v| v.filter(|x| *x > 0.0))
            .unwrap_or(d.recap_interval);
        let retire_flags = flags(r, "retire_flag");
        let alerts = r
            .list("alert")
            .into_iter()
            .map(|e| (e.spaced.clone(), e.value_location.to_string()))
            .collect();
        for k in [
            "display_radii",
            "display_radii_id",
            "cpa_range_color",
            "contact_local_coords",
            "alert_range_color",
            "early_warning_time",
        ] {
            r.allow(k);
        }
        let mgr = ContactMgrConfig {
            ownship: String::new(),
            decay,
            contact_max_age: match r.f64("contact_max_age") {
                // pContactMgrV20: setPosDoubleOnString, else an unhandled-config warning
                // and the default stays.
                Some(v) if v <= 0.0 => {
                    if let Some(e) = r.block().get("contact_max_age") {
                        r.warn_at(e, format!("contact_max_age must be > 0, not '{}'", e.value));
                    }
                    d.contact_max_age
                }
                Some(v) => v,
                None => d.contact_max_age,
            },
            alert_verbose: r.bool_or("alert_verbose", d.alert_verbose),
            post_all_ranges: r.bool_or("post_all_ranges", d.post_all_ranges),
            post_closest_range: r.bool_or("post_closest_range", d.post_closest_range),
            hold_alerts_for_helm: r.bool_or("hold_alerts_for_helm", d.hold_alerts_for_helm),
            max_contacts: r.u64_or("max_contacts", d.max_contacts as u64) as usize,
            reject_range,
            recap_interval,
            max_retired_history: r
                .u64_or("max_retired_history", d.max_retired_history as u64)
                .clamp(1, 50) as usize,
            range_report_timeout: r.f64_or("range_report_timeout", d.range_report_timeout),
            range_report_maxsize: r.u64_or("range_report_maxsize", d.range_report_maxsize as u64)
                as usize,
            retire_flags,
            ledger: d.ledger,
        };
        ContactsConfig { mgr, alerts }
    }
}

/// pContactMgrV20 as a [`MoosApp`].
pub struct ContactsApp {
    ctx: MissionContext,
    mgr: Option<ContactMgr>,
    os: [Option<f64>; 4],
    problems: MailProblems,
}

const SUBSCRIPTIONS: &[&str] = &[
    "NODE_REPORT",
    "NAV_X",
    "NAV_Y",
    "NAV_HEADING",
    "NAV_SPEED",
    "BCM_ALERT_REQUEST",
    "BCM_REPORT_REQUEST",
    "IVPHELM_STATE",
];

impl ContactsApp {
    /// An app for a mission (ownship = its `Community`).
    pub fn new(ctx: MissionContext) -> Self {
        ContactsApp { ctx, mgr: None, os: [None; 4], problems: MailProblems::default() }
    }

    /// The model, once configured.
    pub fn model(&self) -> Option<&ContactMgr> {
        self.mgr.as_ref()
    }

    /// Unusable mail so far.
    pub fn problems(&self) -> &MailProblems {
        &self.problems
    }
}

impl MoosApp for ContactsApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let mut c: ContactsConfig = read_config(cfg)?;
        c.mgr.ownship = self.ctx.community.clone().ok_or_else(|| {
            AppError::config_plain("pContactMgrV20 needs the mission's Community (the ownship)")
        })?;
        let mut mgr = ContactMgr::new(c.mgr);
        for (a, at) in &c.alerts {
            mgr.handle_alert_request(a).map_err(|e| AppError::Config {
                location: format!("{at}: "),
                message: format!("alert: {e}"),
            })?;
        }
        self.mgr = Some(mgr);
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        SUBSCRIPTIONS.iter().map(|v| Subscription::var(*v, 0.0)).collect()
    }

    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting> {
        let Some(mgr) = self.mgr.as_mut() else { return Vec::new() };
        for m in mail {
            let k = key(m);
            let r = match k {
                "NAV_X" | "NAV_Y" | "NAV_HEADING" | "NAV_SPEED" => {
                    let i = ["NAV_X", "NAV_Y", "NAV_HEADING", "NAV_SPEED"]
                        .iter()
                        .position(|v| *v == k)
                        .unwrap_or(0);
                    match num(m) {
                        Some(v) => {
                            self.os[i] = Some(v);
                            if let [Some(x), Some(y), Some(h), Some(s)] = self.os {
                                mgr.set_ownship(x, y, h, s);
                            }
                            Ok(())
                        }
                        None => Err("not a number".to_string()),
                    }
                }
                "NODE_REPORT" | "BCM_ALERT_REQUEST" | "BCM_REPORT_REQUEST" | "IVPHELM_STATE" => {
                    match text(m) {
                        None => Err("not a string".to_string()),
                        Some(s) => match k {
                            "NODE_REPORT" => mgr.handle_node_report(s).map_err(|e| e.to_string()),
                            "BCM_ALERT_REQUEST" => {
                                mgr.handle_alert_request(s).map_err(|e| e.to_string())
                            }
                            "BCM_REPORT_REQUEST" => {
                                mgr.handle_report_request(s, now).map_err(|e| e.to_string())
                            }
                            _ => {
                                mgr.set_helm_state(s.trim());
                                Ok(())
                            }
                        },
                    }
                }
                _ => Ok(()),
            };
            if let Err(why) = r {
                self.problems.note(MOOS_NAME, k, why);
            }
        }
        to_app_all(mgr.take_postings())
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let Some(mgr) = self.mgr.as_mut() else { return Vec::new() };
        mgr.iterate(now);
        to_app_all(mgr.take_postings())
    }
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = pContactMgrV20\n{\n  AppTick   = 2\n  CommsTick = 2\n\n  \
     decay = 15,30               // mission 30,60\n  \
     contact_max_age = 60        // mission 35\n  \
     alert_verbose = false\n  post_all_ranges = false\n  post_closest_range = false\n  \
     hold_alerts_for_helm = false\n  max_contacts = 500\n  reject_range = 2000   // or off\n  \
     recap_interval = 1\n  max_retired_history = 5\n  range_report_timeout = 10\n  \
     range_report_maxsize = 20\n  \
     //alert = id=avd, var=CONTACT_INFO, val=\"name=$[VNAME] # contact=$[VNAME]\", \
     alert_range=20, cpa_range=30\n  \
     //retire_flag = RETIRED=$[CONTACT]\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    format!(
        "pContactMgrV20 (mmocic contacts): contact manager (ownship = Community)\n\n\
         SUBSCRIPTIONS:\n  {}\n\n\
         PUBLICATIONS:\n  alert on/off flags (e.g. CONTACT_INFO), ALERT_VERBOSE, CONTACTS_LIST, \
         CONTACTS_ALERTED,\n  CONTACTS_COUNT, CONTACTS_RETIRED, CONTACTS_RECAP, CONTACT_CLOSEST, \
         CONTACT_CLOSEST_TIME,\n  CONTACT_CLOSEST_RANGE, CONTACT_RANGES, <VAR> of BCM_REPORT_REQUEST, \
         retire flags\n  PCONTACTMGRV20_STATUS (string): harness status every 2 s\n",
        SUBSCRIPTIONS.join(", ")
    )
}
