//! The `.bhv` behavior file reader (helm.md §7–§12; MOOS-IvP `Populator_BehaviorSet`,
//! `BehaviorSpec`, `ModeEntry`, `IvPBehavior::setParam`).
//!
//! Reading rules as the helm applies them:
//! * lines ending with `\` (last non-blank character) are joined with the next line;
//! * lines are trimmed; a line starting with `//` or `#` is a comment (it counts as a blank line,
//!   which matters only to end a mode entry), `//` later in a line starts a trailing comment;
//! * a leading `{` or `}` on a line with more text and a trailing `{` are separate lines; a
//!   trailing `}` after other text is **not** (MOOS-IvP counting defect: `x = 1 }` is the
//!   parameter `x` with value `1 }`; we warn about it);
//! * top level: `initialize[_] VAR = VAL, ...`, `Behavior = KIND { ... }`,
//!   `set VAR = VALUE { conditions } [ELSE]`, and ignored `{ ... }` blocks; anything else is an
//!   error (the C++ helm aborts the behavior set and goes MALCONFIG).
//!
//! The data model keeps every behavior parameter as `(name, value, location)` in file order;
//! the common parameters of helm.md §7 are identified and type-checked ([`CommonParam`]), the
//! behavior-specific ones are left as strings for the behavior (or a [`crate::check`] registry).
//!
//! Deviations: a file that ends inside a behavior block or a `set` block is an error (C++
//! silently drops that behavior or carries the state into the next file); a mode entry still
//! open at the end of a file without trailing newline is closed (C++ would lose it); a bad
//! `templating` value, a bad flag condition and a mode variable with blanks are errors (C++
//! ignores them silently); physical lines longer than 4999 bytes are not split.

use std::path::{Path, PathBuf};

use crate::logic::{ConditionError, LogicCondition};
use crate::mbutils::{
    atof, bite, bite_x, is_number, parse_string, parse_string_q, set_boolean_on_string,
    strip_blank_ends,
};
use crate::text::col_of;
use crate::{Diagnostic, Location, ParseError};

/// A value posted by the helm, typed the way MOOS-IvP's "auto" VarDataPair types it
/// ([`Value::auto`](crate::Value::auto)): the crate's one [`Value`](crate::Value).
pub use crate::value::Value as PostValue;

/// One `initialize` assignment.
#[derive(Debug, Clone, PartialEq)]
pub struct InitEntry {
    /// The variable.
    pub var: String,
    /// The value, typed as the helm posts it.
    pub value: PostValue,
    /// The value as written.
    pub raw_value: String,
    /// `initialize_`: posted only if nobody else posted VAR first.
    pub deferred: bool,
    /// Where the line is.
    pub location: Location,
}

/// One condition line of a mode entry.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeCondition {
    /// The condition.
    pub condition: LogicCondition,
    /// The first `VAR = X` condition on the entry's own mode variable (its "prefix" condition).
    pub is_mode_var: bool,
    /// Where the condition line is.
    pub location: Location,
}

/// A `set VAR = VALUE { ... } [ELSE]` entry.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeEntry {
    /// The mode variable (`MODE` in `set MODE = VALUE`).
    pub var: String,
    /// The value set when the conditions hold.
    pub value: String,
    /// The body's condition lines, in file order.
    pub conditions: Vec<ModeCondition>,
    /// The else value, if given.
    pub else_value: Option<String>,
    /// The parent mode (`X` of the first `VAR = X` body condition).
    pub prefix: Option<String>,
    /// Location of the `set` line.
    pub location: Location,
}

/// The flag parameters (helm.md §7, §10.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FlagKind {
    /// `runflag`: posted when the behavior is running.
    Run,
    /// `runxflag`: posted when it stops running.
    RunX,
    /// `activeflag`: posted when it becomes active.
    Active,
    /// `inactiveflag`: posted when it becomes inactive.
    Inactive,
    /// `idleflag`: posted when it becomes idle.
    Idle,
    /// `endflag`: posted when it completes.
    End,
    /// `spawnflag`: posted when it is spawned from a template.
    Spawn,
    /// `spawnxflag`: posted when a spawn is refused.
    SpawnX,
    /// `configflag`: posted once, when it is configured.
    Config,
}

/// A flag value: `[post_tag] [#dest_tag] VAR = VALUE [ [if] CONDITION ]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Flag {
    /// `@cpa`, `<50`, ... (lower-cased).
    pub post_tag: Option<String>,
    /// `group`, `all`, `group+`, `all+` (lower-cased).
    pub dest_tag: Option<String>,
    /// The variable.
    pub var: String,
    /// The value as written (macros such as `$[OWNSHIP]` are expanded at posting time).
    pub raw_value: String,
    /// The value, typed as the helm posts it.
    pub value: PostValue,
    /// `if CONDITION`: post only when it holds.
    pub condition: Option<LogicCondition>,
}

/// Templating mode of a behavior block (helm.md §9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Templating {
    /// No `templating` line.
    #[default]
    Disallowed,
    /// `templating = disallow`.
    Disallow,
    /// `templating = spawn`: only a template.
    Spawn,
    /// `templating = clone`: template and live behavior.
    Clone,
}

/// A common (IvPBehavior) parameter, interpreted.
#[derive(Debug, Clone, PartialEq)]
pub enum CommonParam {
    /// `name`.
    Name(String),
    /// `pwt`: priority weight.
    Pwt(f64),
    /// `condition`: one run condition (all must hold).
    Condition(LogicCondition),
    /// `updates`: the variable that carries parameter updates.
    Updates(String),
    /// `None` = no time limit.
    Duration(Option<f64>),
    /// `duration_status`: the variable that gets the time remaining.
    DurationStatus(String),
    /// `duration_reset`: `VAR=VALUE` that restarts the duration clock.
    DurationReset {
        /// The variable.
        var: String,
        /// The value that resets.
        value: String,
    },
    /// `duration_idle_decay`: whether the clock runs while idle.
    DurationIdleDecay(bool),
    /// `perpetual`: whether the behavior stays after it completes.
    Perpetual(bool),
    /// One of the flags, with its value.
    Flag(FlagKind, Flag),
    /// `clearall` for that flag list.
    ClearFlags(FlagKind),
    /// `nostarve`: variables that must be updated within a time.
    NoStarve {
        /// The variables.
        vars: Vec<String>,
        /// The time limit (s).
        seconds: f64,
    },
    /// `post_mapping`: post `from` under the name `to` (`SILENT` drops it).
    PostMapping {
        /// The variable the behavior posts.
        from: String,
        /// The name it is posted under.
        to: String,
    },
    /// `comms_policy`: `open`, `lean` or `dire`.
    CommsPolicy(String),
    /// `build_info`: the IvP build settings, as written.
    BuildInfo(String),
    /// `precision`: `normal` or `quick`.
    Precision(String),
    /// `us`: the ownship name.
    Us(String),
    /// `templating`.
    Templating(Templating),
    /// `max_spawnings`: how many behaviors a template may spawn.
    MaxSpawnings(u32),
}

