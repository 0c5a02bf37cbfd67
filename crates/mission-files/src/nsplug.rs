//! nsplug-compatible macro expansion (helm.md §15; behaviour of MOOS-IvP `app_nsplug`).
//!
//! The expander works on bytes (files are decoded one byte per `char`, Latin-1 style, and
//! encoded back the same way) so that any input comes out byte for byte as nsplug writes it.
//!
//! Semantics reproduced from nsplug: line-by-line processing with a mode stack shared across
//! includes; `#define` (runs of blanks collapsed, no value = "defined without value");
//! `#include FILE [<tag>]` searched as `DIR/FILE` for `DIR` in `.` + `--path` entries (relative to
//! the working directory); `#ifdef` / `#elseifdef` / `#else` / `#endif` / `#ifndef` with the
//! `NAME`, `NAME VALUE`, `||`, `&&` forms (mixed `||`/`&&` is false, fatal with `-s`); `$(NAME)`,
//! `%(NAME)`, `$(NAME=DEF)`, `$(NAME:=DEF)` substitution repeated (at most ~100 substitutions per
//! line) in ascending macro-name order; a line left with `$(` or `%(` is emitted unexpanded
//! unless lenient; `<tag>` lines are never emitted; the output ends with an empty line when the
//! input ends with a newline.
//!
//! Deviations (never crash, never silently lose data):
//! * include loops are an error (nsplug recurses until it crashes);
//! * an unclosed `#ifdef`/`#ifndef` at the end of the input is a warning (nsplug is silent);
//! * `#include` of a directory is an error (nsplug inserts an empty line);
//! * an absolute `#include` path that the path search does not find is tried as is (nsplug would
//!   look for `.//abs/path` and fail);
//! * `--macros=FILE` that cannot be read is an error (nsplug ignores it silently);
//! * an existing output file without `-f` is an error instead of an interactive y/N prompt;
//! * `-p DIR` / `--path DIR` consume `DIR` (nsplug also defines `DIR` as a macro);
//! * NUL bytes are kept (nsplug's C strings truncate the line there), lines are not split at
//!   500000 bytes;
//! * `||`/`&&` are split as strings (nsplug maps them to byte 0x81 first, so a 0x81 byte in the
//!   condition would also split);
//! * messages go to stderr as `FILE:LINE:COL: ...` (nsplug prints its own texts on stdout).

use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use crate::mbutils::{
    bite_x, is_quoted, parse_string, parse_string_str, rbite_x, strip_blank_ends, strip_quotes,
};
use crate::{Diagnostic, Location};

/// Value used by nsplug for "defined without value".
const DEFINED: &str = "<defined>";
const MAX_SUBS_PER_LINE: u32 = 100;
const MAX_INCLUDE_DEPTH: usize = 64;
/// Longest line macro expansion may produce, bytes (nsplug has no bound: a self-referential
/// macro such as `X=$(X)$(X)` grows without end).
pub const MAX_EXPANDED_LINE: usize = 1 << 20;
/// Largest whole expansion, bytes.
pub const MAX_EXPANDED_BYTES: usize = 256 << 20;
/// Most `#include`s one expansion may follow (an include fan-out grows exponentially).
pub const MAX_INCLUDES: usize = 10_000;
/// Largest file read (top file or include), bytes.
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// Why an expansion failed.
#[derive(Debug, thiserror::Error)]
pub enum NsplugError {
    /// A file could not be read or written.
    #[error("{}: cannot read file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A directive error (dangling `#else`, include not found, strict-mode failure, ...).
    #[error("{0}")]
    At(Diagnostic),
    /// The output file exists and `-f` was not given.
    #[error("{}: output file exists (give -f to overwrite)", .0.display())]
    OutputExists(PathBuf),
    /// A bad command line; the text says why (with the usage where it helps).
    #[error("{0}")]
    Usage(String),
    /// The user answered no at an interactive prompt.
    #[error("aborted by the user at {0}")]
    Aborted(Location),
}

/// One output line and where it came from (a view into an [`Expansion`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutLine<'a> {
    /// The line's bytes, without the newline.
    pub text: &'a [u8],
    /// File and 1-based line it came from.
    pub file: &'a Path,
    /// 1-based line in that file.
    pub line: u32,
}

/// Where one output line starts in the output and where it came from (12 bytes a line).
#[derive(Debug, Clone, Copy)]
struct LineOrigin {
    start: u32,
    file: u32,
    line: u32,
}

/// The result of an expansion: the output bytes and, per line, its origin.
///
/// The output is kept as one byte buffer and the origins as file-table indices, so an
/// expansion costs about its output size plus 12 bytes a line (issue 18, finding 15: a
/// 1M-line file no longer costs an allocation and a path copy per line).
#[derive(Debug, Clone, Default)]
pub struct Expansion {
    bytes: Vec<u8>,
    lines: Vec<LineOrigin>,
    files: Vec<PathBuf>,
    /// Warnings (undefined macros, redefinitions, mixed logic, unclosed `#ifdef`).
    pub warnings: Vec<Diagnostic>,
}

impl Expansion {
    /// The output bytes exactly as nsplug writes them (every line followed by `\n`).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// [`Expansion::bytes`], copied.
    pub fn to_bytes(&self) -> Vec<u8> {
        self.bytes.clone()
    }

