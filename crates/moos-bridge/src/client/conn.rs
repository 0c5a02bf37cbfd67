//! The connection task: connect, handshake, read and write loops, reconnect.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Duration;

use bytes::BytesMut;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::tcp::{OwnedReadHalf, OwnedWriteHalf};
use tokio::net::TcpStream;
use tokio::sync::watch;
use tokio::time::Instant;

use super::shared::{lock, Shared};
use super::{is_mail, local_hostname, ClientError, ConnectionStatus, SessionInfo};
use crate::codec::{
    encode_packet, Handshake, HandshakeReply, Message, MsgType, Packet, PacketDecoder, BANNER,
};

/// Soft cap on one outgoing packet: a long outbox goes out in several packets of about this
/// size (libMOOS sends it all at once; a smaller packet keeps one write short).
const MAX_BATCH_BYTES: usize = 1 << 20;

/// Why a connection attempt failed.
enum ConnectError {
    Poison(String),
    Other(String),
}

/// What the welcome decided for one session.
#[derive(Debug, Clone, Copy)]
struct Flags {
    correction: bool,
    db_async: bool,
}

pub(crate) async fn run(shared: Arc<Shared>) {
    let mut shutdown = shared.shutdown.subscribe();
    let mut generation = 0u64;
    let mut failures: u64 = 0;
    loop {
        if shared.is_closing() {
            break;
        }
        shared.set_status(ConnectionStatus::Connecting);
        let attempt = tokio::select! {
            r = connect_once(&shared) => r,
            _ = shutdown_signal(&mut shutdown) => break,
        };
        match attempt {
            Ok((stream, decoder, info_flags, mut info)) => {
                failures = 0;
                generation += 1;
                info.generation = generation;
                shared.counters.connections.fetch_add(1, Ordering::Relaxed);
                tracing::info!(
                    client = %shared.config.name,
                    db = %format!("{}:{}", shared.config.host, shared.config.port),
                    community = %info.community,
                    generation,
                    "connected to the MOOSDB"
                );
                open_link(&shared);
                shared.set_status(ConnectionStatus::Connected(info));
                let end = session(&shared, stream, decoder, info_flags, &mut shutdown).await;
                match end {
                    Ok(()) => tracing::debug!(client = %shared.config.name, "connection closed"),
                    Err(e) => {
                        tracing::warn!(client = %shared.config.name, "connection lost: {e}");
                        *lock(&shared.last_error) = Some(ClientError::Io(e));
                    }
                }
            }
            Err(ConnectError::Poison(reason)) => {
                tracing::error!(
                    client = %shared.config.name,
                    "the MOOSDB refused the handshake: {reason}"
                );
                *lock(&shared.last_error) = Some(ClientError::Refused(reason.clone()));
                if !shared.config.retry_on_poison {
                    // libMOOS stops for good after a poison (§6.5): so do we, by default.
                    shared.terminate();
                    shared.set_status(ConnectionStatus::Refused(reason));
                    return;
                }
                shared.set_status(ConnectionStatus::Refused(reason));
            }
            Err(ConnectError::Other(e)) => {
                // Said once, then every 30 attempts: an app that cannot reach its DB says so
                // (and keeps trying, when reconnecting).
                failures += 1;
                let db = format!("{}:{}", shared.config.host, shared.config.port);
                if failures == 1 || failures % 30 == 0 {
                    let retry = if shared.config.reconnect {
                        format!(
                            "; still trying every {:.1} s (attempt {failures})",
                            shared.config.reconnect_delay.as_secs_f64()
                        )
                    } else {
                        String::new()
                    };
                    tracing::warn!(client = %shared.config.name, "cannot reach the MOOSDB at {db}: {e}{retry}");
                } else {
                    tracing::debug!(client = %shared.config.name, "connection attempt failed: {e}");
                }
                *lock(&shared.last_error) = Some(ClientError::Io(e));
            }
        }
        if shared.is_closing() || !shared.config.reconnect {
            break;
        }
        if !matches!(*shared.status.borrow(), ConnectionStatus::Refused(_)) {
            shared.set_status(ConnectionStatus::Connecting);
        }
        tokio::select! {
            _ = tokio::time::sleep(shared.config.reconnect_delay) => {}
            _ = shutdown_signal(&mut shutdown) => break,
        }
    }
    shared.terminate();
    shared.set_status(ConnectionStatus::Closed);
}

