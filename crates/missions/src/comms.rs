//! uFldNodeComms (shoreside relay of node reports between vehicles), sans IO, sim.md §5.
//!
//! Each iteration (2 Hz in the mission), for every vehicle that sent a new report since the
//! previous iteration, the latest ledger record (with COG, filled LAT/LON and LENGTH) is
//! re-serialized and posted as `NODE_REPORT_<RECEIVER>` to every other known vehicle that
//! passes: critical range (always sent) or [fresh receiver, range ≤ comms range × stealth ×
//! earange, same group if `groups`, not dropped, min report interval]. Vehicles silent for
//! 20 × stale_time are forgotten.
//!
//! Node messages (`NODE_MESSAGE` → `NODE_MESSAGE_<DEST>`) are relayed by
//! [`NodeComms::relay_messages`] with a [`MessageQueue`] (range without critical override,
//! receiver staleness, `max_msg_length`, `min_msg_interval`).
//!
//! Not modelled (deliberate): the viewer feeds NODE_REPORT_UNC and VIEW_COMMS_PULSE,
//! MEDIATED_MESSAGE acknowledgements, appcasts.

use std::collections::{BTreeMap, BTreeSet};

use behaviors::contact_ledger::ContactLedger;
pub use behaviors::contact_ledger::Refusal;
use behaviors::node_record::{double_to_string_x, NodeRecord, NodeRecordError};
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
    Rejected(#[from] Refusal),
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

/// What the relay keeps per vehicle besides the ledger's record.
#[derive(Debug, Clone, Default)]
struct Relay {
    /// The record's GROUP, upper case.
    group: String,
    /// A report came in since the last iteration.
    new: bool,
}

/// The shoreside relay. `R` drives `drop_percentage` (seeded).
#[derive(Debug, Clone)]
pub struct NodeComms<R> {
    cfg: CommsConfig,
    rng: R,
    /// The completing ledger, keyed by the upper-case name.
    entries: ContactLedger<Relay>,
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
            rng,
            entries: ContactLedger::completing(geo),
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
        self.entries.names()
    }

    /// NODE_REPORT / NODE_REPORT_LOCAL mail at `now`.
    pub fn handle_node_report(&mut self, report: &str, now: f64) -> Result<(), CommsError> {
        let rec = NodeRecord::parse(report)?;
        self.handle_node_record(rec, now)
    }

    /// Same for a parsed record.
    pub fn handle_node_record(&mut self, rec: NodeRecord, now: f64) -> Result<(), CommsError> {
        let uname = rec.name.to_ascii_uppercase();
        let e = self.entries.accept(uname, rec, now, Relay::default())?;
        e.data = Relay { group: e.record.group.to_ascii_uppercase(), new: true };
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
        let (ra, rb) = (&self.entries[a].record, &self.entries[b].record);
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
        if now - self.entries[receiver].received > self.cfg.stale_time {
            return false;
        }
        if let Some(cr) = self.cfg.comms_range {
            let stealth = self.stealth.get(sender).copied().unwrap_or(1.0);
            let earange = self.earange.get(receiver).copied().unwrap_or(1.0);
            if range > cr * stealth * earange {
                return false;
            }
        }
        if self.cfg.groups && self.entries[sender].data.group != self.entries[receiver].data.group {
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
            self.entries.retain(|_, e| now - e.received <= forget);
        }
        let names: Vec<String> = self.entries.names().map(str::to_string).collect();
        for s in &names {
            if !self.entries[s].data.new {
                continue;
            }
            self.buf.clear();
            self.entries[s].record.write_spec(&mut self.buf, false);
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
            e.data.new = false;
        }
    }

    /// One relay iteration returning the postings.
    pub fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let mut out = Vec::new();
        self.iterate_into(now, &mut out);
        out
    }
}

/// A node message (`NodeMessage`): `src_node=,dest_node=|dest_group=,var_name=,
/// string_val=|double_val=[,ack=true]`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeMessage {
    /// Sender.
    pub src_node: String,
    /// Destination name(s), colon-separated, or `all`.
    pub dest_node: String,
    /// Destination group (or `all`).
    pub dest_group: String,
    /// Variable to post on the receiver.
    pub var_name: String,
    /// String value (unquoted).
    pub string_val: Option<String>,
    /// Double value.
    pub double_val: Option<f64>,
    /// `ack=true` requested.
    pub ack: bool,
}

