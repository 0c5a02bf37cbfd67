//! Issue 18, the findings that need the `mmocic db` process itself: startup errors for
//! durations and exposure, file-descriptor exhaustion, a stderr pipe nobody reads, and the
//! DB's peak memory under `Q ALL` amplification. Clients are blocking raw sockets built on
//! the codec; every wait has a timeout.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use bytes::BytesMut;
use moos_bridge::codec::*;

const BIN: &str = env!("CARGO_BIN_EXE_mmocic");

fn now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).expect("clock").as_secs_f64()
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

/// A `mmocic db` child; killed on drop.
struct DbProc {
    child: Child,
    port: u16,
}

impl Drop for DbProc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl DbProc {
    /// Starts `mmocic db` on a free port, through `sh -c` with `prefix` (e.g. `ulimit -n 40;`).
    /// `read_stderr`: drain stderr in a thread (else it stays a pipe nobody reads).
    fn start(prefix: &str, args: &[&str], read_stderr: bool) -> DbProc {
        let port = free_port();
        let script = format!("{prefix} exec \"$0\" db --moos_port={port} \"$@\"");
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(script)
            .arg(BIN)
            .args(args)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn mmocic db");
        let err = child.stderr.take().expect("stderr");
        if read_stderr {
            std::thread::spawn(move || {
                let mut r = BufReader::new(err);
                let mut line = String::new();
                while r.read_line(&mut line).map(|n| n > 0).unwrap_or(false) {
                    line.clear();
                }
            });
        } else {
            // Keep the pipe open and unread for the child's whole life.
            std::mem::forget(err);
        }
        let deadline = Instant::now() + Duration::from_secs(20);
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(Instant::now() < deadline, "mmocic db did not start listening");
            std::thread::sleep(Duration::from_millis(50));
        }
        DbProc { child, port }
    }

    fn status_kib(&self, field: &str) -> u64 {
        let s = std::fs::read_to_string(format!("/proc/{}/status", self.child.id()))
            .expect("/proc status");
        let line = s.lines().find(|l| l.starts_with(field)).expect("field");
        line.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("number")
    }
}

struct Client {
    s: TcpStream,
    dec: PacketDecoder,
}

impl Client {
    fn connect(port: u16, name: &str) -> Result<(Client, HandshakeReply), String> {
        let s = TcpStream::connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
        s.set_read_timeout(Some(Duration::from_secs(3))).expect("timeout");
        s.set_write_timeout(Some(Duration::from_secs(10))).expect("timeout");
        let mut c = Client { s, dec: PacketDecoder::new() };
        let mut buf = BytesMut::new();
        buf.extend_from_slice(&BANNER);
        Handshake::packet(name, now()).encode(&mut buf).expect("encode");
        c.s.write_all(&buf).map_err(|e| e.to_string())?;
        let p = c.recv().ok_or("no handshake reply")?;
        let r = HandshakeReply::from_packet(&p).ok_or("empty reply")?;
        Ok((c, r))
    }

    fn send(&mut self, msgs: Vec<Message>) {
        let mut buf = BytesMut::new();
        Packet::new(msgs).encode(&mut buf).expect("encode");
        self.s.write_all(&buf).expect("write");
    }

    /// Next packet; `None` on EOF, error or the 3 s read timeout.
    fn recv(&mut self) -> Option<Packet> {
        loop {
            match self.dec.decode() {
                Ok(Some(p)) => return Some(p),
                Ok(None) => {}
                Err(_) => return None,
            }
            let mut b = [0u8; 65536];
            match self.s.read(&mut b) {
                Ok(0) | Err(_) => return None,
                Ok(n) => self.dec.extend_from_slice(&b[..n]),
            }
        }
    }

    /// Publishes `key` and waits for its own mail (subscribed first); false on timeout.
    fn round_trip(&mut self, name: &str, key: &str) -> bool {
        self.send(vec![Message::register(name, key, 0.0, now())]);
        self.send(vec![Message::notify_double(name, key, 1.0, now())]);
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            match self.recv() {
                Some(p) if p.messages.iter().any(|m| m.key.as_ref() == key.as_bytes()) => {
                    return true
                }
                Some(_) => {}
                None => return false,
            }
        }
        false
    }
}

