//! The DB's state and message semantics (spec §7, §8, §11, §12), without any I/O.
//!
//! All of it sits behind one `std::sync::Mutex` held only for the synchronous processing of a
//! packet, never across an `.await`. Output goes to per-client [`Outbox`]es.

use std::collections::{BTreeSet, HashMap, HashSet};
use std::sync::Arc;

use bytes::Bytes;
use tracing::{debug, info, warn};

use super::outbox::Outbox;
use super::text::{time_of_day, wildcard_match};
use super::DbConfig;
use crate::codec::{
    duplicate_name_reason, format_interval, poison_message, DataType, Handshake, Message, MsgType,
    Packet, Welcome, WildcardSpec,
};

/// The DB's own variables, in refresh order (§12), with their types.
pub(crate) const DB_VARS: &[(&str, DataType)] = &[
    ("DB_TIME", DataType::Double),
    ("DB_UPTIME", DataType::Double),
    ("DB_CLIENTS", DataType::String),
    ("DB_VARSUMMARY", DataType::String),
    ("DB_QOS", DataType::String),
    ("DB_RWSUMMARY", DataType::String),
    ("DB_EVENT", DataType::String),
];

/// Bound on the held mail of a legacy (polling) client.
const MAX_HELD: usize = 65_536;

#[derive(Debug)]
struct Sub {
    interval: f64,
    last_sent: f64,
}

#[derive(Debug)]
struct Var {
    data_type: DataType,
    written: bool,
    dval: f64,
    sval: Bytes,
    source: Bytes,
    source_aux: Bytes,
    community: Bytes,
    /// Poster's time stamp of the last write.
    time: f64,
    /// DB time of the last write.
    written_time: f64,
    write_count: u64,
    /// Estimated write frequency, Hz (exponential average).
    freq: f64,
    subscribers: HashMap<Bytes, Sub>,
    /// Everyone who ever wrote it (wildcard app patterns are matched against all of them).
    writers: HashSet<Bytes>,
}

impl Var {
    fn new(data_type: DataType) -> Self {
        Self {
            data_type,
            written: false,
            dval: -1.0,
            sval: Bytes::new(),
            source: Bytes::new(),
            source_aux: Bytes::new(),
            community: Bytes::new(),
            time: -1.0,
            written_time: -1.0,
            write_count: 0,
            freq: 0.0,
            subscribers: HashMap::new(),
            writers: HashSet::new(),
        }
    }

    /// Mail carrying the stored value (§7.1).
    fn as_mail(&self, key: &Bytes) -> Message {
        Message {
            kind: MsgType::Notify,
            data_type: self.data_type,
            id: -1,
            source: self.source.clone(),
            source_aux: self.source_aux.clone(),
            community: self.community.clone(),
            key: key.clone(),
            time: self.time,
            dval: if self.data_type == DataType::Double { self.dval } else { -1.0 },
            dval2: -1.0,
            sval: self.sval.clone(),
        }
    }
}

/// What a name has registered and published (kept per *name*, since the DB takes identities
/// from the `source` field, §8.1).
#[derive(Debug, Default)]
struct NameRec {
    subscribed: BTreeSet<Bytes>,
    filters: Vec<WildcardSpec>,
}

#[derive(Debug, Default)]
struct Qos {
    count: u64,
    recent: f64,
    max: f64,
    min: f64,
    sum: f64,
}

#[derive(Debug)]
struct Conn {
    id: u64,
    outbox: Arc<Outbox>,
    asynchronous: bool,
    /// Held mail of a legacy (synchronous) client, sent with its next reply (§13).
    held: Vec<Message>,
    write_spacing: f64,
    qos: Qos,
}

/// Outcome of a handshake.
pub(crate) enum Admission {
    /// Welcome queued; the connection is live under this name.
    Welcome { name: Bytes },
    /// Poison packet to send before closing.
    Poison(Packet, String),
}

/// The DB state.
pub(crate) struct Core {
    cfg: Arc<DbConfig>,
    community: Bytes,
    db_name: Bytes,
    start_time: f64,
    vars: HashMap<Bytes, Var>,
    names: HashMap<Bytes, NameRec>,
    conns: HashMap<Bytes, Conn>,
    last_refresh: f64,
}

fn now_unix() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

