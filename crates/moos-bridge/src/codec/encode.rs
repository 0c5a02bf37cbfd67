//! Encoding: libMOOS's exact bytes (spec §2-§4).

use bytes::{BufMut, BytesMut};

use super::{Message, PACKET_HEADER_LEN};

/// Why a message or packet cannot be put on the wire.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EncodeError {
    /// The wire length fields are `i32`: a message or packet above `i32::MAX` bytes has no
    /// representation.
    #[error("{what} of {len} bytes does not fit the i32 length field of the MOOS wire format")]
    TooLarge {
        /// `message` or `packet`.
        what: &'static str,
        /// Its length in bytes.
        len: usize,
    },
}

fn len_i32(what: &'static str, len: usize) -> Result<i32, EncodeError> {
    i32::try_from(len).map_err(|_| EncodeError::TooLarge { what, len })
}

fn put_str(buf: &mut BytesMut, s: &[u8]) {
    // Lengths were checked by the caller: every string is shorter than its message.
    buf.put_i32_le(s.len() as i32);
    buf.put_slice(s);
}

/// Appends one message (§3) to `buf`.
pub fn encode_message(msg: &Message, buf: &mut BytesMut) -> Result<(), EncodeError> {
    let len = len_i32("message", msg.encoded_len())?;
    buf.reserve(len as usize);
    buf.put_i32_le(len);
    buf.put_i32_le(msg.id);
    buf.put_u8(msg.kind.as_u8());
    buf.put_u8(msg.data_type.as_u8());
    put_str(buf, &msg.source);
    put_str(buf, &msg.source_aux);
    put_str(buf, &msg.community);
    put_str(buf, &msg.key);
    buf.put_f64_le(msg.time);
    buf.put_f64_le(msg.dval);
    buf.put_f64_le(msg.dval2);
    put_str(buf, &msg.sval);
    Ok(())
}

/// Appends one packet (§4) holding `messages` (any iterator of message references, so a
/// sender can batch queued messages without building a [`super::Packet`]).
///
/// On error nothing is appended.
pub fn encode_packet<'a, I>(messages: I, buf: &mut BytesMut) -> Result<(), EncodeError>
where
    I: IntoIterator<Item = &'a Message>,
    I::IntoIter: Clone,
{
    let iter = messages.into_iter();
    let mut total = PACKET_HEADER_LEN;
    let mut count = 0usize;
    for m in iter.clone() {
        total = total.saturating_add(m.encoded_len());
        count += 1;
    }
    let total_i32 = len_i32("packet", total)?;
    let count_i32 = len_i32("message count", count)?;
    buf.reserve(total);
    buf.put_i32_le(total_i32);
    buf.put_i32_le(count_i32);
    buf.put_u8(0);
    for m in iter {
        // Cannot fail: each message is smaller than the packet, which fits an i32.
        encode_message(m, buf)?;
    }
    Ok(())
}
