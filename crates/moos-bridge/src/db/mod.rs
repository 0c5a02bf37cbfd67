//! Our MOOSDB (spec §6-§16): a tokio server compatible with C++ V10 (and legacy) clients.
//!
//! [`run`] takes an already bound [`TcpListener`] and a shutdown future. Every connection gets
//! its own handshake task (with a timeout, so a silent socket blocks nobody, unlike the C++ DB,
//! §15), a reader task and a writer task fed by a bounded [`outbox::Outbox`]. The DB state is a
//! single mutex held only while a packet is processed, never across an `.await`. Mail is pushed
//! to subscribers as soon as it is produced (spec §9 allows sooner delivery), and each writer
//! batches everything queued into as few packets and writes as possible.
//!
//! Deliberate deviations from the C++ MOOSDB are commented where they are implemented; in
//! short: strict packet validation (a malformed packet closes that connection), per-connection
//! handshake timeout (banner included) and banners accepted in pieces, no 100 ms handshake
//! pause, immediate mail push, DB variables refreshed every 2 s by a timer (not only when
//! packets arrive) and named `MOOSDB_<community>` from the start, wildcard app patterns
//! checked for every new writer, `'/'` removing its filter, bounded outboxes (a client that
//! stops reading is dropped) and UTC times in DB_VARSUMMARY.

mod conn;
mod core;
mod logsink;
pub mod mission;
mod outbox;
pub mod text;

use std::future::Future;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::io::AsyncWriteExt;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::task::JoinSet;
use tracing::{info, warn};

pub use logsink::NonBlockingStderr;
pub use text::{parse_response_list, wildcard_match, ResponseListError, ResponseRule};

use crate::codec::{poison_message, Packet, DEFAULT_MAX_PACKET_LEN};

/// DB settings (command line and mission file, spec §14).
///
/// The fields after `refresh_period` are resource limits that the C++ MOOSDB does not have
/// (README, compatibility section); their defaults are sized for a large community (1,000
/// clients, 100,000 variables). Each is a mission-file key and an `mmocic db` flag.
#[derive(Debug, Clone)]
pub struct DbConfig {
    /// Community name (`Community` / `--moos_community`); C++ default `#1`.
    pub community: String,
    /// Time warp (`MOOSTimeWarp` / `--moos_time_warp`), [`MIN_TIME_WARP`] ≤ warp ≤ 400.
    pub time_warp: f64,
    /// Silence after which a client is dropped (`ClientTimeout` / `--moos_timeout`), real time.
    pub client_timeout: Duration,
    /// Time a new connection has to deliver banner and handshake.
    pub handshake_timeout: Duration,
    /// Per-client write spacing (`--response`), sent as `dval2` of timing echoes.
    pub response: Vec<ResponseRule>,
    /// Host name announced in the welcome (`hostname=...`).
    pub hostname: String,
    /// Latency above which timing messages are logged (`--warning_latency`), ms.
    pub warning_latency_ms: f64,
    /// Largest packet accepted from a client (`MaxPacketKB` / `--max_packet_kb`).
    pub max_packet_len: usize,
    /// Bound of each client's outbound queue, bytes, counting what its writer has taken and
    /// not yet written (`MaxQueueKB` / `--max_queue_kb`); overrunning it disconnects the
    /// client. An empty queue always admits one message.
    pub outbox_limit_bytes: usize,
    /// Period of the DB-variable refresh (§12), real time.
    pub refresh_period: Duration,
    /// Most connections served at once, handshakes included (`MaxClients` /
    /// `--max_clients`); further connections get a poison packet and are closed.
    pub max_clients: usize,
    /// Most variables the DB holds (`MaxVariables` / `--max_variables`); writes and
    /// registrations that would create more are refused.
    pub max_variables: usize,
    /// Most variables one client may create, by writing or registering a name the DB does
    /// not hold yet (`MaxVariablesPerClient` / `--max_variables_per_client`); further ones
    /// are refused. The count is per client name and stays when the client leaves, as its
    /// variables do.
    pub max_variables_per_client: usize,
    /// Longest client name, variable name, source and community, bytes (`MaxNameLength` /
    /// `--max_name_len`); longer ones are refused.
    pub max_name_len: usize,
    /// Largest message a client may publish, bytes on the wire (`MaxMessageKB` /
    /// `--max_message_kb`). Half the queue bound applies if that is smaller, so that every
    /// subscriber's queue can take such a message. Larger writes are refused.
    pub max_message_bytes: usize,
    /// Most wildcard registrations one client holds (`MaxWildcardsPerClient` /
    /// `--max_wildcards_per_client`).
    pub max_wildcards_per_client: usize,
    /// Most distinct writer names remembered per variable (`MaxWritersPerVariable` /
    /// `--max_writers_per_variable`); later writers still write, but are not remembered for
    /// wildcard app patterns and DB_RWSUMMARY.
    pub max_writers_per_variable: usize,
    /// Size bound of DB_VARSUMMARY, DB_RWSUMMARY and a `Q VAR_SUMMARY` reply, bytes
    /// (`MaxSummaryKB` / `--max_summary_kb`); longer ones end in `...`.
    pub summary_max_bytes: usize,
    /// Time a packet, once begun, has to arrive whole (`FrameTimeout` / `--frame_timeout`).
    pub frame_timeout: Duration,
    /// Log lines per second each client may cause, with a burst of ten times that
    /// (`LogRatePerClient` / `--log_rate_per_client`); the rest is counted and summarised.
    pub log_rate_per_client: f64,
    /// Clients allowed to send `Q DB_CLEAR` and to write the DB's own variables
    /// (`DBAdmins` / `--db_admins`); empty: everybody (MOOS behaviour).
    pub admins: Vec<String>,
}

