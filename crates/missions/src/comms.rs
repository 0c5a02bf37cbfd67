//! uFldNodeComms (shoreside relay of node reports between vehicles), sans IO, sim.md §5.
//!
//! Each iteration (2 Hz in the mission), for every vehicle that sent a new report since the
//! previous iteration, the latest ledger record (with COG, filled LAT/LON and LENGTH) is
//! re-serialized and posted as `NODE_REPORT_<RECEIVER>` to every other known vehicle that
//! passes: critical range (always sent) or [fresh receiver, range ≤ comms range × stealth ×
//! earange, same group if `groups`, not dropped, min report interval]. Vehicles silent for
//! 20 × stale_time are forgotten.
//!
//! Not modelled (deliberate): NODE_MESSAGE relaying, the viewer feeds NODE_REPORT_UNC and
//! VIEW_COMMS_PULSE, appcasts.

use std::collections::BTreeMap;

use behaviors::geom::rel_ang;
use behaviors::node_record::{NodeRecord, NodeRecordError};
use rand::Rng;
use thiserror::Error;

use crate::geodesy::Geodesy;
use crate::posting::{tok_string_parse, Posting};

/// A report or setting the relay rejects.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CommsError {
    /// Unparseable report.
    #[error("node comms: unparseable NODE_REPORT: {0}")]
    Parse(#[from] NodeRecordError),
    /// Report without name/time/position (ledger acceptance rule), or an auv/glider without
    /// depth.
    #[error("node comms: NODE_REPORT rejected by the ledger: {0}")]
    Rejected(String),
    /// Malformed UNC_STEALTH / UNC_EARANGE.
    #[error("node comms: bad {var} value {value:?}")]
    BadSetting {
        /// Variable.
        var: &'static str,
        /// Value.
        value: String,
    },
}

/// Relay mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommsMode {
    /// The uFldNodeComms criteria (default).
    Faithful,
    /// Every new report to every other vehicle (fast training).
    Ideal,
}

/// Configuration (`Default` = the app's defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct CommsConfig {
    /// `comms_range` (100); `None` = unlimited (`nolimit` or negative); 0 = never.
    pub comms_range: Option<f64>,
    /// `critical_range` (30): always delivered within it.
    pub critical_range: f64,
    /// `stale_time` (5 s): receivers not heard from for longer get nothing.
    pub stale_time: f64,
    /// `groups` (false): only within the same group.
    pub groups: bool,
    /// `drop_percentage` (0..100).
    pub drop_percentage: f64,
    /// `min_rpt_interval` (−1 = off), seconds between reports to the same receiver.
    pub min_rpt_interval: f64,
    /// Relay mode.
    pub mode: CommsMode,
}

impl Default for CommsConfig {
    fn default() -> Self {
        Self {
            comms_range: Some(100.0),
            critical_range: 30.0,
            stale_time: 5.0,
            groups: false,
            drop_percentage: 0.0,
            min_rpt_interval: -1.0,
            mode: CommsMode::Faithful,
        }
    }
}

impl CommsConfig {
    /// The alpha_learn shoreside: comms_range 500, critical_range 40.
    pub fn mission() -> Self {
        Self { comms_range: Some(500.0), critical_range: 40.0, ..Self::default() }
    }
}

#[derive(Debug, Clone)]
struct Entry {
    rec: NodeRecord,
    group: String,
    time_rcvd: f64,
    new: bool,
}

/// Ledger-style completion of a received record (sim.md §4.3): COG from the previous record
/// (identical positions give 0; the first record uses its heading) unless the report has
/// COG; LAT/LON or X/Y filled from the geodesy; type fixed; missing/zero LENGTH defaulted.
/// Returns an error for records the ledger rejects.
pub fn ledger_complete(
    mut rec: NodeRecord,
    prev: Option<&NodeRecord>,
    geo: &Geodesy,
) -> Result<NodeRecord, String> {
    if rec.name.is_empty() {
        return Err("no NAME".into());
    }
    if rec.time.is_none() {
        return Err(format!("{}: no TIME", rec.name));
    }
    if !rec.has_xy() && !rec.has_latlon() {
        return Err(format!("{}: neither X,Y nor LAT,LON", rec.name));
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
        return Err(format!("{}: {t} without depth", rec.name));
    }
    if rec.length.is_none_or(|l| l == 0.0) {
        if let Some(l) = NodeRecord::default_length_for_type(&rec.vtype) {
            rec.length = Some(l);
        }
    }
    if rec.cog.is_none() {
        rec.cog = match prev {
            Some(p) if p.has_xy() => Some(rel_ang(
                p.x.unwrap_or(0.0),
                p.y.unwrap_or(0.0),
                rec.x.unwrap_or(0.0),
                rec.y.unwrap_or(0.0),
            )),
            _ => rec.heading,
        };
    }
    Ok(rec)
}

/// The shoreside relay. `R` drives `drop_percentage` (seeded).
#[derive(Debug, Clone)]
pub struct NodeComms<R> {
    cfg: CommsConfig,
    geo: Geodesy,
    rng: R,
    entries: BTreeMap<String, Entry>,
    stealth: BTreeMap<String, f64>,
    earange: BTreeMap<String, f64>,
    last_sent: BTreeMap<(String, String), f64>,
    reports_sent: u64,
    reports_rcvd: u64,
    buf: String,
}

impl<R: Rng> NodeComms<R> {
    /// A relay with the given configuration, geodesy (for LAT/LON fill) and RNG.
    pub fn new(cfg: CommsConfig, geo: Geodesy, rng: R) -> Self {
        Self {
            cfg,
            geo,
            rng,
            entries: BTreeMap::new(),
            stealth: BTreeMap::new(),
            earange: BTreeMap::new(),
            last_sent: BTreeMap::new(),
            reports_sent: 0,
            reports_rcvd: 0,
            buf: String::with_capacity(256),
        }
    }

