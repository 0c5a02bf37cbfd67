//! `mmocic alog grep | clip | csv | info`: aloggrep / alogclip / alogscan-like tools over
//! [`crate::alog`], streaming (one line in memory, plus per-variable counters for `info`).

use std::collections::BTreeMap;
use std::io::{self, BufRead, Write};

use crate::alog::{AlogEntry, AlogItem, AlogReader, BANNER_RULE};

/// `*` (any run) and `?` (one character) over a whole name.
pub fn glob(pattern: &str, text: &str) -> bool {
    let (p, t) = (pattern.as_bytes(), text.as_bytes());
    let (mut i, mut j) = (0usize, 0usize);
    let mut star: Option<(usize, usize)> = None;
    while j < t.len() {
        if i < p.len() && (p[i] == b'?' || p[i] == t[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == b'*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == b'*')
}

/// What `grep` keeps.
#[derive(Debug, Clone, Default)]
pub struct GrepFilter {
    /// Patterns matched against the variable or the source (aloggrep's plain terms).
    pub either: Vec<String>,
    /// Patterns matched against the variable only.
    pub vars: Vec<String>,
    /// Patterns matched against the source (without `:AUX`) only.
    pub srcs: Vec<String>,
    /// Print only the values.
    pub values_only: bool,
    /// Leave the `%%` header out.
    pub no_header: bool,
}

impl GrepFilter {
    /// Whether the entry is kept: every given kind of filter matches (plain terms on the
    /// variable or the source, `--var` on the variable, `--src` on the source); nothing is
    /// kept when no filter is given.
    pub fn keeps(&self, e: &AlogEntry) -> bool {
        let src = e.src.split(':').next().unwrap_or("");
        let any = |ps: &[String], s: &str| ps.iter().any(|p| glob(p, s));
        if self.either.is_empty() && self.vars.is_empty() && self.srcs.is_empty() {
            return false;
        }
        (self.either.is_empty() || any(&self.either, &e.var) || any(&self.either, src))
            && (self.vars.is_empty() || any(&self.vars, &e.var))
            && (self.srcs.is_empty() || any(&self.srcs, src))
    }
}

/// Counts of a tool run.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ToolCounts {
    /// Postings read.
    pub read: u64,
    /// Postings written.
    pub written: u64,
    /// Lines that were not postings (reported on stderr by the command).
    pub problems: u64,
}

fn write_header<R: BufRead>(r: &AlogReader<R>, out: &mut dyn Write) -> io::Result<()> {
    let h = r.header();
    if h.logstart.is_none() && h.log_file.is_empty() {
        return Ok(());
    }
    writeln!(out, "{BANNER_RULE}")?;
    writeln!(out, "%% LOG FILE:       {}", h.log_file)?;
    writeln!(out, "%% FILE OPENED ON  {}", h.opened_on)?;
    if let Some(t) = h.logstart {
        writeln!(out, "%% LOGSTART        {t:>20.5}")?;
    }
    if h.datatype_marking {
        writeln!(out, "%% DATATYPE MARKING ON")?;
    }
    writeln!(out, "{BANNER_RULE}")
}

fn each<R: BufRead>(
    r: AlogReader<R>,
    counts: &mut ToolCounts,
    problems: &mut dyn FnMut(&str),
    mut f: impl FnMut(&AlogEntry) -> io::Result<bool>,
) -> io::Result<()> {
    for item in r {
        match item? {
            AlogItem::Entry(e) => {
                counts.read += 1;
                if f(&e)? {
                    counts.written += 1;
                }
            }
            AlogItem::Problem(p) => {
                counts.problems += 1;
                problems(&p.to_string());
            }
        }
    }
    Ok(())
}

/// aloggrep: the header and the matching lines as they are (or only their values).
pub fn grep<R: BufRead>(
    r: AlogReader<R>,
    filter: &GrepFilter,
    out: &mut dyn Write,
    problems: &mut dyn FnMut(&str),
) -> io::Result<ToolCounts> {
    let mut c = ToolCounts::default();
    if !filter.no_header && !filter.values_only {
        write_header(&r, out)?;
    }
    each(r, &mut c, problems, |e| {
        if !filter.keeps(e) {
            return Ok(false);
        }
        if filter.values_only {
            out.write_all(&e.value)?;
        } else {
            out.write_all(&e.raw)?;
        }
        out.write_all(b"\n")?;
        Ok(true)
    })?;
    out.flush()?;
    Ok(c)
}

/// alogclip: the header and the lines with `tmin <= time <= tmax` (times since LOGSTART).
pub fn clip<R: BufRead>(
    r: AlogReader<R>,
    tmin: f64,
    tmax: f64,
    out: &mut dyn Write,
    problems: &mut dyn FnMut(&str),
) -> io::Result<ToolCounts> {
    let mut c = ToolCounts::default();
    write_header(&r, out)?;
    each(r, &mut c, problems, |e| {
        if e.time < tmin || e.time > tmax {
            return Ok(false);
        }
        out.write_all(&e.raw)?;
        out.write_all(b"\n")?;
        Ok(true)
    })?;
    out.flush()?;
    Ok(c)
}

fn csv_field(v: &str) -> String {
    if v.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", v.replace('"', "\"\""))
    } else {
        v.to_string()
    }
}

/// A CSV of chosen variables: `time,VAR1,VAR2,...`, one row per posting of any of them, each
/// column holding that variable's latest value (empty before its first posting).
pub fn csv<R: BufRead>(
    r: AlogReader<R>,
    vars: &[String],
    out: &mut dyn Write,
    problems: &mut dyn FnMut(&str),
) -> io::Result<ToolCounts> {
    let mut c = ToolCounts::default();
    let mut last: Vec<String> = vec![String::new(); vars.len()];
    let head: Vec<String> = vars.iter().map(|v| csv_field(v)).collect();
    writeln!(out, "time,{}", head.join(","))?;
    each(r, &mut c, problems, |e| {
        let Some(k) = vars.iter().position(|v| *v == e.var) else { return Ok(false) };
        last[k] = csv_field(&e.value_str());
        writeln!(out, "{},{}", e.time_text, last.join(","))?;
        Ok(true)
    })?;
    out.flush()?;
    Ok(c)
}

/// One variable's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct VarInfo {
    /// Number of postings.
    pub count: u64,
    /// Total bytes of their values.
    pub chars: u64,
    /// Time of the earliest posting (s since LOGSTART).
    pub first: f64,
    /// Time of the latest posting.
    pub last: f64,
    /// The sources that posted it, in order of first appearance.
    pub sources: Vec<String>,
}

