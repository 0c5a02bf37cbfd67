//! `mmocic ivp eval | solve | zaic` (cli.md, "IvP functions").
//!
//! * `eval FUNC [POINT ...]`: point evaluation of an encoded IvP function (its own value, not
//!   multiplied by its priority weight); with no POINT, every grid point as CSV.
//! * `solve FILE`: solve the problem made of the encoded functions in FILE (one per line, in
//!   that order, as the helm adds them) and print the decision as JSON.
//! * `zaic ...`: build a ZAIC function and print its encoding (see [`zaic`]).

use crate::setup;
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
pub(crate) fn run(args: &[String]) -> anyhow::Result<ExitCode> {
    // `zaic` parses its own arguments (including its own --help).
    if args.get(1).map(String::as_str) == Some("zaic") {
        return zaic(&args[1..]);
    }
    let cli = match setup::args::<Cli>(args) {
        Ok(c) => c,
        Err(code) => return Ok(code),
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
        for (p, text) in pts.iter().zip(points) {
            let v = f.eval(p);
            if !v.is_finite() {
                // A NaN or infinite value is no answer (e.g. a weight that overflowed).
                bail!("the function's value at point {text} is {v}, not a finite number");
            }
            writeln!(out, "{v}")?;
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
            let v = f.eval(&p);
            if !v.is_finite() {
                out.flush()?;
                bail!("the function's value at point {p:?} is {v}, not a finite number");
            }
            line.push_str(&v.to_string());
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
    if !d.utility.is_finite() || d.values.iter().any(|v| !v.is_finite()) {
        bail!(
            "{}: the solution is not finite (utility {}, values {:?})",
            file.display(),
            d.utility,
            d.values
        );
    }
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
    use std::collections::BTreeMap;

    use ivp_functions::builders::{ZaicHdg, ZaicHeq, ZaicLeq, ZaicPeak, ZaicSpd};
    use ivp_functions::{encode, IvPDomain};

    const HELP: &str = "\
usage: mmocic ivp zaic peak|hdg|spd|leq|heq --domain DOMAIN [KEY=VALUE ...]

Build a MOOS-IvP ZAIC function and print its IvP function string encoding.

DOMAIN: helm form `name:low:high:points` (or `name:low:high:delta=D`), or the
MOOS-IvP domain string `name,low,high,points[:name,low,high,points...]`.
--domain may be repeated; with several variables give `var=NAME`.

keys (MOOS-IvP setter names; defaults as in MOOS-IvP):
  peak: summit peakwidth basewidth summitdelta minutil maxutil value_wrap summit_insist
  hdg:  summit lowdelta highdelta lowdelta_util highdelta_util lminutil hminutil maxutil
  spd:  med_spd low_spd hgh_spd low_spd_util hgh_spd_util min_spd_util max_spd_util max_util
        (also medspd lowspd hghspd lowspd_util hghspd_util)
  leq, heq: summit basewidth summit_delta (or summitdelta) minutil maxutil
  all:  var=NAME (decision variable)  pwt=W (priority weight, default 10)
";

    let mut kind: Option<&str> = None;
    let mut domain = IvPDomain::new();
    let mut have_domain = false;
    let mut kv: BTreeMap<String, String> = BTreeMap::new();
    let mut it = args.iter().skip(1);
    while let Some(a) = it.next() {
        let a = a.as_str();
        if a == "--help" || a == "-h" {
            print!("{HELP}");
            return Ok(ExitCode::SUCCESS);
        }
        let dom_text = if a == "--domain" {
            Some(it.next().context("--domain needs a value")?.as_str())
        } else {
            a.strip_prefix("--domain=")
        };
        if let Some(text) = dom_text {
            if text.contains(',') {
                let d = IvPDomain::from_moos_string(text)
                    .with_context(|| format!("--domain '{text}'"))?;
                for v in d.vars() {
                    domain
                        .add_var(v.name(), v.low(), v.high(), v.points())
                        .with_context(|| format!("--domain '{text}'"))?;
                }
            } else {
                domain.add_helm_entry(text).with_context(|| format!("--domain '{text}'"))?;
            }
            have_domain = true;
            continue;
        }
        if a.starts_with('-') {
            bail!("unknown option '{a}' (see mmocic ivp zaic --help)");
        }
        if let Some((k, v)) = a.split_once('=') {
            let k = k.trim().to_lowercase();
            if kv.insert(k.clone(), v.trim().to_string()).is_some() {
                bail!("parameter '{k}' given twice");
            }
            continue;
        }
        if kind.is_some() {
            bail!("unexpected argument '{a}' (parameters are KEY=VALUE)");
        }
        kind = Some(a);
    }
    let Some(kind) = kind else {
        eprint!("{HELP}");
        return Ok(ExitCode::from(2));
    };
    if !have_domain {
        bail!("--domain is required");
    }

    let var = match kv.remove("var") {
        Some(v) => v,
        None if domain.size() == 1 => domain.var_name(0).to_string(),
        None => bail!(
            "the domain has {} variables ({}); say which one with var=NAME",
            domain.size(),
            domain.to_short_string()
        ),
    };
    let pwt = take(&mut kv, &["pwt"])?;
    let flag = |kv: &mut BTreeMap<String, String>, n: &str| -> anyhow::Result<Option<bool>> {
        match kv.remove(n) {
            None => Ok(None),
            Some(v) => match v.to_lowercase().as_str() {
                "true" => Ok(Some(true)),
                "false" => Ok(Some(false)),
                _ => bail!("{n}={v}: expected true or false"),
            },
        }
    };

    let mut f = match kind {
        "peak" => {
            let mut z = ZaicPeak::new(&domain, &var)?;
            let c = *z.component(0).context("ZAIC_PEAK has no component")?;
            let summit = take(&mut kv, &["summit"])?;
            let pw = take(&mut kv, &["peakwidth"])?;
            let bw = take(&mut kv, &["basewidth"])?;
            let sd = take(&mut kv, &["summitdelta"])?;
            let min = take(&mut kv, &["minutil"])?;
            let max = take(&mut kv, &["maxutil"])?;
            let wrap = flag(&mut kv, "value_wrap")?;
            let insist = flag(&mut kv, "summit_insist")?;
            ensure_no_unknown(&kv, kind)?;
            // MOOS-IvP setter order: summit, base width, peak width, min/max util, delta.
            z.set_summit(summit.unwrap_or(c.summit), 0)?;
            z.set_base_width(bw.unwrap_or(c.basewidth), 0)?;
            z.set_peak_width(pw.unwrap_or(c.peakwidth), 0)?;
            z.set_min_max_util(min.unwrap_or(c.minutil), max.unwrap_or(c.maxutil), 0)?;
            z.set_summit_delta(sd.unwrap_or(c.summitdelta), 0)?;
            if let Some(w) = wrap {
                z.set_value_wrap(w);
            }
            if let Some(i) = insist {
                z.set_summit_insist(i);
            }
            z.extract()?
        }
        "hdg" => {
            let mut z = ZaicHdg::new(&domain, &var)?;
            let vals = [
                take(&mut kv, &["summit"])?.unwrap_or(0.0),
                take(&mut kv, &["lowdelta"])?.unwrap_or(0.0),
                take(&mut kv, &["highdelta"])?.unwrap_or(0.0),
                take(&mut kv, &["lowdelta_util"])?.unwrap_or(50.0),
                take(&mut kv, &["highdelta_util"])?.unwrap_or(50.0),
                take(&mut kv, &["lminutil"])?.unwrap_or(0.0),
                take(&mut kv, &["hminutil"])?.unwrap_or(0.0),
                take(&mut kv, &["maxutil"])?.unwrap_or(100.0),
            ];
            ensure_no_unknown(&kv, kind)?;
            let [s, ld, hd, lu, hu, lm, hm, mx] = vals;
            z.set_params(s, ld, hd, lu, hu, lm, hm, mx)?;
            z.extract()?
        }
        "spd" => {
            let mut z = ZaicSpd::new(&domain, &var)?;
            let ix = domain.index_of(&var).unwrap_or(0);
            let (lo, hi) = (domain.low(ix), domain.high(ix));
            let vals = [
                take(&mut kv, &["med_spd", "medspd"])?.unwrap_or(0.0),
                take(&mut kv, &["low_spd", "lowspd"])?.unwrap_or(lo),
                take(&mut kv, &["hgh_spd", "hghspd"])?.unwrap_or(hi),
                take(&mut kv, &["low_spd_util", "lowspd_util"])?.unwrap_or(0.0),
                take(&mut kv, &["hgh_spd_util", "hghspd_util"])?.unwrap_or(0.0),
                take(&mut kv, &["min_spd_util"])?.unwrap_or(0.0),
                take(&mut kv, &["max_spd_util"])?.unwrap_or(0.0),
                take(&mut kv, &["max_util", "maxutil"])?.unwrap_or(100.0),
            ];
            ensure_no_unknown(&kv, kind)?;
            let [m, l, h, lu, hu, mn, mxs, mx] = vals;
            // The return value only says whether an adjustment was made (MOOS-IvP semantics).
            let _adjusted = z.set_params(m, l, h, lu, hu, mn, mxs, mx)?;
            z.extract()?
        }
        "leq" | "heq" => {
            let summit = take(&mut kv, &["summit"])?.unwrap_or(0.0);
            let bw = take(&mut kv, &["basewidth"])?.unwrap_or(0.0);
            let sd = take(&mut kv, &["summit_delta", "summitdelta"])?.unwrap_or(0.0);
            let min = take(&mut kv, &["minutil"])?.unwrap_or(0.0);
            let max = take(&mut kv, &["maxutil"])?.unwrap_or(100.0);
            ensure_no_unknown(&kv, kind)?;
            if kind == "leq" {
                let mut z = ZaicLeq::new(&domain, &var)?;
                z.set_summit(summit)?;
                z.set_basewidth(bw)?;
                z.set_summit_delta(sd)?;
                z.set_min_max_util(min, max)?;
                z.extract()?
            } else {
                let mut z = ZaicHeq::new(&domain, &var)?;
                z.set_summit(summit)?;
                z.set_basewidth(bw)?;
                z.set_summit_delta(sd)?;
                z.set_min_max_util(min, max)?;
                z.extract()?
            }
        }
        other => bail!("unknown ZAIC kind '{other}' (peak, hdg, spd, leq or heq)"),
    };
    if let Some(w) = pwt {
        if w < 0.0 {
            bail!("pwt={w}: must not be negative");
        }
        f.set_pwt(w);
    }
    println!("{}", encode(&f)?);
    return Ok(ExitCode::SUCCESS);

    /// Take a numeric key (the first of its aliases present), so leftovers are unknown keys.
    fn take(kv: &mut BTreeMap<String, String>, names: &[&str]) -> anyhow::Result<Option<f64>> {
        for n in names {
            if let Some(v) = kv.remove(*n) {
                let x: f64 = v.parse().with_context(|| format!("{n}={v}: not a number"))?;
                if !x.is_finite() {
                    bail!("{n}={v}: not a finite number");
                }
                return Ok(Some(x));
            }
        }
        Ok(None)
    }

    fn ensure_no_unknown(kv: &BTreeMap<String, String>, kind: &str) -> anyhow::Result<()> {
        if let Some(k) = kv.keys().next() {
            bail!("unknown parameter '{k}' for zaic {kind} (see mmocic ivp zaic --help)");
        }
        Ok(())
    }
}