    /// Configuration.
    pub fn config(&self) -> &CommsConfig {
        &self.cfg
    }

    /// Reports received / sent so far.
    pub fn counts(&self) -> (u64, u64) {
        (self.reports_rcvd, self.reports_sent)
    }

    /// Known vehicles (upper-case names).
    pub fn vehicles(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    /// NODE_REPORT / NODE_REPORT_LOCAL mail at `now`.
    pub fn handle_node_report(&mut self, report: &str, now: f64) -> Result<(), CommsError> {
        let rec = NodeRecord::parse(report)?;
        self.handle_node_record(rec, now)
    }

    /// Same for a parsed record.
    pub fn handle_node_record(&mut self, rec: NodeRecord, now: f64) -> Result<(), CommsError> {
        let uname = rec.name.to_ascii_uppercase();
        let prev = self.entries.get(&uname).map(|e| &e.rec);
        let rec = ledger_complete(rec, prev, &self.geo).map_err(CommsError::Rejected)?;
        let group = rec.group.to_ascii_uppercase();
        self.entries.insert(uname, Entry { rec, group, time_rcvd: now, new: true });
        self.reports_rcvd += 1;
        Ok(())
    }

    /// UNC_STEALTH = `vname=<v>,stealth=<s>` (clipped to [0.1, 1]).
    pub fn handle_stealth(&mut self, value: &str) -> Result<(), CommsError> {
        let bad = || CommsError::BadSetting { var: "UNC_STEALTH", value: value.to_string() };
        let v = tok_string_parse(value, "vname").filter(|v| !v.is_empty()).ok_or_else(bad)?;
        let s: f64 = tok_string_parse(value, "stealth")
            .and_then(|s| s.parse().ok())
            .filter(|s: &f64| s.is_finite())
            .ok_or_else(bad)?;
        self.stealth.insert(v.to_ascii_uppercase(), s.clamp(0.1, 1.0));
        Ok(())
    }

    /// UNC_EARANGE = `vname=<v>,earange=<e>` (clipped to [1, 10]).
    pub fn handle_earange(&mut self, value: &str) -> Result<(), CommsError> {
        let bad = || CommsError::BadSetting { var: "UNC_EARANGE", value: value.to_string() };
        let v = tok_string_parse(value, "vname").filter(|v| !v.is_empty()).ok_or_else(bad)?;
        let e: f64 = tok_string_parse(value, "earange")
            .or_else(|| tok_string_parse(value, "earrange"))
            .and_then(|s| s.parse().ok())
            .filter(|s: &f64| s.is_finite())
            .ok_or_else(bad)?;
        self.earange.insert(v.to_ascii_uppercase(), e.clamp(1.0, 10.0));
        Ok(())
    }

    fn range(&self, a: &str, b: &str) -> f64 {
        let (ra, rb) = (&self.entries[a].rec, &self.entries[b].rec);
        (ra.x.unwrap_or(0.0) - rb.x.unwrap_or(0.0)).hypot(ra.y.unwrap_or(0.0) - rb.y.unwrap_or(0.0))
    }

    /// Decides whether `receiver` gets `sender`'s report at `now` (sim.md §5 criteria).
    fn should_send(&mut self, sender: &str, receiver: &str, now: f64) -> bool {
        if self.cfg.mode == CommsMode::Ideal {
            return true;
        }
        let range = self.range(sender, receiver);
        if range <= self.cfg.critical_range {
            return true;
        }
        if now - self.entries[receiver].time_rcvd > self.cfg.stale_time {
            return false;
        }
        if let Some(cr) = self.cfg.comms_range {
            let stealth = self.stealth.get(sender).copied().unwrap_or(1.0);
            let earange = self.earange.get(receiver).copied().unwrap_or(1.0);
            if range > cr * stealth * earange {
                return false;
            }
        }
        if self.cfg.groups && self.entries[sender].group != self.entries[receiver].group {
            return false;
        }
        if self.cfg.drop_percentage > 0.0
            && self.rng.gen::<f64>() * 100.0 < self.cfg.drop_percentage
        {
            return false;
        }
        if self.cfg.min_rpt_interval > 0.0 {
            let key = (sender.to_string(), receiver.to_string());
            if let Some(&t) = self.last_sent.get(&key) {
                if now - t < self.cfg.min_rpt_interval {
                    return false;
                }
            }
            self.last_sent.insert(key, now);
        }
        true
    }

    /// One relay iteration at `now`; appends `NODE_REPORT_<RECEIVER>` postings to `out`
    /// (reusing its capacity).
    pub fn iterate_into(&mut self, now: f64, out: &mut Vec<Posting>) {
        let forget = 20.0 * self.cfg.stale_time;
        if forget > 0.0 {
            self.entries.retain(|_, e| now - e.time_rcvd <= forget);
        }
        let names: Vec<String> = self.entries.keys().cloned().collect();
        for s in &names {
            if !self.entries[s].new {
                continue;
            }
            self.buf.clear();
            self.entries[s].rec.write_spec(&mut self.buf, false);
            for r in &names {
                if r == s {
                    continue;
                }
                if self.should_send(s, r, now) {
                    out.push(Posting::str(format!("NODE_REPORT_{r}"), self.buf.clone()));
                    self.reports_sent += 1;
                }
            }
        }
        for e in self.entries.values_mut() {
            e.new = false;
        }
    }

    /// One relay iteration returning the postings.
    pub fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let mut out = Vec::new();
        self.iterate_into(now, &mut out);
        out
    }
}
