//! pHelmIvP as a [`MoosApp`]: the sans-IO [`behaviors::helm::Helm`] behind moos-bridge's app
//! harness (helm.md §2-§13).
//!
//! Start-up reads the helm's `ProcessConfig` block ([`HelmConfig`], helm.md §2: reversed domain
//! order, MALCONFIG on any unknown parameter, LatOrigin / LongOrigin required), the `.bhv`
//! files it names (relative paths against the mission file's folder; nsplug templates expanded
//! with the given macros) and builds the behaviors with
//! [`behaviors::bhv::register_standard`]. Configuration problems put the helm in MALCONFIG as
//! pHelmIvP does (it keeps running, posts `IVPHELM_STATE = MALCONFIG` and never drives); each
//! one is reported as `FILE:LINE:COL: warning: ...` ([`HelmApp::warnings`]).
//!
//! The helm starts (OnStartUp postings, registrations) when the app first connects. Every
//! variable the helm registers, at start and later as behaviors spawn or change their `updates`
//! variables, becomes a MOOS subscription; mail is handed to the helm as it comes, and each
//! AppTick runs one helm iteration whose postings (DESIRED_*, IVPHELM_*, BHV_IPF, behavior
//! flags, mode variables, alert requests, ...) are published in the helm's order with their
//! source auxiliary. The helm's own postings come back through the MOOSDB as mail, which is how
//! a behavior's posting reaches another behavior's `updates` variable, how the contact
//! manager's `CONTACT_INFO`-style spawn strings reach a template, and how deferred
//! `initialize_` variables see `IVPHELM_STATE` (helm.md §4, §9, §10).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use behaviors::helm::{ConfigWarning, Helm, HelmConfig, Mail};
use behaviors::info_buffer::Value as HelmValue;
use behaviors::registry::Registry;
use behaviors::BehaviorSet;
use mission_files::bhv::BhvFile;
use mission_files::check::helm_bhv_is_template;
use mission_files::moos::{MoosFile, ProcessConfig};
use mission_files::{Location, ParseError};
use moos_bridge::app::{AppError, MoosApp, Posting, Subscription};
use moos_bridge::client::Value;
use moos_bridge::codec::{DataType, Message};

/// The original's name: the default MOOS name and block of `mmocic helm`.
pub const APP_NAME: &str = "pHelmIvP";

/// Keys the MOOS-IvP app base (AppCastingMOOSApp) accepts besides those pHelmIvP handles
/// (`reportUnhandledConfigWarning`: APPTICK, COMMSTICK, MAXAPPTICK, TERM_REPORT_INTERVAL,
/// MAX_APPCAST_EVENTS, APP_LOGGING, DEPRECATED_OK). The first five are tolerated by
/// [`HelmConfig`] already; the authors' mission sets `app_logging = true` in its helm block.
const BASE_TOLERATED: &[&str] = &["app_logging", "deprecated_ok"];

/// What the command line adds to the mission.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HelmAppOptions {
    /// `.bhv` files given on the command line (pHelmIvP's `[BEHAVIOR FILES]`), used as if
    /// named by `behaviors =` lines.
    pub extra_bhv_files: Vec<PathBuf>,
    /// nsplug macros (`NAME=VALUE`, `NAME=`, `NAME`) for `.bhv` files that are templates.
    pub macros: Vec<String>,
}

/// A helm built from a mission, ready to start.
pub struct BuiltHelm {
    /// The helm (MALCONFIG if `warnings` is not empty).
    pub helm: Helm,
    /// Configuration warnings (block, globals, behavior files, behavior parameters).
    pub warnings: Vec<ConfigWarning>,
    /// The behavior files read, resolved.
    pub bhv_files: Vec<PathBuf>,
}

/// The registry `mmocic helm` uses: every standard behavior, relative BHV_Neural_Network
/// `csv_directory` paths resolved against `base_dir` (the mission's folder).
///
/// Deviation: the original resolves them against the working directory; we use the mission
/// file's folder, as for the `.bhv` files (the same folder when pAntler launches the helm from
/// the mission directory, as the authors' scripts do).
pub fn standard_registry(base_dir: Option<PathBuf>) -> Registry {
    let mut reg = Registry::new();
    behaviors::bhv::register_standard_in(&mut reg, base_dir);
    reg
}