impl Core {
    pub fn new(cfg: Arc<DbConfig>) -> Self {
        let community = Bytes::from(cfg.community.clone());
        let db_name = Bytes::from(format!("MOOSDB_{}", cfg.community));
        let mut core = Self {
            cfg,
            community,
            db_name,
            start_time: 0.0,
            vars: HashMap::new(),
            names: HashMap::new(),
            conns: HashMap::new(),
            last_refresh: 0.0,
        };
        let now = core.now();
        core.start_time = now;
        core.last_refresh = now;
        // Deviation (spec §12 "startup quirk"): the C++ DB creates its variables before reading
        // the mission file, so until their first write they show source `MOOSDB#1` and community
        // `#1`, and DB_CLIENTS starts as a double. We create them with the final source,
        // community and type: nothing that worked against the C++ DB depends on the stale
        // names, and a consistent identity is less surprising.
        for (name, ty) in DB_VARS {
            let mut v = Var::new(*ty);
            v.source = core.db_name.clone();
            v.community = core.community.clone();
            v.dval = now;
            core.vars.insert(Bytes::from_static(name.as_bytes()), v);
        }
        core
    }

    /// DB MOOS time: Unix time × warp (the DB's skew is 0, §10).
    pub fn now(&self) -> f64 {
        now_unix() * self.cfg.time_warp
    }

    /// Admits a handshaken client (§6.3 steps 4-8).
    pub fn admit(&mut self, conn_id: u64, hs: &Handshake, outbox: Arc<Outbox>) -> Admission {
        let now = self.now();
        if self.conns.contains_key(&hs.name) {
            let reason = duplicate_name_reason(&hs.name);
            let text = String::from_utf8_lossy(&reason).into_owned();
            return Admission::Poison(Packet::single(poison_message(reason, now)), text);
        }
        // Deviation (spec §6.3 step 1): no deliberate 100 ms pause before the welcome; the
        // skew we report is the plain clock difference.
        let welcome = Welcome {
            hostname: Bytes::from(self.cfg.hostname.clone()),
            community: self.community.clone(),
            time: now,
            skew: now - hs.time,
            asynchronous: true,
        };
        // The welcome is queued before the client becomes visible, so it is the first packet.
        outbox.push(welcome.message(), true);
        let write_spacing = self
            .cfg
            .response
            .iter()
            .find(|r| wildcard_match(r.pattern.as_bytes(), &hs.name))
            .map(|r| r.spacing)
            .unwrap_or(0.0);
        self.conns.insert(
            hs.name.clone(),
            Conn {
                id: conn_id,
                outbox,
                asynchronous: hs.asynchronous,
                held: Vec::new(),
                write_spacing,
                qos: Qos::default(),
            },
        );
        debug!(client = %String::from_utf8_lossy(&hs.name), conn = conn_id, asynchronous = hs.asynchronous, "client connected");
        let mut ev = b"connected=".to_vec();
        ev.extend_from_slice(&hs.name);
        self.publish_db("DB_EVENT", None, Some(Bytes::from(ev)), now);
        // The client list changed: refresh the DB variables now (the C++ DB refreshes on the
        // next packet once 2 s have passed, which on a running DB is usually at once).
        self.refresh();
        Admission::Welcome { name: hs.name.clone() }
    }

    /// Removes a connection (§6.7): its subscriptions, filters, held mail and name.
    pub fn remove(&mut self, conn_id: u64, name: &Bytes, reason: &str) {
        match self.conns.get(name) {
            Some(c) if c.id == conn_id => {}
            _ => return,
        }
        self.conns.remove(name);
        if let Some(rec) = self.names.get_mut(name) {
            // Subscriptions and filters go; what it published stays in the variables' writer
            // lists (as in the C++ DB).
            rec.filters.clear();
            for key in std::mem::take(&mut rec.subscribed) {
                if let Some(v) = self.vars.get_mut(&key) {
                    v.subscribers.remove(name);
                }
            }
        }
        debug!(client = %String::from_utf8_lossy(name), conn = conn_id, reason, "client disconnected");
        let now = self.now();
        let mut ev = b"disconnected=".to_vec();
        ev.extend_from_slice(name);
        self.publish_db("DB_EVENT", None, Some(Bytes::from(ev)), now);
    }

