//! One logging set-up for every subcommand: `tracing` to stderr, the level from `RUST_LOG`
//! (e.g. `RUST_LOG=debug`, `RUST_LOG=moos_bridge=debug,warn`; README "Logging"), else the
//! command's default; ANSI colours only when stderr is a terminal.

use std::io::IsTerminal;

/// Installs the subscriber (once; later calls do nothing).
pub fn init(default_level: &str) {
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_level)),
        )
        .try_init();
}
