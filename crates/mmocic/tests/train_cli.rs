//! `mmocic train` messages (issue 15): a resumed or finished run says what it does, a grown
//! `num_generations` without `--resume` is refused, a changed config names its keys, config
//! errors carry their line; the documented small recipe (missions/train-small.yaml) works.

use std::path::{Path, PathBuf};
use std::process::Command;

fn train(cfg: &Path, out: &Path, extra: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .arg("train")
        .arg(cfg)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout);
    (o.status.success(), text)
}

#[test]
fn issue_15_train_says_what_it_does_and_refuses_silent_changes() {
    let recipe = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../missions/train-small.yaml");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue15-train");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("small.yaml");
    let text = std::fs::read_to_string(&recipe).unwrap();
    std::fs::write(&cfg, &text).unwrap();
    let out = dir.join("small.run");
    let (ok, t) = train(&cfg, &out, &[]);
    assert!(ok && t.contains("generations: 2"), "{t}");

    // More generations without --resume: refused, not silently extended.
    std::fs::write(&cfg, text.replace("num_generations: 1", "num_generations: 2")).unwrap();
    let (ok, t) = train(&cfg, &out, &[]);
    assert!(!ok && t.contains("num_generations grew from 1 to 2; pass --resume"), "{t}");
    let (ok, t) = train(&cfg, &out, &["--resume"]);
    assert!(ok && t.contains("resuming from generation 2"), "{t}");
    let (ok, t) = train(&cfg, &out, &["--resume"]);
    assert!(ok && t.contains("is already complete (generations 0..=2 done"), "{t}");

    // A changed config names the changed keys.
    std::fs::write(
        &cfg,
        text.replace("num_generations: 1", "num_generations: 2")
            .replace("population_size: 4", "population_size: 6"),
    )
    .unwrap();
    let (ok, t) = train(&cfg, &out, &["--resume"]);
    assert!(!ok && t.contains("(changed: population_size)"), "{t}");

    // A bad value carries its line.
    std::fs::write(&cfg, text.replace("population_size: 4", "population_size: abc")).unwrap();
    let (ok, t) = train(&cfg, &dir.join("bad.run"), &[]);
    let line = text.lines().position(|l| l.starts_with("population_size")).unwrap() + 1;
    assert!(
        !ok && t.contains(&format!("{}:{line}:1: config key 'population_size'", cfg.display())),
        "{t}"
    );
}

#[test]
fn issue_15_sweep_and_plot_refuse_clearly() {
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["sweep", "--policy", "baseline", "--missions", "1", "--times", "100,400"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("--times 400: beyond the scenario's time limit of 300 s"),
        "{o:?}"
    );
    let o =
        Command::new(env!("CARGO_BIN_EXE_mmocic")).args(["plot", "/no/such/run"]).output().unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("/no/such/run: no such directory"),
        "{o:?}"
    );
    // One mission per setting: the standard errors are n/a.
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue15-sweep1");
    let o = Command::new(env!("CARGO_BIN_EXE_mmocic"))
        .args(["sweep", "--policy", "baseline", "--missions", "1", "--times", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.lines().nth(1).is_some_and(|l| l.matches("(  n/a)").count() == 2), "{table}");
}
