//! `mmocic run --alog DIR` and `mmocic alog grep|clip|csv|info` from the command line.

use std::path::{Path, PathBuf};
use std::process::Command;

use mission_files::alog::{AlogItem, AlogReader};

const BIN: &str = env!("CARGO_BIN_EXE_mmocic");

fn run(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(BIN).args(args).output().expect("run mmocic");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmocic_alog_cli_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn entries(p: &Path) -> Vec<mission_files::alog::AlogEntry> {
    let f = std::fs::File::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    AlogReader::new(std::io::BufReader::new(f))
        .expect("header")
        .map(|i| match i.expect("read") {
            AlogItem::Entry(e) => e,
            AlogItem::Problem(q) => panic!("{}: {q}", p.display()),
        })
        .collect()
}

#[test]
fn issue_16_run_alog_writes_one_log_per_community_and_keeps_the_mission() {
    let dir = temp("run");
    let d = dir.display().to_string();
    let base = ["run", "paper-4v-adv1", "--missions", "1", "--seed", "3", "--time-limit", "30"];
    let (ok, plain, err) = run(&[&base[..], &["--json"]].concat());
    assert!(ok, "{err}");
    let (ok, logged, err) = run(&[&base[..], &["--json", "--alog", &d]].concat());
    assert!(ok, "{err}");
    assert_eq!(plain, logged, "recording does not change the mission");

    let sub = dir.join("paper-4v-adv1_seed3");
    let mut names: Vec<String> = std::fs::read_dir(&sub)
        .expect("mission folder")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "LOG_ABE1.alog",
            "LOG_ABE2.alog",
            "LOG_ABE3.alog",
            "LOG_ABE4.alog",
            "LOG_ADV1.alog",
            "XLOG_SHORESIDE.alog"
        ]
    );
    let abe1 = entries(&sub.join("LOG_ABE1.alog"));
    let has = |v: &str, src: &str| abe1.iter().any(|e| e.var == v && e.src == src);
    for (v, src) in [
        ("NAV_X", "uSimMarineV22"),
        ("NAV_HEADING", "uSimMarineV22"),
        ("DESIRED_HEADING", "pHelmIvP"),
        ("DESIRED_SPEED", "pHelmIvP"),
        ("IVPHELM_SUMMARY", "pHelmIvP"),
        ("NODE_REPORT_LOCAL", "pNodeReporter"),
        ("NODE_REPORT", "uFldNodeComms"),
        ("SECTOR_SENSOR_READING", "pSectorSense"),
        ("RESCUE_REQUEST", "uTimerScript"),
    ] {
        assert!(has(v, src), "LOG_ABE1 has {v} from {src}");
    }
    assert!(abe1.windows(2).all(|w| w[0].time <= w[1].time), "time order");
    assert!(abe1.last().unwrap().time <= 30.0 + 1e-9);
    let nav_x: Vec<f64> =
        abe1.iter().filter(|e| e.var == "NAV_X").filter_map(|e| e.value_f64()).collect();
    assert!(nav_x.len() >= 140, "5 Hz navigation for 30 s: {}", nav_x.len());
    let shore = entries(&sub.join("XLOG_SHORESIDE.alog"));
    assert!(shore.iter().any(|e| e.var.starts_with("SWIMMER_ALERT_") && e.src == "uFldRescueMgr"));
    assert!(shore.iter().any(|e| e.var == "RESCUE_REGION"));
    let reports = shore.iter().filter(|e| e.var == "NODE_REPORT").count();
    assert!(reports >= 5 * 100, "4 Hz node reports of 5 vehicles: {reports}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn issue_16_alog_tools_on_the_golden_alog() {
    let golden = mmocic_tests::data_path("moos-ivp-learn/resources/test/alog.test");
    let g = golden.display().to_string();
    let (ok, out, err) = run(&["alog", "info", &g]);
    assert!(ok, "{err}");
    assert!(out.contains("postings: 94\nvariables: 1\ntime range: 674.911 .. 685.966 s"), "{out}");
    assert!(out.contains("NODE_REPORT") && out.contains("pNodeReporter"), "{out}");

    let (ok, out, err) = run(&["alog", "clip", &g, "675", "676"]);
    assert!(ok, "{err}");
    let body: Vec<&str> = out.lines().filter(|l| !l.starts_with('%')).collect();
    assert_eq!(body.len(), 8, "{out}");
    assert!(body.iter().all(|l| l.starts_with("675.")));
    let text = std::fs::read_to_string(&golden).unwrap();
    assert!(body.iter().all(|l| text.contains(*l)), "lines as they are in the file");
    assert!(out.starts_with("%%%%"));

    let (ok, out, _) = run(&["alog", "grep", &g, "pNode*", "--values-only"]);
    assert!(ok);
    assert_eq!(out.lines().count(), 94);
    assert!(out.lines().all(|l| l.starts_with("NAME=abe,")));
    let (ok, out, _) = run(&["alog", "grep", &g, "--var", "NAV_X"]);
    assert!(ok);
    assert_eq!(out.lines().filter(|l| !l.starts_with('%')).count(), 0);

    let (ok, out, _) = run(&["alog", "csv", &g, "NODE_REPORT"]);
    assert!(ok);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "time,NODE_REPORT");
    assert_eq!(lines.len(), 95);
    assert!(lines[1].starts_with("674.91109,\"NAME=abe,X=47.59,"), "{}", lines[1]);

    let (ok, _, err) = run(&["alog", "clip", &g, "9", "1"]);
    assert!(!ok && err.contains("after"), "{err}");
    let (ok, _, err) = run(&["alog", "info", "/nonexistent.alog"]);
    assert!(!ok && err.contains("/nonexistent.alog"), "{err}");
    let (ok, _, err) = run(&["alog", "frob", &g]);
    assert!(!ok && err.contains("unknown tool"), "{err}");
}
