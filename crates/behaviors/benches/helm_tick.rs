//! One helm decision (pHelmIvP Iterate) of a rescue vehicle with the real behaviors of the
//! standard registry on the authors' alpha_learn `.bhv` (nsplug-expanded with the launch
//! script's macros, vehicle sensing on): BHV_Neural_Network with the 8-vehicle hardware
//! team's network (16,10,5,2), 11 spawned BHV_AvdColregsV22 instances (one per contact) and
//! BHV_OpRegionV24, over course:0:359:360 x speed:0:3:31. Target: < 200 us per decision.
//!
//! * `mission`: every behavior builds its function every tick, no BHV_IPF (the trainer's
//!   in-process setting).
//! * `mission+bhv_ipf`: the same with BHV_IPF encoding and packetizing (pHelmIvP default).
//! * `nn_only`: the same helm inside the region without contacts: only the NN's function.
//!
//! Each tick feeds a fresh SECTOR_SENSOR_READING and NAV_HEADING (alternating between two
//! values) so the NN recomputes; the contacts' reports are refreshed as a contact manager
//! would. Set `HELM_TICK_ONLY=mission` to run one variant. Needs `../shared/data`.

// `criterion_group!` defines a public function it cannot document.
#![allow(missing_docs)]

use std::path::PathBuf;

use behaviors::helm::{BehaviorSet, Helm, HelmConfig, Mail};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ivp_functions::IvPDomain;
use mission_files::bhv::BhvFile;
use mission_files::nsplug::Nsplug;

fn learn_dir() -> PathBuf {
    mmocic_tests::data_path("moos-ivp-learn/missions/alpha_learn")
}

fn mission_bhv() -> BhvFile {
    let dir = learn_dir();
    let net = dir.join("net-bv/2025_09_09/neural_network_abe1.csv");
    let mut n = Nsplug::new();
    let net_s = net.display().to_string();
    for (k, v) in [
        ("VNAME", "abe"),
        ("VROLE", "rescue"),
        ("PRIMARY_BEHAVIOR", "NeuralNetwork"),
        ("PRIMARY_BEHAVIOR_WEIGHT", "100"),
        ("COLREGS_WEIGHT", "350"),
        ("NEURAL_NETWORK_CONFIG", net_s.as_str()),
        ("SWIMMER_SECTORS", "8"),
        ("VEHICLE_SECTORS", "8"),
        ("R_SENSE_VEHICLES", "yes"),
        ("START_POS", "13,-20"),
    ] {
        n.define(k, Some(v));
    }
    let path = dir.join("meta_vehicle.bhv");
    let text = n.expand_file(&path).expect("nsplug of meta_vehicle.bhv").to_text();
    BhvFile::parse(&text, &path).expect("alpha_learn .bhv parses")
}

/// Ownship during the ticks: 5 m outside the first edge of the training region (beyond the
/// op region's save distance, inside its halt distance) and still heading out, at 1 m/s, so
/// BHV_OpRegionV24 builds its recovery objective.
const OWN: (f64, f64, f64) = (-9.91, -17.61, 334.6);
/// Where ownship starts (inside the region, so the op region arms its save-polygon logic).
const OWN_IN: (f64, f64) = (-2.6, -33.0);

fn contact_report(k: usize, t: f64) -> String {
    // Contacts ahead within 12..20 m, heading roughly back at ownship (head-on encounters).
    let bearing = OWN.2 - 50.0 + 10.0 * k as f64;
    let range = 12.0 + (k % 4) as f64 * 2.5;
    let (x, y) =
        (OWN.0 + range * bearing.to_radians().sin(), OWN.1 + range * bearing.to_radians().cos());
    let hdg = (bearing + 180.0 + (k as f64 - 5.0) * 2.0).rem_euclid(360.0);
    format!("NAME=c{k:02},X={x:.1},Y={y:.1},SPD=1.2,HDG={hdg:.0},TYPE=kayak,LENGTH=3,TIME={t}")
}

