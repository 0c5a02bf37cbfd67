//! The behavior trait and the common behavior state (MOOS-IvP `IvPBehavior`, helm.md §6-§7).
//!
//! A concrete behavior embeds a [`BehaviorCore`] (the common parameters of helm.md §7 and the
//! bookkeeping the helm needs: conditions, flags, duration, updates, postings) and implements
//! [`Behavior`]. The helm builds the core (with the helm domain) and
//! hands it to the registered factory, which wraps it:
//!
//! ```ignore
//! struct Constant { core: BehaviorCore, course: f64 }
//! impl Behavior for Constant {
//!     fn core(&self) -> &BehaviorCore { &self.core }
//!     fn core_mut(&mut self) -> &mut BehaviorCore { &mut self.core }
//!     fn set_param(&mut self, p: &str, v: &str) -> Result<bool, ParamError> {
//!         match p {
//!             "course" => { self.course = parse_f64(p, v)?; Ok(true) }
//!             _ => Ok(false), // not mine: the helm reports it as unknown
//!         }
//!     }
//!     fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> { .. }
//! }
//! ```
//!
//! Postings are made through the core (`post_message`, `post_repeatable`, `post_error`, ...);
//! they are collected by the helm after the behavior ran, de-duplicated by key and written into
//! the info buffer after all behaviors of the iteration have run (helm.md §10.1).

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use ivp_functions::{IvPDomain, IvPFunction};
use mission_files::bhv::{is_common_name, CommonParam, CommonParamError, PostValue};
use mission_files::logic::{ConditionError, LogicCondition, VarLookup};
use mission_files::mbutils::is_quoted;
use thiserror::Error;

use crate::info_buffer::{InfoBuffer, Value};
use crate::util::{bite, compact, is_alnum_with, is_number, parse_bool, parse_number};

/// A parsed logic condition (helm.md §12): the `mission-files` parser and evaluator, shared.
pub type ConditionRef = Arc<LogicCondition>;

/// Parse a behavior condition (`==` allowed) with the `mission-files` logic parser.
pub fn parse_condition(text: &str) -> Result<ConditionRef, ConditionError> {
    LogicCondition::parse(text).map(Arc::new)
}

/// Why a parameter was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// Neither the common parameters nor the behavior know this name.
    #[error("unknown parameter '{0}'")]
    Unknown(String),
    /// The parameter is known but the value is not acceptable.
    #[error("bad value '{value}' for parameter '{param}': {reason}")]
    BadValue {
        /// Parameter name (lower case).
        param: String,
        /// The refused value.
        value: String,
        /// Why.
        reason: String,
    },
}

