//! pLogger (`mmocic log`): the asynchronous log of a community, in pLogger's `.alog` format
//! ([`mission_files::alog`]).
//!
//! Keys (as pLogger reads them): `AsyncLog` (default true), `Log = VAR @ PERIOD [NOSYNC]
//! [MONITOR]`, `WildCardLogging` (log every variable; `WildCardPattern` / `WildCardOmitPattern`
//! narrow it, `MISSION_FILE` is always omitted), `LogAuxSrc` (source written `SRC:AUX`), `File`
//! (stem, default `MOOSLog`), `PATH` (default `./`; the global `GlobalLogPath` wins),
//! `FileTimeStamp` (default true: `STEM_D_M_YYYY_____HH_MM_SS`), `UTCLogDirectories`,
//! `DoublePrecision` (5), `MarkDataType`, `LoggingDirectorySummaryFile`
//! (`./.LastOpenedMOOSLogDirectory`).
//!
//! One folder per run: `PATH/ROOT/` holding `ROOT.alog`, `ROOT._moos` (the mission file with a
//! banner), `ROOT.ylog` (MOOS_DEBUG / MOOS_SYSTEM), `ROOT.blog` (binary postings). The folder is
//! published as `LOGGER_DIRECTORY`.
//!
//! Deviation: `SyncLog` (the `.slog` table) is not written (a warning says so); wildcard
//! logging uses a V10 wildcard subscription instead of polling `VAR_SUMMARY` every second (the
//! same postings are logged, from the first one on); dates are UTC unless the `TZ`-free local
//! time is UTC anyway (no time-zone database is read).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use mission_files::alog::{self, AlogValue, AlogWriter, CivilTime};
use mission_files::config::parse_bool;
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::{DataType, Message};
use moos_bridge::db::wildcard_match as wild_match;

/// The original's name.
pub const MOOS_NAME: &str = "pLogger";

/// pLogger's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct LoggerConfig {
    /// `AsyncLog`: write the alog.
    pub async_log: bool,
    /// `Log = VAR @ PERIOD`: variable and minimum interval.
    pub logs: Vec<(String, f64)>,
    /// `WildCardLogging`: log every variable.
    pub wildcard: bool,
    /// `WildCardPattern`: only these (all when empty).
    pub wildcard_patterns: Vec<String>,
    /// `WildCardOmitPattern` (and `MISSION_FILE`).
    pub wildcard_omit: Vec<String>,
    /// `LogAuxSrc`: source written `SRC:AUX`.
    pub log_aux_src: bool,
    /// `File`: the stem of folder and file names.
    pub stem: String,
    /// `PATH` (or the global `GlobalLogPath`).
    pub path: String,
    /// `FileTimeStamp`: append `_D_M_YYYY_____HH_MM_SS` to the stem.
    pub time_stamp: bool,
    /// `DoublePrecision`: decimals of times and doubles.
    pub precision: usize,
    /// `MarkDataType`: `D:` / `S:` before values.
    pub mark_type: bool,
    /// `LoggingDirectorySummaryFile` (none when set empty).
    pub summary_file: Option<String>,
}

impl Default for LoggerConfig {
    fn default() -> Self {
        LoggerConfig {
            async_log: true,
            logs: Vec::new(),
            wildcard: false,
            wildcard_patterns: Vec::new(),
            wildcard_omit: vec!["MISSION_FILE".into()],
            log_aux_src: false,
            stem: "MOOSLog".into(),
            path: "./".into(),
            time_stamp: true,
            precision: alog::DEFAULT_DOUBLE_PRECISION,
            mark_type: false,
            summary_file: Some("./.LastOpenedMOOSLogDirectory".into()),
        }
    }
}

/// pLogger's default period for `Log = VAR` without `@`.
pub const DEFAULT_LOG_PERIOD: f64 = 2.0;

