//! A simplified rollout model (`rollout_model: kinematic`): point-mass
//! vehicles that turn instantly to the network's course and move at its
//! speed, the authors' sector sensor and network, capture within 5 m. No
//! helm, PID, COLREGs or op region: it is for tests, benches of the trainer
//! itself and quick experiments, not a replica of the MOOS mission (that is
//! the mission runner).

use crate::fitness::{Sample, Trajectories};
use crate::rollout::{Captures, RolloutError, RolloutSpec, Rollouts};
use behaviors::geom::angle360;
use behaviors::SectorSensor;

/// The kinematic model; `dt` is the step (s), positions are logged every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicRollouts {
    /// Time step (s); 0.25 s = the 4 Hz node-report rate.
    pub dt: f64,
    /// Sensor saturation radius (m).
    pub saturation_radius: f64,
}

impl Default for KinematicRollouts {
    fn default() -> Self {
        KinematicRollouts { dt: 0.25, saturation_radius: 5.0 }
    }
}

impl Rollouts for KinematicRollouts {
    fn rollout(&self, spec: &RolloutSpec<'_>) -> Result<Trajectories, RolloutError> {
        let n = spec.networks.len();
        if n != spec.poses.len() {
            return Err(RolloutError::Networks {
                networks: n,
                vehicles: spec.poses.len(),
                what: "poses",
            });
        }
        if self.dt.is_nan() || self.dt <= 0.0 {
            return Err(RolloutError::TimeStep { dt: self.dt });
        }
        let sectors = spec.sectors(8);
        let sensor =
            SectorSensor::dynamic(spec.observation_radius, self.saturation_radius, sectors)?;
        let mut state: Vec<(f64, f64, f64)> =
            spec.poses.iter().map(|p| (p.x, p.y, p.heading)).collect();
        let mut captures = Captures::new(spec.swimmers.len());
        let mut open: Vec<(f64, f64)> = Vec::with_capacity(spec.swimmers.len());
        let mut traj = Trajectories { vehicles: vec![Vec::new(); n] };
        let steps = (spec.max_time / self.dt).floor() as usize;
        let mut input = Vec::with_capacity(2 * sectors);
        for step in 0..=steps {
            let t = step as f64 * self.dt;
            for (k, &(x, y, _)) in state.iter().enumerate() {
                traj.vehicles[k].push(Sample { t, x, y });
                captures.visit(spec.swimmers, x, y);
            }
            if captures.past_last_capture() || step == steps {
                break;
            }
            captures.open_into(spec.swimmers, &mut open);
            let positions: Vec<(f64, f64)> = state.iter().map(|s| (s.0, s.1)).collect();
            for (k, s) in state.iter_mut().enumerate() {
                input.clear();
                sensor.query_into(&open, s.0, s.1, s.2, &mut input);
                if spec.sense_vehicles {
                    let others: Vec<(f64, f64)> = positions
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| *i != k)
                        .map(|(_, p)| *p)
                        .collect();
                    sensor.query_into(&others, s.0, s.1, s.2, &mut input);
                }
                let out = spec.networks[k].policy(&input)?;
                let course = out.desired_course(s.2);
                let rad = course.to_radians();
                s.0 += out.speed * self.dt * rad.sin();
                s.1 += out.speed * self.dt * rad.cos();
                s.2 = angle360(course);
            }
        }
        Ok(traj)
    }
}
