//! Waypoint arrival logic of MOOS-IvP's `lib_bhvutil/WaypointEngine`
//! (behaviors.md §8.2, exact), used by BHV_Waypoint (and BHV_Loiter).

use crate::geom::{angle_from_three_points, dist_point_to_point};

/// Result of one [`WaypointEngine::set_next_waypoint`] call (the original's
/// return strings are available through [`WaypointStatus::as_str`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaypointStatus {
    /// No points.
    EmptySeglist,
    /// The traversal is complete (now or earlier).
    Completed,
    /// The last point was reached and a new cycle begins at index 0.
    Cycled,
    /// The current point was reached; the index advanced.
    Advanced,
    /// Still heading for the current point.
    InTransit,
}

impl WaypointStatus {
    /// The string the original returns (`"empty_seglist"`, `"completed"`,
    /// `"cycled"`, `"advanced"`, `"in-transit"`).
    pub fn as_str(&self) -> &'static str {
        match self {
            WaypointStatus::EmptySeglist => "empty_seglist",
            WaypointStatus::Completed => "completed",
            WaypointStatus::Cycled => "cycled",
            WaypointStatus::Advanced => "advanced",
            WaypointStatus::InTransit => "in-transit",
        }
    }
}

/// The waypoint engine: a list of points, capture/slip radii, repeat
/// policy and the traversal state.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointEngine {
    points_raw: Vec<(f64, f64)>,
    points: Vec<(f64, f64)>,
    reverse: bool,
    perpetual: bool,
    capture_line: bool,
    capture_radius: f64,
    slip_radius: f64,
    repeats_endless: bool,
    repeats_allowed: u32,
    prevpt: Option<(f64, f64)>,

    curr_ix: usize,
    prev_ix: Option<usize>,
    complete: bool,
    current_cpa: Option<f64>,
    capture_hits: u32,
    nonmono_hits: u32,
    cycle_count: u32,
    repeats_sofar: u32,
}

impl Default for WaypointEngine {
    fn default() -> Self {
        Self::new()
    }
}

impl WaypointEngine {
    /// A new engine with the original defaults: capture radius 3, slip
    /// radius 15, no repeats, no points (complete until points are set).
    pub fn new() -> Self {
        WaypointEngine {
            points_raw: Vec::new(),
            points: Vec::new(),
            reverse: false,
            perpetual: false,
            capture_line: false,
            capture_radius: 3.0,
            slip_radius: 15.0,
            repeats_endless: false,
            repeats_allowed: 0,
            prevpt: None,
            curr_ix: 0,
            prev_ix: None,
            complete: true,
            current_cpa: None,
            capture_hits: 0,
            nonmono_hits: 0,
            cycle_count: 0,
            repeats_sofar: 0,
        }
    }

    /// Sets the points (`setSegList`): index 0, not complete, CPA and cycle
    /// count reset; reversed if `reverse` is set.
    pub fn set_points(&mut self, points: &[(f64, f64)]) {
        self.curr_ix = 0;
        self.complete = false;
        self.current_cpa = None;
        self.cycle_count = 0;
        self.prev_ix = None;
        self.points_raw = points.to_vec();
        self.points = points.to_vec();
        if self.reverse {
            self.points.reverse();
        }
    }

    /// Reverse traversal order (`setReverse`); a change restarts at index 0.
    pub fn set_reverse(&mut self, reverse: bool) {
        if self.reverse == reverse {
            return;
        }
        self.reverse = reverse;
        self.points = self.points_raw.clone();
        if reverse {
            self.points.reverse();
        }
        self.curr_ix = 0;
        self.prev_ix = None;
        self.complete = false;
    }

    /// Capture radius (m); negative values are ignored as in the original.
    pub fn set_capture_radius(&mut self, r: f64) {
        if r >= 0.0 {
            self.capture_radius = r;
        }
    }