/// One `param = value` line of a behavior block.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// Lower-cased, a leading `_` removed (how the helm matches it).
    pub name: String,
    /// As written.
    pub raw_name: String,
    /// Trimmed value, inner blanks kept.
    pub value: String,
    /// Location of the parameter name.
    pub location: Location,
    /// Location of the value.
    pub value_location: Location,
    /// Set when `name` is a common parameter (helm.md §7) and its value is valid.
    pub common: Option<CommonParam>,
}

impl Param {
    /// Whether `name` is one of the common parameters of helm.md §7.
    pub fn is_common(&self) -> bool {
        is_common_name(&self.name)
    }
}

/// A `Behavior = KIND { ... }` block.
#[derive(Debug, Clone, PartialEq)]
pub struct BehaviorSpec {
    /// The behavior type (`BHV_Waypoint`, ...).
    pub kind: String,
    /// Location of the `Behavior` line.
    pub location: Location,
    /// Location of the closing `}`.
    pub end: Location,
    /// Every parameter line in file order (common and behavior-specific).
    pub params: Vec<Param>,
}

impl BehaviorSpec {
    /// The behavior name (`name` or `descriptor`; the last one given wins).
    pub fn name(&self) -> Option<&str> {
        self.params.iter().rev().find_map(|p| match &p.common {
            Some(CommonParam::Name(n)) => Some(n.as_str()),
            _ => None,
        })
    }

    /// Priority weight (default 100; the last `pwt`/`priwt`/`priority` wins).
    pub fn pwt(&self) -> f64 {
        self.params
            .iter()
            .rev()
            .find_map(|p| match p.common {
                Some(CommonParam::Pwt(w)) => Some(w),
                _ => None,
            })
            .unwrap_or(100.0)
    }

    /// All `condition` lines, in order.
    pub fn conditions(&self) -> impl Iterator<Item = &LogicCondition> + '_ {
        self.params.iter().filter_map(|p| match &p.common {
            Some(CommonParam::Condition(c)) => Some(c),
            _ => None,
        })
    }

    /// The `updates` variable (last wins).
    pub fn updates(&self) -> Option<&str> {
        self.params.iter().rev().find_map(|p| match &p.common {
            Some(CommonParam::Updates(u)) if !u.is_empty() => Some(u.as_str()),
            _ => None,
        })
    }

    /// `perpetual` (last wins; false without the line).
    pub fn perpetual(&self) -> bool {
        self.params
            .iter()
            .rev()
            .find_map(|p| match p.common {
                Some(CommonParam::Perpetual(b)) => Some(b),
                _ => None,
            })
            .unwrap_or(false)
    }

    /// Templating mode (spec-level `templating` line, last wins).
    pub fn templating(&self) -> Templating {
        self.params
            .iter()
            .rev()
            .find_map(|p| match p.common {
                Some(CommonParam::Templating(t)) => Some(t),
                _ => None,
            })
            .unwrap_or_default()
    }

    /// Flags of one kind in effect after `clearall` lines are applied.
    pub fn flags(&self, kind: FlagKind) -> Vec<&Flag> {
        let mut out = Vec::new();
        for p in &self.params {
            match &p.common {
                Some(CommonParam::Flag(k, f)) if *k == kind => out.push(f),
                Some(CommonParam::ClearFlags(k)) if *k == kind => out.clear(),
                _ => {}
            }
        }
        out
    }

    /// The last parameter with this (case-insensitive, `_`-prefix-insensitive) name.
    pub fn get(&self, name: &str) -> Option<&Param> {
        let n = normalize_param_name(name);
        self.params.iter().rev().find(|p| p.name == n)
    }

    /// Every parameter with this name, in order.
    pub fn get_all<'a>(&'a self, name: &str) -> impl Iterator<Item = &'a Param> + 'a {
        let n = normalize_param_name(name);
        self.params.iter().filter(move |p| p.name == n)
    }

    /// The behavior-specific parameters (not common ones), in order.
    pub fn specific_params(&self) -> impl Iterator<Item = &Param> + '_ {
        self.params.iter().filter(|p| !p.is_common())
    }
}

/// A parsed `.bhv` file.
#[derive(Debug, Clone, PartialEq)]
pub struct BhvFile {
    /// The file read.
    pub path: PathBuf,
    /// The `initialize` lines, in file order.
    pub initializes: Vec<InitEntry>,
    /// The `set` mode entries, in file order.
    pub modes: Vec<ModeEntry>,
    /// The `Behavior` blocks, in file order.
    pub behaviors: Vec<BehaviorSpec>,
    /// Warnings (things the helm silently accepts).
    pub warnings: Vec<Diagnostic>,
}

impl BhvFile {
    /// Read and parse the file at `path`.
    pub fn read(path: &Path) -> Result<BhvFile, ParseError> {
        let text = crate::read_text(path)?;
        BhvFile::parse(&text, path)
    }

    /// Expand a template with nsplug (strict, in the file's folder, see
    /// [`crate::expand_template`]) and parse the result; locations point into the template.
    pub fn read_template(path: &Path, macros: &[&str]) -> Result<BhvFile, ParseError> {
        let e = crate::expand_template(path, macros)?;
        let (file, diags) = BhvFile::parse_diagnostics(&e.to_text(), path);
        let warnings = ParseError::from_diagnostics(crate::remap_all(&e, diags))?;
        let mut file = BhvFile { warnings, ..file };
        file.map_locations(&|l| e.remap(l));
        Ok(file)
    }

