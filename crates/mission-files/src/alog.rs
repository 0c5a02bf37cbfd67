//! `.alog` files: the asynchronous log pLogger writes, and a streaming reader for it.
//!
//! The format, as pLogger (core-moos / essential-moos `CMOOSLogger`) writes it:
//!
//! ```text
//! %%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%     (59 '%')
//! %% LOG FILE:       ./STEM_D_M_YYYY_____HH_MM_SS/STEM_D_M_YYYY_____HH_MM_SS.alog
//! %% FILE OPENED ON  Wed Dec 31 19:00:00 1969                    (ctime-style date)
//! %% LOGSTART           17515652902.79272                        (app start time, width 20)
//! %%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%
//! TIME            VARIABLE             SOURCE          VALUE ␠
//! ```
//!
//! One line per posting: the time since LOGSTART left-justified in 15 columns with
//! `DoublePrecision` (5) decimals, a blank, the variable left-justified in 20 columns, a blank,
//! the source (with `:AUX` when `LogAuxSrc` is on) left-justified in 15, a blank, the value and a
//! trailing blank. A double value is written fixed with 5 decimals, left-justified in 12 columns; a
//! string as it is. A binary-string posting is written into the `.blog` beside the alog and the
//! alog holds `<MOOS_BINARY>File=ROOT.blog,Offset=N,Bytes=M</MOOS_BINARY>`. Fields longer than
//! their width are not cut, so a reader splits on blanks: time, variable, source, then the rest
//! is the value (blank ends stripped, as MOOS-IvP's `getDataEntry` does).
//!
//! With `MarkDataType = true` the header carries `%% DATATYPE MARKING ON` and values begin with
//! `D:` or `S:`.
//!
//! The folder and file stem pLogger makes: `FILE` (default `MOOSLog`), and with
//! `FileTimeStamp = true` (the default) `STEM_D_M_YYYY_____HH_MM_SS` from the local date (day and
//! month without leading zeros); the alog, the `.moos` copy (`ROOT._moos`, with a banner), the
//! `.ylog`, `.blog` (and `.slog` with `SyncLog`) sit in the folder `PATH/ROOT/`.
//!
//! The reader ([`AlogReader`]) streams line by line with a bounded line buffer and tolerates what
//! real alogs contain: binary bytes in values (kept as bytes), long lines (up to
//! [`MAX_LINE_BYTES`]; longer ones are skipped and reported), CRLF ends, and a file cut mid-line
//! (the last entry is returned with [`AlogEntry::complete`] false).

use std::borrow::Cow;
use std::fmt;
use std::io::{self, BufRead, Write};

/// The banner's rule line: 59 percent signs.
pub const BANNER_RULE: &str = "%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%";

/// pLogger's default number of decimals for times and doubles (`DoublePrecision`).
pub const DEFAULT_DOUBLE_PRECISION: usize = 5;

/// The longest line the reader keeps (64 MiB); a longer line is skipped and reported.
pub const MAX_LINE_BYTES: usize = 64 << 20;

/// The `%%` header of an alog.
#[derive(Debug, Clone, PartialEq)]
pub struct AlogHeader {
    /// The `LOG FILE:` path as written.
    pub log_file: String,
    /// The `FILE OPENED ON` date text as written (ctime style, without the newline).
    pub opened_on: String,
    /// The `LOGSTART` time (MOOS time of the logger's start), if the header had one.
    pub logstart: Option<f64>,
    /// `%% DATATYPE MARKING ON` was present: values carry `D:` / `S:`.
    pub datatype_marking: bool,
}

/// What a value is, when the file says (data-type marking or a `<MOOS_BINARY>` reference).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// Unmarked: a double or a string, the file does not say.
    Unknown,
    /// `D:` marked: a double.
    Double,
    /// `S:` marked: a string.
    String,
    /// A reference into the `.blog` beside the alog.
    BinaryRef,
}

