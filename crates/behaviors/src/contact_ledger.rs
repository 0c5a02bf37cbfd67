//! The one contact ledger (MOOS-IvP lib_contacts `ContactLedger`): the latest node report per
//! contact, for the helm, pSectorSense, uFldNodeComms and pContactMgrV20.
//!
//! A ledger either keeps the records as reported (the helm's and the contact manager's) or
//! completes them with [`complete_record`], the lib_contacts acceptance and completion rules of
//! sim.md §4.3 (a ledger made with [`ContactLedger::completing`]). Each entry can carry the
//! owner's per-contact data (`T`). Extrapolation for behaviors lives in
//! [`crate::extrapolation`]; the course over ground of a new report is [`derived_cog`]'s rule in
//! both modes.

use std::borrow::Borrow;
use std::collections::btree_map::Entry;
use std::collections::BTreeMap;
use std::ops::Index;

use thiserror::Error;

use crate::extrapolation::{extrapolate_fix, ContactFix, LedgerExtrapolation};
use crate::geodesy::Geodesy;
use crate::geom::rel_ang;
use crate::node_record::{NodeRecord, NodeRecordError};

/// Why the ledger's acceptance rule refuses a node record (sim.md §4.3).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Refusal {
    /// The record has no NAME.
    #[error("no NAME")]
    NoName,
    /// The record has no TIME.
    #[error("{name}: no TIME")]
    NoTime {
        /// The record's NAME.
        name: String,
    },
    /// The record has neither X,Y nor LAT,LON.
    #[error("{name}: neither X,Y nor LAT,LON")]
    NoPosition {
        /// The record's NAME.
        name: String,
    },
    /// An auv or glider reports no depth.
    #[error("{name}: {vtype} without depth")]
    NoDepth {
        /// The record's NAME.
        name: String,
        /// The type, lower case (`auv` or `glider`).
        vtype: String,
    },
}

/// A report the ledger cannot take.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LedgerError {
    /// Unparseable report.
    #[error("ledger: unparseable NODE_REPORT: {0}")]
    Parse(#[from] NodeRecordError),
    /// Acceptance rule failed (no NAME / TIME / position, auv or glider without depth).
    #[error("ledger: NODE_REPORT rejected: {0}")]
    Rejected(#[from] Refusal),
}

/// The course over ground of `rec` from the previous record of the same contact:
/// `relAng(prev -> rec)` when the previous record has X,Y (identical positions give 0), else
/// `None`. A COG the report carries itself is not looked at here.
pub fn derived_cog(prev: Option<&NodeRecord>, rec: &NodeRecord) -> Option<f64> {
    let p = prev.filter(|p| p.has_xy())?;
    Some(rel_ang(
        p.x.unwrap_or(0.0),
        p.y.unwrap_or(0.0),
        rec.x.unwrap_or(0.0),
        rec.y.unwrap_or(0.0),
    ))
}

/// A record's position, heading, speed and TIME as an extrapolation fix (0 for what it lacks).
pub fn report_fix(r: &NodeRecord) -> ContactFix {
    ContactFix {
        x: r.x.unwrap_or(0.0),
        y: r.y.unwrap_or(0.0),
        heading: r.heading.unwrap_or(0.0),
        speed: r.speed.unwrap_or(0.0),
        time: r.time.unwrap_or(0.0),
    }
}

/// Ledger-style completion of a received record (sim.md §4.3): COG from the previous record
/// ([`derived_cog`]; the first record uses its heading) unless the report has COG; LAT/LON or
/// X/Y filled from the geodesy; type fixed; missing/zero LENGTH defaulted.
/// Returns an error for records the ledger rejects.
pub fn complete_record(
    mut rec: NodeRecord,
    prev: Option<&NodeRecord>,
    geo: &Geodesy,
) -> Result<NodeRecord, Refusal> {
    if rec.name.is_empty() {
        return Err(Refusal::NoName);
    }
    if rec.time.is_none() {
        return Err(Refusal::NoTime { name: rec.name });
    }
    if !rec.has_xy() && !rec.has_latlon() {
        return Err(Refusal::NoPosition { name: rec.name });
    }
    if !rec.has_xy() {
        let (x, y) = geo.to_local(rec.lat.unwrap_or(0.0), rec.lon.unwrap_or(0.0));
        rec.x = Some(x);
        rec.y = Some(y);
    } else if !rec.has_latlon() {
        let (lat, lon) = geo.to_latlon(rec.x.unwrap_or(0.0), rec.y.unwrap_or(0.0));
        rec.lat = Some(lat);
        rec.lon = Some(lon);
    }
    if !rec.vtype.is_empty() {
        rec.vtype = rec.fixed_type();
    }
    let t = rec.vtype.to_ascii_lowercase();
    if (t == "auv" || t == "glider") && rec.depth.is_none() {
        return Err(Refusal::NoDepth { name: rec.name, vtype: t });
    }
    if rec.length.is_none_or(|l| l == 0.0) {
        if let Some(l) = NodeRecord::default_length_for_type(&rec.vtype) {
            rec.length = Some(l);
        }
    }
    if rec.cog.is_none() {
        rec.cog = derived_cog(prev, &rec).or(rec.heading);
    }
    Ok(rec)
}

/// One contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact<T = ()> {
    /// The latest report (completed in a completing ledger).
    pub record: NodeRecord,
    /// Time stamp used for staleness: the report's `TIME` if given, else the receipt time.
    pub time: f64,
    /// Local (receiver) time when the report was received.
    pub received: f64,
    /// Whether a completing ledger derived the record's COG from the previous report (false
    /// for the first report, whose COG is its heading, when the report carried COG itself,
    /// and in a ledger that keeps records as reported).
    pub cog_derived: bool,
    /// The owner's data about this contact.
    pub data: T,
}

