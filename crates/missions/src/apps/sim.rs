//! uSimMarineV22 (`mmocic sim`): the vehicle model with its optional embedded PID (sim.md §2).
//!
//! Mail since the previous iteration is folded into one [`SimMail`] (latest value per
//! variable), then [`SimApp::iterate`] runs; the NAV_* postings (prefix configurable, `USM` by
//! default, `NAV` in every mission) come out every second iteration, as in the original.
//!
//! Not modelled (deliberate, warned as unknown keys): sailing/wind, wormholes, dual state,
//! trim, polar plots, `USM_DRIFT_SUMMARY`, `USM_NAVPOS_SUMMARY`, the 1360 s skew check.

use mission_files::config::{ConfigReader, FromProcessConfig};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::Message;

use super::pid::read_pid_keys;
use super::{boolean, key, num, read_config, text, MailProblems, MissionContext};
use crate::geodesy::Geodesy;
use crate::pid::PidConfig;
use crate::sim::{NavOutput, PoseUpdate, SimApp, SimConfig, SimMail, StartPose, ThrustMap};

/// The original's name.
pub const MOOS_NAME: &str = "uSimMarineV22";

/// uSimMarineV22's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct SimAppConfig {
    /// The vehicle model.
    pub sim: SimConfig,
    /// The embedded PID (present iff any `yaw_pid_*` key is given).
    pub pid: Option<PidConfig>,
    /// `prefix` (`USM`).
    pub prefix: String,
}

impl FromProcessConfig for SimAppConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = SimConfig::default();
        let mut start = StartPose::default();
        if let Some(e) = r.entry("start_pos") {
            match StartPose::parse(&e.spaced) {
                Ok(p) => start = p,
                Err(err) => r.error_at(e, err.to_string()),
            }
        }
        if let Some(v) = r.f64("start_x") {
            start.x = v;
        }
        if let Some(v) = r.f64("start_y") {
            start.y = v;
        }
        if let Some(v) = r.f64("start_heading") {
            start.heading = v;
        }
        if let Some(v) = r.f64("start_speed") {
            start.speed = v;
        }
        if let Some(v) = r.f64("start_depth") {
            start.depth = v;
        }
        let mut thrust_map = ThrustMap::default();
        if let Some(f) = r.f64("thrust_factor") {
            thrust_map.set_thrust_factor(f);
        }
        if let Some(e) = r.entry("thrust_map") {
            if let Err(err) = thrust_map.parse_spec(&e.spaced) {
                r.error_at(e, err.to_string());
            }
        }
        thrust_map.set_reflect(r.bool_or("thrust_reflect", false));
        let mut turn_speed_map = d.turn_speed_map;
        let tsm = [
            ("turn_spd_map_full_speed", 0usize),
            ("turn_spd_map_null_speed", 1),
            ("turn_spd_map_full_rate", 2),
            ("turn_spd_map_null_rate", 3),
        ];
        for (k, i) in tsm {
            if let Some(e) = r.entry(k) {
                let ok = match e.value.parse::<f64>() {
                    Ok(v) if v.is_finite() => match i {
                        0 => turn_speed_map.set_full_speed(v),
                        1 => turn_speed_map.set_null_speed(v),
                        2 => turn_speed_map.set_full_rate(v),
                        _ => turn_speed_map.set_null_rate(v),
                    },
                    _ => false,
                };
                if !ok {
                    // As the original: a value the map refuses is reported and ignored.
                    r.warn_at(e, format!("{k}: {:?} is not accepted, ignored", e.value));
                }
            }
        }
        let mut drift_x = r.f64_or("drift_x", d.drift_x);
        let mut drift_y = r.f64_or("drift_y", d.drift_y);
        if let Some(e) = r.entry("drift_vector") {
            match parse_drift_vector(&e.value) {
                Some((x, y)) => {
                    drift_x = x;
                    drift_y = y;
                }
                None => r.error_at(e, "drift_vector must be ANGLE,MAGNITUDE"),
            }
        }
        let sim = SimConfig {
            start,
            turn_rate: r.f64_or("turn_rate", d.turn_rate),
            turn_spd_loss: r.f64_or("turn_spd_loss", d.turn_spd_loss),
            max_acceleration: r.f64_or("max_acceleration", d.max_acceleration),
            max_deceleration: r.f64_or("max_deceleration", d.max_deceleration),
            thrust_map,
            max_speed: r.f64_or("max_speed", d.max_speed),
            max_rudder_degs_per_sec: r.f64_or("max_rudder_degs_per_sec", d.max_rudder_degs_per_sec),
            turn_speed_map,
            rotate_speed: r.f64_or("rotate_speed", d.rotate_speed),
            drift_x,
            drift_y,
            buoyancy_rate: r.f64_or("buoyancy_rate", d.buoyancy_rate),
            max_depth_rate: r.f64_or("max_depth_rate", d.max_depth_rate),
            max_depth_rate_speed: r.f64_or("max_depth_rate_speed", d.max_depth_rate_speed),
            water_depth: r.f64_or("default_water_depth", d.water_depth),
            thrust_mode_reverse: r.bool_or("thrust_mode_reverse", d.thrust_mode_reverse),
            thrust_mode_differential: r.bool_or("thrust_mode_diff", d.thrust_mode_differential),
        };
        let (pid, any_yaw) = read_pid_keys(r);
        let prefix = r.string_or("prefix", "USM");
        SimAppConfig { sim, pid: any_yaw.then_some(pid), prefix }
    }
}