impl LoggerConfig {
    /// Read a `ProcessConfig = pLogger` block (and the global `GlobalLogPath`).
    pub fn from_block(
        block: &ProcessConfig,
        global_log_path: Option<&str>,
    ) -> Result<Self, AppError> {
        let mut c = LoggerConfig::default();
        let mut sync_warned = false;
        for e in block.in_file_order() {
            let key = e.key.to_ascii_lowercase();
            let v = e.spaced.trim();
            let boolean = |what: &str| {
                parse_bool(v)
                    .ok_or_else(|| AppError::config(e, format!("{what} must be true or false")))
            };
            match key.as_str() {
                "asynclog" => c.async_log = boolean("AsyncLog")?,
                "log" => {
                    let (var, rest) = v.split_once('@').unwrap_or((v, ""));
                    let var = var.trim();
                    if var.is_empty() {
                        return Err(AppError::config(e, "Log needs a variable: Log = VAR @ 0"));
                    }
                    let period_text = rest.trim().split([',', ' ']).next().unwrap_or("");
                    let period = if period_text.is_empty() {
                        DEFAULT_LOG_PERIOD
                    } else {
                        period_text.parse::<f64>().ok().filter(|p| p.is_finite()).ok_or_else(
                            || {
                                AppError::config(
                                    e,
                                    format!("Log period {period_text:?} is not a number"),
                                )
                            },
                        )?
                    };
                    if c.logs.iter().any(|(n, _)| n == var) {
                        tracing::warn!(
                            "{}: ignoring request to log {var} - already requested",
                            e.location
                        );
                    } else {
                        c.logs.push((var.to_string(), period));
                    }
                }
                "wildcardlogging" => c.wildcard = boolean("WildCardLogging")?,
                "wildcardpattern" => c.wildcard_patterns.extend(
                    v.split(',').map(str::trim).filter(|s| !s.is_empty()).map(String::from),
                ),
                "wildcardomitpattern" => c.wildcard_omit.extend(
                    v.split(',').map(str::trim).filter(|s| !s.is_empty()).map(String::from),
                ),
                "logauxsrc" => c.log_aux_src = boolean("LogAuxSrc")?,
                "file" => c.stem = v.to_string(),
                "path" => c.path = v.to_string(),
                "filetimestamp" => c.time_stamp = boolean("FileTimeStamp")?,
                "doubleprecision" => {
                    c.precision = v
                        .parse::<usize>()
                        .ok()
                        .filter(|p| *p <= 17)
                        .ok_or_else(|| AppError::config(e, "DoublePrecision must be 0..=17"))?
                }
                "markdatatype" => c.mark_type = boolean("MarkDataType")?,
                "loggingdirectorysummaryfile" => {
                    c.summary_file = (!v.is_empty()).then(|| v.to_string())
                }
                "synclog"
                    if !sync_warned
                        && v.split('@')
                            .next()
                            .is_some_and(|b| b.trim().eq_ignore_ascii_case("true")) =>
                {
                    tracing::warn!("{}: SyncLog (.slog) is not written by mmocic log", e.location);
                    sync_warned = true;
                }
                "utclogdirectories"
                | "compressalogs"
                | "wildcardexclusionlog"
                | "dynamicsynclogcolumns"
                | "markexternalcommunitymessages" => {}
                _ => {}
            }
        }
        if let Some(p) = global_log_path.filter(|p| !p.is_empty()) {
            c.path = p.to_string();
        }
        if c.wildcard {
            // pLogger: wildcard logging forces the async log on.
            c.async_log = true;
        }
        Ok(c)
    }
}

/// The files of one logging session.
struct Session {
    dir: PathBuf,
    root: String,
    alog: AlogWriter<BufWriter<File>>,
    ylog: BufWriter<File>,
}

/// pLogger as a [`MoosApp`].
pub struct LoggerApp {
    mission_file: Option<PathBuf>,
    global_log_path: Option<String>,
    cfg: LoggerConfig,
    session: Option<Session>,
    start: f64,
    /// A file error, reported once (the app then quits: no silent data loss).
    failed: Option<String>,
    logged: u64,
}

