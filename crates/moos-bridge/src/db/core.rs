//! The DB's state and message semantics (spec §7, §8, §11, §12), without any I/O.
//!
//! All of it sits behind one `std::sync::Mutex` held only for the synchronous processing of a
//! packet, never across an `.await`. Output goes to per-client [`Outbox`]es.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::sync::Arc;

use bytes::Bytes;
use tracing::{debug, info, warn};

use super::outbox::{Outbox, SEGMENT_SOFT_LIMIT};
use super::text::{time_of_day, wildcard_match};
use super::DbConfig;
use crate::codec::{
    duplicate_name_reason, encode_packet, format_interval, poison_message, DataType, Handshake,
    Message, MsgType, Packet, Welcome, WildcardSpec,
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

/// Longest piece of client-controlled text put into a log line, bytes.
const LOG_TEXT_MAX: usize = 80;

/// Client-controlled bytes for a log line: lossy text, cut at [`LOG_TEXT_MAX`] bytes.
pub(crate) fn clip(b: &[u8]) -> String {
    if b.len() <= LOG_TEXT_MAX {
        String::from_utf8_lossy(b).into_owned()
    } else {
        format!("{}...({} bytes)", String::from_utf8_lossy(&b[..LOG_TEXT_MAX]), b.len())
    }
}

/// Per-client log budget: a token bucket of `rate` lines per second, burst `10 × rate`.
#[derive(Debug)]
pub(crate) struct LogGate {
    tokens: f64,
    last: std::time::Instant,
    suppressed: u64,
}

impl LogGate {
    fn new(rate: f64) -> Self {
        Self { tokens: (rate * 10.0).max(1.0), last: std::time::Instant::now(), suppressed: 0 }
    }

    /// `Some(n)`: log this line, `n` lines were suppressed since the last one logged.
    fn allow(&mut self, rate: f64) -> Option<u64> {
        let now = std::time::Instant::now();
        let cap = (rate * 10.0).max(1.0);
        self.tokens = (self.tokens + now.duration_since(self.last).as_secs_f64() * rate).min(cap);
        self.last = now;
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            Some(std::mem::take(&mut self.suppressed))
        } else {
            self.suppressed += 1;
            None
        }
    }
}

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
    writers: Writers,
}

/// The writers of a variable: nearly always one, so one name is held inline and a set is
/// made only for the second (a DB of many variables keeps no per-variable table).
#[derive(Debug, Default)]
enum Writers {
    #[default]
    None,
    One(Bytes),
    Many(HashSet<Bytes>),
}

impl Writers {
    fn contains(&self, w: &[u8]) -> bool {
        match self {
            Writers::None => false,
            Writers::One(x) => x.as_ref() == w,
            Writers::Many(set) => set.contains(w),
        }
    }

    fn len(&self) -> usize {
        match self {
            Writers::None => 0,
            Writers::One(_) => 1,
            Writers::Many(set) => set.len(),
        }
    }

    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn insert(&mut self, w: Bytes) {
        match std::mem::take(self) {
            Writers::None => *self = Writers::One(w),
            Writers::One(x) if x == w => *self = Writers::One(x),
            Writers::One(x) => *self = Writers::Many(HashSet::from([x, w])),
            Writers::Many(mut set) => {
                set.insert(w);
                *self = Writers::Many(set);
            }
        }
    }

    fn iter(&self) -> impl Iterator<Item = &Bytes> {
        let (one, many) = match self {
            Writers::None => (None, None),
            Writers::One(x) => (Some(x), None),
            Writers::Many(set) => (None, Some(set.iter())),
        };
        one.into_iter().chain(many.into_iter().flatten())
    }

