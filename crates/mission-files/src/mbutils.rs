//! The MOOS vocabulary, written once: the MBUtils string and number helpers of MOOS-IvP
//! (`lib_mbutils`), with the C++ rules, for every crate of the workspace (nsplug, the `.bhv`
//! reader and logic conditions here; the helm and behaviors; the apps; uPokeDB).
//!
//! Where MOOS really has two rules they carry two names:
//! * [`is_number`] is MBUtils `isNumber` (no exponent); [`atof`] is C `atof` (any prefix).
//! * [`set_boolean_on_string`] is MBUtils `setBooleanOnString` (behaviors and IvP apps:
//!   true/false, on/off, yes/no, toggle); [`crate::config::parse_bool`] is the app-config rule
//!   (also `1`/`0`, no toggle).
//! * [`double_to_string`] is `doubleToString` (printf `%.Nf`), [`double_to_string_x`] is
//!   `doubleToStringX` (trailing zeros dropped), [`format_g`] is a C++ stream's default `%g`.

use std::fmt::Write as _;

/// Leading spaces/tabs; trailing spaces, tabs, CR, LF, NUL.
pub fn strip_blank_ends(s: &str) -> String {
    let start = s.trim_start_matches([' ', '\t']);
    start.trim_end_matches([' ', '\t', '\r', '\n', '\0']).to_string()
}

/// Split at the first `sep`: returns the front; `s` becomes the rest (empty if no `sep`).
pub fn bite(s: &mut String, sep: char) -> String {
    match s.find(sep) {
        Some(k) => {
            let front = s[..k].to_string();
            *s = s[k + sep.len_utf8()..].to_string();
            front
        }
        None => std::mem::take(s),
    }
}

/// [`bite`] with blank ends stripped from both parts.
pub fn bite_x(s: &mut String, sep: char) -> String {
    let front = strip_blank_ends(&bite(s, sep));
    *s = strip_blank_ends(s);
    front
}

/// Split at the last `sep` (index 0 is never a split point, as in MBUtils): returns the back
/// part; `s` becomes the front. Both parts are blank-stripped.
pub fn rbite_x(s: &mut String, sep: char) -> String {
    let found = s.char_indices().rev().find(|(i, c)| *i != 0 && *c == sep).map(|(i, _)| i);
    let back = match found {
        Some(k) => {
            let back = s[k + sep.len_utf8()..].to_string();
            s.truncate(k);
            back
        }
        None => std::mem::take(s),
    };
    *s = strip_blank_ends(s);
    strip_blank_ends(&back)
}

/// Split on a char; empty parts kept except a trailing one (MBUtils parseString).
pub fn parse_string(s: &str, sep: char) -> Vec<String> {
    parse_string_str(s, &sep.to_string())
}

/// Split on a string separator with parseString's empty-part rules.
pub fn parse_string_str(s: &str, sep: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = s;
    while !rest.is_empty() {
        match rest.find(sep) {
            Some(k) => {
                out.push(rest[..k].to_string());
                rest = &rest[k + sep.len()..];
            }
            None => {
                out.push(rest.to_string());
                break;
            }
        }
    }
    out
}

/// MBUtils `isQuoted` (including its use of the unstripped length).
pub fn is_quoted(s: &str) -> bool {
    let m = strip_blank_ends(s);
    // MBUtils indexes the stripped string with the unstripped length.
    let first = m.as_bytes().first().copied();
    let last = s.len().checked_sub(1).and_then(|i| m.as_bytes().get(i).copied());
    first == Some(b'"') && last == Some(b'"')
}

/// MBUtils `stripQuotes`: the blank-stripped text without its enclosing double quotes.
pub fn strip_quotes(s: &str) -> String {
    let m = strip_blank_ends(s);
    if m.len() < 2 || !m.starts_with('"') || !m.ends_with('"') {
        return s.to_string();
    }
    m[1..m.len() - 1].to_string()
}

/// MBUtils isNumber (blanks at the ends allowed): digits, at most one `.`, `-` only before any
/// digit or `.`, an optional leading `+`; no exponent.
pub fn is_number(s: &str) -> bool {
    let mut s = strip_blank_ends(s);
    if s.is_empty() {
        return false;
    }
    if s.len() > 1 && s.starts_with('+') {
        s.remove(0);
    }
    let (mut digits, mut dots) = (0, 0);
    for c in s.bytes() {
        match c {
            b'0'..=b'9' => digits += 1,
            b'.' => {
                dots += 1;
                if dots > 1 {
                    return false;
                }
            }
            b'-' => {
                if digits > 0 || dots > 0 {
                    return false;
                }
            }
            _ => return false,
        }
    }
    digits > 0
}

