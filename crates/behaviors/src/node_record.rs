//! Node records: the `NODE_REPORT` string format (pNodeReporter / `lib_contacts`
//! `NodeRecord::getSpec`) and its parsing (`string2NodeRecord`), sim.md §4.2.
//!
//! * [`NodeRecord::spec`] produces the exact MOOS-IvP serialization: comma-separated
//!   `KEY=value` in the fixed key order, numbers through [`double_to_string_x`].
//! * [`NodeRecord::parse`] accepts both the `KEY=value` form and the braced JSON-like form,
//!   key aliases, unknown keys (kept as properties) and returns a typed error for input the
//!   original would silently mangle.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use thiserror::Error;

use crate::geom::heading_to_radians;

pub use mission_files::mbutils::{double_to_string_x, push_double_x, push_fixed};

/// Why a node-report string was rejected.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NodeRecordError {
    /// The report is empty (or only blanks).
    #[error("empty node report")]
    Empty,
    /// A field has no `=` (or `:` in the braced form).
    #[error("node report field #{index} {field:?} has no key=value form")]
    MissingEquals {
        /// 0-based field position.
        index: usize,
        /// The field text.
        field: String,
    },
    /// A field has an empty key.
    #[error("node report field #{index} {field:?} has an empty key")]
    EmptyKey {
        /// 0-based field position.
        index: usize,
        /// The field text.
        field: String,
    },
    /// A numeric key (X, Y, SPD, TIME, …) carries a value that is not a number.
    #[error("node report key {key} has non-numeric value {value:?}")]
    BadNumber {
        /// The key as written.
        key: String,
        /// The value as written.
        value: String,
    },
    /// INDEX is not a non-negative integer.
    #[error("node report INDEX {value:?} is not a non-negative integer")]
    BadIndex {
        /// The value as written.
        value: String,
    },
    /// Braces `{}` are not balanced.
    #[error("node report has unbalanced braces")]
    UnbalancedBraces,
}

/// What a record lacks for a given use (see [`NodeRecord::check_valid`]).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("node record missing: {missing}")]
pub struct NodeRecordInvalid {
    /// Comma-separated missing fields, e.g. `name,speed`.
    pub missing: String,
}

/// One vehicle's node record (MOOS-IvP `NodeRecord`).
///
/// Numeric fields are `Option` (set or not); string fields use the original's convention
/// that an empty string means "not set" (it is then omitted from the spec).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeRecord {
    /// NAME.
    pub name: String,
    /// X (m east).
    pub x: Option<f64>,
    /// Y (m north).
    pub y: Option<f64>,
    /// SPD (m/s).
    pub speed: Option<f64>,
    /// HDG (deg).
    pub heading: Option<f64>,
    /// COG (deg): course over ground (set by the ledger).
    pub cog: Option<f64>,
    /// DEP (m).
    pub depth: Option<f64>,
    /// LAT.
    pub lat: Option<f64>,
    /// LON.
    pub lon: Option<f64>,
    /// TYPE.
    pub vtype: String,
    /// COLOR.
    pub color: String,
    /// GROUP.
    pub group: String,
    /// VSOURCE.
    pub vsource: String,
    /// MODE.
    pub mode: String,
    /// MODE_AUX.
    pub mode_aux: String,
    /// ALLSTOP.
    pub allstop: String,
    /// LOAD_WARNING.
    pub load_warning: String,
    /// ALTITUDE.
    pub altitude: Option<f64>,
    /// SPD_OG.
    pub speed_og: Option<f64>,
    /// HDG_OG (deprecated in favour of COG).
    pub heading_og: Option<f64>,
    /// INDEX (0 = omitted).
    pub index: u64,
    /// THRUST_MODE_REVERSE=true.
    pub thrust_mode_reverse: bool,
    /// YAW as received (rad). When set, the spec prints YAW computed from the heading.
    pub yaw: Option<f64>,
    /// TIME (MOOS time of the report).
    pub time: Option<f64>,
    /// TRANSPARENCY.
    pub transparency: Option<f64>,
    /// LENGTH (m).
    pub length: Option<f64>,
    /// BEAM (m).
    pub beam: Option<f64>,
    /// TRAJECTORY (without braces).
    pub trajectory: Option<String>,
    /// Other `key=value` pairs, printed last in byte order of the key.
    pub properties: BTreeMap<String, String>,
    /// Serialization policy: global coordinates (drops X/Y; LAT/LON even in terse mode).
    pub coord_policy_global: bool,
}