/// A malformed NODE_MESSAGE.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NodeMessageError {
    /// A field is not `key=value`, a double is not a number, or a key is unknown.
    #[error("NODE_MESSAGE {message:?}: {reason}")]
    Malformed {
        /// The message.
        message: String,
        /// Why.
        reason: String,
    },
    /// Missing source, destination or variable, or both a string and a double value.
    #[error(
        "NODE_MESSAGE {0:?} is invalid (needs src_node, dest_node|dest_group, var_name, one value)"
    )]
    Invalid(String),
}

impl NodeMessage {
    /// Parses a NODE_MESSAGE value (commas inside double quotes are kept).
    pub fn parse(s: &str) -> Result<Self, NodeMessageError> {
        let bad = |reason: String| NodeMessageError::Malformed { message: s.to_string(), reason };
        let mut m = NodeMessage::default();
        let mut inq = false;
        let mut start = 0;
        let mut parts = Vec::new();
        for (i, c) in s.char_indices() {
            match c {
                '"' => inq = !inq,
                ',' if !inq => {
                    parts.push(&s[start..i]);
                    start = i + 1;
                }
                _ => {}
            }
        }
        parts.push(&s[start..]);
        for part in parts {
            if part.trim().is_empty() {
                continue;
            }
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| bad(format!("field {part:?} is not key=value")))?;
            let v = v.trim();
            match k.trim().to_ascii_lowercase().as_str() {
                "src_node" => m.src_node = v.into(),
                "dest_node" => m.dest_node = v.into(),
                "dest_group" => m.dest_group = v.into(),
                "var_name" => m.var_name = v.into(),
                "string_val" => {
                    let u = if v.len() >= 2 && v.starts_with('"') && v.ends_with('"') {
                        &v[1..v.len() - 1]
                    } else {
                        v
                    };
                    m.string_val = Some(u.to_string());
                }
                "string_val_quoted" => {}
                "double_val" => {
                    m.double_val = Some(
                        v.parse::<f64>()
                            .ok()
                            .filter(|f| f.is_finite())
                            .ok_or_else(|| bad(format!("double_val {v:?} is not a number")))?,
                    )
                }
                "ack" => m.ack = v.eq_ignore_ascii_case("true"),
                other => return Err(bad(format!("unknown key {other:?}"))),
            }
        }
        if !m.valid() {
            return Err(NodeMessageError::Invalid(s.to_string()));
        }
        Ok(m)
    }

    /// MOOS `NodeMessage::valid()`.
    pub fn valid(&self) -> bool {
        !self.src_node.is_empty()
            && (!self.dest_node.is_empty() || !self.dest_group.is_empty())
            && !self.var_name.is_empty()
            && (self.string_val.as_deref().is_none_or(str::is_empty) || self.double_val.is_none())
    }

    /// Message length for `max_msg_length`: max(2, string length).
    pub fn length(&self) -> usize {
        self.string_val.as_ref().map_or(0, String::len).max(2)
    }

    /// The serialization uFldNodeComms relays (`NodeMessage::getSpec`; a string value with
    /// commas is quoted).
    pub fn spec(&self) -> String {
        let mut parts: Vec<String> = Vec::new();
        let mut push = |k: &str, v: &str| {
            if !v.is_empty() {
                parts.push(format!("{k}={v}"));
            }
        };
        push("src_node", &self.src_node);
        push("dest_node", &self.dest_node);
        push("dest_group", &self.dest_group);
        push("var_name", &self.var_name);
        if let Some(d) = self.double_val {
            parts.push(format!("double_val={}", double_to_string_x(d, 6)));
        }
        if let Some(s) = &self.string_val {
            if s.contains(',') {
                parts.push(format!("string_val=\"{s}\""));
            } else if !s.is_empty() {
                parts.push(format!("string_val={s}"));
            }
        }
        if self.ack {
            parts.push("ack=true".into());
        }
        parts.join(",")
    }

    /// What the receiving vehicle's uFldMessageHandler posts: `var_name = value`.
    pub fn posting(&self) -> Posting {
        match self.double_val {
            Some(d) => Posting::num(self.var_name.clone(), d),
            None => {
                Posting::str(self.var_name.clone(), self.string_val.clone().unwrap_or_default())
            }
        }
    }
}