/// Resolves once a close was requested.
async fn shutdown_signal(rx: &mut watch::Receiver<bool>) {
    loop {
        if *rx.borrow_and_update() {
            return;
        }
        if rx.changed().await.is_err() {
            // The sender lives in `Shared`, which outlives this task: treat as shutdown.
            return;
        }
    }
}

/// TCP connect, banner + handshake in one write (§17.1), read the welcome or poison.
async fn connect_once(
    shared: &Shared,
) -> Result<(TcpStream, PacketDecoder, Flags, SessionInfo), ConnectError> {
    let cfg = &shared.config;
    let fut = async {
        let stream = TcpStream::connect((cfg.host.as_str(), cfg.port))
            .await
            .map_err(|e| ConnectError::Other(format!("connect {}:{}: {e}", cfg.host, cfg.port)))?;
        if let Err(e) = stream.set_nodelay(true) {
            tracing::debug!("TCP_NODELAY: {e}");
        }
        // libMOOS resets its skew before stamping the handshake (when correcting skew).
        if cfg.skew_correction {
            shared.clock.set_skew(0.0);
        }
        let hs = Handshake::packet(&shared.name, shared.clock.moos_time());
        let mut buf = BytesMut::with_capacity(BANNER.len() + hs.encoded_len());
        buf.extend_from_slice(&BANNER);
        hs.encode(&mut buf).map_err(|e| ConnectError::Other(e.to_string()))?;
        let mut stream = stream;
        stream
            .write_all(&buf)
            .await
            .map_err(|e| ConnectError::Other(format!("sending handshake: {e}")))?;
        let mut dec = PacketDecoder::with_max_packet_len(cfg.max_packet_len);
        loop {
            match dec.decode() {
                Err(e) => return Err(ConnectError::Other(format!("bad welcome: {e}"))),
                Ok(Some(pkt)) => match HandshakeReply::from_packet(&pkt) {
                    // An empty packet before the welcome: not from a C++ DB; keep waiting.
                    None => continue,
                    Some(HandshakeReply::Poison { reason }) => {
                        return Err(ConnectError::Poison(
                            String::from_utf8_lossy(&reason).into_owned(),
                        ))
                    }
                    Some(HandshakeReply::Welcome(w)) => {
                        let db_host = String::from_utf8_lossy(&w.hostname).into_owned();
                        let same_host =
                            !db_host.is_empty() && local_hostname().is_some_and(|h| h == db_host);
                        let correction = cfg.skew_correction && !same_host;
                        if correction && w.skew.is_finite() {
                            shared.clock.set_skew(w.skew);
                        }
                        let flags = Flags { correction, db_async: w.asynchronous };
                        let info = SessionInfo {
                            community: String::from_utf8_lossy(&w.community).into_owned(),
                            db_host,
                            db_asynchronous: w.asynchronous,
                            skew_correction: correction,
                            generation: 0,
                        };
                        return Ok((stream, dec, flags, info));
                    }
                },
                Ok(None) => {
                    reserve_read_space(&mut dec);
                    let n = stream
                        .read_buf(dec.buffer_mut())
                        .await
                        .map_err(|e| ConnectError::Other(format!("reading welcome: {e}")))?;
                    if n == 0 {
                        return Err(ConnectError::Other(
                            "the MOOSDB closed the connection during the handshake".into(),
                        ));
                    }
                }
            }
        }
    };
    match tokio::time::timeout(cfg.handshake_timeout, fut).await {
        Ok(r) => r,
        Err(_) => Err(ConnectError::Other(format!(
            "no welcome from {}:{} within {:?}",
            cfg.host, cfg.port, cfg.handshake_timeout
        ))),
    }
}

fn reserve_read_space(dec: &mut PacketDecoder) {
    let buf = dec.buffer_mut();
    if buf.capacity() - buf.len() < 4096 {
        buf.reserve(64 * 1024);
    }
}