    /// Processes one packet from the connection `name` (§6.6, §16.5-7).
    pub fn handle_packet(&mut self, name: &Bytes, packet: Packet) {
        let now = self.now();
        let Some(conn) = self.conns.get_mut(name) else {
            return;
        };
        let asynchronous = conn.asynchronous;
        let outbox = conn.outbox.clone();
        if !asynchronous {
            // Legacy client: every reply starts with a NULL message carrying DB time (§13).
            outbox.push(Message::null_with_time(now), true);
        }
        let mut first = true;
        let mut replies = Vec::new();
        for msg in packet.messages {
            let is_first = std::mem::replace(&mut first, false);
            match msg.kind {
                MsgType::Timing if is_first => self.timing(name, &msg, now, &outbox),
                MsgType::Notify => self.notify(msg, now),
                MsgType::Register => self.register(&msg, now),
                MsgType::Unregister => self.unregister(&msg),
                MsgType::WildcardRegister => self.wildcard(&msg, now, true),
                MsgType::WildcardUnregister => self.wildcard(&msg, now, false),
                MsgType::ServerRequest => self.server_request(name, &msg, now, &mut replies),
                other => debug!(?other, "ignored message type"),
            }
        }
        if let Some(conn) = self.conns.get_mut(name) {
            for m in conn.held.drain(..) {
                outbox.push(m, false);
            }
        }
        for r in replies {
            outbox.push(r, false);
        }
        self.maybe_refresh();
    }

    fn timing(&mut self, name: &Bytes, msg: &Message, now: f64, outbox: &Outbox) {
        let Some(conn) = self.conns.get_mut(name) else {
            return;
        };
        outbox.push(msg.timing_echo(now, conn.write_spacing), true);
        let lat = (now - msg.time) * 1000.0;
        let q = &mut conn.qos;
        if q.count == 0 {
            q.max = lat;
            q.min = lat;
        } else {
            q.max = q.max.max(lat);
            q.min = q.min.min(lat);
        }
        q.count += 1;
        q.recent = lat;
        q.sum += lat;
        let warn_ms = self.cfg.warning_latency_ms;
        if lat > warn_ms {
            debug!(client = %String::from_utf8_lossy(name), latency_ms = lat, "timing latency above warning threshold");
        }
    }

    /// Delivers `msg` to subscriber `who` (or holds it for a legacy client).
    ///
    /// A subscription filed under a name with no live connection (a register whose `source`
    /// names someone else, §8.1) receives nothing: we do not hold mail for absent names.
    fn deliver(conns: &mut HashMap<Bytes, Conn>, who: &Bytes, msg: Message) {
        if let Some(c) = conns.get_mut(who) {
            if c.asynchronous {
                c.outbox.push(msg, false);
            } else if c.held.len() >= MAX_HELD {
                c.outbox.close(format!(
                    "legacy client holds {MAX_HELD} undelivered messages (not polling)"
                ));
            } else {
                c.held.push(msg);
            }
        }
    }

    fn notify(&mut self, mut msg: Message, now: f64) {
        if msg.community.is_empty() {
            msg.community = self.community.clone();
        }
        msg.kind = MsgType::Notify;
        let key = msg.key.clone();
        let var = self.vars.entry(key.clone()).or_insert_with(|| Var::new(DataType::NotSet));
        if var.data_type != DataType::NotSet && var.data_type != msg.data_type {
            warn!(
                var = %String::from_utf8_lossy(&key),
                source = %String::from_utf8_lossy(&msg.source),
                have = %(var.data_type.as_u8() as char),
                got = %(msg.data_type.as_u8() as char),
                "write with a different data type dropped (type lock)"
            );
            return;
        }
        var.data_type = msg.data_type;
        if var.written && now > var.written_time {
            let inst = 1.0 / (now - var.written_time);
            var.freq = if var.write_count < 2 { inst } else { 0.9 * var.freq + 0.1 * inst };
        }
        var.written = true;
        var.dval = msg.dval;
        var.sval = msg.sval.clone();
        var.source = msg.source.clone();
        var.source_aux = msg.source_aux.clone();
        var.community = msg.community.clone();
        var.time = msg.time;
        var.written_time = now;
        var.write_count += 1;
        // Steady state (a known writer) costs one set lookup here; bookkeeping and wildcard
        // matching happen only when somebody writes this variable for the first time.
        if !var.writers.contains(&msg.source) {
            var.writers.insert(msg.source.clone());
            self.apply_filters_on_new_writer(&key, &msg.source);
        }
        let Some(var) = self.vars.get_mut(&key) else {
            return;
        };
        for (who, sub) in var.subscribers.iter_mut() {
            if sub.interval > 0.0 && now - sub.last_sent < sub.interval {
                continue;
            }
            sub.last_sent = now;
            Self::deliver(&mut self.conns, who, msg.clone());
        }
    }

