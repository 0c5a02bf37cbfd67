//! Helpers for the DB tests: start our DB on 127.0.0.1:0 and talk to it through raw sockets
//! built on the codec.
#![allow(dead_code)]

use std::net::SocketAddr;
use std::time::Duration;

use bytes::BytesMut;
use moos_bridge::codec::*;
use moos_bridge::db::{self, DbConfig};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::oneshot;
use tokio::time::timeout;

pub(crate) const T: Duration = Duration::from_secs(5);

pub(crate) struct Db {
    pub addr: SocketAddr,
    stop: Option<oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<Result<(), db::DbError>>,
}

impl Db {
    pub(crate) async fn start(cfg: DbConfig) -> Db {
        let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind 127.0.0.1:0");
        let addr = listener.local_addr().expect("local addr");
        let (tx, rx) = oneshot::channel::<()>();
        let task = tokio::spawn(db::run(listener, cfg, async move {
            let _ = rx.await;
        }));
        Db { addr, stop: Some(tx), task }
    }

    pub(crate) fn alpha() -> DbConfig {
        DbConfig {
            community: "alpha".into(),
            hostname: "capturehost".into(),
            ..DbConfig::default()
        }
    }

    pub(crate) async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        let r = timeout(Duration::from_secs(10), &mut self.task)
            .await
            .expect("DB stops within 10 s")
            .expect("DB task did not panic");
        r.expect("DB ended without error");
    }
}

pub(crate) fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("clock after 1970")
        .as_secs_f64()
}

/// A raw-socket MOOS client.
pub(crate) struct Raw {
    pub name: String,
    pub stream: TcpStream,
    pub dec: PacketDecoder,
    pub next_id: i32,
    pub welcome: Option<Welcome>,
}

impl Raw {
    pub(crate) async fn connect_raw(addr: SocketAddr, name: &str) -> Raw {
        let stream =
            timeout(T, TcpStream::connect(addr)).await.expect("connect in time").expect("connect");
        Raw { name: name.to_string(), stream, dec: PacketDecoder::new(), next_id: 0, welcome: None }
    }

    /// Banner + handshake; returns the reply.
    pub(crate) async fn try_connect(addr: SocketAddr, name: &str) -> (Raw, HandshakeReply) {
        let mut c = Raw::connect_raw(addr, name).await;
        let mut buf = BytesMut::new();
        buf.extend_from_slice(&BANNER);
        Handshake::packet(name, now()).encode(&mut buf).expect("encode");
        c.write(&buf).await;
        let p = c.recv().await.expect("handshake reply");
        let r = HandshakeReply::from_packet(&p).expect("non-empty reply");
        if let HandshakeReply::Welcome(w) = &r {
            c.welcome = Some(w.clone());
        }
        (c, r)
    }

    pub(crate) async fn connect(addr: SocketAddr, name: &str) -> Raw {
        let (c, r) = Raw::try_connect(addr, name).await;
        match r {
            HandshakeReply::Welcome(_) => c,
            other => panic!("{name}: handshake refused: {other:?}"),
        }
    }

    pub(crate) async fn write(&mut self, b: &[u8]) {
        timeout(T, self.stream.write_all(b)).await.expect("write in time").expect("write");
    }

    pub(crate) async fn send(&mut self, msgs: Vec<Message>) {
        let mut buf = BytesMut::new();
        Packet::new(msgs).encode(&mut buf).expect("encode");
        self.write(&buf).await;
    }

    fn stamp(&mut self, mut m: Message) -> Message {
        if m.kind != MsgType::ServerRequest {
            m.id = self.next_id;
            self.next_id += 1;
        }
        m
    }

    pub(crate) async fn notify_d(&mut self, key: &str, v: f64) {
        let m = self.stamp(Message::notify_double(&self.name, key, v, now()));
        self.send(vec![m]).await;
    }

    pub(crate) async fn notify_s(&mut self, key: &str, v: &str) {
        let m = self.stamp(Message::notify_string(&self.name, key, v, now()));
        self.send(vec![m]).await;
    }

    pub(crate) async fn register(&mut self, key: &str, interval: f64) {
        let m = self.stamp(Message::register(&self.name, key, interval, now()));
        self.send(vec![m]).await;
    }

