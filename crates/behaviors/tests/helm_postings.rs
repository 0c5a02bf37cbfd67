//! Behavior postings (helm.md §6, §10): flag timing, macros, de-duplication, post_mapping,
//! updates, duration/perpetual, BHV_IPF packets, decisions and ties.

mod helm_support;

use behaviors::helm::{Helm, HelmConfig, Posting};
use behaviors::info_buffer::Value;
use behaviors::BehaviorState;
use helm_support::*;
use ivp_functions::{decode, unpacketize, IvPProblem};

fn engaged() -> HelmConfig {
    let mut c = config();
    c.start_engaged = true;
    c
}

fn started(text: &str) -> Helm {
    let mut helm = helm_from(text, engaged());
    helm.start(0.0);
    helm.on_mail(&nav(0.5), 0.5);
    helm
}

fn flags_of(out: &[Posting]) -> Vec<String> {
    out.iter()
        .filter(|p| p.var.starts_with("F_"))
        .map(|p| format!("{}={}", p.var, p.value))
        .collect()
}

const FLAGGED: &str = "
Behavior = BHV_Neural_Network
{
  name = b
  condition = GO = true
  updates = B_UPDATE
  runflag = F_RUN = 1
  runxflag = F_RUNX = $[CTR]
  activeflag = F_ACTIVE = on
  inactiveflag = F_INACTIVE = off
  idleflag = F_IDLE = $[BHVNAME]:$[OWNSHIP]:$[BHVTYPE]
  configflag = F_CONFIG = pwt=$[PWT]
  spawnxflag = F_SPAWNX = first
  endflag = F_END = \"42\"
  idleflag = F_IDLE_IF = yes [if] MARK = 1
  test_silent_var = SILENT
  test_complete_var = DONE
}
";

#[test]
fn flag_timing_and_macros() {
    let mut helm = started(FLAGGED);
    // First iteration, conditions false: config flags, idle + inactive flags, spawnx flags.
    let out = tick(&mut helm, vec![], 1.0);
    assert_eq!(
        flags_of(&out),
        ["F_CONFIG=pwt=100", "F_IDLE=b:abe:BHV_Neural_Network", "F_INACTIVE=off", "F_SPAWNX=first"]
    );
    // Still idle: nothing new (idle flags only on entering idle).
    let out = tick(&mut helm, vec![mail("MARK", 1.0, 1.25)], 1.25);
    assert!(flags_of(&out).is_empty(), "{:?}", flags_of(&out));
    // Running from idle with a function: runflags, runxflags, activeflags.
    let out = tick(&mut helm, vec![mail("GO", "true", 1.5)], 1.5);
    assert_eq!(flags_of(&out), ["F_RUN=1", "F_RUNX=1", "F_ACTIVE=on"]);
    // A solo macro expanding to a number is posted as a double; repeatable flags repeat.
    assert_eq!(values(&out, "F_RUNX"), [&Value::Num(1.0)]);
    let out = tick(&mut helm, vec![], 1.75);
    assert_eq!(flags_of(&out), ["F_RUNX=2"]);
    // Active -> running without function: inactive flags.
    let out = tick(&mut helm, vec![mail("SILENT", "true", 2.0)], 2.0);
    assert_eq!(flags_of(&out), ["F_RUNX=3", "F_INACTIVE=off"]);
    assert_eq!(helm.behaviors().state_of("b"), Some(BehaviorState::Running));
    let out = tick(&mut helm, vec![mail("SILENT", "false", 2.25)], 2.25);
    assert_eq!(flags_of(&out), ["F_RUNX=4", "F_ACTIVE=on"]);
    // Idle again: both idle flags (the conditional one holds now: MARK = 1).
    let out = tick(&mut helm, vec![mail("GO", "false", 2.5)], 2.5);
    assert_eq!(
        flags_of(&out),
        ["F_IDLE=b:abe:BHV_Neural_Network", "F_IDLE_IF=yes", "F_INACTIVE=off"]
    );
    // A good update re-arms the config flags; their key de-duplicates the unchanged value.
    let out = tick(&mut helm, vec![mail("B_UPDATE", "pwt=50", 2.75)], 2.75);
    assert_eq!(flags_of(&out), ["F_CONFIG=pwt=50"]);
    // Completion: endflags (quoted value stays a string), then the behavior is removed.
    let m = vec![mail("GO", "true", 3.0), mail("DONE", "true", 3.0)];
    let out = tick(&mut helm, m, 3.0);
    assert!(flags_of(&out).contains(&"F_END=42".to_string()), "{:?}", flags_of(&out));
    assert_eq!(values(&out, "F_END"), [&Value::Str("42".into())]);
    assert!(helm.behaviors().state_of("b").is_none());
    let life = strs(&out, "IVPHELM_LIFE_EVENT");
    assert!(
        life.iter().any(|s| s.contains("bname=b, btype=BHV_Neural_Network, event=death")),
        "{life:?}"
    );
    // Postings go to the buffer too; the behavior's aux is "<iter>:<name>".
    assert_eq!(helm.info().string("F_END"), Some("42"));
    let p = out.iter().find(|p| p.var == "F_END").map(|p| p.aux.clone());
    assert_eq!(p.as_deref(), Some(format!("{}:b", helm.iteration()).as_str()));
}

