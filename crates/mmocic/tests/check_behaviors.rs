//! `mmocic check` validates behavior types and parameters with the helm's own behaviors
//! (cli.md "Mission files"): one `FILE:LINE:COL: message` line per problem, exit 1 on errors;
//! `--syntax` checks the grammar only; a pHelmIvP block's `behaviors = FILE` is followed.

use std::path::{Path, PathBuf};
use std::process::Command;

fn alpha_learn() -> PathBuf {
    mmocic_tests::data_path("moos-ivp-learn/missions/alpha_learn")
}

/// A fresh temporary folder for one test.
fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmocic_check_{}_{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    p
}

/// Runs `mmocic check ARGS`; returns (exit code, stdout lines, stderr).
fn check(args: &[&str]) -> (i32, Vec<String>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .arg("check")
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run mmocic: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).lines().map(str::to_string).collect();
    (out.status.code().unwrap_or(-1), stdout, String::from_utf8_lossy(&out.stderr).into_owned())
}

const MAX_READING: &str = "\
Behavior = BHV_MaxReading
{
  name      = max_reading_bhv1
  pwt       = 100
  condition = MODE==SURVEYING
  speed     = 1
}
";

#[test]
fn a_valid_bhv_passes() {
    let d = temp_dir("valid");
    let f = write(&d, "ok.bhv", MAX_READING);
    let (code, out, err) = check(&[f.to_str().unwrap_or_default()]);
    assert_eq!((code, out.len()), (0, 0), "{out:?} {err}");
}

#[test]
fn an_unknown_parameter_is_one_located_error() {
    let d = temp_dir("unknown");
    let text = MAX_READING.replace("  speed     = 1\n", "  speed     = 1\n  colour    = red\n");
    let f = write(&d, "bad.bhv", &text);
    let fs = f.display().to_string();
    let (code, out, err) = check(&[&fs]);
    assert_eq!(code, 1, "{out:?} {err}");
    assert_eq!(out.len(), 1, "{out:?}");
    assert_eq!(
        out[0],
        format!("{fs}:7:3: colour: unknown parameter for behavior type BHV_MaxReading")
    );
    // Grammar only: the file is well formed.
    let (code, out, _) = check(&["--syntax", &fs]);
    assert_eq!((code, out.len()), (0, 0), "{out:?}");
}

#[test]
fn a_bad_value_and_an_unknown_type_are_errors() {
    let d = temp_dir("bad_value");
    let text = MAX_READING.replace("speed     = 1", "speed     = fast");
    let f = write(&d, "val.bhv", &text);
    let fs = f.display().to_string();
    let (code, out, err) = check(&[&fs]);
    assert_eq!(code, 1, "{out:?} {err}");
    assert_eq!(out.len(), 1, "{out:?}");
    assert!(out[0].starts_with(&format!("{fs}:6:3: speed: bad value 'fast'")), "{out:?}");

    let text = MAX_READING.replace("BHV_MaxReading", "BHV_NoSuchBehavior");
    let f = write(&d, "kind.bhv", &text);
    let fs = f.display().to_string();
    let (code, out, _) = check(&[&fs]);
    assert_eq!(code, 1);
    // The message lists the behaviors we have (issue 15).
    assert_eq!(out.len(), 1, "{out:?}");
    assert!(
        out[0].starts_with(&format!("{fs}:1:1: unknown behavior kind 'BHV_NoSuchBehavior' (the behaviors we have: BHV_AvdColregsV22, BHV_FollowCOM,")),
        "{out:?}"
    );

    // The network behavior's sector counts and flags are checked too.
    let nn = "Behavior = BHV_Neural_Network\n{\n  name = nn\n  csv_directory = net.csv\n  swimmer_sectors = eight\n  sense_vehicles = maybe\n}\n";
    let f = write(&d, "nn.bhv", nn);
    let fs = f.display().to_string();
    let (code, out, _) = check(&[&fs]);
    assert_eq!(code, 1);
    assert_eq!(out.len(), 2, "{out:?}");
    assert!(
        out[0].starts_with(&format!("{fs}:5:3: swimmer_sectors: bad value 'eight'")),
        "{out:?}"
    );
    assert!(out[1].starts_with(&format!("{fs}:6:3: sense_vehicles: bad value 'maybe'")), "{out:?}");
}

