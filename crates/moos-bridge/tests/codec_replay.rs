//! Replays every capture of `shared/data/moos-wire` through the codec:
//! * every captured message decodes to the fields the capture's comment gives and re-encodes
//!   to identical bytes;
//! * every captured packet decodes and re-encodes identically; malformed packets (edge cases)
//!   are reported as errors, never panics;
//! * each direction's whole TCP stream, fed to [`PacketDecoder`] in odd-sized pieces, frames
//!   into exactly the captured packets (and stops with an error where the capture is malformed).

mod codec_support;

use bytes::BytesMut;
use codec_support::capture::{self, close, Block, Dir, Note, ShownMsg};
use moos_bridge::codec::*;

fn check_msg(ctx: &str, shown: &ShownMsg, bytes: &[u8]) {
    if let Some((declared, parsed)) = shown.lie {
        match decode_message(bytes) {
            Err(CodecError::MessageLengthMismatch { declared: d, parsed: p, .. }) => {
                assert_eq!((d as i64, p as i64), (declared, parsed), "{ctx}");
            }
            Ok(_) => {
                // The block holds the declared 85 bytes; only a strict decoder refuses it.
                panic!("{ctx}: a message whose msg_len lies must be rejected")
            }
            Err(e) => panic!("{ctx}: wrong error {e}"),
        }
        return;
    }
    let m = decode_message(bytes).unwrap_or_else(|e| panic!("{ctx}: {e}"));
    assert_eq!(m.encoded_len() as i64, shown.len, "{ctx}: len");
    assert_eq!(m.id as i64, shown.id, "{ctx}: id");
    assert_eq!(m.kind.as_u8(), shown.kind, "{ctx}: type");
    assert_eq!(m.data_type.as_u8(), shown.dtype, "{ctx}: dtype");
    assert!(shown.src.matches(&m.source), "{ctx}: src {:?}", m.source);
    assert!(shown.aux.matches(&m.source_aux), "{ctx}: aux {:?}", m.source_aux);
    assert!(shown.comm.matches(&m.community), "{ctx}: comm {:?}", m.community);
    assert!(shown.key.matches(&m.key), "{ctx}: key {:?}", m.key);
    assert!(close(shown.time, m.time), "{ctx}: time {} vs {}", shown.time, m.time);
    assert!(close(shown.dval, m.dval), "{ctx}: dval {} vs {}", shown.dval, m.dval);
    assert!(close(shown.dval2, m.dval2), "{ctx}: dval2 {} vs {}", shown.dval2, m.dval2);
    assert!(shown.sval.matches(&m.sval), "{ctx}: sval {:?}", m.sval_str());
    let mut out = BytesMut::new();
    encode_message(&m, &mut out).expect("encodable");
    assert_eq!(out.as_ref(), bytes, "{ctx}: re-encoding differs");
}

/// A captured packet: its bytes, and whether every part of it is well-formed.
struct CapPacket {
    bytes: Vec<u8>,
    clean: bool,
    count: usize,
    declared: usize,
}

fn packets_of(blocks: &[&Block]) -> Vec<CapPacket> {
    let mut out: Vec<CapPacket> = Vec::new();
    for b in blocks {
        match &b.note {
            Note::Banner(_) => {}
            Note::Header { total, .. } => out.push(CapPacket {
                bytes: b.bytes.clone(),
                clean: true,
                count: 0,
                declared: (*total).max(0) as usize,
            }),
            Note::Msg(m) => {
                let p = out.last_mut().expect("message before header");
                p.bytes.extend(&b.bytes);
                p.count += 1;
                if m.lie.is_some() {
                    p.clean = false;
                }
            }
            Note::Malformed(_) => match out.last_mut() {
                Some(p) if p.bytes.len() < p.declared || b.bytes.is_empty() => {
                    p.bytes.extend(&b.bytes);
                    p.clean = false;
                }
                _ => out.push(CapPacket {
                    bytes: b.bytes.clone(),
                    clean: false,
                    count: 0,
                    declared: 0,
                }),
            },
        }
    }
    out
}

