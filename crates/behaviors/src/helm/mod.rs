//! The sans-IO IvP helm (pHelmIvP + HelmEngine, helm.md §3-§13).
//!
//! ```ignore
//! let files = vec![BhvFile::parse(&text, Path::new("alpha.bhv"))?];
//! let set = BehaviorSet::build(&files, registry, &config.domain, "abe")?;
//! let mut helm = Helm::new(config, set);
//! let startup: Vec<Posting> = helm.start(now);          // OnStartUp postings
//! helm.on_mail(&mails, now);                             // OnNewMail
//! let out: Vec<Posting> = helm.iterate(now);             // one Iterate
//! ```
//! The helm never reads a clock or a socket: time comes in as arguments, mail as [`Mail`],
//! everything it would `Notify` comes out as [`Posting`]s, in pHelmIvP's order. Like pHelmIvP
//! behind a MOOSDB, the helm expects its own postings to come back as mail for the variables
//! it registered ([`Helm::registrations`]); [`Helm::echo`] does that for in-process loops.

pub mod config;
pub use crate::contact_ledger as ledger;
pub mod modes;
pub mod set;
pub(crate) use crate::util;

use std::collections::{BTreeMap, BTreeSet, HashMap};

use ivp_functions::encoding::{encode_into, HELM_PACKET_SIZE};
use ivp_functions::{packetize, IvPFunction, IvPProblem};

use crate::behavior::apply_param;
use crate::behavior::{
    drain_outbox, BehaviorCore, BehaviorMessage, BehaviorState, FlagKind, HelmContext,
};
use crate::info_buffer::{InfoBuffer, Value};
pub use config::{ConfigWarning, HelmConfig};
pub use ledger::ContactLedger;
pub use modes::{ModeEntry, ModeSet};
use set::Entry;
pub use set::{BehaviorSet, BuildError, InitVar, LifeEvent};
use util::{compact, fixed};

/// One incoming MOOS message.
#[derive(Debug, Clone, PartialEq)]
pub struct Mail {
    /// Variable.
    pub var: String,
    /// Value.
    pub value: Value,
    /// Message time.
    pub time: f64,
    /// Posting process.
    pub source: String,
    /// Source auxiliary.
    pub source_aux: String,
    /// Community of the poster.
    pub community: String,
}

impl Mail {
    /// A message with an empty source.
    pub fn new(var: &str, value: impl Into<Value>, time: f64) -> Mail {
        Mail {
            var: var.to_string(),
            value: value.into(),
            time,
            source: String::new(),
            source_aux: String::new(),
            community: String::new(),
        }
    }
}

/// One outgoing posting (`Notify(var, value, aux)`).
#[derive(Debug, Clone, PartialEq)]
pub struct Posting {
    /// Variable.
    pub var: String,
    /// Value.
    pub value: Value,
    /// Source auxiliary (empty if none).
    pub aux: String,
}

impl Posting {
    fn new(var: &str, value: impl Into<Value>, aux: &str) -> Posting {
        Posting { var: var.to_string(), value: value.into(), aux: aux.to_string() }
    }
}

/// Helm status (helm.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HelmStatus {
    /// Enabled without control.
    Park,
    /// Enabled with control.
    Drive,
    /// A standby helm waiting for the primary to go silent.
    Standby,
    /// Disabled by a standby helm.
    Disabled,
    /// Configuration warnings.
    Malconfig,
}

impl HelmStatus {
    /// The IVPHELM_STATE text.
    pub fn as_str(self) -> &'static str {
        match self {
            HelmStatus::Park => "PARK",
            HelmStatus::Drive => "DRIVE",
            HelmStatus::Standby => "STANDBY",
            HelmStatus::Disabled => "DISABLED",
            HelmStatus::Malconfig => "MALCONFIG",
        }
    }
    fn enabled(self) -> bool {
        matches!(self, HelmStatus::Park | HelmStatus::Drive)
    }
}

/// What one decision iteration produced (MOOS-IvP `HelmReport`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HelmReport {
    /// Helm iteration.
    pub iteration: u64,
    /// Buffer time.
    pub time: f64,
    /// Number of objective functions.
    pub ofnum: usize,
    /// Total pieces of all functions.
    pub total_pcs_formed: usize,
    /// Decision per problem-domain variable.
    pub decisions: Vec<(String, f64)>,
    /// The solver's total utility (if solved).
    pub utility: Option<f64>,
    /// A behavior error or a bad function halted the decision.
    pub halted: bool,
    /// Why.
    pub halt_msg: String,
    /// Some non-constraint behavior produced a function.
    pub active_goal: bool,
    /// `VAR@VALUE#...` or `none`.
    pub modes: String,
    /// Active behaviors (set order) with pwt and pieces.
    pub active: Vec<(String, f64, usize)>,
    /// Running behaviors.
    pub running: Vec<String>,
    /// Idle behaviors.
    pub idle: Vec<String>,
    /// Disabled behaviors.
    pub disabled: Vec<String>,
    /// Behaviors completed this iteration.
    pub completed: Vec<String>,
}

impl HelmReport {
    /// The decision for `var`.
    pub fn decision(&self, var: &str) -> Option<f64> {
        self.decisions.iter().find(|(v, _)| v == var).map(|(_, d)| *d)
    }
}

const ALWAYS_REGISTERED: &[&str] = &[
    "DB_CLIENTS",
    "MOOS_MANUAL_OVERIDE",
    "MOOS_MANUAL_OVERRIDE",
    "RESTART_HELM",
    "IVPHELM_REJOURNAL",
    "BHV_ABLE_FILTER",
    "NAV_X",
    "NAV_Y",
    "NAV_SPEED",
    "NAV_HEADING",
    "NAV_DEPTH",
    "HELM_MAP_CLEAR",
];

const NODE_REPORT_VARS: &[&str] = &["AIS_REPORT", "NODE_REPORT", "AIS_REPORT_LOCAL"];

/// Why the helm stops the vehicle (IVPHELM_ALLSTOP, helm.md §5.4): pHelmIvP's reasons;
/// [`AllStop::as_str`] is the posted text (`clear` when the helm decides).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AllStop {
    /// The helm decided (every decision variable has a value).
    Clear,
    /// A behavior failed (the helm halted).
    BehaviorError,
    /// No behavior produced an objective function.
    NothingToDo,
    /// `goals_mandatory` and no goal behavior is active.
    NoGoalBehavior,
    /// Decision variables no behavior decided; the posted text, `MissingDecVars:A,B`.
    MissingDecVars(String),
    /// MOOS_MANUAL_OVERRIDE: the helm is not in control.
    ManualOverride,
    /// Another helm took over (IVPHELM_STATE of a standby helm).
    DisabledByStandbyHelm,
    /// Kept after the first `NothingToDo` / `MissingDecVars` (posted on a repeat).
    IncompleteOrEmptyDecision,
    /// Kept after the first `NoGoalBehavior` (posted on a repeat).
    NoActiveGoalBehavior,
}

impl AllStop {
    /// `MissingDecVars:` and the undecided variables, comma-separated.
    pub fn missing_dec_vars(vars: &[String]) -> AllStop {
        AllStop::MissingDecVars(format!("MissingDecVars:{}", vars.join(",")))
    }