/// Resolve a `behaviors = FILE` name: absolute as is, relative against the mission's folder.
/// (the one rule of [`mission_files::paths`]).
pub fn resolve_bhv_path(mission: &Path, name: &Path) -> PathBuf {
    mission_files::paths::resolve_in(Some(&mission_files::paths::folder_of(mission)), name)
}

/// Read one behavior file (nsplug-expanded when it is a template).
pub fn read_bhv(path: &Path, macros: &[String]) -> Result<BhvFile, ParseError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ParseError::Io { path: path.to_path_buf(), source })?;
    if helm_bhv_is_template(&text) {
        let m: Vec<&str> = macros.iter().map(String::as_str).collect();
        BhvFile::read_template(path, &m)
    } else {
        BhvFile::parse(&text, path)
    }
}

fn warning(location: Option<Location>, message: impl Into<String>) -> ConfigWarning {
    ConfigWarning { location, message: message.into() }
}

/// The helm configuration of `block` (a pHelmIvP block of `mission`) with its warnings: the
/// block's own (`HelmConfig`) and the mission's `LatOrigin` / `LongOrigin`. Also returns the
/// block without the keys the MOOS app base tolerates. `mmocic check` reports the same.
pub fn helm_config(mission: &MoosFile, block: &ProcessConfig) -> (ProcessConfig, HelmConfig) {
    let mut filtered: ProcessConfig = block.clone();
    filtered.entries.retain(|e| !BASE_TOLERATED.iter().any(|k| e.is(k)));
    let mut cfg = HelmConfig::from_process_config(&filtered);
    if let Some(c) = mission.community() {
        cfg.community = c.to_string();
    }
    for (key, origin) in
        [("LatOrigin", mission.lat_origin()), ("LongOrigin", mission.long_origin())]
    {
        match origin {
            Ok(Some(_)) => {}
            Err(e) => cfg
                .warnings
                .push(warning(Some(e.location), format!("{key} is not a number: '{}'", e.value))),
            Ok(None) => cfg.warnings.push(warning(
                Some(block.location.clone()),
                format!("{key} is missing (pHelmIvP needs LatOrigin and LongOrigin)"),
            )),
        }
    }
    (filtered, cfg)
}

/// Build the helm of block `app_name` of `mission` (helm.md §2, §4 steps 2-4). `moos_name` is
/// the name the app connects with (the source of the helm's own postings). The only error is a
/// missing block; everything else becomes a configuration warning (MALCONFIG).
pub fn build_helm(
    mission: &MoosFile,
    app_name: &str,
    moos_name: &str,
    opts: &HelmAppOptions,
    registry: Registry,
) -> Result<BuiltHelm, AppError> {
    let Some(block) = mission.process_config(app_name) else {
        return Err(AppError::Config {
            location: format!("{}: ", mission.path().display()),
            message: format!("no ProcessConfig = {app_name} block"),
        });
    };
    let (filtered, mut cfg) = helm_config(mission, block);
    cfg.app_name = moos_name.to_string();
    let mut paths: Vec<(PathBuf, Option<Location>)> = Vec::new();
    for name in &cfg.behavior_files {
        let at = filtered
            .entries
            .iter()
            .find(|e| e.is("behaviors") && e.value == *name)
            .map(|e| e.value_location.clone());
        paths.push((resolve_bhv_path(mission.path(), Path::new(name)), at));
    }
    for p in &opts.extra_bhv_files {
        if !paths.iter().any(|(q, _)| q == p) {
            paths.push((p.clone(), None));
        }
    }
    let mut files = Vec::new();
    for (p, at) in &paths {
        match read_bhv(p, &opts.macros) {
            Ok(f) => {
                for w in &f.warnings {
                    tracing::warn!("{w}");
                }
                files.push(f);
            }
            Err(e) => {
                // A parse error names its own file and line; an unreadable file is located at
                // the `behaviors =` line that named it.
                let loc = match &e {
                    ParseError::Io { .. } => at.clone(),
                    ParseError::Syntax { .. } => None,
                };
                cfg.warnings.push(warning(loc, format!("behavior file: {e}")));
            }
        }
    }
    let bhv_files: Vec<PathBuf> = files.iter().map(|f| f.path.clone()).collect();
    let set = if cfg.warnings.is_empty() {
        match BehaviorSet::build(&files, registry.clone(), &cfg.domain, &cfg.community) {
            Ok(s) => Some(s),
            Err(e) => {
                cfg.warnings.push(warning(None, e.to_string()));
                None
            }
        }
    } else {
        None
    };
    let set = match set {
        Some(s) => s,
        // An empty set: the helm is MALCONFIG anyway.
        None => BehaviorSet::build(&[], registry, &cfg.domain, &cfg.community).map_err(|e| {
            AppError::App(format!("pHelmIvP: cannot build an empty behavior set: {e}"))
        })?,
    };
    let warnings = cfg.warnings.clone();
    Ok(BuiltHelm { helm: Helm::new(cfg, set), warnings, bhv_files })
}

