//! State shared between the user's handles and the connection task: outbox, inbox,
//! registrations, statistics.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use bytes::Bytes;
use tokio::sync::{oneshot, watch, Notify};

use super::{
    check_interval, notify_message, ClientConfig, ClientError, ConnectionStatus, MoosClock,
    SessionInfo, Value,
};
use crate::codec::{Message, MsgType, WildcardSpec, MESSAGE_FIXED_LEN, PACKET_HEADER_LEN};

/// Lock a mutex, recovering the data if a panicking thread poisoned it (our critical sections
/// keep the data consistent at every step, so the data stays usable).
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Everything behind the state lock.
#[derive(Debug, Default)]
pub(crate) struct State {
    /// Messages waiting to be written, in posting order (already numbered).
    pub outbox: VecDeque<Message>,
    /// How many `'N'` messages `outbox` holds (the bounded part).
    pub notify_count: usize,
    /// Plain registrations: variable → interval.
    pub registrations: BTreeMap<String, f64>,
    /// Wildcard registrations, unique by (app pattern, var pattern).
    pub wildcards: Vec<WildcardSpec>,
    /// Variables we have published (for `<APP>_STATUS`).
    pub published: BTreeSet<String>,
    /// The key of the last notification queued, known to be in `published` (an app's
    /// postings come in runs of one name, such as a helm's BHV_IPF packets).
    pub last_published: Option<Vec<u8>>,
    /// A session is up and its registrations have been queued: control messages may be queued.
    pub link_up: bool,
    /// The writer has taken a batch and not finished writing it.
    pub in_flight: bool,
    /// Close requested.
    pub closing: bool,
    /// The server request waiting for its `id -2` replies.
    pub pending_request: Option<oneshot::Sender<Vec<Message>>>,
}

#[derive(Debug, Default)]
pub(crate) struct Inbox {
    pub queue: VecDeque<Message>,
    /// The client has stopped: no more mail will come.
    pub terminated: bool,
}

#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub packets_sent: AtomicU64,
    pub messages_sent: AtomicU64,
    pub bytes_sent: AtomicU64,
    pub packets_received: AtomicU64,
    pub messages_received: AtomicU64,
    pub bytes_received: AtomicU64,
    pub mail_received: AtomicU64,
    pub outbox_dropped: AtomicU64,
    pub inbox_dropped: AtomicU64,
    pub lost_in_disconnect: AtomicU64,
    pub connections: AtomicU64,
}

/// A snapshot of the client's counters.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ClientStats {
    /// Packets written.
    pub packets_sent: u64,
    /// Messages written (including heartbeats).
    pub messages_sent: u64,
    /// Bytes written after the handshakes.
    pub bytes_sent: u64,
    /// Packets read.
    pub packets_received: u64,
    /// Messages read (including timing echoes).
    pub messages_received: u64,
    /// Bytes read after the handshakes.
    pub bytes_received: u64,
    /// Mail messages put into the inbox.
    pub mail_received: u64,
    /// Notifications dropped because the outbox was full (oldest first).
    pub outbox_dropped: u64,
    /// Mail dropped because the inbox was full (oldest first).
    pub inbox_dropped: u64,
    /// Messages in a write that failed because the connection broke.
    pub lost_in_disconnect: u64,
    /// Successful handshakes so far.
    pub connections: u64,
    /// Notifications waiting in the outbox now.
    pub outbox_len: usize,
    /// Mail waiting in the inbox now.
    pub inbox_len: usize,
}

pub(crate) struct Shared {
    pub config: ClientConfig,
    pub name: Bytes,
    pub clock: MoosClock,
    pub state: Mutex<State>,
    pub inbox: Mutex<Inbox>,
    /// Wakes the writer: something was queued or a close was requested.
    pub outbox_wake: Notify,
    /// Wakes `notify_wait` callers: room in the outbox.
    pub outbox_space: Notify,
    /// Wakes flushers: a batch was written.
    pub flushed: Notify,
    /// Wakes the mail receiver.
    pub mail_ready: Notify,
    pub status: watch::Sender<ConnectionStatus>,
    pub shutdown: watch::Sender<bool>,
    pub closing: AtomicBool,
    next_id: AtomicI32,
    /// Write spacing requested by the DB (seconds, f64 bits).
    pub write_spacing_bits: AtomicU64,
    pub request_lock: tokio::sync::Mutex<()>,
    pub counters: Counters,
    /// Why the task stopped, if it was an error.
    pub last_error: Mutex<Option<ClientError>>,
}

