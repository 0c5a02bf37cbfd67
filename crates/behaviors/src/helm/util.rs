//! Small MOOS-IvP string helpers (MBUtils semantics) shared by the helm and the behavior core.

/// MOOS `isNumber` (blanks around allowed): an optional sign, digits with at most one `.`, at
/// least one digit, **no exponent**.
pub fn is_number(text: &str) -> bool {
    let t = text.trim_matches(|c| c == ' ' || c == '\t');
    let b = t.as_bytes();
    if b.is_empty() {
        return false;
    }
    let mut i = 0;
    if b[0] == b'+' || b[0] == b'-' {
        i = 1;
    }
    let mut digits = 0;
    let mut dots = 0;
    for &c in &b[i..] {
        match c {
            b'0'..=b'9' => digits += 1,
            b'.' => dots += 1,
            _ => return false,
        }
    }
    digits > 0 && dots <= 1
}

/// Parse a number accepted by [`is_number`].
pub fn parse_number(text: &str) -> Option<f64> {
    if !is_number(text) {
        return None;
    }
    text.trim_matches(|c| c == ' ' || c == '\t').parse::<f64>().ok()
}

/// MOOS `setBooleanOnString`: `true/false`, `on/off`, `yes/no` (any case); `toggle` flips.
pub fn parse_bool(current: bool, text: &str) -> Option<bool> {
    match text.trim().to_ascii_lowercase().as_str() {
        "true" | "on" | "yes" => Some(true),
        "false" | "off" | "no" => Some(false),
        "toggle" => Some(!current),
        _ => None,
    }
}

/// MOOS `doubleToString(v, digits)`: printf `%.<digits>f`.
pub fn fixed(v: f64, digits: usize) -> String {
    let mut s = String::with_capacity(24);
    crate::node_record::push_fixed(&mut s, v, digits);
    s
}

/// MOOS `doubleToStringX(v, digits)`: fixed, then trailing zeros and `.` removed, `-0` -> `0`.
pub fn compact(v: f64, digits: usize) -> String {
    crate::node_record::double_to_string_x(v, digits)
}

/// MOOS `isAlphaNum(s, extra)`: non-empty, only ASCII letters, digits and characters of `extra`.
pub fn is_alnum_with(text: &str, extra: &str) -> bool {
    !text.is_empty() && text.chars().all(|c| c.is_ascii_alphanumeric() || extra.contains(c))
}

/// Split `text` on `sep` outside double quotes (MOOS `parseStringQ`), keeping the quotes.
pub fn split_quoted(text: &str, sep: char) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut in_q = false;
    for c in text.chars() {
        if c == '"' {
            in_q = !in_q;
            cur.push(c);
        } else if c == sep && !in_q {
            out.push(std::mem::take(&mut cur));
        } else {
            cur.push(c);
        }
    }
    out.push(cur);
    out
}

/// MOOS `biteStringX(s, sep)`: the part before the first `sep` (trimmed) and the rest (trimmed);
/// without `sep` everything is the first part.
pub fn bite(text: &str, sep: char) -> (&str, &str) {
    match text.find(sep) {
        Some(i) => (trim_blanks(&text[..i]), trim_blanks(&text[i + sep.len_utf8()..])),
        None => (trim_blanks(text), ""),
    }
}

/// Trim blanks and tabs (MOOS `stripBlankEnds`).
pub fn trim_blanks(text: &str) -> &str {
    text.trim_matches(|c| c == ' ' || c == '\t' || c == '\r' || c == '\n')
}

/// MOOS `tokStringParse(s, key, '#', '=')`: the value of the first `key=value` field of a
/// `#`-separated list (key compared case-insensitively, blanks trimmed), or `""`.
pub fn tok_value(text: &str, key: &str) -> String {
    for field in split_quoted(text, '#') {
        let (k, v) = bite(&field, '=');
        if k.eq_ignore_ascii_case(key) {
            return v.to_string();
        }
    }
    String::new()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_like_moos() {
        assert!(is_number("12"));
        assert!(is_number(" -1.5 "));
        assert!(is_number("+.5"));
        assert!(!is_number("1e3"));
        assert!(!is_number("1.2.3"));
        assert!(!is_number("-"));
        assert!(!is_number(""));
        assert_eq!(compact(100.0, 3), "100");
        assert_eq!(compact(1.25, 3), "1.25");
        assert_eq!(fixed(100.0, 5), "100.00000");
    }

    #[test]
    fn bite_and_tokens() {
        assert_eq!(bite(" a = b = c ", '='), ("a", "b = c"));
        assert_eq!(tok_value("name=abe # contact=abe", "name"), "abe");
        assert_eq!(tok_value("contact=abe", "name"), "");
        assert_eq!(split_quoted("a=\"x#y\"#b=2", '#'), vec!["a=\"x#y\"".to_string(), "b=2".into()]);
    }
}
