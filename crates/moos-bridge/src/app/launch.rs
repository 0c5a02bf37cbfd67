//! Command line and mission-file settings of an app, as CMOOSApp reads them (§14.3).

use std::path::{Path, PathBuf};

use mission_files::moos::{
    parse_server_port as parse_port, parse_time_warp as parse_warp, MoosFile, ProcessConfig,
};
use mission_files::Location;

use super::AppError;
use crate::client::ClientConfig;

/// CMOOSApp's `IterateMode` (mission key `IterateMode`, flag `--moos_iterate_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IterateMode {
    /// 0: mail and Iterate together at AppTick.
    Regular,
    /// 1: mail and Iterate as mail arrives, at most MaxAppTick (and at least AppTick).
    CommsDriven,
    /// 2: Iterate at AppTick, mail handled as it arrives (at most MaxAppTick).
    RegularIterateCommsDrivenMail,
}

/// Everything the harness needs to run an app.
#[derive(Debug, Clone, PartialEq)]
pub struct AppSettings {
    /// The app name: its `ProcessConfig` block and `<APP>_STATUS` prefix.
    pub app_name: String,
    /// The MOOS name used in the handshake (defaults to the app name).
    pub moos_name: String,
    /// DB host (`ServerHost`, `--moos_host`; default `localhost`).
    pub server_host: String,
    /// DB port (`ServerPort`, `--moos_port`; default 9000).
    pub server_port: u16,
    /// Time warp (`MOOSTimeWarp`, `--moos_time_warp`; default 1).
    pub time_warp: f64,
    /// Iterations per MOOS second (`AppTick`, `--moos_app_tick`; default 5; ≤ 0: flat out).
    pub app_tick: f64,
    /// Upper bound for comms-driven modes (`MaxAppTick`, `--moos_max_app_tick`; 0: unlimited).
    pub max_app_tick: f64,
    /// `CommsTick` (informational: the async client writes as soon as there is something).
    pub comms_tick: f64,
    /// `IterateMode`.
    pub iterate_mode: IterateMode,
    /// `SortMailByTime` (default true; `--moos_no_sort_mail`).
    pub sort_mail_by_time: bool,
    /// Iterate even while not connected (`--moos_iterate_no_comms`).
    pub iterate_without_comms: bool,
    /// The mission file, if any.
    pub mission: Option<PathBuf>,
}

impl AppSettings {
    /// CMOOSApp's defaults for an app name.
    pub fn new(app_name: impl Into<String>) -> Self {
        let app_name = app_name.into();
        AppSettings {
            moos_name: app_name.clone(),
            app_name,
            server_host: "localhost".into(),
            server_port: 9000,
            time_warp: 1.0,
            app_tick: 5.0,
            max_app_tick: 5.0,
            comms_tick: 5.0,
            iterate_mode: IterateMode::Regular,
            sort_mail_by_time: true,
            iterate_without_comms: false,
            mission: None,
        }
    }

    /// The client configuration for these settings.
    pub fn client_config(&self) -> ClientConfig {
        ClientConfig::new(self.server_host.clone(), self.server_port, self.moos_name.clone())
            .with_time_warp(self.time_warp)
    }

    /// Apply the mission file (globals and the app's block) over the current values.
    pub fn apply_mission(
        &mut self,
        file: &MoosFile,
        block: &ProcessConfig,
    ) -> Result<(), AppError> {
        if let Some(h) = file.server_host() {
            self.server_host = h.to_string();
        }
        if let Some(p) = file.server_port()? {
            self.server_port = p;
        }
        if let Some(w) = file.time_warp()? {
            self.time_warp = w;
        }
        let num = |key: &str, dst: &mut f64| -> Result<(), AppError> {
            if let Some(e) = block.get(key) {
                *dst = e.value.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    AppError::config(e, format!("{key} {:?} is not a number", e.value))
                })?;
            }
            Ok(())
        };
        num("AppTick", &mut self.app_tick)?;
        num("MaxAppTick", &mut self.max_app_tick)?;
        num("CommsTick", &mut self.comms_tick)?;
        if let Some(e) = block.get("IterateMode") {
            self.iterate_mode = parse_mode(&e.value).ok_or_else(|| {
                AppError::config(e, format!("IterateMode {:?} must be 0, 1 or 2", e.value))
            })?;
        }
        if let Some(e) = block.get("SortMailByTime") {
            self.sort_mail_by_time = parse_bool(&e.value).ok_or_else(|| {
                AppError::config(e, format!("SortMailByTime {:?} is not a boolean", e.value))
            })?;
        }
        Ok(())
    }
}

