//! Builders that turn human parameters or analytic functions into IvP functions
//! (ivp.md §5 and §6): the ZAIC family, the OF_Reflector and the OF_Coupler.
//!
//! Every builder reproduces the piece layout (bounds, array order, weights) of its MOOS-IvP
//! counterpart, including the documented defects that change what a C++ peer observes
//! (overlapping ZAIC_SPD pieces, the uncovered top index of ZAIC_HEQ, ZAIC_LEQ/HEQ ignoring the
//! domain low, ZAIC_HDG's domain substitution). Where MOOS-IvP would crash, divide by zero or
//! silently drop data, the builders return a [`BuildError`] instead; each such deviation is
//! commented at the code.
//!
//! | MOOS-IvP class | Rust type |
//! |---|---|
//! | `ZAIC_PEAK` | [`ZaicPeak`] |
//! | `ZAIC_HDG` | [`ZaicHdg`] |
//! | `ZAIC_SPD` | [`ZaicSpd`] |
//! | `ZAIC_LEQ` / `ZAIC_HEQ` | [`ZaicLeq`] / [`ZaicHeq`] |
//! | `ZAIC_Vector` | [`ZaicVector`] |
//! | `OF_Coupler` | [`couple`] |
//! | `OF_Reflector` | [`Reflector`] with an [`Aof`] |
//!
//! # Typical helm-side use
//!
//! A COLREGs-style behavior parses its build info once and, every iteration, hands the reflector
//! a cheap closure over native `(course, speed)` values that captures the iteration's geometry
//! (no allocation per sample: the reflector passes reusable slices):
//!
//! ```
//! use ivp_functions::builders::{AofNative, Reflector};
//! use ivp_functions::IvPDomain;
//!
//! let helm = IvPDomain::from_moos_string("course,0,359,360:speed,0,3,31").unwrap();
//! let mut refl = Reflector::new(&helm).unwrap();
//! refl.set_params("uniform_grid = course:9,speed:6 # uniform_piece = discrete@course:3,speed:3")
//!     .unwrap();
//! // Per iteration: state computed once, captured by reference.
//! let (cn_bearing, min_util, max_util) = (40.0_f64, 10.0, 13.0);
//! let aof = AofNative(|v: &[f64]| {
//!     // stand-in for a CPA distance as a function of candidate course v[0], speed v[1]
//!     let off = (v[0] - cn_bearing).abs().min(360.0 - (v[0] - cn_bearing).abs());
//!     let cpa = off / 10.0 + v[1];
//!     if cpa < min_util { 0.0 } else if cpa > max_util { 100.0 }
//!     else { 25.0 + 75.0 * (cpa - min_util) / (max_util - min_util) }
//! });
//! let mut f = refl.build(&aof, true).unwrap(); // normalized to [0, 100]
//! f.set_pwt(175.0);
//! assert_eq!(f.pdmap().len(), 120 * 11);
//! ```
//!
//! `Reflector::build` takes `&self`, so one parsed reflector can serve several threads; the
//! helm's ~11 reflector functions per iteration can be built in parallel by the caller.

use thiserror::Error;

use crate::domain::{DomainVar, IvPDomain};

mod convert;
mod coupler;
mod hdg;
mod hleq;
mod peak;
mod reflector;
mod sampled;
mod spd;
mod vector;

pub use coupler::{couple, couple_with, CouplerOptions};
pub use hdg::ZaicHdg;
pub use hleq::{ZaicHeq, ZaicLeq};
pub use peak::{PeakComponent, ZaicPeak};
pub use reflector::{Aof, AofIndex, AofNative, Reflector, ReflectorParams};
pub use sampled::{pieces_from_samples, pieces_from_samples_into, LinearPiece, SAMPLE_TOLERANCE};
pub use spd::{pieces_from_control_points, ZaicSpd};
pub use vector::ZaicVector;

