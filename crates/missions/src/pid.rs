//! The marine PID (`lib_marine_pid`: `ScalarPID`, `PIDEngine`), used embedded in the
//! simulator and by pMarinePIDV22 (sim.md §3), sans IO.

use behaviors::geom::{angle180, angle360, deg_to_rad, rad_to_deg};
use behaviors::node_record::double_to_string_x;

/// Gains and integral limit of one scalar PID loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Integral gain (≤ 0 disables the integral).
    pub ki: f64,
    /// Integral clamp |I| ≤ limit.
    pub integral_limit: f64,
}

/// Number of derivative samples kept (`m_nHistorySize − 1`).
const DIFF_HISTORY: usize = 9;

/// One PID loop (MOOS `ScalarPID`), allocation-free.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarPid {
    gains: PidGains,
    output_limit: f64,
    e_old: f64,
    old_time: f64,
    out: f64,
    iterations: u64,
    e_sum: f64,
    dt: f64,
    /// Derivative history, ring buffer; `hist_head` is the newest sample.
    hist: [f64; DIFF_HISTORY],
    hist_len: usize,
    hist_head: usize,
    max_sat: bool,
}

impl ScalarPid {
    /// A fresh loop with the given gains and output limit.
    pub fn new(gains: PidGains, output_limit: f64) -> Self {
        Self {
            gains,
            output_limit,
            e_old: 0.0,
            old_time: 0.0,
            out: 0.0,
            iterations: 0,
            e_sum: 0.0,
            dt: 0.0,
            hist: [0.0; DIFF_HISTORY],
            hist_len: 0,
            hist_head: 0,
            max_sat: false,
        }
    }

    /// The gains.
    pub fn gains(&self) -> PidGains {
        self.gains
    }

    /// True if the last run saturated the output.
    pub fn max_sat(&self) -> bool {
        self.max_sat
    }

    /// Runs the loop on error `e` at time `t` (MOOS `ScalarPID::Run`).
    ///
    /// Returns `None` when `t` is earlier than the previous sample (the original's failure:
    /// the caller keeps its own value, i.e. 0). If `t` equals the previous sample time the
    /// previous output is returned.
    pub fn run(&mut self, e: f64, t: f64) -> Option<f64> {
        self.max_sat = false;
        let first = self.iterations == 0;
        self.iterations += 1;
        let diff;
        if !first {
            self.dt = t - self.old_time;
            if self.dt < 0.0 {
                return None;
            }
            if self.dt == 0.0 {
                return Some(self.out);
            }
            let now = (e - self.e_old) / self.dt;
            self.hist_head = (self.hist_head + DIFF_HISTORY - 1) % DIFF_HISTORY;
            self.hist[self.hist_head] = now;
            if self.hist_len < DIFF_HISTORY {
                self.hist_len += 1;
            }
            // Sum newest → oldest, like the original's list walk.
            let mut sum = 0.0;
            for k in 0..self.hist_len {
                sum += self.hist[(self.hist_head + k) % DIFF_HISTORY];
            }
            diff = sum / self.hist_len as f64;
        } else {
            diff = 0.0;
        }
        if self.gains.ki > 0.0 {
            self.e_sum += self.gains.ki * e * self.dt;
            let lim = self.gains.integral_limit.abs();
            if self.e_sum.abs() >= lim {
                // Deviation: the original computes the sign as |s|/s, which is NaN for
                // s = 0 (only reachable with a zero limit); we use 0 there.
                self.e_sum = if self.e_sum == 0.0 { 0.0 } else { self.e_sum.signum() * lim };
            }
        } else {
            self.e_sum = 0.0;
        }
        let mut out = (self.gains.kp * e) + (self.gains.kd * diff) + self.e_sum;
        let lim = self.output_limit.abs();
        if out.abs() >= lim {
            // Same sign rule as above (deviation only for out = 0 with a zero limit).
            out = if out == 0.0 { 0.0 } else { out.signum() * lim };
            self.max_sat = true;
        }
        self.out = out;
        self.e_old = e;
        self.old_time = t;
        Some(out)
    }
}

