//! The `.moos` mission file reader (moos-wire.md §14.4, helm.md §14).
//!
//! The reading rules follow core-moos' `CMOOSFileReader` / `CProcessConfigReader`:
//!
//! * A *valid line* is a line with leading/trailing blanks trimmed that is not empty and does not
//!   start with `//`. A later `//` cuts a trailing comment; with verbatim quoting on (the default)
//!   the first `"..."` section of a line loses its quotes and protects a `//` inside it.
//! * `define: NAME = VALUE` lines (anywhere) define file variables, the last definition of a name
//!   wins; `${NAME}` is replaced by a file variable or else an environment variable.
//! * Global lookup ([`MoosFile::global`]) scans **every** `KEY = VALUE` line of the file from the
//!   top, including lines inside process blocks; the first case-insensitive key match wins, and
//!   key and value have all blanks removed.
//! * `ProcessConfig = NAME` (blanks removed, case-insensitive) followed by a line starting `{`
//!   opens a block that ends at the first line starting `}`. Only the first block of a name is
//!   ever read by an app.
//! * An app's block list ([`ProcessConfig::entries`]) is what `GetConfiguration` hands to apps:
//!   blanks removed from key and value, entries with an empty value dropped unless the line holds
//!   `[` or `]`, and **reverse file order**. [`ProcessConfig::in_file_order`] gives file order.
//!   [`ProcessConfig::get`] is `GetConfigurationParam`: first match in file order; its
//!   [`Entry::spaced`] value keeps inner blanks.
//!
//! Deviations (all reported as diagnostics instead of being silently accepted):
//! * an unknown `${NAME}` is an error (C++ prints a message and substitutes the bare name);
//!   an unterminated `${` or an empty `${}` is an error (C++ drops the rest of the line);
//! * an unclosed block, a `{` or `}` out of place, a `ProcessConfig` line inside a block and
//!   `ProcessConfig = NAME {` on one line are errors (C++ silently misreads or ignores them);
//! * duplicate top-level global keys and duplicate process blocks are errors (C++ silently uses
//!   only the first);
//! * lines the C++ reader ignores (no `=`, empty value) are warnings;
//! * `GetConfigurationParam` stops its search at a `[..]` line without value (returning
//!   "not found" for every key after it); our [`ProcessConfig::get`] skips such lines.
//! * lines longer than 1999 bytes are read whole (C++ `getline` into a 2000-byte buffer fails
//!   and stops reading the file), with a warning.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::text::{col_of, eq_nocase, is_blank, lines, remove_blanks, skip_blanks, trim_blanks};
use crate::{Diagnostic, Location, ParseError};

/// One `KEY = VALUE` line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// Key with all blanks removed (as the C++ reader compares it; compare case-insensitively).
    pub key: String,
    /// Value with all blanks removed (what `GetValue` and `GetConfiguration` hand to apps).
    pub value: String,
    /// Value with leading/trailing blanks trimmed and inner blanks kept (what
    /// `GetConfigurationParam` hands to apps).
    pub spaced: String,
    /// Where the key starts.
    pub location: Location,
    /// Where the value starts (just after the `=` and blanks).
    pub value_location: Location,
}

impl Entry {
    /// Whether the key matches `key` case-insensitively (blanks in `key` ignored).
    pub fn is(&self, key: &str) -> bool {
        eq_nocase(&self.key, &remove_blanks(key))
    }
}

/// A `ProcessConfig = NAME { ... }` block.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProcessConfig {
    /// The block name (blanks removed), e.g. `pHelmIvP`.
    pub name: String,
    /// The parameters in the order `CProcessConfigReader::GetConfiguration` hands them to apps:
    /// **reverse file order**, blanks removed, empty values dropped (unless `[`/`]` on the line).
    pub entries: Vec<Entry>,
    /// Location of the `ProcessConfig` line.
    pub location: Location,
    /// Location of the closing `}`.
    pub end: Location,
}

impl ProcessConfig {
    /// `GetConfigurationParam` semantics: the first entry in file order whose key matches
    /// case-insensitively.
    pub fn get(&self, key: &str) -> Option<&Entry> {
        let key = remove_blanks(key);
        self.in_file_order().find(|e| !e.key.is_empty() && eq_nocase(&e.key, &key))
    }

    /// Every entry with this key, in file order.
    pub fn get_all<'a>(&'a self, key: &str) -> impl Iterator<Item = &'a Entry> + 'a {
        let key = remove_blanks(key);
        self.in_file_order().filter(move |e| eq_nocase(&e.key, &key))
    }

    /// The entries in file order.
    pub fn in_file_order(&self) -> impl DoubleEndedIterator<Item = &Entry> + '_ {
        self.entries.iter().rev()
    }
}

/// One option of a `Run` line (`NewConsole = false`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunOption {
    /// The option's name.
    pub key: String,
    /// Its value.
    pub value: String,
}

/// One `Run = PROGRAM [@ OPTIONS] [~ MOOSNAME [ARGS]]` line of the ANTLER block.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AntlerRun {
    /// The executable (as written; may contain a path).
    pub program: String,
    /// Options after `@`, in order.
    pub options: Vec<RunOption>,
    /// The MOOS name after `~`, if given.
    pub alias: Option<String>,
    /// Words after the MOOS name.
    pub args: Vec<String>,
    /// Location of the `Run` line.
    pub location: Location,
}

impl AntlerRun {
    /// The MOOS name: the alias, else the program's base name.
    pub fn moos_name(&self) -> &str {
        match &self.alias {
            Some(a) => a,
            None => self.program.rsplit('/').next().unwrap_or(&self.program),
        }
    }