impl Shared {
    /// The next message id: 0, 1, 2, ... (§3.2), wrapping from `i32::MAX` back to 0
    /// (deliberate: libMOOS's int counter would overflow into the reserved -1/-2).
    pub(super) fn next_id(&self) -> i32 {
        let mut cur = self.next_id.load(Ordering::Relaxed);
        loop {
            let next = if cur == i32::MAX { 0 } else { cur + 1 };
            match self.next_id.compare_exchange_weak(
                cur,
                next,
                Ordering::Relaxed,
                Ordering::Relaxed,
            ) {
                Ok(_) => return cur,
                Err(actual) => cur = actual,
            }
        }
    }

    pub(super) fn is_closing(&self) -> bool {
        self.closing.load(Ordering::Acquire)
    }

    pub(super) fn request_close(&self) {
        self.closing.store(true, Ordering::Release);
        lock(&self.state).closing = true;
        self.shutdown.send_replace(true);
        self.outbox_wake.notify_one();
        self.outbox_space.notify_waiters();
    }

    pub(super) fn set_status(&self, s: ConnectionStatus) {
        self.status.send_replace(s);
    }

    pub(super) fn write_spacing(&self) -> f64 {
        f64::from_bits(self.write_spacing_bits.load(Ordering::Relaxed))
    }

    pub(super) fn set_write_spacing(&self, s: f64) {
        let s = if s.is_finite() && s > 0.0 { s.min(60.0) } else { 0.0 };
        self.write_spacing_bits.store(s.to_bits(), Ordering::Relaxed);
    }

    /// Queue a control message (R, U, *, /, Q) if a session is up. Returns whether it was queued.
    fn queue_control_locked(&self, st: &mut State, mut msg: Message) -> bool {
        if !st.link_up {
            return false;
        }
        if msg.kind != MsgType::ServerRequest {
            msg.id = self.next_id();
        }
        st.outbox.push_back(msg);
        true
    }

    /// Mail arrived: append, dropping the oldest unread mail beyond the bound.
    pub(super) fn push_mail(&self, mail: Vec<Message>) {
        if mail.is_empty() {
            return;
        }
        let cap = self.config.inbox_capacity;
        let n = mail.len() as u64;
        let mut dropped = 0u64;
        {
            let mut ib = lock(&self.inbox);
            for m in mail {
                if ib.queue.len() >= cap {
                    ib.queue.pop_front();
                    dropped += 1;
                }
                ib.queue.push_back(m);
            }
        }
        self.counters.mail_received.fetch_add(n, Ordering::Relaxed);
        if dropped > 0 {
            let before = self.counters.inbox_dropped.fetch_add(dropped, Ordering::Relaxed);
            if before == 0 || (before + dropped).ilog2() != before.max(1).ilog2() {
                tracing::warn!(
                    client = %String::from_utf8_lossy(&self.name),
                    dropped_total = before + dropped,
                    "inbox full ({cap} messages): the app is not reading its mail, dropping the oldest"
                );
            }
        }
        self.mail_ready.notify_one();
    }

    /// The task has stopped for good: later calls fail with `Closed`.
    pub(super) fn terminate(&self) {
        self.closing.store(true, Ordering::Release);
        lock(&self.inbox).terminated = true;
        self.mail_ready.notify_one();
        {
            let mut st = lock(&self.state);
            st.closing = true;
            st.link_up = false;
            st.in_flight = false;
            st.pending_request = None;
        }
        self.flushed.notify_waiters();
        self.outbox_space.notify_waiters();
    }

    pub(super) fn stats(&self) -> ClientStats {
        let c = &self.counters;
        let g = |a: &AtomicU64| a.load(Ordering::Relaxed);
        ClientStats {
            packets_sent: g(&c.packets_sent),
            messages_sent: g(&c.messages_sent),
            bytes_sent: g(&c.bytes_sent),
            packets_received: g(&c.packets_received),
            messages_received: g(&c.messages_received),
            bytes_received: g(&c.bytes_received),
            mail_received: g(&c.mail_received),
            outbox_dropped: g(&c.outbox_dropped),
            inbox_dropped: g(&c.inbox_dropped),
            lost_in_disconnect: g(&c.lost_in_disconnect),
            connections: g(&c.connections),
            outbox_len: lock(&self.state).notify_count,
            inbox_len: lock(&self.inbox).queue.len(),
        }
    }
}

