//! `mmocic db`: standalone MOOSDB (cli.md "MOOS plumbing", moos-wire.md §14).

use crate::setup::{self, Threads};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::Parser;
use mission_files::moos::MoosFile;
use moos_bridge::db::{self, DbConfig};
use tracing::{info, warn};

/// Standalone MOOSDB, compatible with C++ MOOS V10 clients.
///
/// Flags are spelled as the C++ MOOSDB's (`--moos_port=N`); they override the mission file's
/// global keys (ServerPort, Community, MOOSTimeWarp, ClientTimeout, WarningLatency).
#[derive(Debug, Parser)]
#[command(
    name = "mmocic db",
    bin_name = "mmocic db",
    version,
    about = "Standalone MOOSDB, compatible with C++ MOOS V10 clients (binds 127.0.0.1 unless --bind)"
)]
struct Args {
    /// Mission file (default `Mission.moos`; a missing default file is fine).
    mission: Option<PathBuf>,
    /// MOOS name given by pAntler (`MOOSDB <mission> MOOSDB`); ignored.
    #[arg(hide = true)]
    moos_name: Option<String>,
    /// Listen port (overrides ServerPort; default 9000).
    #[arg(long = "moos_port")]
    moos_port: Option<u16>,
    /// Community name (overrides Community; default `#1`).
    #[arg(long = "moos_community")]
    moos_community: Option<String>,
    /// Time warp, 0 < W <= 400 (overrides MOOSTimeWarp; default 1).
    #[arg(long = "moos_time_warp")]
    moos_time_warp: Option<f64>,
    /// Client silence timeout in seconds (overrides ClientTimeout; default 5).
    #[arg(long = "moos_timeout")]
    moos_timeout: Option<f64>,
    /// Per-client write spacing in ms: `name:ms,pattern:ms,ms`.
    #[arg(long = "response")]
    response: Option<String>,
    /// Latency warning threshold in ms (overrides WarningLatency; default 50).
    #[arg(long = "warning_latency")]
    warning_latency: Option<f64>,
    /// Address to listen on (default 127.0.0.1; the mission's ServerHost if it is an IP
    /// address). An address beyond loopback also needs --allow_remote (or AllowRemote = true).
    #[arg(long = "bind")]
    bind: Option<IpAddr>,
    /// Allow listening beyond loopback (MOOS has no authentication: anyone who can reach
    /// the port can read and write every variable).
    #[arg(long = "allow_remote")]
    allow_remote: bool,
    /// Bound of each client's outbound queue in KiB (MaxQueueKB, default 8192); a client
    /// that stops reading and overruns it is disconnected.
    #[arg(long = "max_queue_kb")]
    max_queue_kb: Option<usize>,
    /// Largest packet accepted from a client, KiB (MaxPacketKB, default 65536).
    #[arg(long = "max_packet_kb")]
    max_packet_kb: Option<usize>,
    /// Most connections at once (MaxClients, default 2000); more get a poison packet.
    #[arg(long = "max_clients")]
    max_clients: Option<usize>,
    /// Most variables (MaxVariables, default 200000).
    #[arg(long = "max_variables")]
    max_variables: Option<usize>,
    /// Most variables one client may create (MaxVariablesPerClient, default 20000).
    #[arg(long = "max_variables_per_client")]
    max_variables_per_client: Option<usize>,
    /// Longest client name, variable name, source or community, bytes (MaxNameLength, 1024).
    #[arg(long = "max_name_len")]
    max_name_len: Option<usize>,
    /// Largest message a client may publish, KiB (MaxMessageKB, default 4096, at most half
    /// of --max_queue_kb).
    #[arg(long = "max_message_kb")]
    max_message_kb: Option<usize>,
    /// Most wildcard registrations per client (MaxWildcardsPerClient, default 256).
    #[arg(long = "max_wildcards_per_client")]
    max_wildcards_per_client: Option<usize>,
    /// Most writer names remembered per variable (MaxWritersPerVariable, default 1024).
    #[arg(long = "max_writers_per_variable")]
    max_writers_per_variable: Option<usize>,
    /// Size bound of DB_VARSUMMARY and DB_RWSUMMARY, KiB (MaxSummaryKB, default 256).
    #[arg(long = "max_summary_kb")]
    max_summary_kb: Option<usize>,
    /// Seconds a begun packet has to arrive whole (FrameTimeout, default 10).
    #[arg(long = "frame_timeout")]
    frame_timeout: Option<f64>,
    /// Log lines per second one client may cause (LogRatePerClient, default 5).
    #[arg(long = "log_rate_per_client")]
    log_rate_per_client: Option<f64>,
    /// Comma-separated clients allowed to send DB_CLEAR and write DB_* variables
    /// (DBAdmins; default: everybody, as in MOOS).
    #[arg(long = "db_admins")]
    db_admins: Option<String>,
    /// Accepted for compatibility with the C++ MOOSDB; no effect here.
    #[arg(long = "moos_suicide_disable", hide = true)]
    _suicide_disable: bool,
    #[arg(long = "moos_no_colour", hide = true)]
    _no_colour: bool,
    #[arg(long = "tcpnodelay", hide = true)]
    _tcpnodelay: bool,
    #[arg(short = 'd', long = "dns", hide = true)]
    _dns: bool,
    #[arg(short = 'b', long = "moos_boost", hide = true)]
    _boost: bool,
    #[arg(long = "print_heart_beat", hide = true)]
    _heart_beat: bool,
    #[arg(long = "moos_suicide_print", hide = true)]
    _suicide_print: bool,
    #[arg(long = "moos_suicide_channel", hide = true)]
    _suicide_channel: Option<String>,
    #[arg(long = "moos_suicide_port", hide = true)]
    _suicide_port: Option<String>,
    #[arg(long = "moos_suicide_phrase", hide = true)]
    _suicide_phrase: Option<String>,
    #[arg(long = "audit_port", hide = true)]
    _audit_port: Option<String>,
    #[arg(long = "event_log", hide = true)]
    _event_log: Option<String>,
    #[arg(long = "webserver_port", hide = true)]
    _webserver_port: Option<String>,
    #[arg(long = "moos_file", hide = true)]
    _moos_file: Option<String>,
}

