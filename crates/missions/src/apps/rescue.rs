//! uFldRescueMgr (`mmocic rescue`, shoreside): swimmers, rescue rolls and the game state
//! (sim.md §7).

use mission_files::config::{ConfigReader, FromProcessConfig};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::Message;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{flags, key, read_config, text, to_app_all, MailProblems, MissionContext};
use crate::rescue::{RescueConfig, RescueMgr};
use crate::swim_file::SwimFile;

/// The original's name.
pub const MOOS_NAME: &str = "uFldRescueMgr";

/// uFldRescueMgr's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct RescueAppConfig {
    /// The model's settings.
    pub rescue: RescueConfig,
    /// `swim_file` as written.
    pub swim_file: Option<String>,
    /// Seed of the rescue rolls and the id shuffle (ours; the original seeds from the clock).
    pub seed: u64,
}

impl FromProcessConfig for RescueAppConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = RescueConfig::default();
        let mut c = RescueConfig::default();
        // The original applies the range keys in file order with its setters' adjustments.
        for e in r.block().in_file_order() {
            let setter: fn(&mut RescueConfig, f64) = if e.is("rescue_rng_min") {
                RescueConfig::set_rescue_rng_min
            } else if e.is("rescue_rng_max") {
                RescueConfig::set_rescue_rng_max
            } else if e.is("rescue_rng_pd") {
                RescueConfig::set_rescue_rng_pd
            } else {
                continue;
            };
            match e.value.parse::<f64>() {
                Ok(v) if v.is_finite() => setter(&mut c, v),
                _ => r.error_at(e, format!("{}: '{}' is not a number", e.key, e.value)),
            }
        }
        for k in ["rescue_rng_min", "rescue_rng_max", "rescue_rng_pd"] {
            r.allow(k);
        }
        c.finish_flags = flags(r, "finish_flag");
        c.winner_flags = flags(r, "winner_flag");
        c.leader_flags = flags(r, "leader_flag");
        c.finish_upon_win = r.bool_or("finish_upon_win", d.finish_upon_win);
        c.max_game_duration = r.f64_or("max_game_duration", d.max_game_duration);
        for k in [
            "show_rescue_rng",
            "rescue_rng_transparency",
            "swimmer_color",
            "show_game_text",
            "game_text_x",
            "game_text_y",
            "verbose",
            "rescue_rng_color",
        ] {
            r.allow(k);
        }
        RescueAppConfig { rescue: c, swim_file: r.string("swim_file"), seed: r.u64_or("seed", 1) }
    }
}

/// uFldRescueMgr as a [`MoosApp`].
pub struct RescueApp {
    ctx: MissionContext,
    setup: Option<(RescueConfig, Option<SwimFile>, u64)>,
    mgr: Option<RescueMgr<ChaCha8Rng>>,
    problems: MailProblems,
}

const SUBSCRIPTIONS: &[&str] = &[
    "NODE_REPORT",
    "NODE_REPORT_LOCAL",
    "RESCUE_REQUEST",
    "SCOUT_REQUEST",
    "DEPLOY_ALL",
    "XSWIMMER_ALERT",
    "XFOUND_SWIMMER",
];

impl RescueApp {
    /// An app for a mission (`swim_file` resolves against the working directory, then the
    /// mission's folder).
    pub fn new(ctx: MissionContext) -> Self {
        RescueApp { ctx, setup: None, mgr: None, problems: MailProblems::default() }
    }

    /// The model, once created (first mail or iteration).
    pub fn model(&self) -> Option<&RescueMgr<ChaCha8Rng>> {
        self.mgr.as_ref()
    }

    /// Unusable mail so far.
    pub fn problems(&self) -> &MailProblems {
        &self.problems
    }

    fn ensure(&mut self, now: f64) -> Option<&mut RescueMgr<ChaCha8Rng>> {
        if self.mgr.is_none() {
            let (cfg, swim, seed) = self.setup.take()?;
            self.mgr =
                Some(RescueMgr::new(cfg, swim.as_ref(), now, ChaCha8Rng::seed_from_u64(seed)));
        }
        self.mgr.as_mut()
    }
}