#[test]
fn updates_mismatch_param_error_duplicate_toggle() {
    let mut helm = started(FLAGGED);
    tick(&mut helm, vec![mail("GO", "true", 1.0)], 1.0);
    let results = |out: &[Posting]| -> Vec<String> {
        strs(out, "IVPHELM_UPDATE_RESULT")
            .iter()
            .map(|s| s.split(",result=").nth(1).unwrap_or("").to_string())
            .collect()
    };
    let m = vec![
        mail("B_UPDATE", "name=other # pwt=10", 1.25),
        mail("B_UPDATE", "pwt=20 # bad_param=1", 1.25),
        mail("B_UPDATE", "name=b # pwt=30", 1.25),
        mail("B_UPDATE", "name=b # pwt=30", 1.25),
    ];
    let out = tick(&mut helm, m, 1.25);
    assert_eq!(
        results(&out),
        [
            "name_mismatch,val=name=other # pwt=10",
            "param_error,val=pwt=20 # bad_param=1",
            "success,val=name=b # pwt=30",
            "duplicate,val=name=b # pwt=30"
        ]
    );
    // Pairs before the failing one stay applied (pwt=20 was applied, then pwt=30).
    assert_eq!(helm.behaviors().behavior("b").map(|b| b.core().pwt()), Some(30.0));
    assert!(strs(&out, "BHV_WARNING")
        .contains(&"Faulty update for behavior: b. Bad parameter(s): bad_param"));
    assert!(has(&out, "BHV_CONFIG_WARNING"));
    let status = strs(&out, "BHV_STATUS");
    assert!(status.iter().any(|s| s.ends_with("updates=1/2")), "{status:?}");
    // Duplicates containing "toggle"/"mod" are applied again.
    let m = vec![
        mail("B_UPDATE", "name=b # pwt=30 # mod=1", 1.5),
        mail("B_UPDATE", "name=b # pwt=30 # mod=1", 1.5),
    ];
    let out = tick(&mut helm, m, 1.5);
    // "mod" is not a parameter of the test behavior? It accepts everything: both succeed.
    assert_eq!(
        results(&out),
        ["success,val=name=b # pwt=30 # mod=1", "success,val=name=b # pwt=30 # mod=1"]
    );
}

#[test]
fn post_mapping_and_dedup_and_map_clear() {
    let text = "
Behavior = BHV_Neural_Network
{
  name = m
  condition = GO = true
  idleflag = F_A = 1
  idleflag = F_B = 2
  configflag = F_CFG = same
  post_mapping = F_A,F_RENAMED
  post_mapping = F_B,silent
  updates = M_UPDATE
}
";
    let mut helm = started(text);
    let out = tick(&mut helm, vec![], 1.0);
    assert_eq!(flags_of(&out), ["F_CFG=same", "F_RENAMED=1"]);
    assert!(!has(&out, "F_B"));
    // An update re-arms the (keyed) config flag; same value -> de-duplicated.
    let out = tick(&mut helm, vec![mail("M_UPDATE", "pwt=90", 1.25)], 1.25);
    assert!(!has(&out, "F_CFG"));
    assert!(!strs(&out, "BHV_STATUS").is_empty(), "the updates count changed");
    let out = tick(&mut helm, vec![], 1.5);
    assert!(strs(&out, "BHV_STATUS").is_empty());
    // HELM_MAP_CLEAR forgets the remembered values: keyed postings go out once more.
    let out = tick(&mut helm, vec![mail("HELM_MAP_CLEAR", 1.0, 4.0)], 4.0);
    assert_eq!(strs(&out, "BHV_STATUS").len(), 1);
}

