//! Asynchronous MOOS client on tokio, wire-compatible with libMOOS's `MOOSAsyncCommClient`
//! (spec `moos-wire.md` §6-§11, §17).
//!
//! ```no_run
//! # async fn demo() -> Result<(), moos_bridge::client::ClientError> {
//! use moos_bridge::client::{Client, ClientConfig, Value};
//! let (handle, mut mail) = Client::connect(ClientConfig::new("127.0.0.1", 9000, "pDemo")).await?;
//! handle.register("NAV_X", 0.0)?;
//! handle.notify("DEPLOY", "true")?;
//! handle.notify("NAV_SPEED", 1.5)?;
//! while let Some(msg) = mail.recv().await {
//!     println!("{} = {:?}", msg.key_str(), Value::of(&msg));
//! }
//! # Ok(()) }
//! ```
//!
//! # What happens on the wire
//!
//! * Connect: the 32-byte banner and the handshake packet (`'i'`, key `asynchronous`, our name
//!   in `sval`, stamped with our MOOS time after resetting the skew) go out in **one** write
//!   (§17.1). The first packet back is the welcome (`'W'`) or a poison (`'K'`).
//! * Poison (name already taken): reported as [`ConnectionStatus::Refused`] /
//!   [`ClientError::Refused`]; by default the client then stops for good, like libMOOS
//!   ([`ClientConfig::retry_on_poison`] changes that).
//! * Welcome: community, `asynchronous` flag (only then `dval2` of timing echoes is obeyed as
//!   write spacing) and `hostname=`: same host as ours → skew correction off, else the welcome's
//!   `dval` becomes the first skew estimate (§6.4).
//! * Steady state: one writer loop wakes at least every 333 ms (real time) and sends everything
//!   queued as one packet, with a `'T'` heartbeat first whenever ≥ 1 s (real time) has passed
//!   since the previous one (§6.6). Timing echoes update the skew (§10).
//! * Time warp: stamps are `Unix time × warp + skew`; heartbeats, timeouts and reconnect delays
//!   are real time; the write-spacing pause is `max(dval2, warp·f ms)` like libMOOS (§10).
//! * Lost connection: reconnect every [`ClientConfig::reconnect_delay`], handshake again with the
//!   same name, and re-send every plain and wildcard registration before anything else queued.
//!
//! # Outbox policy (bounded)
//!
//! Notifications wait in an outbox of [`ClientConfig::outbox_capacity`] messages (default
//! 2048, libMOOS's limit). When it is full, [`ClientHandle::notify`] drops the **oldest queued
//! notification** to make room (fresh data wins, as for a robot's navigation data), logs a
//! warning and counts it in [`ClientStats::outbox_dropped`]; it never blocks.
//! [`ClientHandle::notify_wait`] instead waits for room (back-pressure, never drops).
//! Registrations are not in that count and are never dropped: they are state, replayed on
//! every connection. Notifications posted while disconnected stay queued (subject to the same
//! bound) and go out after the reconnect.
//!
//! # Inbox policy (bounded)
//!
//! Mail waits in an inbox of [`ClientConfig::inbox_capacity`] messages. The socket is always
//! read (so a slow app never makes the DB block on us); when the app does not keep up, the
//! oldest unread mail is dropped, logged and counted in [`ClientStats::inbox_dropped`].
//!
//! # Deliberate deviations from libMOOS (each also commented where it is implemented)
//!
//! * Posting while disconnected queues instead of failing (libMOOS's `Post` returns false and
//!   clears its outbox on disconnect).
//! * Every registration (plain and wildcard) is kept and replayed by the client itself on
//!   reconnect, before anything else queued (libMOOS replays only the "recurrent
//!   subscriptions" added with `AddRecurrentSubscription` and leaves the rest to the app's
//!   OnConnect callback).
//! * Registering an already registered variable with a *different* interval sends a new `'R'`
//!   (libMOOS silently refuses); the same interval is a no-op.
//! * Wildcard unregister is always sent (libMOOS sends nothing when no plain registrations are
//!   left).
//! * Timing echoes are always consumed (never delivered as mail) and `dval2` write spacing is
//!   honoured whether or not skew correction is on.
//! * A DB that sends nothing at all for [`ClientConfig::peer_silence_timeout`] (it echoes our
//!   heartbeats every ~1 s when alive) is treated as dead and reconnected; writes time out after
//!   [`ClientConfig::write_timeout`]. libMOOS would block forever.
//! * Inbox overflow drops the oldest mail (libMOOS purges the whole inbox).
//! * Message ids wrap from `i32::MAX` to 0 instead of overflowing.
//! * The client refuses an empty MOOS name (the C++ DB accepts it but then refuses every
//!   registration of that client, §15).
//!
//! As in libMOOS, the protocol has no acknowledgements: a notification written into a
//! connection that dies right afterwards is lost; [`ClientHandle::close`] on a disconnected
//! client drops what is still queued.

