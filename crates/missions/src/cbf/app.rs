//! The pCBF MOOS app on moos-bridge's sans-IO harness.
//!
//! Interface (mmocic.md §1 table and §14.2):
//! * subscribes `NAV_X`, `NAV_Y`, `NAV_HEADING`, `NAV_SPEED`, the pre-CBF inputs
//!   `<channel><preCBF_varname_postfix>` of `control_constraints` (deployed:
//!   `DESIRED_RUDDER_PRECBF`, `DESIRED_THRUST_PRECBF`) and `NODE_REPORT` (the other vehicles);
//! * publishes, every iteration, the channels themselves (`DESIRED_RUDDER`, `DESIRED_THRUST`,
//!   in `control_constraints` order) and `VIEW_CIRCLE` (the safety circle of the own look-ahead
//!   point, once the own state is known).
//!
//! Per iteration: a stale or incomplete pre-CBF input (older than `own_control_stale_thresh`,
//! or the two channels further apart than `input_window_size`) makes every output 0, as the
//! deployed configuration's comment says. Contacts older than `stale_thresh` are ignored.

use std::collections::BTreeMap;

use behaviors::node_record::NodeRecord;
use mission_files::config::extract;
use moos_bridge::app::{AppError, MoosApp, Posting, ProcessConfig, Subscription};
use moos_bridge::codec::Message;

use super::config::{CbfConfig, Channel};
use super::filter::{CbfFilter, ControlInput, EgoState, FilterStatus, OtherVehicle};

/// The own-state variables, in the order of `CbfApp::nav`.
pub const NAV_VARS: [&str; 4] = ["NAV_X", "NAV_Y", "NAV_HEADING", "NAV_SPEED"];
/// Where the other vehicles' states come from.
pub const NODE_REPORT: &str = "NODE_REPORT";
/// The visual.
pub const VIEW_CIRCLE: &str = "VIEW_CIRCLE";

/// What the last iteration did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CbfAppStatus {
    /// Not iterated yet.
    Idle,
    /// Pre-CBF input missing, stale, or its channels not within `input_window_size`: outputs 0.
    StaleInput,
    /// Own NAV_* missing, stale, or not within `state_window_size`: outputs 0 (our reading: the
    /// filter cannot be evaluated without the own state, and stopping is the safe side).
    StaleOwnState,
    /// The filter ran.
    Filtered(FilterStatus),
}

#[derive(Debug, Clone, Copy)]
struct Contact {
    x: f64,
    y: f64,
    heading: f64,
    time: f64,
}

/// pCBF as a [`MoosApp`].
pub struct CbfApp {
    own_name: Option<String>,
    cfg: CbfConfig,
    filter: Option<CbfFilter>,
    nav: [Option<(f64, f64)>; 4],
    /// (value, time) of the thrust and rudder inputs.
    inputs: [Option<(f64, f64)>; 2],
    input_vars: [String; 2],
    contacts: BTreeMap<String, Contact>,
    others: Vec<OtherVehicle>,
    status: CbfAppStatus,
    counts: [u64; 4],
    bad_reports: u64,
}