/// A MOOS message as helm mail (`None` for binary data, which pHelmIvP does not buffer).
pub fn mail_of(m: &Message) -> Option<Mail> {
    let value = match m.data_type {
        DataType::Double => HelmValue::Num(m.dval),
        DataType::String => HelmValue::Str(String::from_utf8_lossy(&m.sval).into_owned()),
        _ => return None,
    };
    Some(Mail {
        var: String::from_utf8_lossy(&m.key).into_owned(),
        value,
        time: m.time,
        source: String::from_utf8_lossy(&m.source).into_owned(),
        source_aux: String::from_utf8_lossy(&m.source_aux).into_owned(),
        community: String::from_utf8_lossy(&m.community).into_owned(),
    })
}

/// A helm posting as an app posting (the helm's source auxiliary kept when not empty).
pub fn posting_of(p: behaviors::helm::Posting) -> Posting {
    let value = match p.value {
        HelmValue::Num(d) => Value::Double(d),
        HelmValue::Str(s) => Value::String(s),
    };
    Posting::Notify {
        var: p.var,
        value,
        source_aux: (!p.aux.is_empty()).then_some(p.aux),
        time: None,
    }
}

/// pHelmIvP as a [`MoosApp`].
pub struct HelmApp {
    mission: MoosFile,
    app_name: String,
    moos_name: String,
    opts: HelmAppOptions,
    registry: Registry,
    strict: bool,
    helm: Option<Helm>,
    warnings: Vec<ConfigWarning>,
    bhv_files: Vec<PathBuf>,
    subscribed: BTreeSet<String>,
    connects: u64,
}

impl HelmApp {
    /// A helm for block `app_name` of `mission`, connecting as `moos_name`, with the standard
    /// behaviors.
    pub fn new(mission: MoosFile, app_name: &str, moos_name: &str, opts: HelmAppOptions) -> Self {
        let base =
            mission.path().parent().filter(|p| !p.as_os_str().is_empty()).map(Path::to_path_buf);
        HelmApp {
            mission,
            app_name: app_name.to_string(),
            moos_name: moos_name.to_string(),
            opts,
            registry: standard_registry(base),
            strict: false,
            helm: None,
            warnings: Vec::new(),
            bhv_files: Vec::new(),
            subscribed: BTreeSet::new(),
            connects: 0,
        }
    }

    /// Use another behavior registry.
    pub fn with_registry(mut self, registry: Registry) -> Self {
        self.registry = registry;
        self
    }

    /// Refuse to start (an error instead of MALCONFIG) on any configuration warning.
    pub fn strict(mut self, strict: bool) -> Self {
        self.strict = strict;
        self
    }

    /// The helm (after start-up).
    pub fn helm(&self) -> Option<&Helm> {
        self.helm.as_ref()
    }

