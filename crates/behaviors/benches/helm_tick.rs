//! One helm tick (pHelmIvP Iterate) for a training-like vehicle: an NN-like coupled function
//! (OF_Coupler of two ZAIC_PEAKs), 11 spawned COLREGs-like contact behaviors (OF_Reflector over
//! a CPA closure, uniform pieces course:3 x speed:3) and an op-region-like coupled function,
//! domain course:0:359:360 x speed:0:3:31.
//!
//! * `full`: the behaviors build their functions every tick (reflectors included), no BHV_IPF.
//! * `engine`: the behaviors hand out pre-built functions: helm bookkeeping + solver only.
//! * `full+bhv_ipf`: as `full`, with BHV_IPF encoding and packetizing (pHelmIvP default).

use std::path::Path;

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext, ParamError};
use behaviors::cpa::CpaEngine;
use behaviors::helm::{BehaviorSet, Helm, HelmConfig, Mail};
use behaviors::registry::Registry;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use ivp_functions::builders::{couple, AofNative, Reflector, ZaicPeak};
use ivp_functions::{IvPDomain, IvPFunction};
use mission_files::bhv::BhvFile;

const BHV: &str = "
initialize AVOID = true
initialize DEPLOY = true
set MODE = ACTIVE {
  DEPLOY = true
} INACTIVE
Behavior = BHV_Neural_Network
{
  name = neural_network_bhv1
  pwt = 100
  condition = MODE==ACTIVE
}
Behavior = BHV_OpRegionV24
{
  name = opreg
  pwt = 300
  condition = MODE==ACTIVE
}
Behavior = BHV_AvdColregsV22
{
  name = avdcol_
  pwt = 350
  condition = AVOID = true
  condition = MODE==ACTIVE
  updates = CONTACT_INFO
  templating = spawn
}
";

fn peak(domain: &IvPDomain, course: f64, speed: f64) -> Option<IvPFunction> {
    let mut c = ZaicPeak::new(domain, "course").ok()?;
    c.set_params(course, 10.0, 120.0, 20.0, 0.0, 100.0, 0).ok()?;
    c.set_value_wrap(true);
    let mut s = ZaicPeak::new(domain, "speed").ok()?;
    s.set_params(speed, 0.2, 1.5, 20.0, 0.0, 100.0, 0).ok()?;
    couple(c.extract().ok()?, s.extract().ok()?, 50.0, 50.0).ok()
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Nn,
    OpRegion,
    Colregs,
}

struct BenchBhv {
    core: BehaviorCore,
    kind: Kind,
    cached: Option<Option<IvPFunction>>,
    use_cache: bool,
    /// Contact behaviors build a small coupled function instead of a reflector.
    small: bool,
}

impl BenchBhv {
    fn make(&self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        let d = ctx.domain;
        let f = match self.kind {
            Kind::Nn => peak(d, 137.0, 1.4),
            Kind::OpRegion => peak(d, 250.0, 0.8),
            Kind::Colregs if self.small => {
                ctx.contacts.get(&self.core.contact)?;
                peak(d, 20.0 * (self.core.name().len() as f64), 2.0)
            }
            Kind::Colregs => {
                // Contact position from the ledger; utility ramps with the CPA distance.
                let c = ctx.contacts.get(&self.core.contact)?;
                let (cx, cy) = (c.record.x?, c.record.y?);
                let (ch, cv) = (c.record.heading.unwrap_or(0.0), c.record.speed.unwrap_or(0.0));
                let cpa = CpaEngine::new(cx, cy, ch, cv, 0.0, 0.0);
                let aof = AofNative(|x: &[f64]| {
                    let d = cpa.eval_cpa(x[0], x[1], 120.0);
                    ((d - 10.0) / 3.0).clamp(0.0, 1.0) * 100.0
                });
                let mut r = Reflector::new(d).ok()?;
                r.set_params(
                    "uniform_piece=discrete@course:3,speed:3 # uniform_grid=course:9,speed:6",
                )
                .ok()?;
                r.build(&aof, true).ok()
            }
        }?;
        Some(f.with_pwt(self.core.pwt()))
    }
}

impl Behavior for BenchBhv {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }
    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        if param == "contact" {
            self.core.contact = value.to_string();
            return Ok(true);
        }
        Ok(false)
    }
    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        if self.use_cache {
            if self.cached.is_none() {
                self.cached = Some(self.make(ctx));
            }
            return self.cached.clone().flatten();
        }
        self.make(ctx)
    }
    fn is_constraint(&self) -> bool {
        self.kind == Kind::Colregs
    }
    fn is_contact_behavior(&self) -> bool {
        self.kind == Kind::Colregs
    }
}

