//! uSimMarineV22's `TurnSpeedMap`: speed → effective turn rate.

/// Linear map from speed to turn rate (MOOS-IvP `TurnSpeedMap`): `null_rate` at or below
/// `null_speed`, `full_rate` at or above `full_speed`, linear in between.
///
/// The setters reproduce the original's acceptance rules (they return `false` and leave the
/// map unchanged for rejected values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnSpeedMap {
    full_speed: f64,
    null_speed: f64,
    full_rate: f64,
    null_rate: f64,
}

impl Default for TurnSpeedMap {
    /// Defaults: full speed 1, null speed 0, full rate 100, null rate 0.
    fn default() -> Self {
        Self { full_speed: 1.0, null_speed: 0.0, full_rate: 100.0, null_rate: 0.0 }
    }
}

impl TurnSpeedMap {
    /// Sets the full speed (must be > 0); lowers the null speed to it if needed.
    pub fn set_full_speed(&mut self, v: f64) -> bool {
        if v <= 0.0 {
            return false;
        }
        self.full_speed = v;
        if self.null_speed > self.full_speed {
            self.null_speed = self.full_speed;
        }
        true
    }

    /// Sets the null speed (must be > 0, as in the original); raises the full speed if needed.
    pub fn set_null_speed(&mut self, v: f64) -> bool {
        if v <= 0.0 {
            return false;
        }
        self.null_speed = v;
        if self.full_speed < self.null_speed {
            self.full_speed = self.null_speed;
        }
        true
    }

    /// Sets the full rate (must be in (0, 100]); lowers the null rate if needed.
    ///
    /// Quirk kept: a rejected value (e.g. `turn_rate = 0`) leaves the previous full rate in
    /// place, so the simulator keeps turning at that rate.
    pub fn set_full_rate(&mut self, v: f64) -> bool {
        if v <= 0.0 || v > 100.0 {
            return false;
        }
        self.full_rate = v;
        if self.null_rate > self.full_rate {
            self.null_rate = self.full_rate;
        }
        true
    }

    /// Sets the null rate (must be in [0, 100]); raises the full rate if needed.
    pub fn set_null_rate(&mut self, v: f64) -> bool {
        if !(0.0..=100.0).contains(&v) {
            return false;
        }
        self.null_rate = v;
        if self.full_rate < self.null_rate {
            self.full_rate = self.null_rate;
        }
        true
    }

    /// Turn rate at speed `spd` (MOOS `getTurnRate`).
    pub fn turn_rate(&self, spd: f64) -> f64 {
        if self.full_speed < 0.0 || self.full_rate < 0.0 {
            return 0.0;
        }
        if spd <= self.null_speed {
            return self.null_rate;
        }
        if spd >= self.full_speed {
            return self.full_rate;
        }
        let speed_range = self.full_speed - self.null_speed;
        let rate_range = self.full_rate - self.null_rate;
        if speed_range <= 0.0 {
            return 0.0;
        }
        let pct = (spd - self.null_speed) / speed_range;
        (pct * rate_range) + self.null_rate
    }
}
