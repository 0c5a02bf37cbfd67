//! pMOOSBridge (`mmocic bridge`): forwards variables between MOOS communities over our async
//! client (core-moos `pMOOSBridge`; sim.md §5 for the role it plays in our missions instead of
//! uFldShoreBroker / uFldNodeBroker / pShare).
//!
//! Configuration (`ProcessConfig = pMOOSBridge`):
//! * `SHARE = [VAR1,VAR2,...] -> COMMUNITY@HOST:PORT [ALIAS1,ALIAS2,...]`: the short form, the
//!   source is the mission's own community (`Community`, `ServerHost`, `ServerPort`);
//! * `SHARE = SRC_COMMUNITY@HOST:PORT [VARS] -> DEST_COMMUNITY@HOST:PORT [ALIASES]`: any two
//!   communities. Aliases are optional and may be fewer than the variables (the rest keep
//!   their names). Each community is reached through one client named
//!   `<AppName>@<LocalCommunity>`; the first `HOST:PORT` given for a community name is used;
//! * `BridgeFrequency` (20 Hz; 0 = every change): the subscription interval is 1/frequency;
//! * `LOOPBACK = true` allows source and destination at the same `HOST:PORT`;
//! * `PMB_REGISTER = SrcVarName=V,DestCommunity=C,DestCommunityHost=H,DestCommunityPort=P,DestVarName=A`
//!   mail in the local community adds a route at run time.
//!
//! Any number of communities may be bridged by one bridge (one client per community).
//!
//! Deviations: `UDPSHARE` (UDP transport) is refused with an error (our MOOSDB has no UDP
//! side); a malformed `SHARE` line is a start-up error (the original prints it and goes on);
//! forwarded messages carry the bridge's client name as `source` (our DB trusts `source` as the
//! poster's identity); time stamp, value and `source_aux` are kept.

use std::collections::{BTreeMap, BTreeSet};
use std::future::Future;
use std::time::Duration;

use mission_files::moos::{MoosFile, ProcessConfig};
use moos_bridge::app::AppError;
use moos_bridge::client::{Client, ClientConfig, ClientError, ClientHandle};
use moos_bridge::codec::Message;
use tokio::sync::mpsc;

use super::{key, text};

/// The original's name.
pub const MOOS_NAME: &str = "pMOOSBridge";

/// Where a community's DB is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// Community name.
    pub community: String,
    /// DB host.
    pub host: String,
    /// DB port.
    pub port: u16,
}

/// One forwarded variable.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Route {
    /// Source community.
    pub src: String,
    /// Variable in the source.
    pub var: String,
    /// Destination community.
    pub dest: String,
    /// Name in the destination.
    pub alias: String,
}

/// A bridge configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    /// The mission's own community.
    pub local: Endpoint,
    /// `BridgeFrequency` (Hz; 0 = every change).
    pub frequency: f64,
    /// `LOOPBACK`.
    pub loopback: bool,
    /// Every community's endpoint (the first one given per name).
    pub endpoints: BTreeMap<String, Endpoint>,
    /// The routes.
    pub routes: Vec<Route>,
}

/// MOOSChomp: the text before `tok` (all of it if absent), removing it and `tok` from `s`.
fn chomp<'a>(s: &mut &'a str, tok: &str) -> &'a str {
    match s.find(tok) {
        Some(i) => {
            let head = &s[..i];
            *s = &s[i + tok.len()..];
            head
        }
        None => {
            let head = *s;
            *s = "";
            head
        }
    }
}

/// Why a `SHARE` value (or a `PMB_REGISTER` request) was refused; each names the whole value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShareError {
    /// No `->` between the source and the destination.
    #[error("{0:?}: no '->'")]
    NoArrow(String),
    /// An endpoint without its community, host or port.
    #[error(
        "{0:?}: expected COMMUNITY@HOST:PORT (correct format: SHARE = \
         [VAR1,VAR2,...] -> COMMUNITY@HOST:PORT [ALIAS1,...])"
    )]
    NotEndpoint(String),
    /// A port that is not a number from 1 to 65535.
    #[error("{line:?}: {port:?} is not a port number")]
    BadPort {
        /// The whole value.
        line: String,
        /// The port as given.
        port: String,
    },
    /// An empty `[...]` variable list.
    #[error("{0:?}: no variables in [...]")]
    NoVariables(String),
    /// A `PMB_REGISTER` request without `SrcVarName`.
    #[error("{0:?}: no SrcVarName")]
    NoSrcVarName(String),
}

