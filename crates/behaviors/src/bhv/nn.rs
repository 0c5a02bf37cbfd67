//! BHV_Neural_Network (EverardoG/moos-ivp-learn `lib_BHV_neural_network`, mmocic.md §4–§5).
//!
//! Parameters (case-insensitive): `csv_directory` (path of **one** network CSV file, despite the
//! name), `swimmer_sectors`, `vehicle_sectors`, `sense_vehicles`, plus the common ones.
//! Info variables: `NAV_HEADING`, `SECTOR_SENSOR_READING`.
//!
//! Every run iteration: parse SECTOR_SENSOR_READING (exactly the expected number of values),
//! read NAV_HEADING, forward the network (tanh on every layer, output scaling of §4) to get the
//! desired speed and relative heading, and build the coupled objective of §5
//! ([`sensor_objective`]): course ZAIC_PEAK (wrap) + speed ZAIC_PEAK coupled 50/50, pwt = `pwt`.
//!
//! Postings as the original: `BHV_EVENT`s along the iteration and while loading the network
//! (after all parameters are set, and again after each accepted update), `BHV_WARNING` when the
//! reading or the heading is missing / malformed or the network file is missing, unreadable or
//! of the wrong input size, `BHV_ERROR` when the network refuses its structure, weights or
//! bounds; in every failure case no function. A load failure is sticky, as in the original.
//! Relative `csv_directory` paths are relative to the helm's working directory (or to the base
//! directory given to [`register`]).
//!
//! The network comes from a [`NetworkSource`]: the authors' file (`csv_directory`), or a
//! network given in memory (a trainer's team, `missions::runner::Policy::Networks`), which
//! skips the file and steers identically to the same network read from a file.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ivp_functions::builders::{couple, BuildError, ZaicPeak};
use ivp_functions::{IvPDomain, IvPFunction};

use crate::behavior::{
    parse_f64, parse_flag_bool, Behavior, BehaviorCore, ConfigError, HelmContext, ParamError,
};
use crate::follow_com::{NeuralPolicy, SensorLayout};
use crate::geom::angle360;
use crate::network::{weight_count, Network};
use crate::registry::Registry;
use crate::util::parse_number;

/// The `.bhv` type name.
pub const KIND: &str = "BHV_Neural_Network";

/// Register [`NeuralNetworkBhv`] under [`KIND`]; relative `csv_directory` paths are resolved
/// against `base_dir` when given (else against the process working directory, as the
/// original's `fileBuffer`).
pub fn register(reg: &mut Registry, base_dir: Option<PathBuf>) {
    reg.register(KIND, move |core| Box::new(NeuralNetworkBhv::new(core, base_dir.clone())));
}

/// The objective shared by BHV_Neural_Network, BHV_FollowCOM and BHV_MaxReading
/// (mmocic.md §5.1–5.3): course ZAIC_PEAK (summit `course`, peak width 10, base width 10,
/// utilities 20..100, summit delta 60, value wrap) coupled 50/50 with a speed ZAIC_PEAK (summit
/// `speed`, peak width 0.1, base width 0.1, utilities 20..100, summit delta 60), normalized to
/// [0, 100], with priority weight `pwt`. Setters are called in the authors' order.
pub fn sensor_objective(
    domain: &IvPDomain,
    course: f64,
    speed: f64,
    pwt: f64,
) -> Result<IvPFunction, BuildError> {
    let mut crs = ZaicPeak::new(domain, "course")?;
    crs.set_summit(course, 0)?;
    crs.set_peak_width(10.0, 0)?;
    crs.set_base_width(10.0, 0)?;
    crs.set_min_max_util(20.0, 100.0, 0)?;
    crs.set_summit_delta(60.0, 0)?;
    crs.set_value_wrap(true);
    let mut spd = ZaicPeak::new(domain, "speed")?;
    spd.set_summit(speed, 0)?;
    spd.set_peak_width(0.1, 0)?;
    spd.set_base_width(0.1, 0)?;
    spd.set_min_max_util(20.0, 100.0, 0)?;
    spd.set_summit_delta(60.0, 0)?;
    let spd_f = spd.extract()?;
    let crs_f = crs.extract()?;
    Ok(couple(crs_f, spd_f, 50.0, 50.0)?.with_pwt(pwt))
}