pub(crate) fn new_client(
    config: ClientConfig,
    clock: MoosClock,
) -> (ClientHandle, MailReceiver, Arc<Shared>) {
    let (status, _) = watch::channel(ConnectionStatus::Connecting);
    let (shutdown, _) = watch::channel(false);
    let shared = Arc::new(Shared {
        name: Bytes::copy_from_slice(config.name.as_bytes()),
        config,
        clock,
        state: Mutex::new(State::default()),
        inbox: Mutex::new(Inbox::default()),
        outbox_wake: Notify::new(),
        outbox_space: Notify::new(),
        flushed: Notify::new(),
        mail_ready: Notify::new(),
        status,
        shutdown,
        closing: AtomicBool::new(false),
        next_id: AtomicI32::new(0),
        write_spacing_bits: AtomicU64::new(0f64.to_bits()),
        request_lock: tokio::sync::Mutex::new(()),
        counters: Counters::default(),
        last_error: Mutex::new(None),
    });
    let handle = ClientHandle { guard: Arc::new(HandleGuard { shared: shared.clone() }) };
    let mail = MailReceiver { shared: shared.clone() };
    (handle, mail, shared)
}

struct HandleGuard {
    shared: Arc<Shared>,
}

impl Drop for HandleGuard {
    fn drop(&mut self) {
        // The last handle is gone: nobody can post any more, close the connection (after the
        // writer has flushed what is queued).
        self.shared.request_close();
    }
}

/// Cheap-to-clone handle to a running client: post, (un)register, query, close.
///
/// The connection lives as long as at least one handle exists; dropping the last one closes
/// it (queued notifications are still flushed).
#[derive(Clone)]
pub struct ClientHandle {
    guard: Arc<HandleGuard>,
}

impl std::fmt::Debug for ClientHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClientHandle")
            .field("name", &self.name())
            .field("status", &self.status())
            .finish()
    }
}

impl ClientHandle {
    fn sh(&self) -> &Shared {
        &self.guard.shared
    }

    /// Our MOOS name.
    pub fn name(&self) -> &str {
        &self.sh().config.name
    }

    /// The configuration the client was started with.
    pub fn config(&self) -> &ClientConfig {
        &self.sh().config
    }

    /// Our MOOS clock (warp and skew).
    pub fn clock(&self) -> &MoosClock {
        &self.sh().clock
    }

    /// MOOS time now (local time × warp + skew): what notifications are stamped with.
    pub fn moos_time(&self) -> f64 {
        self.sh().clock.moos_time()
    }

    /// Current connection status.
    pub fn status(&self) -> ConnectionStatus {
        self.sh().status.borrow().clone()
    }

    /// A watch on the connection status (to react to every (re)connection).
    pub fn status_watch(&self) -> watch::Receiver<ConnectionStatus> {
        self.sh().status.subscribe()
    }

    /// Connected right now?
    pub fn is_connected(&self) -> bool {
        matches!(self.status(), ConnectionStatus::Connected(_))
    }

    /// Wait until connected; an error if the client was refused or has stopped. No timeout
    /// of its own: wrap it in `tokio::time::timeout` when needed.
    pub async fn wait_connected(&self) -> Result<SessionInfo, ClientError> {
        let mut rx = self.status_watch();
        loop {
            let st = rx.borrow_and_update().clone();
            match st {
                ConnectionStatus::Connected(info) => return Ok(info),
                ConnectionStatus::Refused(r) => return Err(ClientError::Refused(r)),
                ConnectionStatus::Closed => {
                    return Err(lock(&self.sh().last_error).clone().unwrap_or(ClientError::Closed))
                }
                ConnectionStatus::Connecting => {}
            }
            if rx.changed().await.is_err() {
                return Err(ClientError::Closed);
            }
        }
    }

    /// Counters.
    pub fn stats(&self) -> ClientStats {
        self.sh().stats()
    }

    /// Subscribe to `var` with a minimum interval in seconds (0: every change) (§7.1). Kept
    /// and re-sent after every reconnect. Re-registering with the same interval does nothing;
    /// with another interval it sends a new `'R'` (deliberate: libMOOS refuses silently).
    pub fn register(&self, var: &str, interval: f64) -> Result<(), ClientError> {
        if var.is_empty() {
            return Err(ClientError::EmptyVariable);
        }
        check_interval(interval)?;
        let sh = self.sh();
        let mut st = lock(&sh.state);
        if st.closing {
            return Err(ClientError::Closed);
        }
        if let Some(old) = st.registrations.insert(var.to_string(), interval) {
            if old.to_bits() == interval.to_bits() {
                return Ok(());
            }
        }
        let msg = Message::register(&sh.name, var, interval, sh.clock.moos_time());
        let queued = sh.queue_control_locked(&mut st, msg);
        drop(st);
        if queued {
            sh.outbox_wake.notify_one();
        }
        Ok(())
    }

