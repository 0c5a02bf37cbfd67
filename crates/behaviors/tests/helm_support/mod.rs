//! Shared helpers for the helm tests: simple test behaviors and posting queries.
#![allow(dead_code, unused_imports)]

use std::collections::BTreeMap;
use std::path::Path;

use behaviors::behavior::{Behavior, BehaviorCore, HelmContext, ParamError};
use behaviors::helm::{BehaviorSet, Helm, HelmConfig, Mail, Posting};
use behaviors::info_buffer::Value;
use behaviors::registry::Registry;
use ivp_functions::builders::{couple, ZaicPeak};
use ivp_functions::{IvPBox, IvPDomain, IvPFunction, PdMap};
use mission_files::bhv::BhvFile;

pub(crate) use mmocic_tests::data_dir;

/// course:0:359:360 x speed:0:3:31.
pub(crate) fn domain() -> IvPDomain {
    let mut d = IvPDomain::new();
    d.add_var("course", 0.0, 359.0, 360).expect("course");
    d.add_var("speed", 0.0, 3.0, 31).expect("speed");
    d
}

/// An NN-like coupled function: ZAIC_PEAK on course (wrap) and on speed, coupled 50/50.
pub(crate) fn peak_fn(domain: &IvPDomain, course: f64, speed: f64) -> Option<IvPFunction> {
    let mut c = ZaicPeak::new(domain, "course").ok()?;
    c.set_params(course, 0.0, 180.0, 0.0, 0.0, 100.0, 0).ok()?;
    c.set_value_wrap(true);
    let mut s = ZaicPeak::new(domain, "speed").ok()?;
    s.set_params(speed, 0.0, 2.0, 0.0, 0.0, 100.0, 0).ok()?;
    couple(c.extract().ok()?, s.extract().ok()?, 50.0, 50.0).ok()
}

/// What a test behavior produces.
#[derive(Debug, Clone)]
pub(crate) enum Output {
    /// No function.
    Nothing,
    /// A coupled ZAIC_PEAK (course, speed) function.
    Peak { course: f64, speed: f64 },
    /// A constant function over the given domain variables.
    Constant { vars: Vec<&'static str>, value: f64 },
}

/// A behavior that accepts every parameter, remembers them and produces a fixed function.
/// Special parameters: `test_complete_var` (complete when that variable is `true`),
/// `test_error_var` (post BHV_ERROR when that variable is `true`), `contact`.
pub(crate) struct TestBhv {
    pub core: BehaviorCore,
    pub params: BTreeMap<String, String>,
    pub output: Output,
    pub constraint: bool,
    pub contact_bhv: bool,
    pub start_post: Option<(String, String)>,
}

impl TestBhv {
    pub(crate) fn new(core: BehaviorCore, output: Output) -> Self {
        TestBhv {
            core,
            params: BTreeMap::new(),
            output,
            constraint: false,
            contact_bhv: false,
            start_post: None,
        }
    }