    /// Rewrite every location (e.g. from expanded text back to a template).
    pub fn map_locations(&mut self, f: &dyn Fn(&Location) -> Location) {
        for i in &mut self.initializes {
            i.location = f(&i.location);
        }
        for m in &mut self.modes {
            m.location = f(&m.location);
            for c in &mut m.conditions {
                c.location = f(&c.location);
            }
        }
        for b in &mut self.behaviors {
            b.location = f(&b.location);
            b.end = f(&b.end);
            for p in &mut b.params {
                p.location = f(&p.location);
                p.value_location = f(&p.value_location);
            }
        }
        for w in &mut self.warnings {
            w.location = f(&w.location);
        }
    }

    /// Read several files in the helm's order (byte-wise ascending file name, duplicates
    /// removed), as `behaviors = ...` lines of pHelmIvP name them.
    pub fn read_all(paths: &[PathBuf]) -> Result<Vec<BhvFile>, ParseError> {
        let mut v: Vec<&PathBuf> = paths.iter().collect();
        v.sort_by(|a, b| a.as_os_str().as_encoded_bytes().cmp(b.as_os_str().as_encoded_bytes()));
        v.dedup();
        v.into_iter().map(|p| BhvFile::read(p)).collect()
    }

    /// Parse; the first error aborts (as the helm does), warnings are kept in `warnings`.
    pub fn parse(text: &str, path: &Path) -> Result<BhvFile, ParseError> {
        let (file, diags) = BhvFile::parse_diagnostics(text, path);
        let warnings = ParseError::from_diagnostics(diags)?;
        Ok(BhvFile { warnings, ..file })
    }

    /// Parse and return every diagnostic; the structure holds what could be read. (After an
    /// error the reader resynchronizes at the next top-level keyword.)
    pub fn parse_diagnostics(text: &str, path: &Path) -> (BhvFile, Vec<Diagnostic>) {
        let mut p = Reader::new(path);
        p.run(text);
        p.finish()
    }

    /// The behavior with this name.
    pub fn behavior(&self, name: &str) -> Option<&BehaviorSpec> {
        self.behaviors.iter().find(|b| b.name() == Some(name))
    }

    /// The mode variables in first-declaration order.
    pub fn mode_vars(&self) -> Vec<&str> {
        let mut v: Vec<&str> = Vec::new();
        for m in &self.modes {
            if !v.contains(&m.var.as_str()) {
                v.push(&m.var);
            }
        }
        v
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Top,
    MiscDefining,
    MiscDefinedIsh,
    BhvDeclared,
    BhvDefining,
    SetDeclared,
    SetDefining,
    SetDefinedIsh,
}

struct Reader {
    path: PathBuf,
    mode: Mode,
    diags: Vec<Diagnostic>,
    initializes: Vec<InitEntry>,
    modes: Vec<ModeEntry>,
    behaviors: Vec<BehaviorSpec>,
    cur_bhv: Option<BehaviorSpec>,
    cur_set: Option<ModeEntry>,
    /// After an error: skip until a top-level keyword.
    recovering: bool,
}

/// One piece of a physical line handed to the line handler.
struct Piece<'a> {
    text: &'a str,
    line: u32,
    /// Byte offset of `text` in `raw`.
    off: usize,
    raw: &'a str,
}

impl Piece<'_> {
    fn loc_of(&self, path: &Path, sub: &str) -> Location {
        // Column of `sub` inside this piece of the raw line.
        let base = self.off;
        let k = self.text.find(sub).map(|k| base + k).unwrap_or(base);
        Location::new(path, self.line, col_of(self.raw, k))
    }
}

impl Reader {
    fn new(path: &Path) -> Self {
        Reader {
            path: path.to_path_buf(),
            mode: Mode::Top,
            diags: Vec::new(),
            initializes: Vec::new(),
            modes: Vec::new(),
            behaviors: Vec::new(),
            cur_bhv: None,
            cur_set: None,
            recovering: false,
        }
    }

    fn error(&mut self, loc: Location, msg: impl Into<String>) {
        self.diags.push(Diagnostic::error(loc, msg));
        self.recovering = true;
    }

    /// An error in a value: reported, but the structure is intact (no resynchronization).
    fn value_error(&mut self, loc: Location, msg: impl Into<String>) {
        self.diags.push(Diagnostic::error(loc, msg));
    }

    fn warn(&mut self, loc: Location, msg: impl Into<String>) {
        self.diags.push(Diagnostic::warning(loc, msg));
    }

    fn run(&mut self, text: &str) {
        // Join '\'-terminated lines (fileBufferSlash); remember the first physical line.
        let physical: Vec<&str> = text.split('\n').collect();
        let mut i = 0;
        while i < physical.len() {
            let first = i;
            let mut joined = String::new();
            loop {
                let raw = physical[i];
                let t = raw.trim_end_matches([' ', '\t', '\r']);
                if t.ends_with('\\') && i + 1 < physical.len() {
                    joined.push_str(&t[..t.len() - 1]);
                    i += 1;
                } else {
                    joined.push_str(raw);
                    break;
                }
            }
            i += 1;
            if joined.len() > 4999 {
                let loc = Location::new(&self.path, (first + 1) as u32, 1);
                self.warn(loc, "line longer than 4999 bytes (the C++ reader splits it)");
            }
            self.physical_line(&joined, (first + 1) as u32);
        }
        // End of input (after an error the reader is resynchronizing: no cascade).
        let eof = Location::new(&self.path, physical.len() as u32, 1);
        if self.recovering {
            return;
        }
        match self.mode {
            Mode::SetDefinedIsh => self.close_set(None),
            Mode::BhvDeclared | Mode::BhvDefining => {
                let at = self.cur_bhv.as_ref().map(|b| b.location.clone()).unwrap_or(eof);
                self.diags.push(Diagnostic::error(at, "behavior block is never closed with '}'"));
            }
            Mode::SetDeclared | Mode::SetDefining => {
                let at = self.cur_set.as_ref().map(|s| s.location.clone()).unwrap_or(eof);
                self.diags.push(Diagnostic::error(at, "mode block is never closed with '}'"));
            }
            Mode::MiscDefining => {
                self.diags.push(Diagnostic::error(eof, "'{' block is never closed with '}'"));
            }
            Mode::Top | Mode::MiscDefinedIsh => {}
        }
    }

