//! MOOS-style postings produced by the sans-IO models (`Notify(var, value)`).

use std::fmt;

/// A posted value: string or double, as in MOOS (mission-files' one [`Value`](mission_files::Value)).
pub use mission_files::Value as PostValue;

/// One posting `var = value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Posting {
    /// MOOS variable name.
    pub var: String,
    /// Value.
    pub value: PostValue,
}

impl Posting {
    /// A string posting.
    pub fn str(var: impl Into<String>, value: impl Into<String>) -> Self {
        Self { var: var.into(), value: PostValue::Str(value.into()) }
    }

    /// A double posting.
    pub fn num(var: impl Into<String>, value: f64) -> Self {
        Self { var: var.into(), value: PostValue::Num(value) }
    }

    /// The string value, if a string posting.
    pub fn as_str(&self) -> Option<&str> {
        match &self.value {
            PostValue::Str(s) => Some(s),
            PostValue::Num(_) => None,
        }
    }

    /// The numeric value, if a double posting.
    pub fn as_num(&self) -> Option<f64> {
        match self.value {
            PostValue::Num(v) => Some(v),
            PostValue::Str(_) => None,
        }
    }
}

impl fmt::Display for Posting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.value {
            PostValue::Str(s) => write!(f, "{} = {}", self.var, s),
            PostValue::Num(v) => write!(f, "{} = {}", self.var, v),
        }
    }
}

/// A configured flag `VAR=VALUE` (MOOS `VarDataPair` from a config string): the value is a
/// double if it parses as a number, else a string (macros expanded at posting time).
#[derive(Debug, Clone, PartialEq)]
pub struct Flag {
    /// Variable.
    pub var: String,
    /// Value.
    pub value: PostValue,
}

/// Why [`Flag::parse`] refused a flag; each names the whole spec.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FlagError {
    /// No `=`.
    #[error("flag {0:?} is not VAR=VALUE")]
    NotVarValue(String),
    /// An empty variable, or one with blanks.
    #[error("flag {0:?}: bad variable name")]
    BadVariable(String),
}

impl Flag {
    /// Parses `VAR=VALUE` (split at the first '=', both sides trimmed; VAR must be non-empty
    /// and without blanks).
    pub fn parse(spec: &str) -> Result<Self, FlagError> {
        let (var, val) =
            spec.split_once('=').ok_or_else(|| FlagError::NotVarValue(spec.to_string()))?;
        let var = var.trim();
        if var.is_empty() || var.contains(char::is_whitespace) {
            return Err(FlagError::BadVariable(spec.to_string()));
        }
        let val = val.trim();
        let value = match val.parse::<f64>() {
            Ok(v) if v.is_finite() => PostValue::Num(v),
            _ => PostValue::Str(val.to_string()),
        };
        Ok(Self { var: var.to_string(), value })
    }
}

/// MOOS `tokStringParse(str, key)`: the value of `key` in a comma-separated `key=value`
/// list (key compared case-insensitively, blanks trimmed); `None` if absent.
pub fn tok_string_parse<'a>(s: &'a str, key: &str) -> Option<&'a str> {
    s.split(',').find_map(|part| {
        let (k, v) = part.split_once('=')?;
        k.trim().eq_ignore_ascii_case(key).then(|| v.trim())
    })
}