    /// The posted text.
    pub fn as_str(&self) -> &str {
        match self {
            AllStop::Clear => "clear",
            AllStop::BehaviorError => "BehaviorError",
            AllStop::NothingToDo => "NothingToDo",
            AllStop::NoGoalBehavior => "NoGoalBehavior",
            AllStop::MissingDecVars(text) => text,
            AllStop::ManualOverride => "ManualOverride",
            AllStop::DisabledByStandbyHelm => "DisabledByStandbyHelm",
            AllStop::IncompleteOrEmptyDecision => "IncompleteOrEmptyDecision",
            AllStop::NoActiveGoalBehavior => "NoActiveGoalBehavior",
        }
    }
}

/// The helm (see the module documentation).
pub struct Helm {
    cfg: HelmConfig,
    set: BehaviorSet,
    info: InfoBuffer,
    ledger: ContactLedger,
    status: HelmStatus,
    standby_helm: bool,
    standby_last_heartbeat: f64,
    has_control: bool,
    started: bool,
    start_time: f64,
    iteration: u64,
    allstop: Option<AllStop>,
    no_decisions: u32,
    no_goal_decisions: u32,
    key_strings: HashMap<String, String>,
    key_doubles: HashMap<String, f64>,
    pending: Vec<Posting>,
    helm_start_posted: bool,
    hold_seen: Vec<bool>,
    init_vars_ready: bool,
    init_vars_done: bool,
    nav_warned: bool,
    prev_funcs: HashMap<String, IvPFunction>,
    /// The BHV_IPF encoding buffer, reused by every function of every iteration.
    ipf_text: String,
    problem: IvPProblem,
    report: HelmReport,
    prev_summary: Option<Vec<(String, String)>>,
    rejournal: bool,
    lists: [String; 4],
    bhv_count: Option<usize>,
    bhv_count_ever: Option<usize>,
    prev_compl_pending: String,
    prev_total_completed: Option<usize>,
    update_vars_summary: Option<String>,
    state_vars: Option<String>,
    registered: BTreeSet<String>,
    refresh_pending: bool,
    refresh_time: f64,
    comms_policy: String,
    /// The set changed (spawn, death, successful update): recompute variable lists.
    vars_dirty: bool,
    /// A behavior died: recompute on the next iteration.
    dirty_next: bool,
    out: Vec<Posting>,
    /// The IVPHELM_SUMMARY `ivpdomain` value, `"<domain spec>"` (the domain never changes).
    ivpdomain: String,
}

impl std::fmt::Debug for Helm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Helm")
            .field("status", &self.status)
            .field("iteration", &self.iteration)
            .field("set", &self.set)
            .finish()
    }
}

impl Helm {
    /// A helm over a built behavior set. A configuration with warnings makes it MALCONFIG.
    pub fn new(cfg: HelmConfig, set: BehaviorSet) -> Helm {
        let (status, standby_helm) = if cfg.is_malconfig() {
            (HelmStatus::Malconfig, false)
        } else if cfg.standby.is_some() {
            (HelmStatus::Standby, true)
        } else {
            (HelmStatus::Park, false)
        };
        let has_control = cfg.start_engaged && status != HelmStatus::Malconfig;
        let hold_seen = vec![false; cfg.hold_on_apps.len()];
        let ivpdomain = format!("\"{}\"", cfg.domain.to_moos_string());
        Helm {
            ivpdomain,
            problem: IvPProblem::with_helm_domain(cfg.domain.clone()),
            cfg,
            set,
            info: InfoBuffer::new(),
            ledger: ContactLedger::default(),
            status,
            standby_helm,
            standby_last_heartbeat: 0.0,
            has_control,
            started: false,
            start_time: 0.0,
            iteration: 0,
            allstop: None,
            no_decisions: 0,
            no_goal_decisions: 0,
            key_strings: HashMap::new(),
            key_doubles: HashMap::new(),
            pending: Vec::new(),
            helm_start_posted: false,
            hold_seen,
            init_vars_ready: false,
            init_vars_done: false,
            nav_warned: false,
            prev_funcs: HashMap::new(),
            ipf_text: String::new(),
            report: HelmReport::default(),
            prev_summary: None,
            rejournal: false,
            lists: Default::default(),
            bhv_count: None,
            bhv_count_ever: None,
            prev_compl_pending: String::new(),
            prev_total_completed: None,
            update_vars_summary: None,
            state_vars: None,
            registered: BTreeSet::new(),
            refresh_pending: false,
            refresh_time: 0.0,
            comms_policy: "open".to_string(),
            vars_dirty: true,
            dirty_next: false,
            out: Vec::new(),
        }
    }

    // ------------------------------------------------------------------ accessors

    /// Current status.
    pub fn status(&self) -> HelmStatus {
        self.status
    }
    /// The info buffer.
    pub fn info(&self) -> &InfoBuffer {
        &self.info
    }
    /// The behavior set.
    pub fn behaviors(&self) -> &BehaviorSet {
        &self.set
    }
    /// The contact ledger.
    pub fn ledger(&self) -> &ContactLedger {
        &self.ledger
    }
    /// The configuration.
    pub fn config(&self) -> &HelmConfig {
        &self.cfg
    }
    /// The last decision report.
    pub fn report(&self) -> &HelmReport {
        &self.report
    }
    /// Helm iteration count.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }
    /// Whether the helm has control (DRIVE when enabled).
    pub fn has_control(&self) -> bool {
        self.has_control
    }
    /// Every variable the helm has registered for (the app subscribes to these).
    pub fn registrations(&self) -> impl Iterator<Item = &str> {
        self.registered.iter().map(String::as_str)
    }

    fn notify(&mut self, var: &str, value: impl Into<Value>, aux: &str) {
        self.out.push(Posting::new(var, value, aux));
    }

    fn register(&mut self, var: &str) {
        if var.is_empty() || self.registered.contains(var) {
            return;
        }
        self.registered.insert(var.to_string());
        self.notify("IVPHELM_REGISTER", var, "");
    }

    // ------------------------------------------------------------------ startup