impl LoggerApp {
    /// A logger for a mission file (copied beside the alog) and its `GlobalLogPath`.
    pub fn new(mission_file: Option<PathBuf>, global_log_path: Option<String>) -> Self {
        LoggerApp {
            mission_file,
            global_log_path,
            cfg: LoggerConfig::default(),
            session: None,
            start: 0.0,
            failed: None,
            logged: 0,
        }
    }

    /// The session folder, once opened.
    pub fn directory(&self) -> Option<&Path> {
        self.session.as_ref().map(|s| s.dir.as_path())
    }

    /// Postings written so far.
    pub fn logged(&self) -> u64 {
        self.logged
    }

    fn wanted(&self, var: &str) -> bool {
        if self.cfg.logs.iter().any(|(v, _)| v == var)
            || var == "MOOS_DEBUG"
            || var == "MOOS_SYSTEM"
        {
            return true;
        }
        if !self.cfg.wildcard {
            return false;
        }
        let accepted = self.cfg.wildcard_patterns.is_empty()
            || self.cfg.wildcard_patterns.iter().any(|p| wild_match(p.as_bytes(), var.as_bytes()));
        let omitted =
            self.cfg.wildcard_omit.iter().any(|p| wild_match(p.as_bytes(), var.as_bytes()));
        accepted && !omitted
    }

    fn open(&mut self, now: f64) -> Result<Vec<Posting>, String> {
        self.start = now;
        let wall = moos_bridge::client::clock::unix_now();
        let date = CivilTime::from_unix_utc(wall.floor() as i64);
        let root = alog::log_root_name(&self.cfg.stem, self.cfg.time_stamp.then_some(&date));
        let mut path = self.cfg.path.clone();
        if path.len() > 1 && path.ends_with('/') {
            path.pop();
        }
        let dir_text = format!("{path}/{root}");
        let dir = PathBuf::from(&dir_text);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{dir_text}: cannot create: {e}"))?;
        let file = |ext: &str| -> Result<(String, File), String> {
            let name = format!("{dir_text}/{root}.{ext}");
            let f = File::create(&name).map_err(|e| format!("{name}: cannot create: {e}"))?;
            Ok((name, f))
        };
        let opened = date.ctime();
        let (alog_name, alog_file) = file("alog")?;
        let (_, blog_file) = file("blog")?;
        let mut w = AlogWriter::new(BufWriter::new(alog_file))
            .with_precision(self.cfg.precision)
            .with_type_marking(self.cfg.mark_type)
            .with_blog(BufWriter::new(blog_file), format!("{root}.blog"));
        w.write_header(&alog_name, &opened, now).map_err(|e| format!("{alog_name}: {e}"))?;
        let (ylog_name, ylog_file) = file("ylog")?;
        let mut ylog = BufWriter::new(ylog_file);
        ylog.write_all(alog::banner(&ylog_name, &opened, now, self.cfg.mark_type).as_bytes())
            .map_err(|e| format!("{ylog_name}: {e}"))?;
        // The mission file copy, `ROOT._moos`, with a banner.
        if let Some(m) = &self.mission_file {
            let name = format!("{dir_text}/{root}._moos");
            match std::fs::read(m) {
                Ok(bytes) => {
                    let mut text = alog::banner(&name, &opened, now, false).into_bytes();
                    text.extend_from_slice(&bytes);
                    if !bytes.ends_with(b"\n") {
                        text.push(b'\n');
                    }
                    std::fs::write(&name, text).map_err(|e| format!("{name}: {e}"))?;
                }
                Err(e) => tracing::warn!(
                    "unable to create a back up of the mission file {}: {e}",
                    m.display()
                ),
            }
        }
        if let Some(s) = &self.cfg.summary_file {
            if let Err(e) = std::fs::write(s, format!("LastOpenedLoggingDirectory={dir_text}\n")) {
                tracing::warn!("{s}: {e}");
            }
        }
        tracing::info!(dir = %dir_text, "logging");
        self.session = Some(Session { dir, root, alog: w, ylog });
        Ok(vec![Posting::notify("LOGGER_DIRECTORY", dir_text)])
    }

