//! The `.moos` fixtures under shared/data parse with the structure the C++ reader gives.

mod common;

use mission_files::moos::MoosFile;

#[test]
fn alpha_moos_structure() {
    let path = common::data_file("missions-moos-ivp/s1_alpha/alpha.moos");
    let f = MoosFile::read(&path).unwrap();
    assert_eq!(f.global("ServerHost").unwrap().value, "localhost");
    assert_eq!(f.global("serverport").unwrap().value, "9000");
    assert_eq!(f.global("COMMUNITY").unwrap().value, "alpha");
    assert_eq!(f.global("MOOSTimeWarp").unwrap().value, "1");
    assert_eq!(f.global("LatOrigin").unwrap().value, "43.825300");
    assert_eq!(f.global("LongOrigin").unwrap().value, "-70.330400");
    // Global lookup scans block lines too: the first AppTick is pLogger's.
    assert_eq!(f.global("AppTick").unwrap().value, "8");
    assert_eq!(f.global("LatOrigin").unwrap().location.line, 12);

    // helm.md §2 [verified]: the helm block as GetConfiguration hands it over.
    let helm = f.process_config("pHelmIvP").unwrap();
    let got: Vec<String> = helm.entries.iter().map(|e| format!("{}={}", e.key, e.value)).collect();
    assert_eq!(
        got,
        [
            "domain=speed:0:4:41",
            "domain=course:0:359:360",
            "behaviors=alpha.bhv",
            "CommsTick=4",
            "AppTick=4"
        ]
    );
    assert_eq!(helm.get("behaviors").unwrap().value, "alpha.bhv");
    assert_eq!(helm.get("DOMAIN").unwrap().value, "course:0:359:360");
    assert_eq!(
        helm.get("domain").unwrap().location.to_string(),
        format!("{}:100:3", path.display())
    );

    let sim = f.process_config("uSimMarineV22").unwrap();
    assert_eq!(sim.get("start_pos").unwrap().spaced, "x=0, y=-20, heading=180, speed=0");
    assert_eq!(sim.get("start_pos").unwrap().value, "x=0,y=-20,heading=180,speed=0");
    assert_eq!(sim.get("turn_spd_loss").unwrap().value, "0.4");

    let viewer = f.process_config("pMarineViewer").unwrap();
    assert_eq!(viewer.get_all("scope").count(), 8);
    assert_eq!(viewer.get("button_one").unwrap().spaced, "DEPLOY # DEPLOY=true");

    let antler = f.antler().unwrap();
    assert_eq!(antler.ms_between_launches, 200);
    let names: Vec<&str> = antler.runs.iter().map(|r| r.moos_name()).collect();
    assert_eq!(
        names,
        [
            "MOOSDB",
            "pLogger",
            "uSimMarineV22",
            "pMarinePIDV22",
            "pHelmIvP",
            "pMarineViewer",
            "uProcessWatch",
            "pNodeReporter",
            "pRealm"
        ]
    );
    assert!(antler.runs.iter().all(|r| !r.new_console()));
    assert_eq!(f.process_configs().len(), 8);
    assert!(f.process_config("nope").is_none());
}