/// One posting read from an alog.
#[derive(Debug, Clone, PartialEq)]
pub struct AlogEntry {
    /// 1-based line number in the file.
    pub line: u64,
    /// Seconds since LOGSTART, as written.
    pub time: f64,
    /// The time field's text as written (for byte-faithful output).
    pub time_text: String,
    /// The variable's name.
    pub var: String,
    /// The posting's source (the app that posted it).
    pub src: String,
    /// The value's bytes, blank ends stripped, the `D:`/`S:` mark removed.
    pub value: Vec<u8>,
    /// What the value is, when the file says.
    pub kind: ValueKind,
    /// The raw line as read, without its line end.
    pub raw: Vec<u8>,
    /// False for a last line with no newline (the file was cut, e.g. a logger still writing).
    pub complete: bool,
}

impl AlogEntry {
    /// The value as text (invalid UTF-8 bytes replaced).
    pub fn value_str(&self) -> Cow<'_, str> {
        String::from_utf8_lossy(&self.value)
    }
    /// The value as a number, if it is one.
    pub fn value_f64(&self) -> Option<f64> {
        if self.kind == ValueKind::String || self.kind == ValueKind::BinaryRef {
            return None;
        }
        std::str::from_utf8(&self.value).ok()?.trim().parse::<f64>().ok()
    }
    /// The `<MOOS_BINARY>` reference (`.blog` file, offset, size) of a binary posting.
    pub fn binary_ref(&self) -> Option<BinaryRef> {
        BinaryRef::parse(&self.value)
    }
}

/// Where a binary posting's bytes are: `<MOOS_BINARY>File=F,Offset=N,Bytes=M</MOOS_BINARY>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BinaryRef {
    /// The `.blog` file name, as written.
    pub file: String,
    /// Byte offset of the posting in the `.blog`.
    pub offset: u64,
    /// Length in bytes.
    pub bytes: u64,
}

impl BinaryRef {
    fn parse(v: &[u8]) -> Option<BinaryRef> {
        let s = std::str::from_utf8(v).ok()?;
        let inner = s.strip_prefix("<MOOS_BINARY>")?.strip_suffix("</MOOS_BINARY>")?;
        let (mut file, mut offset, mut bytes) = (None, None, None);
        for part in inner.split(',') {
            let (k, val) = part.split_once('=')?;
            match k {
                "File" => file = Some(val.to_string()),
                "Offset" => offset = val.parse().ok(),
                "Bytes" => bytes = val.parse().ok(),
                _ => {}
            }
        }
        Some(BinaryRef { file: file?, offset: offset?, bytes: bytes? })
    }
}

impl fmt::Display for BinaryRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "<MOOS_BINARY>File={},Offset={},Bytes={}</MOOS_BINARY>",
            self.file, self.offset, self.bytes
        )
    }
}

/// Something the reader met that is not a posting.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AlogProblem {
    /// 1-based line number in the file.
    pub line: u64,
    /// What is wrong with the line.
    pub message: String,
}

impl fmt::Display for AlogProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

/// One item of the stream: a posting, or a line that is not one (kept going past it).
#[derive(Debug, Clone, PartialEq)]
pub enum AlogItem {
    /// A posting.
    Entry(AlogEntry),
    /// A line that is not a posting.
    Problem(AlogProblem),
}

/// Errors of the alog reader and writer.
#[derive(Debug, thiserror::Error)]
pub enum AlogError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file (or `<stdout>`).
        path: String,
        /// The I/O error.
        #[source]
        source: io::Error,
    },
}

/// A streaming alog reader over any [`BufRead`]: the header is read on construction, then each
/// [`Iterator::next`] gives one posting or one problem. Memory is one line.
pub struct AlogReader<R> {
    input: R,
    header: AlogHeader,
    line_no: u64,
    buf: Vec<u8>,
    /// A posting line met while reading the header (no `%%` lines at the top).
    pending: Option<(Vec<u8>, bool)>,
    done: bool,
    /// The posting read ahead (its value may continue on the next lines).
    held: Option<AlogEntry>,
    /// The raw bytes of the last line that was not a posting, and whether it ended in a newline.
    last_problem_raw: Vec<u8>,
    last_complete: bool,
    queued_problem: Option<AlogProblem>,
    queued_err: Option<io::Error>,
}