/// C `atof`: the longest numeric prefix (after leading blanks), 0 if none.
pub fn atof(s: &str) -> f64 {
    let t = s.trim_start_matches([' ', '\t', '\n', '\r']);
    let b = t.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let start_digits = i;
    while i < b.len() && b[i].is_ascii_digit() {
        i += 1;
    }
    if i < b.len() && b[i] == b'.' {
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
    }
    if i == start_digits || (i == start_digits + 1 && b.get(start_digits) == Some(&b'.')) {
        return 0.0;
    }
    // Optional exponent.
    let mut end = i;
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut k = i + 1;
        if k < b.len() && (b[k] == b'+' || b[k] == b'-') {
            k += 1;
        }
        let ds = k;
        while k < b.len() && b[k].is_ascii_digit() {
            k += 1;
        }
        if k > ds {
            end = k;
        }
    }
    t[..end].parse::<f64>().unwrap_or(0.0)
}

/// Parse a number accepted by [`is_number`] (blank ends allowed).
pub fn parse_number(text: &str) -> Option<f64> {
    if !is_number(text) {
        return None;
    }
    strip_blank_ends(text).parse::<f64>().ok()
}

/// MBUtils `setBooleanOnString(current, s)` (MOOS-IvP): the text lower-cased (and blank-stripped)
/// is `true`/`on`/`yes`, `false`/`off`/`no`, or `toggle` (flips `current`); anything else is
/// `None`. IvPBehavior's `duration_idle_decay` and the apps' flags use it (`perpetual` is
/// only `true` when the text is `true`, any case).
pub fn set_boolean_on_string(current: bool, text: &str) -> Option<bool> {
    match strip_blank_ends(text).to_ascii_lowercase().as_str() {
        "true" | "on" | "yes" => Some(true),
        "false" | "off" | "no" => Some(false),
        "toggle" => Some(!current),
        _ => None,
    }
}

/// MBUtils `isAlphaNum(s, extra)`: non-empty, only ASCII letters, digits and characters of `extra`.
pub fn is_alnum_with(text: &str, extra: &str) -> bool {
    !text.is_empty() && text.chars().all(|c| c.is_ascii_alphanumeric() || extra.contains(c))
}