impl ParamError {
    /// Convenience constructor for [`ParamError::BadValue`].
    pub fn bad(param: &str, value: &str, reason: impl Into<String>) -> Self {
        ParamError::BadValue {
            param: param.to_string(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// A behavior's activity state in one helm iteration: MOOS-IvP's `isRunnable` result, or
/// `active` when a running behavior produced an objective function. [`BehaviorState::as_str`]
/// is the text the helm posts (`state=` of the status, the IVPHELM_* lists).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BehaviorState {
    /// Before the behavior's first iteration (posted as the empty text).
    #[default]
    Unset,
    /// Its conditions do not hold (or it is starved of mail, or has no domain).
    Idle,
    /// Its conditions hold; it produced no objective function.
    Running,
    /// Running, and it produced an objective function.
    Active,
    /// Disabled (e.g. by its own behavior logic).
    Disabled,
    /// Completed (removed from the helm unless perpetual).
    Completed,
}

impl BehaviorState {
    /// The posted text: ``, `idle`, `running`, `active`, `disabled`, `completed`.
    pub fn as_str(self) -> &'static str {
        match self {
            BehaviorState::Unset => "",
            BehaviorState::Idle => "idle",
            BehaviorState::Running => "running",
            BehaviorState::Active => "active",
            BehaviorState::Disabled => "disabled",
            BehaviorState::Completed => "completed",
        }
    }
}

impl std::fmt::Display for BehaviorState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a behavior refuses its parameter combination as a whole (build time, after every
/// parameter was applied): the veto of [`Behavior::check_config`].
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ConfigError {
    /// The behavior needs `course` and `speed` in the helm's domain (a deviation: the
    /// originals build nothing without them; we refuse the configuration).
    #[error("{kind} needs {domain} with course and speed")]
    NeedsCourseSpeed {
        /// The behavior type.
        kind: &'static str,
        /// How the message names the domain (`a helm domain`, `a domain`), as each
        /// behavior's message always has.
        domain: &'static str,
    },
}

/// Parse a number parameter (MOOS `isNumber` rules) or fail naming the parameter.
pub fn parse_f64(param: &str, value: &str) -> Result<f64, ParamError> {
    parse_number(value).ok_or_else(|| ParamError::bad(param, value, "not a number"))
}

/// Parse a boolean parameter (`true/false`, `on/off`, `yes/no`, `toggle`).
pub fn parse_flag_bool(param: &str, current: bool, value: &str) -> Result<bool, ParamError> {
    parse_bool(current, value).ok_or_else(|| ParamError::bad(param, value, "not a boolean"))
}

/// Apply one parameter. In `.bhv` blocks (`common_first`) the common parameters are tried
/// first, in update strings the behavior-specific ones first (helm.md §7).
pub(crate) fn apply_param(
    bhv: &mut dyn Behavior,
    name: &str,
    value: &str,
    common_first: bool,
) -> Result<bool, ParamError> {
    let lower = name.trim().to_ascii_lowercase();
    let lower = lower.strip_prefix('_').unwrap_or(&lower).to_string();
    if common_first {
        match bhv.core_mut().set_param(&lower, value) {
            Ok(true) => Ok(true),
            Ok(false) => bhv.set_param(&lower, value),
            // The original then offers the pair to the behavior; keep the common error if the
            // behavior does not take it either.
            Err(e) => match bhv.set_param(&lower, value) {
                Ok(true) => Ok(true),
                _ => Err(e),
            },
        }
    } else {
        match bhv.set_param(&lower, value) {
            Ok(true) => Ok(true),
            Ok(false) => bhv.core_mut().set_param(&lower, value),
            Err(e) => match bhv.core_mut().set_param(&lower, value) {
                Ok(true) => Ok(true),
                _ => Err(e),
            },
        }
    }
}

/// What the helm hands to every behavior hook.
#[derive(Debug, Clone, Copy)]
pub struct HelmContext<'a> {
    /// The helm's info buffer (read-only for behaviors).
    pub info: &'a InfoBuffer,
    /// Helm iteration (1 on the first decision iteration).
    pub iteration: u64,
    /// The helm domain.
    pub domain: &'a IvPDomain,
    /// Ownship name (MOOS community).
    pub ownship: &'a str,
    /// The helm's contact ledger (latest node report per contact).
    pub contacts: &'a crate::contact_ledger::ContactLedger,
}

impl HelmContext<'_> {
    /// The buffer time.
    pub fn now(&self) -> f64 {
        self.info.now()
    }
}

/// The flag lists of a behavior (helm.md §6.1, §7): the `.bhv` reader's kinds.
pub use mission_files::bhv::FlagKind;

/// One flag: `[post_tag] [#dest_tag] VAR = VALUE [ [if] CONDITION ]` (helm.md §10.2).
#[derive(Debug, Clone)]
pub struct Flag {
    /// Variable name.
    pub var: String,
    /// Value (auto-typed: a plain number is a double, quotes force a string).
    pub value: Value,
    /// The value is exactly one `$[MACRO]` (posted as a double if it expands to a number).
    pub solo_macro: bool,
    /// `@...`, `<...`, `>...` tag (used by contact behaviors), or empty.
    pub post_tag: String,
    /// Destination: empty (local), `group`, `all`, `group+`, `all+`.
    pub dest_tag: String,
    /// Optional posting condition.
    pub condition: Option<ConditionRef>,
}

impl Flag {
    /// Parse a flag string (see the type documentation) with the `.bhv` reader's parser
    /// ([`mission_files::bhv::Flag::parse`], the one rule for files and runtime updates).
    pub fn parse(text: &str) -> Result<Flag, CommonParamError> {
        mission_files::bhv::Flag::parse(text).map(Flag::from)
    }
}

impl From<mission_files::bhv::Flag> for Flag {
    fn from(f: mission_files::bhv::Flag) -> Flag {
        let raw = f.raw_value.as_str();
        let (value, solo_macro) = match f.value {
            PostValue::Num(d) => (Value::Num(d), false),
            PostValue::Str(s) => {
                // The value is exactly one `$[MACRO]` (not quoted): posted as a double when it
                // expands to a number.
                let solo = !is_quoted(raw)
                    && raw.starts_with("$[")
                    && raw.ends_with(']')
                    && raw.matches("$[").count() == 1;
                (Value::Str(s), solo)
            }
        };
        Flag {
            var: f.var,
            value,
            solo_macro,
            post_tag: f.post_tag.unwrap_or_default(),
            dest_tag: f.dest_tag.unwrap_or_default(),
            condition: f.condition.map(Arc::new),
        }
    }
}

/// A posting produced by a behavior. `key = None` means repeatable (never de-duplicated).
#[derive(Debug, Clone, PartialEq)]
pub struct BehaviorMessage {
    /// MOOS variable.
    pub var: String,
    /// Value.
    pub value: Value,
    /// De-duplication key (`<name><VAR><extra>`), `None` for repeatable postings.
    pub key: Option<String>,
}

#[derive(Debug, Clone)]
pub(crate) enum Outgoing {
    Msg(BehaviorMessage),
    /// A flag list to be posted here (expanded by the helm, which knows the behavior's macros).
    Flags(FlagKind, bool),
}

/// The common state of every behavior (MOOS-IvP `IvPBehavior` members).
#[derive(Debug, Clone)]
pub struct BehaviorCore {
    name: String,
    kind: String,
    us: String,
    pwt: f64,
    conditions: Vec<ConditionRef>,
    flag_conditions: Vec<ConditionRef>,
    update_var: String,
    info_vars: Vec<String>,
    info_vars_no_warning: Vec<String>,
    // duration
    pub(crate) duration: f64,
    duration_status: String,
    duration_reset_var: String,
    duration_reset_val: String,
    duration_idle_decay: bool,
    duration_started: bool,
    duration_start_time: f64,
    duration_reset_timestamp: f64,
    pub(crate) duration_reset_pending: bool,
    duration_running_time: f64,
    duration_idle_time: f64,
    duration_prev_timestamp: f64,
    duration_prev_state: BehaviorState,
    perpetual: bool,
    flags: [Vec<Flag>; 9],
    starve_vars: BTreeMap<String, f64>,
    remap: HashMap<String, String>,
    comms_policy: String,
    comms_policy_config: String,
    build_info: String,
    /// The behavior's decision domain (starts as the helm domain; behaviors may reduce it).
    pub domain: IvPDomain,
    completed: bool,
    state_ok: bool,
    disabled: bool,
    can_disable: bool,
    good_updates: u32,
    bad_updates: u32,
    prev_update_str: String,
    update_summary: String,
    pub(crate) update_results: Vec<String>,
    status_info: String,
    /// Contact name (contact behaviors), expanded as `$[CONTACT]`.
    pub contact: String,
    /// Ownship pose, expanded as `$[OSX]` etc.; kept up to date by behaviors that use it.
    pub osx: f64,
    /// Ownship y.
    pub osy: f64,
    /// Ownship heading.
    pub osh: f64,
    /// Ownship speed.
    pub osv: f64,
    spawned: bool,
    spawn_base: String,
    pub(crate) config_posted: bool,
    time_of_creation: f64,
    time_starting_now: f64,
    ctrs: [u32; 6],
    hash_state: u64,
    pub(crate) outbox: Vec<Outgoing>,
    pub(crate) bhv_iter: u64,
}

const NAME_CHARS: &str = "_-[]()#@+";

impl BehaviorCore {
    /// A core for a behavior of type `kind` over `domain`.
    pub fn new(kind: &str, domain: IvPDomain) -> Self {
        BehaviorCore {
            name: "???".to_string(),
            kind: kind.to_string(),
            us: String::new(),
            pwt: 100.0,
            conditions: Vec::new(),
            flag_conditions: Vec::new(),
            update_var: String::new(),
            info_vars: Vec::new(),
            info_vars_no_warning: Vec::new(),
            duration: -1.0,
            duration_status: String::new(),
            duration_reset_var: String::new(),
            duration_reset_val: String::new(),
            duration_idle_decay: true,
            duration_started: false,
            duration_start_time: -1.0,
            duration_reset_timestamp: -1.0,
            duration_reset_pending: false,
            duration_running_time: 0.0,
            duration_idle_time: 0.0,
            duration_prev_timestamp: 0.0,
            duration_prev_state: BehaviorState::Unset,
            perpetual: false,
            flags: Default::default(),
            starve_vars: BTreeMap::new(),
            remap: HashMap::new(),
            comms_policy: "open".to_string(),
            comms_policy_config: "open".to_string(),
            build_info: String::new(),
            domain,
            completed: false,
            state_ok: true,
            disabled: false,
            can_disable: false,
            good_updates: 0,
            bad_updates: 0,
            prev_update_str: String::new(),
            update_summary: "n/a".to_string(),
            update_results: Vec::new(),
            status_info: "name=???".to_string(),
            contact: String::new(),
            osx: 0.0,
            osy: 0.0,
            osh: 0.0,
            osv: 0.0,
            spawned: false,
            spawn_base: String::new(),
            config_posted: false,
            time_of_creation: 0.0,
            time_starting_now: 0.0,
            ctrs: [0; 6],
            hash_state: 0x9E37_79B9_7F4A_7C15,
            outbox: Vec::new(),
            bhv_iter: 0,
        }
    }