    /// An option value by case-insensitive key.
    pub fn option(&self, key: &str) -> Option<&str> {
        self.options.iter().find(|o| eq_nocase(&o.key, key)).map(|o| o.value.as_str())
    }

    /// `NewConsole = true`.
    pub fn new_console(&self) -> bool {
        self.option("NewConsole").is_some_and(|v| eq_nocase(v, "true"))
    }

    /// `InhibitMOOSParams = true`.
    pub fn inhibit_moos_params(&self) -> bool {
        self.option("InhibitMOOSParams").is_some_and(|v| eq_nocase(v, "true"))
    }

    /// The extra argv entries named by `ExtraProcessParams = PARAM`: the comma-separated value
    /// of `PARAM` in the ANTLER block (empty if absent).
    pub fn extra_process_params(&self, file: &MoosFile) -> Vec<String> {
        let Some(param) = self.option("ExtraProcessParams") else {
            return Vec::new();
        };
        let Some(block) = file.process_config("ANTLER") else {
            return Vec::new();
        };
        match block.get(param) {
            Some(e) => e
                .spaced
                .split(',')
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .collect(),
            None => Vec::new(),
        }
    }
}

/// The ANTLER block, interpreted.
#[derive(Debug, Clone, PartialEq)]
pub struct Antler {
    /// The `Run` lines in launch (file) order.
    pub runs: Vec<AntlerRun>,
    /// `MSBetweenLaunches` (default 1000).
    pub ms_between_launches: u64,
    /// `ExecutablePath`, unless absent or `SYSTEMPATH`.
    pub executable_path: Option<String>,
    /// Location of the block's `ProcessConfig` line.
    pub location: Location,
}

/// Options of the reader.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    /// `"..."` protects `//` and loses its quotes (CMOOSFileReader default: on; pHelmIvP: off).
    pub verbatim_quoting: bool,
    /// Look `${NAME}` up in the process environment when no `define:` gives it (C++ does).
    pub use_env: bool,
    /// Extra variables for `${NAME}` consulted before the environment (tests, tools).
    pub vars: HashMap<String, String>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions { verbatim_quoting: true, use_env: true, vars: HashMap::new() }
    }
}

/// A parsed `.moos` file.
#[derive(Debug, Clone)]
pub struct MoosFile {
    path: PathBuf,
    /// Every `KEY = VALUE` line of the file, file order (global lookup scans these), as
    /// places in `globals`, `processes` and `other_pairs`: each entry is kept once (issue 18,
    /// finding 15: a million-line file held every entry twice).
    pairs: Vec<PairAt>,
    /// `KEY = VALUE` lines that are neither globals nor block parameters apps see (the
    /// `ProcessConfig = NAME` lines, parameters with an empty value).
    other_pairs: Vec<Entry>,
    /// Top-level `KEY = VALUE` lines (outside process blocks), file order.
    globals: Vec<Entry>,
    /// Process blocks, file order.
    processes: Vec<ProcessConfig>,
    /// `define:` variables (last definition wins).
    defines: Vec<Entry>,
    antler: Option<Antler>,
    /// Warnings found while reading.
    warnings: Vec<Diagnostic>,
}

/// Where one `KEY = VALUE` line of the file is kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PairAt {
    /// `globals[i]`.
    Global(u32),
    /// Block `p`, parameter `k` in file order (`entries` hold them reversed).
    Block(u32, u32),
    /// `other_pairs[i]`.
    Other(u32),
}

fn idx(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// A line as `GetNextValidLine` returns it, with its origin.
struct ValidLine<'t> {
    /// 1-based line number.
    line: u32,
    /// The original text of the line.
    raw: &'t str,
    /// After trimming, comment removal, quote handling and `${}` expansion.
    text: String,
    /// Byte offset in `raw` where `text` starts (first non-blank).
    start: usize,
}

const MAXLINE: usize = 1999;

impl MoosFile {
    /// Read and parse a file (no nsplug expansion).
    pub fn read(path: &Path) -> Result<MoosFile, ParseError> {
        let text = crate::read_text(path)?;
        MoosFile::parse(&text, path)
    }

    /// Expand a template with nsplug (strict, in the file's folder, see
    /// [`crate::expand_template`]) and parse the result; locations point into the template and
    /// its includes.
    pub fn read_template(path: &Path, macros: &[&str]) -> Result<MoosFile, ParseError> {
        let e = crate::expand_template(path, macros)?;
        let (file, diags) =
            MoosFile::parse_diagnostics(&e.to_text(), path, &ReadOptions::default());
        let warnings = ParseError::from_diagnostics(crate::remap_all(&e, diags))?;
        let mut file = MoosFile { warnings, ..file };
        file.map_locations(&|l| e.remap(l));
        Ok(file)
    }

    /// Rewrite every location (e.g. from expanded text back to a template).
    pub fn map_locations(&mut self, f: &dyn Fn(&Location) -> Location) {
        let fe = |e: &mut Entry| {
            e.location = f(&e.location);
            e.value_location = f(&e.value_location);
        };
        self.other_pairs.iter_mut().for_each(fe);
        self.globals.iter_mut().for_each(fe);
        self.defines.iter_mut().for_each(fe);
        for p in &mut self.processes {
            p.entries.iter_mut().for_each(fe);
            p.location = f(&p.location);
            p.end = f(&p.end);
        }
        if let Some(a) = &mut self.antler {
            a.location = f(&a.location);
            for r in &mut a.runs {
                r.location = f(&r.location);
            }
        }
        for w in &mut self.warnings {
            w.location = f(&w.location);
        }
    }