fn endpoint(community: &str, host: &str, port: &str, line: &str) -> Result<Endpoint, ShareError> {
    if community.is_empty() || host.is_empty() || port.is_empty() {
        return Err(ShareError::NotEndpoint(line.to_string()));
    }
    // Deviation: the original reads the port with atoi (garbage gives 0); we refuse it.
    let port = port
        .parse::<u16>()
        .ok()
        .filter(|p| *p > 0)
        .ok_or_else(|| ShareError::BadPort { line: line.to_string(), port: port.to_string() })?;
    Ok(Endpoint { community: community.to_string(), host: host.to_string(), port })
}

/// One parsed `SHARE` line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Share {
    /// Source community.
    pub src: Endpoint,
    /// Destination community.
    pub dest: Endpoint,
    /// (variable, alias) pairs.
    pub vars: Vec<(String, String)>,
}

/// Parses one `SHARE` value (blanks already removed, as `GetConfiguration` hands it over)
/// into its source and destination endpoints and (variable, alias) pairs.
pub fn parse_share(value: &str, local: &Endpoint) -> Result<Share, ShareError> {
    let mut rest = value;
    if !rest.contains("->") {
        return Err(ShareError::NoArrow(value.to_string()));
    }
    let mut src = chomp(&mut rest, "->");
    let mut dest = rest;
    let src_ep = if let Some(s) = src.strip_prefix('[') {
        src = s;
        local.clone()
    } else {
        let c = chomp(&mut src, "@");
        let h = chomp(&mut src, ":");
        let p = chomp(&mut src, "[");
        endpoint(c, h, p, value)?
    };
    let vars = chomp(&mut src, "]");
    let dc = chomp(&mut dest, "@");
    let dh = chomp(&mut dest, ":");
    let dp = chomp(&mut dest, "[");
    let mut aliases = chomp(&mut dest, "]");
    let dest_ep = endpoint(dc, dh, dp, value)?;
    let mut pairs = Vec::new();
    let mut vars = vars;
    loop {
        let v = chomp(&mut vars, ",");
        if v.is_empty() {
            break;
        }
        let a = chomp(&mut aliases, ",");
        pairs.push((v.to_string(), if a.is_empty() { v.to_string() } else { a.to_string() }));
    }
    if pairs.is_empty() {
        return Err(ShareError::NoVariables(value.to_string()));
    }
    Ok(Share { src: src_ep, dest: dest_ep, vars: pairs })
}

fn same_db(a: &Endpoint, b: &Endpoint) -> bool {
    a.host.eq_ignore_ascii_case(&b.host) && a.port == b.port
}

impl BridgeConfig {
    /// An empty bridge for a local community.
    pub fn new(local: Endpoint) -> Self {
        let mut endpoints = BTreeMap::new();
        endpoints.insert(local.community.clone(), local.clone());
        BridgeConfig { local, frequency: 20.0, loopback: false, endpoints, routes: Vec::new() }
    }

    /// Adds a route (and its endpoints); `false` if ignored as a loop-back.
    pub fn add(&mut self, src: Endpoint, dest: Endpoint, var: &str, alias: &str) -> bool {
        if same_db(&src, &dest) && !self.loopback {
            tracing::warn!(var, "pMOOSBridge: ignoring loop back (bridge not built)");
            return false;
        }
        let s = self.endpoints.entry(src.community.clone()).or_insert(src).community.clone();
        let d = self.endpoints.entry(dest.community.clone()).or_insert(dest).community.clone();
        let r = Route { src: s, var: var.to_string(), dest: d, alias: alias.to_string() };
        if !self.routes.contains(&r) {
            self.routes.push(r);
        }
        true
    }

