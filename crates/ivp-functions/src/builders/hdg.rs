//! ZAIC_HDG: asymmetric heading preference (ivp.md §6.2).

use super::convert::function_1d;
use super::sampled::{pieces_from_samples, LinearPiece, SAMPLE_TOLERANCE};
use super::{check_samples, finite, Axis, BuildError};
use crate::domain::IvPDomain;
use crate::function::IvPFunction;

const B: &str = "ZAIC_HDG";

/// MOOS-IvP `ZAIC_HDG`: utility `maxutil` at the summit heading, falling linearly to
/// `lowdelta_util` / `highdelta_util` at `lowdelta` / `highdelta` degrees to port / starboard,
/// then on to the side's floor (`lminutil` / `hminutil`) at the opposite heading.
///
/// Domain requirement (as MOOS-IvP): the variable must lie within `[0, 360)` and have at least 4
/// points; otherwise the builder **replaces its domain by `name:0:359:360`** (with a warning),
/// which is what the original does.
///
/// Setters follow the original's return values (a refused value is an `Err`; values applied
/// before it stay applied, as in MOOS-IvP where `setParams` stops at the first `false` but the
/// function can still be extracted).
///
/// ```
/// use ivp_functions::builders::ZaicHdg;
/// use ivp_functions::domain::IvPDomain;
/// let dom = IvPDomain::new().with_var("course", 0.0, 359.0, 360).unwrap();
/// let mut z = ZaicHdg::new(&dom, "course").unwrap();
/// z.set_params(90.0, 30.0, 60.0, 50.0, 70.0, 0.0, 10.0, 100.0).unwrap();
/// assert_eq!(z.extract().unwrap().pdmap().len(), 4);
/// ```
#[derive(Debug, Clone)]
pub struct ZaicHdg {
    axis: Axis,
    summit: f64,
    ldelta: f64,
    hdelta: f64,
    ldelta_util: f64,
    hdelta_util: f64,
    lminutil: f64,
    hminutil: f64,
    maxutil: f64,
    domain_replaced: bool,
}

impl ZaicHdg {
    /// A ZAIC_HDG over variable `var` of `domain` (see the type docs for domain substitution).
    pub fn new(domain: &IvPDomain, var: &str) -> Result<Self, BuildError> {
        let mut axis = Axis::lookup(B, domain, var)?;
        let mut domain_replaced = false;
        if axis.low < 0.0 || axis.high >= 360.0 || axis.points < 4 {
            // MOOS-IvP compatibility: the original silently substitutes 0:359:360.
            tracing::warn!(
                target: "ivp_functions::builders",
                "ZAIC_HDG: domain {}:{}:{}:{} not within [0,360) with >= 4 points; using {}:0:359:360",
                axis.name, axis.low, axis.high, axis.points, axis.name
            );
            axis = Axis { name: axis.name, low: 0.0, high: 359.0, points: 360, delta: 1.0 };
            domain_replaced = true;
        }
        Ok(ZaicHdg {
            axis,
            summit: 0.0,
            ldelta: 0.0,
            hdelta: 0.0,
            ldelta_util: 50.0,
            hdelta_util: 50.0,
            lminutil: 0.0,
            hminutil: 0.0,
            maxutil: 100.0,
            domain_replaced,
        })
    }

    /// True if the given domain was unusable and `name:0:359:360` is used instead.
    pub fn domain_replaced(&self) -> bool {
        self.domain_replaced
    }

    /// MOOS `setParams(summit, ldelta, hdelta, ldelta_util, hdelta_util, lminutil, hminutil,
    /// maxutil)`: applies the setters in that order and stops at the first refusal.
    #[allow(clippy::too_many_arguments)]
    pub fn set_params(
        &mut self,
        summit: f64,
        ldelta: f64,
        hdelta: f64,
        ldelta_util: f64,
        hdelta_util: f64,
        lminutil: f64,
        hminutil: f64,
        maxutil: f64,
    ) -> Result<(), BuildError> {
        self.set_summit(summit)?;
        self.set_low_delta(ldelta)?;
        self.set_high_delta(hdelta)?;
        self.set_low_delta_util(ldelta_util)?;
        self.set_high_delta_util(hdelta_util)?;
        self.set_min_max_util(lminutil, hminutil, maxutil)
    }

    /// Summit heading; taken modulo 360 into `[0, 360)`, refused if outside the domain.
    pub fn set_summit(&mut self, v: f64) -> Result<(), BuildError> {
        let v = angle360(finite(B, "summit", v)?);
        if v < self.axis.low || v > self.axis.high {
            return Err(BuildError::invalid(
                B,
                "summit",
                format!("{v} outside the domain [{}, {}]", self.axis.low, self.axis.high),
            ));
        }
        self.summit = v;
        Ok(())
    }

    /// Port-side break distance in degrees, clipped to `[0, 180]`.
    pub fn set_low_delta(&mut self, v: f64) -> Result<(), BuildError> {
        self.ldelta = finite(B, "lowdelta", v)?.clamp(0.0, 180.0);
        Ok(())
    }

    /// Starboard-side break distance in degrees, clipped to `[0, 180]`.
    pub fn set_high_delta(&mut self, v: f64) -> Result<(), BuildError> {
        self.hdelta = finite(B, "highdelta", v)?.clamp(0.0, 180.0);
        Ok(())
    }

