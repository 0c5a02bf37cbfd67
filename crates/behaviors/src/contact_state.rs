//! The relative contact state every contact behavior derives each iteration
//! (IvPContactBehavior `updatePlatformInfo`, behaviors.md §3.2): a forward
//! CPA engine E (contact = cn, ownship = os) and a reverse engine E' (roles
//! swapped, with ownship's real heading/speed).

use crate::cpa::CpaEngine;
use crate::geom::rel_bearing;

/// A vehicle pose: position (m), heading (deg), speed (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// x (m, east).
    pub x: f64,
    /// y (m, north).
    pub y: f64,
    /// Heading (deg, 0 = north, clockwise).
    pub heading: f64,
    /// Speed (m/s).
    pub speed: f64,
}

/// All relations between ownship and one contact for the current iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactState {
    /// Range (m), `hypot(os − cn)`.
    pub range: f64,
    /// β = relBearing(os, osh, cn) (not truncated), `[0, 360)`.
    pub os_cn_rel_bng: f64,
    /// α = relBearing(cn, cnh, os), `[0, 360)`.
    pub cn_os_rel_bng: f64,
    /// Compass bearing ownship → contact.
    pub os_cn_abs_bng: f64,
    /// Contact speed toward ownship (cnv·cos α).
    pub cn_spd_in_os_pos: f64,
    /// Rate of closure for the current ownship heading/speed (truncated heading).
    pub rate_of_closure: f64,
    /// Bearing rate E.bearingRate(osh, osv) (deg/s).
    pub bearing_rate: f64,
    /// Contact rate E'.bearingRate(cnh, cnv) (deg/s).
    pub contact_rate: f64,
    /// Ownship fore of the contact.
    pub os_fore_of_cn: bool,
    /// Ownship aft of the contact.
    pub os_aft_of_cn: bool,
    /// Ownship port of the contact.
    pub os_port_of_cn: bool,
    /// Ownship starboard of the contact.
    pub os_star_of_cn: bool,
    /// Contact fore of ownship.
    pub cn_fore_of_os: bool,
    /// Contact aft of ownship.
    pub cn_aft_of_os: bool,
    /// Contact port of ownship.
    pub cn_port_of_os: bool,
    /// Contact starboard of ownship.
    pub cn_star_of_os: bool,
    /// Ownship will cross the contact's beam line.
    pub os_passes_cn: bool,
    /// ... on the contact's port side.
    pub os_passes_cn_port: bool,
    /// ... on the contact's starboard side.
    pub os_passes_cn_star: bool,
    /// The contact will cross ownship's beam line.
    pub cn_passes_os: bool,
    /// ... on ownship's port side.
    pub cn_passes_os_port: bool,
    /// ... on ownship's starboard side.
    pub cn_passes_os_star: bool,
    /// Ownship crosses the contact's stern.
    pub os_crosses_cn_stern: bool,
    /// Ownship crosses the contact's bow.
    pub os_crosses_cn_bow: bool,
    /// Ownship crosses the contact's bow–stern line.
    pub os_crosses_cn_bow_or_stern: bool,
    /// Distance ahead of the contact where ownship crosses (−1: not ahead).
    pub os_crosses_cn_bow_dist: f64,
    /// The contact crosses ownship's stern.
    pub cn_crosses_os_stern: bool,
    /// The contact crosses ownship's bow.
    pub cn_crosses_os_bow: bool,
    /// The contact crosses ownship's bow–stern line.
    pub cn_crosses_os_bow_or_stern: bool,
    /// Distance ahead of ownship where the contact crosses (−1: not ahead).
    pub cn_crosses_os_bow_dist: f64,
    /// r_γ of E.
    pub range_gamma: f64,
    /// r_ε of E.
    pub range_epsilon: f64,
    /// E.evalCPA(osh, osv, 120) (truncated heading).
    pub os_curr_cpa_dist: f64,
}