/// Smallest accepted time warp (`MOOSTimeWarp`); below it the DB's timers overflow.
pub const MIN_TIME_WARP: f64 = 1e-3;
/// Longest accepted duration setting (client and frame timeouts), seconds (about 31 years).
pub const MAX_DURATION_SECS: f64 = 1e9;

impl Default for DbConfig {
    fn default() -> Self {
        Self {
            community: "#1".to_string(),
            time_warp: 1.0,
            client_timeout: Duration::from_secs(5),
            handshake_timeout: Duration::from_secs(5),
            response: Vec::new(),
            hostname: local_hostname(),
            warning_latency_ms: 50.0,
            max_packet_len: DEFAULT_MAX_PACKET_LEN,
            outbox_limit_bytes: 8 * 1024 * 1024,
            refresh_period: Duration::from_secs(2),
            max_clients: 2000,
            max_variables: 200_000,
            max_variables_per_client: 20_000,
            max_name_len: 1024,
            max_message_bytes: 4 * 1024 * 1024,
            max_wildcards_per_client: 256,
            max_writers_per_variable: 1024,
            summary_max_bytes: 256 * 1024,
            frame_timeout: Duration::from_secs(10),
            log_rate_per_client: 5.0,
            admins: Vec::new(),
        }
    }
}

/// A duration setting given in seconds: finite, positive and at most [`MAX_DURATION_SECS`].
pub fn duration_setting(name: &str, secs: f64) -> Result<Duration, DbError> {
    if !(secs.is_finite() && secs > 0.0 && secs <= MAX_DURATION_SECS) {
        return Err(DbError::Config(format!(
            "{name} must be a number of seconds in (0, {MAX_DURATION_SECS:e}], got {secs}"
        )));
    }
    Duration::try_from_secs_f64(secs)
        .map_err(|e| DbError::Config(format!("{name} = {secs} s: {e}")))
}

/// The smallest outbox bound the DB accepts (`MaxQueueKB` / `--max_queue_kb` below it are
/// raised to it).
pub const MIN_OUTBOX_LIMIT_BYTES: usize = 64 * 1024;

impl DbConfig {
    /// Sets the per-client outbox bound, at least [`MIN_OUTBOX_LIMIT_BYTES`].
    pub fn set_outbox_limit(&mut self, bytes: usize) {
        self.outbox_limit_bytes = bytes.max(MIN_OUTBOX_LIMIT_BYTES);
    }

    /// The largest message a client may publish: `max_message_bytes`, at most half the
    /// queue bound.
    pub fn effective_max_message(&self) -> usize {
        self.max_message_bytes.min(self.outbox_limit_bytes / 2).max(1)
    }

