//! The experiments of `missions/launch/`: reading an `EXPERIMENT.vehicles` list and the
//! macros `launch.sh` gives the shoreside and vehicle templates.

use std::path::{Path, PathBuf};

/// `missions/launch/` of this repository.
pub(crate) fn launch_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../missions/launch"))
}

/// The authors' trained networks `net-bv/<name>/neural_network_<vname>.csv`.
pub(crate) fn nets_dir(name: &str) -> PathBuf {
    mmocic_tests::data_path("moos-ivp-learn/missions/alpha_learn/net-bv").join(name)
}

/// One `VEHICLE` line.
#[derive(Debug, Clone)]
pub(crate) struct Vehicle {
    pub name: String,
    pub rescue: bool,
    pub port: u16,
    pub x: String,
    pub y: String,
    pub heading: String,
    pub waypoints: String,
}

/// One `EXPERIMENT.vehicles` file.
#[derive(Debug)]
pub(crate) struct Experiment {
    pub region: String,
    pub swim_file: String,
    pub vehicles: Vec<Vehicle>,
}

/// Read `missions/launch/<name>.vehicles`.
pub(crate) fn read_experiment(name: &str) -> Experiment {
    let path = launch_dir().join(format!("{name}.vehicles"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut ex = Experiment { region: String::new(), swim_file: String::new(), vehicles: vec![] };
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"REGION") => ex.region = w[1].to_string(),
            Some(&"SWIM_FILE") => ex.swim_file = w[1].to_string(),
            Some(&"VEHICLE") => ex.vehicles.push(Vehicle {
                name: w[1].to_string(),
                rescue: match w[2] {
                    "rescue" => true,
                    "disruptive" => false,
                    r => panic!("{}: role {r}", path.display()),
                },
                port: w[3].parse().expect("port"),
                x: w[4].to_string(),
                y: w[5].to_string(),
                heading: w[6].to_string(),
                waypoints: w.get(7).map(|s| s.to_string()).unwrap_or_default(),
            }),
            _ => {}
        }
    }
    ex
}

/// The shoreside template's macros (`ports`: each vehicle's MOOSDB port, in list order).
pub(crate) fn shore_macros(ex: &Experiment, shore: u16, ports: &[u16], warp: &str) -> Vec<String> {
    let mut m = vec![
        format!("SHORE_PORT={shore}"),
        format!("WARP={warp}"),
        format!("SWIM_FILE={}", ex.swim_file),
    ];
    for (v, p) in ex.vehicles.iter().zip(ports) {
        m.push(format!("PORT_{}={p}", v.name.to_uppercase()));
    }
    m
}

/// The vehicle template's macros, as launch.sh sets them (`nets`: coevolved policy).
pub(crate) fn vehicle_macros(
    ex: &Experiment,
    v: &Vehicle,
    port: u16,
    shore: u16,
    warp: &str,
    nets: Option<&Path>,
) -> Vec<String> {
    let mut m = vec![
        format!("WARP={warp}"),
        format!("SHORE_PORT={shore}"),
        format!("REGION={}", ex.region),
        "COLREGS_WEIGHT=350".to_string(),
        format!("VNAME={}", v.name),
        format!("VROLE={}", if v.rescue { "rescue" } else { "disruptive" }),
        format!("MOOS_PORT={port}"),
        format!("START_X={}", v.x),
        format!("START_Y={}", v.y),
        format!("START_HEADING={}", v.heading),
        "TIMER_SCRIPT=no".to_string(),
    ];
    if v.rescue {
        m.extend(
            [
                "PRIMARY_BEHAVIOR_WEIGHT=100",
                "SWIMMER_SECTORS=8",
                "VEHICLE_SECTORS=8",
                "R_SENSE_VEHICLES=yes",
                "OBSERVATION_RADIUS=100",
            ]
            .map(String::from),
        );
        match nets {
            Some(d) => {
                m.push("PRIMARY_BEHAVIOR=NeuralNetwork".to_string());
                let f = d.join(format!("neural_network_{}.csv", v.name));
                assert!(f.exists(), "authors' network missing: {}", f.display());
                m.push(format!("NET_FILE={}", f.display()));
            }
            None => m.push("PRIMARY_BEHAVIOR=FollowCOM".to_string()),
        }
    } else {
        m.push(format!("WAYPOINTS={}", v.waypoints));
    }
    m
}
