//! Spec §18 worked examples E1-E12 as unit vectors: encoding gives exactly these bytes and
//! decoding gives back the same message.

use bytes::BytesMut;
use moos_bridge::codec::*;

const T0: f64 = 1700000000.25;

fn hex(s: &str) -> Vec<u8> {
    let s: String = s.split_whitespace().collect();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("test vector is hex"))
        .collect()
}

fn check(msg: Message, want_hex: &str) {
    let want = hex(want_hex);
    let pkt = Packet::single(msg);
    let got = pkt.to_bytes().expect("encodable");
    assert_eq!(got.as_ref(), want.as_slice(), "encoding of {pkt:?}");
    let (back, used) = decode_packet(&want).expect("valid").expect("complete");
    assert_eq!(used, want.len());
    assert_eq!(back, pkt);
}

#[test]
fn e1_banner() {
    assert_eq!(
        BANNER.as_slice(),
        hex("454c4b532043414e27542044414e434520322f382f3130000000000000000000").as_slice()
    );
    assert!(check_banner(&BANNER));
    let mut lower = BANNER;
    lower[..BANNER_TEXT.len()].copy_from_slice(BANNER_TEXT.to_lowercase().as_bytes());
    assert!(check_banner(&lower));
    let mut junk = BANNER;
    junk[30] = b'x';
    assert!(check_banner(&junk));
    let mut wrong = BANNER;
    wrong[0] = b'X';
    assert!(!check_banner(&wrong));
}

#[test]
fn e2_handshake() {
    check(
        Handshake::message("rust_client", T0),
        "5600000001000000004d000000ffffffff69530000000000000000000000000c0000006173796e6368726f6e6f757300001040fc54d941000000000000f0bf000000000000f0bf0b000000727573745f636c69656e74",
    );
    let p = Handshake::packet("rust_client", T0);
    let hs = Handshake::from_packet(&p).expect("has a message");
    assert_eq!(hs.name.as_ref(), b"rust_client");
    assert!(hs.asynchronous);
}

#[test]
fn e3_e4_timing_and_echo() {
    let t = Message::timing(T0 + 1.0);
    check(t.clone(), "4c000000010000000043000000ffffffff54440000000000000000000000000d0000005f6173796e635f74696d696e6700005040fc54d9410000000000000000000000000000f0bf00000000");
    check(t.timing_echo(1700000001.2578125, 0.0), "4c000000010000000043000000ffffffff54440000000000000000000000000d0000005f6173796e635f74696d696e6700005040fc54d94100805040fc54d941000000000000000000000000");
}

#[test]
fn e5_to_e9_client_messages() {
    let mut r = Message::register("rust_client", "NAV_X", 0.0, T0 + 2.0);
    r.id = 0;
    check(r, "4f0000000100000000460000000000000052440b000000727573745f636c69656e740000000000000000050000004e41565f5800009040fc54d9410000000000000000000000000000f0bf00000000");
    let mut n = Message::notify_double("rust_client", "NAV_X", 12.5, T0 + 3.0);
    n.id = 1;
    check(n.clone(), "4f000000010000000046000000010000004e440b000000727573745f636c69656e740000000000000000050000004e41565f580000d040fc54d9410000000000002940000000000000f0bf00000000");
    let mut s = Message::notify_string("rust_client", "NAV_MODE", "hello", T0 + 4.0);
    s.id = 2;
    check(s, "5700000001000000004e000000020000004e530b000000727573745f636c69656e740000000000000000080000004e41565f4d4f444500001041fc54d941000000000000f0bf000000000000f0bf0500000068656c6c6f");
    let mut b = Message::notify_binary("rust_client", "BLOB", vec![0u8, 1, 0xfe, 0xff], T0 + 5.0);
    b.id = 3;
    check(b, "52000000010000000049000000030000004e420b000000727573745f636c69656e74000000000000000004000000424c4f4200005041fc54d941000000000000f0bf000000000000f0bf040000000001feff");
    let mut w =
        Message::wildcard_register("rust_client", &WildcardSpec::new("*", "NAV_*", 0.0), T0 + 6.0);
    w.id = 4;
    check(w, "7d000000010000000074000000040000002a530b000000727573745f636c69656e7400000000000000000b000000727573745f636c69656e7400009041fc54d941000000000000f0bf000000000000f0bf280000004170705061747465726e3d2a2c5661725061747465726e3d4e41565f2a2c496e74657276616c3d30");
    // E10: E6 as mail from a DB of community alpha.
    n.community = bytes::Bytes::from_static(b"alpha");
    check(n, "5400000001000000004b000000010000004e440b000000727573745f636c69656e740000000005000000616c706861050000004e41565f580000d040fc54d9410000000000002940000000000000f0bf00000000");
}

#[test]
fn e11_poison_and_e12_empty_packet() {
    let p = Packet::single(poison_message(duplicate_name_reason(b"capDup"), 1.0));
    assert_eq!(p.encoded_len(), 110);
    match HandshakeReply::from_packet(&p) {
        Some(HandshakeReply::Poison { reason }) => {
            assert_eq!(reason.as_ref(), b"A client of this name (\"capDup\") already exists")
        }
        other => panic!("expected poison, got {other:?}"),
    }
    let empty = Packet::default().to_bytes().expect("encodable");
    assert_eq!(empty.as_ref(), hex("090000000000000000").as_slice());
    let mut buf = BytesMut::new();
    Packet::default().encode(&mut buf).expect("encodable");
    let mut dec = PacketDecoder::new();
    dec.extend_from_slice(&buf);
    assert_eq!(dec.decode(), Ok(Some(Packet::default())));
    assert_eq!(dec.decode(), Ok(None));
}
