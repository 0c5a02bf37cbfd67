//! Decoding, incremental and strict (spec §3-§4).
//!
//! Deliberate deviation from the C++ DB (§3.3, §15): libMOOS skips to the next message by the
//! declared `msg_len`, processes packets whose `num_msgs` exceeds their content, and crashes on
//! negative lengths. We reject all of these as malformed with a [`CodecError`], which lets the
//! DB close just the offending connection instead of guessing.

use bytes::{Bytes, BytesMut};
use nom::number::complete::{le_f64, le_i32, u8 as nom_u8};

use super::{
    CodecError, DataType, FieldProblem, Message, MsgType, Packet, DEFAULT_MAX_PACKET_LEN,
    MESSAGE_FIXED_LEN, PACKET_HEADER_LEN,
};

type NomErr<'a> = nom::error::Error<&'a [u8]>;

/// Reads the fields of one message out of a packet frame held in `frame`.
struct Cursor<'a> {
    frame: &'a Bytes,
    pos: usize,
    end: usize,
    index: usize,
    msg_start: usize,
}

impl<'a> Cursor<'a> {
    fn rest(&self) -> &'a [u8] {
        &self.frame[self.pos..self.end]
    }

    fn err(&self, field: &'static str, problem: FieldProblem) -> CodecError {
        CodecError::Field { index: self.index, offset: self.msg_start, field, problem }
    }

    fn truncated(&self, field: &'static str, needed: usize) -> CodecError {
        self.err(field, FieldProblem::Truncated { needed, available: self.end - self.pos })
    }

    fn i32(&mut self, field: &'static str) -> Result<i32, CodecError> {
        let (rest, v) =
            le_i32::<_, NomErr<'a>>(self.rest()).map_err(|_| self.truncated(field, 4))?;
        self.pos = self.end - rest.len();
        Ok(v)
    }

    fn f64(&mut self, field: &'static str) -> Result<f64, CodecError> {
        let (rest, v) =
            le_f64::<_, NomErr<'a>>(self.rest()).map_err(|_| self.truncated(field, 8))?;
        self.pos = self.end - rest.len();
        Ok(v)
    }

    fn u8(&mut self, field: &'static str) -> Result<u8, CodecError> {
        let (rest, v) =
            nom_u8::<_, NomErr<'a>>(self.rest()).map_err(|_| self.truncated(field, 1))?;
        self.pos = self.end - rest.len();
        Ok(v)
    }

    fn string(&mut self, field: &'static str) -> Result<Bytes, CodecError> {
        let n = self.i32(field)?;
        if n < 0 {
            return Err(self.err(field, FieldProblem::NegativeLength(n)));
        }
        let n = n as usize;
        if self.end - self.pos < n {
            return Err(self.truncated(field, n));
        }
        let s = self.frame.slice(self.pos..self.pos + n);
        self.pos += n;
        Ok(s)
    }
}

/// Parses the message starting at `start` in `frame`, which must not extend beyond `end`.
/// Returns the message and its length.
fn parse_message_at(
    frame: &Bytes,
    start: usize,
    end: usize,
    index: usize,
) -> Result<(Message, usize), CodecError> {
    let mut c = Cursor { frame, pos: start, end, index, msg_start: start };
    let declared = c.i32("msg_len")?;
    if declared < 0 {
        return Err(c.err("msg_len", FieldProblem::NegativeLength(declared)));
    }
    if (declared as usize) < MESSAGE_FIXED_LEN {
        return Err(c.err("msg_len", FieldProblem::BelowMinimum(declared)));
    }
    if declared as usize > end - start {
        return Err(c.err(
            "msg_len",
            FieldProblem::Truncated { needed: declared as usize, available: end - start },
        ));
    }
    // Bound every field by the declared length: a field running past it is malformed.
    c.end = start + declared as usize;
    let id = c.i32("id")?;
    let kind = MsgType::from_u8(c.u8("msg_type")?);
    let data_type = DataType::from_u8(c.u8("data_type")?);
    let source = c.string("source")?;
    let source_aux = c.string("source_aux")?;
    let community = c.string("community")?;
    let key = c.string("key")?;
    let time = c.f64("time")?;
    let dval = c.f64("dval")?;
    let dval2 = c.f64("dval2")?;
    let sval = c.string("sval")?;
    let parsed = c.pos - start;
    if parsed != declared as usize {
        return Err(CodecError::MessageLengthMismatch { index, offset: start, declared, parsed });
    }
    Ok((
        Message {
            kind,
            data_type,
            id,
            source,
            source_aux,
            community,
            key,
            time,
            dval,
            dval2,
            sval,
        },
        parsed,
    ))
}

/// Decodes one whole message (exactly the bytes of one message, as in a capture's data block).
pub fn decode_message(buf: &[u8]) -> Result<Message, CodecError> {
    let frame = Bytes::copy_from_slice(buf);
    let (m, used) = parse_message_at(&frame, 0, frame.len(), 0)?;
    if used != frame.len() {
        return Err(CodecError::TrailingMessageBytes { trailing: frame.len() - used });
    }
    Ok(m)
}

/// Reads the packet length from the first 4 bytes of `buf` and validates it against
/// `max_packet_len`. `Ok(None)` if fewer than 4 bytes are available.
pub fn peek_packet_len(buf: &[u8], max_packet_len: usize) -> Result<Option<usize>, CodecError> {
    let Some(head) = buf.get(..4) else {
        return Ok(None);
    };
    let declared = i32::from_le_bytes([head[0], head[1], head[2], head[3]]);
    if declared < PACKET_HEADER_LEN as i32 {
        return Err(CodecError::PacketTooShort { declared });
    }
    if declared as usize > max_packet_len {
        return Err(CodecError::PacketTooLarge { declared, max: max_packet_len });
    }
    Ok(Some(declared as usize))
}

