//! Drives an [`AppCore`] with a live client: pacing, mail, iterate, reconnects.

use std::future::Future;
use std::time::Duration;

use bytes::Bytes;
use tokio::time::Instant;

use super::launch::{AppSettings, IterateMode};
use super::{AppCore, AppError, MoosApp, Posting, ProcessConfig, ProcessFigures, Subscription};
use crate::client::{notify_message_owned, Client, ClientHandle, ConnectionStatus};

/// Run `app` until `shutdown` completes, the app posts [`Posting::Quit`], or the connection
/// is refused / lost for good. Returns the app (for inspection) on a clean stop.
///
/// Pacing (CMOOSApp's `SleepAsRequired`): one tick every `1 / AppTick` MOOS seconds, i.e.
/// `1 / (AppTick × warp)` real seconds; `AppTick ≤ 0` runs flat out. In mode 0 mail is handed
/// over at each tick, right before Iterate; in modes 1 and 2 mail is handed over as it arrives
/// (no faster than MaxAppTick) and in mode 1 Iterate follows each batch. Iterate runs only
/// while connected unless `iterate_without_comms`. `<APP>_STATUS` is posted every 2 s.
pub async fn run_app<A: MoosApp>(
    app: A,
    settings: AppSettings,
    block: ProcessConfig,
    shutdown: impl Future<Output = ()>,
) -> Result<A, AppError> {
    let (handle, mut mail) = Client::start(settings.client_config())?;
    let mut core = AppCore::new(app, settings.clone());
    let posts = match core.startup(&block, handle.moos_time()) {
        Ok(p) => p,
        Err(e) => {
            handle.close(Duration::from_millis(200)).await;
            return Err(e);
        }
    };
    apply(&handle, posts)?;
    tracing::info!(app = %settings.app_name, moos_name = %settings.moos_name,
        db = %format!("{}:{}", settings.server_host, settings.server_port),
        app_tick = settings.app_tick, warp = settings.time_warp, "app started");

    let warp = settings.time_warp;
    let period = (settings.app_tick > 0.0)
        .then(|| Duration::from_secs_f64(1.0 / (settings.app_tick * warp)));
    let min_gap = if settings.max_app_tick > 0.0 {
        Duration::from_secs_f64(1.0 / (settings.max_app_tick * warp))
    } else {
        Duration::ZERO
    };
    let comms_driven = settings.iterate_mode != IterateMode::Regular;
    let mut status = handle.status_watch();
    let mut generation = 0u64;
    let mut connected;
    let mut next_tick = Instant::now();
    let mut last_mail = Instant::now() - min_gap;
    let mut figures = ProcSampler::default();
    tokio::pin!(shutdown);

    let result: Result<(), AppError> = loop {
        // Connection events.
        let st = status.borrow_and_update().clone();
        match st {
            ConnectionStatus::Connected(info) => {
                connected = true;
                if info.generation != generation {
                    generation = info.generation;
                    let posts = core.connected(handle.moos_time());
                    if let Err(e) = apply(&handle, posts) {
                        break Err(e);
                    }
                }
            }
            ConnectionStatus::Connecting => connected = false,
            ConnectionStatus::Refused(r) => {
                break Err(crate::client::ClientError::Refused(r).into())
            }
            ConnectionStatus::Closed => break Err(crate::client::ClientError::Closed.into()),
        }
        if core.quit_requested() {
            break Ok(());
        }

        // Wait for the next tick, mail (comms-driven modes), a status change, or shutdown.
        let mut tick_due = false;
        let mut batch = None;
        let wait_tick = async {
            match period {
                Some(_) => tokio::time::sleep_until(next_tick).await,
                None => tokio::task::yield_now().await,
            }
        };
        let mail_gate = tokio::time::sleep_until(last_mail + min_gap);
        tokio::select! {
            _ = &mut shutdown => break Ok(()),
            _ = status.changed() => continue,
            _ = wait_tick => tick_due = true,
            b = async { mail_gate.await; mail.recv_batch().await }, if comms_driven => match b {
                Some(b) => batch = Some(b),
                None => break Err(crate::client::ClientError::Closed.into()),
            },
        }
        let now = handle.moos_time();
        if tick_due {
            if let Some(p) = period {
                next_tick += p;
                let t = Instant::now();
                if next_tick < t {
                    // Fell behind (a slow Iterate): do not try to catch up in a burst.
                    next_tick = t + p;
                }
            }
            if batch.is_none() {
                let b = mail.drain();
                if !b.is_empty() {
                    batch = Some(b);
                }
            }
        }
        let mut iterate = tick_due;
        if let Some(b) = batch {
            last_mail = Instant::now();
            let posts = core.mail(b, now);
            if let Err(e) = apply(&handle, posts) {
                break Err(e);
            }
            if settings.iterate_mode == IterateMode::CommsDriven {
                iterate = true;
            }
        }
        if iterate && (connected || settings.iterate_without_comms) {
            let fig = if core.status_due(now) { figures.sample() } else { None };
            let posts = core.tick(now, fig);
            if let Err(e) = apply(&handle, posts) {
                break Err(e);
            }
        }
    };
    handle.close(Duration::from_secs(2)).await;
    tracing::info!(app = %settings.app_name, iterations = core.iterations(), "app stopped");
    result.map(|()| core.into_app())
}