#[test]
fn every_capture_decodes_and_reencodes_byte_exact() {
    let mut total_msgs = 0usize;
    let mut total_packets = 0usize;
    let mut total_malformed = 0usize;
    for name in capture::CAPTURES {
        let cap = capture::load(name);
        assert!(!cap.connections.is_empty(), "{name}: no connections");
        for conn in &cap.connections {
            for (bi, b) in conn.blocks.iter().enumerate() {
                let ctx = format!("{name} conn {} block {bi}", conn.number);
                match &b.note {
                    Note::Banner(text) => {
                        assert_eq!(b.bytes.len(), BANNER_LEN, "{ctx}");
                        let arr: [u8; BANNER_LEN] = b.bytes.as_slice().try_into().expect("32");
                        let cstr = b.bytes.split(|&x| x == 0).next().unwrap_or_default();
                        assert_eq!(cstr, text.as_slice(), "{ctx}: banner text");
                        assert_eq!(
                            check_banner(&arr),
                            text.eq_ignore_ascii_case(BANNER_TEXT.as_bytes()),
                            "{ctx}"
                        );
                    }
                    Note::Header { total, count, flag } => {
                        assert_eq!(b.bytes.len(), PACKET_HEADER_LEN, "{ctx}");
                        let i = |o: usize| {
                            i32::from_le_bytes(b.bytes[o..o + 4].try_into().expect("4")) as i64
                        };
                        assert_eq!(
                            (i(0), i(4), b.bytes[8] as i64),
                            (*total, *count, *flag),
                            "{ctx}"
                        );
                    }
                    Note::Msg(m) => {
                        check_msg(&ctx, m, &b.bytes);
                        if m.lie.is_none() {
                            total_msgs += 1;
                        }
                    }
                    Note::Malformed(_) => {}
                }
            }
            for dir in [Dir::ToDb, Dir::ToClient] {
                let blocks: Vec<&Block> = conn.blocks.iter().filter(|b| b.dir == dir).collect();
                let pkts = packets_of(&blocks);
                for (pi, p) in pkts.iter().enumerate() {
                    let ctx = format!("{name} conn {} {dir:?} packet {pi}", conn.number);
                    let res = decode_packet(&p.bytes);
                    if p.clean {
                        let (pkt, used) = res
                            .unwrap_or_else(|e| panic!("{ctx}: {e}"))
                            .unwrap_or_else(|| panic!("{ctx}: incomplete"));
                        assert_eq!(used, p.bytes.len(), "{ctx}");
                        assert_eq!(pkt.messages.len(), p.count, "{ctx}");
                        assert_eq!(
                            pkt.to_bytes().expect("encodable").as_ref(),
                            p.bytes.as_slice(),
                            "{ctx}"
                        );
                        total_packets += 1;
                    } else {
                        // Malformed in the capture: must be an error (or, for a huge declared
                        // length, an error from the size limit), never a packet.
                        assert!(
                            !matches!(res, Ok(Some(_))),
                            "{ctx}: malformed packet accepted: {res:?}"
                        );
                        total_malformed += 1;
                    }
                }
                check_stream(name, conn.number, dir, &blocks, &pkts);
            }
        }
    }
    // The files hold 511 `msg[i]` comments (one is the lying message) and 432 packet headers
    // (5 of them start malformed packets; one more malformed packet has no header). The spec's
    // "495 messages in 415 packets" does not match the files as shipped; we pin what they hold
    // so that a parser silently skipping blocks fails.
    eprintln!("messages {total_msgs}, packets {total_packets}, malformed {total_malformed}");
    assert_eq!(total_msgs, 510, "well-formed message count over all captures");
    assert_eq!(total_packets, 427, "well-formed packet count over all captures");
    assert_eq!(total_malformed, 6, "malformed packet count over all captures");
}

/// Feeds a direction's stream to a [`PacketDecoder`] in pieces of varying size.
fn check_stream(name: &str, conn: usize, dir: Dir, blocks: &[&Block], pkts: &[CapPacket]) {
    let mut stream: Vec<u8> = blocks.iter().flat_map(|b| b.bytes.iter().copied()).collect();
    if matches!(blocks.first().map(|b| &b.note), Some(Note::Banner(_))) {
        stream.drain(..BANNER_LEN);
    }
    let mut dec = PacketDecoder::new();
    // The DB's way: each frame checked whole, its messages read as they are taken.
    let mut lazy = PacketDecoder::new();
    let mut got = Vec::new();
    let mut got_lazy = Vec::new();
    let mut error = None;
    let mut error_lazy = None;
    let mut pos = 0;
    let mut step = 1;
    'feed: while pos < stream.len() {
        let n = step.min(stream.len() - pos);
        dec.extend_from_slice(&stream[pos..pos + n]);
        lazy.extend_from_slice(&stream[pos..pos + n]);
        pos += n;
        step = step % 97 + 13;
        while error_lazy.is_none() {
            match lazy.decode_frame() {
                Ok(Some(f)) => {
                    assert_eq!(f.len(), f.clone().count(), "{name}: exact size");
                    got_lazy.push(Packet::new(f.collect()));
                }
                Ok(None) => break,
                Err(e) => error_lazy = Some(e),
            }
        }
        loop {
            match dec.decode() {
                Ok(Some(p)) => got.push(p),
                Ok(None) => break,
                Err(e) => {
                    error = Some(e);
                    break 'feed;
                }
            }
        }
    }
    let ctx = format!("{name} conn {conn} {dir:?} stream");
    assert_eq!(got_lazy, got, "{ctx}: FrameMessages gives the packets decode gives");
    assert_eq!(error_lazy, error, "{ctx}: FrameMessages refuses what decode refuses");
    let first_bad = pkts.iter().position(|p| !p.clean);
    match first_bad {
        None => {
            assert!(error.is_none(), "{ctx}: {error:?}");
            assert_eq!(got.len(), pkts.len(), "{ctx}: packet count");
            assert_eq!(dec.buffered_len(), 0, "{ctx}: leftover bytes");
            for (g, p) in got.iter().zip(pkts) {
                assert_eq!(g.to_bytes().expect("encodable").as_ref(), p.bytes.as_slice(), "{ctx}");
            }
        }
        Some(i) => {
            assert_eq!(got.len(), i, "{ctx}: packets before the malformed one");
            assert!(error.is_some(), "{ctx}: malformed stream not reported");
        }
    }
}
