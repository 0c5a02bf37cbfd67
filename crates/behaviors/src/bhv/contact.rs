//! The common base of contact behaviors (MOOS-IvP `IvPContactBehavior`, behaviors.md §3).
//!
//! A contact behavior embeds a [`ContactBase`], forwards unknown parameters to
//! [`ContactBase::set_param`] and calls [`ContactBase::update_platform_info`] at the start of
//! its idle/run hooks. The base reads ownship from the helm's info buffer (`NAV_X`, `NAV_Y`,
//! `NAV_HEADING`, `NAV_SPEED`), the contact from the helm's contact ledger (extrapolated as the
//! ledger does, §3.3), and fills a [`ContactState`] with the forward engine (contact = cn,
//! ownship = os) kept for the objective functions.
//!
//! Deliberate deviations (each also commented at the code):
//! * `match_region` / `ignore_region` / `exit_on_filter_region` are refused with a typed error
//!   (the region filter is not implemented; accepting it silently would drop the filter).
//! * `bearing_lines` and friends are accepted and stored but no `VIEW_SEGLIST` is posted
//!   (viewing only, no effect on decisions).
//! * The ledger keeps only the latest report, so the course over ground used to extrapolate
//!   is derived here from the previous report this behavior saw (same rule as the ledger:
//!   `relAng(prev -> cur)`, identical positions give 0).

use crate::behavior::{parse_f64, parse_flag_bool, BehaviorCore, HelmContext, ParamError};
use crate::contact_state::{ContactState, Pose};
use crate::cpa::CpaEngine;
use crate::extrapolation::{course_over_ground, extrapolate_fix, ContactFix, LedgerExtrapolation};
use crate::geom::angle360;
use crate::util::compact;

/// One contact flag (`cnflag = <tag> VAR=VAL`).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactFlag {
    /// The trigger.
    pub trigger: CnFlagTrigger,
    /// Variable.
    pub var: String,
    /// Value (macros expanded when posted).
    pub value: String,
}

/// When a contact flag is posted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CnFlagTrigger {
    /// `<R`: every iteration while the range is below R.
    Below(f64),
    /// `>R`: every iteration while the range is above R.
    Above(f64),
    /// `@<R`: once when the range drops below R.
    CrossBelow(f64),
    /// `@>R`: once when the range rises above R.
    CrossAbove(f64),
    /// `@cpa`: once when the range stops closing (closest point of approach reached).
    Cpa,
    /// `@os_passed_cn` (`_port`, `_star`): ownship moved from fore to aft of the contact.
    OsPassedCn(Side),
    /// `@cn_passed_os` (`_port`, `_star`): the contact moved from fore to aft of ownship.
    CnPassedOs(Side),
}

/// Passing side qualifier of the passing contact flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Either side.
    Any,
    /// Port side.
    Port,
    /// Starboard side.
    Star,
}

/// Why [`ContactFlag::parse`] refused a contact flag (the reason of the parameter's
/// [`ParamError::BadValue`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ContactFlagError {
    /// One word only: no `VAR=VAL` after the tag.
    #[error("contact flag '{0}' has no VAR=VAL part")]
    NoPosting(String),
    /// A range tag (`<R`, `@>R`, ...) whose range is not a number.
    #[error("bad range in '{0}'")]
    BadRange(String),
    /// A tag that is not a contact flag's.
    #[error("unknown contact flag tag '{0}'")]
    UnknownTag(String),
    /// No `=` after the tag.
    #[error("contact flag '{0}' is not of the form <tag> VAR=VAL")]
    NotVarVal(String),
    /// An empty variable, or one with blanks.
    #[error("contact flag '{0}' has no valid variable")]
    BadVariable(String),
}

