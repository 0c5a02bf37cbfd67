//! Our client against our MOOSDB on loopback: pub/sub of every type, wildcards, unregister,
//! server requests, poison, time warp and heartbeats.

mod client_support;

use std::time::Duration;

use bytes::Bytes;
use client_support::*;
use moos_bridge::client::{
    Client, ClientConfig, ClientError, ClientHandle, ConnectionStatus, MailReceiver, Value,
};
use moos_bridge::codec::{DataType, Message, MsgType};
use tokio::time::timeout;

async fn connect(port: u16, name: &str) -> (ClientHandle, MailReceiver) {
    let cfg = ClientConfig::new("127.0.0.1", port, name);
    timeout(WAIT, Client::connect(cfg)).await.expect("connect in time").expect("connect")
}

async fn next_for(rx: &mut MailReceiver, key: &str) -> Message {
    let mut found = None;
    let ok = recv_until(rx, |m| {
        if m.key.as_ref() == key.as_bytes() {
            found = Some(m.clone());
            true
        } else {
            false
        }
    })
    .await;
    assert!(ok, "no mail for {key}");
    found.expect("found")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_clients_every_type() {
    let db = OurDb::start(0).await;
    let (a, mut ma) = connect(db.port, "subA").await;
    let (b, _mb) = connect(db.port, "pubB").await;
    let info = a.wait_connected().await.expect("connected");
    assert_eq!(info.community, "ours");
    assert!(info.db_asynchronous);
    assert!(!info.skew_correction, "same host: no skew correction (§6.4)");

    for v in ["T_D", "T_S", "T_B", "T_AUX"] {
        a.register(v, 0.0).unwrap();
    }
    assert!(a.flush(WAIT).await);
    // Registrations are silent; give the DB a moment to file them before publishing.
    tokio::time::sleep(Duration::from_millis(200)).await;

    let blob = Bytes::from_static(&[0x00, 0x01, 0xfe, 0xff, 0x00]);
    b.notify("T_D", -0.0).unwrap();
    b.notify("T_S", "hello MOOS").unwrap();
    b.notify("T_B", Value::Binary(blob.clone())).unwrap();
    b.notify_aux("T_AUX", 1e300, "my_aux").unwrap();

    let d = next_for(&mut ma, "T_D").await;
    assert_eq!(d.data_type, DataType::Double);
    assert_eq!(d.dval.to_bits(), (-0.0f64).to_bits());
    assert_eq!(d.source.as_ref(), b"pubB");
    assert_eq!(d.community.as_ref(), b"ours");
    assert_eq!(d.kind, MsgType::Notify);
    assert!(d.id >= 0, "the poster's id is forwarded");
    assert!((d.time - moos_bridge::client::unix_now()).abs() < 5.0, "stamped with MOOS time");
    let s = next_for(&mut ma, "T_S").await;
    assert_eq!(Value::of(&s), Value::String("hello MOOS".into()));
    let bm = next_for(&mut ma, "T_B").await;
    assert_eq!(bm.data_type, DataType::Binary);
    assert_eq!(Value::of(&bm), Value::Binary(blob));
    let x = next_for(&mut ma, "T_AUX").await;
    assert_eq!(x.dval, 1e300);
    assert_eq!(x.source_aux.as_ref(), b"my_aux");

    // Registering for a variable that has a value delivers it at once.
    let (c, mut mc) = connect(db.port, "lateC").await;
    c.register("T_S", 0.0).unwrap();
    let s2 = next_for(&mut mc, "T_S").await;
    assert_eq!(s2.sval.as_ref(), b"hello MOOS");

    // Unregister: no more mail for that variable.
    a.unregister("T_D").unwrap();
    assert!(a.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(200)).await;
    b.notify("T_D", 2.0).unwrap();
    b.notify("T_S", "after").unwrap();
    let s3 = next_for(&mut ma, "T_S").await;
    assert_eq!(s3.sval.as_ref(), b"after");
    assert!(ma.drain().iter().all(|m| m.key.as_ref() != b"T_D"), "T_D after unregister");

    // Bad input is a typed error, not a panic.
    assert_eq!(a.register("", 0.0), Err(ClientError::EmptyVariable));
    assert_eq!(a.register("X", -1.0), Err(ClientError::BadInterval(-1.0)));
    assert!(matches!(a.register_wildcard("A,B", "*", 0.0), Err(ClientError::BadPattern(_))));
    for h in [&a, &b, &c] {
        h.close(WAIT).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn wildcard_subscriptions() {
    let db = OurDb::start(0).await;
    let (w, mut mw) = connect(db.port, "wildW").await;
    let (pa, _ma) = connect(db.port, "pubA").await;
    let (pb, _mb) = connect(db.port, "pubB").await;
    pa.notify("NAV_EXISTING", 7.0).unwrap();
    assert!(pa.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(200)).await;

    w.register_wildcard("NAV_*", "*", 0.0).unwrap();
    w.register_wildcard("*", "pubB", 0.0).unwrap();
    // An existing match is delivered at once.
    assert_eq!(next_for(&mut mw, "NAV_EXISTING").await.dval, 7.0);

    pa.notify("NAV_X", 1.0).unwrap();
    pa.notify("OTHER_A", 2.0).unwrap();
    pb.notify("OTHER_B", 3.0).unwrap();
    pa.notify("NAV_Y", 4.0).unwrap();
    let mut got = Vec::new();
    assert!(
        recv_until(&mut mw, |m| {
            got.push(m.key_str().into_owned());
            got.contains(&"NAV_Y".to_string()) && got.contains(&"OTHER_B".to_string())
        })
        .await
    );
    assert!(got.contains(&"NAV_X".to_string()));
    assert!(!got.contains(&"OTHER_A".to_string()), "OTHER_A is neither NAV_* nor from pubB");
    assert_eq!(w.wildcard_registrations().len(), 2);

    // Wildcard unregister drops the subscriptions to existing matches.
    w.unregister_wildcard("NAV_*", "*").unwrap();
    assert_eq!(w.wildcard_registrations().len(), 1);
    assert!(w.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(200)).await;
    pa.notify("NAV_X", 10.0).unwrap();
    pb.notify("OTHER_B", 11.0).unwrap();
    assert_eq!(next_for(&mut mw, "OTHER_B").await.dval, 11.0);
    assert!(mw.drain().iter().all(|m| m.key.as_ref() != b"NAV_X"));
    for h in [&w, &pa, &pb] {
        h.close(WAIT).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_requests_and_interval() {
    let db = OurDb::start(0).await;
    let (q, mut mq) = connect(db.port, "capQ").await;
    q.notify("SR_D", 1.5).unwrap();
    q.notify("SR_S", "text").unwrap();
    q.register("SR_UNWRITTEN", 0.0).unwrap();
    let summary = q.server_request("VAR_SUMMARY", WAIT).await.expect("VAR_SUMMARY reply");
    assert_eq!(summary.len(), 1);
    assert_eq!(summary[0].id, -2);
    let names = summary[0].sval_str().into_owned();
    for v in ["SR_D", "SR_S", "SR_UNWRITTEN"] {
        assert!(names.split(',').any(|n| n == v), "{v} in {names}");
    }
    let all = q.server_request("ALL", WAIT).await.expect("ALL reply");
    assert!(all.iter().any(|m| m.key.as_ref() == b"SR_D" && m.dval == 1.5));
    assert!(all.iter().all(|m| m.id == -2));
    // Unknown request: no reply at all, a clean timeout.
    let e = q.server_request("NONSENSE", Duration::from_millis(500)).await;
    assert_eq!(e, Err(ClientError::RequestTimeout("NONSENSE".into())));
    // Replies never show up as mail.
    assert!(mq.drain().iter().all(|m| m.id != -2));

    // Interval throttling is the DB's; the client passes the interval through.
    let (s, mut ms) = connect(db.port, "slowS").await;
    s.register("THR", 0.5).unwrap();
    assert!(s.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(200)).await;
    for i in 0..5 {
        q.notify("THR", i as f64).unwrap();
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let first = next_for(&mut ms, "THR").await;
    assert_eq!(first.dval, 0.0);
    tokio::time::sleep(Duration::from_millis(200)).await;
    let rest: Vec<f64> =
        ms.drain().iter().filter(|m| m.key.as_ref() == b"THR").map(|m| m.dval).collect();
    assert!(!rest.contains(&1.0) && !rest.contains(&2.0), "throttled values dropped: {rest:?}");
    q.close(WAIT).await;
    s.close(WAIT).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn duplicate_name_is_refused_and_first_client_unaffected() {
    let db = OurDb::start(0).await;
    let (first, mut m1) = connect(db.port, "dupName").await;
    let cfg = ClientConfig::new("127.0.0.1", db.port, "dupName");
    let r = timeout(WAIT, Client::connect(cfg)).await.expect("answer in time");
    match r {
        Err(ClientError::Refused(reason)) => assert!(reason.contains("already exists"), "{reason}"),
        other => panic!("expected a refusal, got {other:?}"),
    }
    first.register("DUP_X", 0.0).unwrap();
    first.notify("DUP_X", 5.0).unwrap();
    assert_eq!(next_for(&mut m1, "DUP_X").await.dval, 5.0);
    assert!(matches!(first.status(), ConnectionStatus::Connected(_)));
    first.close(WAIT).await;
    assert_eq!(first.status(), ConnectionStatus::Closed);
    assert!(timeout(WAIT, m1.recv()).await.expect("ends").is_none() || m1.is_terminated());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn time_warp_stamps_and_real_time_heartbeats() {
    let cfg = moos_bridge::db::DbConfig {
        time_warp: 10.0,
        client_timeout: Duration::from_secs(2),
        ..OurDb::config()
    };
    let db = OurDb::start_with(0, cfg).await;
    let mk = |name: &str| ClientConfig::new("127.0.0.1", db.port, name).with_time_warp(10.0);
    let (a, mut ma) = timeout(WAIT, Client::connect(mk("warpA"))).await.unwrap().unwrap();
    let (b, _mb) = timeout(WAIT, Client::connect(mk("warpB"))).await.unwrap().unwrap();
    a.register("TW", 0.0).unwrap();
    assert!(a.flush(WAIT).await);
    // Idle for longer than the DB's 2 s silence timeout: heartbeats keep us connected.
    tokio::time::sleep(Duration::from_secs(3)).await;
    b.notify("TW", 1.0).unwrap();
    let m = next_for(&mut ma, "TW").await;
    let unix = moos_bridge::client::unix_now();
    assert!((m.time / unix - 10.0).abs() < 0.01, "stamp {} is ~10 x unix {unix}", m.time);
    assert_eq!(a.stats().connections, 1, "never reconnected");
    assert_eq!(b.stats().connections, 1, "never reconnected");
    a.close(WAIT).await;
    b.close(WAIT).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn skew_is_estimated_from_timing_echoes_of_a_remote_db() {
    // A DB on "another host" whose clock is 100 s ahead.
    let db = ScriptedDb::start_with_offset(0, 100.0).await;
    let (h, _m) = connect(db.port(), "skewC").await;
    let info = h.wait_connected().await.unwrap();
    assert!(info.skew_correction, "other host: correction on");
    assert_eq!(info.db_host, "scripthost");
    // The welcome's crude skew is adopted at once, echoes refine it.
    assert!((h.clock().skew() - 100.0).abs() < 1.0, "skew {}", h.clock().skew());
    tokio::time::sleep(Duration::from_millis(2800)).await;
    assert!((h.clock().skew() - 100.0).abs() < 0.5, "skew {}", h.clock().skew());
    h.notify("SKEWED", 1.0).unwrap();
    assert!(h.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(100)).await;
    let got = db.received("skewC");
    let n = got.iter().find(|m| m.key.as_ref() == b"SKEWED").expect("notification received");
    let unix = moos_bridge::client::unix_now();
    assert!((n.time - unix - 100.0).abs() < 1.0, "stamped in DB time: {} vs {unix}", n.time);
    // Heartbeats are stamped with local time, without skew (§6.6).
    let t = got.iter().rev().find(|m| m.kind == MsgType::Timing).expect("heartbeats");
    assert!((t.time - unix).abs() < 5.0, "heartbeat time {} is local", t.time);
    h.close(WAIT).await;
}