    /// Configuration warnings found at start-up (the helm is MALCONFIG if any).
    pub fn warnings(&self) -> &[ConfigWarning] {
        &self.warnings
    }

    /// The behavior files in use.
    pub fn bhv_files(&self) -> &[PathBuf] {
        &self.bhv_files
    }

    /// Subscribe to every variable the helm registered that is not subscribed yet.
    fn sync_subscriptions(&mut self, out: &mut Vec<Posting>) {
        let Some(helm) = self.helm.as_ref() else { return };
        for v in helm.registrations() {
            if !self.subscribed.contains(v) {
                self.subscribed.insert(v.to_string());
                out.push(Posting::Subscribe(Subscription::var(v, 0.0)));
            }
        }
    }

    fn convert(&mut self, postings: Vec<behaviors::helm::Posting>) -> Vec<Posting> {
        let mut out = Vec::with_capacity(postings.len() + 4);
        self.sync_subscriptions(&mut out);
        out.extend(postings.into_iter().map(posting_of));
        out
    }
}

impl MoosApp for HelmApp {
    fn on_startup(&mut self, _cfg: &ProcessConfig) -> Result<(), AppError> {
        let built = build_helm(
            &self.mission,
            &self.app_name,
            &self.moos_name,
            &self.opts,
            self.registry.clone(),
        )?;
        for w in &built.warnings {
            let text = match &w.location {
                Some(l) => format!("{l}: warning: {}", w.message),
                None => format!("{}: warning: {}", self.mission.path().display(), w.message),
            };
            // On the terminal, like pHelmIvP's appcast configuration warnings.
            eprintln!("{text}");
        }
        if self.strict && !built.warnings.is_empty() {
            return Err(AppError::Config {
                location: String::new(),
                message: format!(
                    "{} configuration warning(s); the helm would be MALCONFIG",
                    built.warnings.len()
                ),
            });
        }
        if !built.warnings.is_empty() {
            eprintln!("{}: MALCONFIG (the helm will not drive)", self.app_name);
        }
        self.warnings = built.warnings;
        self.bhv_files = built.bhv_files;
        self.helm = Some(built.helm);
        Ok(())
    }

    fn on_connect(&mut self, now: f64) -> Vec<Posting> {
        self.connects += 1;
        let Some(helm) = self.helm.as_mut() else { return Vec::new() };
        if self.connects == 1 {
            let p = helm.start(now);
            // OnStartUp step 1 (helm.md §4): the process id, which the sans-IO helm cannot
            // know.
            let mut out = vec![Posting::notify("PHELMIVP_PID", f64::from(std::process::id()))];
            out.extend(self.convert(p));
            return out;
        }
        // Reconnection (pHelmIvP's OnConnectToServer): registrations are replayed by the
        // client; the helm re-announces them and re-requests the behavior-file copies.
        let mut out: Vec<Posting> =
            helm.registrations().map(|v| Posting::notify("IVPHELM_REGISTER", v)).collect();
        for f in &self.bhv_files {
            out.push(Posting::notify(
                "PLOGGER_CMD",
                format!("COPY_FILE_REQUEST = {}", f.display()),
            ));
        }
        out
    }

    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting> {
        let Some(helm) = self.helm.as_mut() else { return Vec::new() };
        let mails: Vec<Mail> = mail.iter().filter_map(mail_of).collect();
        helm.on_mail(&mails, now);
        let mut out = Vec::new();
        self.sync_subscriptions(&mut out);
        out
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let Some(helm) = self.helm.as_mut() else { return Vec::new() };
        let p = helm.iterate(now);
        self.convert(p)
    }
}

