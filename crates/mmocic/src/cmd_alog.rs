//! `mmocic alog grep|clip|csv|info FILE ...` (cli.md "Mission logs"): aloggrep, alogclip, a
//! CSV of chosen variables and an alogscan-like summary, over [`mission_files::alog_tools`].
//!
//! * `grep FILE TERM... [--var V]... [--src S]... [--values-only] [--no-header]`: lines
//!   whose variable or source matches a TERM (`*`, `?` wildcards), narrowed by `--var` /
//!   `--src`; the header and the lines as they are in FILE.
//! * `clip FILE TMIN TMAX`: the header and the lines with TMIN <= time <= TMAX.
//! * `csv FILE VAR...`: `time,VAR...` with each variable's latest value per row.
//! * `info FILE`: variables, counts, characters, time range, sources.
//!
//! Lines that are not postings are counted and reported on stderr (`FILE:LINE: ...`), never
//! dropped silently; the output goes to stdout.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::Path;
use std::process::ExitCode;

use anyhow::{bail, Context};
use mission_files::alog::AlogReader;
use mission_files::alog_tools::{self, GrepFilter};

const HELP: &str = "mmocic alog: tools for .alog files (pLogger's format)\n\n\
usage:\n  \
mmocic alog grep FILE TERM... [--var V]... [--src S]... [--values-only] [--no-header]\n  \
mmocic alog clip FILE TMIN TMAX\n  \
mmocic alog csv  FILE VAR...\n  \
mmocic alog info FILE\n\n\
grep keeps the lines whose variable or source matches a TERM (wildcards * and ?), narrowed by\n\
--var (variable) and --src (source); clip keeps TMIN <= time <= TMAX (seconds since LOGSTART);\n\
csv prints time and each VAR's latest value at every posting of one of them; info summarises\n\
the variables (lines, characters, first and last time, sources).\n";

fn open(path: &str) -> anyhow::Result<AlogReader<BufReader<File>>> {
    let f = File::open(path).with_context(|| format!("{path}: cannot open"))?;
    AlogReader::new(BufReader::with_capacity(1 << 16, f))
        .with_context(|| format!("{path}: cannot read"))
}

fn time_arg(s: &str, what: &str) -> anyhow::Result<f64> {
    s.parse::<f64>()
        .ok()
        .filter(|t| !t.is_nan())
        .with_context(|| format!("{what} {s:?} is not a number of seconds"))
}

/// Entry point; `args[0]` is "alog".
pub(crate) fn alog(args: &[String]) -> anyhow::Result<ExitCode> {
    let rest: Vec<&str> = args.iter().skip(1).map(String::as_str).collect();
    let Some((&cmd, rest)) = rest.split_first() else {
        eprint!("{HELP}");
        return Ok(ExitCode::from(2));
    };
    if matches!(cmd, "--help" | "-h" | "help") {
        print!("{HELP}");
        return Ok(ExitCode::SUCCESS);
    }
    let Some((&file, rest)) = rest.split_first() else {
        bail!("mmocic alog {cmd}: a FILE is required (see mmocic alog --help)");
    };
    let name = Path::new(file).display().to_string();
    let mut problems = |p: &str| eprintln!("{name}:{}", p.strip_prefix("line ").unwrap_or(p));
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let counts = match cmd {
        "grep" => {
            let mut f = GrepFilter::default();
            let mut it = rest.iter();
            while let Some(&a) = it.next() {
                match a {
                    "--var" => f.vars.push(it.next().context("--var needs a pattern")?.to_string()),
                    "--src" => f.srcs.push(it.next().context("--src needs a pattern")?.to_string()),
                    "--values-only" => f.values_only = true,
                    "--no-header" => f.no_header = true,
                    x if x.starts_with("--") => bail!("mmocic alog grep: unknown option {x}"),
                    x => f.either.push(x.to_string()),
                }
            }
            if f.either.is_empty() && f.vars.is_empty() && f.srcs.is_empty() {
                bail!("mmocic alog grep: give at least one TERM, --var or --src");
            }
            alog_tools::grep(open(file)?, &f, &mut out, &mut problems)
        }
        "clip" => {
            let [a, b] = rest else { bail!("usage: mmocic alog clip FILE TMIN TMAX") };
            let (tmin, tmax) = (time_arg(a, "TMIN")?, time_arg(b, "TMAX")?);
            if tmin > tmax {
                bail!("mmocic alog clip: TMIN {tmin} is after TMAX {tmax}");
            }
            alog_tools::clip(open(file)?, tmin, tmax, &mut out, &mut problems)
        }
        "csv" => {
            if rest.is_empty() {
                bail!("usage: mmocic alog csv FILE VAR...");
            }
            let vars: Vec<String> = rest.iter().map(|s| s.to_string()).collect();
            alog_tools::csv(open(file)?, &vars, &mut out, &mut problems)
        }
        "info" => {
            if let Some(x) = rest.first() {
                bail!("mmocic alog info: unexpected argument {x}");
            }
            let i = alog_tools::info(open(file)?).with_context(|| format!("{name}: reading"))?;
            use std::io::Write as _;
            out.write_all(i.render(&name).as_bytes())?;
            out.flush()?;
            return Ok(ExitCode::SUCCESS);
        }
        other => bail!("mmocic alog: unknown tool '{other}' (grep, clip, csv, info)"),
    }
    .with_context(|| format!("{name}: reading"))?;
    if counts.problems > 0 {
        eprintln!("{name}: {} lines were not postings", counts.problems);
    }
    Ok(ExitCode::SUCCESS)
}
