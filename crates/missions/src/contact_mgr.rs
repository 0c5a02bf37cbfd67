//! pContactMgrV20 (vehicle side), sans IO: contact ledger, alert requests and the alert
//! string protocol, retirement and summaries (behaviors.md §6.1–§6.3).
//!
//! Deviations (deliberate): an alert request is parsed completely before it is applied (the
//! original may leave a half-applied alert when a later field is bad); `match_region` /
//! `ignore_region` / `strict_ignore` filters are rejected with a typed error (not modelled);
//! early warnings, BCM_DISPLAY_RADII, able/disable/enable vars and all VIEW_* output are not
//! modelled.

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use behaviors::contact_ledger::{derived_cog, report_fix, Contact, ContactLedger};
use behaviors::cpa::CpaEngine;
use behaviors::extrapolation::{extrapolate_fix, LedgerExtrapolation, LinearExtrapolator};
use behaviors::node_record::{double_to_string_x, NodeRecord, NodeRecordError};
use thiserror::Error;

use crate::posting::{Flag, PostValue, Posting};

/// Rejected contact-manager input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContactMgrError {
    /// Unparseable NODE_REPORT.
    #[error("contact manager: unparseable NODE_REPORT: {0}")]
    Parse(#[from] NodeRecordError),
    /// Report without a name.
    #[error("contact manager: NODE_REPORT without NAME")]
    NoName,
    /// Report the ledger cannot use (no time or no x/y).
    #[error("contact manager: NODE_REPORT from {0:?} lacks TIME or X/Y")]
    Incomplete(String),
    /// Malformed alert request.
    #[error("contact manager: bad alert request {request:?}: {reason}")]
    BadAlert {
        /// The request.
        request: String,
        /// Why.
        reason: String,
    },
    /// Malformed BCM_REPORT_REQUEST.
    #[error("contact manager: failed REPORT_REQUEST: {0}")]
    BadReportRequest(String),
}

/// pContactMgrV20 configuration (`Default` = app defaults; [`ContactMgrConfig::mission`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactMgrConfig {
    /// Ownship name (reports with this name are ignored, case-insensitive).
    pub ownship: String,
    /// `decay` (15,30) used for the manager's own second extrapolation.
    pub decay: (f64, f64),
    /// `contact_max_age` (60 s).
    pub contact_max_age: f64,
    /// `alert_verbose` (false).
    pub alert_verbose: bool,
    /// `post_all_ranges` (false): CONTACT_RANGES every iteration.
    pub post_all_ranges: bool,
    /// `post_closest_range` (false).
    pub post_closest_range: bool,
    /// `hold_alerts_for_helm` (false): no alerts before IVPHELM_STATE = DRIVE.
    pub hold_alerts_for_helm: bool,
    /// `max_contacts` (500).
    pub max_contacts: usize,
    /// `reject_range` (2000 m; `None` = off).
    pub reject_range: Option<f64>,
    /// `recap_interval` (1 s; `None` = off).
    pub recap_interval: Option<f64>,
    /// `max_retired_history` (5, clipped to 1..50).
    pub max_retired_history: usize,
    /// `range_report_timeout` (10 s).
    pub range_report_timeout: f64,
    /// `range_report_maxsize` (20).
    pub range_report_maxsize: usize,
    /// `retire_flag`s (`$[CONTACT]`, `$[UTC]` macros).
    pub retire_flags: Vec<Flag>,
    /// The helm-side ledger extrapolation (min age 0.1 s, decay 15,30, along COG).
    pub ledger: LedgerExtrapolation,
}

impl Default for ContactMgrConfig {
    fn default() -> Self {
        Self {
            ownship: String::new(),
            decay: (15.0, 30.0),
            contact_max_age: 60.0,
            alert_verbose: false,
            post_all_ranges: false,
            post_closest_range: false,
            hold_alerts_for_helm: false,
            max_contacts: 500,
            reject_range: Some(2000.0),
            recap_interval: Some(1.0),
            max_retired_history: 5,
            range_report_timeout: 10.0,
            range_report_maxsize: 20,
            retire_flags: Vec::new(),
            ledger: LedgerExtrapolation::default(),
        }
    }
}