/// MBUtils parseStringQ: split on `sep` outside double quotes and braces.
pub fn parse_string_q(s: &str, sep: char) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut in_quotes = false;
    let mut braces = 0u32;
    let mut any = false;
    for c in s.chars() {
        any = true;
        if c == sep && !in_quotes && braces == 0 {
            out.push(std::mem::take(&mut cur));
            continue;
        }
        match c {
            '"' => in_quotes = !in_quotes,
            '{' => braces += 1,
            '}' => braces = braces.saturating_sub(1),
            _ => {}
        }
        cur.push(c);
    }
    if any && !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Split `text` on `sep` outside double quotes, keeping the quotes and every empty field (the
/// `#`-separated lists of [`tok_string_parse`] and the helm).
pub fn split_outside_quotes(text: &str, sep: char) -> Vec<String> {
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

/// MBUtils `biteStringX(s, sep)` on a borrowed text: the part before the first `sep` and the
/// rest, both blank-stripped; without `sep` everything is the first part. ([`bite_x`] is the
/// same on an owned string that keeps the rest.)
pub fn bite_str_x(text: &str, sep: char) -> (&str, &str) {
    match text.find(sep) {
        Some(i) => {
            (strip_blank_ends_str(&text[..i]), strip_blank_ends_str(&text[i + sep.len_utf8()..]))
        }
        None => (strip_blank_ends_str(text), ""),
    }
}

/// [`strip_blank_ends`] on a borrowed text.
pub fn strip_blank_ends_str(s: &str) -> &str {
    s.trim_start_matches([' ', '\t']).trim_end_matches([' ', '\t', '\r', '\n', '\0'])
}

/// MBUtils `tokStringParse(s, key, '#', '=')`: the value of the first `key=value` field of a
/// `#`-separated list (key compared case-insensitively, blanks stripped), or `""`.
pub fn tok_string_parse(text: &str, key: &str) -> String {
    for field in split_outside_quotes(text, '#') {
        let (k, v) = bite_str_x(&field, '=');
        if k.eq_ignore_ascii_case(key) {
            return v.to_string();
        }
    }
    String::new()
}

/// MBUtils `doubleToString(v, digits)`: printf `%.<digits>f`.
pub fn double_to_string(v: f64, digits: usize) -> String {
    let mut s = String::with_capacity(24);
    push_fixed(&mut s, v, digits);
    s
}

/// MOOS `doubleToStringX(value, digits)`: printf `%.<digits>f`, then trailing zeros and a
/// trailing '.' stripped, and "-0" turned into "0" (47.594 → "47.59", 0 → "0", 1.20 → "1.2").
pub fn double_to_string_x(value: f64, digits: usize) -> String {
    let mut s = String::with_capacity(24);
    push_double_x(&mut s, value, digits);
    s
}

/// Appends `format!("{value:.digits$}")` to `out`, the same text: for finite values below
/// 1e15 and up to 9 digits computed exactly from the binary value (round half to even, as
/// the standard formatter), else by the standard formatter.
pub fn push_fixed(out: &mut String, value: f64, digits: usize) {
    if digits > 9 || !value.is_finite() || value.abs() >= 1e15 {
        let _ = write!(out, "{value:.digits$}");
        return;
    }
    let bits = value.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if exp == 0 { (frac, -1074) } else { (frac | (1u64 << 52), exp - 1075) };
    let p64 = 10u64.pow(digits as u32);
    let p = u128::from(p64);
    // value * 10^digits = m * p * 2^e exactly; m * p < 2^53 * 10^9 < 2^84.
    let n = u128::from(m) * p;
    let q = if e >= 0 {
        // An integer below 1e15: n << e < 1e24.
        n << e
    } else {
        let sh = e.unsigned_abs();
        if sh >= 128 {
            0 // n < 2^84 <= half of 2^sh: rounds down
        } else {
            let q = n >> sh;
            let r = n & ((1u128 << sh) - 1);
            let half = 1u128 << (sh - 1);
            if r > half || (r == half && q & 1 == 1) {
                q + 1
            } else {
                q
            }
        }
    };
    if bits >> 63 != 0 {
        out.push('-');
    }
    // Integer and fraction digits in u64 (int < 1e15 + 1, fr < 10^9).
    let (int, fr) = match u64::try_from(q) {
        Ok(q) => (q / p64, q % p64),
        Err(_) => ((q / p) as u64, (q % p) as u64),
    };
    let mut buf = [0u8; 40];
    let mut i = buf.len();
    let mut x = int;
    loop {
        i -= 1;
        buf[i] = b'0' + (x % 10) as u8;
        x /= 10;
        if x == 0 {
            break;
        }
    }
    push_ascii(out, &buf[i..]);
    if digits > 0 {
        let mut f = [b'0'; 10];
        let mut x = fr;
        for k in (0..digits).rev() {
            f[k] = b'0' + (x % 10) as u8;
            x /= 10;
        }
        out.push('.');
        push_ascii(out, &f[..digits]);
    }
}

fn push_ascii(out: &mut String, digits: &[u8]) {
    for &b in digits {
        out.push(char::from(b));
    }
}

/// Appends [`double_to_string_x`] of `value` to `out` (no intermediate allocation).
pub fn push_double_x(out: &mut String, value: f64, digits: usize) {
    let start = out.len();
    push_fixed(out, value, digits);
    if digits > 0 && out[start..].contains('.') {
        while out.ends_with('0') {
            out.pop();
        }
        if out.ends_with('.') {
            out.pop();
        }
    }
    if &out[start..] == "-0" {
        out.truncate(start);
        out.push('0');
    }
}

/// `%g` formatting with `precision` significant digits (C/C++ semantics).
pub fn format_g(v: f64, precision: usize) -> String {
    if v.is_nan() {
        return if v.is_sign_negative() { "-nan".into() } else { "nan".into() };
    }
    if v.is_infinite() {
        return if v < 0.0 { "-inf".into() } else { "inf".into() };
    }
    let p = precision.max(1);
    if v == 0.0 {
        return if v.is_sign_negative() { "-0".into() } else { "0".into() };
    }
    // Exponent after rounding to p significant digits.
    let sci = format!("{:.*e}", p - 1, v);
    let (mant, exp) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let x: i32 = exp.parse().unwrap_or(0);
    if x < -4 || x >= p as i32 {
        let mant = strip_zeros(mant);
        let sign = if x < 0 { '-' } else { '+' };
        format!("{mant}e{sign}{:02}", x.abs())
    } else {
        let decimals = (p as i32 - 1 - x).max(0) as usize;
        strip_zeros(&format!("{:.*}", decimals, v)).to_string()
    }
}

pub(crate) fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_like_mbutils() {
        assert!(is_number("-3.5") && is_number("+2") && is_number(" 7 ") && is_number("+.5"));
        assert!(!is_number("1e3") && !is_number("3-") && !is_number(".") && !is_number("1.2.3"));
        assert!(!is_number("-") && !is_number(""));
        assert_eq!(double_to_string_x(100.0, 3), "100");
        assert_eq!(double_to_string_x(1.25, 3), "1.25");
        assert_eq!(double_to_string_x(-0.0001, 2), "0");
        assert_eq!(double_to_string(100.0, 5), "100.00000");
        assert_eq!(format_g(1e6, 6), "1e+06");
        assert_eq!(format_g(0.5, 6), "0.5");
        assert_eq!(format_g(1.23456789e-5, 6), "1.23457e-05");
    }

    #[test]
    fn booleans_like_set_boolean_on_string() {
        for (s, want) in [("TRUE", true), ("on", true), ("Yes", true), ("false", false)] {
            assert_eq!(set_boolean_on_string(!want, s), Some(want), "{s}");
        }
        assert_eq!(set_boolean_on_string(false, "no"), Some(false));
        assert_eq!(set_boolean_on_string(true, "toggle"), Some(false));
        assert_eq!(set_boolean_on_string(true, "1"), None);
    }

    #[test]
    fn bite_and_tokens() {
        assert_eq!(bite_str_x(" a = b = c ", '='), ("a", "b = c"));
        assert_eq!(tok_string_parse("name=abe # contact=abe", "name"), "abe");
        assert_eq!(tok_string_parse("contact=abe", "name"), "");
        assert_eq!(
            split_outside_quotes("a=\"x#y\"#b=2", '#'),
            vec!["a=\"x#y\"".to_string(), "b=2".into()]
        );
    }
}