/// Latest report per contact key (case-sensitive keys; by default the report's NAME).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLedger<T = ()> {
    contacts: BTreeMap<String, Contact<T>>,
    /// `Some`: records are completed with this geodesy; `None`: kept as reported.
    completion: Option<Geodesy>,
    extrap: LedgerExtrapolation,
}

impl<T> Default for ContactLedger<T> {
    /// A ledger that keeps the records as reported (the helm's), with the default
    /// extrapolation.
    fn default() -> Self {
        ContactLedger {
            contacts: BTreeMap::new(),
            completion: None,
            extrap: LedgerExtrapolation::default(),
        }
    }
}

impl<T> ContactLedger<T> {
    /// A completing ledger with the given geodesy and the default helm extrapolation (min age
    /// 0.1 s, decay 15,30, along COG).
    pub fn completing(geo: Geodesy) -> Self {
        Self::completing_with(geo, LedgerExtrapolation::default())
    }

    /// Same with a custom extrapolation configuration.
    pub fn completing_with(geo: Geodesy, extrap: LedgerExtrapolation) -> Self {
        ContactLedger { contacts: BTreeMap::new(), completion: Some(geo), extrap }
    }

    /// Take `rec`, received at `now`, as the latest report of `key`, with the owner's `data`.
    /// A completing ledger completes it against the previous record of `key` first (and may
    /// refuse it); otherwise it is stored as reported.
    pub fn accept(
        &mut self,
        key: String,
        rec: NodeRecord,
        now: f64,
        data: T,
    ) -> Result<&mut Contact<T>, Refusal> {
        let Some(geo) = &self.completion else {
            return Ok(self.insert_as_reported(key, rec, now, data));
        };
        let prev = self.contacts.get(&key).map(|c| &c.record);
        let cog_derived = rec.cog.is_none() && prev.is_some_and(NodeRecord::has_xy);
        let record = complete_record(rec, prev, geo)?;
        Ok(self.put(key, record, now, cog_derived, data))
    }

    /// Take `record`, received at `now`, as the latest report of `key`, as reported (no
    /// acceptance rule, no completion), whatever the ledger's mode. For owners that check
    /// their reports themselves (pContactMgrV20).
    pub fn insert_as_reported(
        &mut self,
        key: String,
        record: NodeRecord,
        now: f64,
        data: T,
    ) -> &mut Contact<T> {
        self.put(key, record, now, false, data)
    }