    // ----------------------------------------------------------------- accessors

    /// Behavior name (descriptor).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Behavior type (the .bhv `Behavior = TYPE`).
    pub fn kind(&self) -> &str {
        &self.kind
    }
    /// Ownship name (`us`).
    pub fn us(&self) -> &str {
        &self.us
    }
    /// Priority weight (default 100).
    pub fn pwt(&self) -> f64 {
        self.pwt
    }
    /// Set the priority weight (negative values become 0, as `setPriorityWt`).
    pub fn set_pwt(&mut self, pwt: f64) {
        self.pwt = if pwt < 0.0 { 0.0 } else { pwt };
    }
    /// The run conditions.
    pub fn conditions(&self) -> &[ConditionRef] {
        &self.conditions
    }
    /// The `updates` variable (empty if none).
    pub fn update_var(&self) -> &str {
        &self.update_var
    }
    /// `perpetual`.
    pub fn perpetual(&self) -> bool {
        self.perpetual
    }
    /// Whether the behavior completed (it is removed at the end of the iteration).
    pub fn is_completed(&self) -> bool {
        self.completed
    }
    /// Whether the behavior posted an error (`BHV_ERROR`) since the last reset.
    pub fn state_ok(&self) -> bool {
        self.state_ok
    }
    pub(crate) fn reset_state_ok(&mut self) {
        self.state_ok = true;
    }
    /// Builder hints (`build_info`).
    pub fn build_info(&self) -> &str {
        &self.build_info
    }
    /// Current comms policy (`open`, `lean`, `dire`).
    pub fn comms_policy(&self) -> &str {
        &self.comms_policy
    }
    /// Duration in seconds (-1: none).
    pub fn duration(&self) -> f64 {
        self.duration
    }
    /// The flags of one kind.
    pub fn flags(&self, kind: FlagKind) -> &[Flag] {
        &self.flags[kind.index()]
    }
    /// Whether this behavior was spawned from a template at run time.
    pub fn is_spawned(&self) -> bool {
        self.spawned
    }
    /// The template's name prefix for a spawned behavior.
    pub fn spawn_base_name(&self) -> &str {
        &self.spawn_base
    }
    pub(crate) fn mark_spawned(&mut self, base: &str) {
        self.spawned = true;
        self.spawn_base = base.to_string();
    }
    /// Whether the behavior is disabled (BHV_ABLE_FILTER).
    pub fn is_disabled(&self) -> bool {
        self.disabled
    }
    /// Allow BHV_ABLE_FILTER to disable this behavior (contact behaviors).
    pub fn set_can_disable(&mut self, v: bool) {
        self.can_disable = v;
    }
    pub(crate) fn set_disabled(&mut self, v: bool) {
        if self.can_disable || !v {
            self.disabled = v;
        }
    }
    /// `good/total` update summary (`n/a` without an updates variable).
    pub fn update_summary(&self) -> &str {
        &self.update_summary
    }
    /// Buffer time at creation.
    pub fn time_of_creation(&self) -> f64 {
        self.time_of_creation
    }
    pub(crate) fn set_time_of_creation(&mut self, t: f64) {
        self.time_of_creation = t;
    }

    /// Narrow the domain to course x speed, the decision space of the vehicle behaviors
    /// (`m_domain = subDomain(m_domain, "course,speed")` in their constructors); left as it is
    /// when the helm domain lacks one of them.
    pub fn narrow_to_course_speed(&mut self) {
        if let Some(d) = self.domain.sub_domain(&["course", "speed"]) {
            self.domain = d;
        }
    }

    /// Register variables the behavior reads (so the app subscribes to them). `no_warning`
    /// suppresses the "info not found" warning of the `buffer_*` helpers for them.
    pub fn add_info_vars(&mut self, vars: &str, no_warning: bool) {
        for v in vars.split(',') {
            let v = v.trim();
            if v.is_empty() {
                continue;
            }
            if !self.info_vars.iter().any(|x| x == v) {
                self.info_vars.push(v.to_string());
            }
            if no_warning && !self.info_vars_no_warning.iter().any(|x| x == v) {
                self.info_vars_no_warning.push(v.to_string());
            }
        }
    }

    /// Every variable this behavior needs: conditions, flag conditions, duration reset,
    /// info variables (MOOS-IvP `getInfoVars`).
    pub fn info_vars(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        let mut push = |v: String| {
            if !out.contains(&v) {
                out.push(v);
            }
        };
        for c in self.conditions.iter().chain(self.flag_conditions.iter()) {
            for v in c.var_names() {
                push(v);
            }
        }
        if !self.duration_reset_var.is_empty() {
            push(self.duration_reset_var.clone());
        }
        for v in &self.info_vars {
            push(v.clone());
        }
        out
    }

    // ----------------------------------------------------------------- parameters

    /// Set the behavior name (`name`/`descriptor`): letters, digits and `_-[]()#@+`.
    pub fn set_name(&mut self, name: &str) -> Result<(), ParamError> {
        let name = name.trim();
        if !is_alnum_with(name, NAME_CHARS) {
            return Err(ParamError::bad(
                "name",
                name,
                "only letters, digits and _-[]()#@+ are allowed",
            ));
        }
        self.name = name.to_string();
        self.status_info = format!("name={}", self.name);
        Ok(())
    }

