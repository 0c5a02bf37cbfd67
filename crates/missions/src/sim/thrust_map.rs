//! uSimMarineV22's `ThrustMap`: thrust percentage → speed (m/s).

use thiserror::Error;

/// Why a thrust-map pair or specification was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ThrustMapError {
    /// The thrust of a pair lies outside [-100, 100].
    #[error("thrust {thrust} out of range [-100, 100]")]
    ThrustOutOfRange {
        /// Offending thrust value.
        thrust: f64,
    },
    /// A positive thrust mapped to a negative speed or vice versa, or zero thrust to a
    /// non-zero speed.
    #[error("thrust {thrust} cannot map to speed {speed} (sign mismatch)")]
    SignMismatch {
        /// Thrust of the pair.
        thrust: f64,
        /// Speed of the pair.
        speed: f64,
    },
    /// Adding the pair would make the map non-ascending.
    #[error("pair {thrust}:{speed} makes the thrust map non-ascending")]
    NonAscending {
        /// Thrust of the pair.
        thrust: f64,
        /// Speed of the pair.
        speed: f64,
    },
    /// A `thrust:speed` element of a `thrust_map` string is not two numbers.
    #[error("thrust map element {element:?} is not `thrust:speed`")]
    BadElement {
        /// The element as written.
        element: String,
    },
}

/// Piecewise-linear thrust → speed map (MOOS-IvP `ThrustMap`).
///
/// Without positive pairs the legacy `thrust_factor` is used: speed = thrust / factor.
/// Negative thrust gives 0 unless negative pairs exist or `reflect` is set.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrustMap {
    /// Positive pairs (thrust, speed), sorted by thrust.
    pos: Vec<(f64, f64)>,
    /// Negative pairs (thrust, speed), sorted by thrust.
    neg: Vec<(f64, f64)>,
    thrust_factor: f64,
    reflect: bool,
    min_thrust: f64,
    max_thrust: f64,
}

impl Default for ThrustMap {
    /// The uSimMarineV22 default: no pairs, thrust factor 20.
    fn default() -> Self {
        Self {
            pos: Vec::new(),
            neg: Vec::new(),
            thrust_factor: 20.0,
            reflect: false,
            min_thrust: -100.0,
            max_thrust: 100.0,
        }
    }
}

fn is_ascending(pairs: &[(f64, f64)]) -> bool {
    pairs.windows(2).all(|w| w[1].1 >= w[0].1)
}

fn insert_pair(pairs: &[(f64, f64)], thrust: f64, speed: f64) -> Vec<(f64, f64)> {
    let mut v = pairs.to_vec();
    match v.iter().position(|p| p.0 >= thrust) {
        Some(i) if v[i].0 == thrust => v[i].1 = speed,
        Some(i) => v.insert(i, (thrust, speed)),
        None => v.push((thrust, speed)),
    }
    v
}

impl ThrustMap {
    /// Sets the legacy thrust factor (ignored if negative, as in the original).
    pub fn set_thrust_factor(&mut self, factor: f64) {
        if factor >= 0.0 {
            self.thrust_factor = factor;
        }
    }

    /// The legacy thrust factor.
    pub fn thrust_factor(&self) -> f64 {
        self.thrust_factor
    }

    /// Enables/disables mirroring the positive map for negative thrust (`thrust_reflect`).
    pub fn set_reflect(&mut self, reflect: bool) {
        self.reflect = reflect;
    }

    /// True while no positive pair is set (speed = thrust / factor).
    pub fn using_thrust_factor(&self) -> bool {
        self.pos.is_empty()
    }

    /// Adds one `thrust:speed` pair (MOOS `addPair`); the map must stay ascending.
    pub fn add_pair(&mut self, thrust: f64, speed: f64) -> Result<(), ThrustMapError> {
        if thrust < self.min_thrust || thrust > self.max_thrust {
            return Err(ThrustMapError::ThrustOutOfRange { thrust });
        }
        if thrust > 0.0 {
            if speed < 0.0 {
                return Err(ThrustMapError::SignMismatch { thrust, speed });
            }
            let v = insert_pair(&self.pos, thrust, speed);
            if !is_ascending(&v) {
                return Err(ThrustMapError::NonAscending { thrust, speed });
            }
            self.pos = v;
        } else if thrust < 0.0 {
            if speed > 0.0 {
                return Err(ThrustMapError::SignMismatch { thrust, speed });
            }
            let v = insert_pair(&self.neg, thrust, speed);
            if !is_ascending(&v) {
                return Err(ThrustMapError::NonAscending { thrust, speed });
            }
            self.neg = v;
        } else if speed != 0.0 {
            return Err(ThrustMapError::SignMismatch { thrust, speed });
        }
        Ok(())
    }

    /// Parses a `thrust_map` configuration value, e.g. `0:0, 20:1, 50:2.5, 100:5`.
    pub fn parse_spec(&mut self, spec: &str) -> Result<(), ThrustMapError> {
        for element in spec.split(',') {
            let bad = || ThrustMapError::BadElement { element: element.to_string() };
            let (t, s) = element.split_once(':').ok_or_else(bad)?;
            let t: f64 = t.trim().parse().map_err(|_| bad())?;
            let s: f64 = s.trim().parse().map_err(|_| bad())?;
            self.add_pair(t, s)?;
        }
        Ok(())
    }

    /// Speed (m/s) produced by `thrust` (MOOS `getSpeedValue`).
    pub fn speed(&self, thrust: f64) -> f64 {
        if thrust < 0.0 {
            self.speed_neg(thrust)
        } else if thrust > 0.0 {
            self.speed_pos(thrust)
        } else {
            0.0
        }
    }

    fn speed_pos(&self, thrust: f64) -> f64 {
        let Some(&(_, last_speed)) = self.pos.last() else {
            if self.thrust_factor == 0.0 {
                return 0.0;
            }
            return thrust / self.thrust_factor;
        };
        let mut right_dom = self.max_thrust;
        let mut right_val = last_speed;
        if thrust >= self.max_thrust {
            return right_val;
        }
        let mut left_dom = 0.0;
        let mut left_val = 0.0;
        for &(it, is) in self.pos.iter().rev() {
            if thrust >= it {
                left_dom = it;
                left_val = is;
                break;
            }
            right_dom = it;
            right_val = is;
        }
        let run = right_dom - left_dom;
        if run <= 0.0 {
            return 0.0;
        }
        let slope = (right_val - left_val) / run;
        ((thrust - left_dom) * slope) + left_val
    }

    fn speed_neg(&self, thrust: f64) -> f64 {
        let Some(&(_, first_speed)) = self.neg.first() else {
            if self.reflect {
                return -self.speed_pos(-thrust);
            }
            return 0.0;
        };
        let mut left_dom = self.min_thrust;
        let mut left_val = first_speed;
        if thrust <= self.min_thrust {
            return left_val;
        }
        let mut right_dom = 0.0;
        let mut right_val = 0.0;
        for &(it, is) in self.neg.iter() {
            if thrust <= it {
                right_dom = it;
                right_val = is;
                break;
            }
            left_dom = it;
            left_val = is;
        }
        let run = right_dom - left_dom;
        if run <= 0.0 {
            return 0.0;
        }
        let slope = (right_val - left_val) / run;
        ((thrust - left_dom) * slope) + left_val
    }
}
