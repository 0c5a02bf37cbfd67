//! World models (vehicle simulator, rescue, contacts, comms, collisions), the CBF safety filter,
//! the in-process mission runner and the MOOS apps built on them.
