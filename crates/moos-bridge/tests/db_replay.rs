//! Server-side replay: our DB is fed the captured client byte streams (with the captured
//! timing) and must answer with replies equivalent to the real MOOSDB's: the same messages
//! in the same order per connection, equal up to what the spec says varies (DB time stamps,
//! skew, write frequencies, the timing of the DB's own variables). Each place where our DB
//! deliberately differs from the C++ DB is listed per capture and checked to differ exactly
//! as documented.

mod codec_support;

use std::collections::BTreeSet;
use std::time::Duration;

use bytes::Bytes;
use codec_support::capture::{self, Capture, Connection, Dir, Note};
use moos_bridge::codec::*;
use moos_bridge::db::{self, DbConfig};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::time::{sleep_until, timeout, Instant};

/// Captures whose client side is replayed against our DB: all of them.
const SERVER_SCENARIOS: &[&str] = capture::CAPTURES;

#[derive(Debug, Default)]
struct Normalized {
    /// Messages in order (mail, replies, welcome, poison, nulls), as comparison strings.
    main: Vec<String>,
    /// Timing echoes: client stamp and write spacing.
    echoes: Vec<String>,
    /// The DB's own variables (their timing legitimately differs): key (+ value for DB_EVENT).
    db_vars: BTreeSet<String>,
}

fn s(b: &Bytes) -> String {
    format!("{:?}", String::from_utf8_lossy(b))
}

fn is_db_key(k: &[u8]) -> bool {
    k.starts_with(b"DB_")
}

fn normalize(msgs: &[Message]) -> Normalized {
    let mut n = Normalized::default();
    for m in msgs {
        match m.kind {
            MsgType::Timing => {
                n.echoes.push(format!("T time={} dval2={}", m.time.to_bits(), m.dval2))
            }
            MsgType::Welcome => n.main.push(format!(
                "W aux={} comm={} sval={}",
                s(&m.source_aux),
                s(&m.community),
                s(&m.sval)
            )),
            MsgType::Poison => n.main.push(format!("K {}", s(&m.sval))),
            MsgType::Null => n.main.push(".".to_string()),
            MsgType::Notify if m.id == -2 => {
                let key = m.key.as_ref();
                if key == b"VAR_SUMMARY" || key == b"PROC_SUMMARY" {
                    n.main.push(format!("Q {} {} src={}", s(&m.key), s(&m.sval), s(&m.source)));
                } else if is_db_key(key) {
                    n.main.push(format!("Q-ALL {}", s(&m.key)));
                } else {
                    n.main.push(format!(
                        "Q-ALL {} {} src={} aux={} comm={} dval={} sval={}",
                        s(&m.key),
                        m.data_type.as_u8() as char,
                        s(&m.source),
                        s(&m.source_aux),
                        s(&m.community),
                        m.dval,
                        s(&m.sval)
                    ));
                }
            }
            MsgType::Notify if is_db_key(&m.key) && m.source.starts_with(b"MOOSDB") => {
                if m.key.as_ref() == b"DB_EVENT" {
                    n.db_vars.insert(format!("DB_EVENT {}", s(&m.sval)));
                } else {
                    n.db_vars.insert(String::from_utf8_lossy(&m.key).into_owned());
                }
            }
            _ => n.main.push(format!(
                "{} id={} {} src={} aux={} comm={} key={} time={} dval={:?} dval2={:?} sval={}",
                m.kind.as_u8() as char,
                m.id,
                m.data_type.as_u8() as char,
                s(&m.source),
                s(&m.source_aux),
                s(&m.community),
                s(&m.key),
                m.time.to_bits(),
                m.dval,
                m.dval2,
                if m.sval.len() > 64 {
                    format!(
                        "<{} bytes, sum {}>",
                        m.sval.len(),
                        m.sval.iter().map(|&b| b as u64).sum::<u64>()
                    )
                } else {
                    s(&m.sval)
                }
            )),
        }
    }
    n
}

/// Decodes a DB→client byte stream.
fn decode_stream(bytes: &[u8]) -> Vec<Message> {
    let mut dec = PacketDecoder::new();
    dec.extend_from_slice(bytes);
    let mut out = Vec::new();
    while let Some(p) = dec.decode().expect("DB stream decodes") {
        out.extend(p.messages);
    }
    out
}

