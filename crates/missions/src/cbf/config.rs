//! pCBF's configuration (mmocic.md §14.2): parameter names as in the authors' `ProcessConfig =
//! pCBF` block, defaults = the values deployed on the M300s (pCBF's own compiled-in defaults are
//! not public; the deployed block is the only observable source).

use mission_files::config::{ConfigReader, FromProcessConfig};

/// One controlled channel of `control_constraints` (`NAME=MIN:MAX;GAIN`).
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelBox {
    /// The output variable (e.g. `DESIRED_THRUST`); the input is this plus the pre-CBF postfix.
    pub name: String,
    /// Lower bound in control units; `-inf` allowed (`-INF` or empty in the file).
    pub min: f64,
    /// Upper bound in control units; `inf` allowed (`INF` or empty in the file).
    pub max: f64,
    /// Control units per unit of velocity: forward speed (m/s) = value / gain for the thrust
    /// channel, yaw rate (rad/s) = ±value / gain for the rudder channel.
    pub gain: f64,
}

/// The two channels pCBF filters: forward (`…THRUST`) and turn (`…RUDDER`).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlConstraints {
    /// Forward channel (name ends in `THRUST`).
    pub thrust: ChannelBox,
    /// Turn channel (name ends in `RUDDER`).
    pub rudder: ChannelBox,
    /// Channel names in the order the configuration lists them (postings follow this order).
    pub order: [Channel; 2],
}

/// Which channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Forward speed.
    Thrust,
    /// Turn rate.
    Rudder,
}

impl ControlConstraints {
    /// The channel box of `c`.
    pub fn channel(&self, c: Channel) -> &ChannelBox {
        match c {
            Channel::Thrust => &self.thrust,
            Channel::Rudder => &self.rudder,
        }
    }

    /// The deployed value
    /// `DESIRED_RUDDER=-100.0:100.0;100.0,DESIRED_THRUST=0.0:100.0;50`.
    pub fn deployed() -> Self {
        ControlConstraints {
            rudder: ChannelBox {
                name: "DESIRED_RUDDER".into(),
                min: -100.0,
                max: 100.0,
                gain: 100.0,
            },
            thrust: ChannelBox { name: "DESIRED_THRUST".into(), min: 0.0, max: 100.0, gain: 50.0 },
            order: [Channel::Rudder, Channel::Thrust],
        }
    }

    /// Parse `NAME=MIN:MAX;GAIN,NAME=MIN:MAX;GAIN`. Bounds may be numbers, `INF`/`-INF` or empty
    /// (unbounded); exactly one name must end in `THRUST` and one in `RUDDER`.
    pub fn parse(text: &str) -> Result<Self, CbfConfigError> {
        let bad = |m: String| CbfConfigError::new("control_constraints", m);
        let mut thrust = None;
        let mut rudder = None;
        let mut order = Vec::new();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, rest) = item
                .split_once('=')
                .ok_or_else(|| bad(format!("'{item}' is not NAME=MIN:MAX;GAIN")))?;
            let name = name.trim().to_string();
            let (bounds, gain) =
                rest.split_once(';').ok_or_else(|| bad(format!("'{item}': missing ';GAIN'")))?;
            let (lo, hi) = bounds
                .split_once(':')
                .ok_or_else(|| bad(format!("'{item}': bounds are not MIN:MAX")))?;
            let bound = |s: &str, inf: f64| -> Result<f64, CbfConfigError> {
                let s = s.trim();
                if s.is_empty() || s.eq_ignore_ascii_case("inf") || s.eq_ignore_ascii_case("-inf") {
                    // pCBF's comment: "values can be doubles or INF for infinite"; the side decides the sign.
                    return Ok(inf);
                }
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(format!("'{item}': bound '{s}' is not a number or INF")))
            };
            let min = bound(lo, f64::NEG_INFINITY)?;
            let max = bound(hi, f64::INFINITY)?;
            if min > max {
                return Err(bad(format!("'{item}': min {min} > max {max}")));
            }
            let gain = gain
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|g| g.is_finite() && *g > 0.0)
                .ok_or_else(|| bad(format!("'{item}': gain '{}' must be > 0", gain.trim())))?;
            let b = ChannelBox { name: name.clone(), min, max, gain };
            let upper = name.to_ascii_uppercase();
            let (slot, ch) = if upper.ends_with("THRUST") {
                (&mut thrust, Channel::Thrust)
            } else if upper.ends_with("RUDDER") {
                (&mut rudder, Channel::Rudder)
            } else {
                return Err(bad(format!(
                    "'{name}': the simple unicycle CBF needs one channel ending in THRUST \
                     (forward speed) and one ending in RUDDER (turn rate)"
                )));
            };
            if slot.is_some() {
                return Err(bad(format!("'{name}': a second {ch:?} channel")));
            }
            *slot = Some(b);
            order.push(ch);
        }
        match (thrust, rudder) {
            (Some(thrust), Some(rudder)) => {
                Ok(ControlConstraints { thrust, rudder, order: [order[0], order[1]] })
            }
            _ => Err(bad("needs both a …THRUST and a …RUDDER channel".into())),
        }
    }

    /// The text form (as in the mission file).
    pub fn spec(&self) -> String {
        let one = |b: &ChannelBox| {
            let f = |v: f64| {
                if v == f64::INFINITY {
                    "INF".to_string()
                } else if v == f64::NEG_INFINITY {
                    "-INF".to_string()
                } else {
                    format!("{v:?}")
                }
            };
            format!("{}={}:{};{:?}", b.name, f(b.min), f(b.max), b.gain)
        };
        self.order.iter().map(|c| one(self.channel(*c))).collect::<Vec<_>>().join(",")
    }
}

