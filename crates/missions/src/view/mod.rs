//! `mmocic view`: a pMarineViewer-like viewer in the browser, served on loopback.
//!
//! The binary serves one page and one script (embedded, no network access) and the mission
//! state as JSON: live from a MOOSDB ([`live`]: NODE_REPORT, VIEW_*, swimmer alerts and
//! rescues, DB_TIME, the warp) or replayed from alog files ([`Replay`]: the page asks for the
//! state at a time, so play, pause, speed and the slider are the page's).
//!
//! HTTP (a tiny HTTP/1.1 server on tokio, `Connection: close`): `GET /` the page, `GET
//! /view.js` the script, `GET /info` the mode and the replay's time range, `GET /state[?t=T]`
//! the state (at replay time T). The page draws every vehicle as an SVG `<g class="vehicle">`
//! carrying `data-vname`, `data-x`, `data-y`, `data-heading` (its drawn report), swimmers as
//! `<circle class="swimmer" data-id data-state="found|unfound">`, VIEW_POLYGON, VIEW_POINT,
//! VIEW_SEGLIST, VIEW_CIRCLE and VIEW_MARKER by label, and the op region (RESCUE_REGION).

pub mod live;
mod replay;
mod server;
mod state;

pub use replay::{Replay, ReplayError};
pub use server::{serve, Source};
pub use state::{Swimmer, Vehicle, ViewState};

/// The page.
pub const INDEX_HTML: &str = include_str!("index.html");
/// The script.
pub const VIEW_JS: &str = include_str!("view.js");
