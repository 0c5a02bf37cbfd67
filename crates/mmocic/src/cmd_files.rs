//! `mmocic check | nsplug` (cli.md, "Mission files").

use std::process::ExitCode;

pub fn check(_args: &[String]) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not available in this build yet")
}

pub fn nsplug(_args: &[String]) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not available in this build yet")
}