    fn physical_line(&mut self, raw: &str, line: u32) {
        let lead = raw.len() - raw.trim_start_matches([' ', '\t']).len();
        let line_s = strip_blank_ends(raw);
        let is_comment = line_s.starts_with("//") || line_s.starts_with('#');
        if is_comment {
            // Comment lines behave as blank lines.
            self.handle(Piece { text: "", line, off: lead, raw });
            return;
        }
        let mut body: &str = &line_s;
        let mut off = lead;
        let mut pre = None;
        let mut post = None;
        if body.len() > 1 && (body.starts_with('{') || body.starts_with('}')) {
            pre = Some(&body[..1]);
            body = &body[1..];
            off += 1;
        }
        if body.len() > 1 && body.ends_with('{') {
            post = Some(body.len() - 1);
        }
        if let Some(p) = pre {
            self.handle(Piece { text: p, line, off: lead, raw });
        }
        match post {
            Some(k) => {
                self.handle(Piece { text: &body[..k], line, off, raw });
                self.handle(Piece { text: "{", line, off: off + k, raw });
            }
            None => self.handle(Piece { text: body, line, off, raw }),
        }
    }

    fn handle(&mut self, piece: Piece<'_>) {
        // Trailing comment and blanks.
        let cut = match piece.text.find("//") {
            Some(k) => &piece.text[..k],
            None => piece.text,
        };
        let lead = cut.len() - cut.trim_start_matches([' ', '\t']).len();
        let line = strip_blank_ends(cut);
        let piece = Piece { text: &line, line: piece.line, off: piece.off + lead, raw: piece.raw };
        let here = piece.loc_of(&self.path, &line);

        if line.is_empty() {
            match self.mode {
                Mode::MiscDefinedIsh => self.mode = Mode::Top,
                Mode::SetDefinedIsh => self.close_set(None),
                _ => {}
            }
            return;
        }

        let head = head(&line);
        if self.recovering {
            if head == Head::Other {
                return;
            }
            self.recovering = false;
            self.mode = Mode::Top;
            self.cur_bhv = None;
            self.cur_set = None;
        }

        if line == "{" {
            self.mode = match self.mode {
                Mode::Top => Mode::MiscDefining,
                Mode::BhvDeclared => Mode::BhvDefining,
                Mode::SetDeclared => Mode::SetDefining,
                m => {
                    let what = match m {
                        Mode::BhvDefining => " inside a behavior block (missing '}'?)",
                        Mode::SetDefining => " inside a mode block (missing '}'?)",
                        Mode::MiscDefining => " inside a '{' block (blocks do not nest)",
                        _ => "",
                    };
                    // Reported; the brace is ignored (no resynchronization needed).
                    self.value_error(here, format!("unexpected '{{'{what}"));
                    return;
                }
            };
            return;
        }
        if line == "}" {
            match self.mode {
                Mode::MiscDefining => self.mode = Mode::MiscDefinedIsh,
                Mode::BhvDefining => {
                    self.mode = Mode::Top;
                    if let Some(mut b) = self.cur_bhv.take() {
                        b.end = here;
                        self.behaviors.push(b);
                    }
                }
                Mode::SetDefining => self.mode = Mode::SetDefinedIsh,
                _ => self.error(here, "unexpected '}' (no open block)"),
            }
            return;
        }

        let ish = matches!(self.mode, Mode::MiscDefinedIsh | Mode::SetDefinedIsh);
        if self.mode == Mode::Top || ish {
            if head == Head::Initialize {
                if self.mode == Mode::SetDefinedIsh {
                    self.close_set(None);
                }
                self.mode = Mode::Top;
                self.initialize(&piece, &line);
                return;
            }
            if head == Head::Behavior {
                if self.mode == Mode::SetDefinedIsh {
                    self.close_set(None);
                }
                let mut rest = line.clone();
                bite(&mut rest, '=');
                let kind = strip_blank_ends(&rest);
                if kind.is_empty() {
                    self.error(here, "'Behavior' needs a kind: 'Behavior = KIND'");
                    return;
                }
                self.cur_bhv = Some(BehaviorSpec {
                    kind,
                    location: here.clone(),
                    end: here,
                    params: Vec::new(),
                });
                self.mode = Mode::BhvDeclared;
                return;
            }
            if head == Head::Set {
                if self.mode == Mode::SetDefinedIsh {
                    self.close_set(None);
                }
                self.set_head(&piece, &line, here);
                return;
            }
        }

        match self.mode {
            Mode::MiscDefining => {}
            Mode::SetDefinedIsh => {
                if parse_string(&line, ' ').len() != 1 {
                    self.value_error(
                        here,
                        format!("mode else value must be a single word, got '{line}'"),
                    );
                    self.cur_set = None;
                    self.mode = Mode::Top;
                } else {
                    self.close_set(Some(line.clone()));
                }
            }
            Mode::BhvDefining => self.param(&piece, &line, here),
            Mode::SetDefining => self.mode_condition(&line, here),
            Mode::Top => self.error(
                here,
                format!(
                    "unexpected line '{line}' (expected 'initialize', 'Behavior = KIND' or \
                     'set VAR = VALUE')"
                ),
            ),
            Mode::MiscDefinedIsh => {
                self.error(here, format!("unexpected line '{line}' after an ignored '{{ }}' block"))
            }
            Mode::BhvDeclared => {
                self.value_error(
                    here.clone(),
                    format!("expected '{{' to open the behavior block, got '{line}'"),
                );
                // Recover as if the brace were there.
                self.mode = Mode::BhvDefining;
                self.param(&piece, &line, here);
            }
            Mode::SetDeclared => {
                self.value_error(
                    here.clone(),
                    format!("expected '{{' to open the mode block, got '{line}'"),
                );
                self.mode = Mode::SetDefining;
                self.mode_condition(&line, here);
            }
        }
    }

