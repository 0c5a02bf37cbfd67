//! Every .moos and .bhv under shared/data parses; templates are expanded with nsplug first.
//!
//! Macro values (modelled on the alpha_learn launch scripts as described in shared/spec/mmocic.md
//! §7 and §11 — a simulated rescue vehicle `abe` with the NN behavior, a shoreside with
//! auto-deploy, TRIM=yes):
//! vehicle: VNAME=abe MOOS_PORT=9001 PSHARE_PORT=9201 WARP=10 SHORE_IP=localhost
//!   SHORE_PSHARE=9200 IP_ADDR=localhost START_POS=x=0,y=-10,heading=180 VROLE=rescue XMODE=SIM
//!   PRIMARY_BEHAVIOR=NeuralNetwork PRIMARY_BEHAVIOR_WEIGHT=100 COLREGS_WEIGHT=350
//!   SWIMMER_SECTORS=8 VEHICLE_SECTORS=8 NEURAL_NETWORK_CONFIG=neural_network_abe1.csv
//!   OBSERVATION_RADIUS=100 COLOR=yellow TRIM=yes R_SENSE_VEHICLES=no
//! shoreside: WARP=10 IP_ADDR=localhost PSHARE_PORT=9200 LAUNCH_GUI=no AUTODEPLOY=yes
//!   AUTODEPLOY_NUM_NODES=1 SWIM_FILE=mit_00.txt LOGDIR=logs TRIM=yes NOSTAMP=yes

mod common;

use std::path::{Path, PathBuf};

use mission_files::bhv::{BhvFile, FlagKind, PostValue, Templating};
use mission_files::logic::{Value, VarLookup};
use mission_files::moos::MoosFile;
use mission_files::nsplug::Nsplug;

const VEHICLE: &[&str] = &[
    "VNAME=abe",
    "MOOS_PORT=9001",
    "PSHARE_PORT=9201",
    "WARP=10",
    "SHORE_IP=localhost",
    "SHORE_PSHARE=9200",
    "IP_ADDR=localhost",
    "START_POS=x=0,y=-10,heading=180",
    "VROLE=rescue",
    "XMODE=SIM",
    "PRIMARY_BEHAVIOR=NeuralNetwork",
    "PRIMARY_BEHAVIOR_WEIGHT=100",
    "COLREGS_WEIGHT=350",
    "SWIMMER_SECTORS=8",
    "VEHICLE_SECTORS=8",
    "NEURAL_NETWORK_CONFIG=neural_network_abe1.csv",
    "OBSERVATION_RADIUS=100",
    "COLOR=yellow",
    "TRIM=yes",
    "R_SENSE_VEHICLES=no",
];

const SHORE: &[&str] = &[
    "WARP=10",
    "IP_ADDR=localhost",
    "PSHARE_PORT=9200",
    "LAUNCH_GUI=no",
    "AUTODEPLOY=yes",
    "AUTODEPLOY_NUM_NODES=1",
    "SWIM_FILE=mit_00.txt",
    "LOGDIR=logs",
    "TRIM=yes",
    "NOSTAMP=yes",
];

fn learn_dir() -> PathBuf {
    common::data_dir().join("moos-ivp-learn/missions/alpha_learn")
}

/// Expand a template; fails the test on any undefined macro.
fn expand(dir: &Path, file: &str, macros: &[&str], tag: &str) -> String {
    let mut n = Nsplug::new().with_base_dir(dir);
    for m in macros {
        n.define_arg(m);
    }
    n.tag = tag.to_string();
    let e = n.expand_file(Path::new(file)).unwrap();
    let undefined: Vec<_> =
        e.warnings.iter().filter(|w| w.message.contains("undefined macro")).collect();
    assert!(undefined.is_empty(), "{file}: {undefined:?}");
    e.to_text()
}

