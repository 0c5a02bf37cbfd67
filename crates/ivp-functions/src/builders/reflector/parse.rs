//! OF_Reflector parameters and their MOOS-IvP string forms (ivp.md §6.8.2).

use super::{IBox, B};
use crate::builders::BuildError;
use crate::domain::{IvPDomain, Snap};

/// Parameters of an [`OF_Reflector`](super::Reflector) build, in index units (parsed against the
/// reflector's domain). Parse once, reuse every helm iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct ReflectorParams {
    /// Target piece count of the uniform stage (`uniform_amount`, default 1).
    pub uniform_amount: u32,
    /// Explicit uniform piece edge lengths in points, per dimension (`uniform_piece`).
    pub uniform_piece: Option<Vec<i32>>,
    /// Gel edge lengths in points for the search grid (`uniform_grid`; default: the piece).
    pub uniform_grid: Option<Vec<i32>>,
    pub(crate) refine_regions: Vec<IBox>,
    pub(crate) refine_pieces: Vec<Vec<i32>>,
    pub(crate) plateaus: Vec<IBox>,
    pub(crate) basins: Vec<IBox>,
    /// Extra pieces from error-driven splitting (`smart_amount`).
    pub smart_amount: u32,
    /// Extra pieces as a percentage of the count before smart refinement (`smart_percent`).
    pub smart_percent: u32,
    /// Stop splitting when the worst error is at most this (`smart_thresh`).
    pub smart_thresh: f64,
    /// Extra splitting around the maximum after smart refinement (`auto_peak`, default false).
    pub auto_peak: bool,
    /// Cap on the pieces auto peak adds (`auto_peak_max_pcs`; 0 = until the best piece is a
    /// point).
    pub auto_peak_max_pcs: u32,
    /// Priority queue depth (`queue_levels`, default 8).
    pub queue_levels: u32,
    /// Clamp regression intercepts into the sampled range (`strict_range`, default true).
    pub strict_range: bool,
    /// Plateau check tolerance (`pcheck_thresh`, typed only; stored).
    pub pcheck_thresh: f64,
    refine_points: usize,
}

impl Default for ReflectorParams {
    fn default() -> Self {
        ReflectorParams {
            uniform_amount: 1,
            uniform_piece: None,
            uniform_grid: None,
            refine_regions: Vec::new(),
            refine_pieces: Vec::new(),
            plateaus: Vec::new(),
            basins: Vec::new(),
            smart_amount: 0,
            smart_percent: 0,
            smart_thresh: 0.0,
            auto_peak: false,
            auto_peak_max_pcs: 0,
            queue_levels: 8,
            strict_range: true,
            pcheck_thresh: 0.001,
            refine_points: 0,
        }
    }
}

fn bad(param: &str, reason: impl Into<String>) -> BuildError {
    BuildError::invalid(B, param, reason)
}

fn number(param: &str, value: &str) -> Result<f64, BuildError> {
    let v: f64 =
        value.trim().parse().map_err(|_| bad(param, format!("'{value}' is not a number")))?;
    if !v.is_finite() {
        return Err(bad(param, format!("'{value}' is not finite")));
    }
    Ok(v)
}

fn boolean(param: &str, value: &str) -> Result<bool, BuildError> {
    match value {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(bad(param, format!("'{value}' must be true or false"))),
    }
}

/// Split off an optional `kind @` prefix; returns (kind, rest).
fn prefix(value: &str) -> (Option<&str>, &str) {
    match value.split_once('@') {
        Some((k, rest)) => (Some(k.trim()), rest.trim()),
        None => (None, value.trim()),
    }
}