fn nav(t: f64, pos: (f64, f64), heading: f64, reading: &str) -> Vec<Mail> {
    vec![
        Mail::new("NAV_X", pos.0, t),
        Mail::new("NAV_Y", pos.1, t),
        Mail::new("NAV_HEADING", heading, t),
        Mail::new("NAV_SPEED", 1.0, t),
        Mail::new("SECTOR_SENSOR_READING", reading, t),
    ]
}

const READINGS: [&str; 2] = [
    "0.947368,0,0,0,0.2,0,0,0,0.0909091,0.0909091,0.0909091,0,0,0,0.0909091,0.0909091",
    "0,0.5,0,0,0,0,0.3,0,0.0909091,0,0.0909091,0.0909091,0,0.0909091,0,0.0909091",
];

/// A helm after deploy with the 11 contact instances spawned; returns it and the next time.
fn helm(post_ipfs: bool, full: bool) -> (Helm, f64) {
    let pos = if full { (OWN.0, OWN.1) } else { OWN_IN };
    let contacts = if full { 11 } else { 0 };
    let mut d = IvPDomain::new();
    d.add_var("course", 0.0, 359.0, 360).expect("course");
    d.add_var("speed", 0.0, 3.0, 31).expect("speed");
    let mut cfg = HelmConfig::new(d, "abe");
    cfg.goals_mandatory = true;
    cfg.post_ipfs = post_ipfs;
    let reg = behaviors::bhv::standard_registry();
    let set = BehaviorSet::build(&[mission_bhv()], reg, &cfg.domain, "abe").expect("set");
    let mut helm = Helm::new(cfg, set);
    let t0 = 1000.0;
    helm.start(t0);
    let mut t = t0 + 1.0;
    // First iteration inside the region (the op region arms), then out with the contacts.
    let mut mails = nav(t, OWN_IN, OWN.2, READINGS[0]);
    mails.push(Mail::new("MOOS_MANUAL_OVERRIDE", "false", t));
    mails.push(Mail::new("DEPLOY", "true", t));
    for i in 0..3 {
        helm.on_mail(&mails, t);
        let out = helm.iterate(t);
        helm.echo(&out, t);
        t += 0.25;
        mails = nav(t, pos, OWN.2, READINGS[0]);
        for k in 0..contacts {
            mails.push(Mail::new("NODE_REPORT", contact_report(k, t), t));
            if i == 0 {
                let info = format!("name=c{k:02} # contact=c{k:02}");
                mails.push(Mail::new("CONTACT_INFO", info, t));
            }
        }
    }
    let spawned = helm.behaviors().names().iter().filter(|n| n.starts_with("avdcol_")).count();
    assert_eq!(spawned, contacts, "contact instances: {:?}", helm.behaviors().names());
    let r = helm.report();
    let active: Vec<&str> = r.active.iter().map(|a| a.0.as_str()).collect();
    let pieces: Vec<String> = r.active.iter().map(|a| format!("{}:{}", a.0, a.2)).collect();
    eprintln!("helm_tick pieces per function: {}", pieces.join(" "));
    let want: &[&str] =
        if full { &["neural_network_bhv1", "opreg"] } else { &["neural_network_bhv1"] };
    for b in want {
        assert!(active.contains(b), "{b} not active: {active:?}");
    }
    eprintln!(
        "helm_tick workload: {} behaviors, {} objective functions ({} pieces), active: {}",
        helm.behaviors().len(),
        r.ofnum,
        r.total_pcs_formed,
        active.join(",")
    );
    (helm, t)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("helm_tick");
    let only = std::env::var("HELM_TICK_ONLY").unwrap_or_default();
    for (label, ipf, full) in
        [("mission", false, true), ("mission+bhv_ipf", true, true), ("nn_only", false, false)]
    {
        if !only.is_empty() && !only.split(',').any(|o| o == label) {
            continue;
        }
        let (mut h, mut t) = helm(ipf, full);
        let (pos, contacts, fns) = if full { ((OWN.0, OWN.1), 11, 13) } else { (OWN_IN, 0, 1) };
        let mut k = 0usize;
        g.bench_function(label, |b| {
            b.iter(|| {
                // A new sensor reading and heading every tick; contact reports every tick.
                let i = k % 2;
                let mut mails = nav(t, pos, OWN.2 + i as f64, READINGS[i]);
                for c in 0..contacts {
                    mails.push(Mail::new("NODE_REPORT", contact_report(c, t), t));
                }
                h.on_mail(&mails, t);
                let out = h.iterate(black_box(t));
                let n = out.len();
                h.echo(&out, t);
                k += 1;
                // Time stands still (0.25 s steps would move contacts out of range over
                // millions of iterations); the fresh mail still forces a full decision.
                t += 1e-9;
                black_box(n)
            })
        });
        // The workload held for every measured tick (nothing completed or went idle).
        let r = h.report();
        assert_eq!((r.ofnum, r.halted), (fns, false), "{label}: workload changed while measuring");
    }
    // The encoder alone: the 13 functions of the `mission` workload (taken from one tick's
    // BHV_IPF packets, reassembled and decoded), encoded as IvPFunctionToString does.
    if only.is_empty() || only.split(',').any(|o| o == "encode_13") {
        let (mut h, t) = helm(true, true);
        let mut mails = nav(t, (OWN.0, OWN.1), OWN.2, READINGS[1]);
        for c in 0..11 {
            mails.push(Mail::new("NODE_REPORT", contact_report(c, t), t));
        }
        h.on_mail(&mails, t);
        let out = h.iterate(t);
        let mut by_bhv: Vec<(String, Vec<String>)> = Vec::new();
        for p in out.iter().filter(|p| p.var == "BHV_IPF") {
            let Some(v) = p.value.as_str() else { continue };
            match by_bhv.iter_mut().find(|(a, _)| *a == p.aux) {
                Some((_, ps)) => ps.push(v.to_string()),
                None => by_bhv.push((p.aux.clone(), vec![v.to_string()])),
            }
        }
        let fns: Vec<ivp_functions::IvPFunction> = by_bhv
            .iter()
            .map(|(_, ps)| {
                let text = ivp_functions::unpacketize(ps).expect("packets");
                ivp_functions::decode(&text).expect("decodes")
            })
            .collect();
        assert_eq!(fns.len(), 13, "13 functions");
        let pieces: usize = fns.iter().map(|f| f.pdmap().len()).sum();
        let bytes: usize =
            fns.iter().map(|f| ivp_functions::encode(f).expect("encodes").len()).sum();
        eprintln!("encode_13 workload: {pieces} pieces, {bytes} bytes encoded");
        g.bench_function("encode_13", |b| {
            b.iter(|| {
                let mut n = 0usize;
                for f in &fns {
                    n += ivp_functions::encode(black_box(f)).map_or(0, |s| s.len());
                }
                black_box(n)
            })
        });
    }
    // The NN behavior's own objective (course x speed ZAIC_PEAKs coupled 50/50).
    if only.is_empty() || only.split(',').any(|o| o == "nn_objective") {
        let mut d = IvPDomain::new();
        d.add_var("course", 0.0, 359.0, 360).expect("course");
        d.add_var("speed", 0.0, 3.0, 31).expect("speed");
        let mut k = 0u32;
        g.bench_function("nn_objective", |b| {
            b.iter(|| {
                k = k.wrapping_add(1);
                let course = 10.4 + (k % 7) as f64;
                let f = behaviors::bhv::nn::sensor_objective(&d, course, 0.37, 100.0);
                black_box(f.map(|f| f.pdmap().len()).unwrap_or(0))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