    /// Spawn naming (MOOS-IvP `augBehaviorName`): `aug` replaces the name if it already starts
    /// with it, else it is appended.
    pub fn augment_name(&mut self, aug: &str) -> Result<(), ParamError> {
        let aug = aug.trim();
        if !is_alnum_with(aug, NAME_CHARS) {
            return Err(ParamError::bad(
                "name",
                aug,
                "only letters, digits and _-[]()#@+ are allowed",
            ));
        }
        if aug.starts_with(self.name.as_str()) {
            self.name = aug.to_string();
        } else {
            self.name.push_str(aug);
        }
        self.status_info = format!("name={}", self.name);
        Ok(())
    }

    /// The common parameters of helm.md §7. `Ok(true)`: handled; `Ok(false)`: not a common
    /// parameter; `Err`: a common parameter with a bad value. Names are lower-cased and a
    /// leading `_` is ignored. The value is read by the `.bhv` reader's parser
    /// ([`CommonParam::parse_update`]), so a runtime update follows the rules of a file; `name`,
    /// `descriptor`, `templating` and `max_spawnings` are the helm's (not handled here).
    pub fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        let value = value.trim();
        let lower = param.trim().to_ascii_lowercase();
        let p = lower.strip_prefix('_').unwrap_or(&lower);
        if !is_common_name(p) || matches!(p, "name" | "descriptor" | "templating" | "max_spawnings")
        {
            return Ok(false);
        }
        let common = CommonParam::parse_update(p, value, self.duration_idle_decay)
            .map_err(|e| ParamError::bad(p, value, e.to_string()))?;
        self.apply_common(common);
        Ok(true)
    }

    /// Apply one interpreted common parameter (IvPBehavior::setParam's effects).
    fn apply_common(&mut self, common: CommonParam) {
        match common {
            CommonParam::Us(v) => self.us = v,
            CommonParam::Pwt(w) => self.pwt = w,
            CommonParam::Condition(c) => self.conditions.push(Arc::new(c)),
            CommonParam::CommsPolicy(v) => {
                self.comms_policy = v.clone();
                self.comms_policy_config = v;
            }
            CommonParam::DurationStatus(v) => self.duration_status = v,
            CommonParam::DurationReset { var, value } => {
                self.duration_reset_var = var;
                self.duration_reset_val = value;
            }
            CommonParam::DurationIdleDecay(b) => self.duration_idle_decay = b,
            CommonParam::PostMapping { from, to } => {
                self.remap.insert(from, to);
            }
            CommonParam::NoStarve { vars, seconds } => {
                for v in vars {
                    self.starve_vars.insert(v, seconds);
                }
            }
            CommonParam::Perpetual(b) => self.perpetual = b,
            CommonParam::Duration(d) => self.duration = d.unwrap_or(-1.0),
            CommonParam::BuildInfo(v) => self.add_build_info(v.to_ascii_lowercase()),
            CommonParam::Precision(v) => {
                self.add_build_info(format!("precision={}", v.to_ascii_lowercase()))
            }
            CommonParam::Updates(v) => {
                if !v.is_empty() && !self.info_vars.contains(&v) {
                    self.info_vars.push(v.clone());
                }
                self.update_var = v;
            }
            CommonParam::ClearFlags(kind) => self.flags[kind.index()].clear(),
            CommonParam::Flag(kind, flag) => {
                let flag = Flag::from(flag);
                if let Some(c) = &flag.condition {
                    self.flag_conditions.push(c.clone());
                }
                self.flags[kind.index()].push(flag);
            }
            // The helm's parameters (set_param hands them back before parsing).
            CommonParam::Name(_) | CommonParam::Templating(_) | CommonParam::MaxSpawnings(_) => {}
        }
    }

    /// `build_info` (lower case): `clear` empties it, anything else goes on the front.
    fn add_build_info(&mut self, v: String) {
        if v == "clear" {
            self.build_info.clear();
        } else if self.build_info.is_empty() {
            self.build_info = v;
        } else {
            self.build_info = format!("{v} # {}", self.build_info);
        }
    }

    // ----------------------------------------------------------------- postings

    fn remapped(&self, var: &str) -> Option<String> {
        match self.remap.get(var) {
            Some(to) if to.eq_ignore_ascii_case("silent") => None,
            Some(to) => Some(to.clone()),
            None => Some(var.to_string()),
        }
    }

    /// Post `var = value` with the default key (`<name><VAR>`): de-duplicated by the helm.
    pub fn post_message(&mut self, var: &str, value: impl Into<Value>) {
        self.post_message_keyed(var, value, "");
    }

    /// Post with an extra key (`<name><VAR><key>`); the key `repeatable` disables
    /// de-duplication.
    pub fn post_message_keyed(&mut self, var: &str, value: impl Into<Value>, key: &str) {
        let Some(var) = self.remapped(var) else { return };
        let key = if key.eq_ignore_ascii_case("repeatable") {
            None
        } else {
            Some(format!("{}{}{}", self.name, var, key))
        };
        self.outbox.push(Outgoing::Msg(BehaviorMessage { var, value: value.into(), key }));
    }

    /// Post without de-duplication.
    pub fn post_repeatable(&mut self, var: &str, value: impl Into<Value>) {
        self.post_message_keyed(var, value, "repeatable");
    }

    /// Post a double rounded to the nearest integer (`postIntMessage`).
    pub fn post_int_message(&mut self, var: &str, value: f64) {
        // C++ `(int)(ddata + 0.5)`: truncation toward zero.
        self.post_message(var, (value + 0.5).trunc());
    }

    /// Post `BHV_ERROR = <name>: msg` (repeatable). The helm halts this iteration's decision.
    pub fn post_error(&mut self, msg: &str) {
        let m = self.prefixed(msg);
        self.post_repeatable("BHV_ERROR", m);
        self.state_ok = false;
    }

    /// Post `BHV_WARNING = <name>: msg` (repeatable); empty messages are ignored.
    pub fn post_warning(&mut self, msg: &str) {
        if msg.is_empty() {
            return;
        }
        let m = self.prefixed(msg);
        self.post_repeatable("BHV_WARNING", m);
    }

    /// Retract a warning (`BHV_WARNING` with the key suffix `retract`).
    pub fn post_retract_warning(&mut self, msg: &str) {
        if msg.is_empty() {
            return;
        }
        let m = self.prefixed(msg);
        self.post_message_keyed("BHV_WARNING", m, "retract");
    }

    /// Post `BHV_EVENT = <name>: msg` (keyed).
    pub fn post_event(&mut self, msg: &str) {
        let m = self.prefixed(msg);
        self.post_message("BHV_EVENT", m);
    }