impl<R: BufRead> AlogReader<R> {
    /// Read the `%%` header lines; a file without a header is read as postings only.
    pub fn new(input: R) -> io::Result<Self> {
        let mut r = AlogReader {
            input,
            header: AlogHeader {
                log_file: String::new(),
                opened_on: String::new(),
                logstart: None,
                datatype_marking: false,
            },
            line_no: 0,
            buf: Vec::new(),
            pending: None,
            done: false,
            held: None,
            last_problem_raw: Vec::new(),
            last_complete: true,
            queued_problem: None,
            queued_err: None,
        };
        loop {
            match r.read_line()? {
                None => {
                    r.done = true;
                    break;
                }
                Some(complete) => {
                    if r.buf.first() == Some(&b'%') {
                        let line = String::from_utf8_lossy(&r.buf).into_owned();
                        r.header_line(&line);
                    } else if r.buf.iter().all(|b| b.is_ascii_whitespace()) {
                        continue;
                    } else {
                        r.pending = Some((std::mem::take(&mut r.buf), complete));
                        break;
                    }
                }
            }
        }
        Ok(r)
    }

    /// The header read so far.
    pub fn header(&self) -> &AlogHeader {
        &self.header
    }

    fn header_line(&mut self, line: &str) {
        let body = line.trim_start_matches('%');
        let body = body.trim();
        if let Some(v) = body.strip_prefix("LOG FILE:") {
            self.header.log_file = v.trim().to_string();
        } else if let Some(v) = body.strip_prefix("FILE OPENED ON") {
            self.header.opened_on = v.trim().to_string();
        } else if let Some(v) = body.strip_prefix("LOGSTART") {
            self.header.logstart = v.trim().parse().ok();
        } else if body == "DATATYPE MARKING ON" {
            self.header.datatype_marking = true;
        }
    }

    /// Read one line into `buf` without its end; `Some(true)` when it ended in a newline,
    /// `Some(false)` for a last line cut short, `None` at the end. A line longer than
    /// [`MAX_LINE_BYTES`] is consumed and left empty with `buf_overflow` set.
    fn read_line(&mut self) -> io::Result<Option<bool>> {
        self.buf.clear();
        let mut overflow = false;
        let mut any = false;
        loop {
            let chunk = match self.input.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if chunk.is_empty() {
                if !any {
                    return Ok(None);
                }
                self.line_no += 1;
                self.finish_line(overflow);
                return Ok(Some(false));
            }
            any = true;
            let (take, found) = match chunk.iter().position(|&b| b == b'\n') {
                Some(i) => (i + 1, true),
                None => (chunk.len(), false),
            };
            let part = if found { &chunk[..take - 1] } else { &chunk[..take] };
            if !overflow {
                if self.buf.len() + part.len() > MAX_LINE_BYTES {
                    overflow = true;
                    self.buf.clear();
                } else {
                    self.buf.extend_from_slice(part);
                }
            }
            self.input.consume(take);
            if found {
                self.line_no += 1;
                self.finish_line(overflow);
                return Ok(Some(true));
            }
        }
    }

    fn finish_line(&mut self, overflow: bool) {
        if overflow {
            self.buf.clear();
            self.buf.extend_from_slice(OVERFLOW_MARK);
        } else if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
    }

    fn parse(&mut self, raw: Vec<u8>, complete: bool) -> AlogItem {
        let line = self.line_no;
        self.last_problem_raw.clear();
        if raw == OVERFLOW_MARK {
            return AlogItem::Problem(AlogProblem {
                line,
                message: format!("line longer than {MAX_LINE_BYTES} bytes skipped"),
            });
        }
        match parse_entry(&raw, self.header.datatype_marking) {
            Some((time, time_text, var, src, value, kind)) => AlogItem::Entry(AlogEntry {
                line,
                time,
                time_text,
                var,
                src,
                value,
                kind,
                raw,
                complete,
            }),
            None => {
                let message = format!(
                    "not a posting (TIME VARIABLE SOURCE VALUE): {:?}{}",
                    String::from_utf8_lossy(&raw[..raw.len().min(80)]),
                    if complete { "" } else { " (file ends mid-line)" }
                );
                self.last_problem_raw = raw;
                self.last_complete = complete;
                AlogItem::Problem(AlogProblem { line, message })
            }
        }
    }
}

const OVERFLOW_MARK: &[u8] = b"\0\0mmocic-alog-overflow\0\0";