    /// Stop the subscription to `var` (§7.4). Unknown variables are a no-op.
    pub fn unregister(&self, var: &str) -> Result<(), ClientError> {
        let sh = self.sh();
        let mut st = lock(&sh.state);
        if st.closing {
            return Err(ClientError::Closed);
        }
        if st.registrations.remove(var).is_none() {
            return Ok(());
        }
        let msg = Message::unregister(&sh.name, var, sh.clock.moos_time());
        let queued = sh.queue_control_locked(&mut st, msg);
        drop(st);
        if queued {
            sh.outbox_wake.notify_one();
        }
        Ok(())
    }

    /// Wildcard subscription (§7.3): variables matching `var_pattern` first written by apps
    /// matching `app_pattern` (`*`, `?`). Kept and re-sent after every reconnect. A second
    /// call with the same pattern pair only replaces the interval locally (the DB keeps the
    /// first one, §7.3).
    pub fn register_wildcard(
        &self,
        var_pattern: &str,
        app_pattern: &str,
        interval: f64,
    ) -> Result<(), ClientError> {
        check_pattern(var_pattern)?;
        check_pattern(app_pattern)?;
        check_interval(interval)?;
        let sh = self.sh();
        let spec = WildcardSpec::new(app_pattern, var_pattern, interval);
        let mut st = lock(&sh.state);
        if st.closing {
            return Err(ClientError::Closed);
        }
        if let Some(w) = st
            .wildcards
            .iter_mut()
            .find(|w| w.app_pattern == app_pattern && w.var_pattern == var_pattern)
        {
            w.interval = interval;
        } else {
            st.wildcards.push(spec.clone());
        }
        let msg = Message::wildcard_register(&sh.name, &spec, sh.clock.moos_time());
        let queued = sh.queue_control_locked(&mut st, msg);
        drop(st);
        if queued {
            sh.outbox_wake.notify_one();
        }
        Ok(())
    }

    /// Remove a wildcard subscription (§7.4: the DB drops the matching subscriptions but keeps
    /// its stored filter; we forget it so it is not replayed on reconnect). Always sent
    /// (deliberate: libMOOS sends nothing when no plain registration is left).
    pub fn unregister_wildcard(
        &self,
        var_pattern: &str,
        app_pattern: &str,
    ) -> Result<(), ClientError> {
        check_pattern(var_pattern)?;
        check_pattern(app_pattern)?;
        let sh = self.sh();
        let spec = WildcardSpec::new(app_pattern, var_pattern, 0.0);
        let mut st = lock(&sh.state);
        if st.closing {
            return Err(ClientError::Closed);
        }
        st.wildcards.retain(|w| !(w.app_pattern == app_pattern && w.var_pattern == var_pattern));
        let msg = Message::wildcard_unregister(&sh.name, &spec, sh.clock.moos_time());
        let queued = sh.queue_control_locked(&mut st, msg);
        drop(st);
        if queued {
            sh.outbox_wake.notify_one();
        }
        Ok(())
    }

    /// Current plain registrations (variable, interval).
    pub fn registrations(&self) -> Vec<(String, f64)> {
        lock(&self.sh().state).registrations.iter().map(|(k, v)| (k.clone(), *v)).collect()
    }

    /// Current wildcard registrations.
    pub fn wildcard_registrations(&self) -> Vec<WildcardSpec> {
        lock(&self.sh().state).wildcards.clone()
    }

    /// Variables published so far.
    pub fn published(&self) -> Vec<String> {
        lock(&self.sh().state).published.iter().cloned().collect()
    }

    /// Publish `var = value` stamped with our MOOS time (§8). Never blocks; see the module
    /// docs for what happens when the outbox is full.
    pub fn notify(&self, var: &str, value: impl Into<Value>) -> Result<(), ClientError> {
        let sh = self.sh();
        let msg = notify_message(&sh.name, var, value.into(), sh.clock.moos_time());
        self.post_notify(msg)
    }

    /// Publish with a `source_aux` text.
    pub fn notify_aux(
        &self,
        var: &str,
        value: impl Into<Value>,
        source_aux: &str,
    ) -> Result<(), ClientError> {
        let sh = self.sh();
        let mut msg = notify_message(&sh.name, var, value.into(), sh.clock.moos_time());
        msg.source_aux = Bytes::copy_from_slice(source_aux.as_bytes());
        self.post_notify(msg)
    }

