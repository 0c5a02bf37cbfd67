//! pCBF, the control-barrier-function safety filter of the M300s (mmocic.md §14), sans IO.
//!
//! * [`filter`]: the QP (look-ahead unicycle, worst-case model of the other vehicles, input box,
//!   pass-through, best-effort fallback), solved with clarabel. The in-process mission runner
//!   calls [`CbfFilter::filter`] per vehicle per step.
//! * [`config`]: pCBF's parameters with their deployed values as defaults, validation.
//! * [`app`]: the MOOS app (what `mmocic cbf` runs on moos-bridge's harness).
//!
//! pCBF's source is not public; the formulation is the reconstruction of §14.3 (Usevitch's
//! public `CBF_SI_Unicycle` predecessor plus the deployed configuration). Deliberate choices
//! where neither says what pCBF does are marked "Deviation/inference" at the code.

pub mod app;
pub mod config;
pub mod filter;

pub use app::{CbfApp, CbfAppStatus};
pub use config::{CbfConfig, CbfConfigError, Channel, ChannelBox, ControlConstraints};
pub use filter::{
    heading_to_theta, CbfError, CbfFilter, ControlInput, EgoState, FilterOutput, FilterStatus,
    OtherVehicle,
};
