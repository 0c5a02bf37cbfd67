//! ZAIC_LEQ ("less or equal is good") and ZAIC_HEQ ("greater or equal is good"), ivp.md §6.5.

use super::convert::function_1d;
use super::sampled::LinearPiece;
use super::{finite, Axis, BuildError};
use crate::domain::IvPDomain;
use crate::function::IvPFunction;

/// The tiny slope MOOS-IvP adds to flat parts to break ties toward the summit.
const BREAK_TIES: f64 = 0.00001;

/// Shared parameters of ZAIC_LEQ / ZAIC_HEQ (MOOS-IvP's ZAIC_HLEQ base class).
#[derive(Debug, Clone)]
struct Hleq {
    builder: &'static str,
    axis: Axis,
    summit: f64,
    summit_delta: f64,
    basewidth: f64,
    minutil: f64,
    maxutil: f64,
    poisoned: Option<String>,
}

impl Hleq {
    fn new(builder: &'static str, domain: &IvPDomain, var: &str) -> Result<Self, BuildError> {
        let axis = Axis::lookup(builder, domain, var)?;
        if axis.delta <= 0.0 {
            return Err(BuildError::Domain {
                builder,
                reason: format!("variable '{}' needs at least 2 points", axis.name),
            });
        }
        Ok(Hleq {
            builder,
            axis,
            summit: 0.0,
            summit_delta: 0.0,
            basewidth: 0.0,
            minutil: 0.0,
            maxutil: 100.0,
            poisoned: None,
        })
    }

    fn fail(&mut self, e: BuildError) -> BuildError {
        self.poisoned.get_or_insert_with(|| e.to_string());
        e
    }

    fn set_summit(&mut self, v: f64) -> Result<(), BuildError> {
        let v = finite(self.builder, "summit", v).map_err(|e| self.fail(e))?;
        if v < self.axis.low || v > self.axis.high {
            tracing::debug!(
                target: "ivp_functions::builders",
                builder = self.builder,
                "summit {v} outside the domain (accepted, as MOOS-IvP)"
            );
        }
        self.summit = v;
        Ok(())
    }

    fn set_summit_delta(&mut self, v: f64) -> Result<(), BuildError> {
        let v = finite(self.builder, "summit_delta", v).map_err(|e| self.fail(e))?;
        self.summit_delta = v.max(0.0);
        Ok(())
    }

    fn set_basewidth(&mut self, v: f64) -> Result<(), BuildError> {
        let v = finite(self.builder, "basewidth", v).map_err(|e| self.fail(e))?;
        if v < 0.0 {
            let e = BuildError::invalid(self.builder, "basewidth", format!("{v} is negative"));
            return Err(self.fail(e));
        }
        self.basewidth = v;
        Ok(())
    }

    fn set_min_max_util(&mut self, min: f64, max: f64) -> Result<(), BuildError> {
        let min = finite(self.builder, "minutil", min).map_err(|e| self.fail(e))?;
        let max = finite(self.builder, "maxutil", max).map_err(|e| self.fail(e))?;
        if min >= max {
            let e = BuildError::invalid(
                self.builder,
                "minutil",
                format!("minutil {min} must be below maxutil {max}"),
            );
            return Err(self.fail(e));
        }
        self.minutil = min;
        self.maxutil = max;
        Ok(())
    }

    fn state_ok(&self) -> Result<(), BuildError> {
        match &self.poisoned {
            Some(cause) => {
                Err(BuildError::StateNotOk { builder: self.builder, cause: cause.clone() })
            }
            None => Ok(()),
        }
    }

    /// MOOS-IvP compatibility (defect reproduced): the index ignores the domain low
    /// (`trunc(value/delta + 0.5)`), so these builders are only right for domains starting at 0.
    fn idx(&self, v: f64) -> i32 {
        let last = f64::from(self.axis.points - 1);
        (v / self.axis.delta + 0.5).trunc().clamp(0.0, last) as i32
    }

    fn ibw(&self) -> f64 {
        ((self.basewidth + self.axis.delta / 2.0) / self.axis.delta).trunc()
    }

    fn leq_pieces(&self) -> Vec<LinearPiece> {
        let top = self.axis.points as i32 - 1;
        let b = self.idx(self.summit + self.basewidth);
        let a = self.idx(self.summit).min(b);
        let mut out = Vec::with_capacity(4);
        // MOOS-IvP compatibility (defect reproduced; ivp.md §6.5 omits the condition, the
        // public source has it): the first piece exists only when the summit index is above 0,
        // so a summit mapping to index 0 leaves index 0 covered by no piece (mirror image of
        // ZAIC_HEQ's uncovered top index).
        if a > 0 {
            let mut p1 = LinearPiece { lo: 0, hi: a, slope: BREAK_TIES, intercept: self.maxutil };
            let point = (self.summit_delta > 0.0 && a > 1).then(|| {
                p1.hi = a - 1;
                LinearPiece {
                    lo: a,
                    hi: a,
                    slope: 0.0,
                    intercept: self.maxutil + self.summit_delta,
                }
            });
            out.push(p1);
            out.extend(point);
        }
        if a < b {
            let slope = -(self.maxutil - self.minutil) / self.ibw();
            let intercept = if a > 0 {
                self.maxutil - slope * f64::from(a)
            } else {
                self.minutil - slope * f64::from(b)
            };
            out.push(LinearPiece { lo: a + 1, hi: b, slope, intercept });
        }
        if b < top {
            out.push(LinearPiece {
                lo: b + 1,
                hi: top,
                slope: -BREAK_TIES,
                intercept: self.minutil,
            });
        }
        out
    }