/// PIDEngine configuration (pMarinePIDV22 / embedded keys; `Default` = MOOS defaults with
/// all gains 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidConfig {
    /// `yaw_pid_*`.
    pub yaw: PidGains,
    /// `speed_pid_*`.
    pub speed: PidGains,
    /// `maxrudder` (100).
    pub max_rudder: f64,
    /// `maxthrust` (100).
    pub max_thrust: f64,
    /// `speed_factor` (0 = incremental PID speed control).
    pub speed_factor: f64,
    /// `depth_control` (default **true**).
    pub depth_control: bool,
    /// `z_to_pitch_pid_*`.
    pub z_to_pitch: PidGains,
    /// `pitch_pid_*`.
    pub pitch: PidGains,
    /// `maxpitch` in degrees (15; converted to radians internally).
    pub max_pitch_deg: f64,
    /// `maxelevator` (13).
    pub max_elevator: f64,
    /// `simulation` (false: staleness checks on).
    pub simulation: bool,
    /// `sim_instability`: rudder bias limit, [0, 100] (0).
    pub sim_instability: f64,
    /// `tardy_helm_threshold` (2.0 s).
    pub tardy_helm_threshold: f64,
    /// `tardy_nav_threshold` (2.0 s).
    pub tardy_nav_threshold: f64,
}

impl Default for PidConfig {
    fn default() -> Self {
        Self {
            yaw: PidGains::default(),
            speed: PidGains::default(),
            max_rudder: 100.0,
            max_thrust: 100.0,
            speed_factor: 0.0,
            depth_control: true,
            z_to_pitch: PidGains::default(),
            pitch: PidGains::default(),
            max_pitch_deg: 15.0,
            max_elevator: 13.0,
            simulation: false,
            sim_instability: 0.0,
            tardy_helm_threshold: 2.0,
            tardy_nav_threshold: 2.0,
        }
    }
}

impl PidConfig {
    /// The mission's embedded simulator PID (L `plugs.moos`, SIM): yaw 1.5/0.3/0.5 limit 0.3,
    /// speed kp 1.0 limit 0.07, maxrudder/maxthrust 100, no depth control.
    pub fn mission_sim() -> Self {
        Self {
            yaw: PidGains { kp: 1.5, kd: 0.3, ki: 0.5, integral_limit: 0.3 },
            speed: PidGains { kp: 1.0, kd: 0.0, ki: 0.0, integral_limit: 0.07 },
            depth_control: false,
            ..Self::default()
        }
    }

    /// The mission's pMarinePIDV22 gains on the M300 (yaw kp 0.9, ki 0.3; others as SIM).
    pub fn mission_m300() -> Self {
        let mut c = Self::mission_sim();
        c.yaw.kp = 0.9;
        c.yaw.ki = 0.3;
        c
    }
}

/// Actuator outputs of one PID iteration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidOutput {
    /// DESIRED_THRUST (%).
    pub thrust: f64,
    /// DESIRED_RUDDER (%), positive = starboard.
    pub rudder: f64,
    /// DESIRED_ELEVATOR (deg), only with depth control.
    pub elevator: f64,
}

/// Which inputs were found stale in the last iteration (ages in seconds), for `PID_STALE`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Staleness {
    /// Desired heading age, if stale.
    pub des_hdg: Option<f64>,
    /// Desired speed age, if stale.
    pub des_spd: Option<f64>,
    /// Nav heading age, if stale.
    pub nav_hdg: Option<f64>,
    /// Nav speed age, if stale.
    pub nav_spd: Option<f64>,
    /// Desired depth age, if stale.
    pub des_depth: Option<f64>,
    /// Nav depth age, if stale.
    pub nav_dep: Option<f64>,
    /// Nav pitch age, if stale.
    pub nav_pitch: Option<f64>,
}

impl Staleness {
    /// True if any input is stale.
    pub fn any(&self) -> bool {
        self.des_hdg.is_some()
            || self.des_spd.is_some()
            || self.nav_hdg.is_some()
            || self.nav_spd.is_some()
            || self.des_depth.is_some()
            || self.nav_dep.is_some()
            || self.nav_pitch.is_some()
    }

    /// The `PID_STALE` values the original posts, in its order
    /// (e.g. `Stale DesHdg:2.1`).
    pub fn postings(&self) -> Vec<String> {
        let items = [
            ("DesHdg", self.des_hdg),
            ("DesSpd", self.des_spd),
            ("NavHdg", self.nav_hdg),
            ("NavSpd", self.nav_spd),
            ("DesDepth", self.des_depth),
            ("NavDep", self.nav_dep),
            ("NavPitch", self.nav_pitch),
        ];
        items
            .iter()
            .filter_map(|(n, v)| v.map(|v| format!("Stale {n}:{}", double_to_string_x(v, 3))))
            .collect()
    }
}