pub mod clock;
mod conn;
mod shared;
pub mod tools;

use std::time::Duration;

use bytes::Bytes;

pub use clock::{unix_now, MoosClock};
pub use shared::{ClientHandle, ClientStats, MailReceiver};

use crate::codec::{DataType, Message, MsgType};

/// A variable's value: MOOS has doubles, strings and binary strings (§3, §8.2).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `'D'`.
    Double(f64),
    /// `'S'` (MOOS strings are bytes; this one is text).
    String(String),
    /// `'B'`: arbitrary bytes.
    Binary(Bytes),
}

impl Value {
    /// The value carried by a mail message (`'D'` → double, `'B'` → bytes, anything else → the
    /// `sval` as text, non-UTF-8 bytes replaced).
    pub fn of(msg: &Message) -> Value {
        match msg.data_type {
            DataType::Double => Value::Double(msg.dval),
            DataType::Binary => Value::Binary(msg.sval.clone()),
            _ => Value::String(msg.sval_str().into_owned()),
        }
    }

    /// The wire data type of this value.
    pub fn data_type(&self) -> DataType {
        match self {
            Value::Double(_) => DataType::Double,
            Value::String(_) => DataType::String,
            Value::Binary(_) => DataType::Binary,
        }
    }
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Double(v)
    }
}
impl From<f32> for Value {
    fn from(v: f32) -> Self {
        Value::Double(v as f64)
    }
}
impl From<i32> for Value {
    fn from(v: i32) -> Self {
        Value::Double(v as f64)
    }
}
impl From<u32> for Value {
    fn from(v: u32) -> Self {
        Value::Double(v as f64)
    }
}
impl From<&str> for Value {
    fn from(v: &str) -> Self {
        Value::String(v.to_string())
    }
}
impl From<String> for Value {
    fn from(v: String) -> Self {
        Value::String(v)
    }
}
impl From<&String> for Value {
    fn from(v: &String) -> Self {
        Value::String(v.clone())
    }
}
impl From<Bytes> for Value {
    fn from(v: Bytes) -> Self {
        Value::Binary(v)
    }
}
impl From<Vec<u8>> for Value {
    fn from(v: Vec<u8>) -> Self {
        Value::Binary(Bytes::from(v))
    }
}
impl From<&[u8]> for Value {
    fn from(v: &[u8]) -> Self {
        Value::Binary(Bytes::copy_from_slice(v))
    }
}

/// Build the `'N'` message for a value (§3.1, §8), not yet numbered. The name is shared (a
/// reference count, not a copy) and a string value becomes the message's `sval` without a
/// copy: a helm's BHV_IPF packets (about 400 KB per iteration) are copied once, when the
/// packet is written.
pub(crate) fn notify_message(name: &Bytes, var: &str, value: Value, time: f64) -> Message {
    let mut m = match value {
        Value::Double(d) => Message::notify_double(b"", var, d, time),
        Value::String(s) => {
            let mut m = Message::notify_string(b"", var, b"", time);
            m.sval = Bytes::from(s);
            m
        }
        Value::Binary(b) => Message::notify_binary(b"", var, b, time),
    };
    m.source = name.clone();
    m
}

/// [`notify_message`] for an owned variable name, which becomes the message's key without a
/// copy (an app's postings own their names).
pub(crate) fn notify_message_owned(name: &Bytes, var: String, value: Value, time: f64) -> Message {
    let mut m = notify_message(name, "", value, time);
    m.key = Bytes::from(var);
    m
}

/// Is this a message type a DB delivers as mail?
pub(crate) fn is_mail(m: &Message) -> bool {
    m.kind == MsgType::Notify
}