    /// OnStartUp (helm.md §4): helm-start hooks, initial variables, registrations, startup
    /// postings. Called automatically by the first [`on_mail`](Self::on_mail) /
    /// [`iterate`](Self::iterate) if not called explicitly.
    pub fn start(&mut self, now: f64) -> Vec<Posting> {
        if self.started {
            return std::mem::take(&mut self.pending);
        }
        self.started = true;
        self.start_time = now;
        self.info.set_now(now);
        self.info.set_start_time(now);
        if self.status == HelmStatus::Malconfig {
            for w in &self.cfg.warnings {
                tracing::warn!("pHelmIvP configuration warning: {w}");
            }
            let mut out = std::mem::take(&mut self.pending);
            out.push(Posting::new("IVPHELM_STATE", "MALCONFIG", ""));
            return out;
        }
        // Helm-start hooks (build order: templates and live behaviors), then "us" and the
        // parameters-complete hook for every live behavior.
        let templates = self.set.take_start_only();
        let mut start_msgs: Vec<BehaviorMessage> = Vec::new();
        {
            let (info, domain, own, ledger) =
                (&self.info, &self.cfg.domain, self.cfg.community.as_str(), &self.ledger);
            let ctx = HelmContext { info, iteration: 0, domain, ownship: own, contacts: ledger };
            let mut templates = templates;
            let n = self.set.entries.len();
            for i in 0..=n {
                for (_, t) in templates.iter_mut().filter(|(pos, _)| *pos == i) {
                    t.core_mut().set_time_of_creation(now);
                    t.on_helm_start(&ctx);
                    drain_outbox(t.as_mut(), info, &mut start_msgs);
                }
                if let Some(e) = self.set.entries.get_mut(i) {
                    e.bhv.core_mut().set_time_of_creation(now);
                    e.bhv.on_helm_start(&ctx);
                    drain_outbox(e.bhv.as_mut(), info, &mut start_msgs);
                }
            }
            for e in self.set.entries.iter_mut() {
                let _ = e.bhv.core_mut().set_param("us", own);
                e.bhv.on_set_param_complete(&ctx);
                // Postings from the parameters-complete hook go out with the first iteration.
            }
        }
        self.set.helm_start_msgs = start_msgs;
        // Initial variables, phase 1.
        let inits = self.set.inits.clone();
        for iv in &inits {
            if iv.var.contains(char::is_whitespace) {
                continue;
            }
            if iv.deferred {
                self.register(&iv.var);
            } else {
                self.info.set_value(&iv.var, &iv.value, now);
                self.notify(&iv.var, iv.value.clone(), "HELM_VAR_INIT");
            }
        }
        self.register("IVPHELM_STATE");
        self.handle_helm_start_messages();
        // Registrations.
        for v in ALWAYS_REGISTERED {
            self.register(v);
        }
        if let Some(v) = self.cfg.other_override_var.clone() {
            self.register(&v);
        }
        for v in NODE_REPORT_VARS.iter().chain(["NODE_REPORT_LOCAL"].iter()) {
            self.register(v);
        }
        for v in self.set.info_vars() {
            self.register(&v);
        }
        let files: Vec<String> = self.set.files.iter().map(|p| p.display().to_string()).collect();
        for f in files {
            self.notify("PLOGGER_CMD", format!("COPY_FILE_REQUEST = {f}"), "");
        }
        let dom = self.cfg.domain.to_moos_string();
        self.notify("IVPHELM_DOMAIN", dom, "");
        let ms = self.set.modes.descriptor();
        self.notify("IVPHELM_MODESET", ms, "");
        for v in [
            "IVPHELM_BHV_ACTIVE_CNT",
            "IVPHELM_BHV_IDLE_CNT",
            "IVPHELM_BHV_RUNNING_CNT",
            "IVPHELM_BHV_DISABLED_CNT",
        ] {
            self.notify(v, 0.0, "");
        }
        if let Some(a) = self.cfg.helm_alias.clone() {
            self.notify("IVPHELM_ALIAS", a, "");
        }
        let mut out = std::mem::take(&mut self.pending);
        out.append(&mut self.out);
        out
    }

    fn handle_helm_start_messages(&mut self) {
        if self.helm_start_posted || self.hold_seen.iter().any(|s| !s) {
            return;
        }
        self.helm_start_posted = true;
        let msgs = std::mem::take(&mut self.set.helm_start_msgs);
        let now = self.info.now();
        for m in msgs {
            let var = m.var.trim().to_string();
            if var.contains(char::is_whitespace) {
                continue;
            }
            self.info.set_value(&var, &m.value, now);
            self.notify(&var, m.value, "HELM_STARTUP_MSG");
        }
    }

    // ------------------------------------------------------------------ mail

    /// Feed back this helm's own postings as mail (what the MOOSDB does for registered
    /// variables), for in-process loops without a MOOSDB.
    pub fn echo(&mut self, postings: &[Posting], now: f64) {
        let mails: Vec<Mail> = postings
            .iter()
            .filter(|p| self.registered.contains(&p.var))
            .map(|p| Mail {
                var: p.var.clone(),
                value: p.value.clone(),
                time: now,
                source: self.cfg.app_name.clone(),
                source_aux: p.aux.clone(),
                community: self.cfg.community.clone(),
            })
            .collect();
        self.on_mail(&mails, now);
    }

    /// OnNewMail (helm.md §5.1). Postings caused by mail (e.g. IVPHELM_SKEW) are returned by
    /// the next [`iterate`](Self::iterate).
    pub fn on_mail(&mut self, mails: &[Mail], now: f64) {
        if !self.started {
            let out = self.start(now);
            self.pending = out;
        }
        if self.status == HelmStatus::Disabled {
            return;
        }
        self.info.set_now(now);
        for m in mails {
            if !self.skew_ok(m, now) {
                continue;
            }
            self.dispatch(m, now);
        }
        let cp = self.comms_policy.clone();
        self.info.set_string("COMMS_POLICY", &cp, now);
        if self.status == HelmStatus::Standby {
            self.check_for_take_over(now);
        }
        self.pending.append(&mut self.out);
    }

    fn skew_ok(&mut self, m: &Mail, now: f64) -> bool {
        let Some(ok_skew) = self.cfg.ok_skew else { return true };
        if m.var == "HELM_MAP_CLEAR" {
            return true;
        }
        if m.source == self.cfg.app_name
            && (m.community.is_empty() || m.community == self.cfg.community)
        {
            return true;
        }
        let skew = now - m.time;
        if skew.abs() > ok_skew {
            self.notify("IVPHELM_SKEW", format!("var={},skew={}", m.var, fixed(skew, 2)), "");
            tracing::warn!(var = %m.var, skew, "pHelmIvP: mail dropped for excessive time skew");
            return false;
        }
        true
    }

