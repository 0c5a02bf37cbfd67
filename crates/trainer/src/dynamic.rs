//! A rollout model with the mission's vehicle dynamics but no helm
//! (`rollout_model: dynamic`): each vehicle is the mission's uSimMarineV22
//! model with its embedded PID (`missions::sim::SimApp::mission`, 10 Hz), and
//! at the helm's 4 Hz the authors' sector sensor and network set the desired
//! course and speed directly, snapped to the helm's course:0:359:360 x
//! speed:0:3:31 grid (the summit of BHV_Neural_Network's objective, which is
//! the helm's decision when no other behavior contributes; a test solves that
//! objective and checks it, away from exact half-way ties). Positions are
//! logged at 4 Hz, as node reports are.
//!
//! Left out, and so the difference from the `mission` model: COLREGs and the
//! operating region (their objective functions), node-report latency (the
//! sensor sees true positions), and the rescue manager's alerts (every open
//! swimmer is sensed). Captures are within 5 m as in G. It is 100-1000x
//! cheaper than the mission model and, unlike the `kinematic` model, turns
//! and accelerates as the real vehicle does (about 8 deg/s at 1 m/s), so a
//! policy cannot rely on instant turns.

use crate::fitness::{Sample, Trajectories};
use crate::rollout::{Captures, RolloutError, RolloutSpec, Rollouts};
use behaviors::follow_com::{follow_com_decision, FollowComConfig};
use behaviors::geom::angle360;
use behaviors::SectorSensor;
use missions::sim::{SimApp, SimMail, StartPose};

/// The MOOS step (s): the simulator runs every 2 steps, sensor and network every 5.
const STEP: f64 = 0.05;

/// The dynamics-only model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicRollouts {
    /// Sensor saturation radius (m).
    pub saturation_radius: f64,
    /// Steer every vehicle with BHV_FollowCOM at 1 m/s on 8 swimmer sectors (the paper's
    /// baseline) instead of the spec's networks.
    pub baseline: bool,
}

impl Default for DynamicRollouts {
    fn default() -> Self {
        DynamicRollouts { saturation_radius: 5.0, baseline: false }
    }
}

/// The mission's FollowCOM: 1 m/s, 8 swimmer sectors, vehicles not sensed.
fn follow_com() -> FollowComConfig {
    FollowComConfig { speed: 1.0, swimmer_sectors: 8, vehicle_sectors: 8, sense_vehicles: false }
}

/// The helm's decision grid: course in whole degrees (0..359), speed in 0.1 m/s from 0 to 3.
fn snap(course: f64, speed: f64) -> (f64, f64) {
    let c = angle360(course.round());
    let c = if c >= 359.5 { 0.0 } else { c };
    let s = ((speed.clamp(0.0, 3.0)) * 10.0).round() / 10.0;
    (c, s)
}

