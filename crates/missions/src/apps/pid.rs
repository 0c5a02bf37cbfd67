//! pMarinePIDV22 (`mmocic pid`) and the PID keys uSimMarineV22 shares (sim.md §3).

use mission_files::config::{ConfigReader, FromProcessConfig};
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::Message;

use super::{boolean, key, num, read_config, MailProblems};
use crate::pid::{MarinePidApp, MarinePidPost, PidConfig, PidGains};

/// The original's name.
pub const MOOS_NAME: &str = "pMarinePIDV22";

/// Reads one `<prefix>_pid_{kp,kd,ki,integral_limit}` set; returns whether any key was given.
fn gains(r: &mut ConfigReader<'_>, prefix: &str, d: PidGains) -> (PidGains, bool) {
    let kp = r.f64(&format!("{prefix}_pid_kp"));
    let kd = r.f64(&format!("{prefix}_pid_kd"));
    let ki = r.f64(&format!("{prefix}_pid_ki"));
    let mut lim = r.f64(&format!("{prefix}_pid_integral_limit"));
    if lim.is_none() {
        lim = r.f64(&format!("{prefix}_pid_ki_limit"));
    }
    let any = kp.is_some() || kd.is_some() || ki.is_some() || lim.is_some();
    let g = PidGains {
        kp: kp.unwrap_or(d.kp),
        kd: kd.unwrap_or(d.kd),
        ki: ki.unwrap_or(d.ki),
        integral_limit: lim.unwrap_or(d.integral_limit),
    };
    (g, any)
}

/// The PIDEngine keys of a block (shared by pMarinePIDV22 and uSimMarineV22's embedded PID);
/// the flag tells whether any `yaw_pid_*` key is present (which embeds a PID in the sim).
pub fn read_pid_keys(r: &mut ConfigReader<'_>) -> (PidConfig, bool) {
    let d = PidConfig::default();
    let (yaw, any_yaw) = gains(r, "yaw", d.yaw);
    let (speed, _) = gains(r, "speed", d.speed);
    let (z_to_pitch, _) = gains(r, "z_to_pitch", d.z_to_pitch);
    let (pitch, _) = gains(r, "pitch", d.pitch);
    for k in ["heading_debug", "speed_debug", "depth_debug", "verbose"] {
        r.allow(k);
    }
    let cfg = PidConfig {
        yaw,
        speed,
        max_rudder: r.f64_or("maxrudder", d.max_rudder),
        max_thrust: r.f64_or("maxthrust", d.max_thrust),
        speed_factor: r.f64_or("speed_factor", d.speed_factor),
        depth_control: r.bool_or("depth_control", d.depth_control),
        z_to_pitch,
        pitch,
        max_pitch_deg: r.f64_or("maxpitch", d.max_pitch_deg),
        max_elevator: r.f64_or("maxelevator", d.max_elevator),
        simulation: r.bool_or("simulation", d.simulation),
        sim_instability: r.f64_in("sim_instability", d.sim_instability, 0.0..=100.0),
        tardy_helm_threshold: r.f64_or("tardy_helm_threshold", d.tardy_helm_threshold),
        tardy_nav_threshold: r.f64_or("tardy_nav_threshold", d.tardy_nav_threshold),
    };
    (cfg, any_yaw)
}

/// pMarinePIDV22's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct PidAppConfig {
    /// The engine.
    pub pid: PidConfig,
    /// `ignore_nav_yaw` (false).
    pub ignore_nav_yaw: bool,
    /// `active_start` (false): in control from the start instead of waiting for
    /// `MOOS_MANUAL_OVERRIDE = false`.
    pub active_start: bool,
}

impl FromProcessConfig for PidAppConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let (pid, _) = read_pid_keys(r);
        PidAppConfig {
            pid,
            ignore_nav_yaw: r.bool_or("ignore_nav_yaw", false),
            active_start: r.bool_or("active_start", false),
        }
    }
}

/// pMarinePIDV22 as a [`MoosApp`].
pub struct PidApp {
    app: Option<MarinePidApp>,
    depth_control: bool,
    problems: MailProblems,
}

impl Default for PidApp {
    fn default() -> Self {
        Self::new()
    }
}

impl PidApp {
    /// Unconfigured (configured in `on_startup`).
    pub fn new() -> Self {
        PidApp { app: None, depth_control: false, problems: MailProblems::default() }
    }

    /// The model, once configured.
    pub fn model(&self) -> Option<&MarinePidApp> {
        self.app.as_ref()
    }

    /// Unusable mail so far.
    pub fn problems(&self) -> &MailProblems {
        &self.problems
    }
}