/// Parse a SECTOR_SENSOR_READING string as the authors do (`parseString(s, ',')` then
/// `setDoubleOnString` per field, MOOS number rules). `Err((index, field))` for the first bad
/// field.
pub fn parse_reading(s: &str) -> Result<Vec<f64>, (usize, String)> {
    s.split(',')
        .enumerate()
        .map(|(i, f)| parse_number(f.trim()).ok_or_else(|| (i, f.to_string())))
        .collect()
}

/// Deviation (shared by BHV_Neural_Network, BHV_FollowCOM and BHV_MaxReading): the original
/// builds nothing without a course/speed domain; we refuse such a configuration.
pub(crate) fn require_course_speed(
    kind: &'static str,
    domain: &IvPDomain,
) -> Result<(), ConfigError> {
    if domain.index_of("course").is_some() && domain.index_of("speed").is_some() {
        Ok(())
    } else {
        Err(ConfigError::NeedsCourseSpeed { kind, domain: "a helm domain" })
    }
}

/// Parse an integer sector count the way the original does (`(int)atof(val)`), but refusing
/// non-numbers and negatives with a typed error.
pub(crate) fn parse_sectors(param: &str, value: &str) -> Result<usize, ParamError> {
    let v = parse_f64(param, value)?;
    // Deviation: the original's atof accepts any text (garbage -> 0) and negative counts;
    // we refuse them so a typo is reported at build time.
    if !(0.0..=1.0e6).contains(&v) {
        return Err(ParamError::bad(param, value, "must be a non-negative sector count"));
    }
    Ok(v.trunc() as usize)
}

/// Where a [`NeuralNetworkBhv`] gets its network.
#[derive(Debug, Clone)]
pub enum NetworkSource {
    /// The authors' CSV file named by `csv_directory`, a relative path resolved against the
    /// base directory when given (else the working directory).
    File {
        /// The directory relative paths are taken from.
        base_dir: Option<PathBuf>,
    },
    /// A network given in memory (`csv_directory` is accepted and ignored).
    ///
    /// Deviation (not observable in a MOOS mission, which always reads a file): a network in
    /// memory posts none of the authors' progress `BHV_EVENT`s ("Running onRunState() in
    /// NeuralNetwork", "Ran forward propogation ...", one per tick), and a missing or
    /// malformed reading or heading returns no function without the authors' extra warning;
    /// the trainer's runs (and their pinned digests) are these quiet ones.
    Memory(Arc<Network>),
}

/// The lines of a text file as MOOS `fileBuffer` returns them (`None` if unreadable).
fn read_lines(path: &Path) -> Option<Vec<String>> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(text.lines().map(str::to_string).collect())
}

/// The authors' `setVecDoubleOnString`: split at commas, every field a MOOS number (blank
/// ends, including a CR, allowed). `Err` carries their "Bad reading in index" text.
fn parse_vec(line: &str) -> Result<Vec<f64>, String> {
    line.split(',')
        .enumerate()
        .map(|(i, f)| {
            parse_number(f.trim_matches(|c| matches!(c, ' ' | '\t' | '\r' | '\n' | '\0')))
                .ok_or_else(|| format!("Bad reading in index: i={i}, val={f}"))
        })
        .collect()
}

fn missing_or(r: Option<Result<(), String>>, what: &str) -> String {
    match r {
        Some(Err(w)) => w,
        _ => format!("The file has no {what} line."),
    }
}

/// C++ `std::to_string(double)` (`%f`) of each value, each followed by a blank.
fn to_string_list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:.6} ")).collect()
}

