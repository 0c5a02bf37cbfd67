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