    fn clear(&mut self) {
        *self = Writers::None;
    }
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
            writers: Writers::None,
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

/// What a name has registered and published (rebuilt summaries read these, so that a refresh
/// costs what it prints, not the size of the whole DB).
#[derive(Debug, Default)]
struct NameRec {
    subscribed: BTreeSet<Bytes>,
    published: BTreeSet<Bytes>,
    filters: Vec<WildcardSpec>,
    /// `(app pattern, var pattern)` of `filters`, for duplicate checks in O(1).
    filter_keys: HashSet<(String, String)>,
    /// Variables this name has created (first write or registration), for
    /// `max_variables_per_client`.
    created: usize,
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
    held_bytes: usize,
    write_spacing: f64,
    qos: Qos,
    log: LogGate,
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
    /// Ordered, so that summaries and `Q ALL` walk it without sorting.
    vars: BTreeMap<Bytes, Var>,
    names: HashMap<Bytes, NameRec>,
    conns: HashMap<Bytes, Conn>,
    last_refresh: f64,
    /// Log budget for lines not tied to a live connection.
    log: LogGate,
    /// Bumped by every change that a `Q ALL` reply shows (a write, a new variable,
    /// DB_CLEAR).
    version: u64,
    /// The encoded `Q ALL` reply at a `version`, reused by further requests of the same
    /// packet (dropped at its end, so a big reply is not kept).
    all_reply: Option<(u64, Bytes)>,
}

fn now_unix() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

fn own(b: &[u8]) -> Bytes {
    if b.is_empty() {
        Bytes::new()
    } else {
        Bytes::copy_from_slice(b)
    }
}

/// Logs a warning about client `$who` within that client's log budget.
macro_rules! client_warn {
    ($core:expr, $who:expr, $($arg:tt)+) => {{
        let rate = $core.cfg.log_rate_per_client;
        let gate = match $core.conns.get_mut($who) {
            Some(c) => &mut c.log,
            None => &mut $core.log,
        };
        if let Some(suppressed) = gate.allow(rate) {
            warn!(client = %clip($who), suppressed, $($arg)+);
        }
    }};
}

impl Core {
    pub(crate) fn new(cfg: Arc<DbConfig>) -> Self {
        let community = Bytes::from(cfg.community.clone());
        let db_name = Bytes::from(format!("MOOSDB_{}", cfg.community));
        let log = LogGate::new(cfg.log_rate_per_client);
        let mut core = Self {
            cfg,
            community,
            db_name,
            start_time: 0.0,
            vars: BTreeMap::new(),
            names: HashMap::new(),
            conns: HashMap::new(),
            last_refresh: 0.0,
            log,
            version: 0,
            all_reply: None,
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
    pub(crate) fn now(&self) -> f64 {
        now_unix() * self.cfg.time_warp
    }

    /// Admits a handshaken client (§6.3 steps 4-8).
    pub(crate) fn admit(&mut self, conn_id: u64, hs: &Handshake, outbox: Arc<Outbox>) -> Admission {
        let now = self.now();
        let name = own(&hs.name);
        if name.len() > self.cfg.max_name_len {
            // Deviation: the C++ DB takes a name of any length.
            let reason = format!(
                "client name of {} bytes exceeds MaxNameLength = {}",
                name.len(),
                self.cfg.max_name_len
            );
            return Admission::Poison(Packet::single(poison_message(&reason, now)), reason);
        }
        if self.conns.contains_key(&name) {
            let reason = duplicate_name_reason(&name);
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
            .find(|r| wildcard_match(r.pattern.as_bytes(), &name))
            .map(|r| r.spacing)
            .unwrap_or(0.0);
        self.conns.insert(
            name.clone(),
            Conn {
                id: conn_id,
                outbox,
                asynchronous: hs.asynchronous,
                held: Vec::new(),
                held_bytes: 0,
                write_spacing,
                qos: Qos::default(),
                log: LogGate::new(self.cfg.log_rate_per_client),
            },
        );
        self.names.entry(name.clone()).or_default();
        debug!(client = %clip(&name), conn = conn_id, asynchronous = hs.asynchronous, "client connected");
        let mut ev = b"connected=".to_vec();
        ev.extend_from_slice(&name);
        self.publish_db("DB_EVENT", None, Some(Bytes::from(ev)), now);
        // The client list changed: refresh the DB variables now (the C++ DB refreshes on the
        // next packet once 2 s have passed, which on a running DB is usually at once).
        self.refresh();
        Admission::Welcome { name }
    }

    /// Removes a connection (§6.7): its subscriptions, filters, held mail and name.
    pub(crate) fn remove(&mut self, conn_id: u64, name: &Bytes, reason: &str) {
        match self.conns.get(name) {
            Some(c) if c.id == conn_id => {}
            _ => return,
        }
        self.conns.remove(name);
        if let Some(rec) = self.names.get_mut(name) {
            // Subscriptions and filters go; what it published stays in the variables' writer
            // lists (as in the C++ DB).
            rec.filters.clear();
            rec.filter_keys.clear();
            for key in std::mem::take(&mut rec.subscribed) {
                if let Some(v) = self.vars.get_mut(&key) {
                    v.subscribers.remove(name);
                }
            }
        }
        debug!(client = %clip(name), conn = conn_id, reason = %clip(reason.as_bytes()), "client disconnected");
        let now = self.now();
        let mut ev = b"disconnected=".to_vec();
        ev.extend_from_slice(name);
        self.publish_db("DB_EVENT", None, Some(Bytes::from(ev)), now);
    }

    /// Starts a packet from connection `name`; false if the connection is gone.
    pub(crate) fn begin_packet(&mut self, name: &Bytes) -> bool {
        let now = self.now();
        let Some(conn) = self.conns.get_mut(name) else {
            return false;
        };
        if !conn.asynchronous {
            // Legacy client: every reply starts with a NULL message carrying DB time (§13).
            conn.outbox.push(Message::null_with_time(now), true);
        }
        true
    }

    /// Processes messages of one packet from `name` (§6.6, §16.5-7) until `msgs` is empty or
    /// `budget` has passed. `first` tells whether the next message is the packet's first.
    /// Returns true if messages remain (the caller releases the lock and comes back) and
    /// false once the packet is done or the connection has ended.
    pub(crate) fn handle_some(
        &mut self,
        name: &Bytes,
        msgs: &mut impl ExactSizeIterator<Item = Message>,
        first: &mut bool,
        budget: std::time::Duration,
    ) -> bool {
        let started = std::time::Instant::now();
        let now = self.now();
        let Some(conn) = self.conns.get(name) else {
            return false;
        };
        let outbox = conn.outbox.clone();
        let mut n = 0u32;
        for msg in msgs.by_ref() {
            if outbox.lock().closed.is_some() {
                return false;
            }
            let is_first = std::mem::replace(first, false);
            match msg.kind {
                MsgType::Timing if is_first => self.timing(name, msg, now, &outbox),
                MsgType::Notify => self.notify_from(name, msg, now),
                MsgType::Register => {
                    if self.own_source(name, &msg, "registration") {
                        self.register(name, &msg, now);
                    }
                }
                MsgType::Unregister => {
                    if self.own_source(name, &msg, "unregistration") {
                        self.unregister(name, &msg);
                    }
                }
                MsgType::WildcardRegister => {
                    if self.own_source(name, &msg, "wildcard registration") {
                        self.wildcard(name, &msg, now, true);
                    }
                }
                MsgType::WildcardUnregister => {
                    if self.own_source(name, &msg, "wildcard unregistration") {
                        self.wildcard(name, &msg, now, false);
                    }
                }
                MsgType::ServerRequest => self.server_request(name, &msg, now),
                other => debug!(?other, "ignored message type"),
            }
            n += 1;
            if n % 16 == 0 && started.elapsed() >= budget {
                if msgs.len() > 0 {
                    return true;
                }
                break;
            }
        }
        self.end_packet(name);
        false
    }

    fn end_packet(&mut self, name: &Bytes) {
        self.all_reply = None;
        if let Some(conn) = self.conns.get_mut(name) {
            conn.held_bytes = 0;
            for m in conn.held.drain(..) {
                conn.outbox.push(m, false);
            }
        }
        self.maybe_refresh();
    }

    /// Processes one whole packet at once (tests and callers without a time budget).
    #[cfg(test)]
    pub(crate) fn handle_packet(&mut self, name: &Bytes, packet: Packet) {
        if !self.begin_packet(name) {
            return;
        }
        let mut it = packet.messages.into_iter();
        let mut first = true;
        while self.handle_some(name, &mut it, &mut first, std::time::Duration::MAX) {}
    }

    /// Deviation (spec §8.1): the C++ DB files a registration under whatever `source` it
    /// carries, so any client can register or unregister for another. A (un)registration whose
    /// source is not the sending connection's own name is refused; libMOOS always sends its
    /// own name there.
    fn own_source(&mut self, name: &Bytes, msg: &Message, what: &str) -> bool {
        if msg.source == *name {
            return true;
        }
        client_warn!(self, name, source = %clip(&msg.source), var = %clip(&msg.key), "{what} refused: its source is not the sender's name");
        false
    }

    /// True if `name` may use the DB's own commands (`DBAdmins`).
    fn is_admin(&self, name: &Bytes) -> bool {
        self.cfg.admins.is_empty() || self.cfg.admins.iter().any(|a| a.as_bytes() == name.as_ref())
    }

    fn timing(&mut self, name: &Bytes, msg: Message, now: f64, outbox: &Outbox) {
        let Some(conn) = self.conns.get_mut(name) else {
            return;
        };
        let time = msg.time;
        outbox.push(msg.into_owned().timing_echo(now, conn.write_spacing), true);
        let lat = (now - time) * 1000.0;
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
            debug!(client = %clip(name), latency_ms = lat, "timing latency above warning threshold");
        }
    }

    /// Delivers `msg` to subscriber `who` (or holds it for a legacy client).
    ///
    /// A subscription filed under a name with no live connection receives nothing: we do not
    /// hold mail for absent names.
    fn deliver(conns: &mut HashMap<Bytes, Conn>, who: &Bytes, msg: Message, limit: usize) {
        if let Some(c) = conns.get_mut(who) {
            if c.asynchronous {
                c.outbox.push(msg, false);
            } else if c.held.len() >= MAX_HELD
                || (c.held_bytes > 0 && c.held_bytes + msg.encoded_len() > limit)
            {
                c.outbox.close(format!(
                    "legacy client holds {} undelivered messages, {} bytes (not polling)",
                    c.held.len(),
                    c.held_bytes
                ));
            } else {
                c.held_bytes += msg.encoded_len();
                c.held.push(msg);
            }
        }
    }

    /// A write received from connection `conn`: checked against the limits, then published.
    fn notify_from(&mut self, conn: &Bytes, msg: Message, now: f64) {
        let max = self.cfg.max_name_len;
        if msg.key.len() > max || msg.source.len() > max || msg.community.len() > max {
            client_warn!(self, conn, var = %clip(&msg.key), "write refused: variable name, source or community longer than MaxNameLength = {max} bytes");
            return;
        }
        let len = msg.encoded_len();
        if len > self.cfg.effective_max_message() {
            // Deviation: the C++ DB stores and forwards any size, and then every subscriber
            // whose queue cannot take it is lost; we refuse the write instead.
            client_warn!(self, conn, var = %clip(&msg.key), bytes = len, "write refused: message larger than {} bytes (MaxMessageKB, at most half of MaxQueueKB)", self.cfg.effective_max_message());
            return;
        }
        if !self.is_admin(conn) && DB_VARS.iter().any(|(k, _)| k.as_bytes() == msg.key.as_ref()) {
            client_warn!(self, conn, var = %clip(&msg.key), "write refused: only DBAdmins may write the DB's own variables");
            return;
        }
        let exists = self.vars.contains_key(&msg.key);
        if !exists && self.vars.len() >= self.cfg.max_variables {
            client_warn!(self, conn, var = %clip(&msg.key), "write refused: the DB holds MaxVariables = {} variables", self.cfg.max_variables);
            return;
        }
        // Deviation (README, MaxVariablesPerClient): the C++ DB lets one client create any
        // number of variables.
        if !exists && !self.may_create(conn) {
            client_warn!(self, conn, var = %clip(&msg.key), "write refused: the client has created MaxVariablesPerClient = {} variables", self.cfg.max_variables_per_client);
            return;
        }
        let msg = self.own_message(conn, msg);
        if !exists {
            self.count_created(conn);
        }
        self.notify(msg, now, Some(conn));
    }

    /// True if client `name` may create another variable (`max_variables_per_client`).
    fn may_create(&self, name: &Bytes) -> bool {
        self.names.get(name).map_or(0, |r| r.created) < self.cfg.max_variables_per_client
    }

    fn count_created(&mut self, name: &Bytes) {
        self.names.entry(name.clone()).or_default().created += 1;
    }

    /// `msg` with bytes of its own: stored values and queued mail must not keep the
    /// received packet alive. What the DB already holds is shared rather than copied (the
    /// stored variable's name, the sender's name as source, the community), so that a
    /// variable costs little more than its value.
    fn own_message(&self, conn: &Bytes, msg: Message) -> Message {
        let key = match self.vars.get_key_value(&msg.key) {
            Some((k, _)) => k.clone(),
            None => own(&msg.key),
        };
        let source = if msg.source == *conn { conn.clone() } else { own(&msg.source) };
        let community = if msg.community == self.community {
            self.community.clone()
        } else {
            own(&msg.community)
        };
        Message {
            key,
            source,
            community,
            source_aux: own(&msg.source_aux),
            sval: own(&msg.sval),
            ..msg
        }
    }

    fn notify(&mut self, mut msg: Message, now: f64, conn: Option<&Bytes>) {
        self.version += 1;
        if msg.community.is_empty() {
            msg.community = self.community.clone();
        }
        msg.kind = MsgType::Notify;
        // The key is the DB's own (`own_message`, or a DB variable's static name).
        let key = msg.key.clone();
        let var = self.vars.entry(key.clone()).or_insert_with(|| Var::new(DataType::NotSet));
        if var.data_type != DataType::NotSet && var.data_type != msg.data_type {
            let have = var.data_type.as_u8() as char;
            let got = msg.data_type.as_u8() as char;
            if let Some(conn) = conn {
                client_warn!(self, conn, var = %clip(&key), source = %clip(&msg.source), %have, %got, "write with a different data type dropped (type lock)");
            }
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
            if var.writers.len() < self.cfg.max_writers_per_variable {
                let writer = msg.source.clone();
                var.writers.insert(writer.clone());
                if let Some(rec) = self.names.get_mut(&writer) {
                    rec.published.insert(key.clone());
                }
                self.apply_filters_on_new_writer(&key, &writer);
            } else if let Some(conn) = conn {
                client_warn!(self, conn, var = %clip(&key), source = %clip(&msg.source), "writer not remembered: the variable has MaxWritersPerVariable = {} writers", self.cfg.max_writers_per_variable);
            }
        }
        let Some(var) = self.vars.get_mut(&key) else {
            return;
        };
        let limit = self.cfg.outbox_limit_bytes;
        for (who, sub) in var.subscribers.iter_mut() {
            if sub.interval > 0.0 && now - sub.last_sent < sub.interval {
                continue;
            }
            sub.last_sent = now;
            Self::deliver(&mut self.conns, who, msg.clone(), limit);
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
            if rec.filters.is_empty() || var.subscribers.contains_key(client) {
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
        let limit = self.cfg.outbox_limit_bytes;
        // The DB's own copy of the name (`key` may be a slice of the received packet).
        let key = match self.vars.get_key_value(key) {
            Some((k, _)) => k.clone(),
            None => {
                let k = own(key);
                self.vars.insert(k.clone(), Var::new(DataType::NotSet));
                self.version += 1;
                k
            }
        };
        let key = &key;
        let Some(var) = self.vars.get_mut(key) else {
            return;
        };
        let mut last_sent = f64::NEG_INFINITY;
        if var.written {
            Self::deliver(&mut self.conns, who, var.as_mail(key), limit);
            last_sent = now;
        }
        var.subscribers.insert(
            who.clone(),
            Sub { interval: if interval.is_finite() { interval.max(0.0) } else { 0.0 }, last_sent },
        );
        self.names.entry(who.clone()).or_default().subscribed.insert(key.clone());
    }

    fn register(&mut self, name: &Bytes, msg: &Message, now: f64) {
        let max = self.cfg.max_name_len;
        if msg.key.len() > max {
            client_warn!(self, name, var = %clip(&msg.key), "registration refused: variable name longer than MaxNameLength = {max} bytes");
            return;
        }
        let exists = self.vars.contains_key(&msg.key);
        if !exists && self.vars.len() >= self.cfg.max_variables {
            client_warn!(self, name, var = %clip(&msg.key), "registration refused: the DB holds MaxVariables = {} variables", self.cfg.max_variables);
            return;
        }
        if !exists && !self.may_create(name) {
            client_warn!(self, name, var = %clip(&msg.key), "registration refused: the client has created MaxVariablesPerClient = {} variables", self.cfg.max_variables_per_client);
            return;
        }
        self.subscribe(name, &msg.key, msg.dval, now);
        if !exists {
            self.count_created(name);
        }
    }

    fn unregister(&mut self, name: &Bytes, msg: &Message) {
        if let Some(v) = self.vars.get_mut(&msg.key) {
            v.subscribers.remove(name);
        }
        if let Some(rec) = self.names.get_mut(name) {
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

    fn wildcard(&mut self, name: &Bytes, msg: &Message, now: f64, register: bool) {
        let Some(spec) = WildcardSpec::parse(&msg.sval) else {
            client_warn!(self, name, sval = %clip(&msg.sval), "wildcard (un)registration with an unreadable pattern ignored");
            return;
        };
        let fkey = (spec.app_pattern.clone(), spec.var_pattern.clone());
        if register {
            let rec = self.names.entry(name.clone()).or_default();
            if !rec.filter_keys.contains(&fkey) {
                if rec.filters.len() >= self.cfg.max_wildcards_per_client {
                    let max = self.cfg.max_wildcards_per_client;
                    client_warn!(self, name, sval = %clip(&msg.sval), "wildcard registration refused: the client holds MaxWildcardsPerClient = {max}");
                    return;
                }
                rec.filter_keys.insert(fkey.clone());
                rec.filters.push(spec.clone());
            }
        }
        let matching: Vec<Bytes> = self
            .vars
            .iter()
            .filter(|(k, v)| {
                wildcard_match(spec.var_pattern.as_bytes(), k) && Self::var_matches(v, &spec)
            })
            .map(|(k, _)| k.clone())
            .collect();
        if register {
            for key in matching {
                self.subscribe(name, &key, spec.interval, now);
            }
        } else {
            // Deviation (spec §7.4): the C++ DB keeps the filter after `/`, so variables
            // created later are still subscribed. We remove it: unregistering a pattern stops
            // it, which is what a client asks for.
            if let Some(rec) = self.names.get_mut(name) {
                if rec.filter_keys.remove(&fkey) {
                    rec.filters.retain(|f| {
                        !(f.app_pattern == spec.app_pattern && f.var_pattern == spec.var_pattern)
                    });
                }
            }
            for key in matching {
                if let Some(v) = self.vars.get_mut(&key) {
                    v.subscribers.remove(name);
                }
                if let Some(rec) = self.names.get_mut(name) {
                    rec.subscribed.remove(&key);
                }
            }
        }
    }

    /// Queues a reply to a server request: straight into the outbox (async clients) or the
    /// held mail (legacy), so that the queue bound applies while replies are built. False
    /// once the client is disconnected for overrunning it.
    fn reply(&mut self, conn_name: &Bytes, m: Message) -> bool {
        let limit = self.cfg.outbox_limit_bytes;
        match self.conns.get(conn_name) {
            Some(c) if c.asynchronous => c.outbox.push(m, false),
            Some(_) => {
                Self::deliver(&mut self.conns, conn_name, m, limit);
                self.conns.get(conn_name).is_some_and(|c| c.outbox.lock().closed.is_none())
            }
            None => false,
        }
    }

    fn server_request(&mut self, conn_name: &Bytes, msg: &Message, now: f64) {
        let key = msg.key.as_ref();
        let contains = |needle: &[u8]| key.windows(needle.len()).any(|w| w == needle);
        if key == b"ALL" {
            if let Some(c) = self.conns.get(conn_name).filter(|c| c.asynchronous) {
                // Finding 3 (`Q ALL` amplification): the reply is encoded once and shared by
                // the requests that ask for the same state, so a packet of many requests
                // costs little more than its bytes; and it is bounded by the queue as a
                // whole, so a client asking for more than its bound is disconnected at once.
                // The reply is a packet (or packets) of its own: packet grouping is the
                // DB's (README), the messages and their order are the C++ DB's.
                let outbox = c.outbox.clone();
                let packets = match &self.all_reply {
                    Some((v, b)) if *v == self.version => b.clone(),
                    _ => {
                        let b = self.encode_all_reply();
                        self.all_reply = Some((self.version, b.clone()));
                        b
                    }
                };
                outbox.push_encoded(packets);
                return;
            }
            // Legacy clients: replies are held one by one, so a client asking for more
            // than its queue bound is disconnected before the rest is built.
            let keys: Vec<Bytes> = self.vars.keys().rev().cloned().collect();
            for k in keys {
                let Some(v) = self.vars.get(&k) else { continue };
                let m = self.all_reply_message(&k, v);
                if !self.reply(conn_name, m) {
                    return;
                }
            }
        } else if contains(b"PROC_SUMMARY") {
            // (checked before VAR_SUMMARY, in the C++ DB's order)
            let mut names: Vec<Bytes> = self.conns.keys().cloned().collect();
            names.sort_unstable();
            for n in names {
                let mut s = n.to_vec();
                s.extend_from_slice(b":SUBSCRIBED=");
                if let Some(rec) = self.names.get(&n) {
                    for k in &rec.subscribed {
                        s.push(b',');
                        s.extend_from_slice(k);
                    }
                    s.extend_from_slice(b",PUBLISHED=");
                    for k in &rec.published {
                        s.push(b',');
                        s.extend_from_slice(k);
                    }
                } else {
                    s.extend_from_slice(b",PUBLISHED=");
                }
                let m = self.db_reply(b"PROC_SUMMARY", now - self.start_time, Bytes::from(s));
                if !self.reply(conn_name, m) {
                    return;
                }
            }
        } else if contains(b"VAR_SUMMARY") {
            let mut joined = Vec::new();
            let max = self.cfg.summary_max_bytes;
            for k in self.vars.keys() {
                if joined.len() + k.len() + 1 > max {
                    // Deviation: the C++ DB's reply lists every variable, however many.
                    joined.extend_from_slice(b",...");
                    break;
                }
                if !joined.is_empty() {
                    joined.push(b',');
                }
                joined.extend_from_slice(k);
            }
            let m = self.db_reply(b"VAR_SUMMARY", now, Bytes::from(joined));
            self.reply(conn_name, m);
        } else if contains(b"DB_CLEAR") {
            if !self.is_admin(conn_name) {
                client_warn!(
                    self,
                    conn_name,
                    "DB_CLEAR refused: the client is not one of DBAdmins"
                );
                return;
            }
            for v in self.vars.values_mut() {
                v.written = false;
                v.write_count = 0;
                v.freq = 0.0;
                v.writers.clear();
                v.dval = -1.0;
                v.sval = Bytes::new();
            }
            for rec in self.names.values_mut() {
                rec.published.clear();
            }
            for c in self.conns.values_mut() {
                c.held.clear();
                c.held_bytes = 0;
            }
            self.start_time = now;
            self.version += 1;
            info!(client = %clip(conn_name), "DB_CLEAR");
        } else {
            debug!(request = %clip(&msg.key), "unknown server request: no reply");
        }
    }

    /// One message of a `Q ALL` reply (§11): every variable, `time` since the DB started
    /// (or -1), `dval2` its write frequency.
    fn all_reply_message(&self, k: &Bytes, v: &Var) -> Message {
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
        Message {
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
        }
    }

    /// The `Q ALL` reply, variables in reverse order as the C++ DB sends them, encoded as
    /// packets of at most about [`SEGMENT_SOFT_LIMIT`] bytes each.
    fn encode_all_reply(&self) -> Bytes {
        let mut out = bytes::BytesMut::new();
        let mut batch: Vec<Message> = Vec::new();
        let mut batch_bytes = 0usize;
        let flush = |batch: &mut Vec<Message>, out: &mut bytes::BytesMut| {
            // Cannot fail: every message is bounded by MaxMessageKB, a batch by the limit.
            if encode_packet(batch.iter(), out).is_err() {
                debug!("Q ALL reply packet not encodable, skipped");
            }
            batch.clear();
        };
        for (k, v) in self.vars.iter().rev() {
            let m = self.all_reply_message(k, v);
            let len = m.encoded_len();
            if !batch.is_empty() && batch_bytes + len > SEGMENT_SOFT_LIMIT {
                flush(&mut batch, &mut out);
                batch_bytes = 0;
            }
            batch_bytes += len;
            batch.push(m);
        }
        if !batch.is_empty() {
            flush(&mut batch, &mut out);
        }
        out.freeze()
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
        self.notify(msg, now, None);
    }

    /// Publishes DB_TIME, DB_UPTIME, DB_CLIENTS, DB_VARSUMMARY, DB_QOS, DB_RWSUMMARY (§12).
    ///
    /// Costs what it prints: the per-client sets are kept up to date as clients (un)register
    /// and write, variables are kept in order, and DB_VARSUMMARY and DB_RWSUMMARY stop at
    /// `summary_max_bytes` (Deviation: the C++ DB prints everything, rebuilt from all
    /// variables under its lock).
    pub(crate) fn refresh(&mut self) {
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
        let max = self.cfg.summary_max_bytes;
        let mut qos = Vec::new();
        let mut rw: Vec<u8> = Vec::new();
        let mut rw_full = false;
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
            if rw_full {
                continue;
            }
            let start = rw.len();
            if !rw.is_empty() {
                rw.push(b',');
            }
            rw.extend_from_slice(n);
            rw.push(b'=');
            if let Some(rec) = self.names.get(*n) {
                rw_full = join_bounded(&mut rw, &rec.subscribed, b':', max);
                if !rw_full {
                    rw.push(b'&');
                    rw_full = join_bounded(&mut rw, &rec.published, b':', max);
                }
            } else {
                rw.push(b'&');
            }
            if rw_full {
                rw.truncate(start);
                rw.extend_from_slice(b",...");
            }
        }
        let summary = self.var_summary();
        self.publish_db("DB_CLIENTS", None, Some(Bytes::from(clients)), now);
        self.publish_db("DB_VARSUMMARY", None, Some(Bytes::from(summary)), now);
        self.publish_db("DB_QOS", None, Some(Bytes::from(qos)), now);
        self.publish_db("DB_RWSUMMARY", None, Some(Bytes::from(rw)), now);
    }

    /// Refresh if the last one is at least 2 s (DB time) old.
    pub(crate) fn maybe_refresh(&mut self) {
        if self.now() - self.last_refresh >= 2.0 {
            self.refresh();
        }
    }

    fn var_summary(&self) -> Vec<u8> {
        let max = self.cfg.summary_max_bytes;
        let mut out = Vec::new();
        for (k, v) in &self.vars {
            if out.len() >= max {
                out.extend_from_slice(b"...\n");
                break;
            }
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

/// Appends `items` joined by `sep`; true (and stops) once `out` would pass `max` bytes.
fn join_bounded(out: &mut Vec<u8>, items: &BTreeSet<Bytes>, sep: u8, max: usize) -> bool {
    for (i, k) in items.iter().enumerate() {
        if out.len() + k.len() + 1 > max {
            return true;
        }
        if i > 0 {
            out.push(sep);
        }
        out.extend_from_slice(k);
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::decode_packet_frame;

    fn inside(b: &Bytes, frame: &Bytes) -> bool {
        let (lo, hi) = (frame.as_ptr() as usize, frame.as_ptr() as usize + frame.len());
        !b.is_empty() && (lo..hi).contains(&(b.as_ptr() as usize))
    }

    /// Finding 2 (frame pinning): what the DB keeps (stored key, source, value, queued mail)
    /// owns its bytes, so a tiny variable written beside a big throwaway message does not
    /// keep the packet, and the queue bound counts the bytes really held.
    #[test]
    fn issue_18_outbox_limit_bytes_counts_owned_bytes_no_frame_pinning() {
        let cfg = Arc::new(DbConfig { hostname: "h".into(), ..DbConfig::default() });
        let mut core = Core::new(cfg);
        let sub_box = Arc::new(Outbox::new(8 << 20));
        let pub_box = Arc::new(Outbox::new(8 << 20));
        let t = core.now();
        let hs = |n: &str| Handshake {
            name: Bytes::copy_from_slice(n.as_bytes()),
            time: t,
            asynchronous: true,
        };
        assert!(matches!(core.admit(1, &hs("sub"), sub_box.clone()), Admission::Welcome { .. }));
        assert!(matches!(core.admit(2, &hs("pub"), pub_box.clone()), Admission::Welcome { .. }));
        core.handle_packet(
            &Bytes::from_static(b"sub"),
            Packet::single(Message::register("sub", "TINY", 0.0, t)),
        );
        let mut throwaway = Message::notify_binary("pub", "IGNORED", vec![0u8; 1 << 20], t);
        throwaway.kind = MsgType::Command;
        let mut buf = bytes::BytesMut::new();
        Packet::new(vec![
            throwaway,
            Message::timing(t),
            Message::notify_string("pub", "TINY", "x", t),
        ])
        .encode(&mut buf)
        .expect("encode");
        let frame = buf.freeze();
        let packet = decode_packet_frame(&frame).expect("decode");
        core.handle_packet(&Bytes::from_static(b"pub"), packet);
        let (k, v) = core.vars.get_key_value(&Bytes::from_static(b"TINY")).expect("stored");
        for b in [k, &v.sval, &v.source] {
            assert!(!inside(b, &frame), "stored bytes point into the received packet");
        }
        for w in v.writers.iter() {
            assert!(!inside(w, &frame), "writer name points into the received packet");
        }
        let mut segs = std::collections::VecDeque::new();
        let mut segs2 = std::collections::VecDeque::new();
        sub_box.take(&mut segs).expect("open");
        pub_box.take(&mut segs2).expect("open");
        let queued: Vec<&Message> =
            segs.iter().chain(segs2.iter()).flat_map(|s| s.messages()).collect();
        assert!(queued.iter().any(|m| m.key.as_ref() == b"TINY"));
        for m in queued {
            for b in [&m.key, &m.sval, &m.source, &m.source_aux, &m.community] {
                assert!(!inside(b, &frame), "queued mail points into the received packet");
            }
        }
    }
}
