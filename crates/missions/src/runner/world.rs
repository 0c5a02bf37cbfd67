//! The mission loop: every app of every community, stepped in MOOS-time order on a fixed
//! 20 Hz grid (sim.md §1): uSimMarineV22 at 10 Hz; pSectorSense, pHelmIvP, pNodeReporter,
//! uFldCollisionDetect and uFldRescueMgr at 4 Hz; uFldNodeComms, pContactMgrV20 and
//! pMissionMonitor at 2 Hz; the RESCUE_REQUEST timer at 1 Hz. Postings go to the apps that
//! subscribe to them, as the MOOSDB and the bridges would deliver them (mail posted in one
//! app iteration is read by the receiver's next iteration).
//!
//! Deviation: the MOOS mission has scheduling jitter, UDP latency and pShare/uFldNodeBroker
//! hops; here every app runs exactly on its tick, and the bridges deliver with one tick of
//! latency (sim.md §1 recommends this fixed schedule). pAutoPoke's deployment happens at
//! t = 0 (the vehicles are all present from the start), uProcessWatch, pRealm, pLogger and
//! the broker handshakes are not modelled (they do not affect the vehicles' decisions).

use std::collections::{BTreeMap, HashSet};

use behaviors::helm::{Helm, HelmConfig, Mail};
use behaviors::info_buffer::Value;
use behaviors::node_record::NodeRecord;
use behaviors::sensor::{SectorSense, SectorSenseConfig};
use behaviors::BehaviorSet;
use mission_files::bhv::BhvFile;
use mission_files::moos::MoosFile;
use mission_files::nsplug::Nsplug;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::policy::{registry_for, Policy};
use super::record::{MissionRecorder, RecValue};
use super::{MissionResult, RunError, Trajectory, VehicleResult};
use crate::cbf::{CbfConfig, CbfFilter, ControlInput, EgoState, OtherVehicle};
use crate::collision::{CollisionConfig, CollisionDetector, ContinuousCpa, Rank};
use crate::comms::{CommsConfig, CommsError, NodeComms};
use crate::contact_mgr::{ContactMgr, ContactMgrConfig, ContactMgrError};
use crate::geodesy::Geodesy;
use crate::node_reporter::{NodeReporter, ReporterConfig};
use crate::pid::{PidConfig, PidEngine};
use crate::posting::Posting;
use crate::rescue::{RescueConfig, RescueMgr};
use crate::sim::{NavOutput, SimApp, SimConfig, SimMail, StartPose};
use crate::swim_file::SwimFile;
use crate::termination::{termination, BoundsCondition, MissionMonitor, TerminationCause};

use super::scenario::Scenario;

/// Base tick of the schedule (s).
pub(crate) const TICK: f64 = 0.05;

/// The helm block of the mission's vehicle file (mmocic.md §7.3), as pHelmIvP reads it.
const HELM_BLOCK: &str = "ProcessConfig = pHelmIvP\n{\n  ok_skew = any\n  domain = course:0:359:360\n  domain = speed:0:3:31\n  hold_on_app = pContactMgrV20\n  goals_mandatory = true\n}\n";

/// The clients the vehicle MOOSDB would list (satisfies `hold_on_app`).
const DB_CLIENTS: &str = "pHelmIvP,pContactMgrV20,pNodeReporter,uSimMarineV22,pSectorSense";

/// Compass bearing (deg, 0 = north, clockwise) of the vector (dx, dy).
pub(crate) fn compass_bearing(dx: f64, dy: f64) -> f64 {
    behaviors::geom::angle360(dx.atan2(dy).to_degrees())
}

/// ChaCha8 stream numbers of the per-mission random sources.
mod stream {
    pub(super) const SWIMMERS: u64 = 1;
    pub(super) const RESCUE: u64 = 2;
    pub(super) const COMMS: u64 = 3;
    pub(super) const WAYPOINTS: u64 = 4;
}

fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// Uniform points in the region (mmocic.md §8.4): [`Polygon::sample_uniform`] with this
/// runner's draw (`gen_range` over the closed bounding box, x then y), each kept point
/// rounded to two decimals as gen_swimmers writes them.
///
/// [`Polygon::sample_uniform`]: behaviors::Polygon::sample_uniform
pub(crate) fn uniform_points<R: Rng>(
    region: &crate::swim_file::Polygon,
    n: usize,
    rng: &mut R,
) -> Result<Vec<(f64, f64)>, behaviors::polygon::SampleError> {
    let pts = region.sample_uniform(n, |(x0, x1), (y0, y1)| {
        let x = rng.gen_range(x0..=x1);
        let y = rng.gen_range(y0..=y1);
        (x, y)
    })?;
    Ok(pts
        .into_iter()
        .map(|(x, y)| ((x * 100.0).round() / 100.0, (y * 100.0).round() / 100.0))
        .collect())
}

struct Cbf {
    filter: CbfFilter,
    pid: PidEngine,
}

struct VehicleRt {
    name: String,
    upper: String,
    rescue: bool,
    sim: SimApp,
    cbf: Option<Cbf>,
    mail: SimMail,
    helm: Helm,
    regs: HashSet<String>,
    reg_count: usize,
    inbox: Vec<Mail>,
    reporter: NodeReporter,
    cm: ContactMgr,
    sense: Option<SectorSense>,
    /// Last reported positions of other vehicles (pSectorSense's ledger).
    contacts: BTreeMap<String, (f64, f64)>,
    nav: Option<NavOutput>,
    traj: Trajectory,
    distance: f64,
    ever_out: bool,
    last_xy: (f64, f64),
}

impl VehicleRt {
    fn deliver(&mut self, var: &str, value: Value, t: f64) {
        if self.regs.contains(var) {
            self.inbox.push(Mail::new(var, value, t));
        }
    }

    fn refresh_regs(&mut self) {
        let n = self.helm.registrations().count();
        if n != self.reg_count {
            self.regs = self.helm.registrations().map(str::to_string).collect();
            self.reg_count = n;
        }
    }
}

fn expand_bhv(template: &str, file: &str, macros: &[(&str, String)]) -> Result<BhvFile, RunError> {
    let mut ns = Nsplug::new();
    for (k, v) in macros {
        ns.define(k, Some(v));
    }
    let path = std::path::Path::new(file);
    let exp = ns
        .expand_str(template, path)
        .map_err(|source| RunError::Nsplug { file: file.to_string(), source })?;
    Ok(BhvFile::parse(&exp.to_text(), path)?)
}

fn helm_config(name: &str, post_ipfs: bool) -> Result<HelmConfig, RunError> {
    let moos = MoosFile::parse(HELM_BLOCK, std::path::Path::new("runner-helm.moos"))?;
    let pc = moos.process_config("pHelmIvP").ok_or(RunError::HelmBlock)?;
    let mut cfg = HelmConfig::from_process_config(pc);
    cfg.community = name.to_string();
    cfg.post_ipfs = post_ipfs;
    if let Some(w) = cfg.warnings.first() {
        return Err(RunError::HelmConfig(w.clone()));
    }
    Ok(cfg)
}

/// `doubleToStringX(v, 2)`.
fn fmt_num(v: f64) -> String {
    mission_files::mbutils::double_to_string_x(v, 2)
}

/// What a caller sees of every helm iteration (see [`super::run_mission_observed`]):
/// vehicle index, MOOS time, the iteration's postings.
pub(crate) type HelmObserver<'a> = &'a mut dyn FnMut(usize, f64, &[behaviors::helm::Posting]);

/// Runs one mission (see [`super::run_mission`]).
pub(crate) fn run(
    sc: &Scenario,
    policy: &Policy,
    seed: u64,
    keep_trajectories: bool,
) -> Result<MissionResult, RunError> {
    run_observed(sc, policy, seed, keep_trajectories, false, None, None)
}