fn registry(use_cache: bool, small: bool) -> Registry {
    let mut r = Registry::new();
    for (name, kind) in [
        ("BHV_Neural_Network", Kind::Nn),
        ("BHV_OpRegionV24", Kind::OpRegion),
        ("BHV_AvdColregsV22", Kind::Colregs),
    ] {
        r.register(name, move |core| {
            Box::new(BenchBhv { core, kind, cached: None, use_cache, small })
        });
    }
    r
}

fn helm(use_cache: bool, post_ipfs: bool, small: bool) -> (Helm, f64) {
    let mut d = IvPDomain::new();
    d.add_var("course", 0.0, 359.0, 360).expect("course");
    d.add_var("speed", 0.0, 3.0, 31).expect("speed");
    let mut cfg = HelmConfig::new(d, "abe");
    cfg.start_engaged = true;
    cfg.goals_mandatory = true;
    cfg.post_ipfs = post_ipfs;
    let file = BhvFile::parse(BHV, Path::new("bench.bhv")).expect("bench .bhv parses");
    let set =
        BehaviorSet::build(&[file], registry(use_cache, small), &cfg.domain, "abe").expect("set");
    let mut helm = Helm::new(cfg, set);
    let t0 = 1000.0;
    helm.start(t0);
    let mut mails: Vec<Mail> = ["NAV_X", "NAV_Y", "NAV_HEADING", "NAV_SPEED"]
        .iter()
        .map(|v| Mail::new(v, 0.0, t0 + 1.0))
        .collect();
    for k in 0..11 {
        let name = format!("c{k:02}");
        let a = k as f64 * 32.7;
        let (x, y) = (25.0 * a.to_radians().sin(), 25.0 * a.to_radians().cos());
        let report = format!(
            "NAME={name},X={x:.1},Y={y:.1},SPD=1.2,HDG={:.0},TIME={}",
            (a + 180.0) % 360.0,
            t0 + 1.0
        );
        mails.push(Mail::new("NODE_REPORT", report, t0 + 1.0));
        mails.push(Mail::new("CONTACT_INFO", format!("name={name} # contact={name}"), t0 + 1.0));
    }
    helm.on_mail(&mails, t0 + 1.0);
    let out = helm.iterate(t0 + 1.0);
    helm.echo(&out, t0 + 1.0);
    assert_eq!(helm.behaviors().len(), 13, "11 contact instances + NN + op region");
    assert_eq!(helm.report().ofnum, 13, "every behavior produces a function");
    (helm, t0 + 1.25)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("helm_tick");
    let only = std::env::var("HELM_TICK_ONLY").unwrap_or_default();
    for (label, cache, ipf, small) in [
        ("full", false, false, false),
        ("engine", true, false, false),
        ("full+bhv_ipf", false, true, false),
        ("small_functions", false, false, true),
    ] {
        if !only.is_empty() && !only.split(',').any(|o| o == label) {
            continue;
        }
        let (mut h, t) = helm(cache, ipf, small);
        g.bench_function(label, |b| {
            b.iter(|| {
                let out = h.iterate(black_box(t));
                black_box(out.len())
            })
        });
    }
    // The solver alone on the same 13 functions (the engine's own cost is the difference).
    for (label, small) in [("solver_only", false), ("solver_only_small", true)] {
        if !only.is_empty() && !only.split(',').any(|o| o == label) {
            continue;
        }
        let (h, _) = helm(true, false, small);
        let fns = solved_functions(&h, small);
        g.bench_function(label, |b| {
            let mut p = ivp_functions::IvPProblem::with_helm_domain(h.config().domain.clone());
            b.iter(|| {
                p.clear();
                for f in &fns {
                    p.add_function(f.clone());
                }
                black_box(p.solve().map(|d| d.utility).unwrap_or(0.0))
            })
        });
    }
    g.finish();
}

/// The functions of the last tick, rebuilt exactly as the behaviors build them.
fn solved_functions(h: &Helm, small: bool) -> Vec<IvPFunction> {
    let d = h.config().domain.clone();
    let mut out = vec![];
    let mut names: Vec<String> = h.behaviors().names();
    names.sort();
    for n in names {
        let b = h.behaviors().behavior(&n).expect("behavior");
        let bench = BenchBhv {
            core: b.core().clone(),
            kind: if n.starts_with("avdcol_") {
                Kind::Colregs
            } else if n == "opreg" {
                Kind::OpRegion
            } else {
                Kind::Nn
            },
            cached: None,
            use_cache: false,
            small,
        };
        let info = h.info();
        let ctx =
            HelmContext { info, iteration: 1, domain: &d, ownship: "abe", contacts: h.ledger() };
        if let Some(f) = bench.make(&ctx) {
            out.push(f);
        }
    }
    out
}

criterion_group!(benches, bench);
criterion_main!(benches);