    /// Parse text; `path` is used for locations only.
    pub fn parse(text: &str, path: &Path) -> Result<MoosFile, ParseError> {
        Self::parse_with(text, path, &ReadOptions::default())
    }

    /// Parse with explicit reader options.
    pub fn parse_with(text: &str, path: &Path, opts: &ReadOptions) -> Result<MoosFile, ParseError> {
        let (file, diags) = Self::parse_diagnostics(text, path, opts);
        let diags = ParseError::from_diagnostics(diags)?;
        let mut file = file;
        file.warnings = diags;
        Ok(file)
    }

    /// Parse and return every diagnostic (errors and warnings) together with the best-effort
    /// structure; used by `mmocic check`.
    pub fn parse_diagnostics(
        text: &str,
        path: &Path,
        opts: &ReadOptions,
    ) -> (MoosFile, Vec<Diagnostic>) {
        let mut p = Parser { path, file: path.into(), opts, diags: Vec::new() };
        let file = p.run(text);
        let mut diags = p.diags;
        diags.sort_by(|a, b| a.location.cmp(&b.location));
        (file, diags)
    }

    /// The file this was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// C++ `GetValue` semantics: the first `KEY = VALUE` line anywhere in the file (including
    /// inside process blocks) whose key matches case-insensitively.
    pub fn global(&self, key: &str) -> Option<&Entry> {
        let key = remove_blanks(key);
        self.all_pairs().find(|e| eq_nocase(&e.key, &key))
    }

    fn pair(&self, at: PairAt) -> Option<&Entry> {
        match at {
            PairAt::Global(i) => self.globals.get(i as usize),
            PairAt::Block(p, k) => {
                let pc = self.processes.get(p as usize)?;
                pc.entries.get(pc.entries.len().checked_sub(1 + k as usize)?)
            }
            PairAt::Other(i) => self.other_pairs.get(i as usize),
        }
    }

    /// The top-level `KEY = VALUE` lines (outside blocks), file order.
    pub fn globals(&self) -> &[Entry] {
        &self.globals
    }

    /// Every `KEY = VALUE` line of the file in file order (what a global lookup scans).
    pub fn all_pairs(&self) -> impl Iterator<Item = &Entry> + '_ {
        self.pairs.iter().filter_map(|a| self.pair(*a))
    }

    /// The block an app named `app` reads: the first `ProcessConfig = NAME` whose name matches
    /// case-insensitively.
    pub fn process_config(&self, app: &str) -> Option<&ProcessConfig> {
        let app = remove_blanks(app);
        self.processes.iter().find(|p| eq_nocase(&p.name, &app))
    }

    /// Every process block in file order (duplicates included).
    pub fn process_configs(&self) -> &[ProcessConfig] {
        &self.processes
    }

    /// The `define:` variables.
    pub fn defines(&self) -> &[Entry] {
        &self.defines
    }

    /// The ANTLER block, if present.
    pub fn antler(&self) -> Option<&Antler> {
        self.antler.as_ref()
    }

    /// Warnings found while reading (things the C++ reader silently ignores).
    pub fn warnings(&self) -> &[Diagnostic] {
        &self.warnings
    }
}

struct Parser<'a> {
    path: &'a Path,
    /// `path`, shared by every location.
    file: std::sync::Arc<Path>,
    opts: &'a ReadOptions,
    diags: Vec<Diagnostic>,
}