/// Shows one posting to the recorder, if there is one (one `Option` test when there is not).
macro_rules! rec {
    ($r:expr, $c:expr, $t:expr, $var:expr, $src:expr, $val:expr) => {
        if let Some(r) = $r.as_deref_mut() {
            r.post($c, $t, $var, $src, $val);
        }
    };
}

fn rec_value(v: &Value) -> RecValue<'_> {
    match v {
        Value::Str(s) => RecValue::Str(s),
        Value::Num(d) => RecValue::Num(*d),
    }
}

/// Every posting of `out` from app `src` in `community`.
fn rec_all(
    r: &mut Option<&mut dyn MissionRecorder>,
    community: Option<usize>,
    t: f64,
    src: &str,
    out: &[Posting],
) {
    if let Some(r) = r.as_deref_mut() {
        for p in out {
            r.post(community, t, &p.var, src, rec_value(&p.value));
        }
    }
}

/// The helm's postings (source `pHelmIvP`).
fn rec_helm(
    r: &mut Option<&mut dyn MissionRecorder>,
    i: usize,
    t: f64,
    out: &[behaviors::helm::Posting],
) {
    if let Some(r) = r.as_deref_mut() {
        for p in out {
            r.post(Some(i), t, &p.var, "pHelmIvP", rec_value(&p.value));
        }
    }
}