    /// Reads the block and the mission globals (`Community`, `ServerHost`, `ServerPort`).
    pub fn from_mission(file: Option<&MoosFile>, block: &ProcessConfig) -> Result<Self, AppError> {
        let port = match file {
            Some(f) => f.server_port()?.unwrap_or(9000),
            None => 9000,
        };
        let local = Endpoint {
            community: file.and_then(|f| f.community()).unwrap_or("#1").to_string(),
            host: file.and_then(|f| f.server_host()).unwrap_or("localhost").to_string(),
            port,
        };
        let mut cfg = BridgeConfig::new(local);
        if let Some(e) = block.get("LOOPBACK") {
            cfg.loopback = mission_files::config::parse_bool(&e.value)
                .ok_or_else(|| AppError::config(e, "LOOPBACK must be true or false"))?;
        }
        if let Some(e) = block.get("BridgeFrequency") {
            cfg.frequency = e
                .value
                .parse::<f64>()
                .ok()
                .filter(|f| f.is_finite() && *f >= 0.0)
                .ok_or_else(|| AppError::config(e, "BridgeFrequency must be a number >= 0"))?;
        }
        for e in block.in_file_order() {
            if e.is("UDPSHARE") {
                return Err(AppError::config(
                    e,
                    "UDPSHARE is not supported (no UDP transport); use SHARE",
                ));
            }
            if !e.is("SHARE") {
                continue;
            }
            let sh = parse_share(&e.value, &cfg.local)
                .map_err(|m| AppError::config(e, m.to_string()))?;
            for (v, a) in &sh.vars {
                cfg.add(sh.src.clone(), sh.dest.clone(), v, a);
            }
        }
        Ok(cfg)
    }

    fn interval(&self) -> f64 {
        if self.frequency > 0.0 {
            1.0 / self.frequency
        } else {
            0.0
        }
    }
}

/// What a bridge did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BridgeReport {
    /// Messages posted into destination communities.
    pub forwarded: u64,
    /// Routes at the end (including PMB_REGISTER ones).
    pub routes: usize,
    /// Malformed PMB_REGISTER requests.
    pub bad_requests: u64,
}

struct Link {
    handle: ClientHandle,
    /// Variables subscribed in this community.
    subscribed: BTreeSet<String>,
}