impl<R: BufRead> AlogReader<R> {
    /// The next line as an item, skipping blanks and `%` comments (a restarted logger writes a
    /// second banner); `None` at the end.
    fn next_line_item(&mut self) -> Option<io::Result<AlogItem>> {
        if let Some((raw, complete)) = self.pending.take() {
            return Some(Ok(self.parse(raw, complete)));
        }
        loop {
            if self.done {
                return None;
            }
            match self.read_line() {
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
                Ok(None) => {
                    self.done = true;
                    return None;
                }
                Ok(Some(complete)) => {
                    if self.buf.first() == Some(&b'%')
                        || self.buf.iter().all(|b| b.is_ascii_whitespace())
                    {
                        continue;
                    }
                    let raw = std::mem::take(&mut self.buf);
                    return Some(Ok(self.parse(raw, complete)));
                }
            }
        }
    }
}

impl<R: BufRead> Iterator for AlogReader<R> {
    type Item = io::Result<AlogItem>;

    /// A string value holding newlines is written by pLogger over several lines; the lines
    /// after a posting that are not postings themselves are joined back to its value (with
    /// `\n`). Unparseable lines before the first posting are problems.
    fn next(&mut self) -> Option<Self::Item> {
        if let Some(p) = self.queued_problem.take() {
            return Some(Ok(AlogItem::Problem(p)));
        }
        if let Some(e) = self.queued_err.take() {
            return Some(Err(e));
        }
        let mut held = match self.held.take() {
            Some(e) => e,
            None => match self.next_line_item()? {
                Ok(AlogItem::Entry(e)) => e,
                other => return Some(other),
            },
        };
        loop {
            match self.next_line_item() {
                None => return Some(Ok(AlogItem::Entry(held))),
                Some(Err(e)) => {
                    self.queued_err = Some(e);
                    return Some(Ok(AlogItem::Entry(held)));
                }
                Some(Ok(AlogItem::Entry(e))) => {
                    self.held = Some(e);
                    return Some(Ok(AlogItem::Entry(held)));
                }
                Some(Ok(AlogItem::Problem(p))) => {
                    let cont = std::mem::take(&mut self.last_problem_raw);
                    if cont.is_empty() || held.raw.len() + cont.len() > MAX_LINE_BYTES {
                        self.queued_problem = Some(p);
                        return Some(Ok(AlogItem::Entry(held)));
                    }
                    let end =
                        cont.iter().rposition(|b| *b != b' ' && *b != b'\t').map_or(0, |e| e + 1);
                    held.value.push(b'\n');
                    held.value.extend_from_slice(&cont[..end]);
                    held.raw.push(b'\n');
                    held.raw.extend_from_slice(&cont);
                    held.complete = self.last_complete;
                }
            }
        }
    }
}

type Parsed = (f64, String, String, String, Vec<u8>, ValueKind);

/// Split a posting line: time, variable, source on blanks; the rest (blank ends stripped) is the
/// value.
fn parse_entry(raw: &[u8], marked: bool) -> Option<Parsed> {
    let is_blank = |b: &u8| *b == b' ' || *b == b'\t';
    let mut rest = raw;
    let mut field = || -> Option<&[u8]> {
        let start = rest.iter().position(|b| !is_blank(b))?;
        let r = &rest[start..];
        let end = r.iter().position(is_blank).unwrap_or(r.len());
        let f = &r[..end];
        rest = &r[end..];
        Some(f)
    };
    let t = field()?;
    let var = field()?;
    let src = field()?;
    let time_text = std::str::from_utf8(t).ok()?;
    let time: f64 = time_text.parse().ok()?;
    let start = rest.iter().position(|b| !is_blank(b)).unwrap_or(rest.len());
    let end = rest.iter().rposition(|b| !is_blank(b)).map_or(start, |e| e + 1).max(start);
    let mut value = &rest[start..end];
    let mut kind = ValueKind::Unknown;
    if marked {
        if let Some(v) = value.strip_prefix(b"D:") {
            kind = ValueKind::Double;
            value = v;
        } else if let Some(v) = value.strip_prefix(b"S:") {
            kind = ValueKind::String;
            value = v;
        }
    }
    if value.starts_with(b"<MOOS_BINARY>") && BinaryRef::parse(value).is_some() {
        kind = ValueKind::BinaryRef;
    }
    Some((
        time,
        time_text.to_string(),
        String::from_utf8_lossy(var).into_owned(),
        String::from_utf8_lossy(src).into_owned(),
        value.to_vec(),
        kind,
    ))
}