/// Deliberate differences, per capture: (connection, what).
#[derive(Debug, Clone, Copy)]
enum Deviation {
    /// Our DB closes the connection at its first malformed packet (the C++ DB crashes,
    /// hangs, or guesses); only the replies before it are compared.
    ClosesAtMalformed(usize),
    /// Our DB sends a main-sequence message the C++ DB does not (prefix of the normalized
    /// string).
    Extra(usize, &'static str),
    /// The C++ DB sends a main-sequence message ours does not.
    Missing(usize, &'static str),
    /// Connection not compared at all (the C++ DB was dead: nothing to compare with).
    Skip(usize),
    /// Timing echoes not compared: the C++ DB left this client waiting behind another
    /// connection's handshake, ours answers at once.
    PromptEchoes(usize),
}

fn deviations(name: &str) -> Vec<Deviation> {
    use Deviation::*;
    match name {
        // Friendlier wildcard app pattern: checked at every new writer, not only the first.
        "wildcard" => {
            vec![Extra(2, "N id=1 D src=\"capPubB\" aux=\"\" comm=\"alpha\" key=\"OTHER_A\"")]
        }
        // '/' removes the stored filter, so the variable created later is not delivered.
        "unregister" => {
            vec![Missing(1, "N id=5 D src=\"capP\" aux=\"\" comm=\"alpha\" key=\"UR_W_NEW\"")]
        }
        // A banner split over two writes is accepted.
        "edge_banner" => vec![Extra(4, "W ")],
        "edge_banner_only" => vec![PromptEchoes(2)],
        "edge_garbage" => vec![ClosesAtMalformed(1), ClosesAtMalformed(2)],
        "edge_huge_len" => vec![ClosesAtMalformed(1)],
        "edge_neg_len" => vec![ClosesAtMalformed(1), Skip(2)],
        "edge_neg_strlen" => vec![ClosesAtMalformed(1), Skip(2)],
        "edge_msglen_lie" => vec![ClosesAtMalformed(1)],
        _ => vec![],
    }
}

fn config_for(name: &str) -> DbConfig {
    let mut cfg = DbConfig {
        community: "alpha".into(),
        hostname: "capturehost".into(),
        ..DbConfig::default()
    };
    match name {
        "timewarp" => cfg.time_warp = 10.0,
        "consolidation" => cfg.response = db::parse_response_list("capC:250").expect("valid"),
        _ => {}
    }
    cfg
}

/// What one replayed connection got back.
struct Replayed {
    bytes: Vec<u8>,
    closed_by_db: bool,
}

async fn replay_conn(addr: std::net::SocketAddr, conn: Connection, start: Instant) -> Replayed {
    let at = |t: f64| start + Duration::from_secs_f64(t.max(0.0));
    // client writes grouped by capture time
    let mut writes: Vec<(f64, Vec<u8>)> = Vec::new();
    for b in conn.blocks.iter().filter(|b| b.dir == Dir::ToDb) {
        match writes.last_mut() {
            Some((t, buf)) if *t == b.t => buf.extend(&b.bytes),
            _ => writes.push((b.t, b.bytes.clone())),
        }
    }
    let close_t = conn
        .events
        .iter()
        .find(|(_, e)| e.starts_with("client sends TCP"))
        .map(|(t, _)| *t)
        .unwrap_or_else(|| writes.last().map(|w| w.0 + 1.0).unwrap_or(conn.syn + 1.0));
    sleep_until(at(conn.syn)).await;
    let stream = timeout(Duration::from_secs(5), TcpStream::connect(addr))
        .await
        .expect("connect in time")
        .expect("connect");
    let (mut rd, mut wr) = stream.into_split();
    let reader = tokio::spawn(async move {
        let mut got = Vec::new();
        let mut buf = vec![0u8; 64 * 1024];
        loop {
            match timeout(Duration::from_secs(30), rd.read(&mut buf)).await {
                Ok(Ok(0)) | Ok(Err(_)) => return (got, true),
                Ok(Ok(n)) => got.extend_from_slice(&buf[..n]),
                Err(_) => return (got, false),
            }
        }
    });
    for (t, bytes) in writes {
        sleep_until(at(t)).await;
        if wr.write_all(&bytes).await.is_err() {
            break;
        }
    }
    sleep_until(at(close_t)).await;
    // If the real DB closed first, ours must close too: give it time before our FIN.
    let db_closed_first = conn
        .events
        .iter()
        .find(|(_, e)| e.starts_with("DB sends TCP") || e.starts_with("client sends TCP"))
        .is_some_and(|(_, e)| e.starts_with("DB sends TCP"));
    if db_closed_first {
        let deadline = Instant::now() + Duration::from_secs(3);
        while !reader.is_finished() && Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }
    let before_close = reader.is_finished();
    let _ = wr.shutdown().await;
    let (bytes, eof) = timeout(Duration::from_secs(5), reader)
        .await
        .expect("DB answers our FIN")
        .expect("reader task");
    assert!(eof, "DB did not close after client FIN");
    Replayed { bytes, closed_by_db: before_close }
}

async fn replay(name: &'static str) -> Result<(), String> {
    let cap: Capture = capture::load(name);
    let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
    let addr = listener.local_addr().expect("addr");
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let dbt = tokio::spawn(db::run(listener, config_for(name), async move {
        let _ = stop_rx.await;
    }));
    let devs = deviations(name);
    let start = Instant::now() + Duration::from_millis(50);
    let mut tasks = Vec::new();
    for conn in cap.connections.clone() {
        if devs.iter().any(|d| matches!(d, Deviation::Skip(c) if *c == conn.number))
            || !conn.blocks.iter().any(|b| b.dir == Dir::ToDb)
        {
            continue;
        }
        let n = conn.number;
        tasks.push((n, tokio::spawn(replay_conn(addr, conn, start))));
    }
    let mut errors = Vec::new();
    for (n, t) in tasks {
        let got = t.await.expect("replay task");
        let conn = cap.connections.iter().find(|c| c.number == n).expect("conn");
        // expected replies, truncated at our deliberate close
        let malformed_at = conn
            .blocks
            .iter()
            .filter(|b| b.dir == Dir::ToDb)
            .find(|b| match &b.note {
                Note::Malformed(_) => true,
                Note::Msg(m) => m.lie.is_some(),
                _ => false,
            })
            .map(|b| b.t);
        let closes = devs.iter().any(|d| matches!(d, Deviation::ClosesAtMalformed(c) if *c == n));
        let exp_bytes: Vec<u8> = conn
            .blocks
            .iter()
            .filter(|b| b.dir == Dir::ToClient)
            .filter(|b| !closes || malformed_at.is_none_or(|t| b.t < t))
            .flat_map(|b| b.bytes.iter().copied())
            .collect();
        let mut exp = normalize(&decode_stream(&exp_bytes));
        let mut ours = normalize(&decode_stream(&got.bytes));
        if closes {
            if !got.closed_by_db {
                errors.push(format!(
                    "{name} conn {n}: our DB did not close the malformed connection"
                ));
            }
            // echoes after the malformed packet may or may not have been sent before it
            ours.echoes.truncate(exp.echoes.len());
        }
        for d in &devs {
            match *d {
                Deviation::Extra(c, prefix) if c == n => {
                    match ours.main.iter().position(|m| m.starts_with(prefix)) {
                        Some(i) => {
                            ours.main.remove(i);
                        }
                        None => errors
                            .push(format!("{name} conn {n}: documented extra {prefix:?} not sent")),
                    }
                }
                Deviation::Missing(c, prefix) if c == n => {
                    match exp.main.iter().position(|m| m.starts_with(prefix)) {
                        Some(i) => {
                            exp.main.remove(i);
                        }
                        None => errors.push(format!("{name} conn {n}: capture lacks {prefix:?}")),
                    }
                    if ours.main.iter().any(|m| m.starts_with(prefix)) {
                        errors.push(format!(
                            "{name} conn {n}: {prefix:?} sent although documented missing"
                        ));
                    }
                }
                _ => {}
            }
        }
        if ours.main != exp.main {
            errors.push(format!(
                "{name} conn {n}: replies differ\n  capture: {:#?}\n  ours:    {:#?}",
                exp.main, ours.main
            ));
        }
        let prompt = devs.iter().any(|d| matches!(d, Deviation::PromptEchoes(c) if *c == n));
        if !prompt && ours.echoes != exp.echoes {
            errors.push(format!(
                "{name} conn {n}: timing echoes differ\n  capture: {:?}\n  ours:    {:?}",
                exp.echoes, ours.echoes
            ));
        }
        if !exp.db_vars.is_subset(&ours.db_vars) {
            errors.push(format!(
                "{name} conn {n}: DB variables missing: {:?}",
                exp.db_vars.difference(&ours.db_vars).collect::<Vec<_>>()
            ));
        }
    }
    let _ = stop_tx.send(());
    timeout(Duration::from_secs(10), dbt)
        .await
        .map_err(|_| format!("{name}: DB did not stop"))?
        .map_err(|e| format!("{name}: DB task {e}"))?
        .map_err(|e| format!("{name}: DB error {e}"))?;
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("\n"))
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn our_db_answers_captured_clients_like_the_real_moosdb() {
    // every capture is replayed (a missing file fails in `capture::load`)
    let mut set = tokio::task::JoinSet::new();
    for name in SERVER_SCENARIOS {
        set.spawn(replay(name));
    }
    let mut failures = Vec::new();
    while let Some(r) = set.join_next().await {
        if let Err(e) = r.expect("scenario task") {
            failures.push(e);
        }
    }
    assert!(
        failures.is_empty(),
        "{} scenario(s) differ:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}