fn push_num(out: &mut String, key: &str, v: Option<f64>, digits: usize) {
    if let Some(v) = v {
        out.push(',');
        out.push_str(key);
        out.push('=');
        push_double_x(out, v, digits);
    }
}

fn push_str(out: &mut String, key: &str, v: &str) {
    if !v.is_empty() {
        out.push(',');
        out.push_str(key);
        out.push('=');
        out.push_str(v);
    }
}

/// A node report's number rule: optional sign, digits with at most one '.', optional exponent
/// (no blanks). "nan"/"inf" are not numbers. Not MBUtils `isNumber`
/// ([`mission_files::mbutils::is_number`] has no exponent): its own name, so the two are not
/// mistaken for each other.
fn is_number_with_exponent(s: &str) -> bool {
    let b = s.as_bytes();
    if b.is_empty() {
        return false;
    }
    let mut i = 0;
    if b[0] == b'+' || b[0] == b'-' {
        i = 1;
    }
    let mut digits = 0;
    let mut dot = false;
    while i < b.len() {
        match b[i] {
            b'0'..=b'9' => digits += 1,
            b'.' if !dot => dot = true,
            b'e' | b'E' if digits > 0 => {
                let rest = &s[i + 1..];
                let rest = rest.strip_prefix(['+', '-']).unwrap_or(rest);
                return !rest.is_empty() && rest.bytes().all(|c| c.is_ascii_digit());
            }
            _ => return false,
        }
        i += 1;
    }
    digits > 0
}

/// Fails if the braces of `s` are unbalanced (a `}` without its `{`, or an open `{` left),
/// exactly when `split_outside_braces` fails; else whether `s` has any brace.
fn check_braces(s: &str) -> Result<bool, NodeRecordError> {
    let mut depth: i32 = 0;
    let mut any = false;
    for &c in s.as_bytes() {
        match c {
            b'{' => {
                depth += 1;
                any = true;
            }
            b'}' => {
                depth -= 1;
                if depth < 0 {
                    return Err(NodeRecordError::UnbalancedBraces);
                }
            }
            _ => {}
        }
    }
    if depth != 0 {
        return Err(NodeRecordError::UnbalancedBraces);
    }
    Ok(any)
}

/// Splits on `sep` outside `{}` (MOOS `parseStringZ(str, sep, "{")`); the reference for
/// the allocation-free split of [`NodeRecord::parse`].
#[cfg(test)]
fn split_outside_braces(s: &str, sep: char) -> Result<Vec<&str>, NodeRecordError> {
    let mut out = Vec::new();
    let mut depth: i32 = 0;
    let mut start = 0;
    for (i, c) in s.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth < 0 {
                    return Err(NodeRecordError::UnbalancedBraces);
                }
            }
            c if c == sep && depth == 0 => {
                out.push(&s[start..i]);
                start = i + c.len_utf8();
            }
            _ => {}
        }
    }
    if depth != 0 {
        return Err(NodeRecordError::UnbalancedBraces);
    }
    out.push(&s[start..]);
    Ok(out)
}

/// `str::trim`, with a fast path for the usual field that neither starts nor ends with a
/// blank: for ASCII bytes `char::is_whitespace` is exactly tab, LF, VT, FF, CR and space.
#[inline]
fn trim(s: &str) -> &str {
    let ws = |b: u8| matches!(b, b'\t' | b'\n' | 0x0b | 0x0c | b'\r' | b' ');
    match (s.as_bytes().first(), s.as_bytes().last()) {
        (Some(&f), Some(&l)) if f < 0x80 && l < 0x80 && !ws(f) && !ws(l) => s,
        _ => s.trim(),
    }
}

/// Longest key [`NodeRecord::apply_field`] knows (`THRUST_MODE_REVERSE`).
const MAX_KEY: usize = 19;

