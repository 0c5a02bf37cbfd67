//! A small app harness in the spirit of CMOOSApp (spec §12, §14.3; core-moos `App/MOOSApp.cpp`).
//!
//! Apps implement [`MoosApp`], which is **sans-IO**: it gets its `ProcessConfig` block, mail
//! and the MOOS time as arguments and answers with [`Posting`]s. [`AppCore`] adds what CMOOSApp
//! adds around an app (mail sorted by time, `<APP>_STATUS` every 2 s of MOOS time, the
//! published/subscribed bookkeeping), still without sockets, so apps and the core are unit
//! testable. [`run_app`] drives an `AppCore` with a real [`crate::client`] connection:
//! AppTick pacing (warped like `MOOSPause`), mail fetch, Iterate, re-registration on reconnect.
//!
//! ```no_run
//! use moos_bridge::app::{self, MoosApp, Posting, ProcessConfig, Subscription, AppError, Launch};
//! use moos_bridge::codec::Message;
//!
//! struct Doubler { gain: f64, last: Option<f64> }
//! impl MoosApp for Doubler {
//!     fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
//!         if let Some(e) = cfg.get("gain") {
//!             self.gain = e.value.parse().map_err(|_| AppError::config(e, "gain must be a number"))?;
//!         }
//!         Ok(())
//!     }
//!     fn registrations(&self) -> Vec<Subscription> { vec![Subscription::var("IN", 0.0)] }
//!     fn on_new_mail(&mut self, mail: &[Message], _now: f64) -> Vec<Posting> {
//!         self.last = mail.iter().rev().find(|m| m.key.as_ref() == b"IN").map(|m| m.dval);
//!         Vec::new()
//!     }
//!     fn iterate(&mut self, _now: f64) -> Vec<Posting> {
//!         self.last.take().map(|v| vec![Posting::notify("OUT", v * self.gain)]).unwrap_or_default()
//!     }
//! }
//! # async fn demo() -> Result<(), AppError> {
//! let launch = Launch::from_args("pDoubler", &["mission.moos".to_string()])?;
//! let (settings, block) = launch.load()?;
//! app::run_app(Doubler { gain: 2.0, last: None }, settings, block, std::future::pending()).await?;
//! # Ok(()) }
//! ```

mod launch;
mod runner;

use std::collections::BTreeSet;

pub use launch::{AppSettings, IterateMode, Launch};
pub use mission_files::moos::{Entry, MoosFile, ProcessConfig};
pub use runner::{run_app, termination_signal};

use crate::client::{ClientError, Value};
use crate::codec::{Message, MsgType};

/// How often CMOOSApp posts `<APP>_STATUS` (MOOS seconds).
pub const STATUS_PERIOD: f64 = 2.0;

/// A subscription an app wants; the client keeps it and re-sends it after every reconnect.
#[derive(Debug, Clone, PartialEq)]
pub enum Subscription {
    /// One variable with a minimum interval (s).
    Var {
        /// Variable name.
        name: String,
        /// Minimum interval between notifications, seconds.
        interval: f64,
    },
    /// A wildcard subscription (§7.3).
    Wildcard {
        /// Pattern over variable names.
        var_pattern: String,
        /// Pattern over writer names.
        app_pattern: String,
        /// Minimum interval, seconds.
        interval: f64,
    },
}

impl Subscription {
    /// A plain subscription.
    pub fn var(name: impl Into<String>, interval: f64) -> Self {
        Subscription::Var { name: name.into(), interval }
    }

    /// A wildcard subscription.
    pub fn wildcard(
        var_pattern: impl Into<String>,
        app_pattern: impl Into<String>,
        interval: f64,
    ) -> Self {
        Subscription::Wildcard {
            var_pattern: var_pattern.into(),
            app_pattern: app_pattern.into(),
            interval,
        }
    }
}

/// What an app asks the harness to do.
#[derive(Debug, Clone, PartialEq)]
pub enum Posting {
    /// Publish a value (stamped with the MOOS time unless `time` is given).
    Notify {
        /// Variable.
        var: String,
        /// Value.
        value: Value,
        /// Optional `source_aux`.
        source_aux: Option<String>,
        /// Explicit time stamp (MOOS time).
        time: Option<f64>,
    },
    /// Subscribe (kept across reconnects).
    Subscribe(Subscription),
    /// Unsubscribe from a variable.
    Unregister(String),
    /// Remove a wildcard subscription.
    UnregisterWildcard {
        /// Pattern over variable names.
        var_pattern: String,
        /// Pattern over writer names.
        app_pattern: String,
    },
    /// Set or clear the app error reported in `<APP>_STATUS` (`AppErrorFlag`, `AppErrorReason`).
    SetAppError(Option<String>),
    /// Stop the app (the harness flushes and disconnects).
    Quit,
}

impl Posting {
    /// `var = value`, stamped with the MOOS time.
    pub fn notify(var: impl Into<String>, value: impl Into<Value>) -> Self {
        Posting::Notify { var: var.into(), value: value.into(), source_aux: None, time: None }
    }