    fn put(
        &mut self,
        key: String,
        record: NodeRecord,
        now: f64,
        cog_derived: bool,
        data: T,
    ) -> &mut Contact<T> {
        let time = record.time.unwrap_or(now);
        let contact = Contact { record, time, received: now, cog_derived, data };
        match self.contacts.entry(key) {
            Entry::Occupied(mut o) => {
                o.insert(contact);
                o.into_mut()
            }
            Entry::Vacant(v) => v.insert(contact),
        }
    }

    /// The previous record of `key`, if any.
    pub fn record(&self, key: &str) -> Option<&NodeRecord> {
        self.contacts.get(key).map(|c| &c.record)
    }

    /// Whether the contact is present.
    pub fn contains(&self, name: &str) -> bool {
        self.contacts.contains_key(name)
    }

    /// The contact.
    pub fn get(&self, name: &str) -> Option<&Contact<T>> {
        self.contacts.get(name)
    }

    /// The contact, to change its data.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut Contact<T>> {
        self.contacts.get_mut(name)
    }

    /// Contact names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.contacts.keys().map(String::as_str)
    }

    /// Contacts by name, sorted.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Contact<T>)> {
        self.contacts.iter().map(|(k, c)| (k.as_str(), c))
    }

    /// Contacts, sorted by name, to change their data.
    pub fn values_mut(&mut self) -> impl Iterator<Item = &mut Contact<T>> {
        self.contacts.values_mut()
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.contacts.len()
    }

    /// True without contacts.
    pub fn is_empty(&self) -> bool {
        self.contacts.is_empty()
    }

    /// Removes a contact.
    pub fn remove(&mut self, name: &str) -> Option<Contact<T>> {
        self.contacts.remove(name)
    }

    /// Keeps only the contacts for which `keep` holds.
    pub fn retain(&mut self, mut keep: impl FnMut(&str, &mut Contact<T>) -> bool) {
        self.contacts.retain(|k, c| keep(k, c));
    }

    /// Group and type of a contact (empty if unknown).
    pub fn group_type(&self, name: &str) -> (String, String) {
        match self.contacts.get(name) {
            Some(c) => (c.record.group.clone(), c.record.vtype.clone()),
            None => (String::new(), String::new()),
        }
    }

    /// Remove contacts older than `max_age` (by [`Contact::time`]); contacts named in `keep`
    /// (a behavior still reasons about them) get `factor * max_age`.
    pub fn clear_stale(&mut self, now: f64, max_age: f64, keep: &[String], factor: f64) {
        self.contacts.retain(|name, c| {
            let limit = if keep.iter().any(|k| k == name) { max_age * factor } else { max_age };
            now - c.time <= limit
        });
    }

    /// Removes and returns the contacts older than `max_age`, measured from the report TIME
    /// (`by_report_time`, 0 when the report has none) or from the local receive time.
    pub fn retire_older_than(
        &mut self,
        now: f64,
        max_age: f64,
        by_report_time: bool,
    ) -> Vec<String> {
        let old: Vec<String> = self
            .contacts
            .iter()
            .filter(|(_, c)| {
                let t = if by_report_time { c.record.time.unwrap_or(0.0) } else { c.received };
                now - t > max_age
            })
            .map(|(n, _)| n.clone())
            .collect();
        for n in &old {
            self.contacts.remove(n);
        }
        old
    }

    /// Position of `name` extrapolated to `now` (along COG with decay, with this ledger's
    /// extrapolation), or `None` if unknown.
    pub fn position_at(&self, name: &str, now: f64) -> Option<(f64, f64)> {
        let c = self.contacts.get(name)?;
        let r = &c.record;
        let fix = report_fix(r);
        let cog = if c.cog_derived || r.cog.is_some() { r.cog } else { None };
        Some(extrapolate_fix(&fix, cog, now, &self.extrap))
    }
}