    fn build(&self, domain: &IvPDomain) -> Option<IvPFunction> {
        match &self.output {
            Output::Nothing => None,
            Output::Peak { course, speed } => {
                let f = peak_fn(domain, *course, *speed)?;
                Some(f.with_pwt(self.core.pwt()))
            }
            Output::Constant { vars, value } => {
                let sub = domain.sub_domain(vars)?;
                let bounds: Vec<(i32, i32)> =
                    sub.vars().iter().map(|v| (0, v.points() as i32 - 1)).collect();
                let b = IvPBox::constant(&bounds, *value).ok()?;
                let m = PdMap::new(sub, vec![b]).ok()?;
                Some(IvPFunction::new(m).with_pwt(self.core.pwt()))
            }
        }
    }
}

impl Behavior for TestBhv {
    fn core(&self) -> &BehaviorCore {
        &self.core
    }
    fn core_mut(&mut self) -> &mut BehaviorCore {
        &mut self.core
    }
    fn set_param(&mut self, param: &str, value: &str) -> Result<bool, ParamError> {
        // Like a real behavior, the common parameters are not ours (updates try us first).
        if mission_files::bhv::is_common_name(param) {
            return Ok(false);
        }
        if param == "contact" {
            self.core.contact = value.to_string();
        }
        if param == "bad_param" {
            return Ok(false);
        }
        if param == "bad_value" && value == "bad" {
            return Err(ParamError::bad(param, value, "test refuses 'bad'"));
        }
        self.params.insert(param.to_string(), value.to_string());
        Ok(true)
    }
    fn on_helm_start(&mut self, _ctx: &HelmContext<'_>) {
        if let Some((var, val)) = self.start_post.clone() {
            let val = val.replace("$NAME", self.core.name());
            self.core.post_message(&var, val);
        }
    }
    fn on_run_state(&mut self, ctx: &HelmContext<'_>) -> Option<IvPFunction> {
        if let Some(v) = self.params.get("test_error_var") {
            if ctx.info.string(v) == Some("true") {
                self.core.post_error("test error");
                return None;
            }
        }
        if let Some(v) = self.params.get("test_silent_var") {
            if ctx.info.string(v) == Some("true") {
                return None;
            }
        }
        if let Some(v) = self.params.get("test_complete_var") {
            if ctx.info.string(v) == Some("true") {
                self.core.set_complete();
                return None;
            }
        }
        self.build(ctx.domain)
    }
    fn may_skip_run(&self) -> bool {
        self.params.contains_key("test_reuse")
    }
    fn need_to_run(&mut self, _ctx: &HelmContext<'_>) -> bool {
        // With test_reuse: run once, then ask the helm to reuse the function.
        let first = !self.params.contains_key("test_ran");
        self.params.insert("test_ran".into(), "1".into());
        first
    }
    fn is_constraint(&self) -> bool {
        self.constraint
    }
    fn is_contact_behavior(&self) -> bool {
        self.contact_bhv
    }
}

/// A registry with test versions of the mission's behavior types.
pub(crate) fn mission_registry() -> Registry {
    let mut r = Registry::new();
    r.register("BHV_Neural_Network", |c| {
        Box::new(TestBhv::new(c, Output::Peak { course: 90.0, speed: 1.5 }))
    });
    r.register("BHV_FollowCOM", |c| {
        Box::new(TestBhv::new(c, Output::Peak { course: 90.0, speed: 1.5 }))
    });
    r.register("BHV_Waypoint", |c| {
        Box::new(TestBhv::new(c, Output::Peak { course: 270.0, speed: 1.0 }))
    });
    r.register("BHV_StationKeep", |c| {
        Box::new(TestBhv::new(c, Output::Peak { course: 0.0, speed: 0.0 }))
    });
    r.register("BHV_OpRegionV24", |c| Box::new(TestBhv::new(c, Output::Nothing)));
    r.register("BHV_AvdColregsV22", |c| {
        let mut b = TestBhv::new(c, Output::Peak { course: 180.0, speed: 2.0 });
        b.constraint = true;
        b.contact_bhv = true;
        b.start_post = Some((
            "BCM_ALERT_REQUEST".to_string(),
            "id=$NAME, on_flag=CONTACT_INFO=name=$[VNAME] # contact=$[VNAME],alert_range=20, cpa_range=30".to_string(),
        ));
        Box::new(b)
    });
    r
}

/// Parse `.bhv` text.
pub(crate) fn bhv(text: &str, name: &str) -> BhvFile {
    match BhvFile::parse(text, Path::new(name)) {
        Ok(f) => f,
        Err(e) => panic!("test .bhv does not parse: {e}"),
    }
}

/// Build a helm from `.bhv` text with the test registry.
pub(crate) fn helm_from(text: &str, cfg: HelmConfig) -> Helm {
    let files = vec![bhv(text, "test.bhv")];
    let set = match BehaviorSet::build(&files, mission_registry(), &cfg.domain, &cfg.community) {
        Ok(s) => s,
        Err(e) => panic!("behavior set: {e}"),
    };
    Helm::new(cfg, set)
}

/// Build an engaged helm named `abe` on `domain` from `.bhv` text (read as `name`) with a
/// registry of the real behaviors that `register` adds.
pub(crate) fn helm_registered(
    text: &str,
    name: &str,
    domain: IvPDomain,
    register: fn(&mut Registry),
) -> Helm {
    let mut cfg = HelmConfig::new(domain, "abe");
    cfg.start_engaged = true;
    let mut reg = Registry::new();
    register(&mut reg);
    let set = match BehaviorSet::build(&[bhv(text, name)], reg, &cfg.domain, &cfg.community) {
        Ok(s) => s,
        Err(e) => panic!("behavior set: {e}"),
    };
    Helm::new(cfg, set)
}

pub(crate) fn config() -> HelmConfig {
    HelmConfig::new(domain(), "abe")
}

pub(crate) fn mail(var: &str, v: impl Into<Value>, t: f64) -> Mail {
    Mail::new(var, v, t)
}

pub(crate) fn nav(t: f64) -> Vec<Mail> {
    vec![
        mail("NAV_X", 0.0, t),
        mail("NAV_Y", 0.0, t),
        mail("NAV_HEADING", 0.0, t),
        mail("NAV_SPEED", 0.0, t),
    ]
}

/// All values posted to `var`.
pub(crate) fn values<'a>(posts: &'a [Posting], var: &str) -> Vec<&'a Value> {
    posts.iter().filter(|p| p.var == var).map(|p| &p.value).collect()
}

/// The single string posted to `var`, if exactly one.
pub(crate) fn one_str<'a>(posts: &'a [Posting], var: &str) -> Option<&'a str> {
    let v = values(posts, var);
    match v.as_slice() {
        [Value::Str(s)] => Some(s.as_str()),
        _ => None,
    }
}

/// The last double posted to `var`.
pub(crate) fn last_f64(posts: &[Posting], var: &str) -> Option<f64> {
    posts.iter().rev().find(|p| p.var == var).and_then(|p| p.value.as_f64())
}

pub(crate) fn strs<'a>(posts: &'a [Posting], var: &str) -> Vec<&'a str> {
    posts.iter().filter(|p| p.var == var).filter_map(|p| p.value.as_str()).collect()
}

pub(crate) fn has(posts: &[Posting], var: &str) -> bool {
    posts.iter().any(|p| p.var == var)
}

/// Echo a tick's postings back (MOOSDB loop) and iterate.
pub(crate) fn tick(helm: &mut Helm, mails: Vec<Mail>, t: f64) -> Vec<Posting> {
    helm.on_mail(&mails, t);
    let out = helm.iterate(t);
    helm.echo(&out, t);
    out
}