    /// Post `BHV_EVENT` without de-duplication.
    pub fn post_repeatable_event(&mut self, msg: &str) {
        let m = self.prefixed(msg);
        self.post_repeatable("BHV_EVENT", m);
    }

    /// Post `BHV_BAD_CONFIG = <name>: msg` (repeatable).
    pub fn post_bad_config(&mut self, msg: &str) {
        let m = self.prefixed(msg);
        self.post_repeatable("BHV_BAD_CONFIG", m);
    }

    fn prefixed(&self, msg: &str) -> String {
        if self.name.is_empty() {
            msg.to_string()
        } else {
            format!("{}: {}", self.name, msg)
        }
    }

    /// Post a message to other vehicles as `NODE_MESSAGE_LOCAL` (`dest`: `all`, `group`,
    /// `group=NAME` or a vehicle name).
    pub fn post_offboard(
        &mut self,
        dest: &str,
        var: &str,
        value: impl Into<Value>,
        key: &str,
        group: &str,
    ) {
        let value = value.into();
        let (dest_node, dest_group) = if dest == "group" {
            ("all".to_string(), group.to_string())
        } else if let Some(g) = dest.strip_prefix("group=") {
            ("all".to_string(), g.to_string())
        } else {
            (dest.to_string(), String::new())
        };
        // Field order of NodeMessage::getSpec as we understand it (src_node, dest_node,
        // dest_group, var_name, string_val|double_val, src_app, src_bhv).
        let mut spec = format!("src_node={},dest_node={}", self.us, dest_node);
        if !dest_group.is_empty() {
            spec.push_str(&format!(",dest_group={dest_group}"));
        }
        spec.push_str(&format!(",var_name={var}"));
        match &value {
            Value::Str(s) => spec.push_str(&format!(",string_val={s}")),
            Value::Num(d) => spec.push_str(&format!(",double_val={}", compact(*d, 6))),
        }
        spec.push_str(&format!(",src_app=pHelmIvP,src_bhv={}", self.name));
        let key = if key.eq_ignore_ascii_case("repeatable") {
            None
        } else {
            Some(format!("{}{}{}", self.name, var, key))
        };
        self.outbox.push(Outgoing::Msg(BehaviorMessage {
            var: "NODE_MESSAGE_LOCAL".to_string(),
            value: Value::Str(spec),
            key,
        }));
    }

    /// Queue the posting of a flag list at this point of the outbox (expanded by the helm).
    pub fn post_flags(&mut self, kind: FlagKind, repeatable: bool) {
        if !self.flags[kind.index()].is_empty() {
            self.outbox.push(Outgoing::Flags(kind, repeatable));
        }
    }

    /// Add `,param=value` to this iteration's `BHV_STATUS`.
    pub fn status_info_add(&mut self, param: &str, value: &str) {
        self.status_info.push(',');
        self.status_info.push_str(param);
        self.status_info.push('=');
        self.status_info.push_str(value);
    }

    pub(crate) fn status_info_post(&mut self) {
        let summary = self.update_summary.clone();
        self.status_info_add("updates", &summary);
        let info = std::mem::replace(&mut self.status_info, format!("name={}", self.name));
        let key = self.name.clone();
        self.post_message_keyed("BHV_STATUS", info, &key);
    }

    /// Complete the behavior (`setComplete`): post the endflags; unless `perpetual` the helm
    /// removes it at the end of the iteration.
    pub fn set_complete(&mut self) {
        self.post_flags(FlagKind::End, true);
        if !self.perpetual {
            self.completed = true;
        }
    }

    // ----------------------------------------------------------------- buffer helpers

    /// A double from the buffer (a numeric string is accepted); posts a warning if missing
    /// unless the variable was registered with `no_warning`.
    pub fn buffer_double(&mut self, info: &InfoBuffer, var: &str) -> Option<f64> {
        let v = info.double(var).or_else(|| info.string(var).and_then(parse_number));
        if v.is_none() && !self.info_vars_no_warning.iter().any(|x| x == var) {
            self.post_warning(&format!("{var} dbl info not found in helm info_buffer"));
        }
        v
    }

    /// A string from the buffer (a double is printed with 6 decimals); posts a warning if
    /// missing unless registered with `no_warning`.
    pub fn buffer_string(&mut self, info: &InfoBuffer, var: &str) -> Option<String> {
        let v = info
            .string(var)
            .map(str::to_string)
            .or_else(|| info.double(var).map(|d| crate::util::fixed(d, 6)));
        if v.is_none() && !self.info_vars_no_warning.iter().any(|x| x == var) {
            self.post_warning(&format!("{var} str info not found in helm info_buffer"));
        }
        v
    }

    // ----------------------------------------------------------------- macros

    /// Expand the common macros of helm.md §7 (`$[OWNSHIP]`, `$[BHVNAME]`, ...). Numbers are
    /// printed with 3 decimals, trailing zeros removed.
    pub fn expand_macros(&mut self, info: &InfoBuffer, text: &str) -> String {
        if !text.contains("$[") && !text.contains("$(") {
            return text.to_string();
        }
        let mut s = text.to_string();
        let num = |v: f64| compact(v, 3);
        expand(&mut s, "OWNSHIP", &self.us);
        expand(&mut s, "BHVNAME", &self.name);
        expand(&mut s, "BHVTYPE", &self.kind);
        expand(&mut s, "PWT", &num(self.pwt));
        expand(&mut s, "CONTACT", &self.contact);
        expand(&mut s, "UTC", &num(info.now()));
        expand(&mut s, "OSX", &num(self.osx));
        expand(&mut s, "OSY", &num(self.osy));
        expand(&mut s, "OSH", &num(self.osh));
        expand(&mut s, "OSV", &num(self.osv));
        expand(&mut s, "DUR_RUN_TIME", &num(self.duration_running_time));
        expand(&mut s, "DUR_IDLE_TIME", &num(self.duration_idle_time));
        if s.contains("$[NOW]") {
            if self.time_starting_now == 0.0 {
                self.time_starting_now = info.now();
            }
            expand(&mut s, "NOW", &num(info.now() - self.time_starting_now));
        }
        if s.contains("HASH") {
            for m in
                ["HASH", "HASH2", "HASH3", "HASH4", "HASH5", "HASH6", "HASH7", "HASH8", "HASH9"]
            {
                while s.contains(&format!("$[{m}]")) {
                    let h = self.next_hash();
                    replace_first(&mut s, &format!("$[{m}]"), &h);
                }
            }
        }
        for (i, m) in ["CTR", "CTR1", "CTR2", "CTR3", "CTR4", "CTR5"].iter().enumerate() {
            if s.contains(&format!("$[{m}]")) {
                self.ctrs[i] += 1;
                expand(&mut s, m, &self.ctrs[i].to_string());
            }
        }
        s
    }

