//! Property tests of the codec: round trips for every message and packet kind, whole and one
//! byte at a time; truncation, absurd/negative lengths and random garbage give `Ok(None)` or a
//! typed error, never a panic.

use bytes::{Bytes, BytesMut};
use moos_bridge::codec::*;
use proptest::prelude::*;

fn kind() -> impl Strategy<Value = MsgType> {
    prop_oneof![
        Just(MsgType::Notify),
        Just(MsgType::Register),
        Just(MsgType::Unregister),
        Just(MsgType::WildcardRegister),
        Just(MsgType::WildcardUnregister),
        Just(MsgType::ServerRequest),
        Just(MsgType::Timing),
        Just(MsgType::Data),
        Just(MsgType::Welcome),
        Just(MsgType::Poison),
        Just(MsgType::Null),
        Just(MsgType::Command),
        Just(MsgType::Anonymous),
        Just(MsgType::NotSet),
        Just(MsgType::TerminateConnection),
        any::<u8>().prop_map(MsgType::from_u8),
    ]
}

fn dtype() -> impl Strategy<Value = DataType> {
    prop_oneof![
        Just(DataType::Double),
        Just(DataType::String),
        Just(DataType::Binary),
        Just(DataType::NotSet),
        any::<u8>().prop_map(DataType::from_u8),
    ]
}

fn bytes_field(max: usize) -> impl Strategy<Value = Bytes> {
    proptest::collection::vec(any::<u8>(), 0..max).prop_map(Bytes::from)
}

fn double() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        Just(-1.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(1e300),
        (1.7e9f64..1.8e10),
    ]
}

prop_compose! {
    fn message()(kind in kind(), data_type in dtype(), id in any::<i32>(),
                 source in bytes_field(20), source_aux in bytes_field(12), community in bytes_field(8),
                 key in bytes_field(24), time in double(), dval in double(), dval2 in double(),
                 sval in bytes_field(300)) -> Message {
        Message { kind, data_type, id, source, source_aux, community, key, time, dval, dval2, sval }
    }
}

fn packet() -> impl Strategy<Value = Packet> {
    proptest::collection::vec(message(), 0..6).prop_map(Packet::new)
}

/// Kinds the API builds: each constructor's output survives the round trip.
fn constructed() -> impl Strategy<Value = Message> {
    (0u8..12, "[A-Za-z_]{0,12}", "[ -~]{0,40}", double()).prop_map(|(which, key, text, x)| {
        let spec = WildcardSpec::new("*", key.clone() + "*", x.abs().min(1e6));
        match which {
            0 => Message::notify_double("me", &key, x, 1.0),
            1 => Message::notify_string("me", &key, &text, 1.0),
            2 => Message::notify_binary("me", &key, Bytes::from(text.into_bytes()), 1.0),
            3 => Message::register("me", &key, x, 1.0),
            4 => Message::unregister("me", &key, 1.0),
            5 => Message::wildcard_register("me", &spec, 1.0),
            6 => Message::wildcard_unregister("me", &spec, 1.0),
            7 => Message::server_request("me", &key, 1.0),
            8 => Message::timing(x),
            9 => Message::timing(x).timing_echo(x + 1.0, 0.25),
            10 => Handshake::message(&key, x),
            _ => poison_message(&text, x),
        }
    })
}