/// A posting's value for the writer.
#[derive(Debug, Clone, Copy)]
pub enum AlogValue<'a> {
    /// A double, written with the writer's precision.
    Double(f64),
    /// A string, written as is.
    Str(&'a str),
    /// Bytes of a binary-string posting, written into the `.blog` (see [`AlogWriter::with_blog`]).
    Binary(&'a [u8]),
}

/// Writes alog lines exactly as pLogger does. Owns its sink (buffer it: pass a `BufWriter`).
pub struct AlogWriter<W: Write> {
    out: W,
    precision: usize,
    mark_type: bool,
    blog: Option<(W, String, u64)>,
    line: Vec<u8>,
}

impl<W: Write> AlogWriter<W> {
    /// A writer to `out` with pLogger's defaults: default precision, no data-type marks, no `.blog`.
    pub fn new(out: W) -> Self {
        AlogWriter {
            out,
            precision: DEFAULT_DOUBLE_PRECISION,
            mark_type: false,
            blog: None,
            line: Vec::with_capacity(256),
        }
    }

    /// `DoublePrecision`: decimals of times and doubles.
    pub fn with_precision(mut self, p: usize) -> Self {
        self.precision = p;
        self
    }

    /// `MarkDataType`: `D:` / `S:` before values (and the header line saying so).
    pub fn with_type_marking(mut self, on: bool) -> Self {
        self.mark_type = on;
        self
    }

    /// The `.blog` sink for binary postings and its file name as the alog names it
    /// (`ROOT.blog`).
    pub fn with_blog(mut self, blog: W, name: impl Into<String>) -> Self {
        self.blog = Some((blog, name.into(), 0));
        self
    }

    /// The banner pLogger writes first. `opened_on` is a ctime-style date (no newline);
    /// `logstart` the MOOS time the logger started.
    pub fn write_header(
        &mut self,
        log_file: &str,
        opened_on: &str,
        logstart: f64,
    ) -> io::Result<()> {
        let text = banner(log_file, opened_on, logstart, self.mark_type);
        self.out.write_all(text.as_bytes())
    }

    /// One posting: `time` is seconds since LOGSTART; `src` is the source as it should appear
    /// (with `:AUX` already appended when LogAuxSrc is on).
    pub fn write_entry(
        &mut self,
        time: f64,
        var: &str,
        src: &str,
        value: AlogValue<'_>,
    ) -> io::Result<()> {
        use std::io::Write as _;
        let p = self.precision;
        self.line.clear();
        write!(self.line, "{:<15} {:<20} {:<15} ", Fixed(time, p), var, src)?;
        match value {
            AlogValue::Double(v) => {
                if self.mark_type {
                    self.line.extend_from_slice(b"D:");
                }
                write!(self.line, "{:<12} ", Fixed(v, p))?;
            }
            AlogValue::Str(s) => {
                if self.mark_type {
                    self.line.extend_from_slice(b"S:");
                }
                self.line.extend_from_slice(s.as_bytes());
                self.line.push(b' ');
            }
            AlogValue::Binary(bytes) => match &mut self.blog {
                Some((blog, name, cursor)) => {
                    // The .blog gets the same line prefix, then the bytes and a newline.
                    blog.write_all(&self.line)?;
                    *cursor += self.line.len() as u64;
                    let r = BinaryRef {
                        file: name.clone(),
                        offset: *cursor,
                        bytes: bytes.len() as u64,
                    };
                    blog.write_all(bytes)?;
                    blog.write_all(b"\n")?;
                    *cursor += bytes.len() as u64 + 1;
                    write!(self.line, "{r}")?;
                }
                None => {
                    // Deviation: with no .blog sink the bytes are summarised as CMOOSMsg's
                    // GetAsString does, `BINARY DATA [N kB]`.
                    write!(self.line, "BINARY DATA [{} kB]", bytes.len() as f64 / 1000.0)?;
                }
            },
        }
        self.line.push(b'\n');
        self.out.write_all(&self.line)
    }

    /// Flush the alog and the `.blog`, if any.
    pub fn flush(&mut self) -> io::Result<()> {
        if let Some((b, _, _)) = &mut self.blog {
            b.flush()?;
        }
        self.out.flush()
    }

    /// The sink back (flushed).
    pub fn into_inner(mut self) -> io::Result<W> {
        self.flush()?;
        Ok(self.out)
    }
}

/// The banner text (the five or six `%%` lines), also written at the top of the `._moos` copy.
pub fn banner(log_file: &str, opened_on: &str, logstart: f64, mark_type: bool) -> String {
    let mut s = String::with_capacity(256);
    s.push_str(BANNER_RULE);
    s.push('\n');
    s.push_str(&format!("%% LOG FILE:       {log_file}\n"));
    s.push_str(&format!("%% FILE OPENED ON  {opened_on}\n"));
    s.push_str(&format!("%% LOGSTART        {:>20}\n", Fixed(logstart, DEFAULT_DOUBLE_PRECISION)));
    if mark_type {
        s.push_str("%% DATATYPE MARKING ON\n");
    }
    s.push_str(BANNER_RULE);
    s.push('\n');
    s
}

/// A double in C++ `std::fixed` with `setprecision(p)`: `nan`, `inf`, `-inf` as glibc prints them.
struct Fixed(f64, usize);

impl fmt::Display for Fixed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v.is_nan() {
            f.pad(if v.is_sign_negative() { "-nan" } else { "nan" })
        } else if v.is_infinite() {
            f.pad(if v < 0.0 { "-inf" } else { "inf" })
        } else {
            f.pad(&format!("{:.*}", self.1, v))
        }
    }
}

