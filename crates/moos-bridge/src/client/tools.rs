//! Building blocks of the `mmocic poke | scope | bench-db` tools, kept here so they are
//! testable without the binary.

pub mod bench;

use super::Value;

/// Errors of the tool argument parsers.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ToolError {
    /// `VAR:=VALUE` must split into exactly two parts.
    #[error("bad assignment {0:?}: expected VAR=VALUE or VAR:=VALUE")]
    BadAssignment(String),
    /// Empty variable name.
    #[error("bad assignment {0:?}: empty variable name")]
    EmptyVariable(String),
    /// A port that is not a number in 1..=65535.
    #[error("bad port {0:?}")]
    BadPort(String),
}

/// What a poke writes.
#[derive(Debug, Clone, PartialEq)]
pub enum PokeValue {
    /// A number: posted as a double.
    Double(f64),
    /// Text: posted as a string. `@MOOSTIME` inside it is replaced by the MOOS time (2 decimals).
    String(String),
    /// The bare value `@MOOSTIME` (not forced to a string): the MOOS time as a double.
    MoosTime,
}

impl PokeValue {
    /// The value to post at MOOS time `now`.
    pub fn value_at(&self, now: f64) -> Value {
        match self {
            PokeValue::Double(d) => Value::Double(*d),
            PokeValue::MoosTime => Value::Double(now),
            PokeValue::String(s) => {
                if s.contains("@MOOSTIME") {
                    Value::String(s.replace("@MOOSTIME", &format!("{now:.2}")))
                } else {
                    Value::String(s.clone())
                }
            }
        }
    }
}

/// One parsed command-line word of `poke`.
#[derive(Debug, Clone, PartialEq)]
pub enum PokeArg {
    /// `VAR=VALUE` / `VAR:=VALUE`.
    Assign {
        /// Variable.
        var: String,
        /// Value.
        value: PokeValue,
    },
    /// `server_host=H` (also `serverhost=`, `host=`, `server=`), as uPokeDB accepts.
    Host(String),
    /// `server_port=P` (also `serverport=`, `port=`).
    Port(u16),
}

/// uPokeDB's `isNumber`: MBUtils' (an optional leading `+`, digits, at most one `.`, a `-` only
/// before any digit or dot, blank ends allowed).
pub use mission_files::mbutils::is_number;

/// Parse one `poke` word the way uPokeDB's `main` does:
/// * `VAR:=VALUE` always posts a string;
/// * `VAR=VALUE` posts a double when VALUE is a number, else a string; the value `@MOOSTIME`
///   posts the current MOOS time as a double;
/// * `VAR="VALUE"` (quotes that reached us, e.g. `'X="12"'`) posts the unquoted text as a
///   string (cli.md: "a quoted value is a string"; uPokeDB would keep the quotes);
/// * `server_host=`/`host=`/... and `server_port=`/`port=` set the DB address.
///
/// `None` for a word without `=` (uPokeDB ignores those).
pub fn parse_poke_word(word: &str) -> Result<Option<PokeArg>, ToolError> {
    if let Some((left, right)) = word.split_once(":=") {
        if right.contains(":=") {
            return Err(ToolError::BadAssignment(word.to_string()));
        }
        let var = left.trim_matches([' ', '\t']);
        if var.is_empty() {
            return Err(ToolError::EmptyVariable(word.to_string()));
        }
        return Ok(Some(PokeArg::Assign {
            var: var.to_string(),
            value: PokeValue::String(right.to_string()),
        }));
    }
    let Some((left, right)) = word.split_once('=') else {
        return Ok(None);
    };
    let left = left.trim_matches([' ', '\t']);
    let right = right.trim_matches([' ', '\t']);
    let lleft = left.to_ascii_lowercase();
    if matches!(lleft.as_str(), "server_host" | "serverhost" | "host") || left == "server" {
        return Ok(Some(PokeArg::Host(right.to_string())));
    }
    if matches!(lleft.as_str(), "server_port" | "serverport") || left == "port" {
        return match right.parse::<u16>() {
            Ok(p) if p > 0 => Ok(Some(PokeArg::Port(p))),
            _ => Err(ToolError::BadPort(right.to_string())),
        };
    }
    if left.is_empty() {
        return Err(ToolError::EmptyVariable(word.to_string()));
    }
    let value = if right.len() >= 2 && right.starts_with('"') && right.ends_with('"') {
        PokeValue::String(right[1..right.len() - 1].to_string())
    } else if right == "@MOOSTIME" {
        PokeValue::MoosTime
    } else if is_number(right) {
        match right.parse::<f64>() {
            Ok(d) => PokeValue::Double(d),
            Err(_) => PokeValue::String(right.to_string()),
        }
    } else {
        PokeValue::String(right.to_string())
    };
    Ok(Some(PokeArg::Assign { var: left.to_string(), value }))
}

/// Render a value for display like uXMS/uPokeDB: strings in double quotes, doubles in
/// shortest round-trip form, binary as `<N bytes>`.
pub fn display_value(v: &Value) -> String {
    match v {
        Value::Double(d) => format!("{d}"),
        Value::String(s) => format!("\"{s}\""),
        Value::Binary(b) => format!("<{} bytes binary>", b.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_like_mbutils() {
        for s in ["1", "-1", "3.5", ".5", "-.5", "3.", " 42 ", "007", "+1", "--1"] {
            assert!(is_number(s), "{s}");
        }
        for s in ["", "-", ".", "1.2.3", "1e5", "abc", "1-2", "1:2", "0x10"] {
            assert!(!is_number(s), "{s}");
        }
    }

    #[test]
    fn poke_words() {
        let a = |w: &str| parse_poke_word(w).unwrap().unwrap();
        assert_eq!(
            a("DEPLOY=true"),
            PokeArg::Assign { var: "DEPLOY".into(), value: PokeValue::String("true".into()) }
        );
        assert_eq!(
            a("SPEED=1.5"),
            PokeArg::Assign { var: "SPEED".into(), value: PokeValue::Double(1.5) }
        );
        assert_eq!(
            a("SPEED:=1.5"),
            PokeArg::Assign { var: "SPEED".into(), value: PokeValue::String("1.5".into()) }
        );
        assert_eq!(
            a("X=\"12\""),
            PokeArg::Assign { var: "X".into(), value: PokeValue::String("12".into()) }
        );
        assert_eq!(
            a("T=@MOOSTIME"),
            PokeArg::Assign { var: "T".into(), value: PokeValue::MoosTime }
        );
        assert_eq!(
            a("T:=@MOOSTIME"),
            PokeArg::Assign { var: "T".into(), value: PokeValue::String("@MOOSTIME".into()) }
        );
        assert_eq!(
            a("MSG=a=b"),
            PokeArg::Assign { var: "MSG".into(), value: PokeValue::String("a=b".into()) }
        );
        assert_eq!(a("server_host=10.0.0.1"), PokeArg::Host("10.0.0.1".into()));
        assert_eq!(a("ServerPort=9001"), PokeArg::Port(9001));
        assert_eq!(a("port=9002"), PokeArg::Port(9002));
        assert!(parse_poke_word("port=abc").is_err());
        assert!(parse_poke_word("=5").is_err());
        assert!(parse_poke_word("A:=b:=c").is_err());
        assert_eq!(parse_poke_word("mission").unwrap(), None);
    }

    #[test]
    fn moostime_substitution() {
        let v = PokeValue::String("t=@MOOSTIME".into());
        assert_eq!(v.value_at(12.345), Value::String("t=12.35".into()));
        assert_eq!(PokeValue::MoosTime.value_at(7.0), Value::Double(7.0));
    }
}
