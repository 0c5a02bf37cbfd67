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
mod outbox;
pub mod text;

use std::future::Future;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::watch;
use tokio::task::JoinSet;
use tracing::{info, warn};

pub use text::{parse_response_list, wildcard_match, ResponseRule};

use crate::codec::DEFAULT_MAX_PACKET_LEN;

/// DB settings (command line and mission file, spec §14).
#[derive(Debug, Clone)]
pub struct DbConfig {
    /// Community name (`Community` / `--moos_community`); C++ default `#1`.
    pub community: String,
    /// Time warp (`MOOSTimeWarp` / `--moos_time_warp`), 0 < warp ≤ 400.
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
    /// Largest packet accepted from a client.
    pub max_packet_len: usize,
    /// Bound of each client's outbound queue, bytes; overrunning it disconnects the client.
    pub outbox_limit_bytes: usize,
    /// Period of the DB-variable refresh (§12), real time.
    pub refresh_period: Duration,
}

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
        }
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
}

impl Shared {
    pub fn core(&self) -> std::sync::MutexGuard<'_, core::Core> {
        // Processing never leaves the state half-updated in a way that would make further
        // service unsafe, so a poisoned lock (a panic elsewhere) is taken over.
        self.core.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// Serves MOOS clients on `listener` until `shutdown` completes, then closes every
/// connection and returns.
pub async fn run(
    listener: TcpListener,
    config: DbConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<(), DbError> {
    if !(config.time_warp > 0.0 && config.time_warp <= 400.0) {
        return Err(DbError::Config(format!(
            "time warp {} outside 0 < warp <= 400",
            config.time_warp
        )));
    }
    let cfg = Arc::new(config);
    let (stop_tx, stop_rx) = watch::channel(false);
    let shared = Arc::new(Shared {
        cfg: cfg.clone(),
        core: Mutex::new(core::Core::new(cfg.clone())),
        shutdown: stop_rx,
    });
    if let Ok(addr) = listener.local_addr() {
        info!(%addr, community = %cfg.community, warp = cfg.time_warp, "MOOSDB listening");
    }
    let mut tasks = JoinSet::new();
    {
        let shared = shared.clone();
        tasks.spawn(async move { refresher(shared).await });
    }
    tokio::pin!(shutdown);
    let mut next_id: u64 = 1;
    let mut accept_errors = 0u32;
    let result = loop {
        while tasks.try_join_next().is_some() {}
        tokio::select! {
            _ = &mut shutdown => break Ok(()),
            r = listener.accept() => match r {
                Ok((stream, peer)) => {
                    accept_errors = 0;
                    let id = next_id;
                    next_id += 1;
                    let shared = shared.clone();
                    tasks.spawn(async move { conn::serve(shared, stream, peer, id).await });
                }
                Err(e) => {
                    // Transient errors (EMFILE, ECONNABORTED) must not end the DB; back off.
                    accept_errors += 1;
                    warn!(error = %e, "accept failed");
                    if accept_errors > 1000 {
                        break Err(DbError::Accept(e));
                    }
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
            }
        }
    };
    info!("MOOSDB shutting down");
    let _ = stop_tx.send(true);
    let _ = tokio::time::timeout(Duration::from_secs(3), async {
        while tasks.join_next().await.is_some() {}
    })
    .await;
    tasks.abort_all();
    result
}

async fn refresher(shared: Arc<Shared>) {
    let period =
        shared.cfg.refresh_period.div_f64(shared.cfg.time_warp).max(Duration::from_millis(20));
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
