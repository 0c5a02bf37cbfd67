//! One uSimMarineV22 app iteration (mail, embedded PID, propagation, NAV_* cadence), sans IO.

use super::{NavOutput, SimConfig, VehicleSim};
use crate::pid::{PidConfig, PidEngine, PidOutput};

/// Mail delivered to the simulator since its previous iteration (latest value per variable).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimMail {
    /// DESIRED_HEADING (embedded PID only).
    pub desired_heading: Option<f64>,
    /// DESIRED_SPEED (embedded PID only).
    pub desired_speed: Option<f64>,
    /// DESIRED_DEPTH (embedded PID only).
    pub desired_depth: Option<f64>,
    /// SPEED_FACTOR (embedded PID only).
    pub speed_factor: Option<f64>,
    /// MOOS_MANUAL_OVERRIDE (embedded PID only; no effect on the embedded outputs except
    /// that lifting it resets the PID's time stamps).
    pub manual_override: Option<bool>,
    /// DESIRED_THRUST (only without an embedded PID).
    pub desired_thrust: Option<f64>,
    /// DESIRED_RUDDER (only without an embedded PID).
    pub desired_rudder: Option<f64>,
    /// OBSTACLE_HIT: freezes the vehicle (posts speed 0).
    pub obstacle_hit: Option<bool>,
}

/// Result of one iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimIteration {
    /// The actuator values the embedded PID produced (zeros without a PID).
    pub pid: PidOutput,
    /// NAV_* to post: `Some` on every second iteration (iteration number even).
    pub nav: Option<NavOutput>,
}

/// uSimMarineV22 with an optional embedded PID (the mission's SIM configuration).
#[derive(Debug, Clone)]
pub struct SimApp {
    sim: VehicleSim,
    pid: Option<PidEngine>,
    iteration: u64,
    obstacle_hit: bool,
}

impl SimApp {
    /// Builds the app; `pid = Some(..)` embeds the PID (any yaw key present in the config).
    /// The model clock starts at `start_time`.
    pub fn new(sim: SimConfig, pid: Option<PidConfig>, start_time: f64) -> Self {
        let mut sim = VehicleSim::new(sim);
        sim.reset_time(start_time);
        Self { sim, pid: pid.map(PidEngine::new), iteration: 0, obstacle_hit: false }
    }

    /// The mission's simulator: [`SimConfig::mission`] + [`PidConfig::mission_sim`].
    pub fn mission(start: super::StartPose, start_time: f64) -> Self {
        Self::new(SimConfig::mission(start), Some(PidConfig::mission_sim()), start_time)
    }

    /// The vehicle model.
    pub fn vehicle(&self) -> &VehicleSim {
        &self.sim
    }

    /// Mutable access to the vehicle model (resets, drift).
    pub fn vehicle_mut(&mut self) -> &mut VehicleSim {
        &mut self.sim
    }

    /// The embedded PID, if any.
    pub fn pid(&self) -> Option<&PidEngine> {
        self.pid.as_ref()
    }

    /// Number of iterations run.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// One app iteration at MOOS time `now` (sim.md §2.5): mail (desired values stamped with
    /// the PID's previous clock), PID with the model's heading/speed, actuators applied,
    /// model propagated to `now`, NAV_* every second iteration.
    pub fn iterate(&mut self, now: f64, mail: &SimMail) -> SimIteration {
        if let Some(pid) = self.pid.as_mut() {
            if let Some(v) = mail.manual_override {
                pid.set_override(v);
            }
            if let Some(v) = mail.speed_factor {
                pid.set_speed_factor(v);
            }
            if let Some(v) = mail.desired_heading {
                pid.set_desired_heading(v);
            }
            if let Some(v) = mail.desired_speed {
                pid.set_desired_speed(v);
            }
            if let Some(v) = mail.desired_depth {
                pid.set_desired_depth(v);
            }
        } else {
            if let Some(v) = mail.desired_thrust {
                self.sim.set_thrust(v);
            }
            if let Some(v) = mail.desired_rudder {
                self.sim.set_rudder(v, now);
            }
        }
        if let Some(v) = mail.obstacle_hit {
            self.obstacle_hit = v;
        }
        self.iteration += 1;
        let nav_due = self.iteration % 2 == 0;
        if self.obstacle_hit {
            let nav = nav_due.then(|| NavOutput { speed: 0.0, ..self.sim.nav() });
            return SimIteration { pid: PidOutput::default(), nav };
        }
        let mut out = PidOutput::default();
        if let Some(pid) = self.pid.as_mut() {
            let st = *self.sim.state();
            pid.set_current_heading(st.heading);
            pid.set_current_speed(st.speed);
            if pid.config().depth_control {
                pid.set_current_depth(st.depth);
                pid.set_current_pitch(st.pitch);
            }
            pid.update_time(now);
            out = pid.compute();
            self.sim.set_rudder(out.rudder, now);
            self.sim.set_thrust(out.thrust);
            self.sim.set_elevator(out.elevator);
        }
        self.sim.propagate(now);
        SimIteration { pid: out, nav: nav_due.then(|| self.sim.nav()) }
    }
}