fn parse_mode(s: &str) -> Option<IterateMode> {
    match s.trim() {
        "0" => Some(IterateMode::Regular),
        "1" => Some(IterateMode::CommsDriven),
        "2" => Some(IterateMode::RegularIterateCommsDrivenMail),
        _ => None,
    }
}

use mission_files::config::parse_bool;

/// An app's command line, MOOS style: `APP [MISSION.moos] [ALIAS] [--moos_KEY=VALUE ...] [other]`.
///
/// * the first positional argument is the mission file, the second the ALIAS (pAntler passes
///   it): it replaces the default app name, so both the `ProcessConfig` block read and the MOOS
///   name (as MOOS-IvP apps do with their `run_command`);
/// * `--moos_app_name=` changes the block only, `--moos_name=` the MOOS name only;
/// * `--moos_host=`, `--moos_port=`, `--moos_time_warp=`, `--moos_app_tick=`,
///   `--moos_max_app_tick=`, `--moos_comms_tick=`, `--moos_iterate_mode=` override the mission;
///   flags `--moos_no_sort_mail`, `--moos_iterate_no_comms`;
/// * anything else (e.g. the app's own `--example`) is kept in [`Launch::extra`].
#[derive(Debug, Clone, PartialEq)]
pub struct Launch {
    /// App name (block name).
    pub app_name: String,
    /// MOOS name override.
    pub moos_name: Option<String>,
    /// Mission file.
    pub mission: Option<PathBuf>,
    /// `--moos_*` options, in order (`value` is `None` for a bare flag).
    pub moos_flags: Vec<(String, Option<String>)>,
    /// Other arguments.
    pub extra: Vec<String>,
}

impl Launch {
    /// Parse `args` (without the program / subcommand name).
    pub fn from_args(default_app_name: &str, args: &[String]) -> Result<Self, AppError> {
        let mut l = Launch {
            app_name: default_app_name.to_string(),
            moos_name: None,
            mission: None,
            moos_flags: Vec::new(),
            extra: Vec::new(),
        };
        let mut positional = 0;
        let mut alias: Option<String> = None;
        for a in args {
            if let Some(rest) = a.strip_prefix("--moos_") {
                let (k, v) = match rest.split_once('=') {
                    Some((k, v)) => (k.to_ascii_lowercase(), Some(v.to_string())),
                    None => (rest.to_ascii_lowercase(), None),
                };
                l.moos_flags.push((k, v));
            } else if a.starts_with('-') {
                l.extra.push(a.clone());
            } else {
                match positional {
                    0 => l.mission = Some(PathBuf::from(a)),
                    1 => alias = Some(a.clone()),
                    _ => l.extra.push(a.clone()),
                }
                positional += 1;
            }
        }
        if let Some(a) = alias {
            l.app_name = a;
        }
        for (k, v) in &l.moos_flags {
            match (k.as_str(), v) {
                ("app_name", Some(v)) => l.app_name = v.clone(),
                ("name", Some(v)) => l.moos_name = Some(v.clone()),
                ("file", Some(v)) => l.mission = Some(PathBuf::from(v)),
                _ => {}
            }
        }
        if l.app_name.is_empty() {
            return Err(AppError::Usage("the app name must not be empty".into()));
        }
        Ok(l)
    }

    /// Read the mission file (if any) and build the settings and the app's block.
    pub fn load(&self) -> Result<(AppSettings, ProcessConfig), AppError> {
        let file = match &self.mission {
            // Deliberate: CMOOSApp runs on with defaults when the mission file is missing; a
            // mistyped path is far more often a mistake, so it is an error here.
            Some(p) => Some(MoosFile::read(p)?),
            None => None,
        };
        self.settings_from(file.as_ref())
    }

