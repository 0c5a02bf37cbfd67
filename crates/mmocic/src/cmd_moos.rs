//! `mmocic db | poke | scope | bench-db` (cli.md, "MOOS plumbing").

use crate::setup::{self, Threads};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use anyhow::{bail, Context};
use clap::Parser;
use mission_files::moos::MoosFile;
use moos_bridge::client::tools::bench::{self, BenchConfig};
use moos_bridge::client::tools::{display_value, parse_poke_word, PokeArg, PokeValue};
use moos_bridge::client::{Client, ClientConfig, ClientHandle, MailReceiver, Value};
use moos_bridge::codec::Message;

pub(crate) fn db(args: &[String]) -> anyhow::Result<ExitCode> {
    crate::cmd_db::db(args)
}

/// Where the DB is: `--host/--port` flags, then `host=`/`port=` words (poke), then the
/// mission's ServerHost/ServerPort, then `localhost:9000` (CMOOSApp's defaults).
fn db_address(
    mission: Option<&Path>,
    host: Option<String>,
    port: Option<u16>,
) -> anyhow::Result<(String, u16, f64)> {
    let mut h = "localhost".to_string();
    let mut p = 9000u16;
    let mut warp = 1.0;
    if let Some(m) = mission {
        let f = MoosFile::read(m).with_context(|| format!("reading {}", m.display()))?;
        if let Some(host) = f.server_host() {
            h = host.to_string();
        }
        if let Some(port) = f.server_port()? {
            p = port;
        }
        if let Some(w) = f.time_warp()? {
            warp = w;
        }
    }
    if let Some(x) = host {
        h = x;
    }
    if let Some(x) = port {
        p = x;
    }
    Ok((h, p, warp))
}

async fn connect_tool(
    cfg: ClientConfig,
    wait: Duration,
) -> anyhow::Result<(ClientHandle, MailReceiver)> {
    let what = format!("{}:{}", cfg.host, cfg.port);
    match tokio::time::timeout(wait, Client::connect(cfg)).await {
        Ok(Ok(c)) => Ok(c),
        Ok(Err(e)) => Err(e).with_context(|| format!("connecting to the MOOSDB at {what}")),
        Err(_) => bail!("no MOOSDB answered at {what} within {:.1} s", wait.as_secs_f64()),
    }
}

fn is_mission_word(w: &str) -> bool {
    w.ends_with(".moos") || w.ends_with(".moos++")
}

/// Write variables to a MOOSDB, like MOOS-IvP's uPokeDB.
///
/// Each VAR=VALUE posts a double when VALUE is a number, else a string; VAR:=VALUE always posts
/// a string; a double-quoted VALUE is a string; VALUE @MOOSTIME posts the MOOS time. Words
/// `server_host=H` / `server_port=P` (uPokeDB style) also set the DB address. Prints the
/// variables before and after poking.
#[derive(Debug, Parser)]
#[command(name = "mmocic poke", bin_name = "mmocic poke", version)]
struct PokeArgs {
    /// [MISSION.moos] VAR=VALUE ... (the mission gives ServerHost / ServerPort / MOOSTimeWarp).
    #[arg(required = true, allow_hyphen_values = true)]
    words: Vec<String>,
    /// DB host (overrides the mission); also `--serverhost`, as the MOOS apps take it.
    #[arg(long, visible_alias = "serverhost")]
    host: Option<String>,
    /// DB port (overrides the mission); also `--moos_port` / `--serverport`.
    #[arg(long, visible_aliases = ["moos_port", "serverport"])]
    port: Option<u16>,
    /// MOOS name to connect with (default `uPokeDB_<pid>`, unique); also `--moos_name`.
    #[arg(long, visible_alias = "moos_name")]
    name: Option<String>,
    /// Seconds to wait for the DB to answer.
    #[arg(long, default_value_t = 5.0)]
    timeout: f64,
}

struct Seen {
    source: String,
    value: String,
    time: f64,
}

fn print_poke_report(title: &str, vars: &[String], seen: &HashMap<String, Seen>, t0: f64) {
    println!("\n{title}");
    println!("  {:<22} {:<16} {:<10} VarValue", "VarName", "(S)ource", "(T)ime");
    println!("  {:<22} {:<16} {:<10} --------", "-------", "--------", "------");
    for v in vars {
        match seen.get(v) {
            Some(s) => println!("  {v:<22} {:<16} {:<10.2} {}", s.source, s.time - t0, s.value),
            None => println!("  {v:<22} {:<16} {:<10} n/a", "", ""),
        }
    }
}