    pub(crate) async fn wildcard(&mut self, app: &str, var: &str, interval: f64) {
        let spec = WildcardSpec::new(app, var, interval);
        let m = self.stamp(Message::wildcard_register(&self.name, &spec, now()));
        self.send(vec![m]).await;
    }

    pub(crate) async fn heartbeat(&mut self) {
        self.send(vec![Message::timing(now())]).await;
    }

    /// Next packet, `None` on EOF / reset; panics after the timeout.
    pub(crate) async fn recv(&mut self) -> Option<Packet> {
        self.recv_within(T).await.unwrap_or_else(|| panic!("{}: no packet within {T:?}", self.name))
    }

    /// `Some(None)` on EOF, `None` on timeout.
    pub(crate) async fn recv_within(&mut self, d: Duration) -> Option<Option<Packet>> {
        let fut = async {
            loop {
                match self.dec.decode() {
                    Ok(Some(p)) => return Some(p),
                    Ok(None) => {}
                    Err(e) => panic!("DB sent malformed bytes: {e}"),
                }
                match self.stream.read_buf(self.dec.buffer_mut()).await {
                    Ok(0) | Err(_) => return None,
                    Ok(_) => {}
                }
            }
        };
        timeout(d, fut).await.ok()
    }

    /// Receives until a message satisfies `pred`; returns it. Panics on timeout / EOF.
    pub(crate) async fn wait_for(
        &mut self,
        what: &str,
        pred: impl Fn(&Message) -> bool,
    ) -> Message {
        let deadline = tokio::time::Instant::now() + T;
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            match self.recv_within(left).await {
                Some(Some(p)) => {
                    if let Some(m) = p.messages.into_iter().find(|m| pred(m)) {
                        return m;
                    }
                }
                Some(None) => panic!("{}: connection closed while waiting for {what}", self.name),
                None => panic!("{}: timed out waiting for {what}", self.name),
            }
        }
    }

    pub(crate) async fn wait_mail(&mut self, key: &str) -> Message {
        let k = key.to_string();
        self.wait_for(&format!("mail {key}"), move |m| {
            m.kind == MsgType::Notify && m.key.as_ref() == k.as_bytes()
        })
        .await
    }

    /// All mail messages arriving within `d` (connection must stay open).
    pub(crate) async fn collect_mail(&mut self, d: Duration) -> Vec<Message> {
        let deadline = tokio::time::Instant::now() + d;
        let mut out = Vec::new();
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            if left.is_zero() {
                return out;
            }
            match self.recv_within(left).await {
                Some(Some(p)) => {
                    out.extend(p.messages.into_iter().filter(|m| m.kind == MsgType::Notify))
                }
                Some(None) => panic!("{}: connection closed while collecting", self.name),
                None => return out,
            }
        }
    }

    /// True if the DB closes this connection within `d`.
    pub(crate) async fn closed_within(&mut self, d: Duration) -> bool {
        let deadline = tokio::time::Instant::now() + d;
        loop {
            let left = deadline.saturating_duration_since(tokio::time::Instant::now());
            let mut b = [0u8; 4096];
            match timeout(left, self.stream.read(&mut b)).await {
                Ok(Ok(0)) | Ok(Err(_)) => return true,
                Ok(Ok(_)) => continue,
                Err(_) => return false,
            }
        }
    }
}

/// The child half of a bench that runs our DB in a process of its own (the test binary
/// re-executed): the DB on 127.0.0.1:0 with the default settings, `PORT <port>` on stdout,
/// serving until stdin closes.
pub(crate) fn serve_child_db() {
    use std::io::Write;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let l = TcpListener::bind("127.0.0.1:0").await.expect("bind");
        println!("PORT {}", l.local_addr().expect("addr").port());
        std::io::stdout().flush().expect("flush");
        let stop = async {
            let _ = tokio::task::spawn_blocking(|| {
                let mut s = String::new();
                let _ = std::io::stdin().read_line(&mut s);
            })
            .await;
        };
        db::run(l, DbConfig::default(), stop).await.expect("db runs");
    });
}
