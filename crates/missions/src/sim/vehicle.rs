//! The uSimMarineV22 vehicle model (`USM_Model` + `SimEngine`), sans IO.

use behaviors::geom::{angle180, angle360, deg_to_rad, rel_ang};

use super::{ThrustMap, TurnSpeedMap};

/// Start pose of a simulated vehicle (`start_pos = x=,y=,heading=,speed=,depth=`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StartPose {
    /// East (m).
    pub x: f64,
    /// North (m).
    pub y: f64,
    /// Heading (deg, compass).
    pub heading: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Depth (m, ≥ 0).
    pub depth: f64,
}

/// Configuration of the vehicle model (uSimMarineV22 parameters; `Default` = MOOS defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Initial pose.
    pub start: StartPose,
    /// `turn_rate` (clipped to [0, 100]); default 70.
    pub turn_rate: f64,
    /// `turn_spd_loss` in [0, 1]: speed lost at full rudder; default 0.85.
    pub turn_spd_loss: f64,
    /// `max_acceleration` (m/s², 0 = unlimited); default 0.
    pub max_acceleration: f64,
    /// `max_deceleration` (m/s², 0 = unlimited); default 0.5.
    pub max_deceleration: f64,
    /// Thrust map (default: thrust factor 20).
    pub thrust_map: ThrustMap,
    /// `max_speed`: caps only the posted NAV_SPEED; default 5.
    pub max_speed: f64,
    /// `max_rudder_degs_per_sec` (0 = no slew-rate limit); default 0.
    pub max_rudder_degs_per_sec: f64,
    /// The user's turn-speed map (`turn_spd_map_*`); full speed/rate are overridden each step.
    pub turn_speed_map: TurnSpeedMap,
    /// `rotate_speed` (deg/s added to the heading); default 0.
    pub rotate_speed: f64,
    /// `drift_x` (m/s); default 0.
    pub drift_x: f64,
    /// `drift_y` (m/s); default 0.
    pub drift_y: f64,
    /// `buoyancy_rate` (m/s); default 0.025.
    pub buoyancy_rate: f64,
    /// `max_depth_rate` (m/s); default 0.5.
    pub max_depth_rate: f64,
    /// `max_depth_rate_speed` (m/s); default 2.0.
    pub max_depth_rate_speed: f64,
    /// `default_water_depth` (m, 0 = unknown: no altitude); default 0.
    pub water_depth: f64,
    /// `thrust_mode_reverse`; default false.
    pub thrust_mode_reverse: bool,
    /// `thrust_mode_diff` (differential thrust); default false.
    pub thrust_mode_differential: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            start: StartPose::default(),
            turn_rate: 70.0,
            turn_spd_loss: 0.85,
            max_acceleration: 0.0,
            max_deceleration: 0.5,
            thrust_map: ThrustMap::default(),
            max_speed: 5.0,
            max_rudder_degs_per_sec: 0.0,
            turn_speed_map: TurnSpeedMap::default(),
            rotate_speed: 0.0,
            drift_x: 0.0,
            drift_y: 0.0,
            buoyancy_rate: 0.025,
            max_depth_rate: 0.5,
            max_depth_rate_speed: 2.0,
            water_depth: 0.0,
            thrust_mode_reverse: false,
            thrust_mode_differential: false,
        }
    }
}

impl SimConfig {
    /// The alpha_learn mission's simulator (`plugs.moos`): turn_rate 99, turn_spd_loss 0.5,
    /// everything else default; start pose as given.
    pub fn mission(start: StartPose) -> Self {
        Self { start, turn_rate: 99.0, turn_spd_loss: 0.5, ..Self::default() }
    }