    // Deviation: MOOS-IvP fills $[HASH] from the C library RNG; we use a deterministic
    // per-behavior xorshift generator (no RNG dependency, reproducible rollouts).
    fn next_hash(&mut self) -> String {
        const ALPHA: &[u8] = b"abcdefghijklmnopqrstuvwxyz0123456789";
        let mut out = String::with_capacity(6);
        for _ in 0..6 {
            let mut x = self.hash_state;
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            self.hash_state = x;
            out.push(ALPHA[(x % ALPHA.len() as u64) as usize] as char);
        }
        out
    }

    // ----------------------------------------------------------------- per-iteration logic

    /// Evaluate all run conditions; the first failing one is reported as `pc=`.
    pub(crate) fn check_conditions(&mut self, info: &InfoBuffer) -> bool {
        for i in 0..self.conditions.len() {
            if !self.conditions[i].eval(info as &dyn VarLookup) {
                let raw = self.conditions[i].raw().to_string();
                self.status_info_add("pc", &raw);
                return false;
            }
        }
        true
    }

    pub(crate) fn check_for_duration_reset(&mut self, info: &InfoBuffer) -> bool {
        if self.duration_reset_var.is_empty() {
            return false;
        }
        let var = self.duration_reset_var.clone();
        let s = info.string(&var);
        let d = info.double(&var);
        let val = &self.duration_reset_val;
        let mut triggered = (s.is_some() || d.is_some()) && val.is_empty();
        if s.is_some_and(|s| s == val) {
            triggered = true;
        }
        // atof semantics for the configured value.
        if d.is_some_and(|d| parse_number(val).unwrap_or(0.0) == d) {
            triggered = true;
        }
        if !triggered {
            return false;
        }
        let t = info.update_time(&var).unwrap_or(-1.0);
        if self.duration_reset_timestamp == -1.0 || t > self.duration_reset_timestamp {
            self.duration_reset_timestamp = t;
            self.duration_reset();
            return true;
        }
        false
    }

    fn duration_reset(&mut self) {
        self.duration_reset_pending = false;
        self.duration_started = false;
        self.duration_start_time = -1.0;
        self.duration_idle_time = 0.0;
        self.duration_running_time = 0.0;
        if !self.duration_status.is_empty() {
            let v = self.duration_status.clone();
            self.post_message(&v, self.duration);
        }
    }

    fn post_remaining(&mut self, remaining: f64) {
        let remaining = remaining.max(0.0);
        if !self.duration_status.is_empty() {
            let v = self.duration_status.clone();
            if remaining <= 10.0 {
                self.post_message(&v, remaining);
            } else {
                self.post_int_message(&v, remaining);
            }
        }
    }

    fn duration_exceeded(&mut self, now: f64) -> bool {
        if self.duration == -1.0 {
            return false;
        }
        let mut elapsed = 0.0;
        if !self.duration_started {
            self.duration_started = true;
            self.duration_start_time = now;
            self.duration_idle_time = 0.0;
        } else {
            elapsed = now - self.duration_start_time;
        }
        if !self.duration_idle_decay {
            elapsed -= self.duration_idle_time;
        }
        self.post_remaining(self.duration - elapsed);
        elapsed >= self.duration
    }

    pub(crate) fn post_duration_status(&mut self, now: f64) {
        let mut elapsed = 0.0;
        if self.duration_started {
            elapsed = now - self.duration_start_time;
        }
        let mut remaining = self.duration - elapsed;
        if !self.duration_idle_decay {
            remaining += self.duration_idle_time;
        }
        self.post_remaining(remaining);
    }

    pub(crate) fn update_state_durations(&mut self, state: BehaviorState, now: f64) {
        if self.duration_prev_state == BehaviorState::Unset {
            self.duration_prev_state = state;
            self.duration_prev_timestamp = now;
            return;
        }
        let dt = now - self.duration_prev_timestamp;
        if state == BehaviorState::Idle {
            self.duration_idle_time += dt;
        } else if state == BehaviorState::Running {
            self.duration_running_time += dt;
        }
        self.duration_prev_timestamp = now;
        self.duration_prev_state = state;
    }

    pub(crate) fn check_comms_policy(&mut self, info: &InfoBuffer) {
        let Some(res) = info.string("COMMS_POLICY") else { return };
        let res = res.to_ascii_lowercase();
        if !matches!(res.as_str(), "open" | "lean" | "dire") {
            return;
        }
        if res == "open" && self.comms_policy_config != "open" {
            return;
        }
        if res == "lean" && self.comms_policy_config == "dire" {
            return;
        }
        self.comms_policy = res;
    }

    fn check_no_starve(&mut self, info: &InfoBuffer) -> bool {
        let mut failed = None;
        for (var, stime) in &self.starve_vars {
            let itime = info.time_since(var);
            if itime == -1.0 || itime > *stime {
                failed = Some(format!(
                    "VarStarve: {var}(stime:{}) (itime:{})",
                    crate::util::fixed(*stime, 5),
                    crate::util::fixed(itime, 5)
                ));
                break;
            }
        }
        match failed {
            Some(msg) => {
                self.status_info_add("pc", &msg);
                false
            }
            None => true,
        }
    }

    /// MOOS-IvP `isRunnable`: `completed`, `disabled`, `idle` or `running`.
    pub(crate) fn is_runnable(&mut self, info: &InfoBuffer) -> BehaviorState {
        if self.completed {
            return BehaviorState::Completed;
        }
        if self.disabled {
            return BehaviorState::Disabled;
        }
        if !self.check_conditions(info) {
            return BehaviorState::Idle;
        }
        if self.duration_reset_pending {
            self.duration_reset();
        }
        if self.duration_exceeded(info.now()) {
            self.status_info_add("pc", "completed-byduration");
            self.set_complete();
            if self.perpetual {
                self.duration_reset_pending = true;
            } else {
                return BehaviorState::Completed;
            }
        }
        if self.domain.is_empty() {
            self.post_error("Null IvPDomain given to Behavior");
            self.status_info_add("pc", "null-domain");
            return BehaviorState::Idle;
        }
        if !self.check_no_starve(info) {
            return BehaviorState::Idle;
        }
        BehaviorState::Running
    }