/// Connects to every community of `cfg` and forwards until `shutdown` completes.
/// `app_name` names the clients (`<app_name>@<local community>`); `warp` is the mission's.
pub async fn run_bridge(
    mut cfg: BridgeConfig,
    app_name: &str,
    warp: f64,
    shutdown: impl Future<Output = ()>,
) -> Result<BridgeReport, AppError> {
    let name = format!("{app_name}@{}", cfg.local.community);
    let (tx, mut rx) = mpsc::channel::<(String, Vec<Message>)>(256);
    let mut links: BTreeMap<String, Link> = BTreeMap::new();
    let mut report = BridgeReport::default();
    let interval = cfg.interval();

    // Every community gets its client; the local one always (PMB_REGISTER arrives there).
    let communities: Vec<String> = cfg.endpoints.keys().cloned().collect();
    for c in &communities {
        let ep = cfg.endpoints[c].clone();
        let link = connect(&ep, &name, warp, tx.clone())?;
        links.insert(c.clone(), link);
    }
    let local = cfg.local.community.clone();
    subscribe(&mut links, &local, "PMB_REGISTER", 0.0)?;
    for r in cfg.routes.clone() {
        subscribe(&mut links, &r.src, &r.var, interval)?;
    }
    tracing::info!(name = %name, communities = links.len(), routes = cfg.routes.len(),
        "pMOOSBridge running");

    tokio::pin!(shutdown);
    loop {
        let (src, batch) = tokio::select! {
            _ = &mut shutdown => break,
            m = rx.recv() => match m {
                Some(m) => m,
                None => break,
            },
        };
        for m in batch {
            let k = key(&m).to_string();
            if src == local && k == "PMB_REGISTER" {
                match text(&m).map(|s| pmb_register(s, &cfg.local)) {
                    Some(Ok((d, var, alias))) => {
                        let ep = d.clone();
                        if cfg.add(cfg.local.clone(), d, &var, &alias) {
                            let dc = ep.community.clone();
                            if !links.contains_key(&dc) {
                                let ep = cfg.endpoints[&dc].clone();
                                links.insert(dc.clone(), connect(&ep, &name, warp, tx.clone())?);
                            }
                            subscribe(&mut links, &local, &var, interval)?;
                            tracing::info!(var = %var, dest = %dc, "pMOOSBridge: new route");
                        }
                    }
                    Some(Err(why)) => {
                        report.bad_requests += 1;
                        tracing::warn!("pMOOSBridge: PMB_REGISTER {why}");
                    }
                    None => report.bad_requests += 1,
                }
                // PMB_REGISTER may also be a shared variable; fall through to the routes.
            }
            for r in cfg.routes.iter().filter(|r| r.src == src && r.var == k) {
                let Some(dest) = links.get(&r.dest) else { continue };
                let mut copy = m.clone();
                copy.key = r.alias.clone().into();
                match dest.handle.post_notify(copy) {
                    Ok(()) => report.forwarded += 1,
                    Err(ClientError::Closed) => {
                        return Err(AppError::App(format!(
                            "the client to community {} closed",
                            r.dest
                        )))
                    }
                    Err(e) => tracing::warn!(error = %e, "pMOOSBridge: post failed"),
                }
            }
        }
    }
    for l in links.values() {
        l.handle.close(Duration::from_secs(2)).await;
    }
    report.routes = cfg.routes.len();
    Ok(report)
}

fn connect(
    ep: &Endpoint,
    name: &str,
    warp: f64,
    tx: mpsc::Sender<(String, Vec<Message>)>,
) -> Result<Link, AppError> {
    let cc = ClientConfig::new(ep.host.clone(), ep.port, name.to_string()).with_time_warp(warp);
    let (handle, mut mail) = Client::start(cc)?;
    let community = ep.community.clone();
    tokio::spawn(async move {
        while let Some(batch) = mail.recv_batch().await {
            if tx.send((community.clone(), batch)).await.is_err() {
                break;
            }
        }
    });
    tracing::info!(community = %ep.community, host = %ep.host, port = ep.port,
        "pMOOSBridge: connecting");
    Ok(Link { handle, subscribed: BTreeSet::new() })
}

fn subscribe(
    links: &mut BTreeMap<String, Link>,
    community: &str,
    var: &str,
    interval: f64,
) -> Result<(), AppError> {
    let Some(l) = links.get_mut(community) else {
        return Err(AppError::App(format!("no client for community {community}")));
    };
    if l.subscribed.insert(var.to_string()) {
        l.handle.register(var, interval)?;
    }
    Ok(())
}