    fn initialize(&mut self, piece: &Piece<'_>, line: &str) {
        let mut rest = line.to_string();
        let word = bite(&mut rest, ' ');
        let deferred = word == "initialize_";
        for part in parse_string_q(&rest, ',') {
            let pair = strip_blank_ends(&part);
            let loc = piece.loc_of(&self.path, &pair);
            let mut r = pair.clone();
            let var = strip_blank_ends(&bite(&mut r, '='));
            let val = strip_blank_ends(&r);
            if var.is_empty() || val.is_empty() || var.contains([' ', '\t']) {
                self.value_error(loc, format!("bad initialize '{pair}' (expected VAR = VALUE)"));
                return;
            }
            if let Some(prev) = self.initializes.iter().find(|i| i.var == var) {
                let msg = format!(
                    "'{var}' is initialized again (first at {}); both are posted, the last wins",
                    prev.location
                );
                self.warn(loc.clone(), msg);
            }
            self.initializes.push(InitEntry {
                value: PostValue::auto(&val),
                var,
                raw_value: val,
                deferred,
                location: loc,
            });
        }
    }

    fn set_head(&mut self, piece: &Piece<'_>, line: &str, here: Location) {
        let mut rest = line.to_string();
        bite(&mut rest, ' ');
        let mut set_val = strip_blank_ends(&rest);
        let var = strip_blank_ends(&bite(&mut set_val, '='));
        let value = strip_blank_ends(&set_val);
        if var.is_empty() || value.is_empty() {
            self.error(here, format!("bad mode declaration '{line}' (expected set VAR = VALUE)"));
            return;
        }
        if var.contains([' ', '\t']) {
            let loc = piece.loc_of(&self.path, &var);
            self.error(loc, format!("mode variable '{var}' must not contain blanks"));
            return;
        }
        if value.contains(['{', '}']) {
            // The helm reads this as a mode value containing braces and then waits for '{'.
            let loc = piece.loc_of(&self.path, &value);
            self.error(
                loc,
                "a mode block cannot be written on one line: put '{', the conditions and '}' \
                 on their own lines",
            );
            return;
        }
        self.cur_set = Some(ModeEntry {
            var,
            value,
            conditions: Vec::new(),
            else_value: None,
            prefix: None,
            location: here,
        });
        self.mode = Mode::SetDeclared;
    }

    fn mode_condition(&mut self, line: &str, here: Location) {
        match LogicCondition::parse_with(line, false) {
            Ok(c) => {
                let Some(entry) = self.cur_set.as_mut() else { return };
                // Prefix: the first `VAR = X` condition on the mode variable.
                let mut raw = c.raw().to_string();
                let left = strip_blank_ends(&bite(&mut raw, '='));
                let right = strip_blank_ends(&raw);
                let is_mode_var = entry.prefix.is_none() && left == entry.var && !right.is_empty();
                if is_mode_var {
                    entry.prefix = Some(right);
                }
                entry.conditions.push(ModeCondition { condition: c, is_mode_var, location: here });
            }
            Err(e) => self.condition_error(e, line, here),
        }
    }

    fn condition_error(&mut self, e: ConditionError, text: &str, at: Location) {
        let col = at.col + text.get(..e.offset).map_or(0, |s| s.chars().count() as u32);
        let loc = Location::new(&at.file, at.line, col);
        self.value_error(loc, format!("bad condition '{text}': {}", e.message));
    }

    fn close_set(&mut self, else_value: Option<String>) {
        if let Some(mut e) = self.cur_set.take() {
            e.else_value = else_value;
            self.modes.push(e);
        }
        self.mode = Mode::Top;
    }

    fn param(&mut self, piece: &Piece<'_>, line: &str, here: Location) {
        if head(line) == Head::Behavior && line.contains('=') {
            let b = self.cur_bhv.as_ref().map(|b| b.location.to_string()).unwrap_or_default();
            self.error(
                here,
                format!("'Behavior' inside the behavior block opened at {b}: missing '}}'?"),
            );
            return;
        }
        let mut rest = line.to_string();
        let raw_name = strip_blank_ends(&bite(&mut rest, '='));
        let value = strip_blank_ends(&rest);
        if !line.contains('=') {
            self.value_error(here, format!("expected 'PARAM = VALUE', got '{line}'"));
            return;
        }
        let value_location = if value.is_empty() {
            here.clone()
        } else {
            let eq = line.find('=').unwrap_or(0);
            let k = line[eq + 1..].find(value.as_str()).map(|k| k + eq + 1).unwrap_or(eq + 1);
            Location::new(&self.path, piece.line, col_of(piece.raw, piece.off + k))
        };
        if value.ends_with('}') && !value.contains('{') {
            self.warn(
                here.clone(),
                "a '}' at the end of a parameter line does not close the block (MOOS-IvP \
                 quirk): it becomes part of the value",
            );
        }
        let name = normalize_param_name(&raw_name);
        let mut p = Param { name, raw_name, value, location: here, value_location, common: None };
        if p.is_common() {
            match CommonParam::parse(&p.name, &p.value) {
                Ok(c) => p.common = Some(c),
                Err(CommonParamError::Invalid(m)) if p.value.contains("$(") => {
                    // A macro left unexpanded (a template checked without its macros; nsplug
                    // warned about it): the value is not known, so not refused.
                    let l = p.value_location.clone();
                    self.warn(l, format!("{}: {m} (it holds an unexpanded macro)", p.raw_name));
                }
                Err(CommonParamError::Invalid(m)) => {
                    let l = p.value_location.clone();
                    self.value_error(l, format!("{}: {m}", p.raw_name));
                }
                Err(CommonParamError::Condition { error: e, text, offset: base }) => {
                    let at = p.value_location.clone();
                    let (l, c) = (at.line, at.col);
                    let off = p.value.get(..base).map_or(0, |s| s.chars().count() as u32)
                        + text.get(..e.offset).map_or(0, |s| s.chars().count() as u32);
                    self.value_error(
                        Location::new(&at.file, l, c + off),
                        format!("{}: bad condition '{text}': {}", p.raw_name, e.message),
                    );
                }
            }
        } else if p.value.is_empty() {
            let l = p.location.clone();
            self.warn(l, format!("parameter '{}' has an empty value", p.raw_name));
        }
        if let Some(b) = self.cur_bhv.as_mut() {
            b.params.push(p);
        }
    }