impl CbfApp {
    /// An app for the vehicle `own_name` (the community name: its own node reports, should they
    /// come back through the shore, are skipped).
    pub fn new(own_name: Option<String>) -> Self {
        let cfg = CbfConfig::default();
        CbfApp {
            own_name,
            input_vars: [cfg.input_var(Channel::Thrust), cfg.input_var(Channel::Rudder)],
            cfg,
            filter: None,
            nav: [None; 4],
            inputs: [None; 2],
            contacts: BTreeMap::new(),
            others: Vec::with_capacity(16),
            status: CbfAppStatus::Idle,
            counts: [0; 4],
            bad_reports: 0,
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &CbfConfig {
        &self.cfg
    }

    /// What the last iteration did.
    pub fn status(&self) -> CbfAppStatus {
        self.status
    }

    /// Iterations that ended in pass-through, filtered, best-effort, solver failure.
    pub fn counts(&self) -> [u64; 4] {
        self.counts
    }

    /// Node reports that could not be used (unparsable or without x, y, heading).
    pub fn bad_reports(&self) -> u64 {
        self.bad_reports
    }

    fn zeros(&self) -> Vec<Posting> {
        self.cfg
            .control_constraints
            .order
            .iter()
            .map(|c| Posting::notify(self.cfg.control_constraints.channel(*c).name.clone(), 0.0))
            .collect()
    }

    fn own_state(&self, now: f64) -> Option<EgoState> {
        let mut t_min = f64::INFINITY;
        let mut t_max = f64::NEG_INFINITY;
        let mut v = [0.0; 4];
        for (k, slot) in self.nav.iter().enumerate() {
            let (val, t) = (*slot)?;
            v[k] = val;
            t_min = t_min.min(t);
            t_max = t_max.max(t);
        }
        // Deviation/inference: `stale_thresh` is documented for contact information; we apply it
        // to the own NAV_* too (a frozen own position would make the filter meaningless).
        if t_max - t_min > self.cfg.state_window_size || now - t_min > self.cfg.stale_thresh {
            return None;
        }
        Some(EgoState { x: v[0], y: v[1], heading: v[2] })
    }

    fn own_input(&self, now: f64) -> Option<ControlInput> {
        let (thrust, t1) = self.inputs[0]?;
        let (rudder, t2) = self.inputs[1]?;
        if (t1 - t2).abs() > self.cfg.input_window_size
            || now - t1.min(t2) > self.cfg.own_control_stale_thresh
        {
            return None;
        }
        Some(ControlInput { thrust, rudder })
    }

    fn handle_node_report(&mut self, m: &Message) {
        let Ok(text) = std::str::from_utf8(&m.sval) else {
            self.bad_reports += 1;
            tracing::warn!("pCBF: NODE_REPORT is not UTF-8 text");
            return;
        };
        let rec = match NodeRecord::parse(text) {
            Ok(r) => r,
            Err(e) => {
                self.bad_reports += 1;
                tracing::warn!(error = %e, "pCBF: unparsable NODE_REPORT");
                return;
            }
        };
        if self.own_name.as_deref().is_some_and(|n| n.eq_ignore_ascii_case(&rec.name)) {
            return;
        }
        let (Some(x), Some(y), Some(heading)) = (rec.x, rec.y, rec.heading) else {
            self.bad_reports += 1;
            tracing::warn!(name = %rec.name, "pCBF: NODE_REPORT without X, Y and HDG");
            return;
        };
        if !(x.is_finite() && y.is_finite() && heading.is_finite()) || rec.name.is_empty() {
            self.bad_reports += 1;
            return;
        }
        // The record's own time stamp when it has one (how old the information is), else the
        // mail's.
        let time = rec.time.filter(|t| t.is_finite()).unwrap_or(m.time);
        self.contacts.insert(rec.name.to_ascii_lowercase(), Contact { x, y, heading, time });
    }

    fn circle(&self, ego: &EgoState, filter: &CbfFilter) -> Posting {
        let (px, py) = filter.lookahead(ego.x, ego.y, ego.heading);
        let color = match self.status {
            CbfAppStatus::Filtered(FilterStatus::PassThrough) => "green",
            CbfAppStatus::Filtered(FilterStatus::Filtered { .. }) => "yellow",
            _ => "red",
        };
        let label = format!("cbf_{}", self.own_name.as_deref().unwrap_or("ownship"));
        // Deviation: pCBF's exact visual spec is unknown; this is a valid XYCircle spec.
        Posting::notify(
            VIEW_CIRCLE,
            format!(
                "x={},y={},radius={},label={label},edge_color={color},vertex_size=0",
                fmt2(px),
                fmt2(py),
                fmt2(self.cfg.safety_radius)
            ),
        )
    }
}

/// Two decimals, trailing zeros dropped (MOOS-IvP's `doubleToStringX(v, 2)`).
pub(crate) fn fmt2(v: f64) -> String {
    mission_files::mbutils::double_to_string_x(v, 2)
}

impl MoosApp for CbfApp {
    fn on_startup(&mut self, cfg: &ProcessConfig) -> Result<(), AppError> {
        let ex = extract::<CbfConfig>(cfg).map_err(|e| AppError::config_plain(e.to_string()))?;
        for w in &ex.warnings {
            tracing::warn!("{w}");
        }
        let c = ex.value;
        if c.share_control_inputs {
            // Deviation: pCBF's variables for shared inputs are not known (the predecessor used
            // <AGENT>_DESIRED_THRUST/RUDDER); refusing beats silently using the worst case.
            let at = cfg.get("share_control_inputs").map(|e| format!("{}: ", e.value_location));
            return Err(AppError::Config {
                location: at.unwrap_or_default(),
                message: "share_control_inputs = true is not supported (the variables carrying \
                          the other vehicles' inputs are unknown); use false (worst case)"
                    .into(),
            });
        }
        let filter =
            CbfFilter::new(c.clone()).map_err(|e| AppError::config_plain(e.to_string()))?;
        self.input_vars = [c.input_var(Channel::Thrust), c.input_var(Channel::Rudder)];
        self.cfg = c;
        self.filter = Some(filter);
        Ok(())
    }

    fn registrations(&self) -> Vec<Subscription> {
        let mut v: Vec<Subscription> =
            NAV_VARS.iter().map(|n| Subscription::var(*n, 0.0)).collect();
        for c in self.cfg.control_constraints.order {
            v.push(Subscription::var(self.cfg.input_var(c), 0.0));
        }
        v.push(Subscription::var(NODE_REPORT, 0.0));
        v
    }

    fn on_new_mail(&mut self, mail: &[Message], _now: f64) -> Vec<Posting> {
        for m in mail {
            let Ok(key) = std::str::from_utf8(&m.key) else { continue };
            if let Some(k) = NAV_VARS.iter().position(|n| *n == key) {
                if m.dval.is_finite() {
                    self.nav[k] = Some((m.dval, m.time));
                }
            } else if key == self.input_vars[0] {
                if m.dval.is_finite() {
                    self.inputs[0] = Some((m.dval, m.time));
                }
            } else if key == self.input_vars[1] {
                if m.dval.is_finite() {
                    self.inputs[1] = Some((m.dval, m.time));
                }
            } else if key == NODE_REPORT {
                self.handle_node_report(m);
            }
        }
        Vec::new()
    }

    fn iterate(&mut self, now: f64) -> Vec<Posting> {
        // Forget contacts long gone (bounded memory); they would be ignored anyway.
        let keep = 10.0 * self.cfg.stale_thresh.max(1.0);
        self.contacts.retain(|_, c| now - c.time <= keep);
        let Some(mut filter) = self.filter.take() else {
            // on_startup did not run: nothing is configured, publish nothing.
            return Vec::new();
        };
        let ego = self.own_state(now);
        let out = match (self.own_input(now), ego) {
            (None, _) => {
                self.status = CbfAppStatus::StaleInput;
                self.zeros()
            }
            (Some(_), None) => {
                self.status = CbfAppStatus::StaleOwnState;
                self.zeros()
            }
            (Some(nominal), Some(ego)) => {
                self.others.clear();
                let stale = self.cfg.stale_thresh;
                self.others.extend(
                    self.contacts
                        .values()
                        .filter(|c| now - c.time <= stale)
                        .map(|c| OtherVehicle::new(c.x, c.y, c.heading)),
                );
                match filter.filter(&ego, nominal, &self.others) {
                    Ok(r) => {
                        self.status = CbfAppStatus::Filtered(r.status);
                        let idx = match r.status {
                            FilterStatus::PassThrough => 0,
                            FilterStatus::Filtered { .. } => 1,
                            FilterStatus::BestEffort { max_violation } => {
                                tracing::warn!(
                                    max_violation,
                                    "pCBF: QP infeasible, best-effort input published"
                                );
                                2
                            }
                            FilterStatus::SolverFailed => {
                                tracing::error!("pCBF: solver failed, zero control published");
                                3
                            }
                        };
                        self.counts[idx] += 1;
                        if self.cfg.debug_verbose {
                            tracing::debug!(?r, "pCBF iteration");
                        }
                        self.cfg
                            .control_constraints
                            .order
                            .iter()
                            .map(|c| {
                                let v = match c {
                                    Channel::Thrust => r.control.thrust,
                                    Channel::Rudder => r.control.rudder,
                                };
                                Posting::notify(
                                    self.cfg.control_constraints.channel(*c).name.clone(),
                                    v,
                                )
                            })
                            .collect()
                    }
                    Err(e) => {
                        // Unreachable with finite mail values (checked on receipt); stop safely.
                        tracing::error!(error = %e, "pCBF: filter refused its input");
                        self.status = CbfAppStatus::Filtered(FilterStatus::SolverFailed);
                        self.zeros()
                    }
                }
            }
        };
        let mut out = out;
        if let Some(ego) = ego {
            out.push(self.circle(&ego, &filter));
        }
        self.filter = Some(filter);
        out
    }
}

/// `--example`: the complete block with the defaults.
pub fn example_block() -> String {
    let d = CbfConfig::default();
    format!(
        "ProcessConfig = pCBF\n{{\n  AppTick   = 8\n  CommsTick = 8\n\n  \
         safety_radius = {}          // m, between look-ahead points\n  \
         delta = {}                  // alpha(h) = delta * h\n  \
         gamma = {}                  // look-ahead (linearisation) distance, m\n  \
         flip_rudder = {}         // positive rudder turns to starboard\n  \
         stale_thresh = {}           // s, contact information older than this is ignored\n  \
         own_control_stale_thresh = {} // s, older pre-CBF input => all outputs 0\n  \
         state_window_size = {}      // s, NAV_X/Y/HEADING/SPEED must lie within it\n  \
         input_window_size = {}      // s, the pre-CBF inputs must lie within it\n  \
         debug_verbose = {}\n  \
         preCBF_varname_postfix = {}\n  \
         control_constraints = {}\n               \
         // <name>=<min>:<max>;<gain>, bounds may be INF; velocity = value / gain\n  \
         ignore_adversarial_agents = {}\n  \
         share_control_inputs = {}    // true is not supported by this build\n  \
         max_adversary_speed = {}    // m/s\n  \
         max_adversary_yaw_rate = {} // rad/s\n\n  \
         app_logging = log\n}}\n",
        fmtf(d.safety_radius),
        fmtf(d.delta),
        fmtf(d.gamma),
        d.flip_rudder,
        fmtf(d.stale_thresh),
        fmtf(d.own_control_stale_thresh),
        fmtf(d.state_window_size),
        fmtf(d.input_window_size),
        d.debug_verbose,
        d.precbf_varname_postfix,
        d.control_constraints.spec(),
        d.ignore_adversarial_agents,
        d.share_control_inputs,
        fmtf(d.max_adversary_speed),
        fmtf(d.max_adversary_yaw_rate),
    )
}

fn fmtf(v: f64) -> String {
    format!("{v:?}")
}

/// `--interface`: what the app subscribes to and publishes (deployed names).
pub fn interface_text() -> String {
    let d = CbfConfig::default();
    let inputs =
        d.control_constraints.order.iter().map(|c| d.input_var(*c)).collect::<Vec<_>>().join(", ");
    let outputs = d
        .control_constraints
        .order
        .iter()
        .map(|c| d.control_constraints.channel(*c).name.clone())
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "pCBF (mmocic cbf): control-barrier-function safety filter\n\n\
         SUBSCRIPTIONS:\n  NAV_X, NAV_Y, NAV_HEADING, NAV_SPEED (double): own state\n  \
         {inputs} (double): nominal control (<control_constraints name><preCBF_varname_postfix>)\n  \
         NODE_REPORT (string): the other vehicles' node records\n\n\
         PUBLICATIONS:\n  {outputs} (double): filtered control, every iteration (0 when the \
         nominal input is stale)\n  VIEW_CIRCLE (string): safety circle around the own \
         look-ahead point\n  PCBF_STATUS (string): harness status every 2 s\n"
    )
}
