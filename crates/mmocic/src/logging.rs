//! One logging set-up for every subcommand: `tracing` to stderr, the level from `RUST_LOG`
//! (e.g. `RUST_LOG=debug`, `RUST_LOG=moos_bridge=debug,warn`; README "Logging"), else the
//! command's default; ANSI colours only when stderr is a terminal.

use std::io::IsTerminal;

/// The default filter of the in-process commands (`run`, `train`, `sweep`): warnings, but not
/// the helm's echo of every BHV_WARNING/BHV_ERROR posting of every simulated vehicle (a sweep
/// printed thousands of `OpRegion HaltPoly Failure` lines). pHelmIvP posts these as MOOS
/// variables and does not print them; `RUST_LOG=warn` shows them.
pub(crate) const IN_PROCESS: &str = "warn,behaviors::helm=error";

/// `RUST_LOG`, else the command's default.
fn filter(default_level: &str) -> tracing_subscriber::EnvFilter {
    tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level))
}

/// Installs the subscriber (once; later calls do nothing).
pub(crate) fn init(default_level: &str) {
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(filter(default_level))
        .try_init();
}

/// Like [`init`], but lines go through a bounded queue to a writer thread, so logging never
/// blocks the caller (a stderr pipe nobody reads would otherwise freeze a MOOSDB); lines
/// beyond the queue are dropped and counted. Falls back to [`init`] if no thread starts.
pub(crate) fn init_non_blocking(default_level: &str) {
    let Ok(sink) = moos_bridge::db::NonBlockingStderr::start() else {
        return init(default_level);
    };
    let _ = tracing_subscriber::fmt()
        .with_writer(move || sink.clone())
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(filter(default_level))
        .try_init();
}