    fn fail(&mut self, why: String) -> Vec<Posting> {
        tracing::error!("{why}");
        self.failed = Some(why.clone());
        vec![Posting::SetAppError(Some(why)), Posting::Quit]
    }

    fn ensure_open(&mut self, now: f64) -> Vec<Posting> {
        if self.session.is_some() || self.failed.is_some() {
            return Vec::new();
        }
        match self.open(now) {
            Ok(p) => p,
            Err(e) => self.fail(e),
        }
    }

    fn log(&mut self, m: &Message) -> std::io::Result<()> {
        let Some(s) = self.session.as_mut() else { return Ok(()) };
        let var = String::from_utf8_lossy(&m.key);
        let mut src = String::from_utf8_lossy(&m.source).into_owned();
        if self.cfg.log_aux_src && !m.source_aux.is_empty() {
            src.push(':');
            src.push_str(&String::from_utf8_lossy(&m.source_aux));
        }
        let t = m.time - self.start;
        let sval;
        let value = match m.data_type {
            DataType::Double => AlogValue::Double(m.dval),
            DataType::Binary => AlogValue::Binary(&m.sval),
            _ => {
                sval = String::from_utf8_lossy(&m.sval);
                AlogValue::Str(&sval)
            }
        };
        if self.cfg.async_log {
            s.alog.write_entry(t, &var, &src, value)?;
            self.logged += 1;
        }
        if var == "MOOS_DEBUG" || var == "MOOS_SYSTEM" {
            let v = match m.data_type {
                DataType::Double => format!("{}", m.dval),
                _ => String::from_utf8_lossy(&m.sval).replace('\n', ""),
            };
            writeln!(s.ylog, "{:<10} {:<20} {:<20} {:<20} ", format!("{t:.3}"), var, src, v)?;
        }
        Ok(())
    }
}

impl MoosApp for LoggerApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        self.cfg = LoggerConfig::from_block(cfg, self.global_log_path.as_deref())?;
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        let mut v = vec![
            Subscription::var("MOOS_DEBUG", 0.0),
            Subscription::var("MOOS_SYSTEM", 0.0),
            Subscription::var("LOGGER_RESTART", 0.5),
        ];
        for (name, period) in &self.cfg.logs {
            v.push(Subscription::var(name.clone(), *period));
        }
        if self.cfg.wildcard {
            v.push(Subscription::wildcard("*", "*", 0.0));
        }
        v
    }

    fn on_connect(&mut self, now: f64) -> Vec<Posting> {
        self.ensure_open(now)
    }

    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting> {
        let mut out = self.ensure_open(now);
        let mut restart = false;
        for m in mail {
            let var = std::str::from_utf8(&m.key).unwrap_or("");
            if var == "LOGGER_RESTART" {
                restart = true;
            }
            if !self.wanted(var) {
                continue;
            }
            if let Err(e) = self.log(m) {
                let dir = self.directory().map(|d| d.display().to_string()).unwrap_or_default();
                out.extend(self.fail(format!("{dir}: writing the log: {e}")));
                return out;
            }
        }
        if restart {
            if let Some(mut s) = self.session.take() {
                let _ = s.alog.flush();
                let _ = s.ylog.flush();
            }
            out.extend(self.ensure_open(now));
        }
        out
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let mut out = self.ensure_open(now);
        if let Some(s) = self.session.as_mut() {
            // pLogger flushes every Iterate.
            let r = s.alog.flush().and_then(|_| s.ylog.flush());
            if let Err(e) = r {
                let why = format!("{}: flushing the log: {e}", s.dir.display());
                out.extend(self.fail(why));
            }
        }
        out
    }
}

