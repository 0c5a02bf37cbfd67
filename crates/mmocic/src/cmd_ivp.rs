//! `mmocic ivp eval | solve | zaic` (cli.md, "IvP functions").
//!
//! * `eval FUNC [POINT ...]`: point evaluation of an encoded IvP function (its own value, not
//!   multiplied by its priority weight); with no POINT, every grid point as CSV.
//! * `solve FILE`: solve the problem made of the encoded functions in FILE (one per line, in
//!   that order, as the helm adds them) and print the decision as JSON.
//! * `zaic ...`: build a ZAIC function and print its encoding (see [`zaic`]).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};
use ivp_functions::{decode, IvPFunction, IvPProblem};

#[derive(Parser, Debug)]
#[command(
    name = "mmocic ivp",
    bin_name = "mmocic ivp",
    about = "IvP function tools: eval, solve, zaic"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Evaluate an encoded IvP function at grid points (domain indices).
    Eval {
        /// The function in MOOS-IvP's string encoding (H,...,D,...,G,...,F,...).
        func: String,
        /// Comma-separated domain indices in the function's own domain order, e.g. `350,15`.
        /// Without any, every grid point is printed as CSV `i0,i1,...,value`.
        points: Vec<String>,
    },
    /// Solve the IvP problem of the encoded functions in FILE (one per line).
    Solve {
        /// File with one encoded function per line (blank lines are ignored).
        file: PathBuf,
    },
    /// Build a ZAIC function and print its encoding:
    /// `zaic peak|hdg|spd|leq|heq --domain DOMAIN KEY=VALUE ...`.
    Zaic,
}

/// Entry point; `args[0]` is "ivp".
pub fn run(args: &[String]) -> anyhow::Result<ExitCode> {
    // `zaic` parses its own arguments (including its own --help).
    if args.get(1).map(String::as_str) == Some("zaic") {
        return zaic(&args[1..]);
    }
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = e.exit_code();
            let _ = e.print();
            return Ok(if code == 0 { ExitCode::SUCCESS } else { ExitCode::from(2) });
        }
    };
    match cli.cmd {
        Cmd::Eval { func, points } => eval(&func, &points),
        Cmd::Solve { file } => solve(&file),
        Cmd::Zaic => zaic(&args[1..]),
    }
}

fn parse_point(f: &IvPFunction, text: &str) -> anyhow::Result<Vec<i32>> {
    let dom = f.domain();
    let fields: Vec<&str> = text.split(',').collect();
    if fields.len() != dom.size() {
        bail!(
            "point '{text}': {} indices given, the function's domain ({}) has {}",
            fields.len(),
            dom.to_short_string(),
            dom.size()
        );
    }
    let mut p = Vec::with_capacity(fields.len());
    for (d, s) in fields.iter().enumerate() {
        let v: i64 = s.trim().parse().with_context(|| {
            format!("point '{text}': index '{s}' for {} is not an integer", dom.var_name(d))
        })?;
        if v < 0 || v >= i64::from(dom.points(d)) {
            bail!(
                "point '{text}': index {v} for {} is outside 0..={}",
                dom.var_name(d),
                dom.points(d).saturating_sub(1)
            );
        }
        p.push(v as i32);
    }
    Ok(p)
}

fn eval(func: &str, points: &[String]) -> anyhow::Result<ExitCode> {
    let f = decode(func.trim()).context("cannot decode FUNC")?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    if !points.is_empty() {
        // Validate every point before printing anything.
        let pts = points.iter().map(|p| parse_point(&f, p)).collect::<anyhow::Result<Vec<_>>>()?;
        for p in pts {
            writeln!(out, "{}", f.eval(&p))?;
        }
    } else {
        let dom = f.domain();
        let dim = dom.size();
        let total: u64 = (0..dim).map(|d| u64::from(dom.points(d))).product();
        let mut p = vec![0i32; dim];
        let mut line = String::new();
        for mut idx in 0..total {
            for d in (0..dim).rev() {
                let np = u64::from(dom.points(d));
                p[d] = (idx % np) as i32;
                idx /= np;
            }
            line.clear();
            for x in &p {
                line.push_str(&x.to_string());
                line.push(',');
            }
            line.push_str(&f.eval(&p).to_string());
            writeln!(out, "{line}")?;
        }
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

fn solve(file: &PathBuf) -> anyhow::Result<ExitCode> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let mut problem = IvPProblem::new();
    let mut count = 0usize;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let f = decode(line).with_context(|| format!("{}:{}", file.display(), i + 1))?;
        count += 1;
        problem.add_function(f);
    }
    if count == 0 {
        bail!("{}: no encoded function found", file.display());
    }
    let d = problem.solve().context("solve failed")?;
    let mut s = String::from("{\"point\": [");
    for (i, x) in d.point.iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&x.to_string());
    }
    s.push_str("], \"values\": {");
    for (i, v) in d.domain.vars().iter().enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&serde_json::to_string(v.name())?);
        s.push_str(": ");
        s.push_str(&serde_json::to_string(&d.values[i])?);
    }
    s.push_str("}, \"utility\": ");
    s.push_str(&serde_json::to_string(&d.utility)?);
    s.push('}');
    println!("{s}");
    Ok(ExitCode::SUCCESS)
}

/// `mmocic ivp zaic ...`; `args[0]` is "zaic". Owned by the builders engineer: replace this
/// function's body.
fn zaic(args: &[String]) -> anyhow::Result<ExitCode> {
    let _ = args;
    bail!("zaic: not available yet")
}