/// A bad pCBF configuration value; names the parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct CbfConfigError {
    /// The parameter's name as in the mission file.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
}

impl CbfConfigError {
    fn new(field: &'static str, message: impl Into<String>) -> Self {
        CbfConfigError { field, message: message.into() }
    }
}

/// pCBF's parameters (names as in the mission file, lower-cased where the file spells them so).
#[derive(Debug, Clone, PartialEq)]
pub struct CbfConfig {
    /// `safety_radius` (m): the safe set is ‖p_i − p_j‖ ≥ R between look-ahead points.
    pub safety_radius: f64,
    /// `delta`: class-K function α(h) = δ·h.
    pub delta: f64,
    /// `gamma` (m): look-ahead distance of the linearised unicycle.
    pub gamma: f64,
    /// `flip_rudder`: positive rudder turns to starboard (clockwise), i.e. ω = −rudder/gain.
    pub flip_rudder: bool,
    /// `stale_thresh` (s): contact (and, our reading, own NAV) information older than this is not used.
    pub stale_thresh: f64,
    /// `own_control_stale_thresh` (s): an older pre-CBF input makes every output 0.
    pub own_control_stale_thresh: f64,
    /// `state_window_size` (s): NAV_X/Y/HEADING/SPEED must lie within this window.
    pub state_window_size: f64,
    /// `input_window_size` (s): the pre-CBF inputs must lie within this window.
    pub input_window_size: f64,
    /// `debug_verbose`.
    pub debug_verbose: bool,
    /// `preCBF_varname_postfix`: inputs are `<channel name><postfix>`.
    pub precbf_varname_postfix: String,
    /// `control_constraints`.
    pub control_constraints: ControlConstraints,
    /// `ignore_adversarial_agents`: true ⇒ others are assumed not to move (no worst-case term).
    pub ignore_adversarial_agents: bool,
    /// `share_control_inputs`: use the other vehicles' actual inputs instead of the worst case
    /// (library only: the MOOS variables that would carry them are not known, see the app).
    pub share_control_inputs: bool,
    /// `max_adversary_speed` (m/s): worst-case forward speed of the others.
    pub max_adversary_speed: f64,
    /// `max_adversary_yaw_rate` (rad/s): worst-case turn rate of the others.
    pub max_adversary_yaw_rate: f64,
}

impl Default for CbfConfig {
    fn default() -> Self {
        CbfConfig {
            safety_radius: 13.0,
            delta: 1.0,
            gamma: 3.0,
            flip_rudder: true,
            stale_thresh: 2.0,
            own_control_stale_thresh: 0.5,
            state_window_size: 1.0,
            input_window_size: 0.5,
            debug_verbose: false,
            precbf_varname_postfix: "_PRECBF".into(),
            control_constraints: ControlConstraints::deployed(),
            ignore_adversarial_agents: false,
            share_control_inputs: false,
            max_adversary_speed: 2.0,
            max_adversary_yaw_rate: 1.0,
        }
    }
}

