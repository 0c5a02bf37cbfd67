//! IvP-independent parts of BHV_OpRegionV24 (behaviors.md §7.1–7.3): the
//! core / save / halt polygons and the halt-polygon and save-polygon state
//! logic. The recovery objective (§7.4) is built from
//! [`crate::polygon::RangeCache`] by the behavior.

use crate::polygon::Polygon;

/// Corner arc step (degrees) of the save/halt buffers. The golden
/// `opregion_geometry_example.txt` (moos-ivp commit 1e5ef69) is reproduced
/// with 15°; a later public revision of BHV_OpRegionV24 uses 10°.
pub const BUFFER_DEG_DELTA: f64 = 15.0;

/// The op-region polygons: core, save (`save_dist`) and halt (`halt_dist`).
#[derive(Debug, Clone, PartialEq)]
pub struct OpRegionPolys {
    /// The core polygon (`core_poly`).
    pub core: Polygon,
    /// Save polygon; `None` when unused (`save_dist < 0` and no `save_poly`).
    pub save: Option<Polygon>,
    /// Halt polygon; `None` when unused. An unused halt polygon contains
    /// nothing, so the halt rule can never arm.
    pub halt: Option<Polygon>,
}

impl OpRegionPolys {
    /// Builds save/halt from the core: distance < 0 → unused, 0 → the core
    /// itself, > 0 → outward buffer with [`BUFFER_DEG_DELTA`] arcs
    /// (`updateRegionPolys`). Returns `None` if a distance is used but the
    /// core is not convex (the original then keeps its previous polygons).
    pub fn from_core(core: Polygon, save_dist: f64, halt_dist: f64) -> Option<Self> {
        if (save_dist >= 0.0 || halt_dist >= 0.0) && !core.is_convex() {
            return None;
        }
        let build = |d: f64| -> Option<Polygon> {
            if d < 0.0 {
                None
            } else if d == 0.0 {
                Some(core.clone())
            } else {
                core.buffered(d, BUFFER_DEG_DELTA)
            }
        };
        let save = build(save_dist);
        let halt = build(halt_dist);
        Some(OpRegionPolys { core, save, halt })
    }

    /// Is `(x, y)` inside the save polygon (false if unused).
    pub fn in_save(&self, x: f64, y: f64) -> bool {
        self.save.as_ref().is_some_and(|p| p.contains(x, y))
    }

    /// Is `(x, y)` inside the halt polygon (false if unused).
    pub fn in_halt(&self, x: f64, y: f64) -> bool {
        self.halt.as_ref().is_some_and(|p| p.contains(x, y))
    }
}

/// Halt-polygon timing rule (`haltPolyVerify`).
///
/// Quirk kept from the original: the entry/exit timestamps use 0 as
/// "unset", so a sample taken at exactly time 0 does not start a timer.
#[derive(Debug, Clone, PartialEq)]
pub struct HaltPolyMonitor {
    /// `trigger_entry_time` (s inside before the rule arms), default 1.
    pub trigger_entry_time: f64,
    /// `trigger_exit_time` (s outside tolerated), default 0.5.
    pub trigger_exit_time: f64,
    /// `trigger_on_poly_entry` (arm only after an entry), default true.
    pub trigger_on_poly_entry: bool,
    time_entered: f64,
    secs_in: f64,
    time_exited: f64,
    secs_out: f64,
    entry_made: bool,
}

impl Default for HaltPolyMonitor {
    fn default() -> Self {
        HaltPolyMonitor {
            trigger_entry_time: 1.0,
            trigger_exit_time: 0.5,
            trigger_on_poly_entry: true,
            time_entered: 0.0,
            secs_in: 0.0,
            time_exited: 0.0,
            secs_out: 0.0,
            entry_made: false,
        }
    }
}

