//! Per-client bounded outbound queue, drained by that client's writer task.
//!
//! Messages are queued as *segments*; each segment becomes one packet. A timing echo always
//! starts a new segment so that it is the first message of its packet (spec §16.5); mail is
//! appended to the current segment. The writer takes everything queued at once and writes it
//! with a single `write_all`, which batches many messages per packet and per system call.
//! A segment may also be packets already encoded (a `Q ALL` reply, encoded once and shared
//! by every request that asks for the same state).

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard};

use bytes::Bytes;
use tokio::sync::Notify;

use crate::codec::Message;

/// Largest segment we grow by appending mail; bigger batches are split into more packets.
pub(crate) const SEGMENT_SOFT_LIMIT: usize = 256 * 1024;

/// Queued output: one packet of messages, or packets already encoded.
#[derive(Debug)]
pub(crate) enum Segment {
    /// Messages the writer encodes into one packet.
    Messages(Vec<Message>),
    /// Whole packets, encoded (a `Q ALL` reply).
    Encoded(Bytes),
}

impl Segment {
    /// The messages of a [`Segment::Messages`] (none for encoded packets).
    #[cfg(test)]
    pub(crate) fn messages(&self) -> &[Message] {
        match self {
            Segment::Messages(m) => m,
            Segment::Encoded(_) => &[],
        }
    }
}

#[derive(Debug, Default)]
pub(crate) struct OutboxInner {
    pub segments: VecDeque<Segment>,
    /// Size on the wire of the last segment (to split big batches).
    last_segment_bytes: usize,
    /// Bytes queued and not yet taken by the writer.
    pub queued_bytes: usize,
    /// Bytes the writer has taken and not yet written.
    pub in_flight_bytes: usize,
    /// Set when the connection must end; the reason is logged once.
    pub closed: Option<String>,
    /// Peer closed its side: the writer sends what is queued, then ends.
    pub draining: bool,
}

/// The outbound side of one connection.
#[derive(Debug)]
pub(crate) struct Outbox {
    inner: Mutex<OutboxInner>,
    /// Wakes the writer task.
    pub wake: Notify,
    /// Tells the connection's reader task to end (overrun, write error).
    pub kill: Notify,
    limit_bytes: usize,
}

impl Outbox {
    pub(crate) fn new(limit_bytes: usize) -> Self {
        Self {
            inner: Mutex::new(OutboxInner::default()),
            wake: Notify::new(),
            kill: Notify::new(),
            limit_bytes,
        }
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, OutboxInner> {
        // A panic while holding this lock cannot leave the queue in a state worse than
        // "some messages"; keep serving rather than propagate the poison.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Queues `msg`; `new_packet` forces it to start a packet (timing echo, welcome).
    /// Returns false (and closes the outbox) if the client overran its bound.
    pub(crate) fn push(&self, msg: Message, new_packet: bool) -> bool {
        let len = msg.encoded_len();
        let mut g = self.lock();
        if !self.admit(&mut g, len) {
            return false;
        }
        let was_empty = g.queued_bytes == 0;
        g.queued_bytes += len;
        let start_new = new_packet || g.last_segment_bytes + len > SEGMENT_SOFT_LIMIT;
        match g.segments.back_mut() {
            Some(Segment::Messages(last)) if !start_new => {
                last.push(msg);
                g.last_segment_bytes += len;
            }
            _ => {
                g.segments.push_back(Segment::Messages(vec![msg]));
                g.last_segment_bytes = len;
            }
        }
        drop(g);
        if was_empty {
            self.wake.notify_one();
        }
        true
    }

    /// Queues packets already encoded; false (and closed) on overrun, as [`Outbox::push`].
    pub(crate) fn push_encoded(&self, packets: Bytes) -> bool {
        let len = packets.len();
        let mut g = self.lock();
        if !self.admit(&mut g, len) {
            return false;
        }
        let was_empty = g.queued_bytes == 0;
        g.queued_bytes += len;
        g.segments.push_back(Segment::Encoded(packets));
        g.last_segment_bytes = 0;
        drop(g);
        if was_empty {
            self.wake.notify_one();
        }
        true
    }

    /// Whether `len` more bytes fit; on overrun the outbox is closed and emptied.
    fn admit(&self, g: &mut MutexGuard<'_, OutboxInner>, len: usize) -> bool {
        if g.closed.is_some() {
            return false;
        }
        // The bound counts what the writer holds as well; an empty queue (nothing queued,
        // nothing in flight) always admits one message, whatever its size.
        let held = g.queued_bytes + g.in_flight_bytes;
        if held + len > self.limit_bytes && held > 0 {
            let reason = format!(
                "outbound queue overrun: {} bytes queued or in flight, limit {} (client not reading)",
                held + len,
                self.limit_bytes
            );
            g.closed = Some(reason);
            g.segments.clear();
            g.queued_bytes = 0;
            self.kill.notify_one();
            self.wake.notify_one();
            return false;
        }
        true
    }

    /// Ends the connection with `reason` (first reason wins).
    pub(crate) fn close(&self, reason: String) {
        let mut g = self.lock();
        if g.closed.is_none() {
            g.closed = Some(reason);
        }
        drop(g);
        self.kill.notify_one();
        self.wake.notify_one();
    }

    /// Lets the writer flush what is queued and then end (orderly close by the peer: the
    /// C++ DB still answers a heartbeat that arrives together with the FIN).
    pub(crate) fn drain_and_finish(&self) {
        self.lock().draining = true;
        self.wake.notify_one();
    }

    /// The writer has written (or dropped) `bytes` it had taken.
    pub(crate) fn written(&self, bytes: usize) {
        let mut g = self.lock();
        g.in_flight_bytes = g.in_flight_bytes.saturating_sub(bytes);
    }

    /// Takes everything queued. `Err(reason)` once the outbox is closed, or once it is
    /// draining and empty.
    pub(crate) fn take(&self, into: &mut VecDeque<Segment>) -> Result<(), String> {
        let mut g = self.lock();
        if let Some(r) = &g.closed {
            return Err(r.clone());
        }
        if g.draining && g.segments.is_empty() {
            return Err("drained".to_string());
        }
        std::mem::swap(&mut g.segments, into);
        g.in_flight_bytes += g.queued_bytes;
        g.queued_bytes = 0;
        g.last_segment_bytes = 0;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::Message;

    fn big(n: usize) -> Message {
        Message::notify_binary("p", "V", vec![0u8; n], 0.0)
    }

    /// Finding 8: the bound counts what the writer has taken and not yet written, and an
    /// empty queue always admits one message.
    #[test]
    fn issue_18_outbox_limit_bytes_counts_in_flight_and_admits_one() {
        let o = Outbox::new(1 << 20);
        assert!(o.push(big(3 << 20), false), "an empty queue admits one message of any size");
        let mut segs = VecDeque::new();
        o.take(&mut segs).expect("open");
        assert!(!o.push(big(100), false), "bytes in flight count against the bound");
        let o = Outbox::new(1 << 20);
        assert!(o.push(big(600 << 10), false));
        o.take(&mut segs).expect("open");
        o.written(big(600 << 10).encoded_len());
        assert!(o.push(big(600 << 10), false), "written bytes no longer count");
    }
}