    /// Checks every setting; the DB refuses to start with any of these errors.
    pub fn validate(&self) -> Result<(), DbError> {
        let bad = |m: String| Err(DbError::Config(m));
        if !(self.time_warp >= MIN_TIME_WARP && self.time_warp <= 400.0) {
            return bad(format!(
                "time warp {} outside {MIN_TIME_WARP} <= warp <= 400",
                self.time_warp
            ));
        }
        for (name, d) in [
            ("client timeout", self.client_timeout),
            ("handshake timeout", self.handshake_timeout),
            ("refresh period", self.refresh_period),
            ("frame timeout", self.frame_timeout),
        ] {
            duration_setting(name, d.as_secs_f64())?;
        }
        // The refresher runs every refresh_period / warp: that must be a duration too.
        duration_setting(
            "refresh period / time warp",
            self.refresh_period.as_secs_f64() / self.time_warp,
        )?;
        for (name, v) in [
            ("max_clients", self.max_clients),
            ("max_variables", self.max_variables),
            ("max_variables_per_client", self.max_variables_per_client),
            ("max_name_len", self.max_name_len),
            ("max_packet_len", self.max_packet_len),
            ("max_message_bytes", self.max_message_bytes),
            ("max_wildcards_per_client", self.max_wildcards_per_client),
            ("max_writers_per_variable", self.max_writers_per_variable),
            ("summary_max_bytes", self.summary_max_bytes),
        ] {
            if v == 0 {
                return bad(format!("{name} must be at least 1"));
            }
        }
        if self.max_packet_len > i32::MAX as usize {
            return bad(format!("max_packet_len {} exceeds {}", self.max_packet_len, i32::MAX));
        }
        if !(self.log_rate_per_client.is_finite() && self.log_rate_per_client > 0.0) {
            return bad(format!(
                "log_rate_per_client must be a positive number, got {}",
                self.log_rate_per_client
            ));
        }
        if !(self.warning_latency_ms.is_finite()) {
            return bad(format!("warning latency {} is not finite", self.warning_latency_ms));
        }
        Ok(())
    }
}

/// This machine's host name (as `gethostname` would give it), or `localhost`.
pub fn local_hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "localhost".to_string())
}