/// `drift_vector = ANGLE,MAGNITUDE` (compass degrees, m/s) → (drift_x, drift_y).
fn parse_drift_vector(s: &str) -> Option<(f64, f64)> {
    let (a, m) = s.split_once(',')?;
    let a: f64 = a.trim().parse().ok().filter(|v: &f64| v.is_finite())?;
    let m: f64 = m.trim().parse().ok().filter(|v: &f64| v.is_finite())?;
    let r = a.to_radians();
    Some((m * r.sin(), m * r.cos()))
}

/// uSimMarineV22 as a [`MoosApp`].
pub struct SimMoosApp {
    ctx: MissionContext,
    cfg: Option<SimAppConfig>,
    app: Option<SimApp>,
    mail: SimMail,
    problems: MailProblems,
    names: NavNames,
}

/// The posted variable names for a prefix.
#[derive(Debug, Clone, Default)]
struct NavNames {
    x: String,
    y: String,
    lat: String,
    lon: String,
    heading: String,
    speed: String,
    depth: String,
    hog: String,
    sog: String,
    altitude: String,
    yaw: String,
    pitch: String,
    z: String,
}

impl NavNames {
    fn new(p: &str) -> Self {
        let n = |s: &str| format!("{p}_{s}");
        NavNames {
            x: n("X"),
            y: n("Y"),
            lat: n("LAT"),
            lon: n("LONG"),
            heading: n("HEADING"),
            speed: n("SPEED"),
            depth: n("DEPTH"),
            hog: n("HEADING_OVER_GROUND"),
            sog: n("SPEED_OVER_GROUND"),
            altitude: n("ALTITUDE"),
            yaw: n("YAW"),
            pitch: n("PITCH"),
            z: n("Z"),
        }
    }
}

const SUBSCRIPTIONS: &[&str] = &[
    "DESIRED_HEADING",
    "DESIRED_SPEED",
    "DESIRED_DEPTH",
    "SPEED_FACTOR",
    "MOOS_MANUAL_OVERIDE",
    "MOOS_MANUAL_OVERRIDE",
    "DESIRED_THRUST",
    "DESIRED_RUDDER",
    "OBSTACLE_HIT",
    "USM_RESET",
    "DRIFT_X",
    "CURRENT_X",
    "DRIFT_Y",
    "CURRENT_Y",
    "DRIFT_VECTOR",
];

impl SimMoosApp {
    /// An app for a mission (its `LatOrigin`/`LongOrigin` give NAV_LAT/NAV_LONG).
    pub fn new(ctx: MissionContext) -> Self {
        SimMoosApp {
            ctx,
            cfg: None,
            app: None,
            mail: SimMail::default(),
            problems: MailProblems::default(),
            names: NavNames::default(),
        }
    }

    /// The model, once the first mail or iteration has created it.
    pub fn model(&self) -> Option<&SimApp> {
        self.app.as_ref()
    }

    /// The configuration read at start-up.
    pub fn config(&self) -> Option<&SimAppConfig> {
        self.cfg.as_ref()
    }

    /// Unusable mail so far.
    pub fn problems(&self) -> &MailProblems {
        &self.problems
    }

