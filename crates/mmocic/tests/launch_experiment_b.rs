//! Experiment (b) end to end with the paper's vehicle software: `mmocic launch` of a
//! shoreside (MOOSDB, uFldRescueMgr with the authors' swim file `mit_00.txt`, uFldNodeComms,
//! pMOOSBridge) and one rescue vehicle (MOOSDB, uSimMarineV22, pNodeReporter, pHelmIvP with
//! BHV_Neural_Network driven by the authors' trained network, pSectorSense, pMOOSBridge) at
//! time warp 10. The test only plays the vehicle's uTimerScript (`RESCUE_REQUEST = vname=abe1`
//! every MOOS second). Within 60 s of MOOS time the rescue manager must record a rescue by
//! abe1, after the swimmer alerts reached the vehicle through the bridge.

use std::time::Duration;

mod common;
use common::{connect, free_port, runtime, spawn_launch, temp_dir, terminate, write};

const WARP: f64 = 10.0;
/// Real-time budget (60 MOOS s at warp 10 is 6 s; generous for a loaded machine).
const WAIT: Duration = Duration::from_secs(60);

use mmocic_tests::data_dir;

#[test]
fn neural_network_vehicle_rescues_within_60_moos_seconds() {
    let alpha = data_dir().join("moos-ivp-learn/missions/alpha_learn");
    let swim = alpha.join("mit_00.txt");
    // The authors' single-agent policy (lima, 50 generations; 8 swimmer-sector inputs).
    let net = alpha.join(
        "net-bv/2025-08-13.lima.50gens_20rpi.trial_0.gen_30.team_31_inds_0.rollout_0.neural_network_abe1.csv",
    );
    assert!(swim.exists() && net.exists(), "authors' files missing under {}", alpha.display());
    let dir = temp_dir("expb");
    let (shore, abe) = (free_port(), free_port());
    let shore_text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {shore}\nCommunity = shoreside\n\
         MOOSTimeWarp = {WARP}\nLatOrigin = 42.358436\nLongOrigin = -71.087448\n\n\
         ProcessConfig = ANTLER\n{{\n  MSBetweenLaunches = 50\n  Run = MOOSDB @ NewConsole = false\n  \
         Run = uFldRescueMgr @ NewConsole = false\n  Run = uFldNodeComms @ NewConsole = false\n  \
         Run = pMOOSBridge @ NewConsole = false ~ pMOOSBridge_shore\n}}\n\n\
         ProcessConfig = uFldRescueMgr\n{{\n  AppTick = 4\n  swim_file = {swim}\n  \
         rescue_rng_min = 3\n  rescue_rng_max = 5\n  rescue_rng_pd = 1.0\n  \
         finish_flag = RETURN_ALL = true\n  finish_upon_win = true\n}}\n\n\
         ProcessConfig = uFldNodeComms\n{{\n  AppTick = 2\n  comms_range = 500\n  \
         critical_range = 40\n}}\n\n\
         ProcessConfig = pMOOSBridge_shore\n{{\n  BridgeFrequency = 0\n  \
         SHARE = [SWIMMER_ALERT_ABE1, NODE_REPORT_ABE1, RESCUED_SWIMMER, FOUND_SWIMMER, RETURN_ALL] \
         -> abe1@127.0.0.1:{abe} [SWIMMER_ALERT, NODE_REPORT, RESCUED_SWIMMER, FOUND_SWIMMER, RETURN]\n}}\n",
        swim = swim.display()
    );
    // Start 12 m north of p01 (64.7, -39.7), heading south, inside the pav90 region.
    let abe_text = format!(
        "ServerHost = 127.0.0.1\nServerPort = {abe}\nCommunity = abe1\n\
         MOOSTimeWarp = {WARP}\nLatOrigin = 42.358436\nLongOrigin = -71.087448\n\n\
         ProcessConfig = ANTLER\n{{\n  MSBetweenLaunches = 50\n  Run = MOOSDB @ NewConsole = false\n  \
         Run = uSimMarineV22 @ NewConsole = false\n  Run = pNodeReporter @ NewConsole = false\n  \
         Run = pSectorSense @ NewConsole = false\n  Run = pHelmIvP @ NewConsole = false\n  \
         Run = pMOOSBridge @ NewConsole = false\n}}\n\n\
         ProcessConfig = uSimMarineV22\n{{\n  AppTick = 10\n  start_pos = x=62, y=-28, heading=180\n  \
         prefix = NAV\n  turn_rate = 99\n  turn_spd_loss = 0.5\n  yaw_pid_kp = 1.5\n  \
         yaw_pid_kd = 0.3\n  yaw_pid_ki = 0.5\n  yaw_pid_integral_limit = 0.3\n  \
         speed_pid_kp = 1.0\n  speed_pid_integral_limit = 0.07\n  depth_control = false\n}}\n\n\
         ProcessConfig = pNodeReporter\n{{\n  AppTick = 4\n  platform_type = KAYAK\n  \
         platform_color = yellow\n}}\n\n\
         ProcessConfig = pSectorSense\n{{\n  AppTick = 4\n  sensor_rad = 100\n  \
         saturation_rad = 5\n  num_swimmer_sectors = 8\n  num_vehicle_sectors = 8\n  \
         sense_vehicles = false\n}}\n\n\
         ProcessConfig = pHelmIvP\n{{\n  AppTick = 4\n  behaviors = abe1.bhv\n  \
         start_in_drive = true\n  ok_skew = any\n  domain = course:0:359:360\n  \
         domain = speed:0:2:21\n}}\n\n\
         ProcessConfig = pMOOSBridge\n{{\n  BridgeFrequency = 0\n  \
         SHARE = [NODE_REPORT_LOCAL, RESCUE_REQUEST] -> shoreside@127.0.0.1:{shore} \
         [NODE_REPORT, RESCUE_REQUEST]\n}}\n"
    );
    let bhv = format!(
        "initialize DEPLOY = true\ninitialize RETURN = false\n\n\
         set MODE = ACTIVE {{\n  DEPLOY = true\n}} INACTIVE\n\n\
         set MODE = SURVEYING {{\n  MODE = ACTIVE\n  RETURN != true\n}} RETURNING\n\n\
         Behavior = BHV_Neural_Network\n{{\n  name = neural_network_bhv1\n  pwt = 100\n  \
         condition = MODE==SURVEYING\n  perpetual = true\n  csv_directory = {net}\n  \
         swimmer_sectors = 8\n  vehicle_sectors = 8\n  sense_vehicles = false\n}}\n",
        net = net.display()
    );
    write(&dir, "abe1.bhv", &bhv);
    let shore_moos = write(&dir, "shoreside.moos", &shore_text);
    let abe_moos = write(&dir, "abe1.moos", &abe_text);
    let mut child = spawn_launch(&[&shore_moos, &abe_moos]);

    let rt = runtime();
    let outcome = rt.block_on(async {
        let (hv, mut mv) = connect(abe, "test_timer_script", WARP, WAIT).await;
        let (hs, mut ms) = connect(shore, "test_shore", WARP, WAIT).await;
        hs.register("RESCUED_SWIMMER", 0.0).expect("register");
        hv.register("SWIMMER_ALERT", 0.0).expect("register");
        hv.register("DESIRED_HEADING", 0.0).expect("register");
        let t_start = hs.moos_time();
        let mut rescued: Vec<(String, f64)> = Vec::new();
        let mut alerts = 0u32;
        let mut decisions = 0u32;
        let deadline = tokio::time::Instant::now() + WAIT;
        let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / WARP));
        loop {
            tokio::select! {
                _ = tokio::time::sleep_until(deadline) => break,
                _ = tick.tick() => {
                    let _ = hv.notify("RESCUE_REQUEST", "vname=abe1");
                    if hs.moos_time() - t_start > 60.0 {
                        break;
                    }
                }
                m = ms.recv() => {
                    let Some(m) = m else { break };
                    if m.key.as_ref() == b"RESCUED_SWIMMER" {
                        rescued.push((String::from_utf8_lossy(&m.sval).into_owned(), m.time - t_start));
                    }
                }
                m = mv.recv() => {
                    let Some(m) = m else { break };
                    match m.key.as_ref() {
                        b"SWIMMER_ALERT" => alerts += 1,
                        b"DESIRED_HEADING" => decisions += 1,
                        _ => {}
                    }
                }
            }
            if !rescued.is_empty() {
                break;
            }
        }
        hv.close(Duration::from_millis(300)).await;
        hs.close(Duration::from_millis(300)).await;
        (rescued, alerts, decisions)
    });

    let (_, statuses, err) = terminate(std::slice::from_mut(&mut child), WAIT);
    let status = statuses[0];
    let (rescued, alerts, decisions) = outcome;
    assert!(decisions > 0, "the helm decided: {err}");
    assert!(alerts >= 5, "swimmer alerts bridged to the vehicle: {alerts}\n{err}");
    let (v, t) = rescued.first().unwrap_or_else(|| panic!("no rescue within 60 MOOS s\n{err}"));
    assert!(v.starts_with("id=") && v.ends_with(", finder=abe1"), "{v}");
    assert!(*t <= 60.0, "rescued within 60 s of MOOS time: {t}");
    eprintln!("first rescue after {t:.1} MOOS s: {v}");
    assert!(status.success(), "{status}: {err}");
    assert_eq!(err.matches("mmocic launch: started").count(), 10, "{err}");
}