pub(crate) fn poke(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match setup::args::<PokeArgs>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
    };
    setup::logging(setup::APPS);
    let mut mission: Option<PathBuf> = None;
    let mut word_host = None;
    let mut word_port = None;
    let mut pokes: Vec<(String, PokeValue)> = Vec::new();
    for w in &a.words {
        if is_mission_word(w) {
            mission = Some(PathBuf::from(w));
            continue;
        }
        if w.starts_with("--") {
            bail!("unknown option {w:?} (see mmocic poke --help)");
        }
        match parse_poke_word(w)? {
            Some(PokeArg::Assign { var, value }) => pokes.push((var, value)),
            Some(PokeArg::Host(h)) => word_host = Some(h),
            Some(PokeArg::Port(p)) => word_port = Some(p),
            None => bail!("{w:?} is neither VAR=VALUE nor a .moos mission file"),
        }
    }
    if pokes.is_empty() {
        bail!("nothing to poke: give at least one VAR=VALUE");
    }
    if !(a.timeout.is_finite() && a.timeout > 0.0) {
        bail!("--timeout must be > 0");
    }
    let (host, port, warp) =
        db_address(mission.as_deref(), a.host.clone().or(word_host), a.port.or(word_port))?;
    // Unique by default, so two pokes at once never collide (the DB refuses a second client
    // of the same name).
    let name = a.name.clone().unwrap_or_else(|| format!("uPokeDB_{}", std::process::id()));
    let mut cfg = ClientConfig::new(host, port, name.clone()).with_time_warp(warp);
    cfg.reconnect = false;
    let wait = Duration::from_secs_f64(a.timeout);
    setup::runtime(Threads::PerCore)?.block_on(async move {
        let (h, mut mail) = connect_tool(cfg, wait).await?;
        let t0 = h.moos_time();
        let vars: Vec<String> = pokes.iter().map(|(v, _)| v.clone()).collect();
        for v in &vars {
            h.register(v, 0.0)?;
        }
        let mut seen: HashMap<String, Seen> = HashMap::new();
        let record = |seen: &mut HashMap<String, Seen>, m: &Message| {
            seen.insert(
                m.key_str().into_owned(),
                Seen {
                    source: m.source_str().into_owned(),
                    value: display_value(&Value::of(m)),
                    time: m.time,
                },
            );
        };
        // Like uPokeDB's first iteration: give the current values a moment to arrive.
        let until = tokio::time::Instant::now() + Duration::from_millis(300);
        while let Ok(Some(m)) = tokio::time::timeout_at(until, mail.recv()).await {
            record(&mut seen, &m);
        }
        print_poke_report("PRIOR to Poking the MOOSDB", &vars, &seen, t0);
        let now = h.moos_time();
        let mut expected: HashMap<String, Value> = HashMap::new();
        for (var, value) in &pokes {
            let v = value.value_at(now);
            expected.insert(var.clone(), v.clone());
            h.notify(var, v)?;
        }
        if !h.flush(wait).await {
            bail!("the pokes could not be written to the MOOSDB");
        }
        // Our own registrations echo the new values back (a type clash would be dropped by the
        // DB, so do not wait forever for those).
        let until = tokio::time::Instant::now() + Duration::from_secs(1);
        let mut pending: Vec<String> = vars.clone();
        while !pending.is_empty() {
            match tokio::time::timeout_at(until, mail.recv()).await {
                Ok(Some(m)) => {
                    let k = m.key_str().into_owned();
                    if m.source.as_ref() == name.as_bytes()
                        && expected.get(&k) == Some(&Value::of(&m))
                    {
                        pending.retain(|p| *p != k);
                    }
                    record(&mut seen, &m);
                }
                _ => break,
            }
        }
        print_poke_report("AFTER Poking the MOOSDB", &vars, &seen, t0);
        h.close(Duration::from_secs(2)).await;
        if !pending.is_empty() {
            eprintln!(
                "mmocic poke: warning: no echo for {} (type clash with the existing variable?)",
                pending.join(", ")
            );
        }
        Ok(ExitCode::SUCCESS)
    })
}