    fn dispatch(&mut self, m: &Mail, now: f64) {
        let var = m.var.as_str();
        let sval = m.value.as_str().unwrap_or("");
        let is_override = var == "MOOS_MANUAL_OVERRIDE"
            || var == "MOOS_MANUAL_OVERIDE"
            || self.cfg.other_override_var.as_deref() == Some(var);
        if is_override {
            if sval.eq_ignore_ascii_case("false") {
                self.has_control = true;
            } else if sval.eq_ignore_ascii_case("true") && self.cfg.allow_park {
                self.has_control = false;
            }
            self.update_status();
            self.info.set_value(var, &m.value, m.time);
            return;
        }
        match var {
            "IVPHELM_STATE" => {
                let own = m.source == self.cfg.app_name;
                if own {
                    self.init_vars_ready = true;
                } else if self.status == HelmStatus::Standby {
                    if sval != "STANDBY" {
                        self.standby_last_heartbeat = now;
                    }
                } else if sval != "STANDBY"
                    && !sval.is_empty()
                    && self.status.enabled()
                    && !self.standby_helm
                {
                    // Another helm took over.
                    self.post_all_stop(AllStop::DisabledByStandbyHelm);
                    self.status = HelmStatus::Disabled;
                }
            }
            "DB_CLIENTS" => {
                let clients: Vec<&str> = sval.split(',').map(str::trim).collect();
                for (i, app) in self.cfg.hold_on_apps.iter().enumerate() {
                    if clients.contains(&app.as_str()) {
                        self.hold_seen[i] = true;
                    }
                }
            }
            // Deviation: RESTART_HELM (rebuilding all behaviors from the files) is not
            // supported by the sans-IO helm; the request is logged and ignored.
            "RESTART_HELM" => tracing::warn!("pHelmIvP: RESTART_HELM is not supported; ignored"),
            "IVPHELM_REJOURNAL" => self.rejournal = true,
            "BHV_ABLE_FILTER" => {
                if !self.handle_able_filter(sval) {
                    tracing::warn!(filter = sval, "pHelmIvP: unhandled BHV_ABLE_FILTER");
                }
            }
            "NODE_REPORT_LOCAL" => self.node_report_local(sval, now),
            "COMMS_POLICY" => {
                let v = sval.to_ascii_lowercase();
                if matches!(v.as_str(), "open" | "lean" | "dire") {
                    self.comms_policy = v;
                }
            }
            "HELM_MAP_CLEAR" => self.refresh_pending = true,
            v if NODE_REPORT_VARS.contains(&v) => {
                match self.ledger.process_report(sval, now, &self.cfg.community) {
                    Ok(Some(name)) => {
                        let up = name.to_ascii_uppercase();
                        let (group, vtype) = self.ledger.group_type(&name);
                        self.info.set_string(&format!("{up}_NAV_GROUP"), &group, now);
                        self.info.set_string(&format!("{up}_NAV_TYPE"), &vtype, now);
                    }
                    Ok(None) => {}
                    // The helm's ledger keeps records as reported: it refuses nothing it parsed.
                    Err(ledger::LedgerError::Parse(e)) => {
                        tracing::warn!("pHelmIvP: bad node report: {e}")
                    }
                    Err(e) => tracing::warn!("pHelmIvP: bad node report: {e}"),
                }
                self.info.set_value(v, &m.value, m.time);
            }
            _ => {
                if m.source_aux != "HELM_VAR_INIT" {
                    self.info.set_value(var, &m.value, m.time);
                }
            }
        }
    }

    fn node_report_local(&mut self, report: &str, now: f64) {
        match crate::node_record::NodeRecord::parse(report) {
            Ok(r) if !r.name.is_empty() => {
                let up = r.name.to_ascii_uppercase();
                if !r.group.is_empty() {
                    self.info.set_string(&format!("{up}_NAV_GROUP"), &r.group, now);
                }
                if !r.vtype.is_empty() {
                    self.info.set_string(&format!("{up}_NAV_TYPE"), &r.vtype, now);
                }
                if !r.color.is_empty() {
                    self.info.set_string(&format!("{up}_NAV_COLOR"), &r.color, now);
                }
                if let Some(len) = r.length.filter(|l| *l != 0.0) {
                    self.info.set_double(&format!("{up}_NAV_LENGTH"), len, now);
                }
            }
            _ => tracing::warn!("pHelmIvP: unhandled NODE_REPORT_LOCAL"),
        }
    }

    fn handle_able_filter(&mut self, text: &str) -> bool {
        let mut action = String::new();
        let mut contact = String::new();
        for field in text.split(',') {
            let (k, v) = util::bite(field, '=');
            match k.to_ascii_lowercase().as_str() {
                "action" => action = v.to_ascii_lowercase(),
                "contact" => contact = v.to_string(),
                _ => return false,
            }
        }
        let disable = match action.as_str() {
            "disable" => true,
            "enable" => false,
            _ => return false,
        };
        if contact.is_empty() {
            return false;
        }
        for e in self.set.entries.iter_mut() {
            if e.bhv.core().contact == contact {
                e.bhv.core_mut().set_disabled(disable);
            }
        }
        true
    }

    fn check_for_take_over(&mut self, now: f64) {
        let Some(th) = self.cfg.standby else { return };
        if self.standby_last_heartbeat == 0.0 {
            return;
        }
        if now - self.standby_last_heartbeat > th {
            self.status = HelmStatus::Park;
            self.update_status();
        }
    }

    fn update_status(&mut self) {
        if self.status == HelmStatus::Drive && !self.has_control {
            self.status = HelmStatus::Park;
        } else if self.status == HelmStatus::Park && self.has_control {
            self.status = HelmStatus::Drive;
        }
    }

    // ------------------------------------------------------------------ iterate

    fn nav_known(&self) -> bool {
        let mut vars = vec!["NAV_X", "NAV_Y", "NAV_HEADING", "NAV_SPEED"];
        if self.cfg.domain.has_var("depth") {
            vars.push("NAV_DEPTH");
        }
        vars.iter().all(|v| self.info.is_known(v))
    }

    /// One helm iteration (helm.md §5.2) at time `now`; returns the postings in order.
    pub fn iterate(&mut self, now: f64) -> Vec<Posting> {
        if !self.started {
            let out = self.start(now);
            self.pending = out;
        }
        let mut result = std::mem::take(&mut self.pending);
        self.info.set_now(now);
        self.handle_helm_start_messages();
        // Deviation: IVPHELM_CPU / IVPHELM_CREATE_CPU / IVPHELM_LOOP_CPU need a clock and are
        // not posted by the sans-IO helm.
        self.update_status();
        let st = if self.status.enabled() && self.standby_helm {
            format!("{}+", self.status.as_str())
        } else {
            self.status.as_str().to_string()
        };
        if st != "DISABLED" || self.detect_change_s("IVPHELM_STATE", &st) {
            self.notify("IVPHELM_STATE", st, "");
        }
        if !self.status.enabled() {
            self.info.clear_deltas();
            result.append(&mut self.out);
            return result;
        }
        if !self.nav_known() {
            if !self.nav_warned && now - self.start_time > self.cfg.nav_grace {
                self.nav_warned = true;
                tracing::warn!("pHelmIvP: no NAV_X/NAV_Y/NAV_HEADING/NAV_SPEED yet; holding");
            }
            result.append(&mut self.out);
            return result;
        }
        if self.init_vars_ready && !self.init_vars_done {
            self.init_vars_done = true;
            let inits = self.set.inits.clone();
            for iv in inits.iter().filter(|i| i.deferred) {
                if !self.info.is_known(&iv.var) {
                    self.info.set_value(&iv.var, &iv.value, now);
                    self.notify(&iv.var, iv.value.clone(), "HELM_VAR_INIT");
                }
            }
        }
        // Contact ledger upkeep: contacts reasoned about by a behavior get twice the age.
        let keep: Vec<String> = self
            .set
            .entries
            .iter()
            .map(|e| e.bhv.core().contact.clone())
            .filter(|c| !c.is_empty())
            .collect();
        self.ledger.clear_stale(now, self.cfg.contact_max_age, &keep, 2.0);
        if !keep.is_empty() {
            self.notify("IVPHELM_CONTACT_SUMMARY", keep.join(","), "");
        }
        // Deviation: IVPHELM_LEDGER_SUMMARY (ContactLedger::getSummary) is not posted.
        if !self.has_control {
            self.post_all_stop(AllStop::ManualOverride);
            self.info.clear_deltas();
            result.append(&mut self.out);
            return result;
        }
        if now - self.start_time < 1.0 {
            result.append(&mut self.out);
            return result;
        }
        let messages = self.determine_next_decision(now);
        let update_results: Vec<String> = self
            .set
            .entries
            .iter_mut()
            .flat_map(|e| std::mem::take(&mut e.bhv.core_mut().update_results))
            .collect();
        for r in update_results {
            self.notify("IVPHELM_UPDATE_RESULT", r, "");
        }
        if self.refresh_pending && now - self.refresh_time > 2.0 {
            self.key_strings.clear();
            self.key_doubles.clear();
            self.refresh_time = now;
            self.refresh_pending = false;
        }
        let dirty = self.vars_dirty;
        if dirty {
            for v in self.set.info_vars() {
                self.register(&v);
            }
        }
        self.post_mode_messages();
        self.post_behavior_messages(messages);
        self.post_life_events(now);
        self.post_report();
        // All-stop and decisions (helm.md §5.4).
        let mut allstop = AllStop::Clear;
        if self.report.halted {
            allstop = AllStop::BehaviorError;
        } else if self.report.ofnum == 0 {
            allstop = AllStop::NothingToDo;
        } else if self.cfg.goals_mandatory && !self.report.active_goal {
            allstop = AllStop::NoGoalBehavior;
        }
        if allstop == AllStop::Clear {
            let missing: Vec<String> = self
                .cfg
                .domain
                .vars()
                .iter()
                .map(|v| v.name().to_string())
                .filter(|n| {
                    self.report.decision(n).is_none() && !self.cfg.optional_vars.contains(n)
                })
                .collect();
            if !missing.is_empty() {
                allstop = AllStop::missing_dec_vars(&missing);
                self.notify("BHV_ERROR", allstop.as_str().to_string(), "");
            }
        }
        if allstop != AllStop::Clear {
            self.post_all_stop(allstop.clone());
        } else {
            self.post_all_stop(AllStop::Clear);
            let vars: Vec<String> =
                self.cfg.domain.vars().iter().map(|v| v.name().to_string()).collect();
            for v in vars {
                if let Some(d) = self.report.decision(&v) {
                    let var = format!("{}{}", self.cfg.helm_prefix, desired_alias(&v));
                    self.notify(&var, d, "");
                }
            }
        }
        if dirty {
            let uv = self.update_var_summary();
            if self.update_vars_summary.as_deref() != Some(uv.as_str()) {
                self.update_vars_summary = Some(uv.clone());
                self.notify("IVPHELM_UPDATEVARS", uv, "");
            }
        }
        self.vars_dirty = std::mem::take(&mut self.dirty_next);
        if allstop != AllStop::Clear && self.cfg.allow_park && self.cfg.park_on_allstop {
            self.has_control = false;
        }
        self.info.clear_deltas();
        result.append(&mut self.out);
        result
    }