#[test]
fn duration_and_perpetual() {
    let text = "
Behavior = BHV_Neural_Network
{
  name = once
  duration = 1
  duration_status = ONCE_LEFT
  endflag = F_ONCE_END = true
}
Behavior = BHV_Waypoint
{
  name = forever
  duration = 1
  perpetual = true
  endflag = F_FOREVER_END = true
}
";
    let mut helm = started(text);
    let out = tick(&mut helm, vec![], 1.0);
    assert_eq!(values(&out, "ONCE_LEFT"), [&Value::Num(1.0)]);
    let out = tick(&mut helm, vec![], 1.5);
    assert_eq!(values(&out, "ONCE_LEFT"), [&Value::Num(0.5)]);
    assert!(!has(&out, "F_ONCE_END"));
    let out = tick(&mut helm, vec![], 2.0);
    assert_eq!(strs(&out, "F_ONCE_END"), ["true"]);
    assert_eq!(strs(&out, "F_FOREVER_END"), ["true"]);
    assert!(helm.behaviors().state_of("once").is_none(), "non-perpetual: completed and removed");
    assert_eq!(helm.behaviors().state_of("forever"), Some(BehaviorState::Active));
    // The perpetual clock is reset on the next iteration (2.5), so the next end is at 3.5.
    let out = tick(&mut helm, vec![], 2.5);
    assert!(!has(&out, "F_FOREVER_END"));
    let out = tick(&mut helm, vec![], 3.25);
    assert!(!has(&out, "F_FOREVER_END"));
    let out = tick(&mut helm, vec![], 3.5);
    assert_eq!(strs(&out, "F_FOREVER_END"), ["true"]);
}

#[test]
fn bhv_ipf_packets_decode_to_the_function() {
    let mut helm = started("Behavior = BHV_Neural_Network\n{\n  name = nn\n  pwt = 70\n}\n");
    let out = tick(&mut helm, vec![], 1.0);
    let packets: Vec<&str> =
        out.iter().filter(|p| p.var == "BHV_IPF").filter_map(|p| p.value.as_str()).collect();
    assert!(!packets.is_empty());
    let text = unpacketize(&packets).expect("packets reassemble");
    let f = decode(&text).expect("BHV_IPF decodes");
    assert_eq!(f.context(), "1:nn");
    assert_eq!(f.pwt(), 70.0);
    let expect = peak_fn(&domain(), 90.0, 1.5).expect("peak");
    assert_eq!(f.pdmap().len(), expect.pdmap().len());
    // Not written into the buffer, and off when post_ipfs = false.
    assert!(helm.info().string("BHV_IPF").is_none());
    let mut cfg = engaged();
    cfg.post_ipfs = false;
    let mut helm = helm_from("Behavior = BHV_Neural_Network\n{\n  name = nn\n}\n", cfg);
    helm.start(0.0);
    let out = tick(&mut helm, nav(1.0), 1.0);
    assert!(!has(&out, "BHV_IPF"));
    assert_eq!(last_f64(&out, "DESIRED_HEADING"), Some(90.0));
}

/// Two behaviors with mirrored peaks of equal weight: a tie over the plateau between them.
const TIE_A: &str = "
Behavior = BHV_Neural_Network
{
  name = zz_left
}
Behavior = BHV_Waypoint
{
  name = aa_right
}
";
const TIE_B: &str = "
Behavior = BHV_Waypoint
{
  name = aa_right
}
Behavior = BHV_Neural_Network
{
  name = zz_left
}
";

