//! [`IvPDomain`]: the ordered list of uniformly discretized decision variables (ivp.md §2).

use std::fmt;

use thiserror::Error;

/// Why a domain variable could not be added or a domain string could not be parsed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DomainError {
    /// A variable with this name already exists in the domain.
    #[error("domain variable '{0}' already exists")]
    DuplicateName(String),
    /// The variable name is empty.
    #[error("domain variable name is empty")]
    EmptyName,
    /// `low > high` (or either is not finite).
    #[error("domain variable '{name}': invalid range low={low} high={high}")]
    BadRange {
        /// Variable name.
        name: String,
        /// Given low bound.
        low: f64,
        /// Given high bound.
        high: f64,
    },
    /// `points < 1`, or `points == 1` while `low != high`.
    #[error("domain variable '{name}': invalid point count {points} for range [{low}, {high}]")]
    BadPoints {
        /// Variable name.
        name: String,
        /// Given low bound.
        low: f64,
        /// Given high bound.
        high: f64,
        /// Given point count.
        points: i64,
    },
    /// More points than [`MAX_VAR_POINTS`] in one variable, or more than
    /// [`MAX_DOMAIN_POINTS`] in the whole grid.
    #[error("domain variable '{name}': {points} points make a grid of {total:e} points, more than the limit of {limit} (MAX_VAR_POINTS {MAX_VAR_POINTS}, MAX_DOMAIN_POINTS {MAX_DOMAIN_POINTS})")]
    TooLarge {
        /// Variable name.
        name: String,
        /// Its point count.
        points: u32,
        /// Grid size with it.
        total: f64,
        /// The limit exceeded.
        limit: u64,
    },
    /// A textual domain could not be parsed.
    #[error("malformed domain string at byte {pos}: {reason} (in '{text}')")]
    Parse {
        /// Byte offset of the offending field in the input.
        pos: usize,
        /// What was wrong.
        reason: String,
        /// The input text.
        text: String,
    },
}

/// Most points of one domain variable (issue 18: a `speed;0;4;2147483647` domain would
/// allocate tens of GB). MOOS-IvP has no limit.
pub const MAX_VAR_POINTS: u32 = 1 << 24;
/// Most points of a whole domain (product over its variables).
pub const MAX_DOMAIN_POINTS: u64 = 1 << 26;

/// One decision variable: `points` values `low, low+delta, ..., high`.
#[derive(Debug, Clone, PartialEq)]
pub struct DomainVar {
    name: String,
    low: f64,
    high: f64,
    points: u32,
    delta: f64,
}

impl DomainVar {
    /// Variable name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Lowest value.
    pub fn low(&self) -> f64 {
        self.low
    }
    /// Highest value.
    pub fn high(&self) -> f64 {
        self.high
    }
    /// Number of grid points (>= 1).
    pub fn points(&self) -> u32 {
        self.points
    }
    /// Grid step `(high - low) / (points - 1)`, 0 for a single point.
    pub fn delta(&self) -> f64 {
        self.delta
    }
}

/// How a real value is snapped to a grid index (ivp.md §2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Snap {
    /// Round down (MOOS-IvP snap type 0).
    Floor,
    /// Round up (snap type 1).
    Ceil,
    /// Nearest, with exact half-way values going down (snap type 2).
    Nearest,
}

/// An ordered set of named, uniformly discretized variables (MOOS-IvP `IvPDomain`).
///
/// Dimension `d` of every box of a function refers to the `d`-th variable of its domain.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct IvPDomain {
    vars: Vec<DomainVar>,
}

impl IvPDomain {
    /// An empty domain.
    pub fn new() -> Self {
        Self { vars: Vec::new() }
    }

    /// Append a variable. Fails (domain unchanged) on a duplicate or empty name, `low > high`,
    /// `points < 1`, or `points == 1` with `low != high`.
    pub fn add_var(
        &mut self,
        name: &str,
        low: f64,
        high: f64,
        points: u32,
    ) -> Result<(), DomainError> {
        if name.is_empty() {
            return Err(DomainError::EmptyName);
        }
        if self.index_of(name).is_some() {
            return Err(DomainError::DuplicateName(name.to_string()));
        }
        if !(low.is_finite() && high.is_finite()) || low > high {
            return Err(DomainError::BadRange { name: name.to_string(), low, high });
        }
        if points < 1 || (points == 1 && high != low) {
            return Err(DomainError::BadPoints {
                name: name.to_string(),
                low,
                high,
                points: i64::from(points),
            });
        }
        let delta = if points == 1 { 0.0 } else { (high - low) / f64::from(points - 1) };
        if !delta.is_finite() {
            // `x;-1e308;1e308;11`: the span overflows, every value would be infinite.
            return Err(DomainError::BadRange { name: name.to_string(), low, high });
        }
        let total =
            self.vars.iter().map(|v| f64::from(v.points)).product::<f64>() * f64::from(points);
        if points > MAX_VAR_POINTS || total > MAX_DOMAIN_POINTS as f64 {
            // Deviation: MOOS-IvP takes any size and then fails to allocate.
            let limit =
                if points > MAX_VAR_POINTS { u64::from(MAX_VAR_POINTS) } else { MAX_DOMAIN_POINTS };
            return Err(DomainError::TooLarge { name: name.to_string(), points, total, limit });
        }
        self.vars.push(DomainVar { name: name.to_string(), low, high, points, delta });
        Ok(())
    }