    /// Applies the original's setter clipping: turn_rate to [0, 100]; turn_spd_loss outside
    /// [0, 1] reverts to the default 0.85; negative accel/decel limits become 0 (off); a
    /// negative start depth becomes 0.
    fn sanitized(mut self) -> Self {
        self.turn_rate = self.turn_rate.clamp(0.0, 100.0);
        if !(0.0..=1.0).contains(&self.turn_spd_loss) {
            self.turn_spd_loss = 0.85;
        }
        if self.max_acceleration < 0.0 {
            self.max_acceleration = 0.0;
        }
        if self.max_deceleration < 0.0 {
            self.max_deceleration = 0.0;
        }
        if self.start.depth < 0.0 {
            self.start.depth = 0.0;
        }
        if self.max_rudder_degs_per_sec < 0.0 {
            self.max_rudder_degs_per_sec = 0.0;
        }
        self
    }
}

/// The simulated vehicle state (the model's node record).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleState {
    /// East (m).
    pub x: f64,
    /// North (m).
    pub y: f64,
    /// Heading (deg, [0, 360)).
    pub heading: f64,
    /// Speed (m/s): after a step this is the averaged speed (see [`VehicleSim::propagate`]).
    pub speed: f64,
    /// Depth (m).
    pub depth: f64,
    /// Pitch (rad).
    pub pitch: f64,
    /// Yaw (rad) = −radians(angle180(heading)).
    pub yaw: f64,
    /// Speed over ground (m/s).
    pub speed_og: f64,
    /// Heading over ground (deg): relAng(old → new position), 0 when not moved.
    pub heading_og: f64,
    /// Altitude (m), only when the water depth is known.
    pub altitude: Option<f64>,
    /// Model time (MOOS s).
    pub time: f64,
}

/// Actuator command for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Actuation {
    /// Thrust (%), normally [−100, 100].
    pub thrust: f64,
    /// Rudder (%), [−100, 100]; positive = starboard.
    pub rudder: f64,
    /// Elevator (deg); only matters with depth.
    pub elevator: f64,
}

/// The NAV_* values the simulator would post from a state (uSimMarineV22
/// `postNodeRecordUpdate`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavOutput {
    /// NAV_X.
    pub x: f64,
    /// NAV_Y.
    pub y: f64,
    /// NAV_HEADING (unrounded).
    pub heading: f64,
    /// NAV_SPEED: snapped to 0.01 and capped at `max_speed`.
    pub speed: f64,
    /// NAV_DEPTH.
    pub depth: f64,
    /// NAV_HEADING_OVER_GROUND (angle360).
    pub heading_og: f64,
    /// NAV_SPEED_OVER_GROUND.
    pub speed_og: f64,
    /// NAV_ALTITUDE (only when the water depth is known).
    pub altitude: Option<f64>,
    /// NAV_YAW (posted by the original only with depth control).
    pub yaw: f64,
    /// NAV_PITCH (posted by the original only with depth control).
    pub pitch: f64,
}

/// MOOS `snapToStep`: rounds half away from zero to a multiple of `step` (via an integer cast).
pub fn snap_to_step(value: f64, step: f64) -> f64 {
    if step <= 0.0 {
        return value;
    }
    let v = value / step;
    let i = if v < 0.0 { (v - 0.5).trunc() } else { (v + 0.5).trunc() };
    i * step
}

/// The uSimMarineV22 vehicle model: state plus actuator memory. Allocation-free per step.
#[derive(Debug, Clone)]
pub struct VehicleSim {
    cfg: SimConfig,
    state: VehicleState,
    rudder: f64,
    rudder_tstamp: f64,
    thrust: f64,
    elevator: f64,
    thrust_left: f64,
    thrust_right: f64,
    /// The engine's copy of the turn-speed map (full speed/rate overwritten every step).
    engine_turn_map: TurnSpeedMap,
    /// (heading bits, sin, cos) of the last new heading: reused as the next step's prior
    /// heading (bit-identical to recomputing; saves two libm calls per step).
    trig_cache: (u64, f64, f64),
}