impl HaltPolyMonitor {
    /// One check at time `now` with `contained` = ownship inside the halt
    /// polygon. Returns false on a breach (the behavior then posts its
    /// breach flags and `OpRegion HaltPoly Failure`, i.e. helm all-stop).
    pub fn verify(&mut self, contained: bool, now: f64) -> bool {
        if contained {
            if self.time_entered == 0.0 {
                self.time_entered = now;
            }
            self.secs_in = now - self.time_entered;
            if self.secs_in >= self.trigger_entry_time {
                self.entry_made = true;
            }
            self.time_exited = 0.0;
            self.secs_out = 0.0;
            return true;
        }
        if self.time_exited == 0.0 {
            self.time_exited = now;
        }
        self.secs_out = now - self.time_exited;
        self.time_entered = 0.0;
        self.secs_in = 0.0;
        if !self.trigger_on_poly_entry && self.secs_out < self.trigger_exit_time {
            return true;
        }
        if self.trigger_on_poly_entry && !self.entry_made {
            return true;
        }
        if self.trigger_on_poly_entry && self.entry_made && self.secs_out < self.trigger_exit_time {
            return true;
        }
        false
    }

    /// `reset = true`: forget entries and timers.
    pub fn reset(&mut self) {
        self.time_entered = 0.0;
        self.secs_in = 0.0;
        self.time_exited = 0.0;
        self.secs_out = 0.0;
        self.entry_made = false;
    }

    /// Seconds continuously inside (`SECS_IN_HALT_POLY`).
    pub fn secs_in(&self) -> f64 {
        self.secs_in
    }

    /// Seconds continuously outside (`SECS_OUT_HALT_POLY`).
    pub fn secs_out(&self) -> f64 {
        self.secs_out
    }

    /// The rule is armed (an official entry was made).
    pub fn entry_made(&self) -> bool {
        self.entry_made
    }
}

/// Save-polygon situation for one iteration (§7.3 steps 4–6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaveState {
    /// Inside the save polygon: no function; the turn commitment is cleared.
    Inside,
    /// Never been inside: no function.
    NeverEntered,
    /// First iteration outside after having been inside: post `save_flag`s
    /// (and `savex_flag`s) and build the recovery function.
    ExitedNow,
    /// Still outside after having been inside: post `savex_flag`s and
    /// build the recovery function.
    Outside,
}

impl SaveState {
    /// True if the recovery function is built this iteration.
    pub fn builds_function(&self) -> bool {
        matches!(self, SaveState::ExitedNow | SaveState::Outside)
    }
}

/// Tracks entries into / exits from the save polygon.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SavePolyTracker {
    entry_made: bool,
    outside: bool,
}

impl SavePolyTracker {
    /// Updates with `contained` = ownship inside the save polygon.
    pub fn update(&mut self, contained: bool) -> SaveState {
        if contained {
            self.entry_made = true;
            self.outside = false;
            return SaveState::Inside;
        }
        if !self.entry_made {
            return SaveState::NeverEntered;
        }
        if self.outside {
            SaveState::Outside
        } else {
            self.outside = true;
            SaveState::ExitedNow
        }
    }

    /// Forget the entry (`reset = true`).
    pub fn reset(&mut self) {
        self.entry_made = false;
        self.outside = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halt_monitor_arms_and_breaches() {
        let mut m = HaltPolyMonitor::default();
        assert!(m.verify(false, 1.0), "not armed yet");
        assert!(m.verify(true, 2.0));
        assert!(m.verify(true, 3.0) && m.entry_made());
        assert!(m.verify(false, 3.25));
        assert!(m.verify(false, 3.5));
        assert!(!m.verify(false, 3.75), "0.5 s outside");
        m.reset();
        assert!(m.verify(false, 4.0));
        let mut t = SavePolyTracker::default();
        assert_eq!(t.update(false), SaveState::NeverEntered);
        assert_eq!(t.update(true), SaveState::Inside);
        assert_eq!(t.update(false), SaveState::ExitedNow);
        assert_eq!(t.update(false), SaveState::Outside);
        assert!(SaveState::Outside.builds_function());
    }
}