/// `--example` text: a complete block with pHelmIvP's defaults.
pub const EXAMPLE: &str = "\
ProcessConfig = pHelmIvP
{
  AppTick   = 4
  CommsTick = 4

  // Behavior files (relative to the .moos file's folder) and the decision domain.
  // Note: pHelmIvP builds the domain in REVERSE declaration order (speed, course here).
  behaviors        = filename.bhv
  domain           = course:0:359:360
  domain           = speed:0:4:41
  // domain        = depth:0:1000:1001:optional

  // Engagement policies
  start_in_drive   = false      // or true (also start_engaged, active_start)
  allow_park       = true       // MOOS_MANUAL_OVERRIDE=true may take control away
  park_on_allstop  = false
  goals_mandatory  = false      // all-stop when only constraint behaviors are active

  // Alternative to MOOS_MANUAL_OVERRIDE
  // other_override_var = AUTONOMY_OVERRIDE

  // Time skews of incoming mail
  ok_skew          = 60         // seconds, or any
  // node_skew     = charlie,45 // vehicle name, seconds

  // Hold the behaviors' start-up postings until these apps are in DB_CLIENTS
  // hold_on_apps  = pContactMgrV20

  nav_grace        = 5          // seconds before warning about missing NAV_*
  contact_max_age  = 45         // seconds, 10..1800
  // helm_alias    = helm_one
  // helm_prefix   = ALT_       // prefix of the DESIRED_* decision postings
  // standby       = 5          // become a standby helm (seconds of primary silence)
  seed_random      = true
  verbose          = verbose    // or terse, quiet (terminal output only)

  // Tolerated for compatibility (behaviors are compiled in):
  // ivp_behavior_dir = /path/to/lib
  // bhv_dir_not_found_ok = true
}
";

/// `--interface` text.
pub const INTERFACE: &str = "\
pHelmIvP INTERFACE (mmocic helm)

SUBSCRIPTIONS:
  DB_CLIENTS, MOOS_MANUAL_OVERIDE, MOOS_MANUAL_OVERRIDE, RESTART_HELM, IVPHELM_REJOURNAL,
  BHV_ABLE_FILTER, HELM_MAP_CLEAR, IVPHELM_STATE,
  NAV_X, NAV_Y, NAV_SPEED, NAV_HEADING, NAV_DEPTH,
  NODE_REPORT, NODE_REPORT_LOCAL, AIS_REPORT, AIS_REPORT_LOCAL,
  the other_override_var (if set),
  + every variable the behaviors and modes need: conditions, flag conditions, updates
    variables (including those of spawn templates, e.g. CONTACT_INFO), duration resets,
    behavior info variables (e.g. SECTOR_SENSOR_READING); registered as behaviors spawn.
    Each registration is announced as IVPHELM_REGISTER = VAR.

PUBLICATIONS:
  DESIRED_HEADING, DESIRED_SPEED, DESIRED_<VAR>  decisions (every iteration when clear;
                          zeros on all-stop)
  IVPHELM_STATE         = PARK, DRIVE, STANDBY, DISABLED, MALCONFIG (every iteration)
  IVPHELM_ALLSTOP       = clear, NothingToDo, MissingDecVars:..., BehaviorError,
                          NoGoalBehavior, ManualOverride, DisabledByStandbyHelm (on change)
  IVPHELM_SUMMARY       = helm report (full, then changes)
  IVPHELM_ITER, IVPHELM_IPF_CNT, IVPHELM_TOTAL_PCS_FORMED, IVPHELM_TOTAL_PCS_CACHED
  IVPHELM_BHV_ACTIVE/RUNNING/IDLE/DISABLED (+ _CNT), IVPHELM_BHV_CNT, IVPHELM_BHV_CNT_EVER
  IVPHELM_DOMAIN, IVPHELM_MODESET, IVPHELM_ALIAS, IVPHELM_REGISTER, IVPHELM_LIFE_EVENT
  IVPHELM_UPDATE_RESULT, IVPHELM_UPDATEVARS, IVPHELM_STATEVARS, IVPHELM_SKEW,
  IVPHELM_CONTACT_SUMMARY, IVPHELM_COMPLETED_PENDING, IVPHELM_COMPLETED_COUNT
  BHV_IPF               = IvP function packets per active behavior (aux = behavior name)
  BHV_STATUS, BHV_ERROR, BHV_WARNING, BHV_EVENT, behavior flags and outputs (e.g.
  BCM_ALERT_REQUEST from contact-behavior templates), mode variables (e.g. MODE)
  PLOGGER_CMD           = COPY_FILE_REQUEST = <bhv file>
  PHELMIVP_STATUS       = the MOOS app status (every 2 s)