impl ContactFlag {
    /// Parse `"<tag> VAR=VAL"`.
    pub fn parse(text: &str) -> Result<ContactFlag, ContactFlagError> {
        let text = text.trim();
        let (tag, rest) = match text.find(char::is_whitespace) {
            Some(i) => (&text[..i], text[i..].trim()),
            None => return Err(ContactFlagError::NoPosting(text.to_string())),
        };
        let num = |s: &str| -> Result<f64, ContactFlagError> {
            crate::util::parse_number(s).ok_or_else(|| ContactFlagError::BadRange(tag.to_string()))
        };
        let trigger = if let Some(r) = tag.strip_prefix("@<") {
            CnFlagTrigger::CrossBelow(num(r)?)
        } else if let Some(r) = tag.strip_prefix("@>") {
            CnFlagTrigger::CrossAbove(num(r)?)
        } else if let Some(r) = tag.strip_prefix('<') {
            CnFlagTrigger::Below(num(r)?)
        } else if let Some(r) = tag.strip_prefix('>') {
            CnFlagTrigger::Above(num(r)?)
        } else {
            match tag.to_ascii_lowercase().as_str() {
                "@cpa" => CnFlagTrigger::Cpa,
                "@os_passed_cn" => CnFlagTrigger::OsPassedCn(Side::Any),
                "@os_passed_cn_port" => CnFlagTrigger::OsPassedCn(Side::Port),
                "@os_passed_cn_star" => CnFlagTrigger::OsPassedCn(Side::Star),
                "@cn_passed_os" => CnFlagTrigger::CnPassedOs(Side::Any),
                "@cn_passed_os_port" => CnFlagTrigger::CnPassedOs(Side::Port),
                "@cn_passed_os_star" => CnFlagTrigger::CnPassedOs(Side::Star),
                _ => return Err(ContactFlagError::UnknownTag(tag.to_string())),
            }
        };
        let Some(eq) = rest.find('=') else {
            return Err(ContactFlagError::NotVarVal(text.to_string()));
        };
        let var = rest[..eq].trim();
        if var.is_empty() || var.contains(char::is_whitespace) {
            return Err(ContactFlagError::BadVariable(text.to_string()));
        }
        Ok(ContactFlag { trigger, var: var.to_string(), value: rest[eq + 1..].trim().to_string() })
    }
}

/// Why [`ContactBase::update_platform_info`] did not produce a contact state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpdateOutcome {
    /// Ownship and contact known: the state is fresh.
    Updated,
    /// The behavior is completed: nothing done.
    Completed,
    /// No contact named (fine if `on_no_contact_ok`).
    NoContactName,
    /// The contact (or one of its x/y/heading/speed) is missing from the ledger.
    ContactMissing,
    /// Ownship NAV_X/NAV_Y/NAV_HEADING missing (a BHV_ERROR was posted).
    OwnshipMissing,
}

impl UpdateOutcome {
    /// True only for [`UpdateOutcome::Updated`].
    pub fn ok(self) -> bool {
        self == UpdateOutcome::Updated
    }
}

/// Common parameters and per-iteration state of a contact behavior.
#[derive(Debug, Clone)]
pub struct ContactBase {
    /// `contact`: contact name (case-sensitive).
    pub contact: String,
    /// `on_no_contact_ok` (default true).
    pub on_no_contact_ok: bool,
    /// `extrapolate` (accepted; no effect, as in the original at the pinned commit).
    pub extrapolate: bool,
    /// `decay` "start,end" (accepted, stored; no effect, §3.3).
    pub decay: (f64, f64),
    /// `time_on_leg` (s, default 60).
    pub time_on_leg: f64,
    /// `post_per_contact_info`.
    pub post_per_contact_info: bool,
    /// Exclusion filter lists.
    pub match_name: Vec<String>,
    /// `ignore_name`.
    pub ignore_name: Vec<String>,
    /// `match_group`.
    pub match_group: Vec<String>,
    /// `ignore_group`.
    pub ignore_group: Vec<String>,
    /// `match_type`.
    pub match_type: Vec<String>,
    /// `ignore_type`.
    pub ignore_type: Vec<String>,
    /// `strict_ignore` (default true).
    pub strict_ignore: bool,
    /// `exit_on_filter_vtype`.
    pub exit_on_filter_vtype: bool,
    /// `exit_on_filter_group`.
    pub exit_on_filter_group: bool,
    /// Contact flags.
    pub cnflags: Vec<ContactFlag>,
    /// `bearing_lines` / `bearing_line_config` text (stored only, see module docs).
    pub bearing_line_config: String,
    /// `bearing_line_show`.
    pub bearing_line_show: bool,
    /// `bearing_line_label_show`.
    pub bearing_line_label_show: bool,
    /// Extrapolation rule of the helm ledger (defaults of §3.3).
    pub ledger_extrapolation: LedgerExtrapolation,