fn run_db(args: &[&str], mission: Option<&str>) -> (i32, String) {
    let dir = std::env::temp_dir().join(format!("mmocic-h18-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let mut cmd = Command::new(BIN);
    cmd.arg("db").current_dir(&dir);
    if let Some(text) = mission {
        let f = dir.join("m.moos");
        std::fs::write(&f, text).expect("write mission");
        cmd.arg(&f);
    }
    let port = free_port().to_string();
    cmd.arg(format!("--moos_port={port}")).args(args).stdin(Stdio::null());
    let mut child = cmd.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().expect("spawn");
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(st) = child.try_wait().expect("wait") {
            let mut e = String::new();
            let _ = child.stderr.take().expect("stderr").read_to_string(&mut e);
            return (st.code().unwrap_or(-1), e);
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return (-2, "still running".into());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn issue_18_max_duration_and_min_time_warp_are_startup_errors() {
    for (args, mission) in [
        (vec!["--moos_timeout=1e20"], None),
        (vec!["--moos_time_warp=1e-19"], None),
        (vec![], Some("ClientTimeout = inf\n")),
        (vec![], Some("MOOSTimeWarp = 1e-19\n")),
        (vec!["--frame_timeout=nan"], None),
    ] {
        let (code, err) = run_db(&args, mission);
        assert_eq!(code, 1, "{args:?} {mission:?}: exit {code}, stderr: {err}");
        assert!(err.contains("must be") || err.contains("outside"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn issue_18_allow_remote_needed_to_bind_beyond_loopback() {
    let (code, err) = run_db(&[], Some("ServerHost = 0.0.0.0\n"));
    assert_eq!(code, 1, "ServerHost = 0.0.0.0 was bound silently: {err}");
    assert!(err.contains("m.moos:1:1") && err.contains("AllowRemote"), "{err}");
    let (code, err) = run_db(&["--bind=::"], None);
    assert_eq!(code, 1, "--bind :: without --allow_remote: {err}");
    // With the flag it listens (and warns); it keeps running until killed.
    let (code, _) = run_db(&["--bind=0.0.0.0", "--allow_remote"], None);
    assert_eq!(code, -2, "--allow_remote did not start the DB");
}

#[test]
fn issue_18_log_rate_per_client_unread_stderr_never_freezes_the_db() {
    let db = DbProc::start("", &[], false);
    let (mut w, _) = Client::connect(db.port, "clash").expect("connect");
    w.send(vec![Message::notify_double("clash", "CLASH", 1.0, now())]);
    // 20,000 writes of the wrong type: a warning each in the C++ DB and in ours before the
    // fix, far beyond the 64 KiB a pipe holds.
    for _ in 0..4 {
        let flood =
            (0..5000).map(|i| Message::notify_string("clash", "CLASH", format!("{i}"), now()));
        w.send(flood.collect());
    }
    // Connecting and disconnecting clients log too.
    for i in 0..50 {
        let _ = Client::connect(db.port, &format!("churn{i}"));
    }
    let (mut ok, _) = Client::connect(db.port, "good").expect("the DB still admits clients");
    assert!(ok.round_trip("good", "GOOD_RT"), "the DB froze on its unread stderr");
}

#[test]
fn issue_18_max_clients_out_of_file_descriptors_accept_loop_survives() {
    // 40 descriptors in all; the DB's own take ~10, so connections beyond ~30 hit EMFILE.
    let db = DbProc::start("ulimit -n 40 &&", &["--max_clients=1000"], true);
    let mut kept = Vec::new();
    let mut refused = 0;
    for i in 0..45 {
        match Client::connect(db.port, &format!("fd{i}")) {
            Ok((c, HandshakeReply::Welcome(_))) => kept.push(c),
            Ok((_, HandshakeReply::Poison { reason })) => {
                assert!(String::from_utf8_lossy(&reason).contains("file descriptors"));
                refused += 1;
            }
            // Closed at once without a word is a refusal too, but never silence.
            Err(e) if e.contains("no handshake reply") || e.contains("reset") => refused += 1,
            Err(e) => panic!("connection {i}: {e}"),
        }
    }
    assert!(refused > 0, "45 connections fit in 40 descriptors?");
    drop(kept.drain(5..));
    std::thread::sleep(Duration::from_millis(300));
    let (mut c, r) = Client::connect(db.port, "after").expect("the DB still accepts");
    assert!(matches!(r, HandshakeReply::Welcome(_)), "{r:?}");
    assert!(c.round_trip("after", "AFTER_RT"));
    assert!(kept[0].round_trip("fd0", "EARLY_RT"), "an early client lost service");
}

#[test]
fn issue_18_max_queue_kb_q_all_amplification_keeps_peak_memory() {
    let db = DbProc::start("", &["--max_queue_kb=1024"], true);
    let (mut w, _) = Client::connect(db.port, "w").expect("connect");
    w.send(
        (0..1000).map(|i| Message::notify_double("w", format!("V{i:04}"), 1.0, now())).collect(),
    );
    assert!(w.round_trip("w", "READY"));
    let base = db.status_kib("VmHWM:");
    let (mut q, _) = Client::connect(db.port, "amp").expect("connect");
    // 500 x `Q ALL` of 1,000 variables: 500,000 replies (about 100 MB built at once before
    // the fix), against a 1 MiB queue.
    q.send((0..500).map(|_| Message::server_request("amp", "ALL", now())).collect());
    while q.recv().is_some() {}
    assert!(w.round_trip("w", "AFTER_AMP"));
    let peak = db.status_kib("VmHWM:");
    assert!(peak < base + 40 * 1024, "peak RSS went from {base} KiB to {peak} KiB");
}

#[test]
fn issue_18_ivp_eval_non_finite_value_is_an_error() {
    let nines = "9".repeat(400);
    let f = format!("H,0,,2,1,1,10,D,x;0;1;11:y;0;1;11,G,0,0,F,0,10,0,10,0,0,{nines}.");
    let out = Command::new(BIN).args(["ivp", "eval", &f, "3,3"]).output().expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stdout {:?}", String::from_utf8_lossy(&out.stdout));
    assert!(err.contains("not a finite number"), "{err}");
    let big = "H,0,,2,1,1,10,D,x;0;1;100000:y;0;1;100000,G,0,0,F,0,10,0,10,0,0,5.";
    let out = Command::new(BIN).args(["ivp", "eval", big, "3,3"]).output().expect("run");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("MAX_DOMAIN_POINTS"));
}

// ---------------------------------------------------------------------------------------------
// Soak bench (issue 18): under each DB attack, a well-behaved publisher/subscriber pair at
// 50 Hz; prints p99 latency, loss and DB RSS before / peak / after per attack. Ignored by
// default (about 2 minutes); figures, not assertions on time:
//   MMOCIC_SOAK_BIN=target/release/mmocic cargo test -p mmocic --test db_hardening_cli \
//     -- --ignored --nocapture soak

/// `mmocic` to soak: `MMOCIC_SOAK_BIN` (e.g. a release build), else this build's.
fn soak_bin() -> String {
    std::env::var("MMOCIC_SOAK_BIN").unwrap_or_else(|_| BIN.to_string())
}

fn rss_kib(pid: u32, field: &str) -> u64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            let l = s.lines().find(|l| l.starts_with(field))?.to_string();
            l.split_whitespace().nth(1)?.parse().ok()
        })
        .unwrap_or(0)
}

struct SoakFigures {
    sent: u64,
    received: u64,
    p50_ms: f64,
    p99_ms: f64,
    max_ms: f64,
    disconnects: u64,
}

/// The well-behaved pair: `soak_pub` writes SOAK_SEQ (sval "seq,unix_time") at 50 Hz until
/// `stop`; `soak_sub` receives it (reconnecting if dropped) and records each latency.
fn soak_pair(
    port: u16,
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> std::thread::JoinHandle<SoakFigures> {
    use std::sync::atomic::Ordering;
    let (sub_ready_tx, sub_ready_rx) = std::sync::mpsc::channel::<()>();
    let pub_done = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(u64::MAX));
    let sub = {
        let pub_done = pub_done.clone();
        std::thread::spawn(move || {
            let mut lat = Vec::new();
            let mut seen = std::collections::HashSet::new();
            let mut disconnects = 0u64;
            let mut ready = Some(sub_ready_tx);
            let mut grace: Option<Instant> = None;
            'connect: loop {
                let Ok((mut c, _)) = Client::connect(port, "soak_sub") else {
                    if std::env::var_os("MMOCIC_SOAK_DEBUG").is_some() {
                        eprintln!("soak_sub: connect failed");
                    }
                    disconnects += 1;
                    std::thread::sleep(Duration::from_millis(50));
                    continue;
                };
                c.s.set_read_timeout(Some(Duration::from_millis(100))).expect("timeout");
                c.send(vec![Message::register("soak_sub", "SOAK_SEQ", 0.0, now())]);
                if let Some(tx) = ready.take() {
                    let _ = tx.send(());
                }
                let mut b = vec![0u8; 1 << 16];
                let mut beat = Instant::now();
                loop {
                    // A heartbeat as libMOOS sends, so the DB's client timeout keeps us.
                    if beat.elapsed() > Duration::from_millis(500) {
                        c.send(vec![Message::timing(now())]);
                        beat = Instant::now();
                    }
                    let total = pub_done.load(Ordering::Relaxed);
                    if total != u64::MAX {
                        // The publisher is done: up to 3 s more for the last messages.
                        let g =
                            *grace.get_or_insert_with(|| Instant::now() + Duration::from_secs(3));
                        if seen.len() as u64 >= total || Instant::now() > g {
                            break 'connect;
                        }
                    }
                    match c.s.read(&mut b) {
                        Ok(0) => {
                            if std::env::var_os("MMOCIC_SOAK_DEBUG").is_some() {
                                eprintln!("soak_sub: EOF after {} messages", seen.len());
                            }
                            disconnects += 1;
                            continue 'connect;
                        }
                        Ok(n) => c.dec.extend_from_slice(&b[..n]),
                        Err(e)
                            if matches!(
                                e.kind(),
                                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                            ) =>
                        {
                            continue
                        }
                        Err(e) => {
                            if std::env::var_os("MMOCIC_SOAK_DEBUG").is_some() {
                                eprintln!("soak_sub: read error {e}");
                            }
                            disconnects += 1;
                            continue 'connect;
                        }
                    }
                    let t = now();
                    loop {
                        match c.dec.decode() {
                            Ok(Some(p)) => {
                                for m in p.messages.iter().filter(|m| m.key.as_ref() == b"SOAK_SEQ")
                                {
                                    let s = m.sval_str();
                                    let mut it = s.split(',');
                                    let seq = it.next().and_then(|v| v.parse::<u64>().ok());
                                    let t0 = it.next().and_then(|v| v.parse::<f64>().ok());
                                    if let (Some(seq), Some(t0)) = (seq, t0) {
                                        if seen.insert(seq) {
                                            lat.push((t - t0) * 1e3);
                                        }
                                    }
                                }
                            }
                            Ok(None) => break,
                            Err(e) => {
                                if std::env::var_os("MMOCIC_SOAK_DEBUG").is_some() {
                                    eprintln!("soak_sub: decode error {e}");
                                }
                                disconnects += 1;
                                continue 'connect;
                            }
                        }
                    }
                }
            }
            (lat, seen.len() as u64, disconnects)
        })
    };
    std::thread::spawn(move || {
        let _ = sub_ready_rx.recv_timeout(Duration::from_secs(10));
        std::thread::sleep(Duration::from_millis(200));
        let (mut p, _) = Client::connect(port, "soak_pub").expect("publisher connects");
        let mut seq = 0u64;
        let start = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            seq += 1;
            let t = now();
            p.send(vec![Message::notify_string(
                "soak_pub",
                "SOAK_SEQ",
                format!("{seq},{t:.6}"),
                t,
            )]);
            let next = start + Duration::from_millis(20 * seq);
            if let Some(d) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(d);
            }
        }
        pub_done.store(seq, Ordering::Relaxed);
        let (mut lat, received, disconnects) = sub.join().expect("subscriber");
        lat.sort_by(f64::total_cmp);
        let q = |f: f64| {
            lat.get(((lat.len() as f64 - 1.0) * f).round() as usize).copied().unwrap_or(f64::NAN)
        };
        SoakFigures {
            sent: seq,
            received,
            p50_ms: q(0.5),
            p99_ms: q(0.99),
            max_ms: lat.last().copied().unwrap_or(f64::NAN),
            disconnects,
        }
    })
}

/// Connects `name` raw (no reply awaited beyond the handshake); `None` if refused.
fn attacker(port: u16, name: &str) -> Option<Client> {
    match Client::connect(port, name) {
        Ok((c, HandshakeReply::Welcome(_))) => Some(c),
        _ => None,
    }
}

fn attack(n: u32, port: u16) {
    match n {
        1 => {
            // 300 handshaken connections (max_clients 200) sending empty packets for 3 s.
            let mut cs: Vec<Client> =
                (0..300).filter_map(|i| attacker(port, &format!("fd{i}"))).collect();
            for _ in 0..3 {
                for c in &mut cs {
                    let mut buf = BytesMut::new();
                    Packet::new(vec![]).encode(&mut buf).expect("encode");
                    let _ = c.s.write_all(&buf);
                }
                std::thread::sleep(Duration::from_secs(1));
            }
        }
        2 => {
            // Tiny variables written beside 3 MiB throwaway values, 100 times (300 MiB).
            let mut c = attacker(port, "pin").expect("connect");
            let big = "x".repeat(3 << 20);
            for i in 0..100 {
                c.send(vec![
                    Message::notify_double("pin", format!("TINY_{i}"), 1.0, now()),
                    Message::notify_string("pin", "THROWAWAY", big.clone(), now()),
                ]);
            }
            let _ = c.round_trip("pin", "PIN_DONE");
        }
        3 => {
            // 1000 variables, then 2000 x `Q ALL` in one packet.
            let mut c = attacker(port, "amp").expect("connect");
            c.send(
                (0..1000)
                    .map(|i| Message::notify_double("amp", format!("AV{i:04}"), 1.0, now()))
                    .collect(),
            );
            c.send((0..2000).map(|_| Message::server_request("amp", "ALL", now())).collect());
            let deadline = Instant::now() + Duration::from_secs(10);
            while Instant::now() < deadline && c.recv().is_some() {}
        }
        4 => {
            // 200,000 registrations of SOAK_SEQ with forged sources.
            let mut c = attacker(port, "forger").expect("connect");
            for chunk in 0..20 {
                c.send(
                    (0..10_000)
                        .map(|i| {
                            Message::register(
                                format!("ghost{}", chunk * 10_000 + i),
                                "SOAK_SEQ",
                                0.0,
                                now(),
                            )
                        })
                        .collect(),
                );
            }
            let _ = c.round_trip("forger", "FORGE_DONE");
        }
        5 => {
            // 30,000 distinct `*` registrations in one packet.
            let mut c = attacker(port, "wild").expect("connect");
            c.send(
                (0..30_000)
                    .map(|i| {
                        Message::wildcard_register(
                            "wild",
                            &WildcardSpec::new("*", format!("W{i}*"), 0.0),
                            now(),
                        )
                    })
                    .collect(),
            );
            let _ = c.round_trip("wild", "WILD_DONE");
        }
        6 => {
            // 300,000 variables in one packet (max_variables 200,000, max_variables_per_client
            // 20,000).
            let mut c = attacker(port, "vars").expect("connect");
            c.send(
                (0..300_000)
                    .map(|i| Message::notify_double("vars", format!("V{i}"), 1.0, now()))
                    .collect(),
            );
            let _ = c.round_trip("vars", "VARS_DONE");
        }
        7 => {
            // A 9 MiB client name, and long keys from a normal client.
            let _ = Client::connect(port, &"n".repeat(9 << 20));
            let mut c = attacker(port, "longkey").expect("connect");
            c.send(
                (0..20)
                    .map(|i| {
                        Message::notify_double(
                            "longkey",
                            format!("{i}{}", "k".repeat(1 << 20)),
                            1.0,
                            now(),
                        )
                    })
                    .collect(),
            );
            let _ = c.round_trip("longkey", "LONG_DONE");
        }
        8 => {
            // A 9 MiB value written to the pair's own variable.
            let mut c = attacker(port, "huge").expect("connect");
            c.send(vec![Message::notify_string("huge", "SOAK_SEQ", "v".repeat(9 << 20), now())]);
            let _ = c.round_trip("huge", "HUGE_DONE");
        }
        9 => {
            // A type-clash flood: 200,000 string writes to a double variable.
            let mut c = attacker(port, "clash").expect("connect");
            c.send(vec![Message::notify_double("clash", "CLASH", 1.0, now())]);
            for _ in 0..20 {
                c.send(
                    (0..10_000)
                        .map(|i| Message::notify_string("clash", "CLASH", format!("{i}"), now()))
                        .collect(),
                );
            }
            let _ = c.round_trip("clash", "CLASH_DONE");
        }
        12 => {
            // 50 connections dribbling a packet one byte per 100 ms for 4 s.
            let mut cs: Vec<Client> =
                (0..50).filter_map(|i| attacker(port, &format!("drib{i}"))).collect();
            let mut buf = BytesMut::new();
            Packet::new(vec![Message::notify_double("x", "DRIB", 1.0, now())])
                .encode(&mut buf)
                .expect("encode");
            for k in 0..40 {
                for c in &mut cs {
                    let _ = c.s.write_all(&buf[k % buf.len()..k % buf.len() + 1]);
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        13 => {
            // A forged `U` of the subscriber's variable and `Q DB_CLEAR` (DB admins set).
            let mut c = attacker(port, "evil").expect("connect");
            for _ in 0..100 {
                c.send(vec![
                    Message::unregister("soak_sub", "SOAK_SEQ", now()),
                    Message::server_request("evil", "DB_CLEAR", now()),
                ]);
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        _ => unreachable!(),
    }
}

#[test]
#[ignore = "soak bench: about 2 minutes; prints figures"]
fn soak_issue_18_attacks_well_behaved_pair_p99_loss_rss() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let bin = soak_bin();
    println!(
        "soak: {bin}; load {}",
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
    );
    println!(
        "| # | attack | sent | lost | p50 ms | p99 ms | max ms | sub drops | RSS before MB | peak MB | after MB |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let names = [
        (1, "300 connections (max_clients 200), empty packets"),
        (2, "300 MiB of throwaway values beside tiny vars"),
        (3, "1000 vars, 2000 x Q ALL in one packet"),
        (4, "200,000 forged-source registrations"),
        (5, "30,000 wildcard registrations, one packet"),
        (6, "300,000 variables, one packet"),
        (7, "9 MiB client name, 1 MiB keys"),
        (8, "9 MiB value on the pair's variable"),
        (9, "200,000 type-clash writes (log flood)"),
        (12, "50 connections dribbling 1 byte / 100 ms"),
        (13, "forged U of the subscriber + Q DB_CLEAR"),
    ];
    let only: Option<u32> = std::env::var("MMOCIC_SOAK_ONLY").ok().and_then(|v| v.parse().ok());
    for (n, what) in names.into_iter().filter(|(n, _)| only.is_none_or(|o| o == *n)) {
        let port = free_port();
        let mut args = vec![format!("--moos_port={port}")];
        if n == 1 {
            args.push("--max_clients=200".into());
        }
        if n == 13 {
            args.push("--db_admins=admin".into());
        }
        let mut child = Command::new(&bin)
            .arg("db")
            .args(&args)
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn mmocic db");
        let pid = child.id();
        let deadline = Instant::now() + Duration::from_secs(20);
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(Instant::now() < deadline, "mmocic db did not start");
            std::thread::sleep(Duration::from_millis(50));
        }
        let stop = Arc::new(AtomicBool::new(false));
        let pair = soak_pair(port, stop.clone());
        std::thread::sleep(Duration::from_secs(2));
        let before = rss_kib(pid, "VmRSS:");
        let sampling = Arc::new(AtomicBool::new(true));
        let sampler = {
            let sampling = sampling.clone();
            std::thread::spawn(move || {
                let mut peak = 0;
                while sampling.load(Ordering::Relaxed) {
                    peak = peak.max(rss_kib(pid, "VmRSS:"));
                    std::thread::sleep(Duration::from_millis(20));
                }
                peak
            })
        };
        attack(n, port);
        // The attacker has left (its sockets are closed); let the DB settle.
        std::thread::sleep(Duration::from_secs(3));
        sampling.store(false, Ordering::Relaxed);
        let peak = sampler.join().expect("sampler");
        let after = rss_kib(pid, "VmRSS:");
        stop.store(true, Ordering::Relaxed);
        let f = pair.join().expect("pair");
        let _ = child.kill();
        let _ = child.wait();
        let mb = |k: u64| k as f64 / 1024.0;
        println!(
            "| {n} | {what} | {} | {} | {:.2} | {:.2} | {:.1} | {} | {:.1} | {:.1} | {:.1} |",
            f.sent,
            f.sent.saturating_sub(f.received),
            f.p50_ms,
            f.p99_ms,
            f.max_ms,
            f.disconnects,
            mb(before),
            mb(peak),
            mb(after)
        );
    }
}
