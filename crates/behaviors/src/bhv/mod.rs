//! The mission's behaviors, registered by type name.

pub mod colregs;
pub mod contact;

use crate::registry::Registry;

/// Register every standard behavior type.
pub fn register_standard(reg: &mut Registry) {
    colregs::register(reg);
}
