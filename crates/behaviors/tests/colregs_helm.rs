//! BHV_AvdColregsV22 through the helm (behaviors.md §4.2, §6; helm.md templating): a `.bhv`
//! template with `templating = spawn` / `updates = CONTACT_INFO` posts its alert request at
//! helm start; a minimal contact manager (the pContactMgrV20 alert rule of behaviors.md §6.2,
//! driven by the request the helm really posted) answers with CONTACT_INFO when a contact's
//! NODE_REPORTs put it inside the alert; the helm spawns `avdcol_<contact>` per contact, the
//! instances run the real COLREGs logic (modes checked against `colregs_trace.txt`), and they
//! die when the contact opens beyond 1.1 × completed_dist or goes silent.

mod colregs_support;

use std::collections::BTreeSet;

use behaviors::cpa::CpaEngine;
use behaviors::helm::{BehaviorSet, Helm, HelmConfig, Mail, Posting};
use behaviors::Pose;
use colregs_support::*;
use mission_files::bhv::BhvFile;

const T0: f64 = 100.0;

/// The mission's COLREGs template (moos-ivp-learn alpha_learn meta_vehicle.bhv, COLREGS_WEIGHT
/// 350) with per-contact status postings so the test can watch the instances' modes.
const BHV: &str = "\
initialize AVOID = true

Behavior = BHV_AvdColregsV22
{
  name       = avdcol_
  pwt        = 350
  condition  = AVOID = true
  updates    = CONTACT_INFO
  endflag    = CONTACT_RESOLVED = $[CONTACT]
  templating = spawn

             contact = to-be-set
    on_no_contact_ok = true
         extrapolate = true
               decay = 30,60

         headon_only = false
        use_refinery = true

      pwt_outer_dist = 20
      pwt_inner_dist = 10
      completed_dist = 30
   min_util_cpa_dist = 10
   max_util_cpa_dist = 13
           pwt_grade = linear
post_per_contact_info = true
}
";

fn helm(contact_max_age: f64) -> Helm {
    let file = match BhvFile::parse(BHV, std::path::Path::new("colregs.bhv")) {
        Ok(f) => f,
        Err(e) => panic!("test .bhv does not parse: {e}"),
    };
    let mut cfg = HelmConfig::new(helm_domain(), "abe");
    cfg.contact_max_age = contact_max_age;
    let reg = behaviors::bhv::standard_registry();
    let set = match BehaviorSet::build(&[file], reg, &cfg.domain, &cfg.community) {
        Ok(s) => s,
        Err(e) => panic!("behavior set: {e}"),
    };
    Helm::new(cfg, set)
}

/// One parsed BCM_ALERT_REQUEST (the fields this test's manager uses).
#[derive(Debug, Clone)]
struct Alert {
    id: String,
    on_var: String,
    on_val: String,
    alert_range: f64,
    cpa_range: f64,
}

fn parse_alert(req: &str) -> Alert {
    let mut a = Alert {
        id: String::new(),
        on_var: String::new(),
        on_val: String::new(),
        alert_range: -1.0,
        cpa_range: -1.0,
    };
    for part in req.split(',') {
        let Some((k, v)) = part.split_once('=') else { panic!("bad alert field '{part}'") };
        let num = || match v.trim().parse::<f64>() {
            Ok(x) => x,
            Err(_) => panic!("bad number in '{part}'"),
        };
        match k.trim() {
            "id" => a.id = v.trim().to_string(),
            "on_flag" => {
                let Some((var, val)) = v.split_once('=') else { panic!("bad on_flag '{v}'") };
                a.on_var = var.trim().to_string();
                a.on_val = val.trim().to_string();
            }
            "alert_range" => a.alert_range = num(),
            "cpa_range" => a.cpa_range = num(),
            other => panic!("unexpected alert field '{other}'"),
        }
    }
    a
}

/// The pContactMgrV20 alert rule for fresh reports (§6.2): applies iff range ≤ cpa_range and
/// (range ≤ alert_range or CPA along the current tracks (tol 36000 s) ≤ alert_range); on-flags
/// are posted on the not-applied → applied transition, with `$[VNAME]` expanded.
struct ContactMgr {
    alert: Alert,
    applied: BTreeSet<String>,
}

impl ContactMgr {
    fn update(&mut self, os: Pose, contacts: &[(&str, Pose)], t: f64) -> Vec<Mail> {
        let mut out = Vec::new();
        for (name, cn) in contacts {
            let range = (os.x - cn.x).hypot(os.y - cn.y);
            let e = CpaEngine::new(cn.x, cn.y, cn.heading, cn.speed, os.x, os.y);
            let cpa = e.eval_cpa(os.heading, os.speed, 36000.0);
            let a = &self.alert;
            let applies = range <= a.cpa_range && (range <= a.alert_range || cpa <= a.alert_range);
            if applies && self.applied.insert(name.to_string()) {
                let val = a.on_val.replace("$[VNAME]", name);
                out.push(Mail::new(&a.on_var, val, t));
            } else if !applies {
                self.applied.remove(*name);
            }
        }
        out
    }
}