/// What `info` finds in a file.
#[derive(Debug, Clone, PartialEq)]
pub struct AlogInfo {
    /// The header's `LOGSTART`, if any.
    pub logstart: Option<f64>,
    /// Number of postings.
    pub postings: u64,
    /// Number of lines that were not postings.
    pub problems: u64,
    /// Time of the earliest posting, if any (s since LOGSTART).
    pub first: Option<f64>,
    /// Time of the latest posting, if any.
    pub last: Option<f64>,
    /// Per-variable summaries, by name.
    pub vars: BTreeMap<String, VarInfo>,
    /// The last line had no newline (the file was cut or is still being written).
    pub cut: bool,
}

/// alogscan-like summary: variables with counts, characters, time range and sources.
pub fn info<R: BufRead>(r: AlogReader<R>) -> io::Result<AlogInfo> {
    let mut i = AlogInfo {
        logstart: r.header().logstart,
        postings: 0,
        problems: 0,
        first: None,
        last: None,
        vars: BTreeMap::new(),
        cut: false,
    };
    for item in r {
        match item? {
            AlogItem::Problem(_) => i.problems += 1,
            AlogItem::Entry(e) => {
                i.postings += 1;
                i.cut = !e.complete;
                i.first = Some(i.first.map_or(e.time, |f: f64| f.min(e.time)));
                i.last = Some(i.last.map_or(e.time, |l: f64| l.max(e.time)));
                let v = i.vars.entry(e.var.clone()).or_insert(VarInfo {
                    count: 0,
                    chars: 0,
                    first: e.time,
                    last: e.time,
                    sources: Vec::new(),
                });
                v.count += 1;
                v.chars += e.value.len() as u64;
                v.first = v.first.min(e.time);
                v.last = v.last.max(e.time);
                if !v.sources.contains(&e.src) {
                    v.sources.push(e.src.clone());
                }
            }
        }
    }
    Ok(i)
}

