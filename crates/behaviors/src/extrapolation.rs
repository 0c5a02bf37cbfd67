//! Contact position extrapolation (behaviors.md §3.3): MOOS-IvP's
//! `LinearExtrapolator` (exact) and the helm ledger's use of it.
//!
//! The types here take plain fields (x, y, heading, speed, time) so that they
//! do not depend on the node-record module.

use crate::geom::{project_point, rel_ang};
use thiserror::Error;

/// Why an extrapolation could not be done (the original's failure reasons).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExtrapolationError {
    /// No position was ever set.
    #[error("unknown contact position")]
    UnknownPosition,
    /// The decay window ends before it begins.
    #[error("invalid decay range")]
    InvalidDecay,
    /// The query time lies more than 0.1 s before the report time.
    #[error("negative delta time, possible clock skew, delta_time={0:.5}")]
    NegativeDeltaTime(f64),
}

/// Rejected decay configuration (`setDecay` returning false).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid decay {beg},{end}: values must be >= 0 with begin <= end (or both -1 = off)")]
pub struct InvalidDecay {
    /// Requested decay begin (s).
    pub beg: f64,
    /// Requested decay end (s).
    pub end: f64,
}

/// Linear dead-reckoning with an optional speed decay (`LinearExtrapolator`).
///
/// Within `Δt ≤ decay_beg` the contact moves at its speed; between begin
/// and end the speed decays linearly to zero; after the end the position is
/// frozen. Decay `(-1, -1)` (the default) means no decay.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearExtrapolator {
    decay_beg: f64,
    decay_end: f64,
    x: f64,
    y: f64,
    spd: f64,
    hdg: f64,
    timestamp: f64,
    position_set: bool,
    decay_maxed: bool,
}

impl Default for LinearExtrapolator {
    fn default() -> Self {
        Self::new()
    }
}

impl LinearExtrapolator {
    /// New extrapolator without position and with decay off.
    pub fn new() -> Self {
        LinearExtrapolator {
            decay_beg: -1.0,
            decay_end: -1.0,
            x: 0.0,
            y: 0.0,
            spd: 0.0,
            hdg: 0.0,
            timestamp: 0.0,
            position_set: false,
            decay_maxed: false,
        }
    }

    /// Sets the decay window in seconds (`setDecay`): both -1 turns decay
    /// off; otherwise both must be ≥ 0 and `beg ≤ end`. On error the
    /// previous setting is kept.
    pub fn set_decay(&mut self, beg: f64, end: f64) -> Result<(), InvalidDecay> {
        if beg == -1.0 && end == -1.0 {
            self.decay_beg = beg;
            self.decay_end = end;
            Ok(())
        } else if beg < 0.0 || end < 0.0 || beg > end || beg.is_nan() || end.is_nan() {
            Err(InvalidDecay { beg, end })
        } else {
            self.decay_beg = beg;
            self.decay_end = end;
            Ok(())
        }
    }

    /// Sets the reported position, speed (m/s), heading (deg) and report time (s).
    pub fn set_position(&mut self, x: f64, y: f64, spd: f64, hdg: f64, time: f64) {
        self.x = x;
        self.y = y;
        self.spd = spd;
        self.hdg = hdg;
        self.timestamp = time;
        self.position_set = true;
    }

    /// True if the last successful query was beyond the decay end.
    pub fn decay_maxed(&self) -> bool {
        self.decay_maxed
    }

    /// Distance travelled after `dt` seconds under the decay policy.
    fn distance(&mut self, dt: f64) -> f64 {
        if self.decay_beg < 0.0 && self.decay_end < 0.0 {
            return self.spd * dt;
        }
        if dt <= self.decay_beg {
            return self.spd * dt;
        }
        let mut d = self.spd * self.decay_beg;
        let range = self.decay_end - self.decay_beg;
        if dt <= self.decay_end {
            let rate = self.spd / (self.decay_end - self.decay_beg);
            let decay_time = dt - self.decay_beg;
            let curr = self.spd - rate * decay_time;
            let avg = (self.spd + curr) / 2.0;
            d += avg * decay_time;
        } else {
            self.decay_maxed = true;
            d += (self.spd / 2.0) * range;
        }
        d
    }