    fn update_var_summary(&self) -> String {
        let mut m: BTreeMap<&str, &str> = BTreeMap::new();
        for e in &self.set.entries {
            let c = e.bhv.core();
            if !c.update_var().is_empty() {
                m.insert(c.name(), c.update_var());
            }
        }
        m.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(",")
    }

    fn detect_change_s(&mut self, key: &str, value: &str) -> bool {
        if key.is_empty() {
            return true;
        }
        match self.key_strings.get(key) {
            Some(old) if old == value => false,
            _ => {
                self.key_strings.insert(key.to_string(), value.to_string());
                true
            }
        }
    }

    fn detect_change_d(&mut self, key: &str, value: f64) -> bool {
        if key.is_empty() {
            return true;
        }
        match self.key_doubles.get(key) {
            Some(old) if *old == value => false,
            _ => {
                self.key_doubles.insert(key.to_string(), value);
                true
            }
        }
    }

    /// pHelmIvP `postAllStop` (helm.md §5.4).
    fn post_all_stop(&mut self, msg: AllStop) {
        if !self.status.enabled() {
            return;
        }
        if self.allstop.as_ref() == Some(&msg) {
            return;
        }
        if matches!(msg, AllStop::NothingToDo | AllStop::MissingDecVars(_)) {
            self.no_decisions += 1;
        } else {
            self.no_decisions = 0;
        }
        if msg == AllStop::NoGoalBehavior {
            self.no_goal_decisions += 1;
        } else {
            self.no_goal_decisions = 0;
        }
        let clear = msg == AllStop::Clear;
        self.notify("IVPHELM_ALLSTOP", msg.as_str().to_string(), "");
        self.allstop = Some(msg);
        if clear {
            return;
        }
        if self.no_decisions == 1 {
            self.allstop = Some(AllStop::IncompleteOrEmptyDecision);
            return;
        }
        if self.no_goal_decisions == 1 {
            self.allstop = Some(AllStop::NoActiveGoalBehavior);
            return;
        }
        let vars: Vec<String> =
            self.cfg.domain.vars().iter().map(|v| v.name().to_string()).collect();
        for v in vars {
            self.notify(&desired_alias(&v), 0.0, "");
        }
    }

    // ------------------------------------------------------------------ engine

