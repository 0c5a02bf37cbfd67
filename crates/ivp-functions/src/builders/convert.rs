//! Thin conversion from the builders' plain pieces to the core types.

use super::sampled::LinearPiece;
use super::{Axis, BuildError};
use crate::function::IvPFunction;
use crate::pbox::IvPBox;
use crate::pdmap::PdMap;

/// A 1-D linear IvP function over `axis` with the given pieces in array order (default pwt 10,
/// default gel box), as every ZAIC's `extractIvPFunction()` produces.
pub(crate) fn function_1d(
    builder: &'static str,
    axis: &Axis,
    pieces: &[LinearPiece],
) -> Result<IvPFunction, BuildError> {
    let domain = axis.domain(builder)?;
    let mut boxes = Vec::with_capacity(pieces.len());
    for p in pieces {
        let b = IvPBox::linear(&[(p.lo, p.hi)], &[p.slope], p.intercept)
            .map_err(|e| BuildError::Core { builder, reason: e.to_string() })?;
        boxes.push(b);
    }
    let map = PdMap::new(domain, boxes)
        .map_err(|e| BuildError::Core { builder, reason: e.to_string() })?;
    Ok(IvPFunction::new(map))
}
