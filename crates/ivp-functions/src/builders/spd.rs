//! ZAIC_SPD (ivp.md §6.4) and the control-point piece builder it uses (§6.3).

use super::convert::function_1d;
use super::sampled::LinearPiece;
use super::{finite, Axis, BuildError};
use crate::domain::IvPDomain;
use crate::function::IvPFunction;

const B: &str = "ZAIC_SPD";

#[inline]
fn line(a: i32, va: f64, b: i32, vb: f64, lo: i32, hi: i32) -> LinearPiece {
    let slope = if b == a { 0.0 } else { (vb - va) / f64::from(b - a) };
    LinearPiece { lo, hi, slope, intercept: va - slope * f64::from(a) }
}

/// Build linear pieces through control points `(d[k], r[k])` as MOOS-IvP's ZAIC_SPD does
/// (ivp.md §6.3). `d` must be strictly increasing, start at 0 and end at `n_points - 1`.
///
/// MOOS-IvP compatibility (defect reproduced on purpose): when two interior control points are
/// consecutive indices, the piece between them **starts at the first of them again**, so that
/// index is covered by two pieces and a point evaluation there reports "not covered" (golden
/// `spd_consecutive`, index 4). The solver still sees the right value from either piece.
pub fn pieces_from_control_points(
    d: &[i32],
    r: &[f64],
    n_points: u32,
) -> Result<Vec<LinearPiece>, BuildError> {
    let n = d.len();
    let bad = |why: String| Err(BuildError::NoFunction { builder: B, reason: why });
    if n == 0 || n != r.len() {
        return bad(format!("{} control indices for {} values", n, r.len()));
    }
    let last = n_points as i64 - 1;
    if d[0] != 0 || i64::from(d[n - 1]) != last || d.windows(2).any(|w| w[0] >= w[1]) {
        return bad(format!("control indices {d:?} not strictly increasing from 0 to {last}"));
    }
    let mut out = Vec::with_capacity(n);
    if n == 1 {
        out.push(line(d[0], r[0], d[0], r[0], d[0], d[0]));
        return Ok(out);
    }
    if n == 2 {
        out.push(line(d[0], r[0], d[1], r[1], d[0], d[1]));
        return Ok(out);
    }
    for k in 0..n - 1 {
        if k == 0 {
            out.push(line(d[0], r[0], d[1], r[1], d[0], d[1]));
        } else if d[k] + 1 == d[k + 1] {
            if k + 1 == n - 1 {
                let p = d[k + 1];
                out.push(LinearPiece { lo: p, hi: p, slope: 0.0, intercept: r[k + 1] });
            } else {
                // Defect reproduced: the piece includes d[k], already covered by piece k-1.
                out.push(line(d[k], r[k], d[k + 1], r[k + 1], d[k], d[k + 1]));
            }
        } else {
            out.push(line(d[k], r[k], d[k + 1], r[k + 1], d[k] + 1, d[k + 1]));
        }
    }
    Ok(out)
}

/// MOOS-IvP `ZAIC_SPD`: speed preference through five control points: `(domain low,
/// min_spd_util)`, `(low_spd, low_spd_util)`, `(med_spd, max_util)`, `(hgh_spd, hgh_spd_util)`,
/// `(domain high, max_spd_util)`.
///
/// The 8-argument [`set_params`](Self::set_params) returns, like the original, whether an
/// adjustment of the parameters was necessary (`Ok(true)`); that is **not** a failure.
///
/// ```
/// use ivp_functions::builders::ZaicSpd;
/// use ivp_functions::domain::IvPDomain;
/// let dom = IvPDomain::new().with_var("speed", 0.0, 3.0, 31).unwrap();
/// let mut z = ZaicSpd::new(&dom, "speed").unwrap();
/// let adjusted = z.set_params(1.2, 0.1, 1.6, 70.0, 20.0, 0.0, 0.0, 100.0).unwrap();
/// assert!(!adjusted);
/// assert_eq!(z.extract().unwrap().pdmap().len(), 4);
/// ```
#[derive(Debug, Clone)]
pub struct ZaicSpd {
    axis: Axis,
    med_spd: f64,
    low_spd: f64,
    hgh_spd: f64,
    low_spd_util: f64,
    hgh_spd_util: f64,
    min_spd_util: f64,
    max_spd_util: f64,
    max_util: f64,
}

