//! Scenario construction: built-ins, the repository's missions/ files, validation.

use std::path::{Path, PathBuf};

use missions::runner::{Scenario, ScenarioError, BUILTIN_NAMES};

fn missions_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../missions"))
}

#[test]
fn builtins_have_the_papers_sizes() {
    let expect = [
        ("paper-8v", 8, 0, 40, 6000.0),
        ("paper-4v-adv1", 4, 1, 20, 6000.0),
        ("paper-12v", 4, 8, 20, 6000.0),
        ("train-pav90", 4, 0, 20, 13500.0),
    ];
    assert_eq!(BUILTIN_NAMES.len(), expect.len());
    for (name, rescue, adv, swimmers, area) in expect {
        let s = Scenario::builtin(name).unwrap();
        assert_eq!(s.name, name);
        assert_eq!((s.rescue_vehicles, s.disruptive_vehicles, s.swimmers), (rescue, adv, swimmers));
        assert_eq!(s.time_limit, 300.0);
        assert!(s.sense_vehicles);
        assert_eq!((s.primary_behavior_weight, s.colregs_weight), (100.0, 350.0));
        let pts = &s.region.vertices();
        let a: f64 = (0..pts.len())
            .map(|i| {
                let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
                p.0 * q.1 - q.0 * p.1
            })
            .sum::<f64>()
            / 2.0;
        assert!((a.abs() - area).abs() < 1.0, "{name}: area {a}");
        let names = s.vehicle_names();
        assert_eq!(names.len(), rescue + adv);
        assert_eq!(names[0], "abe1");
        if adv > 0 {
            assert_eq!(names[rescue], "adv1");
        }
    }
}

#[test]
fn start_poses_lie_inside_along_the_first_edge_and_apart() {
    for name in BUILTIN_NAMES {
        let s = Scenario::builtin(name).unwrap();
        let poses = s.start_poses();
        assert_eq!(poses.len(), s.vehicle_count());
        for &(x, y, h) in &poses {
            assert!(s.region.contains(x, y), "{name}: ({x}, {y}) outside");
            // Heading into the region: perpendicular to the 244.6° first edge.
            assert!((h - 154.6).abs() < 0.1, "{name}: heading {h}");
        }
        for w in poses.windows(2) {
            let d = (w[0].0 - w[1].0).hypot(w[0].1 - w[1].1);
            assert!((d - s.start_spacing).abs() < 0.05, "{name}: spacing {d}");
        }
    }
}

#[test]
fn repository_files_equal_the_builtins() {
    for name in BUILTIN_NAMES {
        let path = missions_dir().join(format!("{name}.moos"));
        let from_file = Scenario::from_file(&path).unwrap();
        let mut builtin = Scenario::builtin(name).unwrap();
        assert!(builtin.builtin && !from_file.builtin);
        // The file's `nets =` resolves against its directory; the built-in's stays relative
        // (it names embedded files).
        if let (Some(n), Some(dir)) = (&builtin.nets, &from_file.base_dir) {
            assert_eq!(from_file.nets.as_ref(), Some(&dir.join(n)), "{name}");
        }
        builtin.base_dir = from_file.base_dir.clone();
        builtin.nets = from_file.nets.clone();
        builtin.builtin = false;
        assert_eq!(from_file, builtin, "{name}");
        // `load` takes either.
        assert_eq!(Scenario::load(path.to_str().unwrap()).unwrap(), from_file);
    }
}

fn parse(block: &str) -> Result<Scenario, ScenarioError> {
    let text = format!("ProcessConfig = MMOCIC_RUN\n{{\n{block}\n}}\n");
    Scenario::parse(&text, Path::new("t.moos"), &|f| match f {
        "rescue.bhv" | "disruptive.bhv" => Ok(String::new()),
        "swim.txt" => Ok("poly = pts={0,0:10,0:10,10}\nswimmer = name=p01, x=5, y=2\n".into()),
        other => Err(ScenarioError::Io { path: other.into(), reason: "absent".into() }),
    })
}