    fn ensure(&mut self, now: f64) -> Option<&mut SimApp> {
        if self.app.is_none() {
            let c = self.cfg.as_ref()?;
            self.app = Some(SimApp::new(c.sim.clone(), c.pid, now));
        }
        self.app.as_mut()
    }

    fn nav_postings(&self, nav: &NavOutput, geo: Option<Geodesy>, depth: bool) -> Vec<Posting> {
        let n = &self.names;
        let mut out = Vec::with_capacity(12);
        out.push(Posting::notify(n.x.clone(), nav.x));
        out.push(Posting::notify(n.y.clone(), nav.y));
        if let Some(g) = geo {
            let (lat, lon) = g.to_latlon(nav.x, nav.y);
            out.push(Posting::notify(n.lat.clone(), lat));
            out.push(Posting::notify(n.lon.clone(), lon));
        }
        out.push(Posting::notify(n.heading.clone(), nav.heading));
        out.push(Posting::notify(n.speed.clone(), nav.speed));
        out.push(Posting::notify(n.depth.clone(), nav.depth));
        out.push(Posting::notify(n.hog.clone(), nav.heading_og));
        out.push(Posting::notify(n.sog.clone(), nav.speed_og));
        if let Some(a) = nav.altitude {
            out.push(Posting::notify(n.altitude.clone(), a));
        }
        if depth {
            out.push(Posting::notify(n.yaw.clone(), nav.yaw));
            out.push(Posting::notify(n.pitch.clone(), nav.pitch));
            out.push(Posting::notify(n.z.clone(), -nav.depth));
        }
        out
    }
}