    fn heq_pieces(&self) -> Vec<LinearPiece> {
        let top = self.axis.points as i32 - 1;
        let b = self.idx(self.summit);
        let a = self.idx(self.summit - self.basewidth).min(b);
        let mut out = Vec::with_capacity(4);
        // MOOS-IvP compatibility (defect reproduced): when the summit maps to the last index
        // this first piece is absent and index N-1 is covered by no piece (golden `heq_top`).
        if b < top {
            let mut p1 =
                LinearPiece { lo: b, hi: top, slope: -BREAK_TIES, intercept: self.maxutil };
            let point = (self.summit_delta > 0.0 && b < top - 1).then(|| {
                p1.lo = b + 1;
                LinearPiece {
                    lo: b,
                    hi: b,
                    slope: 0.0,
                    intercept: self.maxutil + self.summit_delta,
                }
            });
            out.push(p1);
            out.extend(point);
        }
        if a < b {
            let slope = (self.maxutil - self.minutil) / self.ibw();
            let intercept = if a > 0 {
                self.minutil - slope * f64::from(a)
            } else {
                self.maxutil - slope * f64::from(b)
            };
            out.push(LinearPiece { lo: a, hi: b - 1, slope, intercept });
        }
        if a > 0 {
            out.push(LinearPiece { lo: 0, hi: a - 1, slope: BREAK_TIES, intercept: self.minutil });
        }
        out
    }
}

macro_rules! hleq_type {
    ($(#[$doc:meta])* $name:ident, $builder:literal, $pieces:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone)]
        pub struct $name {
            inner: Hleq,
        }

        impl $name {
            /// A builder over variable `var` of `domain` (needs at least 2 points).
            pub fn new(domain: &IvPDomain, var: &str) -> Result<Self, BuildError> {
                Ok(Self { inner: Hleq::new($builder, domain, var)? })
            }

            /// Summit (native units). Outside the domain is accepted (MOOS-IvP only warns).
            pub fn set_summit(&mut self, v: f64) -> Result<(), BuildError> {
                self.inner.set_summit(v)
            }

            /// Extra utility of the single summit point; negative becomes 0.
            pub fn set_summit_delta(&mut self, v: f64) -> Result<(), BuildError> {
                self.inner.set_summit_delta(v)
            }

            /// Width of the sloped part (native units); negative is refused and poisons the
            /// builder, as in MOOS-IvP.
            pub fn set_basewidth(&mut self, v: f64) -> Result<(), BuildError> {
                self.inner.set_basewidth(v)
            }

            /// Minimum and maximum utility; `min >= max` is refused and poisons the builder.
            pub fn set_min_max_util(&mut self, min: f64, max: f64) -> Result<(), BuildError> {
                self.inner.set_min_max_util(min, max)
            }

            /// The pieces of the extracted function, in MOOS-IvP array order.
            pub fn pieces(&self) -> Result<Vec<LinearPiece>, BuildError> {
                self.inner.state_ok()?;
                Ok(self.inner.$pieces())
            }

            /// MOOS `extractIvPFunction()`.
            pub fn extract(&self) -> Result<IvPFunction, BuildError> {
                let p = self.pieces()?;
                function_1d($builder, &self.inner.axis, &p)
            }
        }
    };
}

hleq_type!(
    /// MOOS-IvP `ZAIC_LEQ`: utility `maxutil` up to the summit (with a 1e-5 upward tilt that
    /// breaks ties toward it), falling linearly to `minutil` over `basewidth`, then flat (with a
    /// 1e-5 downward tilt).
    ///
    /// MOOS-IvP compatibility: indices ignore the domain low (correct for domains starting at 0
    /// only), and a summit on index 0 leaves that index uncovered, as in the original.
    ///
    /// ```
    /// use ivp_functions::builders::ZaicLeq;
    /// use ivp_functions::domain::IvPDomain;
    /// let dom = IvPDomain::new().with_var("speed", 0.0, 3.0, 31).unwrap();
    /// let mut z = ZaicLeq::new(&dom, "speed").unwrap();
    /// z.set_summit(1.5).unwrap();
    /// z.set_basewidth(0.5).unwrap();
    /// assert_eq!(z.pieces().unwrap().len(), 3);
    /// ```
    ZaicLeq,
    "ZAIC_LEQ",
    leq_pieces
);

hleq_type!(
    /// MOOS-IvP `ZAIC_HEQ`: the mirror image of [`ZaicLeq`] (utility `maxutil` at and above the
    /// summit).
    ///
    /// MOOS-IvP compatibility: indices ignore the domain low, and a summit on the last index
    /// leaves that index uncovered (both reproduced so the golden vectors match).
    ZaicHeq,
    "ZAIC_HEQ",
    heq_pieces
);