/// One connected session: reader and writer run concurrently until either ends.
async fn session(
    shared: &Arc<Shared>,
    stream: TcpStream,
    decoder: PacketDecoder,
    flags: Flags,
    shutdown: &mut watch::Receiver<bool>,
) -> Result<(), String> {
    shared.set_write_spacing(0.0);
    let (rd, wr) = stream.into_split();
    let result = tokio::select! {
        r = reader_loop(shared, rd, decoder, flags) => r,
        w = writer_loop(shared, wr, flags, shutdown) => w,
    };
    {
        let mut st = lock(&shared.state);
        st.link_up = false;
        st.in_flight = false;
        // Dropping the sender makes a waiting server request fail with `Disconnected`.
        st.pending_request = None;
    }
    shared.flushed.notify_waiters();
    result
}

async fn reader_loop(
    shared: &Shared,
    mut rd: OwnedReadHalf,
    mut dec: PacketDecoder,
    flags: Flags,
) -> Result<(), String> {
    // libMOOS ignores the timing echo of the first packet it reads for its skew estimate
    // (`GetNumPktsReceived() > 1`); so do we, per session.
    let mut first = true;
    loop {
        loop {
            match dec.decode() {
                Ok(Some(pkt)) => {
                    handle_packet(shared, pkt, flags, !first);
                    first = false;
                }
                Ok(None) => break,
                Err(e) => return Err(format!("malformed data from the MOOSDB: {e}")),
            }
        }
        reserve_read_space(&mut dec);
        let read = rd.read_buf(dec.buffer_mut());
        let n = match shared.config.peer_silence_timeout {
            // Deliberate deviation: libMOOS waits forever on a DB that went silent.
            Some(t) => match tokio::time::timeout(t, read).await {
                Ok(r) => r,
                Err(_) => return Err(format!("the MOOSDB sent nothing for {t:?}")),
            },
            None => read.await,
        }
        .map_err(|e| format!("read: {e}"))?;
        if n == 0 {
            return Err("the MOOSDB closed the connection".into());
        }
        shared.counters.bytes_received.fetch_add(n as u64, Ordering::Relaxed);
    }
}

/// Sort one received packet: timing echo (first message only, §17.5), server-request replies
/// (`id -2`), mail.
fn handle_packet(shared: &Shared, pkt: Packet, flags: Flags, use_for_skew: bool) {
    let c = &shared.counters;
    c.packets_received.fetch_add(1, Ordering::Relaxed);
    c.messages_received.fetch_add(pkt.messages.len() as u64, Ordering::Relaxed);
    let t_rx = shared.clock.local_time();
    let mut mail = Vec::with_capacity(pkt.messages.len());
    let mut replies = Vec::new();
    for (i, m) in pkt.messages.into_iter().enumerate() {
        match m.kind {
            MsgType::Timing => {
                if i == 0 {
                    if flags.correction && use_for_skew {
                        shared.clock.update_skew(m.time, m.dval, t_rx);
                    }
                    // Deliberate: the spacing request is obeyed whether or not skew correction
                    // is on (libMOOS only reads it inside its correction branch).
                    if flags.db_async && shared.config.honour_write_spacing {
                        shared.set_write_spacing(m.dval2);
                    }
                }
            }
            // Legacy DB-time carriers / keep-alives: never mail. (libMOOS's V10 client derives
            // a skew measurement of exactly 0 from them; we simply ignore them.)
            MsgType::Null => {}
            _ if m.id == -2 => replies.push(m),
            _ if is_mail(&m) => mail.push(m),
            other => tracing::debug!(kind = ?other, "ignoring a message the DB should not send"),
        }
    }
    if !replies.is_empty() {
        let tx = lock(&shared.state).pending_request.take();
        match tx {
            Some(tx) => {
                let _ = tx.send(replies);
            }
            None => tracing::debug!(n = replies.len(), "server-request replies nobody waits for"),
        }
    }
    shared.push_mail(mail);
}

/// Take up to about `MAX_BATCH_BYTES` of queued messages (at least one if any).
fn take_batch(shared: &Shared) -> Vec<Message> {
    let mut st = lock(&shared.state);
    let mut batch = Vec::new();
    let mut bytes = 0usize;
    let mut notifies = 0usize;
    while let Some(front) = st.outbox.front() {
        let len = front.encoded_len();
        if !batch.is_empty() && bytes + len > MAX_BATCH_BYTES {
            break;
        }
        bytes += len;
        if let Some(m) = st.outbox.pop_front() {
            if m.kind == MsgType::Notify {
                notifies += 1;
            }
            batch.push(m);
        }
    }
    st.notify_count = st.notify_count.saturating_sub(notifies);
    st.in_flight = !batch.is_empty();
    batch
}