/// Issue 18 (soak bench): glibc malloc raises its mmap threshold after the first multi-MiB
/// free, so later big frames and values come from the heap arenas and stay resident after the
/// client that sent them has left (+27 MB after 300 MiB of 3 MiB values). A fixed 1 MiB
/// threshold hands such buffers back to the system when they are freed (+3.5 MB). glibc reads
/// the setting only at start-up, so the DB re-executes itself once with it set (same pid, same
/// arguments); a user's own `MALLOC_MMAP_THRESHOLD_` is kept, and if the exec fails the DB
/// simply runs on. Ignored by other allocators.
///
/// Measured without it (session 9 soak, load 6-7, three runs each): RSS after attack 7 (1 MiB
/// keys) +18 to +22.5 MB instead of +0.1 MB, after attack 2 +10.6 to +13.5 MB instead of
/// +3.2 MB; the cost is the pair's p99 under attack 2 (3 MiB values mapped and unmapped):
/// 32-40 ms with it, 15-18 ms without.
fn give_back_big_buffers() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        use std::os::unix::process::CommandExt;
        const KEY: &str = "MALLOC_MMAP_THRESHOLD_";
        if std::env::var_os(KEY).is_some() {
            return;
        }
        let Ok(exe) = std::env::current_exe() else { return };
        // Only returns on failure.
        let _ = std::process::Command::new(exe)
            .args(std::env::args_os().skip(1))
            .env(KEY, "1048576")
            .exec();
    }
}

