//! uFldCollisionDetect (`mmocic collisions`, shoreside): the CPA monitor, ranking, flags and
//! totals (sim.md §6).

use std::collections::BTreeMap;

use mission_files::config::{ConfigReader, FromProcessConfig};
use mission_files::logic::{LogicCondition, Value as CondValue};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::{DataType, Message};

use super::{flags, key, read_config, text, to_app_all, MailProblems};
use crate::collision::{CollisionConfig, CollisionDetector};

/// The original's name.
pub const MOOS_NAME: &str = "uFldCollisionDetect";

/// uFldCollisionDetect's configuration.
#[derive(Debug, Clone)]
pub struct CollisionsAppConfig {
    /// The detector's settings.
    pub detector: CollisionConfig,
    /// `condition` lines (all must hold for events to be posted).
    pub conditions: Vec<LogicCondition>,
}

fn groups(r: &mut ConfigReader<'_>, key: &str) -> Vec<String> {
    let mut out = Vec::new();
    for e in r.list(key) {
        out.extend(
            e.value.split(',').map(|g| g.trim().to_ascii_lowercase()).filter(|g| !g.is_empty()),
        );
    }
    out
}

impl FromProcessConfig for CollisionsAppConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = CollisionConfig::default();
        let mut conditions = Vec::new();
        for e in r.list("condition") {
            match LogicCondition::parse(&e.spaced) {
                Ok(c) => conditions.push(c),
                Err(err) => r.error_at(e, format!("condition: {err}")),
            }
        }
        for k in [
            "pulse_render",
            "pulse_range",
            "pulse_duration",
            "encounter_rings",
            "post_closest_range",
            "post_closest_range_ever",
            "verbose",
            "collision_pulse_color",
            "near_miss_pulse_color",
        ] {
            r.allow(k);
        }
        let detector = CollisionConfig {
            collision_range: r.f64_or("collision_range", d.collision_range),
            near_miss_range: r.f64_or("near_miss_range", d.near_miss_range),
            encounter_range: r.f64_or("encounter_range", d.encounter_range),
            collision_flags: flags(r, "collision_flag"),
            near_miss_flags: flags(r, "near_miss_flag"),
            encounter_flags: flags(r, "encounter_flag"),
            report_all_encounters: r.bool_or("report_all_encounters", d.report_all_encounters),
            ignore_groups: groups(r, "ignore_group"),
            reject_groups: groups(r, "reject_group"),
            swing_range: d.swing_range,
        };
        CollisionsAppConfig { detector, conditions }
    }
}

/// uFldCollisionDetect as a [`MoosApp`].
pub struct CollisionsApp {
    det: Option<CollisionDetector>,
    conditions: Vec<LogicCondition>,
    vars: BTreeMap<String, CondValue>,
    problems: MailProblems,
}

impl Default for CollisionsApp {
    fn default() -> Self {
        Self::new()
    }
}

impl CollisionsApp {
    /// Unconfigured (configured in `on_startup`).
    pub fn new() -> Self {
        CollisionsApp {
            det: None,
            conditions: Vec::new(),
            vars: BTreeMap::new(),
            problems: MailProblems::default(),
        }
    }

    /// The detector, once configured.
    pub fn model(&self) -> Option<&CollisionDetector> {
        self.det.as_ref()
    }

    /// Unusable mail so far.
    pub fn problems(&self) -> &MailProblems {
        &self.problems
    }
}

impl MoosApp for CollisionsApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let c: CollisionsAppConfig = read_config(cfg)?;
        self.det = Some(CollisionDetector::new(c.detector));
        self.conditions = c.conditions;
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        let mut v = vec![Subscription::var("NODE_REPORT", 0.0)];
        for c in &self.conditions {
            for n in c.var_names() {
                if !v.iter().any(|s| matches!(s, Subscription::Var { name, .. } if *name == n)) {
                    v.push(Subscription::var(n, 0.0));
                }
            }
        }
        v
    }

    fn on_new_mail(&mut self, mail: &[Message], _now: f64) -> Vec<Posting> {
        let Some(det) = self.det.as_mut() else { return Vec::new() };
        for m in mail {
            let k = key(m);
            if k == "NODE_REPORT" {
                let r = match text(m) {
                    Some(s) => det.handle_node_report(s).map_err(|e| e.to_string()),
                    None => Err("not a string".into()),
                };
                if let Err(why) = r {
                    self.problems.note(MOOS_NAME, k, why);
                }
            }
            if !self.conditions.is_empty() {
                let v = if m.data_type == DataType::Double {
                    CondValue::Num(m.dval)
                } else {
                    CondValue::Str(String::from_utf8_lossy(&m.sval).into_owned())
                };
                self.vars.insert(k.to_string(), v);
            }
        }
        Vec::new()
    }

    fn iterate(&mut self, _now: f64) -> Vec<Posting> {
        let Some(det) = self.det.as_mut() else { return Vec::new() };
        let ok = self.conditions.iter().all(|c| c.eval(&self.vars));
        det.iterate(ok);
        to_app_all(det.take_postings())
    }
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = uFldCollisionDetect\n{\n  AppTick   = 4\n  CommsTick = 4\n\n  \
     collision_range = 3       // mission 4\n  near_miss_range = 6       // mission 8\n  \
     encounter_range = 20\n  \
     //collision_flag = COLLISION = $CPA\n  \
     //near_miss_flag = NEAR_MISS = vname1=$V1,vname2=$V2,cpa=$CPA\n  \
     //encounter_flag = ENCOUNTER = $CPA\n  \
     report_all_encounters = false\n  //ignore_group = blue\n  //reject_group = red\n  \
     //condition = DEPLOY_ALL = true\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    "uFldCollisionDetect (mmocic collisions): shoreside collision / near-miss detector\n\n\
     SUBSCRIPTIONS:\n  NODE_REPORT (string); the variables of `condition` lines\n\n\
     PUBLICATIONS:\n  COLLISION_TOTAL, NEAR_MISS_TOTAL, ENCOUNTER_TOTAL (double)\n  \
     UCD_REPORT (string): cpa=,vname1=,vname2=,rank=,alpha=,beta=,ptype=,xtype=\n  \
     collision / near-miss / encounter flags (e.g. COLLISION = <cpa>)\n  \
     UFLDCOLLISIONDETECT_STATUS (string): harness status every 2 s\n"
        .to_string()
}