    /// Like [`Launch::load`] with an already parsed mission.
    pub fn settings_from(
        &self,
        file: Option<&MoosFile>,
    ) -> Result<(AppSettings, ProcessConfig), AppError> {
        let mut s = AppSettings::new(self.app_name.clone());
        s.mission = self.mission.clone();
        if let Some(n) = &self.moos_name {
            s.moos_name = n.clone();
        }
        let block = match file.and_then(|f| f.process_config(&self.app_name)) {
            Some(b) => b.clone(),
            None => empty_block(&self.app_name, self.mission.as_deref()),
        };
        if let Some(f) = file {
            s.apply_mission(f, &block)?;
        }
        for (k, v) in &self.moos_flags {
            let need = |v: &Option<String>| {
                v.clone().ok_or_else(|| {
                    AppError::Usage(format!("--moos_{k} needs a value (--moos_{k}=...)"))
                })
            };
            let bad = |what: &str, v: &str| AppError::Usage(format!("--moos_{k}={v}: {what}"));
            match k.as_str() {
                "host" => s.server_host = need(v)?,
                "port" => {
                    let v = need(v)?;
                    s.server_port = parse_port(&v).ok_or_else(|| bad("not a port number", &v))?;
                }
                "time_warp" => {
                    let v = need(v)?;
                    s.time_warp = parse_warp(&v).ok_or_else(|| bad("must be in (0, 400]", &v))?;
                }
                "app_tick" | "max_app_tick" | "comms_tick" => {
                    let v = need(v)?;
                    let x = v
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| bad("not a number", &v))?;
                    match k.as_str() {
                        "app_tick" => s.app_tick = x,
                        "max_app_tick" => s.max_app_tick = x,
                        _ => s.comms_tick = x,
                    }
                }
                "iterate_mode" => {
                    let v = need(v)?;
                    s.iterate_mode = parse_mode(&v).ok_or_else(|| bad("must be 0, 1 or 2", &v))?;
                }
                "no_sort_mail" => s.sort_mail_by_time = false,
                "iterate_no_comms" => s.iterate_without_comms = true,
                // Handled in from_args, or accepted and ignored like CMOOSApp's cosmetic flags.
                _ => {}
            }
        }
        Ok((s, block))
    }
}

/// The block an app gets when the mission has none for it.
pub(crate) fn empty_block(name: &str, mission: Option<&Path>) -> ProcessConfig {
    let file = mission.map(Path::to_path_buf).unwrap_or_default();
    ProcessConfig {
        name: name.to_string(),
        entries: Vec::new(),
        location: Location::new(file.clone(), 0, 0),
        end: Location::new(file, 0, 0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn launch_conventions() {
        let l = Launch::from_args(
            "pHelmIvP",
            &args(&["m.moos", "pHelmIvP_2", "--moos_port=9100", "--example"]),
        )
        .unwrap();
        assert_eq!(l.app_name, "pHelmIvP_2");
        assert_eq!(l.mission, Some(PathBuf::from("m.moos")));
        assert_eq!(l.extra, vec!["--example".to_string()]);
        let text = "ServerHost = 10.0.0.2\nServerPort = 9001\nMOOSTimeWarp = 4\n\
                    ProcessConfig = pHelmIvP_2\n{\n  AppTick = 10\n  IterateMode = 2\n  gain = 3\n}\n";
        let f = MoosFile::parse(text, Path::new("m.moos")).unwrap();
        let (s, block) = l.settings_from(Some(&f)).unwrap();
        assert_eq!(s.server_host, "10.0.0.2");
        assert_eq!(s.server_port, 9100, "flag overrides mission");
        assert_eq!(s.time_warp, 4.0);
        assert_eq!(s.app_tick, 10.0);
        assert_eq!(s.iterate_mode, IterateMode::RegularIterateCommsDrivenMail);
        assert_eq!(s.moos_name, "pHelmIvP_2");
        assert_eq!(block.get("gain").map(|e| e.value.as_str()), Some("3"));

        let l =
            Launch::from_args("uSim", &args(&["--moos_name=simA", "--moos_time_warp=0"])).unwrap();
        assert!(l.settings_from(None).is_err(), "warp 0 refused");
        let l = Launch::from_args("uSim", &args(&["--moos_name=simA"])).unwrap();
        let (s, b) = l.settings_from(None).unwrap();
        assert_eq!((s.app_name.as_str(), s.moos_name.as_str()), ("uSim", "simA"));
        assert!(b.entries.is_empty());
    }

    #[test]
    fn bad_mission_values_are_located_errors() {
        let text = "ServerPort = ninety\n";
        let f = MoosFile::parse(text, Path::new("bad.moos")).unwrap();
        let l = Launch::from_args("pX", &[]).unwrap();
        let e = l.settings_from(Some(&f)).unwrap_err().to_string();
        assert!(e.contains("bad.moos:1:"), "{e}");
        let text = "ProcessConfig = pX\n{\n AppTick = fast\n}\n";
        let f = MoosFile::parse(text, Path::new("bad.moos")).unwrap();
        let e = l.settings_from(Some(&f)).unwrap_err().to_string();
        assert!(e.contains("AppTick"), "{e}");
    }
}