/// [`run`] with BHV_IPF postings optionally on and every helm iteration's postings shown to
/// `observer` (start-up included). Neither changes what the mission does: the runner routes
/// no BHV_IPF posting anywhere.
pub(crate) fn run_observed(
    sc: &Scenario,
    policy: &Policy,
    seed: u64,
    keep_trajectories: bool,
    post_ipfs: bool,
    mut observer: Option<HelmObserver<'_>>,
    mut recorder: Option<&mut dyn MissionRecorder>,
) -> Result<MissionResult, RunError> {
    let names = sc.vehicle_names();
    let poses = sc.start_poses();
    let region_spec = sc.region.spec_x(4);
    // Swimmers: fixed, or uniform in the region from the mission seed.
    let swimmers = match &sc.swimmer_positions {
        Some(p) => p.clone(),
        None => uniform_points(&sc.region, sc.swimmers, &mut rng(seed, stream::SWIMMERS))
            .map_err(|source| RunError::Sample { what: "swimmers".into(), source })?,
    };
    let mut swim_text = format!("poly = {region_spec}\n");
    for (i, (x, y)) in swimmers.iter().enumerate() {
        swim_text.push_str(&format!("swimmer = name=p{:02}, x={x}, y={y}\n", i + 1));
    }
    let swim = SwimFile::parse(&swim_text, "mission-swimmers")?;
    let mut wp_rng = rng(seed, stream::WAYPOINTS);

    let mut vehicles: Vec<VehicleRt> = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        let rescue = i < sc.rescue_vehicles;
        let (x, y, heading) = poses[i];
        let start_pos = format!("{},{}", fmt_num(x), fmt_num(y));
        let mut macros: Vec<(&str, String)> = vec![
            ("VNAME", name.clone()),
            ("START_POS", start_pos),
            ("REGION", region_spec.clone()),
            ("COLREGS_WEIGHT", fmt_num(sc.colregs_weight)),
            ("PRIMARY_BEHAVIOR_WEIGHT", fmt_num(sc.primary_behavior_weight)),
            ("SWIMMER_SECTORS", sc.swimmer_sectors.to_string()),
            ("VEHICLE_SECTORS", sc.vehicle_sectors.to_string()),
            ("R_SENSE_VEHICLES", if sc.sense_vehicles { "yes" } else { "no" }.to_string()),
        ];
        let (template, file) = if rescue {
            macros.push(("PRIMARY_BEHAVIOR", policy.primary_behavior().to_string()));
            macros.push(("NET_FILE", policy.net_file(name)));
            (&sc.rescue_bhv, "rescue.bhv")
        } else {
            let pts = uniform_points(&sc.region, sc.disruptive_waypoints, &mut wp_rng)
                .map_err(|source| RunError::Sample { what: format!("{name} waypoints"), source })?;
            let wp = pts
                .iter()
                .map(|(x, y)| format!("{},{}", fmt_num(*x), fmt_num(*y)))
                .collect::<Vec<_>>()
                .join(":");
            macros.push(("WAYPOINTS", wp));
            (&sc.disruptive_bhv, "disruptive.bhv")
        };
        let bhv = expand_bhv(template, file, &macros)?;
        let cfg = helm_config(name, post_ipfs)?;
        let registry = registry_for(policy, i, sc)?;
        let set = BehaviorSet::build(&[bhv], registry, &cfg.domain, name).map_err(|e| {
            RunError::BehaviorSet { vehicle: name.to_string(), source: Box::new(e) }
        })?;
        let helm = Helm::new(cfg, set);
        let start = StartPose { x, y, heading, ..StartPose::default() };
        let (sim, cbf) = if sc.cbf {
            let filter = CbfFilter::new(CbfConfig::default())?;
            let pid = PidEngine::new(PidConfig::mission_sim());
            (SimApp::new(SimConfig::mission(start), None, 0.0), Some(Cbf { filter, pid }))
        } else {
            (SimApp::mission(start, 0.0), None)
        };
        let sense = if rescue {
            Some(SectorSense::new(SectorSenseConfig {
                sensor_rad: sc.sensor_rad,
                saturation_rad: sc.saturation_rad,
                swimmer_sectors: sc.swimmer_sectors,
                vehicle_sectors: sc.vehicle_sectors,
                sense_vehicles: sc.sense_vehicles,
            })?)
        } else {
            None
        };
        let color = if rescue { "yellow" } else { "red" };
        vehicles.push(VehicleRt {
            name: name.clone(),
            upper: name.to_ascii_uppercase(),
            rescue,
            sim,
            cbf,
            mail: SimMail::default(),
            helm,
            regs: HashSet::new(),
            reg_count: usize::MAX,
            inbox: Vec::new(),
            reporter: NodeReporter::new(ReporterConfig::mission(name, color), 0.0),
            cm: ContactMgr::new(ContactMgrConfig::mission(name)),
            sense,
            contacts: BTreeMap::new(),
            nav: None,
            traj: Trajectory { name: name.clone(), rescue, points: Vec::new() },
            distance: 0.0,
            ever_out: false,
            last_xy: (x, y),
        });
    }

    // Shoreside.
    // Deviation: uFldRescueMgr seeds its RNG from the wall clock; ours is a stream of `seed`.
    let mut rescue_mgr =
        RescueMgr::new(RescueConfig::mission(), Some(&swim), 0.0, rng(seed, stream::RESCUE));
    let mut comms =
        NodeComms::new(CommsConfig::mission(), Geodesy::mission(), rng(seed, stream::COMMS));
    let mut ucd = CollisionDetector::new(CollisionConfig::mission());
    let mut ccpa = ContinuousCpa::new(CollisionConfig::mission(), vehicles.len());
    let monitor = MissionMonitor::new(
        sc.region.clone(),
        sc.evaluation_area_offset,
        BoundsCondition::AllOutOfBounds,
    );

    // Start-up (t = 0): helms start, the DB lists its clients (satisfies hold_on_app);
    // auto-deploy (DEPLOY=true, MOOS_MANUAL_OVERRIDE=false as pAutoPoke posts them).
    let t0 = 0.0;
    for (i, v) in vehicles.iter_mut().enumerate() {
        let out = v.helm.start(t0);
        // A behavior that could not initialize (a missing network, one that does not fit the
        // sensor) would leave its vehicle doing nothing: refuse the mission instead.
        if let Some(e) = v.helm.behaviors().init_errors().into_iter().next() {
            return Err(RunError::BehaviorInit { vehicle: v.name.clone(), message: e });
        }
        if let Some(o) = observer.as_mut() {
            o(i, t0, &out);
        }
        rec_helm(&mut recorder, i, t0, &out);
        let out_echo = out.clone();
        v.helm.echo(&out_echo, t0);
        v.refresh_regs();
        route_helm(v, &out, t0)?;
        let mails = [
            Mail::new("DB_CLIENTS", DB_CLIENTS, t0),
            Mail::new("DEPLOY", "true", t0),
            Mail::new("MOOS_MANUAL_OVERRIDE", "false", t0),
        ];
        v.inbox.extend(mails);
    }
    rescue_mgr.deploy_all(t0);
    let mut pending_shore: Vec<Posting> = rescue_mgr.take_postings();
    rec_all(&mut recorder, None, t0, "uFldRescueMgr", &pending_shore);
    let ucd_out = ucd.take_postings();
    rec_all(&mut recorder, None, t0, "uFldCollisionDetect", &ucd_out);

    let mut rescue_times: Vec<(f64, String, String)> = Vec::new();
    let mut near_miss_times: Vec<f64> = Vec::new();
    let mut close_encounter_times: Vec<f64> = Vec::new();
    let mut buf = String::new();
    let mut positions: Vec<(f64, f64)> = vehicles.iter().map(|v| v.last_xy).collect();
    let mut others: Vec<OtherVehicle> = Vec::new();
    let last_tick = (sc.time_limit / TICK).round() as u64;
    let mut cause = TerminationCause::TimeLimit;
    let mut end_time = sc.time_limit;
    let mut ended = false;

    for k in 1..=last_tick {
        let t = k as f64 * TICK;
        // Shoreside postings of the previous iteration reach the vehicles now.
        for p in pending_shore.drain(..) {
            deliver_shore(&mut vehicles, &p, t, &mut rescue_times)?;
        }
        // 10 Hz: simulators (with the CBF filter between PID and vehicle if enabled).
        // Deviation: with the CBF the PID and pCBF run at the simulator's 10 Hz (pCBF's AppTick
        // is 8) and pCBF sees the other vehicles' true poses instead of node records, i.e.
        // fresh contact information (the deployed stale_thresh never applies).
        if k % 2 == 0 {
            if vehicles.iter().any(|v| v.cbf.is_some()) {
                others.clear();
                for v in vehicles.iter() {
                    let s = v.sim.vehicle().state();
                    others.push(OtherVehicle::new(s.x, s.y, s.heading));
                }
            }
            for i in 0..vehicles.len() {
                let v = &mut vehicles[i];
                if let Some(c) = v.cbf.as_mut() {
                    let st = *v.sim.vehicle().state();
                    if let Some(h) = v.mail.desired_heading {
                        c.pid.set_desired_heading(h);
                    }
                    if let Some(s) = v.mail.desired_speed {
                        c.pid.set_desired_speed(s);
                    }
                    c.pid.set_current_heading(st.heading);
                    c.pid.set_current_speed(st.speed);
                    c.pid.update_time(t);
                    let nominal = c.pid.compute();
                    let rest: Vec<OtherVehicle> = others
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, o)| *o)
                        .collect();
                    let ego = EgoState { x: st.x, y: st.y, heading: st.heading };
                    let u = ControlInput { thrust: nominal.thrust, rudder: nominal.rudder };
                    let out = c.filter.filter(&ego, u, &rest)?;
                    v.mail.desired_thrust = Some(out.control.thrust);
                    v.mail.desired_rudder = Some(out.control.rudder);
                }
                let it = v.sim.iterate(t, &v.mail);
                v.mail = SimMail {
                    desired_heading: v.mail.desired_heading,
                    desired_speed: v.mail.desired_speed,
                    ..SimMail::default()
                };
                let s = v.sim.vehicle().state();
                v.distance += (s.x - v.last_xy.0).hypot(s.y - v.last_xy.1);
                v.last_xy = (s.x, s.y);
                positions[i] = (s.x, s.y);
                if let Some(nav) = it.nav {
                    v.reporter.set_nav(&nav);
                    v.cm.set_ownship(nav.x, nav.y, nav.heading, nav.speed);
                    for (var, val) in [
                        ("NAV_X", nav.x),
                        ("NAV_Y", nav.y),
                        ("NAV_HEADING", nav.heading),
                        ("NAV_SPEED", nav.speed),
                    ] {
                        rec!(recorder, Some(i), t, var, "uSimMarineV22", RecValue::Num(val));
                        v.inbox.push(Mail::new(var, val, t));
                    }
                    v.nav = Some(nav);
                }
            }
            ccpa.update(&positions);
        }
        // 4 Hz: sensors, helms, node reporters, then the shoreside CPA monitor and rescue.
        if k % 5 == 0 {
            for (i, v) in vehicles.iter_mut().enumerate() {
                if let (Some(sense), Some(nav)) = (v.sense.as_ref(), v.nav.as_ref()) {
                    let veh: Vec<(f64, f64)> = v.contacts.values().copied().collect();
                    let r = sense.reading_string(nav.x, nav.y, nav.heading, &veh);
                    rec!(
                        recorder,
                        Some(i),
                        t,
                        "SECTOR_SENSOR_READING",
                        "pSectorSense",
                        RecValue::Str(&r)
                    );
                    v.inbox.push(Mail::new("SECTOR_SENSOR_READING", r, t));
                }
                let mail = std::mem::take(&mut v.inbox);
                v.helm.on_mail(&mail, t);
                let out = v.helm.iterate(t);
                if let Some(o) = observer.as_mut() {
                    o(i, t, &out);
                }
                rec_helm(&mut recorder, i, t, &out);
                v.helm.echo(&out, t);
                v.refresh_regs();
                route_helm(v, &out, t)?;
                if v.reporter.iterate_into(t, &mut buf).is_some() {
                    rec!(
                        recorder,
                        Some(i),
                        t,
                        "NODE_REPORT_LOCAL",
                        "pNodeReporter",
                        RecValue::Str(&buf)
                    );
                    rec!(recorder, None, t, "NODE_REPORT", "pNodeReporter", RecValue::Str(&buf));
                    // One parse for the three consumers of the same text (their
                    // handle_node_report is this parse then handle_node_record; a report
                    // that does not parse fails as comms, the first of them, reports it).
                    let rec = NodeRecord::parse(&buf).map_err(CommsError::from)?;
                    comms.handle_node_record(rec.clone(), t)?;
                    ucd.handle_node_record(rec.clone())?;
                    rescue_mgr.handle_node_record(rec)?;
                    if keep_trajectories || v.rescue {
                        let (x, y) = v.last_xy;
                        v.traj.points.push((t, x, y));
                    }
                    v.inbox.push(Mail::new("NODE_REPORT_LOCAL", buf.as_str(), t));
                }
            }
            for e in ucd.iterate(true) {
                match e.rank {
                    Rank::Collision => near_miss_times.push(t),
                    Rank::NearMiss => close_encounter_times.push(t),
                    Rank::Clear => {}
                }
            }
            let ucd_out = ucd.take_postings();
            rec_all(&mut recorder, None, t, "uFldCollisionDetect", &ucd_out);
            rescue_mgr.iterate(t);
            let shore_out = rescue_mgr.take_postings();
            rec_all(&mut recorder, None, t, "uFldRescueMgr", &shore_out);
            pending_shore.extend(shore_out);
        }
        // 1 Hz: each rescue vehicle's uTimerScript posts RESCUE_REQUEST (bridged to shore).
        if k % 20 == 0 {
            for (i, v) in vehicles.iter().enumerate().filter(|(_, v)| v.rescue) {
                if recorder.is_some() {
                    let req = format!("vname={}", v.name);
                    rec!(
                        recorder,
                        Some(i),
                        t,
                        "RESCUE_REQUEST",
                        "uTimerScript",
                        RecValue::Str(&req)
                    );
                    rec!(recorder, None, t, "RESCUE_REQUEST", "uTimerScript", RecValue::Str(&req));
                }
                rescue_mgr.handle_rescue_request(&format!("vname={}", v.name), t)?;
            }
        }
        // 2 Hz: comms relay, contact managers, mission monitor.
        if k % 10 == 0 {
            for p in comms.iterate(t) {
                rec!(recorder, None, t, &p.var, "uFldNodeComms", rec_value(&p.value));
                let Some(dest) = p.var.strip_prefix("NODE_REPORT_") else { continue };
                let Some(report) = p.as_str() else { continue };
                let Some(vi) = vehicles.iter().position(|v| v.upper == dest) else { continue };
                let v = &mut vehicles[vi];
                rec!(recorder, Some(vi), t, "NODE_REPORT", "uFldNodeComms", RecValue::Str(report));
                // One parse for the contact manager and the sensor's contact positions (was
                // the manager's handle_node_report, i.e. this parse, then a second parse).
                let rec = NodeRecord::parse(report).map_err(ContactMgrError::from)?;
                let (name, xy) = (rec.name.clone(), (rec.x, rec.y));
                v.cm.handle_node_record(rec)?;
                if let (Some(x), Some(y)) = xy {
                    v.contacts.insert(name, (x, y));
                }
                v.deliver("NODE_REPORT", Value::Str(report.to_string()), t);
            }
            for (i, v) in vehicles.iter_mut().enumerate() {
                v.cm.iterate(t);
                for p in v.cm.take_postings() {
                    rec!(recorder, Some(i), t, &p.var, "pContactMgrV20", rec_value(&p.value));
                    v.deliver(&p.var, p.value.clone(), t);
                }
            }
            for (v, &(x, y)) in vehicles.iter_mut().zip(positions.iter()) {
                if monitor.out_of_bounds(x, y) {
                    v.ever_out = true;
                }
            }
            if monitor.evaluate(positions.iter().copied()) {
                cause = TerminationCause::OutOfBounds;
                end_time = t;
                ended = true;
            }
        }
        if !ended {
            if let Some(c) = termination(rescue_mgr.finished(), false, t, sc.time_limit) {
                cause = c;
                end_time = t;
                ended = true;
            }
        }
        if ended {
            break;
        }
    }
    // Rescues posted in the final iteration.
    for p in pending_shore.drain(..) {
        if p.var == "RESCUED_SWIMMER" {
            record_rescue(&p, end_time, &mut rescue_times);
        }
    }
    ccpa.finish();
    let totals = ucd.totals();
    let continuous = ccpa.totals();
    let total = swim.swimmers.len();
    let rescued = rescue_mgr.swimmers().values().filter(|s| s.rescued).count();
    let swimmer_rescued: Vec<bool> = (1..=swimmers.len())
        .map(|i| rescue_mgr.swimmers().get(&format!("p{i:02}")).is_some_and(|s| s.rescued))
        .collect();
    let swimmer_rescuer: Vec<String> = (1..=swimmers.len())
        .map(|i| match rescue_mgr.swimmers().get(&format!("p{i:02}")) {
            Some(s) if s.rescued => s.savior.clone(),
            _ => String::new(),
        })
        .collect();
    let time_to_rescue_all = (total > 0 && rescued == total)
        .then(|| rescue_times.iter().map(|r| r.0).fold(0.0, f64::max));
    let per_vehicle: Vec<VehicleResult> = vehicles
        .iter()
        .map(|v| VehicleResult {
            name: v.name.clone(),
            rescue: v.rescue,
            distance: v.distance,
            out_of_bounds: v.ever_out,
            rescues: rescue_mgr.rescues().get(&v.name).copied().unwrap_or(0),
        })
        .collect();
    Ok(MissionResult {
        seed,
        swimmers,
        swimmer_rescued,
        swimmer_rescuer,
        rescued,
        rescue_events: rescue_times,
        time_to_rescue_all,
        duration: end_time,
        cause,
        distance: per_vehicle.iter().filter(|v| v.rescue).map(|v| v.distance).sum(),
        close_encounters: totals.near_misses,
        near_misses: totals.collisions,
        encounters: totals.encounters,
        close_encounter_times,
        near_miss_times,
        continuous_close_encounters: continuous.near_misses,
        continuous_near_misses: continuous.collisions,
        out_of_bounds: per_vehicle.iter().filter(|v| v.rescue && v.out_of_bounds).count(),
        min_separation: ccpa.min_range_ever(),
        vehicles: per_vehicle,
        trajectories: vehicles
            .into_iter()
            .filter(|v| keep_trajectories || v.rescue)
            .map(|v| v.traj)
            .collect(),
    })
}