/// Node-message relay settings (uFldNodeComms `min_msg_interval`, `max_msg_length`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MessageConfig {
    /// Minimum seconds between relayed messages of one source (30; mission 0).
    pub min_msg_interval: f64,
    /// Maximum message length (1000; 0 = unlimited).
    pub max_msg_length: usize,
}

impl Default for MessageConfig {
    fn default() -> Self {
        Self { min_msg_interval: 30.0, max_msg_length: 1000 }
    }
}

/// Counters of messages not relayed (never silent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MessageBlocks {
    /// Receiver never heard from or stale.
    pub stale: u32,
    /// Sent again before min_msg_interval.
    pub too_quick: u32,
    /// Longer than max_msg_length.
    pub too_long: u32,
    /// Out of range.
    pub too_far: u32,
    /// Destination unknown.
    pub unknown_dest: u32,
}

impl<R: Rng> NodeComms<R> {
    /// Relays the queued messages at `now` (call in the same iteration as
    /// [`NodeComms::iterate_into`]); appends `NODE_MESSAGE_<DEST>` postings.
    pub fn relay_messages(&mut self, now: f64, queue: &mut MessageQueue, out: &mut Vec<Posting>) {
        let pending = std::mem::take(&mut queue.pending);
        let mut allowed: BTreeMap<String, bool> = BTreeMap::new();
        for m in pending {
            let src = m.src_node.to_ascii_uppercase();
            let ok_interval = *allowed.entry(src.clone()).or_insert_with(|| {
                let last = queue.last_sent.get(&src).copied();
                let ok = last.is_none_or(|t| now - t >= queue.cfg.min_msg_interval);
                if ok {
                    queue.last_sent.insert(src.clone(), now);
                }
                ok
            });
            if !ok_interval {
                queue.blocks.too_quick += 1;
                continue;
            }
            if queue.cfg.max_msg_length > 0 && m.length() > queue.cfg.max_msg_length {
                queue.blocks.too_long += 1;
                continue;
            }
            let mut dests: BTreeSet<String> = m
                .dest_node
                .to_ascii_uppercase()
                .split(':')
                .map(|d| d.trim().to_string())
                .filter(|d| !d.is_empty())
                .collect();
            let all = dests.contains("ALL") || m.dest_group.eq_ignore_ascii_case("all");
            if !m.dest_group.is_empty() || all {
                dests.remove("ALL");
                for (n, e) in self.entries.iter() {
                    // Deviation: group names compared case-insensitively.
                    if all || e.data.group.eq_ignore_ascii_case(&m.dest_group) {
                        dests.insert(n.to_string());
                    }
                }
            }
            let spec = m.spec();
            for d in dests {
                if d == src {
                    continue;
                }
                let Some(dest) = self.entries.get(&d) else {
                    queue.blocks.unknown_dest += 1;
                    continue;
                };
                if now - dest.received > self.cfg.stale_time || !self.entries.contains(&src) {
                    queue.blocks.stale += 1;
                    continue;
                }
                if self.cfg.mode == CommsMode::Faithful {
                    if let Some(cr) = self.cfg.comms_range {
                        let stealth = self.stealth.get(&src).copied().unwrap_or(1.0);
                        let earange = self.earange.get(&d).copied().unwrap_or(1.0);
                        if self.range(&src, &d) > cr * stealth * earange {
                            queue.blocks.too_far += 1;
                            continue;
                        }
                    }
                }
                out.push(Posting::str(format!("NODE_MESSAGE_{d}"), spec.clone()));
            }
        }
    }
}

/// Pending node messages and the per-source relay state.
#[derive(Debug, Clone, Default)]
pub struct MessageQueue {
    cfg: MessageConfig,
    pending: Vec<NodeMessage>,
    last_sent: BTreeMap<String, f64>,
    blocks: MessageBlocks,
}

impl MessageQueue {
    /// A queue with the given settings.
    pub fn new(cfg: MessageConfig) -> Self {
        Self { cfg, ..Self::default() }
    }

    /// NODE_MESSAGE mail: parsed and queued for the next relay iteration.
    ///
    /// Deviation: the original keeps only the latest message per source between two
    /// iterations (earlier ones are silently lost); we queue them all.
    pub fn handle_node_message(&mut self, msg: &str) -> Result<(), NodeMessageError> {
        let m = NodeMessage::parse(msg)?;
        self.pending.push(m);
        Ok(())
    }

    /// Messages not relayed so far, by reason.
    pub fn blocks(&self) -> MessageBlocks {
        self.blocks
    }
}