/// The network's own checks (the original's `NeuralNetwork::initialize`), with its messages.
fn build_network(
    structure: &[i64],
    weights: Vec<f64>,
    bounds_flat: &[f64],
) -> Result<Network, String> {
    if structure.len() < 3 {
        return Err(
            "Network structure must have at least an input, hidden, and output layer.".into()
        );
    }
    // Deviation: the original accepts negative or zero layer sizes (and then computes
    // nonsense or crashes); we refuse them.
    if structure.iter().any(|&n| n <= 0) {
        return Err("Network structure entries must be positive layer sizes.".into());
    }
    let st: Vec<usize> = structure.iter().map(|&n| n as usize).collect();
    let need = weight_count(&st);
    if weights.len() < need {
        return Err("Insufficient weights provided for the network structure.".into());
    }
    if weights.len() > need {
        return Err("Extra weights provided beyond the network structure.".into());
    }
    let outputs = st[st.len() - 1];
    // reshapeVector2D yields no rows on a size mismatch; the network then refuses the bounds.
    if bounds_flat.len() != 2 * outputs {
        return Err("Bounds size must match the number of outputs in the final layer.".into());
    }
    let bounds: Vec<[f64; 2]> = bounds_flat.chunks(2).map(|c| [c[0], c[1]]).collect();
    Network::new(&st, weights, bounds).map_err(|e| e.to_string())
}

/// BHV_Neural_Network.
pub struct NeuralNetworkBhv {
    core: BehaviorCore,
    source: NetworkSource,
    csv_directory: String,
    layout: SensorLayout,
    policy: Option<NeuralPolicy>,
    init_failed: bool,
    /// The first load failure, naming the file ([`Behavior::init_error`]).
    init_error: Option<String>,
    /// Last decision (speed, relative heading, course) for inspection.
    last: Option<(f64, f64, f64)>,
}

impl NeuralNetworkBhv {
    /// A behavior around `core` reading its network file (`csv_directory`) relative to
    /// `base_dir` (default sectors 0/0, sense_vehicles false, as the original).
    pub fn new(core: BehaviorCore, base_dir: Option<PathBuf>) -> Self {
        Self::with_source(core, NetworkSource::File { base_dir })
    }

    /// A behavior around `core` steering with `network`, given in memory.
    pub fn with_network(core: BehaviorCore, network: Arc<Network>) -> Self {
        Self::with_source(core, NetworkSource::Memory(network))
    }

    /// A behavior around `core` with its network from `source`.
    pub fn with_source(mut core: BehaviorCore, source: NetworkSource) -> Self {
        let _ = core.set_name("defaultname");
        core.narrow_to_course_speed();
        core.add_info_vars("NAV_HEADING", false);
        core.add_info_vars("SECTOR_SENSOR_READING", false);
        NeuralNetworkBhv {
            core,
            source,
            csv_directory: String::new(),
            layout: SensorLayout { swimmer_sectors: 0, vehicle_sectors: 0, sense_vehicles: false },
            policy: None,
            init_failed: false,
            init_error: None,
            last: None,
        }
    }

    /// The loaded policy (after the parameters were completed), if loading succeeded.
    pub fn policy(&self) -> Option<&NeuralPolicy> {
        self.policy.as_ref()
    }

    /// The last decision `(speed, delta_heading, course)`.
    pub fn last_decision(&self) -> Option<(f64, f64, f64)> {
        self.last
    }

    fn csv_path(&self, base_dir: Option<&Path>) -> PathBuf {
        // The one rule (mission_files::paths): relative to the base directory (the mission
        // file's folder) when given, else to the working directory.
        mission_files::paths::resolve_in(base_dir, Path::new(&self.csv_directory))
    }

    /// Whether the authors' progress events and extra warnings are posted (a file source).
    fn chatty(&self) -> bool {
        matches!(self.source, NetworkSource::File { .. })
    }

    fn event(&mut self, msg: &str) {
        if self.chatty() {
            self.core.post_event(msg);
        }
    }

    /// Build the policy from the in-memory `network` (`onSetParamComplete` without the file).
    fn load_memory(&mut self, network: &Network) {
        match NeuralPolicy::new(network.clone(), self.layout) {
            Ok(p) => self.policy = Some(p),
            Err(e) => {
                tracing::warn!(error = %e, "in-memory network does not fit the sensor layout");
                self.core.post_warning(&format!("Neural Network failed to initialize. {e}"));
                if self.init_error.is_none() {
                    self.init_error =
                        Some(format!("{KIND} {}: in-memory network: {e}", self.core.name()));
                }
            }
        }
    }