impl MoosApp for SimMoosApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let c: SimAppConfig = read_config(cfg)?;
        self.names = NavNames::new(&c.prefix);
        self.cfg = Some(c);
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        SUBSCRIPTIONS.iter().map(|v| Subscription::var(*v, 0.0)).collect()
    }

    fn on_connect(&mut self, now: f64) -> Vec<Posting> {
        // The model clock starts when the app does (the original resets it in OnStartUp).
        self.ensure(now);
        Vec::new()
    }

    fn on_new_mail(&mut self, mail: &[Message], now: f64) -> Vec<Posting> {
        self.ensure(now);
        for m in mail {
            let k = key(m);
            match k {
                "USM_RESET" => {
                    let Some(spec) = text(m) else {
                        self.problems.note(MOOS_NAME, k, "not a string");
                        continue;
                    };
                    match PoseUpdate::parse(spec) {
                        Ok(p) => {
                            if let Some(app) = self.ensure(now) {
                                app.vehicle_mut().reset_pose(p);
                            }
                        }
                        Err(e) => self.problems.note(MOOS_NAME, k, e),
                    }
                }
                "DRIFT_VECTOR" => match text(m).and_then(parse_drift_vector) {
                    Some((x, y)) => {
                        if let Some(app) = self.ensure(now) {
                            app.vehicle_mut().set_drift(x, y);
                        }
                    }
                    None => self.problems.note(MOOS_NAME, k, "not ANGLE,MAGNITUDE"),
                },
                "MOOS_MANUAL_OVERIDE" | "MOOS_MANUAL_OVERRIDE" | "OBSTACLE_HIT" => {
                    let Some(v) = boolean(m) else {
                        self.problems.note(MOOS_NAME, k, "not a boolean");
                        continue;
                    };
                    if k == "OBSTACLE_HIT" {
                        self.mail.obstacle_hit = Some(v);
                    } else {
                        self.mail.manual_override = Some(v);
                    }
                }
                _ => {
                    let Some(v) = num(m) else {
                        self.problems.note(MOOS_NAME, k, "not a number");
                        continue;
                    };
                    match k {
                        "DESIRED_HEADING" => self.mail.desired_heading = Some(v),
                        "DESIRED_SPEED" => self.mail.desired_speed = Some(v),
                        "DESIRED_DEPTH" => self.mail.desired_depth = Some(v),
                        "SPEED_FACTOR" => self.mail.speed_factor = Some(v),
                        "DESIRED_THRUST" => self.mail.desired_thrust = Some(v),
                        "DESIRED_RUDDER" => self.mail.desired_rudder = Some(v),
                        "DRIFT_X" | "CURRENT_X" | "DRIFT_Y" | "CURRENT_Y" => {
                            if let Some(app) = self.ensure(now) {
                                let c = app.vehicle().config();
                                let (mut dx, mut dy) = (c.drift_x, c.drift_y);
                                if k.ends_with('X') {
                                    dx = v;
                                } else {
                                    dy = v;
                                }
                                app.vehicle_mut().set_drift(dx, dy);
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
        Vec::new()
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let mail = std::mem::take(&mut self.mail);
        let geo = self.ctx.geodesy;
        let depth = self.cfg.as_ref().and_then(|c| c.pid).is_some_and(|p| p.depth_control);
        let Some(app) = self.ensure(now) else { return Vec::new() };
        let it = app.iterate(now, &mail);
        match it.nav {
            Some(nav) => self.nav_postings(&nav, geo, depth),
            None => Vec::new(),
        }
    }
}

/// `--example`.
pub fn example_block() -> String {
    let d = SimConfig::default();
    format!(
        "ProcessConfig = uSimMarineV22\n{{\n  AppTick   = 10\n  CommsTick = 10\n\n  \
         start_pos     = x=0, y=0, heading=0, speed=0, depth=0\n  \
         prefix        = NAV        // default USM\n  \
         turn_rate     = {}         // [0, 100]\n  \
         turn_spd_loss = {}       // [0, 1]\n  \
         max_acceleration = {}       // m/s^2, 0 = unlimited\n  \
         max_deceleration = {}\n  \
         thrust_factor = 20\n  \
         //thrust_map  = 0:0, 20:1, 50:2.5, 100:5\n  \
         thrust_reflect = false\n  \
         max_speed     = {}\n  \
         max_rudder_degs_per_sec = {}\n  \
         turn_spd_map_full_speed = 1\n  //turn_spd_map_null_speed = 0.5  (must be > 0)\n  \
         turn_spd_map_full_rate  = 100\n  turn_spd_map_null_rate  = 0\n  \
         rotate_speed  = {}\n  drift_x = {}\n  drift_y = {}\n  //drift_vector = 45,0.5\n  \
         buoyancy_rate = {}\n  max_depth_rate = {}\n  max_depth_rate_speed = {}\n  \
         default_water_depth = {}\n  thrust_mode_reverse = false\n  thrust_mode_diff = false\n\n  \
         // Any yaw_pid_* key embeds a PID (DESIRED_HEADING/SPEED in, no DESIRED_THRUST/RUDDER)\n  \
         yaw_pid_kp = 1.5\n  yaw_pid_kd = 0.3\n  yaw_pid_ki = 0.5\n  \
         yaw_pid_integral_limit = 0.3\n  speed_pid_kp = 1.0\n  speed_pid_kd = 0.0\n  \
         speed_pid_ki = 0.0\n  speed_pid_integral_limit = 0.07\n  \
         maxrudder = 100\n  maxthrust = 100\n  depth_control = false\n}}\n",
        d.turn_rate,
        d.turn_spd_loss,
        d.max_acceleration,
        d.max_deceleration,
        d.max_speed,
        d.max_rudder_degs_per_sec,
        d.rotate_speed,
        d.drift_x,
        d.drift_y,
        d.buoyancy_rate,
        d.max_depth_rate,
        d.max_depth_rate_speed,
        d.water_depth,
    )
}

/// `--interface`.
pub fn interface_text() -> String {
    format!(
        "uSimMarineV22 (mmocic sim): vehicle simulator\n\n\
         SUBSCRIPTIONS:\n  {}\n  (DESIRED_HEADING/SPEED/DEPTH, SPEED_FACTOR, MOOS_MANUAL_OVERRIDE with an \
         embedded PID; DESIRED_THRUST/RUDDER without)\n\n\
         PUBLICATIONS (every second iteration; <P> = prefix, default USM):\n  \
         <P>_X, <P>_Y, <P>_HEADING, <P>_SPEED, <P>_DEPTH, <P>_HEADING_OVER_GROUND,\n  \
         <P>_SPEED_OVER_GROUND (double)\n  \
         <P>_LAT, <P>_LONG (double): with LatOrigin/LongOrigin\n  \
         <P>_ALTITUDE (double): with default_water_depth\n  \
         <P>_YAW, <P>_PITCH, <P>_Z (double): with depth_control\n  \
         USIMMARINEV22_STATUS (string): harness status every 2 s\n",
        SUBSCRIPTIONS.join(", ")
    )
}
