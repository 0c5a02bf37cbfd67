//! Shared helpers of the client tests: capture reader and a small scripted MOOSDB built on the
//! codec (fan-out, registration, wildcards, timing echoes, server requests), so client tests
//! can run without any other server.
#![allow(dead_code, unused_imports)]

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bytes::{Bytes, BytesMut};
use moos_bridge::codec::{
    check_banner, encode_packet, DataType, Handshake, Message, MsgType, Packet, PacketDecoder,
    Welcome, WildcardSpec, BANNER_LEN,
};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpListener;
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

/// Every wait in these tests is bounded by this.
pub(crate) const WAIT: Duration = Duration::from_secs(20);

pub(crate) use mmocic_tests::data_dir;

/// One TCP connection of a capture: the client→DB and DB→client byte streams.
#[derive(Debug, Default, Clone)]
pub(crate) struct CapConn {
    pub id: u32,
    pub to_db: Vec<u8>,
    pub to_client: Vec<u8>,
}

/// Read `shared/data/moos-wire/<name>.hex` (format in that folder's README). Panics (test
/// failure) when the file is missing: data must be there.
pub(crate) fn read_capture(name: &str) -> Vec<CapConn> {
    let text = mmocic_tests::read_data(format!("moos-wire/{name}.hex"));
    let mut conns: Vec<CapConn> = Vec::new();
    let mut cur: Option<usize> = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("#@conn ") {
            let id: u32 = rest.trim().parse().expect("connection number");
            let idx = match conns.iter().position(|c| c.id == id) {
                Some(i) => i,
                None => {
                    conns.push(CapConn { id, ..Default::default() });
                    conns.len() - 1
                }
            };
            cur = Some(idx);
        } else if let Some(hex) = line.strip_prefix("> ") {
            let c = cur.expect("data before #@conn");
            conns[c].to_db.extend(unhex(hex));
        } else if let Some(hex) = line.strip_prefix("< ") {
            let c = cur.expect("data before #@conn");
            conns[c].to_client.extend(unhex(hex));
        }
    }
    conns
}