const SUBSCRIPTIONS: &[&str] = &[
    "NAV_HEADING",
    "NAV_SPEED",
    "NAV_DEPTH",
    "NAV_PITCH",
    "NAV_YAW",
    "DESIRED_HEADING",
    "DESIRED_SPEED",
    "DESIRED_DEPTH",
    "MOOS_MANUAL_OVERIDE",
    "MOOS_MANUAL_OVERRIDE",
    "SPEED_FACTOR",
    "PID_THRUST_CAP",
];

impl MoosApp for PidApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let c: PidAppConfig = read_config(cfg)?;
        self.depth_control = c.pid.depth_control;
        let mut app = MarinePidApp::new(c.pid, c.ignore_nav_yaw);
        if c.active_start {
            app.engine_mut().set_override(false);
        }
        self.app = Some(app);
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        SUBSCRIPTIONS.iter().map(|v| Subscription::var(*v, 0.0)).collect()
    }

    fn on_new_mail(&mut self, mail: &[Message], _now: f64) -> Vec<Posting> {
        let Some(app) = self.app.as_mut() else { return Vec::new() };
        for m in mail {
            let k = key(m);
            if k.starts_with("MOOS_MANUAL_OVER") {
                match boolean(m) {
                    Some(v) => {
                        app.engine_mut().set_override(v);
                    }
                    None => self.problems.note(MOOS_NAME, k, "not a boolean"),
                }
                continue;
            }
            let Some(v) = num(m) else {
                self.problems.note(MOOS_NAME, k, "not a number");
                continue;
            };
            let e = app.engine_mut();
            match k {
                "NAV_HEADING" => e.set_current_heading(v),
                "NAV_SPEED" => e.set_current_speed(v),
                "NAV_DEPTH" => e.set_current_depth(v),
                "NAV_PITCH" => e.set_current_pitch(v),
                "NAV_YAW" => app.set_nav_yaw(v),
                "DESIRED_HEADING" => e.set_desired_heading(v),
                "DESIRED_SPEED" => e.set_desired_speed(v),
                "DESIRED_DEPTH" => e.set_desired_depth(v),
                "SPEED_FACTOR" => e.set_speed_factor(v),
                "PID_THRUST_CAP" => app.set_thrust_cap(v),
                _ => {}
            }
        }
        Vec::new()
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        let Some(app) = self.app.as_mut() else { return Vec::new() };
        let (rudder, thrust, elevator) = match app.iterate(now) {
            MarinePidPost::Actuate(o) => (o.rudder, o.thrust, o.elevator),
            MarinePidPost::AllStop => (0.0, 0.0, 0.0),
            MarinePidPost::Nothing => return Vec::new(),
        };
        let mut out = vec![
            Posting::notify("DESIRED_RUDDER", rudder),
            Posting::notify("DESIRED_THRUST", thrust),
        ];
        if self.depth_control {
            out.push(Posting::notify("DESIRED_ELEVATOR", elevator));
        }
        out
    }
}

/// `--example`.
pub fn example_block() -> String {
    "ProcessConfig = pMarinePIDV22\n{\n  AppTick   = 4\n  CommsTick = 4\n\n  \
     verbose       = true\n  depth_control = false      // default true\n  \
     active_start  = true\n  ignore_nav_yaw = false\n\n  \
     yaw_pid_kp             = 0.9\n  yaw_pid_kd             = 0.3\n  \
     yaw_pid_ki             = 0.3\n  yaw_pid_integral_limit = 0.3\n\n  \
     speed_pid_kp             = 1.0\n  speed_pid_kd             = 0.0\n  \
     speed_pid_ki             = 0.0\n  speed_pid_integral_limit = 0.07\n\n  \
     maxrudder  = 100\n  maxthrust  = 100\n  speed_factor = 0        // 0: PID speed control\n  \
     maxpitch = 15\n  maxelevator = 13\n  \
     simulation = false\n  sim_instability = 0\n  \
     tardy_helm_threshold = 2.0\n  tardy_nav_threshold  = 2.0\n}\n"
        .to_string()
}

/// `--interface`.
pub fn interface_text() -> String {
    format!(
        "pMarinePIDV22 (mmocic pid): heading/speed/depth PID\n\n\
         SUBSCRIPTIONS:\n  {}\n\n\
         PUBLICATIONS:\n  DESIRED_RUDDER, DESIRED_THRUST (double): every iteration while in control;\n  \
         zeros once on MOOS_MANUAL_OVERRIDE = true or stale input\n  \
         DESIRED_ELEVATOR (double): with depth_control\n  \
         PMARINEPIDV22_STATUS (string): harness status every 2 s\n",
        SUBSCRIPTIONS.join(", ")
    )
}