fn strip_braces(v: &str) -> &str {
    let t = v.trim();
    if t.len() >= 2 && t.starts_with('{') && t.ends_with('}') {
        &t[1..t.len() - 1]
    } else {
        t
    }
}

/// Known vehicle types of the contact ledger (case-insensitive), sim.md §4.3.
pub const KNOWN_TYPES: [&str; 18] = [
    "auv", "kayak", "uuv", "usv", "glider", "asv", "ship", "mokai", "longship", "buoy", "heron",
    "swimmer", "cray", "bcray", "crayx", "wamv", "bcrayx", "smr",
];

impl NodeRecord {
    /// A record with just a name.
    pub fn new(name: impl Into<String>) -> Self {
        Self { name: name.into(), ..Self::default() }
    }

    /// The exact MOOS-IvP serialization (`NodeRecord::getSpec(terse)`), sim.md §4.2.
    pub fn spec(&self, terse: bool) -> String {
        let mut s = String::with_capacity(256);
        self.write_spec(&mut s, terse);
        s
    }

    /// Appends the serialization to `out` (reuse a buffer to avoid allocations).
    pub fn write_spec(&self, out: &mut String, terse: bool) {
        out.push_str("NAME=");
        out.push_str(&self.name);
        if !self.coord_policy_global {
            push_num(out, "X", self.x, 2);
            push_num(out, "Y", self.y, 2);
        }
        push_num(out, "SPD", self.speed, 2);
        push_num(out, "HDG", self.heading, 2);
        push_num(out, "COG", self.cog, 2);
        if !terse {
            push_num(out, "DEP", self.depth, 2);
        }
        if self.coord_policy_global || !terse {
            push_num(out, "LAT", self.lat, 8);
            push_num(out, "LON", self.lon, 8);
        }
        push_str(out, "TYPE", &self.vtype);
        push_str(out, "COLOR", &self.color);
        push_str(out, "GROUP", &self.group);
        push_str(out, "VSOURCE", &self.vsource);
        push_str(out, "MODE", &self.mode);
        push_str(out, "MODE_AUX", &self.mode_aux);
        push_str(out, "ALLSTOP", &self.allstop);
        push_str(out, "LOAD_WARNING", &self.load_warning);
        push_num(out, "ALTITUDE", self.altitude, 2);
        push_num(out, "SPD_OG", self.speed_og, 2);
        push_num(out, "HDG_OG", self.heading_og, 2);
        if self.index != 0 {
            let _ = write!(out, ",INDEX={}", self.index);
        }
        if self.thrust_mode_reverse {
            out.push_str(",THRUST_MODE_REVERSE=true");
        }
        if self.yaw.is_some() && !terse {
            // As the original: YAW printed is derived from the heading, not the stored yaw.
            let hdg = self.heading.unwrap_or(0.0);
            push_num(out, "YAW", Some(heading_to_radians(hdg)), 7);
        }
        push_num(out, "TIME", self.time, 2);
        push_num(out, "TRANSPARENCY", self.transparency, 2);
        push_num(out, "LENGTH", self.length, 2);
        push_num(out, "BEAM", self.beam, 2);
        if let Some(t) = &self.trajectory {
            out.push_str(",TRAJECTORY={");
            out.push_str(t);
            out.push('}');
        }
        for (k, v) in &self.properties {
            out.push(',');
            out.push_str(k);
            out.push('=');
            out.push_str(v);
        }
    }