impl VehicleSim {
    /// Builds the model at time 0 from a configuration (setter clipping applied).
    pub fn new(cfg: SimConfig) -> Self {
        let cfg = cfg.sanitized();
        let s = cfg.start;
        let state = VehicleState {
            x: s.x,
            y: s.y,
            heading: s.heading,
            speed: s.speed,
            depth: s.depth,
            altitude: (cfg.water_depth > 0.0).then(|| (cfg.water_depth - s.depth).max(0.0)),
            ..VehicleState::default()
        };
        Self {
            engine_turn_map: cfg.turn_speed_map,
            cfg,
            state,
            rudder: 0.0,
            rudder_tstamp: 0.0,
            thrust: 0.0,
            elevator: 0.0,
            thrust_left: 0.0,
            thrust_right: 0.0,
            trig_cache: (f64::NAN.to_bits(), 0.0, 0.0),
        }
    }

    /// The configuration in effect.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// The current state.
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// The rudder currently applied (after the slew limit).
    pub fn rudder(&self) -> f64 {
        self.rudder
    }

    /// The thrust currently applied.
    pub fn thrust(&self) -> f64 {
        self.thrust
    }

    /// Resets the model clock (MOOS `resetTime`), e.g. at start-up or while disabled.
    pub fn reset_time(&mut self, t: f64) {
        self.state.time = t;
    }

    /// Re-positions the vehicle (USM_RESET); fields not given are kept.
    pub fn reset_pose(&mut self, pose: PoseUpdate) {
        if let Some(v) = pose.x {
            self.state.x = v;
        }
        if let Some(v) = pose.y {
            self.state.y = v;
        }
        if let Some(v) = pose.heading {
            self.state.heading = v;
        }
        if let Some(v) = pose.speed {
            self.state.speed = v;
        }
        if let Some(v) = pose.depth {
            self.state.depth = v;
        }
    }

    /// Sets drift (current) components in m/s.
    pub fn set_drift(&mut self, drift_x: f64, drift_y: f64) {
        self.cfg.drift_x = drift_x;
        self.cfg.drift_y = drift_y;
    }

    /// Sets the commanded rudder at time `tstamp` (MOOS `setRudder(value, tstamp)`).
    ///
    /// The change per command is limited to `max_rudder_degs_per_sec × (tstamp − previous
    /// command time)`, and — as in the original — to **100 per command** when no slew rate
    /// is configured (so −100 → +100 takes two commands). Ignored in differential mode.
    pub fn set_rudder(&mut self, desired: f64, tstamp: f64) {
        if self.cfg.thrust_mode_differential {
            return;
        }
        let prev = self.rudder;
        let mut max_change = 100.0;
        if self.cfg.max_rudder_degs_per_sec > 0.0 {
            max_change = (tstamp - self.rudder_tstamp) * self.cfg.max_rudder_degs_per_sec;
        }
        let mut change = desired - prev;
        if change > 0.0 {
            if change > max_change {
                change = max_change;
            }
        } else if -change > max_change {
            change = -max_change;
        }
        self.rudder += change;
        self.rudder_tstamp = tstamp;
    }

    /// Sets the commanded thrust (ignored in differential mode).
    pub fn set_thrust(&mut self, thrust: f64) {
        if !self.cfg.thrust_mode_differential {
            self.thrust = thrust;
        }
    }

    /// Sets the elevator command.
    pub fn set_elevator(&mut self, elevator: f64) {
        self.elevator = elevator;
    }

    /// Sets left/right thrust (differential mode only; clipped to ±100).
    pub fn set_thrust_lr(&mut self, left: f64, right: f64) {
        if !self.cfg.thrust_mode_differential {
            return;
        }
        let (l, r) = (left.clamp(-100.0, 100.0), right.clamp(-100.0, 100.0));
        if self.cfg.thrust_mode_reverse {
            self.thrust_left = -r;
            self.thrust_right = -l;
        } else {
            self.thrust_left = l;
            self.thrust_right = r;
        }
    }

    /// Convenience: applies `act` at the end of the step and propagates by `dt`
    /// (`set_rudder(act.rudder, t+dt)`, `set_thrust`, `set_elevator`, `propagate(t+dt)`).
    pub fn step(&mut self, dt: f64, act: Actuation) -> &VehicleState {
        let t = self.state.time + dt;
        self.set_rudder(act.rudder, t);
        self.set_thrust(act.thrust);
        self.set_elevator(act.elevator);
        self.propagate(t);
        &self.state
    }