    /// HelmEngine::determineNextDecision (helm.md §5.3). Returns the behaviors' messages,
    /// per behavior in set order.
    fn determine_next_decision(&mut self, now: f64) -> Vec<(String, Vec<BehaviorMessage>)> {
        self.iteration += 1;
        let iteration = self.iteration;
        let mut report = HelmReport { iteration, time: now, ..HelmReport::default() };
        self.handle_spawnings(now);
        self.set.modes.evaluate(&mut self.info);
        report.modes = self.set.modes.summary();

        let mut funcs: BTreeMap<String, IvPFunction> = BTreeMap::new();
        let mut messages: Vec<(String, Vec<BehaviorMessage>)> =
            Vec::with_capacity(self.set.entries.len());
        let mut ipf_text = self.cfg.post_ipfs.then_some(&mut self.ipf_text);
        let mut any_update = false;
        let mut reusers: Vec<String> = Vec::new();
        {
            let (info, domain, own, ledger) =
                (&self.info, &self.cfg.domain, self.cfg.community.as_str(), &self.ledger);
            let ctx = HelmContext { info, iteration, domain, ownship: own, contacts: ledger };
            for e in self.set.entries.iter_mut() {
                e.bhv.core_mut().reset_state_ok();
                let prev = self.prev_funcs.get(e.bhv.core().name());
                let (ipf, state, updated) =
                    produce_of(e, &ctx, iteration, prev, ipf_text.as_deref_mut());
                any_update |= updated;
                let name = e.bhv.core().name().to_string();
                let mut msgs = Vec::new();
                drain_outbox(e.bhv.as_mut(), info, &mut msgs);
                match state {
                    BehaviorState::Active => {
                        if let Some(f) = &ipf {
                            report.active.push((name.clone(), f.pwt(), f.pdmap().len()));
                            if !e.bhv.is_constraint() {
                                report.active_goal = true;
                            }
                        }
                    }
                    BehaviorState::Running => report.running.push(name.clone()),
                    BehaviorState::Idle => report.idle.push(name.clone()),
                    BehaviorState::Disabled => report.disabled.push(name.clone()),
                    BehaviorState::Completed => report.completed.push(name.clone()),
                    BehaviorState::Unset => {}
                }
                let failed = !e.bhv.core().state_ok();
                if let Some(f) = ipf {
                    if e.bhv.may_skip_run() {
                        reusers.push(name.clone());
                    }
                    funcs.insert(name.clone(), f);
                }
                if failed {
                    let text = msgs
                        .iter()
                        .rev()
                        .find(|m| m.var == "BHV_ERROR")
                        .and_then(|m| m.value.as_str().map(str::to_string))
                        .unwrap_or_default();
                    report.halted = true;
                    report.halt_msg = format!("BHV_ERROR: {text}");
                    messages.push((name, msgs));
                    break;
                }
                messages.push((name, msgs));
            }
        }
        if any_update {
            self.vars_dirty = true;
        }
        self.prev_funcs.clear();
        if !report.halted {
            // Every function variable must be a helm-domain variable.
            'check: for f in funcs.values() {
                for v in f.domain().vars() {
                    if !self.cfg.domain.has_var(v.name()) {
                        report.halted = true;
                        report.halt_msg = format!("DomainVar {} not recognized", v.name());
                        break 'check;
                    }
                }
            }
        }
        if !report.halted {
            report.ofnum = funcs.len();
            report.total_pcs_formed = funcs.values().map(|f| f.pdmap().len()).sum();
            if !funcs.is_empty() {
                self.problem.clear();
                // Functions go to the solver (which normalizes and weights them in place);
                // a copy is kept only for behaviors that may ask for reuse.
                for (name, f) in std::mem::take(&mut funcs) {
                    if reusers.contains(&name) {
                        self.prev_funcs.insert(name, f.clone());
                    }
                    self.problem.add_function(f);
                }
                // The previous decision (helm-domain order) as a search hint: it only speeds
                // the solver up and never changes its result (ignored if the sizes differ).
                let prev = &self.report.decisions;
                if !prev.is_empty() && prev.len() == self.cfg.domain.size() {
                    let hint: Option<Vec<f64>> = self
                        .cfg
                        .domain
                        .vars()
                        .iter()
                        .map(|v| self.report.decision(v.name()))
                        .collect();
                    if let Some(h) = hint {
                        self.problem.add_hint(h);
                    }
                }
                match self.problem.solve() {
                    Ok(d) => {
                        report.utility = Some(d.utility);
                        for (k, v) in d.domain.vars().iter().enumerate() {
                            report.decisions.push((v.name().to_string(), d.values[k]));
                        }
                    }
                    Err(e) => tracing::warn!("pHelmIvP: no decision: {e}"),
                }
            }
        }
        if report.halted {
            for (name, f) in funcs {
                if reusers.contains(&name) {
                    self.prev_funcs.insert(name, f);
                }
            }
        }
        self.report = report;
        messages
    }

    fn handle_spawnings(&mut self, now: f64) {
        let iteration = self.iteration;
        for ti in 0..self.set.templates.len() {
            let strs = BehaviorSet::spawn_strings(&self.info, &self.set.templates[ti]);
            for s in strs {
                let t = &self.set.templates[ti];
                let bname = BehaviorSet::tok_name(&s);
                let full = format!("{}{}", t.prefix, bname);
                if self.set.name_taken(&full) || self.set.name_taken(&bname) {
                    continue;
                }
                if t.max_spawnings > 0 && t.spawns_made >= t.max_spawnings {
                    continue;
                }
                let spec = t.spec.clone();
                let prefix = t.prefix.clone();
                let kind = spec.kind.clone();
                match self.set.build_from_spec(&spec, &s) {
                    Ok(mut bhv) => {
                        bhv.core_mut().mark_spawned(&prefix);
                        bhv.core_mut().set_time_of_creation(now);
                        let (info, domain, own, ledger) = (
                            &self.info,
                            &self.cfg.domain,
                            self.cfg.community.as_str(),
                            &self.ledger,
                        );
                        let ctx =
                            HelmContext { info, iteration, domain, ownship: own, contacts: ledger };
                        // As in buildBehaviorFromSpec, every build runs the helm-start hook.
                        bhv.on_helm_start(&ctx);
                        bhv.on_set_param_complete(&ctx);
                        bhv.on_spawn(&ctx);
                        bhv.core_mut().post_flags(FlagKind::Spawn, true);
                        let name = bhv.core().name().to_string();
                        self.set.life_events.push(LifeEvent {
                            iteration,
                            time: now,
                            bname: name,
                            btype: kind,
                            event: "spawn".to_string(),
                            seed: s.clone(),
                        });
                        self.set.entries.push(Entry {
                            bhv,
                            state: BehaviorState::Unset,
                            state_time_entered: now,
                        });
                        self.set.total_ever += 1;
                        self.set.templates[ti].spawns_made += 1;
                        self.vars_dirty = true;
                    }
                    Err(e) => {
                        self.set.warnings.push(format!("Failed to spawn {full}: {e}"));
                        self.set.life_events.push(LifeEvent {
                            iteration,
                            time: now,
                            bname: full.clone(),
                            btype: kind,
                            event: "abort".to_string(),
                            seed: s.clone(),
                        });
                    }
                }
            }
        }
    }

    fn post_mode_messages(&mut self) {
        let results: Vec<(String, String)> = self.set.modes.results().to_vec();
        for (var, val) in results {
            // All mode variables share one de-duplication key (helm.md §11.3).
            if self.detect_change_s("mode_set", &val) {
                self.notify(&var, val, "HELM_MODE");
            }
        }
    }

    fn post_behavior_messages(&mut self, messages: Vec<(String, Vec<BehaviorMessage>)>) {
        let warnings = std::mem::take(&mut self.set.warnings);
        for (i, w) in warnings.iter().enumerate() {
            tracing::warn!("pHelmIvP: {w}");
            self.notify("IVPHELM_BHVSET_WARNING", format!("{i}:{w}"), "");
        }
        let n = self.set.entries.len();
        if self.bhv_count != Some(n) {
            self.bhv_count = Some(n);
            self.notify("IVPHELM_BHV_CNT", n as f64, "");
        }
        let ever = self.set.total_ever;
        if self.bhv_count_ever != Some(ever) {
            self.bhv_count_ever = Some(ever);
            self.notify("IVPHELM_BHV_CNT_EVER", ever as f64, "");
        }
        let iter = self.iteration;
        self.notify("IVPHELM_ITER", iter as f64, "");
        let now = self.info.now();
        for (bname, msgs) in messages {
            for m in msgs {
                if m.var == "BHV_IPF" {
                    // Already a packet (produce_of packetizes), posted with the behavior's
                    // name as the source auxiliary (the message's own name moves on).
                    self.out.push(Posting { var: m.var, value: m.value, aux: bname.clone() });
                    continue;
                }
                match m.var.as_str() {
                    "BHV_WARNING" => tracing::warn!("BHV_WARNING: {}", m.value),
                    "BHV_ERROR" => tracing::warn!("BHV_ERROR: {}", m.value),
                    _ => {}
                }
                let repeat = m.key.is_none();
                let key = m.key.clone().unwrap_or_else(|| "repeatable".to_string());
                let change = match &m.value {
                    Value::Str(s) => self.detect_change_s(&key, s),
                    Value::Num(d) => self.detect_change_d(&key, *d),
                };
                self.info.set_value(&m.var, &m.value, now);
                if change || repeat {
                    let aux = format!("{iter}:{bname}");
                    self.out.push(Posting { var: m.var, value: m.value, aux });
                }
            }
        }
        if self.vars_dirty {
            let sv = self.state_space_vars();
            if self.state_vars.as_deref() != Some(sv.as_str()) {
                self.state_vars = Some(sv.clone());
                self.notify("IVPHELM_STATEVARS", sv, "");
            }
        }
        let pending = !self.report.completed.is_empty();
        let cp = if pending { "true" } else { "false" }.to_string();
        if cp != self.prev_compl_pending {
            self.notify("IVPHELM_COMPLETED_PENDING", cp.clone(), &iter.to_string());
        }
        self.prev_compl_pending = cp;
        let mut removed = 0;
        let mut deaths = Vec::new();
        self.set.entries.retain(|e| {
            if e.state == BehaviorState::Completed {
                removed += 1;
                deaths.push((e.bhv.core().name().to_string(), e.bhv.core().kind().to_string()));
                false
            } else {
                true
            }
        });
        for (bname, btype) in deaths {
            // Completed behaviors are gone; the variable lists change next iteration.
            self.dirty_next = true;
            self.prev_funcs.remove(&bname);
            self.set.life_events.push(LifeEvent {
                iteration: iter,
                time: now,
                bname,
                btype,
                event: "death".to_string(),
                seed: String::new(),
            });
        }
        if self.prev_total_completed != Some(removed) {
            self.prev_total_completed = Some(removed);
            self.notify("IVPHELM_COMPLETED_COUNT", removed as f64, &iter.to_string());
        }
    }

    fn state_space_vars(&self) -> String {
        let mut out: Vec<String> = Vec::new();
        for e in &self.set.entries {
            let c = e.bhv.core();
            let mut vars: Vec<String> = c.conditions().iter().flat_map(|c| c.var_names()).collect();
            for k in [
                FlagKind::Run,
                FlagKind::RunX,
                FlagKind::Idle,
                FlagKind::End,
                FlagKind::Active,
                FlagKind::Inactive,
            ] {
                vars.extend(c.flags(k).iter().map(|f| f.var.clone()));
            }
            for v in vars {
                if !out.contains(&v) {
                    out.push(v);
                }
            }
        }
        out.join(",")
    }

    fn post_life_events(&mut self, now: f64) {
        let events = std::mem::take(&mut self.set.life_events);
        let htime = now - self.start_time;
        let iter = self.iteration;
        for ev in events {
            let s = format!("{},iter={}", ev.spec(htime), iter);
            self.notify("IVPHELM_LIFE_EVENT", s, "");
        }
    }

    /// IVPHELM_SUMMARY fields (HelmReport::getReportAsString): `(key, value)`; the decision
    /// summary is one field whose value already holds its `var=` keys.
    fn summary_fields(&self) -> Vec<(String, String)> {
        let r = &self.report;
        let mut f: Vec<(String, String)> = vec![
            ("iter".into(), r.iteration.to_string()),
            ("utc_time".into(), fixed(r.time, 2)),
            ("ofnum".into(), r.ofnum.to_string()),
            ("total_pcs_formed".into(), r.total_pcs_formed.to_string()),
            ("total_pcs_cached".into(), "0".into()),
            ("warnings".into(), "0".into()),
            // Deviation: CPU times need a clock; the sans-IO helm reports 0.00.
            ("solve_time".into(), "0.00".into()),
            ("create_time".into(), "0.00".into()),
            ("max_create_time".into(), "0.00".into()),
            ("max_solve_time".into(), "0.00".into()),
            ("max_loop_time".into(), "0.00".into()),
            ("loop_time".into(), "0.00".into()),
        ];
        let dec: Vec<String> = self
            .cfg
            .domain
            .vars()
            .iter()
            .map(|v| match r.decision(v.name()) {
                Some(d) => format!("var={}:{}", v.name(), compact(d, 5)),
                None => format!("var={}:varbalk", v.name()),
            })
            .collect();
        f.push(("".into(), dec.join(",")));
        let entry = |name: &str| self.set.entries.iter().find(|e| e.bhv.core().name() == name);
        let entered =
            |name: &str| fixed(entry(name).map(|e| e.state_time_entered).unwrap_or(0.0), 2);
        let upd = |name: &str| {
            entry(name)
                .map(|e| e.bhv.core().update_summary().to_string())
                .unwrap_or_else(|| "n/a".into())
        };
        let list = |v: Vec<String>| if v.is_empty() { "none".to_string() } else { v.join(":") };
        let short = |v: &[String]| {
            list(v.iter().map(|n| format!("{n}${}${}", entered(n), upd(n))).collect())
        };
        f.push(("halted".into(), r.halted.to_string()));
        f.push(("active_goal".into(), r.active_goal.to_string()));
        f.push(("modes".into(), r.modes.clone()));
        f.push(("running_bhvs".into(), short(&r.running)));
        let active = r
            .active
            .iter()
            .map(|(n, pwt, pcs)| {
                // name$time_entered$pwt$pieces$cpu$updates$ipfs$mode$submode (no behavior
                // mode reporting yet: empty mode and submode).
                format!("{n}${}${}${pcs}$0.00000${}$1$$", entered(n), fixed(*pwt, 5), upd(n))
            })
            .collect();
        f.push(("active_bhvs".into(), list(active)));
        f.push(("disabled_bhvs".into(), short(&r.disabled)));
        f.push(("idle_bhvs".into(), short(&r.idle)));
        f.push(("completed_bhvs".into(), short(&r.completed)));
        f.push(("ivpdomain".into(), self.ivpdomain.clone()));
        let halt = if r.halt_msg.is_empty() { "none".to_string() } else { r.halt_msg.clone() };
        f.push(("halt_msg".into(), halt));
        f
    }

    fn post_report(&mut self) {
        let fields = self.summary_fields();
        let full = self.rejournal || self.prev_summary.is_none();
        self.rejournal = false;
        let mut parts: Vec<String> = Vec::new();
        for (i, (k, v)) in fields.iter().enumerate() {
            let changed = match &self.prev_summary {
                Some(prev) => prev.get(i).map(|(_, pv)| pv != v).unwrap_or(true),
                None => true,
            };
            if full || i < 2 || changed {
                if k.is_empty() {
                    parts.push(v.clone());
                } else {
                    parts.push(format!("{k}={v}"));
                }
            }
        }
        self.prev_summary = Some(fields);
        self.notify("IVPHELM_SUMMARY", parts.join(","), "");
        // The report is lent out (not cloned) while the postings are made.
        let r = std::mem::take(&mut self.report);
        self.notify("IVPHELM_IPF_CNT", r.ofnum as f64, "");
        self.notify("IVPHELM_TOTAL_PCS_FORMED", r.total_pcs_formed as f64, "");
        self.notify("IVPHELM_TOTAL_PCS_CACHED", 0.0, "");
        let active = r.active.iter().map(|(n, _, _)| n.as_str()).collect::<Vec<_>>().join(",");
        let lists = [
            ("IVPHELM_BHV_ACTIVE", active, r.active.len()),
            ("IVPHELM_BHV_RUNNING", r.running.join(","), r.running.len()),
            ("IVPHELM_BHV_IDLE", r.idle.join(","), r.idle.len()),
            ("IVPHELM_BHV_DISABLED", r.disabled.join(","), r.disabled.len()),
        ];
        for (i, (var, s, len)) in lists.into_iter().enumerate() {
            if self.lists[i] != s {
                self.notify(var, s.clone(), "");
                self.notify(&format!("{var}_CNT"), len as f64, "");
                self.lists[i] = s;
            }
        }
        self.report = r;
    }
}

