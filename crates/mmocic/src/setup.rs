//! The process set-up every subcommand shares, written once:
//! * [`args`]: the command line with clap: `--help` / `--version` print and exit 0, bad usage
//!   prints clap's message and exits 2.
//! * [`logging`]: `tracing` to stderr, the level from `RUST_LOG` (e.g. `RUST_LOG=debug`,
//!   `RUST_LOG=moos_bridge=debug,warn`; README "Logging"), else the command's default; ANSI
//!   colours only when stderr is a terminal.
//! * [`runtime`]: the tokio runtime of the networked commands.

use std::io::IsTerminal;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;

/// Parse `args` (`args[0]` is the command's name) with clap. `Err` is the exit code to
/// return at once: 0 after `--help` / `--version` (printed to stdout), 2 after a usage error
/// (printed to stderr).
pub(crate) fn args<T: Parser>(args: &[String]) -> Result<T, ExitCode> {
    T::try_parse_from(args).map_err(|e| {
        let _ = e.print();
        if e.use_stderr() {
            ExitCode::from(2)
        } else {
            ExitCode::SUCCESS
        }
    })
}

/// The default filter of the MOOS apps and the networked tools: warnings.
pub(crate) const APPS: &str = "warn";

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
pub(crate) fn logging(default_level: &str) {
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(filter(default_level))
        .try_init();
}

/// Like [`logging`], but lines go through a bounded queue to a writer thread, so logging never
/// blocks the caller (a stderr pipe nobody reads would otherwise freeze a MOOSDB); lines
/// beyond the queue are dropped and counted. Falls back to [`logging`] if no thread starts.
pub(crate) fn logging_non_blocking(default_level: &str) {
    let Ok(sink) = moos_bridge::db::NonBlockingStderr::start() else {
        return logging(default_level);
    };
    let _ = tracing_subscriber::fmt()
        .with_writer(move || sink.clone())
        .with_ansi(std::io::stderr().is_terminal())
        .with_env_filter(filter(default_level))
        .try_init();
}

/// How many threads a command's runtime has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Threads {
    /// One thread: the caller's (the DB, the launcher's supervisor).
    Current,
    /// Two workers: a MOOS app (its mail and its iterate loop) or the viewer.
    Two,
    /// One worker per core (the client tools).
    PerCore,
}

/// The tokio runtime with every driver (I/O, time) enabled.
pub(crate) fn runtime(threads: Threads) -> anyhow::Result<tokio::runtime::Runtime> {
    let mut b = match threads {
        Threads::Current => tokio::runtime::Builder::new_current_thread(),
        Threads::Two => {
            let mut b = tokio::runtime::Builder::new_multi_thread();
            b.worker_threads(2);
            b
        }
        Threads::PerCore => tokio::runtime::Builder::new_multi_thread(),
    };
    b.enable_all().build().context("starting the async runtime")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Parser)]
    #[command(name = "mmocic t", version)]
    struct T {
        #[arg(long)]
        n: Option<u32>,
    }

    fn argv(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn issue_17_one_flag_handler_exits_0_for_help_and_2_for_bad_usage() {
        let ok = args::<T>(&argv(&["t", "--n", "3"])).expect("parses");
        assert_eq!(ok.n, Some(3));
        assert_eq!(args::<T>(&argv(&["t", "--help"])).err(), Some(ExitCode::SUCCESS));
        assert_eq!(args::<T>(&argv(&["t", "--version"])).err(), Some(ExitCode::SUCCESS));
        assert_eq!(args::<T>(&argv(&["t", "--n", "x"])).err(), Some(ExitCode::from(2)));
        assert_eq!(args::<T>(&argv(&["t", "--bogus"])).err(), Some(ExitCode::from(2)));
    }

    #[test]
    fn issue_17_runtimes_have_their_thread_counts() {
        let rt = runtime(Threads::Two).expect("runtime");
        assert_eq!(rt.metrics().num_workers(), 2);
        let rt = runtime(Threads::Current).expect("runtime");
        assert_eq!(rt.metrics().num_workers(), 1);
    }
}