impl AlogInfo {
    /// The printed summary (cli.md `mmocic alog info`).
    pub fn render(&self, name: &str) -> String {
        let mut s = String::new();
        let range = match (self.first, self.last) {
            (Some(a), Some(b)) => format!("{a:.3} .. {b:.3} s ({:.3} s)", b - a),
            _ => "none".to_string(),
        };
        s.push_str(&format!("file: {name}\n"));
        match self.logstart {
            Some(t) => s.push_str(&format!("logstart: {t:.5}\n")),
            None => s.push_str("logstart: none\n"),
        }
        s.push_str(&format!("postings: {}\n", self.postings));
        s.push_str(&format!("variables: {}\n", self.vars.len()));
        s.push_str(&format!("time range: {range}\n"));
        if self.problems > 0 {
            s.push_str(&format!("lines that are not postings: {}\n", self.problems));
        }
        if self.cut {
            s.push_str("the last line is cut (no newline)\n");
        }
        let w = self.vars.keys().map(|k| k.len()).max().unwrap_or(8).max(8);
        s.push_str(&format!(
            "\n{:<w$}  {:>8}  {:>10}  {:>10}  {:>10}  sources\n",
            "variable", "lines", "chars", "first", "last"
        ));
        for (k, v) in &self.vars {
            s.push_str(&format!(
                "{:<w$}  {:>8}  {:>10}  {:>10.3}  {:>10.3}  {}\n",
                k,
                v.count,
                v.chars,
                v.first,
                v.last,
                v.sources.join(",")
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alog::{AlogValue, AlogWriter};

    fn sample() -> Vec<u8> {
        let mut w = AlogWriter::new(Vec::new());
        w.write_header("./s.alog", "Thu Jan  1 00:00:00 1970", 100.0).unwrap();
        w.write_entry(1.0, "NAV_X", "uSimMarineV22", AlogValue::Double(1.0)).unwrap();
        w.write_entry(1.0, "NAV_Y", "uSimMarineV22", AlogValue::Double(2.0)).unwrap();
        w.write_entry(2.0, "DESIRED_SPEED", "pHelmIvP", AlogValue::Double(1.5)).unwrap();
        w.write_entry(3.0, "NODE_REPORT", "pNodeReporter", AlogValue::Str("NAME=a,X=1,Y=2"))
            .unwrap();
        w.write_entry(4.0, "NAV_X", "uSimMarineV22", AlogValue::Double(3.0)).unwrap();
        w.into_inner().unwrap()
    }

    fn rd(b: &[u8]) -> AlogReader<&[u8]> {
        AlogReader::new(b).unwrap()
    }

    #[test]
    fn globs() {
        assert!(glob("NAV_*", "NAV_X"));
        assert!(glob("*", ""));
        assert!(glob("N?V_X", "NAV_X"));
        assert!(!glob("NAV_", "NAV_X"));
        assert!(glob("*_X", "NAV_X"));
    }

    #[test]
    fn grep_by_variable_or_source() {
        let b = sample();
        let mut out = Vec::new();
        let f =
            GrepFilter { either: vec!["NAV_X".into(), "pHelmIvP".into()], ..Default::default() };
        let c = grep(rd(&b), &f, &mut out, &mut |_| {}).unwrap();
        assert_eq!((c.read, c.written), (5, 3));
        let s = String::from_utf8(out).unwrap();
        assert!(s.starts_with(BANNER_RULE));
        assert!(s.contains("%% LOGSTART                   100.00000\n"));
        let body: Vec<&str> = s.lines().filter(|l| !l.starts_with('%')).collect();
        assert_eq!(body.len(), 3);
        assert!(body[0].starts_with("1.00000         NAV_X"));
        assert!(body[1].contains("DESIRED_SPEED"));
        // The lines are the file's bytes.
        let orig = String::from_utf8(b.clone()).unwrap();
        assert!(body.iter().all(|l| orig.contains(&format!("{l}\n"))));

        let f = GrepFilter {
            srcs: vec!["uSim*".into()],
            vars: vec!["*_Y".into()],
            values_only: true,
            ..Default::default()
        };
        let mut out = Vec::new();
        grep(rd(&b), &f, &mut out, &mut |_| {}).unwrap();
        assert_eq!(String::from_utf8(out).unwrap(), "2.00000\n");
    }

    #[test]
    fn clip_keeps_a_time_window() {
        let b = sample();
        let mut out = Vec::new();
        let c = clip(rd(&b), 2.0, 3.0, &mut out, &mut |_| {}).unwrap();
        assert_eq!(c.written, 2);
        let s = String::from_utf8(out).unwrap();
        let items: Vec<_> = rd(s.as_bytes()).map(|i| i.unwrap()).collect();
        assert_eq!(items.len(), 2);
    }

    #[test]
    fn csv_carries_latest_values() {
        let b = sample();
        let mut out = Vec::new();
        let vars = vec!["NAV_X".to_string(), "NODE_REPORT".to_string()];
        csv(rd(&b), &vars, &mut out, &mut |_| {}).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "time,NAV_X,NODE_REPORT\n1.00000,1.00000,\n3.00000,1.00000,\"NAME=a,X=1,Y=2\"\n\
             4.00000,3.00000,\"NAME=a,X=1,Y=2\"\n"
        );
    }

    #[test]
    fn info_summarises() {
        let b = sample();
        let i = info(rd(&b)).unwrap();
        assert_eq!(i.postings, 5);
        assert_eq!(i.vars.len(), 4);
        assert_eq!(i.vars["NAV_X"].count, 2);
        assert_eq!((i.first, i.last), (Some(1.0), Some(4.0)));
        let text = i.render("s.alog");
        assert!(text.contains("postings: 5\nvariables: 4\ntime range: 1.000 .. 4.000 s (3.000 s)"));
        assert!(text.contains("NAV_X"));
    }
}