/// Errors that end the whole DB.
#[derive(Debug, thiserror::Error)]
pub enum DbError {
    /// The configuration is unusable.
    #[error("invalid DB configuration: {0}")]
    Config(String),
    /// Accepting connections failed for good.
    #[error("accepting connections failed: {0}")]
    Accept(#[source] std::io::Error),
}

/// Shared between all connection tasks.
pub(crate) struct Shared {
    pub cfg: Arc<DbConfig>,
    pub core: Mutex<core::Core>,
    pub shutdown: watch::Receiver<bool>,
    /// Connections being served (handshakes included).
    pub live: AtomicUsize,
}

impl Shared {
    pub(crate) fn core(&self) -> std::sync::MutexGuard<'_, core::Core> {
        // Processing never leaves the state half-updated in a way that would make further
        // service unsafe, so a poisoned lock (a panic elsewhere) is taken over.
        self.core.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Counts a connection in [`Shared::live`] for as long as it lives.
pub(crate) struct LiveGuard(Arc<Shared>);

impl Drop for LiveGuard {
    fn drop(&mut self) {
        self.0.live.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Connections refused at once, beyond which the excess is closed without a word.
const MAX_REFUSALS_IN_FLIGHT: usize = 64;

/// Serves MOOS clients on `listener` until `shutdown` completes, then closes every
/// connection and returns.
pub async fn run(
    listener: TcpListener,
    config: DbConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<(), DbError> {
    config.validate()?;
    let cfg = Arc::new(config);
    let (stop_tx, stop_rx) = watch::channel(false);
    let shared = Arc::new(Shared {
        cfg: cfg.clone(),
        core: Mutex::new(core::Core::new(cfg.clone())),
        shutdown: stop_rx,
        live: AtomicUsize::new(0),
    });
    if let Ok(addr) = listener.local_addr() {
        info!(%addr, community = %cfg.community, warp = cfg.time_warp, "MOOSDB listening");
    }
    let mut tasks = JoinSet::new();
    {
        let shared = shared.clone();
        tasks.spawn(async move { refresher(shared).await });
    }
    let refusing = Arc::new(AtomicUsize::new(0));
    // A descriptor held in reserve: when accept fails for lack of descriptors, it is given
    // up for a moment to take the waiting connection and refuse it politely.
    let mut spare = std::fs::File::open("/dev/null").ok();
    tokio::pin!(shutdown);
    let mut next_id: u64 = 1;
    let mut backoff = Duration::from_millis(10);
    let mut last_warn: Option<std::time::Instant> = None;
    let mut suppressed = 0u64;
    loop {
        while tasks.try_join_next().is_some() {}
        tokio::select! {
            _ = &mut shutdown => break,
            r = listener.accept() => match r {
                Ok((stream, peer)) => {
                    backoff = Duration::from_millis(10);
                    let id = next_id;
                    next_id += 1;
                    if shared.live.load(Ordering::SeqCst) >= cfg.max_clients {
                        let reason = format!("too many clients (MaxClients = {})", cfg.max_clients);
                        refuse(stream, reason, &refusing, shared.core().now(), false);
                        continue;
                    }
                    shared.live.fetch_add(1, Ordering::SeqCst);
                    let guard = LiveGuard(shared.clone());
                    let shared = shared.clone();
                    tasks.spawn(async move {
                        let _guard = guard;
                        conn::serve(shared, stream, peer, id).await
                    });
                    let _ = peer;
                }
                Err(e) => {
                    // Deviation: no accept error ends the DB (the C++ DB's listener thread
                    // would spin). Out of descriptors: refuse the waiting connection with the
                    // spare one; anything else: back off, up to 1 s.
                    let out_of_fds = matches!(e.raw_os_error(), Some(c) if c == EMFILE || c == ENFILE);
                    let now = std::time::Instant::now();
                    if last_warn.is_none_or(|t| now.duration_since(t) >= Duration::from_secs(5)) {
                        warn!(error = %e, suppressed, "accept failed");
                        last_warn = Some(now);
                        suppressed = 0;
                    } else {
                        suppressed += 1;
                    }
                    if out_of_fds && spare.take().is_some() {
                        let mut refused = false;
                        if let Ok(Ok((stream, _))) = tokio::time::timeout(Duration::from_millis(50), listener.accept()).await {
                            let reason = "DB out of file descriptors: try again later".to_string();
                            refuse(stream, reason, &refusing, shared.core().now(), true);
                            refused = true;
                        }
                        spare = std::fs::File::open("/dev/null").ok();
                        if refused && spare.is_some() {
                            continue;
                        }
                    }
                    tokio::time::sleep(backoff).await;
                    backoff = (backoff * 2).min(Duration::from_secs(1));
                }
            }
        }
    }
    info!("MOOSDB shutting down");
    let _ = stop_tx.send(true);
    let _ = tokio::time::timeout(Duration::from_secs(3), async {
        while tasks.join_next().await.is_some() {}
    })
    .await;
    tasks.abort_all();
    Ok(())
}

/// `EMFILE` / `ENFILE` (Linux and the BSDs agree on these numbers).
const EMFILE: i32 = 24;
const ENFILE: i32 = 23;

/// Sends a poison packet with `reason` to a connection we will not serve and closes it:
/// in the background and bounded in time (the client's handshake is read and discarded, so
/// that closing does not reset the connection before the poison is read); beyond
/// [`MAX_REFUSALS_IN_FLIGHT`], or when `at_once`, the poison is written without waiting.
fn refuse(
    stream: tokio::net::TcpStream,
    reason: String,
    refusing: &Arc<AtomicUsize>,
    now: f64,
    at_once: bool,
) {
    let mut buf = bytes::BytesMut::new();
    if Packet::single(poison_message(reason.as_bytes(), now)).encode(&mut buf).is_err() {
        return;
    }
    if at_once || refusing.fetch_add(1, Ordering::SeqCst) >= MAX_REFUSALS_IN_FLIGHT {
        if !at_once {
            refusing.fetch_sub(1, Ordering::SeqCst);
        }
        let _ = stream.try_write(&buf);
        return;
    }
    let refusing = refusing.clone();
    tokio::spawn(async move {
        let mut stream = stream;
        let _ = tokio::time::timeout(Duration::from_secs(1), async {
            let _ = stream.write_all(&buf).await;
            let _ = stream.shutdown().await;
            let mut sink = [0u8; 1024];
            while let Ok(n) = tokio::io::AsyncReadExt::read(&mut stream, &mut sink).await {
                if n == 0 {
                    break;
                }
            }
        })
        .await;
        refusing.fetch_sub(1, Ordering::SeqCst);
    });
}

async fn refresher(shared: Arc<Shared>) {
    // validate() made sure this quotient is a representable duration.
    let period =
        Duration::try_from_secs_f64(shared.cfg.refresh_period.as_secs_f64() / shared.cfg.time_warp)
            .unwrap_or(Duration::from_secs(2))
            .max(Duration::from_millis(20));
    let mut stop = shared.shutdown.clone();
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            _ = tick.tick() => shared.core().maybe_refresh(),
            _ = stop.changed() => return,
        }
    }
}