fn record_rescue(p: &Posting, t: f64, out: &mut Vec<(f64, String, String)>) {
    if let Some(s) = p.as_str() {
        let id = crate::posting::tok_string_parse(s, "id").unwrap_or("").to_string();
        let finder = crate::posting::tok_string_parse(s, "finder").unwrap_or("").to_string();
        out.push((t, id, finder));
    }
}

/// What the shoreside's postings do on the vehicles (uFldShoreBroker bridges, mmocic.md §1).
fn deliver_shore(
    vehicles: &mut [VehicleRt],
    p: &Posting,
    t: f64,
    rescues: &mut Vec<(f64, String, String)>,
) -> Result<(), RunError> {
    if let Some(dest) = p.var.strip_prefix("SWIMMER_ALERT_") {
        if let (Some(v), Some(s)) = (vehicles.iter_mut().find(|v| v.upper == dest), p.as_str()) {
            if let Some(sense) = v.sense.as_mut() {
                sense.on_swimmer_alert(s)?;
            }
            v.deliver("SWIMMER_ALERT", Value::Str(s.to_string()), t);
        }
        return Ok(());
    }
    match p.var.as_str() {
        "FOUND_SWIMMER" => {
            if let Some(s) = p.as_str() {
                for v in vehicles.iter_mut() {
                    if let Some(sense) = v.sense.as_mut() {
                        sense.on_found_swimmer(s)?;
                    }
                    v.deliver("FOUND_SWIMMER", Value::Str(s.to_string()), t);
                }
            }
        }
        "RESCUED_SWIMMER" => record_rescue(p, t - TICK, rescues),
        "RETURN_ALL" => {
            for v in vehicles.iter_mut() {
                v.deliver("RETURN", p.value.clone(), t);
            }
        }
        var => {
            // RESCUE_REGION and the rest go to every vehicle that subscribes.
            for v in vehicles.iter_mut() {
                v.deliver(var, p.value.clone(), t);
            }
        }
    }
    Ok(())
}