    /// `var = value` with a `source_aux`.
    pub fn notify_aux(
        var: impl Into<String>,
        value: impl Into<Value>,
        aux: impl Into<String>,
    ) -> Self {
        Posting::Notify {
            var: var.into(),
            value: value.into(),
            source_aux: Some(aux.into()),
            time: None,
        }
    }

    /// `var = value` stamped with `time`.
    pub fn notify_at(var: impl Into<String>, value: impl Into<Value>, time: f64) -> Self {
        Posting::Notify { var: var.into(), value: value.into(), source_aux: None, time: Some(time) }
    }
}

/// Errors of the harness and of apps.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    /// A bad configuration value; `location` is `FILE:LINE:COL` when it comes from a file.
    #[error("{location}{message}")]
    Config {
        /// `FILE:LINE:COL: ` or empty.
        location: String,
        /// What is wrong.
        message: String,
    },
    /// The mission file could not be read.
    #[error("mission file: {0}")]
    Mission(#[from] mission_files::ParseError),
    /// Bad command-line arguments.
    #[error("{0}")]
    Usage(String),
    /// The MOOS connection failed for good.
    #[error(transparent)]
    Client(#[from] ClientError),
    /// The app gave up.
    #[error("{0}")]
    App(String),
}

/// A mission global the typed reader refused, at the value's `FILE:LINE:COL`.
impl From<mission_files::moos::GlobalError> for AppError {
    fn from(e: mission_files::moos::GlobalError) -> Self {
        AppError::Config {
            location: format!("{}: ", e.location),
            message: format!("{} {:?} {}", e.key, e.value, e.why),
        }
    }
}

impl AppError {
    /// A configuration error pointing at an entry of the mission file.
    pub fn config(entry: &Entry, message: impl Into<String>) -> Self {
        AppError::Config {
            location: format!("{}: ", entry.value_location),
            message: message.into(),
        }
    }

    /// A configuration error without a location.
    pub fn config_plain(message: impl Into<String>) -> Self {
        AppError::Config { location: String::new(), message: message.into() }
    }
}

/// An app. Sans-IO: time comes in as the MOOS time `now` (warp and skew applied).
pub trait MoosApp: Send {
    /// Read the app's `ProcessConfig` block (empty if the mission has none). Called once,
    /// before connecting. An error stops the app (CMOOSApp: OnStartUp returning false).
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError>;

    /// Subscriptions, asked once after `on_startup`; the client keeps and replays them.
    fn registrations(&self) -> Vec<Subscription> {
        Vec::new()
    }

    /// Called after each (re)connection, after the registrations were re-sent
    /// (CMOOSApp's OnConnectToServer).
    fn on_connect(&mut self, _now: f64) -> Vec<Posting> {
        Vec::new()
    }

    /// New mail since the previous call, oldest first (sorted by time stamp unless the
    /// mission says `SortMailByTime = false`). Only `'N'` messages.
    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting>;

    /// One AppTick of work.
    fn iterate(&mut self, now: f64) -> Vec<Posting>;
}

/// Process figures for the status string (the runner reads them from `/proc`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ProcessFigures {
    /// CPU load in percent since the previous status.
    pub cpuload: f64,
    /// Resident memory, kB.
    pub memory_kb: u64,
    /// Peak resident memory, kB.
    pub memory_max_kb: u64,
}

/// CMOOSApp's behaviour around an app, without I/O.
pub struct AppCore<A: MoosApp> {
    app: A,
    settings: AppSettings,
    start_time: Option<f64>,
    last_status: Option<f64>,
    iterations: u64,
    mail_batches: u64,
    published: BTreeSet<String>,
    subscribed: BTreeSet<String>,
    app_error: Option<String>,
    quit: bool,
    /// `<APPNAME>_STATUS`, formed once (it is compared with every posting).
    status_var: String,
}

impl<A: MoosApp> AppCore<A> {
    /// Wrap an app.
    pub fn new(app: A, settings: AppSettings) -> Self {
        let status_var = format!("{}_STATUS", settings.app_name.to_uppercase());
        AppCore {
            app,
            settings,
            start_time: None,
            last_status: None,
            iterations: 0,
            mail_batches: 0,
            published: BTreeSet::new(),
            subscribed: BTreeSet::new(),
            app_error: None,
            quit: false,
            status_var,
        }
    }

    /// The app.
    pub fn app(&self) -> &A {
        &self.app
    }

    /// The app, mutably.
    pub fn app_mut(&mut self) -> &mut A {
        &mut self.app
    }

    /// Give the app back.
    pub fn into_app(self) -> A {
        self.app
    }

    /// The settings.
    pub fn settings(&self) -> &AppSettings {
        &self.settings
    }

    /// Iterations done.
    pub fn iterations(&self) -> u64 {
        self.iterations
    }

    /// A [`Posting::Quit`] was seen.
    pub fn quit_requested(&self) -> bool {
        self.quit
    }

    /// Start-up: the app reads its block; returns its subscriptions as postings.
    pub fn startup(&mut self, cfg: &ProcessConfig, now: f64) -> Result<Vec<Posting>, AppError> {
        self.start_time = Some(now);
        self.app.on_startup(cfg)?;
        let subs = self.app.registrations();
        Ok(self.track(subs.into_iter().map(Posting::Subscribe).collect()))
    }