    /// Deviation (spec §7.3): the C++ DB checks wildcard app patterns only against the writer
    /// of a variable's *first* write, so a filter for app B never picks up X if A created X.
    /// We check each writer the first time it writes the variable, so B's first write of X
    /// subscribes B's followers. (Filters added later are applied to existing variables at
    /// registration, against all their past writers.) A consequence: after an explicit `'U'`
    /// of a variable that one of its filters matches, a *new* writer of it re-subscribes the
    /// client.
    fn apply_filters_on_new_writer(&mut self, key: &Bytes, writer: &Bytes) {
        let Some(var) = self.vars.get_mut(key) else {
            return;
        };
        let mut matches = Vec::new();
        for (client, rec) in &self.names {
            if var.subscribers.contains_key(client) {
                continue;
            }
            if let Some(f) = rec.filters.iter().find(|f| {
                wildcard_match(f.var_pattern.as_bytes(), key)
                    && wildcard_match(f.app_pattern.as_bytes(), writer)
            }) {
                matches.push((client.clone(), f.interval));
            }
        }
        for (client, interval) in matches {
            // The value being written reaches it through the fan-out that follows.
            var.subscribers.insert(
                client.clone(),
                Sub {
                    interval: if interval.is_finite() { interval.max(0.0) } else { 0.0 },
                    last_sent: f64::NEG_INFINITY,
                },
            );
            self.names.entry(client).or_default().subscribed.insert(key.clone());
        }
    }

    fn subscribe(&mut self, who: &Bytes, key: &Bytes, interval: f64, now: f64) {
        let var = self.vars.entry(key.clone()).or_insert_with(|| Var::new(DataType::NotSet));
        let mut last_sent = f64::NEG_INFINITY;
        if var.written {
            Self::deliver(&mut self.conns, who, var.as_mail(key));
            last_sent = now;
        }
        var.subscribers.insert(
            who.clone(),
            Sub { interval: if interval.is_finite() { interval.max(0.0) } else { 0.0 }, last_sent },
        );
        self.names.entry(who.clone()).or_default().subscribed.insert(key.clone());
    }

    fn register(&mut self, msg: &Message, now: f64) {
        if msg.source.is_empty() {
            warn!(var = %msg.key_str(), "registration refused: client with empty name");
            return;
        }
        self.subscribe(&msg.source, &msg.key, msg.dval, now);
    }

    fn unregister(&mut self, msg: &Message) {
        if let Some(v) = self.vars.get_mut(&msg.key) {
            v.subscribers.remove(&msg.source);
        }
        if let Some(rec) = self.names.get_mut(&msg.source) {
            rec.subscribed.remove(&msg.key);
        }
    }

    fn var_matches(v: &Var, spec: &WildcardSpec) -> bool {
        let app = spec.app_pattern.as_bytes();
        if v.writers.is_empty() {
            wildcard_match(app, b"")
        } else {
            v.writers.iter().any(|w| wildcard_match(app, w))
        }
    }

    fn wildcard(&mut self, msg: &Message, now: f64, register: bool) {
        let Some(spec) = WildcardSpec::parse(&msg.sval) else {
            warn!(sval = %msg.sval_str(), "wildcard (un)registration with an unreadable pattern ignored");
            return;
        };
        let who = msg.source.clone();
        if who.is_empty() {
            warn!("wildcard registration refused: client with empty name");
            return;
        }
        let matching: Vec<Bytes> = self
            .vars
            .iter()
            .filter(|(k, v)| {
                wildcard_match(spec.var_pattern.as_bytes(), k) && Self::var_matches(v, &spec)
            })
            .map(|(k, _)| k.clone())
            .collect();
        let rec = self.names.entry(who.clone()).or_default();
        let same = |f: &WildcardSpec| {
            f.app_pattern == spec.app_pattern && f.var_pattern == spec.var_pattern
        };
        if register {
            if !rec.filters.iter().any(same) {
                rec.filters.push(spec.clone());
            }
            for key in matching {
                self.subscribe(&who, &key, spec.interval, now);
            }
        } else {
            // Deviation (spec §7.4): the C++ DB keeps the filter after `/`, so variables
            // created later are still subscribed. We remove it: unregistering a pattern stops
            // it, which is what a client asks for.
            rec.filters.retain(|f| !same(f));
            for key in matching {
                if let Some(v) = self.vars.get_mut(&key) {
                    v.subscribers.remove(&who);
                }
                if let Some(rec) = self.names.get_mut(&who) {
                    rec.subscribed.remove(&key);
                }
            }
        }
    }