    /// The output as UTF-8 text (invalid sequences replaced), for the parsers.
    pub fn text(&self) -> std::borrow::Cow<'_, str> {
        String::from_utf8_lossy(&self.bytes)
    }

    /// [`Expansion::text`], owned.
    pub fn to_text(&self) -> String {
        self.text().into_owned()
    }

    /// Moves the output text out (as [`Expansion::text`]); the line origins stay, so
    /// [`Expansion::origin`] and [`Expansion::remap`] still work, but the lines' text is gone.
    pub fn take_text(&mut self) -> String {
        let bytes = std::mem::take(&mut self.bytes);
        match String::from_utf8(bytes) {
            Ok(s) => s,
            Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
        }
    }

    /// Number of output lines.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// True if the expansion produced no line.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// Output line `i` (0-based).
    pub fn line(&self, i: usize) -> Option<OutLine<'_>> {
        let o = self.lines.get(i)?;
        let end = self.lines.get(i + 1).map(|n| n.start as usize).unwrap_or(self.bytes.len());
        let text = self.bytes.get(o.start as usize..end.saturating_sub(1))?;
        let file = self.files.get(o.file as usize)?;
        Some(OutLine { text, file, line: o.line })
    }

    /// The output lines in order.
    pub fn lines(&self) -> impl Iterator<Item = OutLine<'_>> + '_ {
        (0..self.lines.len()).filter_map(|i| self.line(i))
    }

    /// Rewrite the file names the lines came from (e.g. to join them to a folder).
    pub fn map_files(&mut self, mut f: impl FnMut(&Path) -> PathBuf) {
        for p in &mut self.files {
            *p = f(p);
        }
    }

    /// Where 1-based output line `line` came from.
    pub fn origin(&self, line: u32) -> Option<(&Path, u32)> {
        let o = self.lines.get((line as usize).checked_sub(1)?)?;
        Some((self.files.get(o.file as usize)?, o.line))
    }

    /// Appends a line (one char per byte) from file-table entry `file`.
    fn push_line(&mut self, text: &str, file: u32, line: u32) {
        // Bounded by MAX_EXPANDED_BYTES, far below u32::MAX.
        let start = u32::try_from(self.bytes.len()).unwrap_or(u32::MAX);
        self.lines.push(LineOrigin { start, file, line });
        self.bytes.extend(text.chars().map(|c| c as u32 as u8));
        self.bytes.push(b'\n');
    }

    /// Adds `path` to the file table; returns its index.
    fn add_file(&mut self, path: &Path) -> u32 {
        if let Some(k) = self.files.iter().rposition(|p| p == path) {
            return k as u32;
        }
        self.files.push(path.to_path_buf());
        (self.files.len() - 1) as u32
    }

    /// Map a location in the expanded text back to the template line it came from (the column
    /// is kept; it is exact when the line had no substitution before that column).
    pub fn remap(&self, loc: &Location) -> Location {
        match self.origin(loc.line) {
            Some((f, l)) => Location::new(f, l, loc.col),
            None => loc.clone(),
        }
    }
}

/// How undefined macros are handled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UndefinedMacros {
    /// Warn and emit the line unexpanded (nsplug default).
    #[default]
    Warn,
    /// `-l`: warn and emit what could be expanded.
    Lenient,
    /// `-s`: abort.
    Strict,
}

/// The macro expander (nsplug's `Expander`).
#[derive(Debug, Clone)]
pub struct Nsplug {
    macros: BTreeMap<String, String>,
    /// Include directories as written ("." first).
    paths: Vec<String>,
    /// What "." means (nsplug: the working directory).
    base_dir: PathBuf,
    /// What to do with a macro that is not defined (`-s` / `-l`).
    pub undefined: UndefinedMacros,
    /// `-i` / `-I`: ask on undefined macros (only used by [`Nsplug::expand_file_interactive`]).
    pub interactive: bool,
    /// `-I`: like `-i`, but any answer other than yes aborts.
    pub impatient: bool,
    /// `--tag=TAG`: only use that tag section of the input.
    pub tag: String,
}

impl Default for Nsplug {
    fn default() -> Self {
        Self::new()
    }
}

/// Mode stack entries (nsplug's `m_pmode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Top,
    IfdefYes,
    IfdefNo,
    IfdefNoMore,
    ElseYes,
    ElseNo,
    IfndefYes,
    IfndefNo,
}

struct Run<'a> {
    /// `#include`s followed so far (bounded, issue 18).
    includes: usize,
    /// The output so far (its size is bounded too).
    out: Expansion,
    cfg: &'a Nsplug,
    modes: Vec<Mode>,
    /// Open conditional directives (for the unclosed warning).
    open: Vec<Location>,
    warnings: Vec<Diagnostic>,
    stack: Vec<PathBuf>,
    ask: Option<&'a mut dyn FnMut(&Diagnostic) -> bool>,
}

impl Nsplug {
    /// An expander with no macros, `.` as the only path, the working directory as `.`.
    pub fn new() -> Self {
        Nsplug {
            macros: BTreeMap::new(),
            paths: vec![".".to_string()],
            base_dir: std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")),
            undefined: UndefinedMacros::Warn,
            interactive: false,
            impatient: false,
            tag: String::new(),
        }
    }

    /// Resolve `.` and relative include directories against `dir` instead of the working
    /// directory.
    pub fn with_base_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.base_dir = dir.into();
        self
    }

    /// Define a macro; `None` = defined without value (a bare `NAME` argument).
    pub fn define(&mut self, name: &str, value: Option<&str>) {
        self.macros.insert(to_l1(name), value.map(to_l1).unwrap_or_else(|| DEFINED.to_string()));
    }

    /// A command-line style definition: `NAME=VALUE`, `NAME=` or `NAME`.
    pub fn define_arg(&mut self, arg: &str) {
        let arg = to_l1(arg);
        let arg = arg.as_str();
        let mut rest = arg.to_string();
        if arg.contains('=') {
            let name = bite_x(&mut rest, '=');
            self.macros.insert(name, rest);
        } else {
            self.macros.insert(arg.to_string(), DEFINED.to_string());
        }
    }

    /// The current macro table (`<defined>` marks "defined without value").
    pub fn macros(&self) -> &BTreeMap<String, String> {
        &self.macros
    }

    /// Add include directories (colon-separated, like `--path=`).
    pub fn add_path(&mut self, dirs: &str) {
        for d in parse_string(dirs, ':') {
            self.paths.push(strip_blank_ends(&d));
        }
    }

    /// `--macros=FILE`: `NAME=VALUE` lines, `#` and `//` comments, optional quotes.
    /// Returns warnings for lines nsplug rejects (empty name/value, ambiguous redefinition).
    pub fn add_macro_file(&mut self, path: &Path) -> Result<Vec<Diagnostic>, NsplugError> {
        let text = read_latin1(&self.resolve(&path.to_string_lossy()))
            .map_err(|source| NsplugError::Io { path: path.to_path_buf(), source })?;
        let mut warnings = Vec::new();
        let mut new_macros: BTreeMap<String, String> = BTreeMap::new();
        for (i, raw) in file_lines(&text).iter().enumerate() {
            let line = strip_blank_ends(raw);
            if line.is_empty() || line.starts_with('#') || line.starts_with("//") {
                continue;
            }
            let mut rest = line.clone();
            let param = bite_x(&mut rest, '=');
            let mut value = rest;
            if is_quoted(&value) {
                value = strip_quotes(&value);
            }
            let loc = Location::new(path, (i + 1) as u32, 1);
            let ambiguous =
                |m: &BTreeMap<String, String>| m.get(&param).is_some_and(|v| *v != value);
            if param.is_empty() || value.is_empty() {
                warnings.push(Diagnostic::warning(loc, format!("null param or value: [{line}]")));
            } else if ambiguous(&self.macros) || ambiguous(&new_macros) {
                warnings.push(Diagnostic::warning(loc, format!("ambiguous macro: [{line}]")));
            } else {
                let mut run = Run::new(self, None);
                let mut v = value.clone();
                run.apply_macros(&mut v, &self.macros, &loc)?;
                new_macros.insert(param, v);
            }
        }
        self.macros.extend(new_macros);
        Ok(warnings)
    }

    fn resolve(&self, p: &str) -> PathBuf {
        let pb = PathBuf::from(p);
        if pb.is_absolute() {
            pb
        } else {
            self.base_dir.join(pb)
        }
    }

    /// Expand a file.
    pub fn expand_file(&self, path: &Path) -> Result<Expansion, NsplugError> {
        let mut run = Run::new(self, None);
        run.top(path)
    }

    /// Expand a file, calling `ask` for every undefined-macro warning when `interactive` is set
    /// (return false to abort).
    pub fn expand_file_interactive(
        &self,
        path: &Path,
        ask: &mut dyn FnMut(&Diagnostic) -> bool,
    ) -> Result<Expansion, NsplugError> {
        let mut run = Run::new(self, Some(ask));
        run.top(path)
    }

    /// Expand text as if it were the file `path` (includes are still read from disk).
    pub fn expand_str(&self, text: &str, path: &Path) -> Result<Expansion, NsplugError> {
        let mut run = Run::new(self, None);
        let mut macros = self.macros.clone();
        let mut src = Lines::Text(Some(text.as_bytes()));
        run.expand_lines(&mut src, path, &mut macros, &strip_chevrons(&to_l1(&self.tag)))?;
        Ok(run.finish())
    }
}