/// pLogger's log root name: `STEM` or, with a time stamp, `STEM_D_M_YYYY_____HH_MM_SS`
/// (`MakeLogName`), from a broken-down local (or UTC) date.
pub fn log_root_name(stem: &str, time_stamp: Option<&CivilTime>) -> String {
    match time_stamp {
        None => stem.to_string(),
        Some(t) => format!(
            "{}_{}_{}_{}_____{:02}_{:02}_{:02}",
            stem, t.day, t.month, t.year, t.hour, t.minute, t.second
        ),
    }
}

/// A broken-down date and time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CivilTime {
    /// Year (e.g. 2024).
    pub year: i64,
    /// Month, 1 to 12.
    pub month: u32,
    /// Day of the month, 1 to 31.
    pub day: u32,
    /// Hour, 0 to 23.
    pub hour: u32,
    /// Minute, 0 to 59.
    pub minute: u32,
    /// Second, 0 to 59.
    pub second: u32,
    /// 0 = Sunday.
    pub weekday: u32,
}

impl CivilTime {
    /// UTC date of a Unix time in seconds.
    pub fn from_unix_utc(secs: i64) -> CivilTime {
        let days = secs.div_euclid(86_400);
        let sod = secs.rem_euclid(86_400);
        // Howard Hinnant's civil-from-days.
        let z = days + 719_468;
        let era = z.div_euclid(146_097);
        let doe = z - era * 146_097;
        let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
        let mp = (5 * doy + 2) / 153;
        let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
        let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
        let year = yoe + era * 400 + i64::from(month <= 2);
        CivilTime {
            year,
            month,
            day,
            hour: (sod / 3600) as u32,
            minute: (sod % 3600 / 60) as u32,
            second: (sod % 60) as u32,
            weekday: (days + 4).rem_euclid(7) as u32,
        }
    }