/// Resolves on Ctrl-C (SIGINT) or SIGTERM (what pAntler sends its children): the usual
/// `shutdown` argument of [`run_app`] for a real app.
pub async fn termination_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        if let Ok(mut term) = signal(SignalKind::terminate()) {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            return;
        }
    }
    let _ = tokio::signal::ctrl_c().await;
}

/// Carry out postings on the client.
fn apply(h: &ClientHandle, posts: Vec<Posting>) -> Result<(), AppError> {
    // The client sets every notification's source to its own name (one shared `Bytes`), so
    // the messages are built without one.
    let no_source = Bytes::new();
    for p in posts {
        match p {
            Posting::Notify { var, value, source_aux, time } => {
                let t = time.unwrap_or_else(|| h.moos_time());
                let mut m = notify_message_owned(&no_source, var, value, t);
                if let Some(a) = source_aux {
                    m.source_aux = Bytes::from(a);
                }
                h.post_notify(m)?;
            }
            Posting::Subscribe(Subscription::Var { name, interval }) => {
                h.register(&name, interval)?
            }
            Posting::Subscribe(Subscription::Wildcard { var_pattern, app_pattern, interval }) => {
                h.register_wildcard(&var_pattern, &app_pattern, interval)?
            }
            Posting::Unregister(name) => h.unregister(&name)?,
            Posting::UnregisterWildcard { var_pattern, app_pattern } => {
                h.unregister_wildcard(&var_pattern, &app_pattern)?
            }
            Posting::SetAppError(_) | Posting::Quit => {}
        }
    }
    Ok(())
}

/// CPU and memory of this process from `/proc/self` (Linux); `None` elsewhere.
#[derive(Default)]
struct ProcSampler {
    last: Option<(std::time::Instant, f64)>,
}

impl ProcSampler {
    fn sample(&mut self) -> Option<ProcessFigures> {
        let status = std::fs::read_to_string("/proc/self/status").ok()?;
        let kb = |key: &str| {
            status
                .lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        };
        let memory_kb = kb("VmRSS:")?;
        let memory_max_kb = kb("VmHWM:").unwrap_or(memory_kb);
        let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
        // Fields after the command name (which is in parentheses and may hold blanks).
        let rest = &stat[stat.rfind(')')? + 2..];
        let f: Vec<&str> = rest.split_whitespace().collect();
        // utime, stime are fields 14 and 15 of the whole line: 12 and 13 here. Clock ticks of
        // 1/100 s (USER_HZ on every Linux platform we build for).
        let ticks = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
        let cpu = ticks / 100.0;
        let now = std::time::Instant::now();
        let cpuload = match self.last {
            Some((t, c)) if now > t => 100.0 * (cpu - c) / now.duration_since(t).as_secs_f64(),
            _ => 0.0,
        };
        self.last = Some((now, cpu));
        Some(ProcessFigures { cpuload, memory_kb, memory_max_kb })
    }
}
