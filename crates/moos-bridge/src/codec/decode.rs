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
    frame: &'a [u8],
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

    /// A length-prefixed string: its byte range in the frame.
    fn string(&mut self, field: &'static str) -> Result<std::ops::Range<usize>, CodecError> {
        let n = self.i32(field)?;
        if n < 0 {
            return Err(self.err(field, FieldProblem::NegativeLength(n)));
        }
        let n = n as usize;
        if self.end - self.pos < n {
            return Err(self.truncated(field, n));
        }
        let r = self.pos..self.pos + n;
        self.pos += n;
        Ok(r)
    }
}

/// One message's fields as read from a frame: scalars, and the byte ranges of its strings
/// (source, source_aux, community, key, sval), before anything is sliced or allocated.
struct Scanned {
    kind: MsgType,
    data_type: DataType,
    id: i32,
    strings: [std::ops::Range<usize>; 5],
    time: f64,
    dval: f64,
    dval2: f64,
    len: usize,
}

impl Scanned {
    /// The message, its strings sharing `frame`'s memory.
    fn message(self, frame: &Bytes) -> Message {
        let [source, source_aux, community, key, sval] = self.strings;
        Message {
            kind: self.kind,
            data_type: self.data_type,
            id: self.id,
            source: frame.slice(source),
            source_aux: frame.slice(source_aux),
            community: frame.slice(community),
            key: frame.slice(key),
            time: self.time,
            dval: self.dval,
            dval2: self.dval2,
            sval: frame.slice(sval),
        }
    }
}

/// Reads the message starting at `start` in `frame`, which must not extend beyond `end`.
fn scan_message_at(
    frame: &[u8],
    start: usize,
    end: usize,
    index: usize,
) -> Result<Scanned, CodecError> {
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
    Ok(Scanned {
        kind,
        data_type,
        id,
        strings: [source, source_aux, community, key, sval],
        time,
        dval,
        dval2,
        len: parsed,
    })
}

/// Parses the message starting at `start` in `frame`, which must not extend beyond `end`.
/// Returns the message and its length.
fn parse_message_at(
    frame: &Bytes,
    start: usize,
    end: usize,
    index: usize,
) -> Result<(Message, usize), CodecError> {
    let s = scan_message_at(frame, start, end, index)?;
    let len = s.len;
    Ok((s.message(frame), len))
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

/// Checks a frame's header: its length and message count. Returns the count.
fn frame_header(frame: &[u8]) -> Result<usize, CodecError> {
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
    Ok(count as usize)
}

/// Walks the `count` messages of a frame whose header is checked, handing each to `each`.
fn walk_frame(frame: &[u8], count: usize, mut each: impl FnMut(Scanned)) -> Result<(), CodecError> {
    let end = frame.len();
    let mut pos = PACKET_HEADER_LEN;
    for index in 0..count {
        if pos == end {
            return Err(CodecError::MissingMessages {
                declared: count as i32,
                found: index,
                pkt_len: end,
            });
        }
        let s = scan_message_at(frame, pos, end, index)?;
        pos += s.len;
        each(s);
    }
    if pos != end {
        return Err(CodecError::TrailingBytes { trailing: end - pos, count });
    }
    Ok(())
}

/// Decodes a complete packet frame (exactly `pkt_len` bytes). String fields of the returned
/// messages share `frame`'s memory (no copies).
pub fn decode_packet_frame(frame: &Bytes) -> Result<Packet, CodecError> {
    let count = frame_header(frame)?;
    // Never trust `count` for allocation: a message is at least 54 bytes.
    let cap = count.min((frame.len() - PACKET_HEADER_LEN) / MESSAGE_FIXED_LEN);
    let mut messages = Vec::with_capacity(cap);
    walk_frame(frame, count, |s| messages.push(s.message(frame)))?;
    Ok(Packet { messages })
}

/// A validated packet frame whose messages are read one at a time as they are taken, so
/// that a big packet is never held as a whole list of messages (issue 18, finding 6).
///
/// The frame is checked whole when it is made ([`FrameMessages::new`], the same checks and
/// errors as [`decode_packet_frame`]), so a malformed packet is refused before any of its
/// messages is seen.
#[derive(Debug, Clone)]
pub struct FrameMessages {
    frame: Bytes,
    pos: usize,
    index: usize,
    remaining: usize,
}

impl FrameMessages {
    /// Checks `frame` (exactly `pkt_len` bytes) whole; its messages then come from the
    /// iterator, their strings sharing `frame`'s memory.
    pub fn new(frame: Bytes) -> Result<Self, CodecError> {
        let count = frame_header(&frame)?;
        walk_frame(&frame, count, |_| ())?;
        Ok(Self { frame, pos: PACKET_HEADER_LEN, index: 0, remaining: count })
    }

    /// Size of the frame, bytes.
    pub fn frame_len(&self) -> usize {
        self.frame.len()
    }
}

impl Iterator for FrameMessages {
    type Item = Message;

    fn next(&mut self) -> Option<Message> {
        if self.remaining == 0 {
            return None;
        }
        // The frame was checked whole, so this cannot fail; if it did, the rest is dropped.
        match parse_message_at(&self.frame, self.pos, self.frame.len(), self.index) {
            Ok((m, used)) => {
                self.pos += used;
                self.index += 1;
                self.remaining -= 1;
                Some(m)
            }
            Err(_) => {
                self.remaining = 0;
                None
            }
        }
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        (self.remaining, Some(self.remaining))
    }
}

impl ExactSizeIterator for FrameMessages {}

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
    /// Size of the last frame taken out.
    last_frame_len: usize,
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
        Self {
            buf: BytesMut::with_capacity(8 * 1024),
            max_packet_len,
            failed: None,
            last_frame_len: 0,
        }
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

    /// Gives back a large receive buffer once it holds nothing and the last packet was not
    /// a big one, so an idle connection keeps only a small buffer while a run of big packets
    /// reuses one (its pages are not mapped, faulted in and unmapped again for each).
    pub fn shrink_if_idle(&mut self) {
        if self.buf.is_empty() && self.buf.capacity() > 1 << 20 && self.last_frame_len < 1 << 20 {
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

    /// Like [`PacketDecoder::decode`], but the next complete packet comes as a checked
    /// frame whose messages are read as they are taken ([`FrameMessages`]).
    pub fn decode_frame(&mut self) -> Result<Option<FrameMessages>, CodecError> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        match self.next_frame().and_then(|f| f.map(FrameMessages::new).transpose()) {
            Err(e) => {
                self.failed = Some(e.clone());
                Err(e)
            }
            ok => ok,
        }
    }

    fn decode_inner(&mut self) -> Result<Option<Packet>, CodecError> {
        match self.next_frame()? {
            Some(frame) => decode_packet_frame(&frame).map(Some),
            None => Ok(None),
        }
    }

    /// The next complete frame, taken out of the buffer.
    fn next_frame(&mut self) -> Result<Option<Bytes>, CodecError> {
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
        self.last_frame_len = len;
        Ok(Some(self.buf.split_to(len).freeze()))
    }
}