fn node_report(name: &str, p: Pose, t: f64) -> Mail {
    let r = format!(
        "NAME={name},X={},Y={},SPD={},HDG={},TYPE=kayak,GROUP=blue,TIME={t},LENGTH=3",
        p.x, p.y, p.speed, p.heading
    );
    Mail::new("NODE_REPORT", r, t)
}

fn nav(os: Pose, t: f64) -> Vec<Mail> {
    vec![
        Mail::new("NAV_X", os.x, t),
        Mail::new("NAV_Y", os.y, t),
        Mail::new("NAV_HEADING", os.heading, t),
        Mail::new("NAV_SPEED", os.speed, t),
    ]
}

fn strs<'a>(p: &'a [Posting], var: &str) -> Vec<&'a str> {
    p.iter().filter(|x| x.var == var).filter_map(|x| x.value.as_str()).collect()
}

fn last_f64(p: &[Posting], var: &str) -> Option<f64> {
    p.iter().rev().find(|x| x.var == var).and_then(|x| x.value.as_f64())
}

/// What happened at one iteration (relative time `t`).
struct Tick {
    t: f64,
    out: Vec<Posting>,
    names: Vec<String>,
}

/// Ownship (0,0) heading 0 at 1.2 m/s on a straight line (as the golden traces, not following
/// the helm); `ben` head-on as in the `headon` trace, `cal` crossing from port as in
/// `standon_full`, `dan` far away and never alerted. `cal` stops reporting at `cal_silent`.
fn run(t_end: f64, cal_silent: f64, contact_max_age: f64) -> (Vec<Tick>, String) {
    let mut h = helm(contact_max_age);
    // pHelmIvP iterates its behaviors only 1 s after start: start so that t = 0 runs.
    let start = h.start(T0 - 1.0);
    let reqs = strs(&start, "BCM_ALERT_REQUEST");
    assert_eq!(reqs.len(), 1, "one alert request at helm start: {start:?}");
    let request = reqs[0].to_string();
    let mut mgr = ContactMgr { alert: parse_alert(&request), applied: BTreeSet::new() };
    h.echo(&start, T0 - 1.0);
    let mut os = pose0((0.0, 0.0, 0.0, 1.2));
    let mut ben = pose0((2.0, 30.0, 180.0, 1.2));
    let mut cal = pose0((-22.0, 22.0, 90.0, 1.2));
    let mut dan = pose0((200.0, 200.0, 0.0, 1.0));
    let mut ticks = Vec::new();
    let steps = (t_end / 0.25).round() as usize;
    let mut pending: Vec<Mail> = Vec::new();
    for i in 0..=steps {
        let t = i as f64 * 0.25;
        let now = T0 + t;
        let mut mail = nav(os, now);
        mail.push(Mail::new("MOOS_MANUAL_OVERRIDE", "false", now));
        mail.push(node_report("ben", ben, now));
        if t < cal_silent {
            mail.push(node_report("cal", cal, now));
        }
        mail.push(node_report("dan", dan, now));
        // Last iteration's contact-manager postings arrive now (one MOOS hop).
        mail.append(&mut pending);
        h.on_mail(&mail, now);
        let out = h.iterate(now);
        h.echo(&out, now);
        let mut contacts = vec![("ben", ben), ("dan", dan)];
        if t < cal_silent {
            contacts.push(("cal", cal));
        }
        pending = mgr.update(os, &contacts, now);

        ticks.push(Tick { t, out, names: h.behaviors().names() });
        os = advance(os, 0.25);
        ben = advance(ben, 0.25);
        cal = advance(cal, 0.25);
        dan = advance(dan, 0.25);
    }
    (ticks, request)
}

fn at(ticks: &[Tick], t: f64) -> &Tick {
    match ticks.iter().find(|k| (k.t - t).abs() < 1e-9) {
        Some(k) => k,
        None => panic!("no tick at t={t}"),
    }
}

/// The instance's mode as last posted up to `t` (the helm posts a behavior's unchanged
/// value only once).
fn mode_at<'a>(ticks: &'a [Tick], t: f64, contact: &str) -> Option<&'a str> {
    let var = format!("COLREGS_AVOID_MODE_{}", contact.to_ascii_uppercase());
    last_upto(ticks, t, &var)
}

fn last_upto<'a>(ticks: &'a [Tick], t: f64, var: &str) -> Option<&'a str> {
    ticks.iter().filter(|k| k.t <= t + 1e-9).flat_map(|k| strs(&k.out, var)).last()
}