    /// Builder-style [`add_var`](Self::add_var).
    pub fn with_var(
        mut self,
        name: &str,
        low: f64,
        high: f64,
        points: u32,
    ) -> Result<Self, DomainError> {
        self.add_var(name, low, high, points)?;
        Ok(self)
    }

    /// Number of variables (dimensions).
    pub fn size(&self) -> usize {
        self.vars.len()
    }

    /// True when the domain has no variable.
    pub fn is_empty(&self) -> bool {
        self.vars.is_empty()
    }

    /// All variables in order.
    pub fn vars(&self) -> &[DomainVar] {
        &self.vars
    }

    /// Variable `d` (None if out of range).
    pub fn var(&self, d: usize) -> Option<&DomainVar> {
        self.vars.get(d)
    }

    /// Dimension index of the variable named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }

    /// True if a variable named `name` exists.
    pub fn has_var(&self, name: &str) -> bool {
        self.index_of(name).is_some()
    }

    /// Name of dimension `d` ("" if out of range).
    pub fn var_name(&self, d: usize) -> &str {
        self.vars.get(d).map_or("", |v| v.name.as_str())
    }

    /// Low bound of dimension `d` (0 if out of range).
    pub fn low(&self, d: usize) -> f64 {
        self.vars.get(d).map_or(0.0, |v| v.low)
    }

    /// High bound of dimension `d` (0 if out of range).
    pub fn high(&self, d: usize) -> f64 {
        self.vars.get(d).map_or(0.0, |v| v.high)
    }

    /// Point count of dimension `d` (0 if out of range).
    pub fn points(&self, d: usize) -> u32 {
        self.vars.get(d).map_or(0, |v| v.points)
    }

    /// Grid step of dimension `d` (0 if out of range).
    pub fn delta(&self, d: usize) -> f64 {
        self.vars.get(d).map_or(0.0, |v| v.delta)
    }

    /// Product of all point counts, as f64 (MOOS-IvP `getTotalPoints`); 1 for an empty domain.
    pub fn total_points(&self) -> f64 {
        self.vars.iter().map(|v| f64::from(v.points)).product()
    }

    /// Native value of index `j` of dimension `d`: `low + delta * j`. None if `d` or `j` is out
    /// of range.
    pub fn value_of(&self, d: usize, j: u32) -> Option<f64> {
        let v = self.vars.get(d)?;
        if j >= v.points {
            return None;
        }
        Some(v.low + v.delta * f64::from(j))
    }

    /// Infallible [`value_of`](Self::value_of): 0.0 when out of range (as MOOS-IvP `getVal`).
    pub fn val(&self, d: usize, j: u32) -> f64 {
        self.value_of(d, j).unwrap_or(0.0)
    }

    /// Snap a real value of dimension `d` to a grid index (ivp.md §2.3, clamped to the domain).
    /// Returns 0 if `d` is out of range.
    pub fn discrete_index(&self, d: usize, val: f64, snap: Snap) -> u32 {
        let Some(v) = self.vars.get(d) else { return 0 };
        snap_index(v.low, v.high, v.points, v.delta, val, snap)
    }

    /// Domain made of the named variables in the listed order (None if any is missing).
    pub fn sub_domain(&self, names: &[&str]) -> Option<IvPDomain> {
        let mut out = IvPDomain::new();
        for n in names {
            let v = self.vars.get(self.index_of(n)?)?;
            out.vars.push(v.clone());
        }
        Some(out)
    }

    /// `self`'s variables followed by the variables of `other` not already present.
    pub fn union(&self, other: &IvPDomain) -> IvPDomain {
        let mut out = self.clone();
        for v in &other.vars {
            if !out.has_var(&v.name) {
                out.vars.push(v.clone());
            }
        }
        out
    }