    pub(crate) fn mark_completed(&mut self) {
        self.completed = true;
    }

    /// Apply update strings posted to the `updates` variable since the last iteration
    /// (`checkUpdates`, helm.md §6.1 step 2). Returns true if an update was applied.
    pub(crate) fn check_updates(bhv: &mut dyn Behavior, info: &InfoBuffer) -> bool {
        let core = bhv.core_mut();
        if core.update_var.is_empty() {
            core.update_summary = "n/a".to_string();
            return false;
        }
        core.update_results.clear();
        let strs: Vec<String> = info.string_deltas(&core.update_var).to_vec();
        let time = crate::util::fixed(info.local_time(), 2);
        let mut made = false;
        for s in strs {
            let core = bhv.core_mut();
            let mut result = format!("bhv={},var={},time={}", core.name, core.update_var, time);
            let low = s.to_ascii_lowercase();
            let fresh = low.contains("toggle")
                || low.contains("engage")
                || low.contains("mod")
                || (!s.is_empty() && s != core.prev_update_str);
            if fresh {
                let pairs: Vec<&str> = s.split('#').collect();
                let mut mismatch = false;
                for pair in &pairs {
                    let (param, value) = bite(pair, '=');
                    if param == "name" {
                        let expected = if core.spawned {
                            format!("{}{}", core.spawn_base, value)
                        } else {
                            value.to_string()
                        };
                        if core.name != expected {
                            mismatch = true;
                        }
                    }
                }
                if mismatch {
                    result.push_str(",result=name_mismatch");
                } else {
                    let mut bad = Vec::new();
                    for pair in &pairs {
                        let (param, value) = bite(pair, '=');
                        if param == "name" {
                            continue;
                        }
                        // Updates: behavior-specific parameters first, then the common ones.
                        let lower = param.to_ascii_lowercase();
                        let ok = match bhv.set_param(&lower, value) {
                            Ok(true) => true,
                            _ => matches!(bhv.core_mut().set_param(param, value), Ok(true)),
                        };
                        if !ok {
                            bad.push(param.to_string());
                        }
                    }
                    let core = bhv.core_mut();
                    if !bad.is_empty() {
                        core.bad_updates += 1;
                        let w = format!(
                            "Faulty update for behavior: {}. Bad parameter(s): {}",
                            core.name,
                            bad.join(",")
                        );
                        core.post_message("BHV_WARNING", w.clone());
                        core.post_message("BHV_CONFIG_WARNING", w);
                        result.push_str(",result=param_error");
                    } else {
                        made = true;
                        core.good_updates += 1;
                        core.prev_update_str = s.clone();
                        result.push_str(",result=success");
                    }
                }
            } else {
                result.push_str(",result=duplicate");
            }
            result.push_str(",val=");
            result.push_str(&s);
            bhv.core_mut().update_results.push(result);
        }
        let core = bhv.core_mut();
        if made {
            // postConfigStatus: the config flags are re-armed.
            core.config_posted = false;
        }
        core.update_summary =
            format!("{}/{}", core.good_updates, core.good_updates + core.bad_updates);
        made
    }
}

fn expand(s: &mut String, macro_name: &str, val: &str) {
    for (open, close) in [("$[", "]"), ("$(", ")")] {
        let pat = format!("{open}{macro_name}{close}");
        if s.contains(&pat) {
            *s = s.replace(&pat, val);
        }
    }
}

fn replace_first(s: &mut String, pat: &str, val: &str) {
    if let Some(i) = s.find(pat) {
        s.replace_range(i..i + pat.len(), val);
    }
}

/// A behavior (MOOS-IvP `IvPBehavior` subclass). Only [`core`](Behavior::core),
/// [`core_mut`](Behavior::core_mut), [`set_param`](Behavior::set_param) and
/// [`on_run_state`](Behavior::on_run_state) are required; every other hook defaults to
/// doing nothing.
pub trait Behavior: Send {
    /// The common state.
    fn core(&self) -> &BehaviorCore;
    /// The common state, mutable.
    fn core_mut(&mut self) -> &mut BehaviorCore;

    /// A behavior-specific parameter. `param` is lower case. Return `Ok(true)` if handled,
    /// `Ok(false)` if the name is not one of this behavior's (the helm then reports it as
    /// unknown), `Err` for a bad value.
    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError>;