    /// Slip (non-monotonic) radius (m); negative values are ignored.
    pub fn set_slip_radius(&mut self, r: f64) {
        if r >= 0.0 {
            self.slip_radius = r;
        }
    }

    /// Capture-line mode (also advance once the angle prevpt–wpt–ownship ≥ 90°).
    pub fn set_capture_line(&mut self, on: bool) {
        self.capture_line = on;
    }

    /// Externally set previous point for capture-line mode (invalidated on
    /// the next normal advance).
    pub fn set_prev_point(&mut self, p: Option<(f64, f64)>) {
        self.prevpt = p;
    }

    /// `repeat = n`: number of extra cycles; `n > 0` makes the traversal perpetual.
    pub fn set_repeats(&mut self, n: u32) {
        self.repeats_allowed = n;
        self.perpetual = n > 0;
    }

    /// `repeat = forever`: perpetual with endless repeats.
    pub fn set_repeats_endless(&mut self, endless: bool) {
        self.repeats_endless = endless;
        if endless {
            self.perpetual = true;
        }
    }

    /// Sets perpetual mode directly (BHV_Waypoint's `perpetual`).
    pub fn set_perpetual(&mut self, perpetual: bool) {
        self.perpetual = perpetual;
    }

    /// Jumps to index `ix` (ignored if out of range); the CPA restarts.
    pub fn set_curr_index(&mut self, ix: usize) {
        if ix >= self.points.len() {
            return;
        }
        self.curr_ix = ix;
        self.current_cpa = None;
    }

    /// Restart the traversal (`resetForNewTraversal`).
    pub fn reset_for_new_traversal(&mut self) {
        self.repeats_sofar = 0;
        self.current_cpa = None;
        self.curr_ix = 0;
        self.prev_ix = None;
        self.complete = false;
    }

    /// Points in traversal order.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// Current index.
    pub fn curr_index(&self) -> usize {
        self.curr_ix
    }

    /// Index of the previous point (`None` at the start of a traversal).
    pub fn prev_index(&self) -> Option<usize> {
        self.prev_ix
    }

    /// Current point, if any.
    pub fn curr_point(&self) -> Option<(f64, f64)> {
        self.points.get(self.curr_ix).copied()
    }

    /// Traversal complete.
    pub fn is_complete(&self) -> bool {
        self.complete
    }

    /// Closest distance to the current point since it became current.
    pub fn current_cpa(&self) -> Option<f64> {
        self.current_cpa
    }

    /// Arrivals by capture radius.
    pub fn capture_hits(&self) -> u32 {
        self.capture_hits
    }

    /// Arrivals by the slip (non-monotonic) rule.
    pub fn nonmono_hits(&self) -> u32 {
        self.nonmono_hits
    }

    /// Completed cycles.
    pub fn cycle_count(&self) -> u32 {
        self.cycle_count
    }

    /// Repeats done so far.
    pub fn repeats_sofar(&self) -> u32 {
        self.repeats_sofar
    }

    /// Remaining repeats (`resetsRemaining`).
    pub fn resets_remaining(&self) -> u32 {
        self.repeats_allowed.saturating_sub(self.repeats_sofar)
    }

    /// Distance from `(x, y)` to the current point (−1 without points).
    pub fn dist_to_next(&self, x: f64, y: f64) -> f64 {
        match self.curr_point() {
            Some((px, py)) => dist_point_to_point(x, y, px, py),
            None => -1.0,
        }
    }

    /// Distance to the previous point: the external prevpt if set, else
    /// the previous index's point, else −1 (`distToPrevWpt`).
    pub fn dist_to_prev(&self, x: f64, y: f64) -> f64 {
        if let Some((px, py)) = self.prevpt {
            return dist_point_to_point(x, y, px, py);
        }
        match self.prev_ix.and_then(|i| self.points.get(i)) {
            Some(&(px, py)) => dist_point_to_point(x, y, px, py),
            None => -1.0,
        }
    }