    /// True if the two domains share any variable name.
    pub fn shares_var_with(&self, other: &IvPDomain) -> bool {
        self.vars.iter().any(|v| other.has_var(&v.name))
    }

    /// MOOS-IvP `domainToString`: `name,low,high,points` per variable, joined by `:`; low/high
    /// printed with 5 decimals and compacted (`course,0,359,360:speed,0,3,31`).
    pub fn to_moos_string(&self) -> String {
        self.to_string_with_sep(',')
    }

    /// Like [`to_moos_string`](Self::to_moos_string) but with `sep` between the four fields of
    /// each variable (the IvP function encoding uses `;`).
    pub fn to_string_with_sep(&self, sep: char) -> String {
        let mut s = String::new();
        for (i, v) in self.vars.iter().enumerate() {
            if i > 0 {
                s.push(':');
            }
            s.push_str(&v.name);
            s.push(sep);
            s.push_str(&compact_fixed5(v.low));
            s.push(sep);
            s.push_str(&compact_fixed5(v.high));
            s.push(sep);
            s.push_str(&v.points.to_string());
        }
        s
    }

    /// Short form: names joined by `:`.
    pub fn to_short_string(&self) -> String {
        self.vars.iter().map(|v| v.name.as_str()).collect::<Vec<_>>().join(":")
    }

    /// MOOS-IvP `stringToDomain`: `name,low,high,points` tuples joined by `:`. Where the original
    /// silently returns an empty domain, this returns an error naming the offending field.
    pub fn from_moos_string(text: &str) -> Result<IvPDomain, DomainError> {
        parse_tuples(text, ',', 0)
    }

    /// Parse one helm-configuration domain entry (helm.md): `name:low:high:points`, commas
    /// accepted as separators, `delta=D` instead of the point count, optional fifth field
    /// `optional`. Returns the variable name, low, high, points and the optional flag.
    pub fn parse_helm_entry(text: &str) -> Result<HelmDomainEntry, DomainError> {
        parse_helm_entry(text)
    }

    /// Add one helm-configuration entry (see [`parse_helm_entry`](Self::parse_helm_entry)).
    /// Returns whether the entry was marked `optional`.
    pub fn add_helm_entry(&mut self, text: &str) -> Result<bool, DomainError> {
        let e = parse_helm_entry(text)?;
        self.add_var(&e.name, e.low, e.high, e.points)?;
        Ok(e.optional)
    }
}

impl fmt::Display for IvPDomain {
    /// Same text as [`IvPDomain::to_moos_string`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_moos_string())
    }
}

/// One parsed helm-configuration domain entry.
#[derive(Debug, Clone, PartialEq)]
pub struct HelmDomainEntry {
    /// Variable name.
    pub name: String,
    /// Low bound.
    pub low: f64,
    /// High bound.
    pub high: f64,
    /// Point count (from the fourth field, or derived from `delta=`).
    pub points: u32,
    /// True if the entry carried the `optional` flag.
    pub optional: bool,
}

pub(crate) fn snap_index(
    low: f64,
    high: f64,
    points: u32,
    delta: f64,
    val: f64,
    snap: Snap,
) -> u32 {
    if val <= low || points <= 1 {
        return 0;
    }
    if val >= high {
        return points - 1;
    }
    let ceil_rule = |x: f64| -> u32 {
        let q = (x - low) / delta;
        let t = q.trunc();
        // As IvPDomain::getDiscreteVal: one up only when q is above its truncation, so a
        // nearest snap of a value in (low, low + delta/2) (q in (-0.5, 0)) gives 0.
        let r = if q > t { t + 1.0 } else { t };
        clamp_idx(r, points)
    };
    match snap {
        Snap::Floor => clamp_idx(((val - low) / delta).trunc(), points),
        Snap::Ceil => ceil_rule(val),
        Snap::Nearest => ceil_rule(val - delta / 2.0),
    }
}

fn clamp_idx(x: f64, points: u32) -> u32 {
    if x.is_nan() || x <= 0.0 {
        0
    } else if x >= f64::from(points - 1) {
        points - 1
    } else {
        x as u32
    }
}

/// Print with 5 decimals, then drop trailing zeros and a trailing `.` (MOOS `dstringCompact`).
pub(crate) fn compact_fixed5(x: f64) -> String {
    let mut s = format!("{x:.5}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".to_string();
    }
    s
}

fn perr(pos: usize, reason: impl Into<String>, text: &str) -> DomainError {
    DomainError::Parse { pos, reason: reason.into(), text: text.to_string() }
}

