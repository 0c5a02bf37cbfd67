//! What our client puts on the wire equals what libMOOS's MOOSAsyncCommClient put on the wire
//! in the captures (`shared/data/moos-wire/*.hex`, the `>` lines), up to time stamps.
//!
//! For every library-client connection of a capture we replay the same API calls (taken from
//! the captured client→DB messages) on our client, against a recording server, and compare:
//! the 32 banner bytes exactly; the handshake message and every later message byte for byte
//! with `time` zeroed; and that heartbeats are `'T'` messages identical to libMOOS's.

mod client_support;

use std::time::Duration;

use client_support::*;
use moos_bridge::client::{Client, ClientConfig, ClientHandle, Value};
use moos_bridge::codec::{DataType, Message, MsgType, WildcardSpec, BANNER};
use tokio::time::timeout;

use mmocic_tests::moos_wire::LIB_CAPTURES;

/// Perform on `h` the API call that produced the captured message `m`.
async fn replay(h: &ClientHandle, m: &Message) {
    let key = m.key_str().into_owned();
    match m.kind {
        MsgType::Notify => {
            let aux = m.source_aux_str().into_owned();
            match (m.data_type, std::str::from_utf8(&m.sval)) {
                (DataType::Double, _) if aux.is_empty() => h.notify(&key, m.dval).unwrap(),
                (DataType::Double, _) => h.notify_aux(&key, m.dval, &aux).unwrap(),
                (DataType::String, Ok(s)) if aux.is_empty() => h.notify(&key, s).unwrap(),
                (DataType::String, Ok(s)) => h.notify_aux(&key, s, &aux).unwrap(),
                (DataType::Binary, _) if aux.is_empty() => {
                    h.notify(&key, Value::Binary(m.sval.clone())).unwrap()
                }
                _ => h.post_notify(Message { time: h.moos_time(), ..m.clone() }).unwrap(),
            }
        }
        MsgType::Register => h.register(&key, m.dval).unwrap(),
        MsgType::Unregister => h.unregister(&key).unwrap(),
        MsgType::WildcardRegister => {
            let w = WildcardSpec::parse(&m.sval).expect("capture wildcard");
            h.register_wildcard(&w.var_pattern, &w.app_pattern, w.interval).unwrap()
        }
        MsgType::WildcardUnregister => {
            let w = WildcardSpec::parse(&m.sval).expect("capture wildcard");
            h.unregister_wildcard(&w.var_pattern, &w.app_pattern).unwrap()
        }
        MsgType::ServerRequest => {
            // Unknown requests get no reply: a short timeout is expected then.
            let _ = h.server_request(&key, Duration::from_millis(300)).await;
        }
        other => panic!("unexpected client message type {other:?} in capture"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn client_bytes_equal_libmoos_captures() {
    let mut checked_conns = 0;
    let mut checked_msgs = 0;
    let mut checked_heartbeats = 0;
    for cap in LIB_CAPTURES {
        let conns = read_capture(cap);
        assert!(!conns.is_empty(), "{cap}: no connections");
        for conn in conns {
            let (banner, packets) = split_client_stream(&conn.to_db);
            assert_eq!(banner, BANNER, "{cap}: libMOOS banner");
            let hs = &packets[0].messages[0];
            let name = hs.sval_str().into_owned();
            // The scripted DB poisons a duplicate name, as in `duplicate_name`: skip the refused
            // second connection's replay but still check its handshake below.
            let poisoned = conn.to_client.len() > 13 && conn.to_client[13] == b'K';
            let cap_msgs: Vec<Message> =
                packets[1..].iter().flat_map(|p| p.messages.iter().cloned()).collect();

            let db = ScriptedDb::start(0).await;
            let mut cfg = ClientConfig::new("127.0.0.1", db.port(), name.clone());
            cfg.reconnect = false;
            if *cap == "timewarp" {
                cfg.time_warp = 10.0;
            }
            let (h, _mail) = timeout(WAIT, Client::connect(cfg))
                .await
                .expect("connect in time")
                .expect("connect");
            if !poisoned {
                for m in cap_msgs.iter().filter(|m| m.kind != MsgType::Timing) {
                    replay(&h, m).await;
                }
            }
            assert!(h.flush(WAIT).await, "{cap}/{name}: flush");
            // Let at least one heartbeat go out.
            tokio::time::sleep(Duration::from_millis(50)).await;
            h.close(WAIT).await;

            let raw = db
                .raw_streams()
                .into_iter()
                .find(|(n, _)| n.as_ref() == name.as_bytes())
                .map(|(_, r)| r)
                .expect("our connection was recorded");
            let (our_banner, our_packets) = split_client_stream(&raw);
            assert_eq!(our_banner, BANNER, "banner bytes");
            assert_eq!(&raw[..32], &conn.to_db[..32], "{cap}/{name}: banner bytes");
            // Handshake packet: one message, equal up to the time stamp.
            assert_eq!(our_packets[0].messages.len(), 1);
            assert_eq!(
                packet_bytes(&[untimed(&our_packets[0].messages[0])]),
                packet_bytes(&[untimed(hs)]),
                "{cap}/{name}: handshake bytes"
            );
            // The first packet after the welcome starts with a heartbeat, as libMOOS's does.
            let first = &our_packets[1].messages[0];
            assert_eq!(first.kind, MsgType::Timing, "{cap}/{name}: heartbeat first");
            // (A connection refused at once has no heartbeat in the capture.)
            if let Some(cap_t) = cap_msgs.iter().find(|m| m.kind == MsgType::Timing) {
                assert_eq!(
                    packet_bytes(&[untimed(first)]),
                    packet_bytes(&[untimed(cap_t)]),
                    "{cap}/{name}: heartbeat bytes"
                );
                checked_heartbeats += 1;
            }

            if !poisoned {
                let ours: Vec<Message> = our_packets[1..]
                    .iter()
                    .flat_map(|p| p.messages.iter())
                    .filter(|m| m.kind != MsgType::Timing)
                    .map(untimed)
                    .collect();
                let theirs: Vec<Message> =
                    cap_msgs.iter().filter(|m| m.kind != MsgType::Timing).map(untimed).collect();
                assert_eq!(ours.len(), theirs.len(), "{cap}/{name}: message count");
                for (k, (a, b)) in ours.iter().zip(&theirs).enumerate() {
                    assert_eq!(
                        packet_bytes(std::slice::from_ref(a)),
                        packet_bytes(std::slice::from_ref(b)),
                        "{cap}/{name}: message {k} ({:?} {})",
                        b.kind,
                        b.key_str()
                    );
                }
                checked_msgs += theirs.len();
            }
            checked_conns += 1;
        }
    }
    assert!(checked_conns >= 20, "only {checked_conns} connections checked");
    assert!(checked_heartbeats >= 20, "only {checked_heartbeats} heartbeats checked");
    assert!(checked_msgs >= 40, "only {checked_msgs} messages checked");
}
