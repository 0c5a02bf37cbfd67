//! One client connection: handshake, reader loop, writer task.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::sync::Arc;

use bytes::BytesMut;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::tcp::{OwnedReadHalf, OwnedWriteHalf};
use tokio::net::TcpStream;
use tracing::{debug, info, warn};

use super::core::{clip, Admission};
use super::outbox::{Outbox, Segment};
use super::Shared;
use crate::codec::{
    check_banner, encode_packet, poison_message, CodecError, Handshake, Message, Packet,
    PacketDecoder, BANNER_LEN,
};

/// Why a handshake failed (logged; the connection is then closed).
#[derive(Debug, thiserror::Error)]
enum HandshakeError {
    #[error("peer closed or failed before completing the banner: {0}")]
    BannerIo(std::io::Error),
    #[error("wrong protocol banner {0:?}")]
    BadBanner(String),
    #[error("malformed handshake packet: {0}")]
    Codec(#[from] CodecError),
    #[error("peer closed or failed before the handshake packet: {0}")]
    PacketIo(std::io::Error),
    #[error("peer closed before the handshake packet")]
    Eof,
}

async fn read_handshake(
    rd: &mut OwnedReadHalf,
    dec: &mut PacketDecoder,
) -> Result<Packet, HandshakeError> {
    let mut banner = [0u8; BANNER_LEN];
    // Deviation (spec §6.1): the C++ DB takes the banner from a single recv and so rejects a
    // banner split across TCP segments; we read all 32 bytes, however they arrive.
    rd.read_exact(&mut banner).await.map_err(HandshakeError::BannerIo)?;
    if !check_banner(&banner) {
        let end = banner.iter().position(|&b| b == 0).unwrap_or(BANNER_LEN);
        return Err(HandshakeError::BadBanner(
            String::from_utf8_lossy(&banner[..end]).into_owned(),
        ));
    }
    loop {
        if let Some(p) = dec.decode()? {
            return Ok(p);
        }
        let n = rd.read_buf(dec.buffer_mut()).await.map_err(HandshakeError::PacketIo)?;
        if n == 0 {
            return Err(HandshakeError::Eof);
        }
    }
}

/// Serves one accepted connection to its end.
pub(crate) async fn serve(shared: Arc<Shared>, stream: TcpStream, peer: SocketAddr, id: u64) {
    let _ = stream.set_nodelay(true);
    let (mut rd, mut wr) = stream.into_split();
    let mut dec = PacketDecoder::with_max_packet_len(shared.cfg.max_packet_len);
    // Per-connection timeout: unlike the C++ DB (whose accept thread blocks on a silent
    // socket, capture `edge_silent`), a slow or silent handshake delays nobody else.
    let hs_packet = match tokio::time::timeout(
        shared.cfg.handshake_timeout,
        read_handshake(&mut rd, &mut dec),
    )
    .await
    {
        Ok(Ok(p)) => p,
        Ok(Err(e)) => {
            info!(%peer, conn = id, reason = %e, "handshake failed, closing connection");
            return;
        }
        Err(_) => {
            info!(%peer, conn = id, timeout = ?shared.cfg.handshake_timeout, "handshake timed out, closing connection");
            return;
        }
    };
    let outbox = Arc::new(Outbox::new(shared.cfg.outbox_limit_bytes));
    let admission = match Handshake::from_packet(&hs_packet) {
        Some(hs) => shared.core().admit(id, &hs, outbox.clone()),
        None => {
            let now = shared.core().now();
            let reason = "handshake packet contains no message";
            Admission::Poison(Packet::single(poison_message(reason, now)), reason.to_string())
        }
    };
    let name = match admission {
        Admission::Welcome { name } => name,
        Admission::Poison(p, reason) => {
            info!(%peer, conn = id, %reason, "handshake refused (poison sent)");
            let mut buf = BytesMut::new();
            if p.encode(&mut buf).is_ok() {
                let _ = tokio::time::timeout(shared.cfg.handshake_timeout, async {
                    let _ = wr.write_all(&buf).await;
                    let _ = wr.shutdown().await;
                })
                .await;
            }
            return;
        }
    };
    let writer = tokio::spawn(write_loop(wr, outbox.clone()));
    let (reason, orderly) = read_loop(&shared, &mut rd, &mut dec, &name, &outbox).await;
    if orderly {
        // Flush replies to the last packets (bounded wait), then close.
        outbox.drain_and_finish();
        let mut writer = writer;
        if tokio::time::timeout(std::time::Duration::from_secs(1), &mut writer).await.is_err() {
            writer.abort();
        }
    } else {
        // Stop the writer first (it may be blocked on a peer that does not read).
        outbox.close(reason.clone());
        writer.abort();
        let _ = writer.await;
    }
    shared.core().remove(id, &name, &reason);
    debug!(%peer, conn = id, "connection task ended");
}

/// Longest stretch the DB lock is held for one client's packet before other clients get a
/// turn (the rest of the packet is processed after a yield).
const SLICE_BUDGET: std::time::Duration = std::time::Duration::from_millis(2);

async fn read_loop(
    shared: &Shared,
    rd: &mut OwnedReadHalf,
    dec: &mut PacketDecoder,
    name: &bytes::Bytes,
    outbox: &Outbox,
) -> (String, bool) {
    let mut stop = shared.shutdown.clone();
    // When the bytes of a packet not yet complete began to arrive.
    let mut frame_started: Option<tokio::time::Instant> = None;
    // When this task last gave the other clients a turn.
    let mut turn = std::time::Instant::now();
    loop {
        // Decode everything already buffered (bytes that came with the handshake included).
        loop {
            // A client with many packets buffered does not keep the (one-thread) DB to
            // itself: after a slice, the others get a turn.
            if turn.elapsed() >= SLICE_BUDGET {
                tokio::task::yield_now().await;
                turn = std::time::Instant::now();
            }
            // The packet is checked whole, then its messages are read one at a time as they
            // are processed (a big packet is never a whole list of messages in memory).
            match dec.decode_frame() {
                Ok(Some(mut msgs)) => {
                    frame_started = None;
                    if !shared.core().begin_packet(name) {
                        break;
                    }
                    let mut first = true;
                    while shared.core().handle_some(name, &mut msgs, &mut first, SLICE_BUDGET) {
                        tokio::task::yield_now().await;
                        turn = std::time::Instant::now();
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    let reason = format!("malformed packet: {e}");
                    warn!(client = %clip(name), %reason, "closing connection");
                    return (reason, false);
                }
            }
        }
        dec.shrink_if_idle();
        let now = tokio::time::Instant::now();
        // Deviation: a packet that has begun must be whole within FrameTimeout; the idle
        // timer alone (restarted by every byte) would keep a dribbling client forever.
        let (wait, partial) = if dec.buffered_len() > 0 {
            let started = *frame_started.get_or_insert(now);
            let deadline = started + shared.cfg.frame_timeout;
            (deadline.saturating_duration_since(now).min(shared.cfg.client_timeout), true)
        } else {
            (shared.cfg.client_timeout, false)
        };
        tokio::select! {
            r = tokio::time::timeout(wait, rd.read_buf(dec.buffer_mut())) => match r {
                Ok(Ok(0)) => return ("peer closed the connection".to_string(), true),
                Ok(Ok(_)) => {}
                Ok(Err(e)) => return (format!("read error: {e}"), false),
                Err(_) => {
                    let reason = if partial && frame_started.is_some_and(|t| t.elapsed() >= shared.cfg.frame_timeout) {
                        format!("packet not complete within {:?} (FrameTimeout)", shared.cfg.frame_timeout)
                    } else {
                        format!("silent for more than {:?}", shared.cfg.client_timeout)
                    };
                    info!(client = %clip(name), %reason, "dropping client");
                    return (reason, false);
                }
            },
            _ = outbox.kill.notified() => {
                let reason = outbox.lock().closed.clone().unwrap_or_else(|| "closed".to_string());
                warn!(client = %clip(name), reason = %clip(reason.as_bytes()), "disconnecting client");
                return (reason, false);
            }
            _ = stop.changed() => return ("DB shutting down".to_string(), false),
        }
    }
}

async fn write_loop(mut wr: OwnedWriteHalf, outbox: Arc<Outbox>) {
    let mut segments: VecDeque<Segment> = VecDeque::new();
    let mut buf = BytesMut::with_capacity(16 * 1024);
    loop {
        outbox.wake.notified().await;
        // Deviation (README): the C++ DB sends one packet per incoming packet and subscriber.
        // Coalesce (issue 12, target 4): let every task that is ready now run first, and the
        // runtime look for more input once, before taking the queue. The readers of packets
        // that arrived together (publishers ticking at the same rate) then queue their mail
        // here before this one write, so a subscriber gets one packet and one `send` for
        // several publishers' messages instead of one each. This costs one scheduler round
        // of latency, never a timer.
        tokio::task::yield_now().await;
        loop {
            if let Err(reason) = outbox.take(&mut segments) {
                debug!(%reason, "writer ends");
                let _ = wr.shutdown().await;
                return;
            }
            if segments.is_empty() {
                break;
            }
            let mut taken = 0usize;
            // Bytes written since the last turn given to the other clients.
            let mut since_turn = 0usize;
            for seg in segments.drain(..) {
                match seg {
                    Segment::Messages(seg) => {
                        taken += seg.iter().map(Message::encoded_len).sum::<usize>();
                        if let Err(e) = encode_packet(&seg, &mut buf) {
                            outbox.close(format!("cannot encode outgoing packet: {e}"));
                            return;
                        }
                    }
                    Segment::Encoded(packets) if buf.len() + packets.len() <= 64 * 1024 => {
                        taken += packets.len();
                        buf.extend_from_slice(&packets);
                    }
                    Segment::Encoded(packets) => {
                        // Written as it is (shared with other askers), after what precedes it.
                        taken += packets.len();
                        for part in [&buf[..], &packets[..]] {
                            if let Err(e) = wr.write_all(part).await {
                                outbox.close(format!("write error: {e}"));
                                return;
                            }
                        }
                        since_turn += buf.len() + packets.len();
                        buf.clear();
                    }
                }
                if buf.len() >= 1 << 20 {
                    if let Err(e) = wr.write_all(&buf).await {
                        outbox.close(format!("write error: {e}"));
                        return;
                    }
                    since_turn += buf.len();
                    buf.clear();
                }
                if since_turn >= 1 << 20 {
                    // A big backlog (Q ALL replies) to a fast reader: other clients get a
                    // turn between MiBs.
                    since_turn = 0;
                    tokio::task::yield_now().await;
                }
            }
            if !buf.is_empty() {
                if let Err(e) = wr.write_all(&buf).await {
                    outbox.close(format!("write error: {e}"));
                    return;
                }
                buf.clear();
            }
            outbox.written(taken);
            if buf.capacity() > 4 << 20 {
                buf = BytesMut::with_capacity(16 * 1024);
            }
        }
    }
}