    /// Load the network (the original's `onSetParamComplete`), step by step with the
    /// original's postings: a missing/empty file, an unreadable line or an input-size mismatch
    /// is a `BHV_WARNING`; a structure/weights/bounds combination the network refuses is a
    /// `BHV_ERROR` ("Neural Network failed to initialize. ..."). A failure is sticky, as in the
    /// original (`m_initialization_failed` is never cleared); a later successful load (after an
    /// update) replaces the network but the behavior stays silent.
    fn load(&mut self, base_dir: Option<&Path>) {
        let path = self.csv_path(base_dir);
        let shown = self.csv_directory.clone();
        let lines = match read_lines(&path) {
            Some(l) if !l.is_empty() => l,
            _ => {
                tracing::warn!(file = %path.display(), "BHV_Neural_Network: network file not found or empty");
                self.core.post_warning(&format!("File not found, or empty: {shown}"));
                self.note_failure(&path, "network file not found, or empty");
                return;
            }
        };
        self.core.post_event("Csv file found.");
        let line = |i: usize| lines.get(i).map(String::as_str);
        // Deviation: the original indexes lines 1 and 2 without checking they exist
        // (undefined behavior on a short file); we report the missing line instead.
        let weights = match line(0).map(parse_vec) {
            Some(Ok(w)) => w,
            r => {
                let why = missing_or(r.map(|x| x.map(|_| ())), "weights");
                self.fail_warn(&format!(
                    "Failed to read neural network weights. Bad reading for line 0 of file: {shown}. {why}"
                ));
                return;
            }
        };
        self.core
            .post_event(&format!("Successfully read in weights: {}", to_string_list(&weights)));
        let structure_raw = match line(1).map(parse_vec) {
            Some(Ok(s)) => s,
            r => {
                let why = missing_or(r.map(|x| x.map(|_| ())), "structure");
                self.fail_warn(&format!(
                    "Failed to read neural network structure. Bad reading for line 1 of file: {shown}. {why}"
                ));
                return;
            }
        };
        // setIntOnString: a number, truncated toward zero.
        let structure_i: Vec<i64> = structure_raw.iter().map(|v| v.trunc() as i64).collect();
        let as_f: Vec<f64> = structure_i.iter().map(|v| *v as f64).collect();
        self.core.post_event(&format!("Successfully read in structure: {}", to_string_list(&as_f)));
        let expected = self.layout.expected_size();
        if let Some(&first) = structure_i.first() {
            if first != expected as i64 {
                self.fail_warn(&format!(
                    "Network input size mismatch. Network expects {first} inputs, but sensor configuration expects {expected} (swimmer_sectors={}, vehicle_sectors={}, sense_vehicles={})",
                    self.layout.swimmer_sectors, self.layout.vehicle_sectors, self.layout.sense_vehicles
                ));
                return;
            }
        }
        let bounds_flat = match line(2).map(parse_vec) {
            Some(Ok(b)) => b,
            r => {
                let why = missing_or(r.map(|x| x.map(|_| ())), "bounds");
                self.fail_warn(&format!(
                    "Failed to read neural network bounds. Bad reading for line 2 of file: {shown}. {why}"
                ));
                return;
            }
        };
        let vec_str = to_string_list(&bounds_flat);
        self.core.post_event(&format!("Successfully read in bounds: {vec_str}"));
        let outputs = structure_i.last().copied().unwrap_or(0);
        self.core.post_event(&format!("Reshaping vec {{{vec_str}}} into size ({outputs},2)"));
        match build_network(&structure_i, weights, &bounds_flat) {
            Ok(net) => match NeuralPolicy::new(net, self.layout) {
                Ok(p) => {
                    self.policy = Some(p);
                    self.core.post_event("Successfully initialized neural network.");
                }
                Err(e) => {
                    // Unreachable in practice: the input size was checked above.
                    self.fail_warn(&e.to_string());
                }
            },
            Err(why) => {
                tracing::warn!(file = %path.display(), error = %why, "BHV_Neural_Network: network not initialized");
                self.core.post_error(&format!("Neural Network failed to initialize. {why}"));
                self.note_failure(&path, &why);
            }
        }
    }