impl ContactMgrConfig {
    /// The alpha_learn vehicle: decay 30,60, contact_max_age 35, alert_verbose,
    /// post_all_ranges, hold_alerts_for_helm.
    pub fn mission(ownship: &str) -> Self {
        Self {
            ownship: ownship.into(),
            decay: (30.0, 60.0),
            contact_max_age: 35.0,
            alert_verbose: true,
            post_all_ranges: true,
            hold_alerts_for_helm: true,
            ..Self::default()
        }
    }
}

/// Name/group/type filter of an alert (exact names; case-insensitive groups and types).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactFilter {
    /// `match_name`s.
    pub match_name: Vec<String>,
    /// `ignore_name`s.
    pub ignore_name: Vec<String>,
    /// `match_group`s.
    pub match_group: Vec<String>,
    /// `ignore_group`s.
    pub ignore_group: Vec<String>,
    /// `match_type`s.
    pub match_type: Vec<String>,
    /// `ignore_type`s.
    pub ignore_type: Vec<String>,
}

impl ContactFilter {
    /// True if the record passes the filter.
    pub fn check(&self, rec: &NodeRecord) -> bool {
        let ieq = |list: &[String], v: &str| list.iter().any(|s| s.eq_ignore_ascii_case(v));
        if self.ignore_name.contains(&rec.name) {
            return false;
        }
        if !self.match_name.is_empty() && !self.match_name.contains(&rec.name) {
            return false;
        }
        if ieq(&self.ignore_group, &rec.group) {
            return false;
        }
        if !self.match_group.is_empty() && !ieq(&self.match_group, &rec.group) {
            return false;
        }
        if ieq(&self.ignore_type, &rec.vtype) {
            return false;
        }
        if !self.match_type.is_empty() && !ieq(&self.match_type, &rec.vtype) {
            return false;
        }
        true
    }
}

/// One alert (`CMAlert`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Alert {
    /// Alert id (`no_id` if none given).
    pub id: String,
    /// Inner range (≤ 0 = range criteria off); `None` = never set.
    pub alert_range: Option<f64>,
    /// Outer (CPA) range; `None` = never set.
    pub cpa_range: Option<f64>,
    /// On-flags.
    pub on_flags: Vec<Flag>,
    /// Off-flags.
    pub off_flags: Vec<Flag>,
    /// Exclusion filter.
    pub filter: ContactFilter,
    /// Disabled by `action=disable`.
    pub disabled: bool,
}

impl Alert {
    /// Valid iff the alert range was set and it has an on- or off-flag.
    pub fn valid(&self) -> bool {
        self.alert_range.is_some() && (!self.on_flags.is_empty() || !self.off_flags.is_empty())
    }

    fn set_alert_range(&mut self, v: f64) {
        self.alert_range = Some(v);
        if self.cpa_range.is_none_or(|c| c < v) {
            self.cpa_range = Some(v);
        }
    }

    fn set_cpa_range(&mut self, v: f64) {
        self.cpa_range = Some(v);
        if let Some(a) = self.alert_range {
            if a > v {
                self.alert_range = Some(v);
            }
        }
    }

    /// Inner range as used (−1 if never set).
    pub fn range(&self) -> f64 {
        self.alert_range.unwrap_or(-1.0)
    }

    /// Outer range as used (−1 if never set).
    pub fn range_cpa(&self) -> f64 {
        self.cpa_range.unwrap_or(-1.0)
    }
}

/// Splits on commas outside double quotes, keeping the quotes and every empty field.
fn split_quoted(s: &str) -> Vec<String> {
    mission_files::mbutils::split_outside_quotes(s, ',')
}

fn strip_quotes(v: &str) -> &str {
    let t = v.trim();
    if t.len() >= 2 && t.starts_with('"') && t.ends_with('"') {
        &t[1..t.len() - 1]
    } else {
        t
    }
}

/// What the manager keeps per contact besides the ledger's record.
#[derive(Debug, Clone, Default)]
struct Ranges {
    /// Course used for the ledger extrapolation (report COG, else from the previous report).
    cog: Option<f64>,
    range_actual: f64,
    range_extrap: f64,
    range_cpa: f64,
    /// Extrapolated ledger position.
    ex: (f64, f64),
}

#[derive(Debug, Clone)]
struct RangeReport {
    range: f64,
    group: String,
    vtype: String,
    contacts: String,
    refresh: bool,
    reqtime: f64,
}

