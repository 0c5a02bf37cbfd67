//! Message, packet, message-type and data-type definitions (spec §3, §5).

use bytes::Bytes;

/// Message type code (`msg_type`, spec §5). Unknown codes are kept in [`MsgType::Other`] so a
/// decoded message always re-encodes to the same bytes; the DB ignores them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MsgType {
    /// `N` MOOS_NOTIFY: publish (client→DB) / mail (DB→client).
    Notify,
    /// `R` MOOS_REGISTER: subscribe; `key` = variable, `dval` = interval s.
    Register,
    /// `U` MOOS_UNREGISTER.
    Unregister,
    /// `*` MOOS_WILDCARD_REGISTER; `sval` = `AppPattern=..,VarPattern=..,Interval=..`.
    WildcardRegister,
    /// `/` MOOS_WILDCARD_UNREGISTER.
    WildcardUnregister,
    /// `Q` MOOS_SERVER_REQUEST; `id` = -2.
    ServerRequest,
    /// `T` MOOS_TIMING: heartbeat and its echo.
    Timing,
    /// `i` MOOS_DATA: used only as the handshake message.
    Data,
    /// `W` MOOS_WELCOME.
    Welcome,
    /// `K` MOOS_POISON: handshake refused, reason in `sval`.
    Poison,
    /// `.` MOOS_NULL_MSG: legacy keep-alive / legacy DB-time carrier.
    Null,
    /// `C` MOOS_COMMAND (ignored by the DB).
    Command,
    /// `A` MOOS_ANONYMOUS (unused).
    Anonymous,
    /// `~` MOOS_NOT_SET.
    NotSet,
    /// `^` MOOS_TERMINATE_CONNECTION (client-internal in libMOOS, never sent).
    TerminateConnection,
    /// Any other byte.
    Other(u8),
}

impl MsgType {
    /// Decodes a type byte; never fails.
    pub fn from_u8(b: u8) -> Self {
        match b {
            b'N' => Self::Notify,
            b'R' => Self::Register,
            b'U' => Self::Unregister,
            b'*' => Self::WildcardRegister,
            b'/' => Self::WildcardUnregister,
            b'Q' => Self::ServerRequest,
            b'T' => Self::Timing,
            b'i' => Self::Data,
            b'W' => Self::Welcome,
            b'K' => Self::Poison,
            b'.' => Self::Null,
            b'C' => Self::Command,
            b'A' => Self::Anonymous,
            b'~' => Self::NotSet,
            b'^' => Self::TerminateConnection,
            other => Self::Other(other),
        }
    }

    /// The wire byte.
    pub fn as_u8(self) -> u8 {
        match self {
            Self::Notify => b'N',
            Self::Register => b'R',
            Self::Unregister => b'U',
            Self::WildcardRegister => b'*',
            Self::WildcardUnregister => b'/',
            Self::ServerRequest => b'Q',
            Self::Timing => b'T',
            Self::Data => b'i',
            Self::Welcome => b'W',
            Self::Poison => b'K',
            Self::Null => b'.',
            Self::Command => b'C',
            Self::Anonymous => b'A',
            Self::NotSet => b'~',
            Self::TerminateConnection => b'^',
            Self::Other(b) => b,
        }
    }
}

/// Data type code (`data_type`, spec §3/§5). Unknown codes are kept in [`DataType::Other`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DataType {
    /// `D`: value in `dval`.
    Double,
    /// `S`: text in `sval`.
    String,
    /// `B`: raw bytes in `sval` (a different type from `S` for the DB's type lock).
    Binary,
    /// `~`: not set (server-request replies for never-written variables).
    NotSet,
    /// Any other byte.
    Other(u8),
}

impl DataType {
    /// Decodes a data-type byte; never fails.
    pub fn from_u8(b: u8) -> Self {
        match b {
            b'D' => Self::Double,
            b'S' => Self::String,
            b'B' => Self::Binary,
            b'~' => Self::NotSet,
            other => Self::Other(other),
        }
    }

    /// The wire byte.
    pub fn as_u8(self) -> u8 {
        match self {
            Self::Double => b'D',
            Self::String => b'S',
            Self::Binary => b'B',
            Self::NotSet => b'~',
            Self::Other(b) => b,
        }
    }
}