    /// Parses a node report (MOOS `string2NodeRecord`): `KEY=value` fields split on commas
    /// outside braces, keys case-insensitive, values trimmed; or the braced form
    /// `{"NAME":"abe",...}` (quotes dropped, `key:value`).
    ///
    /// Deviations (typed errors where the original silently mangles): a field without `=`,
    /// an empty key, a non-numeric value for a numeric key (the original files it as a
    /// property), a bad INDEX, unbalanced braces. Validity (name, position, …) is *not*
    /// checked here, as in the original; see [`NodeRecord::check_valid`].
    pub fn parse(report: &str) -> Result<Self, NodeRecordError> {
        let t = report.trim();
        if t.is_empty() {
            return Err(NodeRecordError::Empty);
        }
        let braced = t.len() >= 2 && t.starts_with('{') && t.ends_with('}');
        let mut rec = NodeRecord::default();
        if braced {
            let inner: String = t[1..t.len() - 1].chars().filter(|&c| c != '"').collect();
            for (i, field) in inner.split(',').enumerate() {
                if field.trim().is_empty() {
                    continue;
                }
                let (k, v) = field.split_once(':').ok_or_else(|| {
                    NodeRecordError::MissingEquals { index: i, field: field.to_string() }
                })?;
                rec.apply_field(i, field, k.trim(), v.trim(), false)?;
            }
        } else {
            // As `split_outside_braces(t, ',')` then each field in order, without the
            // vector: the braces are checked over the whole report first (so an unbalanced
            // report fails as such whatever its fields), then the fields are cut on commas
            // outside braces (bytes suffice: '{', '}' and ',' never occur inside a multi-byte
            // UTF-8 sequence).
            if !check_braces(t)? {
                // No braces at all: every comma separates.
                for (index, field) in t.split(',').enumerate() {
                    rec.apply_plain_field(index, field)?;
                }
                return Ok(rec);
            }
            let b = t.as_bytes();
            let mut depth: i32 = 0;
            let mut start = 0;
            let mut index = 0;
            for pos in 0..=b.len() {
                let c = b.get(pos).copied();
                match c {
                    Some(b'{') => depth += 1,
                    Some(b'}') => depth -= 1,
                    Some(b',') | None if depth == 0 => {
                        rec.apply_plain_field(index, &t[start..pos])?;
                        index += 1;
                        start = pos + 1;
                    }
                    _ => {}
                }
            }
        }
        Ok(rec)
    }

    /// One `KEY=value` field of the plain form (field `index` of the report).
    fn apply_plain_field(&mut self, index: usize, field: &str) -> Result<(), NodeRecordError> {
        if trim(field).is_empty() {
            return Ok(());
        }
        let Some((k, v)) = field.split_once('=') else {
            return Err(NodeRecordError::MissingEquals { index, field: field.to_string() });
        };
        self.apply_field(index, field, trim(k), trim(v), true)
    }

    fn apply_field(
        &mut self,
        index: usize,
        field: &str,
        key: &str,
        value: &str,
        keep_unknown: bool,
    ) -> Result<(), NodeRecordError> {
        if key.is_empty() {
            return Err(NodeRecordError::EmptyKey { index, field: field.to_string() });
        }
        // The key upper-cased (ASCII) on the stack; a longer key matches no known key.
        let mut buf = [0u8; MAX_KEY];
        let up: &[u8] = if key.len() <= MAX_KEY {
            let up = &mut buf[..key.len()];
            up.copy_from_slice(key.as_bytes());
            up.make_ascii_uppercase();
            up
        } else {
            b""
        };
        let num = |v: &str| -> Result<f64, NodeRecordError> {
            if is_number_with_exponent(v) {
                v.parse::<f64>().map_err(|_| NodeRecordError::BadNumber {
                    key: key.to_string(),
                    value: v.to_string(),
                })
            } else {
                Err(NodeRecordError::BadNumber { key: key.to_string(), value: v.to_string() })
            }
        };
        match up {
            b"NAME" => self.name = value.to_string(),
            b"TYPE" => self.vtype = value.to_string(),
            b"MODE" => self.mode = value.to_string(),
            b"MODE_AUX" => self.mode_aux = value.to_string(),
            b"ALLSTOP" => self.allstop = value.to_string(),
            b"COLOR" => self.color = value.to_string(),
            b"GROUP" => self.group = value.to_string(),
            b"VSOURCE" => self.vsource = value.to_string(),
            b"LOAD_WARNING" => self.load_warning = value.to_string(),
            b"THRUST_MODE_REVERSE" => self.thrust_mode_reverse = value.eq_ignore_ascii_case("true"),
            b"TRAJECTORY" => self.trajectory = Some(strip_braces(value).to_string()),
            b"INDEX" => {
                let v = num(value)
                    .map_err(|_| NodeRecordError::BadIndex { value: value.to_string() })?;
                if v < 0.0 || !v.is_finite() {
                    return Err(NodeRecordError::BadIndex { value: value.to_string() });
                }
                self.index = v as u64;
            }
            b"TIME" | b"UTC_TIME" => self.time = Some(num(value)?),
            b"X" => self.x = Some(num(value)?),
            b"Y" => self.y = Some(num(value)?),
            b"LAT" => self.lat = Some(num(value)?),
            b"LON" => self.lon = Some(num(value)?),
            b"SPD" | b"SPEED" => self.speed = Some(num(value)?),
            b"HDG" | b"HEADING" => self.heading = Some(num(value)?),
            b"DEP" | b"DEPTH" => self.depth = Some(num(value)?),
            b"LENGTH" | b"LEN" => self.length = Some(num(value)?),
            b"BEAM" => self.beam = Some(num(value)?),
            b"YAW" => self.yaw = Some(num(value)?),
            b"ALT" | b"ALTITUDE" => self.altitude = Some(num(value)?),
            b"HDG_OG" => self.heading_og = Some(num(value)?),
            b"COG" => self.cog = Some(num(value)?),
            b"SPD_OG" => self.speed_og = Some(num(value)?),
            b"TRANSPARENCY" => self.transparency = Some(num(value)?),
            _ => {
                // The braced form of the original drops unknown keys; the plain form keeps
                // them as properties (key as written).
                if keep_unknown {
                    self.properties.insert(key.to_string(), value.to_string());
                }
            }
        }
        Ok(())
    }

