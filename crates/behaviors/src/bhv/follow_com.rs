//! BHV_FollowCOM, the authors' baseline (EverardoG/moos-ivp-learn `lib_BHV_follow_com`,
//! mmocic.md §6).
//!
//! Parameters: `speed` (default 0.2; the mission sets 1), `swimmer_sectors`, `vehicle_sectors`
//! (default 8), `sense_vehicles` (default false). Info variables: `NAV_X`, `NAV_Y`,
//! `NAV_HEADING`, `SECTOR_SENSOR_READING`. Each run iteration: the reading (validated against
//! the expected length, only the swimmer values used) gives the heading change toward the
//! reading-weighted sum of sector centre directions
//! ([`crate::follow_com::follow_com_decision`]); the objective is the same coupled course/speed
//! function as BHV_Neural_Network ([`super::nn::sensor_objective`]).

use ivp_functions::IvPFunction;

use super::nn::{parse_reading, parse_sectors, require_course_speed, sensor_objective};
use crate::behavior::{
    parse_f64, parse_flag_bool, Behavior, BehaviorCore, HelmContext, ParamError,
};
use crate::follow_com::{follow_com_decision, FollowComConfig};
use crate::registry::Registry;

/// The `.bhv` type name.
pub const KIND: &str = "BHV_FollowCOM";

/// Register [`FollowComBhv`] under [`KIND`].
pub fn register(reg: &mut Registry) {
    reg.register(KIND, |core| Box::new(FollowComBhv::new(core)));
}

/// Read and validate SECTOR_SENSOR_READING (shared by FollowCOM and MaxReading); posts the
/// authors' warnings and returns `None` when it is missing or malformed.
pub(crate) fn read_sensor(core: &mut BehaviorCore, ctx: &HelmContext<'_>) -> Option<Vec<f64>> {
    let Some(s) = core.buffer_string(ctx.info, "SECTOR_SENSOR_READING") else {
        core.post_warning("No ownship sensor info in info_buffer.");
        return None;
    };
    match parse_reading(&s) {
        Ok(r) => Some(r),
        Err((i, f)) => {
            core.post_warning(&format!("Bad reading in index: i={i}, val={f}"));
            None
        }
    }
}

/// Read NAV_HEADING with the authors' warning.
pub(crate) fn read_heading(core: &mut BehaviorCore, ctx: &HelmContext<'_>) -> Option<f64> {
    let h = core.buffer_double(ctx.info, "NAV_HEADING");
    if h.is_none() {
        core.post_warning("No ownship sensor info in info_buffer.");
    }
    h
}

/// BHV_FollowCOM.
pub struct FollowComBhv {
    core: BehaviorCore,
    cfg: FollowComConfig,
}

impl FollowComBhv {
    /// A behavior around `core` with the constructor defaults.
    pub fn new(mut core: BehaviorCore) -> Self {
        let _ = core.set_name("defaultname");
        core.narrow_to_course_speed();
        core.add_info_vars("NAV_X, NAV_Y, NAV_HEADING", false);
        core.add_info_vars("SECTOR_SENSOR_READING", false);
        FollowComBhv { core, cfg: FollowComConfig::default() }
    }

    /// The configuration.
    pub fn config(&self) -> &FollowComConfig {
        &self.cfg
    }
}

impl Behavior for FollowComBhv {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        match param {
            "speed" => self.cfg.speed = parse_f64(param, value)?,
            "swimmer_sectors" => self.cfg.swimmer_sectors = parse_sectors(param, value)?,
            "vehicle_sectors" => self.cfg.vehicle_sectors = parse_sectors(param, value)?,
            "sense_vehicles" => {
                self.cfg.sense_vehicles = parse_flag_bool(param, self.cfg.sense_vehicles, value)?
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn check_config(&self) -> Result<(), crate::behavior::ConfigError> {
        require_course_speed(KIND, &self.core.domain)
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        self.core.post_event("Running onRunState() in FollowCOM");
        let readings = read_sensor(&mut self.core, ctx)?;
        self.core.post_event("Got the sensor readings.");
        let heading = read_heading(&mut self.core, ctx)?;
        self.core.post_event("Got the heading.");
        let d = match follow_com_decision(&self.cfg, &readings, heading) {
            Ok(d) => d,
            Err(e) => {
                self.core.post_warning(&e.to_string());
                return None;
            }
        };
        self.core.post_event("Ran heading calculation.");
        match sensor_objective(&self.core.domain, d.course, d.speed, self.core.pwt()) {
            Ok(f) => {
                self.core.post_event("Built the IvP function.");
                Some(f)
            }
            Err(e) => {
                self.core.post_warning(&format!("ZAIC problems {e}"));
                None
            }
        }
    }
}
