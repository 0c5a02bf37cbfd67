//! DB semantics end to end on loopback, with raw-socket clients built on the codec.

mod db_support;

use std::time::Duration;

use bytes::Bytes;
use db_support::{now, Db, Raw};
use moos_bridge::codec::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn welcome_and_timing_echo() {
    let db = Db::start(Db::alpha()).await;
    let mut c = Raw::connect(db.addr, "capA").await;
    let w = c.welcome.clone().expect("welcome");
    assert_eq!(w.community.as_ref(), b"alpha");
    assert_eq!(w.hostname.as_ref(), b"capturehost");
    assert!(w.asynchronous);
    let t = Message::timing(now());
    c.send(vec![t.clone()]).await;
    let p = c.recv().await.expect("echo");
    let e = &p.messages[0];
    assert_eq!(e.kind, MsgType::Timing);
    assert_eq!(e.time.to_bits(), t.time.to_bits(), "echo keeps the client's stamp");
    assert!((e.dval - now()).abs() < 5.0, "dval is DB time");
    assert_eq!(e.dval2, 0.0);
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pubsub_every_type_and_community_fill() {
    let db = Db::start(Db::alpha()).await;
    let mut s = Raw::connect(db.addr, "capS").await;
    let mut p = Raw::connect(db.addr, "capP").await;
    for k in ["V_D", "V_S", "V_B"] {
        s.register(k, 0.0).await;
    }
    s.heartbeat().await;
    s.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    p.notify_d("V_D", -0.0).await;
    let m = s.wait_mail("V_D").await;
    assert_eq!(m.data_type, DataType::Double);
    assert_eq!(m.dval.to_bits(), (-0.0f64).to_bits());
    assert_eq!(m.community.as_ref(), b"alpha");
    assert_eq!(m.source.as_ref(), b"capP");
    p.notify_s("V_S", "hello").await;
    let m = s.wait_mail("V_S").await;
    assert_eq!((m.data_type, m.sval.as_ref()), (DataType::String, &b"hello"[..]));
    let bin: &'static [u8] = &[0, 1, 2, 3, 0x7f, 0x80, 0xfe, 0xff, 0];
    let mut b = Message::notify_binary("capP", "V_B", Bytes::from_static(bin), now());
    b.community = Bytes::from_static(b"other");
    b.source_aux = Bytes::from_static(b"aux\0\xff");
    b.id = 77;
    p.send(vec![b.clone()]).await;
    let m = s.wait_mail("V_B").await;
    assert_eq!(m.sval.as_ref(), bin);
    assert_eq!(m.community.as_ref(), b"other", "client community kept");
    assert_eq!(m.source_aux.as_ref(), b"aux\0\xff");
    assert_eq!(m.id, 77, "poster's id forwarded");
    assert_eq!(m.time.to_bits(), b.time.to_bits(), "poster's time forwarded");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn register_gets_current_value_and_type_lock() {
    let db = Db::start(Db::alpha()).await;
    let mut w = Raw::connect(db.addr, "capW").await;
    w.notify_d("X", 2.5).await;
    w.notify_s("X", "wrong type").await; // dropped: X is a double
    let mut r = Raw::connect(db.addr, "capR").await;
    // let the writes land first
    w.heartbeat().await;
    w.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    r.register("X", 0.0).await;
    let m = r.wait_mail("X").await;
    assert_eq!((m.dval, m.id, m.data_type), (2.5, -1, DataType::Double));
    assert_eq!(m.community.as_ref(), b"alpha");
    let more = r.collect_mail(Duration::from_millis(300)).await;
    assert!(more.is_empty(), "no second value: {more:?}");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn interval_drops_not_delays() {
    let db = Db::start(Db::alpha()).await;
    let mut s = Raw::connect(db.addr, "capS").await;
    let mut p = Raw::connect(db.addr, "capP").await;
    s.register("TH", 0.5).await;
    s.heartbeat().await;
    s.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    for i in 1..=4 {
        p.notify_d("TH", i as f64).await;
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    tokio::time::sleep(Duration::from_millis(250)).await;
    p.notify_d("TH", 5.0).await;
    let got: Vec<f64> =
        s.collect_mail(Duration::from_millis(500)).await.iter().map(|m| m.dval).collect();
    assert_eq!(got, vec![1.0, 5.0], "2,3,4 fall inside the interval and are dropped");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wildcards_existing_and_new_and_unregister() {
    let db = Db::start(Db::alpha()).await;
    let mut a = Raw::connect(db.addr, "capPubA").await;
    let mut b = Raw::connect(db.addr, "capPubB").await;
    a.notify_d("WC_OLD", 1.0).await;
    a.heartbeat().await;
    a.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    let mut w = Raw::connect(db.addr, "capW").await;
    w.wildcard("*", "WC_*", 0.0).await;
    let m = w.wait_mail("WC_OLD").await;
    assert_eq!(m.dval, 1.0, "existing match delivered at once");
    w.wildcard("capPubB", "B_*", 0.0).await;
    b.notify_d("WC_NEW", 2.0).await;
    assert_eq!(w.wait_mail("WC_NEW").await.dval, 2.0);
    // B_X first written by A: our DB (deviation) still picks it up once B writes it.
    a.notify_d("B_X", 3.0).await;
    b.notify_d("B_X", 4.0).await;
    let m = w.wait_mail("B_X").await;
    assert_eq!(m.dval, 4.0);
    assert_eq!(m.source.as_ref(), b"capPubB");
    // '/' removes the subscriptions and (deviation) the filter.
    let spec = WildcardSpec::new("*", "WC_*", 0.0);
    let mut u = Message::wildcard_unregister("capW", &spec, now());
    u.id = 99;
    w.send(vec![u]).await;
    w.heartbeat().await;
    w.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    a.notify_d("WC_OLD", 5.0).await;
    a.notify_d("WC_LATER", 6.0).await;
    let got = w.collect_mail(Duration::from_millis(400)).await;
    assert!(got.iter().all(|m| !m.key.starts_with(b"WC_")), "nothing after '/': {got:?}");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn duplicate_name_poisoned_first_unaffected() {
    let db = Db::start(Db::alpha()).await;
    let mut first = Raw::connect(db.addr, "capDup").await;
    let (mut second, reply) = Raw::try_connect(db.addr, "capDup").await;
    match reply {
        HandshakeReply::Poison { reason } => {
            assert_eq!(reason.as_ref(), b"A client of this name (\"capDup\") already exists")
        }
        other => panic!("expected poison, got {other:?}"),
    }
    assert!(second.closed_within(Duration::from_secs(2)).await);
    first.heartbeat().await;
    first.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    db.stop().await;
    // the name is free again once the first leaves
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn name_is_freed_on_disconnect() {
    let db = Db::start(Db::alpha()).await;
    let c = Raw::connect(db.addr, "capRe").await;
    drop(c);
    let deadline = tokio::time::Instant::now() + Duration::from_secs(3);
    loop {
        let (_c, r) = Raw::try_connect(db.addr, "capRe").await;
        if matches!(r, HandshakeReply::Welcome(_)) {
            break;
        }
        assert!(tokio::time::Instant::now() < deadline, "name never freed");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_requests() {
    let db = Db::start(Db::alpha()).await;
    let mut q = Raw::connect(db.addr, "capQ").await;
    q.notify_d("SR_D", 1.5).await;
    q.notify_s("SR_S", "text").await;
    q.register("SR_UNWRITTEN", 0.0).await;
    q.send(vec![Message::server_request("capQ", "VAR_SUMMARY", now())]).await;
    let m = q.wait_for("VAR_SUMMARY", |m| m.id == -2).await;
    assert_eq!(
        m.sval_str(),
        "DB_CLIENTS,DB_EVENT,DB_QOS,DB_RWSUMMARY,DB_TIME,DB_UPTIME,DB_VARSUMMARY,SR_D,SR_S,SR_UNWRITTEN"
    );
    assert_eq!(m.source.as_ref(), b"MOOSDB_alpha");
    q.send(vec![Message::server_request("capQ", "ALL", now())]).await;
    let mut all = Vec::new();
    while all.len() < 10 {
        let p = q.recv().await.expect("open");
        all.extend(p.messages.into_iter().filter(|m| m.id == -2));
    }
    let keys: Vec<String> = all.iter().map(|m| m.key_str().into_owned()).collect();
    let mut sorted = keys.clone();
    sorted.sort();
    sorted.reverse();
    assert_eq!(keys, sorted, "ALL is reverse alphabetical");
    let un = all.iter().find(|m| m.key.as_ref() == b"SR_UNWRITTEN").expect("unwritten listed");
    assert_eq!(un.data_type, DataType::NotSet);
    let d = all.iter().find(|m| m.key.as_ref() == b"SR_D").expect("SR_D");
    assert_eq!((d.dval, d.community.as_ref()), (1.5, &b"alpha"[..]));
    assert!(d.time >= 0.0 && d.time < 60.0, "time since DB start: {}", d.time);
    q.send(vec![Message::server_request("capQ", "PROC_SUMMARY", now())]).await;
    let m = q.wait_for("PROC_SUMMARY", |m| m.key.as_ref() == b"PROC_SUMMARY").await;
    assert_eq!(m.sval_str(), "capQ:SUBSCRIBED=,SR_UNWRITTEN,PUBLISHED=,SR_D,SR_S");
    q.send(vec![Message::server_request("capQ", "NONSENSE", now())]).await;
    let got = q.collect_mail(Duration::from_millis(300)).await;
    assert!(got.iter().all(|m| m.id != -2), "unknown request: no reply");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn db_variables_are_published_without_client_traffic() {
    let cfg =
        moos_bridge::db::DbConfig { refresh_period: Duration::from_millis(200), ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut d = Raw::connect(db.addr, "capD").await;
    for k in ["DB_TIME", "DB_UPTIME", "DB_CLIENTS", "DB_EVENT", "DB_QOS", "DB_RWSUMMARY"] {
        d.register(k, 0.0).await;
    }
    let ev = d.wait_mail("DB_EVENT").await;
    assert_eq!(ev.sval_str(), "connected=capD");
    assert_eq!(ev.source.as_ref(), b"MOOSDB_alpha");
    let c =
        d.wait_for("DB_CLIENTS", |m| m.key.as_ref() == b"DB_CLIENTS" && !m.sval.is_empty()).await;
    assert_eq!(c.sval_str(), "capD,");
    let t = d.wait_mail("DB_TIME").await;
    assert!((t.dval - now()).abs() < 5.0);
    let e = Raw::connect(db.addr, "capE").await;
    let ev = d.wait_for("connected=capE", |m| m.sval.as_ref() == b"connected=capE").await;
    assert_eq!(ev.key.as_ref(), b"DB_EVENT");
    drop(e);
    d.wait_for("disconnected=capE", |m| m.sval.as_ref() == b"disconnected=capE").await;
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn time_warp_stamps() {
    let cfg = moos_bridge::db::DbConfig { time_warp: 10.0, ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut c = Raw::connect(db.addr, "capTW").await;
    c.send(vec![Message::timing(now() * 10.0)]).await;
    let e = c.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    assert!((e.dval / (now() * 10.0) - 1.0).abs() < 1e-6, "DB time is warped");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn response_option_sets_write_spacing() {
    let cfg = moos_bridge::db::DbConfig {
        response: moos_bridge::db::parse_response_list("capC:250").expect("valid"),
        ..Db::alpha()
    };
    let db = Db::start(cfg).await;
    let mut c = Raw::connect(db.addr, "capC").await;
    let mut o = Raw::connect(db.addr, "other").await;
    c.heartbeat().await;
    o.heartbeat().await;
    assert_eq!(c.wait_for("echo", |m| m.kind == MsgType::Timing).await.dval2, 0.25);
    assert_eq!(o.wait_for("echo", |m| m.kind == MsgType::Timing).await.dval2, 0.0);
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn silent_client_dropped_after_timeout() {
    let cfg =
        moos_bridge::db::DbConfig { client_timeout: Duration::from_millis(500), ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut q = Raw::connect(db.addr, "quiet1").await;
    assert!(q.closed_within(Duration::from_secs(3)).await, "silent client not dropped");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn legacy_sync_client_gets_null_first_and_held_mail() {
    let db = Db::start(Db::alpha()).await;
    let mut s = Raw::connect_raw(db.addr, "syncC").await;
    let mut hs = Handshake::message("syncC", now());
    hs.key = Bytes::new();
    let mut buf = bytes::BytesMut::new();
    buf.extend_from_slice(&BANNER);
    Packet::single(hs).encode(&mut buf).expect("encode");
    s.write(&buf).await;
    let w = s.recv().await.expect("welcome");
    assert_eq!(w.messages[0].kind, MsgType::Welcome);
    s.register("SY", 0.0).await;
    let r = s.recv().await.expect("reply");
    assert_eq!(r.messages[0].kind, MsgType::Null);
    let mut p = Raw::connect(db.addr, "pub").await;
    p.notify_d("SY", 3.0).await;
    // no push to a legacy client
    assert!(s.recv_within(Duration::from_millis(300)).await.is_none());
    let null = Message { source: Bytes::from_static(b"syncC"), ..Message::default() };
    s.send(vec![null]).await;
    let r = s.recv().await.expect("reply");
    assert_eq!(r.messages[0].kind, MsgType::Null);
    assert_eq!(r.messages.get(1).map(|m| m.dval), Some(3.0));
    db.stop().await;
}