    /// Publish with an explicit time stamp (MOOS time).
    pub fn notify_at(
        &self,
        var: &str,
        value: impl Into<Value>,
        time: f64,
    ) -> Result<(), ClientError> {
        let msg = notify_message(&self.sh().name, var, value.into(), time);
        self.post_notify(msg)
    }

    /// Publish a prepared `'N'` message as is, except for `source` (always our name, §17.3)
    /// and `id` (our counter). Other message types are refused (use the dedicated methods).
    pub fn post_notify(&self, msg: Message) -> Result<(), ClientError> {
        self.enqueue_notify(msg, false).map(|_| ())
    }

    /// Like [`ClientHandle::notify`], but when the outbox is full wait for room instead of
    /// dropping the oldest notification.
    pub async fn notify_wait(&self, var: &str, value: impl Into<Value>) -> Result<(), ClientError> {
        let sh = self.sh();
        let msg = notify_message(&sh.name, var, value.into(), sh.clock.moos_time());
        self.post_notify_wait(msg).await
    }

    /// [`ClientHandle::post_notify`] with back-pressure instead of dropping.
    pub async fn post_notify_wait(&self, msg: Message) -> Result<(), ClientError> {
        let sh = self.sh();
        let mut msg = Some(msg);
        loop {
            let space = sh.outbox_space.notified();
            tokio::pin!(space);
            space.as_mut().enable();
            if let Some(m) = msg.take() {
                match self.enqueue_notify(m, true)? {
                    None => return Ok(()),
                    Some(back) => msg = Some(back),
                }
            }
            space.await;
        }
    }

    /// Queue a notification. With `wait`, a full outbox gives the message back (`Some`).
    fn enqueue_notify(&self, mut msg: Message, wait: bool) -> Result<Option<Message>, ClientError> {
        let sh = self.sh();
        if msg.kind != MsgType::Notify {
            return Err(ClientError::BadConfig(format!(
                "post_notify only sends 'N' messages, not {:?}",
                msg.kind
            )));
        }
        msg.source = sh.name.clone();
        // Our packet must fit the DB's limit even with a heartbeat in front of it.
        let need = msg.encoded_len() + PACKET_HEADER_LEN + MESSAGE_FIXED_LEN + 13;
        if need > sh.config.max_packet_len {
            return Err(ClientError::TooLarge(msg.encoded_len()));
        }
        let cap = sh.config.outbox_capacity;
        let mut dropped = false;
        {
            let mut st = lock(&sh.state);
            if st.closing {
                return Err(ClientError::Closed);
            }
            if st.notify_count >= cap {
                if wait {
                    return Ok(Some(msg));
                }
                if let Some(pos) = st.outbox.iter().position(|m| m.kind == MsgType::Notify) {
                    st.outbox.remove(pos);
                    st.notify_count -= 1;
                    dropped = true;
                }
            }
            msg.id = sh.next_id();
            // (Checked first: no allocation per notification on the hot path, and no set
            // lookup for a run of one name.)
            if st.last_published.as_deref() != Some(msg.key.as_ref()) {
                let key = msg.key_str();
                if !st.published.contains(key.as_ref()) {
                    st.published.insert(key.into_owned());
                }
                let last = st.last_published.get_or_insert_with(Vec::new);
                last.clear();
                last.extend_from_slice(&msg.key);
            }
            st.outbox.push_back(msg);
            st.notify_count += 1;
        }
        if dropped {
            let n = sh.counters.outbox_dropped.fetch_add(1, Ordering::Relaxed) + 1;
            if n.is_power_of_two() {
                tracing::warn!(
                    client = %sh.config.name,
                    dropped_total = n,
                    "outbox full ({cap} notifications): dropping the oldest unsent one"
                );
            }
        }
        sh.outbox_wake.notify_one();
        Ok(None)
    }