    fn fail_warn(&mut self, msg: &str) {
        tracing::warn!(behavior = self.core.name(), "BHV_Neural_Network: {msg}");
        self.core.post_warning(msg);
        let base_dir = match &self.source {
            NetworkSource::File { base_dir } => base_dir.clone(),
            NetworkSource::Memory(_) => None,
        };
        let path = self.csv_path(base_dir.as_deref());
        self.note_failure(&path, msg);
    }

    fn note_failure(&mut self, path: &Path, why: &str) {
        self.init_failed = true;
        if self.init_error.is_none() {
            self.init_error =
                Some(format!("{KIND} {}: network {}: {why}", self.core.name(), path.display()));
        }
    }

    fn sensor_readings(&mut self, ctx: &HelmContext<'_>) -> Option<Vec<f64>> {
        let chatty = self.chatty();
        let Some(s) = self.core.buffer_string(ctx.info, "SECTOR_SENSOR_READING") else {
            if chatty {
                self.core.post_warning("No ownship sensor info in info_buffer.");
            }
            return None;
        };
        let r = match parse_reading(&s) {
            Ok(r) => r,
            Err((i, f)) => {
                if chatty {
                    self.core.post_warning(&format!("Bad reading in index: i={i}, val={f}"));
                }
                return None;
            }
        };
        let expected = self.layout.expected_size();
        if r.len() != expected && !chatty {
            self.core.post_warning("Sensor reading size mismatch.");
            return None;
        }
        if r.len() != expected {
            self.core.post_warning(&format!(
                "Sensor reading size mismatch. Expected: {expected} (swimmer_sectors={}, vehicle_sectors={}, sense_vehicles={}), but received: {}",
                self.layout.swimmer_sectors,
                self.layout.vehicle_sectors,
                self.layout.sense_vehicles,
                r.len()
            ));
            return None;
        }
        Some(r)
    }
}

impl Behavior for NeuralNetworkBhv {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }

    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        match param {
            "csv_directory" => self.csv_directory = value.trim().to_string(),
            "swimmer_sectors" => self.layout.swimmer_sectors = parse_sectors(param, value)?,
            "vehicle_sectors" => self.layout.vehicle_sectors = parse_sectors(param, value)?,
            "sense_vehicles" => {
                self.layout.sense_vehicles =
                    parse_flag_bool(param, self.layout.sense_vehicles, value)?
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn check_config(&self) -> Result<(), ConfigError> {
        require_course_speed(KIND, &self.core.domain)
    }

    fn on_set_param_complete(&mut self, _ctx: &HelmContext<'_>) {
        match &self.source {
            NetworkSource::File { base_dir } => {
                let base_dir = base_dir.clone();
                self.load(base_dir.as_deref());
            }
            NetworkSource::Memory(net) => {
                let net = Arc::clone(net);
                self.load_memory(&net);
            }
        }
    }

    fn init_error(&self) -> Option<String> {
        self.init_error.clone()
    }

    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        self.event("Running onRunState() in NeuralNetwork");
        let readings = self.sensor_readings(ctx)?;
        self.event("Got the sensor readings.");
        let Some(heading) = self.core.buffer_double(ctx.info, "NAV_HEADING") else {
            if self.chatty() {
                self.core.post_warning("No ownship sensor info in info_buffer.");
            }
            return None;
        };
        self.event("Got the heading.");
        if self.init_failed {
            self.core.post_warning("Cannot initialize - previous initialization failure detected.");
            return None;
        }
        let policy = self.policy.as_ref()?;
        let d = match policy.decide(&readings, heading) {
            Ok(d) => d,
            Err(e) => {
                self.core.post_warning(&e.to_string());
                return None;
            }
        };
        self.last = Some((d.speed, d.delta_heading, d.course));
        if self.chatty() {
            self.core.post_event(&format!(
                "Ran forward propogation on neural network. Velocity: {:.6} | Heading: {:.6}",
                d.speed, d.delta_heading
            ));
        }
        let course = angle360(d.delta_heading + heading);
        match sensor_objective(&self.core.domain, course, d.speed, self.core.pwt()) {
            Ok(f) => {
                self.event("Built the IvP function.");
                Some(f)
            }
            Err(e) => {
                self.core.post_warning(&format!("ZAIC problems {e}"));
                None
            }
        }
    }
}
