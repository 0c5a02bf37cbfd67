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

/// Any error of this crate's public API, for a caller that `?`s several of them: each variant
/// wraps one of the crate's typed errors unchanged (its text, and its `FILE:LINE:COL` where it
/// has one, pass through).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// See [`CodecError`](crate::codec::CodecError).
    #[error(transparent)]
    Codec(#[from] crate::codec::CodecError),
    /// See [`AppError`](crate::app::AppError).
    #[error(transparent)]
    App(#[from] crate::app::AppError),
    /// See [`ClientError`](crate::client::ClientError).
    #[error(transparent)]
    Client(#[from] crate::client::ClientError),
    /// See [`ToolError`](crate::client::tools::ToolError).
    #[error(transparent)]
    Tool(#[from] crate::client::tools::ToolError),
    /// See [`BenchError`](crate::client::tools::bench::BenchError).
    #[error(transparent)]
    Bench(#[from] crate::client::tools::bench::BenchError),
    /// See [`DbError`](crate::db::DbError).
    #[error(transparent)]
    Db(#[from] crate::db::DbError),
    /// See [`ResponseListError`](crate::db::ResponseListError).
    #[error(transparent)]
    ResponseList(#[from] crate::db::ResponseListError),
}

/// The crate's result type: [`Error`] unless a function names its own error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