/// `name:v[:v2]` entries keyed by lower-cased name; every domain variable must be present.
fn entries<'a>(
    param: &str,
    domain: &IvPDomain,
    body: &'a str,
) -> Result<Vec<Vec<&'a str>>, BuildError> {
    let mut found: Vec<Option<Vec<&'a str>>> = vec![None; domain.size()];
    for item in body.split(',') {
        let item = item.trim();
        if item.is_empty() {
            continue;
        }
        let fields: Vec<&str> = item.split(':').map(str::trim).collect();
        if fields.len() < 2 {
            return Err(bad(param, format!("entry '{item}' is not name:value")));
        }
        let name = fields[0];
        if let Some(d) = (0..domain.size()).find(|&d| domain.var_name(d).to_lowercase() == name) {
            found[d] = Some(fields[1..].to_vec());
        }
        // Names not in the domain are ignored, as in MOOS-IvP.
    }
    found
        .into_iter()
        .enumerate()
        .map(|(d, f)| {
            f.ok_or_else(|| bad(param, format!("variable '{}' not given", domain.var_name(d))))
        })
        .collect()
}

/// A piece / grid size string (`discrete @ x:3, y:3` or `native @ x:45, y:1.0`, native when
/// there is no prefix) to edge lengths in points.
pub(crate) fn parse_piece(
    param: &str,
    domain: &IvPDomain,
    value: &str,
) -> Result<Vec<i32>, BuildError> {
    let (kind, body) = prefix(value);
    let discrete = match kind {
        None | Some("native") | Some("float") => false,
        Some("discrete") => true,
        Some(k) => return Err(bad(param, format!("unknown prefix '{k}'"))),
    };
    let ents = entries(param, domain, body)?;
    let mut out = Vec::with_capacity(domain.size());
    for (d, f) in ents.iter().enumerate() {
        if f.len() != 1 {
            return Err(bad(param, format!("'{}' needs exactly one value", domain.var_name(d))));
        }
        let pts = domain.points(d) as i64;
        let len: i64 = if discrete {
            let v = number(param, f[0])?;
            v.trunc() as i64
        } else {
            let (lo, hi, delta) = (domain.low(d), domain.high(d), domain.delta(d));
            let v = if f[0] == "all" { hi } else { number(param, f[0])? };
            let v = v.clamp(lo, hi);
            if delta > 0.0 {
                (v / delta + 0.5).trunc().min(i64::MAX as f64) as i64
            } else {
                1
            }
        };
        // Deviation: a length rounding to 0 points makes MOOS-IvP build a box with high index
        // -1 (its tiling then never terminates); we refuse it.
        if len <= 0 {
            return Err(bad(
                param,
                format!("'{}' length gives {len} points (must be >= 1)", domain.var_name(d)),
            ));
        }
        // Discrete lengths are capped at the point count (as MOOS-IvP); native ones are not
        // (MOOS-IvP keeps e.g. `speed:6` on speed:0:3:31 as 30 points, visible as the gel size
        // in the string encoding). Tiling caps them at the domain later.
        let len = if discrete { len.min(pts) } else { len.min(i64::from(i32::MAX)) };
        out.push(len as i32);
    }
    Ok(out)
}