impl CbfConfig {
    /// Check every value; the error names the first bad field.
    pub fn validate(&self) -> Result<(), CbfConfigError> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(CbfConfigError::new(field, format!("{v} must be a finite number > 0")))
            }
        };
        let nonneg = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(CbfConfigError::new(field, format!("{v} must be a finite number >= 0")))
            }
        };
        pos("safety_radius", self.safety_radius)?;
        pos("delta", self.delta)?;
        // γ > 0 keeps T(θ) invertible (det T = γ): the turn input then moves the look-ahead point.
        pos("gamma", self.gamma)?;
        nonneg("stale_thresh", self.stale_thresh)?;
        nonneg("own_control_stale_thresh", self.own_control_stale_thresh)?;
        nonneg("state_window_size", self.state_window_size)?;
        nonneg("input_window_size", self.input_window_size)?;
        nonneg("max_adversary_speed", self.max_adversary_speed)?;
        nonneg("max_adversary_yaw_rate", self.max_adversary_yaw_rate)?;
        for b in [&self.control_constraints.thrust, &self.control_constraints.rudder] {
            if b.name.trim().is_empty() {
                return Err(CbfConfigError::new("control_constraints", "empty channel name"));
            }
            if b.min.is_nan() || b.max.is_nan() || b.min > b.max {
                return Err(CbfConfigError::new(
                    "control_constraints",
                    format!("{}: bounds [{}, {}] are not an interval", b.name, b.min, b.max),
                ));
            }
            if !(b.gain.is_finite() && b.gain > 0.0) {
                return Err(CbfConfigError::new(
                    "control_constraints",
                    format!("{}: gain {} must be > 0", b.name, b.gain),
                ));
            }
        }
        if self.precbf_varname_postfix.is_empty() {
            // An empty postfix would make the app listen to the variables it publishes.
            return Err(CbfConfigError::new("preCBF_varname_postfix", "must not be empty"));
        }
        Ok(())
    }

    /// The variable the app reads for a channel (`DESIRED_RUDDER_PRECBF`).
    pub fn input_var(&self, c: Channel) -> String {
        format!("{}{}", self.control_constraints.channel(c).name, self.precbf_varname_postfix)
    }
}

impl FromProcessConfig for CbfConfig {
    fn from_config(r: &mut ConfigReader<'_>) -> Self {
        let d = CbfConfig::default();
        let mut c = CbfConfig {
            safety_radius: r.f64_or("safety_radius", d.safety_radius),
            delta: r.f64_or("delta", d.delta),
            gamma: r.f64_or("gamma", d.gamma),
            flip_rudder: r.bool_or("flip_rudder", d.flip_rudder),
            stale_thresh: r.f64_or("stale_thresh", d.stale_thresh),
            own_control_stale_thresh: r
                .f64_or("own_control_stale_thresh", d.own_control_stale_thresh),
            state_window_size: r.f64_or("state_window_size", d.state_window_size),
            input_window_size: r.f64_or("input_window_size", d.input_window_size),
            debug_verbose: r.bool_or("debug_verbose", d.debug_verbose),
            precbf_varname_postfix: r
                .string_or("preCBF_varname_postfix", &d.precbf_varname_postfix),
            control_constraints: d.control_constraints.clone(),
            ignore_adversarial_agents: r
                .bool_or("ignore_adversarial_agents", d.ignore_adversarial_agents),
            share_control_inputs: r.bool_or("share_control_inputs", d.share_control_inputs),
            max_adversary_speed: r.f64_or("max_adversary_speed", d.max_adversary_speed),
            max_adversary_yaw_rate: r.f64_or("max_adversary_yaw_rate", d.max_adversary_yaw_rate),
        };
        if let Some(e) = r.entry("control_constraints") {
            match ControlConstraints::parse(&e.value) {
                Ok(cc) => c.control_constraints = cc,
                Err(err) => r.error_at(e, err.to_string()),
            }
        }
        if let Err(err) = c.validate() {
            // Only a value read from the block can be invalid (the defaults are valid), so the
            // offending key is present; report it at its value.
            if let Some(e) = r.block().get(err.field) {
                r.error_at(e, err.to_string());
            } else {
                tracing::error!(%err, "pCBF configuration invalid");
            }
        }
        c
    }
}
