//! Throughput / latency bench mode of our DB (prints figures; run on demand, ideally in
//! release mode):
//!
//! ```text
//! cargo test --release -p moos-bridge --test db_throughput -- --ignored --nocapture
//! ```
//!
//! The DB runs in a child process (this test binary re-executed). `PUBLISHERS` clients
//! each publish their own variable at a paced rate in packets of `BATCH` messages;
//! `SUBSCRIBERS` clients subscribe to every publisher's variable. Latency is receive time
//! minus the publisher's time stamp. Environment overrides: `BENCH_RATE` (messages/s per
//! publisher), `BENCH_SECONDS`.

mod db_support;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use bytes::BytesMut;
use db_support::now;
use moos_bridge::codec::*;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

const PUBLISHERS: usize = 4;
const SUBSCRIBERS: usize = 4;
const BATCH: usize = 20;
const CHILD_ENV: &str = "MOOS_BRIDGE_DB_THROUGHPUT_CHILD";

#[test]
#[ignore = "helper process of db_throughput_bench"]
fn db_throughput_child() {
    if std::env::var_os(CHILD_ENV).is_some() {
        db_support::serve_child_db();
    }
}

async fn connect(port: u16, name: &str, regs: Vec<Message>) -> TcpStream {
    let mut s =
        tokio::time::timeout(Duration::from_secs(10), TcpStream::connect(("127.0.0.1", port)))
            .await
            .expect("connect in time")
            .expect("connect");
    let _ = s.set_nodelay(true);
    let mut buf = BytesMut::new();
    buf.extend_from_slice(&BANNER);
    Handshake::packet(name, now()).encode(&mut buf).expect("encode");
    if !regs.is_empty() {
        Packet::new(regs).encode(&mut buf).expect("encode");
    }
    s.write_all(&buf).await.expect("write");
    s
}

fn env_or(name: &str, default: f64) -> f64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
#[ignore = "bench mode; run with --release --ignored --nocapture"]
fn db_throughput_bench() {
    let rate = env_or("BENCH_RATE", 20_000.0);
    let seconds = env_or("BENCH_SECONDS", 5.0);
    let exe = std::env::current_exe().expect("own test binary");
    let mut child = Command::new(exe)
        .args(["--exact", "db_throughput_child", "--ignored", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn DB child");
    let pid = child.id();
    let out = child.stdout.take().expect("child stdout");
    let mut lines = BufReader::new(out).lines();
    let port: u16 = loop {
        let line = lines.next().expect("child prints its port").expect("readable");
        if let Some(at) = line.find("PORT ") {
            let d: String = line[at + 5..].chars().take_while(|c| c.is_ascii_digit()).collect();
            break d.parse().expect("port");
        }
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let lat: Arc<Mutex<Vec<f64>>> = Arc::new(Mutex::new(Vec::new()));
    let (delivered, sent, elapsed) = rt.block_on(async {
        let mut subs = Vec::new();
        for j in 0..SUBSCRIBERS {
            let name = format!("tpsub{j}");
            let regs = (0..PUBLISHERS)
                .map(|i| Message::register(&name, format!("TP_{i}"), 0.0, now()))
                .collect();
            let s = connect(port, &name, regs).await;
            let lat = lat.clone();
            subs.push(tokio::spawn(async move {
                let (mut rd, mut wr) = s.into_split();
                // heartbeats keep the DB from dropping a client that only listens (5 s rule)
                let hb = tokio::spawn(async move {
                    loop {
                        tokio::time::sleep(Duration::from_millis(900)).await;
                        let mut b = BytesMut::new();
                        Packet::single(Message::timing(now())).encode(&mut b).expect("encode");
                        if wr.write_all(&b).await.is_err() {
                            return;
                        }
                    }
                });
                let mut dec = PacketDecoder::new();
                let mut n = 0u64;
                let mut local = Vec::new();
                let end = tokio::time::Instant::now() + Duration::from_secs_f64(seconds + 2.5);
                loop {
                    match tokio::time::timeout_at(end, rd.read_buf(dec.buffer_mut())).await {
                        Ok(Ok(0)) | Ok(Err(_)) | Err(_) => break,
                        Ok(Ok(_)) => {}
                    }
                    let t = now();
                    while let Ok(Some(p)) = dec.decode() {
                        for m in p
                            .messages
                            .iter()
                            .filter(|m| m.kind == MsgType::Notify && m.key.starts_with(b"TP_"))
                        {
                            n += 1;
                            if n % 16 == 0 {
                                local.push((t - m.time) * 1e6);
                            }
                        }
                    }
                }
                hb.abort();
                lat.lock().expect("lock").extend(local);
                n
            }));
        }
        tokio::time::sleep(Duration::from_millis(300)).await;
        let start = std::time::Instant::now();
        let mut pubs = Vec::new();
        for i in 0..PUBLISHERS {
            pubs.push(tokio::spawn(async move {
                let name = format!("tppub{i}");
                let key = format!("TP_{i}");
                let mut s = connect(port, &name, Vec::new()).await;
                let mut tick = tokio::time::interval(Duration::from_secs_f64(BATCH as f64 / rate));
                tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Burst);
                let end = tokio::time::Instant::now() + Duration::from_secs_f64(seconds);
                let mut sent = 0u64;
                let mut id = 0;
                let mut buf = BytesMut::new();
                let mut last_t = 0.0;
                while tokio::time::Instant::now() < end {
                    tick.tick().await;
                    let t = now();
                    let mut msgs = Vec::with_capacity(BATCH + 1);
                    if t - last_t > 1.0 {
                        msgs.push(Message::timing(t));
                        last_t = t;
                    }
                    for _ in 0..BATCH {
                        let mut m = Message::notify_double(&name, &key, id as f64, t);
                        m.id = id;
                        id += 1;
                        msgs.push(m);
                    }
                    buf.clear();
                    Packet::new(msgs).encode(&mut buf).expect("encode");
                    if s.write_all(&buf).await.is_err() {
                        break;
                    }
                    sent += BATCH as u64;
                }
                sent
            }));
        }
        let mut sent = 0;
        for p in pubs {
            sent += p.await.expect("publisher");
        }
        let elapsed = start.elapsed().as_secs_f64();
        let mut delivered = 0;
        for s in subs {
            delivered += s.await.expect("subscriber");
        }
        (delivered, sent, elapsed)
    });
    let hwm = std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).map(str::to_string))
        .unwrap_or_default();
    drop(child.stdin.take());
    let _ = child.wait();
    let mut l = lat.lock().expect("lock").clone();
    l.sort_by(|a, b| a.total_cmp(b));
    let q = |p: f64| l.get(((l.len() as f64 - 1.0) * p) as usize).copied().unwrap_or(f64::NAN);
    let expected = sent * SUBSCRIBERS as u64;
    println!("db_throughput: publishers={PUBLISHERS} subscribers={SUBSCRIBERS} rate_per_publisher={rate} batch={BATCH}");
    println!("delivered_per_second: {:.0}", delivered as f64 / elapsed);
    println!("latency_p50_us: {:.0}", q(0.5));
    println!("latency_p99_us: {:.0}", q(0.99));
    println!("lost: {}", expected.saturating_sub(delivered));
    println!("db child {hwm}");
    assert!(delivered > 0, "nothing delivered");
}