/// Runs the DB until SIGINT/SIGTERM.
pub(crate) fn db(args: &[String]) -> anyhow::Result<ExitCode> {
    let args = match setup::args::<Args>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
    };
    give_back_big_buffers();
    // Logging never blocks the DB (a stderr pipe nobody reads would freeze every client).
    setup::logging_non_blocking("info");

    let mut cfg = DbConfig::default();
    let mut port: u16 = 9000;
    let mut bind: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);
    let mut bind_from = String::new();
    let mut allow_remote = args.allow_remote;
    let (path, explicit) = match &args.mission {
        Some(p) => (p.clone(), true),
        None => (PathBuf::from("Mission.moos"), false),
    };
    if path.exists() || explicit {
        if !path.exists() {
            // The C++ MOOSDB runs with defaults when its mission file is missing.
            warn!(file = %path.display(), "mission file not found, using defaults");
        } else {
            let m = MoosFile::read(&path).with_context(|| format!("reading {}", path.display()))?;
            let file = db::mission::apply_mission(&m, &mut cfg)?;
            if let Some(p) = file.port {
                port = p;
            }
            if let Some(a) = file.allow_remote {
                allow_remote = a;
            }
            if let Some((ip, from)) = file.bind {
                bind = ip;
                bind_from = from;
            }
        }
    }
    if let Some(p) = args.moos_port {
        port = p;
    }
    if let Some(c) = args.moos_community {
        cfg.community = c;
    }
    if let Some(w) = args.moos_time_warp {
        cfg.time_warp = w;
    }
    if let Some(t) = args.moos_timeout {
        cfg.client_timeout = db::duration_setting("--moos_timeout", t)?;
    }
    if let Some(t) = args.frame_timeout {
        cfg.frame_timeout = db::duration_setting("--frame_timeout", t)?;
    }
    if let Some(r) = args.log_rate_per_client {
        cfg.log_rate_per_client = r;
    }
    if let Some(a) = &args.db_admins {
        cfg.admins = db::mission::split_names(a);
    }
    let kib = |name: &str, v: usize| {
        v.checked_mul(1024).ok_or_else(|| anyhow::anyhow!("--{name} {v} is too large"))
    };
    if let Some(v) = args.max_queue_kb {
        cfg.set_outbox_limit(kib("max_queue_kb", v)?);
    }
    if let Some(v) = args.max_packet_kb {
        cfg.max_packet_len = kib("max_packet_kb", v)?;
    }
    let limits: [(Option<usize>, &mut usize); 8] = [
        (args.max_clients, &mut cfg.max_clients),
        (args.max_variables, &mut cfg.max_variables),
        (args.max_name_len, &mut cfg.max_name_len),
        (
            args.max_message_kb.map(|v| kib("max_message_kb", v)).transpose()?,
            &mut cfg.max_message_bytes,
        ),
        (args.max_wildcards_per_client, &mut cfg.max_wildcards_per_client),
        (args.max_writers_per_variable, &mut cfg.max_writers_per_variable),
        (
            args.max_summary_kb.map(|v| kib("max_summary_kb", v)).transpose()?,
            &mut cfg.summary_max_bytes,
        ),
        (args.max_variables_per_client, &mut cfg.max_variables_per_client),
    ];
    for (v, field) in limits {
        if let Some(v) = v {
            *field = v;
        }
    }
    if let Some(r) = &args.response {
        cfg.response = db::parse_response_list(r)?;
    }
    if let Some(l) = args.warning_latency {
        cfg.warning_latency_ms = l;
    }
    if let Some(b) = args.bind {
        bind = b;
        bind_from = format!("--bind {b}");
    }
    if !bind.is_loopback() {
        // Deviation: the C++ MOOSDB listens on every interface; we listen beyond loopback
        // only when asked twice (an address, and --allow_remote / AllowRemote = true).
        if !allow_remote {
            bail!(
                "{bind_from}: listening on {bind} would let other machines read and write every \
                 variable (MOOS has no authentication); pass --allow_remote or set \
                 AllowRemote = true to do so"
            );
        }
        warn!(%bind, "listening beyond loopback: any host that reaches this port can read and write every variable");
    }
    cfg.validate().map_err(anyhow::Error::msg)?;

    // One thread (issue 12, target 4): the DB state is one mutex anyway, and on one thread a
    // reader's wake-ups of the subscribers' writers queue behind the other readers that are
    // ready, so their mail shares packets and sends; no cross-thread wake-ups (futex) either.
    // Measured against the multi-thread runtime under bench-db's 32 x 32 x 100 Hz load: about
    // 20% less CPU per delivered message and 60% fewer sends (s8-db report).
    let rt = setup::runtime(Threads::Current)?;
    rt.block_on(async move {
        let addr = SocketAddr::new(bind, port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .with_context(|| format!("cannot listen on {addr}"))?;
        info!(addr = %listener.local_addr().unwrap_or(addr), "mmocic db ready");
        db::run(listener, cfg, shutdown_signal()).await?;
        Ok::<_, anyhow::Error>(())
    })?;
    Ok(ExitCode::SUCCESS)
}

async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}
