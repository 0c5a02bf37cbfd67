//! Live state from a MOOSDB: subscribe to what the viewer draws and keep the state current.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use moos_bridge::client::{Client, ClientConfig, ClientError};
use moos_bridge::codec::DataType;

use super::state::ViewState;

/// The subscriptions (pMarineViewer's drawable variables).
pub const VARS: &[&str] = &[
    "NODE_REPORT",
    "NODE_REPORT_LOCAL",
    "RESCUED_SWIMMER",
    "FOUND_SWIMMER",
    "RESCUE_REGION",
    "VIEW_POLYGON",
    "VIEW_POINT",
    "VIEW_SEGLIST",
    "VIEW_CIRCLE",
    "VIEW_MARKER",
    "DB_TIME",
    "DB_UPTIME",
];

/// Wall seconds over which the DB's warp is measured before it is shown.
const WARP_WINDOW: f64 = 2.0;

/// Connects to the DB at `host:port` as `name` and applies its mail to `state` until
/// `shutdown`; reconnects are the client's.
pub async fn run(
    host: &str,
    port: u16,
    name: &str,
    state: Arc<Mutex<ViewState>>,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<(), ClientError> {
    let (h, mut mail) = Client::start(ClientConfig::new(host, port, name))?;
    for v in VARS {
        h.register(v, 0.0)?;
    }
    h.register_wildcard("SWIMMER_ALERT*", "*", 0.0)?;
    tokio::pin!(shutdown);
    // Deviation: pMarineViewer shows its own MOOSTimeWarp; the viewer has no mission file,
    // so it shows the DB's, measured as DB_UPTIME's rate against wall time.
    let mut db_time: Option<f64> = None;
    let mut first_uptime: Option<(std::time::Instant, f64)> = None;
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            m = mail.recv() => {
                let Some(m) = m else { break };
                let var = String::from_utf8_lossy(&m.key);
                let mut s = match state.lock() { Ok(s) => s, Err(p) => p.into_inner() };
                if first_uptime.is_none() { s.warp = h.clock().warp(); }
                if var == "DB_TIME" {
                    if m.data_type == DataType::Double {
                        db_time = Some(m.dval);
                        if m.dval > s.time { s.time = m.dval; }
                    }
                    continue;
                }
                if var == "DB_UPTIME" {
                    if m.data_type == DataType::Double {
                        if let Some(t) = db_time { s.start = t - m.dval; }
                        let now = std::time::Instant::now();
                        match first_uptime {
                            None => first_uptime = Some((now, m.dval)),
                            Some((t0, u0)) => {
                                let dt = now.duration_since(t0).as_secs_f64();
                                if dt >= WARP_WINDOW && m.dval > u0 {
                                    s.warp = ((m.dval - u0) / dt * 10.0).round() / 10.0;
                                }
                            }
                        }
                    }
                    continue;
                }
                let val = String::from_utf8_lossy(&m.sval);
                s.apply(m.time, &var, &val);
            }
        }
    }
    h.close(Duration::from_millis(300)).await;
    Ok(())
}