impl<'a> Run<'a> {
    fn new(cfg: &'a Nsplug, ask: Option<&'a mut dyn FnMut(&Diagnostic) -> bool>) -> Self {
        Run {
            cfg,
            modes: vec![Mode::Top],
            open: Vec::new(),
            warnings: Vec::new(),
            stack: Vec::new(),
            ask,
            includes: 0,
            out: Expansion::default(),
        }
    }

    fn top(&mut self, path: &Path) -> Result<Expansion, NsplugError> {
        let full = self.cfg.resolve(&path.to_string_lossy());
        let mut src = Lines::open(&full)
            .map_err(|source| NsplugError::Io { path: path.to_path_buf(), source })?;
        self.stack.push(std::fs::canonicalize(&full).unwrap_or(full));
        let mut macros = self.cfg.macros.clone();
        self.expand_lines(&mut src, path, &mut macros, &strip_chevrons(&to_l1(&self.cfg.tag)))?;
        Ok(self.finish())
    }

    fn finish(&mut self) -> Expansion {
        for loc in std::mem::take(&mut self.open) {
            self.warnings.push(Diagnostic::warning(
                loc,
                "conditional is never closed with #endif (the rest of the input is affected)",
            ));
        }
        let mut out = std::mem::take(&mut self.out);
        out.warnings = std::mem::take(&mut self.warnings);
        out
    }

    fn curr(&self) -> Mode {
        *self.modes.last().unwrap_or(&Mode::Top)
    }

    fn set_curr(&mut self, m: Mode) {
        if self.modes.len() > 1 {
            if let Some(last) = self.modes.last_mut() {
                *last = m;
            }
        }
    }

    fn skip_lines(&self) -> bool {
        if self
            .modes
            .iter()
            .any(|m| matches!(m, Mode::IfdefNo | Mode::IfdefNoMore | Mode::ElseNo | Mode::IfndefNo))
        {
            return true;
        }
        !matches!(self.curr(), Mode::Top | Mode::IfdefYes | Mode::ElseYes | Mode::IfndefYes)
    }

