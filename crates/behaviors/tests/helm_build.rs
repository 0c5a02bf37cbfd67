//! Building behavior sets from parsed `.bhv` files (helm.md §8-§9): errors with locations,
//! file order, templates and max_spawnings.

mod helm_support;

use behaviors::helm::{BehaviorSet, BuildError, Helm};
use helm_support::*;

fn build(text: &str) -> Result<BehaviorSet, BuildError> {
    let files = vec![bhv(text, "t.bhv")];
    BehaviorSet::build(&files, mission_registry(), &domain(), "abe")
}

fn err(text: &str) -> String {
    match build(text) {
        Ok(_) => panic!("expected a build error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_type_and_params_name_their_location() {
    let e = err("\n\nBehavior = BHV_Nope\n{\n  name = x\n}\n");
    assert!(e.starts_with("t.bhv:3:") && e.contains("unknown behavior type 'BHV_Nope'"), "{e}");

    let e = err("Behavior = BHV_Waypoint\n{\n  name = w\n  bad_param = 3\n}\n");
    assert!(e.starts_with("t.bhv:4:") && e.contains("unknown parameter 'bad_param'"), "{e}");
    assert!(e.contains("behavior w (BHV_Waypoint)"), "{e}");

    let e = err("Behavior = BHV_Waypoint\n{\n  name = w\n  bad_value = bad\n}\n");
    assert!(
        e.starts_with("t.bhv:4:") && e.contains("bad value 'bad' for parameter 'bad_value'"),
        "{e}"
    );

    // Duplicates across files (within one file the parser already refuses them).
    let a = bhv("Behavior = BHV_Waypoint\n{\n  name = w\n}\n", "a.bhv");
    let b = bhv("\nBehavior = BHV_Waypoint\n{\n  name = w\n}\n", "b.bhv");
    let e = match BehaviorSet::build(&[a, b], mission_registry(), &domain(), "abe") {
        Ok(_) => panic!("duplicate names across files must fail"),
        Err(e) => e.to_string(),
    };
    assert!(e.starts_with("b.bhv:2:") && e.contains("duplicate behavior name 'w'"), "{e}");
}

#[test]
fn common_parameters_are_case_insensitive_and_typed() {
    let set = build(
        "Behavior = BHV_Waypoint\n{\n  NAME = w\n  PwT = 55\n  _perpetual = TRUE\n  Updates = W_UP\n  \
         condition = A = 1\n  condition = (B = 2) or (C = 3)\n}\n",
    )
    .expect("builds");
    let b = set.behavior("w").expect("w exists");
    assert_eq!(b.core().pwt(), 55.0);
    assert!(b.core().perpetual());
    assert_eq!(b.core().update_var(), "W_UP");
    assert_eq!(b.core().conditions().len(), 2);
    let vars = set.info_vars();
    for v in ["A", "B", "C", "W_UP"] {
        assert!(vars.iter().any(|x| x == v), "{v} missing from {vars:?}");
    }
}

#[test]
fn files_are_processed_in_name_order() {
    let b = bhv("Behavior = BHV_Waypoint\n{\n  name = from_b\n}\n", "b.bhv");
    let a = bhv("initialize X = 1\nBehavior = BHV_Waypoint\n{\n  name = from_a\n}\n", "a.bhv");
    let set = BehaviorSet::build(&[b, a], mission_registry(), &domain(), "abe").expect("builds");
    assert_eq!(set.names(), ["from_a", "from_b"]);
    assert_eq!(
        set.files().iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        ["a.bhv", "b.bhv"]
    );
}

#[test]
fn max_spawnings_limits_instances_and_bad_spawns_abort() {
    let text = "
initialize AVOID = true
Behavior = BHV_AvdColregsV22
{
  name = av_
  templating = spawn
  max_spawnings = 1
  updates = CONTACT_INFO
  condition = AVOID = true
  spawnflag = F_SPAWNED = $[BHVNAME]
}
";
    let set = build(text).expect("builds");
    assert!(set.names().is_empty(), "a spawn template is not a live behavior");
    let mut cfg = config();
    cfg.start_engaged = true;
    let mut helm = Helm::new(cfg, set);
    helm.start(0.0);
    let mut m = nav(1.0);
    m.push(mail("NODE_REPORT", "NAME=cal,X=1,Y=1,SPD=0,HDG=0,TIME=1", 1.0));
    m.push(mail("NODE_REPORT", "NAME=deb,X=1,Y=1,SPD=0,HDG=0,TIME=1", 1.0));
    m.push(mail("CONTACT_INFO", "name=cal # contact=cal", 1.0));
    m.push(mail("CONTACT_INFO", "name=deb # contact=deb", 1.0));
    let out = tick(&mut helm, m, 1.0);
    assert_eq!(helm.behaviors().names(), ["av_cal"]);
    assert_eq!(strs(&out, "F_SPAWNED"), ["av_cal"]);
    // A spawn whose update has a bad parameter is aborted.
    let text2 = text.replace("max_spawnings = 1", "max_spawnings = 0");
    let mut cfg = config();
    cfg.start_engaged = true;
    let mut helm = Helm::new(cfg, build(&text2).expect("builds"));
    helm.start(0.0);
    let mut m = nav(1.0);
    m.push(mail("CONTACT_INFO", "name=eve # bad_param=1", 1.0));
    let out = tick(&mut helm, m, 1.0);
    assert!(helm.behaviors().names().is_empty());
    let life = strs(&out, "IVPHELM_LIFE_EVENT");
    assert!(
        life.iter().any(|s| s.contains("bname=av_eve, btype=BHV_AvdColregsV22, event=abort")),
        "{life:?}"
    );
    assert!(strs(&out, "IVPHELM_BHVSET_WARNING")
        .iter()
        .any(|w| w.contains("Failed to spawn av_eve")));
}