/// The PID engine (MOOS `PIDEngine`): desired heading/speed(/depth) + current nav →
/// thrust/rudder(/elevator). Inputs are time-stamped with the engine's *current* clock,
/// which only advances in [`PidEngine::update_time`] (sim.md §2.5).
#[derive(Debug, Clone)]
pub struct PidEngine {
    cfg: PidConfig,
    max_pitch_rad: f64,
    heading_pid: ScalarPid,
    speed_pid: ScalarPid,
    z_to_pitch_pid: ScalarPid,
    pitch_pid: ScalarPid,
    curr_time: f64,
    curr_thrust: f64,
    curr_heading: f64,
    curr_speed: f64,
    curr_depth: f64,
    curr_pitch: f64,
    curr_heading_t: f64,
    curr_speed_t: f64,
    curr_depth_t: f64,
    curr_pitch_t: f64,
    des_hdg: f64,
    des_spd: f64,
    des_dep: f64,
    des_hdg_t: f64,
    des_spd_t: f64,
    des_dep_t: f64,
    rudder_bias_duration: f64,
    rudder_bias_side: f64,
    rudder_bias_timestamp: f64,
    pid_override: bool,
    stale: Staleness,
    output: PidOutput,
    iterations: u64,
}

impl PidEngine {
    /// A fresh engine.
    pub fn new(cfg: PidConfig) -> Self {
        let max_pitch_rad = deg_to_rad(cfg.max_pitch_deg);
        Self {
            heading_pid: ScalarPid::new(cfg.yaw, cfg.max_rudder),
            speed_pid: ScalarPid::new(cfg.speed, cfg.max_thrust),
            z_to_pitch_pid: ScalarPid::new(cfg.z_to_pitch, max_pitch_rad),
            pitch_pid: ScalarPid::new(cfg.pitch, cfg.max_elevator),
            max_pitch_rad,
            cfg: PidConfig {
                sim_instability: cfg.sim_instability.clamp(0.0, 100.0),
                tardy_helm_threshold: cfg.tardy_helm_threshold.max(0.0),
                tardy_nav_threshold: cfg.tardy_nav_threshold.max(0.0),
                speed_factor: cfg.speed_factor.max(0.0),
                ..cfg
            },
            curr_time: 0.0,
            curr_thrust: 0.0,
            curr_heading: 0.0,
            curr_speed: 0.0,
            curr_depth: 0.0,
            curr_pitch: 0.0,
            curr_heading_t: 0.0,
            curr_speed_t: 0.0,
            curr_depth_t: 0.0,
            curr_pitch_t: 0.0,
            des_hdg: 0.0,
            des_spd: 0.0,
            des_dep: 0.0,
            des_hdg_t: 0.0,
            des_spd_t: 0.0,
            des_dep_t: 0.0,
            rudder_bias_duration: 10.0,
            rudder_bias_side: 1.0,
            rudder_bias_timestamp: 0.0,
            pid_override: true,
            stale: Staleness::default(),
            output: PidOutput::default(),
            iterations: 0,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &PidConfig {
        &self.cfg
    }

    /// Desired heading (DESIRED_HEADING), stamped with the engine's current clock.
    pub fn set_desired_heading(&mut self, v: f64) {
        self.des_hdg = v;
        self.des_hdg_t = self.curr_time;
    }
    /// Desired speed (DESIRED_SPEED).
    pub fn set_desired_speed(&mut self, v: f64) {
        self.des_spd = v;
        self.des_spd_t = self.curr_time;
    }
    /// Desired depth (DESIRED_DEPTH).
    pub fn set_desired_depth(&mut self, v: f64) {
        self.des_dep = v;
        self.des_dep_t = self.curr_time;
    }
    /// Current heading (NAV_HEADING, or the model's heading when embedded).
    pub fn set_current_heading(&mut self, v: f64) {
        self.curr_heading = v;
        self.curr_heading_t = self.curr_time;
    }
    /// Current speed.
    pub fn set_current_speed(&mut self, v: f64) {
        self.curr_speed = v;
        self.curr_speed_t = self.curr_time;
    }
    /// Current depth.
    pub fn set_current_depth(&mut self, v: f64) {
        self.curr_depth = v;
        self.curr_depth_t = self.curr_time;
    }
    /// Current pitch (rad).
    pub fn set_current_pitch(&mut self, v: f64) {
        self.curr_pitch = v;
        self.curr_pitch_t = self.curr_time;
    }
    /// NAV_YAW for pMarinePIDV22: overrides the heading as angle360(−degrees(yaw)).
    pub fn set_current_yaw(&mut self, yaw: f64) {
        self.set_current_heading(angle360(-rad_to_deg(yaw)));
    }
    /// SPEED_FACTOR mail.
    pub fn set_speed_factor(&mut self, v: f64) {
        self.cfg.speed_factor = v;
    }

    /// MOOS_MANUAL_OVERRIDE (MOOS `setPIDOverride`). Returns the `PID_HAS_CONTROL` value to
    /// post, if any. Lifting an override resets every input time stamp.
    pub fn set_override(&mut self, on: bool) -> Option<&'static str> {
        if on {
            let post = (!self.pid_override).then_some("false");
            self.pid_override = true;
            post
        } else {
            if self.pid_override {
                self.curr_heading_t = 0.0;
                self.curr_speed_t = 0.0;
                self.curr_depth_t = 0.0;
                self.curr_pitch_t = 0.0;
                self.des_hdg_t = 0.0;
                self.des_spd_t = 0.0;
                self.des_dep_t = 0.0;
            }
            self.pid_override = false;
            Some("true")
        }
    }

    /// True unless under manual override (or stale, which sets the override).
    pub fn has_control(&self) -> bool {
        !self.pid_override
    }

    /// Advances the engine clock.
    pub fn update_time(&mut self, t: f64) {
        self.curr_time = t;
    }

    /// The engine clock.
    pub fn time(&self) -> f64 {
        self.curr_time
    }

    /// Staleness found in the last [`PidEngine::compute`].
    pub fn staleness(&self) -> &Staleness {
        &self.stale
    }

    /// The last outputs.
    pub fn output(&self) -> PidOutput {
        self.output
    }

    /// One control iteration (MOOS `setDesiredValues`, sim.md §3.2).
    pub fn compute(&mut self) -> PidOutput {
        self.iterations += 1;
        self.output = PidOutput::default();
        self.stale = Staleness::default();
        if self.des_hdg_t == 0.0 || self.des_spd_t == 0.0 {
            return self.output;
        }
        if self.curr_heading_t == 0.0 || self.curr_speed_t == 0.0 {
            return self.output;
        }
        if self.cfg.depth_control
            && (self.des_dep_t == 0.0 || self.curr_depth_t == 0.0 || self.curr_pitch_t == 0.0)
        {
            return self.output;
        }
        if !self.cfg.simulation {
            self.check_staleness();
            if self.stale.any() {
                self.pid_override = true;
                return self.output;
            }
        }
        let thrust = self.desired_thrust();
        self.output.thrust = thrust;
        if thrust > 0.0 {
            self.output.rudder = self.desired_rudder();
            if self.cfg.depth_control {
                self.output.elevator = self.desired_elevator();
            }
        }
        self.output
    }

    /// Convenience for a stand-alone loop: stamps desired and current values at the
    /// *previous* clock, advances the clock to `now`, computes (the embedded order, §2.5).
    pub fn update(
        &mut self,
        now: f64,
        desired_heading: f64,
        desired_speed: f64,
        heading: f64,
        speed: f64,
    ) -> PidOutput {
        self.set_desired_heading(desired_heading);
        self.set_desired_speed(desired_speed);
        self.set_current_heading(heading);
        self.set_current_speed(speed);
        self.update_time(now);
        self.compute()
    }

    fn check_staleness(&mut self) {
        let t = self.curr_time;
        let helm = self.cfg.tardy_helm_threshold;
        let nav = self.cfg.tardy_nav_threshold;
        let age = |stamp: f64, thr: f64| {
            let d = t - stamp;
            (d > thr).then_some(d)
        };
        self.stale.des_hdg = age(self.des_hdg_t, helm);
        self.stale.des_spd = age(self.des_spd_t, helm);
        self.stale.nav_hdg = age(self.curr_heading_t, nav);
        self.stale.nav_spd = age(self.curr_speed_t, nav);
        if self.cfg.depth_control {
            self.stale.des_depth = age(self.des_dep_t, helm);
            self.stale.nav_dep = age(self.curr_depth_t, nav);
            self.stale.nav_pitch = age(self.curr_pitch_t, nav);
        }
    }

    fn desired_thrust(&mut self) -> f64 {
        let err = self.des_spd - self.curr_speed;
        let mut thrust = self.curr_thrust;
        if self.cfg.speed_factor != 0.0 {
            thrust = self.des_spd * self.cfg.speed_factor;
        } else {
            let delta = self.speed_pid.run(err, self.curr_time).unwrap_or(0.0);
            thrust += delta;
        }
        if thrust < 0.01 {
            thrust = 0.0;
        }
        if thrust > self.cfg.max_thrust {
            thrust = self.cfg.max_thrust;
        } else if thrust < -self.cfg.max_thrust {
            thrust = -self.cfg.max_thrust;
        }
        self.curr_thrust = thrust;
        thrust
    }

    fn desired_rudder(&mut self) -> f64 {
        self.des_hdg = angle180(self.des_hdg);
        let err = angle180(self.curr_heading - self.des_hdg);
        let mut rudder = self.heading_pid.run(err, self.curr_time).unwrap_or(0.0);
        rudder *= -1.0;
        if self.rudder_bias_duration > 0.0 {
            let mut dur = self.curr_time - self.rudder_bias_timestamp;
            if dur > self.rudder_bias_duration {
                dur = 0.0;
                self.rudder_bias_timestamp = self.curr_time;
                self.rudder_bias_side *= -1.0;
            }
            let pct = dur / self.rudder_bias_duration;
            rudder += self.rudder_bias_side * (pct * self.cfg.sim_instability);
        }
        let m = self.cfg.max_rudder;
        if rudder > m {
            rudder = m;
        }
        if rudder < -m {
            rudder = -m;
        }
        rudder
    }

    fn desired_elevator(&mut self) -> f64 {
        let depth_err = self.curr_depth - self.des_dep;
        let mut pitch = self.z_to_pitch_pid.run(depth_err, self.curr_time).unwrap_or(0.0);
        if pitch > self.max_pitch_rad {
            pitch = self.max_pitch_rad;
        } else if pitch < -self.max_pitch_rad {
            pitch = -self.max_pitch_rad;
        }
        let perr = self.curr_pitch - pitch;
        let mut elev = self.pitch_pid.run(perr, self.curr_time).unwrap_or(0.0);
        elev = rad_to_deg(elev);
        if elev > self.cfg.max_elevator {
            elev = self.cfg.max_elevator;
        } else if elev < -self.cfg.max_elevator {
            elev = -self.cfg.max_elevator;
        }
        elev
    }
}

/// What pMarinePIDV22 posts in one iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MarinePidPost {
    /// Has control: post DESIRED_RUDDER / DESIRED_THRUST (/ DESIRED_ELEVATOR with depth).
    Actuate(PidOutput),
    /// Override or stale: post zeros (once per change into this state).
    AllStop,
    /// Nothing to post.
    Nothing,
}

