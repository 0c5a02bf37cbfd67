//! BHV_MaxReading (EverardoG/moos-ivp-learn `lib_BHV_max_reading`, mmocic.md §6): head for the
//! centre of the sector with the highest reading (over all values of SECTOR_SENSOR_READING,
//! first on ties) at the configured `speed` (default 0.2), with the same coupled objective as
//! BHV_Neural_Network. Parameter: `speed`. Info variables: `NAV_X`, `NAV_Y`, `NAV_HEADING`,
//! `SECTOR_SENSOR_READING`.

use ivp_functions::IvPFunction;

use super::follow_com::{read_heading, read_sensor};
use super::nn::{require_course_speed, sensor_objective};
use crate::behavior::{parse_f64, Behavior, BehaviorCore, HelmContext, ParamError};
use crate::follow_com::max_reading_decision;
use crate::registry::Registry;

/// The `.bhv` type name.
pub const KIND: &str = "BHV_MaxReading";

/// Register [`MaxReadingBhv`] under [`KIND`].
pub fn register(reg: &mut Registry) {
    reg.register(KIND, |core| Box::new(MaxReadingBhv::new(core)));
}

/// BHV_MaxReading.
pub struct MaxReadingBhv {
    core: BehaviorCore,
    speed: f64,
}

impl MaxReadingBhv {
    /// A behavior around `core` (speed 0.2).
    pub fn new(mut core: BehaviorCore) -> Self {
        let _ = core.set_name("defaultname");
        core.narrow_to_course_speed();
        core.add_info_vars("NAV_X, NAV_Y, NAV_HEADING", false);
        core.add_info_vars("SECTOR_SENSOR_READING", false);
        MaxReadingBhv { core, speed: 0.2 }
    }
}

impl Behavior for MaxReadingBhv {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        match param {
            "speed" => self.speed = parse_f64(param, value)?,
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn check_config(&self) -> Result<(), crate::behavior::ConfigError> {
        require_course_speed(KIND, &self.core.domain)
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        // The authors' event text (copied from FollowCOM in their code).
        self.core.post_event("Running onRunState() in FollowCOM");
        let readings = read_sensor(&mut self.core, ctx)?;
        self.core.post_event("Got the sensor readings.");
        let heading = read_heading(&mut self.core, ctx)?;
        self.core.post_event("Got the heading.");
        let d = max_reading_decision(&readings, heading, self.speed).ok()?;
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