/// The contact manager.
#[derive(Debug, Clone)]
pub struct ContactMgr {
    cfg: ContactMgrConfig,
    os: (f64, f64, f64, f64),
    /// The ledger, as reported (the manager checks its reports itself).
    contacts: ContactLedger<Ranges>,
    alerts: BTreeMap<String, Alert>,
    alerted: BTreeSet<(String, String)>,
    filtered: BTreeSet<String>,
    retired: VecDeque<String>,
    helm_in_drive: bool,
    reports: BTreeMap<String, RangeReport>,
    prev_list: String,
    prev_alerted: String,
    prev_retired: String,
    prev_count: usize,
    prev_closest: String,
    prev_closest_range: f64,
    recap_posted: f64,
    out: Vec<Posting>,
}

impl ContactMgr {
    /// A manager with static `alert` configs already applied (if any, via
    /// [`ContactMgr::handle_alert_request`]).
    pub fn new(mut cfg: ContactMgrConfig) -> Self {
        cfg.max_retired_history = cfg.max_retired_history.clamp(1, 50);
        Self {
            cfg,
            os: (0.0, 0.0, 0.0, 0.0),
            contacts: ContactLedger::default(),
            alerts: BTreeMap::new(),
            alerted: BTreeSet::new(),
            filtered: BTreeSet::new(),
            retired: VecDeque::new(),
            helm_in_drive: false,
            reports: BTreeMap::new(),
            prev_list: String::new(),
            prev_alerted: String::new(),
            prev_retired: String::new(),
            prev_count: 0,
            prev_closest: String::new(),
            prev_closest_range: 0.0,
            recap_posted: 0.0,
            out: Vec::new(),
        }
    }

    /// Configuration.
    pub fn config(&self) -> &ContactMgrConfig {
        &self.cfg
    }

    /// Alerts by id.
    pub fn alerts(&self) -> &BTreeMap<String, Alert> {
        &self.alerts
    }

    /// Contact names in the ledger.
    pub fn contacts(&self) -> impl Iterator<Item = &str> {
        self.contacts.names()
    }

    /// (contact, alert id) pairs currently alerted.
    pub fn alerted(&self) -> &BTreeSet<(String, String)> {
        &self.alerted
    }

    /// Latest (actual, extrapolated, cpa) ranges of a contact.
    pub fn ranges(&self, contact: &str) -> Option<(f64, f64, f64)> {
        self.contacts
            .get(contact)
            .map(|c| (c.data.range_actual, c.data.range_extrap, c.data.range_cpa))
    }

    /// Drains postings.
    pub fn take_postings(&mut self) -> Vec<Posting> {
        std::mem::take(&mut self.out)
    }

    /// NAV_X, NAV_Y, NAV_HEADING, NAV_SPEED of ownship.
    pub fn set_ownship(&mut self, x: f64, y: f64, heading: f64, speed: f64) {
        self.os = (x, y, heading, speed);
    }

    /// IVPHELM_STATE.
    pub fn set_helm_state(&mut self, state: &str) {
        if state == "DRIVE" {
            self.helm_in_drive = true;
        }
    }

    /// NODE_REPORT mail (ownship reports are ignored and return Ok).
    pub fn handle_node_report(&mut self, report: &str) -> Result<(), ContactMgrError> {
        let rec = NodeRecord::parse(report)?;
        self.handle_node_record(rec)
    }

    /// Same for a parsed record.
    pub fn handle_node_record(&mut self, rec: NodeRecord) -> Result<(), ContactMgrError> {
        if rec.name.is_empty() {
            return Err(ContactMgrError::NoName);
        }
        if rec.name.eq_ignore_ascii_case(&self.cfg.ownship) {
            return Ok(());
        }
        if rec.time.is_none() || !rec.has_xy() {
            return Err(ContactMgrError::Incomplete(rec.name));
        }
        let name = rec.name.clone();
        let cog = rec.cog.or_else(|| derived_cog(self.contacts.record(&name), &rec));
        let is_new = !self.contacts.contains(&name);
        let ex = (rec.x.unwrap_or(0.0), rec.y.unwrap_or(0.0));
        // The report has a TIME (checked above): it is the receipt time too.
        let time = rec.time.unwrap_or(0.0);
        let ranges = Ranges { cog, ex, ..Ranges::default() };
        self.contacts.insert_as_reported(name.clone(), rec, time, ranges);
        if is_new && self.cfg.alert_verbose {
            self.out.push(Posting::str("ALERT_VERBOSE", format!("new_contact={name}")));
        }
        self.retired.retain(|r| *r != name);
        Ok(())
    }