impl MoosApp for RescueApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let c: RescueAppConfig = read_config(cfg)?;
        let swim = match &c.swim_file {
            Some(name) => {
                let path = self.ctx.resolve(name);
                let at = cfg.get("swim_file").map(|e| format!("{}: ", e.value_location));
                Some(SwimFile::load(&path).map_err(|e| AppError::Config {
                    location: at.unwrap_or_default(),
                    message: format!("swim_file {}: {e}", path.display()),
                })?)
            }
            None => {
                tracing::warn!("uFldRescueMgr: no swim_file, no swimmers until XSWIMMER_ALERT");
                None
            }
        };
        self.setup = Some((c.rescue, swim, c.seed));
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
            let Some(mgr) = self.mgr.as_mut() else { break };
            if k == "DEPLOY_ALL" {
                mgr.deploy_all(now);
                continue;
            }
            let Some(s) = text(m) else {
                if SUBSCRIPTIONS.contains(&k) {
                    self.problems.note(MOOS_NAME, k, "not a string");
                }
                continue;
            };
            let r = match k {
                "NODE_REPORT" | "NODE_REPORT_LOCAL" => {
                    mgr.handle_node_report(s).map_err(|e| e.to_string())
                }
                "RESCUE_REQUEST" => mgr.handle_rescue_request(s, now).map_err(|e| e.to_string()),
                "SCOUT_REQUEST" => mgr.handle_scout_request(s, now).map_err(|e| e.to_string()),
                "XSWIMMER_ALERT" => mgr.handle_xswimmer_alert(s, now).map_err(|e| e.to_string()),
                "XFOUND_SWIMMER" => mgr.handle_xfound_swimmer(s, now).map_err(|e| e.to_string()),
                _ => Ok(()),
            };
            if let Err(why) = r {
                self.problems.note(MOOS_NAME, k, why);
            }
        }
        self.mgr.as_mut().map(|m| to_app_all(m.take_postings())).unwrap_or_default()
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let Some(mgr) = self.ensure(now) else { return Vec::new() };
        mgr.iterate(now);
        to_app_all(mgr.take_postings())
    }
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = uFldRescueMgr\n{\n  AppTick   = 4\n  CommsTick = 4\n\n  \
     swim_file = mit_00.txt\n  \
     rescue_rng_min = 25       // mission 3\n  rescue_rng_max = 40       // mission 5\n  \
     rescue_rng_pd  = 0.5      // mission 1.0\n  \
     //finish_flag = RETURN_ALL = true\n  //winner_flag = WINNER = $[WINNER]\n  \
     //leader_flag = LEADER = $[LEADER]\n  finish_upon_win = false   // mission true\n  \
     max_game_duration = -1\n  \
     seed = 1                  // ours: the rescue rolls and the swimmer id shuffle\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    format!(
        "uFldRescueMgr (mmocic rescue): shoreside swimmer rescue manager\n\n\
         SUBSCRIPTIONS:\n  {}\n\n\
         PUBLICATIONS:\n  SWIMMER_ALERT_<VNAME> (string): x=,y=,id= of every registered swimmer\n  \
         RESCUED_SWIMMER, FOUND_SWIMMER (string): id=<NN>, finder=<vname>\n  \
         SCOUTED_SWIMMER_<VNAME>, RESCUE_REGION (string)\n  \
         UFRM_LEADER, UFRM_WINNER, UFRM_LOSER, UFRM_WINNER_GROUP, UFRM_LOSER_GROUP, \
         UFRM_FINISHED,\n  UFRM_WINNER_SCORE, UFRM_LOSER_SCORE, UFRM_DUR, UFRM_GAME_STATUS\n  \
         finish / winner / leader flags (e.g. RETURN_ALL = true)\n  \
         UFLDRESCUEMGR_STATUS (string): harness status every 2 s\n",
        SUBSCRIPTIONS.join(", ")
    )
}
