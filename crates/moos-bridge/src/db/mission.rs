//! The MOOSDB's settings read from a mission file's globals (`ServerPort`, `Community`,
//! `MOOSTimeWarp`, `ClientTimeout`, the resource limits of issue 18, ...), as `mmocic db`
//! reads them before its command-line flags overlay them.

use std::net::IpAddr;
use std::time::Duration;

use mission_files::moos::{Entry, MoosFile};
use mission_files::Location;
use thiserror::Error;

use super::{duration_setting, DbConfig};

/// What a mission file sets beside the fields it writes into [`DbConfig`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MissionSettings {
    /// `ServerPort`.
    pub port: Option<u16>,
    /// `ServerHost` when it is an explicit IP address, with where it was set (for messages).
    pub bind: Option<(IpAddr, String)>,
    /// `AllowRemote`.
    pub allow_remote: Option<bool>,
}

/// A mission-file setting the DB cannot use, with its location.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum MissionSettingError {
    /// Not a number of the setting's type.
    #[error("{location}: {key} {value:?} is not a valid number")]
    Number {
        /// Where the key is.
        location: Location,
        /// The key.
        key: String,
        /// The value as written.
        value: String,
    },
    /// A size whose byte count overflows.
    #[error("{location}: {key} {value} is too large")]
    TooLarge {
        /// Where the key is.
        location: Location,
        /// The key.
        key: String,
        /// The value as written.
        value: String,
    },
    /// Not a boolean.
    #[error("{location}: {key} {value:?} is not true or false")]
    Bool {
        /// Where the key is.
        location: Location,
        /// The key.
        key: String,
        /// The value as written.
        value: String,
    },
    /// A duration out of range.
    #[error("{location}: {reason}")]
    Duration {
        /// Where the key is.
        location: Location,
        /// Why.
        reason: String,
    },
}

fn number<T: std::str::FromStr>(e: &Entry, key: &str) -> Result<T, MissionSettingError> {
    e.value.parse().map_err(|_| MissionSettingError::Number {
        location: e.location.clone(),
        key: key.to_string(),
        value: e.value.clone(),
    })
}

fn seconds(e: &Entry, key: &str) -> Result<Duration, MissionSettingError> {
    let t = number::<f64>(e, key)?;
    duration_setting(key, t).map_err(|err| MissionSettingError::Duration {
        location: e.location.clone(),
        reason: err.to_string(),
    })
}

/// A comma-separated list of names, blanks and empty items dropped (`DBAdmins`).
pub fn split_names(s: &str) -> Vec<String> {
    s.split(',').map(str::trim).filter(|s| !s.is_empty()).map(String::from).collect()
}

