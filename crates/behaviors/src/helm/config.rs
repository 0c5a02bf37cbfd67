//! The pHelmIvP configuration block (helm.md §2).

use std::collections::BTreeMap;
use std::fmt;

use ivp_functions::IvPDomain;
use mission_files::moos::{MoosFile, ProcessConfig};
use mission_files::Location;

use crate::util::{is_number, parse_bool, parse_number};

/// A configuration problem. Any warning puts the helm in MALCONFIG (it never drives).
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigWarning {
    /// Where (the parameter line), if known.
    pub location: Option<Location>,
    /// What.
    pub message: String,
}

impl fmt::Display for ConfigWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(l) => write!(f, "{l}: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

/// Helm configuration (defaults as pHelmIvP).
#[derive(Debug, Clone, PartialEq)]
pub struct HelmConfig {
    /// The decision domain (in pHelmIvP order: reverse declaration order, helm.md §2).
    pub domain: IvPDomain,
    /// Domain variables marked `optional`.
    pub optional_vars: Vec<String>,
    /// `behaviors = FILE` entries (file order, duplicates dropped).
    pub behavior_files: Vec<String>,
    /// `start_engaged` / `start_in_drive` / `active_start`.
    pub start_engaged: bool,
    /// `allow_park` (default true).
    pub allow_park: bool,
    /// `park_on_allstop`.
    pub park_on_allstop: bool,
    /// `other_override_var`.
    pub other_override_var: Option<String>,
    /// `ok_skew` seconds; `None` = `any` (no check). Default 60.
    pub ok_skew: Option<f64>,
    /// `node_skew = vname,secs`.
    pub node_skews: BTreeMap<String, f64>,
    /// `goals_mandatory`.
    pub goals_mandatory: bool,
    /// `helm_alias`.
    pub helm_alias: Option<String>,
    /// `helm_prefix`: prepended to every DESIRED_* decision posting.
    pub helm_prefix: String,
    /// `standby` threshold (a standby helm when set).
    pub standby: Option<f64>,
    /// `hold_on_app(s)`.
    pub hold_on_apps: Vec<String>,
    /// `nav_grace` seconds (default 5).
    pub nav_grace: f64,
    /// `contact_max_age` seconds, 10..1800 (default 45).
    pub contact_max_age: f64,
    /// `seed_random` (accepted; the Rust helm has no global RNG).
    pub seed_random: bool,
    /// `verbose`.
    pub verbose: String,
    /// The MOOS app name of this helm (source of its own postings), default `pHelmIvP`.
    pub app_name: String,
    /// The MOOS community (ownship name).
    pub community: String,
    /// Rust-only knob (not a pHelmIvP parameter; MOOS-IvP `BehaviorSet::m_report_ipf`): encode
    /// and post `BHV_IPF` packets. Default true; training rollouts may turn it off.
    pub post_ipfs: bool,
    /// Configuration warnings (MALCONFIG if any).
    pub warnings: Vec<ConfigWarning>,
}

impl Default for HelmConfig {
    fn default() -> Self {
        HelmConfig {
            domain: IvPDomain::new(),
            optional_vars: Vec::new(),
            behavior_files: Vec::new(),
            start_engaged: false,
            allow_park: true,
            park_on_allstop: false,
            other_override_var: None,
            ok_skew: Some(60.0),
            node_skews: BTreeMap::new(),
            goals_mandatory: false,
            helm_alias: None,
            helm_prefix: String::new(),
            standby: None,
            hold_on_apps: Vec::new(),
            nav_grace: 5.0,
            contact_max_age: 45.0,
            seed_random: true,
            verbose: "verbose".to_string(),
            app_name: "pHelmIvP".to_string(),
            community: String::new(),
            post_ipfs: true,
            warnings: Vec::new(),
        }
    }
}

impl HelmConfig {
    /// Defaults with the given domain and community.
    pub fn new(domain: IvPDomain, community: &str) -> Self {
        HelmConfig { domain, community: community.to_string(), ..Self::default() }
    }

    /// Read the `pHelmIvP` block (or `app`) of a mission file, including the LatOrigin /
    /// LongOrigin and Community globals. Problems become [`ConfigWarning`]s.
    pub fn from_moos(file: &MoosFile, app: &str) -> HelmConfig {
        let mut cfg = match file.process_config(app) {
            Some(pc) => HelmConfig::from_process_config(pc),
            None => {
                let mut c = HelmConfig::default();
                c.warnings.push(ConfigWarning {
                    location: None,
                    message: format!("no ProcessConfig = {app} block"),
                });
                c
            }
        };
        cfg.app_name = app.to_string();
        if let Some(c) = file.community() {
            cfg.community = c.to_string();
        }
        for key in ["LatOrigin", "LongOrigin"] {
            match file.global(key) {
                Some(e) if is_number(&e.value) => {}
                Some(e) => cfg.warnings.push(ConfigWarning {
                    location: Some(e.value_location.clone()),
                    message: format!("{key} is not a number: '{}'", e.value),
                }),
                None => cfg
                    .warnings
                    .push(ConfigWarning { location: None, message: format!("{key} is missing") }),
            }
        }
        cfg
    }

    /// Parse a `ProcessConfig` block. Entries are consumed in the order the MOOS reader hands
    /// them to apps (reverse file order, blanks removed), hence the reversed domain order.
    pub fn from_process_config(pc: &ProcessConfig) -> HelmConfig {
        let mut cfg = HelmConfig::default();
        for e in &pc.entries {
            let param = e.key.to_ascii_uppercase();
            let value = e.value.as_str();
            let ok = cfg.apply(&param, value);
            if !ok {
                cfg.warnings.push(ConfigWarning {
                    location: Some(e.location.clone()),
                    message: format!("unhandled pHelmIvP parameter: {}={}", e.key, e.value),
                });
            }
        }
        cfg
    }

    fn set_bool(target: &mut bool, value: &str) -> bool {
        match parse_bool(*target, value) {
            Some(b) => {
                *target = b;
                true
            }
            None => false,
        }
    }

    /// Apply one parameter (upper-case name); false if not handled.
    pub fn apply(&mut self, param: &str, value: &str) -> bool {
        match param {
            "BEHAVIORS" => {
                if self.behavior_files.iter().any(|f| f == value) {
                    return false;
                }
                self.behavior_files.push(value.to_string());
                true
            }
            "OK_SKEW" => {
                if value.eq_ignore_ascii_case("any") {
                    self.ok_skew = None;
                    true
                } else {
                    match parse_number(value) {
                        Some(v) if v >= 0.0 => {
                            self.ok_skew = Some(v);
                            true
                        }
                        _ => false,
                    }
                }
            }
            "VERBOSE" => match value.to_ascii_lowercase().as_str() {
                v @ ("verbose" | "true" | "terse" | "false" | "quiet") => {
                    self.verbose = v.to_string();
                    true
                }
                _ => false,
            },
            "ACTIVE_START" | "START_ENGAGED" | "START_INDRIVE" | "START_IN_DRIVE" => {
                Self::set_bool(&mut self.start_engaged, value)
            }
            "SEED_RANDOM" => Self::set_bool(&mut self.seed_random, value),
            "GOALS_MANDATORY" => Self::set_bool(&mut self.goals_mandatory, value),
            "ALLOW_PARK" => Self::set_bool(&mut self.allow_park, value),
            "PARK_ON_ALLSTOP" => Self::set_bool(&mut self.park_on_allstop, value),
            "HELM_ALIAS" if !value.is_empty() && !value.contains(char::is_whitespace) => {
                self.helm_alias = Some(value.to_string());
                true
            }
            "HELM_PREFIX" if !value.is_empty() && !value.contains(char::is_whitespace) => {
                self.helm_prefix = value.to_string();
                true
            }
            "OTHER_OVERRIDE_VAR" if !value.is_empty() && !value.contains(char::is_whitespace) => {
                self.other_override_var = Some(value.to_string());
                true
            }
            "STANDBY" => match parse_number(value) {
                Some(v) if v > 0.0 => {
                    self.standby = Some(v);
                    true
                }
                _ => false,
            },
            "NODE_SKEW" => {
                let (name, secs) = crate::util::bite(value, ',');
                match parse_number(secs) {
                    Some(s) if !name.is_empty() && !self.node_skews.contains_key(name) => {
                        self.node_skews.insert(name.to_string(), s);
                        true
                    }
                    _ => false,
                }
            }
            "HOLD_ON_APP" | "HOLD_ON_APPS" => {
                for app in value.split(',') {
                    let app = app.trim();
                    if app.is_empty()
                        || app.contains(char::is_whitespace)
                        || self.hold_on_apps.iter().any(|a| a == app)
                    {
                        return false;
                    }
                    self.hold_on_apps.push(app.to_string());
                }
                true
            }
            "NAV_GRACE" => match parse_number(value) {
                Some(v) => {
                    self.nav_grace = v;
                    true
                }
                None => false,
            },
            "CONTACT_MAX_AGE" => match parse_number(value) {
                Some(v) if (10.0..=1800.0).contains(&v) => {
                    self.contact_max_age = v;
                    true
                }
                _ => false,
            },
            "DOMAIN" => match IvPDomain::parse_helm_entry(value) {
                Ok(e) => {
                    if self.domain.add_var(&e.name, e.low, e.high, e.points).is_err() {
                        return false;
                    }
                    if e.optional {
                        self.optional_vars.push(e.name);
                    }
                    true
                }
                Err(_) => false,
            },
            "BHV_DIR_NOT_FOUND_OK" | "BHV_DIRS_NOT_FOUND_OK" => {
                let mut b = false;
                Self::set_bool(&mut b, value)
            }
            // Dynamically loaded behaviors do not exist in the Rust helm; the directories are
            // accepted and ignored.
            "IVP_BEHAVIOR_DIR" | "IVP_BEHAVIOR_DIRS" => true,
            // Platform model generation (TURN_RATE) is not implemented; accepted and ignored.
            "PMGEN" => true,
            // Handled by the MOOS application base (AppCastingMOOSApp also tolerates
            // APP_LOGGING and DEPRECATED_OK; the authors' helm block sets `app_logging`).
            "APPTICK"
            | "COMMSTICK"
            | "MAXAPPTICK"
            | "TERM_REPORT_INTERVAL"
            | "MAX_APPCAST_EVENTS"
            | "APP_LOGGING"
            | "DEPRECATED_OK" => true,
            _ => false,
        }
    }

    /// True if the configuration has warnings (the helm is MALCONFIG).
    pub fn is_malconfig(&self) -> bool {
        !self.warnings.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appcasting_base_keys_are_tolerated_and_unknown_keys_are_not() {
        let mut cfg = HelmConfig::default();
        assert!(cfg.apply("APP_LOGGING", "true"));
        assert!(cfg.apply("DEPRECATED_OK", "true"));
        assert!(cfg.apply("MAX_APPCAST_EVENTS", "25"));
        assert!(!cfg.apply("APP_LOGGINGS", "true"));
    }
}