/// Parse `name<sep>low<sep>high<sep>points` tuples joined by `:`. `base` is added to reported
/// positions (for strings embedded in a larger text).
pub(crate) fn parse_tuples(text: &str, sep: char, base: usize) -> Result<IvPDomain, DomainError> {
    let mut dom = IvPDomain::new();
    if text.is_empty() {
        return Err(perr(base, "empty domain", text));
    }
    let mut off = 0usize;
    for tuple in text.split(':') {
        let start = base + off;
        let fields: Vec<&str> = tuple.split(sep).collect();
        if fields.len() != 4 {
            return Err(perr(
                start,
                format!("expected 4 '{sep}'-separated fields (name{sep}low{sep}high{sep}points), found {}", fields.len()),
                text,
            ));
        }
        let mut foff = [0usize; 4];
        let mut acc = 0;
        for (i, f) in fields.iter().enumerate() {
            foff[i] = start + acc;
            acc += f.len() + sep.len_utf8();
        }
        let name = fields[0].trim();
        if name.is_empty() {
            return Err(perr(foff[0], "empty variable name", text));
        }
        let low = parse_f64(fields[1])
            .ok_or_else(|| perr(foff[1], format!("low '{}' is not a number", fields[1]), text))?;
        let high = parse_f64(fields[2])
            .ok_or_else(|| perr(foff[2], format!("high '{}' is not a number", fields[2]), text))?;
        let points: u32 = fields[3].trim().parse().map_err(|_| {
            perr(foff[3], format!("points '{}' is not a non-negative integer", fields[3]), text)
        })?;
        dom.add_var(name, low, high, points).map_err(|e| perr(start, e.to_string(), text))?;
        off += tuple.len() + 1;
    }
    Ok(dom)
}

fn parse_f64(s: &str) -> Option<f64> {
    let s = s.trim();
    if s.is_empty() {
        return None;
    }
    let v: f64 = s.parse().ok()?;
    v.is_finite().then_some(v)
}

fn parse_helm_entry(text: &str) -> Result<HelmDomainEntry, DomainError> {
    // Positions are tracked over the original text; both ':' and ',' separate fields.
    let mut fields: Vec<(usize, &str)> = Vec::new();
    let mut start = 0usize;
    for (i, c) in text.char_indices() {
        if c == ':' || c == ',' {
            fields.push((start, &text[start..i]));
            start = i + 1;
        }
    }
    fields.push((start, &text[start..]));
    if fields.len() != 4 && fields.len() != 5 {
        return Err(perr(
            0,
            format!("expected name:low:high:points[:optional], found {} fields", fields.len()),
            text,
        ));
    }
    let name = fields[0].1.trim();
    if name.is_empty() {
        return Err(perr(fields[0].0, "empty variable name", text));
    }
    let low = parse_f64(fields[1].1)
        .ok_or_else(|| perr(fields[1].0, format!("low '{}' is not a number", fields[1].1), text))?;
    let high = parse_f64(fields[2].1).ok_or_else(|| {
        perr(fields[2].0, format!("high '{}' is not a number", fields[2].1), text)
    })?;
    if low > high {
        return Err(perr(fields[1].0, format!("low {low} is above high {high}"), text));
    }
    let pf = fields[3].1.trim();
    let points = if let Some(d) = pf.strip_prefix("delta=") {
        let delta = parse_f64(d).filter(|d| *d > 0.0).ok_or_else(|| {
            perr(fields[3].0, format!("delta '{d}' is not a positive number"), text)
        })?;
        delta_to_points(low, high, delta).ok_or_else(|| {
            perr(fields[3].0, format!("delta {delta} gives an invalid point count"), text)
        })?
    } else {
        pf.parse::<u32>().map_err(|_| {
            perr(fields[3].0, format!("points '{pf}' is not a non-negative integer"), text)
        })?
    };
    let optional = match fields.get(4) {
        None => false,
        Some((p, f)) => {
            if f.trim().eq_ignore_ascii_case("optional") {
                true
            } else {
                return Err(perr(
                    *p,
                    format!("unknown fifth field '{f}' (only 'optional' is allowed)"),
                    text,
                ));
            }
        }
    };
    Ok(HelmDomainEntry { name: name.to_string(), low, high, points, optional })
}

/// Point count for a `delta=D` helm entry: `trunc((high - low) / D + 1)`, accepted only if
/// `0 < D <= high - low` (helm.md §2.1).
fn delta_to_points(low: f64, high: f64, delta: f64) -> Option<u32> {
    if !(delta > 0.0 && delta <= high - low) {
        return None;
    }
    let p = ((high - low) / delta + 1.0).trunc();
    (p.is_finite() && p >= 1.0 && p <= f64::from(u32::MAX)).then_some(p as u32)
}
