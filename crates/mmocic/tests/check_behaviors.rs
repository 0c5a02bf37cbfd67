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
    assert_eq!(out, [format!("{fs}:1:1: unknown behavior kind 'BHV_NoSuchBehavior'")]);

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
    let moos = "ServerHost = localhost\nServerPort = 9001\nCommunity  = abe\n\n\
ProcessConfig = pHelmIvP\n{\n  AppTick = 4\n  behaviors = vehicle.bhv\n  behaviors = missing.bhv\n\
  domain = course:0:359:360\n  domain = speed:0:3:31\n}\n";
    let m = write(&d, "vehicle.moos", moos);
    let (code, out, err) = check(&[m.to_str().unwrap_or_default()]);
    assert_eq!(code, 1, "{out:?} {err}");
    let bs = bhv.display().to_string();
    let want = format!("{bs}:7:3: colour: unknown parameter for behavior type BHV_MaxReading");
    assert!(out.contains(&want), "{out:?}");
    assert!(out.iter().any(|l| l.contains(": warning: ") && l.contains("missing.bhv")), "{out:?}");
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
