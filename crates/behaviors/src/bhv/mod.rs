//! The mission's behaviors, registered by type name.

pub mod colregs;
pub mod contact;
pub mod follow_com;
pub mod max_reading;
pub mod nn;
pub mod opregion;
pub mod stationkeep;
pub mod waypoint;

use std::path::PathBuf;

use crate::registry::Registry;

/// Register every standard behavior type. Relative BHV_Neural_Network `csv_directory` paths
/// are read from the process working directory, as pHelmIvP does.
pub fn register_standard(reg: &mut Registry) {
    register_standard_in(reg, None);
}

/// [`register_standard`] with relative network file paths resolved against `base_dir` when
/// given (e.g. the mission directory of the `.moos` file the helm was started with).
pub fn register_standard_in(reg: &mut Registry, base_dir: Option<PathBuf>) {
    colregs::register(reg);
    nn::register(reg, base_dir);
    follow_com::register(reg);
    max_reading::register(reg);
    opregion::register(reg);
    stationkeep::register(reg);
    waypoint::register(reg);
}

/// A registry with every standard behavior type ([`register_standard`]).
pub fn standard_registry() -> Registry {
    let mut reg = Registry::new();
    register_standard(&mut reg);
    reg
}