impl Rollouts for DynamicRollouts {
    fn rollout(&self, spec: &RolloutSpec<'_>) -> Result<Trajectories, RolloutError> {
        let n = spec.poses.len();
        if !self.baseline && spec.networks.len() != n {
            return Err(RolloutError::Networks {
                networks: spec.networks.len(),
                vehicles: n,
                what: "poses",
            });
        }
        let sense_vehicles = spec.sense_vehicles && !self.baseline;
        let sectors = if self.baseline {
            follow_com().swimmer_sectors
        } else {
            spec.sectors(follow_com().swimmer_sectors)
        };
        let sensor =
            SectorSensor::dynamic(spec.observation_radius, self.saturation_radius, sectors)?;
        let mut sims: Vec<SimApp> = spec
            .poses
            .iter()
            .map(|p| {
                let start =
                    StartPose { x: p.x, y: p.y, heading: p.heading, ..StartPose::default() };
                SimApp::mission(start, 0.0)
            })
            .collect();
        let mut mail: Vec<SimMail> = vec![SimMail::default(); n];
        let mut captures = Captures::new(spec.swimmers.len());
        let mut traj = Trajectories { vehicles: vec![Vec::new(); n] };
        let last = (spec.max_time / STEP).round() as u64;
        let mut input = Vec::with_capacity(2 * sectors);
        let mut open: Vec<(f64, f64)> = Vec::with_capacity(spec.swimmers.len());
        let mut positions: Vec<(f64, f64)> = Vec::with_capacity(n);
        let mut others: Vec<(f64, f64)> = Vec::with_capacity(n);
        for k in 0..=last {
            let t = k as f64 * STEP;
            if k % 2 == 0 && k > 0 {
                for (sim, m) in sims.iter_mut().zip(mail.iter()) {
                    sim.iterate(t, m);
                }
            }
            if k % 5 != 0 {
                continue;
            }
            positions.clear();
            positions.extend(sims.iter().map(|s| (s.vehicle().state().x, s.vehicle().state().y)));
            for (v, &(x, y)) in positions.iter().enumerate() {
                traj.vehicles[v].push(Sample { t, x, y });
                captures.visit(spec.swimmers, x, y);
            }
            if captures.past_last_capture() {
                break;
            }
            captures.open_into(spec.swimmers, &mut open);
            for v in 0..n {
                let st = *sims[v].vehicle().state();
                input.clear();
                sensor.query_into(&open, st.x, st.y, st.heading, &mut input);
                if sense_vehicles {
                    others.clear();
                    others.extend(
                        positions.iter().enumerate().filter(|(i, _)| *i != v).map(|(_, p)| *p),
                    );
                    sensor.query_into(&others, st.x, st.y, st.heading, &mut input);
                }
                let (course, speed) = if self.baseline {
                    let d = follow_com_decision(&follow_com(), &input, st.heading)?;
                    snap(d.course, d.speed)
                } else {
                    let out = spec.networks[v].policy(&input)?;
                    snap(out.desired_course(st.heading), out.speed)
                };
                mail[v].desired_heading = Some(course);
                mail[v].desired_speed = Some(speed);
            }
        }
        Ok(traj)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The helm's decision when BHV_Neural_Network's objective is the only one: solve its
    /// function over course:0:359:360 x speed:0:3:31.
    fn helm_decision(course: f64, speed: f64) -> (f64, f64) {
        let mut dom = ivp_functions::IvPDomain::new();
        dom.add_var("course", 0.0, 359.0, 360).expect("course");
        dom.add_var("speed", 0.0, 3.0, 31).expect("speed");
        let f = behaviors::bhv::nn::sensor_objective(&dom, course, speed, 100.0).expect("build");
        let mut p = ivp_functions::IvPProblem::with_domain(dom);
        p.add_function(f);
        let d = p.solve().expect("solve");
        (d.values[0], d.values[1])
    }

    #[test]
    fn snapping_is_the_helm_decision_of_the_network_alone() {
        // Courses and speeds between grid points, on them, and next to the half-way points.
        // Exact half-way values (course k + 0.5, speed j/10 + 0.05) are ties that the
        // helm's solver breaks by its own order and float distances, which `snap` does not
        // reproduce; a network's outputs (tanh of sums, plus a continuous heading) land on
        // them with probability zero, so they are left out.
        let mut cases = Vec::new();
        for i in 0..200 {
            let c = (i as f64 * 7.31 + 0.123) % 360.0;
            let s = -0.3 + (i as f64 * 0.0173) % 3.6;
            cases.push((c, s));
            cases.push((c.floor() + 0.4999, (s * 10.0).floor() / 10.0 + 0.0499));
            cases.push((c.floor() + 0.5001, (s * 10.0).floor() / 10.0 + 0.0501));
        }
        cases.extend([(359.7, 0.96), (359.4, 3.2), (0.2, 0.0), (12.0, 1.0), (-0.2, -1.0)]);
        let mut bad = Vec::new();
        for (c, s) in cases {
            let (hc, hs) = helm_decision(angle360(c), s.clamp(0.0, 3.0));
            let (dc, ds) = snap(angle360(c), s);
            if dc != hc || (ds - hs).abs() > 1e-9 {
                bad.push(format!("({c}, {s}): snap ({dc}, {ds}) helm ({hc}, {hs})"));
            }
        }
        assert!(bad.is_empty(), "{} differ:\n{}", bad.len(), bad.join("\n"));
    }

    #[test]
    fn decisions_snap_to_the_helm_grid() {
        assert_eq!(snap(359.7, 0.96), (0.0, 1.0));
        assert_eq!(snap(12.4, 3.4), (12.0, 3.0));
        assert_eq!(snap(-0.2, -1.0), (0.0, 0.0));
        assert_eq!(snap(180.5, 0.449), (181.0, 0.4));
    }
}
