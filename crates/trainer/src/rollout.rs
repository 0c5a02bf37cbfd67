//! What the trainer needs from a mission simulator, and the per-rollout
//! swimmer placement (mmocic.md §8.4).

use crate::config::{Pose, SwimmerSpawner, TrainConfig};
use crate::fitness::Trajectories;
use behaviors::{Network, Polygon};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

/// One mission to run.
#[derive(Debug, Clone, Copy)]
pub struct RolloutSpec<'a> {
    /// Policy per vehicle (team order; vehicle k is `abe{k+1}`).
    pub networks: &'a [Network],
    /// Start pose per vehicle.
    pub poses: &'a [Pose],
    /// Swimmer positions.
    pub swimmers: &'a [(f64, f64)],
    /// Rollout seed (everything random in the mission derives from it).
    pub seed: u64,
    /// Mission duration cap (s).
    pub max_time: f64,
    /// Whether the COLREGs behaviors are active.
    pub colregs: bool,
    /// Sensor observation radius (m).
    pub observation_radius: f64,
    /// Whether the networks also see vehicle sectors.
    pub sense_vehicles: bool,
}

impl<'a> RolloutSpec<'a> {
    /// The rollout of `networks` on `swimmers` with `seed` that `cfg` describes (its poses,
    /// duration, COLREGs switch and sensor settings).
    pub fn for_config(
        cfg: &'a TrainConfig,
        networks: &'a [Network],
        swimmers: &'a [(f64, f64)],
        seed: u64,
    ) -> Self {
        RolloutSpec {
            networks,
            poses: &cfg.vehicle_poses,
            swimmers,
            seed,
            max_time: cfg.max_db_uptime,
            colregs: cfg.colregs,
            observation_radius: cfg.observation_radius,
            sense_vehicles: cfg.sense_vehicles,
        }
    }

    /// Sectors per sensed kind: the first network's inputs (halved when it also senses
    /// vehicles), `default` without networks.
    pub fn sectors(&self, default: usize) -> usize {
        self.networks.first().map_or(default, |net| {
            if self.sense_vehicles {
                net.input_size() / 2
            } else {
                net.input_size()
            }
        })
    }
}

/// The swimmers a simplified rollout's vehicles have come strictly within
/// [`crate::fitness::CAPTURE_RADIUS`] of (such a rollout ends one sample after all are).
#[derive(Debug, Clone)]
pub(crate) struct Captures {
    rescued: Vec<bool>,
    /// Every swimmer was captured at an earlier sample.
    all_before: bool,
}

impl Captures {
    pub(crate) fn new(swimmers: usize) -> Self {
        Captures { rescued: vec![false; swimmers], all_before: false }
    }

    /// Called once per sample, after its visits: whether the rollout ends here, i.e. every
    /// swimmer was captured at an earlier sample. The rollout takes one sample past the last
    /// capture because the fitness drops each vehicle's last sample (mmocic.md §9 step 2):
    /// ending on the capturing sample would never count the last swimmer.
    pub(crate) fn past_last_capture(&mut self) -> bool {
        if self.all_before {
            return true;
        }
        self.all_before = self.all();
        false
    }

    /// Marks the swimmers within the capture radius of a vehicle at (x, y).
    pub(crate) fn visit(&mut self, swimmers: &[(f64, f64)], x: f64, y: f64) {
        const R: f64 = crate::fitness::CAPTURE_RADIUS;
        for (r, &(sx, sy)) in self.rescued.iter_mut().zip(swimmers) {
            let (dx, dy) = (x - sx, y - sy);
            // hypot is at least max(|dx|, |dy|) (it is faithfully rounded), so this
            // skip decides nothing differently; it only saves the hypot call.
            if *r || dx.abs() >= R || dy.abs() >= R {
                continue;
            }
            if dx.hypot(dy) < R {
                *r = true;
            }
        }
    }

    /// Every swimmer captured (true when there are none).
    fn all(&self) -> bool {
        self.rescued.iter().all(|&r| r)
    }

    /// Replaces `out` with the swimmers not captured yet, in order.
    pub(crate) fn open_into(&self, swimmers: &[(f64, f64)], out: &mut Vec<(f64, f64)>) {
        out.clear();
        out.extend(swimmers.iter().zip(&self.rescued).filter(|(_, r)| !**r).map(|(p, _)| *p));
    }
}