    /// Extrapolated position at time `now` (`getPosition`).
    ///
    /// Errors as the original: no position, invalid decay, or `now` more than
    /// 0.1 s before the report. A `Δt` in `(-0.1, 0)` extrapolates (slightly)
    /// backwards, as in MOOS-IvP.
    pub fn position(&mut self, now: f64) -> Result<(f64, f64), ExtrapolationError> {
        if !self.position_set {
            return Err(ExtrapolationError::UnknownPosition);
        }
        if (self.decay_beg >= 0.0 || self.decay_end >= 0.0) && self.decay_end < self.decay_beg {
            return Err(ExtrapolationError::InvalidDecay);
        }
        let dt = now - self.timestamp;
        if dt < -0.1 {
            return Err(ExtrapolationError::NegativeDeltaTime(dt));
        }
        if dt == 0.0 {
            return Ok((self.x, self.y));
        }
        self.decay_maxed = false;
        let d = self.distance(dt);
        Ok(project_point(self.hdg, d, self.x, self.y))
    }
}

/// One reported contact fix with plain fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFix {
    /// x (m, east).
    pub x: f64,
    /// y (m, north).
    pub y: f64,
    /// Reported heading (deg).
    pub heading: f64,
    /// Reported speed (m/s).
    pub speed: f64,
    /// Report time (MOOS time, s).
    pub time: f64,
}

/// How the helm ledger extrapolates contacts (behaviors.md §3.3 defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LedgerExtrapolation {
    /// Extrapolate only if the report is at least this old (s). Default 0.1.
    pub min_age: f64,
    /// Decay begin (s). Default 15.
    pub decay_beg: f64,
    /// Decay end (s). Default 30.
    pub decay_end: f64,
    /// Extrapolate along course-over-ground (`cog` mode, default true)
    /// instead of the reported heading.
    pub use_cog: bool,
}

impl Default for LedgerExtrapolation {
    fn default() -> Self {
        LedgerExtrapolation { min_age: 0.1, decay_beg: 15.0, decay_end: 30.0, use_cog: true }
    }
}

/// Course over ground between two consecutive reported positions:
/// `relAng(prev → cur)`. Identical positions give 0 (north), a quirk of the original.
pub fn course_over_ground(prev_x: f64, prev_y: f64, x: f64, y: f64) -> f64 {
    rel_ang(prev_x, prev_y, x, y)
}

/// Ledger-style extrapolated position of `fix` at `now`.
///
/// `cog` is the course over ground of the contact (see
/// [`course_over_ground`]; pass `None` for the first report, which uses its
/// heading). Reports younger than `cfg.min_age` and failed extrapolations
/// return the reported position (the original keeps the reported record and
/// logs the failure).
pub fn extrapolate_fix(
    fix: &ContactFix,
    cog: Option<f64>,
    now: f64,
    cfg: &LedgerExtrapolation,
) -> (f64, f64) {
    if now - fix.time < cfg.min_age {
        return (fix.x, fix.y);
    }
    let dir = match (cfg.use_cog, cog) {
        (true, Some(c)) => c,
        _ => fix.heading,
    };
    let mut ex = LinearExtrapolator::new();
    if let Err(e) = ex.set_decay(cfg.decay_beg, cfg.decay_end) {
        tracing::warn!("ledger extrapolation: {e}; using no decay");
    }
    ex.set_position(fix.x, fix.y, fix.speed, dir, fix.time);
    match ex.position(now) {
        Ok(p) => p,
        Err(e) => {
            tracing::warn!("Extrap Fail: {e}");
            (fix.x, fix.y)
        }
    }
}
