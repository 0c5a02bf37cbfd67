//! Connection set-up (spec §6): banner, handshake packet, welcome, poison.

use bytes::Bytes;

use super::{DataType, Message, MsgType, Packet};

/// The protocol banner text (§6.1).
pub const BANNER_TEXT: &str = "ELKS CAN'T DANCE 2/8/10";

/// Length of the banner on the wire: the text padded with `00` to 32 bytes.
pub const BANNER_LEN: usize = 32;

/// The exact 32 banner bytes a client sends first (§6.1, example E1).
pub const BANNER: [u8; BANNER_LEN] = {
    let mut b = [0u8; BANNER_LEN];
    let t = BANNER_TEXT.as_bytes();
    let mut i = 0;
    while i < t.len() {
        b[i] = t[i];
        i += 1;
    }
    b
};

/// The DB's banner check (§6.1): the 32 bytes are read as a C string (up to the first `00`)
/// and compared case-insensitively with [`BANNER_TEXT`].
pub fn check_banner(received: &[u8; BANNER_LEN]) -> bool {
    let end = received.iter().position(|&b| b == 0).unwrap_or(BANNER_LEN);
    received[..end].eq_ignore_ascii_case(BANNER_TEXT.as_bytes())
}

/// Key of the handshake message of a V10 client.
pub const ASYNCHRONOUS: &str = "asynchronous";

/// The client's handshake (§6.2): the first message of the first packet after the banner.
#[derive(Debug, Clone, PartialEq)]
pub struct Handshake {
    /// The client's MOOS name (`sval`).
    pub name: Bytes,
    /// `key` equals `asynchronous` (case-insensitive): a V10 client.
    pub asynchronous: bool,
    /// The client's MOOS time when sending.
    pub time: f64,
}

impl Handshake {
    /// The handshake message libMOOS's async client sends (example E2).
    pub fn message(name: impl AsRef<[u8]>, time: f64) -> Message {
        Message {
            kind: MsgType::Data,
            data_type: DataType::String,
            key: Bytes::from_static(ASYNCHRONOUS.as_bytes()),
            time,
            sval: Bytes::copy_from_slice(name.as_ref()),
            ..Message::default()
        }
    }

    /// The handshake packet (one message).
    pub fn packet(name: impl AsRef<[u8]>, time: f64) -> Packet {
        Packet::single(Self::message(name, time))
    }

    /// Reads a handshake the way the DB does: only the first message counts, its type is not
    /// checked. `None` if the packet holds no message (the DB then sends a poison).
    pub fn from_packet(p: &Packet) -> Option<Self> {
        let m = p.messages.first()?;
        Some(Self {
            name: m.sval.clone(),
            asynchronous: m.key.eq_ignore_ascii_case(ASYNCHRONOUS.as_bytes()),
            time: m.time,
        })
    }
}

/// The DB's welcome (§6.4).
#[derive(Debug, Clone, PartialEq)]
pub struct Welcome {
    /// Host name from `source_aux` = `hostname=<host>` (empty if absent).
    pub hostname: Bytes,
    /// The DB's community.
    pub community: Bytes,
    /// DB MOOS time at sending.
    pub time: f64,
    /// Crude clock skew (DB time − handshake time), seconds.
    pub skew: f64,
    /// `sval` equals `asynchronous` (case-insensitive): the DB's timing `dval2` is to be obeyed.
    pub asynchronous: bool,
}

impl Welcome {
    /// The welcome message exactly as the C++ DB builds it (§6.4).
    pub fn message(&self) -> Message {
        let mut aux = Vec::with_capacity(9 + self.hostname.len());
        aux.extend_from_slice(b"hostname=");
        aux.extend_from_slice(&self.hostname);
        Message {
            kind: MsgType::Welcome,
            data_type: DataType::Double,
            source_aux: Bytes::from(aux),
            community: self.community.clone(),
            time: self.time,
            dval: self.skew,
            sval: if self.asynchronous {
                Bytes::from_static(ASYNCHRONOUS.as_bytes())
            } else {
                Bytes::new()
            },
            ..Message::default()
        }
    }

    /// Reads a welcome message the way the C++ client does.
    pub fn from_message(m: &Message) -> Self {
        let hostname = m
            .source_aux
            .strip_prefix(b"hostname=")
            .map(|h| m.source_aux.slice_ref(h))
            .unwrap_or_default();
        Self {
            hostname,
            community: m.community.clone(),
            time: m.time,
            skew: m.dval,
            asynchronous: m.sval.eq_ignore_ascii_case(ASYNCHRONOUS.as_bytes()),
        }
    }
}

/// A poison message (§6.5): `'K'`, `'S'`, reason in `sval`.
pub fn poison_message(reason: impl AsRef<[u8]>, time: f64) -> Message {
    Message {
        kind: MsgType::Poison,
        data_type: DataType::String,
        time,
        sval: Bytes::copy_from_slice(reason.as_ref()),
        ..Message::default()
    }
}

/// The poison reason the C++ DB gives for a duplicate name (capture `duplicate_name`).
pub fn duplicate_name_reason(name: &[u8]) -> Vec<u8> {
    let mut r = b"A client of this name (\"".to_vec();
    r.extend_from_slice(name);
    r.extend_from_slice(b"\") already exists");
    r
}

/// What the DB answered to a handshake.
#[derive(Debug, Clone, PartialEq)]
pub enum HandshakeReply {
    /// Accepted.
    Welcome(Welcome),
    /// Refused (`'K'`); the DB closes the connection.
    Poison {
        /// The reason text.
        reason: Bytes,
    },
}

impl HandshakeReply {
    /// Interprets the DB's first packet like the C++ client: `'K'` first → refused, anything
    /// else is taken as the welcome. `None` if the packet is empty.
    pub fn from_packet(p: &Packet) -> Option<Self> {
        let m = p.messages.first()?;
        Some(if m.kind == MsgType::Poison {
            Self::Poison { reason: m.sval.clone() }
        } else {
            Self::Welcome(Welcome::from_message(m))
        })
    }
}