impl Parser<'_> {
    fn loc(&self, line: u32, col: u32) -> Location {
        Location::shared(&self.file, line, col)
    }

    fn err(&mut self, line: u32, col: u32, msg: impl Into<String>) {
        let l = self.loc(line, col);
        self.diags.push(Diagnostic::error(l, msg));
    }

    fn warn(&mut self, line: u32, col: u32, msg: impl Into<String>) {
        let l = self.loc(line, col);
        self.diags.push(Diagnostic::warning(l, msg));
    }

    /// `GetNextValidLine` minus variable expansion: trim, skip comments, cut trailing comments.
    fn valid_lines<'t>(&mut self, text: &'t str) -> Vec<ValidLine<'t>> {
        let mut out = Vec::new();
        for (i, raw) in lines(text).into_iter().enumerate() {
            let line = (i + 1) as u32;
            if raw.len() > MAXLINE {
                // Deviation: C++ getline into a 2000-byte buffer fails here and stops reading.
                self.warn(
                    line,
                    1,
                    "line longer than 1999 bytes (the C++ reader stops reading here)",
                );
            }
            let trimmed = trim_blanks(raw);
            if trimmed.is_empty() || trimmed.starts_with("//") {
                continue;
            }
            let start =
                raw.len() - raw.trim_start_matches(|c: char| is_blank(c) || c == '\n').len();
            let text = cut_comment(trimmed, self.opts.verbatim_quoting);
            out.push(ValidLine { line, raw, text, start });
        }
        out
    }

    fn run(&mut self, text: &str) -> MoosFile {
        let mut lines = self.valid_lines(text);

        // define: pass (no substitution; last definition wins).
        let mut defines: Vec<Entry> = Vec::new();
        let mut vars: HashMap<String, String> = HashMap::new();
        for vl in &lines {
            if let Some(k) = vl.text.find("define:") {
                let rest = &vl.text[k + "define:".len()..];
                if let Some(e) = self.pair_entry(vl, rest, vl.start + k + "define:".len()) {
                    if let Some(prev) = defines.iter().find(|d| d.key == e.key) {
                        if prev.value != e.value {
                            let (l, c) = (e.location.line, e.location.col);
                            let msg = format!(
                                "define: {} redefined (first at {}); the last definition is used",
                                e.key, prev.location
                            );
                            self.warn(l, c, msg);
                        }
                    }
                    vars.insert(e.key.clone(), e.value.clone());
                    defines.push(e);
                }
            }
        }
        // ${NAME} expansion.
        for vl in &mut lines {
            if vl.text.contains("${") {
                let (expanded, problems) = expand_vars(&vl.text, &vars, self.opts);
                for (off, msg) in problems {
                    let col = col_of(vl.raw, vl.start + off);
                    self.err(vl.line, col, msg);
                }
                vl.text = expanded;
            }
        }

        let mut pairs: Vec<PairAt> = Vec::new();
        let mut other_pairs: Vec<Entry> = Vec::new();
        // First global / block of each name (lowercase), for the duplicate checks.
        let mut global_names: HashMap<String, usize> = HashMap::new();
        let mut block_names: HashMap<String, usize> = HashMap::new();
        let mut globals: Vec<Entry> = Vec::new();
        let mut processes: Vec<ProcessConfig> = Vec::new();

        let mut i = 0;
        while i < lines.len() {
            let vl = &lines[i];
            let compact = remove_blanks(&vl.text);
            let col0 = col_of(vl.raw, vl.start);
            if let LineKind::ProcessConfig(name) = classify(&compact) {
                let name = name.to_string();
                if let Some(e) = self.pair_entry(vl, &vl.text, vl.start) {
                    pairs.push(PairAt::Other(idx(other_pairs.len())));
                    other_pairs.push(e);
                }
                let here = self.loc(vl.line, col0);
                let mut name = name;
                let body_start;
                if let Some(k) = name.find('{') {
                    let c = col_of(vl.raw, vl.start + vl.text.find('{').unwrap_or(0));
                    self.err(
                        vl.line,
                        c,
                        "'{' must be on its own line after 'ProcessConfig = NAME' \
                         (the MOOS reader would look for an app named with the brace)",
                    );
                    if name.len() > k + 1 {
                        let c2 = c + 1;
                        self.warn(vl.line, c2, "text after '{' is ignored by the MOOS reader");
                    }
                    name.truncate(k);
                    // Recover: read the block as if the brace were on its own line.
                    body_start = i + 1;
                } else {
                    // The next valid line must start with '{'.
                    let Some(open) = lines.get(i + 1) else {
                        self.err(
                            vl.line,
                            col0,
                            format!("expected '{{' after 'ProcessConfig = {name}'"),
                        );
                        break;
                    };
                    if !matches!(classify(&remove_blanks(&open.text)), LineKind::Open(_)) {
                        let c = col_of(open.raw, open.start);
                        self.err(
                            open.line,
                            c,
                            format!("expected '{{' to open the block of 'ProcessConfig = {name}'"),
                        );
                        if matches!(
                            classify(&remove_blanks(&open.text)),
                            LineKind::ProcessConfig(_)
                        ) {
                            i += 1;
                            continue;
                        }
                        // Recover: read the block as if the brace were there.
                        body_start = i + 1;
                    } else {
                        if open.text.len() > 1 {
                            let c = col_of(open.raw, open.start + 1);
                            self.warn(open.line, c, "text after '{' is ignored by the MOOS reader");
                        }
                        body_start = i + 2;
                    }
                }
                if name.is_empty() {
                    self.err(vl.line, col0, "ProcessConfig without a name");
                }
                // Body.
                let mut file_order: Vec<Entry> = Vec::new();
                let mut j = body_start;
                let mut end = None;
                while j < lines.len() {
                    let bl = &lines[j];
                    let bcompact = remove_blanks(&bl.text);
                    let bcol = col_of(bl.raw, bl.start);
                    let kind = classify(&bcompact);
                    if let LineKind::Close(after) = kind {
                        if !after.is_empty() {
                            self.warn(
                                bl.line,
                                bcol + 1,
                                "text after '}' is ignored by the MOOS reader",
                            );
                        }
                        end = Some(self.loc(bl.line, bcol));
                        break;
                    }
                    if matches!(kind, LineKind::Open(_)) {
                        self.err(
                            bl.line,
                            bcol,
                            format!("unexpected '{{' inside block '{name}' (blocks do not nest)"),
                        );
                        j += 1;
                        continue;
                    }
                    if matches!(kind, LineKind::ProcessConfig(_)) {
                        self.err(
                            bl.line,
                            bcol,
                            format!(
                                "'ProcessConfig' inside block '{name}' opened at {here}: missing '}}'"
                            ),
                        );
                        break;
                    }
                    match kind {
                        LineKind::Other => {
                            if bcompact.contains('[') || bcompact.contains(']') {
                                // Kept by GetConfiguration as a key without value.
                                let loc = self.loc(bl.line, bcol);
                                let e = Entry {
                                    key: bcompact.clone(),
                                    value: String::new(),
                                    spaced: String::new(),
                                    value_location: loc.clone(),
                                    location: loc,
                                };
                                file_order.push(e);
                            } else {
                                self.warn(
                                    bl.line,
                                    bcol,
                                    "line is not 'KEY = VALUE'; MOOS apps ignore it",
                                );
                            }
                        }
                        _ => {
                            if let Some(e) = self.pair_entry(bl, &bl.text, bl.start) {
                                let here_at =
                                    PairAt::Block(idx(processes.len()), idx(file_order.len()));
                                if e.key.is_empty() {
                                    self.warn(bl.line, bcol, "parameter without a key");
                                    pairs.push(here_at);
                                    file_order.push(e);
                                } else if e.value.is_empty()
                                    && !(bcompact.contains('[') || bcompact.contains(']'))
                                {
                                    let msg = format!(
                                        "parameter '{}' has an empty value; MOOS apps never see it",
                                        e.key
                                    );
                                    self.warn(bl.line, bcol, msg);
                                    pairs.push(PairAt::Other(idx(other_pairs.len())));
                                    other_pairs.push(e);
                                } else {
                                    pairs.push(here_at);
                                    file_order.push(e);
                                }
                            }
                        }
                    }
                    j += 1;
                }
                let Some(end) = end else {
                    if j >= lines.len() {
                        self.err(
                            vl.line,
                            col0,
                            format!("block 'ProcessConfig = {name}' is never closed with '}}'"),
                        );
                    }
                    // A ProcessConfig inside: resume there.
                    file_order.reverse();
                    block_names.entry(name.to_ascii_lowercase()).or_insert(processes.len());
                    processes.push(ProcessConfig {
                        name,
                        entries: file_order,
                        location: here.clone(),
                        end: here,
                    });
                    i = j;
                    continue;
                };
                let first =
                    block_names.get(&name.to_ascii_lowercase()).and_then(|&k| processes.get(k));
                if let Some(first) = first {
                    let msg = format!(
                        "duplicate block 'ProcessConfig = {name}' (first at {}); MOOS apps \
                         only read the first",
                        first.location
                    );
                    self.err(vl.line, col0, msg);
                }
                file_order.reverse();
                block_names.entry(name.to_ascii_lowercase()).or_insert(processes.len());
                processes.push(ProcessConfig { name, entries: file_order, location: here, end });
                i = j + 1;
                continue;
            }
            // Top level.
            let top = classify(&compact);
            if let LineKind::Open(_) | LineKind::Close(_) = top {
                let b = if matches!(top, LineKind::Open(_)) { '{' } else { '}' };
                self.err(vl.line, col0, format!("stray '{b}' outside a ProcessConfig block"));
            } else if let LineKind::Pair(..) = top {
                if let Some(e) = self.pair_entry(vl, &vl.text, vl.start) {
                    if e.key.is_empty() {
                        self.warn(vl.line, col0, "global entry without a key");
                    }
                    pairs.push(PairAt::Global(idx(globals.len())));
                    let lower = e.key.to_ascii_lowercase();
                    if !e.key.is_empty() && !e.key.starts_with("define:") {
                        let first = global_names.get(&lower).and_then(|&k| globals.get(k));
                        if let Some(first) = first {
                            let msg = format!(
                                "duplicate global key '{}' (first at {}); MOOS apps only read \
                                 the first",
                                e.key, first.location
                            );
                            self.err(vl.line, col0, msg);
                        }
                    }
                    global_names.entry(lower).or_insert(globals.len());
                    globals.push(e);
                }
            } else {
                self.warn(vl.line, col0, "line is not 'KEY = VALUE'; MOOS apps ignore it");
            }
            i += 1;
        }

        let antler = processes
            .iter()
            .find(|p| eq_nocase(&p.name, "ANTLER"))
            .cloned()
            .map(|pc| self.antler(&pc));

        let file = MoosFile {
            path: self.path.to_path_buf(),
            pairs,
            other_pairs,
            globals,
            processes,
            defines,
            antler,
            warnings: Vec::new(),
        };

        // A global shadowed by an earlier in-block line of the same key: one pass over the
        // lines for the first line of each global key.
        let mut first_of: HashMap<String, Option<&Entry>> =
            file.globals.iter().map(|g| (g.key.to_ascii_lowercase(), None)).collect();
        for e in file.all_pairs() {
            if let Some(slot @ None) = first_of.get_mut(&e.key.to_ascii_lowercase()) {
                *slot = Some(e);
            }
        }
        for g in &file.globals {
            if let Some(Some(first)) = first_of.get(&g.key.to_ascii_lowercase()) {
                if first.location != g.location {
                    let msg = format!(
                        "global '{}' is shadowed by the earlier line at {} (a global lookup \
                         returns the first match anywhere in the file)",
                        g.key, first.location
                    );
                    self.diags.push(Diagnostic::warning(g.location.clone(), msg));
                }
            }
        }
        file
    }

    /// Split `text` (a suffix of `vl.text` starting at byte `raw_off` of `vl.raw`, best effort)
    /// into an entry at the first `=`. None if there is no `=`.
    fn pair_entry(&self, vl: &ValidLine<'_>, text: &str, raw_off: usize) -> Option<Entry> {
        let eq = text.find('=')?;
        let key_part = &text[..eq];
        let val_part = &text[eq + 1..];
        let key_off = skip_blanks(vl.raw, raw_off);
        // Column of the value: after the '=' in the raw line when it can be found there.
        let raw_eq = vl.raw[key_off.min(vl.raw.len())..].find('=').map(|k| k + key_off);
        let val_col = match raw_eq {
            Some(e) => col_of(vl.raw, skip_blanks(vl.raw, e + 1)),
            None => col_of(vl.raw, key_off),
        };
        Some(Entry {
            key: remove_blanks(key_part),
            value: remove_blanks(val_part),
            spaced: trim_blanks(val_part).to_string(),
            location: self.loc(vl.line, col_of(vl.raw, key_off)),
            value_location: self.loc(vl.line, val_col),
        })
    }

    fn antler(&mut self, pc: &ProcessConfig) -> Antler {
        let mut runs = Vec::new();
        for e in pc.in_file_order() {
            if !eq_nocase(&e.key, "Run") {
                continue;
            }
            match parse_run(&e.spaced) {
                Ok((program, options, alias, args)) => runs.push(AntlerRun {
                    program,
                    options,
                    alias,
                    args,
                    location: e.location.clone(),
                }),
                Err(msg) => {
                    let l = e.value_location.clone();
                    self.diags.push(Diagnostic::error(l, msg));
                }
            }
        }
        let mut ms_between_launches = 1000;
        if let Some(e) = pc.get("MSBetweenLaunches") {
            match e.value.parse::<u64>() {
                Ok(v) => ms_between_launches = v,
                Err(_) => {
                    let msg = format!(
                        "MSBetweenLaunches: '{}' is not a non-negative integer (milliseconds)",
                        e.spaced
                    );
                    self.diags.push(Diagnostic::error(e.value_location.clone(), msg));
                }
            }
        }
        let executable_path = pc
            .get("ExecutablePath")
            .map(|e| e.value.clone())
            .filter(|v| !eq_nocase(v, "SYSTEMPATH") && !v.is_empty());
        Antler { runs, ms_between_launches, executable_path, location: pc.location.clone() }
    }
}

