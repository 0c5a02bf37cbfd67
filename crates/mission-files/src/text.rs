//! Small string helpers shared by the readers.

/// Blanks as the MOOS readers see them (space, tab, carriage return).
pub(crate) fn is_blank(c: char) -> bool {
    c == ' ' || c == '\t' || c == '\r'
}

/// Trim spaces, tabs, CR and LF at both ends (MOOSTrimWhiteSpace).
pub(crate) fn trim_blanks(s: &str) -> &str {
    s.trim_matches(|c: char| is_blank(c) || c == '\n')
}

/// Remove every space, tab and CR (MOOSRemoveChars(" \t\r")).
pub(crate) fn remove_blanks(s: &str) -> String {
    s.chars().filter(|c| !is_blank(*c)).collect()
}

/// ASCII case-insensitive equality (MOOSStrCmp).
pub(crate) fn eq_nocase(a: &str, b: &str) -> bool {
    a.eq_ignore_ascii_case(b)
}

/// 1-based character column of byte offset `byte` in `line`.
pub(crate) fn col_of(line: &str, byte: usize) -> u32 {
    let byte = byte.min(line.len());
    let mut b = byte;
    while b > 0 && !line.is_char_boundary(b) {
        b -= 1;
    }
    (line[..b].chars().count() + 1) as u32
}

/// Byte offset of the first non-blank character at or after `from` (or `line.len()`).
pub(crate) fn skip_blanks(line: &str, from: usize) -> usize {
    let mut i = from.min(line.len());
    while i < line.len() && !line.is_char_boundary(i) {
        i += 1;
    }
    match line[i..].find(|c: char| !is_blank(c)) {
        Some(k) => i + k,
        None => line.len(),
    }
}

/// Split into lines the way `std::getline` does: on `\n`; a final line after the last `\n`
/// is returned only if non-empty. The `\n` is not included; a `\r` before it is kept.
pub(crate) fn lines(text: &str) -> Vec<&str> {
    let mut v: Vec<&str> = text.split('\n').collect();
    if v.last().is_some_and(|l| l.is_empty()) {
        v.pop();
    }
    v
}