/// Watch variables in a MOOSDB as they change, like uXMS.
///
/// Names with `*` or `?` are wildcard subscriptions (any writer). Prints one line per update:
/// TIME (MOOS seconds since the DB started, by the DB's own clock, DB_TIME - DB_UPTIME, so at
/// the community's warp), variable, source, value. Stops after --duration or on Ctrl-C.
#[derive(Debug, Parser)]
#[command(name = "mmocic scope", bin_name = "mmocic scope", version)]
struct ScopeArgs {
    /// [MISSION.moos] VAR ... (the mission gives ServerHost / ServerPort / MOOSTimeWarp).
    #[arg(required = true)]
    words: Vec<String>,
    /// DB host (overrides the mission); also `--serverhost`, as the MOOS apps take it.
    #[arg(long, visible_alias = "serverhost")]
    host: Option<String>,
    /// DB port (overrides the mission); also `--moos_port` / `--serverport`.
    #[arg(long, visible_aliases = ["moos_port", "serverport"])]
    port: Option<u16>,
    /// MOOS name to connect with (default `uXMS_<pid>`, unique); also `--moos_name`.
    #[arg(long, visible_alias = "moos_name")]
    name: Option<String>,
    /// MOOS time warp of this client (default: the mission's MOOSTimeWarp, else 1); the TIME
    /// column follows the DB's clock either way.
    #[arg(long)]
    warp: Option<f64>,
    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long)]
    duration: Option<f64>,
    /// Minimum interval between updates of one variable, seconds (DB-side throttling).
    #[arg(long, default_value_t = 0.0)]
    interval: f64,
    /// Seconds to wait for the DB to answer at start.
    #[arg(long, default_value_t = 5.0)]
    timeout: f64,
}