    /// After a (re)connection.
    pub fn connected(&mut self, now: f64) -> Vec<Posting> {
        let p = self.app.on_connect(now);
        self.track(p)
    }

    /// New mail: keep `'N'` messages, sort by time (stable) if configured, hand to the app.
    pub fn mail(&mut self, mut mail: Vec<Message>, now: f64) -> Vec<Posting> {
        mail.retain(|m| m.kind == MsgType::Notify);
        if mail.is_empty() {
            return Vec::new();
        }
        if self.settings.sort_mail_by_time {
            mail.sort_by(|a, b| a.time.total_cmp(&b.time));
        }
        self.mail_batches += 1;
        let p = self.app.on_new_mail(&mail, now);
        self.track(p)
    }

    /// Is `<APP>_STATUS` due at `now`? (So a runner samples process figures only then.)
    pub fn status_due(&self, now: f64) -> bool {
        self.last_status.is_none_or(|t| (now - t).abs() > STATUS_PERIOD)
    }

    /// One tick: `<APP>_STATUS` when due (every [`STATUS_PERIOD`] of MOOS time, first one at
    /// the first tick), then the app's iterate.
    pub fn tick(&mut self, now: f64, figures: Option<ProcessFigures>) -> Vec<Posting> {
        let mut out = Vec::new();
        if self.status_due(now) {
            self.last_status = Some(now);
            out.push(Posting::notify(self.status_var.clone(), self.status_string(now, figures)));
        }
        self.iterations += 1;
        out.extend(self.app.iterate(now));
        self.track(out)
    }

    /// `<APPNAME>_STATUS`, upper-cased.
    pub fn status_var(&self) -> &str {
        &self.status_var
    }

    /// The status text CMOOSApp publishes (§12), e.g.
    /// `AppErrorFlag=false,Uptime=2.5,cpuload=1.2,memory_kb=4608,memory_max_kb=4700,MOOSName=pX,Publishing="A,B,",Subscribing="C,"`.
    pub fn status_string(&self, now: f64, figures: Option<ProcessFigures>) -> String {
        let mut s = String::new();
        match &self.app_error {
            Some(reason) => {
                s.push_str("AppErrorFlag=true,");
                s.push_str(&format!("AppErrorReason={reason},"));
            }
            None => s.push_str("AppErrorFlag=false,"),
        }
        let uptime = now - self.start_time.unwrap_or(now);
        s.push_str(&format!("Uptime={},", crate::codec::format_interval(uptime)));
        if let Some(f) = figures {
            s.push_str(&format!(
                "cpuload={},memory_kb={},memory_max_kb={},",
                mission_files::mbutils::format_g(f.cpuload, 4),
                f.memory_kb,
                f.memory_max_kb
            ));
        }
        s.push_str(&format!("MOOSName={},", self.settings.app_name));
        let mut published = self.published.clone();
        // The status variable itself is published from its first posting on.
        if self.last_status.is_some() {
            published.insert(self.status_var.clone());
        }
        let list = |set: &BTreeSet<String>| set.iter().map(|v| format!("{v},")).collect::<String>();
        s.push_str(&format!("Publishing=\"{}\",", list(&published)));
        s.push_str(&format!("Subscribing=\"{}\"", list(&self.subscribed)));
        s
    }

    /// Record what the postings publish / subscribe; handle the harness-level ones.
    fn track(&mut self, postings: Vec<Posting>) -> Vec<Posting> {
        let mut out = Vec::with_capacity(postings.len());
        for p in postings {
            match &p {
                // (Looked up first: no allocation for a variable already recorded.)
                Posting::Notify { var, .. }
                    if *var != self.status_var && !self.published.contains(var) =>
                {
                    self.published.insert(var.clone());
                }
                Posting::Subscribe(Subscription::Var { name, .. })
                    if !self.subscribed.contains(name) =>
                {
                    self.subscribed.insert(name.clone());
                }
                Posting::Unregister(name) => {
                    self.subscribed.remove(name);
                }
                Posting::SetAppError(e) => {
                    self.app_error = e.clone();
                    continue;
                }
                Posting::Quit => self.quit = true,
                _ => {}
            }
            out.push(p);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    /// The status string's cpuload is `std::setprecision(4)` default-float output (CMOOSApp's
    /// status), i.e. MBUtils' `%g` rule: the exponent is taken after rounding, and C++'s
    /// exponent form (issue 17: this was a third formatter that took the exponent before
    /// rounding and printed Rust's `1.000e5`).
    #[test]
    fn cpuload_is_setprecision_4() {
        for (x, want) in [
            (1.227, "1.227"),
            (0.31166, "0.3117"),
            (12.0, "12"),
            (0.0, "0"),
            (9.99996, "10"),
            (99999.5, "1e+05"),
            (123456.0, "1.235e+05"),
            (0.0000999996, "0.0001"),
            (0.00001234, "1.234e-05"),
        ] {
            assert_eq!(mission_files::mbutils::format_g(x, 4), want, "{x}");
        }
    }
}