/// `SrcVarName=V,DestCommunity=C,DestCommunityHost=H,DestCommunityPort=P,DestVarName=A`.
fn pmb_register(s: &str, _local: &Endpoint) -> Result<(Endpoint, String, String), ShareError> {
    let (mut var, mut c, mut h, mut p, mut a) = ("", "", "", "", "");
    for part in s.split(',') {
        let (k, v) = part.split_once('=').unwrap_or((part, ""));
        match k.trim() {
            "SrcVarName" => var = v.trim(),
            "DestCommunity" => c = v.trim(),
            "DestCommunityHost" => h = v.trim(),
            "DestCommunityPort" => p = v.trim(),
            "DestVarName" => a = v.trim(),
            _ => {}
        }
    }
    if var.is_empty() {
        return Err(ShareError::NoSrcVarName(s.to_string()));
    }
    let ep = endpoint(c, h, p, s)?;
    let alias = if a.is_empty() { var } else { a };
    Ok((ep, var.to_string(), alias.to_string()))
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = pMOOSBridge\n{\n  AppTick   = 20\n  CommsTick = 20\n\n  \
     BridgeFrequency = 20       // Hz; 0 = every change\n  LOOPBACK = false\n\n  \
     // short form: from this mission's community\n  \
     SHARE = [NODE_REPORT_LOCAL, NODE_MESSAGE_LOCAL] -> shoreside@localhost:9000 \
     [NODE_REPORT, NODE_MESSAGE]\n  \
     // long form: between any two communities\n  \
     SHARE = shoreside@localhost:9000 [NODE_REPORT_ABE1] -> abe1@localhost:9001 [NODE_REPORT]\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    "pMOOSBridge (mmocic bridge): forwards variables between MOOS communities\n\n\
     SUBSCRIPTIONS (in each source community):\n  the SHARE variables; PMB_REGISTER \
     (local community)\n\n\
     PUBLICATIONS (in each destination community):\n  the SHARE aliases, with the source's \
     value and time stamp\n"
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn local() -> Endpoint {
        Endpoint { community: "abe".into(), host: "localhost".into(), port: 9001 }
    }

    #[test]
    fn share_forms() {
        let Share { src: s, dest: d, vars: p } =
            parse_share("[A,B,C]->shore@10.0.0.1:9000[X,Y]", &local()).unwrap();
        assert_eq!(s, local());
        assert_eq!(d, Endpoint { community: "shore".into(), host: "10.0.0.1".into(), port: 9000 });
        let want: Vec<(String, String)> = [("A", "X"), ("B", "Y"), ("C", "C")]
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        assert_eq!(p, want);
        let Share { src: s, dest: d, vars: p } =
            parse_share("c1@h1:1[V]->c2@h2:2", &local()).unwrap();
        assert_eq!(
            (s.community.as_str(), s.port, d.community.as_str(), d.port),
            ("c1", 1, "c2", 2)
        );
        assert_eq!(p, vec![("V".to_string(), "V".to_string())]);
        let e = parse_share("[A]shore@h:1", &local()).unwrap_err();
        assert_eq!(e.to_string(), r#""[A]shore@h:1": no '->'"#);
        let e = parse_share("[A]->shore@h:port", &local()).unwrap_err();
        assert_eq!(e.to_string(), r#""[A]->shore@h:port": "port" is not a port number"#);
        let e = parse_share("[]->shore@h:1", &local()).unwrap_err();
        assert_eq!(e.to_string(), r#""[]->shore@h:1": no variables in [...]"#);
        let e = parse_share("[A]->@h:1", &local()).unwrap_err();
        assert_eq!(
            e.to_string(),
            r#""[A]->@h:1": expected COMMUNITY@HOST:PORT (correct format: SHARE = [VAR1,VAR2,...] -> COMMUNITY@HOST:PORT [ALIAS1,...])"#
        );
    }

    #[test]
    fn loopback_and_duplicates() {
        let mut c = BridgeConfig::new(local());
        assert!(!c.add(local(), local(), "A", "B"), "loop back ignored");
        let shore = Endpoint { community: "shore".into(), host: "localhost".into(), port: 9000 };
        assert!(c.add(local(), shore.clone(), "A", "A"));
        assert!(c.add(local(), shore, "A", "A"));
        assert_eq!(c.routes.len(), 1);
        c.loopback = true;
        assert!(c.add(local(), local(), "A", "B"));
    }

    #[test]
    fn pmb_register_request() {
        let (ep, v, a) = pmb_register(
            "SrcVarName=DB_CLIENTS,DestCommunity=henry,DestCommunityHost=127.0.0.1,\
             DestCommunityPort=9201,DestVarName=BAR",
            &local(),
        )
        .unwrap();
        assert_eq!(
            (ep.community.as_str(), ep.port, v.as_str(), a.as_str()),
            ("henry", 9201, "DB_CLIENTS", "BAR")
        );
        assert!(pmb_register("DestCommunity=henry", &local()).is_err());
    }
}