#[test]
fn spawn_run_and_death_per_contact() {
    let (ticks, request) = run(40.0, 25.0, 5.0);
    // The template's alert request, exactly as the original prints it.
    assert_eq!(
        request,
        "id=avdcol_, on_flag=CONTACT_INFO=name=$[VNAME] # contact=$[VNAME],alert_range=20, \
         cpa_range=30"
    );

    // Spawn events: one per alerted contact, named prefix + contact, seeded with the update.
    let spawns: Vec<(f64, String)> = ticks
        .iter()
        .flat_map(|k| {
            strs(&k.out, "IVPHELM_LIFE_EVENT")
                .into_iter()
                .filter(|s| s.contains("event=spawn"))
                .map(move |s| (k.t, s.to_string()))
        })
        .collect();
    assert_eq!(spawns.len(), 2, "{spawns:?}");
    // ben: range 29.47 ≤ 30 and CPA 2 ≤ 20 at t = 0.25, the manager's post reaches the helm
    // one iteration later.
    assert_eq!(spawns[0].0, 0.5);
    assert!(
        spawns[0].1.contains(
            "bname=avdcol_ben, btype=BHV_AvdColregsV22, event=spawn, seed=name=ben # contact=ben"
        ),
        "{spawns:?}"
    );
    assert!(spawns[1].1.contains("bname=avdcol_cal, btype=BHV_AvdColregsV22, event=spawn"));
    assert!(ticks.iter().all(|k| !k.names.iter().any(|n| n.contains("dan"))));

    // The head-on instance follows the golden `headon` trace (headon mode from the start,
    // relevance 0 until R < 20, pwt 232.73 at t = 7) and the crossing instance the
    // `standon_full` trace (stand-on, unsure, then in extremis once R ≤ 13 and CPA ≤ 10).
    assert_eq!(mode_at(&ticks, 3.0, "ben"), Some("headon"));
    assert_eq!(mode_at(&ticks, 7.0, "ben"), Some("headon"));
    assert_eq!(mode_at(&ticks, 10.0, "ben"), Some("cpa"));
    let pwt = last_f64(&at(&ticks, 7.0).out, "COLREGS_AVOID_PWT_BEN");
    assert!(pwt.is_some_and(|p| (p - 232.7271).abs() < 1e-3), "ben pwt {pwt:?}");
    assert_eq!(mode_at(&ticks, 6.5, "cal"), Some("none"));
    assert_eq!(mode_at(&ticks, 8.0, "cal"), Some("standon:unsure"));
    assert_eq!(mode_at(&ticks, 12.0, "cal"), Some("standon:inextremis"));
    let pwt = last_f64(&at(&ticks, 12.0).out, "COLREGS_AVOID_PWT_CAL");
    assert!(pwt.is_some_and(|p| (p - 323.82).abs() < 0.01), "cal pwt {pwt:?}");

    // The helm solves the sum: at t = 7 both functions count (ben 232.7 head-on, cal 26.8
    // stand-on); a head-on encounter is resolved by a starboard turn.
    let k7 = at(&ticks, 7.0);
    assert_eq!(last_upto(&ticks, 7.0, "IVPHELM_BHV_ACTIVE"), Some("avdcol_ben,avdcol_cal"));
    let hdg = last_f64(&k7.out, "DESIRED_HEADING");
    assert!(hdg.is_some_and(|h| h > 0.0 && h < 180.0), "desired heading {hdg:?}");

    // ben opens beyond 1.1 × 30 = 33 m (R = 2.4 (t − 12.5) along y): completes with its
    // endflag and dies at that iteration.
    let resolved: Vec<(f64, &str)> = ticks
        .iter()
        .flat_map(|k| strs(&k.out, "CONTACT_RESOLVED").into_iter().map(move |s| (k.t, s)))
        .collect();
    assert_eq!(resolved.len(), 2, "{resolved:?}");
    let (t_ben, who) = resolved[0];
    assert_eq!(who, "ben");
    let r_at = |t: f64| 2.0f64.hypot(30.0 - 2.4 * t);
    assert!(r_at(t_ben) >= 33.0 && r_at(t_ben - 0.25) < 33.0, "ben resolved at t={t_ben}");
    let death = |name: &str| {
        ticks
            .iter()
            .find(|k| {
                strs(&k.out, "IVPHELM_LIFE_EVENT")
                    .iter()
                    .any(|s| s.contains(&format!("bname={name},")) && s.contains("event=death"))
            })
            .map(|k| k.t)
    };
    assert_eq!(death("avdcol_ben"), Some(t_ben));
    assert!(!at(&ticks, t_ben + 0.5).names.contains(&"avdcol_ben".to_string()));

    // cal goes silent at t = 25 (R ≈ 7.9 < 33, so not by range): with contact_max_age 5 the
    // ledger keeps a contact a behavior reasons about for 2 × 5 s, then the instance is
    // completed as "contact gone" and dies.
    let (t_cal, who) = resolved[1];
    assert_eq!(who, "cal");
    assert!(t_cal > 25.0 + 10.0 - 0.5 && t_cal <= 25.0 + 10.0 + 0.5, "cal resolved at {t_cal}");
    assert_eq!(death("avdcol_cal"), Some(t_cal));
    assert!(at(&ticks, 40.0).names.is_empty(), "{:?}", at(&ticks, 40.0).names);
}
