//! The MOOS DB wire protocol (core-moos V10): codec, async client, MOOSDB server and tools.
//!
//! * [`codec`]: sans-IO encoding/decoding of banner, messages and packets.
//! * [`db`]: our MOOSDB server.

pub mod app;
pub mod client;
pub mod codec;
pub mod db;
