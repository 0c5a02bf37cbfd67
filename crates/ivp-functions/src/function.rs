//! [`IvPFunction`]: a piece map with a priority weight and a context string (ivp.md §4.3).

use crate::domain::IvPDomain;
use crate::pdmap::{PdMap, PdMapError};

/// Default priority weight of a bare IvP function (MOOS-IvP `IvPFunction`).
pub const DEFAULT_PWT: f64 = 10.0;

/// An objective function: pieces, priority weight `pwt` (default 10) and a free-form context
/// (the helm sets `"<iteration>:<behavior name>"`).
#[derive(Debug, Clone, PartialEq)]
pub struct IvPFunction {
    pdmap: PdMap,
    pwt: f64,
    context: String,
}

impl IvPFunction {
    /// Wrap a piece map with the default pwt and an empty context.
    pub fn new(pdmap: PdMap) -> Self {
        Self { pdmap, pwt: DEFAULT_PWT, context: String::new() }
    }

    /// The piece map.
    #[inline]
    pub fn pdmap(&self) -> &PdMap {
        &self.pdmap
    }

    /// Mutable piece map.
    #[inline]
    pub fn pdmap_mut(&mut self) -> &mut PdMap {
        &mut self.pdmap
    }

    /// Consume into the piece map.
    pub fn into_pdmap(self) -> PdMap {
        self.pdmap
    }

    /// The function's domain.
    #[inline]
    pub fn domain(&self) -> &IvPDomain {
        self.pdmap.domain()
    }

    /// Priority weight.
    #[inline]
    pub fn pwt(&self) -> f64 {
        self.pwt
    }

    /// Set the priority weight; a negative (or NaN) value is ignored, as in MOOS-IvP.
    pub fn set_pwt(&mut self, pwt: f64) {
        if pwt >= 0.0 {
            self.pwt = pwt;
        }
    }

    /// Builder-style [`set_pwt`](Self::set_pwt).
    pub fn with_pwt(mut self, pwt: f64) -> Self {
        self.set_pwt(pwt);
        self
    }

    /// Context string.
    #[inline]
    pub fn context(&self) -> &str {
        &self.context
    }

    /// Set the context string.
    pub fn set_context(&mut self, ctx: impl Into<String>) {
        self.context = ctx.into();
    }

    /// Point evaluation of the (unweighted) function at integer grid point `p` (0 if uncovered
    /// or doubly covered). Does not allocate.
    #[inline]
    pub fn eval(&self, p: &[i32]) -> f64 {
        self.pdmap.eval(p)
    }

    /// Like [`eval`](Self::eval) but None when not covered by exactly one piece.
    #[inline]
    pub fn eval_covered(&self, p: &[i32]) -> Option<f64> {
        self.pdmap.eval_covered(p)
    }

    /// Normalize the pieces (see [`PdMap::normalize`]).
    pub fn normalize(&mut self, base: f64, range: f64) {
        self.pdmap.normalize(base, range);
    }

    /// Embed into a larger domain (no-op if equal), keeping pwt and context.
    pub fn embed(&self, target: &IvPDomain) -> Result<IvPFunction, PdMapError> {
        Ok(IvPFunction {
            pdmap: self.pdmap.embed(target)?,
            pwt: self.pwt,
            context: self.context.clone(),
        })
    }

    /// True if every weight is finite (MOOS-IvP `freeOfNan`).
    pub fn is_finite(&self) -> bool {
        self.pdmap.is_finite()
    }
}