";

#[cfg(test)]
mod tests {
    use super::*;

    fn mission(text: &str) -> MoosFile {
        MoosFile::parse(text, Path::new("/nonexistent/m.moos")).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn missing_block_is_an_error_naming_the_file() {
        let m = mission("LatOrigin = 0\nLongOrigin = 0\n");
        let e = build_helm(&m, APP_NAME, APP_NAME, &HelmAppOptions::default(), Registry::new())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("/nonexistent/m.moos") && e.contains("pHelmIvP"), "{e}");
    }

    #[test]
    fn bad_key_and_missing_file_make_malconfig_with_locations() {
        let m = mission(
            "LatOrigin = 0\nLongOrigin = 0\nProcessConfig = pHelmIvP\n{\n  app_logging = true\n  \
             behaviors = none.bhv\n  frobnicate = 3\n  domain = course:0:359:360\n}\n",
        );
        let b = build_helm(&m, APP_NAME, APP_NAME, &HelmAppOptions::default(), Registry::new())
            .unwrap_or_else(|e| panic!("{e}"));
        let texts: Vec<String> = b.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(texts.len(), 2, "{texts:?}");
        assert!(texts.iter().any(|t| t.contains("m.moos:7:") && t.contains("frobnicate")));
        assert!(texts.iter().any(|t| t.contains("m.moos:6:") && t.contains("none.bhv")));
        assert_eq!(b.helm.status(), behaviors::helm::HelmStatus::Malconfig);
    }

