//! Mission termination conditions (mmocic.md §8.5): all registered swimmers rescued
//! (uFldRescueMgr finishes), all (or any) vehicles out of bounds (pMissionMonitor), or the
//! time limit (uMayFinish `max_db_uptime`).

use crate::swim_file::Polygon;

/// pMissionMonitor's `termination_condition`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundsCondition {
    /// Every vehicle outside the buffered region (mission value).
    AllOutOfBounds,
    /// At least one vehicle outside.
    AnyOutOfBounds,
}

/// Why a mission ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TerminationCause {
    /// The rescue manager finished (all known swimmers rescued).
    AllRescued,
    /// The bounds condition held.
    OutOfBounds,
    /// The time limit passed.
    TimeLimit,
}

/// pMissionMonitor's out-of-bounds test (sans IO).
///
/// Approximation (documented deviation): the original buffers the polygon outward with 15°
/// arcs at the corners; we test the exact Minkowski offset (distance ≤ offset), which differs
/// only near corners by at most offset·(1 − cos 7.5°) ≈ 0.09 m for the 10 m offset.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionMonitor {
    region: Polygon,
    offset: f64,
    condition: BoundsCondition,
}

impl MissionMonitor {
    /// Monitor for `region` buffered by `offset` (mission: 10 m, all_out_of_bounds).
    pub fn new(region: Polygon, offset: f64, condition: BoundsCondition) -> Self {
        Self { region, offset, condition }
    }

    /// True if `(x, y)` is outside the buffered region.
    pub fn out_of_bounds(&self, x: f64, y: f64) -> bool {
        !self.region.contains_buffered(x, y, self.offset)
    }

    /// Evaluates the condition over the current vehicle positions (false with no vehicles).
    pub fn evaluate<I: IntoIterator<Item = (f64, f64)>>(&self, positions: I) -> bool {
        let mut n = 0;
        let mut out = 0;
        for (x, y) in positions {
            n += 1;
            if self.out_of_bounds(x, y) {
                out += 1;
            }
        }
        match self.condition {
            BoundsCondition::AllOutOfBounds => n > 0 && out == n,
            BoundsCondition::AnyOutOfBounds => out > 0,
        }
    }
}

/// Combines the three end conditions in their order of precedence at one instant.
pub fn termination(
    rescue_finished: bool,
    out_of_bounds: bool,
    elapsed: f64,
    time_limit: f64,
) -> Option<TerminationCause> {
    if rescue_finished {
        Some(TerminationCause::AllRescued)
    } else if out_of_bounds {
        Some(TerminationCause::OutOfBounds)
    } else if time_limit > 0.0 && elapsed > time_limit {
        Some(TerminationCause::TimeLimit)
    } else {
        None
    }
}
