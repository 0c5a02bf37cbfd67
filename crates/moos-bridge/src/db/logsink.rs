//! A log writer that never blocks the DB: lines go through a bounded queue to a thread that
//! writes them to stderr. When stderr is slow or a pipe nobody reads, lines beyond the queue
//! are dropped and counted (the count is written once stderr takes lines again).

use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender, TrySendError};
use std::sync::Arc;

/// Longest log line written, bytes; longer ones are cut and marked.
pub(super) const MAX_LOG_LINE: usize = 4096;
/// Lines queued for stderr at most.
pub(super) const LOG_QUEUE_LINES: usize = 1024;

/// A cloneable [`std::io::Write`] for a logging framework (one `write` per log line).
#[derive(Clone, Debug)]
pub struct NonBlockingStderr {
    tx: SyncSender<Vec<u8>>,
    dropped: Arc<AtomicU64>,
}

impl NonBlockingStderr {
    /// Starts the writer thread.
    pub fn start() -> std::io::Result<Self> {
        let (tx, rx) = sync_channel::<Vec<u8>>(LOG_QUEUE_LINES);
        let dropped = Arc::new(AtomicU64::new(0));
        let d = dropped.clone();
        std::thread::Builder::new().name("log-stderr".into()).spawn(move || {
            let mut err = std::io::stderr();
            for line in rx {
                let n = d.swap(0, Ordering::Relaxed);
                if n > 0 {
                    let _ = writeln!(err, "({n} log lines dropped: stderr too slow)");
                }
                let _ = err.write_all(&line);
            }
        })?;
        Ok(Self { tx, dropped })
    }
}

impl Write for NonBlockingStderr {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut line = if buf.len() > MAX_LOG_LINE {
            let mut v = buf[..MAX_LOG_LINE].to_vec();
            v.extend_from_slice(b"... (line cut)\n");
            v
        } else {
            buf.to_vec()
        };
        line.shrink_to_fit();
        match self.tx.try_send(line) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