proptest! {
    #[test]
    fn message_round_trip(m in prop_oneof![message(), constructed()]) {
        let mut buf = BytesMut::new();
        encode_message(&m, &mut buf).expect("encodable");
        prop_assert_eq!(buf.len(), m.encoded_len());
        let back = decode_message(&buf).expect("decodes");
        prop_assert_eq!(&back, &m);
        let mut again = BytesMut::new();
        encode_message(&back, &mut again).expect("encodable");
        prop_assert_eq!(again, buf);
    }

    #[test]
    fn packet_round_trip_whole_and_bytewise(pkts in proptest::collection::vec(packet(), 1..4)) {
        let mut stream = BytesMut::new();
        for p in &pkts {
            p.encode(&mut stream).expect("encodable");
        }
        // whole, one after the other
        let mut off = 0;
        for p in &pkts {
            let (got, used) = decode_packet(&stream[off..]).expect("valid").expect("complete");
            prop_assert_eq!(&got, p);
            prop_assert_eq!(used, p.encoded_len());
            off += used;
        }
        prop_assert_eq!(off, stream.len());
        // one byte at a time
        let mut dec = PacketDecoder::new();
        let mut out = Vec::new();
        for b in stream.iter() {
            dec.extend_from_slice(&[*b]);
            while let Some(p) = dec.decode().expect("valid") {
                out.push(p);
            }
        }
        prop_assert_eq!(&out, &pkts);
        prop_assert_eq!(dec.buffered_len(), 0);
    }

    #[test]
    fn every_truncation_needs_more_bytes(p in packet()) {
        let bytes = p.to_bytes().expect("encodable");
        for cut in 0..bytes.len() {
            prop_assert_eq!(decode_packet(&bytes[..cut]), Ok(None), "cut at {}", cut);
        }
    }

    #[test]
    fn random_bytes_never_panic(junk in proptest::collection::vec(any::<u8>(), 0..400)) {
        let _ = decode_packet(&junk);
        let _ = decode_message(&junk);
        let mut dec = PacketDecoder::new();
        dec.extend_from_slice(&junk);
        for _ in 0..4 {
            if !matches!(dec.decode(), Ok(Some(_))) {
                break;
            }
        }
    }

    /// Corrupting any 4-byte window of a valid packet with an absurd or negative value gives
    /// a typed error or "need more", never a panic or a huge allocation.
    #[test]
    fn corrupted_lengths_are_rejected(p in packet(), pos in any::<proptest::sample::Index>(),
                                      v in prop_oneof![Just(-1i32), Just(i32::MIN), Just(i32::MAX),
                                                       Just(0x7ffffff0), any::<i32>()]) {
        let mut bytes = p.to_bytes().expect("encodable").to_vec();
        if bytes.len() >= 4 {
            let at = pos.index(bytes.len() - 3);
            bytes[at..at + 4].copy_from_slice(&v.to_le_bytes());
            if let Ok(Some((q, used))) = decode_packet(&bytes) {
                    // only possible if the corruption hit a payload byte range (or the
                    // compression flag, which is skipped on reading and written as 0)
                    let mut re = q.to_bytes().expect("encodable").to_vec();
                    re[8] = bytes[8];
                    prop_assert_eq!(&re[..], &bytes[..used]);
            }
        }
    }
}

#[test]
fn negative_and_absurd_lengths_are_typed_errors() {
    assert_eq!(
        decode_packet(&[0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0, 0]),
        Err(CodecError::PacketTooShort { declared: -1 })
    );
    assert!(matches!(
        decode_packet(&[0xf0, 0xff, 0xff, 0x7f, 1, 0, 0, 0, 0]),
        Err(CodecError::PacketTooLarge { .. })
    ));
    let mut small = PacketDecoder::with_max_packet_len(1000);
    small.extend_from_slice(&2000i32.to_le_bytes());
    assert!(matches!(
        small.decode(),
        Err(CodecError::PacketTooLarge { declared: 2000, max: 1000 })
    ));
    assert!(small.decode().is_err(), "the decoder stays failed");
    // negative string length inside a message
    let mut b = BytesMut::new();
    Packet::single(Message::notify_string("n", "K", "abc", 0.0)).encode(&mut b).expect("enc");
    b[9 + 10..9 + 14].copy_from_slice(&(-5i32).to_le_bytes());
    match decode_packet(&b) {
        Err(CodecError::Field {
            field: "source",
            problem: FieldProblem::NegativeLength(-5),
            index: 0,
            ..
        }) => {}
        other => panic!("unexpected {other:?}"),
    }
    // num_msgs negative
    assert_eq!(
        decode_packet(&[9, 0, 0, 0, 0xff, 0xff, 0xff, 0xff, 0]),
        Err(CodecError::NegativeMessageCount { count: -1 })
    );
    // the error text names where and why
    let e = decode_packet(&b).expect_err("malformed");
    let text = e.to_string();
    assert!(text.contains("source") && text.contains("negative"), "{text}");
}