#[test]
fn bad_scenarios_name_the_key() {
    let e = parse("rescue_vehicles = 2").unwrap_err().to_string();
    assert!(e.contains("region") && e.contains("missing"), "{e}");
    let e = parse("region = pts={0,0:10,0:0,10:10,10}").unwrap_err().to_string();
    assert!(e.contains("convex"), "{e}");
    let e = parse("region = pts={0,0:10,0:10,10}\nswimmers = many").unwrap_err().to_string();
    assert!(e.contains("swimmers") && e.contains("many"), "{e}");
    let e = parse("region = pts={0,0:10,0:10,10}\nrescue_vehicles = 2\nstart_pos = 1,1,0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("start_pos"), "{e}");
    let e = parse("region = pts={0,0:10,0:10,10}\nrescue_bhv = nope.bhv").unwrap_err().to_string();
    assert!(e.contains("nope.bhv"), "{e}");
    let e = parse("region = pts={0,0:10,0:10,10}\ncbf = maybe").unwrap_err().to_string();
    assert!(e.contains("cbf"), "{e}");
    assert!(matches!(Scenario::load("no-such-scenario"), Err(ScenarioError::Unknown(_))));
    assert!(matches!(
        Scenario::parse("x = 1\n", Path::new("t.moos"), &|_| Ok(String::new())),
        Err(ScenarioError::NoBlock { .. })
    ));
}

#[test]
fn explicit_poses_and_swim_file() {
    let s = parse(
        "region = pts={0,0:10,0:10,10}\nrescue_vehicles = 2\nstart_pos = x=1,y=1,heading=90\nstart_pos = x=2,y=1,heading=45\nswim_file = swim.txt",
    )
    .unwrap();
    assert_eq!(s.start_poses(), vec![(1.0, 1.0, 90.0), (2.0, 1.0, 45.0)]);
    assert_eq!(s.swimmer_positions, Some(vec![(5.0, 2.0)]));
}

#[test]
fn builtins_carry_the_repositorys_own_teams() {
    // Built-in scenarios name missions/nets/ablation, team4 or team8, embedded in the binary; the same
    // scenario read from its file resolves the directory on disk instead.
    for (name, n) in [("paper-4v-adv1", 4), ("paper-12v", 4), ("train-pav90", 4), ("paper-8v", 8)] {
        let s = Scenario::builtin(name).unwrap();
        let team = s.embedded_team().unwrap().unwrap_or_else(|| panic!("{name}: no team"));
        assert_eq!(team.len(), n, "{name}");
        for net in &team {
            assert_eq!(net.structure(), &[16, 10, 5, 2], "{name}");
        }
        let f = Scenario::from_file(&missions_dir().join(format!("{name}.moos"))).unwrap();
        assert!(f.embedded_team().unwrap().is_none());
        let dir = f.nets.clone().unwrap();
        for k in 1..=n {
            let file = dir.join(format!("neural_network_abe{k}.csv"));
            let on_disk = behaviors::Network::load(&file).unwrap();
            assert_eq!(on_disk.genome(), team[k - 1].genome(), "{}", file.display());
        }
    }
}

#[test]
fn issue_18_max_vehicles_max_swimmers_max_sectors_bound_scenario_counts() {
    use missions::runner::scenario::{MAX_SECTORS, MAX_SWIMMERS, MAX_VEHICLES};
    for (key, max) in [
        ("swimmers", MAX_SWIMMERS),
        ("disruptive_vehicles", MAX_VEHICLES),
        ("rescue_vehicles", MAX_VEHICLES),
        ("swimmer_sectors", MAX_SECTORS),
    ] {
        let e = parse(&format!("region = pts={{0,0:10,0:10,10}}\n{key} = 1000000000"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(key) && e.contains(&format!("at most {max}")), "{e}");
    }
}
