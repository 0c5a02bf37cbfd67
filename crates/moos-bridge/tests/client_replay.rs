//! Our client fed with what the real C++ MOOSDB sent to libMOOS clients (the `<` lines of the
//! captures): every packet must be understood, timing echoes consumed, and exactly the
//! captured mail delivered, byte for byte; a captured poison must be reported as a refusal.

mod client_support;

use std::time::Duration;

use client_support::*;
use moos_bridge::client::{Client, ClientConfig, ClientError};
use moos_bridge::codec::{Message, MsgType, PacketDecoder};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpListener;
use tokio::time::timeout;

use mmocic_tests::moos_wire::LIB_CAPTURES as CAPTURES;

/// Accept one connection, read banner + handshake, then play `stream` back in small pieces
/// (so packets span reads), then keep the socket open until the client closes it.
async fn play_back(listener: TcpListener, stream: Vec<u8>) {
    let Ok((mut sock, _)) = listener.accept().await else { return };
    let mut banner = [0u8; 32];
    if sock.read_exact(&mut banner).await.is_err() {
        return;
    }
    let mut dec = PacketDecoder::new();
    let mut buf = [0u8; 4096];
    loop {
        if let Ok(Some(_)) = dec.decode() {
            break;
        }
        match sock.read(&mut buf).await {
            Ok(0) | Err(_) => return,
            Ok(n) => dec.extend_from_slice(&buf[..n]),
        }
    }
    for chunk in stream.chunks(1000) {
        if sock.write_all(chunk).await.is_err() {
            return;
        }
    }
    // Drain whatever the client sends until it closes.
    while let Ok(n) = sock.read(&mut buf).await {
        if n == 0 {
            break;
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn client_understands_everything_the_cpp_db_sent() {
    let mut conns_checked = 0;
    let mut mail_checked = 0;
    let mut refusals = 0;
    for cap in CAPTURES {
        for conn in read_capture(cap) {
            let (_, to_db) = split_client_stream(&conn.to_db);
            let name = to_db[0].messages[0].sval_str().into_owned();
            let packets = split_packets(&conn.to_client);
            assert!(!packets.is_empty(), "{cap}: DB sent nothing");
            let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
            let port = listener.local_addr().unwrap().port();
            let server = tokio::spawn(play_back(listener, conn.to_client.clone()));
            let mut cfg = ClientConfig::new("127.0.0.1", port, name.clone());
            cfg.reconnect = false;
            if *cap == "timewarp" {
                cfg.time_warp = 10.0;
            }
            let first = &packets[0].messages[0];
            if first.kind == MsgType::Poison {
                let r = timeout(WAIT, Client::connect(cfg)).await.expect("answer in time");
                match r {
                    Err(ClientError::Refused(reason)) => assert_eq!(reason, first.sval_str()),
                    other => panic!("{cap}/{name}: expected a refusal, got {other:?}"),
                }
                refusals += 1;
                server.abort();
                continue;
            }
            let (h, mut mail) =
                timeout(WAIT, Client::connect(cfg)).await.expect("in time").expect("connect");
            let info = h.wait_connected().await.expect("connected");
            assert_eq!(info.community, first.community_str(), "{cap}/{name}: community");
            assert!(info.db_asynchronous, "{cap}/{name}: the C++ DB says asynchronous");
            let expected: Vec<Message> = packets[1..]
                .iter()
                .flat_map(|p| p.messages.iter())
                .filter(|m| m.kind == MsgType::Notify && m.id != -2)
                .cloned()
                .collect();
            let mut got = Vec::new();
            let ok = timeout(WAIT, async {
                while got.len() < expected.len() {
                    match mail.recv().await {
                        Some(m) => got.push(m),
                        None => return false,
                    }
                }
                true
            })
            .await
            .unwrap_or(false);
            assert!(ok, "{cap}/{name}: {} of {} mail messages", got.len(), expected.len());
            // Nothing else (echoes, replies) turns up as mail.
            tokio::time::sleep(Duration::from_millis(20)).await;
            assert!(mail.is_empty(), "{cap}/{name}: unexpected extra mail");
            for (k, (a, b)) in got.iter().zip(&expected).enumerate() {
                assert_eq!(
                    packet_bytes(std::slice::from_ref(a)),
                    packet_bytes(std::slice::from_ref(b)),
                    "{cap}/{name}: mail {k}"
                );
            }
            mail_checked += expected.len();
            assert_eq!(h.stats().connections, 1, "{cap}/{name}: no reconnect");
            h.close(WAIT).await;
            let _ = timeout(WAIT, server).await;
            conns_checked += 1;
        }
    }
    assert!(conns_checked >= 20, "{conns_checked} connections");
    assert!(mail_checked >= 30, "{mail_checked} mail messages");
    assert_eq!(refusals, 1, "the duplicate_name capture holds one poison");
}