/// What the helm's postings do on its own vehicle (simulator, reporter, contact manager).
fn route_helm(v: &mut VehicleRt, out: &[behaviors::helm::Posting], t: f64) -> Result<(), RunError> {
    for p in out {
        match p.var.as_str() {
            "DESIRED_HEADING" => v.mail.desired_heading = p.value.as_f64(),
            "DESIRED_SPEED" => v.mail.desired_speed = p.value.as_f64(),
            "IVPHELM_SUMMARY" => {
                if let Some(s) = p.value.as_str() {
                    v.reporter.set_helm_summary(s, t);
                }
            }
            "IVPHELM_STATE" => {
                if let Some(s) = p.value.as_str() {
                    v.reporter.set_helm_state(s, t);
                    v.cm.set_helm_state(s);
                }
            }
            "IVPHELM_ALLSTOP" => {
                if let Some(s) = p.value.as_str() {
                    v.reporter.set_helm_allstop(s, t);
                }
            }
            "BCM_ALERT_REQUEST" => {
                if let Some(s) = p.value.as_str() {
                    v.cm.handle_alert_request(s).map_err(|source| RunError::AlertRequest {
                        vehicle: v.name.clone(),
                        source,
                    })?;
                }
            }
            _ => {}
        }
    }
    Ok(())
}