    /// Utility at the port break, clipped to `[lminutil, maxutil]` as they are now.
    pub fn set_low_delta_util(&mut self, v: f64) -> Result<(), BuildError> {
        let mut v = finite(B, "lowdelta_util", v)?;
        if v < self.lminutil {
            v = self.lminutil;
        } else if v > self.maxutil {
            v = self.maxutil;
        }
        self.ldelta_util = v;
        Ok(())
    }

    /// Utility at the starboard break, clipped to `[hminutil, maxutil]` as they are now.
    pub fn set_high_delta_util(&mut self, v: f64) -> Result<(), BuildError> {
        let mut v = finite(B, "highdelta_util", v)?;
        if v < self.hminutil {
            v = self.hminutil;
        } else if v > self.maxutil {
            v = self.maxutil;
        }
        self.hdelta_util = v;
        Ok(())
    }

    /// Port floor, starboard floor and maximum utility. Refused if a floor exceeds `maxutil`
    /// or both floors equal it; negative floors become 0; the delta utils are re-clipped.
    pub fn set_min_max_util(&mut self, lmin: f64, hmin: f64, max: f64) -> Result<(), BuildError> {
        let mut lmin = finite(B, "lminutil", lmin)?;
        let mut hmin = finite(B, "hminutil", hmin)?;
        let max = finite(B, "maxutil", max)?;
        if lmin > max {
            return Err(BuildError::invalid(B, "lminutil", format!("{lmin} above maxutil {max}")));
        }
        if hmin > max {
            return Err(BuildError::invalid(B, "hminutil", format!("{hmin} above maxutil {max}")));
        }
        if lmin == max && hmin == max {
            return Err(BuildError::invalid(
                B,
                "maxutil",
                format!("both floors equal maxutil {max}"),
            ));
        }
        if lmin < 0.0 {
            lmin = 0.0;
        }
        if hmin < 0.0 {
            hmin = 0.0;
        }
        self.lminutil = lmin;
        self.hminutil = hmin;
        self.maxutil = max;
        if self.ldelta_util < lmin {
            self.ldelta_util = lmin;
        }
        if self.ldelta_util > max {
            self.ldelta_util = max;
        }
        if self.hdelta_util < hmin {
            self.hdelta_util = hmin;
        }
        if self.hdelta_util > max {
            self.hdelta_util = max;
        }
        Ok(())
    }

    fn eval_point(&self, ix: u32) -> f64 {
        let x = self.axis.val(ix);
        if !(0.0..360.0).contains(&x) {
            return 0.0;
        }
        let s = self.summit;
        let mut to_right = true;
        if s < 180.0 {
            if x < s || (s + (360.0 - x)) < 180.0 {
                to_right = false;
            }
        } else if s > x && (s - x) < 180.0 {
            to_right = false;
        }
        if to_right {
            let mut m = x - s;
            if m < 0.0 {
                m += 360.0;
            }
            if m == self.hdelta {
                self.hdelta_util
            } else if m < self.hdelta {
                let slope = (self.maxutil - self.hdelta_util) / self.hdelta;
                self.maxutil - slope * m
            } else {
                let mut brk = s + self.hdelta;
                if brk >= 360.0 {
                    brk -= 360.0;
                }
                let mut k = x - brk;
                if k < 0.0 {
                    k += 360.0;
                }
                let run = 180.0 - self.hdelta;
                // Deviation: MOOS-IvP divides by zero here when highdelta == 180 (only reachable
                // through floating error); we return 0 like its port-side guard does.
                if run == 0.0 {
                    return 0.0;
                }
                let slope = (self.hdelta_util - self.hminutil) / run;
                self.hdelta_util - slope * k
            }
        } else {
            let mut m = s - x;
            if m < 0.0 {
                m += 360.0;
            }
            if m == self.ldelta {
                self.ldelta_util
            } else if m < self.ldelta {
                let slope = (self.maxutil - self.ldelta_util) / self.ldelta;
                self.maxutil - slope * m
            } else {
                let mut brk = s - self.ldelta;
                if brk < 0.0 {
                    brk += 360.0;
                }
                let mut k = brk - x;
                if k < 0.0 {
                    k += 360.0;
                }
                if k >= 360.0 {
                    k -= 360.0;
                }
                let run = 180.0 - self.ldelta;
                if run == 0.0 {
                    return 0.0;
                }
                let slope = (self.ldelta_util - self.lminutil) / run;
                self.ldelta_util - slope * k
            }
        }
    }

    /// The utility at every index of the (possibly substituted) domain.
    pub fn sample_values(&self) -> Vec<f64> {
        (0..self.axis.points).map(|i| self.eval_point(i)).collect()
    }

    /// The pieces (ivp.md §5) of the extracted function.
    pub fn pieces(&self) -> Vec<LinearPiece> {
        pieces_from_samples(&self.sample_values(), SAMPLE_TOLERANCE)
    }

    /// MOOS `extractIvPFunction()`.
    pub fn extract(&self) -> Result<IvPFunction, BuildError> {
        check_samples(B, &self.axis)?;
        function_1d(B, &self.axis, &self.pieces())
    }
}

/// Wrap an angle into `[0, 360)` (MOOS-IvP `angle360`).
pub(crate) fn angle360(mut a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    a %= 360.0;
    if a < 0.0 {
        a += 360.0;
    }
    if a >= 360.0 {
        a -= 360.0;
    }
    a
}