    /// True if X and Y are both set.
    pub fn has_xy(&self) -> bool {
        self.x.is_some() && self.y.is_some()
    }

    /// True if LAT and LON are both set.
    pub fn has_latlon(&self) -> bool {
        self.lat.is_some() && self.lon.is_some()
    }

    /// MOOS `NodeRecord::valid()`: name, speed, heading, and x/y or lat/lon.
    pub fn is_valid(&self) -> bool {
        !self.name.is_empty()
            && self.speed.is_some()
            && self.heading.is_some()
            && (self.has_xy() || self.has_latlon())
    }

    /// MOOS `valid(check, why)`: checks the comma-separated fields named in `check`
    /// (name, type, mode, mode_aux, allstop, load_warning, x, y, speed, heading, depth, time,
    /// transparency, length, beam, yaw, lat, lon, trajectory).
    pub fn check_valid(&self, check: &str) -> Result<(), NodeRecordInvalid> {
        let mut missing = Vec::new();
        for f in check.split(',') {
            let f = f.trim().to_ascii_lowercase();
            let absent = match f.as_str() {
                "name" => self.name.is_empty(),
                "type" => self.vtype.is_empty(),
                "mode" => self.mode.is_empty(),
                "mode_aux" => self.mode_aux.is_empty(),
                "allstop" => self.allstop.is_empty(),
                "load_warning" => self.load_warning.is_empty(),
                "x" => self.x.is_none(),
                "y" => self.y.is_none(),
                "speed" => self.speed.is_none(),
                "heading" => self.heading.is_none(),
                "depth" => self.depth.is_none(),
                "time" => self.time.is_none(),
                "transparency" => self.transparency.is_none(),
                "length" => self.length.is_none(),
                "beam" => self.beam.is_none(),
                "yaw" => self.yaw.is_none(),
                "lat" => self.lat.is_none(),
                "lon" => self.lon.is_none(),
                "trajectory" => self.trajectory.is_none(),
                _ => false,
            };
            if absent {
                missing.push(f);
            }
        }
        if missing.is_empty() {
            Ok(())
        } else {
            Err(NodeRecordInvalid { missing: missing.join(",") })
        }
    }

    /// The ledger's type fix (sim.md §4.3): `uuv` → `auv`; unknown types (case-insensitive)
    /// → `ship`. Known types are kept as written.
    pub fn fixed_type(&self) -> String {
        let t = self.vtype.to_ascii_lowercase();
        if t == "uuv" {
            "auv".to_string()
        } else if KNOWN_TYPES.contains(&t.as_str()) {
            self.vtype.clone()
        } else {
            "ship".to_string()
        }
    }

