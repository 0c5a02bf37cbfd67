//! The receiving side of node reports: a contact ledger (lib_contacts `ContactLedger`
//! acceptance rules, sim.md §4.3) keyed by vehicle name, keeping the report's TIME and the
//! local receive time separately, with COG/LAT-LON/LENGTH completion and the helm-style
//! extrapolation (behaviors.md §3.3).

use std::collections::BTreeMap;

use behaviors::extrapolation::{extrapolate_fix, ContactFix, LedgerExtrapolation};
use behaviors::node_record::{NodeRecord, NodeRecordError};
use thiserror::Error;

use crate::comms::ledger_complete;
use crate::geodesy::Geodesy;

/// A report the ledger rejects.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LedgerError {
    /// Unparseable report.
    #[error("ledger: unparseable NODE_REPORT: {0}")]
    Parse(#[from] NodeRecordError),
    /// Acceptance rule failed (no NAME / TIME / position, auv or glider without depth).
    #[error("ledger: NODE_REPORT rejected: {0}")]
    Rejected(#[from] crate::comms::Refusal),
}

/// One ledger entry.
#[derive(Debug, Clone, PartialEq)]
pub struct LedgerEntry {
    /// The completed record (COG, LAT/LON or X/Y, fixed type, default length).
    pub record: NodeRecord,
    /// Local (receiver) MOOS time of arrival.
    pub recv_time: f64,
    /// Whether the record's COG was derived from a previous report (false for the first
    /// report, whose COG is its heading, or when the report carried COG itself).
    pub cog_derived: bool,
}

/// Contact ledger of received node reports.
#[derive(Debug, Clone)]
pub struct NodeLedger {
    geo: Geodesy,
    extrap: LedgerExtrapolation,
    entries: BTreeMap<String, LedgerEntry>,
}

impl NodeLedger {
    /// A ledger with the given geodesy and the default helm extrapolation (min age 0.1 s,
    /// decay 15,30, along COG).
    pub fn new(geo: Geodesy) -> Self {
        Self { geo, extrap: LedgerExtrapolation::default(), entries: BTreeMap::new() }
    }

    /// Same with a custom extrapolation configuration.
    pub fn with_extrapolation(geo: Geodesy, extrap: LedgerExtrapolation) -> Self {
        Self { geo, extrap, entries: BTreeMap::new() }
    }

    /// Processes a NODE_REPORT string received at local time `now`; returns the name.
    pub fn process_report(&mut self, report: &str, now: f64) -> Result<String, LedgerError> {
        let rec = NodeRecord::parse(report)?;
        self.process_record(rec, now)
    }

    /// Processes a parsed record received at `now`; returns the name.
    pub fn process_record(&mut self, rec: NodeRecord, now: f64) -> Result<String, LedgerError> {
        let had_cog = rec.cog.is_some();
        let prev = self.entries.get(&rec.name).map(|e| &e.record);
        let cog_derived = !had_cog && prev.is_some_and(NodeRecord::has_xy);
        let rec = ledger_complete(rec, prev, &self.geo)?;
        let name = rec.name.clone();
        self.entries.insert(name.clone(), LedgerEntry { record: rec, recv_time: now, cog_derived });
        Ok(name)
    }

    /// The entry for `name`.
    pub fn get(&self, name: &str) -> Option<&LedgerEntry> {
        self.entries.get(name)
    }

    /// All entries by name.
    pub fn entries(&self) -> &BTreeMap<String, LedgerEntry> {
        &self.entries
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if empty.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Removes a contact.
    pub fn remove(&mut self, name: &str) -> Option<LedgerEntry> {
        self.entries.remove(name)
    }

    /// Position of `name` extrapolated to `now` (along COG with decay), or `None` if unknown.
    pub fn position_at(&self, name: &str, now: f64) -> Option<(f64, f64)> {
        let e = self.entries.get(name)?;
        let r = &e.record;
        let fix = ContactFix {
            x: r.x.unwrap_or(0.0),
            y: r.y.unwrap_or(0.0),
            heading: r.heading.unwrap_or(0.0),
            speed: r.speed.unwrap_or(0.0),
            time: r.time.unwrap_or(0.0),
        };
        let cog = if e.cog_derived || r.cog.is_some() { r.cog } else { None };
        Some(extrapolate_fix(&fix, cog, now, &self.extrap))
    }

    /// Removes and returns the contacts older than `max_age`, measured from the report TIME
    /// (`by_report_time`) or from the local receive time.
    pub fn retire_older_than(
        &mut self,
        now: f64,
        max_age: f64,
        by_report_time: bool,
    ) -> Vec<String> {
        let old: Vec<String> = self
            .entries
            .iter()
            .filter(|(_, e)| {
                let t = if by_report_time { e.record.time.unwrap_or(0.0) } else { e.recv_time };
                now - t > max_age
            })
            .map(|(n, _)| n.clone())
            .collect();
        for n in &old {
            self.entries.remove(n);
        }
        old
    }
}