impl Drop for LoggerApp {
    fn drop(&mut self) {
        if let Some(s) = self.session.as_mut() {
            if let Err(e) = s.alog.flush().and_then(|_| s.ylog.flush()) {
                tracing::error!("{}/{}.alog: {e}", s.dir.display(), s.root);
            }
        }
    }
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = pLogger\n{\n  AppTick   = 8\n  CommsTick = 8\n\n  \
     AsyncLog = true                 // write the .alog\n  \
     File     = XLOG_SHORESIDE       // stem of the folder and file names (MOOSLog)\n  \
     PATH     = ./                   // where the folder goes (GlobalLogPath wins)\n  \
     FileTimeStamp = true            // STEM_D_M_YYYY_____HH_MM_SS\n  \
     LogAuxSrc = true                // source written SRC:AUX\n  \
     WildCardLogging = true          // log every variable\n  \
     WildCardOmitPattern = *_STATUS  // except these (MISSION_FILE always)\n  \
     Log = NODE_REPORT @ 0           // or name variables: VAR @ MIN_INTERVAL\n  \
     DoublePrecision = 5\n  MarkDataType = false\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    "pLogger (mmocic log): the community's .alog, in pLogger's format\n\n\
     SUBSCRIPTIONS:\n  every `Log = VAR` variable; with WildCardLogging every variable \
     (wildcard * *); MOOS_DEBUG, MOOS_SYSTEM, LOGGER_RESTART\n\n\
     PUBLICATIONS:\n  LOGGER_DIRECTORY (string): the session folder\n  \
     PLOGGER_STATUS (string): harness status every 2 s\n\n\
     FILES:\n  PATH/ROOT/ROOT.alog, ROOT._moos (mission copy), ROOT.ylog, ROOT.blog\n"
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mission_files::moos::MoosFile;

    fn block(text: &str) -> ProcessConfig {
        let f = MoosFile::parse(
            &format!("ProcessConfig = pLogger\n{{\n{text}\n}}\n"),
            Path::new("m.moos"),
        )
        .unwrap();
        f.process_config("pLogger").unwrap().clone()
    }

    #[test]
    fn keys_are_read_as_plogger_reads_them() {
        let c = LoggerConfig::from_block(
            &block(
                "AsyncLog = true\nLog = NAV_X @ 0\nLog = NAV_Y @ 0.5 NOSYNC\nLog = DESIRED_SPEED\n\
                 WildCardLogging = true\nWildCardOmitPattern = *_STATUS\nLogAuxSrc = true\n\
                 File = XLOG_X\nPATH = ./logs/\nFileTimeStamp = false",
            ),
            None,
        )
        .unwrap();
        assert_eq!(
            c.logs,
            vec![
                ("NAV_X".to_string(), 0.0),
                ("NAV_Y".to_string(), 0.5),
                ("DESIRED_SPEED".to_string(), DEFAULT_LOG_PERIOD)
            ]
        );
        assert!(c.wildcard && c.log_aux_src && !c.time_stamp);
        assert_eq!(c.wildcard_omit, vec!["MISSION_FILE".to_string(), "*_STATUS".to_string()]);
        assert_eq!((c.stem.as_str(), c.path.as_str()), ("XLOG_X", "./logs/"));
        let g = LoggerConfig::from_block(&block("PATH = a"), Some("/g")).unwrap();
        assert_eq!(g.path, "/g");
        assert!(LoggerConfig::from_block(&block("AsyncLog = maybe"), None).is_err());
        assert!(LoggerConfig::from_block(&block("Log = X @ fast"), None).is_err());
    }

    #[test]
    fn wildcard_filter() {
        let mut app = LoggerApp::new(None, None);
        app.on_startup(&block("WildCardLogging = true\nWildCardOmitPattern = *_STATUS")).unwrap();
        assert!(app.wanted("NAV_X"));
        assert!(!app.wanted("PHELMIVP_STATUS"));
        assert!(!app.wanted("MISSION_FILE"));
        let mut app = LoggerApp::new(None, None);
        app.on_startup(&block("Log = NAV_X @ 0")).unwrap();
        assert!(app.wanted("NAV_X") && !app.wanted("NAV_Y") && app.wanted("MOOS_DEBUG"));
    }
}