    /// Expands the lines of `src` (the file `path`) into `self.out`, one line at a time.
    fn expand_lines(
        &mut self,
        src: &mut Lines<'_>,
        path: &Path,
        macros: &mut BTreeMap<String, String>,
        inctag: &str,
    ) -> Result<(), NsplugError> {
        let file_idx = self.out.add_file(path);
        let mut curr_tag = String::new();
        let mut i = 0usize;
        while let Some(raw) = src.next_line() {
            let raw = raw.map_err(|source| NsplugError::Io { path: path.to_path_buf(), source })?;
            let raw = raw.as_str();
            i += 1;
            let lineno = i as u32;
            let tabless = raw.replace('\t', " ");
            let line_orig = strip_blank_ends(&tabless);
            let mut rest = line_orig.clone();
            let left = bite_x(&mut rest, ' ');
            let col = (raw.len() - raw.trim_start_matches([' ', '\t']).len() + 1) as u32;
            let loc = Location::new(path, lineno, col);

            if let Some(t) = line_orig.strip_prefix("<tag>") {
                curr_tag = strip_chevrons(t);
                continue;
            }
            if !inctag.is_empty() && inctag != curr_tag {
                continue;
            }
            if !inctag.is_empty() && line_orig.starts_with('#') {
                continue;
            }

            match left.as_str() {
                "#ifdef" => {
                    let yes = self.check_ifdef(&rest, macros, &loc)?;
                    self.modes.push(if yes { Mode::IfdefYes } else { Mode::IfdefNo });
                    self.open.push(loc);
                }
                "#elseifdef" => match self.curr() {
                    Mode::IfdefYes => self.set_curr(Mode::IfdefNoMore),
                    Mode::IfdefNo => {
                        if self.check_ifdef(&rest, macros, &loc)? {
                            self.set_curr(Mode::IfdefYes);
                        }
                    }
                    Mode::IfdefNoMore => {}
                    _ => return Err(at(loc, "dangling #elseifdef (no open #ifdef)")),
                },
                "#else" => match self.curr() {
                    Mode::Top => return Err(at(loc, "dangling #else (no open #ifdef or #ifndef)")),
                    Mode::IfdefYes | Mode::IfndefYes => self.set_curr(Mode::ElseNo),
                    Mode::IfdefNo | Mode::IfndefNo => self.set_curr(Mode::ElseYes),
                    _ => {}
                },
                "#ifndef" => {
                    let yes = check_ifndef(&rest, macros);
                    self.modes.push(if yes { Mode::IfndefYes } else { Mode::IfndefNo });
                    self.open.push(loc);
                }
                "#endif" => {
                    if self.curr() == Mode::Top {
                        return Err(at(loc, "#endif with no open #ifdef or #ifndef"));
                    }
                    self.modes.pop();
                    self.open.pop();
                }
                "#include" if !self.skip_lines() => {
                    let mut r = rest.clone();
                    self.apply_macros(&mut r, macros, &loc)?;
                    let mut file_str = strip_blank_ends(&r);
                    let mut copy = file_str.clone();
                    let last = rbite_x(&mut copy, ' ');
                    let mut tag = String::new();
                    if is_chevroned(&last) {
                        tag = last;
                        file_str = copy;
                    }
                    if is_quoted(&file_str) {
                        file_str = strip_quotes(&file_str);
                    }
                    let file_str = from_l1(&file_str);
                    let Some(full) = self.find_in_path(&file_str) else {
                        return Err(at(loc, format!("#include file \"{file_str}\" not found")));
                    };
                    if full.is_dir() {
                        return Err(at(loc, format!("#include \"{file_str}\" is a directory")));
                    }
                    let canon = std::fs::canonicalize(&full).unwrap_or_else(|_| full.clone());
                    if self.stack.contains(&canon) {
                        return Err(at(
                            loc,
                            format!("#include loop: \"{file_str}\" includes itself"),
                        ));
                    }
                    if self.stack.len() >= MAX_INCLUDE_DEPTH {
                        return Err(at(loc, "#include nesting too deep"));
                    }
                    self.includes += 1;
                    if self.includes > MAX_INCLUDES {
                        // Deviation: nsplug follows any number of includes.
                        return Err(at(
                            loc,
                            format!("more than {MAX_INCLUDES} #include files in one expansion"),
                        ));
                    }
                    let mut isrc = match Lines::open(&full) {
                        Ok(t) => t,
                        Err(e) if e.kind() == std::io::ErrorKind::InvalidInput => {
                            return Err(at(loc, format!("#include \"{file_str}\": {e}")))
                        }
                        Err(source) => return Err(NsplugError::Io { path: full.clone(), source }),
                    };
                    self.stack.push(canon);
                    let display = self.display_path(&full);
                    let done =
                        self.expand_lines(&mut isrc, &display, macros, &strip_chevrons(&tag));
                    self.stack.pop();
                    done.map_err(|e| match e {
                        NsplugError::At(mut d) => {
                            d.message = format!("{} (included from {})", d.message, loc);
                            NsplugError::At(d)
                        }
                        other => other,
                    })?;
                }
                "#define" if !self.skip_lines() => {
                    let mut r = compact_consecutive(&rest, ' ');
                    let mut name = bite_x(&mut r, ' ');
                    let mut value = r;
                    if name.len() > 3 && name.starts_with("$(") && name.ends_with(')') {
                        name = name[2..name.len() - 1].to_string();
                    }
                    if name.is_empty() {
                        return Err(at(loc, "#define needs a macro name"));
                    }
                    if value.is_empty() {
                        value = DEFINED.to_string();
                    }
                    if let Some(old) = macros.get(&name) {
                        self.warnings.push(Diagnostic::warning(
                            loc.clone(),
                            format!(
                                "macro \"{}\" redefined from \"{}\" to \"{}\"",
                                from_l1(&name),
                                from_l1(old),
                                from_l1(&value)
                            ),
                        ));
                    }
                    macros.insert(name, value);
                }
                _ if !self.skip_lines() => {
                    let mut l = raw.to_string();
                    self.apply_macros(&mut l, macros, &loc)?;
                    if self.out.bytes.len() + l.chars().count() + 1 > MAX_EXPANDED_BYTES {
                        return Err(at(
                            loc,
                            format!("expansion exceeds {MAX_EXPANDED_BYTES} bytes"),
                        ));
                    }
                    self.out.push_line(&l, file_idx, lineno);
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn display_path(&self, full: &Path) -> PathBuf {
        full.strip_prefix(&self.cfg.base_dir)
            .map(Path::to_path_buf)
            .unwrap_or_else(|_| full.to_path_buf())
    }

    /// nsplug's findFileInPath: the first `DIR/FILE` that exists.
    fn find_in_path(&self, file: &str) -> Option<PathBuf> {
        if file.is_empty() {
            return None;
        }
        for dir in &self.cfg.paths {
            let cand = self.cfg.resolve(&format!("{dir}/{file}"));
            if cand.exists() {
                return Some(cand);
            }
        }
        // Deviation: an absolute path is also tried as is.
        let p = PathBuf::from(file);
        (p.is_absolute() && p.exists()).then_some(p)
    }

    fn check_ifdef(
        &mut self,
        entry: &str,
        macros: &BTreeMap<String, String>,
        loc: &Location,
    ) -> Result<bool, NsplugError> {
        let disj = entry.contains("||");
        let conj = entry.contains("&&");
        if disj && conj {
            let d = Diagnostic::warning(
                loc.clone(),
                format!("mixed '||' and '&&' in #ifdef {}: evaluates to false", from_l1(entry)),
            );
            if self.cfg.undefined == UndefinedMacros::Strict {
                return Err(NsplugError::At(Diagnostic { severity: crate::Severity::Error, ..d }));
            }
            self.warnings.push(d);
            return Ok(false);
        }
        let get = |k: &str| macros.get(k).map(String::as_str).unwrap_or("");
        if conj {
            for part in parse_string_str(entry, "&&") {
                let mut p = strip_blank_ends(&part);
                let name = bite_x(&mut p, ' ');
                if p.is_empty() {
                    if !macros.contains_key(&name) {
                        return Ok(false);
                    }
                } else if get(&name) != p && get(&name) != get(&p) {
                    return Ok(false);
                }
            }
            return Ok(true);
        }
        for part in parse_string_str(entry, "||") {
            let mut p = strip_blank_ends(&part);
            let name = bite_x(&mut p, ' ');
            if macros.contains_key(&name) {
                let v = get(&name);
                if p.is_empty() {
                    if !v.is_empty() {
                        return Ok(true);
                    }
                } else if v == p || v == get(&p) {
                    return Ok(true);
                }
            }
        }
        Ok(false)
    }

    /// nsplug's applyMacrosToLine. Returns whether the line was (fully or leniently) expanded.
    fn apply_macros(
        &mut self,
        line: &mut String,
        macros: &BTreeMap<String, String>,
        loc: &Location,
    ) -> Result<bool, NsplugError> {
        if strip_blank_ends(line).is_empty() {
            return Ok(true);
        }
        let mut subs = 0u32;
        let mut newline = line.clone();
        loop {
            let mut made = false;
            for (macro_name, val) in macros {
                let key = format!("$({macro_name})");
                let pkey = format!("%({macro_name})");
                let val = if val == DEFINED { "" } else { val.as_str() };
                let upper = val.to_ascii_uppercase();
                let mut tmp = newline;
                if val.is_empty() {
                    tmp = reduce_macros_to_base(&tmp, "=", macro_name);
                } else {
                    tmp = reduce_macros_to_base(&tmp, ":=", macro_name);
                    tmp = reduce_macros_to_base(&tmp, "=", macro_name);
                }
                tmp = find_replace(&tmp, &pkey, &upper);
                newline = tmp;
                if newline.contains(&pkey) {
                    newline = find_replace(&newline, &pkey, &upper);
                    made = true;
                    subs += 1;
                }
                if newline.contains(&key) {
                    newline = find_replace(&newline, &key, val);
                    made = true;
                    subs += 1;
                }
                if newline.len() > MAX_EXPANDED_LINE {
                    // Deviation: nsplug keeps substituting (100 passes of a doubling macro
                    // never end); we stop with an error.
                    return Err(at(
                        loc.clone(),
                        format!(
                            "macro expansion of this line exceeds {MAX_EXPANDED_LINE} bytes \
                             (is macro \"{}\" defined in terms of itself?)",
                            from_l1(macro_name)
                        ),
                    ));
                }
            }
            if !made || subs > MAX_SUBS_PER_LINE {
                break;
            }
        }
        newline = expand_macros_with_default(&newline);
        if let Some(k) = newline.find("$(").or_else(|| newline.find("%(")) {
            let commented = strip_blank_ends(line).starts_with("//");
            if !commented {
                let name: String = newline[k + 2..].chars().take_while(|c| *c != ')').collect();
                // Column of that macro in the original line, if it is there.
                let col = line
                    .find(&newline[k..(k + 2 + name.len()).min(newline.len())])
                    .map(|b| b as u32 + 1)
                    .unwrap_or(loc.col);
                let d = Diagnostic::warning(
                    Location::new(&loc.file, loc.line, col),
                    format!("undefined macro in line: {}", from_l1(&strip_blank_ends(&newline))),
                );
                if self.cfg.undefined == UndefinedMacros::Strict {
                    return Err(NsplugError::At(Diagnostic {
                        severity: crate::Severity::Error,
                        message: format!(
                            "undefined macro (strict mode): {}",
                            from_l1(&strip_blank_ends(&newline))
                        ),
                        ..d
                    }));
                }
                if self.cfg.interactive {
                    if let Some(ask) = self.ask.as_mut() {
                        if !ask(&d) {
                            return Err(NsplugError::Aborted(d.location));
                        }
                    }
                }
                self.warnings.push(d);
            }
            if self.cfg.undefined != UndefinedMacros::Lenient {
                return Ok(false);
            }
        }
        *line = newline;
        Ok(true)
    }
}

fn at(loc: Location, msg: impl Into<String>) -> NsplugError {
    NsplugError::At(Diagnostic::error(loc, msg))
}

fn check_ifndef(entry: &str, macros: &BTreeMap<String, String>) -> bool {
    if entry.is_empty() {
        return false;
    }
    let mut e = entry.to_string();
    loop {
        let clause = bite_x(&mut e, ' ');
        if clause.is_empty() {
            return true;
        }
        if macros.get(&clause).is_some_and(|v| !v.is_empty()) {
            return false;
        }
    }
}

/// UTF-8 text to the one-char-per-byte form.
fn to_l1(s: &str) -> String {
    s.bytes().map(|b| b as char).collect()
}

/// The one-char-per-byte form back to text (invalid UTF-8 replaced), for messages and paths.
fn from_l1(s: &str) -> String {
    let bytes: Vec<u8> = s.chars().map(|c| c as u32 as u8).collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Read a file, one char per byte.
///
/// Only regular files of at most [`MAX_FILE_BYTES`] are read (`/dev/zero` would never end);
/// anything else is an `InvalidInput` error.
fn read_latin1(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let (f, len) = open_bounded(path)?;
    let mut bytes = Vec::with_capacity(len as usize);
    f.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(invalid_input(format!("more than {MAX_FILE_BYTES} bytes")));
    }
    Ok(bytes.into_iter().map(|b| b as char).collect())
}

fn invalid_input(m: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, m)
}

/// Opens `path` if it is a regular file of at most [`MAX_FILE_BYTES`]: the file and its
/// length; anything else is an `InvalidInput` error.
fn open_bounded(path: &Path) -> std::io::Result<(std::fs::File, u64)> {
    let f = std::fs::File::open(path)?;
    let meta = f.metadata()?;
    if !meta.is_file() {
        return Err(invalid_input("not a regular file".to_string()));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(invalid_input(format!(
            "{} bytes, more than the {MAX_FILE_BYTES} read",
            meta.len()
        )));
    }
    Ok((f, meta.len()))
}

/// nsplug's fileBuffer: split on `\n`; the text after the last `\n` (possibly empty) is a line.
fn file_lines(text: &str) -> Vec<&str> {
    text.split('\n').collect()
}

/// The lines of one input, read one at a time (one char per byte), split as nsplug's
/// fileBuffer splits them: on `\n`, and the text after the last `\n` (possibly empty) is a
/// line. A file is read as it is expanded, never held whole (issue 18, finding 15).
enum Lines<'t> {
    /// Text in memory; `None` once the last line was returned.
    Text(Option<&'t [u8]>),
    File(FileLines),
}

struct FileLines {
    reader: std::io::BufReader<std::io::Take<std::fs::File>>,
    buf: Vec<u8>,
    read: u64,
    /// The last line read ended with `\n` (so one more, empty, line follows at the end).
    newline: bool,
    done: bool,
}

impl Lines<'_> {
    /// Opens a file for reading. Only regular files of at most [`MAX_FILE_BYTES`] are read
    /// (`/dev/zero` would never end); anything else is an `InvalidInput` error.
    fn open(path: &Path) -> std::io::Result<Lines<'static>> {
        use std::io::Read;
        let (f, _) = open_bounded(path)?;
        Ok(Lines::File(FileLines {
            reader: std::io::BufReader::with_capacity(64 << 10, f.take(MAX_FILE_BYTES + 1)),
            buf: Vec::new(),
            read: 0,
            newline: true,
            done: false,
        }))
    }

    fn next_line(&mut self) -> Option<std::io::Result<String>> {
        match self {
            Lines::Text(rest) => {
                let r = (*rest)?;
                let line = match r.iter().position(|&b| b == b'\n') {
                    Some(k) => {
                        *rest = Some(&r[k + 1..]);
                        &r[..k]
                    }
                    None => {
                        *rest = None;
                        r
                    }
                };
                Some(Ok(line.iter().map(|&b| b as char).collect()))
            }
            Lines::File(f) => {
                if f.done {
                    return None;
                }
                f.buf.clear();
                let n = match f.reader.read_until(b'\n', &mut f.buf) {
                    Ok(n) => n,
                    Err(e) => {
                        f.done = true;
                        return Some(Err(e));
                    }
                };
                f.read += n as u64;
                if f.read > MAX_FILE_BYTES {
                    f.done = true;
                    return Some(Err(invalid_input(format!("more than {MAX_FILE_BYTES} bytes"))));
                }
                if n == 0 {
                    f.done = true;
                    return f.newline.then(|| Ok(String::new()));
                }
                f.newline = f.buf.last() == Some(&b'\n');
                if f.newline {
                    f.buf.pop();
                }
                Some(Ok(f.buf.iter().map(|&b| b as char).collect()))
            }
        }
    }
}

/// Replace every occurrence, scanning left to right past each replacement.
pub(crate) fn find_replace(s: &str, from: &str, to: &str) -> String {
    if from.is_empty() {
        return s.to_string();
    }
    // Linear: scanning the input once is the same as scanning past each replacement.
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(k) = rest.find(from) {
        out.push_str(&rest[..k]);
        out.push_str(to);
        rest = &rest[k + from.len()..];
    }
    out.push_str(rest);
    out
}

fn compact_consecutive(s: &str, c: char) -> String {
    let mut out = String::with_capacity(s.len());
    let mut prev: Option<char> = None;
    for ch in s.chars() {
        if !(ch == c && prev == Some(c)) {
            out.push(ch);
        }
        prev = Some(ch);
    }
    out
}

fn is_chevroned(s: &str) -> bool {
    let m = strip_blank_ends(s);
    m.len() >= 2 && m.starts_with('<') && m.ends_with('>')
}

fn strip_chevrons(s: &str) -> String {
    let m = strip_blank_ends(s);
    if m.len() >= 2 && m.starts_with('<') && m.ends_with('>') {
        m[1..m.len() - 1].to_string()
    } else {
        m
    }
}

/// Part before the first `sep`, or all of it.
fn nibble_front(s: &str, sep: &str) -> String {
    match s.find(sep) {
        Some(k) => s[..k].to_string(),
        None => s.to_string(),
    }
}

/// MacroUtils getMacrosFromString for `$(..)` / `%(..)`.
fn macros_in(line: &str, fchar: char) -> Vec<String> {
    // The same walk as MacroUtils (bite to the next `fchar`, then `(NAME)`), by index: linear
    // however many unclosed `$(` the line holds.
    let mut out = Vec::new();
    if !line.contains(fchar) {
        return out;
    }
    let s = strip_blank_ends(line);
    let last_close = s.rfind(')');
    let mut pos = 0usize;
    loop {
        match s[pos..].find(fchar) {
            Some(k) => pos += k + fchar.len_utf8(),
            None => pos = s.len(),
        }
        // bite_x strips the blanks at the front of what is left.
        pos += s[pos..].len() - s[pos..].trim_start_matches([' ', '\t']).len();
        let rest = &s[pos..];
        if rest.len() > 2 && rest.starts_with('(') && last_close.is_some_and(|c| c >= pos) {
            let inner = &rest[1..];
            let k = inner.find(')').unwrap_or(inner.len());
            let m = strip_blank_ends(&inner[..k]);
            pos += 1 + (k + 1).min(inner.len());
            pos += s[pos..].len() - s[pos..].trim_start_matches([' ', '\t']).len();
            if !m.is_empty() {
                out.push(m);
            }
        }
        if pos >= s.len() || !s[pos..].contains(fchar) {
            break;
        }
    }
    out
}

fn macro_default(m: &str) -> String {
    if let Some(k) = m.find(":=") {
        return m[k + 2..].to_string();
    }
    if let Some(k) = m.find('=') {
        return m[k + 1..].to_string();
    }
    String::new()
}

fn expand_macros_with_default(line: &str) -> String {
    let m1 = macros_in(line, '$');
    let m2 = macros_in(line, '%');
    let mut line = line.to_string();
    let mut seen = std::collections::HashSet::new();
    for m in m1 {
        let repl = macro_default(&m);
        // A repeat is a no-op unless the default itself holds the macro text.
        if !repl.is_empty() && (seen.insert(m.clone()) || repl.contains("$(")) {
            line = find_replace(&line, &format!("$({m})"), &repl);
        }
    }
    for m in m2 {
        let repl = macro_default(&m);
        if !repl.is_empty() {
            line = find_replace(&line, &format!("%({m})"), &repl.to_ascii_uppercase());
        }
    }
    line
}

fn reduce_macros_to_base(line: &str, sep: &str, name: &str) -> String {
    if sep.is_empty() || name.is_empty() {
        return line.to_string();
    }
    // Only a macro written `NAME<sep>...` is reduced: without that text there is nothing to do.
    if !line.contains(&format!("{name}{sep}")) {
        return line.to_string();
    }
    let m1 = macros_in(line, '$');
    let m2 = macros_in(line, '%');
    let mut line = line.to_string();
    // Replacing `$(NAME)` by itself changes nothing: skip those (a line holding the macro
    // thousands of times would otherwise be rescanned once per occurrence).
    let mut seen = std::collections::HashSet::new();
    for m in m1 {
        let base = nibble_front(&m, sep);
        if base == name && m != base && seen.insert(('$', m.clone())) {
            line = find_replace(&line, &format!("$({m})"), &format!("$({base})"));
        }
    }
    for m in m2 {
        let base = nibble_front(&m, sep);
        if base == name && m != base && seen.insert(('%', m.clone())) {
            line = find_replace(&line, &format!("%({m})"), &format!("%({base})"));
        }
    }
    line
}

// ---- the command line ----

/// Parsed `nsplug` command line.
#[derive(Debug, Clone, Default)]
pub struct NsplugArgs {
    /// The input file.
    pub input: Option<PathBuf>,
    /// The output file.
    pub output: Option<PathBuf>,
    /// `-f`: overwrite the output file.
    pub force: bool,
    /// `-t`: write to stdout instead of the output file.
    pub terminal: bool,
    /// `-x`: read `INPUTx` instead when it exists.
    pub xfile: bool,
    /// `-h`: print the usage.
    pub help: bool,
    /// `-v`: print the version.
    pub version: bool,
    /// The expander configured from the arguments (macros, paths, modes).
    pub expander: Nsplug,
    /// Warnings from `--macros=` files.
    pub warnings: Vec<Diagnostic>,
}

/// Parse nsplug's command line (`args` without the program name): `IN OUT` must be the first two
/// arguments that are not flags, as in nsplug (which takes `argv[1]` and `argv[2]`).
pub fn parse_args(args: &[String]) -> Result<NsplugArgs, NsplugError> {
    let mut a = NsplugArgs::default();
    parse_args_into(args, &mut a)?;
    Ok(a)
}

/// [`parse_args`] with relative paths (input, output, `.` of the include path, macro files)
/// resolved against `base` instead of the working directory.
pub fn parse_args_in(args: &[String], base: &Path) -> Result<NsplugArgs, NsplugError> {
    let mut a = NsplugArgs::default();
    a.expander = a.expander.with_base_dir(base);
    parse_args_into(args, &mut a)?;
    Ok(a)
}

fn parse_args_into(args: &[String], a: &mut NsplugArgs) -> Result<(), NsplugError> {
    let mut i = 0;
    while i < args.len() {
        let arg = args[i].as_str();
        let pos = i + 1; // nsplug's argv index
        match arg {
            "-h" | "--help" | "-help" => a.help = true,
            "-v" | "-V" | "--version" | "-version" => a.version = true,
            "-f" | "--force" => a.force = true,
            "-x" | "--xfile" => a.xfile = true,
            "-s" | "--strict" => a.expander.undefined = UndefinedMacros::Strict,
            "-l" | "--lenient" => a.expander.undefined = UndefinedMacros::Lenient,
            "-i" | "--interactive" => a.expander.interactive = true,
            "-I" | "--impatient" => {
                a.expander.interactive = true;
                a.expander.impatient = true;
            }
            "-t" | "--terminal" => a.terminal = true,
            "-p" | "--path" => {
                let Some(d) = args.get(i + 1) else {
                    return Err(NsplugError::Usage(format!("{arg} needs a directory")));
                };
                a.expander.add_path(d);
                i += 1;
            }
            _ if arg.starts_with("--path=") => a.expander.add_path(&arg[7..]),
            _ if arg.starts_with("--tag=") => a.expander.tag = arg[6..].to_string(),
            _ if arg.starts_with("--macros=") => {
                let w = a.expander.add_macro_file(Path::new(&arg[9..]))?;
                a.warnings.extend(w);
            }
            _ if pos == 1 => a.input = Some(PathBuf::from(arg)),
            _ if pos == 2 => a.output = Some(PathBuf::from(arg)),
            _ if arg.starts_with('-') && !arg.contains('=') && arg.len() > 1 => {
                // nsplug defines an unknown flag as a macro; we do the same but say so.
                a.warnings.push(Diagnostic::warning(
                    Location::new("<command line>", 0, 0),
                    format!("unknown option '{arg}' taken as a macro defined without value"),
                ));
                a.expander.define_arg(arg);
            }
            _ => a.expander.define_arg(arg),
        }
        i += 1;
    }
    Ok(())
}

/// Run nsplug with a command line; returns the process exit code. Messages go to `err`.
pub fn run_cli(args: &[String], err: &mut dyn Write) -> u8 {
    match run_cli_inner(args, err) {
        Ok(code) => code,
        Err(e) => {
            let _ = writeln!(err, "nsplug: {e}");
            1
        }
    }
}

const USAGE: &str =
    "usage: nsplug IN OUT [MACRO=VAL ...] [MACRO ...] [-f] [-x] [-s] [-l] [-i] [-I] [-t]\n\
                     \x20             [--path=DIR:DIR] [-p DIR] [--tag=TAG] [--macros=FILE]\n";

/// [`run_cli`] with relative paths resolved against `base`.
pub fn run_cli_in(args: &[String], base: &Path, err: &mut dyn Write) -> u8 {
    match parse_args_in(args, base).and_then(|a| run_parsed(a, err)) {
        Ok(code) => code,
        Err(e) => {
            let _ = writeln!(err, "nsplug: {e}");
            1
        }
    }
}

fn run_cli_inner(args: &[String], err: &mut dyn Write) -> Result<u8, NsplugError> {
    let a = parse_args(args)?;
    run_parsed(a, err)
}

fn run_parsed(a: NsplugArgs, err: &mut dyn Write) -> Result<u8, NsplugError> {
    if a.help {
        let _ = write!(err, "{USAGE}");
        return Ok(0);
    }
    if a.version {
        let _ = writeln!(err, "nsplug (mmocic {})", env!("CARGO_PKG_VERSION"));
        return Ok(0);
    }
    for w in &a.warnings {
        let _ = writeln!(err, "{w}");
    }
    let Some(mut input) = a.input.clone() else {
        return Err(NsplugError::Usage(format!("an input file must be provided\n{USAGE}")));
    };
    let Some(output) = a.output.clone() else {
        return Err(NsplugError::Usage(format!("an output file must be provided\n{USAGE}")));
    };
    if a.xfile {
        let mut x = input.clone().into_os_string();
        x.push("x");
        if a.expander.resolve(&x.to_string_lossy()).is_file() {
            input = PathBuf::from(x);
        }
    }
    let exp = if a.expander.interactive {
        let impatient = a.expander.impatient;
        let mut ask = |d: &Diagnostic| -> bool {
            eprintln!("{d}\nContinue? [Y/n]");
            let mut answer = String::new();
            loop {
                answer.clear();
                if std::io::stdin().lock().read_line(&mut answer).unwrap_or(0) == 0 {
                    return false;
                }
                match answer.trim() {
                    "" | "y" | "Y" => return true,
                    "n" | "N" => return false,
                    _ if impatient => return false,
                    _ => eprintln!("Continue? [Y/n]"),
                }
            }
        };
        a.expander.expand_file_interactive(&input, &mut ask)?
    } else {
        a.expander.expand_file(&input)?
    };
    for w in &exp.warnings {
        let _ = writeln!(err, "{w}");
    }
    let bytes = exp.bytes();
    if a.terminal {
        let mut so = std::io::stdout().lock();
        so.write_all(bytes)
            .map_err(|source| NsplugError::Io { path: "<stdout>".into(), source })?;
        return Ok(0);
    }
    let out_path = a.expander.resolve(&output.to_string_lossy());
    if out_path.exists() && !a.force {
        return Err(NsplugError::OutputExists(output));
    }
    std::fs::write(&out_path, bytes).map_err(|source| NsplugError::Io { path: output, source })?;
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exp(text: &str, args: &[&str]) -> String {
        let mut n = Nsplug::new();
        for a in args {
            n.define_arg(a);
        }
        n.expand_str(text, Path::new("t.txt")).unwrap().to_text()
    }

    #[test]
    fn helpers() {
        assert_eq!(parse_string("a,,b,", ','), ["a", "", "b"]);
        assert_eq!(parse_string(",a", ','), ["", "a"]);
        assert!(parse_string("", ',').is_empty());
        assert_eq!(find_replace("aXbX", "X", "XX"), "aXXbXX");
        let mut s = "f.txt <t>".to_string();
        assert_eq!(rbite_x(&mut s, ' '), "<t>");
        assert_eq!(s, "f.txt");
        assert_eq!(macros_in("a=$(X=1) $(Y)", '$'), ["X=1", "Y"]);
        assert_eq!(compact_consecutive("a   b  c", ' '), "a b c");
    }

    #[test]
    fn basics() {
        assert_eq!(exp("x=$(A)\n", &["A=1"]), "x=1\n\n");
        assert_eq!(exp("x=%(A)", &["A=abc"]), "x=ABC\n");
        assert_eq!(exp("x=$(A) $(B)", &["A=1"]), "x=$(A) $(B)\n");
        assert_eq!(exp("#ifdef A\nyes\n#else\nno\n#endif", &["A"]), "yes\n");
        assert_eq!(exp("#ifdef A\nyes\n#else\nno\n#endif", &["A="]), "no\n");
        assert_eq!(exp("#ifndef A B\nyes\n#endif", &[]), "yes\n");
    }

    #[test]
    fn bytes_pass_through() {
        let dir = std::env::temp_dir().join(format!("mmocic-mf-bytes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let input: &[u8] = b"a = $(A)\r\n\xff\xfe caf\xc3\xa9 \t\n#ifdef A\nx\n#endif";
        std::fs::write(dir.join("in.txt"), input).unwrap();
        let mut n = Nsplug::new().with_base_dir(&dir);
        n.define_arg("A=\u{e9}");
        let out = n.expand_file(Path::new("in.txt")).unwrap().to_bytes();
        // CR kept, invalid UTF-8 kept, tab kept, UTF-8 macro value inserted as its bytes,
        // no trailing empty line (no final newline).
        assert_eq!(out, b"a = \xc3\xa9\r\n\xff\xfe caf\xc3\xa9 \t\nx\n".to_vec());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Finding 15: files are read a line at a time; the lines must split exactly as
    /// nsplug's fileBuffer (and `expand_str`) split them, whatever the line ends.
    #[test]
    fn issue_18_streamed_file_lines_split_as_nsplug_file_buffer() {
        let dir = std::env::temp_dir().join(format!("mmocic-mf-stream-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cases: [&[u8]; 9] =
            [b"", b"\n", b"a", b"a\n", b"a\n\n", b"\r\n", b"a\nb", b"\n\nx\n\n\n", b"\xff\n\xfe"];
        for (k, input) in cases.iter().enumerate() {
            let name = format!("in{k}.txt");
            std::fs::write(dir.join(&name), input).unwrap();
            let n = Nsplug::new().with_base_dir(&dir);
            let from_file = n.expand_file(Path::new(&name)).unwrap();
            let want: Vec<&[u8]> = input.split(|&b| b == b'\n').collect();
            let got: Vec<&[u8]> = from_file.lines().map(|l| l.text).collect();
            assert_eq!(got, want, "case {k}: {input:?}");
            let numbers: Vec<u32> = from_file.lines().map(|l| l.line).collect();
            assert_eq!(numbers, (1..=want.len() as u32).collect::<Vec<_>>(), "case {k}");
            if let Ok(text) = std::str::from_utf8(input) {
                let from_str = n.expand_str(text, Path::new(&name)).unwrap();
                assert_eq!(from_str.bytes(), from_file.bytes(), "case {k}");
            }
        }
        // An include is streamed too, and its lines keep their own origin.
        std::fs::write(dir.join("top.txt"), b"x\n#include inc.txt\ny").unwrap();
        std::fs::write(dir.join("inc.txt"), b"i1\ni2").unwrap();
        let e = Nsplug::new().with_base_dir(&dir).expand_file(Path::new("top.txt")).unwrap();
        assert_eq!(e.bytes(), b"x\ni1\ni2\ny\n");
        assert_eq!(e.origin(3), Some((Path::new("inc.txt"), 2)));
        assert_eq!(e.origin(4), Some((Path::new("top.txt"), 3)));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn errors_have_lines() {
        let n = Nsplug::new();
        let e = n.expand_str("a\n#endif\n", Path::new("t.txt")).unwrap_err();
        assert_eq!(e.to_string(), "t.txt:2:1: #endif with no open #ifdef or #ifndef");
        let e = n.expand_str("a\n  #else\n", Path::new("t.txt")).unwrap_err();
        assert!(e.to_string().starts_with("t.txt:2:3: dangling #else"));
    }
}
