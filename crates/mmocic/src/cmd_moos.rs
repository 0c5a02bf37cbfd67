//! `mmocic db | poke | scope | bench-db` (cli.md, "MOOS plumbing").

use std::process::ExitCode;

pub fn db(_args: &[String]) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not available in this build yet")
}

pub fn poke(_args: &[String]) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not available in this build yet")
}

pub fn scope(_args: &[String]) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not available in this build yet")
}

pub fn bench_db(_args: &[String]) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not available in this build yet")
}