/// The macros the authors' launch script passes for a rescue vehicle.
fn launch_macros(primary: &str) -> Vec<String> {
    [
        "VNAME=abe",
        "VROLE=rescue",
        "PRIMARY_BEHAVIOR_WEIGHT=100",
        "COLREGS_WEIGHT=350",
        "NEURAL_NETWORK_CONFIG=neural_network_abe1.csv",
        "SWIMMER_SECTORS=8",
        "VEHICLE_SECTORS=8",
        "START_POS=13,-20",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([format!("PRIMARY_BEHAVIOR={primary}")])
    .collect()
}

#[test]
fn the_authors_alpha_learn_bhv_passes() {
    let bhv = alpha_learn().join("meta_vehicle.bhv");
    let bhv = bhv.display().to_string();
    for primary in ["NeuralNetwork", "FollowCOM", "MaxReading"] {
        for sense in [false, true] {
            let mut args = launch_macros(primary);
            if sense {
                args.push("R_SENSE_VEHICLES=yes".into());
            }
            args.push(bhv.clone());
            let a: Vec<&str> = args.iter().map(String::as_str).collect();
            let (code, out, err) = check(&a);
            let errors: Vec<&String> = out.iter().filter(|l| !l.contains(": warning: ")).collect();
            if primary == "NeuralNetwork" && sense {
                // The folder's neural_network_abe1.csv has 8 inputs: with vehicle sensing
                // the behavior expects 16 and would not initialize (issue 15: check runs the
                // behavior's own load).
                assert_eq!(errors.len(), 1, "{errors:?}");
                assert!(
                    errors[0].contains("neural_network_abe1.csv")
                        && errors[0].contains(
                            "Network expects 8 inputs, but sensor configuration expects 16"
                        ),
                    "{errors:?}"
                );
                assert_eq!(code, 1);
                continue;
            }
            assert!(errors.is_empty(), "{primary}: {errors:?}");
            assert_eq!(code, 0, "{primary}: {out:?} {err}");
        }
    }
}

#[test]
fn behaviors_named_by_the_helm_block_are_checked() {
    let d = temp_dir("follow");
    let text = MAX_READING.replace("  speed     = 1\n", "  speed     = 1\n  colour    = red\n");
    let bhv = write(&d, "vehicle.bhv", &text);
    let moos = "ServerHost = localhost\nServerPort = 9001\nCommunity  = abe\nLatOrigin = 43.8\nLongOrigin = -70.3\n\n\
ProcessConfig = pHelmIvP\n{\n  AppTick = 4\n  behaviors = vehicle.bhv\n  behaviors = missing.bhv\n\
  domain = course:0:359:360\n  domain = speed:0:3:31\n}\n";
    let m = write(&d, "vehicle.moos", moos);
    let (code, out, err) = check(&[m.to_str().unwrap_or_default()]);
    assert_eq!(code, 1, "{out:?} {err}");
    let bs = bhv.display().to_string();
    let want = format!("{bs}:7:3: colour: unknown parameter for behavior type BHV_MaxReading");
    assert!(out.contains(&want), "{out:?}");
    // A missing behaviors file is an error (the helm goes MALCONFIG), at its line.
    let ms = m.display().to_string();
    assert!(
        out.contains(&format!(
            "{ms}:11:15: pHelmIvP: behaviors file {}/missing.bhv not found",
            d.display()
        )),
        "{out:?}"
    );
    assert_eq!(out.len(), 2, "{out:?}");
    // Named on the command line as well: checked once.
    let (_, out, _) = check(&[m.to_str().unwrap_or_default(), &bs]);
    assert_eq!(out.iter().filter(|l| **l == want).count(), 1, "{out:?}");
    // A helm without course/speed: the policy behavior refuses the domain.
    assert!(moos.contains("domain = course:0:359:360\n  domain = speed:0:3:31"));
    let moos2 = moos
        .replace("domain = course:0:359:360\n  domain = speed:0:3:31", "domain = depth:0:10:11");
    let ok = write(&d, "ok.bhv", MAX_READING);
    let m2 = write(&d, "depth.moos", &moos2.replace("vehicle.bhv", "ok.bhv"));
    let (code, out, _) = check(&[m2.to_str().unwrap_or_default()]);
    assert_eq!(code, 1);
    let os = ok.display().to_string();
    assert!(
        out.iter().any(|l| l.starts_with(&format!("{os}:1:1: behavior max_reading_bhv1"))),
        "{out:?}"
    );
}

/// The issue's examples: blocks that `mmocic sim`, `pid`, `helm` and `contacts` refuse or
/// warn about are reported by `check` with the apps' own messages at FILE:LINE:COL.
const APPS_MOOS: &str = "\
ServerHost = localhost
ServerPort = 9001
Community  = abe1
LatOrigin  = 43.8253
LongOrigin = -70.3304

ProcessConfig = uSimMarineV22
{
  AppTick   = 4
  start_pos = x=0, y=0, heading=0
  turn_rat  = 99
}

ProcessConfig = pMarinePIDV22
{
  AppTick   = 10
  maxrudder = abc
}

ProcessConfig = pHelmIvP
{
  AppTick   = 4
  behaviors = ok.bhv
  verbos    = false
  domain    = course:0:359:360
  domain    = speed:0:3
}

ProcessConfig = pContactMgrV20
{
  AppTick = 2
  contact_max_age = -5
}
";

#[test]
fn issue_15_check_runs_each_apps_own_validation() {
    let d = temp_dir("apps");
    write(&d, "ok.bhv", MAX_READING);
    let m = write(&d, "m.moos", APPS_MOOS);
    let ms = m.display().to_string();
    let (code, out, err) = check(&[&ms]);
    assert_eq!(code, 1, "{out:?} {err}");
    let want = [
        format!("{ms}:11:3: warning: unknown parameter 'turn_rat' for uSimMarineV22"),
        format!("{ms}:17:15: maxrudder: 'abc' is not a number"),
        format!("{ms}:24:3: unhandled pHelmIvP parameter: verbos=false"),
        format!("{ms}:26:3: unhandled pHelmIvP parameter: domain=speed:0:3"),
        format!("{ms}:32:21: warning: contact_max_age must be > 0, not '-5'"),
    ];
    // Exactly these, once each (the refused domain line does not also fail the behaviors).
    assert_eq!(out, want, "{out:?}");
    assert!(out.iter().all(|l| !l.contains(":0:0")), "{out:?}");
    // Grammar only: the file is well formed.
    let (code, out, _) = check(&["--syntax", &ms]);
    assert_eq!((code, out.len()), (0, 0), "{out:?}");
}

#[test]
fn issue_15_check_loads_every_network_and_matches_it_to_the_sensor() {
    let d = temp_dir("nets");
    let net = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../missions/nets/team4/neural_network_abe1.csv");
    std::fs::copy(&net, d.join("net.csv")).unwrap();
    let moos = "LatOrigin = 43.8\nLongOrigin = -70.3\n\
ProcessConfig = pHelmIvP\n{\n  behaviors = n.bhv\n  behaviors = gone.bhv\n  domain = course:0:359:360\n  domain = speed:0:3:31\n}\n\
ProcessConfig = pSectorSense\n{\n  num_swimmer_sectors = 8\n  num_vehicle_sectors = 8\n  sense_vehicles = true\n}\n";
    let m = write(&d, "n.moos", moos);
    let nn = |name: &str, file: &str, swimmers: u32| {
        format!("Behavior = BHV_Neural_Network\n{{\n  name = {name}\n  csv_directory = {file}\n  swimmer_sectors = {swimmers}\n  vehicle_sectors = 8\n  sense_vehicles = true\n}}\n")
    };
    let bhv = [nn("fits", "net.csv", 8), nn("misfit", "net.csv", 4), nn("lost", "missing.csv", 8)]
        .concat();
    let b = write(&d, "n.bhv", &bhv);
    let (code, out, err) = check(&[m.to_str().unwrap()]);
    assert_eq!(code, 1, "{out:?} {err}");
    let bs = b.display().to_string();
    let ms = m.display().to_string();
    assert_eq!(out.len(), 4, "{out:?}");
    assert!(
        out.iter().any(|l| l.starts_with(&format!("{ms}:6:15: pHelmIvP: behaviors file"))
            && l.contains("gone.bhv not found")),
        "{out:?}"
    );
    assert!(
        out.iter()
            .any(|l| l.starts_with(&format!("{bs}:9:1: BHV_Neural_Network misfit: network "))
                && l.contains("Network expects 16 inputs, but sensor configuration expects 12")),
        "{out:?}"
    );
    assert!(
        out.iter().any(|l| l.starts_with(&format!(
            "{bs}:13:21: swimmer_sectors = 4 but pSectorSense ({ms}:10:1) reports 8"
        ))),
        "{out:?}"
    );
    assert!(
        out.iter().any(|l| l.starts_with(&format!("{bs}:17:1: BHV_Neural_Network lost: network "))
            && l.contains("missing.csv: network file not found")),
        "{out:?}"
    );
}

#[test]
fn issue_15_syntax_only_warns_about_undefined_macros_of_a_template() {
    let d = temp_dir("syntax");
    let t = "ServerPort = $(MOOS_PORT)\nCommunity = $(VNAME)\nProcessConfig = pHelmIvP\n{\n  behaviors = targ_$(VNAME).bhv\n}\n";
    let m = write(&d, "t.moos", t);
    let ms = m.display().to_string();
    let (code, out, _) = check(&["--syntax", &ms]);
    assert_eq!(code, 0, "{out:?}");
    assert_eq!(out.len(), 3, "{out:?}");
    assert!(out.iter().all(|l| l.contains(": warning: undefined macro")), "{out:?}");
    // A full check refuses it, once per undefined macro line.
    let (code, out, _) = check(&[&ms]);
    assert_eq!(code, 1, "{out:?}");
    assert_eq!(out.len(), 3 + 2, "{out:?}");
}

#[test]
fn issue_15_syntax_refuses_fewer_shared_mission_files() {
    // Every .moos/.bhv file of ../shared/data: grammar only, the templates pass (before:
    // 5 of 7 refused, every refusal an unexpanded macro; after: only the nsplug test
    // fragment with a stray `SECRET = 42` line).
    let mut files = Vec::new();
    let mut stack = vec![mmocic_tests::data_dir()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(p.extension().and_then(|x| x.to_str()), Some("moos" | "bhv")) {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 7, "{files:?}");
    let refused: Vec<String> = files
        .iter()
        .filter(|f| check(&["--syntax", f.to_str().unwrap()]).0 != 0)
        .map(|f| f.display().to_string())
        .collect();
    assert_eq!(refused.len(), 1, "{refused:?}");
    assert!(refused[0].ends_with("nsplug-cases/generated/inc_part.bhv"), "{refused:?}");
}

#[test]
fn issue_15_the_minimal_mission_pair_checks_clean_and_launches() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../missions/minimal");
    let m = dir.join("minimal.moos");
    let (code, out, err) = check(&[m.to_str().unwrap()]);
    assert_eq!((code, out.len()), (0, 0), "{out:?} {err}");
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["launch", m.to_str().unwrap(), "--dry-run"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let plan = String::from_utf8_lossy(&o.stdout);
    for app in [" db ", " sim ", " pid ", " sense ", " helm "] {
        assert!(plan.contains(app), "{app}: {plan}");
    }
    // The pair is what the docs describe (sectors add up to the network's 16 inputs).
    let net = std::fs::read_to_string(dir.join("../nets/team4/neural_network_abe1.csv")).unwrap();
    assert!(net.lines().nth(1).is_some_and(|l| l.starts_with("16,")), "structure line");
}