/// How to reach the DB and how to behave. [`ClientConfig::new`] gives libMOOS's defaults.
#[derive(Debug, Clone)]
pub struct ClientConfig {
    /// DB host name or address.
    pub host: String,
    /// DB port.
    pub port: u16,
    /// Our MOOS name (handshake `sval`, `source` of everything we post). Must not be empty.
    pub name: String,
    /// Time warp (0 < warp ≤ 400); must equal the DB's.
    pub time_warp: f64,
    /// Estimate the clock skew from timing echoes (libMOOS default: on; turned off for a
    /// session when the welcome names our own host).
    pub skew_correction: bool,
    /// Reconnect after a lost connection (libMOOS: always).
    pub reconnect: bool,
    /// Pause between connection attempts (real time; libMOOS: 1 s).
    pub reconnect_delay: Duration,
    /// Minimum time between heartbeats (real time; libMOOS: 1 s).
    pub heartbeat_period: Duration,
    /// The writer wakes at least this often to check for heartbeats (libMOOS: 333 ms).
    pub writer_wake: Duration,
    /// Time allowed for TCP connect plus welcome.
    pub handshake_timeout: Duration,
    /// A DB that sends nothing for this long is considered dead (`None`: wait forever).
    pub peer_silence_timeout: Option<Duration>,
    /// A single write that cannot complete in this time drops the connection.
    pub write_timeout: Duration,
    /// Outbox bound in notifications (see the module docs for the policy).
    pub outbox_capacity: usize,
    /// Inbox bound in messages.
    pub inbox_capacity: usize,
    /// Largest packet accepted from the DB.
    pub max_packet_len: usize,
    /// Obey the DB's requested write spacing (`dval2` of timing echoes).
    pub honour_write_spacing: bool,
    /// libMOOS's `moos_tw_delay_factor`: at warp > 1 sleep `warp·f` ms after each write.
    pub tw_delay_factor: f64,
    /// Keep retrying after a poison (name taken) instead of stopping.
    pub retry_on_poison: bool,
}

impl ClientConfig {
    /// Defaults as in libMOOS for the given DB and name.
    pub fn new(host: impl Into<String>, port: u16, name: impl Into<String>) -> Self {
        ClientConfig {
            host: host.into(),
            port,
            name: name.into(),
            time_warp: 1.0,
            skew_correction: true,
            reconnect: true,
            reconnect_delay: Duration::from_secs(1),
            heartbeat_period: Duration::from_secs(1),
            writer_wake: Duration::from_millis(333),
            handshake_timeout: Duration::from_secs(5),
            peer_silence_timeout: Some(Duration::from_secs(10)),
            write_timeout: Duration::from_secs(10),
            outbox_capacity: 2048,
            inbox_capacity: 65536,
            max_packet_len: crate::codec::DEFAULT_MAX_PACKET_LEN,
            honour_write_spacing: true,
            tw_delay_factor: 0.2,
            retry_on_poison: false,
        }
    }

    /// Set the time warp.
    pub fn with_time_warp(mut self, warp: f64) -> Self {
        self.time_warp = warp;
        self
    }
}

/// Information about the current connection, from the welcome.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionInfo {
    /// The DB's community.
    pub community: String,
    /// The DB's host name (from `hostname=` in the welcome).
    pub db_host: String,
    /// The DB said `asynchronous` (so its write-spacing requests are obeyed).
    pub db_asynchronous: bool,
    /// Skew correction is active for this session.
    pub skew_correction: bool,
    /// 1 for the first connection, +1 for every reconnect.
    pub generation: u64,
}

/// Where the client is in its life.
#[derive(Debug, Clone, PartialEq)]
pub enum ConnectionStatus {
    /// Trying to connect (first time or after a loss).
    Connecting,
    /// Handshake done.
    Connected(SessionInfo),
    /// The DB refused our name (`'K'`); the reason it gave.
    Refused(String),
    /// Stopped for good (closed by us, or no reconnect wanted, or refused).
    Closed,
}

