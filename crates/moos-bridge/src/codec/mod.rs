//! Sans-IO codec for the MOOS V10 wire protocol (core-moos 10.5, spec `moos-wire.md` §2-§6).
//!
//! Everything here is pure byte manipulation: no sockets, no clocks. The async client and our
//! MOOSDB feed bytes in and take bytes out.
//!
//! * [`Message`] is one `CMOOSMsg` (§3) with every wire field. String fields are [`Bytes`]
//!   because MOOS strings are arbitrary bytes (§2); decoding slices them out of the received
//!   packet without copying.
//! * [`Packet`] is one `CMOOSCommPkt` (§4): a list of messages.
//! * [`encode_packet`] / [`Packet::encode`] write libMOOS's exact bytes.
//! * [`decode_packet`] and [`PacketDecoder`] decode incrementally and tell "need more bytes"
//!   (`Ok(None)`) apart from "malformed" (`Err(CodecError)`).
//! * [`handshake`] holds the banner, the handshake packet, welcome and poison (§6).

mod decode;
mod encode;
pub mod handshake;
mod types;
mod wildcard;

pub use decode::{
    decode_message, decode_packet, decode_packet_frame, peek_packet_len, FrameMessages,
    PacketDecoder,
};
pub use encode::{encode_message, encode_packet, EncodeError};
pub use handshake::{
    check_banner, duplicate_name_reason, poison_message, Handshake, HandshakeReply, Welcome,
    ASYNCHRONOUS, BANNER, BANNER_LEN, BANNER_TEXT,
};
pub use types::{DataType, Message, MsgType, Packet};
pub use wildcard::{format_interval, WildcardSpec};

/// Size of a packet header: `pkt_len` (i32), `num_msgs` (i32), `compressed` flag (u8) (§4).
pub const PACKET_HEADER_LEN: usize = 9;

/// Size of a message with all five strings empty: `54 + sum of string lengths` (§3).
pub const MESSAGE_FIXED_LEN: usize = 54;

/// Default largest packet the decoders accept. libMOOS has no limit at all (§4); 64 MiB is
/// the generous bound spec §16.14 suggests. Larger declared lengths are a [`CodecError`].
pub const DEFAULT_MAX_PACKET_LEN: usize = 64 * 1024 * 1024;

/// Why a stretch of bytes is not a valid MOOS packet or message.
///
/// Offsets are counted from the first byte of the packet (its `pkt_len` field).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CodecError {
    /// `pkt_len` below the 9-byte header size (this includes negative lengths, which crash
    /// the C++ DB, §15).
    #[error("packet header: declared packet length {declared} is smaller than the 9-byte header")]
    PacketTooShort {
        /// The `pkt_len` read.
        declared: i32,
    },
    /// `pkt_len` above the decoder's limit.
    #[error("packet header: declared packet length {declared} exceeds the limit of {max} bytes")]
    PacketTooLarge {
        /// The `pkt_len` read.
        declared: i32,
        /// The decoder's limit in bytes.
        max: usize,
    },
    /// `num_msgs` negative.
    #[error("packet header: negative message count {count}")]
    NegativeMessageCount {
        /// The `num_msgs` read.
        count: i32,
    },
    /// The packet's bytes ended before all `num_msgs` messages were read.
    #[error("packet declares {declared} messages but its {pkt_len} bytes end after {found}")]
    MissingMessages {
        /// The `num_msgs` read.
        declared: i32,
        /// Messages read before the bytes ended.
        found: usize,
        /// The packet's length in bytes.
        pkt_len: usize,
    },
    /// A frame handed to [`decode_packet_frame`] whose size differs from its `pkt_len`.
    #[error("packet frame of {actual} bytes but its header declares {declared}")]
    FrameLengthMismatch {
        /// The `pkt_len` read.
        declared: i64,
        /// The frame's size in bytes.
        actual: usize,
    },
    /// Bytes left inside the packet after the declared messages.
    #[error("packet has {trailing} unparsed bytes after its {count} declared messages")]
    TrailingBytes {
        /// Bytes left over.
        trailing: usize,
        /// The `num_msgs` read.
        count: usize,
    },
    /// A message field could not be read.
    #[error("message {index} (packet offset {offset}): field `{field}`: {problem}")]
    Field {
        /// The message's index in the packet, from 0.
        index: usize,
        /// The message's offset in the packet.
        offset: usize,
        /// The field's name in the wire layout.
        field: &'static str,
        /// What is wrong with it.
        problem: FieldProblem,
    },
    /// A message's declared `msg_len` differs from the size of its fields (§3.3).
    #[error(
        "message {index} (packet offset {offset}): declared length {declared} but its fields occupy {parsed} bytes"
    )]
    MessageLengthMismatch {
        /// The message's index in the packet, from 0.
        index: usize,
        /// The message's offset in the packet.
        offset: usize,
        /// The `msg_len` read.
        declared: i32,
        /// The bytes its fields occupy.
        parsed: usize,
    },
    /// A message was decoded on its own from a buffer that holds more than it.
    #[error("message: {trailing} bytes follow the message in the buffer")]
    TrailingMessageBytes {
        /// Bytes after the message.
        trailing: usize,
    },
}

/// What is wrong with one field of a message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FieldProblem {
    /// Fewer bytes left in the packet than the field needs.
    #[error("needs {needed} bytes but only {available} remain in the packet")]
    Truncated {
        /// Bytes the field needs.
        needed: usize,
        /// Bytes left in the packet.
        available: usize,
    },
    /// A string or message length below zero (§15: kills the C++ DB).
    #[error("negative length {0}")]
    NegativeLength(i32),
    /// A message length below the 54-byte minimum.
    #[error("length {0} is below the 54-byte minimum of a message")]
    BelowMinimum(i32),
}
