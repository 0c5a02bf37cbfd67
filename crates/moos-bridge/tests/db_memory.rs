//! Memory bench mode (prints figures; run on demand):
//!
//! ```text
//! cargo test -p moos-bridge --test db_memory -- --ignored --nocapture
//! ```
//!
//! Our DB runs in a child process (this test binary re-executed), 200 clients connect, each
//! subscribes to 10 variables (those of its 10 neighbours) and publishes its own at 10 Hz.
//! The child's peak RSS (VmHWM from /proc/PID/status) is printed and checked against the
//! 64 MiB target.

mod db_support;

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use bytes::BytesMut;
use db_support::now;
use moos_bridge::codec::*;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

const CLIENTS: usize = 200;
const SUBS: usize = 10;
const HZ: u64 = 10;
const SECONDS: u64 = 20;
const CHILD_ENV: &str = "MOOS_BRIDGE_DB_MEMORY_CHILD";

/// The child: runs the DB on 127.0.0.1:0, prints the port, serves until stdin closes.
#[test]
#[ignore = "helper process of db_memory_200_clients"]
fn db_memory_child() {
    if std::env::var_os(CHILD_ENV).is_some() {
        db_support::serve_child_db();
    }
}

fn vm_hwm_kib(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

async fn client(port: u16, i: usize, received: Arc<AtomicU64>, stop: tokio::time::Instant) {
    let name = format!("mem{i:03}");
    let mut s =
        tokio::time::timeout(Duration::from_secs(10), TcpStream::connect(("127.0.0.1", port)))
            .await
            .expect("connect in time")
            .expect("connect");
    let mut buf = BytesMut::new();
    buf.extend_from_slice(&BANNER);
    Handshake::packet(&name, now()).encode(&mut buf).expect("encode");
    let mut regs = Vec::new();
    for k in 1..=SUBS {
        let mut r = Message::register(&name, format!("MEM_{:03}", (i + k) % CLIENTS), 0.0, now());
        r.id = k as i32;
        regs.push(r);
    }
    Packet::new(regs).encode(&mut buf).expect("encode");
    s.write_all(&buf).await.expect("write");
    let (mut rd, mut wr) = s.into_split();
    let rcv = received.clone();
    let reader = tokio::spawn(async move {
        let mut dec = PacketDecoder::new();
        loop {
            match rd.read_buf(dec.buffer_mut()).await {
                Ok(0) | Err(_) => return,
                Ok(_) => {}
            }
            while let Ok(Some(p)) = dec.decode() {
                let n = p.messages.iter().filter(|m| m.kind == MsgType::Notify).count();
                rcv.fetch_add(n as u64, Ordering::Relaxed);
            }
        }
    });
    let mut tick = tokio::time::interval(Duration::from_millis(1000 / HZ));
    let key = format!("MEM_{i:03}");
    let mut id = 100;
    let mut n = 0u64;
    while tokio::time::Instant::now() < stop {
        tick.tick().await;
        let mut msgs = Vec::with_capacity(2);
        if n % HZ == 0 {
            msgs.push(Message::timing(now()));
        }
        let mut m = Message::notify_double(&name, &key, n as f64, now());
        m.id = id;
        id += 1;
        msgs.push(m);
        n += 1;
        let mut b = BytesMut::new();
        Packet::new(msgs).encode(&mut b).expect("encode");
        if wr.write_all(&b).await.is_err() {
            break;
        }
    }
    drop(wr);
    let _ = tokio::time::timeout(Duration::from_secs(3), reader).await;
}

#[test]
#[ignore = "bench mode: 200 clients for 20 s; run with --ignored --nocapture"]
fn db_memory_200_clients() {
    let exe = std::env::current_exe().expect("own test binary");
    let mut child = Command::new(exe)
        .args(["--exact", "db_memory_child", "--ignored", "--nocapture", "--test-threads=1"])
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
        let line = lines.next().expect("child prints its port").expect("child stdout readable");
        // libtest may print "test db_memory_child ... " on the same line first
        if let Some(at) = line.find("PORT ") {
            let digits: String =
                line[at + 5..].chars().take_while(|c| c.is_ascii_digit()).collect();
            break digits.parse().expect("port number");
        }
    };
    let base = vm_hwm_kib(pid).expect("child status readable");
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let received = Arc::new(AtomicU64::new(0));
    let started = std::time::Instant::now();
    rt.block_on(async {
        let stop = tokio::time::Instant::now() + Duration::from_secs(SECONDS);
        let mut set = tokio::task::JoinSet::new();
        for i in 0..CLIENTS {
            set.spawn(client(port, i, received.clone(), stop));
        }
        while set.join_next().await.is_some() {}
    });
    let elapsed = started.elapsed().as_secs_f64();
    let peak = vm_hwm_kib(pid).expect("child status readable");
    drop(child.stdin.take());
    let _ = child.wait();
    let got = received.load(Ordering::Relaxed);
    let expected = (CLIENTS * SUBS) as f64 * HZ as f64 * SECONDS as f64;
    println!("db_memory: clients={CLIENTS} subscriptions_each={SUBS} publish_hz={HZ} seconds={elapsed:.1}");
    println!("db_memory: delivered={got} (ideal {expected:.0}), {:.0} msg/s", got as f64 / elapsed);
    println!(
        "db_memory: child VmHWM at start {} KiB, peak {} KiB ({:.1} MiB)",
        base,
        peak,
        peak as f64 / 1024.0
    );
    assert!(got as f64 > 0.5 * expected, "DB delivered too little: {got}");
    assert!(peak < 64 * 1024, "peak RSS {peak} KiB is over the 64 MiB target");
}