    /// ctime style, as `MOOSGetDate` gives it (without the newline): `Wed Dec 31 19:00:00 1969`.
    pub fn ctime(&self) -> String {
        const DAYS: [&str; 7] = ["Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"];
        const MONTHS: [&str; 12] =
            ["Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"];
        format!(
            "{} {} {:>2} {:02}:{:02}:{:02} {}",
            DAYS[self.weekday as usize % 7],
            MONTHS[(self.month as usize + 11) % 12],
            self.day,
            self.hour,
            self.minute,
            self.second,
            self.year
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(text: &[u8]) -> (AlogHeader, Vec<AlogItem>) {
        let r = AlogReader::new(text).unwrap();
        let h = r.header().clone();
        let items = r.map(|i| i.unwrap()).collect();
        (h, items)
    }

    fn entries(items: &[AlogItem]) -> Vec<&AlogEntry> {
        items
            .iter()
            .filter_map(|i| match i {
                AlogItem::Entry(e) => Some(e),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn entry_columns_follow_plogger_widths() {
        let mut w = AlogWriter::new(Vec::new());
        w.write_entry(674.911094, "NODE_REPORT", "pNodeReporter", AlogValue::Str("NAME=abe"))
            .unwrap();
        w.write_entry(1.5, "DESIRED_SPEED", "pHelmIvP", AlogValue::Double(1.2)).unwrap();
        w.write_entry(
            12345678.0,
            "A_VERY_LONG_VARIABLE_NAME_X",
            "uFldSwimmerAlertSrc",
            AlogValue::Double(-0.0),
        )
        .unwrap();
        let s = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let l: Vec<&str> = s.lines().collect();
        assert_eq!(l[0], "674.91109       NODE_REPORT          pNodeReporter   NAME=abe ");
        assert_eq!(l[1], "1.50000         DESIRED_SPEED        pHelmIvP        1.20000      ");
        // Fields longer than their width are not cut; one blank still separates them.
        assert_eq!(
            l[2],
            "12345678.00000  A_VERY_LONG_VARIABLE_NAME_X uFldSwimmerAlertSrc -0.00000     "
        );
    }

    #[test]
    fn nan_and_inf_print_as_glibc() {
        let mut w = AlogWriter::new(Vec::new());
        w.write_entry(0.0, "X", "s", AlogValue::Double(f64::NAN)).unwrap();
        w.write_entry(0.0, "X", "s", AlogValue::Double(f64::NEG_INFINITY)).unwrap();
        let s = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert!(s.contains("nan          \n"), "{s:?}");
        assert!(s.contains("-inf         \n"), "{s:?}");
    }

    #[test]
    fn header_banner_matches_plogger() {
        let b = banner("./X/X.alog", "Wed Dec 31 19:00:00 1969", 17515652902.79272, false);
        let want = format!(
            "{BANNER_RULE}\n%% LOG FILE:       ./X/X.alog\n%% FILE OPENED ON  Wed Dec 31 19:00:00 1969\n%% LOGSTART           17515652902.79272\n{BANNER_RULE}\n"
        );
        assert_eq!(b, want);
        assert_eq!(BANNER_RULE.len(), 59);
    }

    #[test]
    fn write_then_read_back() {
        let mut w = AlogWriter::new(Vec::new());
        w.write_header("./a/a.alog", "Thu Jan  1 00:00:00 1970", 1000.25).unwrap();
        w.write_entry(0.1, "NAV_X", "uSimMarine", AlogValue::Double(10.0)).unwrap();
        w.write_entry(0.2, "MSG", "pX", AlogValue::Str("hello world, a=b")).unwrap();
        let bytes = w.into_inner().unwrap();
        let (h, items) = read_all(&bytes);
        assert_eq!(h.logstart, Some(1000.25));
        assert_eq!(h.log_file, "./a/a.alog");
        assert_eq!(h.opened_on, "Thu Jan  1 00:00:00 1970");
        let e = entries(&items);
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].var, "NAV_X");
        assert_eq!(e[0].src, "uSimMarine");
        assert_eq!(e[0].value_f64(), Some(10.0));
        assert_eq!(e[0].time, 0.1);
        assert_eq!(e[1].value_str(), "hello world, a=b");
        assert_eq!(e[1].line, 7);
    }

    #[test]
    fn binary_postings_go_to_the_blog() {
        let mut w = AlogWriter::new(Vec::new()).with_blog(Vec::new(), "R.blog");
        let data = [0u8, 1, 2, b'\n', 255];
        w.write_entry(1.0, "IMG", "cam", AlogValue::Binary(&data)).unwrap();
        let blog = w.blog.as_ref().unwrap().0.clone();
        let alog = w.into_inner().unwrap();
        let (_, items) = read_all(&alog);
        let e = entries(&items)[0].clone();
        assert_eq!(e.kind, ValueKind::BinaryRef);
        let r = e.binary_ref().unwrap();
        assert_eq!(r.file, "R.blog");
        assert_eq!(r.bytes, 5);
        let off = r.offset as usize;
        assert_eq!(&blog[off..off + 5], &data);
    }

    #[test]
    fn reader_tolerates_binary_long_and_cut_lines() {
        let mut text = b"%% LOGSTART 5\njunk before any posting\n".to_vec();
        text.extend_from_slice(b"1.0 BIN src \x00\xff\xfe raw\n");
        text.extend_from_slice(b"2.0 LONG src ");
        text.extend(std::iter::repeat_n(b'x', 1 << 20));
        text.extend_from_slice(b"\r\n3.0 CUT src half-writ");
        let (h, items) = read_all(&text);
        assert_eq!(h.logstart, Some(5.0));
        let e = entries(&items);
        assert_eq!(e.len(), 3);
        assert_eq!(e[0].value, b"\x00\xff\xfe raw");
        assert_eq!(e[1].value.len(), 1 << 20);
        assert!(e[1].complete);
        assert_eq!(e[2].value_str(), "half-writ");
        assert!(!e[2].complete);
        let problems: Vec<_> = items
            .iter()
            .filter_map(|i| match i {
                AlogItem::Problem(p) => Some(p),
                _ => None,
            })
            .collect();
        assert_eq!(problems.len(), 1);
        assert_eq!(problems[0].line, 2);
        assert!(matches!(items[0], AlogItem::Problem(_)), "problems come in file order");
    }

    #[test]
    fn multi_line_string_values_are_joined_back() {
        let mut w = AlogWriter::new(Vec::new());
        w.write_header("f", "d", 1.0).unwrap();
        w.write_entry(1.0, "SUMMARY", "db", AlogValue::Str("A 1 x\nB 2 y\n")).unwrap();
        w.write_entry(2.0, "NEXT", "db", AlogValue::Double(1.0)).unwrap();
        let bytes = w.into_inner().unwrap();
        let (_, items) = read_all(&bytes);
        let e = entries(&items);
        assert_eq!(items.len(), 2, "{items:?}");
        assert_eq!(e[0].value_str(), "A 1 x\nB 2 y");
        assert_eq!(e[1].var, "NEXT");
    }

    #[test]
    fn overlong_line_is_skipped_and_reported() {
        let mut text = b"1.0 A s v\n2.0 HUGE s ".to_vec();
        text.extend(std::iter::repeat_n(b'x', MAX_LINE_BYTES + 10));
        text.extend_from_slice(b"\n3.0 B s w\n");
        let (_, items) = read_all(&text);
        assert_eq!(items.len(), 3);
        assert!(matches!(&items[1], AlogItem::Problem(p) if p.line == 2));
        assert!(matches!(&items[2], AlogItem::Entry(e) if e.var == "B"));
    }

    #[test]
    fn datatype_marking() {
        let mut w = AlogWriter::new(Vec::new()).with_type_marking(true);
        w.write_header("f", "d", 1.0).unwrap();
        w.write_entry(0.0, "A", "s", AlogValue::Double(2.0)).unwrap();
        w.write_entry(0.0, "B", "s", AlogValue::Str("2.0")).unwrap();
        let bytes = w.into_inner().unwrap();
        let (h, items) = read_all(&bytes);
        assert!(h.datatype_marking);
        let e = entries(&items);
        assert_eq!(e[0].kind, ValueKind::Double);
        assert_eq!(e[0].value_f64(), Some(2.0));
        assert_eq!(e[1].kind, ValueKind::String);
        assert_eq!(e[1].value_f64(), None);
    }

    #[test]
    fn root_names_and_dates() {
        let t = CivilTime::from_unix_utc(0);
        assert_eq!(t.ctime(), "Thu Jan  1 00:00:00 1970");
        let t = CivilTime::from_unix_utc(1_751_565_290);
        assert_eq!((t.year, t.month, t.day, t.hour, t.minute, t.second), (2025, 7, 3, 17, 54, 50));
        assert_eq!(t.ctime(), "Thu Jul  3 17:54:50 2025");
        assert_eq!(
            log_root_name("XLOG_SHORESIDE", Some(&t)),
            "XLOG_SHORESIDE_3_7_2025_____17_54_50"
        );
        assert_eq!(log_root_name("M", None), "M");
    }
}