/// A region string (`discrete @ x:10:20, y:0:5` or `native @ x:60:120, y:1:2`; `x:all` is the
/// full range) to an index box. A prefix is required.
pub(crate) fn parse_region(
    param: &str,
    domain: &IvPDomain,
    value: &str,
) -> Result<IBox, BuildError> {
    let (kind, body) = prefix(value);
    let discrete = match kind {
        Some("discrete") => true,
        Some("native") | Some("float") => false,
        Some(k) => return Err(bad(param, format!("unknown prefix '{k}'"))),
        // Deviation: the original does not handle a missing prefix safely; we refuse it.
        None => return Err(bad(param, "region needs a 'discrete @' or 'native @' prefix")),
    };
    let ents = entries(param, domain, body)?;
    let mut lo = Vec::with_capacity(domain.size());
    let mut hi = Vec::with_capacity(domain.size());
    for (d, f) in ents.iter().enumerate() {
        let name = domain.var_name(d);
        let top = domain.points(d) as i32 - 1;
        if f.len() == 1 && f[0] == "all" {
            lo.push(0);
            hi.push(top);
            continue;
        }
        if f.len() != 2 {
            return Err(bad(param, format!("'{name}' needs low:high or all")));
        }
        let a = number(param, f[0])?;
        let b = number(param, f[1])?;
        if a > b {
            return Err(bad(param, format!("'{name}' low {a} above high {b}")));
        }
        let (l, h) = if discrete {
            let (l, h) = (a.trunc() as i64, b.trunc() as i64);
            if h < 0 || l > i64::from(top) {
                return Err(bad(param, format!("'{name}' [{l}, {h}] outside the domain")));
            }
            (l.max(0) as i32, h.min(i64::from(top)) as i32)
        } else {
            if b < domain.low(d) || a > domain.high(d) {
                return Err(bad(param, format!("'{name}' [{a}, {b}] outside the domain")));
            }
            // Low bound snapped up, high bound snapped down (what the original code does).
            (
                domain.discrete_index(d, a, Snap::Ceil) as i32,
                domain.discrete_index(d, b, Snap::Floor) as i32,
            )
        };
        if l > h {
            return Err(bad(param, format!("'{name}' contains no grid point")));
        }
        lo.push(l);
        hi.push(h);
    }
    Ok(IBox { lo, hi })
}

impl ReflectorParams {
    /// Parse a whole MOOS-IvP parameter string against `domain` (see
    /// [`apply_str`](Self::apply_str)).
    pub fn parse(domain: &IvPDomain, text: &str) -> Result<Self, BuildError> {
        let mut p = ReflectorParams::default();
        p.apply_str(domain, text)?;
        Ok(p)
    }

    /// Apply `"p1 = v1 # p2 = v2 # ..."`: the text is lower-cased, split on `#`, each item split
    /// on `=`; items that do not split into exactly two parts are skipped (as MOOS-IvP).
    pub fn apply_str(&mut self, domain: &IvPDomain, text: &str) -> Result<(), BuildError> {
        let text = text.trim().to_lowercase();
        for item in text.split('#') {
            let parts: Vec<&str> = item.trim().split('=').collect();
            if parts.len() != 2 {
                continue;
            }
            self.apply(domain, parts[0].trim(), parts[1].trim())?;
        }
        Ok(())
    }