    // ---------------------------------------------------------------- per-iteration state
    /// Ownship pose of the last update.
    pub os: Pose,
    /// Contact pose of the last update (extrapolated position, reported heading/speed).
    pub cn: Pose,
    /// Report time of the contact.
    pub cn_utc: f64,
    /// Contact group.
    pub cn_group: String,
    /// Contact type.
    pub cn_vtype: String,
    /// Contact vsource.
    pub cn_vsource: String,
    /// Range of the last update.
    pub contact_range: f64,
    /// The current relations (default-valued before the first update).
    pub state: Option<ContactState>,
    /// The state of the previous update (archived each update).
    pub prev_state: Option<ContactState>,
    /// The forward engine of the last update (contact = cn, ownship = os).
    pub engine: Option<CpaEngine>,
    // previous distinct report of the contact (x, y, time) for the course over ground
    last_fix: Option<(f64, f64, f64)>,
    cog: Option<f64>,
    flag_prev_range: Option<f64>,
    flag_prev_roc: Option<f64>,
}

impl Default for ContactBase {
    fn default() -> Self {
        ContactBase {
            contact: String::new(),
            on_no_contact_ok: true,
            extrapolate: true,
            decay: (15.0, 30.0),
            time_on_leg: 60.0,
            post_per_contact_info: false,
            match_name: Vec::new(),
            ignore_name: Vec::new(),
            match_group: Vec::new(),
            ignore_group: Vec::new(),
            match_type: Vec::new(),
            ignore_type: Vec::new(),
            strict_ignore: true,
            exit_on_filter_vtype: false,
            exit_on_filter_group: false,
            cnflags: Vec::new(),
            bearing_line_config: String::new(),
            bearing_line_show: false,
            bearing_line_label_show: false,
            ledger_extrapolation: LedgerExtrapolation::default(),
            os: Pose { x: 0.0, y: 0.0, heading: 0.0, speed: 0.0 },
            cn: Pose { x: 0.0, y: 0.0, heading: 0.0, speed: 0.0 },
            cn_utc: 0.0,
            cn_group: String::new(),
            cn_vtype: String::new(),
            cn_vsource: String::new(),
            contact_range: 0.0,
            state: None,
            prev_state: None,
            engine: None,
            last_fix: None,
            cog: None,
            flag_prev_range: None,
            flag_prev_roc: None,
        }
    }
}