/// One MOOS message (`CMOOSMsg`), all wire fields (spec §3).
///
/// String fields hold raw bytes: MOOS does not define an encoding and passes `00`/`ff` through
/// (§2). Use the `*_str` helpers for text. [`Default`] gives libMOOS's freshly constructed
/// message (§3.1): id -1, time -1, dval -1, dval2 -1, strings empty, `'D'`, `'.'`.
///
/// Equality compares the doubles **bitwise** (so `-0.0 != 0.0` and a NaN equals the same NaN),
/// which is what "re-encodes to the same bytes" means.
#[derive(Debug, Clone)]
pub struct Message {
    /// `msg_type`.
    pub kind: MsgType,
    /// `data_type`.
    pub data_type: DataType,
    /// `id` (§3.2): poster's counter from 0, -1 for handshake/timing/DB-made, -2 for `Q`.
    pub id: i32,
    /// `source`: name of the posting client (trusted by the DB as identity, §8.1).
    pub source: Bytes,
    /// `source_aux`: free text of the poster.
    pub source_aux: Bytes,
    /// `community`: originating community (the DB fills it when empty).
    pub community: Bytes,
    /// `key`: variable name (client name for `*` and `/`, request name for `Q`).
    pub key: Bytes,
    /// `time`: MOOS time stamp, seconds.
    pub time: f64,
    /// `dval`: double value or control value (interval, skew, DB time).
    pub dval: f64,
    /// `dval2`: second double (write spacing in timing echoes, frequency in `Q ALL` replies).
    pub dval2: f64,
    /// `sval`: string or binary payload.
    pub sval: Bytes,
}

impl Default for Message {
    fn default() -> Self {
        Self {
            kind: MsgType::Null,
            data_type: DataType::Double,
            id: -1,
            source: Bytes::new(),
            source_aux: Bytes::new(),
            community: Bytes::new(),
            key: Bytes::new(),
            time: -1.0,
            dval: -1.0,
            dval2: -1.0,
            sval: Bytes::new(),
        }
    }
}

impl PartialEq for Message {
    fn eq(&self, o: &Self) -> bool {
        self.kind == o.kind
            && self.data_type == o.data_type
            && self.id == o.id
            && self.source == o.source
            && self.source_aux == o.source_aux
            && self.community == o.community
            && self.key == o.key
            && self.time.to_bits() == o.time.to_bits()
            && self.dval.to_bits() == o.dval.to_bits()
            && self.dval2.to_bits() == o.dval2.to_bits()
            && self.sval == o.sval
    }
}

fn b(s: impl AsRef<[u8]>) -> Bytes {
    Bytes::copy_from_slice(s.as_ref())
}

impl Message {
    /// Double notification (§3.1, §8): `'N'`, `'D'`, value in `dval`, `sval` empty.
    pub fn notify_double(
        source: impl AsRef<[u8]>,
        key: impl AsRef<[u8]>,
        value: f64,
        time: f64,
    ) -> Self {
        Self {
            kind: MsgType::Notify,
            data_type: DataType::Double,
            source: b(source),
            key: b(key),
            time,
            dval: value,
            ..Self::default()
        }
    }

    /// String notification: `'N'`, `'S'`, `dval` -1, text in `sval`.
    pub fn notify_string(
        source: impl AsRef<[u8]>,
        key: impl AsRef<[u8]>,
        value: impl AsRef<[u8]>,
        time: f64,
    ) -> Self {
        Self {
            kind: MsgType::Notify,
            data_type: DataType::String,
            source: b(source),
            key: b(key),
            time,
            sval: b(value),
            ..Self::default()
        }
    }

    /// Binary notification: `'N'`, `'B'`, `dval` -1, bytes in `sval`.
    pub fn notify_binary(
        source: impl AsRef<[u8]>,
        key: impl AsRef<[u8]>,
        value: impl Into<Bytes>,
        time: f64,
    ) -> Self {
        Self {
            kind: MsgType::Notify,
            data_type: DataType::Binary,
            source: b(source),
            key: b(key),
            time,
            sval: value.into(),
            ..Self::default()
        }
    }

    /// Register (§7.1): `'R'`, `'D'`, `dval` = minimum interval in seconds.
    pub fn register(
        source: impl AsRef<[u8]>,
        key: impl AsRef<[u8]>,
        interval: f64,
        time: f64,
    ) -> Self {
        Self {
            kind: MsgType::Register,
            data_type: DataType::Double,
            source: b(source),
            key: b(key),
            time,
            dval: interval,
            ..Self::default()
        }
    }

    /// Unregister (§7.4): `'U'`, `'D'`, `dval` 0.
    pub fn unregister(source: impl AsRef<[u8]>, key: impl AsRef<[u8]>, time: f64) -> Self {
        Self {
            kind: MsgType::Unregister,
            data_type: DataType::Double,
            source: b(source),
            key: b(key),
            time,
            dval: 0.0,
            ..Self::default()
        }
    }

    /// Wildcard register (§7.3): `'*'`, `'S'`, `source` = `key` = client name, `sval` from `spec`.
    pub fn wildcard_register(source: impl AsRef<[u8]>, spec: &WildcardSpec, time: f64) -> Self {
        let name = b(source);
        Self {
            kind: MsgType::WildcardRegister,
            data_type: DataType::String,
            source: name.clone(),
            key: name,
            time,
            sval: Bytes::from(spec.to_sval()),
            ..Self::default()
        }
    }

    /// Wildcard unregister (§7.4): like [`Message::wildcard_register`] with `'/'`.
    pub fn wildcard_unregister(source: impl AsRef<[u8]>, spec: &WildcardSpec, time: f64) -> Self {
        Self { kind: MsgType::WildcardUnregister, ..Self::wildcard_register(source, spec, time) }
    }