/// Applies the DB's globals of `m` to `cfg` and returns the settings that are not `cfg`'s.
/// Sizes given in KB (`MaxMessageKB`, `MaxSummaryKB`, `MaxQueueKB`, `MaxPacketKB`) are
/// multiplied by 1024; `ClientTimeout` is at least 100 ms, `MaxQueueKB` at least
/// [`super::MIN_OUTBOX_LIMIT_BYTES`].
pub fn apply_mission(
    m: &MoosFile,
    cfg: &mut DbConfig,
) -> Result<MissionSettings, MissionSettingError> {
    let mut out = MissionSettings::default();
    if let Some(e) = m.global("ServerPort") {
        out.port = Some(number(e, "ServerPort")?);
    }
    if let Some(c) = m.community() {
        cfg.community = c.to_string();
    }
    if let Some(e) = m.global("MOOSTimeWarp") {
        cfg.time_warp = number(e, "MOOSTimeWarp")?;
    }
    if let Some(e) = m.global("ClientTimeout") {
        cfg.client_timeout = seconds(e, "ClientTimeout")?.max(Duration::from_millis(100));
    }
    if let Some(e) = m.global("FrameTimeout") {
        cfg.frame_timeout = seconds(e, "FrameTimeout")?;
    }
    if let Some(e) = m.global("LogRatePerClient") {
        cfg.log_rate_per_client = number(e, "LogRatePerClient")?;
    }
    if let Some(e) = m.global("DBAdmins") {
        cfg.admins = split_names(&e.value);
    }
    if let Some(e) = m.global("AllowRemote") {
        let b = mission_files::config::parse_bool(&e.value).ok_or_else(|| {
            MissionSettingError::Bool {
                location: e.location.clone(),
                key: e.key.clone(),
                value: e.value.clone(),
            }
        })?;
        out.allow_remote = Some(b);
    }
    type Field = fn(&mut DbConfig, usize);
    let sizes: [(&str, usize, Field); 10] = [
        ("MaxClients", 1, |c, v| c.max_clients = v),
        ("MaxVariables", 1, |c, v| c.max_variables = v),
        ("MaxNameLength", 1, |c, v| c.max_name_len = v),
        ("MaxMessageKB", 1024, |c, v| c.max_message_bytes = v),
        ("MaxWildcardsPerClient", 1, |c, v| c.max_wildcards_per_client = v),
        ("MaxWritersPerVariable", 1, |c, v| c.max_writers_per_variable = v),
        ("MaxSummaryKB", 1024, |c, v| c.summary_max_bytes = v),
        ("MaxVariablesPerClient", 1, |c, v| c.max_variables_per_client = v),
        ("MaxQueueKB", 1024, |c, v| c.set_outbox_limit(v)),
        ("MaxPacketKB", 1024, |c, v| c.max_packet_len = v),
    ];
    for (key, unit, set) in sizes {
        if let Some(e) = m.global(key) {
            let v: usize = number(e, key)?;
            let v = v.checked_mul(unit).ok_or_else(|| MissionSettingError::TooLarge {
                location: e.location.clone(),
                key: key.to_string(),
                value: e.value.clone(),
            })?;
            set(cfg, v);
        }
    }
    if let Some(e) = m.global("WarningLatency") {
        cfg.warning_latency_ms = number(e, "WarningLatency")?;
    }
    // Not a C++ MOOSDB key for listening (it binds every interface); we bind to ServerHost
    // when it is an explicit IP address, else to loopback.
    if let Some(e) = m.global("ServerHost") {
        if let Ok(ip) = e.value.parse::<IpAddr>() {
            out.bind = Some((ip, format!("{}: ServerHost = {}", e.location, e.value)));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> MoosFile {
        MoosFile::parse(text, std::path::Path::new("t.moos")).expect("mission")
    }

    #[test]
    fn issue_17_db_settings_from_a_mission_file_apply_units_and_floors() {
        let m = read(
            "ServerPort = 9123\nCommunity = shore\nClientTimeout = 0.01\nMaxQueueKB = 1\n\
             MaxMessageKB = 2\nMaxClients = 7\nAllowRemote = yes\nDBAdmins = a, ,b\n\
             ServerHost = 127.0.0.2\n",
        );
        let mut cfg = DbConfig::default();
        let s = apply_mission(&m, &mut cfg).expect("settings");
        assert_eq!(s.port, Some(9123));
        assert_eq!(s.allow_remote, Some(true));
        assert_eq!(s.bind.as_ref().map(|b| b.0), Some("127.0.0.2".parse().unwrap()));
        assert_eq!(cfg.community, "shore");
        assert_eq!(cfg.client_timeout, Duration::from_millis(100));
        assert_eq!(cfg.outbox_limit_bytes, 64 * 1024);
        assert_eq!(cfg.max_message_bytes, 2048);
        assert_eq!(cfg.max_clients, 7);
        assert_eq!(cfg.admins, vec!["a".to_string(), "b".to_string()]);
    }

    #[test]
    fn issue_17_db_settings_errors_name_the_location_and_key() {
        let mut cfg = DbConfig::default();
        let e = apply_mission(&read("ServerPort = x\n"), &mut cfg).unwrap_err().to_string();
        assert!(
            e.ends_with("ServerPort \"x\" is not a valid number") && e.contains("t.moos"),
            "{e}"
        );
        let e = apply_mission(&read("AllowRemote = maybe\n"), &mut cfg).unwrap_err().to_string();
        assert!(e.ends_with("AllowRemote \"maybe\" is not true or false"), "{e}");
        let big = format!("MaxQueueKB = {}\n", usize::MAX);
        let e = apply_mission(&read(&big), &mut cfg).unwrap_err().to_string();
        assert!(e.ends_with(&format!("MaxQueueKB {} is too large", usize::MAX)), "{e}");
        let e = apply_mission(&read("ClientTimeout = inf\n"), &mut cfg).unwrap_err().to_string();
        assert!(e.contains("ClientTimeout must be a number of seconds"), "{e}");
    }
}