    fn server_request(
        &mut self,
        conn_name: &Bytes,
        msg: &Message,
        now: f64,
        out: &mut Vec<Message>,
    ) {
        let key = msg.key.as_ref();
        let contains = |needle: &[u8]| key.windows(needle.len()).any(|w| w == needle);
        if key == b"ALL" {
            let mut keys: Vec<&Bytes> = self.vars.keys().collect();
            keys.sort_unstable_by(|a, b| b.cmp(a));
            for k in keys {
                let v = &self.vars[k];
                let t = if v.written {
                    let t = v.written_time - self.start_time;
                    if t < 0.0 {
                        -1.0
                    } else {
                        t
                    }
                } else {
                    -1.0
                };
                out.push(Message {
                    kind: MsgType::Notify,
                    data_type: v.data_type,
                    id: -2,
                    source: v.source.clone(),
                    source_aux: v.source_aux.clone(),
                    community: v.community.clone(),
                    key: k.clone(),
                    time: t,
                    dval: v.dval,
                    dval2: v.freq,
                    sval: v.sval.clone(),
                });
            }
        } else if contains(b"PROC_SUMMARY") {
            // (checked before VAR_SUMMARY, in the C++ DB's order)
            let rw = self.rw_sets();
            let mut names: Vec<&Bytes> = self.conns.keys().collect();
            names.sort_unstable();
            for n in names {
                let mut s = n.to_vec();
                s.extend_from_slice(b":SUBSCRIBED=");
                let (subs, pubs) = rw.get(n).cloned().unwrap_or_default();
                for k in subs {
                    s.push(b',');
                    s.extend_from_slice(k);
                }
                s.extend_from_slice(b",PUBLISHED=");
                for k in pubs {
                    s.push(b',');
                    s.extend_from_slice(k);
                }
                out.push(self.db_reply(b"PROC_SUMMARY", now - self.start_time, Bytes::from(s)));
            }
        } else if contains(b"VAR_SUMMARY") {
            let mut keys: Vec<&Bytes> = self.vars.keys().collect();
            keys.sort_unstable();
            let joined = keys.iter().map(|k| k.as_ref()).collect::<Vec<_>>().join(&b","[..]);
            out.push(self.db_reply(b"VAR_SUMMARY", now, Bytes::from(joined)));
        } else if contains(b"DB_CLEAR") {
            for v in self.vars.values_mut() {
                v.written = false;
                v.write_count = 0;
                v.freq = 0.0;
                v.writers.clear();
                v.dval = -1.0;
                v.sval = Bytes::new();
            }
            for c in self.conns.values_mut() {
                c.held.clear();
            }
            self.start_time = now;
            info!(client = %String::from_utf8_lossy(conn_name), "DB_CLEAR");
        } else {
            debug!(request = %msg.key_str(), "unknown server request: no reply");
        }
    }

    fn db_reply(&self, key: &'static [u8], time: f64, sval: Bytes) -> Message {
        Message {
            kind: MsgType::Notify,
            data_type: DataType::String,
            id: -2,
            source: self.db_name.clone(),
            key: Bytes::from_static(key),
            time,
            sval,
            ..Message::default()
        }
    }

    /// Publishes one of the DB's variables through the ordinary notify path (§12).
    fn publish_db(&mut self, key: &'static str, dval: Option<f64>, sval: Option<Bytes>, now: f64) {
        let msg = Message {
            kind: MsgType::Notify,
            data_type: if sval.is_some() { DataType::String } else { DataType::Double },
            id: -1,
            source: self.db_name.clone(),
            community: self.community.clone(),
            key: Bytes::from_static(key.as_bytes()),
            time: now,
            dval: dval.unwrap_or(-1.0),
            sval: sval.unwrap_or_default(),
            ..Message::default()
        };
        self.notify(msg, now);
    }