/// Why a builder refused its parameters or could not produce a function.
///
/// Every variant names the builder (`"ZAIC_PEAK"`, `"OF_Reflector"`, ...) so a message read in
/// a log says where the problem is.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BuildError {
    /// The named decision variable is not part of the given domain.
    #[error("{builder}: domain has no variable '{var}'")]
    UnknownVariable {
        /// Builder name.
        builder: &'static str,
        /// The missing variable.
        var: String,
    },
    /// A parameter value is not acceptable (MOOS-IvP's setter would return false, or the value
    /// is not finite).
    #[error("{builder}: invalid parameter '{param}': {reason}")]
    InvalidParam {
        /// Builder name.
        builder: &'static str,
        /// Parameter name as the MOOS-IvP setters / mission files spell it.
        param: String,
        /// Why it was refused.
        reason: String,
    },
    /// A parameter name the builder does not know.
    #[error("{builder}: unknown parameter '{param}'")]
    UnknownParam {
        /// Builder name.
        builder: &'static str,
        /// The offending name.
        param: String,
    },
    /// A ZAIC_PEAK component index that does not exist.
    #[error("{builder}: component index {index} out of range ({count} components)")]
    ComponentIndex {
        /// Builder name.
        builder: &'static str,
        /// Requested index.
        index: usize,
        /// Number of components.
        count: usize,
    },
    /// The domain cannot carry this builder's function.
    #[error("{builder}: unusable domain: {reason}")]
    Domain {
        /// Builder name.
        builder: &'static str,
        /// Why.
        reason: String,
    },
    /// An earlier setter failed and left the builder unusable (MOOS-IvP's `m_state_ok ==
    /// false`, after which `extractIvPFunction()` returns no function).
    #[error("{builder}: builder state not ok after an earlier error: {cause}")]
    StateNotOk {
        /// Builder name.
        builder: &'static str,
        /// The first error that poisoned the state.
        cause: String,
    },
    /// The inputs were accepted but no function can be produced (e.g. too few points).
    #[error("{builder}: cannot build a function: {reason}")]
    NoFunction {
        /// Builder name.
        builder: &'static str,
        /// Why.
        reason: String,
    },
    /// The core rejected a piece or map assembled by the builder (internal consistency error).
    #[error("{builder}: internal construction error: {reason}")]
    Core {
        /// Builder name.
        builder: &'static str,
        /// The core's message.
        reason: String,
    },
}

impl BuildError {
    pub(crate) fn invalid(
        builder: &'static str,
        param: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        BuildError::InvalidParam { builder, param: param.into(), reason: reason.into() }
    }
}

/// Reject NaN and infinities: MOOS-IvP would propagate them into every weight.
///
/// Deviation: MOOS-IvP accepts non-finite parameters silently and produces NaN pieces.
pub(crate) fn finite(builder: &'static str, param: &str, v: f64) -> Result<f64, BuildError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(BuildError::invalid(builder, param, format!("value {v} is not finite")))
    }
}

/// Most grid points a sampling ZAIC (PEAK, HDG) evaluates.
pub(crate) const MAX_SAMPLES: u32 = 50_000_000;

/// Refuse absurdly large sampled domains instead of aborting on allocation failure
/// (deviation: MOOS-IvP would try).
pub(crate) fn check_samples(builder: &'static str, axis: &Axis) -> Result<(), BuildError> {
    if axis.points > MAX_SAMPLES {
        return Err(BuildError::Domain {
            builder,
            reason: format!("{} points (at most {MAX_SAMPLES})", axis.points),
        });
    }
    Ok(())
}

/// The one variable a 1-D builder works on, with the numbers it needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub name: String,
    pub low: f64,
    pub high: f64,
    pub points: u32,
    pub delta: f64,
}

impl Axis {
    pub(crate) fn from_var(v: &DomainVar) -> Self {
        Axis {
            name: v.name().to_string(),
            low: v.low(),
            high: v.high(),
            points: v.points(),
            delta: v.delta(),
        }
    }

    /// Look `var` up in `domain` (MOOS-IvP `subDomain(domain, var)`).
    pub(crate) fn lookup(
        builder: &'static str,
        domain: &IvPDomain,
        var: &str,
    ) -> Result<Self, BuildError> {
        let ix = domain
            .index_of(var)
            .ok_or_else(|| BuildError::UnknownVariable { builder, var: var.to_string() })?;
        let v = domain
            .var(ix)
            .ok_or_else(|| BuildError::UnknownVariable { builder, var: var.to_string() })?;
        Ok(Axis::from_var(v))
    }

    /// Native value of index `i`, computed as the ZAICs do: `i * delta + low`.
    #[inline]
    pub(crate) fn val(&self, i: u32) -> f64 {
        (f64::from(i) * self.delta) + self.low
    }

    /// The one-variable domain of this axis.
    pub(crate) fn domain(&self, builder: &'static str) -> Result<IvPDomain, BuildError> {
        let mut d = IvPDomain::new();
        d.add_var(&self.name, self.low, self.high, self.points)
            .map_err(|e| BuildError::Domain { builder, reason: e.to_string() })?;
        Ok(d)
    }
}