    /// Server request (§11): `'Q'`, `'S'`, id -2, `key` = request (`ALL`, `VAR_SUMMARY`, ...).
    pub fn server_request(source: impl AsRef<[u8]>, request: impl AsRef<[u8]>, time: f64) -> Self {
        Self {
            kind: MsgType::ServerRequest,
            data_type: DataType::String,
            id: -2,
            source: b(source),
            key: b(request),
            time,
            ..Self::default()
        }
    }

    /// Client heartbeat (§6.6): `'T'`, `'D'`, key `_async_timing`, `dval` 0, `dval2` -1.
    /// `time` is the client's local MOOS time without skew.
    pub fn timing(time: f64) -> Self {
        Self {
            kind: MsgType::Timing,
            data_type: DataType::Double,
            key: Bytes::from_static(b"_async_timing"),
            time,
            dval: 0.0,
            ..Self::default()
        }
    }

    /// The DB's echo of a timing message (§6.6): same message, `dval` = DB time,
    /// `dval2` = requested write spacing in seconds.
    pub fn timing_echo(&self, db_time: f64, write_spacing: f64) -> Self {
        Self { dval: db_time, dval2: write_spacing, ..self.clone() }
    }

    /// Legacy null message (§13) carrying the DB's local time in `dval`.
    pub fn null_with_time(db_time: f64) -> Self {
        Self { dval: db_time, ..Self::default() }
    }

    /// Size of this message on the wire (`msg_len`): `54 + sum of string lengths`.
    pub fn encoded_len(&self) -> usize {
        super::MESSAGE_FIXED_LEN
            + self.source.len()
            + self.source_aux.len()
            + self.community.len()
            + self.key.len()
            + self.sval.len()
    }

    /// The same message with its five strings copied into one allocation of their own.
    ///
    /// Decoded messages share the received packet's memory; anything kept longer than the
    /// packet (stored values, queued mail) must be owned, or a tiny kept field pins the whole
    /// packet it came in.
    pub fn into_owned(self) -> Self {
        let parts = [&self.source, &self.source_aux, &self.community, &self.key, &self.sval];
        let total: usize = parts.iter().map(|p| p.len()).sum();
        let mut buf = Vec::with_capacity(total);
        for p in parts {
            buf.extend_from_slice(p);
        }
        let all = Bytes::from(buf);
        let mut at = 0usize;
        let mut next = |n: usize| {
            let s = all.slice(at..at + n);
            at += n;
            s
        };
        let source = next(self.source.len());
        let source_aux = next(self.source_aux.len());
        let community = next(self.community.len());
        let key = next(self.key.len());
        let sval = next(self.sval.len());
        Self { source, source_aux, community, key, sval, ..self }
    }

    /// `key` as text (lossy for non-UTF-8 bytes).
    pub fn key_str(&self) -> std::borrow::Cow<'_, str> {
        String::from_utf8_lossy(&self.key)
    }

    /// `source` as text (lossy).
    pub fn source_str(&self) -> std::borrow::Cow<'_, str> {
        String::from_utf8_lossy(&self.source)
    }

    /// `sval` as text (lossy).
    pub fn sval_str(&self) -> std::borrow::Cow<'_, str> {
        String::from_utf8_lossy(&self.sval)
    }

    /// `community` as text (lossy).
    pub fn community_str(&self) -> std::borrow::Cow<'_, str> {
        String::from_utf8_lossy(&self.community)
    }

    /// `source_aux` as text (lossy).
    pub fn source_aux_str(&self) -> std::borrow::Cow<'_, str> {
        String::from_utf8_lossy(&self.source_aux)
    }
}

use super::WildcardSpec;

/// One packet (`CMOOSCommPkt`, spec §4): messages in order. The `compressed` flag is always
/// written as 0 and ignored when read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Packet {
    /// The messages, in wire order.
    pub messages: Vec<Message>,
}

impl Packet {
    /// A packet of the given messages.
    pub fn new(messages: Vec<Message>) -> Self {
        Self { messages }
    }

    /// A packet of one message.
    pub fn single(message: Message) -> Self {
        Self { messages: vec![message] }
    }

    /// Size on the wire (`pkt_len`): 9 + sum of message lengths.
    pub fn encoded_len(&self) -> usize {
        super::PACKET_HEADER_LEN + self.messages.iter().map(Message::encoded_len).sum::<usize>()
    }

    /// Appends this packet's exact wire bytes to `buf`.
    pub fn encode(&self, buf: &mut bytes::BytesMut) -> Result<(), super::EncodeError> {
        super::encode_packet(&self.messages, buf)
    }

    /// This packet's exact wire bytes.
    pub fn to_bytes(&self) -> Result<Bytes, super::EncodeError> {
        let mut buf = bytes::BytesMut::with_capacity(self.encoded_len());
        self.encode(&mut buf)?;
        Ok(buf.freeze())
    }
}