/// How the MOOS reader sees a line, given with all blanks removed (a small nom grammar; the
/// alternatives are tried in the order the C++ reader tests them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LineKind<'a> {
    /// `ProcessConfig=NAME` (case-insensitive keyword).
    ProcessConfig(&'a str),
    /// A line starting with `{`: the text after it.
    Open(&'a str),
    /// A line starting with `}`: the text after it.
    Close(&'a str),
    /// `KEY=VALUE`, split at the first `=` (the key may be empty).
    Pair(&'a str, &'a str),
    /// Anything else (no `=`).
    Other,
}

fn classify(compact: &str) -> LineKind<'_> {
    use nom::branch::alt;
    use nom::bytes::complete::{tag_no_case, take_till};
    use nom::character::complete::char;
    use nom::combinator::{map, rest};
    use nom::sequence::{preceded, separated_pair};
    use nom::IResult;

    let parsed: IResult<&str, LineKind<'_>> = alt((
        map(preceded(tag_no_case("processconfig="), rest), LineKind::ProcessConfig),
        map(preceded(char('{'), rest), LineKind::Open),
        map(preceded(char('}'), rest), LineKind::Close),
        map(separated_pair(take_till(|c| c == '='), char('='), rest), |(k, v)| {
            LineKind::Pair(k, v)
        }),
    ))(compact);
    parsed.map(|(_, k)| k).unwrap_or(LineKind::Other)
}