    /// The ledger's default length for a type when LENGTH is missing or 0 (sim.md §4.3);
    /// `None` for types without a default (the length then stays unset).
    pub fn default_length_for_type(vtype: &str) -> Option<f64> {
        match vtype.to_ascii_lowercase().as_str() {
            "auv" | "kayak" | "heron" => Some(3.0),
            "glider" => Some(2.0),
            "cray" | "bcray" | "crayx" | "bcrayx" => Some(1.5),
            "ship" => Some(12.0),
            "longship" => Some(15.0),
            "wamv" | "smr" => Some(6.0),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parse as first written (split into a vector, `str::trim`), the reference.
    fn parse_plain_reference(t: &str) -> Result<NodeRecord, NodeRecordError> {
        let mut rec = NodeRecord::default();
        for (i, field) in split_outside_braces(t, ',')?.into_iter().enumerate() {
            if field.trim().is_empty() {
                continue;
            }
            let (k, v) = field.split_once('=').ok_or_else(|| NodeRecordError::MissingEquals {
                index: i,
                field: field.to_string(),
            })?;
            rec.apply_field(i, field, k.trim(), v.trim(), true)?;
        }
        Ok(rec)
    }

    #[test]
    fn push_fixed_is_the_standard_format() {
        let mut rng = crate::test_rng::XorShift::new(0x2545_f491_4f6c_dd1d);
        let mut next = move || rng.next_u64();
        let mut values = vec![
            0.0,
            -0.0,
            0.125,
            0.375,
            2.5,
            1.5,
            0.5,
            -0.5,
            0.045,
            1.005,
            -1.125,
            47.594,
            1.2,
            999.995,
            0.0049999,
            5e-324,
            -5e-324,
            1e-300,
            9.999999999e14,
            -9.999999999e14,
            1e15,
            1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            123_456_789.123_456_78,
        ];
        // Exact ties at every digit count, and random values over all magnitudes.
        for k in 0..200 {
            values.push((2 * k + 1) as f64 / 8.0);
            values.push(-((2 * k + 1) as f64) / 1024.0);
        }
        for _ in 0..4000 {
            let v = f64::from_bits(next());
            if v.is_finite() {
                values.push(v);
            }
            let small = (next() >> 11) as f64 / (1u64 << 53) as f64;
            values.push((small - 0.5) * 10f64.powi((next() % 30) as i32 - 12));
        }
        for &v in &values {
            for d in 0..=11 {
                let mut s = String::new();
                push_fixed(&mut s, v, d);
                assert_eq!(s, format!("{v:.d$}"), "{v:e} with {d} digits");
            }
        }
    }

    #[test]
    fn parse_matches_reference_split() {
        let cases = [
            "NAME=abe,X=1.5,Y=-2,SPD=1.2,HDG=90,TYPE=kayak,LENGTH=3,TIME=12.25",
            "name=abe , x = 1 ,y=2,,spd=0,hdg=3,  Foo = bar ,\tTYPE=heron\u{0b}",
            "NAME=\u{a0}é,X=1,Y=2,TRAJECTORY={1,2:3,4},MODE={a,b},Z=ü",
            "NAME=a,X=1,,,Y=2,",
            "NAME=a,X=1,Y",
            "NAME=a,=3",
            "NAME=a,X=abc",
            "NAME=a,INDEX=-1",
            "NAME=a,TRAJECTORY={1,2",
            "NAME=a},X={1",
            "NAME=a,X=1}{",
            "NAME=a,X=1,Y=2,SOME_VERY_LONG_PROPERTY_KEY=7,thrust_mode_reverse=TRUE",
            "NAME=a,X=1,\u{3000}Y=2\u{3000},\u{85}SPD=1",
        ];
        for c in cases {
            let t = c.trim();
            assert_eq!(NodeRecord::parse(c), parse_plain_reference(t), "{c:?}");
        }
        assert!(NodeRecord::parse("NAME=a,X=1,Y").is_err());
        let r = NodeRecord::parse("name=abe, x = 1 ,Foo= bar").expect("parses");
        assert_eq!((r.name.as_str(), r.x), ("abe", Some(1.0)));
        assert_eq!(r.properties.get("Foo").map(String::as_str), Some("bar"));
    }
}