    /// BCM_ALERT_REQUEST (or a static `alert =` config line), behaviors.md §6.2.
    pub fn handle_alert_request(&mut self, request: &str) -> Result<(), ContactMgrError> {
        let bad =
            |reason: String| ContactMgrError::BadAlert { request: request.to_string(), reason };
        let mut id = "no_id".to_string();
        for part in split_quoted(request) {
            if let Some((k, v)) = part.split_once('=') {
                if k.trim().eq_ignore_ascii_case("id") && !strip_quotes(v).is_empty() {
                    id = strip_quotes(v).to_string();
                }
            }
        }
        let mut a = self
            .alerts
            .get(&id)
            .cloned()
            .unwrap_or_else(|| Alert { id: id.clone(), ..Alert::default() });
        let (mut var, mut pattern) = (String::new(), String::new());
        for part in split_quoted(request) {
            if part.trim().is_empty() {
                continue;
            }
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| bad(format!("component {part:?} is not key=value")))?;
            let k = k.trim().to_ascii_lowercase();
            let v = strip_quotes(v);
            let num = |v: &str| {
                v.parse::<f64>()
                    .ok()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| bad(format!("{k}={v:?} is not a number")))
            };
            match k.as_str() {
                "id" => {}
                "var" => var = v.to_string(),
                "val" | "pattern" => pattern = v.to_string(),
                "on_flag" | "onflag" => {
                    a.on_flags.push(Flag::parse(v).map_err(|e| bad(e.to_string()))?)
                }
                "off_flag" | "offflag" => {
                    a.off_flags.push(Flag::parse(v).map_err(|e| bad(e.to_string()))?)
                }
                "alert_range" => {
                    if v.eq_ignore_ascii_case("off") {
                        a.set_alert_range(-2.0)
                    } else {
                        a.set_alert_range(num(v)?)
                    }
                }
                "cpa_range" => a.set_cpa_range(num(v)?),
                "match_name" => a.filter.match_name.push(v.to_string()),
                "ignore_name" => a.filter.ignore_name.push(v.to_string()),
                "match_group" => a.filter.match_group.push(v.to_string()),
                "ignore_group" => a.filter.ignore_group.push(v.to_string()),
                "match_type" => a.filter.match_type.push(v.to_string()),
                "ignore_type" => a.filter.ignore_type.push(v.to_string()),
                "action" => match v.to_ascii_lowercase().as_str() {
                    "disable" => a.disabled = true,
                    "enable" => a.disabled = false,
                    _ => return Err(bad(format!("unknown action {v:?}"))),
                },
                "match_region" | "ignore_region" | "strict_ignore" => {
                    return Err(bad(format!("{k} is not supported by this model")))
                }
                _ => return Err(bad(format!("unhandled alert config component: {k}"))),
            }
        }
        if !var.is_empty() && !pattern.is_empty() {
            a.on_flags.push(Flag { var, value: PostValue::Str(pattern) });
        }
        self.alerts.insert(id, a);
        Ok(())
    }

    /// BCM_REPORT_REQUEST = `var=<VAR>,range=<m>[,group=][,type=][,refresh=true][,reason=]`
    /// at `now`: `<VAR>` is posted with the comma list of contacts within range, on change.
    pub fn handle_report_request(
        &mut self,
        request: &str,
        now: f64,
    ) -> Result<(), ContactMgrError> {
        let (mut var, mut range, mut group, mut vtype, mut refresh) =
            (String::new(), -1.0, String::new(), String::new(), false);
        for part in request.split(',') {
            let Some((k, v)) = part.split_once('=') else {
                return Err(ContactMgrError::BadReportRequest(request.to_string()));
            };
            let v = v.trim();
            match k.trim().to_ascii_lowercase().as_str() {
                "var" if !v.is_empty() && !v.contains(char::is_whitespace) => var = v.into(),
                "range" => {
                    range = v
                        .parse()
                        .map_err(|_| ContactMgrError::BadReportRequest(request.to_string()))?
                }
                "group" => group = v.into(),
                "type" => vtype = v.into(),
                "refresh" => refresh = v.eq_ignore_ascii_case("true"),
                "reason" => {}
                _ => return Err(ContactMgrError::BadReportRequest(request.to_string())),
            }
        }
        if var.is_empty() || range < 0.0 {
            return Err(ContactMgrError::BadReportRequest(request.to_string()));
        }
        let entry = self.reports.entry(var).or_insert(RangeReport {
            range,
            group: group.clone(),
            vtype: vtype.clone(),
            contacts: String::new(),
            refresh,
            reqtime: now,
        });
        if entry.range != range {
            *entry =
                RangeReport { range, group, vtype, contacts: String::new(), refresh, reqtime: now };
        }
        entry.reqtime = now;
        entry.refresh = refresh;
        Ok(())
    }

    /// One iteration at `now` (2 Hz in the mission).
    pub fn iterate(&mut self, now: f64) {
        self.update_ranges(now);
        if !self.cfg.hold_alerts_for_helm || self.helm_in_drive {
            self.check_alerts(now);
        }
        self.retire(now);
        self.post_range_reports(now);
        self.post_summaries(now);
    }

    fn update_ranges(&mut self, now: f64) {
        let (osx, osy, osh, osv) = self.os;
        let (db, de) = self.cfg.decay;
        for c in self.contacts.values_mut() {
            let fix = report_fix(&c.record);
            // Ledger: extrapolated along COG with its own decay (15,30).
            let (cnx, cny) = extrapolate_fix(&fix, c.data.cog, now, &self.cfg.ledger);
            c.data.ex = (cnx, cny);
            let range_actual = (osx - cnx).hypot(osy - cny);
            // Manager: extrapolated *again* by the report age along the reported heading
            // with its own decay [quirk: the age counts twice].
            let mut lx = LinearExtrapolator::new();
            let (mut ex, mut ey) = (cnx, cny);
            let mut range_extrap = range_actual;
            if lx.set_decay(db, de).is_ok() {
                lx.set_position(cnx, cny, fix.speed, fix.heading, fix.time);
                if let Ok((x, y)) = lx.position(now) {
                    ex = x;
                    ey = y;
                    range_extrap = (osx - ex).hypot(osy - ey);
                }
            }
            let engine = CpaEngine::new(ex, ey, fix.heading, fix.speed, osx, osy);
            c.data.range_actual = range_actual;
            c.data.range_extrap = range_extrap;
            c.data.range_cpa = engine.eval_cpa(osh, osv, 36000.0);
        }
    }

    fn applies(&self, c: &Contact<Ranges>, a: &Alert, now: f64) -> bool {
        if !a.valid() || a.disabled {
            return false;
        }
        if now - c.record.time.unwrap_or(0.0) > self.cfg.contact_max_age {
            return false;
        }
        if !a.filter.check(&c.record) {
            return false;
        }
        let ar = a.range();
        if ar > 0.0 {
            if c.data.range_actual > a.range_cpa() {
                return false;
            }
            if c.data.range_actual > ar && c.data.range_cpa > ar {
                return false;
            }
        }
        true
    }

    fn check_alerts(&mut self, now: f64) {
        let names: Vec<String> = self.contacts.names().map(str::to_string).collect();
        let ids: Vec<String> = self.alerts.keys().cloned().collect();
        for n in &names {
            for id in &ids {
                let applies = self.applies(&self.contacts[n], &self.alerts[id], now);
                let key = (n.clone(), id.clone());
                let was = self.alerted.contains(&key);
                let transition = if applies && !was {
                    self.post_alert_flags(n, id, true);
                    self.alerted.insert(key.clone());
                    "off-->alerted"
                } else if !applies && was {
                    self.post_alert_flags(n, id, false);
                    self.alerted.remove(&key);
                    "alerted-->off"
                } else {
                    continue;
                };
                if self.cfg.alert_verbose {
                    let c = &self.contacts[n];
                    let a = &self.alerts[id];
                    let mut v = format!(
                        "contact={n},alert_id={id},{transition},alert_range={},alert_range_cpa={},range_actual={:.1}",
                        double_to_string_x(a.range(), 1),
                        double_to_string_x(a.range_cpa(), 1),
                        c.data.range_actual
                    );
                    if self.alerted.contains(&key) {
                        v.push_str(&format!(",range_cpa={:.1}", c.data.range_cpa));
                    }
                    self.out.push(Posting::str("ALERT_VERBOSE", v));
                }
            }
        }
    }

    fn post_alert_flags(&mut self, contact: &str, id: &str, on: bool) {
        let rec = &self.contacts[contact].record;
        let a = &self.alerts[id];
        let flags = if on { &a.on_flags } else { &a.off_flags };
        let f2 = |v: Option<f64>, d: usize| {
            v.map(|v| double_to_string_x(v, d)).unwrap_or_else(|| "0".into())
        };
        let x = f2(rec.x, 2);
        let y = f2(rec.y, 2);
        let lat = f2(rec.lat, 8);
        let lon = f2(rec.lon, 8);
        let hdg = f2(rec.heading, 2);
        let dep = f2(rec.depth, 2);
        let utime = f2(rec.time, 2);
        let expand = |s: &str, with_group: bool| {
            // `$[SPD}` is misspelled in the original and never matches `$[SPD]` [quirk].
            let mut s = s
                .replace("$[X]", &x)
                .replace("$[Y]", &y)
                .replace("$[LAT]", &lat)
                .replace("$[LON]", &lon)
                .replace("$[HDG]", &hdg)
                .replace("$[DEP]", &dep)
                .replace("$[VNAME]", &rec.name)
                .replace("$[VTYPE]", &rec.vtype);
            if with_group {
                s = s.replace("$[GROUP]", &rec.group);
            }
            s = s
                .replace("$[UTIME]", &utime)
                .replace("%[VNAME]", &rec.name.to_ascii_lowercase())
                .replace("%[VTYPE]", &rec.vtype.to_ascii_lowercase());
            if with_group {
                s = s.replace("%[GROUP]", &rec.group.to_ascii_lowercase());
            }
            s
        };
        let mut posts = Vec::with_capacity(flags.len());
        for f in flags {
            let var = expand(&f.var, false);
            posts.push(match &f.value {
                PostValue::Num(v) => Posting::num(var, *v),
                PostValue::Str(s) => Posting::str(var, expand(s, true)),
            });
        }
        self.out.extend(posts);
    }

    fn retire(&mut self, now: f64) {
        let start = self.contacts.len();
        let mut to_retire: BTreeSet<String> = std::mem::take(&mut self.filtered);
        for (n, c) in self.contacts.iter() {
            let age = now - c.record.time.unwrap_or(0.0);
            if age > self.cfg.contact_max_age {
                to_retire.insert(n.to_string());
            } else if let Some(rr) = self.cfg.reject_range {
                if rr > 0.0 && c.data.range_actual > rr * 1.05 {
                    to_retire.insert(n.to_string());
                }
            }
        }
        if to_retire.len() + self.cfg.max_contacts < start {
            for (n, c) in self.contacts.iter() {
                if now - c.record.time.unwrap_or(0.0) > self.cfg.contact_max_age / 2.0 {
                    to_retire.insert(n.to_string());
                }
            }
        }
        if to_retire.len() + self.cfg.max_contacts < start {
            let to_cull = start - (to_retire.len() + self.cfg.max_contacts);
            let mut by_range: Vec<(&str, f64)> =
                self.contacts.iter().map(|(n, c)| (n, c.data.range_actual)).collect();
            by_range.sort_by(|a, b| b.1.total_cmp(&a.1));
            let mut culled = 0;
            for (n, _) in by_range {
                if culled >= to_cull {
                    break;
                }
                if to_retire.insert(n.to_string()) {
                    culled += 1;
                }
            }
        }
        for n in to_retire {
            if self.contacts.remove(&n).is_some() {
                self.retired.push_front(n.clone());
            }
            self.alerted.retain(|(c, _)| *c != n);
            for f in &self.cfg.retire_flags {
                let p = match &f.value {
                    PostValue::Num(v) => Posting::num(f.var.clone(), *v),
                    PostValue::Str(s) => Posting::str(
                        f.var.clone(),
                        s.trim()
                            .replace("$[CONTACT]", &n)
                            .replace("$[UTC]", &double_to_string_x(now, 2)),
                    ),
                };
                self.out.push(p);
            }
        }
    }

    fn post_range_reports(&mut self, now: f64) {
        if self.reports.len() > self.cfg.range_report_maxsize {
            let oldest = self
                .reports
                .iter()
                .filter(|(_, r)| now - r.reqtime >= self.cfg.range_report_timeout)
                .max_by(|a, b| (now - a.1.reqtime).total_cmp(&(now - b.1.reqtime)))
                .map(|(k, _)| k.clone());
            if let Some(k) = oldest {
                self.reports.remove(&k);
            }
        }
        for (var, r) in self.reports.iter_mut() {
            let mut list = String::new();
            for (n, c) in self.contacts.iter() {
                let gm = r.group.is_empty() || r.group.eq_ignore_ascii_case(&c.record.group);
                let tm = r.vtype.is_empty() || r.vtype.eq_ignore_ascii_case(&c.record.vtype);
                if gm && tm && c.data.range_extrap < r.range {
                    if !list.is_empty() {
                        list.push(',');
                    }
                    list.push_str(n);
                }
            }
            if r.refresh || list != r.contacts {
                self.out.push(Posting::str(var.clone(), list.clone()));
                r.contacts = list;
                r.refresh = false;
            }
        }
    }

    fn post_summaries(&mut self, now: f64) {
        let retired = self.retired.iter().cloned().collect::<Vec<_>>().join(",");
        if retired != self.prev_retired {
            self.out.push(Posting::str("CONTACTS_RETIRED", retired.clone()));
            self.prev_retired = retired;
        }
        while self.retired.len() > self.cfg.max_retired_history {
            self.retired.pop_back();
        }
        let mut list = String::new();
        let mut recap = String::new();
        let mut closest: Option<(&str, f64)> = None;
        let mut ranges = Vec::with_capacity(self.contacts.len());
        for (n, c) in self.contacts.iter() {
            if !list.is_empty() {
                list.push(',');
            }
            list.push_str(n);
            let age = now - c.record.time.unwrap_or(0.0);
            ranges.push(c.data.range_actual);
            if closest.is_none_or(|(_, r)| c.data.range_actual < r) {
                closest = Some((n, c.data.range_actual));
            }
            if !recap.is_empty() {
                recap.push_str(" # ");
            }
            recap.push_str(&format!("vname={n},range={:.2},age={:.2}", c.data.range_actual, age));
        }
        if let Some((n, r)) = closest {
            if self.cfg.post_closest_range {
                let ri = r.trunc();
                if ri != self.prev_closest_range {
                    self.out.push(Posting::num("CONTACT_CLOSEST_RANGE", ri));
                    self.prev_closest_range = ri;
                }
            }
            if n != self.prev_closest {
                self.out.push(Posting::str("CONTACT_CLOSEST", n));
                self.out.push(Posting::num("CONTACT_CLOSEST_TIME", now));
                self.prev_closest = n.to_string();
            }
        }
        let count = self.alerted.iter().map(|(c, _)| c.as_str()).collect::<BTreeSet<_>>().len();
        if count != self.prev_count {
            self.out.push(Posting::num("CONTACTS_COUNT", count as f64));
            self.prev_count = count;
        }
        if list != self.prev_list {
            self.out.push(Posting::str("CONTACTS_LIST", list.clone()));
            self.prev_list = list;
        }
        let alerted: String = self.alerted.iter().map(|(c, id)| format!("({c},{id})")).collect();
        if alerted != self.prev_alerted {
            self.out.push(Posting::str("CONTACTS_ALERTED", alerted.clone()));
            self.prev_alerted = alerted;
        }
        if let Some(iv) = self.cfg.recap_interval {
            if iv > 0.0 && now - self.recap_posted > iv {
                self.recap_posted = now;
                self.out.push(Posting::str("CONTACTS_RECAP", recap));
            }
        }
        if self.cfg.post_all_ranges {
            ranges.sort_by(f64::total_cmp);
            let s = ranges.iter().map(|r| double_to_string_x(*r, 1)).collect::<Vec<_>>().join(",");
            self.out.push(Posting::str("CONTACT_RANGES", s));
        }
    }
}