    /// Propagates the state to time `now` with the stored actuators (MOOS
    /// `USM_Model::propagate` → `propagateNodeRecord`), sim.md §2.3.
    ///
    /// Quirk kept: the stored speed becomes the average of the old speed and the new
    /// target speed.
    pub fn propagate(&mut self, now: f64) {
        let dt = now - self.state.time;
        let prior_spd = self.state.speed;
        let prior_hdg = self.state.heading;
        let reverse = self.cfg.thrust_mode_reverse;
        if self.cfg.thrust_mode_differential {
            if dt > 0.0 {
                let thrust = (self.thrust_left + self.thrust_right) / 2.0;
                let rudder = (self.thrust_left - self.thrust_right) / 2.0;
                self.propagate_speed(dt, thrust, rudder);
                self.propagate_heading_diff(dt);
            }
        } else {
            self.propagate_speed(dt, self.thrust, self.rudder);
            self.propagate_heading(dt, self.rudder, self.thrust);
        }
        self.propagate_depth(dt);
        if reverse {
            let st = &mut self.state;
            st.heading = angle360(st.heading + 180.0);
            st.heading_og = angle360(st.heading_og + 180.0);
            // The original adds its own 7-digit pi here (kept on purpose).
            #[allow(clippy::approx_constant)]
            let pi = 3.1415926;
            let mut yaw = st.yaw + pi;
            if yaw > 2.0 * pi {
                yaw -= 2.0 * pi;
            }
            st.yaw = yaw;
        }
        self.propagate_position(dt, prior_hdg, prior_spd);
        if self.cfg.water_depth > 0.0 {
            self.state.altitude = Some((self.cfg.water_depth - self.state.depth).max(0.0));
        }
    }

    fn propagate_speed(&mut self, dt: f64, thrust: f64, rudder: f64) {
        if dt <= 0.0 {
            return;
        }
        let (thrust, rudder) =
            if self.cfg.thrust_mode_reverse { (-thrust, -rudder) } else { (thrust, rudder) };
        let mut next = self.cfg.thrust_map.speed(thrust);
        let prev = self.state.speed;
        let rudder = rudder.clamp(-100.0, 100.0);
        let vpct = (rudder.abs() / 100.0) * self.cfg.turn_spd_loss;
        next *= 1.0 - vpct;
        if next > prev {
            let accel = (next - prev) / dt;
            if self.cfg.max_acceleration > 0.0 && accel > self.cfg.max_acceleration {
                next = (self.cfg.max_acceleration * dt) + prev;
            }
        }
        if next < prev {
            let decel = (prev - next) / dt;
            if self.cfg.max_deceleration > 0.0 && decel > self.cfg.max_deceleration {
                next = prev - (self.cfg.max_deceleration * dt);
            }
        }
        self.state.speed = next;
    }

    fn propagate_heading(&mut self, dt: f64, rudder: f64, thrust: f64) {
        let speed = self.state.speed;
        let mut rudder = if speed == 0.0 { 0.0 } else { rudder };
        let mut thrust = thrust;
        if self.cfg.thrust_mode_reverse {
            thrust = -thrust;
            rudder = -rudder;
        }
        self.engine_turn_map.set_full_rate(self.cfg.turn_rate);
        self.engine_turn_map.set_full_speed(5.0);
        let turn_rate = self.engine_turn_map.turn_rate(speed).clamp(0.0, 100.0);
        let rudder = rudder.clamp(-100.0, 100.0);
        let mut delta = rudder * (turn_rate / 100.0) * dt;
        delta *= 1.0 + ((thrust - 50.0) / 50.0);
        delta += dt * self.cfg.rotate_speed;
        let h = angle360(delta + self.state.heading);
        self.state.heading = h;
        self.state.yaw = -deg_to_rad(angle180(h));
    }