impl<T: Default> ContactLedger<T> {
    /// Record a NODE_REPORT received at `now`, keyed by its NAME; returns the name.
    /// Reports from `ownship` (case-insensitive, when not empty) are ignored (`Ok(None)`), and
    /// so are nameless ones in a ledger that keeps records as reported; a completing ledger
    /// refuses them ([`Refusal::NoName`]).
    pub fn process_report(
        &mut self,
        report: &str,
        now: f64,
        ownship: &str,
    ) -> Result<Option<String>, LedgerError> {
        let record = NodeRecord::parse(report)?;
        let nameless = record.name.is_empty();
        if (nameless && self.completion.is_none())
            || (!nameless && record.name.eq_ignore_ascii_case(ownship))
        {
            return Ok(None);
        }
        let name = record.name.clone();
        self.accept(name.clone(), record, now, T::default())?;
        Ok(Some(name))
    }

    /// Insert or replace a contact directly, keyed by its NAME, as reported, with `time` as its
    /// staleness stamp and receipt time (in-process simulations).
    pub fn insert(&mut self, record: NodeRecord, time: f64) {
        let c = self.insert_as_reported(record.name.clone(), record, time, T::default());
        c.time = time;
    }
}

impl<T, Q> Index<&Q> for ContactLedger<T>
where
    String: Borrow<Q>,
    Q: Ord + ?Sized,
{
    type Output = Contact<T>;

    /// The contact; panics if absent, as a map's index (use [`ContactLedger::get`] where it
    /// may be).
    fn index(&self, name: &Q) -> &Contact<T> {
        &self.contacts[name]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_17_one_ledger_keeps_or_completes_records() {
        let geo = Geodesy::mission();
        let mut raw: ContactLedger = ContactLedger::default();
        let mut full: ContactLedger = ContactLedger::completing(geo);
        let first = "NAME=ben,X=10,Y=0,SPD=1,HDG=45,TYPE=UUV,DEP=3";
        // As reported: no TIME is fine (stamped with the receipt time), nothing is filled.
        assert_eq!(raw.process_report(first, 7.0, "abe"), Ok(Some("ben".into())));
        let c = raw.get("ben").expect("kept");
        assert_eq!((c.time, c.received, c.cog_derived), (7.0, 7.0, false));
        assert_eq!((c.record.vtype.as_str(), c.record.cog, c.record.lat), ("UUV", None, None));
        // Completing: the same report lacks TIME and is refused.
        assert!(matches!(
            full.process_report(first, 7.0, ""),
            Err(LedgerError::Rejected(Refusal::NoTime { .. }))
        ));
        let timed = format!("{first},TIME=5");
        assert_eq!(full.process_report(&timed, 7.0, ""), Ok(Some("ben".into())));
        let c = full.get("ben").expect("kept");
        assert_eq!((c.time, c.received, c.cog_derived), (5.0, 7.0, false));
        assert_eq!((c.record.vtype.as_str(), c.record.cog), ("auv", Some(45.0)));
        assert!(c.record.lat.is_some() && c.record.length == Some(3.0));
        // The second report's COG comes from the first position, in both modes' rule.
        let second = "NAME=ben,X=10,Y=5,SPD=1,HDG=45,TYPE=UUV,DEP=3,TIME=6";
        let prev = full.record("ben").cloned();
        full.process_report(second, 8.0, "").expect("accepted");
        let c = full.get("ben").expect("kept");
        assert!(c.cog_derived);
        assert_eq!(c.record.cog, Some(0.0));
        let rec = NodeRecord::parse(second).expect("parses");
        assert_eq!(derived_cog(prev.as_ref(), &rec), Some(0.0));
        assert_eq!(derived_cog(None, &rec), None);
        // Ownship is ignored; a nameless report is ignored as reported, refused completing.
        assert_eq!(raw.process_report("NAME=ABE,X=1,Y=1,TIME=1", 1.0, "abe"), Ok(None));
        assert_eq!(raw.process_report("X=1,Y=1,TIME=1", 1.0, "abe"), Ok(None));
        assert!(matches!(
            full.process_report("X=1,Y=1,TIME=1", 1.0, ""),
            Err(LedgerError::Rejected(Refusal::NoName))
        ));
        assert_eq!((raw.len(), full.len()), (1, 1));
    }
}
