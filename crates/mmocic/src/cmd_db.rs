//! `mmocic db`: standalone MOOSDB (cli.md "MOOS plumbing", moos-wire.md §14).

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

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
    /// Address to listen on (default 127.0.0.1; the mission's ServerHost if it is an IP address).
    #[arg(long = "bind")]
    bind: Option<IpAddr>,
    /// Bound of each client's outbound queue in KiB; a client that stops reading and
    /// overruns it is disconnected.
    #[arg(long = "max_queue_kb", default_value_t = 8192)]
    max_queue_kb: usize,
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

fn parse_num<T: std::str::FromStr>(
    e: &mission_files::moos::Entry,
    what: &str,
) -> anyhow::Result<T> {
    e.value
        .parse()
        .map_err(|_| anyhow::anyhow!("{}: {what} {:?} is not a valid number", e.location, e.value))
}

/// Runs the DB until SIGINT/SIGTERM.
pub fn db(args: &[String]) -> anyhow::Result<ExitCode> {
    let args = match Args::try_parse_from(args) {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return Ok(ExitCode::from(code));
        }
    };
    crate::logging::init("info");

    let mut cfg = DbConfig::default();
    let mut port: u16 = 9000;
    let mut bind: IpAddr = IpAddr::V4(Ipv4Addr::LOCALHOST);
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
            if let Some(e) = m.global("ServerPort") {
                port = parse_num(e, "ServerPort")?;
            }
            if let Some(e) = m.global("Community") {
                cfg.community = e.value.clone();
            }
            if let Some(e) = m.global("MOOSTimeWarp") {
                cfg.time_warp = parse_num(e, "MOOSTimeWarp")?;
            }
            if let Some(e) = m.global("ClientTimeout") {
                cfg.client_timeout =
                    Duration::from_secs_f64(parse_num::<f64>(e, "ClientTimeout")?.max(0.1));
            }
            if let Some(e) = m.global("WarningLatency") {
                cfg.warning_latency_ms = parse_num(e, "WarningLatency")?;
            }
            // Not a C++ MOOSDB key for listening (it binds every interface); we bind to
            // ServerHost when it is an explicit IP address, else to loopback.
            if let Some(e) = m.global("ServerHost") {
                if let Ok(ip) = e.value.parse::<IpAddr>() {
                    bind = ip;
                }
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
        if !(t.is_finite() && t > 0.0) {
            bail!("--moos_timeout must be a positive number of seconds, got {t}");
        }
        cfg.client_timeout = Duration::from_secs_f64(t);
    }
    if let Some(r) = &args.response {
        cfg.response = db::parse_response_list(r).map_err(anyhow::Error::msg)?;
    }
    if let Some(l) = args.warning_latency {
        cfg.warning_latency_ms = l;
    }
    if let Some(b) = args.bind {
        bind = b;
    }
    cfg.outbox_limit_bytes = args.max_queue_kb.max(64) * 1024;
    if !(cfg.time_warp > 0.0 && cfg.time_warp <= 400.0) {
        bail!("time warp must be in (0, 400], got {}", cfg.time_warp);
    }

    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the async runtime")?;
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
