//! The MOOS DB wire protocol (core-moos V10): codec, async client, MOOSDB server and tools.
//!
//! * [`codec`]: sans-IO encoding/decoding of banner, messages and packets (and the
//!   wildcard subscription patterns).
//! * [`client`]: the asynchronous client (`MOOSAsyncCommClient` on tokio: handshake, mail,
//!   registration, clock skew, reconnects) and the uPokeDB / uXMS-like tools on top of it.
//! * [`db`]: our MOOSDB server.
//! * [`app`]: the CMOOSApp-like harness: sans-IO apps ([`app::MoosApp`]), their core
//!   bookkeeping, the MOOS command line and the driver over a real connection.
//!
//! Layering: this crate knows the wire and the apps' life cycle, never the helm or behaviors;
//! the MOOS vocabulary (MBUtils rules, mission files) comes from `mission-files`.

pub mod app;
pub mod client;
pub mod codec;
pub mod db;