    fn finish(mut self) -> (BhvFile, Vec<Diagnostic>) {
        // Duplicate behavior names and duplicate single-valued common parameters.
        let mut seen: Vec<(String, Location)> = Vec::new();
        let mut extra = Vec::new();
        for b in &self.behaviors {
            if b.templating() == Templating::Spawn {
                // A spawn template is not a live behavior; its name is a prefix.
            } else if let Some(n) = b.name() {
                let loc = b.get("name").or_else(|| b.get("descriptor")).map(|p| p.location.clone());
                let loc = loc.unwrap_or_else(|| b.location.clone());
                if let Some((_, first)) = seen.iter().find(|(s, _)| s == n) {
                    extra.push(Diagnostic::error(
                        loc.clone(),
                        format!("duplicate behavior name '{n}' (first at {first})"),
                    ));
                }
                seen.push((n.to_string(), loc));
            }
            for single in SINGLE_COMMON {
                let all: Vec<&Param> =
                    b.params.iter().filter(|p| common_group(&p.name) == Some(single)).collect();
                if all.len() > 1 {
                    for p in &all[..all.len() - 1] {
                        extra.push(Diagnostic::warning(
                            p.location.clone(),
                            format!(
                                "'{}' is given again at line {}; only the last one is used",
                                p.raw_name,
                                all[all.len() - 1].location.line
                            ),
                        ));
                    }
                }
            }
        }
        self.diags.extend(extra);
        self.diags.sort_by(|a, b| a.location.cmp(&b.location));
        let file = BhvFile {
            path: self.path,
            initializes: self.initializes,
            modes: self.modes,
            behaviors: self.behaviors,
            warnings: Vec::new(),
        };
        (file, self.diags)
    }
}

/// Top-level statement keywords (case-insensitive; `initialize` and `set` need a following blank,
/// as the C++ reader matches them), a small nom grammar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Head {
    Initialize,
    Behavior,
    Set,
    Other,
}

fn head(line: &str) -> Head {
    use nom::branch::alt;
    use nom::bytes::complete::tag_no_case;
    use nom::combinator::value;
    use nom::IResult;

    let r: IResult<&str, Head> = alt((
        value(Head::Initialize, tag_no_case("initialize ")),
        value(Head::Initialize, tag_no_case("initialize_ ")),
        value(Head::Behavior, tag_no_case("behavior")),
        value(Head::Set, tag_no_case("set ")),
    ))(line);
    r.map(|(_, h)| h).unwrap_or(Head::Other)
}

/// How the helm matches parameter names: lower-cased, one leading `_` removed.
pub fn normalize_param_name(s: &str) -> String {
    let l = strip_blank_ends(s).to_ascii_lowercase();
    match l.strip_prefix('_') {
        Some(r) => r.to_string(),
        None => l,
    }
}

const FLAG_NAMES: &[(&str, FlagKind)] = &[
    ("runflag", FlagKind::Run),
    ("run_flag", FlagKind::Run),
    ("runxflag", FlagKind::RunX),
    ("runx_flag", FlagKind::RunX),
    ("activeflag", FlagKind::Active),
    ("active_flag", FlagKind::Active),
    ("inactiveflag", FlagKind::Inactive),
    ("inactive_flag", FlagKind::Inactive),
    ("idleflag", FlagKind::Idle),
    ("idle_flag", FlagKind::Idle),
    ("endflag", FlagKind::End),
    ("end_flag", FlagKind::End),
    ("spawnflag", FlagKind::Spawn),
    ("spawn_flag", FlagKind::Spawn),
    ("spawnxflag", FlagKind::SpawnX),
    ("spawnx_flag", FlagKind::SpawnX),
    ("configflag", FlagKind::Config),
    ("config_flag", FlagKind::Config),
];

const COMMON_NAMES: &[&str] = &[
    "name",
    "descriptor",
    "pwt",
    "priwt",
    "priority",
    "condition",
    "updates",
    "duration",
    "duration_status",
    "duration_reset",
    "duration_idle_decay",
    "perpetual",
    "nostarve",
    "no_starve",
    "post_mapping",
    "comms_policy",
    "build_info",
    "precision",
    "us",
    "templating",
    "max_spawnings",
];

/// Common parameters that take one value (a repeated one silently overrides).
const SINGLE_COMMON: &[&str] = &[
    "name",
    "pwt",
    "updates",
    "duration",
    "duration_status",
    "duration_reset",
    "duration_idle_decay",
    "perpetual",
    "comms_policy",
    "templating",
    "max_spawnings",
];

fn common_group(name: &str) -> Option<&'static str> {
    Some(match name {
        "name" | "descriptor" => "name",
        "pwt" | "priwt" | "priority" => "pwt",
        n => return SINGLE_COMMON.iter().find(|s| **s == n).copied(),
    })
}

/// Whether a (normalized) parameter name is a common IvPBehavior parameter.
pub fn is_common_name(name: &str) -> bool {
    COMMON_NAMES.contains(&name) || FLAG_NAMES.iter().any(|(n, _)| *n == name)
}

/// Why a common parameter's (or a flag's) value is refused: the one parser of helm.md §7, used
/// by the `.bhv` reader (which adds the location) and by the helm for runtime updates.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommonParamError {
    /// The value is not acceptable (the text says why).
    #[error("{0}")]
    Invalid(String),
    /// The condition does not parse.
    #[error("bad condition '{text}': {}", error.message)]
    Condition {
        /// Why.
        error: ConditionError,
        /// The condition text as parsed (commas of a `condition` line turned into `=`).
        text: String,
        /// Byte offset of the condition text in the parameter value.
        offset: usize,
    },
}

impl From<String> for CommonParamError {
    fn from(s: String) -> Self {
        CommonParamError::Invalid(s)
    }
}

impl CommonParam {
    /// Interpret common parameter `name` (normalized: lower case, a leading `_` removed) with
    /// value `value` as IvPBehavior::setParam does; a `toggle` of `duration_idle_decay` flips
    /// IvPBehavior's default (true).
    pub fn parse(name: &str, value: &str) -> Result<CommonParam, CommonParamError> {
        common_param(name, value, true)
    }

    /// [`CommonParam::parse`] for a runtime update: a `toggle` of `duration_idle_decay` flips
    /// the behavior's current setting `idle_decay`.
    pub fn parse_update(
        name: &str,
        value: &str,
        idle_decay: bool,
    ) -> Result<CommonParam, CommonParamError> {
        common_param(name, value, idle_decay)
    }
}