    fn propagate_heading_diff(&mut self, dt: f64) {
        let (mut l, mut r) = (self.thrust_left, self.thrust_right);
        if self.cfg.thrust_mode_reverse {
            let tmp = l;
            l = -r;
            r = tmp;
        }
        let turn_mag = (l - r) / 200.0;
        let mut delta = 36.0 * turn_mag * dt;
        delta += dt * self.cfg.rotate_speed;
        let h = angle360(delta + self.state.heading);
        self.state.heading = h;
        self.state.yaw = -deg_to_rad(angle180(h));
    }

    fn propagate_depth(&mut self, dt: f64) {
        let st = &mut self.state;
        let speed = st.speed;
        let elevator = self.elevator.clamp(-100.0, 100.0);
        if speed <= 0.0 {
            st.depth += -self.cfg.buoyancy_rate * dt;
            st.pitch = 0.0;
        } else {
            let mut pct = 1.0;
            if self.cfg.max_depth_rate_speed > 0.0 {
                pct = (speed / self.cfg.max_depth_rate_speed).min(1.0);
            }
            pct = if pct < 0.0 { -(-pct).sqrt() } else { pct.sqrt() };
            let depth_rate = pct * self.cfg.max_depth_rate;
            let pitch_rate = -st.pitch.sin() * speed;
            let act_rate = (elevator / 100.0) * depth_rate;
            let total = (-self.cfg.buoyancy_rate) + pitch_rate + act_rate;
            st.depth += total * dt;
            let mut pitch = 0.0;
            if (pitch_rate + act_rate).abs() <= speed {
                pitch = -((pitch_rate + act_rate) / speed).asin();
            }
            st.pitch = pitch;
        }
        if st.depth < 0.0 {
            st.depth = 0.0;
        }
    }

    fn propagate_position(&mut self, dt: f64, prior_hdg: f64, prior_spd: f64) {
        let st = &mut self.state;
        let speed = (st.speed + prior_spd) / 2.0;
        let (ps, pc) = if self.trig_cache.0 == prior_hdg.to_bits() {
            (self.trig_cache.1, self.trig_cache.2)
        } else {
            let r = deg_to_rad(prior_hdg);
            (r.sin(), r.cos())
        };
        let r = deg_to_rad(st.heading);
        let (ns, nc) = (r.sin(), r.cos());
        self.trig_cache = (st.heading.to_bits(), ns, nc);
        let s = ps + ns;
        let c = pc + nc;
        let hdg_rad = s.atan2(c);
        let xdot = hdg_rad.sin() * speed;
        let ydot = hdg_rad.cos() * speed;
        let mut new_speed = xdot.hypot(ydot);
        if speed < 0.0 {
            new_speed = -new_speed;
        }
        let (dx, dy) = (self.cfg.drift_x, self.cfg.drift_y);
        let prev_x = st.x;
        let prev_y = st.y;
        let new_x = prev_x + (xdot * dt) + (dx * dt);
        let new_y = prev_y + (ydot * dt) + (dy * dt);
        st.speed = new_speed;
        st.x = new_x;
        st.y = new_y;
        st.time += dt;
        st.speed_og = (xdot + dx).hypot(ydot + dy);
        st.heading_og = rel_ang(prev_x, prev_y, new_x, new_y);
    }

    /// The NAV_* values for the current state (speed snapped to 0.01 and capped).
    pub fn nav(&self) -> NavOutput {
        let st = &self.state;
        let speed = snap_to_step(st.speed, 0.01).min(self.cfg.max_speed);
        NavOutput {
            x: st.x,
            y: st.y,
            heading: st.heading,
            speed,
            depth: st.depth,
            heading_og: angle360(st.heading_og),
            speed_og: st.speed_og,
            altitude: st.altitude,
            yaw: st.yaw,
            pitch: st.pitch,
        }
    }
}

/// Partial pose for a reset (`USM_RESET`), fields absent stay unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseUpdate {
    /// New x.
    pub x: Option<f64>,
    /// New y.
    pub y: Option<f64>,
    /// New heading.
    pub heading: Option<f64>,
    /// New speed.
    pub speed: Option<f64>,
    /// New depth.
    pub depth: Option<f64>,
}
