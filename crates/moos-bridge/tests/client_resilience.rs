//! Our client against our MOOSDB under stress: 200 clients coming and going, a client that
//! stops reading, a DB restart on the same port.

mod client_support;

use std::time::Duration;

use client_support::*;
use moos_bridge::client::{Client, ClientConfig, ClientHandle, ConnectionStatus, MailReceiver};
use moos_bridge::codec::{Handshake, Message, BANNER};
use tokio::io::AsyncWriteExt;
use tokio::time::timeout;

async fn connect(port: u16, name: &str) -> (ClientHandle, MailReceiver) {
    let cfg = ClientConfig::new("127.0.0.1", port, name);
    timeout(WAIT, Client::connect(cfg)).await.expect("connect in time").expect("connect")
}

/// Collect the `dval`s of `key` until `n` arrived.
async fn collect(rx: &mut MailReceiver, key: &str, n: usize) -> Vec<f64> {
    let mut v = Vec::new();
    let ok = recv_until(rx, |m| {
        if m.key.as_ref() == key.as_bytes() {
            v.push(m.dval);
        }
        v.len() >= n
    })
    .await;
    assert!(ok, "{key}: only {} of {n} values arrived", v.len());
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_hundred_clients_come_and_go_while_others_receive_everything_in_order() {
    let db = OurDb::start(0).await;
    let (steady, mut ms) = connect(db.port, "steadySub").await;
    let (publisher, _mp) = connect(db.port, "steadyPub").await;
    steady.register("CHURN_SEQ", 0.0).unwrap();
    steady.register_wildcard("CHURN_C*", "*", 0.0).unwrap();
    assert!(steady.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(200)).await;

    const N: usize = 600;
    let pub_task = tokio::spawn(async move {
        for i in 0..N {
            publisher.notify_wait("CHURN_SEQ", i as f64).await.unwrap();
            if i % 10 == 0 {
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
        }
        assert!(publisher.flush(WAIT).await);
        publisher
    });

    // 200 clients in waves of 40: connect, subscribe, publish, check their own mail, leave.
    let port = db.port;
    for wave in 0..5 {
        let mut js = Vec::new();
        for k in 0..40 {
            let i = wave * 40 + k;
            js.push(tokio::spawn(async move {
                let (h, mut rx) = connect(port, &format!("churn{i}")).await;
                h.register("CHURN_SEQ", 0.0).unwrap();
                h.register(&format!("CHURN_C{i}"), 0.0).unwrap();
                h.notify(&format!("CHURN_C{i}"), i as f64).unwrap();
                let mine = format!("CHURN_C{i}");
                assert!(recv_until(&mut rx, |m| m.key.as_ref() == mine.as_bytes()).await);
                h.close(WAIT).await;
            }));
        }
        for j in js {
            timeout(WAIT, j).await.expect("churn client in time").expect("churn client ok");
        }
    }
    let publisher = timeout(WAIT, pub_task).await.expect("publisher in time").expect("publisher");

    // The steady subscriber got every CHURN_SEQ value, in order, and every churn client's post.
    let mut seq = Vec::new();
    let mut churn = std::collections::BTreeSet::new();
    let ok = recv_until(&mut ms, |m| {
        let k = m.key_str();
        if k == "CHURN_SEQ" {
            seq.push(m.dval as usize);
        } else if let Some(i) = k.strip_prefix("CHURN_C") {
            churn.insert(i.to_string());
        }
        seq.len() >= N && churn.len() >= 200
    })
    .await;
    assert!(ok, "got {} of {N} sequence values and {} of 200 churn posts", seq.len(), churn.len());
    assert_eq!(seq, (0..N).collect::<Vec<_>>(), "in order, none lost");
    assert_eq!(steady.stats().connections, 1);
    assert_eq!(steady.stats().inbox_dropped, 0);
    steady.close(WAIT).await;
    publisher.close(WAIT).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_stops_reading_does_not_stall_the_rest() {
    let db = OurDb::start(0).await;
    // 1. A raw socket that handshakes, subscribes and then never reads again.
    let mut raw = tokio::net::TcpStream::connect(("127.0.0.1", db.port)).await.unwrap();
    let mut hello = BANNER.to_vec();
    hello.extend(packet_bytes(&Handshake::packet("deafRaw", 0.0).messages));
    hello.extend(packet_bytes(&[Message::register("deafRaw", "BIG", 0.0, 0.0)]));
    raw.write_all(&hello).await.unwrap();
    // 2. One of our clients whose app never reads its mail (tiny inbox: drop-oldest policy).
    let mut cfg = ClientConfig::new("127.0.0.1", db.port, "lazyApp");
    cfg.inbox_capacity = 16;
    let (lazy, _lazy_mail) = timeout(WAIT, Client::connect(cfg)).await.unwrap().unwrap();
    lazy.register("BIG", 0.0).unwrap();

    let (sub, mut ms) = connect(db.port, "liveSub").await;
    let (publisher, _mp) = connect(db.port, "bigPub").await;
    sub.register("BIG", 0.0).unwrap();
    assert!(sub.flush(WAIT).await && lazy.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(300)).await;

    // ~24 MB of mail for each subscriber: far beyond the deaf socket's buffers and the DB's
    // per-client outbox bound. Published in chunks that the live subscriber acknowledges by
    // receiving them (a flood faster than any reader would make the DB shed even live
    // subscribers, which is its overload policy, not what this test is about).
    const N: usize = 400;
    const CHUNK: usize = 10;
    let payload = vec![0x5au8; 60_000];
    let mut got = Vec::new();
    for c in 0..N / CHUNK {
        for i in c * CHUNK..(c + 1) * CHUNK {
            let mut m = Message::notify_binary("", "BIG", payload.clone(), 0.0);
            m.dval = i as f64;
            publisher.post_notify_wait(m).await.unwrap();
        }
        got.extend(collect(&mut ms, "BIG", CHUNK).await);
    }
    assert_eq!(got, (0..N).map(|i| i as f64).collect::<Vec<_>>(), "live subscriber in order");
    assert_eq!(sub.stats().connections, 1, "the live subscriber was never dropped");
    // The lazy app's client kept reading (and dropping its oldest mail) without stalling anyone.
    assert!(lazy.is_connected());
    assert!(lazy.stats().inbox_dropped > 0, "drop-oldest policy used");
    drop(raw);
    for h in [&sub, &publisher, &lazy] {
        h.close(WAIT).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn db_restart_on_the_same_port_reconnects_and_reregisters() {
    let mut db = OurDb::start(0).await;
    let port = db.port;
    let (sub, mut ms) = connect(port, "reSub").await;
    let (publisher, _mp) = connect(port, "rePub").await;
    sub.register("RE_X", 0.0).unwrap();
    sub.register_wildcard("RE_W*", "*", 0.0).unwrap();
    assert!(sub.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(200)).await;
    publisher.notify("RE_X", -1.0).unwrap();
    assert_eq!(collect(&mut ms, "RE_X", 1).await, vec![-1.0]);

    let mut s_status = sub.status_watch();
    let mut p_status = publisher.status_watch();
    db.stop().await;
    // Both clients notice the loss. (A post written into a socket that is about to die is
    // lost at the TCP level: the protocol has no acknowledgements. So wait for the loss.)
    for st in [&mut s_status, &mut p_status] {
        timeout(WAIT, st.wait_for(|s| !matches!(s, ConnectionStatus::Connected(_))))
            .await
            .expect("loss noticed in time")
            .expect("status");
    }
    // Posted while the DB is down: queued, sent after the reconnect.
    publisher.notify("RE_DURING", 42.0).unwrap();

    let _db2 = OurDb::start(port).await;
    for h in [&sub, &publisher] {
        let info = timeout(WAIT, async {
            loop {
                let i = h.wait_connected().await.expect("reconnects");
                if i.generation >= 2 {
                    return i;
                }
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        })
        .await
        .expect("reconnected in time");
        assert_eq!(info.generation, 2);
    }
    // Subscriptions were re-sent by the client itself; nothing posted afterwards is lost.
    sub.register("RE_DURING", 0.0).unwrap();
    assert_eq!(collect(&mut ms, "RE_DURING", 1).await, vec![42.0]);
    assert!(sub.flush(WAIT).await);
    tokio::time::sleep(Duration::from_millis(200)).await;
    for i in 0..100 {
        publisher.notify("RE_X", i as f64).unwrap();
    }
    publisher.notify("RE_W1", 7.0).unwrap();
    assert_eq!(collect(&mut ms, "RE_X", 100).await, (0..100).map(|i| i as f64).collect::<Vec<_>>());
    assert_eq!(collect(&mut ms, "RE_W1", 1).await, vec![7.0]);
    assert_eq!(sub.stats().connections, 2);
    sub.close(WAIT).await;
    publisher.close(WAIT).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bounded_outbox_drops_oldest_or_waits_while_the_db_is_away() {
    // A free port with nobody listening yet.
    let port = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().port()
    };
    let mut cfg = ClientConfig::new("127.0.0.1", port, "boundedPub");
    cfg.outbox_capacity = 4;
    cfg.reconnect_delay = Duration::from_millis(100);
    let (h, _m) = Client::start(cfg).expect("start");
    assert_eq!(h.status(), ConnectionStatus::Connecting);
    for i in 0..10 {
        h.notify("OB_X", i as f64).unwrap();
    }
    let st = h.stats();
    assert_eq!(st.outbox_dropped, 6, "oldest dropped");
    assert_eq!(st.outbox_len, 4);
    // notify_wait does not drop: it waits for room.
    let h2 = h.clone();
    let waiter = tokio::spawn(async move { h2.notify_wait("OB_X", 10.0).await });
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert!(!waiter.is_finished(), "waits while the outbox is full");
    assert_eq!(h.stats().outbox_dropped, 6);

    let _db = OurDb::start(port).await;
    timeout(WAIT, h.wait_connected()).await.expect("connects").expect("connected");
    timeout(WAIT, waiter).await.expect("room after connecting").unwrap().unwrap();
    assert!(h.flush(WAIT).await);
    // The DB holds the newest value: the survivors were 6..9 and then 10.
    let (s, mut ms) = connect(port, "boundedSub").await;
    s.register("OB_X", 0.0).unwrap();
    assert_eq!(collect(&mut ms, "OB_X", 1).await, vec![10.0]);
    let all = s.server_request("ALL", WAIT).await.unwrap();
    assert!(all.iter().any(|m| m.key.as_ref() == b"OB_X" && m.dval == 10.0));
    h.close(WAIT).await;
    s.close(WAIT).await;
    // After close every call is a clean error.
    assert_eq!(h.notify("OB_X", 1.0), Err(moos_bridge::client::ClientError::Closed));
}