/// A rollout that could not run. Each cause keeps its typed error (a scenario's or a behavior
/// file's carries its `FILE:LINE:COL`); the text is `rollout failed: <cause>`.
#[derive(Debug, Error)]
pub enum RolloutError {
    /// The spec names a different number of networks than there are vehicles.
    #[error("rollout failed: {networks} networks for {vehicles} {what}")]
    Networks {
        /// Networks given.
        networks: usize,
        /// Vehicles (poses) of the spec.
        vehicles: usize,
        /// `poses` or `vehicles`, as the model counts them.
        what: &'static str,
    },
    /// The model's time step is not positive.
    #[error("rollout failed: time step must be positive, got {dt}")]
    TimeStep {
        /// The step given (s).
        dt: f64,
    },
    /// The sector sensor refused its configuration.
    #[error("rollout failed: {0}")]
    Sensor(#[from] behaviors::sensor::SensorError),
    /// A network refused its input.
    #[error("rollout failed: {0}")]
    Network(#[from] behaviors::network::NetworkError),
    /// FollowCOM refused its reading.
    #[error("rollout failed: {0}")]
    FollowCom(#[from] behaviors::follow_com::DecisionError),
    /// The mission runner failed.
    #[error("rollout failed: {0}")]
    Mission(#[from] missions::runner::RunError),
}

/// A mission simulator usable by the trainer. Must be deterministic in
/// `spec` (same spec → same trajectories), whatever thread runs it.
pub trait Rollouts: Sync {
    /// Runs one mission and returns the logged positions.
    fn rollout(&self, spec: &RolloutSpec<'_>) -> Result<Trajectories, RolloutError>;
}

/// A bad swimmer spawner.
#[derive(Debug, Error)]
pub enum SpawnError {
    /// The polygon could not be parsed.
    #[error("swimmer polygon: {0}")]
    Polygon(#[from] behaviors::polygon::PolygonParseError),
    /// Rejection sampling found too few points (degenerate polygon).
    #[error("swimmer polygon: {0}")]
    Exhausted(#[from] behaviors::polygon::SampleError),
}

/// Swimmers of rollout `rollout_id` with rollout seed `seed`.
pub fn spawn_swimmers(
    spawner: &SwimmerSpawner,
    rollout_id: usize,
    seed: u64,
) -> Result<Vec<(f64, f64)>, SpawnError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    match spawner {
        SwimmerSpawner::Fixed(p) => Ok(p.clone()),
        SwimmerSpawner::Rotate(sets) => Ok(sets[rollout_id % sets.len()].clone()),
        SwimmerSpawner::Uniform { num, polygon } => {
            let poly = Polygon::parse(polygon)?;
            // This spawner's draw: a unit uniform scaled to the bounding box, x then y.
            poly.sample_uniform(*num, |(x0, x1), (y0, y1)| {
                let x = x0 + (x1 - x0) * rng.gen::<f64>();
                let y = y0 + (y1 - y0) * rng.gen::<f64>();
                (x, y)
            })
            .map_err(SpawnError::Exhausted)
        }
        SwimmerSpawner::Circle { num, center, radius } => Ok((0..*num)
            .map(|_| {
                let r = radius * rng.gen::<f64>().sqrt();
                let th = std::f64::consts::TAU * rng.gen::<f64>();
                (center.0 + r * th.cos(), center.1 + r * th.sin())
            })
            .collect()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::PAV90;

    #[test]
    fn uniform_swimmers_are_inside_and_seeded() {
        let sp = SwimmerSpawner::Uniform { num: 20, polygon: PAV90.into() };
        let a = spawn_swimmers(&sp, 0, 7).unwrap();
        let b = spawn_swimmers(&sp, 3, 7).unwrap();
        let c = spawn_swimmers(&sp, 0, 8).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let poly = Polygon::parse(PAV90).unwrap();
        assert!(a.iter().all(|&(x, y)| poly.contains(x, y)));
    }

    #[test]
    fn rotate_and_circle() {
        let sp = SwimmerSpawner::Rotate(vec![vec![(1.0, 2.0)], vec![(3.0, 4.0)]]);
        assert_eq!(spawn_swimmers(&sp, 3, 0).unwrap(), vec![(3.0, 4.0)]);
        let c = SwimmerSpawner::Circle { num: 50, center: (41.0, -38.0), radius: 30.0 };
        let p = spawn_swimmers(&c, 0, 1).unwrap();
        assert!(p.iter().all(|&(x, y)| (x - 41.0).hypot(y + 38.0) <= 30.0));
    }
}