    /// Advances the traversal for ownship at `(x, y)` (`setNextWaypoint`).
    ///
    /// `d = |P − wpt|`; the closest distance so far is updated; the point is
    /// reached if `d < capture_radius`, or if `slip_radius > capture_radius`,
    /// `d > cpa_so_far` and `cpa_so_far ≤ slip_radius`.
    pub fn set_next_waypoint(&mut self, x: f64, y: f64) -> WaypointStatus {
        let n = self.points.len();
        if n == 0 {
            return WaypointStatus::EmptySeglist;
        }
        if self.complete {
            return WaypointStatus::Completed;
        }
        let (pt_x, pt_y) = self.points[self.curr_ix];
        let dist = (x - pt_x).hypot(y - pt_y);
        let cpa = match self.current_cpa {
            Some(c) if dist >= c => c,
            _ => dist,
        };
        self.current_cpa = Some(cpa);

        let mut advance = false;
        if dist < self.capture_radius {
            advance = true;
            self.capture_hits += 1;
        } else if self.slip_radius > self.capture_radius && dist > cpa && cpa <= self.slip_radius {
            advance = true;
            self.nonmono_hits += 1;
        }

        if self.capture_line {
            if let Some((ppx, ppy)) = self.prevpt {
                let angle = angle_from_three_points(pt_x, pt_y, ppx, ppy, x, y);
                if angle >= 90.0 {
                    advance = true;
                }
            }
        }

        if !advance {
            return WaypointStatus::InTransit;
        }
        self.curr_ix += 1;
        if self.curr_ix >= n {
            self.cycle_count += 1;
            self.curr_ix = 0;
            self.current_cpa = None;
            if self.perpetual {
                self.repeats_sofar += 1;
                if !self.repeats_endless && self.repeats_sofar > self.repeats_allowed {
                    self.complete = true;
                }
            } else {
                self.complete = true;
            }
            return if self.complete { WaypointStatus::Completed } else { WaypointStatus::Cycled };
        }
        self.prev_ix = Some(self.curr_ix - 1);
        self.prevpt = None;
        let (nx, ny) = self.points[self.curr_ix];
        self.current_cpa = Some((x - nx).hypot(y - ny));
        WaypointStatus::Advanced
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capture_slip_and_completion() {
        let mut e = WaypointEngine::new();
        assert_eq!(e.set_next_waypoint(0.0, 0.0), WaypointStatus::EmptySeglist);
        e.set_points(&[(0.0, 10.0), (0.0, 20.0)]);
        assert_eq!(e.set_next_waypoint(0.0, 0.0), WaypointStatus::InTransit);
        assert_eq!(e.set_next_waypoint(0.0, 7.5), WaypointStatus::Advanced);
        assert_eq!(e.curr_index(), 1);
        // slip: get within 15 (cpa 4 at x=4) then move away
        assert_eq!(e.set_next_waypoint(4.0, 20.0), WaypointStatus::InTransit);
        assert_eq!(e.set_next_waypoint(4.5, 20.0), WaypointStatus::Completed);
        assert!(e.is_complete());
        assert_eq!(e.nonmono_hits(), 1);
        assert_eq!(e.capture_hits(), 1);
        assert_eq!(e.set_next_waypoint(0.0, 20.0), WaypointStatus::Completed);
    }

    #[test]
    fn repeats_cycle_then_complete() {
        let mut e = WaypointEngine::new();
        e.set_points(&[(0.0, 0.0)]);
        e.set_repeats(1);
        assert_eq!(e.set_next_waypoint(0.0, 0.0), WaypointStatus::Cycled);
        assert_eq!(e.set_next_waypoint(0.0, 0.0), WaypointStatus::Completed);
        assert_eq!(e.cycle_count(), 2);
        assert_eq!(WaypointStatus::InTransit.as_str(), "in-transit");
    }
}