/// `DESIRED_<VAR>` with course -> HEADING.
pub fn desired_alias(var: &str) -> String {
    let v = format!("DESIRED_{}", var.to_ascii_uppercase());
    if v == "DESIRED_COURSE" {
        "DESIRED_HEADING".to_string()
    } else {
        v
    }
}

/// BehaviorSet::produceOF for one behavior (helm.md §6.1). Returns the function (if any) and
/// the new state. With `ipf_text` (the helm's reused encoding buffer) the function is encoded
/// and posted as BHV_IPF packets `P,<name>^<iteration>,...` (one message per packet, in
/// order), as pHelmIvP does.
fn produce_of(
    e: &mut Entry,
    ctx: &HelmContext<'_>,
    iteration: u64,
    prev: Option<&IvPFunction>,
    ipf_text: Option<&mut String>,
) -> (Option<IvPFunction>, BehaviorState, bool) {
    let info = ctx.info;
    let now = info.now();
    let old = e.state;
    let bhv = e.bhv.as_mut();
    bhv.core_mut().bhv_iter += 1;
    let updated = BehaviorCore::check_updates(bhv, info);
    if updated {
        bhv.on_set_param_complete(ctx);
    }
    bhv.core_mut().check_for_duration_reset(info);
    bhv.core_mut().check_comms_policy(info);

    let contact_gone = bhv.is_contact_behavior()
        && bhv.core().is_spawned()
        && !bhv.core().contact.is_empty()
        && !ctx.contacts.contains(&bhv.core().contact);
    let mut state = if contact_gone && !bhv.core().is_completed() {
        bhv.core_mut().status_info_add("pc", "contact-gone");
        bhv.core_mut().set_complete();
        bhv.core_mut().mark_completed();
        BehaviorState::Completed
    } else {
        bhv.core_mut().is_runnable(info)
    };
    bhv.on_every_state(ctx, state);
    if state == BehaviorState::Completed {
        bhv.on_complete_state(ctx);
    }
    if !bhv.core().config_posted {
        bhv.core_mut().config_posted = true;
        bhv.core_mut().post_flags(FlagKind::Config, false);
    }
    if state == BehaviorState::Disabled && old != BehaviorState::Disabled {
        bhv.on_disabled_state(ctx);
    }
    let mut ipf: Option<IvPFunction> = None;
    if state == BehaviorState::Idle {
        if old != BehaviorState::Idle {
            bhv.core_mut().post_flags(FlagKind::Idle, true);
            bhv.core_mut().post_flags(FlagKind::Inactive, true);
        }
        if old == BehaviorState::Running || old == BehaviorState::Active {
            bhv.on_run_to_idle_state(ctx);
        }
        bhv.on_idle_state(ctx);
        bhv.core_mut().update_state_durations(BehaviorState::Idle, now);
    }
    if state == BehaviorState::Running {
        if old == BehaviorState::Idle || old == BehaviorState::Unset {
            bhv.core_mut().post_flags(FlagKind::Run, true);
        }
        bhv.core_mut().post_flags(FlagKind::RunX, true);
        bhv.core_mut().post_duration_status(now);
        if old == BehaviorState::Idle {
            bhv.on_idle_to_run_state(ctx);
        }
        let mut reused = false;
        if !bhv.may_skip_run() || bhv.need_to_run(ctx) {
            ipf = bhv.on_run_state(ctx);
        } else if let Some(p) = prev {
            ipf = Some(p.clone());
            reused = true;
        }
        if let Some(f) = &ipf {
            if !f.is_finite() {
                bhv.core_mut().post_error("NaN detected in IvP Function");
                ipf = None;
            }
        }
        let mut pwt = 0.0;
        let mut pcs = 0;
        if let Some(f) = &ipf {
            pwt = f.pwt();
            pcs = f.pdmap().len();
            if pwt <= 0.0 {
                ipf = None;
                pcs = 0;
            }
        }
        if let Some(f) = ipf.as_mut() {
            f.set_context(format!("{iteration}:{}", bhv.core().name()));
            if let Some(text) = ipf_text {
                let name = bhv.core().name();
                let packets = encode_into(f, text).and_then(|()| {
                    packetize(text, &format!("{name}^{iteration}"), HELM_PACKET_SIZE)
                });
                match packets {
                    Ok(packets) => {
                        for p in packets {
                            bhv.core_mut().post_repeatable("BHV_IPF", p);
                        }
                    }
                    Err(err) => {
                        tracing::warn!("pHelmIvP: BHV_IPF of {name} not posted: {err}")
                    }
                }
            }
        }
        if ipf.is_some() {
            if old != BehaviorState::Active {
                bhv.core_mut().post_flags(FlagKind::Active, true);
            }
            state = BehaviorState::Active;
            bhv.core_mut().status_info_add("pwt", &fixed(pwt, 5));
            bhv.core_mut().status_info_add("pcs", &pcs.to_string());
        } else {
            if old == BehaviorState::Active {
                bhv.core_mut().post_flags(FlagKind::Inactive, true);
            }
            if !reused {
                bhv.on_inactive_state(ctx);
            }
        }
        bhv.core_mut().update_state_durations(BehaviorState::Running, now);
    }
    // The behavior may have completed itself during its hooks.
    if bhv.core().is_completed() && state != BehaviorState::Completed {
        state = BehaviorState::Completed;
        bhv.on_complete_state(ctx);
    }
    bhv.core_mut().status_info_add("state", state.as_str());
    bhv.core_mut().status_info_post();
    if bhv.core().bhv_iter == 1 {
        bhv.core_mut().post_flags(FlagKind::SpawnX, true);
    }
    if old != state {
        e.state_time_entered = now;
    }
    e.state = state;
    (ipf, state, updated)
}