/// A parsed `Run` value: (program, options, alias, args).
type RunParts = (String, Vec<RunOption>, Option<String>, Vec<String>);

/// Parse the value of a `Run` line: `PROGRAM [@ OPTIONS] [~ MOOSNAME [ARGS]]`.
fn parse_run(v: &str) -> Result<RunParts, String> {
    use nom::bytes::complete::take_till1;
    use nom::character::complete::space0;
    use nom::sequence::preceded;
    use nom::IResult;

    fn program(i: &str) -> IResult<&str, &str> {
        preceded(space0, take_till1(|c: char| c == '@' || c == '~' || c == ' ' || c == '\t'))(i)
    }

    let (rest, prog) = program(v).map_err(|_| format!("Run = '{v}': missing program name"))?;
    let rest = rest.trim_start();
    let (opts_part, alias_part) = match rest.find('~') {
        Some(k) => (&rest[..k], Some(&rest[k + 1..])),
        None => (rest, None),
    };
    let opts_part = opts_part.trim();
    let mut options = Vec::new();
    if !opts_part.is_empty() {
        let Some(o) = opts_part.strip_prefix('@') else {
            return Err(format!("Run = '{v}': expected '@ OPTIONS' or '~ NAME' after the program"));
        };
        for item in o.split(',') {
            let item = item.trim();
            if item.is_empty() {
                continue;
            }
            let Some((k, val)) = item.split_once('=') else {
                return Err(format!("Run = '{v}': option '{item}' is not KEY=VALUE"));
            };
            options.push(RunOption { key: remove_blanks(k), value: remove_blanks(val) });
        }
    }
    let (alias, args) = match alias_part {
        None => (None, Vec::new()),
        Some(a) => {
            let mut words = a.split_whitespace().map(str::to_string);
            match words.next() {
                Some(name) => (Some(name), words.collect()),
                None => return Err(format!("Run = '{v}': missing MOOS name after '~'")),
            }
        }
    };
    Ok((prog.to_string(), options, alias, args))
}

/// Trailing-comment removal with verbatim quoting, as `GetNextValidLine` does it.
fn cut_comment(line: &str, verbatim_quoting: bool) -> String {
    let mut s = line.to_string();
    let mut nc = s.find("//");
    if verbatim_quoting {
        if let Some(s1) = s.find('"') {
            if let Some(k) = s[s1 + 1..].find('"') {
                let s2 = s1 + 1 + k;
                let inner = s[s1 + 1..s2].to_string();
                s.replace_range(s1..=s2, &inner);
                // C++ re-searches when the first quote precedes the comment (or there is none).
                if nc.is_none_or(|c| s1 < c) {
                    let from = s2 - 1;
                    nc = s.get(from..).and_then(|t| t.find("//")).map(|k| k + from);
                }
            }
        }
    }
    if let Some(c) = nc {
        if c <= s.len() {
            s.truncate(c);
        }
    }
    s
}

