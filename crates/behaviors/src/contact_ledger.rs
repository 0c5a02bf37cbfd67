//! The helm's contact ledger: the latest node report per vehicle (MOOS-IvP `ContactLedger`,
//! reduced to what the helm itself needs: presence, staleness, group/type). Extrapolation for
//! behaviors lives in [`crate::extrapolation`].

use std::collections::BTreeMap;

use crate::node_record::{NodeRecord, NodeRecordError};

/// One contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// The latest report.
    pub record: NodeRecord,
    /// Time stamp used for staleness: the report's `TIME` if given, else the receipt time.
    pub time: f64,
    /// Helm buffer time when the report was received.
    pub received: f64,
}

/// Latest report per contact name (case-sensitive names).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactLedger {
    contacts: BTreeMap<String, Contact>,
}

impl ContactLedger {
    /// Record a node report. Reports from ownship (name equal to the community,
    /// case-insensitive) are ignored (`Ok(None)`).
    pub fn process_report(
        &mut self,
        report: &str,
        now: f64,
        ownship: &str,
    ) -> Result<Option<String>, NodeRecordError> {
        let record = NodeRecord::parse(report)?;
        if record.name.is_empty() || record.name.eq_ignore_ascii_case(ownship) {
            return Ok(None);
        }
        let name = record.name.clone();
        let time = record.time.unwrap_or(now);
        self.contacts.insert(name.clone(), Contact { record, time, received: now });
        Ok(Some(name))
    }

    /// Insert or replace a contact directly (in-process simulations).
    pub fn insert(&mut self, record: NodeRecord, time: f64) {
        self.contacts.insert(record.name.clone(), Contact { record, time, received: time });
    }

    /// Whether the contact is present.
    pub fn contains(&self, name: &str) -> bool {
        self.contacts.contains_key(name)
    }

    /// The contact.
    pub fn get(&self, name: &str) -> Option<&Contact> {
        self.contacts.get(name)
    }

    /// Contact names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.contacts.keys().map(String::as_str)
    }

    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.contacts.len()
    }

    /// True without contacts.
    pub fn is_empty(&self) -> bool {
        self.contacts.is_empty()
    }

    /// Group and type of a contact (empty if unknown).
    pub fn group_type(&self, name: &str) -> (String, String) {
        match self.contacts.get(name) {
            Some(c) => (c.record.group.clone(), c.record.vtype.clone()),
            None => (String::new(), String::new()),
        }
    }

    /// Remove contacts older than `max_age`; contacts named in `keep` (a behavior still
    /// reasons about them) get `factor * max_age`.
    pub fn clear_stale(&mut self, now: f64, max_age: f64, keep: &[String], factor: f64) {
        self.contacts.retain(|name, c| {
            let limit = if keep.iter().any(|k| k == name) { max_age * factor } else { max_age };
            now - c.time <= limit
        });
    }
}