impl FlagKind {
    /// Every kind, in the order of [`FlagKind::index`].
    pub const ALL: [FlagKind; 9] = [
        FlagKind::Run,
        FlagKind::RunX,
        FlagKind::Active,
        FlagKind::Inactive,
        FlagKind::Idle,
        FlagKind::End,
        FlagKind::Spawn,
        FlagKind::SpawnX,
        FlagKind::Config,
    ];

    /// Position in [`FlagKind::ALL`] (for a per-kind table).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The kind of a flag parameter name (normalized: `endflag`, `end_flag`, ...).
    pub fn from_param(name: &str) -> Option<FlagKind> {
        FLAG_NAMES.iter().find(|(n, _)| *n == name).map(|(_, k)| *k)
    }
}

impl Flag {
    /// Parse a flag value, `[post_tag] [#dest_tag] VAR = VALUE [ [if] CONDITION ]`
    /// (VarDataPairUtils `setVarDataPairOnString`, plus the `[if]` condition).
    pub fn parse(text: &str) -> Result<Flag, CommonParamError> {
        parse_flag(text)
    }
}

fn is_alnum_plus(s: &str, extra: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || extra.contains(c))
}

/// Interpret a common parameter (helm.md §7; validation as IvPBehavior::setParam does it).
fn common_param(name: &str, v: &str, idle_decay: bool) -> Result<CommonParam, CommonParamError> {
    if let Some((_, kind)) = FLAG_NAMES.iter().find(|(n, _)| *n == name) {
        if v == "clearall" {
            return Ok(CommonParam::ClearFlags(*kind));
        }
        return parse_flag(v).map(|f| CommonParam::Flag(*kind, f));
    }
    Ok(match name {
        "name" | "descriptor" => {
            if !is_alnum_plus(v, "_-[]()#@+") {
                return Err(format!(
                    "behavior name '{v}' may only hold letters, digits and _-[]()#@+"
                )
                .into());
            }
            CommonParam::Name(v.to_string())
        }
        "pwt" | "priwt" | "priority" => {
            if !is_number(v) || atof(v) < 0.0 {
                return Err(format!("priority weight '{v}' is not a number >= 0").into());
            }
            CommonParam::Pwt(atof(v))
        }
        "condition" => {
            let text = v.replace(',', "=");
            match LogicCondition::parse(&text) {
                Ok(c) => CommonParam::Condition(c),
                Err(error) => return Err(CommonParamError::Condition { error, text, offset: 0 }),
            }
        }
        "updates" => CommonParam::Updates(v.to_string()),
        "duration" => {
            if v == "no-time-limit" || v == "-1" {
                CommonParam::Duration(None)
            } else if is_number(v) && atof(v) >= 0.0 {
                CommonParam::Duration(Some(atof(v)))
            } else {
                return Err(format!(
                    "duration '{v}' is not a number of seconds >= 0, -1 or no-time-limit"
                )
                .into());
            }
        }
        "duration_status" => CommonParam::DurationStatus(v.to_string()),
        "duration_reset" => {
            let mut r = v.to_string();
            let var = bite_x(&mut r, '=');
            if var.is_empty() {
                return Err("duration_reset needs VAR=VALUE".to_string().into());
            }
            CommonParam::DurationReset { var, value: r }
        }
        // IvPBehavior: setBooleanOnString on the current setting (the default is true, so in
        // a file `toggle` gives false).
        "duration_idle_decay" => CommonParam::DurationIdleDecay(
            set_boolean_on_string(idle_decay, v)
                .ok_or_else(|| format!("'{v}' is not true/false/on/off/yes/no/toggle"))?,
        ),
        "perpetual" => CommonParam::Perpetual(v.eq_ignore_ascii_case("true")),
        "nostarve" | "no_starve" => {
            let parts = parse_string(v, ',');
            if parts.len() < 2 {
                return Err("expected VAR,...,SECONDS".to_string().into());
            }
            let secs = atof(&parts[parts.len() - 1]);
            if secs <= 0.0 {
                return Err(format!("starve time '{}' must be > 0", parts[parts.len() - 1]).into());
            }
            CommonParam::NoStarve {
                vars: parts[..parts.len() - 1].iter().map(|s| strip_blank_ends(s)).collect(),
                seconds: secs,
            }
        }
        "post_mapping" => {
            let mut r = v.to_string();
            let from = bite_x(&mut r, ',');
            if from.contains([' ', '\t']) || r.contains([' ', '\t']) {
                return Err("expected VAR,NEWVAR without blanks".to_string().into());
            }
            CommonParam::PostMapping { from, to: r }
        }
        "comms_policy" => {
            let l = v.to_ascii_lowercase();
            if !matches!(l.as_str(), "open" | "lean" | "dire") {
                return Err(format!("'{v}' is not open, lean or dire").into());
            }
            CommonParam::CommsPolicy(l)
        }
        "build_info" => CommonParam::BuildInfo(v.to_string()),
        "precision" => CommonParam::Precision(v.to_string()),
        "us" => CommonParam::Us(v.to_string()),
        "templating" => CommonParam::Templating(match v {
            "spawn" => Templating::Spawn,
            "clone" => Templating::Clone,
            "disallow" => Templating::Disallow,
            _ => return Err(format!("'{v}' is not spawn, clone or disallow").into()),
        }),
        "max_spawnings" => CommonParam::MaxSpawnings(
            v.parse::<u32>().map_err(|_| format!("'{v}' is not a non-negative integer"))?,
        ),
        _ => return Err(format!("unknown common parameter '{name}'").into()),
    })
}