/// `${NAME}` expansion; returns the new text and (byte offset, message) problems.
fn expand_vars(
    text: &str,
    vars: &HashMap<String, String>,
    opts: &ReadOptions,
) -> (String, Vec<(usize, String)>) {
    let mut out = String::new();
    let mut problems = Vec::new();
    let mut pos = 0;
    while let Some(k) = text[pos..].find("${") {
        let start = pos + k;
        out.push_str(&text[pos..start]);
        let after = start + 2;
        let Some(e) = text[after..].find('}') else {
            problems.push((start, "unterminated '${'".to_string()));
            out.push_str(&text[start..]);
            return (out, problems);
        };
        let name = &text[after..after + e];
        if name.is_empty() {
            problems.push((start, "empty '${}'".to_string()));
        } else if let Some(v) = vars.get(name).or_else(|| opts.vars.get(name)) {
            out.push_str(v);
        } else if let Some(v) = opts.use_env.then(|| std::env::var(name).ok()).flatten() {
            out.push_str(&v);
        } else {
            problems.push((
                start,
                format!(
                    "undefined variable '${{{name}}}' (no 'define:' and no environment variable)"
                ),
            ));
            out.push_str(name);
        }
        pos = after + e + 1;
    }
    out.push_str(&text[pos..]);
    (out, problems)
}

/// A MOOS global whose value its typed reader ([`MoosFile::server_port`] and the others)
/// refuses; `location` is where the value starts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: {key} {value:?} {why}")]
pub struct GlobalError {
    /// The global's name as MOOS spells it (`ServerPort`, `MOOSTimeWarp`, ...).
    pub key: &'static str,
    /// The value as written (blanks removed).
    pub value: String,
    /// Where the value starts.
    pub location: Location,
    /// Why it is refused (`is not a port number`, ...).
    pub why: &'static str,
}

/// The typed reader of the MOOS globals every app and the DB read (CMOOSApp's
/// `ServerHost`, `ServerPort`, `MOOSTimeWarp`, `Community`, and the `LatOrigin` /
/// `LongOrigin` of the geodesy): one place for the names and the value rules. Each lookup is
/// [`MoosFile::global`] (the first matching line anywhere in the file, case-insensitive).
impl MoosFile {
    fn typed_global<T>(
        &self,
        key: &'static str,
        why: &'static str,
        parse: impl FnOnce(&str) -> Option<T>,
    ) -> Result<Option<T>, GlobalError> {
        match self.global(key) {
            None => Ok(None),
            Some(e) => parse(&e.value).map(Some).ok_or_else(|| GlobalError {
                key,
                value: e.value.clone(),
                location: e.value_location.clone(),
                why,
            }),
        }
    }

    /// `ServerHost` (where a client connects), as written.
    pub fn server_host(&self) -> Option<&str> {
        self.global("ServerHost").map(|e| e.value.as_str())
    }

    /// `Community` (the community name), as written.
    pub fn community(&self) -> Option<&str> {
        self.global("Community").map(|e| e.value.as_str())
    }

    /// `ServerPort` of a client: a port number 1..=65535.
    pub fn server_port(&self) -> Result<Option<u16>, GlobalError> {
        self.typed_global("ServerPort", "is not a port number", parse_server_port)
    }

    /// `MOOSTimeWarp` of a client: a number in (0, 400].
    pub fn time_warp(&self) -> Result<Option<f64>, GlobalError> {
        self.typed_global("MOOSTimeWarp", "must be in (0, 400]", parse_time_warp)
    }

    /// `LatOrigin`: a finite number.
    pub fn lat_origin(&self) -> Result<Option<f64>, GlobalError> {
        self.typed_global("LatOrigin", "is not a number", finite)
    }

    /// `LongOrigin`: a finite number.
    pub fn long_origin(&self) -> Result<Option<f64>, GlobalError> {
        self.typed_global("LongOrigin", "is not a number", finite)
    }
}

/// A client's `ServerPort` (global or `--serverport`): a port number 1..=65535.
pub fn parse_server_port(v: &str) -> Option<u16> {
    v.trim().parse::<u16>().ok().filter(|p| *p > 0)
}

/// A client's `MOOSTimeWarp` (global or command line): a number in (0, 400].
pub fn parse_time_warp(v: &str) -> Option<f64> {
    v.trim().parse::<f64>().ok().filter(|w| w.is_finite() && *w > 0.0 && *w <= 400.0)
}