struct Vars(Vec<(&'static str, Value)>);
impl VarLookup for Vars {
    fn value(&self, name: &str) -> Option<Value> {
        self.0.iter().find(|(k, _)| *k == name).map(|(_, v)| v.clone())
    }
}

#[test]
fn alpha_bhv_structure() {
    let f = BhvFile::read(&common::data_file("missions-moos-ivp/s1_alpha/alpha.bhv")).unwrap();
    assert_eq!(f.initializes.len(), 2);
    assert_eq!(f.initializes[0].var, "DEPLOY");
    assert_eq!(f.initializes[0].value, PostValue::Str("false".into()));
    assert!(f.modes.is_empty());
    let names: Vec<_> = f.behaviors.iter().map(|b| b.name().unwrap()).collect();
    assert_eq!(names, ["waypt_survey", "waypt_return", "const_speed"]);
    let s = f.behavior("waypt_survey").unwrap();
    assert_eq!(s.kind, "BHV_Waypoint");
    assert_eq!(s.pwt(), 100.0);
    assert!(s.perpetual());
    assert_eq!(s.updates(), Some("WPT_UPDATE"));
    let conds: Vec<_> = s.conditions().map(|c| c.raw().to_string()).collect();
    assert_eq!(conds, ["RETURN = false", "DEPLOY = true"]);
    assert_eq!(s.flags(FlagKind::End).len(), 2);
    assert_eq!(s.flags(FlagKind::End)[1].raw_value, "speed=$[SPEED],time=$[DUR_RUN_TIME]");
    assert_eq!(s.flags(FlagKind::Active).len(), 3);
    // Behavior-specific parameters stay strings, trailing comments removed.
    assert_eq!(s.get("speed").unwrap().value, "3");
    assert_eq!(s.get("polygon").unwrap().value, "60,-40:60,-160:150,-160:180,-100:150,-40");
    assert_eq!(s.get_all("visual_hints").count(), 5);
    assert_eq!(s.get("wptflag_on_start").unwrap().value, "true");
    assert!(s.get("cycleflag").unwrap().common.is_none());
    assert_eq!(s.location.line, 7);
    assert_eq!(s.get("lead").unwrap().value_location.col, 24);
    // " }" closes waypt_return.
    assert_eq!(f.behavior("waypt_return").unwrap().end.line, 73);
    let cs = f.behavior("const_speed").unwrap();
    assert_eq!(cs.pwt(), 200.0);
    assert_eq!(cs.get("duration").unwrap().value, "10");
    // Conditions evaluate.
    let v =
        Vars(vec![("RETURN", Value::Str("false".into())), ("DEPLOY", Value::Str("true".into()))]);
    assert!(s.conditions().all(|c| c.eval(&v)));
    assert!(!f.behavior("waypt_return").unwrap().conditions().all(|c| c.eval(&v)));
}

#[test]
fn alpha_learn_vehicle_bhv() {
    let dir = learn_dir();
    let text = expand(&dir, "meta_vehicle.bhv", VEHICLE, "");
    let f = BhvFile::parse(&text, Path::new("targ_abe.bhv")).unwrap();
    // The file initializes SURVEY twice (false, then true): reported, both kept.
    assert!(f.warnings.iter().any(|w| w.message.contains("SURVEY")));
    let init: Vec<_> = f.initializes.iter().map(|i| format!("{}={}", i.var, i.raw_value)).collect();
    assert_eq!(
        init,
        [
            "DEPLOY=false",
            "RETURN=false",
            "SURVEY=false",
            "AVOID=true",
            "SURVEY=true",
            "STATION_KEEP=false"
        ]
    );
    // Modes (helm.md §11.5).
    assert_eq!(f.mode_vars(), ["MODE"]);
    let m: Vec<_> = f
        .modes
        .iter()
        .map(|e| {
            (e.value.as_str(), e.prefix.as_deref(), e.else_value.as_deref(), e.conditions.len())
        })
        .collect();
    assert_eq!(
        m,
        [
            ("ACTIVE", None, Some("INACTIVE"), 1),
            ("STATION-KEEPING", Some("ACTIVE"), None, 2),
            ("SURVEYING", Some("ACTIVE"), Some("RETURNING"), 3)
        ]
    );
    assert!(f.modes[2].conditions[0].is_mode_var);
    assert!(!f.modes[2].conditions[1].is_mode_var);
    // Behaviors for VROLE=rescue, PRIMARY_BEHAVIOR=NeuralNetwork, VNAME=abe.
    let names: Vec<_> = f.behaviors.iter().map(|b| b.name().unwrap()).collect();
    assert_eq!(names, ["neural_network_bhv1", "station-keep", "avdcol_", "waypt_return", "opreg"]);
    let kinds: Vec<_> = f.behaviors.iter().map(|b| b.kind.as_str()).collect();
    assert_eq!(
        kinds,
        [
            "BHV_Neural_Network",
            "BHV_StationKeep",
            "BHV_AvdColregsV22",
            "BHV_Waypoint",
            "BHV_OpRegionV24"
        ]
    );
    let nn = f.behavior("neural_network_bhv1").unwrap();
    assert_eq!(nn.pwt(), 100.0);
    assert_eq!(nn.conditions().next().unwrap().raw(), "MODE==SURVEYING");
    assert_eq!(nn.get("csv_directory").unwrap().value, "neural_network_abe1.csv");
    assert_eq!(nn.get("sense_vehicles").unwrap().value, "false");
    assert_eq!(nn.get("swimmer_sectors").unwrap().value, "8");
    let avd = f.behavior("avdcol_").unwrap();
    assert_eq!(avd.pwt(), 350.0);
    assert_eq!(avd.templating(), Templating::Spawn);
    assert_eq!(avd.updates(), Some("CONTACT_INFO"));
    assert_eq!(avd.get("decay").unwrap().value, "30,60");
    assert_eq!(avd.flags(FlagKind::End)[0].raw_value, "$[CONTACT]");
    assert_eq!(f.behavior("waypt_return").unwrap().get("point").unwrap().value, "41.2,-0.3");
    let op = f.behavior("opreg").unwrap();
    assert_eq!(op.pwt(), 300.0);
    assert_eq!(
        op.get("core_poly").unwrap().value,
        "pts={60,10:-75.54,-54.26:-36.99,-135.58:98.55,-71.32}"
    );
    // Mode condition semantics of helm.md §11.5: with MODE = ACTIVE:SURVEYING the NN runs.
    let v = Vars(vec![
        ("MODE", Value::Str("ACTIVE:SURVEYING".into())),
        ("AVOID", Value::Str("true".into())),
    ]);
    assert!(nn.conditions().all(|c| c.eval(&v)));
    assert!(avd.conditions().all(|c| c.eval(&v)));
    assert!(!f.behavior("station-keep").unwrap().conditions().all(|c| c.eval(&v)));
}

#[test]
fn alpha_learn_other_roles() {
    // The FollowCOM variant with vehicle sensing, and an unknown vehicle name (START_POS point).
    let dir = learn_dir();
    let mut m: Vec<&str> = VEHICLE
        .iter()
        .copied()
        .filter(|s| {
            !s.starts_with("PRIMARY_BEHAVIOR=")
                && !s.starts_with("R_SENSE")
                && !s.starts_with("VNAME")
        })
        .collect();
    m.extend(["PRIMARY_BEHAVIOR=FollowCOM", "R_SENSE_VEHICLES=yes", "VNAME=zed"]);
    let f = BhvFile::parse(&expand(&dir, "meta_vehicle.bhv", &m, ""), Path::new("targ_zed.bhv"))
        .unwrap();
    let fc = f.behavior("follow_com_bhv1").unwrap();
    assert_eq!(fc.kind, "BHV_FollowCOM");
    assert_eq!(fc.get("sense_vehicles").unwrap().value, "true");
    assert_eq!(
        f.behavior("waypt_return").unwrap().get("point").unwrap().value,
        "x=0,y=-10,heading=180"
    );
}

#[test]
fn alpha_learn_vehicle_moos() {
    let dir = learn_dir();
    let text = expand(&dir, "meta_vehicle.moos", VEHICLE, "");
    let f = MoosFile::parse(&text, Path::new("targ_abe.moos")).unwrap();
    assert_eq!(f.global("ServerPort").unwrap().value, "9001");
    assert_eq!(f.global("Community").unwrap().value, "abe");
    assert_eq!(f.global("MOOSTimeWarp").unwrap().value, "10");
    assert_eq!(f.global("LatOrigin").unwrap().value, "42.358436");
    assert_eq!(f.global("SWIMMER_SECTORS").unwrap().value, "8");
    let helm = f.process_config("pHelmIvP").unwrap();
    let got: Vec<String> = helm.entries.iter().map(|e| format!("{}={}", e.key, e.value)).collect();
    assert_eq!(
        got,
        [
            "goals_mandatory=true",
            "hold_on_app=pContactMgrV20",
            "domain=speed:0:3:31",
            "domain=course:0:359:360",
            "verbose=false",
            "behaviors=targ_abe.bhv",
            "app_logging=true",
            "ok_skew=any",
            "CommsTick=4",
            "AppTick=4"
        ]
    );
    let antler = f.antler().unwrap();
    assert_eq!(antler.ms_between_launches, 50);
    let names: Vec<&str> = antler.runs.iter().map(|r| r.moos_name()).collect();
    assert_eq!(
        names,
        [
            "MOOSDB",
            "pNodeReporter",
            "pHelmIvP",
            "uProcessWatch",
            "pContactMgrV20",
            "pShare",
            "pHostInfo",
            "uFldNodeBroker",
            "uFldMessageHandler",
            "uTimerScript",
            "pRealm",
            "uTSLogSetup",
            "pSectorSense",
            "uSimMarineV22"
        ]
    );
    assert_eq!(antler.runs[11].program, "uTimerScript");
    let sim = f.process_config("uSimMarineV22").unwrap();
    assert_eq!(sim.get("start_pos").unwrap().value, "x=0,y=-10,heading=180");
    assert_eq!(sim.get("yaw_pid_kp").unwrap().value, "1.5");
    let sense = f.process_config("pSectorSense").unwrap();
    assert_eq!(sense.get("sensor_rad").unwrap().value, "100");
    assert_eq!(sense.get("sense_vehicles").unwrap().value, "false");
    // Verbatim quoting removes the quotes of the uTSLogSetup event.
    let ts = f.process_config("uTSLogSetup").unwrap();
    assert_eq!(
        ts.get("event").unwrap().spaced,
        "var=PLOGGER_CMD, val=COPY_FILE_REQUEST=neural_network_abe1.csv, time=0"
    );
    assert_eq!(
        f.process_config("pNodeReporter").unwrap().get("platform_group").unwrap().value,
        "grp"
    );
    assert!(f.process_config("pLogger").is_none(), "TRIM=yes drops pLogger");
}

#[test]
fn alpha_learn_shoreside_and_plugs() {
    let dir = learn_dir();
    let text = expand(&dir, "meta_shoreside.moos", SHORE, "");
    let f = MoosFile::parse(&text, Path::new("targ_shoreside.moos")).unwrap();
    assert_eq!(f.global("Community").unwrap().value, "shoreside");
    let antler = f.antler().unwrap();
    assert_eq!(antler.runs.first().unwrap().moos_name(), "MOOSDB");
    assert!(antler.runs.iter().any(|r| r.moos_name() == "pAutoPoke"));
    assert!(antler.runs.iter().any(|r| r.moos_name() == "pMissionHash"));
    assert_eq!(
        f.process_config("uFldRescueMgr").unwrap().get("swim_file").unwrap().value,
        "mit_00.txt"
    );
    assert_eq!(f.process_config("pAutoPoke").unwrap().get("required_nodes").unwrap().value, "1");
    let cd = f.process_config("uFldCollisionDetect").unwrap();
    assert_eq!(
        cd.get("near_miss_flag").unwrap().spaced,
        "NEAR_MISS = vname1=$V1,vname2=$V2,cpa=$CPA"
    );

    // plugs.moos is a set of <tag> sections; expanded whole (no tag) it is one valid file.
    let plugs = expand(
        &dir,
        "plugs.moos",
        &[
            "WARP=10",
            "IP_ADDR=localhost",
            "START_POS=x=0,y=0",
            "XMODE=SIM",
            "PSHARE_PORT=9201",
            "FSEAT_IP=localhost",
        ],
        "",
    );
    let p = MoosFile::parse(&plugs, Path::new("plugs.moos")).unwrap();
    assert_eq!(p.global("MOOSTimeWarp").unwrap().value, "10");
    assert_eq!(p.process_config("iM300").unwrap().get_all("ignore_msg").count(), 3);
    // One tag only.
    let pshare = expand(&dir, "plugs.moos", &["PSHARE_PORT=9201"], "pShare");
    let p = MoosFile::parse(&pshare, Path::new("plugs.moos")).unwrap();
    assert_eq!(p.process_configs().len(), 1);
    assert_eq!(
        p.process_config("pShare").unwrap().get("input").unwrap().spaced,
        "route = localhost:9201"
    );
}

#[test]
fn nsplug_fragment_bhv() {
    // generated/inc_part.bhv is included by main.txt with <alpha>; read it the same way.
    let dir = common::data_dir().join("nsplug-cases/generated");
    let text = expand(&dir, "inc_part.bhv", &["VNAME=abe", "SPD=2.5"], "alpha");
    let f = BhvFile::parse(&text, Path::new("inc_part.bhv")).unwrap();
    assert_eq!(f.behaviors.len(), 1);
    assert_eq!(f.behaviors[0].kind, "BHV_ConstantSpeed");
    assert_eq!(f.behaviors[0].name(), Some("cs_abe"));
    assert_eq!(f.behaviors[0].get("speed").unwrap().value, "2.5");
}

/// Every .moos / .bhv under shared/data is covered by one of the tests above.
#[test]
fn all_fixture_files_are_covered() {
    let mut found = Vec::new();
    fn walk(d: &Path, out: &mut Vec<String>, root: &Path) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out, root);
            } else if matches!(p.extension().and_then(|x| x.to_str()), Some("moos" | "bhv")) {
                out.push(p.strip_prefix(root).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    let root = common::data_dir();
    walk(&root, &mut found, &root);
    found.sort();
    assert_eq!(
        found,
        [
            "missions-moos-ivp/s1_alpha/alpha.bhv",
            "missions-moos-ivp/s1_alpha/alpha.moos",
            "moos-ivp-learn/missions/alpha_learn/meta_shoreside.moos",
            "moos-ivp-learn/missions/alpha_learn/meta_vehicle.bhv",
            "moos-ivp-learn/missions/alpha_learn/meta_vehicle.moos",
            "moos-ivp-learn/missions/alpha_learn/plugs.moos",
            "nsplug-cases/generated/inc_part.bhv",
        ],
        "a new fixture file appeared: add a structural test for it"
    );
}

/// `mmocic check` semantics on the fixtures: no errors with the launch macro values.
#[test]
fn check_reports_no_errors_on_fixtures() {
    use mission_files::check::{check_file, CheckOptions};
    let d = common::data_dir();
    let cases: Vec<(PathBuf, &[&str])> = vec![
        (d.join("missions-moos-ivp/s1_alpha/alpha.moos"), &[]),
        (d.join("missions-moos-ivp/s1_alpha/alpha.bhv"), &[]),
        (learn_dir().join("meta_vehicle.moos"), VEHICLE),
        (learn_dir().join("meta_vehicle.bhv"), VEHICLE),
        (learn_dir().join("meta_shoreside.moos"), SHORE),
    ];
    for (f, macros) in cases {
        let opts = CheckOptions {
            macros: macros.iter().map(|s| s.to_string()).collect(),
            ..CheckOptions::default()
        };
        let diags = check_file(&f, &opts);
        let errors: Vec<String> =
            diags.iter().filter(|d| d.is_error()).map(|d| d.to_string()).collect();
        assert!(errors.is_empty(), "{}: {errors:#?}", f.display());
    }
    // Without the macros the vehicle template has undefined macros: errors at the template lines.
    let diags = check_file(&learn_dir().join("meta_vehicle.moos"), &CheckOptions::default());
    let port = diags.iter().find(|d| d.message.contains("MOOS_PORT")).unwrap();
    assert!(port.is_error());
    assert_eq!(port.location.line, 2);
    assert!(port.location.file.ends_with("meta_vehicle.moos"));
}

#[test]
fn read_template_helpers() {
    let dir = learn_dir();
    let m = MoosFile::read_template(&dir.join("meta_vehicle.moos"), VEHICLE).unwrap();
    assert_eq!(m.global("Community").unwrap().value, "abe");
    // Strict: a missing macro is an error at its template line.
    let e = MoosFile::read_template(&dir.join("meta_vehicle.moos"), &["VNAME=abe"]).unwrap_err();
    let first = &e.diagnostics()[0];
    assert_eq!(first.location.line, 2);
    assert!(first.location.file.ends_with("meta_vehicle.moos"));
    let b = BhvFile::read_template(&dir.join("meta_vehicle.bhv"), VEHICLE).unwrap();
    assert_eq!(b.behaviors.len(), 5);
    // Locations of the expanded file point into the template.
    assert_eq!(b.behavior("opreg").unwrap().location.line, 213);
    assert!(b.behavior("opreg").unwrap().location.file.ends_with("meta_vehicle.bhv"));
    let all = BhvFile::read_all(&[
        common::data_file("missions-moos-ivp/s1_alpha/alpha.bhv"),
        common::data_file("missions-moos-ivp/s1_alpha/alpha.bhv"),
    ])
    .unwrap();
    assert_eq!(all.len(), 1);
}
