//! Bad input and bad peers end only the offending connection; everybody else keeps being
//! served (spec §15, where the C++ DB crashes, hangs or blocks).

mod db_support;

use std::time::Duration;

use bytes::{BufMut, BytesMut};
use db_support::{now, Db, Raw};
use moos_bridge::codec::*;
use moos_bridge::db::DbConfig;
use proptest::prelude::*;
use tokio::io::AsyncWriteExt;

/// A healthy pair: the subscriber must still get the publisher's value.
async fn still_serves(db: &Db, tag: &str) {
    let mut s = Raw::connect(db.addr, &format!("sub_{tag}")).await;
    let mut p = Raw::connect(db.addr, &format!("pub_{tag}")).await;
    let key = format!("ALIVE_{tag}");
    s.register(&key, 0.0).await;
    s.heartbeat().await;
    s.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    p.notify_d(&key, 42.0).await;
    assert_eq!(s.wait_mail(&key).await.dval, 42.0, "{tag}: DB stopped serving");
}

fn header(len: i32, count: i32) -> BytesMut {
    let mut b = BytesMut::new();
    b.put_i32_le(len);
    b.put_i32_le(count);
    b.put_u8(0);
    b
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_packets_close_only_that_connection() {
    let db = Db::start(Db::alpha()).await;
    // A bystander connected the whole time must keep working.
    let mut by = Raw::connect(db.addr, "bystander").await;
    by.register("BY", 0.0).await;
    let mut cases: Vec<(&str, Vec<u8>)> = Vec::new();
    // negative packet length (crashes the C++ DB)
    cases.push(("neg_len", vec![0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0, 0]));
    // packet length 0x7ffffff0 (C++ DB allocates 2 GiB and waits forever)
    cases.push(("huge_len", header(0x7ffffff0, 1).to_vec()));
    // garbage header: negative count
    cases.push(("garbage", vec![16, 0, 0, 0, 0xde, 0xad, 0xbe, 0xef, 0xde, 1, 2, 3, 4, 5, 6, 7]));
    // negative string length (terminates the C++ DB)
    {
        let m = Message::notify_string("nstr", "NSTR_X", "abc", now());
        let mut body = BytesMut::new();
        encode_message(&m, &mut body).expect("encode");
        body[10..14].copy_from_slice(&(-5i32).to_le_bytes());
        let mut p = header(9 + body.len() as i32, 1);
        p.extend_from_slice(&body);
        cases.push(("neg_strlen", p.to_vec()));
    }
    // msg_len larger than the message's fields
    {
        let m = Message::notify_double("mlie", "MLIE_A", 1.0, now());
        let mut body = BytesMut::new();
        encode_message(&m, &mut body).expect("encode");
        let l = body.len() as i32 + 20;
        body[0..4].copy_from_slice(&l.to_le_bytes());
        body.extend_from_slice(&[0u8; 20]);
        let mut p = header(9 + body.len() as i32, 1);
        p.extend_from_slice(&body);
        cases.push(("msglen_lie", p.to_vec()));
    }
    // num_msgs claiming more than present
    {
        let m = Message::notify_double("lie", "LIE_X", 7.0, now());
        let mut body = BytesMut::new();
        encode_message(&m, &mut body).expect("encode");
        let mut p = header(9 + body.len() as i32, 5);
        p.extend_from_slice(&body);
        cases.push(("count_lie", p.to_vec()));
    }
    for (tag, bytes) in cases {
        let mut bad = Raw::connect(db.addr, tag).await;
        bad.write(&bytes).await;
        assert!(
            bad.closed_within(Duration::from_secs(3)).await,
            "{tag}: offending connection not closed"
        );
        still_serves(&db, tag).await;
        by.heartbeat().await;
        by.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    }
    // nothing the bad clients sent was applied
    by.send(vec![Message::server_request("bystander", "VAR_SUMMARY", now())]).await;
    let s = by.wait_for("summary", |m| m.id == -2).await;
    assert!(!s.sval_str().contains("NSTR_X") && !s.sval_str().contains("MLIE_A"));
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn zero_message_packet_is_legal() {
    let db = Db::start(Db::alpha()).await;
    let mut c = Raw::connect(db.addr, "zero").await;
    c.write(&header(9, 0)).await;
    c.heartbeat().await;
    c.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn silent_and_banner_only_connections_block_nobody() {
    let cfg = DbConfig { handshake_timeout: Duration::from_millis(800), ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut silent = Raw::connect_raw(db.addr, "silent").await;
    let mut banner_only = Raw::connect_raw(db.addr, "bo").await;
    banner_only.write(&BANNER).await;
    // others connect and work at once (the C++ DB would block them)
    let t0 = tokio::time::Instant::now();
    still_serves(&db, "after_silent").await;
    assert!(t0.elapsed() < Duration::from_millis(700), "handshake was delayed");
    assert!(silent.closed_within(Duration::from_secs(3)).await, "silent not closed");
    assert!(banner_only.closed_within(Duration::from_secs(3)).await, "banner-only not closed");
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn banner_variants() {
    let db = Db::start(Db::alpha()).await;
    // wrong banner: closed without reply
    let mut bad = Raw::connect_raw(db.addr, "bad1").await;
    let mut b = [0u8; 32];
    b[..21].copy_from_slice(b"ELKS CAN DANCE 1/1/99");
    bad.write(&b).await;
    let mut hs = BytesMut::new();
    Handshake::packet("bad1", now()).encode(&mut hs).expect("encode");
    bad.write(&hs).await;
    assert!(bad.recv_within(Duration::from_secs(3)).await.expect("closed in time").is_none());
    // lower case and junk after NUL: accepted
    for (name, banner) in [
        ("lower1", {
            let mut x = [0u8; 32];
            x[..23].copy_from_slice(BANNER_TEXT.to_lowercase().as_bytes());
            x
        }),
        ("junk1", {
            let mut x = BANNER;
            x[28..].copy_from_slice(b"junk");
            x
        }),
    ] {
        let mut c = Raw::connect_raw(db.addr, name).await;
        let mut buf = BytesMut::from(&banner[..]);
        Handshake::packet(name, now()).encode(&mut buf).expect("encode");
        c.write(&buf).await;
        let p = c.recv().await.expect("welcome");
        assert_eq!(p.messages[0].kind, MsgType::Welcome, "{name}");
    }
    // split banner: accepted by us (deviation: the C++ DB rejects it)
    let mut c = Raw::connect_raw(db.addr, "split1").await;
    c.write(&BANNER[..10]).await;
    c.stream.flush().await.expect("flush");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut buf = BytesMut::from(&BANNER[10..]);
    Handshake::packet("split1", now()).encode(&mut buf).expect("encode");
    c.write(&buf).await;
    let p = c.recv().await.expect("welcome");
    assert_eq!(p.messages[0].kind, MsgType::Welcome);
    db.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_reader_is_disconnected_others_keep_receiving() {
    let cfg = DbConfig { outbox_limit_bytes: 2 * 1024 * 1024, ..Db::alpha() };
    let db = Db::start(cfg).await;
    let mut slow = Raw::connect(db.addr, "slow").await;
    slow.register("FLOOD", 0.0).await;
    let mut fast = Raw::connect(db.addr, "fast").await;
    fast.register("FLOOD", 0.0).await;
    fast.heartbeat().await;
    fast.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    slow.heartbeat().await;
    slow.wait_for("echo", |m| m.kind == MsgType::Timing).await;
    // The fast reader drains continuously in its own task.
    let (count_tx, mut count_rx) = tokio::sync::watch::channel(0usize);
    let reader = tokio::spawn(async move {
        let mut received = 0usize;
        while received < 10_000 {
            match fast.recv_within(Duration::from_secs(10)).await {
                Some(Some(pk)) => {
                    received += pk.messages.len();
                    let _ = count_tx.send(received);
                }
                other => return Err(format!("fast reader stalled after {received}: {other:?}")),
            }
        }
        Ok(received)
    });
    let mut p = Raw::connect(db.addr, "flooder").await;
    // The slow client never reads; ~40 MB of mail must get it dropped, not buffered.
    let payload = bytes::Bytes::from(vec![0x55u8; 4000]);
    for round in 0..100 {
        let msgs: Vec<Message> = (0..100)
            .map(|i| {
                Message::notify_binary(
                    "flooder",
                    "FLOOD",
                    payload.clone(),
                    (round * 100 + i) as f64,
                )
            })
            .collect();
        p.send(msgs).await;
        // Pace the flood to what the healthy reader consumes (a producer faster than a
        // reader would overrun that reader too, by design).
        let want = round * 100;
        tokio::time::timeout(Duration::from_secs(10), count_rx.wait_for(|n| *n >= want))
            .await
            .expect("fast reader keeps up")
            .expect("reader alive");
    }
    let received = tokio::time::timeout(Duration::from_secs(30), reader)
        .await
        .expect("fast reader finishes in time")
        .expect("reader task")
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(received, 10_000, "fast reader got every message");
    assert!(slow.closed_within(Duration::from_secs(10)).await, "slow reader was not disconnected");
    db.stop().await;
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]
    /// Random bytes after a valid handshake: never a panic; the DB keeps serving others.
    #[test]
    fn random_bytes_against_live_db(junk in proptest::collection::vec(any::<u8>(), 0..600)) {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .expect("runtime");
        rt.block_on(async {
            let db = Db::start(Db::alpha()).await;
            let mut bad = Raw::connect(db.addr, "rnd").await;
            bad.write(&junk).await;
            // raw junk before any banner, too
            let mut pre = Raw::connect_raw(db.addr, "pre").await;
            let _ = pre.stream.write_all(&junk).await;
            still_serves(&db, "rnd").await;
            drop(bad);
            drop(pre);
            db.stop().await;
        });
    }
}
