//! `mmocic ivp eval | solve | zaic` (cli.md, "IvP functions").

use std::process::ExitCode;

pub fn run(_args: &[String]) -> anyhow::Result<ExitCode> {
    anyhow::bail!("not available in this build yet")
}