/// Client errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClientError {
    /// Bad configuration value.
    #[error("invalid client configuration: {0}")]
    BadConfig(String),
    /// Time warp outside 0 < warp ≤ 400.
    #[error("time warp {0} is outside 0 < warp <= 400")]
    BadTimeWarp(f64),
    /// A registration interval that is negative or not finite.
    #[error("registration interval {0} must be a finite number >= 0")]
    BadInterval(f64),
    /// A wildcard pattern containing a comma (the DB splits the registration at commas).
    #[error("wildcard pattern {0:?} must not contain ','")]
    BadPattern(String),
    /// libMOOS refuses to register for the empty variable name; so do we.
    #[error("cannot register for the empty variable name")]
    EmptyVariable,
    /// The message would make a packet larger than the protocol / DB limit.
    #[error("message of {0} bytes is too large to send")]
    TooLarge(usize),
    /// The DB refused the handshake (poison) with this reason.
    #[error("the MOOSDB refused the connection: {0}")]
    Refused(String),
    /// Network error (connect, read, write) or malformed data from the peer.
    #[error("connection to the MOOSDB failed: {0}")]
    Io(String),
    /// Not connected right now (for operations that need a live connection).
    #[error("not connected to the MOOSDB")]
    NotConnected,
    /// The connection dropped while waiting.
    #[error("connection to the MOOSDB lost while waiting")]
    Disconnected,
    /// A server request got no reply in time.
    #[error("no reply to server request {0:?} in time")]
    RequestTimeout(String),
    /// The client was closed.
    #[error("the client is closed")]
    Closed,
}

/// Entry point: [`Client::connect`] or [`Client::start`].
#[derive(Debug)]
pub struct Client;

impl Client {
    /// Start the client and wait until the first handshake is done (or refused). While the DB
    /// is unreachable and [`ClientConfig::reconnect`] is on, this keeps trying (like libMOOS):
    /// wrap it in a timeout if that is not wanted. Must run inside a tokio runtime.
    pub async fn connect(
        config: ClientConfig,
    ) -> Result<(ClientHandle, MailReceiver), ClientError> {
        let (handle, mail) = Self::start(config)?;
        handle.wait_connected().await?;
        Ok((handle, mail))
    }

    /// Start the client in the background without waiting for the connection. Must be called
    /// inside a tokio runtime.
    pub fn start(config: ClientConfig) -> Result<(ClientHandle, MailReceiver), ClientError> {
        if tokio::runtime::Handle::try_current().is_err() {
            return Err(ClientError::BadConfig(
                "the client must be started inside a tokio runtime".into(),
            ));
        }
        if config.host.is_empty() || config.port == 0 {
            return Err(ClientError::BadConfig(format!(
                "bad MOOSDB address {:?}:{}",
                config.host, config.port
            )));
        }
        if config.name.is_empty() {
            // The C++ DB accepts an empty name but then refuses its registrations (§15).
            return Err(ClientError::BadConfig("the client name must not be empty".into()));
        }
        if config.outbox_capacity == 0 || config.inbox_capacity == 0 {
            return Err(ClientError::BadConfig("outbox and inbox capacities must be > 0".into()));
        }
        if config.max_packet_len < crate::codec::PACKET_HEADER_LEN + crate::codec::MESSAGE_FIXED_LEN
        {
            return Err(ClientError::BadConfig("max_packet_len is too small".into()));
        }
        if !(config.tw_delay_factor.is_finite() && config.tw_delay_factor >= 0.0) {
            return Err(ClientError::BadConfig("tw_delay_factor must be >= 0".into()));
        }
        let clock = MoosClock::new(config.time_warp)?;
        let (handle, mail, shared) = shared::new_client(config, clock);
        tokio::spawn(conn::run(shared));
        Ok((handle, mail))
    }
}

/// Check a registration interval: finite and ≥ 0.
pub(crate) fn check_interval(interval: f64) -> Result<(), ClientError> {
    if interval.is_finite() && interval >= 0.0 {
        Ok(())
    } else {
        Err(ClientError::BadInterval(interval))
    }
}

/// This machine's host name, as `gethostname` would give it (for the welcome's same-host test).
pub(crate) fn local_hostname() -> Option<String> {
    let from_file = |p: &str| {
        std::fs::read_to_string(p).ok().map(|s| s.trim().to_string()).filter(|s| !s.is_empty())
    };
    from_file("/proc/sys/kernel/hostname")
        .or_else(|| from_file("/etc/hostname"))
        .or_else(|| std::env::var("HOSTNAME").ok().filter(|s| !s.is_empty()))
}