/// Queue every registration in front of the outbox and open the link for control messages.
/// Done before the status says "connected", so a registration made by someone reacting to
/// that status is queued exactly once (either replayed here or queued by the call itself).
/// Deliberate: libMOOS leaves re-registration to the app's OnConnect callback. Control
/// messages still queued from a previous connection are superseded by this replay.
fn open_link(shared: &Shared) {
    let mut st = lock(&shared.state);
    st.outbox.retain(|m| m.kind == MsgType::Notify);
    let now = shared.clock.moos_time();
    let mut replay: Vec<Message> = Vec::new();
    for (var, iv) in &st.registrations {
        let mut m = Message::register(&shared.name, var, *iv, now);
        m.id = shared.next_id();
        replay.push(m);
    }
    for w in &st.wildcards {
        let mut m = Message::wildcard_register(&shared.name, w, now);
        m.id = shared.next_id();
        replay.push(m);
    }
    for m in replay.into_iter().rev() {
        st.outbox.push_front(m);
    }
    st.link_up = true;
}

async fn writer_loop(
    shared: &Shared,
    mut wr: OwnedWriteHalf,
    flags: Flags,
    shutdown: &mut watch::Receiver<bool>,
) -> Result<(), String> {
    let cfg = &shared.config;
    let mut last_timing: Option<Instant> = None;
    let mut buf = BytesMut::with_capacity(64 * 1024);
    // libMOOS's writer waits 333 ms of *MOOS* time for new mail (so 33 ms real at warp 10)
    // while its heartbeat check is real time: heartbeats come every ~1.33 s at warp 1 and
    // every ~1.0 s at warp 10 (capture `timewarp`). Same here.
    let wake = cfg.writer_wake.div_f64(shared.clock.warp()).max(Duration::from_millis(1));
    loop {
        let closing = shared.is_closing();
        let mut msgs = take_batch(shared);
        shared.outbox_space.notify_waiters();
        if last_timing.is_none_or(|t| t.elapsed() >= cfg.heartbeat_period) {
            // Heartbeat first (§6.6): local time, no skew.
            msgs.insert(0, Message::timing(shared.clock.local_time()));
            last_timing = Some(Instant::now());
        }
        if !msgs.is_empty() {
            buf.clear();
            encode_packet(&msgs, &mut buf).map_err(|e| e.to_string())?;
            let written = tokio::time::timeout(cfg.write_timeout, wr.write_all(&buf)).await;
            let failed = match written {
                Ok(Ok(())) => None,
                Ok(Err(e)) => Some(format!("write: {e}")),
                Err(_) => Some(format!("a write did not complete within {:?}", cfg.write_timeout)),
            };
            if let Some(e) = failed {
                let lost = msgs.iter().filter(|m| m.kind != MsgType::Timing).count() as u64;
                shared.counters.lost_in_disconnect.fetch_add(lost, Ordering::Relaxed);
                return Err(e);
            }
            let c = &shared.counters;
            c.packets_sent.fetch_add(1, Ordering::Relaxed);
            c.messages_sent.fetch_add(msgs.len() as u64, Ordering::Relaxed);
            c.bytes_sent.fetch_add(buf.len() as u64, Ordering::Relaxed);
        }
        lock(&shared.state).in_flight = false;
        shared.flushed.notify_waiters();

        if closing {
            if lock(&shared.state).outbox.is_empty() {
                let _ = tokio::time::timeout(Duration::from_secs(1), wr.shutdown()).await;
                return Ok(());
            }
            continue;
        }

        // Write spacing (§10): max(dval2 s, warp·f ms at warp > 1), real time.
        let mut pause = if flags.db_async { shared.write_spacing() } else { 0.0 };
        let warp = shared.clock.warp();
        if warp > 1.0 {
            pause = pause.max(warp * cfg.tw_delay_factor / 1000.0);
        }
        if pause > 0.0 && !msgs.is_empty() {
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_secs_f64(pause)) => {}
                _ = shutdown_signal(shutdown) => {}
            }
        }

        let empty = lock(&shared.state).outbox.is_empty();
        if empty {
            let pushed = shared.outbox_wake.notified();
            tokio::select! {
                _ = pushed => {}
                _ = tokio::time::sleep(wake) => {}
                _ = shutdown_signal(shutdown) => {}
            }
        }
    }
}