/// pMarinePIDV22 (hardware mode, M300), sans IO: NAV_* and DESIRED_* mail into the engine,
/// one [`MarinePidApp::iterate`] per app tick (sim.md §3.3).
///
/// Quirk kept: PID_THRUST_CAP is accepted but the **uncapped** thrust is posted.
#[derive(Debug, Clone)]
pub struct MarinePidApp {
    engine: PidEngine,
    ignore_nav_yaw: bool,
    allstop_posted: bool,
    thrust_cap: Option<f64>,
}

impl MarinePidApp {
    /// A new app; `ignore_nav_yaw` as the config key.
    pub fn new(cfg: PidConfig, ignore_nav_yaw: bool) -> Self {
        Self {
            engine: PidEngine::new(cfg),
            ignore_nav_yaw,
            allstop_posted: false,
            thrust_cap: None,
        }
    }

    /// The engine (for DESIRED_* / NAV_* setters and the override).
    pub fn engine_mut(&mut self) -> &mut PidEngine {
        &mut self.engine
    }

    /// The engine.
    pub fn engine(&self) -> &PidEngine {
        &self.engine
    }

    /// NAV_YAW mail: overrides the heading unless `ignore_nav_yaw`.
    pub fn set_nav_yaw(&mut self, yaw: f64) {
        if !self.ignore_nav_yaw {
            self.engine.set_current_yaw(yaw);
        }
    }

    /// PID_THRUST_CAP (20..100); stored and reported, never applied (original quirk).
    pub fn set_thrust_cap(&mut self, cap: f64) {
        self.thrust_cap = Some(cap.clamp(20.0, 100.0));
    }

    /// The stored (unused) thrust cap.
    pub fn thrust_cap(&self) -> Option<f64> {
        self.thrust_cap
    }

    /// One iteration at `now`.
    pub fn iterate(&mut self, now: f64) -> MarinePidPost {
        self.engine.update_time(now);
        let out = self.engine.compute();
        if self.engine.has_control() {
            self.allstop_posted = false;
            MarinePidPost::Actuate(out)
        } else if !self.allstop_posted {
            self.allstop_posted = true;
            MarinePidPost::AllStop
        } else {
            MarinePidPost::Nothing
        }
    }
}