fn finite(v: &str) -> Option<f64> {
    v.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_17_typed_globals_read_once_with_their_locations() {
        let text = "ServerHost = 10.0.0.2\nservERPORT = 9101\nMOOSTimeWarp = 10\n\
                    Community = alpha\nLatOrigin = 43.8\nLongOrigin = -70.3\n";
        let f = MoosFile::parse(text, Path::new("m.moos")).unwrap();
        assert_eq!(f.server_host(), Some("10.0.0.2"));
        assert_eq!(f.server_port(), Ok(Some(9101)));
        assert_eq!(f.time_warp(), Ok(Some(10.0)));
        assert_eq!(f.community(), Some("alpha"));
        assert_eq!(f.lat_origin(), Ok(Some(43.8)));
        assert_eq!(f.long_origin(), Ok(Some(-70.3)));
        let empty = MoosFile::parse("", Path::new("e.moos")).unwrap();
        assert_eq!((empty.server_port(), empty.time_warp()), (Ok(None), Ok(None)));
        assert_eq!(empty.lat_origin(), Ok(None));
        let bad = MoosFile::parse(
            "ServerPort = 0\nMOOSTimeWarp = 500\nLatOrigin = north\n",
            Path::new("b.moos"),
        )
        .unwrap();
        assert_eq!(
            bad.server_port().unwrap_err().to_string(),
            "b.moos:1:14: ServerPort \"0\" is not a port number"
        );
        assert_eq!(
            bad.time_warp().unwrap_err().to_string(),
            "b.moos:2:16: MOOSTimeWarp \"500\" must be in (0, 400]"
        );
        assert_eq!(
            bad.lat_origin().unwrap_err().to_string(),
            "b.moos:3:13: LatOrigin \"north\" is not a number"
        );
    }

    /// Finding 15: every entry is kept once; the global lookup still scans every line in
    /// file order (block parameters, empty values and `ProcessConfig` lines included).
    #[test]
    fn issue_18_each_entry_kept_once_global_lookup_and_shadow_warning() {
        let text = "ProcessConfig = A\n{\n  Port = 1\n  Empty =\n}\nport = 2\nOther = 3\n";
        let (f, diags) =
            MoosFile::parse_diagnostics(text, Path::new("m.moos"), &ReadOptions::default());
        let keys: Vec<&str> = f.all_pairs().map(|e| e.key.as_str()).collect();
        assert_eq!(keys, ["ProcessConfig", "Port", "Empty", "port", "Other"]);
        let port = f.global("PORT").expect("port");
        assert_eq!((port.value.as_str(), port.location.line), ("1", 3));
        assert_eq!(f.global("empty").map(|e| e.location.line), Some(4));
        assert_eq!(f.global("other").map(|e| e.value.as_str()), Some("3"));
        let shadow: Vec<_> = diags.iter().filter(|d| d.message.contains("shadowed")).collect();
        assert_eq!(shadow.len(), 1, "{diags:?}");
        assert_eq!(shadow[0].location.line, 6);
        assert!(shadow[0].message.contains("m.moos:3:3"), "{}", shadow[0].message);
    }

    fn p(text: &str) -> MoosFile {
        MoosFile::parse(text, Path::new("t.moos")).unwrap()
    }

    #[test]
    fn line_classes() {
        assert_eq!(classify("ProcessConfig=A"), LineKind::ProcessConfig("A"));
        assert_eq!(classify("processconfig=A{"), LineKind::ProcessConfig("A{"));
        assert_eq!(classify("{x"), LineKind::Open("x"));
        assert_eq!(classify("}"), LineKind::Close(""));
        assert_eq!(classify("a=b=c"), LineKind::Pair("a", "b=c"));
        assert_eq!(classify("=b"), LineKind::Pair("", "b"));
        assert_eq!(classify("word"), LineKind::Other);
        assert_eq!(classify(""), LineKind::Other);
    }

    #[test]
    fn comments_and_quotes() {
        assert_eq!(cut_comment("a = b // c", true), "a = b ");
        assert_eq!(cut_comment("a = \"x//y\" // c", true), "a = x//y ");
        assert_eq!(cut_comment("a = \"x//y\" // c", false), "a = \"x");
        assert_eq!(cut_comment("a = x // \"c\"", true), "a = x ");
    }

    #[test]
    fn blocks_and_globals() {
        let f = p("ServerPort = 9000\nCommunity = al pha\nProcessConfig = A\n{\n x = 1\n y = 2 3\n empty =\n}\n");
        assert_eq!(f.global("serverport").unwrap().value, "9000");
        assert_eq!(f.global("community").unwrap().value, "alpha");
        let a = f.process_config("a").unwrap();
        let keys: Vec<_> = a.entries.iter().map(|e| e.key.as_str()).collect();
        assert_eq!(keys, ["y", "x"]);
        assert_eq!(a.get("Y").unwrap().spaced, "2 3");
        assert_eq!(a.get("Y").unwrap().value, "23");
        assert_eq!(a.get("x").unwrap().location.to_string(), "t.moos:5:2");
        assert_eq!(f.global("x").unwrap().value, "1");
        assert_eq!(f.warnings().len(), 1);
    }

    #[test]
    fn extra_params() {
        let f = p("ProcessConfig = ANTLER\n{\n Run = pX @ ExtraProcessParams = XP ~ x1\n XP = --a=1, --b\n}\n");
        let run = &f.antler().unwrap().runs[0];
        assert_eq!(run.extra_process_params(&f), ["--a=1", "--b"]);
    }

    #[test]
    fn defines() {
        let f = p("define: P = 9001\nServerPort = ${P}\n");
        assert_eq!(f.global("ServerPort").unwrap().value, "9001");
        assert!(MoosFile::parse("X = ${NOPE_NOT_SET_ANYWHERE}\n", Path::new("t")).is_err());
    }

    #[test]
    fn run_lines() {
        let f = p("ProcessConfig = ANTLER\n{\n MSBetweenLaunches = 5\n Run = MOOSDB @ NewConsole = false\n Run = pHelmIvP @ NewConsole = true ~ helm1\n}\n");
        let a = f.antler().unwrap();
        assert_eq!(a.ms_between_launches, 5);
        assert_eq!(a.runs.len(), 2);
        assert_eq!(a.runs[0].moos_name(), "MOOSDB");
        assert_eq!(a.runs[1].moos_name(), "helm1");
        assert!(a.runs[1].new_console());
    }
}