    /// Publishes DB_TIME, DB_UPTIME, DB_CLIENTS, DB_VARSUMMARY, DB_QOS, DB_RWSUMMARY (§12).
    pub fn refresh(&mut self) {
        let now = self.now();
        self.last_refresh = now;
        self.publish_db("DB_TIME", Some(now), None, now);
        self.publish_db("DB_UPTIME", Some(now - self.start_time), None, now);
        let mut names: Vec<&Bytes> = self.conns.keys().collect();
        names.sort_unstable();
        let mut clients = Vec::new();
        for n in &names {
            clients.extend_from_slice(n);
            clients.push(b',');
        }
        let mut qos = Vec::new();
        let mut rw: Vec<Vec<u8>> = Vec::new();
        let rw_sets = self.rw_sets();
        for n in &names {
            let c = &self.conns[*n];
            let q = &c.qos;
            let (recent, avg) =
                if q.count >= 5 { (q.recent, q.sum / q.count as f64) } else { (0.0, 0.0) };
            qos.extend_from_slice(n);
            qos.extend_from_slice(
                format!(
                    "={}:{}:{}:{},",
                    format_interval(recent),
                    format_interval(q.max),
                    format_interval(q.min),
                    format_interval(avg)
                )
                .as_bytes(),
            );
            let mut e = n.to_vec();
            e.push(b'=');
            let (subs, pubs) = rw_sets.get(*n).cloned().unwrap_or_default();
            e.extend(subs.iter().map(|k| k.as_ref()).collect::<Vec<_>>().join(&b":"[..]));
            e.push(b'&');
            e.extend(pubs.iter().map(|k| k.as_ref()).collect::<Vec<_>>().join(&b":"[..]));
            rw.push(e);
        }
        let summary = self.var_summary(now);
        self.publish_db("DB_CLIENTS", None, Some(Bytes::from(clients)), now);
        self.publish_db("DB_VARSUMMARY", None, Some(Bytes::from(summary)), now);
        self.publish_db("DB_QOS", None, Some(Bytes::from(qos)), now);
        self.publish_db("DB_RWSUMMARY", None, Some(Bytes::from(rw.join(&b","[..]))), now);
    }

    /// Per name: the variables it subscribes to and those it has written, alphabetical
    /// (derived from the variables, as the C++ DB does).
    fn rw_sets(&self) -> HashMap<&Bytes, (Vec<&Bytes>, Vec<&Bytes>)> {
        let mut keys: Vec<&Bytes> = self.vars.keys().collect();
        keys.sort_unstable();
        let mut out: HashMap<&Bytes, (Vec<&Bytes>, Vec<&Bytes>)> = HashMap::new();
        for k in keys {
            let v = &self.vars[k];
            for who in v.subscribers.keys() {
                out.entry(who).or_default().0.push(k);
            }
            for who in &v.writers {
                out.entry(who).or_default().1.push(k);
            }
        }
        out
    }

    /// Refresh if the last one is at least 2 s (DB time) old.
    pub fn maybe_refresh(&mut self) {
        if self.now() - self.last_refresh >= 2.0 {
            self.refresh();
        }
    }

    fn var_summary(&self, now: f64) -> Vec<u8> {
        let _ = now;
        let mut keys: Vec<&Bytes> = self.vars.keys().collect();
        keys.sort_unstable();
        let mut out = Vec::new();
        for k in keys {
            let v = &self.vars[k];
            let writer = if v.written {
                String::from_utf8_lossy(&v.source).into_owned()
            } else {
                "(write pending)".to_string()
            };
            let value = match v.data_type {
                DataType::Double => format!("{:.1}", v.dval),
                DataType::Binary => {
                    let n = v.sval.len();
                    if n >= 1 << 20 {
                        format!("*binary* {} MB", n >> 20)
                    } else if n >= 1 << 10 {
                        format!("*binary* {} KB", n >> 10)
                    } else {
                        format!("*binary* {n} B")
                    }
                }
                _ => {
                    if v.sval.len() > 25 {
                        format!("{}...", String::from_utf8_lossy(&v.sval[..22]))
                    } else {
                        String::from_utf8_lossy(&v.sval).into_owned()
                    }
                }
            };
            let line = format!(
                "{:<20} {:<20} {:<20} {:.1} Hz {}  {}\n",
                String::from_utf8_lossy(k),
                time_of_day(v.written_time / self.cfg.time_warp),
                writer,
                v.freq,
                v.data_type.as_u8() as char,
                value
            );
            out.extend_from_slice(line.as_bytes());
        }
        out
    }
}
