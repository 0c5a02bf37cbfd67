//! uFldNodeComms (`mmocic comms`, shoreside): node reports and node messages between vehicles
//! (sim.md §5).

use mission_files::config::{ConfigReader, FromProcessConfig};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::Message;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{key, read_config, text, to_app_all, MailProblems, MissionContext};
use crate::comms::{CommsConfig, CommsMode, MessageConfig, MessageQueue, NodeComms};
use crate::geodesy::Geodesy;

/// The original's name.
pub const MOOS_NAME: &str = "uFldNodeComms";

/// uFldNodeComms' configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct CommsAppConfig {
    /// Report relay.
    pub comms: CommsConfig,
    /// Message relay.
    pub messages: MessageConfig,
    /// Seed of `drop_percentage`'s draws (ours; the original uses `rand()` unseeded).
    pub seed: u64,
    /// `stealth = vname=,stealth=` / `earange = vname=,earange=` lines.
    pub stealth: Vec<String>,
    /// See `stealth`.
    pub earange: Vec<String>,
}

impl FromProcessConfig for CommsAppConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = CommsConfig::default();
        let comms_range = r
            .parse_with("comms_range", |s| {
                if s.eq_ignore_ascii_case("nolimit") || s.eq_ignore_ascii_case("unlimited") {
                    return Ok(None);
                }
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() && v < 0.0 => Ok(None),
                    Ok(v) if v.is_finite() => Ok(Some(v)),
                    _ => Err(format!("'{s}' is neither a number nor nolimit")),
                }
            })
            .unwrap_or(d.comms_range);
        let mode = match r.one_of("relay_mode", &["faithful", "ideal"]) {
            Some("ideal") => CommsMode::Ideal,
            _ => CommsMode::Faithful,
        };
        let dm = MessageConfig::default();
        for k in [
            "view_node_rpt_pulses",
            "pulse_duration",
            "shared_node_reports",
            "verbose",
            "debug",
            "apply_groups_to_msgs",
            "pulse_color",
        ] {
            r.allow(k);
        }
        let comms = CommsConfig {
            comms_range,
            critical_range: r.f64_or("critical_range", d.critical_range),
            stale_time: r.f64_or("stale_time", d.stale_time),
            groups: r.bool_or("groups", d.groups),
            drop_percentage: r.f64_in("drop_percentage", d.drop_percentage, 0.0..=100.0),
            min_rpt_interval: r.f64_or("min_rpt_interval", d.min_rpt_interval),
            mode,
        };
        let messages = MessageConfig {
            min_msg_interval: r.f64_or("min_msg_interval", dm.min_msg_interval),
            max_msg_length: r.u64_or("max_msg_length", dm.max_msg_length as u64) as usize,
        };
        let stealth = r.list("stealth").into_iter().map(|e| e.value.clone()).collect();
        let earange = r.list("earange").into_iter().map(|e| e.value.clone()).collect();
        CommsAppConfig { comms, messages, seed: r.u64_or("seed", 1), stealth, earange }
    }
}

/// uFldNodeComms as a [`MoosApp`].
pub struct CommsApp {
    ctx: MissionContext,
    relay: Option<NodeComms<ChaCha8Rng>>,
    queue: MessageQueue,
    out: Vec<crate::posting::Posting>,
    problems: MailProblems,
}

const SUBSCRIPTIONS: &[&str] = &["NODE_REPORT", "NODE_MESSAGE", "UNC_STEALTH", "UNC_EARANGE"];

impl CommsApp {
    /// An app for a mission (its geodesy fills LAT/LON of relayed reports).
    pub fn new(ctx: MissionContext) -> Self {
        CommsApp {
            ctx,
            relay: None,
            queue: MessageQueue::default(),
            out: Vec::new(),
            problems: MailProblems::default(),
        }
    }

    /// The relay, once configured.
    pub fn model(&self) -> Option<&NodeComms<ChaCha8Rng>> {
        self.relay.as_ref()
    }

    /// Unusable mail so far.
    pub fn problems(&self) -> &MailProblems {
        &self.problems
    }
}

impl MoosApp for CommsApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let c: CommsAppConfig = read_config(cfg)?;
        // Deviation: without LatOrigin/LongOrigin the original cannot fill LAT/LON; we use the
        // alpha_learn origin so relayed reports keep the mission's format.
        let geo = self.ctx.geodesy.unwrap_or_else(Geodesy::mission);
        let mut relay = NodeComms::new(c.comms, geo, ChaCha8Rng::seed_from_u64(c.seed));
        for s in &c.stealth {
            relay.handle_stealth(s).map_err(|e| AppError::config_plain(format!("stealth: {e}")))?;
        }
        for s in &c.earange {
            relay.handle_earange(s).map_err(|e| AppError::config_plain(format!("earange: {e}")))?;
        }
        self.relay = Some(relay);
        self.queue = MessageQueue::new(c.messages);
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        SUBSCRIPTIONS.iter().map(|v| Subscription::var(*v, 0.0)).collect()
    }

    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting> {
        let Some(relay) = self.relay.as_mut() else { return Vec::new() };
        for m in mail {
            let k = key(m);
            let Some(s) = text(m) else {
                if SUBSCRIPTIONS.contains(&k) {
                    self.problems.note(MOOS_NAME, k, "not a string");
                }
                continue;
            };
            let r = match k {
                "NODE_REPORT" => relay.handle_node_report(s, now).map_err(|e| e.to_string()),
                "NODE_MESSAGE" => self.queue.handle_node_message(s).map_err(|e| e.to_string()),
                "UNC_STEALTH" => relay.handle_stealth(s).map_err(|e| e.to_string()),
                "UNC_EARANGE" => relay.handle_earange(s).map_err(|e| e.to_string()),
                _ => Ok(()),
            };
            if let Err(why) = r {
                self.problems.note(MOOS_NAME, k, why);
            }
        }
        Vec::new()
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let Some(relay) = self.relay.as_mut() else { return Vec::new() };
        self.out.clear();
        relay.iterate_into(now, &mut self.out);
        relay.relay_messages(now, &mut self.queue, &mut self.out);
        to_app_all(std::mem::take(&mut self.out))
    }
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = uFldNodeComms\n{\n  AppTick   = 2\n  CommsTick = 2\n\n  \
     comms_range    = 100      // mission 500; nolimit or negative: unlimited, 0: never\n  \
     critical_range = 30       // mission 40: always delivered within it\n  \
     stale_time     = 5\n  groups         = false\n  drop_percentage = 0\n  \
     min_rpt_interval = -1     // off\n  min_msg_interval = 30    // mission 0\n  \
     max_msg_length = 1000\n  //stealth = vname=abe1, stealth=0.8\n  \
     //earange = vname=abe2, earange=1.5\n  \
     relay_mode = faithful     // ours: ideal = every report to everyone\n  \
     seed = 1                  // ours: drop_percentage draws\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    format!(
        "uFldNodeComms (mmocic comms): shoreside relay of node reports and messages\n\n\
         SUBSCRIPTIONS:\n  {}\n\n\
         PUBLICATIONS:\n  NODE_REPORT_<VNAME> (string): the other vehicles' latest reports\n  \
         NODE_MESSAGE_<VNAME> (string): relayed node messages\n  \
         UFLDNODECOMMS_STATUS (string): harness status every 2 s\n",
        SUBSCRIPTIONS.join(", ")
    )
}