/// Apply a `param = value` to a behavior as an update would (behavior-specific first).
pub fn apply_update_param(
    bhv: &mut dyn crate::behavior::Behavior,
    param: &str,
    value: &str,
) -> Result<bool, crate::behavior::ParamError> {
    apply_param(bhv, param, value, false)
}

#[cfg(test)]
mod tests {
    use super::AllStop;

    /// Issue 17: the all-stop reasons are an enum; their posted IVPHELM_ALLSTOP texts are
    /// pHelmIvP's (pinned here and by the digests).
    #[test]
    fn issue_17_all_stop_reasons_post_their_moos_texts() {
        let all = [
            (AllStop::Clear, "clear"),
            (AllStop::BehaviorError, "BehaviorError"),
            (AllStop::NothingToDo, "NothingToDo"),
            (AllStop::NoGoalBehavior, "NoGoalBehavior"),
            (AllStop::ManualOverride, "ManualOverride"),
            (AllStop::DisabledByStandbyHelm, "DisabledByStandbyHelm"),
            (AllStop::IncompleteOrEmptyDecision, "IncompleteOrEmptyDecision"),
            (AllStop::NoActiveGoalBehavior, "NoActiveGoalBehavior"),
        ];
        for (a, text) in &all {
            assert_eq!(a.as_str(), *text);
        }
        let m = AllStop::missing_dec_vars(&["course".to_string(), "speed".to_string()]);
        assert_eq!(m.as_str(), "MissingDecVars:course,speed");
    }
}
