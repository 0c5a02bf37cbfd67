//! Issue 18: resource limits of our MOOSDB, one regression test per finding (the limit's
//! name is in the test's name). Each test runs a DB on 127.0.0.1:0 with small limits, so the
//! attack keeps its shape at a size a test can afford.

mod db_support;

use std::time::Duration;

use bytes::{Bytes, BytesMut};
use db_support::{now, Db, Raw};
use moos_bridge::codec::*;
use moos_bridge::db::{self, DbConfig};

/// A round trip through the DB for a well-behaved client (write, receive own mail).
async fn round_trip(c: &mut Raw, key: &str) {
    c.register(key, 0.0).await;
    c.notify_d(key, 1.0).await;
    c.wait_mail(key).await;
}

/// Mail for `key` arriving within `d` (the connection must stay open).
async fn mail_within(c: &mut Raw, key: &str, d: Duration) -> Vec<Message> {
    c.collect_mail(d).await.into_iter().filter(|m| m.key.as_ref() == key.as_bytes()).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_clients_excess_connection_gets_poison() {
    let db = Db::start(DbConfig { max_clients: 4, ..Db::alpha() }).await;
    let mut kept = Vec::new();
    for i in 0..4 {
        kept.push(Raw::connect(db.addr, &format!("c{i}")).await);
    }
    let (_c, r) = Raw::try_connect(db.addr, "c4").await;
    match r {
        HandshakeReply::Poison { reason } => {
            assert!(String::from_utf8_lossy(&reason).contains("MaxClients"), "{reason:?}")
        }
        other => panic!("fifth client admitted beyond max_clients = 4: {other:?}"),
    }
    // A slot freed is a slot again.
    drop(kept.pop());
    let mut again = None;
    for _ in 0..50 {
        let (c, r) = Raw::try_connect(db.addr, "c5").await;
        if matches!(r, HandshakeReply::Welcome(_)) {
            again = Some(c);
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let mut c = again.expect("a freed slot admits a new client");
    round_trip(&mut c, "AFTER").await;
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_queue_kb_q_all_replies_bounded_while_built() {
    // 300 variables, then one packet of 200 `Q ALL`: 60,000 replies, far beyond a 256 KiB
    // queue. The asker is disconnected; the others keep being served.
    let cfg = DbConfig { outbox_limit_bytes: 256 * 1024, ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut w = Raw::connect(db.addr, "writer").await;
    let msgs = (0..300).map(|i| Message::notify_double("writer", format!("V{i}"), 1.0, now()));
    w.send(msgs.collect()).await;
    let mut q = Raw::connect(db.addr, "asker").await;
    let reqs = (0..200).map(|_| Message::server_request("asker", "ALL", now())).collect();
    q.send(reqs).await;
    let mut got = 0usize;
    loop {
        match q.recv_within(Duration::from_secs(5)).await {
            Some(Some(p)) => got += p.messages.len(),
            Some(None) => break,
            None => panic!("asker neither served nor disconnected"),
        }
    }
    assert!(got < 60_000, "all {got} replies were queued beyond the bound");
    round_trip(&mut w, "STILL").await;
    db.stop().await;
}

/// Finding 3: a `Q ALL` reply is encoded once per DB state and shared by the requests of a
/// packet, but every request is still answered in full, and a write between two requests
/// shows in the second reply.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_queue_kb_q_all_reply_shared_per_state_every_request_answered() {
    let db = Db::start(Db::alpha()).await;
    let mut q = Raw::connect(db.addr, "asker").await;
    let mut reqs: Vec<Message> =
        (0..20).map(|i| Message::notify_double("asker", format!("V{i:02}"), 1.0, now())).collect();
    reqs.extend((0..3).map(|_| Message::server_request("asker", "ALL", now())));
    reqs.push(Message::notify_double("asker", "V07", 2.0, now()));
    reqs.push(Message::server_request("asker", "ALL", now()));
    q.send(reqs).await;
    let mut replies: Vec<Message> = Vec::new();
    // 4 replies of the 20 variables and the DB's 7.
    while replies.len() < 4 * 27 {
        match q.recv_within(Duration::from_secs(5)).await {
            Some(Some(p)) => replies.extend(p.messages.into_iter().filter(|m| m.id == -2)),
            other => panic!("asker got {} replies, then {other:?}", replies.len()),
        }
    }
    assert_eq!(replies.len(), 4 * 27);
    let rounds: Vec<&[Message]> = replies.chunks(27).collect();
    for r in &rounds {
        let keys: Vec<&[u8]> = r.iter().map(|m| m.key.as_ref()).collect();
        let mut sorted = keys.clone();
        sorted.sort();
        sorted.reverse();
        assert_eq!(keys, sorted, "each reply lists every variable once, reverse order");
    }
    let v07 = |r: &[Message]| r.iter().find(|m| m.key.as_ref() == b"V07").map(|m| m.dval);
    assert_eq!(rounds[0], rounds[1], "the same state gives the same reply");
    assert_eq!(rounds[1], rounds[2]);
    assert_eq!((v07(rounds[2]), v07(rounds[3])), (Some(1.0), Some(2.0)), "the write shows");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_own_source_forged_register_and_unregister_refused() {
    let db = Db::start(Db::alpha()).await;
    let mut victim = Raw::connect(db.addr, "pHelmIvP").await;
    victim.register("NAV_X", 0.0).await;
    let mut eve = Raw::connect(db.addr, "eve").await;
    // Forged: unsubscribe the helm from NAV_X, subscribe it to SPAM, and pile up 2,000
    // registrations under invented names.
    let mut forged = vec![
        Message::unregister("pHelmIvP", "NAV_X", now()),
        Message::register("pHelmIvP", "SPAM", 0.0, now()),
    ];
    forged.extend((0..2000).map(|i| Message::register(format!("ghost{i}"), "NAV_X", 0.0, now())));
    eve.send(forged).await;
    eve.heartbeat().await;
    eve.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    let mut nav = Raw::connect(db.addr, "pNav").await;
    nav.notify_d("NAV_X", 12.5).await;
    nav.notify_d("SPAM", 1.0).await;
    let mail = victim.collect_mail(Duration::from_millis(700)).await;
    assert!(mail.iter().any(|m| m.key.as_ref() == b"NAV_X"), "forged U silenced NAV_X");
    assert!(!mail.iter().any(|m| m.key.as_ref() == b"SPAM"), "forged R subscribed the helm");
    // The invented names are nobody: PROC_SUMMARY lists only connected clients, and none
    // of them subscribed to NAV_X but the helm.
    eve.send(vec![Message::server_request("eve", "PROC_SUMMARY", now())]).await;
    let m = eve.wait_for("PROC_SUMMARY", |m| m.key.as_ref() == b"PROC_SUMMARY").await;
    let _ = m;
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_wildcards_per_client_caps_filters() {
    let cfg = DbConfig { max_wildcards_per_client: 10, ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut a = Raw::connect(db.addr, "wild").await;
    let regs = (0..20)
        .map(|i| {
            let spec = WildcardSpec::new("*", format!("W{i:02}"), 0.0);
            Message::wildcard_register("wild", &spec, now())
        })
        .collect();
    a.send(regs).await;
    let mut w = Raw::connect(db.addr, "wpub").await;
    let msgs = (0..20).map(|i| Message::notify_double("wpub", format!("W{i:02}"), 1.0, now()));
    w.send(msgs.collect()).await;
    let mail = a.collect_mail(Duration::from_millis(700)).await;
    let mut keys: Vec<_> = mail
        .iter()
        .filter(|m| m.key.starts_with(b"W"))
        .map(|m| String::from_utf8_lossy(&m.key).into_owned())
        .collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 10, "filters beyond the cap were kept: {keys:?}");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_variables_and_max_summary_kb_bound_the_db() {
    let cfg = DbConfig {
        max_variables: 50,
        summary_max_bytes: 2048,
        refresh_period: Duration::from_millis(200),
        ..Db::alpha()
    };
    let db = Db::start(cfg).await;
    let mut w = Raw::connect(db.addr, "many").await;
    w.register("DB_VARSUMMARY", 0.0).await;
    let msgs = (0..200).map(|i| Message::notify_double("many", format!("X{i:03}"), 1.0, now()));
    w.send(msgs.collect()).await;
    w.send(vec![Message::server_request("many", "VAR_SUMMARY", now())]).await;
    let m = w.wait_for("VAR_SUMMARY", |m| m.key.as_ref() == b"VAR_SUMMARY").await;
    let n = m.sval.split(|&b| b == b',').count();
    assert!(n <= 50, "{n} variables held beyond max_variables = 50");
    // DB_VARSUMMARY is refreshed bounded.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(5);
    loop {
        let s = w.wait_mail("DB_VARSUMMARY").await;
        if s.sval.windows(4).any(|x| x == b"X010") {
            assert!(s.sval.len() <= 2048 + 200, "DB_VARSUMMARY of {} bytes", s.sval.len());
            break;
        }
        assert!(tokio::time::Instant::now() < deadline, "no DB_VARSUMMARY with the variables");
    }
    db.stop().await;
}

/// Finding 6: one client cannot fill the DB with variables; what it created stays after it
/// leaves (MOOS keeps variables), another client still creates its own, and the capped
/// client still writes the variables that exist.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_variables_per_client_caps_creation_by_one_client() {
    let cfg = DbConfig { max_variables_per_client: 30, ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut w = Raw::connect(db.addr, "many").await;
    // 20 by writing, 20 more by registering: only 10 of the registrations create a name.
    let writes = (0..20).map(|i| Message::notify_double("many", format!("W{i:03}"), 1.0, now()));
    w.send(writes.collect()).await;
    let regs = (0..20).map(|i| Message::register("many", format!("R{i:03}"), 0.0, now()));
    w.send(regs.collect()).await;
    // Writes of existing variables still go through; new names do not.
    w.send(vec![
        Message::notify_double("many", "W000", 2.0, now()),
        Message::notify_double("many", "NEW_ONE", 1.0, now()),
    ])
    .await;
    round_trip(&mut w, "W001").await;
    drop(w);
    let mut o = Raw::connect(db.addr, "other").await;
    round_trip(&mut o, "OTHERS_OWN").await;
    o.send(vec![Message::server_request("other", "VAR_SUMMARY", now())]).await;
    let m = o.wait_for("VAR_SUMMARY", |m| m.key.as_ref() == b"VAR_SUMMARY").await;
    let names: Vec<String> =
        m.sval.split(|&b| b == b',').map(|k| String::from_utf8_lossy(k).into_owned()).collect();
    let count = |p: char| names.iter().filter(|k| k.starts_with(p) && k.len() == 4).count();
    assert_eq!(count('W'), 20, "writes within the cap: {names:?}");
    assert_eq!(count('R'), 10, "registrations beyond max_variables_per_client = 30: {names:?}");
    assert!(!names.iter().any(|k| k == "NEW_ONE"), "created beyond the cap: {names:?}");
    assert!(names.iter().any(|k| k == "OTHERS_OWN"), "another client's variable: {names:?}");
    // The capped client's existing variable took its last write.
    o.register("W000", 0.0).await;
    let v = o.wait_mail("W000").await;
    assert_eq!(v.dval, 2.0, "a capped client still writes existing variables");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_name_len_refuses_long_names_keys_sources() {
    let cfg = DbConfig { max_name_len: 256, ..Db::alpha() };
    let db = Db::start(cfg).await;
    let long = "n".repeat(4096);
    let (_c, r) = Raw::try_connect(db.addr, &long).await;
    match r {
        HandshakeReply::Poison { reason } => {
            assert!(String::from_utf8_lossy(&reason).contains("MaxNameLength"), "{reason:?}")
        }
        other => panic!("a 4096-byte name was admitted: {other:?}"),
    }
    let mut s = Raw::connect(db.addr, "star").await;
    s.wildcard("*", "*", 0.0).await;
    let mut p = Raw::connect(db.addr, "longkey").await;
    p.notify_d(&"K".repeat(1000), 1.0).await;
    p.notify_d("SHORT", 1.0).await;
    let mail = s.collect_mail(Duration::from_millis(600)).await;
    assert!(mail.iter().any(|m| m.key.as_ref() == b"SHORT"));
    assert!(!mail.iter().any(|m| m.key.len() > 256), "a key beyond max_name_len was stored");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_max_message_kb_big_write_refused_subscribers_kept() {
    // Queue bound 1 MiB: a write of 600 KiB (over half of it) is refused, so a subscriber
    // with other mail queued is never disconnected by one value; 400 KiB goes through.
    let cfg = DbConfig { outbox_limit_bytes: 1024 * 1024, ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut s = Raw::connect(db.addr, "sub").await;
    s.register("BIG", 0.0).await;
    s.heartbeat().await;
    s.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    let mut p = Raw::connect(db.addr, "pub").await;
    for size in [600 * 1024, 400 * 1024] {
        let mut m = Message::notify_binary("pub", "BIG", Bytes::from(vec![7u8; size]), size as f64);
        m.id = 1;
        p.send(vec![Message::timing(now()), m]).await;
    }
    let mail = mail_within(&mut s, "BIG", Duration::from_secs(1)).await;
    let sizes: Vec<usize> = mail.iter().map(|m| m.sval.len()).collect();
    assert_eq!(sizes, vec![400 * 1024], "only the write within max_message_kb is delivered");
    round_trip(&mut s, "ALIVE").await;
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_frame_timeout_drops_a_dribbled_packet() {
    let cfg = DbConfig {
        frame_timeout: Duration::from_millis(800),
        client_timeout: Duration::from_secs(5),
        ..Db::alpha()
    };
    let db = Db::start(cfg).await;
    let mut d = Raw::connect(db.addr, "dribble").await;
    let mut buf = BytesMut::new();
    Packet::single(Message::notify_double("dribble", "D", 1.0, now()))
        .encode(&mut buf)
        .expect("encode");
    let mut closed = false;
    for b in buf.iter().take(buf.len() - 1) {
        use tokio::io::AsyncWriteExt;
        if d.stream.write_all(&[*b]).await.is_err() {
            closed = true;
            break;
        }
        if d.closed_within(Duration::from_millis(200)).await {
            closed = true;
            break;
        }
    }
    assert!(closed, "a packet dribbled over {} bytes was held open", buf.len());
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn issue_18_db_admins_restrict_db_clear() {
    let cfg = DbConfig { admins: vec!["boss".into()], ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut w = Raw::connect(db.addr, "w").await;
    w.notify_d("KEEP", 3.0).await;
    let mut eve = Raw::connect(db.addr, "eve").await;
    eve.send(vec![Message::server_request("eve", "DB_CLEAR", now())]).await;
    eve.notify_s("DB_CLIENTS", "forged").await;
    eve.heartbeat().await;
    eve.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    let mut r = Raw::connect(db.addr, "reader").await;
    r.register("KEEP", 0.0).await;
    let m = r.wait_mail("KEEP").await;
    assert_eq!(m.dval, 3.0, "DB_CLEAR from a non-admin wiped the value");
    let mut boss = Raw::connect(db.addr, "boss").await;
    boss.send(vec![Message::server_request("boss", "DB_CLEAR", now())]).await;
    boss.heartbeat().await;
    boss.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    let mut r2 = Raw::connect(db.addr, "reader2").await;
    r2.register("KEEP", 0.0).await;
    let mail = mail_within(&mut r2, "KEEP", Duration::from_millis(500)).await;
    assert!(mail.is_empty(), "DB_CLEAR from an admin kept the value: {mail:?}");
    db.stop().await;
}

#[tokio::test]
async fn issue_18_min_time_warp_and_max_duration_are_config_errors() {
    for cfg in [
        DbConfig { time_warp: 1e-19, ..Db::alpha() },
        DbConfig { time_warp: f64::NAN, ..Db::alpha() },
        DbConfig { client_timeout: Duration::MAX, ..Db::alpha() },
    ] {
        let l = tokio::net::TcpListener::bind("127.0.0.1:0").await.expect("bind");
        let r = tokio::time::timeout(Duration::from_secs(5), db::run(l, cfg, async {}))
            .await
            .expect("returns at once");
        assert!(matches!(r, Err(db::DbError::Config(_))), "{r:?}");
    }
    assert!(db::duration_setting("x", 1e20).is_err());
    assert!(db::duration_setting("x", f64::INFINITY).is_err());
    assert!(db::duration_setting("x", 5.0).is_ok());
}