/// Decodes a complete packet frame (exactly `pkt_len` bytes). String fields of the returned
/// messages share `frame`'s memory (no copies).
pub fn decode_packet_frame(frame: &Bytes) -> Result<Packet, CodecError> {
    let pkt_len = match peek_packet_len(frame, usize::MAX)? {
        Some(l) => l,
        None => return Err(CodecError::FrameLengthMismatch { declared: -1, actual: frame.len() }),
    };
    if pkt_len != frame.len() {
        return Err(CodecError::FrameLengthMismatch {
            declared: pkt_len as i64,
            actual: frame.len(),
        });
    }
    let count = i32::from_le_bytes([frame[4], frame[5], frame[6], frame[7]]);
    if count < 0 {
        return Err(CodecError::NegativeMessageCount { count });
    }
    // frame[8] is the historical compression flag: skipped unread, as libMOOS does.
    let end = frame.len();
    // Never trust `count` for allocation: a message is at least 54 bytes.
    let cap = (count as usize).min((end - PACKET_HEADER_LEN) / MESSAGE_FIXED_LEN);
    let mut messages = Vec::with_capacity(cap);
    let mut pos = PACKET_HEADER_LEN;
    for index in 0..count as usize {
        if pos == end {
            return Err(CodecError::MissingMessages {
                declared: count,
                found: index,
                pkt_len: end,
            });
        }
        let (m, used) = parse_message_at(frame, pos, end, index)?;
        messages.push(m);
        pos += used;
    }
    if pos != end {
        return Err(CodecError::TrailingBytes { trailing: end - pos, count: count as usize });
    }
    Ok(Packet { messages })
}

/// Decodes the first packet of `buf`.
///
/// * `Ok(None)`: `buf` holds only part of a packet; read more bytes and call again.
/// * `Ok(Some((packet, used)))`: a packet of `used` bytes was decoded.
/// * `Err(_)`: the bytes are not a valid packet (the stream cannot be resynchronised).
///
/// Declared lengths above [`DEFAULT_MAX_PACKET_LEN`] are errors. Nothing is allocated from a
/// declared length before the bytes are actually there.
pub fn decode_packet(buf: &[u8]) -> Result<Option<(Packet, usize)>, CodecError> {
    let Some(len) = peek_packet_len(buf, DEFAULT_MAX_PACKET_LEN)? else {
        return Ok(None);
    };
    if buf.len() < len {
        return Ok(None);
    }
    let frame = Bytes::copy_from_slice(&buf[..len]);
    Ok(Some((decode_packet_frame(&frame)?, len)))
}

/// Stateful incremental packet decoder over a [`BytesMut`] buffer.
///
/// Feed it bytes (read straight into [`PacketDecoder::buffer_mut`], or
/// [`PacketDecoder::extend_from_slice`]), then call [`PacketDecoder::decode`] until it returns
/// `Ok(None)`. Decoded messages share the buffer's memory. After an error the stream is out
/// of sync and the decoder keeps returning that error.
#[derive(Debug)]
pub struct PacketDecoder {
    buf: BytesMut,
    max_packet_len: usize,
    failed: Option<CodecError>,
}

impl Default for PacketDecoder {
    fn default() -> Self {
        Self::new()
    }
}

impl PacketDecoder {
    /// A decoder with the [`DEFAULT_MAX_PACKET_LEN`] limit.
    pub fn new() -> Self {
        Self::with_max_packet_len(DEFAULT_MAX_PACKET_LEN)
    }

    /// A decoder rejecting packets that declare more than `max_packet_len` bytes.
    pub fn with_max_packet_len(max_packet_len: usize) -> Self {
        Self { buf: BytesMut::with_capacity(8 * 1024), max_packet_len, failed: None }
    }

    /// The receive buffer, e.g. for `AsyncReadExt::read_buf`.
    pub fn buffer_mut(&mut self) -> &mut BytesMut {
        &mut self.buf
    }

    /// Appends received bytes.
    pub fn extend_from_slice(&mut self, data: &[u8]) {
        self.buf.extend_from_slice(data);
    }

    /// Bytes received but not yet decoded.
    pub fn buffered_len(&self) -> usize {
        self.buf.len()
    }

    /// Gives back a large receive buffer once it holds nothing (after a big packet), so an
    /// idle connection keeps only a small one.
    pub fn shrink_if_idle(&mut self) {
        if self.buf.is_empty() && self.buf.capacity() > 1 << 20 {
            self.buf = BytesMut::with_capacity(8 * 1024);
        }
    }

    /// Decodes the next complete packet, `Ok(None)` if more bytes are needed.
    pub fn decode(&mut self) -> Result<Option<Packet>, CodecError> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        match self.decode_inner() {
            Err(e) => {
                self.failed = Some(e.clone());
                Err(e)
            }
            ok => ok,
        }
    }

    fn decode_inner(&mut self) -> Result<Option<Packet>, CodecError> {
        let Some(len) = peek_packet_len(&self.buf, self.max_packet_len)? else {
            return Ok(None);
        };
        if self.buf.len() < len {
            // Grow towards the announced size only in bounded steps, so a lying length
            // cannot make us reserve memory the peer never sends.
            let want = (len - self.buf.len()).min(64 * 1024);
            self.buf.reserve(want);
            return Ok(None);
        }
        let frame = self.buf.split_to(len).freeze();
        decode_packet_frame(&frame).map(Some)
    }
}