fn unhex(s: &str) -> Vec<u8> {
    let s = s.trim();
    (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex")).collect()
}

/// Split a client→DB stream into banner and packets.
pub(crate) fn split_client_stream(bytes: &[u8]) -> ([u8; 32], Vec<Packet>) {
    let mut banner = [0u8; 32];
    banner.copy_from_slice(&bytes[..32]);
    (banner, split_packets(&bytes[32..]))
}

/// Frame a byte stream into packets (a trailing partial packet is ignored).
pub(crate) fn split_packets(bytes: &[u8]) -> Vec<Packet> {
    let mut dec = PacketDecoder::new();
    dec.extend_from_slice(bytes);
    let mut v = Vec::new();
    while let Ok(Some(p)) = dec.decode() {
        v.push(p);
    }
    v
}

/// A message with its time stamp zeroed (for comparisons "up to time stamps").
pub(crate) fn untimed(m: &Message) -> Message {
    Message { time: 0.0, ..m.clone() }
}

/// Exact bytes of a message list as one packet.
pub(crate) fn packet_bytes(msgs: &[Message]) -> Vec<u8> {
    let mut b = BytesMut::new();
    encode_packet(msgs, &mut b).expect("encode");
    b.to_vec()
}

/// MOOS wildcard match (`*`, `?`), whole string, case-sensitive.
pub(crate) fn wild(p: &[u8], t: &[u8]) -> bool {
    let (mut pi, mut ti) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while ti < t.len() {
        if pi < p.len() && (p[pi] == b'?' || p[pi] == t[ti]) {
            pi += 1;
            ti += 1;
        } else if pi < p.len() && p[pi] == b'*' {
            star = Some((pi, ti));
            pi += 1;
        } else if let Some((sp, st)) = star {
            pi = sp + 1;
            ti = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == b'*' {
        pi += 1;
    }
    pi == p.len()
}

#[derive(Default)]
struct Var {
    value: Option<Message>,
    writer: Bytes,
    subs: HashMap<Bytes, (f64, Option<std::time::Instant>)>,
}

#[derive(Default)]
struct DbState {
    clients: HashMap<Bytes, mpsc::UnboundedSender<Vec<Message>>>,
    vars: HashMap<Bytes, Var>,
    filters: HashMap<Bytes, Vec<WildcardSpec>>,
    received: HashMap<Bytes, Vec<Message>>,
    raw: Vec<(Bytes, Vec<u8>)>,
    /// Seconds added to the DB's clock (to test skew estimation).
    offset: f64,
}

/// A small scripted MOOSDB (test double): immediate mail push, interval throttling, wildcard
/// filters (checked on registration and first write), timing echoes, `Q` replies.
pub(crate) struct ScriptedDb {
    pub addr: SocketAddr,
    state: Arc<Mutex<DbState>>,
    tasks: Arc<Mutex<Vec<JoinHandle<()>>>>,
}

pub(crate) const COMMUNITY: &str = "script";

impl ScriptedDb {
    /// Listen on 127.0.0.1:`port` (0: any free port).
    pub(crate) async fn start(port: u16) -> ScriptedDb {
        Self::start_with_offset(port, 0.0).await
    }

    /// A DB whose clock runs `offset` seconds ahead of ours.
    pub(crate) async fn start_with_offset(port: u16, offset: f64) -> ScriptedDb {
        let listener = TcpListener::bind(("127.0.0.1", port)).await.expect("bind");
        let addr = listener.local_addr().expect("addr");
        let state = Arc::new(Mutex::new(DbState { offset, ..DbState::default() }));
        let tasks: Arc<Mutex<Vec<JoinHandle<()>>>> = Arc::new(Mutex::new(Vec::new()));
        let st = state.clone();
        let tk = tasks.clone();
        let accept = tokio::spawn(async move {
            loop {
                let Ok((sock, _)) = listener.accept().await else { return };
                let st = st.clone();
                let tk2 = tk.clone();
                let h = tokio::spawn(async move { serve(sock, st, tk2).await });
                tk.lock().unwrap().push(h);
            }
        });
        tasks.lock().unwrap().push(accept);
        ScriptedDb { addr, state, tasks }
    }

    pub(crate) fn port(&self) -> u16 {
        self.addr.port()
    }

    /// Stop listening and drop every connection at once (like a DB crash).
    pub(crate) fn kill(&self) {
        for t in self.tasks.lock().unwrap().drain(..) {
            t.abort();
        }
        let mut s = self.state.lock().unwrap();
        s.clients.clear();
    }

    /// Messages received from the client called `name` (after its handshake, in order).
    pub(crate) fn received(&self, name: &str) -> Vec<Message> {
        self.state.lock().unwrap().received.get(name.as_bytes()).cloned().unwrap_or_default()
    }

    /// Raw bytes received on each connection (name from the handshake, stream).
    pub(crate) fn raw_streams(&self) -> Vec<(Bytes, Vec<u8>)> {
        self.state.lock().unwrap().raw.clone()
    }

    pub(crate) fn connected(&self) -> Vec<String> {
        self.state
            .lock()
            .unwrap()
            .clients
            .keys()
            .map(|k| String::from_utf8_lossy(k).into_owned())
            .collect()
    }
}

impl Drop for ScriptedDb {
    fn drop(&mut self) {
        self.kill();
    }
}

fn now() -> f64 {
    moos_bridge::client::unix_now()
}

fn mail_copy(m: &Message) -> Message {
    let mut c = m.clone();
    c.kind = MsgType::Notify;
    if c.community.is_empty() {
        c.community = Bytes::from_static(COMMUNITY.as_bytes());
    }
    c
}

/// Queue `m` to subscriber `who` of `var` if its interval allows.
fn deliver(
    s: &mut DbState,
    var: &Bytes,
    who: &Bytes,
    m: &Message,
    out: &mut Vec<(Bytes, Message)>,
) {
    let Some(v) = s.vars.get_mut(var) else { return };
    let Some((interval, last)) = v.subs.get_mut(who) else { return };
    let t = std::time::Instant::now();
    if *interval > 0.0 {
        if let Some(l) = last {
            if t.duration_since(*l).as_secs_f64() < *interval {
                return;
            }
        }
    }
    *last = Some(t);
    out.push((who.clone(), m.clone()));
}

fn subscribe(
    s: &mut DbState,
    who: &Bytes,
    var: &Bytes,
    interval: f64,
    out: &mut Vec<(Bytes, Message)>,
) {
    let v = s.vars.entry(var.clone()).or_default();
    v.subs.insert(who.clone(), (interval, None));
    if let Some(cur) = v.value.clone() {
        let mut m = cur;
        m.id = -1;
        deliver(s, var, who, &m, out);
    }
}

async fn serve(
    mut sock: tokio::net::TcpStream,
    st: Arc<Mutex<DbState>>,
    tasks: Arc<Mutex<Vec<JoinHandle<()>>>>,
) {
    let _ = sock.set_nodelay(true);
    let mut raw = Vec::new();
    let mut banner = [0u8; BANNER_LEN];
    if sock.read_exact(&mut banner).await.is_err() || !check_banner(&banner) {
        return;
    }
    raw.extend_from_slice(&banner);
    let mut dec = PacketDecoder::new();
    let hs = loop {
        match dec.decode() {
            Ok(Some(p)) => break p,
            Ok(None) => {}
            Err(_) => return,
        }
        let mut buf = [0u8; 4096];
        match sock.read(&mut buf).await {
            Ok(0) | Err(_) => return,
            Ok(n) => {
                raw.extend_from_slice(&buf[..n]);
                dec.extend_from_slice(&buf[..n]);
            }
        }
    };
    let Some(h) = Handshake::from_packet(&hs) else { return };
    let name = h.name.clone();
    let (tx, mut rx) = mpsc::unbounded_channel::<Vec<Message>>();
    let taken = {
        let mut s = st.lock().unwrap();
        let taken = s.clients.contains_key(&name);
        if !taken {
            s.clients.insert(name.clone(), tx.clone());
            s.raw.push((name.clone(), raw.clone()));
        }
        taken
    };
    {
        if taken {
            let reason = format!(
                "A client of this name (\"{}\") already exists",
                String::from_utf8_lossy(&name)
            );
            let p = moos_bridge::codec::handshake::poison_message(reason, now());
            let _ = sock.write_all(&packet_bytes(&[p])).await;
            return;
        }
    }
    let off = st.lock().unwrap().offset;
    let welcome = Welcome {
        hostname: Bytes::from_static(b"scripthost"),
        community: Bytes::from_static(COMMUNITY.as_bytes()),
        time: now() + off,
        skew: now() + off - h.time,
        asynchronous: true,
    };
    let (mut rd, mut wr) = sock.into_split();
    if wr.write_all(&packet_bytes(&[welcome.message()])).await.is_err() {
        return;
    }
    let writer = tokio::spawn(async move {
        while let Some(msgs) = rx.recv().await {
            if msgs.is_empty() {
                continue;
            }
            if wr.write_all(&packet_bytes(&msgs)).await.is_err() {
                return;
            }
        }
    });
    tasks.lock().unwrap().push(writer);
    let mut buf = vec![0u8; 64 * 1024];
    'conn: loop {
        loop {
            let pkt = match dec.decode() {
                Ok(Some(p)) => p,
                Ok(None) => break,
                Err(_) => break 'conn,
            };
            handle(&st, &name, &tx, pkt);
        }
        match rd.read(&mut buf).await {
            Ok(0) | Err(_) => break,
            Ok(n) => {
                let mut s = st.lock().unwrap();
                if let Some(r) = s.raw.iter_mut().rev().find(|(n2, _)| *n2 == name) {
                    r.1.extend_from_slice(&buf[..n]);
                }
                drop(s);
                dec.extend_from_slice(&buf[..n]);
            }
        }
    }
    let mut s = st.lock().unwrap();
    s.clients.remove(&name);
    for v in s.vars.values_mut() {
        v.subs.remove(&name);
    }
    s.filters.remove(&name);
}

fn handle(
    st: &Arc<Mutex<DbState>>,
    name: &Bytes,
    tx: &mpsc::UnboundedSender<Vec<Message>>,
    pkt: Packet,
) {
    let mut s = st.lock().unwrap();
    let mut reply = Vec::new();
    let mut out: Vec<(Bytes, Message)> = Vec::new();
    s.received.entry(name.clone()).or_default().extend(pkt.messages.iter().cloned());
    for (i, m) in pkt.messages.iter().enumerate() {
        match m.kind {
            MsgType::Timing if i == 0 => reply.push(m.timing_echo(now() + s.offset, 0.0)),
            MsgType::Register => subscribe(&mut s, &m.source, &m.key, m.dval, &mut out),
            MsgType::Unregister => {
                if let Some(v) = s.vars.get_mut(&m.key) {
                    v.subs.remove(&m.source);
                }
            }
            MsgType::WildcardRegister | MsgType::WildcardUnregister => {
                let Some(w) = WildcardSpec::parse(&m.sval) else { continue };
                let matching: Vec<Bytes> = s
                    .vars
                    .iter()
                    .filter(|(k, v)| {
                        wild(w.var_pattern.as_bytes(), k)
                            && wild(w.app_pattern.as_bytes(), &v.writer)
                    })
                    .map(|(k, _)| k.clone())
                    .collect();
                if m.kind == MsgType::WildcardRegister {
                    let f = s.filters.entry(m.source.clone()).or_default();
                    if !f
                        .iter()
                        .any(|x| x.app_pattern == w.app_pattern && x.var_pattern == w.var_pattern)
                    {
                        f.push(w.clone());
                    }
                    for k in matching {
                        subscribe(&mut s, &m.source, &k, w.interval, &mut out);
                    }
                } else {
                    for k in matching {
                        if let Some(v) = s.vars.get_mut(&k) {
                            v.subs.remove(&m.source);
                        }
                    }
                }
            }
            MsgType::Notify => {
                let first = s.vars.get(&m.key).is_none_or(|v| v.value.is_none());
                if let Some(v) = s.vars.get(&m.key) {
                    if let Some(cur) = &v.value {
                        if cur.data_type != m.data_type {
                            continue; // type lock
                        }
                    }
                }
                if first {
                    let filters: Vec<(Bytes, WildcardSpec)> = s
                        .filters
                        .iter()
                        .flat_map(|(c, fs)| fs.iter().map(move |f| (c.clone(), f.clone())))
                        .collect();
                    for (c, f) in filters {
                        if wild(f.var_pattern.as_bytes(), &m.key)
                            && wild(f.app_pattern.as_bytes(), &m.source)
                        {
                            let v = s.vars.entry(m.key.clone()).or_default();
                            v.subs.entry(c).or_insert((f.interval, None));
                        }
                    }
                }
                let mail = mail_copy(m);
                let v = s.vars.entry(m.key.clone()).or_default();
                v.value = Some(mail.clone());
                v.writer = m.source.clone();
                let subs: Vec<Bytes> = v.subs.keys().cloned().collect();
                for who in subs {
                    deliver(&mut s, &m.key, &who, &mail, &mut out);
                }
            }
            MsgType::ServerRequest => {
                let key = m.key.as_ref();
                if key == b"ALL" {
                    for (k, v) in &s.vars {
                        let mut r = v.value.clone().unwrap_or(Message {
                            kind: MsgType::Notify,
                            data_type: DataType::NotSet,
                            key: k.clone(),
                            ..Message::default()
                        });
                        r.id = -2;
                        reply.push(r);
                    }
                } else if key.windows(11).any(|w| w == b"VAR_SUMMARY") {
                    let mut names: Vec<String> =
                        s.vars.keys().map(|k| String::from_utf8_lossy(k).into_owned()).collect();
                    names.sort();
                    let mut r = Message::notify_string(
                        "MOOSDB_script",
                        "VAR_SUMMARY",
                        names.join(","),
                        now(),
                    );
                    r.id = -2;
                    reply.push(r);
                }
            }
            _ => {}
        }
    }
    let mut per: HashMap<Bytes, Vec<Message>> = HashMap::new();
    for (who, m) in out {
        per.entry(who).or_default().push(m);
    }
    if let Some(mine) = per.remove(name) {
        reply.extend(mine);
    }
    if !reply.is_empty() {
        let _ = tx.send(reply);
    }
    for (who, msgs) in per {
        if let Some(t) = s.clients.get(&who) {
            let _ = t.send(msgs);
        }
    }
}

/// Our MOOSDB (`moos_bridge::db`) on 127.0.0.1, stoppable and restartable on the same port.
pub(crate) struct OurDb {
    pub port: u16,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: Option<JoinHandle<Result<(), moos_bridge::db::DbError>>>,
}

impl OurDb {
    pub(crate) fn config() -> moos_bridge::db::DbConfig {
        moos_bridge::db::DbConfig { community: "ours".into(), ..Default::default() }
    }

    /// Start on `port` (0: a free port).
    pub(crate) async fn start(port: u16) -> OurDb {
        Self::start_with(port, Self::config()).await
    }

    pub(crate) async fn start_with(port: u16, cfg: moos_bridge::db::DbConfig) -> OurDb {
        // Right after a stop the port may still be held for a moment: retry the bind briefly.
        let mut tries = 0;
        let listener = loop {
            match TcpListener::bind(("127.0.0.1", port)).await {
                Ok(l) => break l,
                Err(e) if tries < 100 && port != 0 => {
                    tries += 1;
                    let _ = e;
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
                Err(e) => panic!("bind 127.0.0.1:{port}: {e}"),
            }
        };
        let port = listener.local_addr().expect("addr").port();
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let task = tokio::spawn(moos_bridge::db::run(listener, cfg, async move {
            let _ = rx.await;
        }));
        OurDb { port, stop: Some(tx), task: Some(task) }
    }

    /// Stop (closing every connection and the listener) and wait for it.
    pub(crate) async fn stop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.task.take() {
            let r = tokio::time::timeout(WAIT, t).await.expect("DB stops in time");
            r.expect("DB task did not panic").expect("DB ended without error");
        }
    }
}

impl Drop for OurDb {
    fn drop(&mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
    }
}

/// Receive mail until `pred` has seen what it wants (returns true), bounded by `WAIT`.
pub(crate) async fn recv_until(
    rx: &mut moos_bridge::client::MailReceiver,
    mut pred: impl FnMut(&Message) -> bool,
) -> bool {
    tokio::time::timeout(WAIT, async {
        while let Some(m) = rx.recv().await {
            if pred(&m) {
                return true;
            }
        }
        false
    })
    .await
    .unwrap_or(false)
}