    /// Ask the DB (§11): `ALL`, `VAR_SUMMARY`, `PROC_SUMMARY`, ... Returns the `id -2` replies
    /// of the first reply packet. Requests are serialised (one in flight at a time) because
    /// replies carry no request identity. An unknown request gets no reply: `RequestTimeout`.
    pub async fn server_request(
        &self,
        what: &str,
        timeout: Duration,
    ) -> Result<Vec<Message>, ClientError> {
        let sh = self.sh();
        let deadline = tokio::time::Instant::now() + timeout;
        let _guard = tokio::time::timeout_at(deadline, sh.request_lock.lock())
            .await
            .map_err(|_| ClientError::RequestTimeout(what.to_string()))?;
        let (tx, rx) = oneshot::channel();
        {
            let mut st = lock(&sh.state);
            if st.closing {
                return Err(ClientError::Closed);
            }
            if !st.link_up {
                return Err(ClientError::NotConnected);
            }
            st.pending_request = Some(tx);
            let msg = Message::server_request(&sh.name, what, sh.clock.moos_time());
            sh.queue_control_locked(&mut st, msg);
        }
        sh.outbox_wake.notify_one();
        match tokio::time::timeout_at(deadline, rx).await {
            Ok(Ok(replies)) => Ok(replies),
            Ok(Err(_)) => Err(ClientError::Disconnected),
            Err(_) => {
                lock(&sh.state).pending_request = None;
                Err(ClientError::RequestTimeout(what.to_string()))
            }
        }
    }

    /// Wait until everything queued so far has been written to the socket (or `timeout`).
    /// Returns `false` on timeout or if the client stopped first.
    pub async fn flush(&self, timeout: Duration) -> bool {
        let sh = self.sh();
        let deadline = tokio::time::Instant::now() + timeout;
        loop {
            let written = sh.flushed.notified();
            tokio::pin!(written);
            written.as_mut().enable();
            {
                let st = lock(&sh.state);
                if st.outbox.is_empty() && !st.in_flight {
                    return true;
                }
                if lock(&sh.inbox).terminated {
                    return false;
                }
            }
            sh.outbox_wake.notify_one();
            if tokio::time::timeout_at(deadline, written).await.is_err() {
                return false;
            }
        }
    }

    /// Flush (up to `timeout`), then close the connection (TCP FIN) and stop the client.
    pub async fn close(&self, timeout: Duration) {
        let sh = self.sh();
        let deadline = tokio::time::Instant::now() + timeout;
        if self.is_connected() {
            let _ = self.flush(timeout).await;
        }
        sh.request_close();
        let mut rx = self.status_watch();
        let _ = tokio::time::timeout_at(deadline, async {
            loop {
                if lock(&sh.inbox).terminated {
                    return;
                }
                // Poll as well: the task marks itself terminated around its last status change.
                let _ = tokio::time::timeout(Duration::from_millis(20), rx.changed()).await;
            }
        })
        .await;
    }
}

fn check_pattern(p: &str) -> Result<(), ClientError> {
    if p.contains(',') {
        Err(ClientError::BadPattern(p.to_string()))
    } else {
        Ok(())
    }
}

/// The receiving end of a client's mail (`'N'` messages from the DB, in arrival order).
/// Timing echoes and server-request replies never show up here.
pub struct MailReceiver {
    shared: Arc<Shared>,
}

impl std::fmt::Debug for MailReceiver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MailReceiver").field("pending", &self.len()).finish()
    }
}

impl MailReceiver {
    /// Next mail message; `None` once the client has stopped and everything was read.
    pub async fn recv(&mut self) -> Option<Message> {
        loop {
            let ready = self.shared.mail_ready.notified();
            tokio::pin!(ready);
            ready.as_mut().enable();
            {
                let mut ib = lock(&self.shared.inbox);
                if let Some(m) = ib.queue.pop_front() {
                    return Some(m);
                }
                if ib.terminated {
                    return None;
                }
            }
            ready.await;
        }
    }

    /// Wait for mail, then take everything waiting (a CMOOSApp-style batch); `None` once the
    /// client has stopped and everything was read.
    pub async fn recv_batch(&mut self) -> Option<Vec<Message>> {
        let first = self.recv().await?;
        let mut v = vec![first];
        v.extend(self.drain());
        Some(v)
    }

    /// Next mail message if one is waiting.
    pub fn try_recv(&mut self) -> Option<Message> {
        lock(&self.shared.inbox).queue.pop_front()
    }

    /// Everything waiting now.
    pub fn drain(&mut self) -> Vec<Message> {
        lock(&self.shared.inbox).queue.drain(..).collect()
    }

    /// Messages waiting.
    pub fn len(&self) -> usize {
        lock(&self.shared.inbox).queue.len()
    }

    /// Nothing waiting?
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The client has stopped for good (no more mail will arrive).
    pub fn is_terminated(&self) -> bool {
        lock(&self.shared.inbox).terminated
    }
}