fn list(value: &str) -> Vec<String> {
    value.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

impl ContactBase {
    /// A base with the defaults of behaviors.md §3.1.
    pub fn new() -> Self {
        Self::default()
    }

    /// The contact-behavior parameters (§3.1). `Ok(false)`: not one of them. `core` receives
    /// the contact name (for `$[CONTACT]`).
    pub fn set_param(
        &mut self,
        core: &mut BehaviorCore,
        param: &str,
        value: &str,
    ) -> Result<bool, ParamError> {
        let v = value.trim();
        match param {
            "contact" => {
                if v.is_empty() {
                    return Err(ParamError::bad(param, v, "empty contact name"));
                }
                self.contact = v.to_string();
                core.contact = v.to_string();
            }
            "on_no_contact_ok" => {
                self.on_no_contact_ok = parse_flag_bool(param, self.on_no_contact_ok, v)?
            }
            "extrapolate" => self.extrapolate = parse_flag_bool(param, self.extrapolate, v)?,
            "decay" => {
                let (a, b) = crate::util::bite(v, ',');
                let beg = parse_f64(param, a)?;
                let end = parse_f64(param, b)?;
                if beg < 0.0 || end < beg {
                    return Err(ParamError::bad(param, v, "need 0 <= start <= end"));
                }
                self.decay = (beg, end);
            }
            "time_on_leg" => {
                let t = parse_f64(param, v)?;
                if t <= 0.0 {
                    return Err(ParamError::bad(param, v, "must be positive"));
                }
                self.time_on_leg = t;
            }
            "post_per_contact_info" => {
                self.post_per_contact_info = parse_flag_bool(param, self.post_per_contact_info, v)?
            }
            "match_name" => self.match_name.extend(list(v)),
            "ignore_name" => self.ignore_name.extend(list(v)),
            "match_group" => self.match_group.extend(list(v)),
            "ignore_group" => self.ignore_group.extend(list(v)),
            "match_type" => self.match_type.extend(list(v)),
            "ignore_type" => self.ignore_type.extend(list(v)),
            "strict_ignore" => self.strict_ignore = parse_flag_bool(param, self.strict_ignore, v)?,
            "exit_on_filter_vtype" => {
                self.exit_on_filter_vtype = parse_flag_bool(param, self.exit_on_filter_vtype, v)?
            }
            "exit_on_filter_group" => {
                self.exit_on_filter_group = parse_flag_bool(param, self.exit_on_filter_group, v)?
            }
            // Deviation: region filters need polygon membership we do not implement here;
            // refusing them is better than silently ignoring a filter.
            "match_region" | "ignore_region" | "exit_on_filter_region" => {
                return Err(ParamError::bad(param, v, "region filters are not supported"));
            }
            "cnflag" => {
                let f =
                    ContactFlag::parse(v).map_err(|e| ParamError::bad(param, v, e.to_string()))?;
                self.cnflags.push(f);
            }
            // Deviation: bearing lines are viewer output only; stored, never posted.
            "bearing_lines" | "bearing_line_config" => self.bearing_line_config = v.to_string(),
            "bearing_line_show" => {
                self.bearing_line_show = parse_flag_bool(param, self.bearing_line_show, v)?
            }
            "bearing_line_label_show" => {
                self.bearing_line_label_show =
                    parse_flag_bool(param, self.bearing_line_label_show, v)?
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The exclusion filter summary appended to an alert request (`, match_type=...`).
    pub fn filter_summary(&self) -> String {
        let mut out = String::new();
        for (k, l) in [
            ("match_name", &self.match_name),
            ("ignore_name", &self.ignore_name),
            ("match_group", &self.match_group),
            ("ignore_group", &self.ignore_group),
            ("match_type", &self.match_type),
            ("ignore_type", &self.ignore_type),
        ] {
            for v in l {
                out.push_str(&format!(", {k}={v}"));
            }
        }
        out
    }

    /// `filterCheckHolds`: false if an `exit_on_filter_*` filter no longer passes for the
    /// contact's current type/group.
    pub fn filter_check_holds(&self) -> bool {
        let passes = |val: &str, m: &[String], ig: &[String]| {
            let low = val.to_ascii_lowercase();
            if ig.iter().any(|x| x.to_ascii_lowercase() == low) {
                return false;
            }
            if low.is_empty() && !ig.is_empty() && self.strict_ignore {
                return false;
            }
            m.is_empty() || m.iter().any(|x| x.to_ascii_lowercase() == low)
        };
        if self.exit_on_filter_vtype && !passes(&self.cn_vtype, &self.match_type, &self.ignore_type)
        {
            return false;
        }
        if self.exit_on_filter_group
            && !passes(&self.cn_group, &self.match_group, &self.ignore_group)
        {
            return false;
        }
        true
    }

    /// `updatePlatformInfo` (§3.2): ownship from the info buffer, the contact from the
    /// ledger, then the contact state. Posts `BHV_ERROR` if the ownship pose is missing and
    /// a warning (or an error if `!on_no_contact_ok`) if the contact is missing.
    pub fn update_platform_info(
        &mut self,
        core: &mut BehaviorCore,
        ctx: &HelmContext<'_>,
    ) -> UpdateOutcome {
        let info = ctx.info;
        let osx = info.double("NAV_X");
        let osy = info.double("NAV_Y");
        let osh = info.double("NAV_HEADING");
        let osv = info.double("NAV_SPEED").unwrap_or(0.0);
        let (Some(osx), Some(osy), Some(osh)) = (osx, osy, osh) else {
            core.post_error("ownship NAV_X/NAV_Y/NAV_HEADING info not found");
            return UpdateOutcome::OwnshipMissing;
        };
        let osh = angle360(osh);
        self.os = Pose { x: osx, y: osy, heading: osh, speed: osv };
        core.osx = osx;
        core.osy = osy;
        core.osh = osh;
        core.osv = osv;

        if core.is_completed() {
            return UpdateOutcome::Completed;
        }
        if self.contact.is_empty() {
            if !self.on_no_contact_ok {
                core.post_error("contact name is not set");
            }
            return UpdateOutcome::NoContactName;
        }
        let fix = ctx.contacts.get(&self.contact).and_then(|c| {
            let r = &c.record;
            Some((
                ContactFix { x: r.x?, y: r.y?, heading: r.heading?, speed: r.speed?, time: c.time },
                r.cog,
                r.group.clone(),
                r.vtype.clone(),
                r.vsource.clone(),
            ))
        });
        let Some((fix, reported_cog, group, vtype, vsource)) = fix else {
            let msg = format!("No ownship/contact info for contact {}", self.contact);
            if self.on_no_contact_ok {
                core.post_warning(&msg);
            } else {
                core.post_error(&msg);
            }
            return UpdateOutcome::ContactMissing;
        };
        // Course over ground as the ledger derives it (see module docs for the deviation).
        match self.last_fix {
            Some((px, py, pt)) if pt != fix.time => {
                self.cog = Some(course_over_ground(px, py, fix.x, fix.y));
                self.last_fix = Some((fix.x, fix.y, fix.time));
            }
            Some(_) => {}
            None => self.last_fix = Some((fix.x, fix.y, fix.time)),
        }
        let cog = reported_cog.or(self.cog);
        let (cnx, cny) = extrapolate_fix(&fix, cog, ctx.now(), &self.ledger_extrapolation);
        self.cn = Pose { x: cnx, y: cny, heading: angle360(fix.heading), speed: fix.speed };
        self.cn_utc = fix.time;
        self.cn_group = group;
        self.cn_vtype = vtype;
        self.cn_vsource = vsource;

        let (st, e, _r) = ContactState::compute(&self.os, &self.cn);
        self.contact_range = st.range;
        self.prev_state = self.state.take();
        self.state = Some(st);
        self.engine = Some(e);
        UpdateOutcome::Updated
    }

    /// Contact macros (`$[CNX]`, `$[RANGE]`, ...), numbers with 3 decimals (trailing zeros
    /// removed).
    pub fn expand_macros(&self, text: String) -> String {
        if !text.contains("$[") {
            return text;
        }
        let mut s = text;
        let num = |v: f64| compact(v, 3);
        let st = self.state.as_ref();
        let g = |f: fn(&ContactState) -> f64| st.map(f).unwrap_or(0.0);
        let pairs: [(&str, String); 13] = [
            ("CNX", num(self.cn.x)),
            ("CNY", num(self.cn.y)),
            ("CNH", num(self.cn.heading)),
            ("CNV", num(self.cn.speed)),
            ("CN_NAME", self.contact.clone()),
            ("CN_VTYPE", self.cn_vtype.clone()),
            ("CN_GROUP", self.cn_group.clone()),
            ("CN_VSOURCE", self.cn_vsource.clone()),
            ("RANGE", num(self.contact_range)),
            ("ROC", num(g(|s| s.rate_of_closure))),
            ("OS_CN_REL_BNG", num(g(|s| s.os_cn_rel_bng))),
            ("CN_OS_REL_BNG", num(g(|s| s.cn_os_rel_bng))),
            ("BNG_RATE", num(g(|s| s.bearing_rate))),
        ];
        for (k, v) in pairs {
            let pat = format!("$[{k}]");
            if s.contains(&pat) {
                s = s.replace(&pat, &v);
            }
        }
        s
    }

    /// The contact flags that fire this iteration (call once per iteration after an update).
    pub fn triggered_flags(&mut self) -> Vec<ContactFlag> {
        let Some(st) = self.state.as_ref() else { return Vec::new() };
        let r = st.range;
        let prev_r = self.flag_prev_range;
        let prev_roc = self.flag_prev_roc;
        let prev = self.prev_state.as_ref();
        let mut out = Vec::new();
        for f in &self.cnflags {
            let fire = match f.trigger {
                CnFlagTrigger::Below(x) => r < x,
                CnFlagTrigger::Above(x) => r > x,
                CnFlagTrigger::CrossBelow(x) => prev_r.is_some_and(|p| p >= x) && r < x,
                CnFlagTrigger::CrossAbove(x) => prev_r.is_some_and(|p| p <= x) && r > x,
                CnFlagTrigger::Cpa => {
                    prev_roc.is_some_and(|p| p > 0.0) && st.rate_of_closure <= 0.0
                }
                CnFlagTrigger::OsPassedCn(side) => {
                    prev.is_some_and(|p| p.os_fore_of_cn && !p.os_aft_of_cn)
                        && st.os_aft_of_cn
                        && !st.os_fore_of_cn
                        && match side {
                            Side::Any => true,
                            Side::Port => st.os_port_of_cn,
                            Side::Star => st.os_star_of_cn,
                        }
                }
                CnFlagTrigger::CnPassedOs(side) => {
                    prev.is_some_and(|p| p.cn_fore_of_os && !p.cn_aft_of_os)
                        && st.cn_aft_of_os
                        && !st.cn_fore_of_os
                        && match side {
                            Side::Any => true,
                            Side::Port => st.cn_port_of_os,
                            Side::Star => st.cn_star_of_os,
                        }
                }
            };
            if fire {
                out.push(f.clone());
            }
        }
        self.flag_prev_range = Some(r);
        self.flag_prev_roc = Some(st.rate_of_closure);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cnflag_parsing() {
        let f = ContactFlag::parse("@<12 NEAR=$[CONTACT]").expect("parses");
        assert_eq!(f.trigger, CnFlagTrigger::CrossBelow(12.0));
        assert_eq!((f.var.as_str(), f.value.as_str()), ("NEAR", "$[CONTACT]"));
        assert_eq!(ContactFlag::parse("@cpa X=1").map(|f| f.trigger), Ok(CnFlagTrigger::Cpa));
        assert_eq!(
            ContactFlag::parse("@bogus X=1"),
            Err(ContactFlagError::UnknownTag("@bogus".into()))
        );
        let e = ContactFlag::parse("<abc X=1").expect_err("bad range");
        assert_eq!(e.to_string(), "bad range in '<abc'");
        let e = ContactFlag::parse("<5").expect_err("no posting");
        assert_eq!(e.to_string(), "contact flag '<5' has no VAR=VAL part");
        let e = ContactFlag::parse("<5 X").expect_err("no =");
        assert_eq!(e.to_string(), "contact flag '<5 X' is not of the form <tag> VAR=VAL");
        let e = ContactFlag::parse("<5 =1").expect_err("no variable");
        assert_eq!(e.to_string(), "contact flag '<5 =1' has no valid variable");
    }
}
