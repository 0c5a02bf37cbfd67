//! The one MOOS value of the mission-side crates: a string or a double, as a MOOS variable
//! holds it (`Notify(var, string)` / `Notify(var, double)`). It is the value a logic
//! condition reads ([`logic::Value`](crate::logic::Value)), a `.bhv` file's `initialize` and
//! flags post ([`bhv::PostValue`](crate::bhv::PostValue)), and the simulated apps post
//! (`missions::PostValue`), and the helm's information buffer holds
//! (`behaviors::info_buffer::Value`): one type under those names.
//!
//! MOOS also has binary strings: the wire's value (`moos_bridge::client::Value`) has that
//! third variant, so it is a second, explicitly named type.

use crate::mbutils::{atof, is_number, is_quoted, strip_blank_ends, strip_quotes};

/// A MOOS value: a string or a double.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A string value.
    Str(String),
    /// A numeric (double) value.
    Num(f64),
}

impl Value {
    /// Auto-typing of a raw value, as MOOS-IvP's "auto" VarDataPair types it: quoted text is a
    /// string (quotes removed), a number (digits, at most one `.`, optional leading sign, no
    /// exponent) a double, anything else a string (blank ends removed).
    pub fn auto(raw: &str) -> Value {
        let v = strip_blank_ends(raw);
        if is_quoted(&v) {
            Value::Str(strip_quotes(&v))
        } else if is_number(&v) {
            Value::Num(atof(&v))
        } else {
            Value::Str(v)
        }
    }

    /// The string, if this is a string value.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            Value::Num(_) => None,
        }
    }

    /// The number, if this is a double value.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Num(d) => Some(*d),
            Value::Str(_) => None,
        }
    }

    /// True for a string value.
    pub fn is_string(&self) -> bool {
        matches!(self, Value::Str(_))
    }
}

impl std::fmt::Display for Value {
    /// Strings as they are; doubles as MOOS `doubleToStringX(v, 6)` (fixed notation, trailing
    /// zeros trimmed).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Str(s) => f.write_str(s),
            Value::Num(d) => f.write_str(&crate::mbutils::double_to_string_x(*d, 6)),
        }
    }
}

impl From<String> for Value {
    fn from(s: String) -> Self {
        Value::Str(s)
    }
}

impl From<bool> for Value {
    /// MOOS convention: booleans are posted as the strings `true` / `false`.
    fn from(v: bool) -> Self {
        Value::Str(if v { "true" } else { "false" }.to_string())
    }
}

impl From<&str> for Value {
    fn from(s: &str) -> Self {
        Value::Str(s.to_string())
    }
}

impl From<f64> for Value {
    fn from(v: f64) -> Self {
        Value::Num(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_17_one_value_for_conditions_bhv_postings_and_apps() {
        // The three former names are this one type.
        let a: crate::logic::Value = Value::auto(" 3.5 ");
        let b: crate::bhv::PostValue = a.clone();
        assert_eq!(b, Value::Num(3.5));
        assert_eq!(Value::auto("\"3.5\""), Value::Str("3.5".into()));
        assert_eq!(Value::auto("1e3"), Value::Str("1e3".into()));
        assert_eq!(Value::from("x"), Value::Str("x".into()));
        assert_eq!(Value::from(2.0), Value::Num(2.0));
    }
}