/// Parse a flag value (VarDataPairUtils setVarDataPairOnString).
fn parse_flag(original: &str) -> Result<Flag, CommonParamError> {
    let mut s = strip_blank_ends(original);
    if s.is_empty() {
        return Err("empty flag (expected VAR = VALUE)".to_string().into());
    }
    let mut post_tag = None;
    if s.starts_with(['@', '<', '>']) {
        post_tag = Some(bite_x(&mut s, ' ').to_ascii_lowercase());
        if s.is_empty() {
            return Err("flag has a tag but no VAR = VALUE".to_string().into());
        }
    }
    let mut dest_tag = None;
    if s.starts_with('#') {
        bite_x(&mut s, '#');
        let tag = bite_x(&mut s, ' ').to_ascii_lowercase();
        if s.is_empty() {
            return Err("flag has a destination tag but no VAR = VALUE".to_string().into());
        }
        // Deviation: the helm posts a flag locally, to its group or to all (`#group`, `#all`,
        // `#group+`, `#all+`); any other tag would be dropped at posting time, so it is refused
        // here (the original accepts it and posts nothing).
        if !matches!(tag.as_str(), "group" | "all" | "group+" | "all+") {
            return Err(format!("unknown destination tag '#{tag}'").into());
        }
        dest_tag = Some(tag);
    }
    let mut condition = None;
    if let Some(k) = s.rfind("[if]") {
        let c = strip_blank_ends(&s[k + 4..]);
        if !c.is_empty() {
            // Offset of the condition in the original value.
            let orig = strip_blank_ends(original);
            let base = orig.rfind("[if]").map(|j| j + 4).unwrap_or(0);
            let base = base + orig[base..].find(c.as_str()).unwrap_or(0);
            match LogicCondition::parse(&c) {
                Ok(lc) => condition = Some(lc),
                Err(error) => {
                    return Err(CommonParamError::Condition { error, text: c, offset: base })
                }
            }
        }
        s = strip_blank_ends(&s[..k]);
    }
    let var = bite_x(&mut s, '=');
    if var.is_empty() || s.is_empty() {
        return Err(format!("flag '{}' is not VAR = VALUE", strip_blank_ends(&s)).into());
    }
    // Deviation: a MOOS variable name holds no blanks (the original would post to a variable
    // nobody can subscribe to); the helm always refused it, now the file does too.
    if var.contains(char::is_whitespace) {
        return Err(
            format!("flag '{}' has no valid variable name", strip_blank_ends(original)).into()
        );
    }
    Ok(Flag { post_tag, dest_tag, var, value: PostValue::auto(&s), raw_value: s, condition })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> BhvFile {
        BhvFile::parse(t, Path::new("t.bhv")).unwrap()
    }

    #[test]
    fn small_file() {
        let f = parse(
            "initialize A = 1, B = \"x,y\"\ninitialize_ C = hi\nset MODE = ON {\n  A = 1\n} OFF\n\
             Behavior = BHV_X\n{\n name = b1\n pwt = 50\n condition = A,1\n endflag = B = 2\n foo = bar baz // c\n}\n",
        );
        assert_eq!(f.initializes.len(), 3);
        assert_eq!(f.initializes[0].value, PostValue::Num(1.0));
        assert_eq!(f.initializes[1].value, PostValue::Str("x,y".into()));
        assert!(f.initializes[2].deferred);
        assert_eq!(f.modes[0].else_value.as_deref(), Some("OFF"));
        let b = &f.behaviors[0];
        assert_eq!(b.kind, "BHV_X");
        assert_eq!(b.name(), Some("b1"));
        assert_eq!(b.pwt(), 50.0);
        assert_eq!(b.conditions().next().unwrap().raw(), "A=1");
        assert_eq!(b.flags(FlagKind::End)[0].var, "B");
        let foo = b.get("FOO").unwrap();
        assert_eq!(foo.value, "bar baz");
        assert_eq!(foo.value_location.to_string(), "t.bhv:12:8");
        assert_eq!(b.end.line, 13);
    }

    #[test]
    fn errors() {
        let e = |t: &str| {
            let (_, d) = BhvFile::parse_diagnostics(t, Path::new("t.bhv"));
            d.into_iter().filter(|d| d.is_error()).map(|d| d.to_string()).collect::<Vec<_>>()
        };
        assert_eq!(e("foo = 1\n"), ["t.bhv:1:1: unexpected line 'foo = 1' (expected 'initialize', 'Behavior = KIND' or 'set VAR = VALUE')"]);
        assert_eq!(e("Behavior = X\n{\n pwt = -1\n}\n").len(), 1);
        assert_eq!(e("Behavior = X\n{\n pwt = 1\n").len(), 1);
        assert_eq!(e("}\n").len(), 1);
        assert_eq!(e("set MODE = A {\n B == 1\n}\n").len(), 1);
    }

    /// IvPBehavior reads `duration_idle_decay` with MBUtils `setBooleanOnString` on its default
    /// (true): yes/no and toggle are accepted in a file as in an update.
    #[test]
    fn issue_17_duration_idle_decay_takes_set_boolean_on_string() {
        for (v, want) in
            [("yes", true), ("NO", false), ("on", true), ("false", false), ("toggle", false)]
        {
            let f = parse(&format!("Behavior = BHV_X\n{{\n duration_idle_decay = {v}\n}}\n"));
            let p = f.behaviors[0].get("duration_idle_decay").unwrap();
            assert_eq!(p.common, Some(CommonParam::DurationIdleDecay(want)), "{v}");
        }
        let (_, d) = BhvFile::parse_diagnostics(
            "Behavior = BHV_X\n{\n duration_idle_decay = 1\n}\n",
            Path::new("t.bhv"),
        );
        assert!(d.iter().any(|d| d.is_error()), "1 is not a MOOS boolean");
    }

    /// Issue 17: the flag parser is the helm's too, so what the helm would refuse is refused
    /// in the file, with its location.
    #[test]
    fn issue_17_flags_the_helm_refuses_are_refused_in_the_file() {
        let errs = |body: &str| {
            let t = format!("Behavior = BHV_X\n{{\n {body}\n}}\n");
            let (_, d) = BhvFile::parse_diagnostics(&t, Path::new("t.bhv"));
            d.into_iter().filter(|d| d.is_error()).map(|d| d.to_string()).collect::<Vec<_>>()
        };
        let e = errs("endflag = #foo X=1");
        assert!(e.len() == 1 && e[0].starts_with("t.bhv:3:"), "{e:?}");
        assert!(e[0].contains("unknown destination tag '#foo'"), "{e:?}");
        assert!(errs("endflag = A B = 1")[0].contains("has no valid variable name"));
        assert!(errs("endflag = #all+ X=1").is_empty());
        assert_eq!(
            CommonParam::parse_update("duration_idle_decay", "toggle", false),
            Ok(CommonParam::DurationIdleDecay(true))
        );
        assert_eq!(
            CommonParam::parse("duration_idle_decay", "toggle"),
            Ok(CommonParam::DurationIdleDecay(false))
        );
    }
}