    #[test]
    fn app_core_flow_without_sockets() {
        use moos_bridge::app::{AppCore, AppSettings};
        let dir = std::env::temp_dir().join(format!("mmocic_helm_app_unit_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(
            dir.join("f.bhv"),
            "Behavior = BHV_FollowCOM\n{\n  name = fcom\n  speed = 1\n  swimmer_sectors = 8\n}\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let path = dir.join("m.moos");
        let text =
            "Community = abe\nLatOrigin = 0\nLongOrigin = 0\nProcessConfig = pHelmIvP\n{\n  \
                    behaviors = f.bhv\n  domain = course:0:359:360\n  domain = speed:0:3:31\n  \
                    start_in_drive = true\n}\n";
        let m = MoosFile::parse(text, &path).unwrap_or_else(|e| panic!("{e}"));
        let block = m.process_config(APP_NAME).cloned().unwrap_or_else(|| unreachable!());
        let app = HelmApp::new(m, APP_NAME, APP_NAME, HelmAppOptions::default());
        let mut core = AppCore::new(app, AppSettings::new(APP_NAME));
        assert_eq!(core.startup(&block, 100.0).unwrap_or_else(|e| panic!("{e}")), vec![]);
        let first = core.connected(100.0);
        assert!(matches!(&first[0], Posting::Notify { var, .. } if var == "PHELMIVP_PID"));
        let subs: Vec<&Posting> =
            first.iter().filter(|p| matches!(p, Posting::Subscribe(_))).collect();
        for v in ["NAV_X", "NAV_HEADING", "SECTOR_SENSOR_READING", "IVPHELM_STATE"] {
            assert!(subs.contains(&&Posting::Subscribe(Subscription::var(v, 0.0))), "{v}");
        }
        // Reconnection: the registrations are re-announced, nothing subscribed twice.
        let again = core.connected(101.0);
        assert!(again.iter().all(|p| !matches!(p, Posting::Subscribe(_))));
        assert!(again.contains(&Posting::notify("IVPHELM_REGISTER", "NAV_X")));
        assert!(again.contains(&Posting::notify(
            "PLOGGER_CMD",
            format!("COPY_FILE_REQUEST = {}", dir.join("f.bhv").display())
        )));
        let mut mail: Vec<Message> = [("NAV_X", 0.0), ("NAV_Y", 0.0), ("NAV_HEADING", 90.0)]
            .iter()
            .map(|(k, v)| Message::notify_double("uSim", k, *v, 101.0))
            .collect();
        mail.push(Message::notify_double("uSim", "NAV_SPEED", 1.0, 101.0));
        mail.push(Message::notify_string("pS", "SECTOR_SENSOR_READING", "0,0,1,0,0,0,0,0", 101.0));
        core.mail(mail, 101.0);
        let out = core.tick(101.5, None);
        let hdg = out.iter().find_map(|p| match p {
            Posting::Notify { var, value: Value::Double(d), .. } if var == "DESIRED_HEADING" => {
                Some(*d)
            }
            _ => None,
        });
        // All the reading is in sector 2 (starboard beam): FollowCOM turns 90 deg to the right.
        assert_eq!(hdg, Some(180.0), "{out:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn template_bhv_files_are_expanded_with_the_macros() {
        let dir = std::env::temp_dir().join(format!("mmocic_helm_app_tpl_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        std::fs::write(
            dir.join("t.bhv"),
            "#ifdef VROLE rescue\nBehavior = BHV_FollowCOM\n{\n  name = fcom_$(VNAME)\n  \
             speed = $(SPD=0.5)\n}\n#endif\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let text = "LatOrigin = 0\nLongOrigin = 0\nProcessConfig = pHelmIvP\n{\n  \
                    behaviors = t.bhv\n  domain = course:0:359:360\n  domain = speed:0:3:31\n}\n";
        let m = MoosFile::parse(text, &dir.join("m.moos")).unwrap_or_else(|e| panic!("{e}"));
        let opts = HelmAppOptions {
            macros: vec!["VROLE=rescue".into(), "VNAME=abe".into()],
            ..HelmAppOptions::default()
        };
        let b = build_helm(&m, APP_NAME, APP_NAME, &opts, standard_registry(None))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(b.warnings.is_empty(), "{:?}", b.warnings);
        assert_eq!(b.helm.behaviors().names(), vec!["fcom_abe".to_string()]);
        // Without VROLE the block is not part of the expansion.
        let none = HelmAppOptions::default();
        let b = build_helm(&m, APP_NAME, APP_NAME, &none, standard_registry(None))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(b.warnings.is_empty() && b.helm.behaviors().is_empty());
        // An undefined macro fails the (strict) expansion, naming the template line.
        let opts = HelmAppOptions { macros: vec!["VROLE=rescue".into()], ..none };
        let b = build_helm(&m, APP_NAME, APP_NAME, &opts, standard_registry(None))
            .unwrap_or_else(|e| panic!("{e}"));
        let w: Vec<String> = b.warnings.iter().map(|w| w.to_string()).collect();
        assert!(w.len() == 1 && w[0].contains("t.bhv:4"), "{w:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn paths_and_conversions() {
        assert_eq!(
            resolve_bhv_path(Path::new("/a/b/m.moos"), Path::new("x.bhv")),
            PathBuf::from("/a/b/x.bhv")
        );
        // A relative mission's folder is the working directory: resolved once, absolute.
        let cwd = std::env::current_dir().unwrap_or_else(|e| panic!("cwd: {e}"));
        assert_eq!(resolve_bhv_path(Path::new("m.moos"), Path::new("x.bhv")), cwd.join("x.bhv"));
        assert!(helm_bhv_is_template("Behavior = X\n{\n speed = $(SPD)\n}\n"));
        assert!(!helm_bhv_is_template(
            "Behavior = X\n{\n speed = 2 // $[OSX] is a flag macro\n}\n"
        ));
        let m = Message::notify_string("pSim", "NAV_X", "oops", 3.0);
        let mail = mail_of(&m).unwrap_or_else(|| unreachable!());
        assert_eq!(mail.value, HelmValue::Str("oops".into()));
        assert_eq!((mail.source.as_str(), mail.time), ("pSim", 3.0));
        let p = posting_of(behaviors::helm::Posting {
            var: "BHV_IPF".into(),
            value: HelmValue::Str("P,x".into()),
            aux: "nn".into(),
        });
        assert_eq!(p, Posting::notify_aux("BHV_IPF", "P,x", "nn"));
    }
}