    /// All parameters are set (after the .bhv block, after a spawn, after a good update).
    fn on_set_param_complete(&mut self, _ctx: &HelmContext<'_>) {}
    /// Once at helm start; postings become helm-start messages (`HELM_STARTUP_MSG`).
    fn on_helm_start(&mut self, _ctx: &HelmContext<'_>) {}
    /// Just spawned from a template.
    fn on_spawn(&mut self, _ctx: &HelmContext<'_>) {}
    /// Every iteration after the state was determined (before the state hooks).
    fn on_every_state(&mut self, _ctx: &HelmContext<'_>, _state: BehaviorState) {}
    /// Conditions do not hold.
    fn on_idle_state(&mut self, _ctx: &HelmContext<'_>) {}
    /// Transition running/active -> idle.
    fn on_run_to_idle_state(&mut self, _ctx: &HelmContext<'_>) {}
    /// Transition idle -> running.
    fn on_idle_to_run_state(&mut self, _ctx: &HelmContext<'_>) {}
    /// Running but produced no function (and no reuse).
    fn on_inactive_state(&mut self, _ctx: &HelmContext<'_>) {}
    /// Completed.
    fn on_complete_state(&mut self, _ctx: &HelmContext<'_>) {}
    /// Disabled by BHV_ABLE_FILTER.
    fn on_disabled_state(&mut self, _ctx: &HelmContext<'_>) {}
    /// Whether [`on_run_state`](Behavior::on_run_state) must be called this iteration; if
    /// false the helm reuses the previous iteration's function. Only consulted when
    /// [`may_skip_run`](Behavior::may_skip_run) is true.
    fn need_to_run(&mut self, _ctx: &HelmContext<'_>) -> bool {
        true
    }
    /// Opt in to function reuse: the helm then keeps a copy of this behavior's function for
    /// the next iteration (a copy per tick, so leave it false unless `need_to_run` may be
    /// false).
    fn may_skip_run(&self) -> bool {
        false
    }
    /// Conditions hold: produce an objective function (its pwt is normally the core pwt).
    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction>;
    /// Veto a parameter combination after all parameters were applied (build time).
    fn check_config(&self) -> Result<(), ConfigError> {
        Ok(())
    }
    /// Why the behavior failed to initialize when its parameters were completed (e.g.
    /// BHV_Neural_Network's network file is missing or does not fit the sensor), naming the
    /// file; `None` if it initialized. The helm app only posts the original's warning; the
    /// in-process runner (`mmocic run`, `train`, `sweep`) refuses to go on.
    fn init_error(&self) -> Option<String> {
        None
    }
    /// A contact behavior: when spawned, it completes as soon as its contact (the core's
    /// `contact`) is no longer in the helm's contact ledger.
    fn is_contact_behavior(&self) -> bool {
        false
    }
    /// Behavior-specific macro expansion applied to flag values before the common macros.
    fn expand_macros(&mut self, text: String) -> String {
        text
    }
    /// A constraint behavior (e.g. collision avoidance) does not count as a goal behavior
    /// for `goals_mandatory`.
    fn is_constraint(&self) -> bool {
        false
    }
}

/// Post one flag list of `bhv` into its outbox right now (used by the helm when draining
/// queued flag groups): conditions, macros, solo-macro typing, destinations.
pub(crate) fn expand_flags(
    bhv: &mut dyn Behavior,
    kind: FlagKind,
    repeatable: bool,
    info: &InfoBuffer,
    out: &mut Vec<BehaviorMessage>,
) {
    let flags: Vec<Flag> = bhv.core().flags(kind).to_vec();
    let key = if repeatable { "repeatable" } else { "" };
    for flag in flags {
        if let Some(c) = &flag.condition {
            if !c.eval(info as &dyn VarLookup) {
                continue;
            }
        }
        let value = match &flag.value {
            Value::Str(s) => {
                let s = bhv.expand_macros(s.clone());
                let s = bhv.core_mut().expand_macros(info, &s);
                if flag.solo_macro && is_number(&s) {
                    Value::Num(parse_number(&s).unwrap_or(0.0))
                } else {
                    Value::Str(s)
                }
            }
            Value::Num(d) => Value::Num(*d),
        };
        let local = matches!(flag.dest_tag.as_str(), "" | "all+" | "group+");
        let core = bhv.core_mut();
        let start = core.outbox.len();
        if local {
            core.post_message_keyed(&flag.var, value.clone(), key);
        }
        if flag.dest_tag == "group" || flag.dest_tag == "group+" {
            let group = info
                .string(&format!("{}_NAV_GROUP", core.us.to_ascii_uppercase()))
                .unwrap_or("")
                .to_string();
            core.post_offboard("group", &flag.var, value.clone(), key, &group);
        }
        if flag.dest_tag == "all" || flag.dest_tag == "all+" {
            core.post_offboard("all", &flag.var, value.clone(), key, "");
        }
        for o in core.outbox.drain(start..) {
            if let Outgoing::Msg(m) = o {
                out.push(m);
            }
        }
    }
}

/// Drain a behavior's outbox into plain messages, expanding queued flag lists in place.
pub(crate) fn drain_outbox(
    bhv: &mut dyn Behavior,
    info: &InfoBuffer,
    out: &mut Vec<BehaviorMessage>,
) {
    let items = std::mem::take(&mut bhv.core_mut().outbox);
    for item in items {
        match item {
            Outgoing::Msg(m) => out.push(m),
            Outgoing::Flags(kind, rep) => expand_flags(bhv, kind, rep, info, out),
        }
    }
}

/// Every flag kind, in a fixed order.
pub fn flag_kinds() -> [FlagKind; 9] {
    FlagKind::ALL
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 17: the states are enums; the posted texts are pinned here (and by the digests).
    #[test]
    fn issue_17_behavior_states_post_their_moos_texts() {
        let all = [
            (BehaviorState::Unset, ""),
            (BehaviorState::Idle, "idle"),
            (BehaviorState::Running, "running"),
            (BehaviorState::Active, "active"),
            (BehaviorState::Disabled, "disabled"),
            (BehaviorState::Completed, "completed"),
        ];
        for (s, text) in all {
            assert_eq!(s.as_str(), text);
            assert_eq!(s.to_string(), text);
        }
        assert_eq!(BehaviorState::default(), BehaviorState::Unset);
    }

    /// Issue 17: a runtime update of a common parameter goes through the `.bhv` reader's parser
    /// (`CommonParam`), so it follows the file's rules: MOOS's flag tags (lower-cased), the
    /// destination check, `atof` for the starve time, `toggle` on the current setting.
    #[test]
    fn issue_17_common_parameters_are_read_by_the_one_bhv_parser() {
        let mut core = BehaviorCore::new("BHV_X", IvPDomain::new());
        assert_eq!(core.set_param("endflag", "@CPA X=1"), Ok(true));
        assert_eq!(core.flags(FlagKind::End)[0].post_tag, "@cpa");
        assert_eq!(core.set_param("endflag", "#group Y = 2"), Ok(true));
        assert_eq!(core.flags(FlagKind::End)[1].dest_tag, "group");
        assert_eq!(core.flags(FlagKind::End)[1].value, Value::Num(2.0));
        let e = core.set_param("endflag", "#foo X=1").expect_err("unknown destination");
        assert!(e.to_string().contains("unknown destination tag '#foo'"), "{e}");
        assert!(core.set_param("runflag", "A B = 1").is_err(), "a variable name has no blanks");
        assert_eq!(core.set_param("endflag", "clearall"), Ok(true));
        assert!(core.flags(FlagKind::End).is_empty());
        // duration_idle_decay: true by default; toggle flips the current value each time.
        assert_eq!(core.set_param("duration_idle_decay", "toggle"), Ok(true));
        assert!(!core.duration_idle_decay);
        assert_eq!(core.set_param("duration_idle_decay", "toggle"), Ok(true));
        assert!(core.duration_idle_decay);
        assert!(core.set_param("duration_idle_decay", "1").is_err(), "1 is not a MOOS boolean");
        // The starve time is read with atof, as IvPBehavior does.
        assert_eq!(core.set_param("nostarve", "NAV_X, NAV_Y, 5s"), Ok(true));
        assert_eq!(core.starve_vars.get("NAV_Y"), Some(&5.0));
        assert_eq!(core.set_param("unknown_thing", "1"), Ok(false));
        assert_eq!(core.set_param("name", "b1"), Ok(false), "the name is the helm's");
    }
}