pub(crate) fn scope(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match setup::args::<ScopeArgs>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
    };
    setup::logging(setup::APPS);
    let mut mission = None;
    let mut vars: Vec<String> = Vec::new();
    for w in &a.words {
        if is_mission_word(w) {
            mission = Some(PathBuf::from(w));
        } else if w.starts_with('-') {
            bail!("unknown option {w:?} (see mmocic scope --help)");
        } else if !vars.contains(w) {
            vars.push(w.clone());
        }
    }
    if vars.is_empty() {
        bail!("nothing to scope: give at least one variable name or pattern");
    }
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be > 0");
        }
    }
    if !(a.timeout.is_finite() && a.timeout > 0.0) {
        bail!("--timeout must be > 0");
    }
    let (host, port, mut warp) = db_address(mission.as_deref(), a.host.clone(), a.port)?;
    if let Some(w) = a.warp {
        if !(w.is_finite() && w > 0.0 && w <= 400.0) {
            bail!("--warp must be in (0, 400]");
        }
        warp = w;
    }
    let name = a.name.clone().unwrap_or_else(|| format!("uXMS_{}", std::process::id()));
    // A scope keeps watching across DB restarts (the client reconnects and re-registers).
    let cfg = ClientConfig::new(host, port, name).with_time_warp(warp);
    let wait = Duration::from_secs_f64(a.timeout);
    setup::runtime(Threads::PerCore)?.block_on(async move {
        let (h, mut mail) = connect_tool(cfg, wait).await?;
        // The DB's own clock gives the TIME column's origin (DB_TIME - DB_UPTIME: the MOOS
        // time at which the DB started), so the column is MOOS seconds of the community at
        // the DB's warp whatever this process's warp is. Registered first, so that their
        // current values come before the others'; shown only if asked for.
        let hidden: Vec<&str> =
            ["DB_TIME", "DB_UPTIME"].into_iter().filter(|d| !vars.iter().any(|v| v == d)).collect();
        for d in &hidden {
            h.register(d, 0.0)?;
        }
        for v in &vars {
            if v.contains('*') || v.contains('?') {
                h.register_wildcard(v, "*", a.interval)?;
            } else {
                h.register(v, a.interval)?;
            }
        }
        let t0 = h.moos_time();
        // Until the DB's clock is known (or 0.5 s passed: a DB without DB_UPTIME), lines wait.
        let mut origin: Option<f64> = None;
        let (mut db_time, mut db_uptime) = (None, None);
        let mut pending: Vec<moos_bridge::codec::Message> = Vec::new();
        let end = a.duration.map(|d| tokio::time::Instant::now() + Duration::from_secs_f64(d));
        let stop = async move {
            match end {
                Some(t) => tokio::time::sleep_until(t).await,
                None => std::future::pending::<()>().await,
            }
        };
        tokio::pin!(stop);
        let ctrl_c = tokio::signal::ctrl_c();
        tokio::pin!(ctrl_c);
        // Like every CMOOSApp (uXMS included), post `<NAME>_STATUS` every 2 s: besides telling
        // who is watching, a notification makes a C++ DB push the mail it holds for us (§9),
        // so a scope on a quiet community still sees DB_* variables.
        let status_var = format!("{}_STATUS", h.name().to_uppercase());
        let mut status_tick = tokio::time::interval(Duration::from_secs(2));
        println!("{:>10}  {:<28} {:<20} VALUE", "TIME", "VARIABLE", "SOURCE");
        let mut out = std::io::stdout();
        // The last line printed per variable: a name and a wildcard that both match deliver
        // the same notification twice; it is printed once.
        let mut last: HashMap<String, (u64, String, String)> = HashMap::new();
        // Variables never written are shown as n/a once the DB had time to send the current
        // values (it sends nothing for a variable nobody wrote).
        let na_at = tokio::time::Instant::now() + Duration::from_millis(500);
        let na_timer = tokio::time::sleep_until(na_at);
        tokio::pin!(na_timer);
        let mut na_done = false;
        loop {
            tokio::select! {
                _ = &mut stop => break,
                _ = &mut ctrl_c => break,
                _ = &mut na_timer, if !na_done => {
                    na_done = true;
                    let o = *origin.get_or_insert(t0);
                    let mut text = String::new();
                    for m in pending.drain(..) {
                        scope_line(&mut text, &m, o, &mut last);
                    }
                    for v in vars.iter().filter(|v| !v.contains('*') && !v.contains('?')) {
                        if !last.contains_key(v) {
                            text.push_str(&format!("{:>10}  {v:<28} {:<20} n/a\n", "-", ""));
                        }
                    }
                    if out.write_all(text.as_bytes()).and_then(|_| out.flush()).is_err() {
                        break;
                    }
                }
                _ = status_tick.tick() => {
                    let uptime = h.moos_time() - t0;
                    let subs: String = vars.iter().map(|v| format!("{v},")).collect();
                    let text = format!(
                        "AppErrorFlag=false,Uptime={uptime:.2},MOOSName={},Publishing=\"{status_var},\",Subscribing=\"{subs}\"",
                        h.name()
                    );
                    h.notify(&status_var, text)?;
                }
                m = mail.recv() => match m {
                    Some(m) => {
                        let key = m.key_str().into_owned();
                        if origin.is_none() && m.data_type == moos_bridge::codec::DataType::Double {
                            match key.as_str() {
                                "DB_TIME" => db_time = Some(m.dval),
                                "DB_UPTIME" => db_uptime = Some(m.dval),
                                _ => {}
                            }
                        }
                        let hide = hidden.contains(&key.as_str());
                        if !hide {
                            pending.push(m);
                        }
                        if origin.is_none() {
                            if let (Some(t), Some(u)) = (db_time, db_uptime) {
                                origin = Some(t - u);
                            }
                        }
                        let Some(o) = origin else { continue };
                        let mut line = String::new();
                        for m in pending.drain(..) {
                            scope_line(&mut line, &m, o, &mut last);
                        }
                        if line.is_empty() {
                            continue;
                        }
                        if out.write_all(line.as_bytes()).and_then(|_| out.flush()).is_err() {
                            break; // stdout closed (e.g. piped into head)
                        }
                    }
                    None => bail!("the connection to the MOOSDB ended"),
                },
            }
        }
        h.close(Duration::from_secs(1)).await;
        Ok(ExitCode::SUCCESS)
    })
}

/// One scope line for `m` (TIME = its MOOS time since `origin`), unless it repeats the last
/// line of its variable (a name and a wildcard that both match deliver it twice).
fn scope_line(
    out: &mut String,
    m: &moos_bridge::codec::Message,
    origin: f64,
    last: &mut HashMap<String, (u64, String, String)>,
) {
    let key = m.key_str().into_owned();
    let value = display_value(&Value::of(m));
    let id = (m.time.to_bits(), m.source_str().into_owned(), value.clone());
    if last.get(&key) == Some(&id) {
        return;
    }
    last.insert(key, id);
    out.push_str(&format!(
        "{:>10.3}  {:<28} {:<20} {}\n",
        m.time - origin,
        m.key_str(),
        m.source_str(),
        value
    ));
}

