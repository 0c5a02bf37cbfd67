//! Small text helpers of the DB: wildcard patterns (spec §7.3), the `--response` list (§14.1)
//! and time-of-day formatting for DB_VARSUMMARY (§12).

/// Matches `text` against `pattern` over the whole string, case-sensitively: `*` is any run
/// (including empty), `?` exactly one byte. Linear-time backtracking (no recursion).
pub fn wildcard_match(pattern: &[u8], text: &[u8]) -> bool {
    let (mut p, mut t) = (0usize, 0usize);
    let mut star: Option<(usize, usize)> = None;
    while t < text.len() {
        if p < pattern.len() && (pattern[p] == b'?' || pattern[p] == text[t]) {
            p += 1;
            t += 1;
        } else if p < pattern.len() && pattern[p] == b'*' {
            star = Some((p, t));
            p += 1;
        } else if let Some((sp, st)) = star {
            p = sp + 1;
            t = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    pattern[p..].iter().all(|&c| c == b'*')
}

/// One entry of `--response=LIST`: client-name pattern and write spacing in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseRule {
    /// Client name pattern (`*`, `?` allowed).
    pub pattern: String,
    /// Requested minimum spacing of the client's writes, seconds.
    pub spacing: f64,
}

/// A `--response=LIST` entry that is not `[pattern:]milliseconds`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ResponseListError {
    /// The spacing is not a number.
    #[error("--response entry {item:?}: {ms:?} is not a number of milliseconds")]
    NotNumber {
        /// The entry.
        item: String,
        /// Its spacing text.
        ms: String,
    },
    /// The spacing is negative or not finite.
    #[error("--response entry {item:?}: spacing must be >= 0 ms")]
    Negative {
        /// The entry.
        item: String,
    },
}

/// Parses `name:ms,pattern:ms,ms` (a bare number applies to every client).
pub fn parse_response_list(list: &str) -> Result<Vec<ResponseRule>, ResponseListError> {
    let mut out = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (pattern, ms) = match item.rsplit_once(':') {
            Some((p, ms)) => (p.trim().to_string(), ms.trim()),
            None => ("*".to_string(), item),
        };
        let ms: f64 = ms.parse().map_err(|_| ResponseListError::NotNumber {
            item: item.to_string(),
            ms: ms.to_string(),
        })?;
        if !(ms.is_finite() && ms >= 0.0) {
            return Err(ResponseListError::Negative { item: item.to_string() });
        }
        out.push(ResponseRule { pattern, spacing: ms / 1000.0 });
    }
    Ok(out)
}

/// `HH:MM:SS.mmm` of a Unix time, UTC.
///
/// Deviation: the C++ DB prints the DB host's local time zone; we have no time-zone database
/// and print UTC.
pub fn time_of_day(unix: f64) -> String {
    if !unix.is_finite() || unix < 0.0 {
        return "00:00:00.000".to_string();
    }
    let ms_total = (unix * 1000.0) as u64;
    let ms = ms_total % 1000;
    let s = ms_total / 1000;
    format!("{:02}:{:02}:{:02}.{:03}", (s / 3600) % 24, (s / 60) % 60, s % 60, ms)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_17_response_list_errors_are_typed_with_the_flags_texts() {
        assert_eq!(
            parse_response_list("capC:250, 10").unwrap(),
            vec![
                ResponseRule { pattern: "capC".into(), spacing: 0.25 },
                ResponseRule { pattern: "*".into(), spacing: 0.01 }
            ]
        );
        let e = parse_response_list("x:abc").unwrap_err();
        assert_eq!(e, ResponseListError::NotNumber { item: "x:abc".into(), ms: "abc".into() });
        assert_eq!(
            e.to_string(),
            "--response entry \"x:abc\": \"abc\" is not a number of milliseconds"
        );
        let e = parse_response_list("x:-5").unwrap_err();
        assert_eq!(e.to_string(), "--response entry \"x:-5\": spacing must be >= 0 ms");
    }

    #[test]
    fn wildcards() {
        assert!(wildcard_match(b"*", b""));
        assert!(wildcard_match(b"*", b"anything"));
        assert!(wildcard_match(b"NAV_*", b"NAV_X"));
        assert!(wildcard_match(b"NAV_*", b"NAV_"));
        assert!(!wildcard_match(b"NAV_*", b"nav_x"));
        assert!(wildcard_match(b"?AV_?", b"NAV_X"));
        assert!(!wildcard_match(b"?AV_?", b"NAV_XY"));
        assert!(wildcard_match(b"a*b*c", b"aXXbYYc"));
        assert!(!wildcard_match(b"a*b*c", b"aXXbYY"));
        assert!(wildcard_match(b"cap*B", b"capPubB"));
        assert!(!wildcard_match(b"", b"x"));
        assert!(wildcard_match(b"", b""));
    }

    #[test]
    fn response_list() {
        let r = parse_response_list("capC:250, x*:10,5").expect("valid");
        assert_eq!(r.len(), 3);
        assert_eq!(r[0], ResponseRule { pattern: "capC".into(), spacing: 0.25 });
        assert_eq!(r[2].pattern, "*");
        assert!(parse_response_list("a:b").is_err());
    }

    #[test]
    fn tod() {
        assert_eq!(time_of_day(86400.0 + 3661.5), "01:01:01.500");
    }
}