impl ContactState {
    /// Computes the state from ownship and contact poses; returns it with
    /// the forward and reverse engines (the behaviors reuse E for their
    /// objective functions).
    pub fn compute(os: &Pose, cn: &Pose) -> (ContactState, CpaEngine, CpaEngine) {
        let e = CpaEngine::new(cn.x, cn.y, cn.heading, cn.speed, os.x, os.y);
        let r = CpaEngine::new(os.x, os.y, os.heading, os.speed, cn.x, cn.y);
        let (osh, osv, cnh, cnv) = (os.heading, os.speed, cn.heading, cn.speed);
        let st = ContactState {
            range: (os.x - cn.x).hypot(os.y - cn.y),
            os_cn_rel_bng: rel_bearing(os.x, os.y, osh, cn.x, cn.y),
            cn_os_rel_bng: rel_bearing(cn.x, cn.y, cnh, os.x, os.y),
            os_cn_abs_bng: e.os_cn_abs_bearing(),
            cn_spd_in_os_pos: e.cn_spd_in_os_pos(),
            rate_of_closure: e.eval_roc(osh, osv),
            bearing_rate: e.bearing_rate(osh, osv),
            contact_rate: r.bearing_rate(cnh, cnv),
            os_fore_of_cn: e.os_fore_of_cn(),
            os_aft_of_cn: e.os_aft_of_cn(),
            os_port_of_cn: e.os_port_of_cn(),
            os_star_of_cn: e.os_star_of_cn(),
            cn_fore_of_os: r.os_fore_of_cn(),
            cn_aft_of_os: r.os_aft_of_cn(),
            cn_port_of_os: r.os_port_of_cn(),
            cn_star_of_os: r.os_star_of_cn(),
            os_passes_cn: e.passes_port_or_star(osh, osv),
            os_passes_cn_port: e.passes_port(osh, osv),
            os_passes_cn_star: e.passes_star(osh, osv),
            cn_passes_os: r.passes_port_or_star(cnh, cnv),
            cn_passes_os_port: r.passes_port(cnh, cnv),
            cn_passes_os_star: r.passes_star(cnh, cnv),
            os_crosses_cn_stern: e.crosses_stern(osh, osv),
            os_crosses_cn_bow: e.crosses_bow(osh, osv),
            os_crosses_cn_bow_or_stern: e.crosses_bow_or_stern(osh, osv),
            os_crosses_cn_bow_dist: e.crosses_bow_dist(osh, osv),
            cn_crosses_os_stern: r.crosses_stern(cnh, cnv),
            cn_crosses_os_bow: r.crosses_bow(cnh, cnv),
            cn_crosses_os_bow_or_stern: r.crosses_bow_or_stern(cnh, cnv),
            cn_crosses_os_bow_dist: r.crosses_bow_dist(cnh, cnv),
            range_gamma: e.range_gamma(),
            range_epsilon: e.range_epsilon(),
            os_curr_cpa_dist: e.eval_cpa(osh, osv, 120.0),
        };
        (st, e, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headon_scenario() {
        // cpa_scenarios.txt "headon"
        let os = Pose { x: 0.0, y: 0.0, heading: 0.0, speed: 1.2 };
        let cn = Pose { x: 2.0, y: 18.0, heading: 180.0, speed: 1.2 };
        let (s, _, _) = ContactState::compute(&os, &cn);
        assert!((s.range - 18.110770).abs() < 1e-6);
        assert!((s.os_cn_rel_bng - 6.340192).abs() < 1e-6);
        assert!((s.contact_rate - 0.838475).abs() < 1e-6);
        assert!(s.os_fore_of_cn && s.os_star_of_cn && s.cn_fore_of_os && s.cn_star_of_os);
        assert!(s.os_passes_cn && s.os_passes_cn_star && s.cn_passes_os_star);
        assert!((s.os_curr_cpa_dist - 2.0).abs() < 1e-9);
        assert_eq!(s.os_crosses_cn_bow_dist, -1.0);
    }
}