impl ZaicSpd {
    /// A ZAIC_SPD over variable `var` of `domain` with MOOS-IvP defaults.
    pub fn new(domain: &IvPDomain, var: &str) -> Result<Self, BuildError> {
        let axis = Axis::lookup(B, domain, var)?;
        if axis.points < 2 || axis.delta <= 0.0 {
            return Err(BuildError::Domain {
                builder: B,
                reason: format!("variable '{}' needs at least 2 points", axis.name),
            });
        }
        Ok(ZaicSpd {
            med_spd: 0.0,
            low_spd: axis.low,
            hgh_spd: axis.high,
            low_spd_util: 0.0,
            hgh_spd_util: 0.0,
            min_spd_util: 0.0,
            max_spd_util: 0.0,
            max_util: 100.0,
            axis,
        })
    }

    fn clamp_spd(&self, v: f64) -> f64 {
        v.clamp(self.axis.low, self.axis.high)
    }

    fn clamp_util(&self, v: f64) -> f64 {
        v.clamp(0.0, self.max_util.max(0.0))
    }

    /// Preferred speed (utility `max_util`), clamped into the domain.
    pub fn set_med_speed(&mut self, v: f64) -> Result<(), BuildError> {
        self.med_spd = self.clamp_spd(finite(B, "med_spd", v)?);
        Ok(())
    }

    /// Lower knee speed, clamped into the domain.
    pub fn set_low_speed(&mut self, v: f64) -> Result<(), BuildError> {
        self.low_spd = self.clamp_spd(finite(B, "low_spd", v)?);
        Ok(())
    }

    /// Upper knee speed, clamped into the domain.
    pub fn set_hgh_speed(&mut self, v: f64) -> Result<(), BuildError> {
        self.hgh_spd = self.clamp_spd(finite(B, "hgh_spd", v)?);
        Ok(())
    }

    /// Utility at the lower knee, clamped into `[0, max_util]`.
    pub fn set_low_speed_util(&mut self, v: f64) -> Result<(), BuildError> {
        self.low_spd_util = self.clamp_util(finite(B, "low_spd_util", v)?);
        Ok(())
    }

    /// Utility at the upper knee, clamped into `[0, max_util]`.
    pub fn set_hgh_speed_util(&mut self, v: f64) -> Result<(), BuildError> {
        self.hgh_spd_util = self.clamp_util(finite(B, "hgh_spd_util", v)?);
        Ok(())
    }

    /// Utility at the domain low.
    pub fn set_min_spd_util(&mut self, v: f64) -> Result<(), BuildError> {
        self.min_spd_util = finite(B, "min_spd_util", v)?;
        Ok(())
    }

    /// Utility at the domain high.
    pub fn set_max_spd_util(&mut self, v: f64) -> Result<(), BuildError> {
        self.max_spd_util = finite(B, "max_spd_util", v)?;
        Ok(())
    }

    /// Utility at the preferred speed.
    pub fn set_max_util(&mut self, v: f64) -> Result<(), BuildError> {
        self.max_util = finite(B, "max_util", v)?;
        Ok(())
    }