    /// Apply one parameter (MOOS-IvP `setParam(string, string)`; names case-insensitive).
    pub fn apply(&mut self, domain: &IvPDomain, name: &str, value: &str) -> Result<(), BuildError> {
        let name = name.trim().to_lowercase();
        let value = value.trim().to_lowercase();
        let v = value.as_str();
        match name.as_str() {
            "strict_range" => self.strict_range = boolean(&name, v)?,
            "uniform_amount" | "uniform_amt" => {
                let n = number(&name, v)?.trunc();
                if n < 1.0 {
                    return Err(bad(&name, "value must be >= 1"));
                }
                self.uniform_amount = n.min(f64::from(u32::MAX)) as u32;
            }
            "queue_levels" => {
                let n = number(&name, v)?.trunc();
                if n < 1.0 {
                    return Err(bad(&name, "value must be >= 1"));
                }
                self.queue_levels = n.min(10.0) as u32;
            }
            "uniform_piece" | "uniform_box" => {
                self.uniform_piece = Some(parse_piece(&name, domain, v)?);
            }
            "uniform_grid" => self.uniform_grid = Some(parse_piece(&name, domain, v)?),
            "plateau_region" => self.plateaus.push(parse_region(&name, domain, v)?),
            "basin_region" => self.basins.push(parse_region(&name, domain, v)?),
            "refine_region" | "focus_region" => {
                let (r, p) = (self.refine_regions.len(), self.refine_pieces.len());
                if r != p && r + 1 != p {
                    return Err(bad(
                        &name,
                        "refine_region and refine_piece must be added in pairs",
                    ));
                }
                self.refine_regions.push(parse_region(&name, domain, v)?);
            }
            "refine_piece" | "focus_box" => {
                let (r, p) = (self.refine_regions.len(), self.refine_pieces.len());
                if r != p && p + 1 != r {
                    return Err(bad(
                        &name,
                        "refine_piece and refine_region must be added in pairs",
                    ));
                }
                self.refine_pieces.push(parse_piece(&name, domain, v)?);
            }
            "refine_clear" => {
                self.refine_regions.clear();
                self.refine_pieces.clear();
            }
            "refine_point" => {
                // Accepted and unused by create(), as in MOOS-IvP.
                self.refine_points += 1;
            }
            "smart_amount" => {
                let n = number(&name, v)?.trunc();
                if n < 0.0 {
                    return Err(bad(&name, "value must be >= 0"));
                }
                self.smart_amount = n.min(f64::from(u32::MAX)) as u32;
            }
            "smart_percent" => {
                let n = number(&name, v)?.trunc();
                if n < 0.0 {
                    return Err(bad(&name, "value must be >= 0"));
                }
                self.smart_percent = n.min(f64::from(u32::MAX)) as u32;
            }
            "smart_thresh" => {
                let n = number(&name, v)?;
                if n < 0.0 {
                    return Err(bad(&name, "value must be >= 0"));
                }
                self.smart_thresh = n;
            }
            "auto_peak" => self.auto_peak = boolean(&name, v)?,
            "auto_peak_max_pcs" => {
                let n = number(&name, v)?.trunc();
                if n <= 0.0 {
                    return Err(bad(&name, "value must be > 0"));
                }
                self.auto_peak_max_pcs = n.min(f64::from(u32::MAX)) as u32;
            }
            _ => return Err(BuildError::UnknownParam { builder: B, param: name }),
        }
        Ok(())
    }

    /// Add a directed refinement pair: a region box (inclusive index bounds per dimension) and
    /// the piece edge lengths (points) to tile it with.
    pub fn add_refine(&mut self, lo: &[i32], hi: &[i32], piece: &[i32]) -> Result<(), BuildError> {
        check_box("refine_region", lo, hi)?;
        if piece.len() != lo.len() || piece.iter().any(|&l| l < 1) {
            return Err(bad("refine_piece", "edge lengths must be >= 1, one per dimension"));
        }
        if self.refine_regions.len() != self.refine_pieces.len() {
            return Err(bad(
                "refine_region",
                "refine_region and refine_piece must be added in pairs",
            ));
        }
        self.refine_regions.push(IBox { lo: lo.to_vec(), hi: hi.to_vec() });
        self.refine_pieces.push(piece.to_vec());
        Ok(())
    }

    /// Add a plateau region (inclusive index bounds): the AOF is at its known maximum there.
    pub fn add_plateau(&mut self, lo: &[i32], hi: &[i32]) -> Result<(), BuildError> {
        check_box("plateau_region", lo, hi)?;
        self.plateaus.push(IBox { lo: lo.to_vec(), hi: hi.to_vec() });
        Ok(())
    }

    /// Add a basin region (inclusive index bounds): the AOF is at its known minimum there.
    pub fn add_basin(&mut self, lo: &[i32], hi: &[i32]) -> Result<(), BuildError> {
        check_box("basin_region", lo, hi)?;
        self.basins.push(IBox { lo: lo.to_vec(), hi: hi.to_vec() });
        Ok(())
    }

    /// Forget all plateau and basin regions (behaviors reset them every iteration).
    pub fn clear_plateaus_and_basins(&mut self) {
        self.plateaus.clear();
        self.basins.clear();
    }
}

fn check_box(param: &str, lo: &[i32], hi: &[i32]) -> Result<(), BuildError> {
    if lo.len() != hi.len() || lo.is_empty() || lo.iter().zip(hi).any(|(a, b)| a > b || *a < 0) {
        return Err(bad(param, format!("invalid box {lo:?}..{hi:?}")));
    }
    Ok(())
}