/// Load generator for any MOOSDB (ours or the C++ one; standard protocol only).
///
/// N publishers post binary payloads (sequence number and send time inside) that M subscribers
/// receive. Reports deliveries per second, latency percentiles and lost deliveries, and says
/// when bench-db itself was the bottleneck. The last four lines are always
/// `delivered_per_second`, `latency_p50_us`, `latency_p99_us`, `lost`.
#[derive(Debug, Parser)]
#[command(name = "mmocic bench-db", bin_name = "mmocic bench-db", version)]
struct BenchArgs {
    /// DB host.
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// DB port.
    #[arg(long, default_value_t = 9000)]
    port: u16,
    /// Publisher clients.
    #[arg(long, default_value_t = 1)]
    publishers: usize,
    /// Subscriber clients (each subscribes to every publisher).
    #[arg(long, default_value_t = 1)]
    subscribers: usize,
    /// Seconds of publishing.
    #[arg(long, default_value_t = 5.0)]
    seconds: f64,
    /// Payload bytes per message (at least 20).
    #[arg(long, default_value_t = 100)]
    payload: usize,
    /// Offered messages per second per publisher; 0 = as fast as the DB takes them.
    #[arg(long, default_value_t = 0.0)]
    rate: f64,
    /// Flood mode: most messages in flight at once (0 = unbounded, latency = queueing).
    #[arg(long, default_value_t = 1000)]
    window: u64,
    /// With --rate: each publisher posts once per period at a random phase of its own (fixed
    /// seed), as independent libMOOS apps do; without it all publishers post on one common
    /// 2 ms tick, so their packets arrive together.
    #[arg(long)]
    spread: bool,
}

pub(crate) fn bench_db(args: &[String]) -> anyhow::Result<ExitCode> {
    let a = match setup::args::<BenchArgs>(args) {
        Ok(a) => a,
        Err(code) => return Ok(code),
    };
    setup::logging(setup::APPS);
    let cfg = BenchConfig {
        host: a.host.clone(),
        port: a.port,
        publishers: a.publishers,
        subscribers: a.subscribers,
        seconds: a.seconds,
        payload: a.payload,
        rate: a.rate,
        window: a.window,
        spread: a.spread,
        ..BenchConfig::default()
    };
    let r = setup::runtime(Threads::PerCore)?.block_on(bench::run(cfg))?;
    let mode = match (a.rate > 0.0, a.spread) {
        (true, true) => format!("{} msg/s per publisher, spread phases", a.rate),
        (true, false) => format!("{} msg/s per publisher", a.rate),
        (false, _) => "flood".into(),
    };
    println!(
        "bench-db {}:{}  publishers={} subscribers={} payload={} B seconds={} mode={mode}",
        a.host, a.port, a.publishers, a.subscribers, a.payload, a.seconds
    );
    println!("published: {} (offered {})", r.published, r.offered);
    println!("expected_deliveries: {}", r.expected);
    println!(
        "delivered: {} (duplicates {}, out_of_order {})",
        r.delivered, r.duplicates, r.out_of_order
    );
    println!("window_seconds: {:.3}", r.window_seconds);
    println!("latency_max_us: {:.0}", r.latency_max_us);
    println!("publisher_backpressure_seconds: {:.3}", r.backpressure_seconds);
    println!("bench_loop_lag_max_ms: {:.1}", r.loop_lag_max_ms);
    println!("subscriber_backlog_max: {}  inbox_dropped: {}", r.max_inbox_backlog, r.inbox_dropped);
    let bench_bound: Vec<&String> =
        r.saturation.iter().filter(|s| !s.starts_with("note:")).collect();
    for s in &r.saturation {
        println!("{s}");
    }
    println!(
        "saturated: {}",
        if bench_bound.is_empty() { "no" } else { "yes (bench-db was a bottleneck)" }
    );
    println!("delivered_per_second: {:.1}", r.delivered_per_second);
    println!("latency_p50_us: {:.0}", r.latency_p50_us);
    println!("latency_p99_us: {:.0}", r.latency_p99_us);
    println!("lost: {}", r.lost);
    Ok(ExitCode::SUCCESS)
}