    /// MOOS `setParams(med, low, hgh, low_util, hgh_util, min_spd_util, max_spd_util,
    /// max_util)`: applies the setters in this order, then [`adjust`](Self::adjust). Returns
    /// `Ok(true)` if the adjustment changed something (the original's "misleading" return).
    #[allow(clippy::too_many_arguments)]
    pub fn set_params(
        &mut self,
        med: f64,
        low: f64,
        hgh: f64,
        low_util: f64,
        hgh_util: f64,
        min_spd_util: f64,
        max_spd_util: f64,
        max_util: f64,
    ) -> Result<bool, BuildError> {
        self.set_med_speed(med)?;
        self.set_low_speed(low)?;
        self.set_hgh_speed(hgh)?;
        self.set_low_speed_util(low_util)?;
        self.set_hgh_speed_util(hgh_util)?;
        self.set_min_spd_util(min_spd_util)?;
        self.set_max_spd_util(max_spd_util)?;
        self.set_max_util(max_util)?;
        Ok(self.adjust())
    }

    /// Make the parameters consistent (also done at extraction): `low <= med <= hgh` inside the
    /// domain, utilities capped at `max_util`, and a knee sitting on a domain end takes that
    /// end's utility. Returns true if a rule applied.
    pub fn adjust(&mut self) -> bool {
        let (lo, hi) = (self.axis.low, self.axis.high);
        let mut adj = false;
        let mut set = |slot: &mut f64, v: f64| {
            if *slot != v {
                *slot = v;
                adj = true;
            }
        };
        let med = self.med_spd.clamp(lo, hi);
        set(&mut self.med_spd, med);
        let low = self.low_spd.clamp(lo, self.med_spd);
        set(&mut self.low_spd, low);
        let hgh = self.hgh_spd.clamp(self.med_spd, hi);
        set(&mut self.hgh_spd, hgh);
        let mx = self.max_util;
        let v = self.min_spd_util.min(mx);
        set(&mut self.min_spd_util, v);
        let v = self.low_spd_util.min(mx);
        set(&mut self.low_spd_util, v);
        let v = self.hgh_spd_util.min(mx);
        set(&mut self.hgh_spd_util, v);
        let v = self.max_spd_util.min(mx);
        set(&mut self.max_spd_util, v);
        // These two rules count as an adjustment even when the value does not change (golden
        // `spd_med_zero` / `spd_med_top` record a `true` return with equal utilities).
        if self.low_spd == lo {
            self.low_spd_util = self.min_spd_util;
            adj = true;
        }
        if self.hgh_spd == hi {
            self.hgh_spd_util = self.max_spd_util;
            adj = true;
        }
        adj
    }

    fn idx(&self, v: f64) -> i32 {
        let last = self.axis.points as i64 - 1;
        let raw = ((v - self.axis.low) / self.axis.delta + 0.5).trunc();
        (raw.clamp(0.0, last as f64)) as i32
    }

    /// The control points `(index, utility)` the function is built through.
    pub fn control_points(&self) -> (Vec<i32>, Vec<f64>) {
        let mut z = self.clone();
        z.adjust();
        let i2 = z.idx(z.med_spd);
        let i1 = z.idx(z.low_spd).min(i2);
        let i3 = z.idx(z.hgh_spd).max(i2);
        let top = z.axis.points as i32 - 1;
        let mut d = Vec::with_capacity(5);
        let mut r = Vec::with_capacity(5);
        if i2 != 0 {
            d.push(0);
            r.push(z.min_spd_util);
        }
        if i1 != 0 && i1 != i2 {
            d.push(i1);
            r.push(z.low_spd_util);
        }
        d.push(i2);
        r.push(z.max_util);
        if i3 != i2 {
            d.push(i3);
            r.push(z.hgh_spd_util);
        }
        if top != i3 {
            d.push(top);
            r.push(z.max_spd_util);
        }
        (d, r)
    }

    /// The pieces of the extracted function.
    pub fn pieces(&self) -> Result<Vec<LinearPiece>, BuildError> {
        let (d, r) = self.control_points();
        pieces_from_control_points(&d, &r, self.axis.points)
    }

    /// MOOS `extractIvPFunction()` (re-runs the adjustment first).
    pub fn extract(&self) -> Result<IvPFunction, BuildError> {
        function_1d(B, &self.axis, &self.pieces()?)
    }
}
