//! ZAIC_Vector: arbitrary piecewise-linear mapping through (value, utility) pairs (ivp.md §6.6).

use super::convert::function_1d;
use super::sampled::LinearPiece;
use super::{finite, Axis, BuildError};
use crate::domain::{IvPDomain, Snap};
use crate::function::IvPFunction;

const B: &str = "ZAIC_Vector";

/// MOOS-IvP `ZAIC_Vector`: a piecewise-linear function through `(domain value, utility)` pairs.
///
/// Values are snapped to the nearest index; the ends are extended flat to the domain ends;
/// pairs snapping to the same index are averaged. Unsorted domain values are sorted (stably).
///
/// ```
/// use ivp_functions::builders::ZaicVector;
/// use ivp_functions::domain::IvPDomain;
/// let dom = IvPDomain::new().with_var("speed", 0.0, 3.0, 31).unwrap();
/// let mut z = ZaicVector::new(&dom, "speed").unwrap();
/// z.set_domain_vals(&[0.0, 1.0, 2.0, 3.0]).unwrap();
/// z.set_range_vals(&[0.0, 100.0, 50.0, 0.0]).unwrap();
/// assert_eq!(z.pieces().unwrap().len(), 3);
/// ```
#[derive(Debug, Clone)]
pub struct ZaicVector {
    axis: Axis,
    domain: IvPDomain,
    domain_vals: Vec<f64>,
    range_vals: Vec<f64>,
    tolerance: f64,
}

impl ZaicVector {
    /// A ZAIC_Vector over variable `var` of `domain`.
    pub fn new(domain: &IvPDomain, var: &str) -> Result<Self, BuildError> {
        let axis = Axis::lookup(B, domain, var)?;
        let dom1 = axis.domain(B)?;
        Ok(ZaicVector {
            axis,
            domain: dom1,
            domain_vals: Vec::new(),
            range_vals: Vec::new(),
            tolerance: 0.1,
        })
    }

    /// The domain values. Refused if empty, non-finite, or if the first one lies outside the
    /// domain (as MOOS-IvP); later out-of-range values are clamped when snapped.
    pub fn set_domain_vals(&mut self, vals: &[f64]) -> Result<(), BuildError> {
        if vals.is_empty() {
            return Err(BuildError::invalid(B, "domain_vals", "empty list"));
        }
        for &v in vals {
            finite(B, "domain_vals", v)?;
        }
        let first = vals[0];
        if first < self.axis.low || first > self.axis.high {
            return Err(BuildError::invalid(
                B,
                "domain_vals",
                format!(
                    "first value {first} outside the domain [{}, {}]",
                    self.axis.low, self.axis.high
                ),
            ));
        }
        self.domain_vals = vals.to_vec();
        Ok(())
    }

    /// The utilities, one per domain value.
    pub fn set_range_vals(&mut self, vals: &[f64]) -> Result<(), BuildError> {
        if vals.is_empty() {
            return Err(BuildError::invalid(B, "range_vals", "empty list"));
        }
        for &v in vals {
            finite(B, "range_vals", v)?;
        }
        self.range_vals = vals.to_vec();
        Ok(())
    }

    /// Tolerance parameter (stored only; the current MOOS-IvP builder does not use it).
    pub fn set_tolerance(&mut self, tol: f64) -> Result<(), BuildError> {
        self.tolerance = finite(B, "tolerance", tol)?;
        Ok(())
    }

    /// The stored tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The pieces of the extracted function.
    pub fn pieces(&self) -> Result<Vec<LinearPiece>, BuildError> {
        if self.domain_vals.len() != self.range_vals.len() {
            return Err(BuildError::invalid(
                B,
                "range_vals",
                format!(
                    "{} utilities for {} domain values",
                    self.range_vals.len(),
                    self.domain_vals.len()
                ),
            ));
        }
        if self.domain_vals.is_empty() {
            return Err(BuildError::NoFunction { builder: B, reason: "no values set".into() });
        }
        let mut pairs: Vec<(f64, f64)> =
            self.domain_vals.iter().copied().zip(self.range_vals.iter().copied()).collect();
        // As MOOS-IvP: the order is checked on the values clamped into the domain (the raw
        // values are kept); if unsorted, the pairs are sorted by raw value, stably (the
        // original's selection of the first smallest remaining).
        let (lo, hi) = (self.axis.low, self.axis.high);
        let mut prev = pairs[0].0;
        let mut sort_needed = false;
        for &(v, _) in &pairs[1..] {
            let c = v.clamp(lo, hi);
            if c < prev {
                sort_needed = true;
            }
            prev = c;
        }
        if sort_needed {
            pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let top = self.axis.points as i32 - 1;
        let mut ix: Vec<i32> = Vec::with_capacity(pairs.len() + 2);
        let mut ut: Vec<f64> = Vec::with_capacity(pairs.len() + 2);
        for &(v, u) in &pairs {
            ix.push(self.domain.discrete_index(0, v, Snap::Nearest) as i32);
            ut.push(u);
        }
        if ix[0] != 0 {
            ix.insert(0, 0);
            ut.insert(0, ut[0]);
        }
        if ix[ix.len() - 1] != top {
            ix.push(top);
            ut.push(ut[ut.len() - 1]);
        }
        // Merge runs of equal indices by averaging their utilities.
        let mut mi: Vec<i32> = Vec::with_capacity(ix.len());
        let mut mu: Vec<f64> = Vec::with_capacity(ix.len());
        let mut k = 0;
        while k < ix.len() {
            let mut j = k + 1;
            let mut sum = ut[k];
            while j < ix.len() && ix[j] == ix[k] {
                sum += ut[j];
                j += 1;
            }
            mi.push(ix[k]);
            mu.push(sum / (j - k) as f64);
            k = j;
        }
        if mi.len() < 2 {
            return Err(BuildError::NoFunction {
                builder: B,
                reason: "fewer than two distinct control indices".into(),
            });
        }
        let mut out = Vec::with_capacity(mi.len() - 1);
        for k in 0..mi.len() - 1 {
            let (a, b) = (mi[k], mi[k + 1]);
            let (va, vb) = (mu[k], mu[k + 1]);
            let slope = (vb - va) / f64::from(b - a);
            let intercept = va - slope * f64::from(a);
            let lo = if k == 0 { a } else { a + 1 };
            out.push(LinearPiece { lo, hi: b, slope, intercept });
        }
        Ok(out)
    }

    /// MOOS `extractIvPFunction()`.
    pub fn extract(&self) -> Result<IvPFunction, BuildError> {
        function_1d(B, &self.axis, &self.pieces()?)
    }
}