#[test]
fn decisions_are_solved_in_name_order_with_ties() {
    let mut reg = behaviors::registry::Registry::new();
    reg.register("BHV_Neural_Network", |c| {
        Box::new(TestBhv::new(c, Output::Peak { course: 80.0, speed: 1.0 }))
    });
    reg.register("BHV_Waypoint", |c| {
        Box::new(TestBhv::new(c, Output::Peak { course: 100.0, speed: 1.0 }))
    });
    let run = |text: &str| {
        let cfg = engaged();
        let files = vec![bhv(text, "t.bhv")];
        let set = behaviors::helm::BehaviorSet::build(&files, reg.clone(), &cfg.domain, "abe")
            .expect("set");
        let mut helm = Helm::new(cfg, set);
        helm.start(0.0);
        let out = tick(&mut helm, nav(1.0), 1.0);
        (
            last_f64(&out, "DESIRED_HEADING"),
            last_f64(&out, "DESIRED_SPEED"),
            one_str(&out, "IVPHELM_BHV_ACTIVE").map(str::to_string),
        )
    };
    let a = run(TIE_A);
    let b = run(TIE_B);
    assert_eq!(a.2.as_deref(), Some("zz_left,aa_right"), "active list in set order");
    assert_eq!(b.2.as_deref(), Some("aa_right,zz_left"));
    assert_eq!((a.0, a.1), (b.0, b.1), "functions are solved in name order, not file order");
    // The decision is the solver's for the functions in name order (aa_right first).
    let d = domain();
    let mut p = IvPProblem::with_helm_domain(d.clone());
    p.add_function(peak_fn(&d, 100.0, 1.0).expect("f").with_pwt(100.0));
    p.add_function(peak_fn(&d, 80.0, 1.0).expect("f").with_pwt(100.0));
    let dec = p.solve().expect("solves");
    assert_eq!(a.0, dec.value_of("course"));
    assert_eq!(a.1, dec.value_of("speed"));
    let brute = p.solve_brute_force().expect("brute force");
    assert!(brute.argmax.len() > 1, "the case is a tie");
    let c = a.0.unwrap_or(-1.0);
    assert!((80.0..=100.0).contains(&c), "decision {c} lies on the plateau");
}

#[test]
fn function_reuse_when_the_behavior_skips_running() {
    let mut helm = started("Behavior = BHV_Neural_Network\n{\n  name = r\n  test_reuse = yes\n}\n");
    let a = tick(&mut helm, vec![], 1.0);
    let b = tick(&mut helm, vec![], 1.25);
    assert_eq!(last_f64(&a, "DESIRED_HEADING"), Some(90.0));
    assert_eq!(last_f64(&b, "DESIRED_HEADING"), Some(90.0), "previous function reused");
    assert_eq!(helm.behaviors().state_of("r"), Some(BehaviorState::Active));
    assert_eq!(last_f64(&b, "IVPHELM_IPF_CNT"), Some(1.0));
}

#[test]
fn summary_full_then_changes_only() {
    let mut helm = started("Behavior = BHV_Neural_Network\n{\n  name = nn\n}\n");
    let a = tick(&mut helm, vec![], 1.0);
    let full = one_str(&a, "IVPHELM_SUMMARY").unwrap_or("").to_string();
    assert!(full.starts_with("iter=1,utc_time=1.00,ofnum=1,total_pcs_formed="), "{full}");
    assert!(full.contains(",var=course:90,var=speed:1.5,halted=false,"), "{full}");
    assert!(
        full.contains(",modes=none,running_bhvs=none,active_bhvs=nn$1.00$100.00000$"),
        "{full}"
    );
    assert!(full.ends_with(",ivpdomain=\"course,0,359,360:speed,0,3,31\",halt_msg=none"), "{full}");
    let b = tick(&mut helm, vec![], 1.25);
    assert_eq!(one_str(&b, "IVPHELM_SUMMARY"), Some("iter=2,utc_time=1.25"));
    // A rejournal request makes the next report full again.
    let c = tick(&mut helm, vec![mail("IVPHELM_REJOURNAL", "true", 1.5)], 1.5);
    let s = one_str(&c, "IVPHELM_SUMMARY").unwrap_or("");
    assert!(s.starts_with("iter=3,utc_time=1.50,ofnum=1,") && s.contains("halt_msg=none"), "{s}");
}
